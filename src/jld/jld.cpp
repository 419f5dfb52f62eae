#include "jld/jld.h"

#include "jld/basis_samples.h"
#include "jld/jld_formulas.h"
#include "jld/jld_thumb_web.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hf::jld {

namespace {

using detail::AreaOf;
using detail::Basis;
using detail::lerp;
using detail::Proximities;
using detail::proximities;
using detail::perpendicular;
using detail::rotate;
using detail::sampleAt;
using detail::fillSamples;
using detail::sampleIndex;

Vec3f row(const Mat44f& m, int i) { return Vec3f(m[i][0], m[i][1], m[i][2]); }

// The basis samples and frame values a batch shares, as plain floats (so the batch loop keeps
// them in registers).
struct BatchConstants {
  float o0[3], od[3], x0[3], xd[3], y0[3], yd[3], z0[3], zd[3];  // sample a, and b - a
  float roundP, roundDelta, muscle, limit;
  float flatCap;  // the fold guard's cap where the bell is 0 (the back)
  float pointP[3], normalP[3], pointD[3], normalD[3];  // the crease contact's planes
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
  k.flatCap = formulas::foldCap(k.limit, 0.0f);
  for (int i = 0; i < 3; ++i) {
    k.pointP[i] = frame.proximal[i];
    k.normalP[i] = frame.contactNormalP[i];
    k.pointD[i] = frame.distal[i];
    k.normalD[i] = frame.contactNormalD[i];
  }
  return k;
}
// The map of one influence, written once for the job's vectorised batches and for single
// vertices (so that both give the same bits): the interpolated basis sample, the coordinates
// modified by joint rounding, muscle inflation and the fold guard (jld_formulas.h, section 6), the
// final vertex (5.5). `k` holds the two basis samples, `f` is the influence's fraction between
// them, `thickness` the palm's factor (section 4), `cap` the fold guard's (formulas::foldCap of the
// pose's limit and the influence's bell).
inline __attribute__((always_inline)) void mapSlot(const BatchConstants k, float f, float cx, float cyIn, float czIn, float roundY,
                                                   float roundZ, float muscle, float cap, float distal, float thickness, float& px,
                                                   float& py, float& pz) {
  // Joint rounding (6.1) with the amplitude of the area's joint: P's in areas 1 and 3 (where
  // roundY and roundZ are 0), D's in area 2 (distal 1). c_y and c_z grow on the back only (roundY
  // and roundZ are 0 on every internal vertex; roundZ also at the back's midline and at the side,
  // where the back meets the palm side). Muscle inflation (6.2) on the palm side: c_y grows
  // (muscle is 0 elsewhere).
  const float rounding = k.roundP + k.roundDelta * distal;
  const float cy = formulas::withinCap(formulas::modifiedHeight(cyIn, thickness, rounding, roundY, k.muscle, muscle), cap);
  const float cz = formulas::modifiedWidth(czIn, rounding, roundZ);
  px = formulas::mappedCoordinate(k.o0[0] + k.od[0] * f, k.x0[0] + k.xd[0] * f, k.y0[0] + k.yd[0] * f, k.z0[0] + k.zd[0] * f, cx, cy, cz);
  py = formulas::mappedCoordinate(k.o0[1] + k.od[1] * f, k.x0[1] + k.xd[1] * f, k.y0[1] + k.yd[1] * f, k.z0[1] + k.zd[1] * f, cx, cy, cz);
  pz = formulas::mappedCoordinate(k.o0[2] + k.od[2] * f, k.x0[2] + k.xd[2] * f, k.y0[2] + k.yd[2] * f, k.z0[2] + k.zd[2] * f, cx, cy, cz);
}

// The crease contact and the round joint back (jld_formulas.h): the mapped vertex pushed back onto
// its segment's side of the bisecting planes of P and of D, where it is past them by more than its
// allowance, then out from the centres of P and D toward its thickness (at the elbow and the wrist).
// Without kBackP (kBackD) the push from P's (D's) centre is that of a weight of 0 (a scale of 1
// exactly), computed without its square root and division: the same bits.
template <bool kBackP = true, bool kBackD = true>
inline __attribute__((always_inline)) void applyContact(const BatchConstants& k, float allowP, float allowD, float thickness, float backP,
                                                        float backD, float& px, float& py, float& pz) {
  const float pushP = formulas::contactPush((px - k.pointP[0]) * k.normalP[0] + (py - k.pointP[1]) * k.normalP[1] + (pz - k.pointP[2]) * k.normalP[2], allowP);
  px += pushP * k.normalP[0];
  py += pushP * k.normalP[1];
  pz += pushP * k.normalP[2];
  const float pushD = formulas::contactPush((px - k.pointD[0]) * k.normalD[0] + (py - k.pointD[1]) * k.normalD[1] + (pz - k.pointD[2]) * k.normalD[2], allowD);
  px += pushD * k.normalD[0];
  py += pushD * k.normalD[1];
  pz += pushD * k.normalD[2];
  float dx = px - k.pointP[0], dy = py - k.pointP[1], dz = pz - k.pointP[2];
  if constexpr (kBackP) {
    const float scaleP = formulas::roundBackScale(dx * dx + dy * dy + dz * dz, thickness, backP);
    dx *= scaleP, dy *= scaleP, dz *= scaleP;
  }
  px = k.pointP[0] + dx;
  py = k.pointP[1] + dy;
  pz = k.pointP[2] + dz;
  dx = px - k.pointD[0];
  dy = py - k.pointD[1];
  dz = pz - k.pointD[2];
  if constexpr (kBackD) {
    const float scaleD = formulas::roundBackScale(dx * dx + dy * dy + dz * dz, thickness, backD);
    dx *= scaleD, dy *= scaleD, dz *= scaleD;
  }
  px = k.pointD[0] + dx;
  py = k.pointD[1] + dy;
  pz = k.pointD[2] + dz;
}

// The inputs and outputs of a batch's slots, from `begin` (restrict: what lets the compiler
// vectorise the loop over them).
struct SlotArrays {
  const float* __restrict fraction;
  const float* __restrict cx;
  const float* __restrict cy;
  const float* __restrict cz;
  const float* __restrict weight;
  const float* __restrict roundY;
  const float* __restrict roundZ;
  const float* __restrict muscle;
  const float* __restrict bell;
  const float* __restrict distal;
  const float* __restrict contactP;
  const float* __restrict contactD;
  const float* __restrict flesh;  // the round back's thickness E
  const float* __restrict backP;
  const float* __restrict backD;
  const float* __restrict thickness;  // the palm's factor (this frame's)
  float* __restrict ox;
  float* __restrict oy;
  float* __restrict oz;
};

// Slots [0, count) of a batch, with the parts of the map its features need (JldPlan::Batch).
template <bool kBackP, bool kBackD, bool kBells>
inline __attribute__((always_inline)) void mapSlots(const BatchConstants& k, std::size_t count, const SlotArrays a) {
  const float* __restrict fraction = a.fraction;
  const float* __restrict cx = a.cx;
  const float* __restrict cy = a.cy;
  const float* __restrict cz = a.cz;
  const float* __restrict weight = a.weight;
  const float* __restrict roundY = a.roundY;
  const float* __restrict roundZ = a.roundZ;
  const float* __restrict muscle = a.muscle;
  const float* __restrict bell = a.bell;
  const float* __restrict distal = a.distal;
  const float* __restrict contactP = a.contactP;
  const float* __restrict contactD = a.contactD;
  const float* __restrict flesh = a.flesh;
  const float* __restrict backP = a.backP;
  const float* __restrict backD = a.backD;
  const float* __restrict thickness = a.thickness;
  float* __restrict ox = a.ox;
  float* __restrict oy = a.oy;
  float* __restrict oz = a.oz;
  for (std::size_t i = 0; i < count; ++i) {
    float px, py, pz;
    const float cap = kBells ? formulas::foldCap(k.limit, bell[i]) : k.flatCap;
    mapSlot(k, fraction[i], cx[i], cy[i], cz[i], roundY[i], roundZ[i], muscle[i], cap, distal[i], thickness[i], px, py, pz);
    applyContact<kBackP, kBackD>(k, contactP[i], contactD[i], flesh[i], backP[i], backD[i], px, py, pz);
    ox[i] = px * weight[i];
    oy[i] = py * weight[i];
    oz[i] = pz * weight[i];
  }
}

// A batch: its slots kLanes at a time in the vectorised loop, and the rest (most batches have a
// few dozen slots, many fewer than 8) not one by one but again kLanes at a time: the last kLanes
// slots once more (recomputed, the same values), or, in a batch of fewer, the kLanes slots from its
// first, read in place past its end (the next batches' slots, or the plan's padding past the last:
// JldPlan::kPadding) and computed with this batch's constants into a buffer, of which only the
// batch's own are kept. Only the palm's thickness, the frame's scratch, is copied, padded with its
// last slot's: the scratch past it is other slots' outputs, written meanwhile by other chunks. Each
// lane is computed on its own, so every slot gets the vectorised loop's bits, which are the scalar ones.
template <std::size_t kLanes, bool kBackP, bool kBackD, bool kBells>
inline __attribute__((always_inline)) void mapBatchLanes(const BatchConstants& k, std::size_t count, const SlotArrays a) {
  static_assert(kLanes - 1 <= JldPlan::kPadding);
  const std::size_t body = count & ~(kLanes - 1);
  mapSlots<kBackP, kBackD, kBells>(k, body, a);
  if (body == count) return;
  if (count >= kLanes) {
    const std::size_t o = count - kLanes;
    mapSlots<kBackP, kBackD, kBells>(k, kLanes,
                                     {a.fraction + o, a.cx + o, a.cy + o, a.cz + o, a.weight + o, a.roundY + o, a.roundZ + o, a.muscle + o,
                                      a.bell + o, a.distal + o, a.contactP + o, a.contactD + o, a.flesh + o, a.backP + o, a.backD + o,
                                      a.thickness + o, a.ox + o, a.oy + o, a.oz + o});
    return;
  }
  alignas(32) float thickness[kLanes], out[3][kLanes];
  for (std::size_t i = 0; i < kLanes; ++i) thickness[i] = a.thickness[std::min(i, count - 1)];
  mapSlots<kBackP, kBackD, kBells>(k, kLanes,
                                   {a.fraction, a.cx, a.cy, a.cz, a.weight, a.roundY, a.roundZ, a.muscle, a.bell, a.distal, a.contactP,
                                    a.contactD, a.flesh, a.backP, a.backD, thickness, out[0], out[1], out[2]});
  for (std::size_t i = 0; i < count; ++i) a.ox[i] = out[0][i], a.oy[i] = out[1][i], a.oz[i] = out[2][i];
}

// The batch loop for baseline x86-64 (SSE2, 4 lanes) and for CPUs with AVX2 (8 lanes), chosen at run
// time (JldDeformJob::wideVectors). The same operations in the same order on every lane, no fused
// multiply-add (AVX2 does not include FMA, and jld.cpp is built with -ffp-contract=off), square
// roots and divisions correctly rounded in both: the same bits whichever runs.
template <bool kBackP, bool kBackD, bool kBells>
void mapBatch(const BatchConstants& k, std::size_t count, const SlotArrays& a) {
  mapBatchLanes<4, kBackP, kBackD, kBells>(k, count, a);
}
#if defined(__x86_64__) && defined(__GNUC__)
#define HF_JLD_WIDE_VECTORS 1
template <bool kBackP, bool kBackD, bool kBells>
__attribute__((target("avx2"))) void mapBatchWide(const BatchConstants& k, std::size_t count, const SlotArrays& a) {
  // A batch of up to 4 slots (most of the short ones) on 4 lanes: half the work of 8, the same bits.
  if (count <= 4) mapBatchLanes<4, kBackP, kBackD, kBells>(k, count, a);
  else mapBatchLanes<8, kBackP, kBackD, kBells>(k, count, a);
}
#endif

using BatchLoop = void (*)(const BatchConstants&, std::size_t, const SlotArrays&);  // by reference: no copies per batch
template <std::uint8_t kFeatures, bool kWide>
constexpr BatchLoop batchLoop() {
  constexpr bool p = (kFeatures & JldPlan::kRoundBackP) != 0, d = (kFeatures & JldPlan::kRoundBackD) != 0,
                 b = (kFeatures & JldPlan::kFoldBells) != 0;
#ifdef HF_JLD_WIDE_VECTORS
  if constexpr (kWide) return &mapBatchWide<p, d, b>;
#endif
  return &mapBatch<p, d, b>;
}
// Per [wide][JldPlan::Batch::features] (3 bits).
constexpr BatchLoop kBatchLoops[2][8] = {
    {batchLoop<0, false>(), batchLoop<1, false>(), batchLoop<2, false>(), batchLoop<3, false>(), batchLoop<4, false>(),
     batchLoop<5, false>(), batchLoop<6, false>(), batchLoop<7, false>()},
    {batchLoop<0, true>(), batchLoop<1, true>(), batchLoop<2, true>(), batchLoop<3, true>(), batchLoop<4, true>(), batchLoop<5, true>(),
     batchLoop<6, true>(), batchLoop<7, true>()}};

bool cpuHasWideVectors() {
#ifdef HF_JLD_WIDE_VECTORS
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
#else
  return false;
#endif
}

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
          influence.muscle, formulas::foldCap(k.limit, influence.bell), influence.distalEnd ? 1.0f : 0.0f, thickness, p.x, p.y, p.z);
  applyContact(k, influence.contactP, influence.contactD, influence.thickness, influence.backWeightP, influence.backWeightD, p.x, p.y,
               p.z);
  return p;
}

// The palm's thickness factor of a vertex with several influences (deformInfluences below).
float thicknessOf(const JldPose& pose, const Influence* first, std::uint32_t count);

// The thinning of each of the plan's pairs [begin, end) (JldPlan::pairBegin), as thicknessOf computes
// it: in blocks, the two projections gathered (scalar), then the lengths, scales and thinnings in a
// loop that vectorises (correctly rounded square roots and divisions: the same bits), and Imath's
// length of the few vectors too short for the plain square root (Vec3::length's own branch). The
// scales stay a scalar loop: formulas::virtualScale branches.
void thinningOfPairs(const JldPlan& plan, const JldPose& pose, std::size_t begin, std::size_t end, float* __restrict thinning) {
  constexpr std::size_t kBlock = 64;
  float dx[kBlock], dy[kBlock], dz[kBlock], final[kBlock];
  for (std::size_t first = begin; first < end; first += kBlock) {
    const std::size_t count = std::min(kBlock, end - first);
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t p = first + i;
      const JldPose::SegmentFrame& fk = pose.segments[plan.pairSegmentK[p]];
      const JldPose::SegmentFrame& fl = pose.segments[plan.pairSegmentL[p]];
      const Vec3f d = lerp(fl.proximal, fl.distal, plan.pairRatioL[p]) - lerp(fk.proximal, fk.distal, plan.pairRatioK[p]);
      dx[i] = d.x, dy[i] = d.y, dz[i] = d.z;
    }
    std::uint32_t tiny = 0;  // a flag reduction, which vectorises (a bool one does not)
    for (std::size_t i = 0; i < count; ++i) {  // Vec3f::length without its branch
      const float length2 = dx[i] * dx[i] + dy[i] * dy[i] + dz[i] * dz[i];
      tiny |= static_cast<std::uint32_t>(length2 < 2.0f * std::numeric_limits<float>::min());
      final[i] = std::sqrt(length2);
    }
    if (tiny)
      for (std::size_t i = 0; i < count; ++i) final[i] = Vec3f(dx[i], dy[i], dz[i]).length();
    const float* __restrict weightK = plan.pairWeightK.data() + first;
    const float* __restrict weightL = plan.pairWeightL.data() + first;
    const float* __restrict initial = plan.pairLength.data() + first;
    for (std::size_t i = 0; i < count; ++i)
      thinning[first + i] = formulas::virtualThinning(weightK[i], weightL[i], formulas::virtualScale(initial[i], final[i]));
  }
}

Vec3f deformInfluences(const JldBinding& binding, const JldPose& pose, const Influence* first, std::uint32_t count) {
  if (count == 1) return mapInfluence(binding, pose, *first, 1.0f);
  const float thickness = thicknessOf(pose, first, count);
  Vec3f weighted[kMaxInfluences];
  count = std::min<std::uint32_t>(count, kMaxInfluences);
  Vec3f sum(0, 0, 0);
  for (std::uint32_t k = 0; k < count; ++k) sum += (weighted[k] = mapInfluence(binding, pose, first[k], thickness) * first[k].weight);
  const bool web = binding.plan.webJoint >= 0 && (pose.webArc > 0 || pose.webBulge > 0);
  return web ? thumbWebVertex(binding, pose, first, count, weighted) : sum;
}

float thicknessOf(const JldPose& pose, const Influence* first, std::uint32_t count) {
  // The palm's virtual segments (section 4): the thickness factor 1 - sum over pairs k < l of
  // formulas::virtualThinning, with F_kl the scale factor of the virtual segment between the two
  // projections; exactly 1 at the initial pose.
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
      thickness -= formulas::virtualThinning(first[k].weight, first[l].weight, formulas::virtualScale(first[l].pairLength[k], final));
    }
  return thickness;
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
    p.rounding = static_cast<float>(s.rounding);
    p.muscle = static_cast<float>(s.muscle);
    p.musclePeak = static_cast<float>(s.musclePeak);
    p.maxAngle = radians(static_cast<float>(s.limits[static_cast<int>(script::Dof::Flexion)]));
    if (!(p.maxAngle > 0)) p.maxAngle = radians(90.0f);
  }
  return out;
}

JldPose allocatePose(const JldBinding& binding, bool withSamples) {
  JldPose pose;
  pose.joints.resize(binding.parameters.size());
  pose.segments.resize(binding.segments.segments.size());
  if (withSamples) pose.samples.resize(binding.segments.segments.size() * 2 * static_cast<std::size_t>(kBasisSamples + 1));
  return pose;
}


bool JldPoseJob::Validate() const {
  if (!skeleton || !binding || !pose || !out) return false;
  if (out->joints.size() != skeleton->size() || out->segments.size() != binding->segments.segments.size()) return false;
  if (!out->samples.empty() && out->samples.size() != out->segments.size() * 2 * static_cast<std::size_t>(kBasisSamples + 1)) return false;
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

  // Each joint's twisting (signed as forward kinematics applies it) and its posed x axis in the
  // world without the twist (a = cos(tw) X + sin(tw) Z undoes the twist about y): the rest flexion
  // axis turned by the abduction and carried rigidly by the flexion. With a PIVOT that is not the
  // axis the flexion turned about, and must not be: the segment's tissue moves rigidly with its
  // frame, so a pivot without flexion leaves every vertex where it was. The joint's bisecting
  // basis below needs no pivot either (at pivot 90 both normals are the fold's axis). And the
  // unabducted rest axis carried by the parent, which the segment arriving at the joint uses.
  auto twistOf = [&](int joint) -> float {
    const skeleton::SkeletonJoint& j = skel.joints[static_cast<std::size_t>(joint)];
    if (j.scriptJoint < 0 || !j.hasDof(script::Dof::Twisting)) return 0.0f;
    const float t = pose->joints[static_cast<std::size_t>(j.scriptJoint)].twisting;
    return std::isfinite(t) ? (j.mirrored ? -t : t) : 0.0f;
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
    joint.flexionRatio = formulas::flexionRatio(flexion, binding->initialFlexion[j], params.maxAngle);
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
    // The fold guard (jld_formulas.h): the tissue is squeezed rather than folded through itself.
    const float turn = formulas::foldTurn(f.jointYP, f.jointYD);
    const float length = (f.distal - f.proximal).length();
    const float initialTurn = s < binding->initialTurn.size() ? binding->initialTurn[s] : turn;
    f.turn = turn;
    f.internalHeightLimit = formulas::internalHeightLimit(length, turn, initialTurn);
    if (f.twist != 0.0f) {  // the distal end's vectors without this segment's own twist
      const float c = std::cos(-f.twist), sn = std::sin(-f.twist);
      f.normalD = rotate(f.normalD, f.x, c, sn);
      f.jointXD = rotate(f.jointXD, f.x, c, sn);
      f.jointYD = rotate(f.jointYD, f.x, c, sn);
    }
    const JointParameters& pp = binding->parameters[static_cast<std::size_t>(seg.proximal)];
    const JointParameters& pd = binding->parameters[static_cast<std::size_t>(seg.distal)];
    f.roundP = formulas::roundingAmplitude(pp.inflation, jp.flexionRatio);
    f.roundD = seg.endsAtTip ? 0.0f : formulas::roundingAmplitude(pd.inflation, jd.flexionRatio);
    f.muscle = seg.kind == SegmentKind::Arm ? 0.0f : formulas::muscleAmplitude(pp.muscle, jp.flexionRatio);
    f.contactNormalP = jp.x;
    f.contactNormalD = jd.x * -1.0f;
  }
  thumbWebOfPose(skel, *binding, worldFrames, p);
  if (p.samples.empty()) return true;  // for single vertices: they compute the two samples they need
  // The samples are most of this job's work: one chunk per segment.
  forChunks(parallelFor, 0, set.segments.size(), 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t s = begin; s != end; ++s) fillSamples(*binding, p, s);
  });
  return true;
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
  for (const std::vector<float>* a : {&plan.fraction, &plan.weight, &plan.cx, &plan.cy, &plan.cz, &plan.roundY, &plan.roundZ, &plan.muscle,
                                      &plan.bell, &plan.distal, &plan.contactP, &plan.contactD, &plan.thickness, &plan.backP, &plan.backD})
    if (a->size() != plan.slotCount() + JldPlan::kPadding) return false;  // the batch loop reads the padding
  // The plan's contents are planBinding's (its slotOf are slots, its pairs' segments are segments,
  // each vertex has at most kMaxInfluences influences by construction); per frame only what indexes
  // the pose is checked.
  if (plan.pairBegin.size() != (plan.multiVertices.empty() ? 0 : plan.multiVertices.size() + 1)) return false;
  for (const JldPlan::Batch& b : plan.batches)
    if (b.segment >= binding->segments.segments.size() || b.sample >= kBasisSamples || b.begin > b.end || b.end > plan.slotCount())
      return false;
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
  // 1. The palm's thickness factors: 1, but for the few vertices whose palm segments move apart:
  // their pairs' thinnings (thinningOfPairs), then each vertex's factor, summed in thicknessOf's order.
  const std::uint32_t* offsets = binding->offsets.data();
  float* thinning = outZ + slots;  // per plan pair
  forChunks(parallelFor, 0, slots, 16384, [&](std::size_t begin, std::size_t end) { std::fill(thickness + begin, thickness + end, 1.0f); });
  forChunks(parallelFor, 0, plan.pairLength.size(), 1024, [&](std::size_t begin, std::size_t end) { thinningOfPairs(plan, *pose, begin, end, thinning); });
  forChunks(parallelFor, 0, plan.multiVertices.size(), 256, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i != end; ++i) {
      const std::uint32_t v = plan.multiVertices[i];
      float t = 1.0f;
      for (std::uint32_t p = plan.pairBegin[i]; p < plan.pairBegin[i + 1]; ++p) t -= thinning[p];
      for (std::uint32_t k = offsets[v]; k < offsets[v + 1]; ++k) thickness[plan.slotOf[k]] = t;
    }
  });
  // 2. Every slot's weighted map, batch by batch: one segment, side and basis sample per batch.
  const BatchLoop* loops = kBatchLoops[wideVectors && cpuHasWideVectors() ? 1 : 0];
  forChunks(parallelFor, 0, plan.batches.size(), 8, [&](std::size_t first, std::size_t last) {
    for (std::size_t bi = first; bi != last; ++bi) {
      const JldPlan::Batch& batch = plan.batches[bi];
      const JldPose::BasisSample* s = &pose->samples[sampleIndex(batch.segment, batch.palmSide) + batch.sample];
      const BatchConstants k = batchConstants(s[0], s[1], pose->segments[batch.segment]);
      const std::size_t begin = batch.begin;
      const SlotArrays arrays{plan.fraction.data() + begin, plan.cx.data() + begin,       plan.cy.data() + begin,       plan.cz.data() + begin,
                              plan.weight.data() + begin,   plan.roundY.data() + begin,   plan.roundZ.data() + begin,   plan.muscle.data() + begin,
                              plan.bell.data() + begin,     plan.distal.data() + begin,   plan.contactP.data() + begin, plan.contactD.data() + begin,
                              plan.thickness.data() + begin, plan.backP.data() + begin,   plan.backD.data() + begin,    thickness + begin,
                              outX + begin,                 outY + begin,                 outZ + begin};
      loops[batch.features & 7](k, batch.end - begin, arrays);
    }
  });
  // 3. Each vertex the sum of its influences' slots, in the binding's order (its first influence,
  // then its second...): the same sums whatever the thread count.
  const std::uint32_t* slotOf = plan.slotOf.data();
  forChunks(parallelFor, 0, binding->vertexCount(), 4096, [&](std::size_t first, std::size_t last) {
    for (std::size_t v = first; v != last; ++v) {
      const std::uint32_t begin = offsets[v], end = offsets[v + 1];
      if (begin == end) continue;
      std::uint32_t s = slotOf[begin];
      Vec3f p(outX[s], outY[s], outZ[s]);
      for (std::uint32_t k = begin + 1; k < end; ++k) {
        s = slotOf[k];
        p = p + Vec3f(outX[s], outY[s], outZ[s]);
      }
      positions[v] = p;
    }
  });
  // 4. The thumb web's vertices along their arcs (formulas::thumbWebArc), when the CMC has turned
  // or the first dorsal interosseous swells (else they are the chord's, as summed above).
  const bool web = plan.webJoint >= 0 && (pose->webArc > 0 || pose->webBulge > 0);
  forChunks(parallelFor, 0, web ? plan.webVertices.size() : 0, 256, [&](std::size_t begin, std::size_t end) {
    Vec3f weighted[kMaxInfluences];
    for (std::size_t i = begin; i != end; ++i) {
      const std::uint32_t v = plan.webVertices[i], count = std::min<std::uint32_t>(offsets[v + 1] - offsets[v], kMaxInfluences);
      for (std::uint32_t k = 0; k < count; ++k) {
        const std::uint32_t slot = plan.slotOf[offsets[v] + k];
        weighted[k] = Vec3f(outX[slot], outY[slot], outZ[slot]);
      }
      positions[v] = thumbWebVertex(*binding, *pose, binding->influences.data() + offsets[v], count, weighted);
    }
  });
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

}  // namespace hf::jld
