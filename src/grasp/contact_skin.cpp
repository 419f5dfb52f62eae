#include "grasp/contact_skin.h"

#include "grasp/intersection.h"


#include "jld/jld_formulas.h"
#include "jld/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hf::grasp {

namespace {

using jld::formulas::smoothstep01;

inline constexpr int kLiftRounds = 2;
inline constexpr int kVolumeRounds = 3;
// A lift is at most this many times the depth it cures (a sample with a small share of the
// flattened corners: the centroid of a triangle with one flattened corner).
inline constexpr float kMaxLiftGain = 3.0f;
// A pad within this share of its volume is left as it is.
inline constexpr double kVolumeSlack = 1e-4;
inline constexpr float kInfinity = std::numeric_limits<float>::infinity();
// Metres: the most a round's push h may be (a pad with few free vertices round a wide patch would
// otherwise be pushed far out to keep its volume).
inline constexpr float kMaxBulge = 0.002f;
// Edges (pushOffEdges), metres: a pad's triangle is looked at when a corner was this near an object
// at the flattening (the lifts and bulges move it less), an object's point when it is this near
// the triangles' box; and the rounds.
inline constexpr float kEdgeNear = 0.003f;
inline constexpr float kEdgeReach = 0.002f;
inline constexpr int kEdgeRounds = 2;
// The least barycentric weight of a point over a triangle's inside (not on its border).
inline constexpr float kEdgeInside = 1e-3f;

// The scratch's slices (ContactSkinBinding::scratchSize).
struct Slices {
  float* target;  // 3 per vertex: the flattened position
  float* normal;  // 3 per vertex: the outward normal of the object's facet it was flattened onto
  float* lift;    // 1 per vertex: this round's lift; before the lifts, the depth it was found at
  float* state;   // 1 per vertex: 0 free, 1 + the object it lies on
  float* near;    // 1 per vertex: the distance to its pad's nearest flattened vertex (infinity: none)
  float* dir;     // 3 per vertex: the bulge's direction times its weight (0: not moved); the edges' push
  float* gap;     // 1 per vertex: its distance to the nearest held object at the flattening (infinity:
                  // farther than kEdgeNear from every object's box)
  float* before;  // 1 per pad: its volume before the job (0: not touched)
  float* height;  // 1 per pad: this round's push h
  float* change;  // 1 per pad: V after / V before - 1
  Slices(std::span<float> s, std::size_t n, std::size_t pads)
      : target(s.data()), normal(target + 3 * n), lift(normal + 3 * n), state(lift + n), near(state + n), dir(near + n),
        gap(dir + 3 * n), before(gap + n), height(before + pads), change(height + pads) {}
};

Vec3f load(const float* a, std::size_t i) { return Vec3f(a[3 * i], a[3 * i + 1], a[3 * i + 2]); }
void store(float* a, std::size_t i, const Vec3f& v) { a[3 * i] = v.x, a[3 * i + 1] = v.y, a[3 * i + 2] = v.z; }

Vec3f facetNormal(const SurfaceIndex& surface, std::uint32_t facet) {
  const std::span<const Vec3f> p = surface.positions();
  const std::uint32_t* c = &surface.indices()[3 * static_cast<std::size_t>(facet)];
  const Vec3f n = (p[c[1]] - p[c[0]]) % (p[c[2]] - p[c[0]]);
  const float length = n.length();
  return length > 0 ? n / length : Vec3f(0, 0, 0);
}

// Whether p, `c` its nearest point of `surface`, is inside it. A point clearly on the outer side of
// the nearest facet's plane is outside without the ray test (the rays are most of the job's time);
// near an edge or a vertex, or on the inner side, the ray parity decides.
bool insideNear(const SurfaceIndex& surface, const Vec3f& p, const SurfaceIndex::Closest& c) {
  if (!(c.distance > kTouchTolerance)) return false;
  if (((p - c.point) ^ facetNormal(surface, c.facet)) > 0.5f * c.distance) return false;
  return surface.inside(p);
}

// How deep `p` lies inside `surface` (0 outside or touching), with its nearest point.
float depthInside(const SurfaceIndex& surface, const Vec3f& p, SurfaceIndex::Closest* nearest = nullptr) {
  Imath::Box3f box = surface.bounds();
  if (box.isEmpty() || !box.intersects(p)) return 0.0f;
  const SurfaceIndex::Closest c = surface.closest(p, kContactSkinMaxDepth);
  if (nearest) *nearest = c;
  if (!(c.distance < kInfinity)) return 0.0f;
  return insideNear(surface, p, c) ? c.distance : 0.0f;
}

// Flattens `p` onto the first object it is inside or within the clearance of: true with the new
// position, the facet's normal, the object and the depth found. `gap`, when given: p's distance to
// the nearest object whose box grown by kEdgeNear holds it (infinity: none).
bool flatten(std::span<const SurfaceIndex* const> objects, Vec3f& p, Vec3f& normal, int& object, float& depth, float* gap = nullptr) {
  bool moved = false;
  if (gap) *gap = kInfinity;
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const SurfaceIndex& surface = *objects[o];
    Imath::Box3f box = surface.bounds();
    if (box.isEmpty()) continue;
    const float grow = gap ? kEdgeNear : kContactSkinClearance;
    box.min -= Vec3f(grow), box.max += Vec3f(grow);
    if (!box.intersects(p)) continue;
    const SurfaceIndex::Closest c = surface.closest(p, kContactSkinMaxDepth);
    if (!(c.distance < kInfinity)) continue;
    if (gap) *gap = std::min(*gap, c.distance);
    const bool in = insideNear(surface, p, c);
    if (!in && !(c.distance < kContactSkinClearance)) continue;
    normal = facetNormal(surface, c.facet);
    p = c.point + normal * kContactSkinClearance;
    depth = std::max(depth, in ? c.distance : 0.0f);
    object = static_cast<int>(o);
    moved = true;
  }
  return moved;
}

// The header's step 4, Edges: the held objects' vertices and edges' middles that poke through a
// pad's triangles between their corners (a glass's rim, a cube's edge: no skin vertex inside, so
// neither the flattening nor the lifts see them) push those triangles' corners back.
// Only a pad's triangles near an object are looked at: those with a corner within kEdgeNear of one
// at the flattening (`gap`, per vertex); and only the objects' points within kEdgeReach of those
// triangles' box, gathered once per run. Each such point q is measured against the pad's near
// triangles: when q lies on the inner side of the nearest one (by more than the touch tolerance, at
// most kContactSkinPadCompression) and over its inside, that triangle's corners move back along its
// normal (into the hand, away from the object: the pad gives way to the edge), corner i by
// (depth + clearance) w_i / sum w_j^2 (w the barycentric weights of q's nearest point on it), so
// that the point of the triangle over q comes out by the clearance; a corner takes the largest push
// of the points over it. kEdgeRounds rounds. Each pad writes only its own vertices (its triangles
// have all three corners in it): the same bits for any ParallelFor. Returns the vertices moved.
std::size_t pushOffEdges(const ContactSkinBinding& b, std::span<const SurfaceIndex* const> objects, std::span<Vec3f> positions, const float* gap,
                         float* push, ParallelFor parallelFor) {
  const std::size_t pads = b.pads.size();
  std::vector<std::vector<std::size_t>> near(pads);  // per pad: offsets into its triangles
  std::vector<Imath::Box3f> boxes(pads);
  forChunks(parallelFor, 0, pads, 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p != end; ++p) {
      const std::vector<std::uint32_t>& t = b.pads[p].triangles;
      for (std::size_t k = 0; k + 2 < t.size(); k += 3) {
        if (!(std::min({gap[t[k]], gap[t[k + 1]], gap[t[k + 2]]}) < kEdgeNear)) continue;
        near[p].push_back(k);
        for (int i = 0; i < 3; ++i) boxes[p].extendBy(positions[t[k + static_cast<std::size_t>(i)]]);
      }
    }
  });
  Imath::Box3f all;
  for (std::size_t p = 0; p < pads; ++p)
    if (!near[p].empty()) all.extendBy(boxes[p]);
  if (all.isEmpty()) return 0;
  all.min -= Vec3f(2 * kEdgeReach), all.max += Vec3f(2 * kEdgeReach);
  // The objects' points that could poke through: their vertices and their edges' middles (each edge
  // once: the corner pair in ascending order) near the near triangles. (A scan: the objects' own
  // index, SurfaceIndex::overlapping, with the sorting its list then needs, was no faster on the
  // benchmark's held ball.)
  std::vector<Vec3f> probes;
  for (const SurfaceIndex* object : objects) {
    if (!all.intersects(object->bounds())) continue;
    const std::span<const Vec3f> points = object->positions();
    const std::span<const std::uint32_t> corners = object->indices();
    for (const Vec3f& q : points)
      if (all.intersects(q)) probes.push_back(q);
    for (std::size_t t = 0; t + 2 < corners.size(); t += 3)
      for (std::size_t i = 0; i < 3; ++i) {
        const std::uint32_t from = corners[t + i], to = corners[t + (i + 1) % 3];
        if (from >= to) continue;
        const Vec3f q = (points[from] + points[to]) * 0.5f;
        if (all.intersects(q)) probes.push_back(q);
      }
  }
  if (probes.empty()) return 0;
  std::vector<std::uint32_t> moved(pads, 0);
  forChunks(parallelFor, 0, pads, 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p != end; ++p) {
      if (near[p].empty()) continue;
      const std::vector<std::uint32_t>& tri = b.pads[p].triangles;
      // Per near triangle its bounding sphere (centre, radius): most triangles are ruled out for a
      // point by it, before the exact closest point.
      std::vector<Vec3f> centres(near[p].size());
      std::vector<float> radii(near[p].size());
      for (int round = 0; round < kEdgeRounds; ++round) {
        Imath::Box3f box;
        for (std::size_t j = 0; j < near[p].size(); ++j) {
          const std::size_t k = near[p][j];
          centres[j] = (positions[tri[k]] + positions[tri[k + 1]] + positions[tri[k + 2]]) / 3.0f;
          radii[j] = 0;
          for (std::size_t i = 0; i < 3; ++i) {
            box.extendBy(positions[tri[k + i]]);
            store(push, tri[k + i], Vec3f(0, 0, 0));
            radii[j] = std::max(radii[j], (positions[tri[k + i]] - centres[j]).length());
          }
        }
        box.min -= Vec3f(kEdgeReach), box.max += Vec3f(kEdgeReach);
        bool any = false;
        for (const Vec3f& q : probes) {
          if (!box.intersects(q)) continue;
          float nearest = kEdgeReach;
          std::size_t facet = tri.size();
          Vec3f on(0, 0, 0);
          for (std::size_t j = 0; j < near[p].size(); ++j) {
            if ((q - centres[j]).length() - radii[j] >= nearest) continue;
            const std::size_t k = near[p][j];
            const Vec3f point = closestPointOnTriangle(q, positions[tri[k]], positions[tri[k + 1]], positions[tri[k + 2]]);
            const float distance = (q - point).length();
            if (distance < nearest) nearest = distance, facet = k, on = point;
          }
          if (facet == tri.size()) continue;
          const Vec3f &a = positions[tri[facet]], &c1 = positions[tri[facet + 1]], &c2 = positions[tri[facet + 2]];
          Vec3f normal = (c1 - a) % (c2 - a);
          const float area2 = normal.length();
          if (!(area2 > 0)) continue;
          normal /= area2;
          const float depth = -((q - on) ^ normal);
          if (!(depth > kTouchTolerance) || depth > kContactSkinPadCompression) continue;
          // The barycentric weights of `on`. Only a point over the triangle's inside: nearest to its
          // border, the face's normal does not tell the skin's inner side from its outer one (a
          // point beside a convex pad would count as behind it); a neighbour it lies over, or the
          // lifts, see to it.
          const float w1 = (((on - a) % (c2 - a)) ^ normal) / area2, w2 = (((c1 - a) % (on - a)) ^ normal) / area2;
          const float w[3] = {1.0f - w1 - w2, w1, w2};
          if (std::min({w[0], w[1], w[2]}) < kEdgeInside) continue;
          const float sum2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
          for (std::size_t i = 0; i < 3; ++i) {
            const std::uint32_t v = tri[facet + i];
            const float amount = (depth + kContactSkinClearance) * w[i] / sum2;
            if (amount > load(push, v).length()) store(push, v, -normal * amount);  // back into the hand: the pad gives
          }
          any = true;
        }
        if (!any) break;
        for (std::size_t k : near[p])
          for (std::size_t i = 0; i < 3; ++i) {
            const std::uint32_t v = tri[k + i];
            const Vec3f d = load(push, v);
            if (d == Vec3f(0, 0, 0)) continue;
            positions[v] += d;
            store(push, v, Vec3f(0, 0, 0));  // a corner of several near triangles moves once
            if (round == 0) ++moved[p];
          }
      }
    }
  });
  std::size_t total = 0;
  for (std::uint32_t m : moved) total += m;
  return total;
}

// The summed area vector of the triangles round v (3 dV / dx_v).
Vec3f areaVector(const ContactSkinBinding& b, std::span<const Vec3f> positions, std::size_t v) {
  Vec3f area(0, 0, 0);
  for (std::uint32_t k = b.adjacency.offsets[v]; k < b.adjacency.offsets[v + 1]; ++k) {
    const std::uint32_t* c = &b.indices[3 * static_cast<std::size_t>(b.adjacency.triangles[k])];
    area += (positions[c[1]] - positions[c[0]]) % (positions[c[2]] - positions[c[0]]);
  }
  return area * 0.5f;
}

}  // namespace

ContactSkinBinding bindContactSkin(const jld::JldBinding& jld, std::span<const std::uint32_t> indices) {
  ContactSkinBinding out;
  const std::size_t n = jld.vertexCount();
  if (indices.size() % 3 != 0) return out;
  for (std::uint32_t index : indices)
    if (index >= n) return out;
  const std::vector<jld::Segment>& segments = jld.segments.segments;
  std::vector<int> padOfSegment(segments.size(), -1);
  out.padOf.assign(n, -1);
  for (std::size_t v = 0; v < n; ++v) {
    if (jld.offsets[v] == jld.offsets[v + 1]) continue;
    const std::size_t s = jld.influences[jld.offsets[v]].segment;
    if (s >= segments.size() || segments[s].proximal < 0 || segments[s].distal < 0) continue;
    out.padOf[v] = static_cast<int>(s);  // the segment for now; pad numbers below
  }
  for (std::size_t s = 0; s < segments.size(); ++s) {
    ContactSkinBinding::Pad pad;
    pad.segment = static_cast<int>(s);
    pad.apex = segments[s].proximal;
    pad.end = segments[s].distal;
    for (std::size_t v = 0; v < n; ++v)
      if (out.padOf[v] == static_cast<int>(s)) pad.vertices.push_back(static_cast<std::uint32_t>(v));
    if (pad.vertices.empty()) continue;
    padOfSegment[s] = static_cast<int>(out.pads.size());
    out.pads.push_back(std::move(pad));
  }
  for (int& p : out.padOf)
    if (p >= 0) p = padOfSegment[static_cast<std::size_t>(p)];
  for (std::size_t t = 0; t < indices.size(); t += 3) {
    const int p = out.padOf[indices[t]];
    if (p >= 0 && out.padOf[indices[t + 1]] == p && out.padOf[indices[t + 2]] == p)
      out.pads[static_cast<std::size_t>(p)].triangles.insert(out.pads[static_cast<std::size_t>(p)].triangles.end(),
                                                             {indices[t], indices[t + 1], indices[t + 2]});
  }
  out.adjacency = mesh::buildVertexTriangles(n, indices);
  out.indices.assign(indices.begin(), indices.end());
  return out;
}

// Long: the job's passes in their order, each a short loop over vertices or pads; split up they
// would hand the same dozen spans to each other.
bool ContactSkinJob::Run() const {
  if (!binding) return false;
  const ContactSkinBinding& b = *binding;
  const std::size_t n = b.vertexCount(), pads = b.pads.size();
  if (positions.size() != n || scratch.size() != b.scratchSize() || (!normalWeight.empty() && normalWeight.size() != n) ||
      (!padVolumeChange.empty() && padVolumeChange.size() != pads))
    return false;
  for (const SurfaceIndex* object : objects)
    if (!object) return false;
  for (const ContactSkinBinding::Pad& pad : b.pads)
    if (pad.apex >= static_cast<int>(worldFrames.size()) || pad.end >= static_cast<int>(worldFrames.size())) return false;
  if (report) *report = {};
  if (!normalWeight.empty()) std::fill(normalWeight.begin(), normalWeight.end(), 0.0f);
  if (!padVolumeChange.empty()) std::fill(padVolumeChange.begin(), padVolumeChange.end(), 0.0f);
  if (objects.empty() || n == 0) return true;
  Slices s(scratch, n, pads);
  constexpr std::size_t kGrain = 256;
  // 1. Which vertices lie in or on an object, and where they flatten to.
  forChunks(parallelFor, 0, n, kGrain, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v != end; ++v) {
      Vec3f p = positions[v], normal(0, 0, 0);
      int object = -1;
      float depth = 0;
      const bool moved = flatten(objects, p, normal, object, depth, &s.gap[v]);
      store(s.target, v, p);
      store(s.normal, v, normal);
      s.lift[v] = depth;
      s.state[v] = moved ? static_cast<float>(object + 1) : 0.0f;
    }
  });
  std::size_t flattened = 0, tooDeep = 0;
  float deepest = 0;
  for (std::size_t v = 0; v < n; ++v)
    if (s.state[v] > 0) deepest = std::max(deepest, s.lift[v]);
  // A pad sunk deeper than a pad compresses is not a contact: left as it is (kContactSkinPadCompression).
  for (const ContactSkinBinding::Pad& pad : b.pads) {
    bool deep = false;
    for (std::uint32_t v : pad.vertices) deep = deep || (s.state[v] > 0 && s.lift[v] > kContactSkinPadCompression);
    if (!deep) continue;
    ++tooDeep;
    for (std::uint32_t v : pad.vertices) s.state[v] = 0.0f;
  }
  for (std::size_t v = 0; v < n; ++v) flattened += s.state[v] > 0 ? 1 : 0;
  if (report) report->padsTooDeep = tooDeep, report->deepestBefore = deepest;
  if (flattened == 0) {  // no vertex touches: only an object's edge between them may
    const std::size_t pushed = pushOffEdges(b, objects, positions, s.gap, s.dir, parallelFor);
    if (report) report->edgePushed = pushed;
    return true;
  }
  auto apexOf = [&](const ContactSkinBinding::Pad& pad) {
    const Mat44f& a = worldFrames[static_cast<std::size_t>(pad.apex)];
    const Mat44f& d = worldFrames[static_cast<std::size_t>(pad.end)];
    return Vec3f(a[3][0] + d[3][0], a[3][1] + d[3][1], a[3][2] + d[3][2]) * 0.5f;
  };
  // 2. The touched pads' volumes before, then the flattening written.
  forChunks(parallelFor, 0, pads, 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t p = begin; p != end; ++p) {
      const ContactSkinBinding::Pad& pad = b.pads[p];
      bool touched = false;
      for (std::uint32_t v : pad.vertices) touched = touched || s.state[v] > 0;
      s.before[p] = touched ? static_cast<float>(jld::regionVolume(positions, pad.triangles, {}, apexOf(pad))) : 0.0f;
      s.change[p] = 0.0f;
    }
  });
  forChunks(parallelFor, 0, n, kGrain, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v != end; ++v)
      if (s.state[v] > 0) positions[v] = load(s.target, v);
  });
  // 3. The lifts: the flattened triangles' chords brought out of the object.
  for (int round = 0; round < kLiftRounds; ++round) {
    forChunks(parallelFor, 0, n, kGrain, [&](std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v != end; ++v) {
        s.lift[v] = 0.0f;
        if (!(s.state[v] > 0)) continue;
        const SurfaceIndex& surface = *objects[static_cast<std::size_t>(s.state[v]) - 1];
        float lift = 0;
        auto sample = [&](const Vec3f& q, float share) {
          const float d = depthInside(surface, q);
          if (d > 0) lift = std::max(lift, std::min((d + kContactSkinClearance) / share, kMaxLiftGain * (d + kContactSkinClearance)));
        };
        sample(positions[v], 1.0f);
        for (std::uint32_t k = b.adjacency.offsets[v]; k < b.adjacency.offsets[v + 1]; ++k) {
          const std::uint32_t* c = &b.indices[3 * static_cast<std::size_t>(b.adjacency.triangles[k])];
          float corners = 0;
          for (int i = 0; i < 3; ++i) corners += s.state[c[i]] > 0 ? 1.0f : 0.0f;
          sample((positions[c[0]] + positions[c[1]] + positions[c[2]]) / 3.0f, corners / 3.0f);
          for (int i = 0; i < 3; ++i) {
            if (c[i] == v) continue;
            sample((positions[v] + positions[c[i]]) * 0.5f, s.state[c[i]] > 0 ? 1.0f : 0.5f);
          }
        }
        s.lift[v] = lift;
      }
    });
    forChunks(parallelFor, 0, n, kGrain, [&](std::size_t begin, std::size_t end) {
      for (std::size_t v = begin; v != end; ++v)
        if (s.lift[v] > 0) positions[v] += load(s.normal, v) * s.lift[v];
    });
  }
  // 4. Each free vertex's distance to its pad's nearest flattened vertex.
  forChunks(parallelFor, 0, pads, 1, [&](std::size_t begin, std::size_t end) {
    std::vector<Vec3f> patch;  // the pad's flattened vertices: a few dozen of its hundreds
    for (std::size_t p = begin; p != end; ++p) {
      const ContactSkinBinding::Pad& pad = b.pads[p];
      for (std::uint32_t v : pad.vertices) s.near[v] = s.state[v] > 0 ? 0.0f : kInfinity;
      if (!(s.before[p] != 0)) continue;
      patch.clear();
      for (std::uint32_t c : pad.vertices)
        if (s.state[c] > 0) patch.push_back(positions[c]);
      for (std::uint32_t v : pad.vertices) {
        if (s.state[v] > 0) continue;
        float nearest = kInfinity;
        for (const Vec3f& c : patch) nearest = std::min(nearest, (positions[v] - c).length());
        s.near[v] = nearest;
      }
    }
  });
  for (std::size_t v = 0; v < n; ++v)
    if (b.padOf[v] < 0) s.near[v] = s.state[v] > 0 ? 0.0f : kInfinity;
  // 5. The bulges: per touched pad, its lost volume given back round the patch.
  for (int round = 0; round < kVolumeRounds; ++round) {
    forChunks(parallelFor, 0, pads, 1, [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p != end; ++p) {
        const ContactSkinBinding::Pad& pad = b.pads[p];
        s.height[p] = 0.0f;
        if (!(s.before[p] != 0)) continue;
        const double volume = jld::regionVolume(positions, pad.triangles, {}, apexOf(pad));
        const double lost = static_cast<double>(s.before[p]) - volume;
        if (!(lost > kVolumeSlack * std::abs(static_cast<double>(s.before[p])))) continue;
        double rate = 0;
        for (std::uint32_t v : pad.vertices) {
          store(s.dir, v, Vec3f(0, 0, 0));
          if (s.state[v] > 0 || !(s.near[v] < kContactSkinBulgeRadius)) continue;
          const Vec3f area = areaVector(b, positions, v);
          const float length = area.length();
          if (!(length > 1e-14f)) continue;
          Vec3f d = area / length;
          // The part heading into the nearest held object taken off.
          for (const SurfaceIndex* object : objects) {
            const SurfaceIndex::Closest c = object->closest(positions[v], 2.0f * kContactSkinBulgeRadius);
            if (!(c.distance < kInfinity)) continue;
            const Vec3f m = facetNormal(*object, c.facet);
            const float into = d ^ m;
            if (into < 0) d -= m * into;
          }
          d *= 1.0f - smoothstep01(s.near[v] / kContactSkinBulgeRadius);
          store(s.dir, v, d);
          rate += static_cast<double>(area ^ d) / 3.0;
        }
        if (rate > 0) s.height[p] = static_cast<float>(std::min(lost / rate, static_cast<double>(kMaxBulge)));
      }
    });
    forChunks(parallelFor, 0, pads, 1, [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p != end; ++p) {
        const float h = s.height[p];
        if (h == 0.0f) continue;
        for (std::uint32_t v : b.pads[p].vertices) {
          const Vec3f d = load(s.dir, v);
          if (d == Vec3f(0, 0, 0)) continue;
          Vec3f q = positions[v] + d * h, normal(0, 0, 0);
          int object = -1;
          float depth = 0;
          if (flatten(objects, q, normal, object, depth)) {  // the bulge reached an object: it lies on it
            s.state[v] = static_cast<float>(object + 1);
            store(s.normal, v, normal);
            s.near[v] = 0.0f;
          }
          positions[v] = q;
          s.lift[v] = -1.0f;  // marks a bulged vertex for the report
        }
      }
    });
  }
  // 6. The objects' edges between the skin's vertices.
  const std::size_t pushed = pushOffEdges(b, objects, positions, s.gap, s.dir, parallelFor);
  // 7. The outputs.
  ContactSkinReport out;
  out.edgePushed = pushed;
  out.deepestBefore = deepest;
  out.padsTooDeep = tooDeep;
  for (std::size_t p = 0; p < pads; ++p) {
    if (!(s.before[p] != 0)) continue;
    const ContactSkinBinding::Pad& pad = b.pads[p];
    const double after = jld::regionVolume(positions, pad.triangles, {}, apexOf(pad));
    const float change = static_cast<float>(after / static_cast<double>(s.before[p]) - 1.0);
    if (!padVolumeChange.empty()) padVolumeChange[p] = change;
    out.largestVolumeChange = std::max(out.largestVolumeChange, std::abs(change));
    ++out.pads;
  }
  for (std::size_t v = 0; v < n; ++v) {
    if (s.state[v] > 0) ++out.flattened;
    else if (s.lift[v] < 0) ++out.bulged;
    if (!normalWeight.empty())
      normalWeight[v] = s.state[v] > 0 ? 1.0f : 1.0f - smoothstep01(s.near[v] / kContactSkinNormalRadius);
  }
  if (report) *report = out;
  return true;
}

bool ContactSkinNormalsJob::Run() const {
  const std::size_t n = positions.size();
  if (!adjacency || normals.size() != n || normalWeight.size() != n || adjacency->offsets.size() != n + 1 || indices.size() % 3 != 0)
    return false;
  for (std::uint32_t t : adjacency->triangles)
    if (3 * static_cast<std::size_t>(t) + 2 >= indices.size()) return false;
  forChunks(parallelFor, 0, n, 256, [&](std::size_t begin, std::size_t end) {
    for (std::size_t v = begin; v != end; ++v) {
      const float w = normalWeight[v];
      if (!(w > 0)) continue;
      Vec3f area(0, 0, 0);
      for (std::uint32_t k = adjacency->offsets[v]; k < adjacency->offsets[v + 1]; ++k) {
        const std::uint32_t* c = &indices[3 * static_cast<std::size_t>(adjacency->triangles[k])];
        area += (positions[c[1]] - positions[c[0]]) % (positions[c[2]] - positions[c[0]]);
      }
      const float length = area.length();
      if (!(length > 0) || !std::isfinite(length)) continue;
      const Vec3f blended = normals[v] * (1.0f - w) + area * (w / length);
      const float bl = blended.length();
      if (bl > 1e-6f && std::isfinite(bl)) normals[v] = blended / bl;
    }
  });
  return true;
}

}  // namespace hf::grasp
