// Tests of mesh/mesh_quality.h (minimum angles, triangle quality, shading normals against the
// surface, a region's self-intersections, the angle summaries) and of the region volumes check
// --mesh reads (jld::regionVolume, mesh::signedVolume), on meshes whose answers are known.
#include "jld/metrics.h"
#include "mesh/mesh_analysis.h"
#include "mesh/mesh_quality.h"
#include "mesh/primitives.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace hf::mesh {
namespace {

// A mesh of loose triangles, three new vertices each.
struct Soup {
  std::vector<Vec3f> positions;
  std::vector<std::uint32_t> indices;
  void add(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
    const auto base = static_cast<std::uint32_t>(positions.size());
    positions.insert(positions.end(), {a, b, c});
    indices.insert(indices.end(), {base, base + 1, base + 2});
  }
  // Two triangles crossing each other through their middles, around `at`.
  void addCrossingPair(const Vec3f& at) {
    add(at + Vec3f(-1, 0, -1), at + Vec3f(1, 0, -1), at + Vec3f(0, 0, 1));
    add(at + Vec3f(0, -1, -0.5f), at + Vec3f(0, 1, -0.5f), at + Vec3f(0, 0, 0.5f));
  }
};

TEST(MinimumAngle, KnownTriangles) {
  EXPECT_NEAR(minimumAngleDegrees({0, 0, 0}, {1, 0, 0}, {0.5f, std::sqrt(3.0f) / 2, 0}), 60.0, 1e-4);
  EXPECT_NEAR(minimumAngleDegrees({0, 0, 0}, {1, 0, 0}, {0, 1, 0}), 45.0, 1e-9);
  // A 10-degree sliver: the corner at the origin between the x axis and a ray 10 degrees above it.
  const float tenDegrees = static_cast<float>(10.0 * std::numbers::pi / 180.0);
  EXPECT_NEAR(minimumAngleDegrees({0, 0, 0}, {1, 0, 0}, {std::cos(tenDegrees), std::sin(tenDegrees), 0}), 10.0, 1e-4);
  // Degenerate: collinear corners, a repeated corner.
  EXPECT_EQ(minimumAngleDegrees({0, 0, 0}, {1, 0, 0}, {2, 0, 0}), 0.0);
  EXPECT_EQ(minimumAngleDegrees({0, 0, 0}, {0, 0, 0}, {0, 1, 0}), 0.0);
}

TEST(TriangleQuality, CubeHasNoSlivers) {
  const TriangleMesh cube = makeBox({1, 1, 1});
  const std::vector<float> angles = minimumAngles(cube.positions, cube.indices);
  ASSERT_EQ(angles.size(), 12u);
  const TriangleQuality quality = triangleQuality(angles, {});
  EXPECT_EQ(quality.triangles, 12u);
  EXPECT_EQ(quality.slivers, 0u);
  EXPECT_EQ(quality.sliverShare, 0.0);
  EXPECT_NEAR(quality.minimumAngle.p1, 45.0, 1e-4);
  EXPECT_NEAR(quality.minimumAngle.median, 45.0, 1e-4);
  EXPECT_NEAR(quality.minimumAngle.min, 45.0, 1e-4);
}

TEST(TriangleQuality, CountsSliversInTheMaskOnly) {
  Soup soup;
  soup.add({0, 0, 0}, {1, 0, 0}, {0.5f, 0.9f, 0});    // good
  soup.add({0, 0, 0}, {1, 0, 0}, {0.5f, 0.05f, 0});   // a sliver (about 5.7 degrees)
  soup.add({0, 0, 0}, {1, 0, 0}, {2, 0, 0});          // degenerate: 0
  const std::vector<float> angles = minimumAngles(soup.positions, soup.indices);
  const TriangleQuality all = triangleQuality(angles, {});
  EXPECT_EQ(all.triangles, 3u);
  EXPECT_EQ(all.slivers, 2u);
  EXPECT_NEAR(all.sliverShare, 2.0 / 3.0, 1e-12);
  const std::vector<std::uint8_t> firstTwo = {1, 1, 0};
  const TriangleQuality some = triangleQuality(angles, firstTwo);
  EXPECT_EQ(some.triangles, 2u);
  EXPECT_EQ(some.slivers, 1u);
  EXPECT_NEAR(some.minimumAngle.min, std::atan2(0.05, 0.5) * 180 / std::numbers::pi, 1e-4);
  // A stricter threshold counts the good one too; a mask of zeros has nothing.
  EXPECT_EQ(triangleQuality(angles, firstTwo, 70.0).slivers, 2u);
  const std::vector<std::uint8_t> none = {0, 0, 0};
  EXPECT_EQ(triangleQuality(angles, none).triangles, 0u);
  EXPECT_EQ(triangleQuality(angles, none).sliverShare, 0.0);
}

TEST(AngleSummary, NearestRankPercentiles) {
  std::vector<float> values;
  for (int v = 100; v >= 1; --v) values.push_back(static_cast<float>(v));  // any order
  values.push_back(std::numeric_limits<float>::quiet_NaN());
  const AngleSummary s = summarizeAngles(values);
  EXPECT_EQ(s.count, 100u);
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.p1, 1.0);
  EXPECT_EQ(s.median, 50.0);
  EXPECT_EQ(s.p95, 95.0);
  EXPECT_EQ(s.p99, 99.0);
  EXPECT_EQ(s.max, 100.0);
  const AngleSummary empty = summarizeAngles({});
  EXPECT_EQ(empty.count, 0u);
  EXPECT_EQ(empty.max, 0.0);
  const float one[] = {7};
  EXPECT_EQ(summarizeAngles(one).p1, 7.0);
  EXPECT_EQ(summarizeAngles(one).p99, 7.0);
}

// A flat 3 x 3 grid of vertices in the y = 0 plane, triangles wound so that they face +y.
struct Grid {
  std::vector<Vec3f> positions;
  std::vector<std::uint32_t> indices;
  Grid() {
    for (int z = 0; z < 3; ++z)
      for (int x = 0; x < 3; ++x) positions.push_back(Vec3f(static_cast<float>(x), 0, static_cast<float>(z)));
    for (std::uint32_t z = 0; z < 2; ++z)
      for (std::uint32_t x = 0; x < 2; ++x) {
        const std::uint32_t a = 3 * z + x, b = a + 1, c = a + 3, d = a + 4;
        indices.insert(indices.end(), {a, c, b, b, c, d});
      }
  }
};

TEST(ShadingNormalDeviation, OneNormalBentByAKnownAngle) {
  const Grid grid;
  const VertexTriangles adjacency = buildVertexTriangles(grid.positions.size(), grid.indices);
  std::vector<Vec3f> normals(grid.positions.size(), Vec3f(0, 1, 0));
  const double bent = 30.0 * std::numbers::pi / 180.0;
  normals[4] = Vec3f(static_cast<float>(std::sin(bent)), static_cast<float>(std::cos(bent)), 0);  // the centre vertex, 30 degrees toward +x
  normals[0] = Vec3f(0, 2, 0);  // not unit: only the direction counts
  const std::vector<float> deviation = shadingNormalDeviation(grid.positions, grid.indices, adjacency, normals);
  ASSERT_EQ(deviation.size(), 9u);
  for (std::size_t v = 0; v < 9; ++v) EXPECT_NEAR(deviation[v], v == 4 ? 30.0 : 0.0, 1e-4) << v;
  const AngleSummary s = summarizeAngles(deviation);
  EXPECT_EQ(s.count, 9u);
  EXPECT_NEAR(s.max, 30.0, 1e-4);
  EXPECT_NEAR(s.median, 0.0, 1e-6);
  // Over a region: the centre vertex and one corner.
  std::vector<std::uint8_t> centreAndCorner(9, 0);
  centreAndCorner[4] = centreAndCorner[8] = 1;
  EXPECT_NEAR(summarizeAngles(maskedValues(deviation, centreAndCorner)).max, 30.0, 1e-4);
  // A normal pointing away is 180 degrees off; a zero normal is left out.
  normals[4] = Vec3f(0, -1, 0);
  normals[2] = Vec3f(0, 0, 0);
  const std::vector<float> flipped = shadingNormalDeviation(grid.positions, grid.indices, adjacency, normals);
  EXPECT_NEAR(flipped[4], 180.0, 1e-3);
  EXPECT_TRUE(std::isnan(flipped[2]));
  EXPECT_EQ(summarizeAngles(flipped).count, 8u);
}

TEST(ShadingNormalDeviation, UnusedVertexAndBadInput) {
  Grid grid;
  grid.positions.push_back(Vec3f(9, 9, 9));  // no triangle uses it
  const VertexTriangles adjacency = buildVertexTriangles(grid.positions.size(), grid.indices);
  const std::vector<Vec3f> normals(grid.positions.size(), Vec3f(0, 1, 0));
  EXPECT_TRUE(std::isnan(shadingNormalDeviation(grid.positions, grid.indices, adjacency, normals).back()));
  const std::vector<Vec3f> tooFew(3, Vec3f(0, 1, 0));
  EXPECT_THROW(shadingNormalDeviation(grid.positions, grid.indices, adjacency, tooFew), std::invalid_argument);
  const VertexTriangles other = buildVertexTriangles(3, std::vector<std::uint32_t>{0, 1, 2});
  EXPECT_THROW(shadingNormalDeviation(grid.positions, grid.indices, other, normals), std::invalid_argument);
  std::vector<std::uint32_t> partial = grid.indices;
  partial.pop_back();
  EXPECT_THROW(shadingNormalDeviation(grid.positions, partial, adjacency, normals), std::invalid_argument);
}

TEST(RegionSelfIntersection, TwoCrossingTrianglesInOneRegion) {
  Soup soup;
  soup.addCrossingPair({0, 0, 0});   // triangles 0 and 1
  soup.addCrossingPair({10, 0, 0});  // triangles 2 and 3, far away
  EXPECT_EQ(selfIntersectingPairs(soup.positions, soup.indices, 0.5), 2u);
  const std::vector<std::uint8_t> firstOfFirst = {1, 0, 0, 0}, bothOfFirst = {1, 1, 0, 0}, none = {0, 0, 0, 0}, oneEach = {0, 1, 1, 0};
  EXPECT_EQ(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.5, firstOfFirst), 1u);
  EXPECT_EQ(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.5, bothOfFirst), 1u);  // the pair once
  EXPECT_EQ(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.5, none), 0u);
  EXPECT_EQ(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.5, oneEach), 2u);
  EXPECT_EQ(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.5, {}), 2u);
}

TEST(RegionSelfIntersection, SameCountAsTheWholeMeshWithTheMask) {
  // Two spheres overlapping: every pair that crosses is on the circle where they meet.
  TriangleMesh a = makeSphere(1.0f, 24), b = makeSphere(1.0f, 24);
  Soup soup;
  soup.positions = a.positions;
  soup.indices = a.indices;
  const auto offset = static_cast<std::uint32_t>(soup.positions.size());
  for (const Vec3f& p : b.positions) soup.positions.push_back(p + Vec3f(1.2f, 0.1f, 0.05f));
  for (std::uint32_t i : b.indices) soup.indices.push_back(i + offset);
  const std::size_t triangles = soup.indices.size() / 3;
  const std::size_t total = selfIntersectingPairs(soup.positions, soup.indices, 0.2);
  ASSERT_GT(total, 20u);
  for (float cut : {0.4f, 0.6f, 0.8f}) {
    // The region: the triangles with a corner above the plane y = cut ... of the first sphere only.
    std::vector<std::uint8_t> mask(triangles, 0);
    for (std::size_t t = 0; t < a.indices.size() / 3; ++t)
      for (int c = 0; c < 3; ++c) mask[t] = mask[t] || soup.positions[soup.indices[3 * t + c]].y > cut;
    const std::size_t expected = selfIntersectingPairs(soup.positions, soup.indices, 0.2, mask);
    EXPECT_GT(expected, 0u) << cut;
    EXPECT_LT(expected, total) << cut;
    EXPECT_EQ(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.2, mask), expected) << cut;
    EXPECT_EQ(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.05, mask), expected) << cut;
  }
}

TEST(RegionSelfIntersection, BadInput) {
  Soup soup;
  soup.addCrossingPair({0, 0, 0});
  const std::vector<std::uint8_t> shortMask = {1};
  EXPECT_THROW(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.5, shortMask), std::invalid_argument);
  std::vector<std::uint32_t> outOfRange = soup.indices;
  outOfRange[4] = 99;
  const std::vector<std::uint8_t> mask = {1, 0};
  EXPECT_THROW(regionSelfIntersectingPairs(soup.positions, outOfRange, 0.5, mask), std::invalid_argument);
  EXPECT_THROW(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.0, mask), std::invalid_argument);
  // A non-finite vertex outside the region is still an error, as for selfIntersectingPairs.
  soup.positions[4].x = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(regionSelfIntersectingPairs(soup.positions, soup.indices, 0.5, mask), std::invalid_argument);
}

TEST(RegionVolume, ScaledSphere) {
  const TriangleMesh sphere = makeSphere(0.05f, 48);
  const Vec3f centre(0.3f, 1.2f, -0.4f);
  std::vector<Vec3f> rest, scaled;
  for (const Vec3f& p : sphere.positions) {
    rest.push_back(p + centre);
    scaled.push_back(p * 1.1f + centre);
  }
  const double expected = 1.1 * 1.1 * 1.1 - 1.0;  // +33.1 %
  EXPECT_NEAR(signedVolume(scaled, sphere.indices) / signedVolume(rest, sphere.indices) - 1.0, expected, 1e-5);
  // The cones from the centre: the whole sphere, and its upper half alone (an open region).
  EXPECT_NEAR(jld::regionVolume(scaled, sphere.indices, {}, centre) / jld::regionVolume(rest, sphere.indices, {}, centre) - 1.0, expected, 1e-5);
  std::vector<std::uint8_t> upper(sphere.indices.size() / 3, 0);
  for (std::size_t t = 0; t < upper.size(); ++t) upper[t] = rest[sphere.indices[3 * t]].y > centre.y;
  const double restUpper = jld::regionVolume(rest, sphere.indices, upper, centre);
  EXPECT_GT(restUpper, 0.0);
  EXPECT_NEAR(jld::regionVolume(scaled, sphere.indices, upper, centre) / restUpper - 1.0, expected, 1e-5);
}

TEST(VerticesOfTriangles, MaskAndBadInput) {
  const Grid grid;
  std::vector<std::uint8_t> first(grid.indices.size() / 3, 0);
  first[0] = 1;
  const std::vector<std::uint8_t> vertices = verticesOfTriangles(grid.positions.size(), grid.indices, first);
  EXPECT_EQ(vertices, (std::vector<std::uint8_t>{1, 1, 0, 1, 0, 0, 0, 0, 0}));
  EXPECT_EQ(verticesOfTriangles(grid.positions.size(), grid.indices, {}), std::vector<std::uint8_t>(9, 1));
  EXPECT_THROW(verticesOfTriangles(grid.positions.size(), grid.indices, std::vector<std::uint8_t>{1}), std::invalid_argument);
  EXPECT_THROW(verticesOfTriangles(3, grid.indices, {}), std::invalid_argument);
  EXPECT_THROW(minimumAngles(grid.positions, std::vector<std::uint32_t>{0, 1}), std::invalid_argument);
  EXPECT_THROW(maskedValues(std::vector<float>(3, 0.0f), std::vector<std::uint8_t>{1}), std::invalid_argument);
}

}  // namespace
}  // namespace hf::mesh
