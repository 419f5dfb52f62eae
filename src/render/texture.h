// Textures for the renderer: images decoded once through OpenImageIO into linear float RGBA with
// a box-filtered mip chain, and filtered (trilinear) lookups.
#pragma once

#include "core/limits.h"
#include "core/math.h"
#include "mesh/mesh.h"

#include <filesystem>
#include <memory>
#include <vector>

namespace hf::render {

struct Rgba {
  float r = 0, g = 0, b = 0, a = 1;
};

class Texture {
 public:
  // How an 8- or 16-bit image's colour channels are encoded. Float images (EXR, HDR) are always
  // taken as linear. Alpha is always linear (glTF says so).
  enum class Encoding { Srgb, Linear };
  enum class Wrap { Repeat, Clamp };

  // Decodes a glTF image from its bytes (PNG, JPEG, or anything OpenImageIO reads from memory).
  // Throws RenderError naming the image when it cannot be decoded, and, before any pixel is
  // allocated, when its header declares more than limits.imagePixels pixels.
  static std::shared_ptr<const Texture> decode(const mesh::TextureImage& image, Encoding encoding,
                                               const ResourceLimits& limits = {});
  // Reads an image file (an EXR environment). Throws RenderError, also for a file that is not a
  // regular file or is over limits.assetBytes, and for more than limits.imagePixels pixels (from
  // its header, before any pixel is allocated).
  static std::shared_ptr<const Texture> read(const std::filesystem::path& file, Encoding encoding,
                                             const ResourceLimits& limits = {});
  // From linear RGBA pixels, rows from the top (tests, generated maps). width, height >= 1.
  Texture(int width, int height, std::vector<Rgba> pixels);

  int width() const { return levels_[0].width; }
  int height() const { return levels_[0].height; }
  int levelCount() const { return static_cast<int>(levels_.size()); }

  // A filtered lookup at (u, v), glTF's convention: (0, 0) the top-left corner of the image, (1, 1)
  // the bottom-right. `lod` picks the mip level (0 the full image, each step halves it; fractions
  // blend two levels, beyond the last level is the last); bilinear within a level.
  Rgba sample(float u, float v, float lod, Wrap wrapU = Wrap::Repeat, Wrap wrapV = Wrap::Repeat) const;

  // The lod at which one pixel's footprint covers `texels` texels of the full image (>= 0).
  static float lodForFootprint(float texels);

 private:
  struct Level {
    int width = 0, height = 0;
    std::vector<Rgba> pixels;
  };
  Rgba bilinear(const Level& level, float u, float v, Wrap wrapU, Wrap wrapV) const;
  void buildMipChain();
  std::vector<Level> levels_;
};

// The lat-long (equirectangular) mapping of an environment image, +Y up (scenes/env/README.md):
// u = 0.5 + atan2(d.x, -d.z) / 2pi, v = acos(d.y) / pi, so the image's centre column is the
// direction -Z (what the default camera looks towards) and its top row is straight up.
Vec2f latLongCoordinates(const Vec3f& unitDirection);
// The inverse: the unit direction at lat-long coordinates (u, v).
Vec3f latLongDirection(float u, float v);

// The diffuse convolution of a lat-long environment: at each direction n, the cosine-weighted
// mean of the radiance over the hemisphere around n (irradiance / pi), as a small lat-long map
// (32 x 16). A Lambert surface facing n reflects albedo times this; it is what lets the renderer
// light diffuse surfaces by an environment without noise, occlusion rays only scaling it.
std::shared_ptr<const Texture> diffuseConvolution(const Texture& environment);

}  // namespace hf::render
