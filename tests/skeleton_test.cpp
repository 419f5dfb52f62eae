// The skeleton stage: the default rest layout and sampling a Pose from the script's tracks.
#include "anim/pose.h"
#include "anim/timeline.h"
#include "skeleton/skeleton.h"
#include "skeleton_test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace hf;
using namespace hf::skeleton::testing;
using script::Dof;
using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

TEST(Skeleton, FlatParentArrayWithEveryJointNamed) {
  Rig rig;
  const skeleton::Skeleton& s = rig.skeleton;
  ASSERT_EQ(s.size(), 47u);
  EXPECT_EQ(s.joints[0].name, "ACTOR");
  EXPECT_EQ(s.joints[0].parent, -1);
  EXPECT_EQ(s.joints[0].scriptJoint, -1);
  for (std::size_t i = 1; i < s.size(); ++i) {
    EXPECT_GE(s.joints[i].parent, 0) << s.joints[i].name;
    EXPECT_LT(s.joints[i].parent, static_cast<int>(i)) << s.joints[i].name;
  }
  std::vector<int> seen(script::kJointCount, 0);
  for (const skeleton::SkeletonJoint& joint : s.joints) {
    const bool tipOrRoot = joint.scriptJoint < 0;
    if (!tipOrRoot) {
      ++seen[static_cast<std::size_t>(joint.scriptJoint)];
      EXPECT_EQ(joint.name, script::jointName(script::jointAt(joint.scriptJoint)));
    }
    // The script's tables, copied once: the degrees of freedom and the side's mirroring.
    for (int d = 0; d < script::kDofCount; ++d) {
      const script::Dof dof = static_cast<script::Dof>(d);
      EXPECT_EQ(joint.hasDof(dof), !tipOrRoot && script::hasDof(script::jointAt(joint.scriptJoint).kind, dof)) << joint.name;
    }
    EXPECT_EQ(joint.mirrored, joint.name.starts_with("LEFT.")) << joint.name;
  }
  for (int i = 0; i < script::kJointCount; ++i) {
    EXPECT_EQ(seen[static_cast<std::size_t>(i)], 1) << script::jointName(script::jointAt(i));
    const int j = s.jointOf(script::jointAt(i));
    ASSERT_GE(j, 0);
    EXPECT_EQ(s.joints[static_cast<std::size_t>(j)].scriptJoint, i);
    EXPECT_EQ(s.find(script::jointName(script::jointAt(i))), j);
  }
  EXPECT_EQ(s.find("right.index.knuckles2"), s.jointOf(JointRef{Side::Right, JointKind::Knuckle2, Finger::Index}));
  EXPECT_EQ(s.find("RIGHT.INDEX.KNUCKLES4"), -1);
  EXPECT_EQ(s.find("actor"), 0);

  for (Side side : kSides) {
    const std::string prefix(script::kSideNames[static_cast<int>(side)]);
    const int shoulder = rig.at({side, JointKind::Shoulder});
    const int elbow = rig.at({side, JointKind::Elbow});
    const int wrist = rig.at({side, JointKind::Wrist});
    EXPECT_EQ(s.joints[static_cast<std::size_t>(shoulder)].parent, 0);
    EXPECT_EQ(s.joints[static_cast<std::size_t>(elbow)].parent, shoulder);
    EXPECT_EQ(s.joints[static_cast<std::size_t>(wrist)].parent, elbow);
    for (Finger finger : kFingersAll) {
      const int k1 = rig.at({side, JointKind::Knuckle1, finger});
      const int k2 = rig.at({side, JointKind::Knuckle2, finger});
      const int k3 = rig.at({side, JointKind::Knuckle3, finger});
      const int tip = rig.tip(side, finger);
      ASSERT_GE(tip, 0);
      EXPECT_EQ(s.joints[static_cast<std::size_t>(k1)].parent, wrist);
      EXPECT_EQ(s.joints[static_cast<std::size_t>(k2)].parent, k1);
      EXPECT_EQ(s.joints[static_cast<std::size_t>(k3)].parent, k2);
      EXPECT_EQ(s.joints[static_cast<std::size_t>(tip)].parent, k3);
      EXPECT_EQ(s.joints[static_cast<std::size_t>(tip)].scriptJoint, -1);
      EXPECT_EQ(nameOf(rig, tip), prefix + "." + std::string(script::kFingerNames[static_cast<int>(finger)]) + ".TIP");
      EXPECT_EQ(s.firstChild(tip), -1);
      EXPECT_EQ(s.firstChild(k3), tip);
    }
  }
}

TEST(Skeleton, RestFramesAreRightHandedWithYAlongTheSegment) {
  Rig rig;
  const skeleton::Skeleton& s = rig.skeleton;
  EXPECT_EQ(s.joints[0].restFrame, Mat44f());
  for (std::size_t i = 1; i < s.size(); ++i) {
    const skeleton::SkeletonJoint& joint = s.joints[i];
    const Vec3f x = row(joint.restFrame, 0), y = row(joint.restFrame, 1), z = row(joint.restFrame, 2);
    EXPECT_NEAR(x.length(), 1, 1e-6) << joint.name;
    EXPECT_NEAR(y.length(), 1, 1e-6) << joint.name;
    EXPECT_NEAR(x ^ y, 0, 1e-6) << joint.name;
    expectNear(x % y, z, 1e-6f, joint.name + " z = x cross y");
    EXPECT_EQ(position(joint.restFrame), joint.restPosition) << joint.name;
    EXPECT_EQ(joint.restFrame[0][3], 0.0f);
    EXPECT_EQ(joint.restFrame[3][3], 1.0f);

    if (joint.scriptJoint < 0) {  // tips: their parent's axes, no segment
      const Mat44f& parent = s.joints[static_cast<std::size_t>(joint.parent)].restFrame;
      for (int r = 0; r < 3; ++r) EXPECT_EQ(row(joint.restFrame, r), row(parent, r)) << joint.name;
      EXPECT_EQ(joint.segmentLength, 0.0f);
      continue;
    }
    const JointRef ref = script::jointAt(joint.scriptJoint);
    const int child = ref.kind == JointKind::Wrist ? rig.at({ref.side, JointKind::Knuckle1, Finger::Middle}) : s.firstChild(static_cast<int>(i));
    ASSERT_GE(child, 0) << joint.name;
    const Vec3f toChild = rig.restPosition(child) - joint.restPosition;
    EXPECT_NEAR(joint.segmentLength, toChild.length(), 1e-6) << joint.name;
    expectNear(y, toChild.normalized(), 1e-6f, joint.name + " y toward its child");
    EXPECT_GT(joint.radius, 0.0f) << joint.name;
  }

  // The documented axes of the right arm and hand at rest.
  const int shoulder = rig.at({Side::Right, JointKind::Shoulder});
  const int elbow = rig.at({Side::Right, JointKind::Elbow});
  const int wrist = rig.at({Side::Right, JointKind::Wrist});
  for (int joint : {shoulder, elbow}) {
    expectNear(row(rig.rest(joint), 0), Vec3f(-1, 0, 0), 1e-6f, "arm x");
    expectNear(row(rig.rest(joint), 1), Vec3f(0, -1, 0), 1e-6f, "arm y");
    expectNear(row(rig.rest(joint), 2), Vec3f(0, 0, 1), 1e-6f, "arm z forward");
  }
  expectNear(row(rig.rest(wrist), 0), Vec3f(0, 0, 1), 1e-6f, "wrist x radial");
  expectNear(row(rig.rest(wrist), 1), Vec3f(0, -1, 0), 1e-6f, "wrist y distal");
  expectNear(row(rig.rest(wrist), 2), Vec3f(1, 0, 0), 1e-6f, "wrist z palmar");
  expectNear(rig.restPosition(shoulder), Vec3f(-0.19f, 1.45f, 0), 1e-6f, "right shoulder");
  expectNear(rig.restPosition(elbow), Vec3f(-0.19f, 1.15f, 0), 1e-6f, "right elbow");
  expectNear(rig.restPosition(wrist), Vec3f(-0.19f, 0.89f, 0), 1e-6f, "right wrist");
  // Fingers: palm side is the wrist's palm side.
  for (Finger finger : {Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky})
    for (JointKind kind : kKnuckles) expectNear(row(rig.rest(rig.at({Side::Right, kind, finger})), 2), Vec3f(1, 0, 0), 1e-6f, "finger z palmar");
}

TEST(Skeleton, AdultHandAndArmDimensions) {
  Rig rig;
  for (Side side : kSides) {
    const int shoulder = rig.at({side, JointKind::Shoulder});
    const int elbow = rig.at({side, JointKind::Elbow});
    const int wrist = rig.at({side, JointKind::Wrist});
    EXPECT_NEAR((rig.restPosition(elbow) - rig.restPosition(shoulder)).length(), 0.30f, 1e-5);
    EXPECT_NEAR((rig.restPosition(wrist) - rig.restPosition(elbow)).length(), 0.26f, 1e-5);
    const Mat44f& w = rig.rest(wrist);
    // Toward the thumb: the wrist's x on the right, -x on the left (x is an axial vector).
    const Vec3f wx = row(w, 0) * (side == Side::Right ? 1.0f : -1.0f), wy = row(w, 1), wz = row(w, 2), wp = rig.restPosition(wrist);

    const float handLength = (rig.restPosition(rig.tip(side, Finger::Middle)) - wp).length();
    EXPECT_GE(handLength, 0.17f);
    EXPECT_LE(handLength, 0.21f);

    // Breadth across the MCPs: the index to the pinky MCP centre across the palm, plus their radii.
    const int index = rig.at({side, JointKind::Knuckle1, Finger::Index});
    const int pinky = rig.at({side, JointKind::Knuckle1, Finger::Pinky});
    const float across = (rig.restPosition(index) - rig.restPosition(pinky)) ^ wx;
    const float breadth = across + rig.skeleton.joints[static_cast<std::size_t>(index)].radius +
                          rig.skeleton.joints[static_cast<std::size_t>(pinky)].radius;
    EXPECT_GE(breadth, 0.07f);
    EXPECT_LE(breadth, 0.09f);

    // Knuckles on an arch with the middle MCP the most dorsal; the fingers spread a few degrees.
    const float middleP = (rig.restPosition(rig.at({side, JointKind::Knuckle1, Finger::Middle})) - wp) ^ wz;
    for (Finger finger : {Finger::Index, Finger::Ring, Finger::Pinky})
      EXPECT_GT((rig.restPosition(rig.at({side, JointKind::Knuckle1, finger})) - wp) ^ wz, middleP);
    const Vec3f indexDir = row(rig.rest(index), 1), pinkyDir = row(rig.rest(pinky), 1);
    const float spread = degrees(std::acos(std::clamp(indexDir ^ pinkyDir, -1.0f, 1.0f)));
    EXPECT_GT(spread, 4.0f);
    EXPECT_LT(spread, 20.0f);
    EXPECT_GT(indexDir ^ wx, 0.0f);   // the index leans radially
    EXPECT_LT(pinkyDir ^ wx, 0.0f);   // the pinky ulnarly

    // The thumb: its CMC near the wrist, radial and palmar; at rest in front of the palm.
    const Vec3f cmc = rig.restPosition(rig.at({side, JointKind::Knuckle1, Finger::Thumb})) - wp;
    EXPECT_GT(cmc ^ wx, 0.01f);
    EXPECT_GT(cmc ^ wz, 0.005f);
    EXPECT_LT(cmc ^ wy, 0.045f);
    const Vec3f thumbTip = rig.restPosition(rig.tip(side, Finger::Thumb)) - wp;
    EXPECT_GT(thumbTip ^ wz, 0.02f);                                      // in front of the palm
    EXPECT_GT(thumbTip ^ wx, (rig.restPosition(index) - wp) ^ wx);        // radial of the index
    EXPECT_NEAR((rig.restPosition(rig.tip(side, Finger::Thumb)) - rig.restPosition(rig.at({side, JointKind::Knuckle1, Finger::Thumb}))).length(),
                0.045f + 0.032f + 0.027f, 1e-5);
  }
  // Phalanges of the index.
  EXPECT_NEAR(rig.skeleton.joints[static_cast<std::size_t>(rig.at({Side::Right, JointKind::Knuckle1, Finger::Index}))].segmentLength, 0.040f, 1e-6);
  EXPECT_NEAR(rig.skeleton.joints[static_cast<std::size_t>(rig.at({Side::Right, JointKind::Knuckle2, Finger::Index}))].segmentLength, 0.024f, 1e-6);
  EXPECT_NEAR(rig.skeleton.joints[static_cast<std::size_t>(rig.at({Side::Right, JointKind::Knuckle3, Finger::Index}))].segmentLength, 0.020f, 1e-6);
}

TEST(Skeleton, LeftRestLayoutIsTheMirrorImageOfTheRight) {
  Rig rig;
  for (const skeleton::SkeletonJoint& joint : rig.skeleton.joints) {
    if (joint.name.rfind("RIGHT.", 0) != 0) continue;
    const int left = rig.skeleton.find("LEFT." + joint.name.substr(6));
    ASSERT_GE(left, 0) << joint.name;
    const Mat44f& l = rig.rest(left);
    EXPECT_EQ(position(l), Vec3f(-joint.restPosition.x, joint.restPosition.y, joint.restPosition.z)) << joint.name;
    const Vec3f x = row(joint.restFrame, 0), y = row(joint.restFrame, 1), z = row(joint.restFrame, 2);
    EXPECT_EQ(row(l, 0), Vec3f(x.x, -x.y, -x.z)) << joint.name << " x is axial";
    EXPECT_EQ(row(l, 1), Vec3f(-y.x, y.y, y.z)) << joint.name;
    EXPECT_EQ(row(l, 2), Vec3f(-z.x, z.y, z.z)) << joint.name;
    EXPECT_EQ(rig.skeleton.joints[static_cast<std::size_t>(left)].segmentLength, joint.segmentLength);
  }
}

TEST(Pose, SamplesEveryJointTrackInRadians) {
  const script::Program program = resolve(
      "FINGER23 RIGHT INDEX KNUCKLES2 1 1 1 30\n"
      "FINGER23 RIGHT INDEX KNUCKLES2 3 3 1 90\n"
      "SHOULDER LEFT TWISTING 1 1 1 -20\n"
      "FINGER1 RIGHT THUMB ABDUCTION 2 2 1 15\n"
      "WRIST LEFT PIVOT 1 1 1 40\n"
      "ELBOW RIGHT FLEXION 1 3 1 45\n");
  const anim::Timeline timeline(program);
  anim::Pose pose;
  pose.joints[5].flexion = 123;  // overwritten
  anim::samplePose(program, timeline, 1.0, pose);
  const float deg = kPi / 180;
  const JointRef indexK2{Side::Right, JointKind::Knuckle2, Finger::Index};
  const JointRef leftShoulder{Side::Left, JointKind::Shoulder};
  const JointRef thumbK1{Side::Right, JointKind::Knuckle1, Finger::Thumb};
  const JointRef rightElbow{Side::Right, JointKind::Elbow};
  EXPECT_NEAR(pose[indexK2].flexion, 30 * deg, 1e-6);
  EXPECT_NEAR(pose[leftShoulder].twisting, -20 * deg, 1e-6);
  EXPECT_NEAR(pose[thumbK1].abduction, 15 * deg, 1e-6);
  EXPECT_EQ(pose[thumbK1].pivot, 0.0f);
  EXPECT_NEAR(pose[(JointRef{Side::Left, JointKind::Wrist})].pivot, 40 * deg, 1e-6);
  EXPECT_NEAR(pose[rightElbow].flexion, 45 * deg, 1e-6);
  EXPECT_EQ(pose.joints[5].flexion, 0.0f);
  int nonZero = 0;
  for (const anim::JointAngles& a : pose.joints) nonZero += (a.flexion != 0) + (a.pivot != 0) + (a.twisting != 0) + (a.abduction != 0);
  EXPECT_EQ(nonZero, 5);

  anim::samplePose(program, timeline, 3.0, pose);
  EXPECT_NEAR(pose[indexK2].flexion, 90 * deg, 1e-6);
  anim::samplePose(program, timeline, 2.25, pose);
  const script::Track* track = program.findTrack("RIGHT.INDEX.KNUCKLES2.FLEXION");
  ASSERT_NE(track, nullptr);
  const double expected = timeline.evaluate(*track, 2.25);
  EXPECT_GT(expected, 30);
  EXPECT_LT(expected, 90);
  EXPECT_NEAR(pose[indexK2].flexion, expected * kPi / 180, 1e-6);

  // A Program without joints (not resolved) gives the rest pose.
  anim::samplePose(script::Program{}, anim::Timeline(script::Program{}), 0.0, pose);
  for (const anim::JointAngles& a : pose.joints) EXPECT_EQ(a.flexion + a.pivot + a.twisting + a.abduction, 0.0f);
}
