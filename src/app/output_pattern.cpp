#include "app/output_pattern.h"

#include <algorithm>

namespace hf::app {

namespace {
std::size_t fileNameStart(std::string_view pattern) {
  std::size_t slash = pattern.find_last_of('/');
  return slash == std::string_view::npos ? 0 : slash + 1;
}

std::string lowerExtension(const std::string& pattern) {
  std::string ext = std::filesystem::path(pattern).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}
}  // namespace

bool hasFrameNumber(std::string_view pattern) { return pattern.find('#', fileNameStart(pattern)) != std::string_view::npos; }

std::string expandFramePattern(std::string_view pattern, int frame) {
  std::size_t nameStart = fileNameStart(pattern);
  std::size_t end = pattern.find_last_of('#');
  if (end == std::string_view::npos || end < nameStart) return std::string(pattern);
  std::size_t begin = end;
  while (begin > nameStart && pattern[begin - 1] == '#') --begin;
  std::size_t width = end - begin + 1;
  std::string digits = std::to_string(frame < 0 ? -static_cast<long>(frame) : frame);
  std::size_t signWidth = frame < 0 ? 1 : 0;
  if (digits.size() + signWidth < width) digits.insert(0, width - digits.size() - signWidth, '0');
  if (frame < 0) digits.insert(0, 1, '-');
  return std::string(pattern.substr(0, begin)) + digits + std::string(pattern.substr(end + 1));
}

std::optional<std::vector<OutputTarget>> outputTargets(const std::string& pattern, const std::string& formats, std::string* error) {
  std::vector<OutputTarget> targets;
  std::string ext = lowerExtension(pattern);
  bool known = ext == ".exr" || ext == ".png";
  std::string stem = known ? pattern.substr(0, pattern.size() - ext.size()) : pattern;
  auto add = [&](image::Format format) {
    for (const OutputTarget& t : targets)
      if (t.format == format) return;
    targets.push_back({format, stem + (format == image::Format::Exr ? ".exr" : ".png")});
  };
  if (!formats.empty()) {
    std::size_t start = 0;
    while (start <= formats.size()) {
      std::size_t comma = formats.find(',', start);
      std::string name = formats.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      start = comma == std::string::npos ? formats.size() + 1 : comma + 1;
      std::optional<image::Format> format = image::formatFromName(name);
      if (!format) {
        if (error) *error = "unknown output format '" + name + "' (use exr, png or exr,png)";
        return std::nullopt;
      }
      add(*format);
    }
  } else if (known) {
    add(ext == ".exr" ? image::Format::Exr : image::Format::Png);
  } else {
    add(image::Format::Exr);
    add(image::Format::Png);
  }
  return targets;
}

}  // namespace hf::app
