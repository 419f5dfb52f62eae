// The render stage's error: bad settings, undecodable textures, refused geometry. (Embree's own
// reports are mesh::EmbreeError, from the device wrapper.)
#pragma once

#include <stdexcept>

namespace hf::render {

class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hf::render
