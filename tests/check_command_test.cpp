// The check subcommand: script errors, and check --contacts: grasps that touch their facets,
// penetrations both ways, --strict, the shipped grasp scripts at two levels of detail.
#include "app/commands.h"
#include "cli_test_support.h"
#include "hand/landmarks.h"
#include "hand/procedural_hand.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::app;

namespace {

using hf::test::runCli;
using hf::test::TempDir;
using hf::test::kSmallScene;

// From `check --contacts` output, per solved AUTO_* (mm): the distance to the facet's plane of its
// contact patch's leading vertex (the named vertex's own when it leads), and how much further the
// named vertex lies from the facet itself than from its plane (0 over the facet).
std::vector<std::pair<double, double>> solvedDistances(const std::string& out) {
  std::vector<std::pair<double, double>> found;
  for (std::size_t at = out.find(" solved "); at != std::string::npos; at = out.find(" solved ", at + 1)) {
    const std::size_t plane = out.find(" mm from facet ", at), facet = out.find(" mm from the facet itself", at), end = out.find('\n', at);
    if (plane == std::string::npos || facet == std::string::npos) break;
    const double toPlane = std::stod(out.substr(out.rfind(" at ", plane) + 4)), toFacet = std::stod(out.substr(out.rfind('(', facet) + 1));
    const std::size_t leads = out.find(" leads, at ", at);
    const double leading = leads < end ? std::stod(out.substr(leads + std::strlen(" leads, at "))) : toPlane;
    found.push_back({leading, toFacet - std::abs(toPlane)});
  }
  return found;
}

// check --contacts --every-frame --max-depth 1 over a grasp script: it must pass, with `solves`
// AUTO_* each bringing its contact patch within EPS (0.1 mm) of its facet's plane, the named vertex
// over the facet itself (its lateral check: within EPS + 0.5 mm, the solver's tolerance).
// everyFrame false: at the keyframes only (where the grasps are solved and held).
std::string expectCleanGrasp(const fs::path& script, std::size_t solves, bool everyFrame = true) {
  std::string out;
  std::vector<std::string> args{"check", "--contacts", "--max-depth", "1", script.string()};
  if (everyFrame) args.insert(args.begin() + 2, "--every-frame");
  EXPECT_EQ(runCli(args, &out), 0) << out;
  const std::vector<std::pair<double, double>> solved = solvedDistances(out);
  for (const auto& [toPlane, pastFacet] : solved) {
    EXPECT_LT(std::abs(toPlane), 0.1) << out;
    EXPECT_LT(pastFacet, 0.1 + 0.5) << out;  // EPS + grasp::kOnFacetTolerance
  }
  EXPECT_EQ(solved.size(), solves) << out;
  return out;
}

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

TEST(CheckCommand, GraspAppleTouchesItsFacetsAndNeverPenetratesAMillimetre) {
  // scripts/grasp_apple.hf: every solved vertex within EPS of its facet at the grasp, and no hand
  // vertex deeper than 1 mm inside the apple (or the table) on any frame.
  const fs::path script = fs::path(HF_SOURCE_DIR) / "scripts/grasp_apple.hf";
  std::string out = expectCleanGrasp(script, 5);
  EXPECT_NE(out.find("frame 288"), std::string::npos);  // every frame to the end was looked at
  TempDir dir;
  std::string text;
  {
    std::ifstream in(script);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  // --vertices lists the vertices inside, each with its depth (at the grasp, under a millimetre).
  // Without the contact-aware skin, which lays them on the apple (docs/grasping.md).
  const std::string apple = "../scenes/props/apple.glb";
  text.replace(text.find(apple), apple.size(), (fs::path(HF_SOURCE_DIR) / "scenes/props/apple.glb").string());
  text += "\nCONTACT_SKIN OFF\n";
  ASSERT_EQ(runCli({"check", "--contacts", "--vertices", dir.write("off.hf", text).string()}, &out), 0) << out;
  const std::size_t listed = out.find("      vertex ");
  ASSERT_NE(listed, std::string::npos) << out;
  const double depth = std::stod(out.substr(out.find(": ", listed) + 2));
  EXPECT_GE(depth, 0.0);
  EXPECT_LT(depth, 1.0);
  // And the same limit fails a script whose grasp goes too deep.
  const std::string from = "AUTO_F_1 5 RIGHT MIDDLE MIDDLE_PAD3 APPLE 654 HOLD 10";  // the middle finger closes on into the apple
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "AUTO_F_1 5 RIGHT MIDDLE MIDDLE_PAD3 APPLE 654\nFINGER1 RIGHT MIDDLE FLEXION 10 10 1 60");
  const fs::path deep = dir.write("deep.hf", text);
  EXPECT_EQ(runCli({"check", "--contacts", "--every-frame", "--max-depth", "1", deep.string()}, &out), kExitFailure);
  EXPECT_NE(out.find("deeper than --max-depth 1.000 mm"), std::string::npos) << out;
}

TEST(CheckCommand, GraspGlassTouchesItsFacetsAndNeverPenetratesAMillimetre) {
  expectCleanGrasp(fs::path(HF_SOURCE_DIR) / "scripts/grasp_glass.hf", 3);
}

TEST(CheckCommand, ABladeThroughAFingerIsReportedAtItsDepthAndFailsMaxDepth) {
  // A 1.5 mm blade 7.6 mm into the straight middle finger from its pad (the finger's palmar side
  // faces +X at rest): the skin's vertices inside it are under 0.75 mm deep (half the blade), the
  // blade 7.3 mm inside the skin (penetration_test's Penetration.ABladeThroughAFinger... checks that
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
  // Something to compare: the grasp's contacts and quality (with the contact-aware skin the apple
  // no longer passes into the skin, so there is no penetration line to compare).
  EXPECT_NE(one.find("APPLE held by RIGHT"), std::string::npos) << one;
  EXPECT_NE(one.find("quality: "), std::string::npos) << one;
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
  // (The pad, within INDEX_TIP's contact patch, leads as the tip swings up into the plate's plane.)
  EXPECT_NE(out.find("off.hf:3:1: warning: AUTO_F_1: vertex INDEX_TIP's contact patch reaches the plane of facet 0 of PLATE"), std::string::npos) << out;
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
