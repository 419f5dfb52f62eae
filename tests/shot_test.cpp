// The shot stage: a resolved script's hands, objects and solvers assembled per frame. Here: any
// number of hands, each side independent of the other.
#include "temp_dir.h"
#include "shot/shot.h"
#include "grasp/attachment.h"
#include "script/resolve.h"
#include "skeleton/forward_kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

namespace {

using hf::Vec3f;
using hf::shot::Shot;

// A scratch directory for the scripts, removed afterwards.
using hf::test::TempDir;

const std::string kRightGlb = std::string(HF_SOURCE_DIR) + "/scenes/webxr-generic-hand/right.glb";

// The hands' skins of `script` at `frame`, in Shot::hands() order (LEFT before RIGHT).
std::vector<std::vector<Vec3f>> handsAt(const TempDir& dir, const std::string& script, int frame) {
  const std::unique_ptr<hf::shot::LoadedShot> loaded = hf::shot::loadShot(dir.write("shot.hf", script).string());
  EXPECT_FALSE(loaded->diagnostics.hasErrors());
  EXPECT_TRUE(loaded->shot);
  std::vector<std::vector<Vec3f>> skins;
  if (!loaded->shot) return skins;
  loaded->shot->prepareFrame(frame);
  for (const Shot::HandView& hand : loaded->shot->hands()) skins.emplace_back(hand.positions.begin(), hand.positions.end());
  return skins;
}

float largestMove(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
  float largest = 0;
  for (std::size_t v = 0; v < a.size(); ++v) largest = std::max(largest, (a[v] - b[v]).length());
  return largest;
}

// Each side posed differently; the script's DEFORM and the right hand's kind vary.
std::string twoHands(const std::string& deform, const std::string& rightHand, bool left = true, bool right = true) {
  std::string s = "DEFORM " + deform + "\n";
  if (right) s += "HAND RIGHT " + rightHand + "\n";
  if (left) s += "HAND LEFT DEFAULT DETAIL 8\n";
  s += "SHOULDER RIGHT FLEXION 1 1 1 0\nSHOULDER RIGHT FLEXION 2 2 1 60\nFINGER1 RIGHT INDEX FLEXION 2 2 1 50\n"
       "SHOULDER LEFT FLEXION 1 1 1 0\nSHOULDER LEFT FLEXION 2 2 1 30\nELBOW LEFT FLEXION 2 2 1 70\n"
       "FINGER23 LEFT MIDDLE KNUCKLES2 2 2 1 80\n";
  return s;
}

}  // namespace

// Both hands in one shot, under every DEFORM, default and glTF: each is posed as it would be
// alone (the same bits), and moves from its rest. The cause of the old failure lived here: a
// surface kept a pointer to its rest mesh inside the hand, which moved when the second hand was
// added, so the first hand's deformation saw an empty mesh.
TEST(Shot, TwoHandsArePosedEachAsItWouldBeAlone) {
  TempDir dir;
  for (const char* deform : {"JLD", "LBS", "RIGID"}) {
    for (const std::string& rightHand : {std::string("DEFAULT DETAIL 8"), kRightGlb}) {
      SCOPED_TRACE(std::string(deform) + " " + rightHand);
      const auto both = handsAt(dir, twoHands(deform, rightHand), 48);
      const auto leftAlone = handsAt(dir, twoHands(deform, rightHand, true, false), 48);
      const auto rightAlone = handsAt(dir, twoHands(deform, rightHand, false, true), 48);
      const auto bothAtRest = handsAt(dir, twoHands(deform, rightHand), 24);
      ASSERT_EQ(both.size(), 2u);
      ASSERT_EQ(leftAlone.size(), 1u);
      ASSERT_EQ(rightAlone.size(), 1u);
      ASSERT_EQ(bothAtRest.size(), 2u);
      EXPECT_EQ(both[0], leftAlone[0]);   // LEFT first
      EXPECT_EQ(both[1], rightAlone[0]);
      EXPECT_GT(largestMove(both[0], bothAtRest[0]), 0.05f);  // the left arm was raised and bent
      EXPECT_GT(largestMove(both[1], bothAtRest[1]), 0.05f);
    }
  }
}

// The sides are mirror images: the same pose on both gives the default hands' mirrored surfaces
// (x -> -x, the same vertex numbers).
TEST(Shot, TwoDefaultHandsInTheSamePoseAreMirrorImages) {
  TempDir dir;
  std::string script = "HAND RIGHT DEFAULT DETAIL 8\nHAND LEFT DEFAULT DETAIL 8\n";
  for (const char* side : {"RIGHT", "LEFT"})
    script += std::string("SHOULDER ") + side + " FLEXION 1 1 1 40\nELBOW " + side + " FLEXION 1 1 1 60\nFINGER23 " + side +
              " INDEX KNUCKLES2 1 1 1 70\nWRIST " + side + " FLEXION 1 1 1 20\n";
  const auto hands = handsAt(dir, script, 24);
  ASSERT_EQ(hands.size(), 2u);
  ASSERT_EQ(hands[0].size(), hands[1].size());
  float worst = 0;
  for (std::size_t v = 0; v < hands[0].size(); ++v) {
    const Vec3f mirrored(-hands[1][v].x, hands[1][v].y, hands[1][v].z);
    worst = std::max(worst, (hands[0][v] - mirrored).length());
  }
  EXPECT_LT(worst, 1e-5f);
}

// scripts/handover.hf: the right index carries the baton from 1 s to 3 s, the left index from 3 s
// to 4.6 s. While held, the baton's pose relative to the holding joint is constant; at the
// hand-over instant it does not jump; before and after, it lies still.
TEST(Shot, TheHandOverKeepsTheBatonOnEachHoldingJointAndDoesNotJump) {
  const std::unique_ptr<hf::shot::LoadedShot> loaded = hf::shot::loadShot(std::string(HF_SOURCE_DIR) + "/scripts/handover.hf");
  ASSERT_FALSE(loaded->diagnostics.hasErrors());
  ASSERT_TRUE(loaded->shot);
  Shot& shot = *loaded->shot;
  const int baton = shot.program().findObject("BATON");
  ASSERT_GE(baton, 0);
  const int right = shot.skeleton().find("RIGHT.INDEX.KNUCKLES2"), left = shot.skeleton().find("LEFT.INDEX.KNUCKLES2");
  ASSERT_GE(right, 0);
  ASSERT_GE(left, 0);
  const double fps = shot.timeline().fps();
  ASSERT_EQ(fps, 24.0);
  // The baton's transform in a joint's frame at `frame`.
  auto relative = [&](int frame, int joint) {
    shot.prepareFrame(frame);
    return shot.objectTransforms()[static_cast<std::size_t>(baton)] * shot.worldFrames()[static_cast<std::size_t>(joint)].inverse();
  };
  auto worldAt = [&](int frame) {
    shot.prepareFrame(frame);
    return shot.objectTransforms()[static_cast<std::size_t>(baton)];
  };
  auto largestDifference = [](const hf::Mat44f& a, const hf::Mat44f& b) {
    float largest = 0;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) largest = std::max(largest, std::abs(a[r][c] - b[r][c]));
    return largest;
  };
  const hf::Mat44f heldByRight = relative(24, right);
  for (int frame = 25; frame <= 72; ++frame) EXPECT_LT(largestDifference(relative(frame, right), heldByRight), 1e-6f) << frame;
  const hf::Mat44f heldByLeft = relative(72, left);
  for (int frame = 73; frame <= 110; ++frame) EXPECT_LT(largestDifference(relative(frame, left), heldByLeft), 1e-6f) << frame;
  // Still before the pick-up and after the set-down (4.6 s is frame 110.4).
  const hf::Mat44f start = worldAt(0), end = worldAt(111);
  for (int frame : {1, 12, 24}) EXPECT_LT(largestDifference(worldAt(frame), start), 1e-6f) << frame;
  for (int frame : {120, 144}) EXPECT_LT(largestDifference(worldAt(frame), end), 1e-6f) << frame;
  // Continuous at the hand-over instant (3 s): just before it (held by the right) and just after it
  // (by the left), the baton is at the same place, to float precision.
  hf::grasp::PoseSampler sampler(shot.program(), shot.timeline(), shot.skeleton(), hf::skeleton::actorTransform(shot.program()));
  const std::vector<hf::grasp::ObjectMotion> motions = hf::grasp::planObjectMotions(shot.program(), sampler);
  const hf::grasp::ObjectMotion& motion = motions[static_cast<std::size_t>(baton)];
  ASSERT_EQ(motion.holds.size(), 2u);
  EXPECT_EQ(motion.holds[0].stop, 3.0);
  EXPECT_EQ(motion.holds[1].start, 3.0);
  auto at = [&](double time) { return hf::grasp::objectToWorldAt(motion, time, sampler.framesAt(time)); };
  EXPECT_LT(largestDifference(at(3.0 - 1e-6), at(3.0 + 1e-6)), 1e-6f);
  EXPECT_LT(largestDifference(at(3.0), motion.holds[0].released), 1e-6f);
  // And moved by the hand-over: picked up on the right, set down on the left.
  EXPECT_LT(start[3][0], -0.05f);
  EXPECT_GT(end[3][0], 0.05f);
}
