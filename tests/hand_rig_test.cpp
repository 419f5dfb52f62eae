// A skinned glTF hand on the actor (model/hand_rig.h, skeleton::buildSkeleton with a HandLayout):
// the WebXR generic hand placed, posed by our forward kinematics and bound with JLD.
#include "jld/jld.h"
#include "model/hand_rig.h"
#include "model/skinned_gltf.h"
#include "skeleton/forward_kinematics.h"

#include <gtest/gtest.h>

#include <filesystem>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

const std::filesystem::path kAsset = std::filesystem::path(HF_SOURCE_DIR) / "scenes/webxr-generic-hand/right.glb";

const model::SkinnedHand& asset() {
  static const model::SkinnedHand hand = model::loadSkinnedGltf(kAsset);
  return hand;
}

Vec3f origin(const Mat44f& m) { return Vec3f(m[3][0], m[3][1], m[3][2]); }

std::vector<Mat44f> restFrames(const skeleton::Skeleton& skeleton, std::vector<float>* vertical = nullptr) {
  anim::Pose pose;
  std::vector<Mat44f> frames(skeleton.size());
  std::vector<float> flexion(skeleton.size());
  skeleton::LocalToWorldJob fk{&skeleton, &pose, Mat44f(), frames, flexion};
  EXPECT_TRUE(fk.Run());
  if (vertical) *vertical = flexion;
  return frames;
}

// The hand mirrored through the file's X = 0: a left hand with the same joint names.
model::SkinnedHand mirrored(const model::SkinnedHand& hand) {
  model::SkinnedHand out = hand;
  Mat44f mirror;
  mirror.setScale(Vec3f(-1, 1, 1));
  for (Vec3f& p : out.mesh.positions) p.x = -p.x;
  for (Vec3f& n : out.mesh.normals) n.x = -n.x;
  for (std::size_t t = 0; t + 2 < out.mesh.indices.size(); t += 3) std::swap(out.mesh.indices[t + 1], out.mesh.indices[t + 2]);
  for (model::SkinJoint& j : out.joints) j.bindWorld = mirror * j.bindWorld * mirror;
  return out;
}

}  // namespace

TEST(HandRig, WebXrHandMapsEveryJointAndLandsOnItsBindPose) {
  const script::Program program;
  const skeleton::Skeleton defaults = skeleton::buildDefaultSkeleton(program);
  const model::RiggedHand rig = model::rigSkinnedHand(asset(), Side::Right, defaults);
  ASSERT_EQ(rig.skeletonJointOf.size(), 25u);
  std::size_t wristJoints = 0;
  for (const std::string& name : rig.skeletonJointOf) {
    EXPECT_GE(defaults.find(name), 0) << name;
    wristJoints += name == "RIGHT.WRIST";
  }
  EXPECT_EQ(wristJoints, 5u);  // the wrist and the four finger metacarpals (they move with it)
  const std::optional<skeleton::HandLayout> layouts[2] = {std::nullopt, rig.layout};
  const skeleton::Skeleton skeleton = skeleton::buildSkeleton(program, layouts);
  const std::vector<Mat44f> frames = restFrames(skeleton);
  // Every joint of the file through our forward kinematics at the rest pose: within 0.1 mm of its
  // bind pose (placed on the actor).
  float worst = 0;
  for (std::size_t j = 0; j < asset().joints.size(); ++j) {
    const std::optional<model::StandardJoint> standard = model::standardJointName(asset().joints[j].name);
    ASSERT_TRUE(standard);
    if (standard->role == model::RigRole::Metacarpal) continue;  // no joint of ours sits there
    int ours = -1;
    if (standard->role == model::RigRole::Tip) ours = skeleton.tipOf(Side::Right, standard->finger);
    else ours = skeleton.find(rig.skeletonJointOf[j]);
    ASSERT_GE(ours, 0) << asset().joints[j].name;
    const Vec3f file = transformPoint(rig.fileToActor, origin(asset().joints[j].bindWorld));
    worst = std::max(worst, (origin(frames[static_cast<std::size_t>(ours)]) - file).length());
  }
  EXPECT_LT(worst, 1e-4f);
  // Placed at the default wrist, palm toward +X like the default right hand.
  EXPECT_LT((rig.layout.wrist - defaults.joints[static_cast<std::size_t>(defaults.find("RIGHT.WRIST"))].restPosition).length(), 1e-6f);
  const Vec3f middleTip = rig.layout.tips[static_cast<int>(Finger::Middle)];
  EXPECT_LT(middleTip.y, rig.layout.wrist.y - 0.12f);  // the fingers hang down
  EXPECT_GT(rig.layout.tips[static_cast<int>(Finger::Thumb)].z, rig.layout.wrist.z);  // the thumb forward
}

TEST(HandRig, JldOnTheWebXrHandIsTheIdentityAtRestAndBendsItsFinger) {
  const script::Program program;
  const model::RiggedHand rig = model::rigSkinnedHand(asset(), Side::Right, skeleton::buildDefaultSkeleton(program));
  const std::optional<skeleton::HandLayout> layouts[2] = {std::nullopt, rig.layout};
  const skeleton::Skeleton skeleton = skeleton::buildSkeleton(program, layouts);
  std::vector<float> vertical;
  const std::vector<Mat44f> frames = restFrames(skeleton, &vertical);
  const jld::JldBinding binding = jld::bindJld(skeleton, Side::Right, jld::jointParameters(skeleton, program), frames, vertical, rig.mesh.positions);
  anim::Pose pose;
  jld::JldPose p;
  ASSERT_TRUE((jld::JldPoseJob{&skeleton, &binding, &pose, frames, vertical, &p}.Run()));
  std::vector<Vec3f> out(rig.mesh.positions.size());
  std::vector<float> scratch(jld::JldDeformJob::scratchSize(binding));
  ASSERT_TRUE((jld::JldDeformJob{&binding, &p, rig.mesh.positions, out, scratch}.Run()));
  float worst = 0;
  for (std::size_t v = 0; v < out.size(); ++v) worst = std::max(worst, (out[v] - rig.mesh.positions[v]).length());
  EXPECT_LT(worst, 1e-6f);
  // Flexing the index's middle knuckle moves the index's tip toward the palm (+X) and no other tip.
  pose[{Side::Right, JointKind::Knuckle2, Finger::Index}].flexion = radians(90.0f);
  std::vector<Mat44f> bent(skeleton.size());
  std::vector<float> bentFlexion(skeleton.size());
  ASSERT_TRUE((skeleton::LocalToWorldJob{&skeleton, &pose, Mat44f(), bent, bentFlexion}.Run()));
  ASSERT_TRUE((jld::JldPoseJob{&skeleton, &binding, &pose, bent, bentFlexion, &p}.Run()));
  ASSERT_TRUE((jld::JldDeformJob{&binding, &p, rig.mesh.positions, out, scratch}.Run()));
  const Vec3f indexTip = rig.layout.tips[static_cast<int>(Finger::Index)], pinkyTip = rig.layout.tips[static_cast<int>(Finger::Pinky)];
  float indexMoved = 0, pinkyMoved = 0;
  for (std::size_t v = 0; v < out.size(); ++v) {
    if ((rig.mesh.positions[v] - indexTip).length() < 0.01f) indexMoved = std::max(indexMoved, out[v].x - rig.mesh.positions[v].x);
    if ((rig.mesh.positions[v] - pinkyTip).length() < 0.01f) pinkyMoved = std::max(pinkyMoved, (out[v] - rig.mesh.positions[v]).length());
  }
  EXPECT_GT(indexMoved, 0.01f);
  EXPECT_LT(pinkyMoved, 1e-5f);
}

TEST(HandRig, AMirroredCopyIsALeftHandAndPosesAsTheMirrorImage) {
  const script::Program program;
  const skeleton::Skeleton defaults = skeleton::buildDefaultSkeleton(program);
  const model::SkinnedHand left = mirrored(asset());
  const model::RiggedHand rigLeft = model::rigSkinnedHand(left, Side::Left, defaults);
  const model::RiggedHand rigRight = model::rigSkinnedHand(asset(), Side::Right, defaults);
  const std::optional<skeleton::HandLayout> layouts[2] = {rigLeft.layout, rigRight.layout};
  const skeleton::Skeleton skeleton = skeleton::buildSkeleton(program, layouts);
  anim::Pose pose;
  for (Side side : {Side::Left, Side::Right}) {
    pose[{side, JointKind::Knuckle1, Finger::Index}] = {radians(40.0f), radians(10.0f), 0};
    pose[{side, JointKind::Knuckle2, Finger::Middle}].flexion = radians(70.0f);
    pose[{side, JointKind::Wrist, Finger::Index}] = {radians(20.0f), radians(-15.0f), 0};
  }
  std::vector<Mat44f> frames(skeleton.size());
  ASSERT_TRUE((skeleton::LocalToWorldJob{&skeleton, &pose, Mat44f(), frames, {}}.Run()));
  float worst = 0;
  for (std::size_t j = 0; j < skeleton.size(); ++j) {
    const std::string& name = skeleton.joints[j].name;
    if (name.rfind("LEFT.", 0) != 0) continue;
    const int right = skeleton.find("RIGHT." + name.substr(5));
    ASSERT_GE(right, 0);
    const Vec3f l = origin(frames[j]), r = origin(frames[static_cast<std::size_t>(right)]);
    worst = std::max(worst, (l - Vec3f(-r.x, r.y, r.z)).length());
  }
  EXPECT_LT(worst, 1e-5f);
}

TEST(HandRig, ErrorsNameWhatIsWrong) {
  const skeleton::Skeleton defaults = skeleton::buildDefaultSkeleton(script::Program{});
  // The right hand declared LEFT.
  try {
    model::rigSkinnedHand(asset(), Side::Left, defaults);
    FAIL() << "expected an AssetError";
  } catch (const model::AssetError& e) {
    EXPECT_NE(std::string(e.what()).find("is a right hand (the handedness of its palm frame) but is declared LEFT"), std::string::npos) << e.what();
  }
  // A joint our skeleton needs, renamed away: named, with the file's joints listed.
  model::SkinnedHand renamed = asset();
  for (model::SkinJoint& j : renamed.joints)
    if (j.name == "index-finger-phalanx-intermediate") j.name = "Bone.012";
  try {
    model::rigSkinnedHand(renamed, Side::Right, defaults);
    FAIL() << "expected an AssetError";
  } catch (const model::AssetError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("has no joint for RIGHT.INDEX.KNUCKLES2"), std::string::npos) << message;
    EXPECT_NE(message.find("'index-finger-phalanx-intermediate'"), std::string::npos) << message;
    EXPECT_NE(message.find("'Bone.012'"), std::string::npos) << message;  // what the file has
  }
}

TEST(HandRig, RigMapNamesCustomJointsAndMissingTipsAreExtrapolated) {
  const skeleton::Skeleton defaults = skeleton::buildDefaultSkeleton(script::Program{});
  model::SkinnedHand custom = asset();
  for (model::SkinJoint& j : custom.joints) {
    if (j.name == "index-finger-phalanx-intermediate") j.name = "Bone.012";
    if (j.name == "pinky-finger-tip") j.name = "pinky_end";  // not a name we know: no tip
  }
  const std::vector<model::RigMapping> mappings = {{{Side::Right, JointKind::Knuckle2, Finger::Index}, "Bone.012"}};
  const model::RiggedHand rig = model::rigSkinnedHand(custom, Side::Right, defaults, mappings);
  const model::RiggedHand plain = model::rigSkinnedHand(asset(), Side::Right, defaults);
  // The mapped joint lands where the standard name put it, and its vertices follow it.
  EXPECT_LT((rig.layout.knuckles[static_cast<int>(Finger::Index)][1] - plain.layout.knuckles[static_cast<int>(Finger::Index)][1]).length(), 1e-6f);
  for (std::size_t j = 0; j < custom.joints.size(); ++j) {
    if (custom.joints[j].name == "Bone.012") {
      EXPECT_EQ(rig.skeletonJointOf[j], "RIGHT.INDEX.KNUCKLES2");
    }
  }
  // The pinky's tip: one last-bone length past its KNUCKLES3, said in a message.
  const Vec3f k2 = rig.layout.knuckles[static_cast<int>(Finger::Pinky)][1], k3 = rig.layout.knuckles[static_cast<int>(Finger::Pinky)][2];
  EXPECT_LT((rig.layout.tips[static_cast<int>(Finger::Pinky)] - (k3 + (k3 - k2))).length(), 1e-6f);
  bool said = false;
  for (const std::string& m : rig.messages) said = said || m.find("no tip joint for the PINKY") != std::string::npos;
  EXPECT_TRUE(said);
  // A RIG MAP naming a node the skin does not have.
  const std::vector<model::RigMapping> wrong = {{{Side::Right, JointKind::Knuckle1, Finger::Ring}, "Bone.999"}};
  try {
    model::rigSkinnedHand(asset(), Side::Right, defaults, wrong);
    FAIL() << "expected an AssetError";
  } catch (const model::AssetError& e) {
    EXPECT_NE(std::string(e.what()).find("has no skin joint named 'Bone.999' (RIG MAP RIGHT.RING.KNUCKLES1)"), std::string::npos) << e.what();
  }
  // RIG MAP for the other side is not this hand's business.
  const std::vector<model::RigMapping> otherSide = {{{Side::Left, JointKind::Knuckle1, Finger::Ring}, "Bone.999"}};
  EXPECT_NO_THROW(model::rigSkinnedHand(asset(), Side::Right, defaults, otherSide));
}
