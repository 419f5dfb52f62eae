// JLD deformation (jld/jld.h) on the default hand: the properties DESIGN.md section 5 asks for,
// and the measured comparison with linear blend skinning (jld/lbs.h) that docs/jld.md reports.
#include "core/tbb_parallel_for.h"
#include "jld/jld.h"
#include "jld/jld_formulas.h"
#include "jld/lbs.h"
#include "jld/metrics.h"
#include "jld/rigid.h"
#include "mesh/mesh_analysis.h"
#include "hand/procedural_hand.h"
#include "script_test_support.h"
#include "skeleton/forward_kinematics.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <memory>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

// A resolved script's Program: the JOINT defaults of the language (rounding and muscles on the
// fingers), plus whatever settings the text adds.
script::Program programOf(const std::string& text) {
  auto parsed = script::testing::parse(text);
  EXPECT_EQ(parsed->diagnostics.errorCount(), 0) << parsed->messages();
  return parsed->program;
}

struct Frames {
  std::vector<Mat44f> world;
  std::vector<float> vertical;
};

Frames forwardKinematics(const skeleton::Skeleton& skeleton, const anim::Pose& pose, const Mat44f& actor = Mat44f()) {
  Frames f{std::vector<Mat44f>(skeleton.size()), std::vector<float>(skeleton.size())};
  skeleton::LocalToWorldJob fk;
  fk.skeleton = &skeleton;
  fk.pose = &pose;
  fk.actor = actor;
  fk.worldFrames = f.world;
  fk.verticalFlexion = f.vertical;
  EXPECT_TRUE(fk.Run());
  return f;
}

// One side's default hand bound with JLD, plus the jobs to pose it.
struct BoundHand {
  script::Program program;
  skeleton::Skeleton skeleton;
  Side side;
  hand::HandModel model;
  Frames initial;
  jld::JldBinding binding;

  BoundHand(Side s, const std::string& settings = "") : program(programOf(settings)), skeleton(skeleton::buildDefaultSkeleton(program)), side(s) {
    hand::HandModelOptions options;
    options.cellSize = 0.003f;
    model = hand::buildDefaultHand(skeleton, side, options);
    initial = forwardKinematics(skeleton, anim::Pose{});
    binding = jld::bindJld(skeleton, side, jld::jointParameters(skeleton, program), initial.world, initial.vertical, model.skin.positions);
  }
  const std::vector<Vec3f>& rest() const { return model.skin.positions; }

  jld::JldPose poseOf(const anim::Pose& pose, const Mat44f& actor = Mat44f()) const {
    Frames f = forwardKinematics(skeleton, pose, actor);
    jld::JldPose out = jld::allocatePose(binding, true);
    jld::JldPoseJob job{&skeleton, &binding, &pose, f.world, f.vertical, &out};
    EXPECT_TRUE(job.Run());
    return out;
  }
  std::vector<Vec3f> deform(const anim::Pose& pose, const Mat44f& actor = Mat44f()) const {
    const jld::JldPose p = poseOf(pose, actor);
    std::vector<Vec3f> out(rest().size());
    std::vector<float> scratch(jld::JldDeformJob::scratchSize(binding));
    EXPECT_TRUE((jld::JldDeformJob{&binding, &p, rest(), out, scratch}.Run()));
    return out;
  }
  int joint(JointKind kind, Finger finger = Finger::Index) const { return skeleton.jointOf({side, kind, finger}); }
  Vec3f landmark(const char* name) const { return rest()[static_cast<std::size_t>(hand::findLandmark(model, name))]; }
};

const BoundHand& rightHand() {
  static const BoundHand hand(Side::Right);
  return hand;
}

Vec3f position(const Mat44f& m) { return Vec3f(m[3][0], m[3][1], m[3][2]); }

float maxDistance(const std::vector<Vec3f>& a, const std::vector<Vec3f>& b) {
  float worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (a[i] - b[i]).length());
  return worst;
}

// A fist: every finger's three joints, the thumb less.
anim::Pose fist(Side side, float k1, float k2, float k3) {
  anim::Pose pose;
  for (int f = 0; f < 5; ++f) {
    const Finger finger = static_cast<Finger>(f);
    const float scale = finger == Finger::Thumb ? 0.5f : 1.0f;
    pose[{side, JointKind::Knuckle1, finger}].flexion = radians(k1 * scale);
    pose[{side, JointKind::Knuckle2, finger}].flexion = radians(k2 * scale);
    pose[{side, JointKind::Knuckle3, finger}].flexion = radians(k3 * scale);
  }
  return pose;
}

}  // namespace

TEST(JldDeform, RestPoseGivesBackEveryVertex) {
  for (Side side : {Side::Right, Side::Left}) {
    const BoundHand hand(side);
    ASSERT_EQ(hand.binding.vertexCount(), hand.rest().size());
    EXPECT_LT(maxDistance(hand.deform(anim::Pose{}), hand.rest()), 1e-6f);
  }
}

TEST(JldDeform, EveryVertexIsBoundWithWeightsSummingToOne) {
  const BoundHand& hand = rightHand();
  std::size_t palmVertices = 0;
  for (std::size_t v = 0; v < hand.binding.vertexCount(); ++v) {
    const std::uint32_t begin = hand.binding.offsets[v], end = hand.binding.offsets[v + 1];
    ASSERT_LT(begin, end) << "vertex " << v << " unbound";
    float sum = 0;
    for (std::uint32_t i = begin; i < end; ++i) {
      const jld::Influence& influence = hand.binding.influences[i];
      // The first is the proximal assignment; where the in-between shares already sum to 1 (a
      // finger's base beside the palm) its own weight is 0.
      if (i == begin) EXPECT_GE(influence.weight, 0.0f);
      else EXPECT_GT(influence.weight, 0.0f);
      EXPECT_GE(influence.ratio, 0.0f);
      EXPECT_LE(influence.ratio, 1.0f);
      EXPECT_TRUE(influence.area >= 1 && influence.area <= 3);
      sum += influence.weight;
    }
    EXPECT_NEAR(sum, 1.0f, 1e-5f);
    if (end - begin > 1) ++palmVertices;
  }
  // The two-segment covering is in use: a good part of the palm has in-between areas.
  EXPECT_GT(palmVertices, hand.rest().size() / 20);
}

TEST(JldDeform, InitialPoseOtherThanRestIsTheIdentityToo) {
  // The hand "digitised" with the index bent (the rest mesh carried there by the rigid covering),
  // bound in that initial pose, then deformed to the same pose: every vertex back in place.
  const BoundHand& hand = rightHand();
  anim::Pose bent;
  bent[{Side::Right, JointKind::Knuckle2, Finger::Index}].flexion = radians(40.0f);
  bent[{Side::Right, JointKind::Wrist, Finger::Index}].flexion = radians(15.0f);
  const Frames frames = forwardKinematics(hand.skeleton, bent);
  const jld::RigidBinding rigid = jld::bindRigid(hand.skeleton, Side::Right, hand.rest());
  std::vector<Vec3f> digitised(hand.rest().size());
  std::vector<Mat44f> motions(hand.skeleton.size());
  ASSERT_TRUE((jld::RigidDeformJob{&hand.skeleton, &rigid, frames.world, hand.rest(), {}, digitised, {}, motions}.Run()));
  const jld::JldBinding binding = jld::bindJld(hand.skeleton, Side::Right, jld::jointParameters(hand.skeleton, hand.program),
                                               frames.world, frames.vertical, digitised);
  jld::JldPose pose = jld::allocatePose(binding, true);
  ASSERT_TRUE((jld::JldPoseJob{&hand.skeleton, &binding, &bent, frames.world, frames.vertical, &pose}.Run()));
  std::vector<Vec3f> out(digitised.size());
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(binding));
  ASSERT_TRUE((jld::JldDeformJob{&binding, &pose, digitised, out, scratch}.Run()));
  EXPECT_LT(maxDistance(out, digitised), 1e-6f);
  // The flexion ratio counts from the initial flexion: 0 there.
  EXPECT_EQ(pose.joints[static_cast<std::size_t>(hand.joint(JointKind::Knuckle2))].flexionRatio, 0.0f);
}

TEST(JldDeform, RigidMotionOfTheWholeActorMovesTheMeshRigidly) {
  const BoundHand& hand = rightHand();
  Mat44f actor;
  actor.setEulerAngles(Vec3f(0.3f, -1.1f, 0.7f));
  actor[3][0] = 0.4f;
  actor[3][1] = -0.2f;
  actor[3][2] = 1.5f;
  for (const anim::Pose& pose : {anim::Pose{}, fist(Side::Right, 80, 100, 60)}) {
    const std::vector<Vec3f> plain = hand.deform(pose);
    const std::vector<Vec3f> moved = hand.deform(pose, actor);
    float worst = 0;
    for (std::size_t v = 0; v < plain.size(); ++v) worst = std::max(worst, (transformPoint(actor, plain[v]) - moved[v]).length());
    EXPECT_LT(worst, 2e-5f);
  }
}

TEST(JldDeform, NoNaNAnywhereInRange) {
  const BoundHand& hand = rightHand();
  auto finite = [](const std::vector<Vec3f>& positions) {
    for (const Vec3f& p : positions)
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
    return true;
  };
  // Every joint of the side alone at the ends of its ranges (flexion at its maximum and past it,
  // pivot at +-90, twisting and abduction at +-limit), then everything at once.
  anim::Pose all;
  for (int i = 0; i < script::kJointCount; ++i) {
    const script::JointRef ref = script::jointAt(i);
    if (ref.side != Side::Right) continue;
    const script::JointSettings& s = hand.program.joint(ref);
    for (float sign : {1.0f, -1.0f}) {
      anim::Pose pose;
      pose.joints[static_cast<std::size_t>(i)].flexion = sign > 0 ? radians(static_cast<float>(s.limits[0])) : radians(-30.0f);
      pose.joints[static_cast<std::size_t>(i)].pivot = radians(90.0f * sign);
      pose.joints[static_cast<std::size_t>(i)].twisting = radians(static_cast<float>(s.limits[2]) * sign);
      pose.joints[static_cast<std::size_t>(i)].abduction = radians(static_cast<float>(s.limits[3]) * sign);
      EXPECT_TRUE(finite(hand.deform(pose))) << s.name << " sign " << sign;
      pose.joints[static_cast<std::size_t>(i)] = {radians(180.0f), 0, 0, 0};  // folded back completely
      EXPECT_TRUE(finite(hand.deform(pose))) << s.name << " at 180";
      pose.joints[static_cast<std::size_t>(i)] = {radians(180.0f), radians(90.0f * sign), 0, 0};  // folded sideways
      EXPECT_TRUE(finite(hand.deform(pose))) << s.name << " at 180, pivot " << 90 * sign;
    }
    all.joints[static_cast<std::size_t>(i)] = {radians(static_cast<float>(s.limits[0])), radians(90.0f), radians(static_cast<float>(s.limits[2])),
                                               radians(static_cast<float>(s.limits[3]))};
  }
  EXPECT_TRUE(finite(hand.deform(all)));
  // Points with zero-length offsets and virtual segments: the joint centres themselves (the wrist,
  // where every palm segment starts), bound as vertices.
  const jld::JldPose initial = hand.poseOf(anim::Pose{});
  const jld::JldPose posed = hand.poseOf(all);
  for (std::size_t j = 1; j < hand.skeleton.size(); ++j) {
    std::vector<jld::Influence> influences;
    jld::bindPoint(hand.binding, initial, hand.skeleton.joints[j].restPosition, -1, influences);
    const Vec3f p = jld::deformPoint(hand.binding, posed, influences, hand.skeleton.joints[j].restPosition);
    EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) << hand.skeleton.joints[j].name;
  }
}

// The paper's PIVOT only turns the axis of the next flexion: with no flexion, the deformed skin
// is the rest skin, whatever the pivot, through the whole path (forward kinematics, the JLD pose,
// every vertex).
TEST(JldDeform, PivotWithoutFlexionMovesNoVertex) {
  const BoundHand left(Side::Left);
  for (const BoundHand* hand : {&rightHand(), &left}) {
    const JointKind kinds[] = {JointKind::Shoulder, JointKind::Wrist, JointKind::Knuckle1};
    for (float pivot : {90.0f, -90.0f, 45.0f}) {
      anim::Pose all;
      for (JointKind kind : kinds)
        for (int f = 0; f < 5; ++f) {
          const script::JointRef ref{hand->side, kind, static_cast<Finger>(f)};
          all[ref].pivot = radians(pivot);
          if (kind != JointKind::Knuckle1) break;  // one shoulder, one wrist
          anim::Pose one;
          one[ref].pivot = radians(pivot);
          EXPECT_LT(maxDistance(hand->deform(one), hand->rest()), 1e-6f) << script::jointName(ref) << " pivot " << pivot;
        }
      EXPECT_LT(maxDistance(hand->deform(all), hand->rest()), 1e-6f) << "every pivot at " << pivot;
    }
  }
}

// PIVOT 90 turns the index's MCP flexion into a lateral one: no vertical component (no rounding,
// no muscle), and the fingertip turns rigidly about the axis normal to the palm by the flexion.
TEST(JldDeform, PivotNinetyBendsTheFingerSideways) {
  const BoundHand& hand = rightHand();
  const int k1 = hand.joint(JointKind::Knuckle1), tip = hand.skeleton.tipOf(Side::Right, Finger::Index);
  const Mat44f& rest = hand.skeleton.joints[static_cast<std::size_t>(k1)].restFrame;
  const Vec3f j = position(rest), x(rest[0][0], rest[0][1], rest[0][2]), z(rest[2][0], rest[2][1], rest[2][2]);
  // The skin vertex nearest the fingertip.
  const Vec3f tipAt = hand.skeleton.joints[static_cast<std::size_t>(tip)].restPosition;
  std::size_t nearest = 0;
  for (std::size_t i = 0; i < hand.rest().size(); ++i)
    if ((hand.rest()[i] - tipAt).length() < (hand.rest()[nearest] - tipAt).length()) nearest = i;
  ASSERT_LT((hand.rest()[nearest] - tipAt).length(), 0.01f);
  for (float degreesOfFlexion : {20.0f, 40.0f}) {
    const float flexion = radians(degreesOfFlexion);
    anim::Pose pose;
    pose[{Side::Right, JointKind::Knuckle1, Finger::Index}] = {flexion, radians(90.0f), 0, 0};
    EXPECT_EQ(hand.poseOf(pose).joints[static_cast<std::size_t>(k1)].flexionRatio, 0.0f);
    const Vec3f moved = hand.deform(pose)[nearest];
    // Right-handed about z by f: from the rest, offset * cos f + (z x offset) * sin f.
    const Vec3f offset = hand.rest()[nearest] - j;
    const Vec3f expected = j + offset * std::cos(flexion) + (z % offset) * std::sin(flexion) + z * ((z ^ offset) * (1 - std::cos(flexion)));
    EXPECT_LT((moved - expected).length(), 2e-5f) << degreesOfFlexion;
    // Toward the little finger (-x, the right hand's ulnar side), by about f times the distance.
    EXPECT_LT((moved - hand.rest()[nearest]) ^ x, -0.9f * std::sin(flexion) * (offset - z * (z ^ offset)).length()) << degreesOfFlexion;
  }
}

TEST(JldDeform, ResultDoesNotDependOnTheThreadCount) {
  const BoundHand& hand = rightHand();
  const jld::JldPose pose = hand.poseOf(fist(Side::Right, 70, 90, 50));
  std::vector<Vec3f> one(hand.rest().size()), many(hand.rest().size());
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(hand.binding));
  tbb::task_arena(1).execute([&] { ASSERT_TRUE((jld::JldDeformJob{&hand.binding, &pose, hand.rest(), one, scratch, tbbParallelFor}.Run())); });
  tbb::task_arena(4).execute([&] { ASSERT_TRUE((jld::JldDeformJob{&hand.binding, &pose, hand.rest(), many, scratch, tbbParallelFor}.Run())); });
  EXPECT_EQ(std::memcmp(one.data(), many.data(), one.size() * sizeof(Vec3f)), 0);
  // Without a ParallelFor (every loop in one chunk on this thread), and the pose job's samples
  // computed in parallel: the same bits.
  std::vector<Vec3f> serial(hand.rest().size());
  ASSERT_TRUE((jld::JldDeformJob{&hand.binding, &pose, hand.rest(), serial, scratch}.Run()));
  EXPECT_EQ(std::memcmp(one.data(), serial.data(), one.size() * sizeof(Vec3f)), 0);
  const anim::Pose fistPose = fist(Side::Right, 70, 90, 50);
  const Frames frames = forwardKinematics(hand.skeleton, fistPose);
  jld::JldPose parallelPose = jld::allocatePose(hand.binding, true);
  tbb::task_arena(4).execute([&] {
    ASSERT_TRUE((jld::JldPoseJob{&hand.skeleton, &hand.binding, &fistPose, frames.world, frames.vertical, &parallelPose, tbbParallelFor}.Run()));
  });
  ASSERT_EQ(parallelPose.samples.size(), pose.samples.size());
  EXPECT_EQ(std::memcmp(parallelPose.samples.data(), pose.samples.data(), pose.samples.size() * sizeof(jld::JldPose::BasisSample)), 0);
}

TEST(JldDeform, SingleVertexDeformMatchesTheJob) {
  const BoundHand& hand = rightHand();
  const anim::Pose pose = fist(Side::Right, 60, 80, 40);
  const jld::JldPose p = hand.poseOf(pose);
  const std::vector<Vec3f> all = hand.deform(pose);
  for (std::uint32_t v = 0; v < all.size(); v += 997) EXPECT_EQ(jld::deformVertex(hand.binding, p, v, hand.rest()[v]), all[v]) << v;
  // Without the pose's samples (what a solver computes per trial angle) the vertex computes the
  // two it needs: the same bits.
  const Frames frames = forwardKinematics(hand.skeleton, pose);
  jld::JldPose lean = jld::allocatePose(hand.binding, false);
  jld::JldPoseJob job{&hand.skeleton, &hand.binding, &pose, frames.world, frames.vertical, &lean};
  ASSERT_TRUE(job.Run());
  EXPECT_TRUE(lean.samples.empty());
  for (std::uint32_t v = 0; v < all.size(); v += 997) EXPECT_EQ(jld::deformVertex(hand.binding, lean, v, hand.rest()[v]), all[v]) << v;
  std::vector<Vec3f> out(all.size());
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(hand.binding));
  EXPECT_FALSE((jld::JldDeformJob{&hand.binding, &lean, hand.rest(), out, scratch}.Run()));  // the job needs them
}

// Continuity: on every mesh edge whose two vertices are assigned to different segments, find the
// point of the edge where the assignment changes (bisection) and map it by both segments' rules:
// they must agree there. Checked in a sweep of poses, for every border the operators join:
// segments meeting at a joint and the in-between (palm) segments. Areas of one segment need no
// check: one rule, continuous in R by construction. (Between two fingers beyond their bases each
// follows its own segments and the web between them stretches instead: not checked.)
TEST(JldDeform, ContinuousAcrossSegmentBordersInASweepOfPoses) {
  const BoundHand& hand = rightHand();
  const jld::JldPose initial = hand.poseOf(anim::Pose{});
  const auto& segments = hand.binding.segments.segments;
  auto primary = [&](std::uint32_t v) { return static_cast<int>(hand.binding.influences[hand.binding.offsets[v]].segment); };
  auto joined = [&](int a, int b) {
    const jld::Segment& sa = segments[static_cast<std::size_t>(a)];
    const jld::Segment& sb = segments[static_cast<std::size_t>(b)];
    return sa.previous == b || sb.previous == a || sa.proximal == sb.proximal || (sa.inBetween && sb.inBetween);
  };
  auto nearestOf = [&](const Vec3f& p) {
    std::vector<jld::Influence> influences;
    jld::bindPoint(hand.binding, initial, p, -1, influences);
    return static_cast<int>(influences.front().segment);
  };
  // The border points, found once in the rest pose.
  struct Border {
    Vec3f point;
    int a, b;
  };
  std::vector<Border> borders;
  const std::vector<std::uint32_t>& indices = hand.model.skin.indices;
  for (std::size_t t = 0; t < indices.size(); ++t) {
    const std::uint32_t u = indices[t], v = indices[t % 3 == 2 ? t - 2 : t + 1];
    if (u > v || primary(u) == primary(v) || !joined(primary(u), primary(v))) continue;
    Vec3f lo = hand.rest()[u], hi = hand.rest()[v];
    for (int i = 0; i < 24; ++i) {
      const Vec3f mid = (lo + hi) * 0.5f;
      (nearestOf(mid) == primary(u) ? lo : hi) = mid;
    }
    borders.push_back({(lo + hi) * 0.5f, primary(u), primary(v)});
  }
  ASSERT_GT(borders.size(), 1000u);

  std::vector<std::pair<std::string, anim::Pose>> sweep;
  for (float a : {30.0f, 60.0f, 90.0f}) sweep.emplace_back("fist " + std::to_string(a), fist(Side::Right, a, a, a * 0.7f));
  {
    anim::Pose p;
    p[{Side::Right, JointKind::Knuckle1, Finger::Index}] = {radians(45.0f), 0, 0, radians(20.0f)};
    p[{Side::Right, JointKind::Knuckle1, Finger::Pinky}] = {radians(20.0f), 0, 0, radians(-25.0f)};
    p[{Side::Right, JointKind::Knuckle2, Finger::Middle}].flexion = radians(100.0f);
    sweep.emplace_back("abductions", p);
  }
  {
    anim::Pose p;
    p[{Side::Right, JointKind::Knuckle1, Finger::Index}] = {radians(45.0f), radians(45.0f), 0, 0};
    p[{Side::Right, JointKind::Knuckle1, Finger::Pinky}] = {radians(30.0f), radians(-90.0f), 0, 0};
    p[{Side::Right, JointKind::Knuckle2, Finger::Ring}].flexion = radians(80.0f);
    p[{Side::Right, JointKind::Wrist}] = {radians(30.0f), radians(60.0f), 0, 0};
    sweep.emplace_back("pivots", p);
  }
  {
    anim::Pose p;
    p[{Side::Right, JointKind::Wrist, Finger::Index}] = {radians(60.0f), 0, 0, radians(25.0f)};
    p[{Side::Right, JointKind::Elbow, Finger::Index}] = {radians(90.0f), 0, radians(80.0f)};
    p[{Side::Right, JointKind::Shoulder, Finger::Index}] = {radians(40.0f), 0, radians(45.0f), radians(-30.0f)};
    sweep.emplace_back("wrist, elbow and shoulder", p);
  }
  {
    anim::Pose p;
    p[{Side::Right, JointKind::Knuckle1, Finger::Thumb}] = {radians(45.0f), radians(30.0f), 0};
    p[{Side::Right, JointKind::Knuckle2, Finger::Thumb}].flexion = radians(50.0f);
    sweep.emplace_back("thumb", p);
  }
  std::vector<jld::Influence> ia, ib;
  for (const auto& [name, pose] : sweep) {
    const jld::JldPose posed = hand.poseOf(pose);
    float worst = 0;
    for (const Border& border : borders) {
      ia.clear();
      ib.clear();
      jld::bindPoint(hand.binding, initial, border.point, border.a, ia);
      jld::bindPoint(hand.binding, initial, border.point, border.b, ib);
      const float gap = (jld::deformPoint(hand.binding, posed, ia, border.point) - jld::deformPoint(hand.binding, posed, ib, border.point)).length();
      if (gap > worst && getenv("HF_DEBUG_CONTINUITY"))
        std::printf("%s: %.3f mm between %s and %s (%zu / %zu influences)\n", name.c_str(), gap * 1e3f,
                    hand.skeleton.joints[static_cast<std::size_t>(segments[static_cast<std::size_t>(border.a)].proximal)].name.c_str(),
                    hand.skeleton.joints[static_cast<std::size_t>(segments[static_cast<std::size_t>(border.b)].proximal)].name.c_str(), ia.size(), ib.size());
      worst = std::max(worst, gap);
    }
    // A tenth of a millimetre (the mean edge is about 3 mm): the same point, up to the bisection.
    EXPECT_LT(worst, 1e-4f) << name << ": a gap of " << worst * 1e3f << " mm";
  }
}

TEST(JldDeform, RoundingAndMuscleGrowWithFlexionAndVanishWithoutTheirParameters) {
  const BoundHand& hand = rightHand();
  const BoundHand plain(Side::Right, "JOINT RIGHT INDEX KNUCKLES2 INFLATION 0 MUSCLE 0\n");
  const std::uint32_t knuckle = static_cast<std::uint32_t>(hand::findLandmark(hand.model, "INDEX_KNUCKLE2"));
  const std::uint32_t pad = static_cast<std::uint32_t>(hand::findLandmark(hand.model, "INDEX_PAD2"));
  const int k2 = hand.joint(JointKind::Knuckle2), k3 = hand.joint(JointKind::Knuckle3);
  float lastRounding = -1, lastMuscle = -1;
  for (float angle = 0; angle <= 110.0f; angle += 10.0f) {
    anim::Pose pose;
    pose[{Side::Right, JointKind::Knuckle2, Finger::Index}].flexion = radians(angle);
    const Frames frames = forwardKinematics(hand.skeleton, pose);
    const Vec3f joint = position(frames.world[static_cast<std::size_t>(k2)]);
    const Vec3f segmentMiddle = (joint + position(frames.world[static_cast<std::size_t>(k3)])) * 0.5f;
    const jld::JldPose with = hand.poseOf(pose), without = plain.poseOf(pose);
    // The knuckle top stands farther from the joint centre than without rounding, more with flexion.
    const float rounding = (jld::deformVertex(hand.binding, with, knuckle, hand.rest()[knuckle]) - joint).length() -
                           (jld::deformVertex(plain.binding, without, knuckle, plain.rest()[knuckle]) - joint).length();
    // The pad of the middle phalanx bulges away from its segment.
    const float muscle = (jld::deformVertex(hand.binding, with, pad, hand.rest()[pad]) - segmentMiddle).length() -
                         (jld::deformVertex(plain.binding, without, pad, plain.rest()[pad]) - segmentMiddle).length();
    if (angle == 0) {
      EXPECT_NEAR(rounding, 0.0f, 1e-6f);
      EXPECT_NEAR(muscle, 0.0f, 1e-6f);
    } else {
      EXPECT_GT(rounding, lastRounding) << angle;
      EXPECT_GT(muscle, lastMuscle) << angle;
    }
    lastRounding = rounding;
    lastMuscle = muscle;
  }
  EXPECT_GT(lastRounding, 0.5e-3f);  // at full flexion the knuckle has grown by more than half a millimetre
  EXPECT_GT(lastMuscle, 0.2e-3f);
  // With the parameters at 0 the operators leave the plain JLD mapping: nothing grows from 0 to 110.
  anim::Pose bent;
  bent[{Side::Right, JointKind::Knuckle2, Finger::Index}].flexion = radians(110.0f);
  const jld::JldPose p = plain.poseOf(bent);
  const Vec3f joint = position(forwardKinematics(plain.skeleton, bent).world[static_cast<std::size_t>(k2)]);
  EXPECT_NEAR((jld::deformVertex(plain.binding, p, knuckle, plain.rest()[knuckle]) - joint).length(),
              (plain.rest()[knuckle] - plain.skeleton.joints[static_cast<std::size_t>(k2)].restPosition).length(), 1.5e-3f);
}

TEST(JldFormulas, ReconstructedCurves) {
  using namespace jld::formulas;
  EXPECT_EQ(roundingAmplitude(0.0f, 1.0f) * roundingProfile(0.0f), 0.0f);
  EXPECT_EQ(roundingAmplitude(0.4f, 0.0f) * roundingProfile(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(roundingAmplitude(0.4f, 0.5f) * roundingProfile(0.0f), 0.2f);
  EXPECT_EQ(roundingAmplitude(0.4f, 1.0f) * roundingProfile(1.0f), 0.0f);
  EXPECT_GT(roundingProfile(0.2f), roundingProfile(0.6f));
  EXPECT_EQ(muscleProfile(0.0f, 0.4f, 2, 2), 0.0f);
  EXPECT_EQ(muscleProfile(1.0f, 0.4f, 2, 2), 0.0f);
  EXPECT_FLOAT_EQ(muscleProfile(0.4f, 0.4f, 2, 2), 1.0f);
  EXPECT_FLOAT_EQ(muscleProfile(0.2f, 0.4f, 2, 2), 0.25f);
  EXPECT_FLOAT_EQ(muscleProfile(0.2f, 0.4f, 3, 2), 0.125f);
  EXPECT_EQ(virtualScale(0.0f, 0.0f), 1.0f);
  EXPECT_EQ(virtualScale(0.05f, 0.05f), 1.0f);
  EXPECT_EQ(virtualScale(0.01f, 1.0f), 0.5f);
  EXPECT_EQ(virtualScale(1.0f, 0.0f), 2.0f);
  EXPECT_NEAR(virtualScale(0.038f, 0.048f), 0.8f, 1e-6f);
  EXPECT_NEAR(virtualScale(1e-5f, 2e-5f), 1.0f, 0.01f);  // near a common joint: noise, not spreading
  EXPECT_EQ(inBetweenShare(1.0f, 1.0f), 1.0f);
  EXPECT_EQ(inBetweenShare(1.0f, 3.0f), 0.0f);
  EXPECT_GT(inBetweenShare(1.0f, 1.2f), 0.0f);
  EXPECT_LT(inBetweenShare(1.0f, 1.2f), 1.0f);
}

// Twisting the forearm turns it progressively along its length (ratio R) instead of at the elbow:
// no candy wrapper, the forearm keeps its girth.
TEST(JldDeform, ElbowTwistingIsSpreadAlongTheForearm) {
  const BoundHand& hand = rightHand();
  const int elbow = hand.joint(JointKind::Elbow), wrist = hand.joint(JointKind::Wrist);
  const Vec3f e = hand.skeleton.joints[static_cast<std::size_t>(elbow)].restPosition;
  const Vec3f w = hand.skeleton.joints[static_cast<std::size_t>(wrist)].restPosition;
  const Vec3f axis = (w - e).normalized();
  anim::Pose pose;
  const float twist = radians(80.0f);
  pose[{Side::Right, JointKind::Elbow, Finger::Index}].twisting = twist;
  const std::vector<Vec3f> jldOut = hand.deform(pose);
  const Frames frames = forwardKinematics(hand.skeleton, pose);
  const jld::LbsBinding lbs = jld::bindLbsByDistance(hand.skeleton, Side::Right, hand.rest());
  std::vector<Vec3f> lbsOut(hand.rest().size());
  std::vector<Mat44f> motions(hand.skeleton.size());
  ASSERT_TRUE((jld::LbsDeformJob{&hand.skeleton, &lbs, frames.world, hand.rest(), {}, lbsOut, {}, motions}.Run()));
  double worstRadius = 0, worstAngle = 0, lbsRadius = 0;
  std::size_t count = 0;
  for (std::size_t v = 0; v < hand.rest().size(); ++v) {
    const Vec3f d = hand.rest()[v] - e;
    const float along = (d ^ axis) / (w - e).length();
    if (along < 0.1f || along > 0.8f) continue;  // the forearm's shaft
    const Vec3f radial = d - axis * (d ^ axis);
    if (radial.length() < 0.02f) continue;
    const Vec3f moved = jldOut[v] - e, movedRadial = moved - axis * (moved ^ axis);
    worstRadius = std::max(worstRadius, std::abs(movedRadial.length() / radial.length() - 1.0));
    const double angle = std::atan2((radial % movedRadial) ^ axis, radial ^ movedRadial);
    worstAngle = std::max(worstAngle, std::abs(angle - twist * along));
    const Vec3f l = lbsOut[v] - e, lRadial = l - axis * (l ^ axis);
    lbsRadius = std::min(lbsRadius, lRadial.length() / static_cast<double>(radial.length()) - 1.0);
    ++count;
  }
  EXPECT_GT(count, 200u);
  EXPECT_LT(worstRadius, 0.03);           // girth kept within 3 %
  EXPECT_LT(worstAngle, radians(12.0f));  // each cross-section turned by about R * twisting
}

// The measured comparison of docs/jld.md, as assertions where JLD is expected to win.
TEST(JldAgainstLbs, FingerVolumeKeptAndFewerCreaseIntersectionsAt90) {
  const BoundHand& hand = rightHand();
  const std::vector<std::uint32_t>& indices = hand.model.skin.indices;
  const std::vector<std::uint8_t> finger = jld::fingerTriangles(hand.skeleton, Side::Right, Finger::Index, hand.rest(), indices);
  const int k1 = hand.joint(JointKind::Knuckle1);
  const double restVolume = jld::regionVolume(hand.rest(), indices, finger, hand.skeleton.joints[static_cast<std::size_t>(k1)].restPosition);
  ASSERT_GT(restVolume, 10e-6);  // about 19 cm^3
  const jld::LbsBinding lbs = jld::bindLbsByDistance(hand.skeleton, Side::Right, hand.rest());
  for (float angle : {90.0f, 110.0f}) {
    anim::Pose pose;
    for (JointKind k : {JointKind::Knuckle1, JointKind::Knuckle2, JointKind::Knuckle3}) pose[{Side::Right, k, Finger::Index}].flexion = radians(angle);
    const Frames frames = forwardKinematics(hand.skeleton, pose);
    const std::vector<Vec3f> jldOut = hand.deform(pose);
    std::vector<Vec3f> lbsOut(hand.rest().size());
    std::vector<Mat44f> motions(hand.skeleton.size());
    ASSERT_TRUE((jld::LbsDeformJob{&hand.skeleton, &lbs, frames.world, hand.rest(), {}, lbsOut, {}, motions}.Run()));
    const Vec3f apex = position(frames.world[static_cast<std::size_t>(k1)]);
    const double jldChange = std::abs(jld::regionVolume(jldOut, indices, finger, apex) / restVolume - 1.0);
    const double lbsChange = std::abs(jld::regionVolume(lbsOut, indices, finger, apex) / restVolume - 1.0);
    EXPECT_LT(jldChange, 0.08) << angle;
    EXPECT_LT(jldChange, lbsChange) << angle;
    if (angle == 90.0f) {
      std::size_t jldCrease = 0, lbsCrease = 0;
      for (JointKind k : {JointKind::Knuckle1, JointKind::Knuckle2, JointKind::Knuckle3}) {
        const int j = hand.joint(k);
        const std::vector<std::uint32_t> crease = jld::maskedTriangles(
            indices, jld::creaseTriangles(hand.skeleton, Side::Right, j, hand.rest(), indices, 2.5f * hand.skeleton.joints[static_cast<std::size_t>(j)].radius));
        jldCrease += mesh::selfIntersectingPairs(jldOut, crease, 0.003);
        lbsCrease += mesh::selfIntersectingPairs(lbsOut, crease, 0.003);
      }
      EXPECT_LT(jldCrease, lbsCrease);
    }
  }
}

TEST(JldJobs, ValidateRefusesBadInputs) {
  const BoundHand& hand = rightHand();
  const Frames frames = forwardKinematics(hand.skeleton, anim::Pose{});
  anim::Pose pose;
  jld::JldPose out = jld::allocatePose(hand.binding, true);
  EXPECT_TRUE((jld::JldPoseJob{&hand.skeleton, &hand.binding, &pose, frames.world, frames.vertical, &out}.Validate()));
  // The caller sizes the output (the job allocates nothing): a pose of another size is refused.
  jld::JldPose unsized, fewSamples = jld::allocatePose(hand.binding, true);
  fewSamples.samples.pop_back();
  EXPECT_FALSE((jld::JldPoseJob{&hand.skeleton, &hand.binding, &pose, frames.world, frames.vertical, &unsized}.Run()));
  EXPECT_FALSE((jld::JldPoseJob{&hand.skeleton, &hand.binding, &pose, frames.world, frames.vertical, &fewSamples}.Run()));
  EXPECT_FALSE((jld::JldPoseJob{nullptr, &hand.binding, &pose, frames.world, frames.vertical, &out}.Run()));
  EXPECT_FALSE((jld::JldPoseJob{&hand.skeleton, &hand.binding, &pose, std::span<const Mat44f>(frames.world).first(3), {}, &out}.Run()));
  EXPECT_FALSE((jld::JldPoseJob{&hand.skeleton, &hand.binding, &pose, frames.world, std::span<const float>(frames.vertical).first(2), &out}.Run()));
  EXPECT_FALSE((jld::JldPoseJob{&hand.skeleton, &hand.binding, &pose, frames.world, frames.vertical, nullptr}.Run()));
  ASSERT_TRUE((jld::JldPoseJob{&hand.skeleton, &hand.binding, &pose, frames.world, frames.vertical, &out}.Run()));
  std::vector<Vec3f> positions(hand.rest().size()), tooFew(3);
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(hand.binding)), shortScratch(7);
  EXPECT_TRUE((jld::JldDeformJob{&hand.binding, &out, hand.rest(), positions, scratch}.Validate()));
  EXPECT_FALSE((jld::JldDeformJob{&hand.binding, &out, hand.rest(), tooFew, scratch}.Run()));
  EXPECT_FALSE((jld::JldDeformJob{&hand.binding, &out, hand.rest(), positions, shortScratch}.Run()));
  EXPECT_FALSE((jld::JldDeformJob{nullptr, &out, hand.rest(), positions, scratch}.Run()));
  jld::JldPose empty;
  EXPECT_FALSE((jld::JldDeformJob{&hand.binding, &empty, hand.rest(), positions, scratch}.Run()));
  // A binding whose frames had the wrong size binds nothing and leaves the vertices in place.
  const jld::JldBinding unbound = jld::bindJld(hand.skeleton, Side::Right, {}, std::span<const Mat44f>(frames.world).first(5), {}, hand.rest());
  EXPECT_EQ(unbound.vertexCount(), hand.rest().size());
  EXPECT_TRUE(unbound.influences.empty());
}

TEST(Lbs, WeightsSumToOneAndRestIsIdentity) {
  const BoundHand& hand = rightHand();
  EXPECT_THROW(jld::bindLbsByDistance(hand.skeleton, Side::Right, hand.rest(), 0), std::invalid_argument);
  EXPECT_THROW(jld::bindLbsByDistance(hand.skeleton, Side::Right, hand.rest(), 5), std::invalid_argument);
  for (int influences : {1, 2, 4}) {
    const jld::LbsBinding lbs = jld::bindLbsByDistance(hand.skeleton, Side::Right, hand.rest(), influences);
    ASSERT_EQ(lbs.vertexCount(), hand.rest().size());
    for (std::size_t v = 0; v < lbs.vertexCount(); v += 13) {
      float sum = 0;
      for (float w : lbs.weights[v]) sum += w;
      EXPECT_NEAR(sum, 1.0f, 1e-5f);
    }
    const Frames frames = forwardKinematics(hand.skeleton, anim::Pose{});
    std::vector<Vec3f> out(hand.rest().size()), normals(hand.rest().size());
    std::vector<Mat44f> motions(hand.skeleton.size());
    ASSERT_TRUE((jld::LbsDeformJob{&hand.skeleton, &lbs, frames.world, hand.rest(), hand.model.skin.normals, out, normals, motions}.Run()));
    EXPECT_LT(maxDistance(out, hand.rest()), 1e-6f);
    EXPECT_LT(maxDistance(normals, hand.model.skin.normals), 1e-5f);
    std::vector<Vec3f> tooFew(2);
    EXPECT_FALSE((jld::LbsDeformJob{&hand.skeleton, &lbs, frames.world, hand.rest(), {}, tooFew, {}, motions}.Run()));
    EXPECT_FALSE((jld::LbsDeformJob{&hand.skeleton, &lbs, frames.world, hand.rest(), {}, out, {}, std::span<Mat44f>(motions).first(1)}.Run()));
  }
}
