// Output file names: '#' runs in a pattern become the zero-padded frame number (Blender's
// convention: "shot.####.exr" gives "shot.0012.exr" for frame 12, "shot.-012.exr" for frame -12).
#pragma once

#include "image/image_io.h"

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hf::app {

// Replaces the last run of '#' in the file-name part of `pattern` with `frame`, padded with zeros
// to the run's length (never truncated). A pattern without '#' is returned unchanged.
std::string expandFramePattern(std::string_view pattern, int frame);
bool hasFrameNumber(std::string_view pattern);

struct OutputTarget {
  image::Format format;
  std::string pattern;  // with the format's extension
};

// The files a render writes per frame. `formats` is --format ("exr,png"; empty when not given).
// With --format, each format gets the pattern with its extension; without, a pattern ending in
// .exr or .png writes that format, and one with no such extension writes both EXR and PNG.
std::optional<std::vector<OutputTarget>> outputTargets(const std::string& pattern, const std::string& formats, std::string* error);

}  // namespace hf::app
