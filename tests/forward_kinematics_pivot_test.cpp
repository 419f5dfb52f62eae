// Forward kinematics of the paper's PIVOT (which turns the flexion plane), of our ABDUCTION (the
// pivot as it was applied before) and of the vertical flexion the paper projects from them.
#include "anim/pose.h"
#include "skeleton/forward_kinematics.h"
#include "skeleton/skeleton.h"
#include "skeleton_test_support.h"

#include <gtest/gtest.h>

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
