#include "grasp/obstacles.h"

#include "grasp/intersection.h"
#include "script/joints.h"

#include <algorithm>

namespace hf::grasp {

Obstacles sceneObstacles(const script::Program& program, std::span<const mesh::Model> objects, std::span<const ObjectMotion> motions,
                         const skeleton::Skeleton& skeleton, std::span<const Mat44f> frames, double time, int grasped, script::Side side,
                         const Imath::Box3f& near, float reach, mesh::EmbreeDevice& device) {
  Obstacles out;
  Imath::Box3f around = near;
  around.min -= Vec3f(reach), around.max += Vec3f(reach);
  for (std::size_t o = 0; o < objects.size() && o < motions.size(); ++o) {
    if (static_cast<int>(o) == grasped || objects[o].meshes.empty()) continue;
    const bool heldHere = std::any_of(motions[o].holds.begin(), motions[o].holds.end(), [&](const Hold& h) {
      const int joint = skeleton.joints[static_cast<std::size_t>(h.joint)].scriptJoint;
      return h.start <= time && time <= h.stop && joint >= 0 && script::jointAt(joint).side == side;
    });
    if (heldHere) continue;
    Solid solid = makeSolid(objects[o], objectToWorldAt(motions[o], time, frames));
    if (!solid.bounds.intersects(around)) continue;
    out.owned.push_back(std::make_unique<SurfaceIndex>(device, std::move(solid.positions), std::move(solid.indices)));
    out.surfaces.push_back(out.owned.back().get());
    out.names.push_back(program.objects[o].name);
  }
  return out;
}

}  // namespace hf::grasp
