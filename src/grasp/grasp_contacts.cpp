#include "grasp/grasp_contacts.h"

#include "jld/segments.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

namespace hf::grasp {

namespace {

// Metres: a triangle of the skin is looked at when a corner is within this of the object's box (no
// triangle of the default skin, nor of a glTF hand fit to be grasped, is wider).
constexpr float kTriangleReach = 0.02f;

// The part of a segment, by its proximal joint (the header comment), or -1.
int partOfSegment(const skeleton::Skeleton& skeleton, const jld::Segment& segment) {
  const int scriptJoint = skeleton.joints[static_cast<std::size_t>(segment.proximal)].scriptJoint;
  if (scriptJoint < 0) return -1;
  const script::JointRef joint = script::jointAt(scriptJoint);
  if (joint.kind == script::JointKind::Wrist) return 0;
  if (!script::isKnuckle(joint.kind)) return -1;  // shoulder, elbow: the arm
  // Per digit three parts after the palm, the knuckle's order the parts' order for every digit.
  const int knuckle = static_cast<int>(joint.kind) - static_cast<int>(script::JointKind::Knuckle1);
  return 1 + 3 * static_cast<int>(joint.finger) + knuckle;
}

// The object's outward unit normal of `facet`, turned so that it points from the surface point
// toward the vertex when the vertex is outside (away from it when inside); the facet's winding
// decides when the vertex lies on the surface.
Vec3f outwardNormal(const SurfaceIndex& object, std::uint32_t facet, const Vec3f& vertex, const Vec3f& surfacePoint, bool inside) {
  const std::span<const std::uint32_t> indices = object.indices();
  const std::span<const Vec3f> positions = object.positions();
  const Vec3f a = positions[indices[3 * facet]], b = positions[indices[3 * facet + 1]], c = positions[indices[3 * facet + 2]];
  Vec3f normal = (b - a).cross(c - a);
  const float length = normal.length();
  const Vec3f away = vertex - surfacePoint;
  if (!(length > 0)) return away.length() > 0 ? (inside ? -away : away).normalized() : Vec3f(0, 1, 0);
  normal /= length;
  if (away.length() > 1e-7f) {
    const float along = normal.dot(away);
    if ((inside && along > 0) || (!inside && along < 0)) normal = -normal;
  }
  return normal;
}

}  // namespace

HandPart handPart(int index) {
  HandPart part;
  if (index <= 0) {
    part.palm = true;
    return part;
  }
  part.digit = static_cast<script::Finger>((index - 1) / 3);
  const int knuckle = (index - 1) % 3;
  if (part.digit == script::Finger::Thumb) part.phalanx = knuckle == 0 ? Phalanx::Metacarpal : knuckle == 1 ? Phalanx::Proximal : Phalanx::Distal;
  else part.phalanx = knuckle == 0 ? Phalanx::Proximal : knuckle == 1 ? Phalanx::Middle : Phalanx::Distal;
  return part;
}

HandParts handParts(const skeleton::Skeleton& skeleton, script::Side side, std::span<const Vec3f> rest) {
  const jld::SegmentSet segments = jld::handSegments(skeleton, side);
  std::vector<int> partOfSegmentIndex(segments.segments.size());
  for (std::size_t s = 0; s < segments.segments.size(); ++s) partOfSegmentIndex[s] = partOfSegment(skeleton, segments.segments[s]);
  HandParts parts;
  parts.partOfVertex.assign(rest.size(), -1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rest.size(), 256), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t v = range.begin(); v < range.end(); ++v) {
      const int segment = jld::nearestSegment(skeleton, segments, rest[v]);
      if (segment >= 0) parts.partOfVertex[v] = static_cast<std::int8_t>(partOfSegmentIndex[static_cast<std::size_t>(segment)]);
    }
  });
  return parts;
}

std::vector<HandContact> handContacts(const SurfaceIndex& object, std::span<const Vec3f> skin, const HandParts& parts,
                                      std::span<const std::uint32_t> indices, float contactDistance) {
  std::vector<HandContact> contacts;
  if (object.facetCount() == 0 || skin.size() != parts.partOfVertex.size()) return contacts;
  // Only the points of a part within the object's box grown by the contact distance (and a
  // triangle's span) can touch it: its vertices, then its triangles' centres and edges' midpoints.
  Imath::Box3f near = object.bounds();
  near.min -= Vec3f(contactDistance);
  near.max += Vec3f(contactDistance);
  struct Candidate {
    Vec3f point;
    std::uint32_t vertex;
  };
  std::vector<Candidate> candidates;
  for (std::uint32_t v = 0; v < skin.size(); ++v)
    if (parts.partOfVertex[v] >= 0 && near.intersects(skin[v])) candidates.push_back({skin[v], v});
  Imath::Box3f nearTriangle = near;
  nearTriangle.min -= Vec3f(kTriangleReach);
  nearTriangle.max += Vec3f(kTriangleReach);
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    const std::uint32_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
    if (a >= skin.size() || b >= skin.size() || c >= skin.size()) continue;
    const int part = parts.partOfVertex[a];
    if (part < 0 || parts.partOfVertex[b] != part || parts.partOfVertex[c] != part) continue;
    if (!nearTriangle.intersects(skin[a]) && !nearTriangle.intersects(skin[b]) && !nearTriangle.intersects(skin[c])) continue;
    const Vec3f &pa = skin[a], &pb = skin[b], &pc = skin[c];
    // Each point named by the triangle's corner nearest to it (the centre: the first corner).
    const Candidate samples[4] = {{(pa + pb + pc) / 3.0f, a}, {(pa + pb) * 0.5f, a}, {(pb + pc) * 0.5f, b}, {(pc + pa) * 0.5f, c}};
    for (const Candidate& sample : samples)
      if (near.intersects(sample.point)) candidates.push_back(sample);
  }
  // Each candidate's gap: inside, minus its depth; outside, its distance when within reach.
  std::vector<HandContact> found(candidates.size());
  std::vector<std::uint8_t> touches(candidates.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, candidates.size(), 64), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t i = range.begin(); i < range.end(); ++i) {
      const std::uint32_t v = candidates[i].vertex;
      const Vec3f& p = candidates[i].point;
      SurfaceIndex::Closest closest = object.closest(p, contactDistance);
      bool inside = false;
      if (closest.distance <= contactDistance) inside = closest.distance > kTouchTolerance && object.inside(p);
      else if (object.inside(p)) {
        inside = true;
        closest = object.closest(p);
      } else continue;
      HandContact& c = found[i];
      c.part = parts.partOfVertex[v];
      c.vertex = v;
      c.point = p;
      c.surfacePoint = closest.point;
      c.facet = closest.facet;
      c.gap = inside ? -closest.distance : closest.distance;
      c.normal = outwardNormal(object, closest.facet, p, closest.point, inside);
      touches[i] = 1;
    }
  });
  // Per part, the smallest gap (ties: the first candidate: vertices in vertex order, then the
  // triangles' points in triangle order).
  std::vector<int> best(kHandPartCount, -1);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (!touches[i]) continue;
    int& b = best[static_cast<std::size_t>(found[i].part)];
    if (b < 0 || found[i].gap < found[static_cast<std::size_t>(b)].gap) b = static_cast<int>(i);
  }
  for (int b : best)
    if (b >= 0) contacts.push_back(found[static_cast<std::size_t>(b)]);
  return contacts;
}

std::vector<GraspContact> graspContacts(std::span<const HandContact> contacts) {
  std::vector<GraspContact> out;
  out.reserve(contacts.size());
  for (const HandContact& c : contacts) out.push_back({Vec3d(c.surfacePoint), Vec3d(c.normal).normalized()});
  return out;
}

std::string digitsWithoutContact(std::span<const HandContact> contacts) {
  bool touched[5] = {false, false, false, false, false};
  for (const HandContact& c : contacts) {
    const HandPart part = handPart(c.part);
    if (!part.palm) touched[static_cast<int>(part.digit)] = true;
  }
  std::string missing;
  for (int d = 0; d < 5; ++d)
    if (!touched[d]) missing += (missing.empty() ? "" : ", ") + std::string(script::kFingerNames[static_cast<std::size_t>(d)]);
  return missing;
}

}  // namespace hf::grasp
