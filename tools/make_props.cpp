// make_props: writes the grasping props of scenes/props/ (apple.glb, glass.glb), small closed
// meshes whose facet numbering scenes/props/README.md documents. Run from the source tree:
//   build/tools/make_props scenes/props
// The files are committed; rerun only to change a prop (and say so, with the goldens, in the commit).
#include <tiny_gltf.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <string>
#include <vector>

namespace {

struct V3 {
  float x, y, z;
};
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
V3 normalized(V3 a) {
  const float l = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
  return l > 0 ? V3{a.x / l, a.y / l, a.z / l} : V3{0, 1, 0};
}

struct Mesh {
  std::vector<V3> positions;
  std::vector<std::uint32_t> indices;
  std::uint32_t add(V3 p) {
    positions.push_back(p);
    return static_cast<std::uint32_t>(positions.size() - 1);
  }
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) { indices.insert(indices.end(), {a, b, c}); }
  // Smooth normals: area-weighted face normals summed per vertex.
  std::vector<V3> normals() const {
    std::vector<V3> n(positions.size(), V3{0, 0, 0});
    for (std::size_t t = 0; t < indices.size(); t += 3) {
      const V3 f = cross(positions[indices[t + 1]] - positions[indices[t]], positions[indices[t + 2]] - positions[indices[t]]);
      for (int k = 0; k < 3; ++k) n[indices[t + k]] = n[indices[t + k]] + f;
    }
    for (V3& v : n) v = normalized(v);
    return n;
  }
};

constexpr float kPi = 3.14159265358979f;

// A ring of `segments` vertices at height y and radius r (counter-clockwise seen from above, from +X).
std::vector<std::uint32_t> ring(Mesh& m, int segments, float r, float y) {
  std::vector<std::uint32_t> out;
  for (int j = 0; j < segments; ++j) {
    const float a = 2 * kPi * j / segments;
    out.push_back(m.add({r * std::cos(a), y, -r * std::sin(a)}));
  }
  return out;
}

// Two facets per quad between ring `lower` and ring `upper`, facing outward (or inward when `inward`).
void band(Mesh& m, const std::vector<std::uint32_t>& lower, const std::vector<std::uint32_t>& upper, bool inward) {
  const std::size_t s = lower.size();
  for (std::size_t j = 0; j < s; ++j) {
    const std::uint32_t a = lower[j], b = lower[(j + 1) % s], c = upper[(j + 1) % s], d = upper[j];
    if (!inward) {
      m.triangle(a, b, c);
      m.triangle(a, c, d);
    } else {
      m.triangle(a, c, b);
      m.triangle(a, d, c);
    }
  }
}

// A fan from `centre` to `rim`, facing up or down.
void fan(Mesh& m, std::uint32_t centre, const std::vector<std::uint32_t>& rim, bool up) {
  const std::size_t s = rim.size();
  for (std::size_t j = 0; j < s; ++j) {
    if (up) m.triangle(centre, rim[j], rim[(j + 1) % s]);
    else m.triangle(centre, rim[(j + 1) % s], rim[j]);
  }
}

// The apple: a surface of revolution, 32 segments by 24 rings, dimpled at both poles, resting on
// y = 0 (its lowest point), 9 cm across.
Mesh apple() {
  constexpr int kSegments = 32, kRings = 24;
  auto profile = [](float theta, float& radius, float& y) {
    radius = 0.045f * std::sin(theta) * (1.0f + 0.10f * std::cos(theta));
    // theta from the top (0) to the bottom (pi); the stalk's dimple pulls the top down, a shallower
    // one lifts the bottom.
    y = 0.040f * std::cos(theta) - 0.012f * std::exp(-std::pow(theta / 0.45f, 2.0f)) + 0.006f * std::exp(-std::pow((kPi - theta) / 0.45f, 2.0f));
  };
  Mesh m;
  // Rest it on its lowest point (a ring near the bottom: the dimple lifts the pole).
  float r, y, bottom = 1;
  for (int i = 0; i <= kRings; ++i) {
    profile(kPi * i / kRings, r, y);
    bottom = std::min(bottom, y);
  }
  profile(0, r, y);
  const std::uint32_t top = m.add({0, y - bottom, 0});
  std::vector<std::vector<std::uint32_t>> rings;
  for (int i = 1; i < kRings; ++i) {
    profile(kPi * i / kRings, r, y);
    rings.push_back(ring(m, kSegments, r, y - bottom));
  }
  profile(kPi, r, y);
  const std::uint32_t low = m.add({0, y - bottom, 0});
  fan(m, top, rings.front(), true);  // facets 0 .. 31: around the stalk dimple
  // The fan is wound for a disc facing up: the dimple's facets face up and out. Bands: ring i-1 to
  // ring i, going down, outward.
  for (std::size_t i = 1; i < rings.size(); ++i) band(m, rings[i], rings[i - 1], false);
  fan(m, low, rings.back(), false);
  return m;
}

// The glass: a tumbler 10 cm tall, 7.2 cm across, walls 3 mm and a 6 mm base, closed (outer wall,
// base, rim, inner wall, inner floor), 48 segments.
Mesh glass() {
  constexpr int kSegments = 48;
  constexpr float kOuter = 0.036f, kInner = 0.033f, kHeight = 0.10f, kBase = 0.006f;
  Mesh m;
  const auto outerLow = ring(m, kSegments, kOuter, 0), outerHigh = ring(m, kSegments, kOuter, kHeight);
  const auto innerHigh = ring(m, kSegments, kInner, kHeight), innerLow = ring(m, kSegments, kInner, kBase);
  band(m, outerLow, outerHigh, false);            // facets 0 .. 95: the outer wall
  fan(m, m.add({0, 0, 0}), outerLow, false);      // 96 .. 143: the base, facing down
  band(m, outerHigh, innerHigh, false);           // 144 .. 239: the rim (its bands face up)
  band(m, innerLow, innerHigh, true);             // 240 .. 335: the inner wall, facing the axis
  fan(m, m.add({0, kBase, 0}), innerLow, true);   // 336 .. 383: the inner floor, facing up
  return m;
}

// The rim: a band from the outer to the inner top ring lies flat, so `band`'s outward winding must
// face up there; check it when writing.
bool write(const Mesh& mesh, const std::string& name, const double (&colour)[3], double roughness, const std::string& file) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "handfactory tools/make_props.cpp";
  tinygltf::Buffer buffer;
  const std::vector<V3> normals = mesh.normals();
  auto append = [&](const void* data, std::size_t size) {
    const std::size_t offset = buffer.data.size();
    buffer.data.resize(offset + size);
    std::memcpy(buffer.data.data() + offset, data, size);
    while (buffer.data.size() % 4) buffer.data.push_back(0);
    return offset;
  };
  const std::size_t positionsAt = append(mesh.positions.data(), mesh.positions.size() * sizeof(V3));
  const std::size_t normalsAt = append(normals.data(), normals.size() * sizeof(V3));
  const std::size_t indicesAt = append(mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t));
  model.buffers.push_back(buffer);
  auto view = [&](std::size_t offset, std::size_t length, int target) {
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = offset;
    v.byteLength = length;
    v.target = target;
    model.bufferViews.push_back(v);
    return static_cast<int>(model.bufferViews.size() - 1);
  };
  tinygltf::Accessor positions;
  positions.bufferView = view(positionsAt, mesh.positions.size() * sizeof(V3), TINYGLTF_TARGET_ARRAY_BUFFER);
  positions.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  positions.type = TINYGLTF_TYPE_VEC3;
  positions.count = mesh.positions.size();
  positions.minValues = {1e30, 1e30, 1e30};
  positions.maxValues = {-1e30, -1e30, -1e30};
  for (const V3& p : mesh.positions) {
    const float c[3] = {p.x, p.y, p.z};
    for (int k = 0; k < 3; ++k) {
      positions.minValues[k] = std::min(positions.minValues[k], double(c[k]));
      positions.maxValues[k] = std::max(positions.maxValues[k], double(c[k]));
    }
  }
  tinygltf::Accessor normalAccessor = positions;
  normalAccessor.bufferView = view(normalsAt, normals.size() * sizeof(V3), TINYGLTF_TARGET_ARRAY_BUFFER);
  normalAccessor.minValues.clear();
  normalAccessor.maxValues.clear();
  tinygltf::Accessor indices;
  indices.bufferView = view(indicesAt, mesh.indices.size() * sizeof(std::uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  indices.type = TINYGLTF_TYPE_SCALAR;
  indices.count = mesh.indices.size();
  model.accessors = {positions, normalAccessor, indices};
  tinygltf::Material material;
  material.name = name;
  material.pbrMetallicRoughness.baseColorFactor = {colour[0], colour[1], colour[2], 1.0};
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = roughness;
  model.materials.push_back(material);
  tinygltf::Primitive primitive;
  primitive.attributes = {{"POSITION", 0}, {"NORMAL", 1}};
  primitive.indices = 2;
  primitive.material = 0;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh gltfMesh;
  gltfMesh.name = name;
  gltfMesh.primitives.push_back(primitive);
  model.meshes.push_back(gltfMesh);
  tinygltf::Node node;
  node.name = name;
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&model, file, true, true, false, true)) return false;
  std::printf("%s: %zu vertices, %zu facets\n", file.c_str(), mesh.positions.size(), mesh.indices.size() / 3);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "scenes/props";
  const double red[3] = {0.55, 0.06, 0.04}, clear[3] = {0.78, 0.86, 0.90};
  const bool ok = write(apple(), "apple", red, 0.35, dir + "/apple.glb") && write(glass(), "glass", clear, 0.08, dir + "/glass.glb");
  return ok ? 0 : 1;
}
