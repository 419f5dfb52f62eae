// Internal to src/render (include render/renderer.h from outside the stage): the lights as the
// shading passes use them. A Light of the public Lighting becomes a ShadingLight once per frame
// (checked, directions normalised, cone cosines precomputed); sampleLight then gives each lane of a
// packet its direction towards the light, its irradiance and its shadow ray. The environment
// (ambient light, or a lat-long map) is looked up through EnvironmentLight.
#pragma once

#include "core/math.h"
#include "render/packet.h"
#include "render/renderer.h"
#include "render/sampling.h"
#include "render/surface.h"
#include "render/texture.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace hf::render {

// A light as the shading loops use it: directions normalised, cone cosines precomputed.
struct ShadingLight {
  LightType type;
  Vec3f position;      // Point, Spot; Area: the corner
  Vec3f toLight;       // Sun: unit vector towards the light
  Vec3f axis;          // Spot: unit direction the light travels in
  Vec3f edgeU, edgeV;  // Area
  Vec3f normal;        // Area: unit normal of the emitting side
  float cosOuter = 0, cosInner = 1;  // Spot: cone edge and end of the fade
  Color3f intensity;
  std::uint32_t salt;  // decorrelates this light's sample stream from the others'
};

// The shading form of lighting.lights[index]. Throws RenderError naming the light (1-based) when a
// value is NaN or infinite, a direction is zero, a spot's cone is out of range or an area light's
// edges span no rectangle.
ShadingLight shadingLight(const Light& light, std::size_t index);

// The skin's wrap lighting: past the smooth terminator (the shading normal facing away from the
// light) light that entered the skin nearby, where it faces the light; near the terminator on the
// lit side, light scattered in from around the point as much as the light's own. So a wrapped
// surface's shadow ray, wherever the cosine c = n_s . l is under the wrap w, is tilted towards the
// shading normal to leave the smooth surface at a cosine drawn uniformly (stratified over the
// pixel's samples) from [max(c, kWrapGrazing), max(c, kWrapGrazing) + (w - c) / 2]: its visibility
// is the light's over directions between the light's own (or a grazing one) and the normal's side.
// It is shadowed by what stands between the light and the skin around the point (the other fingers
// over the palm, the forearm in the crook of the elbow, a wall), not by the body it wraps around,
// whose far-side triangles cut the wrapped light along their edges (the scalloped line along the
// elbow of a coarse mesh), and the terminator's grazing self-shadows from the skin's own gentle
// bumps (a crease above the elbow, the olecranon) are soft instead of hard-edged islands. From the
// Hanika lift (surface.h) a grazing ray clears the triangles of a convex surface, as the lit side's
// rays do. The tilt is continuous in c and ends at c = w; surfaces without wrap are not changed.
constexpr float kWrapGrazing = 0.02f;

// One light's sample at each lane of a packet.
template <int N>
struct LightLanes {
  alignas(64) int shadowValid[N];
  alignas(64) RTCRayNt<N> shadow;             // towards the light; after rtcOccluded tfar < 0 where blocked
  alignas(64) float lx[N], ly[N], lz[N];      // unit direction towards the light
  alignas(64) float irradiance[N];            // the light's falloff (and cone, and one-sidedness); 0 where unlit
};

// sampleLight for one light type, so that each type's loop vectorises.
template <LightType kType, int N>
[[gnu::always_inline]] inline void sampleLightOfType(const ShadingLight& light, const SurfaceLanes<N>& s, const PacketLanes<N>& lanes,
                                                     int sample, const StrataGrid grid, LightLanes<N>& out) {
  const float invCells = 1.0f / static_cast<float>(grid.columns * grid.rows);
  const std::uint32_t depthKey = 2 * (light.salt + 0x4000u) * 0x9e3779b9U + 0x632be5abU;  // streamFloat's stream number
  for (int lane = 0; lane < N; ++lane) {
    float x = light.toLight.x, y = light.toLight.y, z = light.toLight.z, e = 1.0f, tfar = kInfinity;
    if constexpr (kType != LightType::Sun) {
      Vec3f target = light.position;
      if constexpr (kType == LightType::Area) {
        float a, b;
        stratified(lanes.pixelKey[lane], lanes.hash[lane], sample, grid.columns, grid.rows, light.salt, &a, &b);
        target = light.position + light.edgeU * a + light.edgeV * b;
      }
      x = target.x - s.px[lane], y = target.y - s.py[lane], z = target.z - s.pz[lane];
      float d2 = std::max(x * x + y * y + z * z, 1e-30f);
      float invD = 1.0f / std::sqrt(d2);
      x *= invD, y *= invD, z *= invD;
      e = invD * invD;
      tfar = d2 * invD * (1.0f - 1e-4f);
      if constexpr (kType == LightType::Area) {
        e *= std::max(0.0f, -(x * light.normal.x + y * light.normal.y + z * light.normal.z));  // one-sided
      }
      if constexpr (kType == LightType::Spot) {
        float c = -(x * light.axis.x + y * light.axis.y + z * light.axis.z);
        float f = std::clamp((c - light.cosOuter) / std::max(light.cosInner - light.cosOuter, 1e-6f), 0.0f, 1.0f);
        e *= f * f * (3.0f - 2.0f * f);  // smoothstep across the soft edge
      }
    }
    float cosine = x * s.nsx[lane] + y * s.nsy[lane] + z * s.nsz[lane];
    const float w = s.wrap[lane];
    // Lit if the light is in front of the smooth surface, or within the wrap of a skin surface,
    // whichever way the flat triangle faces: the shadow ray, from the lifted origin, decides.
    bool active = s.hitMask[lane] > 0 && e > 0 && cosine + w > 0;
    out.lx[lane] = x, out.ly[lane] = y, out.lz[lane] = z;
    out.irradiance[lane] = active ? e : 0.0f;
    // The shadow ray of a wrapped surface, tilted as kWrapGrazing says (the tilt's random number
    // stratified over the pixel's samples, a stream of its own); other surfaces' rays, and those
    // already leaving more steeply, keep the light's direction.
    // (streamFloat, with the 24 bits converted as a signed int: SSE2 has no unsigned conversion,
    // and that alone kept this loop scalar.)
    const std::uint32_t bits = mix32(lanes.hash[lane] ^ depthKey);
    const float u = (static_cast<float>(sample) + static_cast<float>(static_cast<std::int32_t>(bits >> 8)) * 0x1.0p-24f) * invCells;
    const float target = std::max(cosine, kWrapGrazing) + 0.5f * std::max(w - cosine, 0.0f) * u;  // see kWrapGrazing
    const float tilt = w > 0 ? std::max(0.0f, target - cosine) : 0.0f;
    float sx = x + tilt * s.nsx[lane], sy = y + tilt * s.nsy[lane], sz = z + tilt * s.nsz[lane];
    const float invS = tilt > 0 ? 1.0f / std::sqrt(std::max(sx * sx + sy * sy + sz * sz, 1e-30f)) : 1.0f;
    sx *= invS, sy *= invS, sz *= invS;
    setOcclusionRay(out.shadow, out.shadowValid, lane, active, s.px[lane] + s.liftx[lane], s.py[lane] + s.lifty[lane], s.pz[lane] + s.liftz[lane],
                    s.ngx[lane], s.ngy[lane], s.ngz[lane], sx, sy, sz, 0.0f, tfar);
  }
}

// The light-sampling pass: reads the hit points, lifts, normals, wrap and hitMask of `s` (after
// placeSurfaces) and, for area lights, the lanes' pixel keys and sample streams (stratified over
// the pixel's strata grid `grid`); writes `out`: direction, irradiance and a shadow ray per lane
// (inactive where the light cannot reach the point).
template <int N>
[[gnu::always_inline]] inline void sampleLight(const ShadingLight& light, const SurfaceLanes<N>& s, const PacketLanes<N>& lanes, int sample,
                                               const StrataGrid grid, LightLanes<N>& out) {
  switch (light.type) {
    case LightType::Point: sampleLightOfType<LightType::Point>(light, s, lanes, sample, grid, out); break;
    case LightType::Sun: sampleLightOfType<LightType::Sun>(light, s, lanes, sample, grid, out); break;
    case LightType::Spot: sampleLightOfType<LightType::Spot>(light, s, lanes, sample, grid, out); break;
    case LightType::Area: sampleLightOfType<LightType::Area>(light, s, lanes, sample, grid, out); break;
  }
}

// The environment of a frame: the constant ambient colour, or a lat-long map turned about +Y.
class EnvironmentLight {
 public:
  // Makes the map's diffuse convolution (about a millisecond), so that diffuse fill has no noise
  // beyond the occlusion rays'.
  explicit EnvironmentLight(const Lighting& lighting);
  bool constant() const { return !lighting_.environment; }
  // The highest mip level of the map (0 for a constant environment): the lod of a rough reflection.
  float maxLod() const { return lighting_.environment ? static_cast<float>(lighting_.environment->levelCount() - 1) : 0.0f; }
  // The radiance arriving from unit world direction d, looked up at mip level `lod`.
  Color3f radiance(const Vec3f& d, float lod) const { return lookUp(d, lod, nullptr); }
  // The cosine-weighted mean radiance around unit world direction n (irradiance / pi).
  Color3f diffuse(const Vec3f& n) const { return lookUp(n, 0, irradiance_.get()); }

 private:
  // From `map`, or the environment itself when null.
  Color3f lookUp(const Vec3f& d, float lod, const Texture* map) const;
  const Lighting& lighting_;
  float cos_ = 1, sin_ = 0;                     // of the rotation about +Y
  std::shared_ptr<const Texture> irradiance_;   // the map's diffuse convolution (null for a constant one)
};

}  // namespace hf::render
