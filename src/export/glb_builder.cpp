#include "export/glb_builder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace hf::exporter {

GlbBuilder::GlbBuilder() {
  model.buffers.emplace_back();  // buffer 0, no uri: the .glb's BIN chunk
  model.asset.version = "2.0";
  model.asset.generator = "handfactory";
}

int GlbBuilder::addView(const void* data, std::size_t bytes, int target) {
  std::vector<unsigned char>& buffer = model.buffers[0].data;
  buffer.resize((buffer.size() + 3) / 4 * 4, 0);  // every accessor's offset a multiple of its component size
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buffer.size();
  view.byteLength = bytes;
  view.target = target;
  const unsigned char* begin = static_cast<const unsigned char*>(data);
  buffer.insert(buffer.end(), begin, begin + bytes);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size() - 1);
}

namespace {
tinygltf::Accessor floatAccessor(int type, std::size_t count) {
  tinygltf::Accessor accessor;
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  accessor.type = type;
  accessor.count = count;
  return accessor;
}

void setMinMax(tinygltf::Accessor& accessor, std::span<const float> values, int components) {
  accessor.minValues.assign(static_cast<std::size_t>(components), std::numeric_limits<double>::infinity());
  accessor.maxValues.assign(static_cast<std::size_t>(components), -std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::size_t c = i % static_cast<std::size_t>(components);
    accessor.minValues[c] = std::min(accessor.minValues[c], static_cast<double>(values[i]));
    accessor.maxValues[c] = std::max(accessor.maxValues[c], static_cast<double>(values[i]));
  }
}

std::span<const float> floatsOf(std::span<const Vec3f> values) { return {&values.data()->x, values.size() * 3}; }

// What the file says an image is: glTF allows PNG and JPEG only.
std::string mimeTypeOf(const mesh::TextureImage& image) {
  if (!image.mimeType.empty()) return image.mimeType;
  const std::vector<unsigned char>& b = image.encoded;
  if (b.size() >= 8 && std::memcmp(b.data(), "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
  return {};
}
}  // namespace

int GlbBuilder::addFloats(std::span<const float> values, int type, int components, bool minMax, int target) {
  tinygltf::Accessor accessor = floatAccessor(type, values.size() / static_cast<std::size_t>(components));
  accessor.bufferView = addView(values.data(), values.size() * sizeof(float), target);
  if (minMax) setMinMax(accessor, values, components);
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size() - 1);
}

int GlbBuilder::addVec3(std::span<const Vec3f> values, bool minMax, int target) {
  return addFloats(floatsOf(values), TINYGLTF_TYPE_VEC3, 3, minMax, target);
}

int GlbBuilder::addIndices(std::span<const std::uint32_t> indices) {
  tinygltf::Accessor accessor;
  accessor.type = TINYGLTF_TYPE_SCALAR;
  accessor.count = indices.size();
  const std::uint32_t largest = indices.empty() ? 0 : *std::max_element(indices.begin(), indices.end());
  if (largest < 65535) {  // 65535 is primitive restart in some APIs: glTF forbids it as an index
    std::vector<std::uint16_t> shorts(indices.begin(), indices.end());
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    accessor.bufferView = addView(shorts.data(), shorts.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  } else {
    accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    accessor.bufferView = addView(indices.data(), indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  }
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size() - 1);
}

int GlbBuilder::addDelta(std::span<const Vec3f> delta, DeltaCounts& counts) {
  tinygltf::Accessor accessor = floatAccessor(TINYGLTF_TYPE_VEC3, delta.size());
  std::vector<std::uint32_t> moved;
  const auto movedAt = [&](std::size_t v) {
    return std::abs(delta[v].x) > kDeltaEpsilon || std::abs(delta[v].y) > kDeltaEpsilon || std::abs(delta[v].z) > kDeltaEpsilon;
  };
  for (std::size_t v = 0; v < delta.size(); ++v)
    if (movedAt(v)) moved.push_back(static_cast<std::uint32_t>(v));
  const bool shortIndices = delta.size() <= 65536;
  const std::size_t sparseBytes = moved.size() * ((shortIndices ? 2 : 4) + 12);
  const bool dense = !moved.empty() && sparseBytes >= delta.size() * 12;
  std::vector<float> values;  // for min and max: every element as a reader sees it (a sparse one's zeros included)
  values.reserve(delta.size() * 3);
  for (std::size_t v = 0; v < delta.size(); ++v) {
    const Vec3f d = dense || movedAt(v) ? delta[v] : Vec3f(0);
    values.insert(values.end(), {d.x, d.y, d.z});
  }
  setMinMax(accessor, values, 3);
  if (delta.empty() || moved.empty()) {
    ++counts.empty;
    accessor.minValues.assign(3, 0.0);
    accessor.maxValues.assign(3, 0.0);
  } else if (!dense) {
    ++counts.sparse;
    std::vector<Vec3f> movedValues;
    for (std::uint32_t v : moved) movedValues.push_back(delta[v]);
    accessor.sparse.isSparse = true;
    accessor.sparse.count = static_cast<int>(moved.size());
    if (shortIndices) {
      std::vector<std::uint16_t> shorts(moved.begin(), moved.end());
      accessor.sparse.indices.bufferView = addView(shorts.data(), shorts.size() * 2, 0);
      accessor.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    } else {
      accessor.sparse.indices.bufferView = addView(moved.data(), moved.size() * 4, 0);
      accessor.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    }
    accessor.sparse.indices.byteOffset = 0;
    accessor.sparse.values.bufferView = addView(movedValues.data(), movedValues.size() * 12, 0);
    accessor.sparse.values.byteOffset = 0;
  } else {
    ++counts.dense;
    accessor.bufferView = addView(delta.data(), delta.size() * 12, TINYGLTF_TARGET_ARRAY_BUFFER);
  }
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size() - 1);
}

int GlbBuilder::addWeights(std::span<const std::uint8_t> values) {
  tinygltf::Accessor accessor;
  accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  accessor.normalized = true;
  accessor.type = TINYGLTF_TYPE_SCALAR;
  accessor.count = values.size();
  accessor.bufferView = addView(values.data(), values.size(), 0);
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size() - 1);
}

void GlbBuilder::note(const std::string& text) {
  if (std::find(notes.begin(), notes.end(), text) == notes.end()) notes.push_back(text);
}

int GlbBuilder::addImage(const std::shared_ptr<const mesh::TextureImage>& image) {
  if (auto known = textures_.find(image.get()); known != textures_.end()) return known->second;
  const std::string mimeType = mimeTypeOf(*image);
  if (mimeType != "image/png" && mimeType != "image/jpeg") {
    note("texture " + image->name + " is neither PNG nor JPEG (glTF's image types): left out");
    return textures_[image.get()] = -1;
  }
  tinygltf::Image gltfImage;
  gltfImage.name = image->name;
  gltfImage.mimeType = mimeType;
  gltfImage.bufferView = addView(image->encoded.data(), image->encoded.size(), 0);
  model.images.push_back(gltfImage);
  if (model.samplers.empty()) {  // the renderer's lookup: bilinear, repeating
    tinygltf::Sampler sampler;
    sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    model.samplers.push_back(sampler);
  }
  tinygltf::Texture texture;
  texture.source = static_cast<int>(model.images.size() - 1);
  texture.sampler = 0;
  model.textures.push_back(texture);
  return textures_[image.get()] = static_cast<int>(model.textures.size() - 1);
}

int GlbBuilder::addMaterial(const mesh::Material& material, std::optional<Color3f> color, bool hasUvs) {
  tinygltf::Material out;
  out.name = material.name;
  const Color3f base = color ? *color : material.baseColor;
  out.pbrMetallicRoughness.baseColorFactor = {base.x, base.y, base.z, material.alpha};
  out.pbrMetallicRoughness.metallicFactor = material.metallic;
  out.pbrMetallicRoughness.roughnessFactor = material.roughness;
  // The renderer shades both sides of every triangle (a plane, an open asset).
  out.doubleSided = true;
  if (material.alphaMode == mesh::AlphaMode::Mask) {
    out.alphaMode = "MASK";
    out.alphaCutoff = material.alphaCutoff;
  }
  if (material.shading == mesh::ShadingModel::Skin)
    note("the skin's wrap lighting (the renderer's cheap subsurface look) has no glTF counterpart: its base colour, metallic and roughness are written");
  if (hasUvs && material.baseColorTexture) out.pbrMetallicRoughness.baseColorTexture.index = addImage(material.baseColorTexture);
  if (hasUvs && material.normalTexture) {
    out.normalTexture.index = addImage(material.normalTexture);
    out.normalTexture.scale = material.normalScale;
  }
  if ((material.baseColorTexture || material.normalTexture) && !hasUvs) note("a textured material on a mesh without texture coordinates: its textures left out");
  model.materials.push_back(out);
  return static_cast<int>(model.materials.size() - 1);
}

tinygltf::Primitive addPrimitive(GlbBuilder& builder, const mesh::TriangleMesh& mesh, std::optional<Color3f> color) {
  tinygltf::Primitive primitive;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  primitive.attributes["POSITION"] = builder.addVec3(mesh.positions, true, TINYGLTF_TARGET_ARRAY_BUFFER);
  if (mesh.normals.size() == mesh.positions.size()) primitive.attributes["NORMAL"] = builder.addVec3(mesh.normals, false, TINYGLTF_TARGET_ARRAY_BUFFER);
  const bool hasUvs = mesh.uvs.size() == mesh.positions.size() && !mesh.uvs.empty();
  if (hasUvs)
    primitive.attributes["TEXCOORD_0"] =
        builder.addFloats({&mesh.uvs.data()->x, mesh.uvs.size() * 2}, TINYGLTF_TYPE_VEC2, 2, false, TINYGLTF_TARGET_ARRAY_BUFFER);
  primitive.indices = builder.addIndices(mesh.indices);
  primitive.material = builder.addMaterial(mesh.material, color, hasUvs);
  return primitive;
}

std::vector<double> quaternionFromAxes(const Vec3d& x, const Vec3d& y, const Vec3d& z) {
  // m[row][column], the columns x, y, z.
  const double m00 = x.x, m01 = y.x, m02 = z.x, m10 = x.y, m11 = y.y, m12 = z.y, m20 = x.z, m21 = y.z, m22 = z.z;
  double qx, qy, qz, qw;
  const double trace = m00 + m11 + m22;
  if (trace > 0) {
    const double s = 0.5 / std::sqrt(trace + 1.0);
    qw = 0.25 / s, qx = (m21 - m12) * s, qy = (m02 - m20) * s, qz = (m10 - m01) * s;
  } else if (m00 > m11 && m00 > m22) {
    const double s = 2.0 * std::sqrt(1.0 + m00 - m11 - m22);
    qw = (m21 - m12) / s, qx = 0.25 * s, qy = (m01 + m10) / s, qz = (m02 + m20) / s;
  } else if (m11 > m22) {
    const double s = 2.0 * std::sqrt(1.0 + m11 - m00 - m22);
    qw = (m02 - m20) / s, qx = (m01 + m10) / s, qy = 0.25 * s, qz = (m12 + m21) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + m22 - m00 - m11);
    qw = (m10 - m01) / s, qx = (m02 + m20) / s, qy = (m12 + m21) / s, qz = 0.25 * s;
  }
  const double n = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
  return {qx / n, qy / n, qz / n, qw / n};
}

}  // namespace hf::exporter
