#include "shot/frame_setup.h"

#include "image/cryptomatte_exr.h"
#include "shot/shot.h"

#include <pwd.h>
#include <sys/stat.h>
#include <unistd.h>

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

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
  settings.opaqueBackground = program.opaqueBackground;
  settings.packetWidth = overrides.packetWidth;
  settings.view = overrides.view;
  settings.aovs = overrides.aovs;
  return settings;
}

namespace {

std::optional<long long> captureTime(const std::string& scriptPath) {
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH"); epoch && *epoch) {
    long long seconds = 0;
    const char* end = epoch + std::strlen(epoch);
    auto [ptr, ec] = std::from_chars(epoch, end, seconds);
    if (ec == std::errc() && ptr == end && seconds >= 0) return seconds;
  }
  struct stat status {};
  if (!scriptPath.empty() && ::stat(scriptPath.c_str(), &status) == 0) return static_cast<long long>(status.st_mtime);
  return std::nullopt;
}

// The name of the user the process runs as; empty when the system does not know it.
std::string ownerName() {
  std::vector<char> buffer(4096);
  passwd entry{};
  passwd* found = nullptr;
  if (::getpwuid_r(::geteuid(), &entry, buffer.data(), buffer.size(), &found) == 0 && found && found->pw_name) return found->pw_name;
  return {};
}

}  // namespace

image::FrameInfo frameInfo(const Shot& shot, const render::Camera& camera, const render::RenderSettings& settings,
                           int frameNumber, const std::string& scriptPath) {
  image::FrameInfo info;
  info.worldToCamera = render::worldToCamera(camera);
  info.worldToScreen = render::worldToScreen(camera, settings.width, settings.height);
  info.worldToNDC = *info.worldToScreen * image::screenToNdc(settings.width, settings.height);
  if (settings.aovs & render::kAovId) info.extra.emplace_back("handfactory:ids", shot.idLegend());
  if (settings.aovs & render::kAovCryptomatte) {
    const auto crypto = image::cryptomatteAttributes(shot.scene().cryptomatteNames());
    info.extra.insert(info.extra.end(), crypto.begin(), crypto.end());
  }
  info.frame = frameNumber;
  info.script = scriptPath;
  info.software = std::string("handfactory ") + HF_VERSION;
  info.framesPerSecond = shot.program().fps;
  static const std::string owner = ownerName();  // one look-up per process
  info.owner = owner;
  info.captureTime = captureTime(scriptPath);
  info.opaquePng = true;
  info.background = settings.background;
  return info;
}

}  // namespace hf::shot
