// handfactory check --mesh: the hands' skin measured per frame and per joint region (self-
// intersections, volume against rest, triangle shape, shading normals against the surface), as a
// table a TD reads at a glance or as JSON (docs/cli.md has the schema).
#include "app/commands.h"
#include "app/frame_list.h"
#include "shot/shot.h"
#include "shot/skin_inspection.h"
#include "script/parser.h"
#include "script/resolve.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace hf::app {

namespace {

// --deform's word as a DEFORM command of its own, resolved by the script's own DEFORM handler (so a
// mode the language gains is one here too, with the same message for a word it does not know).
// The command, or nullopt with the resolver's message in `error`.
std::optional<script::RawCommand> deformCommand(const std::string& mode, script::SourceManager& sources, std::string* error) {
  const script::SourceFile& file = sources.addText("--deform", "DEFORM " + mode + "\n");
  script::Diagnostics diagnostics;
  std::vector<script::RawCommand> commands = script::parseCommands(file, diagnostics);
  if (!diagnostics.hasErrors() && commands.size() == 1 && commands[0].args.size() == 1) {
    script::resolveCommands(commands, "--deform", diagnostics);
    if (!diagnostics.hasErrors()) return commands[0];
  }
  *error = "--deform: ";
  for (const script::Diagnostic& d : diagnostics.all())
    if (d.severity == script::Severity::Error) {
      *error += d.message;
      return std::nullopt;
    }
  *error += "expected one DEFORM mode, got '" + mode + "'";
  return std::nullopt;
}

// The frames to measure: --frames, else the keyframes (or --every-frame); (frame, key or -1), a
// keyframe named by its key whichever way it was chosen.
std::vector<std::pair<int, int>> meshFrames(const shot::Shot& shot, const CheckOptions& options) {
  const std::vector<std::pair<int, int>> keyed = checkFrames(shot, false);
  if (options.frames.empty() && !options.everyFrame) return keyed;
  std::vector<int> list;
  if (options.frames.empty()) {
    for (const auto& [frame, key] : checkFrames(shot, true)) list.push_back(frame);
  } else {
    std::string error;
    list = parseFrameList(options.frames, &error).value_or(std::vector<int>{});  // checked by loadMeshShot
  }
  std::vector<std::pair<int, int>> frames;
  for (int frame : list) {
    int key = -1;
    for (const auto& [f, k] : keyed)
      if (f == frame) key = k;
    frames.push_back({frame, key});
  }
  return frames;
}

std::string percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof text, "%+.1f %%", 100.0 * fraction);
  return text;
}

// One hand's table: a line per region, the whole skin last.
void printHandTable(const shot::HandMeasure& hand) {
  std::printf("  %s skin: %zu vertices, %zu triangles%s\n", script::kSideNames[static_cast<int>(hand.side)].data(), hand.vertices, hand.triangles,
              hand.posed ? "" : " (at rest)");
  std::printf("    %-22s %-24s %6s %6s %6s %8s %8s %8s %13s  %s\n", "region", "joint", "tris", "pairs", "folds", "contacts", "volume", "slivers",
              "min angle p1/med", "normal lean med/p95/p99/max");
  for (const shot::RegionMeasure& r : hand.regions) {
    char angles[40], lean[64];
    std::snprintf(angles, sizeof angles, "%5.1f /%5.1f", r.quality.minimumAngle.p1, r.quality.minimumAngle.median);
    std::snprintf(lean, sizeof lean, "%5.2f /%5.2f /%5.2f /%6.2f", r.normalDeviation.median, r.normalDeviation.p95, r.normalDeviation.p99,
                  r.normalDeviation.max);
    char slivers[32];
    std::snprintf(slivers, sizeof slivers, "%.1f %%", 100.0 * r.quality.sliverShare);
    std::printf("    %-22s %-24s %6zu %6zu %6zu %8zu %8s %8s %13s   %s\n", r.label.c_str(), r.wholeSkin ? "" : r.name.c_str(), r.triangles,
                r.intersectingPairs, r.foldPairs, r.contactPairs, percent(r.volumeChange).c_str(), slivers, angles, lean);
  }
}

nlohmann::json angleJson(const mesh::AngleSummary& s, bool full) {
  nlohmann::json j = {{"count", s.count}, {"min", s.min}, {"p1", s.p1}, {"median", s.median}};
  if (full) {
    j["p95"] = s.p95;
    j["p99"] = s.p99;
    j["max"] = s.max;
  }
  return j;
}

nlohmann::json handJson(const shot::HandMeasure& hand) {
  nlohmann::json regions = nlohmann::json::array();
  for (const shot::RegionMeasure& r : hand.regions) {
    nlohmann::json contactsWith = nlohmann::json::object();
    for (std::size_t p = 0; p < shot::kSkinPartLabels.size(); ++p)
      if (r.contactsWith[p] > 0) contactsWith[std::string(shot::kSkinPartLabels[p])] = r.contactsWith[p];
    regions.push_back({{"name", r.name},
                       {"label", r.label},
                       {"kind", r.wholeSkin ? "skin" : r.wholeFinger ? "finger" : "joint"},
                       {"triangles", r.triangles},
                       {"intersecting_pairs", r.intersectingPairs},
                       {"fold_pairs", r.foldPairs},
                       {"contact_pairs", r.contactPairs},
                       {"contacts_with", contactsWith},
                       {"rest_volume_cm3", r.restVolume * 1e6},
                       {"volume_cm3", r.volume * 1e6},
                       {"volume_change", r.volumeChange},
                       {"slivers", r.quality.slivers},
                       {"sliver_share", r.quality.sliverShare},
                       {"min_angle", angleJson(r.quality.minimumAngle, false)},
                       {"normal_deviation", angleJson(r.normalDeviation, true)}});
  }
  return {{"side", script::kSideNames[static_cast<int>(hand.side)]}, {"posed", hand.posed}, {"vertices", hand.vertices},
          {"triangles", hand.triangles}, {"regions", regions}};
}

nlohmann::json handsJson(const std::vector<shot::HandMeasure>& hands) {
  nlohmann::json out = nlohmann::json::array();
  for (const shot::HandMeasure& hand : hands) out.push_back(handJson(hand));
  return out;
}

}  // namespace

int loadMeshShot(const CheckOptions& options, std::unique_ptr<shot::LoadedShot>& loaded) {
  std::string error;
  if (!options.frames.empty() && !parseFrameList(options.frames, &error)) {
    std::fprintf(stderr, "handfactory: error: --frames: %s\n", error.c_str());
    return kExitUsage;
  }
  loaded = std::make_unique<shot::LoadedShot>();
  std::optional<script::RawCommand> override;
  if (!options.deform.empty() && !(override = deformCommand(options.deform, loaded->sources, &error))) {
    std::fprintf(stderr, "handfactory: error: %s\n", error.c_str());
    loaded.reset();
    return kExitUsage;
  }
  // The script as loadScript reads it, with --deform's command after its own DEFORM (the last wins).
  std::vector<script::RawCommand> commands;
  if (const script::SourceFile* file = loaded->sources.load(options.script, &error)) {
    commands = script::parseCommands(*file, loaded->sources, loaded->diagnostics, options.limits);
  } else {
    const script::SourceFile& name = loaded->sources.addText(options.script, "");
    loaded->diagnostics.error({name.displayPath, 0, 0}, 1, "cannot read script: " + error);
  }
  if (override) commands.push_back(*override);
  if (!loaded->diagnostics.hasErrors()) loaded->program = script::resolveCommands(commands, options.script, loaded->diagnostics, options.limits);
  if (!loaded->diagnostics.hasErrors()) loaded->shot = std::make_unique<shot::Shot>(loaded->program, loaded->device, loaded->diagnostics);
  return kExitOk;
}

int reportMesh(shot::Shot& shot, const CheckOptions& options) {
  // The mode measured: the resolved program's (the script's DEFORM, or --deform's after it).
  const std::string deformName(script::kDeformModeNames[static_cast<int>(shot.program().deform)]);
  if (shot.hands().empty()) {
    std::fprintf(stderr, "%s: check --mesh: the script has no HAND, so there is no skin to measure\n", options.script.c_str());
    return kExitFailure;
  }
  const bool json = options.format == "json";
  const bool progress = isatty(STDERR_FILENO) != 0;
  const double fps = shot.timeline().fps();
  const shot::SkinInspection inspection(shot);
  const std::vector<std::pair<int, int>> frames = meshFrames(shot, options);
  nlohmann::json document = {{"script", options.script}, {"deform", deformName}, {"sliver_degrees", shot::SkinInspection::kSliverDegrees}};
  const std::vector<shot::HandMeasure> rest = inspection.measureRest(shot);
  if (json) {
    document["rest"] = handsJson(rest);
  } else {
    std::printf("mesh of %s (DEFORM %s, %s)\n", options.script.c_str(), deformName.c_str(),
                !options.frames.empty() ? ("frames " + options.frames).c_str() : options.everyFrame ? "every frame" : "at each keyframe");
    std::printf("rest mesh, its own normals\n");
    for (const shot::HandMeasure& hand : rest) printHandTable(hand);
  }
  nlohmann::json frameList = nlohmann::json::array();
  for (std::size_t n = 0; n < frames.size(); ++n) {
    const auto [frame, key] = frames[n];
    const auto start = std::chrono::steady_clock::now();
    shot.prepareFrame(frame);
    const std::vector<shot::HandMeasure> hands = inspection.measure(shot);
    if (json) {
      frameList.push_back({{"frame", frame}, {"key", key >= 0 ? nlohmann::json(key) : nlohmann::json()}, {"time", frame / fps}, {"hands", handsJson(hands)}});
    } else {
      if (key >= 0) std::printf("frame %d (key %d, %.6g s)\n", frame, key, frame / fps);
      else std::printf("frame %d (%.6g s)\n", frame, frame / fps);
      for (const shot::HandMeasure& hand : hands) printHandTable(hand);
    }
    std::fflush(stdout);
    if (progress)
      std::fprintf(stderr, "check --mesh: frame %d measured (%zu/%zu) in %.2f s\n", frame, n + 1, frames.size(),
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  if (json) {
    document["frames"] = frameList;
    std::printf("%s\n", document.dump(2).c_str());
  }
  return kExitOk;
}

}  // namespace hf::app
