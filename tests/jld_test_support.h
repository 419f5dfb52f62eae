// What the JLD-stage tests of the default hand (jld_inbetween_test, jld_rounding_test) share: one
// forward-kinematics run of the default skeleton, its world frames and vertical flexions, as
// bindJld and JldPoseJob take them.
#pragma once

#include "anim/pose.h"
#include "core/math.h"
#include "skeleton/forward_kinematics.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>

#include <vector>

namespace hf::jld::testing {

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

}  // namespace hf::jld::testing
