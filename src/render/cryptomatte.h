// Cryptomatte (Psyop's specification 1.2) on the render side: the ids of names, the names of what a
// scene's objects are in each layer, and the per-pixel coverage of each id summed over a pixel's
// samples (CryptomatteTile, internal to the integrator). The EXR side (the manifest and the
// cryptomatte/<key>/... attributes) is image/cryptomatte_exr.h.
//
// Part of the stage's interface (with renderer.h): the shot names its objects here, the image
// stage hashes the same names for the manifest.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hf::render {

// MurmurHash3_x86_32 of `bytes` (a name's UTF-8), the hash the specification names ("MurmurHash3_32").
std::uint32_t murmurHash3_32(std::string_view bytes, std::uint32_t seed = 0);

// The specification's "uint32_to_float32": the hash's bits as a float, its exponent clamped to
// [1, 254] so that the id is never 0, a denormal, an infinity or a NaN (0 stays the background).
float cryptomatteFloat(std::uint32_t hash);

// Both: the id a name has in the pixels.
float cryptomatteId(std::string_view name);

// The layers, in channel order. Object: what the script calls the object (an OBJECT's name,
// RIGHT.SKIN, LEFT.NAILS, SKELETON). Material: the surface's material (a glTF material's name,
// else the OBJECT's name; SKIN and NAILS for the hands, shared by both). Asset: what the object is
// part of (a hand's skin and nails are one asset, RIGHT.HAND; every OBJECT is its own).
enum class CryptomatteLayer { Object = 0, Material = 1, Asset = 2 };
inline constexpr int kCryptomatteLayers = 3;
inline constexpr std::array<const char*, kCryptomatteLayers> kCryptomatteLayerNames = {"CryptoObject", "CryptoMaterial", "CryptoAsset"};

// Ids kept per pixel and layer, best covered first: the specification's suggested 6 "levels", stored
// as three RGBA channel groups <layer>00, 01, 02 (R = id of rank 2k, G its coverage, B = id of rank
// 2k + 1, A its coverage). A pixel holding more ids loses the least covered ones.
inline constexpr int kCryptomatteRanks = 6;
inline constexpr int kCryptomatteChannelsPerLayer = 2 * kCryptomatteRanks;

// The frame channels of every layer, in order: CryptoObject00.R, .G, .B, .A, CryptoObject01.R, ...
// CryptoAsset02.A (36 names).
std::vector<std::string> cryptomatteChannels();

// What one scene object (one InstanceRecord::objectId) is called in each layer.
struct CryptomatteObjectNames {
  std::string object;
  std::string asset;
  // Per Embree geometry of the object, in order (its prototype's meshes; one for a deformable
  // mesh). An empty list takes the object's name as its material (and so does a geometry past the
  // list's end, which the manifest then does not name: give one per geometry or none).
  std::vector<std::string> materials;
};

// The ids of one scene object, hashed once (Scene::setCryptomatteNames).
struct CryptomatteObjectIds {
  float object = 0;
  float asset = 0;
  std::vector<float> materials;  // per geometry, as CryptomatteObjectNames::materials
  explicit CryptomatteObjectIds(const CryptomatteObjectNames& names);
  CryptomatteObjectIds() = default;
  float material(unsigned geometry) const { return geometry < materials.size() ? materials[geometry] : object; }
};

// Internal to src/render: the coverage of the ids one tile's pixels met, counted in samples (integers,
// so the result does not depend on the order the samples came in), for every layer.
class CryptomatteTile {
 public:
  // Makes it ready for a tile of `pixels` pixels rendered with `samples` samples per pixel, every
  // count 0. Allocates only when it grows, so that one per thread serves all its tiles.
  void reset(int pixels, int samples);
  // One sample of pixel `pixel` hit ids[layer] (ids as cryptomatteFloat gives them, never 0).
  void add(int pixel, const float (&ids)[kCryptomatteLayers]);
  // Writes pixel `pixel`'s 36 channel values to `out` (layer by layer, cryptomatteChannels' order):
  // its ids by coverage (count / samples), most first, equal counts by the id's bits, lowest first;
  // unused ranks 0, 0.
  void write(int pixel, float* out) const;

  // Distinct ids counted per pixel and layer: all of them up to this many (so exact to the
  // kCryptomatteRanks written when a pixel meets no more ids than that); after it, an id not yet
  // met is dropped.
  int slotsPerPixel() const { return slots_; }

 private:
  struct Slot {
    std::uint32_t idBits;
    std::uint32_t count;
  };
  int slots_ = 0;
  float invSamples_ = 1;
  std::unique_ptr<Slot[]> slotData_;     // pixels x layers x slots_; a slot past used_ is not read
  std::size_t capacity_ = 0;             // slots allocated
  std::vector<std::uint8_t> used_;       // pixels x layers
};

}  // namespace hf::render
