// mesh::remeshIsotropic (src/mesh/remesh.h): isotropic remeshing onto an implicit surface.
// A sphere and a torus, from coarse, sliver-ridden inputs: well-shaped triangles, vertices on the
// surface, normals the field's, closed and manifold, the same result for any thread count; and
// bad input refused.
#include "mesh/isosurface_tetra.h"
#include "mesh/mesh_analysis.h"
#include "mesh/primitives.h"
#include "mesh/remesh.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>
#include <vector>

namespace {

using hf::Vec3d;
using hf::Vec3f;
using hf::mesh::RemeshOptions;
using hf::mesh::TriangleMesh;

constexpr double kDegrees = 180.0 / 3.14159265358979323846;

double sphereField(const Vec3d& p) { return p.length() - 1.0; }

// A torus around Y: major radius 1, minor 0.3.
double torusField(const Vec3d& p) {
  const double ring = std::sqrt(p.x * p.x + p.z * p.z) - 1.0;
  return std::sqrt(ring * ring + p.y * p.y) - 0.3;
}

Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }

double minAngleDegrees(const TriangleMesh& mesh, std::size_t t) {
  const Vec3d p[3] = {toDouble(mesh.positions[mesh.indices[3 * t]]), toDouble(mesh.positions[mesh.indices[3 * t + 1]]),
                      toDouble(mesh.positions[mesh.indices[3 * t + 2]])};
  double smallest = 180.0;
  for (int c = 0; c < 3; ++c) {
    const Vec3d u = p[(c + 1) % 3] - p[c], v = p[(c + 2) % 3] - p[c];
    smallest = std::min(smallest, std::acos(std::clamp((u ^ v) / (u.length() * v.length()), -1.0, 1.0)) * kDegrees);
  }
  return smallest;
}

double shareAtLeast20(const TriangleMesh& mesh) {
  std::size_t good = 0;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) good += minAngleDegrees(mesh, t) >= 20.0 ? 1 : 0;
  return static_cast<double>(good) / static_cast<double>(mesh.triangleCount());
}

bool closedAndOriented(const TriangleMesh& mesh) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t)
    for (int c = 0; c < 3; ++c) ++directed[{mesh.indices[3 * t + c], mesh.indices[3 * t + (c + 1) % 3]}];
  for (const auto& [edge, count] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (count != 1 || reverse == directed.end() || reverse->second != 1) return false;
  }
  return true;
}

// Marching tetrahedra of `field` on a uniform grid of `step` over [-extent, extent]^3: slivers.
TriangleMesh polygonized(const hf::mesh::ScalarField& field, double extent, double step) {
  hf::mesh::IsoGrid grid;
  for (double c = -extent; c <= extent + 1e-9; c += step) {
    grid.x.push_back(c);
    grid.y.push_back(c);
    grid.z.push_back(c);
  }
  return hf::mesh::polygonizeTetrahedra(grid, field);
}

void expectGoodRemesh(const TriangleMesh& mesh, const hf::mesh::ScalarField& field, const hf::mesh::RemeshStats& stats, double edge) {
  ASSERT_GT(mesh.triangleCount(), 100u);
  EXPECT_TRUE(closedAndOriented(mesh));
  EXPECT_GE(shareAtLeast20(mesh), 0.99);
  EXPECT_EQ(stats.unprojected, 0u);
  EXPECT_LT(stats.maxAbsField, 1e-6);
  EXPECT_GT(hf::mesh::signedVolume(mesh), 0.0);
  EXPECT_EQ(hf::mesh::selfIntersectingPairs(mesh.positions, mesh.indices, 4 * edge), 0u);
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  double worstNormal = 0;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const Vec3d p = toDouble(mesh.positions[v]);
    EXPECT_LT(std::abs(field(p)), 1e-6);
    const double h = 1e-6;
    const Vec3d g(field(p + Vec3d(h, 0, 0)) - field(p - Vec3d(h, 0, 0)), field(p + Vec3d(0, h, 0)) - field(p - Vec3d(0, h, 0)),
                  field(p + Vec3d(0, 0, h)) - field(p - Vec3d(0, 0, h)));
    worstNormal = std::max(worstNormal, std::acos(std::clamp((g.normalized() ^ toDouble(mesh.normals[v])), -1.0, 1.0)) * kDegrees);
  }
  EXPECT_LT(worstNormal, 0.1);
}

}  // namespace

// A UV sphere's poles (valence 24) and thin bands, remeshed to edges of 0.1.
TEST(Remesh, UvSphereBecomesIsotropicOnTheSphere) {
  const TriangleMesh input = hf::mesh::makeSphere(1.0f, 24);
  ASSERT_LT(shareAtLeast20(input), 0.95);
  RemeshOptions options;
  options.edgeLength = 0.1;
  hf::mesh::RemeshStats stats;
  const TriangleMesh mesh = hf::mesh::remeshIsotropic(input, sphereField, options, &stats);
  expectGoodRemesh(mesh, sphereField, stats, 0.1);
  // About the area of a sphere over that of an equilateral triangle of edge 0.1.
  const double expected = 4 * 3.14159265358979 / (std::sqrt(3.0) / 4 * 0.01);
  EXPECT_GT(static_cast<double>(mesh.triangleCount()), 0.6 * expected);
  EXPECT_LT(static_cast<double>(mesh.triangleCount()), 1.6 * expected);
}

// Marching tetrahedra slivers on a torus (genus 1: the topology is kept), curvature-adapted.
TEST(Remesh, MarchingTetrahedraTorusIsRemeshedCurvatureAdapted) {
  const TriangleMesh input = polygonized(torusField, 1.5, 0.05);
  ASSERT_LT(shareAtLeast20(input), 0.8);
  RemeshOptions options;
  options.edgeLength = 0.04;
  options.maxEdgeLength = 0.12;
  options.chordError = 0.001;
  hf::mesh::RemeshStats stats;
  const TriangleMesh mesh = hf::mesh::remeshIsotropic(input, torusField, options, &stats);
  expectGoodRemesh(mesh, torusField, stats, 0.04);
  // Euler characteristic 0: V - E + F = V - F / 2.
  EXPECT_EQ(static_cast<long>(mesh.positions.size()) * 2, static_cast<long>(mesh.triangleCount()));
  // The outer equator (curvature 1 / 1.3 along it, 1 / 0.3 across) gets no longer edges than the
  // inner one... both are bounded by the minor radius; the uniform bound is what is checked here.
  double longest = 0;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t)
    for (int c = 0; c < 3; ++c)
      longest = std::max(longest, static_cast<double>((mesh.positions[mesh.indices[3 * t + c]] - mesh.positions[mesh.indices[3 * t + (c + 1) % 3]]).length()));
  EXPECT_LT(longest, 4.0 / 3.0 * 0.12 * 1.2);
}

// The same input, field and options give bitwise the same mesh with one thread or several.
TEST(Remesh, IsTheSameForAnyThreadCount) {
  const TriangleMesh input = polygonized(torusField, 1.5, 0.07);
  RemeshOptions options;
  options.edgeLength = 0.05;
  TriangleMesh one, many;
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = hf::mesh::remeshIsotropic(input, torusField, options);
  }
  many = hf::mesh::remeshIsotropic(input, torusField, options);
  EXPECT_EQ(one.indices, many.indices);
  EXPECT_EQ(one.positions, many.positions);
  EXPECT_EQ(one.normals, many.normals);
}

TEST(Remesh, RefusesBadInput) {
  const TriangleMesh sphere = hf::mesh::makeSphere(1.0f, 12);
  RemeshOptions options;
  options.edgeLength = 0.2;
  EXPECT_NO_THROW(hf::mesh::remeshIsotropic(sphere, sphereField, options));
  // An open mesh: one triangle removed.
  TriangleMesh open = sphere;
  open.indices.resize(open.indices.size() - 3);
  EXPECT_THROW(hf::mesh::remeshIsotropic(open, sphereField, options), std::invalid_argument);
  // A flipped triangle: an edge used twice in one direction.
  TriangleMesh flipped = sphere;
  std::swap(flipped.indices[1], flipped.indices[2]);
  EXPECT_THROW(hf::mesh::remeshIsotropic(flipped, sphereField, options), std::invalid_argument);
  // Two spheres sharing one vertex: two fans around it.
  TriangleMesh pinched = sphere;
  const auto offset = static_cast<std::uint32_t>(sphere.positions.size());
  for (const Vec3f& p : sphere.positions) pinched.positions.push_back(p + Vec3f(0, 2, 0));
  for (std::uint32_t i : sphere.indices) pinched.indices.push_back(i == 1 ? 0 : i + offset);  // its vertex 1 (the south pole) glued to 0
  EXPECT_THROW(hf::mesh::remeshIsotropic(pinched, sphereField, options), std::invalid_argument);
  TriangleMesh outOfRange = sphere;
  outOfRange.indices[0] = 100000;
  EXPECT_THROW(hf::mesh::remeshIsotropic(outOfRange, sphereField, options), std::invalid_argument);
  TriangleMesh notFinite = sphere;
  notFinite.positions[3].x = std::nanf("");
  EXPECT_THROW(hf::mesh::remeshIsotropic(notFinite, sphereField, options), std::invalid_argument);
  EXPECT_THROW(hf::mesh::remeshIsotropic(TriangleMesh{}, sphereField, options), std::invalid_argument);
  EXPECT_THROW(hf::mesh::remeshIsotropic(sphere, hf::mesh::ScalarField{}, options), std::invalid_argument);
  RemeshOptions bad = options;
  bad.edgeLength = 0;
  EXPECT_THROW(hf::mesh::remeshIsotropic(sphere, sphereField, bad), std::invalid_argument);
  bad = options;
  bad.maxEdgeLength = 0.1;  // below edgeLength
  EXPECT_THROW(hf::mesh::remeshIsotropic(sphere, sphereField, bad), std::invalid_argument);
  bad = options;
  bad.edgeLength = std::nan("");
  EXPECT_THROW(hf::mesh::remeshIsotropic(sphere, sphereField, bad), std::invalid_argument);
}
