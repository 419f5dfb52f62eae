// The Program: a resolved script, the plain-data IR every later stage reads.
//
// Everything here is validated: numbers are finite and in range, names are unique, and each record
// keeps the FileLoc of the command that made it so later stages can still point at the script.
#pragma once

#include "core/math.h"
#include "script/source.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace hf::script {

// The value a parameter takes at one keyframe number.
struct ScalarKey {
  int key = 0;
  double value = 0;
  FileLoc loc;
};

// One animated parameter (for example "CAMERA.EYE.X"): values at keyframe numbers, sorted by key,
// at most one per key (a later command for the same key overrides an earlier one).
struct Track {
  std::string name;
  double restValue = 0;          // the value when the track has no key
  std::vector<ScalarKey> keys;
};

// An explicit KEY command: keyframe number -> time, plus Kochanek-Bartels shape parameters.
struct KeyTiming {
  int key = 0;
  double time = 0;          // seconds
  double tension = 0;       // all three in [-1, 1]; 0, 0, 0 is Catmull-Rom
  double continuity = 0;
  double bias = 0;
  FileLoc loc;
};

enum class LightKind { Point, Sun };

struct LightDecl {
  std::string name;
  LightKind kind = LightKind::Point;
  Vec3f position{0, 0, 0};     // Point: where the light is (metres)
  Vec3f direction{0, -1, 0};   // Sun: the unit direction the light travels in
  float intensity = 1;         // Point: W/sr-like, falls off with 1/d^2; Sun: irradiance
  Color3f color{1, 1, 1};
  FileLoc loc;
};

enum class ObjectShape { File, Sphere, Box, Plane };

struct ObjectDecl {
  std::string name;               // unique, case-insensitive; referred to by OBJECTS, AUTO_*...
  ObjectShape shape = ObjectShape::File;
  std::filesystem::path file;     // File: resolved relative to the script that named it
  FileLoc fileLoc;                // File: where the file name was written
  float radius = 0.5f;            // Sphere
  Vec3f size{1, 1, 1};            // Box: edge lengths; Plane: size.x is the side length
  Vec3f at{0, 0, 0};              // translation (metres)
  Vec3f rotate{0, 0, 0};          // XYZ Euler angles (degrees), X applied first
  float scale = 1;                // uniform
  std::optional<Color3f> color;   // overrides the asset's base colour
  FileLoc loc;
};

// Output file pattern: '#' runs are replaced by the zero-padded frame number (Blender's convention).
struct OutputDecl {
  std::string pattern;            // e.g. "frames/shot.####.exr"
  FileLoc loc;
};

// Indices into Program::tracks of the camera's animated parameters.
struct CameraTracks {
  int eye[3] = {-1, -1, -1};
  int lookAt[3] = {-1, -1, -1};
  int up[3] = {-1, -1, -1};
  int fov = -1;                   // vertical field of view, degrees
};

struct Program {
  std::filesystem::path scriptPath;   // the top-level script
  double fps = 24;
  std::vector<KeyTiming> keyTimings;  // explicit KEY commands only, sorted by key
  std::optional<int> firstFrame;      // FRAMES; absent: first to last key
  std::optional<int> lastFrame;
  int width = 1920;
  int height = 1080;
  int samples = 16;                   // per pixel
  std::optional<OutputDecl> output;
  Color3f background{0.0f, 0.0f, 0.0f};
  Color3f ambient{0.06f, 0.065f, 0.075f};
  std::vector<Track> tracks;
  CameraTracks camera;
  std::vector<LightDecl> lights;
  std::vector<ObjectDecl> objects;

  // The track of that name (upper-case, e.g. "CAMERA.FOV"), or nullptr.
  const Track* findTrack(std::string_view name) const {
    for (const Track& track : tracks)
      if (track.name == name) return &track;
    return nullptr;
  }
};

}  // namespace hf::script
