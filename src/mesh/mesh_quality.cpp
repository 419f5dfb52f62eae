#include "mesh/mesh_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace hf::mesh {
namespace {

Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }

void requireTriangles(std::size_t vertexCount, std::span<const std::uint32_t> indices, const char* what) {
  if (indices.size() % 3 != 0)
    throw std::invalid_argument(std::string(what) + ": the index count " + std::to_string(indices.size()) + " is not a multiple of 3");
  for (std::size_t i = 0; i < indices.size(); ++i)
    if (indices[i] >= vertexCount)
      throw std::invalid_argument(std::string(what) + ": index " + std::to_string(i) + " is " + std::to_string(indices[i]) + ", but there are only " +
                                  std::to_string(vertexCount) + " vertices");
}

void requireMask(std::size_t count, std::span<const std::uint8_t> mask, const char* what, const char* of) {
  if (!mask.empty() && mask.size() != count)
    throw std::invalid_argument(std::string(what) + ": the mask has " + std::to_string(mask.size()) + " entries for " + std::to_string(count) + " " + of);
}

// The angle at corner a of triangle abc, in radians; 0 when an edge from a has no length.
double cornerAngle(const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d u = b - a, v = c - a;
  const double lu = u.length(), lv = v.length();
  if (lu == 0 || lv == 0) return 0;
  // atan2 of |u x v| and u . v: accurate for the tiny angles of slivers, where acos is not.
  return std::atan2((u % v).length(), u ^ v);
}

constexpr double kDegrees = 180.0 / std::numbers::pi;

}  // namespace

AngleSummary summarizeAngles(std::span<const float> degrees) {
  std::vector<float> sorted;
  sorted.reserve(degrees.size());
  for (float d : degrees)
    if (!std::isnan(d)) sorted.push_back(d);
  AngleSummary summary;
  summary.count = sorted.size();
  if (sorted.empty()) return summary;
  std::sort(sorted.begin(), sorted.end());
  auto rank = [&](double percent) {
    const double at = std::ceil(percent / 100.0 * static_cast<double>(sorted.size()));
    const std::size_t index = static_cast<std::size_t>(std::clamp(at, 1.0, static_cast<double>(sorted.size()))) - 1;
    return static_cast<double>(sorted[index]);
  };
  summary.min = sorted.front();
  summary.max = sorted.back();
  summary.p1 = rank(1);
  summary.median = rank(50);
  summary.p95 = rank(95);
  summary.p99 = rank(99);
  return summary;
}

double minimumAngleDegrees(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  const Vec3d p = toDouble(a), q = toDouble(b), r = toDouble(c);
  if ((q - p) % (r - p) == Vec3d(0)) return 0;  // a zero-length edge or collinear corners
  const double angles[3] = {cornerAngle(p, q, r), cornerAngle(q, r, p), cornerAngle(r, p, q)};
  return *std::min_element(std::begin(angles), std::end(angles)) * kDegrees;
}

std::vector<float> minimumAngles(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices) {
  requireTriangles(positions.size(), indices, "minimumAngles");
  std::vector<float> out(indices.size() / 3);
  for (std::size_t t = 0; t < out.size(); ++t)
    out[t] = static_cast<float>(minimumAngleDegrees(positions[indices[3 * t]], positions[indices[3 * t + 1]], positions[indices[3 * t + 2]]));
  return out;
}

TriangleQuality triangleQuality(std::span<const float> minAngles, std::span<const std::uint8_t> triangleMask, double thresholdDegrees) {
  requireMask(minAngles.size(), triangleMask, "triangleQuality", "triangles");
  std::vector<float> chosen;
  TriangleQuality quality;
  for (std::size_t t = 0; t < minAngles.size(); ++t) {
    if (!triangleMask.empty() && !triangleMask[t]) continue;
    chosen.push_back(minAngles[t]);
    if (minAngles[t] < thresholdDegrees) ++quality.slivers;
  }
  quality.triangles = chosen.size();
  quality.sliverShare = chosen.empty() ? 0.0 : static_cast<double>(quality.slivers) / static_cast<double>(chosen.size());
  quality.minimumAngle = summarizeAngles(chosen);
  return quality;
}

std::vector<float> shadingNormalDeviation(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                                          const VertexTriangles& adjacency, std::span<const Vec3f> normals) {
  requireTriangles(positions.size(), indices, "shadingNormalDeviation");
  if (normals.size() != positions.size())
    throw std::invalid_argument("shadingNormalDeviation: " + std::to_string(normals.size()) + " normals for " + std::to_string(positions.size()) +
                                " vertices");
  if (adjacency.offsets.size() != positions.size() + 1 || adjacency.offsets.back() != adjacency.triangles.size())
    throw std::invalid_argument("shadingNormalDeviation: the adjacency is not of these vertices");
  const std::size_t triangleCount = indices.size() / 3;
  std::vector<Vec3d> faces(triangleCount);
  for (std::size_t t = 0; t < triangleCount; ++t) {
    const Vec3d a = toDouble(positions[indices[3 * t]]);
    faces[t] = (toDouble(positions[indices[3 * t + 1]]) - a) % (toDouble(positions[indices[3 * t + 2]]) - a);
  }
  std::vector<float> out(positions.size(), std::numeric_limits<float>::quiet_NaN());
  for (std::size_t v = 0; v < positions.size(); ++v) {
    Vec3d geometric(0);
    for (std::uint32_t k = adjacency.offsets[v]; k < adjacency.offsets[v + 1]; ++k) {
      const std::uint32_t t = adjacency.triangles[k];
      if (t >= triangleCount) throw std::invalid_argument("shadingNormalDeviation: the adjacency names a triangle beyond the mesh");
      geometric += faces[t];
    }
    const Vec3d shading = toDouble(normals[v]);
    const double lg = geometric.length(), ls = shading.length();
    if (!(lg > 0) || !(ls > 0) || !std::isfinite(ls) || !std::isfinite(lg)) continue;
    out[v] = static_cast<float>(std::atan2((geometric % shading).length(), geometric ^ shading) * kDegrees);
  }
  return out;
}

std::vector<std::uint8_t> verticesOfTriangles(std::size_t vertexCount, std::span<const std::uint32_t> indices,
                                              std::span<const std::uint8_t> triangleMask) {
  requireTriangles(vertexCount, indices, "verticesOfTriangles");
  requireMask(indices.size() / 3, triangleMask, "verticesOfTriangles", "triangles");
  std::vector<std::uint8_t> out(vertexCount, 0);
  for (std::size_t t = 0; t < indices.size() / 3; ++t)
    if (triangleMask.empty() || triangleMask[t])
      for (int c = 0; c < 3; ++c) out[indices[3 * t + c]] = 1;
  return out;
}

std::vector<float> maskedValues(std::span<const float> perVertex, std::span<const std::uint8_t> vertexMask) {
  requireMask(perVertex.size(), vertexMask, "maskedValues", "values");
  std::vector<float> out;
  for (std::size_t v = 0; v < perVertex.size(); ++v)
    if (vertexMask.empty() || vertexMask[v]) out.push_back(perVertex[v]);
  return out;
}

std::size_t regionSelfIntersectingPairs(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices, double cellSize,
                                        std::span<const std::uint8_t> triangleMask) {
  requireTriangles(positions.size(), indices, "regionSelfIntersectingPairs");
  const std::size_t n = indices.size() / 3;
  requireMask(n, triangleMask, "regionSelfIntersectingPairs", "triangles");
  if (triangleMask.empty()) return selfIntersectingPairs(positions, indices, cellSize);
  // The masked triangles' common box (non-finite positions: selfIntersectingPairs says so below).
  Vec3f lo(std::numeric_limits<float>::max()), hi(std::numeric_limits<float>::lowest());
  auto boxOf = [&](std::size_t t, Vec3f& a, Vec3f& b) {
    a = b = positions[indices[3 * t]];
    for (int c = 1; c < 3; ++c) {
      const Vec3f& p = positions[indices[3 * t + c]];
      for (int k = 0; k < 3; ++k) {
        a[k] = std::min(a[k], p[k]);
        b[k] = std::max(b[k], p[k]);
      }
    }
  };
  bool any = false;
  for (std::size_t t = 0; t < n; ++t) {
    if (!triangleMask[t]) continue;
    any = true;
    Vec3f a, b;
    boxOf(t, a, b);
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], a[k]);
      hi[k] = std::max(hi[k], b[k]);
    }
  }
  if (!any) return 0;
  std::vector<std::uint32_t> subIndices;
  std::vector<std::uint8_t> subMask;
  for (std::size_t t = 0; t < n; ++t) {
    Vec3f a, b;
    boxOf(t, a, b);
    // NaN fails every comparison: such a triangle is kept, and selfIntersectingPairs rejects it.
    const bool outside = a.x > hi.x || a.y > hi.y || a.z > hi.z || b.x < lo.x || b.y < lo.y || b.z < lo.z;
    if (!triangleMask[t] && outside) continue;
    subIndices.insert(subIndices.end(), {indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]});
    subMask.push_back(triangleMask[t] ? 1 : 0);
  }
  return selfIntersectingPairs(positions, subIndices, cellSize, subMask);
}

}  // namespace hf::mesh
