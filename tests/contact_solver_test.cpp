// The contact solvers of the grasp stage (src/grasp/contact.h): the bisection, the distance process
// (facet frames, the true distance), the AUTO_* solvers against the trigonometric answer and their
// located errors, the contacts that are true (the lateral check, the on-facet crossing, the refined
// closest distance, the EPS range), and the solved keys they return.
#include "anim/timeline.h"
#include "grasp/contact.h"
#include "grasp/intersection.h"
#include "grasp_test_support.h"
#include "hand/procedural_hand.h"
#include "jld/jld.h"
#include "mesh/primitives.h"
#include "skeleton/forward_kinematics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;
using grasp::testing::row;
using grasp::testing::Shot;

namespace {

// ---- bisection --------------------------------------------------------------------------------

TEST(Bisect, FindsTheAngleWithinEpsilonInFewSteps) {
  int calls = 0;
  auto f = [&](double degrees) {
    ++calls;
    return std::sin(degrees * M_PI / 180.0);
  };
  const grasp::SearchResult r = grasp::bisect(f, 0, 90, 0.5, 1e-6);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.angle, 30.0, 1e-3);
  EXPECT_LT(std::abs(r.value - 0.5), 1e-6);
  EXPECT_LE(r.steps, 30);
  EXPECT_EQ(r.evaluations, calls);
}

TEST(Bisect, TakesTheFirstCrossingAndSaysHowCloseItCameWhenThereIsNone) {
  // Crosses 0 at 30 and at 60: the first one as the joint closes.
  const grasp::SearchResult two = grasp::bisect([](double x) { return (x - 30) * (x - 60); }, 0, 90, 0, 1e-6);
  ASSERT_TRUE(two.found);
  EXPECT_NEAR(two.angle, 30.0, 1e-4);
  // Never reaches the target: not found, the refined minimum reported.
  const grasp::SearchResult none = grasp::bisect([](double x) { return 1 + (x - 40) * (x - 40); }, 0, 90, 0, 1e-6);
  EXPECT_FALSE(none.found);
  EXPECT_NEAR(none.closestAngle, 40.0, 1e-4);  // refined from the scan's sample nearest 40 (39.375)
  EXPECT_NEAR(none.closestValue, 1.0, 1e-9);
  // Touching at an end of the range.
  const grasp::SearchResult end = grasp::bisect([](double x) { return x; }, 0, 90, 90, 1e-9);
  ASSERT_TRUE(end.found);
  EXPECT_EQ(end.angle, 90.0);
}

// ---- the distance process --------------------------------------------------------------------

TEST(Distance, FacetBasisAndTrueDistance) {
  mesh::Model object;
  object.meshes.push_back(mesh::makeBox(Vec3f(1.0f)));
  object.meshes.push_back(mesh::makePlane(2.0f));
  ASSERT_EQ(grasp::facetCount(object), 14u);  // 12 box triangles, then the plane's 2
  Mat44f moved;
  moved.setTranslation(Vec3f(0, 3, 0));
  const std::optional<grasp::FacetFrame> top = grasp::facetFrame(object, 12, moved);
  ASSERT_TRUE(top);
  EXPECT_NEAR(top->y.y, 1.0f, 1e-6f);  // the plane faces up
  EXPECT_NEAR(top->origin.y, 3.0f, 1e-6f);
  EXPECT_NEAR(std::abs(top->x ^ top->y) + std::abs(top->z ^ top->y) + std::abs(top->x ^ top->z), 0.0f, 1e-6f);
  const Vec3f p = top->origin + Vec3f(0.1f, 0.25f, -0.05f);
  const Vec3f local = grasp::facetCoordinates(*top, p);
  EXPECT_NEAR(local.y, 0.25f, 1e-6f);  // signed distance
  EXPECT_NEAR(Vec3f(local.x, 0, local.z).length(), Vec3f(0.1f, 0, -0.05f).length(), 1e-6f);
  EXPECT_NEAR(grasp::facetCoordinates(*top, top->origin - Vec3f(0, 0.5f, 0)).y, -0.5f, 1e-6f);
  EXPECT_FALSE(grasp::facetFrame(object, 14, moved));
  // The true distance: inside the triangle, past an edge, past a corner.
  const Vec3f a(0, 0, 0), b(1, 0, 0), c(0, 0, -1);
  EXPECT_NEAR(grasp::pointTriangleDistance(Vec3f(0.2f, 0.5f, -0.2f), a, b, c), 0.5f, 1e-6f);
  EXPECT_NEAR(grasp::pointTriangleDistance(Vec3f(0.5f, 0.3f, 0.5f), a, b, c), std::sqrt(0.3f * 0.3f + 0.5f * 0.5f), 1e-6f);
  EXPECT_NEAR(grasp::pointTriangleDistance(Vec3f(2, 0, 0), a, b, c), 1.0f, 1e-6f);
  EXPECT_NEAR(grasp::pointTriangleDistance(Vec3f(1, 0, -1), a, b, c), std::sqrt(0.5f), 1e-6f);  // past the long edge
}

// ---- the solvers ----------------------------------------------------------------------------------

// The default right hand (coarse, for speed), bound with JLD like the renderer's, for the solvers.
struct SolverShot : Shot {
  hand::HandModel hand;
  jld::JldBinding binding;
  std::vector<mesh::Model> objects;
  grasp::HandSurface hands[2];
  explicit SolverShot(const std::string& text) : Shot(text) {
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
    // These tests measure the single-vertex search against geometry worked out for that vertex
    // (the paper's contact): no patch. contact_patch_test checks the patch.
    hands[1].patchRadius = 0;
    for (const script::ObjectDecl& o : parsed->program.objects) {
      mesh::Model m;
      if (o.shape == script::ObjectShape::Plane) m.meshes.push_back(mesh::makePlane(o.size.x));
      if (o.shape == script::ObjectShape::Sphere) m.meshes.push_back(mesh::makeSphere(o.radius));
      objects.push_back(m);
    }
  }
  grasp::ContactSolution solve(script::Diagnostics& diagnostics) {
    return grasp::solveContacts(parsed->program, skeleton, Mat44f(), hands, objects, diagnostics);
  }
};

// Rotation of v about the unit axis u by angle (radians), right-handed.
Vec3f rotated(const Vec3f& v, const Vec3f& u, double angle) {
  const float c = static_cast<float>(std::cos(angle)), s = static_cast<float>(std::sin(angle));
  return v * c + (u % v) * s + u * ((u ^ v) * (1.0f - c));
}

TEST(ContactSolver, AStraightFingerOverAPlateMatchesTheTrigonometricAnswer) {
  // The arm forward, the finger straight: the nail's skin vertex turns about the KNUCKLES3 axis.
  const std::string arm = "HAND RIGHT DEFAULT DETAIL 6\nSHOULDER RIGHT FLEXION 1 1 1 90\n";
  SolverShot probe(arm);
  const skeleton::Skeleton& skeleton = probe.skeleton;
  const anim::Timeline timeline(probe.parsed->program);
  grasp::PoseSampler sampler(probe.parsed->program, timeline, skeleton, Mat44f());
  const std::span<const Mat44f> frames = sampler.framesAt(1.0);
  const auto k3 = static_cast<std::size_t>(skeleton.jointOf({Side::Right, JointKind::Knuckle3, Finger::Index}));
  const Vec3f centre = row(frames[k3], 3), axis = row(frames[k3], 0).normalized(), palmward = row(frames[k3], 2);
  const Vec3f tip = row(frames[static_cast<std::size_t>(skeleton.tipOf(Side::Right, Finger::Index))], 3);
  // The skin vertex nearest a point 2 cm behind the middle of the last phalanx: on its back.
  jld::JldPose pose = jld::allocatePose(probe.binding, false);
  jld::JldPoseJob job{&skeleton, &probe.binding, &sampler.pose(), frames, sampler.verticalFlexion(), &pose};
  ASSERT_TRUE(job.Run());
  std::vector<Vec3f> posed(probe.hand.skin.positions.size());
  const Vec3f target = centre + (tip - centre) * 0.55f - palmward * 0.02f;
  std::uint32_t vertex = 0;
  for (std::uint32_t v = 0; v < posed.size(); ++v) {
    posed[v] = jld::deformVertex(probe.binding, pose, v, probe.hand.skin.positions[v]);
    if ((posed[v] - target).length() < (posed[vertex] - target).length()) vertex = v;
  }
  const Vec3f arm0 = posed[vertex] - centre;
  // The plate: through where the vertex is at 40 degrees, facing the way it moves there (so the
  // signed distance is |r| sin(a - 40) in the plane of the turn, its first root 40 degrees).
  const double wanted = 40.0 * M_PI / 180.0;
  const Vec3f there = centre + rotated(arm0, axis, wanted);
  const Vec3f normal = (axis % rotated(arm0, axis, wanted)).normalized();
  // ROTATE rx 0 rz turns the plane's +y onto (-cos rx sin rz, cos rx cos rz, sin rx).
  const double rx = std::asin(std::clamp(static_cast<double>(normal.z), -1.0, 1.0)) * 180 / M_PI;
  const double rz = std::atan2(-normal.x, normal.y) * 180 / M_PI;
  char plate[256];
  std::snprintf(plate, sizeof plate,
                "OBJECT PLATE PLANE 0.1 AT %.9g %.9g %.9g ROTATE %.9g 0 %.9g\nAUTO_F_2_3 1 RIGHT INDEX KNUCKLES3 %u PLATE 0 EPS 0.000001 HOLD 3\n",
                there.x, there.y, there.z, rx, rz, vertex);
  SolverShot shot(arm + plate);
  script::Diagnostics diagnostics;
  const grasp::ContactSolution solution = shot.solve(diagnostics);
  const std::vector<grasp::ContactResult>& results = solution.contacts;
  ASSERT_FALSE(diagnostics.hasErrors()) << diagnostics.format(shot.parsed->sources);
  ASSERT_EQ(results.size(), 1u);
  // The trigonometric answer, written out: the turned vertex's distance to the plate is
  // d(a) = n . (R(a) r - R(40) r) = A cos a + B sin a - d0 with A = n . r_perp, B = n . (axis x r).
  const Vec3f along = axis * (arm0 ^ axis), across = arm0 - along, side = axis % across;
  const double A = normal ^ across, B = normal ^ side, C = normal ^ (there - centre - along);
  const double phase = std::atan2(B, A), spread = std::acos(std::clamp(C / std::hypot(A, B), -1.0, 1.0));
  double expected = 1e9;
  for (double candidate : {phase - spread, phase + spread})
    for (int turn = -1; turn <= 1; ++turn) {
      const double angle = candidate + 2 * M_PI * turn;
      if (angle >= 0 && angle <= M_PI / 2 + 1e-9) expected = std::min(expected, angle);
    }
  ASSERT_NEAR(expected, wanted, 1e-4);
  // Within EPS in distance, so within EPS / |d'(a)| in angle (|d'| = |r_perp|, about a centimetre).
  const double slope = std::abs(-A * std::sin(expected) + B * std::cos(expected));
  ASSERT_GT(slope, 0.004);
  EXPECT_LT(std::abs(results[0].distance), 1e-6);
  EXPECT_NEAR(results[0].angle * M_PI / 180.0, expected, 1e-6 / slope * 1.01 + 1e-6);
  EXPECT_LE(results[0].steps, 30);
  // The keys written into the program: the timeline gives the angle at key 1.
  script::Program program = shot.parsed->program;
  grasp::applySolvedKeys(solution.keys, program);
  const int track = program.joint({Side::Right, JointKind::Knuckle3, Finger::Index}).tracks[0];
  EXPECT_NEAR(anim::Timeline(program).evaluate(program.tracks[static_cast<std::size_t>(track)], 1.0), results[0].angle, 1e-12);
  // HOLD 3: the same key at 3, so the joint stays there.
  EXPECT_NEAR(anim::Timeline(program).evaluate(program.tracks[static_cast<std::size_t>(track)], 3.0), results[0].angle, 1e-12);
  EXPECT_NEAR(anim::Timeline(program).evaluate(program.tracks[static_cast<std::size_t>(track)], 2.0), results[0].angle, 1e-9);
}

TEST(ContactSolver, BadVerticesFacetsAndUnreachablePlatesAreLocatedErrors) {
  auto errorOf = [](const std::string& text) {
    SolverShot shot(text);
    script::Diagnostics diagnostics;
    shot.solve(diagnostics);
    EXPECT_EQ(diagnostics.errorCount(), 1) << diagnostics.format(shot.parsed->sources);
    return diagnostics.all().empty() ? script::Diagnostic{} : diagnostics.all().front();
  };
  const std::string scene = "HAND RIGHT DEFAULT DETAIL 6\nOBJECT PLATE PLANE 0.1 AT 0 -5 0\n";
  script::Diagnostic d = errorOf(scene + "AUTO_F_1 1 RIGHT INDEX 99999999 PLATE 0\n");
  EXPECT_EQ(d.loc.line, 3);
  EXPECT_EQ(d.loc.col, 24);
  EXPECT_NE(d.message.find("hand vertex 99999999 is out of range (the RIGHT hand has"), std::string::npos) << d.message;
  d = errorOf(scene + "AUTO_F_1 1 RIGHT INDEX INDEX_TOP PLATE 0\n");
  EXPECT_EQ(d.loc.col, 24);
  EXPECT_NE(d.message.find("'INDEX_TOP' is no landmark of the RIGHT hand"), std::string::npos) << d.message;
  d = errorOf(scene + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 7\n");
  EXPECT_EQ(d.loc.col, 40);
  EXPECT_NE(d.message.find("facet 7 is out of range (PLATE has 2 facets, 0 to 1)"), std::string::npos) << d.message;
  // Five metres down: no flexion reaches it; the message says how close it came.
  d = errorOf(scene + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0\n");
  EXPECT_EQ(d.loc.line, 3);
  EXPECT_EQ(d.loc.col, 1);
  EXPECT_NE(d.message.find("AUTO_F_1: no flexion of RIGHT.INDEX.KNUCKLES1 in [0, 90.000 degrees] brings vertex INDEX_TIP to facet 0 of PLATE"),
            std::string::npos) << d.message;
  EXPECT_NE(d.message.find("the closest is"), std::string::npos) << d.message;
  // No left hand.
  d = errorOf(scene + "AUTO_WRIST 1 LEFT 0 PLATE 0\n");
  EXPECT_NE(d.message.find("AUTO_WRIST: there is no LEFT hand"), std::string::npos) << d.message;
}

}  // namespace

namespace {

// ---- issue 17: contacts that are true (the lateral check, the on-facet crossing, the refined
// closest distance, the EPS range) ------------------------------------------------------------

// The arm forward, the index straight; INDEX_TIP turning about KNUCKLES1 (rigidly: the finger's
// bones move with it) exactly as the solver deforms it.
struct TurningTip {
  static constexpr const char* kArm = "HAND RIGHT DEFAULT DETAIL 6\nSHOULDER RIGHT FLEXION 1 1 1 90\n";
  SolverShot probe{kArm};
  anim::Timeline timeline{probe.parsed->program};
  grasp::PoseSampler sampler{probe.parsed->program, timeline, probe.skeleton, Mat44f()};
  script::JointRef joint{Side::Right, JointKind::Knuckle1, Finger::Index};
  std::uint32_t vertex = static_cast<std::uint32_t>(hand::findLandmark(probe.hand, "INDEX_TIP"));
  Vec3f axis, centre;  // KNUCKLES1's flexion axis and centre at key 1
  TurningTip() {
    const std::span<const Mat44f> frames = sampler.framesAt(1.0);
    axis = row(frames[static_cast<std::size_t>(probe.skeleton.jointOf(joint))], 0).normalized();
    centre = row(frames[static_cast<std::size_t>(probe.skeleton.jointOf(joint))], 3);
  }
  // The unit direction from the axis to the tip at `degrees`, across the axis.
  Vec3f radial(double degrees) {
    const Vec3f r = at(degrees) - centre;
    return (r - axis * (r ^ axis)).normalized();
  }
  // The tip at `degrees` of KNUCKLES1 flexion.
  Vec3f at(double degrees) {
    const std::span<const Mat44f> frames = sampler.framesWith(1.0, joint, radians(static_cast<float>(degrees)));
    jld::JldPose pose = jld::allocatePose(probe.binding, false);
    jld::JldPoseJob job{&probe.skeleton, &probe.binding, &sampler.pose(), frames, sampler.verticalFlexion(), &pose};
    EXPECT_TRUE(job.Run());
    return jld::deformVertex(probe.binding, pose, vertex, probe.hand.skin.positions[vertex]);
  }
};

// `OBJECT PLATE PLANE size AT centre ROTATE rx 0 rz` with its +Y along `normal`, and the rotation
// it gets (the plate's local x and z axes in the world are its rows 0 and 2).
struct Plate {
  std::string command;
  Mat44f toWorld;
};
Plate plateFacing(const Vec3f& normal, const Vec3f& centre, float size) {
  // ROTATE rx 0 rz turns the plane's +y onto (-cos rx sin rz, cos rx cos rz, sin rx).
  const double rx = std::asin(std::clamp(static_cast<double>(normal.z), -1.0, 1.0)) * 180 / M_PI;
  const double rz = std::atan2(-normal.x, normal.y) * 180 / M_PI;
  char text[256];
  std::snprintf(text, sizeof text, "OBJECT PLATE PLANE %.9g AT %.9g %.9g %.9g ROTATE %.9g 0 %.9g\n", size, centre.x, centre.y, centre.z, rx, rz);
  return {text, objectTransform(centre, Vec3f(static_cast<float>(rx), 0, static_cast<float>(rz)), 1.0f)};
}

TEST(ContactSolverTrueContacts, AVertexSolvedOnThePlaneButOffTheFacetWarnsWithItsTrueDistanceAndNearestFacet) {
  TurningTip tip;
  // A plate facing the way the tip moves at 30 degrees (one crossing of its plane in [0, 90]),
  // 10 mm square, placed 3 mm past the tip along the plate's local x: the tip crosses the plane
  // 3 mm beyond the plate's -x edge. That edge is facet 0's (the triangle (-h,-h), (-h,h), (h,h) in
  // the plate's x, z); facet 1 (the other half, x >= z) is (h + 3 mm) / sqrt 2 = 5.657 mm away.
  const Vec3f there = tip.at(30.0);
  const Vec3f normal = (tip.at(30.01) - tip.at(29.99)).normalized();
  const float half = 0.005f, gap = 0.003f;
  Plate plate = plateFacing(normal, there, 2 * half);
  const Vec3f localX = row(plate.toWorld, 0);
  plate = plateFacing(normal, there + localX * (half + gap), 2 * half);
  ASSERT_LT(std::abs((row(plate.toWorld, 1) ^ normal) - 1.0f), 1e-5f);
  SolverShot shot(std::string(TurningTip::kArm) + plate.command + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 1 EPS 0.00001\n");
  script::Diagnostics diagnostics;
  const std::vector<grasp::ContactResult> results = shot.solve(diagnostics).contacts;
  ASSERT_FALSE(diagnostics.hasErrors()) << diagnostics.format(shot.parsed->sources);
  ASSERT_EQ(results.size(), 1u);
  const grasp::ContactResult& r = results[0];
  EXPECT_NEAR(r.angle, 30.0, 0.01);  // the paper's semantics kept: on the plane, within EPS
  EXPECT_LT(std::abs(r.distance), 1e-5);
  EXPECT_TRUE(r.offFacet);
  EXPECT_NEAR(r.trueDistance, (half + gap) / std::sqrt(2.0), 2e-6);
  EXPECT_EQ(r.nearestFacet, 0);
  EXPECT_NEAR(r.nearestFacetDistance, gap, 2e-6);
  EXPECT_EQ(r.crossings, 1);
  ASSERT_EQ(diagnostics.warningCount(), 1) << diagnostics.format(shot.parsed->sources);
  const script::Diagnostic& d = diagnostics.all().front();
  EXPECT_EQ(d.loc.line, 4);
  EXPECT_EQ(d.loc.col, 1);
  EXPECT_NE(d.message.find("AUTO_F_1: vertex INDEX_TIP reaches the plane of facet 1 of PLATE at "), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("but lies 5.657 mm from the facet itself (more than 0.510 mm"), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("the facet nearest the vertex is 0 (3.000 mm)"), std::string::npos) << d.message;
  // Facet 0, whose edge the tip passes 3 mm from, warns too; a plate under the tip does not.
  SolverShot edge(std::string(TurningTip::kArm) + plate.command + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0 EPS 0.00001\n");
  script::Diagnostics edgeDiagnostics;
  ASSERT_EQ(edge.solve(edgeDiagnostics).contacts.size(), 1u);
  EXPECT_EQ(edgeDiagnostics.warningCount(), 1);
  EXPECT_NE(edgeDiagnostics.all().front().message.find("lies 3.000 mm from the facet itself"), std::string::npos) << edgeDiagnostics.all().front().message;
  SolverShot under(std::string(TurningTip::kArm) + plateFacing(normal, there, 2 * half).command + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 1 EPS 0.00001\n");
  script::Diagnostics underDiagnostics;
  const std::vector<grasp::ContactResult> onIt = under.solve(underDiagnostics).contacts;
  ASSERT_EQ(onIt.size(), 1u);
  EXPECT_EQ(underDiagnostics.all().size(), 0u) << underDiagnostics.format(under.parsed->sources);
  EXPECT_FALSE(onIt[0].offFacet);
  EXPECT_LT(onIt[0].trueDistance, 2e-5);  // on the diagonal between the two facets
}

TEST(ContactSolverTrueContacts, OfTwoCrossingsOfThePlaneTheOneOnTheFacetIsChosen) {
  TurningTip tip;
  // A plane through the tip at 20 and at 60 degrees, parallel to the flexion axis: the tip crosses
  // it twice as the finger closes. The plate (1 cm) lies round the second crossing only; the first
  // is one chord (about 2 r sin 20 degrees, some 6 cm) away from it.
  const Vec3f first = tip.at(20.0), second = tip.at(60.0);
  ASSERT_GT((second - first).length(), 0.03f);
  const Vec3f normal = ((second - first) % tip.axis).normalized();
  const std::string script = std::string(TurningTip::kArm) + plateFacing(normal, second, 0.01f).command + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0 EPS 0.00001\n";
  SolverShot shot(script);
  script::Diagnostics diagnostics;
  const std::vector<grasp::ContactResult> results = shot.solve(diagnostics).contacts;
  ASSERT_EQ(results.size(), 1u) << diagnostics.format(shot.parsed->sources);
  EXPECT_EQ(diagnostics.all().size(), 0u) << diagnostics.format(shot.parsed->sources);
  EXPECT_NEAR(results[0].angle, 60.0, 0.05);
  EXPECT_FALSE(results[0].offFacet);
  EXPECT_EQ(results[0].crossings, 2);  // the first crossing was tried and passed over
  EXPECT_LT(results[0].trueDistance, 1e-4);  // its plane crossed at 20 degrees to it: EPS / sin 20 along it at most
  // The same plane with the plate round the first crossing: the first wins, as the joint closes.
  SolverShot near(std::string(TurningTip::kArm) + plateFacing(normal, first, 0.01f).command + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0 EPS 0.00001\n");
  script::Diagnostics nearDiagnostics;
  const std::vector<grasp::ContactResult> nearResults = near.solve(nearDiagnostics).contacts;
  ASSERT_EQ(nearResults.size(), 1u);
  EXPECT_NEAR(nearResults[0].angle, 20.0, 0.05);
  EXPECT_EQ(nearResults[0].crossings, 1);
  EXPECT_FALSE(nearResults[0].offFacet);
  // The search itself: crossings at 30 and 60 (and a sample on the target at 67.5), each offered in
  // turn; the accepted one wins, the first is kept when none is, and the calls are the same each time.
  auto f = [](double x) { return (x - 30) * (x - 60) * (x - 67.5); };
  const grasp::SearchResult any = grasp::bisect(f, 0, 90, 0, 1e-6);
  EXPECT_NEAR(any.angle, 30.0, 1e-6);
  EXPECT_TRUE(any.accepted);
  const grasp::SearchResult second60 = grasp::bisect(f, 0, 90, 0, 1e-6, 16, 40, [](double x) { return x > 45; });
  EXPECT_NEAR(second60.angle, 60.0, 1e-6);
  EXPECT_TRUE(second60.accepted);
  EXPECT_EQ(second60.solutions, 2);
  const grasp::SearchResult sample = grasp::bisect(f, 0, 90, 0, 1e-6, 16, 40, [](double x) { return x > 65; });
  EXPECT_EQ(sample.angle, 67.5);  // a scan sample on the target
  EXPECT_EQ(sample.steps, 0);
  EXPECT_EQ(sample.solutions, 3);
  const grasp::SearchResult none = grasp::bisect(f, 0, 90, 0, 1e-6, 16, 40, [](double) { return false; });
  ASSERT_TRUE(none.found);
  EXPECT_FALSE(none.accepted);
  EXPECT_NEAR(none.angle, 30.0, 1e-6);
  EXPECT_EQ(none.solutions, 3);
  const grasp::SearchResult again = grasp::bisect(f, 0, 90, 0, 1e-6, 16, 40, [](double) { return false; });
  EXPECT_EQ(again.angle, none.angle);
  EXPECT_EQ(again.evaluations, none.evaluations);
}

TEST(ContactSolverTrueContacts, TheRefusalsClosestDistanceIsTheRefinedMinimum) {
  // The search alone: |f| = 1 mm + (x - 41.3)^2 / 1000 mm never reaches 0; its minimum, 1 mm at
  // 41.3 degrees, lies between the scan's samples 39.375 and 45 (the old answer: 1.0037 at 39.375).
  const grasp::SearchResult r = grasp::bisect([](double x) { return 1e-3 + (x - 41.3) * (x - 41.3) * 1e-6; }, 0, 90, 0, 1e-6);
  EXPECT_FALSE(r.found);
  EXPECT_NEAR(r.closestValue, 1e-3, 1e-12);
  EXPECT_NEAR(r.closestAngle, 41.3, 1e-4);
  // Two dips, 3 mm at 12.2 and 2 mm at 71.1 degrees: each local minimum of the scan is refined, the
  // deeper one is the answer.
  auto twoDips = [](double x) { return std::min(3e-3 + (x - 12.2) * (x - 12.2) * 1e-6, 2e-3 + (x - 71.1) * (x - 71.1) * 1e-6); };
  const grasp::SearchResult two = grasp::bisect(twoDips, 0, 90, 0, 1e-6);
  EXPECT_FALSE(two.found);
  EXPECT_NEAR(two.closestValue, 2e-3, 1e-12);
  EXPECT_NEAR(two.closestAngle, 71.1, 1e-4);
  // A touch between two samples (it dips 0.2 mm below the target between 39.375 and 45, without a
  // sign change at any sample) is found by the refinement.
  const grasp::SearchResult dip = grasp::bisect([](double x) { return -2e-4 + (x - 42) * (x - 42) * 1e-4; }, 0, 90, 0, 1e-6);
  ASSERT_TRUE(dip.found);
  EXPECT_LT(std::abs(dip.value), 1e-6);
  EXPECT_NEAR(std::abs(dip.angle - 42), std::sqrt(2.0), 4e-3);  // |f| < 1e-6 within 1e-6 / |f'| = 0.0035 degrees

  // The solver: a plate facing the knuckle, 3 mm beyond the circle the tip draws, its plane
  // perpendicular to the tip's radius at 42.2 degrees: DIST(a) = 3 mm + r (1 - cos(a - 42.2)),
  // never 0, its minimum 3 mm at 42.2 degrees (the scan's nearest samples, 39.375 and 45, are
  // r (1 - cos 2.8) = 0.1 mm further).
  TurningTip tip;
  const double wanted = 42.2;
  const Vec3f there = tip.at(wanted);
  const Vec3f away = tip.radial(wanted);  // from the knuckle's axis out to the tip
  const double radius = ((there - tip.centre) ^ away);
  const double gap = 0.003;
  SolverShot shot(std::string(TurningTip::kArm) + plateFacing(-away, there + away * static_cast<float>(gap), 0.02f).command +
                  "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0\n");
  script::Diagnostics diagnostics;
  EXPECT_TRUE(shot.solve(diagnostics).contacts.empty());
  ASSERT_EQ(diagnostics.errorCount(), 1);
  const std::string& message = diagnostics.all().front().message;
  const std::size_t at = message.find("the closest is ");
  ASSERT_NE(at, std::string::npos) << message;
  const double closest = std::stod(message.substr(at + std::strlen("the closest is ")));
  const double angle = std::stod(message.substr(message.find(" at ", at) + 4));
  EXPECT_NEAR(closest, 3.000, 1.5e-3) << message;  // printed to a micrometre
  EXPECT_NEAR(angle, wanted, 0.05) << message;
  // To 0.2 micrometres (1e-4 mm is the deformation's single-precision noise a metre from the
  // origin), through the search the solver runs, on the same vertex in metres.
  EXPECT_GT(radius * (1 - std::cos(2.8 * M_PI / 180)), 8e-5);  // what the scan alone would be off by (r = 7.5 cm)
  const Vec3f plateNormal = -away, plateAt = there + away * static_cast<float>(gap);
  const grasp::SearchResult refined = grasp::bisect([&](double a) { return static_cast<double>((tip.at(a) - plateAt) ^ plateNormal); }, 0, 90, 0, 1e-4);
  EXPECT_FALSE(refined.found);
  EXPECT_NEAR(refined.closestValue, gap, 2e-7);
  EXPECT_NEAR(refined.closestAngle, wanted, 0.05);
}

TEST(ContactSolverTrueContacts, TheWholeEpsRangeIsMet) {
  // The resolver's range, kMinContactEpsilon to kMaxContactEpsilon: 1 micrometre to 10 cm.
  EXPECT_EQ(script::kMinContactEpsilon, 1e-6);
  EXPECT_EQ(script::kMaxContactEpsilon, 0.1);
  for (const char* bad : {"0.0000009", "0.1000001"}) {
    auto parsed = script::testing::parse(std::string("OBJECT PLATE PLANE 0.1\nAUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0 EPS ") + bad + "\n");
    ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << bad;
    EXPECT_EQ(parsed->diagnostics.all().front().loc.col, 46) << bad;
    EXPECT_NE(parsed->diagnostics.all().front().message.find("tolerance (metres) must be in [1e-06, 0.1]"), std::string::npos)
        << parsed->diagnostics.all().front().message;
  }
  // The smallest EPS, at many angles of the tip's path (its plane crossed at each), met every time
  // in the single-precision deformation, a metre from the origin.
  TurningTip tip;
  for (double wanted = 3.3; wanted < 90; wanted += 7.1) {
    const Vec3f there = tip.at(wanted);
    const Vec3f normal = (tip.at(wanted + 0.01) - tip.at(wanted - 0.01)).normalized();
    SolverShot shot(std::string(TurningTip::kArm) + plateFacing(normal, there, 0.02f).command + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0 EPS 0.000001\n");
    script::Diagnostics diagnostics;
    const std::vector<grasp::ContactResult> results = shot.solve(diagnostics).contacts;
    ASSERT_EQ(results.size(), 1u) << wanted << ": " << diagnostics.format(shot.parsed->sources);
    EXPECT_LT(std::abs(results[0].distance), 1e-6) << wanted;
    EXPECT_NEAR(results[0].angle, wanted, 1e-3) << wanted;
    EXPECT_FALSE(results[0].offFacet) << wanted;
  }
  // The largest: 10 cm. The plate 2 cm across the tip's path at 40 degrees: the tip at 0 degrees is
  // within 10 cm of its plane, so the first sample is the solution (and on the facet within
  // 10 cm + 0.5 mm).
  const Vec3f there = tip.at(40.0);
  const Vec3f normal = (tip.at(40.01) - tip.at(39.99)).normalized();
  SolverShot wide(std::string(TurningTip::kArm) + plateFacing(normal, there, 0.02f).command + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0 EPS 0.1\n");
  script::Diagnostics diagnostics;
  const std::vector<grasp::ContactResult> results = wide.solve(diagnostics).contacts;
  ASSERT_EQ(results.size(), 1u) << diagnostics.format(wide.parsed->sources);
  EXPECT_EQ(results[0].angle, 0.0);
  EXPECT_LT(std::abs(results[0].distance), 0.1);
  EXPECT_GT(std::abs(results[0].distance), 0.01);
  EXPECT_FALSE(results[0].offFacet);
  // Below the range, a crossing narrower than single precision resolves is refused as such, not as
  // an unreachable facet: the search's own report of it.
  const grasp::SearchResult jump = grasp::bisect([](double x) { return x < 50 ? -1e-3 : 1e-3; }, 0, 90, 0, 1e-6);
  EXPECT_FALSE(jump.found);
  EXPECT_TRUE(jump.unresolved);
  EXPECT_LT(jump.unresolvedAngles[0], 50.0);
  EXPECT_GE(jump.unresolvedAngles[1], 50.0);
  EXPECT_LT(jump.unresolvedAngles[1] - jump.unresolvedAngles[0], 1e-9);
  EXPECT_EQ(jump.unresolvedValues[0], -1e-3);
  EXPECT_EQ(jump.unresolvedValues[1], 1e-3);
}

// ---- issue 20: one-way data: the solvers return their keys, the caller writes them ---------------

// Every track of `actual` as in `expected`: its name, rest value and keys (key, value, location).
void expectSameTracks(const script::Program& actual, const script::Program& expected) {
  ASSERT_EQ(actual.tracks.size(), expected.tracks.size());
  for (std::size_t t = 0; t < expected.tracks.size(); ++t) {
    const script::Track &a = actual.tracks[t], &e = expected.tracks[t];
    EXPECT_EQ(a.name, e.name);
    EXPECT_EQ(a.restValue, e.restValue) << e.name;
    ASSERT_EQ(a.keys.size(), e.keys.size()) << e.name;
    for (std::size_t k = 0; k < e.keys.size(); ++k) {
      EXPECT_EQ(a.keys[k].key, e.keys[k].key) << e.name;
      EXPECT_EQ(a.keys[k].value, e.keys[k].value) << e.name;
      EXPECT_EQ(a.keys[k].loc.file, e.keys[k].loc.file) << e.name;
      EXPECT_EQ(a.keys[k].loc.line, e.keys[k].loc.line) << e.name;
      EXPECT_EQ(a.keys[k].loc.col, e.keys[k].loc.col) << e.name;
    }
  }
}

TEST(ContactSolverKeys, ASolvedAutoF1ReturnsOneKeyAndLeavesTheProgramAsItWas) {
  TurningTip tip;
  const Vec3f normal = (tip.at(30.01) - tip.at(29.99)).normalized();
  SolverShot shot(std::string(TurningTip::kArm) + plateFacing(normal, tip.at(30.0), 0.02f).command +
                  "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0 EPS 0.00001\n");
  const script::Program before = shot.parsed->program;
  script::Diagnostics diagnostics;
  const grasp::ContactSolution solution = shot.solve(diagnostics);
  ASSERT_EQ(diagnostics.all().size(), 0u) << diagnostics.format(shot.parsed->sources);
  ASSERT_EQ(solution.contacts.size(), 1u);
  expectSameTracks(shot.parsed->program, before);  // the solver wrote nothing into its input
  // One key: KNUCKLES1's flexion at key 1 (1 s), the solved angle, at the command.
  const int track = before.joint(tip.joint).tracks[static_cast<int>(script::Dof::Flexion)];
  ASSERT_GE(track, 0);
  EXPECT_TRUE(before.tracks[static_cast<std::size_t>(track)].keys.empty());
  ASSERT_EQ(solution.keys.size(), 1u);
  const grasp::SolvedKey& key = solution.keys[0];
  EXPECT_EQ(key.contact, 0u);
  EXPECT_EQ(key.track, track);
  EXPECT_EQ(key.key, 1);
  EXPECT_EQ(anim::Timeline(before).keyTime(key.key), 1.0);
  EXPECT_EQ(key.value, solution.contacts[0].angle);
  EXPECT_NEAR(key.value, 30.0, 0.01);
  EXPECT_EQ(key.loc.line, 4);
  EXPECT_EQ(key.loc.col, 1);
  // Written into a copy, it is that track's only key.
  script::Program solved = before;
  grasp::applySolvedKeys(solution.keys, solved);
  const std::vector<script::ScalarKey>& keys = solved.tracks[static_cast<std::size_t>(track)].keys;
  ASSERT_EQ(keys.size(), 1u);
  EXPECT_EQ(keys[0].key, 1);
  EXPECT_EQ(keys[0].value, key.value);
  EXPECT_EQ(keys[0].loc.line, 4);
  for (std::size_t t = 0; t < before.tracks.size(); ++t) {
    if (static_cast<int>(t) == track) continue;
    EXPECT_EQ(solved.tracks[t].keys.size(), before.tracks[t].keys.size()) << before.tracks[t].name;
  }
}

TEST(ContactSolverKeys, SolvedKeysReplaceTheScriptsAndEarlierSolvesInScriptOrder) {
  TurningTip tip;
  const Vec3f normal = (tip.at(30.01) - tip.at(29.99)).normalized();
  // The script keys KNUCKLES1 at 1 and 2; the first solve replaces key 1 and holds to 3, the second
  // solves again at 3 and replaces its hold key.
  SolverShot shot(std::string(TurningTip::kArm) + plateFacing(normal, tip.at(30.0), 0.02f).command +
                  "FINGER1 RIGHT INDEX FLEXION 1 2 1 10\n"
                  "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0 EPS 0.00001 HOLD 3\n"
                  "AUTO_F_1 3 RIGHT INDEX INDEX_TIP PLATE 0 EPS 0.00001\n");
  const script::Program before = shot.parsed->program;
  script::Diagnostics diagnostics;
  const grasp::ContactSolution solution = shot.solve(diagnostics);
  ASSERT_FALSE(diagnostics.hasErrors()) << diagnostics.format(shot.parsed->sources);
  ASSERT_EQ(solution.contacts.size(), 2u);
  expectSameTracks(shot.parsed->program, before);
  const int track = before.joint(tip.joint).tracks[static_cast<int>(script::Dof::Flexion)];
  // Per solve, its key, then its HOLD key.
  ASSERT_EQ(solution.keys.size(), 3u);
  const int expectedContact[3] = {0, 0, 1}, expectedKey[3] = {1, 3, 3}, expectedLine[3] = {5, 5, 6};
  for (int k = 0; k < 3; ++k) {
    const grasp::SolvedKey& key = solution.keys[static_cast<std::size_t>(k)];
    EXPECT_EQ(key.contact, static_cast<std::size_t>(expectedContact[k])) << k;
    EXPECT_EQ(key.track, track) << k;
    EXPECT_EQ(key.key, expectedKey[k]) << k;
    EXPECT_EQ(key.value, solution.contacts[key.contact].angle) << k;
    EXPECT_EQ(key.loc.line, expectedLine[k]) << k;
  }
  // Written in order: key 1 the first solve's, key 2 the script's, key 3 the second solve's.
  script::Program solved = before;
  grasp::applySolvedKeys(solution.keys, solved);
  const std::vector<script::ScalarKey>& keys = solved.tracks[static_cast<std::size_t>(track)].keys;
  ASSERT_EQ(keys.size(), 3u);
  EXPECT_EQ(keys[0].key, 1);
  EXPECT_EQ(keys[0].value, solution.contacts[0].angle);
  EXPECT_EQ(keys[0].loc.line, 5);
  EXPECT_EQ(keys[1].key, 2);
  EXPECT_EQ(keys[1].value, 10.0);
  EXPECT_EQ(keys[1].loc.line, 4);
  EXPECT_EQ(keys[2].key, 3);
  EXPECT_EQ(keys[2].value, solution.contacts[1].angle);
  EXPECT_EQ(keys[2].loc.line, 6);
  // A track the program does not have is refused.
  const grasp::SolvedKey stray{0, static_cast<int>(solved.tracks.size()), 1, 0.0, {}};
  EXPECT_THROW(grasp::applySolvedKeys(std::span<const grasp::SolvedKey>(&stray, 1), solved), std::invalid_argument);
}

}  // namespace
