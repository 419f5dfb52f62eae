// Tests of the glTF object loader: texture coordinates, base colour and normal
// textures (kept encoded: the renderer decodes them), alpha and alpha modes, and the committed
// material props in scenes/props.
#include "gltf_test_support.h"
#include "mesh/primitives.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace hf::mesh {
namespace {

using namespace testing;

INSTANTIATE_TEST_SUITE_P(BinaryAndText, GltfFormatTest, ::testing::Bool(),
                         [](const auto& test) { return test.param ? "glb" : "gltf"; });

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

TEST_F(GltfLoader, BaseColourTextureAndUvsFromABufferView) {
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

TEST_F(GltfLoader, BaseColourTextureFromADataUri) {
  writeBytes(path("data.glb"), texturedTriangleGlb(R"({"uri": ")" + kPngDataUri + R"("})", kFloatUvs));
  const Model model = loadGltf(path("data.glb"));
  ASSERT_TRUE(model.meshes.at(0).material.baseColorTexture);
  EXPECT_EQ(model.meshes[0].material.baseColorTexture->encoded, kPng);
  EXPECT_TRUE(model.meshes[0].material.baseColorTexture->file.empty());
}

TEST_F(GltfLoader, ExternalTextureIsResolvedBesideTheFileAndItsAbsenceIsAnError) {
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

TEST_F(GltfLoader, NormalizedByteUvsAndATriangleWithoutUvs) {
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

TEST_F(GltfLoader, BadTexturesAndUvsAreRejected) {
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

TEST_F(GltfLoader, NormalTextureAloneOnTexcoord1GivesTheMeshThoseUvs) {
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

TEST_F(GltfLoader, BadAlphaModesAndNormalTexturesAreRejected) {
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

}  // namespace
}  // namespace hf::mesh
