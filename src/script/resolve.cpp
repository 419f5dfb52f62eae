#include "script/resolve.h"

#include "script/frame_budget.h"
#include "script/keywords.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <unordered_map>

namespace hf::script {

namespace {

constexpr int kMaxKey = 1'000'000;       // keyframe numbers are 0..kMaxKey
constexpr int kMaxKeysPerCommand = 100'000;
constexpr int kMaxResolution = 16384;
constexpr int kMaxSamples = 4096;
constexpr double kMaxCoordinate = 1e6;  // metres, for positions, directions and camera values
constexpr double kMaxTime = 1e6;        // seconds: with FPS <= 1000 every frame number fits an int

// Reads one command's arguments in order. The first problem is reported and the reader goes
// "bad": later reads return nothing, so one mistake gives one message, not a cascade.
class ArgReader {
 public:
  ArgReader(const RawCommand& command, Diagnostics& diagnostics)
      : command_(command), diagnostics_(diagnostics), keyword_(toUpper(command.name.text)) {}

  bool ok() const { return ok_; }
  bool atEnd() const { return next_ >= command_.args.size(); }
  std::size_t remaining() const { return command_.args.size() - std::min(next_, command_.args.size()); }
  const std::string& keyword() const { return keyword_; }
  const RawCommand& command() const { return command_; }

  // The next word, or nullptr (reported as missing `what`).
  const Token* word(std::string_view what) {
    if (!ok_) return nullptr;
    if (atEnd()) {
      fail(command_.endLoc, 1, keyword_ + ": missing " + std::string(what));
      return nullptr;
    }
    return &command_.args[next_++];
  }

  // Upper-case text of the next word if it is one of `choices` (an error with a hint otherwise).
  std::optional<std::string> choice(std::string_view what, std::span<const std::string_view> choices) {
    const Token* token = word(what);
    if (!token) return std::nullopt;
    std::string upper = toUpper(token->text);
    for (std::string_view c : choices)
      if (upper == c) return upper;
    std::string expected;
    for (std::size_t i = 0; i < choices.size(); ++i) expected += (i ? (i + 1 == choices.size() ? " or " : ", ") : "") + std::string(choices[i]);
    fail(token->loc, token->length,
         keyword_ + ": expected " + std::string(what) + " (" + expected + "), got '" + token->text + "'" +
             didYouMean(token->text, choices));
    return std::nullopt;
  }

  // A finite number.
  std::optional<double> number(std::string_view what) {
    const Token* token = word(what);
    if (!token) return std::nullopt;
    double value = 0;
    const char* begin = token->text.data();
    const char* end = begin + token->text.size();
    if (begin != end && *begin == '+') ++begin;  // from_chars refuses a leading '+'
    auto [ptr, ec] = std::from_chars(begin, end, value);
    if (token->quoted || ec == std::errc::invalid_argument || ptr != end || begin == end) {
      fail(token->loc, token->length, keyword_ + ": " + std::string(what) + " must be a number, got '" + token->text + "'");
      return std::nullopt;
    }
    if (ec == std::errc::result_out_of_range || !std::isfinite(value)) {
      fail(token->loc, token->length, keyword_ + ": " + std::string(what) + " must be a finite number, got '" + token->text + "'");
      return std::nullopt;
    }
    return value;
  }

  // A number within [lo, hi].
  std::optional<double> number(std::string_view what, double lo, double hi) {
    std::size_t index = next_;
    std::optional<double> value = number(what);
    if (value && (*value < lo || *value > hi)) {
      const Token& token = command_.args[index];
      fail(token.loc, token.length, keyword_ + ": " + std::string(what) + " must be in [" + formatNumber(lo) + ", " + formatNumber(hi) + "], got " + token.text);
      return std::nullopt;
    }
    return value;
  }

  // A whole number within [lo, hi].
  std::optional<int> integer(std::string_view what, int lo, int hi) {
    std::size_t index = next_;
    std::optional<double> value = number(what);
    if (!value) return std::nullopt;
    const Token& token = command_.args[index];
    if (*value != std::floor(*value)) {
      fail(token.loc, token.length, keyword_ + ": " + std::string(what) + " must be a whole number, got " + token.text);
      return std::nullopt;
    }
    if (*value < lo || *value > hi) {
      fail(token.loc, token.length, keyword_ + ": " + std::string(what) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + token.text);
      return std::nullopt;
    }
    return static_cast<int>(*value);
  }

  // Coordinates are limited to +-1e6 (a thousand kilometres): a float holds them, their squares
  // do not overflow, and no scene needs more.
  std::optional<Vec3f> vec3(std::string_view what) {
    std::optional<double> x = number(std::string(what) + " x", -kMaxCoordinate, kMaxCoordinate);
    std::optional<double> y = number(std::string(what) + " y", -kMaxCoordinate, kMaxCoordinate);
    std::optional<double> z = number(std::string(what) + " z", -kMaxCoordinate, kMaxCoordinate);
    if (!x || !y || !z) return std::nullopt;
    return Vec3f(static_cast<float>(*x), static_cast<float>(*y), static_cast<float>(*z));
  }

  std::optional<Color3f> color(std::string_view what) {
    std::optional<double> r = number(std::string(what) + " red", 0, 1e6);
    std::optional<double> g = number(std::string(what) + " green", 0, 1e6);
    std::optional<double> b = number(std::string(what) + " blue", 0, 1e6);
    if (!r || !g || !b) return std::nullopt;
    return Color3f(static_cast<float>(*r), static_cast<float>(*g), static_cast<float>(*b));
  }

  // The upper-case next word, without consuming it, or "" at the end.
  std::string peekUpper() const { return atEnd() ? std::string() : toUpper(command_.args[next_].text); }
  const Token* peek() const { return atEnd() ? nullptr : &command_.args[next_]; }

  // Reports any words left over.
  void expectEnd() {
    if (!ok_ || atEnd()) return;
    const Token& extra = command_.args[next_];
    fail(extra.loc, extra.length, keyword_ + ": unexpected extra argument '" + extra.text + "'");
  }

  void fail(const FileLoc& loc, int length, std::string message) {
    if (!ok_) return;
    diagnostics_.error(loc, length, std::move(message));
    noteExpansion(command_, diagnostics_);
    ok_ = false;
  }
  void warn(const FileLoc& loc, int length, std::string message) {
    diagnostics_.warning(loc, length, std::move(message));
    noteExpansion(command_, diagnostics_);
  }

  // A keyword from a fixed list, returned as its index.
  template <std::size_t N>
  std::optional<int> pick(std::string_view what, const std::array<std::string_view, N>& words) {
    std::optional<std::string> word = choice(what, std::span<const std::string_view>(words.data(), N));
    if (!word) return std::nullopt;
    return static_cast<int>(std::find(words.begin(), words.end(), *word) - words.begin());
  }

  static std::string formatNumber(double value) {
    char buffer[32];
    auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, ec == std::errc() ? ptr : buffer);
  }

 private:
  const RawCommand& command_;
  Diagnostics& diagnostics_;
  std::string keyword_;
  std::size_t next_ = 0;
  bool ok_ = true;
};

// <key1> <key2> <step>: the keyframe numbers key1, key1+step, ..., up to key2 (DESIGN 3.1). Kept
// as the loop, not its keys: a command's keys are counted against the limits before any is made.
struct KeyLoop {
  int first = 0, last = 0, step = 1;
  std::size_t count() const { return static_cast<std::size_t>((last - first) / step) + 1; }
};
std::optional<KeyLoop> readKeyLoop(ArgReader& args) {
  std::optional<int> key1 = args.integer("key1", 0, kMaxKey);
  const Token* key2Token = args.peek();
  std::optional<int> key2 = args.integer("key2", 0, kMaxKey);
  const Token* stepToken = args.peek();
  std::optional<int> step = args.integer("step", 1, kMaxKey);
  if (!key1 || !key2 || !step) return std::nullopt;
  if (*key2 < *key1) {
    args.fail(key2Token->loc, key2Token->length, args.keyword() + ": key2 (" + std::to_string(*key2) + ") is before key1 (" + std::to_string(*key1) + ")");
    return std::nullopt;
  }
  if ((*key2 - *key1) / *step + 1 > kMaxKeysPerCommand) {
    args.fail(stepToken->loc, stepToken->length, args.keyword() + ": the loop makes more than " + std::to_string(kMaxKeysPerCommand) + " keys");
    return std::nullopt;
  }
  return KeyLoop{*key1, *key2, *step};
}

class Resolver {
 public:
  Resolver(const std::filesystem::path& scriptPath, Diagnostics& diagnostics, const ResourceLimits& limits)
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
    for (int i = 0; i < kJointCount; ++i) {
      JointSettings settings;
      settings.joint = jointAt(i);
      settings.name = jointName(settings.joint);
      bool finger = static_cast<int>(settings.joint.kind) >= static_cast<int>(JointKind::Knuckle1);
      settings.inflation = finger ? 0.25 : 0.0;  // rounded knuckles by default; arms stay plain
      settings.muscle = finger ? 0.15 : 0.0;
      for (int d = 0; d < kDofCount; ++d) {
        Dof dof = static_cast<Dof>(d);
        settings.limits[d] = defaultLimit(settings.joint, dof);
        if (hasDof(settings.joint.kind, dof)) settings.tracks[d] = makeTrack(parameterName(settings.joint, dof), 0.0);
      }
      program_.joints.push_back(settings);
    }
    sortedKeys_.assign(program_.tracks.size(), 0);
  }

  void run(const std::vector<RawCommand>& commands) {
    if (!commands.empty()) scriptFile_ = commands.front().name.loc.file;
    for (const RawCommand& command : commands) dispatch(command);
    finish();
  }

  Program take() { return std::move(program_); }

 private:
  using Handler = void (Resolver::*)(ArgReader&);
  struct CommandInfo {
    std::string_view name;
    Handler handler;  // nullptr: known but not supported yet
  };
  static const std::vector<CommandInfo>& table() {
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
        {"HAND", &Resolver::hand},
        {"ACTOR", &Resolver::actor},
        {"JOINT", &Resolver::joint},
        {"DEFORM", &Resolver::deform},
        {"RIG", &Resolver::rig},
        {"ASSETS", &Resolver::assets},
    };
    return commands;
  }

 private:
  void dispatch(const RawCommand& command) {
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

  void fps(ArgReader& args) {
    std::optional<double> fps = args.number("frames per second", 1e-3, 1000);
    args.expectEnd();
    if (fps) program_.fps = *fps;
  }

  void key(ArgReader& args) {
    std::optional<int> key = args.integer("keyframe number", 0, kMaxKey);
    std::optional<double> time = args.number("time (seconds)", 0, kMaxTime);
    KeyTiming timing;
    while (args.ok() && !args.atEnd()) {
      static constexpr std::string_view kWords[] = {"TENSION", "CONTINUITY", "BIAS"};
      std::optional<std::string> which = args.choice("TENSION, CONTINUITY or BIAS", kWords);
      if (!which) break;
      std::optional<double> value = args.number(toLowerWord(*which), -1, 1);
      if (!value) break;
      (*which == "TENSION" ? timing.tension : *which == "CONTINUITY" ? timing.continuity : timing.bias) = *value;
    }
    if (!args.ok() || !key || !time || !admitKeys(args, 1)) return;
    timing.key = *key;
    timing.time = *time;
    timing.loc = args.command().name.loc;
    // A later KEY for the same key overrides (a map: inserting into the sorted vector instead is
    // quadratic for KEY commands written from the last key to the first).
    keyTimings_[*key] = timing;
  }

  void frames(ArgReader& args) {
    std::optional<int> first = args.integer("first frame", -kMaxKey, 100 * kMaxKey);
    std::optional<int> last = args.integer("last frame", -kMaxKey, 100 * kMaxKey);
    args.expectEnd();
    if (first && last && *last < *first) {
      const RawCommand& c = args.command();
      args.fail(c.args[1].loc, c.args[1].length, "FRAMES: last frame " + std::to_string(*last) + " is before first frame " + std::to_string(*first));
      return;
    }
    if (args.ok()) {
      program_.firstFrame = first;
      program_.lastFrame = last;
    }
  }

  void resolution(ArgReader& args) {
    std::optional<int> w = args.integer("width", 1, kMaxResolution);
    std::optional<int> h = args.integer("height", 1, kMaxResolution);
    args.expectEnd();
    if (args.ok()) {
      program_.width = *w;
      program_.height = *h;
      resolutionAt_ = Placed{args.command().name.loc, args.command().name.length, args.command().expansion};
    }
  }

  void samples(ArgReader& args) {
    std::optional<int> n = args.integer("samples per pixel", 1, kMaxSamples);
    args.expectEnd();
    if (args.ok()) {
      program_.samples = *n;
      samplesAt_ = Placed{args.command().name.loc, args.command().name.length, args.command().expansion};
    }
  }

  void output(ArgReader& args) {
    const Token* pattern = args.word("file pattern");
    args.expectEnd();
    if (!args.ok()) return;
    program_.output = OutputDecl{pattern->text, pattern->loc};
  }

  void background(ArgReader& args) {
    std::optional<Color3f> c = args.color("background");
    args.expectEnd();
    if (args.ok()) program_.background = *c;
  }

  void ambient(ArgReader& args) {
    std::optional<Color3f> c = args.color("ambient");
    args.expectEnd();
    if (args.ok()) program_.ambient = *c;
  }

  // A file name as written in the script, resolved against the script's folder; the file must exist.
  // Otherwise reports "COMMAND: cannot find file" at the name (as OBJECT and HAND do).
  std::optional<std::filesystem::path> existingFile(ArgReader& args, const Token& token) {
    std::filesystem::path file(token.text);
    std::filesystem::path resolved = file.is_absolute() ? file : scriptDir_ / file;
    std::error_code ec;
    if (token.text.empty() || !std::filesystem::is_regular_file(resolved, ec)) {
      args.fail(token.loc, token.length, args.keyword() + ": cannot find file '" + resolved.string() + "'");
      return std::nullopt;
    }
    return resolved;
  }

  // ENVIRONMENT file [INTENSITY i] [ROTATE deg] | ENVIRONMENT r g b (the constant: AMBIENT, no map)
  void environment(ArgReader& args) {
    static constexpr std::string_view kOptions[] = {"INTENSITY", "ROTATE"};
    const Token* first = args.peek();
    if (!first) {
      args.fail(args.command().endLoc, 1, "ENVIRONMENT: missing an image file or a colour r g b");
      return;
    }
    // A first word that reads as a number (a whole unquoted word, as ArgReader::number takes it)
    // starts the colour; anything else is a file name.
    double ignored = 0;
    const char* begin = first->text.data();
    const char* end = begin + first->text.size();
    if (begin != end && *begin == '+') ++begin;
    auto [ptr, ec] = std::from_chars(begin, end, ignored);
    const bool numeric = !first->quoted && begin != end && ptr == end && ec != std::errc::invalid_argument;
    if (numeric) {
      std::optional<Color3f> c = args.color("environment");
      args.expectEnd();
      if (!args.ok()) return;
      program_.ambient = *c;
      program_.environment.reset();
      return;
    }
    const std::string upper = toUpper(first->text);
    if (!first->quoted && std::find(std::begin(kOptions), std::end(kOptions), upper) != std::end(kOptions)) {
      args.fail(first->loc, first->length, "ENVIRONMENT: missing the image file before " + upper);
      return;
    }
    const Token* fileToken = args.word("image file");
    std::optional<std::filesystem::path> file = existingFile(args, *fileToken);
    if (!file) return;
    EnvironmentDecl decl;
    decl.file = *file;
    decl.fileLoc = fileToken->loc;
    decl.loc = args.command().name.loc;
    while (args.ok() && !args.atEnd()) {
      std::optional<std::string> option = args.choice("environment option", kOptions);
      if (!option) return;
      if (*option == "INTENSITY") {
        if (auto i = args.number("intensity", 0, 1e6)) decl.intensity = static_cast<float>(*i);
      } else if (auto r = args.number("rotation (degrees)")) {
        decl.rotate = static_cast<float>(std::fmod(*r, 360.0));  // any angle; kept within a turn
      }
    }
    if (!args.ok()) return;
    program_.environment = decl;  // the last ENVIRONMENT wins
  }

  // ASSETS ALLOW folder: one more folder glTF URIs may resolve into (the asset policy,
  // model/asset_policy.h). Relative to the script's folder; it must be an existing directory.
  void assets(ArgReader& args) {
    static constexpr std::string_view kActions[] = {"ALLOW"};
    if (!args.choice("action", kActions)) return;
    const Token* token = args.word("folder");
    if (!token) return;
    args.expectEnd();
    if (!args.ok()) return;
    const std::filesystem::path folder(token->text);
    const std::filesystem::path resolved = folder.is_absolute() ? folder : scriptDir_ / folder;
    std::error_code ec;
    if (token->text.empty() || !std::filesystem::is_directory(resolved, ec)) {
      args.fail(token->loc, token->length, "ASSETS ALLOW: '" + resolved.string() + "' is not a folder");
      return;
    }
    program_.assetFolders.push_back(resolved);
  }

  // OCCLUSION radius [SAMPLES n]
  void occlusion(ArgReader& args) {
    std::optional<double> radius = args.number("radius (metres)", 0, 100);
    int samples = 1;
    while (args.ok() && !args.atEnd()) {
      static constexpr std::string_view kOptions[] = {"SAMPLES"};
      if (!args.choice("occlusion option", kOptions)) return;
      if (auto n = args.integer("samples (rays per pixel sample)", 1, 64)) samples = *n;
    }
    if (!args.ok()) return;
    program_.occlusionRadius = static_cast<float>(*radius);
    program_.occlusionSamples = samples;
  }

  // CAMERA EYE|LOOKAT|UP x y z, CAMERA FOV deg: constant; with <key1> <key2> <step> first: keyed.
  void camera(ArgReader& args) {
    static constexpr std::string_view kParams[] = {"EYE", "LOOKAT", "UP", "FOV"};
    std::optional<std::string> param = args.choice("camera parameter", kParams);
    if (!param) return;
    int valueCount = *param == "FOV" ? 1 : 3;
    const int* tracks = *param == "EYE" ? program_.camera.eye : *param == "LOOKAT" ? program_.camera.lookAt
                        : *param == "UP" ? program_.camera.up : &program_.camera.fov;
    std::optional<KeyLoop> keys;
    if (args.remaining() == static_cast<std::size_t>(valueCount + 3)) {
      keys = readKeyLoop(args);
      if (!keys) return;
    } else if (args.remaining() != static_cast<std::size_t>(valueCount)) {
      std::string values = valueCount == 1 ? "degrees" : "x y z";
      const FileLoc& loc = args.remaining() ? args.peek()->loc : args.command().endLoc;
      args.fail(loc, 1, "CAMERA " + *param + ": expected " + values + " or <key1> <key2> <step> " + values + ", got " +
                            std::to_string(args.remaining()) + " argument" + (args.remaining() == 1 ? "" : "s"));
      return;
    }
    double values[3] = {0, 0, 0};
    for (int i = 0; i < valueCount; ++i) {
      static constexpr const char* kNames[3] = {"x", "y", "z"};
      std::optional<double> v = *param == "FOV" ? args.number("field of view (degrees)", 0.01, 179.0)
                                                : args.number(kNames[i], -kMaxCoordinate, kMaxCoordinate);
      if (!v) return;
      values[i] = *v;
    }
    args.expectEnd();
    if (!args.ok()) return;
    if (keys && !admitKeys(args, keys->count() * static_cast<std::size_t>(valueCount))) return;
    for (int i = 0; i < valueCount; ++i) {
      if (!keys) {
        // A constant replaces whatever keys came before it.
        Track& track = program_.tracks[tracks[i]];
        track.keys.clear();
        sortedKeys_[tracks[i]] = 0;
        track.restValue = values[i];
        track.restLoc = args.command().name.loc;
        continue;
      }
      writeKeys(tracks[i], *keys, values[i], args.command().name.loc);
    }
  }

  // LIGHT name POINT x y z | SUN dx dy dz | SPOT x y z dx dy dz [ANGLE deg] [SOFTNESS deg]
  //       | AREA x y z ux uy uz vx vy vz, then [INTENSITY i] [COLOR r g b]
  void light(ArgReader& args) {
    if (!admitDeclaration(args, program_.lights.size(), limits_.lights, "lights", lightsRefused_)) return;
    const Token* name = args.word("light name");
    static constexpr std::string_view kKinds[] = {"POINT", "SUN", "SPOT", "AREA"};
    std::optional<std::string> kind = args.choice("light type", kKinds);
    if (!kind) return;
    LightDecl light;
    light.loc = args.command().name.loc;
    light.name = name->text;
    if (*kind == "AREA") {
      light.kind = LightKind::Area;
      const Token* first = args.peek();
      std::optional<Vec3f> corner = args.vec3("corner");
      std::optional<Vec3f> u = corner ? args.vec3("edge u") : std::nullopt;
      std::optional<Vec3f> v = u ? args.vec3("edge v") : std::nullopt;
      if (!v) return;
      if ((*u % *v).length() < 1e-12f) {
        args.fail(first->loc, first->length, "LIGHT: the AREA light's edges u and v must span a rectangle (not zero, not parallel)");
        return;
      }
      light.position = *corner;
      light.edgeU = *u;
      light.edgeV = *v;
      light.intensity = 30;
    } else if (*kind == "POINT") {
      light.kind = LightKind::Point;
      std::optional<Vec3f> p = args.vec3("position");
      if (!p) return;
      light.position = *p;
      light.intensity = 30;
    } else if (*kind == "SPOT") {
      light.kind = LightKind::Spot;
      std::optional<Vec3f> p = args.vec3("position");
      const Token* first = args.peek();
      std::optional<Vec3f> d = p ? args.vec3("direction") : std::nullopt;
      if (!d) return;
      if (d->length() < 1e-12f) {
        args.fail(first->loc, first->length, "LIGHT: SPOT direction must not be zero");
        return;
      }
      light.position = *p;
      light.direction = d->normalized();
      light.intensity = 30;
    } else {
      light.kind = LightKind::Sun;
      const Token* first = args.peek();
      std::optional<Vec3f> d = args.vec3("direction");
      if (!d) return;
      if (d->length() < 1e-12f) {
        args.fail(first->loc, first->length, "LIGHT: SUN direction must not be zero");
        return;
      }
      light.direction = d->normalized();
      light.intensity = 3;
    }
    const bool spot = light.kind == LightKind::Spot;
    const Token* softnessToken = nullptr;  // SOFTNESS's number, checked against the angle at the end
    double angle = light.coneAngle, softness = light.coneSoftness;
    while (args.ok() && !args.atEnd()) {
      static constexpr std::string_view kOptions[] = {"INTENSITY", "COLOR"};
      static constexpr std::string_view kSpotOptions[] = {"INTENSITY", "COLOR", "ANGLE", "SOFTNESS"};
      const Token* optionToken = args.peek();
      const std::string upper = args.peekUpper();
      if (!spot && !optionToken->quoted && (upper == "ANGLE" || upper == "SOFTNESS")) {
        args.fail(optionToken->loc, optionToken->length, "LIGHT: " + upper + " is for SPOT lights, not " + *kind);
        return;
      }
      std::optional<std::string> option = spot ? args.choice("light option", kSpotOptions) : args.choice("light option", kOptions);
      if (!option) return;
      if (*option == "INTENSITY") {
        std::optional<double> i = args.number("intensity", 0, 1e9);
        if (i) light.intensity = static_cast<float>(*i);
      } else if (*option == "COLOR") {
        std::optional<Color3f> c = args.color("light colour");
        if (c) light.color = *c;
      } else if (*option == "ANGLE") {
        std::optional<double> a = args.number("cone angle (degrees)", 0.01, 90);
        if (a) angle = *a;
      } else {
        softnessToken = args.peek();
        std::optional<double> s = args.number("cone softness (degrees)", 0, 90);
        if (s) softness = *s;
      }
    }
    if (!args.ok()) return;
    if (spot && softnessToken && softness > angle) {
      args.fail(softnessToken->loc, softnessToken->length, "LIGHT: SOFTNESS " + softnessToken->text + " is more than the cone's ANGLE of " +
                                                               ArgReader::formatNumber(angle) + " degrees");
      return;
    }
    // Without SOFTNESS a cone narrower than the default softness fades over its whole angle.
    if (spot && !softnessToken) softness = std::min(softness, angle);
    light.coneAngle = static_cast<float>(angle);
    light.coneSoftness = static_cast<float>(softness);
    const auto [existing, added] = lightIndex_.try_emplace(toUpper(light.name), program_.lights.size());
    if (!added) {
      const LightDecl& other = program_.lights[existing->second];
      args.fail(name->loc, name->length, "LIGHT: a light named '" + light.name + "' already exists (line " + std::to_string(other.loc.line) + ")");
      return;
    }
    program_.lights.push_back(light);
  }

  void object(ArgReader& args) {
    if (!admitDeclaration(args, program_.objects.size(), limits_.objects, "objects", objectsRefused_)) {
      // Known, so that its references give no second error.
      if (!args.atEnd()) objectIndex_.try_emplace(toUpper(args.command().args[0].text), -1);
      return;
    }
    const Token* name = args.word("object name");
    if (name && isReservedMaterialTarget(name->text)) {
      args.fail(name->loc, name->length, "OBJECT: '" + name->text + "' cannot name an object: " + toUpper(name->text) +
                                             " is reserved for the hands' " + toLowerWord(toUpper(name->text)) + " (MATERIAL " + toUpper(name->text) + ")");
      return;
    }
    const Token* source = args.word("object file or shape (SPHERE, BOX, PLANE)");
    if (!args.ok()) return;
    ObjectDecl object;
    object.loc = args.command().name.loc;
    object.name = name->text;
    std::string shape = toUpper(source->text);
    if (!source->quoted && shape == "SPHERE") {
      object.shape = ObjectShape::Sphere;
      std::optional<double> r = args.number("sphere radius", 1e-6, 1e6);
      if (!r) return;
      object.radius = static_cast<float>(*r);
    } else if (!source->quoted && shape == "BOX") {
      object.shape = ObjectShape::Box;
      std::optional<double> x = args.number("box size x", 1e-6, 1e6);
      std::optional<double> y = args.number("box size y", 1e-6, 1e6);
      std::optional<double> z = args.number("box size z", 1e-6, 1e6);
      if (!args.ok()) return;
      object.size = Vec3f(static_cast<float>(*x), static_cast<float>(*y), static_cast<float>(*z));
    } else if (!source->quoted && shape == "PLANE") {
      object.shape = ObjectShape::Plane;
      object.size = Vec3f(20.0f);
      std::string next = args.peekUpper();
      if (!args.atEnd() && next != "AT" && next != "ROTATE" && next != "SCALE" && next != "COLOR") {
        std::optional<double> size = args.number("plane size", 1e-6, 1e6);
        if (!size) return;
        object.size = Vec3f(static_cast<float>(*size));
      }
    } else {
      object.shape = ObjectShape::File;
      std::filesystem::path file(source->text);
      object.file = file.is_absolute() ? file : scriptDir_ / file;
      object.fileLoc = source->loc;
      std::string extension = toUpper(file.extension().string());
      if (extension != ".GLB" && extension != ".GLTF") {
        static constexpr std::string_view kShapes[] = {"SPHERE", "BOX", "PLANE"};
        std::string hint = didYouMean(source->text, kShapes);
        args.fail(source->loc, source->length, "OBJECT: '" + source->text + "' is neither a .glb/.gltf file nor SPHERE, BOX or PLANE" + hint);
        return;
      }
      std::error_code ec;
      if (!std::filesystem::is_regular_file(object.file, ec)) {
        args.fail(source->loc, source->length, "OBJECT: cannot find file '" + object.file.string() + "'");
        return;
      }
    }
    while (args.ok() && !args.atEnd()) {
      static constexpr std::string_view kOptions[] = {"AT", "ROTATE", "SCALE", "COLOR"};
      std::optional<std::string> option = args.choice("object option", kOptions);
      if (!option) return;
      if (*option == "AT") {
        if (auto v = args.vec3("position")) object.at = *v;
      } else if (*option == "ROTATE") {
        if (auto v = args.vec3("rotation (degrees)")) object.rotate = *v;
      } else if (*option == "SCALE") {
        if (auto s = args.number("scale", 1e-6, 1e6)) object.scale = static_cast<float>(*s);
      } else {
        if (auto c = args.color("object colour")) object.color = *c;
      }
    }
    if (!args.ok()) return;
    const auto [existing, added] = objectIndex_.try_emplace(toUpper(object.name), static_cast<int>(program_.objects.size()));
    if (!added) {
      if (existing->second >= 0) {
        const ObjectDecl& other = program_.objects[static_cast<std::size_t>(existing->second)];
        args.fail(name->loc, name->length, "OBJECT: an object named '" + object.name + "' already exists (line " + std::to_string(other.loc.line) + ")");
      }
      return;
    }
    program_.objects.push_back(std::move(object));
  }


  // ---- The paper's joint commands: <side> <dof> <key1> <key2> <step> <value> ----

  // Sets `value` (degrees) at each key of the loop on the joint's `dof` track.
  void setJointKeys(ArgReader& args, const JointRef& joint, Dof dof) {
    std::optional<KeyLoop> keys = readKeyLoop(args);
    if (!keys) return;
    std::optional<double> value = args.number("angle (degrees)", -360, 360);
    args.expectEnd();
    if (!args.ok() || !admitKeys(args, keys->count())) return;
    const JointSettings& settings = program_.joints[jointIndex(joint)];
    writeKeys(settings.tracks[static_cast<int>(dof)], *keys, *value, args.command().name.loc);
  }

  std::optional<Side> side(ArgReader& args) {
    std::optional<int> s = args.pick("side", kSideNames);
    if (!s) return std::nullopt;
    return static_cast<Side>(*s);
  }
  std::optional<Finger> finger(ArgReader& args) {
    std::optional<int> f = args.pick("finger", kFingerNames);
    if (!f) return std::nullopt;
    return static_cast<Finger>(*f);
  }
  std::optional<JointKind> knuckle(ArgReader& args, bool allowFirst) {
    static constexpr std::array<std::string_view, 2> kLater = {"KNUCKLES2", "KNUCKLES3"};
    static constexpr std::array<std::string_view, 3> kAll = {"KNUCKLES1", "KNUCKLES2", "KNUCKLES3"};
    std::optional<int> k = allowFirst ? args.pick("knuckle", kAll) : args.pick("knuckle", kLater);
    if (!k) return std::nullopt;
    return static_cast<JointKind>(static_cast<int>(allowFirst ? JointKind::Knuckle1 : JointKind::Knuckle2) + *k);
  }

  void armCommand(ArgReader& args, JointKind kind, std::span<const std::string_view> dofs) {
    std::optional<Side> s = side(args);
    if (!s) return;
    std::optional<std::string> dof = args.choice("angle", dofs);
    if (!dof) return;
    int d = static_cast<int>(std::find(kDofNames.begin(), kDofNames.end(), *dof) - kDofNames.begin());
    setJointKeys(args, {*s, kind, Finger::Index}, static_cast<Dof>(d));
  }

  void shoulder(ArgReader& args) {
    static constexpr std::string_view kDofs[] = {"FLEXION", "PIVOT", "TWISTING", "ABDUCTION"};
    armCommand(args, JointKind::Shoulder, kDofs);
  }
  void elbow(ArgReader& args) {
    static constexpr std::string_view kDofs[] = {"FLEXION", "TWISTING"};
    armCommand(args, JointKind::Elbow, kDofs);
  }
  void wrist(ArgReader& args) {
    static constexpr std::string_view kDofs[] = {"FLEXION", "PIVOT", "ABDUCTION"};
    armCommand(args, JointKind::Wrist, kDofs);
  }

  // FINGER1 side finger FLEXION|PIVOT|ABDUCTION keys: the first joint of a finger (the thumb's
  // CMC joint). ABDUCTION is ours (finger spreading), the other two the paper's.
  void finger1(ArgReader& args) {
    std::optional<Side> s = side(args);
    std::optional<Finger> f = s ? finger(args) : std::nullopt;
    if (!f) return;
    static constexpr std::string_view kDofs[] = {"FLEXION", "PIVOT", "ABDUCTION"};
    std::optional<std::string> dof = args.choice("angle", kDofs);
    if (!dof) return;
    const auto d = std::find(kDofNames.begin(), kDofNames.end(), *dof) - kDofNames.begin();
    setJointKeys(args, {*s, JointKind::Knuckle1, *f}, static_cast<Dof>(d));
  }

  // FINGER23 side finger KNUCKLES2|KNUCKLES3 keys: flexion of the second or third joint.
  void finger23(ArgReader& args) {
    std::optional<Side> s = side(args);
    std::optional<Finger> f = s ? finger(args) : std::nullopt;
    std::optional<JointKind> k = f ? knuckle(args, false) : std::nullopt;
    if (!k) return;
    setJointKeys(args, {*s, *k, *f}, Dof::Flexion);
  }

  // OBJECTS object finger side KNUCKLES2|KNUCKLES3 start stop (the paper's argument order); our
  // extension: KNUCKLES1 or WRIST (the finger word then only reads as the paper's syntax wants).
  void objects(ArgReader& args) {
    const Token* name = args.word("object name");
    std::optional<Finger> f = name ? finger(args) : std::nullopt;
    std::optional<Side> s = f ? side(args) : std::nullopt;
    static constexpr std::array<std::string_view, 4> kHolders = {"KNUCKLES2", "KNUCKLES3", "KNUCKLES1", "WRIST"};
    std::optional<int> holder = s ? args.pick("joint", kHolders) : std::nullopt;
    std::optional<JointKind> k;
    if (holder) k = *holder == 0 ? JointKind::Knuckle2 : *holder == 1 ? JointKind::Knuckle3 : *holder == 2 ? JointKind::Knuckle1 : JointKind::Wrist;
    std::optional<double> start = k ? args.number("start time (seconds)", 0, kMaxTime) : std::nullopt;
    const Token* stopToken = args.peek();
    std::optional<double> stop = start ? args.number("stop time (seconds)", 0, kMaxTime) : std::nullopt;
    args.expectEnd();
    if (!args.ok() || !start || !stop) return;
    if (!(*stop > *start)) {
      args.fail(stopToken->loc, stopToken->length, "OBJECTS: stop time " + stopToken->text + " is not after start time " + ArgReader::formatNumber(*start));
      return;
    }
    AttachmentDecl a;
    a.object = name->text;
    a.joint = {*s, *k, *k == JointKind::Wrist ? Finger::Index : *f};
    a.start = *start;
    a.stop = *stop;
    a.loc = args.command().name.loc;
    pendingObjectRefs_.push_back({name->loc, name->length, name->text, args.command().expansion});
    program_.attachments.push_back(a);
  }

  // AUTO_WRIST key side vertex object facet [DIST d] [EPS e]; AUTO_F_1 adds a finger after the
  // side; AUTO_F_2_3 a finger and KNUCKLES2|KNUCKLES3.
  void contact(ArgReader& args, ContactJoint command) {
    ContactSolve solve;
    solve.command = command;
    solve.loc = args.command().name.loc;
    std::optional<int> key = args.integer("keyframe", 0, kMaxKey);
    std::optional<Side> s = key ? side(args) : std::nullopt;
    if (!s) return;
    solve.key = *key;
    solve.joint = {*s, JointKind::Wrist, Finger::Index};
    if (command != ContactJoint::Wrist) {
      std::optional<Finger> f = finger(args);
      if (!f) return;
      solve.joint.finger = *f;
      solve.joint.kind = JointKind::Knuckle1;
      if (command == ContactJoint::Finger23) {
        std::optional<JointKind> k = knuckle(args, false);
        if (!k) return;
        solve.joint.kind = *k;
      }
    }
    const Token* vertex = args.word("hand vertex (number or landmark name)");
    const Token* object = args.word("object name");
    const Token* facetToken = args.peek();
    std::optional<int> facet = object ? args.integer("object facet", 0, 100'000'000) : std::nullopt;
    if (!facet) return;
    solve.vertex = vertex->text;
    solve.vertexLoc = vertex->loc;
    bool numeric = !vertex->text.empty() && std::all_of(vertex->text.begin(), vertex->text.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
    if (numeric) {
      if (vertex->text.size() > 9) {
        args.fail(vertex->loc, vertex->length, args.keyword() + ": hand vertex " + vertex->text + " is out of range");
        return;
      }
      solve.vertexIndex = std::stoi(vertex->text);
    } else if (vertex->text.empty() || std::isdigit(static_cast<unsigned char>(vertex->text[0])) || vertex->text[0] == '-') {
      args.fail(vertex->loc, vertex->length, args.keyword() + ": hand vertex must be a vertex number (0 or more) or a landmark name, got '" + vertex->text + "'");
      return;
    }
    solve.object = object->text;
    solve.objectLoc = object->loc;
    solve.facet = *facet;
    solve.facetLoc = facetToken->loc;
    while (args.ok() && !args.atEnd()) {
      static constexpr std::string_view kOptions[] = {"DIST", "EPS", "HOLD"};
      std::optional<std::string> option = args.choice("solver option", kOptions);
      if (!option) return;
      if (*option == "DIST") {
        if (auto d = args.number("distance (metres)", -1, 1)) solve.distance = *d;
      } else if (*option == "HOLD") {
        const Token* holdToken = args.peek();
        if (auto k = args.integer("keyframe to hold to", 0, kMaxKey)) {
          if (*k <= solve.key) {
            args.fail(holdToken->loc, holdToken->length, args.keyword() + ": HOLD " + holdToken->text + " must be a keyframe after " + std::to_string(solve.key));
            return;
          }
          solve.holdUntil = *k;
        }
      } else if (auto e = args.number("tolerance (metres)", kMinContactEpsilon, kMaxContactEpsilon)) {
        solve.epsilon = *e;
      }
    }
    if (!args.ok()) return;
    pendingObjectRefs_.push_back({object->loc, object->length, object->text, args.command().expansion});
    program_.contacts.push_back(solve);
  }
  void autoWrist(ArgReader& args) { contact(args, ContactJoint::Wrist); }
  void autoFinger1(ArgReader& args) { contact(args, ContactJoint::Finger1); }
  void autoFinger23(ArgReader& args) { contact(args, ContactJoint::Finger23); }

  // ---- Scene commands of the actor ----

  // HAND LEFT|RIGHT DEFAULT [DETAIL mm] | HAND LEFT|RIGHT file.glb
  void hand(ArgReader& args) {
    std::optional<Side> s = side(args);
    const Token* source = s ? args.word("DEFAULT or a .glb/.gltf file") : nullptr;
    HandDecl decl;
    const bool procedural = source && !source->quoted && toUpper(source->text) == "DEFAULT";
    if (source && !procedural && args.ok() && !args.atEnd()) {
      const Token* extra = args.peek();
      if (!extra->quoted && toUpper(extra->text) == "DETAIL") {
        args.fail(extra->loc, extra->length, "HAND: DETAIL is only for HAND " + toUpper(args.command().args[0].text) + " DEFAULT (a glTF hand has its own mesh)");
        return;
      }
    }
    if (procedural && args.ok() && !args.atEnd()) {
      static constexpr std::string_view kDetail[] = {"DETAIL"};
      if (args.choice("DETAIL", kDetail)) {
        if (auto mm = args.number("detail (the default hand's cell size, mm)", 0.5, 20)) decl.detailMillimetres = static_cast<float>(*mm);
      }
    }
    args.expectEnd();
    if (!args.ok()) return;
    decl.loc = args.command().name.loc;
    if (!procedural) {
      decl.procedural = false;
      std::filesystem::path file(source->text);
      decl.file = file.is_absolute() ? file : scriptDir_ / file;
      std::string extension = toUpper(file.extension().string());
      std::error_code ec;
      if (extension != ".GLB" && extension != ".GLTF") {
        static constexpr std::string_view kDefault[] = {"DEFAULT"};
        args.fail(source->loc, source->length, "HAND: expected DEFAULT or a .glb/.gltf file, got '" + source->text + "'" + didYouMean(source->text, kDefault));
        return;
      }
      if (!std::filesystem::is_regular_file(decl.file, ec)) {
        args.fail(source->loc, source->length, "HAND: cannot find file '" + decl.file.string() + "'");
        return;
      }
    }
    auto& slot = program_.hands[static_cast<int>(*s)];
    if (slot) {
      const Token& sideToken = args.command().args[0];
      args.fail(sideToken.loc, sideToken.length, "HAND: the " + toUpper(sideToken.text) + " hand is already declared (line " + std::to_string(slot->loc.line) + ")");
      return;
    }
    slot = decl;
  }

  // ACTOR POSITION x y z | ACTOR ORIENTATION yaw pitch roll
  void actor(ArgReader& args) {
    static constexpr std::string_view kWhat[] = {"POSITION", "ORIENTATION"};
    std::optional<std::string> what = args.choice("POSITION or ORIENTATION", kWhat);
    if (!what) return;
    std::optional<Vec3f> v = *what == "POSITION" ? args.vec3("position") : args.vec3("orientation (yaw pitch roll)");
    args.expectEnd();
    if (!args.ok()) return;
    (*what == "POSITION" ? program_.actorPosition : program_.actorOrientation) = *v;
  }

  // JOINT side [finger] joint AXIS x y z | MAXANGLE deg | INFLATION a | ROUNDING p | MUSCLE m | MUSCLEPEAK c
  void joint(ArgReader& args) {
    std::optional<Side> s = side(args);
    if (!s) return;
    static constexpr std::array<std::string_view, 8> kJoints = {"SHOULDER", "ELBOW", "WRIST", "THUMB", "INDEX", "MIDDLE", "RING", "PINKY"};
    std::optional<int> which = args.pick("joint (SHOULDER, ELBOW, WRIST or a finger)", kJoints);
    if (!which) return;
    JointRef ref{*s, JointKind::Wrist, Finger::Index};
    if (*which < 3) {
      ref.kind = static_cast<JointKind>(*which);
    } else {
      ref.finger = static_cast<Finger>(*which - 3);
      std::optional<JointKind> k = knuckle(args, true);
      if (!k) return;
      ref.kind = *k;
    }
    JointSettings& settings = program_.joints[jointIndex(ref)];
    if (args.atEnd()) {
      args.fail(args.command().endLoc, 1, "JOINT: missing a setting (AXIS, MAXANGLE, INFLATION, ROUNDING, MUSCLE or MUSCLEPEAK)");
      return;
    }
    while (args.ok() && !args.atEnd()) {
      static constexpr std::string_view kSettings[] = {"AXIS", "MAXANGLE", "INFLATION", "ROUNDING", "MUSCLE", "MUSCLEPEAK"};
      const Token* settingToken = args.peek();
      std::optional<std::string> setting = args.choice("joint setting", kSettings);
      if (!setting) return;
      if (*setting == "AXIS") {
        std::optional<Vec3f> axis = args.vec3("axis");
        if (!axis) return;
        if (axis->length() < 1e-9f) {
          args.fail(settingToken->loc, settingToken->length, "JOINT: AXIS must not be zero");
          return;
        }
        settings.axis = axis->normalized();
      } else if (*setting == "MAXANGLE") {
        if (auto v = args.number("maximum flexion (degrees)", 1, 180)) settings.limits[static_cast<int>(Dof::Flexion)] = *v;
      } else if (*setting == "INFLATION") {
        if (auto v = args.number("inflation", 0, 2)) settings.inflation = *v;
      } else if (*setting == "ROUNDING") {
        if (auto v = args.number("rounding proximity", 0.01, 0.5)) settings.rounding = *v;
      } else if (*setting == "MUSCLE") {
        if (auto v = args.number("muscle inflation", 0, 2)) settings.muscle = *v;
      } else if (auto v = args.number("muscle peak", 0.01, 0.99)) {
        settings.musclePeak = *v;
      }
    }
  }

  // DEFORM JLD|LBS|RIGID
  void deform(ArgReader& args) {
    static constexpr std::string_view kModes[] = {"JLD", "LBS", "RIGID"};
    std::optional<std::string> mode = args.choice("deformation", kModes);
    args.expectEnd();
    if (!args.ok()) return;
    program_.deform = *mode == "JLD" ? DeformMode::Jld : *mode == "LBS" ? DeformMode::Lbs : DeformMode::Rigid;
  }

  // RIG MAP RIGHT.INDEX.KNUCKLES2 "node name"
  void rig(ArgReader& args) {
    static constexpr std::string_view kMap[] = {"MAP"};
    if (!args.choice("MAP", kMap)) return;
    const Token* jointToken = args.word("joint name (e.g. RIGHT.INDEX.KNUCKLES2)");
    const Token* node = jointToken ? args.word("node name in the glTF file") : nullptr;
    args.expectEnd();
    if (!args.ok()) return;
    std::optional<JointRef> ref = jointFromName(jointToken->text);
    if (!ref) {
      static const std::vector<std::string> names = [] {
        std::vector<std::string> out;
        for (int i = 0; i < kJointCount; ++i) out.push_back(jointName(jointAt(i)));
        return out;
      }();
      static const std::vector<std::string_view> views(names.begin(), names.end());
      args.fail(jointToken->loc, jointToken->length, "RIG MAP: unknown joint '" + jointToken->text + "'" + didYouMean(jointToken->text, views));
      return;
    }
    program_.rigMappings.push_back({*ref, node->text, args.command().name.loc});
  }

  // SKIN and NAILS name the hands' materials in MATERIAL, so no object may take them.
  static constexpr std::string_view kMaterialTargets[] = {"SKIN", "NAILS"};
  static bool isReservedMaterialTarget(std::string_view name) {
    std::string upper = toUpper(name);
    return std::find(std::begin(kMaterialTargets), std::end(kMaterialTargets), upper) != std::end(kMaterialTargets);
  }

  // MATERIAL object|SKIN|NAILS setting...: BASECOLOR r g b, METALLIC m, ROUGHNESS r, WRAP w,
  // SUBSURFACE r g b, TEXTURE file, NORMALMAP file, NORMALSCALE s, ALPHACUTOFF c
  void material(ArgReader& args) {
    const Token* name = args.word("object name (or SKIN or NAILS)");
    if (!name) return;
    MaterialDecl decl;
    decl.object = name->text;
    const std::string upper = toUpper(name->text);
    decl.target = upper == "SKIN" ? MaterialTarget::Skin : upper == "NAILS" ? MaterialTarget::Nails : MaterialTarget::Object;
    decl.loc = args.command().name.loc;
    if (args.atEnd()) {
      args.fail(args.command().endLoc, 1,
                "MATERIAL: missing a setting (BASECOLOR, METALLIC, ROUGHNESS, WRAP, SUBSURFACE, TEXTURE, NORMALMAP, NORMALSCALE or ALPHACUTOFF)");
      return;
    }
    while (args.ok() && !args.atEnd()) {
      static constexpr std::string_view kSettings[] = {"BASECOLOR", "METALLIC", "ROUGHNESS", "WRAP", "SUBSURFACE",
                                                       "TEXTURE", "NORMALMAP", "NORMALSCALE", "ALPHACUTOFF"};
      std::optional<std::string> setting = args.choice("material setting", kSettings);
      if (!setting) return;
      if (*setting == "BASECOLOR") {
        if (auto c = args.color("base colour")) decl.baseColor = *c;
      } else if (*setting == "METALLIC") {
        if (auto v = args.number("metallic", 0, 1)) decl.metallic = static_cast<float>(*v);
      } else if (*setting == "ROUGHNESS") {
        if (auto v = args.number("roughness", 0, 1)) decl.roughness = static_cast<float>(*v);
      } else if (*setting == "WRAP") {
        if (auto v = args.number("wrap", 0, 1)) decl.wrap = static_cast<float>(*v);
      } else if (*setting == "SUBSURFACE") {
        if (auto c = args.color("subsurface colour")) decl.subsurfaceColor = *c;
      } else if (*setting == "TEXTURE" || *setting == "NORMALMAP") {
        const bool texture = *setting == "TEXTURE";
        const Token* fileToken = args.word(texture ? "texture file" : "normal map file");
        if (!fileToken) return;
        std::optional<std::filesystem::path> file = existingFile(args, *fileToken);
        if (!file) return;
        (texture ? decl.texture : decl.normalMap) = *file;
        (texture ? decl.textureLoc : decl.normalMapLoc) = fileToken->loc;
      } else if (*setting == "NORMALSCALE") {
        if (auto v = args.number("normal scale", 0, 10)) decl.normalScale = static_cast<float>(*v);
      } else if (auto v = args.number("alpha cutoff", 0, 1)) {
        decl.alphaCutoff = static_cast<float>(*v);
      }
    }
    if (!args.ok()) return;
    if (decl.target == MaterialTarget::Object)
      pendingObjectRefs_.push_back({name->loc, name->length, name->text, args.command().expansion, true});
    program_.materials.push_back(decl);
  }

  // Counts `count` keys about to be written by the command against ResourceLimits::keys (every key
  // written, overrides included). The command that would pass the limit is an error and writes
  // nothing; it is reported once, and the keys of later commands are dropped quietly.
  bool admitKeys(ArgReader& args, std::size_t count) {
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

  // Counts an OBJECT or LIGHT command (`count` of them so far) against its limit; the first one
  // past it is an error, reported once.
  static bool admitDeclaration(ArgReader& args, std::size_t count, std::uint64_t limit, std::string_view limitName, bool& refused) {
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
  void writeKeys(int trackIndex, const KeyLoop& keys, double value, const FileLoc& loc) {
    Track& track = program_.tracks[static_cast<std::size_t>(trackIndex)];
    std::size_t& sorted = sortedKeys_[static_cast<std::size_t>(trackIndex)];
    const bool ascending = sorted == track.keys.size() && (track.keys.empty() || keys.first > track.keys.back().key);
    for (int k = keys.first; k <= keys.last; k += keys.step) track.keys.push_back({k, value, loc});
    if (ascending) sorted = track.keys.size();
    else if (track.keys.size() - sorted > std::max<std::size_t>(sorted, 4096)) mergeKeys(trackIndex);
  }

  // Merges a track's pending keys into its sorted prefix; of several values for one key the last
  // written wins.
  void mergeKeys(int trackIndex) {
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

  // Every track's keys sorted by key number, one per key.
  void normaliseKeys() {
    for (std::size_t t = 0; t < program_.tracks.size(); ++t) mergeKeys(static_cast<int>(t));
  }

  static std::string toLowerWord(std::string word) {
    for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return word;
  }

  // The KEY command of a key number (keyTimings is sorted by then), or nullptr.
  const KeyTiming* findTiming(int key) const {
    auto it = std::lower_bound(program_.keyTimings.begin(), program_.keyTimings.end(), key,
                               [](const KeyTiming& t, int k) { return t.key < k; });
    return it != program_.keyTimings.end() && it->key == key ? &*it : nullptr;
  }

  // Whole-script checks, once every command is read.
  void finish() {
    normaliseKeys();
    program_.keyTimings.reserve(keyTimings_.size());
    for (const auto& [key, timing] : keyTimings_) program_.keyTimings.push_back(timing);
    checkFrame();
    resolveObjectReferences();
    checkAttachmentOverlaps();
    checkKeyTimes();
    warnAboutKeys();
  }

  void resolveObjectReferences() {
    std::vector<std::string_view> names;
    for (const ObjectDecl& object : program_.objects) names.push_back(object.name);
    std::vector<std::string_view> materialNames = names;  // MATERIAL may also mean SKIN or NAILS
    materialNames.insert(materialNames.end(), std::begin(kMaterialTargets), std::end(kMaterialTargets));
    for (const ObjectRef& ref : pendingObjectRefs_) {
      if (objectIndex_.count(toUpper(ref.name))) continue;
      std::string hint = didYouMean(ref.name, ref.material ? materialNames : names);
      diagnostics_.error(ref.loc, ref.length, "unknown object '" + ref.name + "'" + hint +
                                                  (names.empty() && hint.empty() ? " (the script declares no OBJECT)" : ""));
      noteExpansion(ref.expansion.get(), diagnostics_);
    }
    for (AttachmentDecl& a : program_.attachments) a.objectIndex = objectIndexOf(a.object);
    for (ContactSolve& c : program_.contacts) c.objectIndex = objectIndexOf(c.object);
    for (MaterialDecl& m : program_.materials)
      if (m.target == MaterialTarget::Object) m.objectIndex = objectIndexOf(m.object);
  }

  // The index into Program::objects of that name (case-insensitive), or -1.
  int objectIndexOf(const std::string& name) const {
    auto found = objectIndex_.find(toUpper(name));
    return found == objectIndex_.end() ? -1 : found->second;
  }

  // The frame the script asks for against ResourceLimits::samplesPerFrame and frameMemory, as
  // `render` writes it by default: every AOV in the EXR, and the file formats of its OUTPUT (both
  // EXR and PNG without an .exr or .png extension). The command line's overrides are checked again
  // by `render` itself. Located at SAMPLES (for samples) or RESOLUTION, whichever the script has.
  void checkFrame() {
    FrameShape shape{program_.width, program_.height, program_.samples, kAllAovChannels, true, true};
    if (program_.output) {
      std::string extension = std::filesystem::path(program_.output->pattern).extension().string();
      for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (extension == ".exr") shape.png = false;
      if (extension == ".png") shape.exr = false;
    }
    if (!shape.exr) shape.aovChannels = 0;  // PNG carries colour only: render draws no AOVs for it
    const std::optional<FrameBudgetError> error = checkFrameBudget(shape, limits_);
    if (!error) return;
    const bool atSamples = error->samples && samplesAt_;
    const std::optional<Placed>& blamed = atSamples ? samplesAt_ : resolutionAt_;
    if (!blamed) {  // the default size and samples, over a lowered limit
      diagnostics_.error({scriptFile_, 0, 0}, 1, "the default frame: " + error->message);
      return;
    }
    diagnostics_.error(blamed->loc, blamed->length, std::string(atSamples ? "SAMPLES: " : "RESOLUTION: ") + error->message);
    noteExpansion(blamed->expansion.get(), diagnostics_);
  }

  // An object is held by one joint at a time: its OBJECTS intervals must not overlap.
  void checkAttachmentOverlaps() {
    std::vector<const AttachmentDecl*> sorted;
    for (const AttachmentDecl& a : program_.attachments)
      if (a.objectIndex >= 0) sorted.push_back(&a);
    std::stable_sort(sorted.begin(), sorted.end(), [](const AttachmentDecl* a, const AttachmentDecl* b) {
      return a->objectIndex != b->objectIndex ? a->objectIndex < b->objectIndex : a->start < b->start;
    });
    for (std::size_t i = 1; i < sorted.size(); ++i) {
      const AttachmentDecl& previous = *sorted[i - 1];
      const AttachmentDecl& next = *sorted[i];
      if (previous.objectIndex != next.objectIndex || next.start >= previous.stop) continue;
      const AttachmentDecl& later = previous.loc.line > next.loc.line || previous.loc.file != next.loc.file ? previous : next;
      const AttachmentDecl& earlier = &later == &previous ? next : previous;
      diagnostics_.error(later.loc, 7, "OBJECTS: " + later.object + " is held by " + jointName(earlier.joint) + " from " +
                                           ArgReader::formatNumber(earlier.start) + " to " + ArgReader::formatNumber(earlier.stop) +
                                           " s (line " + std::to_string(earlier.loc.line) + "); this interval, " +
                                           ArgReader::formatNumber(later.start) + " to " + ArgReader::formatNumber(later.stop) + " s, overlaps it");
    }
  }

  void warnAboutKeys() {
    // A joint angle beyond what the joint can do.
    for (const JointSettings& joint : program_.joints) {
      for (int d = 0; d < kDofCount; ++d) {
        if (joint.tracks[d] < 0) continue;
        for (const ScalarKey& k : program_.tracks[joint.tracks[d]].keys) {
          if (std::fabs(k.value) <= joint.limits[d]) continue;
          diagnostics_.warning(k.loc, 1, program_.tracks[joint.tracks[d]].name + " is " + ArgReader::formatNumber(k.value) + " degrees at key " +
                                             std::to_string(k.key) + ", beyond the joint's limit of " + ArgReader::formatNumber(joint.limits[d]));
        }
      }
    }
    // A parameter given one key only: it never moves, which is rarely what a keyed command meant.
    for (const Track& track : program_.tracks) {
      if (track.keys.size() != 1) continue;
      const ScalarKey& k = track.keys.front();
      diagnostics_.warning(k.loc, 1, track.name + " has a single key (key " + std::to_string(k.key) + "): it stays at " +
                                         ArgReader::formatNumber(k.value) + " for the whole shot");
    }
    // With KEY commands in use, a key without one is probably forgotten.
    if (program_.keyTimings.empty()) return;
    std::map<int, FileLoc> used;
    for (const Track& track : program_.tracks)
      for (const ScalarKey& k : track.keys) used.emplace(k.key, k.loc);
    for (const ContactSolve& c : program_.contacts) used.emplace(c.key, c.loc);
    for (const auto& [key, loc] : used) {
      if (!findTiming(key)) diagnostics_.warning(loc, 1, "key " + std::to_string(key) + " has no KEY command: it is at " + std::to_string(key) + " s by default");
    }
  }

  // Key times must increase with key numbers for every key in use.
  void checkKeyTimes() {
    std::map<int, FileLoc> used;
    for (const Track& track : program_.tracks)
      for (const ScalarKey& k : track.keys) used.emplace(k.key, k.loc);
    for (const KeyTiming& timing : program_.keyTimings) used.emplace(timing.key, timing.loc);
    auto timeOf = [&](int key) {
      const KeyTiming* timing = findTiming(key);
      return timing ? std::pair<double, bool>{timing->time, true} : std::pair<double, bool>{static_cast<double>(key), false};
    };
    const std::pair<const int, FileLoc>* previous = nullptr;
    for (const auto& entry : used) {
      if (previous) {
        auto [t0, explicit0] = timeOf(previous->first);
        auto [t1, explicit1] = timeOf(entry.first);
        if (!(t1 > t0)) {
          auto describe = [](int key, double t, bool isExplicit) {
            return "key " + std::to_string(key) + " (" + ArgReader::formatNumber(t) + " s" + (isExplicit ? "" : " by default") + ")";
          };
          const FileLoc& loc = explicit1 ? entry.second : previous->second;
          diagnostics_.error(loc, 3, "keyframe times must increase with key numbers: " + describe(entry.first, t1, explicit1) +
                                         " is not after " + describe(previous->first, t0, explicit0));
        }
      }
      previous = &entry;
    }
  }

  // Object names used before the whole script is read (objects may be declared later).
  struct ObjectRef {
    FileLoc loc;
    int length;
    std::string name;
    std::shared_ptr<const ExpansionFrame> expansion;
    bool material = false;  // a MATERIAL target: SKIN and NAILS are candidates for "did you mean"
  };

  // Where a command was written, for whole-script checks made once every command is read.
  struct Placed {
    FileLoc loc;
    int length = 1;
    std::shared_ptr<const ExpansionFrame> expansion;
  };

  Program program_;
  std::filesystem::path scriptDir_;
  Diagnostics& diagnostics_;
  const ResourceLimits limits_;
  std::string_view scriptFile_;  // the top-level script's display path (for an unlocated error)
  std::vector<ObjectRef> pendingObjectRefs_;
  // Names looked up by their upper-case spelling: hashed, so that declaring n lights or objects
  // (and checking each name is new) is linear, not quadratic. An object refused by the objects
  // limit maps to -1: known, so its references give no second error.
  std::unordered_map<std::string, std::size_t> lightIndex_;
  std::unordered_map<std::string, int> objectIndex_;
  std::map<int, KeyTiming> keyTimings_;   // KEY commands by key; Program::keyTimings in finish()
  std::vector<std::size_t> sortedKeys_;   // per track: how many of its keys are sorted and unique (writeKeys)
  std::uint64_t keysWritten_ = 0;         // every key written so far, overrides included
  bool keysRefused_ = false, objectsRefused_ = false, lightsRefused_ = false;
  std::optional<Placed> resolutionAt_, samplesAt_;  // the last RESOLUTION and SAMPLES commands
};

}  // namespace

int Program::findObject(std::string_view name) const {
  std::string upper = toUpper(name);
  for (std::size_t i = 0; i < objects.size(); ++i)
    if (toUpper(objects[i].name) == upper) return static_cast<int>(i);
  return -1;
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

std::span<const std::string_view> commandNames() { return builtinCommands(); }

}  // namespace hf::script
