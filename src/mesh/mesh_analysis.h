// Measurements and derived data of triangle meshes, for tests and for later stages that deform meshes:
// the enclosed volume, the count of self-intersecting triangle pairs, and vertex normals recomputed from
// deformed positions.
//
// Every function takes the raw arrays (positions, three indices per triangle) as spans, so callers can
// pass a TriangleMesh's vectors or their own deformed copies without building a TriangleMesh. Index
// arrays whose size is not a multiple of 3, or that name a vertex beyond `positions`, are rejected
// (std::invalid_argument, or `false` from the normals job, which never throws).
#pragma once

#include "mesh/mesh.h"

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace hf::mesh {

// ---- Volume ---------------------------------------------------------------------------------------------

// The signed volume enclosed by the triangles: the sum over triangles (a, b, c) of a . (b x c) / 6, the
// signed volumes of the tetrahedra they span with the origin, accumulated in double.
//   - Positive for a closed mesh whose triangles wind counter-clockwise seen from outside (outward
//     geometric normals, the convention of primitives.h and glTF); negative when the winding is flipped.
//   - For a closed mesh (every edge shared by two consistently oriented triangles) the result does not
//     depend on where the origin is; for an open mesh it does, and is only a number.
//   - Degenerate triangles contribute 0; an empty mesh has volume 0. Non-finite positions give a
//     non-finite result (no check: the caller sees it).
// Throws std::invalid_argument when indices.size() is not a multiple of 3 or an index is out of range.
double signedVolume(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices);
double signedVolume(const TriangleMesh& mesh);

// ---- Self-intersection ------------------------------------------------------------------------------------

// The number of unordered pairs of triangles that share no vertex index and intersect: an edge of one
// crosses the interior of the other, with the orientation tests evaluated in double from the float
// positions (the sign is exact for moderate coordinates such as a hand in metres; this is not an
// adaptive-precision predicate for adversarial input). Consequences of that definition, on purpose:
//   - Pairs that share a vertex index (neighbours in a fan or strip) are never counted, even if they
//     cross elsewhere: in a closed manifold they meet at that vertex by construction. Two triangles
//     that merely have a vertex at the same position but with different indices are tested normally.
//   - Only proper crossings count: touching (a vertex or an edge exactly on the other triangle) and
//     coplanar overlaps are not counted, so a mesh that is only tangent to itself reports 0.
//   - Each pair counts once, however many edges cross and however many grid cells the two share.
// `cellSize` is the edge of the uniform grid of cubic cells that buckets the triangles' bounding boxes
// (a good value: a few times the typical edge length). It is only an acceleration: the count does not
// depend on it. A cell size so small that the grid would need more than 2^21 cells along an axis, or far
// more cell entries than triangles, is silently enlarged (doubled until it fits) so memory stays bounded.
// `triangleMask`: empty to count every pair; otherwise one byte per triangle, and only pairs in which at
// least one triangle has a non-zero byte are counted (e.g. the intersections involving a finger's
// flexion crease).
// The work is spread over TBB's threads; the result is the same for any thread count.
// Throws std::invalid_argument when cellSize is not positive and finite, indices.size() is not a
// multiple of 3, an index is out of range, a referenced position is not finite, or a non-empty mask
// does not have one byte per triangle.
std::size_t selfIntersectingPairs(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                                  double cellSize, std::span<const std::uint8_t> triangleMask = {});

// Two triangles of a mesh, by their index (the triangle of indices[3 * i .. 3 * i + 2]); first < second.
struct TrianglePair {
  std::uint32_t first = 0, second = 0;
};
// The pairs selfIntersectingPairs counts (same definition, arguments and errors), each once, sorted by
// (first, second): to ask which parts of a mesh pass into which (`check --mesh` splits a region's
// pairs into folds within the region and contacts with the rest of the skin).
std::vector<TrianglePair> selfIntersectingPairList(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                                                   double cellSize, std::span<const std::uint8_t> triangleMask = {});

// ---- Vertex normals of a deformed mesh --------------------------------------------------------------------

// Vertex -> triangles adjacency in compressed sparse row form, built once per topology and reused for
// every deformed pose: the triangles around vertex v are triangles[offsets[v] .. offsets[v + 1]).
struct VertexTriangles {
  std::vector<std::uint32_t> offsets;    // vertexCount + 1 entries, non-decreasing, offsets[0] == 0,
                                         // offsets.back() == triangles.size()
  std::vector<std::uint32_t> triangles;  // triangle numbers (index / 3), ascending within each vertex;
                                         // a triangle appears once per corner, so twice for a vertex
                                         // it names twice (a degenerate triangle)
};

// The adjacency of `indices` over `vertexCount` vertices. Vertices no triangle uses get an empty range.
// Throws std::invalid_argument when indices.size() is not a multiple of 3, an index is >= vertexCount,
// or there are more corners than a 32-bit offset can count.
VertexTriangles buildVertexTriangles(std::size_t vertexCount, std::span<const std::uint32_t> indices);

// The same with seams welded: vertices at bitwise the same rest position whose rest normals are
// within `creaseDegrees` of each other (all of them when restNormals is empty) list each other's
// triangles too, so that their recomputed normals are one smooth normal. Exporters split a surface's
// vertices along texture seams without meaning a crease; a deformed mesh's recomputed normals must
// not show those seams as dark lines, while a hard edge the file means (normals further apart) stays.
// Each vertex's list is ascending (a triangle once per corner of the welded vertices). restNormals
// must be empty or one per position; throws std::invalid_argument as above or when it is not.
VertexTriangles buildVertexTriangles(std::span<const Vec3f> restPositions, std::span<const std::uint32_t> indices,
                                     std::span<const Vec3f> restNormals, float creaseDegrees = 30.0f);

// Recomputes smooth vertex normals from (deformed) positions, as a job over caller-owned arrays in the
// style of ozz-animation: fill the fields, then Run(). No allocation, so it can run every frame.
//   1. faceScratch[t] = (p1 - p0) x (p2 - p0), unnormalised, so that each face weighs by its area (in
//      parallel over triangles);
//   2. normals[v] = the normalised sum of faceScratch over v's adjacent triangles, in adjacency order
//      (in parallel over vertices, each vertex summed by one thread): the result is bitwise the same for
//      any thread count. Float throughout: it runs every frame.
// A vertex whose sum is zero or not finite (isolated, only degenerate triangles around it, or non-finite
// positions) keeps a fallback instead of NaN: its previous normals[v] if that is finite with a length
// within 1% of 1, else (0, 1, 0). The output never holds NaN or infinity.
struct VertexNormalsJob {
  std::span<const Vec3f> positions;       // in: one per vertex
  std::span<const std::uint32_t> indices;  // in: three per triangle, each < positions.size()
  const VertexTriangles* adjacency = nullptr;  // in: buildVertexTriangles(positions.size(), indices), or
                                               // its seam-welding form
  std::span<Vec3f> faceScratch;            // scratch: one per triangle, overwritten
  std::span<Vec3f> normals;                // in/out: one per vertex (the input is the fallback)

  // True when the job can run: indices.size() is a multiple of 3 and every index < positions.size();
  // faceScratch has one entry per triangle and normals one per vertex; adjacency is set, has
  // positions.size() + 1 non-decreasing offsets from 0 to triangles.size(), each listed triangle
  // exists (that it belongs to its vertex is buildVertexTriangles' guarantee, not checked per
  // frame); and
  // the output spans overlap neither each other nor the positions.
  bool Validate() const;
  // Validates, then computes the normals. Returns false, writing nothing, when Validate() fails.
  bool Run() const;
};

// Carries authored normals through a deformation that only moves vertices (JLD). Each vertex has a
// frame: its recomputed normal and, made perpendicular to it, the edge to one neighbour (`neighbour`).
// The authored rest normal, written in the rest frame, is rebuilt in the deformed frame: at rest it
// is the authored normal, under any rigid motion it turns with it exactly, and bent it follows the
// surface. A coarse or flat-subdivided mesh keeps the smooth shading its file meant instead of
// showing its facets, which the recomputed normals alone would. The rest frame does not depend on
// the pose: the authored normal's coordinates in it are computed once (normalTransferCoordinates),
// the job per frame builds the deformed frame only. Parallel over vertices, no allocation.
struct NormalTransferJob {
  std::span<const Vec3f> positions;           // in: the deformed positions, one per vertex
  std::span<const std::uint32_t> neighbour;   // in: normalTransferNeighbours(restPositions, indices)
  std::span<const Vec3f> restCoordinates;     // in: normalTransferCoordinates(...) of the rest mesh
  std::span<Vec3f> normals;                   // in: VertexNormalsJob on the deformed positions; out: transferred

  // True when every span has one entry per vertex, every neighbour is a vertex, and the output
  // overlaps no input.
  bool Validate() const;
  // Validates, then transfers; a vertex whose frame degenerates (its neighbour edge along its
  // normal, or at its position, at rest or deformed) keeps its recomputed normal. Returns false,
  // writing nothing, when invalid.
  bool Run() const;
};

// Per vertex, the authored rest normal's coordinates in its rest frame (along the neighbour edge made
// perpendicular to the recomputed normal, along that normal, along their cross product), for
// NormalTransferJob; NaN where the rest frame degenerates (the vertex keeps its recomputed normal).
// restComputed: VertexNormalsJob on the rest positions; restAuthored: the mesh's own normals (unit).
// Throws std::invalid_argument unless all have one entry per vertex and every neighbour is a vertex.
std::vector<Vec3f> normalTransferCoordinates(std::span<const Vec3f> restPositions, std::span<const std::uint32_t> neighbour,
                                             std::span<const Vec3f> restComputed, std::span<const Vec3f> restAuthored);

// Per vertex, the vertex of its triangles farthest from it in the rest pose (the best-conditioned
// tangent); itself for a vertex no triangle uses.
std::vector<std::uint32_t> normalTransferNeighbours(std::span<const Vec3f> restPositions, std::span<const std::uint32_t> indices);

}  // namespace hf::mesh
