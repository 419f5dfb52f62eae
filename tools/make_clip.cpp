// make_clip: writes the committed animation clip scenes/clips/right_wave.glb, byte for byte the same
// on every run: the node tree of the generic WebXR hand (scenes/webxr-generic-hand/right.glb, MIT,
// Amazon 2019) without its mesh, and one animation "wave" of 2 seconds, keyed every 1/12 s with
// LINEAR rotation and translation channels: the wrist waves side to side twice while the fingers
// curl into a loose fist and open again in a ripple from the index to the pinky, the thumb
// following. The channels are made from the paper's angles through forward kinematics and the
// hand's rig (tools/clip_glb.h), so importing it gives those angles back (scripts/clip_hand.hf).
// Run from the source tree:
//   build/make_clip scenes/webxr-generic-hand/right.glb scenes/clips/right_wave.glb
#include "clip_glb.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace {

using hf::script::Finger;
using hf::script::JointKind;
using hf::script::JointRef;
using hf::script::Side;

constexpr double kPi = std::numbers::pi;
float radians(double degrees) { return static_cast<float>(degrees * kPi / 180.0); }

// The pose at time t (seconds, 0 to 2).
hf::anim::Pose waveAt(double t) {
  hf::anim::Pose pose;
  hf::anim::JointAngles& wrist = pose[JointRef{Side::Right, JointKind::Wrist, Finger::Index}];
  wrist.abduction = radians(22 * std::sin(2 * kPi * t));
  wrist.flexion = radians(-12 + 8 * std::sin(kPi * t));
  for (int f = 0; f < 5; ++f) {
    // The curl rises and falls once over the clip, each finger a little after the one before.
    const double phase = std::clamp((t - 0.12 * f) / (2.0 - 0.12 * 4), 0.0, 1.0);
    const double curl = 0.5 - 0.5 * std::cos(2 * kPi * phase);
    const auto finger = static_cast<Finger>(f);
    hf::anim::JointAngles& k1 = pose[JointRef{Side::Right, JointKind::Knuckle1, finger}];
    hf::anim::JointAngles& k2 = pose[JointRef{Side::Right, JointKind::Knuckle2, finger}];
    hf::anim::JointAngles& k3 = pose[JointRef{Side::Right, JointKind::Knuckle3, finger}];
    if (f == 0) {
      k1.flexion = radians(18 * curl);
      k1.abduction = radians(8 * curl);
      k2.flexion = radians(30 * curl);
      k3.flexion = radians(35 * curl);
    } else {
      k1.flexion = radians(72 * curl);
      k1.abduction = radians((1 - curl) * (4.0 * f - 8));  // fanned open: the index radial, the pinky ulnar
      k2.flexion = radians(88 * curl);
      k3.flexion = radians(50 * curl);
    }
  }
  return pose;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_clip scenes/webxr-generic-hand/right.glb scenes/clips/right_wave.glb\n");
    return 2;
  }
  try {
    const hf::clip_glb::Rig rig = hf::clip_glb::makeRig(argv[1], Side::Right);
    hf::clip_glb::Clip clip{"wave", {}};
    for (int k = 0; k <= 24; ++k) clip.keys.push_back({k / 12.0, waveAt(k / 12.0)});
    hf::clip_glb::writeClip(argv[1], argv[2], rig, {clip}, false);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_clip: %s\n", e.what());
    return 1;
  }
  return 0;
}
