// GRASP: the autograsp (docs/grasping.md, "GRASP"). At a keyframe, every chosen digit closes joint
// by joint against the object's true surface, as GraspIt!'s autograsp does: the joints of a digit
// close together at fixed ratios (kFingerRatios, kThumbRatios); a phalanx whose skin comes within
// kGraspContactGap of the surface stops its joint and the joints before it, and the joints beyond
// it keep closing, until every joint of the digit has stopped or reached its limit. The result is
// keys (contact.h's SolvedKey) and a hold record (an OBJECTS interval as data), never a changed
// Program.
//
// Includes within src/grasp run one way, from the bottom: autograsp uses contact (HandSurface,
// SolvedKey), reach (ReachResult: the REACHes it solves again), attachment, intersection and
// penetration; of the other grasp files only hand_poser.h (its internal posed hand) includes it.
#pragma once

#include "core/math.h"
#include "grasp/contact.h"
#include "grasp/reach.h"
#include "jld/finger_contact.h"
#include "jld/palm_contact.h"
#include "jld/volume_restore.h"
#include "mesh/embree_device.h"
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

// Metres. A phalanx touches when the deepest point of its skin (over all its vertices, JLD-deformed
// as the AUTO_* solvers deform them) lies within this of the object's surface, outside or inside.
inline constexpr double kGraspContactGap = 0.5e-3;
// Metres: where a closing joint stops, the phalanx's skin this far from the surface, found within
// kGraspStopTolerance by halving the last step: between 0.15 and 0.45 mm, inside kGraspContactGap
// with room for an object's edge pressing into a skin triangle between the points looked at.
inline constexpr double kGraspTargetGap = 0.3e-3;
inline constexpr double kGraspStopTolerance = 0.15e-3;
// Degrees: the step of a digit's lead joint (ratio 1) between two looks at the skin. A fingertip
// 9 cm from its knuckle moves 1.6 mm a step; the step that crosses the target is halved.
inline constexpr double kGraspStep = 1.0;

// The closing ratios of a digit's three flexions (KNUCKLES1, KNUCKLES2, KNUCKLES3): degrees of each
// per degree of the lead. Fingers: the middle and last knuckles close with the first, the last at
// two thirds (the anatomical coupling of the DIP to the PIP joint). Thumb: its CMC (KNUCKLES1)
// at half the rate of the MCP and IP joints, so that the thumb curls onto the object rather than
// sweeping across the palm.
inline constexpr std::array<double, 3> kFingerRatios = {1.0, 1.0, 2.0 / 3.0};
inline constexpr std::array<double, 3> kThumbRatios = {0.5, 1.0, 1.0};

// What GRASP measures besides HandSurface: the skin's triangles, and the passes the shot runs on
// the JLD-deformed skin (the digits' and the palm's contacts, the fingers' volume), so that the
// closing measures the skin the renderer draws. Null bindings: that pass is not run (the LBS, DQS
// and RIGID baselines, whose own skin GRASP does not model: it closes on JLD's as AUTO_* does).
struct GraspSkin {
  std::span<const std::uint32_t> indices;  // three per triangle, into HandSurface::rest; may be empty
  const jld::FingerContactBinding* fingerContact = nullptr;
  const jld::PalmContactBinding* palmContact = nullptr;
  const jld::VolumeRestoreBinding* volumeRestore = nullptr;
};

// What one digit found.
struct DigitGrasp {
  script::Finger finger = script::Finger::Index;
  std::array<double, 3> flexion{};   // degrees: KNUCKLES1, 2, 3 as closed (the keys' values)
  double abduction = 0;              // degrees: its KNUCKLES1 ABDUCTION, the preshape chosen (a key)
  std::optional<double> pivot;       // degrees: its KNUCKLES1 PIVOT when GRASP chose it (POWER's
                                     // thumb: a key); absent: left as keyed
  std::array<double, 3> gap{};       // metres: each phalanx's skin from the surface (negative: inside)
  std::array<bool, 3> touches{};     // gap within kGraspContactGap
  double closest = 0;                // metres: the smallest of gap
};

// What one GRASP found.
struct GraspResult {
  std::size_t grasp = 0;             // into Program::grasps
  std::vector<DigitGrasp> digits;    // the chosen digits, thumb to pinky
  script::JointRef carrier;          // the joint that holds the object from key to HOLD's key
  double deepest = 0;                // metres: the deepest point of the skin (its facets) inside the
                                     // object at the end
  // POWER's approach to contact: the REACH re-solved (into Program::reaches) and the arm's seven
  // angles it ended at (degrees, kReachAngles order: keys at the REACH's key and HOLD key, but for
  // the angles a later command keeps), how far the hand moved along the approach (metres; negative:
  // backed off). Absent when no REACH placed the hand at the keyframe, or it could not move.
  std::optional<std::size_t> reach;
  std::array<double, 7> arm{};
  double approach = 0;
  // Unit, world: where the fingers were turned to point, round a long object (object_axis.h) taken
  // from its side; absent when the hand kept the REACH's turn.
  std::optional<Vec3f> fingers;
  double epsilon = 0;                // the closed grasp's Ferrari-Canny epsilon (grasp_quality.h,
                                     // on check --contacts' contacts); negative: not force closure
  double width = 0;                  // metres: the object's extent across the palm
  double span = 0;                   // metres: the hand's span (thumb tip to little fingertip, open)
  int evaluations = 0;               // looks at a digit's skin
};

struct GraspSolution {
  std::vector<GraspResult> grasps;   // one per solved GRASP, in script order
  // Per solved GRASP in script order: each chosen digit's three flexions and its abduction at the
  // keyframe, then the same at HOLD's. SolvedKey::contact is the index into Program::grasps.
  std::vector<SolvedKey> keys;
  // The holds to add to Program::attachments: one per solved GRASP with HOLD (from its keyframe's
  // time to HOLD's), exactly what an OBJECTS command would write.
  std::vector<script::AttachmentDecl> holds;
  // A GRASP that turned the hand (GraspResult::fingers) solves the side's later REACHes again from
  // the turned pose, so the hand does not turn back on the way (reach.h, resolveReachesAfter): their
  // results, to replace solveReaches' (ReachResult::reach says which), in the order solved. Their
  // keys are among `keys` (SolvedKey::contact: the GRASP's index).
  std::vector<ReachResult> reaches;
};

// Solves every GRASP of `program` in script order (`program` is not changed: it should already
// hold the REACH and AUTO_* keys), each with the keys and holds of those before it, the object where
// its OBJECTS intervals put it at the keyframe. Errors go to `diagnostics` at the command's location
// and that GRASP writes nothing: no hand on the side, an object too big for the hand (its extent
// across the palm beyond the hand's span), a digit that never touches (naming its closest gap), a
// hold that overlaps an OBJECTS interval of the same object. `objects`: Program::objects order,
// empty Models for objects that failed to load (their GRASPs are skipped: already reported).
GraspSolution solveGrasps(const script::Program& program, const skeleton::Skeleton& skeleton, const Mat44f& actor,
                          const HandSurface (&hands)[2], const GraspSkin (&skins)[2], std::span<const mesh::Model> objects,
                          mesh::EmbreeDevice& device, script::Diagnostics& diagnostics);

}  // namespace hf::grasp
