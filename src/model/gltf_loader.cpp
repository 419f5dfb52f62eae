#include "model/gltf_loader.h"

#include "model/gltf_internal.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace hf::model {
namespace gltf_internal {
namespace {

constexpr std::array<unsigned char, 4> kGlbMagic{'g', 'l', 'T', 'F'};

std::vector<unsigned char> readWholeFile(const fs::path& file) {
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (status.type() == fs::file_type::not_found) throw AssetError(file.string() + ": file not found");
  if (ec) throw AssetError(file.string() + ": cannot access file: " + ec.message());
  if (fs::is_directory(status)) throw AssetError(file.string() + ": is a directory, not a glTF file");
  // tinygltf takes sizes as unsigned int; glTF itself caps .glb files at 4 GiB.
  if (const std::uintmax_t size = fs::file_size(file, ec); !ec && size > std::numeric_limits<std::uint32_t>::max()) {
    throw AssetError(file.string() + ": file is too large for glTF (over 4 GiB)");
  }

  std::ifstream in(file, std::ios::binary);
  if (!in) throw AssetError(file.string() + ": cannot open file for reading");
  std::vector<unsigned char> bytes;
  char chunk[1 << 16];
  // Read to the end rather than trusting file_size, which is meaningless for pipes and /proc.
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    bytes.insert(bytes.end(), chunk, chunk + in.gcount());
    if (bytes.size() > std::numeric_limits<std::uint32_t>::max()) {
      throw AssetError(file.string() + ": file is too large for glTF (over 4 GiB)");
    }
  }
  if (in.bad()) throw AssetError(file.string() + ": read error");
  if (bytes.empty()) throw AssetError(file.string() + ": file is empty, not a glTF file");
  return bytes;
}

std::uint32_t readLittleEndian32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

bool hasExtension(const fs::path& file, std::string_view extension) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == extension;
}

// The model stage does not decode images: it keeps each image's file bytes as they are, for the
// renderer to read through OpenImageIO (faster loading, and hostile image bytes stay away from
// tinygltf's decoders).
bool keepEncodedImage(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
  if (size > 0) image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

}  // namespace

tinygltf::Model readGltfFile(const fs::path& file) {
  const std::vector<unsigned char> bytes = readWholeFile(file);
  const bool binary = bytes.size() >= kGlbMagic.size() && std::equal(kGlbMagic.begin(), kGlbMagic.end(), bytes.begin());
  if (!binary && hasExtension(file, ".glb")) {
    throw AssetError(file.string() + ": not a binary glTF file (it does not start with the 'glTF' magic)");
  }
  if (binary) {
    // tinygltf says only "Invalid glTF binary." for these; a truncated download deserves a clearer word.
    if (bytes.size() < 20) {
      throw AssetError(file.string() + ": truncated binary glTF: " + std::to_string(bytes.size()) +
                       " bytes is shorter than its 20-byte header");
    }
    const std::uint32_t declared = readLittleEndian32(bytes.data() + 8);
    if (declared > bytes.size()) {
      throw AssetError(file.string() + ": truncated binary glTF: its header declares " + std::to_string(declared) +
                       " bytes but the file has " + std::to_string(bytes.size()));
    }
  }

  tinygltf::TinyGLTF reader;
  reader.SetImageLoader(&keepEncodedImage, nullptr);
  tinygltf::Model gltf;
  std::string error, warning;
  const std::string baseDir = file.parent_path().string();
  bool loaded = false;
  try {
    const auto size = static_cast<unsigned int>(bytes.size());  // readWholeFile capped it at 4 GiB
    loaded = binary ? reader.LoadBinaryFromMemory(&gltf, &error, &warning, bytes.data(), size, baseDir)
                    : reader.LoadASCIIFromString(&gltf, &error, &warning, reinterpret_cast<const char*>(bytes.data()),
                                                 size, baseDir);
  } catch (const std::exception& e) {
    // tinygltf 2.7 throws on some malformed input (e.g. std::vector::at on an empty GLB buffer).
    throw AssetError(file.string() + ": not a valid glTF file: " + e.what());
  }
  // tinygltf 2.7 sometimes reports an error yet returns true, having replaced the bad part with a
  // default (a baseColorFactor of the wrong length becomes white): treat any error as fatal.
  // Warnings alone (e.g. a missing external image) are not, as long as the geometry is sound.
  if (!loaded || !error.empty()) {
    std::string message = file.string() + ": not a valid glTF file: " + (error.empty() ? "unknown error" : oneLine(error));
    if (!warning.empty()) message += " (warnings: " + oneLine(warning) + ")";
    throw AssetError(message);
  }
  return gltf;
}

}  // namespace gltf_internal

namespace {

using namespace gltf_internal;

class Loader : GltfReader {
 public:
  using GltfReader::GltfReader;

  Model load() {
    checkRequiredExtensions();
    walkNodes(sceneRoots(), [this](std::size_t index, const Imath::M44d& world, int) {
      const tinygltf::Node& node = gltf_.nodes[index];
      if (node.mesh >= 0 || node.mesh < -1) appendMesh(node.mesh, Transform::fromMatrix(world));
    });
    if (model_.meshes.empty()) {
      fail("contains no triangles: no node of the scene instances a mesh with a triangle primitive");
    }
    return std::move(model_);
  }

 private:
  void appendMesh(int meshIndex, const Transform& world) {
    if (meshIndex < 0 || std::size_t(meshIndex) >= gltf_.meshes.size()) {
      fail("mesh index " + std::to_string(meshIndex) + " is out of range (the file has " +
           std::to_string(gltf_.meshes.size()) + " meshes)");
    }
    const tinygltf::Mesh& mesh = gltf_.meshes[std::size_t(meshIndex)];
    for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
      appendPrimitive(std::size_t(meshIndex), p, world);
    }
  }

  void appendPrimitive(std::size_t meshIndex, std::size_t primitiveIndex, const Transform& world) {
    const tinygltf::Mesh& mesh = gltf_.meshes[meshIndex];
    const tinygltf::Primitive& primitive = mesh.primitives[primitiveIndex];
    const std::string where = primitiveLabel(meshIndex, primitiveIndex);
    const std::optional<int> surfaceMode = triangleMode(primitive, where);
    if (!surfaceMode) return;  // points and lines: nothing to shade as a surface
    const int mode = *surfaceMode;

    const auto position = primitive.attributes.find("POSITION");
    if (position == primitive.attributes.end()) fail(where + ": has no POSITION attribute");
    std::vector<Vec3f> positions = readPositions(position->second, where);
    std::vector<Vec3f> normals;
    if (const auto normal = primitive.attributes.find("NORMAL"); normal != primitive.attributes.end()) {
      normals = readNormals(normal->second, positions.size(), where);
    }
    std::vector<Vec2f> uvs = readUvs(primitive, positions.size(), where);
    std::vector<std::uint32_t> triangles = readTriangles(primitive, mode, positions.size(), where);

    TriangleMesh out;
    out.name = mesh.name.empty() ? "mesh " + std::to_string(meshIndex) : mesh.name;
    out.indices = std::move(triangles);
    if (out.indices.empty()) return;  // a strip or fan of fewer than three vertices
    if (world.mirrors) {
      // A mirroring transform turns counter-clockwise into clockwise; swap back (glTF spec, 3.7.4).
      for (std::size_t t = 0; t < out.indices.size(); t += 3) std::swap(out.indices[t + 1], out.indices[t + 2]);
    }

    out.uvs = std::move(uvs);
    out.positions.reserve(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) {
      const Vec3f p = world.point(positions[i]);
      if (!isFinite(p)) fail(where + ": position " + std::to_string(i) + " overflows after the node transform");
      out.positions.push_back(p);
    }
    out.normals.reserve(normals.size());
    for (const Vec3f& n : normals) {
      Vec3f transformed;
      if (!world.normalDirection(n, transformed)) {
        out.normals.clear();  // documented: no invented normals; the renderer uses geometric ones
        break;
      }
      out.normals.push_back(transformed);
    }
    out.material = readMaterial(primitive.material, where);
    model_.meshes.push_back(std::move(out));
  }

  Model model_;
};

}  // namespace

Model loadGltf(const std::filesystem::path& file) {
  const tinygltf::Model gltf = gltf_internal::readGltfFile(file);
  return Loader(file, gltf).load();
}

}  // namespace hf::model
