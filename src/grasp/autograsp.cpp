#include "grasp/autograsp.h"

#include "anim/pose.h"
#include "anim/timeline.h"
#include "grasp/attachment.h"
#include "grasp/grasp_contacts.h"
#include "grasp/grasp_quality.h"
#include "grasp/intersection.h"
#include "grasp/message_text.h"
#include "grasp/penetration.h"
#include "grasp/reach.h"
#include "jld/jld.h"
#include "skeleton/forward_kinematics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

namespace hf::grasp {

namespace {

using script::Dof;
using script::Finger;
using script::JointKind;
using script::JointRef;
using text::millimetres;
using text::number;

constexpr int kDigits = 5;
// Metres: a vertex farther than this from the surface is "far" (no inside test): the closing looks
// at the skin every kGraspStep, which moves no vertex by more than 2 mm.
constexpr float kNearSurface = 0.01f;
constexpr int kMaxHalvings = 30;
constexpr int kMaxSteps = 2000;
// The approach to contact's re-solves of the arm (each moves the hand by the skin's gap to the
// object: a face meeting the object head on is met in one or two).
constexpr int kApproachSteps = 12;
// Metres: a skin triangle's centre is looked at when one of its corners is this near the object
// (a triangle of the default skin is at most a few millimetres across at DETAIL 6).
constexpr double kFacetNear = 0.005;
// The digits' abductions (KNUCKLES1 ABDUCTION, degrees) tried in order, the first from which the
// closing digit touches the object without coming within kDigitClearance of a digit closed before
// it is kept. The thumb by TYPE: POWER turns it toward the palm's side first (wrapping), PRECISION
// and PINCH keep it nearer the index (tip against tip). The fingers start parallel (0) and turn
// toward the middle finger (positive abduction is toward the little finger) only as far as they must
// to reach a small object.
constexpr double kPowerThumbAbductions[] = {-45, -30, -15, 0, 15, 30, 45};
constexpr double kPinchThumbAbductions[] = {-15, -30, 0, -45, 15, 30, 45};
constexpr double kMiddleAbductions[] = {0};
// POWER's thumb: the pivots (KNUCKLES1 PIVOT, degrees: turning its flexion axis, so that the thumb
// closes across the palm toward the fingers rather than onto the palm's side), each tried with every
// abduction of kPowerThumbAbductions.
constexpr double kPowerThumbPivots[] = {0, 30, 60};
constexpr double kSpreadThumb = -45, kSpreadPinky = -30;  // the hand spread, for its span
constexpr double kIndexAbductions[] = {0, 10, 20, 30};
constexpr double kOuterAbductions[] = {0, -10, -20, -30};
// The order the digits close in: the middle finger first, then outward, the thumb last (it closes
// against the fingers).
constexpr Finger kClosingOrder[] = {Finger::Middle, Finger::Index, Finger::Ring, Finger::Pinky, Finger::Thumb};
// Metres: the closest two digits' bones (knuckle to knuckle to tip) may come: a finger's bone lies
// 7 to 9 mm inside its skin, so two bones nearer than this have their skins pressed together.
constexpr double kDigitClearance = 0.013;

const char* sideName(script::Side s) { return script::kSideNames[static_cast<int>(s)].data(); }
std::string fingerName(Finger f) { return std::string(script::kFingerNames[static_cast<int>(f)]); }
JointRef knuckle(script::Side side, Finger finger, int k) { return {side, static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k), finger}; }

// The hand at the keyframe with the digits' flexions and abductions as the closing sets them:
// forward kinematics, the JLD pose and deformation of the whole skin, then the shot's passes over it
// (GraspSkin), one thread: the skin the renderer draws, the same bits on every run.
class HandPoser {
 public:
  HandPoser(const skeleton::Skeleton& skeleton, const Mat44f& actor, const HandSurface& hand, const GraspSkin& skin, script::Side side,
            const anim::Pose& base)
      : skeleton_(skeleton), actor_(actor), hand_(hand), skin_(skin), side_(side), pose_(base), frames_(skeleton.size()), vertical_(skeleton.size()),
        jldPose_(jld::allocatePose(*hand.binding, true)), positions_(hand.binding->vertexCount()),
        scratch_(jld::JldDeformJob::scratchSize(*hand.binding)), volumeScratch_(skin.volumeRestore ? skin.volumeRestore->scratchSize() : 0) {}

  void setFlexion(Finger finger, int k, double degrees) { anim::angle(pose_[knuckle(side_, finger, k)], Dof::Flexion) = static_cast<float>(radians(degrees)); }
  double abduction(Finger finger) const { return anim::angle(pose_[knuckle(side_, finger, 0)], Dof::Abduction) * 180.0 / kPi; }
  void setAbduction(Finger finger, double degrees) { anim::angle(pose_[knuckle(side_, finger, 0)], Dof::Abduction) = static_cast<float>(radians(degrees)); }
  void setPivot(Finger finger, double degrees) { anim::angle(pose_[knuckle(side_, finger, 0)], Dof::Pivot) = static_cast<float>(radians(degrees)); }
  double pivot(Finger finger) const { return anim::angle(pose_[knuckle(side_, finger, 0)], Dof::Pivot) * 180.0 / kPi; }
  // The arm's seven REACH angles (degrees, kReachAngles order).
  void setArm(const std::array<double, 7>& degrees) {
    for (std::size_t a = 0; a < degrees.size(); ++a) {
      const script::ReachAngle& angle = script::kReachAngles[a];
      anim::angle(pose_[JointRef{side_, angle.joint, Finger::Index}], angle.dof) = static_cast<float>(radians(degrees[a]));
    }
  }
  std::array<double, 7> arm() const {
    std::array<double, 7> degrees{};
    for (std::size_t a = 0; a < degrees.size(); ++a) {
      const script::ReachAngle& angle = script::kReachAngles[a];
      degrees[a] = anim::angle(pose_[JointRef{side_, angle.joint, Finger::Index}], angle.dof) * 180.0 / kPi;
    }
    return degrees;
  }

  // Poses the skeleton and deforms the skin; vertex() reads it.
  void update() {
    skeleton::LocalToWorldJob fk{&skeleton_, &pose_, actor_, frames_, vertical_};
    if (!fk.Run()) throw std::logic_error("solveGrasps: forward kinematics refused its inputs");
    jld::JldPoseJob job{&skeleton_, hand_.binding, &pose_, frames_, vertical_, &jldPose_};
    if (!job.Run()) throw std::logic_error("solveGrasps: the JLD pose job refused its inputs");
    bool ok = jld::JldDeformJob{hand_.binding, &jldPose_, hand_.rest, positions_, scratch_}.Run();
    if (ok && skin_.fingerContact && !skin_.fingerContact->phalanges.empty()) ok = jld::FingerContactJob{skin_.fingerContact, frames_, positions_}.Run();
    if (ok && skin_.palmContact && !skin_.palmContact->phalanges.empty()) ok = jld::PalmContactJob{skin_.palmContact, frames_, positions_}.Run();
    if (ok && skin_.volumeRestore && !skin_.volumeRestore->fingers.empty())
      ok = jld::VolumeRestoreJob{skin_.volumeRestore, &jldPose_, positions_, volumeScratch_}.Run();
    if (!ok) throw std::logic_error("solveGrasps: the skin's deformation refused its inputs");
  }
  const Vec3f& vertex(std::uint32_t v) const { return positions_[v]; }
  std::span<const Vec3f> positions() const { return positions_; }
  std::span<const Mat44f> frames() const { return frames_; }

 private:
  const skeleton::Skeleton& skeleton_;
  Mat44f actor_;
  const HandSurface& hand_;
  const GraspSkin& skin_;
  script::Side side_;
  anim::Pose pose_;
  std::vector<Mat44f> frames_;
  std::vector<float> vertical_;
  jld::JldPose jldPose_;
  std::vector<Vec3f> positions_;
  std::vector<float> scratch_, volumeScratch_;
};

// A point's signed distance to the object's surface (negative inside), clamped to
// [-kNearSurface, kNearSurface]: outside the object's bounds no inside test is needed.
double signedDistance(const SurfaceIndex& object, const Vec3f& p) {
  const double d = std::min(static_cast<double>(object.closest(p, kNearSurface).distance), static_cast<double>(kNearSurface));
  return object.bounds().intersects(p) && object.inside(p) ? -d : d;
}

// One digit's closing: its phalanges' skin (the vertices whose own segment is the phalanx: for the
// thumb the metacarpal, then its two phalanges), its ratios and limits.
struct Digit {
  Finger finger = Finger::Index;
  std::array<std::vector<std::uint32_t>, 3> phalanx;
  // Per phalanx its skin triangles (all three corners on the phalanx), as positions into
  // phalanx[k]: their centres and edges' midpoints are looked at too, where a corner is near, since
  // an object's edge can press into a facet between its corners.
  std::array<std::vector<std::array<std::uint32_t, 3>>, 3> triangles;
  // Per phalanx the skin's triangles with any corner on it (those it shares with its neighbours
  // too): `surface` the skin vertices they use, `surfaceIndices` three per triangle into `surface`.
  // The stop test measures these triangles against the object's surface, as the acceptance measures
  // the skin (surfaceInside), so that an object's edge or corner pressed into a facet between its
  // corners is seen.
  std::array<std::vector<std::uint32_t>, 3> surface;
  std::array<std::vector<std::uint32_t>, 3> surfaceIndices;
  std::array<double, 3> ratio{}, limit{};
};

class DigitCloser {
 public:
  DigitCloser(HandPoser& hand, const SurfaceIndex& object, const Digit& digit, mesh::EmbreeDevice& device, int& evaluations)
      : hand_(hand), object_(object), digit_(digit), evaluations_(evaluations) {
    for (std::size_t k = 0; k < 3; ++k) {
      if (digit.surfaceIndices[k].empty()) continue;
      std::vector<Vec3f> positions(digit.surface[k].size());
      for (std::size_t i = 0; i < positions.size(); ++i) positions[i] = hand.vertex(digit.surface[k][i]);
      surfaces_[k] = std::make_unique<SurfaceIndex>(device, std::move(positions), digit.surfaceIndices[k], true);
    }
  }

  using Angles = std::array<double, 3>;
  using Gaps = std::array<double, 3>;

  Gaps gaps(const Angles& q) {
    for (int k = 0; k < 3; ++k) hand_.setFlexion(digit_.finger, k, q[k]);
    hand_.update();
    ++evaluations_;
    Gaps g{};
    for (int k = 0; k < 3; ++k) {
      const std::vector<std::uint32_t>& vertices = digit_.phalanx[k];
      points_.resize(vertices.size());
      distances_.resize(vertices.size());
      double lowest = kNearSurface;
      for (std::size_t i = 0; i < vertices.size(); ++i) {
        points_[i] = hand_.vertex(vertices[i]);
        distances_[i] = signedDistance(object_, points_[i]);
        lowest = std::min(lowest, distances_[i]);
      }
      for (const std::array<std::uint32_t, 3>& t : digit_.triangles[k]) {
        if (std::min({distances_[t[0]], distances_[t[1]], distances_[t[2]]}) > kFacetNear) continue;
        const Vec3f &a = points_[t[0]], &b = points_[t[1]], &c = points_[t[2]];
        for (const Vec3f& p : {(a + b + c) / 3.0f, (a + b) * 0.5f, (b + c) * 0.5f, (c + a) * 0.5f}) lowest = std::min(lowest, signedDistance(object_, p));
      }
      if (lowest < kFacetNear) lowest = std::min(lowest, facetGap(k));
      g[k] = lowest;
    }
    return g;
  }

  // The phalanx's skin triangles (Digit::surface) against the object's surface: minus the depth of
  // the deepest point of the triangles inside the object (surfaceInside, the acceptance's measure)
  // when any is; else the nearest of the object's vertices near the phalanx to its triangles (an
  // edge or corner of the object coming between the skin's vertices). kNearSurface when neither.
  double facetGap(std::size_t k) {
    SurfaceIndex* surface = surfaces_[k].get();
    if (!surface) return kNearSurface;
    facetPoints_.resize(digit_.surface[k].size());
    Imath::Box3f near;
    for (std::size_t i = 0; i < facetPoints_.size(); ++i) near.extendBy(facetPoints_[i] = hand_.vertex(digit_.surface[k][i]));
    surface->update(facetPoints_);
    const SurfaceDepth inside = surfaceInside(*surface, object_);
    if (inside.depth > 0) return -static_cast<double>(inside.depth);
    near.min -= Vec3f(kNearSurface), near.max += Vec3f(kNearSurface);
    double nearest = kNearSurface;
    for (const Vec3f& p : object_.positions()) {
      if (!near.intersects(p)) continue;
      nearest = std::min(nearest, static_cast<double>(surface->closest(p, kNearSurface).distance));
    }
    return nearest;
  }

  // Closes the digit from `start` (see the header). Returns the closed angles and their gaps.
  // Whether a joint closes is decided anew after every step: a joint closes while it is below its
  // limit and no phalanx at or beyond it touches (a phalanx that touches stops its joint and the
  // joints before it; should the joints beyond lift it off again, as a joint's rounding can, they
  // close again). A touching phalanx that the joints beyond press kGraspTargetGap into the object
  // stops the whole digit.
  std::pair<Angles, Gaps> close(const Angles& start) {
    Angles q = start;
    std::array<bool, 3> moving{}, touching{};
    bool halted = false;
    auto excess = [&](const Gaps& x) {
      double h = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3; ++k) h = std::min(h, x[k] - (touching[k] ? -kGraspTargetGap : kGraspTargetGap));
      return h;
    };
    auto settle = [&](const Gaps& x) {
      int last = -1;
      for (int k = 0; k < 3; ++k) {
        if (touching[k] && x[k] < -kGraspTargetGap + kGraspStopTolerance) halted = true;
        touching[k] = x[k] <= kGraspContactGap;
        if (touching[k]) last = k;
      }
      for (int k = 0; k < 3; ++k) moving[k] = !halted && k > last && digit_.ratio[k] > 0 && q[k] < digit_.limit[k];
    };
    Gaps g = gaps(q);
    // A digit that starts inside the object (its preshape put it there) does not close: the caller
    // tries the next preshape.
    if (*std::min_element(g.begin(), g.end()) < -kGraspContactGap) return {q, g};
    settle(g);
    // Each step advances a closing joint by up to kGraspStep, so the loop ends; the bound is a guard.
    for (int step = 0; step < kMaxSteps && std::any_of(moving.begin(), moving.end(), [](bool m) { return m; }); ++step) {
      Angles next = q;
      for (int k = 0; k < 3; ++k)
        if (moving[k]) next[k] = std::min(q[k] + digit_.ratio[k] * kGraspStep, digit_.limit[k]);
      Gaps gn = gaps(next);
      if (excess(gn) < -kGraspStopTolerance) {
        // The step crosses a stop: halve the bracket [q, next] until its far end is within the
        // tolerance of the stop.
        Angles qLo = q;
        for (int h = 0; h < kMaxHalvings && excess(gn) < -kGraspStopTolerance; ++h) {
          Angles mid{};
          for (int k = 0; k < 3; ++k) mid[k] = 0.5 * (qLo[k] + next[k]);
          const Gaps gm = gaps(mid);
          if (excess(gm) > kGraspStopTolerance) {
            qLo = mid;
          } else {
            next = mid, gn = gm;
          }
        }
        // A jump finer than the deformation resolves: the digit stops short of it.
        if (excess(gn) < -kGraspStopTolerance) {
          next = qLo, gn = gaps(qLo);
          halted = true;
        }
      }
      q = next, g = gn;
      settle(g);
    }
    return {q, g};
  }

 private:
  HandPoser& hand_;
  const SurfaceIndex& object_;
  const Digit& digit_;
  int& evaluations_;
  std::vector<Vec3f> points_;      // scratch: the phalanx's deformed vertices
  std::vector<double> distances_;  // and their signed distances
  std::array<std::unique_ptr<SurfaceIndex>, 3> surfaces_;  // per phalanx: Digit::surface, refitted
  std::vector<Vec3f> facetPoints_;                         // scratch: their deformed positions
};

// The digits' skin: per digit and phalanx the vertices whose own (first) influence is its segment.
std::array<Digit, kDigits> digitsOf(const skeleton::Skeleton& skeleton, const HandSurface& hand, std::span<const std::uint32_t> indices, script::Side side,
                                    const script::Program& program) {
  std::array<Digit, kDigits> digits;
  const jld::JldBinding& binding = *hand.binding;
  std::vector<int> phalanxOfSegment(binding.segments.segments.size(), -1);
  for (int f = 0; f < kDigits; ++f) {
    Digit& digit = digits[static_cast<std::size_t>(f)];
    digit.finger = static_cast<Finger>(f);
    digit.ratio = digit.finger == Finger::Thumb ? kThumbRatios : kFingerRatios;
    for (int k = 0; k < 3; ++k) {
      const JointRef joint = knuckle(side, digit.finger, k);
      digit.limit[static_cast<std::size_t>(k)] = program.joint(joint).limits[static_cast<int>(Dof::Flexion)];
      const int j = skeleton.jointOf(joint);
      const int segment = j >= 0 ? binding.segments.leaving[static_cast<std::size_t>(j)] : -1;
      if (segment >= 0) phalanxOfSegment[static_cast<std::size_t>(segment)] = f * 3 + k;
    }
  }
  // Per vertex: its phalanx (digit * 3 + k, or -1) and its position in that phalanx's list.
  std::vector<int> phalanxOf(binding.vertexCount(), -1);
  std::vector<std::uint32_t> slot(binding.vertexCount(), 0);
  for (std::uint32_t v = 0; v < binding.vertexCount(); ++v) {
    if (binding.offsets[v] == binding.offsets[v + 1]) continue;
    const int p = phalanxOfSegment[binding.influences[binding.offsets[v]].segment];
    if (p < 0) continue;
    std::vector<std::uint32_t>& list = digits[static_cast<std::size_t>(p / 3)].phalanx[static_cast<std::size_t>(p % 3)];
    phalanxOf[v] = p;
    slot[v] = static_cast<std::uint32_t>(list.size());
    list.push_back(v);
  }
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    const std::uint32_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
    if (a >= phalanxOf.size() || b >= phalanxOf.size() || c >= phalanxOf.size()) continue;
    const int p = phalanxOf[a];
    if (p < 0 || phalanxOf[b] != p || phalanxOf[c] != p) continue;
    digits[static_cast<std::size_t>(p / 3)].triangles[static_cast<std::size_t>(p % 3)].push_back({slot[a], slot[b], slot[c]});
  }
  // Per phalanx, the triangles touching it, over their own vertex list (local[v]: v's position in
  // it, or -1; reset after each phalanx).
  std::vector<std::int64_t> local(binding.vertexCount(), -1);
  for (int p = 0; p < kDigits * 3; ++p) {
    Digit& digit = digits[static_cast<std::size_t>(p / 3)];
    std::vector<std::uint32_t>& surface = digit.surface[static_cast<std::size_t>(p % 3)];
    std::vector<std::uint32_t>& surfaceIndices = digit.surfaceIndices[static_cast<std::size_t>(p % 3)];
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
      const std::uint32_t corners[3] = {indices[t], indices[t + 1], indices[t + 2]};
      if (corners[0] >= phalanxOf.size() || corners[1] >= phalanxOf.size() || corners[2] >= phalanxOf.size()) continue;
      if (phalanxOf[corners[0]] != p && phalanxOf[corners[1]] != p && phalanxOf[corners[2]] != p) continue;
      for (std::uint32_t v : corners) {
        if (local[v] < 0) local[v] = static_cast<std::int64_t>(surface.size()), surface.push_back(v);
        surfaceIndices.push_back(static_cast<std::uint32_t>(local[v]));
      }
    }
    for (std::uint32_t v : surface) local[v] = -1;
  }
  return digits;
}

Vec3f jointPosition(std::span<const Mat44f> frames, int joint) { return frames[static_cast<std::size_t>(joint)].translation(); }

// The smallest signed distance of the whole skin's vertices to the object (clamped as
// signedDistance clamps it), the hand as posed.
double skinGap(const HandPoser& poser, const SurfaceIndex& object) {
  double lowest = kNearSurface;
  for (const Vec3f& p : poser.positions()) lowest = std::min(lowest, signedDistance(object, p));
  return lowest;
}

// GRASP POWER's approach to contact (GraspIt!'s): the REACH that placed the hand at the keyframe
// (the last on the side at that key) is solved again with a smaller standoff, the hand moving along
// its approach with the landmark on the approach line, until the first part of the open hand's skin
// is within kGraspTargetGap of the object (conservative advancement: the hand moves by the skin's
// smallest distance to the object less the target gap, which no point of it can cross, then again
// from where it is; a hand already inside moves back the same way). Leaves `poser` at the pose
// found; returns the REACH's index and its new angles, or nullopt when no REACH placed the hand at
// the keyframe or none of the re-solves met the REACH's tolerances.
struct Approach {
  std::size_t reach = 0;
  std::array<double, 7> arm{};  // degrees, kReachAngles order
  double travel = 0;            // metres moved along the approach (negative: backed off)
  double gap = 0;               // metres: the skin's smallest distance to the object at the end
};
std::optional<Approach> approachToContact(const script::Program& program, const script::GraspSolve& grasp, const script::Program& solved,
                                          const skeleton::Skeleton& skeleton, const Mat44f& actor, const HandSurface (&hands)[2],
                                          std::span<const mesh::Model> objects, HandPoser& poser, const SurfaceIndex& object) {
  std::optional<std::size_t> reach;
  for (std::size_t r = 0; r < program.reaches.size(); ++r) {
    const script::ReachSolve& candidate = program.reaches[r];
    if (candidate.side == grasp.side && candidate.key == grasp.key && (!candidate.point || candidate.approach)) reach = r;
  }
  if (!reach) return std::nullopt;
  Approach a;
  a.reach = *reach;
  a.arm = poser.arm();
  poser.update();
  a.gap = skinGap(poser, object);
  double standoff = program.reaches[*reach].standoff;
  bool moved = false;
  for (int step = 0; step < kApproachSteps && std::abs(a.gap - kGraspTargetGap) > kGraspStopTolerance; ++step) {
    const double next = standoff - (a.gap - kGraspTargetGap);
    const std::optional<ReachResult> r = resolveReachAt(program, *reach, solved, skeleton, actor, hands, objects, next, a.arm);
    if (!r) break;
    poser.setArm(r->angles);
    poser.update();
    const double gap = skinGap(poser, object);
    if (gap < -kGraspContactGap && a.gap >= 0) {  // a step that would sink the hand (a non-rigid arm's turn): keep the last
      poser.setArm(a.arm);
      poser.update();
      break;
    }
    a.travel += standoff - next;
    standoff = next, a.arm = r->angles, a.gap = gap, moved = true;
  }
  if (!moved) return std::nullopt;
  return a;
}

}  // namespace

namespace {

// Long: one GRASP from its record to its keys: the scene at the keyframe, the size check, the
// thumb's preshape, each digit's closing, the checks, the carrier and the located errors.
std::optional<GraspResult> solveGrasp(const script::Program& program, std::size_t index, const script::Program& solved,
                                      const skeleton::Skeleton& skeleton, const Mat44f& actor, const HandSurface (&hands)[2],
                                      const GraspSkin (&skins)[2], std::span<const mesh::Model> objects, mesh::EmbreeDevice& device,
                                      script::Diagnostics& diagnostics) {
  const script::GraspSolve& grasp = program.grasps[index];
  const std::string side = sideName(grasp.side);
  const HandSurface& hand = hands[static_cast<int>(grasp.side)];
  const GraspSkin& skin = skins[static_cast<int>(grasp.side)];
  if (!hand.binding) {
    diagnostics.error(grasp.loc, 5, "GRASP: there is no " + side + " hand (HAND " + side + " DEFAULT or a .glb file)");
    return std::nullopt;
  }
  if (grasp.objectIndex < 0 || static_cast<std::size_t>(grasp.objectIndex) >= objects.size()) return std::nullopt;  // the resolver said so
  const mesh::Model& model = objects[static_cast<std::size_t>(grasp.objectIndex)];
  if (model.meshes.empty()) return std::nullopt;  // it failed to load: already reported

  const anim::Timeline timeline(solved);
  const double time = timeline.keyTime(grasp.key);
  PoseSampler sampler(solved, timeline, skeleton, actor);
  const std::vector<ObjectMotion> motions = planObjectMotions(solved, sampler);
  const Mat44f objectToWorld = objectToWorldAt(motions[static_cast<std::size_t>(grasp.objectIndex)], time, sampler.framesAt(time));
  Solid solid = makeSolid(model, objectToWorld);
  const SurfaceIndex object(device, solid.positions, solid.indices);

  anim::Pose base;
  anim::samplePose(solved, timeline, time, base);
  HandPoser poser(skeleton, actor, hand, skin, grasp.side, base);
  const std::array<Digit, kDigits> digits = digitsOf(skeleton, hand, skin.indices, grasp.side, program);
  // The preshape: the chosen digits open (every flexion 0); the others stay as keyed.
  for (int f = 0; f < kDigits; ++f)
    if (grasp.digits[static_cast<std::size_t>(f)])
      for (int k = 0; k < 3; ++k) poser.setFlexion(static_cast<Finger>(f), k, 0);
  poser.update();

  GraspResult result;
  result.grasp = index;
  // Too big: the object's extent across the palm (along the wrist's flexion axis, x) beyond the
  // hand's span, thumb tip to little fingertip with the digits open and spread (the thumb and the
  // little finger at their first preshapes' extremes: kSpreadThumb, kSpreadPinky).
  {
    const double thumbWas = poser.abduction(Finger::Thumb), pinkyWas = poser.abduction(Finger::Pinky);
    poser.setAbduction(Finger::Thumb, kSpreadThumb);
    poser.setAbduction(Finger::Pinky, kSpreadPinky);
    poser.update();
    const int wrist = skeleton.jointOf({grasp.side, JointKind::Wrist, Finger::Index});
    const Mat44f& w = poser.frames()[static_cast<std::size_t>(wrist)];
    const Vec3f across = Vec3f(w[0][0], w[0][1], w[0][2]).normalized();
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (const Vec3f& p : solid.positions) lo = std::min(lo, p ^ across), hi = std::max(hi, p ^ across);
    result.width = hi - lo;
    const int thumbTip = skeleton.tipOf(grasp.side, Finger::Thumb), pinkyTip = skeleton.tipOf(grasp.side, Finger::Pinky);
    result.span = thumbTip >= 0 && pinkyTip >= 0 ? (jointPosition(poser.frames(), thumbTip) - jointPosition(poser.frames(), pinkyTip)).length() : 0;
    poser.setAbduction(Finger::Thumb, thumbWas);
    poser.setAbduction(Finger::Pinky, pinkyWas);
    poser.update();
    if (result.width > result.span) {
      diagnostics.error(grasp.objectLoc, static_cast<int>(grasp.object.size()),
                        "GRASP: " + grasp.object + " is too big for the " + side + " hand: " + millimetres(result.width) +
                            " across the palm, more than the hand's span of " + millimetres(result.span) + " (thumb tip to little fingertip, open)");
      return std::nullopt;
    }
  }

  // POWER: the palm to the object before the digits close (approachToContact).
  if (grasp.type == script::GraspType::Power) {
    if (const std::optional<Approach> a = approachToContact(program, grasp, solved, skeleton, actor, hands, objects, poser, object)) {
      result.reach = a->reach;
      result.arm = a->arm;
      result.approach = a->travel;
    }
  }
  // The quality of the grasp as posed (app::GraspReport's measure: the contacts of the whole skin,
  // one per part, and the Ferrari-Canny epsilon), for the choice of the thumb's preshape.
  const HandParts parts = handParts(skeleton, grasp.side, hand.rest);
  const WrenchReference reference = objectReference(solid.positions, solid.indices);
  auto quality = [&]() {
    const std::vector<HandContact> contacts = handContacts(object, poser.positions(), parts);
    return graspQuality(graspContacts(contacts), reference);
  };

  // Each chosen digit closes in kClosingOrder, from the first of its abductions (the preshape)
  // from which it touches without pressing on a digit closed before it; when none does both, the
  // first from which it touches; when none touches, the first, for the error.
  std::vector<std::array<Vec3d, 4>> closedBones;  // the digits closed so far: knuckles 1, 2, 3, tip
  auto bones = [&](Finger finger) {
    std::array<Vec3d, 4> b;
    for (int k = 0; k < 4; ++k) {
      const int joint = k < 3 ? skeleton.jointOf(knuckle(grasp.side, finger, k)) : skeleton.tipOf(grasp.side, finger);
      const Vec3f p = jointPosition(poser.frames(), joint);
      b[static_cast<std::size_t>(k)] = Vec3d(p.x, p.y, p.z);
    }
    return b;
  };
  auto clearance = [&](const std::array<Vec3d, 4>& b) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const std::array<Vec3d, 4>& other : closedBones)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) nearest = std::min(nearest, segmentDistance(b[i], b[i + 1], other[j], other[j + 1]));
    return nearest;
  };
  for (Finger finger : kClosingOrder) {
    const int f = static_cast<int>(finger);
    if (!grasp.digits[static_cast<std::size_t>(f)]) continue;
    const Digit& digit = digits[static_cast<std::size_t>(f)];
    DigitCloser closer(poser, object, digit, device, result.evaluations);
    std::span<const double> abductions = kMiddleAbductions;
    if (finger == Finger::Thumb) abductions = grasp.type == script::GraspType::Power ? std::span<const double>(kPowerThumbAbductions) : std::span<const double>(kPinchThumbAbductions);
    if (finger == Finger::Index) abductions = kIndexAbductions;
    if (finger == Finger::Ring || finger == Finger::Pinky) abductions = kOuterAbductions;
    // POWER's thumb: every pivot and abduction is tried and the one whose closed grasp has the
    // best epsilon kept (the first of equals): the thumb that opposes the fingers across the
    // object. Every other digit: the first preshape that touches clear of the others.
    const bool opposing = finger == Finger::Thumb && grasp.type == script::GraspType::Power;
    const std::span<const double> pivots = opposing ? std::span<const double>(kPowerThumbPivots) : std::span<const double>();
    const double keyedPivot = poser.pivot(finger);
    struct Attempt {
      double pivot = 0, abduction = 0;
      std::pair<DigitCloser::Angles, DigitCloser::Gaps> closed;
      double epsilon = 0;
    };
    std::optional<Attempt> first, firstTouching, chosen;
    for (std::size_t pi = 0; pi < std::max<std::size_t>(pivots.size(), 1); ++pi) {
      const double pivot = pivots.empty() ? keyedPivot : pivots[pi];
      poser.setPivot(finger, pivot);
      bool done = false;
      for (double a : abductions) {
        poser.setAbduction(finger, a);
        Attempt attempt{pivot, a, closer.close({0, 0, 0}), 0};
        if (!first) first = attempt;
        const double nearest = *std::min_element(attempt.closed.second.begin(), attempt.closed.second.end());
        if (nearest > kGraspContactGap || nearest < -kGraspContactGap) continue;
        if (!firstTouching) firstTouching = attempt;
        for (int k = 0; k < 3; ++k) poser.setFlexion(digit.finger, k, attempt.closed.first[static_cast<std::size_t>(k)]);
        poser.update();
        if (clearance(bones(finger)) < kDigitClearance) continue;
        if (!opposing) {
          chosen = attempt, done = true;
          break;
        }
        attempt.epsilon = quality().epsilon;
        if (!chosen || attempt.epsilon > chosen->epsilon) chosen = attempt;
      }
      if (done) break;
    }
    if (!chosen) chosen = firstTouching ? firstTouching : first;
    poser.setPivot(finger, chosen->pivot);
    poser.setAbduction(finger, chosen->abduction);
    const std::pair<DigitCloser::Angles, DigitCloser::Gaps> closed = chosen->closed;
    for (int k = 0; k < 3; ++k) poser.setFlexion(digit.finger, k, closed.first[static_cast<std::size_t>(k)]);
    DigitGrasp d;
    d.finger = digit.finger;
    d.abduction = chosen->abduction;
    if (opposing) d.pivot = chosen->pivot;
    d.flexion = closed.first;
    d.gap = closed.second;
    for (std::size_t k = 0; k < 3; ++k) d.touches[k] = d.gap[k] <= kGraspContactGap;
    d.closest = *std::min_element(d.gap.begin(), d.gap.end());
    if (d.closest < -kGraspContactGap) {
      diagnostics.error(grasp.loc, 5, "GRASP: the " + side + " " + fingerName(digit.finger) + " lies " + millimetres(-d.closest) + " inside " + grasp.object +
                                          " from every preshape, open (hold the hand back with REACH's STANDOFF, or leave the digit out with DIGITS)");
      return std::nullopt;
    }
    if (d.closest > kGraspContactGap) {
      diagnostics.error(grasp.loc, 5, "GRASP: the " + side + " " + fingerName(digit.finger) + " never touches " + grasp.object +
                                          ": closed to its limits it stays " + millimetres(d.closest) + " from it (bring the hand nearer with REACH, or leave the digit out with DIGITS)");
      return std::nullopt;
    }
    result.digits.push_back(d);
    poser.update();
    closedBones.push_back(bones(finger));
  }
  std::sort(result.digits.begin(), result.digits.end(), [](const DigitGrasp& a, const DigitGrasp& b) { return a.finger < b.finger; });

  // The whole skin at the end, for the report: its deepest point inside the object (its facets
  // when the skin has them, else its vertices).
  poser.update();
  if (!skin.indices.empty()) {
    const SurfaceIndex whole(device, std::vector<Vec3f>(poser.positions().begin(), poser.positions().end()),
                             std::vector<std::uint32_t>(skin.indices.begin(), skin.indices.end()));
    result.deepest = surfaceInside(whole, object).depth;
  } else {
    for (std::uint32_t v = 0; v < hand.binding->vertexCount(); ++v) result.deepest = std::max(result.deepest, -signedDistance(object, poser.vertex(v)));
  }

  // The carrier: BY's joint; otherwise of the digits with the most touching phalanges (ties: index,
  // middle, ring, pinky, then the thumb) the joint of its nearest-the-palm touching phalanx.
  if (grasp.carrier) {
    result.carrier = *grasp.carrier;
  } else {
    int bestCount = -1;
    for (Finger f : {Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky, Finger::Thumb}) {
      for (const DigitGrasp& d : result.digits) {
        if (d.finger != f) continue;
        const int count = static_cast<int>(std::count(d.touches.begin(), d.touches.end(), true));
        if (count <= bestCount) continue;
        bestCount = count;
        const int first = static_cast<int>(std::find(d.touches.begin(), d.touches.end(), true) - d.touches.begin());
        result.carrier = knuckle(grasp.side, f, std::min(first, 2));
      }
    }
  }
  return result;
}

}  // namespace

GraspSolution solveGrasps(const script::Program& program, const skeleton::Skeleton& skeleton, const Mat44f& actor,
                          const HandSurface (&hands)[2], const GraspSkin (&skins)[2], std::span<const mesh::Model> objects,
                          mesh::EmbreeDevice& device, script::Diagnostics& diagnostics) {
  GraspSolution solution;
  if (program.grasps.empty()) return solution;
  script::Program solved = program;  // each GRASP sees the keys and holds of those before it
  for (std::size_t i = 0; i < program.grasps.size(); ++i) {
    const script::GraspSolve& grasp = program.grasps[i];
    std::optional<script::AttachmentDecl> hold;
    if (grasp.holdUntil && grasp.objectIndex >= 0) {
      const anim::Timeline timeline(solved);
      hold = script::AttachmentDecl{grasp.object, grasp.objectIndex, {}, timeline.keyTime(grasp.key), timeline.keyTime(*grasp.holdUntil), grasp.loc};
      for (const script::AttachmentDecl& other : solved.attachments) {
        if (other.objectIndex != grasp.objectIndex || other.stop <= hold->start || other.start >= hold->stop) continue;
        diagnostics.error(grasp.loc, 5, "GRASP: " + grasp.object + " is held from " + number(hold->start) + " s to " + number(hold->stop) +
                                            " s, which overlaps its OBJECTS interval from " + number(other.start) + " s to " + number(other.stop) + " s (line " +
                                            std::to_string(other.loc.line) + ")");
        hold.reset();
        break;
      }
      if (!hold) continue;
    }
    const std::optional<GraspResult> result = solveGrasp(program, i, solved, skeleton, actor, hands, skins, objects, device, diagnostics);
    if (!result) continue;
    const std::size_t first = solution.keys.size();
    // Abductions and the thumb's pivot, rarely keyed by scripts: a track without a key before the
    // grasp also gets its rest value at the key before, so the preshape turns in on the approach.
    const int before = program.keyBefore(grasp.key);
    auto keyPreshape = [&](int track, double value) {
      const std::vector<script::ScalarKey>& keys = program.tracks[static_cast<std::size_t>(track)].keys;
      if (before >= 0 && std::none_of(keys.begin(), keys.end(), [&](const script::ScalarKey& key) { return key.key < grasp.key; }))
        solution.keys.push_back(SolvedKey{i, track, before, program.tracks[static_cast<std::size_t>(track)].restValue, grasp.loc});
      for (int k : {grasp.key, grasp.holdUntil.value_or(-1)}) if (k >= 0) solution.keys.push_back(SolvedKey{i, track, k, value, grasp.loc});
    };
    for (const DigitGrasp& d : result->digits) {
      const script::JointSettings& k1 = program.joint(knuckle(grasp.side, d.finger, 0));
      if (k1.tracks[static_cast<int>(Dof::Abduction)] >= 0) keyPreshape(k1.tracks[static_cast<int>(Dof::Abduction)], d.abduction);
      if (d.pivot && k1.tracks[static_cast<int>(Dof::Pivot)] >= 0) keyPreshape(k1.tracks[static_cast<int>(Dof::Pivot)], *d.pivot);
    }
    for (int k : {grasp.key, grasp.holdUntil.value_or(-1)}) {
      if (k < 0) continue;
      for (const DigitGrasp& d : result->digits) {
        for (int j = 0; j < 3; ++j) {
          const int track = program.joint(knuckle(grasp.side, d.finger, j)).tracks[static_cast<int>(Dof::Flexion)];
          if (track >= 0) solution.keys.push_back(SolvedKey{i, track, k, d.flexion[static_cast<std::size_t>(j)], grasp.loc});
        }
      }
    }
    // The approach to contact: the arm's angles at the REACH's keys, but for those a later command
    // keeps (ReachSolve::kept: that command wins, as over the REACH itself).
    if (result->reach) {
      const script::ReachSolve& reach = program.reaches[*result->reach];
      for (int k : {reach.key, reach.holdUntil.value_or(-1)}) {
        if (k < 0) continue;
        for (std::size_t a = 0; a < script::kReachAngles.size(); ++a) {
          const bool kept = std::any_of(reach.kept.begin(), reach.kept.end(), [&](const script::ReachSolve::KeptKey& kk) { return static_cast<std::size_t>(kk.angle) == a && kk.key == k; });
          if (kept) continue;
          const script::ReachAngle& angle = script::kReachAngles[a];
          const int track = program.joint({grasp.side, angle.joint, Finger::Index}).tracks[static_cast<int>(angle.dof)];
          if (track >= 0) solution.keys.push_back(SolvedKey{i, track, k, result->arm[a], grasp.loc});
        }
      }
    }
    applySolvedKeys(std::span<const SolvedKey>(solution.keys).subspan(first), solved);
    if (hold) {
      hold->joint = result->carrier;
      solved.attachments.push_back(*hold);
      solution.holds.push_back(*hold);
    }
    solution.grasps.push_back(*result);
  }
  return solution;
}

}  // namespace hf::grasp
