// camera_bench: what the film camera costs on one frame of scripts/blur_throw.hf (a hand and a held
// ball sweeping over a table) at 960x540, 16 samples, 2 TBB threads, all AOVs: the frame posed
// (Shot::prepareFrame) and traced (render::renderFrameInto with the shutter's cameras), per variant
// of the same shot:
//
//   BM_CameraFrame/variant:0   a pinhole, no shutter (the baseline)
//   BM_CameraFrame/variant:1   depth of field: CAMERA FSTOP 2.8, focused on LOOKAT
//   BM_CameraFrame/variant:2   motion blur: SHUTTER -0.25 0.25, 2 time steps (the script's own)
//   BM_CameraFrame/variant:3   motion blur with 3 time steps
//   BM_CameraFrame/variant:4   depth of field and motion blur (2 time steps)
//
// After the runs a summary prints each variant's median frame time (wall clock, and the process's CPU
// time, steadier on a shared machine) over the baseline's, all measured in this process
// (docs/benchmarks.md).
#include "mesh/embree_device.h"
#include "render/renderer.h"
#include "script/resolve.h"
#include "shot/frame_setup.h"
#include "shot/shot.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace hf;
using Clock = std::chrono::steady_clock;

constexpr const char* kScript = HF_SOURCE_DIR "/scripts/blur_throw.hf";
constexpr int kFrame = 4;  // mid-sweep
constexpr const char* kVariantNames[] = {"pinhole, no shutter", "depth of field (f/2.8)", "motion blur, 2 steps", "motion blur, 3 steps",
                                         "depth of field + motion blur"};
std::map<int, std::vector<double>> gFrameSeconds;  // per variant, every timed frame (wall clock)
std::map<int, std::vector<double>> gFrameCpu;      // the same frames' process CPU time (every thread's)
std::map<int, std::vector<double>> gPrepareCpu;    // of which prepareFrame's (posing, deforming, the BVH update)

// Process CPU time (all threads), seconds: steadier than the wall clock on a shared machine.
double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) * 1e-9;
}

// The shot of kScript changed to the variant.
struct Variant {
  script::SourceManager sources;
  script::Diagnostics diagnostics;
  script::Program program;
  mesh::EmbreeDevice device;
  std::unique_ptr<shot::Shot> shot;
  render::RenderSettings settings;
  explicit Variant(int variant) {
    program = script::loadScript(kScript, sources, diagnostics);
    if (diagnostics.hasErrors()) return;
    if (variant == 0 || variant == 1) program.shutter = script::Shutter{};
    if (variant == 3) program.shutter.steps = 3;
    if (variant == 1 || variant == 4) program.tracks[static_cast<std::size_t>(program.camera.fStop)].restValue = 2.8;
    shot = std::make_unique<shot::Shot>(program, device, diagnostics);
    shot::SettingsOverrides overrides;
    overrides.width = 960, overrides.height = 540;
    settings = shot::renderSettings(shot->program(), overrides);
  }
};

void BM_CameraFrame(benchmark::State& state) {
  const int variant = static_cast<int>(state.range(0));
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  Variant v(variant);
  if (v.diagnostics.hasErrors() || !v.shot) {
    state.SkipWithError("the script has errors");
    return;
  }
  render::Frame frame;
  v.settings.frameSeed = kFrame;
  double prepareCpu = 0;
  auto renderOne = [&] {
    const double c0 = processCpuSeconds();
    v.shot->prepareFrame(kFrame);
    prepareCpu = processCpuSeconds() - c0;
    render::renderFrameInto(frame, v.shot->scene(), v.shot->shutterCameras(kFrame), v.shot->lighting(), v.settings);
  };
  renderOne();  // warm-up: buffers allocated, TBB's workers started
  for (auto _ : state) {
    const Clock::time_point t0 = Clock::now();
    const double c0 = processCpuSeconds();
    renderOne();
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    gFrameCpu[variant].push_back(processCpuSeconds() - c0);
    gPrepareCpu[variant].push_back(prepareCpu);
    gFrameSeconds[variant].push_back(seconds);
    state.SetIterationTime(seconds);
  }
  state.SetLabel(kVariantNames[variant]);
}
BENCHMARK(BM_CameraFrame)->ArgName("variant")->DenseRange(0, 4)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (gFrameSeconds.count(0) == 0) return 0;
  const double baseline = median(gFrameSeconds[0]);
  std::printf("\ncamera_bench: %s frame %d at 960x540, 16 samples, 2 threads (prepareFrame + renderFrameInto), median of the runs\n", kScript,
              kFrame);
  const double baselineCpu = median(gFrameCpu[0]);
  for (const auto& [variant, seconds] : gFrameSeconds)
    std::printf("  %-30s wall %8.1f ms  %.2f x the pinhole   cpu %8.1f ms  %.2f x  (prepareFrame cpu %6.1f ms)\n", kVariantNames[variant],
                median(seconds) * 1000, median(seconds) / baseline, median(gFrameCpu[variant]) * 1000, median(gFrameCpu[variant]) / baselineCpu,
                median(gPrepareCpu[variant]) * 1000);
  return 0;
}
