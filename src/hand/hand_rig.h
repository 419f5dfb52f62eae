// A skinned glTF hand placed on the actor: the file's bind pose turned into a skeleton::HandLayout
// and its mesh and weights moved into the actor's rest space (HAND side file.glb).
//
// Placement: the file's hand frame (distal: wrist -> middle KNUCKLES1; radial: pinky -> index
// KNUCKLES1, made perpendicular; palmar: the side the fingers and the thumb curl to) is turned onto
// the default hand's at the default wrist (the right palm faces +X, the fingers hang to -Y, the
// thumb is forward, +Z; the left is the mirror image). The file's scale is kept: glTF is in metres.
#pragma once

#include "mesh/mesh.h"
#include "hand/skinned_gltf.h"
#include "skeleton/skeleton.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace hf::hand {

struct RiggedHand {
  skeleton::HandLayout layout;   // the hand's joints in the actor's rest space
  mesh::TriangleMesh mesh;             // the skin there, in the bind pose
  // Per skin joint (SkinnedHand::joints order): the skeleton joint its vertices follow
  // ("RIGHT.INDEX.KNUCKLES2"; a metacarpal, or a joint of no standard name, the WRIST; a tip its
  // KNUCKLES3). Per vertex the file's four influences (skin joint indices) and weights.
  std::vector<std::string> skeletonJointOf;
  // Per skin joint: the finger (script::Finger as int) whose bones it drives, its metacarpal
  // included; -1 for the wrist and joints of no standard name.
  std::vector<int> fingerOf;
  std::vector<std::array<std::uint16_t, 4>> vertexJoints;
  std::vector<std::array<float, 4>> vertexWeights;
  std::vector<std::uint32_t> unweightedVertices;  // the file's vertices without weights (ascending)
  Mat44f fileToActor;            // row vectors: file-space p -> actor rest space p * fileToActor
  // The skin joint (SkinnedHand::joints index) whose bone moves as each of our joints' segment: the
  // wrist's (the palm) and per finger (script::Finger order) KNUCKLES1..3's (the proximal,
  // intermediate and distal phalanges; the thumb's metacarpal and phalanges). RIG MAP's when given.
  int wristJoint = -1;
  int knuckleJoints[5][3] = {{-1, -1, -1}, {-1, -1, -1}, {-1, -1, -1}, {-1, -1, -1}, {-1, -1, -1}};
  std::vector<std::string> messages;
};

// Rigs `hand` as the `side` hand on `defaultSkeleton` (its wrist is where the hand goes). Throws
// AssetError (message: what is wrong, naming the joint and listing what the file has) when a joint
// our skeleton needs is missing (the wrist and, per finger, KNUCKLES1..3 and the tip), or when the
// geometry is the other side's hand (the handedness of its palm frame).
// `mappings` (RIG MAP) name the node of any of our joints on that side, before and over the
// standard names; every node they name must be a joint of the skin (else AssetError). A finger
// whose tip has no joint (custom rigs often end at the last knuckle) gets its tip one last-bone
// length past KNUCKLES3, with a message.
struct RigMapping {
  script::JointRef joint;
  std::string node;
};
RiggedHand rigSkinnedHand(const SkinnedHand& hand, script::Side side, const skeleton::Skeleton& defaultSkeleton,
                          const std::vector<RigMapping>& mappings = {});

}  // namespace hf::hand
