// handfactory export SCRIPT -o shot.glb [--frames LIST]: the animated shot as one glTF binary
// (export/gltf_export.h, docs/interop.md).
#include "app/commands.h"
#include "app/frame_list.h"
#include "export/gltf_export.h"
#include "shot/frame_setup.h"
#include "shot/shot.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

namespace hf::app {

int runExport(const ExportOptions& options) {
  namespace fs = std::filesystem;
  // The command line first: a bad frame list or output fails before the shot is built.
  std::vector<int> frames;
  if (!options.frames.empty()) {
    std::string error;
    std::optional<std::vector<int>> list = parseFrameList(options.frames, &error);
    if (!list) {
      std::fprintf(stderr, "handfactory: error: --frames: %s\n", error.c_str());
      return kExitUsage;
    }
    frames = std::move(*list);
  }
  if (options.output.empty()) {
    std::fprintf(stderr, "handfactory: error: -o: the output file must be named\n");
    return kExitUsage;
  }
  const fs::path output(options.output);
  std::error_code ec;
  if (fs::is_directory(output, ec)) {
    std::fprintf(stderr, "handfactory: error: cannot write %s: it is a directory\n", options.output.c_str());
    return kExitFailure;
  }
  if (const fs::path parent = output.parent_path(); !parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec) {
      std::fprintf(stderr, "handfactory: error: cannot write %s: cannot create the folder %s (%s)\n", options.output.c_str(),
                   parent.string().c_str(), ec.message().c_str());
      return kExitFailure;
    }
  }

  const std::unique_ptr<shot::LoadedShot> loaded = shot::loadShot(options.script, options.limits);
  const std::string messages = loaded->diagnostics.format(loaded->sources);
  if (!messages.empty()) std::fputs(messages.c_str(), stderr);
  if (loaded->diagnostics.hasErrors()) return kExitFailure;
  shot::Shot& shot = *loaded->shot;
  if (frames.empty()) {
    const auto [first, last] = shot.timeline().frameRange();
    for (int f = first; f <= last; ++f) frames.push_back(f);
  }
  exporter::GltfExportOptions exportOptions;
  exportOptions.frames = frames;
  const render::RenderSettings settings = shot::renderSettings(shot.program());
  exportOptions.width = settings.width;
  exportOptions.height = settings.height;
  exporter::GltfExportReport report;
  try {
    const std::vector<unsigned char> bytes = exporter::exportGlb(shot, exportOptions, &report);
    exporter::writeFileAtomically(output, bytes);
  } catch (const exporter::ExportError& e) {
    std::fprintf(stderr, "handfactory: error: %s\n", e.what());
    return kExitFailure;
  }
  if (!options.quiet) {
    for (const std::string& note : report.notes) std::printf("note: %s\n", note.c_str());
    const double perFrame = double(report.frameBytes) / report.frames;
    const double raw = 12.0 * double(report.handVertices);
    std::printf("wrote %s: %d frames (%s), %zu bytes; %zu hand vertices; %.0f bytes of animation data per frame (%.2fx the raw float "
                "positions, %zu x 12 bytes); deltas: %d dense, %d sparse, %d empty\n",
                options.output.c_str(), report.frames, formatFrameList(frames).c_str(), report.bytes, report.handVertices, perFrame,
                raw > 0 ? perFrame / raw : 0.0, report.handVertices, report.denseDeltas, report.sparseDeltas, report.emptyDeltas);
  }
  return kExitOk;
}

}  // namespace hf::app
