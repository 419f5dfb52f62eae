// What the glTF loader's tests share: a scratch directory per test (GltfLoader, and GltfFormatTest
// for the tests run on both containers, .glb and .gltf), files written with tinygltf's writer
// (GltfBuilder) or by hand (makeGlb, the triangle of kTriangleJson + triangleBin, broken one piece at
// a time with replaced()), and loadError() for the files that must be rejected.
#pragma once

#include "mesh/gltf_loader.h"
#include "mesh_test_support.h"

// Declarations only: the implementation lives in Debian's libtinygltf, which hf_mesh links. We
// use its writer to produce valid files, and build broken ones by hand.
#include <tiny_gltf.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace hf::mesh::testing {

namespace fs = std::filesystem;

// A fresh directory per test (and per process, so parallel builds do not collide).
class GltfLoader : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    std::replace(name.begin(), name.end(), '/', '_');  // parameterised tests are named Suite/Test/Param
    dir_ = fs::temp_directory_path() / ("hf_gltf_test_" + std::to_string(::getpid()) + "_" + name);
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

inline void writeBytes(const fs::path& file, const std::vector<unsigned char>& bytes) {
  std::ofstream out(file, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << file;
}

inline void writeText(const fs::path& file, const std::string& text) {
  writeBytes(file, std::vector<unsigned char>(text.begin(), text.end()));
}

inline std::vector<unsigned char> readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Loads a file that must be rejected and returns the message, which must name the file.
inline std::string loadError(const fs::path& file) {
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

inline tinygltf::Node meshNode(int mesh) {
  tinygltf::Node node;
  node.mesh = mesh;
  return node;
}

// The triangle (1,0,0) (0,1,0) (0,0,1), counter-clockwise around its normal (1,1,1)/sqrt(3).
inline const std::vector<Vec3f> kTriangle{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
inline const Vec3f kTriangleNormal = Vec3f(1, 1, 1).normalized();

// One indexed triangle with normals, instanced by `node` (whose mesh is set here).
inline GltfBuilder triangleModel(tinygltf::Node node = {}) {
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
inline std::vector<unsigned char> makeGlb(std::string json, std::vector<unsigned char> bin) {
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
inline void append(std::vector<unsigned char>& bytes, std::initializer_list<T> values) {
  for (const T& v : values) {
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));
    bytes.insert(bytes.end(), raw, raw + sizeof(T));
  }
}

// The binary part of the hand-written triangle: 3 positions at byte 0, 3 normals at 36, u16
// indices 0 1 2 at 72 (6 bytes, padded to 80).
inline std::vector<unsigned char> triangleBin(float firstX = 1.0f, float firstNormalX = 0.0f) {
  std::vector<unsigned char> bin;
  append<float>(bin, {firstX, 0, 0, 0, 1, 0, 0, 0, 1});
  append<float>(bin, {firstNormalX, 0, 1, 0, 0, 1, 0, 0, 1});
  append<std::uint16_t>(bin, {0, 1, 2, 0});
  return bin;
}

// Its JSON, meant to be broken one piece at a time with replaced().
inline const std::string kTriangleJson = R"({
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
inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "\"" << from << "\" not in the JSON";
  if (at == std::string::npos) return text;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "\"" << from << "\" is ambiguous";
  return text.replace(at, from.size(), to);
}

// ---------------------------------------------------------------------------------------------
class GltfFormatTest : public GltfLoader, public ::testing::WithParamInterface<bool> {
 protected:
  bool binary() const { return GetParam(); }
  fs::path file(const std::string& stem) const { return path(stem + (binary() ? ".glb" : ".gltf")); }
};

// translation (1,2,3), 90 degrees about +Z, scale (2,3,4): p' = T(R(S p)).
inline tinygltf::Node trsNode() {
  tinygltf::Node node;
  node.translation = {1, 2, 3};
  const double s = std::sqrt(0.5);
  node.rotation = {0, 0, s, s};  // glTF order x y z w
  node.scale = {2, 3, 4};
  return node;
}

inline void expectTrsTriangle(const Model& model) {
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

}  // namespace hf::mesh::testing
