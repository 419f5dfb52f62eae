#include "app/commands.h"
#include "image/compare.h"

#include <cstdio>
#include <limits>

namespace hf::app {

int runDiff(const DiffOptions& options) {
  image::CompareOptions compare;
  compare.failThreshold = options.fail;
  compare.failPercent = options.failPercent;
  compare.warnThreshold = options.warn;
  compare.warnPercent = options.warnPercent;
  compare.hardFail = options.hardFail >= 0 ? options.hardFail : std::numeric_limits<float>::infinity();
  compare.diffScale = options.scale;
  std::filesystem::path diffPath = options.diffOut;
  image::CompareResult result = image::compareFiles(options.a, options.b, compare, options.diffOut.empty() ? nullptr : &diffPath);
  if (!options.quiet || result.status != image::CompareStatus::Equal) {
    std::FILE* out = result.status == image::CompareStatus::Equal || result.status == image::CompareStatus::Warning ? stdout : stderr;
    std::fputs(result.message.c_str(), out);
    if (!result.message.empty() && result.message.back() != '\n') std::fputc('\n', out);
  }
  return static_cast<int>(result.status);
}

}  // namespace hf::app
