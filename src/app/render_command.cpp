#include "app/commands.h"
#include "app/farm.h"
#include "app/frame_list.h"
#include "app/output_pattern.h"
#include "app/frame_writer.h"
#include "app/interrupt.h"
#include "app/progress.h"
#include "shot/frame_setup.h"
#include "shot/shot.h"
#include "image/file_check.h"
#include "image/image_io.h"
#include "script/frame_budget.h"
#include "script/resolve.h"

#include <dirent.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

namespace hf::app {

namespace {
// A frame's output files, from the targets' patterns.
std::vector<FrameWriter::Output> frameOutputs(const std::vector<OutputTarget>& targets, int frameNumber) {
  std::vector<FrameWriter::Output> outputs;
  for (const OutputTarget& target : targets) outputs.push_back({expandFramePattern(target.pattern, frameNumber), target.format});
  return outputs;
}

// Whether every output file of a frame is whole on disk (image::isWholeImageFile); the first
// file that exists but is not whole, with what is wrong, in `notWhole`.
bool allOnDisk(const std::vector<FrameWriter::Output>& outputs, std::string* notWhole = nullptr) {
  for (const FrameWriter::Output& output : outputs) {
    std::string problem;
    if (image::isWholeImageFile(output.path, output.format, &problem)) continue;
    if (notWhole && problem != "does not exist") {
      // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on the chained operator+ inlined here.
      notWhole->assign("\"").append(output.path.string()).append("\" is not whole (it ").append(problem).append(")");
    }
    return false;
  }
  return true;
}

// --list-missing: which of `frames` (ascending) have every target's file whole on disk. Each
// target's folder is listed once; only names that are exactly a frame's (FramePattern::frameOf)
// are looked at further, each with one open and a few reads (isWholeImageFile). Linear in the
// frames plus the folder's entries: no per-frame stat of a file that is not there.
std::vector<char> framesOnDisk(const std::vector<OutputTarget>& targets, const std::vector<int>& frames, std::string* error) {
  std::vector<char> onDisk(frames.size(), 1);
  for (const OutputTarget& target : targets) {
    const FramePattern pattern(target.pattern);
    const std::string folder = pattern.directory().empty() ? std::string(".") : pattern.directory();
    std::vector<char> present(frames.size(), 0);
    if (!pattern.numbered()) {
      std::string name;
      pattern.fileName(0, name);
      const bool whole = image::isWholeImageFile(pattern.directory() + name, target.format);
      std::fill(present.begin(), present.end(), whole ? 1 : 0);
    } else if (DIR* dir = ::opendir(folder.c_str())) {
      std::string path;
      for (errno = 0; const dirent* entry = ::readdir(dir); errno = 0) {
        if (entry->d_type != DT_REG && entry->d_type != DT_LNK && entry->d_type != DT_UNKNOWN) continue;
        const std::optional<int> frame = pattern.frameOf(entry->d_name);
        if (!frame) continue;
        const auto at = std::lower_bound(frames.begin(), frames.end(), *frame);
        if (at == frames.end() || *at != *frame) continue;
        path.assign(pattern.directory()).append(entry->d_name);
        present[static_cast<std::size_t>(at - frames.begin())] = image::isWholeImageFile(path, target.format) ? 1 : 0;
      }
      const int listError = errno;
      ::closedir(dir);
      if (listError) {
        *error = "cannot list the folder \"" + folder + "\": " + std::error_code(listError, std::generic_category()).message();
        return {};
      }
    } else if (errno != ENOENT && errno != ENOTDIR) {  // a folder that is not there holds no frame
      *error = "cannot list the folder \"" + folder + "\": " + std::error_code(errno, std::generic_category()).message();
      return {};
    }
    for (std::size_t i = 0; i < frames.size(); ++i) onDisk[i] = onDisk[i] && present[i];
  }
  return onDisk;
}

// Prints the frames whose `onDisk` is 0 as a frame list (formatFrameList's), run by run, without
// building it first.
void printMissing(std::FILE* out, const std::vector<int>& frames, const std::vector<char>& onDisk) {
  bool first = true;
  for (std::size_t i = 0; i < frames.size();) {
    if (onDisk[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < frames.size() && !onDisk[j + 1] && frames[j + 1] == frames[j] + 1) ++j;
    if (j > i) std::fprintf(out, "%s%d-%d", first ? "" : ",", frames[i], frames[j]);
    else std::fprintf(out, "%s%d", first ? "" : ",", frames[i]);
    first = false;
    i = j + 1;
  }
}

bool parseResolution(const std::string& text, int* width, int* height) {
  std::size_t x = text.find_first_of("xX");
  if (x == std::string::npos) return false;
  auto parse = [](std::string_view s, int* out) {
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
    return ec == std::errc() && ptr == s.data() + s.size() && *out >= 1 && *out <= 16384;
  };
  return parse(std::string_view(text).substr(0, x), width) && parse(std::string_view(text).substr(x + 1), height);
}

// The script's diagnostics; `errorsOnly` (-q) leaves out the warnings and the notes that follow
// them, keeping the errors with their notes.
void printDiagnostics(const script::Diagnostics& diagnostics, const script::SourceManager& sources, bool errorsOnly) {
  if (!errorsOnly) {
    std::string text = diagnostics.format(sources);
    if (!text.empty()) std::fputs(text.c_str(), stderr);
    return;
  }
  bool keep = false;
  for (const script::Diagnostic& diagnostic : diagnostics.all()) {
    if (diagnostic.severity != script::Severity::Note) keep = diagnostic.severity == script::Severity::Error;
    if (keep) std::fputs(script::formatDiagnostic(diagnostic, sources).c_str(), stderr);
  }
}
}  // namespace

std::optional<unsigned> parseAovList(const std::string& text, std::string* error) {
  // `none` only alone; `default` and `all` are sets a list may add to (`default,crypto`).
  if (text == "none") return 0u;
  unsigned bits = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (item == "default") bits |= render::kAovDefault;
    else if (item == "all") bits |= render::kAovAll;
    else if (item == "Z") bits |= render::kAovDepth;
    else if (item == "N") bits |= render::kAovNormal;
    else if (item == "P") bits |= render::kAovPosition;
    else if (item == "albedo") bits |= render::kAovAlbedo;
    else if (item == "id") bits |= render::kAovId;
    else if (item == "crypto") bits |= render::kAovCryptomatte;
    else {
      *error = "--aov: unknown AOV '" + item + "' (none, or a comma list of default, all, Z, N, P, albedo, id, crypto)";
      return std::nullopt;
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return bits;
}

namespace {
// What runRender renders, from the command line and the script, checked.
struct RenderPlan {
  render::RenderSettings settings;
  std::string pattern;                // the output pattern (--output, OUTPUT, or frames/<script>.####)
  std::vector<OutputTarget> targets;  // one per format written
};

// The settings and output targets of `options` over `program`, into `plan`. Returns kExitOk, or
// the exit status of the first problem (printed).
int planOutputs(const RenderOptions& options, const script::Program& program, script::Diagnostics& diagnostics,
                const script::SourceManager& sources, RenderPlan& plan) {
  shot::SettingsOverrides overrides;
  overrides.samples = options.samples;
  overrides.packetWidth = options.packetWidth;
  {
    std::string error;
    std::optional<unsigned> aovs = parseAovList(options.aovs, &error);
    if (!aovs) {
      std::fprintf(stderr, "handfactory: error: %s\n", error.c_str());
      return kExitUsage;
    }
    overrides.aovs = *aovs;
  }
  if (options.view != "shaded" && options.view != "wireframe" && options.view != "skeleton") {
    std::fprintf(stderr, "handfactory: error: --view must be shaded, wireframe or skeleton, got '%s'\n", options.view.c_str());
    return kExitUsage;
  }
  overrides.view = options.view == "wireframe" ? render::View::Wireframe : render::View::Shaded;
  if (!options.resolution.empty() && !parseResolution(options.resolution, &overrides.width, &overrides.height)) {
    std::fprintf(stderr, "handfactory: error: --resolution must be WIDTHxHEIGHT with sizes from 1 to 16384, got '%s'\n", options.resolution.c_str());
    return kExitUsage;
  }

  plan.pattern = options.output;
  if (plan.pattern.empty()) plan.pattern = program.output ? program.output->pattern : "frames/" + std::filesystem::path(options.script).stem().string() + ".####";
  std::string error;
  std::optional<std::vector<OutputTarget>> targets = outputTargets(plan.pattern, options.formats, &error);
  if (!targets) {
    if (options.output.empty() && program.output && !outputPatternProblem(program.output->pattern).empty()) {
      // The script's OUTPUT: an error at its line, like any other in the script.
      diagnostics.error(program.output->loc, static_cast<int>(program.output->pattern.size()), "OUTPUT: " + error);
      printDiagnostics(diagnostics, sources, options.quiet);
      return kExitFailure;
    }
    std::fprintf(stderr, "handfactory: error: %s\n", error.c_str());
    return kExitUsage;
  }
  plan.targets = std::move(*targets);

  // PNG carries colour only: render no AOVs when no EXR is written.
  bool anyExr = false, anyPng = false;
  for (const OutputTarget& target : plan.targets) {
    anyExr = anyExr || target.format == image::Format::Exr;
    anyPng = anyPng || target.format == image::Format::Png;
  }
  if (!anyExr) overrides.aovs = 0;
  plan.settings = shot::renderSettings(program, overrides);
  // The frame as the command line has it (--resolution, --spp, --aov, the formats) within the limits.
  const render::RenderSettings& settings = plan.settings;
  const script::FrameShape shape{settings.width, settings.height, settings.samples,
                                 static_cast<int>(render::frameChannels(settings.aovs).size()) - 4, anyExr, anyPng};
  if (const std::optional<script::FrameBudgetError> budget = script::checkFrameBudget(shape, program.limits)) {
    std::fprintf(stderr, "handfactory: error: the frame to render: %s\n", budget->message.c_str());
    return kExitFailure;
  }
  return kExitOk;
}

// The frames to render (--frames or the shot's range, --frame-sample, then this task's chunk:
// --chunk or the Slurm array's), into `frames`. Returns kExitOk or the exit status of the first
// problem (printed).
int planFrames(const RenderOptions& options, const shot::Shot& shot, const std::string& pattern, std::vector<int>& frames,
               std::optional<Chunk>& chunk) {
  std::string error;
  if (!options.frames.empty()) {
    std::optional<std::vector<int>> list = parseFrameList(options.frames, &error);
    if (!list) {
      std::fprintf(stderr, "handfactory: error: --frames: %s\n", error.c_str());
      return kExitUsage;
    }
    frames = std::move(*list);
  } else {
    auto [first, last] = shot.timeline().frameRange();
    for (int f = first; f <= last; ++f) frames.push_back(f);
  }
  if (options.frameSample > 0) frames = spreadFrames(frames, options.frameSample);
  if (frames.size() > 1 && !hasFrameNumber(pattern)) {
    std::fprintf(stderr, "handfactory: error: output pattern '%s' has no '#' for the frame number, but %zu frames are to be rendered\n",
                 pattern.c_str(), frames.size());
    return kExitUsage;
  }

  // A farm task renders its slice: --chunk, else the Slurm array task's own.
  if (!options.chunk.empty()) {
    chunk = parseChunk(options.chunk, &error);
    if (!chunk) {
      std::fprintf(stderr, "handfactory: error: %s\n", error.c_str());
      return kExitUsage;
    }
  } else {
    chunk = chunkFromSlurm(processEnvironment(), &error);
    if (!chunk && !error.empty()) {
      std::fprintf(stderr, "handfactory: error: cannot take the chunk from the Slurm array: %s\n", error.c_str());
      return kExitUsage;
    }
  }
  if (chunk) {
    const std::size_t shotFrames = frames.size();
    frames = framesOfChunk(frames, *chunk);
    if (!options.quiet) {
      const std::string source = options.chunk.empty() ? " (from the Slurm array task)" : "";
      if (frames.empty())
        std::fprintf(stderr, "chunk %d/%d%s: no frames (the shot has %zu)\n", chunk->index, chunk->count, source.c_str(), shotFrames);
      else
        std::fprintf(stderr, "chunk %d/%d%s: frames %d to %d, %zu of %zu\n", chunk->index, chunk->count, source.c_str(), frames.front(),
                     frames.back(), frames.size(), shotFrames);
    }
  }
  return kExitOk;
}

// --list-missing: prints which of `frames` are not whole on disk; kExitOk when none is missing.
int listMissingFrames(const std::vector<OutputTarget>& targets, const std::vector<int>& frames) {
  std::string error;
  const std::vector<char> onDisk = framesOnDisk(targets, frames, &error);
  if (!error.empty()) {
    std::fprintf(stderr, "handfactory: error: %s\n", error.c_str());
    return kExitFailure;
  }
  const std::size_t missing = static_cast<std::size_t>(std::count(onDisk.begin(), onDisk.end(), 0));
  if (missing == 0) {
    std::printf("all %zu frames are on disk\n", frames.size());
    return kExitOk;
  }
  std::printf("missing %zu of %zu frames: ", missing, frames.size());
  printMissing(stdout, frames, onDisk);
  std::printf("\n");
  return kExitFailure;
}

// The frame loop of a render: each frame posed, rendered and handed to the writer (frame N is
// written while N + 1 renders), reported to the progress lines and the --record log. A failed
// frame is reported and recorded, and the render goes on with the next: on a farm the rest of
// the chunk is worth having, and the exit status says that something failed.
class SequenceRender {
 public:
  SequenceRender(const RenderOptions& options, shot::Shot& shot, RenderPlan& plan, const std::vector<int>& frames,
                 std::unique_ptr<RecordLog> record)
      : options_(options), shot_(shot), plan_(plan), frames_(frames), record_(std::move(record)),
        progress_(static_cast<int>(frames.size()), isatty(STDERR_FILENO) != 0, options.quiet),
        // --threads 1 writes in line.
        writer_(options.threads != 1, record_ != nullptr) {}

  // Renders every frame; returns the command's exit status and prints its summary.
  int run() {
    {
      // From here the first SIGINT or SIGTERM is a request that the loop answers (interrupt.h).
      GracefulStop gracefulStop;
      for (int frameNumber : frames_) {
        if (interruptRequested()) break;
        if (!renderOne(frameNumber)) break;
      }
      drain();
    }
    progress_.finish();
    return summary();
  }

 private:
  // One frame: skipped when already whole on disk (--skip-existing), else rendered and submitted.
  // False when an interrupt stopped it half-way (nothing of it is written).
  bool renderOne(int frameNumber) {
    std::vector<FrameWriter::Output> outputs = frameOutputs(plan_.targets, frameNumber);
    std::string notWhole;
    if (options_.skipExisting && allOnDisk(outputs, &notWhole)) {
      drain();  // so that the progress lines stay in frame order
      // Sizes only: re-reading every finished frame to hash it would make a resumed farm render
      // read the whole shot back; the digests are in the lines of the run that rendered them.
      FrameRecord skipped{frameNumber, "skipped", {}, 0, ""};
      for (const FrameWriter::Output& output : outputs) {
        std::error_code ec;
        const std::uintmax_t bytes = std::filesystem::file_size(output.path, ec);
        skipped.files.push_back({output.path.string(), ec ? 0 : static_cast<std::uint64_t>(bytes), ""});
      }
      progress_.skipped(frameNumber);
      appendRecord(skipped);
      return true;
    }
    if (!notWhole.empty()) {
      drain();
      progress_.warning(frameNumber, notWhole + "; rendering it again");
    }
    auto start = std::chrono::steady_clock::now();
    render::RenderSettings& settings = plan_.settings;
    settings.frameSeed = static_cast<std::uint32_t>(frameNumber);
    try {
      shot_.prepareFrame(frameNumber);
      const render::Camera camera = shot_.cameraAt(frameNumber);  // the frame's own time: its EXR's camera
      render::renderFrameInto(frame_, shot_.scene(), shot_.shutterCameras(frameNumber), shot_.lighting(), settings, interruptFlag());
      if (interruptRequested()) return false;  // the frame is incomplete: write nothing
      image::FrameInfo info = shot::frameInfo(shot_, camera, settings, frameNumber, options_.script);
      const std::optional<int> previous = writer_.inFlight();
      try {
        report(writer_.submit(frameNumber, frame_, std::move(outputs), std::move(info), start));
      } catch (const std::exception& e) {  // the previous frame's write failed; this one's is under way
        frameFailed(previous.value_or(frameNumber), e.what());
      }
    } catch (const std::exception& e) {
      drain();  // the frame before may still be written (or fail on its own)
      frameFailed(frameNumber, e.what());
    }
    return true;
  }

  void appendRecord(const FrameRecord& entry) {
    if (!record_) return;
    try {
      record_->append(entry);
    } catch (const std::exception& e) {
      ++recordErrors_;
      progress_.error(entry.frame, e.what());
    }
  }
  void frameFailed(int frameNumber, const std::string& message) {
    progress_.failed(frameNumber, message);
    appendRecord({frameNumber, "failed", {}, 0, message});
  }
  void report(const std::optional<FrameWriter::Written>& written) {
    if (!written) return;
    progress_.rendered(written->frame, written->seconds, written->files);
    appendRecord({written->frame, "rendered", written->digests, written->seconds, ""});
  }
  // The write in flight ends: its frame is complete and is kept, or its error is reported.
  void drain() {
    const std::optional<int> frame = writer_.inFlight();
    try {
      report(writer_.wait());
    } catch (const std::exception& e) {
      frameFailed(frame.value_or(0), e.what());
    }
  }

  int summary() const {
    const int failed = progress_.failedCount();
    if (interruptRequested()) {
      std::fprintf(stderr, "handfactory: interrupted: %d of %zu frames on disk (%d rendered, %d skipped%s); rerun with --skip-existing to finish\n",
                   progress_.doneCount(), frames_.size(), progress_.renderedCount(), progress_.skippedCount(),
                   failed ? (", " + std::to_string(failed) + " failed").c_str() : "");
      return kExitInterrupted;
    }
    if (failed > 0 || recordErrors_ > 0) {
      if (failed > 0)
        std::fprintf(stderr, "handfactory: error: %d of %zu frames failed (%d rendered, %d skipped); rerun with --skip-existing to render only those\n",
                     failed, frames_.size(), progress_.renderedCount(), progress_.skippedCount());
      return kExitFailure;
    }
    return kExitOk;
  }

  const RenderOptions& options_;
  shot::Shot& shot_;
  RenderPlan& plan_;
  const std::vector<int>& frames_;
  std::unique_ptr<RecordLog> record_;
  Progress progress_;
  int recordErrors_ = 0;
  FrameWriter writer_;
  render::Frame frame_;  // reused from frame to frame
};
}  // namespace

int runRender(const RenderOptions& options) {
  script::SourceManager sources;
  script::Diagnostics diagnostics;
  script::Program program = script::loadScript(options.script, sources, diagnostics, options.limits);
  if (diagnostics.hasErrors()) {
    printDiagnostics(diagnostics, sources, options.quiet);
    return kExitFailure;
  }
  RenderPlan plan;
  if (const int status = planOutputs(options, program, diagnostics, sources, plan); status != kExitOk) return status;

  std::unique_ptr<tbb::global_control> threadLimit;
  if (options.threads > 0) threadLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, options.threads);
  // OpenEXR compresses on a pool of its own, sized here too.
  image::setWriterThreads(options.threads);
  // Embree builds its BVHs on TBB as well; both limits keep a --threads 1 render on one core.
  std::string deviceConfig = options.threads > 0 ? "threads=" + std::to_string(options.threads) : "";
  mesh::EmbreeDevice device(deviceConfig.c_str());
  shot::Shot shot(program, device, diagnostics, options.view == "skeleton");
  printDiagnostics(diagnostics, sources, options.quiet);  // warnings (not with -q), and asset errors
  if (diagnostics.hasErrors()) return kExitFailure;

  std::vector<int> frames;
  std::optional<Chunk> chunk;
  if (const int status = planFrames(options, shot, plan.pattern, frames, chunk); status != kExitOk) return status;
  if (options.listMissing) return listMissingFrames(plan.targets, frames);

  std::unique_ptr<RecordLog> record;
  if (!options.record.empty()) {
    try {
      record = std::make_unique<RecordLog>(options.record, processEnvironment(), chunk);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "handfactory: error: %s\n", e.what());
      return kExitFailure;
    }
  }
  SequenceRender sequence(options, shot, plan, frames, std::move(record));
  return sequence.run();
}

int runCheck(const CheckOptions& options) {
  // The assets are loaded and the contacts solved too: a script whose files are broken is not clean.
  if (options.mesh && options.format == "json" && options.contacts) {
    std::fprintf(stderr, "handfactory: error: --format json: one JSON document at a time; run check --contacts and check --mesh apart\n");
    return kExitUsage;
  }
  if (options.format == "json" && !options.mesh && !options.contacts) {
    std::fprintf(stderr, "handfactory: error: --format json needs --mesh or --contacts\n");
    return kExitUsage;
  }
  if (options.format == "json" && options.contacts && (options.vertices || options.maxDepth >= 0)) {
    std::fprintf(stderr, "handfactory: error: --format json: --vertices and --max-depth belong to the text report of check --contacts\n");
    return kExitUsage;
  }
  std::unique_ptr<shot::LoadedShot> loaded;
  if (!options.mesh) loaded = shot::loadShot(options.script, options.limits);
  else if (const int status = loadMeshShot(options, loaded); status != kExitOk) return status;
  const script::Diagnostics& diagnostics = loaded->diagnostics;
  printDiagnostics(diagnostics, loaded->sources, false);
  // The shot exists whenever the script itself resolved. Its own errors (an asset that did not load,
  // an AUTO_* that found no angle: reported above) leave the rest of it as good as without them, so
  // the report shows everything else.
  int status = kExitOk;
  if (loaded->shot && options.format != "json") reportClips(*loaded->shot, stdout);
  if (options.contacts && loaded->shot) status = reportContacts(*loaded->shot, options);
  if (options.strict && loaded->shot && strictContactStatus(*loaded->shot, options) != kExitOk) status = kExitFailure;
  if (options.mesh && loaded->shot && reportMesh(*loaded->shot, options) != kExitOk) status = kExitFailure;
  if (diagnostics.hasErrors()) {
    std::fprintf(stderr, "%s: %d error%s, %d warning%s\n", options.script.c_str(), diagnostics.errorCount(),
                 diagnostics.errorCount() == 1 ? "" : "s", diagnostics.warningCount(), diagnostics.warningCount() == 1 ? "" : "s");
    return kExitFailure;
  }
  if (status != kExitOk) return status;
  // With --format json, stdout holds the JSON document alone.
  std::fprintf(options.format == "json" ? stderr : stdout, "%s: ok (%d warning%s)\n", options.script.c_str(), diagnostics.warningCount(),
               diagnostics.warningCount() == 1 ? "" : "s");
  return kExitOk;
}

}  // namespace hf::app
