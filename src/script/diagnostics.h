// Collected diagnostics, printed the way compilers print them:
//
//   shot.hf:3:1: error: unknown command 'CAMRA'; did you mean 'CAMERA'?
//       CAMRA EYE 0 1 4
//       ^~~~~
//
// A script run collects every error instead of stopping at the first, so `handfactory check` can
// report them all in one go.
#pragma once

#include "script/source.h"

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace hf::script {

enum class Severity { Error, Warning, Note };

struct Diagnostic {
  Severity severity = Severity::Error;
  FileLoc loc;          // line 0 means "no location" (e.g. a file given on the command line)
  int length = 1;       // how many columns the caret underline spans
  std::string message;  // one line, lower-case start, no trailing period
};

class Diagnostics {
 public:
  // At most this many diagnostics are kept (and printed); the rest are only counted, so a script
  // that is wrong a million times over cannot exhaust memory.
  static constexpr std::size_t kMaxKept = 1000;

  void error(const FileLoc& loc, int length, std::string message);
  void warning(const FileLoc& loc, int length, std::string message);
  void note(const FileLoc& loc, int length, std::string message);

  bool hasErrors() const { return errorCount_ > 0; }
  int errorCount() const { return errorCount_; }
  int warningCount() const { return warningCount_; }
  const std::vector<Diagnostic>& all() const { return diagnostics_; }

  // Every diagnostic, in the order reported, with its source line and caret when it has a location.
  std::string format(const SourceManager& sources) const;

 private:
  void add(Diagnostic diagnostic);
  std::vector<Diagnostic> diagnostics_;
  int errorCount_ = 0;
  int warningCount_ = 0;
  std::size_t dropped_ = 0;
};

std::string formatDiagnostic(const Diagnostic& diagnostic, const SourceManager& sources);

// The candidate closest to `word` (case-insensitive edit distance), when it is close enough to be a
// plausible misspelling; empty otherwise. Used for "did you mean" hints.
std::string closestMatch(std::string_view word, std::span<const std::string_view> candidates);
// "; did you mean 'X'?" or "" — ready to append to a message.
std::string didYouMean(std::string_view word, std::span<const std::string_view> candidates);

std::string toUpper(std::string_view word);

}  // namespace hf::script
