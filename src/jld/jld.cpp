#include "jld/jld.h"

#include "jld/jld_formulas.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace hf::jld {

namespace {

Vec3f row(const Mat44f& m, int i) { return Vec3f(m[i][0], m[i][1], m[i][2]); }

// Unit v, or the fallback (assumed unit) when v is too short or not finite: no NaN ever leaves here.
Vec3f safeNormalize(const Vec3f& v, const Vec3f& fallback) {
  const float length2 = v ^ v;
  if (!(length2 > 1e-14f) || !std::isfinite(length2)) return fallback;
  return v / std::sqrt(length2);
}

Vec3f lerp(const Vec3f& a, const Vec3f& b, float t) { return a + (b - a) * t; }

constexpr float kFoldMargin = 0.6f;

// Right-handed rotation of v about the unit axis u (Rodrigues), with cos and sin given.
Vec3f rotate(const Vec3f& v, const Vec3f& u, float c, float s) { return v * c + (u % v) * s + u * ((u ^ v) * (1.0f - c)); }

// Any unit vector perpendicular to the unit u, deterministic.
Vec3f perpendicular(const Vec3f& u) {
  const Vec3f other = std::abs(u.x) < 0.9f ? Vec3f(1, 0, 0) : Vec3f(0, 1, 0);
  return (u % other).normalized();
}

// A segment's area proximities: its share of the joint areas at P and at D (0 at a TIP, 2/3 of
// the distal joint's ROUNDING on the proximal side of that joint).
struct Proximities {
  float p, d;
};
Proximities proximities(const JldBinding& binding, const Segment& segment) {
  const float p = binding.parameters[static_cast<std::size_t>(segment.proximal)].proximity;
  const float d = segment.endsAtTip ? 0.0f : binding.parameters[static_cast<std::size_t>(segment.distal)].proximity * (2.0f / 3.0f);
  return {std::clamp(p, 0.0f, 0.5f), std::clamp(d, 0.0f, 0.45f)};
}

// Where ratio R lies along a segment (Fig. 6): area 1 (proximal joint), 2 (distal joint) or 3
// (the buffer), and in areas 1 and 2 the area-relative ratio t, 0 at the joint.
struct AreaOf {
  int area;
  float t;
};
AreaOf areaOf(Proximities prox, float r) {
  if (r < prox.p) return {1, r / prox.p};
  if (r > 1.0f - prox.d) return {2, (1.0f - r) / prox.d};
  return {3, 1.0f};
}

// One influence's coordinate basis at ratio R (DESIGN 5; Fig. 8, 9, 10).
struct Basis {
  Vec3f x, y, z;
};

Basis areaBasis(const JldPose::SegmentFrame& frame, Proximities prox, float ratio, bool external, bool arm) {
  Basis b;
  const float r = ratio;
  const AreaOf where = areaOf(prox, r);
  if (where.area == 1) {  // area 1, Fig. 8: from the modified normal at the joint to the segment's own
    b.y = lerp(frame.jointYP, frame.normalP, where.t);
    b.x = lerp(frame.jointXP, frame.x, where.t);
  } else if (where.area == 2) {  // area 2, the same from the distal joint
    b.y = lerp(frame.jointYD, frame.normalD, where.t);
    b.x = lerp(frame.jointXD, frame.x, where.t);
  } else {  // area 3, the buffer (Fig. 9): between the two original normals
    const float span = 1.0f - prox.d - prox.p;
    const float r2 = span > 1e-6f ? std::clamp((r - prox.p) / span, 0.0f, 1.0f) : 0.5f;
    b.y = lerp(frame.normalP, frame.normalD, r2);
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
  return b;
}

// c such that d = c.x x + c.y y + c.z z (Cramer's rule); B is never singular here (z is x cross y
// normalised, det = |x cross y|) unless x is along y, which areaBasis avoids at bind time.
Vec3f solveBasis(const Basis& b, const Vec3f& d) {
  const Vec3f yz = b.y % b.z;
  float det = b.x ^ yz;
  if (std::abs(det) < 1e-6f) det = det < 0 ? -1e-6f : 1e-6f;
  return Vec3f(d ^ yz, b.x ^ (d % b.z), b.x ^ (b.y % d)) / det;
}

// The two basis samples around an influence's R, interpolated.
JldPose::BasisSample interpolatedBasis(const JldPose::BasisSample* samples, float f) {
  const JldPose::BasisSample& a = samples[0];
  const JldPose::BasisSample& b = samples[1];
  return {lerp(a.origin, b.origin, f), lerp(a.x, b.x, f), lerp(a.y, b.y, f), lerp(a.z, b.z, f)};
}

std::size_t sampleIndex(std::size_t segment, bool palmSide) {
  return (segment * 2 + (palmSide ? 1 : 0)) * static_cast<std::size_t>(kBasisSamples + 1);
}

// The map of one influence, written once for the job's vectorised batches and for single
// vertices (so that both give the same bits): the interpolated basis sample, the coordinates
// modified by joint rounding and muscle inflation, the final vertex. `a` and `b` are the two
// basis samples, `f` the influence's fraction between them, `thickness` the palm's factor.
// The basis samples and frame values a batch shares, as plain floats (so the batch loop keeps
// them in registers).
struct BatchConstants {
  float o0[3], od[3], x0[3], xd[3], y0[3], yd[3], z0[3], zd[3];  // sample a, and b - a
  float roundP, roundDelta, muscle, limit;
};
BatchConstants batchConstants(const JldPose::BasisSample& a, const JldPose::BasisSample& b, const JldPose::SegmentFrame& frame) {
  BatchConstants k;
  for (int i = 0; i < 3; ++i) {
    k.o0[i] = a.origin[i];
    k.od[i] = b.origin[i] - a.origin[i];
    k.x0[i] = a.x[i];
    k.xd[i] = b.x[i] - a.x[i];
    k.y0[i] = a.y[i];
    k.yd[i] = b.y[i] - a.y[i];
    k.z0[i] = a.z[i];
    k.zd[i] = b.z[i] - a.z[i];
  }
  k.roundP = frame.roundP;
  k.roundDelta = frame.roundD - frame.roundP;
  k.muscle = frame.muscle;
  k.limit = frame.internalHeightLimit;
  return k;
}
inline __attribute__((always_inline)) void mapSlot(const BatchConstants k, float f, float cx, float cyIn, float czIn, float roundY,
                                                   float roundZ, float muscle, float bell, float distal, float thickness, float& px,
                                                   float& py, float& pz) {
  // Joint rounding (6.1) at the area's joint: on the back c_y and c_z grow; on the palm side only
  // c_z, fading to 0 at its midline (sin^2 phi), so that the surface stays continuous where the
  // back meets the palm. Muscle inflation (6.2) on the palm side: c_y grows.
  const float rounding = k.roundP + k.roundDelta * distal;
  float cy = cyIn * thickness * (1.0f + rounding * roundY) * (1.0f + k.muscle * muscle);
  const float cz = czIn * (1.0f + rounding * roundZ);
  // The fold guard, released toward both joints (bell = 4 R (1 - R) -> 0) where the neighbouring
  // segment's map must meet this one's unchanged.
  const float cap = k.limit / (bell > 1e-20f ? bell : 1e-20f);
  cy = cy > cap ? cap : (cy < -cap ? -cap : cy);
  px = (k.o0[0] + k.od[0] * f) + (k.x0[0] + k.xd[0] * f) * cx + (k.y0[0] + k.yd[0] * f) * cy + (k.z0[0] + k.zd[0] * f) * cz;
  py = (k.o0[1] + k.od[1] * f) + (k.x0[1] + k.xd[1] * f) * cx + (k.y0[1] + k.yd[1] * f) * cy + (k.z0[1] + k.zd[1] * f) * cz;
  pz = (k.o0[2] + k.od[2] * f) + (k.x0[2] + k.xd[2] * f) * cx + (k.y0[2] + k.yd[2] * f) * cy + (k.z0[2] + k.zd[2] * f) * cz;
}

// One batch's slots (restrict parameters: what lets the compiler vectorise the loop).
void mapBatch(const BatchConstants k, std::size_t count, const float* __restrict fraction, const float* __restrict cx,
              const float* __restrict cy, const float* __restrict cz, const float* __restrict weight, const float* __restrict roundY,
              const float* __restrict roundZ, const float* __restrict muscle, const float* __restrict bell,
              const float* __restrict distal, const float* __restrict thickness, float* __restrict ox, float* __restrict oy,
              float* __restrict oz) {
  for (std::size_t i = 0; i < count; ++i) {
    float px, py, pz;
    mapSlot(k, fraction[i], cx[i], cy[i], cz[i], roundY[i], roundZ[i], muscle[i], bell[i], distal[i], thickness[i], px, py, pz);
    ox[i] = px * weight[i];
    oy[i] = py * weight[i];
    oz[i] = pz * weight[i];
  }
}

JldPose::BasisSample sampleAt(const JldBinding& binding, const JldPose::SegmentFrame& frame, std::size_t s, bool palmSide, int k);

// One influence's map: from the pose's samples, or (a pose without them: the single-vertex path)
// from the two samples computed here, with the same function and so the same bits.
Vec3f mapInfluence(const JldBinding& binding, const JldPose& pose, const Influence& influence, float thickness) {
  JldPose::BasisSample pair[2];
  const JldPose::BasisSample* s = pair;
  if (pose.samples.empty()) {
    pair[0] = sampleAt(binding, pose.segments[influence.segment], influence.segment, influence.palmSide, influence.sample);
    pair[1] = sampleAt(binding, pose.segments[influence.segment], influence.segment, influence.palmSide, influence.sample + 1);
  } else {
    s = &pose.samples[sampleIndex(influence.segment, influence.palmSide) + influence.sample];
  }
  const BatchConstants k = batchConstants(s[0], s[1], pose.segments[influence.segment]);
  Vec3f p;
  mapSlot(k, influence.fraction, influence.coords.x, influence.coords.y, influence.coords.z, influence.roundY, influence.roundZ,
          influence.muscle, influence.bell, influence.distalEnd ? 1.0f : 0.0f, thickness, p.x, p.y, p.z);
  return p;
}

// The palm's thickness factor of a vertex with several influences (deformInfluences below).
float thicknessOf(const JldPose& pose, const Influence* first, std::uint32_t count);

Vec3f deformInfluences(const JldBinding& binding, const JldPose& pose, const Influence* first, std::uint32_t count) {
  if (count == 1) return mapInfluence(binding, pose, *first, 1.0f);
  const float thickness = thicknessOf(pose, first, count);
  Vec3f sum(0, 0, 0);
  for (std::uint32_t k = 0; k < count; ++k) sum += mapInfluence(binding, pose, first[k], thickness) * first[k].weight;
  return sum;
}

float thicknessOf(const JldPose& pose, const Influence* first, std::uint32_t count) {
  // The palm's virtual segments (section 4): the thickness factor 1 - sum over pairs k < l of
  // 2 w_k w_l (1 - F_kl), F_kl the scale factor of the virtual segment between the two
  // projections. Symmetric in the influences (so continuous where two segments swap roles as
  // the nearest) and exactly 1 at the initial pose.
  Vec3f projections[kMaxInfluences];
  count = std::min<std::uint32_t>(count, kMaxInfluences);
  for (std::uint32_t k = 0; k < count; ++k) {
    const JldPose::SegmentFrame& frame = pose.segments[first[k].segment];
    projections[k] = lerp(frame.proximal, frame.distal, first[k].ratio);
  }
  float thickness = 1.0f;
  for (std::uint32_t l = 1; l < count; ++l)
    for (std::uint32_t k = 0; k < l; ++k) {
      if (first[l].pairLength[k] < 0) continue;  // a rigid pair
      const float final = (projections[l] - projections[k]).length();
      thickness -= 2.0f * first[k].weight * first[l].weight * (1.0f - formulas::virtualScale(first[l].pairLength[k], final));
    }
  return thickness;
}

// The sample ratios of a segment: kAreaSamples intervals in each area (an empty area at a
// fingertip gives empty intervals at R = 1).
void segmentKnots(Proximities prox, float* knots) {
  for (int k = 0; k <= kAreaSamples; ++k) {
    const float u = static_cast<float>(k) / kAreaSamples;
    knots[k] = prox.p * u;
    knots[kAreaSamples + k] = prox.p + (1.0f - prox.d - prox.p) * u;
    knots[2 * kAreaSamples + k] = (1.0f - prox.d) + prox.d * u;
  }
  knots[kBasisSamples] = 1.0f;
}

// The interval of `knots` around R (the last non-empty one for R = 1) and where R lies in it.
void locate(const float* knots, float ratio, std::uint16_t& sample, float& fraction) {
  int k = 0;
  while (k + 1 < kBasisSamples && (knots[k + 1] < ratio || (knots[k + 1] == ratio && knots[k + 2] > knots[k + 1] && ratio < 1.0f))) ++k;
  while (k > 0 && !(knots[k + 1] > knots[k])) --k;  // an empty interval (a fingertip's area 2)
  const float width = knots[k + 1] - knots[k];
  sample = static_cast<std::uint16_t>(k);
  fraction = width > 0 ? std::clamp((ratio - knots[k]) / width, 0.0f, 1.0f) : 0.0f;
}

// The bases of one segment at its kBasisSamples + 1 sample ratios, for the back and the palm side.
JldPose::BasisSample sampleAt(const JldBinding& binding, const JldPose::SegmentFrame& frame, std::size_t s, bool palmSide, int k) {
  const Segment& segment = binding.segments.segments[s];
  const float r = binding.knots[s * static_cast<std::size_t>(kBasisSamples + 1) + static_cast<std::size_t>(k)];
  const Basis b = areaBasis(frame, proximities(binding, segment), r, !palmSide, segment.kind == SegmentKind::Arm);
  return {lerp(frame.proximal, frame.distal, r), b.x, b.y, b.z};
}

void fillSamples(const JldBinding& binding, JldPose& pose, std::size_t s) {
  for (int side = 0; side < 2; ++side) {
    JldPose::BasisSample* out = &pose.samples[sampleIndex(s, side == 1)];
    for (int k = 0; k <= kBasisSamples; ++k) out[k] = sampleAt(binding, pose.segments[s], s, side == 1, k);
  }
}

}  // namespace

std::vector<JointParameters> jointParameters(const skeleton::Skeleton& skeleton, const script::Program& program) {
  std::vector<JointParameters> out(skeleton.size());
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    JointParameters& p = out[j];
    const int scriptJoint = skeleton.joints[j].scriptJoint;
    if (scriptJoint < 0) continue;  // root and tips: no joint area, no effects
    const script::JointSettings& s = program.joint(script::jointAt(scriptJoint));  // a default Program has the defaults
    p.inflation = static_cast<float>(s.inflation);
    p.proximity = static_cast<float>(s.rounding);
    p.muscle = static_cast<float>(s.muscle);
    p.musclePeak = static_cast<float>(s.musclePeak);
    p.maxFlexion = radians(static_cast<float>(s.limits[static_cast<int>(script::Dof::Flexion)]));
    if (!(p.maxFlexion > 0)) p.maxFlexion = radians(90.0f);
  }
  return out;
}

bool JldPoseJob::Validate() const {
  if (!skeleton || !binding || !pose || !out) return false;
  if (worldFrames.size() != skeleton->size()) return false;
  if (!verticalFlexion.empty() && verticalFlexion.size() != skeleton->size()) return false;
  if (binding->parameters.size() != skeleton->size() || binding->initialFlexion.size() != skeleton->size()) return false;
  if (binding->segments.arriving.size() != skeleton->size() || binding->segments.leaving.size() != skeleton->size()) return false;
  if (binding->knots.size() != binding->segments.segments.size() * static_cast<std::size_t>(kBasisSamples + 1)) return false;
  for (const Segment& s : binding->segments.segments)
    if (s.proximal <= 0 || s.distal <= 0 || static_cast<std::size_t>(std::max(s.proximal, s.distal)) >= skeleton->size()) return false;
  return true;
}

bool JldPoseJob::Run() const {
  if (!Validate()) return false;
  const skeleton::Skeleton& skel = *skeleton;
  const SegmentSet& set = binding->segments;
  JldPose& p = *out;
  p.joints.resize(skel.size());
  p.segments.resize(set.segments.size());

  // Each joint's twisting (signed as forward kinematics applies it) and its posed x axis in the
  // world without the twist (a = cos(tw) X + sin(tw) Z undoes the twist about y): the rest flexion
  // axis turned by the abduction and carried rigidly by the flexion. With a PIVOT that is not the
  // axis the flexion turned about, and must not be: the segment's tissue moves rigidly with its
  // frame, so a pivot without flexion leaves every vertex where it was. The joint's bisecting
  // basis below needs no pivot either (at pivot 90 both normals are the fold's axis). And the
  // unabducted rest axis carried by the parent, which the segment arriving at the joint uses.
  auto twistOf = [&](int joint) -> float {
    const int scriptJoint = skel.joints[static_cast<std::size_t>(joint)].scriptJoint;
    if (scriptJoint < 0) return 0.0f;
    const script::JointRef ref = script::jointAt(scriptJoint);
    if (!script::hasDof(ref.kind, script::Dof::Twisting)) return 0.0f;
    const float t = pose->joints[static_cast<std::size_t>(scriptJoint)].twisting;
    return std::isfinite(t) ? (ref.side == script::Side::Left ? -t : t) : 0.0f;
  };
  auto axisOf = [&](int joint) {
    const Mat44f& w = worldFrames[static_cast<std::size_t>(joint)];
    const float t = twistOf(joint);
    return safeNormalize(row(w, 0) * std::cos(t) + row(w, 2) * std::sin(t), Vec3f(1, 0, 0));
  };
  auto restAxisOf = [&](int joint) {
    const skeleton::SkeletonJoint& j = skel.joints[static_cast<std::size_t>(joint)];
    const skeleton::SkeletonJoint& parent = skel.joints[static_cast<std::size_t>(j.parent)];
    const Mat44f motion = parent.restFrame.inverse() * worldFrames[static_cast<std::size_t>(j.parent)];
    return safeNormalize(transformDirection(motion, row(j.restFrame, 0)), axisOf(joint));
  };
  auto positionOf = [&](int joint) { return row(worldFrames[static_cast<std::size_t>(joint)], 3); };
  auto directionOf = [&](int s) {
    const Segment& seg = set.segments[static_cast<std::size_t>(s)];
    return safeNormalize(positionOf(seg.distal) - positionOf(seg.proximal), row(worldFrames[static_cast<std::size_t>(seg.proximal)], 1));
  };

  // Joints: position, flexion ratio, and the joint basis both segments meeting there share.
  for (std::size_t j = 0; j < skel.size(); ++j) {
    JldPose::Joint& joint = p.joints[j];
    joint.position = positionOf(static_cast<int>(j));
    const float flexion = verticalFlexion.empty() ? 0.0f : verticalFlexion[j];
    const JointParameters& params = binding->parameters[j];
    const float ratio = (flexion - binding->initialFlexion[j]) / params.maxFlexion;
    joint.flexionRatio = std::isfinite(ratio) ? std::clamp(ratio, 0.0f, 1.0f) : 0.0f;
    const int arriving = set.arriving[j], leaving = set.leaving[j];
    if (arriving < 0 && leaving < 0) continue;
    Vec3f xIn(0, 0, 0), nIn(0, 0, 0), xOut(0, 0, 0), nOut(0, 0, 0);
    if (arriving >= 0) {
      xIn = directionOf(arriving);
      nIn = safeNormalize(xIn % restAxisOf(static_cast<int>(j)), perpendicular(xIn));
    }
    if (leaving >= 0) {
      xOut = directionOf(leaving);
      nOut = safeNormalize(xOut % axisOf(static_cast<int>(j)), perpendicular(xOut));
    }
    if (arriving >= 0 && leaving >= 0) {
      // Folded back completely (flexion 180): the mean direction is the outside of the fold.
      joint.y = safeNormalize(nIn + nOut, xIn);
      joint.x = safeNormalize(xIn + xOut, nIn * -1.0f);
    } else if (leaving >= 0) {
      joint.x = xOut;
      joint.y = nOut;
    } else {
      joint.x = xIn;
      joint.y = nIn;
    }
    joint.z = safeNormalize(joint.x % joint.y, perpendicular(joint.x));
  }

  // Segments: ends, direction, original normals at both ends, the joint bases as seen from here.
  for (std::size_t s = 0; s < set.segments.size(); ++s) {
    const Segment& seg = set.segments[s];
    JldPose::SegmentFrame& f = p.segments[s];
    f.proximal = positionOf(seg.proximal);
    f.distal = positionOf(seg.distal);
    f.x = directionOf(static_cast<int>(s));
    f.twist = twistOf(seg.proximal);
    f.normalP = safeNormalize(f.x % axisOf(seg.proximal), perpendicular(f.x));
    f.normalD = safeNormalize(f.x % restAxisOf(seg.distal), f.normalP);
    const JldPose::Joint& jp = p.joints[static_cast<std::size_t>(seg.proximal)];
    const JldPose::Joint& jd = p.joints[static_cast<std::size_t>(seg.distal)];
    f.jointXP = jp.x;
    f.jointYP = jp.y;
    f.jointXD = jd.x;
    f.jointYD = jd.y;
    if (seg.endsAtTip) {  // a fingertip is no joint: the segment stays itself to its end
      f.jointXD = f.x;
      f.jointYD = f.normalD;
    }
    // The fold guard (see JldPose::SegmentFrame): the tissue is squeezed to 60 % of the height at
    // which it would fold (a margin for the mesh's own triangles), rather than folded through itself.
    const float turn = std::acos(std::clamp(f.jointYP ^ f.jointYD, -1.0f, 1.0f));
    const float length = (f.distal - f.proximal).length();
    const float initialTurn = s < binding->initialTurn.size() ? binding->initialTurn[s] : turn;
    f.turn = turn;
    f.internalHeightLimit = turn - initialTurn > 1e-3f ? kFoldMargin * length / (turn - initialTurn) : 1e30f;
    if (f.twist != 0.0f) {  // the distal end's vectors without this segment's own twist
      const float c = std::cos(-f.twist), sn = std::sin(-f.twist);
      f.normalD = rotate(f.normalD, f.x, c, sn);
      f.jointXD = rotate(f.jointXD, f.x, c, sn);
      f.jointYD = rotate(f.jointYD, f.x, c, sn);
    }
    const JointParameters& pp = binding->parameters[static_cast<std::size_t>(seg.proximal)];
    const JointParameters& pd = binding->parameters[static_cast<std::size_t>(seg.distal)];
    f.roundP = pp.inflation * jp.flexionRatio;
    f.roundD = seg.endsAtTip ? 0.0f : pd.inflation * jd.flexionRatio;
    f.muscle = seg.kind == SegmentKind::Arm ? 0.0f : pp.muscle * jp.flexionRatio;
  }
  if (!samples) {  // for single vertices: they compute the two samples they need
    p.samples.clear();
    return true;
  }
  p.samples.resize(set.segments.size() * 2 * static_cast<std::size_t>(kBasisSamples + 1));
  // The samples are most of this job's work: one task per segment.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, set.segments.size(), 1), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t s = range.begin(); s != range.end(); ++s) fillSamples(*binding, p, s);
  });
  return true;
}

void bindPoint(const JldBinding& binding, const JldPose& initial, const Vec3f& rest, int ownSegment, std::vector<Influence>& out) {
  const std::vector<Segment>& segments = binding.segments.segments;
  if (segments.empty() || initial.segments.size() != segments.size()) return;
  if (initial.samples.size() != segments.size() * 2 * static_cast<std::size_t>(kBasisSamples + 1)) return;  // needs the samples
  auto distanceTo = [&](std::size_t s, float* ratio) {
    return distanceToSegment(rest, initial.segments[s].proximal, initial.segments[s].distal, ratio);
  };
  // Proximal assignment: the nearest segment in the initial pose (ties: the first).
  std::size_t own = segments.size();
  float ownDistance = std::numeric_limits<float>::infinity(), ownRatio = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    float ratio;
    const float d = distanceTo(s, &ratio);
    if (d < ownDistance) {
      ownDistance = d;
      own = s;
      ownRatio = ratio;
    }
  }
  if (ownSegment >= 0 && static_cast<std::size_t>(ownSegment) < segments.size()) {
    own = static_cast<std::size_t>(ownSegment);
    distanceTo(own, &ownRatio);
  }
  // The in-between areas (the two-segment covering, widened to the forearm's wrist end): every
  // in-between segment k near the vertex gets the share rho_k = inBetweenShare(d_min, d_k), with
  // d_min the distance to the nearest segment of all, so the shares depend on the position alone
  // and are continuous over the surface. Shares summing to P >= 1 are normalised; below 1 the
  // vertex's own segment takes the rest (at a finger's base: its own map, which there equals the
  // metacarpal's, the joint map of KNUCKLES1).
  // Only the kMaxInfluences largest shares count, each less the next one's (so that a share
  // leaving the top reaches 0 there first: still continuous).
  std::pair<float, std::size_t> shares[kMaxInfluences + 1];
  int kept = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (!segments[s].inBetween) continue;
    const float share = formulas::inBetweenShare(ownDistance, distanceTo(s, nullptr));
    if (!(share > 0)) continue;
    int at = kept < kMaxInfluences + 1 ? kept++ : kMaxInfluences + 1;
    if (at == kMaxInfluences + 1) {
      if (share <= shares[kMaxInfluences].first) continue;
      at = kMaxInfluences;
    }
    shares[at] = {share, s};
    for (; at > 0 && (shares[at].first > shares[at - 1].first || (shares[at].first == shares[at - 1].first && shares[at].second < shares[at - 1].second)); --at)
      std::swap(shares[at], shares[at - 1]);
  }
  const float floor = kept > kMaxInfluences ? shares[kMaxInfluences].first : 0.0f;
  kept = std::min(kept, kMaxInfluences);
  float total = 0, ownShare = 0;
  std::pair<float, std::size_t> partners[kMaxInfluences];
  int partnerCount = 0;
  for (int k = 0; k < kept; ++k) {
    const float share = shares[k].first - floor;
    if (!(share > 0)) continue;
    total += share;
    if (shares[k].second == own) ownShare = share;
    else partners[partnerCount++] = {share, shares[k].second};
  }
  // The own segment is kept (first) even when its share is not among the largest: at most
  // kMaxInfluences - 1 partners then.
  if (ownShare == 0 && partnerCount == kMaxInfluences) {
    total -= partners[--partnerCount].first;
  }
  const float scale = total > 1.0f ? 1.0f / total : 1.0f;
  const float ownWeight = total > 1.0f ? ownShare / total : ownShare + (1.0f - total);

  const std::size_t firstIndex = out.size();
  auto addInfluence = [&](std::size_t s, float ratio, float weight) {
    Influence influence;
    influence.segment = static_cast<std::uint16_t>(s);
    influence.weight = weight;
    influence.ratio = ratio;
    locate(&binding.knots[s * static_cast<std::size_t>(kBasisSamples + 1)], ratio, influence.sample, influence.fraction);
    const Segment& segment = segments[s];
    const bool arm = segment.kind == SegmentKind::Arm;
    const JldPose::BasisSample outside = interpolatedBasis(&initial.samples[sampleIndex(s, false) + influence.sample], influence.fraction);
    const Vec3f offset = rest - outside.origin;
    influence.external = (offset ^ outside.y) > 0 ? 1 : 0;
    influence.palmSide = !influence.external && !arm;
    const JldPose::BasisSample basis =
        influence.palmSide ? interpolatedBasis(&initial.samples[sampleIndex(s, true) + influence.sample], influence.fraction) : outside;
    const Basis b{basis.x, basis.y, basis.z};
    influence.coords = solveBasis(b, offset);
    const float length = offset.length(), yLength = basis.y.length();
    const float cosPhi = length > 1e-9f && yLength > 1e-9f ? (offset ^ basis.y) / (length * yLength) : 1.0f;
    influence.sinPhi2 = std::clamp(1.0f - cosPhi * cosPhi, 0.0f, 1.0f);
    // Where along the segment: the area, its joint and the area-relative ratio t (Fig. 6).
    const Proximities prox = proximities(binding, segment);
    const AreaOf where = areaOf(prox, ratio);
    influence.area = static_cast<std::uint8_t>(where.area);
    influence.distalEnd = where.area == 2 ? 1 : 0;
    const float profile = where.area == 3 ? 0.0f : formulas::roundingAmount(1.0f, 1.0f, where.t);  // (1 - t)^2
    influence.roundY = influence.external ? profile : 0.0f;
    influence.roundZ = profile * influence.sinPhi2;
    const JointParameters& p = binding.parameters[static_cast<std::size_t>(segment.proximal)];
    influence.muscle = influence.palmSide ? formulas::muscleProfile(ratio, p.musclePeak, p.muscleExponents[0], p.muscleExponents[1]) : 0.0f;
    influence.bell = influence.palmSide ? 4.0f * ratio * (1.0f - ratio) : 0.0f;
    // The virtual segments to the vertex's earlier influences, in the initial pose.
    const Vec3f projection = lerp(initial.segments[s].proximal, initial.segments[s].distal, ratio);
    for (std::size_t k = firstIndex; k < out.size() && k - firstIndex < kMaxInfluences - 1; ++k) {
      const Influence& earlier = out[k];
      const Vec3f other = lerp(initial.segments[earlier.segment].proximal, initial.segments[earlier.segment].distal, earlier.ratio);
      // Two segments leaving the same joint move as one (the four metacarpals): F stays 1, skip it.
      // The virtual segment is the palm's (section 4): a pair with the forearm has none.
      const bool rigid = segments[earlier.segment].proximal == segment.proximal;
      const bool palm = segments[earlier.segment].kind == SegmentKind::Palm && segment.kind == SegmentKind::Palm;
      influence.pairLength[k - firstIndex] = rigid || !palm ? -1.0f : (projection - other).length();
    }
    out.push_back(influence);
  };
  addInfluence(own, ownRatio, ownWeight);
  for (int k = 0; k < partnerCount; ++k) {
    float ratio;
    distanceTo(partners[k].second, &ratio);
    addInfluence(partners[k].second, ratio, partners[k].first * scale);
  }
}

JldBinding bindJld(const skeleton::Skeleton& skeleton, script::Side side, std::vector<JointParameters> parameters,
                   std::span<const Mat44f> initialFrames, std::span<const float> initialFlexion,
                   std::span<const Vec3f> restPositions, std::span<const int> ownSegments) {
  JldBinding binding;
  binding.segments = handSegments(skeleton, side);
  binding.parameters = std::move(parameters);
  binding.parameters.resize(skeleton.size());
  binding.initialFlexion.assign(skeleton.size(), 0.0f);
  if (initialFlexion.size() == skeleton.size()) binding.initialFlexion.assign(initialFlexion.begin(), initialFlexion.end());
  binding.offsets.assign(1, 0);
  binding.knots.resize(binding.segments.segments.size() * static_cast<std::size_t>(kBasisSamples + 1));
  for (std::size_t s = 0; s < binding.segments.segments.size(); ++s)
    segmentKnots(proximities(binding, binding.segments.segments[s]), &binding.knots[s * static_cast<std::size_t>(kBasisSamples + 1)]);
  // The initial pose's frames, through the same code the frames will use (identity at rest).
  anim::Pose zero;
  JldPose initial;
  JldPoseJob job{&skeleton, &binding, &zero, initialFrames, initialFlexion.size() == skeleton.size() ? initialFlexion : std::span<const float>{}, &initial};
  if (!job.Run()) {  // wrong sizes: everything unbound
    binding.offsets.assign(restPositions.size() + 1, 0);
    planBinding(binding);
    return binding;
  }
  binding.initialTurn.resize(initial.segments.size());
  for (std::size_t s = 0; s < initial.segments.size(); ++s) binding.initialTurn[s] = initial.segments[s].turn;
  binding.offsets.reserve(restPositions.size() + 1);
  const bool hinted = ownSegments.size() == restPositions.size();
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    bindPoint(binding, initial, restPositions[v], hinted ? ownSegments[v] : -1, binding.influences);
    binding.offsets.push_back(static_cast<std::uint32_t>(binding.influences.size()));
  }
  planBinding(binding);
  return binding;
}

void planBinding(JldBinding& binding) {
  JldPlan& plan = binding.plan;
  plan = {};
  const std::size_t n = binding.vertexCount();
  // Slots rank by rank (a vertex's k-th influence), within a rank sorted by batch key.
  std::uint32_t ranks = 0;
  for (std::size_t v = 0; v < n; ++v) {
    const std::uint32_t count = binding.offsets[v + 1] - binding.offsets[v];
    ranks = std::max(ranks, count);
    if (count == 0) plan.unboundVertices.push_back(static_cast<std::uint32_t>(v));
    // Only pairs of segments that move relative to each other change the palm's thickness.
    bool varies = false;
    for (std::uint32_t l = binding.offsets[v] + 1; l < binding.offsets[v + 1]; ++l)
      for (std::uint32_t k = 0; k < l - binding.offsets[v]; ++k) varies = varies || binding.influences[l].pairLength[k] >= 0;
    if (varies) plan.multiVertices.push_back(static_cast<std::uint32_t>(v));
  }
  // Within a batch the slots go in vertex order: the vertices are written nearly in sequence.
  std::vector<std::uint32_t> vertexOf(binding.influences.size());
  for (std::size_t v = 0; v < n; ++v)
    for (std::uint32_t k = binding.offsets[v]; k < binding.offsets[v + 1]; ++k) vertexOf[k] = static_cast<std::uint32_t>(v);
  auto key = [&](std::uint32_t i) {
    const Influence& x = binding.influences[i];
    return (static_cast<std::uint64_t>(x.segment) << 48) | (static_cast<std::uint64_t>(x.palmSide) << 40) |
           (static_cast<std::uint64_t>(x.sample) << 32) | vertexOf[i];
  };
  std::vector<std::uint32_t> order;
  plan.slotOf.assign(binding.influences.size(), 0);
  plan.rankBegin.push_back(0);
  for (std::uint32_t rank = 0; rank < ranks; ++rank) {
    order.clear();
    for (std::size_t v = 0; v < n; ++v)
      if (binding.offsets[v] + rank < binding.offsets[v + 1]) order.push_back(binding.offsets[v] + rank);
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
    for (std::uint32_t i : order) {
      const Influence& x = binding.influences[i];
      const auto slot = static_cast<std::uint32_t>(plan.vertex.size());
      if (plan.batches.empty() || plan.batches.back().begin < plan.rankBegin.back() || plan.batches.back().segment != x.segment ||
          plan.batches.back().palmSide != x.palmSide || plan.batches.back().sample != x.sample)
        plan.batches.push_back({slot, slot, x.segment, x.sample, x.palmSide});
      plan.batches.back().end = slot + 1;
      plan.slotOf[i] = slot;
      plan.vertex.push_back(vertexOf[i]);
      plan.fraction.push_back(x.fraction);
      plan.weight.push_back(x.weight);
      plan.cx.push_back(x.coords.x);
      plan.cy.push_back(x.coords.y);
      plan.cz.push_back(x.coords.z);
      plan.roundY.push_back(x.roundY);
      plan.roundZ.push_back(x.roundZ);
      plan.muscle.push_back(x.muscle);
      plan.bell.push_back(x.bell);
      plan.distal.push_back(x.distalEnd ? 1.0f : 0.0f);
    }
    plan.rankBegin.push_back(static_cast<std::uint32_t>(plan.vertex.size()));
  }
}

bool JldDeformJob::Validate() const {
  if (!binding || !pose) return false;
  const std::size_t n = binding->vertexCount();
  if (restPositions.size() != n || positions.size() != n) return false;
  if (pose->segments.size() != binding->segments.segments.size() || pose->joints.size() != binding->parameters.size()) return false;
  if (pose->samples.size() != pose->segments.size() * 2 * static_cast<std::size_t>(kBasisSamples + 1)) return false;
  if (binding->offsets.empty() || binding->offsets.back() != binding->influences.size()) return false;
  const JldPlan& plan = binding->plan;
  if (plan.slotCount() != binding->influences.size() || plan.slotOf.size() != binding->influences.size()) return false;
  if (scratch.size() != scratchSize(*binding)) return false;
  // The plan's contents are planBinding's (its slots' vertices are < n and each vertex has at
  // most kMaxInfluences influences by construction); per frame only what indexes the pose is checked.
  if (plan.vertex.size() != plan.slotCount() || plan.rankBegin.empty() || plan.rankBegin.back() != plan.slotCount()) return false;
  for (const JldPlan::Batch& b : plan.batches)
    if (b.segment >= binding->segments.segments.size() || b.sample >= kBasisSamples || b.end > plan.slotCount()) return false;
  return true;
}

bool JldDeformJob::Run() const {
  if (!Validate()) return false;
  const JldPlan& plan = binding->plan;
  const std::size_t slots = plan.slotCount();
  float* thickness = scratch.data();
  float* outX = thickness + slots;  // the slots' weighted vertices
  float* outY = outX + slots;
  float* outZ = outY + slots;
  // 1. The palm's thickness factors: 1, but for the few vertices whose palm segments move apart.
  const std::uint32_t* offsets = binding->offsets.data();
  const Influence* influences = binding->influences.data();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, slots, 16384), [&](const tbb::blocked_range<std::size_t>& range) {
    std::fill(thickness + range.begin(), thickness + range.end(), 1.0f);
  });
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, plan.multiVertices.size(), 256), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const std::uint32_t v = plan.multiVertices[i];
      const float t = thicknessOf(*pose, influences + offsets[v], offsets[v + 1] - offsets[v]);
      for (std::uint32_t k = offsets[v]; k < offsets[v + 1]; ++k) thickness[plan.slotOf[k]] = t;
    }
  });
  // 2. Every slot's weighted map, batch by batch: one segment, side and basis sample per batch.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, plan.batches.size(), 8), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t bi = range.begin(); bi != range.end(); ++bi) {
      const JldPlan::Batch& batch = plan.batches[bi];
      const JldPose::BasisSample* s = &pose->samples[sampleIndex(batch.segment, batch.palmSide) + batch.sample];
      const BatchConstants k = batchConstants(s[0], s[1], pose->segments[batch.segment]);
      const std::size_t begin = batch.begin, count = batch.end - batch.begin;
      mapBatch(k, count, plan.fraction.data() + begin, plan.cx.data() + begin, plan.cy.data() + begin, plan.cz.data() + begin,
               plan.weight.data() + begin, plan.roundY.data() + begin, plan.roundZ.data() + begin, plan.muscle.data() + begin,
               plan.bell.data() + begin, plan.distal.data() + begin, thickness + begin, outX + begin, outY + begin, outZ + begin);
    }
  });
  // 3. Into the vertices, rank by rank: a vertex's first influence, then its second... (always
  // summed in the same order: deterministic), each rank's slots in parallel.
  for (std::size_t rank = 0; rank + 1 < plan.rankBegin.size(); ++rank) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(plan.rankBegin[rank], plan.rankBegin[rank + 1], 4096), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        Vec3f& p = positions[plan.vertex[i]];
        const Vec3f value(outX[i], outY[i], outZ[i]);
        p = rank == 0 ? value : p + value;
      }
    });
  }
  for (std::uint32_t v : plan.unboundVertices) positions[v] = restPositions[v];
  return true;
}

Vec3f deformVertex(const JldBinding& binding, const JldPose& pose, std::uint32_t vertex, const Vec3f& rest) {
  const std::uint32_t begin = binding.offsets[vertex], end = binding.offsets[vertex + 1];
  return begin == end ? rest : deformInfluences(binding, pose, binding.influences.data() + begin, end - begin);
}

Vec3f deformPoint(const JldBinding& binding, const JldPose& pose, std::span<const Influence> influences, const Vec3f& rest) {
  return influences.empty() ? rest : deformInfluences(binding, pose, influences.data(), static_cast<std::uint32_t>(influences.size()));
}

std::vector<int> segmentsOfLargestWeight(const skeleton::Skeleton& skeleton, script::Side side, const model::RiggedHand& hand) {
  const SegmentSet set = handSegments(skeleton, side);
  const std::size_t n = hand.mesh.positions.size();
  std::vector<int> out(n, -1);
  if (hand.vertexJoints.size() != n || hand.vertexWeights.size() != n || hand.fingerOf.size() != hand.skeletonJointOf.size()) return out;
  constexpr int kFingers = static_cast<int>(script::kFingerNames.size());
  // Per finger, its chain: the segment arriving at its KNUCKLES1 (the metacarpal; the thumb's
  // from the wrist) and the phalanges after it.
  std::vector<int> fingers[kFingers];
  for (int f = 0; f < kFingers; ++f) {
    const int k1 = skeleton.jointOf({side, script::JointKind::Knuckle1, static_cast<script::Finger>(f)});
    if (k1 < 0 || static_cast<std::size_t>(k1) >= set.arriving.size()) continue;
    if (set.arriving[static_cast<std::size_t>(k1)] >= 0) fingers[f].push_back(set.arriving[static_cast<std::size_t>(k1)]);
    for (int joint = k1; joint >= 0 && static_cast<std::size_t>(joint) < set.leaving.size() && set.leaving[static_cast<std::size_t>(joint)] >= 0;) {
      const int s = set.leaving[static_cast<std::size_t>(joint)];
      fingers[f].push_back(s);
      joint = set.segments[static_cast<std::size_t>(s)].endsAtTip ? -1 : set.segments[static_cast<std::size_t>(s)].distal;
    }
  }
  auto restOf = [&](int joint) { return skeleton.joints[static_cast<std::size_t>(joint)].restPosition; };
  for (std::size_t v = 0; v < n; ++v) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < 4; ++k)
      if (hand.vertexWeights[v][k] > hand.vertexWeights[v][best]) best = k;
    const std::uint16_t skinJoint = hand.vertexJoints[v][best];
    if (skinJoint >= hand.fingerOf.size()) continue;
    const int f = hand.fingerOf[skinJoint];
    if (f < 0 || f >= kFingers) continue;  // the wrist's: the nearest of all
    // The nearest segment of that finger: along it the borders stay JLD's joint planes.
    float nearest = std::numeric_limits<float>::infinity();
    for (int s : fingers[f]) {
      const Segment& seg = set.segments[static_cast<std::size_t>(s)];
      const float d = distanceToSegment(hand.mesh.positions[v], restOf(seg.proximal), restOf(seg.distal));
      if (d < nearest) {
        nearest = d;
        out[v] = s;
      }
    }
  }
  for (std::uint32_t v : hand.unweightedVertices)
    if (v < n) out[v] = -1;
  return out;
}

}  // namespace hf::jld
