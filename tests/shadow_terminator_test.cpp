// The shadow terminator on smooth-shaded coarse meshes: a low-poly sphere lit from the side must
// be lit wherever its smooth shading faces the light, whichever way its flat triangles face, and
// dark (bar the skin's wrap) wherever it does not; the lit/shadow boundary follows the smooth
// shading, not the triangles (docs/rendering.md, "Shadow terminator").
#include "mesh/primitives.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

using namespace hf;
using namespace hf::render;

namespace {

// Unit vector towards the sun: nearly square to the view (+Z towards the camera), so that the
// terminator crosses the visible disc from top to bottom, obliquely to the sphere's facets.
const Vec3f kToLight = Vec3f(1.0f, 0.45f, 0.12f).normalized();

struct Counts {
  int lit = 0;                  // pixels whose shading normal faces the light by more than the margin
  int shadowedWhereLit = 0;     // ... and that get no light
  int dark = 0;                 // pixels facing away by more than the margin (plus the wrap)
  int litWhereDark = 0;         // ... and that get light all the same
  std::vector<int> boundary;    // per row crossing the terminator: the first unlit column from the lit side
};

// A camera on +Z looking at a sphere of `radius` at the origin, 128 x 128, one sample per pixel (so
// that the N AOV is the normal the colour was shaded with), no ambient, one sun.
struct TerminatorScene {
  mesh::EmbreeDevice device;
  Scene scene{device};
  Camera camera;
  RenderSettings settings;
  Lighting lighting;
  float wrap = 0;

  TerminatorScene(mesh::TriangleMesh sphere, float radius, mesh::ShadingModel shading, const Mat44f& placement = Mat44f()) {
    sphere.material.baseColor = Color3f(0.8f);
    sphere.material.shading = shading;
    sphere.material.wrap = 0.35f;
    sphere.material.roughness = 1.0f;  // a dull surface: the colour is the diffuse (and wrap) term
    wrap = shading == mesh::ShadingModel::Skin ? 0.35f : 0.0f;
    int p = scene.addPrototype(render::testing::single(std::move(sphere)));
    scene.addInstance(p, placement, std::nullopt, 1);
    scene.commit();
    camera.eye = Vec3f(0, 0, 6 * radius);
    camera.lookAt = Vec3f(0, 0, 0);
    camera.fovDegrees = 24;
    settings.width = settings.height = 128;
    settings.samples = 1;
    settings.aovs = kAovNormal;
    Light sun;
    sun.type = LightType::Sun;
    sun.direction = -kToLight;
    sun.intensity = Color3f(3);
    lighting = render::testing::lit(sun, Color3f(0));
  }

  // Renders and counts, with `margin` on the cosine between the shading normal and the light.
  Counts measure(float margin) const {
    Frame f = renderFrame(scene, camera, lighting, settings);
    const auto nx = static_cast<std::size_t>(f.channelIndex("N.x"));
    Counts c;
    for (int y = 0; y < f.height; ++y) {
      std::optional<int> firstLit, firstDarkAfterLit;
      for (int x = f.width - 1; x >= 0; --x) {  // from the lit side (+X) across
        if (f.at(x, y, 3) < 1.0f) continue;     // background or silhouette
        const Vec3f n(f.at(x, y, nx), f.at(x, y, nx + 1), f.at(x, y, nx + 2));
        const float cosine = n ^ kToLight;
        const bool lit = f.at(x, y, 0) > 1e-4f;
        if (cosine > margin) {
          ++c.lit;
          c.shadowedWhereLit += lit ? 0 : 1;
        }
        if (cosine < -(wrap + margin)) {
          ++c.dark;
          c.litWhereDark += lit ? 1 : 0;
        }
        if (lit && !firstLit) firstLit = x;
        if (!lit && firstLit && !firstDarkAfterLit) firstDarkAfterLit = x;
      }
      if (firstDarkAfterLit) c.boundary.push_back(*firstDarkAfterLit);
    }
    return c;
  }
};

// The largest change of the boundary's column from one row to the next, less the sphere's own
// curvature (the mean change over three rows): a sawtooth jumps by a triangle's width, a smooth
// curve by under a pixel or two.
int boundaryJump(const std::vector<int>& boundary) {
  int worst = 0;
  for (std::size_t i = 2; i < boundary.size(); ++i) worst = std::max(worst, std::abs(boundary[i] - 2 * boundary[i - 1] + boundary[i - 2]));
  return worst;
}

}  // namespace

TEST(ShadowTerminator, CoarseSphereIsLitWhereverItsShadingFacesTheLight) {
  // 12 slices, 6 stacks: facets of 30 degrees, each spanning many pixels.
  TerminatorScene s(mesh::makeSphere(0.5f, 12), 0.5f, mesh::ShadingModel::Standard);
  Counts c = s.measure(0.03f);
  ASSERT_GT(c.lit, 2000);
  ASSERT_GT(c.dark, 2000);
  EXPECT_EQ(c.shadowedWhereLit, 0) << "pixels facing the light by their shading normal but shadowed by their own facet";
  EXPECT_EQ(c.litWhereDark, 0) << "light leaking past the terminator";
  ASSERT_GT(c.boundary.size(), 60u);
  EXPECT_LE(boundaryJump(c.boundary), 3) << "sawtooth terminator";
}

TEST(ShadowTerminator, CoarseFingerOfSkinIsLitUpToItsSmoothTerminator) {
  // A finger-sized coarse sphere (8 mm radius, facets about 4 mm across) of skin: lit wherever the
  // shading faces the light, and the boundary within the wrap (where the skin the wrapped light
  // would cross gets too thick, over the pixel's samples) stays smooth.
  TerminatorScene s(mesh::makeSphere(0.008f, 12), 0.008f, mesh::ShadingModel::Skin);
  s.settings.samples = 16;
  Counts c = s.measure(0.03f);  // the margin: N is the nearest sample's, the colour all 16 samples
  ASSERT_GT(c.lit, 2000);
  EXPECT_EQ(c.shadowedWhereLit, 0) << "skin facing the light by its shading normal but shadowed by its own facet";
  EXPECT_EQ(c.litWhereDark, 0) << "light leaking past the wrap";
  ASSERT_GT(c.boundary.size(), 60u);
  EXPECT_LE(boundaryJump(c.boundary), 3) << "sawtooth terminator";
}

// Pixels of `f` (rendered with the N AOV) whose shading normal is past the terminator but within the
// wrap, by `margin`: how many, and how many of them get light.
struct WrapBand {
  int pixels = 0, lit = 0;
};
WrapBand wrapBand(const Frame& f, float wrap, float margin) {
  const auto nx = static_cast<std::size_t>(f.channelIndex("N.x"));
  WrapBand band;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      if (f.at(x, y, 3) < 1.0f) continue;
      const float cosine = Vec3f(f.at(x, y, nx), f.at(x, y, nx + 1), f.at(x, y, nx + 2)) ^ kToLight;
      if (cosine > -margin || cosine < -(wrap - margin)) continue;
      ++band.pixels;
      band.lit += f.at(x, y, 0) > 1e-4f ? 1 : 0;
    }
  return band;
}

TEST(ShadowTerminator, CoarseArmOfSkinWrapsTheLightAllTheWayRound) {
  // An arm-sized coarse sphere of skin (4 cm radius, facets about 1 cm across, like the default
  // hand's forearm): the wrapped light reaches as far past the terminator as the wrap says, and its
  // edge follows the smooth shading. (A shadow ray that went on into the body it wraps around was
  // cut off by the far side's flat triangles a few degrees past the terminator, along the
  // triangles: the scalloped line of the elbow close-ups. Measured on that code: 927 of the band's
  // 1,546 pixels lit.)
  TerminatorScene s(mesh::makeSphere(0.04f, 24), 0.04f, mesh::ShadingModel::Skin);
  s.settings.samples = 4;
  const Frame f = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  const WrapBand band = wrapBand(f, s.wrap, 0.03f);
  ASSERT_GT(band.pixels, 1000);
  EXPECT_EQ(band.lit, band.pixels) << "wrapped skin shadowed by its own far side";
  Counts c = s.measure(0.03f);
  EXPECT_EQ(c.shadowedWhereLit, 0);
  EXPECT_EQ(c.litWhereDark, 0) << "light leaking past the wrap";
  ASSERT_GT(c.boundary.size(), 60u);
  EXPECT_LE(boundaryJump(c.boundary), 3) << "scalloped wrap edge";
}

TEST(ShadowTerminator, WrappedLightIsShadowedByWhatStandsInFront) {
  // The same skin sphere behind a wall that hides it from the sun: nothing is lit, the wrap
  // included (the wrap's shadow rays are tilted to graze the skin, not let through).
  mesh::TriangleMesh sphere = mesh::makeSphere(0.04f, 12);
  sphere.material.shading = mesh::ShadingModel::Skin;
  sphere.material.wrap = 0.35f;
  mesh::EmbreeDevice device;
  Scene scene(device);
  mesh::Model ball, wall;
  ball.meshes.push_back(std::move(sphere));
  wall.meshes.push_back(mesh::makePlane(2));
  scene.addInstance(scene.addPrototype(ball), Mat44f(), std::nullopt, 1);
  Mat44f turn;
  turn.setAxisAngle(Vec3f(0, 0, 1), 1.5707963f);  // the plane y = 0 turned to x = 0 (row vectors: turned, then moved)
  scene.addInstance(scene.addPrototype(wall), turn * render::testing::translation(Vec3f(0.1f, 0, 0)), std::nullopt, 2);
  scene.commit();
  Camera camera;
  camera.eye = Vec3f(0, 0, 0.24f);
  camera.lookAt = Vec3f(0, 0, 0);
  camera.fovDegrees = 24;
  RenderSettings settings;
  settings.width = settings.height = 64;
  settings.samples = 1;
  Light sun;
  sun.type = LightType::Sun;
  sun.direction = Vec3f(-1, 0, 0);  // from +X, through the wall
  const Frame f = renderFrame(scene, camera, render::testing::lit(sun, Color3f(0)), settings);
  int covered = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      if (f.at(x, y, 3) < 1.0f) continue;
      ++covered;
      EXPECT_LT(f.at(x, y, 0), 1e-4f) << "lit behind the wall at " << x << "," << y;
    }
  EXPECT_GT(covered, 500);
}

TEST(ShadowTerminator, LiftFollowsTheInstanceTransform) {
  // The same sphere, modelled at half size and placed scaled by 2 and turned half-way round: the
  // lift is computed in the model's space and carried to the world (left there, it would point
  // the wrong way).
  Mat44f placement;
  placement.setScale(2.0f);
  Mat44f turn;
  turn.setAxisAngle(Vec3f(0.3f, 1, 0).normalized(), 2.5f);
  TerminatorScene s(mesh::makeSphere(0.25f, 12), 0.5f, mesh::ShadingModel::Standard, placement * turn);
  Counts c = s.measure(0.03f);
  ASSERT_GT(c.lit, 2000);
  EXPECT_EQ(c.shadowedWhereLit, 0);
  EXPECT_EQ(c.litWhereDark, 0);
}

TEST(ShadowTerminator, InwardVertexNormalsLiftTowardsTheViewerAllTheSame) {
  // Surfaces are two-sided: a mesh whose vertex normals point inwards is shaded as if they pointed
  // at the viewer, and its shadow rays are lifted the same way.
  mesh::TriangleMesh sphere = mesh::makeSphere(0.5f, 12);
  for (Vec3f& n : sphere.normals) n = -n;
  TerminatorScene s(std::move(sphere), 0.5f, mesh::ShadingModel::Standard);
  Counts c = s.measure(0.03f);
  ASSERT_GT(c.lit, 2000);
  EXPECT_EQ(c.shadowedWhereLit, 0);
  EXPECT_EQ(c.litWhereDark, 0);
}

TEST(ShadowTerminator, ZeroVertexNormalsFallBackToTheFacet) {
  // Bad input: all-zero vertex normals. The shading falls back to the geometric normal, the lift
  // to none: a faceted sphere, lit by facet, with nothing NaN.
  mesh::TriangleMesh sphere = mesh::makeSphere(0.5f, 12);
  for (Vec3f& n : sphere.normals) n = Vec3f(0.0f);
  TerminatorScene s(std::move(sphere), 0.5f, mesh::ShadingModel::Standard);
  Frame f = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  int lit = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      ASSERT_TRUE(std::isfinite(f.at(x, y, 0)));
      lit += f.at(x, y, 0) > 1e-4f ? 1 : 0;
    }
  EXPECT_GT(lit, 2000);
}

TEST(ShadowTerminator, LiftedShadowRaysStillMeetOtherObjects) {
  // A coarse sphere's shadow on a plane below it, and the plane's shadow rays (a flat mesh: no lift)
  // as before: the point under the sphere is dark, one beside it lit.
  mesh::EmbreeDevice device;
  Scene scene(device);
  mesh::Model sphere, plane;
  sphere.meshes.push_back(mesh::makeSphere(0.5f, 12));
  plane.meshes.push_back(mesh::makePlane(6));
  scene.addInstance(scene.addPrototype(sphere), Mat44f(), std::nullopt, 1);
  scene.addInstance(scene.addPrototype(plane), render::testing::translation(Vec3f(0, -0.6f, 0)), std::nullopt, 2);
  scene.commit();
  Camera camera;
  camera.eye = Vec3f(0, 2, 4);
  camera.lookAt = Vec3f(0, -0.6f, 0);
  camera.fovDegrees = 40;
  RenderSettings settings;
  settings.width = settings.height = 96;
  settings.samples = 4;
  Light sun;
  sun.type = LightType::Sun;
  sun.direction = Vec3f(0, -1, 0);  // straight down: the shadow is right under the sphere
  Lighting lighting = render::testing::lit(sun, Color3f(0));
  Frame f = renderFrame(scene, camera, lighting, settings);
  const Vec2f under = render::testing::project(camera, settings.width, settings.height, Vec3f(0, -0.6f, 0.3f));
  const Vec2f beside = render::testing::project(camera, settings.width, settings.height, Vec3f(1.2f, -0.6f, 0.3f));
  EXPECT_LT(f.at(static_cast<int>(under.x), static_cast<int>(under.y), 0), 1e-4f);
  EXPECT_GT(f.at(static_cast<int>(beside.x), static_cast<int>(beside.y), 0), 0.1f);
}

TEST(ShadowTerminator, SameImageWhateverThePacketWidth) {
  TerminatorScene s(mesh::makeSphere(0.008f, 12), 0.008f, mesh::ShadingModel::Skin);
  s.settings.samples = 4;
  s.settings.packetWidth = 16;
  Frame wide = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  s.settings.packetWidth = 4;
  Frame narrow = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  ASSERT_EQ(wide.pixels.size(), narrow.pixels.size());
  EXPECT_EQ(wide.pixels, narrow.pixels);
}
