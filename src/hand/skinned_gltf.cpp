#include "hand/skinned_gltf.h"

#include "mesh/gltf_document.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

namespace hf::hand {
namespace {

using namespace mesh::gltf_document;

Mat44f toFloat(const Imath::M44d& m) {
  Mat44f out;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out[r][c] = float(m[r][c]);
  }
  return out;
}

bool isFinite(const Imath::M44d& m) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(m[r][c])) return false;
    }
  }
  return true;
}

std::string nodeLabel(const tinygltf::Model& gltf, std::size_t node) {
  const std::string& name = gltf.nodes[node].name;
  std::string label = "node " + std::to_string(node);
  if (!name.empty()) {
    label += " '";
    label += mesh::printableExcerpt(name);
    label += "'";
  }
  return label;
}

class SkinLoader : GltfReader {
 public:
  using GltfReader::GltfReader;

  SkinnedHand load() {
    checkRequiredExtensions();
    if (gltf_.skins.empty()) fail("has no skin: a HAND file must be a skinned mesh (glTF skins)");
    if (gltf_.skins.size() > 1) {
      fail("has " + std::to_string(gltf_.skins.size()) + " skins; a HAND file must have one");
    }

    const std::size_t nodeCount = gltf_.nodes.size();
    world_.assign(nodeCount, Imath::M44d());
    parent_.assign(nodeCount, -1);
    inScene_.assign(nodeCount, 0);
    std::vector<std::size_t> skinnedNodes;
    walkNodes(sceneRoots(), [&](std::size_t index, const Imath::M44d& world, int parent) {
      world_[index] = world;
      parent_[index] = parent;
      inScene_[index] = 1;
      const tinygltf::Node& node = gltf_.nodes[index];
      if (node.skin < -1 || node.skin > 0) {
        fail(nodeLabel(gltf_, index) + ": skin index " + std::to_string(node.skin) + " is out of range (the file has " +
             std::to_string(gltf_.skins.size()) + " skin)");
      }
      const bool hasMesh = node.mesh >= 0 || node.mesh < -1;
      if (hasMesh && node.skin == 0) {
        skinnedNodes.push_back(index);
      } else if (hasMesh) {
        hand_.messages.push_back(nodeLabel(gltf_, index) + " has a mesh without a skin; it is ignored");
      }
    });
    if (skinnedNodes.empty()) {
      fail("has a skin but no node of the scene instances a mesh with it: a HAND file must be a skinned mesh");
    }

    hand_.meshWorld = toFloat(world_[skinnedNodes.front()]);
    readJoints(world_[skinnedNodes.front()]);
    for (std::size_t node : skinnedNodes) {
      if (!(toFloat(world_[node]).equalWithRelError(hand_.meshWorld, 1e-5f))) {
        hand_.messages.push_back(nodeLabel(gltf_, node) +
                                 " instances the skin with a different transform from the first skinned node; "
                                 "the joints' bind pose follows the first");
      }
      appendMesh(node);
    }
    if (hand_.mesh.indices.empty()) fail("its skinned mesh has no triangles");
    if (droppedNormals_) hand_.mesh.normals.clear();
    if (droppedUvs_) {
      if (sawUvs_) hand_.messages.push_back("some skinned primitives have no texture coordinates; the merged mesh is left without them");
      hand_.mesh.uvs.clear();
    }
    return std::move(hand_);
  }

 private:
  void readJoints(const Imath::M44d& meshWorld) {
    const tinygltf::Skin& skin = gltf_.skins[0];
    const std::string where = "skin 0" + (skin.name.empty() ? std::string() : " '" + mesh::printableExcerpt(skin.name) + "'");
    if (skin.joints.empty()) fail(where + ": has no joints");
    if (skin.joints.size() > std::numeric_limits<std::uint16_t>::max()) fail(where + ": has too many joints");
    std::vector<int> jointOfNode(gltf_.nodes.size(), -1);
    for (std::size_t j = 0; j < skin.joints.size(); ++j) {
      const int node = skin.joints[j];
      if (node < 0 || std::size_t(node) >= gltf_.nodes.size()) {
        fail(where + ": joint " + std::to_string(j) + " names node " + std::to_string(node) +
             ", out of range (the file has " + std::to_string(gltf_.nodes.size()) + " nodes)");
      }
      if (jointOfNode[std::size_t(node)] >= 0) {
        fail(where + ": " + nodeLabel(gltf_, std::size_t(node)) + " is listed twice among its joints");
      }
      if (!inScene_[std::size_t(node)]) {
        fail(where + ": joint " + nodeLabel(gltf_, std::size_t(node)) + " is not in the scene");
      }
      jointOfNode[std::size_t(node)] = int(j);
    }

    std::vector<Imath::M44d> inverseBind(skin.joints.size());
    const bool hasInverseBind = skin.inverseBindMatrices >= 0 || skin.inverseBindMatrices < -1;
    if (hasInverseBind) {
      const std::string what = where + " inverseBindMatrices";
      const AccessorData data = accessorData(skin.inverseBindMatrices, what, TINYGLTF_TYPE_MAT4);
      if (data.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT) {
        fail(what + ": has component type " + componentTypeName(data.componentType) + ", expected FLOAT");
      }
      if (data.count < skin.joints.size()) {
        fail(what + ": has " + std::to_string(data.count) + " matrices for " + std::to_string(skin.joints.size()) +
             " joints");
      }
      for (std::size_t j = 0; j < skin.joints.size(); ++j) {
        float m[16];
        std::memcpy(m, data.first + j * data.stride, sizeof m);
        // glTF's column-major column-vector matrix, read in file order: the row-vector matrix.
        inverseBind[j] = Imath::M44d(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], m[12],
                                     m[13], m[14], m[15]);
      }
    } else {
      hand_.messages.push_back(where +
                               " has no inverseBindMatrices: the joints' node transforms are taken as the bind pose");
    }

    hand_.joints.resize(skin.joints.size());
    for (std::size_t j = 0; j < skin.joints.size(); ++j) {
      const std::size_t node = std::size_t(skin.joints[j]);
      SkinJoint& joint = hand_.joints[j];
      joint.name = gltf_.nodes[node].name;
      joint.node = int(node);
      for (int up = parent_[node]; up >= 0; up = parent_[std::size_t(up)]) {
        if (jointOfNode[std::size_t(up)] >= 0) {
          joint.parent = jointOfNode[std::size_t(up)];
          break;
        }
      }
      if (!isFinite(world_[node])) fail(nodeLabel(gltf_, node) + ": world transform is not finite");
      const Vec3f nodeOrigin{float(world_[node][3][0]), float(world_[node][3][1]), float(world_[node][3][2])};
      if (!isPlausiblePosition(nodeOrigin)) fail(nodeLabel(gltf_, node) + ": its world position " + implausibility(nodeOrigin));
      joint.nodeWorld = toFloat(world_[node]);
      Imath::M44d bind = world_[node];
      if (hasInverseBind) {
        const Imath::M44d& m = inverseBind[j];
        const std::string label = where + " inverse bind matrix " + std::to_string(j) + " (" + nodeLabel(gltf_, node) + ")";
        if (!isFinite(m)) fail(label + " is not finite");
        if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0) {
          fail(label + " is not affine (its last row must be 0 0 0 1)");
        }
        const Imath::V3d r0(m[0][0], m[0][1], m[0][2]), r1(m[1][0], m[1][1], m[1][2]), r2(m[2][0], m[2][1], m[2][2]);
        const double scale = r0.length() * r1.length() * r2.length();
        const double det = r0 ^ (r1 % r2);
        if (!(scale > 0.0) || !(std::abs(det) > 1e-9 * scale)) fail(label + " is singular");
        bind = m.inverse() * meshWorld;  // joint-local -> mesh-local -> world
        joint.inverseBind = toFloat(m);
      }
      if (!isFinite(bind)) fail(nodeLabel(gltf_, node) + ": bind transform is not finite");
      const Vec3f bindOrigin{float(bind[3][0]), float(bind[3][1]), float(bind[3][2])};
      if (!isPlausiblePosition(bindOrigin)) fail(nodeLabel(gltf_, node) + ": its bind position " + implausibility(bindOrigin));
      joint.bindWorld = toFloat(bind);
      if (hasNonUniformScale(joint.bindWorld)) {
        fail("non-uniform scale in the joint chain at node '" + mesh::printableExcerpt(joint.name) + "' (node " + std::to_string(node) +
             "): joints must be rotated, translated and uniformly scaled only");
      }
    }
  }

  void appendMesh(std::size_t nodeIndex) {
    const int meshIndex = gltf_.nodes[nodeIndex].mesh;
    if (meshIndex < 0 || std::size_t(meshIndex) >= gltf_.meshes.size()) {
      fail("mesh index " + std::to_string(meshIndex) + " is out of range (the file has " +
           std::to_string(gltf_.meshes.size()) + " meshes)");
    }
    const Transform world = Transform::fromMatrix(world_[nodeIndex]);
    const tinygltf::Mesh& mesh = gltf_.meshes[std::size_t(meshIndex)];
    if (hand_.mesh.name.empty()) hand_.mesh.name = mesh.name.empty() ? "mesh " + std::to_string(meshIndex) : mesh.name;
    for (std::size_t p = 0; p < mesh.primitives.size(); ++p) appendPrimitive(std::size_t(meshIndex), p, world);
  }

  void appendPrimitive(std::size_t meshIndex, std::size_t primitiveIndex, const Transform& world) {
    const tinygltf::Mesh& mesh = gltf_.meshes[meshIndex];
    const tinygltf::Primitive& primitive = mesh.primitives[primitiveIndex];
    const std::string where = primitiveLabel(meshIndex, primitiveIndex);
    const std::optional<int> surfaceMode = triangleMode(primitive, where);
    if (!surfaceMode) return;  // points and lines: nothing to skin as a surface
    const int mode = *surfaceMode;
    auto attribute = [&](const char* name) {
      const auto it = primitive.attributes.find(name);
      return it == primitive.attributes.end() ? -1 : it->second;
    };
    const int positionAccessor = attribute("POSITION");
    if (positionAccessor < 0) fail(where + ": has no POSITION attribute");
    const int jointsAccessor = attribute("JOINTS_0");
    const int weightsAccessor = attribute("WEIGHTS_0");
    if (jointsAccessor < 0) fail(where + ": has no JOINTS_0 attribute; every primitive of a skinned mesh needs one");
    if (weightsAccessor < 0) fail(where + ": has no WEIGHTS_0 attribute; every primitive of a skinned mesh needs one");
    if ((attribute("JOINTS_1") >= 0 || attribute("WEIGHTS_1") >= 0) && !warnedExtraInfluences_) {
      warnedExtraInfluences_ = true;
      hand_.messages.push_back(where + " has JOINTS_1/WEIGHTS_1; only the first four influences are used");
    }

    const std::vector<Vec3f> positions = readPositions(positionAccessor, where, hand_.mesh.positions.size());
    std::vector<Vec3f> normals;
    if (const int normalAccessor = attribute("NORMAL"); normalAccessor >= 0) {
      normals = readNormals(normalAccessor, positions.size(), where);
    } else if (!droppedNormals_) {
      droppedNormals_ = true;
      hand_.messages.push_back(where + " has no normals; the skinned mesh is left without normals");
    }
    const std::vector<Vec2f> uvs = readUvs(primitive, positions.size(), where);
    droppedUvs_ = droppedUvs_ || uvs.empty();
    sawUvs_ = sawUvs_ || !uvs.empty();
    const std::vector<std::array<std::uint32_t, 4>> joints = readJointIndices(jointsAccessor, where + " JOINTS_0");
    const std::vector<std::array<float, 4>> weights = readWeights(weightsAccessor, where + " WEIGHTS_0");
    if (joints.size() != positions.size() || weights.size() != positions.size()) {
      fail(where + ": has " + std::to_string(joints.size()) + " JOINTS_0 and " + std::to_string(weights.size()) +
           " WEIGHTS_0 elements for " + std::to_string(positions.size()) + " positions");
    }

    std::vector<std::uint32_t> triangles = readTriangles(primitive, mode, positions.size(), where);
    if (triangles.empty()) return;
    if (world.mirrors) {
      for (std::size_t t = 0; t < triangles.size(); t += 3) std::swap(triangles[t + 1], triangles[t + 2]);
    }

    const std::size_t jointCount = hand_.joints.size();
    const auto base = std::uint32_t(hand_.mesh.positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i) {
      std::array<std::uint16_t, 4> vj{};
      std::array<float, 4> vw{};
      double sum = 0.0;
      for (int k = 0; k < 4; ++k) {
        // The value itself is not shown: it is the buffer's bytes.
        if (joints[i][std::size_t(k)] >= jointCount) {
          fail(where + ": vertex " + std::to_string(i) + " has a joint index out of range (the skin has " +
               std::to_string(jointCount) + " joints)");
        }
        const float w = weights[i][std::size_t(k)];
        if (!std::isfinite(w)) fail(where + ": vertex " + std::to_string(i) + " has a NaN or infinite weight");
        if (w < 0.0f) fail(where + ": vertex " + std::to_string(i) + " has a negative weight");
        vj[std::size_t(k)] = std::uint16_t(joints[i][std::size_t(k)]);
        vw[std::size_t(k)] = w;
        sum += w;
      }
      if (sum > 0.0) {
        for (float& w : vw) w = float(w / sum);
      } else {
        vj = {0, 0, 0, 0};
        vw = {1.0f, 0.0f, 0.0f, 0.0f};
        hand_.unweightedVertices.push_back(base + static_cast<std::uint32_t>(i));
      }
      hand_.vertexJoints.push_back(vj);
      hand_.vertexWeights.push_back(vw);

      const Vec3f p = world.point(positions[i]);
      if (!isPlausiblePosition(p)) {
        fail(where + ": position " + std::to_string(i) +
             (mesh::gltf_document::isFinite(p) ? " " + implausibility(p) + " after the node transform" : " overflows after the node transform"));
      }
      hand_.mesh.positions.push_back(p);
      if (!droppedUvs_) hand_.mesh.uvs.push_back(uvs[i]);
      if (!droppedNormals_) {
        Vec3f n;
        if (world.normalDirection(normals[i], n)) {
          hand_.mesh.normals.push_back(n);
        } else {
          droppedNormals_ = true;
          hand_.messages.push_back(where + ": a normal cannot be normalised; the skinned mesh is left without normals");
        }
      }
    }
    for (std::uint32_t index : triangles) hand_.mesh.indices.push_back(base + index);

    const mesh::Material material = readMaterial(primitive.material, where);
    if (!haveMaterial_) {
      hand_.mesh.material = material;
      haveMaterial_ = true;
    } else if (const mesh::Material& first = hand_.mesh.material;
               material.baseColor != first.baseColor || material.alpha != first.alpha ||
               material.metallic != first.metallic || material.roughness != first.roughness ||
               material.baseColorTexture != first.baseColorTexture || material.normalTexture != first.normalTexture ||
               material.normalScale != first.normalScale || material.alphaMode != first.alphaMode ||
               material.alphaCutoff != first.alphaCutoff) {
      if (!warnedMaterial_) {
        hand_.messages.push_back(where + " has a different material; the merged mesh uses the first primitive's");
      }
      warnedMaterial_ = true;
    }
  }

  std::vector<std::array<std::uint32_t, 4>> readJointIndices(int index, const std::string& what) const {
    const AccessorData data = accessorData(index, what, TINYGLTF_TYPE_VEC4);
    std::vector<std::array<std::uint32_t, 4>> values(data.count);
    for (std::size_t i = 0; i < data.count; ++i) {
      const unsigned char* element = data.first + i * data.stride;
      for (std::size_t k = 0; k < 4; ++k) {
        switch (data.componentType) {
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: values[i][k] = element[k]; break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t v;
            std::memcpy(&v, element + 2 * k, sizeof v);
            values[i][k] = v;
            break;
          }
          default:
            fail(what + " (accessor " + std::to_string(index) + "): has component type " +
                 componentTypeName(data.componentType) + ", expected UNSIGNED_BYTE or UNSIGNED_SHORT");
        }
      }
    }
    return values;
  }

  std::vector<std::array<float, 4>> readWeights(int index, const std::string& what) const {
    const AccessorData data = accessorData(index, what, TINYGLTF_TYPE_VEC4);
    std::vector<std::array<float, 4>> values(data.count);
    for (std::size_t i = 0; i < data.count; ++i) {
      const unsigned char* element = data.first + i * data.stride;
      for (std::size_t k = 0; k < 4; ++k) {
        switch (data.componentType) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT: std::memcpy(&values[i][k], element + 4 * k, sizeof(float)); break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: values[i][k] = float(element[k]) / 255.0f; break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t v;
            std::memcpy(&v, element + 2 * k, sizeof v);
            values[i][k] = float(v) / 65535.0f;
            break;
          }
          default:
            fail(what + " (accessor " + std::to_string(index) + "): has component type " +
                 componentTypeName(data.componentType) +
                 ", expected FLOAT or normalized UNSIGNED_BYTE or UNSIGNED_SHORT");
        }
      }
    }
    return values;
  }

  std::vector<Imath::M44d> world_;
  std::vector<int> parent_;
  std::vector<char> inScene_;
  SkinnedHand hand_;
  bool droppedNormals_ = false;
  bool droppedUvs_ = false;     // some primitive has no texture coordinates: the merged mesh has none
  bool sawUvs_ = false;
  bool haveMaterial_ = false;
  bool warnedMaterial_ = false;
  bool warnedExtraInfluences_ = false;
};

// ---- names ----

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return out;
}

bool consumePrefix(std::string_view& s, std::string_view prefix) {
  if (s.substr(0, prefix.size()) != prefix) return false;
  s.remove_prefix(prefix.size());
  return true;
}

constexpr std::array<std::string_view, 5> kWebXrFingers = {"thumb", "index-finger", "middle-finger", "ring-finger",
                                                            "pinky-finger"};
constexpr std::array<std::string_view, 5> kMixamoFingers = {"thumb", "index", "middle", "ring", "pinky"};

std::optional<StandardJoint> webXrName(std::string_view name) {
  if (name == "wrist") return StandardJoint{RigRole::Wrist, script::Finger::Index, std::nullopt};
  for (std::size_t f = 0; f < kWebXrFingers.size(); ++f) {
    std::string_view rest = name;
    if (!consumePrefix(rest, kWebXrFingers[f]) || !consumePrefix(rest, "-")) continue;
    const auto finger = script::Finger(f);
    const bool thumb = finger == script::Finger::Thumb;
    std::optional<RigRole> role;
    if (rest == "metacarpal") role = thumb ? RigRole::Knuckle1 : RigRole::Metacarpal;
    else if (rest == "phalanx-proximal") role = thumb ? RigRole::Knuckle2 : RigRole::Knuckle1;
    else if (rest == "phalanx-intermediate" && !thumb) role = RigRole::Knuckle2;
    else if (rest == "phalanx-distal") role = RigRole::Knuckle3;
    else if (rest == "tip") role = RigRole::Tip;
    if (role) return StandardJoint{*role, finger, std::nullopt};
    return std::nullopt;
  }
  return std::nullopt;
}

std::optional<StandardJoint> mixamoName(std::string_view name) {
  // Optional "mixamorig", digits, then ':' or '_'.
  if (consumePrefix(name, "mixamorig")) {
    while (!name.empty() && std::isdigit(static_cast<unsigned char>(name.front()))) name.remove_prefix(1);
    if (!consumePrefix(name, ":") && !consumePrefix(name, "_")) return std::nullopt;
  }
  script::Side side;
  if (consumePrefix(name, "righthand")) side = script::Side::Right;
  else if (consumePrefix(name, "lefthand")) side = script::Side::Left;
  else return std::nullopt;
  if (name.empty()) return StandardJoint{RigRole::Wrist, script::Finger::Index, side};
  for (std::size_t f = 0; f < kMixamoFingers.size(); ++f) {
    std::string_view rest = name;
    if (!consumePrefix(rest, kMixamoFingers[f]) || rest.size() != 1) continue;
    static constexpr std::array<RigRole, 4> kRoles = {RigRole::Knuckle1, RigRole::Knuckle2, RigRole::Knuckle3,
                                                      RigRole::Tip};
    if (rest[0] < '1' || rest[0] > '4') return std::nullopt;
    return StandardJoint{kRoles[std::size_t(rest[0] - '1')], script::Finger(f), side};
  }
  return std::nullopt;
}

}  // namespace

SkinnedHand loadSkinnedGltf(const std::filesystem::path& file, const mesh::AssetPolicy& policy) {
  const tinygltf::Model gltf = readGltfFile(file, policy);
  return SkinLoader(file, gltf, policy).load();
}

bool hasNonUniformScale(const Mat44f& m) {
  const Imath::V3d rows[3] = {Imath::V3d(m[0][0], m[0][1], m[0][2]), Imath::V3d(m[1][0], m[1][1], m[1][2]),
                              Imath::V3d(m[2][0], m[2][1], m[2][2])};
  double shortest = std::numeric_limits<double>::infinity(), longest = 0.0;
  for (const Imath::V3d& r : rows) {
    const double length = r.length();
    if (!std::isfinite(length)) return true;
    shortest = std::min(shortest, length);
    longest = std::max(longest, length);
  }
  if (!(shortest > 0.0)) return true;
  if (longest > shortest * (1.0 + 1e-3)) return true;
  for (int a = 0; a < 3; ++a) {
    for (int b = a + 1; b < 3; ++b) {
      if (std::abs(rows[a] ^ rows[b]) > 1e-3 * rows[a].length() * rows[b].length()) return true;
    }
  }
  return false;
}

std::optional<StandardJoint> standardJointName(std::string_view name) {
  const std::string key = lower(name);
  if (auto joint = webXrName(key)) return joint;
  return mixamoName(key);
}

std::optional<script::JointRef> scriptJoint(const StandardJoint& joint, script::Side defaultSide) {
  const script::Side side = joint.side.value_or(defaultSide);
  switch (joint.role) {
    case RigRole::Wrist: return script::JointRef{side, script::JointKind::Wrist, script::Finger::Index};
    case RigRole::Knuckle1: return script::JointRef{side, script::JointKind::Knuckle1, joint.finger};
    case RigRole::Knuckle2: return script::JointRef{side, script::JointKind::Knuckle2, joint.finger};
    case RigRole::Knuckle3: return script::JointRef{side, script::JointKind::Knuckle3, joint.finger};
    case RigRole::Metacarpal:
    case RigRole::Tip: return std::nullopt;
  }
  return std::nullopt;
}

std::vector<int> standardParents(const std::vector<SkinJoint>& joints) {
  std::vector<std::optional<StandardJoint>> names;
  names.reserve(joints.size());
  for (const SkinJoint& joint : joints) names.push_back(standardJointName(joint.name));
  auto compatible = [](const StandardJoint& a, const StandardJoint& b) {
    return !a.side || !b.side || *a.side == *b.side;
  };
  auto find = [&](const StandardJoint& child, RigRole role, bool sameFinger) -> int {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] && names[i]->role == role && (!sameFinger || names[i]->finger == child.finger) &&
          compatible(*names[i], child)) {
        return int(i);
      }
    }
    return -1;
  };
  std::vector<int> parents(joints.size(), -1);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (!names[i]) continue;
    const StandardJoint& joint = *names[i];
    // Proximal roles, nearest first, within the finger; the wrist last.
    static constexpr std::array<RigRole, 4> kChain = {RigRole::Knuckle3, RigRole::Knuckle2, RigRole::Knuckle1,
                                                      RigRole::Metacarpal};
    int parent = -1;
    if (joint.role != RigRole::Wrist) {
      const auto start = std::find(kChain.begin(), kChain.end(), joint.role);
      for (auto it = joint.role == RigRole::Tip ? kChain.begin() : start + 1; it != kChain.end() && parent < 0; ++it) {
        parent = find(joint, *it, true);
      }
      if (parent < 0) parent = find(joint, RigRole::Wrist, false);
    }
    parents[i] = parent;
  }
  return parents;
}

}  // namespace hf::hand
