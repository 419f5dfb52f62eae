#include "script/lexer.h"

namespace hf::script {

namespace {
bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }
}  // namespace

namespace {
// The words of line `lineIndex` (0-based) of `file`, appended to line.tokens.
void tokenizeLine(const SourceFile& file, std::size_t lineIndex, Diagnostics& diagnostics, TokenLine& line) {
  const std::string& text = file.text;
  std::string_view name = file.displayPath;
  {
    const std::size_t begin = file.lineStarts[lineIndex];
    const std::size_t end = file.lineEnd(lineIndex);
    const int lineNumber = static_cast<int>(lineIndex) + 1;
    bool nulReported = false;
    auto reportNul = [&](std::size_t at) {
      if (nulReported) return;
      nulReported = true;
      diagnostics.error({name, lineNumber, static_cast<int>(at - begin) + 1}, 1,
                        "NUL byte: a script is plain text (is this file UTF-16, or not a script?)");
    };
    std::size_t i = begin;
    while (i < end) {
      char c = text[i];
      if (c == '\0') {
        reportNul(i++);
        continue;
      }
      if (isBlank(c)) {
        ++i;
        continue;
      }
      if (c == '#') break;  // a comment starts at a word boundary only: "shot.####.exr" is one word
      Token token;
      token.loc = {name, lineNumber, static_cast<int>(i - begin) + 1};
      std::size_t start = i;
      if (c == '"') {
        token.quoted = true;
        ++i;
        bool closed = false;
        while (i < end) {
          char q = text[i];
          if (q == '\0') {
            reportNul(i++);
            continue;
          }
          if (q == '\\' && i + 1 < end && (text[i + 1] == '"' || text[i + 1] == '\\')) {
            token.text += text[i + 1];
            i += 2;
            continue;
          }
          ++i;
          if (q == '"') {
            closed = true;
            break;
          }
          token.text += q;
        }
        if (!closed) {
          diagnostics.error(token.loc, static_cast<int>(i - start), "unterminated quoted string");
          while (!token.text.empty() && isBlank(token.text.back())) token.text.pop_back();
        }
      } else {
        while (i < end && !isBlank(text[i]) && text[i] != '\0') token.text += text[i++];
      }
      token.length = static_cast<int>(i - start);
      line.tokens.push_back(std::move(token));
    }
    if (!line.tokens.empty()) {
      const Token& last = line.tokens.back();
      line.endLoc = {name, lineNumber, last.loc.col + last.length};
    }
  }
}
}  // namespace

bool Lexer::next(TokenLine& line) {
  line.tokens.clear();
  while (nextLine_ < file_.lineStarts.size()) {
    tokenizeLine(file_, nextLine_++, diagnostics_, line);
    if (!line.tokens.empty()) return true;
  }
  return false;
}

std::vector<TokenLine> tokenize(const SourceFile& file, Diagnostics& diagnostics) {
  std::vector<TokenLine> lines;
  Lexer lexer(file, diagnostics);
  for (TokenLine line; lexer.next(line);) lines.push_back(std::move(line));
  return lines;
}

}  // namespace hf::script
