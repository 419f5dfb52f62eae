// The renderer's shading: textures (mip chains, PNG decoding, the lat-long mapping), the AOV
// channels, materials (base-colour textures, alpha masks, normal maps, skin) and lights (spot, area,
// environment, ambient occlusion).
#include "mesh/primitives.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/texture.h"
#include "render_test_support.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

using namespace hf;
using namespace hf::render;
using render::testing::lit;
using render::testing::project;
using render::testing::single;
using render::testing::translation;

#if defined(__SANITIZE_ADDRESS__)
// OpenImageIO 2.4's PNG reader copies its error message into a std::string inside libpng's read
// callback, and libpng longjmps out of it on a truncated or corrupt file, skipping the string's
// destructor: a leak inside the library, which the corrupt-texture tests trigger. The suppression
// below names that frame; it only matches with full malloc stacks (slower, so only this program).
extern "C" const char* __lsan_default_suppressions() { return "leak:OpenImageIO_v2_4::PNGInput::PngReadCallback\n"; }
extern "C" const char* __asan_default_options() { return "fast_unwind_on_malloc=0"; }
#endif

namespace {

// A camera straight down the -Z axis at a unit quad (or plane) in z = 0 facing +Z.
struct FacingScene {
  mesh::EmbreeDevice device;
  Scene scene{device};
  Camera camera;
  RenderSettings settings;
  Lighting lighting;
  FacingScene() {
    camera.eye = Vec3f(0, 0, 2);
    camera.lookAt = Vec3f(0, 0, 0);
    camera.fovDegrees = 40;
    settings.width = 32;
    settings.height = 32;
    settings.samples = 4;
    lighting.ambient = Color3f(0);
    lighting.occlusionRadius = 0;
  }
  // A square wall of side `size` in z = 0, facing the camera, uvs (0,0) top-left to (1,1).
  static mesh::TriangleMesh wall(float size) {
    mesh::TriangleMesh m;
    float h = size / 2;
    m.positions = {Vec3f(-h, h, 0), Vec3f(h, h, 0), Vec3f(h, -h, 0), Vec3f(-h, -h, 0)};
    m.normals.assign(4, Vec3f(0, 0, 1));
    m.uvs = {Vec2f(0, 0), Vec2f(1, 0), Vec2f(1, 1), Vec2f(0, 1)};
    m.indices = {0, 3, 2, 0, 2, 1};
    m.name = "wall";
    return m;
  }
  float channel(const Frame& f, int x, int y, const char* name) const {
    int c = f.channelIndex(name);
    EXPECT_GE(c, 0) << name;
    return c < 0 ? 0.0f : f.at(x, y, static_cast<std::size_t>(c));
  }
};

// A PNG of w x h RGBA pixels (8-bit), encoded in memory through OpenImageIO's writer on disk.
std::shared_ptr<mesh::TextureImage> pngImage(int w, int h, const std::vector<unsigned char>& rgba, const std::string& name);

}  // namespace

TEST(Texture, MipChainAveragesAndLookupsFilter) {
  // 4x2 texture: left half black, right half white.
  std::vector<Rgba> pixels(8);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) pixels[y * 4 + x] = x < 2 ? Rgba{0, 0, 0, 1} : Rgba{1, 1, 1, 1};
  Texture t(4, 2, pixels);
  EXPECT_EQ(t.levelCount(), 3);  // 4x2, 2x1, 1x1
  EXPECT_FLOAT_EQ(t.sample(0.125f, 0.25f, 0).r, 0.0f);  // a texel centre
  EXPECT_FLOAT_EQ(t.sample(0.875f, 0.75f, 0).r, 1.0f);
  EXPECT_FLOAT_EQ(t.sample(0.5f, 0.5f, 0).r, 0.5f);     // between the halves: bilinear
  EXPECT_FLOAT_EQ(t.sample(0.3f, 0.3f, 2).r, 0.5f);     // the last level is the mean
  EXPECT_FLOAT_EQ(t.sample(0.3f, 0.3f, 99).r, 0.5f);
  EXPECT_NEAR(t.sample(0.125f, 0.25f, 1.5f).r, 0.5f * 0.25f + 0.5f * 0.5f, 1e-6f);  // between levels 1 and 2
  // Repeat wraps, clamp holds the edge.
  EXPECT_FLOAT_EQ(t.sample(1.125f, 0.25f, 0).r, 0.0f);
  EXPECT_FLOAT_EQ(t.sample(1.125f, 0.25f, 0, Texture::Wrap::Clamp).r, 1.0f);
  EXPECT_FLOAT_EQ(Texture::lodForFootprint(0.5f), 0.0f);
  EXPECT_FLOAT_EQ(Texture::lodForFootprint(8.0f), 3.0f);
  EXPECT_THROW(Texture(0, 1, {}), RenderError);
  EXPECT_THROW(Texture(2, 2, std::vector<Rgba>(3)), RenderError);
}

TEST(Texture, DecodesPngFromMemoryWithSrgbToLinear) {
  auto image = pngImage(2, 1, {0, 0, 0, 255, 188, 188, 188, 128}, "grey.png");
  auto colour = Texture::decode(*image, Texture::Encoding::Srgb);
  EXPECT_EQ(colour->width(), 2);
  EXPECT_NEAR(colour->sample(0.75f, 0.5f, 0).r, 0.5029f, 2e-3f);  // sRGB 188 -> linear ~0.503
  EXPECT_NEAR(colour->sample(0.75f, 0.5f, 0).a, 128.0f / 255.0f, 1e-4f);  // alpha stays linear
  auto raw = Texture::decode(*image, Texture::Encoding::Linear);
  EXPECT_NEAR(raw->sample(0.75f, 0.5f, 0).r, 188.0f / 255.0f, 1e-4f);
  mesh::TextureImage broken = *image;
  broken.encoded.resize(20);
  broken.name = "cut.png";
  try {
    Texture::decode(broken, Texture::Encoding::Srgb);
    FAIL() << "a truncated PNG decoded";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("cut.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Texture::read("/nonexistent/env.exr", Texture::Encoding::Linear), RenderError);
}

TEST(Texture, LatLongMappingFollowsTheEnvironmentConvention) {
  Vec2f back = latLongCoordinates(Vec3f(0, 0, -1));
  EXPECT_NEAR(back.x, 0.5f, 1e-6f);
  EXPECT_NEAR(back.y, 0.5f, 1e-6f);
  EXPECT_NEAR(latLongCoordinates(Vec3f(1, 0, 0)).x, 0.75f, 1e-6f);
  EXPECT_NEAR(latLongCoordinates(Vec3f(0, 1, 0)).y, 0.0f, 1e-6f);
  for (Vec3f d : {Vec3f(0.3f, 0.5f, -0.8f), Vec3f(-0.7f, -0.2f, 0.6f)}) {
    d.normalize();
    Vec2f uv = latLongCoordinates(d);
    Vec3f back2 = latLongDirection(uv.x, uv.y);
    EXPECT_NEAR((back2 - d).length(), 0.0f, 1e-5f);
  }
  // A constant environment's diffuse convolution is the constant (cosine-weighted mean).
  Texture constant(16, 8, std::vector<Rgba>(128, Rgba{2, 1, 0.5f, 1}));
  auto irradiance = diffuseConvolution(constant);
  Rgba e = irradiance->sample(0.3f, 0.4f, 0);
  EXPECT_NEAR(e.r, 2.0f, 0.05f);
  EXPECT_NEAR(e.b, 0.5f, 0.02f);
}

TEST(RenderAov, ChannelsAndValuesAtKnownPixels) {
  FacingScene s;
  mesh::Model m;
  m.meshes.push_back(FacingScene::wall(4));  // fills the view
  m.meshes[0].material.baseColor = Color3f(0.25f, 0.5f, 0.75f);
  int p = s.scene.addPrototype(m);
  s.scene.addInstance(p, translation(Vec3f(0, 0, -1)), std::nullopt, 7);  // 3 m from the eye
  s.scene.commit();
  s.settings.aovs = kAovAll;
  Light sun;
  sun.type = LightType::Sun;
  sun.direction = Vec3f(0, 0, -1);
  s.lighting.lights = {sun};
  Frame f = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  EXPECT_EQ(f.channelNames, frameChannels(kAovAll));
  EXPECT_EQ(frameChannels(kAovAll), (std::vector<std::string>{"R", "G", "B", "A", "Z", "N.x", "N.y", "N.z", "P.x", "P.y", "P.z",
                                                              "albedo.R", "albedo.G", "albedo.B", "id"}));
  // The centre pixel: depth 3 along the view axis, normal +Z, on the wall, id 7, albedo the base colour.
  EXPECT_NEAR(s.channel(f, 16, 16, "Z"), 3.0f, 1e-4f);
  EXPECT_NEAR(s.channel(f, 16, 16, "N.z"), 1.0f, 1e-6f);
  EXPECT_NEAR(s.channel(f, 16, 16, "N.x"), 0.0f, 1e-6f);
  EXPECT_NEAR(s.channel(f, 16, 16, "P.z"), -1.0f, 1e-5f);
  EXPECT_NEAR(s.channel(f, 16, 16, "P.x"), 0.0f, 0.1f);
  EXPECT_EQ(s.channel(f, 16, 16, "id"), 7.0f);
  EXPECT_NEAR(s.channel(f, 16, 16, "albedo.G"), 0.5f, 1e-6f);
  // A corner pixel: Z is along the view axis, so the same 3 m everywhere on the wall.
  EXPECT_NEAR(s.channel(f, 0, 0, "Z"), 3.0f, 1e-4f);
  EXPECT_LT(s.channel(f, 0, 0, "P.x"), -0.9f);   // left ...
  EXPECT_GT(s.channel(f, 0, 0, "P.y"), 0.9f);    // ... and up
  // worldToScreen takes each pixel's P to that pixel.
  Mat44f toScreen = worldToScreen(s.camera, 32, 32);
  for (auto [x, y] : {std::pair{0, 0}, std::pair{16, 16}, std::pair{31, 5}, std::pair{7, 29}}) {
    Vec3f world(s.channel(f, x, y, "P.x"), s.channel(f, x, y, "P.y"), s.channel(f, x, y, "P.z"));
    Imath::V4f h = Imath::V4f(world.x, world.y, world.z, 1) * toScreen;
    float sx = h.x / h.w, sy = h.y / h.w;
    EXPECT_NEAR((sx + 1) * 0.5f * 32, x + 0.5f, 0.6f);
    EXPECT_NEAR((1 - sy) * 0.5f * 32, y + 0.5f, 0.6f);
    EXPECT_NEAR(h.z / h.w, 1.0f / 3.0f, 1e-4f);
  }
  // worldToCamera: RenderMan's camera space, +Z forward: the wall's centre at z = +3.
  Vec3f c = transformPoint(worldToCamera(s.camera), Vec3f(0, 0, -1));
  EXPECT_NEAR(c.z, 3.0f, 1e-5f);
  EXPECT_NEAR(c.x, 0.0f, 1e-5f);
  // Where nothing is hit: Z the finite background depth, id 0, normal 0.
  FacingScene empty;
  empty.scene.commit();
  empty.settings.aovs = kAovAll;
  Frame none = renderFrame(empty.scene, empty.camera, empty.lighting, empty.settings);
  EXPECT_EQ(empty.channel(none, 3, 3, "Z"), kBackgroundDepth);
  EXPECT_EQ(empty.channel(none, 3, 3, "id"), 0.0f);
  EXPECT_EQ(empty.channel(none, 3, 3, "N.z"), 0.0f);
  RenderSettings bad = s.settings;
  bad.aovs = 1u << 9;
  EXPECT_THROW(renderFrame(s.scene, s.camera, s.lighting, bad), RenderError);
}

TEST(RenderMaterial, BaseColourTextureIsSampledAtTheUvs) {
  FacingScene s;
  mesh::Model m;
  m.meshes.push_back(FacingScene::wall(1.2f));
  // Left half red, right half blue (sRGB 255 -> linear 1).
  std::vector<unsigned char> rgba;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) rgba.insert(rgba.end(), {static_cast<unsigned char>(x < 4 ? 255 : 0), 0, static_cast<unsigned char>(x < 4 ? 0 : 255), 255});
  m.meshes[0].material.baseColorTexture = pngImage(8, 8, rgba, "halves.png");
  m.meshes[0].material.baseColor = Color3f(1, 1, 1);
  int p = s.scene.addPrototype(m);
  s.scene.addInstance(p, Mat44f(), std::nullopt, 1);
  s.scene.commit();
  s.settings.aovs = kAovAlbedo;
  s.lighting.ambient = Color3f(1);  // a constant white environment: colour = albedo (+ a little specular)
  Frame f = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  EXPECT_GT(s.channel(f, 12, 16, "albedo.R"), 0.99f);
  EXPECT_LT(s.channel(f, 12, 16, "albedo.B"), 0.01f);
  EXPECT_GT(s.channel(f, 20, 16, "albedo.B"), 0.99f);
  EXPECT_GT(f.at(12, 16, 0), 5 * f.at(12, 16, 2));
  EXPECT_GT(f.at(20, 16, 2), 5 * f.at(20, 16, 0));
  // An image that does not decode is an error of the mesh, named.
  mesh::Model broken = m;
  auto bad = std::make_shared<mesh::TextureImage>(*m.meshes[0].material.baseColorTexture);
  bad->encoded.resize(10);
  broken.meshes[0].material.baseColorTexture = bad;
  try {
    s.scene.addPrototype(broken);
    FAIL() << "a broken texture was accepted";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("wall"), std::string::npos) << e.what();
  }
}

TEST(RenderMaterial, AlphaMaskCutsOutSurfacesAndTheirShadows) {
  FacingScene s;
  // A card in front of a wall: its left half is cut out by alpha.
  mesh::Model card;
  card.meshes.push_back(FacingScene::wall(1.0f));
  std::vector<unsigned char> rgba;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) rgba.insert(rgba.end(), {200, 200, 200, static_cast<unsigned char>(x < 2 ? 0 : 255)});
  card.meshes[0].material.baseColorTexture = pngImage(4, 4, rgba, "cut.png");
  card.meshes[0].material.alphaMode = mesh::AlphaMode::Mask;
  card.meshes[0].material.alphaCutoff = 0.5f;
  mesh::Model back;
  back.meshes.push_back(FacingScene::wall(6.0f));
  int c = s.scene.addPrototype(card), b = s.scene.addPrototype(back);
  s.scene.addInstance(c, translation(Vec3f(0, 0, 0.5f)), std::nullopt, 1);
  s.scene.addInstance(b, Mat44f(), std::nullopt, 2);
  s.scene.commit();
  s.settings.aovs = kAovId;
  Light lamp;  // straight from the camera: the card's shadow falls on the wall behind it
  lamp.type = LightType::Sun;
  lamp.direction = Vec3f(0.3f, 0, -1).normalized();
  lamp.intensity = Color3f(3);
  s.lighting.lights = {lamp};
  Frame f = renderFrame(s.scene, s.camera, s.lighting, s.settings);
  EXPECT_EQ(s.channel(f, 20, 16, "id"), 1.0f);  // the card's opaque right half
  EXPECT_EQ(s.channel(f, 12, 16, "id"), 2.0f);  // through the cut-out: the wall
  // Without the mask the card is whole.
  mesh::Model opaque = card;
  opaque.meshes[0].material.alphaMode = mesh::AlphaMode::Opaque;
  FacingScene t;
  int o = t.scene.addPrototype(opaque);
  t.scene.addInstance(o, translation(Vec3f(0, 0, 0.5f)), std::nullopt, 1);
  t.scene.commit();
  t.settings.aovs = kAovId;
  Frame g = renderFrame(t.scene, t.camera, t.lighting, t.settings);
  EXPECT_EQ(t.channel(g, 12, 16, "id"), 1.0f);
}

TEST(RenderMaterial, NormalMapTiltsTheShading) {
  // A flat wall lit from the right: a normal map tilting normals to +x (right) brightens it.
  auto render = [](bool withMap) {
    FacingScene s;
    mesh::Model m;
    m.meshes.push_back(FacingScene::wall(3.0f));
    if (withMap) {
      // n = normalize(0.5, 0, 1) in tangent space: +x is +u, the image's right.
      std::vector<unsigned char> rgba;
      for (int i = 0; i < 16; ++i) rgba.insert(rgba.end(), {static_cast<unsigned char>(255 * (0.5f * 0.447f + 0.5f)), 128, static_cast<unsigned char>(255 * (0.5f * 0.894f + 0.5f)), 255});
      m.meshes[0].material.normalTexture = pngImage(4, 4, rgba, "tilt.png");
    }
    int p = s.scene.addPrototype(m);
    s.scene.addInstance(p, Mat44f(), std::nullopt, 1);
    s.scene.commit();
    s.settings.aovs = kAovNormal;
    Light sun;
    sun.type = LightType::Sun;
    sun.direction = Vec3f(-1, 0, -0.3f).normalized();  // travelling left: the light is on the right
    sun.intensity = Color3f(3);
    s.lighting.lights = {sun};
    Frame f = renderFrame(s.scene, s.camera, s.lighting, s.settings);
    return std::pair{f.at(16, 16, 0), s.channel(f, 16, 16, "N.x")};
  };
  auto [flat, flatNx] = render(false);
  auto [mapped, mappedNx] = render(true);
  EXPECT_NEAR(flatNx, 0.0f, 1e-6f);
  EXPECT_NEAR(mappedNx, 0.447f, 0.02f);
  EXPECT_GT(mapped, flat * 1.3f);
}

TEST(RenderMaterial, SkinWrapsLightPastTheTerminator) {
  // A finger-sized sphere (1 cm) lit from its side: at the terminator Lambert is dark, the skin's
  // wrap is not (its shadow rays skip the few millimetres of their start), and the wrapped light
  // takes the subsurface tint.
  auto render = [](mesh::ShadingModel shading) {
    FacingScene s;
    s.camera.eye = Vec3f(0, 0, 0.0333f);
    mesh::Model m;
    m.meshes.push_back(mesh::makeSphere(0.01f, 64));
    m.meshes[0].material.baseColor = Color3f(0.8f);
    m.meshes[0].material.shading = shading;
    m.meshes[0].material.wrap = 0.5f;
    m.meshes[0].material.subsurfaceColor = Color3f(1, 0.3f, 0.2f);
    int p = s.scene.addPrototype(m);
    s.scene.addInstance(p, Mat44f(), std::nullopt, 1);
    s.scene.commit();
    Light sun;
    sun.type = LightType::Sun;
    sun.direction = Vec3f(-1, 0, 0);  // from the right: the terminator runs down the middle
    sun.intensity = Color3f(3);
    s.lighting.lights = {sun};
    return renderFrame(s.scene, s.camera, s.lighting, s.settings);
  };
  Frame lambert = render(mesh::ShadingModel::Standard), skin = render(mesh::ShadingModel::Skin);
  // Just left of the centre, facing away from the light a little.
  EXPECT_LT(lambert.at(14, 16, 0), 0.01f);
  EXPECT_GT(skin.at(14, 16, 0), 0.05f);
  EXPECT_GT(skin.at(14, 16, 0), 2 * skin.at(14, 16, 2));  // tinted
}

TEST(RenderLight, SpotConeAreaSideAndEnvironment) {
  auto floorScene = [](FacingScene& s) {
    mesh::Model m;
    m.meshes.push_back(mesh::makePlane(20));
    int p = s.scene.addPrototype(m);
    s.scene.addInstance(p, Mat44f(), std::nullopt, 1);
    s.scene.commit();
    s.camera.eye = Vec3f(0, 6, 0.01f);  // looking straight down at the floor
    s.camera.lookAt = Vec3f(0, 0, 0);
    s.camera.fovDegrees = 60;
  };
  {
    FacingScene s;
    floorScene(s);
    Light spot;
    spot.type = LightType::Spot;
    spot.position = Vec3f(0, 2, 0);
    spot.direction = Vec3f(0, -1, 0);
    spot.coneAngleDegrees = 20;
    spot.coneSoftnessDegrees = 0;
    spot.intensity = Color3f(10);
    s.lighting.lights = {spot};
    Frame f = renderFrame(s.scene, s.camera, s.lighting, s.settings);
    // tan(20 deg) * 2 m = 0.73 m lit radius; the view spans tan(30) * 6 = 3.46 m each side.
    EXPECT_GT(f.at(16, 16, 0), 0.1f);
    EXPECT_EQ(f.at(16 + 6, 16, 0), 0.0f);  // 1.3 m from the centre: outside the cone
  }
  {
    FacingScene s;
    floorScene(s);
    Light area;
    area.type = LightType::Area;
    area.position = Vec3f(-0.5f, 1, -0.5f);
    area.edgeU = Vec3f(1, 0, 0);
    area.edgeV = Vec3f(0, 0, 1);  // u x v = -y: it shines down onto the floor
    area.intensity = Color3f(2);
    s.lighting.lights = {area};
    Frame down = renderFrame(s.scene, s.camera, s.lighting, s.settings);
    std::swap(s.lighting.lights[0].edgeU, s.lighting.lights[0].edgeV);  // now it shines up
    Frame up = renderFrame(s.scene, s.camera, s.lighting, s.settings);
    EXPECT_GT(down.at(16, 16, 0), 0.1f);
    EXPECT_EQ(up.at(16, 16, 0), 0.0f);
    // A point light of the same intensity at the centre gives nearly the same light below it.
    Light point;
    point.type = LightType::Point;
    point.position = Vec3f(0, 1, 0);
    point.intensity = Color3f(2);
    s.lighting.lights = {point};
    Frame p = renderFrame(s.scene, s.camera, s.lighting, s.settings);
    EXPECT_NEAR(down.at(16, 16, 0), p.at(16, 16, 0), 0.25f * p.at(16, 16, 0));
  }
  {
    // An environment: sky blue above, black below; a floor facing up sees only the sky.
    FacingScene s;
    floorScene(s);
    std::vector<Rgba> env(32 * 16);
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 32; ++x) env[y * 32 + x] = y < 8 ? Rgba{0.2f, 0.4f, 1.0f, 1} : Rgba{0, 0, 0, 1};
    s.lighting.environment = std::make_shared<Texture>(32, 16, env);
    s.lighting.occlusionRadius = 0.5f;
    Frame f = renderFrame(s.scene, s.camera, s.lighting, s.settings);
    EXPECT_GT(f.at(16, 16, 2), 0.3f);
    EXPECT_GT(f.at(16, 16, 2), 2 * f.at(16, 16, 0));
    Lighting bad = s.lighting;
    bad.occlusionSamples = 0;
    EXPECT_THROW(renderFrame(s.scene, s.camera, bad, s.settings), RenderError);
    bad = s.lighting;
    bad.occlusionRadius = -1;
    EXPECT_THROW(renderFrame(s.scene, s.camera, bad, s.settings), RenderError);
  }
}

TEST(RenderLight, AnAreaLightsShadowIsSoftWhereAPointLightsIsHard) {
  // A small box between a floor and the light, seen from above: count the floor pixels that are
  // neither lit nor dark (the penumbra), against the same frame without the box.
  auto penumbra = [](const Light& light) {
    auto render = [&](bool blocker) {
      mesh::EmbreeDevice device;
      Scene scene(device);
      int floor = scene.addPrototype(single(mesh::makePlane(10)));
      scene.addInstance(floor, Mat44f(), std::nullopt, 1);
      if (blocker) scene.addInstance(scene.addPrototype(single(mesh::makeBox(Vec3f(0.3f, 0.05f, 0.3f)))), translation(Vec3f(0, 0.5f, 0)), std::nullopt, 2);
      scene.commit();
      Camera camera;
      camera.eye = Vec3f(0, 3, 0.01f);
      camera.lookAt = Vec3f(0, 0, 0);
      camera.fovDegrees = 50;
      RenderSettings settings;
      settings.width = settings.height = 64;
      settings.samples = 16;
      Lighting lighting = lit(light, Color3f(0));
      return renderFrame(scene, camera, lighting, settings);
    };
    Frame open = render(false), shadowed = render(true);
    int between = 0, dark = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        float lit = open.at(x, y, 1), v = shadowed.at(x, y, 1);
        if (!(lit > 0)) continue;
        if (v < 0.05f * lit) ++dark;
        else if (v < 0.95f * lit) ++between;
      }
    return std::pair{between, dark};
  };
  Light point;
  point.type = LightType::Point;
  point.position = Vec3f(0, 1, 0);
  point.intensity = Color3f(2);
  Light area = point;
  area.type = LightType::Area;
  area.position = Vec3f(-0.4f, 1, -0.4f);
  area.edgeU = Vec3f(0.8f, 0, 0);
  area.edgeV = Vec3f(0, 0, 0.8f);  // u x v = -y: down onto the floor
  auto [pointBetween, pointDark] = penumbra(point);
  auto [areaBetween, areaDark] = penumbra(area);
  EXPECT_GT(pointDark, 20);                     // the point light's shadow has a core
  EXPECT_GT(areaBetween, 3 * pointBetween + 10);  // the area light's is mostly penumbra
  EXPECT_LT(areaDark, pointDark);
}

TEST(RenderLight, AmbientOcclusionDarkensContactAndStaysDeterministic) {
  mesh::EmbreeDevice device;
  Scene scene(device);
  int floor = scene.addPrototype(single(mesh::makePlane(10)));
  int ball = scene.addPrototype(single(mesh::makeSphere(0.5f)));
  scene.addInstance(floor, Mat44f(), std::nullopt, 1);
  scene.addInstance(ball, translation(Vec3f(0, 0.5f, 0)), std::nullopt, 2);
  scene.commit();
  Camera camera;
  camera.eye = Vec3f(0, 3, 3);
  camera.lookAt = Vec3f(0, 0, 0);
  RenderSettings settings;
  settings.width = 64;
  settings.height = 48;
  settings.samples = 16;
  Lighting lighting;
  lighting.ambient = Color3f(1);
  lighting.occlusionRadius = 0.5f;
  lighting.occlusionSamples = 2;
  Frame f = renderFrame(scene, camera, lighting, settings);
  Vec2f contact = project(camera, 64, 48, Vec3f(0.55f, 0, 0));  // beside the ball's foot
  Vec2f open = project(camera, 64, 48, Vec3f(1.8f, 0, 0.5f));
  EXPECT_LT(f.at(static_cast<int>(contact.x), static_cast<int>(contact.y), 1), 0.75f * f.at(static_cast<int>(open.x), static_cast<int>(open.y), 1));
  Frame one, two;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = renderFrame(scene, camera, lighting, settings);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two = renderFrame(scene, camera, lighting, settings);
  }
  EXPECT_EQ(std::memcmp(one.pixels.data(), two.pixels.data(), one.pixels.size() * sizeof(float)), 0);
}

namespace {
std::shared_ptr<mesh::TextureImage> pngImage(int w, int h, const std::vector<unsigned char>& rgba, const std::string& name) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() / ("hf_render_test_" + std::to_string(::getpid()) + "_" + name);
  {
    std::unique_ptr<OIIO::ImageOutput> out = OIIO::ImageOutput::create(file.string());
    OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:UnassociatedAlpha", 1);  // the bytes as given, not un-premultiplied
    EXPECT_TRUE(out && out->open(file.string(), spec) && out->write_image(OIIO::TypeDesc::UINT8, rgba.data()) && out->close());
  }
  auto image = std::make_shared<mesh::TextureImage>();
  image->name = name;
  image->mimeType = "image/png";
  std::ifstream in(file, std::ios::binary);
  image->encoded.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  std::filesystem::remove(file);
  return image;
}
}  // namespace
