// The asset policy (issue 19; docs/language.md, "Asset policy"): glTF URIs stay inside the asset's
// folder (or the folders ASSETS ALLOW names), only regular files are read, buffers, images and
// data: URIs have size caps, decoded images a pixel cap read from the header, the glTF's JSON a
// nesting cap checked before the parse, positions a magnitude cap; and errors name the file and
// what is wrong, never the bytes. Every hostile input is generated here, in a temporary folder.
#include "cli_test_support.h"
#include "mesh/asset_policy.h"
#include "mesh/gltf_loader.h"
#include "hand/skinned_gltf.h"
#include "render/render_error.h"
#include "render/texture.h"
#include "script/resolve.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using hf::mesh::AssetError;
using hf::ResourceLimits;
using hf::mesh::AssetPolicy;
using hf::mesh::loadGltf;
using hf::hand::loadSkinnedGltf;
using hf::test::runCli;
using hf::test::TempDir;

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "'" << (needle) << "' not in: " << (haystack)
#define EXPECT_LACKS(haystack, needle) \
  EXPECT_EQ(std::string(haystack).find(needle), std::string::npos) << "'" << (needle) << "' in: " << (haystack)

const fs::path kWebXrHand = fs::path(HF_SOURCE_DIR) / "scenes/webxr-generic-hand/right.glb";

using Bytes = std::vector<unsigned char>;

void writeFile(const fs::path& file, const Bytes& bytes) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}
void writeFile(const fs::path& file, const std::string& text) { writeFile(file, Bytes(text.begin(), text.end())); }

// A triangle's buffer: 3 FLOAT VEC3 positions (36 bytes), u16 indices 0 1 2 (6 bytes), 2 bytes of padding.
Bytes triangleBin(float firstX = 1.0f) {
  const float positions[9] = {firstX, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::uint16_t indices[4] = {0, 1, 2, 0};
  Bytes bin(44);
  std::memcpy(bin.data(), positions, 36);
  std::memcpy(bin.data() + 36, indices, 8);
  return bin;
}

std::string base64(const Bytes& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t n = std::uint32_t(bytes[i]) << 16 | (i + 1 < bytes.size() ? std::uint32_t(bytes[i + 1]) << 8 : 0) |
                            (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    out += kAlphabet[n >> 18 & 63];
    out += kAlphabet[n >> 12 & 63];
    out += i + 1 < bytes.size() ? kAlphabet[n >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[n & 63] : '=';
  }
  return out;
}

std::string dataUri(const Bytes& bytes, const std::string& mime = "application/octet-stream") {
  return "data:" + mime + ";base64," + base64(bytes);
}

// The triangle's glTF JSON, its buffer at `bufferUri` (empty: a GLB's BIN chunk); `extra` is
// spliced in as more top-level members (",\"extras\": ..."). With `imageUri`, the primitive has
// TEXCOORD_0 (in the buffer after the indices) and a base colour texture of that image.
std::string triangleJson(const std::string& bufferUri, const std::string& extra = "", const std::string& imageUri = "",
                         std::size_t byteLength = 44) {
  nlohmann::json gltf = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}}}},
      {"meshes", {{{"name", "Tri"}, {"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}}}},
      {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}}, {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 6}}}},
      {"buffers", {{{"byteLength", byteLength}}}}};
  if (!bufferUri.empty()) gltf["buffers"][0]["uri"] = bufferUri;
  if (!imageUri.empty()) {
    gltf["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = 2;
    gltf["meshes"][0]["primitives"][0]["material"] = 0;
    gltf["accessors"].push_back({{"bufferView", 2}, {"componentType", 5126}, {"count", 3}, {"type", "VEC2"}});
    gltf["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 44}, {"byteLength", 24}});
    gltf["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    gltf["textures"] = {{{"source", 0}}};
    gltf["images"] = {{{"uri", imageUri}}};
  }
  std::string text = gltf.dump();
  if (!extra.empty()) text.insert(text.size() - 1, extra);
  return text;
}

// The triangle with texture coordinates: triangleBin() and 3 FLOAT VEC2 uvs (68 bytes).
Bytes texturedTriangleBin() {
  Bytes bin = triangleBin();
  const float uvs[6] = {0, 0, 1, 0, 0, 1};
  bin.resize(68);
  std::memcpy(bin.data() + 44, uvs, sizeof uvs);
  return bin;
}

Bytes glb(const std::string& json, const Bytes& bin) {
  std::string padded = json;
  while (padded.size() % 4) padded += ' ';
  Bytes out;
  auto put32 = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
  };
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  put32(2);
  put32(std::uint32_t(12 + 8 + padded.size() + (bin.empty() ? 0 : 8 + bin.size())));
  put32(std::uint32_t(padded.size()));
  put32(0x4E4F534A);
  out.insert(out.end(), padded.begin(), padded.end());
  if (!bin.empty()) {
    put32(std::uint32_t(bin.size()));
    put32(0x004E4942);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

// ---- PNG, written here: stored (uncompressed) deflate blocks, CRC-32 and Adler-32 by hand.

std::uint32_t crc32(const unsigned char* data, std::size_t size, std::uint32_t crc = 0) {
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

void putBig32(Bytes& out, std::uint32_t v) {
  for (int i = 3; i >= 0; --i) out.push_back(static_cast<unsigned char>(v >> (8 * i)));
}

void pngChunk(Bytes& out, const char type[4], const Bytes& data) {
  putBig32(out, std::uint32_t(data.size()));
  Bytes typed(type, type + 4);
  typed.insert(typed.end(), data.begin(), data.end());
  out.insert(out.end(), typed.begin(), typed.end());
  putBig32(out, crc32(typed.data(), typed.size()));
}

Bytes pngHeader(std::uint32_t width, std::uint32_t height) {
  Bytes out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  Bytes ihdr;
  putBig32(ihdr, width);
  putBig32(ihdr, height);
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8-bit RGB
  pngChunk(out, "IHDR", ihdr);
  return out;
}

// A real, decodable width x height mid-grey RGB PNG.
Bytes png(std::uint32_t width, std::uint32_t height) {
  Bytes raw;
  for (std::uint32_t y = 0; y < height; ++y) {
    raw.push_back(0);  // filter: none
    raw.insert(raw.end(), std::size_t(width) * 3, 128);
  }
  Bytes z = {0x78, 0x01};
  for (std::size_t at = 0; at < raw.size() || at == 0; at += 65535) {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
    z.push_back(at + n == raw.size() ? 1 : 0);
    z.insert(z.end(), {static_cast<unsigned char>(n), static_cast<unsigned char>(n >> 8), static_cast<unsigned char>(~n),
                       static_cast<unsigned char>(~n >> 8)});
    z.insert(z.end(), raw.begin() + std::ptrdiff_t(at), raw.begin() + std::ptrdiff_t(at + n));
    if (at + n == raw.size()) break;
  }
  std::uint32_t a = 1, b = 0;
  for (unsigned char c : raw) a = (a + c) % 65521, b = (b + a) % 65521;
  putBig32(z, b << 16 | a);
  Bytes out = pngHeader(width, height);
  pngChunk(out, "IDAT", z);
  pngChunk(out, "IEND", {});
  return out;
}

// A PNG that declares width x height in its header and then holds a little garbage: what a
// decompression bomb looks like before the decoder allocates its pixels.
Bytes pngBomb(std::uint32_t width, std::uint32_t height) {
  Bytes out = pngHeader(width, height);
  pngChunk(out, "IDAT", Bytes(64, 0x55));
  pngChunk(out, "IEND", {});
  return out;
}

// A JPEG's start (SOI, an APP0 segment, a baseline frame header) declaring width x height.
Bytes jpegHeader(std::uint16_t width, std::uint16_t height) {
  Bytes out = {0xFF, 0xD8, 0xFF, 0xE0, 0, 16, 'J', 'F', 'I', 'F', 0, 1, 1, 0, 0, 1, 0, 1, 0, 0};
  out.insert(out.end(), {0xFF, 0xC0, 0, 11, 8, static_cast<unsigned char>(height >> 8), static_cast<unsigned char>(height),
                         static_cast<unsigned char>(width >> 8), static_cast<unsigned char>(width), 1, 1, 0x11, 0});
  out.insert(out.end(), {0xFF, 0xD9});
  return out;
}

std::string loadError(const fs::path& file, const AssetPolicy& policy = {}) {
  try {
    loadGltf(file, policy);
  } catch (const AssetError& e) {
    return e.what();
  }
  return "(loaded)";
}

std::string skinError(const fs::path& file, const AssetPolicy& policy = {}) {
  try {
    loadSkinnedGltf(file, policy);
  } catch (const AssetError& e) {
    return e.what();
  }
  return "(loaded)";
}

// Runs `body` in a child process with a deadline; false when it had to be killed (it blocked).
// The child exits 0 when body returns true.
bool finishesInTime(const std::function<bool()>& body, std::chrono::seconds deadline = std::chrono::seconds(20)) {
  const pid_t pid = fork();
  if (pid == 0) _exit(body() ? 0 : 1);
  const auto until = std::chrono::steady_clock::now() + deadline;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > until) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

class AssetPolicyTest : public ::testing::Test {
 protected:
  // <tmp>/scene holds the glTFs, <tmp>/secret a file they must not reach.
  void SetUp() override {
    writeFile(scene() / "tri.bin", triangleBin());
    writeFile(secret() / "tri.bin", triangleBin());
  }
  fs::path scene() const { return dir_.path() / "scene"; }
  fs::path secret() const { return dir_.path() / "secret"; }
  fs::path gltfWithBuffer(const std::string& uri, std::size_t byteLength = 44, const std::string& name = "t.gltf") const {
    const fs::path file = scene() / name;
    writeFile(file, triangleJson(uri, "", "", byteLength));
    return file;
  }
  TempDir dir_;
};

// ---------------------------------------------------------------------------------------------
// Finding 2: URIs stay in the asset's folder

TEST_F(AssetPolicyTest, BufferInTheAssetsFolderOrBelowLoads) {
  EXPECT_EQ(loadGltf(gltfWithBuffer("tri.bin")).meshes.size(), 1u);
  writeFile(scene() / "bin" / "my tri.bin", triangleBin());
  EXPECT_EQ(loadGltf(gltfWithBuffer("bin/my%20tri.bin")).meshes.size(), 1u);
  // ".." that comes back into the folder stays inside it.
  EXPECT_EQ(loadGltf(gltfWithBuffer("bin/../tri.bin")).meshes.size(), 1u);
}

TEST_F(AssetPolicyTest, UrisEscapingTheFolderAreRefusedPercentEncodedOrNot) {
  for (const std::string& uri : std::vector<std::string>{"../secret/tri.bin", "..%2Fsecret%2Ftri.bin", "%2e%2e/secret/tri.bin", "%2E%2E%2fsecret/tri.bin",
                                "bin/../../secret/tri.bin", (secret() / "tri.bin").string()}) {
    const std::string message = loadError(gltfWithBuffer(uri));
    EXPECT_CONTAINS(message, "outside the asset's folder");
    EXPECT_CONTAINS(message, "t.gltf: uri '");
  }
  // Whether the outside file exists or not: the answer does not say.
  EXPECT_CONTAINS(loadError(gltfWithBuffer("../secret/missing.bin")), "outside the asset's folder");
}

TEST_F(AssetPolicyTest, PasswdIsNeitherReadNorEchoed) {
  // The finding: its bytes came back as vertex indices ("index 28271 (at 0) is out of range").
  std::error_code ec;
  const std::uintmax_t size = fs::file_size("/etc/passwd", ec);
  if (ec) GTEST_SKIP() << "no /etc/passwd";
  const std::string message = loadError(gltfWithBuffer("../../../../../../../../../../etc/passwd", size));
  EXPECT_CONTAINS(message, "resolves to /etc/passwd, outside the asset's folder");
  EXPECT_LACKS(message, "root:");
  EXPECT_LACKS(message, "index");
}

TEST_F(AssetPolicyTest, IndexValuesAreNotEchoed) {
  // A bad index is named by where it is, not by its value (a buffer's bytes are not shown).
  Bytes bin = triangleBin();
  const std::uint16_t bad = 0x6f72;  // "ro"
  std::memcpy(bin.data() + 38, &bad, 2);
  writeFile(scene() / "bad.bin", bin);
  const std::string message = loadError(gltfWithBuffer("bad.bin"));
  EXPECT_CONTAINS(message, "indices (accessor 1): index 1 is out of range of its 3 positions");
  EXPECT_LACKS(message, std::to_string(bad));
}

TEST_F(AssetPolicyTest, SymlinksAreFollowedOnlyWhenTheyStayInside) {
  fs::create_symlink(secret() / "tri.bin", scene() / "out.bin");
  EXPECT_CONTAINS(loadError(gltfWithBuffer("out.bin")), "resolves to " + (fs::canonical(secret()) / "tri.bin").string());
  fs::create_directory_symlink(secret(), scene() / "outdir");
  EXPECT_CONTAINS(loadError(gltfWithBuffer("outdir/tri.bin")), "outside the asset's folder");
  fs::create_directories(scene() / "real");
  writeFile(scene() / "real" / "tri.bin", triangleBin());
  fs::create_symlink(scene() / "real" / "tri.bin", scene() / "in.bin");
  EXPECT_EQ(loadGltf(gltfWithBuffer("in.bin")).meshes.size(), 1u);
}

TEST_F(AssetPolicyTest, AllowedFoldersAreReachable) {
  AssetPolicy policy;
  policy.allowedFolders = {secret()};
  EXPECT_EQ(loadGltf(gltfWithBuffer("../secret/tri.bin"), policy).meshes.size(), 1u);
  EXPECT_EQ(loadGltf(gltfWithBuffer((secret() / "tri.bin").string()), policy).meshes.size(), 1u);
  // ...but not their neighbours.
  writeFile(dir_.path() / "other" / "tri.bin", triangleBin());
  EXPECT_CONTAINS(loadError(gltfWithBuffer("../other/tri.bin"), policy), "and the folders ASSETS ALLOW names");
}

TEST_F(AssetPolicyTest, UrisNeverReachTheWorkingDirectory) {
  // tinygltf used to try "./<uri>" in the working directory after the asset's folder.
  const fs::path cwd = fs::current_path();
  fs::current_path(secret());
  const std::string message = loadError(gltfWithBuffer("tri2.bin"));
  writeFile(secret() / "tri2.bin", triangleBin());
  const std::string again = loadError(gltfWithBuffer("tri2.bin"));
  fs::current_path(cwd);
  EXPECT_CONTAINS(message, "not found");
  EXPECT_CONTAINS(again, "not found");
}

// Findings 5 and 7: only regular files

TEST_F(AssetPolicyTest, FifoUrisAreRefusedWithoutBlocking) {
  ASSERT_EQ(mkfifo((scene() / "pipe").c_str(), 0600), 0);
  const fs::path buffer = gltfWithBuffer("pipe");
  const fs::path image = scene() / "image.gltf";
  writeFile(scene() / "tex.bin", texturedTriangleBin());
  writeFile(image, triangleJson("tex.bin", "", "pipe", 68));
  for (const fs::path& file : {buffer, image}) {
    EXPECT_TRUE(finishesInTime([&] { return loadError(file).find("pipe is a FIFO, not a regular file") != std::string::npos; }))
        << file << " blocked or gave another error: " << "(run it alone to see)";
  }
  // The glTF itself as a FIFO (the script's own check is bypassed here).
  ASSERT_EQ(mkfifo((scene() / "pipe.gltf").c_str(), 0600), 0);
  EXPECT_TRUE(finishesInTime([&] { return loadError(scene() / "pipe.gltf").find("is a FIFO, not a regular file") != std::string::npos; }));
}

TEST_F(AssetPolicyTest, DirectoryUrisAreRefused) {
  fs::create_directories(scene() / "sub");
  EXPECT_CONTAINS(loadError(gltfWithBuffer("sub")), "sub is a directory, not a regular file");  // was std::bad_alloc
  EXPECT_CONTAINS(loadError(gltfWithBuffer(".")), "is a directory, not a regular file");
}

TEST_F(AssetPolicyTest, DeviceUrisAreRefusedEvenInAnAllowedFolder) {
  AssetPolicy policy;
  policy.allowedFolders = {"/dev"};
  EXPECT_CONTAINS(loadError(gltfWithBuffer("/dev/zero"), policy), "/dev/zero is a character device, not a regular file");
  EXPECT_CONTAINS(loadError(gltfWithBuffer("/dev/zero")), "outside the asset's folder");
}

TEST_F(AssetPolicyTest, NulBytesInUrisAreRefused) {
  EXPECT_CONTAINS(loadError(gltfWithBuffer("tri.bin%00.png")), "holds a NUL byte");
}

// Finding 4 (assets): size caps

TEST_F(AssetPolicyTest, BuffersAndFilesOverTheAssetBytesLimitAreRefused) {
  Bytes big = triangleBin();
  big.resize(1000);
  writeFile(scene() / "big.bin", big);
  AssetPolicy policy;
  policy.limits.assetBytes = 999;  // the .gltf is about 450 bytes, its buffer 1000
  EXPECT_CONTAINS(loadError(gltfWithBuffer("big.bin", 1000), policy),
                  "big.bin is 1000 bytes, over the asset-bytes limit; the limit is 999; raise it with --limit asset-bytes=N");
  policy.limits.assetBytes = 1000;
  EXPECT_EQ(loadGltf(gltfWithBuffer("big.bin", 1000), policy).meshes.size(), 1u);
  // The glTF file itself.
  writeFile(scene() / "t.glb", glb(triangleJson(""), big));
  policy.limits.assetBytes = 1000;
  EXPECT_CONTAINS(loadError(scene() / "t.glb", policy), "t.glb: is ");
  EXPECT_CONTAINS(loadError(scene() / "t.glb", policy), " bytes, over the asset-bytes limit; the limit is 1000");
}

TEST_F(AssetPolicyTest, DataUrisOverTheLimitAreRefusedBeforeDecoding) {
  const std::string uri = dataUri(triangleBin());
  AssetPolicy policy;
  policy.limits.dataUriBytes = 43;
  const std::string message = loadError(gltfWithBuffer(uri), policy);
  EXPECT_CONTAINS(message, "buffers[0].uri is a data: uri of 60 base64 characters (about 44 bytes), over the data-uri-bytes limit");
  EXPECT_CONTAINS(message, "--limit data-uri-bytes=N");
  EXPECT_LACKS(message, uri.substr(40, 20));  // the payload is not quoted
  policy.limits.dataUriBytes = 44;
  EXPECT_EQ(loadGltf(gltfWithBuffer(uri), policy).meshes.size(), 1u);
  // In a GLB's JSON chunk too, and for images.
  policy.limits.dataUriBytes = 43;
  writeFile(scene() / "t.glb", glb(triangleJson(uri), {}));
  EXPECT_CONTAINS(loadError(scene() / "t.glb", policy), "buffers[0].uri is a data: uri");
  writeFile(scene() / "img.gltf", triangleJson(dataUri(texturedTriangleBin()), "", dataUri(png(8, 8), "image/png"), 68));
  policy.limits.dataUriBytes = 100;
  EXPECT_CONTAINS(loadError(scene() / "img.gltf", policy), "images[0].uri is a data: uri");
}

// Finding 3: stack-safe JSON

std::string nested(std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); }

TEST_F(AssetPolicyTest, DeepJsonIsRefusedBeforeTheParseAsObjectAndAsHand) {
  // The crash case: 30,000 nested '[' in extras overflowed the stack in tinygltf's parse.
  const std::string deep = ",\"extras\": " + nested(30000);
  writeFile(scene() / "deep.gltf", triangleJson(dataUri(triangleBin()), deep));
  writeFile(scene() / "deep.glb", glb(triangleJson("", deep), triangleBin()));
  for (const char* name : {"deep.gltf", "deep.glb"}) {
    EXPECT_CONTAINS(loadError(scene() / name), "its JSON nests arrays and objects deeper than 256 levels");
    EXPECT_CONTAINS(skinError(scene() / name), "deeper than 256 levels");
  }
}

TEST_F(AssetPolicyTest, DepthLimitIsExactAndStringsDoNotCount) {
  // The root object is level 1: extras may nest 255 arrays, not 256.
  writeFile(scene() / "255.gltf", triangleJson(dataUri(triangleBin()), ",\"extras\": " + nested(255)));
  EXPECT_EQ(loadGltf(scene() / "255.gltf").meshes.size(), 1u);
  writeFile(scene() / "256.gltf", triangleJson(dataUri(triangleBin()), ",\"extras\": " + nested(256)));
  EXPECT_CONTAINS(loadError(scene() / "256.gltf"), "deeper than 256 levels (at byte ");
  // Brackets inside strings, and escaped quotes and backslashes, are text.
  writeFile(scene() / "text.gltf",
            triangleJson(dataUri(triangleBin()), ",\"extras\": {\"a\\\"[\": \"" + std::string(1000, '[') + "\\\\\", \"b\": \"\\\"[[[\"}"));
  EXPECT_EQ(loadGltf(scene() / "text.gltf").meshes.size(), 1u);
}

TEST_F(AssetPolicyTest, JsonWithTooManyValuesIsRefusedBeforeTheParse) {
  // 2^23 + 1 values in extras (16 MB of "0,"): parsed, about 1 GB; refused by the scan.
  std::string zeros;
  zeros.reserve(2 * hf::mesh::kMaxGltfJsonValues + 8);
  for (std::size_t i = 0; i < hf::mesh::kMaxGltfJsonValues; ++i) zeros += "0,";
  zeros += "0";
  writeFile(scene() / "wide.gltf", triangleJson(dataUri(triangleBin()), ",\"extras\": [" + zeros + "]"));
  EXPECT_CONTAINS(loadError(scene() / "wide.gltf"), "its JSON holds more than 8388608 values (at byte ");
}

TEST_F(AssetPolicyTest, ImageBufferViewsPastTheirBufferAreRefused) {
  // Found by fuzz/gltf_fuzzer: tinygltf 2.7 handed over byteLength bytes of an image's bufferView
  // without checking its buffer (a heap over-read; ASan: heap-use-after-free).
  const Bytes image = png(2, 2);
  Bytes bin = texturedTriangleBin();
  bin.insert(bin.end(), image.begin(), image.end());
  while (bin.size() % 4) bin.push_back(0);
  nlohmann::json json = nlohmann::json::parse(triangleJson("", "", dataUri(image, "image/png"), bin.size()));
  json["images"][0] = {{"bufferView", 3}, {"mimeType", "image/png"}};
  json["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", 68}, {"byteLength", image.size()}});
  writeFile(scene() / "ok.glb", glb(json.dump(), bin));
  EXPECT_EQ(loadGltf(scene() / "ok.glb").meshes.size(), 1u);
  json["bufferViews"][3]["byteLength"] = 100000;
  writeFile(scene() / "past.glb", glb(json.dump(), bin));
  EXPECT_CONTAINS(loadError(scene() / "past.glb"), "image 0: bufferView 3 (bytes 68 + 100000) runs past the end of its buffer");
}

// Finding 4 (assets): the pixel cap, from the header

TEST_F(AssetPolicyTest, ImageHeadersAreReadWithoutDecoding) {
  const auto pngExtent = hf::mesh::imageHeaderExtent(pngBomb(20000, 30000));
  ASSERT_TRUE(pngExtent);
  EXPECT_EQ(pngExtent->width, 20000u);
  EXPECT_EQ(pngExtent->height, 30000u);
  const auto jpegExtent = hf::mesh::imageHeaderExtent(jpegHeader(640, 480));
  ASSERT_TRUE(jpegExtent);
  EXPECT_EQ(jpegExtent->width, 640u);
  EXPECT_EQ(jpegExtent->height, 480u);
  EXPECT_FALSE(hf::mesh::imageHeaderExtent(Bytes{'G', 'I', 'F', '8'}));
  Bytes cut = pngBomb(1, 1);
  cut.resize(20);
  EXPECT_FALSE(hf::mesh::imageHeaderExtent(cut));
}

TEST_F(AssetPolicyTest, GltfImagesOverThePixelLimitAreRefusedAtLoad) {
  writeFile(scene() / "tex.bin", texturedTriangleBin());
  writeFile(scene() / "bomb.png", pngBomb(20000, 20000));
  writeFile(scene() / "bomb.gltf", triangleJson("tex.bin", "", "bomb.png", 68));
  const std::string message = loadError(scene() / "bomb.gltf");
  EXPECT_CONTAINS(message, "bomb.gltf: material 0 baseColorTexture: image 0 'bomb.png': 20000 x 20000 pixels (400000000) is over the image-pixels limit");
  EXPECT_CONTAINS(message, "the limit is 134217728; raise it with --limit image-pixels=N");
  writeFile(scene() / "jpeg.gltf", triangleJson("tex.bin", "", dataUri(jpegHeader(60000, 60000), "image/jpeg"), 68));
  EXPECT_CONTAINS(loadError(scene() / "jpeg.gltf"), "60000 x 60000 pixels");
  AssetPolicy policy;
  policy.limits.imagePixels = 400'000'000;
  EXPECT_EQ(loadGltf(scene() / "bomb.gltf", policy).meshes.size(), 1u);  // kept encoded, not decoded
}

TEST_F(AssetPolicyTest, TexturesCheckThePixelLimitBeforeDecoding) {
  ResourceLimits limits;
  limits.imagePixels = 255;
  hf::mesh::TextureImage image;
  image.name = "grey.png";
  image.mimeType = "image/png";
  image.encoded = png(16, 16);
  EXPECT_EQ(hf::render::Texture::decode(image, hf::render::Texture::Encoding::Srgb)->width(), 16);
  try {
    hf::render::Texture::decode(image, hf::render::Texture::Encoding::Srgb, limits);
    ADD_FAILURE() << "decoded over the limit";
  } catch (const hf::render::RenderError& e) {
    EXPECT_CONTAINS(e.what(), "16 x 16 pixels (256) is over the image-pixels limit; the limit is 255");
  }
  // 100000 x 100000 used to be std::bad_alloc, with no file named.
  writeFile(scene() / "huge.png", pngBomb(100000, 100000));
  try {
    hf::render::Texture::read(scene() / "huge.png", hf::render::Texture::Encoding::Linear);
    ADD_FAILURE() << "read a 1e10-pixel image";
  } catch (const hf::render::RenderError& e) {
    EXPECT_CONTAINS(e.what(), "huge.png: 100000 x 100000 pixels (10000000000) is over the image-pixels limit");
  }
}

// Finding 7: absurd positions

TEST_F(AssetPolicyTest, AbsurdPositionsAreRefusedNamingMeshAndAccessor) {
  writeFile(scene() / "far.bin", triangleBin(3e38f));
  EXPECT_CONTAINS(loadError(gltfWithBuffer("far.bin")),
                  "mesh 0 'Tri' primitive 0 POSITION (accessor 0): position 0 has a coordinate beyond 1000000 (metres)");
  writeFile(scene() / "node.gltf", triangleJson(dataUri(triangleBin())));
  std::string json = triangleJson(dataUri(triangleBin()));
  json.replace(json.find("{\"mesh\":0}"), 10, "{\"mesh\":0,\"translation\":[0,2e6,0]}");
  writeFile(scene() / "node.gltf", json);
  EXPECT_CONTAINS(loadError(scene() / "node.gltf"), "position 0 has a coordinate beyond 1000000 (metres) after the node transform");
}

TEST_F(AssetPolicyTest, AHandVertexAt3e38IsRefused) {
  // The finding: the WebXR hand with one vertex at 3e38 crashed the JLD binding.
  std::ifstream in(kWebXrHand, std::ios::binary);
  Bytes bytes((std::istreambuf_iterator<char>(in)), {});
  ASSERT_GT(bytes.size(), 20u);
  std::uint32_t jsonLength = 0;
  std::memcpy(&jsonLength, bytes.data() + 12, 4);
  const nlohmann::json json = nlohmann::json::parse(bytes.begin() + 20, bytes.begin() + 20 + jsonLength);
  const int accessor = json["meshes"][0]["primitives"][0]["attributes"]["POSITION"];
  const auto& view = json["bufferViews"][json["accessors"][accessor]["bufferView"].get<int>()];
  const std::size_t at = 20 + jsonLength + 8 + view.value("byteOffset", 0u) + json["accessors"][accessor].value("byteOffset", 0u);
  const float far = 3e38f;
  std::memcpy(bytes.data() + at + 4, &far, 4);  // vertex 0's y
  writeFile(scene() / "far_hand.glb", bytes);
  EXPECT_CONTAINS(skinError(scene() / "far_hand.glb"),
                  "far_hand.glb: mesh 0 'Mesh.001' primitive 0 POSITION (accessor " + std::to_string(accessor) +
                      "): position 0 has a coordinate beyond 1000000 (metres)");
}

// ---------------------------------------------------------------------------------------------
// Through the CLI: errors at the script's file:line:col, the ASSETS ALLOW command.

class AssetPolicyCliTest : public AssetPolicyTest {
 protected:
  // `check` on a script in the scene folder; its status and output.
  int check(const std::string& script, std::string* output, const std::vector<std::string>& extra = {}) const {
    writeFile(scene() / "shot.hf", script);
    std::vector<std::string> args = {"check", (scene() / "shot.hf").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return runCli(args, output);
  }
};

TEST_F(AssetPolicyCliTest, UndecodableTextureOnASphereIsAnErrorAtItsName) {
  writeFile(scene() / "garbage.png", std::string("this is not an image at all"));
  std::string output;
  EXPECT_EQ(check("OBJECT ball SPHERE 0.1\nMATERIAL ball TEXTURE garbage.png\n", &output), 1) << output;
  EXPECT_CONTAINS(output, "shot.hf:2:23: error: MATERIAL TEXTURE: texture image 'garbage.png': cannot decode it");
  // A good texture on it is fine.
  writeFile(scene() / "grey.png", png(4, 4));
  EXPECT_EQ(check("OBJECT ball SPHERE 0.1\nMATERIAL ball TEXTURE grey.png\n", &output), 0) << output;
}

TEST_F(AssetPolicyCliTest, PixelLimitErrorsNameTheCommandAndTheLimit) {
  writeFile(scene() / "huge.png", pngBomb(100000, 100000));
  std::string output;
  EXPECT_EQ(check("ENVIRONMENT huge.png\n", &output), 1) << output;  // was std::bad_alloc, no file named
  EXPECT_CONTAINS(output, "shot.hf:1:13: error: ENVIRONMENT: image ");
  EXPECT_CONTAINS(output, "100000 x 100000 pixels (10000000000) is over the image-pixels limit; the limit is 134217728; raise it with --limit image-pixels=N");
  writeFile(scene() / "grey.png", png(16, 16));
  EXPECT_EQ(check("OBJECT ball SPHERE 0.1\nMATERIAL ball TEXTURE grey.png\n", &output, {"--limit", "image-pixels=255"}), 1) << output;
  EXPECT_CONTAINS(output, "shot.hf:2:23: error: MATERIAL TEXTURE: texture image 'grey.png': 16 x 16 pixels (256) is over the image-pixels limit; the limit is 255");
}

TEST_F(AssetPolicyCliTest, EnvironmentsHonourTheLimitsFromTheCommandLine) {
  writeFile(scene() / "grey.png", png(16, 16));
  std::string output;
  EXPECT_EQ(check("ENVIRONMENT grey.png\n", &output, {"--limit", "image-pixels=256"}), 0) << output;
  EXPECT_EQ(check("ENVIRONMENT grey.png\n", &output, {"--limit", "asset-bytes=10"}), 1) << output;
  EXPECT_CONTAINS(output, "shot.hf:1:13: error: ENVIRONMENT: image ");
  EXPECT_CONTAINS(output, "over the asset-bytes limit; the limit is 10");
}

TEST_F(AssetPolicyCliTest, DeepGltfIsAnErrorNotACrashAsObjectAndHand) {
  const std::string deep = ",\"extras\": " + nested(30000);
  writeFile(scene() / "deep.gltf", triangleJson(dataUri(triangleBin()), deep));
  writeFile(scene() / "deep.glb", glb(triangleJson("", deep), triangleBin()));
  std::string output;
  EXPECT_EQ(check("OBJECT cup deep.gltf\n", &output), 1) << output;
  EXPECT_CONTAINS(output, "shot.hf:1:12: error: OBJECT cup: ");
  EXPECT_CONTAINS(output, "deeper than 256 levels");
  EXPECT_EQ(check("HAND RIGHT deep.glb\n", &output), 1) << output;
  EXPECT_CONTAINS(output, "shot.hf:1:1: error: HAND RIGHT: ");
  EXPECT_CONTAINS(output, "deeper than 256 levels");
}

TEST_F(AssetPolicyCliTest, AssetsAllowLetsAGltfReachAnotherFolder) {
  writeFile(scene() / "t.gltf", triangleJson("../secret/tri.bin"));
  std::string output;
  EXPECT_EQ(check("OBJECT cup t.gltf\n", &output), 1) << output;
  EXPECT_CONTAINS(output, "shot.hf:1:12: error: OBJECT cup: ");
  EXPECT_CONTAINS(output, "outside the asset's folder");
  EXPECT_EQ(check("ASSETS ALLOW ../secret\nOBJECT cup t.gltf\n", &output), 0) << output;
}

// The command's own errors, from the resolver (no assets loaded).
std::string resolveErrors(const fs::path& script, const std::string& text) {
  writeFile(script, text);
  hf::script::SourceManager sources;
  hf::script::Diagnostics diagnostics;
  const hf::script::Program program = hf::script::loadScript(script, sources, diagnostics, ResourceLimits{});
  return diagnostics.format(sources) + (diagnostics.hasErrors() ? "" : "(no errors; " + std::to_string(program.assetFolders.size()) + " folders)");
}

TEST_F(AssetPolicyTest, AssetsAllowNeedsAnExistingFolderRelativeToTheScript) {
  const fs::path script = scene() / "shot.hf";
  EXPECT_CONTAINS(resolveErrors(script, "ASSETS ALLOW ../secret\nASSETS allow \"" + secret().string() + "\"\n"), "(no errors; 2 folders)");
  const std::string missing = resolveErrors(script, "ASSETS ALLOW ../nowhere\n");
  EXPECT_CONTAINS(missing, "shot.hf:1:14: error: ASSETS ALLOW: '");
  EXPECT_CONTAINS(missing, "nowhere' is not a folder");
  writeFile(scene() / "t.gltf", std::string("{}"));
  EXPECT_CONTAINS(resolveErrors(script, "ASSETS ALLOW t.gltf\n"), "t.gltf' is not a folder");
  EXPECT_CONTAINS(resolveErrors(script, "ASSETS PERMIT ../secret\n"), "shot.hf:1:8: error: ASSETS: expected action (ALLOW), got 'PERMIT'");
  EXPECT_CONTAINS(resolveErrors(script, "ASSETS ALLOW\n"), "ASSETS: missing folder");
  EXPECT_CONTAINS(resolveErrors(script, "ASSETS ALLOW ../secret extra\n"), "shot.hf:1:24: error: ");
}

}  // namespace
