// libFuzzer target for glTF/GLB loading (issue 19): bytes -> a file in a scratch folder ->
// loadGltf (as OBJECT reads it) and loadSkinnedGltf (as HAND reads it), under a small asset policy.
// The scratch folder also holds a buffer, an image, a subfolder, a FIFO and a symlink out of it,
// so URIs in the input can reach real files and every kind the policy refuses. Any sanitizer report
// is a finding; so is a broken invariant, which calls __builtin_trap():
//   - error-*: an AssetError's message starts with the file's path, is one line, and holds no
//     control byte (never the raw bytes of a file); no other exception escapes the loaders;
//   - mesh-*: a loaded mesh has indices in range of its positions, whole triangles, positions
//     within kMaxGltfCoordinate, and normals and uvs either absent or one per position;
//   - skin-*: a loaded hand has one joint and weight set per vertex, joint indices in range,
//     weights finite, non-negative and summing to 1.
//
// Built twice from this file (fuzz/CMakeLists.txt): gltf_fuzzer (libFuzzer's main) and, with
// HF_FUZZ_REPLAY_MAIN, gltf_fuzz_replay (a plain main over the files and directories given).
// See docs/fuzzing.md.

#include "mesh/asset_policy.h"
#include "mesh/gltf_loader.h"
#include "hand/skinned_gltf.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#ifdef HF_FUZZ_REPLAY_MAIN
#include "replay_inputs.h"
#include <algorithm>
#include <iterator>
#endif

namespace {

namespace fs = std::filesystem;
using namespace hf::mesh;
using namespace hf::hand;

[[noreturn]] void fail(const char* check, const char* expression, int line, const std::string& detail) {
  std::fprintf(stderr, "\n==gltf_fuzzer== invariant '%s' failed: %s (gltf_fuzzer.cpp:%d)\n%s\n", check, expression, line,
               detail.c_str());
  std::fflush(stderr);
  __builtin_trap();
}

#define HF_CHECK(check, condition, detail)                    \
  do {                                                        \
    if (!(condition)) fail(check, #condition, __LINE__, detail); \
  } while (0)

void writeFile(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// The scratch folder, made once per process: <tmp>/hf-gltf-fuzz-<pid>/assets/ holds the input
// (fuzz.gltf) and what its URIs may name; <tmp>/hf-gltf-fuzz-<pid>/outside.bin is out of bounds.
struct Scratch {
  fs::path root, assets, input;
  Scratch() {
    const char* shm = "/dev/shm";
    root = fs::path(fs::is_directory(shm) ? shm : fs::temp_directory_path()) / ("hf-gltf-fuzz-" + std::to_string(getpid()));
    assets = root / "assets";
    input = assets / "fuzz.gltf";
    fs::remove_all(root);
    fs::create_directories(assets / "sub");
    // A triangle's buffer: 3 FLOAT VEC3 positions, u16 indices 0 1 2, padding (44 bytes).
    const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const std::uint16_t indices[4] = {0, 1, 2, 0};
    std::string bin(reinterpret_cast<const char*>(positions), sizeof positions);
    bin.append(reinterpret_cast<const char*>(indices), sizeof indices);
    writeFile(assets / "tri.bin", bin);
    writeFile(assets / "sub" / "tri.bin", bin);
    writeFile(root / "outside.bin", bin);
    // A PNG signature and IHDR only (8x8 RGB): what the pixel cap reads.
    writeFile(assets / "tex.png", std::string("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\0\x08\0\0\0\x08\x08\x02\0\0\0", 29));
    mkfifo((assets / "pipe").c_str(), 0600);
    std::error_code ec;
    fs::create_symlink(root / "outside.bin", assets / "link.bin", ec);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
};

// Small limits, so that nothing an input can declare takes the fuzzer's memory.
AssetPolicy fuzzPolicy() {
  AssetPolicy policy;
  policy.limits.assetBytes = 1 << 20;
  policy.limits.dataUriBytes = 1 << 16;
  policy.limits.imagePixels = 1 << 20;
  return policy;
}

void checkError(const Scratch& scratch, const std::string& message) {
  const std::string prefix = scratch.input.string() + ": ";
  HF_CHECK("error-file", message.rfind(prefix, 0) == 0, message);
  for (unsigned char c : message) HF_CHECK("error-printable", c >= 0x20 && c != 0x7f, message);
}

void checkMesh(const TriangleMesh& mesh, const char* what) {
  const std::size_t n = mesh.positions.size();
  HF_CHECK("mesh-triangles", mesh.indices.size() % 3 == 0, what);
  for (std::uint32_t index : mesh.indices) HF_CHECK("mesh-index", index < n, std::string(what) + " index " + std::to_string(index));
  for (const hf::Vec3f& p : mesh.positions)
    HF_CHECK("mesh-position", std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::abs(p.x) <= kMaxGltfCoordinate &&
                                  std::abs(p.y) <= kMaxGltfCoordinate && std::abs(p.z) <= kMaxGltfCoordinate,
             what);
  HF_CHECK("mesh-normals", mesh.normals.empty() || mesh.normals.size() == n, what);
  HF_CHECK("mesh-uvs", mesh.uvs.empty() || mesh.uvs.size() == n, what);
}

int runGltf(const std::uint8_t* data, std::size_t size) {
  static const Scratch scratch;
  static const AssetPolicy policy = fuzzPolicy();
  writeFile(scratch.input, std::string(reinterpret_cast<const char*>(data), size));
  try {
    const Model model = loadGltf(scratch.input, policy);
    HF_CHECK("mesh-count", !model.meshes.empty(), "a loaded model has a triangle");
    for (const TriangleMesh& mesh : model.meshes) checkMesh(mesh, "loadGltf");
  } catch (const AssetError& e) {
    checkError(scratch, e.what());
  }
  try {
    const SkinnedHand hand = loadSkinnedGltf(scratch.input, policy);
    checkMesh(hand.mesh, "loadSkinnedGltf");
    const std::size_t n = hand.mesh.positions.size();
    HF_CHECK("skin-counts", hand.vertexJoints.size() == n && hand.vertexWeights.size() == n, "");
    for (std::size_t v = 0; v < n; ++v) {
      float sum = 0;
      for (int k = 0; k < 4; ++k) {
        HF_CHECK("skin-joint", hand.vertexJoints[v][k] < hand.joints.size(), std::to_string(v));
        const float w = hand.vertexWeights[v][k];
        HF_CHECK("skin-weight", std::isfinite(w) && w >= 0, std::to_string(v));
        sum += w;
      }
      HF_CHECK("skin-weight-sum", std::abs(sum - 1.0f) < 1e-3f, std::to_string(v) + " sums to " + std::to_string(sum));
    }
  } catch (const AssetError& e) {
    checkError(scratch, e.what());
  }
  return 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { return runGltf(data, size); }

#ifdef HF_FUZZ_REPLAY_MAIN
// gltf_fuzz_replay FILE|DIR...: every file (directories: every regular file in them, sorted) run
// once through the target. Exit status 0 when all ran; a finding aborts like the fuzzer.
int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE|DIR...\n", argv[0]);
    return 2;
  }
  const std::vector<fs::path> files = replayInputs(argc, argv);
  for (const fs::path& path : files) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "cannot read %s\n", path.c_str());
      return 2;
    }
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::fprintf(stderr, "running %s (%zu bytes)\n", path.c_str(), bytes.size());
    runGltf(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  std::fprintf(stderr, "%zu input(s): no finding\n", files.size());
  return 0;
}
#endif
