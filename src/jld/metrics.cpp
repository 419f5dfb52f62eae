#include "jld/metrics.h"

#include "jld/segments.h"

#include <algorithm>
#include <cmath>

namespace hf::jld {

std::vector<std::uint8_t> fingerTriangles(const skeleton::Skeleton& skeleton, script::Side side, script::Finger finger,
                                          std::span<const Vec3f> restPositions, std::span<const std::uint32_t> indices) {
  const SegmentSet set = handSegments(skeleton, side);
  std::vector<char> ofFinger(set.segments.size(), 0);
  const std::string name = std::string(script::kSideNames[static_cast<int>(side)]) + "." +
                           std::string(script::kFingerNames[static_cast<int>(finger)]) + ".";
  for (std::size_t s = 0; s < set.segments.size(); ++s) {
    const std::string& proximal = skeleton.joints[static_cast<std::size_t>(set.segments[s].proximal)].name;
    ofFinger[s] = proximal.rfind(name, 0) == 0;  // segments leaving one of the finger's joints
  }
  std::vector<char> vertexIn(restPositions.size(), 0);
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    const int s = nearestSegment(skeleton, set, restPositions[v]);
    vertexIn[v] = s >= 0 && ofFinger[static_cast<std::size_t>(s)];
  }
  std::vector<std::uint8_t> mask(indices.size() / 3, 0);
  for (std::size_t t = 0; t < mask.size(); ++t)
    mask[t] = vertexIn[indices[3 * t]] && vertexIn[indices[3 * t + 1]] && vertexIn[indices[3 * t + 2]];
  return mask;
}

std::vector<std::uint8_t> creaseTriangles(const skeleton::Skeleton& skeleton, script::Side side, int joint,
                                          std::span<const Vec3f> restPositions, std::span<const std::uint32_t> indices, float reach) {
  const SegmentSet set = handSegments(skeleton, side);
  std::vector<char> meets(set.segments.size(), 0);
  const int parent = joint > 0 ? skeleton.joints[static_cast<std::size_t>(joint)].parent : -1;
  for (std::size_t s = 0; s < set.segments.size(); ++s) {
    const Segment& seg = set.segments[s];
    meets[s] = seg.proximal == joint || seg.distal == joint || (parent >= 0 && seg.proximal == parent && seg.kind == SegmentKind::Palm);
  }
  const Vec3f centre = skeleton.joints[static_cast<std::size_t>(std::max(joint, 0))].restPosition;
  std::vector<char> vertexIn(restPositions.size(), 0);
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    if ((restPositions[v] - centre).length() > reach) continue;
    const int s = nearestSegment(skeleton, set, restPositions[v]);
    vertexIn[v] = s >= 0 && meets[static_cast<std::size_t>(s)];
  }
  std::vector<std::uint8_t> mask(indices.size() / 3, 0);
  for (std::size_t t = 0; t < mask.size(); ++t)
    mask[t] = vertexIn[indices[3 * t]] && vertexIn[indices[3 * t + 1]] && vertexIn[indices[3 * t + 2]];
  return mask;
}

std::vector<SkinRegion> skinRegions(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions,
                                    std::span<const std::uint32_t> indices) {
  const std::string prefix = std::string(script::kSideNames[static_cast<int>(side)]) + ".";
  std::vector<SkinRegion> regions;
  auto crease = [&](const std::string& name, const std::string& label) {
    const int joint = skeleton.find(prefix + name);
    if (joint < 0) return;
    const float reach = kCreaseReachRadii * skeleton.joints[static_cast<std::size_t>(joint)].radius;
    regions.push_back({prefix + name, label, joint, false, creaseTriangles(skeleton, side, joint, restPositions, indices, reach)});
  };
  crease("SHOULDER", "shoulder");
  crease("ELBOW", "elbow");
  crease("WRIST", "wrist");
  static constexpr const char* kFingerJoints[3] = {"MCP", "PIP", "DIP"};
  static constexpr const char* kThumbJoints[3] = {"CMC", "MCP", "IP"};
  static constexpr const char* kLower[5] = {"thumb", "index", "middle", "ring", "pinky"};
  for (int f = 0; f < 5; ++f)
    for (int k = 0; k < 3; ++k)
      crease(std::string(script::kFingerNames[static_cast<std::size_t>(f)]) + ".KNUCKLES" + std::to_string(k + 1),
             std::string(kLower[f]) + " " + (f == 0 ? kThumbJoints[k] : kFingerJoints[k]));
  for (int f = 0; f < 5; ++f) {
    const std::string finger(script::kFingerNames[static_cast<std::size_t>(f)]);
    const int knuckle1 = skeleton.find(prefix + finger + ".KNUCKLES1");
    if (knuckle1 < 0) continue;
    regions.push_back({prefix + finger, std::string(kLower[f]) + " finger", knuckle1, true,
                       fingerTriangles(skeleton, side, static_cast<script::Finger>(f), restPositions, indices)});
  }
  return regions;
}

std::vector<std::uint32_t> maskedTriangles(std::span<const std::uint32_t> indices, std::span<const std::uint8_t> triangleMask) {
  std::vector<std::uint32_t> out;
  for (std::size_t t = 0; t < triangleMask.size() && 3 * t + 2 < indices.size(); ++t)
    if (triangleMask[t]) out.insert(out.end(), {indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]});
  return out;
}

double regionVolume(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                    std::span<const std::uint8_t> triangleMask, const Vec3f& apex) {
  double volume = 0;
  const Vec3d o(apex.x, apex.y, apex.z);
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    if (!triangleMask.empty() && !triangleMask[t / 3]) continue;
    auto at = [&](std::size_t i) {
      const Vec3f& p = positions[indices[i]];
      return Vec3d(p.x, p.y, p.z) - o;
    };
    const Vec3d a = at(t), b = at(t + 1), c = at(t + 2);
    volume += (a ^ (b % c)) / 6.0;
  }
  return volume;
}

float surfaceDistance(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                      std::span<const std::uint8_t> triangleMask, const Vec3f& origin, const Vec3f& direction) {
  // Moller-Trumbore against every masked triangle: a measurement, not a renderer.
  float farthest = 0;
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    if (!triangleMask.empty() && !triangleMask[t / 3]) continue;
    const Vec3f& a = positions[indices[t]];
    const Vec3f e1 = positions[indices[t + 1]] - a, e2 = positions[indices[t + 2]] - a;
    const Vec3f p = direction % e2;
    const float det = e1 ^ p;
    if (std::abs(det) < 1e-14f) continue;
    const Vec3f s = origin - a;
    const float u = (s ^ p) / det;
    if (u < 0 || u > 1) continue;
    const Vec3f q = s % e1;
    const float v = (direction ^ q) / det;
    if (v < 0 || u + v > 1) continue;
    const float distance = (e2 ^ q) / det;
    if (distance > 0) farthest = std::max(farthest, distance);
  }
  return farthest;
}

}  // namespace hf::jld
