// The distance process and the AUTO_* contact solvers (paper section 7, DESIGN 3.1).
//
// A hand vertex is written in an object facet's basis: origin the facet's centroid, y its unit normal
// (the side its counter-clockwise winding faces), x along its first edge, z = x cross y. Its y is the
// signed distance to the facet's plane (positive in front), x and z its lateral position. AUTO_WRIST,
// AUTO_F_1 and AUTO_F_2_3 search, by bisection, the flexion of one joint at one keyframe for which a
// hand vertex lies at a wanted signed distance (DIST, 0 by default) from a facet's plane, within EPS.
#pragma once

#include "anim/timeline.h"
#include "core/math.h"
#include "grasp/attachment.h"
#include "jld/jld.h"
#include "model/mesh.h"
#include "script/diagnostics.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace hf::grasp {

struct FacetFrame {
  Vec3f origin{0, 0, 0};  // the facet's centroid
  Vec3f x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};  // orthonormal, y the facet's normal
  Vec3f a{0, 0, 0}, b{0, 0, 0}, c{0, 0, 0};  // its corners (for the true distance)
};

// Facets are numbered 0.. over an object's meshes in order (model::Model::meshes, each mesh's
// triangles in index order): facetCount, and the facet's frame in the world (row vectors, p *
// objectToWorld). nullopt for a facet out of range or a degenerate (zero-area) one.
std::size_t facetCount(const model::Model& object);
std::optional<FacetFrame> facetFrame(const model::Model& object, std::size_t facet, const Mat44f& objectToWorld);

// p in the facet's basis: (lateral x, signed distance y, lateral z).
Vec3f facetCoordinates(const FacetFrame& frame, const Vec3f& p);

// The true (unsigned) distance from p to the triangle abc (to its plane inside it, else to the
// nearest edge or corner), for reports.
float pointTriangleDistance(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c);

// Dichotomous search of f(angle) = target on [lo, hi] (degrees, lo < hi). The range is first cut
// into `scan` equal parts to find the first one where f - target changes sign (the first contact as
// the joint closes; a single bisection of the whole range would miss a vertex that crosses the
// plane and comes back), then that part is halved until |f - target| < epsilon or `maxSteps`
// halvings. found is false when no part changes sign and no sample is within epsilon; closest* then
// say how near it came.
struct SearchResult {
  bool found = false;
  double angle = 0;           // the solution (found), in [lo, hi]
  double value = 0;           // f(angle)
  int steps = 0;              // halvings after the scan
  int evaluations = 0;        // calls of f
  double closestAngle = 0;    // the sample of f nearest to target (found or not)
  double closestValue = 0;
};
SearchResult bisect(const std::function<double(double)>& f, double lo, double hi, double target, double epsilon, int scan = 16,
                    int maxSteps = 40);

// One side's hand surface as the solvers need it.
struct HandSurface {
  const jld::JldBinding* binding = nullptr;  // bound in the skeleton's initial pose; null: no hand
  std::span<const Vec3f> rest;               // its rest positions (binding->vertexCount())
  std::function<long(const std::string&)> landmark;  // a landmark's vertex, or -1 (may be empty: none)
};

// What one AUTO_* found.
struct ContactResult {
  std::size_t contact = 0;    // index into Program::contacts
  double angle = 0;           // degrees: the key value written
  double distance = 0;        // metres: the vertex's signed distance to the facet's plane there
  double lateral[2] = {0, 0}; // metres: its (x, z) in the facet's basis
  double trueDistance = 0;    // metres: to the facet itself
  long nearestFacet = -1;     // the object's facet nearest the vertex there (for choosing facets)
  int steps = 0;              // bisection halvings
  std::uint32_t vertex = 0;
};

// Solves every AUTO_* of `program` in script order. Each runs at its keyframe's time with the keys
// written so far (earlier solves included) and the objects where their OBJECTS intervals put them
// then, and writes its angle as the joint's flexion key at that keyframe (replacing a written one),
// and at its HOLD keyframe too when it has one, so that the timeline, `handfactory pose` and the
// renderer see it. Errors go to `diagnostics` at
// the command's location, and that solve is skipped: a side with no hand, a vertex number out of
// range or an unknown landmark, a facet out of range or degenerate, and a facet no flexion in
// [0, the joint's maximum] reaches (naming the closest angle and distance).
// objects: Program::objects order, empty Models for objects that failed to load (their solves are
// skipped silently: their error is already reported).
std::vector<ContactResult> solveContacts(script::Program& program, const skeleton::Skeleton& skeleton, const Mat44f& actor,
                                         const HandSurface (&hands)[2], std::span<const model::Model> objects,
                                         script::Diagnostics& diagnostics);

}  // namespace hf::grasp
