// Rigid covering: every vertex follows its nearest skeleton segment rigidly. The baseline that
// DEFORM RIGID selects, and what the hand uses until the JLD operators replace it.
#pragma once

#include "core/math.h"
#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <span>
#include <vector>

namespace hf::jld {

// Bind-time data: for each vertex, the skeleton joint whose outgoing segment it is nearest to
// ("proximal assignment"). A finger segment belongs to its proximal joint (K1 -> K2 is K1's); the
// five metacarpals (wrist -> each K1) belong to the wrist; forearm and upper arm to elbow and
// shoulder.
struct RigidBinding {
  std::vector<int> segmentJoint;  // one skeleton joint index per vertex
};

// Assigns every rest-pose vertex to the nearest segment of one side's arm and hand.
RigidBinding bindRigid(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions);

// The per-frame job, over caller-owned arrays (no allocation in Run): output positions and
// normals are the rest ones carried by their joint's motion, world * inverse(rest).
struct RigidDeformJob {
  const skeleton::Skeleton* skeleton = nullptr;
  const RigidBinding* binding = nullptr;
  std::span<const Mat44f> worldFrames;      // from skeleton::LocalToWorldJob, one per joint
  std::span<const Vec3f> restPositions;
  std::span<const Vec3f> restNormals;       // may be empty
  std::span<Vec3f> positions;               // out, restPositions.size()
  std::span<Vec3f> normals;                 // out, restNormals.size()
  // Caller-owned scratch, one per joint: each joint's rest-to-posed motion, computed once per
  // Run so the per-vertex loop is a single point transform.
  std::span<Mat44f> motions;
  bool Validate() const;
  bool Run() const;
};

}  // namespace hf::jld
