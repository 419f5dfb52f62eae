// Reading script text safely (issue 19): what diagnostics print of a script (control characters,
// invalid UTF-8, NUL bytes escaped), which files INCLUDE reads and how read errors are reported,
// byte-order marks and line ends, and the bounds on includes, macro parameters and "did you mean".
#include "temp_dir.h"
#include "core/limits.h"
#include "script/diagnostics.h"
#include "script/parser.h"
#include "script/resolve.h"
#include "script/source.h"

#include "script_test_support.h"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

using namespace hf::script;
using namespace hf::script::testing;
namespace fs = std::filesystem;

namespace {

using hf::test::TempDir;

// True when `text` holds a byte a terminal would act on: C0 controls other than tab and newline,
// DEL, or the UTF-8 encoding of a C1 control (U+0080..U+009F, e.g. CSI U+009B).
bool hasTerminalControl(const std::string& text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    unsigned char c = static_cast<unsigned char>(text[i]);
    if ((c < 0x20 && c != '\t' && c != '\n') || c == 0x7F) return true;
    if (c == 0xC2 && i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) <= 0x9F) return true;
  }
  return false;
}

const Diagnostic* firstError(const Diagnostics& diagnostics) {
  for (const Diagnostic& d : diagnostics.all())
    if (d.severity == Severity::Error) return &d;
  return nullptr;
}

// ---- Finding 2: nothing of a script reaches the terminal raw ----

TEST(ScriptInputEscaping, ControlCharactersInMessagesAndSourceLinesAreEscaped) {
  // ESC ] 0 ; ... BEL retitles an xterm; ESC [ 2 J clears it.
  auto parsed = parse("\x1b]0;pwned\x07 24\nFPS \x1b[2J\n");
  std::string text = parsed->messages();
  EXPECT_EQ(parsed->diagnostics.errorCount(), 2) << text;
  EXPECT_FALSE(hasTerminalControl(text)) << text;
  EXPECT_NE(text.find("unknown command '\\x1B]0;pwned\\x07'"), std::string::npos) << text;
  EXPECT_NE(text.find("    \\x1B]0;pwned\\x07 24\n"), std::string::npos) << text;
  EXPECT_NE(text.find("got '\\x1B[2J'"), std::string::npos) << text;
}

TEST(ScriptInputEscaping, CaretStaysUnderTheEscapedWord) {
  SourceManager sources;
  // Bytes: A ESC BEL ' ' B ' ' C: C is column 7; escaped, A\x1B\x07 B C shows it at column 13.
  const SourceFile& file = sources.addText("t.hf", "A\x1b\x07 B C\n");
  Diagnostic d{Severity::Error, {file.displayPath, 1, 7}, 1, "here"};
  EXPECT_EQ(formatDiagnostic(d, sources), "t.hf:1:7: error: here\n    A\\x1B\\x07 B C\n                ^\n");
  // A caret under an escaped byte spans its escape.
  Diagnostic onEscape{Severity::Error, {file.displayPath, 1, 2}, 2, "here"};
  EXPECT_EQ(formatDiagnostic(onEscape, sources), "t.hf:1:2: error: here\n    A\\x1B\\x07 B C\n     ^~~~~~~~\n");
  // Tabs are kept (the caret line copies them); a UTF-8 letter is one column.
  const SourceFile& wide = sources.addText("w.hf", "\tp\xc3\xa9 X\n");
  Diagnostic afterLetter{Severity::Error, {wide.displayPath, 1, 6}, 1, "here"};
  EXPECT_EQ(formatDiagnostic(afterLetter, sources), "w.hf:1:6: error: here\n    \tp\xc3\xa9 X\n    \t   ^\n");
}

TEST(ScriptInputEscaping, InvalidUtf8AndC1ControlsAreEscapedValidUtf8IsKept) {
  EXPECT_EQ(printableText("caf\xc3\xa9"), "caf\xc3\xa9");
  EXPECT_EQ(printableText("caf\xe9"), "caf\\xE9");          // Latin-1, not UTF-8
  EXPECT_EQ(printableText("a\xc2\x9b" "2J"), "a\\u009B2J");  // CSI as UTF-8
  EXPECT_EQ(printableText("\xe2\x80\xae" "abc"), "\\u202Eabc");  // right-to-left override
  EXPECT_EQ(printableText("\xef\xbb\xbf" "FPS"), "\\uFEFFFPS");   // a byte-order mark inside a word
  EXPECT_EQ(printableText("a\xe2\x80\x8b" "b"), "a\\u200Bb");      // zero-width space
  EXPECT_EQ(printableText("\xf0\x9f\x96\x90"), "\xf0\x9f\x96\x90");  // a hand, 4 bytes
  EXPECT_EQ(printableText("\xc0\xaf"), "\\xC0\\xAF");                // overlong '/'
  EXPECT_EQ(printableText("\xed\xa0\x80"), "\\xED\\xA0\\x80");       // a UTF-16 surrogate
  EXPECT_EQ(printableText("\xe2\x82"), "\\xE2\\x82");                // cut short
  EXPECT_EQ(printableText(std::string("a\0b\x7f", 4)), "a\\x00b\\x7F");
  EXPECT_EQ(printableText("tab\there"), "tab\there");
}

TEST(ScriptInputEscaping, FileNamesAreEscaped) {
  SourceManager sources;
  const SourceFile& file = sources.addText("evil\x1b]0;x\x07.hf", "FPS fast\n");
  Diagnostics diagnostics;
  resolveCommands(parseCommands(file, diagnostics), file.path, diagnostics);
  std::string text = diagnostics.format(sources);
  EXPECT_FALSE(hasTerminalControl(text)) << text;
  EXPECT_EQ(text.rfind("evil\\x1B]0;x\\x07.hf:1:5: error: ", 0), 0u) << text;
}

// ---- Finding 7: NUL bytes ----

TEST(ScriptInputNul, ANulIsAnErrorAtItsColumnAndTheRestIsRead) {
  auto parsed = parse(std::string("FPS 24\0 extra\nFPS fast\n", 23));
  std::string text = parsed->messages();
  const Diagnostic* nul = firstError(parsed->diagnostics);
  ASSERT_NE(nul, nullptr) << text;
  EXPECT_EQ(nul->loc.line, 1);
  EXPECT_EQ(nul->loc.col, 7);
  EXPECT_NE(nul->message.find("NUL byte"), std::string::npos) << nul->message;
  // The words after the NUL are still read: the extra argument and the next line are reported.
  EXPECT_NE(text.find("test.hf:1:9: error: FPS: unexpected extra argument 'extra'"), std::string::npos) << text;
  EXPECT_NE(text.find("test.hf:2:5: error: FPS"), std::string::npos) << text;
  EXPECT_EQ(text.find('\0'), std::string::npos);
  EXPECT_NE(text.find("    FPS 24\\x00 extra\n          ^~~~\n"), std::string::npos) << text;
}

TEST(ScriptInputNul, AMessageWithANulIsPrintedWhole) {
  SourceManager sources;
  Diagnostic d{Severity::Error, {}, 1, std::string("got 'a\0b' and more", 18)};
  std::string text = formatDiagnostic(d, sources);
  EXPECT_EQ(text, "error: got 'a\\x00b' and more\n");
  EXPECT_EQ(std::string(text.c_str()), text);  // what fputs prints: all of it
}

// ---- Finding 7: byte-order mark and line ends ----

TEST(ScriptInputText, AUtf8ByteOrderMarkIsSkipped) {
  auto parsed = parse("\xEF\xBB\xBFRESOLUTION 64 48\nFPS 24\n");
  EXPECT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  EXPECT_EQ(parsed->program.width, 64);
  // Columns are counted after the mark.
  expectError("\xEF\xBB\xBF" "FPS fast\n", 1, 5, "FPS");
  // Only at the start: elsewhere it is part of a word, and shown.
  auto inner = parse("FPS 24\n\xEF\xBB\xBFRESOLUTION 64 48\n");
  EXPECT_TRUE(inner->diagnostics.hasErrors());
  EXPECT_NE(inner->messages().find("unknown command '\\uFEFFRESOLUTION'"), std::string::npos) << inner->messages();
}

TEST(ScriptInputText, AByteOrderMarkIsSkippedInIncludedFilesAndFromDisk) {
  TempDir dir;
  dir.write("part.hf", "\xEF\xBB\xBFRESOLUTION 64 48\nFPS fast\n");
  fs::path script = dir.write("shot.hf", "\xEF\xBB\xBFINCLUDE part.hf\n");
  SourceManager sources;
  Diagnostics diagnostics;
  Program program = loadScript(script, sources, diagnostics);
  ASSERT_EQ(diagnostics.errorCount(), 1) << diagnostics.format(sources);
  EXPECT_EQ(program.width, 64);
  EXPECT_EQ(firstError(diagnostics)->loc.line, 2);
  EXPECT_EQ(firstError(diagnostics)->loc.col, 5);
  EXPECT_NE(diagnostics.format(sources).find("part.hf:2:5: error: FPS"), std::string::npos) << diagnostics.format(sources);
}

TEST(ScriptInputText, CrLfAndCrlfAreEachOneLineEnd) {
  // Old Mac (CR), Unix (LF), Windows (CRLF); LF CR is two line ends.
  auto parsed = parse("FPS 24\rRESOLUTION 64 48\r\nSAMPLES 4\n\rFPS fast\r");
  std::string text = parsed->messages();
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << text;
  EXPECT_EQ(parsed->program.width, 64);
  EXPECT_EQ(parsed->program.samples, 4);
  EXPECT_EQ(firstError(parsed->diagnostics)->loc.line, 5);
  EXPECT_EQ(firstError(parsed->diagnostics)->loc.col, 5);
  EXPECT_NE(text.find("test.hf:5:5: error: FPS"), std::string::npos) << text;
  EXPECT_NE(text.find("    FPS fast\n"), std::string::npos) << text;

  SourceManager sources;
  const SourceFile& file = sources.addText("t.hf", "a\rb\r\nc\n\rd");
  ASSERT_EQ(file.lineStarts.size(), 5u);
  EXPECT_EQ(sources.lineText({file.displayPath, 1, 1}), "a");
  EXPECT_EQ(sources.lineText({file.displayPath, 2, 1}), "b");
  EXPECT_EQ(sources.lineText({file.displayPath, 3, 1}), "c");
  EXPECT_EQ(sources.lineText({file.displayPath, 4, 1}), "");
  EXPECT_EQ(sources.lineText({file.displayPath, 5, 1}), "d");
}

// ---- Findings 2 and 7: what INCLUDE reads ----

TEST(ScriptInputInclude, OnlyFilesNamedHfAreRead) {
  TempDir dir;
  dir.write("secret.txt", "root:x:0:0:TOPSECRET:/root:/bin/bash\n");
  dir.write("part.HF", "FPS 30\n");
  fs::path script = dir.write("shot.hf", "FPS 24\nINCLUDE secret.txt\nINCLUDE part.HF\nINCLUDE /etc/passwd\n");
  SourceManager sources;
  Diagnostics diagnostics;
  Program program = loadScript(script, sources, diagnostics);
  std::string text = diagnostics.format(sources);
  EXPECT_EQ(diagnostics.errorCount(), 2) << text;
  EXPECT_EQ(text.find("TOPSECRET"), std::string::npos) << text;
  EXPECT_EQ(text.find("root:"), std::string::npos) << text;
  EXPECT_NE(text.find(":2:9: error: INCLUDE: cannot read '" + (dir.path() / "secret.txt").string() +
                      "': INCLUDE reads only script files, named *.hf"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(":4:9: error: INCLUDE: cannot read '/etc/passwd': INCLUDE reads only script files, named *.hf"), std::string::npos) << text;
  EXPECT_EQ(program.fps, 30);  // part.HF was read: the suffix is case-insensitive
}

TEST(ScriptInputInclude, NonRegularFilesAreRefusedWithoutBlocking) {
  TempDir dir;
  fs::path fifo = dir.path() / "pipe.hf";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_directory(dir.path() / "folder.hf");
  fs::path script = dir.write("shot.hf", "INCLUDE pipe.hf\nINCLUDE folder.hf\n");
  SourceManager sources;
  Diagnostics diagnostics;
  loadScript(script, sources, diagnostics);
  std::string text = diagnostics.format(sources);
  EXPECT_EQ(diagnostics.errorCount(), 2) << text;
  EXPECT_NE(text.find("shot.hf:1:9: error: INCLUDE: cannot read '" + fifo.string() + "': is not a regular file"), std::string::npos) << text;
  EXPECT_NE(text.find("shot.hf:2:9: error: INCLUDE: cannot read '" + (dir.path() / "folder.hf").string() + "': is a directory"), std::string::npos)
      << text;
  // The top-level script too.
  Diagnostics top;
  loadScript(fifo, sources, top);
  EXPECT_EQ(top.errorCount(), 1);
  EXPECT_NE(top.format(sources).find("cannot read script: is not a regular file"), std::string::npos) << top.format(sources);
}

TEST(ScriptInputInclude, AReadErrorIsAnErrorWithTheSystemsReason) {
  // /proc/self/mem is a regular file whose read at offset 0 fails with EIO.
  if (!fs::exists("/proc/self/mem")) GTEST_SKIP() << "no /proc";
  TempDir dir;
  fs::create_symlink("/proc/self/mem", dir.path() / "mem.hf");
  fs::path script = dir.write("shot.hf", "FPS 24\nINCLUDE mem.hf\n");
  SourceManager sources;
  Diagnostics diagnostics;
  loadScript(script, sources, diagnostics);
  std::string text = diagnostics.format(sources);
  ASSERT_EQ(diagnostics.errorCount(), 1) << text;
  EXPECT_NE(text.find("shot.hf:2:9: error: INCLUDE: cannot read '" + (dir.path() / "mem.hf").string() + "': input/output error"),
            std::string::npos)
      << text;
  Diagnostics top;
  loadScript(dir.path() / "mem.hf", sources, top);
  EXPECT_EQ(top.errorCount(), 1);
  EXPECT_NE(top.format(sources).find("cannot read script: input/output error"), std::string::npos) << top.format(sources);
}

TEST(ScriptInputInclude, TheShippedScriptsStillLoad) {
  int scripts = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(fs::path(HF_SOURCE_DIR) / "scripts")) {
    if (entry.path().extension() != ".hf") continue;
    SourceManager sources;
    Diagnostics diagnostics;
    loadScript(entry.path(), sources, diagnostics);
    EXPECT_FALSE(diagnostics.hasErrors()) << entry.path() << "\n" << diagnostics.format(sources);
    ++scripts;
  }
  EXPECT_GE(scripts, 10);
}

// ---- Finding 6: bounded work ----

TEST(ScriptInputLimits, IncludesAreCountedAcrossAllFiles) {
  // level0 includes level1 twice, level1 includes level2 twice, ...: 2 + 4 + ... + 2^12 = 8190
  // INCLUDE commands, each one nesting only 12 deep.
  TempDir dir;
  const int depth = 12;
  for (int level = 0; level < depth; ++level) {
    std::string next = "level" + std::to_string(level + 1) + ".hf";
    dir.write("level" + std::to_string(level) + ".hf", "INCLUDE " + next + "\nINCLUDE " + next + "\n");
  }
  dir.write("level" + std::to_string(depth) + ".hf", "");
  hf::ResourceLimits limits;
  limits.includes = 100;
  SourceManager sources;
  Diagnostics diagnostics;
  loadScript(dir.path() / "level0.hf", sources, diagnostics, limits);
  std::string text = diagnostics.format(sources);
  ASSERT_EQ(diagnostics.errorCount(), 1) << text;
  const Diagnostic* error = firstError(diagnostics);
  EXPECT_EQ(error->loc.col, 9) << text;
  EXPECT_NE(error->message.find("more than 100 INCLUDE commands"), std::string::npos) << text;
  EXPECT_NE(error->message.find("raise it with --limit includes=N"), std::string::npos) << text;
  // The work stopped there: 100 included files and the script itself were read.
  int loaded = 0;
  for (int level = 0; level <= depth; ++level) loaded += sources.find((dir.path() / ("level" + std::to_string(level) + ".hf")).string()) != nullptr;
  EXPECT_EQ(loaded, depth + 1);

  // Within the limit, every include is read.
  limits.includes = 8190;
  SourceManager enough;
  Diagnostics fine;
  loadScript(dir.path() / "level0.hf", enough, fine, limits);
  EXPECT_FALSE(fine.hasErrors()) << fine.format(enough);
}

TEST(ScriptInputLimits, TheDefaultIncludeLimitStopsAnIncludeBomb) {
  // 2^14 = 16384 includes of one empty file.
  TempDir dir;
  dir.write("bempty.hf", "");
  for (int level = 0; level < 14; ++level) {
    // Appending rather than "literal" + string: GCC 12 warns falsely on the latter (bug 105329).
    std::string next = "b";
    next += level == 13 ? std::string("empty") : std::to_string(level + 1);
    next += ".hf";
    std::string name = "b";
    name += std::to_string(level);
    name += ".hf";
    dir.write(name, "INCLUDE " + next + "\nINCLUDE " + next + "\n");
  }
  SourceManager sources;
  Diagnostics diagnostics;
  loadScript(dir.path() / "b0.hf", sources, diagnostics);
  EXPECT_EQ(diagnostics.errorCount(), 1) << diagnostics.format(sources);
  EXPECT_NE(diagnostics.format(sources).find("more than 10000 INCLUDE commands"), std::string::npos) << diagnostics.format(sources);
}

std::string defineWithParameters(std::size_t count) {
  std::string text = "DEFINE MANY";
  for (std::size_t i = 0; i < count; ++i) text += " $p" + std::to_string(i);
  text += "\n  SHOW";
  for (std::size_t i = count; i-- > 0;) text += " $P" + std::to_string(i);  // every parameter, in reverse
  text += " x$p0-$p1.y\nEND\nMANY";
  for (std::size_t i = 0; i < count; ++i) text += " a" + std::to_string(i);
  return text + "\n";
}

TEST(ScriptInputLimits, MacroParametersAreLimitedAtTheDefine) {
  SourceManager sources;
  const SourceFile& file = sources.addText("t.hf", defineWithParameters(300));
  Diagnostics diagnostics;
  std::vector<RawCommand> commands = parseCommands(file, sources, diagnostics, hf::ResourceLimits{});
  ASSERT_EQ(diagnostics.errorCount(), 1) << diagnostics.format(sources).substr(0, 2000);
  const Diagnostic* error = firstError(diagnostics);
  // At the first parameter beyond the limit, "$p256"; the body is not checked against a definition
  // that was refused.
  EXPECT_EQ(error->loc.line, 1);
  EXPECT_EQ(static_cast<std::size_t>(error->loc.col), file.text.find(" $p256 ") + 2);
  EXPECT_NE(error->message.find("DEFINE: MANY has 300 parameters, more than 256"), std::string::npos) << error->message;
  EXPECT_NE(error->message.find("raise it with --limit macro-parameters=N"), std::string::npos) << error->message;
  // MANY was not defined, so its call stays an (unknown) command for the resolver to report.
  ASSERT_EQ(commands.size(), 1u);
  EXPECT_EQ(commands[0].name.text, "MANY");
}

TEST(ScriptInputLimits, AMacroAtARaisedLimitExpandsInLinearTime) {
  // 100,000 parameters, each used once as a whole word and two inside a word. Before parameter names
  // were hashed this took 31.6 s; it must now take well under a second (not asserted: no timing).
  constexpr std::size_t kCount = 100'000;
  SourceManager sources;
  const SourceFile& file = sources.addText("t.hf", defineWithParameters(kCount));
  hf::ResourceLimits limits;
  limits.macroParameters = kCount;
  Diagnostics diagnostics;
  std::vector<RawCommand> commands = parseCommands(file, sources, diagnostics, limits);
  ASSERT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources).substr(0, 2000);
  ASSERT_EQ(commands.size(), 1u);
  ASSERT_EQ(commands[0].args.size(), kCount + 1);
  EXPECT_EQ(commands[0].args[0].text, "a99999");
  EXPECT_EQ(commands[0].args[kCount - 1].text, "a0");
  EXPECT_EQ(commands[0].args[kCount].text, "xa0-a1.y");
}

TEST(ScriptInputLimits, DefineBodiesCountTowardsTheCommandLimit) {
  // Bodies are held whole until the end of the parse; 500,001 body lines are refused at the last.
  std::string text = "DEFINE BIG\n";
  text.reserve(kMaxCommands * 4 + 32);
  for (std::size_t i = 0; i <= kMaxCommands; ++i) text += "FPS\n";
  text += "END\n";
  auto parsed = parse(text);
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << parsed->messages().substr(0, 2000);
  const Diagnostic* error = firstError(parsed->diagnostics);
  EXPECT_EQ(error->loc.line, static_cast<int>(kMaxCommands) + 2);
  // The 500,001st body line: the 500,000 before it were taken.
  EXPECT_EQ(error->message, "DEFINE bodies hold more than 500000 commands");
}

// A plain optimal-string-alignment distance, case-insensitive, to check the bounded one against.
std::size_t referenceDistance(std::string_view a, std::string_view b) {
  auto same = [](char x, char y) { return std::toupper(static_cast<unsigned char>(x)) == std::toupper(static_cast<unsigned char>(y)); };
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (same(a[i - 1], b[j - 1]) ? 0 : 1)});
      if (i > 1 && j > 1 && same(a[i - 1], b[j - 2]) && same(a[i - 2], b[j - 1])) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

TEST(ScriptInputLimits, BoundedEditDistanceMatchesTheFullOne) {
  std::mt19937 random(19);
  const std::string letters = "abAB";
  for (int trial = 0; trial < 4000; ++trial) {
    std::string a, b;
    for (std::size_t n = random() % 9; n-- > 0;) a += letters[random() % letters.size()];
    for (std::size_t n = random() % 9; n-- > 0;) b += letters[random() % letters.size()];
    const std::size_t limit = random() % 6;
    const std::size_t full = referenceDistance(a, b);
    ASSERT_EQ(boundedEditDistance(a, b, limit), std::min(full, limit + 1)) << "'" << a << "' '" << b << "' limit " << limit;
  }
  EXPECT_EQ(boundedEditDistance("LIHGT", "LIGHT", 1), 1u);
  EXPECT_EQ(boundedEditDistance("CAMRA", "camera", 1), 1u);
  EXPECT_EQ(boundedEditDistance("", "abc", 10), 3u);
  // Two 2 MB words one edit apart: a band of 7 cells per row, not 4 x 10^12 cells.
  std::string big(2u << 20, 'x');
  std::string other = big;
  other[1u << 20] = 'y';
  EXPECT_EQ(boundedEditDistance(big, other, 3), 1u);
  EXPECT_EQ(boundedEditDistance(big, big + "zzzz", 3), 4u);  // beyond the limit: limit + 1
}

TEST(ScriptInputLimits, NoSuggestionForAWordFarLongerThanEveryCandidate) {
  // "CAMERA" and 10 MB more: no candidate is within reach, so no "did you mean" (it used to say
  // CAMERA, after 70 s and 800 MB).
  std::string word = "CAMERA" + std::string(10u << 20, 'X');
  auto parsed = parse(word + " EYE 0 1 4\n");
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1);
  const Diagnostic* error = firstError(parsed->diagnostics);
  EXPECT_EQ(error->message.find("did you mean"), std::string::npos);
  EXPECT_EQ(error->message.rfind("unknown command 'CAMERAXXX", 0), 0u);
  // Ordinary misspellings keep their hints.
  expectError("CAMRA EYE 0 1 4\n", 1, 1, "did you mean 'CAMERA'?");
  expectError("LIHGT key SUN 0 -1 0\n", 1, 1, "did you mean 'LIGHT'?");
  const std::string_view candidates[] = {"INFLATION", "ROUNDING"};
  EXPECT_EQ(closestMatch("INFLATE", candidates), "INFLATION");
  EXPECT_EQ(closestMatch("inflation_of_the_left_hand_knuckles", candidates), "");
}

}  // namespace
