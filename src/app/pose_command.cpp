#include "anim/timeline.h"
#include "app/commands.h"
#include "app/shot.h"
#include "model/embree_device.h"
#include "script/resolve.h"

#include <memory>

#include <cstdio>
#include <string>
#include <vector>

namespace hf::app {

namespace {
std::string jsonString(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}
}  // namespace

int runPose(const PoseOptions& options) {
  script::SourceManager sources;
  script::Diagnostics diagnostics;
  script::Program program = script::loadScript(options.script, sources, diagnostics);
  std::string messages = diagnostics.format(sources);
  if (!messages.empty()) std::fputs(messages.c_str(), stderr);
  if (diagnostics.hasErrors()) return kExitFailure;
  if (options.format != "table" && options.format != "json") {
    std::fprintf(stderr, "handfactory: error: --format must be table or json, got '%s'\n", options.format.c_str());
    return kExitUsage;
  }

  // --joint takes a joint ("RIGHT.INDEX.KNUCKLES2": all its angles), a parameter
  // ("RIGHT.WRIST.FLEXION") or a group ("CAMERA", "RIGHT.INDEX").
  std::string filter = script::toUpper(options.joint);
  std::vector<const script::Track*> tracks;
  for (const script::Track& track : program.tracks) {
    bool match = filter.empty() || track.name == filter || track.name.rfind(filter + ".", 0) == 0;
    if (match) tracks.push_back(&track);
  }
  if (tracks.empty()) {
    std::vector<std::string> names;
    for (const script::Track& track : program.tracks) {
      names.push_back(track.name);
      std::size_t dot = track.name.rfind('.');
      if (dot != std::string::npos) names.push_back(track.name.substr(0, dot));
    }
    std::vector<std::string_view> views(names.begin(), names.end());
    std::fprintf(stderr, "handfactory: error: --joint: no joint or parameter '%s'%s\n", options.joint.c_str(),
                 script::didYouMean(options.joint, views).c_str());
    return kExitUsage;
  }

  // AUTO_* keys are solved against the hands and objects: that needs the whole shot.
  std::unique_ptr<model::EmbreeDevice> device;
  std::unique_ptr<Shot> shot;
  if (!program.contacts.empty()) {
    device = std::make_unique<model::EmbreeDevice>();
    script::Diagnostics shotDiagnostics;  // the shot's own: the script's are printed above
    shot = std::make_unique<Shot>(program, *device, shotDiagnostics);
    messages = shotDiagnostics.format(sources);
    if (!messages.empty()) std::fputs(messages.c_str(), stderr);
    if (shotDiagnostics.hasErrors()) return kExitFailure;
    program = shot->program();  // with the solved keys
    tracks.clear();
    for (const script::Track& track : program.tracks)
      if (filter.empty() || track.name == filter || track.name.rfind(filter + ".", 0) == 0) tracks.push_back(&track);
  }
  anim::Timeline timeline(program);
  double time = timeline.frameTime(options.frame);
  if (options.format == "json") {
    std::printf("{\n  \"script\": %s,\n  \"frame\": %d,\n  \"time\": %s,\n  \"parameters\": {\n", jsonString(options.script).c_str(), options.frame,
                number(time).c_str());
    for (std::size_t i = 0; i < tracks.size(); ++i)
      std::printf("    %s: %s%s\n", jsonString(tracks[i]->name).c_str(), number(timeline.evaluate(*tracks[i], time)).c_str(),
                  i + 1 < tracks.size() ? "," : "");
    std::printf("  }\n}\n");
    return kExitOk;
  }
  std::size_t width = 0;
  for (const script::Track* track : tracks) width = std::max(width, track->name.size());
  std::printf("frame %d (%s s)\n", options.frame, number(time).c_str());
  for (const script::Track* track : tracks) {
    const char* keyed = track->keys.empty() ? "" : "  keyed";
    std::printf("  %-*s  %10s%s\n", static_cast<int>(width), track->name.c_str(), number(timeline.evaluate(*track, time)).c_str(), keyed);
  }
  return kExitOk;
}

}  // namespace hf::app
