// The fingers' volume under JLD (jld/volume_restore.h): issue 21's acceptance, every finger within
// 5 % of its rest volume with all its joints at 90 and at 110 degrees, at DETAIL 3 and 6
// (docs/scripts/skin_fingers.hf as check --mesh measures it); the restoring moves nothing at rest
// nor on a straight or volume-keeping finger, only the back of a bent finger away from the nail,
// adds no self-intersecting pair, gives the same bits for any thread count; bad input refused.
#include "core/tbb_parallel_for.h"
#include "jld/finger_contact.h"
#include "jld/jld.h"
#include "jld/palm_contact.h"
#include "jld/volume_restore.h"
#include "jld_test_support.h"
#include "mesh/mesh_analysis.h"
#include "skin_measure_support.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

using jld::testing::Frames;
using jld::testing::everyKnuckleAt;
using jld::testing::forwardKinematics;


// The right default hand at DETAIL 6, bound with JLD, both contacts and the volume restoring, as a
// shot binds it.
struct Hand : jld::testing::BoundDefaultHand {
  jld::FingerContactBinding fingers = jld::bindFingerContact(skeleton, Side::Right, rest());
  jld::PalmContactBinding palm = jld::bindPalmContact(skeleton, Side::Right, rest(), model.skin.indices);
  jld::VolumeRestoreBinding volume =
      jld::bindVolumeRestore(skeleton, Side::Right, binding, initial.world, rest(), model.skin.indices);

  Hand() : BoundDefaultHand(0.006f) {}
  // JLD and the contacts: what the restoring gets in a shot.
  std::vector<Vec3f> beforeRestoring(const anim::Pose& pose) const {
    const Frames frames = forwardKinematics(skeleton, pose);
    std::vector<Vec3f> out = jld(pose);
    EXPECT_TRUE((jld::FingerContactJob{&fingers, frames.world, out}.Run()));
    EXPECT_TRUE((jld::PalmContactJob{&palm, frames.world, out}.Run()));
    return out;
  }
  // The restoring over `positions`, with each finger's change before it.
  std::vector<float> restore(const anim::Pose& pose, std::vector<Vec3f>& positions, ParallelFor parallelFor = nullptr) const {
    const jld::JldPose p = poseOf(pose, false);
    std::vector<float> scratch(volume.scratchSize()), change(volume.fingers.size()), push(volume.fingers.size());
    EXPECT_TRUE((jld::VolumeRestoreJob{&volume, &p, positions, scratch, parallelFor, change, push}.Run()));
    return change;
  }
  // Each finger's change as the restoring measures it, without moving anything (a copy restored).
  std::vector<float> changeOf(const anim::Pose& pose, const std::vector<Vec3f>& positions) const {
    std::vector<Vec3f> copy = positions;
    return restore(pose, copy);
  }
};

const Hand& boundHand() {
  static const Hand h;
  return h;
}

// Issue 21's acceptance, as check --mesh measures it: docs/scripts/skin_fingers.hf (every joint of
// every finger at 90, frame 1, and 110 degrees, frame 2) at DETAIL 3 and 6, every finger within 5 %
// of its rest volume under JLD. Before the restoring, at DETAIL 6 and 110 degrees: the ring finger
// -5.2 %, the pinky -7.2 %; now all within 1 % (the dead band).
TEST(FingerVolume, EveryFingerWithinFivePercentAt90And110AtDetail3And6) {
  test::TempDir dir;
  for (const char* detail : {"3", "6"}) {
    const auto frames = test::measureSourceScript(dir, "docs/scripts/skin_fingers.hf", detail, "JLD", {1, 2});
    ASSERT_EQ(frames.size(), 2u);
    for (int frame : {1, 2}) {
      const std::vector<shot::RegionMeasure>& regions = frames[static_cast<std::size_t>(frame - 1)];
      int fingers = 0;
      for (const shot::RegionMeasure& r : regions) {
        if (!r.wholeFinger) continue;
        ++fingers;
        EXPECT_LE(std::abs(r.volumeChange), 0.05) << r.label << ", DETAIL " << detail << ", frame " << frame;
        // A loss is given back down to twice the dead band (a gain, the rounding's, is kept).
        EXPECT_GE(r.volumeChange, -2.0 * jld::kVolumeDeadBand - 1e-3) << r.label << ", DETAIL " << detail << ", frame " << frame;
      }
      EXPECT_EQ(fingers, 5);
    }
  }
}

TEST(FingerVolume, TheRestPoseAndStraightFingersMoveNothing) {
  const Hand& h = boundHand();
  ASSERT_EQ(h.volume.fingers.size(), 5u);
  std::vector<Vec3f> rest = h.beforeRestoring(anim::Pose{});
  const std::vector<Vec3f> restIn = rest;
  const std::vector<float> change = h.restore(anim::Pose{}, rest);
  EXPECT_EQ(rest, restIn);  // bit for bit
  for (float c : change) EXPECT_NEAR(c, 0.0f, 1e-5f);
  // Only the pinky bent to 110: it loses volume and gets it back; the four others stay exactly put.
  const anim::Pose pinky = everyKnuckleAt(110, 1u << 4);
  std::vector<Vec3f> positions = h.beforeRestoring(pinky);
  const std::vector<Vec3f> before = positions;
  const std::vector<float> lost = h.restore(pinky, positions);
  EXPECT_LT(lost[4], -2.0f * jld::kVolumeDeadBand);
  const std::vector<float> after = h.changeOf(pinky, positions);
  EXPECT_NEAR(after[4], -2.0f * jld::kVolumeDeadBand, 2e-3f);
  std::size_t moved = 0;
  for (std::size_t v = 0; v < positions.size(); ++v) {
    if (positions[v] == before[v]) continue;
    ++moved;
    EXPECT_TRUE(std::binary_search(h.volume.fingers[4].vertices.begin(), h.volume.fingers[4].vertices.end(), v)) << v;
  }
  EXPECT_GT(moved, 20u);
}

TEST(FingerVolume, AFingerThatKeepsItsVolumeIsLeftAsItIs) {
  // At 45 degrees the index gains a little (the rounding's round knuckles): nothing to give back.
  const Hand& h = boundHand();
  const anim::Pose index = everyKnuckleAt(45, 1u << 1);
  std::vector<Vec3f> positions = h.beforeRestoring(index);
  const std::vector<Vec3f> before = positions;
  const std::vector<float> change = h.restore(index, positions);
  EXPECT_GT(change[1], -jld::kVolumeDeadBand);
  EXPECT_EQ(positions, before);
}

TEST(FingerVolume, OnlyTheBackOfTheFingerMovesAwayFromTheNailAndAddsNoPair) {
  const Hand& h = boundHand();
  const anim::Pose all = everyKnuckleAt(110);
  std::vector<Vec3f> positions = h.beforeRestoring(all);
  const std::vector<Vec3f> before = positions;
  h.restore(all, positions);
  const jld::SegmentSet& set = h.binding.segments;
  float largest = 0;
  std::size_t moved = 0;
  for (std::size_t v = 0; v < positions.size(); ++v) {
    const float d = (positions[v] - before[v]).length();
    if (d == 0) continue;
    ++moved;
    largest = std::max(largest, d);
    const jld::Influence& own = h.binding.influences[h.binding.offsets[v]];
    EXPECT_FALSE(own.palmSide) << v;
    EXPECT_GT(own.coords.y, 0.5f * std::hypot(own.coords.y, own.coords.z)) << v;  // within 60 degrees of the back's midline
    // Not on the distal phalanx past a quarter of it (the nail from 30 %).
    if (set.segments[own.segment].endsAtTip) {
      EXPECT_LT(own.ratio, 0.25f) << v;
    }
  }
  EXPECT_GT(moved, 100u);
  EXPECT_LT(largest, 0.0015f);  // a fraction of a millimetre to a millimetre
  // Every finger within the dead band's reach of its rest volume, and no new crossing.
  for (float c : h.changeOf(all, positions)) EXPECT_GE(c, -2.0f * jld::kVolumeDeadBand - 1e-3f);
  EXPECT_LE(mesh::selfIntersectingPairList(positions, h.model.skin.indices, 0.006).size(),
            mesh::selfIntersectingPairList(before, h.model.skin.indices, 0.006).size());
}

TEST(FingerVolume, SameResultForAnyThreadCount) {
  const Hand& h = boundHand();
  const anim::Pose all = everyKnuckleAt(110);
  const std::vector<Vec3f> deformed = h.beforeRestoring(all);
  std::vector<Vec3f> serial = deformed;
  h.restore(all, serial);
  for (int threads : {1, 2, 3}) {
    tbb::task_arena arena(threads);
    std::vector<Vec3f> parallel = deformed;
    arena.execute([&] { h.restore(all, parallel, tbbParallelFor); });
    EXPECT_EQ(parallel, serial) << threads << " threads";
  }
}

TEST(FingerVolume, TheShareToGiveBack) {
  constexpr float b = jld::kVolumeDeadBand;
  EXPECT_EQ(jld::restoreShare(0.0f), 0.0f);
  EXPECT_EQ(jld::restoreShare(-0.1f), 0.0f);  // a gain is kept
  EXPECT_EQ(jld::restoreShare(b), 0.0f);
  EXPECT_EQ(jld::restoreShare(std::numeric_limits<float>::quiet_NaN()), 0.0f);
  EXPECT_NEAR(jld::restoreShare(3.0f * b), b, 1e-7f);  // continuous where the two pieces meet
  EXPECT_NEAR(jld::restoreShare(3.0f * b + 1e-4f) - jld::restoreShare(3.0f * b), 1e-4f, 1e-6f);  // slope 1 there
  EXPECT_NEAR(jld::restoreShare(0.07f), 0.07f - 2.0f * b, 1e-7f);
}

TEST(FingerVolume, BadInputIsRefused) {
  const Hand& h = boundHand();
  const jld::JldPose pose = h.poseOf(anim::Pose{}, false);
  std::vector<Vec3f> positions = h.rest();
  std::vector<float> scratch(h.volume.scratchSize()), five(5), four(4);
  EXPECT_TRUE((jld::VolumeRestoreJob{&h.volume, &pose, positions, scratch}.Run()));
  EXPECT_FALSE((jld::VolumeRestoreJob{nullptr, &pose, positions, scratch}.Run()));
  EXPECT_FALSE((jld::VolumeRestoreJob{&h.volume, nullptr, positions, scratch}.Run()));
  std::vector<Vec3f> tooFew(positions.begin(), positions.begin() + 100);
  EXPECT_FALSE((jld::VolumeRestoreJob{&h.volume, &pose, tooFew, scratch}.Run()));
  std::vector<float> shortScratch(scratch.size() - 1);
  EXPECT_FALSE((jld::VolumeRestoreJob{&h.volume, &pose, positions, shortScratch}.Run()));
  EXPECT_FALSE((jld::VolumeRestoreJob{&h.volume, &pose, positions, scratch, nullptr, four}.Run()));
  EXPECT_FALSE((jld::VolumeRestoreJob{&h.volume, &pose, positions, scratch, nullptr, five, four}.Run()));
  jld::JldPose noJoints;
  EXPECT_FALSE((jld::VolumeRestoreJob{&h.volume, &noJoints, positions, scratch}.Run()));
  // Binding: an index past the skin, a ragged index list or positions the JLD binding does not fit
  // give no finger (nothing to restore).
  std::vector<std::uint32_t> bad = h.model.skin.indices;
  bad[7] = static_cast<std::uint32_t>(positions.size());
  EXPECT_TRUE(jld::bindVolumeRestore(h.skeleton, Side::Right, h.binding, h.initial.world, h.rest(), bad).fingers.empty());
  bad = h.model.skin.indices;
  bad.pop_back();
  EXPECT_TRUE(jld::bindVolumeRestore(h.skeleton, Side::Right, h.binding, h.initial.world, h.rest(), bad).fingers.empty());
  EXPECT_TRUE(jld::bindVolumeRestore(h.skeleton, Side::Right, h.binding, h.initial.world, tooFew, h.model.skin.indices).fingers.empty());
  EXPECT_TRUE(jld::bindVolumeRestore(h.skeleton, Side::Right, h.binding, {}, h.rest(), h.model.skin.indices).fingers.empty());
  // An empty binding: its job does nothing and succeeds on an empty skin.
  const jld::VolumeRestoreBinding none;
  EXPECT_TRUE((jld::VolumeRestoreJob{&none, &pose, {}, {}}.Run()));
}

}  // namespace
