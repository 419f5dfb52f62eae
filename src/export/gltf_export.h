// The export stage: a shot written as one glTF 2.0 binary (.glb) for Blender, Houdini or a game
// engine (docs/interop.md). What goes in:
//   - each hand (skin and nails, one mesh of two primitives, in world space on an untransformed
//     node): its rest mesh plus one morph target per exported frame, the POSITION deltas and (for
//     the skin) the NORMAL deltas of what Shot::prepareFrame + Shot::hands() give at that frame,
//     i.e. the vertices the renderer draws (JLD, contacts, contact-aware skin and all). Each delta
//     accessor is dense, sparse (only the vertices that moved) or empty (nothing moved), whichever
//     is smallest. A "weights" channel, LINEAR, puts target k at 1 and every other at 0 at frame
//     k's time: exact at the frames, a cross-fade between neighbours in between (a player at a
//     higher rate sees the motion, not a held pose). The targets are named "frame NNNN"
//     (mesh extras.targetNames, which Blender uses for the shape keys).
//   - each loaded OBJECT: a node with its asset's meshes (at its size), its transform per frame as
//     translation/rotation/scale channels (LINEAR; static objects get the node's TRS only).
//   - the camera: a perspective camera with the yfov the renderer uses on the script's
//     RESOLUTION and that aspect ratio, its node animated (LINEAR). glTF cannot animate a field
//     of view: an animated FOV or focal length exports the first frame's (a note says so).
//   - the renderer's lights (the script's, or three-point lighting) as KHR_lights_punctual: POINT
//     as point, SUN as directional, SPOT as spot (outer cone its angle, inner its angle less the
//     softness), AREA as a spot at the rectangle's centre facing its normal with a 90 degree outer
//     cone (the hemisphere it lights). Intensities are the renderer's (I / d^2 as glTF's candela,
//     a SUN's irradiance as lux), the colour normalized.
//   - materials as metallic-roughness with base colour and normal textures embedded.
//   - frame k's time is k / FPS (the script's).
#pragma once

#include "shot/shot.h"

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace hf::exporter {

struct GltfExportOptions {
  std::vector<int> frames;  // the frames to export: ascending, no duplicates, at least one
  int width = 1920;         // the image the camera's yfov and aspect ratio are for (the script's
  int height = 1080;        //   RESOLUTION, shot::renderSettings)
};

// What was written.
struct GltfExportReport {
  std::size_t bytes = 0;          // the whole .glb
  std::size_t frameBytes = 0;     // the binary data that grows with the frames: the hands' morph
                                  //   targets and every animation's keys (JSON not counted)
  std::size_t targetBytes = 0;    // of those, the hands' morph target deltas alone
  std::size_t handVertices = 0;   // skin and nail vertices, all hands
  std::size_t skinVertices = 0;   // skin vertices, all hands
  int frames = 0;
  int denseDeltas = 0, sparseDeltas = 0, emptyDeltas = 0;  // morph target accessors, by storage
  std::vector<std::string> notes; // what is not exported exactly as rendered (each once)
};

// An export that could not be done or written: the message says what and where.
class ExportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Poses `shot` at each of options.frames (Shot::prepareFrame) and returns the .glb's bytes.
// Throws ExportError for an empty or unordered frame list, or when tinygltf cannot write.
std::vector<unsigned char> exportGlb(shot::Shot& shot, const GltfExportOptions& options, GltfExportReport* report = nullptr);

// Writes `bytes` to `path` through a hidden temporary file in the same folder, synced and renamed
// into place: `path` is either left as it was or whole. Throws ExportError naming the path.
void writeFileAtomically(const std::filesystem::path& path, const std::vector<unsigned char>& bytes);

}  // namespace hf::exporter
