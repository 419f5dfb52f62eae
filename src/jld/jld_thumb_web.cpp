#include "jld/jld_thumb_web.h"

#include "jld/jld_formulas.h"

#include <algorithm>
#include <cmath>

namespace hf::jld {

float webSpan(const JldPose& pose, const SegmentSet& set, std::size_t thumb) {
  const int partner = set.segments[thumb].webPartner;
  return partner < 0 ? 0.0f : (pose.segments[thumb].distal - pose.segments[static_cast<std::size_t>(partner)].distal).length();
}

Vec3f thumbWebVertex(const JldBinding& binding, const JldPose& pose, const Influence* first, std::uint32_t count, const Vec3f* weighted) {
  const std::size_t cmc = static_cast<std::size_t>(binding.plan.webJoint);
  const int carpal = binding.segments.arriving[cmc];
  Vec3f thumb(0, 0, 0), other(0, 0, 0), joint(0, 0, 0);
  float weightThumb = 0, weightOther = 0;
  for (std::uint32_t k = 0; k < count; ++k) {
    if (first[k].segment == carpal) {
      joint += weighted[k];
      continue;
    }
    const bool turns = binding.segments.segments[first[k].segment].turnsWithThumb;
    (turns ? thumb : other) += weighted[k];
    (turns ? weightThumb : weightOther) += first[k].weight;
  }
  if (!(weightThumb > 0) || !(weightOther > 0)) {  // no web across the CMC here: the plain sum, in order
    Vec3f sum(0, 0, 0);
    for (std::uint32_t k = 0; k < count; ++k) sum += weighted[k];
    return sum;
  }
  Vec3f arc = formulas::thumbWebArc(pose.joints[cmc].position, thumb, weightThumb, other, weightOther, pose.webArc);
  if (pose.webBulge > 0) {  // the first dorsal interosseous: out along the back's normal (the influences' original normals)
    Vec3f back(0, 0, 0);
    for (std::uint32_t k = 0; k < count; ++k) back += pose.segments[first[k].segment].normalP * first[k].weight;
    arc += safeNormalize(back, Vec3f(0, 0, 0)) * (pose.webBulge * formulas::thumbWebProfile(first, count, weightThumb));
  }
  return joint + arc * (weightThumb + weightOther);
}

void thumbWebOfPose(const skeleton::Skeleton& skel, const JldBinding& binding, std::span<const Mat44f> worldFrames, JldPose& p) {
  const SegmentSet& set = binding.segments;
  p.webArc = p.webBulge = 0;
  for (std::size_t s = 0; s < set.segments.size(); ++s) {
    const Segment& seg = set.segments[s];
    if (seg.webPartner < 0) continue;
    const skeleton::SkeletonJoint& cmc = skel.joints[static_cast<std::size_t>(seg.proximal)];
    const skeleton::SkeletonJoint& parent = skel.joints[static_cast<std::size_t>(cmc.parent)];
    const Mat44f motion = parent.restFrame.inverse() * worldFrames[static_cast<std::size_t>(cmc.parent)];
    const Vec3f unturned = safeNormalize(
        transformDirection(motion, skel.joints[static_cast<std::size_t>(seg.distal)].restPosition - cmc.restPosition), p.segments[s].x);
    p.webArc = formulas::thumbWebArcShare(std::acos(std::clamp(unturned ^ p.segments[s].x, -1.0f, 1.0f)));
    p.webBulge = formulas::thumbWebBulge(webSpan(p, set, s), binding.webSpan);
  }
}


}  // namespace hf::jld
