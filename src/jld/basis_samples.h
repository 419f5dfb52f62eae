// What the binding (jld_bind.cpp) and the per-pose code (jld.cpp, jld_samples.cpp) share, private to src/jld: the
// basis samples' layout and interpolation, and a segment's areas from its joints' parameters.
// Both sides must use these same functions: the rest pose is the identity only because the bind
// time and the per-pose bases are computed alike.
#pragma once

#include "jld/jld.h"
#include "jld/jld_formulas.h"
#include "jld/jld_thumb_web.h"

#include <cmath>
#include <cstddef>

namespace hf::jld::detail {

inline Vec3f lerp(const Vec3f& a, const Vec3f& b, float t) { return a + (b - a) * t; }

using formulas::AreaOf;
using formulas::Proximities;

// A segment's area proximities (5.1, Fig. 6) from its joints' ROUNDING.
inline Proximities proximities(const JldBinding& binding, const Segment& segment) {
  return formulas::proximities(binding.parameters[static_cast<std::size_t>(segment.proximal)].rounding,
                               binding.parameters[static_cast<std::size_t>(segment.distal)].rounding, segment.endsAtTip);
}

// One influence's coordinate basis at ratio R (DESIGN 5; Fig. 8, 9, 10).
struct Basis {
  Vec3f x, y, z;
};

// The two basis samples around an influence's R, interpolated.
inline JldPose::BasisSample interpolatedBasis(const JldPose::BasisSample* samples, float f) {
  const JldPose::BasisSample& a = samples[0];
  const JldPose::BasisSample& b = samples[1];
  return {lerp(a.origin, b.origin, f), lerp(a.x, b.x, f), lerp(a.y, b.y, f), lerp(a.z, b.z, f)};
}

// Where a segment's samples of one side start in JldPose::samples.
inline std::size_t sampleIndex(std::size_t segment, bool palmSide) {
  return (segment * 2 + (palmSide ? 1 : 0)) * static_cast<std::size_t>(kBasisSamples + 1);
}

// Right-handed rotation of v about the unit axis u (Rodrigues), with cos and sin given.
inline Vec3f rotate(const Vec3f& v, const Vec3f& u, float c, float s) { return v * c + (u % v) * s + u * ((u ^ v) * (1.0f - c)); }

// Any unit vector perpendicular to the unit u, deterministic.
inline Vec3f perpendicular(const Vec3f& u) {
  const Vec3f other = std::abs(u.x) < 0.9f ? Vec3f(1, 0, 0) : Vec3f(0, 1, 0);
  return (u % other).normalized();
}

// Segment s's basis sample k on one side at this pose (jld_samples.cpp): what the single-vertex
// path computes for the two samples it needs.
JldPose::BasisSample sampleAt(const JldBinding& binding, const JldPose::SegmentFrame& frame, std::size_t s, bool palmSide, int k);

// All of segment s's samples, both sides, into pose.samples (JldPoseJob): the same bits as sampleAt
// for each, computed for all ratios at once.
void fillSamples(const JldBinding& binding, JldPose& pose, std::size_t s);

}  // namespace hf::jld::detail
