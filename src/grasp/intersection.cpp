#include "grasp/intersection.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace hf::grasp {

Vec3f closestPointOnTriangle(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  // Ericson, Real-Time Collision Detection 5.1.5: the closest point by Voronoi regions.
  const Vec3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab ^ ap, d2 = ac ^ ap;
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3f bp = p - b;
  const float d3 = ab ^ bp, d4 = ac ^ bp;
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3f cp = p - c;
  const float d5 = ab ^ cp, d6 = ac ^ cp;
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const float denominator = 1.0f / (va + vb + vc);
  return a + ab * (vb * denominator) + ac * (vc * denominator);
}

float pointTriangleDistance(const Vec3f& p, const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  return (p - closestPointOnTriangle(p, a, b, c)).length();
}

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

double segmentDistance(const Vec3d& a0, const Vec3d& a1, const Vec3d& b0, const Vec3d& b1) {
  const Vec3d d1 = a1 - a0, d2 = b1 - b0, r = a0 - b0;
  const double a = d1 ^ d1, e = d2 ^ d2, f = d2 ^ r;
  double sA = 0, tB = 0;
  if (a <= 1e-18 && e <= 1e-18) return r.length();
  if (a <= 1e-18) {
    tB = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1 ^ r;
    if (e <= 1e-18) {
      sA = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1 ^ d2, denom = a * e - b * b;
      sA = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      tB = (b * sA + f) / e;
      if (tB < 0) tB = 0, sA = std::clamp(-c / a, 0.0, 1.0);
      else if (tB > 1) tB = 1, sA = std::clamp((b - c) / a, 0.0, 1.0);
    }
  }
  return ((a0 + d1 * sA) - (b0 + d2 * tB)).length();
}

}  // namespace hf::grasp
