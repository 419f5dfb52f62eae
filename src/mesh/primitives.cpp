#include "mesh/primitives.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

namespace hf::mesh {
namespace {

// Formats with full precision so that e.g. a 1e-40 radius is not printed as 0.
std::string describe(float value) {
  std::ostringstream out;
  out.precision(9);
  out << value;
  return out.str();
}

void requirePositiveFinite(float value, const char* what) {
  if (!(std::isfinite(value) && value > 0.0f)) {
    throw AssetError(std::string(what) + " must be positive and finite, got " + describe(value));
  }
}

}  // namespace

TriangleMesh makeSphere(float radius, int segments) {
  requirePositiveFinite(radius, "SPHERE radius");
  if (segments < 3) throw AssetError("SPHERE needs at least 3 segments, got " + std::to_string(segments));
  // Bound the size so that vertex counts stay far from 32-bit index overflow.
  if (segments > 8192) throw AssetError("SPHERE allows at most 8192 segments, got " + std::to_string(segments));
  const int stacks = std::max(2, segments / 2);

  TriangleMesh mesh;
  mesh.name = "sphere";
  // Vertex 0 is the north pole (+Y), then rings 1 .. stacks-1 of `segments` vertices each, then the
  // south pole. The unit direction doubles as the normal.
  auto addVertex = [&](const Vec3f& direction) {
    mesh.normals.push_back(direction);
    mesh.positions.push_back(direction * radius);
  };
  addVertex(Vec3f(0.0f, 1.0f, 0.0f));
  for (int ring = 1; ring < stacks; ++ring) {
    const float theta = kPi * float(ring) / float(stacks);  // from +Y
    for (int slice = 0; slice < segments; ++slice) {
      const float phi = 2.0f * kPi * float(slice) / float(segments);  // from +Z towards +X
      addVertex(Vec3f(std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi)));
    }
  }
  addVertex(Vec3f(0.0f, -1.0f, 0.0f));

  const auto north = std::uint32_t(0);
  const auto south = std::uint32_t(mesh.positions.size() - 1);
  auto ringVertex = [&](int ring, int slice) {
    return std::uint32_t(1 + (ring - 1) * segments + slice % segments);  // slices wrap: one seam-free ring
  };
  auto addTriangle = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    mesh.indices.insert(mesh.indices.end(), {a, b, c});
  };
  // Going down (increasing theta) then around (increasing phi) is counter-clockwise seen from
  // outside: d/dtheta x d/dphi points outwards.
  for (int slice = 0; slice < segments; ++slice) {
    addTriangle(north, ringVertex(1, slice), ringVertex(1, slice + 1));
  }
  for (int ring = 1; ring + 1 < stacks; ++ring) {
    for (int slice = 0; slice < segments; ++slice) {
      const std::uint32_t a = ringVertex(ring, slice), b = ringVertex(ring + 1, slice);
      const std::uint32_t c = ringVertex(ring + 1, slice + 1), d = ringVertex(ring, slice + 1);
      addTriangle(a, b, c);
      addTriangle(a, c, d);
    }
  }
  for (int slice = 0; slice < segments; ++slice) {
    addTriangle(ringVertex(stacks - 1, slice), south, ringVertex(stacks - 1, slice + 1));
  }
  return mesh;
}

TriangleMesh makeBox(Vec3f size) {
  requirePositiveFinite(size.x, "BOX x size");
  requirePositiveFinite(size.y, "BOX y size");
  requirePositiveFinite(size.z, "BOX z size");
  const Vec3f half = size * 0.5f;

  TriangleMesh mesh;
  mesh.name = "box";
  // Each face: outward normal n and in-plane axes u, v with u x v = n, so the corners
  // -u-v, +u-v, +u+v, -u+v run counter-clockwise seen from outside.
  struct Face {
    Vec3f normal, u, v;
  };
  const Vec3f x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  const Face faces[6] = {{x, y, z}, {-x, z, y}, {y, z, x}, {-y, x, z}, {z, x, y}, {-z, y, x}};
  for (const Face& face : faces) {
    const auto first = std::uint32_t(mesh.positions.size());
    const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (const auto& corner : corners) {
      const Vec3f unit = face.normal + face.u * corner[0] + face.v * corner[1];  // a corner of the unit cube
      mesh.positions.emplace_back(unit.x * half.x, unit.y * half.y, unit.z * half.z);
      mesh.normals.push_back(face.normal);
    }
    mesh.indices.insert(mesh.indices.end(), {first, first + 1, first + 2, first, first + 2, first + 3});
  }
  return mesh;
}

TriangleMesh makeCylinder(float radius, float height, int segments) {
  requirePositiveFinite(radius, "CYLINDER radius");
  requirePositiveFinite(height, "CYLINDER height");
  if (segments < 3) throw AssetError("CYLINDER needs at least 3 segments, got " + std::to_string(segments));
  if (segments > 8192) throw AssetError("CYLINDER allows at most 8192 segments, got " + std::to_string(segments));
  const float top = 0.5f * height, bottom = -0.5f * height;
  TriangleMesh mesh;
  mesh.name = "cylinder";
  // The unit direction of longitude `slice`, from +Z towards +X (as the sphere's).
  auto around = [&](int slice) {
    const float phi = 2.0f * kPi * float(slice % segments) / float(segments);
    return Vec3f(std::sin(phi), 0.0f, std::cos(phi));
  };
  const auto n = std::uint32_t(segments);
  // Vertices: the side's bottom ring (0 .. n-1) and top ring (n .. 2n-1) with radial normals, then
  // each cap's centre and ring with the axis for normal: the top's (2n, then 2n+1 ..), the bottom's.
  for (float y : {bottom, top})
    for (int s = 0; s < segments; ++s) {
      mesh.positions.push_back(around(s) * radius + Vec3f(0, y, 0));
      mesh.normals.push_back(around(s));
    }
  for (float y : {top, bottom}) {
    const Vec3f normal(0, y > 0 ? 1.0f : -1.0f, 0);
    mesh.positions.emplace_back(0.0f, y, 0.0f);
    mesh.normals.push_back(normal);
    for (int s = 0; s < segments; ++s) {
      mesh.positions.push_back(around(s) * radius + Vec3f(0, y, 0));
      mesh.normals.push_back(normal);
    }
  }
  auto addTriangle = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) { mesh.indices.insert(mesh.indices.end(), {a, b, c}); };
  // Counter-clockwise seen from outside: down (-Y) then around (increasing phi) points outwards on
  // the side; around from the centre points up, so the top's fan goes with phi, the bottom's against.
  for (std::uint32_t s = 0; s < n; ++s) {
    const std::uint32_t b0 = s, b1 = (s + 1) % n, t0 = n + s, t1 = n + (s + 1) % n;
    addTriangle(t0, b0, b1);
    addTriangle(t0, b1, t1);
  }
  const std::uint32_t topCentre = 2 * n, bottomCentre = 3 * n + 1;
  for (std::uint32_t s = 0; s < n; ++s) addTriangle(topCentre, topCentre + 1 + s, topCentre + 1 + (s + 1) % n);
  for (std::uint32_t s = 0; s < n; ++s) addTriangle(bottomCentre, bottomCentre + 1 + (s + 1) % n, bottomCentre + 1 + s);
  return mesh;
}

TriangleMesh makePlane(float size) {
  requirePositiveFinite(size, "PLANE size");
  const float h = size * 0.5f;
  TriangleMesh mesh;
  mesh.name = "plane";
  // u = +Z, v = +X (u x v = +Y): corners -u-v, +u-v, +u+v, -u+v, counter-clockwise from above.
  mesh.positions = {Vec3f(-h, 0, -h), Vec3f(-h, 0, h), Vec3f(h, 0, h), Vec3f(h, 0, -h)};
  mesh.normals.assign(4, Vec3f(0, 1, 0));
  mesh.indices = {0, 1, 2, 0, 2, 3};
  return mesh;
}

Imath::Box3f bounds(const TriangleMesh& mesh) {
  Imath::Box3f box;  // Imath's default box is empty
  for (const Vec3f& p : mesh.positions) box.extendBy(p);
  return box;
}

Imath::Box3f bounds(const Model& model) {
  Imath::Box3f box;
  for (const TriangleMesh& mesh : model.meshes) box.extendBy(bounds(mesh));
  return box;
}

}  // namespace hf::mesh
