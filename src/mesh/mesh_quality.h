// Quality measurements of a triangle mesh, for `handfactory check --mesh` and the tests: triangle
// shape (minimum angles), how far the shading normals lean from the surface's own (geometric)
// normals, and self-intersecting pairs counted for one region of the mesh without bucketing the rest.
//
// Every function takes the raw arrays (positions, three indices per triangle) as spans, like
// mesh_analysis.h, and a triangle mask of one byte per triangle (empty: every triangle). Index
// arrays whose size is not a multiple of 3, an index beyond `positions`, or a non-empty mask or
// normal array of the wrong size are rejected with std::invalid_argument.
#pragma once

#include "mesh/mesh.h"
#include "mesh/mesh_analysis.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace hf::mesh {

// ---- Summaries ------------------------------------------------------------------------------------------

// Order statistics of a set of angles, in degrees. Percentiles are nearest-rank: the p-th of n
// sorted values is value number max(1, ceil(p / 100 * n)) (1-based): p1 of 100 values is the
// smallest, p99 of 100 the second largest, and the median of an even count the lower middle value.
// All 0 when count is 0.
struct AngleSummary {
  std::size_t count = 0;
  double min = 0, p1 = 0, median = 0, p95 = 0, p99 = 0, max = 0;
};
// The summary of `degrees` (any order; NaN values are skipped and not counted).
AngleSummary summarizeAngles(std::span<const float> degrees);

// ---- Triangle shape ----------------------------------------------------------------------------------

// The smallest interior angle of triangle abc in degrees, computed in double; 0 for a degenerate
// triangle (a zero-length edge or three collinear corners). An equilateral triangle gives 60.
double minimumAngleDegrees(const Vec3f& a, const Vec3f& b, const Vec3f& c);

// Per triangle, its minimumAngleDegrees.
std::vector<float> minimumAngles(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices);

// The shape of the masked triangles: how many there are, how many have a minimum angle below
// `thresholdDegrees` (the slivers; 20 degrees is the and the docs' threshold), and the
// summary of their minimum angles. `minAngles` is minimumAngles() of the mesh (computed once per
// pose, shared by every region).
struct TriangleQuality {
  std::size_t triangles = 0;  // masked triangles
  std::size_t slivers = 0;    // of them, with a minimum angle < thresholdDegrees
  double sliverShare = 0;     // slivers / triangles; 0 for no triangle
  AngleSummary minimumAngle;  // of the masked triangles' minimum angles (its p1, median, min)
};
TriangleQuality triangleQuality(std::span<const float> minAngles, std::span<const std::uint8_t> triangleMask,
                                double thresholdDegrees = 20.0);

// ---- Shading normals against the surface ---------------------------------------------------------------

// Per vertex, the angle in degrees between its shading normal normals[v] and its geometric normal:
// the normalised, area-weighted sum of the face normals of the triangles around it (what
// VertexNormalsJob computes, here in double), i.e. how far the normal a renderer shades with leans
// from the facets that are really there. NaN for a vertex with no triangle, whose geometric normal
// is zero (only degenerate triangles) or whose shading normal is zero or not finite: those are
// left out of summaries. `adjacency` is buildVertexTriangles(positions.size(), indices) (or its
// seam-welding form: the angle is then taken against the welded vertices' shared normal).
std::vector<float> shadingNormalDeviation(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                                          const VertexTriangles& adjacency, std::span<const Vec3f> normals);

// One byte per vertex: 1 for a vertex of a masked triangle (empty mask: every vertex some triangle
// uses), to summarise per-vertex values over a region.
std::vector<std::uint8_t> verticesOfTriangles(std::size_t vertexCount, std::span<const std::uint32_t> indices,
                                              std::span<const std::uint8_t> triangleMask);

// The values of the masked vertices (a vertex mask from verticesOfTriangles), for summarizeAngles.
std::vector<float> maskedValues(std::span<const float> perVertex, std::span<const std::uint8_t> vertexMask);

// ---- Self-intersection of a region ----------------------------------------------------------------------

// The same count as selfIntersectingPairs(positions, indices, cellSize, triangleMask): the
// intersecting pairs with at least one masked triangle. Only the masked triangles and those whose
// bounding box overlaps the masked triangles' common bounding box are handed to it (an
// intersecting partner must overlap its masked triangle, so no pair is lost, and the vertex indices
// are kept, so pairs that share a vertex are still skipped): a small region of a big mesh costs a
// fraction of the whole mesh's count. An empty mask counts every pair; a mask of zeros counts 0.
std::size_t regionSelfIntersectingPairs(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                                        double cellSize, std::span<const std::uint8_t> triangleMask);

}  // namespace hf::mesh
