#include "grasp/intersection.h"

#include "grasp/contact.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

namespace hf::grasp {

Solid makeSolid(const mesh::Model& object, const Mat44f& objectToWorld) {
  Solid solid;
  for (const mesh::TriangleMesh& mesh : object.meshes) {
    const auto base = static_cast<std::uint32_t>(solid.positions.size());
    for (const Vec3f& p : mesh.positions) {
      solid.positions.push_back(transformPoint(objectToWorld, p));
      solid.bounds.extendBy(solid.positions.back());
    }
    for (std::uint32_t i : mesh.indices) solid.indices.push_back(base + i);
  }
  return solid;
}

double windingNumber(const Solid& solid, const Vec3f& p) {
  // Van Oosterom and Strackee's solid angle of each triangle, in double: tan(omega / 2) =
  // a . (b x c) / (|a||b||c| + (a.b)|c| + (b.c)|a| + (c.a)|b|).
  double total = 0;
  for (std::size_t t = 0; t + 2 < solid.indices.size(); t += 3) {
    const Vec3f fa = solid.positions[solid.indices[t]] - p, fb = solid.positions[solid.indices[t + 1]] - p,
                fc = solid.positions[solid.indices[t + 2]] - p;
    const Vec3d a(fa.x, fa.y, fa.z), b(fb.x, fb.y, fb.z), c(fc.x, fc.y, fc.z);
    const double la = a.length(), lb = b.length(), lc = c.length();
    const double numerator = a ^ (b % c);
    const double denominator = la * lb * lc + (a ^ b) * lc + (b ^ c) * la + (c ^ a) * lb;
    total += 2.0 * std::atan2(numerator, denominator);
  }
  return total / (4.0 * M_PI);
}

float distanceToSurface(const Solid& solid, const Vec3f& p) {
  float nearest = std::numeric_limits<float>::infinity();
  nearestFacet(solid, p, &nearest);
  return nearest;
}

long nearestFacet(const Solid& solid, const Vec3f& p, float* distance) {
  float nearest = std::numeric_limits<float>::infinity();
  long facet = -1;
  for (std::size_t t = 0; t + 2 < solid.indices.size(); t += 3) {
    const float d = pointTriangleDistance(p, solid.positions[solid.indices[t]], solid.positions[solid.indices[t + 1]], solid.positions[solid.indices[t + 2]]);
    if (d < nearest) {
      nearest = d;
      facet = static_cast<long>(t / 3);
    }
  }
  if (distance) *distance = nearest;
  return facet;
}

std::vector<Penetration> penetrations(const Solid& solid, std::span<const Vec3f> positions, std::span<const std::uint32_t> subset) {
  const std::size_t count = subset.empty() ? positions.size() : subset.size();
  std::vector<float> depth(count, -1.0f);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 64), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const std::size_t v = subset.empty() ? i : subset[i];
      if (v >= positions.size() || !solid.bounds.intersects(positions[v])) continue;
      if (windingNumber(solid, positions[v]) > 0.5) depth[i] = distanceToSurface(solid, positions[v]);
    }
  });
  std::vector<Penetration> out;
  for (std::size_t i = 0; i < count; ++i)
    if (depth[i] >= 0) out.push_back({static_cast<std::uint32_t>(subset.empty() ? i : subset[i]), depth[i]});
  return out;
}

}  // namespace hf::grasp
