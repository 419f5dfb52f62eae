// A grasp's contacts: where the holding hand's skin meets a held object, one contact per phalanx
// (and one for the palm), found on the whole skin rather than at named vertices.
//
// The parts of the hand (HandParts): every skin vertex belongs to the segment nearest to it at rest
// (jld::nearestSegment, the assignment check --contacts' penetration lines use), and a segment to
// a part by its proximal joint: the wrist's segments (the four metacarpals and the thumb's carpal
// span) are the PALM; THUMB.KNUCKLES1 -> KNUCKLES2 is the thumb's METACARPAL (the thenar
// eminence); a finger's KNUCKLES1, 2 and 3 start its PROXIMAL, MIDDLE and DISTAL phalanges, the
// thumb's KNUCKLES2 and 3 its PROXIMAL and DISTAL. Vertices of the forearm and the upper arm belong
// to no part. The rest-pose assignment is the binding's own way of choosing a vertex's segment, so
// it does not change as the hand moves.
//
// A contact (handContacts): for each part with any vertex within `contactDistance` (0.5 mm unless
// given) of the object's surface or inside it, the part's point with the smallest gap (the
// deepest inside, else the nearest), with the object's surface point nearest to it and the
// object's outward unit normal there. The points are the part's vertices and, given the skin's
// triangles, the centre and the edges' midpoints of each triangle whose corners are all on the
// part: an object's edge or corner pressing into a facet between the skin's vertices (a cube's edge
// across a finger pad) is found there. Deterministic for any thread count (per-point results
// reduced in a fixed order).
//
// Includes within src/grasp run one way: grasp_contacts uses penetration and grasp_quality;
// grasp_quality includes no other grasp header.
#pragma once

#include "core/math.h"
#include "grasp/grasp_quality.h"
#include "grasp/penetration.h"
#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hf::grasp {

// Metres: a part this close to the object's surface (or inside it) is in contact.
inline constexpr float kContactDistance = 0.5e-3f;

enum class Phalanx { Palm, Metacarpal, Proximal, Middle, Distal };
inline constexpr std::array<std::string_view, 5> kPhalanxNames = {"PALM", "METACARPAL", "PROXIMAL", "MIDDLE", "DISTAL"};

// One part of the hand: the palm, or a phalanx (the thumb's metacarpal counted as one) of a digit.
struct HandPart {
  bool palm = false;                          // the palm (digit meaningless)
  script::Finger digit = script::Finger::Thumb;
  Phalanx phalanx = Phalanx::Palm;
  std::string_view digitName() const { return palm ? "PALM" : script::kFingerNames[static_cast<std::size_t>(digit)]; }
  std::string_view phalanxName() const { return kPhalanxNames[static_cast<std::size_t>(phalanx)]; }
};

// The 16 parts in a fixed order: the palm, then per digit (THUMB .. PINKY) from its proximal part
// to its tip (thumb: METACARPAL, PROXIMAL, DISTAL; fingers: PROXIMAL, MIDDLE, DISTAL).
inline constexpr int kHandPartCount = 16;
HandPart handPart(int index);  // 0 .. kHandPartCount - 1

// Every skin vertex's part, for one hand.
struct HandParts {
  std::vector<std::int8_t> partOfVertex;  // per rest vertex: 0 .. kHandPartCount - 1, or -1 (the arm)
};
// `rest`: the skin's rest positions in the actor's rest space (HandModel::skin.positions).
HandParts handParts(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> rest);

// One part's contact with the object.
struct HandContact {
  int part = 0;                // handPart(part)
  std::uint32_t vertex = 0;    // the skin vertex (index into the skin); for a point between
                               // vertices, the corner of its triangle nearest to it
  Vec3f point{0.0f};           // the point where the frame put it (world, metres): the vertex, or
                               // a triangle's centre or edge's midpoint
  Vec3f surfacePoint{0.0f};    // the object's surface point nearest to it (world)
  Vec3f normal{0.0f};          // the object's outward unit normal there (its nearest facet's)
  float gap = 0;               // metres from the vertex to the surface; negative: inside (depth)
  std::uint32_t facet = 0;     // the object's nearest facet
};

// The contacts of a hand (skin positions as posed, `parts` from its rest skin; a skin and parts of
// different sizes give none) with `object`, in part order. `indices`: the skin's triangles, three
// per triangle (empty: the vertices only; indices out of range are skipped).
std::vector<HandContact> handContacts(const SurfaceIndex& object, std::span<const Vec3f> skin, const HandParts& parts,
                                      std::span<const std::uint32_t> indices, float contactDistance = kContactDistance);

// The contacts as the quality metric takes them: each at its surface point with its normal.
std::vector<GraspContact> graspContacts(std::span<const HandContact> contacts);

// The digits (THUMB .. PINKY) none of whose parts is among `contacts`, as "RING, PINKY"; empty when
// every digit touches.
std::string digitsWithoutContact(std::span<const HandContact> contacts);

}  // namespace hf::grasp
