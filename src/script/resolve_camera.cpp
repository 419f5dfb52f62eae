// The film camera's commands beside CAMERA's tracks (resolve_scene.cpp): FILMBACK, FOCUS OBJECT,
// CHAN, the rules between the lens and placement forms, and SHUTTER (docs/language.md, "Camera").
#include "script/chan_file.h"
#include "script/resolver.h"

#include <cctype>

namespace hf::script {

namespace {
// "line N" of a location, for messages that point back at an earlier command.
std::string lineOf(const FileLoc& loc) { return std::string(loc.file) + ":" + std::to_string(loc.line) + ":" + std::to_string(loc.col); }
}  // namespace

std::string Resolver::cameraValueName(const std::string& param) {
  if (param == "FOV") return "degrees";
  if (param == "FOCAL") return "millimetres";
  if (param == "FSTOP") return "f-number";
  return "metres";
}

std::optional<double> Resolver::readCameraValue(ArgReader& args, const std::string& param) {
  if (param == "FOV") return args.number("field of view (degrees)", 0.01, 179.0);
  if (param == "FOCAL") return args.number("focal length (millimetres)", 1.0, 10000.0);
  if (param == "FSTOP") return args.number("f-number (0: a pinhole)", 0.0, 1000.0);
  return args.number("focus distance (metres)", 0.001, kMaxCoordinate);
}

bool Resolver::cameraParameterAllowed(ArgReader& args, const std::string& param, const FileLoc& at) {
  auto refuse = [&](const std::string& message) {
    args.fail(at, static_cast<int>(param.size()), message);
    return false;
  };
  if (param == "FOV" && focalAt_) return refuse("CAMERA FOV: the lens is a focal length already (CAMERA FOCAL at " + lineOf(*focalAt_) + "); write one of them");
  if (param == "FOCAL" && fovAt_) return refuse("CAMERA FOCAL: the lens is a field of view already (CAMERA FOV at " + lineOf(*fovAt_) + "); write one of them");
  const bool placement = param == "EYE" || param == "LOOKAT" || param == "UP";
  if (program_.cameraFile && placement)
    return refuse("CAMERA " + param + ": the camera is placed by the CAMERA CHAN file at " + lineOf(program_.cameraFile->loc));
  if (program_.cameraFile && program_.cameraFile->hasFov && (param == "FOV" || param == "FOCAL"))
    return refuse("CAMERA " + param + ": the field of view comes from the CAMERA CHAN file at " + lineOf(program_.cameraFile->loc) +
                  " (its 8th column)");
  return true;
}

void Resolver::noteCameraParameter(const std::string& param, const FileLoc& loc) {
  if (param == "FOV" && !fovAt_) fovAt_ = loc;
  if (param == "FOCAL" && !focalAt_) focalAt_ = loc;
  if ((param == "EYE" || param == "LOOKAT" || param == "UP") && !placementAt_) placementAt_ = loc;
}

// CAMERA FILMBACK width height [HORIZONTAL|VERTICAL] (millimetres)
void Resolver::cameraFilmBack(ArgReader& args) {
  std::optional<double> width = args.number("film back width (millimetres)", 0.1, 1000.0);
  std::optional<double> height = args.number("film back height (millimetres)", 0.1, 1000.0);
  SensorFit fit = SensorFit::Horizontal;
  if (args.ok() && !args.atEnd()) {
    static constexpr std::string_view kFits[] = {"HORIZONTAL", "VERTICAL"};
    std::optional<std::string> which = args.choice("sensor fit", kFits);
    if (which && *which == "VERTICAL") fit = SensorFit::Vertical;
  }
  args.expectEnd();
  if (!args.ok()) return;
  program_.cameraSettings.filmBack = Vec2f(static_cast<float>(*width), static_cast<float>(*height));
  program_.cameraSettings.fit = fit;
}

// CAMERA FOCUS OBJECT name: the plane of focus through the object's origin, every frame.
void Resolver::cameraFocusObject(ArgReader& args) {
  args.word("OBJECT");
  const Token* name = args.word("object name");
  args.expectEnd();
  if (!args.ok()) return;
  program_.cameraSettings.focusObject = name->text;
  program_.cameraSettings.focusObjectLoc = name->loc;
  pendingObjectRefs_.push_back({name->loc, name->length, name->text, args.command().expansion});
}

// CAMERA CHAN file.chan: a tracked camera (chan_file.h).
void Resolver::cameraChan(ArgReader& args) {
  const Token* fileToken = args.word("channel file (.chan)");
  args.expectEnd();
  if (!args.ok()) return;
  if (program_.cameraFile) {
    args.fail(args.command().name.loc, args.command().name.length, "CAMERA CHAN: the camera is read from a file already (at " +
                                                                        lineOf(program_.cameraFile->loc) + ")");
    return;
  }
  if (placementAt_) {
    args.fail(fileToken->loc, fileToken->length, "CAMERA CHAN: the camera is placed by CAMERA EYE/LOOKAT/UP already (at " + lineOf(*placementAt_) +
                                                     "); a tracked camera replaces them");
    return;
  }
  std::optional<std::filesystem::path> file = existingFile(args, *fileToken);
  if (!file) return;
  std::string error;
  std::optional<CameraFile> camera = readChanFile(*file, limits_.assetBytes, &error);
  if (!camera) {
    args.fail(fileToken->loc, fileToken->length, "CAMERA CHAN: " + error);
    return;
  }
  if (camera->hasFov && (fovAt_ || focalAt_)) {
    args.fail(fileToken->loc, fileToken->length, "CAMERA CHAN: the file has a field of view column, and CAMERA " +
                                                     std::string(fovAt_ ? "FOV" : "FOCAL") + " was written at " + lineOf(fovAt_ ? *fovAt_ : *focalAt_));
    return;
  }
  camera->loc = args.command().name.loc;
  program_.cameraFile = std::move(*camera);
}

// SHUTTER length [STEPS n] (centred on the frame) | SHUTTER open close [STEPS n] (frames)
void Resolver::shutter(ArgReader& args) {
  std::optional<double> first = args.number("shutter (frames)", -1.0, 1.0);
  std::optional<double> second;
  // A second number is the close; a word starts the options.
  const std::string next = args.peekUpper();
  const bool word = !next.empty() && std::isalpha(static_cast<unsigned char>(next.front()));
  if (args.ok() && !args.atEnd() && !word) second = args.number("shutter close (frames)", -1.0, 1.0);
  int steps = 2;
  if (args.ok() && !args.atEnd()) {
    static constexpr std::string_view kOptions[] = {"STEPS"};
    if (args.choice("shutter option", kOptions))
      if (std::optional<int> n = args.integer("time steps", 2, 16)) steps = *n;
  }
  args.expectEnd();
  if (!args.ok()) return;
  Shutter shutter;
  shutter.steps = steps;
  const RawCommand& c = args.command();
  if (!second) {
    if (*first < 0) {
      args.fail(c.args[0].loc, c.args[0].length, "SHUTTER: the shutter's length must be 0 to 1 frame, got " + c.args[0].text);
      return;
    }
    shutter.open = -*first / 2, shutter.close = *first / 2;
  } else {
    if (*second < *first || *second - *first > 1) {
      args.fail(c.args[1].loc, c.args[1].length, "SHUTTER: close must be from open to open + 1 frame, got " + c.args[0].text + " to " +
                                                     c.args[1].text);
      return;
    }
    shutter.open = *first, shutter.close = *second;
  }
  program_.shutter = shutter;
}

}  // namespace hf::script
