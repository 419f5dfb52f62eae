// The export stage (export/gltf_export.h) and `handfactory export`: the .glb read back with
// tinygltf matches the shot frame by frame (hand vertices within 1e-5 m, object and camera
// transforms within 1e-6), the Khronos glTF-Validator finds no error in it, its size per frame,
// Blender 3.4 imports it with the hand's shape keys animated (where Blender is installed), and the
// command's bad inputs.
#include "export/gltf_export.h"

#include "app/commands.h"
#include "cli_test_support.h"
#include "core/math.h"
#include "render/renderer.h"
#include "shot/frame_setup.h"
#include "shot/shot.h"
#include "temp_dir.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

namespace hf {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

const fs::path kSource = HF_SOURCE_DIR;

// A short script of everything the export writes: a hand that moves, a held ball that moves with
// it, a textured asset, a keyed camera, and a light of every kind.
std::string syntheticScript() {
  return "FPS 12\n"
         "FRAMES 0 6\n"
         "RESOLUTION 64 48\n"
         "SAMPLES 1\n"
         "HAND RIGHT DEFAULT DETAIL 12\n"
         "OBJECT BALL SPHERE 0.03 AT -0.045 1.405 0.625 COLOR 0.85 0.2 0.15\n"
         "OBJECT CHECKER " + (kSource / "scenes/props/checker_ball.glb").string() + " AT 0.3 0.9 0.3 ROTATE 0 30 0 SCALE 1.5\n"
         "OBJECTS BALL MIDDLE RIGHT KNUCKLES2 0 10\n"
         "LIGHT spot SPOT 0.4 1.2 0.8  -0.4 -1 -0.8 ANGLE 25 SOFTNESS 6 INTENSITY 40\n"
         "LIGHT panel AREA -0.5 2 -0.5  1 0 0  0 0 1 INTENSITY 3\n"
         "LIGHT sun SUN 0.4 -0.8 -0.6 INTENSITY 2 COLOR 1 0.9 0.8\n"
         "LIGHT bulb POINT 0.6 1.8 1.4 INTENSITY 4\n"
         "CAMERA EYE 1 1 1 0.5 1.6 1.5\n"
         "CAMERA EYE 2 2 1 0.9 1.7 1.1\n"
         "CAMERA LOOKAT -0.1 1.35 0.5\n"
         "CAMERA FOV 35\n"
         "SHOULDER RIGHT FLEXION 1 1 1 30\n"
         "SHOULDER RIGHT FLEXION 2 2 1 70\n"
         "FINGER1 RIGHT INDEX FLEXION 1 1 1 10\n"
         "FINGER1 RIGHT INDEX FLEXION 2 2 1 60\n"
         "KEY 1 0\n"
         "KEY 2 0.5\n";
}

struct Exported {
  std::unique_ptr<shot::LoadedShot> loaded;
  std::vector<int> frames;
  exporter::GltfExportOptions options;
  exporter::GltfExportReport report;
  std::vector<unsigned char> bytes;
};

Exported exportScript(const fs::path& script, std::vector<int> frames) {
  Exported out;
  out.loaded = shot::loadShot(script.string());
  EXPECT_FALSE(out.loaded->diagnostics.hasErrors()) << out.loaded->diagnostics.format(out.loaded->sources);
  if (!out.loaded->shot) return out;
  out.frames = frames;
  out.options.frames = frames;
  const render::RenderSettings settings = shot::renderSettings(out.loaded->shot->program());
  out.options.width = settings.width;
  out.options.height = settings.height;
  out.bytes = exporter::exportGlb(*out.loaded->shot, out.options, &out.report);
  return out;
}

tinygltf::Model readGlb(const std::vector<unsigned char>& bytes) {
  tinygltf::Model model;
  tinygltf::TinyGLTF reader;
  std::string error, warning;
  const bool ok = reader.LoadBinaryFromMemory(&model, &error, &warning, bytes.data(), static_cast<unsigned>(bytes.size()));
  EXPECT_TRUE(ok) << error;
  EXPECT_TRUE(error.empty()) << error;
  return model;
}

// An accessor's values as floats (dense, sparse or without data; float or normalized unsigned byte).
std::vector<float> readFloats(const tinygltf::Model& model, int index) {
  const tinygltf::Accessor& accessor = model.accessors.at(static_cast<std::size_t>(index));
  const std::size_t width = static_cast<std::size_t>(tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(accessor.type)));
  std::vector<float> values(accessor.count * width, 0.0f);
  const auto element = [&](const unsigned char* data, std::size_t i) {
    if (accessor.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
      float f;
      std::memcpy(&f, data + i * 4, 4);
      return f;
    }
    EXPECT_EQ(accessor.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE);
    EXPECT_TRUE(accessor.normalized);
    return data[i] / 255.0f;
  };
  if (accessor.bufferView >= 0) {
    const tinygltf::BufferView& view = model.bufferViews.at(static_cast<std::size_t>(accessor.bufferView));
    EXPECT_EQ(view.byteStride, 0u);
    const unsigned char* data = model.buffers.at(static_cast<std::size_t>(view.buffer)).data.data() + view.byteOffset + accessor.byteOffset;
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = element(data, i);
  }
  if (accessor.sparse.isSparse) {
    const auto& sparse = accessor.sparse;
    const tinygltf::BufferView& indexView = model.bufferViews.at(static_cast<std::size_t>(sparse.indices.bufferView));
    const tinygltf::BufferView& valueView = model.bufferViews.at(static_cast<std::size_t>(sparse.values.bufferView));
    const unsigned char* indices = model.buffers[0].data.data() + indexView.byteOffset + sparse.indices.byteOffset;
    const unsigned char* data = model.buffers[0].data.data() + valueView.byteOffset + sparse.values.byteOffset;
    for (int s = 0; s < sparse.count; ++s) {
      std::uint32_t vertex = 0;
      if (sparse.indices.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
        std::uint16_t v;
        std::memcpy(&v, indices + 2 * s, 2);
        vertex = v;
      } else {
        std::memcpy(&vertex, indices + 4 * s, 4);
      }
      for (std::size_t c = 0; c < width; ++c) values[vertex * width + c] = element(data, static_cast<std::size_t>(s) * width + c);
    }
  }
  return values;
}

std::vector<Vec3f> readVec3(const tinygltf::Model& model, int index) {
  const std::vector<float> f = readFloats(model, index);
  std::vector<Vec3f> out(f.size() / 3);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = Vec3f(f[3 * i], f[3 * i + 1], f[3 * i + 2]);
  return out;
}

int nodeNamed(const tinygltf::Model& model, const std::string& name) {
  for (std::size_t n = 0; n < model.nodes.size(); ++n)
    if (model.nodes[n].name == name) return static_cast<int>(n);
  return -1;
}

// A node's translation, rotation and scale at key k: its channels' outputs, else its own TRS.
struct NodeTrs {
  double t[3] = {0, 0, 0}, r[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
};
NodeTrs nodeAt(const tinygltf::Model& model, int node, std::size_t key) {
  NodeTrs trs;
  const tinygltf::Node& n = model.nodes[static_cast<std::size_t>(node)];
  for (std::size_t i = 0; i < n.translation.size(); ++i) trs.t[i] = n.translation[i];
  for (std::size_t i = 0; i < n.rotation.size(); ++i) trs.r[i] = n.rotation[i];
  for (std::size_t i = 0; i < n.scale.size(); ++i) trs.s[i] = n.scale[i];
  for (const tinygltf::Animation& animation : model.animations)
    for (const tinygltf::AnimationChannel& channel : animation.channels) {
      if (channel.target_node != node || channel.target_path == "weights") continue;
      const std::vector<float> out = readFloats(model, animation.samplers[static_cast<std::size_t>(channel.sampler)].output);
      if (channel.target_path == "translation") for (int c = 0; c < 3; ++c) trs.t[c] = out[key * 3 + static_cast<std::size_t>(c)];
      if (channel.target_path == "rotation") for (int c = 0; c < 4; ++c) trs.r[c] = out[key * 4 + static_cast<std::size_t>(c)];
      if (channel.target_path == "scale") for (int c = 0; c < 3; ++c) trs.s[c] = out[key * 3 + static_cast<std::size_t>(c)];
    }
  return trs;
}

// The rotation's images of the axes (column-vector convention: axis[i] is column i).
void axesOf(const double q[4], Vec3d axis[3]) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  axis[0] = Vec3d(1 - 2 * (y * y + z * z), 2 * (x * y + z * w), 2 * (x * z - y * w));
  axis[1] = Vec3d(2 * (x * y - z * w), 1 - 2 * (x * x + z * z), 2 * (y * z + x * w));
  axis[2] = Vec3d(2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y));
}

// Checks every exported frame against the shot, posed again at that frame.
void expectRoundTrip(Exported& exported) {
  ASSERT_TRUE(exported.loaded->shot);
  shot::Shot& shot = *exported.loaded->shot;
  const tinygltf::Model model = readGlb(exported.bytes);
  ASSERT_EQ(model.animations.size(), 1u);
  const std::size_t count = exported.frames.size();
  const std::vector<shot::Shot::HandView> rest = shot.hands();
  ASSERT_FALSE(rest.empty());
  // The animation's times: frame / FPS.
  const tinygltf::Animation& animation = model.animations[0];
  const std::vector<float> times = readFloats(model, animation.samplers.at(0).input);
  ASSERT_EQ(times.size(), count);
  for (std::size_t k = 0; k < count; ++k) EXPECT_NEAR(times[k], exported.frames[k] / shot.timeline().fps(), 1e-6);

  for (std::size_t k = 0; k < count; ++k) {
    const int frame = exported.frames[k];
    shot.prepareFrame(frame);
    SCOPED_TRACE("frame " + std::to_string(frame));
    // The hands: rest + target k, target k's weight 1 and every other 0 at this key.
    const std::vector<shot::Shot::HandView> hands = shot.hands();
    for (const shot::Shot::HandView& hand : hands) {
      const int node = nodeNamed(model, std::string(hand.side == script::Side::Left ? "LEFT" : "RIGHT") + " hand");
      ASSERT_GE(node, 0);
      const tinygltf::Mesh& mesh = model.meshes.at(static_cast<std::size_t>(model.nodes[static_cast<std::size_t>(node)].mesh));
      const tinygltf::Primitive& skin = mesh.primitives.at(0);
      ASSERT_EQ(skin.targets.size(), count);
      const std::vector<Vec3f> base = readVec3(model, skin.attributes.at("POSITION"));
      const std::vector<Vec3f> delta = readVec3(model, skin.targets[k].at("POSITION"));
      ASSERT_EQ(base.size(), hand.positions.size());
      ASSERT_EQ(delta.size(), hand.positions.size());
      double worst = 0;
      for (std::size_t v = 0; v < base.size(); ++v) worst = std::max(worst, double((base[v] + delta[v] - hand.positions[v]).length()));
      EXPECT_LE(worst, 1e-5) << "skin vertices";
      ASSERT_TRUE(skin.targets[k].count("NORMAL"));
      const std::vector<Vec3f> baseNormals = readVec3(model, skin.attributes.at("NORMAL"));
      const std::vector<Vec3f> normalDelta = readVec3(model, skin.targets[k].at("NORMAL"));
      double worstNormal = 0;
      for (std::size_t v = 0; v < base.size(); ++v)
        worstNormal = std::max(worstNormal, double((baseNormals[v] + normalDelta[v] - hand.normals[v]).length()));
      EXPECT_LE(worstNormal, 1e-5) << "skin normals";
      if (!hand.nails.empty()) {
        const tinygltf::Primitive& nails = mesh.primitives.at(1);
        const std::vector<Vec3f> nailBase = readVec3(model, nails.attributes.at("POSITION"));
        const std::vector<Vec3f> nailDelta = readVec3(model, nails.targets.at(k).at("POSITION"));
        double worstNail = 0;
        for (std::size_t v = 0; v < nailBase.size(); ++v) worstNail = std::max(worstNail, double((nailBase[v] + nailDelta[v] - hand.nails[v]).length()));
        EXPECT_LE(worstNail, 1e-5) << "nail vertices";
      }
      for (const tinygltf::AnimationChannel& channel : animation.channels) {
        if (channel.target_node != node || channel.target_path != "weights") continue;
        const std::vector<float> weights = readFloats(model, animation.samplers[static_cast<std::size_t>(channel.sampler)].output);
        ASSERT_EQ(weights.size(), count * count);
        for (std::size_t j = 0; j < count; ++j) EXPECT_EQ(weights[k * count + j], j == k ? 1.0f : 0.0f);
      }
    }
    // The objects: T R S composed, against the shot's objectToWorld (Imath's row-vector matrix).
    for (std::size_t o = 0; o < shot.objectModels().size(); ++o) {
      const int node = nodeNamed(model, shot.program().objects[o].name);
      ASSERT_GE(node, 0);
      const NodeTrs trs = nodeAt(model, node, k);
      Vec3d axis[3];
      axesOf(trs.r, axis);
      const Mat44f& expected = shot.objectTransforms()[o];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) EXPECT_NEAR(axis[i][j] * trs.s[i], expected[i][j], 1e-6) << shot.program().objects[o].name << " row " << i;
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(trs.t[j], expected[3][j], 1e-6) << shot.program().objects[o].name;
    }
    // The camera: at the eye, looking down -Z at LOOKAT, +Y up.
    const render::Camera camera = shot.cameraAt(frame);
    const NodeTrs trs = nodeAt(model, nodeNamed(model, "CAMERA"), k);
    Vec3d axis[3];
    axesOf(trs.r, axis);
    const Vec3d eye(camera.eye.x, camera.eye.y, camera.eye.z);
    const Vec3d forward = (Vec3d(camera.lookAt.x, camera.lookAt.y, camera.lookAt.z) - eye).normalized();
    const Vec3d right = forward.cross(Vec3d(camera.up.x, camera.up.y, camera.up.z)).normalized();
    const Vec3d up = right.cross(forward);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(trs.t[j], eye[j], 1e-6);
      EXPECT_NEAR(-axis[2][j], forward[j], 1e-6);
      EXPECT_NEAR(axis[1][j], up[j], 1e-6);
      EXPECT_NEAR(axis[0][j], right[j], 1e-6);
    }
    const tinygltf::Camera& gltfCamera = model.cameras.at(0);
    EXPECT_NEAR(gltfCamera.perspective.yfov, 2 * std::atan(render::tanHalfVerticalFov(camera, exported.options.width, exported.options.height)), 1e-6);
    EXPECT_NEAR(gltfCamera.perspective.aspectRatio, double(exported.options.width) / exported.options.height, 1e-12);
  }
}

TEST(ExportRoundTrip, SyntheticShotFrameByFrame) {
  TempDir dir;
  Exported exported = exportScript(dir.write("synthetic.hf", syntheticScript()), {0, 1, 2, 3, 4, 5, 6});
  expectRoundTrip(exported);
  const tinygltf::Model model = readGlb(exported.bytes);
  // A light of each kind, the AREA one as a spot (and said so); the checker's texture embedded.
  ASSERT_EQ(model.lights.size(), 4u);
  EXPECT_EQ(model.lights[0].type, "spot");
  EXPECT_NEAR(model.lights[0].spot.outerConeAngle, 25 * std::numbers::pi / 180, 1e-9);
  EXPECT_NEAR(model.lights[0].spot.innerConeAngle, 19 * std::numbers::pi / 180, 1e-9);
  EXPECT_EQ(model.lights[1].type, "spot");
  EXPECT_NEAR(model.lights[1].spot.outerConeAngle, std::numbers::pi / 2, 1e-9);
  EXPECT_EQ(model.lights[2].type, "directional");
  EXPECT_EQ(model.lights[3].type, "point");
  EXPECT_NEAR(model.lights[3].intensity, 4, 1e-9);
  EXPECT_EQ(model.images.size(), 1u);
  EXPECT_EQ(model.images[0].mimeType, "image/png");
  bool areaNoted = false;
  for (const std::string& note : exported.report.notes) areaNoted = areaNoted || note.find("AREA light panel") != std::string::npos;
  EXPECT_TRUE(areaNoted);
  // The held ball moves (its channels), the checker does not (its node's TRS only).
  int ballChannels = 0, checkerChannels = 0;
  for (const tinygltf::AnimationChannel& channel : model.animations[0].channels) {
    ballChannels += channel.target_node == nodeNamed(model, "BALL");
    checkerChannels += channel.target_node == nodeNamed(model, "CHECKER");
  }
  EXPECT_GT(ballChannels, 0);
  EXPECT_EQ(checkerChannels, 0);
}

TEST(ExportRoundTrip, GraspAppleFrames) {
  // Before the grasp, at the grasp, carried, and the last frame.
  Exported exported = exportScript(kSource / "scripts/grasp_apple.hf", {24, 120, 180, 288});
  expectRoundTrip(exported);
}

// A frame at the rest pose writes (nearly) empty targets; a hand that moves one finger writes sparse ones.
TEST(ExportDeltas, UnmovedFramesCostNothing) {
  TempDir dir;
  const std::string script = "FPS 24\nRESOLUTION 64 48\nHAND RIGHT DEFAULT DETAIL 12\nFINGER1 RIGHT INDEX FLEXION 2 2 1 40\nKEY 1 1\nKEY 2 2\n";
  Exported exported = exportScript(dir.write("still.hf", script), {24, 48});
  ASSERT_TRUE(exported.loaded->shot);
  const tinygltf::Model model = readGlb(exported.bytes);
  const tinygltf::Primitive& skin = model.meshes.at(0).primitives.at(0);
  const tinygltf::Accessor& restTarget = model.accessors.at(static_cast<std::size_t>(skin.targets.at(0).at("POSITION")));
  // At the rest pose little moves (the posed skin at zero angles is the rest mesh but for float
  // rounding and what the shot's skin jobs adjust, 283 of 3685 vertices by more than 1e-6 m at
  // DETAIL 12): no dense data, under a quarter of the vertices stored.
  EXPECT_EQ(restTarget.bufferView, -1);
  if (restTarget.sparse.isSparse) {
    EXPECT_LT(static_cast<std::size_t>(restTarget.sparse.count), restTarget.count / 4);
  }
  std::printf("rest-pose target: %d of %zu vertices stored\n", restTarget.sparse.isSparse ? restTarget.sparse.count : 0, restTarget.count);
  // Only the index finger bends: its vertices alone are stored.
  const tinygltf::Accessor& bent = model.accessors.at(static_cast<std::size_t>(skin.targets.at(1).at("POSITION")));
  EXPECT_TRUE(bent.sparse.isSparse);
  EXPECT_GT(bent.sparse.count, 0);
  EXPECT_LT(static_cast<std::size_t>(bent.sparse.count), bent.count / 2);
  expectRoundTrip(exported);
}

// Bytes per frame of grasp_apple.hf's hand (DETAIL 6): the morph targets within 2x the raw float
// positions (vertex count x 12 bytes), printed with the whole animation data's share.
TEST(ExportSize, GraspApplePerFrame) {
  Exported exported = exportScript(kSource / "scripts/grasp_apple.hf", {24, 72, 120, 168, 216, 264});
  ASSERT_TRUE(exported.loaded->shot);
  const double raw = 12.0 * double(exported.report.handVertices);
  const double targets = double(exported.report.targetBytes) / exported.report.frames;
  const double animation = double(exported.report.frameBytes) / exported.report.frames;
  std::printf("grasp_apple: %zu hand vertices (%zu skin), raw positions %.0f B/frame; morph targets %.0f B/frame (%.3fx), all animation "
              "data %.0f B/frame (%.3fx); file %zu B for %d frames; deltas %d dense, %d sparse, %d empty\n",
              exported.report.handVertices, exported.report.skinVertices, raw, targets, targets / raw, animation, animation / raw,
              exported.report.bytes, exported.report.frames, exported.report.denseDeltas, exported.report.sparseDeltas,
              exported.report.emptyDeltas);
  EXPECT_LE(targets, 2 * raw);
}

// Runs the glTF-Validator (tools/gltf-validator) on `file`: its exit status and report. Skips when
// Node.js or the validator is not installed, unless HF_REQUIRE_GLTF_VALIDATOR is set (tools/setup.sh test).
bool validatorAvailable() {
  return std::system("node --version >/dev/null 2>&1") == 0 && fs::exists(kSource / "tools/gltf-validator/node_modules/gltf-validator");
}

void expectValid(const fs::path& file, const fs::path& reportFile) {
  const std::string command = "node " + (kSource / "tools/gltf-validator/validate.mjs").string() + " " + file.string() + " > " +
                              reportFile.string() + " 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream in(reportFile);
  const std::string report((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(status, 0) << report;
  EXPECT_NE(report.find("\"numErrors\": 0"), std::string::npos) << report;
  // What is left besides errors, for docs/interop.md.
  const std::size_t summary = report.rfind(file.string() + ":");
  if (summary != std::string::npos) std::printf("%s", report.substr(summary).c_str());
}

TEST(ExportValidator, NoErrors) {
  if (!validatorAvailable()) {
    if (std::getenv("HF_REQUIRE_GLTF_VALIDATOR")) FAIL() << "the glTF-Validator is not installed: npm ci in tools/gltf-validator";
    GTEST_SKIP() << "the glTF-Validator is not installed (node, and npm ci in tools/gltf-validator): bash tools/setup.sh test does both";
  }
  TempDir dir;
  const fs::path synthetic = dir.path() / "synthetic.glb";
  Exported a = exportScript(dir.write("synthetic.hf", syntheticScript()), {0, 2, 4, 6});
  exporter::writeFileAtomically(synthetic, a.bytes);
  expectValid(synthetic, dir.path() / "synthetic.json");
  const fs::path apple = dir.path() / "grasp_apple.glb";
  Exported b = exportScript(kSource / "scripts/grasp_apple.hf", {24, 120, 288});
  exporter::writeFileAtomically(apple, b.bytes);
  expectValid(apple, dir.path() / "grasp_apple.json");
}

// Blender 3.4 (Debian's) imports the file from the command line: the hand has one shape key per
// frame and an animation drives them. Skipped where Blender is not installed.
TEST(ExportBlender, ImportsTheAnimatedHand) {
  if (std::system("blender --version >/dev/null 2>&1") != 0) GTEST_SKIP() << "blender is not on PATH: the Blender import is not checked";
  TempDir dir;
  const fs::path glb = dir.path() / "apple.glb";
  ASSERT_EQ(test::runCli({"export", (kSource / "scripts/grasp_apple.hf").string(), "-o", glb.string(), "--frames", "24,120,288", "-q"}), 0);
  const std::string python =
      // Debian 12's Blender 3.4.1 with its numpy 1.24: the glTF importer still uses np.bool, which
      // numpy 1.24 removed (docs/interop.md gives users the same line).
      "import bpy, sys, numpy\n"
      "if not hasattr(numpy, 'bool'): numpy.bool = bool\n"
      "bpy.ops.import_scene.gltf(filepath=r'" + glb.string() + "')\n"
      "hand = bpy.data.objects.get('RIGHT hand')\n"
      "keys = hand.data.shape_keys if hand else None\n"
      "blocks = len(keys.key_blocks) if keys else 0\n"
      "animated = bool(keys and keys.animation_data and keys.animation_data.action)\n"
      "print('HF_BLENDER', blocks, animated, 'CAMERA' in bpy.data.objects, 'APPLE' in bpy.data.objects)\n"
      "sys.exit(0 if blocks == 4 and animated else 3)\n";
  const fs::path pyFile = dir.write("check.py", python);
  const std::string command = "blender -b --factory-startup --python-expr \"exec(open(r'" + pyFile.string() + "').read())\" > " +
                              (dir.path() / "blender.log").string() + " 2>&1";
  const int result = std::system(command.c_str());
  std::ifstream in(dir.path() / "blender.log");
  const std::string log((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(result, 0) << log;
  EXPECT_NE(log.find("HF_BLENDER 4 True True True"), std::string::npos) << log;
}

// The command: its output, and its bad inputs (nothing written for any of them).
TEST(ExportCommand, WritesTheFile) {
  TempDir dir;
  const fs::path script = dir.write("synthetic.hf", syntheticScript());
  const fs::path glb = dir.path() / "out" / "shot.glb";
  std::string output;
  ASSERT_EQ(test::runCli({"export", script.string(), "-o", glb.string(), "--frames", "0-6x2"}, &output), 0) << output;
  EXPECT_NE(output.find("4 frames"), std::string::npos) << output;
  EXPECT_TRUE(fs::exists(glb));
  EXPECT_EQ(test::listFiles(dir.path() / "out"), std::vector<std::string>{"shot.glb"});  // no temporary left behind
  std::ifstream in(glb, std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(readGlb(bytes).meshes.at(0).primitives.at(0).targets.size(), 4u);
}

TEST(ExportCommand, Help) {
  std::string output;
  EXPECT_EQ(test::runCli({"export", "--help"}, &output), 0);
  EXPECT_NE(output.find("--frames"), std::string::npos) << output;
  EXPECT_NE(output.find("-o,--output"), std::string::npos) << output;
}

TEST(ExportCommand, BadFrames) {
  TempDir dir;
  const fs::path script = dir.write("synthetic.hf", syntheticScript());
  const fs::path glb = dir.path() / "shot.glb";
  std::string output;
  EXPECT_EQ(test::runCli({"export", script.string(), "-o", glb.string(), "--frames", "3-x"}, &output), app::kExitUsage) << output;
  EXPECT_NE(output.find("--frames"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(glb));
}

TEST(ExportCommand, MissingOrBadScript) {
  TempDir dir;
  const fs::path glb = dir.path() / "shot.glb";
  std::string output;
  EXPECT_EQ(test::runCli({"export", (dir.path() / "nope.hf").string(), "-o", glb.string()}, &output), app::kExitFailure) << output;
  EXPECT_NE(output.find("nope.hf"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(glb));
  // A script error is located: file:line:col.
  const fs::path bad = dir.write("bad.hf", "FPS 24\nHAND RIGHT DEFAULT\nSHOULDER RIGHT FLEXION 1 1 1 banana\n");
  EXPECT_EQ(test::runCli({"export", bad.string(), "-o", glb.string()}, &output), app::kExitFailure) << output;
  EXPECT_NE(output.find("bad.hf:3:"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(glb));
  // No -o: a usage error.
  EXPECT_EQ(test::runCli({"export", bad.string()}, &output), app::kExitUsage) << output;
}

TEST(ExportCommand, UnwritableOutput) {
  TempDir dir;
  const fs::path script = dir.write("synthetic.hf", syntheticScript());
  const fs::path file = dir.write("plain_file", "x");
  std::string output;
  // Under a regular file: its folder cannot be made.
  EXPECT_EQ(test::runCli({"export", script.string(), "-o", (file / "shot.glb").string(), "--frames", "0"}, &output), app::kExitFailure) << output;
  EXPECT_NE(output.find("cannot write"), std::string::npos) << output;
  // A directory in the way.
  fs::create_directories(dir.path() / "taken.glb");
  EXPECT_EQ(test::runCli({"export", script.string(), "-o", (dir.path() / "taken.glb").string(), "--frames", "0"}, &output), app::kExitFailure) << output;
  EXPECT_NE(output.find("directory"), std::string::npos) << output;
  // An existing file is replaced whole or left as it was: writeFileAtomically into a folder that
  // disappears leaves nothing behind.
  EXPECT_THROW(exporter::writeFileAtomically(dir.path() / "gone" / "x.glb", {1, 2, 3}), exporter::ExportError);
  EXPECT_FALSE(fs::exists(dir.path() / "gone"));
  const fs::path existing = dir.write("existing.glb", "old");
  exporter::writeFileAtomically(existing, {'n', 'e', 'w'});
  std::ifstream in(existing);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(in)), {}), "new");
}

}  // namespace
}  // namespace hf
