// The render scene: meshes in Embree plus the shading data the integrator looks up per hit.
//
// Rigid objects are instances of prototypes (a prototype is one asset, built once, with one Embree
// geometry per mesh), so moving an object only changes its instance transform.
#pragma once

#include "core/math.h"
#include "mesh/mesh.h"
#include "mesh/embree_device.h"
#include "render/cryptomatte.h"
#include "render/render_error.h"
#include "render/texture.h"

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <vector>

namespace hf::render {

// What the integrator needs of one Embree geometry to shade a hit on it.
struct GeometryRecord {
  std::vector<Vec3f> positions;        // per vertex, object space (wireframe edges, tangents, texture lod)
  std::vector<Vec3f> normals;          // per vertex (may be empty: then the geometric normal is used)
  std::vector<Vec2f> uvs;              // per vertex, or empty (then the textures are not used)
  std::vector<std::uint32_t> indices;  // three per triangle
  mesh::Material material;
  // The material's images, decoded (null when it has none, or the mesh has no uvs).
  std::shared_ptr<const Texture> baseColorTexture;  // sRGB-decoded to linear, alpha linear
  std::shared_ptr<const Texture> normalTexture;     // linear
  // The barycentric interpolation of uvs at a hit.
  Vec2f uvAt(unsigned primitive, float u, float v) const {
    const std::uint32_t* tri = &indices[3 * primitive];
    return uvs[tri[0]] * (1 - u - v) + uvs[tri[1]] * u + uvs[tri[2]] * v;
  }
};

struct InstanceRecord {
  int prototype = 0;
  Mat44f objectToWorld;
  Mat44f normalToWorld;                // inverse transpose of objectToWorld
  std::optional<Color3f> colorOverride;
  std::uint32_t objectId = 0;          // written to the id AOV; 0 is the background
};

class Scene {
 public:
  // `limits`: imagePixels bounds every texture it decodes (checked from the image's header).
  explicit Scene(mesh::EmbreeDevice& device, const ResourceLimits& limits = {});
  ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // Builds a prototype from every mesh of `model` and commits it. Returns its index.
  // Textures are decoded here, once per image (shared between meshes and prototypes); an
  // alpha-masked material gets Embree filter functions, so that its cut-out parts are not hit by
  // any ray. Throws mesh::EmbreeError if Embree refuses the geometry, RenderError if an image
  // cannot be decoded.
  int addPrototype(const mesh::Model& model);

  // Decodes an image now, as addPrototype would (once per image, the same cache), whether or not a
  // mesh will sample it: a file the script names is checked even on a mesh without texture
  // coordinates. Throws RenderError naming the image.
  std::shared_ptr<const Texture> decodeTexture(const std::shared_ptr<const mesh::TextureImage>& image, Texture::Encoding encoding);

  // Places a prototype in the world. `objectId` identifies the object in the id AOV. Returns the
  // instance index (also the Embree instance ID seen in hits).
  int addInstance(int prototype, const Mat44f& objectToWorld, std::optional<Color3f> colorOverride, std::uint32_t objectId);

  // Motion blur: the number of time steps (1 to kMaxTimeSteps) of every instance transform and
  // deformable mesh, evenly spaced over the shutter (ray time 0 at the first, 1 at the last; Embree
  // interpolates linearly between them). Call before adding any instance or deformable mesh (throws
  // RenderError after). 1, the default: no motion blur.
  static constexpr int kMaxTimeSteps = 16;
  void setTimeSteps(int steps);
  int timeSteps() const { return timeSteps_; }

  // Moves an instance (the same transform at every time step); takes effect at the next commit().
  void setInstanceTransform(int instance, const Mat44f& objectToWorld);
  // Moves an instance over the shutter: one transform per time step (timeSteps() of them), or one
  // for all. The record the shading reads (InstanceRecord::objectToWorld) is the first step's.
  // Throws RenderError on another count.
  void setInstanceMotion(int instance, std::span<const Mat44f> objectToWorldSteps);

  // Adds a mesh that changes shape every frame (a hand): it lives in the top-level scene itself,
  // with vertices updated in place and its BVH refitted, not rebuilt. Returns its mesh index.
  int addDeformableMesh(const mesh::TriangleMesh& mesh, std::uint32_t objectId);
  // New vertex positions (and normals, if the mesh has them) for a deformable mesh, same counts
  // as when it was added; takes effect at the next commit(). Throws RenderError on a size mismatch.
  void updateDeformableMesh(int mesh, std::span<const Vec3f> positions, std::span<const Vec3f> normals);
  // Motion blur: which time step later updateDeformableMesh calls write. -1 (the default): every
  // step, and the positions and normals the shading reads; a step k > 0: only that step's vertex
  // buffer (the normals are ignored); step 0: its buffer and what the shading reads. So a hand
  // deformed at each step of the shutter is written at k = timeSteps() - 1, ..., 1, 0.
  void selectMotionStep(int step);

  // Commits the top-level scene. Call after adding or moving instances, before rendering.
  void commit();

  // What a hit refers to: Embree's instance ID (RTC_INVALID_GEOMETRY_ID for a deformable mesh in
  // the top-level scene) and geometry ID.
  struct HitTarget {
    const InstanceRecord* instance;
    const GeometryRecord* geometry;
  };
  HitTarget hitTarget(unsigned instanceId, unsigned geometryId) const {
    if (instanceId != RTC_INVALID_GEOMETRY_ID) {
      const InstanceRecord& record = instances_[topLevel_[instanceId].index];
      return {&record, &prototypes_[record.prototype].geometries[geometryId]};
    }
    const Deformable& mesh = *deformables_[topLevel_[geometryId].index];
    return {&mesh.placement, &mesh.geometry};
  }

  // What object `objectId` is called in the Cryptomatte layers (cryptomatte.h). An object added
  // without names is "object <id>" in every layer; the shot names each of its objects.
  void setCryptomatteNames(std::uint32_t objectId, const CryptomatteObjectNames& names);
  // Indexed by object id (entry 0, the background, and ids never added are empty names).
  const std::vector<CryptomatteObjectNames>& cryptomatteNames() const { return cryptomatteNames_; }
  // The ids of an object id that was added (addInstance, addDeformableMesh).
  const CryptomatteObjectIds& cryptomatteIds(std::uint32_t objectId) const { return cryptomatteIds_[objectId]; }

  RTCScene handle() const { return top_; }
  std::size_t instanceCount() const { return instances_.size(); }
  std::size_t prototypeCount() const { return prototypes_.size(); }

 private:
  struct Prototype {
    RTCScene scene = nullptr;
    std::vector<GeometryRecord> geometries;  // indexed by Embree geometry ID within the prototype
  };
  struct Deformable {
    RTCGeometry handle = nullptr;
    GeometryRecord geometry;        // positions and normals kept current for shading
    InstanceRecord placement;       // identity transform, the object ID
  };
  // Embree geometry ID in the top-level scene -> the entry of instances_ or deformables_ (which
  // list a hit's is, its instance ID says: see hitTarget).
  struct TopLevelEntry {
    int index;
  };
  GeometryRecord makeRecord(const mesh::TriangleMesh& mesh);
  void nameUnnamedObject(std::uint32_t objectId);
  void installAlphaFilter(RTCGeometry geometry, const GeometryRecord& record);
  mesh::EmbreeDevice& device_;
  ResourceLimits limits_;
  RTCScene top_ = nullptr;
  std::vector<Prototype> prototypes_;
  std::vector<InstanceRecord> instances_;
  std::vector<RTCGeometry> instanceGeometries_;
  std::vector<std::unique_ptr<Deformable>> deformables_;  // stable addresses: Embree filter user data
  std::map<const mesh::TextureImage*, std::shared_ptr<const Texture>> textures_;  // decoded, per image
  std::vector<TopLevelEntry> topLevel_;
  std::vector<CryptomatteObjectNames> cryptomatteNames_;  // by object id
  std::vector<CryptomatteObjectIds> cryptomatteIds_;      // the same, hashed
  int timeSteps_ = 1;
  int motionStep_ = -1;  // selectMotionStep
};

}  // namespace hf::render
