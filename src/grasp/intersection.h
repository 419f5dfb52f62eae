// The geometry of the intersection process: a point's closest point on and distance to a triangle
// (for the contact solvers' lateral check and the Embree queries of grasp/penetration.h), and the
// brute-force side: which hand vertices lie inside an object, and how deep, and which facet a point
// is nearest (the solvers' off-facet warnings). Penetration itself, both ways and with Embree, is
// grasp/penetration.h; penetrations() below stays as the reference it is measured against (tests,
// bench/penetration_bench.cpp).
//
// Inside is decided by the generalised winding number (Jacobson et al. 2013: the sum of the solid
// angles of the object's triangles seen from the point, over 4 pi; 1 inside a closed outward-facing
// surface, 0 outside, 1/2 on it), which needs no ray and stays sensible for a surface with small
// holes. A point counts as inside above 1/2. Depth is the distance to the nearest triangle.
//
// Includes within src/grasp run one way, from the bottom: attachment, intersection, grasp_quality
// and message_text include no other grasp header; penetration uses intersection; contact uses
// attachment and intersection; grasp_contacts (with grasp_quality) and contact_skin use
// penetration; reach and autograsp use contact (autograsp penetration too). No grasp file includes
// reach.h, autograsp.h, grasp_contacts.h or contact_skin.h.
#pragma once

#include "core/math.h"
#include "mesh/mesh.h"

#include <Imath/ImathBox.h>

#include <cstdint>
#include <span>
#include <vector>

namespace hf::grasp {

// The point of triangle (a, b, c) nearest to p (Ericson's closest point by Voronoi regions: on its
// plane inside it, else on the nearest edge or corner).
Vec3f closestPointOnTriangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c);

// The true (unsigned) distance from p to the triangle abc: |p - closestPointOnTriangle|.
float pointTriangleDistance(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c);

// The distance between segments [a0, a1] and [b0, b1] (Ericson's closest points of two segments;
// a segment of zero length is its point).
double segmentDistance(const Vec3d& a0, const Vec3d& a1, const Vec3d& b0, const Vec3d& b1);

// An object's triangles in the world, with their bounds.
struct Solid {
  std::vector<Vec3f> positions;          // world space
  std::vector<std::uint32_t> indices;    // three per triangle
  Imath::Box3f bounds;
};

// Every mesh of `object` placed by `objectToWorld` (row vectors), as one solid.
Solid makeSolid(const mesh::Model& object, const Mat44f& objectToWorld);

// The generalised winding number of `p` with respect to the solid (about 1 inside, 0 outside).
double windingNumber(const Solid& solid, const Vec3f& p);

// The distance from `p` to the solid's surface (its nearest triangle); infinity for an empty solid.
float distanceToSurface(const Solid& solid, const Vec3f& p);

// The solid's triangle nearest to `p` (its facet number, as AUTO_* counts them: makeSolid keeps the
// meshes' order) and the distance to it; -1 and infinity for an empty solid.
long nearestFacet(const Solid& solid, const Vec3f& p, float* distance = nullptr);

struct Penetration {
  std::uint32_t vertex = 0;  // into the positions given
  float depth = 0;           // metres below the surface
};

// The vertices of `positions` (all of them, or those listed in `subset`) inside the solid, in
// ascending vertex order, each with its depth. Only vertices within the solid's bounds are tested;
// parallel over vertices, the same result for any thread count.
std::vector<Penetration> penetrations(const Solid& solid, std::span<const Vec3f> positions, std::span<const std::uint32_t> subset = {});

}  // namespace hf::grasp
