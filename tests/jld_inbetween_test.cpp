// JLD's in-between areas (the two-segment covering, jld/jld.h) confined to where the paper gives
// them, and what keeps the arm's joints whole (jld/jld_formulas.h: the crease contact, the round
// joint back), on the default hand at DETAIL 3: no forearm map on the upper arm, no palm map on
// the fingers past their knuckle areas, no more self-intersections at the elbow than linear blend
// skinning, and the surface continuous across every border the in-between shares cross.
#include "jld_test_support.h"
#include "jld/jld.h"
#include "jld/lbs.h"
#include "jld/metrics.h"
#include "mesh/mesh_analysis.h"
#include "hand/procedural_hand.h"
#include "script_test_support.h"
#include "skeleton/forward_kinematics.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

using jld::testing::Frames;
using jld::testing::forwardKinematics;

// The right default hand at DETAIL 3 (the language's JOINT defaults), bound with JLD and LBS.
struct Hand : jld::testing::BoundDefaultHand {
  jld::LbsBinding lbs = jld::bindLbsByDistance(skeleton, Side::Right, rest());

  Hand() : BoundDefaultHand(0.003f) {}
  const std::vector<jld::Segment>& segments() const { return binding.segments.segments; }
  // The segment leaving `joint` (proximal there), -1 if none.
  int leaving(int joint) const { return binding.segments.leaving[static_cast<std::size_t>(joint)]; }
  std::uint16_t own(std::size_t v) const { return binding.influences[binding.offsets[v]].segment; }

  std::vector<Vec3f> linearBlend(const anim::Pose& pose) const {
    const Frames f = forwardKinematics(skeleton, pose);
    std::vector<Vec3f> out(rest().size());
    std::vector<Mat44f> motions(skeleton.size());
    EXPECT_TRUE((jld::LbsDeformJob{&skeleton, &lbs, f.world, rest(), {}, out, {}, motions}.Run()));
    return out;
  }
  // Self-intersecting triangle pairs with at least one triangle in the joint's region (its crease:
  // the vertices nearest to the segments meeting there, within 2.5 joint radii).
  std::size_t regionPairs(const std::vector<Vec3f>& positions, int j) const {
    const std::vector<std::uint8_t> mask =
        jld::creaseTriangles(skeleton, Side::Right, j, rest(), model.skin.indices, 2.5f * skeleton.joints[static_cast<std::size_t>(j)].radius);
    return mesh::selfIntersectingPairs(positions, model.skin.indices, 0.003, mask);
  }
};

const Hand& boundHand() {
  static const Hand h;
  return h;
}

// scripts/fist.hf's closed pose (keys 2 and 3), arm and fingers.
anim::Pose closedFist() {
  anim::Pose p;
  p[{Side::Right, JointKind::Shoulder, Finger::Index}].flexion = radians(40.0f);
  p[{Side::Right, JointKind::Elbow, Finger::Index}] = {radians(130.0f), 0, radians(70.0f), 0};
  const float angles[5][3] = {{35, 45, 50}, {85, 105, 65}, {88, 105, 65}, {90, 105, 65}, {90, 100, 65}};
  for (int f = 0; f < 5; ++f)
    for (int k = 0; k < 3; ++k)
      p[{Side::Right, static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k), static_cast<Finger>(f)}].flexion = radians(angles[f][k]);
  return p;
}

}  // namespace

TEST(JldInBetween, NoUpperArmVertexHasAForearmInfluence) {
  const Hand& h = boundHand();
  const int upper = h.leaving(h.joint(JointKind::Shoulder)), forearm = h.leaving(h.joint(JointKind::Elbow));
  ASSERT_GE(upper, 0);
  ASSERT_GE(forearm, 0);
  std::size_t upperVertices = 0, withForearm = 0;
  for (std::size_t v = 0; v < h.binding.vertexCount(); ++v) {
    if (h.own(v) != upper) continue;
    ++upperVertices;
    for (std::uint32_t i = h.binding.offsets[v]; i < h.binding.offsets[v + 1]; ++i)
      withForearm += h.binding.influences[i].segment == forearm && h.binding.influences[i].weight > 0;
  }
  EXPECT_GT(upperVertices, 1000u);
  EXPECT_EQ(withForearm, 0u) << "upper-arm vertices mapped by the forearm";
  // The forearm takes part at its wrist end: some palm vertices near the wrist blend with it.
  std::size_t palmWithForearm = 0;
  for (std::size_t v = 0; v < h.binding.vertexCount(); ++v)
    if (h.segments()[h.own(v)].kind == jld::SegmentKind::Palm)
      for (std::uint32_t i = h.binding.offsets[v]; i < h.binding.offsets[v + 1]; ++i)
        palmWithForearm += h.binding.influences[i].segment == forearm && h.binding.influences[i].weight > 0;
  EXPECT_GT(palmWithForearm, 0u);
}

TEST(JldInBetween, NoFingerVertexPastItsKnuckleAreaHasAPalmMap) {
  const Hand& h = boundHand();
  auto chainStart = [&](int s) {  // the palm segment a finger segment continues
    while (h.segments()[static_cast<std::size_t>(s)].kind == jld::SegmentKind::Finger) s = h.segments()[static_cast<std::size_t>(s)].previous;
    return s;
  };
  std::size_t fingerVertices = 0, mixed = 0;
  for (std::size_t v = 0; v < h.binding.vertexCount(); ++v) {
    const jld::Influence& first = h.binding.influences[h.binding.offsets[v]];
    const jld::Segment& own = h.segments()[first.segment];
    if (own.kind != jld::SegmentKind::Finger) continue;
    ++fingerVertices;
    // A finger vertex is never mapped by its own metacarpal (its share goes to the finger); in its
    // KNUCKLES1 area (the first phalanx's area 1) the web beside a neighbour blends with that
    // neighbour's metacarpal; past it no palm segment maps it (the deepest web, between the ring
    // and the pinky, blends with the neighbour's finger instead, whose map is its own there).
    const bool firstPhalanx = h.segments()[static_cast<std::size_t>(own.previous)].kind == jld::SegmentKind::Palm;
    const float knuckleArea = std::clamp(h.binding.parameters[static_cast<std::size_t>(own.proximal)].rounding, 0.0f, 0.5f);
    const bool pastKnuckleArea = !firstPhalanx || first.ratio >= knuckleArea;
    for (std::uint32_t i = h.binding.offsets[v] + 1; i < h.binding.offsets[v + 1]; ++i) {
      const jld::Influence& other = h.binding.influences[i];
      if (other.weight <= 0) continue;
      EXPECT_NE(static_cast<int>(other.segment), chainStart(first.segment)) << "finger vertex " << v << " mapped by its own metacarpal";
      mixed += pastKnuckleArea && h.segments()[other.segment].kind != jld::SegmentKind::Finger;
    }
  }
  EXPECT_GT(fingerVertices, 5000u);
  EXPECT_EQ(mixed, 0u);
}

TEST(JldInBetween, ElbowAt120HasNoMoreSelfIntersectionsThanLinearBlend) {
  const Hand& h = boundHand();
  const int elbow = h.joint(JointKind::Elbow);
  anim::Pose pose;
  pose[{Side::Right, JointKind::Elbow, Finger::Index}].flexion = radians(120.0f);
  const std::size_t jld = h.regionPairs(h.jld(pose), elbow), lbs = h.regionPairs(h.linearBlend(pose), elbow);
  EXPECT_GT(lbs, 0u);  // two cylinders bent at 120 degrees overlap: the count means something
  EXPECT_LE(jld, lbs) << "JLD " << jld << " against LBS " << lbs;
}

TEST(JldInBetween, ClosedFistKnucklesHaveNoMoreSelfIntersectionsThanLinearBlend) {
  const Hand& h = boundHand();
  const anim::Pose pose = closedFist();
  const std::vector<Vec3f> jld = h.jld(pose), lbs = h.linearBlend(pose);
  for (Finger f : {Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky}) {
    const int k1 = h.joint(JointKind::Knuckle1, f);
    EXPECT_LE(h.regionPairs(jld, k1), h.regionPairs(lbs, k1)) << script::kFingerNames[static_cast<int>(f)] << " MCP";
  }
  for (JointKind k : {JointKind::Knuckle1, JointKind::Knuckle2, JointKind::Knuckle3}) {
    const int j = h.joint(k, Finger::Thumb);
    EXPECT_LE(h.regionPairs(jld, j), h.regionPairs(lbs, j)) << h.skeleton.joints[static_cast<std::size_t>(j)].name;
  }
}

// Continuity: on every mesh edge whose two vertices have different own segments, the point where
// the assignment changes (bisection) is mapped as either side binds it: the two must agree. Every
// border but those between two fingers beyond their bases (there each finger follows its own
// segments and the web stretches): joints, the palm's segments, a finger's base beside its
// neighbour's metacarpal, the forearm's wrist, in poses that bend the joints the in-between
// shares and the crease contact reach.
TEST(JldInBetween, ContinuousAcrossInBetweenAndJointBorders) {
  const Hand& h = boundHand();
  const jld::JldPose initial = h.poseOf(anim::Pose{});
  auto chainOf = [&](int s) {  // the palm segment a finger segment continues (itself for the others)
    while (h.segments()[static_cast<std::size_t>(s)].kind == jld::SegmentKind::Finger) s = h.segments()[static_cast<std::size_t>(s)].previous;
    return s;
  };
  auto checked = [&](int a, int b) {
    const bool fingerA = h.segments()[static_cast<std::size_t>(a)].kind == jld::SegmentKind::Finger;
    const bool fingerB = h.segments()[static_cast<std::size_t>(b)].kind == jld::SegmentKind::Finger;
    return !(fingerA && fingerB && chainOf(a) != chainOf(b));
  };
  auto nearestOf = [&](const Vec3f& p) {
    std::vector<jld::Influence> influences;
    jld::bindPoint(h.binding, initial, p, -1, influences);
    return static_cast<int>(influences.front().segment);
  };
  struct Border {
    Vec3f point;
    int a, b;
  };
  std::vector<Border> borders;
  std::size_t fingerBesideNeighbour = 0;
  const std::vector<std::uint32_t>& indices = h.model.skin.indices;
  for (std::size_t t = 0; t < indices.size(); ++t) {
    const std::uint32_t u = indices[t], v = indices[t % 3 == 2 ? t - 2 : t + 1];
    const int a = h.own(u), b = h.own(v);
    if (u > v || a == b || !checked(a, b)) continue;
    Vec3f lo = h.rest()[u], hi = h.rest()[v];
    for (int i = 0; i < 24; ++i) {
      const Vec3f mid = (lo + hi) * 0.5f;
      (nearestOf(mid) == a ? lo : hi) = mid;
    }
    borders.push_back({(lo + hi) * 0.5f, a, b});
    const bool fa = h.segments()[static_cast<std::size_t>(a)].kind == jld::SegmentKind::Finger;
    const bool fb = h.segments()[static_cast<std::size_t>(b)].kind == jld::SegmentKind::Finger;
    fingerBesideNeighbour += (fa != fb) && chainOf(a) != chainOf(b);
  }
  ASSERT_GT(borders.size(), 1000u);
  EXPECT_GT(fingerBesideNeighbour, 0u);  // a finger's base beside its neighbour's metacarpal is checked

  std::vector<std::pair<std::string, anim::Pose>> sweep;
  {
    anim::Pose p;
    p[{Side::Right, JointKind::Elbow, Finger::Index}].flexion = radians(120.0f);
    sweep.emplace_back("elbow 120", p);
  }
  {
    anim::Pose p;
    p[{Side::Right, JointKind::Wrist, Finger::Index}].flexion = radians(80.0f);
    sweep.emplace_back("wrist 80", p);
  }
  sweep.emplace_back("closed fist", closedFist());
  {
    anim::Pose p;
    p[{Side::Right, JointKind::Knuckle1, Finger::Thumb}] = {radians(40.0f), radians(-35.0f), 0, 0};
    p[{Side::Right, JointKind::Knuckle1, Finger::Index}].flexion = radians(90.0f);
    p[{Side::Right, JointKind::Knuckle1, Finger::Middle}].flexion = radians(10.0f);
    sweep.emplace_back("thumb pivot -35, index and middle MCPs apart", p);
  }
  std::vector<jld::Influence> ia, ib;
  for (const auto& [name, pose] : sweep) {
    const jld::JldPose posed = h.poseOf(pose);
    float worst = 0;
    for (const Border& border : borders) {
      ia.clear();
      ib.clear();
      jld::bindPoint(h.binding, initial, border.point, border.a, ia);
      jld::bindPoint(h.binding, initial, border.point, border.b, ib);
      worst = std::max(worst, (jld::deformPoint(h.binding, posed, ia, border.point) - jld::deformPoint(h.binding, posed, ib, border.point)).length());
    }
    EXPECT_LT(worst, 1e-4f) << name << ": a gap of " << worst * 1e3f << " mm";
  }
}
