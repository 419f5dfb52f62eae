// The scalar parts of the gather pass: the material terms of a hit object, texture lookups
// filtered to the pixel's footprint, and the wireframe view's edge test.
#include "render/surface.h"

#include <algorithm>
#include <cmath>

namespace hf::render {

void ShadeCache::update(const Scene& scene, unsigned inst, unsigned geom) {
  instID = inst;
  geomID = geom;
  const Scene::HitTarget target = scene.hitTarget(inst, geom);
  instance = target.instance;
  geometry = target.geometry;
  identityNormals = instance->normalToWorld == Mat44f();
  const mesh::Material& m = geometry->material;
  terms.base = instance->colorOverride ? *instance->colorOverride : m.baseColor;
  terms.metallic = std::clamp(m.metallic, 0.0f, 1.0f);
  // Below about 0.05 a GGX highlight of a point light is narrower than a pixel: it would only
  // sparkle. Film shaders clamp the same way.
  float r = std::clamp(m.roughness, 0.05f, 1.0f);
  terms.roughness = r;
  terms.alpha = r * r;
  terms.wrap = m.shading == mesh::ShadingModel::Skin ? std::clamp(m.wrap, 0.0f, 1.0f) : 0.0f;
  terms.subsurface = m.subsurfaceColor;
  terms.textured = !geometry->uvs.empty() && (geometry->baseColorTexture || geometry->normalTexture);
}

void applyTextures(const ShadeCache& cache, unsigned primitive, float u, float v, float t, float pixelAngle, Color3f* base, Vec3f* ns) {
  const GeometryRecord& g = *cache.geometry;
  const std::uint32_t* tri = &g.indices[3 * primitive];
  const Vec2f uv0 = g.uvs[tri[0]], uv1 = g.uvs[tri[1]], uv2 = g.uvs[tri[2]];
  const Vec2f uv = uv0 * (1 - u - v) + uv1 * u + uv2 * v;
  // Object-space edges, taken to world space: a pixel's footprint is measured in the world.
  Vec3f e1 = g.positions[tri[1]] - g.positions[tri[0]], e2 = g.positions[tri[2]] - g.positions[tri[0]];
  if (!cache.identityNormals) e1 = transformDirection(cache.instance->objectToWorld, e1), e2 = transformDirection(cache.instance->objectToWorld, e2);
  const Vec2f d1 = uv1 - uv0, d2 = uv2 - uv0;
  const float uvCross = d1.x * d2.y - d2.x * d1.y;
  const float worldArea = (e1 % e2).length();
  // Texels per metre from the ratio of uv area to world area; a pixel covers t * pixelAngle metres.
  auto lodOf = [&](const Texture& texture) {
    if (!(worldArea > 0)) return 0.0f;
    float texelsPerMetre = std::sqrt(std::fabs(uvCross) * static_cast<float>(texture.width()) * static_cast<float>(texture.height()) / worldArea);
    return Texture::lodForFootprint(t * pixelAngle * texelsPerMetre);
  };
  if (g.baseColorTexture) {
    Rgba texel = g.baseColorTexture->sample(uv.x, uv.y, lodOf(*g.baseColorTexture));
    *base = Color3f(base->x * texel.r, base->y * texel.g, base->z * texel.b);
  }
  if (g.normalTexture && uvCross != 0) {
    Rgba texel = g.normalTexture->sample(uv.x, uv.y, lodOf(*g.normalTexture));
    const float scale = g.material.normalScale;
    const Vec3f m((texel.r * 2 - 1) * scale, (texel.g * 2 - 1) * scale, texel.b * 2 - 1);
    // dP/du and dP/dv; glTF's +Y of a normal map is up in the image, i.e. towards -v.
    const float r = 1.0f / uvCross;
    Vec3f dpdu = (e1 * d2.y - e2 * d1.y) * r;
    Vec3f dpdv = (e2 * d1.x - e1 * d2.x) * r;
    Vec3f n = ns->normalized();
    Vec3f tangent = dpdu - n * (n ^ dpdu);
    if (tangent.length() < 1e-12f) return;
    tangent.normalize();
    Vec3f bitangent = n % tangent;
    if ((bitangent ^ dpdv) > 0) bitangent = -bitangent;  // mirrored uvs
    Vec3f perturbed = tangent * m.x + bitangent * m.y + n * m.z;
    if (perturbed.length() > 1e-12f) *ns = perturbed;
  }
}

bool nearEdge(const InstanceRecord& instance, const GeometryRecord& geometry, unsigned primitive, float u, float v, float t, float pixelAngle) {
  const std::uint32_t* tri = &geometry.indices[3 * primitive];
  Vec3f p0 = transformPoint(instance.objectToWorld, geometry.positions[tri[0]]);
  Vec3f p1 = transformPoint(instance.objectToWorld, geometry.positions[tri[1]]);
  Vec3f p2 = transformPoint(instance.objectToWorld, geometry.positions[tri[2]]);
  float doubleArea = ((p1 - p0) % (p2 - p0)).length();
  if (doubleArea <= 0) return false;
  const float b[3] = {1 - u - v, u, v};
  const float opposite[3] = {(p2 - p1).length(), (p2 - p0).length(), (p1 - p0).length()};
  float width = t * pixelAngle;
  for (int i = 0; i < 3; ++i)
    if (opposite[i] > 0 && b[i] * doubleArea / opposite[i] < width) return true;
  return false;
}

}  // namespace hf::render
