#include "image/file_check.h"

#include <OpenEXR/ImfMultiPartInputFile.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <exception>
#include <system_error>
#include <vector>

namespace hf::image {

namespace fs = std::filesystem;

namespace {

std::string errnoText(int error) { return std::error_code(error, std::generic_category()).message(); }

// Reads exactly `size` bytes at `offset`; false at end of file or on an error.
bool readAt(int fd, void* buffer, std::size_t size, std::uint64_t offset) {
  auto* out = static_cast<char*>(buffer);
  while (size > 0) {
    const ssize_t got = ::pread(fd, out, size, static_cast<off_t>(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    out += got;
    size -= static_cast<std::size_t>(got);
    offset += static_cast<std::uint64_t>(got);
  }
  return true;
}

std::uint32_t le32(const unsigned char* p) { return p[0] | p[1] << 8 | p[2] << 16 | static_cast<std::uint32_t>(p[3]) << 24; }
std::uint64_t le64(const unsigned char* p) { return le32(p) | static_cast<std::uint64_t>(le32(p + 4)) << 32; }
std::uint32_t be32(const unsigned char* p) { return static_cast<std::uint32_t>(p[0]) << 24 | p[1] << 16 | p[2] << 8 | p[3]; }

std::string pngProblem(int fd, std::uint64_t size) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  static const unsigned char kIend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xae, 0x42, 0x60, 0x82};
  if (size < 8 + 25 + 12) return "is cut short: " + std::to_string(size) + " bytes is less than the smallest PNG";
  unsigned char head[8 + 24];
  unsigned char tail[12];
  if (!readAt(fd, head, sizeof head, 0) || !readAt(fd, tail, sizeof tail, size - sizeof tail)) return "cannot be read: " + errnoText(errno);
  if (std::memcmp(head, kSignature, 8) != 0) return "is not a PNG (no PNG signature)";
  if (be32(head + 8) != 13 || std::memcmp(head + 12, "IHDR", 4) != 0) return "is not a PNG (no IHDR chunk first)";
  if (be32(head + 16) == 0 || be32(head + 20) == 0) return "is not a PNG (its IHDR has a zero size)";
  if (std::memcmp(tail, kIend, sizeof kIend) != 0) return "is cut short: it does not end with an IEND chunk";
  return {};
}

// Scan lines per chunk of each OpenEXR compression (ImfCompression.h's order).
int linesPerChunk(unsigned compression) {
  static const int kLines[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
  return compression < sizeof kLines / sizeof kLines[0] ? kLines[compression] : 0;
}

std::string openExrProblem(const fs::path& path) {
  try {
    Imf::MultiPartInputFile file(path.c_str());
    for (int part = 0; part < file.parts(); ++part)
      if (!file.partComplete(part)) return "part " + std::to_string(part) + " is incomplete (OpenEXR)";
    return {};
  } catch (const std::exception& e) {
    return std::string("OpenEXR cannot read it: ") + e.what();
  }
}

std::string exrProblem(int fd, std::uint64_t size, const fs::path& path) {
  constexpr std::uint64_t kMaxHeader = 64u << 20;  // a header this large is not ours to check
  if (size < 8) return "is cut short: " + std::to_string(size) + " bytes is less than an EXR's magic number and version";
  std::vector<unsigned char> header(static_cast<std::size_t>(std::min<std::uint64_t>(size, 64 * 1024)));
  if (!readAt(fd, header.data(), header.size(), 0)) return "cannot be read: " + errnoText(errno);
  if (le32(header.data()) != 20000630u) return "is not an OpenEXR file (no magic number)";
  const std::uint32_t version = le32(header.data() + 4);
  if ((version & 0xff) != 2) return "is not an OpenEXR 2 file (version " + std::to_string(version & 0xff) + ")";
  constexpr std::uint32_t kTiled = 0x200, kDeep = 0x800, kMultiPart = 0x1000;
  if (version & (kTiled | kDeep | kMultiPart)) return openExrProblem(path);

  // The attributes: name\0 type\0 size(int32) value, until an empty name.
  std::size_t at = 8;
  auto ensure = [&](std::size_t end) -> bool {  // the first `end` bytes are in `header`
    if (end <= header.size()) return true;
    if (end > size || end > kMaxHeader) return false;
    const std::size_t old = header.size();
    header.resize(static_cast<std::size_t>(std::min<std::uint64_t>(size, std::max<std::uint64_t>(end, 2 * old))));
    return readAt(fd, header.data() + old, header.size() - old, old);
  };
  auto readString = [&](std::string* out) -> bool {
    for (std::size_t end = at;; ++end) {
      if (!ensure(end + 1)) return false;
      if (header[end] == 0) {
        out->assign(reinterpret_cast<const char*>(header.data() + at), end - at);
        at = end + 1;
        return true;
      }
      if (end - at > 255) return false;
    }
  };
  bool haveWindow = false, haveCompression = false;
  std::int32_t yMin = 0, yMax = -1;
  unsigned compression = 0;
  for (;;) {
    std::string name, type;
    if (!readString(&name)) return "is cut short in its header";
    if (name.empty()) break;
    if (!readString(&type) || !ensure(at + 4)) return "is cut short in its header (attribute " + name + ")";
    const std::uint32_t valueSize = le32(header.data() + at);
    at += 4;
    if (valueSize > kMaxHeader || !ensure(at + valueSize)) return "is cut short in its header (attribute " + name + ")";
    if (name == "dataWindow" && type == "box2i" && valueSize == 16) {
      yMin = static_cast<std::int32_t>(le32(header.data() + at + 4));
      yMax = static_cast<std::int32_t>(le32(header.data() + at + 12));
      haveWindow = true;
    } else if (name == "compression" && type == "compression" && valueSize == 1) {
      compression = header[at];
      haveCompression = true;
    }
    at += valueSize;
  }
  if (!haveWindow || !haveCompression) return "has no dataWindow or compression in its header";
  const int lines = linesPerChunk(compression);
  if (lines == 0) return "has an unknown compression (" + std::to_string(compression) + ")";
  const std::int64_t height = static_cast<std::int64_t>(yMax) - yMin + 1;
  if (height <= 0) return "has an empty data window";
  const std::uint64_t chunks = static_cast<std::uint64_t>((height + lines - 1) / lines);
  const std::uint64_t tableStart = at, tableEnd = tableStart + 8 * chunks;
  if (tableEnd > size) return "is cut short in its line offset table (" + std::to_string(size) + " bytes)";

  std::vector<unsigned char> table(static_cast<std::size_t>(8 * chunks));
  if (!readAt(fd, table.data(), table.size(), tableStart)) return "cannot be read: " + errnoText(errno);
  std::uint64_t last = 0;
  for (std::uint64_t i = 0; i < chunks; ++i) {
    const std::uint64_t offset = le64(table.data() + 8 * i);
    if (offset == 0) return "has an unfinished line offset table (entry " + std::to_string(i) + " of " + std::to_string(chunks) + " is zero)";
    if (offset < tableEnd || offset > size || size - offset < 8)
      return "is cut short: its line offset table points at byte " + std::to_string(offset) + " of " + std::to_string(size);
    last = std::max(last, offset);
  }
  unsigned char chunkHeader[8];
  if (!readAt(fd, chunkHeader, sizeof chunkHeader, last)) return "cannot be read: " + errnoText(errno);
  const auto y = static_cast<std::int32_t>(le32(chunkHeader));
  const std::uint32_t dataSize = le32(chunkHeader + 4);
  if (y < yMin || y > yMax) return "has a chunk at byte " + std::to_string(last) + " that is not one (y " + std::to_string(y) + ")";
  if (dataSize == 0 || last + 8 + dataSize > size)
    return "is cut short: its last chunk ends at byte " + std::to_string(last + 8 + dataSize) + " of " + std::to_string(size);
  return {};
}

}  // namespace

std::string wholeImageProblem(int fd, Format format, const fs::path& path) {
  struct stat info {};
  if (::fstat(fd, &info) != 0) return "cannot be examined: " + errnoText(errno);
  if (!S_ISREG(info.st_mode)) return "is not a regular file";
  const auto size = static_cast<std::uint64_t>(info.st_size);
  return format == Format::Exr ? exrProblem(fd, size, path) : pngProblem(fd, size);
}

bool isWholeImageFile(const fs::path& path, Format format, std::string* problem) {
  auto answer = [&](std::string what) {
    if (problem) *problem = std::move(what);
    return false;
  };
  // The type first, from the name: opening a FIFO or a device could block or have effects.
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) return answer(errno == ENOENT ? "does not exist" : "cannot be examined: " + errnoText(errno));
  if (!S_ISREG(info.st_mode)) return answer("is not a regular file");
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) return answer("cannot be opened: " + errnoText(errno));
  std::string what = wholeImageProblem(fd, format, path);  // fstat again: the name may have changed
  ::close(fd);
  if (!what.empty()) return answer(std::move(what));
  if (problem) problem->clear();
  return true;
}

}  // namespace hf::image
