#include "grasp/reach.h"

#include "anim/pose.h"
#include "anim/timeline.h"
#include "grasp/attachment.h"
#include "grasp/intersection.h"
#include "grasp/message_text.h"
#include "jld/jld.h"
#include "skeleton/forward_kinematics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>

namespace hf::grasp {

namespace {

constexpr std::size_t kAngles = script::kReachAngles.size();
using Angles = std::array<double, kAngles>;  // radians, kReachAngles order
using Residual = std::array<double, 9>;      // metres: the landmark's 3, the palm's 3, the fingers' 3 (weighted)

// How much a radian of the palm's turn counts against a metre of the landmark's distance in the
// solver's residual: 0.1 m, so that 5 degrees weigh as 8.7 mm (both bounds matter, neither swamps).
constexpr double kOrientationWeight = 0.1;
// The finite-difference step of the Jacobian (radians, 0.0057 degrees): the landmark a metre from
// the shoulder moves 0.1 mm, a thousand times the single-precision noise of its deformed position.
constexpr double kJacobianStep = 1e-4;
// The pull toward the previous key's pose while the solver converges (square metres of residual per
// square radian): small enough that the target is nearly met, then it is dropped (the polish).
constexpr double kPosePull = 1e-6;
constexpr int kMaxIterations = 200;
// Two solutions whose distances from the previous pose differ by less than this (radians, 0.01
// degrees) are the same one, reached from different starts.
constexpr double kSameSolution = 1.7e-4;
// Below this elbow flexion (degrees) an unreachable target is put down to the arm's length.
constexpr double kStraightElbow = 5.0;
constexpr int kPolishIterations = 60;

using text::millimetres;
using text::number;
using text::point;

Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }

// The landmark and the palm's normal for the seven angles, everything else as keyed at the keyframe.
class ArmModel {
 public:
  ArmModel(const skeleton::Skeleton& skeleton, const Mat44f& actor, const HandSurface& hand, std::uint32_t vertex, script::Side side,
           const anim::Pose& base)
      : skeleton_(skeleton), actor_(actor), hand_(hand), vertex_(vertex), side_(side), base_(base), pose_(base),
        frames_(skeleton.size()), vertical_(skeleton.size()), jldPose_(jld::allocatePose(*hand.binding, false)),
        wrist_(skeleton.jointOf({side, script::JointKind::Wrist, script::Finger::Index})) {
    if (wrist_ < 0) throw std::invalid_argument("solveReaches: the skeleton has no wrist on that side");
  }

  struct Evaluation {
    Vec3d landmark{0, 0, 0};
    Vec3d palm{0, 0, 0};     // unit: the wrist frame's z, the palm's side
    Vec3d fingers{0, 0, 0};  // unit: the wrist frame's y, toward the fingers
  };
  Evaluation at(const Angles& q) {
    pose_ = base_;
    for (std::size_t a = 0; a < kAngles; ++a) {
      const script::ReachAngle& angle = script::kReachAngles[a];
      anim::angle(pose_[script::JointRef{side_, angle.joint, script::Finger::Index}], angle.dof) = static_cast<float>(q[a]);
    }
    skeleton::LocalToWorldJob fk{&skeleton_, &pose_, actor_, frames_, vertical_};
    if (!fk.Run()) throw std::logic_error("solveReaches: forward kinematics refused its inputs");
    jld::JldPoseJob job{&skeleton_, hand_.binding, &pose_, frames_, vertical_, &jldPose_};
    if (!job.Run()) throw std::logic_error("solveReaches: the JLD pose job refused its inputs");
    Evaluation e;
    e.landmark = toDouble(jld::deformVertex(*hand_.binding, jldPose_, vertex_, hand_.rest[vertex_]));
    const Mat44f& wrist = frames_[static_cast<std::size_t>(wrist_)];
    e.palm = Vec3d(wrist[2][0], wrist[2][1], wrist[2][2]).normalized();
    e.fingers = Vec3d(wrist[1][0], wrist[1][1], wrist[1][2]).normalized();
    return e;
  }

 private:
  const skeleton::Skeleton& skeleton_;
  Mat44f actor_;
  const HandSurface& hand_;
  std::uint32_t vertex_;
  script::Side side_;
  anim::Pose base_, pose_;
  std::vector<Mat44f> frames_;
  std::vector<float> vertical_;
  jld::JldPose jldPose_;
  int wrist_;
};

// The problem: the residual r(q) = (landmark - target, w (palm - approach), w (fingers - asked)),
// bounds, locked angles.
struct ReachProblem {
  ArmModel* arm = nullptr;
  Vec3d target{0, 0, 0};
  std::optional<Vec3d> approach;  // unit
  // Unit, across the approach: where the fingers are asked to point (the hand's turn about the
  // approach, GRASP's wrap). A guide, as the pull to the previous pose is: the polish drops it.
  std::optional<Vec3d> fingers;
  Angles lower{}, upper{};        // radians
  std::array<bool, kAngles> locked{};
  Angles reference{};             // the previous key's pose

  std::size_t residualSize() const { return 3 + (approach ? 3 : 0) + (fingers ? 3 : 0); }
  Residual residual(const Angles& q) const {
    const ArmModel::Evaluation e = arm->at(q);
    Residual r{};
    const Vec3d d = e.landmark - target;
    r[0] = d.x, r[1] = d.y, r[2] = d.z;
    std::size_t n = 3;
    if (approach) {
      const Vec3d o = (e.palm - *approach) * kOrientationWeight;
      r[n] = o.x, r[n + 1] = o.y, r[n + 2] = o.z;
      n += 3;
    }
    if (fingers) {
      const Vec3d o = (e.fingers - *fingers) * kOrientationWeight;
      r[n] = o.x, r[n + 1] = o.y, r[n + 2] = o.z;
    }
    return r;
  }
};

double squaredNorm(const Residual& r, std::size_t n) {
  double s = 0;
  for (std::size_t i = 0; i < n; ++i) s += r[i] * r[i];
  return s;
}

double poseDistance2(const Angles& a, const Angles& b) {
  double s = 0;
  for (std::size_t i = 0; i < kAngles; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return s;
}

using Matrix = std::array<std::array<double, kAngles>, kAngles>;

// Solves the n x n system A x = b in place by Gaussian elimination with partial pivoting; false
// when A is singular (a pivot under 1e-300).
bool solveLinear(Matrix& A, Angles& b, std::size_t n) {
  for (std::size_t c = 0; c < n; ++c) {
    std::size_t pivot = c;
    for (std::size_t r = c + 1; r < n; ++r)
      if (std::abs(A[r][c]) > std::abs(A[pivot][c])) pivot = r;
    if (!(std::abs(A[pivot][c]) > 1e-300)) return false;
    std::swap(A[c], A[pivot]);
    std::swap(b[c], b[pivot]);
    for (std::size_t r = c + 1; r < n; ++r) {
      const double f = A[r][c] / A[c][c];
      for (std::size_t k = c; k < n; ++k) A[r][k] -= f * A[c][k];
      b[r] -= f * b[c];
    }
  }
  for (std::size_t c = n; c-- > 0;) {
    double s = b[c];
    for (std::size_t k = c + 1; k < n; ++k) s -= A[c][k] * b[k];
    b[c] = s / A[c][c];
  }
  return true;
}

struct Descent {
  Angles q{};
  double error2 = 0;  // |r|^2 at q
  int iterations = 0;
};

// Projected Levenberg-Marquardt on E(q) = |r(q)|^2 + pull |q - reference|^2 within the bounds: the
// Jacobian by forward differences of the true (deformed) landmark; angles at a bound whose gradient
// pushes them out, and the locked ones, are held; a step is clamped to the bounds and kept when it
// lowers E, else the damping grows. Deterministic: the same inputs take the same steps.
Descent descend(const ReachProblem& problem, Angles q, double pull, int maxIterations) {
  const std::size_t m = problem.residualSize();
  auto energy = [&](const Angles& x, Residual& r) {
    r = problem.residual(x);
    return squaredNorm(r, m) + pull * poseDistance2(x, problem.reference);
  };
  Residual r{};
  double e = energy(q, r);
  double lambda = 1e-3;
  Descent d;
  for (d.iterations = 0; d.iterations < maxIterations; ++d.iterations) {
    if (squaredNorm(r, m) < 1e-16 && pull == 0) break;  // 0.01 micrometre: nothing more to gain
    // J: m x 7, by forward differences (a locked angle's column stays 0), stepping away from an
    // upper bound.
    std::array<std::array<double, kAngles>, std::tuple_size_v<Residual>> J{};
    for (std::size_t j = 0; j < kAngles; ++j) {
      if (problem.locked[j]) continue;
      Angles x = q;
      const double h = x[j] + kJacobianStep > problem.upper[j] ? -kJacobianStep : kJacobianStep;
      x[j] += h;
      const Residual rj = problem.residual(x);
      for (std::size_t i = 0; i < m; ++i) J[i][j] = (rj[i] - r[i]) / h;
    }
    // The gradient (halved) g = J^T r + pull (q - reference), and the free angles.
    Angles g{};
    std::array<std::size_t, kAngles> free{};
    std::size_t n = 0;
    for (std::size_t j = 0; j < kAngles; ++j) {
      double s = pull * (q[j] - problem.reference[j]);
      for (std::size_t i = 0; i < m; ++i) s += J[i][j] * r[i];
      g[j] = s;
      const bool atLower = q[j] <= problem.lower[j] && s > 0;
      const bool atUpper = q[j] >= problem.upper[j] && s < 0;
      if (!problem.locked[j] && !atLower && !atUpper) free[n++] = j;
    }
    double gradient = 0;
    for (std::size_t k = 0; k < n; ++k) gradient = std::max(gradient, std::abs(g[free[k]]));
    if (n == 0 || gradient < 1e-15) break;
    bool improved = false;
    for (int attempt = 0; attempt < 40 && !improved; ++attempt) {
      // (J^T J + pull I + lambda (I + diag)) step = -g over the free angles.
      Matrix A{};
      Angles b{};
      for (std::size_t a = 0; a < n; ++a) {
        for (std::size_t c = 0; c < n; ++c) {
          double s = a == c ? pull : 0.0;
          for (std::size_t i = 0; i < m; ++i) s += J[i][free[a]] * J[i][free[c]];
          A[a][c] = s;
        }
        A[a][a] += lambda * (1.0 + A[a][a]);
        b[a] = -g[free[a]];
      }
      if (!solveLinear(A, b, n)) {
        lambda *= 10;
        continue;
      }
      Angles x = q;
      for (std::size_t a = 0; a < n; ++a) x[free[a]] = std::clamp(x[free[a]] + b[a], problem.lower[free[a]], problem.upper[free[a]]);
      Residual rx{};
      const double ex = energy(x, rx);
      if (ex < e) {
        improved = true;
        q = x, r = rx, e = ex;
        lambda = std::max(lambda / 3, 1e-12);
      } else {
        lambda *= 4;
      }
    }
    if (!improved) break;  // no step lowers E: a minimum (within the bounds)
  }
  d.q = q;
  d.error2 = squaredNorm(r, m);
  return d;
}

// The deterministic starts: the previous key's pose, then it with the elbow and shoulder bent as an
// arm reaching forward bends them: from a straight arm (the rest pose, say) the solver can stall at
// the singularity where bending the elbow moves the landmark by the angle's square only.
std::vector<Angles> startsFrom(const ReachProblem& problem) {
  std::vector<Angles> starts{problem.reference};
  const double deg = kPi / 180.0;
  const double shoulder[] = {-1, 45, 90}, elbow[] = {45, 90, 135};  // -1: the previous pose's
  for (double s : shoulder)
    for (double e : elbow) {
      Angles q = problem.reference;
      if (!problem.locked[0] && s >= 0) q[0] = s * deg;
      if (!problem.locked[3]) q[3] = e * deg;
      starts.push_back(q);
    }
  for (Angles& q : starts)
    for (std::size_t j = 0; j < kAngles; ++j) q[j] = std::clamp(q[j], problem.lower[j], problem.upper[j]);
  return starts;
}

const char* side(script::Side s) { return script::kSideNames[static_cast<int>(s)].data(); }

// The latest key below `key` of any of the side's REACH angles, or nullopt.
std::optional<int> previousKey(const script::Program& program, script::Side s, int key) {
  std::optional<int> previous;
  for (const script::ReachAngle& angle : script::kReachAngles) {
    const int track = program.joint({s, angle.joint, script::Finger::Index}).tracks[static_cast<int>(angle.dof)];
    if (track < 0) continue;
    for (const script::ScalarKey& k : program.tracks[static_cast<std::size_t>(track)].keys)
      if (k.key < key && (!previous || k.key > *previous)) previous = k.key;
  }
  return previous;
}

}  // namespace

std::optional<LineHit> firstHitAlong(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices, const Vec3f& through,
                                     const Vec3f& direction) {
  std::optional<LineHit> best;
  const Vec3d o = toDouble(through), d = toDouble(direction);
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    const Vec3d a = toDouble(positions[indices[t]]), b = toDouble(positions[indices[t + 1]]), c = toDouble(positions[indices[t + 2]]);
    // Moller-Trumbore on the whole line (any s).
    const Vec3d e1 = b - a, e2 = c - a, p = d % e2;
    const double det = e1 ^ p;
    if (std::abs(det) < 1e-18) continue;  // the line lies in the triangle's plane: it meets its neighbours
    const Vec3d tv = o - a;
    const double u = (tv ^ p) / det;
    if (u < 0 || u > 1) continue;
    const Vec3d qv = tv % e1;
    const double v = (d ^ qv) / det;
    if (v < 0 || u + v > 1) continue;
    const double s = (e2 ^ qv) / det;
    if (!best || s < best->s) {
      const Vec3d at = o + d * s;
      best = LineHit{Vec3f(static_cast<float>(at.x), static_cast<float>(at.y), static_cast<float>(at.z)), s, static_cast<long>(t / 3)};
    }
  }
  return best;
}

namespace {

// Long: one REACH from its words to its angles: the hand and landmark, the target (an object's
// surface along the approach), the bounds and locks, the starts, the choice, and each located error.
std::optional<ReachResult> solveReach(const script::Program& program, std::size_t index, const script::Program& solved, const skeleton::Skeleton& skeleton,
                                      const Mat44f& actor, const HandSurface (&hands)[2], std::span<const mesh::Model> objects,
                                      script::Diagnostics& diagnostics, const ReachRedo* redo, const std::optional<Vec3f>& fingers) {
  const script::ReachSolve& reach = program.reaches[index];
  const std::string sideName = side(reach.side);
  const HandSurface& hand = hands[static_cast<int>(reach.side)];
  if (!hand.binding) {
    diagnostics.error(reach.loc, 5, "REACH: there is no " + sideName + " hand (HAND " + sideName + " DEFAULT or a .glb file)");
    return std::nullopt;
  }
  const long vertex = hand.landmark ? hand.landmark(reach.landmark) : -1;
  if (vertex < 0 || static_cast<std::size_t>(vertex) >= hand.rest.size()) {
    diagnostics.error(reach.landmarkLoc, static_cast<int>(reach.landmark.size()),
                      "REACH: '" + reach.landmark + "' is no landmark of the " + sideName + " hand (`handfactory landmarks` lists them)");
    return std::nullopt;
  }
  const mesh::Model* object = nullptr;
  if (!reach.point) {
    if (reach.objectIndex < 0 || static_cast<std::size_t>(reach.objectIndex) >= objects.size()) return std::nullopt;  // the resolver said so
    object = &objects[static_cast<std::size_t>(reach.objectIndex)];
    if (object->meshes.empty()) return std::nullopt;  // it failed to load: already reported
  }

  // The scene at the keyframe with every key so far; the arm's pose at the previous key.
  const anim::Timeline timeline(solved);
  const double time = timeline.keyTime(reach.key);
  anim::Pose base;
  anim::samplePose(solved, timeline, time, base);
  const std::optional<int> previous = previousKey(solved, reach.side, reach.key);
  anim::Pose before;
  anim::samplePose(solved, timeline, previous ? timeline.keyTime(*previous) : time, before);

  ReachProblem problem;
  for (std::size_t j = 0; j < kAngles; ++j) {
    const script::ReachAngle& angle = script::kReachAngles[j];
    const script::JointRef joint{reach.side, angle.joint, script::Finger::Index};
    const double limit = radians(static_cast<float>(program.joint(joint).limits[static_cast<int>(angle.dof)]));
    problem.lower[j] = angle.joint == script::JointKind::Elbow && angle.dof == script::Dof::Flexion ? radians(static_cast<float>(kElbowMinimumFlexion)) : -limit;
    problem.upper[j] = limit;
    problem.reference[j] = std::clamp(static_cast<double>(anim::angle(before[joint], angle.dof)), problem.lower[j], problem.upper[j]);
    for (const script::ReachSolve::KeptKey& kept : reach.kept)
      if (static_cast<std::size_t>(kept.angle) == j && kept.key == reach.key) problem.locked[j] = true;
    if (problem.locked[j]) {
      // A later command's key at the keyframe: the angle stays at it (outside the bounds too).
      const double keyed = anim::angle(base[joint], angle.dof);
      problem.reference[j] = keyed;
      problem.lower[j] = std::min(problem.lower[j], keyed);
      problem.upper[j] = std::max(problem.upper[j], keyed);
    }
  }
  ArmModel arm(skeleton, actor, hand, static_cast<std::uint32_t>(vertex), reach.side, base);
  problem.arm = &arm;

  // The target: a point, or the object's surface met along the approach, held back by the standoff.
  ReachResult result;
  result.reach = index;
  result.vertex = static_cast<std::uint32_t>(vertex);
  std::string what;
  if (reach.point) {
    result.surfacePoint = *reach.point;
    if (reach.approach) problem.approach = toDouble(*reach.approach);
    what = point(*reach.point);
  } else {
    PoseSampler sampler(solved, timeline, skeleton, actor);
    const std::vector<ObjectMotion> motions = planObjectMotions(solved, sampler);
    const Mat44f objectToWorld = objectToWorldAt(motions[static_cast<std::size_t>(reach.objectIndex)], time, sampler.framesAt(time));
    const Solid solid = makeSolid(*object, objectToWorld);
    Vec3f aim;
    if (reach.facet) {
      const std::size_t facets = solid.indices.size() / 3;
      if (static_cast<std::size_t>(*reach.facet) >= facets) {
        diagnostics.error(reach.facetLoc, static_cast<int>(std::to_string(*reach.facet).size()),
                          "REACH: facet " + std::to_string(*reach.facet) + " is out of range (" + reach.object + " has " + std::to_string(facets) +
                              " facets, 0 to " + std::to_string(facets - 1) + ")");
        return std::nullopt;
      }
      const std::size_t f = static_cast<std::size_t>(*reach.facet);
      aim = (solid.positions[solid.indices[3 * f]] + solid.positions[solid.indices[3 * f + 1]] + solid.positions[solid.indices[3 * f + 2]]) / 3.0f;
      what = "facet " + std::to_string(f) + " of " + reach.object;
    } else {
      aim = solid.bounds.center();
      what = reach.object;
    }
    Vec3d approach;
    if (reach.approach) {
      approach = toDouble(*reach.approach);
    } else {
      // From the landmark where the previous key's pose puts it, toward the aimed point.
      const Vec3d from = arm.at(problem.reference).landmark;
      approach = toDouble(aim) - from;
      if (!(approach.length() > 1e-6)) {
        diagnostics.error(reach.targetLoc, reach.targetLength, "REACH: " + reach.landmark + " is already at the centre of " + what + ": give an APPROACH");
        return std::nullopt;
      }
      approach.normalize();
    }
    problem.approach = approach;
    const Vec3f direction(static_cast<float>(approach.x), static_cast<float>(approach.y), static_cast<float>(approach.z));
    const std::optional<LineHit> hit = firstHitAlong(solid.positions, solid.indices, aim, direction);
    if (!hit) {
      diagnostics.error(reach.targetLoc, reach.targetLength, "REACH: the line along the approach through the centre of " + what + " meets none of its surface");
      return std::nullopt;
    }
    if (reach.facet && hit->facet != *reach.facet) {
      diagnostics.error(reach.facetLoc, static_cast<int>(std::to_string(*reach.facet).size()),
                        "REACH: facet " + std::to_string(*reach.facet) + " of " + reach.object + " is hidden from the approach: facet " +
                            std::to_string(hit->facet) + " lies " + millimetres(-hit->s) + " before it along the line");
      return std::nullopt;
    }
    result.surfacePoint = hit->point;
    result.surfaceFacet = hit->facet;
  }
  // The fingers asked for, made to lie across the approach (a later REACH of a hold may face the
  // palm another way than the grasp did): what the palm's normal leaves free.
  if (fingers && problem.approach) {
    Vec3d across = toDouble(*fingers);
    across -= *problem.approach * (across ^ *problem.approach);
    if (across.length() > 1e-3) problem.fingers = across.normalized();
  }
  const double standoff = redo ? redo->standoff : reach.standoff;
  const Vec3d target = toDouble(result.surfacePoint) - (problem.approach ? *problem.approach * standoff : Vec3d(0, 0, 0));
  problem.target = target;
  result.target = Vec3f(static_cast<float>(target.x), static_cast<float>(target.y), static_cast<float>(target.z));
  if (problem.approach) result.approach = Vec3f(static_cast<float>(problem.approach->x), static_cast<float>(problem.approach->y), static_cast<float>(problem.approach->z));

  // Every start descends with the pull toward the previous pose, then is polished without it. The
  // result: of the starts that meet the bounds, the one nearest the previous pose (the first of
  // those within kSameSolution of it); when none does, the one nearest the target, for the error.
  auto measure = [&](const Angles& q, double& distance, double& palmAngle) {
    const ArmModel::Evaluation e = arm.at(q);
    distance = (e.landmark - target).length();
    palmAngle = problem.approach ? std::acos(std::clamp(e.palm ^ *problem.approach, -1.0, 1.0)) * 180.0 / kPi : 0.0;
    return e;
  };
  std::vector<Angles> starts;
  if (redo) {
    Angles from{};
    for (std::size_t j = 0; j < kAngles; ++j) from[j] = std::clamp(redo->from[j] * kPi / 180.0, problem.lower[j], problem.upper[j]);
    starts.push_back(from);
  } else {
    starts = startsFrom(problem);
  }
  std::optional<Descent> best, closest;
  int bestStart = 0;
  double closestScore = std::numeric_limits<double>::infinity();
  for (std::size_t s = 0; s < starts.size(); ++s) {
    Descent d = descend(problem, starts[s], kPosePull, kMaxIterations);
    ReachProblem exact = problem;
    exact.fingers.reset();
    const Descent polished = descend(exact, d.q, 0.0, kPolishIterations);
    d.q = polished.q;
    d.error2 = polished.error2;
    d.iterations += polished.iterations;
    double distance = 0, palmAngle = 0;
    measure(d.q, distance, palmAngle);
    if (distance <= kReachDistanceTolerance && palmAngle <= kReachAngleTolerance) {
      // Starts that meet one solution differ by rounding: a later start must be nearer by more.
      const double nearer = best ? std::sqrt(poseDistance2(best->q, problem.reference)) - std::sqrt(poseDistance2(d.q, problem.reference)) : 1.0;
      if (nearer > kSameSolution) best = d, bestStart = static_cast<int>(s);
    } else if (d.error2 < closestScore) {
      closestScore = d.error2;
      closest = d;
    }
  }
  if (!best) {
    double distance = 0, palmAngle = 0;
    measure(closest->q, distance, palmAngle);
    // The joint that stops it: of the angles at a bound, the one whose gradient pushes out hardest.
    const Residual r = problem.residual(closest->q);
    std::string limiting;
    double hardest = 0;
    for (std::size_t j = 0; j < kAngles; ++j) {
      if (problem.locked[j]) continue;
      const bool atLower = closest->q[j] <= problem.lower[j] + 1e-9, atUpper = closest->q[j] >= problem.upper[j] - 1e-9;
      if (!atLower && !atUpper) continue;
      Angles x = closest->q;
      x[j] += atLower ? -kJacobianStep : kJacobianStep;  // past the bound: would the target come nearer?
      const double gain = squaredNorm(r, problem.residualSize()) - squaredNorm(problem.residual(x), problem.residualSize());
      if (gain > hardest) {
        hardest = gain;
        const script::ReachAngle& angle = script::kReachAngles[j];
        limiting = script::parameterName({reach.side, angle.joint, script::Finger::Index}, angle.dof) + " at its limit of " +
                   number((atLower ? problem.lower[j] : problem.upper[j]) * 180.0 / kPi) + " degrees";
      }
    }
    // The arm straight (or nearly: the elbow's flexion moves the landmark little there) is the
    // limit of the elbow too, though not at its bound: the target is beyond the arm's length.
    const double elbow = closest->q[3] * 180.0 / kPi;
    if (limiting.empty() && !problem.locked[3] && elbow < kStraightElbow)
      limiting = script::parameterName({reach.side, script::JointKind::Elbow, script::Finger::Index}, script::Dof::Flexion) + " at " + number(elbow) +
                 " degrees, near its limit of " + number(kElbowMinimumFlexion) + " (the arm at full stretch)";
    if (limiting.empty()) limiting = "no joint at its limit (the arm cannot bring it nearer from any start)";
    std::string message = "REACH: " + sideName + " " + reach.landmark + " cannot reach " + what + " at key " + std::to_string(reach.key) + ": the closest is " +
                          millimetres(distance) + " from " + (reach.point ? std::string("it") : "the target " + point(result.target));
    if (problem.approach) message += ", the palm " + number(palmAngle) + " degrees off the approach";
    message += "; limited by " + limiting;
    diagnostics.error(reach.loc, 5, message);
    return std::nullopt;
  }
  const ArmModel::Evaluation e = measure(best->q, result.distance, result.palmAngle);
  result.landmark = Vec3f(static_cast<float>(e.landmark.x), static_cast<float>(e.landmark.y), static_cast<float>(e.landmark.z));
  for (std::size_t j = 0; j < kAngles; ++j) result.angles[j] = best->q[j] * 180.0 / kPi;
  // A held angle is the command's own value, to the bit (its HOLD key holds it exactly).
  for (const script::ReachSolve::KeptKey& kept : reach.kept) {
    if (kept.key != reach.key) continue;
    const script::ReachAngle& angle = script::kReachAngles[static_cast<std::size_t>(kept.angle)];
    const int track = program.joint({reach.side, angle.joint, script::Finger::Index}).tracks[static_cast<int>(angle.dof)];
    for (const script::ScalarKey& k : solved.tracks[static_cast<std::size_t>(track)].keys)
      if (k.key == reach.key) result.angles[static_cast<std::size_t>(kept.angle)] = k.value;
  }
  result.poseDistance = std::sqrt(poseDistance2(best->q, problem.reference)) * 180.0 / kPi;
  if (problem.fingers) result.fingersAngle = std::acos(std::clamp(e.fingers ^ *problem.fingers, -1.0, 1.0)) * 180.0 / kPi;
  result.start = bestStart;
  result.iterations = best->iterations;
  return result;
}

}  // namespace

std::optional<ReachResult> resolveReachAt(const script::Program& program, std::size_t index, const script::Program& solved, const skeleton::Skeleton& skeleton,
                                          const Mat44f& actor, const HandSurface (&hands)[2], std::span<const mesh::Model> objects, const ReachRedo& redo) {
  if (index >= program.reaches.size()) return std::nullopt;
  script::Diagnostics quiet;  // a re-solve that fails leaves the hand where it was: no error
  return solveReach(program, index, solved, skeleton, actor, hands, objects, quiet, &redo, redo.fingers);
}

namespace {

// solveReaches over the REACHes `chosen` accepts, from `solved`; `fingers(reach)`: the direction
// its fingers are asked to point in (ReachProblem::fingers), or nullopt.
template <typename Chosen, typename Fingers>
ReachSolution solveReachesFrom(const script::Program& program, script::Program solved, Chosen chosen, Fingers fingers,
                               const skeleton::Skeleton& skeleton, const Mat44f& actor, const HandSurface (&hands)[2],
                               std::span<const mesh::Model> objects, script::Diagnostics& diagnostics) {
  ReachSolution solution;
  for (std::size_t i = 0; i < program.reaches.size(); ++i) {
    if (!chosen(program.reaches[i])) continue;
    const std::optional<ReachResult> result = solveReach(program, i, solved, skeleton, actor, hands, objects, diagnostics, nullptr, fingers(program.reaches[i]));
    if (!result) continue;
    const script::ReachSolve& reach = program.reaches[i];
    const std::size_t first = solution.keys.size();
    for (int k : {reach.key, reach.holdUntil.value_or(-1)}) {
      if (k < 0) continue;
      for (std::size_t a = 0; a < kAngles; ++a) {
        const bool kept = std::any_of(reach.kept.begin(), reach.kept.end(), [&](const script::ReachSolve::KeptKey& kk) { return static_cast<std::size_t>(kk.angle) == a && kk.key == k; });
        if (kept) continue;
        const script::ReachAngle& angle = script::kReachAngles[a];
        const int track = program.joint({reach.side, angle.joint, script::Finger::Index}).tracks[static_cast<int>(angle.dof)];
        if (track >= 0) solution.keys.push_back(SolvedKey{i, track, k, result->angles[a], reach.loc});
      }
    }
    applySolvedKeys(std::span<const SolvedKey>(solution.keys).subspan(first), solved);
    solution.reaches.push_back(*result);
  }
  return solution;
}

}  // namespace

ReachSolution solveReaches(const script::Program& program, const skeleton::Skeleton& skeleton, const Mat44f& actor,
                           const HandSurface (&hands)[2], std::span<const mesh::Model> objects, script::Diagnostics& diagnostics) {
  if (program.reaches.empty()) return {};
  // Each REACH sees the keys of those before it.
  return solveReachesFrom(
      program, program, [](const script::ReachSolve&) { return true; }, [](const script::ReachSolve&) { return std::optional<Vec3f>(); }, skeleton, actor,
      hands, objects, diagnostics);
}

ReachSolution resolveReachesAfter(const script::Program& program, const script::Program& solved, script::Side side, int after,
                                  const std::optional<Vec3f>& fingers, int until, const skeleton::Skeleton& skeleton, const Mat44f& actor,
                                  const HandSurface (&hands)[2], std::span<const mesh::Model> objects, script::Diagnostics& diagnostics) {
  const auto later = [&](const script::ReachSolve& reach) { return reach.side == side && reach.key > after; };
  const auto held = [&](const script::ReachSolve& reach) { return reach.key <= until ? fingers : std::nullopt; };
  return solveReachesFrom(program, solved, later, held, skeleton, actor, hands, objects, diagnostics);
}

}  // namespace hf::grasp
