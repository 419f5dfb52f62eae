// Measuring the skin of a script of the source tree as `handfactory check --mesh` does
// (shot::SkinInspection), at another DETAIL and DEFORM than the script's own: the acceptance tests
// of issue 21 (the closed fist, every finger bent) share it.
#pragma once

#include "shot/shot.h"
#include "shot/skin_inspection.h"
#include "temp_dir.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <memory>
#include <regex>
#include <string>
#include <vector>

namespace hf::test {

// The text of a file of the source tree, by its path from the tree's root ("" when it cannot be read).
inline std::string readSourceFile(const std::string& relativePath) {
  std::ifstream in(std::string(HF_SOURCE_DIR) + "/" + relativePath, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The regions of the script's right hand (its `HAND RIGHT DEFAULT` line set to `detail` mm, its
// `DEFORM` line to `deform`), one list per frame of `frames`; a failed expectation (and no list)
// when the script lacks either line or does not load.
inline std::vector<std::vector<shot::RegionMeasure>> measureSourceScript(const TempDir& dir, const std::string& relativePath,
                                                                        const std::string& detail, const std::string& deform,
                                                                        const std::vector<int>& frames) {
  std::string script = readSourceFile(relativePath);
  static const std::regex hand(R"(^HAND RIGHT DEFAULT( DETAIL [0-9.]+)?$)", std::regex::multiline);
  static const std::regex mode(R"(^DEFORM [A-Z]+$)", std::regex::multiline);
  EXPECT_TRUE(std::regex_search(script, hand)) << relativePath << ": no HAND RIGHT DEFAULT line";
  EXPECT_TRUE(std::regex_search(script, mode)) << relativePath << ": no DEFORM line";
  script = std::regex_replace(script, hand, "HAND RIGHT DEFAULT DETAIL " + detail);
  script = std::regex_replace(script, mode, "DEFORM " + deform);
  const std::unique_ptr<shot::LoadedShot> loaded = shot::loadShot(dir.write("measured_" + deform + "_" + detail + ".hf", script).string());
  EXPECT_FALSE(loaded->diagnostics.hasErrors()) << relativePath;
  if (!loaded->shot) return {};
  const shot::SkinInspection inspection(*loaded->shot);
  std::vector<std::vector<shot::RegionMeasure>> out;
  for (int frame : frames) {
    loaded->shot->prepareFrame(frame);
    const std::vector<shot::HandMeasure> hands = inspection.measure(*loaded->shot);
    EXPECT_EQ(hands.size(), 1u) << relativePath << ", frame " << frame;
    if (hands.empty()) return {};
    out.push_back(hands[0].regions);
  }
  return out;
}

}  // namespace hf::test
