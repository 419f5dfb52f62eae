// Forward kinematics (LocalToWorldJob): the rest pose, bone lengths and orthonormal frames in any
// pose, flexion, abduction and twisting, left mirroring right, the actor's transform, AXIS
// overrides, Validate, and a scripted pose end to end.
#include "anim/pose.h"
#include "anim/timeline.h"
#include "skeleton/forward_kinematics.h"
#include "skeleton/skeleton.h"
#include "skeleton_test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace hf;
using namespace hf::skeleton::testing;
using script::Dof;
using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

TEST(ForwardKinematics, RestPoseReproducesTheRestFrames) {
  Rig rig;
  const std::vector<Mat44f> frames = rig.run();
  for (std::size_t i = 0; i < rig.skeleton.size(); ++i) {
    const skeleton::SkeletonJoint& joint = rig.skeleton.joints[i];
    expectFramesNear(frames[i], joint.restFrame, 1e-6f, joint.name);
    expectNear(position(frames[i]), joint.restPosition, 1e-6f, joint.name);
    EXPECT_EQ(rig.vertical[i], 0.0f) << joint.name;
  }
}

TEST(ForwardKinematics, BoneLengthsAreKeptInRandomPoses) {
  Rig rig;
  std::mt19937 rng(1988);
  for (int trial = 0; trial < 50; ++trial) {
    rig.pose = randomPose(rng);
    const std::vector<Mat44f> frames = rig.run();
    for (std::size_t i = 1; i < rig.skeleton.size(); ++i) {
      const skeleton::SkeletonJoint& joint = rig.skeleton.joints[i];
      const std::size_t parent = static_cast<std::size_t>(joint.parent);
      const float rest = (joint.restPosition - rig.skeleton.joints[parent].restPosition).length();
      const float posed = (position(frames[i]) - position(frames[parent])).length();
      EXPECT_NEAR(posed, rest, 2e-6) << joint.name << " trial " << trial;
    }
    // The segment leaving each animated joint is its posed y, of the rest length.
    for (std::size_t i = 1; i < rig.skeleton.size(); ++i) {
      const skeleton::SkeletonJoint& joint = rig.skeleton.joints[i];
      const int child = rig.skeleton.firstChild(static_cast<int>(i));
      if (joint.scriptJoint < 0 || child < 0 || script::jointAt(joint.scriptJoint).kind == JointKind::Wrist) continue;
      const Vec3f segment = position(frames[static_cast<std::size_t>(child)]) - position(frames[i]);
      expectNear(segment, row(frames[i], 1) * joint.segmentLength, 2e-6f, joint.name + " segment along posed y");
    }
  }
}

TEST(ForwardKinematics, FramesStayOrthonormal) {
  Rig rig;
  std::mt19937 rng(7);
  for (int trial = 0; trial < 30; ++trial) {
    rig.pose = randomPose(rng);
    const Mat44f actor = skeleton::actorTransform(resolve("ACTOR ORIENTATION " + std::to_string(trial * 37 % 360) + " " +
                                                          std::to_string(trial * 11 % 90 - 45) + " " + std::to_string(trial * 23 % 180 - 90) +
                                                          "\nACTOR POSITION 1.5 0 -2\n"));
    const std::vector<Mat44f> frames = rig.run(actor);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const std::string& name = rig.skeleton.joints[i].name;
      const Vec3f x = row(frames[i], 0), y = row(frames[i], 1), z = row(frames[i], 2);
      EXPECT_NEAR(x.length(), 1, 2e-6) << name;
      EXPECT_NEAR(y.length(), 1, 2e-6) << name;
      EXPECT_NEAR(z.length(), 1, 2e-6) << name;
      EXPECT_NEAR(x ^ y, 0, 2e-6) << name;
      EXPECT_NEAR(y ^ z, 0, 2e-6) << name;
      EXPECT_NEAR(z ^ x, 0, 2e-6) << name;
      expectNear(x % y, z, 3e-6f, name + " right-handed");
      EXPECT_EQ(frames[i][0][3], 0.0f);
      EXPECT_EQ(frames[i][1][3], 0.0f);
      EXPECT_EQ(frames[i][2][3], 0.0f);
      EXPECT_EQ(frames[i][3][3], 1.0f);
      EXPECT_TRUE(std::isfinite(rig.vertical[i])) << name;
    }
  }
}

TEST(ForwardKinematics, PositiveFlexionOfEveryFingerJointCurlsTowardThePalm) {
  std::mt19937 rng(42);
  for (Side side : kSides)
    for (Finger finger : kFingersAll)
      for (JointKind kind : kKnuckles) {
        const JointRef ref{side, kind, finger};
        const std::string name = script::jointName(ref);
        const float limit = radians(static_cast<float>(script::defaultLimit(ref, Dof::Flexion)));
        for (int arm = 0; arm < 2; ++arm) {  // the arm at rest, then in a random pose
          Rig rig;
          if (arm == 1)
            for (JointKind k : {JointKind::Shoulder, JointKind::Elbow, JointKind::Wrist}) {
              const anim::Pose random = randomPose(rng);
              rig.angles({side, k}) = random[JointRef{side, k}];
            }
          const std::vector<Mat44f> before = rig.run();
          const int tip = rig.tip(side, finger);
          const int joint = rig.at(ref);
          const int wrist = rig.at({side, JointKind::Wrist});
          const Vec3f palm = row(before[static_cast<std::size_t>(wrist)], 2);
          for (float flexion : {radians(10.0f), radians(45.0f), limit}) {
            rig.angles(ref).flexion = flexion;
            const std::vector<Mat44f> after = rig.run();
            const Vec3f moved = position(after[static_cast<std::size_t>(tip)]) - position(before[static_cast<std::size_t>(tip)]);
            EXPECT_GT(moved ^ palm, 1e-3f) << name << " flexion " << degrees(flexion) << " arm " << arm;
            // The joint itself and the wrist stay put.
            expectNear(position(after[static_cast<std::size_t>(joint)]), position(before[static_cast<std::size_t>(joint)]), 1e-6f, name);
            expectFramesNear(after[static_cast<std::size_t>(wrist)], before[static_cast<std::size_t>(wrist)], 1e-6f, name + " wrist");
          }
          // Negative flexion (hyperextension) goes the other way.
          rig.angles(ref).flexion = radians(-10.0f);
          const std::vector<Mat44f> back = rig.run();
          EXPECT_LT((position(back[static_cast<std::size_t>(tip)]) - position(before[static_cast<std::size_t>(tip)])) ^ palm, 0.0f) << name;
        }
      }
}

TEST(ForwardKinematics, FlexionRotatesTheDistalSegmentAboutTheFlexionAxis) {
  Rig rig;
  const JointRef ref{Side::Right, JointKind::Knuckle2, Finger::Index};
  const int k2 = rig.at(ref), k3 = rig.at({Side::Right, JointKind::Knuckle3, Finger::Index});
  rig.angles(ref).flexion = radians(90.0f);
  const std::vector<Mat44f> frames = rig.run();
  const float length = rig.skeleton.joints[static_cast<std::size_t>(k2)].segmentLength;
  // At 90 degrees the middle phalanx points along the rest palm side z.
  expectNear(position(frames[static_cast<std::size_t>(k3)]), rig.restPosition(k2) + row(rig.rest(k2), 2) * length, 1e-6f, "K3");
  expectNear(row(frames[static_cast<std::size_t>(k2)], 0), row(rig.rest(k2), 0), 1e-6f, "x unchanged by flexion");
  expectNear(row(frames[static_cast<std::size_t>(k2)], 1), row(rig.rest(k2), 2), 1e-6f, "y turned to z");
}

TEST(ForwardKinematics, AbductionMovesAFingerSideways) {
  for (Side side : kSides)
    for (Finger finger : kFingersAll) {
      const JointRef ref{side, JointKind::Knuckle1, finger};
      const std::string name = script::jointName(ref);
      Rig rig;
      const std::vector<Mat44f> before = rig.run();
      const int joint = rig.at(ref), tip = rig.tip(side, finger);
      const int wrist = rig.at({side, JointKind::Wrist});
      const Vec3f palm = row(before[static_cast<std::size_t>(wrist)], 2);
      // Toward the thumb: the wrist's x on the right, -x on the left (x is an axial vector).
      const float mirror = side == Side::Right ? 1.0f : -1.0f;
      const Vec3f radial = row(before[static_cast<std::size_t>(wrist)], 0) * mirror;
      const Vec3f along = row(before[static_cast<std::size_t>(joint)], 1);
      for (float abduction : {radians(15.0f), radians(-15.0f)}) {
        rig.angles(ref) = {0, 0, 0, abduction};
        const std::vector<Mat44f> after = rig.run();
        const Vec3f moved = position(after[static_cast<std::size_t>(tip)]) - position(before[static_cast<std::size_t>(tip)]);
        ASSERT_GT(moved.length(), 1e-3f) << name;
        if (finger == Finger::Thumb) {
          // The thumb turns about its own pad normal: sideways of its own flexion plane.
          const Vec3f pad = row(before[static_cast<std::size_t>(joint)], 2), axis = row(before[static_cast<std::size_t>(joint)], 0);
          EXPECT_NEAR(moved ^ pad, 0, 1e-6) << name;
          EXPECT_GT(std::abs(moved ^ axis), 0.98f * moved.length()) << name;
          EXPECT_LT((moved ^ axis) * abduction * mirror, 0.0f) << name << ": positive abduction moves toward -x (right), +x (left)";
          continue;
        }
        // Perpendicular to the finger and to the palm normal.
        const Vec3f sideways = (palm % along).normalized();
        EXPECT_NEAR(moved ^ palm, 0, 1e-6) << name << " stays in the palm's plane";
        EXPECT_GT(std::abs(moved ^ sideways), 0.98f * moved.length()) << name;
        EXPECT_LT((moved ^ radial) * abduction, 0.0f) << name << ": positive abduction is ulnar (toward the pinky)";
      }
    }
}

TEST(ForwardKinematics, AbductionTurnsTheFlexionAxis) {
  Rig rig;
  const JointRef ref{Side::Right, JointKind::Knuckle1, Finger::Index};
  const int k1 = rig.at(ref), k2 = rig.at({Side::Right, JointKind::Knuckle2, Finger::Index});
  const float flexion = radians(60.0f), abduction = radians(20.0f);
  rig.angles(ref) = {flexion, 0, 0, abduction};
  const std::vector<Mat44f> frames = rig.run();
  const Vec3f x = row(rig.rest(k1), 0), y = row(rig.rest(k1), 1), z = row(rig.rest(k1), 2);
  // The posed flexion axis is the rest axis turned about z by the abduction.
  expectNear(row(frames[static_cast<std::size_t>(k1)], 0), x * std::cos(abduction) + y * std::sin(abduction), 1e-6f, "abducted axis");
  // The segment: flexed about the abducted axis.
  const Vec3f segment = x * (-std::cos(flexion) * std::sin(abduction)) + y * (std::cos(flexion) * std::cos(abduction)) + z * std::sin(flexion);
  const float length = rig.skeleton.joints[static_cast<std::size_t>(k1)].segmentLength;
  expectNear(position(frames[static_cast<std::size_t>(k2)]), rig.restPosition(k1) + segment * length, 1e-6f, "K2");
  expectNear(row(frames[static_cast<std::size_t>(k1)], 1), segment, 1e-6f, "posed y");
}

TEST(ForwardKinematics, ElbowTwistingRotatesTheHandRigidlyAboutTheForearm) {
  for (Side side : kSides) {
    Rig rig;
    std::mt19937 rng(side == Side::Left ? 3 : 4);
    // A random hand pose below the wrist, the arm at rest.
    const anim::Pose random = randomPose(rng);
    for (int i = 0; i < script::kJointCount; ++i) {
      const JointRef ref = script::jointAt(i);
      if (ref.side == side && static_cast<int>(ref.kind) >= static_cast<int>(JointKind::Wrist)) rig.pose.joints[static_cast<std::size_t>(i)] = random.joints[static_cast<std::size_t>(i)];
    }
    const std::vector<Mat44f> before = rig.run();
    const int elbow = rig.at({side, JointKind::Elbow}), wrist = rig.at({side, JointKind::Wrist});
    const Vec3f e = position(before[static_cast<std::size_t>(elbow)]);
    const Vec3f axis = (position(before[static_cast<std::size_t>(wrist)]) - e).normalized();
    const float twist = radians(60.0f);
    rig.angles({side, JointKind::Elbow}).twisting = twist;
    const std::vector<Mat44f> after = rig.run();
    // Right-handed about the forearm on the right; the mirror image (left-handed) on the left.
    const float expectedAngle = side == Side::Right ? twist : -twist;
    expectNear(position(after[static_cast<std::size_t>(wrist)]), position(before[static_cast<std::size_t>(wrist)]), 1e-6f, "the wrist stays put");
    int moved = 0;
    for (std::size_t i = 0; i < rig.skeleton.size(); ++i) {
      const std::string& name = rig.skeleton.joints[i].name;
      if (!isUnder(rig.skeleton, static_cast<int>(i), wrist)) {
        if (static_cast<int>(i) != elbow) expectFramesNear(after[i], before[i], 1e-6f, name + " unaffected");
        continue;
      }
      ++moved;
      expectNear(position(after[i]), e + rotate(position(before[i]) - e, axis, expectedAngle), 2e-6f, name + " position");
      for (int r = 0; r < 3; ++r) expectNear(row(after[i], r), rotate(row(before[i], r), axis, expectedAngle), 2e-6f, name + " axis");
    }
    EXPECT_EQ(moved, 1 + 5 * 4);
    // The forearm itself keeps its direction; the palm turns forward (supination) for a positive twist.
    expectNear(row(after[static_cast<std::size_t>(elbow)], 1), axis, 1e-6f, "forearm");
    Rig plain;
    plain.angles({side, JointKind::Elbow}).twisting = twist;
    const std::vector<Mat44f> supinated = plain.run();
    EXPECT_GT(row(supinated[static_cast<std::size_t>(wrist)], 2).z, 0.5f) << "palm forward";
  }
}

TEST(ForwardKinematics, LeftMirrorsRightForTheSameAngles) {
  Rig rig;
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 30; ++trial) {
    const anim::Pose random = randomPose(rng);
    for (int i = 0; i < script::kJointCount; ++i) {
      const JointRef ref = script::jointAt(i);
      if (ref.side == Side::Right) {
        rig.pose[ref] = random[ref];
        rig.pose[mirrorRef(ref)] = random[ref];
      }
    }
    const std::vector<Mat44f> frames = rig.run();
    for (std::size_t i = 0; i < rig.skeleton.size(); ++i) {
      const std::string& name = rig.skeleton.joints[i].name;
      if (name.rfind("RIGHT.", 0) != 0) continue;
      const int left = rig.skeleton.find("LEFT." + name.substr(6));
      ASSERT_GE(left, 0);
      const Mat44f& r = frames[i];
      const Mat44f& l = frames[static_cast<std::size_t>(left)];
      const Vec3f p = position(r), x = row(r, 0), y = row(r, 1), z = row(r, 2);
      expectNear(position(l), Vec3f(-p.x, p.y, p.z), 1e-6f, name + " position");
      expectNear(row(l, 0), Vec3f(x.x, -x.y, -x.z), 1e-6f, name + " x (axial)");
      expectNear(row(l, 1), Vec3f(-y.x, y.y, y.z), 1e-6f, name + " y");
      expectNear(row(l, 2), Vec3f(-z.x, z.y, z.z), 1e-6f, name + " z");
      EXPECT_NEAR(rig.vertical[static_cast<std::size_t>(left)], rig.vertical[i], 1e-6) << name;
    }
  }
}

TEST(ForwardKinematics, ActorTransformMovesEveryFrameRigidly) {
  const script::Program program = resolve("ACTOR POSITION 0.5 -0.25 2\nACTOR ORIENTATION 35 -20 10\n");
  const Mat44f actor = skeleton::actorTransform(program);
  Rig rig(program);
  std::mt19937 rng(99);
  rig.pose = randomPose(rng);
  const std::vector<Mat44f> local = rig.run();
  const std::vector<Mat44f> world = rig.run(actor);
  for (std::size_t i = 0; i < world.size(); ++i) expectFramesNear(world[i], local[i] * actor, 2e-6f, rig.skeleton.joints[i].name);
  // The rotation is rigid and proper.
  EXPECT_NEAR(actor.determinant(), 1.0f, 1e-6);
  expectNear(transformPoint(actor, Vec3f(0, 0, 0)), Vec3f(0.5f, -0.25f, 2), 1e-6f, "position");
}

TEST(ForwardKinematics, ActorOrientationIsRollPitchThenYaw) {
  auto transform = [](const std::string& orientation) { return skeleton::actorTransform(resolve("ACTOR ORIENTATION " + orientation + "\n")); };
  EXPECT_EQ(skeleton::actorTransform(script::Program{}), Mat44f());
  expectNear(transformDirection(transform("90 0 0"), Vec3f(0, 0, 1)), Vec3f(1, 0, 0), 1e-6f, "yaw turns the facing +Z toward +X");
  expectNear(transformDirection(transform("0 90 0"), Vec3f(0, 1, 0)), Vec3f(0, 0, 1), 1e-6f, "pitch about X");
  expectNear(transformDirection(transform("0 0 90"), Vec3f(1, 0, 0)), Vec3f(0, 1, 0), 1e-6f, "roll about Z");
  // Roll first: +X rolls to +Y, which yaw leaves alone (yaw first would take +X to -Z, which roll keeps).
  expectNear(transformDirection(transform("90 0 90"), Vec3f(1, 0, 0)), Vec3f(0, 1, 0), 1e-6f, "roll before yaw");
  // Pitch before yaw: +Y pitches to +Z, then yaws to +X.
  expectNear(transformDirection(transform("90 90 0"), Vec3f(0, 1, 0)), Vec3f(1, 0, 0), 1e-6f, "pitch before yaw");
  // Rotation before translation.
  const Mat44f m = skeleton::actorTransform(resolve("ACTOR ORIENTATION 90 0 0\nACTOR POSITION 1 2 3\n"));
  expectNear(transformPoint(m, Vec3f(0, 0, 1)), Vec3f(2, 2, 3), 1e-6f, "then the translation");
  // The actor's root frame is the actor transform.
  Rig rig;
  EXPECT_EQ(rig.run(m)[0], m);
}

TEST(ForwardKinematics, AnglesWithoutADegreeOfFreedomAreIgnored) {
  Rig rig;
  const std::vector<Mat44f> rest = rig.run();
  for (Side side : kSides) {
    rig.angles({side, JointKind::Elbow}).pivot = 1.0f;
    rig.angles({side, JointKind::Elbow}).abduction = 1.0f;
    rig.angles({side, JointKind::Wrist}).twisting = 1.0f;
    for (Finger finger : kFingersAll) {
      rig.angles({side, JointKind::Knuckle1, finger}).twisting = 0.5f;
      rig.angles({side, JointKind::Knuckle2, finger}) = {0, 0.5f, 0.5f, 0.5f};
      rig.angles({side, JointKind::Knuckle3, finger}) = {0, -0.5f, 0.25f, -0.5f};
    }
  }
  const std::vector<Mat44f> frames = rig.run();
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(frames[i], rest[i]) << rig.skeleton.joints[i].name;
}

TEST(ForwardKinematics, ShoulderAndElbowFlexionRaiseTheArmForward) {
  for (Side side : kSides) {
    const std::string name(script::kSideNames[static_cast<int>(side)]);
    Rig rig;
    const int shoulder = rig.at({side, JointKind::Shoulder}), elbow = rig.at({side, JointKind::Elbow}), wrist = rig.at({side, JointKind::Wrist});
    const Vec3f s = rig.restPosition(shoulder);
    rig.angles({side, JointKind::Shoulder}).flexion = radians(90.0f);
    std::vector<Mat44f> frames = rig.run();
    expectNear(position(frames[static_cast<std::size_t>(elbow)]), s + Vec3f(0, 0, 0.30f), 1e-6f, name + " elbow in front");
    expectNear(position(frames[static_cast<std::size_t>(wrist)]), s + Vec3f(0, 0, 0.56f), 1e-6f, name + " wrist in front");

    rig.pose = anim::Pose{};
    rig.angles({side, JointKind::Elbow}).flexion = radians(90.0f);
    frames = rig.run();
    const Vec3f e = rig.restPosition(elbow);
    expectNear(position(frames[static_cast<std::size_t>(elbow)]), e, 1e-6f, name + " elbow stays");
    expectNear(position(frames[static_cast<std::size_t>(wrist)]), e + Vec3f(0, 0, 0.26f), 1e-6f, name + " forearm forward");

    // Negative shoulder abduction lifts the arm sideways, away from the body, on both sides.
    rig.pose = anim::Pose{};
    rig.angles({side, JointKind::Shoulder}).abduction = radians(-90.0f);
    frames = rig.run();
    const float outward = side == Side::Right ? -1.0f : 1.0f;
    expectNear(position(frames[static_cast<std::size_t>(elbow)]), s + Vec3f(outward * 0.30f, 0, 0), 1e-6f, name + " abduction");
  }
}

TEST(ForwardKinematics, AxisOverrideChangesTheFlexionPlane) {
  const JointRef ref{Side::Right, JointKind::Knuckle2, Finger::Index};
  Rig plain;
  Rig custom(resolve("JOINT RIGHT INDEX KNUCKLES2 AXIS 1 0 0\nJOINT LEFT WRIST AXIS 0 1 1\nJOINT RIGHT ELBOW AXIS 0 -2 0\n"));
  const int joint = custom.at(ref);
  const Vec3f y = row(plain.rest(joint), 1);
  // x is the given axis made perpendicular to the segment; y is kept.
  expectNear(row(custom.rest(joint), 0), (Vec3f(1, 0, 0) - y * (Vec3f(1, 0, 0) ^ y)).normalized(), 1e-6f, "overridden x");
  expectNear(row(custom.rest(joint), 1), y, 1e-6f, "y kept");
  expectNear(row(custom.rest(joint), 0) % y, row(custom.rest(joint), 2), 1e-6f, "z = x cross y");
  // Not perpendicular to the segment: projected. The left wrist's y is -Y, so 0 1 1 gives +Z,
  // the opposite of its default (-Z): its flexion now bends the hand dorsally.
  const int leftWrist = custom.at({Side::Left, JointKind::Wrist});
  expectNear(row(plain.rest(leftWrist), 0), Vec3f(0, 0, -1), 1e-6f, "default left wrist axis");
  expectNear(row(custom.rest(leftWrist), 0), Vec3f(0, 0, 1), 1e-6f, "projected override");
  // Along the segment: no flexion plane, the default is kept.
  const int elbow = custom.at({Side::Right, JointKind::Elbow});
  EXPECT_EQ(custom.rest(elbow), plain.rest(elbow));
  // Nothing else changes.
  for (std::size_t i = 0; i < plain.skeleton.size(); ++i) {
    EXPECT_EQ(custom.skeleton.joints[i].restPosition, plain.skeleton.joints[i].restPosition);
    if (static_cast<int>(i) != joint && static_cast<int>(i) != leftWrist) {
      EXPECT_EQ(custom.skeleton.joints[i].restFrame, plain.skeleton.joints[i].restFrame) << plain.skeleton.joints[i].name;
    }
  }

  // Flexing: the default curls toward the palm; the override swings the finger sideways, in the
  // plane normal to the new axis.
  const int tip = plain.tip(Side::Right, Finger::Index);
  const Vec3f palm = row(plain.rest(plain.at({Side::Right, JointKind::Wrist})), 2);
  const Vec3f restTip = plain.restPosition(tip);
  plain.angles(ref).flexion = custom.angles(ref).flexion = radians(45.0f);
  const Vec3f plainMove = position(plain.run()[static_cast<std::size_t>(tip)]) - restTip;
  const Vec3f customMove = position(custom.run()[static_cast<std::size_t>(tip)]) - restTip;
  EXPECT_GT(plainMove ^ palm, 0.01f);
  EXPECT_NEAR(customMove ^ row(custom.rest(joint), 0), 0, 1e-6) << "in the plane normal to the new axis";
  EXPECT_NEAR(customMove ^ palm, 0, 1e-6);
  EXPECT_GT(customMove.length(), 0.01f);
  // The overridden left wrist now bends the hand toward its back (its palm faces -X, its back +X).
  custom.pose = anim::Pose{};
  custom.angles({Side::Left, JointKind::Wrist}).flexion = radians(30.0f);
  const Vec3f leftPalm = row(plain.rest(leftWrist), 2);
  const int leftTip = custom.tip(Side::Left, Finger::Middle);
  EXPECT_LT((position(custom.run()[static_cast<std::size_t>(leftTip)]) - custom.restPosition(leftTip)) ^ leftPalm, -0.01f);
}

TEST(ForwardKinematics, ValidateRejectsBadInputs) {
  Rig rig;
  const std::size_t n = rig.skeleton.size();
  std::vector<Mat44f> frames(n + 1, Mat44f(2.0f));
  std::vector<float> vertical(n + 1, 7.0f);
  skeleton::LocalToWorldJob job;
  EXPECT_FALSE(job.Validate());
  EXPECT_FALSE(job.Run());
  job.skeleton = &rig.skeleton;
  job.worldFrames = std::span<Mat44f>(frames.data(), n);
  EXPECT_FALSE(job.Validate()) << "no pose";
  job.pose = &rig.pose;
  EXPECT_TRUE(job.Validate()) << "verticalFlexion may be empty";
  job.worldFrames = std::span<Mat44f>(frames.data(), n - 1);
  EXPECT_FALSE(job.Validate()) << "too few frames";
  job.worldFrames = std::span<Mat44f>(frames.data(), n + 1);
  EXPECT_FALSE(job.Validate()) << "too many frames";
  job.worldFrames = std::span<Mat44f>(frames.data(), n);
  job.verticalFlexion = std::span<float>(vertical.data(), n - 1);
  EXPECT_FALSE(job.Validate()) << "wrong verticalFlexion size";
  EXPECT_FALSE(job.Run());
  for (const Mat44f& m : frames) EXPECT_EQ(m, Mat44f(2.0f)) << "nothing written";
  job.verticalFlexion = std::span<float>(vertical.data(), n);
  EXPECT_TRUE(job.Validate());

  skeleton::Skeleton broken = rig.skeleton;
  broken.joints[5].parent = 10;  // a child before its parent
  job.skeleton = &broken;
  EXPECT_FALSE(job.Validate());
  broken = rig.skeleton;
  broken.joints[5].scriptJoint = script::kJointCount;
  EXPECT_FALSE(job.Validate());

  job.skeleton = &rig.skeleton;
  EXPECT_TRUE(job.Run());
  EXPECT_EQ(vertical[n], 7.0f) << "nothing past the span";
  EXPECT_EQ(frames[n], Mat44f(2.0f));
}

TEST(ForwardKinematics, ScriptedPoseEndToEnd) {
  const script::Program program = resolve("FINGER23 RIGHT INDEX KNUCKLES2 1 1 1 90\nSHOULDER RIGHT FLEXION 1 1 1 90\n");
  const anim::Timeline timeline(program);
  Rig rig(program);
  anim::samplePose(program, timeline, 1.0, rig.pose);
  const std::vector<Mat44f> frames = rig.run(skeleton::actorTransform(program));
  const int elbow = rig.at({Side::Right, JointKind::Elbow});
  expectNear(position(frames[static_cast<std::size_t>(elbow)]), Vec3f(-0.19f, 1.45f, 0.30f), 1e-6f, "arm raised forward");
  const int k2 = rig.at({Side::Right, JointKind::Knuckle2, Finger::Index});
  EXPECT_NEAR(rig.vertical[static_cast<std::size_t>(k2)], kPi / 2, 1e-6);
  // The index's middle phalanx, bent 90 degrees, points along the (posed) palm normal.
  const int k3 = rig.at({Side::Right, JointKind::Knuckle3, Finger::Index});
  const Vec3f segment = (position(frames[static_cast<std::size_t>(k3)]) - position(frames[static_cast<std::size_t>(k2)])).normalized();
  expectNear(segment, row(frames[static_cast<std::size_t>(rig.at({Side::Right, JointKind::Wrist}))], 2), 1e-5f, "curled into the palm");
}
