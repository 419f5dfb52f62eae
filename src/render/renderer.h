// The integrator: primary rays, direct light with hard shadows, a constant ambient term.
#pragma once

#include "core/math.h"
#include "render/frame.h"
#include "render/scene.h"

#include <atomic>
#include <cstdint>
#include <span>

namespace hf::render {

// A pinhole camera. fovDegrees is the vertical field of view; the image aspect sets the horizontal.
struct Camera {
  Vec3f eye{0, 1.2f, 3.5f};
  Vec3f lookAt{0, 0.3f, 0};
  Vec3f up{0, 1, 0};
  float fovDegrees = 40;
};

enum class LightType { Point, Directional };

struct Light {
  LightType type = LightType::Point;
  Vec3f position{0, 0, 0};        // Point: world position
  Vec3f direction{0, -1, 0};      // Directional: unit direction the light travels in
  Color3f intensity{1, 1, 1};     // colour x intensity; a point light's falls off as 1/d^2
};

// What a frame shows. Wireframe draws every triangle edge, about one pixel wide, over the shading.
enum class View { Shaded, Wireframe };

struct RenderSettings {
  int width = 320;
  int height = 240;
  int samples = 16;               // per pixel, stratified over a grid of ceil(sqrt(n)) columns
  std::uint32_t frameSeed = 0;    // the frame number: sampling is a hash of (pixel, sample, frame)
  Color3f background{0, 0, 0};    // shown where no surface is hit (alpha 0 there)
  Color3f ambient{0.05f, 0.05f, 0.05f};
  int packetWidth = 16;           // rays per Embree packet: 4, 8 or 16 (16 measures fastest here)
  View view = View::Shaded;
};

// Channels of every rendered frame, in order.
inline constexpr const char* kFrameChannels[] = {"R", "G", "B", "A", "Z"};

// Renders one frame with TBB tasks over 16x16 tiles. Every pixel depends only on the scene and
// its own (pixel, sample, frame) hash, so the image is bit-identical for any thread count.
// If `cancel` becomes true the remaining tiles are skipped and the returned frame is incomplete:
// callers must check the flag and discard it. Throws RenderError on bad settings.
Frame renderFrame(const Scene& scene, const Camera& camera, std::span<const Light> lights, const RenderSettings& settings,
                  const std::atomic<bool>* cancel = nullptr);

// Same, into a caller-owned frame (reused across frames of a sequence to avoid reallocation).
void renderFrameInto(Frame& frame, const Scene& scene, const Camera& camera, std::span<const Light> lights,
                     const RenderSettings& settings, const std::atomic<bool>* cancel = nullptr);

// The deterministic sample hash (exposed for tests): a well-mixed 32-bit value of four integers.
std::uint32_t sampleHash(std::uint32_t x, std::uint32_t y, std::uint32_t sample, std::uint32_t frame);

}  // namespace hf::render
