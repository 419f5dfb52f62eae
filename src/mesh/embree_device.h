// The one Embree wrapper: owns the device and routes Embree's errors into exceptions. It lives in
// the mesh stage so that every later stage can use it (grasp's surface queries, render's scenes):
// nothing else creates an Embree device.
#pragma once

#include <embree3/rtcore.h>

#include <mutex>
#include <stdexcept>
#include <string>

namespace hf::mesh {

// What Embree reported (a refused buffer, an out-of-memory build...), with what we were doing.
class EmbreeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class EmbreeDevice {
 public:
  // `config` is Embree's device configuration string ("" for defaults, e.g. "threads=1").
  explicit EmbreeDevice(const char* config = "");
  ~EmbreeDevice();
  EmbreeDevice(const EmbreeDevice&) = delete;
  EmbreeDevice& operator=(const EmbreeDevice&) = delete;

  RTCDevice handle() const { return device_; }

  // Throws EmbreeError with Embree's message if an error was reported since the last check.
  // `what` says what we were doing ("committing the scene").
  void check(const char* what);

 private:
  static void onError(void* user, RTCError code, const char* message);
  RTCDevice device_ = nullptr;
  std::mutex errorMutex_;
  std::string firstError_;
};

}  // namespace hf::mesh
