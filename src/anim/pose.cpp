#include "anim/pose.h"

#include <cstddef>
#include <numbers>

namespace hf::anim {

void samplePose(const script::Program& program, const Timeline& timeline, double time, Pose& out) {
  out = Pose{};
  const std::size_t count = program.joints.size() < out.joints.size() ? program.joints.size() : out.joints.size();
  for (std::size_t i = 0; i < count; ++i) {
    const script::JointSettings& settings = program.joints[i];
    JointAngles& angles = out.joints[static_cast<std::size_t>(script::jointIndex(settings.joint))];
    for (int d = 0; d < script::kDofCount; ++d) {
      const int track = settings.tracks[d];
      if (track < 0 || static_cast<std::size_t>(track) >= program.tracks.size()) continue;
      const double value = timeline.evaluate(program.tracks[static_cast<std::size_t>(track)], time);
      angle(angles, static_cast<script::Dof>(d)) = static_cast<float>(value * (std::numbers::pi / 180.0));
    }
  }
}

}  // namespace hf::anim
