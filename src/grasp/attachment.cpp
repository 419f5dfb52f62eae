#include "grasp/attachment.h"

#include "skeleton/forward_kinematics.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace hf::grasp {

PoseSampler::PoseSampler(const script::Program& program, const anim::Timeline& timeline, const skeleton::Skeleton& skeleton,
                         const Mat44f& actor)
    : program_(program), timeline_(timeline), skeleton_(skeleton), actor_(actor), frames_(skeleton.size()), vertical_(skeleton.size()) {}

std::span<const Mat44f> PoseSampler::run() {
  skeleton::LocalToWorldJob fk;
  fk.skeleton = &skeleton_;
  fk.pose = &pose_;
  fk.actor = actor_;
  fk.worldFrames = frames_;
  fk.verticalFlexion = vertical_;
  if (!fk.Run()) throw std::logic_error("PoseSampler: forward kinematics refused its inputs");
  return frames_;
}

std::span<const Mat44f> PoseSampler::framesAt(double time) {
  anim::samplePose(program_, timeline_, time, pose_);
  return run();
}

std::span<const Mat44f> PoseSampler::framesWith(double time, const script::JointRef& joint, float flexion) {
  anim::samplePose(program_, timeline_, time, pose_);
  pose_[joint].flexion = flexion;
  return run();
}

std::vector<ObjectMotion> planObjectMotions(const script::Program& program, PoseSampler& sampler) {
  std::vector<ObjectMotion> motions(program.objects.size());
  for (std::size_t o = 0; o < program.objects.size(); ++o) {
    const script::ObjectDecl& object = program.objects[o];
    motions[o].initial = objectTransform(object.at, object.rotate, object.scale);
  }
  // Each object's intervals in time order.
  std::vector<const script::AttachmentDecl*> attachments;
  for (const script::AttachmentDecl& a : program.attachments) attachments.push_back(&a);
  std::stable_sort(attachments.begin(), attachments.end(), [](const auto* a, const auto* b) { return a->start < b->start; });
  for (const script::AttachmentDecl* a : attachments) {
    if (a->objectIndex < 0 || static_cast<std::size_t>(a->objectIndex) >= motions.size()) continue;
    ObjectMotion& motion = motions[static_cast<std::size_t>(a->objectIndex)];
    Hold hold;
    hold.joint = sampler.skeleton().jointOf(a->joint);
    if (hold.joint < 0) throw std::invalid_argument("OBJECTS " + a->object + ": the skeleton has no joint " + script::jointName(a->joint));
    hold.start = a->start;
    hold.stop = a->stop;
    // Where the object is when the hand takes it: its last release, or its initial place.
    const Mat44f before = motion.holds.empty() ? motion.initial : motion.holds.back().released;
    const Mat44f atStart = sampler.framesAt(hold.start)[static_cast<std::size_t>(hold.joint)];
    hold.objectToJoint = before * atStart.inverse();
    hold.released = hold.objectToJoint * sampler.framesAt(hold.stop)[static_cast<std::size_t>(hold.joint)];
    motion.holds.push_back(hold);
  }
  return motions;
}

Mat44f objectToWorldAt(const ObjectMotion& motion, double time, std::span<const Mat44f> worldFrames) {
  Mat44f where = motion.initial;
  for (const Hold& hold : motion.holds) {
    if (time < hold.start) break;
    if (time <= hold.stop) {
      if (hold.joint < 0 || static_cast<std::size_t>(hold.joint) >= worldFrames.size()) return hold.released;
      return hold.objectToJoint * worldFrames[static_cast<std::size_t>(hold.joint)];
    }
    where = hold.released;
  }
  return where;
}

}  // namespace hf::grasp
