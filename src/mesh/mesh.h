// Plain-data meshes handed from the mesh stage to the renderer.
#pragma once

#include "core/math.h"

#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace hf::mesh {

// A texture image as the asset holds it, still encoded (PNG, JPEG...): the mesh stage never
// decodes images; the renderer reads them through OpenImageIO.
struct TextureImage {
  std::string name;        // for messages: the glTF image's uri or name, or "image N"
  std::filesystem::path file;  // an external image, resolved against the asset's folder; empty when
                               // the image is embedded (a bufferView or a data: uri)
  std::string mimeType;    // "image/png", "image/jpeg", or empty when the file does not say
  std::vector<unsigned char> encoded;  // the image file's bytes, never empty
};

// How a material's alpha is used (glTF alphaMode). BLEND is read as MASK at alphaCutoff 0.5: the
// renderer has no transparency, and a cut-out is what a compositor can still work with.
enum class AlphaMode { Opaque, Mask };

// How a surface scatters light, beyond the glTF factors: the renderer's presets for the hands.
enum class ShadingModel {
  Standard,  // glTF metallic-roughness: Lambert diffuse plus a GGX specular lobe
  Skin,      // the same, with wrap lighting (light bleeds past the terminator, tinted by
             // subsurfaceColor): a cheap look of subsurface scattering
};

// glTF metallic-roughness parameters, plus the renderer's skin extension.
struct Material {
  std::string name;                      // glTF material name (empty when the file gives none): Cryptomatte's material layer
  Color3f baseColor{0.8f, 0.8f, 0.8f};  // linear RGB, glTF baseColorFactor.rgb
  float alpha = 1.0f;                    // glTF baseColorFactor.a (times the texture's alpha)
  float metallic = 0.0f;                 // glTF metallicFactor, [0, 1]
  float roughness = 0.5f;                // glTF roughnessFactor, [0, 1]
  // glTF baseColorTexture (sRGB-encoded RGB, linear alpha, multiplied by baseColor and alpha),
  // shared between the meshes that use it; null when the material has none. Sampled at
  // TriangleMesh::uvs.
  std::shared_ptr<const TextureImage> baseColorTexture;
  // glTF normalTexture (tangent space, linear, +Y up as glTF says), null when none; sampled at the
  // same TriangleMesh::uvs (the loader refuses a different TEXCOORD set). normalScale scales its
  // x and y (glTF normalTexture.scale).
  std::shared_ptr<const TextureImage> normalTexture;
  float normalScale = 1.0f;
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;              // Mask: a surface point with alpha below this is not there
  ShadingModel shading = ShadingModel::Standard;
  float wrap = 0.0f;                     // Skin: how far light wraps past the terminator, [0, 1]
  Color3f subsurfaceColor{1.0f, 1.0f, 1.0f};  // Skin: tint of the wrapped light
};

// An indexed triangle mesh in its model's space (metres, Y up, right-handed: glTF's convention).
struct TriangleMesh {
  std::string name;                // glTF mesh name (or the primitive's kind), for messages
  std::vector<Vec3f> positions;    // one per vertex
  std::vector<Vec3f> normals;      // empty, or one unit normal per vertex (smooth shading)
  std::vector<Vec2f> uvs;          // empty, or one texture coordinate per vertex: the TEXCOORD_n set the
                                   // material's textures name (TEXCOORD_0 without a texture); glTF's
                                   // convention, (0, 0) the image's top-left corner
  std::vector<std::uint32_t> indices;  // three per triangle, each < positions.size()
  Material material;

  std::size_t triangleCount() const { return indices.size() / 3; }
};

// Everything one asset file holds, flattened: node transforms of the default scene are applied to
// the positions and normals, one TriangleMesh per glTF primitive (each has its own material).
struct Model {
  std::vector<TriangleMesh> meshes;
};

// A missing, unreadable or malformed asset. The message names the file and what is wrong with it;
// callers add the script location of the command that named the file.
class AssetError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hf::mesh
