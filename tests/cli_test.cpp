// The handfactory executable run as a child process: help and usage errors, diff's exit codes,
// an interrupted render that resumes, the landmarks and facets subcommands, and two hands in
// every subcommand.
#include "app/commands.h"
#include "cli_test_support.h"
#include "hand/landmarks.h"
#include "hand/procedural_hand.h"
#include "image/image_io.h"
#include "render/frame.h"
#include "script/parser.h"
#include "script/resolve.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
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

}  // namespace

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
  EXPECT_NE(right.find("HAND RIGHT DEFAULT DETAIL 3): 15936 vertices, 31868 triangles"), std::string::npos) << right;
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
  EXPECT_NE(out.find("HAND RIGHT DEFAULT DETAIL 6): 6733 vertices, 13462 triangles"), std::string::npos) << out;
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
