// The camera: its primary-ray generator, its lens (field of view or focal length on a film back,
// the thin lens's aperture and focus), the check of a camera's vectors, and the OpenEXR camera
// matrices of a frame.
#include "render/camera.h"

#include <algorithm>
#include <cmath>

namespace hf::render {

RayGenerator::RayGenerator(const Camera& camera, int width, int height) {
  if (std::optional<std::string> problem = cameraProblem(camera)) throw RenderError(*problem);
  eye = camera.eye;
  forward = (camera.lookAt - camera.eye).normalized();
  right = (forward % camera.up).normalized();
  Vec3f trueUp = right % forward;
  float halfHeight = tanHalfVerticalFov(camera, width, height);
  float halfWidth = halfHeight * static_cast<float>(width) / static_cast<float>(height);
  right *= halfWidth;
  up = trueUp * halfHeight;
}

float tanHalfVerticalFov(const Camera& camera, int width, int height) {
  if (!(camera.focalLengthMm > 0)) return std::tan(radians(camera.fovDegrees) * 0.5f);
  if (camera.sensorFit == SensorFit::Vertical) return camera.filmBackMm.y / (2.0f * camera.focalLengthMm);
  return camera.filmBackMm.x / (2.0f * camera.focalLengthMm) * static_cast<float>(height) / static_cast<float>(width);
}

float effectiveFocalLengthMm(const Camera& camera, int width, int height) {
  if (camera.focalLengthMm > 0) return camera.focalLengthMm;
  const float tanHalf = tanHalfVerticalFov(camera, width, height);
  if (camera.sensorFit == SensorFit::Vertical) return camera.filmBackMm.y / (2.0f * tanHalf);
  return camera.filmBackMm.x / (2.0f * tanHalf * static_cast<float>(width) / static_cast<float>(height));
}

float lensRadius(const Camera& camera, int width, int height) {
  if (!(camera.fStop > 0)) return 0.0f;
  return effectiveFocalLengthMm(camera, width, height) * 0.001f / camera.fStop * 0.5f;
}

float focusDistance(const Camera& camera) {
  if (camera.focusDistance > 0) return camera.focusDistance;
  return std::max((camera.lookAt - camera.eye).length(), 1e-6f);
}

std::optional<std::string> cameraProblem(const Camera& camera) {
  Vec3f forward = camera.lookAt - camera.eye;
  if (forward.length() < 1e-12f) return "camera EYE and LOOKAT are the same point";
  forward.normalize();
  if (!(camera.up.length() > 0.0f)) return "camera UP is zero";
  if ((forward % camera.up).length() < 1e-6f) return "camera UP is parallel to the viewing direction";
  return std::nullopt;
}

Mat44f worldToCamera(const Camera& camera) {
  RayGenerator generator(camera, 1, 1);
  const Vec3f forward = generator.forward, right = generator.right.normalized(), up = generator.up.normalized();
  // Camera to world, for row vectors: the rows are the camera's axes (RenderMan's: +Z forward) and
  // its position.
  Mat44f cameraToWorld(right.x, right.y, right.z, 0, up.x, up.y, up.z, 0, forward.x, forward.y, forward.z, 0, camera.eye.x, camera.eye.y,
                       camera.eye.z, 1);
  return cameraToWorld.inverse();
}

Mat44f worldToScreen(const Camera& camera, int width, int height) {
  if (width < 1 || height < 1) throw RenderError("image size must be at least 1x1");
  const float halfWidth = tanHalfVerticalFov(camera, width, height) * static_cast<float>(width) / static_cast<float>(height);
  const float s = 1.0f / halfWidth;
  // [x y z 1] * P = [x s, y s, 1, z]: divided by w = z (the depth) this is the screen position and 1 / depth.
  const Mat44f projection(s, 0, 0, 0, 0, s, 0, 0, 0, 0, 0, 1, 0, 0, 1, 0);
  return worldToCamera(camera) * projection;
}

}  // namespace hf::render
