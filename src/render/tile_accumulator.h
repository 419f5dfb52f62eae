// Internal to src/render (include render/renderer.h from outside the stage): the per-pixel sums of
// one tile while its samples are shaded, the passes that add a packet to them (colour, alpha and
// the AOVs), and the write of a finished tile into the frame.
#pragma once

#include "render/cryptomatte.h"
#include "render/frame.h"
#include "render/packet.h"
#include "render/renderer.h"
#include "render/surface.h"

#include <algorithm>
#include <cstddef>
#include <cstring>

namespace hf::render {

// Per-pixel accumulation for one tile, indexed by PacketLanes::local.
struct TileAccumulator {
  float rgba[kTileSize * kTileSize][4];
  float depth[kTileSize * kTileSize];      // nearest sample; the N, P and id AOVs are that sample's
  float normal[kTileSize * kTileSize][3];
  float position[kTileSize * kTileSize][3];
  float albedo[kTileSize * kTileSize][3];
  float id[kTileSize * kTileSize];

  // Clears what a frame with these AOVs reads: the whole accumulator is 15 KB per tile.
  void clear(unsigned aovs) {
    for (int i = 0; i < kTileSize * kTileSize; ++i) {
      rgba[i][0] = rgba[i][1] = rgba[i][2] = rgba[i][3] = 0;
      depth[i] = kInfinity;  // also decides which sample the N, P and id AOVs keep
    }
    if (aovs & kAovNormal) std::memset(normal, 0, sizeof normal);
    if (aovs & kAovPosition) std::memset(position, 0, sizeof position);
    if (aovs & kAovAlbedo) std::memset(albedo, 0, sizeof albedo);
    if (aovs & kAovId) std::memset(id, 0, sizeof id);
  }
};

// A packet that hit nothing: adds `background` to the colour of its valid lanes (alpha stays). The
// integrator passes black for a transparent film, so missed samples add exactly nothing.
template <int N>
[[gnu::always_inline]] inline void accumulateBackground(const int* valid, const PacketLanes<N>& lanes, const Color3f& background,
                                                        TileAccumulator& acc) {
  for (int lane = 0; lane < N; ++lane) {
    if (!valid[lane]) continue;
    float* a = acc.rgba[lanes.local[lane]];
    a[0] += background.x;
    a[1] += background.y;
    a[2] += background.z;
  }
}

// The AOV pass: reads hitMask, depth, hit point, shading normal, base colour and object id of `s`;
// keeps in `acc` the depth and, for the `aovs` asked for, the nearest sample's normal, position and
// id, and sums the albedo like the colour.
template <int N>
[[gnu::always_inline]] inline void recordAovs(const SurfaceLanes<N>& s, const PacketLanes<N>& lanes, unsigned aovs, TileAccumulator& acc) {
  if (!(aovs & (kAovNormal | kAovPosition | kAovId | kAovAlbedo))) {  // depth alone: the common preview case
    for (int lane = 0; lane < N; ++lane) {
      const int i = lanes.local[lane];
      const float d = s.hitMask[lane] > 0 ? s.depth[lane] : kInfinity;
      acc.depth[i] = std::min(acc.depth[i], d);
    }
    return;
  }
  for (int lane = 0; lane < N; ++lane) {
    if (!(s.hitMask[lane] > 0)) continue;
    const int i = lanes.local[lane];
    if (aovs & kAovAlbedo)
      for (int c = 0; c < 3; ++c) acc.albedo[i][c] += s.base[c][lane];
    if (!(s.depth[lane] < acc.depth[i])) continue;  // the first of equal depths stays: sample order is fixed
    acc.depth[i] = s.depth[lane];
    acc.normal[i][0] = s.nsx[lane], acc.normal[i][1] = s.nsy[lane], acc.normal[i][2] = s.nsz[lane];
    acc.position[i][0] = s.px[lane], acc.position[i][1] = s.py[lane], acc.position[i][2] = s.pz[lane];
    acc.id[i] = s.objectId[lane];
  }
}

// The accumulation pass: adds each valid lane's shaded colour (the background where it missed)
// and its coverage (hitMask) to `acc`.
template <int N>
[[gnu::always_inline]] inline void accumulateColor(const int* valid, const SurfaceLanes<N>& s, const float (*color)[N],
                                                   const PacketLanes<N>& lanes, const Color3f& background, TileAccumulator& acc) {
  for (int lane = 0; lane < N; ++lane) {
    if (!valid[lane]) continue;
    bool hit = s.hitMask[lane] > 0;
    float* a = acc.rgba[lanes.local[lane]];
    a[0] += hit ? color[0][lane] : background.x;
    a[1] += hit ? color[1][lane] : background.y;
    a[2] += hit ? color[2][lane] : background.z;
    a[3] += s.hitMask[lane];
  }
}

// Writes the tile [x0, x1) x [y0, y1) into `frame` (whose channels are frameChannels(aovs)): the
// colour and albedo averaged over `samples`, the nearest sample's depth (kBackgroundDepth where none
// hit), normal, position and id. `opaque` (an opaque plate, the background summed into the colour)
// writes A = 1.
inline void writeTile(const TileAccumulator& acc, int x0, int y0, int x1, int y1, int samples, unsigned aovs, bool opaque, Frame& frame) {
  const float invSamples = 1.0f / static_cast<float>(samples);
  const std::size_t channels = frame.channelCount();
  for (int y = y0; y < y1; ++y) {
    float* out = &frame.at(x0, y, 0);
    for (int x = x0; x < x1; ++x, out += channels) {
      int i = (y - y0) * kTileSize + (x - x0);
      float* o = out;
      for (int c = 0; c < 3; ++c) *o++ = acc.rgba[i][c] * invSamples;
      *o++ = opaque ? 1.0f : acc.rgba[i][3] * invSamples;
      if (aovs & kAovDepth) *o++ = acc.depth[i] == kInfinity ? kBackgroundDepth : acc.depth[i];
      if (aovs & kAovNormal)
        for (int c = 0; c < 3; ++c) *o++ = acc.normal[i][c];
      if (aovs & kAovPosition)
        for (int c = 0; c < 3; ++c) *o++ = acc.position[i][c];
      if (aovs & kAovAlbedo)
        for (int c = 0; c < 3; ++c) *o++ = acc.albedo[i][c] * invSamples;
      if (aovs & kAovId) *o++ = acc.id[i];
    }
  }
}

// The Cryptomatte pass: reads hitMask of `s` and what each hit lane's ray hit; adds one sample of
// its object's object, material and asset ids to `crypto`. Missed lanes add nothing (the
// background has no id), so a pixel's coverages sum to its alpha.
template <int N>
inline void recordCryptomatte(const Scene& scene, const RTCRayHitNt<N>& rays, const SurfaceLanes<N>& s, const PacketLanes<N>& lanes,
                              CryptomatteTile& crypto) {
  for (int lane = 0; lane < N; ++lane) {
    if (!(s.hitMask[lane] > 0)) continue;
    const unsigned instance = rays.hit.instID[0][lane], geometry = rays.hit.geomID[lane];
    const CryptomatteObjectIds& ids = scene.cryptomatteIds(scene.hitTarget(instance, geometry).instance->objectId);
    // A deformable mesh is one geometry; an instance's hit names its prototype's geometry.
    const float layers[kCryptomatteLayers] = {ids.object, ids.material(instance != RTC_INVALID_GEOMETRY_ID ? geometry : 0), ids.asset};
    crypto.add(lanes.local[lane], layers);
  }
}

// Writes the tile [x0, x1) x [y0, y1) of `crypto` into `frame`'s Cryptomatte channels (36 in a
// row from CryptoObject00.R, frameChannels).
inline void writeCryptomatteTile(const CryptomatteTile& crypto, int x0, int y0, int x1, int y1, Frame& frame) {
  const int firstChannel = frame.channelIndex("CryptoObject00.R");
  if (firstChannel < 0) return;
  const auto first = static_cast<std::size_t>(firstChannel);
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) crypto.write((y - y0) * kTileSize + (x - x0), &frame.at(x, y, first));
}

}  // namespace hf::render
