// The timeline: keyframe numbers -> times, frames -> times, and track values at any time.
#pragma once

#include "anim/spline.h"
#include "script/program.h"

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

namespace hf::anim {

// Reads timing from a resolved Program. Frame f is at time f / FPS seconds (frame 0 at time 0);
// key n is at the time its KEY command gives, or n seconds when it has none (DESIGN 3.2).
//
// The Program must outlive the Timeline and not change while it lives: the constructor turns every
// track's keys into spline keys once (times and TCB from the KEY commands), so evaluating a track
// of that Program is a binary search with no allocation.
class Timeline {
 public:
  explicit Timeline(const script::Program& program);

  double fps() const { return fps_; }
  double keyTime(int key) const;
  double frameTime(int frame) const { return frame / fps_; }

  // FRAMES when given; otherwise the frames of the first to the last key in use (rounded to the
  // nearest frame); a script with no keys at all renders frame 1 alone.
  std::pair<int, int> frameRange() const;

  // The track's value at `time`: its rest value with no key, constant before the first key and
  // after the last, and the Kochanek-Bartels spline between keys (see spline.h), shaped by the
  // TENSION, CONTINUITY and BIAS of each key's KEY command (0 without one). A track that is not one
  // of the Program's own (a copy, say) is evaluated the same way, building its keys per call.
  double evaluate(const script::Track& track, double time) const;

  // d evaluate / d time (units per second) with the same conventions: 0 with no key and outside
  // the keys; at an interior key's exact time, the derivative of the segment that starts there.
  double derivative(const script::Track& track, double time) const;

  // The track's keys as spline keys: the key's time (keyTime) and its KEY command's t, c, b.
  std::vector<SplineKey> splineKeys(const script::Track& track) const;

 private:
  const script::KeyTiming* keyTiming(int key) const;
  // The cached spline keys of one of the Program's tracks; an empty span for any other track.
  std::span<const SplineKey> cachedKeys(const script::Track& track) const;

  const script::Program& program_;
  double fps_;
  std::vector<SplineKey> splineKeys_;    // every track's keys, track after track
  std::vector<std::size_t> trackBegin_;  // program_.tracks[i] has splineKeys_[trackBegin_[i], trackBegin_[i + 1])
};

}  // namespace hf::anim
