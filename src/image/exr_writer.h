// The EXR encoder behind image::writeFrame (internal to the image stage).
//
// OpenEXRCore writes the file (header, offset table, chunks); the chunks are packed and
// compressed here, in parallel on TBB, with ISA-L's deflate instead of zlib's. The result is an
// ordinary ZIP-compressed scanline EXR ("zips": one scanline per chunk), byte for byte what any
// OpenEXR reader expects: the chunk layout and ZIP's byte split and delta predictor are the ones
// of the OpenEXR file format, and the deflate stream is a standard zlib one. Why: zlib's deflate
// of a 1080p frame with every AOV (108 MB of channel data) cost about 300 ms of CPU, a quarter of
// the frame's tracing at 9 spp; ISA-L's costs about 60-80 ms for a file within 1% of the size
// (docs/benchmarks.md).
#pragma once

#include "core/math.h"
#include "render/frame.h"

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace hf::image::detail {

// What goes into the EXR's header besides its channels.
struct ExrAttributes {
  std::optional<Mat44f> worldToCamera;  // "worldToCamera" (m44f), when set
  std::optional<Mat44f> worldToScreen;  // "worldToScreen" (m44f), when set
  int frame = 0;                        // "handfactory:frame" (int)
  std::string script;                   // "handfactory:script" (string), when not empty
  std::string software;                 // "Software" (string), when not empty
  // String attributes; one whose name is already in the header (set above, or one of OpenEXR's
  // required attributes such as "compression") is skipped, as is an empty name.
  std::vector<std::pair<std::string, std::string>> extra;
};

// Writes `frame` (already checked by the caller: sizes agree, channel names unique and not empty)
// to `file` as a single-part scanline EXR with ZIPS compression: channels named "R", "G", "B",
// "A" as half (Imath's rounding), every other channel as float, bit for bit. With `parallel`
// the chunks are compressed on TBB (within its current thread limit), else all on the calling
// thread; the bytes written are the same either way. Throws std::runtime_error with OpenEXR's message when a write fails; the
// caller removes the partial file.
void writeZipExr(const render::Frame& frame, const std::filesystem::path& file, const ExrAttributes& attributes,
                 bool parallel);

}  // namespace hf::image::detail
