#include "mesh/asset_policy.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <system_error>

namespace hf::mesh {

namespace fs = std::filesystem;

namespace {

// What a non-regular file is, for "is a FIFO, not a regular file".
std::string fileKind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a plain file";
}

std::string fileKind(fs::file_type type) {
  switch (type) {
    case fs::file_type::directory: return "a directory";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::socket: return "a socket";
    default: return "not a plain file";
  }
}

std::string tooLarge(std::uint64_t size, std::uint64_t maxBytes) {
  return "is " + std::to_string(size) + " bytes, over the asset-bytes limit; " + raiseLimitHint("asset-bytes", maxBytes);
}

// Closes a descriptor on every way out.
struct FileDescriptor {
  int fd = -1;
  ~FileDescriptor() {
    if (fd >= 0) ::close(fd);
  }
};

// True when `path` is `root` or lies below it (both absolute and normal: compared by component).
bool isWithin(const fs::path& path, const fs::path& root) {
  auto p = path.begin();
  for (auto r = root.begin(); r != root.end(); ++r, ++p) {
    if (r->empty()) continue;  // a trailing separator
    if (p == path.end() || *p != *r) return false;
  }
  return true;
}

std::uint32_t bigEndian32(const unsigned char* p) {
  return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 | std::uint32_t(p[3]);
}

}  // namespace

std::vector<unsigned char> readAssetFile(const fs::path& file, std::uint64_t maxBytes) {
  const std::string name = file.string();
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer, for ever.
  FileDescriptor descriptor{::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC)};
  if (descriptor.fd < 0) {
    const int error = errno;
    if (error == ENOENT) throw AssetError(name + ": file not found");
    throw AssetError(name + ": cannot open file for reading: " + std::strerror(error));
  }
  struct stat status {};
  if (::fstat(descriptor.fd, &status) != 0) throw AssetError(name + ": cannot access file: " + std::strerror(errno));
  if (!S_ISREG(status.st_mode)) throw AssetError(name + ": is " + fileKind(status.st_mode) + ", not a regular file");
  const auto size = static_cast<std::uint64_t>(status.st_size);
  if (size > maxBytes) throw AssetError(name + ": " + tooLarge(size, maxBytes));
  std::vector<unsigned char> bytes(static_cast<std::size_t>(size));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::read(descriptor.fd, bytes.data() + done, bytes.size() - done);
    if (n == 0) break;  // it shrank
    if (n < 0) {
      if (errno == EINTR) continue;
      throw AssetError(name + ": read error: " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  bytes.resize(done);
  // More than its size said (a file that grows, or one whose size is not known, as in /proc): read
  // on in pieces, within the limit.
  unsigned char piece[1 << 16];
  while (true) {
    const ssize_t n = ::read(descriptor.fd, piece, sizeof piece);
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      throw AssetError(name + ": read error: " + std::strerror(errno));
    }
    if (bytes.size() + static_cast<std::size_t>(n) > maxBytes)
      throw AssetError(name + ": " + tooLarge(bytes.size() + static_cast<std::size_t>(n), maxBytes) + " (it grew while being read)");
    bytes.insert(bytes.end(), piece, piece + n);
  }
  return bytes;
}

UriResolution resolveAssetUri(const fs::path& assetFolder, std::string_view decodedPath, const AssetPolicy& policy) {
  UriResolution result;
  // Appended, not "'" + ...: GCC 12 warns (-Wrestrict, a false positive) on that concatenation.
  std::string shown(1, '\'');
  shown += printableExcerpt(decodedPath);
  shown += '\'';
  if (decodedPath.find('\0') != std::string_view::npos) {
    result.status = UriResolution::Status::Refused;
    result.reason = "uri " + shown + " holds a NUL byte";
    return result;
  }
  std::error_code ec;
  const fs::path folder = fs::weakly_canonical(fs::absolute(assetFolder, ec), ec);
  // Weakly canonical: the symlinks and ".." of the part that exists resolved, the rest normalised,
  // so that the answer for a path outside the folders does not depend on whether it exists.
  const fs::path candidate = fs::weakly_canonical(folder / fs::path(decodedPath), ec);
  if (ec) {
    result.status = UriResolution::Status::Refused;
    result.reason = "uri " + shown + " cannot be resolved: " + ec.message();
    return result;
  }
  bool inside = !folder.empty() && isWithin(candidate, folder);
  for (const fs::path& allowed : policy.allowedFolders) {
    if (inside) break;
    std::error_code allowedError;
    const fs::path root = fs::canonical(allowed, allowedError);
    inside = !allowedError && isWithin(candidate, root);
  }
  if (!inside) {
    result.status = UriResolution::Status::Refused;
    result.reason = "uri " + shown + " resolves to " + printableExcerpt(candidate.string()) +
                    ", outside the asset's folder " + printableExcerpt(folder.string()) +
                    (policy.allowedFolders.empty() ? std::string() : " and the folders ASSETS ALLOW names");
    return result;
  }
  const fs::file_status status = fs::status(candidate, ec);
  if (status.type() == fs::file_type::not_found) {
    result.reason = "uri " + shown + ": file not found (" + printableExcerpt(candidate.string()) + ")";
    return result;
  }
  if (ec || status.type() != fs::file_type::regular) {
    result.status = UriResolution::Status::Refused;
    result.reason = "uri " + shown + ": " + printableExcerpt(candidate.string()) + " is " +
                    (ec ? "not accessible (" + ec.message() + ")" : fileKind(status.type())) + ", not a regular file";
    return result;
  }
  const std::uintmax_t size = fs::file_size(candidate, ec);
  if (!ec && size > policy.limits.assetBytes) {
    result.status = UriResolution::Status::Refused;
    result.reason = "uri " + shown + ": " + printableExcerpt(candidate.string()) + " " + tooLarge(size, policy.limits.assetBytes);
    return result;
  }
  result.status = UriResolution::Status::Found;
  result.file = candidate;
  return result;
}

std::optional<ImageExtent> imageHeaderExtent(std::span<const unsigned char> bytes) {
  static constexpr unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (bytes.size() >= 8 && std::equal(kPng, kPng + 8, bytes.begin())) {
    // The signature, then the IHDR chunk: length (4), "IHDR", width (4), height (4), all big-endian.
    if (bytes.size() < 24 || std::memcmp(bytes.data() + 12, "IHDR", 4) != 0) return std::nullopt;
    return ImageExtent{bigEndian32(bytes.data() + 16), bigEndian32(bytes.data() + 20)};
  }
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) {
    // Marker segments after SOI: FF, the marker, a big-endian length that counts itself. A frame
    // header (SOF0..SOF15 but DHT C4, JPG C8 and DAC CC) holds precision (1), height (2), width (2).
    std::size_t at = 2;
    while (at + 4 <= bytes.size()) {
      if (bytes[at] != 0xFF) return std::nullopt;
      const unsigned char marker = bytes[at + 1];
      if (marker == 0xFF) {  // fill byte
        ++at;
        continue;
      }
      if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) {  // no length
        at += 2;
        continue;
      }
      if (marker == 0xD9 || marker == 0xDA) return std::nullopt;  // end, or scan data before any frame
      const std::size_t length = std::size_t(bytes[at + 2]) << 8 | bytes[at + 3];
      if (length < 2) return std::nullopt;
      const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
      if (frame) {
        if (length < 7 || at + 9 > bytes.size()) return std::nullopt;
        const std::uint32_t height = std::uint32_t(bytes[at + 5]) << 8 | bytes[at + 6];
        const std::uint32_t width = std::uint32_t(bytes[at + 7]) << 8 | bytes[at + 8];
        return ImageExtent{width, height};
      }
      at += 2 + length;
    }
  }
  return std::nullopt;
}

std::string imagePixelsExcess(std::uint64_t width, std::uint64_t height, const ResourceLimits& limits) {
  // Both at most 2^32 here: the product cannot overflow 64 bits.
  const std::uint64_t pixels = width * height;
  if (pixels <= limits.imagePixels) return {};
  return std::to_string(width) + " x " + std::to_string(height) + " pixels (" + std::to_string(pixels) +
         ") is over the image-pixels limit; " + raiseLimitHint("image-pixels", limits.imagePixels);
}

std::string printableExcerpt(std::string_view text, std::size_t maxLength) {
  std::string out;
  const std::size_t shown = std::min(text.size(), maxLength);
  for (std::size_t i = 0; i < shown; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (shown < text.size()) out += "...";
  return out;
}

}  // namespace hf::mesh
