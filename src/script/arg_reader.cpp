#include "script/arg_reader.h"

#include <charconv>
#include <cctype>
#include <cmath>

namespace hf::script {

const Token* ArgReader::word(std::string_view what) {
  if (!ok_) return nullptr;
  if (atEnd()) {
    fail(command_.endLoc, 1, keyword_ + ": missing " + std::string(what));
    return nullptr;
  }
  return &command_.args[next_++];
}

std::optional<std::string> ArgReader::choice(std::string_view what, std::span<const std::string_view> choices) {
  const Token* token = word(what);
  if (!token) return std::nullopt;
  std::string upper = toUpper(token->text);
  for (std::string_view c : choices)
    if (upper == c) return upper;
  std::string expected;
  for (std::size_t i = 0; i < choices.size(); ++i) expected += (i ? (i + 1 == choices.size() ? " or " : ", ") : "") + std::string(choices[i]);
  fail(token->loc, token->length,
       keyword_ + ": expected " + std::string(what) + " (" + expected + "), got '" + token->text + "'" +
           didYouMean(token->text, choices));
  return std::nullopt;
}

std::optional<double> ArgReader::number(std::string_view what) {
  const Token* token = word(what);
  if (!token) return std::nullopt;
  double value = 0;
  const char* begin = token->text.data();
  const char* end = begin + token->text.size();
  if (begin != end && *begin == '+') ++begin;  // from_chars refuses a leading '+'
  auto [ptr, ec] = std::from_chars(begin, end, value);
  if (token->quoted || ec == std::errc::invalid_argument || ptr != end || begin == end) {
    fail(token->loc, token->length, keyword_ + ": " + std::string(what) + " must be a number, got '" + token->text + "'");
    return std::nullopt;
  }
  if (ec == std::errc::result_out_of_range || !std::isfinite(value)) {
    fail(token->loc, token->length, keyword_ + ": " + std::string(what) + " must be a finite number, got '" + token->text + "'");
    return std::nullopt;
  }
  return value;
}

std::optional<double> ArgReader::number(std::string_view what, double lo, double hi) {
  std::size_t index = next_;
  std::optional<double> value = number(what);
  if (value && (*value < lo || *value > hi)) {
    const Token& token = command_.args[index];
    fail(token.loc, token.length, keyword_ + ": " + std::string(what) + " must be in [" + formatNumber(lo) + ", " + formatNumber(hi) + "], got " + token.text);
    return std::nullopt;
  }
  return value;
}

std::optional<int> ArgReader::integer(std::string_view what, int lo, int hi) {
  std::size_t index = next_;
  std::optional<double> value = number(what);
  if (!value) return std::nullopt;
  const Token& token = command_.args[index];
  if (*value != std::floor(*value)) {
    fail(token.loc, token.length, keyword_ + ": " + std::string(what) + " must be a whole number, got " + token.text);
    return std::nullopt;
  }
  if (*value < lo || *value > hi) {
    fail(token.loc, token.length, keyword_ + ": " + std::string(what) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + token.text);
    return std::nullopt;
  }
  return static_cast<int>(*value);
}

// Coordinates are limited to +-1e6 (a thousand kilometres): a float holds them, their squares
// do not overflow, and no scene needs more.
std::optional<Vec3f> ArgReader::vec3(std::string_view what) {
  std::optional<double> x = number(std::string(what) + " x", -kMaxCoordinate, kMaxCoordinate);
  std::optional<double> y = number(std::string(what) + " y", -kMaxCoordinate, kMaxCoordinate);
  std::optional<double> z = number(std::string(what) + " z", -kMaxCoordinate, kMaxCoordinate);
  if (!x || !y || !z) return std::nullopt;
  return Vec3f(static_cast<float>(*x), static_cast<float>(*y), static_cast<float>(*z));
}

std::optional<Color3f> ArgReader::color(std::string_view what) {
  std::optional<double> r = number(std::string(what) + " red", 0, 1e6);
  std::optional<double> g = number(std::string(what) + " green", 0, 1e6);
  std::optional<double> b = number(std::string(what) + " blue", 0, 1e6);
  if (!r || !g || !b) return std::nullopt;
  return Color3f(static_cast<float>(*r), static_cast<float>(*g), static_cast<float>(*b));
}

void ArgReader::expectEnd() {
  if (!ok_ || atEnd()) return;
  const Token& extra = command_.args[next_];
  fail(extra.loc, extra.length, keyword_ + ": unexpected extra argument '" + extra.text + "'");
}

void ArgReader::fail(const FileLoc& loc, int length, std::string message) {
  if (!ok_) return;
  diagnostics_.error(loc, length, std::move(message));
  noteExpansion(command_, diagnostics_);
  ok_ = false;
}

std::string ArgReader::formatNumber(double value) {
  char buffer[32];
  auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, ec == std::errc() ? ptr : buffer);
}

std::optional<KeyLoop> readKeyLoop(ArgReader& args) {
  std::optional<int> key1 = args.integer("key1", 0, kMaxKey);
  const Token* key2Token = args.peek();
  std::optional<int> key2 = args.integer("key2", 0, kMaxKey);
  const Token* stepToken = args.peek();
  std::optional<int> step = args.integer("step", 1, kMaxKey);
  if (!key1 || !key2 || !step) return std::nullopt;
  if (*key2 < *key1) {
    args.fail(key2Token->loc, key2Token->length, args.keyword() + ": key2 (" + std::to_string(*key2) + ") is before key1 (" + std::to_string(*key1) + ")");
    return std::nullopt;
  }
  if ((*key2 - *key1) / *step + 1 > kMaxKeysPerCommand) {
    args.fail(stepToken->loc, stepToken->length, args.keyword() + ": the loop makes more than " + std::to_string(kMaxKeysPerCommand) + " keys");
    return std::nullopt;
  }
  return KeyLoop{*key1, *key2, *step};
}

std::optional<Side> readSide(ArgReader& args) {
  std::optional<int> s = args.pick("side", kSideNames);
  if (!s) return std::nullopt;
  return static_cast<Side>(*s);
}

std::optional<Finger> readFinger(ArgReader& args) {
  std::optional<int> f = args.pick("finger", kFingerNames);
  if (!f) return std::nullopt;
  return static_cast<Finger>(*f);
}

std::optional<JointKind> readKnuckle(ArgReader& args, bool allowFirst) {
  static constexpr std::array<std::string_view, 2> kLater = {"KNUCKLES2", "KNUCKLES3"};
  static constexpr std::array<std::string_view, 3> kAll = {"KNUCKLES1", "KNUCKLES2", "KNUCKLES3"};
  std::optional<int> k = allowFirst ? args.pick("knuckle", kAll) : args.pick("knuckle", kLater);
  if (!k) return std::nullopt;
  return static_cast<JointKind>(static_cast<int>(allowFirst ? JointKind::Knuckle1 : JointKind::Knuckle2) + *k);
}

std::string toLowerWord(std::string word) {
  for (char& c : word) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return word;
}

}  // namespace hf::script
