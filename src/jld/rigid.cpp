#include "jld/rigid.h"

#include <algorithm>
#include <limits>
#include <string>

namespace hf::jld {

namespace {
float distanceToSegment(const Vec3f& p, const Vec3f& a, const Vec3f& b) {
  Vec3f ab = b - a;
  float length2 = ab ^ ab;
  float t = length2 > 0 ? std::clamp(((p - a) ^ ab) / length2, 0.0f, 1.0f) : 0.0f;
  return (p - (a + ab * t)).length();
}
}  // namespace

RigidBinding bindRigid(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions) {
  // Segments of this side: (owner joint, proximal point, distal point).
  struct Segment {
    int owner;
    Vec3f a, b;
  };
  std::vector<Segment> segments;
  std::string prefix = side == script::Side::Right ? "RIGHT." : "LEFT.";
  for (std::size_t j = 1; j < skeleton.size(); ++j) {
    const skeleton::SkeletonJoint& child = skeleton.joints[j];
    if (child.parent <= 0 || child.name.rfind(prefix, 0) != 0) continue;
    const skeleton::SkeletonJoint& parent = skeleton.joints[child.parent];
    segments.push_back({child.parent, parent.restPosition, child.restPosition});
  }
  RigidBinding binding;
  binding.segmentJoint.resize(restPositions.size(), -1);
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    float best = std::numeric_limits<float>::infinity();
    for (const Segment& s : segments) {
      float d = distanceToSegment(restPositions[v], s.a, s.b);
      if (d < best) {  // strict: ties go to the first segment, so binding is deterministic
        best = d;
        binding.segmentJoint[v] = s.owner;
      }
    }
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
