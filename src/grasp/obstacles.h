// The rest of the scene a grasping hand closes among (GRASP, autograsp.cpp): the objects near the
// grasped one that the digits and the approach to contact stop on, without contact or quality.
#pragma once

#include "core/math.h"
#include "grasp/attachment.h"
#include "grasp/penetration.h"
#include "mesh/embree_device.h"
#include "mesh/mesh.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace hf::grasp {

struct Obstacles {
  std::vector<std::unique_ptr<SurfaceIndex>> owned;  // their surfaces, placed in the world
  std::vector<const SurfaceIndex*> surfaces;         // the same, for the searches (may be empty)
  std::vector<std::string> names;                    // their OBJECT names, in the same order
};

// Every object of `objects` (Program::objects order, `motions` planned for them) but `grasped`
// whose world bounds at `time` come within `reach` metres of `near`, and which no joint of `side`
// holds at `time` (an object held by the grasping hand moves with it). `frames`: the joints' world
// frames at `time`. Objects that failed to load (no meshes) are left out.
Obstacles sceneObstacles(const script::Program& program, std::span<const mesh::Model> objects, std::span<const ObjectMotion> motions,
                         const skeleton::Skeleton& skeleton, std::span<const Mat44f> frames, double time, int grasped, script::Side side,
                         const Imath::Box3f& near, float reach, mesh::EmbreeDevice& device);

}  // namespace hf::grasp
