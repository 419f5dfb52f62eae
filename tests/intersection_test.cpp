// The intersection process of the grasp stage (src/grasp/intersection.h): inside and depth by the
// winding number, the props of scenes/props closed and numbered as documented, and the facets of the
// primitives numbered as documented.
#include "grasp/contact.h"
#include "grasp/intersection.h"
#include "grasp_test_support.h"
#include "mesh/mesh_analysis.h"
#include "mesh/primitives.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace hf;
using grasp::testing::prop;

namespace {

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

}  // namespace
