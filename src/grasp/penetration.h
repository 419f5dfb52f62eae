// Penetration measured both ways, with Embree: how deep each surface of a frame (a hand's skin, its
// nails, every object) lies inside every other closed surface, the depth being the true distance to
// the other surface.
//
// - A surface's vertices inside a solid (verticesInside): each vertex's depth is its distance to the
//   solid's surface (an Embree point query). This is how AUTO_* vertices are chosen; it cannot see
//   an object's edge or a thin blade pressed between two vertices.
// - A surface's facets inside a solid (surfaceInside): the deepest point of the whole surface (not
//   only its vertices) inside the solid, by branch and bound over each facet: a facet is split in
//   two across its longest edge, best part first, until no part of it can be more than
//   kDepthTolerance deeper than the deepest point found on the whole surface. A part's depth is
//   bounded by the depth at its centre plus its radius (depth is 1-Lipschitz) and by the farthest
//   corner's distance to the triangle nearest its centre (the distance to one triangle is convex,
//   so largest at a corner; this bound ends the search at once on a face lying parallel to the
//   other surface). A part that crosses none of the solid's triangles is wholly inside or outside,
//   and one inside test says which. So the depth of a blade cut into a finger, or of a box's edge in
//   the skin, is found to within kDepthTolerance, however thin the object and however coarse either
//   mesh. Two passes: a few parts per facet give a lower bound of the surface's depth, then only the
//   facets that may beat it are searched on.
//
// Inside is decided by ray parity: three rays in fixed directions, each counting its crossings of
// the solid's triangles (a crossing within kTouchTolerance of the previous one, at a shared edge or
// vertex, counts once), and the majority vote. A ray that slips through a small hole of a glTF mesh
// or grazes an edge is outvoted. Points within kTouchTolerance of the other surface are touching,
// not inside: a ball resting on a table, or a face lying flat on another, is not a penetration.
//
// Every query is parallel over vertices or facets, each result computed on its own and reduced in
// index order: the same result for any thread count.
//
// Includes within src/grasp run one way, from the bottom: attachment, intersection, grasp_quality
// and message_text include no other grasp header; penetration uses intersection; contact uses
// attachment and intersection; grasp_contacts (with grasp_quality) and contact_skin use
// penetration; reach and autograsp use contact (autograsp penetration too). No grasp file includes
// reach.h, autograsp.h, grasp_contacts.h or contact_skin.h.
#pragma once

#include "core/math.h"
#include "mesh/embree_device.h"

#include <Imath/ImathBox.h>
#include <embree3/rtcore.h>

#include <cstdint>
#include <limits>
#include <span>
#include <vector>

namespace hf::grasp {

// Metres. Closer than this to the other surface is touching, not inside (and two triangles meeting
// within it do not cross): about ten times the rounding of float positions a metre from the origin.
inline constexpr float kTouchTolerance = 1e-6f;
// Metres. surfaceInside's depth is within this of the true deepest point's (never above it).
inline constexpr float kDepthTolerance = 2e-5f;

// A triangle surface in the world (a hand's skin or nails, an object placed for a frame) with an
// Embree BVH on the caller's device, for closest-point and inside queries. Not copyable; queries are
// thread-safe, update() is not.
class SurfaceIndex {
 public:
  // `indices`: three per triangle, into `positions`. `deforming`: the surface will be update()d
  // every frame (its BVH is refitted rather than rebuilt). An empty surface answers "nothing near,
  // nothing inside". Throws mesh::EmbreeError if Embree refuses the geometry.
  SurfaceIndex(mesh::EmbreeDevice& device, std::vector<Vec3f> positions, std::vector<std::uint32_t> indices, bool deforming = false);
  ~SurfaceIndex();
  SurfaceIndex(const SurfaceIndex&) = delete;
  SurfaceIndex& operator=(const SurfaceIndex&) = delete;

  // New positions, as many as at construction (std::invalid_argument otherwise); refits the BVH.
  void update(std::span<const Vec3f> positions);

  std::span<const Vec3f> positions() const { return positions_; }
  std::span<const std::uint32_t> indices() const { return indices_; }
  std::size_t facetCount() const { return indices_.size() / 3; }
  const Imath::Box3f& bounds() const { return bounds_; }  // empty for an empty surface

  struct Closest {
    float distance = std::numeric_limits<float>::infinity();  // to the surface; infinity if empty
    std::uint32_t facet = 0;                                  // the nearest triangle (lowest on a tie)
    Vec3f point{0.0f};                                        // the nearest point on it
  };
  // The nearest point of the surface within `within` metres of p (infinity: anywhere); distance
  // infinity when there is none that near.
  Closest closest(const Vec3f& p, float within = std::numeric_limits<float>::infinity()) const;
  // Whether `p` is inside the closed surface (ray parity, majority of three rays). Meaningless
  // within kTouchTolerance of the surface.
  bool inside(const Vec3f& p) const;
  // The triangles whose bounding boxes overlap `box`, ascending.
  void overlapping(const Imath::Box3f& box, std::vector<std::uint32_t>& out) const;

 private:
  mesh::EmbreeDevice& device_;
  std::vector<Vec3f> positions_;
  std::vector<std::uint32_t> indices_;
  Imath::Box3f bounds_;
  RTCScene scene_ = nullptr;
  RTCGeometry geometry_ = nullptr;
};

// A vertex inside a solid.
struct VertexDepth {
  std::uint32_t vertex = 0;  // into the positions given
  float depth = 0;           // metres: its distance to the solid's surface (> kTouchTolerance)
  std::uint32_t facet = 0;   // the solid's triangle nearest to it
};

// The vertices of `positions` (all, or those listed in `subset`; indices past the end are ignored)
// inside `solid`, deeper than kTouchTolerance, in ascending vertex order.
std::vector<VertexDepth> verticesInside(const SurfaceIndex& solid, std::span<const Vec3f> positions, std::span<const std::uint32_t> subset = {});

// How far one surface reaches into a solid.
struct SurfaceDepth {
  std::uint32_t facets = 0;   // the surface's triangles with a part inside the solid: crossing its
                              // surface (by more than kTouchTolerance), or wholly inside
  float depth = 0;            // metres: the deepest point's distance to the solid's surface; 0 when
                              // no part is inside
  std::uint32_t facet = 0;    // the surface's triangle holding the deepest point
  Vec3f point{0.0f};          // the deepest point (world)
  std::uint32_t solidFacet = 0;  // the solid's triangle nearest to the deepest point
};

// The part of `surface` inside `solid` (see the header comment).
SurfaceDepth surfaceInside(const SurfaceIndex& surface, const SurfaceIndex& solid);

// Whether triangles (a0, a1, a2) and (b0, b1, b2) cross: each has points strictly on both sides of
// the other's plane (by more than `tolerance`) and their segments on the common line overlap by
// more than `tolerance`. Triangles that only touch (a shared vertex or edge, one lying flat on the
// other) do not cross.
bool trianglesCross(const Vec3f (&a)[3], const Vec3f (&b)[3], float tolerance = kTouchTolerance);

}  // namespace hf::grasp
