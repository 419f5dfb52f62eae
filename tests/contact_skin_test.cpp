// The contact-aware skin (src/grasp/contact_skin.h, issue 23 item 4): the pads of a hand holding an
// object flatten onto it instead of passing into it, each pad keeping its volume; CONTACT_SKIN OFF
// gives the skin as before; the same bits for any thread count.
#include "grasp/contact_skin.h"
#include "grasp/intersection.h"
#include "grasp/penetration.h"
#include "jld/metrics.h"
#include "jld/segments.h"
#include "mesh/mesh_quality.h"
#include "script/resolve.h"
#include "shot/shot.h"
#include "temp_dir.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

using namespace hf;
using hf::test::TempDir;

namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A shipped script with its asset paths made absolute (so it loads from a scratch folder) and
// `extra` appended.
std::string shippedScript(const std::string& name, const std::string& extra = "") {
  std::string text = readFile(std::string(HF_SOURCE_DIR) + "/scripts/" + name);
  const std::string from = "../scenes/", to = std::string(HF_SOURCE_DIR) + "/scenes/";
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) text.replace(at, from.size(), to);
  return text + "\n" + extra + "\n";
}

std::unique_ptr<shot::LoadedShot> load(const TempDir& dir, const std::string& text, const std::string& name = "shot.hf") {
  std::unique_ptr<shot::LoadedShot> loaded = shot::loadShot(dir.write(name, text).string());
  EXPECT_FALSE(loaded->diagnostics.hasErrors()) << loaded->diagnostics.format(loaded->sources);
  EXPECT_TRUE(loaded->shot);
  return loaded;
}

// The frames at which `object` is held (its OBJECTS intervals, ends included).
std::vector<int> heldFrames(const shot::Shot& shot, const std::string& object, int step = 1) {
  std::vector<int> frames;
  const auto [first, last] = shot.timeline().frameRange();
  for (int f = first; f <= last; f += step) {
    const double t = shot.shutterTimes(f).front();
    for (const script::AttachmentDecl& a : shot.program().attachments)
      if (a.object == object && a.start <= t && t <= a.stop) {
        frames.push_back(f);
        break;
      }
  }
  return frames;
}

// What the skin of `side` does against `object` over `frames`.
struct Measure {
  float deepest = 0;       // metres: the skin's deepest point in the object (surfaceInside, as check --contacts)
  float objectDeepest = 0; // metres: the object's deepest point in the skin
  float volumeChange = 0;  // the job's largest |V after / V before - 1| over the touched pads
  std::size_t flattened = 0;
};
Measure measure(shot::Shot& shot, const std::string& object, const std::vector<int>& frames, script::Side side = script::Side::Right) {
  Measure out;
  const int o = shot.program().findObject(object);
  EXPECT_GE(o, 0);
  std::unique_ptr<grasp::SurfaceIndex> skin;
  for (int frame : frames) {
    shot.prepareFrame(frame);
    for (const shot::Shot::HandView& hand : shot.hands()) {
      if (hand.side != side) continue;
      if (!skin)
        skin = std::make_unique<grasp::SurfaceIndex>(shot.device(), std::vector<Vec3f>(hand.positions.begin(), hand.positions.end()),
                                                     hand.model->skin.indices, true);
      else
        skin->update(hand.positions);
    }
    const grasp::Solid solid = grasp::makeSolid(shot.objectModels()[static_cast<std::size_t>(o)], shot.objectTransforms()[static_cast<std::size_t>(o)]);
    const grasp::SurfaceIndex held(shot.device(), solid.positions, solid.indices);
    out.deepest = std::max(out.deepest, grasp::surfaceInside(*skin, held).depth);
    out.objectDeepest = std::max(out.objectDeepest, grasp::surfaceInside(held, *skin).depth);
    const grasp::ContactSkinReport report = shot.contactSkinReport(side);
    out.volumeChange = std::max(out.volumeChange, report.largestVolumeChange);
    out.flattened = std::max(out.flattened, report.flattened);
  }
  return out;
}

// The skin (positions and normals) of each hand at a frame.
std::vector<std::vector<Vec3f>> skinAt(shot::Shot& shot, int frame) {
  shot.prepareFrame(frame);
  std::vector<std::vector<Vec3f>> out;
  for (const shot::Shot::HandView& hand : shot.hands()) {
    out.emplace_back(hand.positions.begin(), hand.positions.end());
    out.emplace_back(hand.normals.begin(), hand.normals.end());
  }
  return out;
}

bool sameBits(const std::vector<std::vector<Vec3f>>& a, const std::vector<std::vector<Vec3f>>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].size() != b[i].size() || (!a[i].empty() && std::memcmp(a[i].data(), b[i].data(), a[i].size() * sizeof(Vec3f)) != 0)) return false;
  return true;
}

// Per JLD pad of the right hand (its vertices' nearest segment at rest, as the default hand binds
// them), the relative volume change from `before` to `after` (jld::regionVolume from the middle of
// the segment), the largest over the pads that moved.
float largestPadChange(const shot::Shot& shot, std::span<const Vec3f> before, std::span<const Vec3f> after) {
  const shot::Shot::HandView* right = nullptr;
  const std::vector<shot::Shot::HandView> hands = shot.hands();
  for (const shot::Shot::HandView& h : hands)
    if (h.side == script::Side::Right) right = &h;
  if (!right) return 1.0f;
  const jld::SegmentSet segments = jld::handSegments(shot.skeleton(), script::Side::Right);
  const mesh::TriangleMesh& skin = right->model->skin;
  std::vector<int> segmentOf(skin.positions.size());
  for (std::size_t v = 0; v < skin.positions.size(); ++v) segmentOf[v] = jld::nearestSegment(shot.skeleton(), segments, skin.positions[v]);
  float largest = 0;
  for (std::size_t s = 0; s < segments.segments.size(); ++s) {
    std::vector<std::uint8_t> mask(skin.indices.size() / 3, 0);
    bool moved = false;
    for (std::size_t t = 0; t < mask.size(); ++t) {
      const std::uint32_t* c = &skin.indices[3 * t];
      mask[t] = segmentOf[c[0]] == static_cast<int>(s) && segmentOf[c[1]] == static_cast<int>(s) && segmentOf[c[2]] == static_cast<int>(s);
      for (int k = 0; k < 3 && mask[t]; ++k) moved = moved || !(before[c[k]] == after[c[k]]);
    }
    if (!moved) continue;
    const Mat44f& m = shot.worldFrames()[static_cast<std::size_t>(segments.segments[s].proximal)];
    const Mat44f& d = shot.worldFrames()[static_cast<std::size_t>(segments.segments[s].distal)];
    const Vec3f apex = Vec3f(m[3][0] + d[3][0], m[3][1] + d[3][1], m[3][2] + d[3][2]) * 0.5f;
    const double v0 = jld::regionVolume(before, skin.indices, mask, apex), v1 = jld::regionVolume(after, skin.indices, mask, apex);
    largest = std::max(largest, static_cast<float>(std::abs(v1 / v0 - 1.0)));
  }
  return largest;
}

// A 3 cm ball the right index's fingertip pad presses into (the fingers keyed, no solver): held by
// the index's KNUCKLES2 from 1.2 s to 1.8 s, the pose still. Placed from `handfactory landmarks`
// (INDEX_PAD3 and the tip's radial and ulnar sides give the pad's normal): its centre 13 mm out
// from INDEX_PAD3 along the normal; check --contacts: the pad 2.8 mm deep in it, the middle
// phalanx 1.8 mm.
constexpr const char* kPressedBall = R"(FPS 24
HAND RIGHT DEFAULT DETAIL 6
KEY 1 1 TENSION 1
KEY 2 2 TENSION 1
SHOULDER RIGHT FLEXION 1 2 1 35
ELBOW RIGHT FLEXION 1 2 1 45
ELBOW RIGHT TWISTING 1 2 1 -90
FINGER1 RIGHT INDEX FLEXION 1 2 1 40
FINGER1 RIGHT MIDDLE FLEXION 1 2 1 40
FINGER1 RIGHT RING FLEXION 1 2 1 40
FINGER23 RIGHT INDEX KNUCKLES2 1 2 1 30
FINGER23 RIGHT MIDDLE KNUCKLES2 1 2 1 30
FINGER23 RIGHT RING KNUCKLES2 1 2 1 30
OBJECT BALL SPHERE 0.015 AT -0.1627 1.0776 0.5305
OBJECTS BALL INDEX RIGHT KNUCKLES2 1.2 1.8
)";

std::string pressedBall(const std::string& extra = "") { return kPressedBall + extra; }

}  // namespace

TEST(ContactSkinCommand, OnByDefaultOffWhenAskedAndLocatedErrors) {
  TempDir dir;
  auto program = [&](const std::string& text, script::Diagnostics& diagnostics, script::SourceManager& sources) {
    return script::loadScript(dir.write("s.hf", text), sources, diagnostics);
  };
  {
    script::Diagnostics d;
    script::SourceManager s;
    EXPECT_TRUE(program("FPS 24\n", d, s).contactSkin);
    EXPECT_FALSE(d.hasErrors());
  }
  {
    script::Diagnostics d;
    script::SourceManager s;
    EXPECT_FALSE(program("CONTACT_SKIN OFF\n", d, s).contactSkin);
    EXPECT_FALSE(d.hasErrors()) << d.format(s);
  }
  {
    script::Diagnostics d;
    script::SourceManager s;
    EXPECT_TRUE(program("contact_skin off\nCONTACT_SKIN ON\n", d, s).contactSkin);  // the last one wins
    EXPECT_FALSE(d.hasErrors()) << d.format(s);
  }
  struct Bad {
    const char* text;
    int line, col;
    const char* fragment;
  };
  for (const Bad& bad : {Bad{"FPS 24\nCONTACT_SKIN MAYBE\n", 2, 14, "MAYBE"}, Bad{"CONTACT_SKIN\n", 1, 13, "ON or OFF"},
                         Bad{"CONTACT_SKIN OFF ON\n", 1, 18, "ON"}, Bad{"CONTACT_SKIN 1\n", 1, 14, "ON or OFF"}}) {
    script::Diagnostics d;
    script::SourceManager s;
    program(bad.text, d, s);
    ASSERT_EQ(d.errorCount(), 1) << bad.text << d.format(s);
    const script::Diagnostic& e = d.all().front();
    EXPECT_EQ(e.loc.line, bad.line) << d.format(s);
    EXPECT_EQ(e.loc.col, bad.col) << d.format(s);
    EXPECT_NE(e.message.find(bad.fragment), std::string::npos) << e.message;
    EXPECT_NE(d.format(s).find("s.hf:" + std::to_string(bad.line) + ":" + std::to_string(bad.col)), std::string::npos) << d.format(s);
  }
}

TEST(ContactSkinJob, RefusesArraysThatDoNotFit) {
  grasp::ContactSkinBinding binding;
  binding.padOf.assign(3, -1);
  std::vector<Vec3f> positions(3);
  std::vector<float> scratch(binding.scratchSize());
  EXPECT_TRUE((grasp::ContactSkinJob{&binding, {}, {}, positions, scratch}.Run()));
  std::vector<Vec3f> wrong(4);
  EXPECT_FALSE((grasp::ContactSkinJob{&binding, {}, {}, wrong, scratch}.Run()));
  std::vector<float> short_(scratch.size() - 1);
  EXPECT_FALSE((grasp::ContactSkinJob{&binding, {}, {}, positions, short_}.Run()));
  const grasp::SurfaceIndex* none[] = {nullptr};
  EXPECT_FALSE((grasp::ContactSkinJob{&binding, none, {}, positions, scratch}.Run()));
  EXPECT_FALSE((grasp::ContactSkinJob{nullptr, {}, {}, positions, scratch}.Run()));
}

// The ball pressed 2 mm into the pads: without the job the skin is that deep in it; with it, at
// most 0.1 mm, every pad within 2 % of its volume, no new self-intersection.
TEST(ContactSkin, APressedBallFlattensThePadsAndKeepsTheirVolume) {
  TempDir dir;
  std::unique_ptr<shot::LoadedShot> on = load(dir, pressedBall(), "on.hf");
  std::unique_ptr<shot::LoadedShot> off = load(dir, pressedBall("CONTACT_SKIN OFF\n"), "off.hf");
  ASSERT_TRUE(on->shot && off->shot);
  const std::vector<int> frames = heldFrames(*on->shot, "BALL");
  ASSERT_FALSE(frames.empty());
  const Measure before = measure(*off->shot, "BALL", frames), after = measure(*on->shot, "BALL", frames);
  std::printf("pressed ball over %zu held frames: skin in BALL %.3f mm without, %.3f mm with (BALL in skin %.3f / %.3f mm); %zu vertices "
              "flattened; pads within %.2f %%\n", frames.size(), 1e3 * before.deepest, 1e3 * after.deepest, 1e3 * before.objectDeepest,
              1e3 * after.objectDeepest, after.flattened, 100 * after.volumeChange);
  EXPECT_GT(before.deepest, 2.5e-3f);
  EXPECT_LE(after.deepest, 1.0e-4f);
  EXPECT_LE(after.objectDeepest, 1.0e-4f);
  EXPECT_GE(after.flattened, 10u);
  EXPECT_LE(after.volumeChange, 0.02f);
  // Every pad's volume, measured here on its own from the skin with and without the job.
  const int frame = frames[frames.size() / 2];
  const std::vector<std::vector<Vec3f>> a = skinAt(*off->shot, frame), b = skinAt(*on->shot, frame);
  EXPECT_LE(largestPadChange(*on->shot, a[0], b[0]), 0.02f);
  // No new self-intersection.
  const std::vector<std::uint32_t>& indices = on->shot->hands().front().model->skin.indices;
  const std::size_t crossingsBefore = mesh::regionSelfIntersectingPairs(a[0], indices, 0.004, {});
  const std::size_t crossingsAfter = mesh::regionSelfIntersectingPairs(b[0], indices, 0.004, {});
  EXPECT_LE(crossingsAfter, crossingsBefore);
}

// The shipped grasps: the deepest point of the skin in the held object over every held frame, as
// check --contacts measures it (grasp::surfaceInside), without the job and with it.
TEST(ContactSkin, TheShippedGraspsSinkAtMostATenthOfAMillimetre) {
  TempDir dir;
  struct Case {
    const char* script;
    const char* object;
    float before;  // metres: without the job (measured; docs/grasping.md)
  };
  for (const Case& c : {Case{"grasp_apple.hf", "APPLE", 0.074e-3f}, Case{"grasp_glass.hf", "GLASS", 0.056e-3f}}) {
    SCOPED_TRACE(c.script);
    std::unique_ptr<shot::LoadedShot> on = load(dir, shippedScript(c.script), "on.hf");
    std::unique_ptr<shot::LoadedShot> off = load(dir, shippedScript(c.script, "CONTACT_SKIN OFF"), "off.hf");
    ASSERT_TRUE(on->shot && off->shot);
    const std::vector<int> frames = heldFrames(*on->shot, c.object);
    ASSERT_GT(frames.size(), 50u);
    const Measure before = measure(*off->shot, c.object, frames), after = measure(*on->shot, c.object, frames);
    // The numbers docs/grasping.md quotes.
    std::printf("%s over %zu held frames: skin in %s %.3f mm without, %.3f mm with (%s in skin %.3f / %.3f mm); pads within %.2f %%\n", c.script,
                frames.size(), c.object, 1e3 * before.deepest, 1e3 * after.deepest, c.object, 1e3 * before.objectDeepest, 1e3 * after.objectDeepest,
                100 * after.volumeChange);
    EXPECT_NEAR(before.deepest, c.before, 5e-6f);
    EXPECT_LE(after.deepest, 1.0e-4f);
    EXPECT_LT(after.deepest, before.deepest);
    EXPECT_LE(after.volumeChange, 0.02f);
    EXPECT_GT(after.flattened, 0u);
  }
}

// An object sunk into the hand, not pressed by it (blur_throw.hf's ball lies 12.6 mm in the
// fingers): the same ball 7 mm larger about the same centre, the index's pad some 10 mm in. The pads
// deeper than a pad compresses are left as they are (kContactSkinPadCompression), so the ball is
// not hidden under skin laid over it: the skin stays as deep in it as without the job.
TEST(ContactSkin, AnObjectSunkIntoTheHandIsNotWrappedInSkin) {
  TempDir dir;
  std::string sunk = pressedBall();
  sunk.replace(sunk.find("SPHERE 0.015"), std::string("SPHERE 0.015").size(), "SPHERE 0.022");
  std::unique_ptr<shot::LoadedShot> on = load(dir, sunk, "on.hf");
  std::unique_ptr<shot::LoadedShot> off = load(dir, sunk + "CONTACT_SKIN OFF\n", "off.hf");
  ASSERT_TRUE(on->shot && off->shot);
  const std::vector<int> frames = heldFrames(*on->shot, "BALL");
  ASSERT_FALSE(frames.empty());
  const Measure before = measure(*off->shot, "BALL", frames), after = measure(*on->shot, "BALL", frames);
  EXPECT_GT(before.deepest, 8e-3f);
  EXPECT_GE(after.deepest, before.deepest - 1e-4f);
  on->shot->prepareFrame(frames[frames.size() / 2]);
  EXPECT_GT(on->shot->contactSkinReport(script::Side::Right).padsTooDeep, 0u);
}

// A hand holding nothing is left exactly as it is, beside one that holds the ball; CONTACT_SKIN OFF
// gives the skin bit for bit as a script with no held object at all (the job never runs).
TEST(ContactSkin, TouchesOnlyHandsOnHeldObjectsAndOffIsTheOldSkin) {
  TempDir dir;
  const std::string left = "HAND LEFT DEFAULT DETAIL 6\nSHOULDER LEFT FLEXION 1 2 1 35\n";
  std::unique_ptr<shot::LoadedShot> on = load(dir, pressedBall(left), "on.hf");
  std::unique_ptr<shot::LoadedShot> off = load(dir, pressedBall(left + "CONTACT_SKIN OFF\n"), "off.hf");
  std::string unheld = pressedBall(left);
  unheld.erase(unheld.find("OBJECTS BALL"), std::string("OBJECTS BALL INDEX RIGHT KNUCKLES2 1.2 1.8\n").size());
  std::unique_ptr<shot::LoadedShot> none = load(dir, unheld, "none.hf");
  ASSERT_TRUE(on->shot && off->shot && none->shot);
  const int frame = heldFrames(*on->shot, "BALL").front() + 3;
  const std::vector<std::vector<Vec3f>> a = skinAt(*on->shot, frame), b = skinAt(*off->shot, frame), c = skinAt(*none->shot, frame);
  ASSERT_EQ(a.size(), 4u);  // LEFT positions, normals, RIGHT positions, normals
  EXPECT_TRUE(sameBits({a[0], a[1]}, {b[0], b[1]}));  // the left hand: untouched
  EXPECT_FALSE(sameBits({a[2]}, {b[2]}));             // the right hand: flattened
  EXPECT_GT(on->shot->contactSkinReport(script::Side::Right).flattened, 0u);
  EXPECT_EQ(on->shot->contactSkinReport(script::Side::Left).flattened, 0u);
  EXPECT_TRUE(sameBits(b, c));                        // OFF: as with nothing held
}

TEST(ContactSkin, SameBitsForOneAndTwoThreads) {
  TempDir dir;
  std::vector<std::vector<Vec3f>> runs[2];
  for (int threads = 1; threads <= 2; ++threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    std::unique_ptr<shot::LoadedShot> loaded = load(dir, pressedBall());
    ASSERT_TRUE(loaded->shot);
    for (int frame : heldFrames(*loaded->shot, "BALL", 4)) {
      const std::vector<std::vector<Vec3f>> skin = skinAt(*loaded->shot, frame);
      runs[threads - 1].insert(runs[threads - 1].end(), skin.begin(), skin.end());
    }
  }
  EXPECT_TRUE(sameBits(runs[0], runs[1]));
}
