#include "grasp/grasp_quality.h"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

namespace hf::grasp {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxConeEdges = 64;
constexpr int kMinConeEdges = 3;
// A normal's length may be this far from 1 (float normals, renormalised); farther is refused.
constexpr double kNormalLengthTolerance = 1e-6;
// Qhull's options for the grasp wrench space: exact pre-merges (Qx, Qhull's own choice in 6-D) with
// its default merging of only non-convex facets, precision warnings not printed. GraspIt adds
// C-0.0001 (facets whose centrums are within 1e-4 merged): that moved epsilon by 4e-5 when the
// whole grasp was only translated (float rounding deciding the merges), so it is left out.
constexpr char kQhullOptions[] = "qhull Qx Pp";

bool finite(const Vec3d& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// GraspIt's contact frame: the first tangent is the normal crossed with x (with z when the normal
// is along x), the second the normal crossed with the first.
void tangents(const Vec3d& normal, Vec3d& tangentX, Vec3d& tangentY) {
  const Vec3d axis = std::abs(normal.x) > 1.0 - 1e-9 ? Vec3d(0, 0, 1) : Vec3d(1, 0, 0);
  tangentX = normal.cross(axis).normalized();
  tangentY = normal.cross(tangentX).normalized();
}

// The first problem with the input, or empty.
std::string inputProblem(std::span<const GraspContact> contacts, const WrenchReference& reference, const GraspQualityOptions& options) {
  if (!std::isfinite(options.friction) || options.friction < 0) return "the friction coefficient must be a finite number >= 0";
  if (options.coneEdges < kMinConeEdges || options.coneEdges > kMaxConeEdges) return "the friction cones need 3 to 64 edges";
  if (!std::isfinite(reference.lengthScale) || reference.lengthScale <= 0) return "the torque length scale must be a finite number > 0";
  if (!finite(reference.centre)) return "the reference centre is not finite";
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const GraspContact& c = contacts[i];
    if (!finite(c.point)) return "contact " + std::to_string(i) + ": its point is not finite";
    if (!finite(c.normal)) return "contact " + std::to_string(i) + ": its normal is not finite";
    if (std::abs(c.normal.length() - 1.0) > kNormalLengthTolerance) return "contact " + std::to_string(i) + ": its normal is not of unit length";
  }
  return {};
}

// The first line of what qhull wrote, without its trailing newline.
std::string firstLine(const char* text, std::size_t size) {
  std::string line(text, size);
  const std::size_t end = line.find('\n');
  if (end != std::string::npos) line.resize(end);
  return line;
}

// The hull's facet planes (unit normal . w + offset <= 0 inside) of `points` (6 per point), or the
// qhull error in `error`.
struct Hull {
  std::vector<double> offsets;  // one per facet
  std::vector<std::array<double, 6>> normals;  // one per facet, unit, outward
  std::string error;
};
Hull buildHull(std::vector<double>& points) {
  Hull hull;
  char* messages = nullptr;
  std::size_t messagesSize = 0;
  FILE* errors = open_memstream(&messages, &messagesSize);
  if (!errors) {
    hull.error = "no memory for qhull's messages";
    return hull;
  }
  qhT qhData;
  qhT* qh = &qhData;
  qh_zero(qh, errors);
  char options[sizeof kQhullOptions];
  std::copy(std::begin(kQhullOptions), std::end(kQhullOptions), options);
  const int count = static_cast<int>(points.size() / 6);
  const int exitCode = qh_new_qhull(qh, 6, count, points.data(), False, options, nullptr, errors);
  if (exitCode == 0) {
    facetT* facet;
    FORALLfacets {
      hull.offsets.push_back(facet->offset);
      hull.normals.push_back({facet->normal[0], facet->normal[1], facet->normal[2], facet->normal[3], facet->normal[4], facet->normal[5]});
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  std::fclose(errors);
  if (exitCode != 0) {
    hull.error = firstLine(messages, messagesSize);
    if (hull.error.empty()) hull.error = "qhull failed (exit code " + std::to_string(exitCode) + ")";
  }
  std::free(messages);
  return hull;
}

// What qhull's usual failures mean for a grasp.
std::string explainQhullError(const std::string& error) {
  if (error.find("QH6154") != std::string::npos || error.find("flat") != std::string::npos)
    return "the contact wrenches lie in a flat of fewer than 6 dimensions (some force or torque is resisted by no contact): " + error;
  if (error.find("QH6214") != std::string::npos || error.find("not enough points") != std::string::npos)
    return "too few wrenches for a 6-D hull: " + error;
  return "no wrench hull: " + error;
}

}  // namespace

std::vector<std::array<double, 6>> edgeWrenches(std::span<const GraspContact> contacts, const WrenchReference& reference,
                                                const GraspQualityOptions& options) {
  const int edges = options.friction > 0 ? options.coneEdges : 1;
  std::vector<std::array<double, 6>> wrenches;
  wrenches.reserve(contacts.size() * static_cast<std::size_t>(edges));
  for (const GraspContact& contact : contacts) {
    const Vec3d push = -contact.normal.normalized();  // into the object
    Vec3d tangentX, tangentY;
    tangents(push, tangentX, tangentY);
    const Vec3d arm = contact.point - reference.centre;
    for (int e = 0; e < edges; ++e) {
      const double angle = 2.0 * kPi * e / edges;
      const Vec3d force = push + (tangentX * std::cos(angle) + tangentY * std::sin(angle)) * options.friction;
      const Vec3d torque = arm.cross(force) / reference.lengthScale;
      wrenches.push_back({force.x, force.y, force.z, torque.x, torque.y, torque.z});
    }
  }
  return wrenches;
}

GraspQuality graspQuality(std::span<const GraspContact> contacts, const WrenchReference& reference, const GraspQualityOptions& options) {
  GraspQuality quality;
  if (std::string problem = inputProblem(contacts, reference, options); !problem.empty()) {
    quality.reason = "bad input: " + problem;
    return quality;
  }
  const std::vector<std::array<double, 6>> wrenches = edgeWrenches(contacts, reference, options);
  quality.wrenches = static_cast<int>(wrenches.size());
  if (contacts.size() < 2) {
    quality.reason = contacts.empty() ? "no contact" : "a single contact";
    return quality;
  }
  if (wrenches.size() < 7) {
    quality.reason = std::to_string(wrenches.size()) + " wrenches: a 6-D hull needs at least 7 (frictionless contacts give one each)";
    return quality;
  }
  std::vector<double> points;
  points.reserve(wrenches.size() * 6);
  for (const std::array<double, 6>& w : wrenches) points.insert(points.end(), w.begin(), w.end());
  const Hull hull = buildHull(points);
  if (!hull.error.empty()) {
    quality.reason = explainQhullError(hull.error);
    return quality;
  }
  quality.facets = static_cast<int>(hull.offsets.size());
  // Inside the hull: normal . w + offset < 0, so each facet's plane is -offset from the origin.
  // The nearest facet (ties: the first qhull lists, deterministic for the same input).
  std::size_t nearest = 0;
  for (std::size_t f = 1; f < hull.offsets.size(); ++f)
    if (-hull.offsets[f] < -hull.offsets[nearest]) nearest = f;
  if (hull.offsets.empty()) {
    quality.reason = "no wrench hull: qhull gave no facet";
    return quality;
  }
  quality.epsilon = -hull.offsets[nearest];
  quality.weakestDirection = hull.normals[nearest];
  quality.forceClosure = quality.epsilon > kClosureTolerance;
  if (!quality.forceClosure) {
    const std::array<double, 6>& n = quality.weakestDirection;
    char along[160];
    std::snprintf(along, sizeof along, "force %+.2f %+.2f %+.2f, torque %+.2f %+.2f %+.2f", n[0], n[1], n[2], n[3], n[4], n[5]);
    quality.reason = quality.epsilon < -kClosureTolerance ? "the origin is outside the wrench hull: no contact force gives a wrench along " + std::string(along)
                                                          : "the origin is on the wrench hull's boundary: no margin along " + std::string(along);
    if (quality.epsilon > -kClosureTolerance) quality.epsilon = 0;
  }
  return quality;
}

WrenchReference objectReference(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices) {
  WrenchReference reference;
  if (positions.empty() || indices.size() < 3) return reference;
  // Relative to the first vertex, so an object far from the origin loses no precision.
  const Vec3d origin(positions[0]);
  double volume = 0, area = 0;
  Vec3d volumeMoment(0.0), areaMoment(0.0);
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    if (indices[t] >= positions.size() || indices[t + 1] >= positions.size() || indices[t + 2] >= positions.size()) continue;
    const Vec3d a = Vec3d(positions[indices[t]]) - origin, b = Vec3d(positions[indices[t + 1]]) - origin,
                c = Vec3d(positions[indices[t + 2]]) - origin;
    const double signedVolume = a.dot(b.cross(c)) / 6.0;  // of the tetrahedron (origin, a, b, c)
    volume += signedVolume;
    volumeMoment += (a + b + c) * (signedVolume / 4.0);
    const double triangleArea = 0.5 * (b - a).cross(c - a).length();
    area += triangleArea;
    areaMoment += (a + b + c) * (triangleArea / 3.0);
  }
  Vec3d centre(0.0);
  // A near-zero volume against the mesh's size: an open or flat mesh, whose surface centre is used.
  if (area > 0 && std::abs(volume) > 1e-9 * std::pow(area, 1.5)) centre = volumeMoment / volume;
  else if (area > 0) centre = areaMoment / area;
  reference.centre = centre + origin;
  double radius = 0;
  for (const Vec3f& p : positions) radius = std::max(radius, (Vec3d(p) - reference.centre).length());
  reference.lengthScale = radius > 0 ? radius : 1.0;
  return reference;
}

}  // namespace hf::grasp
