// The parser: script text -> plain-data command records, one per non-empty line.
//
// It knows nothing of what commands mean; the resolver (resolve.h) gives them meaning. Keeping the
// two apart lets the same records serve a formatter or a linter.
#pragma once

#include "script/diagnostics.h"
#include "script/lexer.h"
#include "script/source.h"

#include <vector>

namespace hf::script {

struct RawCommand {
  Token name;                // the command word as written (compare case-insensitively)
  std::vector<Token> args;   // the words after it
  FileLoc endLoc;            // just past the last word, for "missing argument" diagnostics
};

// Parses one loaded file into command records, reporting lexical errors to `diagnostics`.
std::vector<RawCommand> parseCommands(const SourceFile& file, Diagnostics& diagnostics);

}  // namespace hf::script
