// render_bench: how close the renderer comes to the bare Embree "speed limit" on the same work.
//
//   BM_BareEmbree/packet:N/tbb_threads:T  a minimal loop over the same RTCScene: same 1920x1080 image,
//                                         same TBB tiles (16x16, simple_partitioner), same camera rays
//                                         (identical jitter: hf::render::sampleHash, sample 0, frame 0),
//                                         same 4 x N/4 pixel block per packet, rtcIntersectN for the
//                                         primaries, one rtcOccludedN toward the light for every hit,
//                                         colour = N.L from the geometric normal into a float RGBA buffer.
//   BM_Renderer/packet:N/tbb_threads:T    hf::render::renderFrameInto on the same scene (1 sample/pixel,
//                                         one directional light), reusing its Frame across iterations.
//
// Both report rays/s (primary + shadow, per wall-clock second). After all benchmarks ran, a summary
// prints renderer speed / bare speed per packet width and thread count, measured in this process.
// Thread counts are set with tbb::global_control (max_allowed_parallelism).
#include "model/mesh.h"
#include "render/embree_device.h"
#include "render/renderer.h"
#include "render/scene.h"

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range2d.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <unistd.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace {

using hf::Vec3f;

constexpr int kWidth = 1920;
constexpr int kHeight = 1080;
constexpr int kTileSize = 16;
constexpr float kInfinity = std::numeric_limits<float>::infinity();

// ---------------------------------------------------------------------------------------------
// The scene: a bumpy grid in the XY plane facing a camera on +Z, slightly larger than the view, so
// every pixel hits it. 224 x 112 quads = 50,176 triangles, smooth analytic normals. The bumps are
// shallow enough (slope < 0.5) that every visible point faces the light: the renderer then casts
// exactly one shadow ray per hit, as the bare loop does, and nothing is in shadow.

constexpr int kGridX = 224, kGridY = 112;
constexpr float kHalfX = 1.8f, kHalfY = 1.05f;

float bumpHeight(float x, float y) { return 0.012f * std::sin(20.0f * x) * std::cos(20.0f * y) + 0.004f * std::sin(53.0f * x + 1.0f) * std::sin(47.0f * y); }

Vec3f bumpNormal(float x, float y) {
  float dx = 0.24f * std::cos(20.0f * x) * std::cos(20.0f * y) + 0.212f * std::cos(53.0f * x + 1.0f) * std::sin(47.0f * y);
  float dy = -0.24f * std::sin(20.0f * x) * std::sin(20.0f * y) + 0.188f * std::sin(53.0f * x + 1.0f) * std::cos(47.0f * y);
  return Vec3f(-dx, -dy, 1.0f).normalized();
}

hf::model::Model makeBumpyGrid() {
  hf::model::TriangleMesh mesh;
  mesh.name = "bumpy grid";
  for (int j = 0; j <= kGridY; ++j) {
    for (int i = 0; i <= kGridX; ++i) {
      float x = -kHalfX + 2.0f * kHalfX * static_cast<float>(i) / kGridX;
      float y = -kHalfY + 2.0f * kHalfY * static_cast<float>(j) / kGridY;
      mesh.positions.emplace_back(x, y, bumpHeight(x, y));
      mesh.normals.push_back(bumpNormal(x, y));
    }
  }
  auto vertex = [](int i, int j) { return static_cast<std::uint32_t>(j * (kGridX + 1) + i); };
  for (int j = 0; j < kGridY; ++j) {
    for (int i = 0; i < kGridX; ++i) {
      // Counter-clockwise seen from +Z (the camera): Embree's Ng points towards the viewer.
      mesh.indices.insert(mesh.indices.end(), {vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1)});
      mesh.indices.insert(mesh.indices.end(), {vertex(i, j), vertex(i + 1, j + 1), vertex(i, j + 1)});
    }
  }
  hf::model::Model model;
  model.meshes.push_back(std::move(mesh));
  return model;
}

struct BenchScene {
  hf::render::EmbreeDevice device;
  hf::render::Scene scene{device};
  hf::render::Camera camera;
  std::vector<hf::render::Light> lights;
  std::size_t triangles = 0;
  std::size_t hits = 0;         // primary rays that hit (= shadow rays of the bare loop)
  std::size_t rendererLit = 0;  // renderer pixels brighter than ambient (a lower bound on its shadow rays)

  BenchScene() {
    hf::model::Model model = makeBumpyGrid();
    triangles = model.meshes[0].triangleCount();
    int prototype = scene.addPrototype(model);
    scene.addInstance(prototype, hf::Mat44f(), std::nullopt, 1);
    scene.commit();
    camera.eye = Vec3f(0, 0, 2.5f);
    camera.lookAt = Vec3f(0, 0, 0);
    camera.up = Vec3f(0, 1, 0);
    camera.fovDegrees = 40;
    hf::render::Light light;
    light.type = hf::render::LightType::Directional;
    light.direction = -Vec3f(0.3f, 0.4f, 1.0f).normalized();
    light.intensity = hf::Color3f(3.0f);
    lights.push_back(light);
  }
};

BenchScene& benchScene() {
  static BenchScene instance;
  return instance;
}

hf::render::RenderSettings renderSettings(int packetWidth) {
  hf::render::RenderSettings settings;
  settings.width = kWidth;
  settings.height = kHeight;
  settings.samples = 1;
  settings.frameSeed = 0;
  settings.packetWidth = packetWidth;
  return settings;
}

// ---------------------------------------------------------------------------------------------
// The bare loop.

template <int N> struct Packet;
template <> struct Packet<4> {
  using RayHit = RTCRayHit4;
  using Ray = RTCRay4;
  static void intersect(const int* v, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect4(v, s, c, r); }
  static void occluded(const int* v, RTCScene s, RTCIntersectContext* c, Ray* r) { rtcOccluded4(v, s, c, r); }
};
template <> struct Packet<8> {
  using RayHit = RTCRayHit8;
  using Ray = RTCRay8;
  static void intersect(const int* v, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect8(v, s, c, r); }
  static void occluded(const int* v, RTCScene s, RTCIntersectContext* c, Ray* r) { rtcOccluded8(v, s, c, r); }
};
template <> struct Packet<16> {
  using RayHit = RTCRayHit16;
  using Ray = RTCRay16;
  static void intersect(const int* v, RTCScene s, RTCIntersectContext* c, RayHit* r) { rtcIntersect16(v, s, c, r); }
  static void occluded(const int* v, RTCScene s, RTCIntersectContext* c, Ray* r) { rtcOccluded16(v, s, c, r); }
};

float toUnitFloat(std::uint32_t bits) { return static_cast<float>(bits >> 8) * 0x1.0p-24f; }
std::uint32_t mix32(std::uint32_t x) {  // the renderer's second jitter dimension: mix32(h)
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

// The renderer's pinhole camera, term for term (unnormalised directions).
struct PinholeCamera {
  Vec3f eye, forward, right, up;
  explicit PinholeCamera(const hf::render::Camera& camera) {
    eye = camera.eye;
    forward = (camera.lookAt - camera.eye).normalized();
    right = (forward % camera.up).normalized();
    Vec3f trueUp = right % forward;
    float halfHeight = std::tan(hf::radians(camera.fovDegrees) * 0.5f);
    float halfWidth = halfHeight * static_cast<float>(kWidth) / static_cast<float>(kHeight);
    right *= halfWidth;
    up = trueUp * halfHeight;
  }
  Vec3f direction(float u, float v) const { return forward + right * (2.0f * u - 1.0f) + up * (1.0f - 2.0f * v); }
};

template <int N>
void bareTile(RTCScene scene, const PinholeCamera& camera, const Vec3f& toLight, int x0, int y0, int x1, int y1, float* rgba) {
  constexpr int kBlockW = 4, kBlockH = N / 4;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  const float invW = 1.0f / kWidth, invH = 1.0f / kHeight;
  for (int by = y0; by < y1; by += kBlockH) {
    for (int bx = x0; bx < x1; bx += kBlockW) {
      alignas(64) int valid[N];
      alignas(64) typename Packet<N>::RayHit rays;
      for (int lane = 0; lane < N; ++lane) {
        int px = bx + lane % kBlockW, py = by + lane / kBlockW;
        valid[lane] = px < x1 && py < y1 ? -1 : 0;
        std::uint32_t h = hf::render::sampleHash(static_cast<std::uint32_t>(px), static_cast<std::uint32_t>(py), 0, 0);
        Vec3f d = camera.direction((static_cast<float>(px) + toUnitFloat(h)) * invW, (static_cast<float>(py) + toUnitFloat(mix32(h))) * invH);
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
      Packet<N>::intersect(valid, scene, &context, &rays);

      alignas(64) int shadowValid[N];
      alignas(64) typename Packet<N>::Ray shadow;
      float nl[N];
      for (int lane = 0; lane < N; ++lane) {
        shadowValid[lane] = 0;
        if (!valid[lane] || rays.hit.geomID[lane] == RTC_INVALID_GEOMETRY_ID) continue;
        Vec3f dir(rays.ray.dir_x[lane], rays.ray.dir_y[lane], rays.ray.dir_z[lane]);
        Vec3f p = camera.eye + dir * rays.ray.tfar[lane];
        Vec3f ng = Vec3f(rays.hit.Ng_x[lane], rays.hit.Ng_y[lane], rays.hit.Ng_z[lane]).normalized();  // identity instance
        if ((ng ^ dir) > 0) ng = -ng;
        nl[lane] = std::max(0.0f, ng ^ toLight);
        float scale = 1e-4f * (1.0f + std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z)}));  // the renderer's offset
        Vec3f origin = p + ng * scale;
        shadow.org_x[lane] = origin.x;
        shadow.org_y[lane] = origin.y;
        shadow.org_z[lane] = origin.z;
        shadow.dir_x[lane] = toLight.x;
        shadow.dir_y[lane] = toLight.y;
        shadow.dir_z[lane] = toLight.z;
        shadow.tnear[lane] = 0.0f;
        shadow.tfar[lane] = kInfinity;
        shadow.time[lane] = 0.0f;
        shadow.mask[lane] = 0xFFFFFFFFu;
        shadow.id[lane] = static_cast<unsigned>(lane);
        shadow.flags[lane] = 0;
        shadowValid[lane] = -1;
      }
      Packet<N>::occluded(shadowValid, scene, &context, &shadow);

      for (int lane = 0; lane < N; ++lane) {
        if (!valid[lane]) continue;
        int px = bx + lane % kBlockW, py = by + lane / kBlockW;
        float* out = rgba + (static_cast<std::size_t>(py) * kWidth + px) * 4;
        float c = shadowValid[lane] && shadow.tfar[lane] >= 0 ? nl[lane] : 0.0f;
        out[0] = out[1] = out[2] = c;
        out[3] = shadowValid[lane] ? 1.0f : 0.0f;
      }
    }
  }
}

template <int N>
void bareFrame(RTCScene scene, const PinholeCamera& camera, const Vec3f& toLight, float* rgba) {
  constexpr int tilesX = (kWidth + kTileSize - 1) / kTileSize, tilesY = (kHeight + kTileSize - 1) / kTileSize;
  tbb::parallel_for(
      tbb::blocked_range2d<int>(0, tilesY, 1, 0, tilesX, 1),
      [&](const tbb::blocked_range2d<int>& range) {
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        for (int ty = range.rows().begin(); ty < range.rows().end(); ++ty)
          for (int tx = range.cols().begin(); tx < range.cols().end(); ++tx) {
            int x0 = tx * kTileSize, y0 = ty * kTileSize;
            bareTile<N>(scene, camera, toLight, x0, y0, std::min(x0 + kTileSize, kWidth), std::min(y0 + kTileSize, kHeight), rgba);
          }
      },
      tbb::simple_partitioner());
}

void bareFrame(int packetWidth, RTCScene scene, const PinholeCamera& camera, const Vec3f& toLight, float* rgba) {
  switch (packetWidth) {
    case 4: bareFrame<4>(scene, camera, toLight, rgba); break;
    case 8: bareFrame<8>(scene, camera, toLight, rgba); break;
    default: bareFrame<16>(scene, camera, toLight, rgba); break;
  }
}

// ---------------------------------------------------------------------------------------------
// Benchmarks. Arguments: packet width, TBB thread count.

double raysPerFrame() {
  const BenchScene& s = benchScene();
  return static_cast<double>(kWidth) * kHeight + static_cast<double>(s.hits);
}

template <typename Body>
void timeFrames(benchmark::State& state, Body&& body) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(1)));
  body();  // warm-up: page in buffers, start the TBB workers
  auto start = std::chrono::steady_clock::now();
  for (auto _ : state) {
    body();
    benchmark::ClobberMemory();
  }
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  state.counters["rays/s"] = raysPerFrame() * static_cast<double>(state.iterations()) / seconds;
}

void BM_BareEmbree(benchmark::State& state) {
  const BenchScene& s = benchScene();
  PinholeCamera camera(s.camera);
  Vec3f toLight = -s.lights[0].direction.normalized();
  std::vector<float> rgba(static_cast<std::size_t>(kWidth) * kHeight * 4);
  int packetWidth = static_cast<int>(state.range(0));
  timeFrames(state, [&] { bareFrame(packetWidth, s.scene.handle(), camera, toLight, rgba.data()); });
  benchmark::DoNotOptimize(rgba.data());
}

void BM_Renderer(benchmark::State& state) {
  const BenchScene& s = benchScene();
  hf::render::RenderSettings settings = renderSettings(static_cast<int>(state.range(0)));
  hf::render::Frame frame;
  timeFrames(state, [&] { hf::render::renderFrameInto(frame, s.scene, s.camera, s.lights, settings); });
  benchmark::DoNotOptimize(frame.pixels.data());
}

// Checks that both loops trace the same rays (same hits, same pixel coverage) and fills the counts.
void validate() {
  BenchScene& s = benchScene();
  PinholeCamera camera(s.camera);
  Vec3f toLight = -s.lights[0].direction.normalized();
  std::vector<float> rgba(static_cast<std::size_t>(kWidth) * kHeight * 4);
  bareFrame(8, s.scene.handle(), camera, toLight, rgba.data());
  hf::render::Frame frame = hf::render::renderFrame(s.scene, s.camera, s.lights, renderSettings(8));
  std::size_t mismatched = 0;
  const float ambient = 0.05f * (0.8f + 0.04f);  // RenderSettings::ambient x (default base colour + f0)
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      bool bareHit = rgba[(static_cast<std::size_t>(y) * kWidth + x) * 4 + 3] > 0;
      bool rendererHit = frame.at(x, y, 3) > 0;
      s.hits += bareHit;
      s.rendererLit += rendererHit && frame.at(x, y, 0) > ambient * 1.001f;
      mismatched += bareHit != rendererHit;
    }
  benchmark::AddCustomContext("scene", std::to_string(s.triangles) + " triangles, " + std::to_string(kWidth) + "x" + std::to_string(kHeight) + ", 1 spp, 1 directional light");
  benchmark::AddCustomContext("rays/frame", std::to_string(kWidth * kHeight) + " primary + " + std::to_string(s.hits) + " shadow (renderer lit pixels: " + std::to_string(s.rendererLit) + ")");
  if (mismatched)
    benchmark::AddCustomContext("WARNING", std::to_string(mismatched) + " pixels where the bare loop and the renderer disagree on a hit");
  if (s.rendererLit != s.hits)
    benchmark::AddCustomContext("WARNING ", "the renderer casts fewer shadow rays than the bare loop: its rays/s is overstated");
  const char* isa = rtcGetDeviceProperty(s.device.handle(), RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) ? "16"
                    : rtcGetDeviceProperty(s.device.handle(), RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) ? "8"
                                                                                                         : "4";
  benchmark::AddCustomContext("embree native packet", isa);
}

// Console output as usual, plus every run kept for the final summary.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  using ConsoleReporter::ConsoleReporter;
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type != Run::RT_Iteration || run.error_occurred) continue;
      auto rays = run.counters.find("rays/s");
      if (rays != run.counters.end()) results_[run.run_name.args][run.run_name.function_name].push_back(rays->second.value);
    }
  }

  void printSummary() const {
    std::printf("\nRenderer speed as a fraction of the bare Embree loop (median over repetitions, same process):\n");
    std::printf("%-24s %16s %16s %10s\n", "packet / tbb_threads", "bare Mrays/s", "renderer Mrays/s", "ratio");
    std::map<std::string, std::pair<double, std::string>> bestRenderer, bestBare;  // per thread count
    for (const auto& [args, byName] : results_) {
      auto bare = byName.find("BM_BareEmbree"), renderer = byName.find("BM_Renderer");
      double b = bare != byName.end() ? median(bare->second) : 0, r = renderer != byName.end() ? median(renderer->second) : 0;
      std::string threads = args.substr(args.find("tbb_threads"));
      if (r > bestRenderer[threads].first) bestRenderer[threads] = {r, args};
      if (b > bestBare[threads].first) bestBare[threads] = {b, args};
      if (b > 0 && r > 0)
        std::printf("%-24s %16.2f %16.2f %9.1f%%\n", args.c_str(), b * 1e-6, r * 1e-6, 100.0 * r / b);
      else
        std::printf("%-24s %16.2f %16.2f %10s\n", args.c_str(), b * 1e-6, r * 1e-6, "-");
    }
    for (const auto& [threads, best] : bestRenderer) {
      const auto& bare = bestBare[threads];
      if (best.first > 0 && bare.first > 0)
        std::printf("best, %s: renderer %s at %.2f Mrays/s = %.1f%% of the best bare loop (%s, %.2f Mrays/s)\n", threads.c_str(),
                    best.second.c_str(), best.first * 1e-6, 100.0 * best.first / bare.first, bare.second.c_str(), bare.first * 1e-6);
    }
  }

 private:
  static double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  }
  std::map<std::string, std::map<std::string, std::vector<double>>> results_;  // args -> function -> rays/s
};

}  // namespace

int main(int argc, char** argv) {
  // Frames take a tenth of a second or more: default to 2 s per benchmark (a later flag overrides).
  std::vector<char*> args(argv, argv + argc);
  std::string defaultMinTime = "--benchmark_min_time=2";
  args.insert(args.begin() + 1, defaultMinTime.data());
  argc = static_cast<int>(args.size());
  argv = args.data();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  validate();
  // Interleaved, bare then renderer for each configuration, so drift affects both alike.
  for (int threads : {1, 2}) {
    for (int packet : {4, 8, 16}) {
      for (auto [name, fn] : {std::pair{"BM_BareEmbree", &BM_BareEmbree}, std::pair{"BM_Renderer", &BM_Renderer}}) {
        benchmark::RegisterBenchmark(name, fn)
            ->Args({packet, threads})
            ->ArgNames({"packet", "tbb_threads"})
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
      }
    }
  }
  SummaryReporter reporter(isatty(STDOUT_FILENO) ? benchmark::ConsoleReporter::OO_Defaults : benchmark::ConsoleReporter::OO_Tabular);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.printSummary();
  benchmark::Shutdown();
  return 0;
}
