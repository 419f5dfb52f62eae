// handfactory contact-sheet: a frame sequence laid out in a grid with each frame's number under it
// (docs/cli.md, "contact-sheet"), with OpenImageIO's resize, paste and text.
#include "app/commands.h"
#include "app/frame_sequence.h"
#include "app/progress.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace hf::app {

namespace {

constexpr int kMaxDefaultColumns = 8;
constexpr std::uint8_t kGround = 40;  // the sheet's dark grey

}  // namespace

ContactSheetLayout contactSheetLayout(int count, int columns, int frameWidth, int frameHeight, int tileWidth) {
  ContactSheetLayout layout;
  layout.columns = columns > 0 ? columns : std::min(count, kMaxDefaultColumns);
  layout.columns = std::max(1, std::min(layout.columns, count));
  layout.rows = (count + layout.columns - 1) / layout.columns;
  layout.tileWidth = tileWidth;
  layout.tileHeight = std::max(1, static_cast<int>(std::lround(static_cast<double>(tileWidth) * frameHeight / frameWidth)));
  layout.labelSize = std::clamp(tileWidth / 10, 10, 32);
  layout.labelHeight = layout.labelSize * 3 / 2 + 4;
  layout.margin = std::max(4, tileWidth / 32);
  layout.width = layout.columns * (layout.tileWidth + layout.margin) + layout.margin;
  layout.height = layout.rows * (layout.tileHeight + layout.labelHeight + layout.margin) + layout.margin;
  return layout;
}

int runContactSheet(const ContactSheetOptions& options) {
  try {
    if (options.columns < 0) throw std::invalid_argument("--columns must be 1 or more");
    if (options.width < 8 || options.width > 8192) throw std::invalid_argument("--width must be 8 to 8192 pixels");
    const std::vector<SequenceFrame> frames = findSequence(options.pattern, options.frames);
    (void)labelFont();  // a missing font, a format-less or unwritable output: said before any work
    (void)imageFormatFor(options.output);
    prepareOutput(options.output);
    ReviewImage first = readReviewImage(frames.front().path);
    const ContactSheetLayout layout = contactSheetLayout(static_cast<int>(frames.size()), options.columns, first.width, first.height, options.width);
    const long long pixels = static_cast<long long>(layout.width) * layout.height;
    if (pixels > 1LL << 28)
      throw SequenceError("the sheet would be " + std::to_string(layout.width) + "x" + std::to_string(layout.height) +
                          " pixels; ask for fewer --frames, more --columns or a smaller --width");

    ReviewImage sheet;
    sheet.width = layout.width;
    sheet.height = layout.height;
    sheet.rgb.assign(static_cast<std::size_t>(pixels) * 3, kGround);
    OIIO::ImageBuf canvas(OIIO::ImageSpec(sheet.width, sheet.height, 3, OIIO::TypeDesc::UINT8), sheet.rgb.data());
    const OIIO::ROI tileRoi(0, layout.tileWidth, 0, layout.tileHeight, 0, 1, 0, 3);
    Progress progress(static_cast<int>(frames.size()), ::isatty(STDERR_FILENO) == 1, options.quiet);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const auto start = std::chrono::steady_clock::now();
      ReviewImage image = i == 0 ? std::move(first) : readReviewImage(frames[i].path);
      OIIO::ImageBuf source(OIIO::ImageSpec(image.width, image.height, 3, OIIO::TypeDesc::UINT8), image.rgb.data());
      // Each frame fills its tile (a frame of another aspect is stretched to it).
      OIIO::ImageBuf tile = OIIO::ImageBufAlgo::resize(source, "", 0.0f, tileRoi);
      const int index = static_cast<int>(i);
      if (tile.has_error() || !OIIO::ImageBufAlgo::paste(canvas, layout.tileX(index), layout.tileY(index), 0, 0, tile))
        throw SequenceError("cannot lay out frame " + std::to_string(frames[i].frame) + ": " + tile.geterror() + canvas.geterror());
      const std::string label = std::to_string(frames[i].frame);
      const auto [boxWidth, boxHeight] = labelBox(label, layout.labelSize);
      drawLabel(sheet, layout.tileX(index) + (layout.tileWidth - boxWidth) / 2,
                layout.tileY(index) + layout.tileHeight + (layout.labelHeight - boxHeight) / 2, label, layout.labelSize);
      progress.rendered(frames[i].frame, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), options.output);
    }
    progress.finish();
    writeReviewImage(sheet, options.output);
    if (!options.quiet)
      std::fprintf(stderr, "contact-sheet: wrote %s (%zu frames, %d columns x %d rows, %dx%d)\n", options.output.c_str(), frames.size(),
                   layout.columns, layout.rows, layout.width, layout.height);
    return kExitOk;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "handfactory: error: %s\n", e.what());
    return kExitUsage;
  } catch (const SequenceError& e) {
    std::fprintf(stderr, "handfactory: error: %s\n", e.what());
    return kExitFailure;
  }
}

}  // namespace hf::app
