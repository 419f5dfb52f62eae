#include "anim/timeline.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace hf::anim {

Timeline::Timeline(const script::Program& program) : program_(program), fps_(program.fps) {
  trackBegin_.reserve(program_.tracks.size() + 1);
  std::size_t count = 0;
  for (const script::Track& track : program_.tracks) count += track.keys.size() + track.timedKeys.size();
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
    if (!track.timedKeys.empty()) {
      first = std::min(first, track.timedKeys.front().time);
      last = std::max(last, track.timedKeys.back().time);
    }
  }
  if (!(first <= last)) return {1, 1};
  // The script stage bounds times and FPS so frames fit an int; clamp anyway rather than wrap.
  auto toFrame = [&](double t) { return static_cast<int>(std::clamp(std::round(t * fps_), -2e9, 2e9)); };
  return {toFrame(first), toFrame(last)};
}

std::vector<SplineKey> Timeline::splineKeys(const script::Track& track) const {
  std::vector<SplineKey> keys;
  keys.reserve(track.keys.size() + track.timedKeys.size());
  for (const script::ScalarKey& k : track.keys) {
    SplineKey key{keyTime(k.key), k.value};
    if (const script::KeyTiming* timing = keyTiming(k.key)) {
      key.tension = timing->tension;
      key.continuity = timing->continuity;
      key.bias = timing->bias;
    }
    keys.push_back(key);
  }
  if (track.timedKeys.empty()) return keys;
  // An imported clip's samples (Catmull-Rom, t = c = b = 0) merged in by time; a keyframe's key at
  // the same time (within a microsecond) wins, so a solved or later key is never doubled.
  std::vector<SplineKey> merged;
  merged.reserve(keys.size() + track.timedKeys.size());
  std::size_t k = 0;
  for (const script::TimedKey& timed : track.timedKeys) {
    while (k < keys.size() && keys[k].time < timed.time - 1e-6) merged.push_back(keys[k++]);
    if (k < keys.size() && keys[k].time <= timed.time + 1e-6) continue;
    if (!merged.empty() && merged.back().time >= timed.time - 1e-6) continue;
    merged.push_back(SplineKey{timed.time, timed.value});
  }
  merged.insert(merged.end(), keys.begin() + static_cast<std::ptrdiff_t>(k), keys.end());
  return merged;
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
  // Changed after construction (timed keys dropped for a key at their time make the cache shorter).
  if (keys.size() > track.keys.size() + track.timedKeys.size() || keys.size() < track.keys.size() || (keys.empty() && track.keyed())) return {};
  return keys;
}

double Timeline::evaluate(const script::Track& track, double time) const {
  if (!track.keyed()) return track.restValue;
  std::span<const SplineKey> keys = cachedKeys(track);
  if (!keys.empty()) return evaluateSpline(keys, time);
  std::vector<SplineKey> built = splineKeys(track);
  return evaluateSpline(built, time);
}

double Timeline::derivative(const script::Track& track, double time) const {
  if (!track.keyed()) return 0;
  std::span<const SplineKey> keys = cachedKeys(track);
  if (!keys.empty()) return splineDerivative(keys, time);
  std::vector<SplineKey> built = splineKeys(track);
  return splineDerivative(built, time);
}

}  // namespace hf::anim
