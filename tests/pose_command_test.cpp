// The pose subcommand: every parameter at a frame, as a table or JSON, what the AUTO_* solvers
// found, and the objects with their transforms and holders.
#include "app/commands.h"
#include "cli_test_support.h"
#include "shot/shot.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::app;
namespace shot = hf::shot;

namespace {

using hf::test::runCli;
using hf::test::TempDir;

}  // namespace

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
