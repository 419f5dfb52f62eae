// Tests of the image stage's files beyond what an EXR holds: format names, PNG encoding (sRGB,
// alpha), atomic writing and its failures, writing several files at a thread count, and reading
// files that are missing or not images.
#include "image/image_io.h"
#include "image/srgb.h"
#include "image_test_support.h"

#include <OpenEXR/ImfThreading.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::image::testing;
using hf::image::Format;
using hf::image::FrameInfo;
using hf::image::ImageError;
using hf::render::Frame;

namespace {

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

}  // namespace
