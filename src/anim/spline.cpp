#include "anim/spline.h"

#include <cstddef>

namespace hf::anim {
namespace {

// One Hermite segment: from key i to key i+1, with the tangents (per unit s) that apply to it.
struct Segment {
  double p0, p1;    // values at the ends
  double m0, m1;    // outgoing tangent of key i, incoming tangent of key i+1
  double duration;  // t_{i+1} - t_i, > 0
  double s;         // (time - t_i) / duration, in [0, 1]
};

enum class Tangent { Outgoing, Incoming };

// Key i's tangent for the segment on its `which` side, already scaled for uneven spacing. End keys
// (and keys whose neighbours are not strictly after / before them) have a zero tangent.
double tangent(std::span<const SplineKey> keys, std::size_t i, Tangent which) {
  if (i == 0 || i + 1 >= keys.size()) return 0;
  const SplineKey& prev = keys[i - 1];
  const SplineKey& key = keys[i];
  const SplineKey& next = keys[i + 1];
  double dtPrev = key.time - prev.time;
  double dtNext = next.time - key.time;
  if (!(dtPrev > 0 && dtNext > 0)) return 0;  // out of order: no defined direction, stop there

  double t = key.tension, c = key.continuity, b = key.bias;
  double chordPrev = key.value - prev.value;
  double chordNext = next.value - key.value;
  double sum = dtPrev + dtNext;
  if (which == Tangent::Outgoing) {
    double d = (1 - t) * (1 + c) * (1 + b) / 2 * chordPrev + (1 - t) * (1 - c) * (1 - b) / 2 * chordNext;
    return d * (2 * dtNext / sum);
  }
  double d = (1 - t) * (1 - c) * (1 + b) / 2 * chordPrev + (1 - t) * (1 + c) * (1 - b) / 2 * chordNext;
  return d * (2 * dtPrev / sum);
}

// The segment containing `time`, for time strictly inside (front.time, back.time) and keys.size() >= 2.
// The binary search is written out (not std::upper_bound) so that unsorted keys are merely a wrong
// answer, not a violated library precondition: it always ends with 0 <= i <= n - 2.
Segment findSegment(std::span<const SplineKey> keys, double time) {
  std::size_t lo = 0, hi = keys.size() - 1;  // invariant (for sorted keys): t_lo <= time < t_hi
  while (hi - lo > 1) {
    std::size_t mid = lo + (hi - lo) / 2;
    if (keys[mid].time <= time) lo = mid;
    else hi = mid;
  }
  Segment segment;
  segment.p0 = keys[lo].value;
  segment.p1 = keys[lo + 1].value;
  segment.duration = keys[lo + 1].time - keys[lo].time;
  segment.m0 = tangent(keys, lo, Tangent::Outgoing);
  segment.m1 = tangent(keys, lo + 1, Tangent::Incoming);
  segment.s = 0;
  if (segment.duration > 0) {  // not so only for unsorted keys; callers then return early
    double s = (time - keys[lo].time) / segment.duration;
    segment.s = s < 0 ? 0.0 : s > 1 ? 1.0 : s;  // keeps NaN as NaN; clamps only for unsorted keys
  }
  return segment;
}

}  // namespace

double evaluateSpline(std::span<const SplineKey> keys, double time) {
  if (keys.empty()) return 0;
  if (time <= keys.front().time || keys.size() == 1) return keys.front().value;
  if (time >= keys.back().time) return keys.back().value;
  Segment g = findSegment(keys, time);
  if (!(g.duration > 0)) return g.p0;
  double s = g.s, s2 = s * s, s3 = s2 * s;
  // Hermite basis, written as p0 + (p1 - p0) h01 + ... so that s = 0 gives p0 exactly and a flat
  // segment (p0 == p1, zero tangents) stays exactly flat.
  double h01 = 3 * s2 - 2 * s3;
  double h10 = s3 - 2 * s2 + s;
  double h11 = s3 - s2;
  return g.p0 + (g.p1 - g.p0) * h01 + g.m0 * h10 + g.m1 * h11;
}

double splineDerivative(std::span<const SplineKey> keys, double time) {
  if (keys.size() < 2) return 0;
  // The first key's tangent is zero, so its right derivative is 0 like the hold before it.
  if (time <= keys.front().time || time >= keys.back().time) return 0;
  Segment g = findSegment(keys, time);
  if (!(g.duration > 0)) return 0;
  double s = g.s, s2 = s * s;
  double dh01 = 6 * s - 6 * s2;
  double dh10 = 3 * s2 - 4 * s + 1;
  double dh11 = 3 * s2 - 2 * s;
  return ((g.p1 - g.p0) * dh01 + g.m0 * dh10 + g.m1 * dh11) / g.duration;
}

}  // namespace hf::anim
