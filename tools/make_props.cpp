// make_props: writes the committed assets of scenes/props/ and scenes/env/, byte for byte the same on
// every run:
//   - the grasping props apple.glb and glass.glb, small closed meshes whose facet numbering
//     scenes/props/README.md documents;
//   - the material props checker_ball.glb (base colour texture), bumpy_tile.glb (normal map) and
//     leaf_card.glb (alpha mask, double-sided), their PNG textures embedded;
//   - the environment scenes/env/studio.exr (lat-long, its mapping in scenes/env/README.md).
// Run from the source tree (the env folder defaults to the props folder's sibling "env"):
//   build/make_props scenes/props [scenes/env]
// The files are committed; rerun only to change one (and say so, with the goldens, in the commit).
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <tiny_gltf.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace {

struct V2 {
  float u, v;
};
struct V3 {
  float x, y, z;
};
struct V4 {
  float x, y, z, w;
};
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V3 operator*(float s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
float dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 normalized(V3 a) {
  const float l = std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
  return l > 0 ? V3{a.x / l, a.y / l, a.z / l} : V3{0, 1, 0};
}

struct Mesh {
  std::vector<V3> positions;
  std::vector<std::uint32_t> indices;
  // Optional per-vertex attributes (the grasping props have none: smooth normals are computed).
  std::vector<V3> vertexNormals;  // when empty, normals() below
  std::vector<V2> uvs;            // TEXCOORD_0, glTF's convention: (0, 0) the image's top-left
  std::vector<V4> tangents;       // TANGENT: xyz along +u, w the sign making cross(n, t) w point to -v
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

// A prop's material: glTF metallic-roughness, with its textures as PNG file bytes (none when empty).
struct Look {
  std::array<double, 4> colour{1, 1, 1, 1};  // baseColorFactor
  double metallic = 0.0, roughness = 0.5;
  std::vector<unsigned char> baseColorPng;    // sRGB
  std::vector<unsigned char> normalPng;       // tangent space, linear
  bool mask = false;                          // alphaMode MASK at alphaCutoff 0.5
  bool doubleSided = false;
};

Look plainLook(const double (&colour)[3], double roughness) {
  Look look;
  look.colour = {colour[0], colour[1], colour[2], 1.0};
  look.roughness = roughness;
  return look;
}

// The rim: a band from the outer to the inner top ring lies flat, so `band`'s outward winding must
// face up there; check it when writing.
bool write(const Mesh& mesh, const std::string& name, const Look& look, const std::string& file) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "handfactory tools/make_props.cpp";
  tinygltf::Buffer buffer;
  const std::vector<V3> normals = mesh.vertexNormals.empty() ? mesh.normals() : mesh.vertexNormals;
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
  const std::size_t uvsAt = append(mesh.uvs.data(), mesh.uvs.size() * sizeof(V2));
  const std::size_t tangentsAt = append(mesh.tangents.data(), mesh.tangents.size() * sizeof(V4));
  const std::size_t baseColorAt = append(look.baseColorPng.data(), look.baseColorPng.size());
  const std::size_t normalMapAt = append(look.normalPng.data(), look.normalPng.size());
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
  tinygltf::Primitive primitive;
  primitive.attributes = {{"POSITION", 0}, {"NORMAL", 1}};
  auto vertexAccessor = [&](std::size_t offset, std::size_t count, std::size_t elementSize, int type) {
    tinygltf::Accessor a;
    a.bufferView = view(offset, count * elementSize, TINYGLTF_TARGET_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.type = type;
    a.count = count;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  };
  if (!mesh.uvs.empty()) primitive.attributes["TEXCOORD_0"] = vertexAccessor(uvsAt, mesh.uvs.size(), sizeof(V2), TINYGLTF_TYPE_VEC2);
  if (!mesh.tangents.empty()) {
    primitive.attributes["TANGENT"] = vertexAccessor(tangentsAt, mesh.tangents.size(), sizeof(V4), TINYGLTF_TYPE_VEC4);
  }
  // An embedded PNG: image (in a bufferView) and texture; returns the texture's index.
  auto texture = [&](std::size_t offset, const std::vector<unsigned char>& png, const std::string& imageName) {
    tinygltf::Image image;
    image.name = imageName;
    image.mimeType = "image/png";
    image.bufferView = view(offset, png.size(), 0);
    model.images.push_back(image);
    tinygltf::Texture t;
    t.source = static_cast<int>(model.images.size() - 1);
    model.textures.push_back(t);
    return static_cast<int>(model.textures.size() - 1);
  };
  tinygltf::Material material;
  material.name = name;
  material.pbrMetallicRoughness.baseColorFactor = {look.colour[0], look.colour[1], look.colour[2], look.colour[3]};
  material.pbrMetallicRoughness.metallicFactor = look.metallic;
  material.pbrMetallicRoughness.roughnessFactor = look.roughness;
  if (!look.baseColorPng.empty()) {
    material.pbrMetallicRoughness.baseColorTexture.index = texture(baseColorAt, look.baseColorPng, name + "_base_colour");
  }
  if (!look.normalPng.empty()) material.normalTexture.index = texture(normalMapAt, look.normalPng, name + "_normal");
  if (look.mask) {
    material.alphaMode = "MASK";
    material.alphaCutoff = 0.5;
  }
  material.doubleSided = look.doubleSided;
  model.materials.push_back(material);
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

// ---------------------------------------------------------------------------------------------
// The material props: each checks that its facets face the way its normals say.

bool facesAgreeWithNormals(const Mesh& mesh, const char* name) {
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
    const std::uint32_t a = mesh.indices[t], b = mesh.indices[t + 1], c = mesh.indices[t + 2];
    const V3 f = cross(mesh.positions[b] - mesh.positions[a], mesh.positions[c] - mesh.positions[a]);
    if (dot(f, f) == 0) {
      std::fprintf(stderr, "make_props: %s facet %zu is degenerate\n", name, t / 3);
      return false;
    }
    const V3 n = mesh.vertexNormals[a] + mesh.vertexNormals[b] + mesh.vertexNormals[c];
    if (dot(f, n) <= 0) {
      std::fprintf(stderr, "make_props: %s facet %zu faces against its normals\n", name, t / 3);
      return false;
    }
  }
  return true;
}

// A flat quad p0 p1 p2 p3 (in order around it) facing `n`, with its texture coordinates and a tangent
// frame from them (glTF: t along +u, cross(n, t) * w along -v, the normal map's "up").
void quad(Mesh& m, const std::array<V3, 4>& p, V3 n, const std::array<V2, 4>& uv) {
  const V3 e1 = p[1] - p[0], e2 = p[3] - p[0];
  const float du1 = uv[1].u - uv[0].u, dv1 = uv[1].v - uv[0].v, du2 = uv[3].u - uv[0].u, dv2 = uv[3].v - uv[0].v;
  const float r = 1.0f / (du1 * dv2 - du2 * dv1);
  const V3 dPdu = r * (dv2 * e1 - dv1 * e2), dPdv = r * (du1 * e2 - du2 * e1);
  const V3 t = normalized(dPdu - dot(dPdu, n) * n);
  const float w = dot(cross(n, t), V3{0, 0, 0} - dPdv) >= 0 ? 1.0f : -1.0f;
  const auto first = static_cast<std::uint32_t>(m.positions.size());
  for (int k = 0; k < 4; ++k) {
    m.add(p[std::size_t(k)]);
    m.vertexNormals.push_back(n);
    m.uvs.push_back(uv[std::size_t(k)]);
    m.tangents.push_back({t.x, t.y, t.z, w});
  }
  const bool counterClockwise = dot(cross(e1, p[2] - p[0]), n) > 0;
  if (counterClockwise) {
    m.triangle(first, first + 1, first + 2);
    m.triangle(first, first + 2, first + 3);
  } else {
    m.triangle(first, first + 2, first + 1);
    m.triangle(first, first + 3, first + 2);
  }
}

// A UV sphere of radius 0.1 resting on y = 0: 64 segments around (from +X toward -Z, as u grows),
// 32 rings from the top (v = 0) to the bottom (v = 1); the seam at u = 0 / 1 faces +X. Each pole has
// one vertex per segment, at the segment's middle u.
Mesh checkerBall() {
  constexpr int kSegments = 64, kRings = 32;
  constexpr float kRadius = 0.1f;
  Mesh m;
  std::vector<std::uint32_t> rowStart;
  for (int i = 0; i <= kRings; ++i) {
    rowStart.push_back(static_cast<std::uint32_t>(m.positions.size()));
    const bool pole = i == 0 || i == kRings;
    const float theta = kPi * float(i) / kRings;
    for (int j = 0; j < (pole ? kSegments : kSegments + 1); ++j) {
      const float phi = 2 * kPi * float(j) / kSegments;
      const V3 n = pole ? V3{0, i == 0 ? 1.0f : -1.0f, 0}
                        : V3{std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi)};
      m.add({kRadius * n.x, kRadius + kRadius * n.y, kRadius * n.z});
      m.vertexNormals.push_back(n);
      m.uvs.push_back({(float(j) + (pole ? 0.5f : 0.0f)) / kSegments, float(i) / kRings});
    }
  }
  auto at = [&](int i, int j) { return rowStart[std::size_t(i)] + static_cast<std::uint32_t>(j); };
  for (int i = 0; i < kRings; ++i) {
    for (int j = 0; j < kSegments; ++j) {
      // Seen from outside: a top-left, b bottom-left, c bottom-right, d top-right.
      const std::uint32_t a = at(i, j), b = at(i + 1, j), d = at(i, j + 1);
      if (i == 0) {
        m.triangle(a, b, at(i + 1, j + 1));  // a is the pole's vertex for segment j
      } else if (i == kRings - 1) {
        m.triangle(a, b, d);  // b is the pole's vertex for segment j
      } else {
        const std::uint32_t c = at(i + 1, j + 1);
        m.triangle(a, b, c);
        m.triangle(a, c, d);
      }
    }
  }
  return m;
}

// A square tile 0.3 x 0.3 m, 1 cm thick, lying on y = 0 (top face at y = 0.01): the top's uvs span
// the texture, u along +X and v along +Z; the sides and the bottom sample its flat top rows.
Mesh bumpyTile() {
  constexpr float h = 0.15f, top = 0.01f;
  constexpr float v0 = 0.5f / 256, v1 = 2.5f / 256;  // rows 0 to 2 of the normal map: flat
  Mesh m;
  quad(m, {V3{-h, top, -h}, V3{-h, top, h}, V3{h, top, h}, V3{h, top, -h}}, {0, 1, 0},
       {V2{0, 0}, V2{0, 1}, V2{1, 1}, V2{1, 0}});
  quad(m, {V3{-h, 0, -h}, V3{h, 0, -h}, V3{h, 0, h}, V3{-h, 0, h}}, {0, -1, 0}, {V2{0, v0}, V2{1, v0}, V2{1, v1}, V2{0, v1}});
  quad(m, {V3{-h, 0, h}, V3{h, 0, h}, V3{h, top, h}, V3{-h, top, h}}, {0, 0, 1}, {V2{0, v1}, V2{1, v1}, V2{1, v0}, V2{0, v0}});
  quad(m, {V3{h, 0, -h}, V3{-h, 0, -h}, V3{-h, top, -h}, V3{h, top, -h}}, {0, 0, -1}, {V2{0, v1}, V2{1, v1}, V2{1, v0}, V2{0, v0}});
  quad(m, {V3{h, 0, h}, V3{h, 0, -h}, V3{h, top, -h}, V3{h, top, h}}, {1, 0, 0}, {V2{0, v1}, V2{1, v1}, V2{1, v0}, V2{0, v0}});
  quad(m, {V3{-h, 0, -h}, V3{-h, 0, h}, V3{-h, top, h}, V3{-h, top, -h}}, {-1, 0, 0}, {V2{0, v1}, V2{1, v1}, V2{1, v0}, V2{0, v0}});
  return m;
}

// A card 0.25 m wide and 0.3 m tall standing on y = 0 in the XY plane, facing +Z; the texture
// upright on it (u along +X, v down from the top edge).
Mesh leafCard() {
  constexpr float w = 0.125f, height = 0.3f;
  Mesh m;
  quad(m, {V3{-w, 0, 0}, V3{w, 0, 0}, V3{w, height, 0}, V3{-w, height, 0}}, {0, 0, 1},
       {V2{0, 1}, V2{1, 1}, V2{1, 0}, V2{0, 0}});
  m.tangents.clear();  // no normal map: the leaf needs no tangents
  return m;
}

// ---------------------------------------------------------------------------------------------
// Textures, 256 x 256, 8 bits, encoded as PNG by OpenImageIO in memory.

constexpr int kTextureSize = 256;

std::vector<unsigned char> encodePng(int channels, const std::vector<unsigned char>& pixels, bool srgb) {
  OIIO::ImageSpec spec(kTextureSize, kTextureSize, channels, OIIO::TypeDesc::UINT8);
  if (srgb) spec.attribute("oiio:ColorSpace", "sRGB");
  // Our RGB is what the file holds; OpenImageIO would otherwise divide it by alpha.
  if (channels == 4) spec.attribute("oiio:UnassociatedAlpha", 1);
  spec.attribute("png:compressionLevel", 9);
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  auto out = OIIO::ImageOutput::create("texture.png", &proxy);
  if (!out || !out->supports("ioproxy") || !out->open("texture.png", spec) ||
      !out->write_image(OIIO::TypeDesc::UINT8, pixels.data()) || !out->close()) {
    std::fprintf(stderr, "make_props: cannot encode a PNG: %s\n", out ? out->geterror().c_str() : OIIO::geterror().c_str());
    std::exit(1);
  }
  return bytes;
}

unsigned char byte(double value) { return static_cast<unsigned char>(std::lround(std::clamp(value, 0.0, 1.0) * 255.0)); }

// Checker of 8 x 8 squares (32 pixels) in cream and slate, with a stripe 6 pixels wide at u = 0:
// red on the upper half (v < 0.5), yellow on the lower, so that the seam and the poles show.
std::vector<unsigned char> checkerTexture() {
  std::vector<unsigned char> pixels;
  for (int y = 0; y < kTextureSize; ++y) {
    for (int x = 0; x < kTextureSize; ++x) {
      std::array<unsigned char, 3> c = ((x / 32 + y / 32) % 2 == 0) ? std::array<unsigned char, 3>{224, 214, 190}
                                                                     : std::array<unsigned char, 3>{52, 66, 92};
      if (x < 6) c = y < kTextureSize / 2 ? std::array<unsigned char, 3>{200, 32, 28} : std::array<unsigned char, 3>{236, 190, 30};
      pixels.insert(pixels.end(), c.begin(), c.end());
    }
  }
  return pixels;
}

// Tangent-space normals (glTF: RGB = n * 0.5 + 0.5, +X toward +u, +Y toward the image's top row)
// of an 8 x 8 grid of hemispherical rivets, radius 11 pixels, centred in 32-pixel cells; flat
// between them. 4 x 4 samples per pixel, averaged.
std::vector<unsigned char> rivetNormals() {
  constexpr double kRadius = 11.0;
  std::vector<unsigned char> pixels;
  for (int y = 0; y < kTextureSize; ++y) {
    for (int x = 0; x < kTextureSize; ++x) {
      double sum[3] = {0, 0, 0};
      for (int sy = 0; sy < 4; ++sy) {
        for (int sx = 0; sx < 4; ++sx) {
          const double px = x + (sx + 0.5) / 4, py = y + (sy + 0.5) / 4;
          const double dx = px - (std::floor(px / 32) * 32 + 16), up = (std::floor(py / 32) * 32 + 16) - py;
          const double r2 = dx * dx + up * up;
          if (r2 < kRadius * kRadius) {
            sum[0] += dx / kRadius;
            sum[1] += up / kRadius;
            sum[2] += std::sqrt(kRadius * kRadius - r2) / kRadius;
          } else {
            sum[2] += 1;
          }
        }
      }
      const double length = std::sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
      for (double s : sum) pixels.push_back(byte(s / length * 0.5 + 0.5));
    }
  }
  return pixels;
}

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// A leaf on the card, drawn in the card's metres (x from -0.125 to 0.125, y from 0.3 at the top row
// to 0 at the bottom): a stalk from y = 0.005, an ovate blade with small teeth from y = 0.045 to
// its tip at 0.29, a midrib and side veins. Alpha is its coverage (4 x 4 samples a pixel); outside,
// RGB is the blade's green so that filtering never bleeds a dark fringe.
std::vector<unsigned char> leafTexture() {
  const std::array<double, 3> blade{58, 118, 38}, vein{118, 162, 68}, rib{146, 172, 82};
  std::vector<unsigned char> pixels;
  for (int py = 0; py < kTextureSize; ++py) {
    for (int px = 0; px < kTextureSize; ++px) {
      double covered = 0, rgb[3] = {0, 0, 0};
      for (int sy = 0; sy < 4; ++sy) {
        for (int sx = 0; sx < 4; ++sx) {
          const double x = ((px + (sx + 0.5) / 4) / kTextureSize - 0.5) * 0.25;
          const double y = (1 - (py + (sy + 0.5) / 4) / kTextureSize) * 0.3;
          const double s = (y - 0.045) / 0.245;                  // 0 at the blade's base, 1 at its tip
          const double mid = 0.010 * std::clamp(s, 0.0, 1.0) * std::clamp(s, 0.0, 1.0);  // the tip leans right
          const double across = std::abs(x - mid);
          std::array<double, 3> c = blade;
          bool inside = false;
          if (s > 0 && s < 1) {
            const double halfWidth = 0.100 * std::sin(kPi * std::pow(s, 0.8)) * (1 - 0.05 * std::abs(std::sin(36 * kPi * s)));
            inside = across < halfWidth;
            if (inside) {
              // Side veins run out from the midrib toward the tip, every 2.6 cm.
              const double q = (y - 0.045) - 0.75 * across;
              const double toVein = std::abs(q / 0.026 - std::round(q / 0.026)) * 0.026;
              const double veinWidth = 0.0011 * (1 - across / halfWidth);
              const double k = 1 - smoothstep(veinWidth * 0.5, veinWidth, toVein);
              for (int i = 0; i < 3; ++i) c[std::size_t(i)] += k * (vein[std::size_t(i)] - blade[std::size_t(i)]);
              // Darker toward the rim.
              const double rim = 1 - 0.25 * smoothstep(0.6, 1.0, across / halfWidth);
              for (double& v : c) v *= rim;
            }
          }
          const double ribWidth = 0.0022 * (1.2 - std::clamp(s, 0.0, 1.0));
          if ((s > -0.17 && s < 0.97 && across < ribWidth) || (y > 0.005 && s <= 0 && std::abs(x) < 0.0025)) {
            inside = true;
            c = rib;
          }
          if (inside) {
            covered += 1;
            for (int i = 0; i < 3; ++i) rgb[i] += c[std::size_t(i)];
          }
        }
      }
      for (int i = 0; i < 3; ++i) pixels.push_back(covered > 0 ? byte(rgb[i] / covered / 255) : byte(blade[std::size_t(i)] / 255));
      pixels.push_back(byte(covered / 16));
    }
  }
  return pixels;
}

// ---------------------------------------------------------------------------------------------
// The studio environment: lat-long, 256 x 128, RGB half, ZIP (scenes/env/README.md). Column u and
// row v (pixel centres at (i + 0.5) / 256, (j + 0.5) / 128) see the direction
//   d = (sin(theta) sin(phi), cos(theta), -sin(theta) cos(phi)), phi = 2 pi (u - 0.5), theta = pi v,
// the inverse of u = 0.5 + atan2(d.x, -d.z) / (2 pi), v = acos(d.y) / pi.

V3 envDirection(double u, double v) {
  const double phi = 2 * kPi * (u - 0.5), theta = kPi * v;
  return {float(std::sin(theta) * std::sin(phi)), float(std::cos(theta)), float(-std::sin(theta) * std::cos(phi))};
}

// A rectangular soft box facing the origin, centred at azimuth phi (degrees, as in u above) and
// elevation above the horizon, its full width and height in degrees as seen from the origin.
struct SoftBox {
  double phi, elevation, width, height;
  std::array<double, 3> radiance;
  double seen(V3 d) const {
    const double p = phi * kPi / 180, e = elevation * kPi / 180;
    const V3 c{float(std::cos(e) * std::sin(p)), float(std::sin(e)), float(-std::cos(e) * std::cos(p))};
    const V3 right = normalized(cross(c, V3{0, 1, 0})), up = cross(right, c);
    const double facing = dot(d, c);
    if (facing <= 0) return 0;
    const double a = std::abs(dot(d, right) / facing), b = std::abs(dot(d, up) / facing);
    const double ta = std::tan(width * kPi / 360), tb = std::tan(height * kPi / 360);
    constexpr double kEdge = 0.04;  // soft edges, in the box's plane at distance 1
    const double falloff = 1 - 0.2 * (a / ta) * (a / ta);  // brighter in the middle, as a diffuser is
    return smoothstep(ta + kEdge / 2, ta - kEdge / 2, a) * smoothstep(tb + kEdge / 2, tb - kEdge / 2, b) * falloff;
  }
};

// Camera at +Z looking at -Z: the key box is front-left of the subject (45 degrees left of the
// camera, 35 up), a tall strip box behind it on the right (60 degrees right of straight behind).
const SoftBox kKey{-135, 35, 40, 28, {45.0, 43.2, 40.5}};
const SoftBox kStrip{60, 30, 20, 45, {22.5, 23.75, 25.0}};

std::array<double, 3> studio(V3 d) {
  auto mix = [](const std::array<double, 3>& a, const std::array<double, 3>& b, double t) {
    return std::array<double, 3>{a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t};
  };
  const double y = std::clamp(double(d.y), -1.0, 1.0);
  const std::array<double, 3> floor = mix({0.22, 0.17, 0.12}, {0.09, 0.07, 0.05}, std::sqrt(std::max(0.0, -y)));
  const std::array<double, 3> sky = mix({0.62, 0.66, 0.72}, {0.28, 0.34, 0.45}, std::pow(std::max(0.0, y), 0.6));
  std::array<double, 3> c = mix(floor, sky, smoothstep(-0.02, 0.02, y));
  for (const SoftBox* box : {&kKey, &kStrip}) {
    const double k = box->seen(d);
    for (int i = 0; i < 3; ++i) c[std::size_t(i)] += k * box->radiance[std::size_t(i)];
  }
  return c;
}

bool writeStudio(const std::string& file) {
  constexpr int kWidth = 256, kHeight = 128, kSamples = 4;
  std::vector<float> pixels;
  pixels.reserve(std::size_t(kWidth) * kHeight * 3);
  for (int j = 0; j < kHeight; ++j) {
    for (int i = 0; i < kWidth; ++i) {
      double sum[3] = {0, 0, 0};
      for (int sy = 0; sy < kSamples; ++sy) {
        for (int sx = 0; sx < kSamples; ++sx) {
          const auto c = studio(envDirection((i + (sx + 0.5) / kSamples) / kWidth, (j + (sy + 0.5) / kSamples) / kHeight));
          for (int k = 0; k < 3; ++k) sum[k] += c[std::size_t(k)];
        }
      }
      for (double s : sum) pixels.push_back(float(s / (kSamples * kSamples)));
    }
  }
  OIIO::ImageSpec spec(kWidth, kHeight, 3, OIIO::TypeDesc::HALF);
  spec.attribute("compression", "zip");
  spec.attribute("oiio:ColorSpace", "Linear");
  // OpenImageIO stamps the time of writing (as capDate) unless told a DateTime: give it none, so
  // that every run writes the same bytes.
  spec.attribute("DateTime", "");
  auto out = OIIO::ImageOutput::create(file);
  if (!out || !out->open(file, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) || !out->close()) {
    std::fprintf(stderr, "make_props: cannot write %s: %s\n", file.c_str(), out ? out->geterror().c_str() : OIIO::geterror().c_str());
    return false;
  }
  std::printf("%s: %dx%d RGB half, ZIP\n", file.c_str(), kWidth, kHeight);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "scenes/props";
  const std::string envDir = argc > 2 ? argv[2] : (std::filesystem::path(dir).parent_path() / "env").string();
  const double red[3] = {0.55, 0.06, 0.04}, clear[3] = {0.78, 0.86, 0.90};
  if (!write(apple(), "apple", plainLook(red, 0.35), dir + "/apple.glb") ||
      !write(glass(), "glass", plainLook(clear, 0.08), dir + "/glass.glb")) {
    return 1;
  }

  const Mesh ball = checkerBall(), tile = bumpyTile(), card = leafCard();
  if (!facesAgreeWithNormals(ball, "checker_ball") || !facesAgreeWithNormals(tile, "bumpy_tile") ||
      !facesAgreeWithNormals(card, "leaf_card")) {
    return 1;
  }
  Look checker;
  checker.roughness = 0.45;
  checker.baseColorPng = encodePng(3, checkerTexture(), true);
  Look bumpy;
  bumpy.colour = {0.6, 0.62, 0.66, 1.0};
  bumpy.metallic = 1.0;
  bumpy.roughness = 0.35;
  bumpy.normalPng = encodePng(3, rivetNormals(), false);
  Look leaf;
  leaf.roughness = 0.6;
  leaf.baseColorPng = encodePng(4, leafTexture(), true);
  leaf.mask = true;
  leaf.doubleSided = true;
  if (!write(ball, "checker_ball", checker, dir + "/checker_ball.glb") ||
      !write(tile, "bumpy_tile", bumpy, dir + "/bumpy_tile.glb") ||
      !write(card, "leaf_card", leaf, dir + "/leaf_card.glb")) {
    return 1;
  }

  std::error_code ec;
  std::filesystem::create_directories(envDir, ec);
  return writeStudio(envDir + "/studio.exr") ? 0 : 1;
}
