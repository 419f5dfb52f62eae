// Tests for the image stage: EXR/PNG writing (formats, precision, metadata, atomicity), reading,
// and idiff-style comparison.
#include "image/compare.h"
#include "image/image_io.h"
#include "image/srgb.h"

#include <OpenImageIO/imageio.h>
#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfThreading.h>
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using hf::image::CompareOptions;
using hf::image::CompareResult;
using hf::image::CompareStatus;
using hf::image::Format;
using hf::image::FrameHeader;
using hf::image::FrameInfo;
using hf::image::ImageError;
using hf::render::Frame;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// A fresh directory per test, removed afterwards.
class ImageTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device seed;
    dir_ = fs::temp_directory_path() /
           ("hf_image_test-" + std::to_string(::getpid()) + "-" + std::to_string(seed()));
    ASSERT_TRUE(fs::create_directories(dir_));
  }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  fs::path dir_;
};

// Every entry's file name in `dir`, hidden ones (the temporaries) included.
std::set<std::string> namesIn(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.insert(entry.path().filename().string());
  return names;
}

Frame makeFrame(int width, int height, std::vector<std::string> channels,
                const std::function<float(int x, int y, std::size_t c)>& value) {
  Frame frame;
  frame.width = width;
  frame.height = height;
  frame.channelNames = std::move(channels);
  frame.pixels.resize(static_cast<std::size_t>(width) * height * frame.channelCount());
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (std::size_t c = 0; c < frame.channelCount(); ++c) frame.at(x, y, c) = value(x, y, c);
  return frame;
}

// Values that are exact in half precision, so EXR round trips of colour compare exactly.
Frame gradientRgba(int width, int height) {
  return makeFrame(width, height, {"R", "G", "B", "A"}, [](int x, int y, std::size_t c) {
    return c == 3 ? 1.0f : static_cast<float>(x + 2 * y + static_cast<int>(c)) / 16.0f;
  });
}

void writeExr(const Frame& frame, const fs::path& path) { hf::image::writeFrame(frame, path, Format::Exr, {}); }

// The 8-bit values exactly as stored (OIIO's PNG reader would premultiply them by alpha otherwise).
std::vector<std::uint8_t> readBytes(const fs::path& path, int& channels) {
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto input = OIIO::ImageInput::open(path.string(), &config);
  if (!input) throw std::runtime_error("cannot open " + path.string() + ": " + OIIO::geterror());
  const OIIO::ImageSpec& spec = input->spec();
  channels = spec.nchannels;
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels);
  if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, bytes.data()))
    throw std::runtime_error("cannot read " + path.string());
  return bytes;
}

// --- formats ---------------------------------------------------------------------------------

TEST(FormatTest, NamesAreCaseInsensitiveAndMayHaveADot) {
  EXPECT_EQ(hf::image::formatFromName("exr"), Format::Exr);
  EXPECT_EQ(hf::image::formatFromName("EXR"), Format::Exr);
  EXPECT_EQ(hf::image::formatFromName("pNg"), Format::Png);
  EXPECT_EQ(hf::image::formatFromName(".png"), Format::Png);
  EXPECT_EQ(hf::image::formatFromName("jpg"), std::nullopt);
  EXPECT_EQ(hf::image::formatFromName(""), std::nullopt);
  EXPECT_EQ(hf::image::formatFromName("exrx"), std::nullopt);
  EXPECT_EQ(hf::image::formatFromPath("out/shot.0001.EXR"), Format::Exr);
  EXPECT_EQ(hf::image::formatFromPath("preview.png"), Format::Png);
  EXPECT_EQ(hf::image::formatFromPath("noextension"), std::nullopt);
}

// --- EXR ---------------------------------------------------------------------------------------

TEST_F(ImageTest, ExrRoundTripKeepsChannelsWithHalfColourAndExactFloatDepth) {
  // Colour values that half cannot hold exactly, and depths that only float can.
  const Frame frame = makeFrame(7, 5, {"R", "G", "B", "A", "Z"}, [](int x, int y, std::size_t c) {
    if (c == 4) return (x == 6 && y == 4) ? kInf : 1.0f + 0.1234567f * static_cast<float>(x * 5 + y);
    return 0.1f + 0.037f * static_cast<float>(x + 3 * y) + 0.5f * static_cast<float>(c);
  });
  const fs::path path = dir_ / "frame.exr";
  hf::image::writeFrame(frame, path, Format::Exr, {});

  const Frame back = hf::image::readFrame(path);
  ASSERT_EQ(back.width, 7);
  ASSERT_EQ(back.height, 5);
  ASSERT_EQ(back.channelNames, (std::vector<std::string>{"R", "G", "B", "A", "Z"}));
  bool anyColourRounded = false;
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x) {
      for (std::size_t c = 0; c < 4; ++c) {
        const float original = frame.at(x, y, c);
        // Stored as half: exactly the nearest half, i.e. within half's relative precision.
        EXPECT_EQ(back.at(x, y, c), static_cast<float>(Imath::half(original))) << x << "," << y << "," << c;
        EXPECT_NEAR(back.at(x, y, c), original, std::abs(original) * 0x1p-11f);
        anyColourRounded |= back.at(x, y, c) != original;
      }
      EXPECT_EQ(back.at(x, y, 4), frame.at(x, y, 4)) << "Z must be float, exact, at " << x << "," << y;
    }
  EXPECT_TRUE(anyColourRounded) << "colour looks like it was stored as float, not half";
}

TEST_F(ImageTest, ExrFileHasPerChannelFormatsZipAndMetadata) {
  const Frame frame = makeFrame(4, 3, {"R", "G", "B", "A", "Z"}, [](int, int, std::size_t c) {
    return static_cast<float>(c) * 0.25f;
  });
  FrameInfo info;
  info.frame = 42;
  info.script = "scenes/hand.hfs";
  info.software = "handfactory 0.1.0";
  info.extra = {{"handfactory:camera", "main"}, {"handfactory:frame", "must not win"}, {"compression", "none"}};
  const fs::path path = dir_ / "meta.exr";
  hf::image::writeFrame(frame, path, Format::Exr, info);

  auto input = OIIO::ImageInput::open(path.string());
  ASSERT_TRUE(input) << OIIO::geterror();
  const OIIO::ImageSpec& spec = input->spec();
  EXPECT_STREQ(input->format_name(), "openexr");
  ASSERT_EQ(spec.nchannels, 5);
  for (int c = 0; c < 4; ++c) EXPECT_EQ(spec.channelformat(c), OIIO::TypeDesc::HALF) << spec.channelnames[c];
  EXPECT_EQ(spec.channelformat(4), OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(spec.alpha_channel, 3);
  EXPECT_EQ(spec.z_channel, 4);
  EXPECT_EQ(spec.get_string_attribute("compression"), "zips");
  const OIIO::ParamValue* frameAttribute = spec.find_attribute("handfactory:frame");
  ASSERT_NE(frameAttribute, nullptr);
  EXPECT_EQ(frameAttribute->type(), OIIO::TypeDesc::INT);
  EXPECT_EQ(spec.get_int_attribute("handfactory:frame"), 42);
  EXPECT_EQ(spec.get_string_attribute("handfactory:script"), "scenes/hand.hfs");
  EXPECT_EQ(spec.get_string_attribute("Software"), "handfactory 0.1.0");
  EXPECT_EQ(spec.get_string_attribute("handfactory:camera"), "main");
}

TEST_F(ImageTest, ExrWithoutColourChannelsIsAllFloat) {
  const Frame frame = makeFrame(3, 2, {"Z"}, [](int x, int y, std::size_t) { return 10.0f + 0.001f * (x + y); });
  const fs::path path = dir_ / "depth.exr";
  writeExr(frame, path);
  auto input = OIIO::ImageInput::open(path.string());
  ASSERT_TRUE(input) << OIIO::geterror();
  EXPECT_EQ(input->spec().format, OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(input->spec().channelformat(0), OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(hf::image::readFrame(path).pixels, frame.pixels);
}

TEST_F(ImageTest, FormatArgumentWinsOverExtension) {
  const fs::path path = dir_ / "really_an_exr.png";
  writeExr(gradientRgba(2, 2), path);
  auto input = OIIO::ImageInput::open(path.string());
  ASSERT_TRUE(input) << OIIO::geterror();
  EXPECT_STREQ(input->format_name(), "openexr");
}

// --- EXR for compositing: AOV channels and the camera ----------------------------------------

const std::vector<std::string> kAovChannels = {"R",   "G",   "B",   "A",        "Z",        "N.x",      "N.y", "N.z",
                                               "P.x", "P.y", "P.z", "albedo.R", "albedo.G", "albedo.B", "id"};

bool isHalfChannel(const std::string& name) { return name == "R" || name == "G" || name == "B" || name == "A"; }

// Distinct per pixel and channel, and (except id, a small integer as object/part ids are) not
// representable in half, so a channel stored as half shows up as rounded.
float aovValue(int x, int y, std::size_t c) {
  if (kAovChannels[c] == "id") return static_cast<float>(3 + x + 4 * y);
  return 0.1234567f + 1.0f * static_cast<float>(c) + 0.0103f * static_cast<float>(x + 4 * y) -
         (c >= 5 && c <= 7 ? 1.5f : 0.0f);  // N.* partly negative
}

Frame aovFrame() { return makeFrame(4, 3, kAovChannels, aovValue); }

// A camera 3 m from the origin, turned a little, and a perspective projection for a 4x3 image
// in the convention of FrameInfo (glTF camera, row vectors, screen x in [-1, 1]).
hf::Mat44f testWorldToCamera() {
  const hf::Mat44f cameraToWorld = hf::objectTransform(hf::Vec3f(0.3f, 1.7f, 3.0f), hf::Vec3f(-12.5f, 20.0f, 1.0f), 1.0f);
  return cameraToWorld.inverse();
}
hf::Mat44f testWorldToScreen() {
  const float focal = 1.0f / std::tan(hf::radians(20.0f));  // 40 degree horizontal field of view
  const float near = 0.01f, far = 100.0f;
  hf::Mat44f projection(focal, 0, 0, 0,  //
                        0, focal, 0, 0,  //
                        0, 0, (far + near) / (near - far), -1,  //
                        0, 0, 2 * far * near / (near - far), 0);
  return testWorldToCamera() * projection;
}

std::string lowercase(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return text;
}

// Runs `command` through the shell and returns what it printed on stdout and stderr; `status` gets
// the exit status (-1 if it did not exit normally).
std::string runCommand(const std::string& command, int& status) {
  std::string output;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) {
    status = -1;
    return output;
  }
  char buffer[4096];
  std::size_t got;
  while ((got = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, got);
  const int raw = ::pclose(pipe);
  status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return output;
}

TEST_F(ImageTest, ExrAovFrameRoundTripsEveryChannelByName) {
  const Frame frame = aovFrame();
  const fs::path path = dir_ / "aov.exr";
  writeExr(frame, path);

  const Frame back = hf::image::readFrame(path);
  ASSERT_EQ(back.width, 4);
  ASSERT_EQ(back.height, 3);
  ASSERT_EQ(back.channelCount(), kAovChannels.size());
  // readFrame promises R, G, B, A first; the rest only by name.
  EXPECT_EQ(std::vector<std::string>(back.channelNames.begin(), back.channelNames.begin() + 4),
            (std::vector<std::string>{"R", "G", "B", "A"}));
  EXPECT_EQ(std::set<std::string>(back.channelNames.begin(), back.channelNames.end()),
            std::set<std::string>(kAovChannels.begin(), kAovChannels.end()));
  for (std::size_t c = 0; c < kAovChannels.size(); ++c) {
    const std::string& name = kAovChannels[c];
    const int stored = back.channelIndex(name);
    ASSERT_GE(stored, 0) << name;
    bool rounded = false;
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) {
        const float original = frame.at(x, y, c), read = back.at(x, y, static_cast<std::size_t>(stored));
        if (isHalfChannel(name)) {
          EXPECT_EQ(read, static_cast<float>(Imath::half(original))) << name << " at " << x << "," << y;
          EXPECT_NEAR(read, original, std::abs(original) * 0x1p-11f) << name;
          rounded |= read != original;
        } else {
          EXPECT_EQ(read, original) << name << " must be float, exact, at " << x << "," << y;
        }
      }
    if (isHalfChannel(name)) {
      EXPECT_TRUE(rounded) << name << " looks stored as float, not half";
    }
  }
}

TEST_F(ImageTest, ExrHeaderHasTypesZipCameraMatricesAndProvenance) {
  FrameInfo info;
  info.frame = 17;
  info.script = "scenes/grasp_glass.hfs";
  info.worldToCamera = testWorldToCamera();
  info.worldToScreen = testWorldToScreen();
  const fs::path path = dir_ / "camera.exr";
  hf::image::writeFrame(aovFrame(), path, Format::Exr, info);

  const FrameHeader header = hf::image::readFrameHeader(path);
  EXPECT_EQ(header.format, "openexr");
  EXPECT_EQ(header.width, 4);
  EXPECT_EQ(header.height, 3);
  EXPECT_EQ(header.channelNames, hf::image::readFrame(path).channelNames) << "readFrame's order";
  ASSERT_EQ(header.channelTypes.size(), header.channelNames.size());
  EXPECT_EQ(std::set<std::string>(header.channelNames.begin(), header.channelNames.end()),
            std::set<std::string>(kAovChannels.begin(), kAovChannels.end()));
  for (std::size_t c = 0; c < header.channelNames.size(); ++c)
    EXPECT_EQ(header.channelTypes[c], isHalfChannel(header.channelNames[c]) ? "half" : "float")
        << header.channelNames[c];
  EXPECT_EQ(header.compression, "zips");
  ASSERT_TRUE(header.worldToCamera.has_value());
  ASSERT_TRUE(header.worldToScreen.has_value());
  EXPECT_EQ(std::memcmp(header.worldToCamera->getValue(), info.worldToCamera->getValue(), 16 * sizeof(float)), 0)
      << "worldToCamera must round-trip bit for bit";
  EXPECT_EQ(std::memcmp(header.worldToScreen->getValue(), info.worldToScreen->getValue(), 16 * sizeof(float)), 0)
      << "worldToScreen must round-trip bit for bit";
  EXPECT_EQ(header.frame, 17);
  EXPECT_EQ(header.script, "scenes/grasp_glass.hfs");

  // The same through OpenImageIO directly: per-channel formats and the standard matrix type.
  auto input = OIIO::ImageInput::open(path.string());
  ASSERT_TRUE(input) << OIIO::geterror();
  const OIIO::ImageSpec& spec = input->spec();
  for (int c = 0; c < spec.nchannels; ++c)
    EXPECT_EQ(spec.channelformat(c), isHalfChannel(spec.channelnames[c]) ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT)
        << spec.channelnames[c];
  EXPECT_EQ(spec.alpha_channel, 3);
  ASSERT_GE(spec.z_channel, 0);
  EXPECT_EQ(spec.channelnames[spec.z_channel], "Z");
  for (const char* name : {"worldtocamera", "worldtoscreen"}) {
    const OIIO::ParamValue* matrix = spec.find_attribute(name);
    ASSERT_NE(matrix, nullptr) << name;
    EXPECT_EQ(matrix->type(), OIIO::TypeMatrix44) << name;
  }
}

TEST_F(ImageTest, ExrWithoutCameraHasNoMatrices) {
  const fs::path path = dir_ / "nocamera.exr";
  writeExr(aovFrame(), path);
  const FrameHeader header = hf::image::readFrameHeader(path);
  EXPECT_FALSE(header.worldToCamera.has_value());
  EXPECT_FALSE(header.worldToScreen.has_value());
  EXPECT_EQ(header.frame, 0) << "FrameInfo's default frame number is still stored";
  EXPECT_EQ(header.script, "");
}

// A compositor's view of the file, with OpenImageIO's own tool standing in for the compositor.
TEST_F(ImageTest, OiiotoolSeesChannelNamesTypesAndCamera) {
  int status = 0;
  runCommand("command -v oiiotool", status);
  ASSERT_EQ(status, 0) << "oiiotool is not on PATH (Debian: apt-get install openimageio-tools); this test needs it";

  FrameInfo info;
  info.frame = 5;
  info.script = "scenes/hand.hfs";
  info.worldToCamera = testWorldToCamera();
  info.worldToScreen = testWorldToScreen();
  const fs::path path = dir_ / "compositor.exr";
  hf::image::writeFrame(aovFrame(), path, Format::Exr, info);

  const std::string output = runCommand("oiiotool --info -v '" + path.string() + "'", status);
  ASSERT_EQ(status, 0) << output;
  for (const std::string& name : kAovChannels) {
    const std::string entry = " " + name + (isHalfChannel(name) ? " (half)" : " (float)");
    EXPECT_NE(output.find(entry), std::string::npos) << "no \"" << entry << "\" in:\n" << output;
  }
  EXPECT_NE(output.find("compression: \"zips\""), std::string::npos) << output;
  EXPECT_NE(lowercase(output).find("worldtocamera"), std::string::npos) << output;
  EXPECT_NE(lowercase(output).find("worldtoscreen"), std::string::npos) << output;
  EXPECT_NE(output.find("handfactory:frame: 5"), std::string::npos) << output;
  EXPECT_NE(output.find("handfactory:script: \"scenes/hand.hfs\""), std::string::npos) << output;
}

TEST_F(ImageTest, NonFiniteCameraMatricesAreRefused) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  FrameInfo badCamera;
  badCamera.worldToCamera = testWorldToCamera();
  badCamera.worldToCamera->x[2][1] = nan;
  FrameInfo badScreen;
  badScreen.worldToScreen = testWorldToScreen();
  badScreen.worldToScreen->x[3][3] = kInf;
  for (Format format : {Format::Exr, Format::Png}) {
    try {
      hf::image::writeFrame(aovFrame(), dir_ / "bad.exr", format, badCamera);
      FAIL() << "expected ImageError";
    } catch (const ImageError& error) {
      EXPECT_NE(std::string(error.what()).find("worldToCamera"), std::string::npos) << error.what();
    }
    EXPECT_THROW(hf::image::writeFrame(aovFrame(), dir_ / "bad.exr", format, badScreen), ImageError);
  }
  EXPECT_TRUE(namesIn(dir_).empty()) << "nothing written, no temporary left";
}

TEST_F(ImageTest, ChannelNamesMustBeUniqueAndNonEmpty) {
  const Frame repeated = makeFrame(2, 2, {"R", "G", "B", "N.x", "N.x"}, [](int, int, std::size_t c) { return float(c); });
  const Frame unnamed = makeFrame(2, 2, {"R", "G", "B", ""}, [](int, int, std::size_t c) { return float(c); });
  EXPECT_THROW(writeExr(repeated, dir_ / "repeated.exr"), ImageError);
  EXPECT_THROW(writeExr(unnamed, dir_ / "unnamed.exr"), ImageError);
  EXPECT_TRUE(namesIn(dir_).empty());
}

TEST_F(ImageTest, PngIgnoresCameraMatricesAndExtraChannels) {
  FrameInfo info;
  info.script = "scenes/hand.hfs";
  info.worldToCamera = testWorldToCamera();
  info.worldToScreen = testWorldToScreen();
  const fs::path path = dir_ / "review.png";
  hf::image::writeFrame(aovFrame(), path, Format::Png, info);

  const FrameHeader header = hf::image::readFrameHeader(path);
  EXPECT_EQ(header.format, "png");
  EXPECT_EQ(header.channelNames, (std::vector<std::string>{"R", "G", "B", "A"}));
  EXPECT_EQ(header.channelTypes, std::vector<std::string>(4, "uint8"));
  EXPECT_FALSE(header.worldToCamera.has_value());
  EXPECT_FALSE(header.worldToScreen.has_value());
  EXPECT_EQ(header.script, "scenes/hand.hfs") << "string metadata is still written";
  // The same frame without matrices gives the same pixels: they change nothing in a PNG.
  const fs::path plain = dir_ / "plain.png";
  FrameInfo noCamera;
  noCamera.script = info.script;
  hf::image::writeFrame(aovFrame(), plain, Format::Png, noCamera);
  EXPECT_EQ(hf::image::readFrame(path).pixels, hf::image::readFrame(plain).pixels);
}

TEST_F(ImageTest, ReadingTheHeaderOfAMissingFileThrows) {
  EXPECT_THROW(hf::image::readFrameHeader(dir_ / "missing.exr"), ImageError);
  std::ofstream(dir_ / "garbage.exr") << "this is not an image";
  EXPECT_THROW(hf::image::readFrameHeader(dir_ / "garbage.exr"), ImageError);
}

// --- PNG ---------------------------------------------------------------------------------------

TEST_F(ImageTest, PngEncodesSrgbClampsAndRounds) {
  const std::vector<float> linear = {0.0f, 0.5f, 1.0f, 2.0f, -1.0f, 0.18f, 0.002f, kInf};
  const Frame frame = makeFrame(static_cast<int>(linear.size()), 1, {"R", "G", "B"},
                                [&](int x, int, std::size_t) { return linear[x]; });
  const fs::path path = dir_ / "srgb.png";
  hf::image::writeFrame(frame, path, Format::Png, {});

  int channels = 0;
  const std::vector<std::uint8_t> bytes = readBytes(path, channels);
  ASSERT_EQ(channels, 3) << "no A in the frame, so RGB";
  auto at = [&](int x) { return static_cast<int>(bytes[static_cast<std::size_t>(x) * 3]); };
  EXPECT_EQ(at(0), 0);
  EXPECT_NEAR(at(1), 188, 1);  // 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354
  EXPECT_EQ(at(2), 255);
  EXPECT_EQ(at(3), 255) << "values above 1 clamp";
  EXPECT_EQ(at(4), 0) << "negative values clamp";
  EXPECT_NEAR(at(5), 118, 1);  // 18% grey
  EXPECT_EQ(at(6), 7) << "linear segment: 12.92 * 0.002 * 255 = 6.59";
  EXPECT_EQ(at(7), 255);
  for (int x = 0; x < frame.width; ++x)
    for (int c = 1; c < 3; ++c) EXPECT_EQ(bytes[x * 3 + c], bytes[x * 3]) << "grey stays grey";
}

TEST_F(ImageTest, PngWithAlphaIsRgbaWithLinearAlphaAndStraightColour) {
  // Pixel 0 opaque; pixel 1 half-covered, premultiplied: colour 0.25 over alpha 0.5 is 0.5 straight.
  const std::vector<std::vector<float>> pixels = {{0.5f, 1.0f, 0.0f, 1.0f, 7.0f}, {0.25f, 0.25f, 0.25f, 0.5f, 7.0f},
                                                  {0.0f, 0.0f, 0.0f, 0.0f, kInf}};
  const Frame frame = makeFrame(3, 1, {"R", "G", "B", "A", "Z"},
                                [&](int x, int, std::size_t c) { return pixels[x][c]; });
  const fs::path path = dir_ / "alpha.png";
  FrameInfo info;
  info.software = "handfactory test";
  hf::image::writeFrame(frame, path, Format::Png, info);

  int channels = 0;
  const std::vector<std::uint8_t> bytes = readBytes(path, channels);
  ASSERT_EQ(channels, 4) << "RGBA, Z dropped";
  const std::vector<int> expected = {188, 255, 0, 255, /**/ 188, 188, 188, 128, /**/ 0, 0, 0, 0};
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_NEAR(bytes[i], expected[i], 1) << "value " << i;
  EXPECT_EQ(bytes[7], 128) << "alpha 0.5 is linear: round(127.5)";

  auto input = OIIO::ImageInput::open(path.string());
  ASSERT_TRUE(input);
  EXPECT_STREQ(input->format_name(), "png");
  EXPECT_EQ(input->spec().format, OIIO::TypeDesc::UINT8);
  EXPECT_EQ(input->spec().get_string_attribute("Software"), "handfactory test");
}

TEST_F(ImageTest, PngNeedsColourChannels) {
  const Frame depthOnly = makeFrame(2, 2, {"Z"}, [](int, int, std::size_t) { return 1.0f; });
  EXPECT_THROW(hf::image::writeFrame(depthOnly, dir_ / "depth.png", Format::Png, {}), ImageError);
  EXPECT_TRUE(namesIn(dir_).empty());
}

// --- atomic writing and failures --------------------------------------------------------------

TEST_F(ImageTest, CreatesMissingDirectoriesAndLeavesNoTemporary) {
  const fs::path path = dir_ / "shots" / "a" / "frame.0001.exr";
  writeExr(gradientRgba(3, 3), path);
  EXPECT_EQ(namesIn(path.parent_path()), std::set<std::string>{"frame.0001.exr"});
  EXPECT_EQ(hf::image::readFrame(path).pixels, gradientRgba(3, 3).pixels);
}

TEST_F(ImageTest, RewritingReplacesTheFileWhole) {
  const fs::path path = dir_ / "frame.png";
  const Frame dark = makeFrame(4, 4, {"R", "G", "B"}, [](int, int, std::size_t) { return 0.0f; });
  const Frame bright = makeFrame(4, 4, {"R", "G", "B"}, [](int, int, std::size_t) { return 1.0f; });
  hf::image::writeFrame(dark, path, Format::Png, {});
  hf::image::writeFrame(bright, path, Format::Png, {});
  EXPECT_EQ(namesIn(dir_), std::set<std::string>{"frame.png"});
  for (float value : hf::image::readFrame(path).pixels) EXPECT_EQ(value, 1.0f);
}

TEST_F(ImageTest, UncreatableDirectoryThrowsAndLeavesNothing) {
  const fs::path blocker = dir_ / "blocker";
  std::ofstream(blocker) << "a regular file where a directory should be";
  const fs::path path = blocker / "sub" / "frame.exr";
  try {
    writeExr(gradientRgba(2, 2), path);
    FAIL() << "expected ImageError";
  } catch (const ImageError& error) {
    EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
  }
  EXPECT_EQ(namesIn(dir_), std::set<std::string>{"blocker"});
  EXPECT_TRUE(fs::is_regular_file(blocker));
}

TEST_F(ImageTest, FailureAfterWritingRemovesTheTemporary) {
  // The image itself writes fine; only the final rename fails, because a directory is in the way.
  const fs::path path = dir_ / "frame.exr";
  fs::create_directories(path / "occupied");
  EXPECT_THROW(writeExr(gradientRgba(2, 2), path), ImageError);
  EXPECT_EQ(namesIn(dir_), std::set<std::string>{"frame.exr"});
  EXPECT_TRUE(fs::is_directory(path));
}

TEST_F(ImageTest, FailedWriteKeepsThePreviousFile) {
  const fs::path path = dir_ / "frame.exr";
  writeExr(gradientRgba(2, 2), path);
  Frame broken = gradientRgba(2, 2);
  broken.pixels.pop_back();
  EXPECT_THROW(writeExr(broken, path), ImageError);
  EXPECT_EQ(namesIn(dir_), std::set<std::string>{"frame.exr"});
  EXPECT_EQ(hf::image::readFrame(path).pixels, gradientRgba(2, 2).pixels);
}

TEST_F(ImageTest, MalformedFramesAreRejected) {
  Frame empty;
  EXPECT_THROW(writeExr(empty, dir_ / "empty.exr"), ImageError);
  Frame noChannels = makeFrame(2, 2, {}, [](int, int, std::size_t) { return 0.0f; });
  EXPECT_THROW(writeExr(noChannels, dir_ / "none.exr"), ImageError);
  EXPECT_THROW(writeExr(gradientRgba(2, 2), dir_ / ".."), ImageError);
  EXPECT_TRUE(namesIn(dir_).empty());
}

// --- what the EXR stores, as OpenEXR itself decodes it -------------------------------------------

// Every channel's stored bits, as OpenEXR's C++ reader decodes them (its own zlib inflate and ZIP
// reconstruction): per channel in file order, half channels as 16-bit, float ones as 32-bit words.
struct StoredChannels {
  std::vector<std::string> names;
  std::vector<std::string> types;
  std::vector<std::vector<std::uint32_t>> bits;
};
StoredChannels readStoredBits(const fs::path& path) {
  Imf::InputFile in(path.c_str());
  const Imath::Box2i window = in.header().dataWindow();
  const int width = window.max.x - window.min.x + 1, height = window.max.y - window.min.y + 1;
  StoredChannels out;
  std::vector<std::vector<Imath::half>> halves;
  std::vector<std::vector<float>> floats;
  Imf::FrameBuffer buffer;
  for (auto it = in.header().channels().begin(); it != in.header().channels().end(); ++it) {
    out.names.push_back(it.name());
    const std::size_t n = static_cast<std::size_t>(width) * height;
    if (it.channel().type == Imf::HALF) {
      out.types.push_back("half");
      halves.emplace_back(n);
      floats.emplace_back();
      buffer.insert(it.name(), Imf::Slice(Imf::HALF, reinterpret_cast<char*>(halves.back().data()), sizeof(Imath::half),
                                          sizeof(Imath::half) * width));
    } else {
      out.types.push_back(it.channel().type == Imf::FLOAT ? "float" : "other");
      floats.emplace_back(n);
      halves.emplace_back();
      buffer.insert(it.name(), Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(floats.back().data()), sizeof(float),
                                          sizeof(float) * width));
    }
  }
  in.setFrameBuffer(buffer);
  in.readPixels(window.min.y, window.max.y);
  for (std::size_t c = 0; c < out.names.size(); ++c) {
    std::vector<std::uint32_t> bits;
    for (Imath::half h : halves[c]) bits.push_back(h.bits());
    for (float f : floats[c]) bits.push_back(std::bit_cast<std::uint32_t>(f));
    out.bits.push_back(std::move(bits));
  }
  return out;
}

float halfFromBits(std::uint16_t bits) {
  Imath::half h;
  h.setBits(bits);
  return static_cast<float>(h);
}

// Rows of three kinds: random bits in every channel (NaNs with payloads, infinities, denormals,
// -0), a constant row, and smooth ramps. An odd width.
Frame mixedScanlinesFrame(int width, int height) {
  std::mt19937 random(12345);
  return makeFrame(width, height, {"id", "Z", "R", "G", "N.x", "B", "A", "albedo.R", "P.z"},
                   [&](int x, int y, std::size_t c) {
                     if (y % 3 == 0) {
                       const auto bits = static_cast<std::uint32_t>(random());
                       // Colour is stored as half: random half bits, so that every one survives.
                       return c == 2 || c == 3 || c == 5 || c == 6 ? halfFromBits(static_cast<std::uint16_t>(bits))
                                                                   : std::bit_cast<float>(bits);
                     }
                     if (y % 3 == 1) return c == 1 ? kInf : 0.25f;
                     return 0.001f * static_cast<float>(x * (static_cast<int>(c) + 1)) - 0.37f * static_cast<float>(y);
                   });
}

TEST_F(ImageTest, ExrStoresTheFramesBitsWhateverTheThreadCount) {
  // What OpenEXR decodes must be the frame itself: every float channel bit for bit (NaN payloads,
  // infinities, denormals, -0), R G B A as Imath's half of the value, each under its own name.
  const Frame frame = mixedScanlinesFrame(131, 37);
  const fs::path path = dir_ / "frame.exr";
  for (int threads : {1, 2}) {
    hf::image::setWriterThreads(threads);
    hf::image::writeFrame(frame, path, Format::Exr, {});
    const StoredChannels got = readStoredBits(path);
    ASSERT_EQ(got.names, (std::vector<std::string>{"A", "B", "G", "N.x", "P.z", "R", "Z", "albedo.R", "id"}));
    for (std::size_t c = 0; c < got.names.size(); ++c) {
      const int source = frame.channelIndex(got.names[c]);
      const bool half = got.names[c].size() == 1 && std::string("RGBA").find(got.names[c]) != std::string::npos;
      EXPECT_EQ(got.types[c], half ? "half" : "float") << got.names[c];
      std::vector<std::uint32_t> want;
      for (int y = 0; y < frame.height; ++y)
        for (int x = 0; x < frame.width; ++x) {
          const float value = frame.at(x, y, static_cast<std::size_t>(source));
          want.push_back(half ? Imath::half(value).bits() : std::bit_cast<std::uint32_t>(value));
        }
      EXPECT_TRUE(got.bits[c] == want) << got.names[c] << " at " << threads << " threads";
    }
  }
  hf::image::setWriterThreads(0);
}

TEST_F(ImageTest, ExrKeepsTheAttributesAndSkipsClashingExtras) {
  FrameInfo info;
  info.frame = -12;
  info.script = "shots/a.hf";
  info.software = "handfactory test";
  info.extra = {{"compression", "none"}, {"handfactory:frame", "x"}, {"", "nameless"}, {"note", "kept"},
                {std::string(200, 'n'), "a long attribute name"}};
  const fs::path path = dir_ / "frame.exr";
  hf::image::writeFrame(gradientRgba(5, 3), path, Format::Exr, info);
  Imf::InputFile in(path.c_str());
  EXPECT_EQ(in.header().compression(), Imf::ZIPS_COMPRESSION);
  const auto* frame = in.header().findTypedAttribute<Imf::IntAttribute>("handfactory:frame");
  ASSERT_NE(frame, nullptr);
  EXPECT_EQ(frame->value(), -12);
  const auto* note = in.header().findTypedAttribute<Imf::StringAttribute>("note");
  ASSERT_NE(note, nullptr);
  EXPECT_EQ(note->value(), "kept");
  const auto* longName = in.header().findTypedAttribute<Imf::StringAttribute>(std::string(200, 'n'));
  ASSERT_NE(longName, nullptr);
  EXPECT_EQ(longName->value(), "a long attribute name");
  EXPECT_EQ(hf::image::readFrame(path).pixels, gradientRgba(5, 3).pixels);

  // A long channel name too (the file's long-name flag).
  const std::string longChannel = "layer." + std::string(60, 'c');
  hf::image::writeFrame(makeFrame(2, 2, {"R", longChannel}, [](int, int, std::size_t c) { return c * 1.5f; }), path, Format::Exr, {});
  const Frame back = hf::image::readFrame(path);
  ASSERT_GE(back.channelIndex(longChannel), 0);
  EXPECT_EQ(back.at(1, 1, back.channelIndex(longChannel)), 1.5f);
}

TEST_F(ImageTest, ExrThatCannotBeWrittenWholeThrowsAndLeavesNothing) {
  // Files may not grow beyond 64 KiB for a moment (the soft limit only, so it can be raised back):
  // the EXR (about 1 MB of random bits) fails part-way, and nothing of it may stay behind. In this
  // process rather than a forked child, whose OpenEXR thread pool would have no threads.
  const Frame frame = makeFrame(256, 256, {"R", "G", "B", "A", "Z"}, [](int x, int y, std::size_t c) {
    return std::bit_cast<float>(static_cast<std::uint32_t>((x * 2654435761u) ^ (y * 40503u) ^ (c * 977u)));
  });
  const fs::path path = dir_ / "frame.exr";
  rlimit saved{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto previousHandler = std::signal(SIGXFSZ, SIG_IGN);  // a failed write(2), not a killed process
  rlimit small = saved;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message;
  try {
    hf::image::writeFrame(frame, path, Format::Exr, {});
  } catch (const ImageError& error) {
    message = error.what();
  }
  setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, previousHandler);
  EXPECT_NE(message.find(path.string()), std::string::npos) << "no error, or one without the path: " << message;
  EXPECT_NE(message.find("cannot write"), std::string::npos) << message;
  EXPECT_TRUE(namesIn(dir_).empty());
}

// --- writing several files, threads ----------------------------------------------------------

TEST(SrgbEncoderTest, GivesTheReferenceByteForEveryFloatTried) {
  const hf::image::detail::SrgbEncoder& encode = hf::image::detail::srgbEncoder();
  std::size_t tried = 0, wrong = 0;
  float firstWrong = 0.0f;
  auto check = [&](float value) {
    ++tried;
    if (encode(value) != hf::image::detail::srgbByteReference(value) && wrong++ == 0) firstWrong = value;
  };
  // A stride over every float of [0, 1], then every float within 3000 ulps of each of the 255
  // places where the byte changes (found from the reference, by bisection in the test).
  const std::uint32_t one = std::bit_cast<std::uint32_t>(1.0f);
  for (std::uint32_t bits = 0; bits <= one; bits += 4099) check(std::bit_cast<float>(bits));
  for (unsigned k = 1; k < 256; ++k) {
    std::uint32_t low = 0, high = one;
    while (low < high) {
      const std::uint32_t mid = low + (high - low) / 2;
      if (hf::image::detail::srgbByteReference(std::bit_cast<float>(mid)) >= k) high = mid;
      else low = mid + 1;
    }
    for (std::uint32_t bits = low > 3000 ? low - 3000 : 0; bits <= std::min(one, low + 3000); ++bits) check(std::bit_cast<float>(bits));
  }
  for (float special : {-0.0f, -1.0f, 1.0f, 1.5f, 1e30f, std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                        std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::denorm_min(), 0.0031308f, 0.5f})
    check(special);
  EXPECT_GT(tried, 1'500'000u);
  EXPECT_EQ(wrong, 0u) << "first mismatch at " << firstWrong;
  EXPECT_EQ(encode(0.5f), 188);  // a known value: sRGB(0.5) = 0.7354
  EXPECT_EQ(encode(0.0031308f), 10);
}

TEST_F(ImageTest, WriteFramesWritesTheSameBytesAtOneAndTwoThreads) {
  const Frame frame = makeFrame(64, 48, {"R", "G", "B", "A", "Z"}, [](int x, int y, std::size_t c) {
    return c == 4 ? 1.0f + 0.37f * static_cast<float>(x * y) : static_cast<float>((x * 7 + y * 3 + static_cast<int>(c)) % 17) / 16.0f;
  });
  FrameInfo info;
  info.frame = 7;
  auto bytesOf = [](const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), {});
  };
  // Per thread count: the EXR's bytes and the PNG's.
  std::vector<std::pair<std::vector<char>, std::vector<char>>> results;
  // Several rounds: which pool thread compresses which line block varies from one to the next.
  for (int round = 0; round < 6; ++round) {
    for (int threads : {1, 2, 0}) {
      hf::image::setWriterThreads(threads);
      std::string stem = "t";  // appended, not "t" + ...: GCC 12's false -Wrestrict (bug 105329)
      stem += std::to_string(threads);
      const fs::path exr = dir_ / (stem + ".exr"), png = dir_ / (stem + ".png");
      hf::image::writeFrames(frame, {{exr, Format::Exr}, {png, Format::Png}}, info);
      results.emplace_back(bytesOf(exr), bytesOf(png));
      EXPECT_FALSE(results.back().first.empty());
      EXPECT_FALSE(results.back().second.empty());
    }
  }
  hf::image::setWriterThreads(0);
  auto firstDifference = [](const std::vector<char>& a, const std::vector<char>& b) {
    const auto [ia, ib] = std::mismatch(a.begin(), a.end(), b.begin(), b.end());
    return "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size()) + ", first difference at byte " +
           std::to_string(ia - a.begin());
  };
  for (std::size_t i = 1; i < results.size(); ++i) {
    EXPECT_TRUE(results[0].first == results[i].first) << "EXR, write " << i << ": " << firstDifference(results[0].first, results[i].first);
    EXPECT_TRUE(results[0].second == results[i].second) << "PNG, write " << i << ": " << firstDifference(results[0].second, results[i].second);
  }
  EXPECT_THROW(hf::image::setWriterThreads(-1), std::invalid_argument);
}

TEST_F(ImageTest, WriterThreadsSurviveOpenImageIOReadingAnExr) {
  writeExr(gradientRgba(4, 4), dir_ / "a.exr");
  for (int threads : {1, 3}) {
    hf::image::setWriterThreads(threads);
    EXPECT_EQ(Imf::globalThreadCount(), threads == 1 ? 0 : threads);
    // OpenImageIO sizes OpenEXR's pool itself when it opens an EXR (an ENVIRONMENT map, a diff).
    (void)hf::image::readFrame(dir_ / "a.exr");
    EXPECT_EQ(Imf::globalThreadCount(), threads == 1 ? 0 : threads) << threads;
  }
  hf::image::setWriterThreads(0);
}

TEST_F(ImageTest, WriteFramesAttemptsEveryFileAndThrowsTheFirstFailure) {
  for (int threads : {1, 2}) {
    hf::image::setWriterThreads(threads);
    const fs::path blocked = dir_ / ("blocked" + std::to_string(threads) + ".exr");
    fs::create_directories(blocked / "occupied");  // the rename onto it fails
    const fs::path good = dir_ / ("good" + std::to_string(threads) + ".png");
    try {
      hf::image::writeFrames(gradientRgba(4, 4), {{blocked, Format::Exr}, {good, Format::Png}}, {});
      ADD_FAILURE() << "writeFrames did not throw at " << threads << " threads";
    } catch (const ImageError& e) {
      EXPECT_NE(std::string(e.what()).find(blocked.filename().string()), std::string::npos) << e.what();
    }
    EXPECT_TRUE(fs::is_regular_file(good)) << threads << " threads: the other file was not written";
    EXPECT_TRUE(fs::is_directory(blocked));
  }
  hf::image::setWriterThreads(0);
  // Hidden temporaries are all gone.
  for (const std::string& name : namesIn(dir_)) EXPECT_NE(name.front(), '.') << name;
}

TEST_F(ImageTest, ReadingMissingOrGarbageFilesThrows) {
  EXPECT_THROW(hf::image::readFrame(dir_ / "missing.exr"), ImageError);
  std::ofstream(dir_ / "garbage.exr") << "this is not an image";
  std::ofstream(dir_ / "garbage.png") << "\x89PNG but then nothing";
  EXPECT_THROW(hf::image::readFrame(dir_ / "garbage.exr"), ImageError);
  EXPECT_THROW(hf::image::readFrame(dir_ / "garbage.png"), ImageError);
}

// --- compare -----------------------------------------------------------------------------------

class CompareTest : public ImageTest {
 protected:
  // Writes an 8x8 RGBA gradient with pixel (x, y) channel c offset by `delta`.
  fs::path writeVariant(const std::string& name, int x, int y, std::size_t c, float delta) {
    Frame frame = gradientRgba(8, 8);
    frame.at(x, y, c) += delta;
    const fs::path path = dir_ / name;
    writeExr(frame, path);
    return path;
  }
  fs::path reference() { return writeVariant("reference.exr", 0, 0, 0, 0.0f); }
};

TEST_F(CompareTest, IdenticalImagesAreEqual) {
  const fs::path a = reference();
  const fs::path b = writeVariant("copy.exr", 0, 0, 0, 0.0f);
  const CompareResult result = hf::image::compareFiles(a, b, {});
  EXPECT_EQ(result.status, CompareStatus::Equal) << result.message;
  EXPECT_EQ(result.maxError, 0.0);
  EXPECT_EQ(result.meanError, 0.0);
  EXPECT_EQ(result.failCount, 0u);
  EXPECT_EQ(result.warnCount, 0u);
  EXPECT_EQ(result.pixelCount, 64u);
  EXPECT_TRUE(std::isinf(result.psnr));
  EXPECT_NE(result.message.find("PASS"), std::string::npos) << result.message;
}

TEST_F(CompareTest, OnePixelBeyondThresholdFailsAndIsLocated) {
  const fs::path a = reference();
  const fs::path b = writeVariant("off.exr", 5, 2, 1, 0.25f);
  const CompareResult result = hf::image::compareFiles(a, b, {});
  EXPECT_EQ(result.status, CompareStatus::Failure) << result.message;
  EXPECT_EQ(result.failCount, 1u);
  EXPECT_EQ(result.warnCount, 1u);
  EXPECT_EQ(result.maxX, 5);
  EXPECT_EQ(result.maxY, 2);
  EXPECT_EQ(result.maxChannel, 1);
  EXPECT_DOUBLE_EQ(result.maxError, 0.25);
  EXPECT_DOUBLE_EQ(result.meanError, 0.25 / (64 * 4));
  EXPECT_NE(result.message.find("@ (5, 2, G)"), std::string::npos) << result.message;
  EXPECT_NE(result.message.find("FAILURE"), std::string::npos) << result.message;
  EXPECT_EQ(static_cast<int>(result.status), 2) << "idiff's exit code";
}

TEST_F(CompareTest, FailPercentAllowsAFewFailingPixels) {
  const fs::path a = reference();
  const fs::path b = writeVariant("off.exr", 1, 1, 0, 0.25f);  // 1 of 64 pixels: 1.5625 %
  CompareOptions options;
  options.failPercent = 2.0f;
  options.warnPercent = 2.0f;
  EXPECT_EQ(hf::image::compareFiles(a, b, options).status, CompareStatus::Equal);

  options.warnPercent = 1.0f;
  const CompareResult warned = hf::image::compareFiles(a, b, options);
  EXPECT_EQ(warned.status, CompareStatus::Warning) << warned.message;
  EXPECT_NE(warned.message.find("WARNING"), std::string::npos);

  options.failPercent = 1.5f;
  EXPECT_EQ(hf::image::compareFiles(a, b, options).status, CompareStatus::Failure);
}

TEST_F(CompareTest, DifferenceBetweenWarnAndFailThresholdsWarns) {
  const fs::path a = reference();
  const fs::path b = writeVariant("off.exr", 7, 7, 2, 0.0625f);
  CompareOptions options;
  options.failThreshold = 0.1f;
  options.warnThreshold = 0.01f;
  const CompareResult result = hf::image::compareFiles(a, b, options);
  EXPECT_EQ(result.status, CompareStatus::Warning) << result.message;
  EXPECT_EQ(result.failCount, 0u);
  EXPECT_EQ(result.warnCount, 1u);
  EXPECT_EQ(static_cast<int>(result.status), 1);

  options.warnThreshold = 0.1f;
  EXPECT_EQ(hf::image::compareFiles(a, b, options).status, CompareStatus::Equal);
}

TEST_F(CompareTest, HardLimitsOverridePercentages) {
  const fs::path a = reference();
  const fs::path b = writeVariant("off.exr", 3, 4, 0, 0.5f);
  CompareOptions options;
  options.failPercent = 50.0f;
  options.warnPercent = 50.0f;
  EXPECT_EQ(hf::image::compareFiles(a, b, options).status, CompareStatus::Equal);
  options.hardWarn = 0.4f;
  EXPECT_EQ(hf::image::compareFiles(a, b, options).status, CompareStatus::Warning);
  options.hardFail = 0.4f;
  EXPECT_EQ(hf::image::compareFiles(a, b, options).status, CompareStatus::Failure);
}

TEST_F(CompareTest, RelativeThresholdsMustAlsoBeExceeded) {
  auto depth = [](float offset) {
    return makeFrame(4, 4, {"Z"}, [=](int x, int, std::size_t) { return 1000.0f + (x == 2 ? offset : 0.0f); });
  };
  writeExr(depth(0.0f), dir_ / "a.exr");
  writeExr(depth(0.5f), dir_ / "b.exr");  // 0.05 % of the value
  CompareOptions options;
  EXPECT_EQ(hf::image::compareFiles(dir_ / "a.exr", dir_ / "b.exr", options).status, CompareStatus::Failure);
  options.failRelative = options.warnRelative = 0.001f;
  const CompareResult result = hf::image::compareFiles(dir_ / "a.exr", dir_ / "b.exr", options);
  EXPECT_EQ(result.status, CompareStatus::Equal) << result.message;
  EXPECT_DOUBLE_EQ(result.maxError, 0.5) << "statistics are still absolute";
}

TEST_F(CompareTest, DifferentSizesOrChannelsMismatch) {
  const fs::path a = reference();
  writeExr(gradientRgba(8, 7), dir_ / "short.exr");
  writeExr(gradientRgba(7, 8), dir_ / "narrow.exr");
  const Frame rgb = makeFrame(8, 8, {"R", "G", "B"}, [](int, int, std::size_t) { return 0.0f; });
  writeExr(rgb, dir_ / "rgb.exr");
  const Frame rgbz = makeFrame(8, 8, {"R", "G", "B", "Z"}, [](int, int, std::size_t) { return 0.0f; });
  writeExr(rgbz, dir_ / "rgbz.exr");

  const CompareResult size = hf::image::compareFiles(a, dir_ / "short.exr", {});
  EXPECT_EQ(size.status, CompareStatus::Mismatch);
  EXPECT_NE(size.message.find("8x8 vs 8x7"), std::string::npos) << size.message;
  EXPECT_EQ(hf::image::compareFiles(dir_ / "narrow.exr", a, {}).status, CompareStatus::Mismatch);
  EXPECT_EQ(hf::image::compareFiles(a, dir_ / "rgb.exr", {}).status, CompareStatus::Mismatch);
  const CompareResult names = hf::image::compareFiles(a, dir_ / "rgbz.exr", {});
  EXPECT_EQ(names.status, CompareStatus::Mismatch) << "same count, A vs Z";
  EXPECT_NE(names.message.find("R,G,B,A"), std::string::npos) << names.message;
  EXPECT_EQ(static_cast<int>(names.status), 3);
}

TEST_F(CompareTest, UnreadableFilesAreFileErrors) {
  const fs::path a = reference();
  std::ofstream(dir_ / "garbage.exr") << "not an image at all";
  const CompareResult missing = hf::image::compareFiles(a, dir_ / "missing.exr", {});
  EXPECT_EQ(missing.status, CompareStatus::FileError);
  EXPECT_NE(missing.message.find("missing.exr"), std::string::npos) << missing.message;
  EXPECT_EQ(hf::image::compareFiles(dir_ / "missing.exr", a, {}).status, CompareStatus::FileError);
  EXPECT_EQ(hf::image::compareFiles(a, dir_ / "garbage.exr", {}).status, CompareStatus::FileError);
  EXPECT_EQ(hf::image::compareFiles(dir_ / "garbage.exr", a, {}).status, CompareStatus::FileError);
  EXPECT_EQ(static_cast<int>(missing.status), 4);
}

TEST_F(CompareTest, DiffImageShowsTheAmplifiedDifferenceWithOpaqueAlpha) {
  const fs::path a = reference();
  const fs::path b = writeVariant("off.exr", 6, 1, 2, -0.125f);
  const fs::path diffPath = dir_ / "diffs" / "off.diff.exr";
  CompareOptions options;
  options.diffScale = 8.0f;
  const CompareResult result = hf::image::compareFiles(a, b, options, &diffPath);
  ASSERT_EQ(result.status, CompareStatus::Failure);
  ASSERT_TRUE(result.diffWritten) << result.message;

  const Frame diff = hf::image::readFrame(diffPath);
  ASSERT_EQ(diff.width, 8);
  ASSERT_EQ(diff.height, 8);
  ASSERT_EQ(diff.channelNames, (std::vector<std::string>{"R", "G", "B", "A"}));
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      for (std::size_t c = 0; c < 3; ++c) {
        const float expected = (x == 6 && y == 1 && c == 2) ? 1.0f : 0.0f;  // |-0.125| * 8
        EXPECT_EQ(diff.at(x, y, c), expected) << x << "," << y << "," << c;
      }
      EXPECT_EQ(diff.at(x, y, 3), 1.0f);
    }
  EXPECT_EQ(namesIn(diffPath.parent_path()), std::set<std::string>{"off.diff.exr"});
}

TEST_F(CompareTest, SignedDiffAndPngDiff) {
  const fs::path a = reference();
  const fs::path b = writeVariant("off.exr", 2, 3, 0, 0.0625f);
  CompareOptions options;
  options.diffAbs = false;
  options.diffScale = 4.0f;
  const fs::path exrDiff = dir_ / "signed.exr";
  ASSERT_TRUE(hf::image::compareFiles(a, b, options, &exrDiff).diffWritten);
  EXPECT_EQ(hf::image::readFrame(exrDiff).at(2, 3, 0), -0.25f) << "A - B, not B - A";

  options.diffAbs = true;
  const fs::path pngDiff = dir_ / "diff.png";
  const CompareResult result = hf::image::compareFiles(a, b, options, &pngDiff);
  ASSERT_TRUE(result.diffWritten) << result.message;
  int channels = 0;
  const std::vector<std::uint8_t> bytes = readBytes(pngDiff, channels);
  ASSERT_EQ(channels, 4);
  const std::size_t at = (3 * 8 + 2) * 4;
  EXPECT_NEAR(bytes[at], 137, 1);  // sRGB(0.25)
  EXPECT_EQ(bytes[at + 1], 0);
  EXPECT_EQ(bytes[at + 3], 255);
}

TEST_F(CompareTest, NoDiffImageUnlessTheImagesDiffer) {
  const fs::path a = reference();
  const fs::path same = writeVariant("same.exr", 0, 0, 0, 0.0f);
  const fs::path small = writeVariant("small.exr", 0, 0, 0, 0.0625f);
  const fs::path diffPath = dir_ / "diff.exr";

  EXPECT_FALSE(hf::image::compareFiles(a, same, {}, &diffPath).diffWritten);
  CompareOptions tolerant;
  tolerant.failThreshold = tolerant.warnThreshold = 0.1f;
  const CompareResult withinTolerance = hf::image::compareFiles(a, small, tolerant, &diffPath);
  EXPECT_EQ(withinTolerance.status, CompareStatus::Equal);
  EXPECT_FALSE(withinTolerance.diffWritten);
  writeExr(gradientRgba(4, 4), dir_ / "tiny.exr");
  EXPECT_FALSE(hf::image::compareFiles(a, dir_ / "tiny.exr", {}, &diffPath).diffWritten);
  EXPECT_FALSE(fs::exists(diffPath));

  const fs::path badExtension = dir_ / "diff.tif";
  const CompareResult unknown = hf::image::compareFiles(a, small, {}, &badExtension);
  EXPECT_EQ(unknown.status, CompareStatus::Failure) << "a diff problem does not change the verdict";
  EXPECT_FALSE(unknown.diffWritten);
  EXPECT_FALSE(fs::exists(badExtension));
}

TEST_F(CompareTest, MatchingInfinityIsEqualAndMismatchingInfinityFails) {
  auto depth = [](float special) {
    return makeFrame(4, 4, {"R", "G", "B", "A", "Z"}, [=](int x, int y, std::size_t c) {
      if (c < 4) return 0.5f;
      if (x == 1 && y == 2) return special;
      return y == 0 ? kInf : 3.0f;  // background row at infinity in both images
    });
  };
  writeExr(depth(5.0f), dir_ / "finite.exr");
  writeExr(depth(5.0f), dir_ / "finite2.exr");
  writeExr(depth(kInf), dir_ / "inf.exr");
  writeExr(depth(-kInf), dir_ / "minus_inf.exr");

  const CompareResult same = hf::image::compareFiles(dir_ / "finite.exr", dir_ / "finite2.exr", {});
  EXPECT_EQ(same.status, CompareStatus::Equal) << same.message;
  EXPECT_EQ(same.meanError, 0.0);

  const fs::path diffPath = dir_ / "inf_diff.exr";
  const CompareResult result = hf::image::compareFiles(dir_ / "finite.exr", dir_ / "inf.exr", {}, &diffPath);
  EXPECT_EQ(result.status, CompareStatus::Failure) << result.message;
  EXPECT_EQ(result.nonFiniteCount, 1u);
  EXPECT_EQ(result.failCount, 1u);
  EXPECT_EQ(result.warnCount, 1u);
  EXPECT_TRUE(std::isinf(result.maxError));
  EXPECT_EQ(result.maxX, 1);
  EXPECT_EQ(result.maxY, 2);
  EXPECT_EQ(result.maxChannel, 4);
  EXPECT_EQ(result.meanError, 0.0) << "the mean leaves out the non-finite mismatch";
  ASSERT_TRUE(result.diffWritten);
  const Frame diff = hf::image::readFrame(diffPath);
  EXPECT_TRUE(std::isinf(diff.at(1, 2, 4)));
  EXPECT_EQ(diff.at(0, 0, 4), 0.0f) << "inf vs inf is no difference";

  EXPECT_EQ(hf::image::compareFiles(dir_ / "inf.exr", dir_ / "minus_inf.exr", {}).status, CompareStatus::Failure);
}

TEST_F(CompareTest, PixelWithFiniteAndNonFiniteErrorsCountsOnce) {
  auto frame = [](float red, float z) {
    return makeFrame(2, 2, {"R", "G", "B", "Z"}, [=](int x, int y, std::size_t c) {
      const bool special = x == 1 && y == 1;
      if (c == 0) return special ? red : 0.0f;
      if (c == 3) return special ? z : 1.0f;
      return 0.0f;
    });
  };
  writeExr(frame(0.0f, 1.0f), dir_ / "a.exr");
  writeExr(frame(0.5f, std::numeric_limits<float>::quiet_NaN()), dir_ / "b.exr");
  CompareOptions options;
  options.failPercent = 30.0f;  // 1 of 4 pixels may fail, 2 may not
  options.warnPercent = 30.0f;
  const CompareResult result = hf::image::compareFiles(dir_ / "a.exr", dir_ / "b.exr", options);
  EXPECT_EQ(result.failCount, 1u);
  EXPECT_EQ(result.warnCount, 1u);
  EXPECT_EQ(result.nonFiniteCount, 1u);
  EXPECT_EQ(result.status, CompareStatus::Equal) << result.message;
  EXPECT_DOUBLE_EQ(result.meanError, 0.5 / 16);
}

TEST_F(CompareTest, PngFilesCompareInStoredValues) {
  const Frame grey = makeFrame(4, 4, {"R", "G", "B"}, [](int, int, std::size_t) { return 0.5f; });
  Frame brighter = grey;
  brighter.at(3, 0, 1) = 0.52f;
  hf::image::writeFrame(grey, dir_ / "a.png", Format::Png, {});
  hf::image::writeFrame(brighter, dir_ / "b.png", Format::Png, {});
  int channels = 0;
  const int before = readBytes(dir_ / "a.png", channels)[3 * 3 + 1];
  const int after = readBytes(dir_ / "b.png", channels)[3 * 3 + 1];
  ASSERT_GT(after, before);

  const CompareResult result = hf::image::compareFiles(dir_ / "a.png", dir_ / "b.png", {});
  EXPECT_EQ(result.status, CompareStatus::Failure);
  EXPECT_EQ(result.failCount, 1u);
  EXPECT_EQ(result.maxX, 3);
  EXPECT_EQ(result.maxY, 0);
  EXPECT_EQ(result.maxChannel, 1);
  EXPECT_NEAR(result.maxError, (after - before) / 255.0, 1e-6) << "compared in stored 8-bit steps";
}

// Our verdict against the real idiff's exit code, for finite images (where we follow it exactly).
TEST_F(CompareTest, AgreesWithIdiffExitCodes) {
  if (std::system("idiff --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "idiff is not installed";
  const fs::path a = reference();
  Frame noisy = gradientRgba(8, 8);
  for (int i = 0; i < 6; ++i) noisy.at(i, 7 - i, i % 3) += 0.03125f * static_cast<float>(i + 1);
  const fs::path b = dir_ / "noisy.exr";
  writeExr(noisy, b);

  struct Case {
    CompareOptions options;
    std::string flags;
  };
  auto make = [](float fail, float warn, float failPercent, float warnPercent, float hardFail, float hardWarn) {
    CompareOptions options;
    options.failThreshold = fail;
    options.warnThreshold = warn;
    options.failPercent = failPercent;
    options.warnPercent = warnPercent;
    options.hardFail = hardFail;
    options.hardWarn = hardWarn;
    auto text = [](float value) { return std::isinf(value) ? std::string("1e30") : std::to_string(value); };
    std::string flags = " -fail " + text(fail) + " -warn " + text(warn) + " -failpercent " + text(failPercent) +
                        " -warnpercent " + text(warnPercent) + " -hardfail " + text(hardFail) + " -hardwarn " +
                        text(hardWarn);
    return Case{options, flags};
  };
  const std::vector<Case> cases = {
      make(1e-6f, 1e-6f, 0, 0, kInf, kInf),      make(0.1f, 0.01f, 0, 0, kInf, kInf),
      make(0.1f, 0.1f, 0, 0, kInf, kInf),        make(0.05f, 0.01f, 5, 5, kInf, kInf),
      make(0.05f, 0.01f, 8, 5, kInf, kInf),      make(0.05f, 0.01f, 10, 10, kInf, kInf),
      make(0.05f, 0.01f, 10, 10, 0.15f, kInf),   make(0.05f, 0.01f, 10, 10, kInf, 0.15f),
      make(1.0f, 1.0f, 0, 0, kInf, kInf),
  };
  for (const Case& c : cases) {
    const std::string command = "idiff -q" + c.flags + " '" + a.string() + "' '" + b.string() + "' > /dev/null 2>&1";
    const int raw = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(raw)) << command;
    const CompareResult ours = hf::image::compareFiles(a, b, c.options);
    EXPECT_EQ(static_cast<int>(ours.status), WEXITSTATUS(raw)) << command << "\n" << ours.message;
  }
}

}  // namespace
