#include "app/frame_sequence.h"

#include "app/frame_list.h"
#include "app/output_pattern.h"
#include "image/image_io.h"
#include "image/temporary_files.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <system_error>

namespace hf::app {

namespace fs = std::filesystem;

namespace {

std::string named(const fs::path& path) { return quotedPath(path); }


std::uint8_t unitByte(float value) {
  if (!(value > 0.0f)) return 0;  // also NaN
  if (value >= 1.0f) return 255;
  return static_cast<std::uint8_t>(std::lround(value * 255.0f));
}

// A display-referred frame (PNG, ...; values as stored, alpha straight) over black.
std::vector<std::uint8_t> displayRgb8(const render::Frame& frame) {
  const int channels = static_cast<int>(frame.channelCount());
  int colour[3] = {frame.channelIndex("R"), frame.channelIndex("G"), frame.channelIndex("B")};
  int alpha = frame.channelIndex("A");
  if (colour[0] < 0 || colour[1] < 0 || colour[2] < 0) {
    colour[0] = colour[1] = colour[2] = 0;  // grey (Y, or Y and A)
    alpha = channels == 2 ? 1 : -1;
  }
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(frame.width) * frame.height * 3);
  std::uint8_t* out = bytes.data();
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      const float a = alpha >= 0 ? std::clamp(frame.at(x, y, alpha), 0.0f, 1.0f) : 1.0f;
      for (int k = 0; k < 3; ++k) *out++ = unitByte(frame.at(x, y, colour[k]) * a);
    }
  return bytes;
}

std::optional<double> exrFramesPerSecond(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) {
    (void)OIIO::geterror();  // leave no stale error behind
    return std::nullopt;
  }
  const OIIO::ParamValue* rate = input->spec().find_attribute("FramesPerSecond", OIIO::TypeRational);
  if (!rate) return std::nullopt;
  const int* value = static_cast<const int*>(rate->data());
  if (value[0] <= 0 || value[1] <= 0) return std::nullopt;
  return static_cast<double>(value[0]) / value[1];
}

OIIO::ImageBuf wrap(ReviewImage& image) {
  return OIIO::ImageBuf(OIIO::ImageSpec(image.width, image.height, 3, OIIO::TypeDesc::UINT8), image.rgb.data());
}

}  // namespace

std::vector<SequenceFrame> findSequence(const std::string& pattern, const std::string& frames) {
  if (!hasFrameNumber(pattern))
    throw SequenceError("the pattern " + named(pattern) + " has no '#' run for the frame number (e.g. frames/demo.####.png)");
  const FramePattern names(pattern);
  const fs::path folder = names.directory().empty() ? fs::path(".") : fs::path(names.directory());
  std::map<int, fs::path> found;
  std::error_code ec;
  fs::directory_iterator it(folder, ec);
  if (ec) throw SequenceError("cannot read the folder " + named(folder) + " of " + named(pattern) + ": " + ec.message());
  for (const fs::directory_entry& entry : it) {
    const std::optional<int> frame = names.frameOf(entry.path().filename().string());
    if (frame) found.emplace(*frame, fs::path(names.directory()) / entry.path().filename());
  }
  if (found.empty()) throw SequenceError("no file matches " + named(pattern));

  std::vector<int> wanted;
  if (frames.empty()) {
    for (int f = found.begin()->first; f <= found.rbegin()->first; ++f) wanted.push_back(f);
  } else {
    std::string error;
    std::optional<std::vector<int>> list = parseFrameList(frames, &error);
    if (!list) throw std::invalid_argument("--frames: " + error);
    wanted = std::move(*list);
  }
  std::vector<SequenceFrame> sequence;
  sequence.reserve(wanted.size());
  std::string name;
  for (int f : wanted) {
    const auto at = found.find(f);
    if (at == found.end()) {
      names.fileName(f, name);
      throw SequenceError("frame " + std::to_string(f) + " is missing: no " + named(fs::path(names.directory()) / name) + " (" +
                          std::to_string(found.size()) + " frames on disk, " + formatFrameList([&] {
                            std::vector<int> onDisk;
                            for (const auto& [frame, path] : found) onDisk.push_back(frame);
                            return onDisk;
                          }()) + "; --frames picks some)");
    }
    sequence.push_back({f, at->second});
  }
  return sequence;
}

ReviewImage readReviewImage(const fs::path& path) {
  render::Frame frame;
  try {
    frame = image::readFrame(path);
    ReviewImage image;
    image.width = frame.width;
    image.height = frame.height;
    if (image::formatFromPath(path) == image::Format::Exr)
      image.rgb = image::reviewRgb8(frame, Color3f(0.0f, 0.0f, 0.0f), path);
    else
      image.rgb = displayRgb8(frame);
    return image;
  } catch (const image::ImageError& e) {
    throw SequenceError(e.what());
  }
}

std::optional<double> sequenceFramesPerSecond(const fs::path& first) {
  if (image::formatFromPath(first) == image::Format::Exr) return exrFramesPerSecond(first);
  fs::path sibling = first;
  sibling.replace_extension(".exr");
  return exrFramesPerSecond(sibling);
}

std::string labelFont() {
  static const char* const kFonts[] = {"/usr/share/fonts/truetype/dejavu/DejaVuSansMono-Bold.ttf",
                                       "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf"};
  std::error_code ec;
  for (const char* font : kFonts)
    if (fs::is_regular_file(font, ec)) return font;
  throw SequenceError(std::string("the label font ") + kFonts[0] + " is missing (Debian package fonts-dejavu-core)");
}

std::pair<int, int> labelBox(const std::string& text, int size) {
  const OIIO::ROI extent = OIIO::ImageBufAlgo::text_size(text, size, labelFont());
  const int pad = std::max(2, size / 4);
  return {(extent.defined() ? extent.width() : size * static_cast<int>(text.size())) + 2 * pad, size + 2 * pad};
}

int drawLabel(ReviewImage& image, int x, int y, const std::string& text, int size) {
  const auto [width, height] = labelBox(text, size);
  const int pad = std::max(2, size / 4);
  OIIO::ImageBuf buffer = wrap(image);
  const OIIO::ROI box(std::max(0, x), std::min(image.width, x + width), std::max(0, y), std::min(image.height, y + height), 0, 1, 0, 3);
  if (box.width() <= 0 || box.height() <= 0) return width;
  const float black[3] = {0.0f, 0.0f, 0.0f}, white[3] = {1.0f, 1.0f, 1.0f};
  OIIO::ImageBufAlgo::fill(buffer, black, box);
  // Digits stand on the baseline and reach about 0.73 of the font size above it (DejaVu).
  const int baseline = y + pad + static_cast<int>(std::lround(size * 0.78));
  if (!OIIO::ImageBufAlgo::render_text(buffer, x + pad, baseline, text, size, labelFont(), white, OIIO::ImageBufAlgo::TextAlignX::Left,
                                       OIIO::ImageBufAlgo::TextAlignY::Baseline, 0, box))
    throw SequenceError("cannot draw the label \"" + text + "\": " + buffer.geterror());
  return width;
}

fs::path temporaryBeside(const fs::path& path) {
  std::string name = ".";
  name += path.filename().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  return path.parent_path() / name;
}

void prepareOutput(const fs::path& path) {
  std::error_code ec;
  if (path.filename().empty() || path.filename() == "." || path.filename() == "..")
    throw SequenceError("not a file name: " + named(path));
  if (fs::is_directory(path, ec)) throw SequenceError("cannot write " + named(path) + ": it is a folder");
  if (const fs::path parent = path.parent_path(); !parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec) throw SequenceError("cannot create the folder " + named(parent) + " for " + named(path) + ": " + ec.message());
  }
}

void commitTemporary(const fs::path& temporary, const fs::path& path) {
  std::error_code ec;
  const int fd = ::open(temporary.c_str(), O_RDONLY | O_CLOEXEC);
  const bool synced = fd >= 0 && ::fsync(fd) == 0;
  const int syncError = errno;
  if (fd >= 0) ::close(fd);
  if (!synced) {
    fs::remove(temporary, ec);
    throw SequenceError("cannot write " + named(path) + ": " + std::error_code(syncError, std::generic_category()).message());
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw SequenceError("cannot write " + named(path) + ": " + ec.message());
  }
}

std::string imageFormatFor(const fs::path& path) {
  std::unique_ptr<OIIO::ImageOutput> probe = OIIO::ImageOutput::create(path.string());
  if (!probe) {
    (void)OIIO::geterror();
    throw SequenceError("cannot write " + named(path) + ": no image format for its extension (e.g. .png, .jpg, .tif)");
  }
  return probe->format_name();
}

void writeReviewImage(const ReviewImage& image, const fs::path& path) {
  prepareOutput(path);
  const std::string format = imageFormatFor(path);
  const fs::path temporary = temporaryBeside(path);
  image::TemporaryFile listed(temporary.c_str());
  OIIO::ImageBuf buffer(OIIO::ImageSpec(image.width, image.height, 3, OIIO::TypeDesc::UINT8),
                        const_cast<std::uint8_t*>(image.rgb.data()));  // only read: write() does not modify it
  if (!buffer.write(temporary.string(), OIIO::TypeUnknown, format)) {
    const std::string reason = buffer.geterror();
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw SequenceError("cannot write " + named(path) + ": " + reason);
  }
  commitTemporary(temporary, path);
}

// Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "\"" + string + "\"".
std::string quotedPath(const fs::path& path) {
  std::string text = "\"";
  text += path.string();
  text += '"';
  return text;
}

}  // namespace hf::app
