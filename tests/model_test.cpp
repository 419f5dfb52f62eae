// Tests of the model stage: the glTF loader (valid files written here, then every kind of broken
// one) and the built-in primitives.
#include "mesh/gltf_loader.h"
#include "mesh/primitives.h"

// Declarations only: the implementation lives in Debian's libtinygltf, which hf_model links. We
// use its writer to produce valid files, and build broken ones by hand.
#include <tiny_gltf.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace hf::mesh {
namespace {

namespace fs = std::filesystem;

constexpr float kEps = 1e-5f;

// ---------------------------------------------------------------------------------------------
// Helpers

// A fresh directory per test (and per process, so parallel builds do not collide).
class ModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    std::replace(name.begin(), name.end(), '/', '_');  // parameterised tests are named Suite/Test/Param
    dir_ = fs::temp_directory_path() / ("hf_model_test_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path path(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

void writeBytes(const fs::path& file, const std::vector<unsigned char>& bytes) {
  std::ofstream out(file, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << file;
}

void writeText(const fs::path& file, const std::string& text) {
  writeBytes(file, std::vector<unsigned char>(text.begin(), text.end()));
}

std::vector<unsigned char> readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Loads a file that must be rejected and returns the message, which must name the file.
std::string loadError(const fs::path& file) {
  try {
    loadGltf(file);
  } catch (const AssetError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(file.string()), std::string::npos) << "message does not name the file: " << message;
    return message;
  }
  ADD_FAILURE() << file << " loaded without error";
  return {};
}

// Evaluates `haystack` once (it is often a loadError() call).
#define EXPECT_CONTAINS(haystack, needle)                                                                  \
  do {                                                                                                     \
    const std::string hfHaystack = (haystack);                                                            \
    EXPECT_NE(hfHaystack.find(needle), std::string::npos) << "\"" << hfHaystack << "\" lacks \"" << (needle) << "\""; \
  } while (false)

void expectNear(const Vec3f& actual, const Vec3f& expected, float tolerance = kEps) {
  EXPECT_NEAR(actual.x, expected.x, tolerance) << "actual " << actual << " expected " << expected;
  EXPECT_NEAR(actual.y, expected.y, tolerance) << "actual " << actual << " expected " << expected;
  EXPECT_NEAR(actual.z, expected.z, tolerance) << "actual " << actual << " expected " << expected;
}

Vec3f triangleNormal(const TriangleMesh& mesh, std::size_t triangle) {
  const Vec3f& a = mesh.positions[mesh.indices[3 * triangle]];
  const Vec3f& b = mesh.positions[mesh.indices[3 * triangle + 1]];
  const Vec3f& c = mesh.positions[mesh.indices[3 * triangle + 2]];
  return (b - a) % (c - a);  // counter-clockwise winding: points to the front
}

// Sum of the signed tetrahedra against the origin: the enclosed volume, positive when every
// triangle winds counter-clockwise seen from outside.
double signedVolume(const TriangleMesh& mesh) {
  double volume = 0.0;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    const Vec3d a(mesh.positions[mesh.indices[3 * t]]), b(mesh.positions[mesh.indices[3 * t + 1]]),
        c(mesh.positions[mesh.indices[3 * t + 2]]);
    volume += (a ^ (b % c)) / 6.0;
  }
  return volume;
}

// Closed and consistently oriented: with vertices welded by position, every directed edge appears
// exactly once and its reverse exactly once (so every edge is shared by exactly two triangles).
void expectClosedAndOriented(const TriangleMesh& mesh) {
  std::map<std::tuple<float, float, float>, int> weld;
  std::vector<int> id(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3f& p = mesh.positions[i];
    id[i] = weld.emplace(std::make_tuple(p.x, p.y, p.z), int(weld.size())).first->second;
  }
  std::map<std::pair<int, int>, int> directed;
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int from = id[mesh.indices[3 * t + k]], to = id[mesh.indices[3 * t + (k + 1) % 3]];
      ASSERT_NE(from, to) << "degenerate edge in triangle " << t;
      ++directed[{from, to}];
    }
  }
  for (const auto& [edge, count] : directed) {
    EXPECT_EQ(count, 1) << "edge " << edge.first << "->" << edge.second << " used " << count << " times";
    const auto reverse = directed.find({edge.second, edge.first});
    EXPECT_TRUE(reverse != directed.end() && reverse->second == 1)
        << "edge " << edge.first << "->" << edge.second << " has no single opposite: the mesh is open or misoriented";
  }
}

// Every index in range, and (when present) one unit normal per position.
void expectWellFormed(const TriangleMesh& mesh) {
  EXPECT_EQ(mesh.indices.size() % 3, 0u);
  for (std::uint32_t i : mesh.indices) ASSERT_LT(i, mesh.positions.size());
  if (!mesh.normals.empty()) {
    ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
    for (const Vec3f& n : mesh.normals) EXPECT_NEAR(n.length(), 1.0f, 1e-5f);
  }
}

// Builds glTF models for tinygltf's writer: all data goes to buffer 0.
class GltfBuilder {
 public:
  GltfBuilder() {
    model_.asset.version = "2.0";
    model_.buffers.emplace_back();
  }

  tinygltf::Model& model() { return model_; }

  // Appends bytes (4-byte aligned) as a new bufferView; returns its index.
  int addView(const void* bytes, std::size_t size, std::size_t stride = 0) {
    std::vector<unsigned char>& data = model_.buffers[0].data;
    while (data.size() % 4 != 0) data.push_back(0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = size;
    view.byteStride = stride;
    const auto* first = static_cast<const unsigned char*>(bytes);
    data.insert(data.end(), first, first + size);
    model_.bufferViews.push_back(view);
    return int(model_.bufferViews.size()) - 1;
  }

  int addAccessor(int view, int componentType, int type, std::size_t count, std::size_t byteOffset = 0) {
    tinygltf::Accessor accessor;
    accessor.bufferView = view;
    accessor.componentType = componentType;
    accessor.type = type;
    accessor.count = count;
    accessor.byteOffset = byteOffset;
    model_.accessors.push_back(accessor);
    return int(model_.accessors.size()) - 1;
  }

  int addVec3(const std::vector<Vec3f>& values) {
    static_assert(sizeof(Vec3f) == 3 * sizeof(float));
    return addAccessor(addView(values.data(), values.size() * sizeof(Vec3f)), TINYGLTF_COMPONENT_TYPE_FLOAT,
                       TINYGLTF_TYPE_VEC3, values.size());
  }

  template <class Index>
  int addIndices(const std::vector<Index>& values, int componentType) {
    return addAccessor(addView(values.data(), values.size() * sizeof(Index)), componentType, TINYGLTF_TYPE_SCALAR,
                       values.size());
  }

  int addMesh(const std::string& name = "") {
    tinygltf::Mesh mesh;
    mesh.name = name;
    model_.meshes.push_back(mesh);
    return int(model_.meshes.size()) - 1;
  }

  void addPrimitive(int mesh, std::map<std::string, int> attributes, int indices = -1, int material = -1,
                    int mode = TINYGLTF_MODE_TRIANGLES) {
    tinygltf::Primitive primitive;
    primitive.attributes = std::move(attributes);
    primitive.indices = indices;
    primitive.material = material;
    primitive.mode = mode;
    model_.meshes[std::size_t(mesh)].primitives.push_back(primitive);
  }

  int addMaterial(std::vector<double> baseColor, double metallic, double roughness) {
    tinygltf::Material material;
    material.pbrMetallicRoughness.baseColorFactor = std::move(baseColor);
    material.pbrMetallicRoughness.metallicFactor = metallic;
    material.pbrMetallicRoughness.roughnessFactor = roughness;
    model_.materials.push_back(material);
    return int(model_.materials.size()) - 1;
  }

  int addNode(tinygltf::Node node) {
    model_.nodes.push_back(std::move(node));
    return int(model_.nodes.size()) - 1;
  }

  void setScene(std::vector<int> roots) {
    tinygltf::Scene scene;
    scene.nodes = std::move(roots);
    model_.scenes = {scene};
    model_.defaultScene = 0;
  }

  // .glb (binary) or .gltf with the buffer embedded as a data URI.
  void write(const fs::path& file, bool binary) const {
    tinygltf::TinyGLTF writer;
    ASSERT_TRUE(writer.WriteGltfSceneToFile(&model_, file.string(), true, true, false, binary)) << file;
  }

 private:
  tinygltf::Model model_;
};

tinygltf::Node meshNode(int mesh) {
  tinygltf::Node node;
  node.mesh = mesh;
  return node;
}

// The triangle (1,0,0) (0,1,0) (0,0,1), counter-clockwise around its normal (1,1,1)/sqrt(3).
const std::vector<Vec3f> kTriangle{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
const Vec3f kTriangleNormal = Vec3f(1, 1, 1).normalized();

// One indexed triangle with normals, instanced by `node` (whose mesh is set here).
GltfBuilder triangleModel(tinygltf::Node node = {}) {
  GltfBuilder b;
  const int mesh = b.addMesh("Triangle");
  b.addPrimitive(mesh,
                 {{"POSITION", b.addVec3(kTriangle)}, {"NORMAL", b.addVec3(std::vector<Vec3f>(3, kTriangleNormal))}},
                 b.addIndices(std::vector<std::uint16_t>{0, 1, 2}, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT));
  node.mesh = mesh;
  b.setScene({b.addNode(node)});
  return b;
}

// Hand-made .glb: JSON chunk padded with spaces, BIN chunk (if any) with zeros, as the spec says.
std::vector<unsigned char> makeGlb(std::string json, std::vector<unsigned char> bin) {
  while (json.size() % 4 != 0) json.push_back(' ');
  while (bin.size() % 4 != 0) bin.push_back(0);
  std::vector<unsigned char> out;
  auto put32 = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back((unsigned char)(v >> (8 * i)));
  };
  const std::uint32_t length = std::uint32_t(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size()));
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  put32(2);
  put32(length);
  put32(std::uint32_t(json.size()));
  put32(0x4E4F534A);  // "JSON"
  out.insert(out.end(), json.begin(), json.end());
  if (!bin.empty()) {
    put32(std::uint32_t(bin.size()));
    put32(0x004E4942);  // "BIN\0"
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

template <class T>
void append(std::vector<unsigned char>& bytes, std::initializer_list<T> values) {
  for (const T& v : values) {
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));
    bytes.insert(bytes.end(), raw, raw + sizeof(T));
  }
}

// The binary part of the hand-written triangle: 3 positions at byte 0, 3 normals at 36, u16
// indices 0 1 2 at 72 (6 bytes, padded to 80).
std::vector<unsigned char> triangleBin(float firstX = 1.0f, float firstNormalX = 0.0f) {
  std::vector<unsigned char> bin;
  append<float>(bin, {firstX, 0, 0, 0, 1, 0, 0, 0, 1});
  append<float>(bin, {firstNormalX, 0, 1, 0, 0, 1, 0, 0, 1});
  append<std::uint16_t>(bin, {0, 1, 2, 0});
  return bin;
}

// Its JSON, meant to be broken one piece at a time with replaced().
const std::string kTriangleJson = R"({
  "asset": {"version": "2.0"},
  "scene": 0,
  "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0}],
  "meshes": [{"name": "Tri", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2}]}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
    {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
    {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}],
  "bufferViews": [
    {"buffer": 0, "byteOffset": 0, "byteLength": 36},
    {"buffer": 0, "byteOffset": 36, "byteLength": 36},
    {"buffer": 0, "byteOffset": 72, "byteLength": 6}],
  "buffers": [{"byteLength": 80}]
})";

// `text` with the one occurrence of `from` replaced; fails the test if there is none, so that a
// broken-file test cannot silently test the valid file.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "\"" << from << "\" not in the JSON";
  if (at == std::string::npos) return text;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "\"" << from << "\" is ambiguous";
  return text.replace(at, from.size(), to);
}

// ---------------------------------------------------------------------------------------------
// Valid files

class GltfFormatTest : public ModelTest, public ::testing::WithParamInterface<bool> {
 protected:
  bool binary() const { return GetParam(); }
  fs::path file(const std::string& stem) const { return path(stem + (binary() ? ".glb" : ".gltf")); }
};

INSTANTIATE_TEST_SUITE_P(BinaryAndText, GltfFormatTest, ::testing::Bool(),
                         [](const auto& test) { return test.param ? "glb" : "gltf"; });

// translation (1,2,3), 90 degrees about +Z, scale (2,3,4): p' = T(R(S p)).
tinygltf::Node trsNode() {
  tinygltf::Node node;
  node.translation = {1, 2, 3};
  const double s = std::sqrt(0.5);
  node.rotation = {0, 0, s, s};  // glTF order x y z w
  node.scale = {2, 3, 4};
  return node;
}

void expectTrsTriangle(const Model& model) {
  ASSERT_EQ(model.meshes.size(), 1u);
  const TriangleMesh& mesh = model.meshes[0];
  expectWellFormed(mesh);
  EXPECT_EQ(mesh.name, "Triangle");
  ASSERT_EQ(mesh.positions.size(), 3u);
  // Worked by hand: (1,0,0) -S-> (2,0,0) -R-> (0,2,0) -T-> (1,4,3), and so on.
  expectNear(mesh.positions[0], Vec3f(1, 4, 3));
  expectNear(mesh.positions[1], Vec3f(-2, 2, 3));
  expectNear(mesh.positions[2], Vec3f(1, 2, 7));
  // Normals take the inverse transpose: R S^-1 n = R (1/2, 1/3, 1/4) = (-1/3, 1/2, 1/4).
  const Vec3f expectedNormal = Vec3f(-1.0f / 3, 0.5f, 0.25f).normalized();
  ASSERT_EQ(mesh.normals.size(), 3u);
  for (const Vec3f& n : mesh.normals) expectNear(n, expectedNormal);
  // ...which is still perpendicular to the transformed triangle and on its front side.
  expectNear(triangleNormal(mesh, 0).normalized(), expectedNormal);
  EXPECT_EQ(mesh.indices, (std::vector<std::uint32_t>{0, 1, 2}));
}

TEST_P(GltfFormatTest, NodeTranslationRotationScaleMovesPositionsAndNormals) {
  triangleModel(trsNode()).write(file("trs"), binary());
  expectTrsTriangle(loadGltf(file("trs")));
}

TEST_P(GltfFormatTest, NodeMatrixIsColumnMajor) {
  // The same T * R * S as above, as glTF stores it: column by column, translation last.
  tinygltf::Node node;
  node.matrix = {0, 2, 0, 0, /**/ -3, 0, 0, 0, /**/ 0, 0, 4, 0, /**/ 1, 2, 3, 1};
  triangleModel(node).write(file("matrix"), binary());
  expectTrsTriangle(loadGltf(file("matrix")));
}

TEST_P(GltfFormatTest, TwoLevelHierarchyAppliesParentAfterChild) {
  GltfBuilder b = triangleModel();  // node 0 instances the triangle untransformed; unused below
  tinygltf::Node child = meshNode(0);
  child.translation = {0, 0, 1};
  child.scale = {2, 2, 2};
  tinygltf::Node parent = meshNode(0);
  parent.translation = {10, 0, 0};
  const double s = std::sqrt(0.5);
  parent.rotation = {0, s, 0, s};  // 90 degrees about +Y: x -> -z, z -> x
  parent.children = {b.addNode(child)};
  b.setScene({b.addNode(parent)});
  b.write(file("hierarchy"), binary());

  const Model model = loadGltf(file("hierarchy"));
  ASSERT_EQ(model.meshes.size(), 2u);  // parent first (depth first, pre-order), then child
  const TriangleMesh& atParent = model.meshes[0];
  expectNear(atParent.positions[0], Vec3f(10, 0, -1));
  expectNear(atParent.positions[1], Vec3f(10, 1, 0));
  expectNear(atParent.positions[2], Vec3f(11, 0, 0));
  const TriangleMesh& atChild = model.meshes[1];
  // (1,0,0) -child-> (2,0,1) -parent rotation-> (1,0,-2) -parent translation-> (11,0,-2).
  expectNear(atChild.positions[0], Vec3f(11, 0, -2));
  expectNear(atChild.positions[1], Vec3f(11, 2, 0));
  expectNear(atChild.positions[2], Vec3f(13, 0, 0));
  const Vec3f rotatedNormal = Vec3f(1, 1, -1).normalized();
  for (const TriangleMesh* mesh : {&atParent, &atChild}) {
    for (const Vec3f& n : mesh->normals) expectNear(n, rotatedNormal);
    expectNear(triangleNormal(*mesh, 0).normalized(), rotatedNormal);
  }
}

TEST_P(GltfFormatTest, EveryIndexTypeAndNonIndexed) {
  const std::vector<Vec3f> quad{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  GltfBuilder b;
  const int mesh = b.addMesh("Quads");
  const int positions = b.addVec3(quad);
  b.addPrimitive(mesh, {{"POSITION", positions}},
                 b.addIndices(std::vector<std::uint8_t>{0, 1, 2, 0, 2, 3}, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE));
  b.addPrimitive(mesh, {{"POSITION", positions}},
                 b.addIndices(std::vector<std::uint16_t>{3, 0, 2, 2, 0, 1}, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT));
  b.addPrimitive(mesh, {{"POSITION", positions}},
                 b.addIndices(std::vector<std::uint32_t>{1, 2, 3, 3, 0, 1}, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT));
  b.addPrimitive(mesh, {{"POSITION", b.addVec3({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 0, 0}, {1, 1, 0}, {0, 1, 0}})}});
  b.setScene({b.addNode(meshNode(mesh))});
  b.write(file("indices"), binary());

  const Model model = loadGltf(file("indices"));
  ASSERT_EQ(model.meshes.size(), 4u);
  EXPECT_EQ(model.meshes[0].indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(model.meshes[1].indices, (std::vector<std::uint32_t>{3, 0, 2, 2, 0, 1}));
  EXPECT_EQ(model.meshes[2].indices, (std::vector<std::uint32_t>{1, 2, 3, 3, 0, 1}));
  EXPECT_EQ(model.meshes[3].indices, (std::vector<std::uint32_t>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(model.meshes[3].positions.size(), 6u);
  for (const TriangleMesh& m : model.meshes) {
    expectWellFormed(m);
    EXPECT_TRUE(m.normals.empty());  // none in the file, none invented
    EXPECT_EQ(m.name, "Quads");
    for (std::size_t t = 0; t < m.triangleCount(); ++t) expectNear(triangleNormal(m, t), Vec3f(0, 0, 1));
  }
  expectNear(model.meshes[0].positions[2], Vec3f(1, 1, 0));
}

TEST_P(GltfFormatTest, EachPrimitiveKeepsItsMaterial) {
  GltfBuilder b;
  const int mesh = b.addMesh();
  const int positions = b.addVec3(kTriangle);
  const int shiny = b.addMaterial({0.2, 0.4, 0.6, 1.0}, 0.3, 0.7);
  const int plain = b.addMaterial({1, 1, 1, 1}, 1, 1);  // glTF's defaults: the writer leaves them out
  const int outOfRange = b.addMaterial({2.0, -1.0, 0.5, 1.0}, 1.5, -0.5);
  b.addPrimitive(mesh, {{"POSITION", positions}}, -1, shiny);
  b.addPrimitive(mesh, {{"POSITION", positions}}, -1, plain);
  b.addPrimitive(mesh, {{"POSITION", positions}}, -1, -1);
  b.addPrimitive(mesh, {{"POSITION", positions}}, -1, outOfRange);
  b.setScene({b.addNode(meshNode(mesh))});
  b.write(file("materials"), binary());

  const Model model = loadGltf(file("materials"));
  ASSERT_EQ(model.meshes.size(), 4u);
  EXPECT_EQ(model.meshes[0].name, "mesh 0");  // unnamed glTF mesh
  const Material& m0 = model.meshes[0].material;
  EXPECT_FLOAT_EQ(m0.baseColor.x, 0.2f);
  EXPECT_FLOAT_EQ(m0.baseColor.y, 0.4f);
  EXPECT_FLOAT_EQ(m0.baseColor.z, 0.6f);
  EXPECT_FLOAT_EQ(m0.metallic, 0.3f);
  EXPECT_FLOAT_EQ(m0.roughness, 0.7f);
  const Material& m1 = model.meshes[1].material;
  EXPECT_EQ(m1.baseColor, Color3f(1, 1, 1));
  EXPECT_EQ(m1.metallic, 1.0f);
  EXPECT_EQ(m1.roughness, 1.0f);
  const Material m2 = model.meshes[2].material;
  const Material ours;
  EXPECT_EQ(m2.baseColor, ours.baseColor);
  EXPECT_EQ(m2.metallic, ours.metallic);
  EXPECT_EQ(m2.roughness, ours.roughness);
  const Material& m3 = model.meshes[3].material;  // clamped to [0, 1]
  EXPECT_EQ(m3.baseColor, Color3f(1.0f, 0.0f, 0.5f));
  EXPECT_EQ(m3.metallic, 1.0f);
  EXPECT_EQ(m3.roughness, 0.0f);
}

TEST_P(GltfFormatTest, InterleavedStridedAccessors) {
  // position, normal, position, normal... 24 bytes per vertex, with some garbage in between to
  // make sure the stride is honoured rather than assumed.
  std::vector<float> interleaved;
  for (const Vec3f& p : kTriangle) {
    interleaved.insert(interleaved.end(), {p.x, p.y, p.z, 0.0f, 0.0f, 1.0f, 99.0f, 99.0f});
  }
  GltfBuilder b;
  const int view = b.addView(interleaved.data(), interleaved.size() * sizeof(float), 32);
  const int positions = b.addAccessor(view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 3, 0);
  const int normals = b.addAccessor(view, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, 3, 12);
  const int mesh = b.addMesh("Interleaved");
  b.addPrimitive(mesh, {{"POSITION", positions}, {"NORMAL", normals}});
  b.setScene({b.addNode(meshNode(mesh))});
  b.write(file("strided"), binary());

  const Model model = loadGltf(file("strided"));
  ASSERT_EQ(model.meshes.size(), 1u);
  const TriangleMesh& mesh0 = model.meshes[0];
  ASSERT_EQ(mesh0.positions.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    expectNear(mesh0.positions[i], kTriangle[i]);
    expectNear(mesh0.normals[i], Vec3f(0, 0, 1));
  }
}

TEST_P(GltfFormatTest, StripsAndFansBecomeCounterClockwiseTriangles) {
  // A square in the XY plane facing +Z, as a strip (zig-zag) and as a fan.
  GltfBuilder b;
  const int mesh = b.addMesh();
  b.addPrimitive(mesh, {{"POSITION", b.addVec3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}})}}, -1, -1,
                 TINYGLTF_MODE_TRIANGLE_STRIP);
  b.addPrimitive(mesh, {{"POSITION", b.addVec3({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}})}}, -1, -1,
                 TINYGLTF_MODE_TRIANGLE_FAN);
  b.setScene({b.addNode(meshNode(mesh))});
  b.write(file("strip"), binary());

  const Model model = loadGltf(file("strip"));
  ASSERT_EQ(model.meshes.size(), 2u);
  EXPECT_EQ(model.meshes[0].indices, (std::vector<std::uint32_t>{0, 1, 2, 1, 3, 2}));
  EXPECT_EQ(model.meshes[1].indices, (std::vector<std::uint32_t>{1, 2, 0, 2, 3, 0}));
  for (const TriangleMesh& m : model.meshes) {
    for (std::size_t t = 0; t < m.triangleCount(); ++t) expectNear(triangleNormal(m, t), Vec3f(0, 0, 1));
  }
}

TEST_P(GltfFormatTest, PointsAndLinesAreSkipped) {
  GltfBuilder b;
  const int mesh = b.addMesh("Mixed");
  const int positions = b.addVec3(kTriangle);
  b.addPrimitive(mesh, {{"POSITION", positions}}, -1, -1, TINYGLTF_MODE_POINTS);
  b.addPrimitive(mesh, {{"POSITION", positions}}, -1, -1, TINYGLTF_MODE_LINE_STRIP);
  b.addPrimitive(mesh, {{"POSITION", positions}}, -1, -1, TINYGLTF_MODE_TRIANGLES);
  b.setScene({b.addNode(meshNode(mesh))});
  b.write(file("mixed"), binary());
  const Model model = loadGltf(file("mixed"));
  ASSERT_EQ(model.meshes.size(), 1u);
  EXPECT_EQ(model.meshes[0].triangleCount(), 1u);
}

TEST_P(GltfFormatTest, MirroringNodeKeepsFrontFacesCounterClockwise) {
  tinygltf::Node node;
  node.scale = {-1, 1, 1};
  triangleModel(node).write(file("mirror"), binary());
  const Model model = loadGltf(file("mirror"));
  ASSERT_EQ(model.meshes.size(), 1u);
  const TriangleMesh& mesh = model.meshes[0];
  expectNear(mesh.positions[0], Vec3f(-1, 0, 0));
  const Vec3f mirroredNormal = Vec3f(-1, 1, 1).normalized();
  expectNear(mesh.normals[0], mirroredNormal);
  // The winding was swapped, so the geometric normal agrees with the shading normal.
  expectNear(triangleNormal(mesh, 0).normalized(), mirroredNormal);
  EXPECT_EQ(mesh.indices, (std::vector<std::uint32_t>{0, 2, 1}));
}

TEST_P(GltfFormatTest, SingularNodeTransforms) {
  // Flattened onto z = 0 (a node scaled to zero to hide it, say): the normals become the flat
  // triangle's +Z, as the limit of ever thinner scales would give, where inverse() would fail.
  tinygltf::Node flat;
  flat.scale = {1, 1, 0};
  triangleModel(flat).write(file("flat"), binary());
  const Model flattened = loadGltf(file("flat"));
  ASSERT_EQ(flattened.meshes.size(), 1u);
  expectNear(flattened.meshes[0].positions[2], Vec3f(0, 0, 0));
  ASSERT_EQ(flattened.meshes[0].normals.size(), 3u);
  expectNear(flattened.meshes[0].normals[0], Vec3f(0, 0, 1));

  // Collapsed onto a line: no normal direction is left, so none is invented.
  tinygltf::Node line;
  line.scale = {1, 0, 0};
  triangleModel(line).write(file("line"), binary());
  const Model collapsed = loadGltf(file("line"));
  ASSERT_EQ(collapsed.meshes.size(), 1u);
  expectNear(collapsed.meshes[0].positions[1], Vec3f(0, 0, 0));
  EXPECT_TRUE(collapsed.meshes[0].normals.empty());
}

TEST_F(ModelTest, TextGltfWithExternalBuffer) {
  // embedBuffers = false: tinygltf writes ext.bin next to ext.gltf, found relative to the file.
  GltfBuilder b = triangleModel(trsNode());
  tinygltf::TinyGLTF writer;
  ASSERT_TRUE(writer.WriteGltfSceneToFile(&b.model(), path("ext.gltf").string(), false, false, true, false));
  ASSERT_TRUE(fs::exists(path("ext.bin")));
  expectTrsTriangle(loadGltf(path("ext.gltf")));

  fs::remove(path("ext.bin"));
  EXPECT_CONTAINS(loadError(path("ext.gltf")), "ext.bin");
}

TEST_F(ModelTest, BinaryContentWinsOverTheFileName) {
  triangleModel(trsNode()).write(path("really-binary.gltf"), true);
  expectTrsTriangle(loadGltf(path("really-binary.gltf")));
}

TEST_F(ModelTest, DefaultModeIsTriangles) {
  writeBytes(path("tri.glb"), makeGlb(kTriangleJson, triangleBin()));
  const Model model = loadGltf(path("tri.glb"));
  ASSERT_EQ(model.meshes.size(), 1u);
  EXPECT_EQ(model.meshes[0].name, "Tri");
  EXPECT_EQ(model.meshes[0].triangleCount(), 1u);
  expectNear(model.meshes[0].normals[1], Vec3f(0, 0, 1));
}

TEST_F(ModelTest, SceneSelection) {
  // Node 0 moves its triangle by +10 in x, node 1 by +20; node 2 is a child of node 1.
  const std::string nodes = R"("nodes": [{"mesh": 0, "translation": [10, 0, 0]},
      {"mesh": 0, "translation": [20, 0, 0], "children": [2]}, {"mesh": 0, "translation": [0, 5, 0]}])";
  const std::string twoScenes = replaced(replaced(kTriangleJson, R"("nodes": [{"mesh": 0}])", nodes),
                                         R"("scenes": [{"nodes": [0]}])", R"("scenes": [{"nodes": [0]}, {"nodes": [1]}])");
  auto firstX = [&](const std::string& name, const std::string& json) {
    writeBytes(path(name), makeGlb(json, triangleBin()));
    const Model model = loadGltf(path(name));
    std::vector<float> xs;
    for (const TriangleMesh& m : model.meshes) xs.push_back(m.positions[0].x + m.positions[0].y);
    return xs;
  };
  EXPECT_EQ(firstX("scene1.glb", replaced(twoScenes, R"("scene": 0)", R"("scene": 1)")),
            (std::vector<float>{21, 26}));
  EXPECT_EQ(firstX("noDefault.glb", replaced(twoScenes, R"("scene": 0,)", "")), (std::vector<float>{11}));
  // No scenes at all: every root node (0 and 1, but not 2, which is 1's child).
  const std::string noScenes =
      replaced(replaced(twoScenes, R"("scene": 0,)", ""), R"("scenes": [{"nodes": [0]}, {"nodes": [1]}],)", "");
  EXPECT_EQ(firstX("noScenes.glb", noScenes), (std::vector<float>{11, 21, 26}));
}

TEST_F(ModelTest, WebXrGenericHand) {
  const fs::path file = fs::path(HF_SOURCE_DIR) / "scenes/webxr-generic-hand/right.glb";
  const Model model = loadGltf(file);
  ASSERT_EQ(model.meshes.size(), 1u);
  const TriangleMesh& hand = model.meshes[0];
  expectWellFormed(hand);
  EXPECT_EQ(hand.positions.size(), 1360u);
  EXPECT_EQ(hand.normals.size(), 1360u);
  EXPECT_GT(hand.triangleCount(), 1000u);

  // A real hand in metres: every side between a few centimetres and about 25 cm.
  const Imath::Box3f box = bounds(model);
  ASSERT_FALSE(box.isEmpty());
  const Vec3f size = box.size();
  for (float side : {size.x, size.y, size.z}) {
    EXPECT_GT(side, 0.03f);
    EXPECT_LT(side, 0.25f);
  }
  EXPECT_GT(std::max({size.x, size.y, size.z}), 0.15f);  // wrist to fingertip
  // glTF's defaults would be 1 / 1; the file has its own factors.
  EXPECT_LT(hand.material.metallic, 1.0f);
  EXPECT_LT(hand.material.roughness, 1.0f);

  // Most shading normals agree with the geometric normals of their triangles (outward skin).
  std::size_t agreeing = 0;
  for (std::size_t t = 0; t < hand.triangleCount(); ++t) {
    const Vec3f n = hand.normals[hand.indices[3 * t]] + hand.normals[hand.indices[3 * t + 1]] +
                    hand.normals[hand.indices[3 * t + 2]];
    if ((triangleNormal(hand, t) ^ n) > 0.0f) ++agreeing;
  }
  EXPECT_GT(agreeing, hand.triangleCount() * 95 / 100);
}

// ---------------------------------------------------------------------------------------------
// Texture coordinates and base colour textures (kept encoded; the renderer decodes them)

// A real 1x1 RGBA PNG.
const std::vector<unsigned char> kPng = {
    0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x48, 0x44, 0x52, 0x00,
    0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x06, 0x00, 0x00, 0x00, 0x1F, 0x15, 0xC4, 0x89, 0x00,
    0x00, 0x00, 0x0D, 0x49, 0x44, 0x41, 0x54, 0x78, 0xDA, 0x63, 0xFC, 0xCF, 0xC0, 0x50, 0x0F, 0x00, 0x04,
    0x85, 0x01, 0x80, 0x84, 0xA9, 0x8C, 0x21, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4E, 0x44, 0xAE, 0x42,
    0x60, 0x82};
const std::string kPngDataUri = "data:image/png;base64,iVBORw0KGgoAAAANSUhEUgAAAAEAAAABCAYAAAAfFcSJAAAADUlEQVR42mP8z8BQDwAEhQGAhKmMIQAAAABJRU5ErkJggg==";

// The triangle with TEXCOORD_0 (FLOAT at byte 80, bufferView 3) and, at byte 104 (bufferView 4),
// the PNG; `image` is the JSON of images[0], `uvAccessor` that of accessor 3.
std::vector<unsigned char> texturedTriangleGlb(const std::string& image, const std::string& uvAccessor,
                                               const std::string& textureInfo = R"({"index": 0})") {
  std::vector<unsigned char> bin = triangleBin();
  bin.resize(80);
  append<float>(bin, {0.0f, 0.0f, 1.0f, 0.0f, 0.25f, 0.75f});
  bin.insert(bin.end(), kPng.begin(), kPng.end());
  std::string json = replaced(kTriangleJson, R"("NORMAL": 1}, "indices": 2}]}],)",
                              R"("NORMAL": 1, "TEXCOORD_0": 3}, "indices": 2, "material": 0}]}],
  "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.25, 1], "baseColorTexture": )" + textureInfo + R"(}}],
  "textures": [{"source": 0}],
  "images": [)" + image + "],");
  json = replaced(json, R"("type": "SCALAR"}],)", R"("type": "SCALAR"}, )" + uvAccessor + "],");
  json = replaced(json, R"("byteLength": 6}],)",
                  R"("byteLength": 6}, {"buffer": 0, "byteOffset": 80, "byteLength": 24},
    {"buffer": 0, "byteOffset": 104, "byteLength": )" + std::to_string(kPng.size()) + "}],");
  json = replaced(json, R"("byteLength": 80}])", R"("byteLength": )" + std::to_string(((bin.size() + 3) / 4) * 4) + "}]");
  return makeGlb(json, bin);
}

const std::string kFloatUvs = R"({"bufferView": 3, "componentType": 5126, "count": 3, "type": "VEC2"})";
const std::string kEmbeddedPng = R"({"bufferView": 4, "mimeType": "image/png"})";

TEST_F(ModelTest, BaseColourTextureAndUvsFromABufferView) {
  writeBytes(path("tex.glb"), texturedTriangleGlb(kEmbeddedPng, kFloatUvs));
  const Model model = loadGltf(path("tex.glb"));
  ASSERT_EQ(model.meshes.size(), 1u);
  const TriangleMesh& mesh = model.meshes[0];
  ASSERT_EQ(mesh.uvs.size(), 3u);
  EXPECT_EQ(mesh.uvs[0], Vec2f(0, 0));
  EXPECT_EQ(mesh.uvs[1], Vec2f(1, 0));
  EXPECT_EQ(mesh.uvs[2], Vec2f(0.25f, 0.75f));
  EXPECT_EQ(mesh.material.baseColor, Color3f(1, 0.5f, 0.25f));
  ASSERT_TRUE(mesh.material.baseColorTexture);
  EXPECT_EQ(mesh.material.baseColorTexture->encoded, kPng);
  EXPECT_EQ(mesh.material.baseColorTexture->mimeType, "image/png");
  EXPECT_TRUE(mesh.material.baseColorTexture->file.empty());
  EXPECT_EQ(mesh.material.baseColorTexture->name, "image 0");
}

TEST_F(ModelTest, BaseColourTextureFromADataUri) {
  writeBytes(path("data.glb"), texturedTriangleGlb(R"({"uri": ")" + kPngDataUri + R"("})", kFloatUvs));
  const Model model = loadGltf(path("data.glb"));
  ASSERT_TRUE(model.meshes.at(0).material.baseColorTexture);
  EXPECT_EQ(model.meshes[0].material.baseColorTexture->encoded, kPng);
  EXPECT_TRUE(model.meshes[0].material.baseColorTexture->file.empty());
}

TEST_F(ModelTest, ExternalTextureIsResolvedBesideTheFileAndItsAbsenceIsAnError) {
  writeBytes(path("my hand.png"), kPng);
  writeBytes(path("ext.glb"), texturedTriangleGlb(R"({"uri": "my%20hand.png"})", kFloatUvs));
  const Model model = loadGltf(path("ext.glb"));
  const auto& texture = model.meshes.at(0).material.baseColorTexture;
  ASSERT_TRUE(texture);
  EXPECT_EQ(texture->file, path("my hand.png"));
  EXPECT_EQ(texture->encoded, kPng);
  EXPECT_EQ(texture->name, "my%20hand.png");

  fs::remove(path("my hand.png"));
  const std::string message = loadError(path("ext.glb"));
  EXPECT_CONTAINS(message, "material 0 baseColorTexture: image 'my%20hand.png' could not be read");
  EXPECT_CONTAINS(message, path("my hand.png").string());
}

TEST_F(ModelTest, NormalizedByteUvsAndATriangleWithoutUvs) {
  // UNSIGNED_BYTE normalized: the first bytes of the float data read as 0..255 / 255.
  std::vector<unsigned char> glb = texturedTriangleGlb(
      kEmbeddedPng, R"({"bufferView": 3, "componentType": 5121, "normalized": true, "count": 3, "type": "VEC2"})");
  writeBytes(path("bytes.glb"), glb);
  const Model model = loadGltf(path("bytes.glb"));
  ASSERT_EQ(model.meshes.at(0).uvs.size(), 3u);
  EXPECT_EQ(model.meshes[0].uvs[0], Vec2f(0, 0));  // the bytes of 0.0f
  for (const Vec2f& uv : model.meshes[0].uvs) {
    EXPECT_GE(uv.x, 0.0f);
    EXPECT_LE(uv.x, 1.0f);
  }
  // The plain triangle has no TEXCOORD_0 and no texture: no uvs, no texture.
  writeBytes(path("plain.glb"), makeGlb(kTriangleJson, triangleBin()));
  const Model plain = loadGltf(path("plain.glb"));
  EXPECT_TRUE(plain.meshes.at(0).uvs.empty());
  EXPECT_FALSE(plain.meshes[0].material.baseColorTexture);
}

TEST_F(ModelTest, BadTexturesAndUvsAreRejected) {
  struct Case {
    const char* name;
    std::vector<unsigned char> glb;
    const char* message;
  };
  const Case cases[] = {
      {"index", texturedTriangleGlb(kEmbeddedPng, kFloatUvs, R"({"index": 5})"), "texture index 5 is out of range"},
      {"set", texturedTriangleGlb(kEmbeddedPng, kFloatUvs, R"({"index": 0, "texCoord": 1})"),
       "textures use TEXCOORD_1, which the primitive lacks"},
      {"count", texturedTriangleGlb(kEmbeddedPng, R"({"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC2"})"),
       "has 2 TEXCOORD_0 elements for 3 positions"},
      {"type", texturedTriangleGlb(kEmbeddedPng, R"({"bufferView": 3, "componentType": 5126, "count": 2, "type": "VEC3"})"),
       "expected VEC2"},
      {"unnormalized", texturedTriangleGlb(kEmbeddedPng, R"({"bufferView": 3, "componentType": 5121, "count": 3, "type": "VEC2"})"),
       "UNSIGNED_BYTE texture coordinates must be normalized"},
      {"int", texturedTriangleGlb(kEmbeddedPng, R"({"bufferView": 3, "componentType": 5125, "count": 3, "type": "VEC2"})"),
       "expected FLOAT, or normalized UNSIGNED_BYTE or UNSIGNED_SHORT"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path file = path(std::string(c.name) + ".glb");
    writeBytes(file, c.glb);
    EXPECT_CONTAINS(loadError(file), c.message);
  }
  // A NaN texture coordinate.
  std::vector<unsigned char> nan = texturedTriangleGlb(kEmbeddedPng, kFloatUvs);
  const float quietNan = std::numeric_limits<float>::quiet_NaN();
  // The BIN chunk starts after the 12-byte header, the JSON chunk and the BIN chunk's 8-byte header.
  const std::uint32_t jsonLength = std::uint32_t(nan[12]) | std::uint32_t(nan[13]) << 8 | std::uint32_t(nan[14]) << 16 | std::uint32_t(nan[15]) << 24;
  std::memcpy(nan.data() + 20 + jsonLength + 8 + 80 + 4, &quietNan, sizeof quietNan);
  writeBytes(path("nan.glb"), nan);
  EXPECT_CONTAINS(loadError(path("nan.glb")), "TEXCOORD_0: element 0 is NaN or infinite");
}

// ---------------------------------------------------------------------------------------------
// Alpha, alpha modes and normal textures (written with tinygltf)

// A second "image": the loader never decodes, so any bytes other than kPng's tell the two apart.
const std::vector<unsigned char> kOtherPng = [] {
  std::vector<unsigned char> bytes = kPng;
  bytes.push_back(0);  // trailing garbage after IEND: still a different image file
  return bytes;
}();

// The TEXCOORD_0 and TEXCOORD_1 sets of materialTriangle(): different, so a test sees which was read.
const std::vector<Vec2f> kUv0{{0, 0}, {1, 0}, {0, 1}};
const std::vector<Vec2f> kUv1{{0.5f, 0.25f}, {0.75f, 0.25f}, {0.5f, 0.5f}};

// The triangle with TEXCOORD_0 and TEXCOORD_1 (when `withUv1`), two embedded images (kPng, then
// kOtherPng, in bufferViews) and three textures: 0 and 2 show image 0, 1 shows image 1. Each
// material gets one primitive on the triangle, in order (mesh i has material i).
GltfBuilder materialTriangles(const std::vector<tinygltf::Material>& materials, bool withUv1 = true) {
  GltfBuilder b;
  tinygltf::Model& m = b.model();
  const int positions = b.addVec3(kTriangle);
  const int normals = b.addVec3(std::vector<Vec3f>(3, kTriangleNormal));
  auto addUvs = [&](const std::vector<Vec2f>& uvs) {
    static_assert(sizeof(Vec2f) == 2 * sizeof(float));
    return b.addAccessor(b.addView(uvs.data(), uvs.size() * sizeof(Vec2f)), TINYGLTF_COMPONENT_TYPE_FLOAT,
                         TINYGLTF_TYPE_VEC2, uvs.size());
  };
  const int uv0 = addUvs(kUv0);
  const int uv1 = addUvs(kUv1);
  for (const std::vector<unsigned char>* bytes : {&kPng, &kOtherPng}) {
    tinygltf::Image image;
    image.bufferView = b.addView(bytes->data(), bytes->size());
    image.mimeType = "image/png";
    m.images.push_back(image);
  }
  for (int source : {0, 1, 0}) {
    tinygltf::Texture texture;
    texture.source = source;
    m.textures.push_back(texture);
  }
  std::vector<int> roots;
  for (const tinygltf::Material& material : materials) {
    m.materials.push_back(material);
    const int mesh = b.addMesh("Mesh" + std::to_string(roots.size()));
    std::map<std::string, int> attributes{{"POSITION", positions}, {"NORMAL", normals}, {"TEXCOORD_0", uv0}};
    if (withUv1) attributes["TEXCOORD_1"] = uv1;
    b.addPrimitive(mesh, attributes, -1, int(m.materials.size()) - 1);
    roots.push_back(b.addNode(meshNode(mesh)));
  }
  b.setScene(roots);
  return b;
}

tinygltf::Material gltfMaterial(const std::string& name, std::vector<double> baseColor = {1, 1, 1, 1}) {
  tinygltf::Material material;
  material.name = name;
  material.pbrMetallicRoughness.baseColorFactor = std::move(baseColor);
  return material;
}

TEST_P(GltfFormatTest, BaseColourAlphaAndNormalTextureWithItsScale) {
  // 0: a base colour texture and a normal map on the same image (through another texture), scaled.
  tinygltf::Material shared = gltfMaterial("Shared", {0.2, 0.4, 0.6, 0.35});
  shared.pbrMetallicRoughness.baseColorTexture.index = 0;
  shared.normalTexture.index = 2;
  shared.normalTexture.scale = 0.5;
  // 1: a normal map on its own image, scale left at glTF's default 1, and an alpha beyond [0, 1].
  tinygltf::Material own = gltfMaterial("Own", {1, 1, 1, 1.5});
  own.pbrMetallicRoughness.baseColorTexture.index = 0;
  own.normalTexture.index = 1;
  // 2: no textures, baseColorFactor's alpha left at glTF's default 1.
  tinygltf::Material plain;
  materialTriangles({shared, own, plain}).write(file("normals"), binary());

  const Model model = loadGltf(file("normals"));
  ASSERT_EQ(model.meshes.size(), 3u);
  const Material& m0 = model.meshes[0].material;
  EXPECT_EQ(m0.baseColor, Color3f(0.2f, 0.4f, 0.6f));
  EXPECT_FLOAT_EQ(m0.alpha, 0.35f);
  ASSERT_TRUE(m0.baseColorTexture);
  ASSERT_TRUE(m0.normalTexture);
  EXPECT_EQ(m0.normalTexture, m0.baseColorTexture);  // one image, one shared TextureImage
  EXPECT_EQ(m0.normalTexture->encoded, kPng);
  EXPECT_EQ(m0.normalTexture->mimeType, "image/png");
  EXPECT_FLOAT_EQ(m0.normalScale, 0.5f);
  EXPECT_EQ(m0.alphaMode, AlphaMode::Opaque);
  EXPECT_EQ(model.meshes[0].uvs, kUv0);

  const Material& m1 = model.meshes[1].material;
  EXPECT_EQ(m1.alpha, 1.0f);  // clamped like the other factors
  ASSERT_TRUE(m1.normalTexture);
  EXPECT_NE(m1.normalTexture, m1.baseColorTexture);
  EXPECT_EQ(m1.normalTexture->encoded, kOtherPng);
  EXPECT_EQ(m1.normalTexture->name, "image 1");
  EXPECT_EQ(m1.normalScale, 1.0f);
  EXPECT_EQ(m1.baseColorTexture, m0.baseColorTexture);  // shared across materials too

  const Material& m2 = model.meshes[2].material;
  EXPECT_EQ(m2.alpha, 1.0f);
  EXPECT_FALSE(m2.baseColorTexture);
  EXPECT_FALSE(m2.normalTexture);
  EXPECT_EQ(m2.normalScale, 1.0f);
  EXPECT_EQ(m2.alphaMode, AlphaMode::Opaque);
  // The renderer-only fields keep our defaults: glTF has no word for them.
  const Material ours;
  EXPECT_EQ(m2.shading, ours.shading);
  EXPECT_EQ(m2.wrap, ours.wrap);
  EXPECT_EQ(m2.subsurfaceColor, ours.subsurfaceColor);
}

TEST_P(GltfFormatTest, AlphaModes) {
  tinygltf::Material mask = gltfMaterial("Mask", {1, 1, 1, 0.8});
  mask.alphaMode = "MASK";
  mask.alphaCutoff = 0.3;
  tinygltf::Material maskDefault = gltfMaterial("MaskDefault");
  maskDefault.alphaMode = "MASK";  // alphaCutoff left at glTF's 0.5
  tinygltf::Material blend = gltfMaterial("Blend", {1, 1, 1, 0.25});
  blend.alphaMode = "BLEND";
  blend.alphaCutoff = 0.1;  // glTF ignores it outside MASK, and so do we: BLEND is MASK at 0.5
  tinygltf::Material opaque = gltfMaterial("Opaque", {1, 1, 1, 0.25});
  opaque.alphaMode = "OPAQUE";
  opaque.alphaCutoff = 0.9;
  materialTriangles({mask, maskDefault, blend, opaque}).write(file("alpha"), binary());

  const Model model = loadGltf(file("alpha"));
  ASSERT_EQ(model.meshes.size(), 4u);
  EXPECT_EQ(model.meshes[0].material.alphaMode, AlphaMode::Mask);
  EXPECT_FLOAT_EQ(model.meshes[0].material.alphaCutoff, 0.3f);
  EXPECT_FLOAT_EQ(model.meshes[0].material.alpha, 0.8f);
  EXPECT_EQ(model.meshes[1].material.alphaMode, AlphaMode::Mask);
  EXPECT_FLOAT_EQ(model.meshes[1].material.alphaCutoff, 0.5f);
  EXPECT_EQ(model.meshes[2].material.alphaMode, AlphaMode::Mask);
  EXPECT_FLOAT_EQ(model.meshes[2].material.alphaCutoff, 0.5f);
  EXPECT_FLOAT_EQ(model.meshes[2].material.alpha, 0.25f);
  EXPECT_EQ(model.meshes[3].material.alphaMode, AlphaMode::Opaque);
  EXPECT_FLOAT_EQ(model.meshes[3].material.alpha, 0.25f);  // kept: the renderer ignores it when opaque
}

TEST_F(ModelTest, NormalTextureAloneOnTexcoord1GivesTheMeshThoseUvs) {
  tinygltf::Material normalOnly = gltfMaterial("NormalOnly");
  normalOnly.normalTexture.index = 1;
  normalOnly.normalTexture.texCoord = 1;
  tinygltf::Material untextured = gltfMaterial("Untextured");
  materialTriangles({normalOnly, untextured}).write(path("uv1.glb"), true);

  const Model model = loadGltf(path("uv1.glb"));
  ASSERT_EQ(model.meshes.size(), 2u);
  EXPECT_EQ(model.meshes[0].uvs, kUv1);
  EXPECT_FALSE(model.meshes[0].material.baseColorTexture);
  ASSERT_TRUE(model.meshes[0].material.normalTexture);
  EXPECT_EQ(model.meshes[0].material.normalTexture->encoded, kOtherPng);
  EXPECT_EQ(model.meshes[1].uvs, kUv0);  // no texture: TEXCOORD_0

  // Without TEXCOORD_1 the primitive cannot carry that normal map.
  materialTriangles({normalOnly}, false).write(path("noUv1.glb"), true);
  EXPECT_CONTAINS(loadError(path("noUv1.glb")), "mesh 0 'Mesh0' primitive 0: its material's textures use TEXCOORD_1, which the primitive lacks");
}

TEST_F(ModelTest, BadAlphaModesAndNormalTexturesAreRejected) {
  const tinygltf::Material fine = gltfMaterial("Fine");
  tinygltf::Material unknown = gltfMaterial("Leaf");
  unknown.alphaMode = "CUTOUT";
  materialTriangles({fine, unknown}).write(path("unknown.glb"), true);
  EXPECT_CONTAINS(loadError(path("unknown.glb")), "material 1 'Leaf': alphaMode 'CUTOUT' is not OPAQUE, MASK or BLEND");
  tinygltf::Material lower;
  lower.alphaMode = "mask";  // glTF's enum is case-sensitive
  materialTriangles({lower}).write(path("lower.glb"), true);
  EXPECT_CONTAINS(loadError(path("lower.glb")), "material 0: alphaMode 'mask' is not OPAQUE, MASK or BLEND");

  tinygltf::Material negative = gltfMaterial("Negative");
  negative.alphaMode = "MASK";
  negative.alphaCutoff = -0.25;
  materialTriangles({negative}).write(path("negative.glb"), true);
  EXPECT_CONTAINS(loadError(path("negative.glb")), "material 0 'Negative': alphaCutoff must be a number >= 0");

  tinygltf::Material twoSets = gltfMaterial("TwoSets");
  twoSets.pbrMetallicRoughness.baseColorTexture.index = 0;
  twoSets.normalTexture.index = 1;
  twoSets.normalTexture.texCoord = 1;
  materialTriangles({fine, twoSets}).write(path("twoSets.glb"), true);
  EXPECT_CONTAINS(loadError(path("twoSets.glb")),
                  "material 1 'TwoSets': normalTexture uses TEXCOORD_1 and baseColorTexture TEXCOORD_0");

  tinygltf::Material badIndex = gltfMaterial("BadIndex");
  badIndex.normalTexture.index = 7;
  materialTriangles({badIndex}).write(path("badIndex.glb"), true);
  EXPECT_CONTAINS(loadError(path("badIndex.glb")),
                  "material 0 'BadIndex' normalTexture: texture index 7 is out of range (the file has 3 textures)");
}

// ---------------------------------------------------------------------------------------------
// The committed material props (tools/make_props.cpp, scenes/props/README.md)

struct PngHeader {
  std::uint32_t width = 0, height = 0;
  int colourType = -1;  // 2 RGB, 6 RGBA
};

// The IHDR of a PNG file's bytes (the loader keeps them encoded); colourType -1 when not a PNG.
PngHeader pngHeader(const std::vector<unsigned char>& bytes) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  PngHeader header;
  if (bytes.size() < 33 || !std::equal(kSignature, kSignature + 8, bytes.begin()) ||
      std::memcmp(bytes.data() + 12, "IHDR", 4) != 0) {
    return header;
  }
  auto big32 = [&](std::size_t at) {
    return std::uint32_t(bytes[at]) << 24 | std::uint32_t(bytes[at + 1]) << 16 | std::uint32_t(bytes[at + 2]) << 8 |
           std::uint32_t(bytes[at + 3]);
  };
  header.width = big32(16);
  header.height = big32(20);
  header.colourType = bytes[25];
  return header;
}

// What tinygltf itself reads of a prop, for what Material does not carry (doubleSided, TANGENT).
tinygltf::Model rawGltf(const fs::path& file) {
  tinygltf::TinyGLTF reader;
  reader.SetImageLoader([](tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                           void*) { return true; },
                        nullptr);
  tinygltf::Model gltf;
  std::string error, warning;
  EXPECT_TRUE(reader.LoadBinaryFromFile(&gltf, &error, &warning, file.string())) << error;
  return gltf;
}

const TriangleMesh& onlyMesh(const Model& model) {
  EXPECT_EQ(model.meshes.size(), 1u);
  return model.meshes.at(0);
}

void expectBounds(const Model& model, const Vec3f& min, const Vec3f& max) {
  const Imath::Box3f box = bounds(model);
  expectNear(box.min, min, 1e-5f);
  expectNear(box.max, max, 1e-5f);
}

void expectUvsInTheUnitSquare(const TriangleMesh& mesh) {
  ASSERT_EQ(mesh.uvs.size(), mesh.positions.size());
  for (const Vec2f& uv : mesh.uvs) {
    EXPECT_GE(uv.x, 0.0f);
    EXPECT_LE(uv.x, 1.0f);
    EXPECT_GE(uv.y, 0.0f);
    EXPECT_LE(uv.y, 1.0f);
  }
}

// Shading normals agree with the facets' winding (front faces counter-clockwise).
void expectNormalsAgreeWithWinding(const TriangleMesh& mesh) {
  ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
  for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
    const Vec3f n = mesh.normals[mesh.indices[3 * t]] + mesh.normals[mesh.indices[3 * t + 1]] +
                    mesh.normals[mesh.indices[3 * t + 2]];
    EXPECT_GT(triangleNormal(mesh, t) ^ n, 0.0f) << "facet " << t;
  }
}

const fs::path kProps = fs::path(HF_SOURCE_DIR) / "scenes/props";

TEST(MaterialProps, CheckerBall) {
  const Model model = loadGltf(kProps / "checker_ball.glb");
  const TriangleMesh& ball = onlyMesh(model);
  expectWellFormed(ball);
  expectNormalsAgreeWithWinding(ball);
  expectUvsInTheUnitSquare(ball);
  expectBounds(model, Vec3f(-0.1f, 0.0f, -0.1f), Vec3f(0.1f, 0.2f, 0.1f));
  for (const Vec3f& p : ball.positions) EXPECT_NEAR((p - Vec3f(0, 0.1f, 0)).length(), 0.1f, 1e-5f);
  // The seam (u = 0) faces +X; v = 0 is the top.
  for (std::size_t i = 0; i < ball.positions.size(); ++i) {
    const Vec3f& p = ball.positions[i];
    if (ball.uvs[i].x == 0.0f && std::abs(p.y - 0.1f) < 0.09f) {
      EXPECT_GT(p.x, 0.0f) << "vertex " << i;
    }
    if (ball.uvs[i].y == 0.0f) {
      EXPECT_NEAR(p.y, 0.2f, 1e-6f) << "vertex " << i;
    }
  }
  const Material& m = ball.material;
  ASSERT_TRUE(m.baseColorTexture);
  EXPECT_EQ(m.baseColorTexture->mimeType, "image/png");
  EXPECT_TRUE(m.baseColorTexture->file.empty());  // embedded
  const PngHeader png = pngHeader(m.baseColorTexture->encoded);
  EXPECT_EQ(png.width, 256u);
  EXPECT_EQ(png.height, 256u);
  EXPECT_EQ(png.colourType, 2);  // RGB
  EXPECT_FALSE(m.normalTexture);
  EXPECT_EQ(m.baseColor, Color3f(1, 1, 1));
  EXPECT_FLOAT_EQ(m.roughness, 0.45f);
  EXPECT_EQ(m.metallic, 0.0f);
  EXPECT_EQ(m.alphaMode, AlphaMode::Opaque);
}

TEST(MaterialProps, BumpyTile) {
  const fs::path file = kProps / "bumpy_tile.glb";
  const Model model = loadGltf(file);
  const TriangleMesh& tile = onlyMesh(model);
  expectWellFormed(tile);
  expectNormalsAgreeWithWinding(tile);
  expectUvsInTheUnitSquare(tile);
  expectBounds(model, Vec3f(-0.15f, 0.0f, -0.15f), Vec3f(0.15f, 0.01f, 0.15f));
  // The top face (facing +Y at y = 0.01) spans the whole texture, u along +X and v along +Z.
  std::size_t top = 0;
  for (std::size_t i = 0; i < tile.positions.size(); ++i) {
    if (tile.normals[i] != Vec3f(0, 1, 0)) continue;
    ++top;
    EXPECT_NEAR(tile.positions[i].y, 0.01f, 1e-7f);
    EXPECT_NEAR(tile.uvs[i].x, (tile.positions[i].x + 0.15f) / 0.3f, 1e-5f);
    EXPECT_NEAR(tile.uvs[i].y, (tile.positions[i].z + 0.15f) / 0.3f, 1e-5f);
  }
  EXPECT_EQ(top, 4u);
  const Material& m = tile.material;
  ASSERT_TRUE(m.normalTexture);
  EXPECT_EQ(m.normalTexture->mimeType, "image/png");
  const PngHeader png = pngHeader(m.normalTexture->encoded);
  EXPECT_EQ(png.width, 256u);
  EXPECT_EQ(png.height, 256u);
  EXPECT_EQ(png.colourType, 2);
  EXPECT_EQ(m.normalScale, 1.0f);
  EXPECT_FALSE(m.baseColorTexture);
  EXPECT_EQ(m.baseColor, Color3f(0.6f, 0.62f, 0.66f));
  EXPECT_EQ(m.metallic, 1.0f);
  EXPECT_FLOAT_EQ(m.roughness, 0.35f);
  EXPECT_EQ(m.alphaMode, AlphaMode::Opaque);
  // It also carries tangents (which Material does not keep).
  const tinygltf::Model gltf = rawGltf(file);
  ASSERT_EQ(gltf.meshes.size(), 1u);
  EXPECT_EQ(gltf.meshes[0].primitives.at(0).attributes.count("TANGENT"), 1u);
}

TEST(MaterialProps, LeafCard) {
  const fs::path file = kProps / "leaf_card.glb";
  const Model model = loadGltf(file);
  const TriangleMesh& card = onlyMesh(model);
  expectWellFormed(card);
  expectNormalsAgreeWithWinding(card);
  expectUvsInTheUnitSquare(card);
  expectBounds(model, Vec3f(-0.125f, 0.0f, 0.0f), Vec3f(0.125f, 0.3f, 0.0f));
  EXPECT_EQ(card.triangleCount(), 2u);
  for (const Vec3f& n : card.normals) EXPECT_EQ(n, Vec3f(0, 0, 1));
  // The texture stands upright: v = 0 along the top edge.
  for (std::size_t i = 0; i < card.positions.size(); ++i) {
    EXPECT_NEAR(card.uvs[i].x, (card.positions[i].x + 0.125f) / 0.25f, 1e-6f);
    EXPECT_NEAR(card.uvs[i].y, 1.0f - card.positions[i].y / 0.3f, 1e-6f);
  }
  const Material& m = card.material;
  EXPECT_EQ(m.alphaMode, AlphaMode::Mask);
  EXPECT_EQ(m.alphaCutoff, 0.5f);
  EXPECT_EQ(m.alpha, 1.0f);
  ASSERT_TRUE(m.baseColorTexture);
  const PngHeader png = pngHeader(m.baseColorTexture->encoded);
  EXPECT_EQ(png.width, 256u);
  EXPECT_EQ(png.height, 256u);
  EXPECT_EQ(png.colourType, 6);  // RGBA: the alpha is the leaf's silhouette
  EXPECT_FALSE(m.normalTexture);
  EXPECT_EQ(m.metallic, 0.0f);
  const tinygltf::Model gltf = rawGltf(file);
  ASSERT_EQ(gltf.materials.size(), 1u);
  EXPECT_TRUE(gltf.materials[0].doubleSided);
}

// ---------------------------------------------------------------------------------------------
// Broken files

TEST_F(ModelTest, MissingFile) {
  EXPECT_CONTAINS(loadError(path("nowhere.glb")), "not found");
  EXPECT_CONTAINS(loadError(path("no-dir/nowhere.gltf")), "not found");
}

TEST_F(ModelTest, DirectoryIsNotAFile) {
  fs::create_directories(path("dir.glb"));
  EXPECT_CONTAINS(loadError(path("dir.glb")), "directory");
}

TEST_F(ModelTest, EmptyFile) {
  writeBytes(path("empty.glb"), {});
  writeBytes(path("empty.gltf"), {});
  EXPECT_CONTAINS(loadError(path("empty.glb")), "empty");
  EXPECT_CONTAINS(loadError(path("empty.gltf")), "empty");
}

TEST_F(ModelTest, GarbageBytes) {
  std::vector<unsigned char> garbage(1000);
  std::mt19937 random(7);
  for (unsigned char& c : garbage) c = (unsigned char)(random() & 0xff);
  garbage[0] = 'X';
  writeBytes(path("garbage.glb"), garbage);
  EXPECT_CONTAINS(loadError(path("garbage.glb")), "not a binary glTF");
  writeBytes(path("garbage.gltf"), garbage);
  EXPECT_CONTAINS(loadError(path("garbage.gltf")), "not a valid glTF");
  writeText(path("array.gltf"), "[1, 2, 3]");
  EXPECT_CONTAINS(loadError(path("array.gltf")), "not a JSON object");
  writeText(path("noasset.gltf"), R"({"meshes": []})");
  EXPECT_CONTAINS(loadError(path("noasset.gltf")), "asset");
}

TEST_F(ModelTest, TruncatedGlbIsRejected) {
  triangleModel(trsNode()).write(path("whole.glb"), true);
  const std::vector<unsigned char> whole = readBytes(path("whole.glb"));
  ASSERT_GT(whole.size(), 100u);
  // Every cut through the headers, then a sample through the JSON and BIN chunks, and the end.
  std::vector<std::size_t> lengths;
  for (std::size_t length = 1; length < whole.size(); ++length) {
    if (length <= 40 || length % 11 == 0 || length + 8 >= whole.size()) lengths.push_back(length);
  }
  for (std::size_t length : lengths) {
    const fs::path cut = path("cut.glb");
    writeBytes(cut, std::vector<unsigned char>(whole.begin(), whole.begin() + std::ptrdiff_t(length)));
    const std::string message = loadError(cut);
    if (length >= 12) EXPECT_CONTAINS(message, "truncated");
  }
}

TEST_F(ModelTest, BrokenGlbContainer) {
  std::vector<unsigned char> glb = makeGlb(kTriangleJson, triangleBin());
  auto withByte = [&](std::size_t at, unsigned char value) {
    std::vector<unsigned char> copy = glb;
    copy[at] = value;
    return copy;
  };
  writeBytes(path("chunk.glb"), withByte(16, 'X'));  // JSON chunk type
  EXPECT_CONTAINS(loadError(path("chunk.glb")), "Invalid glTF binary");
  writeBytes(path("json.glb"), withByte(20, '['));  // JSON that does not parse
  EXPECT_CONTAINS(loadError(path("json.glb")), "not a valid glTF");
  writeBytes(path("nobin.glb"), makeGlb(kTriangleJson, {}));
  EXPECT_CONTAINS(loadError(path("nobin.glb")), "not a valid glTF");
  writeBytes(path("shortbin.glb"), makeGlb(kTriangleJson, std::vector<unsigned char>(40)));
  EXPECT_CONTAINS(loadError(path("shortbin.glb")), "byteLength");
  // A zero-length buffer makes tinygltf 2.7 throw std::out_of_range; we must turn it into an AssetError.
  writeBytes(path("zerobuffer.glb"), makeGlb(replaced(kTriangleJson, R"("byteLength": 80)", R"("byteLength": 0)"),
                                             triangleBin()));
  loadError(path("zerobuffer.glb"));
}

// One broken variant of the hand-written triangle: what to replace, with what, and a word the
// error message must contain.
struct BrokenCase {
  const char* name;
  std::string from, to;
  const char* expected;
};

void PrintTo(const BrokenCase& c, std::ostream* out) { *out << c.name; }

class BrokenJsonTest : public ModelTest, public ::testing::WithParamInterface<BrokenCase> {};

TEST_P(BrokenJsonTest, IsRejectedWithAClearMessage) {
  const BrokenCase& c = GetParam();
  const std::string json = replaced(kTriangleJson, c.from, c.to);
  writeBytes(path("broken.glb"), makeGlb(json, triangleBin()));
  EXPECT_CONTAINS(loadError(path("broken.glb")), c.expected);
}

const BrokenCase kBrokenCases[] = {
    {"IndexAccessorOutOfRange", R"("indices": 2)", R"("indices": 9)", "indices accessor out of bounds"},
    {"PositionAccessorOutOfRange", R"("POSITION": 0,)", R"("POSITION": 9,)", "accessor index 9 is out of range"},
    {"NormalAccessorNegative", R"("NORMAL": 1)", R"("NORMAL": -3)", "accessor index -3"},
    {"NoPosition", R"("POSITION": 0, )", "", "no POSITION"},
    {"AccessorPastItsBufferView", R"("componentType": 5126, "count": 3, "type": "VEC3"},
    {"bufferView": 1)",
     R"("componentType": 5126, "count": 4, "type": "VEC3"},
    {"bufferView": 1)",
     "do not fit"},
    {"AccessorOffsetPastItsBufferView", R"({"bufferView": 2, "componentType": 5123)",
     R"({"bufferView": 2, "byteOffset": 2, "componentType": 5123)", "do not fit"},
    {"HugeAccessorCount", R"("componentType": 5123, "count": 3)", R"("componentType": 5123, "count": 4611686018427387904)",
     "do not fit"},
    {"BufferViewPastItsBuffer", R"("byteOffset": 72, "byteLength": 6)", R"("byteOffset": 72, "byteLength": 60)",
     "runs past the end of buffer"},
    {"HugeBufferViewOffset", R"("byteOffset": 72, "byteLength": 6)",
     R"("byteOffset": 18446744073709551610, "byteLength": 6)", "runs past the end of buffer"},
    {"BufferViewIndexOutOfRange", R"({"bufferView": 1,)", R"({"bufferView": 7,)", "bufferView 7 is out of range"},
    {"BufferIndexOutOfRange", R"({"buffer": 0, "byteOffset": 36,)", R"({"buffer": 3, "byteOffset": 36,)",
     "names buffer 3"},
    {"StrideSmallerThanElement", R"("byteOffset": 0, "byteLength": 36})", R"("byteOffset": 0, "byteLength": 36, "byteStride": 4})",
     "byteStride"},
    {"SparseAccessor", R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"})",
     R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
         "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5123},
                    "values": {"bufferView": 1}}})",
     "sparse accessors are not supported"},
    {"AccessorWithoutBufferView", R"({"bufferView": 0, "componentType": 5126)", R"({"componentType": 5126)",
     "no bufferView"},
    {"PositionNotVec3", R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"})",
     R"({"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC2"})", "expected VEC3"},
    {"QuantizedPosition", R"({"bufferView": 0, "componentType": 5126)", R"({"bufferView": 0, "componentType": 5123)",
     "expected FLOAT"},
    {"FloatIndices", R"("componentType": 5123, "count": 3)", R"("componentType": 5126, "count": 1)",
     "expected UNSIGNED_BYTE"},
    {"SignedIndices", R"("componentType": 5123, "count": 3)", R"("componentType": 5122, "count": 3)",
     "expected UNSIGNED_BYTE"},
    {"IndicesNotWholeTriangles", R"("componentType": 5123, "count": 3)", R"("componentType": 5121, "count": 4)",
     "do not make whole triangles"},
    {"EmptyAccessor", R"("componentType": 5123, "count": 3)", R"("componentType": 5123, "count": 0)", "no elements"},
    {"NormalCountMismatch", R"({"bufferView": 1, "componentType": 5126, "count": 3)",
     R"({"bufferView": 1, "componentType": 5126, "count": 2)", "2 normals for 3 positions"},
    {"UnknownMode", R"("indices": 2})", R"("indices": 2, "mode": 9})", "unknown primitive mode 9"},
    {"OnlyPoints", R"("indices": 2})", R"("indices": 2, "mode": 0})", "no triangles"},
    {"NoMeshes", R"("nodes": [{"mesh": 0}])", R"("nodes": [{}])", "no triangles"},
    {"EmptyScene", R"("scenes": [{"nodes": [0]}])", R"("scenes": [{"nodes": []}])", "no triangles"},
    {"MeshIndexOutOfRange", R"("nodes": [{"mesh": 0}])", R"("nodes": [{"mesh": 4}])", "mesh index 4 is out of range"},
    {"NodeIndexOutOfRange", R"("scenes": [{"nodes": [0]}])", R"("scenes": [{"nodes": [5]}])",
     "node index 5 is out of range"},
    {"ChildIndexOutOfRange", R"("nodes": [{"mesh": 0}])", R"("nodes": [{"mesh": 0, "children": [-2]}])",
     "node index -2 is out of range"},
    {"NodeCycle", R"("nodes": [{"mesh": 0}])", R"("nodes": [{"mesh": 0, "children": [1]}, {"children": [0]}])",
     "must be a tree"},
    {"SharedChild", R"("nodes": [{"mesh": 0}])", R"("nodes": [{"children": [1, 1]}, {"mesh": 0}])",
     "must be a tree"},
    {"SceneOutOfRange", R"("scene": 0)", R"("scene": 3)", "default scene 3 is out of range"},
    {"MaterialOutOfRange", R"("indices": 2})", R"("indices": 2, "material": 1})", "material index 1 is out of range"},
    {"ShortBaseColor", R"("indices": 2}]}],)",
     R"("indices": 2, "material": 0}]}], "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0]}}],)",
     "must be 4, but got 2"},  // tinygltf's words: it reports the error yet returns success
    {"InfiniteTranslation", R"("nodes": [{"mesh": 0}])", R"("nodes": [{"mesh": 0, "translation": [1e400, 0, 0]}])",
     "number overflow"},  // nlohmann-json refuses it, so JSON cannot carry a non-finite number
    {"ShortTranslation", R"("nodes": [{"mesh": 0}])", R"("nodes": [{"mesh": 0, "translation": [1, 0]}])",
     "translation has 2 numbers"},
    {"ZeroQuaternion", R"("nodes": [{"mesh": 0}])", R"("nodes": [{"mesh": 0, "rotation": [0, 0, 0, 0]}])",
     "zero quaternion"},
    {"ProjectiveMatrix", R"("nodes": [{"mesh": 0}])",
     R"("nodes": [{"mesh": 0, "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,1, 0,0,0,1]}])", "not affine"},
    {"OverflowingTransform", R"("nodes": [{"mesh": 0}])", R"("nodes": [{"mesh": 0, "scale": [1e300, 1, 1]}])",
     "overflows"},
    {"DracoRequired", R"("asset": {"version": "2.0"},)",
     R"("asset": {"version": "2.0"}, "extensionsRequired": ["KHR_draco_mesh_compression"],)",
     "KHR_draco_mesh_compression"},
};

INSTANTIATE_TEST_SUITE_P(Cases, BrokenJsonTest, ::testing::ValuesIn(kBrokenCases),
                         [](const auto& test) { return std::string(test.param.name); });

TEST_F(ModelTest, IndexOutOfRangeOfPositions) {
  std::vector<unsigned char> bin = triangleBin();
  const std::uint16_t three = 3;
  std::memcpy(bin.data() + 74, &three, 2);  // indices 0 3 2 for 3 positions
  writeBytes(path("index.glb"), makeGlb(kTriangleJson, bin));
  EXPECT_CONTAINS(loadError(path("index.glb")), "indices (accessor 2): index 1 is out of range of its 3 positions");
}

TEST_F(ModelTest, NonFinitePositionsAndNormals) {
  writeBytes(path("nan.glb"), makeGlb(kTriangleJson, triangleBin(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_CONTAINS(loadError(path("nan.glb")), "position 0 is NaN or infinite");
  writeBytes(path("inf.glb"), makeGlb(kTriangleJson, triangleBin(-std::numeric_limits<float>::infinity())));
  EXPECT_CONTAINS(loadError(path("inf.glb")), "position 0 is NaN or infinite");
  writeBytes(path("nanNormal.glb"), makeGlb(kTriangleJson, triangleBin(1.0f, std::numeric_limits<float>::quiet_NaN())));
  EXPECT_CONTAINS(loadError(path("nanNormal.glb")), "normal 0 is NaN or infinite");
}

TEST_F(ModelTest, NanPositionWrittenByTinygltf) {
  GltfBuilder b;
  const int mesh = b.addMesh();
  b.addPrimitive(mesh, {{"POSITION", b.addVec3({{0, 0, 0}, {1, 0, 0}, {0, std::nanf(""), 0}})}});
  b.setScene({b.addNode(meshNode(mesh))});
  b.write(path("nan.gltf"), false);
  EXPECT_CONTAINS(loadError(path("nan.gltf")), "position 2 is NaN or infinite");
}

TEST_F(ModelTest, ZeroNormalDropsNormals) {
  // triangleBin's first normal is (x, 0, 1); make it (0, 0, 0) by moving the 1 away.
  std::vector<unsigned char> bin = triangleBin(1.0f, 0.0f);
  const float zero = 0.0f;
  std::memcpy(bin.data() + 36 + 8, &zero, 4);
  writeBytes(path("zeroNormal.glb"), makeGlb(kTriangleJson, bin));
  const Model model = loadGltf(path("zeroNormal.glb"));
  ASSERT_EQ(model.meshes.size(), 1u);
  EXPECT_TRUE(model.meshes[0].normals.empty());
  EXPECT_EQ(model.meshes[0].positions.size(), 3u);
}

// Hostile input: random corruption must end in a model or an AssetError, never anything else
// (run under -DHF_SANITIZE=ON this also catches out-of-bounds reads).
TEST_F(ModelTest, CorruptedFilesNeverCrash) {
  triangleModel(trsNode()).write(path("good.glb"), true);
  const std::vector<unsigned char> good = readBytes(path("good.glb"));
  const std::vector<unsigned char> text = makeGlb(kTriangleJson, triangleBin());
  std::mt19937 random(12345);
  int loaded = 0, rejected = 0;
  auto tryLoad = [&](const std::vector<unsigned char>& bytes) {
    writeBytes(path("fuzz.glb"), bytes);
    try {
      const Model model = loadGltf(path("fuzz.glb"));
      for (const TriangleMesh& mesh : model.meshes) expectWellFormed(mesh);
      ++loaded;
    } catch (const AssetError&) {
      ++rejected;
    }
  };
  // Random bytes anywhere.
  for (int round = 0; round < 300; ++round) {
    std::vector<unsigned char> bytes = round % 2 ? good : text;
    const int flips = 1 + int(random() % 4);
    for (int f = 0; f < flips; ++f) bytes[random() % bytes.size()] = (unsigned char)(random() & 0xff);
    tryLoad(bytes);
  }
  // Every digit of the readable JSON changed in turn: offsets, counts and indices go wild but the
  // JSON still parses, which reaches our own bound checks.
  for (std::size_t at = 20; at < 20 + kTriangleJson.size(); ++at) {
    if (!std::isdigit(text[at])) continue;
    for (unsigned char digit : {'0', '1', '5', '9'}) {
      std::vector<unsigned char> bytes = text;
      bytes[at] = digit;
      tryLoad(bytes);
    }
  }
  EXPECT_GT(rejected, 0);
  EXPECT_GT(loaded, 0);
}

// ---------------------------------------------------------------------------------------------
// Primitives

TEST(Primitives, SphereIsClosedOutwardAndRound) {
  for (int segments : {3, 4, 7, 16, 64}) {
    SCOPED_TRACE("segments " + std::to_string(segments));
    const float radius = 0.7f;
    const TriangleMesh sphere = makeSphere(radius, segments);
    expectWellFormed(sphere);
    const int stacks = std::max(2, segments / 2);
    EXPECT_EQ(sphere.positions.size(), std::size_t(2 + segments * (stacks - 1)));
    EXPECT_EQ(sphere.triangleCount(), std::size_t(2 * segments * (stacks - 1)));
    EXPECT_EQ(sphere.name, "sphere");
    expectClosedAndOriented(sphere);
    for (std::size_t i = 0; i < sphere.positions.size(); ++i) {
      EXPECT_NEAR(sphere.positions[i].length(), radius, 1e-5f);
      expectNear(sphere.normals[i], sphere.positions[i] / radius);
    }
    for (std::size_t t = 0; t < sphere.triangleCount(); ++t) {
      const Vec3f n = triangleNormal(sphere, t);
      EXPECT_GT(n.length(), 1e-6f) << "degenerate triangle " << t;
      EXPECT_GT(n ^ sphere.positions[sphere.indices[3 * t]], 0.0f) << "triangle " << t << " faces inwards";
    }
    EXPECT_GT(signedVolume(sphere), 0.0);
  }
  const TriangleMesh fine = makeSphere(2.0f);  // the default 64 segments
  EXPECT_EQ(fine.positions.size(), 2u + 64u * 31u);
  const double analytic = 4.0 / 3.0 * std::numbers::pi * 8.0;
  EXPECT_NEAR(signedVolume(fine) / analytic, 1.0, 0.01);  // inscribed polyhedron: slightly smaller
  EXPECT_LT(signedVolume(fine), analytic);
  const Imath::Box3f box = bounds(fine);
  expectNear(box.min, Vec3f(-2, -2, -2), 2e-2f);
  expectNear(box.max, Vec3f(2, 2, 2), 2e-2f);
  EXPECT_FLOAT_EQ(box.max.y, 2.0f);  // the poles are exact
}

TEST(Primitives, BoxIsClosedWithFlatOutwardFaces) {
  const Vec3f size(1.0f, 2.0f, 3.0f);
  const TriangleMesh box = makeBox(size);
  expectWellFormed(box);
  EXPECT_EQ(box.positions.size(), 24u);
  EXPECT_EQ(box.triangleCount(), 12u);
  EXPECT_EQ(box.name, "box");
  expectClosedAndOriented(box);
  EXPECT_NEAR(signedVolume(box), 6.0, 1e-5);
  std::set<std::tuple<float, float, float>> faceNormals;
  for (std::size_t t = 0; t < box.triangleCount(); ++t) {
    const Vec3f geometric = triangleNormal(box, t).normalized();
    for (int k = 0; k < 3; ++k) expectNear(box.normals[box.indices[3 * t + k]], geometric);
    // Flat and outward: the face's plane is at half the size along its normal.
    const Vec3f& corner = box.positions[box.indices[3 * t]];
    EXPECT_NEAR(corner ^ geometric, std::abs(geometric ^ (size * 0.5f)), 1e-6f);
    faceNormals.emplace(geometric.x, geometric.y, geometric.z);
  }
  EXPECT_EQ(faceNormals.size(), 6u);
  const Imath::Box3f b = bounds(box);
  expectNear(b.min, -size * 0.5f);
  expectNear(b.max, size * 0.5f);
}

TEST(Primitives, PlaneFacesUp) {
  const TriangleMesh plane = makePlane(4.0f);
  expectWellFormed(plane);
  EXPECT_EQ(plane.positions.size(), 4u);
  EXPECT_EQ(plane.triangleCount(), 2u);
  for (std::size_t t = 0; t < 2; ++t) expectNear(triangleNormal(plane, t).normalized(), Vec3f(0, 1, 0));
  for (const Vec3f& n : plane.normals) expectNear(n, Vec3f(0, 1, 0));
  for (const Vec3f& p : plane.positions) EXPECT_EQ(p.y, 0.0f);
  const Imath::Box3f b = bounds(plane);
  expectNear(b.min, Vec3f(-2, 0, -2));
  expectNear(b.max, Vec3f(2, 0, 2));
  double area = 0;
  for (std::size_t t = 0; t < 2; ++t) area += triangleNormal(plane, t).length() / 2.0;
  EXPECT_NEAR(area, 16.0, 1e-5);
}

TEST(Primitives, BadSizesAreRejected) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (float bad : {0.0f, -0.0f, -1.0f, nan, inf, -inf}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(makeSphere(bad), AssetError);
    EXPECT_THROW(makePlane(bad), AssetError);
    EXPECT_THROW(makeBox(Vec3f(bad, 1, 1)), AssetError);
    EXPECT_THROW(makeBox(Vec3f(1, bad, 1)), AssetError);
    EXPECT_THROW(makeBox(Vec3f(1, 1, bad)), AssetError);
  }
  EXPECT_THROW(makeSphere(1.0f, 2), AssetError);
  EXPECT_THROW(makeSphere(1.0f, -64), AssetError);
  EXPECT_THROW(makeSphere(1.0f, 1 << 20), AssetError);
  try {
    makeSphere(-2.5f);
    FAIL();
  } catch (const AssetError& e) {
    EXPECT_CONTAINS(e.what(), "SPHERE radius");
    EXPECT_CONTAINS(e.what(), "-2.5");
  }
}

TEST(Primitives, BoundsOfAModel) {
  Model model;
  EXPECT_TRUE(bounds(model).isEmpty());
  model.meshes.push_back(TriangleMesh{});
  EXPECT_TRUE(bounds(model).isEmpty());
  model.meshes.push_back(makeBox(Vec3f(2, 2, 2)));
  model.meshes.push_back(makePlane(10.0f));
  const Imath::Box3f b = bounds(model);
  expectNear(b.min, Vec3f(-5, -1, -5));
  expectNear(b.max, Vec3f(5, 1, 5));
}

}  // namespace
}  // namespace hf::mesh
