// The actor's skeleton: both arms and hands as a flat parent-index array with rest frames.
//
// Actor frame (the space every rest position and frame here is in): right-handed, Y up, metres;
// the actor faces +Z and its RIGHT side is at -X (so its left side is at +X). The actor transform
// (ACTOR ORIENTATION / POSITION, see forward_kinematics.h) moves the root and everything under it.
//
// Rest pose (every angle 0): the arms hang straight down beside the body, palms facing the body
// (the right palm faces +X), fingers straight down and slightly spread, the thumb at its natural
// rest angle in front of the palm (toward +Z and a little palmar). The numbers are in one table in
// skeleton.cpp (adult proportions: right shoulder at (-0.19, 1.45, 0), upper arm 0.30 m, forearm
// 0.26 m, wrist to middle fingertip 0.19 m).
//
// Joint order (ozz-animation style: parents always come before their children):
//   0  "ACTOR"  the root, at the origin with the identity frame (not animated)
//   then per side, LEFT first (script order):
//      SHOULDER -> ELBOW -> WRIST, then per finger THUMB, INDEX, MIDDLE, RING, PINKY:
//      KNUCKLES1 -> KNUCKLES2 -> KNUCKLES3 -> TIP
// 1 + 2 * (3 + 5 * 4) = 47 joints. The wrist is the parent of all five KNUCKLES1: the five
// metacarpal (palm) segments leave the wrist. For the fingers KNUCKLES1 is the MCP joint,
// KNUCKLES2 the PIP, KNUCKLES3 the DIP; for the thumb KNUCKLES1 is the carpo-metacarpal (CMC)
// joint, KNUCKLES2 its MCP and KNUCKLES3 its IP, so the thumb's metacarpal is KNUCKLES1 ->
// KNUCKLES2. A TIP ("RIGHT.INDEX.TIP") is an end site: it has a position and a frame but no
// degree of freedom. Animated joints are named by script::jointName ("RIGHT.INDEX.KNUCKLES2").
//
// Rest frames. Each joint's frame is an orthonormal right-handed basis:
//   x  the flexion axis;
//   y  the segment leaving the joint, toward its first child (the wrist, which has five: toward
//      the middle finger's MCP);
//   z  = x cross y. Positive flexion (a right-handed rotation about x) turns y toward z, so z is
//      the palm side for the wrist and the fingers (for the thumb: its pad side, ulnar and palmar)
//      and forward (+Z) for the shoulder and the elbow.
// For the root the frame is the identity; a TIP has its parent's (KNUCKLES3) axes at its own
// position and a segment length of 0.
//
// Right hand at rest, in actor axes: wrist x = +Z (radial, toward the thumb), y = -Y (distal),
// z = +X (palmar); shoulder and elbow x = -X (away from the body), y = -Y, z = +Z. The left side's
// x, an axial vector, points the other way in body terms: ulnar (-Z) for the hand, toward the
// body (-X) for the arm; its y and z are the plain mirror images (left palm z = -X).
//
// AXIS override (JOINT ... AXIS x y z, JointSettings::axis, in the actor's rest frame): y stays the
// segment; x becomes the given axis made perpendicular to y (a -= (a . y) y) and renormalised; z =
// x cross y. An axis within about 0.06 degrees of the segment (projected length below 1e-3) cannot
// give a flexion plane and is ignored: the joint keeps its default axis.
//
// LEFT is the mirror image of RIGHT through the plane X = 0 (M = diag(-1, 1, 1)): positions and
// segment directions are mirrored (p -> M p, y -> M y), flexion axes as axial vectors (x -> -M x),
// hence z -> M z. Forward kinematics applies pivot and twisting with the opposite sign on LEFT
// joints, so the same angles give exactly mirrored poses (see forward_kinematics.h). An AXIS
// override of a LEFT joint is taken as written, not mirrored.
#pragma once

#include "core/math.h"
#include "script/joints.h"
#include "script/program.h"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hf::skeleton {

inline constexpr std::string_view kRootName = "ACTOR";

struct SkeletonJoint {
  std::string name;          // "ACTOR", "RIGHT.INDEX.KNUCKLES2", "RIGHT.INDEX.TIP"
  int parent = -1;           // index into Skeleton::joints, always < this joint's; -1 for the root
  int scriptJoint = -1;      // script::jointIndex of an animated joint; -1 for the root and tips
  Vec3f restPosition{0, 0, 0};
  // The joint frame in the actor's rest space: rows 0, 1, 2 are the unit axes x, y, z (above),
  // row 3 is restPosition (row-vector convention: a point in joint coordinates maps to the actor's
  // rest space as p * restFrame).
  Mat44f restFrame;
  float segmentLength = 0;   // distance to the first child (the wrist: to the middle MCP); 0 for tips and root
  float radius = 0;          // typical soft-tissue radius around the segment leaving the joint (the
                             // palm's half thickness for the wrist), for procedural models and
                             // measurements; 0 for the root and tips
  // What the per-frame jobs need of the script's joint tables, filled once by buildSkeleton so that
  // none of them reads those tables: the joint's degrees of freedom (one bit per script::Dof, as
  // script::hasDof; none for the root and tips), and whether it is on the LEFT side, where forward
  // kinematics applies pivot, twisting and abduction with the opposite sign.
  std::uint8_t dofs = 0;
  bool mirrored = false;
  bool hasDof(script::Dof dof) const { return ((dofs >> static_cast<int>(dof)) & 1u) != 0; }
};

struct Skeleton {
  std::vector<SkeletonJoint> joints;  // parents before children; joints[0] is the root

  std::size_t size() const { return joints.size(); }
  // The joint of that name (case-insensitive), or -1.
  int find(std::string_view name) const;
  // The skeleton joint of a script joint, or -1 (a Skeleton not built by buildDefaultSkeleton may
  // lack it).
  int jointOf(const script::JointRef& joint) const;
  // The end site of a finger ("RIGHT.INDEX.TIP"), or -1.
  int tipOf(script::Side side, script::Finger finger) const;
  // The first joint in array order whose parent is `joint`, or -1 (tips). For the wrist that is
  // the thumb's KNUCKLES1, while the wrist's y and segmentLength refer to the middle MCP.
  int firstChild(int joint) const;
};

// The default adult skeleton in its rest pose, with the Program's JOINT ... AXIS overrides applied
// (a default-constructed Program has no AXIS override and gives the plain default skeleton).
Skeleton buildDefaultSkeleton(const script::Program& program);

// A hand that is not the default one (a glTF hand's bind pose), in the actor's rest space: where
// its joints are and which way its palm faces. The arm stays the default's; the hand should be
// placed with its wrist at the default wrist (the elbow's frame is recomputed toward it anyway).
struct HandLayout {
  Vec3f wrist{0, 0, 0};
  Vec3f knuckles[5][3];  // per finger (script::Finger order) KNUCKLES1, 2, 3 (thumb: CMC, MCP, IP)
  Vec3f tips[5];
  Vec3f palmar{1, 0, 0};  // unit: the palm's normal, toward the palm side
  Vec3f radial{0, 0, 1};  // unit: across the palm toward the thumb
};

// The default skeleton with the hands of `hands` (indexed by script::Side; empty: the default hand)
// in place of the default ones: rest positions from the layout, rest frames built as the default's
// (y toward the child, the flexion axis x across the finger with z toward the palm: the fingers'
// pads; for the thumb toward its pad, ulnar and palmar), then the JOINT ... AXIS overrides.
Skeleton buildSkeleton(const script::Program& program, const std::optional<HandLayout> (&hands)[2]);

}  // namespace hf::skeleton
