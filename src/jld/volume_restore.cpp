#include "jld/volume_restore.h"

#include "jld/jld_formulas.h"
#include "jld/metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace hf::jld {

namespace {

using formulas::smoothstep01;

// The profile's parts (volume_restore.h): along the finger (u from 0 at KNUCKLES1 to 3 at the tip)
// and about its segment (cosPhi of the vertex from the back's direction).
inline constexpr float kBaseTaper = 0.5f;      // u over which the push grows from the finger's base
inline constexpr float kNailStart = 2.0f;      // u where the push starts fading toward the nail
inline constexpr float kNailTaper = 0.25f;     // ... and over which it fades to 0
// cos phi (53 degrees from the back's midline) at which the back's weight starts: from 0.2 (78
// degrees) on, the flanks of the ring's DIP pushed into the pinky's at 110 degrees (DETAIL 6).
inline constexpr float kBackCos = 0.6f;
float jointShare(float u, int joint) {
  const float d = u - static_cast<float>(joint);
  if (!(std::abs(d) < 1.0f)) return 0.0f;
  const float c = std::cos(0.5f * kPi * d);
  return c * c;
}
float alongWeight(float u) { return smoothstep01(u / kBaseTaper) * (1.0f - smoothstep01((u - kNailStart) / kNailTaper)); }
float backWeight(float cosPhi) { return smoothstep01((cosPhi - kBackCos) / (1.0f - kBackCos)); }

Vec3f framePosition(const Mat44f& m) { return Vec3f(m[3][0], m[3][1], m[3][2]); }

}  // namespace

std::size_t VolumeRestoreBinding::scratchSize() const {
  std::size_t n = fingers.size();
  for (const Finger& f : fingers) n += 3 * f.vertices.size();
  return n;
}

VolumeRestoreBinding bindVolumeRestore(const skeleton::Skeleton& skeleton, script::Side side, const JldBinding& jld,
                                       std::span<const Mat44f> initialFrames, std::span<const Vec3f> restPositions,
                                       std::span<const std::uint32_t> indices) {
  VolumeRestoreBinding out;
  out.vertexCount = restPositions.size();
  if (jld.vertexCount() != restPositions.size() || initialFrames.size() != skeleton.size() || indices.size() % 3 != 0) return out;
  for (std::uint32_t index : indices)
    if (index >= restPositions.size()) return out;
  const SegmentSet& set = jld.segments;
  const std::string prefix = std::string(script::kSideNames[static_cast<std::size_t>(side)]) + ".";
  // Per segment: its finger (in out.fingers) and its place along it (0: leaving KNUCKLES1), -1 elsewhere.
  std::vector<int> fingerOf(set.segments.size(), -1), placeOf(set.segments.size(), -1);
  for (std::size_t f = 0; f < script::kFingerNames.size(); ++f) {
    VolumeRestoreBinding::Finger finger;
    bool any = false;
    for (int k = 0; k < 3; ++k) {
      finger.joints[k] = skeleton.find(prefix + std::string(script::kFingerNames[f]) + ".KNUCKLES" + std::to_string(k + 1));
      for (std::size_t s = 0; s < set.segments.size(); ++s)
        if (finger.joints[k] >= 0 && set.segments[s].proximal == finger.joints[k]) {
          fingerOf[s] = static_cast<int>(out.fingers.size());
          placeOf[s] = k;
          any = true;
        }
    }
    finger.apex = finger.joints[0];
    if (any && finger.apex >= 0) out.fingers.push_back(std::move(finger));
  }
  // Per vertex: its finger (by its own segment, the binding's first influence) and its profile.
  std::vector<int> vertexFinger(restPositions.size(), -1);
  std::vector<float> profile(3 * restPositions.size(), 0.0f);
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    if (jld.offsets[v] == jld.offsets[v + 1]) continue;
    const Influence& own = jld.influences[jld.offsets[v]];
    const int f = fingerOf[own.segment];
    if (f < 0) continue;
    vertexFinger[v] = f;
    const float u = static_cast<float>(placeOf[own.segment]) + own.ratio;
    const float across = std::sqrt(own.coords.y * own.coords.y + own.coords.z * own.coords.z);
    const float cosPhi = across > 1e-9f ? own.coords.y / across : 0.0f;
    const float weight = own.palmSide ? 0.0f : alongWeight(u) * backWeight(cosPhi);
    for (int j = 0; j < 3; ++j) profile[3 * v + j] = weight * jointShare(u, j);
  }
  // Each finger's triangles, movable vertices and their incident triangles.
  std::vector<std::uint32_t> local(restPositions.size(), 0);
  for (std::size_t f = 0; f < out.fingers.size(); ++f) {
    VolumeRestoreBinding::Finger& finger = out.fingers[f];
    for (std::size_t t = 0; t < indices.size(); t += 3) {
      const std::uint32_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
      if (vertexFinger[a] == static_cast<int>(f) && vertexFinger[b] == static_cast<int>(f) && vertexFinger[c] == static_cast<int>(f))
        finger.triangles.insert(finger.triangles.end(), {a, b, c});
    }
    for (std::size_t v = 0; v < restPositions.size(); ++v) {
      if (vertexFinger[v] != static_cast<int>(f) || !(profile[3 * v] + profile[3 * v + 1] + profile[3 * v + 2] > 0)) continue;
      local[v] = static_cast<std::uint32_t>(finger.vertices.size()) + 1;  // 0: not movable
      finger.vertices.push_back(static_cast<std::uint32_t>(v));
      finger.profile.insert(finger.profile.end(), {profile[3 * v], profile[3 * v + 1], profile[3 * v + 2]});
    }
    finger.ringStart.assign(finger.vertices.size() + 1, 0);
    for (std::uint32_t index : indices)
      if (local[index]) ++finger.ringStart[local[index]];
    for (std::size_t i = 1; i < finger.ringStart.size(); ++i) finger.ringStart[i] += finger.ringStart[i - 1];
    finger.ring.assign(3 * static_cast<std::size_t>(finger.ringStart.back()), 0);
    std::vector<std::uint32_t> fill(finger.ringStart.begin(), finger.ringStart.end() - 1);
    for (std::size_t t = 0; t < indices.size(); t += 3)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t l = local[indices[t + k]];
        if (!l) continue;
        std::uint32_t* corners = &finger.ring[3 * static_cast<std::size_t>(fill[l - 1]++)];
        corners[0] = indices[t], corners[1] = indices[t + 1], corners[2] = indices[t + 2];
      }
    for (std::uint32_t v : finger.vertices) local[v] = 0;
    finger.restVolume = regionVolume(restPositions, finger.triangles, {}, framePosition(initialFrames[static_cast<std::size_t>(finger.apex)]));
  }
  // A finger with no volume (no closed triangles around its apex) is left out: nothing to restore.
  std::erase_if(out.fingers, [](const VolumeRestoreBinding::Finger& f) { return !(f.restVolume > 0) || f.vertices.empty(); });
  std::size_t offset = 0;
  for (VolumeRestoreBinding::Finger& f : out.fingers) {
    f.scratchOffset = offset;
    offset += 3 * f.vertices.size();
  }
  return out;
}

bool VolumeRestoreJob::Run() const {
  if (!binding || !pose || positions.size() != binding->vertexCount || scratch.size() != binding->scratchSize()) return false;
  const std::size_t count = binding->fingers.size();
  if ((!changeBefore.empty() && changeBefore.size() != count) || (!push.empty() && push.size() != count)) return false;
  for (const VolumeRestoreBinding::Finger& f : binding->fingers)
    for (int joint : f.joints)
      if (joint >= static_cast<int>(pose->joints.size())) return false;
  float* heights = scratch.data() + (scratch.size() - count);
  // 1. Per finger, from the positions as they came: its volume, its vertices' weighted directions
  // and its push.
  forChunks(parallelFor, 0, count, 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t fi = begin; fi != end; ++fi) {
      const VolumeRestoreBinding::Finger& f = binding->fingers[fi];
      float ratio[3];
      bool bent = false;
      for (int j = 0; j < 3; ++j) {
        ratio[j] = f.joints[j] >= 0 ? pose->joints[static_cast<std::size_t>(f.joints[j])].flexionRatio : 0.0f;
        bent = bent || ratio[j] > 0;
      }
      // As check --mesh measures a finger: the cones from its KNUCKLES1.
      const double volume = regionVolume(positions, f.triangles, {}, pose->joints[static_cast<std::size_t>(f.apex)].position);
      if (!changeBefore.empty()) changeBefore[fi] = static_cast<float>(volume / f.restVolume - 1.0);
      heights[fi] = 0.0f;
      const float share = restoreShare(static_cast<float>(1.0 - volume / f.restVolume));
      if (!bent || !(share > 0)) continue;
      float* directions = scratch.data() + f.scratchOffset;
      double rate = 0;  // dV / dh
      for (std::size_t i = 0; i < f.vertices.size(); ++i) {
        const float w = ratio[0] * f.profile[3 * i] + ratio[1] * f.profile[3 * i + 1] + ratio[2] * f.profile[3 * i + 2];
        if (!(w > 0)) {  // beside a straight joint: not moved
          directions[3 * i] = directions[3 * i + 1] = directions[3 * i + 2] = 0.0f;
          continue;
        }
        Vec3f area(0, 0, 0);
        for (std::uint32_t t = f.ringStart[i]; t < f.ringStart[i + 1]; ++t) {
          const std::uint32_t* c = &f.ring[3 * static_cast<std::size_t>(t)];
          area += (positions[c[1]] - positions[c[0]]) % (positions[c[2]] - positions[c[0]]);
        }
        area *= 0.5f;
        const float length = area.length();
        const Vec3f d = length > 1e-14f ? area * (w / length) : Vec3f(0, 0, 0);
        directions[3 * i] = d.x, directions[3 * i + 1] = d.y, directions[3 * i + 2] = d.z;
        rate += static_cast<double>(w) * length / 3.0;
      }
      if (rate > 0) heights[fi] = static_cast<float>(share * f.restVolume / rate);
    }
  });
  // 2. The moves.
  forChunks(parallelFor, 0, count, 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t fi = begin; fi != end; ++fi) {
      const VolumeRestoreBinding::Finger& f = binding->fingers[fi];
      const float h = heights[fi];
      if (!push.empty()) push[fi] = h;
      if (h == 0.0f) continue;
      const float* directions = scratch.data() + f.scratchOffset;
      for (std::size_t i = 0; i < f.vertices.size(); ++i)
        positions[f.vertices[i]] += Vec3f(directions[3 * i], directions[3 * i + 1], directions[3 * i + 2]) * h;
    }
  });
  return true;
}

}  // namespace hf::jld
