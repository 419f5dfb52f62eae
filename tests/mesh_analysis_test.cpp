// Tests of mesh/mesh_analysis.h: signed volume, self-intersecting pairs (with mask and grid sizes), and
// the vertex-normals job (outward normals, thread-count independence, validation, degenerate input).
#include "mesh/mesh_analysis.h"
#include "mesh/primitives.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

namespace hf::mesh {
namespace {

constexpr double kPiD = 3.14159265358979323846;

TriangleMesh flipped(TriangleMesh mesh) {
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3) std::swap(mesh.indices[t + 1], mesh.indices[t + 2]);
  return mesh;
}

TriangleMesh translated(TriangleMesh mesh, const Vec3f& offset) {
  for (Vec3f& p : mesh.positions) p += offset;
  return mesh;
}

// A mesh of loose triangles, three new vertices each.
struct Soup {
  std::vector<Vec3f> positions;
  std::vector<std::uint32_t> indices;
  void add(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
    const auto base = static_cast<std::uint32_t>(positions.size());
    positions.insert(positions.end(), {a, b, c});
    indices.insert(indices.end(), {base, base + 1, base + 2});
  }
};

// A triangle in z = 0, and one in x = 0.1 whose vertical edge pierces it at (0.1, -0.45, 0).
const Vec3f kA0(-1.0f, -1.0f, 0.0f), kA1(1.0f, -1.0f, 0.0f), kA2(0.0f, 1.0f, 0.0f);
const Vec3f kB0(0.1f, -0.45f, -1.0f), kB1(0.1f, -0.45f, 1.0f), kB2(0.1f, 0.55f, 0.1f);

Soup crossingPair() {
  Soup soup;
  soup.add(kA0, kA1, kA2);
  soup.add(kB0, kB1, kB2);
  return soup;
}

// Two closed spheres that overlap: every intersecting pair has one triangle of each.
struct TwoSpheres {
  std::vector<Vec3f> positions;
  std::vector<std::uint32_t> indices;
  std::size_t firstTriangles = 0;  // triangles [0, firstTriangles) belong to the first sphere
};
TwoSpheres twoSpheres() {
  const TriangleMesh a = makeSphere(0.5f, 16);
  const TriangleMesh b = translated(makeSphere(0.4f, 12), Vec3f(0.55f, 0.13f, 0.07f));
  TwoSpheres out;
  out.positions = a.positions;
  out.positions.insert(out.positions.end(), b.positions.begin(), b.positions.end());
  out.indices = a.indices;
  for (std::uint32_t i : b.indices) out.indices.push_back(i + static_cast<std::uint32_t>(a.positions.size()));
  out.firstTriangles = a.triangleCount();
  return out;
}

// ---- Volume ----------------------------------------------------------------------------------------------

TEST(MeshAnalysis, VolumeOfUnitCubeIsOneAndFlipsSign) {
  const TriangleMesh cube = makeBox(Vec3f(1.0f));
  EXPECT_NEAR(signedVolume(cube), 1.0, 1e-9);
  EXPECT_NEAR(signedVolume(cube.positions, cube.indices), 1.0, 1e-9);
  EXPECT_NEAR(signedVolume(flipped(cube)), -1.0, 1e-9);
  EXPECT_NEAR(signedVolume(makeBox(Vec3f(1.0f, 2.0f, 3.0f))), 6.0, 1e-9);
  // Closed: the origin does not matter.
  EXPECT_NEAR(signedVolume(translated(cube, Vec3f(10.0f, -5.0f, 3.0f))), 1.0, 1e-6);
  EXPECT_EQ(signedVolume(std::span<const Vec3f>{}, std::span<const std::uint32_t>{}), 0.0);
}

TEST(MeshAnalysis, VolumeOfSphereIsCloseToFourThirdsPiRCubed) {
  const double r = 0.5, exact = 4.0 / 3.0 * kPiD * r * r * r;
  const double volume = signedVolume(makeSphere(float(r), 64));
  EXPECT_LT(volume, exact);  // the polyhedron is inscribed
  EXPECT_NEAR(volume, exact, 0.005 * exact);
  // Finer tessellation is closer.
  EXPECT_GT(signedVolume(makeSphere(float(r), 128)), volume);
  EXPECT_LT(signedVolume(flipped(makeSphere(float(r), 64))), 0.0);
}

TEST(MeshAnalysis, VolumeRejectsBadIndices) {
  const TriangleMesh cube = makeBox(Vec3f(1.0f));
  std::vector<std::uint32_t> bad = cube.indices;
  bad.back() = static_cast<std::uint32_t>(cube.positions.size());
  EXPECT_THROW(signedVolume(cube.positions, bad), std::invalid_argument);
  bad = cube.indices;
  bad.pop_back();
  EXPECT_THROW(signedVolume(cube.positions, bad), std::invalid_argument);
}

// ---- Self-intersection -------------------------------------------------------------------------------------

TEST(MeshAnalysis, CrossingTrianglesCountOne) {
  const Soup soup = crossingPair();
  EXPECT_EQ(selfIntersectingPairs(soup.positions, soup.indices, 0.5), 1u);
  EXPECT_EQ(selfIntersectingPairs(soup.positions, soup.indices, 10.0), 1u);
  // Several crossing edges, or many shared cells, still one pair.
  EXPECT_EQ(selfIntersectingPairs(soup.positions, soup.indices, 0.01), 1u);
}

TEST(MeshAnalysis, PairListNamesTheCrossingTrianglesOnceInOrder) {
  // Triangles 0 and 2 cross (a crossing pair with a far triangle between them); 1 crosses nothing.
  const Soup pair = crossingPair();
  Soup soup;
  soup.add(pair.positions[0], pair.positions[1], pair.positions[2]);
  soup.add(Vec3f(10, 10, 10), Vec3f(11, 10, 10), Vec3f(10, 11, 10));
  soup.add(pair.positions[3], pair.positions[4], pair.positions[5]);
  for (double cell : {0.01, 0.5, 10.0}) {
    const std::vector<TrianglePair> pairs = selfIntersectingPairList(soup.positions, soup.indices, cell);
    ASSERT_EQ(pairs.size(), 1u) << cell;
    EXPECT_EQ(pairs[0].first, 0u);
    EXPECT_EQ(pairs[0].second, 2u);
  }
  // The mask keeps the pairs with a masked triangle, like the count.
  EXPECT_EQ(selfIntersectingPairList(soup.positions, soup.indices, 0.5, std::vector<std::uint8_t>{0, 1, 0}).size(), 0u);
  EXPECT_EQ(selfIntersectingPairList(soup.positions, soup.indices, 0.5, std::vector<std::uint8_t>{0, 0, 1}).size(), 1u);
  EXPECT_THROW(selfIntersectingPairList(soup.positions, soup.indices, 0.0), std::invalid_argument);
  EXPECT_THROW(selfIntersectingPairList(soup.positions, soup.indices, 0.5, std::vector<std::uint8_t>{1}), std::invalid_argument);
}

TEST(MeshAnalysis, PairListIsSortedAndMatchesTheCount) {
  // A sphere pushed through itself: many crossings, listed sorted, each once, as many as counted.
  TriangleMesh sphere = makeSphere(1.0f, 24);
  for (Vec3f& p : sphere.positions)
    if (p.x > 0.3f) p.x = 0.3f - (p.x - 0.3f) * 2.0f;
  const std::vector<TrianglePair> pairs = selfIntersectingPairList(sphere.positions, sphere.indices, 0.2);
  ASSERT_GT(pairs.size(), 10u);
  EXPECT_EQ(pairs.size(), selfIntersectingPairs(sphere.positions, sphere.indices, 0.2));
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_LT(pairs[i].first, pairs[i].second);
    if (i > 0) {
      EXPECT_TRUE(pairs[i - 1].first < pairs[i].first || (pairs[i - 1].first == pairs[i].first && pairs[i - 1].second < pairs[i].second));
    }
  }
}

TEST(MeshAnalysis, SharedVertexIndicesAreNeverCounted) {
  // A fan around a vertex: neighbours touch only along shared vertices and edges.
  const TriangleMesh sphere = makeSphere(1.0f, 32);
  EXPECT_EQ(selfIntersectingPairs(sphere.positions, sphere.indices, 0.2), 0u);
  const TriangleMesh cube = makeBox(Vec3f(1.0f));  // corners shared by position only: touching is not crossing
  EXPECT_EQ(selfIntersectingPairs(cube.positions, cube.indices, 0.3), 0u);

  // Two triangles sharing vertex index 0 whose other edge pierces the first: excluded by definition...
  std::vector<Vec3f> positions = {kA0, kA1, kA2, kB0, kB1};
  std::vector<std::uint32_t> indices = {0, 1, 2, 0, 3, 4};
  EXPECT_EQ(selfIntersectingPairs(positions, indices, 0.5), 0u);
  // ... but the same geometry with a separate vertex at the same position counts.
  positions.push_back(kA0);
  indices = {0, 1, 2, 5, 3, 4};
  EXPECT_EQ(selfIntersectingPairs(positions, indices, 0.5), 1u);
}

TEST(MeshAnalysis, DisjointAndTouchingTrianglesCountZero) {
  Soup far;
  far.add(kA0, kA1, kA2);
  far.add(kA0 + Vec3f(5.0f), kA1 + Vec3f(5.0f), kA2 + Vec3f(5.0f));
  EXPECT_EQ(selfIntersectingPairs(far.positions, far.indices, 0.5), 0u);
  Soup parallel;  // overlapping boxes, parallel planes
  parallel.add(kA0, kA1, kA2);
  parallel.add(kA0 + Vec3f(0, 0, 0.01f), kA1 + Vec3f(0, 0, 0.01f), kA2 + Vec3f(0, 0, 0.01f));
  EXPECT_EQ(selfIntersectingPairs(parallel.positions, parallel.indices, 0.5), 0u);
  Soup coplanar;  // overlapping in the same plane: not a proper crossing
  coplanar.add(kA0, kA1, kA2);
  coplanar.add(kA0 + Vec3f(0.1f, 0.1f, 0), kA1 + Vec3f(0.1f, 0.1f, 0), kA2 + Vec3f(0.1f, 0.1f, 0));
  EXPECT_EQ(selfIntersectingPairs(coplanar.positions, coplanar.indices, 0.5), 0u);
  Soup touching;  // a vertex exactly on the other triangle
  touching.add(kA0, kA1, kA2);
  touching.add(Vec3f(0.0f, 0.0f, 0.0f), Vec3f(0.0f, 0.0f, 1.0f), Vec3f(0.5f, 0.0f, 1.0f));
  EXPECT_EQ(selfIntersectingPairs(touching.positions, touching.indices, 0.5), 0u);
  const Soup single = [] {
    Soup s;
    s.add(kA0, kA1, kA2);
    return s;
  }();
  EXPECT_EQ(selfIntersectingPairs(single.positions, single.indices, 0.5), 0u);
  EXPECT_EQ(selfIntersectingPairs({}, {}, 0.5), 0u);
}

TEST(MeshAnalysis, MaskCountsOnlyPairsWithAMarkedTriangle) {
  Soup soup = crossingPair();
  soup.add(kA0 + Vec3f(5.0f), kA1 + Vec3f(5.0f), kA2 + Vec3f(5.0f));  // a third, far away
  const std::vector<std::uint8_t> none = {0, 0, 0}, first = {1, 0, 0}, second = {0, 7, 0}, third = {0, 0, 1};
  EXPECT_EQ(selfIntersectingPairs(soup.positions, soup.indices, 0.5, none), 0u);
  EXPECT_EQ(selfIntersectingPairs(soup.positions, soup.indices, 0.5, first), 1u);
  EXPECT_EQ(selfIntersectingPairs(soup.positions, soup.indices, 0.5, second), 1u);
  EXPECT_EQ(selfIntersectingPairs(soup.positions, soup.indices, 0.5, third), 0u);
  const std::vector<std::uint8_t> wrongSize = {1, 1};
  EXPECT_THROW(selfIntersectingPairs(soup.positions, soup.indices, 0.5, wrongSize), std::invalid_argument);
}

TEST(MeshAnalysis, OverlappingSpheresSameCountForAnyCellSizeMaskAndThreads) {
  const TwoSpheres spheres = twoSpheres();
  // One big cell is the brute-force reference: every pair tested.
  const std::size_t reference = selfIntersectingPairs(spheres.positions, spheres.indices, 100.0);
  EXPECT_GT(reference, 20u);
  for (double cell : {1.0, 0.2, 0.05, 0.01, 1e-6})  // 1e-6: enlarged internally, same answer
    EXPECT_EQ(selfIntersectingPairs(spheres.positions, spheres.indices, cell), reference) << cell;
  // Every crossing pair has one triangle of each sphere.
  std::vector<std::uint8_t> mask(spheres.indices.size() / 3, 0);
  EXPECT_EQ(selfIntersectingPairs(spheres.positions, spheres.indices, 0.1, mask), 0u);
  std::fill(mask.begin(), mask.begin() + std::ptrdiff_t(spheres.firstTriangles), std::uint8_t(1));
  EXPECT_EQ(selfIntersectingPairs(spheres.positions, spheres.indices, 0.1, mask), reference);
  // A mask of a part of the first sphere counts the pairs involving that part only.
  std::vector<std::uint8_t> half(mask.size(), 0);
  std::fill(half.begin(), half.begin() + std::ptrdiff_t(spheres.firstTriangles / 2), std::uint8_t(1));
  const std::size_t partial = selfIntersectingPairs(spheres.positions, spheres.indices, 0.1, half);
  EXPECT_LE(partial, reference);
  std::vector<std::uint8_t> otherHalf(mask.size(), 0);
  std::fill(otherHalf.begin() + std::ptrdiff_t(spheres.firstTriangles / 2),
            otherHalf.begin() + std::ptrdiff_t(spheres.firstTriangles), std::uint8_t(1));
  EXPECT_EQ(partial + selfIntersectingPairs(spheres.positions, spheres.indices, 0.1, otherHalf), reference);

  std::size_t oneThread = 0, manyThreads = 0;
  tbb::task_arena(1).execute([&] { oneThread = selfIntersectingPairs(spheres.positions, spheres.indices, 0.05); });
  tbb::task_arena(8).execute([&] { manyThreads = selfIntersectingPairs(spheres.positions, spheres.indices, 0.05); });
  EXPECT_EQ(oneThread, reference);
  EXPECT_EQ(manyThreads, reference);
}

TEST(MeshAnalysis, SelfIntersectionRejectsBadArguments) {
  const Soup soup = crossingPair();
  for (double cell : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()})
    EXPECT_THROW(selfIntersectingPairs(soup.positions, soup.indices, cell), std::invalid_argument) << cell;
  std::vector<std::uint32_t> bad = soup.indices;
  bad[4] = 6;
  EXPECT_THROW(selfIntersectingPairs(soup.positions, bad, 0.5), std::invalid_argument);
  bad = soup.indices;
  bad.pop_back();
  EXPECT_THROW(selfIntersectingPairs(soup.positions, bad, 0.5), std::invalid_argument);
  std::vector<Vec3f> nan = soup.positions;
  nan[4].y = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(selfIntersectingPairs(nan, soup.indices, 0.5), std::invalid_argument);
}

// ---- Vertex normals ----------------------------------------------------------------------------------------

// The job's arrays for a mesh, owned here.
struct NormalsFixture {
  std::vector<Vec3f> positions;
  std::vector<std::uint32_t> indices;
  VertexTriangles adjacency;
  std::vector<Vec3f> scratch, normals;
  explicit NormalsFixture(const TriangleMesh& mesh)
      : positions(mesh.positions),
        indices(mesh.indices),
        adjacency(buildVertexTriangles(positions.size(), indices)),
        scratch(indices.size() / 3),
        normals(positions.size(), Vec3f(0.0f)) {}
  VertexNormalsJob job() { return VertexNormalsJob{positions, indices, &adjacency, scratch, normals}; }
};

TEST(MeshAnalysis, AdjacencyListsEachVertexsTrianglesInOrder) {
  const std::vector<std::uint32_t> indices = {0, 1, 2, 2, 1, 3, 3, 1, 3};
  const VertexTriangles adjacency = buildVertexTriangles(5, indices);
  EXPECT_EQ(adjacency.offsets, (std::vector<std::uint32_t>{0, 1, 4, 6, 9, 9}));
  EXPECT_EQ(adjacency.triangles, (std::vector<std::uint32_t>{0, 0, 1, 2, 0, 1, 1, 2, 2}));
  EXPECT_THROW(buildVertexTriangles(3, indices), std::invalid_argument);
  EXPECT_THROW(buildVertexTriangles(5, std::vector<std::uint32_t>{0, 1}), std::invalid_argument);
  EXPECT_EQ(buildVertexTriangles(0, {}).offsets, std::vector<std::uint32_t>{0});
}

TEST(MeshAnalysis, RecomputedSphereNormalsPointOutward) {
  const TriangleMesh sphere = makeSphere(0.7f, 48);
  NormalsFixture fixture(sphere);
  ASSERT_TRUE(fixture.job().Validate());
  ASSERT_TRUE(fixture.job().Run());
  for (std::size_t v = 0; v < sphere.positions.size(); ++v) {
    const Vec3f& n = fixture.normals[v];
    EXPECT_NEAR(n.length(), 1.0f, 1e-5f) << v;
    EXPECT_GT(n ^ sphere.positions[v].normalized(), 0.99f) << v;
    EXPECT_GT(n ^ sphere.normals[v], 0.99f) << v;
  }
  // Deformed: a sphere scaled along X still has normals pointing away from the centre.
  for (Vec3f& p : fixture.positions) p.x *= 2.0f;
  ASSERT_TRUE(fixture.job().Run());
  for (std::size_t v = 0; v < fixture.positions.size(); ++v) EXPECT_GT(fixture.normals[v] ^ fixture.positions[v], 0.0f) << v;
  // The cube's flat faces: each corner vertex gets its face normal.
  NormalsFixture cube(makeBox(Vec3f(1.0f)));
  ASSERT_TRUE(cube.job().Run());
  const TriangleMesh box = makeBox(Vec3f(1.0f));
  for (std::size_t v = 0; v < box.positions.size(); ++v) EXPECT_GT(cube.normals[v] ^ box.normals[v], 0.9999f) << v;
}

TEST(MeshAnalysis, NormalsAreTheSameForOneAndManyThreads) {
  TriangleMesh mesh = makeSphere(1.0f, 256);
  for (Vec3f& p : mesh.positions) p += Vec3f(0.1f * std::sin(7.0f * p.y), 0.05f * std::cos(5.0f * p.x), 0.0f);
  NormalsFixture one(mesh), many(mesh);
  bool ranOne = false, ranMany = false;
  tbb::task_arena(1).execute([&] { ranOne = one.job().Run(); });
  tbb::task_arena(8).execute([&] { ranMany = many.job().Run(); });
  ASSERT_TRUE(ranOne);
  ASSERT_TRUE(ranMany);
  std::size_t different = 0;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const Vec3f &a = one.normals[v], &b = many.normals[v];
    if (a.x != b.x || a.y != b.y || a.z != b.z) ++different;
  }
  EXPECT_EQ(different, 0u);
}

TEST(MeshAnalysis, NormalsJobValidatesAndWritesNothingWhenInvalid) {
  NormalsFixture f(makeSphere(1.0f, 8));
  const Vec3f marker(3.0f, 4.0f, 5.0f);
  std::fill(f.normals.begin(), f.normals.end(), marker);
  auto untouched = [&] { return std::all_of(f.normals.begin(), f.normals.end(), [&](const Vec3f& n) { return n == marker; }); };
  ASSERT_TRUE(f.job().Validate());

  VertexNormalsJob job = f.job();
  job.adjacency = nullptr;
  EXPECT_FALSE(job.Validate());
  EXPECT_FALSE(job.Run());
  job = f.job();
  job.faceScratch = job.faceScratch.first(job.faceScratch.size() - 1);
  EXPECT_FALSE(job.Run());
  job = f.job();
  job.normals = job.normals.first(job.normals.size() - 1);
  EXPECT_FALSE(job.Run());
  job = f.job();
  job.positions = job.positions.first(job.positions.size() - 1);  // adjacency and normals no longer match
  EXPECT_FALSE(job.Run());
  job = f.job();
  job.indices = job.indices.first(job.indices.size() - 1);
  EXPECT_FALSE(job.Run());
  job = f.job();
  job.normals = std::span<Vec3f>(f.scratch.data(), f.normals.size());  // aliases the scratch
  EXPECT_FALSE(job.Validate());
  EXPECT_TRUE(untouched());

  // An index out of range, with the adjacency of the good indices.
  std::vector<std::uint32_t> badIndices = f.indices;
  badIndices[5] = static_cast<std::uint32_t>(f.positions.size());
  job = f.job();
  job.indices = badIndices;
  EXPECT_FALSE(job.Run());
  // (An adjacency built from other indices of the same size is not detected per frame: it gives
  // wrong normals, never an access out of range; see the header.)
  VertexTriangles broken = f.adjacency;
  broken.triangles[0] = static_cast<std::uint32_t>(f.indices.size());
  job = f.job();
  job.adjacency = &broken;
  EXPECT_FALSE(job.Run());
  EXPECT_TRUE(untouched());

  // Empty mesh: valid, nothing to do.
  const VertexTriangles empty = buildVertexTriangles(0, {});
  EXPECT_TRUE((VertexNormalsJob{{}, {}, &empty, {}, {}}).Run());
}

// Two quads folded 90 degrees along x = 0, the fold column split into two copies (a texture seam):
// vertices 0 1 (x = -1), 2 3 (x = 0, left copy), 4 5 (x = 0, right copy), 6 7 (z = 1 after the fold).
struct FoldedSeam {
  std::vector<Vec3f> positions = {Vec3f(-1, 0, 0), Vec3f(-1, 1, 0), Vec3f(0, 0, 0), Vec3f(0, 1, 0),
                                  Vec3f(0, 0, 0),  Vec3f(0, 1, 0),  Vec3f(0, 0, 1), Vec3f(0, 1, 1)};
  std::vector<std::uint32_t> indices = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6};
  // Left faces face +z, right faces +x.
  std::vector<Vec3f> recompute(const VertexTriangles& adjacency) const {
    std::vector<Vec3f> scratch(indices.size() / 3), normals(positions.size(), Vec3f(0.0f));
    EXPECT_TRUE((VertexNormalsJob{positions, indices, &adjacency, scratch, normals}.Run()));
    return normals;
  }
};

TEST(MeshAnalysis, SeamsAreWeldedAndHardEdgesKept) {
  const FoldedSeam fold;
  const Vec3f left(0, 0, 1), right(1, 0, 0), smooth = (left + right).normalized();
  // A welded copy's normal: its twin's too, and between the two faces' (area-weighted: vertex 2
  // has two left triangles and one right one).
  auto isWelded = [&](const std::vector<Vec3f>& n, std::uint32_t a, std::uint32_t b) {
    return (n[a] - n[b]).length() < 1e-6f && (n[a] ^ left) > 0.4f && (n[a] ^ right) > 0.4f;
  };
  // Unwelded: each copy sees only its own side's face.
  const std::vector<Vec3f> split = fold.recompute(buildVertexTriangles(fold.positions.size(), fold.indices));
  EXPECT_LT((split[2] - left).length(), 1e-6f);
  EXPECT_LT((split[4] - right).length(), 1e-6f);
  // The file's normals agree across the seam (a texture seam): welded, one smooth normal.
  std::vector<Vec3f> authored = {left, left, smooth, smooth, smooth, smooth, right, right};
  const VertexTriangles welded = buildVertexTriangles(fold.positions, fold.indices, authored);
  const std::vector<Vec3f> seam = fold.recompute(welded);
  EXPECT_TRUE(isWelded(seam, 2, 4));
  EXPECT_TRUE(isWelded(seam, 3, 5));
  EXPECT_LT((seam[2] - Vec3f(1, 0, 2).normalized()).length(), 1e-6f);
  EXPECT_LT((seam[0] - left).length(), 1e-6f);  // away from the seam: unchanged
  EXPECT_EQ(welded.offsets.back(), welded.triangles.size());
  for (std::size_t v = 0; v < fold.positions.size(); ++v)
    EXPECT_TRUE(std::is_sorted(welded.triangles.begin() + welded.offsets[v], welded.triangles.begin() + welded.offsets[v + 1])) << v;
  // The file's normals 90 degrees apart (a hard edge it means): kept apart.
  authored = {left, left, left, left, right, right, right, right};
  const std::vector<Vec3f> hard = fold.recompute(buildVertexTriangles(fold.positions, fold.indices, authored));
  EXPECT_LT((hard[2] - left).length(), 1e-6f);
  EXPECT_LT((hard[4] - right).length(), 1e-6f);
  // No normals: every copy is welded.
  EXPECT_TRUE(isWelded(fold.recompute(buildVertexTriangles(fold.positions, fold.indices, {})), 2, 4));
  // A box's corners are split with perpendicular normals: its faces stay flat.
  const TriangleMesh box = makeBox(Vec3f(1.0f));
  const VertexTriangles boxAdjacency = buildVertexTriangles(box.positions, box.indices, box.normals);
  std::vector<Vec3f> scratch(box.triangleCount()), normals(box.positions.size());
  ASSERT_TRUE((VertexNormalsJob{box.positions, box.indices, &boxAdjacency, scratch, normals}.Run()));
  for (std::size_t v = 0; v < box.positions.size(); ++v) EXPECT_GT(normals[v] ^ box.normals[v], 0.9999f) << v;
  // Bad input.
  EXPECT_THROW(buildVertexTriangles(fold.positions, fold.indices, std::vector<Vec3f>(3, left)), std::invalid_argument);
  EXPECT_THROW(buildVertexTriangles(std::span<const Vec3f>(fold.positions).first(5), fold.indices, {}), std::invalid_argument);
}

// Authored normals through a deformation: the sphere's exact normals on its coarse facets.
struct TransferFixture {
  TriangleMesh sphere = makeSphere(1.0f, 8);
  std::vector<std::uint32_t> neighbours = normalTransferNeighbours(sphere.positions, sphere.indices);
  VertexTriangles adjacency = buildVertexTriangles(sphere.positions, sphere.indices, sphere.normals);
  std::vector<Vec3f> restComputed = recomputed(sphere.positions);
  std::vector<Vec3f> coordinates = normalTransferCoordinates(sphere.positions, neighbours, restComputed, sphere.normals);
  std::vector<Vec3f> recomputed(const std::vector<Vec3f>& positions) const {
    std::vector<Vec3f> scratch(sphere.triangleCount()), normals(positions.size(), Vec3f(0, 1, 0));
    EXPECT_TRUE((VertexNormalsJob{positions, sphere.indices, &adjacency, scratch, normals}.Run()));
    return normals;
  }
  std::vector<Vec3f> transferred(const std::vector<Vec3f>& positions) const {
    std::vector<Vec3f> normals = recomputed(positions);
    EXPECT_TRUE((NormalTransferJob{positions, neighbours, coordinates, normals}.Run()));
    return normals;
  }
};

TEST(MeshAnalysis, NormalTransferIsTheAuthoredNormalAtRestAndTurnsWithARigidMotion) {
  const TransferFixture f;
  // The facets' recomputed normals are visibly not the authored ones...
  float facetted = 0;
  for (std::size_t v = 0; v < f.sphere.positions.size(); ++v) facetted = std::max(facetted, (f.restComputed[v] - f.sphere.normals[v]).length());
  EXPECT_GT(facetted, 0.05f);
  // ...the transferred ones are, at rest,
  const std::vector<Vec3f> rest = f.transferred(f.sphere.positions);
  for (std::size_t v = 0; v < rest.size(); ++v) EXPECT_LT((rest[v] - f.sphere.normals[v]).length(), 1e-5f) << v;
  // and turned with the mesh under a rotation and translation.
  Mat44f motion;
  motion.setEulerAngles(Vec3f(0.7f, -0.4f, 1.9f));
  motion[3][0] = 2, motion[3][1] = -1, motion[3][2] = 0.5f;
  std::vector<Vec3f> moved = f.sphere.positions;
  for (Vec3f& p : moved) p = p * motion;
  const std::vector<Vec3f> turned = f.transferred(moved);
  for (std::size_t v = 0; v < turned.size(); ++v) {
    Vec3f expected;
    motion.multDirMatrix(f.sphere.normals[v], expected);
    EXPECT_LT((turned[v] - expected).length(), 1e-5f) << v;
  }
  // Stretched along x, the normals still point away from the centre.
  std::vector<Vec3f> stretched = f.sphere.positions;
  for (Vec3f& p : stretched) p.x *= 1.5f;
  const std::vector<Vec3f> bulged = f.transferred(stretched);
  for (std::size_t v = 0; v < bulged.size(); ++v) {
    EXPECT_GT(bulged[v] ^ stretched[v], 0.0f) << v;
    EXPECT_NEAR(bulged[v].length(), 1.0f, 1e-5f) << v;
  }
  // Each neighbour is another vertex of one of the vertex's triangles.
  for (std::size_t v = 0; v < f.neighbours.size(); ++v) {
    bool shared = false;
    for (std::size_t t = 0; t + 2 < f.sphere.indices.size(); t += 3) {
      const std::uint32_t* tri = &f.sphere.indices[t];
      const bool hasV = tri[0] == v || tri[1] == v || tri[2] == v;
      const bool hasN = tri[0] == f.neighbours[v] || tri[1] == f.neighbours[v] || tri[2] == f.neighbours[v];
      shared = shared || (hasV && hasN && f.neighbours[v] != v);
    }
    EXPECT_TRUE(shared) << v;
  }
  EXPECT_EQ(normalTransferNeighbours(std::vector<Vec3f>(2, Vec3f(0.0f)), {}), (std::vector<std::uint32_t>{0, 1}));  // unused: itself
}

TEST(MeshAnalysis, NormalTransferValidatesAndWritesNothingWhenInvalid) {
  const TransferFixture f;
  std::vector<Vec3f> normals(f.sphere.positions.size(), Vec3f(3, 4, 5));
  const NormalTransferJob good{f.sphere.positions, f.neighbours, f.coordinates, normals};
  ASSERT_TRUE(good.Validate());
  NormalTransferJob job = good;
  job.positions = job.positions.first(job.positions.size() - 1);
  EXPECT_FALSE(job.Run());
  job = good;
  job.restCoordinates = {};
  EXPECT_FALSE(job.Run());
  std::vector<std::uint32_t> badNeighbours = f.neighbours;
  badNeighbours[3] = static_cast<std::uint32_t>(badNeighbours.size());
  job = good;
  job.neighbour = badNeighbours;
  EXPECT_FALSE(job.Run());
  std::vector<Vec3f> aliased = f.coordinates;
  job = good;
  job.restCoordinates = aliased;
  job.normals = aliased;  // the output is an input
  EXPECT_FALSE(job.Validate());
  for (const Vec3f& n : normals) EXPECT_EQ(n, Vec3f(3, 4, 5));
  EXPECT_TRUE((NormalTransferJob{{}, {}, {}, {}}).Run());  // empty: nothing to do
  EXPECT_THROW(normalTransferCoordinates(f.sphere.positions, badNeighbours, f.restComputed, f.sphere.normals), std::invalid_argument);
  EXPECT_THROW(normalTransferCoordinates(f.sphere.positions, f.neighbours, {}, f.sphere.normals), std::invalid_argument);
}

TEST(MeshAnalysis, DegenerateAndIsolatedVerticesGetAFallbackNeverNaN) {
  // Vertices 0-2: a zero-area triangle (collinear); 3-5: a point triangle; 6: isolated; 7-9: a good
  // triangle; 10: a non-finite position.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Vec3f> positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(2, 0, 0), Vec3f(1, 1, 1), Vec3f(1, 1, 1),
                                  Vec3f(1, 1, 1), Vec3f(5, 5, 5), Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0),
                                  Vec3f(nan, 0, 0)};
  std::vector<std::uint32_t> indices = {0, 1, 2, 3, 4, 5, 7, 8, 9, 10, 1, 0};
  const VertexTriangles adjacency = buildVertexTriangles(positions.size(), indices);
  std::vector<Vec3f> scratch(indices.size() / 3);
  std::vector<Vec3f> normals(positions.size(), Vec3f(nan));
  normals[3] = Vec3f(1, 0, 0);         // a valid previous normal is kept
  normals[6] = Vec3f(0, 0, -1);        // idem
  normals[4] = Vec3f(0, 0, 2);         // not unit: replaced
  const VertexNormalsJob job{positions, indices, &adjacency, scratch, normals};
  ASSERT_TRUE(job.Run());
  for (std::size_t v = 0; v < normals.size(); ++v) {
    EXPECT_TRUE(std::isfinite(normals[v].x) && std::isfinite(normals[v].y) && std::isfinite(normals[v].z)) << v;
    EXPECT_NEAR(normals[v].length(), 1.0f, 1e-5f) << v;
  }
  EXPECT_EQ(normals[2], Vec3f(0, 1, 0));  // only the degenerate triangle (and none else) around it
  EXPECT_EQ(normals[3], Vec3f(1, 0, 0));
  EXPECT_EQ(normals[4], Vec3f(0, 1, 0));
  EXPECT_EQ(normals[5], Vec3f(0, 1, 0));
  EXPECT_EQ(normals[6], Vec3f(0, 0, -1));
  EXPECT_EQ(normals[7], Vec3f(0, 0, 1));
  EXPECT_EQ(normals[9], Vec3f(0, 0, 1));
  EXPECT_EQ(normals[10], Vec3f(0, 1, 0));  // its triangle's normal is NaN
}

}  // namespace
}  // namespace hf::mesh
