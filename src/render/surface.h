// Internal to src/render (include render/renderer.h from outside the stage): the surface records
// of a packet's hits. The shading is structure-of-arrays: a scalar gather pass (gatherSurfaces:
// the hit's object, its vertex normals, textures and material inputs), then branch-free passes over
// the lanes that GCC vectorises (placeSurfaces here, the BRDF in brdf.h, the lights in lights.h).
//
// Every per-lane pass is [[gnu::always_inline]]: GCC does not inline a template of a header into
// the integrator's shade() on its own, and out of line, reading and writing through references, the
// loops stayed scalar (-fopt-info-vec-missed); inlined, the records are shade()'s locals.
#pragma once

#include "core/math.h"
#include "render/packet.h"
#include "render/scene.h"

#include <algorithm>

namespace hf::render {

// What the shading passes need of one (instance, geometry) pair's material, computed once per
// change of object within a tile instead of per hit.
struct MaterialTerms {
  Color3f base{0.0f};
  float metallic = 0, roughness = 0.5f, alpha = 0.25f;  // alpha: GGX width, roughness^2
  float wrap = 0;                                       // wrap lighting, skin only (else 0)
  Color3f subsurface{1.0f};
  bool textured = false;              // base colour or normal texture (and uvs) present
};

// The last (instance, geometry) seen in this tile: packets almost always hit one object.
struct ShadeCache {
  unsigned instID = RTC_INVALID_GEOMETRY_ID, geomID = RTC_INVALID_GEOMETRY_ID;
  const InstanceRecord* instance = nullptr;
  const GeometryRecord* geometry = nullptr;
  bool identityNormals = false;
  MaterialTerms terms;

  // Looks up Embree's (instance ID, geometry ID) and the material terms of what it names.
  void update(const Scene& scene, unsigned inst, unsigned geom);
};

// The textures at a hit: the base colour (times the factor, in place) and the normal map's
// perturbation of the shading normal `ns` (world space, unnormalised, in place). `t` is the hit
// distance, `pixelAngle` the angle one pixel subtends: the lookups are filtered to the pixel's
// footprint t * pixelAngle.
void applyTextures(const ShadeCache& cache, unsigned primitive, float u, float v, float t, float pixelAngle, Color3f* base, Vec3f* ns);

// The shadow terminator lift (Hanika, "Hacking the Shadow Terminator", Ray Tracing Gems II, 2021):
// the hit at barycentrics (u, v) of triangle `primitive`, projected onto the tangent plane of each
// of its three vertices (the plane through the vertex, normal to its vertex normal), the three
// projections blended with the barycentrics, minus the hit: how far the smooth surface the vertex
// normals describe lies above the flat triangle there. Object space. `side` is +1 to lift towards
// the side the vertex normals point to, -1 towards the other. A vertex whose tangent plane lies
// below the hit (a concave corner) does not pull it down: it adds nothing, so the lift is never
// into the surface. The lift is 0 at the vertices, continuous across edges (it depends only on an
// edge's two vertices there) and no longer than the triangle's longest edge. Needs vertex normals;
// a zero normal adds nothing.
[[gnu::always_inline]] inline Vec3f smoothSurfaceLift(const GeometryRecord& geometry, unsigned primitive, float u, float v, float side) {
  const std::uint32_t* tri = &geometry.indices[3 * primitive];
  const Vec3f p0 = geometry.positions[tri[0]], p1 = geometry.positions[tri[1]], p2 = geometry.positions[tri[2]];
  const Vec3f hit = p0 + (p1 - p0) * u + (p2 - p0) * v;
  const Vec3f n0 = geometry.normals[tri[0]], n1 = geometry.normals[tri[1]], n2 = geometry.normals[tri[2]];
  // Signed heights of the hit above the vertices' tangent planes, times |n| (towards `side`), where
  // negative (the plane above the hit), times the barycentric weight.
  const float h0 = std::min(side * ((hit - p0) ^ n0), 0.0f) * (1 - u - v);
  const float h1 = std::min(side * ((hit - p1) ^ n1), 0.0f) * u;
  const float h2 = std::min(side * ((hit - p2) ^ n2), 0.0f) * v;
  // One division for the three 1 / |n|^2 (a zero normal adds nothing).
  const float l0 = std::max(n0 ^ n0, 1e-12f), l1 = std::max(n1 ^ n1, 1e-12f), l2 = std::max(n2 ^ n2, 1e-12f);
  const float r = -side / (l0 * l1 * l2);
  return n0 * (h0 * l1 * l2 * r) + n1 * (h1 * l0 * l2 * r) + n2 * (h2 * l0 * l1 * r);
}

// Whether a hit lies within about one pixel (t * pixelAngle) of an edge of its triangle.
bool nearEdge(const InstanceRecord& instance, const GeometryRecord& geometry, unsigned primitive, float u, float v, float t,
              float pixelAngle);

// Per-lane surface records of one packet. A missed lane holds harmless values (normals +Z, black,
// rough, hitMask 0), so that the passes need no branch for it.
template <int N>
struct SurfaceLanes {
  // gatherSurfaces: what was hit.
  alignas(64) float hitMask[N];              // 1 where the ray hit, else 0
  alignas(64) float ngx[N], ngy[N], ngz[N];  // geometric normal (world; placeSurfaces: unit, facing the viewer)
  alignas(64) float nsx[N], nsy[N], nsz[N];  // shading normal (world; placeSurfaces: unit, on the geometric normal's side)
  // Where shadow and occlusion rays start, relative to the hit point (world): smoothSurfaceLift on
  // the side the viewer sees; 0 without vertex normals and on a miss.
  alignas(64) float liftx[N], lifty[N], liftz[N];
  alignas(64) float base[3][N];              // base colour, texture included
  alignas(64) float sss[3][N];               // subsurface tint of the wrapped light
  alignas(64) float alpha[N], wrap[N], rough[N], metal[N];  // MaterialTerms
  alignas(64) float objectId[N];             // the id AOV's value (0 on a miss)
  bool edgeLine[N];                          // wireframe view: the hit is on a drawn edge
  // placeSurfaces: where it is and how it is seen.
  alignas(64) float px[N], py[N], pz[N];     // the hit point (world; the eye on a miss)
  alignas(64) float vx[N], vy[N], vz[N];     // unit vector towards the viewer
  alignas(64) float depth[N];                // distance along the camera's view axis (0 on a miss)
  alignas(64) float nv[N];                   // n.v with the shading normal, at least 1e-4
  // evaluateMaterials (brdf.h): the BRDF's weights.
  alignas(64) float kd[3][N];                // diffuse albedo / pi
  alignas(64) float f0[3][N];                // Fresnel reflectance at normal incidence (0 on a miss)
};

// The gather pass, scalar: reads the hits of `rays` (valid lanes only) and the scene through
// `cache`; writes hitMask, both normals (unnormalised), the shadow rays' lift, base (textured), sss,
// the material terms, objectId and edgeLine of `s`. Returns whether any lane hit.
template <int N>
[[gnu::always_inline]] inline bool gatherSurfaces(const Scene& scene, float pixelAngle, bool wireframe, const int* valid,
                                                  const RTCRayHitNt<N>& rays, ShadeCache& cache, SurfaceLanes<N>& s) {
  bool anyHit = false;
  for (int lane = 0; lane < N; ++lane) {
    bool hit = valid[lane] && rays.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID;
    s.hitMask[lane] = hit ? 1.0f : 0.0f;
    s.edgeLine[lane] = false;
    if (!hit) {
      s.ngx[lane] = s.ngy[lane] = s.nsx[lane] = s.nsy[lane] = 0.0f;
      s.ngz[lane] = s.nsz[lane] = 1.0f;
      s.liftx[lane] = s.lifty[lane] = s.liftz[lane] = 0.0f;
      for (int c = 0; c < 3; ++c) s.base[c][lane] = s.sss[c][lane] = 0.0f;
      s.alpha[lane] = 1.0f, s.wrap[lane] = 0.0f, s.rough[lane] = 1.0f, s.objectId[lane] = 0.0f, s.metal[lane] = 0.0f;
      continue;
    }
    anyHit = true;
    unsigned inst = rays.hit.instID[0][lane], geom = rays.hit.geomID[lane];
    if (inst != cache.instID || geom != cache.geomID) cache.update(scene, inst, geom);
    Vec3f ng(rays.hit.Ng_x[lane], rays.hit.Ng_y[lane], rays.hit.Ng_z[lane]);
    if (!cache.identityNormals) ng = transformDirection(cache.instance->normalToWorld, ng);
    Vec3f ns = ng;
    const GeometryRecord& geometry = *cache.geometry;
    const unsigned primitive = rays.hit.primID[lane];
    const float u = rays.hit.u[lane], v = rays.hit.v[lane];
    Vec3f lift(0.0f);
    if (!geometry.normals.empty()) {
      const std::uint32_t* tri = &geometry.indices[3 * primitive];
      ns = geometry.normals[tri[0]] * (1 - u - v) + geometry.normals[tri[1]] * u + geometry.normals[tri[2]] * v;
      if (!cache.identityNormals) ns = transformDirection(cache.instance->normalToWorld, ns);
      // Lift towards the viewer's side of the triangle (placeSurfaces turns both normals there):
      // along the vertex normals where they point to that side, against them where they do not.
      const Vec3f dir(rays.ray.dir_x[lane], rays.ray.dir_y[lane], rays.ray.dir_z[lane]);
      const bool viewerOnNormalSide = ((ng ^ dir) < 0) == ((ns ^ ng) >= 0);
      lift = smoothSurfaceLift(geometry, primitive, u, v, viewerOnNormalSide ? 1.0f : -1.0f);
      if (!cache.identityNormals) lift = transformDirection(cache.instance->objectToWorld, lift);
    }
    const MaterialTerms& m = cache.terms;
    Color3f baseColor = m.base;
    if (m.textured) applyTextures(cache, primitive, u, v, rays.ray.tfar[lane], pixelAngle, &baseColor, &ns);
    s.ngx[lane] = ng.x, s.ngy[lane] = ng.y, s.ngz[lane] = ng.z;
    s.nsx[lane] = ns.x, s.nsy[lane] = ns.y, s.nsz[lane] = ns.z;
    s.liftx[lane] = lift.x, s.lifty[lane] = lift.y, s.liftz[lane] = lift.z;
    if (wireframe) s.edgeLine[lane] = nearEdge(*cache.instance, geometry, primitive, u, v, rays.ray.tfar[lane], pixelAngle);
    s.base[0][lane] = baseColor.x, s.base[1][lane] = baseColor.y, s.base[2][lane] = baseColor.z;
    s.sss[0][lane] = m.subsurface.x, s.sss[1][lane] = m.subsurface.y, s.sss[2][lane] = m.subsurface.z;
    s.alpha[lane] = m.alpha;
    s.rough[lane] = m.roughness;
    s.wrap[lane] = m.wrap;
    s.objectId[lane] = static_cast<float>(cache.instance->objectId);
    s.metal[lane] = m.metallic;
  }
  return anyHit;
}

// The placement pass, branch-free, no divisions: reads the rays (direction, hit distance), `eye`,
// `viewAxis` (the camera's unit forward) and hitMask and the normals of `s`; writes the hit points,
// view vectors, depth and n.v of `s`, and turns both normals unit and towards the viewer
// (two-sided surfaces; a zero shading normal becomes the geometric one).
template <int N>
[[gnu::always_inline]] inline void placeSurfaces(const RTCRayHitNt<N>& rays, const Vec3f eye, const Vec3f viewAxis, SurfaceLanes<N>& s) {
  for (int lane = 0; lane < N; ++lane) {
    float dx = rays.ray.dir_x[lane], dy = rays.ray.dir_y[lane], dz = rays.ray.dir_z[lane];
    const float tfar = rays.ray.tfar[lane];  // loaded unconditionally: a conditional load would stop vectorising
    float t = s.hitMask[lane] > 0 ? tfar : 0.0f;
    s.px[lane] = eye.x + dx * t;
    s.py[lane] = eye.y + dy * t;
    s.pz[lane] = eye.z + dz * t;
    s.depth[lane] = t * (dx * viewAxis.x + dy * viewAxis.y + dz * viewAxis.z);
    float invDir = 1.0f / std::sqrt(dx * dx + dy * dy + dz * dz);
    s.vx[lane] = -dx * invDir, s.vy[lane] = -dy * invDir, s.vz[lane] = -dz * invDir;
    float gx = s.ngx[lane], gy = s.ngy[lane], gz = s.ngz[lane];
    float g = 1.0f / std::sqrt(gx * gx + gy * gy + gz * gz);
    if (gx * dx + gy * dy + gz * dz > 0) g = -g;  // two-sided: face the viewer
    gx *= g, gy *= g, gz *= g;
    float sx = s.nsx[lane], sy = s.nsy[lane], sz = s.nsz[lane];
    float len2 = sx * sx + sy * sy + sz * sz;
    bool usable = len2 > 1e-24f;
    float n = 1.0f / std::sqrt(usable ? len2 : 1.0f);
    if (sx * gx + sy * gy + sz * gz < 0) n = -n;
    sx = usable ? sx * n : gx, sy = usable ? sy * n : gy, sz = usable ? sz * n : gz;
    s.ngx[lane] = gx, s.ngy[lane] = gy, s.ngz[lane] = gz;
    s.nsx[lane] = sx, s.nsy[lane] = sy, s.nsz[lane] = sz;
    s.nv[lane] = std::max(sx * s.vx[lane] + sy * s.vy[lane] + sz * s.vz[lane], 1e-4f);
  }
}

}  // namespace hf::render
