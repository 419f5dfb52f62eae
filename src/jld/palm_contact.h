// Palm contact (ours, not the paper's): where the pose curls a digit into the palm (a fist's
// fingertips pressed into the thenar, the thumb web and the palm side of the knuckles; the fingers
// at 110 degrees), the palm's skin gives way around the digit instead of the two passing into each
// other, as the palm's soft tissue takes a fingertip's print. Run after JLD moved the vertices and
// after the finger contact, before the normals are computed from them.
//
// The digit's side is read from its deformed skin: each pressing phalanx's posed vertices, each with
// its normal (from its posed triangles) and a kernel radius, define a smooth signed distance, the
// implicit moving least squares surface (Kolluri, "Provably good moving least squares", SODA 2005):
//     d(p) = sum_i w_i(p) (p - x_i) . n_i / sum_i w_i(p),   w_i(p) = (1 - |p - x_i|^2 / r_i^2)^2,
// with its way out n(p) = normalize(sum_i w_i n_i): both smooth in p (unlike the nearest vertex's
// tangent plane, which jumps from vertex to vertex). A fingertip is small and convex, so this
// surface follows its facets closely. A palm vertex with d under kPalmContactMargin is pushed out
// along n onto the margin; the push is a smooth function of d (full below margin -
// kPalmContactSoftness, nothing above margin + softness, a quadratic between, slope continuous)
// and fades where the kernels thin out (sum_i w_i under kPalmContactFullWeight), so the palm's skin
// around the print follows it instead of creasing. The digit is not moved: it keeps its volume.
//
// Why the palm gives way and not the digit (tried, measured on scripts/fist.hf's closed pose):
//   - the palm's rest field (the default hand's implicit surface without the digits) is not where
//     JLD puts the palm's skin where a fist's fingertips land: the thenar and the thumb web turn with
//     the tucked thumb and stand 4 to 6 mm off it, and its level sets cross the posed palm there;
//   - the same implicit surface built on the palm's posed vertices is off its facets by up to 1.5 mm
//     in the thumb web's tight crease, and pushing the fingertip out of it, or along a line until it
//     leaves the palm's facets, pushes it into the web's other side (index DIP 129 -> 126 and 182
//     pairs); the palm giving way: 110.
//
// Which skin takes part: the digits' middle and distal phalanges (the thumb's two phalanges) press;
// the palm's skin is the vertices nearest to a palm segment (the metacarpals, the thumb's carpal
// span and metacarpal) and the first third of a finger's first phalanx (the palm side of its
// knuckle, where a fist's fingertips land). A palm vertex takes its push by its reach: 0 where a
// digit's kernel covers it at rest, 1 beyond kPalmContactReachFade more; and a digit vertex within
// a palm vertex's kernel at rest (the thumb's base) takes no part. So nothing moves at rest.
//
// A glTF hand is not bound (the shot binds the default hand only): its fingertips pass into its
// palm as its covering leaves them.
#pragma once

#include "core/math.h"
#include "core/parallel_for.h"
#include "jld/nearest_vertex.h"
#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <cstdint>
#include <span>
#include <vector>

namespace hf::jld {

// A part of the skin the contact reads: its vertices (ascending), each one's kernel radius (metres),
// the triangles around it (triangles[triangleStart[i] .. triangleStart[i + 1]), three corners each)
// for its posed normal, and its reach (0 .. 1: how much of its push it takes).
struct ContactPatch {
  std::vector<std::uint32_t> vertices;
  std::vector<float> radius;
  std::vector<std::uint32_t> triangleStart;  // vertices.size() + 1 offsets, in triangles
  std::vector<std::uint32_t> triangles;      // 3 vertex indices per triangle
  std::vector<float> reach;
};

// Bind-time data: the palm's skin (its reach: how much of its push each vertex takes) and the
// digits' phalanges that may press into it (their reach unused: 1 where kept).
struct PalmContactBinding {
  ContactPatch palm;
  struct Phalanx {
    int proximal = -1, distal = -1;  // skeleton joints at its ends (the segment's)
    float radius = 0;                // the largest rest distance of its vertices from its axis, metres
    ContactPatch skin;               // only its vertices with a reach over 0
  };
  std::vector<Phalanx> phalanges;  // the middle and distal phalanges (the thumb's two), in skeleton order
  NearestVertexTree palmTree;      // boxes over palm.vertices (rest positions), refitted per frame to find those near a digit
};

// The phalanges of `side`, their vertices' reach and the palm's skin, from the rest skin and its
// triangles. Empty (no contact) for a skin with no palm or no phalanx.
PalmContactBinding bindPalmContact(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions,
                                   std::span<const std::uint32_t> indices);

// The per-frame job over caller-owned arrays: the palm's skin in `positions` out of the pressing
// digits (in place). The same result for any ParallelFor (each phalanx's chunk reads the positions
// as JLD left them and lists its palm moves; the moves are applied after, in phalanx order, a palm
// vertex pressed by two phalanges taking the larger). Run returns false when the arrays do not fit
// the binding.
struct PalmContactJob {
  const PalmContactBinding* binding = nullptr;
  std::span<const Mat44f> worldFrames;   // from skeleton::LocalToWorldJob, one per joint (the phalanges' axes)
  std::span<Vec3f> positions;            // in: the deformed skin; out: with the palm's skin out of the digits
  ParallelFor parallelFor = nullptr;     // over phalanges; null: this thread
  std::size_t* movedVertices = nullptr;  // out: how many vertices were moved (0 when none touches the palm)
  bool Run() const;
};

// The gap left between a pressed digit and the palm's skin, metres: more than the sag of the digit's
// triangles between their vertices, so that the two skins' facets do not cross.
inline constexpr float kPalmContactMargin = 0.0004f;
// Half the width of the push's soft start around the margin, metres.
inline constexpr float kPalmContactSoftness = 0.0006f;
// A vertex's kernel radius: this many times its longest rest edge, and at least
// kPalmContactMinRadius (metres) for the palm's (palm_contact.cpp: 3 mm for a digit's, whose
// curvature is tighter): wide enough that a point over a triangle has its corners in reach.
inline constexpr float kPalmContactRadiusEdges = 1.5f;
inline constexpr float kPalmContactMinRadius = 0.006f;
// The kernels' summed weight at which the push is taken whole (less: scaled down, smoothly).
inline constexpr float kPalmContactFullWeight = 0.5f;
// Beyond the digits' kernels at rest, a palm vertex's reach grows from 0 to 1 over this (metres).
inline constexpr float kPalmContactReachFade = 0.004f;

}  // namespace hf::jld
