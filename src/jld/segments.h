// The segments of one side's arm and hand, as the coverings (rigid, JLD, LBS) see them.
//
// A segment runs from a proximal joint P to a distal joint D of the skeleton (skeleton.h): upper
// arm (shoulder -> elbow), forearm (elbow -> wrist), the palm's segments (wrist -> each KNUCKLES1:
// the four metacarpals and the thumb's carpal span to its CMC joint, plus the thumb's metacarpal
// THUMB.KNUCKLES1 -> KNUCKLES2) and the phalanges (the last one ends at a TIP). A segment moves
// with its proximal joint's world frame.
#pragma once

#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <vector>

namespace hf::jld {

enum class SegmentKind {
  Arm,     // upper arm, forearm
  Palm,    // the two-segment (palm) covering: metacarpals, the thumb's carpal span and metacarpal
  Finger,  // phalanges: single-segment covering
};

struct Segment {
  int proximal = -1;  // skeleton joint P; the segment moves with its world frame
  int distal = -1;    // skeleton joint D (a TIP for the last phalanx)
  int previous = -1;  // index of the segment ending at P; -1 for the upper arm
  int next = -1;      // index of the main segment leaving D (SegmentSet::leaving); -1 at a tip
  SegmentKind kind = SegmentKind::Finger;
  bool endsAtTip = false;  // D is a fingertip (an end site, no joint area there)
  // Takes part in JLD's in-between areas (the two-segment covering, jld.h): the palm's segments
  // over their whole length, and the forearm at its wrist end only (its wrist area, where it
  // meets the palm's segments at an angle; never toward the elbow). Not the upper arm, not the
  // phalanges.
  bool inBetween = false;
  // For the thumb's metacarpal (THUMB.KNUCKLES1 -> KNUCKLES2), the palm segment that moves against
  // the others at its CMC joint: the index's metacarpal, the other side of the thumb web (JLD's
  // thumb web, jld_formulas.h); -1 for every other segment, and where the skeleton has no index.
  int webPartner = -1;
  // The thumb's metacarpal and phalanges: they turn about the thumb's CMC joint against the rest of
  // the hand, and a vertex of the thumb web blended between them and the rest is blended along an
  // arc about that joint (formulas::thumbWebArc).
  bool turnsWithThumb = false;
};

struct SegmentSet {
  script::Side side = script::Side::Right;
  std::vector<Segment> segments;  // in skeleton order of their distal joint
  // Per skeleton joint (SegmentSet::arriving.size() == skeleton.size()): the segment ending at the
  // joint and the "main" segment leaving it (toward the child its rest y points at: for the wrist
  // the middle finger's metacarpal), -1 where there is none or the joint is on the other side.
  std::vector<int> arriving, leaving;
};

// The segments of `side` in `skeleton` (a skeleton built by buildDefaultSkeleton, or one with the
// same joint names).
SegmentSet handSegments(const skeleton::Skeleton& skeleton, script::Side side);

// The distance from p to the segment [a, b], and the ratio of its projection clamped to [0, 1]
// (0 when a == b).
float distanceToSegment(const Vec3f& p, const Vec3f& a, const Vec3f& b, float* ratio = nullptr);

// Proximal assignment: the segment nearest to p (ties go to the first, so binding is deterministic).
int nearestSegment(const skeleton::Skeleton& skeleton, const SegmentSet& segments, const Vec3f& p);

}  // namespace hf::jld
