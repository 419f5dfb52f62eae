// The grasp stage (src/grasp): objects held over time, the distance process, and the AUTO_* solvers.
#include "grasp/attachment.h"
#include "grasp/contact.h"
#include "grasp/intersection.h"
#include "grasp/penetration.h"
#include "mesh/embree_device.h"
#include "mesh/gltf_loader.h"
#include "mesh/mesh_analysis.h"
#include "mesh/primitives.h"
#include "hand/procedural_hand.h"
#include "script_test_support.h"
#include "skeleton/forward_kinematics.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <filesystem>
#include <string>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

Vec3f row(const Mat44f& m, int i) { return Vec3f(m[i][0], m[i][1], m[i][2]); }

float maxDifference(const Mat44f& a, const Mat44f& b) {
  float worst = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) worst = std::max(worst, std::abs(a[i][j] - b[i][j]));
  return worst;
}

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

// ---- the intersection process ------------------------------------------------------------------

TEST(Intersection, InsideAndDepthOfASphereAndABox) {
  mesh::Model ball;
  ball.meshes.push_back(mesh::makeSphere(0.5f, 48));
  Mat44f at;
  at.setTranslation(Vec3f(1, 2, 3));
  const grasp::Solid solid = grasp::makeSolid(ball, at);
  EXPECT_NEAR(grasp::windingNumber(solid, Vec3f(1, 2, 3)), 1.0, 1e-6);
  EXPECT_NEAR(grasp::windingNumber(solid, Vec3f(1.3f, 2, 3)), 1.0, 1e-6);
  EXPECT_NEAR(grasp::windingNumber(solid, Vec3f(2, 2, 3)), 0.0, 1e-6);
  EXPECT_NEAR(grasp::windingNumber(solid, Vec3f(1, 2, 3.6f)), 0.0, 1e-6);
  EXPECT_NEAR(grasp::distanceToSurface(solid, Vec3f(1.2f, 2, 3)), 0.3f, 0.005f);  // a tessellated sphere
  float d = 0;
  const long facet = grasp::nearestFacet(solid, Vec3f(1, 2.9f, 3), &d);  // above the top
  ASSERT_GE(facet, 0);
  EXPECT_GT(grasp::facetFrame(ball, static_cast<std::size_t>(facet), at)->y.y, 0.9f);
  EXPECT_NEAR(d, 0.4f, 0.005f);
  EXPECT_EQ(grasp::nearestFacet(grasp::Solid{}, Vec3f(0.0f)), -1);
  // A row of points through it: the inside ones, with their depths, in order.
  std::vector<Vec3f> points;
  for (int i = -10; i <= 10; ++i) points.push_back(Vec3f(1 + 0.06f * i, 2, 3));
  const std::vector<grasp::Penetration> inside = grasp::penetrations(solid, points);
  ASSERT_EQ(inside.size(), 17u);  // |0.06 i| < 0.5: i from -8 to 8
  EXPECT_EQ(inside.front().vertex, 2u);
  for (const grasp::Penetration& p : inside) EXPECT_NEAR(p.depth, 0.5f - std::abs(points[p.vertex].x - 1), 0.005f) << p.vertex;
  // Only the listed vertices.
  const std::vector<std::uint32_t> subset = {0, 10, 20, 99};  // 99: no such vertex, ignored
  const std::vector<grasp::Penetration> centre = grasp::penetrations(solid, points, subset);
  ASSERT_EQ(centre.size(), 1u);
  EXPECT_EQ(centre[0].vertex, 10u);
  // A box: depth to its nearest face.
  mesh::Model box;
  box.meshes.push_back(mesh::makeBox(Vec3f(2, 1, 4)));
  const grasp::Solid brick = grasp::makeSolid(box, Mat44f());
  const std::vector<Vec3f> probes = {Vec3f(0.9f, 0, 0), Vec3f(0, 0.45f, 1.5f), Vec3f(1.1f, 0, 0)};
  const std::vector<grasp::Penetration> hits = grasp::penetrations(brick, probes);
  ASSERT_EQ(hits.size(), 2u);
  EXPECT_NEAR(hits[0].depth, 0.1f, 1e-6f);
  EXPECT_NEAR(hits[1].depth, 0.05f, 1e-6f);
  // Nothing inside an empty solid.
  EXPECT_TRUE(grasp::penetrations(grasp::Solid{}, probes).empty());
}

// ---- attachment --------------------------------------------------------------------------------

struct Shot {
  std::unique_ptr<script::testing::Parsed> parsed;
  skeleton::Skeleton skeleton;
  explicit Shot(const std::string& text) : parsed(script::testing::parse(text)), skeleton(skeleton::buildDefaultSkeleton(parsed->program)) {
    EXPECT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  }
};

TEST(Attachment, HeldObjectsKeepTheirPoseToTheJointAndStayPutOtherwise) {
  Shot shot(R"(
OBJECT BALL SPHERE 0.03 AT 0.1 1.2 0.4 ROTATE 10 20 30
SHOULDER RIGHT FLEXION 1 5 1 20
SHOULDER RIGHT FLEXION 3 3 1 70
ELBOW RIGHT FLEXION 2 2 1 60
FINGER23 RIGHT INDEX KNUCKLES2 1 5 2 10
FINGER23 RIGHT INDEX KNUCKLES2 2 4 2 80
WRIST LEFT FLEXION 1 5 1 30
WRIST LEFT FLEXION 4 4 1 -20
OBJECTS BALL INDEX RIGHT KNUCKLES2 1.5 3
OBJECTS BALL THUMB LEFT KNUCKLES3 4 4.5
)");
  const script::Program& program = shot.parsed->program;
  const anim::Timeline timeline(program);
  grasp::PoseSampler sampler(program, timeline, shot.skeleton, Mat44f());
  const std::vector<grasp::ObjectMotion> motions = grasp::planObjectMotions(program, sampler);
  ASSERT_EQ(motions.size(), 1u);
  const grasp::ObjectMotion& ball = motions[0];
  ASSERT_EQ(ball.holds.size(), 2u);
  const Mat44f initial = objectTransform(Vec3f(0.1f, 1.2f, 0.4f), Vec3f(10, 20, 30), 1.0f);
  auto at = [&](double t) { return grasp::objectToWorldAt(ball, t, sampler.framesAt(t)); };
  // Before the first hold: where OBJECT put it.
  for (double t : {0.0, 1.0, 1.49}) EXPECT_LT(maxDifference(at(t), initial), 1e-6f) << t;
  // Held by the right index's KNUCKLES2: the same pose in that joint's frame all along, although
  // the arm and the finger move.
  const int k2 = shot.skeleton.jointOf({Side::Right, JointKind::Knuckle2, Finger::Index});
  const Mat44f relative = at(1.5) * sampler.framesAt(1.5)[static_cast<std::size_t>(k2)].inverse();
  EXPECT_LT(maxDifference(at(1.5), initial), 1e-6f);  // taken where it was
  float travelled = 0;
  for (double t = 1.5; t <= 3.0; t += 0.125) {
    const Mat44f world = at(t);
    EXPECT_LT(maxDifference(world * sampler.framesAt(t)[static_cast<std::size_t>(k2)].inverse(), relative), 1e-6f) << t;
    travelled = std::max(travelled, (row(world, 3) - row(initial, 3)).length());
  }
  EXPECT_GT(travelled, 0.05f);  // and it really moved with the hand
  // Released at 3: it stays there until the left thumb takes it at 4, from that same place.
  const Mat44f released = at(3.0);
  for (double t : {3.01, 3.5, 4.0}) EXPECT_LT(maxDifference(at(t), released), 1e-6f) << t;
  const int thumb = shot.skeleton.jointOf({Side::Left, JointKind::Knuckle3, Finger::Thumb});
  const Mat44f leftRelative = released * sampler.framesAt(4.0)[static_cast<std::size_t>(thumb)].inverse();
  EXPECT_LT(maxDifference(at(4.25) * sampler.framesAt(4.25)[static_cast<std::size_t>(thumb)].inverse(), leftRelative), 1e-6f);
  EXPECT_GT((row(at(4.5), 3) - row(released, 3)).length(), 1e-3f);  // the left wrist moved it
  EXPECT_LT(maxDifference(at(9.0), at(4.5)), 1e-6f);                 // and it stays after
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

// ---- the props of scenes/props (tools/make_props.cpp; numbering in scenes/props/README.md) -----

mesh::Model prop(const std::string& name) { return mesh::loadGltf(std::filesystem::path(HF_SOURCE_DIR) / "scenes/props" / name); }

TEST(Props, TheAppleAndTheGlassAreClosedFaceOutwardAndNumberedAsDocumented) {
  const mesh::Model apple = prop("apple.glb"), glass = prop("glass.glb");
  ASSERT_EQ(grasp::facetCount(apple), 1472u);
  ASSERT_EQ(grasp::facetCount(glass), 384u);
  const grasp::Solid appleSolid = grasp::makeSolid(apple, Mat44f()), glassSolid = grasp::makeSolid(glass, Mat44f());
  EXPECT_GT(mesh::signedVolume(apple.meshes[0].positions, apple.meshes[0].indices), 0.0);
  EXPECT_GT(mesh::signedVolume(glass.meshes[0].positions, glass.meshes[0].indices), 0.0);
  EXPECT_NEAR(grasp::windingNumber(appleSolid, Vec3f(0, 0.04f, 0)), 1.0, 1e-6);     // the apple's middle
  EXPECT_NEAR(grasp::windingNumber(appleSolid, Vec3f(0.1f, 0.04f, 0)), 0.0, 1e-6);
  EXPECT_NEAR(grasp::windingNumber(glassSolid, Vec3f(0.0345f, 0.05f, 0)), 1.0, 1e-6);  // in the wall
  EXPECT_NEAR(grasp::windingNumber(glassSolid, Vec3f(0, 0.05f, 0)), 0.0, 1e-6);       // the cup's air
  EXPECT_NEAR(grasp::windingNumber(glassSolid, Vec3f(0, 0.003f, 0)), 1.0, 1e-6);      // the base
  EXPECT_NEAR(appleSolid.bounds.min.y, 0.0f, 1e-6f);  // both stand on y = 0
  EXPECT_NEAR(glassSolid.bounds.min.y, 0.0f, 1e-6f);
  // Apple: facet 32 + 2 (i - 1) 32 + 2 j (+1) lies in band i (i = 1 at the top) at the segment j,
  // facing the direction of angle 360 j / 32 from +X toward -Z, 11.25 degrees wide.
  auto facing = [](const mesh::Model& m, std::size_t facet) { return grasp::facetFrame(m, facet, Mat44f())->y; };
  auto at = [](const mesh::Model& m, std::size_t facet) { return grasp::facetFrame(m, facet, Mat44f())->origin; };
  const std::size_t equatorPlusX = 32 + 2 * (11 * 32 + 0), equatorMinusX = 32 + 2 * (11 * 32 + 16), equatorPlusZ = 32 + 2 * (11 * 32 + 24);
  EXPECT_GT(facing(apple, equatorPlusX).x, 0.95f);
  EXPECT_LT(facing(apple, equatorMinusX).x, -0.95f);
  EXPECT_GT(facing(apple, equatorPlusZ).z, 0.95f);
  EXPECT_NEAR(at(apple, equatorPlusX).y, 0.032f, 0.004f);  // mid-height
  EXPECT_GT(facing(apple, 5).y, 0.0f);        // the stalk dimple's fan faces up
  EXPECT_LT(facing(apple, 1471).y, -0.5f);    // the last fan, underneath, faces down
  // Glass: outer wall 2 j (+1) at the angle 360 j / 48, base 96.., rim 144.., inner wall 240.., floor 336...
  EXPECT_GT(facing(glass, 0).x, 0.95f);
  EXPECT_LT(facing(glass, 48).x, -0.95f);     // j = 24: -X
  EXPECT_LT(facing(glass, 100).y, -0.99f);
  EXPECT_GT(facing(glass, 150).y, 0.99f);
  EXPECT_LT(facing(glass, 240).x, -0.95f);    // the inner wall at +X faces the axis
  EXPECT_GT(facing(glass, 340).y, 0.99f);
}

}  // namespace

// ---- penetration measured both ways ------------------------------------------------------------

namespace {

// A mesh's triangles moved by `at` (row vectors), as world positions and indices.
struct WorldMesh {
  std::vector<Vec3f> positions;
  std::vector<std::uint32_t> indices;
};
WorldMesh placed(const mesh::TriangleMesh& mesh, const Mat44f& at = Mat44f()) {
  WorldMesh out{{}, mesh.indices};
  for (const Vec3f& p : mesh.positions) out.positions.push_back(transformPoint(at, p));
  return out;
}
grasp::SurfaceIndex indexOf(mesh::EmbreeDevice& device, const WorldMesh& mesh) { return grasp::SurfaceIndex(device, mesh.positions, mesh.indices); }

// The default right hand at rest (straight fingers), DETAIL 6 as the shipped grasp scripts.
const hand::HandModel& restHand() {
  static const hand::HandModel hand = [] {
    hand::HandModelOptions options;
    options.cellSize = 0.006f;
    return hand::buildDefaultHand(skeleton::buildDefaultSkeleton(script::Program{}), Side::Right, options);
  }();
  return hand;
}
Vec3f landmark(const char* name) { return restHand().skin.positions[static_cast<std::size_t>(hand::findLandmark(restHand(), name))]; }

// The independent answer: the deepest of `samples` inside the closed surface `solid`, by brute
// force (every triangle's distance; the generalised winding number), refined by a fine grid round
// the best sample over the face it lies on. `nearby`: the triangles that can be nearest to any
// sample (all of them if empty).
struct Deepest {
  float depth = 0;
  Vec3f point{0.0f};
};
float bruteDistance(const WorldMesh& solid, const std::vector<std::uint32_t>& nearby, const Vec3f& p) {
  float best = std::numeric_limits<float>::infinity();
  for (std::uint32_t t : nearby)
    best = std::min(best, grasp::pointTriangleDistance(p, solid.positions[solid.indices[3 * t]], solid.positions[solid.indices[3 * t + 1]],
                                                       solid.positions[solid.indices[3 * t + 2]]));
  return best;
}
// The triangles of `solid` with a corner in `box`.
std::vector<std::uint32_t> trianglesIn(const WorldMesh& solid, const Imath::Box3f& box) {
  std::vector<std::uint32_t> out;
  for (std::uint32_t t = 0; t < solid.indices.size() / 3; ++t)
    for (int k = 0; k < 3; ++k)
      if (box.intersects(solid.positions[solid.indices[3 * t + k]])) {
        out.push_back(t);
        break;
      }
  return out;
}
// Samples every `step` metres over the parallelogram origin + s u + t v (s, t in [0, 1]).
void sampleFace(const Vec3f& origin, const Vec3f& u, const Vec3f& v, float step, std::vector<Vec3f>& out) {
  const int nu = std::max(1, static_cast<int>(std::ceil(u.length() / step))), nv = std::max(1, static_cast<int>(std::ceil(v.length() / step)));
  for (int i = 0; i <= nu; ++i)
    for (int j = 0; j <= nv; ++j) out.push_back(origin + u * (static_cast<float>(i) / nu) + v * (static_cast<float>(j) / nv));
}
Deepest bruteDeepest(const std::vector<Vec3f>& samples, const WorldMesh& solid, const std::vector<std::uint32_t>& nearby) {
  const grasp::Solid whole{solid.positions, solid.indices, {}};
  std::vector<std::pair<float, std::size_t>> byDistance;
  for (std::size_t i = 0; i < samples.size(); ++i) byDistance.push_back({bruteDistance(solid, nearby, samples[i]), i});
  std::sort(byDistance.begin(), byDistance.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [d, i] : byDistance)
    if (grasp::windingNumber(whole, samples[i]) > 0.5) return {d, samples[i]};
  return {};
}

// A box's six faces as parallelograms (origin, u, v), in the world.
struct Face {
  Vec3f origin, u, v;
};
std::vector<Face> boxFaces(Vec3f size, const Mat44f& at) {
  std::vector<Face> faces;
  const Vec3f h = size * 0.5f;
  for (int axis = 0; axis < 3; ++axis)
    for (float sign : {-1.0f, 1.0f}) {
      Vec3f origin = -h, u(0.0f), v(0.0f);
      origin[axis] = sign * h[axis];
      u[(axis + 1) % 3] = size[(axis + 1) % 3];
      v[(axis + 2) % 3] = size[(axis + 2) % 3];
      const Vec3f o = transformPoint(at, origin);
      faces.push_back({o, transformPoint(at, origin + u) - o, transformPoint(at, origin + v) - o});
    }
  return faces;
}

// Every 0.01 mm within 0.1 mm of `point` over the faces it lies on.
std::vector<Vec3f> refinedSamples(const std::vector<Face>& faces, const Vec3f& point) {
  std::vector<Vec3f> out;
  for (const Face& f : faces) {
    const Vec3f u = f.u.normalized(), v = f.v.normalized();
    if (std::abs((point - f.origin) ^ (u % v).normalized()) > 1e-6f) continue;
    for (int i = -10; i <= 10; ++i)
      for (int j = -10; j <= 10; ++j) {
        const Vec3f p = point + u * (1e-5f * i) + v * (1e-5f * j);
        const float s = (p - f.origin) ^ u, t = (p - f.origin) ^ v;
        if (s >= 0 && s <= f.u.length() && t >= 0 && t <= f.v.length()) out.push_back(p);
      }
  }
  return out;
}

Imath::Box3f grown(Imath::Box3f box, float by) {
  box.min -= Vec3f(by);
  box.max += Vec3f(by);
  return box;
}

// The independent answer for a box against the skin: the box's faces sampled every `step` metres
// within `region` (where they can be inside), the skin's triangles within `reach` of it tried for
// each sample, then the faces sampled finer round the deepest sample.
Deepest bruteDeepestOfBox(Vec3f size, const Mat44f& at, const Imath::Box3f& region, float step, const WorldMesh& skin, float reach) {
  std::vector<Vec3f> samples;
  for (const Face& f : boxFaces(size, at)) {
    std::vector<Vec3f> all;
    sampleFace(f.origin, f.u, f.v, step, all);
    for (const Vec3f& p : all)
      if (region.intersects(p)) samples.push_back(p);
  }
  const std::vector<std::uint32_t> nearby = trianglesIn(skin, grown(region, reach));
  const Deepest coarse = bruteDeepest(samples, skin, nearby);
  if (coarse.depth <= 0) return coarse;
  const Deepest refined = bruteDeepest(refinedSamples(boxFaces(size, at), coarse.point), skin, nearby);
  return refined.depth > coarse.depth ? refined : coarse;
}

// Both ways, and the same at 1 and 2 threads.
struct TwoWay {
  std::vector<grasp::VertexDepth> handInObject;
  grasp::SurfaceDepth objectInHand;
};
TwoWay measure(mesh::EmbreeDevice& device, const WorldMesh& hand, const WorldMesh& object) {
  const grasp::SurfaceIndex handIndex = indexOf(device, hand), objectIndex = indexOf(device, object);
  return {grasp::verticesInside(objectIndex, hand.positions), grasp::surfaceInside(objectIndex, handIndex)};
}
void expectSameAtOneAndTwoThreads(mesh::EmbreeDevice& device, const WorldMesh& hand, const WorldMesh& object) {
  TwoWay results[2];
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    results[threads - 1] = measure(device, hand, object);
  }
  ASSERT_EQ(results[0].handInObject.size(), results[1].handInObject.size());
  for (std::size_t i = 0; i < results[0].handInObject.size(); ++i) {
    EXPECT_EQ(results[0].handInObject[i].vertex, results[1].handInObject[i].vertex);
    EXPECT_EQ(results[0].handInObject[i].depth, results[1].handInObject[i].depth);
  }
  EXPECT_EQ(results[0].objectInHand.facets, results[1].objectInHand.facets);
  EXPECT_EQ(results[0].objectInHand.depth, results[1].objectInHand.depth);
  EXPECT_EQ(results[0].objectInHand.facet, results[1].objectInHand.facet);
}

Mat44f placedAt(const Vec3f& at, float degreesAboutZ = 0) {
  Mat44f m;
  m.setEulerAngles(Vec3f(0, 0, degreesAboutZ * static_cast<float>(M_PI) / 180.0f));
  m[3][0] = at.x;
  m[3][1] = at.y;
  m[3][2] = at.z;
  return m;
}

TEST(Penetration, ABladeThroughAFingerIsReportedAtItsTrueDepth) {
  // A 1.5 mm blade (30 x 30 mm) across the straight middle finger at its middle phalanx, its edge
  // 7.6 mm in from the pad (the finger's palmar side faces +X at rest).
  mesh::EmbreeDevice device;
  const WorldMesh skin = placed(restHand().skin);
  const Vec3f pad = landmark("MIDDLE_PAD2");
  const float edge = pad.x - 0.0076f;
  const Vec3f size(0.03f, 0.0015f, 0.03f);
  const Mat44f at = placedAt(Vec3f(edge + 0.015f, pad.y, pad.z));
  const WorldMesh blade = placed(mesh::makeBox(size), at);
  const TwoWay found = measure(device, skin, blade);
  // The independent answer: the blade's faces sampled every 0.1 mm where they can be inside (from
  // the edge to 1 mm past the pad), then every 0.01 mm round the deepest sample.
  Imath::Box3f region(Vec3f(edge - 1e-4f, pad.y - 0.001f, pad.z - 0.0151f), Vec3f(pad.x + 0.001f, pad.y + 0.001f, pad.z + 0.0151f));
  const Deepest truth = bruteDeepestOfBox(size, at, region, 1e-4f, skin, 0.012f);
  ASSERT_GT(truth.depth, 0.007f);
  EXPECT_NEAR(found.objectInHand.depth, truth.depth, 1e-4f);
  EXPECT_LE(found.objectInHand.depth, truth.depth + 2e-5f);  // a point of the blade, never above the truth
  EXPECT_GT(found.objectInHand.facets, 0u);
  // The skin's vertices inside the blade are at most half its thickness from its surface: the
  // measure that under-reported the cut.
  ASSERT_FALSE(found.handInObject.empty());
  for (const grasp::VertexDepth& v : found.handInObject) EXPECT_LE(v.depth, 0.00075f + 1e-6f);
  expectSameAtOneAndTwoThreads(device, skin, blade);
  float vertexDepth = 0;
  for (const grasp::VertexDepth& v : found.handInObject) vertexDepth = std::max(vertexDepth, v.depth);
  std::printf("blade: two-way %.4f mm, independent %.4f mm, vertices %.4f mm\n", found.objectInHand.depth * 1e3, truth.depth * 1e3, vertexDepth * 1e3);
}


TEST(Penetration, ABoxEdgeInTheSkinIsReportedAtItsTrueDepth) {
  // A 3 cm cube turned 45 degrees about z, its edge (along z) 0.73 mm into the back of the hand
  // (which faces -X at rest) where the back is highest along the edge (it rises toward the index:
  // there, at the cube's end). The skin's surface along the edge by bisection of the winding
  // number, every millimetre.
  mesh::EmbreeDevice device;
  const WorldMesh skin = placed(restHand().skin);
  const grasp::Solid whole{skin.positions, skin.indices, {}};
  const Vec3f back = landmark("BACK_CENTER");
  Vec3f highest(std::numeric_limits<float>::infinity());
  for (int mm = -15; mm <= 15; ++mm) {
    float out = back.x - 0.01f, in = back.x + 0.005f;
    const float y = back.y, z = back.z + 0.001f * mm;
    ASSERT_LT(grasp::windingNumber(whole, Vec3f(out, y, z)), 0.5);
    ASSERT_GT(grasp::windingNumber(whole, Vec3f(in, y, z)), 0.5);
    for (int step = 0; step < 24; ++step) {
      const float mid = 0.5f * (out + in);
      (grasp::windingNumber(whole, Vec3f(mid, y, z)) > 0.5 ? in : out) = mid;
    }
    if (out < highest.x) highest = Vec3f(out, y, z);
  }
  const Vec3f edgeAt = highest + Vec3f(0.00073f, 0, 0);
  const Vec3f size(0.03f);
  const Mat44f at = placedAt(Vec3f(edgeAt.x - 0.015f * std::sqrt(2.0f), back.y, back.z), 45);
  const WorldMesh cube = placed(mesh::makeBox(size), at);
  const TwoWay found = measure(device, skin, cube);
  // The independent answer, over the cube's faces within 5 mm of the highest point (elsewhere the
  // back falls away: the edge is shallower).
  const Imath::Box3f region(Vec3f(highest.x - 5e-5f, edgeAt.y - 0.001f, std::max(edgeAt.z - 0.005f, back.z - 0.0151f)),
                            Vec3f(edgeAt.x + 1e-4f, edgeAt.y + 0.001f, std::min(edgeAt.z + 0.005f, back.z + 0.0151f)));
  const Deepest truth = bruteDeepestOfBox(size, at, region, 5e-5f, skin, 0.01f);
  EXPECT_NEAR(truth.depth, 0.00073f, 5e-5f);  // the back is nearly flat there
  EXPECT_NEAR(found.objectInHand.depth, truth.depth, 1e-4f);
  EXPECT_LE(found.objectInHand.depth, truth.depth + 2e-5f);
  // The deepest point is on the edge; the skin's vertices inside the cube lie shallower.
  EXPECT_NEAR(found.objectInHand.point.x, edgeAt.x, 1e-5f);
  float vertexDepth = 0;
  for (const grasp::VertexDepth& v : found.handInObject) vertexDepth = std::max(vertexDepth, v.depth);
  EXPECT_LT(vertexDepth, found.objectInHand.depth);
  expectSameAtOneAndTwoThreads(device, skin, cube);
  std::printf("edge: two-way %.4f mm, independent %.4f mm, vertices %.4f mm\n", found.objectInHand.depth * 1e3, truth.depth * 1e3, vertexDepth * 1e3);
}

TEST(Penetration, NailsAreCheckedBothWays) {
  // A slab whose face lies 0.3 mm below the most dorsal point of the nails (the back faces -X).
  mesh::EmbreeDevice device;
  const WorldMesh nails = placed(restHand().nails);
  ASSERT_FALSE(nails.indices.empty());
  std::uint32_t top = 0;
  for (std::uint32_t v = 0; v < nails.positions.size(); ++v)
    if (nails.positions[v].x < nails.positions[top].x) top = v;
  const Vec3f p = nails.positions[top];
  const WorldMesh slab = placed(mesh::makeBox(Vec3f(0.01f, 0.01f, 0.01f)), placedAt(Vec3f(p.x + 0.0003f - 0.005f, p.y, p.z)));
  const TwoWay found = measure(device, nails, slab);
  ASSERT_FALSE(found.handInObject.empty());
  float deepest = 0;
  std::uint32_t vertex = 0;
  for (const grasp::VertexDepth& v : found.handInObject)
    if (v.depth > deepest) {
      deepest = v.depth;
      vertex = v.vertex;
    }
  EXPECT_EQ(vertex, top);
  EXPECT_NEAR(deepest, 0.0003f, 1e-6f);  // a vertex's depth: exactly its distance to the face
  EXPECT_GT(found.objectInHand.depth, 0.0f);  // the slab's face inside the nail shell
  EXPECT_LE(found.objectInHand.depth, 0.0003f + 1e-6f);
  // And nothing from a slab 0.3 mm clear of the nail.
  const WorldMesh clear = placed(mesh::makeBox(Vec3f(0.01f, 0.01f, 0.01f)), placedAt(Vec3f(p.x - 0.0003f - 0.005f, p.y, p.z)));
  const TwoWay none = measure(device, nails, clear);
  EXPECT_TRUE(none.handInObject.empty());
  EXPECT_EQ(none.objectInHand.facets, 0u);
  EXPECT_EQ(none.objectInHand.depth, 0.0f);
}

TEST(Penetration, AnObjectSunkIntoATableIsReportedBothWays) {
  // A 3 cm ball 4 mm into a table 4 cm thick (top at y = 0.5); a box 2.5 mm into it.
  mesh::EmbreeDevice device;
  const WorldMesh table = placed(mesh::makeBox(Vec3f(0.5f, 0.04f, 0.4f)), placedAt(Vec3f(0.3f, 0.48f, 0.3f)));
  const WorldMesh ball = placed(mesh::makeSphere(0.03f), placedAt(Vec3f(0.3f, 0.526f, 0.3f)));
  const grasp::SurfaceIndex tableIndex = indexOf(device, table), ballIndex = indexOf(device, ball);
  const grasp::SurfaceDepth ballInTable = grasp::surfaceInside(ballIndex, tableIndex), tableInBall = grasp::surfaceInside(tableIndex, ballIndex);
  EXPECT_NEAR(ballInTable.depth, 0.004f, 2e-5f);  // its bottom pole
  EXPECT_NEAR(ballInTable.point.y, 0.496f, 2e-5f);
  EXPECT_GT(ballInTable.facets, 0u);
  // The table's top under the ball's centre is 26 mm from it, 4 mm inside its surface (less the
  // tessellation's flattening).
  EXPECT_NEAR(tableInBall.depth, 0.004f, 1e-4f);
  EXPECT_GT(tableInBall.facets, 0u);
  const WorldMesh box = placed(mesh::makeBox(Vec3f(0.05f, 0.05f, 0.05f)), placedAt(Vec3f(0.2f, 0.5225f, 0.3f)));
  const grasp::SurfaceIndex boxIndex = indexOf(device, box);
  const grasp::SurfaceDepth boxInTable = grasp::surfaceInside(boxIndex, tableIndex);
  EXPECT_NEAR(boxInTable.depth, 0.0025f, 1e-6f);  // its bottom face, flat in the table: found at once
  EXPECT_GE(boxInTable.facets, 2u);
}

TEST(Penetration, ObjectsMerelyTouchingOrNearAreNotPenetrations) {
  mesh::EmbreeDevice device;
  const WorldMesh table = placed(mesh::makeBox(Vec3f(0.5f, 0.04f, 0.4f)), placedAt(Vec3f(0.3f, 0.48f, 0.3f)));
  const grasp::SurfaceIndex tableIndex = indexOf(device, table);
  auto none = [&](const WorldMesh& object, const char* what) {
    const grasp::SurfaceIndex objectIndex = indexOf(device, object);
    for (const grasp::SurfaceDepth& d : {grasp::surfaceInside(objectIndex, tableIndex), grasp::surfaceInside(tableIndex, objectIndex)}) {
      EXPECT_EQ(d.facets, 0u) << what;
      EXPECT_EQ(d.depth, 0.0f) << what;
    }
    EXPECT_TRUE(grasp::verticesInside(tableIndex, object.positions).empty()) << what;
    EXPECT_TRUE(grasp::verticesInside(objectIndex, table.positions).empty()) << what;
  };
  // The apple standing on the table (its lowest point at its origin), a ball resting on it, a box
  // lying flat on it, a box beside it face to face.
  const mesh::Model apple = prop("apple.glb");
  none(placed(apple.meshes[0], placedAt(Vec3f(0.3f, 0.5f, 0.3f))), "apple");
  none(placed(mesh::makeSphere(0.03f), placedAt(Vec3f(0.3f, 0.53f, 0.3f))), "ball");
  none(placed(mesh::makeBox(Vec3f(0.05f, 0.05f, 0.05f)), placedAt(Vec3f(0.2f, 0.525f, 0.3f))), "box on it");
  none(placed(mesh::makeBox(Vec3f(0.05f, 0.04f, 0.05f)), placedAt(Vec3f(0.575f, 0.48f, 0.3f))), "box beside it");
  // The hand 1 mm from a ball: nothing either way.
  const WorldMesh skin = placed(restHand().skin);
  const Vec3f pad = landmark("MIDDLE_PAD2");
  const WorldMesh ball = placed(mesh::makeSphere(0.02f, 96), placedAt(pad + Vec3f(0.021f, 0, 0)));
  const TwoWay near = measure(device, skin, ball);
  EXPECT_TRUE(near.handInObject.empty());
  EXPECT_EQ(near.objectInHand.facets, 0u);
  // ...and 0.5 mm into it, a little.
  const WorldMesh pressed = placed(mesh::makeSphere(0.02f, 96), placedAt(pad + Vec3f(0.0195f, 0, 0)));
  const TwoWay in = measure(device, skin, pressed);
  EXPECT_GT(in.objectInHand.depth, 0.0003f);
  EXPECT_LT(in.objectInHand.depth, 0.0006f);
}

TEST(Penetration, InsideAgreesWithTheWindingNumberAndCrossingsAreStrict) {
  // On the apple (a glTF mesh) and the glass (a cup: its air is outside), on a grid of points.
  mesh::EmbreeDevice device;
  for (const char* name : {"apple.glb", "glass.glb"}) {
    const mesh::Model m = prop(name);
    const grasp::Solid solid = grasp::makeSolid(m, Mat44f());
    const grasp::SurfaceIndex index(device, solid.positions, solid.indices);
    int tested = 0, insideCount = 0;
    for (float x = -0.05f; x <= 0.05f; x += 0.0043f)
      for (float y = -0.01f; y <= 0.1f; y += 0.0047f)
        for (float z = -0.05f; z <= 0.05f; z += 0.0051f) {
          const Vec3f p(x, y, z);
          if (index.closest(p).distance < 1e-4f) continue;
          const bool inside = grasp::windingNumber(solid, p) > 0.5;
          EXPECT_EQ(index.inside(p), inside) << name << " " << x << " " << y << " " << z;
          ++tested;
          insideCount += inside;
        }
    EXPECT_GT(insideCount, 100) << name;
    EXPECT_GT(tested - insideCount, 100) << name;
    // The closest point: the brute-force distance and facet.
    for (const Vec3f& p : {Vec3f(0.07f, 0.03f, 0.01f), Vec3f(0.001f, 0.04f, -0.002f), Vec3f(0, -0.02f, 0)}) {
      float d = 0;
      const long facet = grasp::nearestFacet(solid, p, &d);
      EXPECT_FLOAT_EQ(index.closest(p).distance, d) << name;
      EXPECT_EQ(static_cast<long>(index.closest(p).facet), facet) << name;
    }
  }
  // Crossing triangles, and those that only touch.
  const Vec3f flat[3] = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 0, 1)};
  const Vec3f through[3] = {Vec3f(0.2f, -0.5f, 0.2f), Vec3f(0.2f, 0.5f, 0.2f), Vec3f(0.3f, 0.5f, 0.3f)};
  const Vec3f onTop[3] = {Vec3f(0.2f, 0, 0.2f), Vec3f(0.2f, 0.5f, 0.2f), Vec3f(0.3f, 0.5f, 0.3f)};
  const Vec3f coplanar[3] = {Vec3f(0.1f, 0, 0.1f), Vec3f(0.5f, 0, 0.1f), Vec3f(0.1f, 0, 0.5f)};
  const Vec3f beside[3] = {Vec3f(2, -0.5f, 0), Vec3f(2, 0.5f, 0), Vec3f(2.1f, 0.5f, 0)};
  EXPECT_TRUE(grasp::trianglesCross(flat, through));
  EXPECT_TRUE(grasp::trianglesCross(through, flat));
  EXPECT_FALSE(grasp::trianglesCross(flat, onTop));
  EXPECT_FALSE(grasp::trianglesCross(flat, coplanar));
  EXPECT_FALSE(grasp::trianglesCross(flat, beside));
  // Bad input: an update of the wrong size, an index past the vertices.
  grasp::SurfaceIndex index(device, {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)}, {0, 1, 2});
  EXPECT_THROW(index.update(std::vector<Vec3f>(2)), std::invalid_argument);
  EXPECT_THROW(grasp::SurfaceIndex(device, {Vec3f(0, 0, 0)}, {0, 1, 2}), std::invalid_argument);
  // An empty surface: nothing near, nothing inside, nothing reaching into it.
  const grasp::SurfaceIndex empty(device, {}, {});
  EXPECT_FALSE(empty.inside(Vec3f(0.0f)));
  EXPECT_EQ(empty.closest(Vec3f(0.0f)).distance, std::numeric_limits<float>::infinity());
  EXPECT_EQ(grasp::surfaceInside(index, empty).facets, 0u);
  EXPECT_TRUE(grasp::verticesInside(empty, std::vector<Vec3f>{Vec3f(0.0f)}).empty());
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

TEST(ContactSolverIssue17, AVertexSolvedOnThePlaneButOffTheFacetWarnsWithItsTrueDistanceAndNearestFacet) {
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

TEST(ContactSolverIssue17, OfTwoCrossingsOfThePlaneTheOneOnTheFacetIsChosen) {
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

TEST(ContactSolverIssue17, TheRefusalsClosestDistanceIsTheRefinedMinimum) {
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

TEST(ContactSolverIssue17, TheWholeEpsRangeIsMet) {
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

TEST(ContactSolverIssue20, ASolvedAutoF1ReturnsOneKeyAndLeavesTheProgramAsItWas) {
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

TEST(ContactSolverIssue20, SolvedKeysReplaceTheScriptsAndEarlierSolvesInScriptOrder) {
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

namespace {

// ---- issue 17: the facets of the primitives, and the facet tree of check --contacts -------------

TEST(PrimitiveFacets, TheSphereBoxAndPlaneAreNumberedAsDocumented) {
  auto model = [](mesh::TriangleMesh mesh) {
    mesh::Model m;
    m.meshes.push_back(std::move(mesh));
    return m;
  };
  auto normal = [](const mesh::Model& m, std::size_t facet) { return grasp::facetFrame(m, facet, Mat44f())->y; };
  auto centre = [](const mesh::Model& m, std::size_t facet) { return grasp::facetFrame(m, facet, Mat44f())->origin; };
  // SPHERE (64 segments, 32 stacks, as the script's): the caps, the bands, the longitudes.
  const mesh::Model ball = model(mesh::makeSphere(1.0f));
  ASSERT_EQ(grasp::facetCount(ball), 3968u);
  for (std::size_t s = 0; s < 64; ++s) {
    EXPECT_GT(normal(ball, s).y, 0.99f) << s;
    EXPECT_LT(normal(ball, 3904 + s).y, -0.99f) << s;
    // Slice s: its longitude (from +Z towards +X) between 360 s / 64 and 360 (s + 1) / 64 degrees.
    for (std::size_t facet : {s, 64 + 2 * (64 * 14 + s), 64 + 2 * (64 * 14 + s) + 1, 3904 + s}) {
      const Vec3f c = centre(ball, facet);
      double longitude = std::atan2(c.x, c.z) * 180 / M_PI;
      if (longitude < 0) longitude += 360;
      EXPECT_GE(longitude, 5.625 * s - 1e-3) << facet;
      EXPECT_LE(longitude, 5.625 * (s + 1) + 1e-3) << facet;
    }
  }
  // Band r between the colatitudes 5.625 r and 5.625 (r + 1) degrees from +Y.
  for (int r = 1; r <= 30; ++r)
    for (std::size_t k : {0, 1}) {
      const Vec3f c = centre(ball, 64 + 2 * (64 * static_cast<std::size_t>(r - 1) + 7) + k).normalized();
      const double colatitude = std::acos(c.y) * 180 / M_PI;
      EXPECT_GT(colatitude, 5.625 * r) << r;
      EXPECT_LT(colatitude, 5.625 * (r + 1)) << r;
    }
  EXPECT_GT(normal(ball, 1888).x, 0.99f);  // just above the equator, facing +X
  EXPECT_GT(normal(ball, 1889).x, 0.99f);
  EXPECT_GT(normal(ball, 1888).y, 0.0f);
  EXPECT_GT(normal(ball, 1856).z, 0.99f);  // and +Z
  // BOX 0.2 0.1 0.4: two facets per face, +X -X +Y -Y +Z -Z; the top's 4 towards -X +Z, 5 towards +X -Z.
  const mesh::Model box = model(mesh::makeBox(Vec3f(0.2f, 0.1f, 0.4f)));
  ASSERT_EQ(grasp::facetCount(box), 12u);
  const Vec3f faces[6] = {Vec3f(1, 0, 0), Vec3f(-1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, -1, 0), Vec3f(0, 0, 1), Vec3f(0, 0, -1)};
  for (std::size_t f = 0; f < 12; ++f) EXPECT_GT(normal(box, f) ^ faces[f / 2], 0.9999f) << f;
  EXPECT_LT((centre(box, 4) - Vec3f(-0.1f / 3, 0.05f, 0.2f / 3)).length(), 1e-6f);
  EXPECT_LT((centre(box, 5) - Vec3f(0.1f / 3, 0.05f, -0.2f / 3)).length(), 1e-6f);
  // PLANE 2: 0 the half x <= z, 1 the half x >= z, both facing +Y.
  const mesh::Model plane = model(mesh::makePlane(2.0f));
  ASSERT_EQ(grasp::facetCount(plane), 2u);
  EXPECT_LT((centre(plane, 0) - Vec3f(-1.0f / 3, 0, 1.0f / 3)).length(), 1e-6f);
  EXPECT_LT((centre(plane, 1) - Vec3f(1.0f / 3, 0, -1.0f / 3)).length(), 1e-6f);
  EXPECT_GT(normal(plane, 0).y, 0.9999f);
  EXPECT_GT(normal(plane, 1).y, 0.9999f);
}

// SurfaceIndex::closest within a distance (check --contacts' nearest facets of every object within
// 10 cm): the same facet and distance as trying every triangle, and nothing beyond the distance.
TEST(Penetration, ClosestWithinADistanceIsTheBruteForceNearestFacet) {
  mesh::Model things;
  things.meshes.push_back(prop("apple.glb").meshes[0]);
  things.meshes.push_back(mesh::makeBox(Vec3f(0.3f, 0.02f, 0.2f)));
  things.meshes.push_back(mesh::makeSphere(0.01f, 12));
  Mat44f at;
  at.setTranslation(Vec3f(0.2f, 1.0f, -0.3f));
  const grasp::Solid solid = grasp::makeSolid(things, at);
  mesh::EmbreeDevice device;
  const grasp::SurfaceIndex index(device, solid.positions, solid.indices);
  std::uint32_t state = 12345;
  auto uniform = [&] {  // a fixed sequence, the same on every run
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) / static_cast<float>(1u << 24);
  };
  int within = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3f p = Vec3f(0.2f, 1.0f, -0.3f) + Vec3f(uniform() - 0.5f, uniform() - 0.5f, uniform() - 0.5f) * 0.5f;
    float brute = 0;
    const long expected = grasp::nearestFacet(solid, p, &brute);
    const grasp::SurfaceIndex::Closest got = index.closest(p, 0.1f);
    if (brute <= 0.1f) {
      ++within;
      EXPECT_NEAR(got.distance, brute, 1e-7f) << i;
      // The same facet, or one as near (where two faces meet at an edge or a corner, the float
      // rounding of the two distance formulas picks either).
      const std::uint32_t* t = &solid.indices[3 * got.facet];
      const float toGot = grasp::pointTriangleDistance(p, solid.positions[t[0]], solid.positions[t[1]], solid.positions[t[2]]);
      if (static_cast<long>(got.facet) != expected) {
        EXPECT_NEAR(toGot, brute, 1e-7f) << i;
      }
    } else {
      EXPECT_EQ(got.distance, std::numeric_limits<float>::infinity()) << i;
    }
  }
  EXPECT_GT(within, 600);  // 872 of the 3000 points are within 10 cm
  // Ties go to the lowest facet, as nearestFacet's: the centre of the plane lies on facets 0 and
  // 1's shared edge.
  mesh::Model plane;
  plane.meshes.push_back(mesh::makePlane(1.0f));
  const grasp::Solid flat = grasp::makeSolid(plane, Mat44f());
  EXPECT_EQ(grasp::SurfaceIndex(device, flat.positions, flat.indices).closest(Vec3f(0, 0.1f, 0), 1.0f).facet, 0u);
  EXPECT_EQ(grasp::nearestFacet(flat, Vec3f(0, 0.1f, 0)), 0);
  EXPECT_EQ(grasp::SurfaceIndex(device, {}, {}).closest(Vec3f(0, 0, 0), 1.0f).distance, std::numeric_limits<float>::infinity());
}

}  // namespace
