// What the mesh-stage tests (glTF loader, primitives) share: vector comparison, a triangle's
// normal, the well-formedness of a mesh, and EXPECT_CONTAINS.
#pragma once

#include "mesh/mesh.h"

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace hf::mesh::testing {

inline constexpr float kEps = 1e-5f;

// Evaluates `haystack` once (it is often a loadError() call).
#define EXPECT_CONTAINS(haystack, needle)                                                                  \
  do {                                                                                                     \
    const std::string hfHaystack = (haystack);                                                            \
    EXPECT_NE(hfHaystack.find(needle), std::string::npos) << "\"" << hfHaystack << "\" lacks \"" << (needle) << "\""; \
  } while (false)

inline void expectNear(const Vec3f& actual, const Vec3f& expected, float tolerance = kEps) {
  EXPECT_NEAR(actual.x, expected.x, tolerance) << "actual " << actual << " expected " << expected;
  EXPECT_NEAR(actual.y, expected.y, tolerance) << "actual " << actual << " expected " << expected;
  EXPECT_NEAR(actual.z, expected.z, tolerance) << "actual " << actual << " expected " << expected;
}

inline Vec3f triangleNormal(const TriangleMesh& mesh, std::size_t triangle) {
  const Vec3f& a = mesh.positions[mesh.indices[3 * triangle]];
  const Vec3f& b = mesh.positions[mesh.indices[3 * triangle + 1]];
  const Vec3f& c = mesh.positions[mesh.indices[3 * triangle + 2]];
  return (b - a) % (c - a);  // counter-clockwise winding: points to the front
}

// Every index in range, and (when present) one unit normal per position.
inline void expectWellFormed(const TriangleMesh& mesh) {
  EXPECT_EQ(mesh.indices.size() % 3, 0u);
  for (std::uint32_t i : mesh.indices) ASSERT_LT(i, mesh.positions.size());
  if (!mesh.normals.empty()) {
    ASSERT_EQ(mesh.normals.size(), mesh.positions.size());
    for (const Vec3f& n : mesh.normals) EXPECT_NEAR(n.length(), 1.0f, 1e-5f);
  }
}

}  // namespace hf::mesh::testing
