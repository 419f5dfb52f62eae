// Internal to src/render (include render/renderer.h from outside the stage): the pinhole camera
// as the integrator uses it, and the primary rays of a packet. The public Camera record,
// cameraProblem and the OpenEXR camera matrices are in render/renderer.h (defined in camera.cpp).
#pragma once

#include "render/packet.h"
#include "render/renderer.h"
#include "render/sampling.h"

#include <cstdint>

namespace hf::render {

// The camera as a ray generator: direction = forward + (2u-1) right + (1-2v) up, where right and up
// are scaled to the half-width and half-height of the image plane at distance 1.
struct RayGenerator {
  Vec3f eye, forward, right, up;
  // Throws RenderError with cameraProblem's message when `camera` cannot render.
  RayGenerator(const Camera& camera, int width, int height);
  // (u, v): the position on the image, 0 to 1 from the top-left corner (pixels over image size).
  Vec3f direction(float u, float v) const { return forward + right * (2.0f * u - 1.0f) + up * (1.0f - 2.0f * v); }
};

// What primary-ray generation reads. generatePrimaryRays takes it by value: stores into the packet
// could alias anything read through a reference, which would keep GCC from vectorising its loop.
struct PrimarySampling {
  RayGenerator camera;
  float invWidth, invHeight;  // 1 / the image size in pixels
  float invColumns, invRows;  // 1 / the pixel's strata grid: multiplications instead of two divisions per ray
                              // (x / 1 and x * 1 are the same at 1 spp)
  std::uint32_t frameSeed;
  bool needsPixelKey;         // area lights or occlusion rays stratify per pixel: lanes need the pixel's key
};

// The camera rays of one packet: the block of kBlockWidth x N / kBlockWidth pixels whose top-left
// pixel is (bx, by), in the tile [x0, x1) x [y0, y1); one ray per pixel, jittered within stratum
// (stratumX, stratumY) of the pixel's strata grid by the (pixel, sample, frame) hash. Lanes outside
// the tile are invalid.
template <int N>
[[gnu::always_inline]] inline void generatePrimaryRays(const PrimarySampling sampling, int x0, int y0, int x1, int y1, int bx, int by,
                                                       int sample, int stratumX, int stratumY, int* valid, RTCRayHitNt<N>& rays,
                                                       PacketLanes<N>& lanes) {
  const RayGenerator& camera = sampling.camera;
  for (int lane = 0; lane < N; ++lane) {
    int px = bx + lane % kBlockWidth, py = by + lane / kBlockWidth;
    bool inside = px < x1 && py < y1;
    valid[lane] = inside ? -1 : 0;
    lanes.local[lane] = (py - y0) * kTileSize + (px - x0);
    std::uint32_t h = inlineSampleHash(static_cast<std::uint32_t>(px), static_cast<std::uint32_t>(py), static_cast<std::uint32_t>(sample),
                                       sampling.frameSeed);
    lanes.hash[lane] = h;
    float jx = (static_cast<float>(stratumX) + toUnitFloat(h)) * sampling.invColumns;
    float jy = (static_cast<float>(stratumY) + toUnitFloat(mix32(h))) * sampling.invRows;
    Vec3f d = camera.direction((static_cast<float>(px) + jx) * sampling.invWidth, (static_cast<float>(py) + jy) * sampling.invHeight);
    rays.ray.org_x[lane] = camera.eye.x;
    rays.ray.org_y[lane] = camera.eye.y;
    rays.ray.org_z[lane] = camera.eye.z;
    rays.ray.dir_x[lane] = d.x;
    rays.ray.dir_y[lane] = d.y;
    rays.ray.dir_z[lane] = d.z;
    rays.ray.tnear[lane] = 0.0f;
    rays.ray.tfar[lane] = kInfinity;
    rays.ray.time[lane] = 0.0f;
    rays.ray.mask[lane] = 0xFFFFFFFFu;
    rays.ray.id[lane] = static_cast<unsigned>(lane);
    rays.ray.flags[lane] = 0;
    rays.hit.geomID[lane] = RTC_INVALID_GEOMETRY_ID;
    rays.hit.instID[0][lane] = RTC_INVALID_GEOMETRY_ID;
  }
  for (int lane = 0; lane < N; ++lane) {
    const int px = bx + lane % kBlockWidth, py = by + lane / kBlockWidth;
    lanes.pixelKey[lane] = sampling.needsPixelKey
                               ? inlineSampleHash(static_cast<std::uint32_t>(px), static_cast<std::uint32_t>(py), 0xffffffffU, sampling.frameSeed)
                               : 0u;
  }
}

}  // namespace hf::render
