// The distance process and the AUTO_* contact solvers (paper section 7, DESIGN 3.1).
//
// A hand vertex is written in an object facet's basis: origin the facet's centroid, y its unit normal
// (the side its counter-clockwise winding faces), x along its first edge, z = x cross y. Its y is the
// signed distance to the facet's plane (positive in front), x and z its lateral position. AUTO_WRIST,
// AUTO_F_1 and AUTO_F_2_3 search, by bisection, the flexion of one joint at one keyframe for which a
// hand vertex lies at a wanted signed distance (DIST, 0 by default) from a facet's plane, within EPS.
//
// Includes within src/grasp run one way, from the bottom: attachment, intersection, grasp_quality
// and message_text include no other grasp header; penetration uses intersection; contact uses
// attachment and intersection; grasp_contacts (with grasp_quality) and contact_skin use
// penetration; reach and autograsp use contact (autograsp penetration too). No grasp file includes
// reach.h, autograsp.h, grasp_contacts.h or contact_skin.h.
#pragma once

#include "anim/timeline.h"
#include "core/math.h"
#include "grasp/attachment.h"
#include "jld/jld.h"
#include "mesh/mesh.h"
#include "script/diagnostics.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <cstddef>
#include <cstdint>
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

// Facets are numbered 0.. over an object's meshes in order (mesh::Model::meshes, each mesh's
// triangles in index order): facetCount, and the facet's frame in the world (row vectors, p *
// objectToWorld). nullopt for a facet out of range or a degenerate (zero-area) one.
std::size_t facetCount(const mesh::Model& object);
std::optional<FacetFrame> facetFrame(const mesh::Model& object, std::size_t facet, const Mat44f& objectToWorld);

// p in the facet's basis: (lateral x, signed distance y, lateral z).
Vec3f facetCoordinates(const FacetFrame& frame, const Vec3f& p);

// How far past its facet a solved vertex may lie and still be on it (metres): a vertex whose true
// distance to the facet exceeds |DIST| + EPS + this is off the facet (ContactResult::offFacet, a
// warning at the command). Half a millimetre: well under a fingertip's pad, well over the float
// noise of a deformed vertex (about 1e-7 m), and the props' facets are 2 to 10 mm across.
inline constexpr double kOnFacetTolerance = 0.5e-3;

// Dichotomous search of f(angle) = target on [lo, hi] (degrees, lo < hi), the AUTO_* solvers' search.
//
// 1. The range is cut into `scan` equal parts (scan + 1 samples, from lo). Walking them from lo
//    (the joint closing), each sample within epsilon of target is a solution, and each part whose
//    ends straddle the target is halved (at most `maxSteps` times, keeping the sign change inside)
//    until |f - target| < epsilon: a crossing. A single bisection of the whole range would miss a
//    vertex that crosses the plane and comes back.
// 2. Each solution in that order is offered to `accept` (the solver: is the vertex on the facet
//    itself?); the first accepted one is the result (accepted = true). With no `accept`, the first
//    solution is. When none is accepted, the first solution is the result (accepted = false).
// 3. With no solution at all, |f - target| is minimised by golden-section search between the
//    neighbours of each sample that is a local minimum of the scan, in order: a minimum within
//    epsilon is a solution too (a touch between two samples, offered to `accept` as above);
//    otherwise found is false and closest* are that refined minimum, the best over every local
//    minimum of the scan.
// Deterministic: the same f gives the same evaluations in the same order.
struct SearchResult {
  bool found = false;
  bool accepted = false;      // found, and `accept` said yes (or there is no `accept`)
  double angle = 0;           // the solution (found), in [lo, hi]
  double value = 0;           // f(angle)
  int steps = 0;              // halvings of the crossing that gave the solution (0: a sample)
  int evaluations = 0;        // calls of f
  int solutions = 0;          // solutions found (and offered to `accept`) before stopping
  double closestAngle = 0;    // where |f - target| was smallest: the refined minimum when not found
  double closestValue = 0;    // f there
  // Not found, but a part's ends straddled the target and `maxSteps` halvings did not bring f within
  // epsilon of it: f jumps across the target between these two angles (in single-precision
  // arithmetic, epsilon below what f resolves there).
  bool unresolved = false;
  double unresolvedAngles[2] = {0, 0};
  double unresolvedValues[2] = {0, 0};
};
SearchResult bisect(const std::function<double(double)>& f, double lo, double hi, double target, double epsilon, int scan = 16,
                    int maxSteps = 40, const std::function<bool(double)>& accept = {});

// How far from the named vertex, at rest, the skin takes part in its contact (metres): the
// contact patch (contactPatch). 8 mm: a fingertip's pad round its middle (the last phalanx is 20 to
// 25 mm long, its pad some 15 mm across), where a finely meshed pad has vertices that meet a curved
// object before the one named: at DETAIL 6 the apple grasp's deepest pad vertices lay 3 to 7 mm
// from their landmarks.
inline constexpr double kContactPatchRadius = 0.008;

// One side's hand surface as the solvers need it.
struct HandSurface {
  const jld::JldBinding* binding = nullptr;  // bound in the skeleton's initial pose; null: no hand
  std::span<const Vec3f> rest;               // its rest positions (binding->vertexCount())
  std::function<long(const std::string&)> landmark;  // a landmark's vertex, or -1 (may be empty: none)
  double patchRadius = kContactPatchRadius;  // metres, >= 0: the contact patch's radius; 0: the named
                                             // vertex alone (the paper's single-vertex contact)
};

// The contact patch of hand vertex `vertex`: the vertex itself first, then, in index order, every
// other vertex bound to the same segment (its first, own influence: the same phalanx, or palm
// segment) whose rest position lies within `radius` of the vertex's. Just the vertex for a radius of
// 0, an unbound vertex or a binding without it. The solvers bring the whole patch to the facet's
// plane: none of it passes the plane, and the patch vertex that leads touches it (solveContacts).
std::vector<std::uint32_t> contactPatch(const jld::JldBinding& binding, std::span<const Vec3f> rest, std::uint32_t vertex, double radius);

// What one AUTO_* found.
struct ContactResult {
  std::size_t contact = 0;    // index into Program::contacts
  double angle = 0;           // degrees: the solved flexion (its keys' value, ContactSolution::keys)
  double distance = 0;        // metres: the vertex's signed distance to the facet's plane there
  double trueDistance = 0;    // metres: to the facet itself
  // The vertex lies outside its facet: trueDistance > |DIST| + EPS + kOnFacetTolerance. No crossing
  // of the plane in the range lands on the facet itself, so the first crossing was kept (and the
  // command warned).
  bool offFacet = false;
  long nearestFacet = -1;     // the object's facet nearest the vertex there (for choosing facets)
  double nearestFacetDistance = 0;  // metres: the vertex's (unsigned) distance to that facet
  int steps = 0;              // bisection halvings
  int crossings = 0;          // solutions (crossings of the plane, samples on it) tried in order, this one
                              // included: 1 when the first was on the facet (SearchResult::solutions)
  std::uint32_t vertex = 0;   // the named vertex (the landmark's): distance, trueDistance and the
                              // lateral check are its own
  std::uint32_t leading = 0;  // the patch vertex at DIST from the facet's plane (within EPS): the
                              // named vertex, or a neighbour of its patch that meets the plane first
  double leadingDistance = 0; // metres: its signed distance to the facet's plane
  std::size_t patchSize = 1;  // vertices in the contact patch (contactPatch), the named one included
};

// A key the solvers write: the solved joint's flexion at one keyframe. Plain data for the stage that
// assembles the scene (applySolvedKeys), so the script's Program is never written by the solver.
struct SolvedKey {
  std::size_t contact = 0;  // the AUTO_* that solved it: index into Program::contacts (ContactResult::contact)
  int track = -1;           // index into Program::tracks: the joint's flexion track
  int key = 0;              // the keyframe: the command's own, or its HOLD keyframe
  double value = 0;         // degrees: the solved angle (ContactResult::angle)
  script::FileLoc loc;      // the AUTO_* command's location, which the key carries (ScalarKey::loc)
};

// What solveContacts found.
struct ContactSolution {
  std::vector<ContactResult> contacts;  // one per solved AUTO_*, in script order (the failed ones are
                                        // errors instead)
  // The keys to write, in the order to write them: per solved AUTO_*, in script order, the key at
  // its keyframe, then the one at its HOLD keyframe when it has one. A key replaces any key of its
  // track at its keyframe, the script's own or an earlier solve's (a later command overrides).
  std::vector<SolvedKey> keys;
};

// Solves every AUTO_* of `program` in script order; `program` is not changed. Each runs at its
// keyframe's time with the script's keys and those of the solves before it (written into a copy of
// the program as they are found), with the objects where their OBJECTS intervals put them then. Its
// angle is a key of the joint's flexion at that keyframe, and at its HOLD keyframe too when it has
// one (ContactSolution::keys): applySolvedKeys writes them into the program the timeline, `handfactory
// pose` and the renderer read. Errors go to `diagnostics` at the command's location, and that solve
// is skipped (no result, no key): a side with no hand, a vertex number out of range or an unknown
// landmark, a facet out of range or degenerate, and a facet no flexion in [0, the joint's maximum]
// reaches (naming the refined closest distance and its angle). Of the crossings of the facet's
// plane, the first whose vertex lies on the facet itself is kept (see bisect); when none does, the
// first crossing is, and the command gets a warning naming the vertex's true distance to the facet
// and the facet it is nearest (ContactResult::offFacet).
// objects: Program::objects order, empty Models for objects that failed to load (their solves are
// skipped silently: their error is already reported).
ContactSolution solveContacts(const script::Program& program, const skeleton::Skeleton& skeleton, const Mat44f& actor,
                              const HandSurface (&hands)[2], std::span<const mesh::Model> objects, script::Diagnostics& diagnostics);

// Writes `keys` into `program` in order, each replacing the key of its track at its keyframe or
// inserted in key order: what solveContacts' keys do to the program they were solved for (or a copy
// of it). Throws std::invalid_argument for a track the program does not have.
void applySolvedKeys(std::span<const SolvedKey> keys, script::Program& program);

}  // namespace hf::grasp
