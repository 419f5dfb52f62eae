#include "anim/timeline.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hf::anim {

Timeline::Timeline(const script::Program& program) : program_(program), fps_(program.fps) {}

double Timeline::keyTime(int key) const {
  auto it = std::lower_bound(program_.keyTimings.begin(), program_.keyTimings.end(), key,
                             [](const script::KeyTiming& k, int n) { return k.key < n; });
  if (it != program_.keyTimings.end() && it->key == key) return it->time;
  return static_cast<double>(key);
}

std::pair<int, int> Timeline::frameRange() const {
  if (program_.firstFrame && program_.lastFrame) return {*program_.firstFrame, *program_.lastFrame};
  double first = std::numeric_limits<double>::infinity();
  double last = -first;
  for (const script::Track& track : program_.tracks) {
    for (const script::ScalarKey& k : track.keys) {
      first = std::min(first, keyTime(k.key));
      last = std::max(last, keyTime(k.key));
    }
  }
  if (!(first <= last)) return {1, 1};
  return {static_cast<int>(std::lround(first * fps_)), static_cast<int>(std::lround(last * fps_))};
}

double Timeline::evaluate(const script::Track& track, double time) const {
  const auto& keys = track.keys;
  if (keys.empty()) return track.restValue;
  if (time <= keyTime(keys.front().key)) return keys.front().value;
  if (time >= keyTime(keys.back().key)) return keys.back().value;
  // Linear in-betweens for now; the Kochanek-Bartels spline replaces them.
  auto next = std::upper_bound(keys.begin(), keys.end(), time,
                               [&](double t, const script::ScalarKey& k) { return t < keyTime(k.key); });
  auto prev = next - 1;
  double t0 = keyTime(prev->key), t1 = keyTime(next->key);
  double u = (time - t0) / (t1 - t0);
  return prev->value + (next->value - prev->value) * u;
}

}  // namespace hf::anim
