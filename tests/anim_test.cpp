// The timeline: key times, frame ranges and in-between values.
#include "anim/timeline.h"
#include "script/parser.h"
#include "script/resolve.h"

#include <gtest/gtest.h>

using namespace hf;

namespace {
script::Program resolve(const std::string& text) {
  static script::SourceManager sources;  // FileLocs in the Program point into it
  script::Diagnostics diagnostics;
  const script::SourceFile& file = sources.addText("anim.hf", text);
  script::Program program = script::resolveCommands(script::parseCommands(file, diagnostics), "anim.hf", diagnostics);
  EXPECT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources);
  return program;
}
}  // namespace

TEST(Timeline, KeysDefaultToTheirNumberInSeconds) {
  script::Program program = resolve("KEY 3 7.5\n");
  anim::Timeline timeline(program);
  EXPECT_EQ(timeline.keyTime(1), 1.0);
  EXPECT_EQ(timeline.keyTime(3), 7.5);
  EXPECT_EQ(timeline.keyTime(10), 10.0);
}

TEST(Timeline, FramesAreTimesTimesFps) {
  script::Program program = resolve("FPS 25\n");
  anim::Timeline timeline(program);
  EXPECT_DOUBLE_EQ(timeline.frameTime(50), 2.0);
  EXPECT_DOUBLE_EQ(timeline.frameTime(0), 0.0);
}

TEST(Timeline, FrameRangeFromKeysOrFrames) {
  EXPECT_EQ(anim::Timeline(resolve("CAMERA FOV 1 3 1 40\n")).frameRange(), std::make_pair(24, 72));
  EXPECT_EQ(anim::Timeline(resolve("FPS 10\nKEY 1 0.04\nCAMERA FOV 1 3 2 40\n")).frameRange(), std::make_pair(0, 30));
  EXPECT_EQ(anim::Timeline(resolve("CAMERA FOV 1 3 1 40\nFRAMES 5 9\n")).frameRange(), std::make_pair(5, 9));
  EXPECT_EQ(anim::Timeline(resolve("")).frameRange(), std::make_pair(1, 1));
}

TEST(Timeline, EvaluateHitsKeysAndHoldsOutside) {
  script::Program program = resolve("CAMERA FOV 1 1 1 20\nCAMERA FOV 3 3 1 60\n");
  anim::Timeline timeline(program);
  const script::Track& fov = *program.findTrack("CAMERA.FOV");
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 1.0), 20);
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 3.0), 60);
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 0.0), 20);
  EXPECT_DOUBLE_EQ(timeline.evaluate(fov, 9.0), 60);
  double mid = timeline.evaluate(fov, 2.0);
  EXPECT_GT(mid, 20);
  EXPECT_LT(mid, 60);
}

TEST(Timeline, TrackWithoutKeysKeepsItsRestValue) {
  script::Program program = resolve("CAMERA FOV 55\n");
  anim::Timeline timeline(program);
  EXPECT_EQ(timeline.evaluate(*program.findTrack("CAMERA.FOV"), 4.2), 55);
}
