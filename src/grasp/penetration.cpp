#include "grasp/penetration.h"

#include "grasp/intersection.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <queue>
#include <stdexcept>

namespace hf::grasp {

namespace {

Imath::Box3f triangleBox(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
  Imath::Box3f box(a);
  box.extendBy(b);
  box.extendBy(c);
  return box;
}

Imath::Box3f expanded(Imath::Box3f box, float by) {
  if (box.isEmpty()) return box;
  box.min -= Vec3f(by);
  box.max += Vec3f(by);
  return box;
}

// The rays of the inside test: fixed, far from the axes (a box's faces and edges are never grazed
// by all three) and from each other.
const Vec3f kRayDirections[3] = {Vec3f(0.2673f, 0.8018f, 0.5345f).normalized(), Vec3f(-0.8165f, 0.4082f, -0.4082f).normalized(),
                                 Vec3f(0.3015f, -0.6030f, -0.7385f).normalized()};

}  // namespace

SurfaceIndex::SurfaceIndex(mesh::EmbreeDevice& device, std::vector<Vec3f> positions, std::vector<std::uint32_t> indices, bool deforming)
    : device_(device), positions_(std::move(positions)), indices_(std::move(indices)) {
  indices_.resize(indices_.size() / 3 * 3);
  for (std::uint32_t i : indices_)
    if (i >= positions_.size()) throw std::invalid_argument("a surface's triangle refers to a vertex it does not have");
  for (const Vec3f& p : positions_) bounds_.extendBy(p);
  scene_ = rtcNewScene(device_.handle());
  // Robust: a ray through a shared edge or vertex is not lost between its triangles.
  rtcSetSceneFlags(scene_, static_cast<RTCSceneFlags>(RTC_SCENE_FLAG_ROBUST | (deforming ? RTC_SCENE_FLAG_DYNAMIC : RTC_SCENE_FLAG_NONE)));
  rtcSetSceneBuildQuality(scene_, deforming ? RTC_BUILD_QUALITY_LOW : RTC_BUILD_QUALITY_MEDIUM);
  if (!indices_.empty()) {
    geometry_ = rtcNewGeometry(device_.handle(), RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geometry_, deforming ? RTC_BUILD_QUALITY_REFIT : RTC_BUILD_QUALITY_MEDIUM);
    // Embree's own buffers (padded as its SIMD loads need), filled from ours.
    auto* vertices =
        static_cast<float*>(rtcSetNewGeometryBuffer(geometry_, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), positions_.size()));
    auto* triangles = static_cast<std::uint32_t*>(
        rtcSetNewGeometryBuffer(geometry_, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t), facetCount()));
    if (vertices && triangles) {
      std::memcpy(vertices, positions_.data(), positions_.size() * sizeof(Vec3f));
      std::memcpy(triangles, indices_.data(), indices_.size() * sizeof(std::uint32_t));
      rtcCommitGeometry(geometry_);
      rtcAttachGeometry(scene_, geometry_);
    }
  }
  rtcCommitScene(scene_);
  try {
    device_.check("building a penetration query scene");
  } catch (...) {
    if (geometry_) rtcReleaseGeometry(geometry_);
    rtcReleaseScene(scene_);
    throw;
  }
}

SurfaceIndex::~SurfaceIndex() {
  if (geometry_) rtcReleaseGeometry(geometry_);
  rtcReleaseScene(scene_);
}

void SurfaceIndex::update(std::span<const Vec3f> positions) {
  if (positions.size() != positions_.size()) throw std::invalid_argument("a surface's update must keep its vertex count");
  std::copy(positions.begin(), positions.end(), positions_.begin());
  bounds_.makeEmpty();
  for (const Vec3f& p : positions_) bounds_.extendBy(p);
  if (!geometry_) return;
  auto* vertices = static_cast<float*>(rtcGetGeometryBufferData(geometry_, RTC_BUFFER_TYPE_VERTEX, 0));
  std::memcpy(vertices, positions_.data(), positions_.size() * sizeof(Vec3f));
  rtcUpdateGeometryBuffer(geometry_, RTC_BUFFER_TYPE_VERTEX, 0);
  rtcCommitGeometry(geometry_);
  rtcCommitScene(scene_);
  device_.check("refitting a penetration query scene");
}

namespace {

struct ClosestQuery {
  const SurfaceIndex* surface;
  Vec3f p;
  SurfaceIndex::Closest best;
};

bool closestCallback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<ClosestQuery*>(args->userPtr);
  const std::span<const std::uint32_t> idx = q->surface->indices();
  const std::span<const Vec3f> pos = q->surface->positions();
  const std::uint32_t t = args->primID;
  const Vec3f point = closestPointOnTriangle(q->p, pos[idx[3 * t]], pos[idx[3 * t + 1]], pos[idx[3 * t + 2]]);
  const float d = (point - q->p).length();
  if (d > args->query->radius) return false;  // beyond `within`, or than the best so far
  // The lowest facet on a tie, whatever order the BVH visits them in.
  if (d < q->best.distance || (d == q->best.distance && t < q->best.facet)) {
    q->best = {d, t, point};
    if (d < args->query->radius) {
      args->query->radius = d;
      return true;
    }
  }
  return false;
}

struct OverlapQuery {
  const SurfaceIndex* surface;
  Imath::Box3f box;
  std::vector<std::uint32_t>* out;
};

bool overlapCallback(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<OverlapQuery*>(args->userPtr);
  const std::span<const std::uint32_t> idx = q->surface->indices();
  const std::span<const Vec3f> pos = q->surface->positions();
  const std::uint32_t t = args->primID;
  if (triangleBox(pos[idx[3 * t]], pos[idx[3 * t + 1]], pos[idx[3 * t + 2]]).intersects(q->box)) q->out->push_back(t);
  return false;
}

}  // namespace

SurfaceIndex::Closest SurfaceIndex::closest(const Vec3f& p, float within) const {
  ClosestQuery q{this, p, {}};
  if (!geometry_) return q.best;
  RTCPointQuery query;
  query.x = p.x;
  query.y = p.y;
  query.z = p.z;
  query.time = 0;
  query.radius = within;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(scene_, &query, &context, &closestCallback, &q);
  return q.best;
}

void SurfaceIndex::overlapping(const Imath::Box3f& box, std::vector<std::uint32_t>& out) const {
  out.clear();
  if (!geometry_ || box.isEmpty() || !box.intersects(bounds_)) return;
  OverlapQuery q{this, box, &out};
  const Vec3f centre = (box.min + box.max) * 0.5f;
  RTCPointQuery query;
  query.x = centre.x;
  query.y = centre.y;
  query.z = centre.z;
  query.time = 0;
  query.radius = (box.max - centre).length();  // the sphere round the box: a superset, filtered exactly above
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(scene_, &query, &context, &overlapCallback, &q);
  // A triangle can sit in more than one leaf; and the visiting order is the BVH's.
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

bool SurfaceIndex::inside(const Vec3f& p) const {
  if (!geometry_ || !bounds_.intersects(p)) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  int votes = 0;
  for (int r = 0; r < 3; ++r) {
    int crossings = 0;
    float tnear = 0;
    // Each hit, then on past it: hits within kTouchTolerance of each other (one crossing through a
    // shared edge or vertex) count once. The bound only guards against a degenerate mesh.
    for (int guard = 0; guard < 100000; ++guard) {
      RTCRayHit rh;
      rh.ray.org_x = p.x;
      rh.ray.org_y = p.y;
      rh.ray.org_z = p.z;
      rh.ray.dir_x = kRayDirections[r].x;
      rh.ray.dir_y = kRayDirections[r].y;
      rh.ray.dir_z = kRayDirections[r].z;
      rh.ray.tnear = tnear;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.time = 0;
      rh.ray.mask = 0xFFFFFFFFu;
      rh.ray.id = 0;
      rh.ray.flags = 0;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene_, &context, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
      ++crossings;
      tnear = rh.ray.tfar + kTouchTolerance;
    }
    votes += crossings & 1;
    // Two votes decide.
    if (votes == 2 || votes + (2 - r) < 2) break;
  }
  return votes >= 2;
}

bool trianglesCross(const Vec3f (&a)[3], const Vec3f (&b)[3], float tolerance) {
  // Signed distances of one triangle's corners to the other's plane, snapped to 0 within the
  // tolerance; no strict change of sign: at most touching.
  auto side = [&](const Vec3f (&t)[3], const Vec3f (&plane)[3], float (&d)[3], Vec3f& normal) {
    normal = (plane[1] - plane[0]) % (plane[2] - plane[0]);
    const float length = normal.length();
    if (!(length > 0)) return false;  // a degenerate triangle crosses nothing
    normal /= length;
    bool positive = false, negative = false;
    for (int i = 0; i < 3; ++i) {
      d[i] = normal ^ (t[i] - plane[0]);
      if (std::abs(d[i]) <= tolerance) d[i] = 0;
      positive = positive || d[i] > 0;
      negative = negative || d[i] < 0;
    }
    return positive && negative;
  };
  float da[3], db[3];
  Vec3f na, nb;
  if (!side(a, b, da, nb) || !side(b, a, db, na)) return false;
  Vec3f line = na % nb;
  const float length = line.length();
  if (!(length > 1e-12f)) return false;
  line /= length;
  // The stretch of the common line inside each triangle: where its edges meet the other's plane.
  auto interval = [&](const Vec3f (&t)[3], const float (&d)[3], float& lo, float& hi) {
    lo = std::numeric_limits<float>::infinity();
    hi = -lo;
    for (int i = 0; i < 3; ++i) {
      const int j = (i + 1) % 3;
      if (d[i] == 0) {
        lo = std::min(lo, line ^ t[i]);
        hi = std::max(hi, line ^ t[i]);
      }
      if ((d[i] < 0 && d[j] > 0) || (d[i] > 0 && d[j] < 0)) {
        const float s = line ^ (t[i] + (t[j] - t[i]) * (d[i] / (d[i] - d[j])));
        lo = std::min(lo, s);
        hi = std::max(hi, s);
      }
    }
  };
  float aLo, aHi, bLo, bHi;
  interval(a, da, aLo, aHi);
  interval(b, db, bLo, bHi);
  return std::min(aHi, bHi) - std::max(aLo, bLo) > tolerance;
}

std::vector<VertexDepth> verticesInside(const SurfaceIndex& solid, std::span<const Vec3f> positions, std::span<const std::uint32_t> subset) {
  const std::size_t count = subset.empty() ? positions.size() : subset.size();
  std::vector<VertexDepth> found(count);
  std::vector<char> inside(count, 0);
  const Imath::Box3f box = expanded(solid.bounds(), kTouchTolerance);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 64), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i != range.end(); ++i) {
      const std::size_t v = subset.empty() ? i : subset[i];
      if (v >= positions.size() || !box.intersects(positions[v])) continue;
      if (!solid.inside(positions[v])) continue;
      const SurfaceIndex::Closest c = solid.closest(positions[v]);
      if (c.distance <= kTouchTolerance) continue;
      found[i] = {static_cast<std::uint32_t>(v), c.distance, c.facet};
      inside[i] = 1;
    }
  });
  std::vector<VertexDepth> out;
  for (std::size_t i = 0; i < count; ++i)
    if (inside[i]) out.push_back(found[i]);
  if (!subset.empty()) std::sort(out.begin(), out.end(), [](const VertexDepth& a, const VertexDepth& b) { return a.vertex < b.vertex; });
  return out;
}

namespace {

// The most cells one facet's search looks at: far more than any facet needs (a search ends when
// no cell can beat the deepest point by kDepthTolerance); only a bound on a degenerate input.
constexpr int kCellBudget = 1 << 16;
// The first pass's budget per facet: enough for a lower bound of the surface's depth, with which
// the second pass drops at once every facet that cannot beat it.
constexpr int kFirstPassBudget = 8;

struct FacetDepth {
  bool inside = false;  // a part of the facet is inside (it crosses the solid's surface, or lies inside)
  float depth = 0;
  Vec3f point{0.0f};
  std::uint32_t solidFacet = 0;
  float unresolved = 0;  // the highest bound of the cells left when the search stopped (0: none left)
};

// Branch and bound over one facet of a surface: its deepest point inside `solid`, as far as it can
// beat `floor` (the depth found elsewhere on the surface) by kDepthTolerance. A cell is a triangle
// of the facet, split in two across its longest edge, with the solid's triangles that may touch it.
FacetDepth deepestOfFacet(const SurfaceIndex& solid, const Vec3f (&corners)[3], float floor, int budget, std::vector<std::uint32_t>& pool) {
  FacetDepth result;
  const Imath::Box3f facetBox = expanded(triangleBox(corners[0], corners[1], corners[2]), kTouchTolerance);
  if (!facetBox.intersects(solid.bounds())) return result;
  pool.clear();
  solid.overlapping(facetBox, pool);
  const std::span<const Vec3f> pos = solid.positions();
  const std::span<const std::uint32_t> idx = solid.indices();
  auto solidTriangle = [&](std::uint32_t t, Vec3f (&out)[3]) {
    for (int k = 0; k < 3; ++k) out[k] = pos[idx[3 * t + k]];
  };
  struct Cell {
    Vec3f p[3];
    float bound = 0;            // no point of the cell is deeper than this
    bool inside = false;        // wholly inside (crosses nothing, and a point of it is inside)
    std::uint32_t first = 0;    // its candidates: pool[first, first + count)
    std::uint32_t count = 0;
    int order = 0;              // ties in bound go in the order the cells were made
  };
  // The parent's candidates whose boxes meet the cell's, appended to the pool; whether one crosses.
  auto narrow = [&](Cell& cell, std::uint32_t first, std::uint32_t count) {
    const Imath::Box3f box = expanded(triangleBox(cell.p[0], cell.p[1], cell.p[2]), kTouchTolerance);
    cell.first = static_cast<std::uint32_t>(pool.size());
    bool crossing = false;
    Vec3f other[3];
    for (std::uint32_t i = first; i < first + count; ++i) {
      const std::uint32_t t = pool[i];
      solidTriangle(t, other);
      if (!triangleBox(other[0], other[1], other[2]).intersects(box)) continue;
      pool.push_back(t);
      crossing = crossing || trianglesCross(cell.p, other);
    }
    cell.count = static_cast<std::uint32_t>(pool.size()) - cell.first;
    return crossing;
  };
  auto consider = [&](const Vec3f& p, float depth, const SurfaceIndex::Closest& c) {
    if (depth > kTouchTolerance && depth > result.depth) {
      result.depth = depth;
      result.point = p;
      result.solidFacet = c.facet;
    }
  };
  // Evaluates a cell: false when no part of it can be inside.
  auto evaluate = [&](Cell& cell, std::uint32_t first, std::uint32_t count) {
    const Vec3f centre = (cell.p[0] + cell.p[1] + cell.p[2]) / 3.0f;
    float radius = 0;
    for (const Vec3f& p : cell.p) radius = std::max(radius, (p - centre).length());
    const bool crossing = !cell.inside && narrow(cell, first, count);
    if (!cell.inside && cell.count == 0) {
      // No triangle of the solid within kTouchTolerance: wholly on one side, which its centre
      // tells (the common case, and the cheap one: no point query).
      if (!solid.inside(centre)) return false;
      cell.inside = true;
    } else if (!cell.inside && !crossing) {
      // Wholly on one side: the first of its centre and corners clear of the surface says which.
      bool decided = false;
      for (int k = -1; k < 3 && !decided; ++k) {
        const Vec3f& p = k < 0 ? centre : cell.p[k];
        if (solid.closest(p).distance <= kTouchTolerance) continue;
        if (!solid.inside(p)) return false;
        decided = true;
      }
      if (!decided) return false;  // touching all over (a face lying on the other surface)
      cell.inside = true;
    }
    result.inside = true;
    const SurfaceIndex::Closest c = solid.closest(centre);
    float depth = 0;  // at the centre, signed
    if (c.distance > kTouchTolerance) depth = cell.inside || solid.inside(centre) ? c.distance : -c.distance;
    consider(centre, depth, c);
    // Depth is 1-Lipschitz; and below the distance to the centre's nearest triangle, which is
    // convex, so at most its largest value at a corner.
    Vec3f t[3];
    solidTriangle(c.facet, t);
    float cornerBound = 0;
    for (const Vec3f& p : cell.p) cornerBound = std::max(cornerBound, pointTriangleDistance(p, t[0], t[1], t[2]));
    cell.bound = std::min((depth == 0 ? kTouchTolerance : depth) + radius, cornerBound);
    return true;
  };
  const std::uint32_t facetCandidates = static_cast<std::uint32_t>(pool.size());
  Cell root{{corners[0], corners[1], corners[2]}};
  if (!evaluate(root, 0, facetCandidates)) return result;
  for (const Vec3f& p : corners) {
    const SurfaceIndex::Closest c = solid.closest(p);
    if (c.distance > kTouchTolerance && (root.inside || solid.inside(p))) consider(p, c.distance, c);
  }
  auto lower = [](const Cell& a, const Cell& b) { return a.bound < b.bound || (a.bound == b.bound && a.order > b.order); };
  std::priority_queue<Cell, std::vector<Cell>, decltype(lower)> open(lower);
  auto worth = [&](const Cell& cell) { return cell.bound > std::max(result.depth, floor) + kDepthTolerance; };
  if (worth(root)) open.push(root);
  int made = 1;
  while (!open.empty() && made < budget) {
    const Cell cell = open.top();
    open.pop();
    if (!worth(cell)) break;  // best first: nothing left can beat it
    // Across the longest edge (a sliver's radius halves in one split, not in log(aspect) of them).
    int longest = 0;
    for (int k = 1; k < 3; ++k)
      if ((cell.p[(k + 1) % 3] - cell.p[k]).length2() > (cell.p[(longest + 1) % 3] - cell.p[longest]).length2()) longest = k;
    const Vec3f& a = cell.p[longest];
    const Vec3f& b = cell.p[(longest + 1) % 3];
    const Vec3f& c = cell.p[(longest + 2) % 3];
    const Vec3f m = (a + b) * 0.5f;
    Cell children[2] = {{{a, m, c}}, {{m, b, c}}};
    for (Cell& child : children) {
      child.inside = cell.inside;
      child.order = made++;
      if (evaluate(child, cell.first, cell.count) && worth(child)) open.push(child);
    }
  }
  if (!open.empty() && worth(open.top())) result.unresolved = open.top().bound;
  return result;
}

}  // namespace

SurfaceDepth surfaceInside(const SurfaceIndex& surface, const SurfaceIndex& solid) {
  const std::size_t facets = surface.facetCount();
  std::vector<FacetDepth> perFacet(facets);
  const std::span<const Vec3f> pos = surface.positions();
  const std::span<const std::uint32_t> idx = surface.indices();
  // Two passes, each parallel over facets with a result per facet: a few cells each for a lower
  // bound of the whole surface's depth, then the search of every facet that can beat it. The
  // bound is the same for any thread count, and so is everything after it.
  auto pass = [&](bool first, float floor, int budget) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, facets, 16), [&](const tbb::blocked_range<std::size_t>& range) {
      std::vector<std::uint32_t> pool;
      for (std::size_t f = range.begin(); f != range.end(); ++f) {
        // The second pass searches again only where the first stopped short and can beat the bound.
        if (!first && !(perFacet[f].unresolved > floor + kDepthTolerance)) continue;
        const Vec3f corners[3] = {pos[idx[3 * f]], pos[idx[3 * f + 1]], pos[idx[3 * f + 2]]};
        const FacetDepth found = deepestOfFacet(solid, corners, floor, budget, pool);
        if (first || found.depth >= perFacet[f].depth) perFacet[f] = found;
      }
    });
  };
  if (solid.facetCount() > 0 && !surface.bounds().isEmpty() && surface.bounds().intersects(solid.bounds())) {
    pass(true, 0, kFirstPassBudget);
    float floor = 0;
    for (const FacetDepth& d : perFacet) floor = std::max(floor, d.depth);
    pass(false, floor, kCellBudget);
  }
  SurfaceDepth out;
  for (std::size_t f = 0; f < facets; ++f) {
    const FacetDepth& d = perFacet[f];
    if (!d.inside) continue;
    ++out.facets;
    if (d.depth > out.depth) out = {out.facets, d.depth, static_cast<std::uint32_t>(f), d.point, d.solidFacet};
  }
  return out;
}

}  // namespace hf::grasp
