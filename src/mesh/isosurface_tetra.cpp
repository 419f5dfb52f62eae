#include "mesh/isosurface_tetra.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <unordered_map>

namespace hf::mesh {
namespace {

constexpr double kEdgeMargin = 0.02;   // edge vertices stay this far (relative) from grid points
constexpr float kNudge = 1e-12f;       // replaces an exact 0 (counts as outside)

// The six Kuhn tetrahedra of a cell: corner bits (x | y << 1 | z << 2), each a monotone path from
// corner 0 to corner 7.
constexpr std::array<std::array<int, 4>, 6> kTets = {{
    {0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7}, {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7},
}};

Vec3f toFloat(const Vec3d& v) { return Vec3f(static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)); }

// The largest spacing between coordinates first-1 .. last+1 (clamped to the axis).
double localStep(const std::vector<double>& c, std::size_t first, std::size_t last) {
  double step = 0;
  const std::size_t from = first > 0 ? first - 1 : 0, to = std::min(last + 1, c.size() - 1);
  for (std::size_t i = from; i < to; ++i) step = std::max(step, c[i + 1] - c[i]);
  return step;
}

}  // namespace

// Long: its three passes (narrow-band field samples, marching tetrahedra, positions and normals)
// share one set of grid-indexed caches and lambdas; in order they read as the algorithm does.
TriangleMesh polygonizeTetrahedra(const IsoGrid& grid, const ScalarField& field, const IsoOptions& options) {
  const std::size_t nx = grid.x.size(), ny = grid.y.size(), nz = grid.z.size();
  if (nx < 2 || ny < 2 || nz < 2) throw std::invalid_argument("polygonizeTetrahedra: the grid needs two points per axis");
  for (const std::vector<double>* axis : {&grid.x, &grid.y, &grid.z})
    for (std::size_t i = 1; i < axis->size(); ++i)
      if (!((*axis)[i] > (*axis)[i - 1])) throw std::invalid_argument("polygonizeTetrahedra: grid coordinates must increase");
  const std::size_t block = static_cast<std::size_t>(std::max(2, options.blockSize));
  auto pointIndex = [&](std::size_t i, std::size_t j, std::size_t k) { return (k * ny + j) * nx + i; };
  auto pointAt = [&](std::size_t i, std::size_t j, std::size_t k) { return Vec3d(grid.x[i], grid.y[j], grid.z[k]); };

  // ---- Field values at the grid points, narrow band only -------------------------------------
  std::vector<float> values(nx * ny * nz);
  for (std::size_t kb = 0; kb < nz; kb += block) {
    const std::size_t k1 = std::min(kb + block, nz) - 1;
    for (std::size_t jb = 0; jb < ny; jb += block) {
      const std::size_t j1 = std::min(jb + block, ny) - 1;
      for (std::size_t ib = 0; ib < nx; ib += block) {
        const std::size_t i1 = std::min(ib + block, nx) - 1;
        const Vec3d lo = pointAt(ib, jb, kb), hi = pointAt(i1, j1, k1);
        // The largest cell touching the block (its own and its neighbours').
        const double sx = localStep(grid.x, ib, i1), sy = localStep(grid.y, jb, j1), sz = localStep(grid.z, kb, k1);
        const double cellDiagonal = std::sqrt(sx * sx + sy * sy + sz * sz);
        const double centreValue = field((lo + hi) * 0.5);
        const double reach = options.lipschitz * (0.5 * (hi - lo).length() + cellDiagonal);
        const bool far = std::abs(centreValue) > reach;
        for (std::size_t k = kb; k <= k1; ++k)
          for (std::size_t j = jb; j <= j1; ++j)
            for (std::size_t i = ib; i <= i1; ++i) {
              float v = static_cast<float>(far ? centreValue : field(pointAt(i, j, k)));
              const bool boundary = i == 0 || j == 0 || k == 0 || i + 1 == nx || j + 1 == ny || k + 1 == nz;
              if (boundary) v = std::max(v, kNudge);  // closed: the grid's skin is outside
              if (v == 0.0f) v = kNudge;
              values[pointIndex(i, j, k)] = v;
            }
      }
    }
  }

  // ---- Marching tetrahedra -----------------------------------------------------------------------
  TriangleMesh mesh;
  std::vector<Vec3d> positions;
  std::unordered_map<std::uint64_t, std::uint32_t> edgeVertices;  // lookups only: never iterated
  edgeVertices.reserve(1 << 18);

  // The vertex on the grid edge from point `a` to point `b` (b = a + some 0/1 offset).
  auto edgeVertex = [&](std::size_t a, const Vec3d& pa, float fa, std::size_t b, const Vec3d& pb, float fb,
                        int direction) -> std::uint32_t {
    (void)b;
    const std::uint64_t key = static_cast<std::uint64_t>(a) * 8u + static_cast<std::uint64_t>(direction);
    const auto found = edgeVertices.find(key);
    if (found != edgeVertices.end()) return found->second;
    // Illinois (modified regula falsi) between the bracketing ends.
    double t0 = 0, t1 = 1, f0 = fa, f1 = fb, t = fa / (fa - fb);
    int lastSide = 0;
    for (int iteration = 0; iteration < options.refineIterations; ++iteration) {
      t = (t0 * f1 - t1 * f0) / (f1 - f0);
      const double ft = field(pa + (pb - pa) * t);
      if (ft == 0.0) break;
      if ((ft < 0) == (f0 < 0)) {
        t0 = t;
        f0 = ft;
        if (lastSide == -1) f1 *= 0.5;
        lastSide = -1;
      } else {
        t1 = t;
        f1 = ft;
        if (lastSide == 1) f0 *= 0.5;
        lastSide = 1;
      }
      if (t1 - t0 < 1e-7) break;
    }
    t = std::clamp(t, kEdgeMargin, 1.0 - kEdgeMargin);
    const auto index = static_cast<std::uint32_t>(positions.size());
    positions.push_back(pa + (pb - pa) * t);
    edgeVertices.emplace(key, index);
    return index;
  };

  // Appends triangle (a, b, c), oriented so that its normal points away from `inside`.
  auto addTriangle = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, const Vec3d& inside) {
    const Vec3d& pa = positions[a];
    const Vec3d normal = (positions[b] - pa) % (positions[c] - pa);
    if ((normal ^ (pa - inside)) < 0) std::swap(b, c);
    mesh.indices.insert(mesh.indices.end(), {a, b, c});
  };

  for (std::size_t k = 0; k + 1 < nz; ++k) {
    for (std::size_t j = 0; j + 1 < ny; ++j) {
      for (std::size_t i = 0; i + 1 < nx; ++i) {
        std::array<std::size_t, 8> index{};
        std::array<float, 8> value{};
        int outside = 0;
        for (int c = 0; c < 8; ++c) {
          index[static_cast<std::size_t>(c)] = pointIndex(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          value[static_cast<std::size_t>(c)] = values[index[static_cast<std::size_t>(c)]];
          outside += value[static_cast<std::size_t>(c)] > 0 ? 1 : 0;
        }
        if (outside == 0 || outside == 8) continue;
        std::array<Vec3d, 8> corner{};
        for (int c = 0; c < 8; ++c) corner[static_cast<std::size_t>(c)] = pointAt(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));

        for (const std::array<int, 4>& tet : kTets) {
          std::array<int, 4> in{}, out{};
          int nIn = 0, nOut = 0;
          for (int c : tet) {
            if (value[static_cast<std::size_t>(c)] > 0) out[static_cast<std::size_t>(nOut++)] = c;
            else in[static_cast<std::size_t>(nIn++)] = c;
          }
          if (nIn == 0 || nOut == 0) continue;
          // The vertex on the tetrahedron edge between corners p and q (one in, one out).
          auto vertex = [&](int p, int q) {
            if ((p & q) != p) std::swap(p, q);  // p's bits are a subset of q's: p is the lower end
            const auto up = static_cast<std::size_t>(p), uq = static_cast<std::size_t>(q);
            return edgeVertex(index[up], corner[up], value[up], index[uq], corner[uq], value[uq], p ^ q);
          };
          auto cornerAt = [&](int c) { return corner[static_cast<std::size_t>(c)]; };
          if (nIn == 1 || nOut == 1) {
            const bool loneInside = nIn == 1;
            const int lone = loneInside ? in[0] : out[0];
            const std::array<int, 4>& others = loneInside ? out : in;
            const std::uint32_t a = vertex(lone, others[0]), b = vertex(lone, others[1]), c = vertex(lone, others[2]);
            addTriangle(a, b, c, cornerAt(loneInside ? lone : others[0]));
          } else {
            // Quad e(in0,out0) e(in0,out1) e(in1,out1) e(in1,out0), split along its shorter diagonal.
            const std::uint32_t e00 = vertex(in[0], out[0]), e01 = vertex(in[0], out[1]);
            const std::uint32_t e11 = vertex(in[1], out[1]), e10 = vertex(in[1], out[0]);
            const double d1 = (positions[e00] - positions[e11]).length2();
            const double d2 = (positions[e01] - positions[e10]).length2();
            if (d1 <= d2) {
              addTriangle(e00, e01, e11, cornerAt(in[0]));
              addTriangle(e00, e11, e10, cornerAt(in[1]));
            } else {
              addTriangle(e01, e11, e10, cornerAt(in[1]));
              addTriangle(e01, e10, e00, cornerAt(in[0]));
            }
          }
        }
      }
    }
  }

  // ---- Positions and normals -----------------------------------------------------------------------
  mesh.positions.reserve(positions.size());
  mesh.normals.reserve(positions.size());
  std::vector<Vec3d> faceNormals(positions.size(), Vec3d(0, 0, 0));
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const Vec3d& a = positions[mesh.indices[t]];
    const Vec3d n = (positions[mesh.indices[t + 1]] - a) % (positions[mesh.indices[t + 2]] - a);
    for (int c = 0; c < 3; ++c) faceNormals[mesh.indices[t + static_cast<std::size_t>(c)]] += n;
  }
  const double h = options.normalStep;
  for (std::size_t v = 0; v < positions.size(); ++v) {
    const Vec3d& p = positions[v];
    // Four-point (tetrahedral) central differences.
    const double f0 = field(p + Vec3d(h, -h, -h)), f1 = field(p + Vec3d(-h, -h, h));
    const double f2 = field(p + Vec3d(-h, h, -h)), f3 = field(p + Vec3d(h, h, h));
    Vec3d gradient(f0 - f1 - f2 + f3, -f0 - f1 + f2 + f3, -f0 + f1 - f2 + f3);
    // A vanishing or backwards gradient (a crease) falls back to the area-weighted face normal.
    if (!(gradient.length() > 1e-12) || (gradient ^ faceNormals[v]) <= 0) gradient = faceNormals[v];
    if (!(gradient.length() > 0)) gradient = Vec3d(0, 1, 0);
    mesh.positions.push_back(toFloat(p));
    mesh.normals.push_back(toFloat(gradient.normalized()));
  }
  return mesh;
}

}  // namespace hf::mesh
