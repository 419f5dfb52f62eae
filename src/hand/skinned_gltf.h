// Loading a skinned glTF hand (issue 6, "bring your own hand"): the skinned mesh in its bind pose,
// its per-vertex joint influences, the skin's joints, and the names of those joints.
#pragma once

#include "mesh/asset_policy.h"
#include "mesh/mesh.h"
#include "script/joints.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hf::hand {

// One joint of the file's skin, in skin order (the order JOINTS_0 indexes).
struct SkinJoint {
  std::string name;   // the glTF node's name (may be empty)
  int node = -1;      // glTF node index
  int parent = -1;    // index into SkinnedHand::joints of the nearest ancestor NODE that is also a
                      // skin joint, or -1. Files may keep their joints flat (the WebXR generic hand
                      // parents all 25 to one "Armature" node): see standardParents() for the
                      // anatomical hierarchy from the names.
  Mat44f bindWorld;   // the joint's frame in the bind pose, in the file's world space (row vectors:
                      // joint-local p maps to world as p * bindWorld) = inverse(inverseBind) * meshWorld;
                      // without inverseBindMatrices, nodeWorld
  Mat44f nodeWorld;   // the node's world transform in the file's scene (its current pose)
  Mat44f inverseBind; // the file's inverse bind matrix (identity when the skin has none)
};

// A skinned hand, plain data. Every position and frame is in the file's world space (node transforms
// applied as loadGltf does; units and up axis are the file's, glTF says metres and +Y up).
struct SkinnedHand {
  // Every triangle primitive of every scene node that uses the skin, merged into one mesh in the bind
  // pose, placed by its node's world transform: positions, normals and texture coordinates (each
  // empty if any primitive lacks them), indices, and the first primitive's material with its
  // textures (as loadGltf reads them).
  mesh::TriangleMesh mesh;
  // Per vertex of `mesh`: up to four influences, JOINTS_0 / WEIGHTS_0. Indices into `joints`;
  // weights non-negative and renormalised to sum 1. A vertex whose weights sum to 0 gets weight 1 on
  // joint 0 and is listed in unweightedVertices.
  std::vector<std::array<std::uint16_t, 4>> vertexJoints;
  std::vector<std::array<float, 4>> vertexWeights;
  std::vector<std::uint32_t> unweightedVertices;  // ascending
  std::vector<SkinJoint> joints;   // the skin's joints, in skin order
  Mat44f meshWorld;                // world transform of the (first) node instancing the skinned mesh
  std::vector<std::string> messages;  // warnings: things ignored or guessed, one sentence each
};

// Loads a skinned glTF (.glb or .gltf, read as loadGltf reads them).
//
// JOINTS_0 must be UNSIGNED_BYTE or UNSIGNED_SHORT VEC4, WEIGHTS_0 FLOAT or (normalized)
// UNSIGNED_BYTE / UNSIGNED_SHORT VEC4, one per position; JOINTS_1 / WEIGHTS_1 are ignored (a message).
// inverseBindMatrices, when present, must be FLOAT MAT4, one per joint, affine and invertible.
// Nodes with a mesh but no skin are ignored (a message).
//
// Throws AssetError, whose message starts with the file's path, for everything loadGltf rejects in
// the file as a whole, and for: a file with no skin ("has no skin: a HAND file must be a skinned mesh
// (glTF skins)"); more than one skin ("has N skins; a HAND file must have one"); a skin that no scene
// node instances with a mesh; a joint node out of range, listed twice or outside the scene; a skinned
// primitive without JOINTS_0 or WEIGHTS_0 ("has no JOINTS_0 attribute"); wrong accessor types or
// counts; a joint index out of range of the skin's joints; NaN, infinite or negative weights; NaN or
// infinite positions, normals or matrices; a singular or non-affine inverse bind matrix; and
// non-uniform scale (or shear) in any joint's bindWorld ("non-uniform scale in the joint chain at node
// 'name'"); a joint whose world or bind position is beyond kMaxGltfCoordinate.
// `policy`: as loadGltf's.
SkinnedHand loadSkinnedGltf(const std::filesystem::path& file, const mesh::AssetPolicy& policy = {});

// True when the linear part of m (row vectors) is not a rotation times a uniform scale: row lengths
// differ by more than 1e-3 relative, the rows are not orthogonal (|cos| > 1e-3: shear), or a row is
// zero. Translation is ignored; mirroring (uniform negative scale) is uniform.
bool hasNonUniformScale(const Mat44f& m);

// ---- Joint names ------------------------------------------------------------------------------
//
// What a standard joint name means for our skeleton (src/script/joints.h, src/skeleton/skeleton.h):
// our fingers have KNUCKLES1 (the MCP; the thumb's is its CMC), KNUCKLES2, KNUCKLES3 and an end site
// (TIP); WRIST is the wrist. Names are matched case-insensitively.
//
//   role       WebXR Hand Input (finger)            WebXR (thumb)            Mixamo (finger / thumb)
//   Wrist      wrist                                 -                        mixamorig:RightHand
//   Metacarpal <f>-metacarpal (base of the           -                        -
//              metacarpal bone; no DOF for us)
//   Knuckle1   <f>-phalanx-proximal (MCP)            thumb-metacarpal (CMC)   RightHand<F>1 / RightHandThumb1 (CMC)
//   Knuckle2   <f>-phalanx-intermediate (PIP)        thumb-phalanx-proximal   RightHand<F>2 / RightHandThumb2
//   Knuckle3   <f>-phalanx-distal (DIP)              thumb-phalanx-distal     RightHand<F>3 / RightHandThumb3
//   Tip        <f>-tip                               thumb-tip                RightHand<F>4 / RightHandThumb4
//
// <f> is index-finger, middle-finger, ring-finger or pinky-finger; Mixamo's <F> is Index, Middle,
// Ring or Pinky, with Left for Right on the left hand. Mixamo names may carry the "mixamorig:"
// prefix (also "mixamorig<digits>:" or "mixamorig_", as Blender and re-imports write them) or none.
// WebXR names carry no side (side is empty); Mixamo names do.

enum class RigRole { Wrist, Metacarpal, Knuckle1, Knuckle2, Knuckle3, Tip };

struct StandardJoint {
  RigRole role = RigRole::Wrist;
  script::Finger finger = script::Finger::Index;  // meaningless for Wrist
  std::optional<script::Side> side;               // from the name, when it says
  bool operator==(const StandardJoint&) const = default;
};

// The meaning of a WebXR or Mixamo joint name, or nullopt for any other name.
std::optional<StandardJoint> standardJointName(std::string_view name);

// Our script joint for a standard joint (Wrist, Knuckle1..3), on the name's side or else
// `defaultSide`; nullopt for Metacarpal and Tip, which have no degrees of freedom.
std::optional<script::JointRef> scriptJoint(const StandardJoint& joint, script::Side defaultSide);

// The anatomical hierarchy from the names: for each joint of `joints`, the index of its nearest
// recognised proximal joint present in `joints` (Tip -> Knuckle3 -> Knuckle2 -> Knuckle1 ->
// Metacarpal (fingers) -> Wrist), or -1 for the wrist and for names standardJointName does not know.
// Joints whose names give different sides are not linked.
std::vector<int> standardParents(const std::vector<SkinJoint>& joints);

}  // namespace hf::hand
