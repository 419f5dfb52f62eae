// The binding of JLD (jld.h): once per hand, in the initial pose, everything of the operators that
// does not depend on the pose, per vertex (bindJld, bindPoint; jld_plan.cpp lays it out for the
// per-frame job); and the segments of a skinned file's vertices (segmentsOfLargestWeight).
#include "jld/basis_samples.h"
#include "jld/jld.h"
#include "jld/jld_formulas.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hf::jld {

namespace {

using detail::AreaOf;
using detail::Basis;
using detail::interpolatedBasis;
using detail::lerp;
using detail::Proximities;
using detail::proximities;
using detail::sampleIndex;

// c such that d = c.x x + c.y y + c.z z (Cramer's rule); B is never singular here (z is x cross y
// normalised, det = |x cross y|) unless x is along y, which areaBasis avoids at bind time.
Vec3f solveBasis(const Basis& b, const Vec3f& d) {
  const Vec3f yz = b.y % b.z;
  float det = b.x ^ yz;
  if (std::abs(det) < 1e-6f) det = det < 0 ? -1e-6f : 1e-6f;
  return Vec3f(d ^ yz, b.x ^ (d % b.z), b.x ^ (b.y % d)) / det;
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

// The distance that weighs segment s's in-between share (bindPoint): to the segment itself for
// a palm segment; for the forearm to its wrist area (R >= 1 - proxD, the wrist's joint area), so
// that its share is measured from the wrist and vanishes long before the elbow.
float inBetweenDistance(const JldBinding& binding, const JldPose& initial, const Vec3f& rest, std::size_t s) {
  const JldPose::SegmentFrame& frame = initial.segments[s];
  const Segment& segment = binding.segments.segments[s];
  if (segment.kind != SegmentKind::Arm) return distanceToSegment(rest, frame.proximal, frame.distal);
  const float from = 1.0f - proximities(binding, segment).d;
  return distanceToSegment(rest, lerp(frame.proximal, frame.distal, from), frame.distal);
}

// Which segment maps the vertex with palm segment s's in-between share: s, or the nearer of the
// finger segments continuing it past its distal joint (a metacarpal's phalanges, the thumb's
// metacarpal's). The switch happens where the two are equally near, on the joint's plane, where
// their maps are the same joint map: the share stays continuous, and a finger vertex is never
// mapped by a palm segment (ties: the palm segment).
std::size_t shareCarrier(const JldBinding& binding, const JldPose& initial, const Vec3f& rest, std::size_t s) {
  const std::vector<Segment>& segments = binding.segments.segments;
  auto distanceTo = [&](std::size_t k) { return distanceToSegment(rest, initial.segments[k].proximal, initial.segments[k].distal); };
  std::size_t carrier = s;
  float nearest = distanceTo(s);
  for (int k = segments[s].next; k >= 0 && segments[static_cast<std::size_t>(k)].kind == SegmentKind::Finger;
       k = segments[static_cast<std::size_t>(k)].next) {
    const float d = distanceTo(static_cast<std::size_t>(k));
    if (d < nearest) {
      nearest = d;
      carrier = static_cast<std::size_t>(k);
    }
  }
  return carrier;
}

// The weights of a vertex at `rest`, nearest segment `own` at `nearestDistance`: its own segment's
// and its in-between partners' (largest first).
struct InBetweenWeights {
  float own = 1;
  int partnerCount = 0;
  std::pair<float, std::size_t> partners[kMaxInfluences];  // weight, segment
};
InBetweenWeights inBetweenWeights(const JldBinding& binding, const JldPose& initial, const Vec3f& rest, std::size_t own,
                                  float nearestDistance) {
  const std::vector<Segment>& segments = binding.segments.segments;
  InBetweenWeights weights;
  // The in-between areas (the two-segment covering, jld.h): every in-between segment k near the
  // vertex gets the share rho_k = inBetweenShare(d_min, d_k), with d_min the distance to the
  // nearest segment of all, so the shares depend on the position alone and are continuous over
  // the surface. d_k is the distance to the palm segment, and for the forearm to its wrist area
  // only (inBetweenDistance): nothing reaches the elbow. Only the kMaxInfluences largest shares
  // count, each less the next one's (so that a share leaving the top reaches 0 there first: still
  // continuous).
  // Between the thumb's metacarpal and the index's (the thumb web) the band is wider
  // (formulas::thumbWebShare): for the metacarpal's share wherever the vertex is, and for the
  // index's where the thumb's metacarpal is the vertex's own segment.
  float webReach = 0;
  std::size_t thumb = segments.size();
  for (std::size_t s = 0; s < segments.size(); ++s)
    if (segments[s].webPartner >= 0) {
      thumb = s;
      const Vec3f a = initial.segments[s].proximal, ab = initial.segments[s].distal - a;
      const float length2 = ab ^ ab;
      webReach = length2 > 0 ? formulas::thumbWebReach(((rest - a) ^ ab) / length2) : 0.0f;
    }
  auto web = [&](std::size_t s) {
    return webReach > 0 && (s == thumb || (own == thumb && static_cast<int>(s) == segments[thumb].webPartner));
  };
  std::pair<float, std::size_t> shares[kMaxInfluences + 1];
  int kept = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (!segments[s].inBetween) continue;
    const float distance = inBetweenDistance(binding, initial, rest, s);
    const float share = web(s) ? formulas::thumbWebShare(nearestDistance, distance, webReach)
                               : formulas::inBetweenShare(nearestDistance, distance);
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
  // Each share goes to its carrier (shareCarrier): the palm segment itself, or past its knuckle
  // the finger segment continuing it, so that no finger vertex is mapped by a palm segment. The
  // shares summing to P >= 1 are normalised; below 1 the vertex's own segment takes the rest.
  float total = 0, ownShare = 0;
  std::pair<float, std::size_t> partners[kMaxInfluences];
  int partnerCount = 0;
  // At the wrist the forearm meets the segments leaving it as one (formulas::wristGroupScale).
  float armShare = 0, groupLargest = 0, groupSum = 0;
  int wrist = -1;
  for (int k = 0; k < kept; ++k)
    if (segments[shares[k].second].kind == SegmentKind::Arm) {
      armShare = std::max(0.0f, shares[k].first - floor);
      wrist = segments[shares[k].second].distal;
    }
  for (int k = 0; k < kept && wrist >= 0; ++k)
    if (segments[shares[k].second].proximal == wrist) {
      const float share = std::max(0.0f, shares[k].first - floor);
      groupSum += share;
      groupLargest = std::max(groupLargest, share);
    }
  const float groupScale = formulas::wristGroupScale(armShare, groupLargest, groupSum);
  for (int k = 0; k < kept; ++k) {
    float share = shares[k].first - floor;
    if (segments[shares[k].second].kind == SegmentKind::Arm) share = formulas::smoothstep01(share);
    else if (segments[shares[k].second].proximal == wrist) share *= groupScale;
    if (!(share > 0)) continue;
    total += share;
    const std::size_t carrier = shareCarrier(binding, initial, rest, shares[k].second);
    if (carrier == own) {
      ownShare += share;
      continue;
    }
    int at = 0;
    while (at < partnerCount && partners[at].second != carrier) ++at;
    if (at == partnerCount) partners[partnerCount++] = {0.0f, carrier};
    partners[at].first += share;
  }
  // Largest first (ties: the lower segment), so the order depends on the position alone.
  for (int k = 1; k < partnerCount; ++k)
    for (int at = k; at > 0 && (partners[at].first > partners[at - 1].first ||
                                (partners[at].first == partners[at - 1].first && partners[at].second < partners[at - 1].second));
         --at)
      std::swap(partners[at], partners[at - 1]);
  // The own segment is kept (first) even when its share is not among the largest: at most
  // kMaxInfluences - 1 partners then.
  if (ownShare == 0 && partnerCount == kMaxInfluences) {
    total -= partners[--partnerCount].first;
  }
  const float scale = total > 1.0f ? 1.0f / total : 1.0f;
  weights.own = total > 1.0f ? ownShare / total : ownShare + (1.0f - total);
  weights.partnerCount = partnerCount;
  for (int k = 0; k < partnerCount; ++k) weights.partners[k] = {partners[k].first * scale, partners[k].second};
  return weights;

}

}  // namespace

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
  const InBetweenWeights weights = inBetweenWeights(binding, initial, rest, own, ownDistance);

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
    const bool external = (offset ^ outside.y) > 0;  // the back (5: the sign of the cosine)
    influence.palmSide = !external && !arm;
    const JldPose::BasisSample basis =
        influence.palmSide ? interpolatedBasis(&initial.samples[sampleIndex(s, true) + influence.sample], influence.fraction) : outside;
    const Basis b{basis.x, basis.y, basis.z};
    influence.coords = solveBasis(b, offset);
    // Where along the segment: the area, its joint and the area-relative ratio t (Fig. 6).
    const Proximities prox = proximities(binding, segment);
    const AreaOf where = formulas::areaOf(prox, ratio);
    influence.area = static_cast<std::uint8_t>(where.area);
    influence.distalEnd = where.area == 2 ? 1 : 0;
    const float profile = where.area == 3 ? 0.0f : formulas::roundingProfile(where.t);
    influence.roundY = external ? profile : 0.0f;
    influence.roundZ = external ? profile * formulas::roundingWidthWeight(offset, basis.y) : 0.0f;
    const JointParameters& p = binding.parameters[static_cast<std::size_t>(segment.proximal)];
    influence.muscle = influence.palmSide ? formulas::muscleProfile(ratio, p.musclePeak, p.muscleExponents[0], p.muscleExponents[1]) : 0.0f;
    influence.bell = influence.palmSide ? formulas::foldBell(ratio) : 0.0f;
    const Vec3f projection = lerp(initial.segments[s].proximal, initial.segments[s].distal, ratio);
    // The crease contact's allowances, at the joints of both ends (none where only this segment
    // meets the joint: the shoulder, a fingertip).
    const JldPose::SegmentFrame& frame = initial.segments[s];
    const SegmentSet& set = binding.segments;
    if (set.arriving[static_cast<std::size_t>(segment.proximal)] >= 0)
      influence.contactP = formulas::contactAllowance((rest - frame.proximal) ^ frame.contactNormalP);
    if (!segment.endsAtTip && set.leaving[static_cast<std::size_t>(segment.distal)] >= 0)
      influence.contactD = formulas::contactAllowance((rest - frame.distal) ^ frame.contactNormalD);
    // The round joint back at the arm's joints: the elbow and the wrist, where an arm segment arrives.
    auto armJoint = [&](int joint) {
      const int arriving = set.arriving[static_cast<std::size_t>(joint)];
      return arriving >= 0 && set.leaving[static_cast<std::size_t>(joint)] >= 0 && segments[static_cast<std::size_t>(arriving)].kind == SegmentKind::Arm;
    };
    influence.thickness = (rest - projection).length();
    const float length = (frame.distal - frame.proximal).length();
    if (armJoint(segment.proximal)) influence.backWeightP = formulas::roundBackWeight(ratio * length, influence.thickness);
    if (!segment.endsAtTip && armJoint(segment.distal))
      influence.backWeightD = formulas::roundBackWeight((1.0f - ratio) * length, influence.thickness);
    // The virtual segments to the vertex's earlier influences, in the initial pose.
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
  addInfluence(own, ownRatio, weights.own);
  for (int k = 0; k < weights.partnerCount; ++k) {
    float ratio;
    distanceTo(weights.partners[k].second, &ratio);
    addInfluence(weights.partners[k].second, ratio, weights.partners[k].first);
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
  JldPose initial = allocatePose(binding, true);
  JldPoseJob job{&skeleton, &binding, &zero, initialFrames, initialFlexion.size() == skeleton.size() ? initialFlexion : std::span<const float>{}, &initial};
  if (!job.Run()) {  // wrong sizes: everything unbound
    binding.offsets.assign(restPositions.size() + 1, 0);
    planBinding(binding);
    return binding;
  }
  for (std::size_t s = 0; s < binding.segments.segments.size(); ++s)
    if (binding.segments.segments[s].webPartner >= 0) binding.webSpan = webSpan(initial, binding.segments, s);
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

std::vector<int> segmentsOfLargestWeight(const skeleton::Skeleton& skeleton, script::Side side, const hand::RiggedHand& hand) {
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
