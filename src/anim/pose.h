// A Pose: every joint angle of the actor at one time, sampled from a Program's tracks.
//
// The angles are the script's, converted to radians: for each joint (script::jointIndex order) its
// flexion, pivot, twisting and abduction. The skeleton stage gives them their meaning
// (skeleton/skeleton.h and skeleton/forward_kinematics.h): about the joint's moving axes,
// abduction about z first, then the flexion about the flexion axis turned about the segment by
// the pivot, then twisting about the segment. Angles a joint has no degree of freedom for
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
  float pivot = 0;      // the paper's: turns the axis of this joint's flexion about the segment
  float twisting = 0;
  float abduction = 0;  // ours: side to side about the joint's rest z
};

// All joint angles of the actor, indexed by script::jointIndex (LEFT first, see script/joints.h).
struct Pose {
  std::array<JointAngles, script::kJointCount> joints;

  JointAngles& operator[](const script::JointRef& joint) { return joints[script::jointIndex(joint)]; }
  const JointAngles& operator[](const script::JointRef& joint) const { return joints[script::jointIndex(joint)]; }
};

// The angle of one degree of freedom (Dof::Flexion, Pivot, Twisting or Abduction) of a JointAngles.
inline float& angle(JointAngles& angles, script::Dof dof) {
  switch (dof) {
    case script::Dof::Flexion: return angles.flexion;
    case script::Dof::Pivot: return angles.pivot;
    case script::Dof::Twisting: return angles.twisting;
    case script::Dof::Abduction: break;
  }
  return angles.abduction;
}
inline float angle(const JointAngles& angles, script::Dof dof) { return angle(const_cast<JointAngles&>(angles), dof); }

// Evaluates every joint track of `program` at `time` (seconds) through `timeline` (which must have
// been built from the same Program) and writes the angles, degrees -> radians, into `out`. A joint
// degree of freedom without a track (JointSettings::tracks[d] < 0) is 0. Limits are not applied
// here: the resolver has already warned about keys beyond them, and the spline may overshoot.
// Every entry of `out` is written; nothing is allocated.
void samplePose(const script::Program& program, const Timeline& timeline, double time, Pose& out);

}  // namespace hf::anim
