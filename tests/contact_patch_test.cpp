// The AUTO_* solvers' contact patch (src/grasp/contact.h, contactPatch and solveContacts): the
// vertices a named vertex brings along, and a solve in which none of them passes the facet's plane
// while the named vertex is still where the contact is reported.
#include "anim/timeline.h"
#include "grasp/contact.h"
#include "grasp_test_support.h"
#include "hand/procedural_hand.h"
#include "jld/jld.h"
#include "mesh/primitives.h"
#include "skeleton/forward_kinematics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;
using grasp::testing::row;
using grasp::testing::Shot;

namespace {

// The straight index of the arm held forward, the default hand at DETAIL 6 bound with JLD, and
// PLANE objects for the solvers.
struct PatchShot : Shot {
  hand::HandModel hand;
  jld::JldBinding binding;
  std::vector<mesh::Model> objects;
  grasp::HandSurface hands[2];
  explicit PatchShot(const std::string& text, double patchRadius = grasp::kContactPatchRadius) : Shot(text) {
    hand::HandModelOptions options;
    options.cellSize = 0.006f;
    hand = hand::buildDefaultHand(skeleton, Side::Right, options);
    anim::Pose rest;
    std::vector<Mat44f> frames(skeleton.size());
    std::vector<float> vertical(skeleton.size());
    EXPECT_TRUE((skeleton::LocalToWorldJob{&skeleton, &rest, Mat44f(), frames, vertical}.Run()));
    binding = jld::bindJld(skeleton, Side::Right, jld::jointParameters(skeleton, parsed->program), frames, vertical, hand.skin.positions);
    hands[1].binding = &binding;
    hands[1].rest = hand.skin.positions;
    hands[1].landmark = [this](const std::string& name) { return hand::findLandmark(hand, name); };
    hands[1].patchRadius = patchRadius;
    for (const script::ObjectDecl& o : parsed->program.objects) {
      mesh::Model m;
      m.meshes.push_back(mesh::makePlane(o.size.x));
      objects.push_back(m);
    }
  }
  grasp::ContactSolution solve(script::Diagnostics& diagnostics) {
    return grasp::solveContacts(parsed->program, skeleton, Mat44f(), hands, objects, diagnostics);
  }
  // The skin vertices at `degrees` of the index's KNUCKLES1 flexion, at time 1.
  std::vector<Vec3f> posedAt(double degrees) {
    const anim::Timeline timeline(parsed->program);
    grasp::PoseSampler sampler(parsed->program, timeline, skeleton, Mat44f());
    const std::span<const Mat44f> frames =
        sampler.framesWith(1.0, {Side::Right, JointKind::Knuckle1, Finger::Index}, radians(static_cast<float>(degrees)));
    jld::JldPose pose = jld::allocatePose(binding, false);
    EXPECT_TRUE((jld::JldPoseJob{&skeleton, &binding, &sampler.pose(), frames, sampler.verticalFlexion(), &pose}.Run()));
    std::vector<Vec3f> out(hand.skin.positions.size());
    for (std::uint32_t v = 0; v < out.size(); ++v) out[v] = jld::deformVertex(binding, pose, v, hand.skin.positions[v]);
    return out;
  }
};

constexpr const char* kArm = "HAND RIGHT DEFAULT DETAIL 6\nSHOULDER RIGHT FLEXION 1 1 1 90\n";

// `OBJECT PLATE PLANE size AT centre ROTATE rx 0 rz` with its +Y along `normal`.
std::string plateFacing(const Vec3f& normal, const Vec3f& centre, float size) {
  // ROTATE rx 0 rz turns the plane's +y onto (-cos rx sin rz, cos rx cos rz, sin rx).
  const double rx = std::asin(std::clamp(static_cast<double>(normal.z), -1.0, 1.0)) * 180 / M_PI;
  const double rz = std::atan2(-normal.x, normal.y) * 180 / M_PI;
  char text[256];
  std::snprintf(text, sizeof text, "OBJECT PLATE PLANE %.9g AT %.9g %.9g %.9g ROTATE %.9g 0 %.9g\n", size, centre.x, centre.y, centre.z, rx, rz);
  return text;
}

TEST(ContactPatch, IsTheVertexThenItsSegmentsVerticesWithinTheRadius) {
  PatchShot shot(kArm);
  const auto pad = static_cast<std::uint32_t>(hand::findLandmark(shot.hand, "INDEX_PAD3"));
  const std::vector<std::uint32_t> patch = grasp::contactPatch(shot.binding, shot.hand.skin.positions, pad, grasp::kContactPatchRadius);
  ASSERT_GT(patch.size(), 5u);  // a fingertip's pad, not the vertex alone
  EXPECT_EQ(patch.front(), pad);
  EXPECT_TRUE(std::is_sorted(patch.begin() + 1, patch.end()));
  const std::uint16_t segment = shot.binding.influences[shot.binding.offsets[pad]].segment;
  // Exactly the vertices of the pad's segment within the radius.
  std::size_t expected = 0;
  for (std::uint32_t u = 0; u < shot.hand.skin.positions.size(); ++u) {
    const bool inside = shot.binding.influences[shot.binding.offsets[u]].segment == segment &&
                        (shot.hand.skin.positions[u] - shot.hand.skin.positions[pad]).length() <= grasp::kContactPatchRadius;
    expected += inside;
    EXPECT_EQ(inside, std::find(patch.begin(), patch.end(), u) != patch.end()) << u;
  }
  EXPECT_EQ(patch.size(), expected);
  // Radius 0, or a binding that does not have the vertex: the vertex alone.
  EXPECT_EQ(grasp::contactPatch(shot.binding, shot.hand.skin.positions, pad, 0.0), std::vector<std::uint32_t>{pad});
  EXPECT_EQ(grasp::contactPatch(shot.binding, shot.hand.skin.positions, pad, -1.0), std::vector<std::uint32_t>{pad});
  const auto beyond = static_cast<std::uint32_t>(shot.hand.skin.positions.size() + 3);
  EXPECT_EQ(grasp::contactPatch(shot.binding, shot.hand.skin.positions, beyond, 0.01), std::vector<std::uint32_t>{beyond});
  EXPECT_EQ(grasp::contactPatch(jld::JldBinding{}, shot.hand.skin.positions, pad, 0.01), std::vector<std::uint32_t>{pad});
}

// A plate the pad meets as the index's first knuckle closes, tilted 40 degrees about the finger's
// axis so that the pad's side meets it before its middle (INDEX_PAD3). The named vertex alone sinks
// the side of the pad through the plate; with its patch no patch vertex passes the plane, one of
// them touches it, and the named vertex is still the one reported. From either side of the plate.
TEST(ContactPatch, NoPatchVertexPassesThePlaneAndTheNamedVertexIsReported) {
  PatchShot probe(kArm);
  const auto pad = static_cast<std::uint32_t>(hand::findLandmark(probe.hand, "INDEX_PAD3"));
  const std::vector<std::uint32_t> patch = grasp::contactPatch(probe.binding, probe.hand.skin.positions, pad, grasp::kContactPatchRadius);
  const double wanted = 30.0;
  const std::vector<Vec3f> at = probe.posedAt(wanted), after = probe.posedAt(wanted + 0.01);
  const Vec3f motion = (after[pad] - at[pad]).normalized();
  const Vec3f along = (at[static_cast<std::size_t>(hand::findLandmark(probe.hand, "INDEX_TIP"))] - at[pad]).normalized();
  // The motion turned 40 degrees about the finger's axis (Rodrigues); at 30 the DETAIL 6 mesh's pad
  // side sinks only 0.75 mm with the named vertex alone.
  const float c = std::cos(static_cast<float>(40 * M_PI / 180)), s = std::sin(static_cast<float>(40 * M_PI / 180));
  const Vec3f tilted = (motion * c + (along % motion) * s + along * ((along ^ motion) * (1 - c))).normalized();
  for (const float facing : {-1.0f, 1.0f}) {  // -1: the plate faces the pad (it starts in front of it); +1: behind it
    const std::string text = std::string(kArm) + plateFacing(tilted * facing, at[pad], 0.1f) + "AUTO_F_1 1 RIGHT INDEX INDEX_PAD3 PLATE 0\n";
    const Vec3f normal = tilted * facing;
    // How far the patch's deepest vertex lies past the plane (metres, > 0: through it) at `degrees`.
    auto deepest = [&](PatchShot& shot, double degrees) {
      const std::vector<Vec3f> posed = shot.posedAt(degrees);
      double worst = -std::numeric_limits<double>::infinity();
      for (std::uint32_t u : patch) worst = std::max(worst, static_cast<double>(facing * ((posed[u] - at[pad]) ^ normal)));
      return worst;
    };
    // The named vertex alone: it lands on the plane, the pad's side 1 mm and more through it.
    PatchShot alone(text, 0.0);
    script::Diagnostics aloneDiagnostics;
    const std::vector<grasp::ContactResult> single = alone.solve(aloneDiagnostics).contacts;
    ASSERT_EQ(single.size(), 1u) << aloneDiagnostics.format(alone.parsed->sources);
    EXPECT_EQ(single[0].patchSize, 1u);
    EXPECT_EQ(single[0].leading, pad);
    EXPECT_LT(std::abs(single[0].distance), 1e-4);
    EXPECT_GT(deepest(alone, single[0].angle), 1e-3) << facing;
    // With the patch: an earlier angle, every patch vertex at or before the plane (within EPS),
    // the leading one on it, the named vertex reported short of it.
    PatchShot shot(text);
    script::Diagnostics diagnostics;
    const std::vector<grasp::ContactResult> results = shot.solve(diagnostics).contacts;
    ASSERT_EQ(results.size(), 1u) << diagnostics.format(shot.parsed->sources);
    EXPECT_EQ(diagnostics.all().size(), 0u) << diagnostics.format(shot.parsed->sources);
    const grasp::ContactResult& r = results[0];
    EXPECT_EQ(r.vertex, pad);
    EXPECT_EQ(r.patchSize, patch.size());
    EXPECT_NE(r.leading, pad);
    EXPECT_NE(std::find(patch.begin(), patch.end(), r.leading), patch.end());
    EXPECT_LT(std::abs(r.leadingDistance), 1e-4);
    EXPECT_LT(r.angle, single[0].angle) << facing;
    EXPECT_LE(deepest(shot, r.angle), 1e-4 + 1e-6) << facing;
    EXPECT_GT(std::abs(r.distance), 5e-4);  // the pad's middle stops short of the plane
    EXPECT_FALSE(r.offFacet);
    EXPECT_LT(r.trueDistance, std::abs(r.distance) + 1e-4 + grasp::kOnFacetTolerance);
  }
}

// A patch vertex that starts past the plane or within EPS of it (the plane cuts the finger at angle
// 0) takes no part: a plate the pad's middle meets at 5 degrees, tilted 86 degrees about the
// finger's axis, so that at angle 0 it already cuts the side of the pad. The pad still closes onto
// it, before its middle does: the leading vertex is one that started in front of the plane.
TEST(ContactPatch, VerticesStartingPastThePlaneTakeNoPart) {
  PatchShot probe(kArm);
  const auto pad = static_cast<std::uint32_t>(hand::findLandmark(probe.hand, "INDEX_PAD3"));
  const std::vector<std::uint32_t> patch = grasp::contactPatch(probe.binding, probe.hand.skin.positions, pad, grasp::kContactPatchRadius);
  const std::vector<Vec3f> at = probe.posedAt(5.0), after = probe.posedAt(5.01), start = probe.posedAt(0.0);
  const Vec3f motion = (after[pad] - at[pad]).normalized();
  const Vec3f along = (at[static_cast<std::size_t>(hand::findLandmark(probe.hand, "INDEX_TIP"))] - at[pad]).normalized();
  // (At 80 degrees the DETAIL 6 mesh's pad no longer reaches the plane at angle 0.)
  const float c = std::cos(static_cast<float>(86 * M_PI / 180)), s = std::sin(static_cast<float>(86 * M_PI / 180));
  const Vec3f normal = (motion * c + (along % motion) * s + along * ((along ^ motion) * (1 - c))).normalized() * -1.0f;
  std::size_t past = 0;
  for (std::uint32_t u : patch) past += ((start[u] - at[pad]) ^ normal) < 1e-4f;  // past it, or within EPS
  ASSERT_GT(past, 0u);                               // the plane cuts the patch at angle 0
  ASSERT_GT((start[pad] - at[pad]) ^ normal, 1e-4f);  // the named vertex starts in front of it
  const std::string text = std::string(kArm) + plateFacing(normal, at[pad], 0.1f) + "AUTO_F_1 1 RIGHT INDEX INDEX_PAD3 PLATE 0\n";
  PatchShot shot(text), alone(text, 0.0);
  script::Diagnostics diagnostics, aloneDiagnostics;
  const std::vector<grasp::ContactResult> results = shot.solve(diagnostics).contacts;
  const std::vector<grasp::ContactResult> single = alone.solve(aloneDiagnostics).contacts;
  ASSERT_EQ(results.size(), 1u) << diagnostics.format(shot.parsed->sources);
  ASSERT_EQ(single.size(), 1u) << aloneDiagnostics.format(alone.parsed->sources);
  EXPECT_NEAR(single[0].angle, 5.0, 0.2);  // EPS 0.1 mm at the slow approach of a steep plane
  const grasp::ContactResult& r = results[0];
  EXPECT_GT(r.angle, 0.0);
  EXPECT_LT(r.angle, single[0].angle);
  EXPECT_LT(std::abs(r.leadingDistance), 1e-4);
  EXPECT_GT(r.distance, 0.0);  // the named vertex in front of the plane
  EXPECT_GT((start[r.leading] - at[pad]) ^ normal, 1e-4f);  // it started in front of the plane
  EXPECT_EQ(r.patchSize, patch.size() - past);
}

}  // namespace
