#include "app/commands.h"
#include "model/procedural_hand.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <cstdio>

namespace hf::app {

int runLandmarks(const LandmarksOptions& options) {
  if (!(options.detailMillimetres >= 0.5 && options.detailMillimetres <= 20)) {
    std::fprintf(stderr, "handfactory: error: --detail must be the cell size in millimetres, from 0.5 to 20, got %g\n",
                 options.detailMillimetres);
    return kExitUsage;
  }
  script::Side side = options.side == "LEFT" ? script::Side::Left : script::Side::Right;
  script::Program defaults;  // no JOINT overrides: the default hand's rest pose
  skeleton::Skeleton skeleton = skeleton::buildDefaultSkeleton(defaults);
  // Exactly as a script's `HAND side DEFAULT DETAIL mm` (script::HandDecl, app/shot.cpp), so the
  // numbers are the ones that script's AUTO_* commands see.
  const float detail = static_cast<float>(options.detailMillimetres);
  model::HandModelOptions modelOptions;
  modelOptions.cellSize = detail * 0.001f;
  model::HandModel hand = model::buildDefaultHand(skeleton, side, modelOptions);
  std::printf("# the default %s hand (HAND %s DEFAULT DETAIL %g): %zu vertices, %zu triangles\n", options.side.c_str(),
              options.side.c_str(), static_cast<double>(detail), hand.skin.positions.size(), hand.skin.triangleCount());
  std::printf("# landmark            vertex   x, y, z (metres, rest pose, actor space)\n");
  for (const model::Landmark& landmark : hand.landmarks) {
    const Vec3f& p = hand.skin.positions[landmark.vertex];
    std::printf("%-20s %7u   %.4f %.4f %.4f\n", landmark.name.c_str(), landmark.vertex, p.x, p.y, p.z);
  }
  return kExitOk;
}

}  // namespace hf::app
