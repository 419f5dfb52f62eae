#include "app/shot.h"

#include "model/gltf_loader.h"
#include "model/primitives.h"

namespace hf::app {

std::vector<render::Light> defaultLights() {
  auto sun = [](Vec3f from, float intensity) {
    render::Light light;
    light.type = render::LightType::Directional;
    light.direction = (-from).normalized();
    light.intensity = Color3f(intensity);
    return light;
  };
  // Key from above front-left, a weaker fill from the right, a rim from behind.
  return {sun(Vec3f(-1.0f, 2.0f, 1.5f), 2.6f), sun(Vec3f(1.5f, 0.8f, 1.0f), 0.7f), sun(Vec3f(0.3f, 1.0f, -2.0f), 0.5f)};
}

Shot::Shot(const script::Program& program, render::EmbreeDevice& device, script::Diagnostics& diagnostics)
    : program_(program), timeline_(program), scene_(std::make_unique<render::Scene>(device)) {
  std::uint32_t objectId = 1;
  for (const script::ObjectDecl& object : program.objects) {
    model::Model asset;
    try {
      switch (object.shape) {
        case script::ObjectShape::File: asset = model::loadGltf(object.file); break;
        case script::ObjectShape::Sphere: asset.meshes.push_back(model::makeSphere(object.radius)); break;
        case script::ObjectShape::Box: asset.meshes.push_back(model::makeBox(object.size)); break;
        case script::ObjectShape::Plane: asset.meshes.push_back(model::makePlane(object.size.x)); break;
      }
    } catch (const std::exception& e) {
      const script::FileLoc& loc = object.shape == script::ObjectShape::File ? object.fileLoc : object.loc;
      diagnostics.error(loc, 1, "OBJECT " + object.name + ": " + e.what());
      continue;
    }
    // MATERIAL overrides, in script order (a later one wins).
    for (const script::MaterialDecl& m : program.materials) {
      if (program.findObject(m.object) != static_cast<int>(&object - program.objects.data())) continue;
      for (model::TriangleMesh& mesh : asset.meshes) {
        if (m.baseColor) mesh.material.baseColor = *m.baseColor;
        if (m.metallic) mesh.material.metallic = *m.metallic;
        if (m.roughness) mesh.material.roughness = *m.roughness;
      }
    }
    int prototype = scene_->addPrototype(asset);
    scene_->addInstance(prototype, objectTransform(object.at, object.rotate, object.scale), object.color, objectId++);
  }
  scene_->commit();

  for (const script::LightDecl& decl : program.lights) {
    render::Light light;
    light.type = decl.kind == script::LightKind::Sun ? render::LightType::Directional : render::LightType::Point;
    light.position = decl.position;
    if (decl.kind == script::LightKind::Area) {
      light.position = decl.position + (decl.edgeU + decl.edgeV) * 0.5f;
      diagnostics.warning(decl.loc, 5, "LIGHT " + decl.name + ": AREA lights render as a point light at their centre (hard shadows) for now");
    }
    light.direction = decl.direction;
    light.intensity = decl.color * decl.intensity;
    lights_.push_back(light);
  }
  if (lights_.empty()) lights_ = defaultLights();
}

render::Camera Shot::cameraAt(int frame) const {
  double time = timeline_.frameTime(frame);
  auto value = [&](int track) { return static_cast<float>(timeline_.evaluate(program_.tracks[track], time)); };
  auto vec = [&](const int (&tracks)[3]) { return Vec3f(value(tracks[0]), value(tracks[1]), value(tracks[2])); };
  render::Camera camera;
  camera.eye = vec(program_.camera.eye);
  camera.lookAt = vec(program_.camera.lookAt);
  camera.up = vec(program_.camera.up);
  camera.fovDegrees = value(program_.camera.fov);
  return camera;
}

}  // namespace hf::app
