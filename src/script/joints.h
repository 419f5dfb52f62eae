// The joints the language names, their degrees of freedom, and the defaults of their JOINT
// settings: limits and JLD parameters. This header is the one place those defaults live: the
// resolver, a default-constructed Program (defaultJointSettings, program.h) and the JLD stage's
// JointParameters read them from here. The skeleton stage gives the joints geometry; the script
// stage only needs their names.
//
// Names: "RIGHT.SHOULDER", "RIGHT.ELBOW", "RIGHT.WRIST", "RIGHT.INDEX.KNUCKLES1" ... and for each
// degree of freedom a parameter (a Track): "RIGHT.INDEX.KNUCKLES2.FLEXION", "RIGHT.WRIST.PIVOT",
// "RIGHT.INDEX.KNUCKLES1.ABDUCTION".
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace hf::script {

enum class Side { Left, Right };
enum class Finger { Thumb, Index, Middle, Ring, Pinky };
enum class JointKind { Shoulder, Elbow, Wrist, Knuckle1, Knuckle2, Knuckle3 };
// FLEXION, PIVOT and TWISTING are the paper's; ABDUCTION (the side-to-side turn about the joint's
// rest z axis, which PIVOT meant here before the paper's meaning was adopted) is ours. Their
// geometry: skeleton/forward_kinematics.h.
enum class Dof { Flexion, Pivot, Twisting, Abduction };
inline constexpr int kDofCount = 4;

inline constexpr std::array<std::string_view, 2> kSideNames = {"LEFT", "RIGHT"};
inline constexpr std::array<std::string_view, 5> kFingerNames = {"THUMB", "INDEX", "MIDDLE", "RING", "PINKY"};
inline constexpr std::array<std::string_view, kDofCount> kDofNames = {"FLEXION", "PIVOT", "TWISTING", "ABDUCTION"};

// One joint of one side. `finger` is meaningful for the three knuckles only.
struct JointRef {
  Side side = Side::Right;
  JointKind kind = JointKind::Wrist;
  Finger finger = Finger::Index;
  bool operator==(const JointRef&) const = default;
};

// Every joint: per side shoulder, elbow, wrist, then per finger (thumb to pinky) knuckles 1, 2, 3.
inline constexpr int kJointsPerSide = 3 + 5 * 3;
inline constexpr int kJointCount = 2 * kJointsPerSide;
JointRef jointAt(int index);       // 0 .. kJointCount-1, the order above, LEFT first
int jointIndex(const JointRef& joint);

std::string jointName(const JointRef& joint);                  // "RIGHT.INDEX.KNUCKLES2"
std::string parameterName(const JointRef& joint, Dof dof);     // "RIGHT.INDEX.KNUCKLES2.FLEXION"
std::optional<JointRef> jointFromName(std::string_view name);  // the inverse, case-insensitive

// Which degrees of freedom the joint has (DESIGN 4): shoulder flexion, pivot, twisting; elbow
// flexion, twisting; wrist flexion, pivot; knuckle 1 flexion, pivot; knuckles 2 and 3 flexion.
// ABDUCTION (ours) on the joints that have PIVOT: shoulder, wrist, knuckle 1.
bool hasDof(JointKind kind, Dof dof);

// Default limits in degrees (adult ranges of motion): the largest magnitude of each angle.
// Flexion's limit is the joint's "maximum flexion angle" (JLD's FR = flexion / max, AUTO_* range).
// PIVOT: 90 on every joint. ABDUCTION: shoulder 180, wrist 30, knuckle 1 30 (thumb 45).
double defaultLimit(const JointRef& joint, Dof dof);

// Default JLD parameters (docs/jld.md, "Parameters"; DESIGN 5): the knuckles are rounded and have
// muscles, shoulder, elbow and wrist stay plain; the areas and the muscles' peaks are the same on
// every joint.
inline constexpr double kDefaultRounding = 0.3;    // ROUNDING: the joint's area is 0.3 of the segment
                                                   // leaving it (and 2/3 of that, 0.2, of the one arriving)
inline constexpr double kDefaultMusclePeak = 0.4;  // MUSCLEPEAK: where along the segment the muscle peaks
constexpr bool isKnuckle(JointKind kind) { return static_cast<int>(kind) >= static_cast<int>(JointKind::Knuckle1); }
// INFLATION: the joint rounding amplitude, 0.15 on the fingers' knuckles and 0.25 on the thumb's,
// 0 (none) on the arm. Chosen so that each finger keeps its volume within 5 % at 90 and 110
// degrees (docs/jld.md, "Measured against LBS"); the thumb's palm side creases more and needs more.
constexpr double defaultInflation(const JointRef& joint) {
  return isKnuckle(joint.kind) ? (joint.finger == Finger::Thumb ? 0.25 : 0.15) : 0.0;
}
// MUSCLE: the muscle inflation amplitude, 0.15 on the knuckles, 0 (none) on the arm.
constexpr double defaultMuscle(JointKind kind) { return isKnuckle(kind) ? 0.15 : 0.0; }

}  // namespace hf::script
