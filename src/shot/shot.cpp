#include "shot/shot.h"

#include "core/tbb_parallel_for.h"
#include "mesh/gltf_loader.h"
#include "hand/hand_rig.h"
#include "hand/skinned_gltf.h"
#include "mesh/primitives.h"
#include "script/resolve.h"
#include "skeleton/forward_kinematics.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <cstdio>
#include <iterator>
#include <limits>
#include <map>

namespace hf::shot {

render::Lighting defaultLighting(const render::Camera& camera) {
  // Three-point lighting around what the camera looks at, placed in the camera's frame so that
  // any framing gets it: a soft key (an area light) above and to the camera's left, a dimmer,
  // larger fill to its right, and a rim from behind the subject.
  const Vec3f target = camera.lookAt;
  Vec3f back = camera.eye - camera.lookAt;
  const float distance = std::max(back.length(), 0.1f);
  back /= distance;
  Vec3f right = (camera.up % back).normalized();
  if (!(right.length() > 0.5f)) right = Vec3f(1, 0, 0);
  const Vec3f up = (back % right).normalized();
  auto area = [&](Vec3f direction, float size, float intensity) {
    direction.normalize();
    const Vec3f centre = target + direction * distance;
    // Its edges span a square facing the target: u x v points back at it.
    Vec3f u = (up % direction);
    if (u.length() < 1e-6f) u = right;
    u = u.normalized() * size;
    const Vec3f v = (direction % u).normalized() * size;
    render::Light light;
    light.type = render::LightType::Area;
    light.position = centre - (u + v) * 0.5f;
    light.edgeU = u;
    light.edgeV = v;
    if (((u % v) ^ direction) > 0) std::swap(light.edgeU, light.edgeV);  // emit towards the target
    light.intensity = Color3f(intensity * distance * distance);
    return light;
  };
  render::Lighting lighting;
  render::Light key = area(back - right * 0.8f + up * 0.9f, 0.35f * distance, 2.4f);
  key.intensity *= Color3f(1.0f, 0.96f, 0.9f);
  render::Light fill = area(back + right * 1.2f + up * 0.2f, 0.6f * distance, 0.6f);
  fill.intensity *= Color3f(0.85f, 0.9f, 1.0f);
  render::Light rim;
  rim.type = render::LightType::Sun;
  rim.direction = (back * 1.2f - up * 0.9f + right * 0.3f).normalized();
  rim.intensity = Color3f(0.9f);
  lighting.lights = {key, fill, rim};
  return lighting;
}

render::Light toRenderLight(const script::LightDecl& decl) {
  render::Light light;
  switch (decl.kind) {
    case script::LightKind::Point: light.type = render::LightType::Point; break;
    case script::LightKind::Sun: light.type = render::LightType::Sun; break;
    case script::LightKind::Spot: light.type = render::LightType::Spot; break;
    case script::LightKind::Area: light.type = render::LightType::Area; break;
  }
  light.position = decl.position;
  light.direction = decl.direction;
  light.edgeU = decl.edgeU;
  light.edgeV = decl.edgeV;
  light.coneAngleDegrees = decl.coneAngle;
  light.coneSoftnessDegrees = decl.coneSoftness;
  light.intensity = decl.color * decl.intensity;
  return light;
}

// A MATERIAL command's image files, read once however many meshes and hands it restyles.
struct MaterialImages {
  std::shared_ptr<const mesh::TextureImage> baseColor, normal;
  bool ok = true;  // false: a file could not be read (reported at its name)
};

namespace {
// A TEXTURE or NORMALMAP file of a MATERIAL command, read into memory as the glTF loader keeps
// its images (under the asset policy's size limit) and decoded at once (under its pixel limit),
// so that a broken file is an error even on a mesh without texture coordinates.
std::shared_ptr<const mesh::TextureImage> readTextureFile(const std::filesystem::path& file, render::Scene& scene,
                                                           render::Texture::Encoding encoding, const ResourceLimits& limits) {
  auto image = std::make_shared<mesh::TextureImage>();
  image->name = file.filename().string();
  image->file = file;
  image->encoded = mesh::readAssetFile(file, limits.assetBytes);
  if (image->encoded.empty()) throw std::runtime_error(file.string() + " is empty");
  scene.decodeTexture(image, encoding);
  return image;
}

// Reads every MATERIAL command's TEXTURE and NORMALMAP, reporting an unreadable file at the place
// its name was written.
std::vector<MaterialImages> readMaterialImages(const script::Program& program, render::Scene& scene, script::Diagnostics& diagnostics) {
  std::vector<MaterialImages> images(program.materials.size());
  for (std::size_t i = 0; i < program.materials.size(); ++i) {
    const script::MaterialDecl& m = program.materials[i];
    auto read = [&](const std::optional<std::filesystem::path>& file, const script::FileLoc& loc, const char* setting,
                    render::Texture::Encoding encoding) {
      std::shared_ptr<const mesh::TextureImage> image;
      if (!file) return image;
      try {
        image = readTextureFile(*file, scene, encoding, program.limits);
      } catch (const std::exception& e) {
        diagnostics.error(loc, 1, std::string("MATERIAL ") + setting + ": " + e.what());
        images[i].ok = false;
      }
      return image;
    };
    images[i].baseColor = read(m.texture, m.textureLoc, "TEXTURE", render::Texture::Encoding::Srgb);
    images[i].normal = read(m.normalMap, m.normalMapLoc, "NORMALMAP", render::Texture::Encoding::Linear);
  }
  return images;
}

// Applies a MATERIAL command's settings (its images read by readMaterialImages) to one material.
void applyMaterial(const script::MaterialDecl& m, const MaterialImages& images, mesh::Material& material) {
  if (m.baseColor) material.baseColor = *m.baseColor;
  if (m.metallic) material.metallic = *m.metallic;
  if (m.roughness) material.roughness = *m.roughness;
  if (m.wrap) {
    material.wrap = *m.wrap;
    material.shading = *m.wrap > 0 ? mesh::ShadingModel::Skin : material.shading;
  }
  if (m.subsurfaceColor) material.subsurfaceColor = *m.subsurfaceColor;
  if (images.baseColor) material.baseColorTexture = images.baseColor;
  if (images.normal) material.normalTexture = images.normal;
  if (m.normalScale) material.normalScale = *m.normalScale;
  if (m.alphaCutoff) {
    material.alphaMode = mesh::AlphaMode::Mask;
    material.alphaCutoff = *m.alphaCutoff;
  }
}

// The renderer's skin and nail looks, applied to every hand before MATERIAL SKIN / NAILS.
void applyHandPresets(hand::HandModel& hand) {
  mesh::Material& skin = hand.skin.material;
  skin.shading = mesh::ShadingModel::Skin;
  skin.wrap = 0.35f;
  skin.subsurfaceColor = Color3f(1.0f, 0.45f, 0.35f);
  mesh::Material& nails = hand.nails.material;
  nails.baseColor = Color3f(0.85f, 0.66f, 0.62f);
  nails.metallic = 0.0f;
  nails.roughness = 0.25f;
  nails.shading = mesh::ShadingModel::Skin;  // a thin nail over skin: a little of the skin's glow
  nails.wrap = 0.15f;
  nails.subsurfaceColor = Color3f(1.0f, 0.6f, 0.55f);
}
// What makes two objects' prototypes the same: the asset (its file, or the kind of primitive)
// and the MATERIAL commands applied to it. Placement, size (of a primitive) and COLOR are the
// instance's.
std::string assetIdentity(const script::ObjectDecl& object, const std::vector<std::size_t>& materials) {
  std::string key;
  switch (object.shape) {
    case script::ObjectShape::File: key = "file " + object.file.string(); break;
    case script::ObjectShape::Sphere: key = "sphere"; break;
    case script::ObjectShape::Box: key = "box"; break;
    case script::ObjectShape::Plane: key = "plane"; break;
  }
  key += " materials";
  for (std::size_t m : materials) {
    key += ' ';
    key += std::to_string(m);
  }
  return key;
}

// A primitive's prototype is its unit shape (a sphere of radius 1, a 1 m box, a 1 m plane), sized
// by the instance transform: the scale that takes the unit shape to the object's (1 for a file).
Vec3f unitShapeScale(const script::ObjectDecl& object) {
  switch (object.shape) {
    case script::ObjectShape::File: break;
    case script::ObjectShape::Sphere: return Vec3f(object.radius);
    case script::ObjectShape::Box: return object.size;
    case script::ObjectShape::Plane: return Vec3f(object.size.x, 1.0f, object.size.x);  // a square in XZ
  }
  return Vec3f(1.0f);
}
mesh::TriangleMesh unitShape(script::ObjectShape shape) {
  switch (shape) {
    case script::ObjectShape::Sphere: return mesh::makeSphere(1.0f);
    case script::ObjectShape::Box: return mesh::makeBox(Vec3f(1.0f));
    default: return mesh::makePlane(1.0f);
  }
}
}  // namespace

Shot::Shot(const script::Program& program, mesh::EmbreeDevice& device, script::Diagnostics& diagnostics, bool skeletonView)
    : device_(device), program_(program), scene_(std::make_unique<render::Scene>(device, program.limits)) {
  timeline_.emplace(program_);
  const std::vector<MaterialImages> materialImages = readMaterialImages(program, *scene_, diagnostics);
  const mesh::AssetPolicy assetPolicy{program.limits, program.assetFolders};
  // The id AOV's next value: the objects take theirs first, then each hand's skin and nails, then
  // the skeleton view (idNames_ lists them in that order).
  std::uint32_t objectId = 1;
  loadObjects(materialImages, assetPolicy, objectId, diagnostics);
  // The actor: a hand and arm for each side the script declares with HAND. A glTF hand is loaded
  // and placed first: the skeleton's hand on that side comes from its joints.
  const skeleton::Skeleton defaultSkeleton = skeleton::buildDefaultSkeleton(program);
  std::optional<hand::RiggedHand> rigged[2];
  rigGltfHands(defaultSkeleton, assetPolicy, rigged, diagnostics);
  buildActorSkeleton(rigged);
  buildHands(defaultSkeleton, rigged, materialImages, skeletonView, objectId, diagnostics);
  solveContacts(diagnostics);
  planObjectMotions();
  if (skeletonView) addSkeletonView(objectId);
  scene_->commit();
  checkCamera(diagnostics);
  buildLighting(diagnostics);
}

void Shot::loadObjects(const std::vector<MaterialImages>& materialImages, const mesh::AssetPolicy& assetPolicy, std::uint32_t& objectId,
                       script::Diagnostics& diagnostics) {
  const script::Program& program = program_;
  objectModels_.resize(program.objects.size());
  objectInstances_.assign(program.objects.size(), -1);
  for (const script::ObjectDecl& object : program.objects) objectWorld_.push_back(objectTransform(object.at, object.rotate, object.scale));
  // Each object's MATERIAL commands, in script order (the resolver linked them by index).
  std::vector<std::vector<std::size_t>> materialsOf(program.objects.size());
  for (std::size_t i = 0; i < program.materials.size(); ++i) {
    const script::MaterialDecl& m = program.materials[i];
    if (m.target == script::MaterialTarget::Object && m.objectIndex >= 0 && static_cast<std::size_t>(m.objectIndex) < materialsOf.size())
      materialsOf[static_cast<std::size_t>(m.objectIndex)].push_back(i);
  }
  // Objects made of the same asset with the same MATERIAL commands share one prototype (its
  // meshes and BVH are built once), primitives whatever their size: a thousand spheres cost one
  // sphere in the scene, not a thousand (each 3968-facet sphere was 470 KB there and a BVH build of
  // several milliseconds). Each object keeps its own asset at its size (objectModels_).
  std::map<std::string, int> prototypeOfAsset;
  objectShapes_.assign(program.objects.size(), Mat44f());
  for (const script::ObjectDecl& object : program.objects) {
    mesh::Model asset;
    try {
      switch (object.shape) {
        case script::ObjectShape::File: asset = mesh::loadGltf(object.file, assetPolicy); break;
        case script::ObjectShape::Sphere: asset.meshes.push_back(mesh::makeSphere(object.radius)); break;
        case script::ObjectShape::Box: asset.meshes.push_back(mesh::makeBox(object.size)); break;
        case script::ObjectShape::Plane: asset.meshes.push_back(mesh::makePlane(object.size.x)); break;
      }
    } catch (const std::exception& e) {
      const script::FileLoc& loc = object.shape == script::ObjectShape::File ? object.fileLoc : object.loc;
      diagnostics.error(loc, 1, "OBJECT " + object.name + ": " + e.what());
      continue;
    }
    const std::size_t index = static_cast<std::size_t>(&object - program.objects.data());
    // MATERIAL overrides, in script order (a later one wins).
    bool materialsOk = true;
    for (std::size_t i : materialsOf[index]) {
      materialsOk = materialsOk && materialImages[i].ok;
      for (mesh::TriangleMesh& mesh : asset.meshes) applyMaterial(program.materials[i], materialImages[i], mesh.material);
    }
    if (!materialsOk) continue;  // its unreadable file is reported already
    const std::string assetKey = assetIdentity(object, materialsOf[index]);
    auto shared = prototypeOfAsset.find(assetKey);
    int prototype = shared != prototypeOfAsset.end() ? shared->second : -1;
    if (prototype < 0) {
      try {
        if (object.shape == script::ObjectShape::File) {
          prototype = scene_->addPrototype(asset);
        } else {
          mesh::Model unit;
          unit.meshes.push_back(unitShape(object.shape));
          for (std::size_t i : materialsOf[index]) applyMaterial(program.materials[i], materialImages[i], unit.meshes[0].material);
          prototype = scene_->addPrototype(unit);
        }
      } catch (const std::runtime_error& e) {  // render::RenderError or mesh::EmbreeError
        const script::FileLoc& loc = object.shape == script::ObjectShape::File ? object.fileLoc : object.loc;
        diagnostics.error(loc, 1, "OBJECT " + object.name + ": " + e.what());
        continue;
      }
      prototypeOfAsset.emplace(assetKey, prototype);
    }
    idNames_.emplace_back(std::to_string(objectId) + "=" + object.name);
    objectShapes_[index].setScale(unitShapeScale(object));
    objectInstances_[index] = scene_->addInstance(prototype, objectShapes_[index] * objectWorld_[index], object.color, objectId++);
    objectModels_[index] = std::move(asset);
  }
}

void Shot::rigGltfHands(const skeleton::Skeleton& defaultSkeleton, const mesh::AssetPolicy& assetPolicy,
                        std::optional<hand::RiggedHand> (&rigged)[2], script::Diagnostics& diagnostics) const {
  for (int side = 0; side < 2; ++side) {
    const std::optional<script::HandDecl>& decl = program_.hands[side];
    if (!decl || decl->procedural) continue;
    try {
      const hand::SkinnedHand skin = hand::loadSkinnedGltf(decl->file, assetPolicy);
      // RIG MAP lines naming a node the skin lacks: reported where they are written.
      std::vector<hand::RigMapping> mappings;
      bool mappingsOk = true;
      for (const script::RigMapping& m : program_.rigMappings) {
        if (static_cast<int>(m.joint.side) != side) continue;
        bool found = false;
        for (const hand::SkinJoint& joint : skin.joints) found = found || joint.name == m.node;
        if (!found) {
          diagnostics.error(m.loc, 3, "RIG MAP: " + decl->file.string() + " has no skin joint named '" + m.node + "'");
          mappingsOk = false;
        }
        mappings.push_back({m.joint, m.node});
      }
      if (!mappingsOk) continue;
      rigged[side] = hand::rigSkinnedHand(skin, static_cast<script::Side>(side), defaultSkeleton, mappings);
      for (const std::string& message : rigged[side]->messages) diagnostics.warning(decl->loc, 4, "HAND: " + message);
    } catch (const std::exception& e) {
      // AssetError messages start with the file's path.
      diagnostics.error(decl->loc, 4, "HAND " + std::string(script::kSideNames[side]) + ": " + e.what());
    }
  }
}

void Shot::buildActorSkeleton(const std::optional<hand::RiggedHand> (&rigged)[2]) {
  std::optional<skeleton::HandLayout> layouts[2];
  for (int side = 0; side < 2; ++side)
    if (rigged[side]) layouts[side] = rigged[side]->layout;
  skeleton_ = skeleton::buildSkeleton(program_, layouts);
  actor_ = skeleton::actorTransform(program_);
  worldFrames_.resize(skeleton_.size());
  verticalFlexion_.resize(skeleton_.size());
  motions_.resize(skeleton_.size());
  jointParameters_ = jld::jointParameters(skeleton_, program_);
  initialFrames_.resize(skeleton_.size());
  initialFlexion_.resize(skeleton_.size());
  anim::Pose rest;
  skeleton::LocalToWorldJob fk;
  fk.skeleton = &skeleton_;
  fk.pose = &rest;
  fk.worldFrames = initialFrames_;
  fk.verticalFlexion = initialFlexion_;
  if (!fk.Run()) throw render::RenderError("internal error: forward kinematics refused the rest pose");
}

void Shot::buildHands(const skeleton::Skeleton& defaultSkeleton, const std::optional<hand::RiggedHand> (&rigged)[2],
                      const std::vector<MaterialImages>& materialImages, bool skeletonView, std::uint32_t& objectId,
                      script::Diagnostics& diagnostics) {
  for (int side = 0; side < 2; ++side) {
    const std::optional<script::HandDecl>& decl = program_.hands[side];
    if (!decl) continue;
    if (!decl->procedural && !rigged[side]) continue;  // its error is reported by rigGltfHands
    HandRig& hand = hands_.emplace_back();
    hand.side = static_cast<script::Side>(side);
    const bool hadNormals = makeHandModel(hand, *decl, defaultSkeleton, rigged[side]);
    bindHand(hand, rigged[side], hadNormals);
    findFingertips(hand);
    if (skeletonView) continue;  // bound for the solvers; the skeleton mesh stands in for the skin
    addHandToScene(hand, *decl, materialImages, objectId, diagnostics);
  }
}

bool Shot::makeHandModel(HandRig& hand, const script::HandDecl& decl, const skeleton::Skeleton& defaultSkeleton,
                         const std::optional<hand::RiggedHand>& rigged) const {
  bool hadNormals = false;  // a glTF hand with its own normals
  if (rigged) {
    hand.model.skin = rigged->mesh;
    // A skin tone for the file's plain grey; a textured hand keeps its own factor and texture.
    if (!hand.model.skin.material.baseColorTexture) hand.model.skin.material.baseColor = Color3f(0.78f, 0.60f, 0.50f);
    hadNormals = !hand.model.skin.normals.empty();
    if (!hadNormals) hand.model.skin.normals.assign(hand.model.skin.positions.size(), Vec3f(0, 1, 0));
    hand.fileWeights = jld::bindLbsFromRig(skeleton_, *rigged);
    // Its landmarks, found on its skin around its own joints (the default hand has its own).
    hand.model.landmarks = hand::placeLandmarks(hand.model.skin, skeleton_, hand.side);
  } else {
    hand::HandModelOptions options;
    options.cellSize = decl.detailMillimetres * 0.001f;
    // Built around the default skeleton: a default hand mirrors the RIGHT side's rest joints,
    // which are a glTF hand's when the other side is one (skeleton_ keeps the default layout on
    // this side, as defaultSkeleton has it on both).
    hand.model = hand::buildDefaultHand(defaultSkeleton, hand.side, options);
  }
  return hadNormals;
}

void Shot::bindHand(HandRig& hand, const std::optional<hand::RiggedHand>& rigged, bool hadNormals) {
  // A glTF hand's vertices go to the segment of their largest weight (the file's intent), not
  // simply the nearest one.
  const std::vector<int> ownSegments = rigged ? jld::segmentsOfLargestWeight(skeleton_, hand.side, *rigged) : std::vector<int>{};
  bindSurface(hand.skin, hand.model.skin, hand.side, hand.fileWeights ? &*hand.fileWeights : nullptr, rigged.has_value() && hadNormals,
              ownSegments);
  bindSurface(hand.nails, hand.model.nails, hand.side);
}

void Shot::findFingertips(HandRig& hand) const {
  // The fingertips: the TIP landmarks (the vertex nearest each tip joint for a hand without).
  for (int f = 0; f < 5; ++f) {
    const std::string name = std::string(script::kFingerNames[static_cast<std::size_t>(f)]) + "_TIP";
    const long landmark = hand::findLandmark(hand.model, name);
    if (landmark >= 0) {
      hand.tips[f] = static_cast<std::uint32_t>(landmark);
      continue;
    }
    const int tipJoint = skeleton_.tipOf(hand.side, static_cast<script::Finger>(f));
    if (tipJoint < 0) continue;
    const Vec3f at = skeleton_.joints[static_cast<std::size_t>(tipJoint)].restPosition;
    float nearest = std::numeric_limits<float>::infinity();
    for (std::size_t v = 0; v < hand.model.skin.positions.size(); ++v) {
      const float d = (hand.model.skin.positions[v] - at).length();
      if (d < nearest) {
        nearest = d;
        hand.tips[f] = static_cast<std::uint32_t>(v);
      }
    }
  }
}

void Shot::addHandToScene(HandRig& hand, const script::HandDecl& decl, const std::vector<MaterialImages>& materialImages,
                          std::uint32_t& objectId, script::Diagnostics& diagnostics) {
  applyHandPresets(hand.model);
  bool materialsOk = true;
  for (std::size_t i = 0; i < program_.materials.size(); ++i) {
    const script::MaterialDecl& m = program_.materials[i];
    if (m.target == script::MaterialTarget::Object) continue;
    materialsOk = materialsOk && materialImages[i].ok;
    applyMaterial(m, materialImages[i], m.target == script::MaterialTarget::Skin ? hand.model.skin.material : hand.model.nails.material);
  }
  if (!materialsOk) return;  // its unreadable file is reported already
  try {
    const std::string sideName = hand.side == script::Side::Left ? "LEFT" : "RIGHT";
    idNames_.emplace_back(std::to_string(objectId) + "=" + sideName + ".SKIN");
    hand.skin.mesh = scene_->addDeformableMesh(hand.model.skin, objectId++);
    if (!hand.model.nails.positions.empty()) {
      idNames_.emplace_back(std::to_string(objectId) + "=" + sideName + ".NAILS");
      hand.nails.mesh = scene_->addDeformableMesh(hand.model.nails, objectId++);
    }
  } catch (const std::runtime_error& e) {  // render::RenderError or mesh::EmbreeError
    diagnostics.error(decl.loc, 4, std::string("HAND: ") + e.what());
  }
}

void Shot::addSkeletonView(std::uint32_t& objectId) {
  buildSkeletonMesh();
  if (!boneTemplate_.positions.empty()) {
    idNames_.emplace_back(std::to_string(objectId) + "=SKELETON");
    skeletonMesh_ = scene_->addDeformableMesh(boneTemplate_, objectId++);
  }
}

void Shot::buildLighting(script::Diagnostics& diagnostics) {
  const script::Program& program = program_;
  // Three-point lighting only when the script lights nothing itself: an ENVIRONMENT map alone is a
  // lighting choice too (an HDRI-lit shot).
  if (program.lights.empty() && !program.environment) {
    lighting_ = defaultLighting(cameraAt(timeline_->frameRange().first));
  } else {
    for (const script::LightDecl& decl : program.lights) lighting_.lights.push_back(toRenderLight(decl));
  }
  lighting_.ambient = program.ambient;
  lighting_.occlusionRadius = program.occlusionRadius;
  lighting_.occlusionSamples = program.occlusionSamples;
  if (program.environment) {
    try {
      lighting_.environment = render::Texture::read(program.environment->file, render::Texture::Encoding::Linear, program.limits);
    } catch (const std::exception& e) {
      diagnostics.error(program.environment->fileLoc, 1, std::string("ENVIRONMENT: ") + e.what());
    }
    lighting_.environmentIntensity = program.environment->intensity;
    lighting_.environmentRotationDegrees = program.environment->rotate;
  }
}

void Shot::solveContacts(script::Diagnostics& diagnostics) {
  if (program_.contacts.empty()) return;
  // The solvers deform single vertices with JLD whatever DEFORM says (the paper's method); in the
  // LBS and RIGID baselines the hands are bound with JLD for them alone.
  std::vector<jld::JldBinding> ownBindings;
  ownBindings.reserve(2);
  grasp::HandSurface surfaces[2];
  for (HandRig& hand : hands_) {
    grasp::HandSurface& surface = surfaces[static_cast<int>(hand.side)];
    const mesh::TriangleMesh& skin = hand.model.skin;
    if (program_.deform == script::DeformMode::Jld) {
      surface.binding = &hand.skin.jld;
    } else {
      ownBindings.push_back(jld::bindJld(skeleton_, hand.side, jointParameters_, initialFrames_, initialFlexion_, skin.positions));
      surface.binding = &ownBindings.back();
    }
    surface.rest = skin.positions;
    if (!hand.model.landmarks.empty()) {
      const hand::HandModel* model = &hand.model;
      surface.landmark = [model](const std::string& name) { return hand::findLandmark(*model, name); };
    }
  }
  // The solvers read the program and return their keys; the shot writes them into its own copy.
  grasp::ContactSolution solution = grasp::solveContacts(program_, skeleton_, actor_, surfaces, objectModels_, diagnostics);
  grasp::applySolvedKeys(solution.keys, program_);
  timeline_.emplace(program_);  // with the solved keys
  contacts_ = std::move(solution.contacts);
}

void Shot::planObjectMotions() {
  if (program_.attachments.empty()) return;
  grasp::PoseSampler sampler(program_, *timeline_, skeleton_, actor_);
  objectMotions_ = grasp::planObjectMotions(program_, sampler);
  for (std::size_t o = 0; o < objectMotions_.size(); ++o) objectsMove_ = objectsMove_ || (objectMotions_[o].moves() && objectInstances_[o] >= 0);
}

void Shot::bindSurface(Surface& surface, const mesh::TriangleMesh& rest, script::Side side, const jld::LbsBinding* fileWeights,
                       bool authoredNormals, std::span<const int> ownSegments) {
  switch (program_.deform) {
    case script::DeformMode::Jld:
      surface.jld = jld::bindJld(skeleton_, side, jointParameters_, initialFrames_, initialFlexion_, rest.positions, ownSegments);
      // Seams welded: a glTF hand's texture seams must not show in its recomputed normals.
      surface.adjacency = mesh::buildVertexTriangles(rest.positions, rest.indices, rest.normals);
      surface.faceScratch.resize(rest.triangleCount());
      surface.jldScratch.resize(jld::JldDeformJob::scratchSize(surface.jld));
      jldPose_[static_cast<int>(side)] = jld::allocatePose(surface.jld, true);  // the skin's and the nails' are alike
      if (authoredNormals && rest.normals.size() == rest.positions.size()) {
        surface.restComputedNormals = rest.normals;
        mesh::VertexNormalsJob restNormals{rest.positions, rest.indices, &surface.adjacency, surface.faceScratch, surface.restComputedNormals};
        if (!restNormals.Run()) throw render::RenderError("internal error: the rest normals job was refused");
        surface.neighbours = mesh::normalTransferNeighbours(rest.positions, rest.indices);
      }
      break;
    case script::DeformMode::Lbs:  // a glTF hand's own weights; distance weights for the default hand
      surface.lbs = fileWeights ? *fileWeights : jld::bindLbsByDistance(skeleton_, side, rest.positions);
      break;
    case script::DeformMode::Rigid: surface.rigid = jld::bindRigid(skeleton_, side, rest.positions); break;
  }
  surface.positions = rest.positions;
  surface.normals = rest.normals;
}

void Shot::deform(const mesh::TriangleMesh& rest, Surface& surface) {
  if (surface.mesh < 0) return;
  bool ok = false;
  switch (program_.deform) {
    case script::DeformMode::Jld: {
      jld::JldPose& pose = jldPose_[static_cast<int>(surface.jld.segments.side)];
      ok = jld::JldDeformJob{&surface.jld, &pose, rest.positions, surface.positions, surface.jldScratch, tbbParallelFor}.Run();
      // JLD moves vertices, not normals: recompute them from the deformed surface.
      mesh::VertexNormalsJob normals;
      normals.positions = surface.positions;
      normals.indices = rest.indices;
      normals.adjacency = &surface.adjacency;
      normals.faceScratch = surface.faceScratch;
      normals.normals = surface.normals;
      ok = ok && (surface.normals.empty() || normals.Run());
      // A glTF hand: its own normals carried through, not the facets of its (coarse) triangles.
      if (ok && !surface.restComputedNormals.empty()) ok = mesh::NormalTransferJob{rest.positions, surface.positions, surface.neighbours, surface.restComputedNormals, rest.normals, surface.normals}.Run();
      break;
    }
    case script::DeformMode::Lbs:
      ok = jld::LbsDeformJob{&skeleton_, &surface.lbs, worldFrames_, rest.positions, rest.normals, surface.positions, surface.normals, motions_, tbbParallelFor}.Run();
      break;
    case script::DeformMode::Rigid:
      ok = jld::RigidDeformJob{&skeleton_, &surface.rigid, worldFrames_, rest.positions, rest.normals, surface.positions, surface.normals, motions_}.Run();
      break;
  }
  if (!ok) throw render::RenderError("internal error: the hand's deformation job was refused");
  scene_->updateDeformableMesh(surface.mesh, surface.positions, surface.normals);
}

// Unit parts in joint-local coordinates: a cylinder along +y from 0 to 1 of radius 1, a sphere of
// radius 1; updateSkeletonMesh scales and places them with the posed joint frames.
void Shot::buildSkeletonMesh() {
  std::string sides[2] = {"LEFT.", "RIGHT."};
  for (std::size_t j = 1; j < skeleton_.size(); ++j) {
    const skeleton::SkeletonJoint& joint = skeleton_.joints[j];
    bool shown = false;
    for (int side = 0; side < 2; ++side) shown = shown || (program_.hands[side] && joint.name.rfind(sides[side], 0) == 0);
    if (!shown) continue;
    float radius = joint.name.find("SHOULDER") != std::string::npos || joint.name.find("ELBOW") != std::string::npos ? 0.012f : 0.004f;
    boneParts_.push_back({static_cast<int>(j), -1, radius * 1.5f});
    for (std::size_t c = j + 1; c < skeleton_.size(); ++c)
      if (skeleton_.joints[c].parent == static_cast<int>(j)) boneParts_.push_back({static_cast<int>(j), static_cast<int>(c), radius});
  }
  constexpr int kSides = 12;
  for (std::size_t part = 0; part < boneParts_.size(); ++part) {
    mesh::TriangleMesh unit = boneParts_[part].child < 0 ? mesh::makeSphere(1.0f, 12) : mesh::TriangleMesh{};
    if (boneParts_[part].child >= 0) {
      // An open tube is enough: the joint spheres cap it.
      for (int i = 0; i < kSides; ++i) {
        float a = 2 * kPi * static_cast<float>(i) / kSides;
        Vec3f n(std::cos(a), 0, std::sin(a));
        unit.positions.push_back(n + Vec3f(0, 0, 0));
        unit.positions.push_back(n + Vec3f(0, 1, 0));
        unit.normals.push_back(n);
        unit.normals.push_back(n);
      }
      for (int i = 0; i < kSides; ++i) {
        std::uint32_t a = 2 * i, b = 2 * i + 1, c = 2 * ((i + 1) % kSides), d = c + 1;
        unit.indices.insert(unit.indices.end(), {a, b, c, c, b, d});
      }
    }
    std::uint32_t base = static_cast<std::uint32_t>(boneTemplate_.positions.size());
    boneTemplate_.positions.insert(boneTemplate_.positions.end(), unit.positions.begin(), unit.positions.end());
    boneTemplate_.normals.insert(boneTemplate_.normals.end(), unit.normals.begin(), unit.normals.end());
    for (std::uint32_t index : unit.indices) boneTemplate_.indices.push_back(base + index);
    bonePartOfVertex_.insert(bonePartOfVertex_.end(), unit.positions.size(), static_cast<int>(part));
  }
  boneTemplate_.name = "skeleton";
  boneTemplate_.material.baseColor = Color3f(0.85f, 0.80f, 0.55f);
  boneTemplate_.material.roughness = 0.35f;
  bonePositions_ = boneTemplate_.positions;
  boneNormals_ = boneTemplate_.normals;
}

void Shot::updateSkeletonMesh() {
  for (std::size_t v = 0; v < boneTemplate_.positions.size(); ++v) {
    const BonePart& part = boneParts_[bonePartOfVertex_[v]];
    const Mat44f& frame = worldFrames_[part.joint];
    Vec3f origin(frame[3][0], frame[3][1], frame[3][2]);
    const Vec3f& p = boneTemplate_.positions[v];
    const Vec3f& n = boneTemplate_.normals[v];
    if (part.child < 0) {
      bonePositions_[v] = origin + p * part.radius;
      boneNormals_[v] = n;
      continue;
    }
    // Along the posed segment, with the joint frame's x and z across it.
    const Mat44f& childFrame = worldFrames_[part.child];
    Vec3f end(childFrame[3][0], childFrame[3][1], childFrame[3][2]);
    Vec3f x(frame[0][0], frame[0][1], frame[0][2]), z(frame[2][0], frame[2][1], frame[2][2]);
    Vec3f across = x * p.x + z * p.z;
    bonePositions_[v] = origin + (end - origin) * p.y + across * part.radius;
    boneNormals_[v] = across.normalized();
  }
  scene_->updateDeformableMesh(skeletonMesh_, bonePositions_, boneNormals_);
}

void Shot::prepareFrame(int frame, FrameTimings* timings) {
  using Clock = std::chrono::steady_clock;
  FrameTimings spent;
  Clock::time_point mark = Clock::now();
  // Adds the time since the last mark to `phase` (when timing) and moves the mark.
  auto lap = [&](double& phase) {
    if (!timings) return;
    const Clock::time_point now = Clock::now();
    phase += std::chrono::duration<double>(now - mark).count();
    mark = now;
  };
  if (timings) *timings = spent;
  if (hands_.empty() && skeletonMesh_ < 0 && !objectsMove_) return;
  const double time = timeline_->frameTime(frame);
  anim::samplePose(program_, *timeline_, time, pose_);
  skeleton::LocalToWorldJob fk;
  fk.skeleton = &skeleton_;
  fk.pose = &pose_;
  fk.actor = actor_;
  fk.worldFrames = worldFrames_;
  fk.verticalFlexion = verticalFlexion_;
  if (!fk.Run()) throw render::RenderError("internal error: forward kinematics refused its inputs");
  lap(spent.timelineAndFk);
  for (HandRig& hand : hands_) {
    if (program_.deform == script::DeformMode::Jld) {
      jld::JldPoseJob job{&skeleton_, &hand.skin.jld, &pose_, worldFrames_, verticalFlexion_, &jldPose_[static_cast<int>(hand.side)], tbbParallelFor};
      if (!job.Run()) throw render::RenderError("internal error: the JLD pose job refused its inputs");
    }
    deform(hand.model.skin, hand.skin);
    deform(hand.model.nails, hand.nails);
  }
  if (skeletonMesh_ >= 0) updateSkeletonMesh();
  lap(spent.deform);
  if (objectsMove_) {
    for (std::size_t o = 0; o < objectMotions_.size(); ++o) {
      if (!objectMotions_[o].moves()) continue;
      objectWorld_[o] = grasp::objectToWorldAt(objectMotions_[o], time, worldFrames_);
      lap(spent.timelineAndFk);
      if (objectInstances_[o] >= 0) scene_->setInstanceTransform(objectInstances_[o], objectShapes_[o] * objectWorld_[o]);
      lap(spent.bvhUpdate);
    }
  }
  scene_->commit();
  lap(spent.bvhUpdate);
  if (timings) *timings = spent;
}

std::unique_ptr<LoadedShot> loadShot(const std::string& script, const ResourceLimits& limits) {
  auto loaded = std::make_unique<LoadedShot>();
  loaded->program = script::loadScript(script, loaded->sources, loaded->diagnostics, limits);
  if (!loaded->diagnostics.hasErrors()) loaded->shot = std::make_unique<Shot>(loaded->program, loaded->device, loaded->diagnostics);
  return loaded;
}

std::vector<Shot::HandView> Shot::hands() const {
  std::vector<HandView> out;
  for (const HandRig& hand : hands_) {
    HandView view{hand.side, hand.skin.positions.empty() ? std::span<const Vec3f>(hand.model.skin.positions) : std::span<const Vec3f>(hand.skin.positions),
                  &hand.model, {}, hand.nails.positions.empty() ? std::span<const Vec3f>(hand.model.nails.positions) : std::span<const Vec3f>(hand.nails.positions),
                  hand.skin.mesh >= 0};
    std::copy(std::begin(hand.tips), std::end(hand.tips), view.tips);
    out.push_back(view);
  }
  return out;
}

std::string Shot::idLegend() const {
  std::string legend;
  for (const std::string& entry : idNames_) legend += (legend.empty() ? "" : " ") + entry;
  return legend;
}

render::Camera Shot::cameraAt(int frame) const { return cameraAtTime(timeline_->frameTime(frame)); }

void Shot::checkCamera(script::Diagnostics& diagnostics) const {
  const script::CameraTracks& tracks = program_.camera;
  std::vector<int> all(std::begin(tracks.eye), std::end(tracks.eye));
  all.insert(all.end(), std::begin(tracks.lookAt), std::end(tracks.lookAt));
  all.insert(all.end(), std::begin(tracks.up), std::end(tracks.up));
  all.push_back(tracks.fov);
  std::map<double, int> keyAtTime;  // every key of the camera's tracks, by time
  for (int t : all)
    for (const script::ScalarKey& k : program_.tracks[static_cast<std::size_t>(t)].keys) keyAtTime.emplace(timeline_->keyTime(k.key), k.key);

  struct Failure {
    double time = 0;
    std::string where;
    std::string problem;
    render::Camera camera;
  };
  std::optional<Failure> first;
  long failures = 0;
  auto test = [&](double time, const std::string& where) {
    const render::Camera camera = cameraAtTime(time);
    std::optional<std::string> problem = render::cameraProblem(camera);
    if (!problem) return;
    if (!first) first = Failure{time, where, *problem, camera};
    ++failures;
  };
  auto seconds = [](double time) {
    char text[32];
    std::snprintf(text, sizeof text, "%g s", time);
    return std::string(text);
  };
  if (keyAtTime.empty()) {
    test(0, "every frame");  // a constant camera
  } else {
    // Before its first key and after its last every track is constant: the keys cover those frames.
    for (const auto& [time, key] : keyAtTime) test(time, "key " + std::to_string(key) + " (" + seconds(time) + ")");
    const double fps = timeline_->fps();
    const double firstFrame = std::ceil(keyAtTime.begin()->first * fps), lastFrame = std::floor(keyAtTime.rbegin()->first * fps);
    if (lastFrame - firstFrame < kMaxCameraFramesChecked) {
      for (double f = firstFrame; f <= lastFrame; ++f) {
        const int frame = static_cast<int>(f);
        const double time = timeline_->frameTime(frame);
        if (!keyAtTime.count(time)) test(time, "frame " + std::to_string(frame) + " (" + seconds(time) + ", between keys)");
      }
    }
  }
  if (!first) return;

  // The command to blame: the one that wrote the value in force at that time (the key at or before
  // it, or the constant form), of UP when UP is at fault and was written, else the later of EYE and
  // LOOKAT.
  struct Written {
    script::FileLoc loc;
    double time = -std::numeric_limits<double>::infinity();  // of the key; -inf for the constant form
  };
  auto later = [](const std::optional<Written>& a, const std::optional<Written>& b) {
    if (!a || !b) return a ? a : b;
    if (a->time != b->time) return a->time > b->time ? a : b;
    return a->loc.file == b->loc.file && b->loc.line > a->loc.line ? b : a;
  };
  auto writtenAt = [&](const int (&xyz)[3]) {
    std::optional<Written> best;
    for (int t : xyz) {
      const script::Track& track = program_.tracks[static_cast<std::size_t>(t)];
      if (track.keys.empty()) {
        if (track.restLoc.line > 0) best = later(best, Written{track.restLoc});
        continue;
      }
      const script::ScalarKey* at = &track.keys.front();
      for (const script::ScalarKey& k : track.keys) {
        if (timeline_->keyTime(k.key) > first->time) break;
        at = &k;
      }
      best = later(best, Written{at->loc, timeline_->keyTime(at->key)});
    }
    return best;
  };
  std::optional<Written> blamed = first->problem.find("UP") != std::string::npos ? writtenAt(tracks.up) : std::nullopt;
  if (!blamed) blamed = later(writtenAt(tracks.eye), writtenAt(tracks.lookAt));
  auto vec = [](const Vec3f& v) {
    char text[96];
    std::snprintf(text, sizeof text, "%g %g %g", static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z));
    return std::string(text);
  };
  std::string message = "CAMERA: " + first->problem + " at " + first->where + " (EYE " + vec(first->camera.eye) + ", LOOKAT " +
                        vec(first->camera.lookAt) + ", UP " + vec(first->camera.up) + "): no frame can be rendered there";
  if (failures > 1) message += "; and at " + std::to_string(failures - 1) + " more keys or frames";
  diagnostics.error(blamed ? blamed->loc : script::FileLoc{}, 6, message);
}

render::Camera Shot::cameraAtTime(double time) const {
  auto value = [&](int track) { return static_cast<float>(timeline_->evaluate(program_.tracks[track], time)); };
  auto vec = [&](const int (&tracks)[3]) { return Vec3f(value(tracks[0]), value(tracks[1]), value(tracks[2])); };
  render::Camera camera;
  camera.eye = vec(program_.camera.eye);
  camera.lookAt = vec(program_.camera.lookAt);
  camera.up = vec(program_.camera.up);
  camera.fovDegrees = value(program_.camera.fov);
  return camera;
}

}  // namespace hf::shot
