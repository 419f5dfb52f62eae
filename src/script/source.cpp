#include "script/source.h"

#include <fstream>
#include <sstream>

namespace hf::script {

namespace {
void indexLines(SourceFile& file) {
  file.lineStarts.clear();
  file.lineStarts.push_back(0);
  for (std::size_t i = 0; i < file.text.size(); ++i)
    if (file.text[i] == '\n') file.lineStarts.push_back(i + 1);
}
}  // namespace

const SourceFile* SourceManager::load(const std::filesystem::path& path, std::string* error) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    if (error) *error = "is a directory";
    return nullptr;
  }
  // Only regular files: a device or FIFO (/dev/zero, a pipe) could block or never end.
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec)) {
    if (error) *error = "is not a regular file";
    return nullptr;
  }
  constexpr std::uintmax_t kMaxScriptBytes = 256u << 20;
  if (std::filesystem::is_regular_file(path, ec) && std::filesystem::file_size(path, ec) > kMaxScriptBytes) {
    if (error) *error = "is larger than 256 MiB";
    return nullptr;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (error) *error = std::filesystem::exists(path, ec) ? "cannot be read" : "no such file";
    return nullptr;
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    if (error) *error = "read error";
    return nullptr;
  }
  SourceFile& file = files_.emplace_back();
  file.displayPath = path.string();
  file.path = path;
  file.text = std::move(text).str();
  indexLines(file);
  return &file;
}

const SourceFile& SourceManager::addText(std::string displayPath, std::string text) {
  SourceFile& file = files_.emplace_back();
  file.displayPath = std::move(displayPath);
  file.path = file.displayPath;
  file.text = std::move(text);
  indexLines(file);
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
    std::size_t begin = file.lineStarts[loc.line - 1];
    std::size_t end = file.text.find('\n', begin);
    if (end == std::string::npos) end = file.text.size();
    std::string_view line(file.text.data() + begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  }
  return {};
}

}  // namespace hf::script
