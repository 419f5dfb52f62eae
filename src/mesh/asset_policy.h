// The asset policy (docs/language.md, "Asset policy"): which files a glTF may reach through its
// buffer and image URIs, which files may be read at all, and how much one asset may ask for.
#pragma once

#include "core/limits.h"
#include "mesh/mesh.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hf::mesh {

struct AssetPolicy {
  // imagePixels, assetBytes and dataUriBytes bound the assets (the rest is the script's business).
  ResourceLimits limits;
  // Folders a glTF's URIs may also resolve into, besides the glTF's own folder (the script's
  // ASSETS ALLOW). Canonicalised when used; a folder that does not exist allows nothing.
  std::vector<std::filesystem::path> allowedFolders;
};

// The deepest nesting of JSON arrays and objects a .gltf (or a .glb's JSON chunk) may have; the
// root object is level 1. Real files stay under 20 (a node's matrix is at level 4); the glTF
// library parses recursively, so a deeper file is refused before it parses.
inline constexpr std::size_t kMaxGltfJsonDepth = 256;

// The most JSON values (arrays, objects, strings, numbers, literals) a .gltf or a .glb's JSON chunk
// may hold. Parsed, each costs about 120 bytes (the JSON tree and tinygltf's structures), so this
// bounds the parse near 1 GB whatever the file's size; real files hold well under a million.
inline constexpr std::size_t kMaxGltfJsonValues = std::size_t(1) << 23;

// The largest |coordinate| of a position a glTF may hold, in the file and after its node
// transforms (metres: 1000 km). Coordinates near 1e19 square to infinity in single precision.
inline constexpr float kMaxGltfCoordinate = 1e6f;

// Reads a whole file an asset is made of: only a regular file (opened without blocking, so a FIFO
// cannot hang the load, and checked again once open), of at most `maxBytes` (the asset-bytes
// limit). Throws AssetError "<file>: <what is wrong>"; never quotes the file's bytes. An empty
// file is returned empty (the caller says why that is wrong).
std::vector<unsigned char> readAssetFile(const std::filesystem::path& file, std::uint64_t maxBytes);

// Where a glTF URI leads under the policy.
struct UriResolution {
  enum class Status { Found, NotFound, Refused };
  Status status = Status::NotFound;
  std::filesystem::path file;  // Found: the canonical path, the one to open
  std::string reason;          // NotFound or Refused: what is wrong, naming the URI
};

// Resolves a URI's path (already percent-decoded) against the folder of the glTF that names it:
// symlinks and ".." are resolved first (weakly canonical), then the result must lie inside the
// glTF's folder or an allowed folder (both canonical), whether or not it exists; then it must be a
// regular file of at most limits.assetBytes. A NUL byte is refused.
UriResolution resolveAssetUri(const std::filesystem::path& assetFolder, std::string_view decodedPath,
                              const AssetPolicy& policy);

// The size an image's header declares, read without decoding: PNG (IHDR) and JPEG (the first
// SOFn frame header). nullopt for another format or a header cut short.
struct ImageExtent {
  std::uint32_t width = 0, height = 0;
};
std::optional<ImageExtent> imageHeaderExtent(std::span<const unsigned char> bytes);

// "W x H pixels (N) is over the image-pixels limit; the limit is L; raise it with --limit
// image-pixels=N", or empty when width x height is within limits.imagePixels.
std::string imagePixelsExcess(std::uint64_t width, std::uint64_t height, const ResourceLimits& limits);

// Text from a file that is not a script (a URI, a glTF library message), made fit to print: control
// bytes as \xNN, cut to `maxLength` bytes with "..." after.
std::string printableExcerpt(std::string_view text, std::size_t maxLength = 200);

}  // namespace hf::mesh
