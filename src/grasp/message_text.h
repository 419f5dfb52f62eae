// How the grasp stage's diagnostics write numbers (internal to src/grasp: contact.cpp, reach.cpp),
// so that AUTO_* and REACH messages read alike.
#pragma once

#include "core/math.h"

#include <cstdio>
#include <string>

namespace hf::grasp::text {

// "12.345 mm" from metres.
inline std::string millimetres(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f mm", metres * 1000.0);
  return text;
}
// "12.345" (degrees, a ratio: the caller says the unit).
inline std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f", value);
  return text;
}
// "12.345 degrees".
inline std::string degrees(double value) { return number(value) + " degrees"; }
// "(x, y, z)" in metres, to 0.1 mm.
inline std::string point(const Vec3f& p) {
  char text[96];
  std::snprintf(text, sizeof text, "(%.4f, %.4f, %.4f)", p.x, p.y, p.z);
  return text;
}

}  // namespace hf::grasp::text
