// What the skeleton-stage tests (skeleton_test, forward_kinematics_test,
// forward_kinematics_pivot_test) share: a script resolved from text, a Rig (the default skeleton, a
// pose and one forward-kinematics run), random poses within the limits, and frame comparisons.
#pragma once

#include "anim/pose.h"
#include "script/parser.h"
#include "script/resolve.h"
#include "skeleton/forward_kinematics.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <random>
#include <string>
#include <vector>

namespace hf::skeleton::testing {

using script::Dof;
using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

inline constexpr Side kSides[] = {Side::Left, Side::Right};
inline constexpr Finger kFingersAll[] = {Finger::Thumb, Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky};
inline constexpr JointKind kKnuckles[] = {JointKind::Knuckle1, JointKind::Knuckle2, JointKind::Knuckle3};

inline script::Program resolve(const std::string& text) {
  static script::SourceManager sources;  // FileLocs in the Program point into it
  script::Diagnostics diagnostics;
  const script::SourceFile& file = sources.addText("skeleton.hf", text);
  script::Program program = script::resolveCommands(script::parseCommands(file, diagnostics), "skeleton.hf", diagnostics);
  EXPECT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources);
  return program;
}

inline Vec3f row(const Mat44f& m, int i) { return Vec3f(m[i][0], m[i][1], m[i][2]); }
inline Vec3f position(const Mat44f& m) { return row(m, 3); }

inline void expectNear(const Vec3f& a, const Vec3f& b, float tolerance, const std::string& what) {
  EXPECT_LE((a - b).length(), tolerance) << what << ": (" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x << ", "
                                         << b.y << ", " << b.z << ")";
}

inline void expectFramesNear(const Mat44f& a, const Mat44f& b, float tolerance, const std::string& what) {
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) EXPECT_NEAR(a[i][j], b[i][j], tolerance) << what << " [" << i << "][" << j << "]";
}

// Right-handed rotation of v by `angle` about the unit axis u (Rodrigues).
inline Vec3f rotate(const Vec3f& v, const Vec3f& u, float angle) {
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
inline anim::Pose randomPose(std::mt19937& rng) {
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

inline JointRef mirrorRef(JointRef ref) {
  ref.side = ref.side == Side::Left ? Side::Right : Side::Left;
  return ref;
}

// Is `joint` `ancestor` or below it?
inline bool isUnder(const skeleton::Skeleton& skeleton, int joint, int ancestor) {
  for (int j = joint; j >= 0; j = skeleton.joints[static_cast<std::size_t>(j)].parent)
    if (j == ancestor) return true;
  return false;
}

inline std::string nameOf(const Rig& rig, int joint) { return rig.skeleton.joints[static_cast<std::size_t>(joint)].name; }

}  // namespace hf::skeleton::testing
