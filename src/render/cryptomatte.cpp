// Cryptomatte ids and the per-tile coverage counts (cryptomatte.h).
#include "render/cryptomatte.h"

#include <algorithm>
#include <cstring>

namespace hf::render {

namespace {
std::uint32_t rotateLeft(std::uint32_t x, int r) { return (x << r) | (x >> (32 - r)); }
}  // namespace

std::uint32_t murmurHash3_32(std::string_view bytes, std::uint32_t seed) {
  constexpr std::uint32_t c1 = 0xcc9e2d51u, c2 = 0x1b873593u;
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t length = bytes.size();
  std::uint32_t h = seed;
  const std::size_t blocks = length / 4;
  for (std::size_t i = 0; i < blocks; ++i) {
    // Little-endian 4-byte blocks, whatever the machine.
    std::uint32_t k = static_cast<std::uint32_t>(data[4 * i]) | static_cast<std::uint32_t>(data[4 * i + 1]) << 8 |
                      static_cast<std::uint32_t>(data[4 * i + 2]) << 16 | static_cast<std::uint32_t>(data[4 * i + 3]) << 24;
    k *= c1;
    k = rotateLeft(k, 15);
    k *= c2;
    h ^= k;
    h = rotateLeft(h, 13);
    h = h * 5 + 0xe6546b64u;
  }
  const unsigned char* tail = data + 4 * blocks;
  std::uint32_t k = 0;
  switch (length & 3) {
    case 3: k ^= static_cast<std::uint32_t>(tail[2]) << 16; [[fallthrough]];
    case 2: k ^= static_cast<std::uint32_t>(tail[1]) << 8; [[fallthrough]];
    case 1:
      k ^= tail[0];
      k *= c1;
      k = rotateLeft(k, 15);
      k *= c2;
      h ^= k;
  }
  h ^= static_cast<std::uint32_t>(length);
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

float cryptomatteFloat(std::uint32_t hash) {
  const std::uint32_t exponent = std::clamp<std::uint32_t>((hash >> 23) & 0xffu, 1u, 254u);
  const std::uint32_t bits = (hash & 0x807fffffu) | (exponent << 23);
  float id;
  std::memcpy(&id, &bits, sizeof id);
  return id;
}

float cryptomatteId(std::string_view name) { return cryptomatteFloat(murmurHash3_32(name)); }

std::vector<std::string> cryptomatteChannels() {
  std::vector<std::string> names;
  for (const char* layer : kCryptomatteLayerNames)
    for (int group = 0; group < kCryptomatteRanks / 2; ++group)
      for (const char* channel : {"R", "G", "B", "A"}) names.push_back(std::string(layer) + "0" + std::to_string(group) + "." + channel);
  return names;
}

CryptomatteObjectIds::CryptomatteObjectIds(const CryptomatteObjectNames& names)
    : object(cryptomatteId(names.object)), asset(cryptomatteId(names.asset)) {
  for (const std::string& material : names.materials) materials.push_back(cryptomatteId(material));
}

namespace {
// Up to 32 distinct ids per pixel and layer: exact for any pixel of 32 samples or fewer; 64 KB a
// 16x16 tile per layer at 32 samples and more.
constexpr int kMaxSlots = 32;
}  // namespace

void CryptomatteTile::reset(int pixels, int samples) {
  slots_ = std::clamp(samples, 1, kMaxSlots);
  invSamples_ = 1.0f / static_cast<float>(std::max(samples, 1));
  const std::size_t needed = static_cast<std::size_t>(pixels) * kCryptomatteLayers * static_cast<std::size_t>(slots_);
  if (needed > capacity_) {
    slotData_.reset(new Slot[needed]);  // not cleared: add() writes a slot before it is read
    capacity_ = needed;
  }
  used_.assign(static_cast<std::size_t>(pixels) * kCryptomatteLayers, 0);
}

void CryptomatteTile::add(int pixel, const float (&ids)[kCryptomatteLayers]) {
  for (int layer = 0; layer < kCryptomatteLayers; ++layer) {
    const std::size_t list = static_cast<std::size_t>(pixel) * kCryptomatteLayers + static_cast<std::size_t>(layer);
    Slot* slots = &slotData_[list * static_cast<std::size_t>(slots_)];
    std::uint32_t bits;
    std::memcpy(&bits, &ids[layer], sizeof bits);
    const int used = used_[list];
    int i = 0;
    while (i < used && slots[i].idBits != bits) ++i;
    if (i < used) {
      ++slots[i].count;
    } else if (used < slots_) {
      slots[used] = {bits, 1};
      used_[list] = static_cast<std::uint8_t>(used + 1);
    }
  }
}

void CryptomatteTile::write(int pixel, float* out) const {
  for (int layer = 0; layer < kCryptomatteLayers; ++layer, out += kCryptomatteChannelsPerLayer) {
    const std::size_t list = static_cast<std::size_t>(pixel) * kCryptomatteLayers + static_cast<std::size_t>(layer);
    Slot ranked[kMaxSlots];
    const int used = used_[list];
    std::copy_n(&slotData_[list * static_cast<std::size_t>(slots_)], used, ranked);
    const int kept = std::min(used, kCryptomatteRanks);
    std::partial_sort(ranked, ranked + kept, ranked + used, [](const Slot& a, const Slot& b) {
      return a.count != b.count ? a.count > b.count : a.idBits < b.idBits;
    });
    for (int rank = 0; rank < kCryptomatteRanks; ++rank) {
      float id = 0, coverage = 0;
      if (rank < kept) {
        std::memcpy(&id, &ranked[rank].idBits, sizeof id);
        coverage = static_cast<float>(ranked[rank].count) * invSamples_;
      }
      out[2 * rank] = id;
      out[2 * rank + 1] = coverage;
    }
  }
}

}  // namespace hf::render
