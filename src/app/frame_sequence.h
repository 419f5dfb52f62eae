// A rendered frame sequence on disk, for `movie` and `contact-sheet`: which frames a pattern names,
// each frame as the 8-bit sRGB picture its review PNG shows, its frame rate, and its number drawn
// on it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hf::app {

// A bad sequence: no frame matches, a frame is missing, unreadable or of another size. The
// message says which and names the file.
class SequenceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SequenceFrame {
  int frame = 0;
  std::filesystem::path path;
};

// The frames of `pattern` (its last run of '#' in the file name is the frame number, as render's
// -o: "frames/demo.####.png"), ascending. `frames` is a --frames list (frame_list.h); empty: every
// frame from the first to the last on disk. Only files named exactly as the pattern names a frame
// count ("demo.0012.png", not "demo.012.png"). Throws SequenceError when the pattern has no '#',
// its folder cannot be read, no file matches, or a frame of the range (or of the list) is missing:
// the first missing one is named with its file. A malformed `frames` list throws std::invalid_argument.
std::vector<SequenceFrame> findSequence(const std::string& pattern, const std::string& frames);

// A path in double quotes, for messages.
std::string quotedPath(const std::filesystem::path& path);

// One frame as 8-bit sRGB, interleaved R, G, B, rows from the top.
struct ReviewImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3
};

// Reads a frame. An EXR (by its extension) is linear and premultiplied: converted as render's
// review PNG is (image::reviewRgb8), over black (the EXR does not record BACKGROUND; its A = 0
// background shows black). Any other file (PNG, JPEG, TIFF, ...) is taken as display-referred: its
// values as they are, straight alpha over black; a one- or two-channel file as grey. Throws
// SequenceError naming the file when it cannot be read.
ReviewImage readReviewImage(const std::filesystem::path& path);

// The frame rate the sequence records: an EXR's framesPerSecond attribute (the script's FPS, as
// render writes it), read from `first`, or for a PNG (which has no such attribute) from the EXR
// of the same name beside it when there is one. nullopt when neither says.
std::optional<double> sequenceFramesPerSecond(const std::filesystem::path& first);

// The font labels are drawn with (fonts-dejavu-core's DejaVu Sans Mono Bold). Throws
// SequenceError saying which package to install when it is missing.
std::string labelFont();

// Draws `text` in white on a black box on `image`, `size` pixels high; the box's top-left corner at
// (x, y) (clipped to the image). Returns the box's width.
int drawLabel(ReviewImage& image, int x, int y, const std::string& text, int size);
// The width and height of the box drawLabel draws for `text` at `size`.
std::pair<int, int> labelBox(const std::string& text, int size);

// OpenImageIO's name of the format `path`'s extension names ("png" for .png). Throws SequenceError
// when there is none.
std::string imageFormatFor(const std::filesystem::path& path);

// Writes `image` to `path` through OpenImageIO, atomically: to a hidden temporary beside it
// (listed for removal on a signal, image/temporary_files.h), synced, then renamed over `path`.
// The format is the one `path`'s extension names. Missing parent folders are created. Throws
// SequenceError naming `path` (the temporary removed) on any failure.
void writeReviewImage(const ReviewImage& image, const std::filesystem::path& path);

// The hidden temporary a file is written to before it is renamed to `path`: ".NAME.tmp-PID" in
// the same folder.
std::filesystem::path temporaryBeside(const std::filesystem::path& path);

// Creates `path`'s missing parent folders and checks that `path` is not a folder. Throws
// SequenceError naming it otherwise.
void prepareOutput(const std::filesystem::path& path);

// fsync(2)s `temporary` and renames it over `path`; on failure removes it and throws SequenceError.
void commitTemporary(const std::filesystem::path& temporary, const std::filesystem::path& path);

}  // namespace hf::app
