#include "script/diagnostics.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>

namespace hf::script {

void Diagnostics::add(Diagnostic diagnostic) {
  if (diagnostics_.size() < kMaxKept) diagnostics_.push_back(std::move(diagnostic));
  else ++dropped_;
}
void Diagnostics::error(const FileLoc& loc, int length, std::string message) {
  add({Severity::Error, loc, length, std::move(message)});
  ++errorCount_;
}
void Diagnostics::warning(const FileLoc& loc, int length, std::string message) {
  add({Severity::Warning, loc, length, std::move(message)});
  ++warningCount_;
}
void Diagnostics::note(const FileLoc& loc, int length, std::string message) { add({Severity::Note, loc, length, std::move(message)}); }

namespace {

bool isContinuation(unsigned char c) { return (c & 0xC0) == 0x80; }

// The length (2 to 4) of the valid UTF-8 sequence that starts text[i], with its code point; 0 when
// the bytes there are not one (a stray or missing continuation byte, an overlong form, a UTF-16
// surrogate, beyond U+10FFFF).
std::size_t utf8Sequence(std::string_view text, std::size_t i, char32_t* codePoint) {
  const unsigned char lead = static_cast<unsigned char>(text[i]);
  std::size_t length = 0;
  char32_t value = 0, minimum = 0;
  if (lead >= 0xC2 && lead <= 0xDF) length = 2, value = lead & 0x1F, minimum = 0x80;
  else if (lead >= 0xE0 && lead <= 0xEF) length = 3, value = lead & 0x0F, minimum = 0x800;
  else if (lead >= 0xF0 && lead <= 0xF4) length = 4, value = lead & 0x07, minimum = 0x10000;
  else return 0;
  if (i + length > text.size()) return 0;
  for (std::size_t k = 1; k < length; ++k) {
    const unsigned char c = static_cast<unsigned char>(text[i + k]);
    if (!isContinuation(c)) return 0;
    value = (value << 6) | (c & 0x3F);
  }
  if (value < minimum || value > 0x10FFFF || (value >= 0xD800 && value <= 0xDFFF)) return 0;
  *codePoint = value;
  return length;
}

// Characters that change how a terminal or an editor shows what follows them (C1 controls, line
// and paragraph separators, bidirectional overrides and isolates), or that show as nothing at all
// (zero-width spaces and joiners, direction marks, a byte-order mark inside a word): printed, they
// would make "unknown command 'RESOLUTION'" look like a correct command.
bool isHiddenControl(char32_t c) {
  return (c >= 0x80 && c <= 0x9F) || c == 0x061C || (c >= 0x200B && c <= 0x200F) || (c >= 0x2028 && c <= 0x202E) ||
         (c >= 0x2060 && c <= 0x2069) || c == 0xFEFF;
}

// The printable form of the character at text[i], appended to `out`. Returns how many bytes of
// `text` it stands for; `columns` is how wide it shows (one per character; a tab counts one and is
// copied, so a caret line that copies it lines up).
std::size_t appendPrintable(std::string_view text, std::size_t i, std::string& out, int& columns) {
  char escape[16];
  const unsigned char c = static_cast<unsigned char>(text[i]);
  if (c < 0x80) {
    if ((c < 0x20 && c != '\t') || c == 0x7F) {
      std::snprintf(escape, sizeof escape, "\\x%02X", c);
      out += escape;
      columns = 4;
    } else {
      out += static_cast<char>(c);
      columns = 1;
    }
    return 1;
  }
  char32_t codePoint = 0;
  const std::size_t length = utf8Sequence(text, i, &codePoint);
  if (length == 0) {
    std::snprintf(escape, sizeof escape, "\\x%02X", c);
    out += escape;
    columns = 4;
    return 1;
  }
  if (isHiddenControl(codePoint)) {
    std::snprintf(escape, sizeof escape, "\\u%04X", static_cast<unsigned>(codePoint));
    out += escape;
    columns = 6;
  } else {
    out.append(text.substr(i, length));
    columns = 1;
  }
  return length;
}

// A cut at `at` moved back (at most 3 bytes) so it does not split a UTF-8 sequence.
std::size_t characterStart(std::string_view text, std::size_t at) {
  for (int k = 0; k < 3 && at > 0 && at < text.size() && isContinuation(static_cast<unsigned char>(text[at])); ++k) --at;
  return at;
}

// The message, printable, its middle left out when it is longer than kMaxPrintedMessage.
std::string printableMessage(std::string_view message) {
  if (message.size() <= kMaxPrintedMessage) return printableText(message);
  const std::size_t headEnd = characterStart(message, kMaxPrintedMessage * 5 / 8);
  const std::size_t tailStart = characterStart(message, message.size() - kMaxPrintedMessage / 4);
  return printableText(message.substr(0, headEnd)) + " ...[" + std::to_string(tailStart - headEnd) + " bytes left out]... " +
         printableText(message.substr(tailStart));
}

// The source line and its caret line, both indented 4, for a caret at byte `caret` of `line`
// spanning `length` bytes. A long line shows a window around the caret, "..." marking the cuts.
std::string quoteLine(std::string_view line, std::size_t caret, std::size_t length) {
  caret = std::min(caret, line.size());  // just past the end: "missing argument"
  std::size_t begin = 0, end = line.size();
  if (line.size() > kMaxPrintedLine) {
    begin = characterStart(line, caret > kMaxPrintedLine / 4 ? caret - kMaxPrintedLine / 4 : 0);
    end = characterStart(line, std::min(line.size(), begin + kMaxPrintedLine));
  }
  const std::size_t underlineEnd = std::min(std::max(caret + std::max<std::size_t>(length, 1), caret), end);
  std::string text = "    ", marks = "    ";
  if (begin > 0) text += "...", marks += "   ";
  bool underlined = false;
  for (std::size_t i = begin; i < end;) {
    int columns = 0;
    const std::size_t next = i + appendPrintable(line, i, text, columns);
    if (next <= caret) {
      if (line[i] == '\t') marks += '\t';
      else marks.append(static_cast<std::size_t>(columns), ' ');
    } else if (i < underlineEnd || !underlined) {
      marks += underlined ? '~' : '^';
      marks.append(static_cast<std::size_t>(columns - 1), '~');
      underlined = true;
    }
    i = next;
  }
  if (end < line.size()) text += "...";
  if (!underlined) marks += '^';
  return text + "\n" + marks + "\n";
}

}  // namespace

std::string printableText(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    int columns = 0;
    i += appendPrintable(text, i, out, columns);
  }
  return out;
}

std::string formatDiagnostic(const Diagnostic& d, const SourceManager& sources) {
  static constexpr const char* kLabels[] = {"error", "warning", "note"};
  std::string out;
  if (d.loc.line > 0) {
    out += printableText(d.loc.file) + ":" + std::to_string(d.loc.line) + ":" + std::to_string(d.loc.col) + ": ";
  } else if (!d.loc.file.empty()) {
    out += printableText(d.loc.file) + ": ";
  }
  out += kLabels[static_cast<int>(d.severity)];
  out += ": " + printableMessage(d.message) + "\n";
  std::string_view line = d.loc.line > 0 ? sources.lineText(d.loc) : std::string_view{};
  if (!line.empty()) out += quoteLine(line, static_cast<std::size_t>(std::max(d.loc.col, 1) - 1), static_cast<std::size_t>(std::max(d.length, 1)));
  return out;
}

std::string Diagnostics::format(const SourceManager& sources) const {
  std::string out;
  for (const Diagnostic& d : diagnostics_) out += formatDiagnostic(d, sources);
  if (dropped_ > 0) out += "... and " + std::to_string(dropped_) + " more diagnostics not shown\n";
  return out;
}

std::string toUpper(std::string_view word) {
  std::string out(word);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

namespace {
// ASCII case folding, as toUpper does in the C locale, without a library call per letter.
char foldCase(char c) { return c >= 'a' && c <= 'z' ? static_cast<char>(c - 'a' + 'A') : c; }
bool sameLetter(char x, char y) { return foldCase(x) == foldCase(y); }

std::size_t commonPrefix(std::string_view a, std::string_view b) {
  std::size_t n = 0;
  while (n < a.size() && n < b.size() && sameLetter(a[n], b[n])) ++n;
  return n;
}
}  // namespace

namespace {
// boundedEditDistance for |a| - |b| within `limit`, in `rows` (3 x (2 limit + 1) cells). Only the
// cells within `limit` of the diagonal can be within `limit`: row i keeps columns
// j = i - limit .. i + limit, cell (i, j) at index j - i + limit; cells outside count as beyond.
std::size_t bandDistance(std::string_view a, std::string_view b, std::size_t limit, std::size_t* rows) {
  const std::size_t beyond = limit + 1;
  const std::size_t n = a.size(), m = b.size();
  const std::size_t width = 2 * limit + 1;
  std::fill(rows, rows + 3 * width, beyond);
  std::size_t* before = rows;
  std::size_t* previous = rows + width;
  std::size_t* current = rows + 2 * width;
  for (std::size_t j = 0; j <= std::min(m, limit); ++j) previous[j + limit] = j;
  std::size_t previousMinimum = 0;
  for (std::size_t i = 1; i <= n; ++i) {
    std::size_t minimum = beyond;
    for (std::size_t k = 0; k < width; ++k) {
      // j = i - limit + k, kept unsigned: skip the columns left of 0 and right of m.
      if (i + k < limit || i + k - limit > m) {
        current[k] = beyond;
        continue;
      }
      const std::size_t j = i + k - limit;
      std::size_t value;
      if (j == 0) {
        value = i;
      } else {
        value = previous[k] + (sameLetter(a[i - 1], b[j - 1]) ? 0 : 1);            // substitute (or match)
        if (k + 1 < width) value = std::min(value, previous[k + 1] + 1);            // delete a[i - 1]
        if (k > 0) value = std::min(value, current[k - 1] + 1);                      // insert b[j - 1]
        if (i > 1 && j > 1 && sameLetter(a[i - 1], b[j - 2]) && sameLetter(a[i - 2], b[j - 1]))
          value = std::min(value, before[k] + 1);                                     // swap two neighbours
      }
      current[k] = std::min(value, beyond);
      minimum = std::min(minimum, current[k]);
    }
    // Every later cell is at least the smaller of this row's minimum and the last row's plus one
    // (a swap reaches two rows back): once both are beyond, so is the answer.
    if (std::min(minimum, previousMinimum + 1) > limit) return beyond;
    previousMinimum = minimum;
    std::swap(before, previous);  // rotate the three rows: before <- previous <- current <- before
    std::swap(previous, current);
  }
  return previous[m + limit - n];
}
}  // namespace

std::size_t boundedEditDistance(std::string_view a, std::string_view b, std::size_t limit) {
  const std::size_t gap = a.size() > b.size() ? a.size() - b.size() : b.size() - a.size();
  if (gap > limit) return limit + 1;  // the distance is at least the length difference
  // On the stack for the limits "did you mean" uses (it runs for every unknown word).
  constexpr std::size_t kStackWidth = 2 * kMaxSuggestionEdits + 1;
  const std::size_t width = 2 * limit + 1;
  if (width <= kStackWidth) {
    std::array<std::size_t, 3 * kStackWidth> rows;
    return bandDistance(a, b, limit, rows.data());
  }
  std::vector<std::size_t> rows(3 * width);
  return bandDistance(a, b, limit, rows.data());
}

std::string closestMatch(std::string_view word, std::span<const std::string_view> candidates) {
  std::size_t longest = 0;
  for (std::string_view candidate : candidates) longest = std::max(longest, candidate.size());
  if (word.size() > longest + kMaxSuggestionEdits) return {};  // no candidate is within reach
  std::string_view best;
  std::size_t bestDistance = std::string::npos;
  // Allow about one edit per three letters ("CAMRA" finds CAMERA, "X" finds nothing), at most
  // kMaxSuggestionEdits, or a long shared start ("DISTANCE" finds DIST, "INFLATE" finds INFLATION).
  const std::size_t allowed = std::clamp<std::size_t>(word.size() / 3, 1, kMaxSuggestionEdits);
  for (std::string_view candidate : candidates) {
    const std::size_t prefix = commonPrefix(word, candidate);
    const bool sharedStart = prefix >= 4 && prefix * 5 >= std::min(word.size(), candidate.size()) * 3;
    // Shared-start matches are ranked by their full distance when both words are short (as ever);
    // otherwise distances beyond the allowed edits all count as one more than allowed.
    const std::size_t gap = word.size() > candidate.size() ? word.size() - candidate.size() : candidate.size() - word.size();
    if (!sharedStart && gap > allowed) continue;  // more edits apart than allowed: no need to count them
    const std::size_t limit = sharedStart && word.size() <= 64 && candidate.size() <= 64 ? std::max(word.size(), candidate.size()) : allowed;
    const std::size_t distance = boundedEditDistance(word, candidate, limit);
    const bool plausible = (distance <= allowed && distance < word.size()) || sharedStart;
    if (plausible && distance < bestDistance) {
      bestDistance = distance;
      best = candidate;
    }
  }
  return std::string(best);
}

std::string didYouMean(std::string_view word, std::span<const std::string_view> candidates) {
  std::string match = closestMatch(word, candidates);
  return match.empty() ? std::string() : "; did you mean '" + match + "'?";
}

}  // namespace hf::script
