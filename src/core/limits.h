// Resource limits: the most a script and its assets may ask of the machine.
//
// Every limit is checked before the work it bounds starts (a located error, not an allocation
// failure half-way), and every default is far beyond what a real production uses: a 4K frame with
// every AOV at 1024 samples, a 16K x 8K environment map, a million keys. A shot that truly needs
// more raises one with the command line's `--limit NAME=VALUE` (docs/language.md, "Limits").
#pragma once

#include <array>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>

namespace hf {

struct ResourceLimits {
  // Script (parser and resolver).
  std::uint64_t includes = 10'000;                 // INCLUDE commands read in one script, all files together
  std::uint64_t macroParameters = 256;             // parameters of one DEFINE
  std::uint64_t keys = 10'000'000;                 // keys written by all commands, overridden ones included
  std::uint64_t objects = 1'024;                   // OBJECT commands
  std::uint64_t lights = 1'024;                    // LIGHT commands
  // Frames: width x height x samples per pixel (4K at 1024 spp is 9.1e9), and the estimated bytes
  // a frame holds while it renders (its film, every AOV, the output buffers).
  std::uint64_t samplesPerFrame = 20'000'000'000;
  std::uint64_t frameMemory = 8ull << 30;          // bytes
  // Assets (glTF, GLB, textures, environment maps).
  std::uint64_t imagePixels = 1ull << 27;          // decoded pixels of one image (16384 x 8192), read from its header
  std::uint64_t assetBytes = 2ull << 30;           // one asset file, glTF buffer or image file
  std::uint64_t dataUriBytes = 64ull << 20;        // one base64 `data:` URI inside a glTF, decoded
};

// One limit's command-line name, its member and what it bounds (for --limit, errors and --help).
struct ResourceLimitInfo {
  std::string_view name;
  std::uint64_t ResourceLimits::*member;
  std::string_view what;
};

inline constexpr std::array<ResourceLimitInfo, 10> kResourceLimits{{
    {"includes", &ResourceLimits::includes, "INCLUDE commands read in one script"},
    {"macro-parameters", &ResourceLimits::macroParameters, "parameters of one DEFINE"},
    {"keys", &ResourceLimits::keys, "keys written by all commands, overridden ones included"},
    {"objects", &ResourceLimits::objects, "OBJECT commands"},
    {"lights", &ResourceLimits::lights, "LIGHT commands"},
    {"samples-per-frame", &ResourceLimits::samplesPerFrame, "width x height x samples per pixel"},
    {"frame-memory", &ResourceLimits::frameMemory, "estimated bytes of one frame while it renders"},
    {"image-pixels", &ResourceLimits::imagePixels, "pixels of one decoded image (from its header)"},
    {"asset-bytes", &ResourceLimits::assetBytes, "bytes of one asset file, glTF buffer or image"},
    {"data-uri-bytes", &ResourceLimits::dataUriBytes, "decoded bytes of one glTF data: URI"},
}};

// Applies "NAME=VALUE" (VALUE a whole number, optionally with k, M, G, T (x1000) or KiB, MiB, GiB,
// TiB (x1024)) to `limits`. False, with `error` set, for an unknown name or a bad value; a value of
// 0 is refused (a limit of nothing would only make every script fail).
inline bool setResourceLimit(ResourceLimits& limits, std::string_view assignment, std::string* error) {
  const std::size_t equals = assignment.find('=');
  const std::string_view name = assignment.substr(0, equals);
  const ResourceLimitInfo* info = nullptr;
  for (const ResourceLimitInfo& candidate : kResourceLimits)
    if (candidate.name == name) info = &candidate;
  if (!info) {
    std::string names;
    for (const ResourceLimitInfo& candidate : kResourceLimits) names += (names.empty() ? "" : ", ") + std::string(candidate.name);
    *error = "unknown limit '" + std::string(name) + "' (limits: " + names + ")";
    return false;
  }
  if (equals == std::string_view::npos) {
    *error = "--limit needs NAME=VALUE, e.g. " + std::string(info->name) + "=2G";
    return false;
  }
  const std::string_view text = assignment.substr(equals + 1);
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  const std::string_view suffix(end, static_cast<std::size_t>(text.data() + text.size() - end));
  static constexpr std::pair<std::string_view, std::uint64_t> kSuffixes[] = {
      {"", 1},           {"k", 1000},         {"K", 1000},           {"M", 1'000'000},        {"G", 1'000'000'000},
      {"T", 1'000'000'000'000}, {"KiB", 1ull << 10}, {"MiB", 1ull << 20}, {"GiB", 1ull << 30}, {"TiB", 1ull << 40}};
  std::uint64_t scale = 0;
  for (const auto& [word, factor] : kSuffixes)
    if (suffix == word) scale = factor;
  if (ec != std::errc() || end == text.data() || scale == 0 || value == 0 || value > UINT64_MAX / scale) {
    *error = "--limit " + std::string(info->name) + ": '" + std::string(text) +
             "' is not a positive whole number (with an optional k, M, G, T, KiB, MiB, GiB or TiB)";
    return false;
  }
  limits.*(info->member) = value * scale;
  return true;
}

// The text every limit error ends with: how to raise it.
inline std::string raiseLimitHint(std::string_view name, std::uint64_t current) {
  return "the limit is " + std::to_string(current) + "; raise it with --limit " + std::string(name) + "=N";
}

}  // namespace hf
