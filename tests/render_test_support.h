// What the render tests share (render_test, render_shading_test): a one-mesh model, one light with
// a constant ambient, a translation, and a world point's pixel computed apart from the renderer.
#pragma once

#include "core/math.h"
#include "mesh/mesh.h"
#include "render/renderer.h"

#include <cmath>
#include <utility>

namespace hf::render::testing {

inline mesh::Model single(mesh::TriangleMesh mesh) {
  mesh::Model m;
  m.meshes.push_back(std::move(mesh));
  return m;
}

// One light and a constant ambient, no occlusion rays.
inline Lighting lit(const Light& light, Color3f ambient = Color3f(0.05f)) {
  Lighting lighting;
  lighting.lights = {light};
  lighting.ambient = ambient;
  lighting.occlusionRadius = 0;
  return lighting;
}

inline Mat44f translation(Vec3f t) {
  Mat44f m;
  m.setTranslation(t);
  return m;
}

// Pixel of a world point for our pinhole camera, computed independently of the renderer.
inline Vec2f project(const Camera& camera, int width, int height, Vec3f p) {
  Vec3f forward = (camera.lookAt - camera.eye).normalized();
  Vec3f right = (forward % camera.up).normalized();
  Vec3f up = right % forward;
  Vec3f d = p - camera.eye;
  float z = d ^ forward;
  float halfH = std::tan(radians(camera.fovDegrees) / 2);
  float halfW = halfH * width / height;
  float u = ((d ^ right) / z / halfW + 1) / 2;
  float v = (1 - (d ^ up) / z / halfH) / 2;
  return Vec2f(u * width, v * height);
}

}  // namespace hf::render::testing
