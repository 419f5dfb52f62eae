// Words of a script, line by line. A word is a run of non-blank characters, or a "double-quoted"
// string (for paths and node names with spaces; \" and \\ escape inside it). A '#' at the start
// of a word starts a comment that runs to the end of the line; inside a word it is part of it, so
// output patterns such as frames/shot.####.exr need no quotes.
#pragma once

#include "script/diagnostics.h"
#include "script/source.h"

#include <string>
#include <vector>

namespace hf::script {

struct Token {
  std::string text;    // the word, quotes removed and escapes resolved
  FileLoc loc;         // where the word starts (the opening quote for a quoted word)
  int length = 1;      // columns the word spans in the source, quotes included
  bool quoted = false;
};

// One source line that holds at least one word.
struct TokenLine {
  std::vector<Token> tokens;  // never empty
  FileLoc endLoc;             // just past the last word: where "missing argument" errors point
};

// Reads a file's lines one at a time, so the parser holds one line's words, not the whole file's
// (a 256 MiB script of one-word lines would otherwise take gigabytes before the first command).
class Lexer {
 public:
  Lexer(const SourceFile& file, Diagnostics& diagnostics) : file_(file), diagnostics_(diagnostics) {}
  // The next line that holds a word (its errors reported as it is read); false at the end.
  bool next(TokenLine& line);

 private:
  const SourceFile& file_;
  Diagnostics& diagnostics_;
  std::size_t nextLine_ = 0;  // 0-based index into file_.lineStarts
};

// Splits a whole file into its non-empty lines (line ends as SourceFile defines them). An
// unterminated quote is reported to `diagnostics` and the rest of that line is taken as the quoted
// word. A NUL byte is an error at its column (once per line: a UTF-16 file would give one per
// letter) and otherwise separates words like a blank, so the rest of the line is still read.
std::vector<TokenLine> tokenize(const SourceFile& file, Diagnostics& diagnostics);

}  // namespace hf::script
