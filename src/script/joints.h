// The joints the language names, their degrees of freedom and their default limits and JLD
// parameters. The skeleton stage gives them geometry; the script stage only needs their names.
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

}  // namespace hf::script
