// Tests of the image stage's comparison (handfactory diff): thresholds and percentages as
// OpenImageIO's idiff has them, non-finite values, difference images, and the real idiff's exit
// codes for the same images.
#include "image/compare.h"
#include "image/image_io.h"
#include "image_test_support.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace hf::image::testing;
using hf::image::CompareOptions;
using hf::image::CompareResult;
using hf::image::CompareStatus;
using hf::image::Format;
using hf::render::Frame;

namespace {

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
