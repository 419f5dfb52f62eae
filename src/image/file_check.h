// Is a file on disk a whole image? What `render --skip-existing` and `--list-missing` ask of every
// frame file before counting it as on disk, and what writeFrame asks of its temporary file before
// renaming it into place. Cheap: a header and an index, not the pixels.
#pragma once

#include "image/image_io.h"

#include <filesystem>
#include <string>

namespace hf::image {

// True when `path` is a regular file holding a whole image of `format`; otherwise false, with
// what is wrong in `problem` (when given), said of the file: "does not exist", "is not a regular
// file", "is cut short: its last chunk ends at byte 47814 of 4096", ... Never throws, never blocks on a FIFO or device (those are "not a regular file"; the
// check looks at the file's type before opening it).
//
// EXR, single part, scan lines (what writeFrame writes): the magic number and version, the
// header's attributes up to its end (dataWindow and compression give the number of chunks), a line
// offset table of that many entries inside the file with no entry left at zero (OpenEXR writes the
// table last: zeros mean the writer stopped), and the chunk at the largest offset whole inside the
// file (its y within the data window, its data ending at or before the end of the file). Any other
// EXR (tiled, multi-part, deep): OpenEXR's own check (every chunk of every part present).
// PNG: the 8-byte signature, an IHDR chunk first (13 bytes, non-zero size) and the IEND chunk as
// the file's last 12 bytes.
bool isWholeImageFile(const std::filesystem::path& path, Format format, std::string* problem = nullptr);

// The same for a file already open for reading (read with pread; its offset is unchanged): "" when
// whole, else what is wrong. `path` names it in OpenEXR's fallback and nowhere else.
std::string wholeImageProblem(int fd, Format format, const std::filesystem::path& path);

}  // namespace hf::image
