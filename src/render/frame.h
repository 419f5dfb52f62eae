// The rendered frame: plain data handed from the renderer to the image stage.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace hf::render {

// A rectangular image of named float channels, interleaved per pixel, rows from the top.
// Colour channels hold linear, scene-referred values (no display transform).
//
// Channel names follow OpenEXR's conventions: "R", "G", "B", "A" (colour premultiplied by A, the
// coverage, as OpenEXR's colour is), then "Z" (camera distance along the view axis, in metres;
// render::kBackgroundDepth, 1e10, where no surface was hit), and later AOVs such as "N.x".
struct Frame {
  int width = 0;
  int height = 0;
  std::vector<std::string> channelNames;  // channelCount() entries; R,G,B,A first when present
  std::vector<float> pixels;              // width * height * channelCount() values

  std::size_t channelCount() const { return channelNames.size(); }
  // Index of a channel by name, or -1 when the frame has no such channel.
  int channelIndex(const std::string& name) const {
    for (std::size_t i = 0; i < channelNames.size(); ++i)
      if (channelNames[i] == name) return static_cast<int>(i);
    return -1;
  }
  float& at(int x, int y, std::size_t channel) {
    return pixels[(static_cast<std::size_t>(y) * width + x) * channelCount() + channel];
  }
  float at(int x, int y, std::size_t channel) const {
    return pixels[(static_cast<std::size_t>(y) * width + x) * channelCount() + channel];
  }
};

}  // namespace hf::render
