#include "export/gltf_export.h"

#include "core/math.h"
#include "export/glb_builder.h"
#include "image/temporary_files.h"
#include "mesh/mesh.h"
#include "render/renderer.h"
#include "script/program.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <system_error>

namespace hf::exporter {

namespace fs = std::filesystem;

namespace {

// A node's translation, rotation (x, y, z, w) and scale.
struct Trs {
  Vec3d t{0, 0, 0};
  std::vector<double> r{0, 0, 0, 1};
  Vec3d s{1, 1, 1};
};

Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }

// Imath's row-vector matrix (p' = p M: row i is the image of axis i, row 3 the translation).
Trs decompose(const Mat44f& m) {
  Trs trs;
  trs.t = Vec3d(m[3][0], m[3][1], m[3][2]);
  Vec3d axes[3];
  for (int i = 0; i < 3; ++i) {
    axes[i] = Vec3d(m[i][0], m[i][1], m[i][2]);
    trs.s[i] = axes[i].length();
    if (trs.s[i] > 0) axes[i] /= trs.s[i];
  }
  trs.r = quaternionFromAxes(axes[0], axes[1], axes[2]);
  return trs;
}

// glTF's cameras and lights look down their node's -Z: the rotation taking -Z to `forward`, +Y
// as near `up` as it can be.
std::vector<double> rotationLookingAlong(Vec3d forward, Vec3d up) {
  forward.normalize();
  Vec3d right = forward.cross(up);
  if (right.length() < 1e-9) right = forward.cross(std::abs(forward.y) < 0.9 ? Vec3d(0, 1, 0) : Vec3d(1, 0, 0));
  right.normalize();
  const Vec3d trueUp = right.cross(forward);
  return quaternionFromAxes(right, trueUp, -forward);
}

Trs cameraTrs(const render::Camera& camera) {
  Trs trs;
  trs.t = toDouble(camera.eye);
  trs.r = rotationLookingAlong(toDouble(camera.lookAt - camera.eye), toDouble(camera.up));
  return trs;
}

// Keys of a node's transform, one per exported frame.
struct TrsTrack {
  std::vector<float> t, r, s;
  void push(const Trs& trs) {
    t.insert(t.end(), {float(trs.t.x), float(trs.t.y), float(trs.t.z)});
    r.insert(r.end(), {float(trs.r[0]), float(trs.r[1]), float(trs.r[2]), float(trs.r[3])});
    s.insert(s.end(), {float(trs.s.x), float(trs.s.y), float(trs.s.z)});
  }
  // Whether all keys are the first's (component-wise).
  static bool still(const std::vector<float>& values, std::size_t width) {
    for (std::size_t i = width; i < values.size(); ++i)
      if (values[i] != values[i % width]) return false;
    return true;
  }
};

void setNodeTrs(tinygltf::Node& node, const TrsTrack& track) {
  node.translation = {track.t[0], track.t[1], track.t[2]};
  node.rotation = {track.r[0], track.r[1], track.r[2], track.r[3]};
  node.scale = {track.s[0], track.s[1], track.s[2]};
  if (node.scale == std::vector<double>{1, 1, 1}) node.scale.clear();
}

// Channels for what moves of `node`'s track (LINEAR: slerp for the rotation); the rest stays the node's.
void addTrsChannels(GlbBuilder& builder, tinygltf::Animation& animation, int node, int input, const TrsTrack& track) {
  const struct {
    const std::vector<float>* values;
    int type, width;
    const char* path;
  } parts[] = {{&track.t, TINYGLTF_TYPE_VEC3, 3, "translation"}, {&track.r, TINYGLTF_TYPE_VEC4, 4, "rotation"}, {&track.s, TINYGLTF_TYPE_VEC3, 3, "scale"}};
  for (const auto& part : parts) {
    if (TrsTrack::still(*part.values, static_cast<std::size_t>(part.width))) continue;
    tinygltf::AnimationSampler sampler;
    sampler.input = input;
    sampler.output = builder.addFloats(*part.values, part.type, part.width, false, 0);
    sampler.interpolation = "LINEAR";
    animation.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = static_cast<int>(animation.samplers.size() - 1);
    channel.target_node = node;
    channel.target_path = part.path;
    animation.channels.push_back(channel);
  }
}

// One hand being exported: its rest surfaces (the base of the morph targets) and each frame's
// target accessors.
struct HandExport {
  std::string name;
  const mesh::TriangleMesh* skin = nullptr;
  const mesh::TriangleMesh* nails = nullptr;
  bool normals = false;  // the skin's NORMAL deltas are written
  std::vector<std::map<std::string, int>> skinTargets, nailTargets;
};

std::vector<Vec3f> deltas(std::span<const Vec3f> now, std::span<const Vec3f> rest) {
  std::vector<Vec3f> out(rest.size(), Vec3f(0));
  for (std::size_t v = 0; v < rest.size() && v < now.size(); ++v) out[v] = now[v] - rest[v];
  return out;
}

std::string frameName(int frame) {
  char text[32];
  std::snprintf(text, sizeof text, "frame %04d", frame);
  return text;
}

// The KHR_lights_punctual light and its node for one of the renderer's lights.
void addLight(GlbBuilder& builder, const render::Light& light, const std::string& name) {
  tinygltf::Light out;
  out.name = name;
  const float peak = std::max({light.intensity.x, light.intensity.y, light.intensity.z});
  out.intensity = peak;
  out.color = peak > 0 ? std::vector<double>{light.intensity.x / peak, light.intensity.y / peak, light.intensity.z / peak} : std::vector<double>{1, 1, 1};
  tinygltf::Node node;
  node.name = name;
  Vec3d position = toDouble(light.position), direction = toDouble(light.direction);
  constexpr double kDegrees = std::numbers::pi / 180;
  switch (light.type) {
    case render::LightType::Point: out.type = "point"; break;
    case render::LightType::Sun: out.type = "directional"; break;
    case render::LightType::Spot:
      out.type = "spot";
      out.spot.outerConeAngle = std::min(90.0, double(light.coneAngleDegrees)) * kDegrees;
      out.spot.innerConeAngle = std::max(0.0, double(light.coneAngleDegrees - light.coneSoftnessDegrees)) * kDegrees;
      if (out.spot.innerConeAngle >= out.spot.outerConeAngle) out.spot.innerConeAngle = 0.999 * out.spot.outerConeAngle;
      break;
    case render::LightType::Area:
      // glTF has no area light: a spot at the rectangle's centre lighting its half-space.
      out.type = "spot";
      out.spot.innerConeAngle = 0;
      out.spot.outerConeAngle = std::numbers::pi / 2;
      position += toDouble(light.edgeU + light.edgeV) * 0.5;
      direction = toDouble(light.edgeU.cross(light.edgeV));
      builder.note("AREA light " + name + " written as a spot light at its centre with a 90 degree cone (glTF has no area light)");
      break;
  }
  if (out.type != "point") node.rotation = rotationLookingAlong(direction, Vec3d(0, 1, 0));
  if (out.type != "directional") node.translation = {position.x, position.y, position.z};
  builder.model.lights.push_back(out);
  tinygltf::Value::Object reference;
  reference["light"] = tinygltf::Value(static_cast<int>(builder.model.lights.size() - 1));
  node.extensions["KHR_lights_punctual"] = tinygltf::Value(reference);
  builder.model.nodes.push_back(node);
}

tinygltf::Value stringArray(const std::vector<std::string>& strings) {
  tinygltf::Value::Array array;
  for (const std::string& s : strings) array.emplace_back(s);
  return tinygltf::Value(array);
}

}  // namespace

// Long: the export's one pass over the frames, with the hands, objects and camera sampled side by
// side (each frame posed once), then the nodes and the animation built from what was sampled.
std::vector<unsigned char> exportGlb(shot::Shot& shot, const GltfExportOptions& options, GltfExportReport* report) {
  const std::vector<int>& frames = options.frames;
  if (frames.empty()) throw ExportError("no frames to export");
  for (std::size_t i = 1; i < frames.size(); ++i)
    if (frames[i] <= frames[i - 1]) throw ExportError("the frames to export must ascend without repeats");
  if (options.width <= 0 || options.height <= 0) throw ExportError("the image size must be positive");
  GlbBuilder builder;
  tinygltf::Model& model = builder.model;
  const script::Program& program = shot.program();
  const double fps = shot.timeline().fps();
  const std::size_t count = frames.size();

  // The hands' bases: their rest meshes (as hands() gives them before any frame is posed).
  std::vector<HandExport> hands;
  std::vector<tinygltf::Mesh> handMeshes;
  for (const shot::Shot::HandView& view : shot.hands()) {
    HandExport hand;
    hand.name = std::string(view.side == script::Side::Left ? "LEFT" : "RIGHT") + " hand";
    hand.skin = &view.model->skin;
    hand.nails = view.model->nails.positions.empty() ? nullptr : &view.model->nails;
    tinygltf::Mesh mesh;
    mesh.name = hand.name;
    tinygltf::Primitive skin = addPrimitive(builder, *hand.skin, std::nullopt);
    hand.normals = skin.attributes.count("NORMAL") > 0 && view.normals.size() == hand.skin->positions.size();
    mesh.primitives.push_back(skin);
    if (hand.nails) {
      mesh::TriangleMesh nails = *hand.nails;
      nails.normals.clear();  // the nails' deformed normals are not kept: glTF readers compute flat ones
      mesh.primitives.push_back(addPrimitive(builder, nails, std::nullopt));
    }
    hands.push_back(std::move(hand));
    handMeshes.push_back(std::move(mesh));
  }

  // The objects' meshes (before the frames, so that frameBytes counts only what grows with them).
  std::vector<tinygltf::Mesh> objectMeshes(shot.objectModels().size());
  for (std::size_t o = 0; o < objectMeshes.size(); ++o) {
    objectMeshes[o].name = program.objects[o].name;
    for (const mesh::TriangleMesh& part : shot.objectModels()[o].meshes)
      objectMeshes[o].primitives.push_back(addPrimitive(builder, part, program.objects[o].color));
  }

  // Every frame posed once: the hands' targets, the objects' and the camera's transforms.
  const std::size_t dataStart = builder.bufferBytes();
  DeltaCounts counts;
  std::size_t targetBytes = 0;
  std::vector<TrsTrack> objectTracks(shot.objectModels().size());
  TrsTrack cameraTrack;
  std::vector<float> times;
  float yfov = 0;
  for (int frame : frames) {
    shot.prepareFrame(frame);
    times.push_back(static_cast<float>(frame / fps));
    const std::vector<shot::Shot::HandView> views = shot.hands();
    for (std::size_t h = 0; h < hands.size(); ++h) {
      HandExport& hand = hands[h];
      const std::size_t before = builder.bufferBytes();
      std::map<std::string, int> skin;
      skin["POSITION"] = builder.addDelta(deltas(views[h].positions, hand.skin->positions), counts);
      if (hand.normals) skin["NORMAL"] = builder.addDelta(deltas(views[h].normals, hand.skin->normals), counts);
      hand.skinTargets.push_back(skin);
      if (hand.nails) hand.nailTargets.push_back({{"POSITION", builder.addDelta(deltas(views[h].nails, hand.nails->positions), counts)}});
      targetBytes += builder.bufferBytes() - before;
    }
    for (std::size_t o = 0; o < objectTracks.size(); ++o) objectTracks[o].push(decompose(shot.objectTransforms()[o]));
    const render::Camera camera = shot.cameraAt(frame);
    cameraTrack.push(cameraTrs(camera));
    const float fov = 2 * std::atan(render::tanHalfVerticalFov(camera, options.width, options.height));
    if (frame == frames.front()) yfov = fov;
    else if (fov != yfov) builder.note("the camera's field of view is animated; glTF cannot animate it: the first frame's is written");
  }

  tinygltf::Scene scene;
  scene.name = "shot";
  tinygltf::Animation animation;
  animation.name = "shot";
  const int input = builder.addFloats(times, TINYGLTF_TYPE_SCALAR, 1, true, 0);

  // The hands: one node each, its weights stepping through the targets (one output for all).
  std::vector<std::uint8_t> weights(count * count, 0);
  for (std::size_t k = 0; k < count; ++k) weights[k * count + k] = 255;
  const int weightsOutput = hands.empty() ? -1 : builder.addWeights(weights);
  std::vector<std::string> targetNames;
  for (int frame : frames) targetNames.push_back(frameName(frame));
  for (std::size_t h = 0; h < hands.size(); ++h) {
    tinygltf::Mesh& mesh = handMeshes[h];
    mesh.primitives[0].targets = hands[h].skinTargets;
    if (hands[h].nails) mesh.primitives[1].targets = hands[h].nailTargets;
    mesh.weights.assign(count, 0.0);
    tinygltf::Value::Object extras;
    extras["targetNames"] = stringArray(targetNames);
    mesh.extras = tinygltf::Value(extras);
    model.meshes.push_back(mesh);
    tinygltf::Node node;
    node.name = hands[h].name;
    node.mesh = static_cast<int>(model.meshes.size() - 1);
    model.nodes.push_back(node);
    const int nodeIndex = static_cast<int>(model.nodes.size() - 1);
    scene.nodes.push_back(nodeIndex);
    tinygltf::AnimationSampler sampler;
    sampler.input = input;
    sampler.output = weightsOutput;
    sampler.interpolation = "LINEAR";
    animation.samplers.push_back(sampler);
    tinygltf::AnimationChannel channel;
    channel.sampler = static_cast<int>(animation.samplers.size() - 1);
    channel.target_node = nodeIndex;
    channel.target_path = "weights";
    animation.channels.push_back(channel);
  }

  // The objects: their assets at their size, their transforms.
  for (std::size_t o = 0; o < objectTracks.size(); ++o) {
    if (objectMeshes[o].primitives.empty()) continue;  // failed to load (reported by the shot)
    const script::ObjectDecl& decl = program.objects[o];
    model.meshes.push_back(objectMeshes[o]);
    tinygltf::Node node;
    node.name = decl.name;
    node.mesh = static_cast<int>(model.meshes.size() - 1);
    setNodeTrs(node, objectTracks[o]);
    model.nodes.push_back(node);
    scene.nodes.push_back(static_cast<int>(model.nodes.size() - 1));
    addTrsChannels(builder, animation, scene.nodes.back(), input, objectTracks[o]);
  }

  // The camera.
  tinygltf::Camera camera;
  camera.name = "CAMERA";
  camera.type = "perspective";
  camera.perspective.yfov = yfov;
  camera.perspective.aspectRatio = double(options.width) / options.height;
  camera.perspective.znear = 0.01;
  camera.perspective.zfar = 1000;
  model.cameras.push_back(camera);
  tinygltf::Node cameraNode;
  cameraNode.name = "CAMERA";
  cameraNode.camera = 0;
  setNodeTrs(cameraNode, cameraTrack);
  model.nodes.push_back(cameraNode);
  scene.nodes.push_back(static_cast<int>(model.nodes.size() - 1));
  addTrsChannels(builder, animation, scene.nodes.back(), input, cameraTrack);

  // The lights the renderer uses (the script's in order, or the three-point default).
  const std::vector<render::Light>& lights = shot.lighting().lights;
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const std::string name = lights.size() == program.lights.size() ? program.lights[i].name : "default light " + std::to_string(i + 1);
    addLight(builder, lights[i], name);
    scene.nodes.push_back(static_cast<int>(model.nodes.size() - 1));
  }
  if (shot.lighting().environment) builder.note("the ENVIRONMENT map and the ambient light are not exported (glTF has no environment light)");

  model.animations.push_back(animation);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  tinygltf::Value::Object assetExtras;
  assetExtras["fps"] = tinygltf::Value(fps);
  assetExtras["frames"] = tinygltf::Value(static_cast<int>(count));
  model.asset.extras = tinygltf::Value(assetExtras);

  const std::size_t frameBytes = builder.bufferBytes() - dataStart;
  std::ostringstream stream;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, stream, false, true)) throw ExportError("tinygltf could not write the glTF binary");
  const std::string text = stream.str();
  if (report) {
    report->bytes = text.size();
    report->frameBytes = frameBytes;
    report->targetBytes = targetBytes;
    report->frames = static_cast<int>(count);
    report->handVertices = report->skinVertices = 0;
    for (const HandExport& hand : hands) {
      report->skinVertices += hand.skin->positions.size();
      report->handVertices += hand.skin->positions.size() + (hand.nails ? hand.nails->positions.size() : 0);
    }
    report->denseDeltas = counts.dense;
    report->sparseDeltas = counts.sparse;
    report->emptyDeltas = counts.empty;
    report->notes = builder.notes;
  }
  return std::vector<unsigned char>(text.begin(), text.end());
}

void writeFileAtomically(const fs::path& path, const std::vector<unsigned char>& bytes) {
  const auto fail = [&](const std::string& what, int error) {
    throw ExportError("cannot write " + path.string() + ": " + what + (error ? " (" + std::error_code(error, std::generic_category()).message() + ")" : ""));
  };
  if (path.empty()) fail("no file name", 0);
  std::error_code ec;
  if (fs::is_directory(path, ec)) fail("it is a directory", 0);
  // Hidden, beside the final file (rename is atomic within one file system), unique per call.
  static std::atomic<unsigned> counter{0};
  const std::string suffix = ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
  const fs::path temporary = path.parent_path() / ("." + path.filename().string().substr(0, 200) + suffix);
  image::TemporaryFile listed(temporary.c_str());  // an interrupted process removes it
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) fail("cannot create a temporary file in its folder", errno);
  std::size_t written = 0;
  int error = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = n < 0 ? errno : EIO;
      break;
    }
    written += static_cast<std::size_t>(n);
  }
  if (!error && ::fsync(fd) != 0) error = errno;
  if (::close(fd) != 0 && !error) error = errno;
  if (!error) {
    fs::rename(temporary, path, ec);
    if (!ec) return;
    error = ec.value();
  }
  fs::remove(temporary, ec);
  fail("the file is left as it was", error);
}

}  // namespace hf::exporter
