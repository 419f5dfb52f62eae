// The thumb web's per-frame pieces (docs/jld.md, "The thumb web"; formulas in jld_formulas.h), shared
// by the per-frame job and the single-vertex path of jld.cpp. Internal to the jld stage.
#pragma once

#include "jld/jld.h"

#include <cmath>
#include <cstdint>
#include <span>

namespace hf::jld {

// Unit v, or the fallback (assumed unit) when v is too short or not finite: no NaN ever leaves here.
inline Vec3f safeNormalize(const Vec3f& v, const Vec3f& fallback) {
  const float length2 = v ^ v;
  if (!(length2 > 1e-14f) || !std::isfinite(length2)) return fallback;
  return v / std::sqrt(length2);
}

// A thumb web vertex (formulas::thumbWebArc) from its influences' weighted maps, in their order: the
// segments turning with the thumb against the others along the arc, but for the thumb's carpal
// span, whose maps meet the metacarpal's at the CMC as the two sides of a joint (its joint areas
// round it) and are added as they are.
Vec3f thumbWebVertex(const JldBinding& binding, const JldPose& pose, const Influence* first, std::uint32_t count, const Vec3f* weighted);

// The thumb web's per-pose values (JldPose::webArc, webBulge): its arc's share from the CMC's own
// turn, its first dorsal interosseous from how far the thumb's MCP is from the index's.
void thumbWebOfPose(const skeleton::Skeleton& skel, const JldBinding& binding, std::span<const Mat44f> worldFrames, JldPose& p);

}  // namespace hf::jld
