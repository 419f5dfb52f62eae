// What one frame asks of the machine: its samples and the memory it holds while it renders and is
// written, checked against ResourceLimits::samplesPerFrame and ResourceLimits::frameMemory before
// anything is allocated. The resolver checks the script's RESOLUTION and SAMPLES with it; the
// render command checks again after --resolution, --spp, --aov and the output formats.
#pragma once

#include "core/limits.h"

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>

namespace hf::script {

// The float channels every AOV adds after R G B A: Z, N.x N.y N.z, P.x P.y P.z, albedo.R/G/B, id
// (render::frameChannels(render::kAovAll) has 4 + this many; a test holds the two together).
inline constexpr int kAllAovChannels = 11;

// One frame as it will be rendered.
struct FrameShape {
  int width = 0;            // pixels, >= 1
  int height = 0;
  int samples = 0;          // per pixel
  int aovChannels = 0;      // float channels beyond R G B A (0 .. kAllAovChannels)
  bool exr = true;          // written as an EXR, a PNG, or both
  bool png = true;
};

struct FrameEstimate {
  std::uint64_t samples = 0;  // width x height x samples per pixel
  std::uint64_t bytes = 0;    // the frame's buffers at their peak (below)
};

// What a frame holds at its peak, from what the renderer and the writers allocate (the scene, the
// BVHs and the textures are the shot's, not the frame's):
//   - the film, width x height x (4 + aovChannels) floats, twice: the frame being written on the
//     writer's thread while the next one renders into a second buffer (app/frame_writer.h);
//   - the EXR's R G B A converted to half (8 bytes a pixel; the float AOVs are written in place);
//   - the PNG's 8-bit R G B (3 bytes a pixel).
// The per-thread tile accumulators (15 KB a tile) and the encoders' line buffers are left out:
// a few megabytes at most. Products saturate at UINT64_MAX, so any int sizes are safe.
inline FrameEstimate estimateFrame(const FrameShape& shape) {
  auto times = [](std::uint64_t a, std::uint64_t b) { return b != 0 && a > UINT64_MAX / b ? UINT64_MAX : a * b; };
  auto whole = [](int n) { return n > 0 ? static_cast<std::uint64_t>(n) : 0u; };
  const std::uint64_t pixels = times(whole(shape.width), whole(shape.height));
  const std::uint64_t perPixel = 2 * (4 + whole(shape.aovChannels)) * sizeof(float) + (shape.exr ? 4 * 2 : 0) + (shape.png ? 3 : 0);
  return {times(pixels, whole(shape.samples)), times(pixels, perPixel)};
}

// Why a frame is refused: which limit, and the message (with the numbers and how to raise it).
struct FrameBudgetError {
  bool samples = false;     // true: samples-per-frame; false: frame-memory
  std::string message;
};

// Bytes as the user reads them: "35.2 GiB", "812.0 MiB".
inline std::string formatBytes(std::uint64_t bytes) {
  static constexpr const char* kUnits[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1024 && unit < 6) {
    value /= 1024;
    ++unit;
  }
  char text[32];
  std::snprintf(text, sizeof text, unit == 0 ? "%.0f %s" : "%.1f %s", value, kUnits[unit]);
  return text;
}

// Nothing when the frame is within both limits; the samples limit is checked first.
inline std::optional<FrameBudgetError> checkFrameBudget(const FrameShape& shape, const ResourceLimits& limits) {
  const FrameEstimate estimate = estimateFrame(shape);
  const std::string size = std::to_string(shape.width) + " x " + std::to_string(shape.height);
  if (estimate.samples > limits.samplesPerFrame)
    return FrameBudgetError{true, "a " + size + " frame at " + std::to_string(shape.samples) + " samples per pixel traces " +
                                      std::to_string(estimate.samples) + " samples, more than allowed: " +
                                      raiseLimitHint("samples-per-frame", limits.samplesPerFrame)};
  if (estimate.bytes > limits.frameMemory) {
    const std::string channels = std::to_string(4 + shape.aovChannels) + " channel" + (4 + shape.aovChannels == 1 ? "" : "s");
    const std::string formats = shape.exr && shape.png ? "EXR and PNG" : shape.exr ? "EXR" : "PNG";
    return FrameBudgetError{false, "a " + size + " frame of " + channels + " (" + formats + ") holds about " + formatBytes(estimate.bytes) +
                                       " while it renders, more than allowed (" + formatBytes(limits.frameMemory) + "): " +
                                       raiseLimitHint("frame-memory", limits.frameMemory)};
  }
  return std::nullopt;
}

}  // namespace hf::script
