#include "jld/palm_contact.h"

#include "jld/jld_formulas.h"
#include "jld/segments.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string_view>

namespace hf::jld {

namespace {

using formulas::smoothstep01;

// How far a vertex at signed distance d from the palm's skin is pushed out (before its reach and
// the kernels' confidence): what is missing to the margin, with a quadratic start within the
// softness so that the push's slope is continuous.
float softPush(float d) {
  constexpr float m = kPalmContactMargin, s = kPalmContactSoftness;
  if (d >= m + s) return 0.0f;
  if (d <= m - s) return m - d;
  const float u = m + s - d;
  return u * u / (4.0f * s);
}

// Skin vertices (position, normal, kernel radius) binned in a uniform grid whose cells are at least
// as wide as the largest radius among them: a query reads its own cell and the 26 around it.
class PalmGrid {
 public:
  struct Entry {
    Vec3f position, normal;
    float radius = 0;
    std::uint32_t index = 0;  // its index in its ContactPatch
  };

  // `entries` binned (their order within a cell kept), cells of at least `minCell`, over [lo, hi].
  void build(const std::vector<Entry>& entries, const Vec3f& lo, const Vec3f& hi, float minCell) {
    cell_ = std::max(minCell, 1e-4f);
    for (const Entry& e : entries) cell_ = std::max(cell_, e.radius);
    origin_ = lo;
    n_[0] = cellsAlong(hi.x - lo.x);
    n_[1] = cellsAlong(hi.y - lo.y);
    n_[2] = cellsAlong(hi.z - lo.z);
    start_.assign(static_cast<std::size_t>(n_[0] * n_[1] * n_[2]) + 1, 0);
    cellOfEntry_.resize(entries.size());
    for (std::size_t i = 0; i < entries.size(); ++i) {
      int c[3];
      cellOf(entries[i].position, c);
      cellOfEntry_[i] = static_cast<std::uint32_t>(index(c[0], c[1], c[2]));
      ++start_[cellOfEntry_[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    entries_.resize(entries.size());
    fill_.assign(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < entries.size(); ++i) entries_[fill_[cellOfEntry_[i]]++] = entries[i];
  }

  // Calls visit(entry) for every entry in p's cell and the 26 around it.
  template <class Visit>
  void around(const Vec3f& p, Visit visit) const {
    int c[3];
    cellOf(p, c);
    for (int z = std::max(0, c[2] - 1); z <= std::min(n_[2] - 1, c[2] + 1); ++z)
      for (int y = std::max(0, c[1] - 1); y <= std::min(n_[1] - 1, c[1] + 1); ++y)
        for (int x = std::max(0, c[0] - 1); x <= std::min(n_[0] - 1, c[0] + 1); ++x) {
          const std::size_t k = static_cast<std::size_t>(index(x, y, z));
          for (std::uint32_t e = start_[k]; e < start_[k + 1]; ++e) visit(entries_[e]);
        }
  }

  float cell() const { return cell_; }

 private:
  int cellsAlong(float extent) const { return std::clamp(static_cast<int>(std::ceil(extent / cell_)), 1, 1024); }
  int index(int x, int y, int z) const { return (z * n_[1] + y) * n_[0] + x; }
  void cellOf(const Vec3f& p, int (&c)[3]) const {
    c[0] = std::clamp(static_cast<int>(std::floor((p.x - origin_.x) / cell_)), 0, n_[0] - 1);
    c[1] = std::clamp(static_cast<int>(std::floor((p.y - origin_.y) / cell_)), 0, n_[1] - 1);
    c[2] = std::clamp(static_cast<int>(std::floor((p.z - origin_.z) / cell_)), 0, n_[2] - 1);
  }

  Vec3f origin_;
  float cell_ = 1;
  int n_[3] = {1, 1, 1};
  std::vector<std::uint32_t> start_, fill_, cellOfEntry_;
  std::vector<Entry> entries_;
};

void grow(Vec3f& lo, Vec3f& hi, const Vec3f& p) {
  lo = Vec3f(std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z));
  hi = Vec3f(std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z));
}

Vec3f translationOf(const Mat44f& m) { return Vec3f(m[3][0], m[3][1], m[3][2]); }

// How far a posed digit's skin may stand off its axis, in multiples of its rest radius (the rounding
// and the muscle grow it by up to a few tenths).
constexpr float kAxisSlack = 1.35f;

bool inBox(const Vec3f& p, const Vec3f& lo, const Vec3f& hi, float r) {
  return p.x >= lo.x - r && p.y >= lo.y - r && p.z >= lo.z - r && p.x <= hi.x + r && p.y <= hi.y + r && p.z <= hi.z + r;
}

std::string_view jointName(const skeleton::Skeleton& skeleton, int joint) { return skeleton.joints[static_cast<std::size_t>(joint)].name; }

// A finger's first phalanx's vertices up to this ratio along it are the palm's skin: the palm side of
// its knuckle, where a fist's fingertips land (not the rest of it, which the middle phalanx meets
// at the PIP's crease).
constexpr float kKnuckleSkinRatio = 0.4f;
// A phalanx vertex's kernel is at least this wide (metres): the fingertip's curvature is tight, and
// a wider kernel would put its implicit surface well outside its facets.
constexpr float kPhalanxMinRadius = 0.003f;

// The patch's triangles around each vertex and its kernels (`edges` times its longest rest edge, at
// least `minRadius`); the reach is left for later.
void fillPatch(ContactPatch& patch, std::span<const Vec3f> rest, std::span<const std::uint32_t> indices, float edges, float minRadius) {
  constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> local(rest.size(), kNone);
  for (std::size_t i = 0; i < patch.vertices.size(); ++i) local[patch.vertices[i]] = static_cast<std::uint32_t>(i);
  std::vector<float> longest(patch.vertices.size(), 0.0f);
  std::vector<std::uint32_t> count(patch.vertices.size() + 1, 0);
  const std::size_t triangles = indices.size() / 3;
  auto valid = [&](std::size_t t) { return indices[3 * t] < rest.size() && indices[3 * t + 1] < rest.size() && indices[3 * t + 2] < rest.size(); };
  for (std::size_t t = 0; t < triangles; ++t) {
    if (!valid(t)) continue;
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t a = indices[3 * t + c];
      if (local[a] == kNone) continue;
      ++count[local[a] + 1];
      for (std::size_t o = 1; o < 3; ++o) longest[local[a]] = std::max(longest[local[a]], (rest[a] - rest[indices[3 * t + (c + o) % 3]]).length());
    }
  }
  for (std::size_t i = 1; i < count.size(); ++i) count[i] += count[i - 1];
  patch.triangleStart = count;
  patch.triangles.resize(3 * static_cast<std::size_t>(count.back()));
  std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
  for (std::size_t t = 0; t < triangles; ++t) {
    if (!valid(t)) continue;
    for (std::size_t c = 0; c < 3; ++c) {
      const std::uint32_t a = indices[3 * t + c];
      if (local[a] == kNone) continue;
      std::copy_n(indices.begin() + static_cast<std::ptrdiff_t>(3 * t), 3, patch.triangles.begin() + 3 * static_cast<std::ptrdiff_t>(fill[local[a]]++));
    }
  }
  patch.radius.resize(patch.vertices.size());
  for (std::size_t i = 0; i < longest.size(); ++i) patch.radius[i] = std::max(edges * longest[i], minRadius);
}

// The patch's vertices as posed, with their normals (area-weighted over their triangles), those
// within `r` of the box [lo, hi] only (all when r is infinite).
// The patch's vertex k's posed normal: the area-weighted normals of its triangles (0 if they have none).
Vec3f posedNormal(const ContactPatch& patch, std::span<const Vec3f> positions, std::size_t k) {
  Vec3f n(0, 0, 0);
  for (std::uint32_t t = patch.triangleStart[k]; t < patch.triangleStart[k + 1]; ++t) {
    const Vec3f& a = positions[patch.triangles[3 * t]];
    n += (positions[patch.triangles[3 * t + 1]] - a) % (positions[patch.triangles[3 * t + 2]] - a);
  }
  const float length = n.length();
  return length > 0 ? n / length : Vec3f(0, 0, 0);
}

// The patch's vertices as posed, with their normals (area-weighted over their triangles), those that
// `keep(k, position)` only.
template <class Keep>
void posedEntriesWhere(const ContactPatch& patch, std::span<const Vec3f> positions, std::vector<PalmGrid::Entry>& out, Keep keep) {
  out.clear();
  for (std::size_t k = 0; k < patch.vertices.size(); ++k) {
    const Vec3f& p = positions[patch.vertices[k]];
    if (!keep(k, p)) continue;
    const Vec3f n = posedNormal(patch, positions, k);
    if (n != Vec3f(0, 0, 0)) out.push_back({p, n, patch.radius[k], static_cast<std::uint32_t>(k)});
  }
}

// The patch's vertices within r of the box [lo, hi] plus their own kernel radius, posed with normals.
void posedEntries(const ContactPatch& patch, std::span<const Vec3f> positions, const Vec3f& lo, const Vec3f& hi, float r,
                  std::vector<PalmGrid::Entry>& out) {
  posedEntriesWhere(patch, positions, out, [&](std::size_t k, const Vec3f& p) { return inBox(p, lo, hi, r + patch.radius[k]); });
}

// The implicit surface of the binned vertices at p: its signed distance, its way out (unit) and the
// kernels' summed weight (0: no kernel reaches p, and the other two are left as they are).
float implicitSurface(const PalmGrid& grid, const Vec3f& p, float& distance, Vec3f& out) {
  float weights = 0, sum = 0;
  Vec3f normal(0, 0, 0);
  grid.around(p, [&](const PalmGrid::Entry& e) {
    const Vec3f d = p - e.position;
    const float d2 = d.length2(), r2 = e.radius * e.radius;
    if (d2 >= r2) return;
    const float u = 1.0f - d2 / r2, w = u * u;
    weights += w;
    sum += w * (d ^ e.normal);
    normal += e.normal * w;
  });
  const float length = normal.length();
  if (!(weights > 0) || !(length > 0)) return 0.0f;
  distance = sum / weights;
  out = normal / length;
  return weights;
}

// How far one skin is pushed out of the other at p (before its share), along `out`: the soft push
// of its signed distance, by its reach and the kernels' confidence.
float pushAt(const PalmGrid& other, const Vec3f& p, float reach, Vec3f& out) {
  float distance = 0;
  const float weights = implicitSurface(other, p, distance, out);
  if (!(weights > 0)) return 0.0f;
  return softPush(distance) * reach * smoothstep01(weights / kPalmContactFullWeight);
}

// Each vertex's reach: 0 inside a kernel of `other` at rest (there the two skins are one surface, and
// the distance says nothing of a contact), 1 past the fade.
void fillReach(ContactPatch& patch, std::span<const Vec3f> rest, const std::vector<PalmGrid::Entry>& other) {
  patch.reach.assign(patch.vertices.size(), 1.0f);
  if (other.empty()) return;
  Vec3f lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (const PalmGrid::Entry& e : other) grow(lo, hi, e.position);
  PalmGrid grid;
  grid.build(other, lo, hi, 0.0f);
  for (std::size_t k = 0; k < patch.vertices.size(); ++k) {
    const Vec3f& p = rest[patch.vertices[k]];
    // Entries beyond the 27 cells are at least a cell (the largest radius) away: clearance >= 0 there.
    float clearance = grid.cell();
    grid.around(p, [&](const PalmGrid::Entry& e) { clearance = std::min(clearance, (e.position - p).length() - e.radius); });
    patch.reach[k] = smoothstep01(clearance / kPalmContactReachFade);
  }
}

std::vector<PalmGrid::Entry> restEntries(const ContactPatch& patch, std::span<const Vec3f> rest) {
  std::vector<PalmGrid::Entry> out;
  for (std::size_t k = 0; k < patch.vertices.size(); ++k) out.push_back({rest[patch.vertices[k]], Vec3f(0, 0, 0), patch.radius[k], static_cast<std::uint32_t>(k)});
  return out;
}

void keepReached(ContactPatch& patch, std::span<const Vec3f> rest, std::span<const std::uint32_t> indices, float edges, float minRadius) {
  ContactPatch kept;
  for (std::size_t k = 0; k < patch.vertices.size(); ++k)
    if (patch.reach[k] > 0) kept.vertices.push_back(patch.vertices[k]);
  std::vector<float> reach;
  for (float r : patch.reach)
    if (r > 0) reach.push_back(r);
  fillPatch(kept, rest, indices, edges, minRadius);
  kept.reach = std::move(reach);
  patch = std::move(kept);
}

}  // namespace

PalmContactBinding bindPalmContact(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions,
                                   std::span<const std::uint32_t> indices) {
  PalmContactBinding binding;
  const SegmentSet set = handSegments(skeleton, side);
  std::vector<int> phalanxOfSegment(set.segments.size(), -1);
  for (std::size_t s = 0; s < set.segments.size(); ++s) {
    const Segment& segment = set.segments[s];
    const std::string_view name = jointName(skeleton, segment.proximal);
    if (segment.kind != SegmentKind::Finger || !(name.ends_with(".KNUCKLES2") || name.ends_with(".KNUCKLES3"))) continue;
    phalanxOfSegment[s] = static_cast<int>(binding.phalanges.size());
    binding.phalanges.push_back({segment.proximal, segment.distal, 0.0f, {}});
  }
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    const int s = nearestSegment(skeleton, set, restPositions[v]);
    if (s < 0) continue;
    const Segment& segment = set.segments[static_cast<std::size_t>(s)];
    bool palm = segment.kind == SegmentKind::Palm;
    if (segment.kind == SegmentKind::Finger && jointName(skeleton, segment.proximal).ends_with(".KNUCKLES1")) {
      float ratio = 1;
      distanceToSegment(restPositions[v], skeleton.joints[static_cast<std::size_t>(segment.proximal)].restPosition,
                        skeleton.joints[static_cast<std::size_t>(segment.distal)].restPosition, &ratio);
      palm = ratio <= kKnuckleSkinRatio;
    }
    if (palm) binding.palm.vertices.push_back(static_cast<std::uint32_t>(v));
    else if (phalanxOfSegment[static_cast<std::size_t>(s)] >= 0) {
      PalmContactBinding::Phalanx& phalanx = binding.phalanges[static_cast<std::size_t>(phalanxOfSegment[static_cast<std::size_t>(s)])];
      phalanx.skin.vertices.push_back(static_cast<std::uint32_t>(v));
      phalanx.radius = std::max(phalanx.radius, distanceToSegment(restPositions[v], skeleton.joints[static_cast<std::size_t>(phalanx.proximal)].restPosition,
                                                                  skeleton.joints[static_cast<std::size_t>(phalanx.distal)].restPosition));
    }
  }
  fillPatch(binding.palm, restPositions, indices, kPalmContactRadiusEdges, kPalmContactMinRadius);
  const std::vector<PalmGrid::Entry> palmRest = restEntries(binding.palm, restPositions);
  std::vector<PalmGrid::Entry> digitsRest;
  for (PalmContactBinding::Phalanx& phalanx : binding.phalanges) {
    fillPatch(phalanx.skin, restPositions, indices, kPalmContactRadiusEdges, kPhalanxMinRadius);
    fillReach(phalanx.skin, restPositions, palmRest);
    keepReached(phalanx.skin, restPositions, indices, kPalmContactRadiusEdges, kPhalanxMinRadius);
    const std::vector<PalmGrid::Entry> own = restEntries(phalanx.skin, restPositions);
    digitsRest.insert(digitsRest.end(), own.begin(), own.end());
  }
  std::erase_if(binding.phalanges, [](const PalmContactBinding::Phalanx& p) { return p.skin.vertices.empty(); });
  fillReach(binding.palm, restPositions, digitsRest);
  if (binding.palm.vertices.empty()) binding.phalanges.clear();
  binding.palmTree = buildNearestVertexTree(binding.palm.vertices, restPositions);
  return binding;
}

namespace {

// Whether the patch's arrays agree and index into n vertices; its triangles only when `readsTriangles`
// (the job reads the digits' for their normals, never the palm's: 100,000 and more corners per frame).
bool patchFits(const ContactPatch& patch, std::size_t n, bool readsTriangles) {
  if (patch.radius.size() != patch.vertices.size() || patch.reach.size() != patch.vertices.size() ||
      patch.triangleStart.size() != patch.vertices.size() + 1 || patch.triangles.size() != 3 * static_cast<std::size_t>(patch.triangleStart.back()))
    return false;
  if (!patch.vertices.empty() && patch.vertices.back() >= n) return false;
  if (!readsTriangles || n > std::numeric_limits<std::uint32_t>::max()) return true;
  // A branch-free flag reduction on 32-bit lanes, which vectorises (an early-exit search does not).
  const std::uint32_t limit = static_cast<std::uint32_t>(n);
  std::uint32_t outside = 0;
  for (std::uint32_t c : patch.triangles) outside |= static_cast<std::uint32_t>(c >= limit);
  return outside == 0;
}

}  // namespace

// Long: per phalanx, the two skins near each other posed and binned and the palm's moves out of the
// digit found; then the moves applied in a fixed order.
bool PalmContactJob::Run() const {
  if (!binding) return false;
  if (movedVertices) *movedVertices = 0;
  const PalmContactBinding& b = *binding;
  if (b.phalanges.empty()) return true;
  if (!patchFits(b.palm, positions.size(), false) || !treeFits(b.palmTree, b.palm.vertices.size())) return false;
  for (const PalmContactBinding::Phalanx& p : b.phalanges)
    if (!patchFits(p.skin, positions.size(), true) || std::max(p.proximal, p.distal) >= static_cast<int>(worldFrames.size()) || p.proximal < 0 ||
        p.distal < 0)
      return false;
  auto boxOf = [&](const ContactPatch& skin, Vec3f& lo, Vec3f& hi) {
    lo = Vec3f(std::numeric_limits<float>::max());
    hi = Vec3f(-std::numeric_limits<float>::max());
    for (std::uint32_t v : skin.vertices) grow(lo, hi, positions[v]);
  };
  // The palm gives way: its vertices inside a digit's implicit surface, out of it. Per phalanx the
  // (palm index, move) pairs, from the positions as JLD left them.
  std::vector<std::vector<std::pair<std::uint32_t, Vec3f>>> palmMoves(b.phalanges.size());
  // The palm's boxes refitted to its posed vertices once, so that each phalanx visits the ones near it only.
  NearestVertexSearch palmBoxes;
  palmBoxes.refit(b.palmTree, b.palm.vertices, positions);
  forChunks(parallelFor, 0, b.phalanges.size(), 1, [&](std::size_t begin, std::size_t end) {
    std::vector<PalmGrid::Entry> palmNear, digitNear;
    PalmGrid digitGrid;
    for (std::size_t i = begin; i < end; ++i) {
      const ContactPatch& skin = b.phalanges[i].skin;
      Vec3f lo, hi;
      boxOf(skin, lo, hi);
      // The palm's vertices that may lie inside the digit: in its skin's box and near its posed axis.
      const Vec3f from = translationOf(worldFrames[static_cast<std::size_t>(b.phalanges[i].proximal)]);
      const Vec3f to = translationOf(worldFrames[static_cast<std::size_t>(b.phalanges[i].distal)]);
      const float near = kAxisSlack * b.phalanges[i].radius + kPalmContactMargin + kPalmContactSoftness;
      const Vec3f reach(kPalmContactMargin + kPalmContactSoftness);
      palmNear.clear();
      // (Their order does not matter: each is pushed on its own, and listed once per phalanx.)
      const Vec3f nearLoBound = lo - reach, nearHiBound = hi + reach;
      const auto overlaps = [&](const Vec3f& boxLo, const Vec3f& boxHi) {
        return boxLo.x <= nearHiBound.x && boxLo.y <= nearHiBound.y && boxLo.z <= nearHiBound.z && boxHi.x >= nearLoBound.x &&
               boxHi.y >= nearLoBound.y && boxHi.z >= nearLoBound.z;
      };
      palmBoxes.forEachIn(overlaps, [&](std::uint32_t k) {
        const Vec3f& p = positions[b.palm.vertices[k]];
        if (inBox(p, lo, hi, reach.x) && distanceToSegment(p, from, to) < near)
          palmNear.push_back({p, Vec3f(0, 0, 0), 0.0f, k});  // its own normal is not needed: it is pushed along the digit's
      });
      if (palmNear.empty()) continue;
      Vec3f nearLo(std::numeric_limits<float>::max()), nearHi(-std::numeric_limits<float>::max());
      for (const PalmGrid::Entry& e : palmNear) grow(nearLo, nearHi, e.position);
      posedEntries(skin, positions, nearLo, nearHi, 0.0f, digitNear);
      if (digitNear.empty()) continue;
      digitGrid.build(digitNear, nearLo, nearHi, 0.0f);
      for (const PalmGrid::Entry& e : palmNear) {
        Vec3f out;
        const float push = pushAt(digitGrid, e.position, b.palm.reach[e.index], out);
        if (push > 0) palmMoves[i].push_back({e.index, out * push});
      }
    }
  });
  // A palm vertex pressed by two phalanges (the two sides of a DIP) takes the larger move.
  std::size_t moved = 0;
  std::vector<Vec3f> palmMove;
  for (std::size_t i = 0; i < b.phalanges.size(); ++i)
    for (const auto& [k, move] : palmMoves[i]) {
      if (palmMove.empty()) palmMove.assign(b.palm.vertices.size(), Vec3f(0, 0, 0));
      if (move.length2() > palmMove[k].length2()) palmMove[k] = move;
    }
  for (std::size_t k = 0; k < palmMove.size(); ++k)
    if (palmMove[k] != Vec3f(0, 0, 0)) {
      positions[b.palm.vertices[k]] += palmMove[k];
      ++moved;
    }
  if (movedVertices) *movedVertices = moved;
  return true;
}

}  // namespace hf::jld
