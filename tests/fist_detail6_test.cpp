// The closed fist of scripts/fist.hf (frame 19) at DETAIL 6, JLD against LBS per joint region
// (issue 21; docs/jld.md, "The skin where it bends"). Every joint region has no more
// self-intersecting pairs under JLD than under LBS, except three that are not fixed, held at their
// counts so that a change elsewhere (the volume's, the contacts' speed-ups) cannot make them worse
// unnoticed:
//   - pinky PIP 17 (LBS 9) and ring PIP 4 (LBS 2): the coarse mesh's strip of triangles joining the
//     pinky's middle phalanx to the ring's first one past their web (corners on both fingers at
//     rest, 3-5 mm), stretched to 14 mm when the pinky's PIP bends beside the straight ring phalanx,
//     its chord through the pinky's first phalanx (13 pairs) and the ring's middle one (4);
//   - index MCP 5 (LBS 0): 2 folds of the palm side of its crease under JLD's own maps (with the
//     finger and palm contacts off as well) and 3 pairs of the index's fingertip with the palm's
//     triangles there, which the palm contact does not move.
#include "skin_measure_support.h"

#include <gtest/gtest.h>

#include <map>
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

TEST(FistDetail6, JointRegionsHaveNoMorePairsUnderJldThanLbsBarThreeHeldAtTheirCounts) {
  test::TempDir dir;
  const std::vector<shot::RegionMeasure> jld = closedFistAtDetail6(dir, "JLD"), lbs = closedFistAtDetail6(dir, "LBS");
  ASSERT_EQ(jld.size(), lbs.size());
  const std::map<std::string, std::size_t> notFixed = {{"pinky PIP", 17}, {"ring PIP", 4}, {"index MCP", 5}};
  std::size_t jointRegions = 0;
  for (std::size_t r = 0; r < jld.size(); ++r) {
    if (jld[r].wholeFinger || jld[r].wholeSkin) continue;
    ++jointRegions;
    ASSERT_EQ(jld[r].label, lbs[r].label);
    if (const auto held = notFixed.find(jld[r].label); held != notFixed.end()) {
      EXPECT_LE(jld[r].intersectingPairs, held->second) << jld[r].label << " (LBS " << lbs[r].intersectingPairs << ")";
      continue;
    }
    EXPECT_LE(jld[r].intersectingPairs, lbs[r].intersectingPairs) << jld[r].label;
  }
  EXPECT_EQ(jointRegions, 18u);
  // The whole skin: 82 pairs under JLD, 250 under LBS.
  ASSERT_FALSE(jld.empty());
  EXPECT_TRUE(jld.back().wholeSkin);
  EXPECT_LE(jld.back().intersectingPairs, 82u);
  EXPECT_LT(jld.back().intersectingPairs, lbs.back().intersectingPairs);
}
