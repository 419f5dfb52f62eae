#include "anim/timeline.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace hf::anim {

Timeline::Timeline(const script::Program& program) : program_(program), fps_(program.fps) {
  trackBegin_.reserve(program_.tracks.size() + 1);
  std::size_t count = 0;
  for (const script::Track& track : program_.tracks) count += track.keys.size();
  splineKeys_.reserve(count);
  for (const script::Track& track : program_.tracks) {
    trackBegin_.push_back(splineKeys_.size());
    std::vector<SplineKey> keys = splineKeys(track);
    splineKeys_.insert(splineKeys_.end(), keys.begin(), keys.end());
  }
  trackBegin_.push_back(splineKeys_.size());
}

const script::KeyTiming* Timeline::keyTiming(int key) const {
  auto it = std::lower_bound(program_.keyTimings.begin(), program_.keyTimings.end(), key,
                             [](const script::KeyTiming& k, int n) { return k.key < n; });
  if (it != program_.keyTimings.end() && it->key == key) return &*it;
  return nullptr;
}

double Timeline::keyTime(int key) const {
  const script::KeyTiming* timing = keyTiming(key);
  return timing ? timing->time : static_cast<double>(key);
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
  // The script stage bounds times and FPS so frames fit an int; clamp anyway rather than wrap.
  auto toFrame = [&](double t) { return static_cast<int>(std::clamp(std::round(t * fps_), -2e9, 2e9)); };
  return {toFrame(first), toFrame(last)};
}

std::vector<SplineKey> Timeline::splineKeys(const script::Track& track) const {
  std::vector<SplineKey> keys;
  keys.reserve(track.keys.size());
  for (const script::ScalarKey& k : track.keys) {
    SplineKey key{keyTime(k.key), k.value};
    if (const script::KeyTiming* timing = keyTiming(k.key)) {
      key.tension = timing->tension;
      key.continuity = timing->continuity;
      key.bias = timing->bias;
    }
    keys.push_back(key);
  }
  return keys;
}

std::span<const SplineKey> Timeline::cachedKeys(const script::Track& track) const {
  const std::vector<script::Track>& tracks = program_.tracks;
  // std::less gives a total order even for pointers into different arrays.
  if (tracks.empty() || std::less<const script::Track*>()(&track, tracks.data()) ||
      !std::less<const script::Track*>()(&track, tracks.data() + tracks.size()))
    return {};
  auto index = static_cast<std::size_t>(&track - tracks.data());
  if (index + 1 >= trackBegin_.size()) return {};  // the Program gained tracks after construction
  std::span<const SplineKey> keys(splineKeys_.data() + trackBegin_[index], trackBegin_[index + 1] - trackBegin_[index]);
  if (keys.size() != track.keys.size()) return {};  // changed after construction
  return keys;
}

double Timeline::evaluate(const script::Track& track, double time) const {
  if (track.keys.empty()) return track.restValue;
  std::span<const SplineKey> keys = cachedKeys(track);
  if (!keys.empty()) return evaluateSpline(keys, time);
  std::vector<SplineKey> built = splineKeys(track);
  return evaluateSpline(built, time);
}

double Timeline::derivative(const script::Track& track, double time) const {
  if (track.keys.empty()) return 0;
  std::span<const SplineKey> keys = cachedKeys(track);
  if (!keys.empty()) return splineDerivative(keys, time);
  std::vector<SplineKey> built = splineKeys(track);
  return splineDerivative(built, time);
}

}  // namespace hf::anim
