// The render stage's interface: a camera, lights and settings in, a frame out. The integrator
// behind it: primary rays; direct light from point, spot, sun and area lights with shadow rays
// (area lights sampled once per pixel sample, stratified); environment light through
// ambient-occlusion rays; Lambert diffuse (wrap lighting for skin) plus GGX specular; AOVs.
//
// Where it lives (the headers other than this one, scene.h, texture.h, frame.h and render_error.h
// are internal to src/render): renderer.cpp checks the settings and starts a frame; camera.{h,cpp}
// the camera model and primary rays; lights.{h,cpp} light records, light sampling and shadow rays,
// the environment; sampling.h random numbers and strata; surface.{h,cpp} the per-lane surface
// records of a packet's hits and texture lookups; brdf.h the shading models; integrator.cpp the
// tiles and the per-packet shading passes; tile_accumulator.h the sums and AOV writes of a tile;
// packet.h Embree's packet calls.
#pragma once

#include "core/math.h"
#include "render/cryptomatte.h"
#include "render/frame.h"
#include "render/scene.h"
#include "render/texture.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace hf::render {

// Which side of the film back a focal length maps onto the image (Maya's film fit, Blender's sensor
// fit): Horizontal, the film back's width spans the image's width (Nuke's and Blender's default for
// a landscape frame); Vertical, its height spans the image's height.
enum class SensorFit { Horizontal, Vertical };

// A camera: a pinhole, or a thin lens when fStop > 0. Its lens is either a vertical field of view
// (fovDegrees, focalLengthMm 0) or a focal length on a film back (focalLengthMm > 0; fovDegrees is
// then ignored): see tanHalfVerticalFov. No focus breathing: the field of view is the same at every
// focus distance (the lens's field focused at infinity), so a thin lens only adds defocus.
struct Camera {
  Vec3f eye{0, 1.2f, 3.5f};
  Vec3f lookAt{0, 0.3f, 0};
  Vec3f up{0, 1, 0};
  float fovDegrees = 40;
  float focalLengthMm = 0;         // > 0: the lens's focal length (millimetres) instead of fovDegrees
  Vec2f filmBackMm{36, 24};        // the film back (sensor) width and height, millimetres
  SensorFit sensorFit = SensorFit::Horizontal;
  float fStop = 0;                 // 0 (or less): a pinhole, everything sharp; else the aperture is focal / fStop wide
  float focusDistance = 0;         // metres along the view axis to the sharp plane; 0: the distance to lookAt
};

// tan(vertical field of view / 2) of `camera` on a width x height image: tan(fov / 2) without a focal
// length; with one, filmBack.x / (2 focal) x height / width (Horizontal fit) or filmBack.y / (2 focal)
// (Vertical fit).
float tanHalfVerticalFov(const Camera& camera, int width, int height);
// The focal length (mm) the lens has on that image: focalLengthMm, or for a field-of-view camera the
// focal length that gives its field of view on the film back with its fit.
float effectiveFocalLengthMm(const Camera& camera, int width, int height);
// The thin lens's aperture radius in metres: focal / fStop / 2 (0 for a pinhole).
float lensRadius(const Camera& camera, int width, int height);
// The distance along the view axis that is sharp: focusDistance, or the eye's distance to lookAt.
float focusDistance(const Camera& camera);

// Why `camera` cannot render a frame, or nullopt: EYE and LOOKAT at the same point, or UP zero or
// parallel to the viewing direction (renderFrame throws RenderError with this message then).
// `check` asks the same of every key and frame of a script's camera (app/shot.h).
std::optional<std::string> cameraProblem(const Camera& camera);

// The script's LIGHT kinds (docs/language.md): POINT, SUN, SPOT, AREA.
enum class LightType { Point, Sun, Spot, Area };

// A light. Radiometry is kept simple and consistent: a Point, Spot or Area light of intensity I
// gives irradiance I cos(theta) / d^2 at distance d (an Area light as if its power were at one
// point facing the receiver, so swapping a point for a small area light keeps the exposure);
// a Sun light gives irradiance I cos(theta).
struct Light {
  LightType type = LightType::Point;
  Vec3f position{0, 0, 0};        // Point, Spot: world position; Area: a corner of the rectangle
  Vec3f direction{0, -1, 0};      // Sun, Spot: unit direction the light travels in
  Vec3f edgeU{0, 0, 0};           // Area: the rectangle is position + a edgeU + b edgeV, a, b in [0, 1];
  Vec3f edgeV{0, 0, 0};           //   it emits to the side of edgeU x edgeV only
  float coneAngleDegrees = 30;    // Spot: half-angle of the cone
  float coneSoftnessDegrees = 5;  // Spot: the fade inside the cone's edge, from full to none
  Color3f intensity{1, 1, 1};     // colour x intensity
};

// Light from far away, and how much of it reaches a point.
struct Lighting {
  std::vector<Light> lights;
  // The environment: a constant colour, or a lat-long HDR map (see latLongCoordinates) times
  // environmentIntensity, turned by environmentRotationDegrees about +Y. It lights diffuse
  // surfaces through ambient-occlusion rays and glossy ones through their reflection direction.
  Color3f ambient{0.05f, 0.05f, 0.05f};
  std::shared_ptr<const Texture> environment;  // null: the constant ambient colour
  float environmentIntensity = 1;
  float environmentRotationDegrees = 0;
  // Ambient occlusion: rays of this length (metres) from each shaded point, cosine-distributed;
  // environment light reaches the point along the unblocked ones. 0: no occlusion rays (the
  // environment then reaches everything).
  float occlusionRadius = 0.1f;
  int occlusionSamples = 1;       // rays per pixel sample, 1 to 64
};

// What a frame shows. Wireframe draws every triangle edge, about one pixel wide, over the shading.
enum class View { Shaded, Wireframe };

// Arbitrary output variables besides RGBA, chosen with RenderSettings::aovs (a bit set).
enum Aov : unsigned {
  kAovDepth = 1u << 0,     // "Z": distance along the camera's view axis, nearest sample; kBackgroundDepth
                           //   (1e10, finite) where no sample hit
  kAovNormal = 1u << 1,    // "N.x N.y N.z": world-space shading normal of the nearest sample, facing the camera
  kAovPosition = 1u << 2,  // "P.x P.y P.z": world-space position of the nearest sample (metres)
  kAovAlbedo = 1u << 3,    // "albedo.R/G/B": the surface's base colour (texture included), averaged
                           //   like the colour (0 where nothing was hit)
  kAovId = 1u << 4,        // "id": the object id of the nearest sample (0: nothing), a float
  kAovAll = 31u,           // the AOVs above; Cryptomatte is asked for by itself:
  kAovCryptomatte = 1u << 5,  // "CryptoObject00.R" ... "CryptoAsset02.A": Cryptomatte's object, material and
                              //   asset layers, 6 ranks each, coverage over the samples (cryptomatte.h)
  // What a compositor wants by default (the CLI's `--aov default`): depth, normal, position and
  // albedo. The id channel is a legacy option (one nearest-sample float per pixel, aliased at edges).
  kAovDefault = kAovDepth | kAovNormal | kAovPosition | kAovAlbedo,
};

// The Z of a pixel no sample hit: finite (so that Z x A and any premultiply stay finite; +inf x 0
// is NaN), far beyond any scene (Blender writes the same 1e10 for its film's background).
constexpr float kBackgroundDepth = 1e10f;

struct RenderSettings {
  int width = 320;
  int height = 240;
  int samples = 16;               // per pixel, stratified over a grid of ceil(sqrt(n)) columns
  std::uint32_t frameSeed = 0;    // the frame number: sampling is a hash of (pixel, sample, frame)
  Color3f background{0, 0, 0};    // BACKGROUND: the colour where no surface is hit
  // false (the default, "film transparent"): RGB is premultiplied by coverage with the background
  // left out (a pixel's colour is the mean of its hit samples' colours times A, the hit fraction),
  // so that fg + (1 - A) bg composites the frame over a plate. true: an opaque plate, the missed
  // samples contribute `background` and A is 1 everywhere.
  bool opaqueBackground = false;
  int packetWidth = 16;           // rays per Embree packet: 4, 8 or 16 (16 measures fastest here)
  View view = View::Shaded;
  unsigned aovs = kAovDepth;      // which AOV channels the frame gets, after R G B A
};

// The channel names a frame rendered with `aovs` has, in order: R G B A, then the AOVs in the
// order of the Aov enum (Cryptomatte's 36 channels last, in cryptomatteChannels' order).
std::vector<std::string> frameChannels(unsigned aovs);

// Renders one frame with TBB tasks over 16x16 tiles. Every pixel depends only on the scene and
// its own (pixel, sample, frame) hash, so the image is bit-identical for any thread count.
// If `cancel` becomes true the remaining tiles are skipped and the returned frame is incomplete:
// callers must check the flag and discard it. Throws RenderError on bad settings.
Frame renderFrame(const Scene& scene, const Camera& camera, const Lighting& lighting, const RenderSettings& settings,
                  const std::atomic<bool>* cancel = nullptr);

// Same, into a caller-owned frame (reused across frames of a sequence to avoid reallocation).
void renderFrameInto(Frame& frame, const Scene& scene, const Camera& camera, const Lighting& lighting,
                     const RenderSettings& settings, const std::atomic<bool>* cancel = nullptr);

// Same with motion blur: the camera over the shutter, cameraSteps[k] at ray time k / (size - 1)
// (evenly spaced from the shutter's open, time 0, to its close, time 1; one camera: still), and the
// scene's time steps (Scene::setTimeSteps) spaced the same way. When the camera moves or the scene
// has more than one time step, each sample's ray gets a time in [0, 1), stratified over the pixel's
// samples (its shadow and occlusion rays the same time), from the (pixel, sample, frame) hash: the
// image stays the same for any thread count. The lens (fStop, focus) is cameraSteps[0]'s.
void renderFrameInto(Frame& frame, const Scene& scene, std::span<const Camera> cameraSteps, const Lighting& lighting,
                     const RenderSettings& settings, const std::atomic<bool>* cancel = nullptr);

// The OpenEXR standard camera attributes of a frame rendered with `camera` (image/image_io.h
// states the conventions): world to camera space (RenderMan's, as OpenEXR documents it: +Z
// forward, +Y up, +X right), and world to screen (after the divide by w: x in [-1, 1] across the
// width, y in [-h/w, h/w] upwards, z = 1 / the depth in front of the camera).
Mat44f worldToCamera(const Camera& camera);
Mat44f worldToScreen(const Camera& camera, int width, int height);

// The deterministic sample hash (exposed for tests): a well-mixed 32-bit value of four integers.
std::uint32_t sampleHash(std::uint32_t x, std::uint32_t y, std::uint32_t sample, std::uint32_t frame);

}  // namespace hf::render
