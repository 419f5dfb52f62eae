// The CLI: frame lists, output names, and whole renders in-process and as a real process
// (bad input, atomic frames, interruption and --skip-existing).
#include "app/commands.h"
#include "app/frame_list.h"
#include "app/frame_writer.h"
#include "app/output_pattern.h"
#include "shot/shot.h"
#include "cli_test_support.h"
#include "image/image_io.h"
#include "render/renderer.h"
#include "hand/procedural_hand.h"
#include "script/parser.h"
#include "script/resolve.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <iterator>

#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace hf::app;
namespace shot = hf::shot;

namespace {

using hf::test::Captured;
using hf::test::render;
using hf::test::runCli;
using hf::test::TempDir;

std::vector<std::string> listFiles(const fs::path& dir) {
  std::vector<std::string> names;
  if (!fs::exists(dir)) return names;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) names.push_back(fs::relative(entry.path(), dir).string());
  std::sort(names.begin(), names.end());
  return names;
}

const char* kSmallScene =
    "RESOLUTION 48 32\n"
    "SAMPLES 2\n"
    "OBJECT ground PLANE 10\n"
    "OBJECT ball SPHERE 0.5 AT 0 0.5 0 COLOR 0.8 0.3 0.2\n"
    "CAMERA EYE 1 1 1 0 1.5 4\n"
    "CAMERA EYE 2 2 1 1 1.5 4\n";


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

TEST(RenderCommand, WritesEveryFrameInBothFormats) {
  TempDir dir;
  RenderOptions options;
  options.script = dir.write("shot.hf", kSmallScene).string();
  options.output = (dir.path() / "out" / "shot.####").string();
  options.frames = "1-3";
  Captured result = render(options);
  ASSERT_EQ(result.status, kExitOk) << result.err;
  EXPECT_EQ(listFiles(dir.path() / "out"), (std::vector<std::string>{"shot.0001.exr", "shot.0001.png", "shot.0002.exr", "shot.0002.png",
                                                                     "shot.0003.exr", "shot.0003.png"}));
  hf::render::Frame exr = hf::image::readFrame(dir.path() / "out" / "shot.0002.exr");
  EXPECT_EQ(exr.width, 48);
  // Every AOV by default; OpenEXR stores channels sorted, readFrame puts R G B A first.
  std::vector<std::string> names = exr.channelNames, expected = hf::render::frameChannels(hf::render::kAovAll);
  ASSERT_GE(names.size(), 4u);
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 4), (std::vector<std::string>{"R", "G", "B", "A"}));
  std::sort(names.begin(), names.end());
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(names, expected);
  hf::render::Frame png = hf::image::readFrame(dir.path() / "out" / "shot.0002.png");
  EXPECT_EQ(png.channelNames, (std::vector<std::string>{"R", "G", "B"}));  // opaque review frames
  // The id legend and the camera go with the EXR.
  hf::image::FrameHeader header = hf::image::readFrameHeader(dir.path() / "out" / "shot.0002.exr");
  EXPECT_TRUE(header.worldToCamera.has_value());
  EXPECT_TRUE(header.worldToScreen.has_value());
}

TEST(RenderCommand, AovOptionChoosesTheExrChannels) {
  TempDir dir;
  RenderOptions options;
  options.script = dir.write("shot.hf", kSmallScene).string();
  options.output = (dir.path() / "a.####.exr").string();
  options.frames = "1";
  options.aovs = "N,id";
  Captured result = render(options);
  ASSERT_EQ(result.status, kExitOk) << result.err;
  std::vector<std::string> names = hf::image::readFrame(dir.path() / "a.0001.exr").channelNames;
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"A", "B", "G", "N.x", "N.y", "N.z", "R", "id"}));
  options.aovs = "none";
  options.output = (dir.path() / "b.####.exr").string();
  result = render(options);
  ASSERT_EQ(result.status, kExitOk) << result.err;
  EXPECT_EQ(hf::image::readFrame(dir.path() / "b.0001.exr").channelNames, (std::vector<std::string>{"R", "G", "B", "A"}));
  for (const char* bad : {"N,normals", "", "Z,", "all,Z"}) {
    options.aovs = bad;
    options.output = (dir.path() / "c.####.exr").string();
    result = render(options);
    EXPECT_EQ(result.status, kExitUsage) << bad;
    EXPECT_NE(result.err.find("--aov"), std::string::npos) << result.err;
    EXPECT_FALSE(fs::exists(dir.path() / "c.0001.exr"));
  }
}

TEST(RenderCommand, DefaultFramesComeFromTheKeysAndOptionsOverrideTheScript) {
  TempDir dir;
  RenderOptions options;
  options.script = dir.write("shot.hf", std::string(kSmallScene) + "FPS 2\nOUTPUT never.####.png\n").string();
  options.output = (dir.path() / "out" / "f.##.png").string();
  options.resolution = "20x10";
  options.samples = 1;
  Captured result = render(options);
  ASSERT_EQ(result.status, kExitOk) << result.err;
  // Keys 1 and 2 are at 1 s and 2 s: frames 2 to 4 at 2 fps.
  EXPECT_EQ(listFiles(dir.path() / "out"), (std::vector<std::string>{"f.02.png", "f.03.png", "f.04.png"}));
  EXPECT_EQ(hf::image::readFrame(dir.path() / "out" / "f.03.png").width, 20);
  EXPECT_FALSE(fs::exists("never.0002.png"));
}

TEST(RenderCommand, SameFramesForOneAndTwoThreads) {
  TempDir dir;
  RenderOptions options;
  options.script = dir.write("shot.hf", kSmallScene).string();
  options.frames = "30";
  options.formats = "exr";
  options.threads = 1;
  options.output = (dir.path() / "one.####").string();
  ASSERT_EQ(render(options).status, kExitOk);
  options.threads = 2;
  options.output = (dir.path() / "two.####").string();
  ASSERT_EQ(render(options).status, kExitOk);
  hf::render::Frame one = hf::image::readFrame(dir.path() / "one.0030.exr");
  hf::render::Frame two = hf::image::readFrame(dir.path() / "two.0030.exr");
  ASSERT_EQ(one.pixels.size(), two.pixels.size());
  EXPECT_EQ(std::memcmp(one.pixels.data(), two.pixels.data(), one.pixels.size() * sizeof(float)), 0);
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

TEST(RenderCommand, AFrameThatCannotBeWrittenFailsTheRender) {
  TempDir dir;
  dir.write("blocker", "a file where a folder should be");
  RenderOptions options;
  options.script = dir.write("shot.hf", kSmallScene).string();
  options.frames = "1-3";
  options.formats = "exr";
  options.output = (dir.path() / "blocker" / "f.####").string();
  Captured result = render(options);
  EXPECT_EQ(result.status, kExitFailure);
  EXPECT_NE(result.err.find("frame 1"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("blocker"), std::string::npos) << result.err;
}

TEST(RenderCommand, AMaterialTextureThatCannotBeReadIsAnErrorAtItsFileName) {
  TempDir dir;
  dir.write("empty.png", "");
  RenderOptions options;
  // Line 7; the file name starts at column 23.
  options.script = dir.write("shot.hf", std::string(kSmallScene) + "MATERIAL ball TEXTURE empty.png\n").string();
  options.output = (dir.path() / "t.####").string();
  options.frames = "1";
  Captured result = render(options);
  EXPECT_EQ(result.status, kExitFailure);
  EXPECT_NE(result.err.find("shot.hf:7:23: error: MATERIAL TEXTURE:"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("is empty"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(dir.path() / "t.0001.exr"));
}

TEST(RenderCommand, SkipExistingRendersOnlyMissingFrames) {
  TempDir dir;
  RenderOptions options;
  options.script = dir.write("shot.hf", kSmallScene).string();
  options.output = (dir.path() / "s.####.png").string();
  options.frames = "1-4";
  options.frames = "2";
  ASSERT_EQ(render(options).status, kExitOk);
  auto before = fs::last_write_time(dir.path() / "s.0002.png");
  options.frames = "1-4";
  options.skipExisting = true;
  Captured result = render(options);
  ASSERT_EQ(result.status, kExitOk) << result.err;
  EXPECT_EQ(fs::last_write_time(dir.path() / "s.0002.png"), before);
  EXPECT_NE(result.err.find("frame 2: exists, skipped (2/4)"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("frame 4:"), std::string::npos) << result.err;
  EXPECT_EQ(listFiles(dir.path()).size(), 5u);  // the script and four frames
}

TEST(RenderCommand, BadScriptsFailWithLocatedMessagesAndWriteNothing) {
  TempDir dir;
  std::string glb = "glTF";
  glb += std::string("\x02\x00\x00\x00\x00\x10\x00\x00", 8);  // a header promising 4 KiB, then nothing
  dir.write("truncated.glb", glb);
  dir.write("notgltf.glb", "this is a text file, not a binary glTF");
  struct Case {
    const char* script;
    const char* expected;
  } cases[] = {
      {"OBJECT a truncated.glb\n", "bad.hf:1:10: error: OBJECT a:"},
      {"OBJECT a notgltf.glb\n", "bad.hf:1:10: error: OBJECT a:"},
      {"OBJECT a gone.glb\n", "bad.hf:1:10: error: OBJECT: cannot find file"},
      {"FPS 24\nWAVE HELLO\n", "bad.hf:2:1: error: unknown command 'WAVE'"},
      {"RESOLUTION 320\n", "bad.hf:1:15: error: RESOLUTION: missing height"},
      {"SAMPLES many\n", "bad.hf:1:9: error: SAMPLES: samples per pixel must be a number, got 'many'"},
      {"CAMERA FOV nan\n", "bad.hf:1:12: error: CAMERA: field of view (degrees) must be a finite number"},
      {"RESOLUTION -320 240\n", "bad.hf:1:12: error: RESOLUTION: width must be in [1, 16384], got -320"},
      {"CAMERA EYE 0 0 0\nCAMERA LOOKAT 0 0 0\n", "bad.hf:2:1: error: CAMERA: camera EYE and LOOKAT are the same point"},
  };
  for (const Case& c : cases) {
    fs::path script = dir.write("bad.hf", c.script);
    RenderOptions options;
    options.script = "bad.hf";
    options.output = (dir.path() / "out" / "x.####").string();
    fs::path cwd = fs::current_path();
    fs::current_path(dir.path());
    Captured result = render(options);
    fs::current_path(cwd);
    EXPECT_EQ(result.status, kExitFailure) << c.script;
    EXPECT_NE(result.err.find(c.expected), std::string::npos) << "script: " << c.script << "\nwanted: " << c.expected << "\ngot: " << result.err;
    EXPECT_TRUE(listFiles(dir.path() / "out").empty()) << c.script;
  }
}

TEST(RenderCommand, BadOptionsAreUsageErrors) {
  TempDir dir;
  RenderOptions base;
  base.script = dir.write("shot.hf", kSmallScene).string();
  base.output = (dir.path() / "out" / "x.####").string();
  RenderOptions o = base;
  o.resolution = "-320x240";
  EXPECT_EQ(render(o).status, kExitUsage);
  o = base;
  o.resolution = "320";
  EXPECT_EQ(render(o).status, kExitUsage);
  o = base;
  o.frames = "3-1";
  EXPECT_EQ(render(o).status, kExitUsage);
  o = base;
  o.formats = "jpg";
  EXPECT_EQ(render(o).status, kExitUsage);
  o = base;
  o.output = (dir.path() / "out" / "still.png").string();
  o.frames = "1-2";
  Captured result = render(o);
  EXPECT_EQ(result.status, kExitUsage);
  EXPECT_NE(result.err.find("has no '#'"), std::string::npos);
  EXPECT_TRUE(listFiles(dir.path() / "out").empty());
}

TEST(RenderCommand, MissingScript) {
  RenderOptions options;
  options.script = "/nonexistent/shot.hf";
  Captured result = render(options);
  EXPECT_EQ(result.status, kExitFailure);
  EXPECT_NE(result.err.find("/nonexistent/shot.hf: error: cannot read script: no such file"), std::string::npos) << result.err;
}

TEST(CheckCommand, ReportsEveryErrorAndExitsOneOrZero) {
  TempDir dir;
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  int clean = runCheck({dir.write("good.hf", kSmallScene).string()});
  ::testing::internal::GetCapturedStdout();
  ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(clean, kExitOk);
  ::testing::internal::CaptureStderr();
  int bad = runCheck({dir.write("bad.hf", "FPS x\nRESOLUTION 1\nNOPE\n").string()});
  std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(bad, kExitFailure);
  EXPECT_NE(err.find("bad.hf:1:5: error"), std::string::npos) << err;
  EXPECT_NE(err.find("bad.hf:2:13: error"), std::string::npos) << err;
  EXPECT_NE(err.find("bad.hf:3:1: error"), std::string::npos) << err;
  EXPECT_NE(err.find("3 errors"), std::string::npos) << err;
}

TEST(Cli, HelpAndUsageErrors) {
  std::string out;
  EXPECT_EQ(runCli({"--help"}, &out), 0);
  EXPECT_NE(out.find("render"), std::string::npos);
  EXPECT_NE(out.find("diff"), std::string::npos);
  EXPECT_EQ(runCli({"render", "--help"}, &out), 0);
  for (const char* option : {"--output", "--frames", "--threads", "--spp", "--resolution", "--format", "--skip-existing", "--quiet"})
    EXPECT_NE(out.find(option), std::string::npos) << option;
  EXPECT_EQ(runCli({}, &out), kExitUsage);
  EXPECT_EQ(runCli({"paint"}, &out), kExitUsage);
  EXPECT_EQ(runCli({"render"}, &out), kExitUsage);
  EXPECT_EQ(runCli({"render", "x.hf", "--threads", "0"}, &out), kExitUsage);
  EXPECT_EQ(runCli({"render", "x.hf", "--spp", "lots"}, &out), kExitUsage);
  EXPECT_EQ(runCli({"--version"}, &out), 0);
  EXPECT_NE(out.find("handfactory "), std::string::npos);
}

TEST(Cli, DiffExitCodesFollowIdiff) {
  TempDir dir;
  fs::path script = dir.write("shot.hf", kSmallScene);
  ASSERT_EQ(runCli({"render", script.string(), "-o", (dir.path() / "a.####.png").string(), "--frames", "24", "-q"}), 0);
  ASSERT_EQ(runCli({"render", script.string(), "-o", (dir.path() / "b.####.png").string(), "--frames", "48", "-q"}), 0);
  std::string a = (dir.path() / "a.0024.png").string(), b = (dir.path() / "b.0048.png").string();
  std::string out;
  EXPECT_EQ(runCli({"diff", a, a}, &out), 0);
  EXPECT_EQ(runCli({"diff", a, b, "--diff", (dir.path() / "d.png").string()}, &out), 2) << out;
  EXPECT_TRUE(fs::exists(dir.path() / "d.png"));
  EXPECT_EQ(runCli({"diff", a, b, "--fail", "1000", "--warn", "0"}, &out), 1) << out;
  EXPECT_EQ(runCli({"diff", a, (dir.path() / "missing.exr").string()}, &out), 4) << out;
  ASSERT_EQ(runCli({"render", script.string(), "-o", (dir.path() / "c.####.png").string(), "--frames", "24", "--resolution", "10x10", "-q"}), 0);
  EXPECT_EQ(runCli({"diff", a, (dir.path() / "c.0024.png").string()}, &out), 3) << out;
}

TEST(Cli, InterruptedRenderLeavesOnlyWholeFramesAndResumes) {
  TempDir dir;
  fs::path script = dir.write("shot.hf", std::string(kSmallScene) + "RESOLUTION 320 240\nSAMPLES 16\n");
  fs::path out = dir.path() / "out";
  std::vector<std::string> args = {"render", script.string(), "-o", (out / "s.####").string(), "--frames", "1-200"};
  pid_t pid = 0;
  runCli(args, nullptr, {.started = &pid, .outputFile = dir.path() / "first.log"});
  // Wait for a few whole frames, then press Ctrl-C.
  for (int i = 0; i < 600 && listFiles(out).size() < 4; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), kExitInterrupted);
  std::vector<std::string> files = listFiles(out);
  ASSERT_GE(files.size(), 4u);
  ASSERT_LT(files.size(), 400u);
  for (const std::string& name : files) {
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
    EXPECT_NO_THROW(hf::image::readFrame(out / name)) << name;  // every file is a whole image
  }
  EXPECT_EQ(files.size() % 2, 0u);  // EXR and PNG of each frame
  std::size_t done = files.size() / 2;

  // Resume just a few more frames: the ones on disk are counted as skipped, not rendered again.
  std::string resumed;
  std::string last = std::to_string(done + 2);
  EXPECT_EQ(runCli({"render", script.string(), "-o", (out / "s.####").string(), "--frames", "1-" + last, "--skip-existing"}, &resumed), 0);
  std::size_t skipped = 0;
  for (std::size_t at = resumed.find("exists, skipped"); at != std::string::npos; at = resumed.find("exists, skipped", at + 1)) ++skipped;
  EXPECT_EQ(skipped, done) << resumed;
  EXPECT_EQ(listFiles(out).size(), 2 * (done + 2));
}

TEST(PoseCommand, PrintsEveryParameterAtAFrame) {
  TempDir dir;
  fs::path script = dir.write("pose.hf", "SHOULDER RIGHT FLEXION 1 1 1 30\nSHOULDER RIGHT FLEXION 3 3 1 90\nFINGER23 RIGHT INDEX KNUCKLES2 1 3 2 45\n");
  std::string out;
  ASSERT_EQ(runCli({"pose", script.string(), "--frame", "48"}, &out), 0) << out;
  EXPECT_NE(out.find("frame 48 (2 s)"), std::string::npos) << out;
  EXPECT_NE(out.find("RIGHT.SHOULDER.FLEXION"), std::string::npos);
  EXPECT_NE(out.find("LEFT.PINKY.KNUCKLES3.FLEXION"), std::string::npos);  // every parameter
  EXPECT_NE(out.find("CAMERA.FOV"), std::string::npos);
  // At key 2 (frame 48), half-way between 30 and 90 with symmetric keys.
  ASSERT_EQ(runCli({"pose", script.string(), "--frame", "48", "--joint", "right.shoulder.flexion", "--format", "json"}, &out), 0) << out;
  EXPECT_NE(out.find("\"RIGHT.SHOULDER.FLEXION\": 60"), std::string::npos) << out;
  EXPECT_EQ(out.find("PIVOT"), std::string::npos) << out;
  EXPECT_EQ(out.find("ABDUCTION"), std::string::npos) << out;
  ASSERT_EQ(runCli({"pose", script.string(), "--frame", "24", "--joint", "RIGHT.INDEX", "--format", "json"}, &out), 0) << out;
  EXPECT_NE(out.find("\"RIGHT.INDEX.KNUCKLES2.FLEXION\": 45"), std::string::npos) << out;
  EXPECT_NE(out.find("\"RIGHT.INDEX.KNUCKLES1.PIVOT\": 0"), std::string::npos) << out;
  EXPECT_NE(out.find("\"RIGHT.INDEX.KNUCKLES1.ABDUCTION\": 0"), std::string::npos) << out;
  EXPECT_EQ(out.find("MIDDLE"), std::string::npos) << out;
}

TEST(PoseCommand, BadJointScriptOrFormat) {
  TempDir dir;
  fs::path script = dir.write("pose.hf", "WRIST RIGHT FLEXION 1 2 1 10\n");
  std::string out;
  EXPECT_EQ(runCli({"pose", script.string(), "--frame", "1", "--joint", "RIGHT.WRST"}, &out), kExitUsage);
  EXPECT_NE(out.find("did you mean 'RIGHT.WRIST'"), std::string::npos) << out;
  EXPECT_EQ(runCli({"pose", script.string(), "--frame", "1", "--format", "xml"}, &out), kExitUsage);
  EXPECT_EQ(runCli({"pose", script.string()}, &out), kExitUsage);  // --frame is required
  EXPECT_EQ(runCli({"pose", script.string(), "--frame", "one"}, &out), kExitUsage);
  fs::path bad = dir.write("bad.hf", "WRIST RIGHT FLEX 1 2 1 10\n");
  EXPECT_EQ(runCli({"pose", bad.string(), "--frame", "1"}, &out), kExitFailure);
  EXPECT_NE(out.find("bad.hf:1:13: error"), std::string::npos) << out;
}

TEST(RenderCommand, TheDefaultHandIsPosedFromTheScript) {
  TempDir dir;
  // The right arm hangs at rest (frame 24) and is raised forward by key 2 (frame 48): the camera
  // looks at the raised hand, so only the second frame shows it.
  fs::path script = dir.write("arm.hf",
                              "HAND RIGHT DEFAULT\nRESOLUTION 64 48\nSAMPLES 1\n"
                              "SHOULDER RIGHT FLEXION 1 1 1 0\nSHOULDER RIGHT FLEXION 2 2 1 90\n"
                              "CAMERA EYE -0.19 2.2 0.6\nCAMERA LOOKAT -0.19 1.45 0.6\nCAMERA UP 0 0 -1\nCAMERA FOV 40\n");
  RenderOptions options;
  options.script = script.string();
  options.output = (dir.path() / "arm.####.exr").string();
  options.frames = "24,48";
  ASSERT_EQ(render(options).status, kExitOk);
  auto coverage = [&](const char* name) {
    hf::render::Frame frame = hf::image::readFrame(dir.path() / name);
    float sum = 0;
    for (int y = 0; y < frame.height; ++y)
      for (int x = 0; x < frame.width; ++x) sum += frame.at(x, y, 3);
    return sum;
  };
  EXPECT_LT(coverage("arm.0024.exr"), 1.0f);   // at rest the arm hangs below the view
  EXPECT_GT(coverage("arm.0048.exr"), 50.0f);  // raised, the arm lies along the view
}

TEST(RenderCommand, ABadGltfHandIsALocatedErrorNamingTheFile) {
  TempDir dir;
  dir.write("hand.glb", "not read");
  fs::path script = dir.write("h.hf", "HAND LEFT hand.glb\n");
  RenderOptions options;
  options.script = script.string();
  options.output = (dir.path() / "h.####.png").string();
  Captured result = render(options);
  EXPECT_EQ(result.status, kExitFailure);
  EXPECT_NE(result.err.find("h.hf:1:1: error: HAND LEFT: "), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("hand.glb"), std::string::npos) << result.err;
  EXPECT_FALSE(fs::exists(dir.path() / "h.0001.png"));  // nothing rendered
}

TEST(RenderCommand, ARigMapToAMissingNodeIsAnErrorAtItsLine) {
  TempDir dir;
  fs::path script = dir.write("h.hf", "HAND RIGHT \"" + (fs::path(HF_SOURCE_DIR) / "scenes/webxr-generic-hand/right.glb").string() +
                                          "\"\nRIG MAP RIGHT.INDEX.KNUCKLES2 \"Bone.012\"\n");
  RenderOptions options;
  options.script = script.string();
  options.output = (dir.path() / "h.####.png").string();
  Captured result = render(options);
  EXPECT_EQ(result.status, kExitFailure);
  EXPECT_NE(result.err.find("h.hf:2:1: error: RIG MAP: "), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("has no skin joint named 'Bone.012'"), std::string::npos) << result.err;
}

TEST(RenderCommand, TheWebXrHandDeclaredLeftIsRefusedAsARightHand) {
  TempDir dir;
  fs::path script = dir.write("h.hf", "HAND LEFT \"" + (fs::path(HF_SOURCE_DIR) / "scenes/webxr-generic-hand/right.glb").string() + "\"\n");
  RenderOptions options;
  options.script = script.string();
  options.output = (dir.path() / "h.####.png").string();
  Captured result = render(options);
  EXPECT_EQ(result.status, kExitFailure);
  EXPECT_NE(result.err.find("is a right hand (the handedness of its palm frame) but is declared LEFT"), std::string::npos) << result.err;
}

// The vertex number the `landmarks` output lists for `name` (-1 when it is not listed).
long listedLandmark(const std::string& out, const std::string& name) {
  std::istringstream lines(out);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string word;
    long vertex = -1;
    if (words >> word && word == name && words >> vertex) return vertex;
  }
  return -1;
}

// The default hand as a script with `hand` (e.g. "HAND RIGHT DEFAULT DETAIL 6") builds it (app/shot.cpp).
hf::hand::HandModel scriptHand(const std::string& hand, hf::script::Side side = hf::script::Side::Right) {
  hf::script::SourceManager sources;
  hf::script::Diagnostics diagnostics;
  const hf::script::SourceFile& file = sources.addText("hand.hf", hand + "\n");
  const hf::script::Program program = hf::script::resolveCommands(hf::script::parseCommands(file, diagnostics), "hand.hf", diagnostics);
  EXPECT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources);
  const std::optional<hf::script::HandDecl>& decl = program.hands[static_cast<std::size_t>(side)];
  if (!decl) return {};
  hf::hand::HandModelOptions options;
  options.cellSize = decl->detailMillimetres * 0.001f;
  return hf::hand::buildDefaultHand(hf::skeleton::buildDefaultSkeleton(program), side, options);
}

TEST(Cli, LandmarksListsNamedVerticesForBothSides) {
  std::string right, left;
  ASSERT_EQ(runCli({"landmarks"}, &right), 0);
  ASSERT_EQ(runCli({"landmarks", "left"}, &left), 0);
  for (const char* name : {"THUMB_TIP", "INDEX_TIP", "PINKY_TIP", "PALM_CENTER"}) {
    EXPECT_NE(right.find(name), std::string::npos) << name;
    EXPECT_NE(left.find(name), std::string::npos) << name;
    EXPECT_EQ(listedLandmark(left, name), listedLandmark(right, name)) << name;  // LEFT mirrors RIGHT
  }
  // The header names the script command and its (default) detail; the numbers are the model's at
  // the default level of detail, which is the script's default.
  EXPECT_NE(right.find("HAND RIGHT DEFAULT DETAIL 3): 41610 vertices, 83216 triangles"), std::string::npos) << right;
  EXPECT_NE(left.find("HAND LEFT DEFAULT DETAIL 3)"), std::string::npos) << left;
  const hf::hand::HandModel model = hf::hand::buildDefaultHand(hf::skeleton::buildDefaultSkeleton(hf::script::Program{}), hf::script::Side::Right);
  ASSERT_FALSE(model.landmarks.empty());
  EXPECT_EQ(listedLandmark(right, model.landmarks[0].name), static_cast<long>(model.landmarks[0].vertex)) << right;
  EXPECT_EQ(listedLandmark(right, "INDEX_TIP"), hf::hand::findLandmark(scriptHand("HAND RIGHT DEFAULT"), "INDEX_TIP"));
  std::string out;
  EXPECT_EQ(runCli({"landmarks", "middle"}, &out), kExitUsage);
}

TEST(Cli, LandmarksDetailGivesTheNumbersOfThatScriptDetail) {
  std::string out;
  ASSERT_EQ(runCli({"landmarks", "--detail", "6"}, &out), 0) << out;
  EXPECT_NE(out.find("HAND RIGHT DEFAULT DETAIL 6): 10310 vertices, 20620 triangles"), std::string::npos) << out;
  const hf::hand::HandModel six = scriptHand("HAND RIGHT DEFAULT DETAIL 6");
  ASSERT_EQ(six.landmarks.size(), 49u);
  for (const hf::hand::Landmark& landmark : six.landmarks)
    EXPECT_EQ(listedLandmark(out, landmark.name), static_cast<long>(landmark.vertex)) << landmark.name;
  // 4.5 mm * 0.001f is not the float nearest 4.5 / 1000: the command computes the cell size as the
  // renderer does, so the numbers still match the script's.
  ASSERT_EQ(runCli({"landmarks", "LEFT", "--detail", "4.5"}, &out), 0) << out;
  EXPECT_NE(out.find("HAND LEFT DEFAULT DETAIL 4.5)"), std::string::npos) << out;
  EXPECT_EQ(listedLandmark(out, "PALM_CENTER"), hf::hand::findLandmark(scriptHand("HAND LEFT DEFAULT DETAIL 4.5", hf::script::Side::Left), "PALM_CENTER"));
}

TEST(Cli, LandmarksRejectsBadDetails) {
  for (const char* bad : {"0.1", "50", "abc", "nan"}) {
    std::string out;
    EXPECT_EQ(runCli({"landmarks", "--detail", bad}, &out), kExitUsage) << bad;
    EXPECT_NE(out.find("--detail"), std::string::npos) << bad << ": " << out;
    EXPECT_EQ(out.find("THUMB_TIP"), std::string::npos) << bad;
  }
  std::string out;
  EXPECT_EQ(runCli({"landmarks", "--detail"}, &out), kExitUsage);
  EXPECT_NE(out.find("--detail"), std::string::npos) << out;
  // In-process too (not only CLI11's check).
  LandmarksOptions options;
  options.detailMillimetres = 0.1;
  ::testing::internal::CaptureStderr();
  const int status = runLandmarks(options);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(status, kExitUsage);
  EXPECT_NE(err.find("--detail must be the cell size in millimetres, from 0.5 to 20, got 0.1"), std::string::npos) << err;
}

TEST(RenderCommand, SkeletonViewDrawsSegmentsAndJointsInsteadOfTheSkin) {
  TempDir dir;
  fs::path script = dir.write("arm.hf",
                              "HAND RIGHT DEFAULT\nRESOLUTION 64 48\nSAMPLES 1\n"
                              "CAMERA EYE 0.2 0.80 0\nCAMERA LOOKAT -0.19 0.80 0\nCAMERA FOV 30\n");
  RenderOptions options;
  options.script = script.string();
  options.frames = "1";
  options.formats = "exr";
  auto coverage = [&](const std::string& view) {
    options.view = view;
    options.output = (dir.path() / (view + ".####")).string();
    EXPECT_EQ(render(options).status, kExitOk) << view;
    hf::render::Frame frame = hf::image::readFrame(dir.path() / (view + ".0001.exr"));
    float sum = 0;
    for (int y = 0; y < frame.height; ++y)
      for (int x = 0; x < frame.width; ++x) sum += frame.at(x, y, 3);
    return sum;
  };
  float skin = coverage("shaded");
  float bones = coverage("skeleton");
  EXPECT_GT(skin, 100.0f);     // the hand fills much of the view
  EXPECT_GT(bones, 10.0f);     // the bones show
  EXPECT_LT(bones, skin / 2);  // and they are much thinner than the skin
  options.view = "x-ray";
  EXPECT_EQ(render(options).status, kExitUsage);
}

TEST(PoseCommand, ShowsTheAngleAnAutoSolverFoundAndAnUnreachableFacetFails) {
  // A plate 2 cm above the hanging index finger's tip: flexing the KNUCKLES1 swings the tip up
  // through it somewhere between 0 and 90 degrees.
  const hf::skeleton::Skeleton skeleton = hf::skeleton::buildDefaultSkeleton(hf::script::Program{});
  const hf::Vec3f tip = skeleton.joints[static_cast<std::size_t>(skeleton.tipOf(hf::script::Side::Right, hf::script::Finger::Index))].restPosition;
  auto script = [&](float above) {
    std::ostringstream s;
    s << "HAND RIGHT DEFAULT DETAIL 6\nOBJECT PLATE PLANE 0.6 AT " << tip.x << " " << tip.y + above << " " << tip.z << "\n"
      << "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0\n";
    return s.str();
  };
  TempDir dir;
  std::string out;
  const fs::path reachable = dir.write("reach.hf", script(0.02f));
  ASSERT_EQ(runCli({"pose", reachable.string(), "--frame", "24", "--joint", "RIGHT.INDEX.KNUCKLES1.FLEXION", "--format", "json"}, &out), 0) << out;
  const std::size_t at = out.find("\"RIGHT.INDEX.KNUCKLES1.FLEXION\": ");
  ASSERT_NE(at, std::string::npos) << out;
  const double angle = std::stod(out.substr(at + std::strlen("\"RIGHT.INDEX.KNUCKLES1.FLEXION\": ")));
  EXPECT_GT(angle, 5.0) << out;
  EXPECT_LT(angle, 90.0) << out;
  // A metre up: out of reach, a located error naming the closest angle, and nothing printed.
  const fs::path unreachable = dir.write("far.hf", script(1.0f));
  EXPECT_EQ(runCli({"pose", unreachable.string(), "--frame", "24"}, &out), kExitFailure);
  EXPECT_NE(out.find("far.hf:3:1: error: AUTO_F_1: no flexion of RIGHT.INDEX.KNUCKLES1 in [0, 90.000 degrees] brings vertex INDEX_TIP"),
            std::string::npos) << out;
  EXPECT_EQ(out.find("frame 24"), std::string::npos) << out;
  // check reports the same error.
  EXPECT_EQ(runCli({"check", unreachable.string()}, &out), kExitFailure);
  EXPECT_NE(out.find("AUTO_F_1: no flexion"), std::string::npos) << out;
}

TEST(RenderCommand, AHeldObjectMovesWithTheHandAndStaysWhereItWasLeft) {
  // A ball by the hanging right hand, held by the wrist from 1 to 2 s while the elbow bends (no HAND:
  // only the ball is drawn). Frames are compared at equal frame numbers (the sampling depends on it).
  const hf::skeleton::Skeleton skeleton = hf::skeleton::buildDefaultSkeleton(hf::script::Program{});
  const hf::Vec3f wrist = skeleton.joints[static_cast<std::size_t>(skeleton.find("RIGHT.WRIST"))].restPosition;
  std::ostringstream s;
  s << "RESOLUTION 96 72\nSAMPLES 1\nCAMERA EYE 0 1.1 2.2\nCAMERA LOOKAT -0.2 1.0 0\nCAMERA FOV 40\n"
    << "OBJECT BALL SPHERE 0.05 AT " << wrist.x + 0.06f << " " << wrist.y - 0.05f << " " << wrist.z << "\n"
    << "ELBOW RIGHT FLEXION 1 1 1 0\nELBOW RIGHT FLEXION 2 3 1 120\n";
  TempDir dir;
  const fs::path still = dir.write("still.hf", s.str() + "ELBOW RIGHT FLEXION 4 4 1 120\n");
  const fs::path held = dir.write("held.hf", s.str() + "ELBOW RIGHT FLEXION 4 4 1 120\nOBJECTS BALL INDEX RIGHT WRIST 1 2\n");
  // The same up to key 3 (so the same hold and release), the elbow opening again after it.
  const fs::path after = dir.write("after.hf", s.str() + "ELBOW RIGHT FLEXION 4 4 1 30\nOBJECTS BALL INDEX RIGHT WRIST 1 2\n");
  std::string out;
  for (const fs::path& script : {still, held, after})
    ASSERT_EQ(runCli({"render", script.string(), "-o", (dir.path() / (script.stem().string() + ".####.png")).string(), "--frames", "12,48,96", "-q"}, &out), 0) << out;
  auto same = [&](const std::string& a, const std::string& b) {
    return runCli({"diff", (dir.path() / a).string(), (dir.path() / b).string()}, &out) == 0;
  };
  EXPECT_TRUE(same("still.0012.png", "held.0012.png"));   // before the hold: where OBJECT put it
  EXPECT_FALSE(same("still.0048.png", "held.0048.png"));  // at 2 s, carried up with the forearm
  EXPECT_FALSE(same("still.0096.png", "held.0096.png"));  // after: not back at its place...
  EXPECT_TRUE(same("held.0096.png", "after.0096.png"));   // ...but where the hold left it, whatever the arm does
}

// From `check --contacts` output: per solved AUTO_*, its vertex's distance (mm) to the facet's plane
// and to the facet itself.
std::vector<std::pair<double, double>> solvedDistances(const std::string& out) {
  std::vector<std::pair<double, double>> found;
  for (std::size_t at = out.find(" solved "); at != std::string::npos; at = out.find(" solved ", at + 1)) {
    const std::size_t plane = out.find(" mm from facet ", at), facet = out.find(" mm from the facet itself", at);
    if (plane == std::string::npos || facet == std::string::npos) break;
    found.push_back({std::stod(out.substr(out.rfind(" at ", plane) + 4)), std::stod(out.substr(out.rfind('(', facet) + 1))});
  }
  return found;
}

// check --contacts --every-frame --max-depth 1 over a grasp script: it must pass, with `solves`
// AUTO_* each leaving its vertex within EPS (0.1 mm) of its facet's plane and of the facet itself.
// everyFrame false: at the keyframes only (where the grasps are solved and held).
std::string expectCleanGrasp(const fs::path& script, std::size_t solves, bool everyFrame = true) {
  std::string out;
  std::vector<std::string> args{"check", "--contacts", "--max-depth", "1", script.string()};
  if (everyFrame) args.insert(args.begin() + 2, "--every-frame");
  EXPECT_EQ(runCli(args, &out), 0) << out;
  const std::vector<std::pair<double, double>> solved = solvedDistances(out);
  for (const auto& [toPlane, toFacet] : solved) {
    EXPECT_LT(std::abs(toPlane), 0.1) << out;
    EXPECT_LT(toFacet, 0.1) << out;
  }
  EXPECT_EQ(solved.size(), solves) << out;
  return out;
}

TEST(CheckCommand, GraspAppleTouchesItsFacetsAndNeverPenetratesAMillimetre) {
  // scripts/grasp_apple.hf: every solved vertex within EPS of its facet at the grasp, and no hand
  // vertex deeper than 1 mm inside the apple (or the table) on any frame.
  const fs::path script = fs::path(HF_SOURCE_DIR) / "scripts/grasp_apple.hf";
  std::string out = expectCleanGrasp(script, 5);
  EXPECT_NE(out.find("frame 288"), std::string::npos);  // every frame to the end was looked at
  // --vertices lists the vertices inside, each with its depth (at the grasp, under a millimetre).
  ASSERT_EQ(runCli({"check", "--contacts", "--vertices", script.string()}, &out), 0) << out;
  const std::size_t listed = out.find("      vertex ");
  ASSERT_NE(listed, std::string::npos) << out;
  const double depth = std::stod(out.substr(out.find(": ", listed) + 2));
  EXPECT_GE(depth, 0.0);
  EXPECT_LT(depth, 1.0);
  // And the same limit fails a script whose grasp goes too deep.
  TempDir dir;
  std::string text;
  {
    std::ifstream in(script);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::string from = "AUTO_F_1 5 RIGHT MIDDLE MIDDLE_PAD3 APPLE 654 HOLD 10";  // the middle finger closes on into the apple
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "AUTO_F_1 5 RIGHT MIDDLE MIDDLE_PAD3 APPLE 654\nFINGER1 RIGHT MIDDLE FLEXION 10 10 1 60");
  const std::string apple = "../scenes/props/apple.glb";
  text.replace(text.find(apple), apple.size(), (fs::path(HF_SOURCE_DIR) / "scenes/props/apple.glb").string());
  const fs::path deep = dir.write("deep.hf", text);
  EXPECT_EQ(runCli({"check", "--contacts", "--every-frame", "--max-depth", "1", deep.string()}, &out), kExitFailure);
  EXPECT_NE(out.find("deeper than --max-depth 1.000 mm"), std::string::npos) << out;
}

TEST(CheckCommand, GraspGlassTouchesItsFacetsAndNeverPenetratesAMillimetre) {
  expectCleanGrasp(fs::path(HF_SOURCE_DIR) / "scripts/grasp_glass.hf", 3);
}

TEST(Cli, LandmarksOfAScriptAreWhereItsHandIsAtThatFrame) {
  TempDir dir;
  const fs::path script = dir.write("arm.hf", "HAND RIGHT DEFAULT DETAIL 6\nSHOULDER RIGHT FLEXION 1 1 1 0\nSHOULDER RIGHT FLEXION 2 2 1 90\n");
  std::string out;
  auto indexTip = [&](const std::vector<std::string>& args) {
    EXPECT_EQ(runCli(args, &out), 0) << out;
    const std::size_t at = out.find("INDEX_TIP");
    EXPECT_NE(at, std::string::npos) << out;
    std::istringstream line(out.substr(at));
    std::string name;
    long vertex = 0;
    hf::Vec3f p;
    line >> name >> vertex >> p.x >> p.y >> p.z;
    return p;
  };
  const hf::Vec3f rest = indexTip({"landmarks", "RIGHT", "--detail", "6"});
  const hf::Vec3f hanging = indexTip({"landmarks", "RIGHT", "--script", script.string(), "--frame", "24"});
  const hf::Vec3f raised = indexTip({"landmarks", "RIGHT", "--script", script.string(), "--frame", "48"});
  EXPECT_NE(out.find("at frame 48 (2 s)"), std::string::npos) << out;
  EXPECT_LT((hanging - rest).length(), 1e-3f);  // at rest the hand hangs as the default one
  EXPECT_GT(raised.z, rest.z + 0.4f);           // the arm raised forward carries the tip ahead
  EXPECT_GT(raised.y, rest.y + 0.4f);
  // A side the script has no hand for, and a bad script.
  EXPECT_EQ(runCli({"landmarks", "LEFT", "--script", script.string()}, &out), kExitFailure);
  EXPECT_NE(out.find("declares no LEFT hand"), std::string::npos) << out;
  const fs::path bad = dir.write("bad.hf", "HAND RIGHT DEFALT\n");
  EXPECT_EQ(runCli({"landmarks", "RIGHT", "--script", bad.string()}, &out), kExitFailure);
  EXPECT_NE(out.find("bad.hf:1:12: error"), std::string::npos) << out;
}

// Both hands in every subcommand: each arm shows in the shaded and the skeleton view (the right
// arm on the image's left, facing the actor), check --contacts and landmarks --script see both.
TEST(Cli, TwoHandsRenderCheckAndListLandmarks) {
  TempDir dir;
  const fs::path script = dir.write("two.hf",
                                    "HAND RIGHT DEFAULT DETAIL 8\nHAND LEFT DEFAULT DETAIL 8\nRESOLUTION 64 40\nSAMPLES 1\n"
                                    "SHOULDER RIGHT FLEXION 1 1 1 90\nSHOULDER LEFT FLEXION 1 1 1 90\n"
                                    "OBJECT ball SPHERE 0.03 AT 0 1.2 0.7\n"
                                    "CAMERA EYE 0 1.45 1.6\nCAMERA LOOKAT 0 1.4 0\nCAMERA FOV 50\n");
  for (const char* view : {"shaded", "skeleton"}) {
    RenderOptions options;
    options.script = script.string();
    options.output = (dir.path() / (std::string(view) + ".####.exr")).string();
    options.frames = "24";
    options.view = view;
    const Captured run = render(options);
    ASSERT_EQ(run.status, kExitOk) << view << ": " << run.err;
    const hf::render::Frame frame = hf::image::readFrame(dir.path() / (std::string(view) + ".0024.exr"));
    float halves[2] = {0, 0};
    for (int y = 0; y < frame.height; ++y)
      for (int x = 0; x < frame.width; ++x) halves[x < frame.width / 2 ? 0 : 1] += frame.at(x, y, 3);
    EXPECT_GT(halves[0], 5.0f) << view;  // the right arm
    EXPECT_GT(halves[1], 5.0f) << view;  // the left arm
  }
  std::string out;
  EXPECT_EQ(runCli({"check", "--contacts", script.string()}, &out), 0) << out;
  EXPECT_NE(out.find("LEFT fingertips"), std::string::npos) << out;
  EXPECT_NE(out.find("RIGHT fingertips"), std::string::npos) << out;
  std::string left, right;
  EXPECT_EQ(runCli({"landmarks", "LEFT", "--script", script.string()}, &left), 0) << left;
  EXPECT_EQ(runCli({"landmarks", "RIGHT", "--script", script.string()}, &right), 0) << right;
  // Raised forward, mirror images: the tips at opposite x, the same height and reach.
  auto tip = [](const std::string& listing) {
    std::istringstream line(listing.substr(listing.find("INDEX_TIP")));
    std::string name;
    long vertex = 0;
    hf::Vec3f p;
    line >> name >> vertex >> p.x >> p.y >> p.z;
    return p;
  };
  EXPECT_NEAR(tip(left).x, -tip(right).x, 1e-3f);
  EXPECT_NEAR(tip(left).y, tip(right).y, 1e-3f);
  EXPECT_GT(tip(left).z, 0.4f);
}

// ---- check --contacts: penetration both ways ----------------------------------------------------

namespace {

// A landmark of HAND RIGHT DEFAULT DETAIL 6 at rest.
hf::Vec3f restLandmark(const char* name) {
  hf::hand::HandModelOptions options;
  options.cellSize = 0.006f;
  const hf::hand::HandModel hand =
      hf::hand::buildDefaultHand(hf::skeleton::buildDefaultSkeleton(hf::script::Program{}), hf::script::Side::Right, options);
  return hand.skin.positions[static_cast<std::size_t>(hf::hand::findLandmark(hand, name))];
}

// From check --contacts output: the depth (mm) on the first line starting "  <pair>: ", or -1.
double pairDepth(const std::string& out, const std::string& pair) {
  const std::size_t at = out.find("  " + pair + ": ");
  if (at == std::string::npos) return -1;
  const std::size_t deepest = out.find("deepest ", at);
  return std::stod(out.substr(deepest + 8));
}

std::string fixed(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

// check --contacts in-process at a TBB thread count, with what it printed.
std::string checkAtThreads(const fs::path& script, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  CheckOptions options;
  options.script = script.string();
  options.contacts = true;
  options.everyFrame = true;
  ::testing::internal::CaptureStdout();
  const int status = runCheck(options);
  std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(status, kExitOk) << out;
  return out;
}

}  // namespace

// ---- issue 17: contacts that are true; check --contacts --strict, a failing AUTO_* no longer
// hiding the report, the facets subcommand --------------------------------------------------------

namespace {

// The hanging right index's tip, and a plate 2 cm above it that KNUCKLES1 swings the tip through,
// 60 cm square, centred `sideways` metres along x from above the tip.
std::string plateOverTheIndexTip(float sideways) {
  const hf::skeleton::Skeleton skeleton = hf::skeleton::buildDefaultSkeleton(hf::script::Program{});
  const hf::Vec3f tip = skeleton.joints[static_cast<std::size_t>(skeleton.tipOf(hf::script::Side::Right, hf::script::Finger::Index))].restPosition;
  std::ostringstream s;
  s << "HAND RIGHT DEFAULT DETAIL 6\nOBJECT PLATE PLANE 0.6 AT " << tip.x + sideways << " " << tip.y + 0.02f << " " << tip.z << "\n";
  return s.str();
}

}  // namespace

TEST(CheckCommand, ABladeThroughAFingerIsReportedAtItsDepthAndFailsMaxDepth) {
  // A 1.5 mm blade 7.6 mm into the straight middle finger from its pad (the finger's palmar side
  // faces +X at rest): the skin's vertices inside it are under 0.75 mm deep (half the blade), the
  // blade 7.3 mm inside the skin (grasp_test's Penetration.ABladeThroughAFinger... checks that
  // figure against an independent computation to 0.1 mm).
  const hf::Vec3f pad = restLandmark("MIDDLE_PAD2");
  TempDir dir;
  const fs::path script = dir.write("blade.hf", "HAND RIGHT DEFAULT DETAIL 6\nOBJECT BLADE BOX 0.0015 0.03 0.03 AT " + fixed(pad.x - 0.0076 + 0.015) + " " +
                                                     fixed(pad.y) + " " + fixed(pad.z) + " ROTATE 0 0 90\n");
  std::string out;
  EXPECT_EQ(runCli({"check", "--contacts", "--max-depth", "1", script.string()}, &out), kExitFailure) << out;
  const double skinInBlade = pairDepth(out, "RIGHT skin in BLADE"), bladeInSkin = pairDepth(out, "BLADE in RIGHT skin");
  EXPECT_GT(skinInBlade, 0.0) << out;
  EXPECT_LE(skinInBlade, 0.75) << out;
  EXPECT_GT(bladeInSkin, 7.2) << out;
  EXPECT_LT(bladeInSkin, 7.6) << out;
  EXPECT_NE(out.find("BLADE in RIGHT skin is 7."), std::string::npos) << out;
  EXPECT_NE(out.find("deeper than --max-depth 1.000 mm"), std::string::npos) << out;
  EXPECT_NE(out.find("at frame 1"), std::string::npos) << out;
  EXPECT_NE(out.find("frames deeper than 1 mm: 1"), std::string::npos) << out;
  // With a limit above it, it passes.
  EXPECT_EQ(runCli({"check", "--contacts", "--max-depth", "8", script.string()}, &out), 0) << out;
  // The same report at 1 and 2 threads.
  EXPECT_EQ(checkAtThreads(script, 1), checkAtThreads(script, 2));
}

TEST(CheckCommand, ABoxEdgeInTheSkinAndNailsInAnObjectAreReported) {
  // A cube's edge 0.73 mm into the back of the hand at its middle: no skin vertex need be inside
  // the cube, but its edge is inside the skin.
  const hf::Vec3f back = restLandmark("BACK_CENTER"), nail = restLandmark("INDEX_KNUCKLE3");
  TempDir dir;
  const fs::path edge = dir.write("edge.hf", "HAND RIGHT DEFAULT DETAIL 6\nOBJECT CUBE BOX 0.03 0.03 0.01 AT " +
                                                 fixed(back.x + 0.00073 - 0.015 * std::sqrt(2.0)) + " " + fixed(back.y) + " " + fixed(back.z) +
                                                 " ROTATE 0 0 45\n");
  std::string out;
  EXPECT_EQ(runCli({"check", "--contacts", edge.string()}, &out), 0) << out;
  const double cubeInSkin = pairDepth(out, "CUBE in RIGHT skin");
  EXPECT_GT(cubeInSkin, 0.3) << out;
  EXPECT_GT(cubeInSkin, pairDepth(out, "RIGHT skin in CUBE")) << out;
  EXPECT_NE(out.find("(CUBE in RIGHT skin, frame 1)"), std::string::npos) << out;
  // A slab pressed onto the back of the index fingertip, through the nail.
  const fs::path slab = dir.write("slab.hf", "HAND RIGHT DEFAULT DETAIL 6\nOBJECT SLAB BOX 0.01 0.01 0.02 AT " + fixed(nail.x + 0.001 - 0.005) + " " +
                                                 fixed(nail.y - 0.004) + " " + fixed(nail.z) + "\n");
  EXPECT_EQ(runCli({"check", "--contacts", slab.string()}, &out), 0) << out;
  EXPECT_GT(pairDepth(out, "RIGHT nails in SLAB"), 0.0) << out;
  EXPECT_GT(pairDepth(out, "SLAB in RIGHT nails"), 0.0) << out;
}

TEST(CheckCommand, AnObjectReleasedInsideATableIsReported) {
  // The wrist holds a ball from 1 to 2 s and lets go of it 4 mm into a table (top at y = 0.5).
  TempDir dir;
  const fs::path script = dir.write("table.hf", "HAND RIGHT DEFAULT DETAIL 6\nOBJECT TABLE BOX 0.5 0.04 0.4 AT 0.3 0.48 0.3\n"
                                                "OBJECT BALL SPHERE 0.03 AT 0.3 0.526 0.3\nELBOW RIGHT FLEXION 1 1 1 0\nELBOW RIGHT FLEXION 3 3 1 0\n"
                                                "OBJECTS BALL INDEX RIGHT WRIST 1 2\n");
  std::string out;
  EXPECT_EQ(runCli({"check", "--contacts", "--every-frame", "--max-depth", "1", script.string()}, &out), kExitFailure) << out;
  EXPECT_NEAR(pairDepth(out.substr(out.find("frame 72")), "BALL in TABLE"), 4.0, 0.02) << out;  // after the release
  EXPECT_NEAR(pairDepth(out, "TABLE in BALL"), 4.0, 0.1) << out;
  EXPECT_NE(out.find("object in object 4.0"), std::string::npos) << out;
  EXPECT_NE(out.find("BALL in TABLE is 4.0"), std::string::npos) << out;
  // Resting on it, touching: nothing, at any limit.
  const fs::path resting = dir.write("resting.hf", "HAND RIGHT DEFAULT DETAIL 6\nOBJECT TABLE BOX 0.5 0.04 0.4 AT 0.3 0.48 0.3\n"
                                                   "OBJECT BALL SPHERE 0.03 AT 0.3 0.53 0.3\nOBJECT APPLE " +
                                                       (fs::path(HF_SOURCE_DIR) / "scenes/props/apple.glb").string() + " AT 0.4 0.5 0.3\n");
  EXPECT_EQ(runCli({"check", "--contacts", "--max-depth", "0", resting.string()}, &out), 0) << out;
  EXPECT_NE(out.find("deepest: nothing inside anything"), std::string::npos) << out;
}

TEST(CheckCommand, AHandNearABallIsNotAPenetration) {
  const hf::Vec3f pad = restLandmark("MIDDLE_PAD2");
  TempDir dir;
  const fs::path script = dir.write("near.hf", "HAND RIGHT DEFAULT DETAIL 6\nOBJECT BALL SPHERE 0.02 AT " + fixed(pad.x + 0.021) + " " + fixed(pad.y) + " " +
                                                   fixed(pad.z) + "\n");
  std::string out;
  EXPECT_EQ(runCli({"check", "--contacts", "--max-depth", "0", script.string()}, &out), 0) << out;
  EXPECT_NE(out.find("summary: 1 frame; hand in object none; object in hand none; object in object none; frames deeper than 1 mm: 0"), std::string::npos)
      << out;
}

TEST(CheckCommand, TheGraspScriptsReportTheSameAtOneAndTwoThreads) {
  const fs::path script = fs::path(HF_SOURCE_DIR) / "scripts/grasp_apple.hf";
  const std::string one = checkAtThreads(script, 1);
  EXPECT_NE(one.find("APPLE in RIGHT skin"), std::string::npos) << one;
  EXPECT_EQ(one, checkAtThreads(script, 2));
}

TEST(CheckCommand, StrictFailsOnASolveOffItsFacetAndPassesOnOneOnIt) {
  TempDir dir;
  std::string out;
  // The plate round the tip's path: the tip crosses its plane 30 mm from facet 0 (the half x <= z)
  // and on facet 1; --strict passes for facet 1.
  const fs::path on = dir.write("on.hf", plateOverTheIndexTip(0.0f) + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 1\n");
  EXPECT_EQ(runCli({"check", "--contacts", "--strict", on.string()}, &out), 0) << out;
  EXPECT_NE(out.find("solved RIGHT.INDEX.KNUCKLES1 at key 1"), std::string::npos) << out;
  EXPECT_EQ(out.find("OFF THE FACET"), std::string::npos) << out;
  EXPECT_NE(out.find("on.hf: ok (0 warnings)"), std::string::npos) << out;
  // Moved 40 cm along x, the plate begins 10 cm beside the tip's path: the tip still meets its
  // plane (the paper's semantics), off the facet: a warning at the command, 1 with --strict.
  const fs::path off = dir.write("off.hf", plateOverTheIndexTip(0.4f) + "AUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 0\n");
  EXPECT_EQ(runCli({"check", "--contacts", off.string()}, &out), 0) << out;  // a warning only
  EXPECT_NE(out.find("off.hf:3:1: warning: AUTO_F_1: vertex INDEX_TIP reaches the plane of facet 0 of PLATE"), std::string::npos) << out;
  const std::size_t lies = out.find("but lies ");
  ASSERT_NE(lies, std::string::npos) << out;
  EXPECT_GT(std::stod(out.substr(lies + std::strlen("but lies "))), 30.0) << out;  // 46.0 mm: INDEX_TIP (the end of the finger) is far beside the plate
  EXPECT_NE(out.find(", OFF THE FACET"), std::string::npos) << out;
  EXPECT_EQ(runCli({"check", "--contacts", "--strict", off.string()}, &out), kExitFailure) << out;
  EXPECT_NE(out.find("off.hf: 1 AUTO_* solve ends off its facet (--strict)"), std::string::npos) << out;
  EXPECT_EQ(runCli({"check", "--strict", off.string()}, &out), kExitFailure) << out;  // without the report too
  EXPECT_EQ(runCli({"check", "--strict", on.string()}, &out), 0) << out;
}

TEST(CheckCommand, AnUnreachableAutoSolveNoLongerHidesTheRestOfTheReport) {
  TempDir dir;
  std::string out;
  // The index solves onto the plate; the middle finger is given a plate a metre away.
  const hf::skeleton::Skeleton skeleton = hf::skeleton::buildDefaultSkeleton(hf::script::Program{});
  const hf::Vec3f tip = skeleton.joints[static_cast<std::size_t>(skeleton.tipOf(hf::script::Side::Right, hf::script::Finger::Index))].restPosition;
  std::ostringstream far;
  far << "OBJECT FAR PLANE 0.1 AT " << tip.x << " " << tip.y + 1.0f << " " << tip.z << "\n";
  const fs::path script = dir.write("one_fails.hf", plateOverTheIndexTip(0.0f) + far.str() +
                                                        "AUTO_F_1 1 RIGHT MIDDLE MIDDLE_TIP FAR 0\nAUTO_F_1 1 RIGHT INDEX INDEX_TIP PLATE 1\n");
  EXPECT_EQ(runCli({"check", "--contacts", script.string()}, &out), kExitFailure) << out;
  EXPECT_NE(out.find("one_fails.hf:4:1: error: AUTO_F_1: no flexion of RIGHT.MIDDLE.KNUCKLES1"), std::string::npos) << out;
  EXPECT_NE(out.find("one_fails.hf:4: not solved RIGHT.MIDDLE.KNUCKLES1 at key 1 (the error above)"), std::string::npos) << out;
  EXPECT_NE(out.find("one_fails.hf:5: solved RIGHT.INDEX.KNUCKLES1 at key 1"), std::string::npos) << out;
  // The fingertip listing, one line per fingertip, each object within 10 cm named (FAR is a metre
  // off), and the bones.
  EXPECT_NE(out.find("RIGHT fingertips and bones: the nearest facet of each object within 100 mm"), std::string::npos) << out;
  const std::size_t index = out.find("    INDEX tip (vertex ");
  ASSERT_NE(index, std::string::npos) << out;
  const std::string line = out.substr(index, out.find('\n', index) - index);
  EXPECT_NE(line.find("PLATE "), std::string::npos) << line;
  EXPECT_EQ(line.find("FAR "), std::string::npos) << line;
  EXPECT_NE(out.find("    bone RIGHT.INDEX.KNUCKLES3 to RIGHT.INDEX.TIP: PLATE "), std::string::npos) << out;
  EXPECT_NE(out.find("deepest: "), std::string::npos) << out;
  EXPECT_NE(out.find("one_fails.hf: 1 error"), std::string::npos) << out;
}

TEST(Cli, FacetsListsAnObjectsFacetsWithCentresNormalsAndAreas) {
  TempDir dir;
  const fs::path script = dir.write("crate.hf", "OBJECT CRATE BOX 0.2 0.1 0.4 AT 1 2 3\nOBJECT BALL SPHERE 0.05\nCAMERA EYE 1 1 1 0 1 4\n");
  std::string out;
  ASSERT_EQ(runCli({"facets", script.string(), "crate"}, &out), 0) << out;
  EXPECT_NE(out.find("# CRATE at frame 24 (1 s): 12 facets"), std::string::npos) << out;
  // Facet 4, the top's half towards -X and +Z: centre (1 - 0.1/3, 2.05, 3 + 0.2/3), normal +Y,
  // area half of 0.2 x 0.4 m (40000 mm2).
  std::istringstream table(out);
  std::string line;
  std::map<int, std::vector<double>> rows;
  while (std::getline(table, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    int facet = 0;
    std::vector<double> values(7);
    fields >> facet;
    for (double& v : values) fields >> v;
    rows[facet] = values;
  }
  ASSERT_EQ(rows.size(), 12u) << out;
  const std::vector<double> top = rows[4];
  EXPECT_NEAR(top[0], 1 - 0.1 / 3, 1e-6);
  EXPECT_NEAR(top[1], 2.05, 1e-6);
  EXPECT_NEAR(top[2], 3 + 0.2 / 3, 1e-6);
  EXPECT_NEAR(top[3], 0, 1e-4);
  EXPECT_NEAR(top[4], 1, 1e-4);
  EXPECT_NEAR(top[5], 0, 1e-4);
  EXPECT_NEAR(top[6], 40000, 0.05);
  EXPECT_NEAR(rows[11][5], -1, 1e-4);  // -Z
  EXPECT_NEAR(rows[11][2], 3 - 0.2, 1e-6);
  // JSON: the same, with the frame and time.
  ASSERT_EQ(runCli({"facets", script.string(), "CRATE", "--format", "json", "--frame", "48"}, &out), 0) << out;
  const nlohmann::json json = nlohmann::json::parse(out.substr(out.find('{')));  // after the script's warnings, if any
  EXPECT_EQ(json["object"], "CRATE");
  EXPECT_EQ(json["frame"], 48);
  EXPECT_EQ(json["time"], 2.0);
  ASSERT_EQ(json["facets"].size(), 12u);
  EXPECT_EQ(json["facets"][4]["facet"], 4);
  EXPECT_NEAR(json["facets"][4]["centre"][0].get<double>(), 1 - 0.1 / 3, 1e-6);
  EXPECT_NEAR(json["facets"][4]["normal"][1].get<double>(), 1, 1e-6);
  EXPECT_NEAR(json["facets"][4]["area"].get<double>(), 0.04, 1e-7);  // square metres, of floats
  EXPECT_NEAR(json["facets"][0]["normal"][0].get<double>(), 1, 1e-6);  // +X
  // The sphere: 3968 facets.
  ASSERT_EQ(runCli({"facets", script.string(), "BALL", "--format", "json"}, &out), 0) << out;
  EXPECT_EQ(nlohmann::json::parse(out.substr(out.find('{')))["facets"].size(), 3968u);
  // Bad object, bad script, bad format.
  EXPECT_EQ(runCli({"facets", script.string(), "PEAR"}, &out), kExitFailure);
  EXPECT_NE(out.find("no OBJECT named 'PEAR' (its objects: CRATE, BALL)"), std::string::npos) << out;
  const fs::path bad = dir.write("bad.hf", "OBJECT CRATE BOX 0.2 0.1\n");
  EXPECT_EQ(runCli({"facets", bad.string(), "CRATE"}, &out), kExitFailure);
  EXPECT_NE(out.find("bad.hf:1:"), std::string::npos) << out;
  EXPECT_EQ(runCli({"facets", script.string(), "CRATE", "--format", "xml"}, &out), kExitUsage);
}

TEST(CheckCommand, TheShippedGraspScriptsSolveOnTheirFacets) {
  // Every AUTO_* of the shipped grasp scripts lands on its facet itself: no warning, --strict passes.
  for (const char* name : {"scripts/grasp_apple.hf", "scripts/grasp_glass.hf", "scripts/handover.hf"}) {
    std::string out;
    EXPECT_EQ(runCli({"check", "--strict", (fs::path(HF_SOURCE_DIR) / name).string()}, &out), 0) << out;
    EXPECT_EQ(out.find("from the facet itself"), std::string::npos) << out;
  }
}

// The shipped grasp scripts name their contacts by landmark (no raw vertex numbers), so they solve
// at any DETAIL: at their own DETAIL 6 and at DETAIL 3 (a copy), every solve on its facet and
// nothing deeper than a millimetre on any frame.
TEST(CheckCommand, GraspScriptsUseLandmarkNamesAndSolveAtDetail3And6) {
  TempDir dir;
  for (const auto& [name, solves] : {std::pair<std::string, std::size_t>{"grasp_apple.hf", 5}, {"grasp_glass.hf", 3}}) {
    std::string text;
    {
      std::ifstream in(fs::path(HF_SOURCE_DIR) / "scripts" / name);
      text.assign(std::istreambuf_iterator<char>(in), {});
    }
    // Every AUTO_* names its vertex: the word before the object's name is a landmark, not a number.
    std::istringstream lines(text);
    std::size_t autos = 0;
    for (std::string line; std::getline(lines, line);) {
      if (line.rfind("AUTO_", 0) != 0) continue;
      ++autos;
      std::istringstream words(line);
      std::vector<std::string> w{std::istream_iterator<std::string>(words), {}};
      const auto object = std::find_if(w.begin(), w.end(), [](const std::string& s) { return s == "APPLE" || s == "GLASS"; });
      ASSERT_NE(object, w.end()) << line;
      ASSERT_NE(object, w.begin()) << line;
      const std::string& vertex = *(object - 1);
      EXPECT_FALSE(std::isdigit(static_cast<unsigned char>(vertex[0]))) << line;
      EXPECT_NE(std::find(hf::hand::landmarkNames().begin(), hf::hand::landmarkNames().end(), vertex), hf::hand::landmarkNames().end()) << line;
    }
    EXPECT_EQ(autos, solves) << name;
    const std::string detail6 = "HAND RIGHT DEFAULT DETAIL 6";
    ASSERT_NE(text.find(detail6), std::string::npos) << name;
    // DETAIL 6 as shipped is checked over every frame by GraspApple... and GraspGlass...; here the
    // copy at DETAIL 3 is checked at its keyframes (every solve, and the held grasps).
    std::string three = text;
    three.replace(three.find(detail6), detail6.size(), "HAND RIGHT DEFAULT DETAIL 3");
    const std::string props = "../scenes/";
    for (std::size_t at = three.find(props); at != std::string::npos; at = three.find(props, at))
      three.replace(at, props.size(), (fs::path(HF_SOURCE_DIR) / "scenes").string() + "/");
    const std::string out = expectCleanGrasp(dir.write("three_" + name, three), solves, false);
    EXPECT_EQ(out.find("error"), std::string::npos) << out;
  }
}

// A glTF hand has every landmark too (placed on its skin around its own joints): `landmarks
// --script` lists them all (it listed only the five fingertips before).
TEST(Cli, LandmarksOfAGltfHandAreListedAndTakenByName) {
  TempDir dir;
  const std::string hand = "HAND RIGHT \"" + (fs::path(HF_SOURCE_DIR) / "scenes/webxr-generic-hand/right.glb").string() + "\"\n";
  const fs::path script = dir.write("gltf.hf", hand);
  std::string out;
  ASSERT_EQ(runCli({"landmarks", "RIGHT", "--script", script.string()}, &out), 0) << out;
  for (const std::string& name : hf::hand::landmarkNames()) EXPECT_GE(listedLandmark(out, name), 0) << name << "\n" << out;
}

// `pose --format json` is written with nlohmann::json: any script path (a tab, a quote) gives JSON
// that parses, with the parameters and every object.
TEST(PoseCommand, JsonParsesForAnyScriptPath) {
  TempDir dir;
  const fs::path script = dir.write("a\tpose \"quoted\" script.hf", "SHOULDER RIGHT FLEXION 1 2 1 30\nOBJECT ball SPHERE 0.05 AT 0.1 1.2 0.3\n");
  std::string out;
  ASSERT_EQ(runCli({"pose", script.string(), "--frame", "24", "--format", "json"}, &out), 0) << out;
  const nlohmann::json json = nlohmann::json::parse(out);  // throws (fails the test) on invalid JSON
  EXPECT_EQ(json.at("script").get<std::string>(), script.string());
  EXPECT_EQ(json.at("frame").get<int>(), 24);
  EXPECT_DOUBLE_EQ(json.at("time").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(json.at("parameters").at("RIGHT.SHOULDER.FLEXION").get<double>(), 30.0);
  ASSERT_EQ(json.at("objects").size(), 1u);
  EXPECT_EQ(json.at("objects")[0].at("name").get<std::string>(), "ball");  // as written
  EXPECT_TRUE(json.at("objects")[0].at("holder").is_null());
}

// Objects in `pose`: every object's world transform (4x4 row vectors, as the code uses them), its
// place as AT / ROTATE / SCALE, and its holder at that frame: the OBJECTS joint inside the interval,
// none before or after; the transform the shot's own (grasp::objectToWorldAt) to 1e-6.
TEST(PoseCommand, ObjectsWithTheirTransformAndHolderAtTheFrame) {
  const hf::skeleton::Skeleton skeleton = hf::skeleton::buildDefaultSkeleton(hf::script::Program{});
  const hf::Vec3f wrist = skeleton.joints[static_cast<std::size_t>(skeleton.find("RIGHT.WRIST"))].restPosition;
  std::ostringstream s;
  s << "HAND RIGHT DEFAULT DETAIL 8\n"
    << "OBJECT BALL SPHERE 0.04 AT " << wrist.x + 0.05f << " " << wrist.y - 0.05f << " " << wrist.z << "\n"
    << "OBJECT CRATE BOX 0.1 0.1 0.1 AT 0.3 0.05 0.2 ROTATE 10 20 30 SCALE 2\n"
    << "ELBOW RIGHT FLEXION 1 1 1 0\nELBOW RIGHT FLEXION 2 3 1 120\nELBOW RIGHT FLEXION 4 4 1 30\n"
    << "OBJECTS BALL INDEX RIGHT WRIST 1 2\n";
  TempDir dir;
  const fs::path script = dir.write("held.hf", s.str());
  const std::unique_ptr<shot::LoadedShot> loaded = shot::loadShot(script.string());
  ASSERT_TRUE(loaded->shot) << loaded->diagnostics.format(loaded->sources);
  ASSERT_FALSE(loaded->diagnostics.hasErrors()) << loaded->diagnostics.format(loaded->sources);
  // Frames 12 (0.5 s, before), 36 (1.5 s, held), 48 (2 s, the interval's last instant), 72 (3 s, after).
  for (const auto& [frame, holder] : {std::pair<int, const char*>{12, nullptr}, {36, "RIGHT.WRIST"}, {48, "RIGHT.WRIST"}, {72, nullptr}}) {
    std::string out;
    ASSERT_EQ(runCli({"pose", script.string(), "--frame", std::to_string(frame), "--format", "json"}, &out), 0) << out;
    const nlohmann::json json = nlohmann::json::parse(out);
    const nlohmann::json& objects = json.at("objects");
    ASSERT_EQ(objects.size(), 2u) << out;
    const nlohmann::json& ball = objects[0];
    EXPECT_EQ(ball.at("name").get<std::string>(), "BALL");
    if (holder) {
      EXPECT_EQ(ball.at("holder").get<std::string>(), holder) << frame;
    } else {
      EXPECT_TRUE(ball.at("holder").is_null()) << frame << ": " << ball.at("holder");
    }
    EXPECT_TRUE(objects[1].at("holder").is_null());
    loaded->shot->prepareFrame(frame);
    for (std::size_t o = 0; o < 2; ++o) {
      const hf::Mat44f& expected = loaded->shot->objectTransforms()[o];
      const nlohmann::json& rows = objects[o].at("transform");
      ASSERT_EQ(rows.size(), 4u);
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(rows[r][c].get<double>(), expected[r][c], 1e-6) << frame << " " << o << " " << r << c;
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(objects[o].at("position")[c].get<double>(), expected[3][c], 1e-6);
    }
  }
  // Held, the ball moved with the forearm; a crate nothing holds is where OBJECT put it, its ROTATE
  // and SCALE given back.
  std::string out;
  ASSERT_EQ(runCli({"pose", script.string(), "--frame", "72", "--format", "json"}, &out), 0) << out;
  const nlohmann::json after = nlohmann::json::parse(out).at("objects");
  EXPECT_GT(after[0].at("position")[1].get<double>(), wrist.y + 0.1);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(after[1].at("rotate")[c].get<double>(), 10.0 * (c + 1), 1e-3);
  EXPECT_NEAR(after[1].at("scale").get<double>(), 2.0, 1e-6);
  EXPECT_NEAR(after[1].at("position")[0].get<double>(), 0.3, 1e-6);
  // The table lists them too.
  ASSERT_EQ(runCli({"pose", script.string(), "--frame", "36"}, &out), 0) << out;
  EXPECT_NE(out.find("held by RIGHT.WRIST"), std::string::npos) << out;
  EXPECT_NE(out.find("ROTATE 10 20 30  SCALE 2  not held"), std::string::npos) << out;
}

// scripts/handover.hf over every frame: all eight AUTO_F_1 (four fingers of each hand) on their
// facets, no pair deeper than a millimetre, and the baton set down on the table (its corner just
// inside the table top, not floating above it).
TEST(CheckCommand, TheHandOverSolvesBothHandsAndSetsTheBatonDownOnTheTable) {
  const std::string out = expectCleanGrasp(fs::path(HF_SOURCE_DIR) / "scripts/handover.hf", 8);
  EXPECT_NE(out.find("solved LEFT.INDEX.KNUCKLES1 at key 6"), std::string::npos) << out;
  EXPECT_NE(out.find("solved RIGHT.INDEX.KNUCKLES1 at key 3"), std::string::npos) << out;
  const double set = pairDepth(out, "BATON in TABLE");
  EXPECT_GT(set, 0.0) << out;
  EXPECT_LT(set, 0.5) << out;
}
