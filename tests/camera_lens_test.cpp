// The film camera in the renderer: a focal length on a film back against the same field of view, the
// thin lens's defocus against the circle of confusion of a thin lens, and motion blur's streaks
// (an object's, the camera's, a deforming mesh's) against their screen motion over the shutter.
#include "mesh/primitives.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render_test_support.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

using namespace hf;
using namespace hf::render;
using render::testing::project;
using render::testing::single;
using render::testing::translation;

namespace {

Lighting ambientOnly() {
  Lighting lighting;
  lighting.ambient = Color3f(0.5f);
  lighting.occlusionRadius = 0;
  return lighting;
}

// The alpha of row y, x from 0 to width.
std::vector<double> alphaRow(const Frame& frame, int y) {
  std::vector<double> row(static_cast<std::size_t>(frame.width));
  for (int x = 0; x < frame.width; ++x) row[static_cast<std::size_t>(x)] = frame.at(x, y, 3);
  return row;
}

// The mean alpha of rows [y0, y1), per column.
std::vector<double> alphaProfile(const Frame& frame, int y0, int y1) {
  std::vector<double> sum(static_cast<std::size_t>(frame.width), 0.0);
  for (int y = y0; y < y1; ++y) {
    std::vector<double> row = alphaRow(frame, y);
    for (std::size_t x = 0; x < row.size(); ++x) sum[x] += row[x] / (y1 - y0);
  }
  return sum;
}

// The radius (pixels) of the uniform disk that blurred a straight vertical edge, from the alpha
// profile across it: the derivative of the profile is the disk's chord length sqrt(R^2 - x^2),
// whose variance is R^2 / 4, plus the pixel's own box (1 / 12 of a pixel squared).
double edgeBlurRadius(const std::vector<double>& profile) {
  double total = 0, mean = 0;
  std::vector<double> slope(profile.size() - 1);
  for (std::size_t x = 0; x + 1 < profile.size(); ++x) slope[x] = std::fabs(profile[x + 1] - profile[x]);
  for (std::size_t x = 0; x < slope.size(); ++x) total += slope[x], mean += slope[x] * (static_cast<double>(x) + 0.5);
  mean /= total;
  double variance = 0;
  for (std::size_t x = 0; x < slope.size(); ++x) variance += slope[x] * std::pow(static_cast<double>(x) + 0.5 - mean, 2);
  variance = variance / total - 1.0 / 12.0;
  return variance > 0 ? 2.0 * std::sqrt(variance) : 0.0;
}

// The full width at half its plateau of a streak along a row profile: a box of width w moved by d > w
// over the shutter leaves a trapezoid whose width at half its height is d.
double streakLength(const std::vector<double>& profile) {
  double peak = 0;
  for (double a : profile) peak = std::max(peak, a);
  // The plateau: the mean of the values above 80 % of the peak (noise-robust).
  double plateau = 0;
  int count = 0;
  for (double a : profile)
    if (a > 0.8 * peak) plateau += a, ++count;
  plateau /= count;
  const double half = plateau / 2;
  // The first and last crossings of half the plateau, interpolated within their pixels.
  double left = -1, right = -1;
  for (std::size_t x = 0; x + 1 < profile.size(); ++x) {
    if (left < 0 && profile[x] < half && profile[x + 1] >= half) left = static_cast<double>(x) + (half - profile[x]) / (profile[x + 1] - profile[x]);
    if (profile[x] >= half && profile[x + 1] < half) right = static_cast<double>(x) + (profile[x] - half) / (profile[x] - profile[x + 1]);
  }
  return right - left;
}

}  // namespace

TEST(FilmCamera, FocalLengthOnAFilmBackIsItsFieldOfView) {
  Camera lens;
  lens.focalLengthMm = 50;
  lens.filmBackMm = Vec2f(36, 24);
  // Horizontal fit: the 36 mm width spans the image; on a 2:1 image the height shows 18 mm of it.
  EXPECT_NEAR(tanHalfVerticalFov(lens, 200, 100), 18.0 / 2 / 50, 1e-6);
  lens.sensorFit = SensorFit::Vertical;
  EXPECT_NEAR(tanHalfVerticalFov(lens, 200, 100), 24.0 / 2 / 50, 1e-6);
  // A field of view has the focal length that gives it on the film back (and back again).
  Camera fov;
  fov.fovDegrees = 2 * std::atan(12.0f / 50.0f) * 180 / kPi;
  EXPECT_NEAR(effectiveFocalLengthMm(fov, 360, 240), 50.0, 1e-3);
  fov.sensorFit = SensorFit::Vertical;
  EXPECT_NEAR(effectiveFocalLengthMm(fov, 360, 240), 50.0, 1e-3);
  // The renderer's projection (the EXR's worldToScreen) follows the focal length.
  Camera keyed = lens;
  keyed.sensorFit = SensorFit::Horizontal;
  const Mat44f screen = worldToScreen(keyed, 200, 100);
  // A point at the image's right edge: x = depth x 18 / 50 half widths... 36 / 2 / 50 per metre of depth.
  const Vec3f edge = keyed.eye + (keyed.lookAt - keyed.eye).normalized() * 2.0f;
  Vec3f right = ((keyed.lookAt - keyed.eye).normalized() % keyed.up).normalized();
  Vec3f atEdge = edge + right * (2.0f * 18.0f / 50.0f);
  Vec3f projected;
  screen.multVecMatrix(atEdge, projected);
  EXPECT_NEAR(projected.x, 1.0f, 1e-5f);
}

TEST(FilmCamera, BadLensesAreRefused) {
  mesh::EmbreeDevice device;
  Scene scene(device);
  scene.commit();
  RenderSettings settings;
  settings.width = 8, settings.height = 8, settings.samples = 1;
  Camera camera;
  camera.focalLengthMm = 50;
  camera.filmBackMm = Vec2f(0, 24);
  EXPECT_THROW(renderFrame(scene, camera, ambientOnly(), settings), RenderError);
  camera.filmBackMm = Vec2f(36, 24);
  camera.fStop = std::nanf("");
  EXPECT_THROW(renderFrame(scene, camera, ambientOnly(), settings), RenderError);
  EXPECT_THROW(renderFrameInto(*std::make_unique<Frame>(), scene, std::span<const Camera>(), ambientOnly(), settings), RenderError);
}

namespace {
// A wall with a vertical edge through the view axis: a box filling x < 0 at `depth` metres in front
// of a camera at the origin looking down -Z with a 50 mm lens on a 36 x 24 mm film back.
struct EdgeScene {
  mesh::EmbreeDevice device;
  Scene scene{device};
  Camera camera;
  RenderSettings settings;
  explicit EdgeScene(float depth) {
    int box = scene.addPrototype(single(mesh::makeBox(Vec3f(20, 20, 0.01f))));
    scene.addInstance(box, translation(Vec3f(-10, 0, -depth)), Color3f(0.8f), 1);
    scene.commit();
    camera.eye = Vec3f(0, 0, 0);
    camera.lookAt = Vec3f(0, 0, -1);
    camera.focalLengthMm = 50;
    settings.width = 400;
    settings.height = 24;
    settings.samples = 256;
    settings.aovs = 0;
  }
};
}  // namespace

TEST(FilmCamera, DepthOfFieldBlursAnEdgeByTheThinLensCircleOfConfusion) {
  const float focus = 1.0f, fStop = 1.25f, f = 50.0f;
  // At the plane of focus the edge stays sharp: no wider than the pixel (the pinhole's own edge).
  {
    EdgeScene s(focus);
    s.camera.fStop = fStop;
    s.camera.focusDistance = focus;
    Frame frame = renderFrame(s.scene, s.camera, ambientOnly(), s.settings);
    EXPECT_LT(edgeBlurRadius(alphaProfile(frame, 0, s.settings.height)), 0.35);
  }
  // Behind it, at 3 m: the thin lens's circle of confusion on the sensor is A f / (s - f) |z - s| / z
  // (aperture A = f / N); with no focus breathing the frame's width on the sensor focused at s is the
  // film back's width times v / f, v = s f / (s - f) the image distance.
  const float depth = 3.0f;
  EdgeScene s(depth);
  s.camera.fStop = fStop;
  s.camera.focusDistance = focus;
  const double aperture = f / fStop, sMm = focus * 1000.0, zMm = depth * 1000.0;
  const double circleMm = aperture * f / (sMm - f) * std::fabs(zMm - sMm) / zMm;
  const double frameWidthMm = 36.0 * (sMm * f / (sMm - f)) / f;
  const double expectedRadius = circleMm / frameWidthMm * s.settings.width / 2;
  Frame frame = renderFrame(s.scene, s.camera, ambientOnly(), s.settings);
  const double radius = edgeBlurRadius(alphaProfile(frame, 0, s.settings.height));
  std::printf("defocus at %.0f m: blur radius %.2f px, thin-lens circle of confusion %.2f px\n", depth, radius, expectedRadius);
  EXPECT_GT(expectedRadius, 5.0);  // a blur worth measuring
  EXPECT_NEAR(radius, expectedRadius, 0.1 * expectedRadius) << "measured " << radius << " px, thin lens " << expectedRadius << " px";
  // The same f-number on a pinhole camera (fStop 0) is sharp at any depth.
  s.camera.fStop = 0;
  Frame pinhole = renderFrame(s.scene, s.camera, ambientOnly(), s.settings);
  EXPECT_LT(edgeBlurRadius(alphaProfile(pinhole, 0, s.settings.height)), 0.35);
}

namespace {
// A small box (0.1 m, about 9 pixels wide) 4 m in front of a camera at the origin, 256 x 32 pixels, 64
// samples.
struct StreakScene {
  mesh::EmbreeDevice device;
  Scene scene{device};
  Camera camera;
  RenderSettings settings;
  int instance = -1;
  explicit StreakScene(int steps, bool addBox = true) {
    scene.setTimeSteps(steps);
    if (addBox) {
      int box = scene.addPrototype(single(mesh::makeBox(Vec3f(0.1f, 0.6f, 0.1f))));
      instance = scene.addInstance(box, translation(Vec3f(0, 0, -4)), Color3f(0.8f), 1);
    }
    camera.eye = Vec3f(0, 0, 0);
    camera.lookAt = Vec3f(0, 0, -1);
    camera.fovDegrees = 5;
    settings.width = 256;
    settings.height = 32;
    settings.samples = 64;
    settings.aovs = 0;
  }
  float screenMotion(Vec3f from, Vec3f to) const {
    return project(camera, settings.width, settings.height, to).x - project(camera, settings.width, settings.height, from).x;
  }
};
}  // namespace

TEST(MotionBlur, AMovingObjectStreaksByItsScreenMotionOverTheShutter) {
  StreakScene s(2);
  const Vec3f open(-0.4f, 0, -4), close(0.4f, 0, -4);
  const Mat44f steps[2] = {translation(open), translation(close)};
  s.scene.setInstanceMotion(s.instance, steps);
  s.scene.commit();
  Frame frame = renderFrame(s.scene, s.camera, ambientOnly(), s.settings);
  const double expected = s.screenMotion(open, close);
  EXPECT_GT(expected, 40.0);
  std::printf("streak %.2f px, screen motion %.2f px\n", streakLength(alphaProfile(frame, 12, 20)), expected);
  EXPECT_NEAR(streakLength(alphaProfile(frame, 12, 20)), expected, 1.0) << "screen motion " << expected << " px";
  // Without motion the box is its own width (about 9 pixels), not a streak.
  StreakScene still(1);
  still.scene.commit();
  Frame sharp = renderFrame(still.scene, still.camera, ambientOnly(), still.settings);
  EXPECT_LT(streakLength(alphaProfile(sharp, 12, 20)), 10.0);
}

TEST(MotionBlur, AMovingCameraStreaksAStillObject) {
  StreakScene s(1);
  s.scene.commit();
  Camera open = s.camera, close = s.camera;
  open.eye = Vec3f(0.3f, 0, 0), open.lookAt = Vec3f(0.3f, 0, -1);
  close.eye = Vec3f(-0.3f, 0, 0), close.lookAt = Vec3f(-0.3f, 0, -1);
  const Camera cameras[2] = {open, close};
  Frame frame;
  renderFrameInto(frame, s.scene, cameras, ambientOnly(), s.settings);
  // The camera moving 0.6 m left moves the box 0.6 m right on the screen.
  const double expected = s.screenMotion(Vec3f(-0.3f, 0, -4), Vec3f(0.3f, 0, -4));
  EXPECT_NEAR(streakLength(alphaProfile(frame, 12, 20)), expected, 1.0);
}

TEST(MotionBlur, ADeformingMeshStreaksBetweenItsTimeSteps) {
  StreakScene s(3, false);
  mesh::TriangleMesh box = mesh::makeBox(Vec3f(0.1f, 0.6f, 0.1f));
  auto moved = [&](float x) {
    std::vector<Vec3f> positions = box.positions;
    for (Vec3f& p : positions) p += Vec3f(x, 0, -4);
    return positions;
  };
  const int mesh = s.scene.addDeformableMesh(box, 2);
  // Written from the last step to the first (the first is what the shading reads).
  const float xs[3] = {-0.4f, 0.0f, 0.4f};
  for (int k = 2; k >= 0; --k) {
    s.scene.selectMotionStep(k);
    std::vector<Vec3f> positions = moved(xs[k]);
    s.scene.updateDeformableMesh(mesh, positions, box.normals);
  }
  s.scene.selectMotionStep(-1);
  s.scene.commit();
  Frame frame = renderFrame(s.scene, s.camera, ambientOnly(), s.settings);
  const double expected = s.screenMotion(Vec3f(-0.4f, 0, -4), Vec3f(0.4f, 0, -4));
  EXPECT_NEAR(streakLength(alphaProfile(frame, 12, 20)), expected, 1.0);
}

TEST(MotionBlur, TimeStepsAreSetBeforeTheGeometry) {
  mesh::EmbreeDevice device;
  Scene scene(device);
  EXPECT_THROW(scene.setTimeSteps(0), RenderError);
  EXPECT_THROW(scene.setTimeSteps(Scene::kMaxTimeSteps + 1), RenderError);
  scene.setTimeSteps(2);
  int box = scene.addPrototype(single(mesh::makeBox(Vec3f(1))));
  int instance = scene.addInstance(box, Mat44f(), std::nullopt, 1);
  EXPECT_THROW(scene.setTimeSteps(3), RenderError);
  const Mat44f three[3] = {Mat44f(), Mat44f(), Mat44f()};
  EXPECT_THROW(scene.setInstanceMotion(instance, three), RenderError);
  const Mat44f one[1] = {translation(Vec3f(1, 0, 0))};
  scene.setInstanceMotion(instance, one);  // one for every step: a still instance
  EXPECT_THROW(scene.selectMotionStep(2), RenderError);
}

TEST(MotionBlur, LensAndShutterAreTheSameForAnyThreadCount) {
  StreakScene s(2);
  const Mat44f steps[2] = {translation(Vec3f(-0.4f, 0, -4)), translation(Vec3f(0.4f, 0, -4))};
  s.scene.setInstanceMotion(s.instance, steps);
  s.scene.commit();
  s.camera.fStop = 1.4f;
  s.camera.focusDistance = 3.0f;
  s.settings.samples = 4;
  s.settings.aovs = kAovAll;
  s.settings.frameSeed = 7;
  Light sun;
  sun.type = LightType::Sun;
  sun.direction = Vec3f(0.3f, -0.5f, -1).normalized();
  Lighting lighting = render::testing::lit(sun);
  lighting.occlusionRadius = 0.2f;
  Frame one, two;
  {
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 1);
    one = renderFrame(s.scene, s.camera, lighting, s.settings);
  }
  {
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
    two = renderFrame(s.scene, s.camera, lighting, s.settings);
  }
  ASSERT_EQ(one.pixels.size(), two.pixels.size());
  EXPECT_EQ(std::memcmp(one.pixels.data(), two.pixels.data(), one.pixels.size() * sizeof(float)), 0);
}
