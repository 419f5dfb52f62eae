// JLD's per-frame job against its single-vertex path (jld::deformVertex, which computes each
// vertex's influences one by one with the general map, the palm's thickness factor by thicknessOf
// and the sum in the binding's order): the job's layout (planBinding: batches across ranks, the
// batches' features, the palm's pairs) and its batch loops (the parts they skip, the recomputed
// tails, 4 and 8 lanes) must leave every vertex the same, bit for bit, on the default hand at
// DETAIL 3 and 6, in poses that bend every joint, at any thread count.
#include "anim/pose.h"
#include "core/tbb_parallel_for.h"
#include "hand/procedural_hand.h"
#include "jld/jld.h"
#include "jld/jld_formulas.h"
#include "jld_test_support.h"
#include "script/joints.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cstring>
#include <map>
#include <memory>
#include <vector>

namespace hf {
namespace {

using script::Finger;
using script::JointKind;
using script::Side;

using Hand = jld::testing::BoundDefaultHand;

const Hand& handAt(float cellSize) {
  static std::map<float, std::unique_ptr<Hand>> hands;
  std::unique_ptr<Hand>& hand = hands[cellSize];
  if (!hand) hand = std::make_unique<Hand>(cellSize);
  return *hand;
}

// A closed fist with the wrist and elbow bent and twisted (the round back, the crease contact and
// the fold guard all at work), and a spread, hyperextended hand (the palm's thickness factors).
anim::Pose fist() {
  anim::Pose pose;
  for (int f = 0; f < 5; ++f) {
    const Finger finger = static_cast<Finger>(f);
    pose[{Side::Right, JointKind::Knuckle1, finger}].flexion = radians(85.0f);
    pose[{Side::Right, JointKind::Knuckle2, finger}].flexion = radians(105.0f);
    pose[{Side::Right, JointKind::Knuckle3, finger}].flexion = radians(70.0f);
  }
  pose[{Side::Right, JointKind::Wrist, Finger::Index}].flexion = radians(80.0f);
  pose[{Side::Right, JointKind::Elbow, Finger::Index}].flexion = radians(120.0f);
  pose[{Side::Right, JointKind::Elbow, Finger::Index}].twisting = radians(40.0f);
  return pose;
}
anim::Pose spread() {
  anim::Pose pose;
  for (int f = 0; f < 5; ++f) {
    const Finger finger = static_cast<Finger>(f);
    pose[{Side::Right, JointKind::Knuckle1, finger}].flexion = radians(-20.0f);
    pose[{Side::Right, JointKind::Knuckle1, finger}].abduction = radians(f < 2 ? -25.0f : 25.0f);
  }
  pose[{Side::Right, JointKind::Wrist, Finger::Index}].flexion = radians(-50.0f);
  return pose;
}

bool sameBits(const Vec3f& a, const Vec3f& b) { return std::memcmp(&a, &b, sizeof(Vec3f)) == 0; }

void expectJobIsSingleVertexPath(const Hand& hand, const anim::Pose& pose, const char* what) {
  const jld::JldPose p = hand.poseOf(pose);
  const std::size_t n = hand.rest().size();
  std::vector<Vec3f> expected(n);
  for (std::uint32_t v = 0; v < n; ++v) expected[v] = jld::deformVertex(hand.binding, p, v, hand.rest()[v]);
  std::size_t moved = 0;
  for (std::size_t v = 0; v < n; ++v) moved += !(expected[v] == hand.rest()[v]);
  ASSERT_GT(moved, n / 3) << what;  // the pose does move the skin (the arm above the wrist stays)
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(hand.binding));
  for (bool wide : {true, false})
    for (int threads : {1, 2, 3}) {
      std::vector<Vec3f> out(n, Vec3f(7.0f));
      jld::JldDeformJob job{&hand.binding, &p, hand.rest(), out, scratch, tbbParallelFor};
      job.wideVectors = wide;
      tbb::task_arena(threads).execute([&] { ASSERT_TRUE(job.Run()); });
      std::size_t differ = 0, first = n;
      for (std::size_t v = 0; v < n; ++v)
        if (!sameBits(out[v], expected[v])) {
          ++differ;
          if (first == n) first = v;
        }
      EXPECT_EQ(differ, 0u) << what << ", " << (wide ? "8" : "4") << " lanes, " << threads << " threads, first vertex " << first;
    }
}

TEST(JldFrame, JobIsTheSingleVertexPathBitForBitAtDetail3) {
  const Hand& hand = handAt(0.003f);
  expectJobIsSingleVertexPath(hand, fist(), "fist");
  expectJobIsSingleVertexPath(hand, spread(), "spread");
}

TEST(JldFrame, JobIsTheSingleVertexPathBitForBitAtDetail6) {
  const Hand& hand = handAt(0.006f);
  expectJobIsSingleVertexPath(hand, fist(), "fist");
  expectJobIsSingleVertexPath(hand, spread(), "spread");
}

// The pose job's samples (computed four ratios at a time) against the single-vertex path's own,
// computed one by one for a pose without them (sampleAt): every vertex of the job's output, the
// same bits, in the twisted fist (the forearm's twisted samples) and the spread hand.
void expectJobIsThePathWithoutSamples(const Hand& hand, const anim::Pose& pose, const char* what) {
  const jld::JldPose lean = hand.poseOf(pose, false);
  ASSERT_TRUE(lean.samples.empty());
  const jld::JldPose full = hand.poseOf(pose);
  std::vector<Vec3f> out(hand.rest().size());
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(hand.binding));
  ASSERT_TRUE((jld::JldDeformJob{&hand.binding, &full, hand.rest(), out, scratch}.Run()));
  std::size_t differ = 0;
  for (std::uint32_t v = 0; v < out.size(); ++v) differ += !sameBits(out[v], jld::deformVertex(hand.binding, lean, v, hand.rest()[v]));
  EXPECT_EQ(differ, 0u) << what;
}

TEST(JldFrame, PoseSamplesAreTheSingleVertexPathsBitForBit) {
  for (float cell : {0.003f, 0.006f}) {
    const Hand& hand = handAt(cell);
    expectJobIsThePathWithoutSamples(hand, fist(), "fist");
    expectJobIsThePathWithoutSamples(hand, spread(), "spread");
  }
}

TEST(JldFrame, BatchesCoverTheSlotsAndSkipOnlyWhatLeavesThemUnchanged) {
  const Hand& hand = handAt(0.006f);
  const jld::JldPlan& plan = hand.binding.plan;
  ASSERT_EQ(plan.slotCount(), hand.binding.influences.size());
  // The batches tile the slots in order; each shares its key; a batch takes several ranks' slots.
  std::uint32_t next = 0;
  std::size_t skipsBack = 0, skipsBell = 0, mixedRanks = 0;
  std::vector<std::uint32_t> rankOfSlot(plan.slotCount());
  for (std::size_t v = 0; v < hand.binding.vertexCount(); ++v)
    for (std::uint32_t k = hand.binding.offsets[v]; k < hand.binding.offsets[v + 1]; ++k) rankOfSlot[plan.slotOf[k]] = k - hand.binding.offsets[v];
  for (const jld::JldPlan::Batch& b : plan.batches) {
    ASSERT_EQ(b.begin, next);
    ASSERT_LT(b.begin, b.end);
    next = b.end;
    bool back[2] = {false, false}, bell = false, ranks = false;
    for (std::uint32_t s = b.begin; s < b.end; ++s) {
      back[0] = back[0] || plan.backP[s] != jld::formulas::kNoRoundBack;
      back[1] = back[1] || plan.backD[s] != jld::formulas::kNoRoundBack;
      bell = bell || plan.bell[s] > jld::formulas::kFoldMinBell;
      ranks = ranks || rankOfSlot[s] != rankOfSlot[b.begin];
    }
    EXPECT_EQ((b.features & jld::JldPlan::kRoundBackP) != 0, back[0]);
    EXPECT_EQ((b.features & jld::JldPlan::kRoundBackD) != 0, back[1]);
    EXPECT_EQ((b.features & jld::JldPlan::kFoldBells) != 0, bell);
    skipsBack += !back[0] && !back[1];
    skipsBell += !bell;
    mixedRanks += ranks;
  }
  EXPECT_EQ(next, plan.slotCount());
  // Both kinds of batch exist, so the tests above ran both loops of each part.
  EXPECT_GT(skipsBack, 0u);
  EXPECT_LT(skipsBack, plan.batches.size());
  EXPECT_GT(skipsBell, 0u);
  EXPECT_LT(skipsBell, plan.batches.size());
  EXPECT_GT(mixedRanks, 0u);
  // Every slot belongs to exactly one influence.
  std::vector<int> owners(plan.slotCount(), 0);
  for (std::uint32_t s : plan.slotOf) ++owners[s];
  for (int o : owners) ASSERT_EQ(o, 1);
  // Batches of every size, those under 4 and 8 slots too (the padded and the recomputed tails).
  std::size_t small = 0, odd = 0;
  for (const jld::JldPlan::Batch& b : plan.batches) small += b.end - b.begin < 4, odd += (b.end - b.begin) % 8 != 0;
  EXPECT_GT(small, 0u);
  EXPECT_GT(odd, 0u);
}

TEST(JldFrame, PalmPairsAreThoseTheThicknessFactorSums) {
  const Hand& hand = handAt(0.006f);
  const jld::JldPlan& plan = hand.binding.plan;
  ASSERT_FALSE(plan.multiVertices.empty());
  ASSERT_EQ(plan.pairBegin.size(), plan.multiVertices.size() + 1);
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < plan.multiVertices.size(); ++i) {
    const std::uint32_t v = plan.multiVertices[i];
    const jld::Influence* first = hand.binding.influences.data() + hand.binding.offsets[v];
    const std::uint32_t count = hand.binding.offsets[v + 1] - hand.binding.offsets[v];
    std::uint32_t p = plan.pairBegin[i];
    for (std::uint32_t l = 1; l < count; ++l)
      for (std::uint32_t k = 0; k < l; ++k) {
        if (first[l].pairLength[k] < 0) continue;
        ASSERT_LT(p, plan.pairBegin[i + 1]);
        EXPECT_EQ(plan.pairSegmentK[p], first[k].segment);
        EXPECT_EQ(plan.pairSegmentL[p], first[l].segment);
        EXPECT_EQ(plan.pairLength[p], first[l].pairLength[k]);
        ++p, ++pairs;
      }
    EXPECT_EQ(p, plan.pairBegin[i + 1]);
  }
  EXPECT_EQ(pairs, plan.pairLength.size());
  EXPECT_EQ(jld::JldDeformJob::scratchSize(hand.binding), 4 * plan.slotCount() + pairs);
}

TEST(JldFrame, ValidateRefusesAPlanThatDoesNotFit) {
  const Hand& hand = handAt(0.006f);
  const jld::JldPose p = hand.poseOf(fist());
  std::vector<Vec3f> out(hand.rest().size());
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(hand.binding));
  EXPECT_TRUE((jld::JldDeformJob{&hand.binding, &p, hand.rest(), out, scratch}.Validate()));
  std::vector<float> short_(scratch.size() - 1);  // no room for the last pair's thinning
  EXPECT_FALSE((jld::JldDeformJob{&hand.binding, &p, hand.rest(), out, short_}.Validate()));
  jld::JldBinding pairs = hand.binding;
  pairs.plan.pairBegin.pop_back();
  EXPECT_FALSE((jld::JldDeformJob{&pairs, &p, hand.rest(), out, scratch}.Validate()));
  jld::JldBinding reversed = hand.binding;
  std::swap(reversed.plan.batches[3].begin, reversed.plan.batches[3].end);
  EXPECT_FALSE((jld::JldDeformJob{&reversed, &p, hand.rest(), out, scratch}.Validate()));
  jld::JldBinding past = hand.binding;
  past.plan.batches.back().end = static_cast<std::uint32_t>(past.plan.slotCount() + 1);
  EXPECT_FALSE((jld::JldDeformJob{&past, &p, hand.rest(), out, scratch}.Validate()));
  // Re-planned by hand after an edit: valid again, and the job still is the single-vertex path.
  planBinding(pairs);
  EXPECT_TRUE((jld::JldDeformJob{&pairs, &p, hand.rest(), out, scratch}.Run()));
  for (std::uint32_t v = 0; v < out.size(); v += 101) EXPECT_TRUE(sameBits(out[v], jld::deformVertex(pairs, p, v, hand.rest()[v]))) << v;
}

}  // namespace
}  // namespace hf
