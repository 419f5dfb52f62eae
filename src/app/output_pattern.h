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

// A pattern split once, for naming (and recognising) millions of frames without re-scanning it:
// directory() + prefix + the frame number padded to `width` + suffix. Names are those of
// expandFramePattern.
class FramePattern {
 public:
  explicit FramePattern(std::string_view pattern);
  // The folder part, "" or ending in '/'; the file names below are within it.
  const std::string& directory() const { return directory_; }
  bool numbered() const { return numbered_; }
  // The file name (without the folder) of `frame`, into `out` (reused: no allocation once grown).
  void fileName(int frame, std::string& out) const;
  // The frame whose file name is exactly `name` ("f.0012.exr" for "f.####.exr" is 12; "f.012.exr"
  // and "f.00012.exr" are no frame), or nullopt. A pattern without '#' names no frame.
  std::optional<int> frameOf(std::string_view name) const;

 private:
  std::string directory_, prefix_, suffix_;
  std::size_t width_ = 0;
  bool numbered_ = false;
};

// Why `pattern` cannot name output files, or "" when it can: its file name part (after the last
// '/') must not be empty, "." or "..", nor only an extension (".exr", ".png": a hidden file with
// no name). Checked on -o and OUTPUT, and on each target's pattern after --format.
std::string outputPatternProblem(std::string_view pattern);

struct OutputTarget {
  image::Format format;
  std::string pattern;  // with the format's extension
};

// The files a render writes per frame, or nullopt with `error` set (an unknown format, a pattern
// outputPatternProblem refuses). `formats` is --format ("exr,png"; empty when not given).
// With --format, each format gets the pattern with its extension; without, a pattern ending in
// .exr or .png writes that format, and one with no such extension writes both EXR and PNG.
std::optional<std::vector<OutputTarget>> outputTargets(const std::string& pattern, const std::string& formats, std::string* error);

}  // namespace hf::app
