// Forward kinematics: a Pose -> the posed frame of every skeleton joint in the world.
//
// A job over caller-owned arrays (ozz-animation's LocalToModelJob): fill in the inputs and the
// output spans, then Run(). Run() allocates nothing and returns false, writing nothing, when
// Validate() fails.
//
// Local rotation. A joint's angles act in its rest frame (skeleton.h: x the flexion axis, y the
// segment leaving the joint, z = x cross y), right-handed, in radians. Row-vector matrices
// (p' = p * A, the leftmost factor applied first, about the rest axes):
//     A = Rot_y(twisting) * P(pivot, flexion) * Rot_z(abduction),
//     P(pivot, flexion) = Rot_y(pivot) * Rot_x(flexion) * Rot_y(-pivot),
// P being the rotation by the flexion about the pivoted flexion axis a = (cos pivot, 0, sin pivot):
// the rest axis x turned about the segment y by the pivot, toward z. Read about moving axes (the
// order a script's angles take effect):
//   1. ABDUCTION (ours) turns the joint about z, side to side, flexion axis and all;
//   2. PIVOT (the paper's, section 3) turns the flexion axis about the segment; it moves nothing by
//      itself (P(pivot, 0) is the identity) and only says about which axis the flexion turns;
//   3. FLEXION turns the segment about that axis (positive: y toward z, toward the palm; at pivot
//      90 toward -x, the side positive abduction goes: a lateral flexion);
//   4. TWISTING turns the segment about itself.
// With pivot 0 this is the rotation Rot_y(twisting) * Rot_x(flexion) * Rot_z(abduction), bit for
// bit (the pivot factors are skipped), which is what PIVOT did before it took the paper's meaning.
// Consequences of the right-hand rule on the right side (the left does the mirror image):
// positive abduction moves the segment toward -x, i.e. for the fingers and the wrist toward the
// little finger (ulnar deviation) and for the shoulder toward the body (adduction; lifting the arm
// sideways is negative); positive pivot with positive flexion bends toward the palm and, at pivot
// 90, the same way as positive abduction; positive ELBOW TWISTING turns the palm forward
// (supination). Angles a joint has no degree of freedom for (SkeletonJoint::hasDof) are ignored.
// Limits are not applied.
//
// LEFT joints apply pivot, twisting and abduction with the opposite sign (A = S A_right S,
// S = diag(-1, 1, 1) in the joint frame): their rest y and z are mirrored polar vectors, so this
// is what makes the same angles give the exact mirror image of the RIGHT pose through X = 0.
// Flexion needs no sign change (the left flexion axis is already the axial mirror).
//
// Chain. With Rest_j the joint's restFrame (rows x, y, z, position) and p its parent,
//     World_j = A_j * Rest_j * Rest_p^-1 * World_p,      World_root = A_root * Rest_root * actor
// (the root has no angles), computed in double per joint. World_j's rows 0 to 2 are the posed
// joint axes (y is the posed segment leaving the joint, x the posed flexion axis), row 3 is the
// posed joint position. In the rest pose with an identity actor World_j == Rest_j.
//
// Vertical flexion (the paper's section 3, DESIGN 4, JLD's flexion ratio): "the angle of the
// projection of the final segment in the plane normal to the flexion axis (pivot angle = 0)". The
// posed distal segment direction in the joint's rest frame, v = (0, 1, 0) * A, projected onto the
// plane normal to the rest (unpivoted) flexion axis x: atan2(v.z, v.y), taken in [-90, 270)
// degrees so that a flexion of 180 (the shoulder's limit) reads +180 rather than -180. With the
// pivot p and no abduction that is atan2(sin f cos p, cos f): the flexion itself at pivot 0 (for a
// flexion in [-90, 180] degrees, which holds every default limit but hyperextension past 90), 0 at
// pivot 90 for a flexion under 90 (a purely lateral bend has no vertical component; past 90
// the projection points back along -y and reads 180). Abduction enters as before (v is
// turned about z last), twisting does not change it. It is 0 when v lies along x (abduction 90
// with no flexion, flexion 90 at pivot 90: the projection shorter than 1e-6), never NaN for finite
// angles.
// Root and tips have 0.
#pragma once

#include "anim/pose.h"
#include "core/math.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <span>

namespace hf::skeleton {

struct LocalToWorldJob {
  const Skeleton* skeleton = nullptr;
  const anim::Pose* pose = nullptr;
  Mat44f actor;                          // the actor transform (actorTransform); identity by default

  // One per skeleton joint: rows 0, 1, 2 the posed joint frame axes x, y, z, row 3 its position.
  std::span<Mat44f> worldFrames;
  // Optional (may be empty), one per skeleton joint: the vertical flexion component, radians.
  std::span<float> verticalFlexion;

  // True when skeleton and pose are set, worldFrames has one entry per skeleton joint,
  // verticalFlexion is empty or has one per joint, every parent comes before its child and every
  // scriptJoint is -1 or a valid script::jointIndex.
  bool Validate() const;
  // Fills worldFrames (and verticalFlexion when given); false, with nothing written, if !Validate().
  bool Run() const;
};

// The actor transform of ACTOR ORIENTATION yaw pitch roll and ACTOR POSITION x y z: right-handed
// rotations, roll about Z applied first, then pitch about X, then yaw about Y, then the translation
// (row vectors: Rot_z(roll) * Rot_x(pitch) * Rot_y(yaw) * Translate(position)). Positive yaw turns
// the actor's facing direction +Z toward +X.
Mat44f actorTransform(const script::Program& program);

}  // namespace hf::skeleton
