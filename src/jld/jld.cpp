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

// One influence's coordinate basis at ratio R (DESIGN 5; Fig. 8, 9, 10), and where it is.
struct Basis {
  Vec3f x, y, z;
  int area;        // 1, 2, 3
  float t;         // areas 1 and 2: the area-relative ratio, 0 at the joint
};

Basis areaBasis(const JldPose::SegmentFrame& frame, Proximities prox, float ratio, bool external, bool arm) {
  Basis b;
  const float r = ratio;
  if (r < prox.p) {  // area 1, Fig. 8: from the modified normal at the joint to the segment's own
    b.area = 1;
    b.t = r / prox.p;
    b.y = lerp(frame.jointYP, frame.normalP, b.t);
    b.x = lerp(frame.jointXP, frame.x, b.t);
  } else if (r > 1.0f - prox.d) {  // area 2, the same from the distal joint
    b.area = 2;
    b.t = (1.0f - r) / prox.d;
    b.y = lerp(frame.jointYD, frame.normalD, b.t);
    b.x = lerp(frame.jointXD, frame.x, b.t);
  } else {  // area 3, the buffer (Fig. 9): between the two original normals
    b.area = 3;
    b.t = 1.0f;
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

// The map of one influence: its final projection plus the coordinates, modified by joint rounding
// and muscle inflation, in the final basis. `thickness` is the palm's virtual-segment factor.
Vec3f mapInfluence(const JldBinding& binding, const JldPose& pose, const Influence& influence, float thickness) {
  const Segment& segment = binding.segments.segments[influence.segment];
  const JldPose::SegmentFrame& frame = pose.segments[influence.segment];
  const Proximities prox = proximities(binding, segment);
  const Basis b = areaBasis(frame, prox, influence.ratio, influence.external != 0, segment.kind == SegmentKind::Arm);
  Vec3f c = influence.coords;
  c.y *= thickness;
  if (b.area != 3) {  // joint rounding (6.1) at the area's joint
    const int joint = b.area == 1 ? segment.proximal : segment.distal;
    const float s = formulas::roundingAmount(binding.parameters[static_cast<std::size_t>(joint)].inflation,
                                             pose.joints[static_cast<std::size_t>(joint)].flexionRatio, b.t);
    if (influence.external) c.y *= 1.0f + s;
    // The side bulge also on the palm side, fading to 0 at its midline (sin^2 phi), so that the
    // surface stays continuous where the back meets the palm.
    c.z *= 1.0f + s * influence.sinPhi2;
  }
  if (!influence.external && segment.kind != SegmentKind::Arm) {  // muscle inflation (6.2), the proximal joint's muscle
    const JointParameters& p = binding.parameters[static_cast<std::size_t>(segment.proximal)];
    if (p.muscle > 0) {
      const float profile = formulas::muscleProfile(influence.ratio, p.musclePeak, p.muscleExponents[0], p.muscleExponents[1]);
      c.y *= 1.0f + formulas::muscleAmount(p.muscle, pose.joints[static_cast<std::size_t>(segment.proximal)].flexionRatio, profile);
    }
  }
  const Vec3f projection = lerp(frame.proximal, frame.distal, influence.ratio);
  return projection + b.x * c.x + b.y * c.y + b.z * c.z;
}

Vec3f deformInfluences(const JldBinding& binding, const JldPose& pose, const Influence* first, std::uint32_t count) {
  if (count == 1) return mapInfluence(binding, pose, *first, 1.0f);
  // The palm's virtual segments (section 4): the thickness factor 1 - sum over pairs k < l of
  // 2 w_k w_l (1 - F_kl), F_kl the scale factor of the virtual segment between the two
  // projections. Symmetric in the influences (so continuous where two segments swap roles as
  // the nearest) and exactly 1 at the initial pose.
  Vec3f projections[16];
  const std::uint32_t paired = std::min<std::uint32_t>(count, 16);
  for (std::uint32_t k = 0; k < paired; ++k) {
    const JldPose::SegmentFrame& frame = pose.segments[first[k].segment];
    projections[k] = lerp(frame.proximal, frame.distal, first[k].ratio);
  }
  float thickness = 1.0f;
  for (std::uint32_t k = 0; k < paired; ++k)
    for (std::uint32_t l = k + 1; l < paired; ++l) {
      const float initial = (first[l].projection - first[k].projection).length();
      const float final = (projections[l] - projections[k]).length();
      thickness -= 2.0f * first[k].weight * first[l].weight * (1.0f - formulas::virtualScale(initial, final));
    }
  Vec3f sum(0, 0, 0);
  for (std::uint32_t k = 0; k < count; ++k) sum += mapInfluence(binding, pose, first[k], thickness) * first[k].weight;
  return sum;
}

}  // namespace

std::vector<JointParameters> jointParameters(const skeleton::Skeleton& skeleton, const script::Program& program) {
  std::vector<JointParameters> out(skeleton.size());
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    JointParameters& p = out[j];
    const int scriptJoint = skeleton.joints[j].scriptJoint;
    if (scriptJoint < 0) {  // root and tips: no joint area, no effects
      p.proximity = 0.3f;
      continue;
    }
    const script::JointRef ref = script::jointAt(scriptJoint);
    if (program.joints.size() == static_cast<std::size_t>(script::kJointCount)) {
      const script::JointSettings& s = program.joint(ref);
      p.inflation = static_cast<float>(s.inflation);
      p.proximity = static_cast<float>(s.rounding);
      p.muscle = static_cast<float>(s.muscle);
      p.musclePeak = static_cast<float>(s.musclePeak);
      p.maxFlexion = radians(static_cast<float>(s.limits[static_cast<int>(script::Dof::Flexion)]));
    } else {
      p.maxFlexion = radians(static_cast<float>(script::defaultLimit(ref, script::Dof::Flexion)));
    }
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

  // Each joint's twisting (signed as forward kinematics applies it) and its flexion axis in the
  // world: pivoted but not twisted (a = cos(tw) X + sin(tw) Z undoes the twist about y), and the
  // unpivoted one carried by the parent, which the segment arriving at the joint uses.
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
  auto unpivotedAxisOf = [&](int joint) {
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
      nIn = safeNormalize(xIn % unpivotedAxisOf(static_cast<int>(j)), perpendicular(xIn));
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
    f.normalD = safeNormalize(f.x % unpivotedAxisOf(seg.distal), f.normalP);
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
    if (f.twist != 0.0f) {  // the distal end's vectors without this segment's own twist
      const float c = std::cos(-f.twist), sn = std::sin(-f.twist);
      f.normalD = rotate(f.normalD, f.x, c, sn);
      f.jointXD = rotate(f.jointXD, f.x, c, sn);
      f.jointYD = rotate(f.jointYD, f.x, c, sn);
    }
  }
  return true;
}

void bindPoint(const JldBinding& binding, const JldPose& initial, const Vec3f& rest, int ownSegment, std::vector<Influence>& out) {
  const std::vector<Segment>& segments = binding.segments.segments;
  if (segments.empty() || initial.segments.size() != segments.size()) return;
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
  std::vector<std::pair<float, std::size_t>> partners;
  float total = 0, ownShare = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (!segments[s].inBetween) continue;
    const float share = formulas::inBetweenShare(ownDistance, distanceTo(s, nullptr));
    if (!(share > 0)) continue;
    total += share;
    if (s == own) ownShare = share;
    else partners.emplace_back(share, s);
  }
  std::sort(partners.begin(), partners.end(), [](const auto& a, const auto& b) { return a.first > b.first || (a.first == b.first && a.second < b.second); });
  const float scale = total > 1.0f ? 1.0f / total : 1.0f;
  const float ownWeight = total > 1.0f ? ownShare / total : ownShare + (1.0f - total);

  auto addInfluence = [&](std::size_t s, float ratio, float weight) {
    Influence influence;
    influence.segment = static_cast<std::uint16_t>(s);
    influence.weight = weight;
    influence.ratio = ratio;
    const JldPose::SegmentFrame& frame = initial.segments[s];
    const Proximities prox = proximities(binding, segments[s]);
    const bool arm = segments[s].kind == SegmentKind::Arm;
    const Vec3f offset = rest - lerp(frame.proximal, frame.distal, ratio);
    const Basis outside = areaBasis(frame, prox, ratio, true, arm);
    influence.external = (offset ^ outside.y) > 0 ? 1 : 0;
    const Basis basis = influence.external ? outside : areaBasis(frame, prox, ratio, false, arm);
    influence.area = static_cast<std::uint8_t>(basis.area);
    const float length = offset.length();
    const float cosPhi = length > 1e-9f ? (offset ^ basis.y) / length : 1.0f;
    influence.sinPhi2 = std::clamp(1.0f - cosPhi * cosPhi, 0.0f, 1.0f);
    influence.coords = solveBasis(basis, offset);
    influence.projection = lerp(frame.proximal, frame.distal, ratio);
    out.push_back(influence);
  };
  addInfluence(own, ownRatio, ownWeight);
  for (const auto& [share, s] : partners) {
    float ratio;
    distanceTo(s, &ratio);
    addInfluence(s, ratio, share * scale);
  }
}

JldBinding bindJld(const skeleton::Skeleton& skeleton, script::Side side, std::vector<JointParameters> parameters,
                   std::span<const Mat44f> initialFrames, std::span<const float> initialFlexion,
                   std::span<const Vec3f> restPositions) {
  JldBinding binding;
  binding.segments = handSegments(skeleton, side);
  binding.parameters = std::move(parameters);
  binding.parameters.resize(skeleton.size());
  binding.initialFlexion.assign(skeleton.size(), 0.0f);
  if (initialFlexion.size() == skeleton.size()) binding.initialFlexion.assign(initialFlexion.begin(), initialFlexion.end());
  binding.offsets.assign(1, 0);
  // The initial pose's frames, through the same code the frames will use (identity at rest).
  anim::Pose zero;
  JldPose initial;
  JldPoseJob job{&skeleton, &binding, &zero, initialFrames, initialFlexion.size() == skeleton.size() ? initialFlexion : std::span<const float>{}, &initial};
  if (!job.Run()) {  // wrong sizes: everything unbound
    binding.offsets.assign(restPositions.size() + 1, 0);
    return binding;
  }
  binding.offsets.reserve(restPositions.size() + 1);
  for (const Vec3f& rest : restPositions) {
    bindPoint(binding, initial, rest, -1, binding.influences);
    binding.offsets.push_back(static_cast<std::uint32_t>(binding.influences.size()));
  }
  return binding;
}

bool JldDeformJob::Validate() const {
  if (!binding || !pose) return false;
  const std::size_t n = binding->vertexCount();
  if (restPositions.size() != n || positions.size() != n) return false;
  if (pose->segments.size() != binding->segments.segments.size() || pose->joints.size() != binding->parameters.size()) return false;
  if (binding->offsets.empty() || binding->offsets.back() != binding->influences.size()) return false;
  for (const Influence& influence : binding->influences)
    if (influence.segment >= binding->segments.segments.size()) return false;
  return true;
}

bool JldDeformJob::Run() const {
  if (!Validate()) return false;
  const std::size_t n = binding->vertexCount();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t v = range.begin(); v != range.end(); ++v) {
      const std::uint32_t begin = binding->offsets[v], end = binding->offsets[v + 1];
      positions[v] = begin == end ? restPositions[v] : deformInfluences(*binding, *pose, binding->influences.data() + begin, end - begin);
    }
  });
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
