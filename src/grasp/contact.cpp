#include "grasp/contact.h"

#include "grasp/intersection.h"
#include "grasp/message_text.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace hf::grasp {

std::size_t facetCount(const mesh::Model& object) {
  std::size_t count = 0;
  for (const mesh::TriangleMesh& mesh : object.meshes) count += mesh.triangleCount();
  return count;
}

std::optional<FacetFrame> facetFrame(const mesh::Model& object, std::size_t facet, const Mat44f& objectToWorld) {
  for (const mesh::TriangleMesh& mesh : object.meshes) {
    if (facet >= mesh.triangleCount()) {
      facet -= mesh.triangleCount();
      continue;
    }
    FacetFrame f;
    f.a = transformPoint(objectToWorld, mesh.positions[mesh.indices[3 * facet]]);
    f.b = transformPoint(objectToWorld, mesh.positions[mesh.indices[3 * facet + 1]]);
    f.c = transformPoint(objectToWorld, mesh.positions[mesh.indices[3 * facet + 2]]);
    const Vec3f normal = (f.b - f.a) % (f.c - f.a);
    const Vec3f edge = f.b - f.a;
    if (!(normal.length() > 1e-12f) || !(edge.length() > 1e-9f)) return std::nullopt;
    f.origin = (f.a + f.b + f.c) / 3.0f;
    f.y = normal.normalized();
    f.x = edge.normalized();
    f.z = (f.x % f.y).normalized();
    return f;
  }
  return std::nullopt;
}

Vec3f facetCoordinates(const FacetFrame& frame, const Vec3f& p) {
  const Vec3f d = p - frame.origin;
  return Vec3f(d ^ frame.x, d ^ frame.y, d ^ frame.z);
}

std::vector<std::uint32_t> contactPatch(const jld::JldBinding& binding, std::span<const Vec3f> rest, std::uint32_t vertex, double radius) {
  std::vector<std::uint32_t> patch{vertex};
  const std::size_t count = std::min(binding.vertexCount(), rest.size());
  if (!(radius > 0) || vertex >= count || binding.offsets[vertex] == binding.offsets[vertex + 1]) return patch;
  const std::uint16_t segment = binding.influences[binding.offsets[vertex]].segment;
  const double radius2 = radius * radius;
  const Vec3d at(rest[vertex].x, rest[vertex].y, rest[vertex].z);
  for (std::uint32_t u = 0; u < count; ++u) {
    if (u == vertex || binding.offsets[u] == binding.offsets[u + 1] || binding.influences[binding.offsets[u]].segment != segment) continue;
    if ((Vec3d(rest[u].x, rest[u].y, rest[u].z) - at).length2() <= radius2) patch.push_back(u);
  }
  return patch;
}

namespace {

// The smallest |offset| that golden-section search of [a, b] finds, and where (angle, offset):
// until [a, b] is no wider than `width` or the best is within `epsilon`. `sample(x)` is the offset
// f(x) - target; it is called at the two inner points, then once per step.
template <class Sample>
std::pair<double, double> goldenSectionMinimum(Sample& sample, double a, double b, double width, double epsilon) {
  constexpr double kInverseGolden = 0.6180339887498949;
  double x1 = b - kInverseGolden * (b - a), x2 = a + kInverseGolden * (b - a);
  double f1 = sample(x1), f2 = sample(x2);
  double bestAngle = std::abs(f1) < std::abs(f2) ? x1 : x2, bestOffset = std::abs(f1) < std::abs(f2) ? f1 : f2;
  while (b - a > width && std::abs(bestOffset) >= epsilon) {
    if (std::abs(f1) < std::abs(f2)) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - kInverseGolden * (b - a);
      f1 = sample(x1);
      if (std::abs(f1) < std::abs(bestOffset)) bestAngle = x1, bestOffset = f1;
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + kInverseGolden * (b - a);
      f2 = sample(x2);
      if (std::abs(f2) < std::abs(bestOffset)) bestAngle = x2, bestOffset = f2;
    }
  }
  return {bestAngle, bestOffset};
}

}  // namespace

SearchResult bisect(const std::function<double(double)>& f, double lo, double hi, double target, double epsilon, int scan, int maxSteps,
                    const std::function<bool(double)>& accept) {
  SearchResult r;
  scan = std::max(scan, 1);
  double closest = std::numeric_limits<double>::infinity();
  auto sample = [&](double angle) {
    const double offset = f(angle) - target;
    ++r.evaluations;
    if (std::abs(offset) < closest) {
      closest = std::abs(offset);
      r.closestAngle = angle;
      r.closestValue = offset + target;
    }
    return offset;
  };
  // The first solution, kept in case none is accepted, and the latest one.
  std::optional<SearchResult> first;
  SearchResult latest;
  // A solution: true when accepted (the result is `latest`); else the search goes on.
  auto offer = [&](double angle, double offset, int steps) {
    ++r.solutions;
    latest = SearchResult{};
    latest.found = true;
    latest.angle = angle;
    latest.value = offset + target;
    latest.steps = steps;
    latest.accepted = !accept || accept(angle);
    if (!first) first = latest;
    return latest.accepted;
  };
  auto result = [&](SearchResult s) {
    // What the whole search did, whichever solution it returns.
    s.evaluations = r.evaluations;
    s.solutions = r.solutions;
    s.closestAngle = r.closestAngle;
    s.closestValue = r.closestValue;
    return s;
  };

  // 1, 2: the scan, walked from lo; each solution in turn, the first accepted one kept.
  std::vector<double> angles(static_cast<std::size_t>(scan) + 1), offsets(angles.size());
  for (int k = 0; k <= scan; ++k) {
    const double b = k == scan ? hi : lo + (hi - lo) * k / scan;
    const double fb = sample(b);
    angles[static_cast<std::size_t>(k)] = b;
    offsets[static_cast<std::size_t>(k)] = fb;
    if (std::abs(fb) < epsilon) {
      if (offer(b, fb, 0)) return result(latest);
      continue;
    }
    if (k == 0) continue;
    double a = angles[static_cast<std::size_t>(k) - 1], fa = offsets[static_cast<std::size_t>(k) - 1];
    // A sample within epsilon was a solution already: its part is not searched again.
    if (std::abs(fa) < epsilon || (fa < 0) == (fb < 0)) continue;
    // Halve [a, b], keeping the sign change inside.
    double c = b, fc = fb;
    bool solved = false;
    for (int step = 1; step <= maxSteps; ++step) {
      const double m = 0.5 * (a + c);
      const double fm = sample(m);
      if (std::abs(fm) < epsilon) {
        solved = true;
        if (offer(m, fm, step)) return result(latest);
        break;
      }
      if ((fa < 0) != (fm < 0)) {
        c = m;
        fc = fm;
      } else {
        a = m;
        fa = fm;
      }
    }
    if (!solved && !r.unresolved) {
      // The sign change is narrower than f resolves: say where, go on with the next part.
      r.unresolved = true;
      r.unresolvedAngles[0] = a;
      r.unresolvedAngles[1] = c;
      r.unresolvedValues[0] = fa + target;
      r.unresolvedValues[1] = fc + target;
    }
  }
  if (first) return result(*first);

  // 3: no solution: the minimum of |f - target| refined around each local minimum of the scan.
  // Golden-section search on the two parts either side of it (|f - target| keeps its sign change
  // out: no part straddles the target), to a thousand-millionth of the range.
  const double width = (hi - lo) * 1e-9;
  for (int k = 0; k <= scan; ++k) {
    const double here = std::abs(offsets[static_cast<std::size_t>(k)]);
    const bool belowLeft = k == 0 || here <= std::abs(offsets[static_cast<std::size_t>(k) - 1]);
    const bool belowRight = k == scan || here <= std::abs(offsets[static_cast<std::size_t>(k) + 1]);
    if (!belowLeft || !belowRight) continue;
    const auto [bestAngle, bestOffset] = goldenSectionMinimum(
        sample, angles[static_cast<std::size_t>(std::max(k - 1, 0))], angles[static_cast<std::size_t>(std::min(k + 1, scan))], width, epsilon);
    if (std::abs(bestOffset) < epsilon && offer(bestAngle, bestOffset, 0)) return result(latest);
  }
  if (first) return result(*first);
  return r;
}

namespace {

const char* commandName(script::ContactJoint command) {
  switch (command) {
    case script::ContactJoint::Wrist: return "AUTO_WRIST";
    case script::ContactJoint::Finger1: return "AUTO_F_1";
    case script::ContactJoint::Finger23: return "AUTO_F_2_3";
  }
  return "AUTO";
}

using text::degrees;
using text::millimetres;

// The hand vertex an AUTO_* names, by number or landmark; -1 when there is none (reported).
long contactVertex(const script::ContactSolve& c, const HandSurface& hand, const std::string& what, const std::string& side,
                   script::Diagnostics& diagnostics) {
  long vertex = -1;
  if (c.vertexIndex) {
    vertex = *c.vertexIndex;
    if (static_cast<std::size_t>(vertex) >= hand.rest.size()) {
      diagnostics.error(c.vertexLoc, static_cast<int>(c.vertex.size()),
                        what + ": hand vertex " + c.vertex + " is out of range (the " + side + " hand has " + std::to_string(hand.rest.size()) +
                            " vertices, 0 to " + std::to_string(hand.rest.size() - 1) + ")");
      return -1;
    }
  } else {
    vertex = hand.landmark ? hand.landmark(c.vertex) : -1;
    if (vertex < 0 || static_cast<std::size_t>(vertex) >= hand.rest.size()) {
      diagnostics.error(c.vertexLoc, static_cast<int>(c.vertex.size()),
                        what + ": '" + c.vertex + "' is no landmark of the " + side + " hand (`handfactory landmarks` lists them; a glTF hand has none: give a vertex number)");
      return -1;
    }
  }
  return vertex;
}

// The error of a search that found no angle: where DIST jumps past the target, or how close it came.
std::string unreachedMessage(const script::ContactSolve& c, const SearchResult& search, const std::string& what, const std::string& target,
                             double maxFlexion, std::size_t patchSize) {
  const std::string patch = patchSize > 1 ? " (or its contact patch of " + std::to_string(patchSize) + " vertices)" : std::string();
  std::string message = what + ": no flexion of " + script::jointName(c.joint) + " in [0, " + degrees(maxFlexion) + "] brings vertex " + c.vertex +
                        patch + " to " + target + " (within " + millimetres(c.epsilon) + "): ";
  if (search.unresolved) {
    message += "its distance jumps from " + millimetres(search.unresolvedValues[0] - c.distance) + " to " +
               millimetres(search.unresolvedValues[1] - c.distance) + " between " + degrees(search.unresolvedAngles[0]) + " and " +
               degrees(search.unresolvedAngles[1]) + ", finer than the deformation resolves (give a larger EPS)";
  } else {
    message += "the closest is " + millimetres(search.closestValue) + " at " + degrees(search.closestAngle);
  }
  return message;
}

// The contact patch at one angle: the named vertex and the patch vertex that leads.
struct PatchSample {
  Vec3f namedAt{0, 0, 0};       // the named vertex, deformed
  Vec3f named{0, 0, 0};         // ... in the facet's basis (y: its signed distance to the plane)
  std::uint32_t leading = 0;    // the patch vertex nearest to passing the target distance
  double leadingDistance = 0;   // its signed distance to the facet's plane (metres)
};

// A contact patch (contactPatch) deformed at one angle after another. The patch vertex that leads
// is the one furthest toward the far side of the target, seen from the side the named vertex
// starts on at angle 0 (orient): the one that would pass the plane first. With the named vertex
// alone, the leading distance is its own DIST, bit for bit.
class ContactPatch {
 public:
  ContactPatch(const skeleton::Skeleton& skeleton, const HandSurface& hand, std::vector<std::uint32_t> vertices, const FacetFrame& facet,
               double target)
      : skeleton_(skeleton), hand_(hand), vertices_(std::move(vertices)), facet_(facet), target_(target),
        pose_(jld::allocatePose(*hand.binding, false)) {}  // without samples: deformVertex computes its own

  std::size_t size() const { return vertices_.size(); }
  // At angle 0 (`frames`): the side the named vertex starts on (+1 at or past the target, else
  // -1), and the patch without the vertices that start past the target or within `epsilon` of it
  // (the facet's plane cuts the finger there: they cannot close onto it).
  void orient(std::span<const Mat44f> frames, PoseSampler& sampler, double epsilon) {
    pose(frames, sampler);
    std::vector<std::uint32_t> kept;
    for (std::size_t i = 0; i < vertices_.size(); ++i) {
      const std::uint32_t u = vertices_[i];
      const double y = facetCoordinates(facet_, jld::deformVertex(*hand_.binding, pose_, u, hand_.rest[u])).y;
      if (i == 0) side_ = y - target_ >= 0 ? 1.0 : -1.0;
      if (i == 0 || side_ * (y - target_) >= epsilon) kept.push_back(u);
    }
    vertices_ = std::move(kept);
  }

  PatchSample at(std::span<const Mat44f> frames, PoseSampler& sampler) const {
    pose(frames, sampler);
    PatchSample s;
    double best = 0;
    for (std::size_t i = 0; i < vertices_.size(); ++i) {
      const std::uint32_t u = vertices_[i];
      const Vec3f p = jld::deformVertex(*hand_.binding, pose_, u, hand_.rest[u]);
      const Vec3f local = facetCoordinates(facet_, p);
      const double y = local.y;
      const double ahead = side_ * (y - target_);  // how far it still is from passing the target
      if (i == 0) {
        s.namedAt = p;
        s.named = local;
      }
      if (i == 0 || ahead < best) {  // strict: ties keep the named vertex, then the lowest index
        best = ahead;
        s.leading = u;
        s.leadingDistance = y;
      }
    }
    return s;
  }

 private:
  void pose(std::span<const Mat44f> frames, PoseSampler& sampler) const {
    jld::JldPoseJob job{&skeleton_, hand_.binding, &sampler.pose(), frames, sampler.verticalFlexion(), &pose_};
    if (!job.Run()) throw std::logic_error("solveContacts: the JLD pose job refused its inputs");
  }

  const skeleton::Skeleton& skeleton_;
  const HandSurface& hand_;
  std::vector<std::uint32_t> vertices_;
  FacetFrame facet_;
  double target_ = 0;
  double side_ = 1.0;
  mutable jld::JldPose pose_;
};

// Solves program.contacts[index] against `solved` (the program with the earlier solves' keys):
// its result, or nullopt after reporting why not.
std::optional<ContactResult> solveContact(const script::Program& program, std::size_t index, const script::Program& solved,
                                          const skeleton::Skeleton& skeleton, const Mat44f& actor, const HandSurface (&hands)[2],
                                          std::span<const mesh::Model> objects, script::Diagnostics& diagnostics) {
  const script::ContactSolve& c = program.contacts[index];
  const std::string what = commandName(c.command);
  const int length = static_cast<int>(what.size());
  const std::string side(script::kSideNames[static_cast<int>(c.joint.side)]);
  const HandSurface& hand = hands[static_cast<int>(c.joint.side)];
  if (!hand.binding) {
    diagnostics.error(c.loc, length, what + ": there is no " + side + " hand (HAND " + side + " DEFAULT or a .glb file)");
    return std::nullopt;
  }
  const long vertex = contactVertex(c, hand, what, side, diagnostics);
  if (vertex < 0) return std::nullopt;
  if (c.objectIndex < 0 || static_cast<std::size_t>(c.objectIndex) >= objects.size()) return std::nullopt;  // the resolver said so
  const mesh::Model& object = objects[static_cast<std::size_t>(c.objectIndex)];
  if (object.meshes.empty()) return std::nullopt;  // it failed to load: already reported
  const std::size_t facets = facetCount(object);
  if (c.facet < 0 || static_cast<std::size_t>(c.facet) >= facets) {
    diagnostics.error(c.facetLoc, static_cast<int>(std::to_string(c.facet).size()),
                      what + ": facet " + std::to_string(c.facet) + " is out of range (" + c.object + " has " + std::to_string(facets) +
                          " facets, 0 to " + std::to_string(facets - 1) + ")");
    return std::nullopt;
  }

  // The scene at the keyframe, with every key solved so far.
  const anim::Timeline timeline(solved);
  const double time = timeline.keyTime(c.key);
  PoseSampler sampler(solved, timeline, skeleton, actor);
  const std::vector<ObjectMotion> motions = planObjectMotions(solved, sampler);
  const std::span<const Mat44f> keyFrames = sampler.framesAt(time);
  const Mat44f objectToWorld = objectToWorldAt(motions[static_cast<std::size_t>(c.objectIndex)], time, keyFrames);
  const std::optional<FacetFrame> facet = facetFrame(object, static_cast<std::size_t>(c.facet), objectToWorld);
  if (!facet) {
    diagnostics.error(c.facetLoc, static_cast<int>(std::to_string(c.facet).size()), what + ": facet " + std::to_string(c.facet) + " of " + c.object + " has no area");
    return std::nullopt;
  }
  // DIST(angle): the contact patch deformed (the named vertex first), in the facet's basis.
  const auto v = static_cast<std::uint32_t>(vertex);
  ContactPatch patch(skeleton, hand, contactPatch(*hand.binding, hand.rest, v, hand.patchRadius), *facet, c.distance);
  auto framesAt = [&](double angle) { return sampler.framesWith(time, c.joint, radians(static_cast<float>(angle))); };
  const double maxFlexion = program.joint(c.joint).limits[static_cast<int>(script::Dof::Flexion)];
  patch.orient(framesAt(0.0), sampler, c.epsilon);
  PatchSample latest = patch.at(framesAt(0.0), sampler);
  double latestAngle = 0.0;
  auto sampleAt = [&](double angle) -> const PatchSample& {
    if (angle != latestAngle) latest = patch.at(framesAt(angle), sampler), latestAngle = angle;
    return latest;
  };
  auto dist = [&](double angle) { return sampleAt(angle).leadingDistance; };
  // On the facet itself: the named vertex's true distance to the triangle no more than |DIST| +
  // EPS + the tolerance (a vertex DIST above the facet is on it when it lies over the triangle);
  // when a neighbour leads, the named vertex stops short of the plane: the same test with its own
  // height over the plane for |DIST|.
  const double onFacetLimit = std::abs(c.distance) + c.epsilon + kOnFacetTolerance;
  auto limitFor = [&](const PatchSample& s) {
    return s.leading == v ? onFacetLimit : std::abs(static_cast<double>(s.named.y)) + c.epsilon + kOnFacetTolerance;
  };
  auto onFacet = [&](double angle) {
    const PatchSample& s = sampleAt(angle);
    return static_cast<double>(pointTriangleDistance(s.namedAt, facet->a, facet->b, facet->c)) <= limitFor(s);
  };
  const SearchResult search = bisect(dist, 0.0, maxFlexion, c.distance, c.epsilon, 16, 40, onFacet);
  const std::string target = (c.distance != 0 ? millimetres(c.distance) + " from " : std::string()) + "facet " + std::to_string(c.facet) + " of " + c.object;
  if (!search.found) {
    diagnostics.error(c.loc, length, unreachedMessage(c, search, what, target, maxFlexion, patch.size()));
    return std::nullopt;
  }
  ContactResult r;
  r.contact = index;
  r.angle = search.angle;
  r.vertex = v;
  r.steps = search.steps;
  r.crossings = search.solutions;
  const PatchSample there = patch.at(framesAt(search.angle), sampler);
  const Vec3f at = there.namedAt;
  r.distance = there.named.y;
  r.trueDistance = pointTriangleDistance(at, facet->a, facet->b, facet->c);
  r.leading = there.leading;
  r.leadingDistance = there.leadingDistance;
  r.patchSize = patch.size();
  float nearestDistance = 0;
  r.nearestFacet = nearestFacet(makeSolid(object, objectToWorld), at, &nearestDistance);
  r.nearestFacetDistance = nearestDistance;
  r.offFacet = !search.accepted;
  if (r.offFacet) {
    const std::string reaches = there.leading == v ? " reaches the plane of " + target
                                                    : "'s contact patch reaches the plane of " + target + " (its vertex " + std::to_string(there.leading) + " first)";
    diagnostics.warning(c.loc, length,
                        what + ": vertex " + c.vertex + reaches + " at " + degrees(r.angle) + " but lies " + millimetres(r.trueDistance) +
                            " from the facet itself (more than " + millimetres(limitFor(there)) + "; no crossing of the plane in [0, " +
                            degrees(maxFlexion) + "] lands on it): the facet nearest the vertex is " + std::to_string(r.nearestFacet) + " (" +
                            millimetres(r.nearestFacetDistance) + ")");
  }
  return r;
}

}  // namespace

ContactSolution solveContacts(const script::Program& program, const skeleton::Skeleton& skeleton, const Mat44f& actor,
                              const HandSurface (&hands)[2], std::span<const mesh::Model> objects, script::Diagnostics& diagnostics) {
  ContactSolution solution;
  if (program.contacts.empty()) return solution;
  // Each solve sees the keys of the solves before it: they go into this copy as they are found.
  script::Program solved = program;
  for (std::size_t i = 0; i < program.contacts.size(); ++i) {
    const std::optional<ContactResult> result = solveContact(program, i, solved, skeleton, actor, hands, objects, diagnostics);
    if (!result) continue;
    const script::ContactSolve& c = program.contacts[i];
    const int track = program.joints[script::jointIndex(c.joint)].tracks[static_cast<int>(script::Dof::Flexion)];
    // Every joint the solvers move has a flexion track (resolve.cpp); without one, nothing is keyed.
    if (track >= 0) {
      const std::size_t first = solution.keys.size();
      solution.keys.push_back(SolvedKey{i, track, c.key, result->angle, c.loc});
      if (c.holdUntil) solution.keys.push_back(SolvedKey{i, track, *c.holdUntil, result->angle, c.loc});
      applySolvedKeys(std::span<const SolvedKey>(solution.keys).subspan(first), solved);
    }
    solution.contacts.push_back(*result);
  }
  return solution;
}

void applySolvedKeys(std::span<const SolvedKey> keys, script::Program& program) {
  for (const SolvedKey& solved : keys) {
    if (solved.track < 0 || static_cast<std::size_t>(solved.track) >= program.tracks.size())
      throw std::invalid_argument("applySolvedKeys: a solved key's track is not one of the program's");
    std::vector<script::ScalarKey>& track = program.tracks[static_cast<std::size_t>(solved.track)].keys;
    const auto at = std::lower_bound(track.begin(), track.end(), solved.key, [](const script::ScalarKey& k, int n) { return k.key < n; });
    if (at != track.end() && at->key == solved.key) {
      at->value = solved.value;
      at->loc = solved.loc;
    } else {
      track.insert(at, script::ScalarKey{solved.key, solved.value, solved.loc});
    }
  }
}

}  // namespace hf::grasp
