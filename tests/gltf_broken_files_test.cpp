// Tests of the glTF object loader: files that must be rejected (missing, empty,
// garbage, truncated, broken containers, every kind of broken JSON, bad indices and non-finite
// numbers) with a message naming the file, and random corruption that must never crash.
#include "gltf_test_support.h"
#include "mesh/primitives.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <ostream>
#include <random>
#include <string>
#include <vector>

namespace hf::mesh {
namespace {

using namespace testing;

// ---------------------------------------------------------------------------------------------
// Broken files

TEST_F(GltfLoader, MissingFile) {
  EXPECT_CONTAINS(loadError(path("nowhere.glb")), "not found");
  EXPECT_CONTAINS(loadError(path("no-dir/nowhere.gltf")), "not found");
}

TEST_F(GltfLoader, DirectoryIsNotAFile) {
  fs::create_directories(path("dir.glb"));
  EXPECT_CONTAINS(loadError(path("dir.glb")), "directory");
}

TEST_F(GltfLoader, EmptyFile) {
  writeBytes(path("empty.glb"), {});
  writeBytes(path("empty.gltf"), {});
  EXPECT_CONTAINS(loadError(path("empty.glb")), "empty");
  EXPECT_CONTAINS(loadError(path("empty.gltf")), "empty");
}

TEST_F(GltfLoader, GarbageBytes) {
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

TEST_F(GltfLoader, TruncatedGlbIsRejected) {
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

TEST_F(GltfLoader, BrokenGlbContainer) {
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

class BrokenJsonTest : public GltfLoader, public ::testing::WithParamInterface<BrokenCase> {};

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

TEST_F(GltfLoader, IndexOutOfRangeOfPositions) {
  std::vector<unsigned char> bin = triangleBin();
  const std::uint16_t three = 3;
  std::memcpy(bin.data() + 74, &three, 2);  // indices 0 3 2 for 3 positions
  writeBytes(path("index.glb"), makeGlb(kTriangleJson, bin));
  EXPECT_CONTAINS(loadError(path("index.glb")), "indices (accessor 2): index 1 is out of range of its 3 positions");
}

TEST_F(GltfLoader, NonFinitePositionsAndNormals) {
  writeBytes(path("nan.glb"), makeGlb(kTriangleJson, triangleBin(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_CONTAINS(loadError(path("nan.glb")), "position 0 is NaN or infinite");
  writeBytes(path("inf.glb"), makeGlb(kTriangleJson, triangleBin(-std::numeric_limits<float>::infinity())));
  EXPECT_CONTAINS(loadError(path("inf.glb")), "position 0 is NaN or infinite");
  writeBytes(path("nanNormal.glb"), makeGlb(kTriangleJson, triangleBin(1.0f, std::numeric_limits<float>::quiet_NaN())));
  EXPECT_CONTAINS(loadError(path("nanNormal.glb")), "normal 0 is NaN or infinite");
}

TEST_F(GltfLoader, NanPositionWrittenByTinygltf) {
  GltfBuilder b;
  const int mesh = b.addMesh();
  b.addPrimitive(mesh, {{"POSITION", b.addVec3({{0, 0, 0}, {1, 0, 0}, {0, std::nanf(""), 0}})}});
  b.setScene({b.addNode(meshNode(mesh))});
  b.write(path("nan.gltf"), false);
  EXPECT_CONTAINS(loadError(path("nan.gltf")), "position 2 is NaN or infinite");
}

TEST_F(GltfLoader, ZeroNormalDropsNormals) {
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
TEST_F(GltfLoader, CorruptedFilesNeverCrash) {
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

}  // namespace
}  // namespace hf::mesh
