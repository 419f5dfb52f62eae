// The reconstructed JLD formulas (DESIGN.md section 5, the *-marked ones: the paper describes them
// in words, its figures are lost). Kept in one place so that they can be read, tested and changed
// together; docs/jld.md shows their curves.
#pragma once

#include <algorithm>
#include <cmath>

namespace hf::jld::formulas {

// Joint rounding (6.1): the relative growth of an external vertex's y (and, by sin^2 phi, of its z)
// in the area of a flexed joint. t is the area-relative ratio, 0 at the joint and 1 at the area's
// edge: "the larger the ratio, the less the inflation". s = INFLATION * FR * (1 - t)^2.
inline float roundingAmount(float inflation, float flexionRatio, float t) {
  const float u = 1.0f - std::clamp(t, 0.0f, 1.0f);
  return inflation * flexionRatio * u * u;
}

// Muscle inflation (6.2), Fig. 11: two power curves joined at the peak c. a = R / c below it,
// (1 - R) / (1 - c) above; the profile a^b1 / a^b2 is 0 at both joints and 1 at the peak.
inline float muscleProfile(float ratio, float peak, float b1, float b2) {
  const float r = std::clamp(ratio, 0.0f, 1.0f);
  const float c = std::clamp(peak, 0.01f, 0.99f);
  const float a = r <= c ? r / c : (1.0f - r) / (1.0f - c);
  const float b = r <= c ? b1 : b2;
  return b == 2.0f ? a * a : std::pow(a, b);  // b = 2 (the default) without pow
}

// The relative growth of an internal vertex's y: MUSCLE * FR * profile.
inline float muscleAmount(float muscle, float flexionRatio, float profile) { return muscle * flexionRatio * profile; }

// The virtual segment's scale factor (section 4): F = |virtual0| / |virtual1|, the palm thinning as
// its segments spread. Both lengths get kVirtualSlack added, so that the short virtual segments
// near a common joint (where float noise is a large part of their length) leave F at 1, and F is
// clamped to [0.5, 2] so that no pose can explode or flatten the palm.
inline constexpr float kVirtualSlack = 0.002f;  // metres
inline float virtualScale(float initialLength, float finalLength) {
  if (!std::isfinite(initialLength) || !std::isfinite(finalLength)) return 1.0f;
  return std::clamp((initialLength + kVirtualSlack) / (std::max(finalLength, 0.0f) + kVirtualSlack), 0.5f, 2.0f);
}

// The in-between share of a palm segment (our reading of section 5.2, chosen for continuity):
// with d the distance to the vertex's nearest segment and dk to this one, ri = d / (d + dk) is the
// vertex's ratio along the virtual segment between them when it lies on it (1/2 where both are
// equally near). The share is (ri - lo) / (1/2 - lo), clamped to [0, 1]: 1 for the nearest
// segment itself and wherever two are equally near, 0 once dk > d (1 - lo) / lo.
inline constexpr float kInBetweenStart = 0.42f;  // lo: below it the vertex is in its own area
inline float inBetweenShare(float distance, float neighbourDistance) {
  const float total = distance + neighbourDistance;
  if (!(total > 0)) return 1.0f;
  const float ri = distance / total;
  return std::clamp((ri - kInBetweenStart) / (0.5f - kInBetweenStart), 0.0f, 1.0f);
}

}  // namespace hf::jld::formulas
