// Cryptomatte (`render --aov crypto`), checked by a decoder written here from Psyop's specification
// (1.2): its own MurmurHash3_x86_32 and uint32_to_float32 conversion, the EXR read with OpenImageIO,
// the layers found through their cryptomatte/<key>/name attributes and the manifests parsed as
// JSON. Nothing of the encoder (render/cryptomatte.h, image/cryptomatte_exr.h) is used to decode;
// the encoder's own functions are tested at the end against the specification's examples.
#include "app/commands.h"
#include "cli_test_support.h"
#include "render/cryptomatte.h"
#include "render/renderer.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

using hf::test::Captured;
using hf::test::TempDir;

// --- The decoder, from the specification alone. ---

std::uint32_t rotl(std::uint32_t x, int r) { return (x << r) | (x >> (32 - r)); }

// MurmurHash3_x86_32, seed 0, as in the reference implementation.
std::uint32_t referenceMurmur3(const std::string& text) {
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(text.data());
  const std::size_t n = text.size();
  std::uint32_t h = 0;
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    std::uint32_t k = bytes[i] | bytes[i + 1] << 8 | bytes[i + 2] << 16 | static_cast<std::uint32_t>(bytes[i + 3]) << 24;
    k = rotl(k * 0xcc9e2d51u, 15) * 0x1b873593u;
    h = rotl(h ^ k, 13) * 5 + 0xe6546b64u;
  }
  std::uint32_t k = 0;
  for (std::size_t t = n - i; t > 0; --t) k = k << 8 | bytes[i + t - 1];  // the tail, little-endian
  if (n - i) h ^= rotl(k * 0xcc9e2d51u, 15) * 0x1b873593u;
  h ^= static_cast<std::uint32_t>(n);
  h = (h ^ (h >> 16)) * 0x85ebca6bu;
  h = (h ^ (h >> 13)) * 0xc2b2ae35u;
  return h ^ (h >> 16);
}

// The specification's hash_to_float.
float hashToFloat(std::uint32_t hash) {
  std::uint32_t mantissa = hash & ((1u << 23) - 1);
  std::uint32_t exponent = (hash >> 23) & 0xffu;
  exponent = std::min(std::max(exponent, 1u), 254u) << 23;
  std::uint32_t bits = (hash & 0x80000000u) | exponent | mantissa;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

std::uint32_t floatBits(float f) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  return bits;
}

struct DecodedLayer {
  std::string key;                        // the 7 hex digits of its attributes
  std::string hash, conversion;
  std::map<std::string, float> manifest;  // name -> id, the hex decoded into a float's bits
  int groups = 0;                         // <name>00, <name>01, ...: 2 ranks each
};

struct DecodedFile {
  int width = 0, height = 0;
  std::map<std::string, std::vector<float>> channels;  // every channel, one plane each
  std::map<std::string, std::string> channelTypes;
  std::map<std::string, DecodedLayer> layers;          // by layer name

  float at(const std::string& channel, int pixel) const { return channels.at(channel)[static_cast<std::size_t>(pixel)]; }

  // The matte of `id` in `layer`: per pixel, the coverage of the ranks whose id is `id`.
  std::vector<float> matte(const std::string& layer, float id) const {
    std::vector<float> out(static_cast<std::size_t>(width * height), 0.0f);
    for (int group = 0; group < layers.at(layer).groups; ++group) {
      char prefix[64];
      std::snprintf(prefix, sizeof prefix, "%s%02d.", layer.c_str(), group);
      for (const char* pair : {"RG", "BA"})
        for (int p = 0; p < width * height; ++p)
          if (floatBits(at(prefix + std::string(1, pair[0]), p)) == floatBits(id)) out[p] += at(prefix + std::string(1, pair[1]), p);
    }
    return out;
  }
  // Per pixel, the coverages of every rank of `layer`, in rank order.
  std::vector<float> coverages(const std::string& layer, int pixel) const {
    std::vector<float> out;
    for (int group = 0; group < layers.at(layer).groups; ++group) {
      char prefix[64];
      std::snprintf(prefix, sizeof prefix, "%s%02d.", layer.c_str(), group);
      out.push_back(at(prefix + std::string("G"), pixel));
      out.push_back(at(prefix + std::string("A"), pixel));
    }
    return out;
  }
};

DecodedFile decode(const fs::path& path) {
  DecodedFile file;
  auto input = OIIO::ImageInput::open(path.string());
  EXPECT_TRUE(input) << OIIO::geterror();
  if (!input) return file;
  const OIIO::ImageSpec& spec = input->spec();
  file.width = spec.width;
  file.height = spec.height;
  std::vector<float> pixels(static_cast<std::size_t>(spec.width) * spec.height * spec.nchannels);
  EXPECT_TRUE(input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()));
  for (int c = 0; c < spec.nchannels; ++c) {
    std::vector<float>& plane = file.channels[spec.channelnames[c]];
    for (int p = 0; p < spec.width * spec.height; ++p) plane.push_back(pixels[static_cast<std::size_t>(p) * spec.nchannels + c]);
    file.channelTypes[spec.channelnames[c]] = spec.channelformat(c).c_str();
  }
  // Layers: every cryptomatte/<key>/name attribute.
  for (const OIIO::ParamValue& attribute : spec.extra_attribs) {
    const std::string name = attribute.name().string();
    if (name.rfind("cryptomatte/", 0) != 0 || name.size() < 17 || name.substr(name.size() - 5) != "/name") continue;
    const std::string key = name.substr(12, name.size() - 17);
    const std::string layerName = spec.get_string_attribute(name);
    DecodedLayer& layer = file.layers[layerName];
    layer.key = key;
    layer.hash = spec.get_string_attribute("cryptomatte/" + key + "/hash");
    layer.conversion = spec.get_string_attribute("cryptomatte/" + key + "/conversion");
    const nlohmann::json manifest = nlohmann::json::parse(spec.get_string_attribute("cryptomatte/" + key + "/manifest"));
    for (const auto& [entry, hex] : manifest.items()) {
      std::uint32_t bits = static_cast<std::uint32_t>(std::stoul(hex.get<std::string>(), nullptr, 16));
      float id;
      std::memcpy(&id, &bits, 4);
      layer.manifest[entry] = id;
    }
    char group[64];
    for (;; ++layer.groups) {
      std::snprintf(group, sizeof group, "%s%02d.R", layerName.c_str(), layer.groups);
      if (!file.channels.count(group)) break;
    }
  }
  return file;
}

// --- Scenes. ---

// Two scenes of three thin bars at three depths (BARA in front), 40x40 pixels of 2.6 cm at the bars.
const char* kBarsHeader =
    "RESOLUTION 40 40\n"
    "SAMPLES 16\n"
    "BACKGROUND 0.2 0.3 0.4\n"
    "CAMERA EYE 0 0 3\n"
    "CAMERA LOOKAT 0 0 0\n"
    "CAMERA FOV 20\n";
// A star: bars 3 cm wide crossing near the centre, the front ones hiding the others there.
const char* kBarA = "OBJECT BARA BOX 1.2 0.03 0.03 AT 0 0 0.2\n";
const char* kBarB = "OBJECT BARB BOX 1.2 0.03 0.03 AT 0 0.01 0 ROTATE 0 0 60\n";
const char* kBarC = "OBJECT BARC BOX 1.2 0.03 0.03 AT 0.01 0 -0.2 ROTATE 0 0 120\n";
// A row: parallel bars 4 mm wide, 4 mm apart, all inside one row of pixels and none in front of
// another, so that the row's pixels hold the three ids and the background.
const char* kRowA = "OBJECT BARA BOX 1.2 0.004 0.004 AT 0 -0.005 0.2\n";
const char* kRowB = "OBJECT BARB BOX 1.2 0.004 0.004 AT 0 -0.013 0\n";
const char* kRowC = "OBJECT BARC BOX 1.2 0.004 0.004 AT 0 -0.021 -0.2\n";

// Renders `script` (written into `dir` as `name`.hf) to `name`.0001.exr with `aovs`; its path.
fs::path renderExr(const TempDir& dir, const std::string& name, const std::string& script, const std::string& aovs, int threads = 0) {
  hf::app::RenderOptions options;
  options.script = dir.write(name + ".hf", script).string();
  options.output = (dir.path() / (name + ".####.exr")).string();
  options.frames = "1";
  options.aovs = aovs;
  options.threads = threads;
  options.quiet = true;
  const Captured result = hf::test::render(options);
  EXPECT_EQ(result.status, hf::app::kExitOk) << result.err;
  return dir.path() / (name + ".0001.exr");
}

}  // namespace

TEST(Cryptomatte, LayersAttributesAndManifestFollowTheSpecification) {
  TempDir dir;
  const DecodedFile file = decode(renderExr(dir, "bars", std::string(kBarsHeader) + kBarA + kBarB + kBarC, "crypto"));
  ASSERT_EQ(file.layers.size(), 3u);
  for (const char* name : {"CryptoObject", "CryptoMaterial", "CryptoAsset"}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(file.layers.count(name));
    const DecodedLayer& layer = file.layers.at(name);
    char hex[9];
    std::snprintf(hex, sizeof hex, "%08x", referenceMurmur3(name));
    EXPECT_EQ(layer.key, std::string(hex).substr(0, 7));
    EXPECT_EQ(layer.hash, "MurmurHash3_32");
    EXPECT_EQ(layer.conversion, "uint32_to_float32");
    EXPECT_EQ(layer.groups, 3);  // 6 ranks
    for (int group = 0; group < 3; ++group)
      for (const char* c : {"R", "G", "B", "A"}) EXPECT_EQ(file.channelTypes.at(std::string(name) + "0" + std::to_string(group) + "." + c), "float");
    // Primitives: each object its own material and asset, named after it.
    ASSERT_EQ(layer.manifest.size(), 3u);
    for (const char* object : {"BARA", "BARB", "BARC"}) {
      ASSERT_TRUE(layer.manifest.count(object)) << object;
      EXPECT_EQ(floatBits(layer.manifest.at(object)), floatBits(hashToFloat(referenceMurmur3(object)))) << object;
    }
  }
}

// Per pixel, per layer: ranked coverages summing to the alpha; used ranks with manifest ids.
// Returns how many pixels hold three object ids.
int checkCoverages(const DecodedFile& file) {
  int threeIds = 0;
  for (int p = 0; p < file.width * file.height; ++p) {
    const float alpha = file.at("A", p);
    for (const auto& [name, layer] : file.layers) {
      const std::vector<float> coverage = file.coverages(name, p);
      float sum = 0;
      for (std::size_t r = 0; r < coverage.size(); ++r) {
        sum += coverage[r];
        if (r > 0) {
          EXPECT_GE(coverage[r - 1], coverage[r]) << name << " pixel " << p;  // ranked, most covered first
        }
      }
      EXPECT_NEAR(sum, alpha, 1e-3) << name << " pixel " << p;
    }
    threeIds += file.coverages("CryptoObject", p)[2] > 0;
    // An unused rank is id 0, coverage 0; a used one has a manifest id.
    for (int group = 0; group < 3; ++group)
      for (const char* pair : {"RG", "BA"}) {
        const std::string prefix = "CryptoObject0" + std::to_string(group) + ".";
        const float id = file.at(prefix + pair[0], p), coverage = file.at(prefix + pair[1], p);
        if (coverage == 0) {
          EXPECT_EQ(id, 0.0f);
          continue;
        }
        bool known = false;
        for (const auto& [object, manifestId] : file.layers.at("CryptoObject").manifest) known = known || floatBits(id) == floatBits(manifestId);
        EXPECT_TRUE(known) << "pixel " << p;
      }
  }
  return threeIds;
}

TEST(Cryptomatte, CoveragesSumToAlphaAndThreeIdsShareAPixel) {
  TempDir dir;
  const DecodedFile star = decode(renderExr(dir, "star", std::string(kBarsHeader) + kBarA + kBarB + kBarC, "crypto"));
  ASSERT_EQ(star.layers.size(), 3u);
  EXPECT_GE(checkCoverages(star), 1);  // where the bars cross
  const DecodedFile row = decode(renderExr(dir, "row", std::string(kBarsHeader) + kRowA + kRowB + kRowC, "crypto"));
  ASSERT_EQ(row.layers.size(), 3u);
  EXPECT_GE(checkCoverages(row), 30);  // the row of 40 pixels but its ends
  int partial = 0;
  for (int p = 0; p < row.width * row.height; ++p) partial += row.at("A", p) > 0 && row.at("A", p) < 1;
  EXPECT_GE(partial, 30);  // the bars cover part of each pixel: the background is not counted
}

struct AloneCase {
  const char* name;
  const char* object;
  bool inFront;  // nothing hides it: its matte is its coverage alone
};

// Each object's CryptoObject matte in `all` against the alpha of `object` rendered by itself.
void checkMattesAgainstAlone(const TempDir& dir, const DecodedFile& all, std::initializer_list<AloneCase> cases) {
  for (const AloneCase& c : cases) {
    SCOPED_TRACE(c.name);
    const DecodedFile alone = decode(renderExr(dir, c.name, std::string(kBarsHeader) + c.object, "none"));
    const std::vector<float> matte = all.matte("CryptoObject", all.layers.at("CryptoObject").manifest.at(c.name));
    // The same object in every layer here: its material and asset mattes are the same.
    EXPECT_EQ(matte, all.matte("CryptoMaterial", all.layers.at("CryptoMaterial").manifest.at(c.name)));
    EXPECT_EQ(matte, all.matte("CryptoAsset", all.layers.at("CryptoAsset").manifest.at(c.name)));
    float covered = 0;
    for (int p = 0; p < all.width * all.height; ++p) {
      covered += matte[p];
      if (c.inFront) {
        EXPECT_NEAR(matte[p], alone.at("A", p), 1e-6) << "pixel " << p;
      } else {
        EXPECT_LE(matte[p], alone.at("A", p) + 1e-6) << "pixel " << p;  // the bars in front hide some of it
      }
    }
    EXPECT_GT(covered, 3.0f);  // in pixels: a row of 4 mm bars covers about 5
  }
}

TEST(Cryptomatte, ExtractedMatteEqualsTheObjectRenderedAlone) {
  TempDir dir;
  const DecodedFile row = decode(renderExr(dir, "row", std::string(kBarsHeader) + kRowA + kRowB + kRowC, "crypto"));
  ASSERT_EQ(row.layers.size(), 3u);
  checkMattesAgainstAlone(dir, row, {{"BARA", kRowA, true}, {"BARB", kRowB, true}, {"BARC", kRowC, true}});
  const DecodedFile star = decode(renderExr(dir, "star", std::string(kBarsHeader) + kBarA + kBarB + kBarC, "crypto"));
  ASSERT_EQ(star.layers.size(), 3u);
  checkMattesAgainstAlone(dir, star, {{"BARA", kBarA, true}, {"BARB", kBarB, false}, {"BARC", kBarC, false}});
}

TEST(Cryptomatte, SameBytesForOneAndTwoThreads) {
  TempDir dir;
  const std::string script = std::string(kBarsHeader) + kBarA + kBarB + kBarC;
  const DecodedFile one = decode(renderExr(dir, "one", script, "crypto", 1));
  const DecodedFile two = decode(renderExr(dir, "two", script, "crypto", 2));
  ASSERT_EQ(one.channels.size(), two.channels.size());
  for (const auto& [name, plane] : one.channels) EXPECT_EQ(plane, two.channels.at(name)) << name;
}

// A hand: its skin and nails are two objects of one asset; the materials SKIN and NAILS.
TEST(Cryptomatte, HandSkinAndNailsAreOneAsset) {
  TempDir dir;
  hf::app::RenderOptions options;
  options.script = (fs::path(HF_SOURCE_DIR) / "scripts" / "grasp_apple.hf").string();
  options.output = (dir.path() / "apple.####.exr").string();
  options.frames = "112";
  options.resolution = "64x48";
  options.samples = 4;
  options.aovs = "crypto";
  options.quiet = true;
  const Captured result = hf::test::render(options);
  ASSERT_EQ(result.status, hf::app::kExitOk) << result.err;
  const DecodedFile file = decode(dir.path() / "apple.0112.exr");
  ASSERT_EQ(file.layers.size(), 3u);
  const auto& objects = file.layers.at("CryptoObject").manifest;
  const auto& materials = file.layers.at("CryptoMaterial").manifest;
  const auto& assets = file.layers.at("CryptoAsset").manifest;
  for (const char* name : {"APPLE", "TABLE", "RIGHT.SKIN", "RIGHT.NAILS"}) EXPECT_TRUE(objects.count(name)) << name;
  ASSERT_TRUE(assets.count("RIGHT.HAND"));
  EXPECT_FALSE(assets.count("RIGHT.SKIN"));
  ASSERT_TRUE(materials.count("SKIN"));
  ASSERT_TRUE(materials.count("NAILS"));
  const std::vector<float> skin = file.matte("CryptoObject", objects.at("RIGHT.SKIN"));
  const std::vector<float> nails = file.matte("CryptoObject", objects.at("RIGHT.NAILS"));
  const std::vector<float> hand = file.matte("CryptoAsset", assets.at("RIGHT.HAND"));
  const std::vector<float> skinMaterial = file.matte("CryptoMaterial", materials.at("SKIN"));
  float handCoverage = 0, nailCoverage = 0;
  for (int p = 0; p < file.width * file.height; ++p) {
    EXPECT_NEAR(hand[p], skin[p] + nails[p], 1e-6) << "pixel " << p;
    EXPECT_EQ(skinMaterial[p], skin[p]) << "pixel " << p;
    handCoverage += hand[p];
    nailCoverage += nails[p];
  }
  EXPECT_GT(handCoverage, 50.0f);
  EXPECT_GT(nailCoverage, 0.0f);
}

TEST(Cryptomatte, AovNames) {
  std::string error;
  EXPECT_EQ(hf::app::parseAovList("crypto", &error), std::optional<unsigned>(hf::render::kAovCryptomatte));
  EXPECT_EQ(hf::app::parseAovList("Z,crypto", &error), std::optional<unsigned>(hf::render::kAovDepth | hf::render::kAovCryptomatte));
  for (const char* bad : {"cryptomatte", "crypto,", "Crypto", "crypto,bogus"}) {
    error.clear();
    EXPECT_FALSE(hf::app::parseAovList(bad, &error)) << bad;
    EXPECT_NE(error.find("crypto)"), std::string::npos) << error;  // the message lists the names, crypto among them
  }
  // The command refuses it before rendering anything.
  TempDir dir;
  hf::app::RenderOptions options;
  options.script = dir.write("bars.hf", std::string(kBarsHeader) + kBarA).string();
  options.output = (dir.path() / "bars.####.exr").string();
  options.aovs = "crypto,bogus";
  const Captured result = hf::test::render(options);
  EXPECT_EQ(result.status, hf::app::kExitUsage);
  EXPECT_NE(result.err.find("unknown AOV 'bogus'"), std::string::npos) << result.err;
  EXPECT_TRUE(hf::test::listFiles(dir.path()).size() == 1u);  // only the script
}

// The encoder's own functions against the specification's examples and the reference hash.
TEST(Cryptomatte, EncoderHashAndConversion) {
  EXPECT_EQ(hf::render::murmurHash3_32(""), 0u);
  EXPECT_EQ(hf::render::murmurHash3_32("hello"), 0x248bfa47u);
  EXPECT_EQ(hf::render::murmurHash3_32("The quick brown fox jumps over the lazy dog"), 0x2e4ff723u);
  // The specification's example manifest: {"bunny":"13851a76", "default":"42c9679f"}.
  EXPECT_EQ(floatBits(hf::render::cryptomatteId("bunny")), 0x13851a76u);
  EXPECT_EQ(floatBits(hf::render::cryptomatteId("default")), 0x42c9679fu);
  for (const std::string name : {"", "a", "ab", "abc", "abcd", "RIGHT.SKIN", "pomme \xc3\xa0 la main"})
    EXPECT_EQ(hf::render::murmurHash3_32(name), referenceMurmur3(name)) << name;
  // The exponent clamped: never a denormal, zero, infinity or NaN, the other bits kept.
  for (std::uint32_t hash : {0x00000000u, 0x007fffffu, 0x80000001u, 0x7f800000u, 0x7fffffffu, 0xffffffffu, 0x3f800000u}) {
    const float id = hf::render::cryptomatteFloat(hash);
    EXPECT_TRUE(std::isnormal(id)) << std::hex << hash;
    EXPECT_EQ(floatBits(id), floatBits(hashToFloat(hash))) << std::hex << hash;
    EXPECT_EQ(floatBits(id) & 0x807fffffu, hash & 0x807fffffu);
  }
}
