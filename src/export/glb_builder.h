// Internal to src/export: the tinygltf model being built, its one binary buffer, and the accessors,
// images and materials the exporter adds to it. Include it only from src/export's .cpp files.
#pragma once

#include "core/math.h"
#include "mesh/mesh.h"

// Debian ships tinygltf as a shared library: the declarations only, never TINYGLTF_IMPLEMENTATION.
#include <tiny_gltf.h>

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace hf::exporter {

// How the morph target deltas were stored (GltfExportReport's counts).
struct DeltaCounts {
  int dense = 0;   // a float VEC3 per vertex
  int sparse = 0;  // only the vertices whose delta is not zero: an index and a VEC3 each
  int empty = 0;   // nothing moved: an accessor without data (glTF reads it as zeros)
};

class GlbBuilder {
 public:
  GlbBuilder();
  tinygltf::Model model;

  // Appends `bytes` to the buffer at a 4-byte boundary; returns its bufferView. `target`:
  // TINYGLTF_TARGET_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER, or 0 for none (animation, sparse data).
  int addView(const void* data, std::size_t bytes, int target);
  // A float accessor of `count` elements of `type` (TINYGLTF_TYPE_SCALAR, _VEC3, ...) with its
  // min and max when `minMax` (glTF requires them for POSITION and animation inputs).
  int addFloats(std::span<const float> values, int type, int components, bool minMax, int target);
  int addVec3(std::span<const Vec3f> values, bool minMax, int target);
  // Triangle indices, as unsigned shorts when every index fits, else unsigned ints.
  int addIndices(std::span<const std::uint32_t> indices);
  // A delta at most this far from zero in every component (metres for positions) is a vertex
  // that did not move: the posed skin at the rest pose is the rest mesh but for float rounding on
  // many vertices (at DETAIL 12, 1072 of 3685 differ at all, 283 by more than this), which would
  // otherwise make a still frame a dense one. Well within the round trip's 1e-5 m.
  static constexpr float kDeltaEpsilon = 1e-6f;
  // A morph target's delta accessor, dense or sparse, whichever is smaller (the vertices within
  // kDeltaEpsilon of zero left out of a sparse one, read back as zeros), or one without data when
  // nothing moved. With min and max (glTF requires them for a POSITION target).
  int addDelta(std::span<const Vec3f> delta, DeltaCounts& counts);
  // Unsigned-byte normalized weights (glTF allows them for a weights channel): 0 and 1 exactly.
  int addWeights(std::span<const std::uint8_t> values);
  // A material as glTF metallic-roughness, its textures embedded (each image once). `color`
  // replaces the base colour (an OBJECT's COLOR). `hasUvs`: the mesh has TEXCOORD_0 (a texture
  // needs it; without, the textures are left out).
  int addMaterial(const mesh::Material& material, std::optional<Color3f> color, bool hasUvs);
  // Notes on what could not be written as it is (each once).
  std::vector<std::string> notes;
  void note(const std::string& text);
  std::size_t bufferBytes() const { return model.buffers[0].data.size(); }

 private:
  int addImage(const std::shared_ptr<const mesh::TextureImage>& image);
  std::map<const mesh::TextureImage*, int> textures_;  // image -> glTF texture
};

// A primitive of `mesh`: POSITION, NORMAL and TEXCOORD_0 where it has them, its indices and its
// material.
tinygltf::Primitive addPrimitive(GlbBuilder& builder, const mesh::TriangleMesh& mesh, std::optional<Color3f> color);

// glTF's x, y, z, w of the rotation whose columns are the images of the axes (orthonormal).
std::vector<double> quaternionFromAxes(const Vec3d& x, const Vec3d& y, const Vec3d& z);

}  // namespace hf::exporter
