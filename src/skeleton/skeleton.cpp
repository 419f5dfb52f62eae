#include "skeleton/skeleton.h"

#include <array>
#include <cctype>
#include <cmath>
#include <cstddef>
#include <numbers>

namespace hf::skeleton {

using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

namespace {

// ---- The rest layout: every number of the default skeleton, for the RIGHT side ----------------
//
// Arm, in the actor frame (metres). The arm hangs straight down (-Y): the shoulder is the top of
// the humerus, the elbow and the wrist are the joint centres below it.
constexpr double kShoulder[3] = {-0.19, 1.45, 0.0};
constexpr double kUpperArm = 0.30;     // shoulder -> elbow
constexpr double kForearm = 0.26;      // elbow -> wrist
constexpr double kShoulderRadius = 0.050;
constexpr double kForearmRadius = 0.038;
constexpr double kPalmHalfThickness = 0.015;  // the wrist's "radius": the palm's half thickness

// Hand, in hand coordinates relative to the wrist joint centre (metres):
//   d  distal (along the hanging hand: actor -Y),
//   r  radial (toward the thumb: actor +Z for the right hand),
//   p  palmar (toward the palm: actor +X for the right hand; negative is dorsal).
// `base` is the finger's KNUCKLES1 (MCP; thumb: CMC). The knuckles lie on a slight arch, the
// middle MCP the most dorsal (p = 0, straight distal of the wrist centre, so the wrist frame's y
// is exactly distal). Each finger is straight at rest along the direction `radial` degrees from
// distal toward radial and `palmar` degrees toward the palm. `pad` (r, p) is the side positive
// flexion curls toward (z, made perpendicular to the finger): palmar for the fingers, ulnar and
// palmar for the thumb, whose pad faces the index. Segment lengths are KNUCKLES1 -> KNUCKLES2,
// KNUCKLES2 -> KNUCKLES3, KNUCKLES3 -> TIP (fingers: proximal, middle, distal phalanx; thumb:
// metacarpal, proximal, distal phalanx); the wrist -> KNUCKLES1 vector is the metacarpal (the
// thumb: the carpal span to its CMC). Radii are the soft-tissue radii of those three segments.
//
//  finger   base d   base r   base p  radial  palmar  pad r  pad p   lengths               radii
//  THUMB    0.030    +0.022   +0.012    25      15    -1.0   0.5    0.045 0.032 0.027     0.0125 0.0110 0.0100
//  INDEX    0.093    +0.022   +0.003     4       0     0     1      0.040 0.024 0.020     0.0100 0.0090 0.0080
//  MIDDLE   0.096     0.000    0.000     0       0     0     1      0.045 0.028 0.021     0.0102 0.0092 0.0082
//  RING     0.090    -0.019   +0.003    -4       0     0     1      0.042 0.027 0.020     0.0096 0.0087 0.0078
//  PINKY    0.082    -0.036   +0.008    -8       0     0     1      0.033 0.019 0.018     0.0085 0.0077 0.0070
//
// Which gives: wrist to middle fingertip 0.096 + 0.094 = 0.190 m; MCP centres index to pinky
// 0.058 m across, 0.077 m hand breadth with the finger radii; the relaxed thumb tip 0.04 m in
// front of the palm, beside the index's proximal phalanx.
struct FingerRow {
  Finger finger;
  double base[3];   // d, r, p
  double radialDeg, palmarDeg;
  double pad[2];    // r, p
  double length[3];
  double radius[3];
};

constexpr FingerRow kFingers[5] = {
    {Finger::Thumb, {0.030, 0.022, 0.012}, 25, 15, {-1.0, 0.5}, {0.045, 0.032, 0.027}, {0.0125, 0.0110, 0.0100}},
    {Finger::Index, {0.093, 0.022, 0.003}, 4, 0, {0.0, 1.0}, {0.040, 0.024, 0.020}, {0.0100, 0.0090, 0.0080}},
    {Finger::Middle, {0.096, 0.000, 0.000}, 0, 0, {0.0, 1.0}, {0.045, 0.028, 0.021}, {0.0102, 0.0092, 0.0082}},
    {Finger::Ring, {0.090, -0.019, 0.003}, -4, 0, {0.0, 1.0}, {0.042, 0.027, 0.020}, {0.0096, 0.0087, 0.0078}},
    {Finger::Pinky, {0.082, -0.036, 0.008}, -8, 0, {0.0, 1.0}, {0.033, 0.019, 0.018}, {0.0085, 0.0077, 0.0070}},
};

// ---- Construction --------------------------------------------------------------------------------

// Hand coordinates (d, r, p) of the right hand at rest -> actor axes.
Vec3d handToActor(double d, double r, double p) { return Vec3d(p, -d, r); }

// One joint of a side before it is placed in the skeleton: `parent` is a side-local index, or -1
// for the root.
struct SideJoint {
  JointKind kind = JointKind::Shoulder;
  Finger finger = Finger::Index;
  bool tip = false;
  int parent = -1;
  Vec3d position{0, 0, 0};
  Vec3d zHint{0, 0, 1};   // where z should point (made perpendicular to the segment)
  int child = -1;         // side-local index of the joint y points to; -1 for tips
  double radius = 0;
};

constexpr int kSideJoints = 3 + 5 * 4;

// The right side in the actor's rest space.
std::array<SideJoint, kSideJoints> rightSide() {
  std::array<SideJoint, kSideJoints> side{};
  const Vec3d shoulder(kShoulder[0], kShoulder[1], kShoulder[2]);
  const Vec3d down(0, -1, 0), forward(0, 0, 1);
  side[0] = {JointKind::Shoulder, Finger::Index, false, -1, shoulder, forward, 1, kShoulderRadius};
  side[1] = {JointKind::Elbow, Finger::Index, false, 0, shoulder + down * kUpperArm, forward, 2, kForearmRadius};
  const Vec3d wrist = side[1].position + down * kForearm;
  const int middleBase = 3 + 4 * static_cast<int>(Finger::Middle);
  side[2] = {JointKind::Wrist, Finger::Index, false, 1, wrist, handToActor(0, 0, 1), middleBase, kPalmHalfThickness};
  for (const FingerRow& row : kFingers) {
    const int base = 3 + 4 * static_cast<int>(row.finger);
    const double radial = row.radialDeg * std::numbers::pi / 180.0, palmar = row.palmarDeg * std::numbers::pi / 180.0;
    const Vec3d direction = handToActor(std::cos(palmar) * std::cos(radial), std::cos(palmar) * std::sin(radial), std::sin(palmar));
    const Vec3d pad = handToActor(0, row.pad[0], row.pad[1]);
    Vec3d position = wrist + handToActor(row.base[0], row.base[1], row.base[2]);
    for (int k = 0; k < 4; ++k) {
      SideJoint& joint = side[static_cast<std::size_t>(base + k)];
      joint.kind = k < 3 ? static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k) : JointKind::Knuckle3;
      joint.finger = row.finger;
      joint.tip = k == 3;
      joint.parent = k == 0 ? 2 : base + k - 1;
      joint.position = position;
      joint.zHint = pad;
      joint.child = k < 3 ? base + k + 1 : -1;
      joint.radius = k < 3 ? row.radius[k] : 0.0;
      if (k < 3) position += direction * row.length[k];
    }
  }
  return side;
}

Vec3f toFloat(const Vec3d& v) { return Vec3f(static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)); }
Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }

Vec3f row(const Mat44f& m, int i) { return Vec3f(m[i][0], m[i][1], m[i][2]); }

Mat44f frame(const Vec3f& x, const Vec3f& y, const Vec3f& z, const Vec3f& position) {
  return Mat44f(x.x, x.y, x.z, 0, y.x, y.y, y.z, 0, z.x, z.y, z.z, 0, position.x, position.y, position.z, 1);
}

// The rest frame at `position` whose y points at `target`, z toward `zHint` (made perpendicular).
Mat44f restFrame(const Vec3f& position, const Vec3f& target, const Vec3d& zHint) {
  const Vec3d y = (toDouble(target) - toDouble(position)).normalized();
  const Vec3d z = (zHint - y * (zHint ^ y)).normalized();
  const Vec3d x = y % z;
  return frame(toFloat(x), toFloat(y), toFloat(z), position);
}

// The mirror image through X = 0: positions and y, z as polar vectors, x as an axial vector.
Vec3f mirrorPolar(const Vec3f& v) { return Vec3f(-v.x, v.y, v.z); }
Vec3f mirrorAxial(const Vec3f& v) { return Vec3f(v.x, -v.y, -v.z); }

std::string tipName(Side side, Finger finger) {
  return std::string(script::kSideNames[static_cast<int>(side)]) + "." +
         std::string(script::kFingerNames[static_cast<int>(finger)]) + ".TIP";
}

bool equalsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::toupper(static_cast<unsigned char>(a[i])) != std::toupper(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

// JOINT ... AXIS: x = the axis made perpendicular to the segment y, renormalised; z = x cross y.
void applyAxis(SkeletonJoint& joint, const Vec3f& axis) {
  const Vec3d y = toDouble(row(joint.restFrame, 1));
  Vec3d x = toDouble(axis);
  x -= y * (x ^ y);
  const double length = x.length();
  if (!(length >= 1e-3)) return;  // (nearly) along the segment: no flexion plane, keep the default
  x /= length;
  const Vec3d z = x % y;
  joint.restFrame = frame(toFloat(x), toFloat(y), toFloat(z), joint.restPosition);
}

}  // namespace

int Skeleton::find(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (equalsIgnoreCase(joints[i].name, name)) return static_cast<int>(i);
  return -1;
}

int Skeleton::jointOf(const script::JointRef& joint) const {
  const int index = script::jointIndex(joint);
  for (std::size_t i = 0; i < joints.size(); ++i)
    if (joints[i].scriptJoint == index) return static_cast<int>(i);
  return -1;
}

int Skeleton::tipOf(Side side, Finger finger) const {
  const int knuckle3 = jointOf(JointRef{side, JointKind::Knuckle3, finger});
  if (knuckle3 < 0) return -1;
  for (std::size_t i = static_cast<std::size_t>(knuckle3) + 1; i < joints.size(); ++i)
    if (joints[i].parent == knuckle3 && joints[i].scriptJoint < 0) return static_cast<int>(i);
  return -1;
}

int Skeleton::firstChild(int joint) const {
  if (joint < 0) return -1;
  for (std::size_t i = static_cast<std::size_t>(joint) + 1; i < joints.size(); ++i)
    if (joints[i].parent == joint) return static_cast<int>(i);
  return -1;
}

Skeleton buildDefaultSkeleton(const script::Program& program) {
  const std::optional<HandLayout> none[2];
  return buildSkeleton(program, none);
}

Skeleton buildSkeleton(const script::Program& program, const std::optional<HandLayout> (&hands)[2]) {
  // The right side first, in floats, so that the left is its exact mirror image.
  const std::array<SideJoint, kSideJoints> layout = rightSide();
  std::array<SkeletonJoint, kSideJoints> right{};
  for (std::size_t i = 0; i < layout.size(); ++i) {
    right[i].restPosition = toFloat(layout[i].position);
    right[i].radius = static_cast<float>(layout[i].radius);
  }
  for (std::size_t i = 0; i < layout.size(); ++i) {
    const SideJoint& joint = layout[i];
    if (joint.child < 0) continue;
    const Vec3f& target = right[static_cast<std::size_t>(joint.child)].restPosition;
    right[i].restFrame = restFrame(right[i].restPosition, target, joint.zHint);
    right[i].segmentLength = static_cast<float>((toDouble(target) - toDouble(right[i].restPosition)).length());
  }

  Skeleton skeleton;
  skeleton.joints.reserve(1 + 2 * kSideJoints);
  SkeletonJoint root;
  root.name = std::string(kRootName);
  skeleton.joints.push_back(root);  // identity frame at the origin

  for (Side side : {Side::Left, Side::Right}) {
    const int offset = static_cast<int>(skeleton.joints.size());
    for (std::size_t i = 0; i < layout.size(); ++i) {
      const SideJoint& source = layout[i];
      SkeletonJoint joint = right[i];
      joint.parent = source.parent < 0 ? 0 : offset + source.parent;
      if (source.tip) {
        joint.name = tipName(side, source.finger);
      } else {
        const JointRef ref{side, source.kind, source.finger};
        joint.name = script::jointName(ref);
        joint.scriptJoint = script::jointIndex(ref);
        for (int d = 0; d < script::kDofCount; ++d)
          if (script::hasDof(source.kind, static_cast<script::Dof>(d))) joint.dofs = static_cast<std::uint8_t>(joint.dofs | (1u << d));
      }
      joint.mirrored = side == Side::Left;
      if (side == Side::Left) {
        joint.restPosition = mirrorPolar(joint.restPosition);
        joint.restFrame = frame(mirrorAxial(row(joint.restFrame, 0)), mirrorPolar(row(joint.restFrame, 1)),
                                mirrorPolar(row(joint.restFrame, 2)), joint.restPosition);
      } else {
        joint.restFrame = frame(row(joint.restFrame, 0), row(joint.restFrame, 1), row(joint.restFrame, 2), joint.restPosition);
      }
      skeleton.joints.push_back(std::move(joint));
    }
  }

  // Hands given by layout: positions, then the frames the default builds, from them.
  for (int sideIndex = 0; sideIndex < 2; ++sideIndex) {
    if (!hands[sideIndex]) continue;
    const HandLayout& hand = *hands[sideIndex];
    const Side side = static_cast<Side>(sideIndex);
    auto at = [&](JointKind kind, Finger finger) -> SkeletonJoint& {
      return skeleton.joints[static_cast<std::size_t>(skeleton.jointOf(JointRef{side, kind, finger}))];
    };
    SkeletonJoint& wrist = at(JointKind::Wrist, Finger::Index);
    wrist.restPosition = hand.wrist;
    for (int f = 0; f < 5; ++f) {
      const Finger finger = static_cast<Finger>(f);
      for (int k = 0; k < 3; ++k) at(static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k), finger).restPosition = hand.knuckles[f][k];
      skeleton.joints[static_cast<std::size_t>(skeleton.tipOf(side, finger))].restPosition = hand.tips[f];
    }
    const Vec3d palmar = toDouble(hand.palmar), radial = toDouble(hand.radial);
    SkeletonJoint& elbow = at(JointKind::Elbow, Finger::Index);
    const Vec3d forward(0, 0, 1);
    elbow.restFrame = restFrame(elbow.restPosition, wrist.restPosition, forward);
    elbow.segmentLength = (wrist.restPosition - elbow.restPosition).length();
    const Vec3f middle = hand.knuckles[static_cast<int>(Finger::Middle)][0];
    wrist.restFrame = restFrame(wrist.restPosition, middle, palmar);
    wrist.segmentLength = (middle - wrist.restPosition).length();
    for (int f = 0; f < 5; ++f) {
      const Finger finger = static_cast<Finger>(f);
      // The side flexion curls toward: the pads, palmar; the thumb's pad faces the index (ulnar) and the palm.
      const Vec3d pad = finger == Finger::Thumb ? (radial * -1.0 + palmar * 0.5) : palmar;
      for (int k = 0; k < 3; ++k) {
        SkeletonJoint& joint = at(static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k), finger);
        const Vec3f child = k < 2 ? hand.knuckles[f][k + 1] : hand.tips[f];
        joint.restFrame = restFrame(joint.restPosition, child, pad);
        joint.segmentLength = (child - joint.restPosition).length();
      }
    }
  }

  // JOINT ... AXIS overrides, as written (in the actor's rest frame), on either side.
  if (program.joints.size() == static_cast<std::size_t>(script::kJointCount)) {
    for (SkeletonJoint& joint : skeleton.joints) {
      if (joint.scriptJoint < 0) continue;
      const script::JointSettings& settings = program.joint(script::jointAt(joint.scriptJoint));
      if (settings.axis) applyAxis(joint, *settings.axis);
    }
  }

  // Tips: their KNUCKLES3's axes (after any override) at their own position.
  for (SkeletonJoint& joint : skeleton.joints) {
    if (joint.scriptJoint >= 0 || joint.parent < 0) continue;
    const Mat44f& parent = skeleton.joints[static_cast<std::size_t>(joint.parent)].restFrame;
    joint.restFrame = frame(row(parent, 0), row(parent, 1), row(parent, 2), joint.restPosition);
  }
  return skeleton;
}

}  // namespace hf::skeleton
