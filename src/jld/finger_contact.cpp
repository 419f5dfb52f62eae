#include "jld/finger_contact.h"

#include "jld/nearest_vertex.h"
#include "jld/segments.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace hf::jld {

namespace {

Vec3f jointPosition(std::span<const Mat44f> frames, int joint) {
  const Mat44f& m = frames[static_cast<std::size_t>(joint)];
  return Vec3f(m[3][0], m[3][1], m[3][2]);
}

// The closest points of segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection 5.1.9).
void closestPoints(const Vec3f& p1, const Vec3f& q1, const Vec3f& p2, const Vec3f& q2, Vec3f& c1, Vec3f& c2) {
  const Vec3f d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const float a = d1.dot(d1), e = d2.dot(d2), f = d2.dot(r);
  constexpr float kTiny = 1e-12f;
  float s = 0, t = 0;
  if (a <= kTiny && e <= kTiny) {
    s = t = 0;
  } else if (a <= kTiny) {
    t = std::clamp(f / e, 0.0f, 1.0f);
  } else {
    const float c = d1.dot(r);
    if (e <= kTiny) {
      s = std::clamp(-c / a, 0.0f, 1.0f);
    } else {
      const float b = d1.dot(d2), denom = a * e - b * b;
      s = denom > kTiny ? std::clamp((b * f - c * e) / denom, 0.0f, 1.0f) : 0.0f;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0f, 1.0f);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0f, 1.0f);
      }
    }
  }
  c1 = p1 + d1 * s;
  c2 = p2 + d2 * t;
}

// Two phalanges of different digits pressed together, and the plane they meet on.
struct Contact {
  std::size_t a = 0, b = 0;  // phalanges, a < b
  Vec3f point;               // on the plane
  Vec3f normal;              // unit, from a toward b
};


// Every contact of the phalanges whose axes run from[i] -> to[i].
std::vector<Contact> findContacts(const std::vector<FingerContactBinding::Phalanx>& phalanges, const std::vector<Vec3f>& from,
                                  const std::vector<Vec3f>& to) {
  std::vector<Contact> contacts;
  for (std::size_t a = 0; a < phalanges.size(); ++a)
    for (std::size_t b = a + 1; b < phalanges.size(); ++b) {
      if (phalanges[a].digit == phalanges[b].digit) continue;
      Vec3f ca, cb;
      closestPoints(from[a], to[a], from[b], to[b], ca, cb);
      const float ra = phalanges[a].radius, rb = phalanges[b].radius;
      const float d = (cb - ca).length();
      if (!(d < ra + rb) || d < 1e-6f) continue;  // apart, or axes crossing (no plane to meet on)
      const Vec3f n = (cb - ca) / d;
      // Halfway between the two skins' surfaces along the line of the axes' closest points.
      contacts.push_back({a, b, (ca + n * ra + cb - n * rb) * 0.5f, n});
    }
  return contacts;
}

// Whether the box [lo, hi] of a skin's vertices as JLD left them, each since moved by up to `shifted`,
// may hold one that lies past the plane (point, toward) less the gap and nearer than `radius` to the
// axis [from, to]. On the safe side by far more than float rounding (kCullMargin): a refused box
// holds none that the tests below would take.
bool mayPressIn(const Vec3f& lo, const Vec3f& hi, float shifted, const Vec3f& point, const Vec3f& toward, const Vec3f& from, const Vec3f& to,
                float radius) {
  constexpr float kCullMargin = 1e-4f;  // metres; the skin's coordinates round at under a micrometre
  const float grow = shifted * 1.001f + kCullMargin;
  const Vec3f a = lo - Vec3f(grow), b = hi + Vec3f(grow);
  // The largest (p - point) . toward over the box: each axis at the end toward points to.
  const float most = (toward.x > 0 ? b.x : a.x) * toward.x + (toward.y > 0 ? b.y : a.y) * toward.y + (toward.z > 0 ? b.z : a.z) * toward.z -
                     point.dot(toward);
  if (most <= -kFingerContactGap) return false;
  // The box's nearest point to the axis is no nearer than its centre less its half diagonal.
  // (Refused only when a comparison says so: a NaN accepts the box, as the tests would not refuse.)
  const Vec3f centre = (a + b) * 0.5f;
  return !(distanceToSegment(centre, from, to) - (b - a).length() * 0.5f >= radius);
}

// Phalanx i's vertices against its contacts (in the list's order): where one lies past the contact's
// plane and inside the other phalanx's skin, `press(k, offset)` is called with its index k in the
// phalanx and the move back onto the plane. `current[k]` is vertex k as moved so far; the other
// skin is read from `positions` as the deformation left it, its nearest vertex from `searches`
// (per phalanx, refitted to `positions`; only those of phalanges in a contact are read).
template <class Press>
void pressPhalanx(const std::vector<FingerContactBinding::Phalanx>& phalanges, const std::vector<Contact>& contacts, std::size_t i,
                  const std::vector<Vec3f>& from, const std::vector<Vec3f>& to, std::span<const Vec3f> positions,
                  const std::vector<NearestVertexSearch>& searches, const std::vector<Vec3f>& current, Press press) {
  const FingerContactBinding::Phalanx& self = phalanges[i];
  float shifted = 0;  // how far the contacts so far may have moved a vertex of this skin
  for (const Contact& c : contacts) {
    if (c.a != i && c.b != i) continue;
    const std::size_t other = c.a == i ? c.b : c.a;
    const Vec3f toward = c.a == i ? c.normal : -c.normal;  // from this phalanx toward the other
    const FingerContactBinding::Phalanx& them = phalanges[other];
    float farthest = 0;  // the largest move of this contact
    // Only the boxes of this skin that may hold a vertex past the plane and within the other skin's
    // radius of its axis (each vertex is tested on its own below, in any order: it reads no other).
    const auto mayPress = [&](const Vec3f& lo, const Vec3f& hi) {
      return mayPressIn(lo, hi, shifted, c.point, toward, from[other], to[other], them.radius);
    };
    searches[i].forEachIn(mayPress, [&](std::size_t k) {
      if (!self.webbed.empty() && self.webbed[k]) return;
      const Vec3f& p = current[k];
      const float past = (p - c.point).dot(toward);
      if (past <= -kFingerContactGap) return;
      const float depth = distanceToSegment(p, from[other], to[other]);
      if (depth >= them.radius) return;
      // Inside the other skin: nearer to its axis than its skin vertex nearest to p.
      const std::uint32_t nearest = them.vertices[searches[other].nearest(p)];
      if (depth >= distanceToSegment(positions[nearest], from[other], to[other])) return;
      farthest = std::max(farthest, past + kFingerContactGap);
      press(k, toward * -(past + kFingerContactGap));
    });
    shifted += farthest;
  }
}

// Each phalanx's nearest-vertex search refitted to `positions`, for the phalanges in a contact only
// (the others are never asked), in parallel over phalanges.
std::vector<NearestVertexSearch> refitSearches(const std::vector<FingerContactBinding::Phalanx>& phalanges, const std::vector<Contact>& contacts,
                                               std::span<const Vec3f> positions, ParallelFor parallelFor) {
  std::vector<std::uint8_t> inContact(phalanges.size(), 0);
  for (const Contact& c : contacts) inContact[c.a] = inContact[c.b] = 1;
  std::vector<NearestVertexSearch> searches(phalanges.size());
  forChunks(parallelFor, 0, phalanges.size(), 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i)
      if (inContact[i]) searches[i].refit(phalanges[i].tree, phalanges[i].vertices, positions);
  });
  return searches;
}

}  // namespace

FingerContactBinding bindFingerContact(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> restPositions) {
  const SegmentSet set = handSegments(skeleton, side);
  FingerContactBinding binding;
  std::vector<int> phalanxOfSegment(set.segments.size(), -1);
  for (int digit = 0; digit < 5; ++digit) {
    const std::string prefix = std::string(script::kSideNames[static_cast<int>(side)]) + "." +
                               std::string(script::kFingerNames[static_cast<std::size_t>(digit)]) + ".";
    for (std::size_t s = 0; s < set.segments.size(); ++s) {
      const Segment& segment = set.segments[s];
      // The segments leaving one of the digit's joints: its phalanges (the thumb: its metacarpal too).
      if (skeleton.joints[static_cast<std::size_t>(segment.proximal)].name.rfind(prefix, 0) != 0) continue;
      phalanxOfSegment[s] = static_cast<int>(binding.phalanges.size());
      binding.phalanges.push_back({segment.proximal, segment.distal, digit, 0.0f, {}, {}});
    }
  }
  for (std::size_t v = 0; v < restPositions.size(); ++v) {
    const int s = nearestSegment(skeleton, set, restPositions[v]);
    if (s < 0 || phalanxOfSegment[static_cast<std::size_t>(s)] < 0) continue;
    FingerContactBinding::Phalanx& phalanx = binding.phalanges[static_cast<std::size_t>(phalanxOfSegment[static_cast<std::size_t>(s)])];
    phalanx.vertices.push_back(static_cast<std::uint32_t>(v));
    const Vec3f a = skeleton.joints[static_cast<std::size_t>(phalanx.proximal)].restPosition;
    const Vec3f b = skeleton.joints[static_cast<std::size_t>(phalanx.distal)].restPosition;
    phalanx.radius = std::max(phalanx.radius, distanceToSegment(restPositions[v], a, b));
  }
  std::erase_if(binding.phalanges, [](const FingerContactBinding::Phalanx& p) { return p.vertices.empty(); });
  for (FingerContactBinding::Phalanx& p : binding.phalanges) p.tree = buildNearestVertexTree(p.vertices, restPositions);
  // The rest pose's own contacts: the webs between the fingers' bases, which the test above takes
  // for skins inside each other. Those vertices are never moved, so the rest pose stays as it is.
  std::vector<Vec3f> from, to;
  for (const FingerContactBinding::Phalanx& p : binding.phalanges) {
    from.push_back(skeleton.joints[static_cast<std::size_t>(p.proximal)].restPosition);
    to.push_back(skeleton.joints[static_cast<std::size_t>(p.distal)].restPosition);
  }
  const std::vector<Contact> contacts = findContacts(binding.phalanges, from, to);
  const std::vector<NearestVertexSearch> searches = refitSearches(binding.phalanges, contacts, restPositions, nullptr);
  for (std::size_t i = 0; i < binding.phalanges.size(); ++i) {
    FingerContactBinding::Phalanx& p = binding.phalanges[i];
    std::vector<Vec3f> current(p.vertices.size());
    for (std::size_t k = 0; k < current.size(); ++k) current[k] = restPositions[p.vertices[k]];
    std::vector<std::uint8_t> webbed(p.vertices.size(), 0);
    pressPhalanx(binding.phalanges, contacts, i, from, to, restPositions, searches, current, [&](std::size_t k, const Vec3f&) { webbed[k] = 1; });
    p.webbed = std::move(webbed);
  }
  return binding;
}

// Long: the posed axes, the contacts found serially, then each phalanx's vertices pressed in one
// chunk and written back; the passes share the axes and the copies.
bool FingerContactJob::Run() const {
  if (!binding) return false;
  const std::vector<FingerContactBinding::Phalanx>& phalanges = binding->phalanges;
  for (const FingerContactBinding::Phalanx& p : phalanges) {
    if (std::max(p.proximal, p.distal) >= static_cast<int>(worldFrames.size())) return false;
    if (!p.vertices.empty() && p.vertices.back() >= positions.size()) return false;
    if (!treeFits(p.tree, p.vertices.size())) return false;
  }
  if (movedVertices) *movedVertices = 0;
  if (phalanges.size() < 2) return true;
  std::vector<Vec3f> from(phalanges.size()), to(phalanges.size());
  for (std::size_t i = 0; i < phalanges.size(); ++i) {
    from[i] = jointPosition(worldFrames, phalanges[i].proximal);
    to[i] = jointPosition(worldFrames, phalanges[i].distal);
  }
  const std::vector<Contact> contacts = findContacts(phalanges, from, to);
  if (contacts.empty()) return true;
  const std::vector<NearestVertexSearch> searches = refitSearches(phalanges, contacts, positions, parallelFor);
  // Each phalanx in a contact has its vertices moved in a copy, so the other skin is read as the
  // deformation left it, then written back; the others are neither copied nor written.
  std::vector<std::uint8_t> inContact(phalanges.size(), 0);
  for (const Contact& c : contacts) inContact[c.a] = inContact[c.b] = 1;
  std::vector<std::vector<Vec3f>> moved(phalanges.size());
  std::vector<std::size_t> movedCount(phalanges.size(), 0);
  forChunks(parallelFor, 0, phalanges.size(), 1, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      if (!inContact[i]) continue;  // no contact presses it: nothing to move
      std::vector<Vec3f>& out = moved[i];
      out.resize(phalanges[i].vertices.size());
      for (std::size_t k = 0; k < out.size(); ++k) out[k] = positions[phalanges[i].vertices[k]];
      pressPhalanx(phalanges, contacts, i, from, to, positions, searches, out, [&](std::size_t k, const Vec3f& offset) {
        out[k] += offset;
        ++movedCount[i];
      });
    }
  });
  for (std::size_t i = 0; i < phalanges.size(); ++i)
    for (std::size_t k = 0; k < moved[i].size(); ++k) positions[phalanges[i].vertices[k]] = moved[i][k];
  if (movedVertices)
    for (std::size_t n : movedCount) *movedVertices += n;
  return true;
}

}  // namespace hf::jld
