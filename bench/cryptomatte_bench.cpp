// cryptomatte_bench: what `--aov crypto` costs. One frame of scripts/grasp_apple.hf (the hand
// carrying the apple, frame 150) at 1920x1080 with the script's samples on 2 threads, rendered
// (render::renderFrameInto) and written as an EXR (image::writeFrames), with the default AOVs
// (Z, N, P, albedo, id) and with the same plus Cryptomatte's three layers (36 float channels),
// alternately, 5 times each. Counters: the fastest trace + shade and write of each in ms, the EXR
// sizes; after the table, the ratios crypto / without for each and for the whole frame. --resolution=WxH and --threads=T change the frame and the thread count.
#include "shot/frame_setup.h"
#include "shot/shot.h"
#include "image/image_io.h"
#include "mesh/embree_device.h"
#include "render/frame.h"
#include "render/renderer.h"
#include "script/diagnostics.h"
#include "script/program.h"
#include "script/resolve.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <algorithm>
#include <memory>
#include <string>

namespace {

using namespace hf;
using Clock = std::chrono::steady_clock;

const char* const kScript = HF_SOURCE_DIR "/scripts/grasp_apple.hf";
constexpr int kFrame = 150;
int gWidth = 1920, gHeight = 1080, gThreads = 2;

double seconds(Clock::time_point from, Clock::time_point to) { return std::chrono::duration<double>(to - from).count(); }

struct Measured {
  double trace = 1e30, write = 1e30;  // seconds per frame, the fastest of the iterations
};
Measured gOff, gOn;

// Each iteration renders and writes the frame without and then with Cryptomatte, so that both see
// the same machine (the fastest of each is kept: other processes only ever add time).
void BM_CryptoCost(benchmark::State& state) {
  script::SourceManager sources;
  script::Diagnostics diagnostics;
  const script::Program program = script::loadScript(kScript, sources, diagnostics);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(gThreads));
  mesh::EmbreeDevice device(("threads=" + std::to_string(gThreads)).c_str());
  shot::Shot shot(program, device, diagnostics);
  if (diagnostics.hasErrors()) {
    std::fputs(diagnostics.format(sources).c_str(), stderr);
    state.SkipWithError("the shot has errors");
    return;
  }
  image::setWriterThreads(gThreads);
  shot.prepareFrame(kFrame);
  const render::Camera camera = shot.cameraAt(kFrame);
  const std::filesystem::path path = std::filesystem::temp_directory_path() / ("cryptomatte_bench." + std::to_string(getpid()) + ".exr");
  struct Variant {
    render::RenderSettings settings;
    image::FrameInfo info;
    render::Frame frame;
    Measured* best;
    double exrBytes = 0;
  };
  Variant variants[2];
  for (int crypto = 0; crypto < 2; ++crypto) {
    shot::SettingsOverrides overrides;
    overrides.width = gWidth;
    overrides.height = gHeight;
    overrides.aovs = render::kAovAll | (crypto ? render::kAovCryptomatte : 0u);
    Variant& v = variants[crypto];
    v.settings = shot::renderSettings(program, overrides);
    v.settings.frameSeed = kFrame;
    v.info = shot::frameInfo(shot, camera, v.settings, kFrame, kScript);
    v.best = crypto ? &gOn : &gOff;
    render::renderFrameInto(v.frame, shot.scene(), camera, shot.lighting(), v.settings);  // warm-up: buffers touched
  }
  for (auto _ : state) {
    double total = 0;
    for (Variant& v : variants) {
      const Clock::time_point t0 = Clock::now();
      render::renderFrameInto(v.frame, shot.scene(), camera, shot.lighting(), v.settings);
      const Clock::time_point t1 = Clock::now();
      image::writeFrames(v.frame, {{path, image::Format::Exr}}, v.info);
      const Clock::time_point t2 = Clock::now();
      v.best->trace = std::min(v.best->trace, seconds(t0, t1));
      v.best->write = std::min(v.best->write, seconds(t1, t2));
      v.exrBytes = static_cast<double>(std::filesystem::file_size(path));
      total += seconds(t0, t2);
    }
    state.SetIterationTime(total);
  }
  state.counters["off_trace_ms"] = 1e3 * gOff.trace;
  state.counters["off_write_ms"] = 1e3 * gOff.write;
  state.counters["on_trace_ms"] = 1e3 * gOn.trace;
  state.counters["on_write_ms"] = 1e3 * gOn.write;
  state.counters["off_exr_MB"] = variants[0].exrBytes / 1e6;
  state.counters["on_exr_MB"] = variants[1].exrBytes / 1e6;
  std::filesystem::remove(path);
}
BENCHMARK(BM_CryptoCost)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::sscanf(argv[i], "--resolution=%dx%d", &gWidth, &gHeight) == 2) argv[i][0] = '\0';
    else if (std::sscanf(argv[i], "--threads=%d", &gThreads) == 1) argv[i][0] = '\0';
  }
  int kept = 0;
  for (int i = 0; i < argc; ++i)
    if (argv[i][0] != '\0') argv[kept++] = argv[i];
  argc = kept;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  if (gOn.trace < 1e30) {
    std::printf("\n%dx%d, %d threads, grasp_apple.hf frame %d, fastest of 5: crypto / without\n", gWidth, gHeight, gThreads, kFrame);
    std::printf("  trace + shade  %.3f  (%.1f ms / %.1f ms)\n", gOn.trace / gOff.trace, 1e3 * gOn.trace, 1e3 * gOff.trace);
    std::printf("  EXR write      %.3f  (%.1f ms / %.1f ms)\n", gOn.write / gOff.write, 1e3 * gOn.write, 1e3 * gOff.write);
    std::printf("  frame          %.3f\n", (gOn.trace + gOn.write) / (gOff.trace + gOff.write));
  }
  return 0;
}
