// The parser: script text -> plain-data command records, one per command line, with INCLUDE
// files read in place and user-defined commands (DEFINE ... END) expanded.
//
// It knows nothing of what built-in commands mean; the resolver (resolve.h) gives them meaning.
// Keeping the two apart lets the same records serve a formatter or a linter.
#pragma once

#include "core/limits.h"
#include "script/diagnostics.h"
#include "script/lexer.h"
#include "script/source.h"

#include <memory>
#include <string>
#include <vector>

namespace hf::script {

// One level of user-defined command expansion: which command, called where, and the level that
// produced that call (null at the script's own level). Commands of one expansion share their
// chain, so deep nesting costs one pointer per command, not a copy of the chain.
struct ExpansionFrame {
  std::string macro;
  FileLoc callLoc;
  std::shared_ptr<const ExpansionFrame> caller;
};

struct RawCommand {
  Token name;                // the command word as written (compare case-insensitively)
  std::vector<Token> args;   // the words after it, with macro arguments substituted
  FileLoc endLoc;            // just past the last word, for "missing argument" diagnostics
  // Null for a command written in the script; for one produced by a user-defined command, the
  // innermost call that produced it (diagnostics add "in GRAB called here" notes).
  std::shared_ptr<const ExpansionFrame> expansion;
};

// Limits that keep hostile or mistaken scripts from exhausting the machine.
inline constexpr int kMaxIncludeDepth = 32;
inline constexpr int kMaxExpansionDepth = 64;
inline constexpr std::size_t kMaxCommands = 500'000;  // expanded commands; and, separately, DEFINE body lines

// Parses one loaded file into command records. INCLUDE paths are relative to the including file;
// a missing file, an include cycle, a malformed DEFINE and a bad call of a user-defined command
// (wrong argument count, recursion, redefining a built-in) are reported to `diagnostics`.
std::vector<RawCommand> parseCommands(const SourceFile& file, SourceManager& sources, Diagnostics& diagnostics,
                                      const ResourceLimits& limits = {});

// Without INCLUDE support (text not backed by a file manager): tests and tools.
std::vector<RawCommand> parseCommands(const SourceFile& file, Diagnostics& diagnostics);

// Adds "in NAME called here" notes for a command produced by user-defined commands.
void noteExpansion(const RawCommand& command, Diagnostics& diagnostics);
void noteExpansion(const ExpansionFrame* frame, Diagnostics& diagnostics);

}  // namespace hf::script
