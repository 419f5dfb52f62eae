// The script language around the commands: INCLUDE, user-defined commands (macros), the warnings,
// the keyword table, the fuzzer's regressions and the limit on kept diagnostics.
#include "temp_dir.h"
#include "script/keywords.h"
#include "script/parser.h"
#include "script/resolve.h"

#include "script_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace hf::script;
using namespace hf::script::testing;
namespace fs = std::filesystem;

namespace {

using hf::test::TempDir;

}  // namespace

TEST(Includes, FilesAreReadRelativeToTheIncludingFile) {
  TempDir dir;
  dir.write("lib/camera.hf", "CAMERA FOV 30\nINCLUDE lights.hf\n");
  dir.write("lib/lights.hf", "LIGHT key SUN 0 -1 0\n");
  fs::path script = dir.write("shot.hf", "INCLUDE lib/camera.hf\nFPS 25\n");
  SourceManager sources;
  Diagnostics diagnostics;
  Program program = loadScript(script, sources, diagnostics);
  ASSERT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources);
  EXPECT_EQ(program.findTrack("CAMERA.FOV")->restValue, 30);
  EXPECT_EQ(program.lights.size(), 1u);
  EXPECT_EQ(program.fps, 25);
}

TEST(Includes, ErrorsPointIntoTheIncludedFile) {
  TempDir dir;
  dir.write("part.hf", "FPS 24\nFPS fast\n");
  fs::path script = dir.write("shot.hf", "INCLUDE part.hf\n");
  SourceManager sources;
  Diagnostics diagnostics;
  loadScript(script, sources, diagnostics);
  ASSERT_EQ(diagnostics.errorCount(), 1);
  std::string text = diagnostics.format(sources);
  EXPECT_NE(text.find("part.hf:2:5: error: FPS"), std::string::npos) << text;
  EXPECT_NE(text.find("    FPS fast\n"), std::string::npos) << text;
}

TEST(Includes, CyclesMissingFilesAndBadArguments) {
  TempDir dir;
  dir.write("a.hf", "INCLUDE b.hf\n");
  dir.write("b.hf", "INCLUDE a.hf\n");
  SourceManager sources;
  Diagnostics diagnostics;
  loadScript(dir.path() / "a.hf", sources, diagnostics);
  ASSERT_EQ(diagnostics.errorCount(), 1) << diagnostics.format(sources);
  EXPECT_NE(diagnostics.all()[0].message.find("INCLUDE cycle"), std::string::npos);

  dir.write("self.hf", "INCLUDE self.hf\n");
  Diagnostics self;
  loadScript(dir.path() / "self.hf", sources, self);
  EXPECT_EQ(self.errorCount(), 1);

  dir.write("missing.hf", "INCLUDE nothere.hf\nINCLUDE\nINCLUDE a.hf b.hf\nINCLUDE /dev/null\nINCLUDE .\n");
  Diagnostics missing;
  loadScript(dir.path() / "missing.hf", sources, missing);
  std::string text = missing.format(sources);
  EXPECT_EQ(missing.errorCount(), 5) << text;
  EXPECT_NE(text.find("missing.hf:1:9: error: INCLUDE: cannot read"), std::string::npos) << text;
  EXPECT_NE(text.find("no such file"), std::string::npos) << text;
  EXPECT_NE(text.find("missing.hf:2:8: error: INCLUDE: missing file name"), std::string::npos) << text;
  EXPECT_NE(text.find("missing.hf:3:14: error: INCLUDE: unexpected extra argument"), std::string::npos) << text;
  // /dev/null and . are not named *.hf (a FIFO or folder that is: script_input_test.cpp).
  EXPECT_NE(text.find("missing.hf:4:9: error: INCLUDE: cannot read '/dev/null': INCLUDE reads only script files, named *.hf"), std::string::npos) << text;
  EXPECT_NE(text.find("missing.hf:5:9: error: INCLUDE: cannot read '" + (dir.path() / ".").string() + "': INCLUDE reads only script files"), std::string::npos) << text;
}

TEST(Macros, DefineAndCallWithSubstitution) {
  auto parsed = parse(
      "DEFINE GRAB $side $key $angle\n"
      "  FINGER23 $side INDEX KNUCKLES2 $key $key 1 $angle\n"
      "  FINGER23 $SIDE MIDDLE KNUCKLES2 $key $key 1 $angle\n"
      "END\n"
      "GRAB RIGHT 2 60\n"
      "grab left 3 30\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  EXPECT_EQ(keyValue(parsed->program, "RIGHT.INDEX.KNUCKLES2.FLEXION", 2), 60);
  EXPECT_EQ(keyValue(parsed->program, "RIGHT.MIDDLE.KNUCKLES2.FLEXION", 2), 60);
  EXPECT_EQ(keyValue(parsed->program, "LEFT.INDEX.KNUCKLES2.FLEXION", 3), 30);
}

TEST(Macros, DefinitionsCallOtherDefinitionsAndSubstituteInsideWords) {
  auto parsed = parse(
      "DEFINE CURL $side $finger $key\n"
      "  FINGER23 $side $finger KNUCKLES2 $key $key 1 80\n"
      "  FINGER23 $side $finger KNUCKLES3 $key $key 1 60\n"
      "END\n"
      "DEFINE FIST $side $key\n"
      "  CURL $side INDEX $key\n"
      "  CURL $side RING $key\n"
      "END\n"
      "DEFINE SHOT $name\n"
      "  OUTPUT frames/$name.####.exr\n"
      "END\n"
      "FIST RIGHT 4\n"
      "SHOT take2\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  EXPECT_EQ(keyValue(parsed->program, "RIGHT.INDEX.KNUCKLES3.FLEXION", 4), 60);
  EXPECT_EQ(keyValue(parsed->program, "RIGHT.RING.KNUCKLES2.FLEXION", 4), 80);
  EXPECT_EQ(parsed->program.output->pattern, "frames/take2.####.exr");
}

TEST(Macros, ErrorsInsideAnExpansionSayWhereTheCallWas) {
  auto parsed = parse("DEFINE BEND $side $angle\n  ELBOW $side FLEXION 1 1 1 $angle\nEND\nBEND RIGHT ninety\n");
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << parsed->messages();
  std::string text = parsed->messages();
  // The bad word is the call's own argument, so the error points at the call site.
  EXPECT_NE(text.find("test.hf:4:12: error: ELBOW: angle (degrees) must be a number, got 'ninety'"), std::string::npos) << text;
  EXPECT_NE(text.find("test.hf:4:1: note: in BEND called here"), std::string::npos) << text;
}

TEST(Macros, ArityRecursionAndRedefinition) {
  expectError("DEFINE TWO $a $b\n  FPS $a\nEND\nTWO 24\n", 4, 7, "TWO takes 2 arguments ($A $B), got 1");
  expectError("DEFINE TWO $a $b\n  FPS $a\nEND\nTWO 24 25 26\n", 4, 11, "TWO takes 2 arguments");
  expectError("DEFINE LOOP\n  LOOP\nEND\nLOOP\n", 2, 3, "recursive command LOOP (LOOP -> LOOP)");
  expectError("DEFINE PING\n  PONG\nEND\nDEFINE PONG\n  PING\nEND\nPING\n", 5, 3, "recursive command PING (PING -> PONG -> PING)");
  expectError("DEFINE SHOULDER $x\nEND\n", 1, 8, "'SHOULDER' is a built-in command and cannot be redefined");
  expectError("DEFINE fps\nEND\n", 1, 8, "built-in");
  expectError("DEFINE A\nEND\nDEFINE a\nEND\n", 3, 8, "already defined (line 1)");
  expectError("DEFINE A $x\n  FPS $y\nEND\n", 2, 7, "'$y' is not a parameter of A");
  expectError("DEFINE A x\nEND\n", 1, 10, "a parameter is '$' and a name");
  expectError("DEFINE A $x $x\nEND\n", 1, 13, "appears twice");
  expectError("DEFINE A\n  FPS 24\n", 1, 1, "DEFINE without END");
  expectError("FPS 24\nEND\n", 2, 1, "END without a DEFINE");
  expectError("DEFINE\nEND\n", 1, 7, "missing the new command's name");
  expectError("DEFINE A\n  DEFINE B\n  END\nEND\n", 2, 3, "DEFINE is not allowed inside DEFINE");
}

TEST(Macros, ExponentialExpansionIsStoppedNotRun) {
  std::string text;
  // Each level calls the one below ten times: 10^7 commands if it were all expanded.
  text += "DEFINE L0\n  FPS 24\nEND\n";
  for (int level = 1; level <= 7; ++level) {
    text += "DEFINE L" + std::to_string(level) + "\n";
    for (int i = 0; i < 10; ++i) text += "  L" + std::to_string(level - 1) + "\n";
    text += "END\n";
  }
  text += "L7\n";
  auto parsed = parse(text);
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << parsed->messages().substr(0, 500);
  EXPECT_NE(parsed->diagnostics.all().front().message.find("expands to more than"), std::string::npos);
}

TEST(Warnings, AngleBeyondTheJointsLimit) {
  auto parsed = parse("FINGER23 RIGHT INDEX KNUCKLES2 1 2 1 130\n");
  EXPECT_FALSE(parsed->diagnostics.hasErrors());
  EXPECT_NE(parsed->messages().find("warning: RIGHT.INDEX.KNUCKLES2.FLEXION is 130 degrees at key 1, beyond the joint's limit of 110"),
            std::string::npos)
      << parsed->messages();
  // MAXANGLE raises the limit, wherever it is written.
  auto raised = parse("FINGER23 RIGHT INDEX KNUCKLES2 1 2 1 130\nJOINT RIGHT INDEX KNUCKLES2 MAXANGLE 135\n");
  EXPECT_EQ(raised->warnings(), 0) << raised->messages();
}

TEST(Warnings, SingleKeyParameter) {
  auto parsed = parse("WRIST RIGHT FLEXION 3 3 1 20\n");
  EXPECT_FALSE(parsed->diagnostics.hasErrors());
  EXPECT_EQ(parsed->warnings(), 1) << parsed->messages();
  EXPECT_NE(parsed->messages().find("RIGHT.WRIST.FLEXION has a single key (key 3): it stays at 20 for the whole shot"), std::string::npos);
  EXPECT_EQ(parse("CAMERA FOV 30\n")->warnings(), 0);  // a constant is not a forgotten key
}

TEST(Warnings, KeyWithoutTimeWhenOthersHaveOne) {
  auto parsed = parse("KEY 1 0.5\nKEY 2 1.5\nWRIST RIGHT FLEXION 1 3 1 20\n");
  EXPECT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  EXPECT_NE(parsed->messages().find("key 3 has no KEY command: it is at 3 s by default"), std::string::npos) << parsed->messages();
  EXPECT_EQ(parse("WRIST RIGHT FLEXION 1 3 1 20\n")->warnings(), 0);  // no KEY at all: default times are meant
}

TEST(Keywords, EveryBuiltinIsKnownToTheResolver) {
  // A built-in that the resolver does not handle would be reported as unknown.
  for (std::string_view name : builtinCommands()) {
    if (name == "DEFINE" || name == "END" || name == "INCLUDE") continue;  // the parser's own
    auto parsed = parse(std::string(name) + "\n");
    for (const Diagnostic& d : parsed->diagnostics.all()) EXPECT_EQ(d.message.find("unknown command"), std::string::npos) << name;
  }
}

// Inputs the fuzzer and its review found (fuzz/regressions/): each must now end quickly, within
// bounded memory, with the values it produces finite or an error that says why.
TEST(FuzzRegressions, EveryInputEndsCleanly) {
  fs::path dir = fs::path(HF_SOURCE_DIR) / "fuzz" / "regressions";
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".hf") continue;
    ++files;
    std::ifstream in(entry.path(), std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    auto parsed = parse(text);
    const Program& p = parsed->program;
    std::string name = entry.path().filename().string();
    EXPECT_LE(parsed->diagnostics.all().size(), Diagnostics::kMaxKept) << name;
    auto finite = [](const hf::Vec3f& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); };
    EXPECT_TRUE(finite(p.actorPosition)) << name;
    for (const ObjectDecl& o : p.objects) {
      EXPECT_TRUE(finite(o.at)) << name;
    }
    for (const LightDecl& l : p.lights) {
      EXPECT_GT(l.direction.length(), 0.5f) << name;
    }
    for (const JointSettings& j : p.joints) {
      if (j.axis) {
        EXPECT_GT(j.axis->length(), 0.5f) << name;
      }
    }
    if (name.rfind("float-overflow", 0) == 0 || name.rfind("spline-overflow", 0) == 0 || name.rfind("frame-range", 0) == 0) {
      EXPECT_TRUE(parsed->diagnostics.hasErrors()) << name << " must be refused:\n" << parsed->messages().substr(0, 400);
    }
  }
  EXPECT_GE(files, 7);
}

TEST(FuzzRegressions, KeyLoopsWrittenBackwardsStayFast) {
  // Three loops of 100,000 keys, the last first: once quadratic, now sorted once.
  auto parsed = parse("WRIST RIGHT FLEXION 200000 299999 1 10\nWRIST RIGHT FLEXION 100000 199999 1 10\nWRIST RIGHT FLEXION 0 99999 1 10\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const Track* track = parsed->program.findTrack("RIGHT.WRIST.FLEXION");
  ASSERT_EQ(track->keys.size(), 300000u);
  for (std::size_t i = 1; i < track->keys.size(); ++i) ASSERT_LT(track->keys[i - 1].key, track->keys[i].key);
}

TEST(FuzzRegressions, LaterKeysStillOverrideAfterSorting) {
  auto parsed = parse("ELBOW RIGHT FLEXION 5 5 1 100\nELBOW RIGHT FLEXION 1 9 2 40\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors());
  EXPECT_EQ(keyValue(parsed->program, "RIGHT.ELBOW.FLEXION", 5), 40);  // the later loop wins
}

TEST(Diagnostics, OnlySoManyAreKeptButAllAreCounted) {
  std::string text;
  for (int i = 0; i < 3000; ++i) text += "NOPE\n";
  auto parsed = parse(text);
  EXPECT_EQ(parsed->diagnostics.errorCount(), 3000);
  EXPECT_EQ(parsed->diagnostics.all().size(), Diagnostics::kMaxKept);
  EXPECT_NE(parsed->messages().find("... and 2000 more diagnostics not shown"), std::string::npos);
}
