// Timing, picture and camera: FPS, KEY, FRAMES, RESOLUTION, SAMPLES, OUTPUT, BACKGROUND, AMBIENT,
// ENVIRONMENT, ASSETS, OCCLUSION, CAMERA (docs/language.md).
#include "script/resolver.h"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace hf::script {

namespace {
constexpr int kMaxResolution = 16384;
constexpr int kMaxSamples = 4096;
}  // namespace

void Resolver::fps(ArgReader& args) {
  std::optional<double> fps = args.number("frames per second", 1e-3, 1000);
  args.expectEnd();
  if (fps) program_.fps = *fps;
}

void Resolver::key(ArgReader& args) {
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

void Resolver::frames(ArgReader& args) {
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

void Resolver::resolution(ArgReader& args) {
  std::optional<int> w = args.integer("width", 1, kMaxResolution);
  std::optional<int> h = args.integer("height", 1, kMaxResolution);
  args.expectEnd();
  if (args.ok()) {
    program_.width = *w;
    program_.height = *h;
    resolutionAt_ = Placed{args.command().name.loc, args.command().name.length, args.command().expansion};
  }
}

void Resolver::samples(ArgReader& args) {
  std::optional<int> n = args.integer("samples per pixel", 1, kMaxSamples);
  args.expectEnd();
  if (args.ok()) {
    program_.samples = *n;
    samplesAt_ = Placed{args.command().name.loc, args.command().name.length, args.command().expansion};
  }
}

void Resolver::output(ArgReader& args) {
  const Token* pattern = args.word("file pattern");
  args.expectEnd();
  if (!args.ok()) return;
  program_.output = OutputDecl{pattern->text, pattern->loc};
}

// BACKGROUND r g b [TRANSPARENT|OPAQUE]: the film is transparent (RGB premultiplied, the background
// left out of the EXR) unless OPAQUE asks for a plate.
void Resolver::background(ArgReader& args) {
  static constexpr std::string_view kFilms[] = {"TRANSPARENT", "OPAQUE"};
  std::optional<Color3f> c = args.color("background");
  std::optional<std::string> film;
  if (args.ok() && !args.atEnd()) film = args.choice("background film", kFilms);
  args.expectEnd();
  if (!args.ok()) return;
  program_.background = *c;
  program_.opaqueBackground = film && *film == "OPAQUE";
}

void Resolver::ambient(ArgReader& args) {
  std::optional<Color3f> c = args.color("ambient");
  args.expectEnd();
  if (args.ok()) program_.ambient = *c;
}

// ENVIRONMENT file [INTENSITY i] [ROTATE deg] | ENVIRONMENT r g b (the constant: AMBIENT, no map)
void Resolver::environment(ArgReader& args) {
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
// mesh/asset_policy.h). Relative to the script's folder; it must be an existing directory.
void Resolver::assets(ArgReader& args) {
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
void Resolver::occlusion(ArgReader& args) {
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

// CAMERA EYE|LOOKAT|UP x y z, CAMERA FOV|FOCAL|FSTOP|FOCUS value: constant; with <key1> <key2> <step>
// first: keyed. FILMBACK, FOCUS OBJECT and CHAN are in resolve_camera.cpp.
void Resolver::camera(ArgReader& args) {
  static constexpr std::string_view kParams[] = {"EYE", "LOOKAT", "UP", "FOV", "FOCAL", "FSTOP", "FOCUS", "FILMBACK", "CHAN"};
  const FileLoc paramLoc = args.peek() ? args.peek()->loc : args.command().endLoc;
  std::optional<std::string> param = args.choice("camera parameter", kParams);
  if (!param) return;
  if (*param == "FILMBACK") return cameraFilmBack(args);
  if (*param == "CHAN") return cameraChan(args);
  if (*param == "FOCUS" && args.peekUpper() == "OBJECT") return cameraFocusObject(args);
  const bool vector = *param == "EYE" || *param == "LOOKAT" || *param == "UP";
  int valueCount = vector ? 3 : 1;
  const int* tracks = *param == "EYE" ? program_.camera.eye : *param == "LOOKAT" ? program_.camera.lookAt
                      : *param == "UP" ? program_.camera.up : *param == "FOV" ? &program_.camera.fov
                      : *param == "FOCAL" ? &program_.camera.focal : *param == "FSTOP" ? &program_.camera.fStop : &program_.camera.focus;
  if (!cameraParameterAllowed(args, *param, paramLoc)) return;
  std::optional<KeyLoop> keys;
  if (args.remaining() == static_cast<std::size_t>(valueCount + 3)) {
    keys = readKeyLoop(args);
    if (!keys) return;
  } else if (args.remaining() != static_cast<std::size_t>(valueCount)) {
    std::string values = !vector ? cameraValueName(*param) : "x y z";
    const FileLoc& loc = args.remaining() ? args.peek()->loc : args.command().endLoc;
    args.fail(loc, 1, "CAMERA " + *param + ": expected " + values + " or <key1> <key2> <step> " + values + ", got " +
                          std::to_string(args.remaining()) + " argument" + (args.remaining() == 1 ? "" : "s"));
    return;
  }
  double values[3] = {0, 0, 0};
  for (int i = 0; i < valueCount; ++i) {
    static constexpr const char* kNames[3] = {"x", "y", "z"};
    std::optional<double> v = vector ? args.number(kNames[i], -kMaxCoordinate, kMaxCoordinate) : readCameraValue(args, *param);
    if (!v) return;
    values[i] = *v;
  }
  args.expectEnd();
  if (!args.ok()) return;
  if (keys && !admitKeys(args, keys->count() * static_cast<std::size_t>(valueCount))) return;
  noteCameraParameter(*param, args.command().name.loc);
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

}  // namespace hf::script
