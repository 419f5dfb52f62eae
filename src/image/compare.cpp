#include "image/compare.h"

#include "image/image_io.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <vector>

namespace hf::image {

namespace fs = std::filesystem;

namespace {

enum class ValueKind { Finite, NaN, PlusInf, MinusInf };

ValueKind kindOf(float value) {
  if (std::isnan(value)) return ValueKind::NaN;
  if (std::isinf(value)) return value > 0 ? ValueKind::PlusInf : ValueKind::MinusInf;
  return ValueKind::Finite;
}

// Prints like idiff: "inf" and "nan" spelled out, otherwise six significant digits.
std::string number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& name : names) out += (out.empty() ? "" : ",") + name;
  return out;
}

std::string pixelValues(const render::Frame& frame, int x, int y) {
  std::string out;
  for (std::size_t c = 0; c < frame.channelCount(); ++c) out += (c ? ", " : "") + number(frame.at(x, y, c));
  return out;
}

std::string percentOf(std::size_t count, std::size_t pixels) {
  std::ostringstream out;
  out << std::setprecision(3) << 100.0 * static_cast<double>(count) / static_cast<double>(pixels);
  return out.str();
}

// ImageBufAlgo::compare's own test for one value, kept identical (float subtraction, the negated
// comparisons) so that the pixels we count ourselves agree with the ones it counted.
bool beyond(float a, float b, float threshold, float relativeThreshold) {
  const double difference = std::abs(a - b);
  const float meanAbs = (std::abs(a) + std::abs(b)) * 0.5f;
  const double relative = meanAbs > 0.0f ? difference / meanAbs : 0.0;
  return !(difference <= threshold) && !(relative <= relativeThreshold);
}

CompareResult finish(CompareResult result, std::ostringstream& report) {
  result.message = report.str();
  return result;
}

// ImageBufAlgo::compare (2.4) treats Inf/NaN inconsistently: the first mismatching one only sets
// maxerror = inf and is not counted, later ones are counted and make the mean inf, and +inf vs
// -inf passes. So it is handed copies with every non-finite value zeroed, and those are judged
// here: the pixels where only one image is non-finite (or they differ in kind), the first such
// value's index, and (with `withDiff`) the difference image of the two.
struct FiniteCopies {
  std::vector<float> a, b;
  render::Frame diff;
  std::vector<std::size_t> nonFinitePixels;
  std::size_t firstNonFiniteValue = 0;
};
FiniteCopies finiteCopies(const render::Frame& imageA, const render::Frame& imageB, const CompareOptions& options, bool withDiff) {
  FiniteCopies out;
  out.a = imageA.pixels;
  out.b = imageB.pixels;
  const std::size_t channels = imageA.channelCount();
  const std::size_t pixelCount = static_cast<std::size_t>(imageA.width) * imageA.height;
  if (withDiff) {
    out.diff.width = imageA.width;
    out.diff.height = imageA.height;
    out.diff.channelNames = imageA.channelNames;
    out.diff.pixels.resize(imageA.pixels.size());
  }
  for (std::size_t pixel = 0; pixel < pixelCount; ++pixel) {
    bool mismatch = false;
    for (std::size_t c = 0; c < channels; ++c) {
      const std::size_t i = pixel * channels + c;
      const float valueA = imageA.pixels[i], valueB = imageB.pixels[i];
      const ValueKind kindA = kindOf(valueA), kindB = kindOf(valueB);
      float difference;
      if (kindA == ValueKind::Finite && kindB == ValueKind::Finite) {
        difference = (options.diffAbs ? std::abs(valueA - valueB) : valueA - valueB) * options.diffScale;
      } else {
        out.a[i] = out.b[i] = 0.0f;
        difference = kindA == kindB ? 0.0f : std::numeric_limits<float>::infinity();
        if (kindA != kindB) {
          if (!mismatch && out.nonFinitePixels.empty()) out.firstNonFiniteValue = i;
          mismatch = true;
        }
      }
      if (withDiff) out.diff.pixels[i] = difference;
    }
    if (mismatch) out.nonFinitePixels.push_back(pixel);
  }
  return out;
}

// The difference image (opaque) to `path`, what happened said in `report`.
void writeDifference(render::Frame& diff, const fs::path& path, const fs::path& a, const fs::path& b, CompareResult& result,
                     std::ostringstream& report) {
  // An opaque alpha keeps the difference visible in viewers that composite.
  if (const int alpha = diff.channelIndex("A"); alpha >= 0)
    for (int y = 0; y < diff.height; ++y)
      for (int x = 0; x < diff.width; ++x) diff.at(x, y, alpha) = 1.0f;
  const std::optional<Format> format = formatFromPath(path);
  if (!format) {
    report << "  not writing the difference image \"" << path.string() << "\": its extension names neither EXR nor PNG\n";
    return;
  }
  FrameInfo info;
  info.software = "handfactory " HF_VERSION;
  info.extra = {{"handfactory:diffOf", a.string() + " vs " + b.string()}};
  try {
    writeFrame(diff, path, *format, info);
    result.diffWritten = true;
    report << "  difference image written to \"" << path.string() << "\"\n";
  } catch (const ImageError& error) {
    report << "  not writing the difference image: " << error.what() << "\n";
  }
}

// idiff's lines for the errors found, the worst pixel and the pixels over each threshold.
void reportStatistics(const CompareResult& result, const render::Frame& imageA, const render::Frame& imageB, const CompareOptions& options,
                      std::ostringstream& report) {
  const std::size_t percentBase = std::max<std::size_t>(result.pixelCount, 1);
  report << "  Mean error = " << number(result.meanError) << "\n"
         << "  RMS error = " << number(result.rmsError) << "\n"
         << "  Peak SNR = " << number(result.psnr) << "\n"
         << "  Max error  = " << number(result.maxError);
  if (result.maxError != 0.0) {
    report << " @ (" << result.maxX << ", " << result.maxY << ", " << imageA.channelNames[result.maxChannel]
           << ")  values are " << pixelValues(imageA, result.maxX, result.maxY) << " vs "
           << pixelValues(imageB, result.maxX, result.maxY);
  }
  report << "\n"
         << "  " << result.warnCount << " pixels (" << percentOf(result.warnCount, percentBase)
         << "%) over warn threshold " << number(options.warnThreshold) << "\n"
         << "  " << result.failCount << " pixels (" << percentOf(result.failCount, percentBase)
         << "%) over fail threshold " << number(options.failThreshold) << "\n";
  if (result.nonFiniteCount > 0)
    report << "  " << result.nonFiniteCount << " pixels (" << percentOf(result.nonFiniteCount, percentBase)
           << "%) with Inf/NaN in one image only\n";
}

}  // namespace

CompareResult compareFiles(const fs::path& a, const fs::path& b, const CompareOptions& options,
                           const fs::path* diffOut) {
  CompareResult result;
  std::ostringstream report;
  report << "Comparing \"" << a.string() << "\" and \"" << b.string() << "\"\n";

  render::Frame imageA, imageB;
  try {
    // Both looked at before either is read: a FIFO or /dev/zero would block or never end.
    requireRegularFile(a);
    requireRegularFile(b);
    imageA = readFrame(a);
    imageB = readFrame(b);
  } catch (const std::exception& error) {  // ImageError, or bad_alloc for an absurd header
    result.status = CompareStatus::FileError;
    report << "  " << error.what() << "\n";
    return finish(result, report);
  }

  if (imageA.width != imageB.width || imageA.height != imageB.height) {
    result.status = CompareStatus::Mismatch;
    report << "  Images do not match in size: " << imageA.width << "x" << imageA.height << " vs " << imageB.width
           << "x" << imageB.height << "\nFAILURE\n";
    return finish(result, report);
  }
  if (imageA.channelNames != imageB.channelNames) {
    result.status = CompareStatus::Mismatch;
    report << "  Images do not match in channels: " << imageA.channelCount() << " (" << joined(imageA.channelNames)
           << ") vs " << imageB.channelCount() << " (" << joined(imageB.channelNames) << ")\nFAILURE\n";
    return finish(result, report);
  }

  const int width = imageA.width, height = imageA.height;
  const std::size_t channels = imageA.channelCount();
  result.pixelCount = static_cast<std::size_t>(width) * height;

  // ImageBufAlgo::compare (2.4) treats Inf/NaN inconsistently: see FiniteCopies.
  FiniteCopies finite = finiteCopies(imageA, imageB, options, diffOut != nullptr);
  std::vector<float>& finiteA = finite.a;
  std::vector<float>& finiteB = finite.b;
  render::Frame& diff = finite.diff;
  const std::vector<std::size_t>& nonFinitePixels = finite.nonFinitePixels;
  const std::size_t firstNonFiniteValue = finite.firstNonFiniteValue;

  // Wrapping, not copying: compare() only reads.
  const OIIO::ImageSpec spec(width, height, static_cast<int>(channels), OIIO::TypeDesc::FLOAT);
  const OIIO::ImageBuf bufferA(spec, finiteA.data());
  const OIIO::ImageBuf bufferB(spec, finiteB.data());
  // N.B. compare()'s `error` flag is set whenever any pixel fails, not only on real errors (which
  // cannot happen here: same size, float, not deep), so it is not consulted.
  const OIIO::ImageBufAlgo::CompareResults stats = OIIO::ImageBufAlgo::compare(
      bufferA, bufferB, options.failThreshold, options.warnThreshold, options.failRelative, options.warnRelative);

  result.meanError = stats.meanerror;
  result.rmsError = stats.rms_error;
  result.psnr = stats.PSNR;
  result.maxError = stats.maxerror;
  result.maxX = stats.maxx;
  result.maxY = stats.maxy;
  result.maxChannel = stats.maxc;
  result.failCount = stats.nfail;
  result.warnCount = stats.nwarn;
  result.nonFiniteCount = nonFinitePixels.size();
  if (!nonFinitePixels.empty()) {
    // As OIIO intends: a non-finite error outweighs any finite one.
    result.maxError = std::numeric_limits<double>::infinity();
    result.maxX = static_cast<int>(firstNonFiniteValue / channels % width);
    result.maxY = static_cast<int>(firstNonFiniteValue / channels / width);
    result.maxChannel = static_cast<int>(firstNonFiniteValue % channels);
    // Count each such pixel once: only if compare() did not already count it for a finite channel.
    for (const std::size_t pixel : nonFinitePixels) {
      bool failed = false, warned = false;
      for (std::size_t c = 0; c < channels; ++c) {
        const float valueA = finiteA[pixel * channels + c], valueB = finiteB[pixel * channels + c];
        failed = failed || beyond(valueA, valueB, options.failThreshold, options.failRelative);
        warned = warned || beyond(valueA, valueB, options.warnThreshold, options.warnRelative);
      }
      if (!failed) ++result.failCount;
      if (!warned) ++result.warnCount;
    }
  }

  // idiff's verdict, including its guard against 0x0 images.
  const double pixels = static_cast<double>(std::max<std::size_t>(result.pixelCount, 1));
  if (static_cast<double>(result.failCount) > options.failPercent / 100.0 * pixels ||
      result.maxError > options.hardFail)
    result.status = CompareStatus::Failure;
  else if (static_cast<double>(result.warnCount) > options.warnPercent / 100.0 * pixels ||
           result.maxError > options.hardWarn)
    result.status = CompareStatus::Warning;
  else
    result.status = CompareStatus::Equal;

  reportStatistics(result, imageA, imageB, options, report);

  const bool differs = result.status == CompareStatus::Warning || result.status == CompareStatus::Failure;
  if (diffOut && differs) writeDifference(diff, *diffOut, a, b, result, report);

  report << (result.status == CompareStatus::Equal     ? "PASS"
             : result.status == CompareStatus::Warning ? "WARNING"
                                                       : "FAILURE")
         << "\n";
  return finish(result, report);
}

}  // namespace hf::image
