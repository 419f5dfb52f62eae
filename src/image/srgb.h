// The 8-bit sRGB encoding of PNG frames, as a table: bit for bit the bytes of the reference
// formula (std::pow per channel), about ten times faster. Internal to hf_image; public only so
// that the tests can compare the two exhaustively.
#pragma once

#include <array>
#include <cstdint>

namespace hf::image::detail {

// The reference: IEC 61966-2-1 transfer curve of `linear` clamped to [0, 1] (NaN -> 0), rounded
// to the nearest of 0..255.
std::uint8_t srgbByteReference(float linear);

// Same result as srgbByteReference for every float, NaN and infinities included.
class SrgbEncoder {
 public:
  SrgbEncoder();
  std::uint8_t operator()(float linear) const {
    if (!(linear > 0.0f)) return 0;  // also NaN
    if (linear >= 1.0f) return 255;
    // The bucket gives a byte at most that of `linear`; thresholds step it up to the exact one.
    unsigned byte = bucketFloor_[static_cast<unsigned>(linear * static_cast<float>(kBuckets))];
    while (byte < 255 && linear >= threshold_[byte + 1]) ++byte;
    return static_cast<std::uint8_t>(byte);
  }

  // Buckets over [0, 1): near black one byte spans about 5 of them, so the loop above runs a
  // step or two at most.
  static constexpr unsigned kBuckets = 16384;

 private:
  std::array<float, 256> threshold_{};        // [k]: the smallest float encoded as k or more
  std::array<std::uint8_t, kBuckets> bucketFloor_{};
};

// One shared instance (built on first use, thread-safe).
const SrgbEncoder& srgbEncoder();

}  // namespace hf::image::detail
