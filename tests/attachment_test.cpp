// Objects held over time (src/grasp/attachment.h): OBJECTS keeps the pose to the holding joint.
#include "anim/timeline.h"
#include "grasp/attachment.h"
#include "grasp_test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;
using grasp::testing::maxDifference;
using grasp::testing::row;
using grasp::testing::Shot;

namespace {

// ---- attachment --------------------------------------------------------------------------------

TEST(Attachment, HeldObjectsKeepTheirPoseToTheJointAndStayPutOtherwise) {
  Shot shot(R"(
OBJECT BALL SPHERE 0.03 AT 0.1 1.2 0.4 ROTATE 10 20 30
SHOULDER RIGHT FLEXION 1 5 1 20
SHOULDER RIGHT FLEXION 3 3 1 70
ELBOW RIGHT FLEXION 2 2 1 60
FINGER23 RIGHT INDEX KNUCKLES2 1 5 2 10
FINGER23 RIGHT INDEX KNUCKLES2 2 4 2 80
WRIST LEFT FLEXION 1 5 1 30
WRIST LEFT FLEXION 4 4 1 -20
OBJECTS BALL INDEX RIGHT KNUCKLES2 1.5 3
OBJECTS BALL THUMB LEFT KNUCKLES3 4 4.5
)");
  const script::Program& program = shot.parsed->program;
  const anim::Timeline timeline(program);
  grasp::PoseSampler sampler(program, timeline, shot.skeleton, Mat44f());
  const std::vector<grasp::ObjectMotion> motions = grasp::planObjectMotions(program, sampler);
  ASSERT_EQ(motions.size(), 1u);
  const grasp::ObjectMotion& ball = motions[0];
  ASSERT_EQ(ball.holds.size(), 2u);
  const Mat44f initial = objectTransform(Vec3f(0.1f, 1.2f, 0.4f), Vec3f(10, 20, 30), 1.0f);
  auto at = [&](double t) { return grasp::objectToWorldAt(ball, t, sampler.framesAt(t)); };
  // Before the first hold: where OBJECT put it.
  for (double t : {0.0, 1.0, 1.49}) EXPECT_LT(maxDifference(at(t), initial), 1e-6f) << t;
  // Held by the right index's KNUCKLES2: the same pose in that joint's frame all along, although
  // the arm and the finger move.
  const int k2 = shot.skeleton.jointOf({Side::Right, JointKind::Knuckle2, Finger::Index});
  const Mat44f relative = at(1.5) * sampler.framesAt(1.5)[static_cast<std::size_t>(k2)].inverse();
  EXPECT_LT(maxDifference(at(1.5), initial), 1e-6f);  // taken where it was
  float travelled = 0;
  for (double t = 1.5; t <= 3.0; t += 0.125) {
    const Mat44f world = at(t);
    EXPECT_LT(maxDifference(world * sampler.framesAt(t)[static_cast<std::size_t>(k2)].inverse(), relative), 1e-6f) << t;
    travelled = std::max(travelled, (row(world, 3) - row(initial, 3)).length());
  }
  EXPECT_GT(travelled, 0.05f);  // and it really moved with the hand
  // Released at 3: it stays there until the left thumb takes it at 4, from that same place.
  const Mat44f released = at(3.0);
  for (double t : {3.01, 3.5, 4.0}) EXPECT_LT(maxDifference(at(t), released), 1e-6f) << t;
  const int thumb = shot.skeleton.jointOf({Side::Left, JointKind::Knuckle3, Finger::Thumb});
  const Mat44f leftRelative = released * sampler.framesAt(4.0)[static_cast<std::size_t>(thumb)].inverse();
  EXPECT_LT(maxDifference(at(4.25) * sampler.framesAt(4.25)[static_cast<std::size_t>(thumb)].inverse(), leftRelative), 1e-6f);
  EXPECT_GT((row(at(4.5), 3) - row(released, 3)).length(), 1e-3f);  // the left wrist moved it
  EXPECT_LT(maxDifference(at(9.0), at(4.5)), 1e-6f);                 // and it stays after
}

}  // namespace
