// Dual-quaternion skinning (DQS; Kavan, Collins, Zara and O'Sullivan, "Skinning with dual
// quaternions", I3D 2007; Blender's "Preserve Volume"): the modern baseline JLD is measured
// against (DEFORM DQS). Each vertex follows the normalised weighted sum of its joints' rest-to-posed
// motions written as unit dual quaternions: a blend of rigid motions that is itself rigid, so a
// twisted or bent joint keeps its cross-section where linear blend skinning (lbs.h) shrinks it (the
// "candy wrapper"). The weights are LBS's (an LbsBinding: bindLbsByDistance for the procedural
// hand, bindLbsFromRig for a skinned file).
#pragma once

#include "core/math.h"
#include "core/parallel_for.h"
#include "jld/lbs.h"
#include "skeleton/skeleton.h"

#include <span>

namespace hf::jld {

// A unit dual quaternion q + eps d: the rotation q = (w, x, y, z) then the translation t, with
// d = 0.5 (0, t) q. Column-vector rotation convention: q turns p into q p q*.
struct alignas(32) DualQuaternion {  // one per joint, each in its own half cache line
  float w = 1, x = 0, y = 0, z = 0;      // real part: the rotation
  float dw = 0, dx = 0, dy = 0, dz = 0;  // dual part: the translation, 0.5 (0, t) q
};

// The dual quaternion of a rigid row-vector transform (p -> p * m: rows 0..2 the rotation, row 3 the
// translation), its rotation taken from the 3x3 part in double (Shepperd's method) and normalised,
// with w >= 0. `m` must be a rotation plus a translation (isRigidFrame); anything else gives the
// rotation nearest in that method's sense, not the matrix's motion.
DualQuaternion dualQuaternionOf(const Mat44f& m);

// True when the 3x3 part of m is a rotation within `tolerance`: unit, mutually orthogonal rows and a
// positive determinant (no scale, shear or mirror), and its last column is (0, 0, 0, 1).
bool isRigidFrame(const Mat44f& m, float tolerance = 1e-3f);

// The per-frame job, over caller-owned arrays (no allocation), its loop over the vertices run with
// the caller's ParallelFor; every vertex is computed alone, so the result is bitwise the same for any
// thread count.
//
// Per joint, the motion world * inverse(rest) as a dual quaternion (jointMotions). Per vertex, its
// influences' dual quaternions, each first put in the hemisphere of the vertex's first influence
// with a non-zero weight (q and -q are the same rotation; blending them unaligned would cancel
// them: antipodality), summed with the weights, divided by the length of the real part, applied to
// the rest position; the rest normal is turned by the blended rotation. A vertex without weights (or
// whose blend has no length) keeps its rest position and normal.
//
// Frames: the skeleton's world and rest frames are rotations plus translations on both sides (a
// LEFT frame is the mirror image of a RIGHT one with its flexion axis x mirrored as an axial
// vector, so its determinant stays +1: skeleton.h), and so are their motions. A frame with a scale
// or a mirror has no dual quaternion: Validate() refuses it rather than deform with a wrong motion.
struct DqsDeformJob {
  const skeleton::Skeleton* skeleton = nullptr;
  const LbsBinding* binding = nullptr;
  std::span<const Mat44f> worldFrames;     // from skeleton::LocalToWorldJob, one per joint
  std::span<const Vec3f> restPositions;
  std::span<const Vec3f> restNormals;      // may be empty
  std::span<Vec3f> positions;              // out, restPositions.size()
  std::span<Vec3f> normals;                // out, restNormals.size() (unit rest normals stay unit)
  std::span<DualQuaternion> jointMotions;  // scratch, one per joint
  ParallelFor parallelFor = nullptr;       // null: on the calling thread
  // True when the spans have the sizes above, every influence names a skeleton joint, and every
  // world and rest frame is rigid (isRigidFrame).
  bool Validate() const;
  // Validates, then deforms. Returns false, writing nothing, when Validate() fails.
  bool Run() const;
};

}  // namespace hf::jld
