// Objects held by the hand over time: OBJECTS <object> <finger> <side> <joint> <start> <stop> (paper
// section 9, DESIGN 3.1). Before its first interval an object is where its OBJECT command put it;
// from `start` to `stop` it keeps the pose relative to the joint's frame that it had at `start`; after
// `stop` it stays where it was at `stop`, until the next interval takes it again (pick up, put down,
// pick up again, hand over to the other hand). The joint frame is the paper's, our skeleton's world
// frame: x the flexion axis, y the segment leaving the joint, z = x cross y.
//
// Includes within src/grasp run one way, from the bottom: attachment, intersection, grasp_quality
// and message_text include no other grasp header; penetration uses intersection; contact uses
// attachment and intersection; grasp_contacts (with grasp_quality) and contact_skin use
// penetration; reach and autograsp use contact (autograsp penetration too). No grasp file includes
// reach.h, autograsp.h, grasp_contacts.h or contact_skin.h.
#pragma once

#include "anim/pose.h"
#include "anim/timeline.h"
#include "core/math.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <span>
#include <vector>

namespace hf::grasp {

// Forward kinematics of a Program at any time: the world frame of every skeleton joint.
class PoseSampler {
 public:
  // Keeps references: all four must outlive the sampler (the timeline built from `program`).
  PoseSampler(const script::Program& program, const anim::Timeline& timeline, const skeleton::Skeleton& skeleton, const Mat44f& actor);
  // The world frames at `time` (seconds), one per skeleton joint; valid until the next call.
  std::span<const Mat44f> framesAt(double time);
  // framesAt with one joint's flexion replaced (radians): what the contact solvers search over.
  std::span<const Mat44f> framesWith(double time, const script::JointRef& joint, float flexion);
  // The pose and vertical flexions of the last framesAt / framesWith call (for JldPoseJob).
  const anim::Pose& pose() const { return pose_; }
  std::span<const float> verticalFlexion() const { return vertical_; }
  const skeleton::Skeleton& skeleton() const { return skeleton_; }

 private:
  std::span<const Mat44f> run();
  const script::Program& program_;
  const anim::Timeline& timeline_;
  const skeleton::Skeleton& skeleton_;
  Mat44f actor_;
  anim::Pose pose_;
  std::vector<Mat44f> frames_;
  std::vector<float> vertical_;
};

// One OBJECTS interval, planned.
struct Hold {
  int joint = -1;              // the skeleton joint the object moves with
  double start = 0, stop = 0;  // seconds, start < stop
  Mat44f objectToJoint;        // objectToWorld(start) * inverse(joint's world frame at start)
  Mat44f released;             // objectToWorld at stop, kept until the next hold
};

// An object's motion over the whole shot.
struct ObjectMotion {
  Mat44f initial;              // objectToWorld before its first hold (OBJECT ... AT ROTATE SCALE)
  std::vector<Hold> holds;     // in time order; the resolver has refused overlapping intervals
  bool moves() const { return !holds.empty(); }
};

// The motion of every object of the program (Program::objects order), its holds' joint frames taken
// from `sampler` at each start and stop. Throws std::invalid_argument when an OBJECTS joint is not in
// the sampler's skeleton (a skeleton built by buildSkeleton has them all).
std::vector<ObjectMotion> planObjectMotions(const script::Program& program, PoseSampler& sampler);

// The object's world transform (row vectors: object p -> p * M) at `time`; `worldFrames` are the
// joints' frames at that same time (only read while the object is held).
Mat44f objectToWorldAt(const ObjectMotion& motion, double time, std::span<const Mat44f> worldFrames);

}  // namespace hf::grasp
