// Internal to src/render (include render/renderer.h from outside the stage): the renderer's random
// numbers and sample patterns. Every number is a hash of integers, so an image depends only on
// (pixel, sample, frame) and is the same for any thread count, on any machine.
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace hf::render {

// Chris Wellons' lowbias32: cheap, well-mixed, and the same on every machine.
inline std::uint32_t mix32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

// The top 24 bits as a float in [0, 1).
inline float toUnitFloat(std::uint32_t bits) { return static_cast<float>(bits >> 8) * 0x1.0p-24f; }

// The renderer's hash, inlined so that the camera-ray loop vectorises (bit-identical to
// hf::render::sampleHash, which only tests call).
inline std::uint32_t inlineSampleHash(std::uint32_t x, std::uint32_t y, std::uint32_t sample, std::uint32_t frame) {
  return mix32(x ^ mix32(y ^ mix32(sample ^ mix32(frame + 0x9e3779b9U))));
}

// The n-th independent uniform number of a sample's stream.
inline float streamFloat(std::uint32_t hash, std::uint32_t n) { return toUnitFloat(mix32(hash ^ (n * 0x9e3779b9U + 0x632be5abU))); }

// The grid that stratifies `count` samples of a pixel: ceil(sqrt(count)) columns and as many rows
// as it takes (the last row may be partly empty).
struct StrataGrid {
  int columns = 1, rows = 1;
};
inline StrataGrid strataGrid(int count) {
  StrataGrid grid;
  grid.columns = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(count))));
  grid.rows = (count + grid.columns - 1) / grid.columns;
  return grid;
}

// One stratified 2D point per (pixel, sample, salt): the pixel's samples fall in distinct cells
// of a `columns` x `rows` grid, the assignment rotated per pixel so neighbours differ. `pixelKey`
// is the pixel's hash (the same for all its samples), `hash` the sample's stream.
inline void stratified(std::uint32_t pixelKey, std::uint32_t hash, int index, int columns, int rows, std::uint32_t salt, float* a, float* b) {
  const int cells = columns * rows;
  const int cell = static_cast<int>((static_cast<std::uint32_t>(index) + mix32(pixelKey ^ salt)) % static_cast<std::uint32_t>(cells));
  *a = (static_cast<float>(cell % columns) + streamFloat(hash, 2 * salt)) / static_cast<float>(columns);
  *b = (static_cast<float>(cell / columns) + streamFloat(hash, 2 * salt + 1)) / static_cast<float>(rows);
}

// A cosine-distributed unit direction about the unit normal n from a uniform point (a, b) of the
// unit square (Malley's method), in the branchless orthonormal basis of Duff et al. 2017.
inline void cosineDirection(float a, float b, float nx, float ny, float nz, float* dx, float* dy, float* dz) {
  float r = std::sqrt(a), phi = 2.0f * kPi * b;
  float lx = r * std::cos(phi), ly = r * std::sin(phi), lz = std::sqrt(std::max(0.0f, 1.0f - a));
  float sign = std::copysign(1.0f, nz);
  float aa = -1.0f / (sign + nz), bb = nx * ny * aa;
  float tx = 1.0f + sign * nx * nx * aa, ty = sign * bb, tz = -sign * nx;
  float bx = bb, by = sign + ny * ny * aa, bz = -ny;
  *dx = tx * lx + bx * ly + nx * lz, *dy = ty * lx + by * ly + ny * lz, *dz = tz * lx + bz * ly + nz * lz;
}

}  // namespace hf::render
