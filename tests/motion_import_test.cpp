// Captured motion in (issue 24, item 3): glTF animation clips of the WebXR hand written from known
// paper angles (through forward kinematics and the rig's frames, tools/clip_glb.h), imported
// (hand::convertClip) and through the script (ANIMATION, HAND ... ANIMATION): the same angles back,
// the residual of what a joint cannot express, the precedence of later commands, and every error.
#include "../tools/clip_glb.h"
#include "app/grasp_report.h"
#include "cli_test_support.h"
#include "grasp/autograsp.h"
#include "hand/motion_import.h"
#include "shot/shot.h"
#include "temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

namespace hf {
namespace {

const std::filesystem::path kHand = std::filesystem::path(HF_SOURCE_DIR) / "scenes/webxr-generic-hand/right.glb";
constexpr double kToRadians = 3.14159265358979323846 / 180.0;

using script::Dof;
using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

JointRef knuckle(int finger, int k, Side side = Side::Right) {
  return {side, static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k), static_cast<Finger>(finger)};
}
const JointRef kWrist{Side::Right, JointKind::Wrist, Finger::Index};

// Known angles (degrees) at key `n`, within what each joint can express and its limits: the wrist
// and the KNUCKLES1 flexion and abduction, the KNUCKLES2/3 flexion.
double knownAngle(const JointRef& joint, Dof dof, int n) {
  const double f = static_cast<double>(joint.finger), s = n + 1;
  if (joint.kind == JointKind::Wrist) return dof == Dof::Flexion ? 12 * s - 20 : 8 - 6 * s;
  if (joint.kind == JointKind::Knuckle1) return dof == Dof::Flexion ? 10 + 9 * s + 3 * f : -9 + 2 * f + 3 * s;
  if (joint.kind == JointKind::Knuckle2) return 15 + 14 * s + 4 * f;
  return 5 + 11 * s - 2 * f;
}

std::vector<std::pair<JointRef, Dof>> knownDofs(Side side = Side::Right) {
  const JointRef wrist{side, JointKind::Wrist, Finger::Index};
  std::vector<std::pair<JointRef, Dof>> out{{wrist, Dof::Flexion}, {wrist, Dof::Abduction}};
  for (int f = 0; f < 5; ++f) {
    out.push_back({knuckle(f, 0, side), Dof::Flexion});
    out.push_back({knuckle(f, 0, side), Dof::Abduction});
    out.push_back({knuckle(f, 1, side), Dof::Flexion});
    out.push_back({knuckle(f, 2, side), Dof::Flexion});
  }
  return out;
}

// Keys 0, 1, 2 at 0, 0.5 and 1 s (frames 0, 12, 24 at 24 fps), each with the known angles.
clip_glb::Clip knownClip(const std::string& name, Side side = Side::Right) {
  clip_glb::Clip clip{name, {}};
  for (int n = 0; n < 3; ++n) {
    clip_glb::Keyframe& key = clip.keys.emplace_back();
    key.time = 0.5 * n;
    for (const auto& [joint, dof] : knownDofs(side)) anim::angle(key.pose[joint], dof) = static_cast<float>(knownAngle(joint, dof, n) * kToRadians);
  }
  return clip;
}

const hand::ClipCurve* curveOf(const hand::ImportedClip& imported, const JointRef& joint, Dof dof) {
  for (const hand::ClipCurve& curve : imported.curves)
    if (curve.joint == joint && curve.dof == dof) return &curve;
  return nullptr;
}

const hand::ClipJointReport* reportOf(const hand::ImportedClip& imported, const JointRef& joint) {
  for (const hand::ClipJointReport& report : imported.joints)
    if (report.joint == joint) return &report;
  return nullptr;
}

class MotionImport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { rig_ = new clip_glb::Rig(clip_glb::makeRig(kHand, Side::Right)); }
  static void TearDownTestSuite() { delete rig_; }
  hand::ImportedClip import(const std::filesystem::path& file, int animation = 0) {
    const hand::ClipFile clip = hand::loadClipFile(file);
    return hand::convertClip(clip, animation, {&rig_->hand, &rig_->rigged, &rig_->skeleton}, Side::Right, 24, script::allDefaultJointSettings());
  }
  static clip_glb::Rig* rig_;
  test::TempDir dir_;
};
clip_glb::Rig* MotionImport::rig_ = nullptr;

TEST_F(MotionImport, KnownAnglesComeBackWithinATenthOfADegree) {
  const std::filesystem::path file = dir_.path() / "clip.glb";
  clip_glb::writeClip(kHand, file, *rig_, {knownClip("known")}, false);
  const hand::ImportedClip imported = import(file);
  ASSERT_EQ(imported.times.size(), 25u);  // 0 to 1 s at 24 fps
  EXPECT_EQ(imported.joints.size(), 16u);
  EXPECT_EQ(imported.curves.size(), 2u + 5u * 4u);
  int compared = 0;
  for (const auto& [joint, dof] : knownDofs()) {
    const hand::ClipCurve* curve = curveOf(imported, joint, dof);
    ASSERT_NE(curve, nullptr) << script::parameterName(joint, dof);
    for (int n = 0; n < 3; ++n) {
      EXPECT_NEAR(curve->degrees[static_cast<std::size_t>(12 * n)], knownAngle(joint, dof, n), 0.1) << script::parameterName(joint, dof) << " key " << n;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 66);
  // Everything was expressible: at the keys the residual is nothing (between them the clip's
  // per-node slerp is not quite the angles' interpolation, a few hundredths at most).
  for (const hand::ClipJointReport& report : imported.joints) EXPECT_LT(report.maxResidual, 0.5) << script::jointName(report.joint);
}

TEST_F(MotionImport, ATwistOnAJointWithoutTwistingIsTheResidual) {
  // A writer's skeleton that lets the index PIP and the middle MCP twist (ours do not): the clip
  // holds rotations the paper's joints cannot express.
  clip_glb::Rig twisting = *rig_;
  for (const JointRef& joint : {knuckle(1, 1), knuckle(2, 0)})
    twisting.skeleton.joints[static_cast<std::size_t>(twisting.skeleton.jointOf(joint))].dofs |= 1u << static_cast<int>(Dof::Twisting);
  clip_glb::Clip clip = knownClip("twist");
  for (int n = 0; n < 3; ++n) {
    clip.keys[static_cast<std::size_t>(n)].pose[knuckle(1, 1)].twisting = static_cast<float>(10.0 * n * kToRadians);
    clip.keys[static_cast<std::size_t>(n)].pose[knuckle(2, 0)].twisting = static_cast<float>(-12.5 * n * kToRadians);
  }
  const std::filesystem::path file = dir_.path() / "twist.glb";
  clip_glb::writeClip(kHand, file, twisting, {clip}, false);
  const hand::ImportedClip imported = import(file);
  // The flexion (and the MCP's abduction) still come back: the twist is projected out.
  for (int n = 0; n < 3; ++n) {
    const std::size_t i = static_cast<std::size_t>(12 * n);
    EXPECT_NEAR(curveOf(imported, knuckle(1, 1), Dof::Flexion)->degrees[i], knownAngle(knuckle(1, 1), Dof::Flexion, n), 0.1);
    EXPECT_NEAR(curveOf(imported, knuckle(2, 0), Dof::Flexion)->degrees[i], knownAngle(knuckle(2, 0), Dof::Flexion, n), 0.1);
    EXPECT_NEAR(curveOf(imported, knuckle(2, 0), Dof::Abduction)->degrees[i], knownAngle(knuckle(2, 0), Dof::Abduction, n), 0.1);
    // The index DIP's own motion is relative to its PIP: the PIP's twist does not leak into it.
    EXPECT_NEAR(curveOf(imported, knuckle(1, 2), Dof::Flexion)->degrees[i], knownAngle(knuckle(1, 2), Dof::Flexion, n), 0.1);
  }
  // The largest residual is the largest twist, at the last key.
  EXPECT_NEAR(reportOf(imported, knuckle(1, 1))->maxResidual, 20.0, 0.1);
  EXPECT_NEAR(reportOf(imported, knuckle(1, 1))->maxResidualTime, 1.0, 1e-9);
  EXPECT_NEAR(reportOf(imported, knuckle(2, 0))->maxResidual, 25.0, 0.1);
  EXPECT_LT(reportOf(imported, knuckle(3, 1))->maxResidual, 0.5);
}

TEST_F(MotionImport, WholeAnimatedHandFileWithTwoAnimations) {
  // The whole hand with its clip in one file (HAND ... ANIMATION's case), two animations.
  const std::filesystem::path file = dir_.path() / "hand.glb";
  clip_glb::Clip second = knownClip("second");
  clip_glb::writeClip(kHand, file, *rig_, {knownClip("first"), second}, true);
  const hand::ClipFile clip = hand::loadClipFile(file);
  ASSERT_EQ(clip.animations.size(), 2u);
  EXPECT_TRUE(clip.hasSkin);
  EXPECT_EQ(clip.animations[1].name, "second");
  EXPECT_NEAR(clip.animations[1].duration, 1.0, 1e-6);
  EXPECT_EQ(clip.animationList(), "'first', 'second'");
  const hand::ImportedClip imported = import(file, 1);
  EXPECT_NEAR(curveOf(imported, knuckle(4, 1), Dof::Flexion)->degrees[24], knownAngle(knuckle(4, 1), Dof::Flexion, 2), 0.1);
}

TEST_F(MotionImport, ALeftHandsClipComesBackOnTheLeftSide) {
  // The WebXR right hand mirrored through its root (Armature scale -1 1 1) is a left hand; a clip
  // written for it from known LEFT angles (forward kinematics mirrors pivot, twisting and
  // abduction there) comes back as the same angles.
  tinygltf::TinyGLTF io;
  tinygltf::Model model;
  std::string error, warning;
  ASSERT_TRUE(io.LoadBinaryFromFile(&model, &error, &warning, kHand.string())) << error;
  for (tinygltf::Node& node : model.nodes)
    if (node.name == "Armature") node.scale = {-1, 1, 1};
  const std::filesystem::path left = dir_.path() / "left.glb";
  ASSERT_TRUE(io.WriteGltfSceneToFile(&model, left.string(), true, true, false, true));
  const clip_glb::Rig rig = clip_glb::makeRig(left, Side::Left);
  const std::filesystem::path file = dir_.path() / "left_clip.glb";
  clip_glb::writeClip(left, file, rig, {knownClip("left", Side::Left)}, false);
  const hand::ImportedClip imported = hand::convertClip(hand::loadClipFile(file), 0, {&rig.hand, &rig.rigged, &rig.skeleton}, Side::Left, 24,
                                                       script::allDefaultJointSettings());
  ASSERT_EQ(imported.joints.size(), 16u);
  for (const auto& [joint, dof] : knownDofs(Side::Left))
    for (int n = 0; n < 3; ++n)
      EXPECT_NEAR(curveOf(imported, joint, dof)->degrees[static_cast<std::size_t>(12 * n)], knownAngle(joint, dof, n), 0.1) << script::parameterName(joint, dof);
}

// Rewrites every rotation sampler of `file` as STEP, or as CUBICSPLINE with zero tangents (whose
// midpoint is the normalised mean of its ends: the slerp's midpoint).
void resample(const std::filesystem::path& file, const std::filesystem::path& out, const std::string& interpolation) {
  tinygltf::TinyGLTF io;
  tinygltf::Model model;
  std::string error, warning;
  ASSERT_TRUE(io.LoadBinaryFromFile(&model, &error, &warning, file.string())) << error;
  for (tinygltf::Animation& animation : model.animations) {
    for (tinygltf::AnimationChannel& channel : animation.channels) {
      if (channel.target_path != "rotation") continue;
      tinygltf::AnimationSampler& sampler = animation.samplers[static_cast<std::size_t>(channel.sampler)];
      sampler.interpolation = interpolation;
      if (interpolation != "CUBICSPLINE") continue;
      const tinygltf::Accessor values = model.accessors[static_cast<std::size_t>(sampler.output)];
      const tinygltf::BufferView& view = model.bufferViews[static_cast<std::size_t>(values.bufferView)];
      std::vector<float> cubic;
      for (std::size_t i = 0; i < values.count; ++i) {
        float q[4];
        std::memcpy(q, model.buffers[0].data.data() + view.byteOffset + values.byteOffset + 16 * i, 16);
        cubic.insert(cubic.end(), {0, 0, 0, 0, q[0], q[1], q[2], q[3], 0, 0, 0, 0});
      }
      std::vector<unsigned char>& data = model.buffers[0].data;
      tinygltf::BufferView added;
      added.buffer = 0;
      added.byteOffset = data.size();
      added.byteLength = cubic.size() * sizeof(float);
      const auto* bytes = reinterpret_cast<const unsigned char*>(cubic.data());
      data.insert(data.end(), bytes, bytes + added.byteLength);
      model.bufferViews.push_back(added);
      tinygltf::Accessor accessor = values;
      accessor.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
      accessor.byteOffset = 0;
      accessor.count = 3 * values.count;
      model.accessors.push_back(accessor);
      sampler.output = static_cast<int>(model.accessors.size()) - 1;
    }
  }
  ASSERT_TRUE(io.WriteGltfSceneToFile(&model, out.string(), true, true, false, true));
}

TEST_F(MotionImport, StepAndCubicSplineSamplersAreInterpolatedAsGltfSays) {
  const std::filesystem::path file = dir_.path() / "linear.glb";
  clip_glb::writeClip(kHand, file, *rig_, {knownClip("known")}, false);
  resample(file, dir_.path() / "step.glb", "STEP");
  resample(file, dir_.path() / "cubic.glb", "CUBICSPLINE");
  const hand::ImportedClip linear = import(file), step = import(dir_.path() / "step.glb"), cubic = import(dir_.path() / "cubic.glb");
  ASSERT_EQ(hand::loadClipFile(dir_.path() / "cubic.glb").animations[0].rotations[0].interpolation, hand::ClipInterpolation::CubicSpline);
  for (const auto& [joint, dof] : knownDofs()) {
    const std::string name = script::parameterName(joint, dof);
    // STEP holds each key up to the next: frame 6 (0.25 s) and 18 are keys 0 and 1.
    EXPECT_NEAR(curveOf(step, joint, dof)->degrees[6], knownAngle(joint, dof, 0), 0.1) << name;
    EXPECT_NEAR(curveOf(step, joint, dof)->degrees[18], knownAngle(joint, dof, 1), 0.1) << name;
    EXPECT_NEAR(curveOf(step, joint, dof)->degrees[24], knownAngle(joint, dof, 2), 0.1) << name;
    // The cubic spline passes through its keys, and with zero tangents its midpoint is LINEAR's;
    // a quarter of the way in (smoothstep 0.156 against 0.25) it lags behind.
    EXPECT_NEAR(curveOf(cubic, joint, dof)->degrees[12], knownAngle(joint, dof, 1), 0.1) << name;
    EXPECT_NEAR(curveOf(cubic, joint, dof)->degrees[6], curveOf(linear, joint, dof)->degrees[6], 1e-6) << name;
    const double a = knownAngle(joint, dof, 0);
    EXPECT_LT(std::abs(curveOf(cubic, joint, dof)->degrees[3] - a), std::abs(curveOf(linear, joint, dof)->degrees[3] - a) + 1e-9) << name;
  }
}

TEST_F(MotionImport, NoChannelOnAJointOfTheHandIsAnError) {
  const std::filesystem::path file = dir_.path() / "clip.glb";
  clip_glb::writeClip(kHand, file, *rig_, {knownClip("known")}, false);
  hand::ClipFile clip = hand::loadClipFile(file);
  for (hand::ClipNode& node : clip.nodes) node.name = "Bone." + node.name;  // nothing matches the hand's joints
  try {
    hand::convertClip(clip, 0, {&rig_->hand, &rig_->rigged, &rig_->skeleton}, Side::Right, 24, script::allDefaultJointSettings());
    FAIL() << "no error";
  } catch (const mesh::AssetError& e) {
    EXPECT_NE(std::string(e.what()).find("has no rotation channel on a joint of the hand"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'Bone.wrist'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(hand::convertClip(clip, 1, {&rig_->hand, &rig_->rigged, &rig_->skeleton}, Side::Right, 24, script::allDefaultJointSettings()),
               std::invalid_argument);
}

// ---- Through the script ----

class MotionScript : public MotionImport {
 protected:
  // Writes the clip file and a script around `body` (HAND RIGHT is the WebXR hand).
  std::unique_ptr<shot::LoadedShot> load(const std::string& body, bool writeClipFile = true) {
    if (writeClipFile) clip_glb::writeClip(kHand, dir_.path() / "clip.glb", *rig_, {knownClip("wave"), knownClip("fist")}, false);
    const std::filesystem::path script = dir_.write("shot.hf", "FPS 24\nHAND RIGHT \"" + kHand.string() + "\"\n" + body);
    return shot::loadShot(script.string());
  }
  static std::string messages(const shot::LoadedShot& loaded) { return loaded.diagnostics.format(loaded.sources); }
  static double valueAt(const shot::Shot& shot, const JointRef& joint, Dof dof, double time) {
    const script::Program& program = shot.program();
    return shot.timeline().evaluate(program.tracks[static_cast<std::size_t>(program.joint(joint).tracks[static_cast<int>(dof)])], time);
  }
};

TEST_F(MotionScript, KeysOfTheClipAreTheShotsAtItsStart) {
  auto loaded = load("KEY 2 3\nANIMATION RIGHT FILE clip.glb fist START 2\n");
  ASSERT_FALSE(loaded->diagnostics.hasErrors()) << messages(*loaded);
  const shot::Shot& shot = *loaded->shot;
  ASSERT_EQ(shot.clips().size(), 1u);
  EXPECT_EQ(shot.clips()[0].animation, "fist");
  EXPECT_EQ(shot.clips()[0].animationIndex, 1);
  EXPECT_EQ(shot.clips()[0].frames, 25);
  EXPECT_DOUBLE_EQ(shot.clips()[0].start, 3.0);
  EXPECT_DOUBLE_EQ(shot.clips()[0].stop, 4.0);
  for (int n = 0; n < 3; ++n)
    for (const auto& [joint, dof] : knownDofs()) EXPECT_NEAR(valueAt(shot, joint, dof, 3.0 + 0.5 * n), knownAngle(joint, dof, n), 0.1) << script::parameterName(joint, dof);
  // Before the start the first sample holds; the frame range covers the clip.
  EXPECT_NEAR(valueAt(shot, knuckle(1, 1), Dof::Flexion, 0.0), knownAngle(knuckle(1, 1), Dof::Flexion, 0), 0.1);
  EXPECT_EQ(shot.timeline().frameRange(), std::make_pair(72, 96));
  // The script's own Program is untouched: the samples are the shot's.
  EXPECT_TRUE(loaded->program.tracks[static_cast<std::size_t>(loaded->program.joint(knuckle(1, 1)).tracks[0])].timedKeys.empty());
}

TEST_F(MotionScript, HandAnimationTakesTheHandFilesOwnClip) {
  const std::filesystem::path file = dir_.path() / "animated.glb";
  clip_glb::writeClip(kHand, file, *rig_, {knownClip("wave")}, true);
  const std::filesystem::path script = dir_.write("own.hf", "FPS 24\nHAND RIGHT animated.glb ANIMATION wave\n");
  auto loaded = shot::loadShot(script.string());
  ASSERT_FALSE(loaded->diagnostics.hasErrors()) << messages(*loaded);
  ASSERT_EQ(loaded->program.clips.size(), 1u);
  EXPECT_TRUE(loaded->program.clips[0].fromHand);
  EXPECT_NEAR(valueAt(*loaded->shot, knuckle(0, 0), Dof::Abduction, 1.0), knownAngle(knuckle(0, 0), Dof::Abduction, 2), 0.1);
}

TEST_F(MotionScript, TheDefaultHandTakesAClipThatCarriesItsOwnSkinnedHand) {
  // No glTF HAND on the side: the clip file's own skin is the rig it is matched with.
  clip_glb::writeClip(kHand, dir_.path() / "animated.glb", *rig_, {knownClip("wave")}, true);
  const std::filesystem::path script = dir_.write("default.hf", "FPS 24\nHAND RIGHT DEFAULT DETAIL 8\nANIMATION RIGHT FILE animated.glb\n");
  auto loaded = shot::loadShot(script.string());
  ASSERT_FALSE(loaded->diagnostics.hasErrors()) << messages(*loaded);
  // The default hand's joint frames are not the WebXR hand's: its angles are near, not equal.
  EXPECT_NEAR(valueAt(*loaded->shot, knuckle(1, 1), Dof::Flexion, 1.0), knownAngle(knuckle(1, 1), Dof::Flexion, 2), 10.0);
  EXPECT_FALSE(loaded->shot->program().tracks[static_cast<std::size_t>(loaded->shot->program().joint(knuckle(1, 1)).tracks[0])].timedKeys.empty());
}

TEST_F(MotionScript, ALaterCommandWinsOnItsKeysAndAnEarlierOneGivesWay) {
  auto loaded = load(
      "KEY 3 0.5\n"
      "FINGER23 RIGHT MIDDLE KNUCKLES2 3 3 1 77\n"   // before the clip, inside its span: replaced
      "FINGER23 RIGHT MIDDLE KNUCKLES2 5 5 1 33\n"   // before the clip, after its span (5 s): kept
      "ANIMATION RIGHT FILE clip.glb 0\n"
      "FINGER23 RIGHT INDEX KNUCKLES2 3 3 1 5\n");   // after the clip: wins at 0.5 s
  ASSERT_FALSE(loaded->diagnostics.hasErrors()) << messages(*loaded);
  const shot::Shot& shot = *loaded->shot;
  EXPECT_NEAR(valueAt(shot, knuckle(2, 1), Dof::Flexion, 0.5), knownAngle(knuckle(2, 1), Dof::Flexion, 1), 0.1);
  EXPECT_NEAR(valueAt(shot, knuckle(2, 1), Dof::Flexion, 5.0), 33.0, 1e-9);
  EXPECT_NEAR(valueAt(shot, knuckle(1, 1), Dof::Flexion, 0.5), 5.0, 1e-9);
  // Either side of the later key the clip's samples are there.
  EXPECT_NEAR(valueAt(shot, knuckle(1, 1), Dof::Flexion, 1.0), knownAngle(knuckle(1, 1), Dof::Flexion, 2), 0.1);
  EXPECT_NEAR(valueAt(shot, knuckle(1, 1), Dof::Flexion, 0.0), knownAngle(knuckle(1, 1), Dof::Flexion, 0), 0.1);
  // A second clip later in the script takes over the first's span.
  auto twice = load("ANIMATION RIGHT FILE clip.glb wave\nFINGER23 RIGHT INDEX KNUCKLES2 0 0 1 5\nANIMATION RIGHT FILE clip.glb fist\n");
  ASSERT_FALSE(twice->diagnostics.hasErrors()) << messages(*twice);
  EXPECT_NEAR(valueAt(*twice->shot, knuckle(1, 1), Dof::Flexion, 0.0), knownAngle(knuckle(1, 1), Dof::Flexion, 0), 0.1);
  EXPECT_EQ(twice->shot->clips().size(), 2u);
}

// Then grasping works as for any script: after the clip's span, REACH places the clip-driven hand
// over a ball and GRASP POWER closes every digit on it from the clip's pose, in force closure as
// check --contacts measures it; inside the span the clip's samples are untouched.
TEST_F(MotionScript, ReachAndGraspAfterTheClipAsForAnyScript) {
  auto loaded = load(
      "KEY 3 3 TENSION 1\nKEY 4 4 TENSION 1\n"
      "ANIMATION RIGHT FILE clip.glb wave\n"
      "OBJECT BALL SPHERE 0.03 AT -0.2 1.0 0.35\n"
      "REACH RIGHT MIDDLE_PAD1 3 BALL APPROACH 0 -1 0 STANDOFF 12 HOLD 4\n"
      "GRASP RIGHT BALL 3 HOLD 4 TYPE POWER\n");
  ASSERT_FALSE(loaded->diagnostics.hasErrors()) << messages(*loaded);
  shot::Shot& shot = *loaded->shot;
  ASSERT_EQ(shot.grasps().size(), 1u);
  ASSERT_EQ(shot.grasps()[0].digits.size(), 5u);
  for (const grasp::DigitGrasp& d : shot.grasps()[0].digits) EXPECT_LE(d.closest, grasp::kGraspContactGap) << static_cast<int>(d.finger);
  for (const auto& [joint, dof] : knownDofs()) EXPECT_NEAR(valueAt(shot, joint, dof, 0.5), knownAngle(joint, dof, 1), 0.1) << script::parameterName(joint, dof);
  shot.prepareFrame(72);
  const app::GraspReport report(shot);
  const std::vector<std::size_t> active = report.activeAt(72);
  ASSERT_EQ(active.size(), 1u);
  const app::GraspMeasure m = report.measure(active[0]);
  EXPECT_TRUE(m.quality.forceClosure) << "epsilon " << m.quality.epsilon;
  EXPECT_EQ(m.digitsWithoutContact, "");
}

TEST_F(MotionScript, PoseShowsTheClipsKeysAndCheckItsResiduals) {
  auto loaded = load("ANIMATION RIGHT FILE clip.glb wave\n");
  ASSERT_FALSE(loaded->diagnostics.hasErrors()) << messages(*loaded);
  const std::string script = (dir_.path() / "shot.hf").string();
  std::string out;
  EXPECT_EQ(test::runCli({"pose", script, "--frame", "12", "--joint", "RIGHT.RING.KNUCKLES3"}, &out), 0) << out;
  EXPECT_NE(out.find("RIGHT.RING.KNUCKLES3.FLEXION"), std::string::npos) << out;
  EXPECT_NE(out.find("keyed (clip)"), std::string::npos) << out;
  const std::size_t at = out.find("RIGHT.RING.KNUCKLES3.FLEXION");
  ASSERT_NE(at, std::string::npos) << out;
  EXPECT_NEAR(std::stod(out.substr(at + std::string("RIGHT.RING.KNUCKLES3.FLEXION").size())), knownAngle(knuckle(3, 2), Dof::Flexion, 1), 0.1) << out;
  EXPECT_EQ(test::runCli({"check", script}, &out), 0) << out;
  EXPECT_NE(out.find("ANIMATION RIGHT 'wave'"), std::string::npos) << out;
  EXPECT_NE(out.find("largest residual per joint"), std::string::npos) << out;
  EXPECT_NE(out.find("RIGHT.PINKY.KNUCKLES3"), std::string::npos) << out;
}

TEST_F(MotionScript, BadClipsAreLocatedErrors) {
  struct Case {
    std::string body;
    std::string message;
  };
  const Case cases[] = {
      {"ANIMATION RIGHT FILE clip.glb wav\n", "shot.hf:3:31: error: ANIMATION RIGHT: "},
      {"ANIMATION RIGHT FILE clip.glb wav\n", "has no animation named 'wav'; did you mean 'wave'?; its animations: 'wave', 'fist'"},
      {"ANIMATION RIGHT FILE clip.glb 2\n", "shot.hf:3:31: error: ANIMATION RIGHT: animation 2 is out of range: "},
      {"ANIMATION RIGHT FILE clip.glb 2\n", "has 2 (0 to 1): 'wave', 'fist'"},
      {"ANIMATION RIGHT FILE \"" + kHand.string() + "\"\n", "shot.hf:3:22: error: ANIMATION RIGHT: "},
      {"ANIMATION RIGHT FILE \"" + kHand.string() + "\"\n", "right.glb has no animations"},
      {"ANIMATION RIGHT FILE missing.glb\n", "shot.hf:3:22: error: ANIMATION: cannot find file"},
      {"ANIMATION RIGHT FILE clip.txt\n", "shot.hf:3:22: error: ANIMATION: expected a .glb/.gltf file, got 'clip.txt'"},
      {"ANIMATION RIGHT clip.glb\n", "shot.hf:3:17: error: "},
      {"ANIMATION RIGHT FILE clip.glb wave START -1\n", "shot.hf:3:42: error: "},
      {"ANIMATION RIGHT FILE clip.glb -3\n", "shot.hf:3:31: error: ANIMATION: animation index -3 must be 0 or more"},
      {"ANIMATION LEFT FILE clip.glb wave\n", "shot.hf:3:1: error: ANIMATION LEFT: "},
      {"ANIMATION LEFT FILE clip.glb wave\n", "has no skin to match its joints with"},
  };
  for (const Case& c : cases) {
    auto loaded = load(c.body);
    EXPECT_TRUE(loaded->diagnostics.hasErrors()) << c.body;
    EXPECT_NE(messages(*loaded).find(c.message), std::string::npos) << c.body << "\n" << messages(*loaded);
  }
  // HAND ... ANIMATION without a name, and on the default hand.
  const std::filesystem::path script = dir_.write("hand.hf", "HAND RIGHT \"" + kHand.string() + "\" ANIMATION\nHAND LEFT DEFAULT ANIMATION wave\n");
  auto loaded = shot::loadShot(script.string());
  const std::string text = messages(*loaded);
  EXPECT_NE(text.find("hand.hf:1:"), std::string::npos) << text;
  EXPECT_NE(text.find("HAND: ANIMATION needs the animation's name or index"), std::string::npos) << text;
  EXPECT_NE(text.find("hand.hf:2:19: error: HAND: ANIMATION needs a glTF hand"), std::string::npos) << text;
}

TEST_F(MotionScript, AClipOfTheOtherSideIsAnError) {
  // Mixamo names say their side (WebXR's do not): a clip that moves a left hand's joint and none
  // of the right's, read for the right hand.
  clip_glb::writeClip(kHand, dir_.path() / "clip.glb", *rig_, {knownClip("wave")}, false);
  tinygltf::TinyGLTF io;
  tinygltf::Model model;
  std::string error, warning;
  ASSERT_TRUE(io.LoadBinaryFromFile(&model, &error, &warning, (dir_.path() / "clip.glb").string())) << error;
  for (tinygltf::Node& node : model.nodes)
    if (node.name == "index-finger-phalanx-proximal") node.name = "mixamorig:LeftHandIndex1";
  ASSERT_TRUE(io.WriteGltfSceneToFile(&model, (dir_.path() / "left.glb").string(), true, true, false, true));
  auto loaded = load("ANIMATION RIGHT FILE left.glb\n", false);
  EXPECT_NE(messages(*loaded).find("shot.hf:3:1: error: ANIMATION RIGHT: the clip moves LEFT joints ('mixamorig:LeftHandIndex1'): it is the "
                                   "other hand's clip; use ANIMATION LEFT"),
            std::string::npos)
      << messages(*loaded);
}

}  // namespace
}  // namespace hf
