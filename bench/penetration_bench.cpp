// penetration_bench: one frame of `handfactory check --contacts` on scripts/grasp_apple.hf, the
// penetration part only, measured both ways with Embree (grasp/penetration.h) against the old
// brute-force path (grasp::penetrations: the generalised winding number of every hand vertex in an
// object's bounds, over all the object's triangles), same frame, same process.
//
//   BM_TwoWay      what check --contacts now does per frame: the hand's skin and nails indices
//                  refitted (SurfaceIndex::update), then per object the skin's and the nails'
//                  vertices inside it (verticesInside) and its surface inside the skin and the
//                  nails (surfaceInside), and every object's surface inside every other
//   BM_BruteForce  what it did before: per object, grasp::makeSolid and grasp::penetrations of
//                  the skin's vertices (one way, no nails, no object against object)
// each at 1 and 2 TBB threads. The objects' indices are built once, outside the loop (the command
// rebuilds one only when the object moves).
//
// After the table, the program's own timed loops (the two interleaved, --rounds=N rounds, default
// 21): median and best, and the ratio two-way / brute force; with what each found. --frame=N picks
// the frame (default 199: the apple held, the deepest hand vertex of the shot). See
// docs/benchmarks.md.
#include "shot/shot.h"
#include "grasp/intersection.h"
#include "grasp/penetration.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace {

using namespace hf;
using Clock = std::chrono::steady_clock;

const char* const kScript = HF_SOURCE_DIR "/scripts/grasp_apple.hf";
int gFrame = 199;  // --frame

// The shot at the frame, with the objects' indices and the hand's (built once; refitted per run).
struct Fixture {
  std::unique_ptr<shot::LoadedShot> loaded;
  std::vector<std::unique_ptr<grasp::SurfaceIndex>> objects;
  std::unique_ptr<grasp::SurfaceIndex> skin, nails;
  shot::Shot::HandView hand{};

  Fixture() : loaded(shot::loadShot(kScript)) {
    if (!loaded->shot || loaded->diagnostics.hasErrors()) {
      std::fputs(loaded->diagnostics.format(loaded->sources).c_str(), stderr);
      std::exit(1);
    }
    shot::Shot& shot = *loaded->shot;
    shot.prepareFrame(gFrame);
    for (std::size_t o = 0; o < shot.objectModels().size(); ++o) {
      const grasp::Solid solid = grasp::makeSolid(shot.objectModels()[o], shot.objectTransforms()[o]);
      objects.push_back(std::make_unique<grasp::SurfaceIndex>(loaded->device, solid.positions, solid.indices));
    }
    hand = shot.hands().at(0);
    skin = std::make_unique<grasp::SurfaceIndex>(loaded->device, std::vector<Vec3f>(hand.positions.begin(), hand.positions.end()),
                                                 hand.model->skin.indices, true);
    nails = std::make_unique<grasp::SurfaceIndex>(loaded->device, std::vector<Vec3f>(hand.nails.begin(), hand.nails.end()), hand.model->nails.indices,
                                                  true);
  }
};
Fixture& fixture() {
  static Fixture* f = new Fixture;
  return *f;
}

// What a run found: the deepest hand vertex in an object, and (two-way) the deepest object point
// in the hand and in another object; metres.
struct Found {
  float vertexDepth = 0, surfaceDepth = 0, objectDepth = 0;
};

Found twoWay() {
  Fixture& f = fixture();
  Found found;
  f.skin->update(f.hand.positions);
  f.nails->update(f.hand.nails);
  for (const auto& object : f.objects) {
    for (const grasp::SurfaceIndex* surface : {f.skin.get(), f.nails.get()}) {
      for (const grasp::VertexDepth& v : grasp::verticesInside(*object, surface->positions())) found.vertexDepth = std::max(found.vertexDepth, v.depth);
      found.surfaceDepth = std::max(found.surfaceDepth, grasp::surfaceInside(*object, *surface).depth);
    }
    for (const auto& other : f.objects)
      if (other != object) found.objectDepth = std::max(found.objectDepth, grasp::surfaceInside(*object, *other).depth);
  }
  return found;
}

Found bruteForce() {
  Fixture& f = fixture();
  Found found;
  const shot::Shot& shot = *f.loaded->shot;
  for (std::size_t o = 0; o < shot.objectModels().size(); ++o) {
    const grasp::Solid solid = grasp::makeSolid(shot.objectModels()[o], shot.objectTransforms()[o]);
    for (const grasp::Penetration& p : grasp::penetrations(solid, f.hand.positions)) found.vertexDepth = std::max(found.vertexDepth, p.depth);
  }
  return found;
}

void runTimed(benchmark::State& state, Found (*measure)()) {
  fixture();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(measure());
}
void BM_TwoWay(benchmark::State& state) { runTimed(state, &twoWay); }
void BM_BruteForce(benchmark::State& state) { runTimed(state, &bruteForce); }
BENCHMARK(BM_TwoWay)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BruteForce)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

double secondsOf(Found (*measure)(), Found& found) {
  const auto start = Clock::now();
  found = measure();
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void printRatios(int rounds) {
  std::printf("\nscripts/grasp_apple.hf frame %d. Own timed loops: both once per round, %d rounds interleaved; median and best:\n", gFrame, rounds);
  std::printf("%-8s %14s %12s %14s %12s %16s %16s\n", "threads", "two-way med ms", "best ms", "brute med ms", "best ms", "ratio (median)", "ratio (best)");
  Found two, brute;
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    std::vector<double> a, b;
    secondsOf(&twoWay, two);  // warm-up
    for (int r = 0; r < rounds; ++r) {
      a.push_back(secondsOf(&twoWay, two));
      b.push_back(secondsOf(&bruteForce, brute));
    }
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    const double ma = a[a.size() / 2], mb = b[b.size() / 2];
    std::printf("%-8d %14.3f %12.3f %14.3f %12.3f %16.3f %16.3f\n", threads, 1e3 * ma, 1e3 * a.front(), 1e3 * mb, 1e3 * b.front(), ma / mb,
                a.front() / b.front());
  }
  std::printf("(ratio: two-way time / brute-force time; below 1, the two-way measurement is the faster)\n");
  std::printf("found: two-way: deepest hand vertex %.3f mm, deepest object point in the hand %.3f mm, in another object %.3f mm;\n"
              "       brute force: deepest hand vertex %.3f mm\n",
              two.vertexDepth * 1e3, two.surfaceDepth * 1e3, two.objectDepth * 1e3, brute.vertexDepth * 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  // --rounds=N and --frame=N are ours; everything else goes to Google Benchmark.
  int rounds = 21;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (i > 0 && std::strncmp(argv[i], "--rounds=", 9) == 0) {
      rounds = std::max(1, std::atoi(argv[i] + 9));
      continue;
    }
    if (i > 0 && std::strncmp(argv[i], "--frame=", 8) == 0) {
      gFrame = std::atoi(argv[i] + 8);
      continue;
    }
    args.push_back(argv[i]);
  }
  argc = static_cast<int>(args.size());
  args.push_back(nullptr);
  argv = args.data();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  std::fprintf(stderr, "penetration_bench: loading %s and solving its AUTO_* (a few seconds)...\n", kScript);
  fixture();
  benchmark::RunSpecifiedBenchmarks();
  printRatios(rounds);
  benchmark::Shutdown();
  return 0;
}
