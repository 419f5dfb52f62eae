// Internal to src/render (include render/renderer.h from outside the stage): Embree ray packets of
// N = 4, 8 or 16 lanes as the integrator uses them: the packet calls by width, the per-lane data
// kept beside a packet, and the set-up of one shadow or occlusion ray.
#pragma once

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace hf::render {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

// The integrator renders tiles of kTileSize x kTileSize pixels (one TBB task each); a packet of N
// lanes is a block of kBlockWidth x N / kBlockWidth pixels within a tile.
constexpr int kTileSize = 16;
constexpr int kBlockWidth = 4;

// Embree's packet calls by width; RTCRayHitNt<N> has the layout of RTCRayHit4/8/16.
inline void intersect(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayHitNt<4>* rays) {
  rtcIntersect4(valid, scene, context, reinterpret_cast<RTCRayHit4*>(rays));
}
inline void intersect(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayHitNt<8>* rays) {
  rtcIntersect8(valid, scene, context, reinterpret_cast<RTCRayHit8*>(rays));
}
inline void intersect(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayHitNt<16>* rays) {
  rtcIntersect16(valid, scene, context, reinterpret_cast<RTCRayHit16*>(rays));
}
inline void occluded(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayNt<4>* rays) {
  rtcOccluded4(valid, scene, context, reinterpret_cast<RTCRay4*>(rays));
}
inline void occluded(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayNt<8>* rays) {
  rtcOccluded8(valid, scene, context, reinterpret_cast<RTCRay8*>(rays));
}
inline void occluded(const int* valid, RTCScene scene, RTCIntersectContext* context, RTCRayNt<16>* rays) {
  rtcOccluded16(valid, scene, context, reinterpret_cast<RTCRay16*>(rays));
}

// Per-lane data of a packet that is not part of Embree's ray layout.
template <int N>
struct PacketLanes {
  int local[N];                // pixel index within the tile
  std::uint32_t hash[N];       // this sample's random stream
  std::uint32_t pixelKey[N];   // the pixel's (same for all its samples): rotates its strata
  float time[N];               // the ray's time within the shutter, [0, 1) (0 without motion blur): its
                               // shadow and occlusion rays are traced at the same time
};

// One lane of a shadow or occlusion packet: from surface point p, pushed off along its normal n
// (scaled to the point's magnitude, so that float precision is no issue far from the origin),
// along unit direction d over [tnear, tfar]. An inactive lane gets harmless values (Embree's
// packet kernels read them too) and comes back with tfar = -inf, like an occluded one.
template <int N>
inline void setOcclusionRay(RTCRayNt<N>& ray, int* valid, int lane, bool active, float px, float py, float pz, float nx, float ny, float nz,
                            float dx, float dy, float dz, float tnear, float tfar) {
  const float scale = 1e-4f * (1.0f + std::max(std::max(std::fabs(px), std::fabs(py)), std::fabs(pz)));
  ray.org_x[lane] = active ? px + nx * scale : 0.0f;
  ray.org_y[lane] = active ? py + ny * scale : 0.0f;
  ray.org_z[lane] = active ? pz + nz * scale : 0.0f;
  ray.dir_x[lane] = active ? dx : 0.0f;
  ray.dir_y[lane] = active ? dy : 0.0f;
  ray.dir_z[lane] = active ? dz : 1.0f;
  ray.tnear[lane] = active ? tnear : 0.0f;
  ray.tfar[lane] = active ? tfar : -kInfinity;
  ray.time[lane] = 0.0f;
  ray.mask[lane] = active ? 0xFFFFFFFFu : 0u;
  ray.id[lane] = static_cast<unsigned>(lane);
  ray.flags[lane] = 0;
  valid[lane] = active ? -1 : 0;
}

}  // namespace hf::render
