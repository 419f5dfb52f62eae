#include "hand/landmarks.h"

#include <algorithm>
#include <array>
#include <cstddef>
#include <limits>
#include <stdexcept>

namespace hf::hand {
namespace {

using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

constexpr double kPadAlong = 0.5;   // PAD1..3: the segment's middle
constexpr double kSideAlong = 0.85; // RADIAL / ULNAR: near the fingertip's end, where a finger
                                    // touches with its side (the little finger round an apple)
constexpr double kPalmAlong = 0.55; // PALM_CENTER / BACK_CENTER: from the wrist toward the MCPs

Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }

// A segment of the side's arm and hand: from a joint to one of its children.
struct Bone {
  int proximal, distal;  // skeleton joints
  Vec3d a, b;            // their rest positions
};

double distanceToBone(const Vec3d& p, const Bone& bone) {
  const Vec3d ab = bone.b - bone.a;
  const double length2 = ab ^ ab;
  const double t = length2 > 0 ? std::clamp(((p - bone.a) ^ ab) / length2, 0.0, 1.0) : 0.0;
  return (p - (bone.a + ab * t)).length();
}

// A landmark's aim: the ray and the bones whose vertices may take it.
struct Aim {
  Vec3d origin, direction;  // direction: unit
  std::vector<int> bones;   // indices into the bone list
  std::vector<int> finger;  // when no vertex of `bones` is ahead (a coarse DETAIL can leave a
                            // phalanx without skin of its own): its finger's bones; empty: any
};

class Placer {
 public:
  Placer(const skeleton::Skeleton& skeleton, Side side) : skeleton_(skeleton), side_(side) {
    const std::string prefix = std::string(script::kSideNames[static_cast<int>(side)]) + ".";
    for (std::size_t j = 1; j < skeleton.size(); ++j) {
      const skeleton::SkeletonJoint& joint = skeleton.joints[j];
      if (joint.parent <= 0 || joint.name.rfind(prefix, 0) != 0) continue;
      bones_.push_back({joint.parent, static_cast<int>(j), position(joint.parent), position(static_cast<int>(j))});
    }
  }

  int joint(JointKind kind, Finger finger = Finger::Index) const {
    const int index = skeleton_.jointOf(JointRef{side_, kind, finger});
    if (index < 0) throw std::invalid_argument("placeLandmarks: the skeleton lacks " + script::jointName(JointRef{side_, kind, finger}));
    return index;
  }
  int tip(Finger finger) const {
    const int index = skeleton_.tipOf(side_, finger);
    if (index < 0)
      throw std::invalid_argument("placeLandmarks: the skeleton lacks " + std::string(script::kSideNames[static_cast<int>(side_)]) + "." +
                                  std::string(script::kFingerNames[static_cast<std::size_t>(finger)]) + ".TIP");
    return index;
  }
  Vec3d position(int joint) const { return toDouble(skeleton_.joints[static_cast<std::size_t>(joint)].restPosition); }
  // Row `axis` of the joint's rest frame: 0 x (flexion axis), 1 y (along), 2 z (palmar / pad side).
  Vec3d axis(int joint, int axis) const {
    const Mat44f& f = skeleton_.joints[static_cast<std::size_t>(joint)].restFrame;
    return Vec3d(f[axis][0], f[axis][1], f[axis][2]).normalized();
  }
  // The bone from `proximal` to `distal`, or -1.
  int bone(int proximal, int distal) const {
    for (std::size_t b = 0; b < bones_.size(); ++b)
      if (bones_[b].proximal == proximal && bones_[b].distal == distal) return static_cast<int>(b);
    return -1;
  }
  const std::vector<Bone>& bones() const { return bones_; }
  Side side() const { return side_; }

 private:
  const skeleton::Skeleton& skeleton_;
  Side side_;
  std::vector<Bone> bones_;
};

// The rays, in landmarkNames() order.
std::vector<Aim> aims(const Placer& placer) {
  std::vector<Aim> out;
  auto only = [](int b) { return b >= 0 ? std::vector<int>{b} : std::vector<int>{}; };
  const int wrist = placer.joint(JointKind::Wrist);
  for (int f = 0; f < 5; ++f) {
    const auto finger = static_cast<Finger>(f);
    const std::array<int, 4> chain = {placer.joint(JointKind::Knuckle1, finger), placer.joint(JointKind::Knuckle2, finger),
                                      placer.joint(JointKind::Knuckle3, finger), placer.tip(finger)};
    std::vector<int> fingerBones;  // its metacarpal (the thumb: the carpal span) and phalanges
    for (int b : {placer.bone(wrist, chain[0]), placer.bone(chain[0], chain[1]), placer.bone(chain[1], chain[2]), placer.bone(chain[2], chain[3])})
      if (b >= 0) fingerBones.push_back(b);
    const std::size_t first = out.size();
    // The segment leaving chain[k], its point `along` of the way, toward the frame's palmar z.
    auto pad = [&](int k, double along) {
      const Vec3d a = placer.position(chain[static_cast<std::size_t>(k)]), b = placer.position(chain[static_cast<std::size_t>(k) + 1]);
      return Aim{a + (b - a) * along, placer.axis(chain[static_cast<std::size_t>(k)], 2),
                 only(placer.bone(chain[static_cast<std::size_t>(k)], chain[static_cast<std::size_t>(k) + 1]))};
    };
    // TIP: from the last phalanx's middle along its axis: the end of the finger, the part a
    // reaching finger leads with (its pad is PAD3).
    {
      Aim tip = pad(2, kPadAlong);
      tip.direction = (placer.position(chain[3]) - placer.position(chain[2])).normalized();
      out.push_back(tip);
    }
    for (int k = 0; k < 3; ++k) out.push_back(pad(k, kPadAlong));   // PAD1..3
    for (int k = 0; k < 3; ++k) {                                   // KNUCKLE1..3: the joint, dorsal
      const int j = chain[static_cast<std::size_t>(k)];
      const int parent = k == 0 ? wrist : chain[static_cast<std::size_t>(k) - 1];
      Aim aim{placer.position(j), placer.axis(j, 2) * -1.0, {}};
      for (int b : {placer.bone(parent, j), placer.bone(j, chain[static_cast<std::size_t>(k) + 1])})
        if (b >= 0) aim.bones.push_back(b);
      out.push_back(aim);
    }
    {
      // RADIAL / ULNAR: the sides of the fingertip, across the flexion axis x (radial on the
      // right hand; LEFT's x, an axial vector, points ulnar: mirrored here).
      const Vec3d radial = placer.axis(chain[2], 0) * (placer.side() == Side::Right ? 1.0 : -1.0);
      Aim side = pad(2, kSideAlong);
      side.direction = radial;
      out.push_back(side);
      side.direction = radial * -1.0;
      out.push_back(side);
    }
    for (std::size_t i = first; i < out.size(); ++i) out[i].finger = fingerBones;
  }
  // The palm: its middle, on the four finger metacarpals (the thumb's carpal span is the thenar).
  std::vector<int> palm;
  Vec3d mcps(0, 0, 0);
  for (Finger finger : {Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky}) {
    const int k1 = placer.joint(JointKind::Knuckle1, finger);
    mcps += placer.position(k1) * 0.25;
    if (const int b = placer.bone(wrist, k1); b >= 0) palm.push_back(b);
  }
  const Vec3d wristAt = placer.position(wrist), palmar = placer.axis(wrist, 2);
  const Vec3d palmMiddle = wristAt + (mcps - wristAt) * kPalmAlong;
  out.push_back({palmMiddle, palmar, palm});         // PALM_CENTER
  out.push_back({palmMiddle, palmar * -1.0, palm});  // BACK_CENTER
  // The wrist: on the forearm and the palm's segments.
  std::vector<int> wristBones = palm;
  if (const int b = placer.bone(placer.joint(JointKind::Elbow), wrist); b >= 0) wristBones.push_back(b);
  if (const int b = placer.bone(wrist, placer.joint(JointKind::Knuckle1, Finger::Thumb)); b >= 0) wristBones.push_back(b);
  out.push_back({wristAt, palmar * -1.0, wristBones});  // WRIST_TOP
  out.push_back({wristAt, palmar, wristBones});         // WRIST_BOTTOM
  return out;
}

}  // namespace

std::vector<std::string> landmarkNames() {
  std::vector<std::string> names;
  for (std::string_view finger : script::kFingerNames)
    for (const char* suffix : {"_TIP", "_PAD1", "_PAD2", "_PAD3", "_KNUCKLE1", "_KNUCKLE2", "_KNUCKLE3", "_RADIAL", "_ULNAR"}) names.push_back(std::string(finger) + suffix);
  for (const char* name : {"PALM_CENTER", "BACK_CENTER", "WRIST_TOP", "WRIST_BOTTOM"}) names.emplace_back(name);
  return names;
}

std::vector<Landmark> placeLandmarks(const mesh::TriangleMesh& skin, const skeleton::Skeleton& skeleton, script::Side side) {
  const Placer placer(skeleton, side);
  const std::vector<Aim> rays = aims(placer);
  const std::vector<std::string> names = landmarkNames();
  if (skin.positions.empty()) return {};
  // Each vertex's segment: the nearest (ties: the first), as the coverings assign them.
  const std::vector<Bone>& bones = placer.bones();
  std::vector<int> boneOf(skin.positions.size(), -1);
  for (std::size_t v = 0; v < skin.positions.size(); ++v) {
    const Vec3d p = toDouble(skin.positions[v]);
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t b = 0; b < bones.size(); ++b) {
      const double d = distanceToBone(p, bones[b]);
      if (d < nearest) {
        nearest = d;
        boneOf[v] = static_cast<int>(b);
      }
    }
  }
  std::vector<Landmark> out;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Aim& aim = rays[i];
    // The vertex nearest the ray's line, ahead of its origin, on the aim's bones; failing that
    // on its finger's (or the finger's furthest that way), failing that on any.
    auto nearestTo = [&](const std::vector<int>* on) {
      long best = -1;
      double bestDistance = std::numeric_limits<double>::infinity();
      for (std::size_t v = 0; v < skin.positions.size(); ++v) {
        if (on && std::find(on->begin(), on->end(), boneOf[v]) == on->end()) continue;
        const Vec3d d = toDouble(skin.positions[v]) - aim.origin;
        const double ahead = d ^ aim.direction;
        if (ahead <= 0) continue;
        const double off = (d - aim.direction * ahead).length2();
        if (off < bestDistance) {  // strict: ties keep the lowest index
          bestDistance = off;
          best = static_cast<long>(v);
        }
      }
      return best;
    };
    // The finger's vertex furthest in the aim's direction: a finger whose end the cells lost has
    // its TIP at the end of what is left.
    auto furthest = [&](const std::vector<int>& on) {
      long best = -1;
      double most = -std::numeric_limits<double>::infinity();
      for (std::size_t v = 0; v < skin.positions.size(); ++v) {
        if (std::find(on.begin(), on.end(), boneOf[v]) == on.end()) continue;
        const double ahead = (toDouble(skin.positions[v]) - aim.origin) ^ aim.direction;
        if (ahead > most) {
          most = ahead;
          best = static_cast<long>(v);
        }
      }
      return best;
    };
    long vertex = nearestTo(&aim.bones);
    if (vertex < 0 && !aim.finger.empty()) vertex = nearestTo(&aim.finger);
    if (vertex < 0 && !aim.finger.empty()) vertex = furthest(aim.finger);
    if (vertex < 0) vertex = nearestTo(nullptr);
    if (vertex < 0) vertex = 0;  // no vertex ahead at all: a degenerate skin
    out.push_back({names[i], static_cast<std::uint32_t>(vertex)});
  }
  return out;
}

long findLandmark(std::span<const Landmark> landmarks, std::string_view name) {
  for (const Landmark& l : landmarks)
    if (l.name == name) return static_cast<long>(l.vertex);
  return -1;
}

}  // namespace hf::hand
