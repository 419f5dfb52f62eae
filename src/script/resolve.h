// The resolver: command records -> Program, with every error reported at its location.
#pragma once

#include "script/diagnostics.h"
#include "script/parser.h"
#include "script/program.h"
#include "script/source.h"

#include <filesystem>

namespace hf::script {

// Gives meaning to parsed commands. Every problem goes to `diagnostics`; the Program returned is
// complete only when diagnostics.hasErrors() is false (it is still returned, so `check` can go on).
// `scriptPath` is the top-level script: relative asset paths are resolved against its folder.
// `limits` bound what the commands may ask for (keys, objects, lights, frame size); the Program keeps them.
Program resolveCommands(const std::vector<RawCommand>& commands, const std::filesystem::path& scriptPath,
                        Diagnostics& diagnostics, const ResourceLimits& limits = {});

// Reads, parses and resolves a script file. A file that cannot be read is reported as an error
// located at the path itself.
Program loadScript(const std::filesystem::path& path, SourceManager& sources, Diagnostics& diagnostics,
                   const ResourceLimits& limits = {});

}  // namespace hf::script
