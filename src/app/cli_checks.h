// The command line's own checks, on top of CLI11's: finite numbers, explicitly empty values and
// mistyped subcommands. Header-only (CLI11 is), for main.cpp and its tests.
#pragma once

#include "script/diagnostics.h"

#include <CLI/CLI.hpp>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace hf::app::cli {

// CLI11's Range and NonNegativeNumber let NaN through (every comparison with it is false), and
// a float option takes 1e39 as infinity: every floating-point option gets this check first.
template <class T>
inline CLI::Validator finiteNumber() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        const double value = std::strtod(begin, &end);
        if (end == begin) return {};  // not a number at all: CLI11's conversion says so
        if (!std::isfinite(value) || std::abs(value) > static_cast<double>(std::numeric_limits<T>::max()))
          return "must be a finite number, got '" + text + "'";
        return {};
      },
      "FINITE", "FINITE");
}

// A word from the command line, safe to print: control characters as \xNN, at most 64 bytes.
inline std::string printable(std::string_view word) {
  std::string out;
  for (std::size_t i = 0; i < word.size() && i < 64; ++i) {
    const auto c = static_cast<unsigned char>(word[i]);
    if (c < 0x20 || c == 0x7f) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", c);
      out += escaped;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (word.size() > 64) out += "...";
  return out;
}

// The command words of `argv` (up to the first option or argument of a command without
// subcommands) must each name a subcommand: "unknown command 'rendr'; did you mean 'render'?"
// instead of CLI11's "A subcommand is required".
inline std::optional<std::string> unknownCommand(CLI::App& cli, int argc, char** argv) {
  CLI::App* app = &cli;
  std::string chain;
  for (int i = 1; i < argc; ++i) {
    const std::string_view word = argv[i];
    if (!word.empty() && word.front() == '-') return std::nullopt;  // an option: CLI11's to judge
    const std::vector<CLI::App*> commands = app->get_subcommands([](CLI::App*) { return true; });
    if (commands.empty()) return std::nullopt;  // a command's own argument
    CLI::App* next = nullptr;
    std::vector<std::string> names;
    for (CLI::App* command : commands) {
      names.push_back(command->get_name());
      if (command->get_name() == word) next = command;
    }
    if (!next) {
      std::vector<std::string_view> candidates(names.begin(), names.end());
      const std::string closest = word.size() <= 64 ? hf::script::closestMatch(word, candidates) : std::string();
      std::string message = "unknown command '" + chain + printable(word) + "'";
      if (!closest.empty()) {
        std::string lowerClosest = closest;
        for (char& c : lowerClosest) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        message += "; did you mean '" + chain + lowerClosest + "'?";
      }
      message += " (commands:";
      for (std::size_t n = 0; n < names.size(); ++n) message += (n ? ", " : " ") + names[n];
      return message + ")";
    }
    chain += std::string(word) + " ";
    app = next;
  }
  return std::nullopt;
}

// An option given an empty value (`-o ''`, `--frames=`) would otherwise read as not given at
// all and silently fall back to its default: a bad command line instead.
inline std::optional<std::string> emptyValue(const CLI::App& app, const std::string& chain) {
  for (const CLI::Option* option : app.get_options()) {
    if (option->count() == 0 || option->get_type_size_max() == 0 || option->get_name() == "render-args") continue;
    for (const std::string& result : option->results())
      if (result.empty()) {
        std::string name = option->get_name();
        if (name.rfind('-', 0) != 0) name = "the " + name + " argument";
        return chain + ": " + name + ": an empty value (leave the option out for its default)";
      }
  }
  for (const CLI::App* command : app.get_subcommands())
    if (std::optional<std::string> found = emptyValue(*command, chain + " " + command->get_name())) return found;
  return std::nullopt;
}

}  // namespace hf::app::cli
