#include "jld/rigid.h"

#include "jld/segments.h"

namespace hf::jld {

RigidBinding bindRigid(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions) {
  const SegmentSet segments = handSegments(skeleton, side);
  RigidBinding binding;
  binding.segmentJoint.resize(restPositions.size(), -1);
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    const int s = nearestSegment(skeleton, segments, restPositions[v]);
    if (s >= 0) binding.segmentJoint[v] = segments.segments[static_cast<std::size_t>(s)].proximal;
  }
  return binding;
}

bool RigidDeformJob::Validate() const {
  if (!skeleton || !binding) return false;
  if (worldFrames.size() != skeleton->size()) return false;
  if (binding->segmentJoint.size() != restPositions.size() || positions.size() != restPositions.size()) return false;
  if (normals.size() != restNormals.size()) return false;
  if (motions.size() != skeleton->size()) return false;
  for (int j : binding->segmentJoint)
    if (j < 0 || static_cast<std::size_t>(j) >= skeleton->size()) return false;
  return true;
}

bool RigidDeformJob::Run() const {
  if (!Validate()) return false;
  // rest frame -> world frame: p_world = p_rest * inverse(restFrame) * worldFrame.
  for (std::size_t j = 0; j < skeleton->size(); ++j) motions[j] = skeleton->joints[j].restFrame.inverse() * worldFrames[j];
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    const Mat44f& motion = motions[binding->segmentJoint[v]];
    positions[v] = transformPoint(motion, restPositions[v]);
    if (!restNormals.empty()) normals[v] = transformDirection(motion, restNormals[v]).normalized();
  }
  return true;
}

}  // namespace hf::jld
