// Dual-quaternion skinning (jld/dqs.h, DEFORM DQS): exact under rigid motion, LBS where a vertex
// has one joint, the cross-section kept where LBS collapses it (the candy wrapper) and the volume
// of a bend, antipodal rotations blended the short way; on the default hand (both sides) and on
// the WebXR glTF hand through the shot; and the script's DEFORM DQS.
#include "core/tbb_parallel_for.h"
#include "hand/procedural_hand.h"
#include "jld/dqs.h"
#include "jld/lbs.h"
#include "mesh/mesh_analysis.h"
#include "render/renderer.h"
#include "script_test_support.h"
#include "shot/shot.h"
#include "skeleton/forward_kinematics.h"
#include "temp_dir.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

float maxDistance(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
  float worst = 0;
  for (std::size_t v = 0; v < a.size(); ++v) worst = std::max(worst, (a[v] - b[v]).length());
  return worst;
}

std::vector<Mat44f> forwardKinematics(const skeleton::Skeleton& skeleton, const anim::Pose& pose, const Mat44f& actor = Mat44f()) {
  std::vector<Mat44f> world(skeleton.size());
  std::vector<float> vertical(skeleton.size());
  skeleton::LocalToWorldJob fk{&skeleton, &pose, actor, world, vertical};
  EXPECT_TRUE(fk.Run());
  return world;
}

struct Deformed {
  std::vector<Vec3f> positions, normals;
};

Deformed runDqs(const skeleton::Skeleton& skeleton, const jld::LbsBinding& binding, std::span<const Mat44f> world, std::span<const Vec3f> rest,
                std::span<const Vec3f> restNormals, ParallelFor parallelFor = nullptr) {
  Deformed out{std::vector<Vec3f>(rest.size()), std::vector<Vec3f>(restNormals.size())};
  std::vector<jld::DualQuaternion> scratch(skeleton.size());
  EXPECT_TRUE((jld::DqsDeformJob{&skeleton, &binding, world, rest, restNormals, out.positions, out.normals, scratch, parallelFor}.Run()));
  return out;
}

Deformed runLbs(const skeleton::Skeleton& skeleton, const jld::LbsBinding& binding, std::span<const Mat44f> world, std::span<const Vec3f> rest,
                std::span<const Vec3f> restNormals) {
  Deformed out{std::vector<Vec3f>(rest.size()), std::vector<Vec3f>(restNormals.size())};
  std::vector<Mat44f> scratch(skeleton.size());
  EXPECT_TRUE((jld::LbsDeformJob{&skeleton, &binding, world, rest, restNormals, out.positions, out.normals, scratch}.Run()));
  return out;
}

// ---- A tube on two joints: the textbook cases ------------------------------------------------------

Mat44f rotationAboutAxis(const Vec3f& axis, float degrees, const Vec3f& translation = Vec3f(0)) {
  Mat44f m;
  m.setAxisAngle(axis, radians(degrees));
  m[3][0] = translation.x, m[3][1] = translation.y, m[3][2] = translation.z;
  return m;
}

// The root, joint A at the origin and joint B at y = 0 .. length along +y; a closed tube of radius
// `radius` from y = -length to +length, its vertices weighted from A (y < -blend) to B (y > blend)
// by a smooth ramp in between.
struct Tube {
  static constexpr float radius = 0.01f, length = 0.05f, blend = 0.012f;
  skeleton::Skeleton skeleton;
  mesh::TriangleMesh mesh;
  jld::LbsBinding binding;

  Tube() {
    skeleton.joints.resize(3);
    skeleton.joints[0].name = "ACTOR";
    skeleton.joints[1].name = "A";
    skeleton.joints[1].parent = 0;
    skeleton.joints[1].restPosition = Vec3f(0, -length, 0);
    skeleton.joints[1].restFrame.setTranslation(Vec3f(0, -length, 0));
    skeleton.joints[2].name = "B";
    skeleton.joints[2].parent = 1;
    // B's frame is turned (its own axes are not the actor's): the motions must not depend on it.
    skeleton.joints[2].restFrame = rotationAboutAxis(Vec3f(0, 1, 0), 30.0f);
    constexpr int kAround = 48, kAlong = 80;
    for (int i = 0; i <= kAlong; ++i) {
      const float y = -length + 2 * length * static_cast<float>(i) / kAlong;
      for (int k = 0; k < kAround; ++k) {
        const float a = 2 * kPi * static_cast<float>(k) / kAround;
        mesh.positions.emplace_back(radius * std::cos(a), y, radius * std::sin(a));
        mesh.normals.emplace_back(std::cos(a), 0, std::sin(a));
      }
    }
    auto ring = [](int i, int k) { return static_cast<std::uint32_t>(i * kAround + (k % kAround)); };
    for (int i = 0; i < kAlong; ++i)
      for (int k = 0; k < kAround; ++k)
        mesh.indices.insert(mesh.indices.end(), {ring(i, k), ring(i + 1, k), ring(i, k + 1), ring(i, k + 1), ring(i + 1, k), ring(i + 1, k + 1)});
    // The caps: a centre vertex each, fanned (outward: -y below, +y above).
    for (int end = 0; end < 2; ++end) {
      const std::uint32_t centre = static_cast<std::uint32_t>(mesh.positions.size());
      mesh.positions.emplace_back(0, end ? length : -length, 0);
      mesh.normals.emplace_back(0, end ? 1.0f : -1.0f, 0);
      const int i = end ? kAlong : 0;
      for (int k = 0; k < kAround; ++k) {
        if (end) mesh.indices.insert(mesh.indices.end(), {centre, ring(i, k + 1), ring(i, k)});
        else mesh.indices.insert(mesh.indices.end(), {centre, ring(i, k), ring(i, k + 1)});
      }
    }
    binding.joints.resize(mesh.positions.size());
    binding.weights.resize(mesh.positions.size());
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
      const float t = std::clamp((mesh.positions[v].y + blend) / (2 * blend), 0.0f, 1.0f);
      const float b = t * t * (3 - 2 * t);
      binding.joints[v] = {1, 2, 0, 0};
      binding.weights[v] = {1 - b, b, 0, 0};
    }
  }
  // World frames with B's motion (about the joint, at the origin) `motion` and A at rest.
  std::vector<Mat44f> posed(const Mat44f& motion) const {
    return {Mat44f(), skeleton.joints[1].restFrame, skeleton.joints[2].restFrame * motion};
  }
};

}  // namespace

TEST(DualQuaternion, OfARigidFrameRoundTripsAndRejectsScaleAndMirror) {
  for (const auto& [axis, angle] : {std::pair{Vec3f(0, 1, 0), 0.0f}, {Vec3f(1, 0, 0), 90.0f}, {Vec3f(0, 0, 1), 180.0f}, {Vec3f(1, 1, 0).normalized(), 179.9f},
                                    {Vec3f(0.2f, -0.5f, 0.8f).normalized(), -135.0f}}) {
    const Mat44f m = rotationAboutAxis(axis, angle, Vec3f(0.3f, -0.2f, 0.1f));
    ASSERT_TRUE(jld::isRigidFrame(m));
    const jld::DualQuaternion q = jld::dualQuaternionOf(m);
    EXPECT_NEAR(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z, 1.0f, 1e-6f);
    EXPECT_GE(q.w, 0.0f);
    // Applied through the job, on a one-joint skeleton: the matrix's motion.
    skeleton::Skeleton one;
    one.joints.resize(1);
    const jld::LbsBinding binding{{{0, 0, 0, 0}}, {{1, 0, 0, 0}}};
    const std::vector<Vec3f> p{Vec3f(0.01f, 0.02f, -0.03f)}, n{Vec3f(0.6f, 0, 0.8f)};
    const std::vector<Mat44f> world{m};
    const Deformed out = runDqs(one, binding, world, p, n);
    EXPECT_LT((out.positions[0] - transformPoint(m, p[0])).length(), 1e-6f) << angle;
    EXPECT_LT((out.normals[0] - transformDirection(m, n[0])).length(), 1e-6f) << angle;
  }
  Mat44f scaled = rotationAboutAxis(Vec3f(0, 1, 0), 20);
  scaled.scale(Vec3f(1.1f));
  Mat44f mirrored;
  mirrored[0][0] = -1;
  EXPECT_FALSE(jld::isRigidFrame(scaled));
  EXPECT_FALSE(jld::isRigidFrame(mirrored));
  Mat44f nan;
  nan[3][1] = std::nanf("");
  EXPECT_FALSE(jld::isRigidFrame(nan));
}

// The candy wrapper: B twisted 180 degrees about the tube's axis. Halfway between the joints LBS
// averages the two rotations into a matrix that flattens the section onto the axis; DQS turns it
// 90 degrees and keeps its radius.
TEST(Dqs, TwistOf180DegreesKeepsTheCrossSectionWhereLbsCollapsesIt) {
  const Tube tube;
  const std::vector<Mat44f> world = tube.posed(rotationAboutAxis(Vec3f(0, 1, 0), 180.0f));
  const Deformed dqs = runDqs(tube.skeleton, tube.binding, world, tube.mesh.positions, tube.mesh.normals);
  const Deformed lbs = runLbs(tube.skeleton, tube.binding, world, tube.mesh.positions, tube.mesh.normals);
  float dqsSmallest = 1, lbsSmallest = 1, dqsLargest = 0;
  for (std::size_t v = 0; v + 2 < tube.mesh.positions.size(); ++v) {  // the caps' centres excepted
    const float dqsRadius = std::hypot(dqs.positions[v].x, dqs.positions[v].z), lbsRadius = std::hypot(lbs.positions[v].x, lbs.positions[v].z);
    dqsSmallest = std::min(dqsSmallest, dqsRadius);
    dqsLargest = std::max(dqsLargest, dqsRadius);
    lbsSmallest = std::min(lbsSmallest, lbsRadius);
    EXPECT_NEAR(dqs.positions[v].y, tube.mesh.positions[v].y, 1e-6f);  // a twist moves nothing along the axis
  }
  EXPECT_NEAR(dqsSmallest, Tube::radius, 1e-6f);
  EXPECT_NEAR(dqsLargest, Tube::radius, 1e-6f);
  EXPECT_LT(lbsSmallest, 0.05f * Tube::radius);
  // The section's normals point outward still (LBS's blended linear part is singular there).
  for (std::size_t v = 0; v + 2 < tube.mesh.positions.size(); ++v) {
    const Vec3f outward = Vec3f(dqs.positions[v].x, 0, dqs.positions[v].z).normalized();
    EXPECT_GT(dqs.normals[v] ^ outward, 0.9999f) << v;
  }
}

// A 90-degree bend at B (about x): the tube's enclosed volume stays nearer its rest volume under
// DQS than under LBS, which pinches the inside of the bend.
TEST(Dqs, BendOf90DegreesKeepsTheVolumeCloserToRestThanLbs) {
  const Tube tube;
  const double rest = mesh::signedVolume(tube.mesh.positions, tube.mesh.indices);
  ASSERT_NEAR(rest, kPi * Tube::radius * Tube::radius * 2 * Tube::length, 0.01 * rest);
  const std::vector<Mat44f> world = tube.posed(rotationAboutAxis(Vec3f(1, 0, 0), 90.0f));
  const Deformed dqs = runDqs(tube.skeleton, tube.binding, world, tube.mesh.positions, {});
  const Deformed lbs = runLbs(tube.skeleton, tube.binding, world, tube.mesh.positions, {});
  const double dqsChange = std::abs(mesh::signedVolume(dqs.positions, tube.mesh.indices) / rest - 1.0);
  const double lbsChange = std::abs(mesh::signedVolume(lbs.positions, tube.mesh.indices) / rest - 1.0);
  EXPECT_LT(dqsChange, 0.5 * lbsChange) << "DQS " << dqsChange << ", LBS " << lbsChange;
  EXPECT_GT(lbsChange, 0.02);
}

// Two joints turned +170 and -170 degrees about the same axis: their unit quaternions (each with
// w >= 0) lie in opposite hemispheres although the rotations are 20 degrees apart. A vertex half on
// each must turn 180 degrees (the short way), not stay put (the plain sum, which cancels).
TEST(Dqs, AntipodalQuaternionsBlendTheShortWay) {
  skeleton::Skeleton two;
  two.joints.resize(3);
  const Vec3f y(0, 1, 0);
  const std::vector<Mat44f> world{Mat44f(), rotationAboutAxis(y, 170.0f), rotationAboutAxis(y, -170.0f)};
  const jld::DualQuaternion a = jld::dualQuaternionOf(world[1]), b = jld::dualQuaternionOf(world[2]);
  ASSERT_LT(a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z, 0.0f);
  const jld::LbsBinding binding{{{1, 2, 0, 0}, {2, 1, 0, 0}}, {{0.5f, 0.5f, 0, 0}, {0.5f, 0.5f, 0, 0}}};
  const std::vector<Vec3f> p{Vec3f(0.01f, 0.002f, 0), Vec3f(0, -0.003f, 0.02f)};
  const Deformed out = runDqs(two, binding, world, p, p);
  const Mat44f halfTurn = rotationAboutAxis(y, 180.0f);
  for (std::size_t v = 0; v < p.size(); ++v) EXPECT_LT((out.positions[v] - transformPoint(halfTurn, p[v])).length(), 1e-6f) << v;
}

// ---- The default hand -------------------------------------------------------------------------------

namespace {

struct DefaultHand {
  script::Program program;
  skeleton::Skeleton skeleton;
  hand::HandModel model;
  explicit DefaultHand(Side side) : skeleton(skeleton::buildDefaultSkeleton(program)) {
    hand::HandModelOptions options;
    options.cellSize = 0.006f;  // coarse: quick, and the properties do not depend on it
    model = hand::buildDefaultHand(skeleton, side, options);
  }
  const std::vector<Vec3f>& rest() const { return model.skin.positions; }
  const std::vector<Vec3f>& restNormals() const { return model.skin.normals; }
};

const DefaultHand& defaultHand(Side side) {
  static const DefaultHand right(Side::Right), left(Side::Left);
  return side == Side::Right ? right : left;
}

anim::Pose grip(Side side, anim::Pose pose = {}) {
  for (int f = 0; f < 5; ++f) {
    const Finger finger = static_cast<Finger>(f);
    pose[{side, JointKind::Knuckle1, finger}].flexion = radians(70.0f);
    pose[{side, JointKind::Knuckle2, finger}].flexion = radians(95.0f);
    pose[{side, JointKind::Knuckle3, finger}].flexion = radians(50.0f);
  }
  pose[{side, JointKind::Wrist, Finger::Index}].flexion = radians(40.0f);
  pose[{side, JointKind::Elbow, Finger::Index}].flexion = radians(80.0f);
  pose[{side, JointKind::Elbow, Finger::Index}].twisting = radians(60.0f);
  return pose;
}

}  // namespace

// A rigid motion of the whole actor (every joint the same motion) moves the skin rigidly: DQS's
// blend of equal motions is that motion.
TEST(Dqs, RigidMotionOfTheWholeActorIsReproduced) {
  const DefaultHand& h = defaultHand(Side::Right);
  const jld::LbsBinding binding = jld::bindLbsByDistance(h.skeleton, Side::Right, h.rest(), 4);
  const Mat44f actor = rotationAboutAxis(Vec3f(0.3f, 1.0f, -0.2f).normalized(), 73.0f, Vec3f(0.2f, -0.1f, 0.3f));
  const std::vector<Mat44f> world = forwardKinematics(h.skeleton, anim::Pose{}, actor);
  const Deformed out = runDqs(h.skeleton, binding, world, h.rest(), h.restNormals());
  float worst = 0, worstNormal = 0;
  for (std::size_t v = 0; v < h.rest().size(); ++v) {
    worst = std::max(worst, (out.positions[v] - transformPoint(actor, h.rest()[v])).length());
    worstNormal = std::max(worstNormal, (out.normals[v] - transformDirection(actor, h.restNormals()[v])).length());
  }
  EXPECT_LT(worst, 1e-6f);
  EXPECT_LT(worstNormal, 1e-6f);
  // At rest, the identity.
  const Deformed atRest = runDqs(h.skeleton, binding, forwardKinematics(h.skeleton, anim::Pose{}), h.rest(), h.restNormals());
  EXPECT_LT(maxDistance(atRest.positions, h.rest()), 1e-6f);
}

// With one influence per vertex (weight 1) DQS applies that joint's motion, as LBS does.
TEST(Dqs, OneJointOfWeightOneEqualsLbs) {
  const DefaultHand& h = defaultHand(Side::Right);
  const jld::LbsBinding binding = jld::bindLbsByDistance(h.skeleton, Side::Right, h.rest(), 1);
  const std::vector<Mat44f> world = forwardKinematics(h.skeleton, grip(Side::Right));
  const Deformed dqs = runDqs(h.skeleton, binding, world, h.rest(), h.restNormals());
  const Deformed lbs = runLbs(h.skeleton, binding, world, h.rest(), h.restNormals());
  EXPECT_GT(maxDistance(lbs.positions, h.rest()), 0.05f);  // the pose moves the skin
  EXPECT_LT(maxDistance(dqs.positions, lbs.positions), 2e-6f);
  EXPECT_LT(maxDistance(dqs.normals, lbs.normals), 2e-6f);
}

// The LEFT side's frames are rotations too (its flexion axis mirrored as an axial vector): the
// same pose deforms the LEFT hand into the mirror image of the RIGHT one.
TEST(Dqs, LeftHandIsTheMirrorImageOfTheRight) {
  const DefaultHand& right = defaultHand(Side::Right);
  const DefaultHand& left = defaultHand(Side::Left);
  ASSERT_EQ(left.rest().size(), right.rest().size());
  const jld::LbsBinding rightBinding = jld::bindLbsByDistance(right.skeleton, Side::Right, right.rest(), 4);
  const jld::LbsBinding leftBinding = jld::bindLbsByDistance(left.skeleton, Side::Left, left.rest(), 4);
  const anim::Pose pose = grip(Side::Left, grip(Side::Right));
  const std::vector<Mat44f> world = forwardKinematics(right.skeleton, pose);
  for (std::size_t j = 0; j < world.size(); ++j) ASSERT_TRUE(jld::isRigidFrame(world[j]) && jld::isRigidFrame(right.skeleton.joints[j].restFrame)) << j;
  const Deformed r = runDqs(right.skeleton, rightBinding, world, right.rest(), right.restNormals());
  const Deformed l = runDqs(left.skeleton, leftBinding, world, left.rest(), left.restNormals());
  EXPECT_GT(maxDistance(l.positions, left.rest()), 0.05f);
  float worst = 0, worstNormal = 0;
  for (std::size_t v = 0; v < r.positions.size(); ++v) {
    worst = std::max(worst, (l.positions[v] - Vec3f(-r.positions[v].x, r.positions[v].y, r.positions[v].z)).length());
    worstNormal = std::max(worstNormal, (l.normals[v] - Vec3f(-r.normals[v].x, r.normals[v].y, r.normals[v].z)).length());
  }
  EXPECT_LT(worst, 1e-5f);
  EXPECT_LT(worstNormal, 1e-4f);
}

TEST(Dqs, ResultDoesNotDependOnTheThreadCount) {
  const DefaultHand& h = defaultHand(Side::Right);
  const jld::LbsBinding binding = jld::bindLbsByDistance(h.skeleton, Side::Right, h.rest(), 4);
  const std::vector<Mat44f> world = forwardKinematics(h.skeleton, grip(Side::Right));
  const Deformed serial = runDqs(h.skeleton, binding, world, h.rest(), h.restNormals());
  for (int threads : {1, 2, 3}) {
    tbb::task_arena arena(threads);
    Deformed parallel;
    arena.execute([&] { parallel = runDqs(h.skeleton, binding, world, h.rest(), h.restNormals(), tbbParallelFor); });
    EXPECT_EQ(parallel.positions, serial.positions) << threads;
    EXPECT_EQ(parallel.normals, serial.normals) << threads;
  }
}

TEST(Dqs, ValidateRefusesBadInputs) {
  const DefaultHand& h = defaultHand(Side::Right);
  const jld::LbsBinding binding = jld::bindLbsByDistance(h.skeleton, Side::Right, h.rest(), 2);
  const std::vector<Mat44f> world = forwardKinematics(h.skeleton, anim::Pose{});
  std::vector<Vec3f> positions(h.rest().size(), Vec3f(7)), normals(h.rest().size()), tooFew(3);
  std::vector<jld::DualQuaternion> scratch(h.skeleton.size()), shortScratch(2);
  using Job = jld::DqsDeformJob;
  EXPECT_TRUE((Job{&h.skeleton, &binding, world, h.rest(), h.restNormals(), positions, normals, scratch}.Validate()));
  EXPECT_TRUE((Job{&h.skeleton, &binding, world, h.rest(), {}, positions, {}, scratch}.Validate()));  // without normals
  EXPECT_FALSE((Job{nullptr, &binding, world, h.rest(), h.restNormals(), positions, normals, scratch}.Run()));
  EXPECT_FALSE((Job{&h.skeleton, nullptr, world, h.rest(), h.restNormals(), positions, normals, scratch}.Run()));
  EXPECT_FALSE((Job{&h.skeleton, &binding, std::span<const Mat44f>(world).first(4), h.rest(), h.restNormals(), positions, normals, scratch}.Run()));
  EXPECT_FALSE((Job{&h.skeleton, &binding, world, h.rest(), h.restNormals(), tooFew, normals, scratch}.Run()));
  EXPECT_FALSE((Job{&h.skeleton, &binding, world, h.rest(), h.restNormals(), positions, tooFew, scratch}.Run()));
  EXPECT_FALSE((Job{&h.skeleton, &binding, world, h.rest(), h.restNormals(), positions, {}, scratch}.Run()));
  EXPECT_FALSE((Job{&h.skeleton, &binding, world, h.rest(), h.restNormals(), positions, normals, shortScratch}.Run()));
  EXPECT_FALSE((Job{&h.skeleton, &binding, world, std::span<const Vec3f>(h.rest()).first(10), {}, tooFew, {}, scratch}.Run()));
  // An influence naming a joint the skeleton lacks.
  jld::LbsBinding outOfRange = binding;
  outOfRange.joints[5][1] = static_cast<std::uint16_t>(h.skeleton.size());
  EXPECT_FALSE((Job{&h.skeleton, &outOfRange, world, h.rest(), h.restNormals(), positions, normals, scratch}.Run()));
  // A frame with a scale, a mirrored one: no dual quaternion.
  std::vector<Mat44f> scaled = world, mirrored = world;
  scaled[7].scale(Vec3f(1.05f));
  mirrored[7][0][0] = -mirrored[7][0][0], mirrored[7][0][1] = -mirrored[7][0][1], mirrored[7][0][2] = -mirrored[7][0][2];
  EXPECT_FALSE((Job{&h.skeleton, &binding, scaled, h.rest(), h.restNormals(), positions, normals, scratch}.Run()));
  EXPECT_FALSE((Job{&h.skeleton, &binding, mirrored, h.rest(), h.restNormals(), positions, normals, scratch}.Run()));
  EXPECT_EQ(positions[0], Vec3f(7));  // nothing written by a refused job
}

// ---- Through the shot and the script ----------------------------------------------------------------

// The WebXR hand under DEFORM DQS: its own weights, posed and rendered; the fingers close as under
// LBS (the same weights), not identically (where weights blend, DQS keeps the volume).
TEST(Dqs, TheWebXrGltfHandRendersWithDeformDqs) {
  test::TempDir dir;
  const std::string glb = std::string(HF_SOURCE_DIR) + "/scenes/webxr-generic-hand/right.glb";
  auto script = [&](const std::string& mode) {
    return "HAND RIGHT " + glb + "\nDEFORM " + mode +
           "\nSHOULDER RIGHT FLEXION 1 1 1 40\nELBOW RIGHT FLEXION 1 1 1 120\nFINGER1 RIGHT INDEX FLEXION 1 1 1 60\n"
           "FINGER23 RIGHT INDEX KNUCKLES2 1 1 1 90\nCAMERA EYE 0.02 1.66 0.66\nCAMERA LOOKAT -0.18 1.62 0.30\nCAMERA FOV 34\n";
  };
  std::vector<Vec3f> skins[2];
  for (int m = 0; m < 2; ++m) {
    const std::unique_ptr<shot::LoadedShot> loaded = shot::loadShot(dir.write("hand.hf", script(m ? "LBS" : "DQS")).string());
    ASSERT_FALSE(loaded->diagnostics.hasErrors());
    ASSERT_TRUE(loaded->shot);
    EXPECT_EQ(loaded->shot->program().deform, m ? script::DeformMode::Lbs : script::DeformMode::Dqs);
    loaded->shot->prepareFrame(1);
    const auto hands = loaded->shot->hands();
    ASSERT_EQ(hands.size(), 1u);
    skins[m].assign(hands[0].positions.begin(), hands[0].positions.end());
    EXPECT_GT(maxDistance(skins[m], hands[0].model->skin.positions), 0.05f);
    if (m) continue;
    render::RenderSettings settings;
    settings.width = 64, settings.height = 36, settings.samples = 1;
    const render::Frame frame = render::renderFrame(loaded->shot->scene(), loaded->shot->cameraAt(1), loaded->shot->lighting(), settings);
    const int alpha = frame.channelIndex("A");
    ASSERT_GE(alpha, 0);
    int covered = 0;
    for (std::size_t p = 0; p < frame.pixels.size(); p += frame.channelCount()) covered += frame.pixels[p + static_cast<std::size_t>(alpha)] > 0.5f;
    EXPECT_GT(covered, 64 * 36 / 50);  // the hand is in the picture
  }
  const float apart = maxDistance(skins[0], skins[1]);
  EXPECT_GT(apart, 1e-5f);
  EXPECT_LT(apart, 0.01f);
}

TEST(Dqs, DeformDqsParsesAndABadModeNamesIt) {
  auto parsed = script::testing::parse("DEFORM DQS\n");
  EXPECT_EQ(parsed->diagnostics.errorCount(), 0) << parsed->messages();
  EXPECT_EQ(parsed->program.deform, script::DeformMode::Dqs);
  EXPECT_EQ(script::testing::parse("deform dqs\n")->program.deform, script::DeformMode::Dqs);
  script::testing::expectError("DEFORM DQ\n", 1, 8, "expected deformation (JLD, LBS, DQS or RIGID)");
  script::testing::expectError("DEFORM DQS LBS\n", 1, 12, "");
}
