#include "app/commands.h"
#include "model/procedural_hand.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <cstdio>

namespace hf::app {

int runLandmarks(const LandmarksOptions& options) {
  script::Side side = options.side == "LEFT" ? script::Side::Left : script::Side::Right;
  script::Program defaults;  // no JOINT overrides: the default hand's rest pose
  skeleton::Skeleton skeleton = skeleton::buildDefaultSkeleton(defaults);
  model::HandModel hand = model::buildDefaultHand(skeleton, side);
  std::printf("# the default %s hand (HAND %s DEFAULT): %zu vertices, %zu triangles\n", options.side.c_str(), options.side.c_str(),
              hand.skin.positions.size(), hand.skin.triangleCount());
  std::printf("# landmark            vertex   x, y, z (metres, rest pose, actor space)\n");
  for (const model::Landmark& landmark : hand.landmarks) {
    const Vec3f& p = hand.skin.positions[landmark.vertex];
    std::printf("%-20s %7u   %.4f %.4f %.4f\n", landmark.name.c_str(), landmark.vertex, p.x, p.y, p.z);
  }
  return kExitOk;
}

}  // namespace hf::app
