// How a shot's frames are set up for the renderer and the writer: the render settings from the
// script with what the command line overrides, and the metadata stored with each frame. The CLI's
// render command, the benchmarks and the tests all build their frames with these two functions,
// so a setting reaches the renderer by one road.
#pragma once

#include "image/image_io.h"
#include "render/renderer.h"
#include "script/program.h"

#include <string>

namespace hf::shot {

class Shot;

// What may replace the script's own settings (the render command's --spp, --resolution, --aov,
// --view, --packet-width). A field at its default keeps the script's value (or the renderer's
// default for what the script does not set).
struct SettingsOverrides {
  int samples = 0;                  // > 0: replaces SAMPLES
  int width = 0, height = 0;        // both > 0: replace RESOLUTION
  unsigned aovs = render::kAovDefault;  // the AOV channels (render::Aov bits) of the EXRs; 0: none
  render::View view = render::View::Shaded;
  int packetWidth = 16;             // rays per Embree packet: 4, 8 or 16
};

// The settings every frame of `program` renders with. frameSeed is 0: set it to the frame
// number before each frame (sampling hashes it).
render::RenderSettings renderSettings(const script::Program& program, const SettingsOverrides& overrides = {});

// The metadata written with a frame rendered from `shot` with `camera` and `settings`: the
// camera matrices (worldToCamera, worldToScreen, worldToNDC), the shot's frame rate, the frame
// number, the script's path, the program's name and version, the owner (the user name the
// process runs as), the capture time, and the id AOV's legend when the frame has that channel.
// PNGs are written opaque, over the settings' background.
//
// The capture time is reproducible, so that the same frame gives the same bytes: the
// environment's SOURCE_DATE_EPOCH when it holds a whole number of seconds (the reproducible-builds
// convention), else the modification time of `scriptPath`, else none (no capDate).
image::FrameInfo frameInfo(const Shot& shot, const render::Camera& camera, const render::RenderSettings& settings,
                           int frameNumber, const std::string& scriptPath);

}  // namespace hf::shot
