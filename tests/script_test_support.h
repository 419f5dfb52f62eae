// Helpers shared by the script-stage tests: resolve a script from text, expect one located error.
#pragma once

#include "script/parser.h"
#include "script/resolve.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>

namespace hf::script::testing {

struct Parsed {
  SourceManager sources;
  Diagnostics diagnostics;
  Program program;
  std::string messages() const { return diagnostics.format(sources); }
  int warnings() const { return diagnostics.warningCount(); }
};

// Resolves `text` as if it were the file "test.hf" in the current directory (no INCLUDE).
inline std::unique_ptr<Parsed> parse(const std::string& text) {
  auto parsed = std::make_unique<Parsed>();
  const SourceFile& file = parsed->sources.addText("test.hf", text);
  parsed->program = resolveCommands(parseCommands(file, parsed->diagnostics), "test.hf", parsed->diagnostics);
  return parsed;
}

// The script must give exactly one error, at line:col, whose message contains `fragment`.
inline void expectError(const std::string& text, int line, int col, const std::string& fragment) {
  auto parsed = parse(text);
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << "script:\n" << text << "\ngot:\n" << parsed->messages();
  const Diagnostic* error = nullptr;
  for (const Diagnostic& d : parsed->diagnostics.all())
    if (d.severity == Severity::Error) error = &d;
  EXPECT_EQ(error->loc.line, line) << parsed->messages();
  EXPECT_EQ(error->loc.col, col) << parsed->messages();
  EXPECT_NE(error->message.find(fragment), std::string::npos) << "wanted '" << fragment << "' in: " << error->message;
}

// The value a track has at a key number, NaN when it has no such key.
inline double keyValue(const Program& program, const std::string& track, int key) {
  const Track* t = program.findTrack(track);
  if (!t) return NAN;
  for (const ScalarKey& k : t->keys)
    if (k.key == key) return k.value;
  return NAN;
}

}  // namespace hf::script::testing
