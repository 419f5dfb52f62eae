// The image stage: writes rendered frames to disk (OpenEXR for the linear master, PNG for a quick
// look) and reads images back for tests and golden comparisons. Built on OpenImageIO.
#pragma once

#include "core/math.h"
#include "render/frame.h"

#include <filesystem>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hf::image {

// Any failure to read or write an image. The message names the file and carries OpenImageIO's own
// explanation when there is one.
class ImageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Format {
  Exr,  // OpenEXR: linear; R G B A, N.* and albedo.* as half, every other channel as float; ZIP
        // compressed per scanline ("zips")
  Png,  // PNG: 8-bit sRGB, RGB or RGBA; only for looking at, not for further processing
};

// "exr" or "png", case-insensitive, with or without a leading dot (so `path.extension()` works);
// nullopt for anything else.
std::optional<Format> formatFromName(std::string_view name);

// The format a file name asks for through its extension ("shot.0001.EXR" -> Exr), or nullopt.
std::optional<Format> formatFromPath(const std::filesystem::path& path);

// Provenance stored with each frame as image metadata.
struct FrameInfo {
  int frame = 0;         // frame number, stored as the int attribute "handfactory:frame"
  std::string script;    // the scene script that produced the frame: "handfactory:script"
  std::string software;  // program name and version: the standard "Software" attribute
  // Further (name, value) pairs stored verbatim as string attributes. Names that OpenImageIO
  // interprets ("compression", "oiio:*", "openexr:*", ...) are passed through too, but the three
  // fields above and the stage's own settings (compression, colour space) always win.
  std::vector<std::pair<std::string, std::string>> extra;
  // PNG only: write an opaque RGB picture of what the camera saw, the frame's premultiplied
  // colour composited over `background` (rgb + (1 - A) background; a frame without A is taken as
  // A = 1), and no alpha. The review PNG of a transparent-film frame so shows BACKGROUND as before.
  bool opaquePng = false;
  Color3f background{0.0f, 0.0f, 0.0f};

  // EXR only, OpenEXR's standard attributes (docs/rendering.md, "The compositing contract"):
  //   framesPerSecond > 0: the Rational "framesPerSecond": n/1 for whole rates, NTSC's n*1000/1001
  //     for 23.976, 29.97, 47.952, 59.94 (within 0.0005), else OpenEXR's nearest fraction.
  //   owner non-empty: the string "owner".
  //   captureTime (seconds since the Unix epoch): "capDate" as "YYYY:MM:DD hh:mm:ss" in UTC, with
  //     "utcOffset" 0, so that the bytes do not depend on the machine's time zone. The caller
  //     chooses a reproducible time (the shot: SOURCE_DATE_EPOCH or the script's modification time).
  // Always written: "chromaticities" Rec. 709 / sRGB primaries with a D65 white (the renderer's
  // scene-linear space), and the screen window of the worldToScreen convention below (centre
  // (0, 0), width 2).
  double framesPerSecond = 0;
  std::string owner;
  std::optional<long long> captureTime;

  // The camera that rendered the frame, for compositors. EXR only (PNG ignores them): written as
  // the OpenImageIO attributes "worldtocamera" and "worldtoscreen" of type matrix44, which its
  // OpenEXR writer stores as the M44f header attributes "worldToCamera" and "worldToScreen".
  //
  // Convention, as the renderer fills them in (render::worldToCamera / worldToScreen), following
  // OpenEXR's standard attributes:
  //   - Camera space is RenderMan's, as OpenEXR documents worldToCamera: the camera at the origin,
  //     +Z forward (into the picture), +Y up, +X to the right of the image (left-handed). Our world
  //     is right-handed (glTF), so this matrix has a negative determinant.
  //   - Matrices are Imath's: they multiply row vectors (p * M), the translation is in the last
  //     row (m[3][0..2]), and the 16 floats are stored in Imath's memory order, which is the
  //     layout of OpenEXR's M44f attributes. Nothing is transposed or converted on the way to the
  //     file or back, so what is written reads back bit for bit (readFrameHeader).
  //   - worldToScreen takes a world point p to (x, y, z, w) = (p, 1) * M with w the depth in front
  //     of the camera; after the divide by w, x runs over [-1, 1] across the image width (left to
  //     right) and y over [-H/W, H/W] for a W x H pixel image, +y up (the normalisation of an
  //     OpenEXR screen window of centre (0, 0) and width 2), and z is 1 / depth. The file's
  //     screenWindowCenter and screenWindowWidth say so: (0, 0) and 2, so that a reader mapping
  //     the screen window onto the display window puts every point on its own pixel.
  //
  // Non-finite entries (NaN, +-inf) are refused: writeFrame throws ImageError, whatever the
  // format, so that one FrameInfo is valid or invalid for EXR and PNG alike.
  std::optional<Mat44f> worldToCamera;
  std::optional<Mat44f> worldToScreen;
  // OpenEXR's "worldToNDC" (M44f): a world point p to (x, y, z, w) = (p, 1) * M; after the divide by
  // w, (x, y) runs from (0, 0) at the top-left corner of the image to (1, 1) at its bottom-right
  // corner, +y down (RenderMan's NDC, as OpenEXR documents it), so pixel (i, j) covers
  // [i / W, (i + 1) / W) x [j / H, (j + 1) / H). worldToScreen * screenToNdc(W, H) gives it.
  std::optional<Mat44f> worldToNDC;
};

// The matrix from the screen space of FrameInfo::worldToScreen (x in [-1, 1], y in [-H/W, H/W] up,
// homogeneous, before the divide) to OpenEXR's NDC (0 to 1 across the image, y down); z and w are
// kept. Throws std::invalid_argument when a size is below 1.
Mat44f screenToNdc(int width, int height);

// Writes `frame` to `path` in `format`, whatever the extension of `path` says.
//
// EXR: every channel keeps its name ("N.x", "albedo.R", "id", ...); "R", "G", "B", "A" and the
// layers "N." and "albedo." are stored as half (values beyond +-65504 are clamped to +-65504 and
// NaN is stored as 0, so that no half channel holds inf or NaN), all others (e.g. "Z", "P.x", "id")
// as 32-bit float, ZIP compression per scanline ("zips"), plus the attributes of `info`. The bytes
// depend only on the frame and `info` (never on the clock or the thread count). OpenEXR keeps channels
// sorted by name in the file, so the order of `frame.channelNames` is not preserved (see readFrame).
// PNG: needs "R", "G" and "B"; writes RGBA when the frame has "A", else RGB; other channels are
// dropped. Colour is taken as premultiplied by A (the OpenEXR convention, see render/frame.h), so
// it is divided by A where 0 < A < 1 (PNG alpha is straight), then clamped to [0, 1] (NaN -> 0),
// encoded with the sRGB transfer curve and rounded to 8 bits. Alpha is clamped, never encoded.
// Both: metadata from `info`; a PNG keeps only the string attributes (OpenImageIO's PNG writer
// drops the int "handfactory:frame").
//
// Atomic and checked to the end: the image goes to a hidden temporary file next to `path`
// (".NAME.tmp-PID-N"), every write(2) of it checked, then fsync(2)ed (so that the data is on disk
// before the name is, and so that a file system which reports a full disk or quota late, such as
// NFS, reports it here), its size on disk compared with the bytes written, its structure checked
// as --skip-existing checks it (isWholeImageFile, file_check.h) and close(2) checked; only then is
// it renamed over `path`. So `path` holds either its previous content or the whole new image,
// never a partial one. The temporary is listed for removeTemporaryFiles (temporary_files.h) while
// it exists, so an interrupted process removes it. Missing parent directories are created. Throws
// ImageError (after removing the temporary file, nothing renamed) when the frame is malformed (no
// pixels, a wrong number of values, an empty or repeated channel name), a camera matrix is not
// finite, a directory cannot be created, or any step of the writing fails: the message names
// `path` and gives the OS's reason (e.g. `cannot write "f.0012.exr": No space left on device`).
void writeFrame(const render::Frame& frame, const std::filesystem::path& path, Format format,
                const FrameInfo& info);

// A file to write a frame to, in a format whatever its extension says.
struct OutputFile {
  std::filesystem::path path;
  Format format = Format::Exr;
};

// Writes `frame` to every file of `files` as writeFrame does. When the writer may use more than
// one thread (setWriterThreads), the files are written side by side on TBB (an EXR's compression
// and a PNG's single-threaded deflate then overlap). Every file is attempted even when one
// fails; then the first failure in the order of `files` is thrown (an ImageError naming its file),
// and the files that did succeed are complete. The bytes written do not depend on the thread
// count.
void writeFrames(const render::Frame& frame, const std::vector<OutputFile>& files, const FrameInfo& info);

// How many threads writing may use: the size of OpenEXR's compression pool and whether
// writeFrames writes files side by side. 0 (the default) means one per core; 1 keeps all writing
// on the calling thread (`render --threads 1`). Throws std::invalid_argument when negative.
// Process-wide: set it before writing, not while another thread writes.
void setWriterThreads(int threads);

// The frame as the opaque review PNG shows it (FrameInfo::opaquePng): its premultiplied colour over
// `background` (a frame without A is taken as A = 1), clamped, sRGB-encoded and rounded to 8 bits,
// bit for bit the bytes writeFrame puts in such a PNG. Interleaved R, G, B, rows from the top
// (width * height * 3 bytes). For the movie and contact sheet of a sequence of EXRs. Throws
// ImageError (naming `what`) when the frame lacks R, G or B.
std::vector<std::uint8_t> reviewRgb8(const render::Frame& frame, Color3f background, const std::filesystem::path& what);

// Reads the first subimage of any file OpenImageIO can read into float channels named as in the
// file: every channel, half ones widened exactly to float. Values are as stored: no colour
// conversion (a PNG reads back as sRGB-encoded values in [0, 1]) and no alpha
// (un)premultiplication.
// Channel order: OpenEXR files come back with R, G, B, A first (those present, in that order);
// the order of the rest is OpenImageIO's (today: Z, then the other unlayered channels, then each
// layer such as "N." or "albedo." by name) and is not promised. Look channels up by name
// (Frame::channelIndex).
// Throws ImageError if the file is missing, unreadable, deep or volumetric, or not a regular file
// (a directory, device or FIFO: refused before it is opened, so /dev/zero or a FIFO never blocks).
render::Frame readFrame(const std::filesystem::path& path);

// Throws ImageError naming `path` when it exists and is not a regular file; looks at the name
// only (stat), never opens it. A missing file passes (the reader then says it is missing).
void requireRegularFile(const std::filesystem::path& path);

// What a file's header says, without its pixels: for tests and tools that check how a frame was
// stored. Channels are in readFrame's order.
struct FrameHeader {
  int width = 0;
  int height = 0;
  std::string format;                       // OpenImageIO's name for it: "openexr", "png", ...
  std::vector<std::string> channelNames;
  std::vector<std::string> channelTypes;    // per channel as stored: "half", "float", "uint8", ...
  std::string compression;                  // e.g. "zips"; empty when the file does not say
  std::optional<Mat44f> worldToCamera;      // the "worldtocamera" / "worldtoscreen" attributes
  std::optional<Mat44f> worldToScreen;      // (float or double 4x4 matrices), as stored
  std::optional<int> frame;                 // "handfactory:frame"
  std::string script;                       // "handfactory:script"; empty when absent
};

// Reads the header of the first subimage of `path`. Throws ImageError if the file is missing, not
// a regular file, or not an image OpenImageIO can open.
FrameHeader readFrameHeader(const std::filesystem::path& path);

}  // namespace hf::image
