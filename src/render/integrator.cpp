// The integrator: each TBB task renders one 16x16 tile, sample by sample, a packet of N primary
// rays at a time, shading each packet in passes over its lanes (see TileRenderer::shade), then
// writes the tile into the frame. The passes are branch-free loops over the lanes so that GCC
// vectorises them (the files holding them are built with -fno-math-errno -fno-trapping-math, which
// change no computed value); see docs/benchmarks.md for the measurements behind each choice.
#include "render/integrator.h"

#include "render/brdf.h"
#include "render/cryptomatte.h"
#include "render/packet.h"
#include "render/sampling.h"
#include "render/surface.h"
#include "render/tile_accumulator.h"

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <xmmintrin.h>
#include <pmmintrin.h>

#include <algorithm>
#include <cmath>

namespace hf::render {

namespace {

template <int N>
class TileRenderer {
 public:
  TileRenderer(const Scene& scene, const RayGenerator& camera, const LensAndShutter* lens, std::span<const ShadingLight> lights,
               const Lighting& lighting, const RenderSettings& settings, const Vec3f& viewAxis)
      : scene_(scene), camera_(camera), lens_(lens), lights_(lights), lighting_(lighting), environment_(lighting), settings_(settings), viewAxis_(viewAxis) {
    pixelStrata_ = strataGrid(settings.samples);
    // What a missed sample adds: the background on an opaque plate; nothing on a transparent film,
    // so that an edge pixel's RGB is its hit colour times its coverage exactly.
    plate_ = settings.opaqueBackground ? settings.background : Color3f(0.0f);
    // The angle one pixel subtends (vertically), so that t * pixelAngle_ is a pixel's size at t.
    pixelAngle_ = 2.0f * camera.up.length() / static_cast<float>(settings.height);
    occlusionRays_ = lighting.occlusionRadius > 0 ? std::clamp(lighting.occlusionSamples, 1, 64) : 1;
    occlusionStrata_ = strataGrid(settings.samples * occlusionRays_);
    // Only stratified light and occlusion samples rotate their strata per pixel.
    needsPixelKey_ = lighting.occlusionRadius > 0;
    for (const ShadingLight& light : lights) needsPixelKey_ = needsPixelKey_ || light.type == LightType::Area;
  }

  // The samples of the tile [x0, x1) x [y0, y1), into `frame`.
  void render(int x0, int y0, int x1, int y1, Frame& frame) const {
    constexpr int kBlockHeight = N / kBlockWidth;
    TileAccumulator acc;
    acc.clear(settings_.aovs);
    // Cryptomatte's counts, up to 200 KB: one per thread, reused by its tiles.
    static thread_local CryptomatteTile cryptoCounts;
    CryptomatteTile* crypto = nullptr;
    if (settings_.aovs & kAovCryptomatte) {
      cryptoCounts.reset(kTileSize * kTileSize, settings_.samples);
      crypto = &cryptoCounts;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    RTCIntersectContext shadowContext;  // see shadeDirect(): rtcOccluded16 must not get the COHERENT flag
    rtcInitIntersectContext(&shadowContext);
    ShadeCache cache;
    const PrimarySampling primary{camera_,
                                  1.0f / static_cast<float>(settings_.width),
                                  1.0f / static_cast<float>(settings_.height),
                                  1.0f / static_cast<float>(pixelStrata_.columns),
                                  1.0f / static_cast<float>(pixelStrata_.rows),
                                  settings_.frameSeed,
                                  needsPixelKey_,
                                  lens_};
    for (int sample = 0; sample < settings_.samples; ++sample) {
      const int stratumX = sample % pixelStrata_.columns, stratumY = sample / pixelStrata_.columns;
      for (int by = y0; by < y1; by += kBlockHeight) {
        for (int bx = x0; bx < x1; bx += kBlockWidth) {
          alignas(64) int valid[N];
          alignas(64) RTCRayHitNt<N> rays;
          PacketLanes<N> lanes;
          generatePrimaryRays(primary, x0, y0, x1, y1, bx, by, sample, stratumX, stratumY, valid, rays, lanes);
          if (lens_) applyLensAndShutter(*lens_, x0, y0, sample, pixelStrata_, valid, rays, lanes);
          intersect(valid, scene_.handle(), &context, &rays);
          shade(valid, rays, sample, lanes, acc, cache, shadowContext, crypto);
        }
      }
    }
    writeTile(acc, x0, y0, x1, y1, settings_.samples, settings_.aovs, settings_.opaqueBackground, frame);
    if (crypto) writeCryptomatteTile(*crypto, x0, y0, x1, y1, frame);
  }

 private:
  // One packet's shading, pass by pass (each pass's comment says what it reads and writes): the
  // scalar gather of what was hit, then loops over the lanes that GCC vectorises: material
  // weights, hit points and facing normals, AOVs, one packet of shadow rays per light, the
  // environment through occlusion rays, the wireframe's edges, and the sums of the tile.
  void shade(const int* valid, const RTCRayHitNt<N>& rays, int sample, const PacketLanes<N>& lanes, TileAccumulator& acc, ShadeCache& cache,
             RTCIntersectContext& shadowContext, CryptomatteTile* crypto) const {
    SurfaceLanes<N> surface;
    const bool wireframe = settings_.view == View::Wireframe;
    if (!gatherSurfaces(scene_, pixelAngle_, wireframe, valid, rays, cache, surface)) {
      accumulateBackground(valid, lanes, plate_, acc);
      return;
    }
    evaluateMaterials(surface);
    placeSurfaces(rays, viewAxis_, surface);
    alignas(64) float color[3][N];  // the radiance towards the camera, summed over the lights
    // Apart from the loops above: GCC turns these stores into a memset, which stops it vectorising.
    for (int c = 0; c < 3; ++c)
      for (int lane = 0; lane < N; ++lane) color[c][lane] = 0.0f;
    recordAovs(surface, lanes, settings_.aovs, acc);
    if (crypto) recordCryptomatte(scene_, rays, surface, lanes, *crypto);
    for (const ShadingLight& light : lights_) shadeDirect(light, surface, sample, lanes, shadowContext, color);
    shadeEnvironment(surface, sample, lanes, shadowContext, color);
    if (wireframe) drawEdges(surface, color);
    accumulateColor(valid, surface, color, lanes, plate_, acc);
  }

  // The direct-light pass of one light: reads the surface records `s`; samples the light at each
  // lane (lights.h), casts one packet of shadow rays, evaluates the BRDF (brdf.h) and adds the
  // light's reflected radiance to `color` where the shadow ray is unblocked.
  void shadeDirect(const ShadingLight& light, const SurfaceLanes<N>& s, int sample, const PacketLanes<N>& lanes, RTCIntersectContext& shadowContext,
                   float (*color)[N]) const {
    LightLanes<N> l;
    sampleLight(light, s, lanes, sample, pixelStrata_, l);
    if (lens_)
      for (int lane = 0; lane < N; ++lane) l.shadow.time[lane] = lanes.time[lane];  // the scene as the camera ray saw it
    // Shadow rays get a default (incoherent) context: with the COHERENT flag, Debian's Embree
    // 3.13.5 never returns from rtcOccluded16 on AVX-512 machines.
    occluded(l.shadowValid, scene_.handle(), &shadowContext, &l.shadow);
    DirectBrdfLanes<N> brdf;
    evaluateDirectBrdf(s, l.lx, l.ly, l.lz, brdf);
    for (int lane = 0; lane < N; ++lane) {
      bool lit = l.shadowValid[lane] != 0 && l.shadow.tfar[lane] >= 0;  // occluded rays come back with tfar = -inf
      float e = lit ? l.irradiance[lane] : 0.0f;
      const float intensity[3] = {light.intensity.x, light.intensity.y, light.intensity.z};
      for (int c = 0; c < 3; ++c) {
        float shapeDiffuse = brdf.diffuse[lane] + s.sss[c][lane] * brdf.wrapped[lane];
        color[c][lane] += (s.kd[c][lane] * shapeDiffuse + brdf.specular[c][lane]) * (intensity[c] * e);
      }
    }
  }

  // The environment pass: diffuse light through cosine-distributed occlusion rays, glossy through
  // the reflection direction scaled by the analytic environment BRDF and the unoccluded fraction.
  // Reads the surface records `s`; adds to `color`.
  void shadeEnvironment(const SurfaceLanes<N>& s, int sample, const PacketLanes<N>& lanes, RTCIntersectContext& shadowContext,
                        float (*color)[N]) const {
    // A black constant environment adds nothing, and its occlusion rays would scale nothing.
    if (environment_.constant() && lighting_.ambient == Color3f(0.0f)) return;
    alignas(64) float visible[N];
    traceOcclusion(s, sample, lanes, shadowContext, visible);
    if (environment_.constant())
      addAmbient(s, visible, color);
    else
      addEnvironmentMap(s, visible, color);
  }

  // The occlusion rays: reads the hit points, lifts, normals and hitMask of `s`; writes `visible`, the
  // number of each lane's occlusion rays that nothing blocked (all occlusionRays_ when the radius
  // is 0: the environment then reaches every point whole).
  void traceOcclusion(const SurfaceLanes<N>& s, int sample, const PacketLanes<N>& lanes, RTCIntersectContext& shadowContext, float* visible) const {
    const float radius = lighting_.occlusionRadius;
    for (int lane = 0; lane < N; ++lane) visible[lane] = 0.0f;
    const int rays = radius > 0 ? occlusionRays_ : 0;
    if (rays == 0)
      for (int lane = 0; lane < N; ++lane) visible[lane] = static_cast<float>(occlusionRays_);
    for (int k = 0; k < rays; ++k) {
      alignas(64) int rayValid[N];
      alignas(64) RTCRayNt<N> ray;
      for (int lane = 0; lane < N; ++lane) {
        float a, b;
        stratified(lanes.pixelKey[lane], lanes.hash[lane], sample * occlusionRays_ + k, occlusionStrata_.columns, occlusionStrata_.rows, 0x0cc1u,
                   &a, &b);
        float dx, dy, dz;
        cosineDirection(a, b, s.nsx[lane], s.nsy[lane], s.nsz[lane], &dx, &dy, &dz);
        bool above = dx * s.ngx[lane] + dy * s.ngy[lane] + dz * s.ngz[lane] > 0;  // not into the surface
        bool active = s.hitMask[lane] > 0 && above;
        setOcclusionRay(ray, rayValid, lane, active, s.px[lane] + s.liftx[lane], s.py[lane] + s.lifty[lane], s.pz[lane] + s.liftz[lane],
                        s.ngx[lane], s.ngy[lane], s.ngz[lane], dx, dy, dz, 0.0f, radius);
        ray.time[lane] = lanes.time[lane];
      }
      occluded(rayValid, scene_.handle(), &shadowContext, &ray);
      for (int lane = 0; lane < N; ++lane) visible[lane] += rayValid[lane] && ray.tfar[lane] >= 0 ? 1.0f : 0.0f;
    }
  }

  // A constant environment (the common case, branch-free so that it vectorises): reads `visible`
  // and the roughness, n.v, kd, f0 and hitMask of `s`; adds the ambient light to `color`.
  void addAmbient(const SurfaceLanes<N>& s, const float* visible, float (*color)[N]) const {
    const float invRays = 1.0f / static_cast<float>(occlusionRays_);
    const float ambient[3] = {lighting_.ambient.x, lighting_.ambient.y, lighting_.ambient.z};
    for (int lane = 0; lane < N; ++lane) {
      float fraction = visible[lane] * invRays * s.hitMask[lane];
      float scale, bias;
      environmentBrdf(s.rough[lane], s.nv[lane], &scale, &bias);
      for (int c = 0; c < 3; ++c) color[c][lane] += (s.kd[c][lane] * kPi + s.f0[c][lane] * scale + bias) * ambient[c] * fraction;
    }
  }

  // An environment map: reads `visible` and the normal, view vector, roughness, n.v, kd, f0 and
  // hitMask of `s`; adds the map's diffuse convolution at the normal (times the unoccluded
  // fraction) and its radiance from the reflection direction, blurred by the roughness, to `color`.
  void addEnvironmentMap(const SurfaceLanes<N>& s, const float* visible, float (*color)[N]) const {
    const float invRays = 1.0f / static_cast<float>(occlusionRays_);
    const float maxLod = environment_.maxLod();
    for (int lane = 0; lane < N; ++lane) {
      if (!(s.hitMask[lane] > 0)) continue;
      float fraction = visible[lane] * invRays;
      Color3f diffuse = environment_.diffuse(Vec3f(s.nsx[lane], s.nsy[lane], s.nsz[lane])) * fraction;
      // Reflection direction r = 2 (n.v) n - v.
      float ndv = s.nsx[lane] * s.vx[lane] + s.nsy[lane] * s.vy[lane] + s.nsz[lane] * s.vz[lane];
      Vec3f reflected(2 * ndv * s.nsx[lane] - s.vx[lane], 2 * ndv * s.nsy[lane] - s.vy[lane], 2 * ndv * s.nsz[lane] - s.vz[lane]);
      Color3f glossy = environment_.radiance(reflected, s.rough[lane] * maxLod);
      float scale, bias;
      environmentBrdf(s.rough[lane], s.nv[lane], &scale, &bias);
      const float d[3] = {diffuse.x, diffuse.y, diffuse.z}, g[3] = {glossy.x, glossy.y, glossy.z};
      for (int c = 0; c < 3; ++c) color[c][lane] += s.kd[c][lane] * kPi * d[c] + (s.f0[c][lane] * scale + bias) * g[c] * fraction;
    }
  }

  // The wireframe view: reads edgeLine of `s`; darkens `color` to a dark blue on the edges.
  static void drawEdges(const SurfaceLanes<N>& s, float (*color)[N]) {
    for (int lane = 0; lane < N; ++lane) {
      if (!s.edgeLine[lane]) continue;
      color[0][lane] = color[0][lane] * 0.15f + 0.02f;
      color[1][lane] = color[1][lane] * 0.15f + 0.02f;
      color[2][lane] = color[2][lane] * 0.15f + 0.05f;
    }
  }

  const Scene& scene_;
  const RayGenerator& camera_;
  const LensAndShutter* lens_;     // null: a still pinhole
  std::span<const ShadingLight> lights_;
  const Lighting& lighting_;
  EnvironmentLight environment_;   // made once per frame: its diffuse convolution takes about a millisecond
  const RenderSettings& settings_;
  Vec3f viewAxis_;
  Color3f plate_;                  // added per missed sample (see the constructor)
  StrataGrid pixelStrata_;         // the pixel's samples: camera jitter and area-light points
  StrataGrid occlusionStrata_;     // its occlusion rays, samples x occlusionRays_ of them
  int occlusionRays_ = 1;          // per pixel sample (1 also when there are none)
  float pixelAngle_ = 0;
  bool needsPixelKey_ = false;
};

}  // namespace

template <int N>
void renderTiles(Frame& frame, const Scene& scene, const RayGenerator& camera, const LensAndShutter* lens, std::span<const ShadingLight> lights,
                 const Lighting& lighting, const RenderSettings& settings, const Vec3f& viewAxis, const std::atomic<bool>* cancel) {
  TileRenderer<N> renderer(scene, camera, lens, lights, lighting, settings, viewAxis);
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

template void renderTiles<4>(Frame&, const Scene&, const RayGenerator&, const LensAndShutter*, std::span<const ShadingLight>, const Lighting&, const RenderSettings&,
                             const Vec3f&, const std::atomic<bool>*);
template void renderTiles<8>(Frame&, const Scene&, const RayGenerator&, const LensAndShutter*, std::span<const ShadingLight>, const Lighting&, const RenderSettings&,
                             const Vec3f&, const std::atomic<bool>*);
template void renderTiles<16>(Frame&, const Scene&, const RayGenerator&, const LensAndShutter*, std::span<const ShadingLight>, const Lighting&, const RenderSettings&,
                              const Vec3f&, const std::atomic<bool>*);

}  // namespace hf::render
