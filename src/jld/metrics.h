// Measurements of a deformed hand surface: what docs/jld.md reports for JLD against linear blend
// skinning and what the tests check (volume kept, knuckles not flattened). Intersection counts
// come from mesh::selfIntersectingPairs with the masks made here.
#pragma once

#include "core/math.h"
#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace hf::jld {

// One byte per triangle: 1 when all three of its vertices are nearest (rest pose, proximal
// assignment) to one of the finger's three phalanges (the thumb: its metacarpal too), else 0.
std::vector<std::uint8_t> fingerTriangles(const skeleton::Skeleton& skeleton, script::Side side, script::Finger finger,
                                          std::span<const Vec3f> restPositions, std::span<const std::uint32_t> indices);

// The flexion crease of one joint: 1 for the triangles whose three vertices are nearest (rest pose)
// to one of the two segments meeting at the joint (for a KNUCKLES1 also the palm segments from the
// wrist) and no farther than `reach` from the joint's rest position.
std::vector<std::uint8_t> creaseTriangles(const skeleton::Skeleton& skeleton, script::Side side, int joint,
                                          std::span<const Vec3f> restPositions, std::span<const std::uint32_t> indices, float reach);

// How far a joint's crease region reaches from the joint's rest position, in multiples of the
// joint's skeleton radius (SkeletonJoint::radius): the reach bench/jld_measure and the tests use.
inline constexpr float kCreaseReachRadii = 2.5f;

// A region of one side's skin that check --mesh reports on.
struct SkinRegion {
  std::string name;   // the joint's ("RIGHT.INDEX.KNUCKLES2", "RIGHT.ELBOW") or the finger's ("RIGHT.INDEX")
  std::string label;  // what it is called on a hand: "index PIP", "thumb MCP", "elbow", "index finger"
  int joint = -1;     // skeleton joint: the crease's joint, or a finger's KNUCKLES1; its posed
                      // position is the apex of the region's volume (regionVolume)
  bool wholeFinger = false;             // a whole finger (fingerTriangles), not a joint's crease
  std::vector<std::uint8_t> triangles;  // one byte per triangle, 1 in the region
};

// The regions of `side`, in this order: the shoulder, elbow and wrist creases, then per finger
// (THUMB .. PINKY) its KNUCKLES1, 2 and 3 creases, then the five fingers whole. A crease is
// creaseTriangles(joint, kCreaseReachRadii x the joint's radius): the triangles whose three vertices
// lie within that reach of the joint and are nearest (rest pose) to a segment meeting at it; a
// finger is fingerTriangles. Labels: a finger's KNUCKLES1/2/3 are its MCP, PIP and DIP; the thumb's
// its CMC, MCP and IP (its KNUCKLES1 is the carpometacarpal joint, hand_model.md). Regions overlap
// (a finger holds its knuckles' creases; neighbouring creases share triangles), and a region may be
// empty on a mesh that does not reach a joint (a hand without an arm).
std::vector<SkinRegion> skinRegions(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions,
                                    std::span<const std::uint32_t> indices);

// The indices of the masked triangles only (a sub-mesh over the same positions), to count the
// intersections within a region with mesh::selfIntersectingPairs.
std::vector<std::uint32_t> maskedTriangles(std::span<const std::uint32_t> indices, std::span<const std::uint8_t> triangleMask);

// The signed volume of the cones from `apex` over the masked triangles: for a region of a closed
// mesh whose open border lies around the apex (a finger, apex its KNUCKLES1) this is the region's
// enclosed volume, in cubic metres. An empty mask counts every triangle.
double regionVolume(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                    std::span<const std::uint8_t> triangleMask, const Vec3f& apex);

// The distance from `origin` along the unit `direction` to the farthest crossing of the masked
// triangles (the outer surface, when origin is inside), or 0 when the ray crosses none: for a
// joint centre and its dorsal direction, the knuckle's thickness.
float surfaceDistance(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                      std::span<const std::uint8_t> triangleMask, const Vec3f& origin, const Vec3f& direction);

}  // namespace hf::jld
