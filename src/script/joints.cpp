#include "script/joints.h"

#include "script/diagnostics.h"

namespace hf::script {

namespace {
constexpr std::string_view kArmNames[3] = {"SHOULDER", "ELBOW", "WRIST"};
constexpr std::string_view kKnuckleNames[3] = {"KNUCKLES1", "KNUCKLES2", "KNUCKLES3"};
}  // namespace

JointRef jointAt(int index) {
  JointRef joint;
  joint.side = index < kJointsPerSide ? Side::Left : Side::Right;
  int local = index % kJointsPerSide;
  if (local < 3) {
    joint.kind = static_cast<JointKind>(local);
  } else {
    joint.finger = static_cast<Finger>((local - 3) / 3);
    joint.kind = static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + (local - 3) % 3);
  }
  return joint;
}

int jointIndex(const JointRef& joint) {
  int base = joint.side == Side::Left ? 0 : kJointsPerSide;
  int kind = static_cast<int>(joint.kind);
  if (kind < 3) return base + kind;
  return base + 3 + static_cast<int>(joint.finger) * 3 + (kind - 3);
}

std::string jointName(const JointRef& joint) {
  std::string name(kSideNames[static_cast<int>(joint.side)]);
  int kind = static_cast<int>(joint.kind);
  if (kind < 3) return name + "." + std::string(kArmNames[kind]);
  return name + "." + std::string(kFingerNames[static_cast<int>(joint.finger)]) + "." + std::string(kKnuckleNames[kind - 3]);
}

std::string parameterName(const JointRef& joint, Dof dof) { return jointName(joint) + "." + std::string(kDofNames[static_cast<int>(dof)]); }

std::optional<JointRef> jointFromName(std::string_view name) {
  std::string upper = toUpper(name);
  for (int i = 0; i < kJointCount; ++i)
    if (jointName(jointAt(i)) == upper) return jointAt(i);
  return std::nullopt;
}

bool hasDof(JointKind kind, Dof dof) {
  switch (kind) {
    case JointKind::Shoulder: return true;
    case JointKind::Elbow: return dof == Dof::Flexion || dof == Dof::Twisting;
    case JointKind::Wrist:
    case JointKind::Knuckle1: return dof != Dof::Twisting;
    case JointKind::Knuckle2:
    case JointKind::Knuckle3: return dof == Dof::Flexion;
  }
  return false;
}

double defaultLimit(const JointRef& joint, Dof dof) {
  bool thumb = joint.finger == Finger::Thumb;
  // A quarter turn of the flexion axis makes the flexion wholly lateral; past it the flexion
  // bends backward, which a negative flexion says more plainly.
  if (dof == Dof::Pivot) return 90;
  switch (joint.kind) {
    case JointKind::Shoulder: return dof == Dof::Twisting ? 90 : 180;
    case JointKind::Elbow: return dof == Dof::Flexion ? 150 : 90;
    case JointKind::Wrist: return dof == Dof::Flexion ? 80 : 30;
    case JointKind::Knuckle1: return thumb ? (dof == Dof::Flexion ? 50 : 45) : (dof == Dof::Flexion ? 90 : 30);
    case JointKind::Knuckle2: return thumb ? 60 : 110;
    case JointKind::Knuckle3: return thumb ? 80 : 90;
  }
  return 90;
}

}  // namespace hf::script
