#include "mesh/mesh_analysis.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace hf::mesh {
namespace {

Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }

// The shared precondition of the throwing functions: whole triangles, every index names a vertex.
void requireTriangles(std::size_t vertexCount, std::span<const std::uint32_t> indices, const char* what) {
  if (indices.size() % 3 != 0) {
    std::string message(what);
    message.append(": the index count ").append(std::to_string(indices.size())).append(" is not a multiple of 3");
    throw std::invalid_argument(message);
  }
  for (std::size_t i = 0; i < indices.size(); ++i) {
    if (indices[i] >= vertexCount) {
      std::string message(what);
      message.append(": index ").append(std::to_string(i)).append(" is ").append(std::to_string(indices[i]));
      message.append(", but there are only ").append(std::to_string(vertexCount)).append(" vertices");
      throw std::invalid_argument(message);
    }
  }
}

// ---- Self-intersection predicates --------------------------------------------------------------------------

// Six times the signed volume of the tetrahedron abcd: > 0 when d is below the plane of abc seen with
// abc counter-clockwise.
double orient(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& d) { return (a - d) ^ ((b - d) % (c - d)); }

// Does segment pq properly cross triangle abc? p and q strictly on opposite sides of the plane, and the
// segment's line strictly inside the three edges (so touching is not crossing).
bool segmentCrossesTriangle(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const double op = orient(a, b, c, p), oq = orient(a, b, c, q);
  if (!((op > 0 && oq < 0) || (op < 0 && oq > 0))) return false;
  const double s1 = orient(p, q, a, b), s2 = orient(p, q, b, c), s3 = orient(p, q, c, a);
  return (s1 > 0 && s2 > 0 && s3 > 0) || (s1 < 0 && s2 < 0 && s3 < 0);
}

// Two non-coplanar triangles that intersect properly always have an edge of one crossing the other.
bool trianglesIntersect(const std::array<Vec3d, 3>& t, const std::array<Vec3d, 3>& u) {
  for (std::size_t e = 0; e < 3; ++e) {
    if (segmentCrossesTriangle(t[e], t[(e + 1) % 3], u[0], u[1], u[2])) return true;
    if (segmentCrossesTriangle(u[e], u[(e + 1) % 3], t[0], t[1], t[2])) return true;
  }
  return false;
}

// The grid packs a cell's three coordinates into one 64-bit key, 21 bits each.
constexpr double kMaxCellsPerAxis = double((1u << 21) - 2);

bool overlaps(std::span<const Vec3f> a, std::span<const Vec3f> b) {
  if (a.empty() || b.empty()) return false;
  const std::less<const Vec3f*> less;  // total order even across unrelated arrays
  return less(a.data(), b.data() + b.size()) && less(b.data(), a.data() + a.size());
}

// True when some value is >= limit. A flag reduction without branches, which vectorises (an
// unsigned max does not, on baseline x86-64): the per-frame jobs' Validate() scans whole index
// arrays with it (also built for AVX2, chosen at load time: 8 values at a time instead of 4).
__attribute__((target_clones("avx2", "default"))) bool anyAtOrAbove(std::span<const std::uint32_t> values, std::size_t limit) {
  if (limit > std::numeric_limits<std::uint32_t>::max()) return false;
  const auto bound = static_cast<std::uint32_t>(limit);
  std::uint32_t any = 0;
  for (std::uint32_t value : values) any |= static_cast<std::uint32_t>(value >= bound);
  return any != 0;
}

}  // namespace

// ---- Volume ---------------------------------------------------------------------------------------------------

double signedVolume(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices) {
  requireTriangles(positions.size(), indices, "signedVolume");
  double volume = 0;
  for (std::size_t t = 0; t < indices.size(); t += 3) {
    const Vec3d a = toDouble(positions[indices[t]]), b = toDouble(positions[indices[t + 1]]);
    const Vec3d c = toDouble(positions[indices[t + 2]]);
    volume += a ^ (b % c);
  }
  return volume / 6.0;
}

double signedVolume(const TriangleMesh& mesh) { return signedVolume(mesh.positions, mesh.indices); }

// ---- Self-intersection ------------------------------------------------------------------------------------------

// Long: the broad phase's steps (boxes, cell size, sorted cell entries, cell ranges, the exact pair
// count) hand large arrays from one to the next; each step is commented, in order.
std::size_t selfIntersectingPairs(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                                  double cellSize, std::span<const std::uint8_t> triangleMask) {
  return selfIntersectingPairList(positions, indices, cellSize, triangleMask).size();
}

// Long: one grid pass (bounding boxes, cell budget, sorted cell entries, per-cell exact tests); split
// into helpers it would pass the same six arrays around.
std::vector<TrianglePair> selfIntersectingPairList(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices,
                                                   double cellSize, std::span<const std::uint8_t> triangleMask) {
  if (!(std::isfinite(cellSize) && cellSize > 0)) {
    std::string message("selfIntersectingPairs: the cell size must be positive and finite, got ");
    throw std::invalid_argument(message.append(std::to_string(cellSize)));
  }
  requireTriangles(positions.size(), indices, "selfIntersectingPairs");
  const std::size_t n = indices.size() / 3;
  if (!triangleMask.empty() && triangleMask.size() != n) {
    std::string message("selfIntersectingPairs: the mask has ");
    message.append(std::to_string(triangleMask.size())).append(" entries for ").append(std::to_string(n)).append(" triangles");
    throw std::invalid_argument(message);
  }
  if (n < 2) return {};

  // Bounding boxes of the triangles, and of everything.
  std::vector<Vec3d> lo(n), hi(n);
  Vec3d gmin(std::numeric_limits<double>::max()), gmax(std::numeric_limits<double>::lowest());
  for (std::size_t t = 0; t < n; ++t) {
    lo[t] = Vec3d(std::numeric_limits<double>::max());
    hi[t] = Vec3d(std::numeric_limits<double>::lowest());
    for (std::size_t c = 0; c < 3; ++c) {
      const Vec3f& pf = positions[indices[3 * t + c]];
      if (!(std::isfinite(pf.x) && std::isfinite(pf.y) && std::isfinite(pf.z))) {
        std::string message("selfIntersectingPairs: vertex ");
        message.append(std::to_string(indices[3 * t + c])).append(" of triangle ").append(std::to_string(t));
        throw std::invalid_argument(message.append(" is not finite"));
      }
      const Vec3d p = toDouble(pf);
      for (int a = 0; a < 3; ++a) {
        lo[t][a] = std::min(lo[t][a], p[a]);
        hi[t][a] = std::max(hi[t][a], p[a]);
      }
    }
    for (int a = 0; a < 3; ++a) {
      gmin[a] = std::min(gmin[a], lo[t][a]);
      gmax[a] = std::max(gmax[a], hi[t][a]);
    }
  }

  // The cell size actually used: the caller's, doubled until the keys fit in 21 bits per axis and the
  // cell entries stay within a budget (a tiny cell would otherwise make a big triangle cover millions
  // of cells). The count does not depend on the cell size, only the time does.
  double cell = cellSize;
  for (int a = 0; a < 3; ++a)
    while ((gmax[a] - gmin[a]) / cell >= kMaxCellsPerAxis) cell *= 2;
  auto cellOf = [&](const Vec3d& p) {
    return std::array<std::uint64_t, 3>{std::uint64_t((p.x - gmin.x) / cell), std::uint64_t((p.y - gmin.y) / cell),
                                        std::uint64_t((p.z - gmin.z) / cell)};
  };
  auto key = [](const std::array<std::uint64_t, 3>& c) { return (c[0] << 42) | (c[1] << 21) | c[2]; };
  std::vector<std::uint64_t> first(n + 1);  // triangle t's entries are [first[t], first[t + 1])
  const std::uint64_t budget = std::max<std::uint64_t>(std::uint64_t(64) * n, std::uint64_t(1) << 22);
  for (;;) {
    std::uint64_t total = 0;
    for (std::size_t t = 0; t < n && total <= budget; ++t) {
      const auto a = cellOf(lo[t]), b = cellOf(hi[t]);
      first[t] = total;
      total += (b[0] - a[0] + 1) * (b[1] - a[1] + 1) * (b[2] - a[2] + 1);  // <= 2^63: no overflow
    }
    if (total <= budget) {
      first[n] = total;
      break;
    }
    cell *= 2;
  }

  // (cell key, triangle) entries, sorted by cell then triangle: a total order, so the sorted array (and
  // everything after it) is the same for any thread count.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> entries(first[n]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t t = range.begin(); t != range.end(); ++t) {
      const auto a = cellOf(lo[t]), b = cellOf(hi[t]);
      std::size_t e = first[t];
      for (std::uint64_t x = a[0]; x <= b[0]; ++x)
        for (std::uint64_t y = a[1]; y <= b[1]; ++y)
          for (std::uint64_t z = a[2]; z <= b[2]; ++z) entries[e++] = {key({x, y, z}), static_cast<std::uint32_t>(t)};
    }
  });
  tbb::parallel_sort(entries.begin(), entries.end());

  // The cells holding at least two triangles, as [cells[i], cells[i + 1]) ranges of entries.
  std::vector<std::size_t> cells;  // begin of each such cell, then the end of the last one
  std::vector<std::size_t> ends;
  for (std::size_t begin = 0; begin < entries.size();) {
    std::size_t end = begin + 1;
    while (end < entries.size() && entries[end].first == entries[begin].first) ++end;
    if (end - begin >= 2) {
      cells.push_back(begin);
      ends.push_back(end);
    }
    begin = end;
  }

  auto cellPairs = [&](std::size_t begin, std::size_t end, std::vector<TrianglePair>& found) {
    const std::uint64_t here = entries[begin].first;
    for (std::size_t i = begin; i < end; ++i) {
      const std::uint32_t t = entries[i].second;
      for (std::size_t j = i + 1; j < end; ++j) {
        const std::uint32_t u = entries[j].second;
        if (!triangleMask.empty() && triangleMask[t] == 0 && triangleMask[u] == 0) continue;
        bool overlap = true;
        Vec3d overlapLo;
        for (int a = 0; a < 3; ++a) {
          overlap = overlap && lo[t][a] <= hi[u][a] && lo[u][a] <= hi[t][a];
          overlapLo[a] = std::max(lo[t][a], lo[u][a]);
        }
        // Each pair is tested in one cell only: the one holding the low corner of their boxes' overlap.
        if (!overlap || key(cellOf(overlapLo)) != here) continue;
        bool shared = false;
        for (std::size_t a = 0; a < 3; ++a)
          for (std::size_t b = 0; b < 3; ++b) shared = shared || indices[3 * t + a] == indices[3 * u + b];
        if (shared) continue;
        std::array<Vec3d, 3> pt, pu;
        for (std::size_t c = 0; c < 3; ++c) {
          pt[c] = toDouble(positions[indices[3 * t + c]]);
          pu[c] = toDouble(positions[indices[3 * u + c]]);
        }
        if (trianglesIntersect(pt, pu)) found.push_back({std::min(t, u), std::max(t, u)});
      }
    }
  };
  // Each cell's pairs in its own list, joined in cell order and then sorted: the same list for any
  // thread count.
  std::vector<std::vector<TrianglePair>> perCell(cells.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cells.size()), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t c = range.begin(); c != range.end(); ++c) cellPairs(cells[c], ends[c], perCell[c]);
  });
  std::vector<TrianglePair> pairs;
  for (const std::vector<TrianglePair>& found : perCell) pairs.insert(pairs.end(), found.begin(), found.end());
  std::sort(pairs.begin(), pairs.end(),
            [](const TrianglePair& a, const TrianglePair& b) { return a.first != b.first ? a.first < b.first : a.second < b.second; });
  return pairs;
}

// ---- Vertex normals -----------------------------------------------------------------------------------------------

VertexTriangles buildVertexTriangles(std::size_t vertexCount, std::span<const std::uint32_t> indices) {
  requireTriangles(vertexCount, indices, "buildVertexTriangles");
  if (indices.size() > std::numeric_limits<std::uint32_t>::max()) {
    std::string message("buildVertexTriangles: ");
    throw std::invalid_argument(message.append(std::to_string(indices.size())).append(" corners do not fit 32-bit offsets"));
  }
  // Counting sort by vertex; filling in triangle order keeps each vertex's triangles ascending.
  VertexTriangles adjacency;
  adjacency.offsets.assign(vertexCount + 1, 0);
  for (std::uint32_t v : indices) ++adjacency.offsets[std::size_t(v) + 1];
  for (std::size_t v = 0; v < vertexCount; ++v) adjacency.offsets[v + 1] += adjacency.offsets[v];
  adjacency.triangles.resize(indices.size());
  std::vector<std::uint32_t> next(adjacency.offsets.begin(), adjacency.offsets.end() - 1);
  for (std::size_t i = 0; i < indices.size(); ++i) adjacency.triangles[next[indices[i]]++] = static_cast<std::uint32_t>(i / 3);
  return adjacency;
}

VertexTriangles buildVertexTriangles(std::span<const Vec3f> restPositions, std::span<const std::uint32_t> indices,
                                     std::span<const Vec3f> restNormals, float creaseDegrees) {
  const VertexTriangles own = buildVertexTriangles(restPositions.size(), indices);
  if (!restNormals.empty() && restNormals.size() != restPositions.size()) {
    throw std::invalid_argument("buildVertexTriangles: " + std::to_string(restNormals.size()) + " normals for " +
                                std::to_string(restPositions.size()) + " positions");
  }
  // Groups of vertices at bitwise the same position: sorted by their coordinates' bits.
  const std::size_t vertexCount = restPositions.size();
  auto bits = [&](std::uint32_t v) {
    std::array<std::uint32_t, 3> b;
    std::memcpy(b.data(), &restPositions[v], sizeof b);
    return b;
  };
  std::vector<std::uint32_t> order(vertexCount);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return bits(a) < bits(b); });
  const float creaseCos = std::cos(creaseDegrees * 3.14159265f / 180.0f);
  std::vector<std::vector<std::uint32_t>> lists(vertexCount);
  bool welded = false;
  for (std::size_t begin = 0; begin < vertexCount;) {
    std::size_t end = begin + 1;
    while (end < vertexCount && bits(order[end]) == bits(order[begin])) ++end;
    for (std::size_t i = begin; end - begin > 1 && i < end; ++i) {
      const std::uint32_t v = order[i];
      std::vector<std::uint32_t>& list = lists[v];
      for (std::size_t k = begin; k < end; ++k) {
        const std::uint32_t u = order[k];
        if (u != v && !restNormals.empty() && (restNormals[u] ^ restNormals[v]) < creaseCos) continue;
        list.insert(list.end(), own.triangles.begin() + own.offsets[u], own.triangles.begin() + own.offsets[u + 1]);
        welded = welded || u != v;
      }
      std::sort(list.begin(), list.end());
    }
    begin = end;
  }
  if (!welded) return own;
  VertexTriangles out;
  out.offsets.assign(vertexCount + 1, 0);
  for (std::size_t v = 0; v < vertexCount; ++v) {
    const std::size_t count = lists[v].empty() ? own.offsets[v + 1] - own.offsets[v] : lists[v].size();
    if (out.offsets[v] + count > std::numeric_limits<std::uint32_t>::max()) {
      throw std::invalid_argument("buildVertexTriangles: the welded corners do not fit 32-bit offsets");
    }
    out.offsets[v + 1] = static_cast<std::uint32_t>(out.offsets[v] + count);
  }
  out.triangles.reserve(out.offsets.back());
  for (std::size_t v = 0; v < vertexCount; ++v) {
    if (lists[v].empty()) out.triangles.insert(out.triangles.end(), own.triangles.begin() + own.offsets[v], own.triangles.begin() + own.offsets[v + 1]);
    else out.triangles.insert(out.triangles.end(), lists[v].begin(), lists[v].end());
  }
  return out;
}

bool VertexNormalsJob::Validate() const {
  if (adjacency == nullptr || indices.size() % 3 != 0) return false;
  const std::size_t vertexCount = positions.size(), triangleCount = indices.size() / 3;
  if (faceScratch.size() != triangleCount || normals.size() != vertexCount) return false;
  const std::vector<std::uint32_t>& offsets = adjacency->offsets;
  const std::vector<std::uint32_t>& triangles = adjacency->triangles;
  if (offsets.size() != vertexCount + 1 || offsets.front() != 0 || offsets.back() != triangles.size()) return false;
  // Every index and every listed triangle in range (Run() reads through both unchecked), and the
  // offsets non-decreasing. Every frame pays for these scans: flag reductions that vectorise.
  if (anyAtOrAbove(indices, vertexCount) || anyAtOrAbove(triangles, triangleCount)) return false;
  std::uint32_t decreasing = 0;
  for (std::size_t v = 0; v < vertexCount; ++v) decreasing |= static_cast<std::uint32_t>(offsets[v] > offsets[v + 1]);
  if (decreasing) return false;
  // Run() writes faceScratch and normals while reading positions (and the previous normals).
  const std::span<const Vec3f> scratch(faceScratch), out(normals);
  return !overlaps(scratch, out) && !overlaps(scratch, positions) && !overlaps(out, positions);
}

namespace {

// VertexNormalsJob's pass 2 over vertices [begin, end) (VertexNormalsJob::Run). Also built for AVX2,
// chosen at load time (its normalisation loop on 8 lanes; no fused multiply-add: the same bits).
__attribute__((target_clones("avx2", "default"))) void sumVertexNormals(const std::uint32_t* offsets, const std::uint32_t* triangles,
                                                                       const Vec3f* faceScratch, Vec3f* normals, std::size_t begin,
                                                                       std::size_t end) {
  constexpr std::size_t kBlock = 64;
  float x[kBlock], y[kBlock], z[kBlock], length2[kBlock];
  for (std::size_t first = begin; first < end; first += kBlock) {
    const std::size_t count = std::min(kBlock, end - first);
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t v = first + i;
      Vec3f sum(0.0f);
      for (std::uint32_t k = offsets[v]; k < offsets[v + 1]; ++k) sum += faceScratch[triangles[k]];
      x[i] = sum.x, y[i] = sum.y, z[i] = sum.z, length2[i] = sum ^ sum;
    }
    for (std::size_t i = 0; i < count; ++i) {  // vectorised: no branch, no call
      const float length = std::sqrt(length2[i]);
      x[i] /= length, y[i] /= length, z[i] /= length;
    }
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t v = first + i;
      if (std::isfinite(length2[i]) && length2[i] > 1e-36f) {
        normals[v] = Vec3f(x[i], y[i], z[i]);
        continue;
      }
      // No usable direction: keep the previous normal if it is one, else +Y (never NaN).
      const Vec3f previous = normals[v];
      const bool finite = std::isfinite(previous.x) && std::isfinite(previous.y) && std::isfinite(previous.z);
      if (!(finite && std::abs(previous.length() - 1.0f) <= 0.01f)) normals[v] = Vec3f(0.0f, 1.0f, 0.0f);
    }
  }
}

}  // namespace

bool VertexNormalsJob::Run() const {
  if (!Validate()) return false;
  const std::size_t vertexCount = positions.size(), triangleCount = indices.size() / 3;

  // Pass 1: area-weighted face normals (the cross product is twice the area along the normal).
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, triangleCount), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t t = range.begin(); t != range.end(); ++t) {
      const Vec3f& p0 = positions[indices[3 * t]];
      faceScratch[t] = (positions[indices[3 * t + 1]] - p0) % (positions[indices[3 * t + 2]] - p0);
    }
  });

  // Pass 2: each vertex sums its faces in adjacency order on one thread: deterministic. In blocks of
  // kBlock vertices: the sums (gathers, scalar) into a block on the stack, then one loop over the
  // block that the compiler vectorises (the square roots and divisions, correctly rounded like the
  // scalar ones: the same bits), then the stores with the fallback where a sum has no direction.
  const std::uint32_t* offsets = adjacency->offsets.data();
  const std::uint32_t* triangles = adjacency->triangles.data();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, vertexCount), [&](const tbb::blocked_range<std::size_t>& range) {
    sumVertexNormals(offsets, triangles, faceScratch.data(), normals.data(), range.begin(), range.end());
  });
  return true;
}

std::vector<std::uint32_t> normalTransferNeighbours(std::span<const Vec3f> restPositions, std::span<const std::uint32_t> indices) {
  requireTriangles(restPositions.size(), indices, "normalTransferNeighbours");
  std::vector<std::uint32_t> neighbour(restPositions.size());
  std::iota(neighbour.begin(), neighbour.end(), 0u);
  std::vector<float> farthest(restPositions.size(), 0.0f);
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = indices[t + std::size_t(k)];
      for (int o = 1; o < 3; ++o) {
        const std::uint32_t u = indices[t + std::size_t((k + o) % 3)];
        const float d = (restPositions[u] - restPositions[v]).length2();
        if (d > farthest[v]) {
          farthest[v] = d;
          neighbour[v] = u;
        }
      }
    }
  }
  return neighbour;
}

std::vector<Vec3f> normalTransferCoordinates(std::span<const Vec3f> restPositions, std::span<const std::uint32_t> neighbour,
                                             std::span<const Vec3f> restComputed, std::span<const Vec3f> restAuthored) {
  const std::size_t n = restPositions.size();
  if (neighbour.size() != n || restComputed.size() != n || restAuthored.size() != n)
    throw std::invalid_argument("normalTransferCoordinates: the rest positions, neighbours and normals differ in count");
  if (anyAtOrAbove(neighbour, n)) throw std::invalid_argument("normalTransferCoordinates: a neighbour is not a vertex");
  // The operations of the frame NormalTransferJob builds per frame, here once, on the rest mesh.
  std::vector<Vec3f> out(n);
  constexpr float kMax = std::numeric_limits<float>::max();
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3f av = restComputed[v], nv = restAuthored[v];
    Vec3f r = restPositions[neighbour[v]] - restPositions[v];
    r -= av * (r ^ av);
    const float lr = std::sqrt(r ^ r);
    r /= lr;
    const Vec3f br = av % r;
    out[v] = Vec3f(nv ^ r, nv ^ av, nv ^ br);
    if (!(lr > 1e-9f) || !(lr <= kMax)) out[v] = Vec3f(std::numeric_limits<float>::quiet_NaN());
  }
  return out;
}

bool NormalTransferJob::Validate() const {
  const std::size_t n = normals.size();
  if (positions.size() != n || neighbour.size() != n || restCoordinates.size() != n) return false;
  if (anyAtOrAbove(neighbour, n)) return false;
  const std::span<const Vec3f> out(normals);
  return !overlaps(out, positions) && !overlaps(out, restCoordinates);
}

namespace {

// NormalTransferJob's vertices [begin, end). In blocks of kBlock vertices: the gathers and the
// projection (scalar) into structure-of-arrays blocks on the stack, the normalisations and the
// rebuilt normal in one loop the compiler vectorises (square roots and divisions correctly rounded
// like scalar ones: the same bits as the plain per-vertex loop), then the stores where the frame did
// not degenerate. The rest frame's part is restCoordinates, computed with the same operations (NaN
// where it degenerates, which makes the rebuilt normal NaN: kept). Also built for AVX2 (8 lanes
// instead of 4), chosen at load time where the CPU has it: the same operations on every lane and no
// fused multiply-add (the file is built with -ffp-contract=off), so the same bits.
__attribute__((target_clones("avx2", "default"))) void transferNormals(const NormalTransferJob& job, std::size_t begin, std::size_t end) {
  constexpr std::size_t kBlock = 64;
  // Structure of arrays: [component][vertex of the block].
  float d[3][kBlock], c[3][kBlock], td[3][kBlock], out[3][kBlock];
  bool keep[kBlock];
  auto put = [](float (&lanes)[3][kBlock], std::size_t i, const Vec3f& v) { lanes[0][i] = v.x, lanes[1][i] = v.y, lanes[2][i] = v.z; };
  const Vec3f* positions = job.positions.data();
  const std::uint32_t* neighbour = job.neighbour.data();
  const Vec3f* coordinates = job.restCoordinates.data();
  Vec3f* normals = job.normals.data();
  for (std::size_t first = begin; first < end; first += kBlock) {
    const std::size_t count = std::min(kBlock, end - first);
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t v = first + i;
      const Vec3f dv = normals[v];
      Vec3f e = positions[neighbour[v]] - positions[v];
      e -= dv * (e ^ dv);
      put(d, i, dv), put(c, i, coordinates[v]), put(td, i, e);
    }
    for (std::size_t i = 0; i < count; ++i) {  // vectorised: no branch, no call
      const Vec3f dv(d[0][i], d[1][i], d[2][i]);
      Vec3f e(td[0][i], td[1][i], td[2][i]);
      const float ld = std::sqrt(e ^ e);
      e /= ld;
      const Vec3f bd = dv % e;
      const Vec3f turned = e * c[0][i] + dv * c[1][i] + bd * c[2][i];
      const float length = std::sqrt(turned ^ turned);
      out[0][i] = turned.x / length, out[1][i] = turned.y / length, out[2][i] = turned.z / length;
      // A degenerate frame (the neighbour edge along the normal, or at the vertex) keeps the
      // recomputed normal; so does a non-finite one.
      constexpr float kMax = std::numeric_limits<float>::max();
      keep[i] = !(ld > 1e-9f) | !(ld <= kMax) | !(length > 1e-6f) | !(length <= kMax);
    }
    for (std::size_t i = 0; i < count; ++i)
      if (!keep[i]) normals[first + i] = Vec3f(out[0][i], out[1][i], out[2][i]);
  }
}

}  // namespace

bool NormalTransferJob::Run() const {
  if (!Validate()) return false;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, normals.size(), 4096),
                    [&](const tbb::blocked_range<std::size_t>& range) { transferNormals(*this, range.begin(), range.end()); });
  return true;
}

}  // namespace hf::mesh
