// render_bench: how close the renderer comes to the bare Embree "speed limit" on the same work.
//
//   BM_BareEmbree/packet:N/tbb_threads:T  a minimal loop over the same RTCScene: same 1920x1080 image,
//                                         same TBB tiles (16x16, simple_partitioner), same camera rays
//                                         (the renderer's jitter, not pixel centres: hf::render::sampleHash
//                                         at sample 0, frame 0), same 4 x N/4 pixel block per packet,
//                                         rtcIntersectN (COHERENT context) for the primaries, then one
//                                         rtcOccludedN toward the light for every hit (default context,
//                                         as the renderer: see bareTile), colour = N.L from the geometric
//                                         normal into a float RGBA buffer. Nothing else.
//   BM_Renderer/packet:N/tbb_threads:T    hf::render::renderFrameInto on the same scene (1 sample/pixel,
//                                         one sun light), reusing its Frame across iterations.
//
// Both report rays/s (primary + shadow rays per wall-clock second) and rays/cpu_s (per second of
// process CPU time). After all benchmarks ran, a summary prints renderer / bare ratios per packet
// width and thread count, all measured in this process. Thread counts are set with
// tbb::global_control (max_allowed_parallelism). See docs/benchmarks.md.
#include "mesh/mesh.h"
#include "mesh/embree_device.h"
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
#include <ctime>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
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
// shallow enough (normals within 32 degrees of +Z, the light 27 degrees off it) that every visible
// point faces the light: the renderer then casts exactly one shadow ray per hit, as the bare loop
// does, and nothing is in shadow (validate() checks it).

constexpr int kGridX = 224, kGridY = 112;
constexpr float kHalfX = 1.8f, kHalfY = 1.05f;

float bumpHeight(float x, float y) { return 0.012f * std::sin(20.0f * x) * std::cos(20.0f * y) + 0.004f * std::sin(53.0f * x + 1.0f) * std::sin(47.0f * y); }

Vec3f bumpNormal(float x, float y) {
  float dx = 0.24f * std::cos(20.0f * x) * std::cos(20.0f * y) + 0.212f * std::cos(53.0f * x + 1.0f) * std::sin(47.0f * y);
  float dy = -0.24f * std::sin(20.0f * x) * std::sin(20.0f * y) + 0.188f * std::sin(53.0f * x + 1.0f) * std::cos(47.0f * y);
  return Vec3f(-dx, -dy, 1.0f).normalized();
}

hf::mesh::Model makeBumpyGrid() {
  hf::mesh::TriangleMesh mesh;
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
  hf::mesh::Model model;
  model.meshes.push_back(std::move(mesh));
  return model;
}

struct BenchScene {
  hf::mesh::EmbreeDevice device;
  hf::render::Scene scene{device};
  hf::render::Camera camera;
  hf::render::Lighting lighting;  // one sun, the constant ambient, no occlusion rays
  std::size_t triangles = 0;
  std::size_t hits = 0;         // primary rays that hit (= shadow rays of the bare loop)
  std::size_t rendererLit = 0;  // renderer pixels brighter than ambient (a lower bound on its shadow rays)

  BenchScene() {
    hf::mesh::Model model = makeBumpyGrid();
    triangles = model.meshes[0].triangleCount();
    int prototype = scene.addPrototype(model);
    scene.addInstance(prototype, hf::Mat44f(), std::nullopt, 1);
    scene.commit();
    camera.eye = Vec3f(0, 0, 2.5f);
    camera.lookAt = Vec3f(0, 0, 0);
    camera.up = Vec3f(0, 1, 0);
    camera.fovDegrees = 40;
    hf::render::Light light;
    light.type = hf::render::LightType::Sun;
    light.direction = -Vec3f(0.3f, 0.4f, 1.0f).normalized();
    light.intensity = hf::Color3f(3.0f);
    lighting.lights.push_back(light);
    lighting.occlusionRadius = 0;  // the bare loop casts no occlusion rays either,
    lighting.ambient = hf::Color3f(0.0f);  // and adds no ambient light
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
  RTCIntersectContext shadowContext;
  rtcInitIntersectContext(&shadowContext);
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
        // Inactive lanes harmless, as the renderer keeps them (Embree's kernels read them too).
        shadowValid[lane] = 0;
        shadow.org_x[lane] = shadow.org_y[lane] = shadow.org_z[lane] = 0.0f;
        shadow.dir_x[lane] = shadow.dir_y[lane] = 0.0f;
        shadow.dir_z[lane] = 1.0f;
        shadow.tnear[lane] = 0.0f;
        shadow.tfar[lane] = -kInfinity;
        shadow.time[lane] = 0.0f;
        shadow.mask[lane] = 0;
        shadow.id[lane] = static_cast<unsigned>(lane);
        shadow.flags[lane] = 0;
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
        shadow.tfar[lane] = kInfinity;
        shadow.mask[lane] = 0xFFFFFFFFu;
        shadowValid[lane] = -1;
      }
      // Like the renderer: shadow rays use a default (incoherent) context. With the COHERENT flag,
      // Debian's Embree 3.13.5 never returns from rtcOccluded16 on this AVX-512 machine.
      Packet<N>::occluded(shadowValid, scene, &shadowContext, &shadow);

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

double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

template <typename Body>
void timeFrames(benchmark::State& state, Body&& body) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(1)));
  body();  // warm-up: page in buffers, start the TBB workers
  auto start = std::chrono::steady_clock::now();
  double cpuStart = processCpuSeconds();
  for (auto _ : state) {
    body();
    benchmark::ClobberMemory();
  }
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double cpuSeconds = processCpuSeconds() - cpuStart;
  double rays = raysPerFrame() * static_cast<double>(state.iterations());
  state.counters["rays/s"] = rays / seconds;           // wall clock: the figure that matters
  state.counters["rays/cpu_s"] = rays / cpuSeconds;    // per CPU second of the whole process (TBB workers included)
}

void BM_BareEmbree(benchmark::State& state) {
  const BenchScene& s = benchScene();
  PinholeCamera camera(s.camera);
  Vec3f toLight = -s.lighting.lights[0].direction.normalized();
  std::vector<float> rgba(static_cast<std::size_t>(kWidth) * kHeight * 4);
  int packetWidth = static_cast<int>(state.range(0));
  timeFrames(state, [&] { bareFrame(packetWidth, s.scene.handle(), camera, toLight, rgba.data()); });
  benchmark::DoNotOptimize(rgba.data());
}

void BM_Renderer(benchmark::State& state) {
  const BenchScene& s = benchScene();
  hf::render::RenderSettings settings = renderSettings(static_cast<int>(state.range(0)));
  hf::render::Frame frame;
  timeFrames(state, [&] { hf::render::renderFrameInto(frame, s.scene, s.camera, s.lighting, settings); });
  benchmark::DoNotOptimize(frame.pixels.data());
}


// Checks that both loops trace the same rays (same hits, same pixel coverage) and fills the counts.
void validate() {
  BenchScene& s = benchScene();
  PinholeCamera camera(s.camera);
  Vec3f toLight = -s.lighting.lights[0].direction.normalized();
  std::vector<float> rgba(static_cast<std::size_t>(kWidth) * kHeight * 4);
  bareFrame(8, s.scene.handle(), camera, toLight, rgba.data());
  hf::render::Frame frame = hf::render::renderFrame(s.scene, s.camera, s.lighting, renderSettings(8));
  hf::render::Lighting ambientOnly = s.lighting;
  ambientOnly.lights.clear();
  const hf::render::Frame unlit = hf::render::renderFrame(s.scene, s.camera, ambientOnly, renderSettings(8));
  std::size_t mismatched = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      bool bareHit = rgba[(static_cast<std::size_t>(y) * kWidth + x) * 4 + 3] > 0;
      bool rendererHit = frame.at(x, y, 3) > 0;
      s.hits += bareHit;
      s.rendererLit += rendererHit && frame.at(x, y, 0) > unlit.at(x, y, 0) * 1.001f;
      mismatched += bareHit != rendererHit;
    }
  benchmark::AddCustomContext("scene", std::to_string(s.triangles) + " triangles, " + std::to_string(kWidth) + "x" + std::to_string(kHeight) + ", 1 spp, 1 sun light");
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
      Samples& samples = results_[run.run_name.args][run.run_name.function_name];
      if (auto wall = run.counters.find("rays/s"); wall != run.counters.end()) samples.wall.push_back(wall->second.value);
      if (auto cpu = run.counters.find("rays/cpu_s"); cpu != run.counters.end()) samples.cpu.push_back(cpu->second.value);
    }
  }

  // Renderer / bare ratios of rays/s. "best" compares the fastest repetition of each (the least
  // disturbed by other processes, so the better estimate on a shared machine); "median" the
  // medians; "cpu" the medians of rays per process-CPU-second (immune to time-slicing with other
  // processes; at 2 threads it also counts TBB workers spinning while they wait for work).
  void printSummary() const {
    std::printf("\nRenderer rays/s as a fraction of the bare Embree loop's, same scene, same process:\n");
    std::printf("%-24s %11s %11s %7s %7s %7s\n", "packet / tbb_threads", "bare Mray/s", "rend Mray/s", "best", "median", "cpu");
    std::map<std::string, std::pair<double, std::string>> fastestRenderer, fastestBare;  // per thread count
    for (const auto& [args, byName] : results_) {
      auto bare = byName.find("BM_BareEmbree");
      if (bare == byName.end() || bare->second.wall.empty()) continue;
      std::string threads = args.substr(args.find("tbb_threads"));
      const Samples& b = bare->second;
      if (best(b.wall) > fastestBare[threads].first) fastestBare[threads] = {best(b.wall), args};
      for (const char* name : {"BM_Renderer"}) {
        auto it = byName.find(name);
        if (it == byName.end() || it->second.wall.empty()) continue;
        const Samples& r = it->second;
        std::printf("%-24s %11.2f %11.2f %6.1f%% %6.1f%% %6.1f%%%s\n", args.c_str(), best(b.wall) * 1e-6, best(r.wall) * 1e-6,
                    100.0 * best(r.wall) / best(b.wall), 100.0 * median(r.wall) / median(b.wall), 100.0 * median(r.cpu) / median(b.cpu),
                    "");
        if (std::string(name) == "BM_Renderer" && best(r.wall) > fastestRenderer[threads].first) fastestRenderer[threads] = {best(r.wall), args};
      }
    }
    for (const auto& [threads, renderer] : fastestRenderer) {
      const auto& bare = fastestBare.at(threads);
      std::printf("%s: fastest renderer (%s) %.2f Mrays/s = %.1f%% of the fastest bare loop (%s) %.2f Mrays/s\n", threads.c_str(),
                  renderer.second.c_str(), renderer.first * 1e-6, 100.0 * renderer.first / bare.first, bare.second.c_str(), bare.first * 1e-6);
    }
  }

 private:
  struct Samples {
    std::vector<double> wall, cpu;  // rays/s and rays/cpu_s, one per repetition
  };
  static double best(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }
  static double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  }
  // "packet:16/tbb_threads:2" sorts after "packet:4/...": order by the numbers.
  struct ByNumbers {
    static std::pair<long, long> key(const std::string& args) {
      auto number = [&](const char* name) {
        auto at = args.find(name);
        return at == std::string::npos ? 0L : std::strtol(args.c_str() + at + std::strlen(name), nullptr, 10);
      };
      return {number("packet:"), number("tbb_threads:")};
    }
    bool operator()(const std::string& a, const std::string& b) const { return std::pair(key(a), a) < std::pair(key(b), b); }
  };
  std::map<std::string, std::map<std::string, Samples>, ByNumbers> results_;  // args -> function -> samples
};

}  // namespace

int main(int argc, char** argv) {
  // Defaults for a shared, noisy machine (flags given on the command line come later and win):
  // several short repetitions, randomly interleaved across benchmarks, so that a burst of other
  // load hits bare loop and renderer alike; the summary uses the fastest repetition of each.
  std::vector<char*> args(argv, argv + argc);
  std::string defaults[] = {"--benchmark_min_time=0.5", "--benchmark_repetitions=5", "--benchmark_enable_random_interleaving=true"};
  for (std::string& flag : defaults) args.insert(args.begin() + 1, flag.data());
  argc = static_cast<int>(args.size());
  args.push_back(nullptr);  // argv[argc]
  argv = args.data();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  validate();
  // Bare loop then renderer for each configuration.
  for (int threads : {1, 2}) {
    for (int packet : {4, 8, 16}) {
      std::vector<std::pair<const char*, void (*)(benchmark::State&)>> benchmarks = {{"BM_BareEmbree", &BM_BareEmbree}, {"BM_Renderer", &BM_Renderer}};
      for (auto [name, fn] : benchmarks) {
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
