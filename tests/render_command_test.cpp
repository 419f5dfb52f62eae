// The render subcommand, in-process (runRender): the frames and files it writes, AOVs, threads,
// --skip-existing, bad scripts and options, hands, the skeleton view and held objects.
#include "app/commands.h"
#include "cli_test_support.h"
#include "image/image_io.h"
#include "render/renderer.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::app;

namespace {

using hf::test::Captured;
using hf::test::render;
using hf::test::runCli;
using hf::test::TempDir;
using hf::test::listFiles;
using hf::test::kSmallScene;

}  // namespace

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
  // The default AOVs (Z, N, P, albedo); OpenEXR stores channels sorted, readFrame puts R G B A first.
  std::vector<std::string> names = exr.channelNames, expected = hf::render::frameChannels(hf::render::kAovDefault);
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
  options.aovs = "default,crypto";
  options.output = (dir.path() / "d.####.exr").string();
  result = render(options);
  ASSERT_EQ(result.status, kExitOk) << result.err;
  names = hf::image::readFrame(dir.path() / "d.0001.exr").channelNames;
  EXPECT_EQ(names.size(), 4u + 10u + 36u);  // RGBA, Z N P albedo, three Cryptomatte layers of 12
  EXPECT_NE(std::find(names.begin(), names.end(), "CryptoObject00.R"), names.end());
  EXPECT_EQ(std::find(names.begin(), names.end(), "id"), names.end());
  for (const char* bad : {"N,normals", "", "Z,", "none,Z", "default,", "crypto,none"}) {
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
