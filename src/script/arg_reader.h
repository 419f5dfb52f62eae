// Reading one command's arguments, for the resolver's handlers (resolver.h). Internal to the script
// stage: nothing outside src/script includes it.
#pragma once

#include "core/math.h"
#include "script/diagnostics.h"
#include "script/joints.h"
#include "script/parser.h"

#include <algorithm>
#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace hf::script {

// Bounds of the numbers a script may write.
inline constexpr int kMaxKey = 1'000'000;       // keyframe numbers are 0..kMaxKey
inline constexpr int kMaxKeysPerCommand = 100'000;
inline constexpr double kMaxCoordinate = 1e6;  // metres, for positions, directions and camera values
inline constexpr double kMaxTime = 1e6;        // seconds: with FPS <= 1000 every frame number fits an int

// Reads one command's arguments in order. The first problem is reported and the reader goes
// "bad": later reads return nothing, so one mistake gives one message, not a cascade.
class ArgReader {
 public:
  ArgReader(const RawCommand& command, Diagnostics& diagnostics)
      : command_(command), diagnostics_(diagnostics), keyword_(toUpper(command.name.text)) {}

  bool ok() const { return ok_; }
  bool atEnd() const { return next_ >= command_.args.size(); }
  std::size_t remaining() const { return command_.args.size() - std::min(next_, command_.args.size()); }
  const std::string& keyword() const { return keyword_; }
  const RawCommand& command() const { return command_; }

  // The next word, or nullptr (reported as missing `what`).
  const Token* word(std::string_view what);
  // Upper-case text of the next word if it is one of `choices` (an error with a hint otherwise).
  std::optional<std::string> choice(std::string_view what, std::span<const std::string_view> choices);
  // A finite number.
  std::optional<double> number(std::string_view what);
  // A number within [lo, hi].
  std::optional<double> number(std::string_view what, double lo, double hi);
  // A whole number within [lo, hi].
  std::optional<int> integer(std::string_view what, int lo, int hi);
  // Three numbers "what x", "what y", "what z", each within +-kMaxCoordinate.
  std::optional<Vec3f> vec3(std::string_view what);
  // Three numbers "what red", "what green", "what blue", each within [0, 1e6].
  std::optional<Color3f> color(std::string_view what);

  // The upper-case next word, without consuming it, or "" at the end.
  std::string peekUpper() const { return atEnd() ? std::string() : toUpper(command_.args[next_].text); }
  const Token* peek() const { return atEnd() ? nullptr : &command_.args[next_]; }

  // Reports any words left over.
  void expectEnd();

  // Reports an error (the first one only, with the command's expansion notes) and makes the
  // reader bad.
  void fail(const FileLoc& loc, int length, std::string message);

  // A keyword from a fixed list, returned as its index.
  template <std::size_t N>
  std::optional<int> pick(std::string_view what, const std::array<std::string_view, N>& words) {
    std::optional<std::string> word = choice(what, std::span<const std::string_view>(words.data(), N));
    if (!word) return std::nullopt;
    return static_cast<int>(std::find(words.begin(), words.end(), *word) - words.begin());
  }

  // The shortest text that reads back as `value` ("0.25", "1e+06").
  static std::string formatNumber(double value);

 private:
  const RawCommand& command_;
  Diagnostics& diagnostics_;
  std::string keyword_;
  std::size_t next_ = 0;
  bool ok_ = true;
};

// <key1> <key2> <step>: the keyframe numbers key1, key1+step, ..., up to key2 (DESIGN 3.1). Kept
// as the loop, not its keys: a command's keys are counted against the limits before any is made.
struct KeyLoop {
  int first = 0, last = 0, step = 1;
  std::size_t count() const { return static_cast<std::size_t>((last - first) / step) + 1; }
};
std::optional<KeyLoop> readKeyLoop(ArgReader& args);

// The words that name joints: LEFT|RIGHT; THUMB..PINKY; KNUCKLES2|KNUCKLES3, or with `allowFirst`
// KNUCKLES1|KNUCKLES2|KNUCKLES3.
std::optional<Side> readSide(ArgReader& args);
std::optional<Finger> readFinger(ArgReader& args);
std::optional<JointKind> readKnuckle(ArgReader& args, bool allowFirst);

// `word` in lower case (ASCII), for messages that name a keyword ("tension", "skin").
std::string toLowerWord(std::string word);

}  // namespace hf::script
