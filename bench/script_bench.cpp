// Parsing and resolving a long script: the goal is a 100,000-line script in well under a second.
#include "script/parser.h"
#include "script/resolve.h"

#include <benchmark/benchmark.h>

#include <string>

namespace {

// A production-like script of about `lines` lines: every kind of command, comments, blank lines,
// and user-defined commands that expand.
std::string makeScript(int lines) {
  static const char* kFingers[] = {"THUMB", "INDEX", "MIDDLE", "RING", "PINKY"};
  std::string text = "# generated\nFPS 24\nRESOLUTION 1920 1080\nOBJECT APPLE SPHERE 0.04 AT 0.2 0.04 0\n"
                     "DEFINE CURL $side $finger $key $angle\n"
                     "  FINGER23 $side $finger KNUCKLES2 $key $key 1 $angle\n"
                     "  FINGER23 $side $finger KNUCKLES3 $key $key 1 $angle\n"
                     "END\n";
  int written = 8;
  for (int i = 0; written < lines; ++i) {
    int key = i % 5000;
    const char* side = i % 2 ? "RIGHT" : "LEFT";
    const char* finger = kFingers[i % 5];
    switch (i % 8) {
      case 0: text += "SHOULDER " + std::string(side) + " FLEXION " + std::to_string(key) + " " + std::to_string(key) + " 1 " + std::to_string(i % 90) + "\n"; break;
      case 1: text += "FINGER1 " + std::string(side) + " " + finger + " ABDUCTION " + std::to_string(key) + " " + std::to_string(key + 4) + " 2 5.5\n"; break;
      case 2: text += "CURL " + std::string(side) + " " + finger + " " + std::to_string(key) + " 45\n"; break;
      case 3: text += "# a comment about key " + std::to_string(key) + "\n"; break;
      case 4: text += "CAMERA EYE " + std::to_string(key) + " " + std::to_string(key) + " 1 0.3 0.4 1.2\n"; break;
      case 5: text += "KEY " + std::to_string(key) + " " + std::to_string(key) + " TENSION 0.1\n"; break;
      case 6: text += "\n"; break;
      case 7: text += "ELBOW " + std::string(side) + " TWISTING " + std::to_string(key) + " " + std::to_string(key) + " 1 -12.25\n"; break;
    }
    ++written;
  }
  return text;
}

void BM_ParseAndResolve(benchmark::State& state) {
  const std::string text = makeScript(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    hf::script::SourceManager sources;
    hf::script::Diagnostics diagnostics;
    const hf::script::SourceFile& file = sources.addText("bench.hf", text);
    hf::script::Program program =
        hf::script::resolveCommands(hf::script::parseCommands(file, sources, diagnostics), "bench.hf", diagnostics);
    if (diagnostics.hasErrors()) state.SkipWithError(diagnostics.format(sources).substr(0, 200).c_str());
    benchmark::DoNotOptimize(program.tracks.data());
  }
  state.counters["lines"] = static_cast<double>(state.range(0));
  state.counters["lines/s"] = benchmark::Counter(static_cast<double>(state.range(0)), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ParseAndResolve)->Arg(1000)->Arg(100000)->Unit(benchmark::kMillisecond);

}  // namespace
