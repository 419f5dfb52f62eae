// The integrator. Shading runs as branch-free loops over the lanes of a packet so that GCC
// vectorises them (this file is built with -fno-math-errno -fno-trapping-math, which change no
// computed value); see docs/benchmarks.md for the measurements behind each choice.
#include "render/renderer.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <xmmintrin.h>
#include <pmmintrin.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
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
    if (std::optional<std::string> problem = cameraProblem(camera)) throw RenderError(*problem);
    eye = camera.eye;
    forward = (camera.lookAt - camera.eye).normalized();
    right = (forward % camera.up).normalized();
    Vec3f trueUp = right % forward;
    float halfHeight = std::tan(radians(camera.fovDegrees) * 0.5f);
    float halfWidth = halfHeight * static_cast<float>(width) / static_cast<float>(height);
    right *= halfWidth;
    up = trueUp * halfHeight;
  }
  // (sx, sy) in pixels from the top-left corner, normalised by image size to [0, 1].
  Vec3f direction(float u, float v) const { return forward + right * (2.0f * u - 1.0f) + up * (1.0f - 2.0f * v); }
};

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

// Per-pixel accumulation for one tile.
struct TileAccumulator {
  float rgba[kTileSize * kTileSize][4];
  float depth[kTileSize * kTileSize];      // nearest sample; the N, P and id AOVs are that sample's
  float normal[kTileSize * kTileSize][3];
  float position[kTileSize * kTileSize][3];
  float albedo[kTileSize * kTileSize][3];
  float id[kTileSize * kTileSize];
};

// What the shading loops need of one (instance, geometry) pair, computed once per change of
// object within a tile instead of per hit.
struct MaterialTerms {
  Color3f base{0.0f};
  float metallic = 0, roughness = 0.5f, alpha = 0.25f;  // alpha: GGX width, roughness^2
  float wrap = 0;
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

  void update(const Scene& scene, unsigned inst, unsigned geom) {
    instID = inst;
    geomID = geom;
    const Scene::HitTarget target = scene.hitTarget(inst, geom);
    instance = target.instance;
    geometry = target.geometry;
    identityNormals = instance->normalToWorld == Mat44f();
    const model::Material& m = geometry->material;
    terms.base = instance->colorOverride ? *instance->colorOverride : m.baseColor;
    terms.metallic = std::clamp(m.metallic, 0.0f, 1.0f);
    // Below about 0.05 a GGX highlight of a point light is narrower than a pixel: it would only
    // sparkle. Film shaders clamp the same way.
    float r = std::clamp(m.roughness, 0.05f, 1.0f);
    terms.roughness = r;
    terms.alpha = r * r;
    terms.wrap = m.shading == model::ShadingModel::Skin ? std::clamp(m.wrap, 0.0f, 1.0f) : 0.0f;
    terms.subsurface = m.subsurfaceColor;
    terms.textured = !geometry->uvs.empty() && (geometry->baseColorTexture || geometry->normalTexture);
  }
};

// The renderer's hash, inlined (bit-identical to hf::render::sampleHash).
inline std::uint32_t inlineSampleHash(std::uint32_t x, std::uint32_t y, std::uint32_t sample, std::uint32_t frame) {
  return mix32(x ^ mix32(y ^ mix32(sample ^ mix32(frame + 0x9e3779b9U))));
}

// The n-th independent uniform number of a sample's stream.
inline float streamFloat(std::uint32_t hash, std::uint32_t n) { return toUnitFloat(mix32(hash ^ (n * 0x9e3779b9U + 0x632be5abU))); }

// 2^x for x in [-126, 0], to about 1e-4 relative: exact exponent bits times a cubic of the
// fraction. Written so that GCC vectorises it (std::exp2 is a scalar libm call).
inline float fastExp2(float x) {
  x = std::max(x, -126.0f);
  int whole = static_cast<int>(x);
  whole -= x < static_cast<float>(whole) ? 1 : 0;  // floor
  const float f = x - static_cast<float>(whole);
  const float p = 1.0f + f * (0.6951786f + f * (0.2261401f + f * 0.0786813f));
  return p * std::bit_cast<float>(static_cast<std::uint32_t>(whole + 127) << 23);
}

// The split-sum environment BRDF of a GGX lobe, fitted analytically (Karis, "Physically Based
// Shading on Mobile", 2014): the fraction of environment light a glossy surface reflects.
inline void environmentBrdf(float roughness, float nv, float* scale, float* bias) {
  const float r0 = roughness * -1.0f + 1.0f, r1 = roughness * -0.0275f + 0.0425f;
  const float r2 = roughness * -0.572f + 1.04f, r3 = roughness * 0.022f - 0.04f;
  float a004 = std::min(r0 * r0, fastExp2(-9.28f * nv)) * r0 + r1;
  *scale = a004 * -1.04f + r2;
  *bias = a004 * 1.04f + r3;
}

// One lane of a shadow or occlusion packet: from surface point p, pushed off along its normal n
// (scaled to the point's magnitude, so that float precision is no issue far from the origin),
// along unit direction d over [tnear, tfar]. An inactive lane gets harmless values (Embree's
// packet kernels read them too) and comes back with tfar = -inf, like an occluded one.
template <int N>
inline void setOcclusionRay(RTCRayNt<N>& ray, int* valid, int lane, bool active, float px, float py, float pz, float nx, float ny, float nz,
                            float dx, float dy, float dz, float tnear, float tfar) {
  const float scale = 1e-4f * (1.0f + std::max(std::max(std::fabs(px), std::fabs(py)), std::fabs(pz)));
  ray.org_x[lane] = active ? px + nx * scale : 0.0f;
  ray.org_y[lane] = active ? py + ny * scale : 0.0f;
  ray.org_z[lane] = active ? pz + nz * scale : 0.0f;
  ray.dir_x[lane] = active ? dx : 0.0f;
  ray.dir_y[lane] = active ? dy : 0.0f;
  ray.dir_z[lane] = active ? dz : 1.0f;
  ray.tnear[lane] = active ? tnear : 0.0f;
  ray.tfar[lane] = active ? tfar : -kInfinity;
  ray.time[lane] = 0.0f;
  ray.mask[lane] = active ? 0xFFFFFFFFu : 0u;
  ray.id[lane] = static_cast<unsigned>(lane);
  ray.flags[lane] = 0;
  valid[lane] = active ? -1 : 0;
}

// The scatter distance of the skin's wrap lighting: shadow rays from a point facing away from the
// light skip this much of their start, so that the wrapped light is not shadowed by the very
// surface it wraps around (a thin-object approximation of light travelling under the skin).
constexpr float kScatterDistance = 0.003f;

template <int N>
class TileRenderer {
 public:
  TileRenderer(const Scene& scene, const RayGenerator& camera, std::span<const ShadingLight> lights, const Lighting& lighting,
               const RenderSettings& settings, const Vec3f& viewAxis)
      : scene_(scene), camera_(camera), lights_(lights), lighting_(lighting), settings_(settings), viewAxis_(viewAxis) {
    columns_ = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(settings.samples))));
    // The angle one pixel subtends (vertically), so that t * pixelAngle_ is a pixel's size at t.
    pixelAngle_ = 2.0f * camera.up.length() / static_cast<float>(settings.height);
    rows_ = (settings.samples + columns_ - 1) / columns_;
    occlusionRays_ = lighting.occlusionRadius > 0 ? std::clamp(lighting.occlusionSamples, 1, 64) : 1;
    const int aoStrata = settings.samples * occlusionRays_;
    aoColumns_ = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(aoStrata))));
    aoRows_ = (aoStrata + aoColumns_ - 1) / aoColumns_;
    const float rotation = radians(lighting.environmentRotationDegrees);
    envCos_ = std::cos(rotation), envSin_ = std::sin(rotation);
    if (lighting.environment) irradiance_ = diffuseConvolution(*lighting.environment);
    // Only stratified light and occlusion samples rotate their strata per pixel.
    needsPixelKey_ = lighting.occlusionRadius > 0;
    for (const ShadingLight& light : lights) needsPixelKey_ = needsPixelKey_ || light.type == LightType::Area;
  }

  void render(int x0, int y0, int x1, int y1, Frame& frame) const {
    constexpr int kBlockW = 4;
    constexpr int kBlockH = N / 4;
    // Only what this frame's channels read is cleared: the whole accumulator is 15 KB per tile.
    TileAccumulator acc;
    const unsigned aovs = settings_.aovs;
    for (int i = 0; i < kTileSize * kTileSize; ++i) {
      acc.rgba[i][0] = acc.rgba[i][1] = acc.rgba[i][2] = acc.rgba[i][3] = 0;
      acc.depth[i] = kInfinity;  // also decides which sample the N, P and id AOVs keep
    }
    if (aovs & kAovNormal) std::memset(acc.normal, 0, sizeof acc.normal);
    if (aovs & kAovPosition) std::memset(acc.position, 0, sizeof acc.position);
    if (aovs & kAovAlbedo) std::memset(acc.albedo, 0, sizeof acc.albedo);
    if (aovs & kAovId) std::memset(acc.id, 0, sizeof acc.id);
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

    // The ray set-up reads only these locals: stores into the packet could alias members, which
    // would keep GCC from vectorising the lane loop.
    const RayGenerator camera = camera_;
    const std::uint32_t frameSeed = settings_.frameSeed;
    const bool needsPixelKey = needsPixelKey_;
    for (int sample = 0; sample < settings_.samples; ++sample) {
      const int stratumX = sample % columns_, stratumY = sample / columns_;
      for (int by = y0; by < y1; by += kBlockH) {
        for (int bx = x0; bx < x1; bx += kBlockW) {
          alignas(64) int valid[N];
          alignas(64) RTCRayHitNt<N> rays;
          Lanes lanes;
          for (int lane = 0; lane < N; ++lane) {
            int px = bx + lane % kBlockW, py = by + lane / kBlockW;
            bool inside = px < x1 && py < y1;
            valid[lane] = inside ? -1 : 0;
            lanes.local[lane] = (py - y0) * kTileSize + (px - x0);
            std::uint32_t h = inlineSampleHash(static_cast<std::uint32_t>(px), static_cast<std::uint32_t>(py), static_cast<std::uint32_t>(sample), frameSeed);
            lanes.hash[lane] = h;
            float jx = (static_cast<float>(stratumX) + toUnitFloat(h)) * invColumns;
            float jy = (static_cast<float>(stratumY) + toUnitFloat(mix32(h))) * invRows;
            Vec3f d = camera.direction((static_cast<float>(px) + jx) * invW, (static_cast<float>(py) + jy) * invH);
            rays.ray.org_x[lane] = camera.eye.x;
            rays.ray.org_y[lane] = camera.eye.y;
            rays.ray.org_z[lane] = camera.eye.z;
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
          for (int lane = 0; lane < N; ++lane) {
            const int px = bx + lane % kBlockW, py = by + lane / kBlockW;
            lanes.pixelKey[lane] = needsPixelKey ? inlineSampleHash(static_cast<std::uint32_t>(px), static_cast<std::uint32_t>(py), 0xffffffffU, frameSeed) : 0u;
          }
          rtcIntersectNt(valid, scene_.handle(), &context, rays);
          shade(valid, rays, sample, lanes, acc, cache, shadowContext);
        }
      }
    }
    writeTile(acc, x0, y0, x1, y1, frame);
  }

 private:
  // Per-lane data of a packet that is not part of Embree's ray layout.
  struct Lanes {
    int local[N];                // pixel index within the tile
    std::uint32_t hash[N];       // this sample's random stream
    std::uint32_t pixelKey[N];   // the pixel's (same for all its samples): rotates its strata
  };

  void writeTile(const TileAccumulator& acc, int x0, int y0, int x1, int y1, Frame& frame) const {
    const float invSamples = 1.0f / static_cast<float>(settings_.samples);
    const std::size_t channels = frame.channelCount();
    const unsigned aovs = settings_.aovs;
    for (int y = y0; y < y1; ++y) {
      float* out = &frame.at(x0, y, 0);
      for (int x = x0; x < x1; ++x, out += channels) {
        int i = (y - y0) * kTileSize + (x - x0);
        float* o = out;
        for (int c = 0; c < 4; ++c) *o++ = acc.rgba[i][c] * invSamples;
        if (aovs & kAovDepth) *o++ = acc.depth[i];
        if (aovs & kAovNormal)
          for (int c = 0; c < 3; ++c) *o++ = acc.normal[i][c];
        if (aovs & kAovPosition)
          for (int c = 0; c < 3; ++c) *o++ = acc.position[i][c];
        if (aovs & kAovAlbedo)
          for (int c = 0; c < 3; ++c) *o++ = acc.albedo[i][c] * invSamples;
        if (aovs & kAovId) *o++ = acc.id[i];
      }
    }
  }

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

  // The textures at a hit: the base colour (times the factor, in place) and the normal map's
  // perturbation of the shading normal `ns` (world space, unnormalised, in place).
  void applyTextures(const ShadeCache& cache, unsigned primitive, float u, float v, float t, Color3f* base, Vec3f* ns) const {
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
    // Texels per metre from the ratio of uv area to world area; a pixel covers t * pixelAngle_ metres.
    auto lodOf = [&](const Texture& texture) {
      if (!(worldArea > 0)) return 0.0f;
      float texelsPerMetre = std::sqrt(std::fabs(uvCross) * static_cast<float>(texture.width()) * static_cast<float>(texture.height()) / worldArea);
      return Texture::lodForFootprint(t * pixelAngle_ * texelsPerMetre);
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

  static void rtcIntersectNt(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayHitNt<N>& rays) {
    intersect(valid, scene, context, &rays);
  }

  // The environment's radiance arriving from world direction d (unit), or (from `map` =
  // irradiance_) the cosine-weighted mean of it around d.
  Color3f environmentRadiance(const Vec3f& d, float lod, const Texture* map = nullptr) const {
    if (!lighting_.environment) return lighting_.ambient;
    if (!map) map = lighting_.environment.get();
    // Turn the direction into the map's frame (the map is rotated by +angle about +Y).
    Vec3f local(d.x * envCos_ - d.z * envSin_, d.y, d.x * envSin_ + d.z * envCos_);
    Vec2f uv = latLongCoordinates(local);
    Rgba texel = map->sample(uv.x, uv.y, lod, Texture::Wrap::Repeat, Texture::Wrap::Clamp);
    return Color3f(texel.r, texel.g, texel.b) * lighting_.environmentIntensity;
  }

  // One stratified 2D point per (pixel, sample, salt): the pixel's samples fall in distinct cells
  // of a `columns` x `rows` grid, the assignment rotated per pixel so neighbours differ.
  static void stratified(std::uint32_t pixelKey, std::uint32_t hash, int index, int columns, int rows, std::uint32_t salt, float* a, float* b) {
    const int cells = columns * rows;
    const int cell = static_cast<int>((static_cast<std::uint32_t>(index) + mix32(pixelKey ^ salt)) % static_cast<std::uint32_t>(cells));
    *a = (static_cast<float>(cell % columns) + streamFloat(hash, 2 * salt)) / static_cast<float>(columns);
    *b = (static_cast<float>(cell / columns) + streamFloat(hash, 2 * salt + 1)) / static_cast<float>(rows);
  }

  // Shading in structure-of-arrays form: one scalar gather pass (hit records, vertex normals,
  // textures, material terms), then loops over the lanes, mostly branch-free so that GCC
  // vectorises them, one packet of shadow rays per light and of occlusion rays per AO sample.
  void shade(const int* valid, const RTCRayHitNt<N>& rays, int sample, const Lanes& lanes, TileAccumulator& acc, ShadeCache& cache,
             RTCIntersectContext& shadowContext) const {
    alignas(64) float hitMask[N];                      // 1 where the ray hit, else 0
    alignas(64) float ngx[N], ngy[N], ngz[N];          // geometric normal (world, unnormalised)
    alignas(64) float nsx[N], nsy[N], nsz[N];          // shading normal (world, unnormalised)
    alignas(64) float base[3][N], kd[3][N], f0[3][N], sss[3][N], alpha[N], wrap[N], rough[N], metal[N];
    alignas(64) float px[N], py[N], pz[N], vx[N], vy[N], vz[N];
    alignas(64) float color[3][N];
    alignas(64) float objectId[N];
    bool edgeLine[N];  // wireframe view: the hit is on a drawn edge
    const bool wireframe = settings_.view == View::Wireframe;
    bool anyHit = false;
    for (int lane = 0; lane < N; ++lane) {
      bool hit = valid[lane] && rays.hit.geomID[lane] != RTC_INVALID_GEOMETRY_ID;
      hitMask[lane] = hit ? 1.0f : 0.0f;
      edgeLine[lane] = false;
      if (!hit) {
        ngx[lane] = ngy[lane] = nsx[lane] = nsy[lane] = 0.0f;
        ngz[lane] = nsz[lane] = 1.0f;
        for (int c = 0; c < 3; ++c) base[c][lane] = sss[c][lane] = 0.0f;
        alpha[lane] = 1.0f, wrap[lane] = 0.0f, rough[lane] = 1.0f, objectId[lane] = 0.0f, metal[lane] = 0.0f;
        continue;
      }
      anyHit = true;
      unsigned inst = rays.hit.instID[0][lane], geom = rays.hit.geomID[lane];
      if (inst != cache.instID || geom != cache.geomID) cache.update(scene_, inst, geom);
      Vec3f ng(rays.hit.Ng_x[lane], rays.hit.Ng_y[lane], rays.hit.Ng_z[lane]);
      if (!cache.identityNormals) ng = transformDirection(cache.instance->normalToWorld, ng);
      Vec3f ns = ng;
      const GeometryRecord& geometry = *cache.geometry;
      const unsigned primitive = rays.hit.primID[lane];
      const float u = rays.hit.u[lane], v = rays.hit.v[lane];
      if (!geometry.normals.empty()) {
        const std::uint32_t* tri = &geometry.indices[3 * primitive];
        ns = geometry.normals[tri[0]] * (1 - u - v) + geometry.normals[tri[1]] * u + geometry.normals[tri[2]] * v;
        if (!cache.identityNormals) ns = transformDirection(cache.instance->normalToWorld, ns);
      }
      const MaterialTerms& m = cache.terms;
      Color3f baseColor = m.base;
      if (m.textured) applyTextures(cache, primitive, u, v, rays.ray.tfar[lane], &baseColor, &ns);
      ngx[lane] = ng.x, ngy[lane] = ng.y, ngz[lane] = ng.z;
      nsx[lane] = ns.x, nsy[lane] = ns.y, nsz[lane] = ns.z;
      if (wireframe) edgeLine[lane] = nearEdge(*cache.instance, geometry, primitive, u, v, rays.ray.tfar[lane]);
      base[0][lane] = baseColor.x, base[1][lane] = baseColor.y, base[2][lane] = baseColor.z;
      sss[0][lane] = m.subsurface.x, sss[1][lane] = m.subsurface.y, sss[2][lane] = m.subsurface.z;
      alpha[lane] = m.alpha;
      rough[lane] = m.roughness;
      wrap[lane] = m.wrap;
      objectId[lane] = static_cast<float>(cache.instance->objectId);
      metal[lane] = m.metallic;
    }
    if (!anyHit) {
      for (int lane = 0; lane < N; ++lane) {
        if (!valid[lane]) continue;
        float* a = acc.rgba[lanes.local[lane]];
        a[0] += settings_.background.x;
        a[1] += settings_.background.y;
        a[2] += settings_.background.z;
      }
      return;
    }
    // Diffuse albedo / pi and F0 (a missed lane's base colour is 0, so are they).
    for (int c = 0; c < 3; ++c)
      for (int lane = 0; lane < N; ++lane) {
        kd[c][lane] = base[c][lane] * (1.0f - metal[lane]) * (1.0f / kPi);
        f0[c][lane] = (0.04f * (1.0f - metal[lane]) + base[c][lane] * metal[lane]) * hitMask[lane];
      }

    // Surface points, normals facing the viewer, depth: no branches, no divisions.
    alignas(64) float depth[N], nv[N];
    for (int lane = 0; lane < N; ++lane) {
      float dx = rays.ray.dir_x[lane], dy = rays.ray.dir_y[lane], dz = rays.ray.dir_z[lane];
      const float tfar = rays.ray.tfar[lane];  // loaded unconditionally: a conditional load would stop vectorising
      float t = hitMask[lane] > 0 ? tfar : 0.0f;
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
      nv[lane] = std::max(sx * vx[lane] + sy * vy[lane] + sz * vz[lane], 1e-4f);
    }
    // Apart from the loop above: GCC turns these stores into a memset, which stops it vectorising.
    for (int c = 0; c < 3; ++c)
      for (int lane = 0; lane < N; ++lane) color[c][lane] = 0.0f;
    recordAovs(hitMask, depth, px, py, pz, nsx, nsy, nsz, base, objectId, lanes, acc);

    for (const ShadingLight& light : lights_) {
      alignas(64) int shadowValid[N];
      alignas(64) RTCRayNt<N> shadow;
      alignas(64) float lx[N], ly[N], lz[N], irradiance[N];
      // One loop per light type, so that each vectorises.
      auto setup = [&]<LightType kType>() {
        for (int lane = 0; lane < N; ++lane) {
          float x = light.toLight.x, y = light.toLight.y, z = light.toLight.z, e = 1.0f, tfar = kInfinity;
          if constexpr (kType != LightType::Sun) {
            Vec3f target = light.position;
            if constexpr (kType == LightType::Area) {
              float a, b;
              stratified(lanes.pixelKey[lane], lanes.hash[lane], sample, columns_, rows_, light.salt, &a, &b);
              target = light.position + light.edgeU * a + light.edgeV * b;
            }
            x = target.x - px[lane], y = target.y - py[lane], z = target.z - pz[lane];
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
          float cosine = x * nsx[lane] + y * nsy[lane] + z * nsz[lane];
          float cosGeometric = x * ngx[lane] + y * ngy[lane] + z * ngz[lane];
          const float w = wrap[lane];
          // Lit if the light is in front of the surface, or within the wrap of a skin surface.
          bool active = hitMask[lane] > 0 && e > 0 && cosine + w > 0 && (cosGeometric > 0 || w > 0);
          lx[lane] = x, ly[lane] = y, lz[lane] = z;
          irradiance[lane] = active ? e : 0.0f;
          const float tnear = cosGeometric <= 0 ? std::min(kScatterDistance, tfar * 0.5f) : 0.0f;
          setOcclusionRay(shadow, shadowValid, lane, active, px[lane], py[lane], pz[lane], ngx[lane], ngy[lane], ngz[lane], x, y, z, tnear, tfar);
        }
      };
      switch (light.type) {
        case LightType::Point: setup.template operator()<LightType::Point>(); break;
        case LightType::Sun: setup.template operator()<LightType::Sun>(); break;
        case LightType::Spot: setup.template operator()<LightType::Spot>(); break;
        case LightType::Area: setup.template operator()<LightType::Area>(); break;
      }
      // Shadow rays get a default (incoherent) context: with the COHERENT flag, Debian's Embree
      // 3.13.5 never returns from rtcOccluded16 on AVX-512 machines.
      occluded(shadowValid, scene_.handle(), &shadowContext, &shadow);

      // Lambert diffuse (wrapped for skin) plus GGX specular with Smith-Schlick visibility and
      // Schlick's Fresnel.
      alignas(64) float diffuse[N], wrapped[N], specular[3][N];
      for (int lane = 0; lane < N; ++lane) {
        float nl = lx[lane] * nsx[lane] + ly[lane] * nsy[lane] + lz[lane] * nsz[lane];
        float nlPositive = std::max(nl, 0.0f);
        diffuse[lane] = nlPositive;
        const float w = wrap[lane];
        wrapped[lane] = std::max(0.0f, (nl + w) / (1.0f + w)) - nlPositive;  // extra light of the wrap (0 without)
        float hx = lx[lane] + vx[lane], hy = ly[lane] + vy[lane], hz = lz[lane] + vz[lane];
        float hl2 = std::max(hx * hx + hy * hy + hz * hz, 1e-24f);
        float invH = 1.0f / std::sqrt(hl2);
        float nh = std::max(0.0f, (hx * nsx[lane] + hy * nsy[lane] + hz * nsz[lane]) * invH);
        float vh = std::max(0.0f, (hx * vx[lane] + hy * vy[lane] + hz * vz[lane]) * invH);
        float a2 = alpha[lane] * alpha[lane];
        float denom = nh * nh * (a2 - 1.0f) + 1.0f;
        float d = a2 / (kPi * denom * denom);
        float nvl = nv[lane];
        // Smith's masking-shadowing in Schlick's form with k = alpha / 2 (Karis 2013), over the
        // 4 (n.l) (n.v) of the microfacet denominator: one division, no square roots.
        float k = alpha[lane] * 0.5f;
        float visibility = 0.25f / ((nlPositive * (1.0f - k) + k) * (nvl * (1.0f - k) + k));
        float fresnelWeight = 1.0f - vh;
        float fw2 = fresnelWeight * fresnelWeight;
        fresnelWeight = fw2 * fw2 * fresnelWeight;
        float lobe = d * visibility * nlPositive;
        for (int c = 0; c < 3; ++c) specular[c][lane] = (f0[c][lane] + (1.0f - f0[c][lane]) * fresnelWeight) * lobe;
      }
      for (int lane = 0; lane < N; ++lane) {
        bool lit = shadowValid[lane] != 0 && shadow.tfar[lane] >= 0;  // occluded rays come back with tfar = -inf
        float e = lit ? irradiance[lane] : 0.0f;
        const float intensity[3] = {light.intensity.x, light.intensity.y, light.intensity.z};
        for (int c = 0; c < 3; ++c) {
          float shapeDiffuse = diffuse[lane] + sss[c][lane] * wrapped[lane];
          color[c][lane] += (kd[c][lane] * shapeDiffuse + specular[c][lane]) * (intensity[c] * e);
        }
      }
    }

    shadeEnvironment(hitMask, px, py, pz, ngx, ngy, ngz, nsx, nsy, nsz, vx, vy, vz, nv, kd, f0, rough, sample, lanes, shadowContext, color);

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
      float* a = acc.rgba[lanes.local[lane]];
      a[0] += hit ? color[0][lane] : settings_.background.x;
      a[1] += hit ? color[1][lane] : settings_.background.y;
      a[2] += hit ? color[2][lane] : settings_.background.z;
      a[3] += hitMask[lane];
    }
  }

  // Depth, and the nearest sample's normal, position and id; the albedo summed like the colour.
  void recordAovs(const float* hitMask, const float* depth, const float* px, const float* py, const float* pz, const float* nsx,
                  const float* nsy, const float* nsz, const float (*base)[N], const float* objectId, const Lanes& lanes,
                  TileAccumulator& acc) const {
    const unsigned aovs = settings_.aovs;
    if (!(aovs & (kAovNormal | kAovPosition | kAovId | kAovAlbedo))) {  // depth alone: the common preview case
      for (int lane = 0; lane < N; ++lane) {
        const int i = lanes.local[lane];
        const float d = hitMask[lane] > 0 ? depth[lane] : kInfinity;
        acc.depth[i] = std::min(acc.depth[i], d);
      }
      return;
    }
    for (int lane = 0; lane < N; ++lane) {
      if (!(hitMask[lane] > 0)) continue;
      const int i = lanes.local[lane];
      if (aovs & kAovAlbedo)
        for (int c = 0; c < 3; ++c) acc.albedo[i][c] += base[c][lane];
      if (!(depth[lane] < acc.depth[i])) continue;  // the first of equal depths stays: sample order is fixed
      acc.depth[i] = depth[lane];
      acc.normal[i][0] = nsx[lane], acc.normal[i][1] = nsy[lane], acc.normal[i][2] = nsz[lane];
      acc.position[i][0] = px[lane], acc.position[i][1] = py[lane], acc.position[i][2] = pz[lane];
      acc.id[i] = objectId[lane];
    }
  }

  // Environment light: diffuse through cosine-distributed occlusion rays, glossy through the
  // reflection direction scaled by the analytic environment BRDF and the unoccluded fraction.
  void shadeEnvironment(const float* hitMask, const float* px, const float* py, const float* pz, const float* ngx, const float* ngy,
                        const float* ngz, const float* nsx, const float* nsy, const float* nsz, const float* vx, const float* vy,
                        const float* vz, const float* nv, const float (*kd)[N], const float (*f0)[N], const float* rough, int sample,
                        const Lanes& lanes, RTCIntersectContext& shadowContext, float (*color)[N]) const {
    const bool constant = !lighting_.environment;
    // A black constant environment adds nothing, and its occlusion rays would scale nothing.
    if (constant && lighting_.ambient == Color3f(0.0f)) return;
    const float radius = lighting_.occlusionRadius;
    alignas(64) float visible[N];
    for (int lane = 0; lane < N; ++lane) visible[lane] = 0.0f;
    // Without occlusion rays the environment reaches every point whole.
    const int rays = radius > 0 ? occlusionRays_ : 0;
    if (rays == 0)
      for (int lane = 0; lane < N; ++lane) visible[lane] = static_cast<float>(occlusionRays_);
    for (int k = 0; k < rays; ++k) {
      alignas(64) int rayValid[N];
      alignas(64) RTCRayNt<N> ray;
      for (int lane = 0; lane < N; ++lane) {
        // A cosine-distributed direction about the shading normal (Malley's method), in the
        // branchless orthonormal basis of Duff et al. 2017.
        float a, b;
        stratified(lanes.pixelKey[lane], lanes.hash[lane], sample * occlusionRays_ + k, aoColumns_, aoRows_, 0x0cc1u, &a, &b);
        float r = std::sqrt(a), phi = 2.0f * kPi * b;
        float lx = r * std::cos(phi), ly = r * std::sin(phi), lz = std::sqrt(std::max(0.0f, 1.0f - a));
        float nx = nsx[lane], ny = nsy[lane], nz = nsz[lane];
        float sign = std::copysign(1.0f, nz);
        float aa = -1.0f / (sign + nz), bb = nx * ny * aa;
        float tx = 1.0f + sign * nx * nx * aa, ty = sign * bb, tz = -sign * nx;
        float bx = bb, by = sign + ny * ny * aa, bz = -ny;
        float dx = tx * lx + bx * ly + nx * lz, dy = ty * lx + by * ly + ny * lz, dz = tz * lx + bz * ly + nz * lz;
        bool above = dx * ngx[lane] + dy * ngy[lane] + dz * ngz[lane] > 0;  // not into the surface
        bool active = hitMask[lane] > 0 && above;
        setOcclusionRay(ray, rayValid, lane, active, px[lane], py[lane], pz[lane], ngx[lane], ngy[lane], ngz[lane], dx, dy, dz, 0.0f, radius);
      }
      occluded(rayValid, scene_.handle(), &shadowContext, &ray);
      for (int lane = 0; lane < N; ++lane) visible[lane] += rayValid[lane] && ray.tfar[lane] >= 0 ? 1.0f : 0.0f;
    }
    const float invRays = 1.0f / static_cast<float>(occlusionRays_);
    const float maxLod = lighting_.environment ? static_cast<float>(lighting_.environment->levelCount() - 1) : 0.0f;
    if (constant) {  // the common case, branch-free so that it vectorises
      const float ambient[3] = {lighting_.ambient.x, lighting_.ambient.y, lighting_.ambient.z};
      for (int lane = 0; lane < N; ++lane) {
        float fraction = visible[lane] * invRays * hitMask[lane];
        float scale, bias;
        environmentBrdf(rough[lane], nv[lane], &scale, &bias);
        for (int c = 0; c < 3; ++c) color[c][lane] += (kd[c][lane] * kPi + f0[c][lane] * scale + bias) * ambient[c] * fraction;
      }
      return;
    }
    for (int lane = 0; lane < N; ++lane) {
      if (!(hitMask[lane] > 0)) continue;
      float fraction = visible[lane] * invRays;
      // Ambient occlusion times the environment's (noise-free) diffuse convolution at the normal.
      Color3f diffuse = (constant ? lighting_.ambient : environmentRadiance(Vec3f(nsx[lane], nsy[lane], nsz[lane]), 0, irradiance_.get())) * fraction;
      // Reflection direction r = 2 (n.v) n - v, looked up more blurred the rougher the surface.
      float ndv = nsx[lane] * vx[lane] + nsy[lane] * vy[lane] + nsz[lane] * vz[lane];
      Vec3f reflected(2 * ndv * nsx[lane] - vx[lane], 2 * ndv * nsy[lane] - vy[lane], 2 * ndv * nsz[lane] - vz[lane]);
      Color3f glossy = constant ? lighting_.ambient : environmentRadiance(reflected, rough[lane] * maxLod);
      float scale, bias;
      environmentBrdf(rough[lane], nv[lane], &scale, &bias);
      const float d[3] = {diffuse.x, diffuse.y, diffuse.z}, g[3] = {glossy.x, glossy.y, glossy.z};
      for (int c = 0; c < 3; ++c) color[c][lane] += kd[c][lane] * kPi * d[c] + (f0[c][lane] * scale + bias) * g[c] * fraction;
    }
  }

  const Scene& scene_;
  const RayGenerator& camera_;
  std::span<const ShadingLight> lights_;
  const Lighting& lighting_;
  const RenderSettings& settings_;
  Vec3f viewAxis_;
  int columns_ = 1, rows_ = 1;
  int occlusionRays_ = 1, aoColumns_ = 1, aoRows_ = 1;
  float pixelAngle_ = 0;
  float envCos_ = 1, envSin_ = 0;
  bool needsPixelKey_ = false;
  // The environment's diffuse convolution (null for a constant one): made once per frame, about a
  // millisecond, so that diffuse fill has no noise beyond the occlusion rays'.
  std::shared_ptr<const Texture> irradiance_;
};

template <int N>
void renderTiles(Frame& frame, const Scene& scene, const RayGenerator& camera, std::span<const ShadingLight> lights, const Lighting& lighting,
                 const RenderSettings& settings, const Vec3f& viewAxis, const std::atomic<bool>* cancel) {
  TileRenderer<N> renderer(scene, camera, lights, lighting, settings, viewAxis);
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

bool finite(const Vec3f& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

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

}  // namespace

std::optional<std::string> cameraProblem(const Camera& camera) {
  Vec3f forward = camera.lookAt - camera.eye;
  if (forward.length() < 1e-12f) return "camera EYE and LOOKAT are the same point";
  forward.normalize();
  if (!(camera.up.length() > 0.0f)) return "camera UP is zero";
  if ((forward % camera.up).length() < 1e-6f) return "camera UP is parallel to the viewing direction";
  return std::nullopt;
}

std::vector<std::string> frameChannels(unsigned aovs) {
  std::vector<std::string> names = {"R", "G", "B", "A"};
  if (aovs & kAovDepth) names.push_back("Z");
  if (aovs & kAovNormal) names.insert(names.end(), {"N.x", "N.y", "N.z"});
  if (aovs & kAovPosition) names.insert(names.end(), {"P.x", "P.y", "P.z"});
  if (aovs & kAovAlbedo) names.insert(names.end(), {"albedo.R", "albedo.G", "albedo.B"});
  if (aovs & kAovId) names.push_back("id");
  return names;
}

void renderFrameInto(Frame& frame, const Scene& scene, const Camera& camera, const Lighting& lighting, const RenderSettings& settings,
                     const std::atomic<bool>* cancel) {
  if (settings.width < 1 || settings.height < 1) throw RenderError("image size must be at least 1x1");
  if (settings.samples < 1) throw RenderError("samples per pixel must be at least 1");
  if (settings.aovs & ~static_cast<unsigned>(kAovAll)) throw RenderError("unknown AOV bits");
  if (!(camera.fovDegrees > 0 && camera.fovDegrees < 180)) throw RenderError("camera field of view must be in (0, 180) degrees");
  if (!(lighting.occlusionRadius >= 0) || !std::isfinite(lighting.occlusionRadius)) throw RenderError("the occlusion radius must be a finite number >= 0");
  if (lighting.occlusionSamples < 1 || lighting.occlusionSamples > 64) throw RenderError("occlusion samples must be 1 to 64");
  RayGenerator generator(camera, settings.width, settings.height);
  std::vector<ShadingLight> shadingLights;
  for (std::size_t i = 0; i < lighting.lights.size(); ++i) shadingLights.push_back(shadingLight(lighting.lights[i], i));
  frame.width = settings.width;
  frame.height = settings.height;
  frame.channelNames = frameChannels(settings.aovs);
  frame.pixels.resize(static_cast<std::size_t>(settings.width) * settings.height * frame.channelCount());
  Vec3f viewAxis = generator.forward;
  switch (settings.packetWidth) {
    case 4: renderTiles<4>(frame, scene, generator, shadingLights, lighting, settings, viewAxis, cancel); break;
    case 8: renderTiles<8>(frame, scene, generator, shadingLights, lighting, settings, viewAxis, cancel); break;
    case 16: renderTiles<16>(frame, scene, generator, shadingLights, lighting, settings, viewAxis, cancel); break;
    default: throw RenderError("packet width must be 4, 8 or 16");
  }
}

Mat44f worldToCamera(const Camera& camera) {
  RayGenerator generator(camera, 1, 1);
  const Vec3f forward = generator.forward, right = generator.right.normalized(), up = generator.up.normalized();
  // Camera to world, for row vectors: the rows are the camera's axes (RenderMan's: +Z forward) and
  // its position.
  Mat44f cameraToWorld(right.x, right.y, right.z, 0, up.x, up.y, up.z, 0, forward.x, forward.y, forward.z, 0, camera.eye.x, camera.eye.y,
                       camera.eye.z, 1);
  return cameraToWorld.inverse();
}

Mat44f worldToScreen(const Camera& camera, int width, int height) {
  if (width < 1 || height < 1) throw RenderError("image size must be at least 1x1");
  const float halfWidth = std::tan(radians(camera.fovDegrees) * 0.5f) * static_cast<float>(width) / static_cast<float>(height);
  const float s = 1.0f / halfWidth;
  // [x y z 1] * P = [x s, y s, 1, z]: divided by w = z (the depth) this is the screen position and 1 / depth.
  const Mat44f projection(s, 0, 0, 0, 0, s, 0, 0, 0, 0, 0, 1, 0, 0, 1, 0);
  return worldToCamera(camera) * projection;
}

std::uint32_t sampleHash(std::uint32_t x, std::uint32_t y, std::uint32_t sample, std::uint32_t frame) {
  return inlineSampleHash(x, y, sample, frame);
}

Frame renderFrame(const Scene& scene, const Camera& camera, const Lighting& lighting, const RenderSettings& settings,
                  const std::atomic<bool>* cancel) {
  Frame frame;
  renderFrameInto(frame, scene, camera, lighting, settings, cancel);
  return frame;
}

}  // namespace hf::render
