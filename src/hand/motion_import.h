// Captured motion in (issue 24): a glTF animation clip of a skinned hand read from a file and
// converted, frame by frame, to the paper's joint angles of one side (docs/interop.md, "Importing
// animation").
//
// Reading (loadClipFile, gltf_clip.cpp): every node's name, parent and rest rotation, and each
// animation's rotation channels (STEP, LINEAR or CUBICSPLINE samplers; translation, scale and
// morph-weight channels are ignored: our skeleton places the joints). sampleWorldRotations gives
// every node's world rotation at a clip time, composing the animated local rotations (with the
// nodes' scales) up the node hierarchy, a node without a channel keeping its rest transform; the
// world's rows are then made orthonormal (scale removed; a mirror flips the third row, as it does
// in the bind frames the conversion compares them with, so the motion between them is a rotation).
//
// Conversion (convertClip, motion_import.cpp). The clip's nodes are matched by name to the joints
// of a rigged hand (RiggedHand::wristJoint, knuckleJoints: the WebXR or Mixamo names, or RIG MAP).
// For one of our joints J driven by skin joint s, at a clip time:
//   F = B_s^-1 W_s           the bone's motion from its bind pose (B_s: SkinJoint::bindWorld's
//                            rotation, W_s: the clip node's world rotation), in the file's space;
//   G = C^-1 F C             the same in the actor's rest space (C: fileToActor's rotation);
//   A = R_J (G G_p^-1) R_J^-1  J's local rotation in its own rest frame (R_J: the skeleton joint's
//                            restFrame rotation; G_p: the parent joint's G, the identity for the
//                            wrist, whose clip motion is taken relative to the forearm at rest):
//                            the A of forward_kinematics.h, A = Rot_y(twisting) P Rot_z(abduction).
// A is then projected onto what J can express (pivot is never written: flexion and abduction say
// the same with the segment's direction alone):
//   WRIST, KNUCKLES1 (flexion, abduction): the segment's direction v = (0, 1, 0) A is kept exactly,
//     flexion = asin(v.z) (so in [-90, 90]), abduction = atan2(-v.x, v.y); the turn left is the
//     twist about the segment, the residual;
//   KNUCKLES2, KNUCKLES3 (flexion only): the rotation about the flexion axis x nearest A,
//     flexion = atan2(A12 - A21, A11 + A22) (the twist of A's swing-twist decomposition about x);
//     the residual is what is left (the sideways and twisting parts).
// The residual is the angle of A_fit^-1 A (degrees). LEFT joints mirror pivot, twisting and
// abduction as forward kinematics does. Angles are not clamped to the joint limits; samples past
// them are counted (ClipJointReport::beyondLimit).
#pragma once

#include "hand/hand_rig.h"
#include "hand/skinned_gltf.h"
#include "mesh/asset_policy.h"
#include "script/joints.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <Imath/ImathQuat.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace hf::hand {

enum class ClipInterpolation { Step, Linear, CubicSpline };

// One rotation channel: a node's local rotation over time.
struct RotationChannel {
  int node = -1;                      // into ClipFile::nodes
  ClipInterpolation interpolation = ClipInterpolation::Linear;
  std::vector<double> times;          // seconds, ascending, at least one
  // Unit quaternions per time; CUBICSPLINE: three per time (in-tangent, value, out-tangent), the
  // tangents as stored (not unit).
  std::vector<Imath::Quatd> values;
};

struct ClipAnimation {
  std::string name;                   // may be empty
  std::vector<RotationChannel> rotations;
  double duration = 0;                // the last sample time of any channel (seconds)
};

struct ClipNode {
  std::string name;
  int parent = -1;                    // into ClipFile::nodes, -1 for a root
  Imath::M33d rest;                   // the linear part of the node's own transform (TRS or
                                      // matrix), row vectors: scale * rotation, mirrors included
  Imath::M33d scale;                  // its TRS scale (identity for none or a matrix): an animated
                                      // rotation R makes the linear part scale * R
};

// A glTF file's node tree and animations.
struct ClipFile {
  std::filesystem::path file;
  std::vector<ClipNode> nodes;        // the file's nodes, file order (nodes outside the scene too)
  std::vector<ClipAnimation> animations;
  bool hasSkin = false;               // the file has a skin (it can rig a hand of its own)
  // The node of that name (exact), or -1.
  int findNode(const std::string& name) const;
  // "'wave', 'fist'" (index where unnamed), for messages.
  std::string animationList() const;
};

// Reads `file` (as readGltfFile does, under `policy`). Throws AssetError (its message starts with
// the file's path) for what the file reader rejects, a node tree that is not a tree, and a rotation
// channel whose sampler is malformed: times not FLOAT SCALAR or not ascending or not finite, values
// not FLOAT VEC4 (normalized integer rotations are read too) or of the wrong count, a zero or
// non-finite quaternion, an unknown interpolation.
ClipFile loadClipFile(const std::filesystem::path& file, const mesh::AssetPolicy& policy = {});

// Every node's world linear part at clip time `time` (clamped to each channel's first and last
// sample) in animation `animation` (-1: the rest pose), parents composed (row vectors: local *
// parent), scale and mirrors included (the conversion orthonormalises it).
std::vector<Imath::M33d> sampleWorldRotations(const ClipFile& clip, int animation, double time);

// One joint's share of a converted clip.
struct ClipJointReport {
  script::JointRef joint;
  double maxResidual = 0;             // degrees: the largest residual over the clip's frames
  double maxResidualTime = 0;         // clip seconds where it is
  int beyondLimit = 0;                // frames with an angle past the joint's limit (JointSettings)
};

// One degree of freedom's samples.
struct ClipCurve {
  script::JointRef joint;
  script::Dof dof = script::Dof::Flexion;
  std::vector<double> degrees;        // one per ImportedClip::times
};

struct ImportedClip {
  std::vector<double> times;          // clip seconds: 0, 1/fps, ... up to the duration
  std::vector<ClipCurve> curves;      // per driven joint: flexion, and abduction where it has one
  std::vector<ClipJointReport> joints;  // per driven joint, jointAt order
};

// The rig the conversion reads: the skinned hand (its joint names and bind frames), its rigging
// onto the skeleton, and the skeleton itself (its rest frames: the one the shot poses).
struct ClipRig {
  const SkinnedHand* hand = nullptr;
  const RiggedHand* rigged = nullptr;
  const skeleton::Skeleton* skeleton = nullptr;
};

// Converts animation `animation` of `clip` for `side`, sampled at `fps` frames per second (at least
// one frame: a clip of duration 0 gives one). A joint is driven when the clip has a node named as
// its skin joint with a rotation channel on it or on an ancestor. `settings`: the Program's joint
// settings (limits, for beyondLimit). Throws std::invalid_argument for an animation out of range or
// a missing rig, and AssetError when no joint of ours is driven (naming the channels' nodes).
ImportedClip convertClip(const ClipFile& clip, int animation, const ClipRig& rig, script::Side side, double fps,
                         const std::vector<script::JointSettings>& settings);

}  // namespace hf::hand
