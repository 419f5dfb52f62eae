// Internal to src/render (include render/renderer.h from outside the stage): the pinhole camera
// as the integrator uses it, the primary rays of a packet, and what a thin lens and motion blur do
// to them. The public Camera record,
// cameraProblem and the OpenEXR camera matrices are in render/renderer.h (defined in camera.cpp).
#pragma once

#include "render/packet.h"
#include "render/renderer.h"
#include "render/sampling.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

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

// What a thin lens and a moving camera or scene add to the pinhole's rays (applyLensAndShutter).
// Held by the frame; PrimarySampling points at it only when a frame has a lens or motion.
struct LensAndShutter {
  std::vector<RayGenerator> steps;  // the camera at ray times k / (size - 1); one when it is still
  float lensRadius = 0;             // metres; 0: a pinhole
  float focusDistance = 1;          // metres along the view axis to the sharp plane
  bool timed = false;               // rays get a time in [0, 1) (the camera or the scene moves)
  int samples = 1;                  // per pixel: the time strata
  std::uint32_t frameSeed = 0;
};

// The time in [0, 1) of sample `sample` of the pixel whose per-pixel hash is `pixelHash`: one stratum
// of 1 / samples per sample, the strata shifted per pixel so that neighbours differ.
inline float shutterTime(std::uint32_t pixelHash, std::uint32_t sampleHash, int sample, int samples) {
  const float shift = toUnitFloat(pixelHash);
  float t = (static_cast<float>(sample) + streamFloat(sampleHash, 0x7173u)) / static_cast<float>(samples) + shift;
  t -= std::floor(t);
  return t < 1.0f ? t : 0.0f;
}

// A point of the unit disk from one of the unit square, area-preserving (Shirley and Chiu's
// concentric map: strata of the square stay compact on the disk).
inline void concentricDisk(float a, float b, float* x, float* y) {
  const float sx = 2.0f * a - 1.0f, sy = 2.0f * b - 1.0f;
  if (sx == 0.0f && sy == 0.0f) {
    *x = 0.0f, *y = 0.0f;
    return;
  }
  float r, phi;
  if (std::fabs(sx) > std::fabs(sy)) {
    r = sx, phi = (kPi / 4.0f) * (sy / sx);
  } else {
    r = sy, phi = (kPi / 2.0f) - (kPi / 4.0f) * (sx / sy);
  }
  *x = r * std::cos(phi), *y = r * std::sin(phi);
}

// Turns a packet of pinhole rays of camera steps[0] (generatePrimaryRays, tile origin x0, y0) into
// the rays of a moving camera and a thin lens: each lane gets its shutter time (when timed), the
// camera interpolated between the two steps around that time (the same point of the image: the
// direction keeps its image-plane coordinates), then, with a lens, an origin on the aperture disk
// (stratified over the pixel's samples) and the direction through the lane's point on the plane of
// focus. Every number comes from the lane's (pixel, sample, frame) hash.
template <int N>
inline void applyLensAndShutter(const LensAndShutter& lens, int x0, int y0, int sample, const StrataGrid& strata, const int* valid,
                                RTCRayHitNt<N>& rays, PacketLanes<N>& lanes) {
  const RayGenerator& first = lens.steps.front();
  const float invRight2 = 1.0f / (first.right ^ first.right), invUp2 = 1.0f / (first.up ^ first.up);
  for (int lane = 0; lane < N; ++lane) {
    lanes.time[lane] = 0.0f;
    if (!valid[lane]) continue;
    const int px = x0 + lanes.local[lane] % kTileSize, py = y0 + lanes.local[lane] / kTileSize;
    const std::uint32_t pixelHash = inlineSampleHash(static_cast<std::uint32_t>(px), static_cast<std::uint32_t>(py), 0xfffffffdU, lens.frameSeed);
    Vec3f d(rays.ray.dir_x[lane], rays.ray.dir_y[lane], rays.ray.dir_z[lane]);
    Vec3f eye = first.eye, right = first.right.normalized(), up = first.up.normalized(), forward = first.forward;
    if (lens.timed) {
      const float time = shutterTime(pixelHash, lanes.hash[lane], sample, lens.samples);
      lanes.time[lane] = time;
      rays.ray.time[lane] = time;
      if (lens.steps.size() > 1) {
        // The image-plane coordinates of the pinhole ray, kept at the interpolated camera.
        const float a = ((d - first.forward) ^ first.right) * invRight2, b = ((d - first.forward) ^ first.up) * invUp2;
        const float segments = static_cast<float>(lens.steps.size() - 1);
        const std::size_t k = std::min(static_cast<std::size_t>(time * segments), lens.steps.size() - 2);
        const float w = time * segments - static_cast<float>(k);
        const RayGenerator &c0 = lens.steps[k], &c1 = lens.steps[k + 1];
        eye = c0.eye * (1.0f - w) + c1.eye * w;
        const Vec3f f = c0.forward * (1.0f - w) + c1.forward * w;
        const Vec3f r = c0.right * (1.0f - w) + c1.right * w, u = c0.up * (1.0f - w) + c1.up * w;
        d = f + r * a + u * b;
        forward = f.normalized(), right = r.normalized(), up = u.normalized();
      }
    }
    if (lens.lensRadius > 0.0f) {
      float a, b, x, y;
      stratified(pixelHash, lanes.hash[lane], sample, strata.columns, strata.rows, 0x1e75u, &a, &b);
      concentricDisk(a, b, &x, &y);
      // The point this ray sees sharp: on the plane of focus, focusDistance along the view axis.
      const Vec3f focus = eye + d * (lens.focusDistance / (d ^ forward));
      eye += (right * x + up * y) * lens.lensRadius;
      d = focus - eye;
    }
    rays.ray.org_x[lane] = eye.x, rays.ray.org_y[lane] = eye.y, rays.ray.org_z[lane] = eye.z;
    rays.ray.dir_x[lane] = d.x, rays.ray.dir_y[lane] = d.y, rays.ray.dir_z[lane] = d.z;
  }
}

// What primary-ray generation reads. generatePrimaryRays takes it by value: stores into the packet
// could alias anything read through a reference, which would keep GCC from vectorising its loop.
struct PrimarySampling {
  RayGenerator camera;
  float invWidth, invHeight;  // 1 / the image size in pixels
  float invColumns, invRows;  // 1 / the pixel's strata grid: multiplications instead of two divisions per ray
                              // (x / 1 and x * 1 are the same at 1 spp)
  std::uint32_t frameSeed;
  bool needsPixelKey;         // area lights or occlusion rays stratify per pixel: lanes need the pixel's key
  const LensAndShutter* lens; // null for a still pinhole camera in a still scene (then rays are at time 0)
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
    lanes.time[lane] = 0.0f;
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
