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
    int tileW = x1 - x0;
    for (int i = 0; i < kTileSize * kTileSize; ++i) {
      acc.rgba[i][0] = acc.rgba[i][1] = acc.rgba[i][2] = acc.rgba[i][3] = 0;
      acc.depth[i] = kInfinity;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    const float invW = 1.0f / static_cast<float>(settings_.width);
    const float invH = 1.0f / static_cast<float>(settings_.height);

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
            std::uint32_t h = sampleHash(static_cast<std::uint32_t>(px), static_cast<std::uint32_t>(py), static_cast<std::uint32_t>(sample), settings_.frameSeed);
            float jx = (static_cast<float>(stratumX) + toUnitFloat(h)) / static_cast<float>(columns_);
            float jy = (static_cast<float>(stratumY) + toUnitFloat(mix32(h))) / static_cast<float>(rows_);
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
          intersect(valid, scene_.handle(), &context, &rays);
          shade(valid, rays, local, acc);
        }
      }
    }

    const float invSamples = 1.0f / static_cast<float>(settings_.samples);
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        int i = (y - y0) * kTileSize + (x - x0);
        float* out = &frame.at(x, y, 0);
        out[0] = acc.rgba[i][0] * invSamples;
        out[1] = acc.rgba[i][1] * invSamples;
        out[2] = acc.rgba[i][2] * invSamples;
        out[3] = acc.rgba[i][3] * invSamples;
        out[4] = acc.depth[i];
      }
    }
    (void)tileW;
  }

 private:
  struct SurfacePoint {
    Vec3f position, normal, offsetNormal;
    Color3f diffuse, specular;
    float exponent;
    bool edgeLine = false;  // wireframe view: the hit is on a drawn edge
  };

  // Whether a hit lies within about one pixel of an edge of its triangle: the distance to the edge
  // opposite vertex i is b_i times that vertex's height, measured in world units.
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

  void shade(const int* valid, const RTCRayHitNt<N>& rays, const int* local, TileAccumulator& acc) const {
    SurfacePoint points[N];
    bool hit[N];
    float color[N][3];
    for (int lane = 0; lane < N; ++lane) {
      hit[lane] = valid[lane] && rays.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID;
      if (!valid[lane]) continue;
      float* c = color[lane];
      if (!hit[lane]) {
        c[0] = settings_.background.x;
        c[1] = settings_.background.y;
        c[2] = settings_.background.z;
        continue;
      }
      Vec3f dir(rays.ray.dir_x[lane], rays.ray.dir_y[lane], rays.ray.dir_z[lane]);
      float t = rays.ray.tfar[lane];
      SurfacePoint& p = points[lane];
      p.position = camera_.eye + dir * t;
      const Scene::HitTarget target = scene_.hitTarget(rays.hit.instID[0][lane], rays.hit.geomID[lane]);
      const InstanceRecord& instance = *target.instance;
      const GeometryRecord& geometry = *target.geometry;
      Vec3f ng = transformDirection(instance.normalToWorld, Vec3f(rays.hit.Ng_x[lane], rays.hit.Ng_y[lane], rays.hit.Ng_z[lane]));
      ng.normalize();
      if ((ng ^ dir) > 0) ng = -ng;  // two-sided: face the viewer
      Vec3f n = ng;
      if (!geometry.normals.empty()) {
        const std::uint32_t* tri = &geometry.indices[3 * rays.hit.primID[lane]];
        float u = rays.hit.u[lane], v = rays.hit.v[lane];
        Vec3f interpolated = geometry.normals[tri[0]] * (1 - u - v) + geometry.normals[tri[1]] * u + geometry.normals[tri[2]] * v;
        interpolated = transformDirection(instance.normalToWorld, interpolated);
        float len = interpolated.length();
        if (len > 1e-12f) {
          interpolated /= len;
          if ((interpolated ^ ng) < 0) interpolated = -interpolated;
          n = interpolated;
        }
      }
      p.normal = n;
      p.offsetNormal = ng;
      p.edgeLine = settings_.view == View::Wireframe && nearEdge(instance, geometry, rays.hit.primID[lane], rays.hit.u[lane], rays.hit.v[lane], t);
      const model::Material& m = geometry.material;
      Color3f base = instance.colorOverride ? *instance.colorOverride : m.baseColor;
      p.diffuse = base * ((1.0f - m.metallic) / kPi);
      Color3f f0 = Color3f(0.04f) * (1.0f - m.metallic) + base * m.metallic;
      float r = std::max(m.roughness, 0.03f);
      p.exponent = std::clamp(2.0f / (r * r * r * r) - 2.0f, 1.0f, 10000.0f);
      p.specular = f0 * ((p.exponent + 8.0f) / (8.0f * kPi));
      Color3f ambient = settings_.ambient * (base * (1.0f - m.metallic) + f0);
      c[0] = ambient.x;
      c[1] = ambient.y;
      c[2] = ambient.z;
      float depth = t * (dir ^ viewAxis_);
      int i = local[lane];
      acc.depth[i] = std::min(acc.depth[i], depth);
    }

    for (const ShadingLight& light : lights_) {
      alignas(64) int shadowValid[N];
      alignas(64) RTCRayNt<N> shadow;
      Vec3f toLight[N];
      Color3f irradiance[N];
      for (int lane = 0; lane < N; ++lane) {
        shadowValid[lane] = 0;
        // Embree's packet kernels read inactive lanes too: keep them harmless, never garbage.
        shadow.org_x[lane] = shadow.org_y[lane] = shadow.org_z[lane] = 0.0f;
        shadow.dir_x[lane] = shadow.dir_y[lane] = 0.0f;
        shadow.dir_z[lane] = 1.0f;
        shadow.tnear[lane] = 0.0f;
        shadow.tfar[lane] = -kInfinity;
        shadow.time[lane] = 0.0f;
        shadow.mask[lane] = 0;
        shadow.id[lane] = static_cast<unsigned>(lane);
        shadow.flags[lane] = 0;
        if (!hit[lane]) continue;
        const SurfacePoint& p = points[lane];
        float distance = kInfinity;
        Vec3f l = light.toLight;
        Color3f e = light.intensity;
        if (light.type == LightType::Point) {
          l = light.position - p.position;
          float d2 = l ^ l;
          distance = std::sqrt(d2);
          l /= distance;
          e = e * (1.0f / d2);
        }
        float cosine = l ^ p.normal;
        if (cosine <= 0 || (l ^ p.offsetNormal) <= 0) continue;
        toLight[lane] = l;
        irradiance[lane] = e * cosine;
        // Offset the origin off the surface, scaled to the point's magnitude to stay above float noise.
        float scale = 1e-4f * (1.0f + std::max({std::fabs(p.position.x), std::fabs(p.position.y), std::fabs(p.position.z)}));
        Vec3f origin = p.position + p.offsetNormal * scale;
        shadow.org_x[lane] = origin.x;
        shadow.org_y[lane] = origin.y;
        shadow.org_z[lane] = origin.z;
        shadow.dir_x[lane] = l.x;
        shadow.dir_y[lane] = l.y;
        shadow.dir_z[lane] = l.z;
        shadow.tfar[lane] = distance == kInfinity ? kInfinity : distance * (1.0f - 1e-4f);
        shadow.mask[lane] = 0xFFFFFFFFu;
        shadowValid[lane] = -1;
      }
      // Shadow rays get a default (incoherent) context: with the COHERENT flag, Debian's Embree
      // 3.13.5 never returns from rtcOccluded16 on AVX-512 machines (seen here).
      RTCIntersectContext shadowContext;
      rtcInitIntersectContext(&shadowContext);
      occluded(shadowValid, scene_.handle(), &shadowContext, &shadow);
      for (int lane = 0; lane < N; ++lane) {
        if (!shadowValid[lane] || shadow.tfar[lane] < 0) continue;  // occluded rays come back with tfar = -inf
        const SurfacePoint& p = points[lane];
        Vec3f view(-rays.ray.dir_x[lane], -rays.ray.dir_y[lane], -rays.ray.dir_z[lane]);
        Vec3f h = (toLight[lane] + view.normalized());
        float hl = h.length();
        float specular = 0;
        if (hl > 1e-12f) specular = std::pow(std::max(0.0f, (h / hl) ^ p.normal), p.exponent);
        Color3f brdf = p.diffuse + p.specular * specular;
        color[lane][0] += brdf.x * irradiance[lane].x;
        color[lane][1] += brdf.y * irradiance[lane].y;
        color[lane][2] += brdf.z * irradiance[lane].z;
      }
    }

    if (settings_.view == View::Wireframe) {
      for (int lane = 0; lane < N; ++lane) {
        if (!hit[lane] || !points[lane].edgeLine) continue;
        color[lane][0] = color[lane][0] * 0.15f + 0.02f;
        color[lane][1] = color[lane][1] * 0.15f + 0.02f;
        color[lane][2] = color[lane][2] * 0.15f + 0.05f;
      }
    }
    for (int lane = 0; lane < N; ++lane) {
      if (!valid[lane]) continue;
      float* a = acc.rgba[local[lane]];
      a[0] += color[lane][0];
      a[1] += color[lane][1];
      a[2] += color[lane][2];
      a[3] += hit[lane] ? 1.0f : 0.0f;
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

std::uint32_t sampleHash(std::uint32_t x, std::uint32_t y, std::uint32_t sample, std::uint32_t frame) {
  return mix32(x ^ mix32(y ^ mix32(sample ^ mix32(frame + 0x9e3779b9U))));
}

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

Frame renderFrame(const Scene& scene, const Camera& camera, std::span<const Light> lights, const RenderSettings& settings,
                  const std::atomic<bool>* cancel) {
  Frame frame;
  renderFrameInto(frame, scene, camera, lights, settings, cancel);
  return frame;
}

}  // namespace hf::render
