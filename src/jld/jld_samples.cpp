// The segments' basis samples per pose (jld.h, kBasisSamples; basis_samples.h): one sample for the
// single-vertex path (sampleAt), and all of a segment's for JldPoseJob (fillSamples), the same
// formulas with the same operations in the same order, so the same bits.
#include "jld/basis_samples.h"

#include "jld/jld_formulas.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace hf::jld::detail {

namespace {

// The basis at ratio R on one side (external: the back), and where it sits (`origin`).
Basis areaBasis(const JldPose::SegmentFrame& frame, Proximities prox, float ratio, bool external, bool arm, Vec3f& origin) {
  Basis b;
  const float r = ratio;
  const AreaOf where = formulas::areaOf(prox, r);
  // The arm's areas keep the paper's weight and sit on the segment: its joint areas span a tenth
  // of a metre, and the elbow's and wrist's in-between blending is tuned to that (docs/jld.md).
  const float w = arm ? where.t : formulas::areaWeight(where.t);
  if (where.area == 1) {  // area 1, Fig. 8: from the modified normal at the joint to the segment's own
    b.y = lerp(frame.jointYP, frame.normalP, w);
    b.x = lerp(frame.jointXP, frame.x, w);
  } else if (where.area == 2) {  // area 2, the same from the distal joint
    b.y = lerp(frame.jointYD, frame.normalD, w);
    b.x = lerp(frame.jointXD, frame.x, w);
  } else {  // area 3, the buffer (Fig. 9): between the two original normals
    b.y = lerp(frame.normalP, frame.normalD, formulas::bufferRatio(prox, r));
    b.x = frame.x;
  }
  // Internal vertices (Fig. 10): straight between the two modified normals, along the whole segment.
  // Not on the arm: its two ends' normals are a quarter turn apart about the segment (the elbow
  // flexes forward, the wrist toward the palm), and two different interpolations of that turn
  // would tear the surface where the back meets the front; the arm has no muscle inflation.
  if (!external && !arm) b.y = lerp(frame.jointYP, frame.jointYD, r);
  b.x = safeNormalize(b.x, frame.x);
  b.y = safeNormalize(b.y, frame.normalP);
  b.z = safeNormalize(b.x % b.y, perpendicular(b.x));
  if (frame.twist != 0.0f) {  // the proximal joint's twisting, spread along the segment by R
    const float angle = frame.twist * r, c = std::cos(angle), s = std::sin(angle);
    b.x = rotate(b.x, frame.x, c, s);
    b.y = rotate(b.y, frame.x, c, s);
    b.z = rotate(b.z, frame.x, c, s);
  }
  // The origin (jld_formulas.h, jointAreaOrigin): in a joint's area carried along the area's own x,
  // so that the area turns about the joint as one piece (a round knuckle, not a hinge).
  const float length = (frame.distal - frame.proximal).length();
  if (where.area == 1 && !arm) origin = formulas::jointAreaOrigin(frame.proximal, b.x, r * length);
  else if (where.area == 2 && !arm) origin = formulas::jointAreaOrigin(frame.distal, b.x, -(1.0f - r) * length);
  else origin = lerp(frame.proximal, frame.distal, r);
  return b;
}

constexpr int kSamples = kBasisSamples + 1;

#if defined(__SSE2__)
constexpr int kPadded = (kSamples + 3) & ~3;  // four ratios at a time

// Four floats with the operations areaBasis uses, each the scalar one on every lane (SSE2: the same
// correctly rounded results as the scalar instructions), and selects for its branches.
struct F4 {
  __m128 v;
  F4(__m128 x) : v(x) {}  // NOLINT: implicit on purpose
  F4(float x) : v(_mm_set1_ps(x)) {}  // NOLINT
};
inline F4 operator+(F4 a, F4 b) { return _mm_add_ps(a.v, b.v); }
inline F4 operator-(F4 a, F4 b) { return _mm_sub_ps(a.v, b.v); }
inline F4 operator*(F4 a, F4 b) { return _mm_mul_ps(a.v, b.v); }
inline F4 operator/(F4 a, F4 b) { return _mm_div_ps(a.v, b.v); }
inline F4 sqrt4(F4 a) { return _mm_sqrt_ps(a.v); }
inline F4 less(F4 a, F4 b) { return _mm_cmplt_ps(a.v, b.v); }  // all ones where a < b (false with a NaN)
inline F4 negated(F4 a) { return _mm_xor_ps(a.v, _mm_set1_ps(-0.0f)); }  // the sign flipped, as unary minus
inline F4 either(F4 m, F4 n) { return _mm_or_ps(m.v, n.v); }
inline F4 select(F4 mask, F4 a, F4 b) { return _mm_or_ps(_mm_and_ps(mask.v, a.v), _mm_andnot_ps(mask.v, b.v)); }
inline F4 select(bool c, F4 a, F4 b) { return c ? a : b; }

// One side's samples of a segment, as areaBasis computes each, four ratios at a time (selects for
// its branches: both sides' arithmetic is done on every lane, the same operations in the same
// order). A lane whose normalisation would take safeNormalize's fallback is flagged and recomputed
// by areaBasis itself. Components of `out`: origin, x, y, z (3 each), kPadded ratios each.
template <bool kTwisted>
void sideSamples(const JldPose::SegmentFrame& f, Proximities prox, const float* knots, bool external, bool arm, const float* cosTwist,
                 const float* sinTwist, float length, float* out, std::int32_t* fallback) {
  const float span = 1.0f - prox.d - prox.p;
  const bool internal = !external && !arm;
  const F4 zero(0.0f), one(1.0f), tiny(1e-14f), huge(std::numeric_limits<float>::max());
  for (int k = 0; k < kPadded; k += 4) {
    const F4 r = _mm_loadu_ps(knots + k);
    // formulas::areaOf, areaWeight and bufferRatio.
    const F4 a1 = less(r, prox.p), a2 = _mm_andnot_ps(a1.v, less(F4(1.0f) - prox.d, r).v), joint = either(a1, a2);
    const F4 t = select(a1, r / prox.p, select(a2, (one - r) / prox.d, one));
    const F4 w = select(arm, t, t * (F4(2.0f) - t));
    const F4 q = (r - prox.p) / span;
    const F4 buffer = span > 1e-6f ? select(less(q, zero), zero, select(less(one, q), one, q)) : F4(0.5f);
    // y from (ya, yb, yw), x from (xa, the segment's, w) in the joint areas, the segment's in the buffer.
    const F4 yw = select(joint, w, buffer);
    F4 y[3] = {zero, zero, zero}, x[3] = {zero, zero, zero};
    for (int i = 0; i < 3; ++i) {
      const F4 ya = select(a1, f.jointYP[i], select(a2, f.jointYD[i], f.normalP[i]));
      const F4 yb = select(a1, f.normalP[i], f.normalD[i]);
      y[i] = internal ? F4(f.jointYP[i]) + (F4(f.jointYD[i]) - f.jointYP[i]) * r : ya + (yb - ya) * yw;
      const F4 xa = select(a1, f.jointXP[i], f.jointXD[i]);
      x[i] = select(joint, xa + (F4(f.x[i]) - xa) * w, f.x[i]);
    }
    const F4 lx = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
    const F4 ly = y[0] * y[0] + y[1] * y[1] + y[2] * y[2];
    const F4 sx = sqrt4(lx), sy = sqrt4(ly);
    for (int i = 0; i < 3; ++i) x[i] = x[i] / sx, y[i] = y[i] / sy;
    F4 z[3] = {x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]};
    const F4 lz = z[0] * z[0] + z[1] * z[1] + z[2] * z[2];
    const F4 sz = sqrt4(lz);
    for (int i = 0; i < 3; ++i) z[i] = z[i] / sz;
    // safeNormalize's test, !(length2 > 1e-14) || !isfinite(length2), on any of the three.
    const auto unusable = [&](F4 l) { return either(_mm_cmpngt_ps(l.v, tiny.v), _mm_cmpnle_ps(l.v, huge.v)); };
    const F4 bad = either(either(unusable(lx), unusable(ly)), unusable(lz));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(fallback + k), _mm_castps_si128(bad.v));
    if constexpr (kTwisted) {  // rotate() about the segment by R times the twist
      const F4 c = _mm_loadu_ps(cosTwist + k), s = _mm_loadu_ps(sinTwist + k);
      const F4 u[3] = {f.x[0], f.x[1], f.x[2]};
      const auto turn = [&](F4 (&e)[3]) {
        const F4 cr[3] = {u[1] * e[2] - u[2] * e[1], u[2] * e[0] - u[0] * e[2], u[0] * e[1] - u[1] * e[0]};
        const F4 d = u[0] * e[0] + u[1] * e[1] + u[2] * e[2];
        const F4 m = d * (one - c);
        const F4 e0 = e[0] * c + cr[0] * s + u[0] * m, e1 = e[1] * c + cr[1] * s + u[1] * m, e2 = e[2] * c + cr[2] * s + u[2] * m;
        e[0] = e0, e[1] = e1, e[2] = e2;
      };
      turn(x);
      turn(y);
      turn(z);
    }
    const F4 along1 = r * length, along2 = negated(one - r) * length;
    for (int i = 0; i < 3; ++i) {
      const F4 onSegment = F4(f.proximal[i]) + (F4(f.distal[i]) - f.proximal[i]) * r;
      const F4 inJoint = select(a1, F4(f.proximal[i]) + x[i] * along1, F4(f.distal[i]) + x[i] * along2);
      _mm_storeu_ps(out + i * kPadded + k, select(arm, onSegment, select(joint, inJoint, onSegment)).v);
      _mm_storeu_ps(out + (3 + i) * kPadded + k, x[i].v);
      _mm_storeu_ps(out + (6 + i) * kPadded + k, y[i].v);
      _mm_storeu_ps(out + (9 + i) * kPadded + k, z[i].v);
    }
  }
}
#endif

}  // namespace

JldPose::BasisSample sampleAt(const JldBinding& binding, const JldPose::SegmentFrame& frame, std::size_t s, bool palmSide, int k) {
  const Segment& segment = binding.segments.segments[s];
  const float r = binding.knots[s * static_cast<std::size_t>(kSamples) + static_cast<std::size_t>(k)];
  Vec3f origin;
  const Basis b = areaBasis(frame, proximities(binding, segment), r, !palmSide, segment.kind == SegmentKind::Arm, origin);
  return {origin, b.x, b.y, b.z};
}

#if !defined(__SSE2__)
void fillSamples(const JldBinding& binding, JldPose& pose, std::size_t s) {  // no SSE2: one by one
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < kSamples; ++k)
      pose.samples[sampleIndex(s, side == 1) + static_cast<std::size_t>(k)] = sampleAt(binding, pose.segments[s], s, side == 1, k);
}
#else
void fillSamples(const JldBinding& binding, JldPose& pose, std::size_t s) {
  const Segment& segment = binding.segments.segments[s];
  const JldPose::SegmentFrame& frame = pose.segments[s];
  const Proximities prox = proximities(binding, segment);
  const bool arm = segment.kind == SegmentKind::Arm;
  const bool twisted = frame.twist != 0.0f;
  alignas(16) float knots[kPadded], cosTwist[kPadded], sinTwist[kPadded];
  for (int k = 0; k < kPadded; ++k) {  // padded with the last ratio; the twist's angles scalar (libm's cos and sin)
    knots[k] = binding.knots[s * static_cast<std::size_t>(kSamples) + static_cast<std::size_t>(std::min(k, kSamples - 1))];
    const float angle = twisted ? frame.twist * knots[k] : 0.0f;
    cosTwist[k] = twisted ? std::cos(angle) : 1.0f;
    sinTwist[k] = twisted ? std::sin(angle) : 0.0f;
  }
  const float length = (frame.distal - frame.proximal).length();
  for (int side = 0; side < 2; ++side) {
    alignas(16) float out[12 * kPadded];
    alignas(16) std::int32_t fallback[kPadded];
    if (twisted) sideSamples<true>(frame, prox, knots, side == 0, arm, cosTwist, sinTwist, length, out, fallback);
    else sideSamples<false>(frame, prox, knots, side == 0, arm, cosTwist, sinTwist, length, out, fallback);
    JldPose::BasisSample* samples = &pose.samples[sampleIndex(s, side == 1)];
    for (int k = 0; k < kSamples; ++k) {
      if (fallback[k]) {
        samples[k] = sampleAt(binding, frame, s, side == 1, k);
        continue;
      }
      const auto at = [&](int c) { return Vec3f(out[c * kPadded + k], out[(c + 1) * kPadded + k], out[(c + 2) * kPadded + k]); };
      samples[k] = {at(0), at(3), at(6), at(9)};
    }
  }
}
#endif

}  // namespace hf::jld::detail
