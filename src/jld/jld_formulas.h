// The JLD formulas (Gourret, Magnenat Thalmann, Thalmann 1988; DESIGN.md section 5), in the order of
// the paper's sections 4 to 6, then the fold guard and the crease contact (ours). The *-marked ones of DESIGN 5 are our
// reconstruction (the paper describes them in words, its figures are lost); they are kept here, in
// one place, so that they can be read, tested and changed together. docs/jld.md shows them at work.
//
// Each says when it is evaluated: at bind time (once per vertex, stored in jld::Influence), per
// pose (once per joint or segment, in jld::JldPose) or per vertex and pose (jld.cpp's mapSlot, the
// vectorised loop: the functions it calls must stay small and inline, and compute exactly what they
// compute now, operation for operation, or the deformed vertices change).
//
// Not here: the bases' normal interpolations of 5.3 and 5.4 (Fig. 8, 9, 10), which are plain
// interpolations of the pose's vectors by the ratios below (jld.cpp, areaBasis).
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cmath>

namespace hf::jld::formulas {

// ---- Section 4: the mapping -------------------------------------------------------------------

// The virtual segment's scale factor*: F = |virtual0| / |virtual1|, the palm thinning as its
// segments spread (the initial length at bind time, the final one per vertex and pose). Both
// lengths get kVirtualSlack added, so that the short virtual segments near a common joint (where
// float noise is a large part of their length) leave F at 1, and F is clamped to [0.5, 2] so that
// no pose can explode or flatten the palm.
inline constexpr float kVirtualSlack = 0.002f;  // metres
inline float virtualScale(float initialLength, float finalLength) {
  if (!std::isfinite(initialLength) || !std::isfinite(finalLength)) return 1.0f;
  return std::clamp((initialLength + kVirtualSlack) / (std::max(finalLength, 0.0f) + kVirtualSlack), 0.5f, 2.0f);
}

// How F scales the thickness c_y of a vertex between palm segments* (per vertex and pose): its
// thickness factor is 1 - the sum over its pairs of influences k < l of this, with w_k and w_l
// their weights: symmetric in the influences (so continuous where two segments swap roles as the
// nearest) and 0 at the initial pose (F = 1).
inline float virtualThinning(float weightK, float weightL, float scale) { return 2.0f * weightK * weightL * (1.0f - scale); }

// ---- Section 5: the coordinate bases ----------------------------------------------------------

// 5.1, Fig. 6: a segment's areas. The proximities are the portions of the segment in the joint
// areas at P and at D: ROUNDING of P, and 2/3 of ROUNDING of D (none at a fingertip, which is no
// joint); clamped so that the buffer between them never vanishes. At bind time (the sample ratios)
// and per pose (the bases at them).
struct Proximities {
  float p, d;
};
inline Proximities proximities(float proximalRounding, float distalRounding, bool endsAtTip) {
  const float d = endsAtTip ? 0.0f : distalRounding * (2.0f / 3.0f);
  return {std::clamp(proximalRounding, 0.0f, 0.5f), std::clamp(d, 0.0f, 0.45f)};
}

// Where ratio R lies along a segment: area 1 (proximal joint), 2 (distal joint) or 3 (the buffer),
// and in areas 1 and 2 the area-relative ratio t, 0 at the joint and 1 at the area's edge (Fig. 8:
// y = t n_o + (1 - t) n_m there). At bind time (the vertex's area) and per pose (the bases).
struct AreaOf {
  int area;
  float t;
};
inline AreaOf areaOf(Proximities prox, float r) {
  if (r < prox.p) return {1, r / prox.p};
  if (r > 1.0f - prox.d) return {2, (1.0f - r) / prox.d};
  return {3, 1.0f};
}

// Fig. 8's interpolation weight in a joint area (ours: the paper's is t itself): y = w n_o + (1 - w)
// n_m with w = t (2 - t), 0 at the joint and 1 at the area's edge as t, but reaching the edge with
// no slope. The area turns about its joint (jointAreaOrigin below), a point at distance d from the
// joint moving by d times the turn's rate: with w = t the rate jumps to 0 at the edge and the back
// kinks there by up to a quarter of the flexion (23 degrees at 90 degrees); with w = t (2 - t) it
// fades to 0. Per pose, at the sample ratios (the same at bind time: the rest pose is unchanged).
inline float areaWeight(float t) { return t * (2.0f - t); }

// Fig. 9: the buffer's ratio R' = (R - proxP) / (1 - proxD - proxP), y = R' n_o(D) + (1 - R') n_o(P)
// there (per pose, at the sample ratios).
inline float bufferRatio(Proximities prox, float r) {
  const float span = 1.0f - prox.d - prox.p;
  return span > 1e-6f ? std::clamp((r - prox.p) / span, 0.0f, 1.0f) : 0.5f;
}

// 5.2, the two-segment covering: the in-between share of a palm segment* (our reading, chosen for
// continuity; at bind time): with d the distance to the vertex's nearest segment and dk to this
// one, ri = d / (d + dk) is the vertex's ratio along the virtual segment between them when it lies
// on it (1/2 where both are equally near). The share is (ri - lo) / (1/2 - lo), clamped to [0, 1]:
// 1 for the nearest segment itself and wherever two are equally near, 0 once dk > d (1 - lo) / lo.
inline constexpr float kInBetweenStart = 0.42f;  // lo: below it the vertex is in its own area
inline float inBetweenShare(float distance, float neighbourDistance) {
  const float total = distance + neighbourDistance;
  if (!(total > 0)) return 1.0f;
  const float ri = distance / total;
  return std::clamp((ri - kInBetweenStart) / (0.5f - kInBetweenStart), 0.0f, 1.0f);
}

// 3a^2 - 2a^3 of `a` clamped to [0, 1]: a ramp that starts and ends with no slope (a smoothstep),
// for the weights of this file and of the contacts.
inline float smoothstep01(float a) {
  const float t = std::clamp(a, 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

// The wrist's in-between shares (ours, not the paper's; at bind time). Around the wrist the
// forearm's share (weighed by the distance to its wrist area) meets the shares of the five palm
// segments leaving the wrist, which are one rigid piece there: behind the wrist every one of them
// is as near as the wrist itself, so each took the same share, and the hand outweighed the forearm
// five to one: at the inner wrist crease a forearm vertex went from the forearm's map alone to a
// sixth of it within 4 mm, and the blend of the two maps, which differ by a third of the
// distance from the joint's plane when the wrist bends 80 degrees, folded back under the forearm's
// skin (a ledge over a shadowed band). So, against the forearm, the hand counts once: the shares
// of the segments leaving the wrist are scaled to sum to their largest (smoothed), by as much as
// the forearm takes part (armShare; 0 far from the wrist: the palm's shares unchanged). And both
// sides' shares start with no slope (smoothstep01: no crease where the blend starts).
// The factor of each share of a segment leaving the wrist, from the forearm's share (before
// smoothstep01), and the largest and the sum of those shares: 1 without a forearm share.
inline float wristGroupScale(float armShare, float groupLargest, float groupSum) {
  if (!(groupSum > 0) || !(armShare > 0)) return 1.0f;
  return 1.0f - std::clamp(armShare, 0.0f, 1.0f) * (1.0f - smoothstep01(groupLargest) / groupSum);
}

// The thumb web's in-between share (ours, not the paper's; at bind time). The thumb's metacarpal
// turns against the index's at the CMC joint by tens of degrees, the four metacarpals not at all:
// with the palm's narrow band (ri from 0.42 to 1/2, about 5 mm of rest skin between the two) the
// whole relative motion of the thumb lands on that strip, stretched threefold and more into a flat
// membrane with a crease along each edge. Between those two segments the share ramps instead from
// ri = kThumbWebStart, smoothly (smoothstep: no crease where it starts), so that the web's every
// vertex takes part and it bends as one piece; blended into the palm's share by the vertex's reach
// (thumbWebReach), which fades out toward both ends of the thumb's metacarpal, where its own
// segment changes (the CMC joint, the MCP joint) and the shares must stay the palm's to stay
// continuous. 0 reach: exactly inBetweenShare.
inline constexpr float kThumbWebStart = 0.3f;
inline float thumbWebShare(float distance, float neighbourDistance, float reach) {
  const float narrow = inBetweenShare(distance, neighbourDistance);
  if (!(reach > 0)) return narrow;
  const float total = distance + neighbourDistance;
  const float a = total > 0 ? std::clamp((distance / total - kThumbWebStart) / (0.5f - kThumbWebStart), 0.0f, 1.0f) : 1.0f;
  return narrow + (a * a * (3.0f - 2.0f * a) - narrow) * std::clamp(reach, 0.0f, 1.0f);
}
// The reach from the vertex's projection ratio R along the thumb's metacarpal (not clamped: < 0
// behind the CMC joint): 0 up to R = 0.1, 1 from 0.35 to 0.8, 0 again from R = 1 (the MCP), with
// no slope at either end.
inline float thumbWebReach(float ratio) {
  auto ramp = [](float x) {
    const float a = std::clamp(x, 0.0f, 1.0f);
    return a * a * (3.0f - 2.0f * a);
  };
  return ramp((ratio - 0.1f) / 0.25f) * ramp((1.0f - ratio) / 0.2f);
}

// The thumb web's arc (ours, not the paper's; per vertex and pose). A web vertex's maps split in
// two: the segments that turn with the thumb (its metacarpal and phalanges) and the others (the
// index's metacarpal; the thumb's carpal span, which meets the metacarpal at the CMC as the two
// sides of a joint, is added as it is: jld.cpp). The two maps are the same rest point carried by
// two frames a CMC turn apart, so the vertex is blended along the arc between them about the CMC
// joint C, not along their chord: its direction from C turned by the thumb's share w of the angle
// between the two directions, its distance from C the w-weighted mean of theirs. The chord cuts
// toward C by up to 1 - cos(angle / 2) of the distance: a flat bevel across a web that bends as a
// whole. From both groups' weighted sums (sumThumb = sum of w_k map_k over the thumb's,
// weightThumb their weight; the same for the others) and the `share` of the arc the pose takes
// (thumbWebArcShare; the rest is the chord): the two groups' blend, a position (their weights need
// not sum to 1). The chord where either weight is 0 (C where both are), where the two directions
// are within kWebMinAngle of each other or nearly opposite, or where either map is at C.
inline constexpr float kWebMinAngle = 1e-4f;  // radians
inline Vec3f thumbWebArc(const Vec3f& centre, const Vec3f& sumThumb, float weightThumb, const Vec3f& sumOther, float weightOther, float share) {
  const float total = weightThumb + weightOther;
  if (!(weightThumb > 0) || !(weightOther > 0)) return total > 0 ? (sumThumb + sumOther) / total : centre;
  const Vec3f chord = (sumThumb + sumOther) / total;
  const Vec3f a = sumOther / weightOther - centre, b = sumThumb / weightThumb - centre;
  const float la = a.length(), lb = b.length();
  if (!(la > 1e-7f) || !(lb > 1e-7f)) return chord;
  const Vec3f ua = a / la, ub = b / lb;
  const float angle = std::atan2((ua % ub).length(), ua ^ ub);
  if (!(angle > kWebMinAngle) || !(angle < 3.0f)) return chord;
  const float w = weightThumb / total, s = std::sin(angle);
  const Vec3f direction = ua * (std::sin((1.0f - w) * angle) / s) + ub * (std::sin(w * angle) / s);
  return chord + (centre + direction * ((1.0f - w) * la + w * lb) - chord) * share;
}
// How much of the arc a pose takes (per pose: JldPose::webArc): the two maps differ by the CMC's
// turn, but also by the other joints' areas (the index's metacarpal rounds at the wrist, the
// thumb's carpal span does not), which are no turn about the CMC. So the arc grows with the CMC's
// own turn (the angle between the thumb's metacarpal and where its frame would carry it with the
// CMC at rest): 0 with the CMC at rest (the chord, whatever the wrist does), all of it from
// kWebArcTurn on, smoothly.
inline constexpr float kWebArcTurn = 0.35f;  // radians, 20 degrees
inline float thumbWebArcShare(float cmcTurn) {
  const float a = std::isfinite(cmcTurn) ? std::clamp(cmcTurn / kWebArcTurn, 0.0f, 1.0f) : 0.0f;
  return a * a * (3.0f - 2.0f * a);
}

// The first dorsal interosseous (ours, not the paper's; per pose): the muscle between the thumb's
// metacarpal and the index's swells on the back of the web as it draws the thumb in (jld.cpp adds
// height * thumbWebProfile along the back's normal, after the arc). Its height, in metres, from
// the web's span (the distance between the thumb's MCP and the index's, webSpan) against the
// initial one: 0 at the initial span and wider (spread: the web is the arc's, and its volume
// the paper's thinning by F), growing smoothly to kFdiHeight as the span shrinks by kFdiRange of it.
inline constexpr float kFdiHeight = 0.003f;  // metres
inline constexpr float kFdiRange = 0.3f;
inline float thumbWebBulge(float span, float initialSpan) {
  if (!(initialSpan > 0) || !std::isfinite(span)) return 0.0f;
  const float a = std::clamp((1.0f - span / initialSpan) / kFdiRange, 0.0f, 1.0f);
  return kFdiHeight * a * a * (3.0f - 2.0f * a);
}
// Its profile over a thumb web vertex (per vertex and pose, from its influences): (4 w (1 - w))^2
// with w the weight of the segments turning with the thumb (0 with no slope at both edges of the
// web, 1 in its middle), times how much the vertex faces the back: the influences' weighted
// max(0, cos phi)^2, phi the bind-time angle of the offset from the influence's y in its basis (0
// on the palm side), which goes to 0 where the back meets the palm side.
template <class InfluenceT>
inline float thumbWebProfile(const InfluenceT* first, std::uint32_t count, float weightThumb) {
  float back = 0;
  for (std::uint32_t k = 0; k < count; ++k) {
    const Vec3f& c = first[k].coords;
    const float length2 = c ^ c;
    if (first[k].palmSide || !(length2 > 1e-14f) || !(c.y > 0)) continue;
    back += first[k].weight * c.y * c.y / length2;
  }
  const float w = std::clamp(weightThumb, 0.0f, 1.0f), bell = 4.0f * w * (1.0f - w);
  return bell * bell * back;
}

// 5.3, where a joint area's bases sit (ours; the paper, and DESIGN 5, put every basis at the
// projection P + R (D - P)): at the joint plus the distance to it along the area's own x (which
// turns from the joint basis's x at the joint to the segment's at the area's edge, with y): the
// area turns about the joint centre as one piece, so both segments' maps leave the joint plane in
// the same direction at every height (a round knuckle; with the projection the back kinks there by
// up to the flexion angle: a hinge). The same at the area's edge (x is the segment's there) and at
// rest (every x is the segment's). `distance` is signed: R L in area 1 (from P), -(1 - R) L in
// area 2 (from D). Per pose, at the sample ratios.
inline Vec3f jointAreaOrigin(const Vec3f& joint, const Vec3f& areaX, float distance) { return joint + areaX * distance; }

// 5.5, the vertex: S' = Proj1 + B1 c', one coordinate of it (per vertex and pose), from the final
// projection's and basis vectors' same coordinate and the modified coordinates c' (section 6).
inline float mappedCoordinate(float origin, float x, float y, float z, float cx, float cy, float cz) {
  return origin + x * cx + y * cy + z * cz;
}

// ---- Section 6: muscle inflations and joint roundings -----------------------------------------

// 6.1, the flexion ratio FR = (vertical flexion - initial flexion) / MAXANGLE, clamped to [0, 1]
// (per pose, per joint); counted from the initial pose's flexion, so that binding in a bent pose
// leaves that pose unrounded; 0 for NaN angles.
inline float flexionRatio(float flexion, float initialFlexion, float maxAngle) {
  const float ratio = (flexion - initialFlexion) / maxAngle;
  return std::isfinite(ratio) ? std::clamp(ratio, 0.0f, 1.0f) : 0.0f;
}

// 6.1, joint rounding*: s = INFLATION * FR * (1 - t^2)^2 in the joint areas (1 and 2), with the
// area's joint (P in area 1, D in area 2); "the larger the ratio, the less the inflation". On the
// external vertices (the back) only: c_y *= 1 + s; c_z *= 1 + s sin^2(2 phi), phi the bind-time
// angle between S - Proj and the vertex's y. Ours: the profile is flat at the joint (the paper's
// words leave its shape open; (1 - t)^2, the first reading, peaks there with a slope and drew a
// ridge across every bent knuckle), and the width grows most halfway down the back's flanks
// ("further from the normal, the z increases") and not at the side (phi 90), where the back meets
// the palm side, which keeps its width: an earlier reading grew c_z by s sin^2 phi on both sides
// and gave every bent knuckle sideways wings on the palm side.
// The amplitude INFLATION * FR (per pose, per segment end: JldPose::SegmentFrame::roundP, roundD).
inline float roundingAmplitude(float inflation, float flexionRatio) { return inflation * flexionRatio; }
// The profile (1 - t^2)^2: 1 at the joint with no slope, 0 at the area's edge with no slope (at
// bind time: Influence::roundY on the back, 0 on the palm side).
inline float roundingProfile(float t) {
  const float u = std::clamp(t, 0.0f, 1.0f);
  const float w = 1.0f - u * u;
  return w * w;
}
// sin^2(2 phi) = 4 sin^2 phi cos^2 phi on the back, 0 on the palm side (cos phi <= 0) and for an
// offset or a y too short to give an angle (at bind time: Influence::roundZ is roundingProfile(t)
// times it).
inline float roundingWidthWeight(const Vec3f& offset, const Vec3f& y) {
  const float length = offset.length(), yLength = y.length();
  if (!(length > 1e-9f) || !(yLength > 1e-9f)) return 0.0f;
  const float cosPhi = std::clamp((offset ^ y) / (length * yLength), -1.0f, 1.0f);
  return cosPhi > 0 ? 4.0f * cosPhi * cosPhi * (1.0f - cosPhi * cosPhi) : 0.0f;
}

// 6.2, muscle inflation* on the internal vertices (the palm side) of the segment leaving the joint,
// c_y *= 1 + MUSCLE * FR * f. Fig. 11: two power curves joined at the peak c = MUSCLEPEAK;
// a = R / c below it, (1 - R) / (1 - c) above; the profile f = a^b1 / a^b2 is 0 at both joints and
// 1 at the peak (at bind time: Influence::muscle).
inline float muscleProfile(float ratio, float peak, float b1, float b2) {
  const float r = std::clamp(ratio, 0.0f, 1.0f);
  const float c = std::clamp(peak, 0.01f, 0.99f);
  const float a = r <= c ? r / c : (1.0f - r) / (1.0f - c);
  const float b = r <= c ? b1 : b2;
  return b == 2.0f ? a * a : std::pow(a, b);  // b = 2 (the default) without pow
}
// The amplitude MUSCLE * FR of the proximal joint (per pose: JldPose::SegmentFrame::muscle).
inline float muscleAmplitude(float muscle, float flexionRatio) { return muscle * flexionRatio; }

// The modified coordinates c' (per vertex and pose), the product of every factor above: the
// thickness c_y by the palm's thickness factor (section 4), the joint rounding (6.1: rounding is
// the area's joint's amplitude, roundY its profile) and the muscle (6.2); the width c_z by the
// joint rounding's z part (roundZ).
inline float modifiedHeight(float cy, float thickness, float rounding, float roundY, float muscle, float muscleProfile) {
  return cy * thickness * (1.0f + rounding * roundY) * (1.0f + muscle * muscleProfile);
}
inline float modifiedWidth(float cz, float rounding, float roundZ) { return cz * (1.0f + rounding * roundZ); }

// ---- The fold guard (ours, not the paper's) ---------------------------------------------------

// On a short segment whose two joints bend hard (a middle phalanx at 110 degrees at both ends) the
// internal basis turns by the angle between the two modified normals along the segment's length L,
// and a vertex at height h moves back along x once h * angle / L > 1: the palm side, pushed further
// by the muscle, folds through itself. So |c_y| 4 R (1 - R) is kept within
// kFoldMargin L / (angle - initial angle) (60 % of the height at which it would fold: a margin for
// the mesh's own triangles): the tissue is squeezed there instead, released toward both joints (so
// the neighbouring segments' maps still meet this one's unchanged), and nothing changes at the
// initial pose.
inline constexpr float kFoldMargin = 0.6f;
inline constexpr float kFoldMinTurn = 1e-3f;     // radians: below it (past the initial turn), no limit
inline constexpr float kNoHeightLimit = 1e30f;
inline constexpr float kFoldMinBell = 1e-20f;    // keeps the cap finite at the joints (bell 0)
// The angle between the modified normals at both ends (per pose; the initial one at bind time).
inline float foldTurn(const Vec3f& normalP, const Vec3f& normalD) { return std::acos(std::clamp(normalP ^ normalD, -1.0f, 1.0f)); }
// The largest |c_y| at the middle of the segment (per pose: JldPose::SegmentFrame::internalHeightLimit).
inline float internalHeightLimit(float length, float turn, float initialTurn) {
  return turn - initialTurn > kFoldMinTurn ? kFoldMargin * length / (turn - initialTurn) : kNoHeightLimit;
}
// The release toward both joints, 4 R (1 - R) (at bind time: Influence::bell, on the palm side only).
inline float foldBell(float ratio) { return 4.0f * ratio * (1.0f - ratio); }
// c_y within limit / bell (per vertex and pose), in two steps: the cap, then c_y within it (the
// per-frame job computes the cap once per batch where every bell is the same, 0 on the back).
inline float foldCap(float limit, float bell) { return limit / (bell > kFoldMinBell ? bell : kFoldMinBell); }
inline float withinCap(float cy, float cap) { return cy > cap ? cap : (cy < -cap ? -cap : cy); }
inline float foldGuard(float cy, float limit, float bell) { return withinCap(cy, foldCap(limit, bell)); }

// ---- The crease contact (ours, not the paper's) -----------------------------------------------

// Where a joint bends far, the flesh of its concave side (the inside of the elbow, the palm side
// of a knuckle) would pass into the flesh of the other segment, as two cylinders bent at 120
// degrees overlap. Flesh pressed against flesh meets at the joint's bisecting plane (through the
// joint, normal to the joint basis's x: the plane the joint plane is mapped onto), so every map of
// a segment keeps its vertex on its own side of the bisecting planes of both its joints. The
// vertex's signed distance from a plane, positive on its segment's side, is kept at or above
// kContactGap, or at or above its bind-time value where that was smaller (so the initial pose
// stays the identity): the two sides press flat against each other a gap apart, and meet only where
// they are one surface, at the joint. Where two segments meet, their maps agree on the plane,
// and the push is 0 there: the surface stays continuous. On the convex side the planes are far:
// nothing changes there.
inline constexpr float kNoContact = -1e30f;  // no plane (a fingertip, a joint only one segment meets)
inline constexpr float kContactGap = 0.0005f;  // metres: half the gap between the two pressed sides
// The allowance (at bind time: Influence::contactP, contactD): the bind-time signed distance, at most kContactGap.
inline float contactAllowance(float restSide) { return std::min(restSide, kContactGap); }
// How far to push the mapped vertex along the plane's normal, toward its side (per vertex and pose).
inline float contactPush(float side, float allowance) { return std::max(allowance - side, 0.0f); }

// ---- The round joint back (ours, not the paper's) ---------------------------------------------

// At the elbow and the wrist the bases of 5.3 turn the back's vertices about the joint by less than
// the segment's own turn, and pull them toward the joint's centre: the back meets the bisecting
// plane at an angle, a point (the olecranon at 120 degrees, notched wherever the mesh's triangles
// cross it). Skin there wraps the bone instead: near the joint the back becomes an arc about it.
// The arm's maps push a vertex out from the centre of its elbow and wrist (along the line from the
// centre; in the bisecting plane that line stays in the plane) by w max(0, E - d): d its distance
// to the centre, E its thickness (its bind-time distance to the segment), w = 1 - smoothstep(u / E)
// with u its bind-time distance from the joint's plane along the segment. On the joint's plane
// (w = 1) the back is the arc of radius E; by u = E it is JLD's own surface again, and w fades
// with zero slope at both ends, so no ridge shows where the push starts. A vertex is never nearer
// a point of its segment than E at bind time: the initial pose is unchanged; on the joint's plane
// both segments' E is the distance to the joint and w is 1: the same point gets the same push,
// still continuous. Not at the fingers' joints (their rounding is the paper's, 6.1).
inline constexpr float kNoRoundBack = 0.0f;  // a weight of 0: never pushed
// The weight w at bind time (Influence::backWeightP, backWeightD) from u and E.
inline float roundBackWeight(float alongFromJoint, float thickness) {
  if (!(thickness > 0)) return 0.0f;
  const float a = std::clamp(alongFromJoint / thickness, 0.0f, 1.0f);
  return 1.0f - a * a * (3.0f - 2.0f * a);
}
// The mapped vertex's scale about the joint's centre (per vertex and pose): from its squared
// distance to the centre, E and w; 1 when it is as far as E or farther, or at the centre.
inline float roundBackScale(float distance2, float thickness, float weight) {
  if (!(distance2 > 1e-14f) || !(distance2 < thickness * thickness)) return 1.0f;
  const float d = std::sqrt(distance2);
  return 1.0f + weight * (thickness - d) / d;
}

}  // namespace hf::jld::formulas
