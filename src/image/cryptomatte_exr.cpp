// Cryptomatte's header attributes and manifest (cryptomatte_exr.h).
#include "image/cryptomatte_exr.h"

#include <cstdio>
#include <cstring>
#include <set>

namespace hf::image {

namespace {
std::string hex8(std::uint32_t value) {
  char text[9];
  std::snprintf(text, sizeof text, "%08x", value);
  return text;
}

// `text` as a JSON string, quotes included. UTF-8 passes through; control characters are escaped.
std::string jsonString(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (byte < 0x20) {
      char escaped[7];
      std::snprintf(escaped, sizeof escaped, "\\u%04x", byte);
      out += escaped;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

// The names of `layer` that an object entry gives.
void collectNames(render::CryptomatteLayer layer, const render::CryptomatteObjectNames& entry, std::set<std::string>& into) {
  switch (layer) {
    case render::CryptomatteLayer::Object: into.insert(entry.object); break;
    case render::CryptomatteLayer::Asset: into.insert(entry.asset); break;
    case render::CryptomatteLayer::Material:
      // Without a list the object's name is its material (CryptomatteObjectIds::material).
      if (entry.materials.empty()) into.insert(entry.object);
      into.insert(entry.materials.begin(), entry.materials.end());
      break;
  }
}
}  // namespace

std::string cryptomatteKey(std::string_view layerName) { return hex8(render::murmurHash3_32(layerName)).substr(0, 7); }

std::string cryptomatteManifest(render::CryptomatteLayer layer, std::span<const render::CryptomatteObjectNames> names) {
  std::set<std::string> sorted;
  for (const render::CryptomatteObjectNames& entry : names)
    if (!entry.object.empty()) collectNames(layer, entry, sorted);
  sorted.erase(std::string());
  std::string json = "{";
  for (const std::string& name : sorted) {
    if (json.size() > 1) json += ',';
    const float id = render::cryptomatteId(name);
    std::uint32_t bits;
    std::memcpy(&bits, &id, sizeof bits);
    json += jsonString(name) + ":\"" + hex8(bits) + "\"";
  }
  return json + "}";
}

std::vector<std::pair<std::string, std::string>> cryptomatteAttributes(std::span<const render::CryptomatteObjectNames> names) {
  std::vector<std::pair<std::string, std::string>> attributes;
  for (int layer = 0; layer < render::kCryptomatteLayers; ++layer) {
    const std::string layerName = render::kCryptomatteLayerNames[static_cast<std::size_t>(layer)];
    const std::string prefix = "cryptomatte/" + cryptomatteKey(layerName) + "/";
    attributes.emplace_back(prefix + "name", layerName);
    attributes.emplace_back(prefix + "hash", "MurmurHash3_32");
    attributes.emplace_back(prefix + "conversion", "uint32_to_float32");
    attributes.emplace_back(prefix + "manifest", cryptomatteManifest(static_cast<render::CryptomatteLayer>(layer), names));
  }
  return attributes;
}

}  // namespace hf::image
