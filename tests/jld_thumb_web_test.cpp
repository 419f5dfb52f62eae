// JLD's thumb web (jld/jld_formulas.h: the thumb web's share, its arc about the CMC and the first
// dorsal interosseous), on the default hand at DETAIL 3 with the thumb flexed 40 degrees about its
// axis pivoted by -35 (docs/scripts/closeup_thumb_web.hf): the web between the thumb's metacarpal
// and the index's bends as one piece instead of stretching a narrow strip into a flat membrane with
// a crease along each edge, keeps its volume within 10 %, crosses itself nowhere, and is the same
// for any thread count and on the single-vertex path.
#include "core/tbb_parallel_for.h"
#include "jld/jld.h"
#include "jld/lbs.h"
#include "jld/metrics.h"
#include "jld_test_support.h"
#include "hand/procedural_hand.h"
#include "mesh/mesh_analysis.h"
#include "script_test_support.h"

#include <gtest/gtest.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

using jld::testing::Frames;
using jld::testing::forwardKinematics;

// The right default hand at DETAIL 3, bound with JLD and LBS, and its thumb web: the skin between
// the thumb's metacarpal and the index's, chosen from the rest mesh alone (so that it is the same
// set whatever the binding does): vertices nearest to one of the two, at least 0.3 of the way
// between them (d / (d_thumb + d_index), d the nearer one's distance), over 0.1 to 0.95 of the
// thumb's metacarpal.
struct Hand : jld::testing::BoundDefaultHand {
  jld::LbsBinding lbs = jld::bindLbsByDistance(skeleton, Side::Right, rest());
  int cmc = joint(JointKind::Knuckle1, Finger::Thumb);
  std::vector<std::uint8_t> web;  // per vertex
  std::vector<std::uint8_t> webTriangles;

  Hand() : BoundDefaultHand(0.003f) {
    const int thumb = binding.segments.leaving[static_cast<std::size_t>(cmc)];
    const int index = binding.segments.arriving[static_cast<std::size_t>(skeleton.jointOf({Side::Right, JointKind::Knuckle1, Finger::Index}))];
    const std::vector<jld::Segment>& segments = binding.segments.segments;
    auto restOf = [&](int joint) { return skeleton.joints[static_cast<std::size_t>(joint)].restPosition; };
    web.assign(rest().size(), 0);
    for (std::size_t v = 0; v < rest().size(); ++v) {
      const int nearest = jld::nearestSegment(skeleton, binding.segments, rest()[v]);
      if (nearest != thumb && nearest != index) continue;
      float along = 0;
      const jld::Segment& t = segments[static_cast<std::size_t>(thumb)];
      const jld::Segment& i = segments[static_cast<std::size_t>(index)];
      const float dt = jld::distanceToSegment(rest()[v], restOf(t.proximal), restOf(t.distal), &along);
      const float di = jld::distanceToSegment(rest()[v], restOf(i.proximal), restOf(i.distal));
      web[v] = std::min(dt, di) / (dt + di) >= 0.3f && along >= 0.1f && along <= 0.95f;
    }
    const std::vector<std::uint32_t>& indices = model.skin.indices;
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3) webTriangles.push_back(web[indices[t]] && web[indices[t + 1]] && web[indices[t + 2]]);
  }
  std::vector<Vec3f> linearBlend(const anim::Pose& pose) const {
    const Frames f = forwardKinematics(skeleton, pose);
    std::vector<Vec3f> out(rest().size());
    std::vector<Mat44f> motions(skeleton.size());
    EXPECT_TRUE((jld::LbsDeformJob{&skeleton, &lbs, f.world, rest(), {}, out, {}, motions}.Run()));
    return out;
  }
  Vec3f cmcAt(const anim::Pose& pose) const {
    const Frames f = forwardKinematics(skeleton, pose);
    const Mat44f& m = f.world[static_cast<std::size_t>(cmc)];
    return Vec3f(m[3][0], m[3][1], m[3][2]);
  }
};

const Hand& boundHand() {
  static const Hand h;
  return h;
}

anim::Pose thumbPose(float flexion, float pivot, float abduction = 0) {
  anim::Pose p;
  p[{Side::Right, JointKind::Knuckle1, Finger::Thumb}] = {radians(flexion), radians(pivot), 0, radians(abduction)};
  return p;
}
const anim::Pose& spread() {
  static const anim::Pose p = thumbPose(40, -35);
  return p;
}

// The web's triangles' area against rest: the ratios' 95th percentile and largest.
struct Stretch {
  float p95 = 0, max = 0;
};
Stretch webStretch(const Hand& h, const std::vector<Vec3f>& positions) {
  const std::vector<std::uint32_t>& indices = h.model.skin.indices;
  std::vector<float> ratios;
  for (std::size_t t = 0; t < h.webTriangles.size(); ++t) {
    if (!h.webTriangles[t]) continue;
    auto area = [&](const std::vector<Vec3f>& p) {
      return ((p[indices[3 * t + 1]] - p[indices[3 * t]]) % (p[indices[3 * t + 2]] - p[indices[3 * t]])).length();
    };
    ratios.push_back(area(positions) / area(h.rest()));
  }
  std::sort(ratios.begin(), ratios.end());
  return {ratios[ratios.size() * 95 / 100], ratios.back()};
}

// How far each vertex of the web's back stands out of its surroundings (the web's vertices on the
// back within 6 mm at rest, facing the same way): (vertex - their centroid) . its normal, in mm;
// > 0 convex, 0 flat, < 0 a hollow or a crease. The mean and the 5th percentile.
struct Convexity {
  double mean = 0, p5 = 0;
};
Convexity webConvexity(const Hand& h, const std::vector<Vec3f>& positions) {
  const std::vector<std::uint32_t>& indices = h.model.skin.indices;
  std::vector<Vec3f> normals(positions.size(), Vec3f(0, 0, 0));
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    const Vec3f n = (positions[indices[t + 1]] - positions[indices[t]]) % (positions[indices[t + 2]] - positions[indices[t]]);
    for (int k = 0; k < 3; ++k) normals[indices[t + static_cast<std::size_t>(k)]] += n;
  }
  const Vec3f back(-1, 0, 0);  // the right hand's back faces -X at rest (docs/hand_model.md)
  std::vector<std::uint32_t> dorsal;
  for (std::size_t v = 0; v < positions.size(); ++v)
    if (h.web[v] && (h.model.skin.normals[v] ^ back) > 0.3f) dorsal.push_back(static_cast<std::uint32_t>(v));
  std::vector<double> values;
  for (std::uint32_t v : dorsal) {
    Vec3f sum(0, 0, 0);
    int n = 0;
    for (std::uint32_t u : dorsal)
      if ((h.rest()[u] - h.rest()[v]).length() < 0.006f && (h.model.skin.normals[u] ^ h.model.skin.normals[v]) > 0.5f) {
        sum += positions[u];
        ++n;
      }
    if (n >= 6) values.push_back(1000.0 * ((positions[v] - sum / static_cast<float>(n)) ^ normals[v].normalized()));
  }
  EXPECT_GT(values.size(), 120u);
  std::sort(values.begin(), values.end());
  Convexity c;
  for (double x : values) c.mean += x / static_cast<double>(values.size());
  c.p5 = values[values.size() / 20];
  return c;
}

// The web's volume: cones from the CMC joint over the web's triangles.
double webVolume(const Hand& h, const std::vector<Vec3f>& positions, const Vec3f& centre) {
  const std::vector<std::uint32_t>& indices = h.model.skin.indices;
  double volume = 0;
  for (std::size_t t = 0; t < h.webTriangles.size(); ++t)
    if (h.webTriangles[t]) {
      const Vec3f a = positions[indices[3 * t]] - centre, b = positions[indices[3 * t + 1]] - centre, c = positions[indices[3 * t + 2]] - centre;
      volume += (a ^ (b % c)) / 6.0;
    }
  return volume;
}

}  // namespace

TEST(JldThumbWeb, TheWebSetIsTheWebBetweenThumbAndIndex) {
  const Hand& h = boundHand();
  const auto count = std::count(h.web.begin(), h.web.end(), std::uint8_t{1});
  // The remeshed skin at DETAIL 3: 438 vertices, 754 triangles.
  EXPECT_GT(count, 300);
  EXPECT_LT(count, 4000);
  EXPECT_GT(std::count(h.webTriangles.begin(), h.webTriangles.end(), std::uint8_t{1}), 500);
}

// Before the thumb web's share the whole CMC turn landed on a strip about 5 mm wide: its
// triangles stretched up to 5.4 times their rest area (p95 2.7), a flat membrane with a crease
// along each edge (the back's convexity p5 -0.93 mm, mean 0.065 mm against 0.071 at rest).
TEST(JldThumbWeb, AtPivotMinus35TheWebBendsAsOnePiece) {
  const Hand& h = boundHand();
  const std::vector<Vec3f> posed = h.jld(spread());
  const Stretch stretch = webStretch(h, posed);
  EXPECT_LT(stretch.max, 4.0f);
  EXPECT_LT(stretch.p95, 2.2f);
  const Convexity convexity = webConvexity(h, posed), rest = webConvexity(h, h.rest());
  EXPECT_GT(convexity.p5, -0.7) << "a crease across the web's back";
  EXPECT_GT(convexity.mean, 0.1) << "the web's back flat";
  EXPECT_GT(convexity.mean, rest.mean);
  // LBS, the baseline, stretches the web further (13.6 times) and creases it as before.
  EXPECT_GT(webStretch(h, h.linearBlend(spread())).max, 10.0f);
}

TEST(JldThumbWeb, AtPivotMinus35TheWebKeepsItsVolume) {
  const Hand& h = boundHand();
  const double rest = webVolume(h, h.rest(), h.cmcAt(anim::Pose{}));
  const double posed = webVolume(h, h.jld(spread()), h.cmcAt(spread()));
  EXPECT_GT(rest, 1e-5);
  EXPECT_NEAR(posed / rest, 1.0, 0.10);  // before: +12.5 %
}

// At pivot -35 nothing crosses itself in the web nor at the thumb's CMC or the index's MCP. With
// the thumb pressed into the index (adducted, or flexed far across the palm) its flesh passes into
// the index's under every covering; the web then crosses itself less than under LBS (before the
// thumb web's share and arc: 309 / 280 / 139 pairs in the web, 77 / 30 / 0 at the CMC; now 126 /
// 224 / 26 and 3 / 0 / 0; LBS 168 / 269 / 294 and 24 / 91 / 143).
TEST(JldThumbWeb, NoSelfIntersectionsInTheWeb) {
  const Hand& h = boundHand();
  auto pairs = [&](const std::vector<Vec3f>& positions, const std::vector<std::uint8_t>& mask) {
    return mesh::selfIntersectingPairs(positions, h.model.skin.indices, 0.003, mask);
  };
  // Pairs with both triangles in the mask: the region crossing itself.
  auto folds = [&](const std::vector<Vec3f>& positions, const std::vector<std::uint8_t>& mask) {
    return mesh::selfIntersectingPairs(positions, jld::maskedTriangles(h.model.skin.indices, mask), 0.003);
  };
  auto crease = [&](int joint) {
    return jld::creaseTriangles(h.skeleton, Side::Right, joint, h.rest(), h.model.skin.indices,
                                2.5f * h.skeleton.joints[static_cast<std::size_t>(joint)].radius);
  };
  const int index = h.skeleton.jointOf({Side::Right, JointKind::Knuckle1, Finger::Index});
  const std::vector<std::uint8_t> cmcCrease = crease(h.cmc), indexCrease = crease(index);
  const std::vector<Vec3f> spreadSkin = h.jld(spread());
  EXPECT_EQ(pairs(spreadSkin, h.webTriangles), 0u);
  EXPECT_EQ(pairs(spreadSkin, cmcCrease), 0u);
  EXPECT_EQ(pairs(spreadSkin, indexCrease), 0u);
  EXPECT_EQ(pairs(h.jld(thumbPose(0, 0, -30)), h.webTriangles), 0u);  // abducted in front of the palm
  for (const anim::Pose& pressed : {thumbPose(0, 0, 30), thumbPose(30, 60), thumbPose(50, 0)}) {
    const std::vector<Vec3f> jld = h.jld(pressed), lbs = h.linearBlend(pressed);
    // Pressed in, the thumb's flesh passes into the index's under either covering: contacts with
    // the rest of the skin, which the shot's finger contact flattens, not this job (on the remeshed
    // skin 70 / 105 / 19 web pairs against LBS 85 / 102 / 115). The web's own folds, both triangles
    // in it, are what the thumb web's operators answer for: no more than LBS's (64 / 35 / 0 against
    // LBS 69 / 58 / 74).
    EXPECT_LE(folds(jld, h.webTriangles), folds(lbs, h.webTriangles));
    EXPECT_LE(pairs(jld, cmcCrease), pairs(lbs, cmcCrease));  // at the CMC crease none (LBS 14 / 24 / 35)
  }
}

TEST(JldThumbWeb, TheFirstDorsalInterosseousSwellsAsTheThumbComesIn) {
  const Hand& h = boundHand();
  EXPECT_EQ(h.poseOf(anim::Pose{}, false).webBulge, 0.0f);
  EXPECT_EQ(h.poseOf(spread(), false).webBulge, 0.0f);  // spread: none
  const float in = h.poseOf(thumbPose(0, 0, 30), false).webBulge;  // the thumb against the index's side
  EXPECT_GT(in, 0.002f);
  EXPECT_LE(in, jld::formulas::kFdiHeight);
  // It lifts the web's back: the adducted web's back stands further out than without it.
  jld::JldPose pose = h.poseOf(thumbPose(0, 0, 30));
  std::vector<Vec3f> with(h.rest().size()), without(h.rest().size());
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(h.binding));
  ASSERT_TRUE((jld::JldDeformJob{&h.binding, &pose, h.rest(), with, scratch}.Run()));
  pose.webBulge = 0;
  ASSERT_TRUE((jld::JldDeformJob{&h.binding, &pose, h.rest(), without, scratch}.Run()));
  double lifted = 0;
  for (std::size_t v = 0; v < with.size(); ++v) lifted = std::max(lifted, static_cast<double>((with[v] - without[v]).length()));
  EXPECT_GT(lifted, 0.4 * in);  // the profile's peak falls between the remeshed skin's vertices
  EXPECT_LE(lifted, 1.01 * in);
}

TEST(JldThumbWeb, TheArcFollowsTheCmcOnly) {
  const Hand& h = boundHand();
  EXPECT_EQ(h.poseOf(anim::Pose{}, false).webArc, 0.0f);
  EXPECT_EQ(h.poseOf(spread(), false).webArc, 1.0f);  // a 40 degree turn
  anim::Pose wrist;
  wrist[{Side::Right, JointKind::Wrist, Finger::Index}].flexion = radians(80.0f);
  EXPECT_NEAR(h.poseOf(wrist, false).webArc, 0.0f, 1e-6f);  // the wrist turns the thumb and the index together
  // A pivot alone moves nothing (docs/language.md), the web included.
  const std::vector<Vec3f> pivoted = h.jld(thumbPose(0, -35));
  for (std::size_t v = 0; v < pivoted.size(); ++v) ASSERT_LT((pivoted[v] - h.rest()[v]).length(), 1e-6f) << v;
}

TEST(JldThumbWeb, SameBitsForAnyThreadCountAndForSingleVertices) {
  const Hand& h = boundHand();
  for (const anim::Pose& pose : {spread(), thumbPose(0, 0, 30)}) {
    const std::vector<Vec3f> serial = h.jld(pose);
    std::vector<Vec3f> one, many;
    tbb::task_arena(1).execute([&] { one = h.jld(pose, tbbParallelFor); });
    tbb::task_arena(4).execute([&] { many = h.jld(pose, tbbParallelFor); });
    EXPECT_EQ(std::memcmp(serial.data(), one.data(), serial.size() * sizeof(Vec3f)), 0);
    EXPECT_EQ(std::memcmp(serial.data(), many.data(), serial.size() * sizeof(Vec3f)), 0);
    // The AUTO_* solvers' path (a pose without samples, one vertex at a time): the job's vertex.
    const jld::JldPose few = h.poseOf(pose, false);
    std::size_t checked = 0;
    for (std::uint32_t v : h.binding.plan.webVertices) {
      if (v % 7) continue;
      const Vec3f single = jld::deformVertex(h.binding, few, v, h.rest()[v]);
      ASSERT_EQ(std::memcmp(&single, &serial[v], sizeof(Vec3f)), 0) << v;
      ++checked;
    }
    EXPECT_GT(checked, 50u);
  }
}

TEST(JldThumbWebFormulas, ShareArcAndBulge) {
  using namespace jld::formulas;
  // No reach: the palm's share, bit for bit; a wider band with it, never narrower.
  for (float dk : {1.0f, 1.1f, 1.3f, 1.5f, 2.0f, 3.0f}) {
    EXPECT_EQ(thumbWebShare(1.0f, dk, 0.0f), inBetweenShare(1.0f, dk));
    EXPECT_GE(thumbWebShare(1.0f, dk, 1.0f), inBetweenShare(1.0f, dk));
  }
  EXPECT_GT(thumbWebShare(1.0f, 2.0f, 1.0f), 0.0f);  // ri 1/3: inside the web's band, outside the palm's
  EXPECT_EQ(thumbWebShare(1.0f, 3.0f, 1.0f), 0.0f);  // ri 1/4
  EXPECT_EQ(thumbWebShare(0.0f, 0.0f, 1.0f), 1.0f);
  EXPECT_EQ(thumbWebReach(0.0f), 0.0f);
  EXPECT_EQ(thumbWebReach(0.5f), 1.0f);
  EXPECT_EQ(thumbWebReach(1.0f), 0.0f);
  EXPECT_EQ(thumbWebReach(-3.0f), 0.0f);
  EXPECT_EQ(thumbWebReach(std::numeric_limits<float>::quiet_NaN()) > 0, false);
  // The arc: the chord with no share or at equal directions; half way round at w = 1/2, at the
  // mean distance from the centre (the chord cuts inside it).
  const Vec3f c(0, 0, 0), a(1, 0, 0), b(0, 1, 0);
  const Vec3f chord = thumbWebArc(c, b * 0.5f, 0.5f, a * 0.5f, 0.5f, 0.0f);
  EXPECT_NEAR((chord - Vec3f(0.5f, 0.5f, 0)).length(), 0.0f, 1e-6f);
  const Vec3f arc = thumbWebArc(c, b * 0.5f, 0.5f, a * 0.5f, 0.5f, 1.0f);
  EXPECT_NEAR(arc.length(), 1.0f, 1e-5f);
  EXPECT_NEAR(arc.x, arc.y, 1e-6f);
  EXPECT_EQ(thumbWebArc(c, a * 0.25f, 0.25f, a * 0.75f, 0.75f, 1.0f).x, 1.0f);  // the same point: the chord
  EXPECT_EQ(thumbWebArc(c, b, 1.0f, a * 0.0f, 0.0f, 1.0f).y, 1.0f);            // one group only
  const Vec3f degenerate = thumbWebArc(c, c, 0.5f, a * 0.5f, 0.5f, 1.0f);      // a map at the centre
  EXPECT_TRUE(std::isfinite(degenerate.x) && std::isfinite(degenerate.y) && std::isfinite(degenerate.z));
  const Vec3f none = thumbWebArc(c, c, 0.0f, c, 0.0f, 1.0f);
  EXPECT_EQ(none.x, 0.0f);
  EXPECT_EQ(thumbWebArcShare(0.0f), 0.0f);
  EXPECT_EQ(thumbWebArcShare(kWebArcTurn), 1.0f);
  EXPECT_EQ(thumbWebArcShare(std::numeric_limits<float>::quiet_NaN()), 0.0f);
  // The bulge: none at the initial span or wider, up to kFdiHeight as it closes, none for bad spans.
  EXPECT_EQ(thumbWebBulge(1.0f, 1.0f), 0.0f);
  EXPECT_EQ(thumbWebBulge(1.5f, 1.0f), 0.0f);
  EXPECT_GT(thumbWebBulge(0.9f, 1.0f), 0.0f);
  EXPECT_EQ(thumbWebBulge(0.5f, 1.0f), kFdiHeight);
  EXPECT_EQ(thumbWebBulge(0.5f, 0.0f), 0.0f);
  EXPECT_EQ(thumbWebBulge(std::numeric_limits<float>::infinity(), 1.0f), 0.0f);
}
