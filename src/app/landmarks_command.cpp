#include "app/commands.h"
#include "shot/shot.h"
#include "hand/procedural_hand.h"
#include "mesh/embree_device.h"
#include "script/resolve.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <cstdio>
#include <memory>
#include <string>

namespace hf::app {

namespace {

// --script: the script's hand of that side (the default hand or a glTF hand: both have every
// landmark, hand/landmarks.h), posed at the frame.
int landmarksAtFrame(const LandmarksOptions& options) {
  const std::unique_ptr<shot::LoadedShot> loaded = shot::loadShot(options.script, options.limits);
  const std::string messages = loaded->diagnostics.format(loaded->sources);
  if (!messages.empty()) std::fputs(messages.c_str(), stderr);
  if (loaded->diagnostics.hasErrors()) return kExitFailure;
  shot::Shot* shot = loaded->shot.get();
  const script::Side side = options.side == "LEFT" ? script::Side::Left : script::Side::Right;
  const int frame = options.frame >= 0 ? options.frame : shot->timeline().frameRange().first;
  shot->prepareFrame(frame);
  for (const shot::Shot::HandView& hand : shot->hands()) {
    if (hand.side != side) continue;
    std::printf("# the %s hand of %s at frame %d (%.6g s): %zu vertices\n", options.side.c_str(), options.script.c_str(), frame,
                frame / shot->timeline().fps(), hand.positions.size());
    std::printf("# landmark            vertex   x, y, z (metres, world)\n");
    for (const hand::Landmark& landmark : hand.model->landmarks) {
      const Vec3f& p = hand.positions[landmark.vertex];
      std::printf("%-20s %7u   %.4f %.4f %.4f\n", landmark.name.c_str(), landmark.vertex, p.x, p.y, p.z);
    }
    return kExitOk;
  }
  std::fprintf(stderr, "handfactory: error: %s declares no %s hand\n", options.script.c_str(), options.side.c_str());
  return kExitFailure;
}

}  // namespace

int runLandmarks(const LandmarksOptions& options) {
  if (!options.script.empty()) return landmarksAtFrame(options);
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
  hand::HandModelOptions modelOptions;
  modelOptions.cellSize = detail * 0.001f;
  hand::HandModel hand = hand::buildDefaultHand(skeleton, side, modelOptions);
  std::printf("# the default %s hand (HAND %s DEFAULT DETAIL %g): %zu vertices, %zu triangles\n", options.side.c_str(),
              options.side.c_str(), static_cast<double>(detail), hand.skin.positions.size(), hand.skin.triangleCount());
  std::printf("# landmark            vertex   x, y, z (metres, rest pose, actor space)\n");
  for (const hand::Landmark& landmark : hand.landmarks) {
    const Vec3f& p = hand.skin.positions[landmark.vertex];
    std::printf("%-20s %7u   %.4f %.4f %.4f\n", landmark.name.c_str(), landmark.vertex, p.x, p.y, p.z);
  }
  return kExitOk;
}

}  // namespace hf::app
