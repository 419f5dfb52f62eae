// Tests of the built-in primitives (SPHERE, BOX, PLANE) and of a model's bounds.
#include "mesh/primitives.h"
#include "mesh_test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace hf::mesh {
namespace {

using namespace testing;

// Sum of the signed tetrahedra against the origin: the enclosed volume, positive when every
// triangle winds counter-clockwise seen from outside.
double signedVolume(const TriangleMesh& mesh) {
  double volume = 0.0;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    const Vec3d a(mesh.positions[mesh.indices[3 * t]]), b(mesh.positions[mesh.indices[3 * t + 1]]),
        c(mesh.positions[mesh.indices[3 * t + 2]]);
    volume += (a ^ (b % c)) / 6.0;
  }
  return volume;
}

// Closed and consistently oriented: with vertices welded by position, every directed edge appears
// exactly once and its reverse exactly once (so every edge is shared by exactly two triangles).
void expectClosedAndOriented(const TriangleMesh& mesh) {
  std::map<std::tuple<float, float, float>, int> weld;
  std::vector<int> id(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3f& p = mesh.positions[i];
    id[i] = weld.emplace(std::make_tuple(p.x, p.y, p.z), int(weld.size())).first->second;
  }
  std::map<std::pair<int, int>, int> directed;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int from = id[mesh.indices[3 * t + k]], to = id[mesh.indices[3 * t + (k + 1) % 3]];
      ASSERT_NE(from, to) << "degenerate edge in triangle " << t;
      ++directed[{from, to}];
    }
  }
  for (const auto& [edge, count] : directed) {
    EXPECT_EQ(count, 1) << "edge " << edge.first << "->" << edge.second << " used " << count << " times";
    const auto reverse = directed.find({edge.second, edge.first});
    EXPECT_TRUE(reverse != directed.end() && reverse->second == 1)
        << "edge " << edge.first << "->" << edge.second << " has no single opposite: the mesh is open or misoriented";
  }
}


TEST(Primitives, SphereIsClosedOutwardAndRound) {
  for (int segments : {3, 4, 7, 16, 64}) {
    SCOPED_TRACE("segments " + std::to_string(segments));
    const float radius = 0.7f;
    const TriangleMesh sphere = makeSphere(radius, segments);
    expectWellFormed(sphere);
    const int stacks = std::max(2, segments / 2);
    EXPECT_EQ(sphere.positions.size(), std::size_t(2 + segments * (stacks - 1)));
    EXPECT_EQ(sphere.triangleCount(), std::size_t(2 * segments * (stacks - 1)));
    EXPECT_EQ(sphere.name, "sphere");
    expectClosedAndOriented(sphere);
    for (std::size_t i = 0; i < sphere.positions.size(); ++i) {
      EXPECT_NEAR(sphere.positions[i].length(), radius, 1e-5f);
      expectNear(sphere.normals[i], sphere.positions[i] / radius);
    }
    for (std::size_t t = 0; t < sphere.triangleCount(); ++t) {
      const Vec3f n = triangleNormal(sphere, t);
      EXPECT_GT(n.length(), 1e-6f) << "degenerate triangle " << t;
      EXPECT_GT(n ^ sphere.positions[sphere.indices[3 * t]], 0.0f) << "triangle " << t << " faces inwards";
    }
    EXPECT_GT(signedVolume(sphere), 0.0);
  }
  const TriangleMesh fine = makeSphere(2.0f);  // the default 64 segments
  EXPECT_EQ(fine.positions.size(), 2u + 64u * 31u);
  const double analytic = 4.0 / 3.0 * std::numbers::pi * 8.0;
  EXPECT_NEAR(signedVolume(fine) / analytic, 1.0, 0.01);  // inscribed polyhedron: slightly smaller
  EXPECT_LT(signedVolume(fine), analytic);
  const Imath::Box3f box = bounds(fine);
  expectNear(box.min, Vec3f(-2, -2, -2), 2e-2f);
  expectNear(box.max, Vec3f(2, 2, 2), 2e-2f);
  EXPECT_FLOAT_EQ(box.max.y, 2.0f);  // the poles are exact
}

TEST(Primitives, BoxIsClosedWithFlatOutwardFaces) {
  const Vec3f size(1.0f, 2.0f, 3.0f);
  const TriangleMesh box = makeBox(size);
  expectWellFormed(box);
  EXPECT_EQ(box.positions.size(), 24u);
  EXPECT_EQ(box.triangleCount(), 12u);
  EXPECT_EQ(box.name, "box");
  expectClosedAndOriented(box);
  EXPECT_NEAR(signedVolume(box), 6.0, 1e-5);
  std::set<std::tuple<float, float, float>> faceNormals;
  for (std::size_t t = 0; t < box.triangleCount(); ++t) {
    const Vec3f geometric = triangleNormal(box, t).normalized();
    for (int k = 0; k < 3; ++k) expectNear(box.normals[box.indices[3 * t + k]], geometric);
    // Flat and outward: the face's plane is at half the size along its normal.
    const Vec3f& corner = box.positions[box.indices[3 * t]];
    EXPECT_NEAR(corner ^ geometric, std::abs(geometric ^ (size * 0.5f)), 1e-6f);
    faceNormals.emplace(geometric.x, geometric.y, geometric.z);
  }
  EXPECT_EQ(faceNormals.size(), 6u);
  const Imath::Box3f b = bounds(box);
  expectNear(b.min, -size * 0.5f);
  expectNear(b.max, size * 0.5f);
}

TEST(Primitives, PlaneFacesUp) {
  const TriangleMesh plane = makePlane(4.0f);
  expectWellFormed(plane);
  EXPECT_EQ(plane.positions.size(), 4u);
  EXPECT_EQ(plane.triangleCount(), 2u);
  for (std::size_t t = 0; t < 2; ++t) expectNear(triangleNormal(plane, t).normalized(), Vec3f(0, 1, 0));
  for (const Vec3f& n : plane.normals) expectNear(n, Vec3f(0, 1, 0));
  for (const Vec3f& p : plane.positions) EXPECT_EQ(p.y, 0.0f);
  const Imath::Box3f b = bounds(plane);
  expectNear(b.min, Vec3f(-2, 0, -2));
  expectNear(b.max, Vec3f(2, 0, 2));
  double area = 0;
  for (std::size_t t = 0; t < 2; ++t) area += triangleNormal(plane, t).length() / 2.0;
  EXPECT_NEAR(area, 16.0, 1e-5);
}

TEST(Primitives, BadSizesAreRejected) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (float bad : {0.0f, -0.0f, -1.0f, nan, inf, -inf}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(makeSphere(bad), AssetError);
    EXPECT_THROW(makePlane(bad), AssetError);
    EXPECT_THROW(makeBox(Vec3f(bad, 1, 1)), AssetError);
    EXPECT_THROW(makeBox(Vec3f(1, bad, 1)), AssetError);
    EXPECT_THROW(makeBox(Vec3f(1, 1, bad)), AssetError);
  }
  EXPECT_THROW(makeSphere(1.0f, 2), AssetError);
  EXPECT_THROW(makeSphere(1.0f, -64), AssetError);
  EXPECT_THROW(makeSphere(1.0f, 1 << 20), AssetError);
  try {
    makeSphere(-2.5f);
    FAIL();
  } catch (const AssetError& e) {
    EXPECT_CONTAINS(e.what(), "SPHERE radius");
    EXPECT_CONTAINS(e.what(), "-2.5");
  }
}

TEST(Primitives, BoundsOfAModel) {
  Model model;
  EXPECT_TRUE(bounds(model).isEmpty());
  model.meshes.push_back(TriangleMesh{});
  EXPECT_TRUE(bounds(model).isEmpty());
  model.meshes.push_back(makeBox(Vec3f(2, 2, 2)));
  model.meshes.push_back(makePlane(10.0f));
  const Imath::Box3f b = bounds(model);
  expectNear(b.min, Vec3f(-5, -1, -5));
  expectNear(b.max, Vec3f(5, 1, 5));
}


}  // namespace
}  // namespace hf::mesh
