#include "app/output_pattern.h"

#include <algorithm>
#include <charconv>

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

FramePattern::FramePattern(std::string_view pattern) {
  const std::size_t nameStart = fileNameStart(pattern);
  directory_ = std::string(pattern.substr(0, nameStart));
  const std::string_view name = pattern.substr(nameStart);
  const std::size_t end = name.find_last_of('#');
  if (end == std::string_view::npos) {
    prefix_ = std::string(name);
    return;
  }
  std::size_t begin = end;
  while (begin > 0 && name[begin - 1] == '#') --begin;
  numbered_ = true;
  width_ = end - begin + 1;
  prefix_ = std::string(name.substr(0, begin));
  suffix_ = std::string(name.substr(end + 1));
}

void FramePattern::fileName(int frame, std::string& out) const {
  out.assign(prefix_);
  if (!numbered_) return;
  char digits[16];
  const long magnitude = frame < 0 ? -static_cast<long>(frame) : frame;
  const auto [digitsEnd, ec] = std::to_chars(digits, digits + sizeof digits, magnitude);
  (void)ec;  // 16 characters hold any int
  const std::size_t count = static_cast<std::size_t>(digitsEnd - digits) + (frame < 0 ? 1 : 0);
  if (frame < 0) out += '-';
  if (count < width_) out.append(width_ - count, '0');
  out.append(digits, digitsEnd);
  out += suffix_;
}

std::optional<int> FramePattern::frameOf(std::string_view name) const {
  if (!numbered_ || name.size() < prefix_.size() + suffix_.size() + width_ || name.compare(0, prefix_.size(), prefix_) != 0 ||
      name.compare(name.size() - suffix_.size(), suffix_.size(), suffix_) != 0)
    return std::nullopt;
  const std::string_view number = name.substr(prefix_.size(), name.size() - prefix_.size() - suffix_.size());
  int frame = 0;
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), frame);
  if (ec != std::errc() || end != number.data() + number.size()) return std::nullopt;
  // Exactly the name fileName() gives: the padding, a sign only when negative, no extra zeros.
  thread_local std::string expected;
  fileName(frame, expected);
  if (expected.size() != name.size() || expected.compare(prefix_.size(), number.size(), number) != 0) return std::nullopt;
  return frame;
}

std::string outputPatternProblem(std::string_view pattern) {
  const std::string_view name = pattern.substr(fileNameStart(pattern));
  const std::string shown = "output pattern '" + std::string(pattern) + "'";
  if (name.empty() || name == "." || name == "..")
    return shown + " has no file name (it names a folder): give one after the last '/', e.g. '" + std::string(pattern.substr(0, fileNameStart(pattern))) +
           "shot.####' (the '#' run becomes the frame number, the extension .exr or .png picks the format)";
  std::string lower(name);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == ".exr" || lower == ".png")
    return shown + " has no file name before its extension: give one, e.g. '" + std::string(pattern.substr(0, fileNameStart(pattern))) + "shot.####" +
           std::string(name) + "'";
  return {};
}

std::optional<std::vector<OutputTarget>> outputTargets(const std::string& pattern, const std::string& formats, std::string* error) {
  std::vector<OutputTarget> targets;
  if (std::string problem = outputPatternProblem(pattern); !problem.empty()) {
    if (error) *error = problem;
    return std::nullopt;
  }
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
  for (const OutputTarget& target : targets)
    if (std::string problem = outputPatternProblem(target.pattern); !problem.empty()) {
      if (error) *error = problem;
      return std::nullopt;
    }
  return targets;
}

}  // namespace hf::app
