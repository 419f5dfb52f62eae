// Resource limits (core/limits.h) enforced by the resolver and the render command, and the hot
// paths hostile scripts hit: key overrides, many objects, many lights, huge frames, and a camera
// that cannot render. Every hostile script is generated here at run time.
#include "app/commands.h"
#include "shot/shot.h"
#include "cli_test_support.h"
#include "core/limits.h"
#include "render/renderer.h"
#include "script/frame_budget.h"
#include "script/parser.h"
#include "script/resolve.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>

namespace {

using hf::ResourceLimits;
using hf::Vec3f;
using hf::test::TempDir;
namespace script = hf::script;

struct Parsed {
  script::SourceManager sources;
  script::Diagnostics diagnostics;
  script::Program program;
  std::string messages() const { return diagnostics.format(sources); }
  // The first error, or nullptr.
  const script::Diagnostic* firstError() const {
    for (const script::Diagnostic& d : diagnostics.all())
      if (d.severity == script::Severity::Error) return &d;
    return nullptr;
  }
};

std::unique_ptr<Parsed> parse(const std::string& text, const ResourceLimits& limits = {}) {
  auto parsed = std::make_unique<Parsed>();
  const script::SourceFile& file = parsed->sources.addText("test.hf", text);
  parsed->program = script::resolveCommands(script::parseCommands(file, parsed->sources, parsed->diagnostics, limits), "test.hf",
                                            parsed->diagnostics, limits);
  return parsed;
}

// Peak resident memory, from Linux's /proc/self/status: reset the peak to the current size, run,
// read the peak back. Memory, not time: a real bound the code either keeps or does not.
std::uint64_t statusKilobytes(const std::string& field) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind(field + ":", 0) == 0) return std::stoull(line.substr(field.size() + 1));
  return 0;
}
bool resetPeakMemory() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.flush();
  return static_cast<bool>(clear);
}
// AddressSanitizer keeps freed memory in quarantine (256 MB by default), which resident sizes
// then count: the memory bounds are measured in the Release build only.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

// Bytes the peak grew by while `work` ran (0 when the peak cannot be reset or is not meaningful:
// the caller skips).
template <typename Work>
std::uint64_t peakGrowth(Work&& work) {
  if (kSanitized || !resetPeakMemory()) return 0;
  const std::uint64_t before = statusKilobytes("VmRSS");
  work();
  const std::uint64_t peak = statusKilobytes("VmHWM");
  return peak > before ? (peak - before) * 1024 : 0;
}

// `calls` calls of a user-defined command that sets the same 100,000 keys (0 .. 99999) of one
// finger joint to the call's number: all but the first call's keys are overrides.
std::string repeatedRange(int calls) {
  std::string text = "DEFINE RANGE $v\n  FINGER23 RIGHT INDEX KNUCKLES2 0 99999 1 $v\nEND\n";
  for (int i = 1; i <= calls; ++i) text += "RANGE " + std::to_string(i % 90) + "\n";
  return text;
}

// ---- keys ----

TEST(KeysLimit, TheCommandThatWouldPassTheLimitIsALocatedErrorAndWritesNothing) {
  ResourceLimits limits;
  limits.keys = 1'000'000;  // ten calls of 100,000 keys fit; the eleventh does not
  auto parsed = parse(repeatedRange(20), limits);
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << parsed->messages();
  const script::Diagnostic* error = parsed->firstError();
  EXPECT_EQ(error->loc.line, 2);  // FINGER23 in the body, with a note at the call
  EXPECT_EQ(error->loc.col, 3);
  EXPECT_NE(error->message.find("1000000"), std::string::npos) << error->message;
  EXPECT_NE(error->message.find("--limit keys="), std::string::npos) << error->message;
  const std::string messages = parsed->messages();
  EXPECT_NE(messages.find("test.hf:14:1: note: in RANGE called here"), std::string::npos) << messages;  // the 11th call
  // Once reported, later calls add nothing: ten calls' worth, deduplicated, the last call's value.
  const script::Track* track = parsed->program.findTrack("RIGHT.INDEX.KNUCKLES2.FLEXION");
  ASSERT_NE(track, nullptr);
  ASSERT_EQ(track->keys.size(), 100'000u);
  EXPECT_EQ(track->keys.front().value, 10);
  EXPECT_EQ(track->keys.back().key, 99'999);
}

TEST(KeysLimit, OverridesCountAndTheLimitItselfIsAllowed) {
  ResourceLimits limits;
  limits.keys = 200'000;
  EXPECT_FALSE(parse(repeatedRange(2), limits)->diagnostics.hasErrors());
  // One more key on any track, and the CAMERA's three tracks count three keys per key number.
  auto one = parse(repeatedRange(2) + "WRIST RIGHT FLEXION 1 1 1 10\n", limits);
  ASSERT_EQ(one->diagnostics.errorCount(), 1) << one->messages();
  EXPECT_EQ(one->firstError()->loc.line, 6);
  limits.keys = 6;
  EXPECT_FALSE(parse("CAMERA EYE 1 2 1 0 1 3\n", limits)->diagnostics.hasErrors());
  auto camera = parse("CAMERA EYE 1 2 1 0 1 3\nCAMERA FOV 1 1 1 30\n", limits);
  ASSERT_EQ(camera->diagnostics.errorCount(), 1) << camera->messages();
  EXPECT_EQ(camera->firstError()->loc.line, 2);
  // KEY commands write keys too.
  limits.keys = 2;
  auto timings = parse("KEY 1 1\nKEY 2 2\nKEY 3 3\n", limits);
  ASSERT_EQ(timings->diagnostics.errorCount(), 1) << timings->messages();
  EXPECT_EQ(timings->firstError()->loc.line, 3);
  EXPECT_EQ(ResourceLimits{}.keys, 10'000'000u);
}

// The 422-byte script of the report: one range overridden again and again. Ninety calls (nine
// million keys written, within the default limit) must cost what its 100,000 distinct keys cost,
// not a buffered copy of every override (40 bytes a key: 360 MB for nine million).
TEST(KeyOverrides, MemoryIsBoundedByTheDistinctKeys) {
  if (kSanitized) GTEST_SKIP() << "resident sizes include the sanitizer's quarantine";
  const std::string text = repeatedRange(90);
  std::unique_ptr<Parsed> parsed;
  const std::uint64_t growth = peakGrowth([&] { parsed = parse(text); });
  if (growth == 0) GTEST_SKIP() << "cannot measure the peak resident size here";
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const script::Track* track = parsed->program.findTrack("RIGHT.INDEX.KNUCKLES2.FLEXION");
  ASSERT_EQ(track->keys.size(), 100'000u);
  EXPECT_EQ(track->keys[5].value, 0);  // the 90th call: 90 % 90
  EXPECT_LT(growth, 100ull << 20) << "peak grew by " << growth / (1 << 20) << " MB";
}

// Whatever the order keys are written in, the last write of a key wins and the keys end sorted.
TEST(KeyOverrides, TheLastWriteWinsInAnyOrder) {
  std::mt19937 random(19);
  std::map<int, int> expected;
  std::string text;
  for (int command = 0; command < 3000; ++command) {
    const int first = static_cast<int>(random() % 5000), step = 1 + static_cast<int>(random() % 7);
    const int last = first + static_cast<int>(random() % 400);
    const int value = command % 170 - 85;
    text += "ELBOW LEFT FLEXION " + std::to_string(first) + " " + std::to_string(last) + " " + std::to_string(step) + " " +
            std::to_string(value) + "\n";
    for (int key = first; key <= last; key += step) expected[key] = value;
  }
  auto parsed = parse(text);
  ASSERT_FALSE(parsed->diagnostics.hasErrors());
  const script::Track* track = parsed->program.findTrack("LEFT.ELBOW.FLEXION");
  ASSERT_EQ(track->keys.size(), expected.size());
  std::size_t i = 0;
  for (const auto& [key, value] : expected) {
    ASSERT_EQ(track->keys[i].key, key) << i;
    ASSERT_EQ(track->keys[i].value, value) << "key " << key;
    ++i;
  }
}

// ---- frames ----

TEST(FrameBudget, AFourKFrameWithEveryAovAt1024SamplesFitsTheDefaults) {
  script::FrameShape shape{4096, 2160, 1024, script::kAllAovChannels, true, true};
  EXPECT_FALSE(script::checkFrameBudget(shape, ResourceLimits{}));
  EXPECT_FALSE(parse("RESOLUTION 4096 2160\nSAMPLES 1024\n")->diagnostics.hasErrors());
  // What the estimate counts: two films of 15 float channels, the EXR's half RGBA, the PNG's RGB.
  const std::uint64_t pixels = 4096ull * 2160;
  EXPECT_EQ(script::estimateFrame(shape).bytes, pixels * (2 * 15 * 4 + 4 * 2 + 3));
  EXPECT_EQ(script::estimateFrame(shape).samples, pixels * 1024);
}

TEST(FrameBudget, TheEstimateCountsTheRenderersChannels) {
  EXPECT_EQ(hf::render::frameChannels(hf::render::kAovAll).size(), 4u + script::kAllAovChannels);
}

TEST(FrameBudget, Resolution16384IsALocatedErrorAtResolution) {
  auto parsed = parse("SAMPLES 4\nRESOLUTION 16384 16384\n");
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << parsed->messages();
  const script::Diagnostic* error = parsed->firstError();
  EXPECT_EQ(error->loc.line, 2);
  EXPECT_EQ(error->loc.col, 1);
  EXPECT_NE(error->message.find("--limit frame-memory="), std::string::npos) << error->message;
  // A PNG-only shot holds no AOVs: the same frame is 2 x 16 + 3 bytes a pixel, 8.8 GiB, still over.
  EXPECT_TRUE(parse("OUTPUT f.####.png\nRESOLUTION 16384 16384\n")->diagnostics.hasErrors());
  // 8192 x 8192 as a PNG only (2.2 GiB) fits; as an EXR with every AOV (exactly 8 GiB, 128 bytes a
  // pixel) it is at the limit, which is allowed; as both (8.2 GiB) it is over.
  EXPECT_FALSE(parse("RESOLUTION 8192 8192\nOUTPUT f.####.png\n")->diagnostics.hasErrors());
  EXPECT_FALSE(parse("RESOLUTION 8192 8192\nOUTPUT f.####.exr\n")->diagnostics.hasErrors());
  EXPECT_TRUE(parse("RESOLUTION 8192 8192\nOUTPUT f.####\n")->diagnostics.hasErrors());
  ResourceLimits raised;
  raised.frameMemory = 64ull << 30;
  EXPECT_FALSE(parse("RESOLUTION 16384 16384\n", raised)->diagnostics.hasErrors());
}

TEST(FrameBudget, SamplesPerFrameIsALocatedErrorAtSamples) {
  auto parsed = parse("RESOLUTION 4096 2160\nSAMPLES 4096\n");  // 3.6e10 samples
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << parsed->messages();
  EXPECT_EQ(parsed->firstError()->loc.line, 2);
  EXPECT_NE(parsed->firstError()->message.find("--limit samples-per-frame="), std::string::npos) << parsed->firstError()->message;
  // Without SAMPLES the resolution is to blame.
  ResourceLimits limits;
  limits.samplesPerFrame = 1000;
  auto resolution = parse("RESOLUTION 16 16\n", limits);  // 16 x 16 x 16 = 4096
  ASSERT_EQ(resolution->diagnostics.errorCount(), 1) << resolution->messages();
  EXPECT_EQ(resolution->firstError()->loc.line, 1);
}

// The command line's --resolution, --spp and --aov are checked too, before anything renders.
TEST(FrameBudget, RenderChecksItsOverrides) {
  TempDir dir;
  hf::app::RenderOptions options;
  options.script = dir.write("shot.hf", "RESOLUTION 32 32\nSAMPLES 1\nOBJECT ball SPHERE 0.5\n").string();
  options.output = (dir.path() / "out" / "shot.####").string();
  options.frames = "1";
  options.limits.frameMemory = 4ull << 20;  // 4 MiB
  options.resolution = "256x256";           // 256 x 256 x 131 bytes: 8.2 MiB
  hf::test::Captured result = hf::test::render(options);
  EXPECT_EQ(result.status, hf::app::kExitFailure) << result.err;
  EXPECT_NE(result.err.find("--limit frame-memory="), std::string::npos) << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out" / "shot.0001.exr"));
  options.aovs = "none";  // 256 x 256 x (2 x 16 + 8 + 3) bytes: 2.7 MiB
  result = hf::test::render(options);
  EXPECT_EQ(result.status, hf::app::kExitOk) << result.err;
  options.limits.samplesPerFrame = 100'000;
  options.samples = 2;  // 131,072 samples
  result = hf::test::render(options);
  EXPECT_EQ(result.status, hf::app::kExitFailure) << result.err;
  EXPECT_NE(result.err.find("--limit samples-per-frame="), std::string::npos) << result.err;
}

// ---- objects and lights ----

std::string spheres(int count, bool sameSize = true) {
  std::string text;
  for (int i = 0; i < count; ++i)
    text += "OBJECT s" + std::to_string(i) + " SPHERE " + (sameSize ? "0.01" : std::to_string(0.01 + i * 1e-5)) + " AT " +
            std::to_string(i % 32 * 0.03) + " " + std::to_string(i / 32 * 0.03) + " 0\n";
  return text;
}

TEST(ObjectsLimit, TheObjectPastTheLimitIsALocatedError) {
  EXPECT_FALSE(parse(spheres(1024))->diagnostics.hasErrors());
  auto parsed = parse(spheres(1030));
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << parsed->messages();  // reported once
  EXPECT_EQ(parsed->firstError()->loc.line, 1025);
  EXPECT_NE(parsed->firstError()->message.find("--limit objects="), std::string::npos) << parsed->firstError()->message;
  EXPECT_EQ(parsed->program.objects.size(), 1024u);
  ResourceLimits raised;
  raised.objects = 1030;
  EXPECT_FALSE(parse(spheres(1030), raised)->diagnostics.hasErrors());
}

std::string lights(int count) {
  std::string text;
  for (int i = 0; i < count; ++i) text += "LIGHT l" + std::to_string(i) + " POINT 0 " + std::to_string(i % 100) + " 1\n";
  return text;
}

TEST(LightsLimit, TheLightPastTheLimitIsALocatedError) {
  EXPECT_FALSE(parse(lights(1024))->diagnostics.hasErrors());
  auto parsed = parse(lights(1100));
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << parsed->messages();
  EXPECT_EQ(parsed->firstError()->loc.line, 1025);
  EXPECT_NE(parsed->firstError()->message.find("--limit lights="), std::string::npos) << parsed->firstError()->message;
}

// Names are looked up in a hash table: 20,000 lights and objects (limits raised), with a duplicate
// of the first name, in another case, at the end of each.
TEST(Names, DuplicatesAreFoundAmongTwentyThousand) {
  ResourceLimits raised;
  raised.lights = raised.objects = 30'000;
  auto parsed = parse(lights(20'000) + "LIGHT L0 SUN 0 -1 0\n" + spheres(20'000) + "OBJECT S0 BOX 1 1 1\n" +
                          "MATERIAL S19999 ROUGHNESS 0.2\nMATERIAL s20000 ROUGHNESS 0.2\n",
                      raised);
  ASSERT_EQ(parsed->diagnostics.errorCount(), 3) << parsed->messages();
  std::vector<int> lines;
  for (const script::Diagnostic& d : parsed->diagnostics.all())
    if (d.severity == script::Severity::Error) lines.push_back(d.loc.line);
  EXPECT_EQ(lines, (std::vector<int>{20'001, 40'002, 40'004})) << parsed->messages();
  ASSERT_EQ(parsed->program.materials.size(), 2u);
  EXPECT_EQ(parsed->program.materials[0].objectIndex, 19'999);
  EXPECT_EQ(parsed->program.materials[1].objectIndex, -1);
}

// The report's 16,384 small spheres: each had its own copy of the mesh in the scene and its own
// BVH (550 KB and several milliseconds apiece). Primitives now share one prototype of their unit
// shape, sized by their instance transform; an object with a MATERIAL has its own.
TEST(ObjectSharing, PrimitivesShareOnePrototypePerShape) {
  TempDir dir;
  const std::string text = spheres(300, false) + "OBJECT big SPHERE 0.5 AT 0 2 0\nOBJECT other SPHERE 0.01 COLOR 1 0 0\n"
                                                 "OBJECT tinted SPHERE 0.01\nMATERIAL tinted ROUGHNESS 0.9\n"
                                                 "OBJECT crate BOX 1 2 3 AT 5 0 0\nOBJECT box2 BOX 0.1 0.1 0.1\n";
  const std::unique_ptr<hf::shot::LoadedShot> loaded = hf::shot::loadShot(dir.write("shot.hf", text).string());
  ASSERT_FALSE(loaded->diagnostics.hasErrors()) << loaded->diagnostics.format(loaded->sources);
  const hf::shot::Shot& shot = *loaded->shot;
  // The 302 plain spheres (COLOR is the instance's), the tinted one, the boxes.
  EXPECT_EQ(shot.scene().prototypeCount(), 3u);
  EXPECT_EQ(shot.scene().instanceCount(), 305u);
  // Each object's own asset is at its size (the solvers and `facets` read these).
  ASSERT_EQ(shot.objectModels().size(), 305u);
  EXPECT_FLOAT_EQ(shot.objectModels()[300].meshes.at(0).positions.at(0).y, 0.5f);
  EXPECT_FLOAT_EQ(shot.objectModels()[7].meshes.at(0).positions.at(0).y, 0.01f + 7e-5f);
  EXPECT_FLOAT_EQ(shot.objectModels()[302].meshes.at(0).material.roughness, 0.9f);
  EXPECT_NE(shot.objectModels()[301].meshes.at(0).material.roughness, 0.9f);
  // The scene places the unit shapes at the objects' sizes: rays meet the big sphere's top at
  // y = 2.5 and the crate's face at x = 5.5.
  hf::render::RenderSettings settings;
  settings.width = settings.height = 1;
  settings.samples = 1;
  hf::render::Camera above;
  above.eye = Vec3f(0, 10, 0);
  above.lookAt = Vec3f(0, 0, 0);
  above.up = Vec3f(0, 0, -1);
  above.fovDegrees = 0.01f;
  hf::render::Frame frame = hf::render::renderFrame(shot.scene(), above, shot.lighting(), settings);
  EXPECT_NEAR(frame.at(0, 0, static_cast<std::size_t>(frame.channelIndex("Z"))), 7.5f, 1e-4f);
  hf::render::Camera side = above;
  side.eye = Vec3f(10, 0.5f, 0);
  side.lookAt = Vec3f(5, 0.5f, 0);
  side.up = Vec3f(0, 1, 0);
  frame = hf::render::renderFrame(shot.scene(), side, shot.lighting(), settings);
  EXPECT_NEAR(frame.at(0, 0, static_cast<std::size_t>(frame.channelIndex("Z"))), 4.5f, 1e-4f);
}

TEST(ObjectSharing, ThousandSpheresCostModestMemory) {
  TempDir dir;
  const std::string path = dir.write("shot.hf", spheres(1024, false)).string();
  std::unique_ptr<hf::shot::LoadedShot> loaded;
  const std::uint64_t growth = peakGrowth([&] { loaded = hf::shot::loadShot(path); });
  if (growth == 0) GTEST_SKIP() << "cannot measure the peak resident size here";
  ASSERT_FALSE(loaded->diagnostics.hasErrors());
  // Each object keeps its own 3968-facet mesh (95 KB, for the solvers and check --contacts).
  EXPECT_LT(growth, 250ull << 20) << "peak grew by " << growth / (1 << 20) << " MB";
}

// ---- the camera ----

struct Checked {
  std::unique_ptr<hf::shot::LoadedShot> loaded;
  std::string messages;
  const script::Diagnostic* firstError() const {
    for (const script::Diagnostic& d : loaded->diagnostics.all())
      if (d.severity == script::Severity::Error) return &d;
    return nullptr;
  }
};
Checked check(const TempDir& dir, const std::string& text) {
  Checked checked;
  checked.loaded = hf::shot::loadShot(dir.write("shot.hf", "OBJECT ball SPHERE 0.2\n" + text).string());
  checked.messages = checked.loaded->diagnostics.format(checked.loaded->sources);
  return checked;
}

TEST(CameraCheck, AZeroUpIsAnErrorAtItsCommand) {
  TempDir dir;
  Checked checked = check(dir, "FRAMES 1 3\nCAMERA UP 0 0 0\n");
  ASSERT_EQ(checked.loaded->diagnostics.errorCount(), 1) << checked.messages;
  EXPECT_EQ(checked.firstError()->loc.line, 3);
  EXPECT_NE(checked.firstError()->message.find("UP"), std::string::npos) << checked.messages;
  EXPECT_NE(checked.firstError()->message.find("zero"), std::string::npos) << checked.messages;
}

TEST(CameraCheck, AnUpAlongTheViewIsAnErrorAtTheCommandThatMadeIt) {
  TempDir dir;
  // Looking straight down with the default UP (0 1 0): the EYE is to blame.
  Checked down = check(dir, "CAMERA LOOKAT 0 0 0\nCAMERA EYE 0 5 0\n");
  ASSERT_EQ(down.loaded->diagnostics.errorCount(), 1) << down.messages;
  EXPECT_EQ(down.firstError()->loc.line, 3);
  EXPECT_NE(down.firstError()->message.find("parallel"), std::string::npos) << down.messages;
  // An UP along the view direction: the UP.
  Checked along = check(dir, "CAMERA UP 0 0.9 3.5\n");
  ASSERT_EQ(along.loaded->diagnostics.errorCount(), 1) << along.messages;
  EXPECT_EQ(along.firstError()->loc.line, 2);
  Checked same = check(dir, "CAMERA EYE 0 0.3 0\n");  // the default LOOKAT
  ASSERT_EQ(same.loaded->diagnostics.errorCount(), 1) << same.messages;
  EXPECT_EQ(same.firstError()->loc.line, 2);
}

TEST(CameraCheck, KeyedUpZeroAtOneKey) {
  TempDir dir;
  Checked checked = check(dir, "CAMERA UP 0 0 1 0 1 0\nCAMERA UP 2 2 1 0 0 0\nCAMERA UP 4 4 1 0 1 0\n");
  ASSERT_EQ(checked.loaded->diagnostics.errorCount(), 1) << checked.messages;
  EXPECT_EQ(checked.firstError()->loc.line, 3);
  EXPECT_NE(checked.firstError()->message.find("key 2"), std::string::npos) << checked.messages;
}

// Keys at which the camera is fine, and one frame between them at which it looks straight down.
TEST(CameraCheck, AFrameBetweenKeysThatCannotRenderIsAnError) {
  TempDir dir;
  Checked checked = check(dir, "CAMERA LOOKAT 0 0 0\nCAMERA EYE 0 0 1 -1 5 0\nCAMERA EYE 2 2 1 1 5 0\n");
  ASSERT_EQ(checked.loaded->diagnostics.errorCount(), 1) << checked.messages;
  EXPECT_NE(checked.firstError()->message.find("frame 24"), std::string::npos) << checked.messages;
  // A camera that never fails: the same move, off to the side.
  Checked fine = check(dir, "CAMERA LOOKAT 0 0 0\nCAMERA EYE 0 0 1 -1 5 1\nCAMERA EYE 2 2 1 1 5 1\n");
  EXPECT_FALSE(fine.loaded->diagnostics.hasErrors()) << fine.messages;
}

}  // namespace
