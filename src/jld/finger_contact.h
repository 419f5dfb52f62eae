// Finger contact (ours, not the paper's): where the pose presses two digits together (neighbouring
// fingers side by side in a fist, the thumb over the curled index), the skin of each is flattened
// onto a plane between them instead of passing into the other, as flesh does. Run after JLD moved
// the vertices and before the normals are computed from them.
//
// For every pair of phalanges of two different digits (the thumb's metacarpal counts as a phalanx)
// whose axes come closer than the sum of their skin radii, the contact plane is normal to the line of
// the axes' closest points and halfway between the two skins' surfaces along it. A vertex of one
// phalanx is moved back onto that plane (less a 0.05 mm gap) when it lies past the plane AND inside
// the other phalanx's skin: nearer to the other axis than the other phalanx's skin vertex nearest to
// it. So a skin that does not touch another is never moved (the rest pose is left exactly as it is),
// and two skins that press together meet on one plane. Contacts with the palm, the arm or objects are
// not handled here.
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

// Bind-time data: the digits' phalanges and the rest-pose vertices nearest to each (jld::nearestSegment).
struct FingerContactBinding {
  struct Phalanx {
    int proximal = -1, distal = -1;       // skeleton joints at its ends (the segment's)
    int digit = 0;                        // script::Finger: THUMB 0 .. PINKY 4
    float radius = 0;                     // the largest rest distance of its vertices from its axis, metres
    std::vector<std::uint32_t> vertices;  // ascending
    // Per vertex, 1 where the test above finds it inside another digit already at rest (the webs
    // between the fingers' bases): never moved, so the rest pose is left exactly as it is.
    std::vector<std::uint8_t> webbed;
    NearestVertexTree tree;  // over `vertices` (their rest positions): the search for the one nearest to a point
  };
  std::vector<Phalanx> phalanges;  // per digit THUMB .. PINKY, proximal to distal
};

// The digits' phalanges of `side` and their vertices; an empty binding for a mesh with none.
FingerContactBinding bindFingerContact(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions);

// The per-frame job over caller-owned arrays: flattens the pressed skins of `positions` (in place).
// The result is the same for any ParallelFor (each phalanx's vertices are written by one chunk, in
// a fixed order of contacts). Run returns false when the arrays do not fit the binding.
struct FingerContactJob {
  const FingerContactBinding* binding = nullptr;
  std::span<const Mat44f> worldFrames;  // from skeleton::LocalToWorldJob, one per joint
  std::span<Vec3f> positions;           // in: the deformed skin; out: with the contacts flattened
  ParallelFor parallelFor = nullptr;    // over phalanges; null: this thread
  // Out: how many vertex moves were made (a vertex pressed by two contacts counts twice; 0 when no
  // two digits press together).
  std::size_t* movedVertices = nullptr;
  bool Run() const;
};

// The gap left between two flattened skins, metres: so that the two planes touch without crossing.
inline constexpr float kFingerContactGap = 0.00005f;

}  // namespace hf::jld
