// The closed fist of scripts/fist.hf (frame 19) at DETAIL 6, JLD against LBS per joint region
// (issue 21; docs/jld.md, "The skin where it bends"): every joint region has no more
// self-intersecting pairs under JLD than under LBS. The pinky and ring PIPs had more (17 and 4
// against 9 and 2) while the coarse mesh joined the two fingers past their web with a strip of
// triangles that the bent pinky stretched through its first phalanx; the polygoniser's cells over
// the narrow gaps between the fingers are now 3 mm across at most (docs/hand_model.md), and the
// strip is gone.
#include "skin_measure_support.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace hf;

namespace {

// scripts/fist.hf at DETAIL 6 under `deform`, measured at its closed pose (frame 19).
std::vector<shot::RegionMeasure> closedFistAtDetail6(const test::TempDir& dir, const std::string& deform) {
  const auto frames = test::measureSourceScript(dir, "scripts/fist.hf", "6", deform, {19});
  return frames.empty() ? std::vector<shot::RegionMeasure>{} : frames[0];
}

}  // namespace

TEST(FistDetail6, JointRegionsHaveNoMorePairsUnderJldThanLbs) {
  test::TempDir dir;
  const std::vector<shot::RegionMeasure> jld = closedFistAtDetail6(dir, "JLD"), lbs = closedFistAtDetail6(dir, "LBS");
  ASSERT_EQ(jld.size(), lbs.size());
  std::size_t jointRegions = 0;
  for (std::size_t r = 0; r < jld.size(); ++r) {
    if (jld[r].wholeFinger || jld[r].wholeSkin) continue;
    ++jointRegions;
    ASSERT_EQ(jld[r].label, lbs[r].label);
    EXPECT_LE(jld[r].intersectingPairs, lbs[r].intersectingPairs) << jld[r].label;
  }
  EXPECT_EQ(jointRegions, 18u);
  // The whole skin: 72 pairs under JLD, 252 under LBS (82 and 250 with the strip).
  ASSERT_FALSE(jld.empty());
  EXPECT_TRUE(jld.back().wholeSkin);
  EXPECT_LE(jld.back().intersectingPairs, 72u);
  EXPECT_LT(jld.back().intersectingPairs, lbs.back().intersectingPairs);
}
