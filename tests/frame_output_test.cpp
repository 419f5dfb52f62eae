// Where frames go: frame lists (--frames), output patterns and formats (-o, --format) and the
// frame writer (in line or in the background, and its failures).
#include "app/frame_list.h"
#include "app/frame_writer.h"
#include "app/output_pattern.h"
#include "image/image_io.h"
#include "render/frame.h"
#include "temp_dir.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::app;

namespace {

using hf::test::TempDir;

}  // namespace

TEST(FrameList, SingleRangesStepsAndLists) {
  std::string error;
  EXPECT_EQ(*parseFrameList("12", &error), (std::vector<int>{12}));
  EXPECT_EQ(*parseFrameList("1-5", &error), (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(*parseFrameList("1-10x3", &error), (std::vector<int>{1, 4, 7, 10}));
  EXPECT_EQ(*parseFrameList("20,1-3,3", &error), (std::vector<int>{1, 2, 3, 20}));
  EXPECT_EQ(*parseFrameList("-3--1", &error), (std::vector<int>{-3, -2, -1}));
  EXPECT_EQ(*parseFrameList("-5", &error), (std::vector<int>{-5}));
}

TEST(FrameList, MalformedListsAreRefusedWithTheBadPart) {
  for (const char* bad : {"", "a", "1-", "-", "5-1", "1-10x0", "1-10x", "1,,2", "1x2", "1-2-3", "1.5", "1-100000000", ",", "99999999999"}) {
    std::string error;
    EXPECT_FALSE(parseFrameList(bad, &error).has_value()) << bad;
    EXPECT_NE(error.find("bad frame list"), std::string::npos) << bad;
  }
}

TEST(FrameList, SpreadFramesPicksFirstMiddleLast) {
  std::vector<int> frames;
  for (int f = 24; f <= 72; ++f) frames.push_back(f);
  EXPECT_EQ(spreadFrames(frames, 3), (std::vector<int>{24, 48, 72}));
  EXPECT_EQ(spreadFrames(frames, 1), (std::vector<int>{24}));
  EXPECT_EQ(spreadFrames({1, 2}, 3), (std::vector<int>{1, 2}));
  EXPECT_EQ(spreadFrames(frames, 0), frames);
}

TEST(OutputPattern, HashRunsBecomePaddedFrameNumbers) {
  EXPECT_EQ(expandFramePattern("shot.####.exr", 12), "shot.0012.exr");
  EXPECT_EQ(expandFramePattern("shot.####.exr", 123456), "shot.123456.exr");
  EXPECT_EQ(expandFramePattern("shot.####.exr", -12), "shot.-012.exr");
  EXPECT_EQ(expandFramePattern("shot.#.exr", 7), "shot.7.exr");
  EXPECT_EQ(expandFramePattern("a##b###.png", 5), "a##b005.png");  // the last run only
  EXPECT_EQ(expandFramePattern("take#2/shot.png", 5), "take#2/shot.png");  // not in folder names
  EXPECT_EQ(expandFramePattern("still.png", 5), "still.png");
  EXPECT_TRUE(hasFrameNumber("f/shot.##.png"));
  EXPECT_FALSE(hasFrameNumber("f#/shot.png"));
}

TEST(OutputPattern, FormatsFromExtensionOrOption) {
  std::string error;
  auto both = *outputTargets("frames/shot.####", "", &error);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[0].pattern, "frames/shot.####.exr");
  EXPECT_EQ(both[1].pattern, "frames/shot.####.png");
  auto png = *outputTargets("shot.####.PNG", "", &error);
  ASSERT_EQ(png.size(), 1u);
  EXPECT_EQ(png[0].format, hf::image::Format::Png);
  auto forced = *outputTargets("shot.####.png", "exr", &error);
  ASSERT_EQ(forced.size(), 1u);
  EXPECT_EQ(forced[0].pattern, "shot.####.exr");
  EXPECT_FALSE(outputTargets("shot.####", "exr,tiff", &error).has_value());
  EXPECT_NE(error.find("tiff"), std::string::npos);
  EXPECT_FALSE(outputTargets("shot.####", "exr,", &error).has_value());
}

TEST(FrameWriter, WritesInTheBackgroundWhatItWouldWriteInLine) {
  TempDir dir;
  hf::render::Frame frame;
  frame.width = 3;
  frame.height = 2;
  frame.channelNames = {"R", "G", "B", "A", "Z"};
  frame.pixels.assign(3 * 2 * 5, 0.25f);
  hf::image::FrameInfo info;
  info.frame = 1;
  const auto now = std::chrono::steady_clock::now();
  for (bool background : {false, true}) {
    hf::app::FrameWriter writer(background);
    const std::string name = background ? "bg" : "inline";
    hf::render::Frame mine = frame;
    // The first submit has nothing before it; the second returns the first's result.
    EXPECT_FALSE(writer.submit(1, mine, {{dir.path() / (name + ".1.exr"), hf::image::Format::Exr}}, info, now).has_value());
    EXPECT_TRUE(mine.pixels.empty());  // the writer's spare buffer came back
    mine = frame;
    mine.pixels[0] = 0.5f;
    std::optional<hf::app::FrameWriter::Written> first = writer.submit(2, mine, {{dir.path() / (name + ".2.exr"), hf::image::Format::Exr}}, info, now);
    ASSERT_TRUE(first.has_value());
    EXPECT_EQ(first->frame, 1);
    EXPECT_EQ(first->files, (dir.path() / (name + ".1.exr")).string());
    EXPECT_EQ(mine.pixels.size(), frame.pixels.size());  // frame 1's buffer, to reuse
    std::optional<hf::app::FrameWriter::Written> second = writer.wait();
    ASSERT_TRUE(second.has_value());
    EXPECT_EQ(second->frame, 2);
    EXPECT_FALSE(writer.wait().has_value());
    EXPECT_EQ(hf::image::readFrame(dir.path() / (name + ".2.exr")).pixels[0], 0.5f);
  }
  EXPECT_EQ(hf::image::readFrame(dir.path() / "bg.1.exr").pixels, hf::image::readFrame(dir.path() / "inline.1.exr").pixels);
}

TEST(FrameWriter, AFailedWriteIsReportedWithItsFileAndLeavesNothing) {
  TempDir dir;
  dir.write("blocker", "a file where a folder should be");
  hf::render::Frame frame;
  frame.width = 2;
  frame.height = 2;
  frame.channelNames = {"R", "G", "B", "A"};
  frame.pixels.assign(16, 0.5f);
  for (bool background : {false, true}) {
    hf::app::FrameWriter writer(background);
    hf::render::Frame mine = frame;
    const fs::path bad = dir.path() / "blocker" / "f.0001.exr";
    try {
      writer.submit(1, mine, {{bad, hf::image::Format::Exr}}, hf::image::FrameInfo{}, std::chrono::steady_clock::now());
      writer.wait();
      FAIL() << "writing under a file succeeded";
    } catch (const hf::image::ImageError& e) {
      EXPECT_NE(std::string(e.what()).find("blocker"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(bad));
  }
}
