// REACH: the arm's inverse kinematics (docs/grasping.md, "REACH"). At a keyframe, the seven angles
// of script::kReachAngles (shoulder flexion, pivot, twisting; elbow flexion, twisting; wrist flexion,
// pivot) are solved so that a landmark of the hand lies on a target and the palm faces the approach
// direction, within every joint's limits, as near as can be to the arm's pose at the previous key.
// The result is keys, as the AUTO_* solvers return (contact.h's SolvedKey), never a changed Program.
//
// Includes within src/grasp run one way, from the bottom: reach uses contact (HandSurface,
// SolvedKey), attachment and intersection; autograsp.h includes reach.h (GRASP POWER's approach to
// contact re-solves the arm), no other grasp file does.
#pragma once

#include "core/math.h"
#include "grasp/contact.h"
#include "mesh/mesh.h"
#include "script/diagnostics.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace hf::grasp {

// What a solved REACH must meet (its own bounds, well inside the 1 mm and 5 degrees): the
// landmark within kReachDistanceTolerance of the target, the palm's normal within
// kReachAngleTolerance of the approach. A solve that converges meets them by orders of magnitude
// (about a micrometre); the rest is the single-precision deformation.
inline constexpr double kReachDistanceTolerance = 1e-4;  // metres
inline constexpr double kReachAngleTolerance = 0.5;      // degrees

// The elbow does not bend backward: REACH keeps ELBOW FLEXION in [0, its limit] (the language's
// limits are magnitudes, for its warnings). Every other angle stays within [-limit, +limit].
inline constexpr double kElbowMinimumFlexion = 0;

// What one REACH found.
struct ReachResult {
  std::size_t reach = 0;                 // into Program::reaches
  std::array<double, 7> angles{};        // degrees, in kReachAngles order: the keys' values
  Vec3f target{0, 0, 0};                 // world: where the landmark was sent
  Vec3f surfacePoint{0, 0, 0};           // world: an object target's surface point met along the
                                         // approach (target = surfacePoint - approach * standoff);
                                         // the target itself for a point
  long surfaceFacet = -1;                // the object's facet of surfacePoint; -1 for a point
  Vec3f approach{0, 0, 0};               // unit: what the palm faces; (0, 0, 0) when nothing is asked
  std::uint32_t vertex = 0;              // the landmark's skin vertex
  Vec3f landmark{0, 0, 0};               // world: where the solved pose puts it (JLD)
  double distance = 0;                   // metres: from the landmark to the target
  double palmAngle = 0;                  // degrees: between the palm's normal and the approach (0: none)
  double poseDistance = 0;               // degrees: the Euclidean distance of the 7 angles from the
                                         // pose the solve started from (the previous key's)
  double fingersAngle = 0;               // degrees: between the fingers (the wrist's y) and the
                                         // direction resolveReachAt asked of them (0: none asked)
  int start = 0;                         // the deterministic start that gave it (0: the previous pose)
  int iterations = 0;                    // its iterations
};

struct ReachSolution {
  std::vector<ReachResult> reaches;      // one per solved REACH, in script order
  // The keys to write, per solved REACH in script order: its seven angles at its keyframe, then at
  // its HOLD keyframe, without those a later command keeps (ReachSolve::kept). SolvedKey::contact is
  // the REACH's index into Program::reaches here.
  std::vector<SolvedKey> keys;
};

// Solves every REACH of `program` in script order (`program` is not changed), each with the keys of
// the script and of the REACHes before it, the objects where their OBJECTS intervals put them at its
// keyframe. The landmark is deformed with JLD as the AUTO_* solvers do (hands[side].binding). Errors
// go to `diagnostics` at the command's location and that REACH writes nothing: a side with no hand,
// an unknown landmark, a facet out of range or hidden from the approach, a line that misses the
// object, and an unreachable target (naming the closest distance, the palm's angle and the joint
// at its limit). `objects`: Program::objects order, empty Models for objects that failed to load
// (their REACHes are skipped silently: their error is already reported).
ReachSolution solveReaches(const script::Program& program, const skeleton::Skeleton& skeleton, const Mat44f& actor,
                           const HandSurface (&hands)[2], std::span<const mesh::Model> objects, script::Diagnostics& diagnostics);

// The REACHes of `side` at keys after `after`, solved again in script order as solveReaches solves
// them, but from `solved` (the program with every key so far: a GRASP turned the hand at `after`, so
// the pose each starts nearest to is the turned one), those at keys up to `until` (the GRASP's
// hold) with the fingers asked to point along `fingers` as at the grasp (the held object does not
// swing about the approach). Their keys replace theirs; errors as solveReaches reports them.
ReachSolution resolveReachesAfter(const script::Program& program, const script::Program& solved, script::Side side, int after,
                                  const std::optional<Vec3f>& fingers, int until, const skeleton::Skeleton& skeleton, const Mat44f& actor,
                                  const HandSurface (&hands)[2], std::span<const mesh::Model> objects, script::Diagnostics& diagnostics);

// GRASP POWER's approach to contact: how a REACH is solved again (resolveReachAt).
struct ReachRedo {
  double standoff = 0;             // metres: the landmark held back by this instead of the command's
                                   // standoff (any value; negative: past the surface point)
  std::array<double, 7> from{};    // degrees, kReachAngles order: the only start (the arm's pose
                                   // nearby), so the arm moves on continuously from it
  std::optional<Vec3f> fingers;    // unit, across the approach: the hand also turned about the
                                   // approach so that the fingers (the wrist's y) point along it, as
                                   // nearly as the arm's two spare degrees of freedom and the limits
                                   // allow (ReachResult::fingersAngle says how near)
};

// REACH `index` of `program` solved again as solveReaches solves it (the same landmark, surface
// point, approach, joints, limits and kept keys), as `redo` says; the landmark and the palm are met
// exactly. `solved`: the program with the keys so far (the REACH's own among them). nullopt when that
// target is not met within the tolerances (no error is reported: the caller keeps the pose it had).
std::optional<ReachResult> resolveReachAt(const script::Program& program, std::size_t index, const script::Program& solved, const skeleton::Skeleton& skeleton,
                                          const Mat44f& actor, const HandSurface (&hands)[2], std::span<const mesh::Model> objects, const ReachRedo& redo);

// The first point where the line p(s) = through + s * direction (direction unit, s any real) meets
// the object's surface, the smallest s: the point met by a line moving along `direction` toward
// `through`; and its facet (nullopt when the line misses every facet). Triangles in world space.
struct LineHit {
  Vec3f point{0, 0, 0};
  double s = 0;
  long facet = -1;
};
std::optional<LineHit> firstHitAlong(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices, const Vec3f& through,
                                     const Vec3f& direction);

}  // namespace hf::grasp
