// grasp_bench: what REACH plus GRASP cost per grasp, against one JLD deform of the same hand.
//
// The scene: the default right hand at DETAIL 6 (the golden scripts' level), a 3 cm sphere in front
// of it, `REACH RIGHT MIDDLE_PAD1 1 BALL APPROACH 0 -1 0 STANDOFF 12` and `GRASP RIGHT BALL 1` (the
// recipe of docs/grasping.md, "GRASP"). The solves run inside the shot's construction, so the solve
// time is measured as the difference between building the shot with them and without them (the same
// script less those two lines: the hand built and bound, the scene made, alike), in interleaved
// rounds. The deform is the shot's own per-frame deformation of that hand (Shot::prepareFrame's
// `deform` phase: the JLD pose and deformation, the contacts, the volume restoring, the normals).
//
//   BM_ShotWithout      loadShot without REACH and GRASP
//   BM_ShotWithGrasp    loadShot with them
//   BM_FrameDeform      the deform phase of prepareFrame on the grasped frame
// then a summary: the REACH + GRASP time, the deform time and their ratio, medians over the rounds
// (--ratio_rounds=N, default 5). See docs/benchmarks.md.
#include "shot/shot.h"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace {

const char* kScene = "HAND RIGHT DEFAULT DETAIL 6\nOBJECT BALL SPHERE 0.03 AT -0.2 1.0 0.35\n";
const char* kSolves = "REACH RIGHT MIDDLE_PAD1 1 BALL APPROACH 0 -1 0 STANDOFF 12\nGRASP RIGHT BALL 1\n";

std::string writeScript(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / ("grasp_bench_" + name + ".hf");
  std::ofstream(path) << text;
  return path.string();
}

const std::string& scriptWithout() {
  static const std::string path = writeScript("without", std::string(kScene) + "SHOULDER RIGHT FLEXION 1 1 1 40\n");
  return path;
}
const std::string& scriptWith() {
  static const std::string path = writeScript("with", std::string(kScene) + kSolves);
  return path;
}

double secondsToLoad(const std::string& script) {
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<hf::shot::LoadedShot> loaded = hf::shot::loadShot(script);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!loaded->shot || loaded->diagnostics.hasErrors()) {
    std::fprintf(stderr, "grasp_bench: %s\n", loaded->diagnostics.format(loaded->sources).c_str());
    std::exit(1);
  }
  return seconds;
}

double deformSeconds(hf::shot::Shot& shot) {
  hf::shot::FrameTimings timings;
  shot.prepareFrame(24, &timings);
  return timings.deform;
}

void BM_ShotWithout(benchmark::State& state) {
  for (auto _ : state) state.SetIterationTime(secondsToLoad(scriptWithout()));
}
BENCHMARK(BM_ShotWithout)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_ShotWithGrasp(benchmark::State& state) {
  for (auto _ : state) state.SetIterationTime(secondsToLoad(scriptWith()));
}
BENCHMARK(BM_ShotWithGrasp)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_FrameDeform(benchmark::State& state) {
  std::unique_ptr<hf::shot::LoadedShot> loaded = hf::shot::loadShot(scriptWith());
  for (auto _ : state) state.SetIterationTime(deformSeconds(*loaded->shot));
}
BENCHMARK(BM_FrameDeform)->UseManualTime()->Unit(benchmark::kMicrosecond);

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int rounds = 5;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strncmp(argv[i], "--ratio_rounds=", 15) == 0) {
      rounds = std::max(1, std::atoi(argv[i] + 15));
      continue;
    }
    args.push_back(argv[i]);
  }
  int count = static_cast<int>(args.size());
  benchmark::Initialize(&count, args.data());
  benchmark::RunSpecifiedBenchmarks();
  // Interleaved rounds: without, with, then 20 deforms of the grasped frame.
  std::vector<double> solve, deform;
  std::unique_ptr<hf::shot::LoadedShot> grasped = hf::shot::loadShot(scriptWith());
  for (int r = 0; r < rounds; ++r) {
    const double without = secondsToLoad(scriptWithout());
    const double with = secondsToLoad(scriptWith());
    solve.push_back(with - without);
    for (int i = 0; i < 20; ++i) deform.push_back(deformSeconds(*grasped->shot));
  }
  const double s = median(solve), d = median(deform);
  std::printf("\nREACH + GRASP per grasp: %.1f ms; one JLD deform of the hand (the shot's frame): %.3f ms; ratio %.0f (medians of %d rounds)\n",
              s * 1e3, d * 1e3, s / d, rounds);
  return 0;
}
