// Nuke channel (.chan) files: a tracked camera, one line per frame (Program's CameraFile says the
// columns, units and rotation order). Internal to the script stage: the resolver reads them.
#pragma once

#include "script/program.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace hf::script {

// The samples of a .chan file's text, or nullopt with `*error` set to "<displayName>:<line>: what is
// wrong". Blank lines and lines starting with '#' are skipped; every other line holds 7 numbers
// (frame tx ty tz rx ry rz) or 8 (then the vertical field of view, (0, 180) degrees), the same
// count on every line, in any order of frames but each frame once. At least one line.
std::optional<CameraFile> parseChan(const std::string& text, const std::string& displayName, std::string* error);

// Reads the file (at most `maxBytes`) and parses it; `*error` as parseChan's, or why it cannot be read.
std::optional<CameraFile> readChanFile(const std::filesystem::path& file, std::uint64_t maxBytes, std::string* error);

}  // namespace hf::script
