#include "grasp/autograsp.h"

#include "anim/pose.h"
#include "anim/timeline.h"
#include "grasp/attachment.h"
#include "grasp/grasp_contacts.h"
#include "grasp/grasp_quality.h"
#include "grasp/hand_poser.h"
#include "grasp/intersection.h"
#include "grasp/message_text.h"
#include "grasp/object_axis.h"
#include "grasp/obstacles.h"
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

// Metres: a vertex farther than this from the surface is "far" (no inside test): the closing looks
// at the skin every kGraspStep, which moves no vertex by more than 2 mm.
constexpr float kNearSurface = 0.01f;
constexpr int kMaxHalvings = 30;
constexpr int kMaxSteps = 2000;
// The approach to contact's re-solves of the arm (each moves the hand by the skin's gap to the
// object: a face meeting the object head on is met in one or two).
constexpr int kApproachSteps = 12;
// A long object is wrapped round when its axis is this far across the palm's normal (|cos| below
// it: 45 degrees or more), the hand turned to within kWrapTolerance degrees of the asked direction.
constexpr float kWrapAcross = 0.7071f;
constexpr double kWrapTolerance = 20.0;
// The fingers' closing ratios round a long object: the first knuckle leads and the others follow at
// half and a third until it stops, then the second leads, so that the finger curls round the object
// from its base (with kFingerRatios' coupling the tip meets the near side of a cylinder first and
// the finger stopped there, a quarter of the way round, while the hand was slid on toward its
// fingertips). With the landmark on the approach line (approachToContact) {1, 0.1, 0.05}, these and
// kFingerRatios give the matrix's cylinders and glass the same epsilon within 0.001; these keep the
// finger's curl from its base.
constexpr std::array<double, 3> kWrapFingerRatios = {1.0, 0.5, 0.35};
// The thumb's abductions (degrees) tried on a wrap's approach besides its rest (0): toward the
// palm's side and away from it (epsilon at 0 and at -45: the 4 cm cylinder's -0.02 and +0.11, the
// glass's +0.02 and +0.06, the 2 cm cylinder's -0.08 and +0.16; +45 ties with -45 on all three).
constexpr double kWrapApproachThumbs[] = {-45, 45};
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
// Metres: the other objects the digits stop on are those within this of the grasped object's bounds
// (a hand's length: nothing farther can come under a closing digit).
constexpr float kObstacleReach = 0.2f;

const char* sideName(script::Side s) { return script::kSideNames[static_cast<int>(s)].data(); }
std::string fingerName(Finger f) { return std::string(script::kFingerNames[static_cast<int>(f)]); }

// A point's signed distance to the object's surface (negative inside), clamped to
// [-kNearSurface, kNearSurface]: outside the object's bounds no inside test is needed.
double signedDistance(const SurfaceIndex& object, const Vec3f& p) {
  const double d = std::min(static_cast<double>(object.closest(p, kNearSurface).distance), static_cast<double>(kNearSurface));
  return object.bounds().intersects(p) && object.inside(p) ? -d : d;
}

// The smallest signed distance of `points` to the obstacles whose bounds come near `box` (the
// points' bounds), or kNearSurface when none does.
double obstacleGap(std::span<const SurfaceIndex* const> obstacles, std::span<const Vec3f> points, Imath::Box3f box) {
  double lowest = kNearSurface;
  box.min -= Vec3f(kNearSurface), box.max += Vec3f(kNearSurface);
  for (const SurfaceIndex* obstacle : obstacles)
    if (obstacle->bounds().intersects(box))
      for (const Vec3f& p : points) lowest = std::min(lowest, signedDistance(*obstacle, p));
  return lowest;
}

class DigitCloser {
 public:
  DigitCloser(HandPoser& hand, const SurfaceIndex& object, std::span<const SurfaceIndex* const> obstacles, const Digit& digit,
              mesh::EmbreeDevice& device, int& evaluations)
      : hand_(hand), object_(object), obstacles_(obstacles), digit_(digit), evaluations_(evaluations) {
    for (std::size_t k = 0; k < 3; ++k) {
      if (digit.surfaceIndices[k].empty()) continue;
      std::vector<Vec3f> positions(digit.surface[k].size());
      for (std::size_t i = 0; i < positions.size(); ++i) positions[i] = hand.vertex(digit.surface[k][i]);
      surfaces_[k] = std::make_unique<SurfaceIndex>(device, std::move(positions), digit.surfaceIndices[k], true);
    }
  }

  using Angles = std::array<double, 3>;
  using Gaps = std::array<double, 3>;

  // Per phalanx, its skin's smallest signed distance to the object, or (`scene`) to the object and
  // the obstacles, whichever is nearer: a phalanx stops on either, only the object gives contacts.
  Gaps gaps(const Angles& q, bool scene = true) {
    for (int k = 0; k < 3; ++k) hand_.setFlexion(digit_.finger, k, q[k]);
    hand_.update();
    ++evaluations_;
    Gaps g{};
    for (int k = 0; k < 3; ++k) {
      const std::vector<std::uint32_t>& vertices = digit_.phalanx[k];
      points_.resize(vertices.size());
      distances_.resize(vertices.size());
      double lowest = kNearSurface;
      Imath::Box3f box;
      for (std::size_t i = 0; i < vertices.size(); ++i) {
        points_[i] = hand_.vertex(vertices[i]);
        box.extendBy(points_[i]);
        distances_[i] = signedDistance(object_, points_[i]);
        lowest = std::min(lowest, distances_[i]);
      }
      if (scene) lowest = std::min(lowest, obstacleGap(obstacles_, points_, box));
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
      // The fastest joint still closing steps kGraspStep (once a phalanx stops, the joints beyond it
      // close at their own ratios to one another, as fast as the lead did).
      double lead = 0;
      for (int k = 0; k < 3; ++k)
        if (moving[k]) lead = std::max(lead, digit_.ratio[k]);
      Angles next = q;
      for (int k = 0; k < 3; ++k)
        if (moving[k]) next[k] = std::min(q[k] + digit_.ratio[k] / lead * kGraspStep, digit_.limit[k]);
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
  std::span<const SurfaceIndex* const> obstacles_;
  const Digit& digit_;
  int& evaluations_;
  std::vector<Vec3f> points_;      // scratch: the phalanx's deformed vertices
  std::vector<double> distances_;  // and their signed distances
  std::array<std::unique_ptr<SurfaceIndex>, 3> surfaces_;  // per phalanx: Digit::surface, refitted
  std::vector<Vec3f> facetPoints_;                         // scratch: their deformed positions
};

Vec3f jointPosition(std::span<const Mat44f> frames, int joint) { return frames[static_cast<std::size_t>(joint)].translation(); }

// The smallest signed distance of the whole skin's vertices to the object and the obstacles
// (clamped as signedDistance clamps it), the hand as posed.
double skinGap(const HandPoser& poser, const SurfaceIndex& object, std::span<const SurfaceIndex* const> obstacles) {
  double lowest = kNearSurface;
  Imath::Box3f box;
  for (const Vec3f& p : poser.positions()) lowest = std::min(lowest, signedDistance(object, p)), box.extendBy(p);
  return std::min(lowest, obstacleGap(obstacles, poser.positions(), box));
}

// GRASP POWER's approach to contact (GraspIt!'s): the REACH that placed the hand at the keyframe
// (the last on the side at that key) is solved again with a smaller standoff, the hand moving along
// its approach with the landmark on the approach line, until the first part of the open hand's skin
// is within kGraspTargetGap of the object or of an obstacle, the rest of the scene near it
// (conservative advancement: the hand moves by the skin's
// smallest distance to the object less the target gap, which no point of it can cross, then again
// from where it is; a hand already inside moves back the same way). For a long object (`axis`,
// object_axis.h) across the approach, the hand is first turned about the approach so that its fingers
// run round the axis and the thumb closes across it (a glass, a handle taken from the side): of the
// two ways round, the one nearer the previous key's pose. Leaves `poser` at the pose found; returns
// the REACH's index and its new angles, or nullopt when no REACH placed the hand at the keyframe or
// none of the re-solves met the REACH's tolerances.
struct Approach {
  std::size_t reach = 0;
  std::array<double, 7> arm{};  // degrees, kReachAngles order
  double travel = 0;            // metres moved along the approach (negative: backed off)
  double gap = 0;               // metres: the skin's smallest distance to the object at the end
  std::optional<Vec3f> fingers; // unit: the fingers' direction the hand was turned to (a long object)
};
std::optional<Approach> approachToContact(const script::Program& program, const script::GraspSolve& grasp, const script::Program& solved,
                                          const skeleton::Skeleton& skeleton, const Mat44f& actor, const HandSurface (&hands)[2],
                                          std::span<const mesh::Model> objects, HandPoser& poser, const SurfaceIndex& object,
                                          std::span<const SurfaceIndex* const> obstacles, const std::optional<Vec3f>& axis, double approachThumb) {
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
  double standoff = program.reaches[*reach].standoff;
  bool moved = false;
  const int wrist = skeleton.jointOf({grasp.side, JointKind::Wrist, Finger::Index});
  const Mat44f& w = poser.frames()[static_cast<std::size_t>(wrist)];
  const Vec3f palm = Vec3f(w[2][0], w[2][1], w[2][2]).normalized();
  if (axis && std::abs(*axis ^ palm) < kWrapAcross) {
    const Vec3f round = (*axis % palm).normalized();
    // The landmark stays on the approach line through the object's centre (the REACH's own target),
    // so the object lies against the fingers' first phalanges with the thenar beside it and the
    // thumb free to close round its other side. (Sliding the hand on toward its fingertips, the
    // middle finger's first knuckle a finger's flesh beyond that line, put the object against the
    // fingers' bases: the thumb's metacarpal then lay along its near side and the fingers reached
    // only its near half, epsilon -0.02 on the 4 cm cylinder and -0.04 on the glass against +0.11
    // and +0.06 without the slide; the 2 cm cylinder +0.05 against +0.16.)
    // Of the two ways round, the one nearer the previous key's pose.
    std::optional<ReachResult> turned;
    for (const Vec3f& fingers : {round, -round}) {
      const ReachRedo redo{standoff, a.arm, fingers};
      const std::optional<ReachResult> r = resolveReachAt(program, *reach, solved, skeleton, actor, hands, objects, redo);
      if (r && r->fingersAngle <= kWrapTolerance && (!turned || r->poseDistance < turned->poseDistance)) turned = r, a.fingers = fingers;
    }
    if (turned) poser.setArm(a.arm = turned->angles), moved = true;
    // The thumb held where the caller asks while the hand comes on (it closes from its own
    // preshapes after): whether the palm or the thenar meets the object first is the thumb's.
    if (turned) poser.setAbduction(Finger::Thumb, approachThumb);
    poser.update();
  }
  a.gap = skinGap(poser, object, obstacles);
  for (int step = 0; step < kApproachSteps && std::abs(a.gap - kGraspTargetGap) > kGraspStopTolerance; ++step) {
    const double next = standoff - (a.gap - kGraspTargetGap);
    const std::optional<ReachResult> r = resolveReachAt(program, *reach, solved, skeleton, actor, hands, objects, ReachRedo{next, a.arm, a.fingers});
    if (!r) break;
    poser.setArm(r->angles);
    poser.update();
    const double gap = skinGap(poser, object, obstacles);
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
                                      const HandParts& parts, script::Diagnostics& diagnostics, double approachThumb = 0) {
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
  // The rest of the scene the digits close among (obstacles.h): a table under an apple.
  const Obstacles scene = sceneObstacles(program, objects, motions, skeleton, sampler.framesAt(time), time, grasp.objectIndex, grasp.side,
                                         object.bounds(), kObstacleReach, device);
  const std::span<const SurfaceIndex* const> obstacles = scene.surfaces;

  anim::Pose base;
  anim::samplePose(solved, timeline, time, base);
  HandPoser poser(skeleton, actor, hand, skin, grasp.side, base);
  std::array<Digit, kDigits> digits = digitsOf(skeleton, hand, skin.indices, grasp.side, program);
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
    const std::optional<Vec3f> axis = longAxis(solid.positions, solid.indices);
    if (const std::optional<Approach> a = approachToContact(program, grasp, solved, skeleton, actor, hands, objects, poser, object, obstacles, axis, approachThumb)) {
      result.reach = a->reach;
      result.arm = a->arm;
      result.approach = a->travel;
      result.fingers = a->fingers;
      // Wrapped round a long object, the fingers close from their base (kWrapFingerRatios).
      if (a->fingers)
        for (Digit& digit : digits)
          if (digit.finger != Finger::Thumb) digit.ratio = kWrapFingerRatios;
    }
  }
  // The quality of the grasp as posed (app::GraspReport's measure: the contacts of the whole skin,
  // one per part, and the Ferrari-Canny epsilon), for the choice of the thumb's preshape.
  const WrenchReference reference = objectReference(solid.positions, solid.indices);
  auto quality = [&]() {
    const std::vector<HandContact> contacts = handContacts(object, poser.positions(), parts, skin.indices);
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
    DigitCloser closer(poser, object, obstacles, digit, device, result.evaluations);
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
      std::pair<DigitCloser::Angles, DigitCloser::Gaps> closed;  // the angles; the object's gaps
      DigitCloser::Gaps sceneGaps{};                              // the gaps it stopped on (obstacles too)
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
        // Where it stopped, against the object alone: whether it touches the object, and its gaps.
        attempt.sceneGaps = attempt.closed.second;
        attempt.closed.second = closer.gaps(attempt.closed.first, false);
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
    const double onScene = *std::min_element(chosen->sceneGaps.begin(), chosen->sceneGaps.end());
    if (d.closest > kGraspContactGap && onScene <= kGraspContactGap) {
      // Stopped by the rest of the scene before it reached the object: it rests there, as a hand's
      // finger rests on the table beside what it holds (the grasp's quality says whether it holds).
      std::size_t nearest = 0;
      double nearestGap = std::numeric_limits<double>::infinity();
      for (std::size_t o = 0; o < obstacles.size(); ++o)
        for (int k = 0; k < 3; ++k)
          for (std::uint32_t v : digit.phalanx[static_cast<std::size_t>(k)])
            if (const double g = signedDistance(*obstacles[o], poser.vertex(v)); g < nearestGap) nearestGap = g, nearest = o;
      diagnostics.warning(grasp.loc, 5, "GRASP: the " + side + " " + fingerName(digit.finger) + " rests on " + scene.names[nearest] + ", " +
                                            (d.closest >= kNearSurface ? "more than " : "") + millimetres(d.closest) + " from " + grasp.object +
                                            ", before it touches it");
    } else if (d.closest > kGraspContactGap) {
      diagnostics.error(grasp.loc, 5, "GRASP: the " + side + " " + fingerName(digit.finger) + " never touches " + grasp.object +
                                          ": closed to its limits it stays " + millimetres(d.closest) + " from it (bring the hand nearer with REACH, or leave the digit out with DIGITS)");
      return std::nullopt;
    }
    result.digits.push_back(d);
    poser.update();
    closedBones.push_back(bones(finger));
  }
  std::sort(result.digits.begin(), result.digits.end(), [](const DigitGrasp& a, const DigitGrasp& b) { return a.finger < b.finger; });
  poser.update();
  result.epsilon = quality().epsilon;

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
  std::optional<HandParts> parts[2];
  const HandParts noParts;  // a side without a hand: solveGrasp reports it before looking at parts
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
    // The hand's parts (its vertices' nearest segments at rest), found once per side.
    std::optional<HandParts>& sideParts = parts[static_cast<int>(grasp.side)];
    if (!sideParts && hands[static_cast<int>(grasp.side)].binding) sideParts = handParts(skeleton, grasp.side, hands[static_cast<int>(grasp.side)].rest);
    const HandParts& graspParts = sideParts ? *sideParts : noParts;
    std::optional<GraspResult> result = solveGrasp(program, i, solved, skeleton, actor, hands, skins, objects, device, graspParts, diagnostics);
    // Wrapped round a long object, the thumb's place on the approach decides whether the palm or
    // the thenar meets it first: of kWrapApproachThumbs, the closing of best epsilon (the first of
    // equals); the others' errors, were there any, are not this GRASP's (its first closing stood).
    if (result && result->fingers) {
      for (double thumb : kWrapApproachThumbs) {
        script::Diagnostics quiet;
        std::optional<GraspResult> other = solveGrasp(program, i, solved, skeleton, actor, hands, skins, objects, device, graspParts, quiet, thumb);
        if (other && other->fingers && other->epsilon > result->epsilon) result = std::move(other);
      }
    }
    if (!result) continue;
    const std::size_t first = solution.keys.size();
    // Abductions and the thumb's pivot, rarely keyed by scripts: a track without a key before the
    // grasp gets the preshape already at the key before (and its rest value at the key before that),
    // so the digit turns into its preshape on the way and only closes over the last stretch, along
    // the path the solve closed it on. (Turning and closing at once, from rest at the key before,
    // the thumb cut 5.3 mm through the glass's rim at 4.67 s in reach_grasp_glass.hf.)
    const int before = program.keyBefore(grasp.key);
    const int earlier = before >= 0 ? program.keyBefore(before) : -1;
    auto keyPreshape = [&](int track, double value) {
      const std::vector<script::ScalarKey>& keys = program.tracks[static_cast<std::size_t>(track)].keys;
      if (before >= 0 && std::none_of(keys.begin(), keys.end(), [&](const script::ScalarKey& key) { return key.key < grasp.key; })) {
        if (earlier >= 0) solution.keys.push_back(SolvedKey{i, track, earlier, program.tracks[static_cast<std::size_t>(track)].restValue, grasp.loc});
        solution.keys.push_back(SolvedKey{i, track, before, value, grasp.loc});
      }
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
    if (result->fingers) {
      ReachSolution later = resolveReachesAfter(program, solved, grasp.side, grasp.key, result->fingers, grasp.holdUntil.value_or(grasp.key), skeleton,
                                                actor, hands, objects, diagnostics);
      for (SolvedKey& key : later.keys) key.contact = i;
      applySolvedKeys(later.keys, solved);
      solution.keys.insert(solution.keys.end(), later.keys.begin(), later.keys.end());
      solution.reaches.insert(solution.reaches.end(), later.reaches.begin(), later.reaches.end());
    }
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
