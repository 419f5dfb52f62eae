// GRASP's posed hand and its digits (internal to src/grasp: autograsp.cpp): the hand at a
// keyframe with the digits' and the arm's angles as the solver sets them, its skin deformed as the
// renderer deforms it; each digit's skin by phalanx (digitsOf), which the closing measures.
#pragma once

#include "anim/pose.h"
#include "core/math.h"
#include "grasp/autograsp.h"
#include "jld/jld.h"
#include "script/program.h"
#include "script/joints.h"
#include "skeleton/skeleton.h"

#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace hf::grasp {

inline script::JointRef knuckle(script::Side side, script::Finger finger, int k) {
  return {side, static_cast<script::JointKind>(static_cast<int>(script::JointKind::Knuckle1) + k), finger};
}

// The hand at the keyframe with the digits' flexions and abductions as the closing sets them:
// forward kinematics, the JLD pose and deformation of the whole skin, then the shot's passes over it
// (GraspSkin), one thread: the skin the renderer draws, the same bits on every run.
class HandPoser {
 public:
  HandPoser(const skeleton::Skeleton& skeleton, const Mat44f& actor, const HandSurface& hand, const GraspSkin& skin, script::Side side,
            const anim::Pose& base)
      : skeleton_(skeleton), actor_(actor), hand_(hand), skin_(skin), side_(side), pose_(base), frames_(skeleton.size()), vertical_(skeleton.size()),
        jldPose_(jld::allocatePose(*hand.binding, true)), positions_(hand.binding->vertexCount()),
        scratch_(jld::JldDeformJob::scratchSize(*hand.binding)), volumeScratch_(skin.volumeRestore ? skin.volumeRestore->scratchSize() : 0) {}

  void setFlexion(script::Finger finger, int k, double degrees) { anim::angle(pose_[knuckle(side_, finger, k)], script::Dof::Flexion) = static_cast<float>(radians(degrees)); }
  double abduction(script::Finger finger) const { return anim::angle(pose_[knuckle(side_, finger, 0)], script::Dof::Abduction) * 180.0 / kPi; }
  void setAbduction(script::Finger finger, double degrees) { anim::angle(pose_[knuckle(side_, finger, 0)], script::Dof::Abduction) = static_cast<float>(radians(degrees)); }
  void setPivot(script::Finger finger, double degrees) { anim::angle(pose_[knuckle(side_, finger, 0)], script::Dof::Pivot) = static_cast<float>(radians(degrees)); }
  double pivot(script::Finger finger) const { return anim::angle(pose_[knuckle(side_, finger, 0)], script::Dof::Pivot) * 180.0 / kPi; }
  // The arm's seven REACH angles (degrees, kReachAngles order).
  void setArm(const std::array<double, 7>& degrees) {
    for (std::size_t a = 0; a < degrees.size(); ++a) {
      const script::ReachAngle& angle = script::kReachAngles[a];
      anim::angle(pose_[script::JointRef{side_, angle.joint, script::Finger::Index}], angle.dof) = static_cast<float>(radians(degrees[a]));
    }
  }
  std::array<double, 7> arm() const {
    std::array<double, 7> degrees{};
    for (std::size_t a = 0; a < degrees.size(); ++a) {
      const script::ReachAngle& angle = script::kReachAngles[a];
      degrees[a] = anim::angle(pose_[script::JointRef{side_, angle.joint, script::Finger::Index}], angle.dof) * 180.0 / kPi;
    }
    return degrees;
  }

  // Poses the skeleton and deforms the skin; vertex() reads it.
  void update();
  const Vec3f& vertex(std::uint32_t v) const { return positions_[v]; }
  std::span<const Vec3f> positions() const { return positions_; }
  std::span<const Mat44f> frames() const { return frames_; }

 private:
  const skeleton::Skeleton& skeleton_;
  Mat44f actor_;
  const HandSurface& hand_;
  const GraspSkin& skin_;
  script::Side side_;
  anim::Pose pose_;
  std::vector<Mat44f> frames_;
  std::vector<float> vertical_;
  jld::JldPose jldPose_;
  std::vector<Vec3f> positions_;
  std::vector<float> scratch_, volumeScratch_;
};

inline constexpr int kDigits = 5;

// One digit's closing: its phalanges' skin (the vertices whose own segment is the phalanx: for the
// thumb the metacarpal, then its two phalanges), its ratios and limits.
struct Digit {
  script::Finger finger = script::Finger::Index;
  std::array<std::vector<std::uint32_t>, 3> phalanx;
  // Per phalanx its skin triangles (all three corners on the phalanx), as positions into
  // phalanx[k]: their centres and edges' midpoints are looked at too, where a corner is near, since
  // an object's edge can press into a facet between its corners.
  std::array<std::vector<std::array<std::uint32_t, 3>>, 3> triangles;
  // Per phalanx the skin's triangles with any corner on it (those it shares with its neighbours
  // too): `surface` the skin vertices they use, `surfaceIndices` three per triangle into `surface`.
  // The stop test measures these triangles against the object's surface, as the acceptance measures
  // the skin (surfaceInside), so that an object's edge or corner pressed into a facet between its
  // corners is seen.
  std::array<std::vector<std::uint32_t>, 3> surface;
  std::array<std::vector<std::uint32_t>, 3> surfaceIndices;
  std::array<double, 3> ratio{}, limit{};
};

// The digits' skin: per digit and phalanx the vertices whose own (first) influence is its segment.
std::array<Digit, kDigits> digitsOf(const skeleton::Skeleton& skeleton, const HandSurface& hand, std::span<const std::uint32_t> indices, script::Side side,
                                    const script::Program& program);

}  // namespace hf::grasp
