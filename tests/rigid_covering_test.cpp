// Rigid covering: binding to the nearest segment and the per-frame job.
#include "anim/pose.h"
#include "jld/rigid.h"
#include "skeleton/forward_kinematics.h"

#include <gtest/gtest.h>

using namespace hf;

namespace {
struct Rig {
  script::Program program;
  skeleton::Skeleton skeleton = skeleton::buildDefaultSkeleton(program);
  std::vector<Mat44f> frames = std::vector<Mat44f>(skeleton.size());
  std::vector<Mat44f> motions = std::vector<Mat44f>(skeleton.size());
  anim::Pose pose;
  void applyPose() {
    skeleton::LocalToWorldJob fk;
    fk.skeleton = &skeleton;
    fk.pose = &pose;
    fk.worldFrames = frames;
    ASSERT_TRUE(fk.Run());
  }
};
}  // namespace

TEST(RigidCovering, RestPoseIsIdentityAndVerticesFollowTheirSegment) {
  Rig rig;
  int k2 = rig.skeleton.jointOf({script::Side::Right, script::JointKind::Knuckle2, script::Finger::Index});
  int k3 = rig.skeleton.find("RIGHT.INDEX.KNUCKLES3");
  Vec3f onSegment = (rig.skeleton.joints[k2].restPosition + rig.skeleton.joints[k3].restPosition) * 0.5f;
  std::vector<Vec3f> rest = {onSegment, rig.skeleton.joints[rig.skeleton.find("RIGHT.ELBOW")].restPosition + Vec3f(0, -0.1f, 0)};
  jld::RigidBinding binding = jld::bindRigid(rig.skeleton, script::Side::Right, rest);
  EXPECT_EQ(binding.segmentJoint[0], k2);
  EXPECT_EQ(binding.segmentJoint[1], rig.skeleton.find("RIGHT.ELBOW"));
  std::vector<Vec3f> out(rest.size());
  rig.applyPose();
  jld::RigidDeformJob job{&rig.skeleton, &binding, rig.frames, rest, {}, out, {}, rig.motions};
  ASSERT_TRUE(job.Run());
  for (std::size_t i = 0; i < rest.size(); ++i) EXPECT_LT((out[i] - rest[i]).length(), 1e-6f);
  // Flexing the knuckle moves its vertex and keeps its distance to the joint.
  rig.pose[{script::Side::Right, script::JointKind::Knuckle2, script::Finger::Index}].flexion = 1.2f;
  rig.applyPose();
  ASSERT_TRUE(job.Run());
  EXPECT_GT((out[0] - rest[0]).length(), 1e-3f);
  Vec3f joint(rig.frames[k2][3][0], rig.frames[k2][3][1], rig.frames[k2][3][2]);
  EXPECT_NEAR((out[0] - joint).length(), (rest[0] - rig.skeleton.joints[k2].restPosition).length(), 1e-5f);
  EXPECT_LT((out[1] - rest[1]).length(), 1e-6f);  // the forearm did not move
}

TEST(RigidCovering, ValidateRefusesMismatchedSpans) {
  Rig rig;
  std::vector<Vec3f> rest = {Vec3f(0, 1, 0)};
  jld::RigidBinding binding = jld::bindRigid(rig.skeleton, script::Side::Left, rest);
  std::vector<Vec3f> out(1), tooFew;
  std::vector<Mat44f> shortScratch(3);
  EXPECT_TRUE((jld::RigidDeformJob{&rig.skeleton, &binding, rig.frames, rest, {}, out, {}, rig.motions}.Validate()));
  EXPECT_FALSE((jld::RigidDeformJob{&rig.skeleton, &binding, rig.frames, rest, {}, tooFew, {}, rig.motions}.Run()));
  EXPECT_FALSE((jld::RigidDeformJob{&rig.skeleton, &binding, rig.frames, rest, {}, out, {}, shortScratch}.Run()));
  EXPECT_FALSE((jld::RigidDeformJob{nullptr, &binding, rig.frames, rest, {}, out, {}, rig.motions}.Run()));
}
