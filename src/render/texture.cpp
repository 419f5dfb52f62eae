#include "render/texture.h"

#include "render/render_error.h"

#include "mesh/asset_policy.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>

namespace hf::render {

namespace {

float srgbToLinear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

// Reads the first subimage of an open input into linear RGBA (grey -> RGB, no alpha -> 1). The
// size is checked against the limit from the header first; the pixels are then read a strip of
// rows at a time, so that only the RGBA result is ever held whole.
std::vector<Rgba> readPixels(OIIO::ImageInput& input, const std::string& what, Texture::Encoding encoding,
                             const ResourceLimits& limits, int* width, int* height) {
  const OIIO::ImageSpec& spec = input.spec();
  if (spec.width < 1 || spec.height < 1 || spec.depth > 1) throw RenderError(what + ": not a 2D image");
  if (spec.nchannels < 1) throw RenderError(what + ": has no channels");
  const std::string excess = mesh::imagePixelsExcess(static_cast<std::uint64_t>(spec.width), static_cast<std::uint64_t>(spec.height), limits);
  if (!excess.empty()) throw RenderError(what + ": " + excess);
  const int channels = spec.nchannels;
  const bool floatData = spec.format.basetype == OIIO::TypeDesc::FLOAT || spec.format.basetype == OIIO::TypeDesc::HALF ||
                         spec.format.basetype == OIIO::TypeDesc::DOUBLE;
  const bool decodeSrgb = encoding == Texture::Encoding::Srgb && !floatData;
  // Grey, grey + alpha, RGB, RGBA (and more, the extra channels ignored).
  const int alphaChannel = spec.alpha_channel >= 0 ? spec.alpha_channel : (channels == 2 || channels >= 4 ? channels - 1 : -1);
  const auto rowPixels = static_cast<std::size_t>(spec.width);
  std::vector<Rgba> pixels(rowPixels * static_cast<std::size_t>(spec.height));
  constexpr int kStripRows = 64;
  std::vector<float> raw(rowPixels * static_cast<std::size_t>(std::min(kStripRows, spec.height)) * static_cast<std::size_t>(channels));
  for (int y0 = 0; y0 < spec.height; y0 += kStripRows) {
    const int y1 = std::min(spec.height, y0 + kStripRows);
    if (!input.read_scanlines(0, 0, spec.y + y0, spec.y + y1, 0, 0, channels, OIIO::TypeDesc::FLOAT, raw.data()))
      throw RenderError(what + ": cannot decode it: " + input.geterror());
    const std::size_t first = static_cast<std::size_t>(y0) * rowPixels;
    const std::size_t count = static_cast<std::size_t>(y1 - y0) * rowPixels;
    for (std::size_t i = 0; i < count; ++i) {
      const float* p = &raw[i * static_cast<std::size_t>(channels)];
      float rgb[3];
      for (int c = 0; c < 3; ++c) {
        float value = channels >= 3 ? p[c] : p[0];
        if (!std::isfinite(value)) value = 0;
        rgb[c] = decodeSrgb ? srgbToLinear(value) : value;
      }
      pixels[first + i] = {rgb[0], rgb[1], rgb[2], alphaChannel >= 0 ? std::clamp(p[alphaChannel], 0.0f, 1.0f) : 1.0f};
    }
  }
  *width = spec.width;
  *height = spec.height;
  return pixels;
}

// glTF's images hold straight (unassociated) alpha; OpenImageIO would premultiply PNGs by default.
OIIO::ImageSpec straightAlpha() {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  return config;
}

float wrapCoordinate(float x, int size, Texture::Wrap wrap, int* i0, int* i1) {
  // x in texels, pixel centres at i + 0.5
  float f = x - 0.5f;
  float fl = std::floor(f);
  int i = static_cast<int>(fl);
  float t = f - fl;
  if (wrap == Texture::Wrap::Repeat) {
    i %= size;
    if (i < 0) i += size;
    *i0 = i;
    *i1 = i + 1 == size ? 0 : i + 1;
  } else {
    *i0 = std::clamp(i, 0, size - 1);
    *i1 = std::clamp(i + 1, 0, size - 1);
  }
  return t;
}

Rgba lerp(const Rgba& a, const Rgba& b, float t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t, a.a + (b.a - a.a) * t};
}

}  // namespace

Texture::Texture(int width, int height, std::vector<Rgba> pixels) {
  if (width < 1 || height < 1 || pixels.size() != static_cast<std::size_t>(width) * height)
    throw RenderError("a texture needs width * height pixels, at least 1x1");
  levels_.push_back({width, height, std::move(pixels)});
  buildMipChain();
}

std::shared_ptr<const Texture> Texture::decode(const mesh::TextureImage& image, Encoding encoding, const ResourceLimits& limits) {
  const std::string what = "texture image '" + mesh::printableExcerpt(image.name) + "'";
  // OpenImageIO picks its reader by the file name's extension, then checks the bytes.
  std::string name = image.file.empty() ? std::string("embedded") : image.file.filename().string();
  if (image.mimeType == "image/png") name += ".png";
  else if (image.mimeType == "image/jpeg") name += ".jpg";
  OIIO::Filesystem::IOMemReader memory(image.encoded.data(), image.encoded.size());
  OIIO::ImageSpec config = straightAlpha();
  // With a configuration, OpenImageIO 2.4's readers take the proxy from it, not from the argument.
  OIIO::Filesystem::IOProxy* proxy = &memory;
  config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  std::unique_ptr<OIIO::ImageInput> input = OIIO::ImageInput::open(name, &config, &memory);
  if (!input) throw RenderError(what + ": cannot decode it: " + mesh::printableExcerpt(OIIO::geterror(), 400));
  int width = 0, height = 0;
  std::vector<Rgba> pixels = readPixels(*input, what, encoding, limits, &width, &height);
  return std::make_shared<const Texture>(width, height, std::move(pixels));
}

std::shared_ptr<const Texture> Texture::read(const std::filesystem::path& file, Encoding encoding, const ResourceLimits& limits) {
  const std::string what = "image " + file.string();
  // OpenImageIO opens the file itself: only a regular file, of at most the asset-bytes limit.
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(file, ec);
  if (!ec && status.type() != std::filesystem::file_type::regular && status.type() != std::filesystem::file_type::not_found)
    throw RenderError(what + ": not a regular file");
  if (const std::uintmax_t size = std::filesystem::file_size(file, ec); !ec && size > limits.assetBytes)
    throw RenderError(what + ": is " + std::to_string(size) + " bytes, over the asset-bytes limit; " + raiseLimitHint("asset-bytes", limits.assetBytes));
  const OIIO::ImageSpec config = straightAlpha();
  std::unique_ptr<OIIO::ImageInput> input = OIIO::ImageInput::open(file.string(), &config);
  if (!input) throw RenderError(what + ": cannot read it: " + mesh::printableExcerpt(OIIO::geterror(), 400));
  int width = 0, height = 0;
  std::vector<Rgba> pixels = readPixels(*input, what, encoding, limits, &width, &height);
  return std::make_shared<const Texture>(width, height, std::move(pixels));
}

void Texture::buildMipChain() {
  // Box filter by 2x2 (an odd edge's last texel is counted once more): every level averages
  // the one above, so a distant texture shows its mean colour instead of aliasing.
  while (levels_.back().width > 1 || levels_.back().height > 1) {
    const Level& above = levels_.back();
    Level level;
    level.width = std::max(1, above.width / 2);
    level.height = std::max(1, above.height / 2);
    level.pixels.resize(static_cast<std::size_t>(level.width) * level.height);
    for (int y = 0; y < level.height; ++y) {
      for (int x = 0; x < level.width; ++x) {
        Rgba sum{0, 0, 0, 0};
        for (int dy = 0; dy < 2; ++dy) {
          for (int dx = 0; dx < 2; ++dx) {
            int sx = std::min(2 * x + dx, above.width - 1), sy = std::min(2 * y + dy, above.height - 1);
            const Rgba& p = above.pixels[static_cast<std::size_t>(sy) * above.width + sx];
            sum.r += p.r, sum.g += p.g, sum.b += p.b, sum.a += p.a;
          }
        }
        level.pixels[static_cast<std::size_t>(y) * level.width + x] = {sum.r * 0.25f, sum.g * 0.25f, sum.b * 0.25f, sum.a * 0.25f};
      }
    }
    levels_.push_back(std::move(level));
  }
}

Rgba Texture::bilinear(const Level& level, float u, float v, Wrap wrapU, Wrap wrapV) const {
  int x0, x1, y0, y1;
  float tx = wrapCoordinate(u * static_cast<float>(level.width), level.width, wrapU, &x0, &x1);
  float ty = wrapCoordinate(v * static_cast<float>(level.height), level.height, wrapV, &y0, &y1);
  const Rgba* row0 = &level.pixels[static_cast<std::size_t>(y0) * level.width];
  const Rgba* row1 = &level.pixels[static_cast<std::size_t>(y1) * level.width];
  return lerp(lerp(row0[x0], row0[x1], tx), lerp(row1[x0], row1[x1], tx), ty);
}

Rgba Texture::sample(float u, float v, float lod, Wrap wrapU, Wrap wrapV) const {
  if (!std::isfinite(u) || !std::isfinite(v)) u = v = 0;
  if (!(lod > 0)) return bilinear(levels_[0], u, v, wrapU, wrapV);
  const float last = static_cast<float>(levels_.size() - 1);
  if (lod >= last) return bilinear(levels_.back(), u, v, wrapU, wrapV);
  int level = static_cast<int>(lod);
  float t = lod - static_cast<float>(level);
  return lerp(bilinear(levels_[level], u, v, wrapU, wrapV), bilinear(levels_[level + 1], u, v, wrapU, wrapV), t);
}

float Texture::lodForFootprint(float texels) { return texels > 1 ? std::log2(texels) : 0.0f; }

Vec2f latLongCoordinates(const Vec3f& d) {
  float u = 0.5f + std::atan2(d.x, -d.z) * (0.5f / kPi);
  float v = std::acos(std::clamp(d.y, -1.0f, 1.0f)) / kPi;
  return Vec2f(u, v);
}

Vec3f latLongDirection(float u, float v) {
  const float phi = 2.0f * kPi * (u - 0.5f), theta = kPi * v;
  return Vec3f(std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi));
}

std::shared_ptr<const Texture> diffuseConvolution(const Texture& environment) {
  // The source at about 64 x 32 texels (its mip level), each texel weighted by its solid angle.
  constexpr int kSourceWidth = 64, kSourceHeight = 32, kWidth = 32, kHeight = 16;
  const float lod = std::max(0.0f, std::log2(static_cast<float>(environment.width()) / kSourceWidth));
  struct Texel {
    Vec3f direction;
    Rgba radiance;  // times the texel's solid angle
  };
  std::vector<Texel> source;
  source.reserve(kSourceWidth * kSourceHeight);
  for (int y = 0; y < kSourceHeight; ++y) {
    const float v = (static_cast<float>(y) + 0.5f) / kSourceHeight;
    const float solidAngle = (2.0f * kPi / kSourceWidth) * (kPi / kSourceHeight) * std::sin(kPi * v);
    for (int x = 0; x < kSourceWidth; ++x) {
      const float u = (static_cast<float>(x) + 0.5f) / kSourceWidth;
      Rgba r = environment.sample(u, v, lod, Texture::Wrap::Repeat, Texture::Wrap::Clamp);
      source.push_back({latLongDirection(u, v), {r.r * solidAngle, r.g * solidAngle, r.b * solidAngle, 1}});
    }
  }
  std::vector<Rgba> pixels(kWidth * kHeight);
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const Vec3f n = latLongDirection((static_cast<float>(x) + 0.5f) / kWidth, (static_cast<float>(y) + 0.5f) / kHeight);
      Rgba sum{0, 0, 0, 1};
      for (const Texel& t : source) {
        const float c = n ^ t.direction;
        if (c <= 0) continue;
        sum.r += t.radiance.r * c, sum.g += t.radiance.g * c, sum.b += t.radiance.b * c;
      }
      pixels[static_cast<std::size_t>(y) * kWidth + x] = {sum.r / kPi, sum.g / kPi, sum.b / kPi, 1};
    }
  }
  return std::make_shared<const Texture>(kWidth, kHeight, std::move(pixels));
}

}  // namespace hf::render
