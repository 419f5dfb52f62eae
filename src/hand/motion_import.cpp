// A clip's node rotations -> the paper's joint angles of one side (motion_import.h has the
// formulas).
#include "hand/motion_import.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace hf::hand {

namespace {

using M33 = Imath::M33d;

M33 rotation33(const Mat44f& m) {
  M33 out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[i][j] = m[i][j];
  return out;
}

// Rows normalised and re-orthogonalised (a bind matrix may carry the file's uniform scale).
M33 orthonormal(const M33& m) {
  Imath::V3d x(m[0][0], m[0][1], m[0][2]), y(m[1][0], m[1][1], m[1][2]);
  x.normalize();
  y -= x * (x ^ y);
  y.normalize();
  const Imath::V3d z = x % y;
  return M33(x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z);
}

// The forward kinematics' rotations (row vectors): Rot_x turns y toward z, Rot_z x toward y.
M33 rotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return M33(1, 0, 0, 0, c, s, 0, -s, c);
}
M33 rotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return M33(c, s, 0, -s, c, 0, 0, 0, 1);
}

// The angle of the rotation between two rotations (radians): acos((tr(a^T b) - 1) / 2).
double angleBetween(const M33& a, const M33& b) {
  double trace = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) trace += a[i][j] * b[i][j];
  return std::acos(std::clamp((trace - 1) / 2, -1.0, 1.0));
}

constexpr double kDegrees = 180.0 / std::numbers::pi;

struct Driven {
  script::JointRef joint;
  int skeletonJoint = -1;
  int node = -1;        // clip node
  int parent = -1;      // index into the list of the parent joint (-1: the wrist, or no node for it)
  bool writes = false;  // its node moves: its angles are written (else it only carries its children)
  M33 bind;             // B_s
  M33 rest;             // R_J
};

}  // namespace

// Long: one pass per frame over the driven joints, each step the header's formula in order
// (matching the nodes, the motions in file and actor space, the local rotation, its projection).
ImportedClip convertClip(const ClipFile& clip, int animation, const ClipRig& rig, script::Side side, double fps,
                         const std::vector<script::JointSettings>& settings) {
  if (!rig.hand || !rig.rigged || !rig.skeleton) throw std::invalid_argument("convertClip: no rig");
  if (animation < 0 || std::size_t(animation) >= clip.animations.size()) throw std::invalid_argument("convertClip: animation out of range");
  const ClipAnimation& anim = clip.animations[std::size_t(animation)];
  // Which nodes move: those with a channel and their descendants.
  std::vector<char> moves(clip.nodes.size(), 0);
  for (const RotationChannel& channel : anim.rotations) moves[std::size_t(channel.node)] = 1;
  auto moving = [&](int node) {
    for (int up = node; up >= 0; up = clip.nodes[std::size_t(up)].parent)
      if (moves[std::size_t(up)]) return true;
    return false;
  };
  // Our joints in parent order: the wrist, then per finger KNUCKLES1..3.
  std::vector<Driven> driven;
  int wristIndex = -1;
  auto add = [&](const script::JointRef& joint, int skinJoint, int parent) -> int {
    if (skinJoint < 0) return -1;
    const SkinJoint& sj = rig.hand->joints[std::size_t(skinJoint)];
    const int node = clip.findNode(sj.name);
    const int skeletonJoint = rig.skeleton->jointOf(joint);
    if (node < 0 || skeletonJoint < 0) return -1;
    Driven d;
    d.writes = moving(node);
    d.joint = joint;
    d.skeletonJoint = skeletonJoint;
    d.node = node;
    d.parent = parent;
    d.bind = orthonormal(rotation33(sj.bindWorld));
    d.rest = rotation33(rig.skeleton->joints[std::size_t(skeletonJoint)].restFrame);
    driven.push_back(d);
    return static_cast<int>(driven.size()) - 1;
  };
  wristIndex = add({side, script::JointKind::Wrist, script::Finger::Index}, rig.rigged->wristJoint, -1);
  for (int f = 0; f < 5; ++f) {
    int parent = wristIndex;
    for (int k = 0; k < 3; ++k) {
      const script::JointRef joint{side, static_cast<script::JointKind>(static_cast<int>(script::JointKind::Knuckle1) + k), static_cast<script::Finger>(f)};
      // A joint the clip has no node for: its children's motion is taken as relative to it at rest.
      parent = add(joint, rig.rigged->knuckleJoints[f][k], parent);
    }
  }
  if (std::none_of(driven.begin(), driven.end(), [](const Driven& d) { return d.writes; })) {
    std::string nodes;
    for (std::size_t c = 0; c < anim.rotations.size() && c < 12; ++c) {
      if (c) nodes += ", ";
      nodes += '\'';
      nodes += mesh::printableExcerpt(clip.nodes[std::size_t(anim.rotations[c].node)].name, 60);
      nodes += '\'';
    }
    throw mesh::AssetError(clip.file.string() + ": animation " + (anim.name.empty() ? std::to_string(animation) : "'" + anim.name + "'") +
                           " has no rotation channel on a joint of the hand (its channels move " + (nodes.empty() ? std::string("nothing") : nodes) +
                           "; the hand's joints are named as WebXR, Mixamo or RIG MAP say)");
  }
  const M33 c = orthonormal(rotation33(rig.rigged->fileToActor));
  const M33 cInverse = c.transposed();
  const double sign = side == script::Side::Left ? -1.0 : 1.0;

  ImportedClip out;
  const int frames = static_cast<int>(std::floor(anim.duration * fps + 1e-6)) + 1;
  for (int i = 0; i < frames; ++i) out.times.push_back(i / fps);
  for (const Driven& d : driven) {
    if (!d.writes) continue;
    const bool swing = d.joint.kind == script::JointKind::Wrist || d.joint.kind == script::JointKind::Knuckle1;
    out.curves.push_back({d.joint, script::Dof::Flexion, {}});
    if (swing) out.curves.push_back({d.joint, script::Dof::Abduction, {}});
    out.joints.push_back({d.joint});
  }
  std::vector<M33> motion(driven.size());
  for (std::size_t i = 0; i < out.times.size(); ++i) {
    const std::vector<M33> world = sampleWorldRotations(clip, animation, out.times[i]);
    std::size_t curve = 0, written = 0;
    for (std::size_t j = 0; j < driven.size(); ++j) {
      const Driven& d = driven[j];
      motion[j] = cInverse * (d.bind.transposed() * orthonormal(world[std::size_t(d.node)])) * c;  // G = C^-1 (B^-1 W) C
      if (!d.writes) continue;
      const M33 parent = d.parent >= 0 ? motion[std::size_t(d.parent)] : M33();
      const M33 a = d.rest * (motion[j] * parent.transposed()) * d.rest.transposed();
      ClipJointReport& report = out.joints[written++];
      const script::JointSettings& limits = settings[std::size_t(script::jointIndex(d.joint))];
      double residual = 0;
      bool beyond = false;
      if (d.joint.kind == script::JointKind::Wrist || d.joint.kind == script::JointKind::Knuckle1) {
        const Imath::V3d v(a[1][0], a[1][1], a[1][2]);
        const double flexion = std::asin(std::clamp(v.z, -1.0, 1.0));
        const double abduction = std::atan2(-v.x, v.y);
        residual = angleBetween(rotX(flexion) * rotZ(abduction), a);
        out.curves[curve++].degrees.push_back(flexion * kDegrees);
        out.curves[curve++].degrees.push_back(sign * abduction * kDegrees);
        beyond = flexion * kDegrees > limits.limits[0] + 1e-9 ||
                 std::abs(abduction * kDegrees) > limits.limits[static_cast<int>(script::Dof::Abduction)] + 1e-9;
      } else {
        const double flexion = std::atan2(a[1][2] - a[2][1], a[1][1] + a[2][2]);
        residual = angleBetween(rotX(flexion), a);
        out.curves[curve++].degrees.push_back(flexion * kDegrees);
        beyond = flexion * kDegrees > limits.limits[0] + 1e-9;
      }
      if (residual * kDegrees > report.maxResidual) {
        report.maxResidual = residual * kDegrees;
        report.maxResidualTime = out.times[i];
      }
      if (beyond) ++report.beyondLimit;
    }
  }
  return out;
}

}  // namespace hf::hand
