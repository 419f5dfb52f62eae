#include "jld/segments.h"

#include <algorithm>
#include <limits>
#include <string>

namespace hf::jld {

SegmentSet handSegments(const skeleton::Skeleton& skeleton, script::Side side) {
  SegmentSet set;
  set.side = side;
  set.arriving.assign(skeleton.size(), -1);
  set.leaving.assign(skeleton.size(), -1);
  const std::string prefix = std::string(script::kSideNames[static_cast<int>(side)]) + ".";
  for (std::size_t j = 1; j < skeleton.size(); ++j) {
    const skeleton::SkeletonJoint& child = skeleton.joints[j];
    if (child.parent <= 0 || child.name.rfind(prefix, 0) != 0) continue;
    const skeleton::SkeletonJoint& parent = skeleton.joints[static_cast<std::size_t>(child.parent)];
    Segment segment;
    segment.proximal = child.parent;
    segment.distal = static_cast<int>(j);
    segment.previous = set.arriving[static_cast<std::size_t>(child.parent)];
    segment.endsAtTip = child.scriptJoint < 0;
    const bool fromWrist = parent.name.ends_with(".WRIST");
    const bool thumbMetacarpal = parent.name.ends_with(".THUMB.KNUCKLES1");
    const bool arm = parent.name.ends_with(".SHOULDER") || parent.name.ends_with(".ELBOW");
    segment.kind = arm ? SegmentKind::Arm : (fromWrist || thumbMetacarpal) ? SegmentKind::Palm : SegmentKind::Finger;
    const int index = static_cast<int>(set.segments.size());
    set.segments.push_back(segment);
    set.arriving[j] = index;
    // The main leaving segment: the one best aligned with the parent's rest y.
    int& leaving = set.leaving[static_cast<std::size_t>(child.parent)];
    auto alignment = [&](int s) {
      const Vec3f d = skeleton.joints[static_cast<std::size_t>(set.segments[static_cast<std::size_t>(s)].distal)].restPosition -
                      parent.restPosition;
      const Vec3f y(parent.restFrame[1][0], parent.restFrame[1][1], parent.restFrame[1][2]);
      return (d.normalized() ^ y);
    };
    if (leaving < 0 || alignment(index) > alignment(leaving)) leaving = index;
  }
  for (Segment& segment : set.segments) {
    const int after = set.leaving[static_cast<std::size_t>(segment.distal)];
    segment.next = segment.endsAtTip ? -1 : after;
    const bool forearm = segment.kind == SegmentKind::Arm && after >= 0 && set.segments[static_cast<std::size_t>(after)].kind == SegmentKind::Palm;
    segment.inBetween = segment.kind == SegmentKind::Palm || forearm;
  }
  // The thumb web: the thumb's metacarpal and the index's metacarpal (wrist -> INDEX.KNUCKLES1).
  for (Segment& segment : set.segments) {
    segment.turnsWithThumb = skeleton.joints[static_cast<std::size_t>(segment.proximal)].name.starts_with(prefix + "THUMB.");
    if (segment.kind != SegmentKind::Palm || !skeleton.joints[static_cast<std::size_t>(segment.proximal)].name.ends_with(".THUMB.KNUCKLES1")) continue;
    for (std::size_t k = 0; k < set.segments.size(); ++k)
      if (set.segments[k].kind == SegmentKind::Palm && skeleton.joints[static_cast<std::size_t>(set.segments[k].distal)].name == prefix + "INDEX.KNUCKLES1")
        segment.webPartner = static_cast<int>(k);
  }
  return set;
}

float distanceToSegment(const Vec3f& p, const Vec3f& a, const Vec3f& b, float* ratio) {
  const Vec3f ab = b - a;
  const float length2 = ab ^ ab;
  const float t = length2 > 0 ? std::clamp(((p - a) ^ ab) / length2, 0.0f, 1.0f) : 0.0f;
  if (ratio) *ratio = t;
  return (p - (a + ab * t)).length();
}

int nearestSegment(const skeleton::Skeleton& skeleton, const SegmentSet& segments, const Vec3f& p) {
  int best = -1;
  float bestDistance = std::numeric_limits<float>::infinity();
  for (std::size_t s = 0; s < segments.segments.size(); ++s) {
    const Segment& segment = segments.segments[s];
    const float d = distanceToSegment(p, skeleton.joints[static_cast<std::size_t>(segment.proximal)].restPosition,
                                      skeleton.joints[static_cast<std::size_t>(segment.distal)].restPosition);
    if (d < bestDistance) {
      bestDistance = d;
      best = static_cast<int>(s);
    }
  }
  return best;
}

}  // namespace hf::jld
