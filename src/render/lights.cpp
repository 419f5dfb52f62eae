// Lights made ready for the shading passes (checked once per frame), and environment lookups.
#include "render/lights.h"

#include <string>

namespace hf::render {

namespace {

bool finite(const Vec3f& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

ShadingLight shadingLight(const Light& light, std::size_t index) {
  ShadingLight s;
  s.type = light.type;
  s.position = light.position;
  s.intensity = light.intensity;
  s.salt = 0x1000u + static_cast<std::uint32_t>(index);
  if (!finite(light.position) || !finite(light.direction) || !finite(light.edgeU) || !finite(light.edgeV) || !finite(light.intensity))
    throw RenderError("light " + std::to_string(index + 1) + " has a NaN or infinite value");
  switch (light.type) {
    case LightType::Point: break;
    case LightType::Sun:
    case LightType::Spot:
      if (light.direction.length() < 1e-12f) throw RenderError("light " + std::to_string(index + 1) + ": its direction is zero");
      s.toLight = -light.direction.normalized();
      s.axis = light.direction.normalized();
      if (light.type == LightType::Spot) {
        if (!(light.coneAngleDegrees > 0 && light.coneAngleDegrees <= 90) || !(light.coneSoftnessDegrees >= 0))
          throw RenderError("light " + std::to_string(index + 1) + ": a spot's cone angle must be in (0, 90] degrees, its softness >= 0");
        float inner = std::max(0.0f, light.coneAngleDegrees - light.coneSoftnessDegrees);
        s.cosOuter = std::cos(radians(light.coneAngleDegrees));
        s.cosInner = std::cos(radians(inner));
      }
      break;
    case LightType::Area: {
      Vec3f n = light.edgeU % light.edgeV;
      float area = n.length();
      if (!(area > 1e-12f)) throw RenderError("light " + std::to_string(index + 1) + ": an area light's edges must span a rectangle");
      s.edgeU = light.edgeU;
      s.edgeV = light.edgeV;
      s.normal = n / area;
      break;
    }
  }
  return s;
}

EnvironmentLight::EnvironmentLight(const Lighting& lighting) : lighting_(lighting) {
  const float rotation = radians(lighting.environmentRotationDegrees);
  cos_ = std::cos(rotation), sin_ = std::sin(rotation);
  if (lighting.environment) irradiance_ = diffuseConvolution(*lighting.environment);
}

Color3f EnvironmentLight::lookUp(const Vec3f& d, float lod, const Texture* map) const {
  if (!lighting_.environment) return lighting_.ambient;
  if (!map) map = lighting_.environment.get();
  // Turn the direction into the map's frame (the map is rotated by +angle about +Y).
  Vec3f local(d.x * cos_ - d.z * sin_, d.y, d.x * sin_ + d.z * cos_);
  Vec2f uv = latLongCoordinates(local);
  Rgba texel = map->sample(uv.x, uv.y, lod, Texture::Wrap::Repeat, Texture::Wrap::Clamp);
  return Color3f(texel.r, texel.g, texel.b) * lighting_.environmentIntensity;
}

}  // namespace hf::render
