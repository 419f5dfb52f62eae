// The image stage: writes rendered frames to disk (OpenEXR for the linear master, PNG for a quick
// look) and reads images back for tests and golden comparisons. Built on OpenImageIO.
#pragma once

#include "render/frame.h"

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hf::image {

// Any failure to read or write an image. The message names the file and carries OpenImageIO's own
// explanation when there is one.
class ImageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Format {
  Exr,  // OpenEXR: linear, RGBA as half, every other channel as float, ZIP compressed
  Png,  // PNG: 8-bit sRGB, RGB or RGBA; only for looking at, not for further processing
};

// "exr" or "png", case-insensitive, with or without a leading dot (so `path.extension()` works);
// nullopt for anything else.
std::optional<Format> formatFromName(std::string_view name);

// The format a file name asks for through its extension ("shot.0001.EXR" -> Exr), or nullopt.
std::optional<Format> formatFromPath(const std::filesystem::path& path);

// Provenance stored with each frame as image metadata.
struct FrameInfo {
  int frame = 0;         // frame number, stored as the int attribute "handfactory:frame"
  std::string script;    // the scene script that produced the frame: "handfactory:script"
  std::string software;  // program name and version: the standard "Software" attribute
  // Further (name, value) pairs stored verbatim as string attributes. Names that OpenImageIO
  // interprets ("compression", "oiio:*", "openexr:*", ...) are passed through too, but the three
  // fields above and the stage's own settings (compression, colour space) always win.
  std::vector<std::pair<std::string, std::string>> extra;
  // PNG only: write RGB and ignore A. The renderer's colour already holds the background where
  // coverage is partial, so its review PNGs are opaque pictures of what the camera saw.
  bool opaquePng = false;
};

// Writes `frame` to `path` in `format`, whatever the extension of `path` says.
//
// EXR: channels keep their names and order; "R", "G", "B", "A" are stored as half (values beyond
// +-65504 become +-inf), all others (e.g. "Z") as 32-bit float, ZIP compression.
// PNG: needs "R", "G" and "B"; writes RGBA when the frame has "A", else RGB; other channels are
// dropped. Colour is taken as premultiplied by A (the OpenEXR convention, see render/frame.h), so
// it is divided by A where 0 < A < 1 (PNG alpha is straight), then clamped to [0, 1] (NaN -> 0),
// encoded with the sRGB transfer curve and rounded to 8 bits. Alpha is clamped, never encoded.
// Both: metadata from `info`.
//
// Atomic: the image goes to a hidden temporary file next to `path` that is renamed over `path`
// once complete, so `path` holds either its previous content or the whole new image, never a
// partial one. Missing parent directories are created. Throws ImageError (after removing the
// temporary file) when the frame is malformed, a directory cannot be created, or writing fails.
void writeFrame(const render::Frame& frame, const std::filesystem::path& path, Format format,
                const FrameInfo& info);

// Reads the first subimage of any file OpenImageIO can read into float channels named as in the
// file. Values are as stored: no colour conversion (a PNG reads back as sRGB-encoded values in
// [0, 1]) and no alpha (un)premultiplication. OpenEXR files come back with R, G, B, A first.
// Throws ImageError if the file is missing, unreadable, deep or volumetric.
render::Frame readFrame(const std::filesystem::path& path);

}  // namespace hf::image
