#include "script/source.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdint>
#include <stdexcept>
#include <system_error>

namespace hf::script {

namespace {

constexpr std::string_view kByteOrderMark = "\xEF\xBB\xBF";

// Calls `lineEnd(offset just past it)` for every line end of `text`.
template <typename LineEnd>
void forEachLineEnd(const std::string& text, LineEnd lineEnd) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n') {
      lineEnd(i + 1);
    } else if (text[i] == '\r') {
      if (i + 1 < text.size() && text[i + 1] == '\n') ++i;  // CRLF is one line end
      lineEnd(i + 1);
    }
  }
}

void prepare(SourceFile& file) {
  if (file.text.starts_with(kByteOrderMark)) file.text.erase(0, kByteOrderMark.size());
  if (file.text.size() > UINT32_MAX) throw std::length_error("script text over 4 GiB");
  // Counted first so the index is allocated once, at its size (4 bytes a line, not up to 12).
  std::size_t lines = 1;
  forEachLineEnd(file.text, [&](std::size_t) { ++lines; });
  file.lineStarts.clear();
  file.lineStarts.reserve(lines);
  file.lineStarts.push_back(0);
  forEachLineEnd(file.text, [&](std::size_t start) { file.lineStarts.push_back(static_cast<std::uint32_t>(start)); });
}

// The system's reason for errno `code`, starting lower-case like every diagnostic ("no such file"
// as the messages have always said it).
std::string systemReason(int code) {
  if (code == ENOENT) return "no such file";
  std::string reason = std::generic_category().message(code);
  if (!reason.empty()) reason[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(reason[0])));
  return reason;
}

// Closes a file descriptor on every path out.
struct FileDescriptor {
  int fd = -1;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

// Reads the regular file at `path` into `text`, at most `maxBytes` of it. Opens without blocking
// (a FIFO would wait for a writer) and checks the type of what was opened, not of what the path
// named a moment before.
bool readRegularFile(const std::filesystem::path& path, std::uintmax_t maxBytes, std::string* text, std::string* error) {
  FileDescriptor file{::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK)};
  if (file.fd < 0) {
    *error = systemReason(errno);
    return false;
  }
  struct stat info {};
  if (::fstat(file.fd, &info) != 0) {
    *error = systemReason(errno);
    return false;
  }
  if (S_ISDIR(info.st_mode)) {
    *error = "is a directory";
    return false;
  }
  // Only regular files: a device or FIFO (/dev/zero, a pipe) could block or never end.
  if (!S_ISREG(info.st_mode)) {
    *error = "is not a regular file";
    return false;
  }
  const std::string tooLarge = "would take the script text read beyond " + std::to_string(kMaxScriptBytes >> 20) +
                               " MiB (the script and its INCLUDE files together)";
  if (static_cast<std::uintmax_t>(info.st_size) > maxBytes) {
    *error = tooLarge;
    return false;
  }
  // The size is a hint only: /proc files say 0, and a file may grow while it is read.
  text->clear();
  text->reserve(static_cast<std::size_t>(info.st_size));
  char buffer[64 * 1024];
  for (;;) {
    const ssize_t got = ::read(file.fd, buffer, sizeof buffer);
    if (got < 0) {
      if (errno == EINTR) continue;
      *error = systemReason(errno);
      return false;
    }
    if (got == 0) break;
    if (text->size() + static_cast<std::size_t>(got) > maxBytes) {
      *error = tooLarge;
      return false;
    }
    text->append(buffer, static_cast<std::size_t>(got));
  }
  return true;
}

}  // namespace

std::size_t SourceFile::lineEnd(std::size_t index) const {
  if (index + 1 >= lineStarts.size()) return text.size();
  std::size_t end = lineStarts[index + 1] - 1;  // the LF or the lone CR
  if (text[end] == '\n' && end > lineStarts[index] && text[end - 1] == '\r') --end;
  return end;
}

const SourceFile* SourceManager::load(const std::filesystem::path& path, std::string* error) {
  std::string text, reason;
  if (!readRegularFile(path, kMaxScriptBytes - bytesRead_, &text, &reason)) {
    if (error) *error = std::move(reason);
    return nullptr;
  }
  bytesRead_ += text.size();
  SourceFile& file = files_.emplace_back();
  file.displayPath = path.string();
  file.path = path;
  file.text = std::move(text);
  prepare(file);
  return &file;
}

const SourceFile& SourceManager::addText(std::string displayPath, std::string text) {
  SourceFile& file = files_.emplace_back();
  file.displayPath = std::move(displayPath);
  file.path = file.displayPath;
  file.text = std::move(text);
  prepare(file);
  return file;
}

const SourceFile* SourceManager::find(std::string_view displayPath) const {
  for (const SourceFile& file : files_)
    if (file.displayPath == displayPath) return &file;
  return nullptr;
}

std::string_view SourceManager::lineText(const FileLoc& loc) const {
  // FileLoc::file points into one of our SourceFiles, so compare addresses first.
  for (const SourceFile& file : files_) {
    if (file.displayPath.data() != loc.file.data() && file.displayPath != loc.file) continue;
    if (loc.line < 1 || static_cast<std::size_t>(loc.line) > file.lineStarts.size()) return {};
    const std::size_t begin = file.lineStarts[loc.line - 1];
    return std::string_view(file.text).substr(begin, file.lineEnd(loc.line - 1) - begin);
  }
  return {};
}

}  // namespace hf::script
