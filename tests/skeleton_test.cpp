// The skeleton stage: the default rest layout, AXIS overrides, sampling a Pose and forward kinematics.
#include "anim/pose.h"
#include "anim/timeline.h"
#include "script/parser.h"
#include "script/resolve.h"
#include "skeleton/forward_kinematics.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace hf;
using script::Dof;
using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

namespace {

constexpr Side kSides[] = {Side::Left, Side::Right};
constexpr Finger kFingersAll[] = {Finger::Thumb, Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky};
constexpr JointKind kKnuckles[] = {JointKind::Knuckle1, JointKind::Knuckle2, JointKind::Knuckle3};

script::Program resolve(const std::string& text) {
  static script::SourceManager sources;  // FileLocs in the Program point into it
  script::Diagnostics diagnostics;
  const script::SourceFile& file = sources.addText("skeleton.hf", text);
  script::Program program = script::resolveCommands(script::parseCommands(file, diagnostics), "skeleton.hf", diagnostics);
  EXPECT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources);
  return program;
}

Vec3f row(const Mat44f& m, int i) { return Vec3f(m[i][0], m[i][1], m[i][2]); }
Vec3f position(const Mat44f& m) { return row(m, 3); }

void expectNear(const Vec3f& a, const Vec3f& b, float tolerance, const std::string& what) {
  EXPECT_LE((a - b).length(), tolerance) << what << ": (" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x << ", "
                                         << b.y << ", " << b.z << ")";
}

void expectFramesNear(const Mat44f& a, const Mat44f& b, float tolerance, const std::string& what) {
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_NEAR(a[i][j], b[i][j], tolerance) << what << " [" << i << "][" << j << "]";
}

// Right-handed rotation of v by `angle` about the unit axis u (Rodrigues).
Vec3f rotate(const Vec3f& v, const Vec3f& u, float angle) {
  const float c = std::cos(angle), s = std::sin(angle);
  return v * c + (u % v) * s + u * ((u ^ v) * (1 - c));
}

// A skeleton, a pose and the output arrays of one forward-kinematics run.
struct Rig {
  explicit Rig(const script::Program& p = script::Program{}) : program(p), skeleton(skeleton::buildDefaultSkeleton(program)) {
    frames.resize(skeleton.size());
    vertical.resize(skeleton.size());
  }
  std::vector<Mat44f> run(const Mat44f& actor = Mat44f()) {
    skeleton::LocalToWorldJob job;
    job.skeleton = &skeleton;
    job.pose = &pose;
    job.actor = actor;
    job.worldFrames = frames;
    job.verticalFlexion = vertical;
    EXPECT_TRUE(job.Validate());
    EXPECT_TRUE(job.Run());
    return frames;
  }
  int at(const JointRef& ref) const { return skeleton.jointOf(ref); }
  int tip(Side side, Finger finger) const { return skeleton.tipOf(side, finger); }
  anim::JointAngles& angles(const JointRef& ref) { return pose[ref]; }
  const Mat44f& rest(int joint) const { return skeleton.joints[static_cast<std::size_t>(joint)].restFrame; }
  Vec3f restPosition(int joint) const { return skeleton.joints[static_cast<std::size_t>(joint)].restPosition; }

  script::Program program;
  skeleton::Skeleton skeleton;
  anim::Pose pose;
  std::vector<Mat44f> frames;
  std::vector<float> vertical;
};

// Every angle of every joint uniformly within its default limits.
anim::Pose randomPose(std::mt19937& rng) {
  anim::Pose pose;
  for (int i = 0; i < script::kJointCount; ++i) {
    const JointRef ref = script::jointAt(i);
    for (int d = 0; d < script::kDofCount; ++d) {
      const Dof dof = static_cast<Dof>(d);
      if (!script::hasDof(ref.kind, dof)) continue;
      const float limit = radians(static_cast<float>(script::defaultLimit(ref, dof)));
      anim::angle(pose.joints[static_cast<std::size_t>(i)], dof) = std::uniform_real_distribution<float>(-limit, limit)(rng);
    }
  }
  return pose;
}

JointRef mirrorRef(JointRef ref) {
  ref.side = ref.side == Side::Left ? Side::Right : Side::Left;
  return ref;
}

// Is `joint` `ancestor` or below it?
bool isUnder(const skeleton::Skeleton& skeleton, int joint, int ancestor) {
  for (int j = joint; j >= 0; j = skeleton.joints[static_cast<std::size_t>(j)].parent)
    if (j == ancestor) return true;
  return false;
}

std::string nameOf(const Rig& rig, int joint) { return rig.skeleton.joints[static_cast<std::size_t>(joint)].name; }

}  // namespace

// ---- Layout ---------------------------------------------------------------------------------------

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

// ---- Sampling a pose ------------------------------------------------------------------------------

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

// ---- Forward kinematics ---------------------------------------------------------------------------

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

namespace {

// The joints with the paper's PIVOT (and our ABDUCTION): both shoulders, wrists and KNUCKLES1.
std::vector<JointRef> pivotJoints() {
  std::vector<JointRef> out;
  for (int i = 0; i < script::kJointCount; ++i)
    if (script::hasDof(script::jointAt(i).kind, Dof::Pivot)) out.push_back(script::jointAt(i));
  return out;
}

}  // namespace

TEST(ForwardKinematics, PivotWithoutFlexionMovesNothing) {
  ASSERT_EQ(pivotJoints().size(), 2u * (2 + 5));
  for (const JointRef& ref : pivotJoints()) {
    const std::string name = script::jointName(ref);
    Rig rig;
    // Other angles of the joint stay (twisting on the shoulder, abduction): only the pivot changes.
    const float twisting = script::hasDof(ref.kind, Dof::Twisting) ? 0.6f : 0.0f;
    rig.angles(ref) = {0, 0, twisting, radians(10.0f)};
    const std::vector<Mat44f> without = rig.run();
    const std::vector<float> verticalWithout = rig.vertical;
    for (float pivot : {90.0f, -90.0f, 45.0f, -30.0f, 170.0f}) {
      rig.angles(ref).pivot = radians(pivot);
      const std::vector<Mat44f> with = rig.run();
      for (std::size_t i = 0; i < with.size(); ++i) {
        expectFramesNear(with[i], without[i], 1e-6f, name + " pivot " + std::to_string(pivot) + ": " + rig.skeleton.joints[i].name);
        EXPECT_NEAR(rig.vertical[i], verticalWithout[i], 1e-6) << name << " pivot " << pivot;
      }
    }
  }
}

TEST(ForwardKinematics, PivotNinetyMakesTheFlexionLateral) {
  for (const JointRef& ref : pivotJoints()) {
    const std::string name = script::jointName(ref);
    Rig rig;
    const std::vector<Mat44f> rest = rig.run();
    const int joint = rig.at(ref);
    const Vec3f j = rig.restPosition(joint), x = row(rig.rest(joint), 0), y = row(rig.rest(joint), 1), z = row(rig.rest(joint), 2);
    const float length = rig.skeleton.joints[static_cast<std::size_t>(joint)].segmentLength;
    // The flexion axis turned about the segment by 90 toward z: z on the right; on the left, which
    // applies the pivot mirrored, -z. Positive flexion then bends toward -x (right), +x (left).
    const float mirror = ref.side == Side::Right ? 1.0f : -1.0f;
    for (float degreesOfFlexion : {30.0f, 60.0f, 90.0f, -20.0f}) {
      const float flexion = radians(degreesOfFlexion);
      rig.angles(ref) = {flexion, radians(90.0f), 0, 0};
      const std::vector<Mat44f> frames = rig.run();
      const std::string what = name + " flexion " + std::to_string(degreesOfFlexion);
      // The end of the segment, in closed form from the joint's rest frame: bent sideways by f,
      // in the plane of x and y, none of it toward z.
      const Vec3f end = j + (y * std::cos(flexion) - x * (mirror * std::sin(flexion))) * length;
      expectNear(position(frames[static_cast<std::size_t>(joint)]) + row(frames[static_cast<std::size_t>(joint)], 1) * length, end, 2e-6f, what + " segment end");
      // Everything below the joint turns rigidly about that axis through the joint by f.
      const Vec3f axis = z * mirror;
      int moved = 0;
      for (std::size_t i = 0; i < rig.skeleton.size(); ++i) {
        if (static_cast<int>(i) == joint || !isUnder(rig.skeleton, static_cast<int>(i), joint)) continue;
        ++moved;
        const std::string& under = rig.skeleton.joints[i].name;
        expectNear(position(frames[i]), j + rotate(position(rest[i]) - j, axis, flexion), 2e-6f, what + ": " + under);
        for (int r = 0; r < 3; ++r) expectNear(row(frames[i], r), rotate(row(rest[i], r), axis, flexion), 2e-6f, what + ": " + under + " axis");
      }
      EXPECT_GE(moved, 3) << what;
      // A lateral bend (under 90) has no vertical component.
      EXPECT_NEAR(rig.vertical[static_cast<std::size_t>(joint)], 0.0f, 1e-6) << what;
    }
  }
}

TEST(ForwardKinematics, VerticalFlexionIsThePapersProjection) {
  // (pivot, flexion, abduction, twisting) in degrees.
  const float cases[][4] = {{0, 40, 0, 0},   {30, 40, 0, 0},   {45, 60, 0, 0},    {60, 80, 0, 0},    {-45, 60, 0, 0},
                            {90, 30, 0, 0},  {20, -20, 0, 0},  {-70, 100, 0, 0},  {45, 60, 0, 35},   {30, 50, 15, 0},
                            {-60, 70, -20, 25}};
  for (const JointRef& ref : pivotJoints()) {
    const std::string name = script::jointName(ref);
    const float mirror = ref.side == Side::Right ? 1.0f : -1.0f;
    const bool twists = script::hasDof(ref.kind, Dof::Twisting);
    for (const auto& c : cases) {
      if (c[3] != 0 && !twists) continue;
      Rig rig;
      const int joint = rig.at(ref);
      const Vec3f x = row(rig.rest(joint), 0), y = row(rig.rest(joint), 1), z = row(rig.rest(joint), 2);
      const float pivot = radians(c[0]), flexion = radians(c[1]), abduction = radians(c[2]), twisting = radians(c[3]);
      rig.angles(ref) = {flexion, pivot, twisting, abduction};
      const std::vector<Mat44f> frames = rig.run();
      const std::string what = name + " pivot " + std::to_string(c[0]) + " flexion " + std::to_string(c[1]) + " abduction " + std::to_string(c[2]);
      // The construction, step by step in the rest axes: abduction turns the joint about z; the
      // pivot turns the (abducted) flexion axis about the (abducted) segment toward z; the flexion
      // turns the segment about it; twisting turns the segment about itself, which moves it not.
      const Vec3f xa = rotate(x, z, mirror * abduction), ya = rotate(y, z, mirror * abduction);
      const Vec3f axis = rotate(xa, ya * -1.0f, mirror * pivot);
      const Vec3f segment = rotate(ya, axis, flexion);
      expectNear(row(frames[static_cast<std::size_t>(joint)], 1), segment, 2e-6f, what + " segment");
      // "The angle of the projection of the final segment in the plane normal to the flexion axis
      // (pivot angle = 0)": project onto the plane normal to the rest x, measure from y toward z.
      const Vec3f projected = segment - x * (segment ^ x);
      float expected = std::atan2(projected ^ z, projected ^ y);
      if (expected < -kPi / 2) expected += 2 * kPi;
      EXPECT_NEAR(rig.vertical[static_cast<std::size_t>(joint)], expected, 2e-6) << what;
      if (c[2] == 0) {  // and the closed form without abduction
        EXPECT_NEAR(rig.vertical[static_cast<std::size_t>(joint)], std::atan2(std::sin(flexion) * std::cos(pivot), std::cos(flexion)), 2e-6) << what;
      }
    }
  }
  // The figure docs/language.md and docs/jld.md quote: flexion 60 at pivot 45 reads 50.8.
  EXPECT_NEAR(degrees(std::atan2(std::sin(radians(60.0f)) * std::cos(radians(45.0f)), std::cos(radians(60.0f)))), 50.77f, 0.01f);
}

// Before the paper's PIVOT, that angle was applied as Rot_y(twisting) * Rot_x(flexion) *
// Rot_z(pivot); ABDUCTION is that rotation. The old chain, written out here: the same bits.
TEST(ForwardKinematics, AbductionIsExactlyThePivotOfBefore) {
  using M = Imath::M44d;
  auto rotX = [](double a) { const double c = std::cos(a), s = std::sin(a); return M(1, 0, 0, 0, 0, c, s, 0, 0, -s, c, 0, 0, 0, 0, 1); };
  auto rotY = [](double a) { const double c = std::cos(a), s = std::sin(a); return M(c, 0, -s, 0, 0, 1, 0, 0, s, 0, c, 0, 0, 0, 0, 1); };
  auto rotZ = [](double a) { const double c = std::cos(a), s = std::sin(a); return M(c, s, 0, 0, -s, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1); };
  auto toD = [](const Mat44f& m) { M out; for (int i = 0; i < 4; ++i) for (int j = 0; j < 4; ++j) out[i][j] = m[i][j]; return out; };
  auto toF = [](const M& m) { Mat44f out; for (int i = 0; i < 4; ++i) for (int j = 0; j < 4; ++j) out[i][j] = static_cast<float>(m[i][j]); return out; };
  Rig rig;
  std::mt19937 rng(18);
  for (int trial = 0; trial < 20; ++trial) {
    rig.pose = randomPose(rng);
    for (anim::JointAngles& a : rig.pose.joints) a.pivot = 0;
    const std::vector<Mat44f> frames = rig.run();
    std::vector<Mat44f> old(rig.skeleton.size());
    for (std::size_t i = 0; i < rig.skeleton.size(); ++i) {
      const skeleton::SkeletonJoint& joint = rig.skeleton.joints[i];
      M local = toD(joint.restFrame);
      if (joint.parent >= 0) local = local * toD(rig.skeleton.joints[static_cast<std::size_t>(joint.parent)].restFrame).inverse();
      if (joint.scriptJoint >= 0) {
        const JointRef ref = script::jointAt(joint.scriptJoint);
        const anim::JointAngles& a = rig.pose.joints[static_cast<std::size_t>(joint.scriptJoint)];
        const double sign = ref.side == Side::Left ? -1.0 : 1.0;
        const double flexion = script::hasDof(ref.kind, Dof::Flexion) ? a.flexion : 0.0;
        const double oldPivot = script::hasDof(ref.kind, Dof::Abduction) ? sign * a.abduction : 0.0;
        const double twisting = script::hasDof(ref.kind, Dof::Twisting) ? sign * a.twisting : 0.0;
        local = rotY(twisting) * rotX(flexion) * rotZ(oldPivot) * local;
      }
      old[i] = toF(local * (joint.parent >= 0 ? toD(old[static_cast<std::size_t>(joint.parent)]) : M()));
      EXPECT_EQ(frames[i], old[i]) << joint.name << " trial " << trial;
    }
  }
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

TEST(ForwardKinematics, VerticalFlexionIsTheFlexionWithoutPivotOrAbductionAndNeverNaN) {
  for (int i = 0; i < script::kJointCount; ++i) {
    const JointRef ref = script::jointAt(i);
    const std::string name = script::jointName(ref);
    const float limit = radians(static_cast<float>(script::defaultLimit(ref, Dof::Flexion)));
    Rig rig;
    const int joint = rig.at(ref);
    for (float flexion : {0.4f, limit, -0.3f}) {
      rig.pose = anim::Pose{};
      rig.angles(ref).flexion = flexion;
      if (script::hasDof(ref.kind, Dof::Twisting)) rig.angles(ref).twisting = 0.7f;  // no effect on it
      rig.run();
      EXPECT_NEAR(rig.vertical[static_cast<std::size_t>(joint)], flexion, 1e-6) << name;
      for (std::size_t j = 0; j < rig.vertical.size(); ++j)
        if (static_cast<int>(j) != joint) {
          EXPECT_EQ(rig.vertical[j], 0.0f) << name << " leaks to " << rig.skeleton.joints[j].name;
        }
    }
    if (!script::hasDof(ref.kind, Dof::Abduction)) continue;
    // Abduction 90: finite, and the projected angle; with no flexion the segment lies along the
    // rest flexion axis, which has no vertical component.
    for (float flexion : {limit, 0.0f, radians(180.0f)}) {
      rig.angles(ref) = {flexion, 0, 0, radians(90.0f)};
      rig.run();
      const float v = rig.vertical[static_cast<std::size_t>(joint)];
      EXPECT_TRUE(std::isfinite(v)) << name;
      EXPECT_GE(v, -kPi / 2) << name;
      EXPECT_LT(v, 1.5f * kPi) << name;
      if (flexion == 0.0f || flexion == radians(180.0f)) {
        EXPECT_NEAR(v, 0, 1e-6) << name << " segment along the rest flexion axis";
      } else {
        EXPECT_NEAR(v, kPi / 2, 1e-6) << name << " flexion " << degrees(flexion);
      }
    }
    const float flexion = radians(40.0f), abduction = radians(30.0f);
    rig.angles(ref) = {flexion, 0, 0, abduction};
    rig.run();
    EXPECT_NEAR(rig.vertical[static_cast<std::size_t>(joint)], std::atan2(std::sin(flexion), std::cos(flexion) * std::cos(abduction)), 1e-6) << name;
    // Pivot 90 folded to 180, and everything at once: finite.
    for (const anim::JointAngles& extreme : {anim::JointAngles{radians(180.0f), radians(90.0f), 0, 0},
                                             anim::JointAngles{radians(180.0f), radians(-90.0f), 0.7f, radians(90.0f)}}) {
      rig.angles(ref) = extreme;
      const std::vector<Mat44f> frames = rig.run();
      const float v = rig.vertical[static_cast<std::size_t>(joint)];
      EXPECT_TRUE(std::isfinite(v)) << name;
      EXPECT_GE(v, -kPi / 2) << name;
      EXPECT_LT(v, 1.5f * kPi) << name;
      for (const Mat44f& m : frames)
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 4; ++c) ASSERT_TRUE(std::isfinite(m[r][c])) << name;
    }
  }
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
