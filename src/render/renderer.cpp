// The render stage's entry: checks a frame's settings, makes the camera and the lights ready, sizes
// the frame and hands it to the integrator (integrator.cpp) for the chosen packet width.
#include "render/renderer.h"

#include "render/camera.h"
#include "render/integrator.h"
#include "render/lights.h"
#include "render/sampling.h"

#include <cmath>

namespace hf::render {

std::vector<std::string> frameChannels(unsigned aovs) {
  std::vector<std::string> names = {"R", "G", "B", "A"};
  if (aovs & kAovDepth) names.push_back("Z");
  if (aovs & kAovNormal) names.insert(names.end(), {"N.x", "N.y", "N.z"});
  if (aovs & kAovPosition) names.insert(names.end(), {"P.x", "P.y", "P.z"});
  if (aovs & kAovAlbedo) names.insert(names.end(), {"albedo.R", "albedo.G", "albedo.B"});
  if (aovs & kAovId) names.push_back("id");
  if (aovs & kAovCryptomatte) {
    const std::vector<std::string> crypto = cryptomatteChannels();
    names.insert(names.end(), crypto.begin(), crypto.end());
  }
  return names;
}

namespace {
// Why `camera`'s lens cannot render, or nullopt.
std::optional<std::string> lensProblem(const Camera& camera) {
  if (camera.focalLengthMm > 0) {
    if (!std::isfinite(camera.focalLengthMm)) return "camera focal length must be finite";
    if (!(camera.filmBackMm.x > 0 && camera.filmBackMm.y > 0 && std::isfinite(camera.filmBackMm.x) && std::isfinite(camera.filmBackMm.y)))
      return "camera film back must be positive";
  } else if (!(camera.fovDegrees > 0 && camera.fovDegrees < 180)) {
    return "camera field of view must be in (0, 180) degrees";
  }
  if (!std::isfinite(camera.fStop) || !std::isfinite(camera.focusDistance)) return "camera f-stop and focus distance must be finite";
  return std::nullopt;
}
}  // namespace

void renderFrameInto(Frame& frame, const Scene& scene, std::span<const Camera> cameraSteps, const Lighting& lighting,
                     const RenderSettings& settings, const std::atomic<bool>* cancel) {
  if (settings.width < 1 || settings.height < 1) throw RenderError("image size must be at least 1x1");
  if (settings.samples < 1) throw RenderError("samples per pixel must be at least 1");
  if (settings.aovs & ~static_cast<unsigned>(kAovAll | kAovCryptomatte)) throw RenderError("unknown AOV bits");
  if (cameraSteps.empty()) throw RenderError("a frame needs a camera");
  for (const Camera& camera : cameraSteps)
    if (std::optional<std::string> problem = lensProblem(camera)) throw RenderError(*problem);
  if (!(lighting.occlusionRadius >= 0) || !std::isfinite(lighting.occlusionRadius)) throw RenderError("the occlusion radius must be a finite number >= 0");
  if (lighting.occlusionSamples < 1 || lighting.occlusionSamples > 64) throw RenderError("occlusion samples must be 1 to 64");
  const Camera& camera = cameraSteps.front();
  RayGenerator generator(camera, settings.width, settings.height);
  // A lens or motion: the rays' second pass (applyLensAndShutter); a still pinhole keeps the one pass.
  LensAndShutter lens;
  lens.lensRadius = lensRadius(camera, settings.width, settings.height);
  lens.focusDistance = focusDistance(camera);
  lens.timed = cameraSteps.size() > 1 || scene.timeSteps() > 1;
  lens.samples = settings.samples;
  lens.frameSeed = settings.frameSeed;
  const bool lensOrMotion = lens.lensRadius > 0 || lens.timed;
  if (lensOrMotion)
    for (const Camera& step : cameraSteps) lens.steps.emplace_back(step, settings.width, settings.height);
  std::vector<ShadingLight> shadingLights;
  for (std::size_t i = 0; i < lighting.lights.size(); ++i) shadingLights.push_back(shadingLight(lighting.lights[i], i));
  frame.width = settings.width;
  frame.height = settings.height;
  frame.channelNames = frameChannels(settings.aovs);
  frame.pixels.resize(static_cast<std::size_t>(settings.width) * settings.height * frame.channelCount());
  Vec3f viewAxis = generator.forward;
  const LensAndShutter* extra = lensOrMotion ? &lens : nullptr;
  switch (settings.packetWidth) {
    case 4: renderTiles<4>(frame, scene, generator, extra, shadingLights, lighting, settings, viewAxis, cancel); break;
    case 8: renderTiles<8>(frame, scene, generator, extra, shadingLights, lighting, settings, viewAxis, cancel); break;
    case 16: renderTiles<16>(frame, scene, generator, extra, shadingLights, lighting, settings, viewAxis, cancel); break;
    default: throw RenderError("packet width must be 4, 8 or 16");
  }
}

void renderFrameInto(Frame& frame, const Scene& scene, const Camera& camera, const Lighting& lighting, const RenderSettings& settings,
                     const std::atomic<bool>* cancel) {
  renderFrameInto(frame, scene, std::span<const Camera>(&camera, 1), lighting, settings, cancel);
}

Frame renderFrame(const Scene& scene, const Camera& camera, const Lighting& lighting, const RenderSettings& settings,
                  const std::atomic<bool>* cancel) {
  Frame frame;
  renderFrameInto(frame, scene, camera, lighting, settings, cancel);
  return frame;
}

std::uint32_t sampleHash(std::uint32_t x, std::uint32_t y, std::uint32_t sample, std::uint32_t frame) {
  return inlineSampleHash(x, y, sample, frame);
}

}  // namespace hf::render
