// The palm contact (jld/palm_contact.h) on the default hand under JLD: where a curled digit presses
// into the palm the palm's skin gives way out of the digit's; the closed fist of scripts/fist.hf
// then has no more self-intersecting pairs than LBS at any joint region (DETAIL 3); a skin that
// touches nothing is left exactly as it is; the same bits for any thread count; bad input refused.
#include "core/tbb_parallel_for.h"
#include "hand/procedural_hand.h"
#include "jld/finger_contact.h"
#include "jld/jld.h"
#include "jld/metrics.h"
#include "jld/palm_contact.h"
#include "jld_test_support.h"
#include "mesh/mesh_analysis.h"
#include "script_test_support.h"
#include "skin_measure_support.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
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

// The right default hand at DETAIL 6, bound with JLD, the finger contact and the palm contact.
struct Hand : jld::testing::BoundDefaultHand {
  jld::FingerContactBinding fingers = jld::bindFingerContact(skeleton, Side::Right, rest());
  jld::PalmContactBinding palm = jld::bindPalmContact(skeleton, Side::Right, rest(), model.skin.indices);
  std::vector<std::uint8_t> digitOf = digitOfTriangles();

  Hand() : BoundDefaultHand(0.006f) {}
  // JLD's positions for the pose with the finger contact, as the shot has them before the palm's.
  std::vector<Vec3f> deform(const anim::Pose& pose, Frames& frames) const {
    frames = forwardKinematics(skeleton, pose);
    std::vector<Vec3f> out = jld(pose);
    EXPECT_TRUE((jld::FingerContactJob{&fingers, frames.world, out}.Run()));
    return out;
  }
  // Crossing pairs of a digit's triangles with the palm and arm's.
  std::size_t pairsWithThePalm(const std::vector<Vec3f>& positions) const {
    std::size_t n = 0;
    for (const mesh::TrianglePair& p : mesh::selfIntersectingPairList(positions, model.skin.indices, 0.006))
      n += (digitOf[p.first] < 5) != (digitOf[p.second] < 5);
    return n;
  }
};

const Hand& boundHand() {
  static const Hand h;
  return h;
}

// Every finger of scripts/fist.hf's closed pose at every knuckle, the thumb tucked against the
// index as there (docs/scripts/skin_fingers.hf's 110 degrees: jld_test_support.h, everyKnuckleAt).
anim::Pose closedFist() {
  anim::Pose p;
  const float angles[5][3] = {{50, 20, 20}, {85, 105, 65}, {88, 105, 65}, {90, 105, 65}, {90, 100, 65}};
  for (int f = 0; f < 5; ++f)
    for (int k = 0; k < 3; ++k)
      p[{Side::Right, static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k), static_cast<Finger>(f)}].flexion = radians(angles[f][k]);
  p[{Side::Right, JointKind::Knuckle1, Finger::Thumb}].pivot = radians(-40.0f);
  return p;
}

}  // namespace

TEST(PalmContact, BindsTheMiddleAndDistalPhalangesAndThePalm) {
  const Hand& h = boundHand();
  // Two phalanges per finger and the thumb's two.
  ASSERT_EQ(h.palm.phalanges.size(), 10u);
  for (const jld::PalmContactBinding::Phalanx& p : h.palm.phalanges) {
    EXPECT_GT(p.skin.vertices.size(), 10u);
    EXPECT_TRUE(std::is_sorted(p.skin.vertices.begin(), p.skin.vertices.end()));
    for (float r : p.skin.reach) {
      EXPECT_GT(r, 0.0f);
      EXPECT_LE(r, 1.0f);
    }
  }
  EXPECT_GT(h.palm.palm.vertices.size(), 500u);
  for (float r : h.palm.palm.radius) EXPECT_GE(r, jld::kPalmContactMinRadius);
  // At rest no digit vertex that may move lies within a palm kernel: the first phalanges' palm side
  // and the thumb's base (in the thenar) take no part.
  for (const jld::PalmContactBinding::Phalanx& p : h.palm.phalanges)
    for (std::uint32_t v : p.skin.vertices)
      for (std::size_t k = 0; k < h.palm.palm.vertices.size(); ++k)
        ASSERT_GE((h.model.skin.positions[v] - h.model.skin.positions[h.palm.palm.vertices[k]]).length(), h.palm.palm.radius[k]);
}

TEST(PalmContact, ASkinThatTouchesNothingStaysExactlyAsItIs) {
  const Hand& h = boundHand();
  anim::Pose bent;
  bent[{Side::Right, JointKind::Knuckle2, Finger::Index}].flexion = radians(90.0f);
  for (const anim::Pose& pose : {anim::Pose{}, bent}) {
    Frames frames;
    const std::vector<Vec3f> deformed = h.deform(pose, frames);
    std::vector<Vec3f> positions = deformed;
    std::size_t moved = 99;
    ASSERT_TRUE((jld::PalmContactJob{&h.palm, frames.world, positions, nullptr, &moved}.Run()));
    EXPECT_EQ(moved, 0u);
    EXPECT_EQ(positions, deformed);
  }
}

TEST(PalmContact, ThePalmGivesWayWhereTheFistsFingertipsPress) {
  const Hand& h = boundHand();
  // At DETAIL 6 the fist's pairs with the palm are left as they were (73: the coarse web between
  // the ring and the pinky and the index's tip in the thumb web, below); at 110 degrees the ring's
  // and the pinky's tips press into the palm's skin.
  for (const bool fist : {true, false}) {
    Frames frames;
    const std::vector<Vec3f> deformed = h.deform(fist ? closedFist() : everyKnuckleAt(110.0f), frames);
    const std::size_t before = h.pairsWithThePalm(deformed);
    std::vector<Vec3f> positions = deformed;
    std::size_t moved = 0;
    ASSERT_TRUE((jld::PalmContactJob{&h.palm, frames.world, positions, nullptr, &moved}.Run()));
    EXPECT_GT(moved, 0u);
    if (fist) EXPECT_LE(h.pairsWithThePalm(positions), before);
    else EXPECT_LT(h.pairsWithThePalm(positions), before);
    // Only the palm's skin moves, and not farther than a fingertip is thick.
    std::vector<std::uint8_t> isPalm(positions.size(), 0);
    for (std::uint32_t v : h.palm.palm.vertices) isPalm[v] = 1;
    for (std::size_t v = 0; v < positions.size(); ++v) {
      if (!isPalm[v]) {
        ASSERT_EQ(positions[v], deformed[v]) << v;
      }
      EXPECT_LT((positions[v] - deformed[v]).length(), 0.01f) << v;
    }
  }
}

TEST(PalmContact, SameResultForAnyThreadCount) {
  const Hand& h = boundHand();
  Frames frames;
  const std::vector<Vec3f> deformed = h.deform(closedFist(), frames);
  std::vector<Vec3f> serial = deformed;
  ASSERT_TRUE((jld::PalmContactJob{&h.palm, frames.world, serial}.Run()));
  for (int threads : {1, 2, 3}) {
    tbb::task_arena arena(threads);
    std::vector<Vec3f> parallel = deformed;
    arena.execute([&] { ASSERT_TRUE((jld::PalmContactJob{&h.palm, frames.world, parallel, tbbParallelFor}.Run())); });
    EXPECT_EQ(parallel, serial) << threads << " threads";
  }
}

TEST(PalmContact, BadInputIsRefusedAndAHandWithoutAPalmGetsNone) {
  const Hand& h = boundHand();
  const Frames frames = forwardKinematics(h.skeleton, anim::Pose{});
  std::vector<Vec3f> positions = h.model.skin.positions;
  EXPECT_FALSE((jld::PalmContactJob{nullptr, frames.world, positions}.Run()));
  std::vector<Vec3f> tooFew(positions.begin(), positions.begin() + 100);
  EXPECT_FALSE((jld::PalmContactJob{&h.palm, frames.world, tooFew}.Run()));
  EXPECT_FALSE((jld::PalmContactJob{&h.palm, std::span<const Mat44f>(frames.world).first(3), positions}.Run()));
  jld::PalmContactBinding broken = h.palm;
  broken.palm.radius.pop_back();
  EXPECT_FALSE((jld::PalmContactJob{&broken, frames.world, positions}.Run()));
  broken = h.palm;
  broken.phalanges[0].skin.reach.pop_back();
  EXPECT_FALSE((jld::PalmContactJob{&broken, frames.world, positions}.Run()));
  // An empty binding (no phalanx) moves nothing.
  const jld::PalmContactBinding empty;
  std::size_t moved = 7;
  EXPECT_TRUE((jld::PalmContactJob{&empty, frames.world, positions, nullptr, &moved}.Run()));
  EXPECT_EQ(moved, 0u);
  // A skin of one finger alone (no palm vertex): nothing to press into.
  std::vector<Vec3f> finger;
  for (const Vec3f& p : h.model.skin.positions)
    if (p.y < h.skeleton.joints[static_cast<std::size_t>(h.skeleton.jointOf({Side::Right, JointKind::Knuckle2, Finger::Middle}))].restPosition.y) finger.push_back(p);
  EXPECT_TRUE(jld::bindPalmContact(h.skeleton, Side::Right, finger, {}).phalanges.empty());
  EXPECT_TRUE(jld::bindPalmContact(h.skeleton, Side::Right, {}, {}).phalanges.empty());
}

// The acceptance of issue 21 on scripts/fist.hf's closed pose (frame 19) at DETAIL 3: JLD (with the
// finger and palm contacts) has no more self-intersecting pairs than LBS at every joint region.
// Before the palm contact: thumb MCP 17 against 7, index MCP 46 against 39, index DIP 129 against 111.
TEST(PalmContact, TheClosedFistHasNoMorePairsThanLbsAtEveryJointRegionAtDetail3) {
  test::TempDir dir;
  std::vector<shot::RegionMeasure> regions[2];
  for (int m = 0; m < 2; ++m) {
    const auto frames = test::measureSourceScript(dir, "scripts/fist.hf", "3", m ? "LBS" : "JLD", {19});
    ASSERT_EQ(frames.size(), 1u);
    regions[m] = frames[0];
  }
  ASSERT_EQ(regions[0].size(), regions[1].size());
  std::size_t jointRegions = 0;
  for (std::size_t r = 0; r < regions[0].size(); ++r) {
    if (regions[0][r].wholeFinger || regions[0][r].wholeSkin) continue;
    ++jointRegions;
    EXPECT_LE(regions[0][r].intersectingPairs, regions[1][r].intersectingPairs) << regions[0][r].label;
  }
  EXPECT_EQ(jointRegions, 18u);
}
