#include "mesh/remesh.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

namespace hf::mesh {
namespace {

constexpr double kSplitAbove = 4.0 / 3.0;   // Botsch-Kobbelt's thresholds, relative to the target
constexpr double kCollapseBelow = 4.0 / 5.0;
constexpr double kFaceAgreement = 0.2;      // a new face's normal . its vertices' normals (cosine)
constexpr double kProjectionAgreement = 0.7;  // the field's normal . the mesh's normal (45 degrees)
constexpr double kProjectionTolerance = 1e-5;  // of the target edge: |field| that counts as on the surface
constexpr double kProjectionReach = 0.5;    // of the target edge: the farthest a projection may move
constexpr double kRoughNormalReach = 0.02;  // of the target edge: how far a gradient serves the iterations

std::uint32_t nextOf(std::uint32_t h) { return h - h % 3 + (h % 3 + 1) % 3; }
std::uint32_t prevOf(std::uint32_t h) { return h - h % 3 + (h % 3 + 2) % 3; }

Vec3f toFloat(const Vec3d& v) { return Vec3f(static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)); }

// A closed manifold triangle mesh as half-edges: halfedge h belongs to face h / 3, runs from the
// target of its face's previous halfedge to to[h]; twin[h] is the opposite halfedge.
class Remesher {
 public:
  Remesher(const ScalarField& field, const RemeshOptions& options) : field_(field), options_(options) {}

  void build(const std::vector<Vec3d>& positions, const std::vector<std::uint32_t>& indices);
  void run();
  // Drops dead vertices and faces, renumbering in order, and rebuilds the half-edges.
  void compact();
  TriangleMesh result(RemeshStats* stats) const;

 private:
  std::uint32_t from(std::uint32_t h) const { return to_[prevOf(h)]; }
  // Calls f(h) for every halfedge leaving v, in rotation order.
  template <class F>
  void forRing(std::uint32_t v, F&& f) const {
    const std::uint32_t first = out_[v];
    std::uint32_t h = first;
    do {
      f(h);
      h = twin_[prevOf(h)];
    } while (h != first);
  }
  int valence(std::uint32_t v) const {
    int n = 0;
    forRing(v, [&](std::uint32_t) { ++n; });
    return n;
  }
  bool adjacent(std::uint32_t a, std::uint32_t b) const {
    bool found = false;
    forRing(a, [&](std::uint32_t h) { found = found || to_[h] == b; });
    return found;
  }
  double target(std::uint32_t a, std::uint32_t b) const { return 0.5 * (target_[a] + target_[b]); }
  double length(std::uint32_t h) const { return (pos_[to_[h]] - pos_[from(h)]).length(); }
  bool faceAcceptable(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& reference) const;

  std::uint32_t addFace(std::uint32_t a, std::uint32_t b, std::uint32_t c);
  void link(std::uint32_t h, std::uint32_t g) {
    twin_[h] = g;
    twin_[g] = h;
  }
  void split(std::uint32_t h);
  bool tryCollapse(std::uint32_t h);
  bool tryFlip(std::uint32_t h, bool delaunay, std::vector<int>& valences);

  void splitLongEdges();
  void collapseShortEdges();
  void flipEdges(bool delaunay);
  void relax();
  // exactNormals: the normals are the output's (the last projection), not only the iterations'.
  void project(std::size_t first, std::size_t last, bool exactNormals = false);
  void project(bool exactNormals = false) { project(0, pos_.size(), exactNormals); }
  void adaptTargets();
  Vec3d meshNormal(std::uint32_t v) const;
  Vec3d gradient(const Vec3d& p) const;

  const ScalarField& field_;
  RemeshOptions options_;
  std::vector<Vec3d> pos_, normal_;
  std::vector<double> target_, fieldAt_;
  std::vector<std::uint32_t> out_;
  std::vector<std::uint8_t> vertexDead_, projected_;
  std::vector<std::uint32_t> to_, twin_;
  std::vector<std::uint8_t> faceDead_;
};

// Long: the checks that make the input a closed manifold (every directed edge once, its reverse
// once, one fan per vertex) belong with the construction that relies on them.
void Remesher::build(const std::vector<Vec3d>& positions, const std::vector<std::uint32_t>& indices) {
  const std::size_t nv = positions.size(), nh = indices.size();
  pos_ = positions;
  out_.assign(nv, UINT32_MAX);
  vertexDead_.assign(nv, 1);
  to_.resize(nh);
  twin_.assign(nh, UINT32_MAX);
  faceDead_.assign(nh / 3, 0);
  // The halfedges grouped by the vertex they leave (a counting sort, in halfedge order within a
  // vertex): each twin is looked up among the few leaving its target, in linear time (a sort of all
  // the directed edges was a fifth of the remeshing).
  std::vector<std::uint32_t> start(nv + 1, 0), leaving(nh);
  for (std::uint32_t h = 0; h < nh; ++h) {
    to_[h] = indices[h];
    const std::uint32_t a = indices[prevOf(h)];
    if (a == to_[h]) throw std::invalid_argument("remeshIsotropic: a triangle names one vertex twice");
    ++start[a + 1];
    if (out_[a] == UINT32_MAX) out_[a] = h;
    vertexDead_[a] = 0;
  }
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t h = 0; h < nh; ++h) leaving[fill[indices[prevOf(h)]]++] = h;
  }
  for (std::uint32_t h = 0; h < nh; ++h) {
    const std::uint32_t a = from(h), b = to_[h];
    std::uint32_t twin = UINT32_MAX;
    for (std::uint32_t k = start[b]; k < start[b + 1]; ++k)
      if (to_[leaving[k]] == a) {
        if (twin != UINT32_MAX) throw std::invalid_argument("remeshIsotropic: an edge is used twice in one direction (not manifold or not oriented)");
        twin = leaving[k];
      }
    if (twin == UINT32_MAX) throw std::invalid_argument("remeshIsotropic: the mesh is not closed (an edge has one triangle)");
    twin_[h] = twin;
  }
  std::vector<int> corners(nv, 0);
  for (std::uint32_t v : indices) ++corners[v];
  for (std::uint32_t v = 0; v < nv; ++v)
    if (!vertexDead_[v] && valence(v) != corners[v])
      throw std::invalid_argument("remeshIsotropic: a vertex has more than one fan of triangles (not manifold)");
  if (normal_.size() != nv) {
    normal_.assign(nv, Vec3d(0, 0, 0));
    target_.assign(nv, options_.edgeLength);
    projected_.assign(nv, 0);
    fieldAt_.assign(nv, 0);
  }
}

bool Remesher::faceAcceptable(const Vec3d& a, const Vec3d& b, const Vec3d& c, const Vec3d& reference) const {
  const Vec3d n = (b - a) % (c - a);
  const double area2 = n.length(), scale = (b - a).length2() + (c - b).length2() + (a - c).length2();
  if (!(area2 > 1e-3 * scale)) return false;  // nearly degenerate (its smallest angle well under 1 degree)
  return (n ^ reference) > kFaceAgreement * area2 * reference.length();
}

// Face (a, b, c) with its twins unset: halfedges h: c->a, h + 1: a->b, h + 2: b->c.
std::uint32_t Remesher::addFace(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  const auto h = static_cast<std::uint32_t>(to_.size());
  to_.insert(to_.end(), {a, b, c});
  twin_.insert(twin_.end(), {UINT32_MAX, UINT32_MAX, UINT32_MAX});
  faceDead_.push_back(0);
  return h;
}

void Remesher::split(std::uint32_t h) {
  const std::uint32_t t = twin_[h], n = nextOf(h), p = prevOf(h), tn = nextOf(t), tp = prevOf(t);
  const std::uint32_t a = from(h), b = to_[h], c = to_[n], d = to_[tn];
  const std::uint32_t nTwin = twin_[n], tnTwin = twin_[tn];
  const auto m = static_cast<std::uint32_t>(pos_.size());
  pos_.push_back((pos_[a] + pos_[b]) * 0.5);
  normal_.push_back((normal_[a] + normal_[b]).normalized());
  target_.push_back(target(a, b));
  projected_.push_back(0);
  fieldAt_.push_back(0);
  vertexDead_.push_back(0);
  out_.push_back(n);
  // Face (a, b, c) becomes (a, m, c) and (m, b, c); face (b, a, d) becomes (b, m, d) and (m, a, d).
  const std::uint32_t f2 = addFace(m, b, c);  // f2: c->m, m->b, b->c
  const std::uint32_t f3 = addFace(m, a, d);  // f3: d->m, m->a, a->d
  to_[h] = m;
  to_[t] = m;
  link(h, f3 + 1);
  link(n, f2);
  link(f2 + 1, t);
  link(f2 + 2, nTwin);
  link(tn, f3);
  link(f3 + 2, tnTwin);
  out_[a] = h;
  out_[b] = t;
  out_[c] = p;
  out_[d] = tp;
}

// Long: the link condition, the geometric checks over both ends' fans and the surgery they guard
// are one decision.
bool Remesher::tryCollapse(std::uint32_t h) {
  const std::uint32_t t = twin_[h], n = nextOf(h), p = prevOf(h), tn = nextOf(t), tp = prevOf(t);
  const std::uint32_t a = from(h), b = to_[h], c = to_[n], d = to_[tn];
  if (c == d) return false;
  // The link condition: a and b share exactly the neighbours c and d.
  int shared = 0;
  forRing(a, [&](std::uint32_t g) {
    const std::uint32_t x = to_[g];
    if (x != b && adjacent(b, x)) ++shared;
  });
  if (shared != 2 || valence(c) <= 3 || valence(d) <= 3) return false;
  const Vec3d m = (pos_[a] + pos_[b]) * 0.5;
  const Vec3d mNormal = (normal_[a] + normal_[b]).normalized();
  const std::uint32_t f0 = h / 3, f1 = t / 3;
  bool ok = true;
  auto checkFan = [&](std::uint32_t v) {
    forRing(v, [&](std::uint32_t g) {
      const std::uint32_t face = g / 3;
      if (!ok || face == f0 || face == f1) return;
      const std::uint32_t x = to_[g], y = to_[nextOf(g)];  // face (v, x, y)
      if ((m - pos_[x]).length() > kSplitAbove * 0.5 * (target_[b] + target_[x])) ok = false;
      else ok = faceAcceptable(m, pos_[x], pos_[y], mNormal + normal_[x] + normal_[y]);
    });
  };
  checkFan(a);
  checkFan(b);
  if (!ok) return false;
  const std::uint32_t nTwin = twin_[n], pTwin = twin_[p], tnTwin = twin_[tn], tpTwin = twin_[tp];
  forRing(a, [&](std::uint32_t g) { to_[twin_[g]] = b; });
  link(nTwin, pTwin);
  link(tnTwin, tpTwin);
  faceDead_[f0] = faceDead_[f1] = 1;
  vertexDead_[a] = 1;
  pos_[b] = m;
  normal_[b] = mNormal;
  target_[b] = std::min(target_[a], target_[b]);
  out_[b] = pTwin;
  out_[c] = nTwin;
  out_[d] = tnTwin;
  return true;
}

bool Remesher::tryFlip(std::uint32_t h, bool delaunay, std::vector<int>& valences) {
  const std::uint32_t t = twin_[h], n = nextOf(h), p = prevOf(h), tn = nextOf(t), tp = prevOf(t);
  const std::uint32_t a = from(h), b = to_[h], c = to_[n], d = to_[tn];
  if (c == d || valences[a] <= 3 || valences[b] <= 3) return false;
  if (delaunay) {
    auto angle = [&](std::uint32_t at, std::uint32_t u, std::uint32_t v) {
      const Vec3d e = pos_[u] - pos_[at], f = pos_[v] - pos_[at];
      return std::atan2((e % f).length(), e ^ f);
    };
    if (angle(c, a, b) + angle(d, a, b) <= 3.14159265358979323846 + 1e-9) return false;
  } else {
    auto deviation = [](int va, int vb, int vc, int vd) { return std::abs(va - 6) + std::abs(vb - 6) + std::abs(vc - 6) + std::abs(vd - 6); };
    if (deviation(valences[a] - 1, valences[b] - 1, valences[c] + 1, valences[d] + 1) >= deviation(valences[a], valences[b], valences[c], valences[d]))
      return false;
  }
  if (adjacent(c, d)) return false;
  // The new faces (c, d, b) and (d, c, a) must face the surface's way, and fold no more than the old.
  const Vec3d &pa = pos_[a], &pb = pos_[b], &pc = pos_[c], &pd = pos_[d];
  if (!faceAcceptable(pc, pd, pb, normal_[c] + normal_[d] + normal_[b]) || !faceAcceptable(pd, pc, pa, normal_[d] + normal_[c] + normal_[a]))
    return false;
  const Vec3d oldN0 = ((pb - pa) % (pc - pa)).normalized(), oldN1 = ((pa - pb) % (pd - pb)).normalized();
  const Vec3d newN0 = ((pd - pc) % (pb - pc)).normalized(), newN1 = ((pc - pd) % (pa - pd)).normalized();
  if ((newN0 ^ newN1) < std::min(0.5, oldN0 ^ oldN1)) return false;
  const std::uint32_t nTwin = twin_[n], pTwin = twin_[p], tnTwin = twin_[tn], tpTwin = twin_[tp];
  // Slots h, n, p become c->d, d->b, b->c; slots t, tn, tp become d->c, c->a, a->d.
  to_[h] = d;
  to_[n] = b;
  to_[p] = c;
  to_[t] = c;
  to_[tn] = a;
  to_[tp] = d;
  link(n, tpTwin);
  link(p, nTwin);
  link(tn, pTwin);
  link(tp, tnTwin);
  out_[a] = tp;
  out_[b] = p;
  out_[c] = h;
  out_[d] = t;
  --valences[a];
  --valences[b];
  ++valences[c];
  ++valences[d];
  return true;
}

// Splits in passes over the edges that exist when the pass starts, the new vertices projected after
// each: a pass never splits an edge it made (the work stays bounded where the targets are far below
// the input's edges), and no split sees the flat chords of unprojected midpoints (splitting them
// again and again only makes slivers).
void Remesher::splitLongEdges() {
  for (int pass = 0; pass < 3; ++pass) {
    const auto existing = static_cast<std::uint32_t>(to_.size());
    const std::size_t first = pos_.size();
    bool any = false;
    for (std::uint32_t h = 0; h < existing; ++h) {
      if (faceDead_[h / 3] || twin_[h] < h) continue;
      if (length(h) > kSplitAbove * target(from(h), to_[h])) {
        split(h);
        any = true;
      }
    }
    project(first, pos_.size());
    if (!any) break;
  }
}

void Remesher::collapseShortEdges() {
  for (std::uint32_t h = 0; h < to_.size(); ++h) {
    if (faceDead_[h / 3] || twin_[h] < h) continue;
    if (length(h) < kCollapseBelow * target(from(h), to_[h])) tryCollapse(h) || tryCollapse(twin_[h]);
  }
}

void Remesher::flipEdges(bool delaunay) {
  std::vector<int> valences(pos_.size(), 0);
  for (std::uint32_t v = 0; v < pos_.size(); ++v)
    if (!vertexDead_[v]) valences[v] = valence(v);
  for (std::uint32_t h = 0; h < to_.size(); ++h)
    if (!faceDead_[h / 3] && twin_[h] > h) tryFlip(h, delaunay, valences);
}

Vec3d Remesher::meshNormal(std::uint32_t v) const {
  Vec3d sum(0, 0, 0);
  forRing(v, [&](std::uint32_t g) { sum += (pos_[to_[g]] - pos_[v]) % (pos_[to_[nextOf(g)]] - pos_[v]); });
  return sum.normalized();
}

// In place and in vertex order (deterministic), each move checked: a vertex that would turn one of
// its triangles against the surface tries half the step, then stays (the marching-tetrahedra
// input's slivers fold under a plain Laplacian step).
void Remesher::relax() {
  for (std::uint32_t v = 0; v < pos_.size(); ++v) {
    if (vertexDead_[v]) continue;
    Vec3d centroid(0, 0, 0);
    int count = 0;
    forRing(v, [&](std::uint32_t g) {
      centroid += pos_[to_[g]];
      ++count;
    });
    const Vec3d& n = normal_[v];
    Vec3d step = centroid / count - pos_[v];
    step -= n * (step ^ n);
    for (int attempt = 0; attempt < 2; ++attempt, step *= 0.5) {
      const Vec3d moved = pos_[v] + step;
      bool ok = true;
      forRing(v, [&](std::uint32_t g) {
        const std::uint32_t x = to_[g], y = to_[nextOf(g)];
        ok = ok && faceAcceptable(moved, pos_[x], pos_[y], n + normal_[x] + normal_[y]);
      });
      if (ok) {
        pos_[v] = moved;
        break;
      }
    }
  }
}

Vec3d Remesher::gradient(const Vec3d& p) const {
  const double h = options_.gradientStep;
  const double f0 = field_(p + Vec3d(h, -h, -h)), f1 = field_(p + Vec3d(-h, -h, h));
  const double f2 = field_(p + Vec3d(-h, h, -h)), f3 = field_(p + Vec3d(h, h, h));
  return Vec3d(f0 - f1 - f2 + f3, -f0 - f1 + f2 + f3, -f0 + f1 - f2 + f3) / (4.0 * h);
}

// Newton along the gradient; a vertex that would go too far or turn keeps its place (see the header).
void Remesher::project(std::size_t first, std::size_t last, bool exactNormals) {
  std::vector<Vec3d> moved(pos_.begin() + static_cast<std::ptrdiff_t>(first), pos_.begin() + static_cast<std::ptrdiff_t>(last));
  // Every vertex reads its neighbours' old positions.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(first, last), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const auto v = static_cast<std::uint32_t>(i);
      if (vertexDead_[v]) continue;
      const Vec3d meshN = meshNormal(v);
      Vec3d x = pos_[v], g(0, 0, 0), gAt = x;
      double f = field_(x);
      bool haveGradient = false;
      const double tolerance = kProjectionTolerance * target_[v];
      // How far from where the gradient was taken it still serves: the final projection's normals
      // are the mesh's shading normals (within 100 tolerances: 0.001 of an edge, a few thousandths
      // of a degree); the iterations' only steer the relaxation and the checks of new faces
      // (within 2 % of an edge: a fraction of a degree where the skin bends most).
      const double reuseReach = (exactNormals ? 100.0 * kProjectionTolerance : kRoughNormalReach) * target_[v];
      for (int step = 0; step < options_.newtonSteps && std::abs(f) > tolerance; ++step) {
        // A fresh gradient for the first step and whenever the last step went far; otherwise the
        // last one serves (a chord step: the gradient barely turns over a step that short).
        if (!haveGradient || (x - gAt).length() > reuseReach) {
          g = gradient(x);
          gAt = x;
          haveGradient = true;
        }
        const double g2 = g.length2();
        if (!(g2 > 1e-12)) break;
        x -= g * (f / g2);
        f = field_(x);
      }
      // The last gradient serves as the normal when the vertex moved little since (most vertices,
      // after the first iteration): the field is evaluated four times fewer.
      if (!haveGradient || (x - gAt).length() > reuseReach) g = gradient(x);
      const Vec3d n = g.normalized();
      const bool accepted = std::isfinite(f) && (x - pos_[v]).length() < kProjectionReach * target_[v] &&
                            std::abs(f) < 0.01 * target_[v] && (n ^ meshN) > kProjectionAgreement;
      projected_[v] = accepted ? 1 : 0;
      if (accepted) {
        moved[v - first] = x;
        normal_[v] = n;
        fieldAt_[v] = f;
      } else {
        normal_[v] = meshN;
      }
    }
  });
  std::copy(moved.begin(), moved.end(), pos_.begin() + static_cast<std::ptrdiff_t>(first));
}

// Targets from the curvature along each edge (the turn of the normal over its length), then
// limited so that neighbours' targets differ by at most `gradation` times their distance.
void Remesher::adaptTargets() {
  const double low = options_.edgeLength, high = std::max(options_.maxEdgeLength, low);
  if (!(options_.chordError > 0) || high == low) {
    std::fill(target_.begin(), target_.end(), low);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pos_.size()), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const auto v = static_cast<std::uint32_t>(i);
      if (vertexDead_[v]) continue;
      double curvature = 0;
      forRing(v, [&](std::uint32_t g) {
        const double e = length(g);
        if (e > 0) curvature = std::max(curvature, (normal_[to_[g]] - normal_[v]).length() / e);
      });
      target_[v] = curvature > 0 ? std::clamp(std::sqrt(8.0 * options_.chordError / curvature), low, high) : high;
    }
  });
  for (int sweep = 0; sweep < 2; ++sweep)
    for (std::uint32_t k = 0; k < pos_.size(); ++k) {
      const std::uint32_t v = sweep == 0 ? k : static_cast<std::uint32_t>(pos_.size()) - 1 - k;
      if (vertexDead_[v]) continue;
      forRing(v, [&](std::uint32_t g) { target_[v] = std::min(target_[v], target_[to_[g]] + options_.gradation * length(g)); });
    }
}

void Remesher::compact() {
  std::vector<std::uint32_t> renumber(pos_.size(), UINT32_MAX);
  std::vector<Vec3d> positions, normals;
  std::vector<double> targets, fieldAt;
  std::vector<std::uint8_t> projected;
  for (std::uint32_t v = 0; v < pos_.size(); ++v) {
    if (vertexDead_[v]) continue;
    renumber[v] = static_cast<std::uint32_t>(positions.size());
    positions.push_back(pos_[v]);
    normals.push_back(normal_[v]);
    targets.push_back(target_[v]);
    fieldAt.push_back(fieldAt_[v]);
    projected.push_back(projected_[v]);
  }
  std::vector<std::uint32_t> indices;
  for (std::uint32_t f = 0; f < faceDead_.size(); ++f)
    if (!faceDead_[f])
      for (std::uint32_t c = 0; c < 3; ++c) indices.push_back(renumber[to_[3 * f + c]]);
  normal_ = std::move(normals);
  target_ = std::move(targets);
  fieldAt_ = std::move(fieldAt);
  projected_ = std::move(projected);
  build(positions, indices);
}

void Remesher::run() {
  project();
  for (int iteration = 0; iteration < options_.iterations; ++iteration) {
    adaptTargets();
    splitLongEdges();
    collapseShortEdges();
    compact();
    flipEdges(false);
    relax();
    project();
  }
  flipEdges(true);
  relax();
  project(true);
  compact();
}

TriangleMesh Remesher::result(RemeshStats* stats) const {
  TriangleMesh mesh;
  mesh.positions.reserve(pos_.size());
  mesh.normals.reserve(pos_.size());
  RemeshStats s;
  for (std::size_t v = 0; v < pos_.size(); ++v) {
    mesh.positions.push_back(toFloat(pos_[v]));
    mesh.normals.push_back(toFloat(normal_[v].normalized()));
    if (projected_[v]) s.maxAbsField = std::max(s.maxAbsField, std::abs(fieldAt_[v]));
    else ++s.unprojected;
  }
  for (std::uint32_t f = 0; f < faceDead_.size(); ++f)
    for (std::uint32_t c = 0; c < 3; ++c) mesh.indices.push_back(to_[3 * f + c]);
  if (stats) *stats = s;
  return mesh;
}

}  // namespace

TriangleMesh remeshIsotropic(const TriangleMesh& input, const ScalarField& field, const RemeshOptions& options, RemeshStats* stats) {
  if (!(std::isfinite(options.edgeLength) && options.edgeLength > 0)) throw std::invalid_argument("remeshIsotropic: edgeLength must be positive");
  if (!(std::isfinite(options.maxEdgeLength) && (options.maxEdgeLength == 0 || options.maxEdgeLength >= options.edgeLength)))
    throw std::invalid_argument("remeshIsotropic: maxEdgeLength must be 0 or at least edgeLength");
  if (!(std::isfinite(options.chordError) && options.chordError >= 0) || !(options.gradation > 0) || options.iterations < 0 ||
      options.newtonSteps < 0 || !(options.gradientStep > 0))
    throw std::invalid_argument("remeshIsotropic: chordError, gradation, iterations, newtonSteps or gradientStep out of range");
  if (!field) throw std::invalid_argument("remeshIsotropic: no field");
  if (input.positions.size() < 4 || input.indices.size() < 12 || input.indices.size() % 3 != 0)
    throw std::invalid_argument("remeshIsotropic: the mesh needs at least 4 vertices and 4 triangles");
  std::vector<Vec3d> positions;
  positions.reserve(input.positions.size());
  for (const Vec3f& p : input.positions) {
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) throw std::invalid_argument("remeshIsotropic: a position is not finite");
    positions.emplace_back(p.x, p.y, p.z);
  }
  for (std::uint32_t i : input.indices)
    if (i >= positions.size()) throw std::invalid_argument("remeshIsotropic: an index is out of range");
  Remesher remesher(field, options);
  remesher.build(positions, input.indices);
  remesher.compact();  // drops vertices no triangle uses
  remesher.run();
  TriangleMesh mesh = remesher.result(stats);
  mesh.name = input.name;
  mesh.material = input.material;
  return mesh;
}

}  // namespace hf::mesh
