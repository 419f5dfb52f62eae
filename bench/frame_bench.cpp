// frame_bench: one production frame of scripts/grasp_apple.hf, end to end, as `handfactory render`
// makes it: 1920x1080, the script's own SAMPLES, the default AOVs (Z, N, P, albedo: the CLI's
// --aov default), an EXR and a PNG written. Per frame it
// times the phases
//   timeline + FK     shot::Shot::prepareFrame: the pose sampled from the timeline, forward kinematics,
//                     the held apple's transform from its joint
//   deform            shot::Shot::prepareFrame: JLD pose job + deformation + recomputed normals of skin
//                     and nails, copied into the scene (Scene::updateDeformableMesh)
//   BVH update        shot::Shot::prepareFrame: Scene::setInstanceTransform + Scene::commit (Embree's
//                     refit of the hand meshes and rebuild of the top level)
//   trace + shade     render::renderFrameInto
//   write             image::writeFrames: the EXR and the PNG, side by side at 2 threads, into
//                     a temporary directory
// at 1 and 2 threads (tbb::global_control, Embree's "threads=T" and image::setWriterThreads, as
// `render --threads T` sets them). The benchmark time is the whole frame (manual time: the sum of the phases).
//
// After the table, a summary: the phase split, "everything but tracing and shading" as a share
// of the frame (goal < 5%), the 2-thread / 1-thread speed-up (goal >= 1.8), and the process's peak
// resident set size. --frames=A,B,... sets the frames the iterations cycle through (default
// 150,156: the hand carrying the apple, so that every phase has work and the pose changes from one
// iteration to the next). BM_WriteFrame times the writing alone (the EXR and the PNG together and
// each apart, wall and CPU). See docs/benchmarks.md.
#include "app/frame_writer.h"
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
#include <sys/resource.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace {

using namespace hf;
using Clock = std::chrono::steady_clock;

constexpr int kWidth = 1920, kHeight = 1080;
const char* const kScript = HF_SOURCE_DIR "/scripts/grasp_apple.hf";
std::vector<int> gFrames = {150, 156};  // --frames

// The script, loaded once (every run builds its own device and Shot from it).
struct Loaded {
  script::SourceManager sources;
  script::Diagnostics diagnostics;
  script::Program program;
};
Loaded& loaded() {
  static Loaded* l = [] {
    auto* out = new Loaded;
    out->program = script::loadScript(kScript, out->sources, out->diagnostics);
    if (out->diagnostics.hasErrors()) {
      std::fputs(out->diagnostics.format(out->sources).c_str(), stderr);
      std::exit(1);
    }
    return out;
  }();
  return *l;
}

// Where the frames are written (removed at exit).
const std::filesystem::path& outputDir() {
  static const std::filesystem::path dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "frame_bench.XXXXXX").string();
    if (!mkdtemp(pattern.data())) {
      std::perror("frame_bench: mkdtemp");
      std::exit(1);
    }
    return std::filesystem::path(pattern);
  }();
  return dir;
}

double seconds(Clock::time_point from, Clock::time_point to) { return std::chrono::duration<double>(to - from).count(); }

// CPU seconds of the whole process (every thread: TBB's, Embree's, OpenEXR's pool).
double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// One frame's phases, seconds of wall clock; and of process CPU time for the last three.
struct Phases {
  double timelineAndFk = 0, deform = 0, bvhUpdate = 0, trace = 0, write = 0;
  double traceCpu = 0, writeCpu = 0;
  double total() const { return timelineAndFk + deform + bvhUpdate + trace + write; }
  Phases& operator+=(const Phases& o) {
    timelineAndFk += o.timelineAndFk;
    deform += o.deform;
    bvhUpdate += o.bvhUpdate;
    trace += o.trace;
    write += o.write;
    traceCpu += o.traceCpu;
    writeCpu += o.writeCpu;
    return *this;
  }
};

// The counters, in table order: name, member.
const std::pair<const char*, double Phases::*> kPhaseCounters[] = {
    {"timeline+fk", &Phases::timelineAndFk}, {"deform", &Phases::deform}, {"bvh", &Phases::bvhUpdate},
    {"trace", &Phases::trace},               {"write", &Phases::write},
};
// CPU time / wall time of a phase: how many cores it kept busy on average.
const std::pair<const char*, std::pair<double Phases::*, double Phases::*>> kCpuCounters[] = {
    {"trace", {&Phases::traceCpu, &Phases::trace}}, {"write", {&Phases::writeCpu, &Phases::write}}};

std::size_t gTriangles = 0;  // of the hand meshes and objects, for the context line
// The process's first frame (the first run's warm-up): what a one-frame `handfactory render` pays
// on top, as OpenImageIO loads its format plugins and every buffer is touched for the first time.
std::optional<std::pair<int, Phases>> gColdFrame;  // threads, phases

// What both benchmarks render with, as runRender builds it for `render scripts/grasp_apple.hf
// --resolution 1920x1080 --threads T`: the thread limit, a device of its own, the shot, settings.
struct Production {
  tbb::global_control limit;
  mesh::EmbreeDevice device;
  script::Diagnostics diagnostics;
  shot::Shot shot;
  render::RenderSettings settings;
  explicit Production(int threads)
      : limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads)),
        device(("threads=" + std::to_string(threads)).c_str()),
        shot(loaded().program, device, diagnostics) {
    image::setWriterThreads(threads);
    shot::SettingsOverrides overrides;
    overrides.width = kWidth;
    overrides.height = kHeight;
    settings = shot::renderSettings(loaded().program, overrides);
    if (gTriangles == 0) {  // for the summary's context line
      for (const shot::Shot::HandView& hand : shot.hands())
        if (hand.model) gTriangles += hand.model->skin.triangleCount() + hand.model->nails.triangleCount();
      for (const mesh::Model& m : shot.objectModels())
        for (const mesh::TriangleMesh& mesh : m.meshes) gTriangles += mesh.triangleCount();
    }
  }
  // False (the benchmark skipped, the errors printed) when the shot did not load.
  bool ok(benchmark::State& state) const {
    if (!diagnostics.hasErrors()) return true;
    std::fputs(diagnostics.format(loaded().sources).c_str(), stderr);
    state.SkipWithError("the shot has errors");
    return false;
  }
};

// Argument: the thread count.
void BM_ProductionFrame(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  Production production(threads);
  if (!production.ok(state)) return;
  shot::Shot& shot = production.shot;
  render::RenderSettings& settings = production.settings;
  const std::filesystem::path exrPath = outputDir() / "frame.exr", pngPath = outputDir() / "frame.png";
  render::Frame frame;

  auto renderOne = [&](int frameNumber) {
    Phases p;
    shot::FrameTimings prepared;
    settings.frameSeed = static_cast<std::uint32_t>(frameNumber);
    shot.prepareFrame(frameNumber, &prepared);
    p.timelineAndFk = prepared.timelineAndFk;
    p.deform = prepared.deform;
    p.bvhUpdate = prepared.bvhUpdate;
    const double c0 = processCpuSeconds();
    Clock::time_point t0 = Clock::now();
    const render::Camera camera = shot.cameraAt(frameNumber);  // a few spline evaluations
    render::renderFrameInto(frame, shot.scene(), camera, shot.lighting(), settings);
    Clock::time_point t1 = Clock::now();
    const double c1 = processCpuSeconds();
    const image::FrameInfo info = shot::frameInfo(shot, camera, settings, frameNumber, kScript);
    image::writeFrames(frame, {{exrPath, image::Format::Exr}, {pngPath, image::Format::Png}}, info);
    Clock::time_point t2 = Clock::now();
    const double c2 = processCpuSeconds();
    p.traceCpu = c1 - c0;
    p.writeCpu = c2 - c1;
    p.trace = seconds(t0, t1);
    p.write = seconds(t1, t2);
    return p;
  };

  // Warm-up, untimed: the frame buffer allocated, pages touched, TBB's workers started. The last
  // frame of the cycle, so that the first timed frame poses the hand anew.
  const Phases warmUp = renderOne(gFrames.back());
  if (!gColdFrame) gColdFrame.emplace(threads, warmUp);

  Phases sum;
  std::size_t i = 0;
  for (auto _ : state) {
    Phases p = renderOne(gFrames[i++ % gFrames.size()]);
    state.SetIterationTime(p.total());
    sum += p;
  }
  const double n = static_cast<double>(state.iterations());
  const double total = sum.total();
  for (auto [name, member] : kPhaseCounters) {
    state.counters[std::string(name) + "_ms"] = 1e3 * (sum.*member) / n;
    state.counters[std::string(name) + "_%"] = 100.0 * (sum.*member) / total;
  }
  state.counters["frame_ms"] = 1e3 * total / n;
  for (auto [name, members] : kCpuCounters) state.counters[std::string(name) + "_cores"] = (sum.*members.first) / (sum.*members.second);
}

// The same frames as `handfactory render` makes a sequence: frame N's files are written on the
// FrameWriter's thread while frame N + 1 is posed and traced. Per frame, on the render thread:
// prepareFrame, tracing + shading, and the hand-over to the writer (which waits while the previous
// frame is still being written). The benchmark time is the sequence's wall time per frame,
// including the last frame's write.
// Second argument: 1 writes on the FrameWriter's thread, as the CLI does; 0 writes in line, for
// comparison (is the background writer worth its thread on this machine?).
void BM_ProductionSequence(benchmark::State& state) {
  Production production(static_cast<int>(state.range(0)));
  const bool background = state.range(1) != 0;
  if (!production.ok(state)) return;
  shot::Shot& shot = production.shot;
  render::RenderSettings& settings = production.settings;
  constexpr int kFramesPerRun = 4;
  double prepare = 0, trace = 0, handoff = 0, drain = 0, wall = 0;
  for (auto _ : state) {
    app::FrameWriter writer(background);
    render::Frame frame;
    const Clock::time_point start = Clock::now();
    for (int k = 0; k < kFramesPerRun; ++k) {
      const int frameNumber = gFrames[static_cast<std::size_t>(k) % gFrames.size()] + k / static_cast<int>(gFrames.size());
      const Clock::time_point t0 = Clock::now();
      settings.frameSeed = static_cast<std::uint32_t>(frameNumber);
      shot.prepareFrame(frameNumber);
      const render::Camera camera = shot.cameraAt(frameNumber);
      const Clock::time_point t1 = Clock::now();
      render::renderFrameInto(frame, shot.scene(), camera, shot.lighting(), settings);
      const Clock::time_point t2 = Clock::now();
      image::FrameInfo info = shot::frameInfo(shot, camera, settings, frameNumber, kScript);
      const std::string stem = (outputDir() / ("seq." + std::to_string(k))).string();
      writer.submit(frameNumber, frame, {{stem + ".exr", image::Format::Exr}, {stem + ".png", image::Format::Png}}, std::move(info), t0);
      const Clock::time_point t3 = Clock::now();
      prepare += seconds(t0, t1);
      trace += seconds(t1, t2);
      handoff += seconds(t2, t3);
    }
    const Clock::time_point beforeLast = Clock::now();
    writer.wait();
    const Clock::time_point end = Clock::now();
    handoff += seconds(beforeLast, end);
    drain += seconds(beforeLast, end);
    wall += seconds(start, end);
    state.SetIterationTime(seconds(start, end) / kFramesPerRun);
  }
  const double frames = static_cast<double>(state.iterations()) * kFramesPerRun;
  state.counters["frame_ms"] = 1e3 * wall / frames;
  state.counters["prepare_ms"] = 1e3 * prepare / frames;
  state.counters["trace_ms"] = 1e3 * trace / frames;
  state.counters["handoff_ms"] = 1e3 * handoff / frames;
  state.counters["drain_ms"] = 1e3 * drain / frames;  // the last frame's write, waited for whole, per frame of the run
}

// The writing alone, as the last frame of a sequence is written (nothing else running): one frame
// rendered untimed, then per iteration image::writeFrames of its EXR and PNG, as the CLI writes
// them, and the EXR and the PNG each alone. Counters: ms per write, and process CPU ms per write.
// Argument: the thread count.
void BM_WriteFrame(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  Production production(threads);
  if (!production.ok(state)) return;
  render::RenderSettings& settings = production.settings;
  const int frameNumber = gFrames.front();
  settings.frameSeed = static_cast<std::uint32_t>(frameNumber);
  production.shot.prepareFrame(frameNumber);
  const render::Camera camera = production.shot.cameraAt(frameNumber);
  render::Frame frame;
  render::renderFrameInto(frame, production.shot.scene(), camera, production.shot.lighting(), settings);
  const image::FrameInfo info = shot::frameInfo(production.shot, camera, settings, frameNumber, kScript);
  const image::OutputFile exr{outputDir() / "write.exr", image::Format::Exr}, png{outputDir() / "write.png", image::Format::Png};
  const std::vector<image::OutputFile> sets[] = {{exr, png}, {exr}, {png}};
  const char* const names[] = {"both", "exr", "png"};
  image::writeFrames(frame, sets[0], info);  // warm-up: plugins loaded, scratch buffers made
  double wall[3] = {0, 0, 0}, cpu[3] = {0, 0, 0};
  for (auto _ : state) {
    double both = 0;
    for (int k = 0; k < 3; ++k) {
      const double c0 = processCpuSeconds();
      const Clock::time_point t0 = Clock::now();
      image::writeFrames(frame, sets[k], info);
      const double taken = seconds(t0, Clock::now());
      wall[k] += taken;
      cpu[k] += processCpuSeconds() - c0;
      if (k == 0) both = taken;
    }
    state.SetIterationTime(both);  // the benchmark's time: the EXR and the PNG, as the CLI writes them
  }
  const double n = static_cast<double>(state.iterations());
  for (int k = 0; k < 3; ++k) {
    state.counters[std::string(names[k]) + "_ms"] = 1e3 * wall[k] / n;
    state.counters[std::string(names[k]) + "_cpu_ms"] = 1e3 * cpu[k] / n;
  }
  std::error_code ec;
  state.counters["exr_MB"] = static_cast<double>(std::filesystem::file_size(exr.path, ec)) / 1e6;
}

// Console output as usual, plus every repetition's counters kept for the summary.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  using ConsoleReporter::ConsoleReporter;
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.run_type != Run::RT_Iteration || run.error_occurred) continue;
      if (run.run_name.function_name == "BM_WriteFrame") continue;  // its counters are the table's
      if (run.run_name.function_name == "BM_ProductionSequence") {
        auto value = [&](const char* name) { return 1e-3 * run.counters.at(name).value; };
        const bool background = run.run_name.args.find("background:1") != std::string::npos;
        sequence_[background].push_back({value("frame_ms"), value("prepare_ms"), value("trace_ms"), value("handoff_ms"), value("drain_ms")});
        continue;
      }
      Phases p;
      for (auto [name, member] : kPhaseCounters)
        if (auto it = run.counters.find(std::string(name) + "_ms"); it != run.counters.end()) p.*member = 1e-3 * it->second.value;
      for (auto [name, members] : kCpuCounters)
        if (auto it = run.counters.find(std::string(name) + "_cores"); it != run.counters.end()) p.*members.first = it->second.value * (p.*members.second);
      long threads = std::strtol(run.run_name.args.c_str() + run.run_name.args.find(':') + 1, nullptr, 10);
      results_[static_cast<int>(threads)].push_back(p);
    }
  }

  void printSummary() const {
    std::printf("\nA production frame: %s, %dx%d, %d spp, the default AOVs, EXR + PNG; frames cycled: ", kScript, kWidth, kHeight,
                loaded().program.samples);
    for (std::size_t i = 0; i < gFrames.size(); ++i) std::printf("%s%d", i ? "," : "", gFrames[i]);
    std::printf("\nPer repetition the mean frame; \"best\" is the repetition with the fastest frame, \"median\" the median per phase.\n");
    for (const auto& [threads, reps] : results_) {
      const Phases b = best(reps), m = median(reps);
      std::printf("\n%d thread%s (%zu repetitions)   best ms  share   median ms  share\n", threads, threads == 1 ? "" : "s", reps.size());
      for (auto [name, member] : kPhaseCounters)
        std::printf("  %-16s %12.1f %5.1f%% %11.1f %5.1f%%\n", name, 1e3 * (b.*member), 100.0 * (b.*member) / b.total(), 1e3 * (m.*member),
                    100.0 * (m.*member) / m.total());
      std::printf("  %-16s %12.1f %5.1f%% %11.1f %5.1f%%\n", "frame", 1e3 * b.total(), 100.0, 1e3 * m.total(), 100.0);
      std::printf("  everything but tracing and shading = %.1f%% of the frame (median %.1f%%) (goal < 5%%)\n", 100.0 * (1 - b.trace / b.total()),
                  100.0 * (1 - m.trace / m.total()));
      std::printf("    prepareFrame (timeline+FK, deform, BVH) = %.1f%%, file writing (EXR + PNG) = %.1f%%\n",
                  100.0 * (b.timelineAndFk + b.deform + b.bvhUpdate) / b.total(), 100.0 * b.write / b.total());
      std::printf("    of the process's CPU time, file writing = %.1f%% (best repetition)\n",
                  100.0 * b.writeCpu / (b.writeCpu + b.traceCpu + b.timelineAndFk + b.deform + b.bvhUpdate));
      std::printf("    cores busy (process CPU time / wall time, best repetition): trace %.2f, write %.2f\n", b.traceCpu / b.trace,
                  b.writeCpu / b.write);
      if (threads > 1 && b.traceCpu / b.trace < 0.9 * threads)
        std::printf("    WARNING: tracing kept only %.2f of %d cores busy even in the best repetition: other processes had the cores,\n"
                    "    so the %d-thread figures understate the speed-up; rerun on a quieter machine\n",
                    b.traceCpu / b.trace, threads, threads);
    }
    if (gColdFrame) {
      const Phases& c = gColdFrame->second;
      std::printf("\nThe process's first frame (%d thread%s, untimed warm-up; OpenImageIO loads its plugins, buffers first touched):\n"
                  "  prepareFrame %.1f ms, trace %.1f ms, write %.1f ms, frame %.1f ms\n",
                  gColdFrame->first, gColdFrame->first == 1 ? "" : "s", 1e3 * (c.timelineAndFk + c.deform + c.bvhUpdate), 1e3 * c.trace,
                  1e3 * c.write, 1e3 * c.total());
    }
    auto one = results_.find(1), two = results_.find(2);
    if (one != results_.end() && two != results_.end()) {
      const Phases b1 = best(one->second), b2 = best(two->second), m1 = median(one->second), m2 = median(two->second);
      std::printf("\n2 threads / 1 thread speed-up = %.2f (median %.2f) (goal >= 1.8), whole frame\n", b1.total() / b2.total(),
                  m1.total() / m2.total());
      std::printf("  tracing and shading alone: %.2f (median %.2f); prepareFrame: %.2f; file writing: %.2f\n", b1.trace / b2.trace, m1.trace / m2.trace,
                  (b1.timelineAndFk + b1.deform + b1.bvhUpdate) / (b2.timelineAndFk + b2.deform + b2.bvhUpdate), b1.write / b2.write);
    }
  }

 private:
  static Phases best(const std::vector<Phases>& reps) {
    return *std::min_element(reps.begin(), reps.end(), [](const Phases& a, const Phases& b) { return a.total() < b.total(); });
  }
  static Phases median(const std::vector<Phases>& reps) {
    Phases out;
    for (auto [name, member] : kPhaseCounters) {
      std::vector<double> v;
      for (const Phases& p : reps) v.push_back(p.*member);
      std::sort(v.begin(), v.end());
      out.*member = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
    }
    return out;
  }
  std::map<int, std::vector<Phases>> results_;  // threads -> one per repetition
  struct Sequence {
    double frame, prepare, trace, handoff, drain;  // seconds per frame
  };
  std::map<bool, std::vector<Sequence>> sequence_;  // BM_ProductionSequence (2 threads) by background, one per repetition

 public:
  void printSequence() const {
    for (const auto& [background, runs] : sequence_) {
      const Sequence* fastest = &runs[0];
      for (const Sequence& s : runs)
        if (s.frame < fastest->frame) fastest = &s;
      const Sequence& b = *fastest;
      std::vector<double> frames;
      for (const Sequence& s : runs) frames.push_back(s.frame);
      std::sort(frames.begin(), frames.end());
      std::printf("\nA sequence of 4 frames, 2 threads, %s,\n"
                  "fastest of %zu repetitions (median frame %.1f ms), per frame:\n",
                  background ? "as `handfactory render` makes it: frame N written on the writer's thread while N + 1 renders"
                             : "each frame written in line before the next one starts",
                  runs.size(), 1e3 * frames[frames.size() / 2]);
      std::printf("  wall %.1f ms = prepareFrame %.1f ms (%.1f%%) + tracing and shading %.1f ms (%.1f%%) + %s %.1f ms (%.1f%%)\n",
                  1e3 * b.frame, 1e3 * b.prepare, 100 * b.prepare / b.frame, 1e3 * b.trace, 100 * b.trace / b.frame,
                  background ? "hand-over to the writer" : "writing", 1e3 * b.handoff, 100 * b.handoff / b.frame);
      std::printf("  everything but tracing and shading on the render thread = %.1f%% of the frame (goal < 5%%)\n",
                  100 * (1 - b.trace / b.frame));
      if (background)
        std::printf("    of which the last frame's write, waited for at the end of the 4 (a long sequence pays it once): %.1f ms (%.1f%%)\n",
                    1e3 * b.drain, 100 * b.drain / b.frame);
    }
  }
};

// The process's peak resident set size: getrusage's ru_maxrss and /proc/self/status's VmHWM, KiB.
void printPeakMemory() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  long hwm = -1;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) hwm = std::strtol(line.c_str() + 6, nullptr, 10);
  std::printf("\nPeak RSS of this process: %.1f MiB (ru_maxrss %ld KiB, VmHWM %ld KiB) (goal < 1024 MiB for a 1920x1080 frame)\n",
              usage.ru_maxrss / 1024.0, usage.ru_maxrss, hwm);
  std::printf("  One Shot and one frame buffer alive at a time (each run builds its own), plus the benchmark library.\n"
              "  The CLI's own figure: /usr/bin/time -v handfactory render scripts/grasp_apple.hf --resolution 1920x1080 ...\n");
}

}  // namespace

int main(int argc, char** argv) {
  // --frames=A,B,... is ours; everything else goes to Google Benchmark.
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (i > 0 && std::strncmp(argv[i], "--frames=", 9) == 0) {
      gFrames.clear();
      for (const char* p = argv[i] + 9; *p;) {
        char* end = nullptr;
        long f = std::strtol(p, &end, 10);
        if (end == p) {
          std::fprintf(stderr, "frame_bench: --frames: expected a comma list of frame numbers, got '%s'\n", argv[i] + 9);
          return 1;
        }
        gFrames.push_back(static_cast<int>(f));
        p = *end == ',' ? end + 1 : end;
      }
      if (gFrames.empty()) gFrames = {150};
      continue;
    }
    args.push_back(argv[i]);
  }
  // Defaults for a shared machine (flags on the command line come later and win): a frame takes
  // seconds, so few iterations; the repetitions of both thread counts shuffled together.
  std::string defaults[] = {"--benchmark_repetitions=5", "--benchmark_enable_random_interleaving=true"};
  for (std::string& flag : defaults) args.insert(args.begin() + 1, flag.data());
  argc = static_cast<int>(args.size());
  args.push_back(nullptr);  // argv[argc]
  argv = args.data();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;

  loaded();
  for (int threads : {1, 2})
    benchmark::RegisterBenchmark("BM_ProductionFrame", BM_ProductionFrame)
        ->Arg(threads)
        ->ArgName("threads")
        ->Iterations(3)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_WriteFrame", BM_WriteFrame)->Arg(2)->ArgName("threads")->Iterations(3)->UseManualTime()->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_ProductionSequence", BM_ProductionSequence)
      ->ArgsProduct({{2}, {0, 1}})
      ->ArgNames({"threads", "background"})
      ->Iterations(1)
      ->UseManualTime()
      ->Unit(benchmark::kMillisecond);
  SummaryReporter reporter(isatty(STDOUT_FILENO) ? benchmark::ConsoleReporter::OO_Defaults : benchmark::ConsoleReporter::OO_Tabular);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.printSummary();
  reporter.printSequence();
  std::printf("(scene: %zu triangles of hand skin, nails and objects)\n", gTriangles);
  printPeakMemory();
  benchmark::Shutdown();
  std::error_code ec;
  std::filesystem::remove_all(outputDir(), ec);
  return 0;
}
