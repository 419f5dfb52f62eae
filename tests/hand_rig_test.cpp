// A skinned glTF hand on the actor (hand/hand_rig.h, skeleton::buildSkeleton with a HandLayout):
// the WebXR generic hand placed, posed by our forward kinematics and bound with JLD.
#include "jld/jld.h"
#include "landmark_checks.h"
#include "hand/hand_rig.h"
#include "hand/landmarks.h"
#include "mesh/mesh_analysis.h"
#include "hand/skinned_gltf.h"
#include "skeleton/forward_kinematics.h"

#include <tiny_gltf.h>

#include <Imath/ImathBox.h>
#include <Imath/ImathQuat.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

const std::filesystem::path kAsset = std::filesystem::path(HF_SOURCE_DIR) / "scenes/webxr-generic-hand/right.glb";

const hand::SkinnedHand& asset() {
  static const hand::SkinnedHand hand = hand::loadSkinnedGltf(kAsset);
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

// ---- glTF hand files written by the tests, from the WebXR asset --------------------------------
//
// Each is the asset's file changed the way another tool would have written it (other joint names,
// other units and up axis, mirrored), saved with tinygltf and read back through loadSkinnedGltf.

// glTF matrices are column-major for column vectors; their 16 numbers read row by row are the
// row-vector matrix Imath uses (as the loader does).
Imath::M44d fromGltf(const double* m) {
  return Imath::M44d(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], m[12], m[13], m[14], m[15]);
}

Imath::M44d localMatrix(const tinygltf::Node& node) {
  if (!node.matrix.empty()) return fromGltf(node.matrix.data());
  Imath::M44d scale, rotation, translation;
  if (!node.scale.empty()) scale.setScale(Imath::V3d(node.scale[0], node.scale[1], node.scale[2]));
  if (!node.rotation.empty()) rotation = Imath::Quatd(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized().toMatrix44();
  if (!node.translation.empty()) translation.setTranslation(Imath::V3d(node.translation[0], node.translation[1], node.translation[2]));
  return scale * rotation * translation;
}

void setMatrix(tinygltf::Node& node, const Imath::M44d& m) {
  node.translation.clear();
  node.rotation.clear();
  node.scale.clear();
  node.matrix.assign(&m[0][0], &m[0][0] + 16);
}

class HandFile {
 public:
  HandFile() {
    tinygltf::TinyGLTF reader;
    std::string error, warning;
    EXPECT_TRUE(reader.LoadBinaryFromFile(&model_, &error, &warning, kAsset.string())) << error;
  }

  void rename(const std::map<std::string, std::string>& names) {
    for (tinygltf::Node& node : model_.nodes)
      if (const auto it = names.find(node.name); it != names.end()) node.name = it->second;
  }

  // Re-expresses the whole file in coordinates q = p * inverse(t) (t: the conversion from the new
  // coordinates to the old, a rotation times a uniform scale, or a mirror): every node's local
  // transform, the inverse bind matrices, the positions and the normals, so that the hand is the
  // same hand seen in other units, axes or handedness. With `root`, a new root node carrying t
  // turns it back into the asset's own space, as an exporter converting Z-up centimetres writes it;
  // without, the hand stays in the new coordinates (a mirror makes a left hand).
  void reexpress(const Imath::M44d& t, bool root) {
    const Imath::M44d inverse = t.inverse();
    for (tinygltf::Node& node : model_.nodes) setMatrix(node, t * localMatrix(node) * inverse);
    for (const tinygltf::Mesh& mesh : model_.meshes) {
      for (const tinygltf::Primitive& primitive : mesh.primitives) {
        forEachVec3(primitive.attributes.at("POSITION"), [&](float* v) {
          const Imath::V3d p = Imath::V3d(v[0], v[1], v[2]) * inverse;
          v[0] = float(p.x), v[1] = float(p.y), v[2] = float(p.z);
        }, true);
        forEachVec3(primitive.attributes.at("NORMAL"), [&](float* v) {
          Imath::V3d n;
          inverse.multDirMatrix(Imath::V3d(v[0], v[1], v[2]), n);
          n.normalize();
          v[0] = float(n.x), v[1] = float(n.y), v[2] = float(n.z);
        }, false);
        if (t.determinant() < 0) reverseWinding(primitive.indices);
      }
    }
    const tinygltf::Accessor& matrices = model_.accessors.at(std::size_t(model_.skins.at(0).inverseBindMatrices));
    unsigned char* first = element(matrices, 0);
    const std::size_t stride = 64;
    for (std::size_t i = 0; i < matrices.count; ++i) {
      float raw[16];
      std::memcpy(raw, first + i * stride, sizeof raw);
      double m[16];
      for (int k = 0; k < 16; ++k) m[k] = raw[k];
      const Imath::M44d converted = t * fromGltf(m) * inverse;
      for (int k = 0; k < 16; ++k) raw[k] = float((&converted[0][0])[k]);
      std::memcpy(first + i * stride, raw, sizeof raw);
    }
    if (root) {
      tinygltf::Node node;
      node.name = "Converter";
      setMatrix(node, t);
      tinygltf::Scene& scene = model_.scenes.at(0);
      node.children = scene.nodes;
      model_.nodes.push_back(node);
      scene.nodes = {int(model_.nodes.size()) - 1};
    }
  }

  // A root node scaling everything by `scale` (the file's data unchanged).
  void scaleRoot(const Imath::V3d& scale) {
    tinygltf::Node node;
    node.name = "Squash";
    node.scale = {scale.x, scale.y, scale.z};
    tinygltf::Scene& scene = model_.scenes.at(0);
    node.children = scene.nodes;
    model_.nodes.push_back(node);
    scene.nodes = {int(model_.nodes.size()) - 1};
  }

  void dropSkins() {
    model_.skins.clear();
    for (tinygltf::Node& node : model_.nodes) node.skin = -1;
  }

  // Written into this process's temporary folder, removed when the tests end.
  static std::filesystem::path folder() {
    return std::filesystem::temp_directory_path() / ("hf_hand_rig_test_" + std::to_string(::getpid()));
  }
  std::filesystem::path write(const std::string& name) const {
    const std::filesystem::path dir = folder();
    std::filesystem::create_directories(dir);
    const std::filesystem::path file = dir / name;
    tinygltf::TinyGLTF writer;
    EXPECT_TRUE(writer.WriteGltfSceneToFile(&model_, file.string(), true, true, false, true)) << file;
    return file;
  }

 private:
  unsigned char* element(const tinygltf::Accessor& accessor, std::size_t i) {
    const tinygltf::BufferView& view = model_.bufferViews.at(std::size_t(accessor.bufferView));
    const std::size_t stride = view.byteStride ? view.byteStride : std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(accessor.componentType)) *
                                                                               tinygltf::GetNumComponentsInType(std::uint32_t(accessor.type)));
    return model_.buffers.at(std::size_t(view.buffer)).data.data() + view.byteOffset + accessor.byteOffset + i * stride;
  }

  template <class F>
  void forEachVec3(int index, F f, bool bounds) {
    tinygltf::Accessor& accessor = model_.accessors.at(std::size_t(index));
    ASSERT_EQ(accessor.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
    Imath::Box3d box;
    for (std::size_t i = 0; i < accessor.count; ++i) {
      float v[3];
      std::memcpy(v, element(accessor, i), sizeof v);
      f(v);
      std::memcpy(element(accessor, i), v, sizeof v);
      box.extendBy(Imath::V3d(v[0], v[1], v[2]));
    }
    if (bounds) {
      accessor.minValues = {box.min.x, box.min.y, box.min.z};
      accessor.maxValues = {box.max.x, box.max.y, box.max.z};
    }
  }

  void reverseWinding(int index) {
    const tinygltf::Accessor& accessor = model_.accessors.at(std::size_t(index));
    const std::size_t size = std::size_t(tinygltf::GetComponentSizeInBytes(std::uint32_t(accessor.componentType)));
    for (std::size_t t = 0; t + 2 < accessor.count; t += 3) {
      unsigned char a[4], b[4];
      std::memcpy(a, element(accessor, t + 1), size);
      std::memcpy(b, element(accessor, t + 2), size);
      std::memcpy(element(accessor, t + 1), b, size);
      std::memcpy(element(accessor, t + 2), a, size);
    }
  }

  tinygltf::Model model_;
};

class RemoveHandFiles : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(HandFile::folder(), ec);
  }
};
const auto* const kRemoveHandFiles = ::testing::AddGlobalTestEnvironment(new RemoveHandFiles);

Imath::M44d mirrorX() {
  Imath::M44d m;
  m.setScale(Imath::V3d(-1, 1, 1));
  return m;
}

// Mixamo's names for the asset's joints; its metacarpals have no Mixamo name (they are skinned to
// the hand), so they get names nobody knows.
std::map<std::string, std::string> mixamoNames() {
  std::map<std::string, std::string> names = {{"wrist", "mixamorig:RightHand"}};
  const char* webxr[] = {"index-finger", "middle-finger", "ring-finger", "pinky-finger"};
  const char* mixamo[] = {"Index", "Middle", "Ring", "Pinky"};
  for (int f = 0; f < 4; ++f) {
    const std::string w = webxr[f], m = std::string("mixamorig:RightHand") + mixamo[f];
    names[w + "-metacarpal"] = "palm_" + w;
    names[w + "-phalanx-proximal"] = m + "1";
    names[w + "-phalanx-intermediate"] = m + "2";
    names[w + "-phalanx-distal"] = m + "3";
    names[w + "-tip"] = m + "4";
  }
  names["thumb-metacarpal"] = "mixamorig:RightHandThumb1";
  names["thumb-phalanx-proximal"] = "mixamorig:RightHandThumb2";
  names["thumb-phalanx-distal"] = "mixamorig:RightHandThumb3";
  names["thumb-tip"] = "mixamorig:RightHandThumb4";
  return names;
}

float layoutDistance(const skeleton::HandLayout& a, const skeleton::HandLayout& b) {
  float worst = (a.wrist - b.wrist).length();
  for (int f = 0; f < 5; ++f) {
    for (int k = 0; k < 3; ++k) worst = std::max(worst, (a.knuckles[f][k] - b.knuckles[f][k]).length());
    worst = std::max(worst, (a.tips[f] - b.tips[f]).length());
  }
  return worst;
}

// The asset rigged as the right hand, the skeleton built from its joints, its rest frames, and JLD
// through the same jobs as the renderer.
struct RiggedAsset {
  script::Program program;
  hand::RiggedHand rig = hand::rigSkinnedHand(asset(), Side::Right, skeleton::buildDefaultSkeleton(program));
  skeleton::Skeleton skeleton = buildFromLayout();
  std::vector<float> vertical;
  std::vector<Mat44f> frames = restFrames(skeleton, &vertical);

  skeleton::Skeleton buildFromLayout() const {
    const std::optional<skeleton::HandLayout> layouts[2] = {std::nullopt, rig.layout};
    return skeleton::buildSkeleton(program, layouts);
  }
  jld::JldBinding bind(std::span<const int> ownSegments = {}) const {
    return jld::bindJld(skeleton, Side::Right, jld::jointParameters(skeleton, program), frames, vertical, rig.mesh.positions, ownSegments);
  }
  // The mesh deformed by `binding` at `pose` (empty when a job refuses).
  std::vector<Vec3f> deform(const jld::JldBinding& binding, const anim::Pose& pose) const {
    std::vector<Mat44f> world(skeleton.size());
    std::vector<float> flexion(skeleton.size());
    jld::JldPose p = jld::allocatePose(binding, true);
    std::vector<Vec3f> out(rig.mesh.positions.size());
    std::vector<float> scratch(jld::JldDeformJob::scratchSize(binding));
    const bool ok = skeleton::LocalToWorldJob{&skeleton, &pose, Mat44f(), world, flexion}.Run() &&
                    jld::JldPoseJob{&skeleton, &binding, &pose, world, flexion, &p}.Run() &&
                    jld::JldDeformJob{&binding, &p, rig.mesh.positions, out, scratch}.Run();
    return ok ? out : std::vector<Vec3f>{};
  }
  float worstFromRest(const std::vector<Vec3f>& out) const {
    float worst = out.size() == rig.mesh.positions.size() ? 0.0f : 1e30f;
    for (std::size_t v = 0; v < out.size() && v < rig.mesh.positions.size(); ++v) worst = std::max(worst, (out[v] - rig.mesh.positions[v]).length());
    return worst;
  }
};

// The message of the AssetError loading `file` must throw.
std::string loadError(const std::filesystem::path& file) {
  try {
    hand::loadSkinnedGltf(file);
  } catch (const mesh::AssetError& e) {
    return e.what();
  }
  ADD_FAILURE() << file << " loaded without error";
  return {};
}

std::string rigError(const std::filesystem::path& file, Side side, const skeleton::Skeleton& defaults) {
  try {
    hand::rigSkinnedHand(hand::loadSkinnedGltf(file), side, defaults);
  } catch (const mesh::AssetError& e) {
    return e.what();
  }
  ADD_FAILURE() << file << " rigged without error";
  return {};
}

}  // namespace

TEST(HandRig, WebXrHandMapsEveryJointAndLandsOnItsBindPose) {
  const script::Program program;
  const skeleton::Skeleton defaults = skeleton::buildDefaultSkeleton(program);
  const hand::RiggedHand rig = hand::rigSkinnedHand(asset(), Side::Right, defaults);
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
    const std::optional<hand::StandardJoint> standard = hand::standardJointName(asset().joints[j].name);
    ASSERT_TRUE(standard);
    if (standard->role == hand::RigRole::Metacarpal) continue;  // no joint of ours sits there
    int ours = -1;
    if (standard->role == hand::RigRole::Tip) ours = skeleton.tipOf(Side::Right, standard->finger);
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
  const RiggedAsset a;
  const hand::RiggedHand& rig = a.rig;
  const jld::JldBinding binding = a.bind();
  anim::Pose pose;
  EXPECT_LT(a.worstFromRest(a.deform(binding, pose)), 1e-6f);
  // Flexing the index's middle knuckle moves the index's tip toward the palm (+X) and no other tip.
  pose[{Side::Right, JointKind::Knuckle2, Finger::Index}].flexion = radians(90.0f);
  const std::vector<Vec3f> out = a.deform(binding, pose);
  ASSERT_EQ(out.size(), rig.mesh.positions.size());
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
  HandFile file;
  file.reexpress(mirrorX(), false);
  const std::filesystem::path mirrored = file.write("mirrored.glb");
  const hand::SkinnedHand left = hand::loadSkinnedGltf(mirrored);
  ASSERT_EQ(left.joints.size(), 25u);
  const hand::RiggedHand rigLeft = hand::rigSkinnedHand(left, Side::Left, defaults);
  const hand::RiggedHand rigRight = hand::rigSkinnedHand(asset(), Side::Right, defaults);
  // The same vertices, mirrored through the actor's X = 0, on the left hand.
  ASSERT_EQ(rigLeft.mesh.positions.size(), rigRight.mesh.positions.size());
  float worstVertex = 0;
  for (std::size_t v = 0; v < rigLeft.mesh.positions.size(); ++v) {
    const Vec3f r = rigRight.mesh.positions[v];
    worstVertex = std::max(worstVertex, (rigLeft.mesh.positions[v] - Vec3f(-r.x, r.y, r.z)).length());
  }
  EXPECT_LT(worstVertex, 1e-5f);
  // Declared RIGHT, it is refused as the left hand it is.
  EXPECT_NE(rigError(mirrored, Side::Right, defaults).find("is a left hand (the handedness of its palm frame) but is declared RIGHT"), std::string::npos);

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

TEST(HandRig, AMixamoNamedFileRigsLikeTheWebXrFile) {
  const skeleton::Skeleton defaults = skeleton::buildDefaultSkeleton(script::Program{});
  HandFile file;
  file.rename(mixamoNames());
  const hand::SkinnedHand mixamo = hand::loadSkinnedGltf(file.write("mixamo.glb"));
  EXPECT_EQ(mixamo.joints.at(0).name, "mixamorig:RightHand");
  const hand::RiggedHand rig = hand::rigSkinnedHand(mixamo, Side::Right, defaults);
  const hand::RiggedHand plain = hand::rigSkinnedHand(asset(), Side::Right, defaults);
  EXPECT_LT(layoutDistance(rig.layout, plain.layout), 1e-6f);
  // Every joint stands for the same joint of ours; the metacarpals, unnamed in Mixamo, for the wrist.
  ASSERT_EQ(rig.skeletonJointOf.size(), plain.skeletonJointOf.size());
  for (std::size_t j = 0; j < rig.skeletonJointOf.size(); ++j) EXPECT_EQ(rig.skeletonJointOf[j], plain.skeletonJointOf[j]) << mixamo.joints[j].name;
  EXPECT_EQ(rig.vertexJoints, plain.vertexJoints);
  // Mixamo names say their side: the same file declared LEFT is a right hand.
  EXPECT_THROW(hand::rigSkinnedHand(mixamo, Side::Left, defaults), mesh::AssetError);
}

TEST(HandRig, AZUpCentimetreFileIsPlacedFromItsNodeTransforms) {
  const skeleton::Skeleton defaults = skeleton::buildDefaultSkeleton(script::Program{});
  // Data in centimetres with +Z up, as a DCC exports it; the root node converts to glTF's metres, +Y up.
  Imath::M44d zUpToYUp;
  zUpToYUp.setAxisAngle(Imath::V3d(1, 0, 0), -M_PI / 2);  // +Z onto +Y
  Imath::M44d centimetres;
  centimetres.setScale(0.01);
  HandFile file;
  file.reexpress(centimetres * zUpToYUp, true);
  const hand::SkinnedHand converted = hand::loadSkinnedGltf(file.write("zup_cm.glb"));
  // The joints' frames are in centimetres now (a uniform scale of 0.01), and still the same hand.
  EXPECT_NEAR(Vec3f(converted.joints.at(3).bindWorld[0][0], converted.joints[3].bindWorld[0][1], converted.joints[3].bindWorld[0][2]).length(), 0.01f, 1e-6f);
  const hand::RiggedHand rig = hand::rigSkinnedHand(converted, Side::Right, defaults);
  const hand::RiggedHand plain = hand::rigSkinnedHand(asset(), Side::Right, defaults);
  EXPECT_LT(layoutDistance(rig.layout, plain.layout), 1e-6f);
  float worst = 0;
  for (std::size_t v = 0; v < rig.mesh.positions.size(); ++v) worst = std::max(worst, (rig.mesh.positions[v] - plain.mesh.positions[v]).length());
  EXPECT_LT(worst, 1e-6f);
}

TEST(HandRig, ErrorsInWrittenFilesNameWhatIsWrong) {
  const skeleton::Skeleton defaults = skeleton::buildDefaultSkeleton(script::Program{});
  {  // No skin.
    HandFile file;
    file.dropSkins();
    const std::string message = loadError(file.write("noskin.glb"));
    EXPECT_NE(message.find("has no skin"), std::string::npos) << message;
  }
  {  // A joint the skeleton needs, renamed away: named, with what the file has.
    HandFile file;
    file.rename({{"index-finger-phalanx-intermediate", "Bone.012"}});
    const std::string message = rigError(file.write("renamed.glb"), Side::Right, defaults);
    EXPECT_NE(message.find("has no joint for RIGHT.INDEX.KNUCKLES2"), std::string::npos) << message;
    EXPECT_NE(message.find("'Bone.012'"), std::string::npos) << message;
  }
  {  // Non-uniform scale above the joints.
    HandFile file;
    file.scaleRoot(Imath::V3d(1, 2, 1));
    const std::string message = loadError(file.write("squashed.glb"));
    EXPECT_NE(message.find("non-uniform scale in the joint chain at node"), std::string::npos) << message;
  }
  // The right hand declared LEFT (the asset's own file).
  EXPECT_NE(rigError(kAsset, Side::Left, defaults).find("is a right hand (the handedness of its palm frame) but is declared LEFT"), std::string::npos);
}

TEST(HandRig, RigMapNamesCustomJointsAndMissingTipsAreExtrapolated) {
  const skeleton::Skeleton defaults = skeleton::buildDefaultSkeleton(script::Program{});
  hand::SkinnedHand custom = asset();
  for (hand::SkinJoint& j : custom.joints) {
    if (j.name == "index-finger-phalanx-intermediate") j.name = "Bone.012";
    if (j.name == "pinky-finger-tip") j.name = "pinky_end";  // not a name we know: no tip
  }
  const std::vector<hand::RigMapping> mappings = {{{Side::Right, JointKind::Knuckle2, Finger::Index}, "Bone.012"}};
  const hand::RiggedHand rig = hand::rigSkinnedHand(custom, Side::Right, defaults, mappings);
  const hand::RiggedHand plain = hand::rigSkinnedHand(asset(), Side::Right, defaults);
  // The mapped joint lands where the standard name put it, and its vertices follow it.
  EXPECT_LT((rig.layout.knuckles[static_cast<int>(Finger::Index)][1] - plain.layout.knuckles[static_cast<int>(Finger::Index)][1]).length(), 1e-6f);
  for (std::size_t j = 0; j < custom.joints.size(); ++j) {
    if (custom.joints[j].name == "Bone.012") {
      EXPECT_EQ(rig.skeletonJointOf[j], "RIGHT.INDEX.KNUCKLES2");
      EXPECT_EQ(rig.fingerOf[j], static_cast<int>(Finger::Index));
    }
  }
  // The pinky's tip: one last-bone length past its KNUCKLES3, said in a message.
  const Vec3f k2 = rig.layout.knuckles[static_cast<int>(Finger::Pinky)][1], k3 = rig.layout.knuckles[static_cast<int>(Finger::Pinky)][2];
  EXPECT_LT((rig.layout.tips[static_cast<int>(Finger::Pinky)] - (k3 + (k3 - k2))).length(), 1e-6f);
  bool said = false;
  for (const std::string& m : rig.messages) said = said || m.find("no tip joint for the PINKY") != std::string::npos;
  EXPECT_TRUE(said);
  // A RIG MAP naming a node the skin does not have.
  const std::vector<hand::RigMapping> wrong = {{{Side::Right, JointKind::Knuckle1, Finger::Ring}, "Bone.999"}};
  try {
    hand::rigSkinnedHand(asset(), Side::Right, defaults, wrong);
    FAIL() << "expected an AssetError";
  } catch (const mesh::AssetError& e) {
    EXPECT_NE(std::string(e.what()).find("has no skin joint named 'Bone.999' (RIG MAP RIGHT.RING.KNUCKLES1)"), std::string::npos) << e.what();
  }
  // RIG MAP for the other side is not this hand's business.
  const std::vector<hand::RigMapping> otherSide = {{{Side::Left, JointKind::Knuckle1, Finger::Ring}, "Bone.999"}};
  EXPECT_NO_THROW(hand::rigSkinnedHand(asset(), Side::Right, defaults, otherSide));
}

TEST(HandRig, TheFilesNormalsTurnWithTheHandUnderJld) {
  // The renderer's path for a glTF hand under JLD: normals recomputed from the deformed mesh (seams
  // welded), then the file's own normals carried through (mesh::NormalTransferJob).
  const RiggedAsset a;
  const mesh::TriangleMesh& mesh = a.rig.mesh;
  // The arm raised: the whole hand moves rigidly.
  anim::Pose pose;
  pose[{Side::Right, JointKind::Shoulder, Finger::Index}].flexion = radians(90.0f);
  const std::vector<Vec3f> out = a.deform(a.bind(), pose);
  ASSERT_EQ(out.size(), mesh.positions.size());
  std::vector<Mat44f> raised(a.skeleton.size());
  ASSERT_TRUE((skeleton::LocalToWorldJob{&a.skeleton, &pose, Mat44f(), raised, {}}.Run()));

  const mesh::VertexTriangles adjacency = mesh::buildVertexTriangles(mesh.positions, mesh.indices, mesh.normals);
  std::vector<Vec3f> faces(mesh.triangleCount()), restComputed = mesh.normals, normals = mesh.normals;
  ASSERT_TRUE((mesh::VertexNormalsJob{mesh.positions, mesh.indices, &adjacency, faces, restComputed}.Run()));
  ASSERT_TRUE((mesh::VertexNormalsJob{out, mesh.indices, &adjacency, faces, normals}.Run()));
  const std::vector<std::uint32_t> neighbours = mesh::normalTransferNeighbours(mesh.positions, mesh.indices);
  const std::vector<Vec3f> coordinates = mesh::normalTransferCoordinates(mesh.positions, neighbours, restComputed, mesh.normals);
  ASSERT_TRUE((mesh::NormalTransferJob{out, neighbours, coordinates, normals}.Run()));
  const auto wrist = static_cast<std::size_t>(a.skeleton.find("RIGHT.WRIST"));
  const Mat44f motion = a.frames[wrist].inverse() * raised[wrist];
  float worstRecomputed = 0, worst = 0;
  for (std::size_t v = 0; v < out.size(); ++v) {
    Vec3f expected, facet;
    motion.multDirMatrix(mesh.normals[v], expected);
    motion.multDirMatrix(restComputed[v], facet);
    worst = std::max(worst, (normals[v] - expected).length());
    worstRecomputed = std::max(worstRecomputed, (facet - expected).length());
  }
  EXPECT_GT(worstRecomputed, 0.1f);  // the coarse asset's facets are far from its own normals...
  EXPECT_LT(worst, 1e-3f);           // ...which come through the motion intact
}

TEST(HandRig, JldBindsEachVertexToTheFingerOfItsLargestWeight) {
  const RiggedAsset a;
  const hand::RiggedHand& rig = a.rig;
  const skeleton::Skeleton& skeleton = a.skeleton;
  // Every joint's finger from its name; the wrist has none.
  ASSERT_EQ(rig.fingerOf.size(), asset().joints.size());
  for (std::size_t j = 0; j < rig.fingerOf.size(); ++j) {
    const std::optional<hand::StandardJoint> standard = hand::standardJointName(asset().joints[j].name);
    ASSERT_TRUE(standard);
    EXPECT_EQ(rig.fingerOf[j], standard->role == hand::RigRole::Wrist ? -1 : static_cast<int>(standard->finger)) << asset().joints[j].name;
  }
  const jld::SegmentSet set = jld::handSegments(skeleton, Side::Right);
  const std::vector<int> own = jld::segmentsOfLargestWeight(skeleton, Side::Right, rig);
  ASSERT_EQ(own.size(), rig.mesh.positions.size());
  // A segment's finger: the finger of the KNUCKLES1 at or after its proximal end (its metacarpal's
  // distal joint, or one of its phalanges' joints).
  auto fingerOfSegment = [&](int s) {
    const jld::Segment& seg = set.segments[static_cast<std::size_t>(s)];
    for (int f = 0; f < 5; ++f)
      for (JointKind k : {JointKind::Knuckle1, JointKind::Knuckle2, JointKind::Knuckle3})
        if (skeleton.jointOf({Side::Right, k, static_cast<Finger>(f)}) == seg.distal ||
            (k != JointKind::Knuckle1 && skeleton.jointOf({Side::Right, k, static_cast<Finger>(f)}) == seg.proximal) ||
            (seg.endsAtTip && skeleton.tipOf(Side::Right, static_cast<Finger>(f)) == seg.distal))
          return f;
    return -1;
  };
  std::size_t hinted = 0, differ = 0;
  const jld::JldBinding nearest = a.bind();
  const jld::JldBinding binding = a.bind(own);
  for (std::size_t v = 0; v < own.size(); ++v) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < 4; ++k)
      if (rig.vertexWeights[v][k] > rig.vertexWeights[v][best]) best = k;
    const int finger = rig.fingerOf[rig.vertexJoints[v][best]];
    if (finger < 0) {
      EXPECT_EQ(own[v], -1) << v;
      continue;
    }
    ++hinted;
    ASSERT_GE(own[v], 0) << v;
    EXPECT_EQ(fingerOfSegment(own[v]), finger) << v;
    // The binding's primary influence is that segment.
    EXPECT_EQ(binding.influences[binding.offsets[v]].segment, own[v]) << v;
    differ += nearest.influences[nearest.offsets[v]].segment != own[v];
  }
  EXPECT_GT(hinted, own.size() / 2);
  EXPECT_GT(differ, 0u);  // the file's word changes some vertices' finger (the webbing, the thumb's base)
  std::cout << differ << " of " << own.size() << " vertices bound to another segment than the nearest\n";
  // Still the identity at rest.
  EXPECT_LT(a.worstFromRest(a.deform(binding, anim::Pose{})), 1e-6f);
  // Hints out of range, or of the wrong size, are the nearest segment.
  const std::vector<int> wild(own.size(), 9999), shortHints(3, 0);
  const jld::JldBinding wildBinding = a.bind(wild), shortBinding = a.bind(shortHints);
  for (std::size_t v = 0; v < own.size(); ++v) {
    EXPECT_EQ(wildBinding.influences[wildBinding.offsets[v]].segment, nearest.influences[nearest.offsets[v]].segment) << v;
    EXPECT_EQ(shortBinding.influences[shortBinding.offsets[v]].segment, nearest.influences[nearest.offsets[v]].segment) << v;
  }
  // Unweighted vertices take the nearest segment.
  hand::RiggedHand unweighted = rig;
  unweighted.unweightedVertices = {0, 5};
  const std::vector<int> some = jld::segmentsOfLargestWeight(skeleton, Side::Right, unweighted);
  EXPECT_EQ(some[0], -1);
  EXPECT_EQ(some[5], -1);
}

// The mean edge length of a mesh: a glTF hand's resolution, for the landmark checks' tolerance.
double meanEdge(const mesh::TriangleMesh& mesh) {
  double sum = 0;
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3)
    for (int e = 0; e < 3; ++e) sum += (mesh.positions[mesh.indices[t + e]] - mesh.positions[mesh.indices[t + (e + 1) % 3]]).length();
  return sum / static_cast<double>(mesh.indices.size());
}

// Landmarks on a glTF hand (hand/landmarks.h): found on the WebXR hand's skin around its own joints,
// every one on its side, none on a phalanx without skin; the mirrored file rigged as the left hand
// has them on the same vertices.
TEST(HandRig, TheWebXrHandHasEveryLandmarkOnItsSideAndTheMirroredOneTheSame) {
  const RiggedAsset a;
  const std::vector<hand::Landmark> right = hand::placeLandmarks(a.rig.mesh, a.skeleton, Side::Right);
  const double edge = meanEdge(a.rig.mesh);
  EXPECT_GT(edge, 0.002);  // a coarse mesh: 1360 vertices
  EXPECT_LT(edge, 0.01);
  EXPECT_EQ(hand::landmark_checks::expectLandmarksOnTheirSides(right, a.rig.mesh, a.skeleton, Side::Right, edge, "WebXR RIGHT"), 0);
  // The fingertip pad is near the fingertip joint, on its palmar side.
  const Vec3f indexTip = a.rig.layout.tips[static_cast<int>(Finger::Index)];
  EXPECT_LT((a.rig.mesh.positions[static_cast<std::size_t>(hand::findLandmark(right, "INDEX_TIP"))] - indexTip).length(), 0.015f);

  const script::Program program;
  HandFile file;
  file.reexpress(mirrorX(), false);
  const hand::RiggedHand rigLeft = hand::rigSkinnedHand(hand::loadSkinnedGltf(file.write("landmarks_mirrored.glb")), Side::Left,
                                                          skeleton::buildDefaultSkeleton(program));
  const std::optional<skeleton::HandLayout> layouts[2] = {rigLeft.layout, std::nullopt};
  const skeleton::Skeleton skeleton = skeleton::buildSkeleton(program, layouts);
  const std::vector<hand::Landmark> left = hand::placeLandmarks(rigLeft.mesh, skeleton, Side::Left);
  EXPECT_EQ(hand::landmark_checks::expectLandmarksOnTheirSides(left, rigLeft.mesh, skeleton, Side::Left, edge, "WebXR LEFT"), 0);
  ASSERT_EQ(left.size(), right.size());
  for (std::size_t i = 0; i < left.size(); ++i) EXPECT_EQ(left[i].vertex, right[i].vertex) << left[i].name;
}
