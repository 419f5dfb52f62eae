// Image comparison with the semantics of OpenImageIO's `idiff`, for golden tests and regression
// checks. Built on OIIO::ImageBufAlgo::compare; the options mirror idiff's flags.
#pragma once

#include <cstddef>
#include <filesystem>
#include <limits>
#include <string>

namespace hf::image {

// All differences are absolute, per channel value, in the units stored in the files (linear for
// EXR, sRGB-encoded [0, 1] for PNG).
struct CompareOptions {
  // A pixel "fails" if any of its channels differs by more than this (idiff -fail)...
  float failThreshold = 1e-6f;
  // ...and, when nonzero, also by more than this fraction of the mean of the two absolute values
  // (idiff -failrelative). Both criteria must hold.
  float failRelative = 0.0f;
  // The comparison FAILS if more than this percentage of all pixels fail (idiff -failpercent).
  float failPercent = 0.0f;
  // The comparison also FAILS if any single difference exceeds this (idiff -hardfail), even when
  // the failing pixels are within failPercent.
  float hardFail = std::numeric_limits<float>::infinity();

  // The same for warnings (idiff -warn, -warnrelative, -warnpercent, -hardwarn). Warnings are only
  // reported when the comparison does not fail. A failing pixel also warns when
  // warnThreshold <= failThreshold.
  float warnThreshold = 1e-6f;
  float warnRelative = 0.0f;
  float warnPercent = 0.0f;
  float hardWarn = std::numeric_limits<float>::infinity();

  // Difference image: (A - B) * diffScale, or |A - B| * diffScale when diffAbs (idiff -scale,
  // -abs). Unlike idiff (scale 1, signed) the defaults make small errors visible, and a PNG
  // difference image would clip negative values to black anyway.
  float diffScale = 20.0f;
  bool diffAbs = true;
};

// Numerically equal to idiff's exit codes.
enum class CompareStatus {
  Equal = 0,     // within all thresholds (not necessarily bit-identical)
  Warning = 1,   // within the fail limits but beyond the warn limits
  Failure = 2,   // beyond the fail limits
  Mismatch = 3,  // different sizes, channel counts or channel names: not comparable
  FileError = 4, // a file is missing or unreadable
};

struct CompareResult {
  CompareStatus status = CompareStatus::FileError;
  // Statistics over all channel values; only meaningful for Equal, Warning and Failure.
  // Mean, RMS and PSNR leave out non-finite mismatches (see nonFiniteCount).
  double meanError = 0.0;
  double rmsError = 0.0;
  // 20 log10(peak / RMS) with peak = max(1, largest absolute value); +inf when identical.
  double psnr = 0.0;
  // Largest single difference, and where: pixel (maxX, maxY), channel index maxChannel (in the
  // channel order of the files). +inf when some value is Inf or NaN in one image but not the other.
  double maxError = 0.0;
  int maxX = 0;
  int maxY = 0;
  int maxChannel = 0;
  std::size_t failCount = 0;   // pixels with a channel beyond failThreshold (and failRelative)
  std::size_t warnCount = 0;   // pixels with a channel beyond warnThreshold (and warnRelative)
  std::size_t pixelCount = 0;  // width * height
  // Pixels where a channel is Inf/NaN in one image and finite, or a different Inf/NaN, in the other.
  // Such a pixel counts as failing and warning whatever the thresholds (matching Inf or NaN are
  // equal, e.g. Z = +inf for background in both). idiff 2.4 would let these pass.
  std::size_t nonFiniteCount = 0;
  bool diffWritten = false;  // the difference image was requested, needed and written
  // Human-readable report in idiff's style, ending with PASS, WARNING or FAILURE; for Mismatch and
  // FileError it says what went wrong.
  std::string message;
};

// Compares two images the way `idiff [options] a b` does and returns its verdict.
//
// Both files are read with their values as stored (see readFrame). Never throws for bad input:
// a missing or unreadable file, or one that is not a regular file (a directory, device or FIFO,
// refused before either file is opened), gives FileError, differing sizes, channel counts or channel names
// give Mismatch (idiff 2.4 would compare such images over the union of their windows instead).
//
// When `diffOut` is given and the status is Warning or Failure, a difference image (see
// CompareOptions) is written atomically to *diffOut, with alpha set to 1 so that it stays visible;
// its format follows the extension of *diffOut (.exr or .png). Matching Inf/NaN values give 0,
// mismatching ones +inf. Nothing is written, nor any old file removed, for other statuses. A
// failure to write it is reported through diffWritten = false and the message; the status is
// still the comparison's.
CompareResult compareFiles(const std::filesystem::path& a, const std::filesystem::path& b,
                           const CompareOptions& options, const std::filesystem::path* diffOut = nullptr);

}  // namespace hf::image
