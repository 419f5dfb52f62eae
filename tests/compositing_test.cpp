// The compositing contract of the EXRs (docs/rendering.md): colour premultiplied by coverage with
// the background left out (checked by compositing over a plate with oiiotool), the opaque plate
// of BACKGROUND ... OPAQUE, finite channels after a premultiply, the channel types, OpenEXR's
// standard attributes checked against a known camera on a rendered frame, and the same bytes for
// the same frame.
#include "image/exr_header.h"
#include "image/image_io.h"
#include "image_test_support.h"
#include "render/renderer.h"
#include "script_test_support.h"
#include "shot/frame_setup.h"
#include "shot/shot.h"
#include "temp_dir.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfChromaticities.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>

#include <pwd.h>
#include <xmmintrin.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utime.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <tuple>
#include <vector>

namespace fs = std::filesystem;
using hf::render::Frame;
using hf::image::testing::runCommand;
using hf::test::TempDir;

namespace {

// A red ball on a dark background, seen from the front at 23.976 frames per second; the ball's
// silhouette gives edge pixels of partial coverage.
constexpr const char* kBallScene =
    "RESOLUTION 64 48\n"
    "SAMPLES 16\n"
    "FPS 23.976\n"
    "BACKGROUND 0.03 0.03 0.035\n"
    "OBJECT ball SPHERE 0.5 AT 0 0.5 0 COLOR 0.8 0.3 0.2\n"
    "CAMERA EYE 0.4 0.9 2.5\n"
    "CAMERA LOOKAT 0 0.5 0\n"
    "CAMERA FOV 35\n";

// The ball's frame 1 rendered as `handfactory render` renders it, with its metadata.
struct Rendered {
  std::unique_ptr<hf::shot::LoadedShot> loaded;
  hf::render::RenderSettings settings;
  hf::render::Camera camera;
  Frame frame;
  hf::image::FrameInfo info;
};

Rendered renderBall(const fs::path& script, const std::string& extraLines = "", unsigned aovs = hf::render::kAovDefault) {
  std::ofstream(script) << kBallScene << extraLines;
  Rendered r;
  r.loaded = hf::shot::loadShot(script.string());
  EXPECT_TRUE(r.loaded->shot) << r.loaded->diagnostics.format(r.loaded->sources);
  if (!r.loaded->shot) return r;
  hf::shot::Shot& shot = *r.loaded->shot;
  hf::shot::SettingsOverrides overrides;
  overrides.aovs = aovs;
  r.settings = hf::shot::renderSettings(shot.program(), overrides);
  r.settings.frameSeed = 1;
  shot.prepareFrame(1);
  r.camera = shot.cameraAt(1);
  r.frame = hf::render::renderFrame(shot.scene(), r.camera, shot.lighting(), r.settings);
  r.info = hf::shot::frameInfo(shot, r.camera, r.settings, 1, script.string());
  return r;
}

std::string fileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

float channel(const Frame& frame, int x, int y, const char* name) {
  const int c = frame.channelIndex(name);
  EXPECT_GE(c, 0) << name;
  return c < 0 ? 0.0f : frame.at(x, y, static_cast<std::size_t>(c));
}

// Restores (or unsets) an environment variable when the test ends.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) ::setenv(name, value, 1);
    else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_) ::setenv(name_, old_->c_str(), 1);
    else ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

// --- alpha -----------------------------------------------------------------------------------

TEST(Compositing, OiiotoolOverAPlateIsThePlateWhereAIsZeroAndFgPlusOneMinusABgElsewhere) {
  int status = 0;
  runCommand("command -v oiiotool", status);
  ASSERT_EQ(status, 0) << "oiiotool is not on PATH (Debian: apt-get install openimageio-tools); this test needs it";
  TempDir dir;
  Rendered r = renderBall(dir.path() / "ball.hf");
  ASSERT_TRUE(r.loaded->shot);
  const fs::path exr = dir.path() / "ball.exr", plate = dir.path() / "plate.exr", comp = dir.path() / "comp.exr";
  hf::image::writeFrame(r.frame, exr, hf::image::Format::Exr, r.info);
  const std::string command = "oiiotool --pattern constant:color=0.5,0.2,0.1,1 64x48 4 -d float -o '" + plate.string() + "' && oiiotool '" +
                              exr.string() + "' --ch R,G,B,A '" + plate.string() + "' --over -d float -o '" + comp.string() + "'";
  const std::string output = runCommand(command, status);
  ASSERT_EQ(status, 0) << output;

  const Frame fg = hf::image::readFrame(exr);  // the stored (half) values
  const Frame over = hf::image::readFrame(comp);
  const float bg[3] = {0.5f, 0.2f, 0.1f};
  int background = 0, partial = 0, covered = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const float a = channel(fg, x, y, "A");
      const char* names[3] = {"R", "G", "B"};
      for (int c = 0; c < 3; ++c) {
        const float got = channel(over, x, y, names[c]);
        if (a == 0.0f) {
          EXPECT_NEAR(got, bg[c], 1e-6f) << "the background leaks into the composite at " << x << "," << y;
        } else {
          EXPECT_NEAR(got, channel(fg, x, y, names[c]) + (1.0f - a) * bg[c], 1e-5f) << x << "," << y << " " << names[c];
        }
      }
      background += a == 0.0f;
      partial += a > 0.0f && a < 1.0f;
      covered += a == 1.0f;
    }
  EXPECT_GT(background, 0);
  EXPECT_GT(partial, 10) << "the ball's silhouette should give edge pixels";
  EXPECT_GT(covered, 0);
}

TEST(Compositing, EdgePixelsHoldTheHitColourTimesCoverageAndTheOpaquePlateAddsTheRest) {
  TempDir dir;
  Rendered transparent = renderBall(dir.path() / "t.hf");
  Rendered opaque = renderBall(dir.path() / "o.hf", "BACKGROUND 0.03 0.03 0.035 OPAQUE\n");
  ASSERT_TRUE(transparent.loaded->shot && opaque.loaded->shot);
  EXPECT_FALSE(transparent.settings.opaqueBackground);
  EXPECT_TRUE(opaque.settings.opaqueBackground);
  const float bg[3] = {0.03f, 0.03f, 0.035f};
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) {
      const float a = transparent.frame.at(x, y, 3);
      EXPECT_EQ(opaque.frame.at(x, y, 3), 1.0f) << "an opaque plate has A = 1 everywhere";
      for (int c = 0; c < 3; ++c) {
        if (a == 0.0f) {
          EXPECT_EQ(transparent.frame.at(x, y, c), 0.0f) << x << "," << y;
        }
        // The same samples: the plate's colour is the transparent one plus the missed fraction of BACKGROUND.
        EXPECT_NEAR(opaque.frame.at(x, y, c), transparent.frame.at(x, y, c) + (1.0f - a) * bg[c], 1e-6f) << x << "," << y;
      }
    }
}

TEST(Compositing, NoInfOrNanInAnyChannelAfterAPremultiplyAndZeroAovsOnTheBackground) {
  TempDir dir;
  Rendered r = renderBall(dir.path() / "ball.hf", "", hf::render::kAovAll);
  ASSERT_TRUE(r.loaded->shot);
  const fs::path exr = dir.path() / "ball.exr";
  hf::image::writeFrame(r.frame, exr, hf::image::Format::Exr, r.info);
  const Frame back = hf::image::readFrame(exr);
  const int alpha = back.channelIndex("A");
  ASSERT_GE(alpha, 0);
  int background = 0;
  for (int y = 0; y < back.height; ++y)
    for (int x = 0; x < back.width; ++x) {
      const float a = back.at(x, y, static_cast<std::size_t>(alpha));
      for (std::size_t c = 0; c < back.channelCount(); ++c)
        EXPECT_TRUE(std::isfinite(back.at(x, y, c) * a)) << back.channelNames[c] << " x A at " << x << "," << y;
      if (a != 0.0f) continue;
      ++background;
      EXPECT_EQ(channel(back, x, y, "Z"), 1e10f) << "Blender's background depth";
      for (const char* zero : {"N.x", "N.y", "N.z", "P.x", "P.y", "P.z", "albedo.R", "albedo.G", "albedo.B", "id", "R", "G", "B"})
        EXPECT_EQ(channel(back, x, y, zero), 0.0f) << zero << " at " << x << "," << y;
    }
  EXPECT_GT(background, 0);
}

TEST(Compositing, ReviewPngShowsTheBackgroundAsTheOpaquePlateDoes) {
  TempDir dir;
  Rendered transparent = renderBall(dir.path() / "t.hf");
  Rendered opaque = renderBall(dir.path() / "o.hf", "BACKGROUND 0.03 0.03 0.035 OPAQUE\n");
  ASSERT_TRUE(transparent.loaded->shot && opaque.loaded->shot);
  hf::image::writeFrame(transparent.frame, dir.path() / "t.png", hf::image::Format::Png, transparent.info);
  hf::image::writeFrame(opaque.frame, dir.path() / "o.png", hf::image::Format::Png, opaque.info);
  const Frame t = hf::image::readFrame(dir.path() / "t.png"), o = hf::image::readFrame(dir.path() / "o.png");
  ASSERT_EQ(t.channelNames, (std::vector<std::string>{"R", "G", "B"}));
  ASSERT_EQ(t.pixels.size(), o.pixels.size());
  int differ = 0;
  for (std::size_t i = 0; i < t.pixels.size(); ++i) {
    EXPECT_LE(std::fabs(t.pixels[i] - o.pixels[i]), 1.5f / 255.0f) << i;
    differ += t.pixels[i] != o.pixels[i];
  }
  EXPECT_LE(differ, static_cast<int>(t.pixels.size() / 100)) << "at most a rounding step, in a few values";
  // The corner shows BACKGROUND, 0.03 in sRGB (48 / 255).
  EXPECT_NEAR(t.at(0, 0, 0), 48.0f / 255.0f, 0.5f / 255.0f);
}

// --- channel types ---------------------------------------------------------------------------

TEST(Compositing, NormalsAndAlbedoAreHalfDepthPositionAndIdFloat) {
  TempDir dir;
  Rendered r = renderBall(dir.path() / "ball.hf", "", hf::render::kAovAll);
  ASSERT_TRUE(r.loaded->shot);
  const fs::path exr = dir.path() / "ball.exr";
  hf::image::writeFrame(r.frame, exr, hf::image::Format::Exr, r.info);
  Imf::InputFile in(exr.c_str());
  int seen = 0;
  for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it, ++seen) {
    const std::string name = it.name();
    const bool half = name == "R" || name == "G" || name == "B" || name == "A" || name.rfind("N.", 0) == 0 || name.rfind("albedo.", 0) == 0;
    EXPECT_EQ(it.channel().type, half ? Imf::HALF : Imf::FLOAT) << name;
  }
  EXPECT_EQ(seen, 15);
  EXPECT_EQ(hf::render::frameChannels(hf::render::kAovDefault),
            (std::vector<std::string>{"R", "G", "B", "A", "Z", "N.x", "N.y", "N.z", "P.x", "P.y", "P.z", "albedo.R", "albedo.G", "albedo.B"}));
}

TEST(Compositing, HalfChannelsAreImathsHalfOfTheClampedValueWhateverTheFloatingPointMode) {
  // Random bits (NaNs, infinities, denormals, -0) and the edges of half's range, through the
  // writer's conversion (F16C where the CPU has it), with and without flush-to-zero and
  // denormals-are-zero (the render threads set both, and the writer may run on them).
  std::mt19937 random(2026);
  std::vector<float> values = {0.0f, -0.0f, 65504.0f, 65519.0f, 65520.0f, -65536.0f, 6.0e-8f, 2.9e-8f, 3.0e-8f, 1e-40f, -1e-40f,
                               std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                               std::numeric_limits<float>::quiet_NaN()};
  for (int i = 0; i < 200000; ++i) values.push_back(std::bit_cast<float>(static_cast<std::uint32_t>(random())));
  for (int i = 0; i < 200000; ++i) values.push_back(std::ldexp(static_cast<float>(random() % 4096), -static_cast<int>(random() % 40)));
  const std::size_t channel[1] = {0};
  const unsigned mxcsr = _mm_getcsr();
  for (bool flush : {false, true}) {
    _mm_setcsr(flush ? (mxcsr | 0x8040u) : (mxcsr & ~0x8040u));  // FTZ (bit 15) and DAZ (bit 6)
    std::vector<Imath::half> out(values.size());
    hf::image::detail::toFiniteHalves(values.data(), 1, channel, 0, values.size(), out.data());
    _mm_setcsr(mxcsr);
    int wrong = 0;
    for (std::size_t i = 0; i < values.size(); ++i) {
      const float v = values[i];
      const Imath::half want(std::isnan(v) ? 0.0f : std::clamp(v, -65504.0f, 65504.0f));
      if (out[i].bits() != want.bits() && ++wrong < 5) ADD_FAILURE() << "value " << v << (flush ? " with FTZ/DAZ" : "");
      EXPECT_TRUE(std::isfinite(static_cast<float>(out[i])));
    }
    EXPECT_EQ(wrong, 0);
  }
}

// --- standard attributes ---------------------------------------------------------------------

// (p, 1) * m divided by w: the (x, y) a matrix of OpenEXR's camera attributes gives a point.
hf::Vec2f projected(const Imath::M44f& m, const hf::Vec3f& p) {
  const Imath::V4f h = Imath::V4f(p.x, p.y, p.z, 1.0f) * m;
  return hf::Vec2f(h.x / h.w, h.y / h.w);
}

TEST(Compositing, CameraAttributesPutEachPositionSampleOnItsOwnPixel) {
  TempDir dir;
  Rendered r = renderBall(dir.path() / "ball.hf");
  ASSERT_TRUE(r.loaded->shot);
  const fs::path exr = dir.path() / "ball.exr";
  hf::image::writeFrame(r.frame, exr, hf::image::Format::Exr, r.info);
  Imf::InputFile in(exr.c_str());
  const Imf::Header& header = in.header();
  ASSERT_TRUE(Imf::hasWorldToCamera(header));
  ASSERT_TRUE(Imf::hasWorldToNDC(header));
  const auto* screen = header.findTypedAttribute<Imf::M44fAttribute>("worldToScreen");
  ASSERT_NE(screen, nullptr);
  const Imath::M44f toCamera = Imf::worldToCamera(header), toNdc = Imf::worldToNDC(header);
  // The known camera: the eye at camera space's origin, the look-at on +Z at its distance.
  const hf::Vec3f eye(0.4f, 0.9f, 2.5f), lookAt(0.0f, 0.5f, 0.0f);
  const hf::Vec3f eyeInCamera = eye * toCamera, lookAtInCamera = lookAt * toCamera;
  EXPECT_NEAR(eyeInCamera.length(), 0.0f, 1e-5f);
  EXPECT_NEAR(lookAtInCamera.x, 0.0f, 1e-5f);
  EXPECT_NEAR(lookAtInCamera.y, 0.0f, 1e-5f);
  EXPECT_NEAR(lookAtInCamera.z, (lookAt - eye).length(), 1e-5f);
  // The look-at point is the middle of the image in NDC, and the screen window is centred, 2 wide.
  const hf::Vec2f middle = projected(toNdc, lookAt);
  EXPECT_NEAR(middle.x, 0.5f, 1e-5f);
  EXPECT_NEAR(middle.y, 0.5f, 1e-5f);
  EXPECT_EQ(header.screenWindowCenter(), Imath::V2f(0.0f, 0.0f));
  EXPECT_EQ(header.screenWindowWidth(), 2.0f);
  // A point above the look-at is higher up the picture: NDC y grows downwards.
  EXPECT_LT(projected(toNdc, lookAt + hf::Vec3f(0, 0.1f, 0)).y, 0.5f);

  // Every covered pixel's P (its nearest sample, somewhere inside the pixel) projects into that
  // pixel, through worldToNDC and through worldToScreen with the screen window.
  const float w = static_cast<float>(r.frame.width), h = static_cast<float>(r.frame.height);
  const float windowWidth = header.screenWindowWidth(), windowHeight = windowWidth * h / w;
  const Imath::V2f centre = header.screenWindowCenter();
  int checked = 0;
  constexpr float kSlack = 1e-3f;  // pixels: float rounding of a sample on a pixel's border
  for (int y = 0; y < r.frame.height; ++y)
    for (int x = 0; x < r.frame.width; ++x) {
      if (channel(r.frame, x, y, "A") != 1.0f) continue;
      const hf::Vec3f p(channel(r.frame, x, y, "P.x"), channel(r.frame, x, y, "P.y"), channel(r.frame, x, y, "P.z"));
      const hf::Vec2f ndc = projected(toNdc, p);
      EXPECT_GE(ndc.x * w, x - kSlack) << x << "," << y;
      EXPECT_LE(ndc.x * w, x + 1 + kSlack) << x << "," << y;
      EXPECT_GE(ndc.y * h, y - kSlack) << x << "," << y;
      EXPECT_LE(ndc.y * h, y + 1 + kSlack) << x << "," << y;
      const hf::Vec2f s = projected(screen->value(), p);
      const float px = ((s.x - centre.x) / windowWidth + 0.5f) * w, py = (0.5f - (s.y - centre.y) / windowHeight) * h;
      EXPECT_NEAR(px, ndc.x * w, 1e-3f) << x << "," << y;
      EXPECT_NEAR(py, ndc.y * h, 1e-3f) << x << "," << y;
      ++checked;
    }
  EXPECT_GT(checked, 100);
}

TEST(Compositing, RateChromaticitiesOwnerDateFrameAndScript) {
  TempDir dir;
  ScopedEnv epoch("SOURCE_DATE_EPOCH", "1700000000");
  const fs::path script = dir.path() / "ball.hf";
  Rendered r = renderBall(script);
  ASSERT_TRUE(r.loaded->shot);
  const fs::path exr = dir.path() / "ball.exr";
  hf::image::writeFrame(r.frame, exr, hf::image::Format::Exr, r.info);
  Imf::InputFile in(exr.c_str());
  const Imf::Header& header = in.header();
  ASSERT_TRUE(Imf::hasFramesPerSecond(header));
  EXPECT_EQ(Imf::framesPerSecond(header).n, 24000);  // FPS 23.976 is NTSC's 24000 / 1001
  EXPECT_EQ(Imf::framesPerSecond(header).d, 1001u);
  ASSERT_TRUE(Imf::hasChromaticities(header));
  const Imf::Chromaticities c = Imf::chromaticities(header);
  EXPECT_EQ(c.red, Imath::V2f(0.64f, 0.33f));  // Rec. 709 / sRGB primaries, D65 white
  EXPECT_EQ(c.green, Imath::V2f(0.30f, 0.60f));
  EXPECT_EQ(c.blue, Imath::V2f(0.15f, 0.06f));
  EXPECT_EQ(c.white, Imath::V2f(0.3127f, 0.3290f));
  ASSERT_TRUE(Imf::hasOwner(header));
  const passwd* user = ::getpwuid(::geteuid());
  ASSERT_NE(user, nullptr);
  EXPECT_EQ(Imf::owner(header), user->pw_name);
  ASSERT_TRUE(Imf::hasCapDate(header));
  EXPECT_EQ(Imf::capDate(header), "2023:11:14 22:13:20");  // SOURCE_DATE_EPOCH, in UTC
  ASSERT_TRUE(Imf::hasUtcOffset(header));
  EXPECT_EQ(Imf::utcOffset(header), 0.0f);
  const auto* frame = header.findTypedAttribute<Imf::IntAttribute>("handfactory:frame");
  ASSERT_NE(frame, nullptr);
  EXPECT_EQ(frame->value(), 1);
  const auto* scriptAttribute = header.findTypedAttribute<Imf::StringAttribute>("handfactory:script");
  ASSERT_NE(scriptAttribute, nullptr);
  EXPECT_EQ(scriptAttribute->value(), script.string());
  const auto* software = header.findTypedAttribute<Imf::StringAttribute>("Software");
  ASSERT_NE(software, nullptr);
  EXPECT_EQ(software->value().rfind("handfactory ", 0), 0u);
}

TEST(Compositing, FramesPerSecondAsRationals) {
  for (auto [fps, n, d] : {std::tuple{24.0, 24, 1u}, {25.0, 25, 1u}, {29.97, 30000, 1001u}, {59.94, 60000, 1001u}, {12.5, 25, 2u}}) {
    TempDir dir;
    hf::image::FrameInfo info;
    info.framesPerSecond = fps;
    Frame frame;
    frame.width = frame.height = 1;
    frame.channelNames = {"R", "G", "B", "A"};
    frame.pixels = {0, 0, 0, 0};
    hf::image::writeFrame(frame, dir.path() / "f.exr", hf::image::Format::Exr, info);
    Imf::InputFile in((dir.path() / "f.exr").c_str());
    EXPECT_EQ(Imf::framesPerSecond(in.header()).n, n) << fps;
    EXPECT_EQ(Imf::framesPerSecond(in.header()).d, d) << fps;
  }
}

TEST(Compositing, SameFrameSameBytesWithTheCaptureDateFromTheScriptsModificationTime) {
  TempDir dir;
  ScopedEnv epoch("SOURCE_DATE_EPOCH", nullptr);
  const fs::path script = dir.path() / "ball.hf";
  Rendered r = renderBall(script);
  ASSERT_TRUE(r.loaded->shot);
  utimbuf times{1600000000, 1600000000};  // 2020-09-13 12:26:40 UTC
  ASSERT_EQ(::utime(script.c_str(), &times), 0);
  hf::shot::Shot& shot = *r.loaded->shot;
  const hf::image::FrameInfo first = hf::shot::frameInfo(shot, r.camera, r.settings, 1, script.string());
  hf::image::writeFrame(r.frame, dir.path() / "a.exr", hf::image::Format::Exr, first);
  sleep(1);  // a clock-based date would now differ
  const hf::image::FrameInfo second = hf::shot::frameInfo(shot, r.camera, r.settings, 1, script.string());
  hf::image::writeFrame(r.frame, dir.path() / "b.exr", hf::image::Format::Exr, second);
  EXPECT_EQ(fileBytes(dir.path() / "a.exr"), fileBytes(dir.path() / "b.exr"));
  Imf::InputFile in((dir.path() / "a.exr").c_str());
  EXPECT_EQ(Imf::capDate(in.header()), "2020:09:13 12:26:40");
}

// --- the script command ----------------------------------------------------------------------

TEST(Compositing, BackgroundTakesTransparentOrOpaque) {
  using hf::script::testing::parse;
  EXPECT_FALSE(parse("BACKGROUND 0.1 0.2 0.3\n")->program.opaqueBackground);
  EXPECT_TRUE(parse("BACKGROUND 0.1 0.2 0.3 OPAQUE\n")->program.opaqueBackground);
  EXPECT_TRUE(parse("BACKGROUND 0.1 0.2 0.3 opaque\n")->program.opaqueBackground);
  EXPECT_FALSE(parse("BACKGROUND 0.1 0.2 0.3 OPAQUE\nBACKGROUND 0 0 0 TRANSPARENT\n")->program.opaqueBackground) << "the last one wins";
  EXPECT_FALSE(parse("BACKGROUND 0.1 0.2 0.3 OPAQUE\nBACKGROUND 0 0 0\n")->program.opaqueBackground);
  const auto parsed = parse("BACKGROUND 0.1 0.2 0.3 OPAQUE\n");
  EXPECT_FLOAT_EQ(parsed->program.background.y, 0.2f);
}

TEST(Compositing, BackgroundFilmErrorsAtTheirWord) {
  using hf::script::testing::expectError;
  expectError("BACKGROUND 0 0 0 OPAQ\n", 1, 18, "expected background film (TRANSPARENT or OPAQUE), got 'OPAQ'");
  expectError("BACKGROUND 0 0 0 OPAQUE 1\n", 1, 25, "BACKGROUND");
  expectError("BACKGROUND OPAQUE\n", 1, 12, "BACKGROUND");
}

}  // namespace
