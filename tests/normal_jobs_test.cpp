// The per-frame normal jobs of mesh/mesh_analysis.h (VertexNormalsJob, NormalTransferJob), whose
// loops are blocked and vectorised for speed (bench/deform_bench): bit for bit what the plain
// per-vertex loops below give, at any thread count, fallbacks and degenerate frames included.
#include "mesh/mesh_analysis.h"
#include "mesh/primitives.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <limits>
#include <vector>

using namespace hf;

namespace {

// The plain two-pass normals: area-weighted face normals, summed per vertex in adjacency order,
// normalised, with the documented fallback.
std::vector<Vec3f> referenceNormals(const std::vector<Vec3f>& p, const std::vector<std::uint32_t>& indices, const mesh::VertexTriangles& adjacency,
                                    std::vector<Vec3f> normals) {
  std::vector<Vec3f> faces(indices.size() / 3);
  for (std::size_t t = 0; t < faces.size(); ++t) {
    const Vec3f& p0 = p[indices[3 * t]];
    faces[t] = (p[indices[3 * t + 1]] - p0) % (p[indices[3 * t + 2]] - p0);
  }
  for (std::size_t v = 0; v < p.size(); ++v) {
    Vec3f sum(0.0f);
    for (std::uint32_t k = adjacency.offsets[v]; k < adjacency.offsets[v + 1]; ++k) sum += faces[adjacency.triangles[k]];
    const float length2 = sum ^ sum;
    if (std::isfinite(length2) && length2 > 1e-36f) {
      normals[v] = sum / std::sqrt(length2);
      continue;
    }
    const Vec3f previous = normals[v];
    const bool finite = std::isfinite(previous.x) && std::isfinite(previous.y) && std::isfinite(previous.z);
    if (!(finite && std::abs(previous.length() - 1.0f) <= 0.01f)) normals[v] = Vec3f(0.0f, 1.0f, 0.0f);
  }
  return normals;
}

// The plain per-vertex transfer.
std::vector<Vec3f> referenceTransfer(const std::vector<Vec3f>& rest, const std::vector<Vec3f>& posed, const std::vector<std::uint32_t>& neighbour,
                                     const std::vector<Vec3f>& restComputed, const std::vector<Vec3f>& restAuthored, std::vector<Vec3f> normals) {
  for (std::size_t v = 0; v < normals.size(); ++v) {
    const Vec3f a = restComputed[v], d = normals[v], n = restAuthored[v];
    const std::uint32_t u = neighbour[v];
    Vec3f tr = rest[u] - rest[v], td = posed[u] - posed[v];
    tr -= a * (tr ^ a);
    td -= d * (td ^ d);
    const float lr = tr.length(), ld = td.length();
    if (!(lr > 1e-9f) || !(ld > 1e-9f) || !std::isfinite(lr) || !std::isfinite(ld)) continue;
    tr /= lr;
    td /= ld;
    const Vec3f br = a % tr, bd = d % td;
    const Vec3f turned = td * (n ^ tr) + d * (n ^ a) + bd * (n ^ br);
    const float length = turned.length();
    if (length > 1e-6f && std::isfinite(length)) normals[v] = turned / length;
  }
  return normals;
}

// A sphere, twisted and squashed (no two faces alike), with an isolated vertex, a vertex only
// degenerate triangles touch (its previous normal kept, or +Y), and one at infinity.
struct Twisted {
  mesh::TriangleMesh rest = mesh::makeSphere(0.05f, 48);
  std::vector<Vec3f> posed;
  Twisted() {
    const std::size_t n = rest.positions.size();
    rest.positions.push_back(Vec3f(1, 1, 1));  // isolated
    rest.normals.push_back(Vec3f(std::nanf(""), 0, 0));
    rest.positions.push_back(Vec3f(2, 0, 0));  // degenerate triangles only (all corners at one point)
    rest.normals.push_back(Vec3f(0, 0, 1));
    const auto lone = static_cast<std::uint32_t>(n + 1);
    rest.indices.insert(rest.indices.end(), {lone, lone, lone, lone, lone, lone});
    for (const Vec3f& p : rest.positions) {
      const float angle = 40.0f * p.y;
      posed.emplace_back(p.x * std::cos(angle) - p.z * std::sin(angle), 0.7f * p.y + p.x * p.x * 3.0f, p.x * std::sin(angle) + p.z * std::cos(angle));
    }
    posed[3] = Vec3f(std::numeric_limits<float>::infinity(), 0, 0);
  }
};

}  // namespace

TEST(NormalJobs, VertexNormalsAreBitwiseThePlainLoopsAtAnyThreadCount) {
  const Twisted mesh;
  for (const bool welded : {false, true}) {
    const mesh::VertexTriangles adjacency = welded ? mesh::buildVertexTriangles(mesh.rest.positions, mesh.rest.indices, mesh.rest.normals)
                                                   : mesh::buildVertexTriangles(mesh.posed.size(), mesh.rest.indices);
    const std::vector<Vec3f> expected = referenceNormals(mesh.posed, mesh.rest.indices, adjacency, mesh.rest.normals);
    for (int threads : {1, 2, 3}) {
      tbb::task_arena arena(threads);
      std::vector<Vec3f> normals = mesh.rest.normals, faces(mesh.rest.triangleCount());
      arena.execute([&] { EXPECT_TRUE((mesh::VertexNormalsJob{mesh.posed, mesh.rest.indices, &adjacency, faces, normals}.Run())); });
      ASSERT_EQ(normals.size(), expected.size());
      for (std::size_t v = 0; v < normals.size(); ++v) {
        // Bitwise: NaN-free either way, so == compares the bits that matter.
        ASSERT_EQ(normals[v], expected[v]) << "vertex " << v << ", " << threads << " threads, welded " << welded;
      }
    }
  }
}

TEST(NormalJobs, NormalTransferIsBitwiseThePlainLoopAtAnyThreadCount) {
  Twisted mesh;
  mesh.posed[3] = mesh.rest.positions[3] * 2.0f;  // finite here: the transfer's input normals are the job's
  const mesh::VertexTriangles adjacency = mesh::buildVertexTriangles(mesh.posed.size(), mesh.rest.indices);
  std::vector<Vec3f> faces(mesh.rest.triangleCount()), restComputed(mesh.rest.normals.size(), Vec3f(0, 1, 0)), posedComputed = restComputed;
  ASSERT_TRUE((mesh::VertexNormalsJob{mesh.rest.positions, mesh.rest.indices, &adjacency, faces, restComputed}.Run()));
  ASSERT_TRUE((mesh::VertexNormalsJob{mesh.posed, mesh.rest.indices, &adjacency, faces, posedComputed}.Run()));
  std::vector<std::uint32_t> neighbour = mesh::normalTransferNeighbours(mesh.rest.positions, mesh.rest.indices);
  // The authored normals: the sphere's own, turned a little (so that the transfer has work to do).
  std::vector<Vec3f> authored = mesh.rest.normals;
  for (Vec3f& n : authored) n = std::isfinite(n.x) ? (n + Vec3f(0.1f, 0, 0)).normalized() : Vec3f(0, 0, 1);
  // A frame along the normal: a vertex whose neighbour is itself keeps its recomputed normal.
  neighbour[5] = 5;
  const std::vector<Vec3f> expected = referenceTransfer(mesh.rest.positions, mesh.posed, neighbour, restComputed, authored, posedComputed);
  std::size_t turned = 0;
  for (std::size_t v = 0; v < expected.size(); ++v) turned += !(expected[v] == posedComputed[v]);
  ASSERT_GT(turned, expected.size() / 2);
  EXPECT_EQ(expected[5], posedComputed[5]);
  for (int threads : {1, 2, 3}) {
    tbb::task_arena arena(threads);
    std::vector<Vec3f> normals = posedComputed;
    const std::vector<Vec3f> coordinates = mesh::normalTransferCoordinates(mesh.rest.positions, neighbour, restComputed, authored);
    arena.execute([&] { EXPECT_TRUE((mesh::NormalTransferJob{mesh.posed, neighbour, coordinates, normals}.Run())); });
    for (std::size_t v = 0; v < normals.size(); ++v) ASSERT_EQ(normals[v], expected[v]) << "vertex " << v << ", " << threads << " threads";
  }
}

TEST(NormalJobs, ValidateRefusesIndicesAndTrianglesOutOfRange) {
  const Twisted mesh;
  const mesh::VertexTriangles adjacency = mesh::buildVertexTriangles(mesh.posed.size(), mesh.rest.indices);
  std::vector<Vec3f> normals = mesh.rest.normals, faces(mesh.rest.triangleCount());
  EXPECT_TRUE((mesh::VertexNormalsJob{mesh.posed, mesh.rest.indices, &adjacency, faces, normals}.Validate()));
  std::vector<std::uint32_t> badIndex = mesh.rest.indices;
  badIndex[badIndex.size() / 2] = static_cast<std::uint32_t>(mesh.posed.size());
  EXPECT_FALSE((mesh::VertexNormalsJob{mesh.posed, badIndex, &adjacency, faces, normals}.Validate()));
  mesh::VertexTriangles badTriangle = adjacency, decreasing = adjacency;
  badTriangle.triangles[7] = static_cast<std::uint32_t>(faces.size());
  EXPECT_FALSE((mesh::VertexNormalsJob{mesh.posed, mesh.rest.indices, &badTriangle, faces, normals}.Validate()));
  std::swap(decreasing.offsets[10], decreasing.offsets[11]);
  ASSERT_NE(decreasing.offsets[10], decreasing.offsets[11]);
  EXPECT_FALSE((mesh::VertexNormalsJob{mesh.posed, mesh.rest.indices, &decreasing, faces, normals}.Validate()));
  // No triangles, yet an adjacency that lists some: refused (Run would read past the empty scratch).
  mesh::VertexTriangles phantom;
  phantom.offsets.assign(mesh.posed.size() + 1, 1);
  phantom.offsets[0] = 0;
  phantom.triangles = {0};
  std::vector<Vec3f> noFaces;
  EXPECT_FALSE((mesh::VertexNormalsJob{mesh.posed, {}, &phantom, noFaces, normals}.Validate()));
  std::vector<std::uint32_t> neighbour = mesh::normalTransferNeighbours(mesh.rest.positions, mesh.rest.indices);
  EXPECT_TRUE((mesh::NormalTransferJob{mesh.posed, neighbour, normals, faces}.Validate()) == false);
  std::vector<Vec3f> out = normals;
  EXPECT_TRUE((mesh::NormalTransferJob{mesh.posed, neighbour, normals, out}.Validate()));
  neighbour[3] = static_cast<std::uint32_t>(neighbour.size());
  EXPECT_FALSE((mesh::NormalTransferJob{mesh.posed, neighbour, normals, out}.Validate()));
}
