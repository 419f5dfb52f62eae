#include "image/srgb.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace hf::image::detail {

std::uint8_t srgbByteReference(float linear) {
  if (!(linear > 0.0f)) linear = 0.0f;  // also NaN
  linear = std::min(linear, 1.0f);
  const float encoded = linear <= 0.0031308f ? 12.92f * linear : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
  return static_cast<std::uint8_t>(std::lround(encoded * 255.0f));
}

SrgbEncoder::SrgbEncoder() {
  // The reference is monotonic in `linear`, and non-negative floats order as their bit patterns,
  // so each threshold is a binary search over the bits of [0, 1].
  const std::uint32_t one = std::bit_cast<std::uint32_t>(1.0f);
  threshold_[0] = 0.0f;
  for (unsigned k = 1; k < 256; ++k) {
    std::uint32_t low = 0, high = one;  // reference(high) >= k always (it is 255 at 1)
    while (low < high) {
      const std::uint32_t mid = low + (high - low) / 2;
      if (srgbByteReference(std::bit_cast<float>(mid)) >= k) high = mid;
      else low = mid + 1;
    }
    threshold_[k] = std::bit_cast<float>(low);
  }
  for (unsigned i = 0; i < kBuckets; ++i) {
    // The bucket of `linear` is floor(linear * kBuckets) in float arithmetic, which can round up
    // into bucket i from just below i / kBuckets: start from the bucket before.
    const float lowEdge = static_cast<float>(i == 0 ? 0 : i - 1) / static_cast<float>(kBuckets);
    bucketFloor_[i] = srgbByteReference(lowEdge);
  }
}

const SrgbEncoder& srgbEncoder() {
  static const SrgbEncoder encoder;
  return encoder;
}

}  // namespace hf::image::detail
