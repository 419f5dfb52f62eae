// REACH (issue 23 item 1): the arm's inverse kinematics. Every check of a solve is made on the shot
// as it renders, apart from the solver: the keys in its program, the frame's forward kinematics
// (Shot::worldFrames) and its deformed skin (Shot::hands), so a solver that reported success
// wrongly would fail here. Then the limits, the continuity between keys, HOLD, a later command's
// key, object targets (the surface along the approach, the standoff, a facet) and the located errors.
#include "cli_test_support.h"
#include "grasp/intersection.h"
#include "script/joints.h"
#include "script_test_support.h"
#include "shot/shot.h"
#include "temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

using namespace hf;
using script::testing::expectError;
using script::testing::keyValue;

namespace {

constexpr double kDistanceBound = 1e-3;  // the bounds: the landmark within 1 mm of the target,
constexpr double kAngleBound = 5.0;      // the palm within 5 degrees of the approach

std::string vec(double x, double y, double z) {
  char text[96];
  std::snprintf(text, sizeof text, "%.4f %.4f %.4f", x, y, z);
  return text;
}

// A script's shot, loaded from a scratch file; the hands are coarse (DETAIL 8) for speed.
struct ReachShot {
  test::TempDir dir;
  std::unique_ptr<shot::LoadedShot> loaded;
  explicit ReachShot(const std::string& text) { loaded = shot::loadShot(dir.write("reach.hf", text).string()); }
  bool ok() const { return loaded->shot && !loaded->diagnostics.hasErrors(); }
  std::string messages() const { return loaded->diagnostics.format(loaded->sources); }
  shot::Shot& shot() const { return *loaded->shot; }
  const script::Program& program() const { return loaded->shot->program(); }

  // At keyframe `key` (key k is at k seconds, frame 24 k): the landmark's deformed skin vertex and
  // the palm's normal (the wrist frame's z), from the frame the renderer would draw.
  struct Posed {
    Vec3f landmark{0, 0, 0};
    Vec3f palm{0, 0, 0};
  };
  Posed at(int key, script::Side side, const std::string& landmark) const {
    shot().prepareFrame(24 * key);
    Posed p;
    for (const shot::Shot::HandView& hand : shot().hands()) {
      if (hand.side != side) continue;
      const long vertex = hand::findLandmark(*hand.model, landmark);
      EXPECT_GE(vertex, 0);
      if (vertex >= 0) p.landmark = hand.positions[static_cast<std::size_t>(vertex)];
    }
    const int wrist = shot().skeleton().jointOf({side, script::JointKind::Wrist, script::Finger::Index});
    const Mat44f& frame = shot().worldFrames()[static_cast<std::size_t>(wrist)];
    p.palm = Vec3f(frame[2][0], frame[2][1], frame[2][2]).normalized();
    return p;
  }

  // The seven REACH angles' keys at `key` (degrees, kReachAngles order); NaN where there is none.
  std::vector<double> angles(int key, script::Side side) const {
    std::vector<double> values;
    for (const script::ReachAngle& a : script::kReachAngles)
      values.push_back(keyValue(program(), script::parameterName({side, a.joint, script::Finger::Index}, a.dof), key));
    return values;
  }
};

double degreesBetween(const Vec3f& a, const Vec3f& b) {
  return std::acos(std::clamp(static_cast<double>(a.normalized() ^ b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

// Every angle within the language's limits, the elbow not bent backward.
void expectWithinLimits(const ReachShot& s, int key, script::Side side) {
  const std::vector<double> values = s.angles(key, side);
  for (std::size_t a = 0; a < values.size(); ++a) {
    const script::ReachAngle& angle = script::kReachAngles[a];
    const double limit = s.program().joint({side, angle.joint, script::Finger::Index}).limits[static_cast<int>(angle.dof)];
    ASSERT_FALSE(std::isnan(values[a])) << "no key " << a << " at " << key;
    EXPECT_LE(std::abs(values[a]), limit + 1e-9) << "angle " << a << " at key " << key;
    if (angle.joint == script::JointKind::Elbow && angle.dof == script::Dof::Flexion) {
      EXPECT_GE(values[a], 0.0);
    }
  }
}

// A grid of points in front of the side's shoulder, each reached from above (palm down) at its own
// key: from the body's midline to beyond the shoulder, waist to chest height, 20 to 40 cm forward
// (the grid's far low corners, farther than the arm reaches with the palm down, are left out).
struct Target {
  Vec3f point;
  int key;
};
std::vector<Target> gridInFront(script::Side side) {
  const float x = side == script::Side::Right ? -1.0f : 1.0f;  // the right side is at -X
  std::vector<Target> targets;
  int key = 1;
  for (float across : {0.05f, 0.2f, 0.3f, 0.4f})
    for (float height : {1.05f, 1.15f, 1.25f, 1.35f})
      for (float forward : {0.2f, 0.3f, 0.4f}) targets.push_back({Vec3f(x * across, height, forward), key++});
  return targets;
}

}  // namespace

TEST(Reach, AGridOfTargetsIsReachedWithinTheBoundsByEitherHand) {
  for (script::Side side : {script::Side::Right, script::Side::Left}) {
    const std::string name(script::kSideNames[static_cast<int>(side)]);
    std::string text = "HAND " + name + " DEFAULT DETAIL 8\n";
    const std::vector<Target> targets = gridInFront(side);
    for (const Target& t : targets)
      text += "REACH " + name + " PALM_CENTER " + std::to_string(t.key) + " " + vec(t.point.x, t.point.y, t.point.z) + " APPROACH 0 -1 0\n";
    ReachShot s(text);
    ASSERT_TRUE(s.ok()) << s.messages();
    ASSERT_EQ(s.shot().reaches().size(), targets.size());
    for (const Target& t : targets) {
      const ReachShot::Posed p = s.at(t.key, side, "PALM_CENTER");
      EXPECT_LE((p.landmark - t.point).length(), kDistanceBound) << name << " key " << t.key << " at " << p.landmark << " for " << t.point;
      EXPECT_LE(degreesBetween(p.palm, Vec3f(0, -1, 0)), kAngleBound) << name << " key " << t.key;
      expectWithinLimits(s, t.key, side);
    }
  }
}

TEST(Reach, AFingertipReachesAPointWithoutAnApproach) {
  ReachShot s("HAND RIGHT DEFAULT DETAIL 8\nREACH RIGHT INDEX_TIP 2 -0.25 1.2 0.35\n");
  ASSERT_TRUE(s.ok()) << s.messages();
  EXPECT_LE((s.at(2, script::Side::Right, "INDEX_TIP").landmark - Vec3f(-0.25f, 1.2f, 0.35f)).length(), kDistanceBound);
  expectWithinLimits(s, 2, script::Side::Right);
}

TEST(Reach, SuccessiveKeysMoveSmoothlyWithoutFlips) {
  // The palm sweeps 30 cm across in 3 cm steps: each key's pose is the one nearest the previous key's.
  std::string text = "HAND RIGHT DEFAULT DETAIL 8\n";
  for (int k = 1; k <= 11; ++k) text += "REACH RIGHT PALM_CENTER " + std::to_string(k) + " " + vec(-0.35 + 0.03 * (k - 1), 1.05, 0.35) + " APPROACH 0 -1 0\n";
  ReachShot s(text);
  ASSERT_TRUE(s.ok()) << s.messages();
  for (int k = 2; k <= 11; ++k) {
    const std::vector<double> a = s.angles(k - 1, script::Side::Right), b = s.angles(k, script::Side::Right);
    double change = 0;
    for (std::size_t j = 0; j < a.size(); ++j) change = std::max(change, std::abs(b[j] - a[j]));
    EXPECT_LT(change, 15.0) << "key " << k << ": an angle jumps by " << change << " degrees";
    const Vec3f target(static_cast<float>(-0.35 + 0.03 * (k - 1)), 1.05f, 0.35f);
    EXPECT_LE((s.at(k, script::Side::Right, "PALM_CENTER").landmark - target).length(), kDistanceBound);
  }
}

TEST(Reach, HoldKeepsThePoseToItsKeyframe) {
  ReachShot s("HAND RIGHT DEFAULT DETAIL 8\nREACH RIGHT PALM_CENTER 2 -0.2 1.1 0.35 APPROACH 0 -1 0 HOLD 5\nKEY 2 2 TENSION 1\nKEY 5 5 TENSION 1\n");
  ASSERT_TRUE(s.ok()) << s.messages();
  EXPECT_EQ(s.angles(2, script::Side::Right), s.angles(5, script::Side::Right));
  for (int key : {2, 5}) {
    const ReachShot::Posed p = s.at(key, script::Side::Right, "PALM_CENTER");
    EXPECT_LE((p.landmark - Vec3f(-0.2f, 1.1f, 0.35f)).length(), kDistanceBound) << key;
  }
  // Between the keys too: the same values held flat.
  EXPECT_LE((s.at(3, script::Side::Right, "PALM_CENTER").landmark - Vec3f(-0.2f, 1.1f, 0.35f)).length(), kDistanceBound);
}

TEST(Reach, WritesOrdinaryKeysThatALaterCommandOverrides) {
  const std::string reach = "HAND RIGHT DEFAULT DETAIL 8\nREACH RIGHT PALM_CENTER 3 -0.2 1.1 0.35 APPROACH 0 -1 0 HOLD 4\n";
  ReachShot plain(reach);
  ASSERT_TRUE(plain.ok()) << plain.messages();
  // The keys carry the REACH command's location (line 2), as AUTO_*'s carry theirs.
  const script::Track* flexion = plain.program().findTrack("RIGHT.SHOULDER.FLEXION");
  ASSERT_TRUE(flexion);
  ASSERT_EQ(flexion->keys.size(), 2u);
  EXPECT_EQ(flexion->keys[0].loc.line, 2);
  // A later ELBOW TWISTING at key 3: its value is kept there, and REACH solved the others around it.
  ReachShot over(reach + "ELBOW RIGHT TWISTING 3 3 1 -40\n");
  ASSERT_TRUE(over.ok()) << over.messages();
  EXPECT_EQ(keyValue(over.program(), "RIGHT.ELBOW.TWISTING", 3), -40.0);
  EXPECT_LE((over.at(3, script::Side::Right, "PALM_CENTER").landmark - Vec3f(-0.2f, 1.1f, 0.35f)).length(), kDistanceBound);
  // HOLD's key 4 holds the pose solved at 3, the command's angle with it.
  EXPECT_EQ(over.angles(4, script::Side::Right), over.angles(3, script::Side::Right));
  // A later command at HOLD's keyframe keeps its value there; the keyframe itself is the REACH's.
  ReachShot atHold(reach + "ELBOW RIGHT TWISTING 4 4 1 -40\n");
  ASSERT_TRUE(atHold.ok()) << atHold.messages();
  EXPECT_EQ(keyValue(atHold.program(), "RIGHT.ELBOW.TWISTING", 4), -40.0);
  EXPECT_EQ(atHold.program().findTrack("RIGHT.ELBOW.TWISTING")->keys[0].loc.line, 2);
  EXPECT_LE((atHold.at(3, script::Side::Right, "PALM_CENTER").landmark - Vec3f(-0.2f, 1.1f, 0.35f)).length(), kDistanceBound);
  // An earlier command's key is replaced by the REACH (its value is where the solve starts from).
  ReachShot earlier("ELBOW RIGHT TWISTING 3 3 1 -40\n" + reach);
  ASSERT_TRUE(earlier.ok()) << earlier.messages();
  EXPECT_NE(keyValue(earlier.program(), "RIGHT.ELBOW.TWISTING", 3), -40.0);
  EXPECT_EQ(earlier.program().findTrack("RIGHT.ELBOW.TWISTING")->keys[0].loc.line, 3);
  EXPECT_LE((earlier.at(3, script::Side::Right, "PALM_CENTER").landmark - Vec3f(-0.2f, 1.1f, 0.35f)).length(), kDistanceBound);
}

TEST(Reach, AnObjectIsReachedAtItsSurfaceAlongTheApproachHeldBackByTheStandoff) {
  // A 4 cm ball: from above, the palm stops 5 mm over its top (a pole vertex: exactly on the sphere).
  ReachShot s("HAND RIGHT DEFAULT DETAIL 8\nOBJECT BALL SPHERE 0.04 AT -0.2 1.0 0.35\nREACH RIGHT PALM_CENTER 2 BALL APPROACH 0 -1 0 STANDOFF 5\n");
  ASSERT_TRUE(s.ok()) << s.messages();
  ASSERT_EQ(s.shot().reaches().size(), 1u);
  EXPECT_EQ(s.shot().reaches()[0].surfaceFacet / 64, 0);  // the north cap's fan
  const ReachShot::Posed p = s.at(2, script::Side::Right, "PALM_CENTER");
  EXPECT_LE((p.landmark - Vec3f(-0.2f, 1.045f, 0.35f)).length(), kDistanceBound) << p.landmark;
  EXPECT_LE(degreesBetween(p.palm, Vec3f(0, -1, 0)), kAngleBound);
  // The default standoff is 3 mm; a glass's side from the hand's side (+X: the right palm faces the
  // body's midline), where the side's facets are 0.02 mm inside the true cylinder at most.
  ReachShot c("HAND RIGHT DEFAULT DETAIL 8\nOBJECT GLASS CYLINDER 0.03 0.1 AT -0.15 1.0 0.4\nREACH RIGHT PALM_CENTER 2 GLASS APPROACH 1 0 0\n");
  ASSERT_TRUE(c.ok()) << c.messages();
  const ReachShot::Posed q = c.at(2, script::Side::Right, "PALM_CENTER");
  EXPECT_LE((q.landmark - Vec3f(-0.15f - 0.03f - 0.003f, 1.0f, 0.4f)).length(), kDistanceBound) << q.landmark;
  EXPECT_LE(degreesBetween(q.palm, Vec3f(1, 0, 0)), kAngleBound);
  // Without APPROACH: from where the landmark is at the previous key toward the centre.
  ReachShot free("HAND RIGHT DEFAULT DETAIL 8\nOBJECT GLASS CYLINDER 0.03 0.1 AT -0.15 1.0 0.4\nREACH RIGHT PALM_CENTER 2 GLASS\n");
  ASSERT_TRUE(free.ok()) << free.messages();
  const grasp::ReachResult& r = free.shot().reaches()[0];
  EXPECT_LE((free.at(2, script::Side::Right, "PALM_CENTER").landmark - r.target).length(), kDistanceBound);
  EXPECT_NEAR(r.approach.length(), 1.0f, 1e-6f);
  EXPECT_GT(r.approach.z, 0.5f);  // from the hand hanging at rest, forward and up toward the glass
  EXPECT_GT(r.approach.y, 0.1f);
  EXPECT_NEAR((r.surfacePoint - r.target).length(), 0.003f, 1e-6f);
}

TEST(Reach, AFacetIsAimedAtOrRefusedWhenHidden) {
  // The cylinder's top cap, facet 150, from above: the landmark over that facet's centre.
  ReachShot s("HAND RIGHT DEFAULT DETAIL 8\nOBJECT CAN CYLINDER 0.04 0.1 AT -0.2 1.0 0.35\nREACH RIGHT PALM_CENTER 2 CAN FACET 150 APPROACH 0 -1 0 STANDOFF 0\n");
  ASSERT_TRUE(s.ok()) << s.messages();
  ASSERT_EQ(s.shot().reaches().size(), 1u);
  EXPECT_EQ(s.shot().reaches()[0].surfaceFacet, 150);
  EXPECT_NEAR(s.shot().reaches()[0].target.y, 1.05f, 1e-6f);
  // The bottom cap from above is behind the top.
  ReachShot hidden("HAND RIGHT DEFAULT DETAIL 8\nOBJECT CAN CYLINDER 0.04 0.1 AT -0.2 1.0 0.35\nREACH RIGHT PALM_CENTER 2 CAN FACET 200 APPROACH 0 -1 0\n");
  ASSERT_TRUE(hidden.loaded->shot);
  ASSERT_EQ(hidden.loaded->diagnostics.errorCount(), 1) << hidden.messages();
  const script::Diagnostic& d = hidden.loaded->diagnostics.all().front();
  EXPECT_EQ(d.loc.line, 3);
  EXPECT_EQ(d.loc.col, 37);
  EXPECT_NE(d.message.find("facet 200 of CAN is hidden from the approach"), std::string::npos) << d.message;
  // Out of range.
  ReachShot range("HAND RIGHT DEFAULT DETAIL 8\nOBJECT CAN CYLINDER 0.04 0.1 AT -0.2 1.0 0.35\nREACH RIGHT PALM_CENTER 2 CAN FACET 256\n");
  ASSERT_EQ(range.loaded->diagnostics.errorCount(), 1) << range.messages();
  EXPECT_NE(range.loaded->diagnostics.all().front().message.find("facet 256 is out of range (CAN has 256 facets"), std::string::npos);
}

TEST(Reach, AnUnreachableTargetIsALocatedErrorWithTheResidualAndTheLimitingJoint) {
  ReachShot s("HAND RIGHT DEFAULT DETAIL 8\n\n  REACH RIGHT PALM_CENTER 2 -0.2 1.2 1.5 APPROACH 0 -1 0\n");
  ASSERT_TRUE(s.loaded->shot);
  ASSERT_EQ(s.loaded->diagnostics.errorCount(), 1) << s.messages();
  const script::Diagnostic& d = s.loaded->diagnostics.all().front();
  EXPECT_EQ(d.loc.line, 3);
  EXPECT_EQ(d.loc.col, 3);
  EXPECT_NE(d.message.find("REACH: RIGHT PALM_CENTER cannot reach (-0.2000, 1.2000, 1.5000) at key 2: the closest is "), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("limited by RIGHT.ELBOW.FLEXION at "), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("(the arm at full stretch)"), std::string::npos) << d.message;
  // Within the arm's length, but the shoulder may not lift the arm so far (JOINT ... MAXANGLE 20).
  ReachShot limited("HAND RIGHT DEFAULT DETAIL 8\nJOINT RIGHT SHOULDER MAXANGLE 20\nREACH RIGHT PALM_CENTER 2 -0.2 1.3 0.4 APPROACH 0 -1 0\n");
  ASSERT_EQ(limited.loaded->diagnostics.errorCount(), 1) << limited.messages();
  EXPECT_NE(limited.loaded->diagnostics.all().front().message.find("limited by RIGHT.SHOULDER.FLEXION at its limit of 20.000 degrees"), std::string::npos)
      << limited.messages();
  // ... which it reaches with the default limits.
  ReachShot free("HAND RIGHT DEFAULT DETAIL 8\nREACH RIGHT PALM_CENTER 2 -0.2 1.3 0.4 APPROACH 0 -1 0\n");
  EXPECT_TRUE(free.ok()) << free.messages();
  // Nothing is keyed for it.
  EXPECT_TRUE(std::isnan(keyValue(s.program(), "RIGHT.SHOULDER.FLEXION", 2)));
}

TEST(Reach, ProblemsFoundAtSolveTimeAreLocated) {
  auto single = [](const std::string& text, int line, int col, const std::string& fragment) {
    ReachShot s(text);
    ASSERT_TRUE(s.loaded->shot) << s.messages();
    ASSERT_EQ(s.loaded->diagnostics.errorCount(), 1) << s.messages();
    const script::Diagnostic& d = s.loaded->diagnostics.all().front();
    EXPECT_EQ(d.loc.line, line) << d.message;
    EXPECT_EQ(d.loc.col, col) << d.message;
    EXPECT_NE(d.message.find(fragment), std::string::npos) << d.message;
  };
  single("REACH RIGHT PALM_CENTER 2 0 1 0.3\n", 1, 1, "REACH: there is no RIGHT hand");
  single("HAND RIGHT DEFAULT DETAIL 8\nREACH RIGHT PALM_CENTRE 2 0 1 0.3\n", 2, 13, "'PALM_CENTRE' is no landmark of the RIGHT hand");
}

TEST(Reach, BadArgumentsAreLocatedErrors) {
  expectError("REACH RIGHT PALM_CENTER 2\n", 1, 26, "missing the target");
  expectError("REACH MIDDLE PALM_CENTER 2 0 1 0\n", 1, 7, "LEFT");
  expectError("REACH RIGHT 17 2 0 1 0\n", 1, 13, "must be a landmark name");
  expectError("REACH RIGHT PALM_CENTER two 0 1 0\n", 1, 25, "keyframe");
  expectError("REACH RIGHT PALM_CENTER 2 0 1\n", 1, 30, "missing target z");
  expectError("REACH RIGHT PALM_CENTER 2 0 1 0 APPROACH 0 0 0\n", 1, 42, "APPROACH direction must not be zero");
  expectError("REACH RIGHT PALM_CENTER 2 0 1 0 STANDOFF 3\n", 1, 42, "needs an APPROACH");
  expectError("REACH RIGHT PALM_CENTER 2 0 1 0 APPROACH 0 -1 0 STANDOFF -1\n", 1, 58, "standoff (millimetres) must be in [0, 1000]");
  expectError("REACH RIGHT PALM_CENTER 2 0 1 0 HOLD 2\n", 1, 38, "HOLD 2 must be a keyframe after 2");
  expectError("REACH RIGHT PALM_CENTER 2 0 1 0 FACET 3\n", 1, 33, "FACET is for an object target");
  expectError("OBJECT BALL SPHERE 0.04\nREACH RIGHT PALM_CENTER 2 BALL APPROACH 0 -1 0 FACET 3\n", 2, 48, "FACET comes right after the target object");
  expectError("OBJECT BALL SPHERE 0.04\nREACH RIGHT PALM_CENTER 2 BAL\n", 2, 27, "did you mean 'BALL'");
  expectError("OBJECT BALL SPHERE 0.04\nREACH RIGHT PALM_CENTER 2 BALL FACET x\n", 2, 38, "target facet");
  expectError("REACH RIGHT PALM_CENTER 2 0 1 0 APPROCH 0 -1 0\n", 1, 33, "did you mean 'APPROACH'");
}

// The objects (spheres of radius 2, 3, 4.5 and 6 cm, a 6 cm cube, cylinders of radius 2 and
// 4 cm, the shipped apple and glass), two places in front of each hand: the palm's centre comes to
// each from above (the glass: from the hand's side, past its open top), ending the default 3 mm
// standoff from the object's surface, the palm facing the approach. The distance is measured on
// the object's own mesh where the shot places it, apart from the solver.
TEST(Reach, TheGraspTargetsAreReachedByEitherHandWithTheStandoff) {
  const std::string props = std::string(HF_SOURCE_DIR) + "/scenes/props/";
  const std::vector<std::string> shapes = {"SPHERE 0.02", "SPHERE 0.03", "SPHERE 0.045", "SPHERE 0.06", "BOX 0.06 0.06 0.06",
                                           "CYLINDER 0.02 0.12", "CYLINDER 0.04 0.12", "\"" + props + "apple.glb\"", "\"" + props + "glass.glb\""};
  for (const std::string& shape : shapes) {
    const bool glass = shape.find("glass") != std::string::npos;
    std::string text = "HAND RIGHT DEFAULT DETAIL 8\nHAND LEFT DEFAULT DETAIL 8\n";
    struct Reached {
      std::string object;
      script::Side side;
      int key;
      Vec3f approach;
    };
    std::vector<Reached> reached;
    for (script::Side side : {script::Side::Right, script::Side::Left}) {
      const std::string name(script::kSideNames[static_cast<int>(side)]);
      const float x = side == script::Side::Right ? -1.0f : 1.0f;
      const Vec3f places[2] = {Vec3f(0.2f * x, 1.0f, 0.35f), Vec3f(0.3f * x, 0.98f, 0.3f)};
      for (int p = 0; p < 2; ++p) {
        const std::string object = name + std::to_string(p);
        const Vec3f approach = glass ? Vec3f(-x, 0, 0) : Vec3f(0, -1, 0);
        text += "OBJECT " + object + " " + shape + " AT " + vec(places[p].x, places[p].y, places[p].z) + "\n";
        text += "REACH " + name + " PALM_CENTER " + std::to_string(p + 1) + " " + object + " APPROACH " + vec(approach.x, approach.y, approach.z) + "\n";
        reached.push_back({object, side, p + 1, approach});
      }
    }
    ReachShot s(text);
    ASSERT_TRUE(s.ok()) << shape << "\n" << s.messages();
    for (const Reached& r : reached) {
      const ReachShot::Posed posed = s.at(r.key, r.side, "PALM_CENTER");
      const int object = s.program().findObject(r.object);
      const grasp::Solid solid = grasp::makeSolid(s.shot().objectModels()[static_cast<std::size_t>(object)], s.shot().objectTransforms()[static_cast<std::size_t>(object)]);
      const float gap = grasp::distanceToSurface(solid, posed.landmark);
      EXPECT_NEAR(gap, 0.003f, kDistanceBound) << shape << " " << r.object;
      EXPECT_LT(grasp::windingNumber(solid, posed.landmark), 0.5) << shape << " " << r.object << ": the palm's centre is inside";
      EXPECT_LE(degreesBetween(posed.palm, r.approach), kAngleBound) << shape << " " << r.object;
    }
  }
}

// `handfactory pose` solves a script's REACHes even when it has no object and no AUTO_*: its
// listing shows the reached angles as keys (before, such a script was not loaded as a shot).
TEST(Reach, PoseListsTheReachedKeys) {
  test::TempDir dir;
  const std::string script = dir.write("reach.hf", "HAND RIGHT DEFAULT DETAIL 8\nREACH RIGHT PALM_CENTER 2 -0.2 1.1 0.35 APPROACH 0 -1 0\n").string();
  std::string output;
  ASSERT_EQ(test::runCli({"pose", script, "--frame", "48", "--joint", "RIGHT.ELBOW"}, &output), 0) << output;
  EXPECT_NE(output.find("RIGHT.ELBOW.FLEXION"), std::string::npos) << output;
  const std::size_t line = output.find("RIGHT.ELBOW.FLEXION");
  EXPECT_NE(output.substr(line, output.find('\n', line) - line).find("keyed"), std::string::npos) << output;
}
