#include "shot/frame_setup.h"

#include "image/cryptomatte_exr.h"
#include "shot/shot.h"

namespace hf::shot {

render::RenderSettings renderSettings(const script::Program& program, const SettingsOverrides& overrides) {
  render::RenderSettings settings;
  settings.width = program.width;
  settings.height = program.height;
  if (overrides.width > 0 && overrides.height > 0) {
    settings.width = overrides.width;
    settings.height = overrides.height;
  }
  settings.samples = overrides.samples > 0 ? overrides.samples : program.samples;
  settings.background = program.background;
  settings.packetWidth = overrides.packetWidth;
  settings.view = overrides.view;
  settings.aovs = overrides.aovs;
  return settings;
}

image::FrameInfo frameInfo(const Shot& shot, const render::Camera& camera, const render::RenderSettings& settings,
                           int frameNumber, const std::string& scriptPath) {
  image::FrameInfo info;
  info.worldToCamera = render::worldToCamera(camera);
  info.worldToScreen = render::worldToScreen(camera, settings.width, settings.height);
  if (settings.aovs & render::kAovId) info.extra.emplace_back("handfactory:ids", shot.idLegend());
  if (settings.aovs & render::kAovCryptomatte) {
    const auto crypto = image::cryptomatteAttributes(shot.scene().cryptomatteNames());
    info.extra.insert(info.extra.end(), crypto.begin(), crypto.end());
  }
  info.frame = frameNumber;
  info.script = scriptPath;
  info.software = std::string("handfactory ") + HF_VERSION;
  info.opaquePng = true;
  return info;
}

}  // namespace hf::shot
