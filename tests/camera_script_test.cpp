// The film camera in the script and the shot: CAMERA FOCAL, FILMBACK, FSTOP, FOCUS (OBJECT), CHAN and
// SHUTTER read into the Program, their errors located, a .chan camera against the same camera keyed
// in the script, and the shutter's times.
#include "render/renderer.h"
#include "script_test_support.h"
#include "shot/shot.h"
#include "temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <string>

using namespace hf;
using hf::script::testing::expectError;
using hf::script::testing::keyValue;
using hf::script::testing::parse;

TEST(CameraScript, LensFilmBackApertureAndFocusAreRead) {
  auto parsed = parse(
      "CAMERA FOCAL 35\n"
      "CAMERA FILMBACK 24.89 18.66 VERTICAL\n"
      "CAMERA FSTOP 1 2 1 2.8\n"
      "CAMERA FOCUS 1.5\n"
      "SHUTTER 0.5 STEPS 3\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const script::Program& p = parsed->program;
  EXPECT_DOUBLE_EQ(p.findTrack("CAMERA.FOCAL")->restValue, 35);
  EXPECT_FLOAT_EQ(p.cameraSettings.filmBack.x, 24.89f);
  EXPECT_EQ(p.cameraSettings.fit, script::SensorFit::Vertical);
  EXPECT_DOUBLE_EQ(keyValue(p, "CAMERA.FSTOP", 2), 2.8);
  EXPECT_DOUBLE_EQ(p.findTrack("CAMERA.FOCUS")->restValue, 1.5);
  // SHUTTER length: centred on the frame.
  EXPECT_DOUBLE_EQ(p.shutter.open, -0.25);
  EXPECT_DOUBLE_EQ(p.shutter.close, 0.25);
  EXPECT_EQ(p.shutter.steps, 3);
  auto explicitShutter = parse("SHUTTER 0 0.5\n");
  ASSERT_FALSE(explicitShutter->diagnostics.hasErrors()) << explicitShutter->messages();
  EXPECT_DOUBLE_EQ(explicitShutter->program.shutter.open, 0);
  EXPECT_DOUBLE_EQ(explicitShutter->program.shutter.close, 0.5);
  EXPECT_EQ(explicitShutter->program.shutter.steps, 2);
  EXPECT_FALSE(parse("FPS 24\n")->program.shutter.blurs());
}

TEST(CameraScript, BadCameraAndShutterCommandsAreLocated) {
  expectError("CAMERA FOCAL 50\nCAMERA FOV 30\n", 2, 8, "the lens is a focal length already (CAMERA FOCAL at test.hf:1:1)");
  expectError("CAMERA FOV 30\nCAMERA FOCAL 1 2 1 50\n", 2, 8, "the lens is a field of view already");
  expectError("CAMERA FOCAL 0.5\n", 1, 14, "focal length (millimetres) must be in [1, 10000]");
  expectError("CAMERA FSTOP -1\n", 1, 14, "f-number");
  expectError("CAMERA FOCUS 0\n", 1, 14, "focus distance (metres) must be in");
  expectError("CAMERA FILMBACK 36\n", 1, 19, "missing film back height");
  expectError("CAMERA FILMBACK 36 24 DIAGONAL\n", 1, 23, "expected sensor fit (HORIZONTAL or VERTICAL)");
  expectError("CAMERA FOCUS OBJECT ghost\n", 1, 21, "unknown object 'ghost'");
  expectError("CAMERA LENS 50\n", 1, 8, "expected camera parameter");
  expectError("SHUTTER 1.5\n", 1, 9, "must be in [-1, 1]");
  expectError("SHUTTER -0.5\n", 1, 9, "the shutter's length must be 0 to 1 frame");
  expectError("SHUTTER 0.5 0.1\n", 1, 13, "close must be from open to open + 1 frame");
  expectError("SHUTTER 0.5 STEPS 1\n", 1, 19, "time steps must be in [2, 16]");
  expectError("SHUTTER 0.5 BLADES 6\n", 1, 13, "expected shutter option (STEPS)");
}

TEST(CameraScript, BadChanFilesAreReportedAtTheirLine) {
  hf::test::TempDir dir;
  const std::string good = dir.write("good.chan", "1 0 1 2 0 0 0 40\n").string();
  const std::string shortLine = dir.write("short.chan", "# a tracked camera\n1 0 1 2 0 0 0 40\n2 0 1 2 0 0\n").string();
  const std::string mixed = dir.write("mixed.chan", "1 0 1 2 0 0 0\n2 0 1 2 0 0 0 40\n").string();
  const std::string word = dir.write("word.chan", "1 0 1 2 0 zero 0\n").string();
  const std::string twice = dir.write("twice.chan", "1 0 1 2 0 0 0\n2 0 1 2 0 0 0\n1 0 1 3 0 0 0\n").string();
  const std::string fov = dir.write("fov.chan", "1 0 1 2 0 0 0 190\n").string();
  const std::string empty = dir.write("empty.chan", "\n# nothing\n").string();
  expectError("CAMERA CHAN " + shortLine + "\n", 1, 13, shortLine + ":3: expected 7 numbers (frame tx ty tz rx ry rz) or 8");
  expectError("CAMERA CHAN " + mixed + "\n", 1, 13, mixed + ":2: 8 columns where the first line has 7");
  expectError("CAMERA CHAN " + word + "\n", 1, 13, word + ":1: column 6 must be a finite number, got 'zero'");
  expectError("CAMERA CHAN " + twice + "\n", 1, 13, twice + ":3: frame 1");
  expectError("CAMERA CHAN " + fov + "\n", 1, 13, fov + ":1: the vertical field of view must be in (0, 180) degrees");
  expectError("CAMERA CHAN " + empty + "\n", 1, 13, empty + ":3: no camera lines");
  expectError("CAMERA CHAN " + (dir.path() / "missing.chan").string() + "\n", 1, 13, "cannot find file");
  // A tracked camera replaces the placement and (with its 8th column) the field of view.
  expectError("CAMERA CHAN " + good + "\nCAMERA EYE 0 1 2\n", 2, 8, "the camera is placed by the CAMERA CHAN file at test.hf:1:1");
  expectError("CAMERA LOOKAT 0 1 2\nCAMERA CHAN " + good + "\n", 2, 13, "placed by CAMERA EYE/LOOKAT/UP already (at test.hf:1:1)");
  expectError("CAMERA CHAN " + good + "\nCAMERA FOV 30\n", 2, 8, "the field of view comes from the CAMERA CHAN file");
  expectError("CAMERA FOCAL 35\nCAMERA CHAN " + good + "\n", 2, 13, "the file has a field of view column");
  expectError("CAMERA CHAN " + good + "\nCAMERA CHAN " + good + "\n", 2, 1, "read from a file already");
  // Without the 8th column the script's lens stays.
  const std::string noFov = dir.write("nofov.chan", "1 0 1 2 0 0 0\n").string();
  auto parsed = parse("CAMERA FOCAL 35\nCAMERA CHAN " + noFov + "\n");
  EXPECT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
}

namespace {
// Nuke's rotation order ZXY (Z applied first, then X, then Y) as Imath row-vector matrices, built
// apart from the shot's code: p * Rz * Rx * Ry.
Mat44f nukeRotation(float rx, float ry, float rz) {
  Mat44f x, y, z;
  x.setAxisAngle(Vec3f(1, 0, 0), radians(rx));
  y.setAxisAngle(Vec3f(0, 1, 0), radians(ry));
  z.setAxisAngle(Vec3f(0, 0, 1), radians(rz));
  return z * x * y;
}

// The numbers, each after a space, printed so that they read back exactly.
std::string numbers(std::initializer_list<double> values) {
  std::string text;
  for (double v : values) {
    char word[32];
    std::snprintf(word, sizeof word, " %.9g", v);
    text += word;
  }
  return text;
}
}  // namespace

TEST(CameraScript, AChanCameraMatchesTheSameCameraKeyedInTheScript) {
  hf::test::TempDir dir;
  struct Line {
    double frame, t[3], r[3], fov;
  };
  const Line lines[] = {{1, {0.1, 1.2, 2.5}, {-10, 15, 5}, 38},
                        {2, {0.2, 1.25, 2.4}, {-12, 20, 3}, 36},
                        {3, {0.35, 1.3, 2.2}, {-15, 28, -2}, 33}};
  std::string chan, keyed = "FPS 24\nFRAMES 1 3\n";
  for (const Line& l : lines) {
    chan += numbers({l.frame, l.t[0], l.t[1], l.t[2], l.r[0], l.r[1], l.r[2], l.fov});
    chan += '\n';
    // The keyed camera: key n at frame n's time, EYE the translation, LOOKAT one metre down the
    // rotated -Z, UP the rotated +Y.
    const Mat44f r = nukeRotation(static_cast<float>(l.r[0]), static_cast<float>(l.r[1]), static_cast<float>(l.r[2]));
    Vec3f forward, up;
    r.multDirMatrix(Vec3f(0, 0, -1), forward);
    r.multDirMatrix(Vec3f(0, 1, 0), up);
    const Vec3f eye(static_cast<float>(l.t[0]), static_cast<float>(l.t[1]), static_cast<float>(l.t[2]));
    const Vec3f lookAt = eye + forward;
    auto command = [&](const char* name, const std::string& values) {
      keyed += name;
      keyed += values;
      keyed += '\n';
    };
    command("KEY", numbers({l.frame, l.frame / 24.0}));
    command("CAMERA EYE", numbers({l.frame, l.frame, 1, eye.x, eye.y, eye.z}));
    command("CAMERA LOOKAT", numbers({l.frame, l.frame, 1, lookAt.x, lookAt.y, lookAt.z}));
    command("CAMERA UP", numbers({l.frame, l.frame, 1, up.x, up.y, up.z}));
    command("CAMERA FOV", numbers({l.frame, l.frame, 1, l.fov}));
  }
  const std::string chanFile = dir.write("track.chan", chan).string();
  auto fromFile = shot::loadShot(dir.write("file.hf", "FPS 24\nFRAMES 1 3\nCAMERA CHAN " + chanFile + "\n").string());
  auto fromKeys = shot::loadShot(dir.write("keyed.hf", keyed).string());
  ASSERT_TRUE(fromFile->shot && !fromFile->diagnostics.hasErrors()) << fromFile->diagnostics.format(fromFile->sources);
  ASSERT_TRUE(fromKeys->shot && !fromKeys->diagnostics.hasErrors()) << fromKeys->diagnostics.format(fromKeys->sources);
  for (int frame = 1; frame <= 3; ++frame) {
    const render::Camera a = fromFile->shot->cameraAt(frame), b = fromKeys->shot->cameraAt(frame);
    const Mat44f ma = render::worldToScreen(a, 320, 240), mb = render::worldToScreen(b, 320, 240);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(ma[i][j], mb[i][j], 2e-5f) << "frame " << frame << " [" << i << "][" << j << "]";
    EXPECT_NEAR(a.fovDegrees, b.fovDegrees, 1e-5f);
  }
}

TEST(CameraScript, FocusOnAnObjectAndTheShutterTimes) {
  hf::test::TempDir dir;
  auto loaded = shot::loadShot(dir.write("focus.hf",
                                         "FPS 24\nFRAMES 1 2\nOBJECT ball SPHERE 0.1 AT 0.5 0 -2\n"
                                         "CAMERA EYE 0 0 0\nCAMERA LOOKAT 0 0 -1\nCAMERA FSTOP 2\nCAMERA FOCUS OBJECT BALL\n"
                                         "SHUTTER 0.5 STEPS 3\n")
                                   .string());
  ASSERT_TRUE(loaded->shot && !loaded->diagnostics.hasErrors()) << loaded->diagnostics.format(loaded->sources);
  const render::Camera camera = loaded->shot->cameraAt(1);
  EXPECT_NEAR(camera.focusDistance, 2.0f, 1e-6f);  // along the view axis, not the distance to the ball
  EXPECT_FLOAT_EQ(camera.fStop, 2.0f);
  const std::vector<double> times = loaded->shot->shutterTimes(10);
  ASSERT_EQ(times.size(), 3u);
  EXPECT_DOUBLE_EQ(times[0], 9.75 / 24);
  EXPECT_DOUBLE_EQ(times[1], 10.0 / 24);
  EXPECT_DOUBLE_EQ(times[2], 10.25 / 24);
  EXPECT_EQ(loaded->shot->shutterCameras(10).size(), 3u);
  EXPECT_EQ(loaded->shot->scene().timeSteps(), 3);
}
