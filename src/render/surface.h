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

// The shadow terminator lift (Hanika, "Hacking the Shadow Terminator", Ray Tracing Gems II, 2021):
// the hit at barycentrics (u, v) of a triangle, projected onto the tangent plane of each of its
// three vertices (the plane through the vertex, normal to its vertex normal), the three
// projections blended with the barycentrics, minus the hit: how far the smooth surface the vertex
// normals describe lies above the flat triangle there. Object space. `side` is +1 to lift towards
// the side the vertex normals point to, -1 towards the other. A vertex whose tangent plane lies
// below the hit (a concave corner) does not pull it down: it adds nothing, so the lift is never
// into the surface. The lift is 0 at the vertices, continuous across edges (it depends only on an
// edge's two vertices there) and no longer than the triangle's longest edge. A zero normal adds
// nothing, so a lane whose normals are all 0 (no vertex normals, or a miss) gets no lift.
//
// Its inputs at each lane of a packet, gathered by gatherSurfaces. The gathers (three vertices'
// positions and normals per lane) are scalar; the arithmetic then runs in smoothSurfaceLifts, a
// loop over the lanes that vectorises. (Done inside the scalar gather loop it spilled registers
// and branched on the signs of the heights, about a quarter of the renderer's time on a smooth
// mesh.)
template <int N>
struct LiftInputs {
  alignas(64) float p[3][3][N];         // [vertex][axis][lane]: the triangle's vertex positions
  alignas(64) float n[3][3][N];         // [vertex][axis][lane]: its vertex normals, 0 where none
  alignas(64) float u[N], v[N];         // the hit's barycentrics
  alignas(64) float side[N];            // +1 or -1, as above
  const Mat44f* objectToWorld[N];       // the lift's transform to world space; null for identity
};

// No lift at `lane` (a miss, or no vertex normals).
template <int N>
inline void clearLift(LiftInputs<N>& in, int lane) {
  for (int k = 0; k < 3; ++k)
    for (int axis = 0; axis < 3; ++axis) in.p[k][axis][lane] = in.n[k][axis][lane] = 0.0f;
  in.u[lane] = in.v[lane] = 0.0f, in.side[lane] = 1.0f, in.objectToWorld[lane] = nullptr;
}

// The lift pass: reads `in`; writes liftx, lifty, liftz of `s` (world space).
template <int N>
[[gnu::always_inline]] inline void smoothSurfaceLifts(const LiftInputs<N>& in, SurfaceLanes<N>& s) {
  for (int lane = 0; lane < N; ++lane) {
    const float u = in.u[lane], v = in.v[lane], w = 1 - u - v, side = in.side[lane];
    const float p0x = in.p[0][0][lane], p0y = in.p[0][1][lane], p0z = in.p[0][2][lane];
    const float p1x = in.p[1][0][lane], p1y = in.p[1][1][lane], p1z = in.p[1][2][lane];
    const float p2x = in.p[2][0][lane], p2y = in.p[2][1][lane], p2z = in.p[2][2][lane];
    const float n0x = in.n[0][0][lane], n0y = in.n[0][1][lane], n0z = in.n[0][2][lane];
    const float n1x = in.n[1][0][lane], n1y = in.n[1][1][lane], n1z = in.n[1][2][lane];
    const float n2x = in.n[2][0][lane], n2y = in.n[2][1][lane], n2z = in.n[2][2][lane];
    const float hx = p0x + (p1x - p0x) * u + (p2x - p0x) * v;
    const float hy = p0y + (p1y - p0y) * u + (p2y - p0y) * v;
    const float hz = p0z + (p1z - p0z) * u + (p2z - p0z) * v;
    // Signed heights of the hit above the vertices' tangent planes, times |n| (towards `side`), where
    // negative (the plane above the hit), times the barycentric weight.
    const float h0 = std::min(side * ((hx - p0x) * n0x + (hy - p0y) * n0y + (hz - p0z) * n0z), 0.0f) * w;
    const float h1 = std::min(side * ((hx - p1x) * n1x + (hy - p1y) * n1y + (hz - p1z) * n1z), 0.0f) * u;
    const float h2 = std::min(side * ((hx - p2x) * n2x + (hy - p2y) * n2y + (hz - p2z) * n2z), 0.0f) * v;
    // One division for the three 1 / |n|^2 (a zero normal adds nothing).
    const float l0 = std::max(n0x * n0x + n0y * n0y + n0z * n0z, 1e-12f);
    const float l1 = std::max(n1x * n1x + n1y * n1y + n1z * n1z, 1e-12f);
    const float l2 = std::max(n2x * n2x + n2y * n2y + n2z * n2z, 1e-12f);
    const float r = -side / (l0 * l1 * l2);
    const float a0 = h0 * l1 * l2 * r, a1 = h1 * l0 * l2 * r, a2 = h2 * l0 * l1 * r;
    s.liftx[lane] = n0x * a0 + n1x * a1 + n2x * a2;
    s.lifty[lane] = n0y * a0 + n1y * a1 + n2y * a2;
    s.liftz[lane] = n0z * a0 + n1z * a1 + n2z * a2;
  }
  for (int lane = 0; lane < N; ++lane) {
    if (!in.objectToWorld[lane]) continue;
    const Vec3f lift = transformDirection(*in.objectToWorld[lane], Vec3f(s.liftx[lane], s.lifty[lane], s.liftz[lane]));
    s.liftx[lane] = lift.x, s.lifty[lane] = lift.y, s.liftz[lane] = lift.z;
  }
}

// The gather pass, scalar: reads the hits of `rays` (valid lanes only) and the scene through
// `cache`; writes hitMask, both normals (unnormalised), the shadow rays' lift, base (textured), sss,
// the material terms, objectId and edgeLine of `s`. Returns whether any lane hit.
template <int N>
[[gnu::always_inline]] inline bool gatherSurfaces(const Scene& scene, float pixelAngle, bool wireframe, const int* valid,
                                                  const RTCRayHitNt<N>& rays, ShadeCache& cache, SurfaceLanes<N>& s) {
  bool anyHit = false;
  LiftInputs<N> lift;
  for (int lane = 0; lane < N; ++lane) {
    bool hit = valid[lane] && rays.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID;
    s.hitMask[lane] = hit ? 1.0f : 0.0f;
    s.edgeLine[lane] = false;
    if (!hit) {
      s.ngx[lane] = s.ngy[lane] = s.nsx[lane] = s.nsy[lane] = 0.0f;
      s.ngz[lane] = s.nsz[lane] = 1.0f;
      clearLift(lift, lane);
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
    if (!geometry.normals.empty()) {
      const std::uint32_t* tri = &geometry.indices[3 * primitive];
      const Vec3f n0 = geometry.normals[tri[0]], n1 = geometry.normals[tri[1]], n2 = geometry.normals[tri[2]];
      ns = n0 * (1 - u - v) + n1 * u + n2 * v;
      if (!cache.identityNormals) ns = transformDirection(cache.instance->normalToWorld, ns);
      // Lift towards the viewer's side of the triangle (placeSurfaces turns both normals there):
      // along the vertex normals where they point to that side, against them where they do not.
      const Vec3f dir(rays.ray.dir_x[lane], rays.ray.dir_y[lane], rays.ray.dir_z[lane]);
      const bool viewerOnNormalSide = ((ng ^ dir) < 0) == ((ns ^ ng) >= 0);
      const Vec3f n[3] = {n0, n1, n2};
      for (int k = 0; k < 3; ++k) {
        const Vec3f& p = geometry.positions[tri[k]];
        for (int axis = 0; axis < 3; ++axis) lift.p[k][axis][lane] = p[axis], lift.n[k][axis][lane] = n[k][axis];
      }
      lift.u[lane] = u, lift.v[lane] = v, lift.side[lane] = viewerOnNormalSide ? 1.0f : -1.0f;
      lift.objectToWorld[lane] = cache.identityNormals ? nullptr : &cache.instance->objectToWorld;
    } else {
      clearLift(lift, lane);
    }
    const MaterialTerms& m = cache.terms;
    Color3f baseColor = m.base;
    if (m.textured) applyTextures(cache, primitive, u, v, rays.ray.tfar[lane], pixelAngle, &baseColor, &ns);
    s.ngx[lane] = ng.x, s.ngy[lane] = ng.y, s.ngz[lane] = ng.z;
    s.nsx[lane] = ns.x, s.nsy[lane] = ns.y, s.nsz[lane] = ns.z;
    if (wireframe) s.edgeLine[lane] = nearEdge(*cache.instance, geometry, primitive, u, v, rays.ray.tfar[lane], pixelAngle);
    s.base[0][lane] = baseColor.x, s.base[1][lane] = baseColor.y, s.base[2][lane] = baseColor.z;
    s.sss[0][lane] = m.subsurface.x, s.sss[1][lane] = m.subsurface.y, s.sss[2][lane] = m.subsurface.z;
    s.alpha[lane] = m.alpha;
    s.rough[lane] = m.roughness;
    s.wrap[lane] = m.wrap;
    s.objectId[lane] = static_cast<float>(cache.instance->objectId);
    s.metal[lane] = m.metallic;
  }
  smoothSurfaceLifts(lift, s);
  return anyHit;
}

// The placement pass, branch-free, no divisions: reads the rays (origin, direction, hit distance: the
// origin is the eye, or a point of the lens's aperture), `viewAxis` (the camera's unit forward) and
// hitMask and the normals of `s`; writes the hit points,
// view vectors, depth and n.v of `s`, and turns both normals unit and towards the viewer
// (two-sided surfaces; a zero shading normal becomes the geometric one).
template <int N>
[[gnu::always_inline]] inline void placeSurfaces(const RTCRayHitNt<N>& rays, const Vec3f viewAxis, SurfaceLanes<N>& s) {
  for (int lane = 0; lane < N; ++lane) {
    float dx = rays.ray.dir_x[lane], dy = rays.ray.dir_y[lane], dz = rays.ray.dir_z[lane];
    const float tfar = rays.ray.tfar[lane];  // loaded unconditionally: a conditional load would stop vectorising
    float t = s.hitMask[lane] > 0 ? tfar : 0.0f;
    s.px[lane] = rays.ray.org_x[lane] + dx * t;
    s.py[lane] = rays.ray.org_y[lane] + dy * t;
    s.pz[lane] = rays.ray.org_z[lane] + dz * t;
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
