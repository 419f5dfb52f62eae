// The shot stage's scene around the hands: MATERIAL images, the objects' prototypes and instances,
// the lights, and the camera from its tracks (and its check).
#include "shot/shot.h"

#include "mesh/gltf_loader.h"
#include "mesh/primitives.h"
#include "shot/shot_internal.h"

#include <algorithm>
#include <cmath>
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
}  // namespace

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

namespace {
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
    case script::ObjectShape::Cylinder: key = "cylinder"; break;
  }
  key += " materials";
  for (std::size_t m : materials) {
    key += ' ';
    key += std::to_string(m);
  }
  return key;
}

// A primitive's prototype is its unit shape (a sphere of radius 1, a 1 m box, a cylinder of radius
// 1 and height 1, a 1 m plane), sized
// by the instance transform: the scale that takes the unit shape to the object's (1 for a file).
Vec3f unitShapeScale(const script::ObjectDecl& object) {
  switch (object.shape) {
    case script::ObjectShape::File: break;
    case script::ObjectShape::Sphere: return Vec3f(object.radius);
    case script::ObjectShape::Box: return object.size;
    case script::ObjectShape::Plane: return Vec3f(object.size.x, 1.0f, object.size.x);  // a square in XZ
    case script::ObjectShape::Cylinder: return Vec3f(object.radius, object.height, object.radius);
  }
  return Vec3f(1.0f);
}

mesh::TriangleMesh unitShape(script::ObjectShape shape) {
  switch (shape) {
    case script::ObjectShape::Sphere: return mesh::makeSphere(1.0f);
    case script::ObjectShape::Box: return mesh::makeBox(Vec3f(1.0f));
    case script::ObjectShape::Cylinder: return mesh::makeCylinder(1.0f, 1.0f);
    default: return mesh::makePlane(1.0f);
  }
}
}  // namespace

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
        case script::ObjectShape::Cylinder: asset.meshes.push_back(mesh::makeCylinder(object.radius, object.height)); break;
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
    // Cryptomatte: the object its own asset; each mesh's glTF material name, else the object's.
    render::CryptomatteObjectNames names{object.name, object.name, {}};
    for (const mesh::TriangleMesh& mesh : asset.meshes) names.materials.push_back(mesh.material.name.empty() ? object.name : mesh.material.name);
    scene_->setCryptomatteNames(objectId, names);
    objectInstances_[index] = scene_->addInstance(prototype, objectShapes_[index] * objectWorld_[index], object.color, objectId++);
    objectModels_[index] = std::move(asset);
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

namespace {
// A CAMERA CHAN file's camera at a frame (fractional between its lines): each channel interpolated
// linearly between the two lines around it (held before the first and after the last), then the
// rotation built in Nuke's default order ZXY (R = Ry Rx Rz for column vectors: Z applied first), the
// camera looking down its -Z with +Y up.
void chanCameraAt(const script::CameraFile& file, double frame, render::Camera& camera) {
  const std::vector<script::CameraFile::Sample>& samples = file.samples;
  auto after = std::upper_bound(samples.begin(), samples.end(), frame, [](double f, const script::CameraFile::Sample& s) { return f < s.frame; });
  const script::CameraFile::Sample& b = after == samples.end() ? samples.back() : *after;
  const script::CameraFile::Sample& a = after == samples.begin() ? samples.front() : *(after - 1);
  const double span = b.frame - a.frame;
  const float w = span > 0 ? static_cast<float>(std::clamp((frame - a.frame) / span, 0.0, 1.0)) : 0.0f;
  const Vec3f translate = a.translate * (1 - w) + b.translate * w;
  const Vec3f degrees = a.rotateDegrees * (1 - w) + b.rotateDegrees * w;
  const float fov = a.fovDegrees * (1 - w) + b.fovDegrees * w;
  auto rotate = [](int axis, float angleDegrees, const Vec3f& v) {
    const float c = std::cos(radians(angleDegrees)), s = std::sin(radians(angleDegrees));
    if (axis == 0) return Vec3f(v.x, c * v.y - s * v.z, s * v.y + c * v.z);
    if (axis == 1) return Vec3f(c * v.x + s * v.z, v.y, -s * v.x + c * v.z);
    return Vec3f(c * v.x - s * v.y, s * v.x + c * v.y, v.z);
  };
  auto zxy = [&](const Vec3f& v) { return rotate(1, degrees.y, rotate(0, degrees.x, rotate(2, degrees.z, v))); };
  camera.eye = translate;
  camera.lookAt = translate + zxy(Vec3f(0, 0, -1));
  camera.up = zxy(Vec3f(0, 1, 0));
  if (file.hasFov) {
    camera.fovDegrees = fov;
    camera.focalLengthMm = 0;
  }
}
}  // namespace

render::Camera Shot::cameraAtTime(double time) const {
  auto value = [&](int track) { return static_cast<float>(timeline_->evaluate(program_.tracks[track], time)); };
  auto vec = [&](const int (&tracks)[3]) { return Vec3f(value(tracks[0]), value(tracks[1]), value(tracks[2])); };
  render::Camera camera;
  camera.eye = vec(program_.camera.eye);
  camera.lookAt = vec(program_.camera.lookAt);
  camera.up = vec(program_.camera.up);
  camera.fovDegrees = value(program_.camera.fov);
  // A keyed focal length, f-number or focus can swing past its keys: held at the edge of its range.
  camera.focalLengthMm = value(program_.camera.focal) > 0 ? std::max(value(program_.camera.focal), 1.0f) : 0.0f;
  camera.filmBackMm = program_.cameraSettings.filmBack;
  camera.sensorFit = program_.cameraSettings.fit == script::SensorFit::Vertical ? render::SensorFit::Vertical : render::SensorFit::Horizontal;
  camera.fStop = std::max(value(program_.camera.fStop), 0.0f);
  camera.focusDistance = std::max(value(program_.camera.focus), 0.0f);
  if (program_.cameraFile) chanCameraAt(*program_.cameraFile, time * timeline_->fps(), camera);
  const int focusObject = program_.cameraSettings.focusObjectIndex;
  if (focusObject >= 0 && static_cast<std::size_t>(focusObject) < objectWorld_.size()) {
    // The object's origin where prepareFrame put it, along the view axis (at least a millimetre).
    const Vec3f origin = objectWorld_[static_cast<std::size_t>(focusObject)].translation();
    const Vec3f forward = (camera.lookAt - camera.eye).normalized();
    camera.focusDistance = std::max((origin - camera.eye) ^ forward, 1e-3f);
  }
  return camera;
}

std::vector<render::Camera> Shot::shutterCameras(int frame) const {
  const script::Shutter& shutter = program_.shutter;
  if (!shutter.blurs()) return {cameraAt(frame)};
  std::vector<render::Camera> cameras;
  for (double time : shutterTimes(frame)) cameras.push_back(cameraAtTime(time));
  return cameras;
}

std::vector<double> Shot::shutterTimes(int frame) const {
  const script::Shutter& shutter = program_.shutter;
  if (!shutter.blurs()) return {timeline_->frameTime(frame)};
  std::vector<double> times;
  for (int k = 0; k < shutter.steps; ++k) {
    const double offset = shutter.open + (shutter.close - shutter.open) * k / (shutter.steps - 1);
    times.push_back((frame + offset) / timeline_->fps());
  }
  return times;
}

}  // namespace hf::shot
