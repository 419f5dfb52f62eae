// The glTF reading and validation shared by the mesh stage's loadGltf (gltf_loader.cpp, which
// defines readGltfFile and checkJsonShape) and the hand stage's loadSkinnedGltf (skinned_gltf.cpp).
// Include it only from .cpp files, never from a public header: it pulls in tinygltf, which each
// stage that includes it links privately.
#pragma once

#include "mesh/asset_policy.h"
#include "mesh/mesh.h"

// Debian ships tinygltf as a shared library: include the declarations only, never
// TINYGLTF_IMPLEMENTATION.
#include <tiny_gltf.h>

#include <Imath/ImathQuat.h>

#include <algorithm>
#include <cctype>
#include <memory>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <numeric>
#include <optional>
#include <limits>
#include <vector>

namespace hf::mesh::gltf_document {

namespace fs = std::filesystem;

// Extensions that change how geometry is stored: without them the accessors are unreadable, so a
// file that requires one must be rejected rather than misread.
inline constexpr std::array<std::string_view, 3> kUnsupportedGeometryExtensions{
    "KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_mesh_quantization"};

// tinygltf's messages end in newlines and sometimes hold several lines; fold them into one.
inline std::string oneLine(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

inline int componentSize(int componentType) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: return 8;
    default: return 0;
  }
}

inline const char* componentTypeName(int componentType) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_INT: return "INT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: return "DOUBLE";
    default: return "unknown component type";
  }
}

inline const char* typeName(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown type";
  }
}

inline int componentCount(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4:
    case TINYGLTF_TYPE_MAT2: return 4;
    case TINYGLTF_TYPE_MAT3: return 9;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

inline bool isFinite(const Vec3f& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Finite, and no coordinate beyond kMaxGltfCoordinate (what the later stages' arithmetic survives).
inline bool isPlausiblePosition(const Vec3f& v) {
  return isFinite(v) && std::abs(v.x) <= kMaxGltfCoordinate && std::abs(v.y) <= kMaxGltfCoordinate &&
         std::abs(v.z) <= kMaxGltfCoordinate;
}

// Why a position is refused ("is NaN or infinite", "has a coordinate beyond 1e6 m").
inline std::string implausibility(const Vec3f& v) {
  return isFinite(v) ? "has a coordinate beyond " + std::to_string(int(kMaxGltfCoordinate)) + " (metres)" : "is NaN or infinite";
}

// A node's world transform, affine, in Imath's row-vector convention (p' = p * linear + translation),
// with the normal transform precomputed.
struct Transform {
  Imath::M44d matrix;  // identity by default
  Imath::M33d normal;  // sign(det) * cofactor(linear part): the inverse transpose up to scale
  bool mirrors = false;  // determinant < 0: reverses triangle winding

  static Transform fromMatrix(const Imath::M44d& m) {
    Transform t;
    t.matrix = m;
    const Imath::V3d r0(m[0][0], m[0][1], m[0][2]);
    const Imath::V3d r1(m[1][0], m[1][1], m[1][2]);
    const Imath::V3d r2(m[2][0], m[2][1], m[2][2]);
    // The cofactor matrix is det * inverse-transpose, defined even for singular matrices (a node
    // scaled to zero, used to hide things), where inverse() would quietly return the identity.
    const Imath::V3d c0 = r1 % r2, c1 = r2 % r0, c2 = r0 % r1;
    const double det = r0 ^ c0;
    const double sign = det < 0.0 ? -1.0 : 1.0;
    t.normal = Imath::M33d(sign * c0.x, sign * c0.y, sign * c0.z, sign * c1.x, sign * c1.y, sign * c1.z,
                           sign * c2.x, sign * c2.y, sign * c2.z);
    t.mirrors = det < 0.0;
    return t;
  }

  Vec3f point(const Vec3f& p) const {
    const Imath::V3d q(p.x, p.y, p.z);
    const Imath::V3d out(q.x * matrix[0][0] + q.y * matrix[1][0] + q.z * matrix[2][0] + matrix[3][0],
                         q.x * matrix[0][1] + q.y * matrix[1][1] + q.z * matrix[2][1] + matrix[3][1],
                         q.x * matrix[0][2] + q.y * matrix[1][2] + q.z * matrix[2][2] + matrix[3][2]);
    return Vec3f(float(out.x), float(out.y), float(out.z));
  }

  // The transformed unit normal, or false when it has no direction left.
  bool normalDirection(const Vec3f& n, Vec3f& out) const {
    const Imath::V3d d = Imath::V3d(n.x, n.y, n.z) * normal;
    const double length = d.length();
    if (!(length > 0.0) || !std::isfinite(length)) return false;
    out = Vec3f(float(d.x / length), float(d.y / length), float(d.z / length));
    return isFinite(out);
  }
};

// Where an accessor's elements are, once every bound has been checked.
struct AccessorData {
  const unsigned char* first = nullptr;  // first byte of element 0
  std::size_t count = 0;
  std::size_t stride = 0;  // bytes from one element to the next
  int componentType = 0;
};

// Reads a .glb or .gltf file with tinygltf, with every check loadGltf documents for the file as a
// whole (missing, empty, truncated, not glTF, any tinygltf error) and the asset policy (the file
// and its URIs regular files within the policy's folders and sizes, the JSON's depth and data:
// uris checked before it is parsed). Throws AssetError.
tinygltf::Model readGltfFile(const fs::path& file, const AssetPolicy& policy);

// One linear pass over JSON text, without recursion, before any parser sees it: refuses nesting
// deeper than kMaxGltfJsonDepth, more than kMaxGltfJsonValues values, and any string "data:..."
// whose base64 would decode to more than limits.dataUriBytes, naming where it is (e.g.
// "buffers[0].uri"). Strings and their escapes are skipped as JSON defines them; malformed JSON is
// left to the parser. Throws AssetError.
void checkJsonShape(const fs::path& file, std::string_view json, const ResourceLimits& limits);

// Validated access to a parsed file: every failure throws AssetError(file + ": " + what).
class GltfReader {
 public:
  GltfReader(const fs::path& file, const tinygltf::Model& gltf, const AssetPolicy& policy)
      : file_(file), gltf_(gltf), policy_(policy) {}

  [[noreturn]] void fail(const std::string& what) const { throw AssetError(file_.string() + ": " + what); }

  // Rejects files that require an extension changing how geometry is stored.
  void checkRequiredExtensions() const {
    for (const std::string& required : gltf_.extensionsRequired) {
      if (std::find(kUnsupportedGeometryExtensions.begin(), kUnsupportedGeometryExtensions.end(), required) !=
          kUnsupportedGeometryExtensions.end()) {
        fail("requires the unsupported extension " + required);
      }
    }
  }

  // The root nodes of the scene loadGltf documents (default scene, scene 0, or every root node).
  std::vector<int> sceneRoots() const {
    if (!gltf_.scenes.empty()) {
      const int scene = gltf_.defaultScene < 0 ? 0 : gltf_.defaultScene;
      if (std::size_t(scene) >= gltf_.scenes.size()) {
        fail("default scene " + std::to_string(scene) + " is out of range (the file has " +
             std::to_string(gltf_.scenes.size()) + " scenes)");
      }
      return gltf_.scenes[std::size_t(scene)].nodes;
    }
    // No scenes: every node nobody lists as a child is a root.
    std::vector<char> isChild(gltf_.nodes.size(), 0);
    for (const tinygltf::Node& node : gltf_.nodes) {
      for (int child : node.children) {
        if (child >= 0 && std::size_t(child) < isChild.size()) isChild[std::size_t(child)] = 1;
      }
    }
    std::vector<int> roots;
    for (std::size_t i = 0; i < gltf_.nodes.size(); ++i) {
      if (!isChild[i]) roots.push_back(int(i));
    }
    return roots;
  }


  // Calls visit(node, world, parent) for every node of the scene (parent: the node index of its
  // parent, -1 for roots), depth first, children in file order; world is the node's world
  // transform (row vectors). Fails on out-of-range node indices and on a hierarchy that is not a tree.
  void walkNodes(const std::vector<int>& roots,
                 const std::function<void(std::size_t node, const Imath::M44d& world, int parent)>& visit) const {
    struct Pending {
      int node;
      int parent;
      Imath::M44d parentWorld;
    };
    std::vector<char> visited(gltf_.nodes.size(), 0);
    std::vector<Pending> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, -1, Imath::M44d()});
    while (!stack.empty()) {
      const Pending pending = stack.back();
      stack.pop_back();
      if (pending.node < 0 || std::size_t(pending.node) >= gltf_.nodes.size()) {
        fail("node index " + std::to_string(pending.node) + " is out of range (the file has " +
             std::to_string(gltf_.nodes.size()) + " nodes)");
      }
      const std::size_t index = std::size_t(pending.node);
      // Also guards against cycles and exponential instancing through shared children.
      if (visited[index]) {
        fail("node " + std::to_string(index) +
             " is reached twice: the node hierarchy must be a tree (a node has two parents or is its own "
             "ancestor)");
      }
      visited[index] = 1;

      const tinygltf::Node& node = gltf_.nodes[index];
      const Imath::M44d world = localMatrix(index) * pending.parentWorld;  // row vectors: local first
      visit(index, world, pending.parent);
      for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) {
        stack.push_back({*it, int(index), world});
      }
    }
  }

  // glTF stores matrices column-major for column vectors (p' = M p). Reading those 16 numbers
  // row by row gives M transposed, which is exactly the matrix for Imath's row vectors (p' = p M).
  Imath::M44d localMatrix(std::size_t index) const {
    const tinygltf::Node& node = gltf_.nodes[index];
    const std::string where = "node " + std::to_string(index) + (node.name.empty() ? "" : " '" + printableExcerpt(node.name) + "'");
    auto requireFinite = [&](const std::vector<double>& values, const char* property) {
      for (double v : values) {
        if (!std::isfinite(v)) fail(where + ": " + property + " is not finite");
      }
    };
    auto requireSize = [&](const std::vector<double>& values, std::size_t size, const char* property) {
      if (!values.empty() && values.size() != size) {
        fail(where + ": " + property + " has " + std::to_string(values.size()) + " numbers, expected " +
             std::to_string(size));
      }
    };
    requireSize(node.matrix, 16, "matrix");
    requireSize(node.translation, 3, "translation");
    requireSize(node.rotation, 4, "rotation");
    requireSize(node.scale, 3, "scale");
    requireFinite(node.matrix, "matrix");
    requireFinite(node.translation, "translation");
    requireFinite(node.rotation, "rotation");
    requireFinite(node.scale, "scale");

    if (!node.matrix.empty()) {
      const std::vector<double>& m = node.matrix;
      // The bottom row of a glTF (column-vector) matrix; anything but 0 0 0 1 is a projection.
      if (m[3] != 0.0 || m[7] != 0.0 || m[11] != 0.0 || m[15] != 1.0) {
        fail(where + ": matrix is not affine (its last row must be 0 0 0 1)");
      }
      return Imath::M44d(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], m[12], m[13],
                         m[14], m[15]);
    }

    // glTF: M = T * R * S for column vectors, so scale first; for row vectors that is S * R * T.
    Imath::M44d scale, rotation, translation;
    if (!node.scale.empty()) scale.setScale(Imath::V3d(node.scale[0], node.scale[1], node.scale[2]));
    if (!node.rotation.empty()) {
      // glTF quaternions are (x, y, z, w); Imath's constructor takes (w, x, y, z).
      Imath::Quatd q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
      const double length = q.length();
      if (!(length > 0.0) || !std::isfinite(length)) fail(where + ": rotation is a zero quaternion");
      q /= length;  // exporters round; the rotation must stay a rotation
      rotation = q.toMatrix44();
    }
    if (!node.translation.empty()) {
      translation.setTranslation(Imath::V3d(node.translation[0], node.translation[1], node.translation[2]));
    }
    return scale * rotation * translation;
  }

  // "mesh 3 'Hand' primitive 0", for messages.
  std::string primitiveLabel(std::size_t meshIndex, std::size_t primitiveIndex) const {
    const tinygltf::Mesh& mesh = gltf_.meshes[meshIndex];
    return "mesh " + std::to_string(meshIndex) + (mesh.name.empty() ? "" : " '" + printableExcerpt(mesh.name) + "'") + " primitive " +
           std::to_string(primitiveIndex);
  }

  // A primitive's mode when it is made of triangles (TRIANGLES when unset: tinygltf fills in the
  // default while parsing, -1 only comes from a hand-built model); nullopt for POINTS and LINE*,
  // which have no surface. Fails on an unknown mode.
  std::optional<int> triangleMode(const tinygltf::Primitive& primitive, const std::string& where) const {
    const int mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;
    switch (mode) {
      case TINYGLTF_MODE_POINTS:
      case TINYGLTF_MODE_LINE:
      case TINYGLTF_MODE_LINE_LOOP:
      case TINYGLTF_MODE_LINE_STRIP: return std::nullopt;
      case TINYGLTF_MODE_TRIANGLES:
      case TINYGLTF_MODE_TRIANGLE_STRIP:
      case TINYGLTF_MODE_TRIANGLE_FAN: return mode;
      default: fail(where + ": unknown primitive mode " + std::to_string(mode));
    }
  }

  // Turns the vertex order of a primitive into a triangle list, with the glTF spec's rules for
  // strips and fans (which keep every triangle counter-clockwise).
  std::vector<std::uint32_t> triangulate(int mode, std::vector<std::uint32_t> order, const std::string& where) const {
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (order.size() % 3 != 0) {
        fail(where + ": " + std::to_string(order.size()) + " vertices do not make whole triangles");
      }
      return order;
    }
    std::vector<std::uint32_t> triangles;
    if (order.size() < 3) return triangles;
    triangles.reserve((order.size() - 2) * 3);
    for (std::size_t i = 0; i + 2 < order.size(); ++i) {
      if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        const bool odd = (i % 2) != 0;
        triangles.insert(triangles.end(), {order[i], order[odd ? i + 2 : i + 1], order[odd ? i + 1 : i + 2]});
      } else {  // fan
        triangles.insert(triangles.end(), {order[i + 1], order[i + 2], order[0]});
      }
    }
    return triangles;
  }

  // Checks every bound of accessor `index` (tinygltf checks few of them) and returns where its
  // elements are.
  AccessorData accessorData(int index, const std::string& what, int expectedType) const {
    if (index < 0 || std::size_t(index) >= gltf_.accessors.size()) {
      fail(what + ": accessor index " + std::to_string(index) + " is out of range (the file has " +
           std::to_string(gltf_.accessors.size()) + " accessors)");
    }
    const tinygltf::Accessor& accessor = gltf_.accessors[std::size_t(index)];
    const std::string where = what + " (accessor " + std::to_string(index) + ")";
    if (accessor.sparse.isSparse) fail(where + ": sparse accessors are not supported");
    if (accessor.type != expectedType) {
      fail(where + ": has type " + typeName(accessor.type) + ", expected " + typeName(expectedType));
    }
    const std::size_t elementSize = std::size_t(componentSize(accessor.componentType)) *
                                    std::size_t(componentCount(accessor.type));
    if (elementSize == 0) fail(where + ": has an invalid component type");
    if (accessor.count == 0) fail(where + ": has no elements");
    if (accessor.bufferView < 0) {
      fail(where + ": has no bufferView (implicitly zero accessors are not supported)");
    }
    if (std::size_t(accessor.bufferView) >= gltf_.bufferViews.size()) {
      fail(where + ": bufferView " + std::to_string(accessor.bufferView) + " is out of range (the file has " +
           std::to_string(gltf_.bufferViews.size()) + " bufferViews)");
    }
    const tinygltf::BufferView& view = gltf_.bufferViews[std::size_t(accessor.bufferView)];
    const std::string viewName = "bufferView " + std::to_string(accessor.bufferView);
    if (view.buffer < 0 || std::size_t(view.buffer) >= gltf_.buffers.size()) {
      fail(where + ": " + viewName + " names buffer " + std::to_string(view.buffer) + ", out of range (the file has " +
           std::to_string(gltf_.buffers.size()) + " buffers)");
    }
    const std::vector<unsigned char>& buffer = gltf_.buffers[std::size_t(view.buffer)].data;
    // Written as subtractions so that hostile offsets cannot overflow.
    if (view.byteOffset > buffer.size() || view.byteLength > buffer.size() - view.byteOffset) {
      fail(where + ": " + viewName + " (bytes " + std::to_string(view.byteOffset) + " + " +
           std::to_string(view.byteLength) + ") runs past the end of buffer " + std::to_string(view.buffer) + " (" +
           std::to_string(buffer.size()) + " bytes)");
    }
    const std::size_t stride = view.byteStride != 0 ? view.byteStride : elementSize;
    if (stride < elementSize) {
      fail(where + ": byteStride " + std::to_string(stride) + " is smaller than its " + std::to_string(elementSize) +
           "-byte elements");
    }
    const bool fits = accessor.byteOffset <= view.byteLength &&
                      elementSize <= view.byteLength - accessor.byteOffset &&
                      accessor.count - 1 <= (view.byteLength - accessor.byteOffset - elementSize) / stride;
    if (!fits) {
      fail(where + ": " + std::to_string(accessor.count) + " elements of " + std::to_string(elementSize) +
           " bytes (stride " + std::to_string(stride) + ") from byte " + std::to_string(accessor.byteOffset) +
           " do not fit in " + viewName + " (" + std::to_string(view.byteLength) + " bytes)");
    }
    return {buffer.data() + view.byteOffset + accessor.byteOffset, accessor.count, stride, accessor.componentType};
  }

  std::vector<Vec3f> readVec3(int index, const std::string& what) const {
    const AccessorData data = accessorData(index, what, TINYGLTF_TYPE_VEC3);
    if (data.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) {
      fail(what + " (accessor " + std::to_string(index) + "): has component type " +
           componentTypeName(data.componentType) + ", expected FLOAT (quantized attributes are not supported)");
    }
    std::vector<Vec3f> values(data.count);
    for (std::size_t i = 0; i < data.count; ++i) {
      float xyz[3];
      std::memcpy(xyz, data.first + i * data.stride, sizeof xyz);  // glTF data need not be aligned for us
      values[i] = Vec3f(xyz[0], xyz[1], xyz[2]);
    }
    return values;
  }

  // A primitive's POSITION (plausible: finite and within kMaxGltfCoordinate; addressable by 32-bit
  // indices after `alreadyUsed` vertices).
  std::vector<Vec3f> readPositions(int accessor, const std::string& where, std::size_t alreadyUsed = 0) const {
    std::vector<Vec3f> positions = readVec3(accessor, where + " POSITION");
    if (positions.size() > std::numeric_limits<std::uint32_t>::max() - alreadyUsed) {
      fail(where + ": has more vertices than 32-bit indices can address");
    }
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if (!isPlausiblePosition(positions[i])) {
        fail(where + " POSITION (accessor " + std::to_string(accessor) + "): position " + std::to_string(i) + " " +
             implausibility(positions[i]));
      }
    }
    return positions;
  }

  // A primitive's NORMAL: one finite normal per position.
  std::vector<Vec3f> readNormals(int accessor, std::size_t positionCount, const std::string& where) const {
    std::vector<Vec3f> normals = readVec3(accessor, where + " NORMAL");
    if (normals.size() != positionCount) {
      fail(where + ": has " + std::to_string(normals.size()) + " normals for " + std::to_string(positionCount) + " positions");
    }
    for (std::size_t i = 0; i < normals.size(); ++i) {
      if (!isFinite(normals[i])) fail(where + ": normal " + std::to_string(i) + " is NaN or infinite");
    }
    return normals;
  }

  // A primitive's triangle list: its indices (each checked against the positions) or, without
  // them, the vertices in order, triangulated for its mode.
  std::vector<std::uint32_t> readTriangles(const tinygltf::Primitive& primitive, int mode, std::size_t positionCount,
                                           const std::string& where) const {
    std::vector<std::uint32_t> order;
    if (primitive.indices >= 0 || primitive.indices < -1) {
      order = readIndices(primitive.indices, where + " indices");
      for (std::size_t i = 0; i < order.size(); ++i) {
        // The value itself is not shown: it is the buffer's bytes, and a buffer is not the user's text.
        if (order[i] >= positionCount) {
          fail(where + " indices (accessor " + std::to_string(primitive.indices) + "): index " + std::to_string(i) +
               " is out of range of its " + std::to_string(positionCount) + " positions");
        }
      }
    } else {
      order.resize(positionCount);
      std::iota(order.begin(), order.end(), 0u);
    }
    return triangulate(mode, std::move(order), where);
  }

  std::vector<std::uint32_t> readIndices(int index, const std::string& what) const {
    const AccessorData data = accessorData(index, what, TINYGLTF_TYPE_SCALAR);
    std::vector<std::uint32_t> values(data.count);
    for (std::size_t i = 0; i < data.count; ++i) {
      const unsigned char* element = data.first + i * data.stride;
      switch (data.componentType) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: values[i] = *element; break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          std::uint16_t v;
          std::memcpy(&v, element, sizeof v);
          values[i] = v;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: std::memcpy(&values[i], element, sizeof values[i]); break;
        default:
          fail(what + " (accessor " + std::to_string(index) + "): has component type " +
               componentTypeName(data.componentType) +
               ", expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
      }
    }
    return values;
  }

  Material readMaterial(int index, const std::string& where) const {
    if (index == -1) return Material{};
    if (index < 0 || std::size_t(index) >= gltf_.materials.size()) {
      fail(where + ": material index " + std::to_string(index) + " is out of range (the file has " +
           std::to_string(gltf_.materials.size()) + " materials)");
    }
    // tinygltf starts from glTF's defaults (1, 1, 1, 1 / 1 / 1, OPAQUE, cutoff 0.5, normal scale 1)
    // for what the file leaves out.
    const tinygltf::Material& gltfMaterial = gltf_.materials[std::size_t(index)];
    const tinygltf::PbrMetallicRoughness& pbr = gltfMaterial.pbrMetallicRoughness;
    const std::string name =
        "material " + std::to_string(index) + (gltfMaterial.name.empty() ? "" : " '" + printableExcerpt(gltfMaterial.name) + "'");
    if (pbr.baseColorFactor.size() != 4) {
      fail(name + ": baseColorFactor has " + std::to_string(pbr.baseColorFactor.size()) + " numbers, expected 4");
    }
    auto factor = [&](double value, const char* property) {
      if (!std::isfinite(value)) fail(name + ": " + property + " is not finite");
      return float(std::clamp(value, 0.0, 1.0));
    };
    Material material;
    material.name = gltfMaterial.name;
    material.baseColor = Color3f(factor(pbr.baseColorFactor[0], "baseColorFactor"),
                                 factor(pbr.baseColorFactor[1], "baseColorFactor"),
                                 factor(pbr.baseColorFactor[2], "baseColorFactor"));
    material.metallic = factor(pbr.metallicFactor, "metallicFactor");
    material.roughness = factor(pbr.roughnessFactor, "roughnessFactor");
    material.alpha = factor(pbr.baseColorFactor[3], "baseColorFactor");
    if (pbr.baseColorTexture.index != -1) {
      material.baseColorTexture = textureImage(pbr.baseColorTexture.index, name + " baseColorTexture");
    }
    if (gltfMaterial.normalTexture.index != -1) {
      material.normalTexture = textureImage(gltfMaterial.normalTexture.index, name + " normalTexture");
      if (pbr.baseColorTexture.index != -1 && gltfMaterial.normalTexture.texCoord != pbr.baseColorTexture.texCoord) {
        fail(name + ": normalTexture uses TEXCOORD_" + std::to_string(gltfMaterial.normalTexture.texCoord) +
             " and baseColorTexture TEXCOORD_" + std::to_string(pbr.baseColorTexture.texCoord) +
             "; handfactory needs one texture coordinate set per material");
      }
      if (!std::isfinite(gltfMaterial.normalTexture.scale)) fail(name + ": normalTexture.scale is not finite");
      material.normalScale = float(gltfMaterial.normalTexture.scale);
    }
    // BLEND is read as MASK at 0.5 whatever alphaCutoff says (glTF ignores alphaCutoff outside MASK).
    if (gltfMaterial.alphaMode == "MASK" || gltfMaterial.alphaMode == "BLEND") {
      material.alphaMode = AlphaMode::Mask;
      material.alphaCutoff = 0.5f;
      if (gltfMaterial.alphaMode == "MASK") {
        if (!std::isfinite(gltfMaterial.alphaCutoff) || gltfMaterial.alphaCutoff < 0) {
          fail(name + ": alphaCutoff must be a number >= 0");
        }
        material.alphaCutoff = float(gltfMaterial.alphaCutoff);
      }
    } else if (gltfMaterial.alphaMode != "OPAQUE" && !gltfMaterial.alphaMode.empty()) {
      fail(name + ": alphaMode '" + gltfMaterial.alphaMode + "' is not OPAQUE, MASK or BLEND");
    }
    return material;
  }

  // The TEXCOORD set a primitive's material samples its textures with: its baseColorTexture's, else
  // its normalTexture's (readMaterial refuses the two differing), 0 without either.
  int materialTexCoord(int materialIndex) const {
    if (materialIndex < 0 || std::size_t(materialIndex) >= gltf_.materials.size()) return 0;
    const tinygltf::Material& material = gltf_.materials[std::size_t(materialIndex)];
    const tinygltf::TextureInfo& info = material.pbrMetallicRoughness.baseColorTexture;
    if (info.index != -1) return info.texCoord;
    return material.normalTexture.index == -1 ? 0 : material.normalTexture.texCoord;
  }

  // A primitive's texture coordinates for its material: TEXCOORD_n (FLOAT, or normalized
  // UNSIGNED_BYTE / UNSIGNED_SHORT VEC2), one per position; empty when the primitive has none.
  std::vector<Vec2f> readUvs(const tinygltf::Primitive& primitive, std::size_t positionCount, const std::string& where) const {
    const int set = materialTexCoord(primitive.material);
    const std::string attribute = "TEXCOORD_" + std::to_string(set);
    const auto it = primitive.attributes.find(attribute);
    if (it == primitive.attributes.end()) {
      if (set != 0) fail(where + ": its material's textures use " + attribute + ", which the primitive lacks");
      return {};
    }
    const std::string what = where + " " + attribute;
    const AccessorData data = accessorData(it->second, what, TINYGLTF_TYPE_VEC2);
    if (data.count != positionCount) {
      fail(where + ": has " + std::to_string(data.count) + " " + attribute + " elements for " +
           std::to_string(positionCount) + " positions");
    }
    const tinygltf::Accessor& accessor = gltf_.accessors[std::size_t(it->second)];
    std::vector<Vec2f> uvs(data.count);
    for (std::size_t i = 0; i < data.count; ++i) {
      const unsigned char* element = data.first + i * data.stride;
      float uv[2];
      switch (data.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: std::memcpy(uv, element, sizeof uv); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
          if (!accessor.normalized) fail(what + ": UNSIGNED_BYTE texture coordinates must be normalized");
          for (int k = 0; k < 2; ++k) uv[k] = float(element[k]) / 255.0f;
          break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          if (!accessor.normalized) fail(what + ": UNSIGNED_SHORT texture coordinates must be normalized");
          std::uint16_t v[2];
          std::memcpy(v, element, sizeof v);
          for (int k = 0; k < 2; ++k) uv[k] = float(v[k]) / 65535.0f;
          break;
        }
        default:
          fail(what + ": has component type " + componentTypeName(data.componentType) +
               ", expected FLOAT, or normalized UNSIGNED_BYTE or UNSIGNED_SHORT");
      }
      if (!std::isfinite(uv[0]) || !std::isfinite(uv[1])) fail(what + ": element " + std::to_string(i) + " is NaN or infinite");
      uvs[i] = Vec2f(uv[0], uv[1]);
    }
    return uvs;
  }

  // glTF texture `index`'s image, still encoded, shared by every material that uses it.
  std::shared_ptr<const TextureImage> textureImage(int index, const std::string& what) const {
    if (index < 0 || std::size_t(index) >= gltf_.textures.size()) {
      fail(what + ": texture index " + std::to_string(index) + " is out of range (the file has " +
           std::to_string(gltf_.textures.size()) + " textures)");
    }
    const int source = gltf_.textures[std::size_t(index)].source;
    if (source < 0 || std::size_t(source) >= gltf_.images.size()) {
      fail(what + ": texture " + std::to_string(index) + " has no image source the file holds (source " +
           std::to_string(source) + ", the file has " + std::to_string(gltf_.images.size()) + " images)");
    }
    if (images_.empty()) images_.resize(gltf_.images.size());
    std::shared_ptr<const TextureImage>& cached = images_[std::size_t(source)];
    if (cached) return cached;
    const tinygltf::Image& image = gltf_.images[std::size_t(source)];
    auto out = std::make_shared<TextureImage>();
    const bool external = !image.uri.empty() && image.uri.rfind("data:", 0) != 0;
    out->name = !image.uri.empty() && external ? image.uri : !image.name.empty() ? image.name : "image " + std::to_string(source);
    if (external) out->file = file_.parent_path() / decodeUri(image.uri);
    out->mimeType = image.mimeType;
    out->encoded = image.image;  // the raw bytes, kept by readGltfFile's image callback
    if (out->encoded.empty()) {
      fail(what + ": image '" + printableExcerpt(out->name) + "' could not be read" +
           (external ? " (" + printableExcerpt(out->file.string()) + ")" : ""));
    }
    // Refused from the header, before anything allocates its pixels (the renderer checks again,
    // through OpenImageIO, for formats this does not read).
    if (const std::optional<ImageExtent> extent = imageHeaderExtent(out->encoded)) {
      const std::string excess = imagePixelsExcess(extent->width, extent->height, policy_.limits);
      if (!excess.empty()) fail(what + ": image " + std::to_string(source) + " '" + printableExcerpt(out->name) + "': " + excess);
    }
    cached = std::move(out);
    return cached;
  }

  // glTF uris are percent-encoded ("my%20hand.png").
  static std::string decodeUri(const std::string& uri) {
    std::string out;
    for (std::size_t i = 0; i < uri.size(); ++i) {
      if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
          std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
        out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
        i += 2;
      } else {
        out += uri[i];
      }
    }
    return out;
  }

 protected:
  const fs::path& file_;
  const tinygltf::Model& gltf_;
  const AssetPolicy& policy_;
  mutable std::vector<std::shared_ptr<const TextureImage>> images_;  // by glTF image index
};

}  // namespace hf::mesh::gltf_document
