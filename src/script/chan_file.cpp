#include "script/chan_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

namespace hf::script {

namespace {
// The whitespace-separated words of one line.
std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::optional<double> finiteNumber(std::string_view word) {
  const char* begin = word.data();
  const char* end = begin + word.size();
  if (begin != end && *begin == '+') ++begin;
  double value = 0;
  auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end || begin == end || !std::isfinite(value)) return std::nullopt;
  return value;
}
}  // namespace

std::optional<CameraFile> parseChan(const std::string& text, const std::string& displayName, std::string* error) {
  CameraFile file;
  std::size_t columns = 0;
  int lineNumber = 0;
  std::vector<int> lineOf;  // per sample, its line (for the duplicate-frame message)
  auto fail = [&](int line, const std::string& message) {
    *error = displayName + ":" + std::to_string(line) + ": " + message;
    return std::nullopt;
  };
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++lineNumber;
    const std::vector<std::string_view> fields = words(line);
    if (fields.empty() || fields.front().front() == '#') {
      if (end == text.size()) break;
      continue;
    }
    if (fields.size() != 7 && fields.size() != 8)
      return fail(lineNumber, "expected 7 numbers (frame tx ty tz rx ry rz) or 8 (and the vertical field of view), got " +
                                  std::to_string(fields.size()));
    if (columns != 0 && fields.size() != columns)
      return fail(lineNumber, std::to_string(fields.size()) + " columns where the first line has " + std::to_string(columns));
    columns = fields.size();
    double values[8] = {};
    for (std::size_t i = 0; i < fields.size(); ++i) {
      std::optional<double> v = finiteNumber(fields[i]);
      if (!v) return fail(lineNumber, "column " + std::to_string(i + 1) + " must be a finite number, got '" + std::string(fields[i]) + "'");
      values[i] = *v;
    }
    if (std::fabs(values[0]) > 1e8) return fail(lineNumber, "frame number out of range");
    for (int i = 1; i < 4; ++i)
      if (std::fabs(values[i]) > 1e6) return fail(lineNumber, "translation beyond 1e6 metres");
    if (columns == 8 && !(values[7] > 0 && values[7] < 180))
      return fail(lineNumber, "the vertical field of view must be in (0, 180) degrees, got " + std::string(fields[7]));
    CameraFile::Sample sample;
    sample.frame = values[0];
    sample.translate = Vec3f(static_cast<float>(values[1]), static_cast<float>(values[2]), static_cast<float>(values[3]));
    // Angles kept within a turn (as ENVIRONMENT ROTATE): float precision stays in degrees' range.
    sample.rotateDegrees = Vec3f(static_cast<float>(std::fmod(values[4], 360.0)), static_cast<float>(std::fmod(values[5], 360.0)),
                                 static_cast<float>(std::fmod(values[6], 360.0)));
    sample.fovDegrees = columns == 8 ? static_cast<float>(values[7]) : 0.0f;
    file.samples.push_back(sample);
    lineOf.push_back(lineNumber);
    if (end == text.size()) break;
  }
  if (file.samples.empty()) return fail(lineNumber, "no camera lines (frame tx ty tz rx ry rz [vfov])");
  std::vector<std::size_t> order(file.samples.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return file.samples[a].frame < file.samples[b].frame; });
  std::vector<CameraFile::Sample> sorted;
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (k > 0 && file.samples[order[k]].frame == file.samples[order[k - 1]].frame)
      return fail(std::max(lineOf[order[k]], lineOf[order[k - 1]]),
                  "frame " + std::to_string(file.samples[order[k]].frame) + " is also on line " +
                      std::to_string(std::min(lineOf[order[k]], lineOf[order[k - 1]])));
    sorted.push_back(file.samples[order[k]]);
  }
  file.samples = std::move(sorted);
  file.hasFov = columns == 8;
  return file;
}

std::optional<CameraFile> readChanFile(const std::filesystem::path& path, std::uint64_t maxBytes, std::string* error) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) {
    *error = path.string() + ": cannot read it (" + ec.message() + ")";
    return std::nullopt;
  }
  if (size > maxBytes) {
    *error = path.string() + ": " + std::to_string(size) + " bytes, over the asset-bytes limit of " + std::to_string(maxBytes);
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in && !in.eof()) {
    *error = path.string() + ": cannot read it";
    return std::nullopt;
  }
  std::optional<CameraFile> file = parseChan(text.str(), path.string(), error);
  if (file) file->file = path;
  return file;
}

}  // namespace hf::script
