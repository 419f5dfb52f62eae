// JLD's joint rounding on the default hand (issue 21, "closed grips look like bamboo with fins"):
// the palm side of a bent joint keeps its width (no wings), the back of a bent joint is an arc
// (no hinge, no ridge), a joint bent far past its limit leaves no blade, and the knuckles of a fist
// intersect no more than linear blend skinning's where the skin folds on itself.
#include "jld_test_support.h"
#include "jld/jld.h"
#include "jld/lbs.h"
#include "jld/metrics.h"
#include "mesh/mesh_analysis.h"
#include "hand/procedural_hand.h"
#include "script_test_support.h"
#include "skeleton/forward_kinematics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

using jld::testing::Frames;
using jld::testing::forwardKinematics;

Vec3f position(const Mat44f& m) { return Vec3f(m[3][0], m[3][1], m[3][2]); }

// The right default hand at DETAIL 3 bound with JLD under a script's JOINT settings.
struct Hand : jld::testing::BoundDefaultHand {
  jld::JldPose initialPose = poseOf(anim::Pose{});

  explicit Hand(const std::string& settings = "") : BoundDefaultHand(0.003f, settings) {}
  Vec3f restJoint(JointKind kind, Finger finger) const { return skeleton.joints[static_cast<std::size_t>(joint(kind, finger))].restPosition; }
  std::vector<Vec3f> deform(const anim::Pose& pose) const { return jld(pose); }
  // A point bound as the vertices are, deformed into `pose`.
  Vec3f deformPoint(const Vec3f& point, const jld::JldPose& pose) const {
    std::vector<jld::Influence> influences;
    jld::bindPoint(binding, initialPose, point, -1, influences);
    EXPECT_FALSE(influences.empty());
    return jld::deformPoint(binding, pose, influences, point);
  }
};

const Hand& defaultHand() {
  static const Hand hand;
  return hand;
}

// The largest turn (degrees) between successive chords of the back's midline across `kind` of
// `finger`: points at the knuckle landmark's height above the straight rest finger, 0.25 mm apart
// from 8 mm before the joint to 8 mm after it, bound and deformed into `pose`. A smooth arc turns
// by a few degrees per chord (up to 8 at 110 degrees, where the back stretches threefold at the
// joint); a hinge or a ridge turns by tens of degrees at one chord (41 to 70 before issue 21).
float dorsalKink(const Hand& hand, JointKind kind, Finger finger, const char* landmark, const anim::Pose& pose) {
  const Vec3f joint = hand.restJoint(kind, finger);
  const int leaving = hand.binding.segments.leaving[static_cast<std::size_t>(hand.joint(kind, finger))];
  const int next = hand.binding.segments.segments[static_cast<std::size_t>(leaving)].distal;  // KNUCKLES2, 3 or the TIP
  const Vec3f x = (hand.skeleton.joints[static_cast<std::size_t>(next)].restPosition - joint).normalized();
  const Vec3f knuckle = hand.rest()[static_cast<std::size_t>(hand::findLandmark(hand.model, landmark))];
  const Vec3f up = (knuckle - joint) - x * ((knuckle - joint) ^ x);
  const jld::JldPose posed = hand.poseOf(pose);
  std::vector<Vec3f> profile;
  for (float u = -8e-3f; u <= 8e-3f + 1e-6f; u += 0.25e-3f) profile.push_back(hand.deformPoint(joint + x * u + up, posed));
  float worst = 0;
  for (std::size_t i = 1; i + 1 < profile.size(); ++i) {
    const Vec3f a = (profile[i] - profile[i - 1]).normalized(), b = (profile[i + 1] - profile[i]).normalized();
    worst = std::max(worst, std::acos(std::clamp(a ^ b, -1.0f, 1.0f)) * 180.0f / 3.14159265f);
  }
  return worst;
}

anim::Pose bent(Finger finger, float k1, float k2, float k3) {
  anim::Pose pose;
  pose[{Side::Right, JointKind::Knuckle1, finger}].flexion = radians(k1);
  pose[{Side::Right, JointKind::Knuckle2, finger}].flexion = radians(k2);
  pose[{Side::Right, JointKind::Knuckle3, finger}].flexion = radians(k3);
  return pose;
}

}  // namespace

// INFLATION grows the back of a bent joint and leaves its palm side where it was: every palm-side
// vertex of the middle finger's PIP areas lands on the same point with INFLATION 0.5 and 0 (an
// earlier reading widened the palm side too: sideways "wings" of 2 mm at 100 degrees).
TEST(JldRounding, PalmSideOfABentJointKeepsItsWidth) {
  const Hand inflated("JOINT RIGHT MIDDLE KNUCKLES2 INFLATION 0.5\n"), plain("JOINT RIGHT MIDDLE KNUCKLES2 INFLATION 0\n");
  const anim::Pose pose = bent(Finger::Middle, 0, 100, 0);
  const std::vector<Vec3f> a = inflated.deform(pose), b = plain.deform(pose);
  const int pip = inflated.joint(JointKind::Knuckle2, Finger::Middle);
  const int arriving = inflated.binding.segments.arriving[static_cast<std::size_t>(pip)];
  const int leaving = inflated.binding.segments.leaving[static_cast<std::size_t>(pip)];
  float palmMoved = 0, backMoved = 0;
  std::size_t palmVertices = 0;
  for (std::size_t v = 0; v < a.size(); ++v) {
    const jld::Influence& in = inflated.binding.influences[inflated.binding.offsets[v]];
    const bool inArea = (in.segment == arriving && in.area == 2) || (in.segment == leaving && in.area == 1);
    if (!inArea) continue;
    const float moved = (a[v] - b[v]).length();
    if (in.palmSide) {
      palmMoved = std::max(palmMoved, moved);
      ++palmVertices;
    } else {
      backMoved = std::max(backMoved, moved);
    }
  }
  EXPECT_GT(palmVertices, 100u);
  EXPECT_LT(palmMoved, 1e-6f) << "the palm side moved by " << palmMoved * 1e3f << " mm";
  EXPECT_GT(backMoved, 1e-3f);  // and the rounding does round the back
}

// The back of a bent knuckle is an arc: the dorsal midline across the index finger's PIP and MCP
// turns smoothly at 45, 90 and 110 degrees (before: the two segments' maps met at the joint plane
// at an angle, a hinge of up to 45 degrees, and the rounding's profile peaked there: a ridge).
TEST(JldRounding, BackOfABentJointIsAnArc) {
  const Hand& hand = defaultHand();
  for (float angle : {45.0f, 90.0f, 110.0f}) {
    EXPECT_LT(dorsalKink(hand, JointKind::Knuckle2, Finger::Index, "INDEX_KNUCKLE2", bent(Finger::Index, 0, angle, 0)), 12.0f) << angle;
    EXPECT_LT(dorsalKink(hand, JointKind::Knuckle1, Finger::Index, "INDEX_KNUCKLE1", bent(Finger::Index, std::min(angle, 90.0f), 0, 0)), 12.0f) << angle;
  }
  // At rest the profile is the straight back of the finger.
  EXPECT_LT(dorsalKink(hand, JointKind::Knuckle2, Finger::Index, "INDEX_KNUCKLE2", anim::Pose{}), 0.5f);
}

// A DIP keyed 60 degrees past its 90 degree limit (the script warns about it) stays a finger: the
// back of the joint still an arc, not a wedge, the fingertip at least half as thick as at rest
// (measured across the middle of the distal phalanx, its own triangles), no NaN.
TEST(JldRounding, PastTheLimitNoBlade) {
  const Hand& hand = defaultHand();
  ASSERT_EQ(hand.program.joint({Side::Right, JointKind::Knuckle3, Finger::Index}).limits[0], 90.0);
  const anim::Pose pose = bent(Finger::Index, 0, 60, 150);
  EXPECT_LT(dorsalKink(hand, JointKind::Knuckle3, Finger::Index, "INDEX_KNUCKLE3", pose), 15.0f);
  const std::vector<Vec3f> out = hand.deform(pose);
  for (const Vec3f& p : out) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  const int dip = hand.joint(JointKind::Knuckle3, Finger::Index);
  const int tip = hand.binding.segments.leaving[static_cast<std::size_t>(dip)];
  const jld::Segment& segment = hand.binding.segments.segments[static_cast<std::size_t>(tip)];
  const std::vector<std::uint32_t>& indices = hand.model.skin.indices;
  std::vector<std::uint8_t> own(indices.size() / 3, 1);
  for (std::size_t t = 0; t < own.size(); ++t)
    for (int c = 0; c < 3; ++c) own[t] = own[t] && hand.binding.influences[hand.binding.offsets[indices[3 * t + c]]].segment == tip;
  auto thickness = [&](const Frames& f, const std::vector<Vec3f>& positions) {
    const Vec3f p = position(f.world[static_cast<std::size_t>(segment.proximal)]), d = position(f.world[static_cast<std::size_t>(segment.distal)]);
    const Vec3f axis(f.world[static_cast<std::size_t>(segment.proximal)][0][0], f.world[static_cast<std::size_t>(segment.proximal)][0][1],
                     f.world[static_cast<std::size_t>(segment.proximal)][0][2]);
    const Vec3f middle = (p + d) * 0.5f, up = ((d - p) % axis).normalized();
    return jld::surfaceDistance(positions, indices, own, middle, up) + jld::surfaceDistance(positions, indices, own, middle, up * -1.0f);
  };
  const float restThickness = thickness(hand.initial, hand.rest());
  ASSERT_GT(restThickness, 8e-3f);  // about 12 mm
  EXPECT_GT(thickness(forwardKinematics(hand.skeleton, pose), out), 0.5f * restThickness);
}

// In the closed pose of scripts/fist.hf, per joint region (the triangles within 2.5 joint radii of
// the joint, jld::creaseTriangles), pairs of intersecting triangles: JLD no more than LBS wherever
// the skin folds on itself (the region against its own finger and the palm), at every PIP and the
// thumb's MCP; and counting every pair (other fingers and the thumb too) at the index PIP and the
// thumb's MCP. The other PIPs touch their neighbours in that pose (the fingers converge to 19.4 mm
// between axes, and are 19 mm wide) and the script's thumb goes through the fingers: where LBS
// thins the joint by a third it touches less (docs/jld.md).
TEST(JldRounding, FistKnucklesIntersectNoMoreThanLbs) {
  const Hand& hand = defaultHand();
  anim::Pose pose;  // fist.hf's CLOSE keys (KNUCKLES1, 2, 3)
  const float keys[5][3] = {{35, 45, 50}, {85, 105, 65}, {88, 105, 65}, {90, 105, 65}, {90, 100, 65}};
  for (int f = 0; f < 5; ++f) {
    pose[{Side::Right, JointKind::Knuckle1, static_cast<Finger>(f)}].flexion = radians(keys[f][0]);
    pose[{Side::Right, JointKind::Knuckle2, static_cast<Finger>(f)}].flexion = radians(keys[f][1]);
    pose[{Side::Right, JointKind::Knuckle3, static_cast<Finger>(f)}].flexion = radians(keys[f][2]);
  }
  const std::vector<Vec3f> jldOut = hand.deform(pose);
  const Frames frames = forwardKinematics(hand.skeleton, pose);
  const jld::LbsBinding lbs = jld::bindLbsByDistance(hand.skeleton, Side::Right, hand.rest());
  std::vector<Vec3f> lbsOut(hand.rest().size());
  std::vector<Mat44f> motions(hand.skeleton.size());
  ASSERT_TRUE((jld::LbsDeformJob{&hand.skeleton, &lbs, frames.world, hand.rest(), {}, lbsOut, {}, motions}.Run()));
  const std::vector<std::uint32_t>& indices = hand.model.skin.indices;
  const std::size_t triangles = indices.size() / 3;
  // Every finger's triangles, and the rest (the palm and the arm).
  std::vector<std::vector<std::uint8_t>> fingers;
  std::vector<std::uint8_t> palm(triangles, 1);
  for (int f = 0; f < 5; ++f) {
    fingers.push_back(jld::fingerTriangles(hand.skeleton, Side::Right, static_cast<Finger>(f), hand.rest(), indices));
    for (std::size_t t = 0; t < triangles; ++t) palm[t] = palm[t] && !fingers.back()[t];
  }
  struct Region {
    Finger finger;
    JointKind kind;
    bool everyPair;
  };
  const Region regions[] = {{Finger::Index, JointKind::Knuckle2, true},   {Finger::Middle, JointKind::Knuckle2, false},
                            {Finger::Ring, JointKind::Knuckle2, false},   {Finger::Pinky, JointKind::Knuckle2, false},
                            {Finger::Thumb, JointKind::Knuckle2, true}};
  for (const Region& region : regions) {
    const int j = hand.joint(region.kind, region.finger);
    const std::vector<std::uint8_t> crease =
        jld::creaseTriangles(hand.skeleton, Side::Right, j, hand.rest(), indices, 2.5f * hand.skeleton.joints[static_cast<std::size_t>(j)].radius);
    // The region against its own finger and the palm: a sub-mesh of those, counting the pairs with
    // a crease triangle in them.
    std::vector<std::uint32_t> own;
    std::vector<std::uint8_t> ownMask;
    for (std::size_t t = 0; t < triangles; ++t) {
      if (!(crease[t] || fingers[static_cast<std::size_t>(region.finger)][t] || palm[t])) continue;
      own.insert(own.end(), indices.begin() + static_cast<std::ptrdiff_t>(3 * t), indices.begin() + static_cast<std::ptrdiff_t>(3 * t + 3));
      ownMask.push_back(crease[t]);
    }
    const std::string name = std::string(script::kFingerNames[static_cast<std::size_t>(region.finger)]) + " " +
                             (region.kind == JointKind::Knuckle2 ? "KNUCKLES2" : "KNUCKLES1");
    EXPECT_LE(mesh::selfIntersectingPairs(jldOut, own, 0.003, ownMask), mesh::selfIntersectingPairs(lbsOut, own, 0.003, ownMask)) << name;
    if (region.everyPair) {
      EXPECT_LE(mesh::selfIntersectingPairs(jldOut, indices, 0.003, crease), mesh::selfIntersectingPairs(lbsOut, indices, 0.003, crease)) << name;
    }
  }
}
