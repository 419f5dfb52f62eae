// What the JLD-stage tests of the default hand share: one forward-kinematics run of the default
// skeleton (its world frames and vertical flexions, as bindJld and JldPoseJob take them), and the
// right default hand bound with JLD, which each test extends with the bindings it checks.
#pragma once

#include "anim/pose.h"
#include "core/math.h"
#include "core/parallel_for.h"
#include "hand/procedural_hand.h"
#include "jld/jld.h"
#include "jld/metrics.h"
#include "script_test_support.h"
#include "skeleton/forward_kinematics.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace hf::jld::testing {

// Every joint (KNUCKLES1, 2 and 3) of the right hand's `fingers` (a bit per finger, thumb first)
// flexed by `degrees`, as docs/scripts/skin_fingers.hf bends them.
inline anim::Pose everyKnuckleAt(float degrees, unsigned fingers = 31) {
  anim::Pose p;
  for (int f = 0; f < 5; ++f) {
    if (!(fingers >> f & 1)) continue;
    for (int k = 0; k < 3; ++k)
      p[{script::Side::Right, static_cast<script::JointKind>(static_cast<int>(script::JointKind::Knuckle1) + k), static_cast<script::Finger>(f)}]
          .flexion = radians(degrees);
  }
  return p;
}

struct Frames {
  std::vector<Mat44f> world;   // one per skeleton joint
  std::vector<float> vertical;  // their vertical flexions
};

// The pose's frames with the actor at the origin (a failed run is a test failure).
inline Frames forwardKinematics(const skeleton::Skeleton& skeleton, const anim::Pose& pose) {
  Frames f{std::vector<Mat44f>(skeleton.size()), std::vector<float>(skeleton.size())};
  skeleton::LocalToWorldJob fk{&skeleton, &pose, Mat44f(), f.world, f.vertical};
  EXPECT_TRUE(fk.Run());
  return f;
}

// The right default hand built at `cellSize` (metres: 0.003 is DETAIL 3, 0.006 DETAIL 6) from a
// script of `settings` (JOINT lines and the like; "" for the language's defaults), bound with JLD
// at rest.
struct BoundDefaultHand {
  script::Program program;
  skeleton::Skeleton skeleton;
  hand::HandModel model;
  Frames initial;  // the rest pose's frames
  JldBinding binding;

  explicit BoundDefaultHand(float cellSize, const std::string& settings = "") {
    auto parsed = script::testing::parse(settings);
    EXPECT_EQ(parsed->diagnostics.errorCount(), 0) << parsed->messages();
    program = parsed->program;
    skeleton = skeleton::buildDefaultSkeleton(program);
    hand::HandModelOptions options;
    options.cellSize = cellSize;
    model = hand::buildDefaultHand(skeleton, script::Side::Right, options);
    initial = forwardKinematics(skeleton, anim::Pose{});
    binding = bindJld(skeleton, script::Side::Right, jointParameters(skeleton, program), initial.world, initial.vertical, rest());
  }
  const std::vector<Vec3f>& rest() const { return model.skin.positions; }
  int joint(script::JointKind kind, script::Finger finger = script::Finger::Index) const {
    return skeleton.jointOf({script::Side::Right, kind, finger});
  }
  // JLD's per-pose quantities (with the basis samples unless `samples` is false).
  JldPose poseOf(const anim::Pose& pose, bool samples = true) const {
    const Frames f = forwardKinematics(skeleton, pose);
    JldPose out = allocatePose(binding, samples);
    EXPECT_TRUE((JldPoseJob{&skeleton, &binding, &pose, f.world, f.vertical, &out}.Run()));
    return out;
  }
  // JLD's positions for the pose.
  std::vector<Vec3f> jld(const anim::Pose& pose, ParallelFor parallelFor = nullptr) const {
    const JldPose p = poseOf(pose);
    std::vector<Vec3f> out(rest().size());
    std::vector<float> scratch(JldDeformJob::scratchSize(binding));
    EXPECT_TRUE((JldDeformJob{&binding, &p, rest(), out, scratch, parallelFor}.Run()));
    return out;
  }
  // Per triangle: the digit (0 thumb .. 4 pinky) it belongs to, or 5 for the palm and the arm.
  std::vector<std::uint8_t> digitOfTriangles() const {
    std::vector<std::uint8_t> digitOf(model.skin.indices.size() / 3, 5);
    for (int f = 0; f < 5; ++f) {
      const std::vector<std::uint8_t> mask =
          fingerTriangles(skeleton, script::Side::Right, static_cast<script::Finger>(f), rest(), model.skin.indices);
      for (std::size_t t = 0; t < mask.size(); ++t)
        if (mask[t]) digitOf[t] = static_cast<std::uint8_t>(f);
    }
    return digitOf;
  }
};

}  // namespace hf::jld::testing
