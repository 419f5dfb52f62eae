// Finger volume restoring (ours, not the paper's; the idea of Rohmer, Hahmann, Cani, "Exact volume
// preserving skinning with shape control", SCA 2009): after JLD and the contacts, each finger's
// enclosed volume is measured on the posed mesh and the volume it lost against rest is given back
// by pushing its free skin out along the surface's normals. Run after the finger and palm contacts,
// before the normals are computed from the positions.
//
// Why: JLD's operators keep a finger's volume on the smooth surface they map, but a mesh is its
// vertices' chords. Where a joint bends far (90 to 110 degrees) the back of the knuckle is an arc
// of a few millimetres, and a coarse mesh's triangles cut across it: at 110 degrees on every joint,
// the pinky lost 1.1 % at DETAIL 3 and 5.4 % at DETAIL 6 under JLD alone (+0.7 % at DETAIL 1.5),
// and the finger contact, which flattens the pads pressed together, another 0.4 to 1.8 %
// (docs/jld.md, "Finger volumes"). Measured on the mesh itself, the restoring holds at any DETAIL.
//
// Per finger (the thumb's metacarpal counts, as in jld::fingerTriangles; the cones' apex is its
// KNUCKLES1, as check --mesh measures it):
//   - V, the signed volume of the cones from the posed KNUCKLES1 over the finger's triangles (those
//     whose three vertices are bound to one of the finger's three segments), against V0 at bind time;
//   - the share to give back, restoreShare(1 - V / V0): none for a loss under kVolumeDeadBand, then a
//     smooth start, then all of the loss beyond twice the dead band (so a finger is left within 2 x
//     kVolumeDeadBand of its rest volume, and a gain, the rounding's round knuckles, is kept);
//   - each free vertex moves by h w_v along its area-weighted normal n_v (from the posed triangles
//     around it), with h = share V0 / sum_v w_v |A_v| / 3 (A_v the summed area vectors around v,
//     3 dV / dx_v: the volume's first-order change; the push is a fraction of a millimetre).
// The weight w_v = sum over the finger's joints j of FR_j profile_vj (FR the JLD pose's flexion
// ratio), with the bind-time profile the product of
//   - along the finger (u = segment index + R, 0 at KNUCKLES1, 3 at the tip): cos^2(pi (u - j) / 2)
//     within one segment of joint j, so each bent joint's loss is given back around it;
//   - 0 at the finger's base (smoothstep(u / 0.5): the palm and the web beside it are not moved and
//     stay continuous with it) and from a quarter of the way along the distal segment on (the nail
//     sits from 30 % of it and must not sink into the skin; the fingertip is where digits touch);
//   - the back only: smoothstep((cos phi - 0.6) / 0.4), phi the bind-time angle of the vertex from
//     the back's direction about its segment: 0 on the palm side (the crease and the pads, which
//     the contacts press against the palm and each other) and on the sides from 53 degrees off the
//     midline on (where neighbouring fingers press together), 1 on the back's midline.
// So the rest pose is left exactly as it is (every FR is 0: nothing moves), a finger whose joints
// are straight moves nothing, and the contact areas are not pushed back into each other.
#pragma once

#include "core/math.h"
#include "core/parallel_for.h"
#include "jld/jld.h"
#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <cstdint>
#include <span>
#include <vector>

namespace hf::jld {

// A loss (1 - V / V0) under this is left as it is; the restoring leaves at most twice it.
inline constexpr float kVolumeDeadBand = 0.005f;

// The share of V0 to give back for a relative loss `loss` (1 - V / V0): 0 up to kVolumeDeadBand,
// (loss - b)^2 / (4 b) up to 3 b, loss - 2 b beyond (continuous with its slope); 0 for a gain or NaN.
inline float restoreShare(float loss) {
  constexpr float b = kVolumeDeadBand;
  if (!(loss > b)) return 0.0f;
  if (loss < 3.0f * b) return (loss - b) * (loss - b) / (4.0f * b);
  return loss - 2.0f * b;
}

// Bind-time data of one side's fingers.
struct VolumeRestoreBinding {
  struct Finger {
    int apex = -1;                // skeleton joint KNUCKLES1: the cones' apex
    int joints[3] = {-1, -1, -1};  // KNUCKLES1, 2, 3: their flexion ratios weigh the push
    double restVolume = 0;        // V0, cubic metres (> 0 for a bound finger)
    std::vector<std::uint32_t> triangles;  // the finger's triangles, 3 vertex indices each
    std::vector<std::uint32_t> vertices;   // the vertices that may move (a profile over 0), ascending
    std::vector<float> profile;            // 3 per vertex: profile_vj for joints[0..2]
    // Per vertex its incident triangles (of the whole skin), 3 corners each, in the mesh's order:
    // ring[3 * ringStart[i] .. 3 * ringStart[i + 1]).
    std::vector<std::uint32_t> ringStart;
    std::vector<std::uint32_t> ring;
    std::size_t scratchOffset = 0;  // its vertices' first float in the job's scratch
  };
  std::vector<Finger> fingers;  // THUMB .. PINKY, those the skin has
  std::size_t vertexCount = 0;  // of the skin it was bound on
  // Floats of scratch the job needs: 3 per movable vertex, 1 per finger.
  std::size_t scratchSize() const;
};

// From the JLD binding of the same skin (its vertices' own segments, ratios and bind-time
// coordinates), its triangles and the initial frames JLD was bound in. Empty (no finger) for a skin
// with no finger segment.
VolumeRestoreBinding bindVolumeRestore(const skeleton::Skeleton& skeleton, script::Side side, const JldBinding& jld,
                                       std::span<const Mat44f> initialFrames, std::span<const Vec3f> restPositions,
                                       std::span<const std::uint32_t> indices);

// The per-frame job over caller-owned arrays: each finger's lost volume given back in `positions`
// (in place). Two passes (every finger's directions and push from the positions as they came, then
// the moves), each finger's sums in a fixed order: the same bits for any ParallelFor. Run returns
// false when the arrays do not fit the binding or the pose.
struct VolumeRestoreJob {
  const VolumeRestoreBinding* binding = nullptr;
  const JldPose* pose = nullptr;      // this frame's JLD pose: the joints' positions and flexion ratios
  std::span<Vec3f> positions;         // in: the deformed skin (after the contacts); out: restored
  std::span<float> scratch;           // binding->scratchSize() floats
  ParallelFor parallelFor = nullptr;  // over fingers; null: this thread
  // Out, optional: per finger (binding order) the relative volume change before the restoring
  // (V / V0 - 1) and the push h in metres (0: nothing moved).
  std::span<float> changeBefore, push;
  bool Run() const;
};

}  // namespace hf::jld
