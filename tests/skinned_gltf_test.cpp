// Tests of the skinned glTF loader (issue 6): the real WebXR generic hand, small skinned files
// written here (valid and broken), and the joint-name mapping.
#include "hand/skinned_gltf.h"

#include <Imath/ImathBox.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace hf::hand {
namespace {

namespace fs = std::filesystem;
using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

const fs::path kWebXrHand = fs::path(HF_SOURCE_DIR) / "scenes/webxr-generic-hand/right.glb";

Vec3f origin(const Mat44f& m) { return Vec3f(m[3][0], m[3][1], m[3][2]); }

// ---------------------------------------------------------------------------------------------
// The real asset

class WebXrHandTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { hand_ = new SkinnedHand(loadSkinnedGltf(kWebXrHand)); }
  static void TearDownTestSuite() {
    delete hand_;
    hand_ = nullptr;
  }
  static const SkinnedHand& hand() { return *hand_; }
  static int find(std::string_view name) {
    for (std::size_t i = 0; i < hand_->joints.size(); ++i) {
      if (hand_->joints[i].name == name) return int(i);
    }
    return -1;
  }
  static SkinnedHand* hand_;
};
SkinnedHand* WebXrHandTest::hand_ = nullptr;

TEST_F(WebXrHandTest, Has25RecognisedJoints) {
  ASSERT_EQ(hand().joints.size(), 25u);
  std::map<std::pair<int, int>, int> seen;  // (role, finger) -> count
  for (const SkinJoint& joint : hand().joints) {
    const auto standard = standardJointName(joint.name);
    ASSERT_TRUE(standard.has_value()) << joint.name;
    EXPECT_FALSE(standard->side.has_value()) << joint.name;  // WebXR names carry no side
    const int finger = standard->role == RigRole::Wrist ? -1 : int(standard->finger);
    ++seen[{int(standard->role), finger}];
  }
  EXPECT_EQ(seen.size(), 25u) << "every joint means something different";
  EXPECT_EQ((seen[{int(RigRole::Wrist), -1}]), 1);
  for (int f = 0; f < 5; ++f) {
    EXPECT_EQ((seen[{int(RigRole::Tip), f}]), 1);
    EXPECT_EQ((seen[{int(RigRole::Knuckle1), f}]), 1);
    EXPECT_EQ((seen[{int(RigRole::Metacarpal), f}]), f == 0 ? 0 : 1);
  }
}

TEST_F(WebXrHandTest, NodeHierarchyIsFlatAndStandardHierarchyChainsTheFingers) {
  // The file parents every joint to a non-joint "Armature" node: no joint has a joint ancestor.
  for (const SkinJoint& joint : hand().joints) EXPECT_EQ(joint.parent, -1) << joint.name;

  const std::vector<int> parents = standardParents(hand().joints);
  ASSERT_EQ(parents.size(), 25u);
  const int wrist = find("wrist");
  ASSERT_GE(wrist, 0);
  EXPECT_EQ(parents[std::size_t(wrist)], -1);
  auto expectChain = [&](const std::vector<std::string>& chain) {
    int expectedParent = wrist;
    for (const std::string& name : chain) {
      const int j = find(name);
      ASSERT_GE(j, 0) << name;
      EXPECT_EQ(parents[std::size_t(j)], expectedParent) << name;
      expectedParent = j;
    }
  };
  expectChain({"thumb-metacarpal", "thumb-phalanx-proximal", "thumb-phalanx-distal", "thumb-tip"});
  for (const char* f : {"index", "middle", "ring", "pinky"}) {
    const std::string p = std::string(f) + "-finger-";
    expectChain({p + "metacarpal", p + "phalanx-proximal", p + "phalanx-intermediate", p + "phalanx-distal",
                 p + "tip"});
  }
}

TEST_F(WebXrHandTest, WeightsAndJointIndicesAreValid) {
  const SkinnedHand& h = hand();
  ASSERT_FALSE(h.mesh.positions.empty());
  ASSERT_GT(h.mesh.triangleCount(), 0u);
  EXPECT_EQ(h.mesh.normals.size(), h.mesh.positions.size());
  ASSERT_EQ(h.vertexJoints.size(), h.mesh.positions.size());
  ASSERT_EQ(h.vertexWeights.size(), h.mesh.positions.size());
  for (std::uint32_t i : h.mesh.indices) ASSERT_LT(i, h.mesh.positions.size());
  for (const Vec3f& n : h.mesh.normals) EXPECT_NEAR(n.length(), 1.0f, 1e-4f);
  for (std::size_t v = 0; v < h.mesh.positions.size(); ++v) {
    float sum = 0;
    for (int k = 0; k < 4; ++k) {
      EXPECT_LT(h.vertexJoints[v][std::size_t(k)], h.joints.size());
      EXPECT_GE(h.vertexWeights[v][std::size_t(k)], 0.0f);
      sum += h.vertexWeights[v][std::size_t(k)];
    }
    EXPECT_NEAR(sum, 1.0f, 1e-5f) << "vertex " << v;
  }
  EXPECT_TRUE(h.unweightedVertices.empty());
  EXPECT_FLOAT_EQ(h.mesh.material.baseColor.x, 0.5f);
  EXPECT_FALSE(h.mesh.material.baseColorTexture);  // the asset has UVs but no texture
  ASSERT_EQ(h.mesh.uvs.size(), h.mesh.positions.size());
  for (const Vec2f& uv : h.mesh.uvs) EXPECT_TRUE(std::isfinite(uv.x) && std::isfinite(uv.y));
  for (const std::string& m : h.messages) std::cout << "message: " << m << "\n";
}

TEST_F(WebXrHandTest, BindPoseIsConsistentAndPlausible) {
  const SkinnedHand& h = hand();
  for (const SkinJoint& joint : h.joints) {
    EXPECT_FALSE(hasNonUniformScale(joint.bindWorld)) << joint.name;
    // bindWorld = inverse(inverseBind) * meshWorld, and so bindWorld * inverseBind = meshWorld.
    const Mat44f expected = joint.inverseBind.inverse() * h.meshWorld;
    const Mat44f product = joint.bindWorld * joint.inverseBind;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        EXPECT_NEAR(joint.bindWorld[r][c], expected[r][c], 1e-5f) << joint.name << " [" << r << "][" << c << "]";
        EXPECT_NEAR(product[r][c], h.meshWorld[r][c], 1e-5f) << joint.name;
      }
    }
  }
  const int wrist = find("wrist"), middleTip = find("middle-finger-tip"), indexMcp = find("index-finger-phalanx-proximal");
  ASSERT_GE(wrist, 0);
  ASSERT_GE(middleTip, 0);
  ASSERT_GE(indexMcp, 0);
  const float wristToTip = (origin(h.joints[std::size_t(middleTip)].bindWorld) - origin(h.joints[std::size_t(wrist)].bindWorld)).length();
  EXPECT_GT(wristToTip, 0.12f);
  EXPECT_LT(wristToTip, 0.25f);
  // Every vertex lies within a hand's reach of the wrist.
  Imath::Box3f box;
  for (const Vec3f& p : h.mesh.positions) box.extendBy(p);
  EXPECT_LT((box.max - box.min).length(), 0.4f);

  // Findings for the report: units, scale, how the bind pose relates to the node pose.
  float worstBindVsNode = 0, scale = 0;
  for (const SkinJoint& joint : h.joints) {
    worstBindVsNode = std::max(worstBindVsNode, (origin(joint.bindWorld) - origin(joint.nodeWorld)).length());
    scale = std::max(scale, Vec3f(joint.bindWorld[0][0], joint.bindWorld[0][1], joint.bindWorld[0][2]).length());
  }
  std::cout << "webxr right.glb: " << h.mesh.positions.size() << " vertices, " << h.mesh.triangleCount()
            << " triangles; bbox " << box.min << " .. " << box.max << " (size " << (box.max - box.min) << ")\n"
            << "  wrist " << origin(h.joints[std::size_t(wrist)].bindWorld) << ", middle tip "
            << origin(h.joints[std::size_t(middleTip)].bindWorld) << ", wrist to middle tip " << wristToTip << " m\n"
            << "  index MCP " << origin(h.joints[std::size_t(indexMcp)].bindWorld) << "; joint frame scale " << scale
            << "; bind vs node pose max offset " << worstBindVsNode << " m\n"
            << "  meshWorld identity: " << (h.meshWorld == Mat44f() ? "yes" : "no") << "\n";
}

// ---------------------------------------------------------------------------------------------
// Small files written here: two joints (wrist -> index MCP, a chain), one skinned triangle.

struct SmallSkin {
  bool skin = true;
  int skins = 1;
  bool weights = true;
  bool inverseBind = true;
  std::uint8_t jointOfVertex2 = 1;
  float weightOfVertex0 = 1.0f;
  std::array<float, 3> jointScale{1, 1, 1};        // node scale of joint 1
  std::array<float, 3> inverseBindScale{1, 1, 1};  // scale in joint 1's inverse bind matrix
  std::array<float, 4> vertex1Weights{0.25f, 0.25f, 0, 0};  // renormalised to 0.5 0.5
};

std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t n = std::uint32_t(bytes[i]) << 16 | (i + 1 < bytes.size() ? std::uint32_t(bytes[i + 1]) << 8 : 0) |
                            (i + 2 < bytes.size() ? std::uint32_t(bytes[i + 2]) : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[n & 63] : '=';
  }
  return out;
}

template <typename T>
void append(std::vector<unsigned char>& bytes, const T& value) {
  const auto* p = reinterpret_cast<const unsigned char*>(&value);
  bytes.insert(bytes.end(), p, p + sizeof value);
}

std::string writeSmallSkin(const SmallSkin& s) {
  std::vector<unsigned char> b;
  const float positions[9] = {0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0};
  for (float v : positions) append(b, v);  // 0: 36 bytes
  for (int i = 0; i < 3; ++i) {            // 36: normals +Z
    append(b, 0.0f);
    append(b, 0.0f);
    append(b, 1.0f);
  }
  const std::uint8_t joints[12] = {0, 0, 0, 0, 0, 1, 0, 0, s.jointOfVertex2, 0, 0, 0};  // 72
  for (std::uint8_t j : joints) append(b, j);
  const float weights[12] = {s.weightOfVertex0, 0, 0, 0, s.vertex1Weights[0], s.vertex1Weights[1],
                             s.vertex1Weights[2], s.vertex1Weights[3], 1, 0, 0, 0};  // 84
  for (float w : weights) append(b, w);
  // 132: inverse bind matrices, column-major: joint 0 identity, joint 1 = inverse of a translation
  // by (0, 0.1, 0), with the test's scale in front.
  const float identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  for (float v : identity) append(b, v);
  const auto& k = s.inverseBindScale;
  const float second[16] = {k[0], 0, 0, 0, 0, k[1], 0, 0, 0, 0, k[2], 0, 0, -0.1f * k[1], 0, 1};
  for (float v : second) append(b, v);
  EXPECT_EQ(b.size(), 260u);

  std::ostringstream j;
  j << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,2]}],)";
  j << R"("nodes":[{"name":"wrist","children":[1]},)";
  j << R"({"name":"index-finger-phalanx-proximal","translation":[0,0.1,0],"scale":[)" << s.jointScale[0] << ","
    << s.jointScale[1] << "," << s.jointScale[2] << "]},";
  j << R"({"name":"hand","mesh":0)" << (s.skin ? R"(,"skin":0)" : "") << "}],";
  j << R"("meshes":[{"name":"tri","primitives":[{"attributes":{"POSITION":0,"NORMAL":1,"JOINTS_0":2)"
    << (s.weights ? R"(,"WEIGHTS_0":3)" : "") << "}}]}],";
  if (s.skin) {
    j << R"("skins":[)";
    for (int i = 0; i < s.skins; ++i) {
      j << (i ? "," : "") << R"({"joints":[0,1])" << (s.inverseBind ? R"(,"inverseBindMatrices":4)" : "") << "}";
    }
    j << "],";
  }
  j << R"("accessors":[)"
    << R"({"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[0.1,0.1,0]},)"
    << R"({"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"},)"
    << R"({"bufferView":2,"componentType":5121,"count":3,"type":"VEC4"},)"
    << R"({"bufferView":3,"componentType":5126,"count":3,"type":"VEC4"},)"
    << R"({"bufferView":4,"componentType":5126,"count":2,"type":"MAT4"}],)";
  j << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":36},)"
    << R"({"buffer":0,"byteOffset":72,"byteLength":12},{"buffer":0,"byteOffset":84,"byteLength":48},)"
    << R"({"buffer":0,"byteOffset":132,"byteLength":128}],)";
  j << R"("buffers":[{"byteLength":260,"uri":"data:application/octet-stream;base64,)" << base64(b) << R"("}]})";
  return j.str();
}

class SmallSkinTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("hf_skinned_gltf_test_" + std::to_string(::getpid()) + "_" + std::string(info->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path write(const SmallSkin& s) {
    const fs::path file = dir_ / "hand.gltf";
    std::ofstream(file) << writeSmallSkin(s);
    return file;
  }
  // The message of the AssetError loading `s` must throw; it must start with the path.
  std::string error(const SmallSkin& s) {
    const fs::path file = write(s);
    try {
      loadSkinnedGltf(file);
    } catch (const mesh::AssetError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(file.string() + ": ", 0), 0u) << message;
      return message;
    }
    ADD_FAILURE() << "loaded without error";
    return {};
  }
  fs::path dir_;
};

#define EXPECT_CONTAINS(haystack, needle)                                                                          \
  do {                                                                                                             \
    const std::string hfHaystack = (haystack);                                                                     \
    EXPECT_NE(hfHaystack.find(needle), std::string::npos) << "\"" << hfHaystack << "\" lacks \"" << (needle) << "\""; \
  } while (false)

TEST_F(SmallSkinTest, LoadsAValidFile) {
  const SkinnedHand h = loadSkinnedGltf(write(SmallSkin{}));
  ASSERT_EQ(h.joints.size(), 2u);
  EXPECT_EQ(h.joints[0].name, "wrist");
  EXPECT_EQ(h.joints[0].parent, -1);
  EXPECT_EQ(h.joints[1].parent, 0);  // a real chain in the node hierarchy
  EXPECT_EQ(h.joints[1].node, 1);
  EXPECT_NEAR((origin(h.joints[1].bindWorld) - Vec3f(0, 0.1f, 0)).length(), 0.0f, 1e-6f);
  EXPECT_NEAR((origin(h.joints[1].nodeWorld) - Vec3f(0, 0.1f, 0)).length(), 0.0f, 1e-6f);
  ASSERT_EQ(h.mesh.positions.size(), 3u);
  EXPECT_EQ(h.mesh.indices, (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ(h.mesh.normals.size(), 3u);
  EXPECT_EQ(h.vertexJoints[1], (std::array<std::uint16_t, 4>{0, 1, 0, 0}));
  EXPECT_FLOAT_EQ(h.vertexWeights[1][0], 0.5f);
  EXPECT_FLOAT_EQ(h.vertexWeights[1][1], 0.5f);
  EXPECT_TRUE(h.unweightedVertices.empty());
  EXPECT_TRUE(h.messages.empty());
}

TEST_F(SmallSkinTest, ZeroWeightsGoToJointZero) {
  SmallSkin s;
  s.jointOfVertex2 = 1;
  s.vertex1Weights = {0, 0, 0, 0};
  const SkinnedHand h = loadSkinnedGltf(write(s));
  EXPECT_EQ(h.unweightedVertices, (std::vector<std::uint32_t>{1}));
  EXPECT_EQ(h.vertexJoints[1], (std::array<std::uint16_t, 4>{0, 0, 0, 0}));
  EXPECT_EQ(h.vertexWeights[1], (std::array<float, 4>{1, 0, 0, 0}));
}

// glTF 2.0 makes inverseBindMatrices optional and the loader would then take the node pose as
// the bind pose; Debian 12's tinygltf (2.7) refuses such a skin while parsing. The user gets that as
// one clear AssetError naming the file (if a newer tinygltf accepts the file, this test fails and
// the node-pose path in skinned_gltf.cpp becomes testable).
TEST_F(SmallSkinTest, NoInverseBindMatricesIsAClearError) {
  SmallSkin s;
  s.inverseBind = false;
  const std::filesystem::path file = write(s);
  try {
    loadSkinnedGltf(file);
    FAIL() << "expected an mesh::AssetError";
  } catch (const mesh::AssetError& e) {
    EXPECT_CONTAINS(e.what(), file.string());
    EXPECT_CONTAINS(e.what(), "inverseBindMatrices");
  }
}

TEST_F(SmallSkinTest, NoSkin) {
  SmallSkin s;
  s.skin = false;
  EXPECT_CONTAINS(error(s), "has no skin: a HAND file must be a skinned mesh (glTF skins)");
}

TEST_F(SmallSkinTest, TwoSkins) {
  SmallSkin s;
  s.skins = 2;
  EXPECT_CONTAINS(error(s), "has 2 skins; a HAND file must have one");
}

TEST_F(SmallSkinTest, MissingWeights) {
  SmallSkin s;
  s.weights = false;
  EXPECT_CONTAINS(error(s), "has no WEIGHTS_0 attribute");
}

TEST_F(SmallSkinTest, JointIndexOutOfRange) {
  SmallSkin s;
  s.jointOfVertex2 = 2;
  EXPECT_CONTAINS(error(s), "vertex 2 has a joint index out of range (the skin has 2 joints)");
}

TEST_F(SmallSkinTest, NonUniformScaleInAJoint) {
  SmallSkin s;
  s.inverseBindScale = {1, 0.5f, 1};  // the bind frame is stretched 2x along y
  EXPECT_CONTAINS(error(s), "non-uniform scale in the joint chain at node 'index-finger-phalanx-proximal'");
  // (A node's own scale would matter only without inverseBindMatrices, which this tinygltf refuses:
  // see NoInverseBindMatricesIsAClearError.)
  SmallSkin v;  // with inverse bind matrices the bind pose comes from them, not from the node
  v.jointScale = {1, 1, 1.5f};
  EXPECT_NO_THROW(loadSkinnedGltf(write(v)));
  SmallSkin u;  // uniform scale is fine
  u.inverseBindScale = {2, 2, 2};
  EXPECT_NO_THROW(loadSkinnedGltf(write(u)));
}

TEST_F(SmallSkinTest, SingularInverseBindMatrix) {
  SmallSkin s;
  s.inverseBindScale = {1, 0, 1};
  EXPECT_CONTAINS(error(s), "inverse bind matrix 1 (node 1 'index-finger-phalanx-proximal') is singular");
}

TEST_F(SmallSkinTest, NanWeight) {
  SmallSkin s;
  s.weightOfVertex0 = std::numeric_limits<float>::quiet_NaN();
  EXPECT_CONTAINS(error(s), "vertex 0 has a NaN or infinite weight");
  SmallSkin t;
  t.weightOfVertex0 = -1.0f;
  EXPECT_CONTAINS(error(t), "vertex 0 has a negative weight");
}

TEST(NonUniformScale, Detects) {
  Mat44f m;
  EXPECT_FALSE(hasNonUniformScale(m));
  m.setScale(Vec3f(0.01f));  // centimetres
  EXPECT_FALSE(hasNonUniformScale(m));
  Mat44f r;
  r.setEulerAngles(Vec3f(0.3f, -1.1f, 2.0f));
  EXPECT_FALSE(hasNonUniformScale(m * r));
  Mat44f t;
  t.setTranslation(Vec3f(5, 6, 7));
  EXPECT_FALSE(hasNonUniformScale(m * r * t));
  Mat44f mirror;
  mirror.setScale(Vec3f(-1, 1, 1));
  EXPECT_FALSE(hasNonUniformScale(mirror * r));
  Mat44f slightly;
  slightly.setScale(Vec3f(1, 1.0005f, 1));
  EXPECT_FALSE(hasNonUniformScale(slightly * r));
  Mat44f stretched;
  stretched.setScale(Vec3f(1, 1.01f, 1));
  EXPECT_TRUE(hasNonUniformScale(stretched * r));
  EXPECT_TRUE(hasNonUniformScale(r * stretched));
  Mat44f shear;
  shear.setShear(Vec3f(0.2f, 0, 0));
  EXPECT_TRUE(hasNonUniformScale(shear));
  Mat44f zero;
  zero.setScale(Vec3f(0));
  EXPECT_TRUE(hasNonUniformScale(zero));
}

// ---------------------------------------------------------------------------------------------
// Names

TEST(StandardJointName, WebXr) {
  struct Case {
    const char* name;
    RigRole role;
    Finger finger;
  };
  const Case cases[] = {
      {"wrist", RigRole::Wrist, Finger::Index},
      {"thumb-metacarpal", RigRole::Knuckle1, Finger::Thumb},
      {"thumb-phalanx-proximal", RigRole::Knuckle2, Finger::Thumb},
      {"thumb-phalanx-distal", RigRole::Knuckle3, Finger::Thumb},
      {"thumb-tip", RigRole::Tip, Finger::Thumb},
      {"index-finger-metacarpal", RigRole::Metacarpal, Finger::Index},
      {"index-finger-phalanx-proximal", RigRole::Knuckle1, Finger::Index},
      {"index-finger-phalanx-intermediate", RigRole::Knuckle2, Finger::Index},
      {"index-finger-phalanx-distal", RigRole::Knuckle3, Finger::Index},
      {"index-finger-tip", RigRole::Tip, Finger::Index},
      {"Middle-Finger-Phalanx-Proximal", RigRole::Knuckle1, Finger::Middle},
      {"ring-finger-phalanx-intermediate", RigRole::Knuckle2, Finger::Ring},
      {"PINKY-FINGER-TIP", RigRole::Tip, Finger::Pinky},
      {"pinky-finger-metacarpal", RigRole::Metacarpal, Finger::Pinky},
  };
  for (const Case& c : cases) {
    const auto joint = standardJointName(c.name);
    ASSERT_TRUE(joint.has_value()) << c.name;
    EXPECT_EQ(joint->role, c.role) << c.name;
    if (c.role != RigRole::Wrist) {
      EXPECT_EQ(joint->finger, c.finger) << c.name;
    }
    EXPECT_FALSE(joint->side.has_value()) << c.name;
  }
  EXPECT_EQ(scriptJoint(*standardJointName("index-finger-phalanx-proximal"), Side::Left),
            (JointRef{Side::Left, JointKind::Knuckle1, Finger::Index}));
  EXPECT_EQ(scriptJoint(*standardJointName("thumb-metacarpal"), Side::Right),
            (JointRef{Side::Right, JointKind::Knuckle1, Finger::Thumb}));
  EXPECT_EQ(scriptJoint(*standardJointName("wrist"), Side::Right), (JointRef{Side::Right, JointKind::Wrist, Finger::Index}));
  EXPECT_FALSE(scriptJoint(*standardJointName("index-finger-metacarpal"), Side::Right).has_value());
  EXPECT_FALSE(scriptJoint(*standardJointName("index-finger-tip"), Side::Right).has_value());
}

TEST(StandardJointName, Mixamo) {
  struct Case {
    const char* name;
    RigRole role;
    Finger finger;
    Side side;
  };
  const Case cases[] = {
      {"mixamorig:RightHand", RigRole::Wrist, Finger::Index, Side::Right},
      {"mixamorig:LeftHand", RigRole::Wrist, Finger::Index, Side::Left},
      {"mixamorig:RightHandThumb1", RigRole::Knuckle1, Finger::Thumb, Side::Right},
      {"mixamorig:RightHandThumb2", RigRole::Knuckle2, Finger::Thumb, Side::Right},
      {"mixamorig:RightHandThumb3", RigRole::Knuckle3, Finger::Thumb, Side::Right},
      {"mixamorig:RightHandThumb4", RigRole::Tip, Finger::Thumb, Side::Right},
      {"mixamorig:RightHandIndex1", RigRole::Knuckle1, Finger::Index, Side::Right},
      {"mixamorig:RightHandIndex2", RigRole::Knuckle2, Finger::Index, Side::Right},
      {"mixamorig:RightHandIndex3", RigRole::Knuckle3, Finger::Index, Side::Right},
      {"mixamorig:RightHandIndex4", RigRole::Tip, Finger::Index, Side::Right},
      {"mixamorig:LeftHandMiddle2", RigRole::Knuckle2, Finger::Middle, Side::Left},
      {"MIXAMORIG:lefthandring3", RigRole::Knuckle3, Finger::Ring, Side::Left},
      {"mixamorig:LeftHandPinky1", RigRole::Knuckle1, Finger::Pinky, Side::Left},
      {"mixamorig1:LeftHandPinky4", RigRole::Tip, Finger::Pinky, Side::Left},
      {"mixamorig_RightHandIndex1", RigRole::Knuckle1, Finger::Index, Side::Right},
      {"RightHandIndex1", RigRole::Knuckle1, Finger::Index, Side::Right},
  };
  for (const Case& c : cases) {
    const auto joint = standardJointName(c.name);
    ASSERT_TRUE(joint.has_value()) << c.name;
    EXPECT_EQ(joint->role, c.role) << c.name;
    if (c.role != RigRole::Wrist) {
      EXPECT_EQ(joint->finger, c.finger) << c.name;
    }
    EXPECT_EQ(joint->side, c.side) << c.name;
  }
  // The name's side wins over the default.
  EXPECT_EQ(scriptJoint(*standardJointName("mixamorig:LeftHandIndex2"), Side::Right),
            (JointRef{Side::Left, JointKind::Knuckle2, Finger::Index}));
}

TEST(StandardJointName, UnknownNames) {
  for (const char* name : {"", "Armature", "r_handMeshNode", "thumb-phalanx-intermediate", "index-finger",
                           "index-finger-", "wrist2", "index-finger-phalanx-proximal.001", "mixamorig:RightHandIndex5",
                           "mixamorig:RightHandIndex0", "mixamorig:RightHandIndex", "mixamorig:RightArm",
                           "mixamorig:RightHandIndex12", "mixamorigRightHand", "Bone.012", "toe-tip"}) {
    EXPECT_FALSE(standardJointName(name).has_value()) << name;
  }
}

TEST(StandardParents, MixamoFingersHangFromTheWristAndSidesStayApart) {
  std::vector<SkinJoint> joints;
  for (const char* name : {"mixamorig:RightHand", "mixamorig:RightHandIndex1", "mixamorig:RightHandIndex2",
                           "mixamorig:LeftHand", "mixamorig:LeftHandIndex1", "mixamorig:RightHandThumb1", "Bone"}) {
    SkinJoint joint;
    joint.name = name;
    joints.push_back(joint);
  }
  EXPECT_EQ(standardParents(joints), (std::vector<int>{-1, 0, 1, -1, 3, 0, -1}));
}

}  // namespace
}  // namespace hf::hand
