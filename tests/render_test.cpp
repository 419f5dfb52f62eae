// The renderer: hits and misses where geometry is, shadows, determinism and bad settings.
#include "mesh/primitives.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render_test_support.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>

using namespace hf;
using namespace hf::render;
using render::testing::lit;
using render::testing::project;
using render::testing::single;
using render::testing::translation;

namespace {

struct SphereScene {
  mesh::EmbreeDevice device;
  Scene scene{device};
  Camera camera;
  RenderSettings settings;
  Lighting lighting;
  SphereScene() {
    int sphere = scene.addPrototype(single(mesh::makeSphere(1.0f, 48)));
    scene.addInstance(sphere, Mat44f(), Color3f(0.8f, 0.2f, 0.2f), 1);
    scene.commit();
    camera.eye = Vec3f(0, 0, 4);
    camera.lookAt = Vec3f(0, 0, 0);
    camera.fovDegrees = 45;
    settings.width = 64;
    settings.height = 48;
    settings.samples = 4;
    settings.background = Color3f(0.1f, 0.2f, 0.3f);
    Light sun;
    sun.type = LightType::Sun;
    sun.direction = Vec3f(0, 0, -1);
    sun.intensity = Color3f(3);
    lighting.lights.push_back(sun);
    lighting.occlusionRadius = 0;
  }
};

}  // namespace

TEST(Render, FrameHasRgbaAndDepthChannels) {
  SphereScene s;
  Frame frame = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  EXPECT_EQ(frame.width, 64);
  EXPECT_EQ(frame.height, 48);
  EXPECT_EQ(frame.channelNames, (std::vector<std::string>{"R", "G", "B", "A", "Z"}));
  EXPECT_EQ(frame.pixels.size(), 64u * 48u * 5u);
}

TEST(Render, HitsTheSphereAndMissesAroundIt) {
  SphereScene s;
  Frame frame = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  // Centre: the sphere's front at z = 1, 3 m from the eye, lit head-on.
  EXPECT_FLOAT_EQ(frame.at(32, 24, 3), 1.0f);
  EXPECT_NEAR(frame.at(32, 24, 4), 3.0f, 0.01f);
  EXPECT_GT(frame.at(32, 24, 0), frame.at(32, 24, 2));  // red sphere
  // Corner: a transparent film, so no colour (the background is left out), no coverage, and the
  // finite background depth.
  EXPECT_FLOAT_EQ(frame.at(0, 0, 3), 0.0f);
  EXPECT_FLOAT_EQ(frame.at(0, 0, 0), 0.0f);
  EXPECT_FLOAT_EQ(frame.at(0, 0, 2), 0.0f);
  EXPECT_EQ(frame.at(0, 0, 4), kBackgroundDepth);
  // The silhouette is antialiased: some pixel has partial coverage.
  bool partial = false;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) partial = partial || (frame.at(x, y, 3) > 0 && frame.at(x, y, 3) < 1);
  EXPECT_TRUE(partial);
}

TEST(Render, SameImageForAnyThreadCountAndPacketWidth) {
  SphereScene s;
  s.settings.width = 100;  // not a multiple of the tile or packet size
  s.settings.height = 37;
  Frame one, two, packet16, packet4;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = renderFrame(s.scene, s.camera, s.lighting, s.settings);
    s.settings.packetWidth = 16;
    packet16 = renderFrame(s.scene, s.camera, s.lighting, s.settings);
    s.settings.packetWidth = 4;
    packet4 = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  }
  ASSERT_EQ(one.pixels.size(), two.pixels.size());
  EXPECT_EQ(std::memcmp(one.pixels.data(), two.pixels.data(), one.pixels.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(one.pixels.data(), packet16.pixels.data(), one.pixels.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(one.pixels.data(), packet4.pixels.data(), one.pixels.size() * sizeof(float)), 0);
}

TEST(Render, SamplingDependsOnTheFrameNumber) {
  SphereScene s;
  Frame a = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  s.settings.frameSeed = 7;
  Frame b = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  EXPECT_NE(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)), 0);
  EXPECT_NE(sampleHash(1, 2, 3, 4), sampleHash(1, 2, 3, 5));
  EXPECT_EQ(sampleHash(1, 2, 3, 4), sampleHash(1, 2, 3, 4));
}

TEST(Render, SphereCastsAShadowOnTheGround) {
  mesh::EmbreeDevice device;
  Scene scene(device);
  int ground = scene.addPrototype(single(mesh::makePlane(10)));
  int ball = scene.addPrototype(single(mesh::makeSphere(0.5f)));
  scene.addInstance(ground, Mat44f(), std::nullopt, 1);
  scene.addInstance(ball, translation(Vec3f(0, 1, 0)), std::nullopt, 2);
  scene.commit();
  Camera camera;
  camera.eye = Vec3f(0, 3, 4);
  camera.lookAt = Vec3f(0, 0, 0);
  RenderSettings settings;
  settings.width = 160;
  settings.height = 120;
  settings.samples = 1;
  Light sun;
  sun.type = LightType::Sun;
  sun.direction = Vec3f(0, -1, 0);  // straight down: the shadow is a disc around the origin
  sun.intensity = Color3f(3);
  Frame frame = renderFrame(scene, camera, lit(sun), settings);
  // The ground at (0,0,0.3) is under the ball (shadow radius 0.5) but visible below its
  // silhouette from this camera; (2,0,0.3) is in the sun.
  Vec2f shadowed = project(camera, 160, 120, Vec3f(0, 0, 0.45f));
  Vec2f lit = project(camera, 160, 120, Vec3f(2, 0, 0.45f));
  float inShadow = frame.at(static_cast<int>(shadowed.x), static_cast<int>(shadowed.y), 1);
  float inSun = frame.at(static_cast<int>(lit.x), static_cast<int>(lit.y), 1);
  EXPECT_LT(inShadow, 0.1f);
  EXPECT_GT(inSun, 0.5f);
}

TEST(Render, PointLightFallsOffWithDistance) {
  mesh::EmbreeDevice device;
  Scene scene(device);
  int ground = scene.addPrototype(single(mesh::makePlane(20)));
  scene.addInstance(ground, Mat44f(), std::nullopt, 1);
  scene.commit();
  Camera camera;
  camera.eye = Vec3f(0, 5, 0.01f);
  camera.lookAt = Vec3f(0, 0, 0);
  RenderSettings settings;
  settings.width = 64;
  settings.height = 64;
  settings.samples = 1;
  Light lamp;
  lamp.type = LightType::Point;
  lamp.position = Vec3f(0, 1, 0);
  lamp.intensity = Color3f(1);
  Frame frame = renderFrame(scene, camera, lit(lamp, Color3f(0)), settings);
  float centre = frame.at(32, 32, 0);
  float edge = frame.at(2, 32, 0);
  EXPECT_GT(centre, 0);
  EXPECT_GT(centre, 4 * edge);
}

TEST(Render, MovingAnInstanceMovesItsImage) {
  SphereScene s;
  Frame before = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  s.scene.setInstanceTransform(0, translation(Vec3f(10, 0, 0)));
  s.scene.commit();
  Frame after = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  EXPECT_FLOAT_EQ(before.at(32, 24, 3), 1.0f);
  EXPECT_FLOAT_EQ(after.at(32, 24, 3), 0.0f);
}

TEST(Render, CancelledRenderDrawsNothing) {
  SphereScene s;
  std::atomic<bool> cancel{true};
  Frame frame = renderFrame(s.scene, s.camera, s.lighting, s.settings, &cancel);
  float coverage = 0;
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) coverage += frame.at(x, y, 3);
  EXPECT_EQ(coverage, 0.0f);
}

TEST(Render, BadSettingsAreRefused) {
  SphereScene s;
  RenderSettings bad = s.settings;
  bad.width = 0;
  EXPECT_THROW(renderFrame(s.scene, s.camera, s.lighting, bad), RenderError);
  bad = s.settings;
  bad.samples = 0;
  EXPECT_THROW(renderFrame(s.scene, s.camera, s.lighting, bad), RenderError);
  bad = s.settings;
  bad.packetWidth = 5;
  EXPECT_THROW(renderFrame(s.scene, s.camera, s.lighting, bad), RenderError);
  Camera camera = s.camera;
  camera.lookAt = camera.eye;
  EXPECT_THROW(renderFrame(s.scene, camera, s.lighting, s.settings), RenderError);
  camera = s.camera;
  camera.up = Vec3f(0, 0, 1);  // along the view direction
  EXPECT_THROW(renderFrame(s.scene, camera, s.lighting, s.settings), RenderError);
  camera = s.camera;
  camera.fovDegrees = 180;
  EXPECT_THROW(renderFrame(s.scene, camera, s.lighting, s.settings), RenderError);
}

TEST(Render, EmptySceneRendersBackground) {
  mesh::EmbreeDevice device;
  Scene scene(device);
  scene.commit();
  RenderSettings settings;
  settings.width = 8;
  settings.height = 8;
  settings.samples = 1;
  settings.background = Color3f(0.5f);
  Frame frame = renderFrame(scene, Camera(), Lighting(), settings);
  EXPECT_FLOAT_EQ(frame.at(4, 4, 0), 0.0f);  // transparent film: the background is not in RGB
  EXPECT_FLOAT_EQ(frame.at(4, 4, 3), 0.0f);
  settings.opaqueBackground = true;  // a plate: the background in RGB, A = 1
  frame = renderFrame(scene, Camera(), Lighting(), settings);
  EXPECT_FLOAT_EQ(frame.at(4, 4, 0), 0.5f);
  EXPECT_FLOAT_EQ(frame.at(4, 4, 3), 1.0f);
}

TEST(Render, WireframeDrawsTriangleEdgesOverTheShading) {
  mesh::EmbreeDevice device;
  Scene scene(device);
  int box = scene.addPrototype(single(mesh::makeBox(Vec3f(2, 2, 2))));
  scene.addInstance(box, Mat44f(), Color3f(0.8f), 1);
  scene.commit();
  Camera camera;
  camera.eye = Vec3f(0, 0, 5);
  camera.lookAt = Vec3f(0, 0, 0);
  RenderSettings settings;
  settings.width = 64;
  settings.height = 64;
  settings.samples = 4;
  Light sun;
  sun.type = LightType::Sun;
  sun.direction = Vec3f(0, 0, -1);
  sun.intensity = Color3f(3);
  Frame shaded = renderFrame(scene, camera, lit(sun), settings);
  settings.view = View::Wireframe;
  Frame wire = renderFrame(scene, camera, lit(sun), settings);
  // The front face is flat: shaded, its centre and a point off its diagonal look the same; the
  // wireframe darkens the face's edges and its diagonal, not the rest.
  int darker = 0, same = 0;
  for (int y = 20; y < 44; ++y)
    for (int x = 20; x < 44; ++x) {
      if (wire.at(x, y, 0) < shaded.at(x, y, 0) * 0.6f) ++darker;
      else if (wire.at(x, y, 0) == shaded.at(x, y, 0)) ++same;
    }
  EXPECT_GT(darker, 10);       // a diagonal line crosses the face
  EXPECT_GT(same, 24 * 24 / 2);  // most of the face is untouched
}

TEST(Render, DeformableMeshIsUpdatedInPlaceBesideInstances) {
  mesh::EmbreeDevice device;
  Scene scene(device);
  int ground = scene.addPrototype(single(mesh::makePlane(10)));
  scene.addInstance(ground, translation(Vec3f(0, -1, 0)), Color3f(0.5f), 1);
  mesh::TriangleMesh ball = mesh::makeSphere(0.5f, 32);
  int mesh = scene.addDeformableMesh(ball, 2);
  scene.commit();
  Camera camera;
  camera.eye = Vec3f(0, 0, 4);
  camera.lookAt = Vec3f(0, 0, 0);
  RenderSettings settings;
  settings.width = 64;
  settings.height = 48;
  settings.samples = 1;
  Light sun;
  sun.type = LightType::Sun;
  sun.direction = Vec3f(0, -1, -1).normalized();
  sun.intensity = Color3f(3);
  Frame before = renderFrame(scene, camera, lit(sun), settings);
  EXPECT_NEAR(before.at(32, 24, 4), 3.5f, 0.02f);  // the ball's front, 3.5 m away
  // Move every vertex 1 m to the right: the centre now sees the ground far behind.
  std::vector<Vec3f> moved = ball.positions;
  for (Vec3f& p : moved) p.x += 1;
  scene.updateDeformableMesh(mesh, moved, ball.normals);
  scene.commit();
  Frame after = renderFrame(scene, camera, lit(sun), settings);
  EXPECT_GT(after.at(32, 24, 4), 5.0f);
  Vec2f shifted = project(camera, 64, 48, Vec3f(1, 0, 0.5f));
  EXPECT_NEAR(after.at(static_cast<int>(shifted.x), static_cast<int>(shifted.y), 4), 3.5f, 0.1f);
  std::vector<Vec3f> wrongSize(3);
  EXPECT_THROW(scene.updateDeformableMesh(mesh, wrongSize, wrongSize), RenderError);
}
