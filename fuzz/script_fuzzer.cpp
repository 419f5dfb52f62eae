// libFuzzer target for the script stage: bytes -> SourceManager -> tokens -> commands (DEFINE/END
// expanded, INCLUDE refused: no SourceManager is given to the parser, so the file system is never
// read through INCLUDE) -> Program -> formatted diagnostics -> anim::Timeline evaluated at awkward
// times. Any sanitizer report is a finding; so is a broken invariant, which calls __builtin_trap().
//
// Built twice from this file (fuzz/CMakeLists.txt): script_fuzzer (libFuzzer's main) and, with
// HF_FUZZ_REPLAY_MAIN, script_fuzz_replay (a plain main that runs the same checks on the files and
// directories given as arguments, e.g. fuzz/regressions/). See docs/fuzzing.md.
//
// Known findings that are not fixed yet can be skipped so a run goes on to find new ones:
//   HF_FUZZ_SKIP=spline-overflow,float-overflow,frame-range ./script_fuzzer ...
// (the check names are listed in docs/fuzzing.md). Nothing is skipped by default.

#include "anim/timeline.h"
#include "script/diagnostics.h"
#include "script/joints.h"
#include "script/parser.h"
#include "script/program.h"
#include "script/resolve.h"
#include "script/source.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#ifdef HF_FUZZ_REPLAY_MAIN
#include "replay_inputs.h"
#include <filesystem>
#include <fstream>
#include <iterator>
#endif

namespace {

using namespace hf::script;

constexpr const char* kFileName = "fuzz.hf";

// ---- Checks ----

[[noreturn]] void fail(const char* check, const char* expression, int line, const std::string& detail) {
  std::fprintf(stderr, "\n==script_fuzzer== invariant '%s' failed: %s (script_fuzzer.cpp:%d)\n%s\n", check, expression, line,
               detail.c_str());
  std::fflush(stderr);
  __builtin_trap();
}

// Names of checks switched off with HF_FUZZ_SKIP (comma-separated), for known, reported findings.
bool skipped(const char* check) {
  static const std::string skip = [] {
    const char* env = std::getenv("HF_FUZZ_SKIP");
    return env ? "," + std::string(env) + "," : std::string();
  }();
  return !skip.empty() && skip.find("," + std::string(check) + ",") != std::string::npos;
}

#define HF_CHECK(check, condition, detail)                                        \
  do {                                                                            \
    if (!(condition) && !skipped(check)) fail(check, #condition, __LINE__, detail); \
  } while (0)

std::string num(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

bool finite(const hf::Vec3f& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool inRange(double v, double lo, double hi) { return v >= lo && v <= hi; }  // false for NaN
// For float fields read as doubles in [lo, hi] and then cast: the bounds as floats (1e-6f < 1e-6).
bool inRangeF(float v, double lo, double hi) { return v >= static_cast<float>(lo) && v <= static_cast<float>(hi); }
bool colorOk(const hf::Color3f& c) { return inRangeF(c.x, 0, 1e6) && inRangeF(c.y, 0, 1e6) && inRangeF(c.z, 0, 1e6); }
std::string vec(const hf::Vec3f& v) { return num(v.x) + " " + num(v.y) + " " + num(v.z); }

// Every diagnostic points into the one file (or nowhere), inside it.
void checkDiagnostics(const SourceFile& file, const SourceManager& sources, const Diagnostics& diagnostics) {
  int errors = 0, warnings = 0;
  for (const Diagnostic& d : diagnostics.all()) {
    errors += d.severity == Severity::Error;
    warnings += d.severity == Severity::Warning;
    std::string where = "diagnostic '" + d.message + "' at " + std::to_string(d.loc.line) + ":" + std::to_string(d.loc.col);
    HF_CHECK("diag-message", !d.message.empty() && d.message.find('\n') == std::string::npos, where);
    HF_CHECK("diag-length", d.length >= 1, where + " length " + std::to_string(d.length));
    HF_CHECK("diag-line", d.loc.line >= 0 && static_cast<std::size_t>(d.loc.line) <= file.lineStarts.size(), where);
    if (d.loc.line == 0) continue;
    HF_CHECK("diag-file", d.loc.file == file.displayPath, where + " in file '" + std::string(d.loc.file) + "'");
    std::size_t begin = file.lineStarts[d.loc.line - 1];
    std::size_t end = file.lineEnd(static_cast<std::size_t>(d.loc.line) - 1);
    // Columns count bytes; an "end of line" location is just past the last byte.
    HF_CHECK("diag-col", d.loc.col >= 1 && static_cast<std::size_t>(d.loc.col) <= end - begin + 1,
             where + ", line has " + std::to_string(end - begin) + " bytes");
    HF_CHECK("diag-linetext", sources.lineText(d.loc).size() <= end - begin, where);
  }
  // Beyond Diagnostics::kMaxKept the list stops and only the counts go on.
  const bool complete = diagnostics.all().size() < Diagnostics::kMaxKept;
  HF_CHECK("diag-counts", complete ? errors == diagnostics.errorCount() && warnings == diagnostics.warningCount()
                                   : errors <= diagnostics.errorCount() && warnings <= diagnostics.warningCount(),
           std::to_string(errors) + " of " + std::to_string(diagnostics.errorCount()) + " errors kept");
  HF_CHECK("diag-errors", diagnostics.hasErrors() == (errors > 0), "");
  std::string text = diagnostics.format(sources);
  HF_CHECK("diag-format", text.empty() == diagnostics.all().empty(), "");
  // Nothing of the script reaches a terminal raw: no control character but the line breaks and the
  // tabs of quoted lines, no C1 control (U+0080..U+009F as UTF-8), no invalid UTF-8.
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    HF_CHECK("diag-printable", (c >= 0x20 || c == '\t' || c == '\n') && c != 0x7F && !(c == 0xC2 && i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) < 0xA0),
             "byte " + std::to_string(c) + " at " + std::to_string(i) + " of the formatted diagnostics");
  }
  for (std::size_t begin = 0; begin < text.size();) {
    const std::size_t end = std::min(text.find('\n', begin), text.size());
    const std::string_view line = std::string_view(text).substr(begin, end - begin);
    HF_CHECK("diag-printable", printableText(line) == line, "not valid UTF-8, or a hidden control: " + std::string(line.substr(0, 200)));
    begin = end + 1;
  }
  // Every diagnostic prints in bounded space, whatever the length of the words and lines it quotes.
  for (const Diagnostic& d : diagnostics.all())
    HF_CHECK("diag-bounded", formatDiagnostic(d, sources).size() <= 8 * (kMaxPrintedMessage + kMaxPrintedLine) + 64, d.message.substr(0, 80));
}

// Line ends as source.h defines them: LF, CRLF or a lone CR; no line contains one.
std::size_t countLines(const std::string& text) {
  std::size_t lines = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
    if (text[i] == '\n' || text[i] == '\r') ++lines;
  }
  return lines;
}

// What program.h promises for a script with no errors.
void checkProgram(const Program& p) {
  HF_CHECK("program-fps", inRange(p.fps, 1e-3, 1000), num(p.fps));
  HF_CHECK("program-size", p.width >= 1 && p.width <= 16384 && p.height >= 1 && p.height <= 16384,
           std::to_string(p.width) + "x" + std::to_string(p.height));
  HF_CHECK("program-samples", p.samples >= 1 && p.samples <= 4096, std::to_string(p.samples));
  HF_CHECK("program-frames", p.firstFrame.has_value() == p.lastFrame.has_value() && (!p.firstFrame || *p.firstFrame <= *p.lastFrame), "");
  HF_CHECK("program-colors", colorOk(p.background) && colorOk(p.ambient), "");
  for (std::size_t i = 0; i < p.keyTimings.size(); ++i) {
    const KeyTiming& k = p.keyTimings[i];
    HF_CHECK("program-keytimings", (i == 0 || p.keyTimings[i - 1].key < k.key) && inRange(k.key, 0, 1'000'000) && inRange(k.time, 0, 1e7) &&
                                       inRange(k.tension, -1, 1) && inRange(k.continuity, -1, 1) && inRange(k.bias, -1, 1),
             "key " + std::to_string(k.key) + " at " + num(k.time));
  }
  for (const Track& track : p.tracks) {
    HF_CHECK("program-track-rest", std::isfinite(track.restValue), track.name);
    for (std::size_t i = 0; i < track.keys.size(); ++i) {
      const ScalarKey& k = track.keys[i];
      HF_CHECK("program-track-keys", (i == 0 || track.keys[i - 1].key < k.key) && inRange(k.key, 0, 1'000'000) && std::isfinite(k.value),
               track.name + " key " + std::to_string(k.key));
    }
  }
  HF_CHECK("program-joints", p.joints.size() == static_cast<std::size_t>(kJointCount), "");
  for (std::size_t i = 0; i < p.joints.size(); ++i) {
    const JointSettings& j = p.joints[i];
    HF_CHECK("program-joint-order", jointIndex(j.joint) == static_cast<int>(i) && j.name == jointName(j.joint), j.name);
    if (j.axis) HF_CHECK("float-overflow", finite(*j.axis) && std::fabs(j.axis->length() - 1) < 1e-3f, j.name + " AXIS " + vec(*j.axis));
    HF_CHECK("program-joint-settings", std::isfinite(j.inflation) && std::isfinite(j.rounding) && std::isfinite(j.muscle) &&
                                           std::isfinite(j.musclePeak) && std::isfinite(j.limits[0]),
             j.name);
    for (int d = 0; d < 3; ++d) {
      bool has = hasDof(j.joint.kind, static_cast<Dof>(d));
      HF_CHECK("program-joint-tracks", has == (j.tracks[d] >= 0) && j.tracks[d] < static_cast<int>(p.tracks.size()), j.name);
      if (j.tracks[d] < 0) continue;
      for (const ScalarKey& k : p.tracks[j.tracks[d]].keys) HF_CHECK("program-joint-angle", inRange(k.value, -360, 360), j.name);
    }
  }
  const CameraTracks& c = p.camera;
  for (int t : {c.eye[0], c.eye[1], c.eye[2], c.lookAt[0], c.lookAt[1], c.lookAt[2], c.up[0], c.up[1], c.up[2], c.fov})
    HF_CHECK("program-camera-tracks", t >= 0 && t < static_cast<int>(p.tracks.size()), "");
  if (c.fov >= 0 && c.fov < static_cast<int>(p.tracks.size())) {
    const Track& fov = p.tracks[c.fov];
    HF_CHECK("program-fov", inRange(fov.restValue, 0.01, 179), num(fov.restValue));
    for (const ScalarKey& k : fov.keys) HF_CHECK("program-fov", inRange(k.value, 0.01, 179), num(k.value));
  }
  for (std::size_t i = 0; i < p.lights.size(); ++i) {
    const LightDecl& l = p.lights[i];
    HF_CHECK("float-overflow", finite(l.position) && finite(l.edgeU) && finite(l.edgeV), "LIGHT " + l.name + " at " + vec(l.position));
    HF_CHECK("program-light", inRangeF(l.intensity, 0, 1e9) && colorOk(l.color), "LIGHT " + l.name);
    if (l.kind == LightKind::Sun)
      HF_CHECK("float-overflow", finite(l.direction) && std::fabs(l.direction.length() - 1) < 1e-3f, "LIGHT " + l.name + " SUN " + vec(l.direction));
    for (std::size_t j = 0; j < i; ++j) HF_CHECK("program-light-names", toUpper(p.lights[j].name) != toUpper(l.name), l.name);
  }
  for (std::size_t i = 0; i < p.objects.size(); ++i) {
    const ObjectDecl& o = p.objects[i];
    HF_CHECK("float-overflow", finite(o.at) && finite(o.rotate), "OBJECT " + o.name + " AT " + vec(o.at) + " ROTATE " + vec(o.rotate));
    HF_CHECK("program-object", inRangeF(o.radius, 1e-6, 1e6) && inRangeF(o.scale, 1e-6, 1e6) && inRangeF(o.size.x, 1e-6, 1e6) &&
                                   inRangeF(o.size.y, 1e-6, 1e6) && inRangeF(o.size.z, 1e-6, 1e6) && (!o.color || colorOk(*o.color)),
             "OBJECT " + o.name);
    HF_CHECK("program-object-names", p.findObject(o.name) == static_cast<int>(i), o.name);
  }
  for (const MaterialDecl& m : p.materials)
    HF_CHECK("program-material", p.findObject(m.object) >= 0 && (!m.baseColor || colorOk(*m.baseColor)) && (!m.metallic || inRangeF(*m.metallic, 0, 1)) &&
                                     (!m.roughness || inRangeF(*m.roughness, 0, 1)),
             m.object);
  for (const AttachmentDecl& a : p.attachments)
    HF_CHECK("program-attachment", a.objectIndex >= 0 && a.objectIndex < static_cast<int>(p.objects.size()) && a.start < a.stop &&
                                       inRange(a.start, 0, 1e7) && inRange(a.stop, 0, 1e7),
             a.object);
  for (const ContactSolve& s : p.contacts)
    HF_CHECK("program-contact", s.objectIndex >= 0 && s.objectIndex < static_cast<int>(p.objects.size()) && inRange(s.key, 0, 1'000'000) &&
                                    s.facet >= 0 && inRange(s.distance, -1, 1) && inRange(s.epsilon, kMinContactEpsilon, kMaxContactEpsilon) && (!s.vertexIndex || *s.vertexIndex >= 0),
             s.object);
  HF_CHECK("float-overflow", finite(p.actorPosition) && finite(p.actorOrientation),
           "ACTOR POSITION " + vec(p.actorPosition) + " ORIENTATION " + vec(p.actorOrientation));
}

// Evaluates every track at its key times, between them and far outside; always (sanitizers watch),
// with value checks only for a Program without errors (its keys are then in time order).
void checkTimeline(const Program& program, bool valid) {
  hf::anim::Timeline timeline(program);
  auto [first, last] = timeline.frameRange();
  if (valid) {
    HF_CHECK("frame-range", first <= last, std::to_string(first) + ".." + std::to_string(last));
    // With no FRAMES, the range comes from key times: it must be what lround(time * fps) gives.
    if (!program.firstFrame) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const Track& track : program.tracks)
        for (const ScalarKey& k : track.keys) lo = std::min(lo, timeline.keyTime(k.key)), hi = std::max(hi, timeline.keyTime(k.key));
      if (lo <= hi)
        HF_CHECK("frame-range", static_cast<double>(first) == std::round(lo * timeline.fps()) && static_cast<double>(last) == std::round(hi * timeline.fps()),
                 "keys " + num(lo) + ".." + num(hi) + " s at " + num(timeline.fps()) + " fps gave frames " + std::to_string(first) + ".." +
                     std::to_string(last));
    }
  }
  volatile double sink = timeline.frameTime(first) + timeline.frameTime(last);
  (void)sink;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (const Track& track : program.tracks) {
    std::string name = track.name;
    if (track.keys.empty()) {
      for (double t : {-kInf, -1.0, 0.0, 1.0, 1e300, kInf})
        HF_CHECK("timeline-rest", timeline.evaluate(track, t) == track.restValue && timeline.derivative(track, t) == 0, name + " at " + num(t));
      continue;
    }
    std::vector<double> times = {-kInf, -1e300, -1.0, 0.0, 1e300, kInf};
    // At most ~64 segments, spread over the track, so a 100000-key track stays cheap.
    std::size_t n = track.keys.size();
    std::size_t stride = std::max<std::size_t>(1, n / 64);
    for (std::size_t i = 0; i < n; i += stride) {
      double t0 = timeline.keyTime(track.keys[i].key);
      times.push_back(std::nextafter(t0, -kInf));
      times.push_back(std::nextafter(t0, kInf));
      if (i + 1 < n) {
        double t1 = timeline.keyTime(track.keys[i + 1].key);
        for (double s : {0.25, 0.5, 0.75}) times.push_back(t0 + (t1 - t0) * s);
      }
      times.push_back(t0);
      // Exactly the key's value at its time (spline.h); a non-finite value is "spline-overflow" below.
      double v = timeline.evaluate(track, t0);
      if (valid && std::isfinite(v))
        HF_CHECK("timeline-key", v == track.keys[i].value, name + " key " + std::to_string(track.keys[i].key) + ": " + num(v) + " != " + num(track.keys[i].value));
    }
    double firstTime = timeline.keyTime(track.keys.front().key), lastTime = timeline.keyTime(track.keys.back().key);
    times.push_back(lastTime);
    if (valid) HF_CHECK("timeline-order", n == 1 || firstTime < lastTime, name);
    for (double t : times) {
      double v = timeline.evaluate(track, t);
      double dv = timeline.derivative(track, t);
      if (!valid) continue;
      HF_CHECK("spline-overflow", std::isfinite(v) && std::isfinite(dv), name + " at " + num(t) + " = " + num(v) + ", d/dt " + num(dv));
      if (t <= firstTime) HF_CHECK("timeline-hold", v == track.keys.front().value, name + " at " + num(t));
      if (t >= lastTime) HF_CHECK("timeline-hold", v == track.keys.back().value, name + " at " + num(t));
    }
  }
}

int runScript(const std::uint8_t* data, std::size_t size) {
  SourceManager sources;
  Diagnostics diagnostics;
  const SourceFile& file = sources.addText(kFileName, std::string(reinterpret_cast<const char*>(data), size));
  HF_CHECK("source-lines", !file.lineStarts.empty() && file.lineStarts.size() == countLines(file.text), "");
  HF_CHECK("source-bom", !file.text.starts_with("\xEF\xBB\xBF") || (size >= 6 && std::memcmp(data, "\xEF\xBB\xBF\xEF\xBB\xBF", 6) == 0), "");
  for (std::size_t line = 0; line < file.lineStarts.size(); ++line) {
    const std::string_view text = std::string_view(file.text).substr(file.lineStarts[line], file.lineEnd(line) - file.lineStarts[line]);
    HF_CHECK("source-lines", text.find_first_of("\r\n") == std::string_view::npos, "line " + std::to_string(line + 1));
  }
  std::vector<RawCommand> commands = parseCommands(file, diagnostics);
  for (const RawCommand& command : commands) {
    HF_CHECK("command-loc", command.name.loc.line >= 1 && static_cast<std::size_t>(command.name.loc.line) <= file.lineStarts.size(), command.name.text);
    std::size_t depth = 0;
    for (const ExpansionFrame* frame = command.expansion.get(); frame; frame = frame->caller.get()) ++depth;
    HF_CHECK("command-expansion", depth <= static_cast<std::size_t>(kMaxExpansionDepth), command.name.text);
  }
  Program program = resolveCommands(commands, kFileName, diagnostics);
  checkDiagnostics(file, sources, diagnostics);
  bool valid = !diagnostics.hasErrors();
  if (valid) checkProgram(program);
  checkTimeline(program, valid);
  return 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { return runScript(data, size); }

#ifdef HF_FUZZ_REPLAY_MAIN
// script_fuzz_replay FILE|DIR...: runs every file (directories: every regular file in them, sorted)
// through the fuzz target once. Exit status 0 when all ran; a finding aborts with the sanitizer's or
// the invariant's report, like the fuzzer itself.
int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  const std::vector<fs::path> files = replayInputs(argc, argv);
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE|DIR...\n", argv[0]);
    return 2;
  }
  for (const fs::path& path : files) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "cannot read %s\n", path.c_str());
      return 2;
    }
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::fprintf(stderr, "running %s (%zu bytes)\n", path.c_str(), bytes.size());
    runScript(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::fprintf(stderr, "%zu input(s): no finding\n", files.size());
  return 0;
}
#endif
