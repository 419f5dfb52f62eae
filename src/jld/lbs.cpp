#include "jld/lbs.h"

#include "jld/segments.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hf::jld {

LbsBinding bindLbsByDistance(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions,
                             int influences) {
  if (influences < 1 || influences > kMaxLbsInfluences) throw std::invalid_argument("LBS: 1 to 4 influences per vertex");
  const SegmentSet set = handSegments(skeleton, side);
  LbsBinding binding;
  binding.joints.assign(restPositions.size(), {});
  binding.weights.assign(restPositions.size(), {});
  std::vector<std::pair<float, int>> nearest;
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    nearest.clear();
    for (std::size_t s = 0; s < set.segments.size(); ++s) {
      const Segment& segment = set.segments[s];
      const float d = distanceToSegment(restPositions[v], skeleton.joints[static_cast<std::size_t>(segment.proximal)].restPosition,
                                        skeleton.joints[static_cast<std::size_t>(segment.distal)].restPosition);
      nearest.emplace_back(std::max(d, 1e-5f), segment.proximal);
    }
    if (nearest.empty()) continue;
    std::sort(nearest.begin(), nearest.end());
    const std::size_t used = std::min<std::size_t>(static_cast<std::size_t>(influences), nearest.size());
    auto falloff = [](float d) { return 1.0f / (d * d * d * d); };
    const float floor = used < nearest.size() ? falloff(nearest[used].first) : 0.0f;
    float total = 0;
    std::array<float, kMaxLbsInfluences> w{};
    for (std::size_t k = 0; k < used; ++k) total += w[k] = std::max(0.0f, falloff(nearest[k].first) - floor);
    if (!(total > 0)) {  // equidistant from more segments than kept: the nearest alone
      w = {};
      w[0] = total = 1.0f;
    }
    // Two influences of the same joint (the wrist's five palm segments) merge into one slot.
    std::size_t slot = 0;
    for (std::size_t k = 0; k < used; ++k) {
      if (w[k] <= 0) continue;
      const auto joint = static_cast<std::uint16_t>(nearest[k].second);
      std::size_t i = 0;
      while (i < slot && binding.joints[v][i] != joint) ++i;
      if (i == slot) binding.joints[v][slot++] = joint;
      binding.weights[v][i] += w[k] / total;
    }
  }
  return binding;
}

bool LbsDeformJob::Validate() const {
  if (!skeleton || !binding) return false;
  if (worldFrames.size() != skeleton->size() || motions.size() != skeleton->size()) return false;
  if (binding->vertexCount() != restPositions.size() || binding->weights.size() != restPositions.size()) return false;
  if (positions.size() != restPositions.size() || normals.size() != restNormals.size()) return false;
  if (!restNormals.empty() && restNormals.size() != restPositions.size()) return false;
  for (const auto& joints : binding->joints)
    for (std::uint16_t j : joints)
      if (j >= skeleton->size()) return false;
  return true;
}

bool LbsDeformJob::Run() const {
  if (!Validate()) return false;
  for (std::size_t j = 0; j < skeleton->size(); ++j) motions[j] = skeleton->joints[j].restFrame.inverse() * worldFrames[j];
  forChunks(parallelFor, 0, restPositions.size(), 1024, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v != end; ++v) {
      const auto& joints = binding->joints[v];
      const auto& weights = binding->weights[v];
      // The blended 3x4 motion, rows 0..2 linear and row 3 translation.
      float m[4][3] = {};
      for (int k = 0; k < kMaxLbsInfluences; ++k) {
        const float w = weights[static_cast<std::size_t>(k)];
        if (w == 0.0f) continue;
        const Mat44f& motion = motions[joints[static_cast<std::size_t>(k)]];
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 3; ++c) m[r][c] += w * motion[r][c];
      }
      const Vec3f& p = restPositions[v];
      positions[v] = Vec3f(p.x * m[0][0] + p.y * m[1][0] + p.z * m[2][0] + m[3][0], p.x * m[0][1] + p.y * m[1][1] + p.z * m[2][1] + m[3][1],
                           p.x * m[0][2] + p.y * m[1][2] + p.z * m[2][2] + m[3][2]);
      if (restNormals.empty()) continue;
      const Vec3f& n = restNormals[v];
      const Vec3f blended(n.x * m[0][0] + n.y * m[1][0] + n.z * m[2][0], n.x * m[0][1] + n.y * m[1][1] + n.z * m[2][1],
                          n.x * m[0][2] + n.y * m[1][2] + n.z * m[2][2]);
      const float length = blended.length();
      normals[v] = length > 1e-12f ? blended / length : n;
    }
  });
  return true;
}

LbsBinding bindLbsFromRig(const skeleton::Skeleton& skeleton, const hand::RiggedHand& hand) {
  LbsBinding binding;
  binding.joints.resize(hand.vertexJoints.size());
  binding.weights = hand.vertexWeights;
  std::vector<std::uint16_t> ours(hand.skeletonJointOf.size(), 0);
  for (std::size_t j = 0; j < ours.size(); ++j) ours[j] = static_cast<std::uint16_t>(std::max(0, skeleton.find(hand.skeletonJointOf[j])));
  for (std::size_t v = 0; v < hand.vertexJoints.size(); ++v)
    for (std::size_t k = 0; k < kMaxLbsInfluences; ++k) binding.joints[v][k] = ours[hand.vertexJoints[v][k]];
  return binding;
}

}  // namespace hf::jld
