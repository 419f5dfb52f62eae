// The resolver's shared context: set-up, the command table, dispatch, the limits on keys and
// declarations, and key writing. The handlers are in resolve_*.cpp (resolver.h says which).
#include "script/resolve.h"

#include "script/keywords.h"
#include "script/resolver.h"

#include <algorithm>

namespace hf::script {

Resolver::Resolver(const std::filesystem::path& scriptPath, Diagnostics& diagnostics, const ResourceLimits& limits)
    : diagnostics_(diagnostics), limits_(limits) {
  program_.scriptPath = scriptPath;
  program_.limits = limits;
  scriptDir_ = scriptPath.parent_path();
  auto makeTrack = [&](std::string name, double rest) {
    program_.tracks.push_back({std::move(name), rest, {}});
    return static_cast<int>(program_.tracks.size()) - 1;
  };
  // Default camera: a three-quarter view of the origin from eye height, 40 degrees vertical.
  const double eye[3] = {0.0, 1.2, 3.5}, lookAt[3] = {0.0, 0.3, 0.0}, up[3] = {0.0, 1.0, 0.0};
  static constexpr const char* kAxes[3] = {"X", "Y", "Z"};
  for (int i = 0; i < 3; ++i) {
    program_.camera.eye[i] = makeTrack(std::string("CAMERA.EYE.") + kAxes[i], eye[i]);
    program_.camera.lookAt[i] = makeTrack(std::string("CAMERA.LOOKAT.") + kAxes[i], lookAt[i]);
    program_.camera.up[i] = makeTrack(std::string("CAMERA.UP.") + kAxes[i], up[i]);
  }
  program_.camera.fov = makeTrack("CAMERA.FOV", 40.0);
  program_.camera.focal = makeTrack("CAMERA.FOCAL", 0.0);
  program_.camera.fStop = makeTrack("CAMERA.FSTOP", 0.0);
  program_.camera.focus = makeTrack("CAMERA.FOCUS", 0.0);
  // program_ starts with every joint's default settings (defaultJointSettings); its parameters'
  // tracks follow the camera's.
  for (JointSettings& settings : program_.joints) {
    for (int d = 0; d < kDofCount; ++d) {
      Dof dof = static_cast<Dof>(d);
      if (hasDof(settings.joint.kind, dof)) settings.tracks[d] = makeTrack(parameterName(settings.joint, dof), 0.0);
    }
  }
  sortedKeys_.assign(program_.tracks.size(), 0);
}

void Resolver::run(const std::vector<RawCommand>& commands) {
  if (!commands.empty()) scriptFile_ = commands.front().name.loc.file;
  for (const RawCommand& command : commands) dispatch(command);
  finish();
}

std::span<const Resolver::CommandInfo> Resolver::table() {
  static const std::vector<CommandInfo> commands = {
      {"FPS", &Resolver::fps},
      {"KEY", &Resolver::key},
      {"FRAMES", &Resolver::frames},
      {"RESOLUTION", &Resolver::resolution},
      {"SAMPLES", &Resolver::samples},
      {"OUTPUT", &Resolver::output},
      {"BACKGROUND", &Resolver::background},
      {"AMBIENT", &Resolver::ambient},
      {"ENVIRONMENT", &Resolver::environment},
      {"OCCLUSION", &Resolver::occlusion},
      {"CAMERA", &Resolver::camera},
      {"SHUTTER", &Resolver::shutter},
      {"LIGHT", &Resolver::light},
      {"OBJECT", &Resolver::object},
      {"MATERIAL", &Resolver::material},
      {"SHOULDER", &Resolver::shoulder},
      {"ELBOW", &Resolver::elbow},
      {"WRIST", &Resolver::wrist},
      {"FINGER1", &Resolver::finger1},
      {"FINGER23", &Resolver::finger23},
      {"OBJECTS", &Resolver::objects},
      {"AUTO_WRIST", &Resolver::autoWrist},
      {"AUTO_F_1", &Resolver::autoFinger1},
      {"AUTO_F_2_3", &Resolver::autoFinger23},
      {"REACH", &Resolver::reach},
      {"GRASP", &Resolver::grasp},
      {"HAND", &Resolver::hand},
      {"ACTOR", &Resolver::actor},
      {"JOINT", &Resolver::joint},
      {"DEFORM", &Resolver::deform},
      {"CONTACT_SKIN", &Resolver::contactSkin},
      {"RIG", &Resolver::rig},
      {"ANIMATION", &Resolver::animation},
      {"ASSETS", &Resolver::assets},
  };
  return commands;
}

void Resolver::dispatch(const RawCommand& command) {
  std::string upper = toUpper(command.name.text);
  for (const CommandInfo& info : table()) {
    if (info.name != upper) continue;
    ArgReader args(command, diagnostics_);
    (this->*info.handler)(args);
    return;
  }
  diagnostics_.error(command.name.loc, command.name.length,
                     "unknown command '" + command.name.text + "'" + didYouMean(command.name.text, builtinCommands()));
  noteExpansion(command, diagnostics_);
}

bool Resolver::admitKeys(ArgReader& args, std::size_t count) {
  if (keysRefused_) return false;
  if (count > limits_.keys - std::min(keysWritten_, limits_.keys)) {
    keysRefused_ = true;
    args.fail(args.command().name.loc, args.command().name.length,
              args.keyword() + ": this command writes " + std::to_string(count) + " key" + (count == 1 ? "" : "s") + ", which makes " +
                  std::to_string(keysWritten_ + count) + " keys written in all (overrides included), more than allowed: " +
                  raiseLimitHint("keys", limits_.keys));
    return false;
  }
  keysWritten_ += count;
  return true;
}

bool Resolver::admitDeclaration(ArgReader& args, std::size_t count, std::uint64_t limit, std::string_view limitName, bool& refused) {
  if (count < limit) return true;
  if (!refused)
    args.fail(args.command().name.loc, args.command().name.length,
              args.keyword() + ": more than " + std::to_string(limit) + " " + std::string(limitName) + ": " + raiseLimitHint(limitName, limit));
  refused = true;
  return false;
}

// Writes `value` at the keys of a loop (ascending) on a track. Overrides are
// deduplicated as they come, so a track holds about twice its distinct keys at most however
// often a script overrides them (the report's 422-byte script wrote billions): its keys are a
// sorted, unique prefix of sortedKeys_[track] entries, then the keys written since in script
// order, merged into the prefix when they outnumber it (O(n log n) over the whole script; keys
// written in increasing order, the usual case, join the prefix at once).
void Resolver::writeKeys(int trackIndex, const KeyLoop& keys, double value, const FileLoc& loc) {
  Track& track = program_.tracks[static_cast<std::size_t>(trackIndex)];
  std::size_t& sorted = sortedKeys_[static_cast<std::size_t>(trackIndex)];
  const bool ascending = sorted == track.keys.size() && (track.keys.empty() || keys.first > track.keys.back().key);
  for (int k = keys.first; k <= keys.last; k += keys.step) track.keys.push_back({k, value, loc});
  if (ascending) sorted = track.keys.size();
  else if (track.keys.size() - sorted > std::max<std::size_t>(sorted, 4096)) mergeKeys(trackIndex);
}

// Merges a track's pending keys into its sorted prefix; of several values for one key the last
// written wins.
void Resolver::mergeKeys(int trackIndex) {
  Track& track = program_.tracks[static_cast<std::size_t>(trackIndex)];
  std::size_t& sorted = sortedKeys_[static_cast<std::size_t>(trackIndex)];
  if (sorted == track.keys.size()) return;
  const auto pending = track.keys.begin() + static_cast<std::ptrdiff_t>(sorted);
  std::stable_sort(pending, track.keys.end(), [](const ScalarKey& a, const ScalarKey& b) { return a.key < b.key; });
  std::vector<ScalarKey> merged;
  merged.reserve(track.keys.size());
  auto older = track.keys.begin();
  auto newer = pending;
  while (older != pending || newer != track.keys.end()) {
    const bool takeOlder = newer == track.keys.end() || (older != pending && older->key < newer->key);
    if (!takeOlder && older != pending && older->key == newer->key) ++older;  // overridden
    const ScalarKey& next = takeOlder ? *older++ : *newer++;
    if (!merged.empty() && merged.back().key == next.key) merged.back() = next;  // a later write of the same key
    else merged.push_back(next);
  }
  track.keys = std::move(merged);
  sorted = track.keys.size();
}

std::optional<std::filesystem::path> Resolver::existingFile(ArgReader& args, const Token& token) {
  std::filesystem::path file(token.text);
  std::filesystem::path resolved = file.is_absolute() ? file : scriptDir_ / file;
  std::error_code ec;
  if (token.text.empty() || !std::filesystem::is_regular_file(resolved, ec)) {
    args.fail(token.loc, token.length, args.keyword() + ": cannot find file '" + resolved.string() + "'");
    return std::nullopt;
  }
  return resolved;
}

Program resolveCommands(const std::vector<RawCommand>& commands, const std::filesystem::path& scriptPath, Diagnostics& diagnostics,
                        const ResourceLimits& limits) {
  Resolver resolver(scriptPath, diagnostics, limits);
  resolver.run(commands);
  return resolver.take();
}

Program loadScript(const std::filesystem::path& path, SourceManager& sources, Diagnostics& diagnostics, const ResourceLimits& limits) {
  std::string error;
  const SourceFile* file = sources.load(path, &error);
  if (!file) {
    // The path string must outlive the diagnostic: keep it in the source manager.
    const SourceFile& name = sources.addText(path.string(), "");
    diagnostics.error({name.displayPath, 0, 0}, 1, "cannot read script: " + error);
    Program empty;
    empty.scriptPath = path;
    empty.limits = limits;
    return empty;
  }
  return resolveCommands(parseCommands(*file, sources, diagnostics, limits), path, diagnostics, limits);
}

}  // namespace hf::script
