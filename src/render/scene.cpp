#include "render/scene.h"

#include <algorithm>
#include <cstring>
#include <memory>
#include <string>

namespace hf::render {

namespace {
// Embree wants a 3x4 column-major affine matrix (RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR). Imath's M44f
// stores rows for row vectors, so its row i holds what Embree calls column i.
void toEmbree(const Mat44f& m, float out[12]) {
  for (int column = 0; column < 4; ++column)
    for (int row = 0; row < 3; ++row) out[column * 3 + row] = m[column][row];
}
}  // namespace

Scene::Scene(mesh::EmbreeDevice& device, const ResourceLimits& limits) : device_(device), limits_(limits) {
  top_ = rtcNewScene(device_.handle());
  device_.check("creating the scene");
}

Scene::~Scene() {
  for (RTCGeometry g : instanceGeometries_) rtcReleaseGeometry(g);
  for (auto& d : deformables_) rtcReleaseGeometry(d->handle);
  for (Prototype& p : prototypes_) rtcReleaseScene(p.scene);
  rtcReleaseScene(top_);
}

namespace {
// The alpha of a masked material at a hit: factor times the base colour texture's alpha.
float alphaAt(const GeometryRecord& record, unsigned primitive, float u, float v) {
  float alpha = record.material.alpha;
  if (record.baseColorTexture) {
    Vec2f uv = record.uvAt(primitive, u, v);
    alpha *= record.baseColorTexture->sample(uv.x, uv.y, 0).a;
  }
  return alpha;
}

// Embree's filter for alpha-masked geometry: a candidate hit where alpha < cutoff is rejected, so
// the ray goes on (primary, shadow and occlusion rays alike).
void alphaMaskFilter(const RTCFilterFunctionNArguments* args) {
  const auto* record = static_cast<const GeometryRecord*>(args->geometryUserPtr);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    unsigned primitive = RTCHitN_primID(args->hit, args->N, i);
    float u = RTCHitN_u(args->hit, args->N, i), v = RTCHitN_v(args->hit, args->N, i);
    if (alphaAt(*record, primitive, u, v) < record->material.alphaCutoff) args->valid[i] = 0;
  }
}
}  // namespace

GeometryRecord Scene::makeRecord(const mesh::TriangleMesh& mesh) {
  GeometryRecord record{mesh.positions, mesh.normals, mesh.uvs, mesh.indices, mesh.material, nullptr, nullptr};
  auto decode = [&](const std::shared_ptr<const mesh::TextureImage>& image, Texture::Encoding encoding) -> std::shared_ptr<const Texture> {
    if (!image || mesh.uvs.empty()) return nullptr;
    return decodeTexture(image, encoding);
  };
  try {
    record.baseColorTexture = decode(mesh.material.baseColorTexture, Texture::Encoding::Srgb);
    record.normalTexture = decode(mesh.material.normalTexture, Texture::Encoding::Linear);
  } catch (const RenderError& e) {
    throw RenderError("mesh '" + mesh.name + "': " + e.what());
  }
  return record;
}

std::shared_ptr<const Texture> Scene::decodeTexture(const std::shared_ptr<const mesh::TextureImage>& image, Texture::Encoding encoding) {
  auto found = textures_.find(image.get());
  if (found != textures_.end()) return found->second;
  std::shared_ptr<const Texture> texture = Texture::decode(*image, encoding, limits_);
  textures_.emplace(image.get(), texture);
  return texture;
}

void Scene::installAlphaFilter(RTCGeometry geometry, const GeometryRecord& record) {
  if (record.material.alphaMode != mesh::AlphaMode::Mask) return;
  rtcSetGeometryUserData(geometry, const_cast<GeometryRecord*>(&record));
  rtcSetGeometryIntersectFilterFunction(geometry, &alphaMaskFilter);
  rtcSetGeometryOccludedFilterFunction(geometry, &alphaMaskFilter);
}

int Scene::addPrototype(const mesh::Model& model) {
  Prototype prototype;
  // The records first (decoding the textures may throw): their addresses are the filter
  // functions' user data and must not move.
  prototype.geometries.reserve(model.meshes.size());
  for (const mesh::TriangleMesh& mesh : model.meshes) prototype.geometries.push_back(makeRecord(mesh));
  prototype.scene = rtcNewScene(device_.handle());
  // Released if anything below throws; handed to prototypes_ at the end.
  std::unique_ptr<RTCSceneTy, void (*)(RTCScene)> owner(prototype.scene, &rtcReleaseScene);
  rtcSetSceneBuildQuality(prototype.scene, RTC_BUILD_QUALITY_HIGH);  // built once, traced often
  for (std::size_t m = 0; m < model.meshes.size(); ++m) {
    const mesh::TriangleMesh& mesh = model.meshes[m];
    RTCGeometry geometry = rtcNewGeometry(device_.handle(), RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                 3 * sizeof(float), mesh.positions.size()));
    auto* indices = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                        3 * sizeof(std::uint32_t), mesh.triangleCount()));
    try {
      device_.check("allocating mesh buffers");
    } catch (...) {
      rtcReleaseGeometry(geometry);
      throw;
    }
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) std::memcpy(vertices + 3 * i, &mesh.positions[i], 3 * sizeof(float));
    std::memcpy(indices, mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t));
    installAlphaFilter(geometry, prototype.geometries[m]);
    rtcCommitGeometry(geometry);
    unsigned id = rtcAttachGeometry(prototype.scene, geometry);
    rtcReleaseGeometry(geometry);
    if (id != m) throw RenderError("unexpected Embree geometry ID");
  }
  rtcCommitScene(prototype.scene);
  device_.check("building an object's BVH");
  prototypes_.push_back(std::move(prototype));
  owner.release();
  return static_cast<int>(prototypes_.size()) - 1;
}

int Scene::addInstance(int prototype, const Mat44f& objectToWorld, std::optional<Color3f> colorOverride, std::uint32_t objectId) {
  RTCGeometry geometry = rtcNewGeometry(device_.handle(), RTC_GEOMETRY_TYPE_INSTANCE);
  rtcSetGeometryInstancedScene(geometry, prototypes_.at(prototype).scene);
  rtcSetGeometryTimeStepCount(geometry, static_cast<unsigned>(timeSteps_));
  unsigned id = rtcAttachGeometry(top_, geometry);
  if (id != topLevel_.size()) throw RenderError("unexpected Embree instance ID");
  int index = static_cast<int>(instances_.size());
  topLevel_.push_back({index});
  instanceGeometries_.push_back(geometry);
  instances_.push_back({prototype, Mat44f(), Mat44f(), colorOverride, objectId});
  nameUnnamedObject(objectId);
  setInstanceTransform(index, objectToWorld);
  device_.check("adding an instance");
  return index;
}

int Scene::addDeformableMesh(const mesh::TriangleMesh& mesh, std::uint32_t objectId) {
  auto deformable = std::make_unique<Deformable>();
  deformable->geometry = makeRecord(mesh);  // first: decoding its textures may throw
  RTCGeometry geometry = rtcNewGeometry(device_.handle(), RTC_GEOMETRY_TYPE_TRIANGLE);
  // Refitting keeps the topology's BVH and moves its boxes: far cheaper than a rebuild per frame.
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_REFIT);
  rtcSetGeometryTimeStepCount(geometry, static_cast<unsigned>(timeSteps_));
  for (int step = 0; step < timeSteps_; ++step)
    rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, static_cast<unsigned>(step), RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                            mesh.positions.size());
  auto* indices = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                      3 * sizeof(std::uint32_t), mesh.triangleCount()));
  device_.check("allocating a deformable mesh");
  std::memcpy(indices, mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t));
  unsigned id = rtcAttachGeometry(top_, geometry);
  if (id != topLevel_.size()) throw RenderError("unexpected Embree geometry ID");
  int index = static_cast<int>(deformables_.size());
  topLevel_.push_back({index});
  Deformable& d = *deformables_.emplace_back(std::move(deformable));
  d.handle = geometry;
  installAlphaFilter(geometry, d.geometry);
  d.placement.objectId = objectId;
  nameUnnamedObject(objectId);
  rtcSetSceneFlags(top_, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(top_, RTC_BUILD_QUALITY_LOW);
  updateDeformableMesh(index, mesh.positions, mesh.normals);
  return index;
}

void Scene::updateDeformableMesh(int mesh, std::span<const Vec3f> positions, std::span<const Vec3f> normals) {
  Deformable& d = *deformables_.at(mesh);
  const bool oneStep = motionStep_ >= 0, shading = motionStep_ <= 0;
  if (positions.size() != d.geometry.positions.size() ||
      (shading && !d.geometry.normals.empty() && normals.size() != d.geometry.normals.size()))
    throw RenderError("a deformable mesh must keep its vertex count");
  if (shading) {
    if (positions.data() != d.geometry.positions.data()) std::copy(positions.begin(), positions.end(), d.geometry.positions.begin());
    if (!d.geometry.normals.empty() && normals.data() != d.geometry.normals.data())
      std::copy(normals.begin(), normals.end(), d.geometry.normals.begin());
  }
  const int firstStep = oneStep ? motionStep_ : 0, endStep = oneStep ? motionStep_ + 1 : timeSteps_;
  for (int step = firstStep; step < endStep; ++step) {
    auto* vertices = static_cast<float*>(rtcGetGeometryBufferData(d.handle, RTC_BUFFER_TYPE_VERTEX, static_cast<unsigned>(step)));
    for (std::size_t i = 0; i < positions.size(); ++i) std::memcpy(vertices + 3 * i, &positions[i], 3 * sizeof(float));
    rtcUpdateGeometryBuffer(d.handle, RTC_BUFFER_TYPE_VERTEX, static_cast<unsigned>(step));
  }
  rtcCommitGeometry(d.handle);
  device_.check("updating a deformable mesh");
}

void Scene::setInstanceTransform(int instance, const Mat44f& objectToWorld) { setInstanceMotion(instance, std::span<const Mat44f>(&objectToWorld, 1)); }

void Scene::setInstanceMotion(int instance, std::span<const Mat44f> objectToWorldSteps) {
  if (objectToWorldSteps.size() != 1 && objectToWorldSteps.size() != static_cast<std::size_t>(timeSteps_))
    throw RenderError("an instance needs one transform, or one per time step");
  // Instance indices and Embree IDs differ once deformable meshes share the top-level scene.
  InstanceRecord& record = instances_.at(instance);
  record.objectToWorld = objectToWorldSteps.front();
  record.normalToWorld = normalMatrix(record.objectToWorld);
  RTCGeometry geometry = instanceGeometries_[instance];
  // Every instance has every time step, a still one too: an instance with one step beside moving
  // ones measured slower (camera_bench: 2.35 x the pinhole's CPU time against 1.98 x), Embree then
  // keeping still and moving instances in two top-level structures that every ray traverses.
  for (int step = 0; step < timeSteps_; ++step) {
    float affine[12];
    toEmbree(objectToWorldSteps[objectToWorldSteps.size() == 1 ? 0 : static_cast<std::size_t>(step)], affine);
    rtcSetGeometryTransform(geometry, static_cast<unsigned>(step), RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, affine);
  }
  rtcCommitGeometry(geometry);
}

void Scene::setTimeSteps(int steps) {
  if (steps < 1 || steps > kMaxTimeSteps) throw RenderError("time steps must be 1 to " + std::to_string(kMaxTimeSteps));
  if (!topLevel_.empty() && steps != timeSteps_) throw RenderError("time steps must be set before any instance or deformable mesh is added");
  timeSteps_ = steps;
}

void Scene::selectMotionStep(int step) {
  if (step < -1 || step >= timeSteps_) throw RenderError("no such time step");
  motionStep_ = step;
}

void Scene::commit() {
  rtcCommitScene(top_);
  device_.check("committing the scene");
}

void Scene::setCryptomatteNames(std::uint32_t objectId, const CryptomatteObjectNames& names) {
  if (objectId >= cryptomatteIds_.size()) {
    cryptomatteNames_.resize(objectId + 1);
    cryptomatteIds_.resize(objectId + 1);
  }
  cryptomatteNames_[objectId] = names;
  cryptomatteIds_[objectId] = CryptomatteObjectIds(names);
}

void Scene::nameUnnamedObject(std::uint32_t objectId) {
  if (objectId < cryptomatteNames_.size() && !cryptomatteNames_[objectId].object.empty()) return;
  const std::string name = "object " + std::to_string(objectId);
  setCryptomatteNames(objectId, {name, name, {}});
}

}  // namespace hf::render
