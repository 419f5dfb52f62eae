// Tests of the glTF object loader: valid files, in both containers (.glb and
// .gltf) where the test allows: node transforms and hierarchies, index types, primitive modes,
// materials' factors, scene selection, external buffers and the WebXR hand.
#include "gltf_test_support.h"
#include "mesh/primitives.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace hf::mesh {
namespace {

using namespace testing;

INSTANTIATE_TEST_SUITE_P(BinaryAndText, GltfFormatTest, ::testing::Bool(),
                         [](const auto& test) { return test.param ? "glb" : "gltf"; });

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

TEST_F(GltfLoader, TextGltfWithExternalBuffer) {
  // embedBuffers = false: tinygltf writes ext.bin next to ext.gltf, found relative to the file.
  GltfBuilder b = triangleModel(trsNode());
  tinygltf::TinyGLTF writer;
  ASSERT_TRUE(writer.WriteGltfSceneToFile(&b.model(), path("ext.gltf").string(), false, false, true, false));
  ASSERT_TRUE(fs::exists(path("ext.bin")));
  expectTrsTriangle(loadGltf(path("ext.gltf")));

  fs::remove(path("ext.bin"));
  EXPECT_CONTAINS(loadError(path("ext.gltf")), "ext.bin");
}

TEST_F(GltfLoader, BinaryContentWinsOverTheFileName) {
  triangleModel(trsNode()).write(path("really-binary.gltf"), true);
  expectTrsTriangle(loadGltf(path("really-binary.gltf")));
}

TEST_F(GltfLoader, DefaultModeIsTriangles) {
  writeBytes(path("tri.glb"), makeGlb(kTriangleJson, triangleBin()));
  const Model model = loadGltf(path("tri.glb"));
  ASSERT_EQ(model.meshes.size(), 1u);
  EXPECT_EQ(model.meshes[0].name, "Tri");
  EXPECT_EQ(model.meshes[0].triangleCount(), 1u);
  expectNear(model.meshes[0].normals[1], Vec3f(0, 0, 1));
}

TEST_F(GltfLoader, SceneSelection) {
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

TEST_F(GltfLoader, WebXrGenericHand) {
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

}  // namespace
}  // namespace hf::mesh
