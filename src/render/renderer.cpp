// The integrator. Shading runs as branch-free loops over the lanes of a packet so that GCC
// vectorises them (this file is built with -fno-math-errno -fno-trapping-math, which change no
// computed value); see docs/benchmarks.md for the measurements behind each choice.
#include "render/renderer.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <xmmintrin.h>
#include <pmmintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace hf::render {

namespace {

constexpr int kTileSize = 16;
constexpr float kInfinity = std::numeric_limits<float>::infinity();

// Embree's packet calls by width; RTCRayHitNt<N> has the layout of RTCRayHit4/8/16.
void intersect(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayHitNt<4>* rays) {
  rtcIntersect4(valid, scene, context, reinterpret_cast<RTCRayHit4*>(rays));
}
void intersect(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayHitNt<8>* rays) {
  rtcIntersect8(valid, scene, context, reinterpret_cast<RTCRayHit8*>(rays));
}
void intersect(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayHitNt<16>* rays) {
  rtcIntersect16(valid, scene, context, reinterpret_cast<RTCRayHit16*>(rays));
}
void occluded(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayNt<4>* rays) {
  rtcOccluded4(valid, scene, context, reinterpret_cast<RTCRay4*>(rays));
}
void occluded(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayNt<8>* rays) {
  rtcOccluded8(valid, scene, context, reinterpret_cast<RTCRay8*>(rays));
}
void occluded(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayNt<16>* rays) {
  rtcOccluded16(valid, scene, context, reinterpret_cast<RTCRay16*>(rays));
}

// Chris Wellons' lowbias32: cheap, well-mixed, and the same on every machine.
std::uint32_t mix32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

float toUnitFloat(std::uint32_t bits) { return static_cast<float>(bits >> 8) * 0x1.0p-24f; }

// The camera as a ray generator: direction = forward + (2u-1) right + (1-2v) up, scaled by fov.
struct RayGenerator {
  Vec3f eye, forward, right, up;
  RayGenerator(const Camera& camera, int width, int height) {
    eye = camera.eye;
    forward = camera.lookAt - camera.eye;
    if (forward.length() < 1e-12f) throw RenderError("camera EYE and LOOKAT are the same point");
    forward.normalize();
    right = forward % camera.up;
    if (right.length() < 1e-6f) throw RenderError("camera UP is parallel to the viewing direction");
    right.normalize();
    Vec3f trueUp = right % forward;
    float halfHeight = std::tan(radians(camera.fovDegrees) * 0.5f);
    float halfWidth = halfHeight * static_cast<float>(width) / static_cast<float>(height);
    right *= halfWidth;
    up = trueUp * halfHeight;
  }
  // (sx, sy) in pixels from the top-left corner, normalised by image size to [0, 1].
  Vec3f direction(float u, float v) const { return forward + right * (2.0f * u - 1.0f) + up * (1.0f - 2.0f * v); }
};

struct ShadingLight {
  LightType type;
  Vec3f position;
  Vec3f toLight;  // Directional: unit vector towards the light
  Color3f intensity;
};

// Per-pixel accumulation for one tile.
struct TileAccumulator {
  float rgba[kTileSize * kTileSize][4];
  float depth[kTileSize * kTileSize];
};

// The shading terms of one (instance, geometry) pair, computed once per tile instead of per hit.
struct MaterialTerms {
  Color3f diffuse{0.0f}, specular{0.0f}, ambient{0.0f};
  float exponent = 1;
  int integerExponent = -1;  // exponent when it is an integer in [0, 2^16), else -1
};

// The last (instance, geometry) seen in this tile: packets almost always hit one object.
struct ShadeCache {
  unsigned instID = RTC_INVALID_GEOMETRY_ID, geomID = RTC_INVALID_GEOMETRY_ID;
  const InstanceRecord* instance = nullptr;
  const GeometryRecord* geometry = nullptr;
  bool identityNormals = false;
  MaterialTerms terms;

  void update(const Scene& scene, const RenderSettings& settings, unsigned inst, unsigned geom) {
    instID = inst;
    geomID = geom;
    const Scene::HitTarget target = scene.hitTarget(inst, geom);
    instance = target.instance;
    geometry = target.geometry;
    identityNormals = instance->normalToWorld == Mat44f();
    const model::Material& m = geometry->material;
    Color3f base = instance->colorOverride ? *instance->colorOverride : m.baseColor;
    terms.diffuse = base * ((1.0f - m.metallic) / kPi);
    Color3f f0 = Color3f(0.04f) * (1.0f - m.metallic) + base * m.metallic;
    float r = std::max(m.roughness, 0.03f);
    terms.exponent = std::clamp(2.0f / (r * r * r * r) - 2.0f, 1.0f, 10000.0f);
    terms.specular = f0 * ((terms.exponent + 8.0f) / (8.0f * kPi));
    terms.ambient = settings.ambient * (base * (1.0f - m.metallic) + f0);
    terms.integerExponent = terms.exponent == std::floor(terms.exponent) && terms.exponent < 65536.0f ? static_cast<int>(terms.exponent) : -1;
  }
};

// The renderer's hash, inlined (bit-identical to hf::render::sampleHash).
inline std::uint32_t inlineSampleHash(std::uint32_t x, std::uint32_t y, std::uint32_t sample, std::uint32_t frame) {
  return mix32(x ^ mix32(y ^ mix32(sample ^ mix32(frame + 0x9e3779b9U))));
}

template <int N>
class TileRenderer {
 public:
  TileRenderer(const Scene& scene, const RayGenerator& camera, std::span<const ShadingLight> lights, const RenderSettings& settings,
               const Vec3f& viewAxis)
      : scene_(scene), camera_(camera), lights_(lights), settings_(settings), viewAxis_(viewAxis) {
    columns_ = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(settings.samples))));
    // The angle one pixel subtends (vertically), so that t * pixelAngle_ is a pixel's size at t.
    pixelAngle_ = 2.0f * camera.up.length() / static_cast<float>(settings.height);
    rows_ = (settings.samples + columns_ - 1) / columns_;
  }

  void render(int x0, int y0, int x1, int y1, Frame& frame) const {
    constexpr int kBlockW = 4;
    constexpr int kBlockH = N / 4;
    TileAccumulator acc;
    for (int i = 0; i < kTileSize * kTileSize; ++i) {
      acc.rgba[i][0] = acc.rgba[i][1] = acc.rgba[i][2] = acc.rgba[i][3] = 0;
      acc.depth[i] = kInfinity;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    RTCIntersectContext shadowContext;  // see shade(): rtcOccluded16 must not get the COHERENT flag
    rtcInitIntersectContext(&shadowContext);
    ShadeCache cache;
    const float invW = 1.0f / static_cast<float>(settings_.width);
    const float invH = 1.0f / static_cast<float>(settings_.height);
    // reciprocals instead of two divisions per ray (x / 1 and x * 1 are the same at 1 spp)
    const float invColumns = 1.0f / static_cast<float>(columns_), invRows = 1.0f / static_cast<float>(rows_);

    for (int sample = 0; sample < settings_.samples; ++sample) {
      const int stratumX = sample % columns_, stratumY = sample / columns_;
      for (int by = y0; by < y1; by += kBlockH) {
        for (int bx = x0; bx < x1; bx += kBlockW) {
          alignas(64) int valid[N];
          alignas(64) RTCRayHitNt<N> rays;
          int local[N];
          for (int lane = 0; lane < N; ++lane) {
            int px = bx + lane % kBlockW, py = by + lane / kBlockW;
            bool inside = px < x1 && py < y1;
            valid[lane] = inside ? -1 : 0;
            local[lane] = (py - y0) * kTileSize + (px - x0);
            std::uint32_t h = inlineSampleHash(static_cast<std::uint32_t>(px), static_cast<std::uint32_t>(py), static_cast<std::uint32_t>(sample), settings_.frameSeed);
            float jx = (static_cast<float>(stratumX) + toUnitFloat(h)) * invColumns;
            float jy = (static_cast<float>(stratumY) + toUnitFloat(mix32(h))) * invRows;
            Vec3f d = camera_.direction((static_cast<float>(px) + jx) * invW, (static_cast<float>(py) + jy) * invH);
            rays.ray.org_x[lane] = camera_.eye.x;
            rays.ray.org_y[lane] = camera_.eye.y;
            rays.ray.org_z[lane] = camera_.eye.z;
            rays.ray.dir_x[lane] = d.x;
            rays.ray.dir_y[lane] = d.y;
            rays.ray.dir_z[lane] = d.z;
            rays.ray.tnear[lane] = 0.0f;
            rays.ray.tfar[lane] = kInfinity;
            rays.ray.time[lane] = 0.0f;
            rays.ray.mask[lane] = 0xFFFFFFFFu;
            rays.ray.id[lane] = static_cast<unsigned>(lane);
            rays.ray.flags[lane] = 0;
            rays.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
            rays.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
          }
          rtcIntersectNt(valid, scene_.handle(), &context, rays);
          shade(valid, rays, local, acc, cache, shadowContext);
        }
      }
    }

    const float invSamples = 1.0f / static_cast<float>(settings_.samples);
    const std::size_t channels = frame.channelCount();
    for (int y = y0; y < y1; ++y) {
      float* out = &frame.at(x0, y, 0);
      for (int x = x0; x < x1; ++x, out += channels) {
        int i = (y - y0) * kTileSize + (x - x0);
        out[0] = acc.rgba[i][0] * invSamples;
        out[1] = acc.rgba[i][1] * invSamples;
        out[2] = acc.rgba[i][2] * invSamples;
        out[3] = acc.rgba[i][3] * invSamples;
        out[4] = acc.depth[i];
      }
    }
  }

 private:
  // Whether a hit lies within about one pixel of an edge of its triangle (unchanged from the renderer).
  bool nearEdge(const InstanceRecord& instance, const GeometryRecord& geometry, unsigned primitive, float u, float v, float t) const {
    const std::uint32_t* tri = &geometry.indices[3 * primitive];
    Vec3f p0 = transformPoint(instance.objectToWorld, geometry.positions[tri[0]]);
    Vec3f p1 = transformPoint(instance.objectToWorld, geometry.positions[tri[1]]);
    Vec3f p2 = transformPoint(instance.objectToWorld, geometry.positions[tri[2]]);
    float doubleArea = ((p1 - p0) % (p2 - p0)).length();
    if (doubleArea <= 0) return false;
    const float b[3] = {1 - u - v, u, v};
    const float opposite[3] = {(p2 - p1).length(), (p2 - p0).length(), (p1 - p0).length()};
    float width = t * pixelAngle_;
    for (int i = 0; i < 3; ++i)
      if (opposite[i] > 0 && b[i] * doubleArea / opposite[i] < width) return true;
    return false;
  }

  static void rtcIntersectNt(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayHitNt<N>& rays) {
    intersect(valid, scene, context, &rays);
  }

  // Shading in structure-of-arrays form: one scalar gather pass (hit records, vertex
  // normals, material terms), then branch-free loops over the lanes that GCC vectorises, with
  // reciprocal square roots instead of divisions and an integer-exponent pow by squaring.
  void shade(const int* valid, const RTCRayHitNt<N>& rays, const int* local, TileAccumulator& acc, ShadeCache& cache,
             RTCIntersectContext& shadowContext) const {
    alignas(64) float hitMask[N];                      // 1 where the ray hit, else 0
    alignas(64) float ngx[N], ngy[N], ngz[N];          // geometric normal (world, unnormalised)
    alignas(64) float nsx[N], nsy[N], nsz[N];          // shading normal (world, unnormalised)
    alignas(64) float kd[3][N], ks[3][N], ka[3][N], ex[N];
    alignas(64) float px[N], py[N], pz[N], vx[N], vy[N], vz[N];
    alignas(64) float color[3][N];
    bool edgeLine[N];  // wireframe view: the hit is on a drawn edge
    const bool wireframe = settings_.view == View::Wireframe;
    bool anyHit = false, uniformExponent = true;
    int exponent0 = -2;
    for (int lane = 0; lane < N; ++lane) {
      bool hit = valid[lane] && rays.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID;
      hitMask[lane] = hit ? 1.0f : 0.0f;
      edgeLine[lane] = false;
      if (!hit) {
        ngx[lane] = ngy[lane] = nsx[lane] = nsy[lane] = 0.0f;
        ngz[lane] = nsz[lane] = 1.0f;
        for (int c = 0; c < 3; ++c) kd[c][lane] = ks[c][lane] = ka[c][lane] = 0.0f;
        ex[lane] = 1.0f;
        continue;
      }
      anyHit = true;
      unsigned inst = rays.hit.instID[0][lane], geom = rays.hit.geomID[lane];
      if (inst != cache.instID || geom != cache.geomID) cache.update(scene_, settings_, inst, geom);
      Vec3f ng(rays.hit.Ng_x[lane], rays.hit.Ng_y[lane], rays.hit.Ng_z[lane]);
      if (!cache.identityNormals) ng = transformDirection(cache.instance->normalToWorld, ng);
      Vec3f ns = ng;
      const GeometryRecord& geometry = *cache.geometry;
      if (!geometry.normals.empty()) {
        const std::uint32_t* tri = &geometry.indices[3 * rays.hit.primID[lane]];
        float u = rays.hit.u[lane], v = rays.hit.v[lane];
        ns = geometry.normals[tri[0]] * (1 - u - v) + geometry.normals[tri[1]] * u + geometry.normals[tri[2]] * v;
        if (!cache.identityNormals) ns = transformDirection(cache.instance->normalToWorld, ns);
      }
      ngx[lane] = ng.x, ngy[lane] = ng.y, ngz[lane] = ng.z;
      nsx[lane] = ns.x, nsy[lane] = ns.y, nsz[lane] = ns.z;
      if (wireframe) edgeLine[lane] = nearEdge(*cache.instance, geometry, rays.hit.primID[lane], rays.hit.u[lane], rays.hit.v[lane], rays.ray.tfar[lane]);
      const MaterialTerms& m = cache.terms;
      kd[0][lane] = m.diffuse.x, kd[1][lane] = m.diffuse.y, kd[2][lane] = m.diffuse.z;
      ks[0][lane] = m.specular.x, ks[1][lane] = m.specular.y, ks[2][lane] = m.specular.z;
      ka[0][lane] = m.ambient.x, ka[1][lane] = m.ambient.y, ka[2][lane] = m.ambient.z;
      ex[lane] = m.exponent;
      if (exponent0 == -2) exponent0 = m.integerExponent;
      uniformExponent = uniformExponent && m.integerExponent == exponent0 && exponent0 >= 0;
    }
    if (!anyHit) {
      for (int lane = 0; lane < N; ++lane) {
        if (!valid[lane]) continue;
        float* a = acc.rgba[local[lane]];
        a[0] += settings_.background.x;
        a[1] += settings_.background.y;
        a[2] += settings_.background.z;
      }
      return;
    }

    // Surface points, normals facing the viewer, depth: no branches, no divisions.
    alignas(64) float depth[N];
    for (int lane = 0; lane < N; ++lane) {
      float dx = rays.ray.dir_x[lane], dy = rays.ray.dir_y[lane], dz = rays.ray.dir_z[lane];
      float t = hitMask[lane] > 0 ? rays.ray.tfar[lane] : 0.0f;
      px[lane] = camera_.eye.x + dx * t;
      py[lane] = camera_.eye.y + dy * t;
      pz[lane] = camera_.eye.z + dz * t;
      depth[lane] = t * (dx * viewAxis_.x + dy * viewAxis_.y + dz * viewAxis_.z);
      float invDir = 1.0f / std::sqrt(dx * dx + dy * dy + dz * dz);
      vx[lane] = -dx * invDir, vy[lane] = -dy * invDir, vz[lane] = -dz * invDir;
      float gx = ngx[lane], gy = ngy[lane], gz = ngz[lane];
      float g = 1.0f / std::sqrt(gx * gx + gy * gy + gz * gz);
      if (gx * dx + gy * dy + gz * dz > 0) g = -g;  // two-sided: face the viewer
      gx *= g, gy *= g, gz *= g;
      float sx = nsx[lane], sy = nsy[lane], sz = nsz[lane];
      float len2 = sx * sx + sy * sy + sz * sz;
      bool usable = len2 > 1e-24f;
      float s = 1.0f / std::sqrt(usable ? len2 : 1.0f);
      if (sx * gx + sy * gy + sz * gz < 0) s = -s;
      sx = usable ? sx * s : gx, sy = usable ? sy * s : gy, sz = usable ? sz * s : gz;
      ngx[lane] = gx, ngy[lane] = gy, ngz[lane] = gz;
      nsx[lane] = sx, nsy[lane] = sy, nsz[lane] = sz;
      for (int c = 0; c < 3; ++c) color[c][lane] = ka[c][lane];
    }
    for (int lane = 0; lane < N; ++lane)
      if (hitMask[lane] > 0) acc.depth[local[lane]] = std::min(acc.depth[local[lane]], depth[lane]);

    for (const ShadingLight& light : lights_) {
      alignas(64) int shadowValid[N];
      alignas(64) RTCRayNt<N> shadow;
      alignas(64) float lx[N], ly[N], lz[N], irradiance[N];
      // One branch-free loop per light type, so that it vectorises.
      auto setup = [&]<bool kPoint>() {
        for (int lane = 0; lane < N; ++lane) {
          float x = light.toLight.x, y = light.toLight.y, z = light.toLight.z, e = 1.0f, tfar = kInfinity;
          if constexpr (kPoint) {
            x = light.position.x - px[lane], y = light.position.y - py[lane], z = light.position.z - pz[lane];
            float d2 = std::max(x * x + y * y + z * z, 1e-30f);
            float invD = 1.0f / std::sqrt(d2);
            x *= invD, y *= invD, z *= invD;
            e = invD * invD;
            tfar = d2 * invD * (1.0f - 1e-4f);
          }
          float cosine = x * nsx[lane] + y * nsy[lane] + z * nsz[lane];
          float cosGeometric = x * ngx[lane] + y * ngy[lane] + z * ngz[lane];
          bool active = hitMask[lane] > 0 && cosine > 0 && cosGeometric > 0;
          lx[lane] = x, ly[lane] = y, lz[lane] = z;
          irradiance[lane] = active ? e * cosine : 0.0f;
          float scale = 1e-4f * (1.0f + std::max(std::max(std::fabs(px[lane]), std::fabs(py[lane])), std::fabs(pz[lane])));
          // Inactive lanes stay harmless (Embree's packet kernels read them too).
          shadow.org_x[lane] = active ? px[lane] + ngx[lane] * scale : 0.0f;
          shadow.org_y[lane] = active ? py[lane] + ngy[lane] * scale : 0.0f;
          shadow.org_z[lane] = active ? pz[lane] + ngz[lane] * scale : 0.0f;
          shadow.dir_x[lane] = active ? x : 0.0f;
          shadow.dir_y[lane] = active ? y : 0.0f;
          shadow.dir_z[lane] = active ? z : 1.0f;
          shadow.tnear[lane] = 0.0f;
          shadow.tfar[lane] = active ? tfar : -kInfinity;
          shadow.time[lane] = 0.0f;
          shadow.mask[lane] = active ? 0xFFFFFFFFu : 0u;
          shadow.id[lane] = static_cast<unsigned>(lane);
          shadow.flags[lane] = 0;
          shadowValid[lane] = active ? -1 : 0;
        }
      };
      if (light.type == LightType::Point)
        setup.template operator()<true>();
      else
        setup.template operator()<false>();
      // Shadow rays get a default (incoherent) context: with the COHERENT flag, Debian's Embree
      // 3.13.5 never returns from rtcOccluded16 on AVX-512 machines.
      occluded(shadowValid, scene_.handle(), &shadowContext, &shadow);

      alignas(64) float base[N];
      for (int lane = 0; lane < N; ++lane) {
        float hx = lx[lane] + vx[lane], hy = ly[lane] + vy[lane], hz = lz[lane] + vz[lane];
        float hl2 = hx * hx + hy * hy + hz * hz;
        float hn = (hx * nsx[lane] + hy * nsy[lane] + hz * nsz[lane]) / std::sqrt(std::max(hl2, 1e-24f));
        base[lane] = hl2 > 1e-24f ? std::max(0.0f, hn) : 0.0f;
      }
      alignas(64) float specular[N];
      if (uniformExponent) {  // x^e by squaring, the same multiplications in every lane
        for (int lane = 0; lane < N; ++lane) specular[lane] = 1.0f;
        for (unsigned e = static_cast<unsigned>(exponent0); e; e >>= 1) {
          if (e & 1u)
            for (int lane = 0; lane < N; ++lane) specular[lane] *= base[lane];
          for (int lane = 0; lane < N; ++lane) base[lane] *= base[lane];
        }
      } else {
        for (int lane = 0; lane < N; ++lane) specular[lane] = hitMask[lane] > 0 ? std::pow(base[lane], ex[lane]) : 0.0f;
      }
      for (int lane = 0; lane < N; ++lane) {
        bool lit = shadowValid[lane] != 0 && shadow.tfar[lane] >= 0;  // occluded rays come back with tfar = -inf
        float w = lit ? irradiance[lane] : 0.0f;
        color[0][lane] += (kd[0][lane] + ks[0][lane] * specular[lane]) * (light.intensity.x * w);
        color[1][lane] += (kd[1][lane] + ks[1][lane] * specular[lane]) * (light.intensity.y * w);
        color[2][lane] += (kd[2][lane] + ks[2][lane] * specular[lane]) * (light.intensity.z * w);
      }
    }

    if (wireframe) {
      for (int lane = 0; lane < N; ++lane) {
        if (!edgeLine[lane]) continue;
        color[0][lane] = color[0][lane] * 0.15f + 0.02f;
        color[1][lane] = color[1][lane] * 0.15f + 0.02f;
        color[2][lane] = color[2][lane] * 0.15f + 0.05f;
      }
    }
    for (int lane = 0; lane < N; ++lane) {
      if (!valid[lane]) continue;
      bool hit = hitMask[lane] > 0;
      float* a = acc.rgba[local[lane]];
      a[0] += hit ? color[0][lane] : settings_.background.x;
      a[1] += hit ? color[1][lane] : settings_.background.y;
      a[2] += hit ? color[2][lane] : settings_.background.z;
      a[3] += hitMask[lane];
    }
  }

  const Scene& scene_;
  const RayGenerator& camera_;
  std::span<const ShadingLight> lights_;
  const RenderSettings& settings_;
  Vec3f viewAxis_;
  int columns_ = 1, rows_ = 1;
  float pixelAngle_ = 0;
};

template <int N>
void renderTiles(Frame& frame, const Scene& scene, const RayGenerator& camera, std::span<const ShadingLight> lights,
                 const RenderSettings& settings, const Vec3f& viewAxis, const std::atomic<bool>* cancel) {
  TileRenderer<N> renderer(scene, camera, lights, settings, viewAxis);
  int tilesX = (settings.width + kTileSize - 1) / kTileSize;
  int tilesY = (settings.height + kTileSize - 1) / kTileSize;
  tbb::parallel_for(
      tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1),
      [&](const tbb::blocked_range2d<int>& range) {
        // Denormals off in render threads: Embree recommends it, and it keeps timing flat.
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        for (int ty = range.rows().begin(); ty < range.rows().end(); ++ty) {
          for (int tx = range.cols().begin(); tx < range.cols().end(); ++tx) {
            if (cancel && cancel->load(std::memory_order_relaxed)) return;
            int x0 = tx * kTileSize, y0 = ty * kTileSize;
            renderer.render(x0, y0, std::min(x0 + kTileSize, settings.width), std::min(y0 + kTileSize, settings.height), frame);
          }
        }
      },
      tbb::simple_partitioner());
}

}  // namespace

void renderFrameInto(Frame& frame, const Scene& scene, const Camera& camera, std::span<const Light> lights,
                     const RenderSettings& settings, const std::atomic<bool>* cancel) {
  if (settings.width < 1 || settings.height < 1) throw RenderError("image size must be at least 1x1");
  if (settings.samples < 1) throw RenderError("samples per pixel must be at least 1");
  if (!(camera.fovDegrees > 0 && camera.fovDegrees < 180)) throw RenderError("camera field of view must be in (0, 180) degrees");
  RayGenerator generator(camera, settings.width, settings.height);
  std::vector<ShadingLight> shadingLights;
  for (const Light& light : lights) {
    Vec3f toLight = light.type == LightType::Directional ? -light.direction.normalized() : Vec3f(0);
    shadingLights.push_back({light.type, light.position, toLight, light.intensity});
  }
  frame.width = settings.width;
  frame.height = settings.height;
  frame.channelNames.assign(std::begin(kFrameChannels), std::end(kFrameChannels));
  frame.pixels.resize(static_cast<std::size_t>(settings.width) * settings.height * frame.channelCount());
  Vec3f viewAxis = generator.forward;
  switch (settings.packetWidth) {
    case 4: renderTiles<4>(frame, scene, generator, shadingLights, settings, viewAxis, cancel); break;
    case 8: renderTiles<8>(frame, scene, generator, shadingLights, settings, viewAxis, cancel); break;
    case 16: renderTiles<16>(frame, scene, generator, shadingLights, settings, viewAxis, cancel); break;
    default: throw RenderError("packet width must be 4, 8 or 16");
  }
}

std::uint32_t sampleHash(std::uint32_t x, std::uint32_t y, std::uint32_t sample, std::uint32_t frame) {
  return inlineSampleHash(x, y, sample, frame);
}

Frame renderFrame(const Scene& scene, const Camera& camera, std::span<const Light> lights, const RenderSettings& settings,
                  const std::atomic<bool>* cancel) {
  Frame frame;
  renderFrameInto(frame, scene, camera, lights, settings, cancel);
  return frame;
}

}  // namespace hf::render
