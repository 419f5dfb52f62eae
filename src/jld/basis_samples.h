// What the binding (jld_bind.cpp) and the per-pose code (jld.cpp) share, private to src/jld: the
// basis samples' layout and interpolation, and a segment's areas from its joints' parameters.
// Both sides must use these same functions: the rest pose is the identity only because the bind
// time and the per-pose bases are computed alike.
#pragma once

#include "jld/jld.h"
#include "jld/jld_formulas.h"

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

}  // namespace hf::jld::detail
