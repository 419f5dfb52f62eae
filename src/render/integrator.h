// Internal to src/render (include render/renderer.h from outside the stage): the integrator, which
// renders a frame's tiles in parallel. renderFrameInto (renderer.cpp) checks the settings, makes
// the camera and lights ready and calls it for its packet width.
#pragma once

#include "render/camera.h"
#include "render/frame.h"
#include "render/lights.h"
#include "render/renderer.h"
#include "render/scene.h"

#include <atomic>
#include <span>

namespace hf::render {

// Renders every tile of `frame` (already sized, with the channels of settings.aovs) with TBB
// tasks, N = settings.packetWidth rays per packet (4, 8 or 16: the instantiations that exist).
// `viewAxis` is the camera's unit forward direction (the depth AOV's axis). `lens`: the thin lens
// and the shutter's camera steps and ray times, or null for a still pinhole. Stops early when
// `cancel` becomes true.
template <int N>
void renderTiles(Frame& frame, const Scene& scene, const RayGenerator& camera, const LensAndShutter* lens, std::span<const ShadingLight> lights, const Lighting& lighting,
                 const RenderSettings& settings, const Vec3f& viewAxis, const std::atomic<bool>* cancel);

}  // namespace hf::render
