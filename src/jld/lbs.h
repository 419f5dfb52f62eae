// Linear blend skinning (LBS): the baseline JLD is measured against (DEFORM LBS). Each vertex
// follows a weighted average of its joints' rest-to-posed motions, world * inverse(rest).
#pragma once

#include "core/math.h"
#include "core/parallel_for.h"
#include "hand/hand_rig.h"
#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace hf::jld {

inline constexpr int kMaxLbsInfluences = 4;

// Up to four (skeleton joint, weight) pairs per vertex; unused slots have weight 0 and joint 0.
// The weights of a vertex sum to 1.
struct LbsBinding {
  std::vector<std::array<std::uint16_t, kMaxLbsInfluences>> joints;
  std::vector<std::array<float, kMaxLbsInfluences>> weights;
  std::size_t vertexCount() const { return joints.size(); }
};

// Smooth distance-based weights for a mesh without skin weights (the procedural hand): the
// `influences` (1 .. 4) nearest segments of the side, each weighted 1/d^4 minus that of the next
// nearest one (so a weight reaches 0 where its segment stops being among the nearest: the
// weights are continuous over the mesh), normalised. A segment's joint is its proximal joint.
LbsBinding bindLbsByDistance(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions,
                             int influences = 2);

// A skinned file's own weights (hand::rigSkinnedHand) on the skeleton built from its layout: each
// skin joint's influence goes to the skeleton joint it stands for (RiggedHand::skeletonJointOf); a
// name the skeleton lacks goes to joint 0 (rigSkinnedHand never gives one).
LbsBinding bindLbsFromRig(const skeleton::Skeleton& skeleton, const hand::RiggedHand& hand);

// The per-frame job, over caller-owned arrays (no allocation), its loop over the vertices run with
// the caller's ParallelFor (the result does not depend on it).
struct LbsDeformJob {
  const skeleton::Skeleton* skeleton = nullptr;
  const LbsBinding* binding = nullptr;
  std::span<const Mat44f> worldFrames;   // from skeleton::LocalToWorldJob, one per joint
  std::span<const Vec3f> restPositions;
  std::span<const Vec3f> restNormals;    // may be empty
  std::span<Vec3f> positions;            // out, restPositions.size()
  std::span<Vec3f> normals;              // out, restNormals.size() (blended linear part, renormalised)
  std::span<Mat44f> motions;             // scratch, one per joint
  ParallelFor parallelFor = nullptr;     // null: on the calling thread
  bool Validate() const;
  bool Run() const;
};

}  // namespace hf::jld
