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
  std::string message;  // one line, lower-case start, no trailing period; may quote script text raw
};

// Printing (formatDiagnostic): the file name, message and quoted source line go through
// printableText. A message longer than kMaxPrintedMessage bytes is printed with its middle left out,
// and a source line longer than kMaxPrintedLine bytes as a window around the caret, so a 10 MB word
// prints a few hundred bytes, not 10 MB per diagnostic.
inline constexpr std::size_t kMaxPrintedMessage = 1024;
inline constexpr std::size_t kMaxPrintedLine = 240;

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
// plausible misspelling; empty otherwise. Used for "did you mean" hints. Bounded work: a word
// longer than the longest candidate plus kMaxSuggestionEdits gets no hint, and no distance beyond
// kMaxSuggestionEdits is computed for words or candidates longer than 64 bytes.
inline constexpr std::size_t kMaxSuggestionEdits = 10;
std::string closestMatch(std::string_view word, std::span<const std::string_view> candidates);
// "; did you mean 'X'?" or "" — ready to append to a message.
std::string didYouMean(std::string_view word, std::span<const std::string_view> candidates);

std::string toUpper(std::string_view word);

// `text` made safe to print on a terminal. Valid UTF-8 is kept, except characters a terminal or an
// editor acts on: C0 controls other than tab, DEL and bytes that are not valid UTF-8 become \xNN
// (NUL is \x00, ESC \x1B); C1 controls (U+0080..U+009F), the line and paragraph separators, the
// bidirectional marks, overrides and isolates (U+061C, U+200E, U+200F, U+202A..U+202E,
// U+2066..U+2069) and the invisible characters (U+200B..U+200D, U+2060..U+2065, U+FEFF) become
// \uXXXX.
std::string printableText(std::string_view text);

// The case-insensitive optimal-string-alignment distance between `a` and `b` (insertions,
// deletions, substitutions and swaps of two neighbouring letters each cost 1) when it is at most
// `limit`, else limit + 1. Costs O(min(|a|, |b|) x limit) time and O(limit) memory, whatever the
// lengths.
std::size_t boundedEditDistance(std::string_view a, std::string_view b, std::size_t limit);

}  // namespace hf::script
