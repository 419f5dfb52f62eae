#include "script/program.h"

#include "script/diagnostics.h"

#include <algorithm>

namespace hf::script {

JointSettings defaultJointSettings(const JointRef& joint) {
  JointSettings settings;
  settings.joint = joint;
  settings.name = jointName(joint);
  for (int d = 0; d < kDofCount; ++d) settings.limits[d] = defaultLimit(joint, static_cast<Dof>(d));
  settings.inflation = defaultInflation(joint);
  settings.rounding = kDefaultRounding;
  settings.muscle = defaultMuscle(joint.kind);
  settings.musclePeak = kDefaultMusclePeak;
  return settings;
}

std::vector<JointSettings> allDefaultJointSettings() {
  std::vector<JointSettings> joints;
  joints.reserve(kJointCount);
  for (int i = 0; i < kJointCount; ++i) joints.push_back(defaultJointSettings(jointAt(i)));
  return joints;
}

int Program::keyBefore(int key) const {
  int best = -1;
  for (const KeyTiming& timing : keyTimings)
    if (timing.key < key) best = std::max(best, timing.key);
  for (const Track& track : tracks)
    for (const ScalarKey& k : track.keys)
      if (k.key < key) best = std::max(best, k.key);
  return best;
}

int Program::findObject(std::string_view name) const {
  std::string upper = toUpper(name);
  for (std::size_t i = 0; i < objects.size(); ++i)
    if (toUpper(objects[i].name) == upper) return static_cast<int>(i);
  return -1;
}

}  // namespace hf::script
