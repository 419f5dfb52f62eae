// Loading glTF 2.0 assets (.glb and .gltf) into flattened triangle meshes.
#pragma once

#include "mesh/asset_policy.h"
#include "mesh/mesh.h"

#include <filesystem>

namespace hf::mesh {

// Loads every triangle primitive instanced by the nodes of the file's scene, in its bind pose.
//
// Format: a file starting with the binary glTF magic "glTF" is read as .glb whatever its name;
// anything else is read as JSON .gltf, except that a file named *.glb without the magic is an error.
// External buffers and images of a .gltf are resolved relative to the file's directory (uris
// percent-decoded), under `policy` (mesh/asset_policy.h, docs/language.md "Asset policy"): inside
// the file's folder or one of policy.allowedFolders, regular files only, within its size limits.
// Images are never decoded here: their file bytes are kept (TextureImage), but a PNG or JPEG whose
// header declares more than policy.limits.imagePixels pixels is refused.
//
// Scene: the default scene (`scene`), scene 0 when there is no default, and when the file has no
// scenes at all every root node (a node that is nobody's child). Nodes are walked depth first in
// file order, so the result is deterministic; each node's world transform (its `matrix`, or
// translation * rotation * scale, times its parents') is applied to positions, and the inverse
// transpose of it to normals, which are renormalised. A node with a negative-determinant (mirroring)
// transform has its triangles' winding reversed so that front faces stay counter-clockwise.
//
// Meshes: one TriangleMesh per primitive per instancing node, named after the glTF mesh (or
// "mesh <index>" when unnamed). TRIANGLES (the default), TRIANGLE_STRIP and TRIANGLE_FAN primitives
// become triangle lists; POINTS and LINE* primitives are skipped silently. Indices may be u8, u16 or
// u32, or absent (non-indexed). POSITION must be FLOAT VEC3; NORMAL is used when present (FLOAT
// VEC3, one per position) and otherwise left empty; if some normal cannot be normalised (zero, or
// collapsed by a singular transform) the primitive's normals are dropped rather than invented.
// Material: pbrMetallicRoughness factors (baseColorFactor's alpha too), with glTF's defaults (white,
// alpha 1, metallic 1, roughness 1) for factors a material leaves out, and our Material{} defaults
// for a primitive with no material; factors are clamped to [0, 1]. The base colour and normal
// textures are kept encoded, one TextureImage per glTF image shared by its meshes and materials (a
// normal map on the base colour's image is the same TextureImage), with normalTexture.scale as
// normalScale. Both textures must use one TEXCOORD_n set, read as the mesh's uvs (FLOAT or
// normalized UNSIGNED_BYTE / UNSIGNED_SHORT VEC2; TEXCOORD_0 when the material has neither texture).
// alphaMode OPAQUE (the default) and MASK (with its alphaCutoff) are kept; BLEND is read as MASK at
// cutoff 0.5. Other textures, morph targets and skins are ignored here (a skinned mesh comes out in
// its bind pose, placed by its node transforms); hand/skinned_gltf.h reads skins.
//
// Throws AssetError, whose message starts with the file's path, for: a missing, unreadable or
// empty file; bytes that are not glTF (garbage, truncated .glb, bad JSON); every error tinygltf
// reports, with its warnings, even when it calls the load a success (warnings alone are not
// errors); a base colour or normal texture whose image cannot be read (a missing external file:
// tinygltf only warns) or whose texture or image index is out of range; a normal texture on another
// TEXCOORD set than the base colour texture's; a texture set the material names that the primitive
// lacks, or texture coordinates of the wrong type or count; an alphaMode other than OPAQUE, MASK and
// BLEND, a negative or non-finite alphaCutoff, a non-finite normal scale; out-of-range accessor,
// bufferView, buffer, mesh, node, material or scene indices; accessors that do not fit in their
// buffer; sparse accessors or accessors without a bufferView (unsupported); wrong accessor types;
// indices out of range of the positions; index counts that do not make whole triangles; NaN or
// infinite positions, normals or transforms; positions with a coordinate beyond kMaxGltfCoordinate
// (in the file or after the node transforms); a primitive with no POSITION; a node hierarchy that
// is not a tree; required mesh-compression extensions (Draco, meshopt, quantization); a file with
// no triangles at all; and everything the asset policy refuses: the file or a URI not a regular
// file, a URI outside the allowed folders, a file, buffer or image over limits.assetBytes, a data:
// uri over limits.dataUriBytes, JSON nested deeper than kMaxGltfJsonDepth, an image over
// limits.imagePixels. Messages name the file and what is wrong, never the bytes of a buffer.
Model loadGltf(const std::filesystem::path& file, const AssetPolicy& policy = {});

}  // namespace hf::mesh
