#include "image/exr_header.h"

#include <OpenEXR/ImfChromaticities.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <stdexcept>

namespace hf::image {

Mat44f screenToNdc(int width, int height) {
  if (width < 1 || height < 1) throw std::invalid_argument("screenToNdc: image size must be at least 1x1");
  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  // Row vectors: x' = (x + w) / 2 and y' = (w - y W/H) / 2, so that after the divide by w the
  // screen's [-1, 1] across the width becomes [0, 1] and its [H/W, -H/W] (top to bottom) [0, 1].
  return Mat44f(0.5f, 0, 0, 0,  //
                0, -0.5f * aspect, 0, 0,  //
                0, 0, 1, 0,  //
                0.5f, 0.5f, 0, 1);
}

namespace detail {

Imath::half finiteHalf(float value) {
  if (!(value == value)) return Imath::half(0.0f);
  return Imath::half(std::clamp(value, -65504.0f, 65504.0f));
}

namespace {

void toFiniteHalvesPortable(const float* pixels, std::size_t channels, std::span<const std::size_t> halfChannels, std::size_t first,
                            std::size_t last, Imath::half* out) {
  const std::size_t count = halfChannels.size();
  for (std::size_t i = first; i < last; ++i)
    for (std::size_t h = 0; h < count; ++h) out[(i - first) * count + h] = finiteHalf(pixels[i * channels + halfChannels[h]]);
}

[[gnu::target("f16c")]] void toFiniteHalvesF16c(const float* pixels, std::size_t channels, std::span<const std::size_t> halfChannels,
                                                 std::size_t first, std::size_t last, Imath::half* out) {
  const std::size_t count = halfChannels.size();
  for (std::size_t i = first; i < last; ++i)
    for (std::size_t h = 0; h < count; ++h) {
      float value = pixels[i * channels + halfChannels[h]];
      value = value == value ? std::clamp(value, -65504.0f, 65504.0f) : 0.0f;
      out[(i - first) * count + h].setBits(static_cast<std::uint16_t>(_cvtss_sh(value, _MM_FROUND_TO_NEAREST_INT)));
    }
}

}  // namespace

void toFiniteHalves(const float* pixels, std::size_t channels, std::span<const std::size_t> halfChannels, std::size_t first, std::size_t last,
                    Imath::half* out) {
  static const bool f16c = __builtin_cpu_supports("f16c");
  if (f16c)
    toFiniteHalvesF16c(pixels, channels, halfChannels, first, last, out);
  else
    toFiniteHalvesPortable(pixels, channels, halfChannels, first, last, out);
}

bool isHalfChannel(const std::string& name) {
  return name == "R" || name == "G" || name == "B" || name == "A" || name.rfind("N.", 0) == 0 || name.rfind("albedo.", 0) == 0;
}

Imf::Rational framesPerSecondRational(double fps) {
  // Video's rates are n * 1000 / 1001; a script says 23.976 or 29.97 and means them.
  for (int n : {24, 30, 48, 60}) {
    const double ntsc = n * 1000.0 / 1001.0;
    if (std::fabs(fps - ntsc) < 0.0005) return Imf::Rational(n * 1000, 1001);
  }
  if (std::fabs(fps - std::round(fps)) < 1e-9) return Imf::Rational(static_cast<int>(std::round(fps)), 1);
  return Imf::Rational(fps);  // OpenEXR's continued fraction
}

std::string capDateUtc(long long secondsSinceEpoch) {
  const std::time_t time = static_cast<std::time_t>(secondsSinceEpoch);
  std::tm utc{};
  if (!::gmtime_r(&time, &utc)) throw std::invalid_argument("capDate: time out of range");
  char text[64];  // room for any int year: -Wformat-truncation counts it
  std::snprintf(text, sizeof text, "%04d:%02d:%02d %02d:%02d:%02d", utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min,
                utc.tm_sec);
  return text;
}

void addFrameAttributes(Imf::Header& header, const FrameInfo& info) {
  // The screen window the worldToScreen convention implies (image_io.h): x from -1 to 1.
  header.screenWindowCenter() = Imath::V2f(0.0f, 0.0f);
  header.screenWindowWidth() = 2.0f;
  // Rec. 709 / sRGB primaries and D65 white: OpenEXR's default Chromaticities, our scene-linear space.
  Imf::addChromaticities(header, Imf::Chromaticities());
  if (info.worldToCamera) Imf::addWorldToCamera(header, *info.worldToCamera);
  if (info.worldToScreen) header.insert("worldToScreen", Imf::M44fAttribute(*info.worldToScreen));
  if (info.worldToNDC) Imf::addWorldToNDC(header, *info.worldToNDC);
  if (info.framesPerSecond > 0) Imf::addFramesPerSecond(header, framesPerSecondRational(info.framesPerSecond));
  if (!info.owner.empty()) Imf::addOwner(header, info.owner);
  if (info.captureTime) {
    Imf::addCapDate(header, capDateUtc(*info.captureTime));
    Imf::addUtcOffset(header, 0.0f);
  }
  header.insert("handfactory:frame", Imf::IntAttribute(info.frame));
  if (!info.script.empty()) header.insert("handfactory:script", Imf::StringAttribute(info.script));
  if (!info.software.empty()) header.insert("Software", Imf::StringAttribute(info.software));
  // The extras never replace an attribute set above or one of OpenEXR's required ones.
  for (const auto& [name, value] : info.extra)
    if (!name.empty() && header.find(name) == header.end()) header.insert(name, Imf::StringAttribute(value));
}

}  // namespace detail
}  // namespace hf::image
