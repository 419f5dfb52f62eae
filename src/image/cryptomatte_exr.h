// Cryptomatte's EXR header (Psyop's specification 1.2): per layer the attributes
// cryptomatte/<key>/name, hash, conversion and manifest, where <key> is the first 7 hex digits of
// the MurmurHash3 of the layer's name. The pixels (CryptoObject00.R ...) are ordinary float
// channels of the frame (render/cryptomatte.h); these are stored with them as string attributes
// (FrameInfo::extra).
#pragma once

#include "render/cryptomatte.h"

#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace hf::image {

// "d593dd7" for "CryptoObject": the first 7 of the 8 lower-case hex digits of its MurmurHash3.
std::string cryptomatteKey(std::string_view layerName);

// The layer's manifest: a JSON object from every name the layer has in `names` (each once, sorted
// by name; an empty name is skipped) to the 8 lower-case hex digits of its id's float bits, e.g.
// {"APPLE":"5d3a7c41","RIGHT.SKIN":"1fa2..."}. Names are UTF-8, escaped as JSON strings.
std::string cryptomatteManifest(render::CryptomatteLayer layer, std::span<const render::CryptomatteObjectNames> names);

// The 12 attributes of the three layers (name, hash = "MurmurHash3_32", conversion =
// "uint32_to_float32", manifest), for FrameInfo::extra.
std::vector<std::pair<std::string, std::string>> cryptomatteAttributes(std::span<const render::CryptomatteObjectNames> names);

}  // namespace hf::image
