// The contacts' search structures (jld/nearest_vertex.h) give exactly the plain scans' answers: the
// nearest vertex of every phalanx of the default hand to every skin vertex and to points around them,
// posed in a fist and a closed pose at DETAIL 3 and 6; ties to the first in the list; lists with
// duplicated points, an empty list, a point or positions that are not finite.
#include "jld/finger_contact.h"
#include "jld/nearest_vertex.h"
#include "jld/palm_contact.h"
#include "jld_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <span>
#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

// The plain scan the search stands for: the first vertex of the smallest squared distance under the
// largest float, the first of all if none is.
std::uint32_t plainNearest(std::span<const std::uint32_t> vertices, std::span<const Vec3f> positions, const Vec3f& p) {
  float best = std::numeric_limits<float>::max();
  std::uint32_t nearest = 0;
  for (std::uint32_t k = 0; k < vertices.size(); ++k) {
    const float d2 = (positions[vertices[k]] - p).length2();
    if (d2 < best) {
      best = d2;
      nearest = k;
    }
  }
  return nearest;
}

// Every query's answer from the search against the plain scan's; the number that differ.
std::size_t mismatches(std::span<const std::uint32_t> vertices, std::span<const Vec3f> rest, std::span<const Vec3f> posed,
                       std::span<const Vec3f> queries) {
  const jld::NearestVertexTree tree = jld::buildNearestVertexTree(vertices, rest);
  jld::NearestVertexSearch search;
  search.refit(tree, vertices, posed);
  std::size_t wrong = 0;
  for (const Vec3f& q : queries) wrong += search.nearest(q) != plainNearest(vertices, posed, q);
  return wrong;
}

// The fist of bench/deform_bench.cpp (every finger 80, 100, 60 degrees, wrist 20, elbow twisting 40)
// and the closed pose of scripts/fist.hf (the thumb tucked against the index).
anim::Pose benchFist() {
  anim::Pose p;
  for (int f = 0; f < 5; ++f) {
    p[{Side::Right, JointKind::Knuckle1, static_cast<Finger>(f)}].flexion = radians(80.0f);
    p[{Side::Right, JointKind::Knuckle2, static_cast<Finger>(f)}].flexion = radians(100.0f);
    p[{Side::Right, JointKind::Knuckle3, static_cast<Finger>(f)}].flexion = radians(60.0f);
  }
  p[{Side::Right, JointKind::Wrist, Finger::Index}].flexion = radians(20.0f);
  p[{Side::Right, JointKind::Elbow, Finger::Index}].twisting = radians(40.0f);
  return p;
}
anim::Pose closedFist() {
  anim::Pose p;
  const float angles[5][3] = {{50, 20, 20}, {85, 105, 65}, {88, 105, 65}, {90, 105, 65}, {90, 100, 65}};
  for (int f = 0; f < 5; ++f)
    for (int k = 0; k < 3; ++k)
      p[{Side::Right, static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k), static_cast<Finger>(f)}].flexion = radians(angles[f][k]);
  p[{Side::Right, JointKind::Knuckle1, Finger::Thumb}].pivot = radians(-40.0f);
  return p;
}

// Every skin vertex, and points scattered within 2 cm of them.
std::vector<Vec3f> queriesAround(const std::vector<Vec3f>& positions) {
  std::vector<Vec3f> queries = positions;
  std::mt19937 random(21);
  std::uniform_real_distribution<float> offset(-0.02f, 0.02f);
  std::uniform_int_distribution<std::size_t> pick(0, positions.size() - 1);
  for (int i = 0; i < 4000; ++i) queries.push_back(positions[pick(random)] + Vec3f(offset(random), offset(random), offset(random)));
  return queries;
}

class NearestVertexOnTheHand : public ::testing::TestWithParam<float> {};

TEST_P(NearestVertexOnTheHand, EveryPhalanxAnswersAsThePlainScan) {
  const jld::testing::BoundDefaultHand hand(GetParam());
  const jld::FingerContactBinding contact = jld::bindFingerContact(hand.skeleton, Side::Right, hand.rest());
  ASSERT_EQ(contact.phalanges.size(), 15u);
  for (const anim::Pose& pose : {anim::Pose{}, benchFist(), closedFist()}) {
    const std::vector<Vec3f> posed = hand.jld(pose);
    const std::vector<Vec3f> queries = queriesAround(posed);
    for (const jld::FingerContactBinding::Phalanx& p : contact.phalanges)
      EXPECT_EQ(mismatches(p.vertices, hand.rest(), posed, queries), 0u) << "phalanx of digit " << p.digit << " at " << p.proximal;
  }
}

INSTANTIATE_TEST_SUITE_P(Detail, NearestVertexOnTheHand, ::testing::Values(0.003f, 0.006f));

// A lattice of points, each twice in the list: every query at a lattice point or halfway between
// two has ties, which go to the first in the list.
TEST(NearestVertex, TiesGoToTheFirstInTheList) {
  std::vector<Vec3f> points;
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 5; ++k) points.push_back(Vec3f(0.25f * i, 0.25f * j, 0.25f * k));
  const std::size_t n = points.size();
  points.insert(points.end(), points.begin(), points.end());
  std::vector<std::uint32_t> vertices;
  // The list in a scrambled order, so that the first among equals is not the lowest position.
  for (std::uint32_t v = 0; v < points.size(); ++v) vertices.push_back(static_cast<std::uint32_t>((v * 37) % points.size()));
  std::vector<Vec3f> queries;
  for (int i = -1; i <= 15; ++i)
    for (int j = -1; j <= 11; ++j)
      for (int k = -1; k <= 9; ++k) queries.push_back(Vec3f(0.125f * i, 0.125f * j, 0.125f * k));
  ASSERT_GE(vertices.size(), jld::kNearestVertexBoxesFrom);  // searched by its boxes
  EXPECT_EQ(mismatches(vertices, points, points, queries), 0u);
  // A short list (the plain scan) answers the same.
  const std::vector<std::uint32_t> shortList(vertices.begin(), vertices.begin() + 100);
  EXPECT_EQ(mismatches(shortList, points, points, queries), 0u);
  // The answer to a lattice point is the first of its two copies.
  const jld::NearestVertexTree tree = jld::buildNearestVertexTree(vertices, points);
  jld::NearestVertexSearch search;
  search.refit(tree, vertices, points);
  for (std::size_t v = 0; v < n; ++v) {
    const std::uint32_t k = search.nearest(points[v]);
    for (std::uint32_t earlier = 0; earlier < k; ++earlier) EXPECT_NE(points[vertices[earlier]], points[v]);
  }
}

// The posed skin need not keep the rest shape: the search stays exact however the points move.
TEST(NearestVertex, ExactWhenThePosedPointsAreShuffled) {
  std::mt19937 random(5);
  std::uniform_real_distribution<float> coordinate(-1.0f, 1.0f);
  std::vector<Vec3f> rest(700), posed(700);
  for (Vec3f& p : rest) p = Vec3f(coordinate(random), coordinate(random), coordinate(random));
  for (Vec3f& p : posed) p = Vec3f(coordinate(random), coordinate(random), coordinate(random)) * 0.01f;
  std::vector<std::uint32_t> vertices;
  for (std::uint32_t v = 0; v < rest.size(); v += 2) vertices.push_back(v);
  std::vector<Vec3f> queries;
  for (int i = 0; i < 3000; ++i) queries.push_back(Vec3f(coordinate(random), coordinate(random), coordinate(random)) * 0.012f);
  EXPECT_EQ(mismatches(vertices, rest, posed, queries), 0u);
  EXPECT_EQ(mismatches(vertices, rest, rest, queries), 0u);
}

TEST(NearestVertex, EmptyListsAndValuesThatAreNotFinite) {
  const std::vector<Vec3f> none;
  const jld::NearestVertexTree empty = jld::buildNearestVertexTree({}, none);
  jld::NearestVertexSearch search;
  search.refit(empty, {}, none);
  EXPECT_EQ(search.nearest(Vec3f(1, 2, 3)), 0u);
  // Not finite: a NaN point, an infinite point, a NaN or an infinite position, positions too far
  // apart for their squared distance: the plain scan's answer every time.
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  std::vector<Vec3f> points;
  for (int i = 0; i < 400; ++i) points.push_back(Vec3f(0.01f * i, 0.05f * (i % 7), 0.02f * (i % 3)));
  std::vector<std::uint32_t> vertices(points.size());
  for (std::uint32_t v = 0; v < vertices.size(); ++v) vertices[v] = v;
  const std::vector<Vec3f> queries = {Vec3f(nan, 0, 0), Vec3f(inf, 0, 0), Vec3f(0, -inf, 0), Vec3f(1, 0.1f, 0), Vec3f(3e38f, 0, 0),
                                      Vec3f(-3e38f, 3e38f, 0)};
  EXPECT_EQ(mismatches(vertices, points, points, queries), 0u);
  for (const Vec3f& bad : {Vec3f(nan, 0, 0), Vec3f(0, inf, 0), Vec3f(2e38f, -2e38f, 1)}) {
    std::vector<Vec3f> posed = points;
    posed[17] = bad;
    EXPECT_EQ(mismatches(vertices, points, posed, queries), 0u);
    posed[0] = bad;
    EXPECT_EQ(mismatches(vertices, points, posed, queries), 0u);
  }
}

// A tree that does not fit its list (the binding is plain data) is refused, by the search's check and
// by both contact jobs.
TEST(NearestVertex, ATreeThatDoesNotFitItsListIsRefused) {
  const jld::testing::BoundDefaultHand hand(0.006f);
  jld::FingerContactBinding fingers = jld::bindFingerContact(hand.skeleton, Side::Right, hand.rest());
  jld::PalmContactBinding palm = jld::bindPalmContact(hand.skeleton, Side::Right, hand.rest(), hand.model.skin.indices);
  ASSERT_FALSE(fingers.phalanges.empty());
  ASSERT_FALSE(palm.phalanges.empty());
  const jld::NearestVertexTree& good = fingers.phalanges[0].tree;
  EXPECT_TRUE(jld::treeFits(good, fingers.phalanges[0].vertices.size()));
  EXPECT_FALSE(jld::treeFits(good, fingers.phalanges[0].vertices.size() + 1));
  jld::NearestVertexTree bad = good;
  bad.order[3] = static_cast<std::uint32_t>(bad.order.size());  // past the list
  EXPECT_FALSE(jld::treeFits(bad, bad.order.size()));
  bad = good;
  bad.nodes[0].left = 0;
  bad.nodes.back().left = 1;  // a child before its parent
  EXPECT_FALSE(jld::treeFits(bad, bad.order.size()));
  bad = good;
  bad.nodes[bad.nodes[0].left].end -= 1;  // the children do not share the parent's range
  EXPECT_FALSE(jld::treeFits(bad, bad.order.size()));

  std::vector<Vec3f> positions = hand.rest();
  const jld::testing::Frames frames = jld::testing::forwardKinematics(hand.skeleton, anim::Pose{});
  EXPECT_TRUE((jld::FingerContactJob{&fingers, frames.world, positions}.Run()));
  EXPECT_TRUE((jld::PalmContactJob{&palm, frames.world, positions}.Run()));
  fingers.phalanges[2].tree.order.pop_back();
  EXPECT_FALSE((jld::FingerContactJob{&fingers, frames.world, positions}.Run()));
  palm.palmTree.nodes.clear();
  EXPECT_FALSE((jld::PalmContactJob{&palm, frames.world, positions}.Run()));
  EXPECT_EQ(positions, hand.rest());
}

}  // namespace
