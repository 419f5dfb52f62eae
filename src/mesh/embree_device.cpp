#include "mesh/embree_device.h"

namespace hf::mesh {

namespace {
const char* errorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_UNKNOWN: return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
  }
  return "error";
}
}  // namespace

EmbreeDevice::EmbreeDevice(const char* config) {
  device_ = rtcNewDevice(config);
  if (!device_) throw EmbreeError(std::string("cannot create the Embree device: ") + errorName(rtcGetDeviceError(nullptr)));
  rtcSetDeviceErrorFunction(device_, &EmbreeDevice::onError, this);
}

EmbreeDevice::~EmbreeDevice() { rtcReleaseDevice(device_); }

void EmbreeDevice::onError(void* user, RTCError code, const char* message) {
  auto* self = static_cast<EmbreeDevice*>(user);
  std::lock_guard lock(self->errorMutex_);
  if (self->firstError_.empty()) self->firstError_ = std::string(errorName(code)) + (message ? std::string(": ") + message : "");
}

void EmbreeDevice::check(const char* what) {
  std::string error;
  {
    std::lock_guard lock(errorMutex_);
    error.swap(firstError_);
  }
  if (!error.empty()) throw EmbreeError(std::string("Embree failed while ") + what + ": " + error);
}

}  // namespace hf::mesh
