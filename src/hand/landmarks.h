// Landmarks: named skin vertices of a hand (INDEX_PAD3, THUMB_KNUCKLE2, PALM_CENTER ...), for the
// scripts' AUTO_* vertices, placed by the hand's geometry so that every hand has them: the default
// hand at any DETAIL and a glTF hand alike. docs/hand_model.md has the table.
//
// Each landmark is aimed by a ray in the actor's rest space: from a point on the skeleton (a
// segment's middle, a joint) along an axis of its joint frame (skeleton.h: x the flexion axis, y
// along the segment, z = x cross y the side the joint flexes toward, the palm side; the thumb's
// pad side), and is the skin vertex nearest that ray, among the vertices that belong to the
// segments it names (each vertex belongs to its nearest segment of that side's arm and hand) and
// lie ahead of the ray's origin. So a pad is on its own phalanx, never on the neighbour finger.
// Where the mesh has no vertex of those segments ahead (at DETAIL 20 the last phalanges are lost
// in the cells), the finger's other segments stand in (the vertex nearest the ray ahead, else the
// finger's furthest in its direction), then the whole skin: a landmark is always there.
#pragma once

#include "mesh/mesh.h"
#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hf::hand {

// A named skin vertex.
struct Landmark {
  std::string name;        // "INDEX_TIP", "PALM_CENTER" ...
  std::uint32_t vertex;    // index into the hand's skin positions
};

// Every landmark name, in placeLandmarks' order: per finger (THUMB, INDEX, MIDDLE, RING, PINKY)
//   <F>_TIP       the end of the finger: the last phalanx's axis (KNUCKLES3 -> TIP) leaving the
//                 skin, the part a reaching finger leads with
//   <F>_PAD1      palmar middle of the segment leaving KNUCKLES1 (fingers: the proximal phalanx;
//                 the thumb: its metacarpal, the thenar pad)
//   <F>_PAD2      palmar middle of the segment leaving KNUCKLES2 (middle phalanx; thumb: proximal)
//   <F>_PAD3      palmar middle of the segment leaving KNUCKLES3 (the last phalanx): the
//                 fingertip's pad, where a pinch or a grasp touches; TIP is its end
//   <F>_KNUCKLE1  dorsal top of joint KNUCKLES1 (fingers: the MCP; the thumb: its CMC)
//   <F>_KNUCKLE2  dorsal top of KNUCKLES2 (PIP; thumb: MCP)
//   <F>_KNUCKLE3  dorsal top of KNUCKLES3 (DIP; thumb: IP)
//   <F>_RADIAL    the radial side (toward the thumb) of the fingertip, 85 % along the last
//   <F>_ULNAR     phalanx, across its flexion axis; the thumb, whose pad faces the index, has
//                 its RADIAL side toward the front of the palm and ULNAR toward the back of the
//                 hand (the same axis)
// then PALM_CENTER (palmar) and BACK_CENTER (dorsal) of the palm's middle (55 % of the way from
// the wrist to the mean of the four finger MCPs), WRIST_TOP (dorsal) and WRIST_BOTTOM (palmar) of
// the wrist joint. 49 names.
std::vector<std::string> landmarkNames();

// The landmarks of the `side` hand whose rest skin is `skin` (in the actor's rest space, around
// that side's joints of `skeleton`: the default hand's, or a glTF hand's skeleton::buildSkeleton),
// in landmarkNames() order. Deterministic (ties go to the lowest vertex index); mirror images give
// the same vertex numbers. Empty when `skin` has no vertices. Throws std::invalid_argument when the
// skeleton lacks one of that side's wrist, KNUCKLES1..3 or TIP joints.
std::vector<Landmark> placeLandmarks(const mesh::TriangleMesh& skin, const skeleton::Skeleton& skeleton, script::Side side);

// The landmark's vertex, or -1 when there is none of that name (case-sensitive).
long findLandmark(std::span<const Landmark> landmarks, std::string_view name);

}  // namespace hf::hand
