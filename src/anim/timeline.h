// The timeline: keyframe numbers -> times, frames -> times, and track values at any time.
#pragma once

#include "script/program.h"

#include <utility>

namespace hf::anim {

// Reads timing from a resolved Program. Frame f is at time f / FPS seconds (frame 0 at time 0);
// key n is at the time its KEY command gives, or n seconds when it has none (DESIGN 3.2).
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
  // after the last, and interpolated between keys.
  double evaluate(const script::Track& track, double time) const;

 private:
  const script::Program& program_;
  double fps_;
};

}  // namespace hf::anim
