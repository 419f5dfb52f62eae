#include "skeleton/forward_kinematics.h"

#include <cmath>
#include <cstddef>
#include <numbers>

namespace hf::skeleton {

namespace {

using Mat44d = Imath::M44d;

// Right-handed rotations for row vectors (p' = p * R): Rot_x turns y toward z, Rot_y turns z toward
// x, Rot_z turns x toward y.
Mat44d rotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return Mat44d(1, 0, 0, 0, 0, c, s, 0, 0, -s, c, 0, 0, 0, 0, 1);
}
Mat44d rotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return Mat44d(c, 0, -s, 0, 0, 1, 0, 0, s, 0, c, 0, 0, 0, 0, 1);
}
Mat44d rotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return Mat44d(c, s, 0, 0, -s, c, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1);
}

Mat44f toFloat(const Mat44d& m) {
  Mat44f out;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) out[i][j] = static_cast<float>(m[i][j]);
  return out;
}

Mat44d toDouble(const Mat44f& m) {
  Mat44d out;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) out[i][j] = m[i][j];
  return out;
}

// The joint's local rotation A in its rest frame (see the header), and its vertical flexion.
Mat44d localRotation(const anim::JointAngles& angles, const SkeletonJoint& joint, double& verticalFlexion) {
  const double sign = joint.mirrored ? -1.0 : 1.0;
  auto angleOf = [&](script::Dof dof, double mirror) { return joint.hasDof(dof) ? mirror * anim::angle(angles, dof) : 0.0; };
  const double flexion = angleOf(script::Dof::Flexion, 1.0);
  const double pivot = angleOf(script::Dof::Pivot, sign);
  const double twisting = angleOf(script::Dof::Twisting, sign);
  const double abduction = angleOf(script::Dof::Abduction, sign);
  // Rot_y(-pivot) takes x to the pivoted flexion axis (cos p, 0, sin p): conjugating the flexion by
  // it turns the segment about that axis, and with no flexion the pivot cancels out. Without a
  // pivot the product is exactly Rot_y(twisting) * Rot_x(flexion) * Rot_z(abduction), bit for bit.
  Mat44d a = rotY(twisting + pivot) * rotX(flexion);
  if (pivot != 0.0) a = a * rotY(-pivot);
  a = a * rotZ(abduction);
  // v = (0, 1, 0) * A is row 1; its x component is irrelevant to the vertical component.
  const double vy = a[1][1], vz = a[1][2];
  // Along x (abduction 90 with no flexion; flexion 90 at pivot 90) the projection vanishes: 0 by
  // definition. The threshold (1e-6, about 0.2 arc seconds from x) absorbs the rounding of float
  // angles near 90.
  verticalFlexion = vy * vy + vz * vz < 1e-12 ? 0.0 : std::atan2(vz, vy);
  // In [-90, 270) degrees: flexion 180 (the shoulder's limit) reads +180, not -180.
  if (verticalFlexion < -0.5 * std::numbers::pi) verticalFlexion += 2.0 * std::numbers::pi;
  if (!std::isfinite(verticalFlexion)) verticalFlexion = 0.0;  // NaN angles in, no NaN out here
  return a;
}

}  // namespace

bool LocalToWorldJob::Validate() const {
  if (!skeleton || !pose) return false;
  const std::size_t count = skeleton->joints.size();
  if (worldFrames.size() != count) return false;
  if (!verticalFlexion.empty() && verticalFlexion.size() != count) return false;
  for (std::size_t i = 0; i < count; ++i) {
    const SkeletonJoint& joint = skeleton->joints[i];
    if (joint.parent >= static_cast<int>(i) || joint.parent < -1) return false;
    if (joint.scriptJoint < -1 || joint.scriptJoint >= script::kJointCount) return false;
  }
  return true;
}

bool LocalToWorldJob::Run() const {
  if (!Validate()) return false;
  const Mat44d actorD = toDouble(actor);
  const std::size_t count = skeleton->joints.size();
  for (std::size_t i = 0; i < count; ++i) {
    const SkeletonJoint& joint = skeleton->joints[i];
    double vertical = 0.0;
    Mat44d local = toDouble(joint.restFrame);
    if (joint.parent >= 0)
      local = local * toDouble(skeleton->joints[static_cast<std::size_t>(joint.parent)].restFrame).inverse();
    if (joint.scriptJoint >= 0)
      local = localRotation(pose->joints[static_cast<std::size_t>(joint.scriptJoint)], joint, vertical) * local;
    const Mat44d parentWorld = joint.parent >= 0 ? toDouble(worldFrames[static_cast<std::size_t>(joint.parent)]) : actorD;
    worldFrames[i] = toFloat(local * parentWorld);
    if (!verticalFlexion.empty()) verticalFlexion[i] = static_cast<float>(vertical);
  }
  return true;
}

Mat44f actorTransform(const script::Program& program) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  const Vec3f& o = program.actorOrientation;  // yaw, pitch, roll
  Mat44d translate;
  translate.setTranslation(Imath::V3d(program.actorPosition.x, program.actorPosition.y, program.actorPosition.z));
  return toFloat(rotZ(o.z * kDeg) * rotX(o.y * kDeg) * rotY(o.x * kDeg) * translate);
}

}  // namespace hf::skeleton
