#include "script/diagnostics.h"

#include <algorithm>
#include <cctype>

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

std::string formatDiagnostic(const Diagnostic& d, const SourceManager& sources) {
  static constexpr const char* kLabels[] = {"error", "warning", "note"};
  std::string out;
  if (d.loc.line > 0) {
    out += std::string(d.loc.file) + ":" + std::to_string(d.loc.line) + ":" + std::to_string(d.loc.col) + ": ";
  } else if (!d.loc.file.empty()) {
    out += std::string(d.loc.file) + ": ";
  }
  out += kLabels[static_cast<int>(d.severity)];
  out += ": " + d.message + "\n";
  std::string_view line = d.loc.line > 0 ? sources.lineText(d.loc) : std::string_view{};
  if (!line.empty()) {
    out += "    ";
    out += line;
    out += "\n    ";
    // Keep tabs so the caret lines up under tab-indented source.
    for (int i = 0; i + 1 < d.loc.col && i < static_cast<int>(line.size()); ++i) out += line[i] == '\t' ? '\t' : ' ';
    out += '^';
    for (int i = 1; i < d.length; ++i) out += '~';
    out += "\n";
  }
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
// Optimal-string-alignment distance: insertions, deletions, substitutions and swaps of two
// neighbouring letters each cost 1 ("LIHGT" is one swap from "LIGHT").
std::size_t editDistance(std::string_view a, std::string_view b) {
  auto same = [](char x, char y) { return std::toupper(static_cast<unsigned char>(x)) == std::toupper(static_cast<unsigned char>(y)); };
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (same(a[i - 1], b[j - 1]) ? 0 : 1)});
      if (i > 1 && j > 1 && same(a[i - 1], b[j - 2]) && same(a[i - 2], b[j - 1])) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}
}  // namespace

namespace {
std::size_t commonPrefix(std::string_view a, std::string_view b) {
  std::size_t n = 0;
  while (n < a.size() && n < b.size() && std::toupper(static_cast<unsigned char>(a[n])) == std::toupper(static_cast<unsigned char>(b[n]))) ++n;
  return n;
}
}  // namespace

std::string closestMatch(std::string_view word, std::span<const std::string_view> candidates) {
  std::string_view best;
  std::size_t bestDistance = std::string::npos;
  // Allow about one edit per three letters ("CAMRA" finds CAMERA, "X" finds nothing), or a long
  // shared start ("DISTANCE" finds DIST, "INFLATE" finds INFLATION).
  std::size_t allowed = std::max<std::size_t>(1, word.size() / 3);
  for (std::string_view candidate : candidates) {
    std::size_t distance = editDistance(word, candidate);
    std::size_t prefix = commonPrefix(word, candidate);
    bool plausible = (distance <= allowed && distance < word.size()) ||
                     (prefix >= 4 && prefix * 5 >= std::min(word.size(), candidate.size()) * 3);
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
