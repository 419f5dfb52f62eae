// GRASP (issue 23 item 2): the autograsp. Every check is made on the shot as it renders, apart from
// the solver: the frame's deformed skin (Shot::hands), the object where the shot places it
// (Shot::objectTransforms), each skin vertex given to its digit by its nearest bone at rest (the
// proximal assignment, computed here), the gap and depth measured with the penetration queries.
// The hands are DETAIL 6 (the golden scripts' level): coarser skin's flat facets between vertices
// cut into a small sphere by more than the bounds measure.
#include "app/grasp_report.h"
#include "grasp/autograsp.h"
#include "grasp/contact_skin.h"
#include "grasp/intersection.h"
#include "grasp/object_axis.h"
#include "grasp/penetration.h"
#include "jld/segments.h"
#include "mesh/primitives.h"
#include "script/joints.h"
#include "script_test_support.h"
#include "shot/shot.h"
#include "temp_dir.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

using namespace hf;
using script::Finger;
using script::Side;
using script::testing::expectError;

namespace {

constexpr double kGapBound = 0.5e-3;         // the bounds: every digit within 0.5 mm of the object,
constexpr double kDepthBound = 0.5e-3;       // no point of the skin deeper than 0.5 mm inside it,
constexpr double kSkinDepthBound = 0.1e-3;   // and 0.1 mm with the contact-aware skin (on by default)

std::string vec(double x, double y, double z) {
  char text[96];
  std::snprintf(text, sizeof text, "%.4f %.4f %.4f", x, y, z);
  return text;
}

struct GraspShot {
  test::TempDir dir;
  std::unique_ptr<shot::LoadedShot> loaded;
  explicit GraspShot(const std::string& text) { loaded = shot::loadShot(dir.write("grasp.hf", text).string()); }
  bool ok() const { return loaded->shot && !loaded->diagnostics.hasErrors(); }
  std::string messages() const { return loaded->diagnostics.format(loaded->sources); }
  shot::Shot& shot() const { return *loaded->shot; }

  // The object as the shot places it at the frame last prepared.
  grasp::Solid object(const std::string& name) const {
    const int o = shot().program().findObject(name);
    return grasp::makeSolid(shot().objectModels()[static_cast<std::size_t>(o)], shot().objectTransforms()[static_cast<std::size_t>(o)]);
  }
};

// Per skin vertex of the side's hand, its digit (0 thumb .. 4 pinky) or -1 (palm, arm): the finger
// of the nearest bone at rest; the thumb's metacarpal counts as the thumb.
std::vector<int> digitOfVertex(const shot::Shot& s, Side side, std::span<const Vec3f> rest) {
  const skeleton::Skeleton& skeleton = s.skeleton();
  const jld::SegmentSet segments = jld::handSegments(skeleton, side);
  std::vector<int> digit(rest.size(), -1);
  for (std::size_t v = 0; v < rest.size(); ++v) {
    const int segment = jld::nearestSegment(skeleton, segments, rest[v]);
    if (segment < 0) continue;
    // A segment leaving a knuckle is the finger's (the metacarpals leave the wrist).
    const int joint = skeleton.joints[static_cast<std::size_t>(segments.segments[static_cast<std::size_t>(segment)].proximal)].scriptJoint;
    if (joint < 0) continue;
    const script::JointRef ref = script::jointAt(joint);
    if (script::isKnuckle(ref.kind)) digit[v] = static_cast<int>(ref.finger);
  }
  return digit;
}

struct Measured {
  std::array<double, 5> gap{};  // per digit: its skin's smallest signed distance to the object
  double depth = 0;             // the deepest point of the whole skin inside the object (facets)
};

// The skin of `side` at `frame` against the object.
Measured measure(const GraspShot& g, Side side, const std::string& object, int frame) {
  g.shot().prepareFrame(frame);
  Measured m;
  m.gap.fill(1.0);
  const grasp::Solid solid = g.object(object);
  mesh::EmbreeDevice& device = g.shot().device();
  const grasp::SurfaceIndex objectIndex(device, solid.positions, solid.indices);
  for (const shot::Shot::HandView& hand : g.shot().hands()) {
    if (hand.side != side) continue;
    const std::vector<int> digit = digitOfVertex(g.shot(), side, hand.model->skin.positions);
    // The skin's points: its vertices, and its triangles' centres and edges' midpoints (a digit's
    // triangle is one whose corners are all on it).
    auto look = [&](int d, const Vec3f& p) {
      const grasp::SurfaceIndex::Closest c = objectIndex.closest(p, 0.05f);
      if (!std::isfinite(c.distance)) return;
      const double s = objectIndex.inside(p) ? -c.distance : c.distance;
      m.gap[static_cast<std::size_t>(d)] = std::min(m.gap[static_cast<std::size_t>(d)], s);
    };
    for (std::size_t v = 0; v < hand.positions.size(); ++v)
      if (digit[v] >= 0) look(digit[v], hand.positions[v]);
    const std::vector<std::uint32_t>& tri = hand.model->skin.indices;
    for (std::size_t t = 0; t + 2 < tri.size(); t += 3) {
      const int d = digit[tri[t]];
      if (d < 0 || digit[tri[t + 1]] != d || digit[tri[t + 2]] != d) continue;
      const Vec3f &a = hand.positions[tri[t]], &b = hand.positions[tri[t + 1]], &c = hand.positions[tri[t + 2]];
      for (const Vec3f& p : {(a + b + c) / 3.0f, (a + b) * 0.5f, (b + c) * 0.5f, (c + a) * 0.5f}) look(d, p);
    }
    const grasp::SurfaceIndex skin(device, std::vector<Vec3f>(hand.positions.begin(), hand.positions.end()), hand.model->skin.indices);
    m.depth = grasp::surfaceInside(skin, objectIndex).depth;
    // And the object's vertices against the digits' triangles (an object's edge or corner nearer
    // a facet than any point of the skin looked at above), outside the skin.
    for (const Vec3f& p : solid.positions) {
      const grasp::SurfaceIndex::Closest c = skin.closest(p, 0.005f);
      if (!std::isfinite(c.distance) || skin.inside(p)) continue;
      const int d = digit[tri[3 * c.facet]];
      if (d < 0 || digit[tri[3 * c.facet + 1]] != d || digit[tri[3 * c.facet + 2]] != d) continue;
      m.gap[static_cast<std::size_t>(d)] = std::min(m.gap[static_cast<std::size_t>(d)], static_cast<double>(c.distance));
    }
  }
  return m;
}

// The grasp is force closure at `frame` as check --contacts measures it (app::GraspReport: the
// holding hand's contacts, one per phalanx and the palm, and the Ferrari-Canny epsilon of
// grasp::graspQuality, friction 0.5).
bool forceClosure(const GraspShot& g, const std::string& what, int frame) {
  g.shot().prepareFrame(frame);
  const app::GraspReport report(g.shot());
  const std::vector<std::size_t> active = report.activeAt(frame);
  EXPECT_EQ(active.size(), 1u) << what;
  if (active.size() != 1) return false;
  const app::GraspMeasure m = report.measure(active[0]);
  if (!m.quality.forceClosure)
    std::printf("not force closure: %s: epsilon %.3f over %zu contacts; digits without contact: %s\n", what.c_str(),
                m.quality.epsilon, m.contacts.size(), m.digitsWithoutContact.empty() ? "none" : m.digitsWithoutContact.c_str());
  return m.quality.forceClosure;
}

}  // namespace

// The acceptance list's objects, each at two reachable points in front of either hand: REACH puts
// the middle finger's first pad (MIDDLE_PAD1) 12 mm from it, from above (the cylinders and the
// glass from the hand's side); GRASP POWER moves the open hand on along the approach until it meets
// the object, closes every digit onto it (the thumb's preshape the one of best epsilon) and holds it
// to key 3. Measured on the rendered skin at the grasp and at the end of the hold (the arm lifted
// between), with the contact-aware skin (the default) and without it (CONTACT_SKIN OFF, the same
// solve): every digit within 0.5 mm, nothing deeper than 0.1 mm with the contact-aware skin and
// 0.5 mm without; and force closure as check --contacts measures it.
TEST(Autograsp, PowerGraspsTheAcceptanceObjectsWithEitherHand) {
  const std::string props = std::string(HF_SOURCE_DIR) + "/scenes/props/";
  const std::vector<std::string> shapes = {"SPHERE 0.02", "SPHERE 0.03", "SPHERE 0.045", "SPHERE 0.06", "BOX 0.06 0.06 0.06",
                                           "CYLINDER 0.02 0.12", "CYLINDER 0.04 0.12", "\"" + props + "apple.glb\"", "\"" + props + "glass.glb\""};
  int grasps = 0;
  for (const std::string& shape : shapes) {
    const bool side_ = shape.find("glass") != std::string::npos || shape.find("CYLINDER") != std::string::npos;
    for (Side side : {Side::Right, Side::Left}) {
      const std::string name(script::kSideNames[static_cast<int>(side)]);
      const float x = side == Side::Right ? -1.0f : 1.0f;
      const Vec3f places[2] = {Vec3f(0.2f * x, 1.0f, 0.35f), Vec3f(0.3f * x, 0.98f, 0.3f)};
      for (int p = 0; p < 2; ++p) {
        const Vec3f& place = places[p];
        const Vec3f approach = side_ ? Vec3f(-x, 0, 0) : Vec3f(0, -1, 0);
        for (const bool contactSkin : {true, false}) {
          std::string text = "HAND " + name + " DEFAULT DETAIL 6\nKEY 1 1 TENSION 1\nKEY 3 3 TENSION 1\n";
          if (!contactSkin) text += "CONTACT_SKIN OFF\n";
          text += "OBJECT THING " + shape + " AT " + vec(place.x, place.y, place.z) + "\n";
          text += "REACH " + name + " MIDDLE_PAD1 1 THING APPROACH " + vec(approach.x, approach.y, approach.z) + " STANDOFF 12 HOLD 3\n";
          text += "GRASP " + name + " THING 1 HOLD 3 TYPE POWER\n";
          GraspShot g(text);
          const std::string what = shape + " " + name + " at " + vec(place.x, place.y, place.z) + (contactSkin ? "" : " CONTACT_SKIN OFF");
          ASSERT_TRUE(g.ok()) << what << "\n" << g.messages();
          ASSERT_EQ(g.shot().grasps().size(), 1u) << what;
          // The approach moved the hand on: the palm or a digit's base met the object before the closing.
          EXPECT_TRUE(g.shot().grasps()[0].reach.has_value()) << what;
          for (int frame : {24, 72}) {
            const Measured m = measure(g, side, "THING", frame);
            for (int d = 0; d < 5; ++d) EXPECT_LE(m.gap[static_cast<std::size_t>(d)], kGapBound) << what << " digit " << d << " frame " << frame;
            EXPECT_LE(m.depth, contactSkin ? kSkinDepthBound : kDepthBound) << what << " frame " << frame;
          }
          if (!contactSkin) continue;  // the same keys: force closure is measured once
          EXPECT_TRUE(forceClosure(g, what, 24)) << what;
          ++grasps;
        }
      }
    }
  }
  EXPECT_EQ(grasps, 36);
}

// POWER's approach to contact writes the arm's angles as keys at the REACH's keys, carried at the
// GRASP's line; a later command at that key wins over it (the WRIST's flexion stays the command's),
// as over the REACH.
TEST(Autograsp, ApproachKeysTheArmAndALaterCommandWins) {
  const std::string base = "HAND RIGHT DEFAULT DETAIL 6\nOBJECT BALL SPHERE 0.03 AT -0.2 1.0 0.35\n"
                           "REACH RIGHT MIDDLE_PAD1 1 BALL APPROACH 0 -1 0 STANDOFF 12\nGRASP RIGHT BALL 1\n";
  GraspShot plain(base);
  ASSERT_TRUE(plain.ok()) << plain.messages();
  ASSERT_EQ(plain.shot().grasps().size(), 1u);
  const grasp::GraspResult& r = plain.shot().grasps()[0];
  ASSERT_TRUE(r.reach.has_value());
  EXPECT_GT(r.approach, 5e-3);   // from 12 mm off, most of the way
  EXPECT_LT(r.approach, 12.5e-3);
  const script::Program& program = plain.shot().program();
  for (const std::string track : {"RIGHT.SHOULDER.FLEXION", "RIGHT.ELBOW.FLEXION", "RIGHT.WRIST.FLEXION"}) {
    for (const script::ScalarKey& k : program.findTrack(track)->keys) {
      if (k.key == 1) {
        EXPECT_EQ(k.loc.line, 4) << track;
      }
    }
  }
  // A wrist flexion the arm can meet the REACH with (the whole degree nearest the approach's).
  const double flexion = std::round(script::testing::keyValue(program, "RIGHT.WRIST.FLEXION", 1)) + 1.0;
  GraspShot wrist(base + "WRIST RIGHT FLEXION 1 1 1 " + std::to_string(flexion) + "\n");
  ASSERT_TRUE(wrist.loaded->shot && !wrist.loaded->diagnostics.hasErrors()) << wrist.messages();
  EXPECT_EQ(script::testing::keyValue(wrist.shot().program(), "RIGHT.WRIST.FLEXION", 1), flexion);
  ASSERT_EQ(wrist.shot().grasps().size(), 1u);
  for (const script::ScalarKey& k : wrist.shot().program().findTrack("RIGHT.WRIST.FLEXION")->keys) {
    if (k.key == 1) {
      EXPECT_EQ(k.loc.line, 5);
    }
  }
}

// PINCH closes the thumb and the index only; PRECISION with DIGITS the digits listed: on the small
// sphere and the thin cylinder, under either hand, those digits touch and the others stay clear.
TEST(Autograsp, PinchAndPrecisionTouchOnlyTheirDigits) {
  struct Case {
    std::string type;
    std::array<bool, 5> touches;
  };
  const std::vector<Case> cases = {{"TYPE PINCH", {true, true, false, false, false}},
                                   {"TYPE PRECISION DIGITS THUMB INDEX MIDDLE", {true, true, true, false, false}}};
  for (const std::string shape : {"SPHERE 0.02", "CYLINDER 0.02 0.12"}) {
    for (Side side : {Side::Right, Side::Left}) {
      const std::string name(script::kSideNames[static_cast<int>(side)]);
      const float x = side == Side::Right ? -1.0f : 1.0f;
      const std::string approach = shape[0] == 'C' ? vec(-x, 0, 0) : "0 -1 0";
      for (const Case& c : cases) {
        std::string text = "HAND " + name + " DEFAULT DETAIL 6\n";
        text += "OBJECT THING " + shape + " AT " + vec(0.2 * x, 1.0, 0.35) + "\n";
        text += "REACH " + name + " MIDDLE_PAD1 1 THING APPROACH " + approach + " STANDOFF 12\n";
        text += "GRASP " + name + " THING 1 " + c.type + "\n";
        GraspShot g(text);
        const std::string what = shape + " " + name + " " + c.type;
        ASSERT_TRUE(g.ok()) << what << "\n" << g.messages();
        const Measured m = measure(g, side, "THING", 24);
        for (int d = 0; d < 5; ++d) {
          if (c.touches[static_cast<std::size_t>(d)])
            EXPECT_LE(m.gap[static_cast<std::size_t>(d)], kGapBound) << what << " digit " << d;
          else
            EXPECT_GT(m.gap[static_cast<std::size_t>(d)], kGapBound) << what << " digit " << d << " touches";
        }
        EXPECT_LE(m.depth, kDepthBound) << what;
      }
    }
  }
}

// The keys: each chosen digit's three flexions at the keyframe and again at HOLD's, the same
// values, carried at the GRASP's line; the hold: the object moves with the carrier from key to
// key2, as OBJECTS would carry it (its pose in the joint's frame constant).
TEST(Autograsp, WritesKeysAndHoldsTheObjectFromKeyToKey2) {
  GraspShot g("HAND RIGHT DEFAULT DETAIL 6\nKEY 1 1 TENSION 1\nKEY 3 3 TENSION 1\nOBJECT BALL SPHERE 0.03 AT -0.2 1.0 0.35\n"
              "REACH RIGHT MIDDLE_PAD1 1 BALL APPROACH 0 -1 0 STANDOFF 12\nSHOULDER RIGHT FLEXION 3 3 1 60\nGRASP RIGHT BALL 1 HOLD 3\n");
  ASSERT_TRUE(g.ok()) << g.messages();
  const script::Program& program = g.shot().program();
  for (const std::string finger : {"THUMB", "INDEX", "MIDDLE", "RING", "PINKY"}) {
    for (const std::string knuckle : {"KNUCKLES1", "KNUCKLES2", "KNUCKLES3"}) {
      const std::string track = "RIGHT." + finger + "." + knuckle + ".FLEXION";
      const double at1 = script::testing::keyValue(program, track, 1), at3 = script::testing::keyValue(program, track, 3);
      EXPECT_FALSE(std::isnan(at1)) << track;
      EXPECT_EQ(at1, at3) << track;
      for (const script::ScalarKey& k : program.findTrack(track)->keys) EXPECT_EQ(k.loc.line, 7) << track;
    }
  }
  ASSERT_EQ(g.shot().grasps().size(), 1u);
  const script::JointRef carrier = g.shot().grasps()[0].carrier;
  const int joint = g.shot().skeleton().jointOf(carrier);
  ASSERT_GE(joint, 0);
  const int ball = program.findObject("BALL");
  auto relative = [&](int frame) {
    g.shot().prepareFrame(frame);
    return g.shot().objectTransforms()[static_cast<std::size_t>(ball)] * g.shot().worldFrames()[static_cast<std::size_t>(joint)].inverse();
  };
  const Mat44f start = relative(24);
  for (int frame : {36, 48, 72}) {
    const Mat44f r = relative(frame);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(r[i][j], start[i][j], 1e-5) << frame;
  }
  // And it moved: the shoulder lifted it.
  g.shot().prepareFrame(24);
  const Vec3f before = g.shot().objectTransforms()[static_cast<std::size_t>(ball)].translation();
  g.shot().prepareFrame(72);
  EXPECT_GT((g.shot().objectTransforms()[static_cast<std::size_t>(ball)].translation() - before).length(), 0.05f);
}

// The same script solves to the same keys, bit for bit, whatever the thread count (the solver runs
// on one thread; this checks that two loads agree).
TEST(Autograsp, IsDeterministic) {
  const std::string text = "HAND RIGHT DEFAULT DETAIL 6\nOBJECT BALL SPHERE 0.03 AT -0.2 1.0 0.35\nREACH RIGHT MIDDLE_PAD1 1 BALL APPROACH 0 -1 0 STANDOFF 12\nGRASP RIGHT BALL 1\n";
  GraspShot a(text), b(text);
  ASSERT_TRUE(a.ok() && b.ok()) << a.messages();
  ASSERT_EQ(a.shot().program().tracks.size(), b.shot().program().tracks.size());
  for (std::size_t t = 0; t < a.shot().program().tracks.size(); ++t) {
    const auto& ka = a.shot().program().tracks[t].keys;
    const auto& kb = b.shot().program().tracks[t].keys;
    ASSERT_EQ(ka.size(), kb.size());
    for (std::size_t k = 0; k < ka.size(); ++k) EXPECT_EQ(ka[k].value, kb[k].value) << a.shot().program().tracks[t].name;
  }
}

// Every bad argument at its word.
TEST(Autograsp, CommandErrorsAreLocated) {
  expectError("GRASP RIGHT\n", 1, 12, "object name");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BALL two\n", 2, 18, "keyframe");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP MIDDLE BALL 2\n", 2, 7, "side");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BALL 2 TYPE GRIP\n", 2, 25, "grasp type");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BALL 2 HOLD 2\n", 2, 25, "HOLD 2 must be a keyframe after 2");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BALL 2 DIGITS\n", 2, 26, "DIGITS needs at least one finger");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BALL 2 DIGITS INDEX INDEX\n", 2, 33, "names INDEX twice");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BALL 2 DIGITS INDEX THUMBS\n", 2, 33, "finger");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BALL 2 BY INDEX KNUCKLES4\n", 2, 29, "knuckle");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BALL 2 TYPE PINCH TYPE POWER\n", 2, 31, "TYPE is given twice");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BALL 2 HOLDS 3\n", 2, 20, "did you mean 'HOLD'");
  expectError("OBJECT BALL SPHERE 0.03\nGRASP RIGHT BAL 2\n", 2, 13, "did you mean 'BALL'");
}

// The solver's refusals, at the command with the reason: no hand, an object too big for the hand,
// a digit that never touches, and (REACH's) an object out of reach.
TEST(Autograsp, RefusalsAreLocatedWithTheReason) {
  auto single = [](const std::string& text, int line, int col, const std::string& fragment) {
    GraspShot g(text);
    ASSERT_EQ(g.loaded->diagnostics.errorCount(), 1u) << g.messages();
    const std::string messages = g.messages();
    EXPECT_NE(messages.find("grasp.hf:" + std::to_string(line) + ":" + std::to_string(col) + ": error"), std::string::npos) << messages;
    EXPECT_NE(messages.find(fragment), std::string::npos) << messages;
  };
  single("OBJECT BALL SPHERE 0.03 AT -0.2 1.0 0.35\nGRASP RIGHT BALL 1\n", 2, 1, "GRASP: there is no RIGHT hand");
  single("HAND RIGHT DEFAULT DETAIL 6\nOBJECT CRATE BOX 0.3 0.1 0.3 AT -0.2 0.98 0.35\nREACH RIGHT PALM_CENTER 1 CRATE APPROACH 0 -1 0\nGRASP RIGHT CRATE 1\n", 4, 13,
         "CRATE is too big for the RIGHT hand");
  single("HAND RIGHT DEFAULT DETAIL 6\nOBJECT BALL SPHERE 0.02 AT -0.2 1.0 0.35\nREACH RIGHT PALM_CENTER 1 -0.2 1.2 0.35 APPROACH 0 -1 0\nGRASP RIGHT BALL 1\n", 4, 1,
         "never touches BALL");
  single("HAND RIGHT DEFAULT DETAIL 6\nOBJECT BALL SPHERE 0.03 AT -0.2 1.0 1.6\nREACH RIGHT PALM_CENTER 1 BALL APPROACH 0 -1 0\nGRASP RIGHT BALL 1\n", 3, 1,
         "cannot reach BALL");
}

// The long axis GRASP POWER wraps the fingers round (object_axis.h): a cylinder's, whatever its
// tessellation or turn; none for a sphere, a cube, a short wide disc or an empty surface.
TEST(ObjectAxis, ALongObjectsAxisAndNoneForRoundOrCubicOnes) {
  for (int segments : {12, 64}) {
    const mesh::TriangleMesh rod = mesh::makeCylinder(0.02f, 0.12f, segments);
    const std::optional<Vec3f> axis = grasp::longAxis(rod.positions, rod.indices);
    ASSERT_TRUE(axis.has_value()) << segments;
    EXPECT_GT(std::abs(axis->y), 0.9999f) << segments;
    EXPECT_GT(axis->y, 0.0f);  // the sign fixed: its largest component positive
  }
  // Turned 30 degrees about z and moved: the axis turns with it.
  mesh::TriangleMesh turned = mesh::makeCylinder(0.04f, 0.12f, 48);
  const float c = std::cos(radians(30.0f)), s = std::sin(radians(30.0f));
  for (Vec3f& p : turned.positions) p = Vec3f(c * p.x - s * p.y, s * p.x + c * p.y, p.z) + Vec3f(1, 2, 3);
  const std::optional<Vec3f> axis = grasp::longAxis(turned.positions, turned.indices);
  ASSERT_TRUE(axis.has_value());
  EXPECT_GT(std::abs(axis->dot(Vec3f(-s, c, 0))), 0.9999f);
  EXPECT_FALSE(grasp::longAxis(mesh::makeSphere(0.03f, 32).positions, mesh::makeSphere(0.03f, 32).indices).has_value());
  const mesh::TriangleMesh cube = mesh::makeBox(Vec3f(0.06f));
  EXPECT_FALSE(grasp::longAxis(cube.positions, cube.indices).has_value());
  const mesh::TriangleMesh disc = mesh::makeCylinder(0.05f, 0.02f, 48);
  EXPECT_FALSE(grasp::longAxis(disc.positions, disc.indices).has_value());
  EXPECT_FALSE(grasp::longAxis({}, {}).has_value());
  const std::vector<Vec3f> flat = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(2, 0, 0)};  // zero area
  const std::vector<std::uint32_t> one = {0, 1, 2};
  EXPECT_FALSE(grasp::longAxis(flat, one).has_value());
}

// POWER on a cylinder taken from its side: the hand turns about the approach so that its fingers
// run round the axis (across it, within the turn's tolerance), closes from the fingers' base and
// holds it in force closure; a sphere keeps the REACH's turn. Through the hold, a later REACH on
// that side keeps the fingers as turned (the held cylinder stays upright within 10 degrees) and
// REACH's result for it is the one solved again.
TEST(Autograsp, PowerTurnsTheFingersRoundALongObjectAndKeepsThemSoThroughTheHold) {
  const std::string head = "HAND RIGHT DEFAULT DETAIL 6\nKEY 1 1 TENSION 1\nKEY 2 2 TENSION 1\nKEY 3 3 TENSION 1\n";
  GraspShot rod(head + "OBJECT ROD CYLINDER 0.02 0.12 AT -0.2 1.0 0.35\n"
                       "REACH RIGHT MIDDLE_PAD1 1 ROD APPROACH 1 0 0 STANDOFF 12 HOLD 2\n"
                       "GRASP RIGHT ROD 1 HOLD 3 TYPE POWER\n"
                       "REACH RIGHT MIDDLE_PAD1 3 -0.2 1.08 0.35 APPROACH 1 0 0\n");
  ASSERT_TRUE(rod.ok()) << rod.messages();
  ASSERT_EQ(rod.shot().grasps().size(), 1u);
  const grasp::GraspResult& r = rod.shot().grasps()[0];
  ASSERT_TRUE(r.fingers.has_value());
  EXPECT_LT(std::abs(r.fingers->y), 1e-3f);  // across the axis (y) and the approach (x)
  EXPECT_LT(std::abs(r.fingers->x), 1e-3f);
  const skeleton::Skeleton& skeleton = rod.shot().skeleton();
  const int wrist = skeleton.jointOf({Side::Right, script::JointKind::Wrist, Finger::Index});
  rod.shot().prepareFrame(24);
  const Mat44f w = rod.shot().worldFrames()[static_cast<std::size_t>(wrist)];
  EXPECT_GT(Vec3f(w[1][0], w[1][1], w[1][2]).normalized().dot(*r.fingers), std::cos(radians(20.0f)));
  EXPECT_TRUE(forceClosure(rod, "the 2 cm rod", 24));
  // The later REACH (key 3, in the hold) was solved again from the turned hand, with its fingers.
  const std::vector<grasp::ReachResult>& reaches = rod.shot().reaches();
  ASSERT_EQ(reaches.size(), 2u);
  EXPECT_EQ(reaches[1].reach, 1u);
  EXPECT_GT(reaches[1].fingersAngle, 0.0);
  EXPECT_LT(reaches[1].fingersAngle, 10.0);
  rod.shot().prepareFrame(72);
  const int o = rod.shot().program().findObject("ROD");
  const Mat44f& toWorld = rod.shot().objectTransforms()[static_cast<std::size_t>(o)];
  const Vec3f up = Vec3f(toWorld[1][0], toWorld[1][1], toWorld[1][2]).normalized();
  EXPECT_GT(std::abs(up.y), std::cos(radians(10.0f)));
  // A sphere is not long: the REACH's own turn.
  GraspShot ball(head + "OBJECT BALL SPHERE 0.03 AT -0.2 1.0 0.35\nREACH RIGHT MIDDLE_PAD1 1 BALL APPROACH 0 -1 0 STANDOFF 12\nGRASP RIGHT BALL 1\n");
  ASSERT_TRUE(ball.ok()) << ball.messages();
  ASSERT_EQ(ball.shot().grasps().size(), 1u);
  EXPECT_FALSE(ball.shot().grasps()[0].fingers.has_value());
}

// A script whose only hold is a GRASP's gets the contact-aware skin too (its hold is known only
// once GRASP is solved, after the hands are built: the skin was bound for OBJECTS holds only, so
// CONTACT_SKIN made no difference here). GRASP itself leaves no skin inside the object, so the
// animator presses harder in the middle of the hold: a key at 2 s bends every digit's second joint
// 2 degrees further (not the carrier's digit, which would swing the object with it). There the
// plain JLD skin (CONTACT_SKIN OFF) sinks into the 4 cm cylinder and the cube, the contact-aware
// skin flattens the pads onto them, and the cube's edges, poking between the pads' vertices, push
// them back (the edges step): 0.46 and 1.05 mm plain, 0.002 and 0.010 mm contact-aware.
TEST(Autograsp, AGraspsHoldGetsTheContactAwareSkinAndAnEdgeBetweenItsVerticesIsKeptOut) {
  for (const std::string shape : {"CYLINDER 0.04 0.12", "BOX 0.06 0.06 0.06"}) {
    const bool box = shape.rfind("BOX", 0) == 0;
    const std::string text = "HAND RIGHT DEFAULT DETAIL 6\nKEY 1 1 TENSION 1\nKEY 2 2 TENSION 1\nKEY 3 3 TENSION 1\nOBJECT THING " + shape +
                             " AT -0.2 1.0 0.35\nREACH RIGHT MIDDLE_PAD1 1 THING APPROACH " + (box ? "0 -1 0" : "1 0 0") +
                             " STANDOFF 12 HOLD 3\nGRASP RIGHT THING 1 HOLD 3 TYPE POWER\n";
    GraspShot solved(text);
    ASSERT_TRUE(solved.ok()) << solved.messages();
    ASSERT_EQ(solved.shot().grasps().size(), 1u);
    EXPECT_LE(measure(solved, Side::Right, "THING", 48).depth, kSkinDepthBound) << shape;
    const grasp::GraspResult& grasp = solved.shot().grasps()[0];
    std::string pressed = text;
    for (const grasp::DigitGrasp& d : grasp.digits) {
      if (d.finger == grasp.carrier.finger) continue;
      char line[128];
      std::snprintf(line, sizeof line, "FINGER23 RIGHT %s KNUCKLES2 2 2 1 %.4f\n", std::string(script::kFingerNames[static_cast<int>(d.finger)]).c_str(), d.flexion[1] + 2.0);
      pressed += line;
    }
    GraspShot on(pressed), off(pressed + "CONTACT_SKIN OFF\n");
    ASSERT_TRUE(on.ok()) << on.messages();
    ASSERT_TRUE(off.ok()) << off.messages();
    const Measured skin = measure(on, Side::Right, "THING", 48), plain = measure(off, Side::Right, "THING", 48);
    const grasp::ContactSkinReport report = on.shot().contactSkinReport(Side::Right);
    std::printf("%s: plain %.3f mm, contact-aware %.3f mm; %zu flattened, %zu pushed off edges\n", shape.c_str(), plain.depth * 1e3, skin.depth * 1e3, report.flattened, report.edgePushed);
    EXPECT_GT(report.flattened, 0u) << shape;
    EXPECT_LE(skin.depth, kSkinDepthBound) << shape;
    EXPECT_GT(plain.depth, kSkinDepthBound) << shape;
    if (box) {
      EXPECT_GT(report.edgePushed, 0u);
    }
  }
}

// The digits close among the rest of the scene, not through it: a ball resting on a table, taken
// from above, has the fingers that wrap under it stop on the table top (the approach stops there
// too), and still every digit touches the ball and the grasp is force closure. Before, the thumb
// and the fingers went through the table (reach_grasp_apple.hf: 13 mm at 10.6 s, 51 frames deeper
// than 1 mm). A ball too small to wrap (1 cm) leaves the digits resting on the table before they
// touch it: located warnings that say so, nothing inside the table.
TEST(Autograsp, TheDigitsStopOnTheRestOfTheScene) {
  auto scene = [](double radius) {
    const double top = 1.0 - radius;  // the ball rests on the table
    return "HAND RIGHT DEFAULT DETAIL 6\nKEY 1 1 TENSION 1\nKEY 3 3 TENSION 1\nOBJECT TABLE BOX 0.5 0.04 0.4 AT " + vec(-0.2, top - 0.02, 0.35) +
           "\nOBJECT BALL SPHERE " + std::to_string(radius) + " AT -0.2 1.0 0.35\n"
           "REACH RIGHT MIDDLE_PAD1 1 BALL APPROACH 0 -1 0 STANDOFF 12 HOLD 3\nGRASP RIGHT BALL 1 HOLD 3 TYPE POWER\n";
  };
  for (const double radius : {0.02, 0.03, 0.045}) {
    GraspShot g(scene(radius));
    const std::string what = "ball of radius " + std::to_string(radius);
    ASSERT_TRUE(g.ok()) << what << "\n" << g.messages();
    EXPECT_EQ(g.loaded->diagnostics.warningCount(), 0) << what << "\n" << g.messages();
    for (int frame : {24, 72}) {
      const Measured ball = measure(g, Side::Right, "BALL", frame);
      for (int d = 0; d < 5; ++d) EXPECT_LE(ball.gap[static_cast<std::size_t>(d)], kGapBound) << what << " digit " << d << " frame " << frame;
      EXPECT_LE(ball.depth, kSkinDepthBound) << what << " frame " << frame;
      EXPECT_LE(measure(g, Side::Right, "TABLE", frame).depth, kDepthBound) << what << " frame " << frame;
    }
    EXPECT_TRUE(forceClosure(g, what, 24));
  }
  GraspShot tiny(scene(0.01));
  ASSERT_TRUE(tiny.ok()) << tiny.messages();
  int resting = 0;
  for (const script::Diagnostic& d : tiny.loaded->diagnostics.all()) {
    if (d.severity != script::Severity::Warning || d.message.find("rests on TABLE") == std::string::npos) continue;
    ++resting;
    EXPECT_EQ(d.loc.line, 7);
    EXPECT_EQ(d.loc.col, 1);
    EXPECT_NE(d.message.find("before it touches it"), std::string::npos) << d.message;
  }
  EXPECT_GT(resting, 0) << tiny.messages();
  for (int frame : {24, 72}) EXPECT_LE(measure(tiny, Side::Right, "TABLE", frame).depth, kDepthBound) << "frame " << frame;
}
