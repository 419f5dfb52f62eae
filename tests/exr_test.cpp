// Tests of the image stage's EXR files: channels and their precision, compression and metadata,
// the AOV channels and camera matrices a compositor reads (and OpenImageIO's own tool sees), and the
// bits stored as OpenEXR itself decodes them, whatever the thread count or a write cut short.
#include "image/image_io.h"
#include "image_test_support.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfIntAttribute.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::image::testing;
using hf::image::Format;
using hf::image::FrameHeader;
using hf::image::FrameInfo;
using hf::image::ImageError;
using hf::render::Frame;

namespace {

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

// Colour, normals and albedo as half (film's convention); depth, position and ids as float.
bool isHalfChannel(const std::string& name) {
  return name == "R" || name == "G" || name == "B" || name == "A" || name.rfind("N.", 0) == 0 || name.rfind("albedo.", 0) == 0;
}

// What the writer stores for a half channel: never inf or NaN (clamped to half's largest, NaN as 0).
Imath::half storedHalf(float value) {
  if (std::isnan(value)) return Imath::half(0.0f);
  return Imath::half(std::clamp(value, -65504.0f, 65504.0f));
}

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
  // infinities, denormals, -0), the half channels (R G B A, N.*, albedo.*) as Imath's half of the
  // value with inf clamped to half's largest and NaN stored as 0, each under its own name.
  const Frame frame = mixedScanlinesFrame(131, 37);
  const fs::path path = dir_ / "frame.exr";
  for (int threads : {1, 2}) {
    hf::image::setWriterThreads(threads);
    hf::image::writeFrame(frame, path, Format::Exr, {});
    const StoredChannels got = readStoredBits(path);
    ASSERT_EQ(got.names, (std::vector<std::string>{"A", "B", "G", "N.x", "P.z", "R", "Z", "albedo.R", "id"}));
    for (std::size_t c = 0; c < got.names.size(); ++c) {
      const int source = frame.channelIndex(got.names[c]);
      const bool half = isHalfChannel(got.names[c]);
      EXPECT_EQ(got.types[c], half ? "half" : "float") << got.names[c];
      std::vector<std::uint32_t> want;
      for (int y = 0; y < frame.height; ++y)
        for (int x = 0; x < frame.width; ++x) {
          const float value = frame.at(x, y, static_cast<std::size_t>(source));
          want.push_back(half ? storedHalf(value).bits() : std::bit_cast<std::uint32_t>(value));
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

}  // namespace
