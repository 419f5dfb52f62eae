// check --mesh: the skin measured per frame and joint region (shot/skin_inspection.h), as text and
// as JSON, with --frames, --every-frame and --deform; every bad input; and the regions themselves
// (jld::skinRegions) on the default hand.
#include "app/commands.h"
#include "cli_test_support.h"
#include "hand/procedural_hand.h"
#include "jld/metrics.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <set>
#include <string>
#include <vector>

namespace hf::app {
namespace {

using hf::test::runCli;
using hf::test::TempDir;

// A coarse default hand (fast), at rest at key 1; at key 2 the elbow at 120 and the index PIP at 100.
constexpr const char* kBendScript =
    "FPS 1\n"
    "HAND RIGHT DEFAULT DETAIL 8\n"
    "DEFORM JLD\n"
    "ELBOW RIGHT FLEXION 1 1 1 0\n"
    "ELBOW RIGHT FLEXION 2 2 1 120\n"
    "FINGER23 RIGHT INDEX KNUCKLES2 1 1 1 0\n"
    "FINGER23 RIGHT INDEX KNUCKLES2 2 2 1 100\n";

// The regions check --mesh reports, in order: shoulder, elbow, wrist, the 15 knuckles, the 5 fingers, the whole skin.
const std::vector<std::string> kLabels = {"shoulder",   "elbow",      "wrist",      "thumb CMC",     "thumb MCP",    "thumb IP",
                                          "index MCP",  "index PIP",  "index DIP",  "middle MCP",    "middle PIP",   "middle DIP",
                                          "ring MCP",   "ring PIP",   "ring DIP",   "pinky MCP",     "pinky PIP",    "pinky DIP",
                                          "thumb finger", "index finger", "middle finger", "ring finger", "pinky finger", "whole skin"};

// runCheck in-process with its stdout.
struct Run {
  int status;
  std::string out;
};
Run check(CheckOptions options) {
  options.mesh = true;
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const int status = runCheck(options);
  std::string out = ::testing::internal::GetCapturedStdout();
  ::testing::internal::GetCapturedStderr();
  return {status, out};
}

nlohmann::json checkJson(const std::string& script, const std::string& deform = "", const std::string& frames = "") {
  CheckOptions options;
  options.script = script;
  options.format = "json";
  options.deform = deform;
  options.frames = frames;
  const Run run = check(options);
  EXPECT_EQ(run.status, kExitOk) << run.out;
  return nlohmann::json::parse(run.out);  // stdout is the JSON document alone
}

const nlohmann::json& region(const nlohmann::json& hand, const std::string& label) {
  for (const nlohmann::json& r : hand["regions"])
    if (r["label"] == label) return r;
  ADD_FAILURE() << "no region " << label;
  return hand;
}

TEST(MeshCommand, JsonSchemaRestAndBentFrames) {
  TempDir dir;
  const nlohmann::json doc = checkJson(dir.write("bend.hf", kBendScript).string());
  EXPECT_EQ(doc["deform"], "JLD");
  EXPECT_EQ(doc["sliver_degrees"], 20.0);
  ASSERT_EQ(doc["rest"].size(), 1u);
  ASSERT_EQ(doc["frames"].size(), 2u);  // the two keyframes
  EXPECT_EQ(doc["frames"][0]["frame"], 1);
  EXPECT_EQ(doc["frames"][0]["key"], 1);
  EXPECT_EQ(doc["frames"][1]["frame"], 2);
  const nlohmann::json& rest = doc["rest"][0];
  EXPECT_EQ(rest["side"], "RIGHT");
  ASSERT_EQ(rest["regions"].size(), kLabels.size());
  for (std::size_t r = 0; r < kLabels.size(); ++r) {
    const nlohmann::json& region = rest["regions"][r];
    EXPECT_EQ(region["label"], kLabels[r]);
    EXPECT_EQ(region["kind"], r < 18 ? "joint" : r < 23 ? "finger" : "skin");
    EXPECT_GT(region["triangles"].get<int>(), 0) << kLabels[r];
    EXPECT_EQ(region["volume_change"], 0.0) << kLabels[r];
    EXPECT_GT(region["rest_volume_cm3"].get<double>(), 0.0) << kLabels[r];
    EXPECT_EQ(region["intersecting_pairs"], 0) << kLabels[r];  // the rest mesh does not cross itself
    EXPECT_EQ(region["fold_pairs"], 0) << kLabels[r];
    EXPECT_EQ(region["contact_pairs"], 0) << kLabels[r];
    EXPECT_TRUE(region["contacts_with"].empty()) << kLabels[r];
    for (const char* key : {"slivers", "sliver_share", "min_angle", "normal_deviation"}) EXPECT_TRUE(region.contains(key)) << key;
    for (const char* key : {"count", "min", "p1", "median", "p95", "p99", "max"}) EXPECT_TRUE(region["normal_deviation"].contains(key)) << key;
  }
  EXPECT_EQ(region(rest, "index PIP")["name"], "RIGHT.INDEX.KNUCKLES2");
  EXPECT_EQ(region(rest, "whole skin")["triangles"], rest["triangles"]);
  // At the rest key nothing moved: the rest volumes, no crossing.
  const nlohmann::json& atRest = doc["frames"][0]["hands"][0];
  for (const nlohmann::json& r : atRest["regions"]) {
    EXPECT_NEAR(r["volume_change"].get<double>(), 0.0, 1e-4) << r["label"];
    EXPECT_EQ(r["intersecting_pairs"], 0) << r["label"];
  }
  // Bent: the elbow at 120 loses volume; under JLD its inner fold presses flat without crossing
  // itself (issue 21's crease contact), under LBS it crosses (43 pairs at DETAIL 8); the shoulder
  // does not move.
  const nlohmann::json& bent = doc["frames"][1]["hands"][0];
  EXPECT_LT(region(bent, "elbow")["volume_change"].get<double>(), -0.05);
  EXPECT_EQ(region(bent, "elbow")["intersecting_pairs"].get<int>(), 0);
  const nlohmann::json lbs = checkJson(dir.write("bend.hf", kBendScript).string(), "LBS", "2");
  EXPECT_GT(region(lbs["frames"][0]["hands"][0], "elbow")["intersecting_pairs"].get<int>(), 0);
  EXPECT_GE(region(lbs["frames"][0]["hands"][0], "whole skin")["intersecting_pairs"],
            region(lbs["frames"][0]["hands"][0], "elbow")["intersecting_pairs"]);
  EXPECT_NEAR(region(bent, "shoulder")["volume_change"].get<double>(), 0.0, 0.01);
  EXPECT_NE(region(bent, "index PIP")["volume_change"], 0.0);
  EXPECT_GE(region(bent, "whole skin")["intersecting_pairs"], region(bent, "elbow")["intersecting_pairs"]);
}

TEST(MeshCommand, DeformOverridesTheScriptsMode) {
  TempDir dir;
  const std::string script = dir.write("bend.hf", kBendScript).string();
  const nlohmann::json jld = checkJson(script, "", "2");
  const nlohmann::json lbs = checkJson(script, "lbs", "2");
  EXPECT_EQ(lbs["deform"], "LBS");
  ASSERT_EQ(lbs["frames"].size(), 1u);
  EXPECT_EQ(lbs["frames"][0]["frame"], 2);
  const double jldElbow = region(jld["frames"][0]["hands"][0], "elbow")["volume_change"];
  const double lbsElbow = region(lbs["frames"][0]["hands"][0], "elbow")["volume_change"];
  EXPECT_NE(jldElbow, lbsElbow);
  // LBS carries the rest mesh's own normals: at the rest key they lean from the facets as at rest.
  const nlohmann::json atRest = checkJson(script, "LBS", "1");
  EXPECT_NEAR(region(atRest["frames"][0]["hands"][0], "whole skin")["normal_deviation"]["p99"].get<double>(),
              region(atRest["rest"][0], "whole skin")["normal_deviation"]["p99"].get<double>(), 1e-3);
  EXPECT_GT(region(atRest["rest"][0], "whole skin")["normal_deviation"]["max"].get<double>(), 0.0);
  // So does JLD (the default hand's exact field normals carried through, issue 21), where the
  // normals recomputed from the triangles lean 0 degrees from them by construction.
  const nlohmann::json jldAtRest = checkJson(script, "JLD", "1");
  EXPECT_NEAR(region(jldAtRest["frames"][0]["hands"][0], "whole skin")["normal_deviation"]["p99"].get<double>(),
              region(jldAtRest["rest"][0], "whole skin")["normal_deviation"]["p99"].get<double>(), 1e-3);
  EXPECT_GT(region(jldAtRest["frames"][0]["hands"][0], "whole skin")["normal_deviation"]["p99"].get<double>(), 1.0);
  // RIGID moves every vertex with one segment: the mode is the script's DEFORM word list's.
  EXPECT_EQ(checkJson(script, "RIGID", "2")["deform"], "RIGID");
}

// A closed fist whose thumb is driven through the curled index and middle fingers (LBS, coarse).
constexpr const char* kThumbThroughScript =
    "FPS 1\n"
    "HAND RIGHT DEFAULT DETAIL 8\n"
    "DEFORM LBS\n"
    "FINGER1 RIGHT INDEX FLEXION 1 1 1 85\n"
    "FINGER23 RIGHT INDEX KNUCKLES2 1 1 1 105\n"
    "FINGER1 RIGHT MIDDLE FLEXION 1 1 1 88\n"
    "FINGER23 RIGHT MIDDLE KNUCKLES2 1 1 1 105\n"
    "FINGER1 RIGHT THUMB FLEXION 1 1 1 35\n"
    "FINGER23 RIGHT THUMB KNUCKLES2 1 1 1 45\n"
    "FINGER23 RIGHT THUMB KNUCKLES3 1 1 1 50\n";

TEST(MeshCommand, PairsSplitIntoFoldsAndContactsByPart) {
  TempDir dir;
  const nlohmann::json doc = checkJson(dir.write("through.hf", kThumbThroughScript).string(), "", "1");
  const nlohmann::json& hand = doc["frames"][0]["hands"][0];
  for (const nlohmann::json& r : hand["regions"]) {
    const int pairs = r["intersecting_pairs"], folds = r["fold_pairs"], contacts = r["contact_pairs"];
    EXPECT_EQ(folds + contacts, pairs) << r["label"];
    int named = 0;
    for (const auto& [part, count] : r["contacts_with"].items()) {
      EXPECT_GT(count.get<int>(), 0) << r["label"] << " " << part;  // parts with no contact are left out
      named += count.get<int>();
    }
    // A region's contact pair names its other part once; the whole skin's names both parts.
    EXPECT_EQ(named, r["kind"] == "skin" ? 2 * contacts : contacts) << r["label"];
  }
  // The thumb passes into the index finger: contacts of both, each naming the other.
  const nlohmann::json& index = region(hand, "index finger");
  ASSERT_GT(index["contact_pairs"].get<int>(), 0);
  ASSERT_TRUE(index["contacts_with"].contains("thumb finger")) << index["contacts_with"];
  EXPECT_TRUE(region(hand, "thumb finger")["contacts_with"].contains("index finger"));
  EXPECT_GT(region(hand, "whole skin")["contact_pairs"].get<int>(), 0);
  // Nothing of that at rest.
  EXPECT_EQ(region(doc["rest"][0], "whole skin")["contact_pairs"], 0);
}

TEST(MeshCommand, SameNumbersForAnyThreadCount) {
  TempDir dir;
  const std::string script = dir.write("bend.hf", kBendScript).string();
  nlohmann::json one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = checkJson(script, "", "2");
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = checkJson(script, "", "2");
  }
  EXPECT_EQ(one.dump(), two.dump());
}

TEST(MeshCommand, TextTable) {
  TempDir dir;
  const std::string script = dir.write("bend.hf", kBendScript).string();
  std::string out;
  ASSERT_EQ(runCli({"check", "--mesh", script, "--every-frame"}, &out), 0) << out;
  EXPECT_NE(out.find("mesh of " + script + " (DEFORM JLD, every frame)"), std::string::npos) << out;
  EXPECT_NE(out.find("rest mesh, its own normals"), std::string::npos);
  EXPECT_NE(out.find("frame 1 (key 1, 1 s)"), std::string::npos) << out;
  EXPECT_NE(out.find("frame 2 (key 2, 2 s)"), std::string::npos) << out;
  EXPECT_NE(out.find("RIGHT skin: "), std::string::npos);
  for (const char* column : {"pairs", "folds", "contacts"}) EXPECT_NE(out.find(column), std::string::npos) << column;
  for (const std::string& label : kLabels) EXPECT_NE(out.find("    " + label + " "), std::string::npos) << label;
  EXPECT_NE(out.find("RIGHT.THUMB.KNUCKLES2"), std::string::npos);
  EXPECT_NE(out.find(script + ": ok (0 warnings)"), std::string::npos);
  // --frames picks frames, keyframes or not; --deform names the mode.
  ASSERT_EQ(runCli({"check", "--mesh", script, "--frames", "2", "--deform", "LBS"}, &out), 0) << out;
  EXPECT_NE(out.find("(DEFORM LBS, frames 2)"), std::string::npos) << out;
  EXPECT_EQ(out.find("frame 1 "), std::string::npos) << out;
}

TEST(MeshCommand, BadInput) {
  TempDir dir;
  const std::string script = dir.write("bend.hf", kBendScript).string();
  std::string out;
  EXPECT_EQ(runCli({"check", "--mesh", script, "--frames", "3-"}, &out), kExitUsage) << out;
  EXPECT_NE(out.find("--frames"), std::string::npos) << out;
  EXPECT_EQ(runCli({"check", "--mesh", script, "--deform", "LBX"}, &out), kExitUsage) << out;
  EXPECT_NE(out.find("--deform: DEFORM: expected deformation"), std::string::npos) << out;
  EXPECT_NE(out.find("did you mean 'LBS'"), std::string::npos) << out;
  EXPECT_EQ(runCli({"check", "--mesh", script, "--deform", "JLD LBS"}, &out), kExitUsage) << out;
  EXPECT_EQ(runCli({"check", "--mesh", script, "--frames", "1", "--every-frame"}, &out), kExitUsage) << out;
  EXPECT_EQ(runCli({"check", "--mesh", script, "--format", "xml"}, &out), kExitUsage) << out;
  EXPECT_EQ(runCli({"check", "--mesh", script, "--format", "json", "--contacts"}, &out), kExitUsage) << out;
  EXPECT_NE(out.find("one JSON document at a time"), std::string::npos) << out;  // each has its own JSON report
  // The mesh options need --mesh.
  EXPECT_EQ(runCli({"check", script, "--frames", "1"}, &out), kExitUsage) << out;
  EXPECT_EQ(runCli({"check", script, "--deform", "LBS"}, &out), kExitUsage) << out;
  EXPECT_EQ(runCli({"check", script, "--format", "json"}, &out), kExitUsage) << out;
  // No hand, a script with an error, no script at all: exit 1.
  const std::string handless = dir.write("handless.hf", "FPS 24\nOBJECT ball SPHERE 0.1\n").string();
  EXPECT_EQ(runCli({"check", "--mesh", handless}, &out), kExitFailure) << out;
  EXPECT_NE(out.find("check --mesh: the script has no HAND"), std::string::npos) << out;
  const std::string broken = dir.write("broken.hf", "HAND RIGHT DEFAULT DETAIL 8\nDEFORM SOFT\n").string();
  EXPECT_EQ(runCli({"check", "--mesh", broken}, &out), kExitFailure) << out;
  EXPECT_NE(out.find("broken.hf:2:8: error: DEFORM"), std::string::npos) << out;
  EXPECT_EQ(runCli({"check", "--mesh", (dir.path() / "missing.hf").string()}, &out), kExitFailure) << out;
  EXPECT_NE(out.find("cannot read script"), std::string::npos) << out;
}

TEST(SkinRegions, DefaultHand) {
  const skeleton::Skeleton skeleton = skeleton::buildDefaultSkeleton(script::Program{});
  hand::HandModelOptions coarse;
  coarse.cellSize = 0.008f;
  const hand::HandModel model = hand::buildDefaultHand(skeleton, script::Side::Right, coarse);
  const std::vector<jld::SkinRegion> regions = jld::skinRegions(skeleton, script::Side::Right, model.skin.positions, model.skin.indices);
  ASSERT_EQ(regions.size(), kLabels.size() - 1);
  std::set<std::string> names;
  for (std::size_t r = 0; r < regions.size(); ++r) {
    EXPECT_EQ(regions[r].label, kLabels[r]);
    EXPECT_EQ(regions[r].wholeFinger, r >= 18);
    EXPECT_EQ(regions[r].triangles.size(), model.skin.indices.size() / 3);
    std::size_t count = 0;
    for (std::uint8_t in : regions[r].triangles) count += in;
    EXPECT_GT(count, 0u) << regions[r].name;
    names.insert(regions[r].name);
  }
  EXPECT_EQ(names.size(), regions.size());
  EXPECT_EQ(regions[4].name, "RIGHT.THUMB.KNUCKLES2");
  EXPECT_EQ(regions[4].joint, skeleton.find("RIGHT.THUMB.KNUCKLES2"));
  EXPECT_EQ(regions[19].name, "RIGHT.INDEX");
  EXPECT_EQ(regions[19].joint, skeleton.find("RIGHT.INDEX.KNUCKLES1"));
  // The index PIP's crease lies within the index finger.
  std::size_t outside = 0;
  for (std::size_t t = 0; t < regions[7].triangles.size(); ++t) outside += regions[7].triangles[t] && !regions[19].triangles[t];
  EXPECT_EQ(outside, 0u);
}

}  // namespace
}  // namespace hf::app
