// check --contacts' grasps (issue 23 item 3): each held object's contacts with the holding hand, one
// per phalanx and the palm (grasp/grasp_contacts.h), and their force-closure quality, in the text
// report and as JSON per frame; the contacts' rule on a ball; the command line's refusals.
#include "app/commands.h"
#include "cli_test_support.h"
#include "grasp/grasp_contacts.h"
#include "mesh/embree_device.h"
#include "mesh/primitives.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace hf {
namespace {

using app::CheckOptions;
using app::kExitOk;
using app::kExitUsage;

std::string scriptPath(const std::string& name) { return std::string(HF_SOURCE_DIR) + "/scripts/" + name; }

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

struct CheckRun {
  int status;
  std::string out;
};
// runCheck --contacts in-process, with its stdout.
CheckRun checkContacts(const std::string& script, const std::string& format = "text") {
  CheckOptions options;
  options.script = script;
  options.contacts = true;
  options.format = format;
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const int status = app::runCheck(options);
  std::string out = ::testing::internal::GetCapturedStdout();
  ::testing::internal::GetCapturedStderr();
  return {status, out};
}

nlohmann::json contactsJson(const std::string& script) {
  const CheckRun run = checkContacts(script, "json");
  EXPECT_EQ(run.status, kExitOk) << run.out;
  return nlohmann::json::parse(run.out);  // stdout is the JSON document alone
}

// The epsilon of the text report's quality line for `object`, or -1 when there is none.
double textEpsilon(const std::string& out, const std::string& object) {
  const std::size_t at = out.find("  " + object + " held by");
  if (at == std::string::npos) return -1;
  std::smatch m;
  const std::string rest = out.substr(at);
  if (!std::regex_search(rest, m, std::regex(R"(quality: (not )?force closure, epsilon (-?[0-9.]+))"))) return -1;
  return std::stod(m[2]);
}

void expectWellFormedGrasp(const nlohmann::json& g) {
  ASSERT_TRUE(g.contains("contacts"));
  for (const nlohmann::json& c : g["contacts"]) {
    EXPECT_TRUE(c["digit"].is_string());
    EXPECT_TRUE(c["phalanx"].is_string());
    ASSERT_EQ(c["point"].size(), 3u);
    ASSERT_EQ(c["surface_point"].size(), 3u);
    ASSERT_EQ(c["normal"].size(), 3u);
    const double nx = c["normal"][0], ny = c["normal"][1], nz = c["normal"][2];
    EXPECT_NEAR(nx * nx + ny * ny + nz * nz, 1.0, 1e-5);
    const double gap = c["gap_mm"];
    EXPECT_LE(gap, 0.5 + 1e-6) << c.dump();
  }
  ASSERT_TRUE(g.contains("quality"));
  const nlohmann::json& q = g["quality"];
  EXPECT_TRUE(q["force_closure"].is_boolean());
  EXPECT_TRUE(q["epsilon"].is_number());
  EXPECT_TRUE(q["wrenches"].is_number_integer());
  EXPECT_TRUE(q["reason"].is_string());
  EXPECT_EQ(q["force_closure"].get<bool>(), q["epsilon"].get<double>() > 0);
  EXPECT_EQ(q["force_closure"].get<bool>(), q["reason"].get<std::string>().empty());
  EXPECT_GT(q["length_scale_m"].get<double>(), 0);
}

TEST(ContactsReport, GraspAppleHasContactsOnEveryDigitAndAnEpsilon) {
  const CheckRun run = checkContacts(scriptPath("grasp_apple.hf"));
  ASSERT_EQ(run.status, kExitOk) << run.out;
  // The existing report stays.
  EXPECT_NE(run.out.find("summary: "), std::string::npos);
  EXPECT_NE(run.out.find("fingertips and bones"), std::string::npos);
  ASSERT_NE(run.out.find("  APPLE held by RIGHT.INDEX.KNUCKLES2 from 5 s to 10 s, at frame 120"), std::string::npos) << run.out;
  // The AUTO_F_1 solves bring every fingertip pad to the apple.
  for (const char* digit : {"THUMB", "INDEX", "MIDDLE", "RING", "PINKY"})
    EXPECT_TRUE(std::regex_search(run.out, std::regex(std::string("\n    ") + digit + R"( +DISTAL +point)"))) << digit << "\n" << run.out;
  EXPECT_NE(textEpsilon(run.out, "APPLE"), -1) << run.out;
}

TEST(ContactsReport, GraspAppleJsonPerFrame) {
  const nlohmann::json doc = contactsJson(scriptPath("grasp_apple.hf"));
  EXPECT_EQ(doc["friction"], 0.5);
  EXPECT_EQ(doc["cone_edges"], 8);
  EXPECT_EQ(doc["contact_distance_mm"], 0.5);
  ASSERT_EQ(doc["holds"].size(), 1u);
  const nlohmann::json& hold = doc["holds"][0];
  EXPECT_EQ(hold["object"], "APPLE");
  EXPECT_EQ(hold["side"], "RIGHT");
  EXPECT_EQ(hold["joint"], "RIGHT.INDEX.KNUCKLES2");
  EXPECT_EQ(hold["start_frame"], 120);
  expectWellFormedGrasp(hold);
  EXPECT_GE(hold["contacts"].size(), 5u);
  EXPECT_EQ(hold["digits_without_contact"], "");
  // The same epsilon as the text report's.
  const CheckRun text = checkContacts(scriptPath("grasp_apple.hf"));
  EXPECT_NEAR(hold["quality"]["epsilon"].get<double>(), textEpsilon(text.out, "APPLE"), 1e-6);
  // Per keyframe: the held ones (keys 5 to 10: 5 s to 10 s) have the grasp, the others none.
  int held = 0;
  for (const nlohmann::json& frame : doc["frames"]) {
    const double time = frame["time"];
    const bool holding = time >= 5.0 - 1e-9 && time <= 10.0 + 1e-9;
    ASSERT_EQ(frame["grasps"].size(), holding ? 1u : 0u) << frame.dump();
    if (!holding) continue;
    ++held;
    expectWellFormedGrasp(frame["grasps"][0]);
  }
  EXPECT_EQ(held, 4);  // keys 5, 7, 8, 10
}

TEST(ContactsReport, GraspGlassHasContactsAndAnEpsilon) {
  const CheckRun run = checkContacts(scriptPath("grasp_glass.hf"));
  ASSERT_EQ(run.status, kExitOk) << run.out;
  ASSERT_NE(run.out.find("  GLASS held by RIGHT.MIDDLE.KNUCKLES3 from 5 s to 10 s, at frame 120"), std::string::npos) << run.out;
  EXPECT_NE(textEpsilon(run.out, "GLASS"), -1) << run.out;
  const nlohmann::json doc = contactsJson(scriptPath("grasp_glass.hf"));
  ASSERT_EQ(doc["holds"].size(), 1u);
  expectWellFormedGrasp(doc["holds"][0]);
  EXPECT_GE(doc["holds"][0]["contacts"].size(), 3u);
}

TEST(ContactsReport, AGraspWithoutContactIsWarnedAbout) {
  // The apple taken at key 1 (the arm hanging, far from it; without the AUTO_F_1, which cannot
  // reach it there): no contact, not force closure.
  test::TempDir dir;
  std::string script = readFile(scriptPath("grasp_apple.hf"));
  script = std::regex_replace(script, std::regex("OBJECTS APPLE INDEX RIGHT KNUCKLES2 5 10"), "OBJECTS APPLE INDEX RIGHT KNUCKLES2 1 2");
  script = std::regex_replace(script, std::regex("\nAUTO_F_1 [^\n]*"), "");
  script = std::regex_replace(script, std::regex(R"(\.\./scenes/)"), std::string(HF_SOURCE_DIR) + "/scenes/");
  const CheckRun run = checkContacts(dir.write("far.hf", script).string());
  ASSERT_EQ(run.status, kExitOk) << run.out;  // a warning, not an error
  EXPECT_NE(run.out.find("APPLE held by RIGHT.INDEX.KNUCKLES2 from 1 s to 2 s, at frame 24 (1 s): 0 contacts"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("  warning: APPLE at frame 24 is not force closure: no contact; digits without contact: THUMB, INDEX, MIDDLE, RING, PINKY"),
            std::string::npos)
      << run.out;
  // The summary counts it (the script's own line below counts the script's warnings alone).
  EXPECT_NE(run.out.find("; grasps not force closure: 1\n"), std::string::npos) << run.out;
}

TEST(ContactsReport, AScriptWithoutAHeldObjectSaysSo) {
  test::TempDir dir;
  const std::string script = dir.write("small.hf", std::string(test::kSmallScene) + "HAND RIGHT DEFAULT DETAIL 6\n").string();
  const CheckRun run = checkContacts(script);
  ASSERT_EQ(run.status, kExitOk) << run.out;
  EXPECT_NE(run.out.find("  no held object (no OBJECTS interval)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("; grasps not force closure: 0\n"), std::string::npos) << run.out;
  const nlohmann::json doc = contactsJson(script);
  EXPECT_TRUE(doc["holds"].empty());
  ASSERT_FALSE(doc["frames"].empty());
  for (const nlohmann::json& frame : doc["frames"]) EXPECT_TRUE(frame["grasps"].empty());
}

TEST(ContactsReport, AHoldByAHandTheScriptDoesNotHaveSaysSo) {
  // The LEFT hand holds the ball, but the script builds only the RIGHT one.
  test::TempDir dir;
  const std::string script =
      dir.write("left.hf", std::string(test::kSmallScene) + "HAND RIGHT DEFAULT DETAIL 6\nOBJECTS ball INDEX LEFT KNUCKLES2 1 2\n").string();
  const CheckRun run = checkContacts(script);
  ASSERT_EQ(run.status, kExitOk) << run.out;  // the hold itself is fine: the object moves with the LEFT skeleton
  EXPECT_NE(run.out.find("  warning: ball at frame 24 is not force closure: the script has no LEFT hand: no contacts"), std::string::npos) << run.out;
}

TEST(ContactsReport, TheSameJsonWithOneThreadAndTwo) {
  std::string one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = checkContacts(scriptPath("grasp_apple.hf"), "json").out;
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = checkContacts(scriptPath("grasp_apple.hf"), "json").out;
  }
  EXPECT_FALSE(one.empty());
  EXPECT_EQ(one, two);
}

TEST(ContactsReport, BadOptionsAreRefused) {
  const std::string apple = scriptPath("grasp_apple.hf");
  std::string out;
  EXPECT_EQ(test::runCli({"check", "--contacts", apple, "--format", "xml"}, &out), kExitUsage) << out;
  EXPECT_EQ(test::runCli({"check", "--contacts", "--mesh", apple, "--format", "json"}, &out), kExitUsage) << out;
  EXPECT_NE(out.find("one JSON document at a time"), std::string::npos) << out;
  EXPECT_EQ(test::runCli({"check", apple, "--format", "json"}, &out), kExitUsage) << out;
  EXPECT_NE(out.find("--format json needs --mesh or --contacts"), std::string::npos) << out;
  EXPECT_EQ(test::runCli({"check", "--contacts", apple, "--format", "json", "--max-depth", "1"}, &out), kExitUsage) << out;
  EXPECT_EQ(test::runCli({"check", "--contacts", apple, "--format", "json", "--vertices"}, &out), kExitUsage) << out;
  // A script error stays an error at its file:line:col, with no JSON.
  test::TempDir dir;
  const std::string broken = dir.write("broken.hf", "OBJECTS APPLE INDEX RIGHT KNUCKLES2 5 10\n").string();
  EXPECT_EQ(test::runCli({"check", "--contacts", broken, "--format", "json"}, &out), 1) << out;
  EXPECT_NE(out.find("broken.hf:1:"), std::string::npos) << out;
}

// The contact rule on a ball, with made-up parts: per part the vertex of least gap, within 0.5 mm or inside.
TEST(HandContacts, OnePerPartTheDeepestOrNearest) {
  mesh::EmbreeDevice device;
  const mesh::TriangleMesh ball = mesh::makeSphere(0.03f, 128);
  const grasp::SurfaceIndex object(device, ball.positions, ball.indices);
  const float r = 0.03f;
  // Along +X (between vertices of the mesh, which lies inside the true sphere by up to 0.03 mm).
  const Vec3f x = Vec3f(1, 0.01f, 0.02f).normalized();
  const std::vector<Vec3f> skin = {
      x * (r - 0.0002f),  // part 3: 0.2 mm inside
      x * (r + 0.0003f),  // part 3: 0.3 mm outside: the deeper one wins
      x * (r + 0.0020f),  // part 5: 2 mm away: no contact
      -x * (r + 0.0004f), // part 0 (palm): 0.4 mm outside
      x * (r - 0.0100f),  // part -1 (the arm): never a contact
  };
  grasp::HandParts parts;
  parts.partOfVertex = {3, 3, 5, 0, -1};
  const std::vector<grasp::HandContact> contacts = grasp::handContacts(object, skin, parts, {});
  ASSERT_EQ(contacts.size(), 2u);
  EXPECT_EQ(contacts[0].part, 0);  // part order
  EXPECT_EQ(contacts[0].vertex, 3u);
  EXPECT_NEAR(contacts[0].gap, 0.0004f, 0.00005f);
  EXPECT_GT(contacts[0].normal.dot(-x), 0.99f);  // outward
  EXPECT_EQ(contacts[1].part, 3);
  EXPECT_EQ(contacts[1].vertex, 0u);
  EXPECT_NEAR(contacts[1].gap, -0.0002f, 0.00005f);
  EXPECT_GT(contacts[1].normal.dot(x), 0.99f);  // outward, for a vertex inside too
  EXPECT_LT((contacts[1].surfacePoint - x * r).length(), 0.0001f);
  EXPECT_EQ(grasp::handPart(3).digitName(), "THUMB");
  EXPECT_EQ(grasp::handPart(3).phalanxName(), "DISTAL");
  EXPECT_EQ(grasp::handPart(1).phalanxName(), "METACARPAL");
  EXPECT_EQ(grasp::handPart(6).phalanxName(), "DISTAL");  // INDEX
  EXPECT_EQ(grasp::handPart(5).phalanxName(), "MIDDLE");
  EXPECT_EQ(grasp::digitsWithoutContact(contacts), "INDEX, MIDDLE, RING, PINKY");
  // Sizes that do not match give nothing.
  parts.partOfVertex.pop_back();
  EXPECT_TRUE(grasp::handContacts(object, skin, parts, {}).empty());
}

// A cube's edge pressed into a skin triangle between its corners (the cube at place 2 of the
// grasp matrix, under the thumb and the index): every corner is 1.5 mm from the cube, more than the
// contact distance, so the vertices alone find nothing; the triangle's centre and midpoints, on the
// edge, do, named by a corner of the triangle. A triangle across two parts gives no point.
TEST(HandContacts, AnEdgeBetweenTheSkinsVerticesIsAContact) {
  mesh::EmbreeDevice device;
  const mesh::TriangleMesh cube = mesh::makeBox(Vec3f(0.06f));  // centred: the edge x = y = 0.03 along z
  const grasp::SurfaceIndex object(device, cube.positions, cube.indices);
  // A triangle straddling the edge from outside, its plane touching the edge 0.1 mm off.
  const float e = 0.03f, d = 0.0015f;
  const Vec3f diagonal = Vec3f(1, 1, 0).normalized();
  const std::vector<Vec3f> skin = {
      Vec3f(e + d, e - 0.004f, -0.004f) + diagonal * 0.0001f,
      Vec3f(e - 0.004f, e + d, -0.004f) + diagonal * 0.0001f,
      Vec3f(e + 0.0011f, e + 0.0011f, 0.008f) + diagonal * 0.0001f,
      Vec3f(e + 0.01f, e + 0.01f, 0.0f),  // another part's vertex, far
  };
  for (std::size_t v = 0; v < 3; ++v) {
    const float gap = object.closest(skin[v], 0.01f).distance;
    ASSERT_GT(gap, grasp::kContactDistance) << "corner " << v;
  }
  grasp::HandParts parts;
  parts.partOfVertex = {6, 6, 6, 5};
  EXPECT_TRUE(grasp::handContacts(object, skin, parts, {}).empty());
  const std::vector<std::uint32_t> triangle = {0, 1, 2};
  const std::vector<grasp::HandContact> contacts = grasp::handContacts(object, skin, parts, triangle);
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts[0].part, 6);
  EXPECT_LE(contacts[0].gap, grasp::kContactDistance);
  EXPECT_LT(contacts[0].vertex, 3u);
  // Its surface point is the cube's nearest to the point found, which lies between the triangle's
  // corners (each of them is farther than the contact distance from the cube).
  EXPECT_LT((contacts[0].surfacePoint - object.closest(contacts[0].point).point).length(), 1e-6f);
  for (std::size_t v = 0; v < 3; ++v) EXPECT_GT((contacts[0].point - skin[v]).length(), 1e-4f) << "corner " << v;
  // The same triangle with a corner on another part: not the part's facet, no point.
  parts.partOfVertex = {6, 6, 5, 5};
  EXPECT_TRUE(grasp::handContacts(object, skin, parts, triangle).empty());
  // An index past the skin is skipped.
  parts.partOfVertex = {6, 6, 6, 5};
  const std::vector<std::uint32_t> broken = {0, 1, 9};
  EXPECT_TRUE(grasp::handContacts(object, skin, parts, broken).empty());
}

}  // namespace
}  // namespace hf
