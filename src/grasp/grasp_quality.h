// Force-closure quality of a grasp: the epsilon metric of Ferrari and Canny (1992, "Planning
// optimal grasps"), computed as GraspIt! computes it (its L1 grasp wrench space).
//
// - Each contact is a point contact with Coulomb friction (coefficient `friction`, 0.5 unless
//   given). Its friction cone is linearised by `coneEdges` edges (GraspIt's point contact uses 8),
//   evenly spaced about the normal from a fixed tangent (below). Each edge is a force with a unit
//   component along the push into the object and `friction` across it, as GraspIt's edges are
//   (so its length is sqrt(1 + friction^2)): a unit normal force and the largest friction it allows.
//   Without friction a contact has one edge, the unit push.
// - Each edge force f at contact point p gives a 6-D wrench (f, (p - centre) x f / lengthScale).
//   The length scale makes torque commensurate with force; GraspIt divides by the object's
//   largest distance from its centre of mass to a vertex (objectReference below gives both).
// - The grasp wrench space is the convex hull of the union of every contact's edge wrenches (the
//   L1 variant: the contacts' normal forces sum to at most 1). Qhull builds it in 6-D (options Qx,
//   exact pre-merges; not GraspIt's C-0.0001 centrum merging, which moves epsilon by up to about
//   1e-4 with the float rounding of the input).
// - Force closure: the origin lies strictly inside the hull, i.e. every facet's plane has the
//   origin on its inner side by more than kClosureTolerance. Epsilon is the distance from the
//   origin to the nearest facet's plane (the radius of the largest ball about the origin inside
//   the hull: the smallest disturbing wrench, of unit norm, that the grasp resists with unit
//   contact forces in total). When the origin is outside, epsilon is negative: minus how far the
//   origin lies past the facet plane it is farthest outside of. When no hull can be built (fewer
//   than 7 wrenches, or all of them in a lower-dimensional flat: two antipodal contacts, coplanar
//   frictionless ones) the grasp is not force closure, epsilon is 0, and `reason` says why.
//
// Deterministic: the same contacts in the same order give the same bits. Qhull's messages never
// reach stderr (they are kept for `reason`).
#pragma once

#include "core/math.h"

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace hf::grasp {

// GraspIt's friction coefficient for the metric, and its point contact's number of cone edges.
inline constexpr double kDefaultFriction = 0.5;
inline constexpr int kDefaultConeEdges = 8;
// A facet plane closer to the origin than this (in wrench units, newtons for a unit force) does
// not count as enclosing it: the origin on the hull's boundary is not force closure.
inline constexpr double kClosureTolerance = 1e-9;

// One contact on the object, in any frame (the world's; the same frame as the reference centre).
struct GraspContact {
  Vec3d point{0.0};   // where the hand presses on the object's surface (metres)
  Vec3d normal{0.0};  // the object's outward surface normal there, unit (the hand pushes along
                      // -normal, into the object); refused when not finite or of zero length
                      // (lengths within 1e-6 of 1 are renormalised; other lengths are refused too)
};

struct GraspQualityOptions {
  double friction = kDefaultFriction;  // Coulomb coefficient, >= 0 (0: frictionless contacts)
  int coneEdges = kDefaultConeEdges;   // edges of each linearised friction cone, 3 .. 64
};

// Where torques are taken and how they are scaled.
struct WrenchReference {
  Vec3d centre{0.0};       // metres: the object's centre of mass (torques about it)
  double lengthScale = 1;  // metres, > 0: torques are divided by it (GraspIt: the object's maximum
                           // radius about its centre of mass)
};

struct GraspQuality {
  bool forceClosure = false;
  double epsilon = 0;    // see the header comment: > 0 exactly when forceClosure
  int wrenches = 0;      // edge wrenches the hull was built from (contacts x cone edges)
  int facets = 0;        // the hull's facets (0 when none was built)
  // The unit outward normal of the facet that sets epsilon (force x y z, torque / lengthScale x y z):
  // with force closure, the direction in which the grasp resists least; without, a direction no
  // contact force can push along (the disturbance along its opposite slips the grasp). Zero when
  // no hull was built.
  std::array<double, 6> weakestDirection{0, 0, 0, 0, 0, 0};
  std::string reason;    // why it is not force closure; empty when it is
};

// The epsilon metric of `contacts` (see the header comment). Bad input (a non-finite point or
// normal, a normal of zero or wrong length, a friction < 0 or not finite, coneEdges out of range,
// a lengthScale <= 0 or not finite) gives forceClosure false, epsilon 0 and the reason, never an
// exception.
GraspQuality graspQuality(std::span<const GraspContact> contacts, const WrenchReference& reference, const GraspQualityOptions& options = {});

// The 6-D edge wrenches graspQuality builds its hull from, per contact `coneEdges` of them (one
// without friction), in contact order: force x y z, then torque / lengthScale. For tests and for
// reading the metric; the input must be valid (graspQuality checks it).
std::vector<std::array<double, 6>> edgeWrenches(std::span<const GraspContact> contacts, const WrenchReference& reference,
                                                const GraspQualityOptions& options = {});

// A closed triangle mesh's reference for the metric: its centre of mass as a solid of uniform
// density (the divergence theorem over its triangles; the area-weighted centre of its triangles
// when its enclosed volume is near zero: an open or flat mesh), and its largest distance from
// that centre to a vertex. `indices`: three per triangle. An empty mesh gives centre 0 and
// lengthScale 1.
WrenchReference objectReference(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices);

}  // namespace hf::grasp
