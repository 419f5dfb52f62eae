#include "app/frame_list.h"

#include <algorithm>
#include <charconv>

namespace hf::app {

namespace {
constexpr long kMaxFramesInList = 10'000'000;

bool parseInt(std::string_view text, int* out) {
  if (text.empty()) return false;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), *out);
  return ec == std::errc() && ptr == text.data() + text.size();
}
}  // namespace

std::optional<std::vector<int>> parseFrameList(std::string_view spec, std::string* error) {
  std::vector<int> frames;
  auto fail = [&](std::string_view part, const std::string& why) {
    if (error) *error = "bad frame list '" + std::string(spec) + "': '" + std::string(part) + "' " + why;
    return std::nullopt;
  };
  if (spec.empty()) return fail(spec, "is empty");
  std::size_t start = 0;
  while (start <= spec.size()) {
    std::size_t comma = spec.find(',', start);
    std::string_view part = spec.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    start = comma == std::string_view::npos ? spec.size() + 1 : comma + 1;
    if (part.empty()) return fail(part, "is empty (two commas in a row?)");
    std::string_view range = part;
    int step = 1;
    if (std::size_t x = part.find('x'); x != std::string_view::npos) {
      range = part.substr(0, x);
      if (!parseInt(part.substr(x + 1), &step) || step < 1) return fail(part, "needs a whole step of 1 or more after 'x'");
    }
    // A '-' after the first character separates first and last, so "-5" alone is frame -5.
    std::size_t dash = range.find('-', 1);
    int first = 0, last = 0;
    if (dash == std::string_view::npos) {
      if (!parseInt(range, &first)) return fail(part, "is not a frame number");
      last = first;
      if (range.size() != part.size()) return fail(part, "has a step but no range");
    } else {
      if (!parseInt(range.substr(0, dash), &first) || !parseInt(range.substr(dash + 1), &last)) return fail(part, "is not a range FIRST-LAST");
      if (last < first) return fail(part, "ends before it starts");
    }
    if ((static_cast<long>(last) - first) / step + 1 + static_cast<long>(frames.size()) > kMaxFramesInList) return fail(part, "makes too many frames");
    for (long f = first; f <= last; f += step) frames.push_back(static_cast<int>(f));
  }
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  return frames;
}

std::vector<int> spreadFrames(const std::vector<int>& frames, int count) {
  if (count <= 0 || frames.size() <= static_cast<std::size_t>(count)) return frames;
  if (count == 1) return {frames.front()};
  std::vector<int> picked;
  for (int i = 0; i < count; ++i) {
    // Round to the nearest index so the middle pick of an odd count is the true middle frame.
    std::size_t index = (static_cast<std::size_t>(i) * (frames.size() - 1) * 2 + static_cast<std::size_t>(count - 1)) / (2 * static_cast<std::size_t>(count - 1));
    if (picked.empty() || picked.back() != frames[index]) picked.push_back(frames[index]);
  }
  return picked;
}

std::string formatFrameList(const std::vector<int>& frames) {
  std::string out;
  for (std::size_t i = 0; i < frames.size();) {
    std::size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    if (!out.empty()) out += ',';
    out += std::to_string(frames[i]);
    if (j > i) {
      out += '-';  // not `"-" + to_string(...)`: a false -Wrestrict in GCC 12 (bug 105329)
      out += std::to_string(frames[j]);
    }
    i = j + 1;
  }
  return out;
}

}  // namespace hf::app
