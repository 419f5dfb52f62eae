// A Pose: every joint angle of the actor at one time, sampled from a Program's tracks.
//
// The angles are the script's, converted to radians: for each joint (script::jointIndex order) its
// flexion, pivot and twisting. The skeleton stage gives them their meaning (skeleton/skeleton.h and
// skeleton/forward_kinematics.h): in a joint's rest frame the local rotation is twisting about y
// first, then flexion about x, then pivot about z. Angles a joint has no degree of freedom for
// (script::hasDof) stay 0 here and are ignored by forward kinematics anyway.
#pragma once

#include "anim/timeline.h"
#include "script/joints.h"
#include "script/program.h"

#include <array>

namespace hf::anim {

// One joint's angles in radians.
struct JointAngles {
  float flexion = 0;
  float pivot = 0;
  float twisting = 0;
};

// All joint angles of the actor, indexed by script::jointIndex (LEFT first, see script/joints.h).
struct Pose {
  std::array<JointAngles, script::kJointCount> joints;

  JointAngles& operator[](const script::JointRef& joint) { return joints[script::jointIndex(joint)]; }
  const JointAngles& operator[](const script::JointRef& joint) const { return joints[script::jointIndex(joint)]; }
};

// The angle of one degree of freedom (Dof::Flexion, Pivot or Twisting) of a JointAngles.
inline float& angle(JointAngles& angles, script::Dof dof) {
  return dof == script::Dof::Flexion ? angles.flexion : dof == script::Dof::Pivot ? angles.pivot : angles.twisting;
}
inline float angle(const JointAngles& angles, script::Dof dof) {
  return dof == script::Dof::Flexion ? angles.flexion : dof == script::Dof::Pivot ? angles.pivot : angles.twisting;
}

// Evaluates every joint track of `program` at `time` (seconds) through `timeline` (which must have
// been built from the same Program) and writes the angles, degrees -> radians, into `out`. A joint
// degree of freedom without a track (JointSettings::tracks[d] < 0) is 0. Limits are not applied
// here: the resolver has already warned about keys beyond them, and the spline may overshoot.
// Every entry of `out` is written; nothing is allocated.
void samplePose(const script::Program& program, const Timeline& timeline, double time, Pose& out);

}  // namespace hf::anim
