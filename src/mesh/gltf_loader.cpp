#include "mesh/gltf_loader.h"

#include "mesh/gltf_document.h"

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

namespace hf::mesh {
namespace gltf_document {
namespace {

constexpr std::array<unsigned char, 4> kGlbMagic{'g', 'l', 'T', 'F'};

std::uint32_t readLittleEndian32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

bool hasExtension(const fs::path& file, std::string_view extension) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == extension;
}

// What tinygltf's callbacks need: the policy, the folder URIs resolve against, the first refusal
// (tinygltf itself only says "File not found"), and the model being read.
struct UriContext {
  const AssetPolicy* policy = nullptr;
  fs::path folder;
  std::string refusal;
  const tinygltf::Model* model = nullptr;
};

// The mesh stage does not decode images: it keeps each image's file bytes as they are, for the
// renderer to read through OpenImageIO (faster loading, and hostile image bytes stay away from
// tinygltf's decoders). An image in a bufferView is checked against its buffer first: tinygltf 2.7
// hands over `byteLength` bytes from `byteOffset` without looking (a heap over-read the glTF fuzzer
// found).
bool keepEncodedImage(tinygltf::Image* image, const int index, std::string* error, std::string*, int, int,
                      const unsigned char* bytes, int size, void* user) {
  if (image->bufferView >= 0) {
    const tinygltf::Model& model = *static_cast<const UriContext*>(user)->model;
    const std::size_t viewIndex = std::size_t(image->bufferView);
    const tinygltf::BufferView* view = viewIndex < model.bufferViews.size() ? &model.bufferViews[viewIndex] : nullptr;
    const bool bufferKnown = view && view->buffer >= 0 && std::size_t(view->buffer) < model.buffers.size();
    const std::size_t bufferSize = bufferKnown ? model.buffers[std::size_t(view->buffer)].data.size() : 0;
    if (!bufferKnown || view->byteOffset > bufferSize || view->byteLength > bufferSize - view->byteOffset ||
        view->byteLength > std::size_t(std::numeric_limits<int>::max())) {
      *error += "image " + std::to_string(index) + ": bufferView " + std::to_string(image->bufferView) +
                (view ? " (bytes " + std::to_string(view->byteOffset) + " + " + std::to_string(view->byteLength) +
                            ") runs past the end of its buffer (" + std::to_string(bufferSize) + " bytes)"
                      : " is out of range") + "\n";
      return false;
    }
  }
  if (size > 0) image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

// tinygltf asks for "<uri>" and then "./<uri>" (it is given no base folder, so that it never looks
// in the working directory): both are resolved against the glTF's folder.
UriResolution resolveForTinygltf(const std::string& path, void* user) {
  auto* context = static_cast<UriContext*>(user);
  const std::string_view uri = std::string_view(path).substr(path.rfind("./", 0) == 0 ? 2 : 0);
  UriResolution resolution = resolveAssetUri(context->folder, uri, *context->policy);
  if (resolution.status == UriResolution::Status::Refused && context->refusal.empty()) context->refusal = resolution.reason;
  return resolution;
}

bool uriExists(const std::string& path, void* user) {
  return resolveForTinygltf(path, user).status == UriResolution::Status::Found;
}

// No expansion: tinygltf's own runs wordexp (~ and $VARIABLES) on the path.
std::string keepPath(const std::string& path, void*) { return path; }

bool readUri(std::vector<unsigned char>* out, std::string* error, const std::string& path, void* user) {
  const UriResolution resolution = resolveForTinygltf(path, user);
  if (resolution.status != UriResolution::Status::Found) {
    *error = resolution.reason;
    return false;
  }
  try {
    *out = readAssetFile(resolution.file, static_cast<UriContext*>(user)->policy->limits.assetBytes);
  } catch (const AssetError& e) {
    *error = e.what();
    auto* context = static_cast<UriContext*>(user);
    if (context->refusal.empty()) context->refusal = e.what();
    return false;
  }
  return true;
}

bool writeNothing(std::string* error, const std::string&, const std::vector<unsigned char>&, void*) {
  *error = "writing is not allowed";
  return false;
}

}  // namespace

void checkJsonShape(const fs::path& file, std::string_view json, const ResourceLimits& limits) {
  // One frame per open array or object: its key (objects) or element index (arrays), for naming
  // where a data: URI is ("buffers[2].uri").
  struct Frame {
    bool array = false;
    bool expectKey = false;
    std::size_t index = 0;
    std::string_view key;
  };
  std::vector<Frame> open;
  auto where = [&] {
    std::string path;
    for (const Frame& frame : open) {
      if (frame.array) path += "[" + std::to_string(frame.index) + "]";
      else if (!frame.key.empty()) path += (path.empty() ? "" : ".") + printableExcerpt(frame.key, 64);
    }
    return path.empty() ? std::string("the root") : printableExcerpt(path, 120);
  };
  // Values, counted as the separators and openings that start them (within one of the truth).
  std::size_t values = 1;
  auto countValue = [&](std::size_t at) {
    if (++values > kMaxGltfJsonValues) {
      throw AssetError(file.string() + ": its JSON holds more than " + std::to_string(kMaxGltfJsonValues) +
                       " values (at byte " + std::to_string(at) + ", inside " + where() + "); no glTF needs that many");
    }
  };
  for (std::size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (c == '"') {
      // A string: to the next quote that no backslash escapes (\uXXXX holds no quote or backslash).
      const std::size_t begin = i + 1;
      std::size_t end = begin;
      while (end < json.size() && json[end] != '"') end += json[end] == '\\' ? 2 : 1;
      const std::string_view text = json.substr(begin, std::min(end, json.size()) - begin);
      i = end;
      if (!open.empty() && !open.back().array && open.back().expectKey) {
        open.back().key = text;
        open.back().expectKey = false;
      } else if (text.rfind("data:", 0) == 0) {
        // base64: 4 characters for 3 bytes. Checked on the text, before anything decodes it.
        const std::size_t comma = text.find(',');
        const std::size_t payload = comma == std::string_view::npos ? 0 : comma + 1;
        const std::uint64_t encoded = text.size() - payload;
        std::uint64_t significant = encoded;  // without the '=' padding
        for (int pad = 0; pad < 2 && significant > 0 && text[payload + significant - 1] == '='; ++pad) --significant;
        const std::uint64_t decoded = significant / 4 * 3 + (significant % 4) * 3 / 4;
        if (decoded > limits.dataUriBytes) {
          throw AssetError(file.string() + ": " + where() + " is a data: uri of " + std::to_string(encoded) +
                           " base64 characters (about " + std::to_string(decoded) +
                           " bytes), over the data-uri-bytes limit; " + raiseLimitHint("data-uri-bytes", limits.dataUriBytes));
        }
      }
    } else if (c == '[' || c == '{') {
      if (open.size() >= kMaxGltfJsonDepth) {
        throw AssetError(file.string() + ": its JSON nests arrays and objects deeper than " +
                         std::to_string(kMaxGltfJsonDepth) + " levels (at byte " + std::to_string(i) + ", inside " + where() +
                         "); no glTF needs that many");
      }
      countValue(i);
      open.push_back({c == '[', c == '{', 0, {}});
    } else if (c == ']' || c == '}') {
      if (open.empty()) return;  // unbalanced: the JSON parser says so, at no risk
      open.pop_back();
    } else if (c == ',' && !open.empty()) {
      countValue(i);
      if (open.back().array) ++open.back().index;
      else open.back().expectKey = true;
    }
  }
}

tinygltf::Model readGltfFile(const fs::path& file, const AssetPolicy& policy) {
  // tinygltf takes sizes as unsigned int; glTF itself caps .glb files at 4 GiB.
  constexpr std::uint64_t kGltfMaxBytes = std::numeric_limits<std::uint32_t>::max();
  const std::vector<unsigned char> bytes = readAssetFile(file, std::min(policy.limits.assetBytes, kGltfMaxBytes));
  if (bytes.empty()) throw AssetError(file.string() + ": file is empty, not a glTF file");
  const bool binary = bytes.size() >= kGlbMagic.size() && std::equal(kGlbMagic.begin(), kGlbMagic.end(), bytes.begin());
  if (!binary && hasExtension(file, ".glb")) {
    throw AssetError(file.string() + ": not a binary glTF file (it does not start with the 'glTF' magic)");
  }
  std::string_view json(reinterpret_cast<const char*>(bytes.data()), bytes.size());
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
    const std::uint32_t jsonLength = readLittleEndian32(bytes.data() + 12);
    if (jsonLength > bytes.size() - 20) {
      throw AssetError(file.string() + ": truncated binary glTF: its JSON chunk declares " + std::to_string(jsonLength) +
                       " bytes but the file has " + std::to_string(bytes.size() - 20) + " after the header");
    }
    json = json.substr(20, jsonLength);
  }
  checkJsonShape(file, json, policy.limits);

  tinygltf::Model gltf;
  tinygltf::TinyGLTF reader;
  UriContext context{&policy, fs::absolute(file).parent_path(), {}, &gltf};
  reader.SetImageLoader(&keepEncodedImage, &context);
  reader.SetFsCallbacks({&uriExists, &keepPath, &readUri, &writeNothing, &context});
  std::string error, warning;
  bool loaded = false;
  try {
    const auto size = static_cast<unsigned int>(bytes.size());  // readAssetFile capped it at 4 GiB
    loaded = binary ? reader.LoadBinaryFromMemory(&gltf, &error, &warning, bytes.data(), size, "")
                    : reader.LoadASCIIFromString(&gltf, &error, &warning, reinterpret_cast<const char*>(bytes.data()),
                                                 size, "");
  } catch (const std::exception& e) {
    // tinygltf 2.7 throws on some malformed input (e.g. std::vector::at on an empty GLB buffer).
    throw AssetError(file.string() + ": not a valid glTF file: " + printableExcerpt(e.what()));
  }
  // A URI the policy refused is an error even where tinygltf only warns (an image).
  if (!context.refusal.empty()) throw AssetError(file.string() + ": " + context.refusal);
  // tinygltf 2.7 sometimes reports an error yet returns true, having replaced the bad part with a
  // default (a baseColorFactor of the wrong length becomes white): treat any error as fatal.
  // Warnings alone (e.g. a missing external image) are not, as long as the geometry is sound.
  // Its messages may quote the file (a whole data: uri): cut short, control bytes escaped.
  if (!loaded || !error.empty()) {
    std::string message = file.string() + ": not a valid glTF file: " +
                          (error.empty() ? "unknown error" : printableExcerpt(oneLine(error), 400));
    if (!warning.empty()) message += " (warnings: " + printableExcerpt(oneLine(warning), 400) + ")";
    throw AssetError(message);
  }
  return gltf;
}

}  // namespace gltf_document

namespace {

using namespace gltf_document;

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
      if (!isPlausiblePosition(p)) {
        fail(where + ": position " + std::to_string(i) +
             (isFinite(p) ? " " + implausibility(p) + " after the node transform" : " overflows after the node transform"));
      }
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

Model loadGltf(const std::filesystem::path& file, const AssetPolicy& policy) {
  const tinygltf::Model gltf = gltf_document::readGltfFile(file, policy);
  return Loader(file, gltf, policy).load();
}

}  // namespace hf::mesh
