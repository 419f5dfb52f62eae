#include "hand/procedural_hand.h"

#include "mesh/isosurface_tetra.h"
#include "mesh/remesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <memory>
#include <stdexcept>
#include <utility>

namespace hf::hand {
namespace {

using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

constexpr std::array<const char*, 5> kFingerLabels = {"THUMB", "INDEX", "MIDDLE", "RING", "PINKY"};

// ---- Shape parameters (metres unless noted) --------------------------------------------------------
constexpr double kFingerFlatten = 0.85;     // dorso-ventral / lateral radius of finger sections
constexpr double kTipRadiusScale = 0.85;    // distal phalanx radius at the tip / at the DIP
constexpr double kBlendJoint = 0.004;       // between the segments of one finger
constexpr double kBlendBump = 0.002;        // knuckle bumps
constexpr double kBlendPad = 0.002;         // finger pads
constexpr double kBlendFinger = 0.007;      // a finger to the palm: the small web at its base
constexpr double kBlendThumb = 0.012;       // the thumb to the palm (first web space)
constexpr double kBlendMetacarpal = 0.006;  // metacarpal capsules into the palm slab
constexpr double kBlendEminence = 0.012;    // thenar / hypothenar into the palm
constexpr double kBlendElbow = 0.03;        // upper arm to forearm
constexpr double kBlendWrist = 0.03;        // forearm to palm
constexpr double kPalmRounding = 0.0085;    // edge radius of the palm slab
constexpr double kPalmCentre = 0.003;       // palmar offset of the slab's mid plane
constexpr double kNailLift = 0.00015;       // nail underside above the skin
constexpr double kNailThickness = 0.0006;   // nail thickness at its middle
constexpr double kRemeshFinest = 0.65;      // the skin's shortest target edge, in cells
constexpr double kRemeshFinestCap = 0.006; // ... and at most this (metres)
constexpr double kRemeshCoarsest = 2.5;     // its longest (flat skin), in cells
constexpr double kRemeshChordError = 0.02;  // curvature adaptation: the chord error, in cells

double smin(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

double clamp01(double t) { return std::clamp(t, 0.0, 1.0); }

Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }
Vec3f toFloat(const Vec3d& v) { return Vec3f(static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z)); }

// An axis-aligned box, for culling.
struct Box {
  Vec3d lo{1e30, 1e30, 1e30}, hi{-1e30, -1e30, -1e30};
  void add(const Vec3d& p, double r) {
    lo = Vec3d(std::min(lo.x, p.x - r), std::min(lo.y, p.y - r), std::min(lo.z, p.z - r));
    hi = Vec3d(std::max(hi.x, p.x + r), std::max(hi.y, p.y + r), std::max(hi.z, p.z + r));
  }
  void add(const Box& b) {
    add(b.lo, 0);
    add(b.hi, 0);
  }
  double distance(const Vec3d& p) const {
    const double dx = std::max({lo.x - p.x, 0.0, p.x - hi.x});
    const double dy = std::max({lo.y - p.y, 0.0, p.y - hi.y});
    const double dz = std::max({lo.z - p.z, 0.0, p.z - hi.z});
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  }
};

// A conservative lower bound of a group's field value from the distance to its box: every
// primitive below is a scaled distance whose scale is at least 1/2, less a few mm of radius slack
// and blending.
double lowerBound(const Box& box, const Vec3d& p) { return 0.5 * box.distance(p) - 0.01; }

// A swept sphere from a to b whose radius varies linearly (ra -> rb); the section is an ellipse
// whose radius along `flatAxis` is `flatten` (interpolated fa -> fb) times the other one.
struct Cone {
  Vec3d a, b;
  double ra, rb, fa, fb;
  Vec3d flatAxis;
  double value(const Vec3d& p) const {
    const Vec3d ab = b - a;
    const double t = clamp01(((p - a) ^ ab) / (ab ^ ab));
    const Vec3d d = p - (a + ab * t);
    const double r = ra + (rb - ra) * t;
    const double rz = r * (fa + (fb - fa) * t);
    const double dz = d ^ flatAxis;
    const Vec3d perp = d - flatAxis * dz;
    const double k = std::sqrt((perp ^ perp) / (r * r) + dz * dz / (rz * rz));
    return (k - 1.0) * std::min(r, rz);
  }
  Box box() const {
    Box bx;
    bx.add(a, ra);
    bx.add(b, rb);
    return bx;
  }
};

// An ellipsoid with orthonormal axes u, v, w and radii.
struct Blob {
  Vec3d centre, u, v, w;
  double ru, rv, rw;
  double value(const Vec3d& p) const {
    const Vec3d d = p - centre;
    const double x = (d ^ u) / ru, y = (d ^ v) / rv, z = (d ^ w) / rw;
    return (std::sqrt(x * x + y * y + z * z) - 1.0) * std::min({ru, rv, rw});
  }
  Box box() const {
    Box bx;
    bx.add(centre, std::max({ru, rv, rw}));
    return bx;
  }
};

// Signed distance to a simple polygon in 2D (negative inside).
double polygonDistance(const std::vector<Vec2f>& poly, double px, double py) {
  double best = 1e30;
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const double ax = poly[j].x, ay = poly[j].y, bx = poly[i].x, by = poly[i].y;
    const double ex = bx - ax, ey = by - ay, wx = px - ax, wy = py - ay;
    const double t = clamp01((wx * ex + wy * ey) / (ex * ex + ey * ey));
    const double dx = wx - ex * t, dy = wy - ey * t;
    best = std::min(best, dx * dx + dy * dy);
    if ((ay > py) != (by > py) && px < ax + (py - ay) * ex / ey) inside = !inside;
  }
  return inside ? -std::sqrt(best) : std::sqrt(best);
}

// The palm: a convex outline in the hand's (distal, radial) plane, extruded palmar-dorsally with a
// half thickness that tapers from the wrist to the knuckles, all edges rounded.
struct PalmSlab {
  Vec3d origin, distal, radial, palmar;
  std::vector<Vec2f> outline;  // (d, r), the inner outline (the surface is kPalmRounding outside it)
  double halfWrist = 0, halfKnuckles = 0, knucklesD = 0.09;
  double value(const Vec3d& p) const {
    const Vec3d q = p - origin;
    const double d = q ^ distal, r = q ^ radial, pp = (q ^ palmar) - kPalmCentre;
    const double half = halfWrist + (halfKnuckles - halfWrist) * clamp01(d / knucklesD);
    const double wx = polygonDistance(outline, d, r), wy = std::abs(pp) - (half - kPalmRounding);
    const double ox = std::max(wx, 0.0), oy = std::max(wy, 0.0);
    return std::min(std::max(wx, wy), 0.0) + std::sqrt(ox * ox + oy * oy) - kPalmRounding;
  }
  Box box() const {
    Box bx;
    for (const Vec2f& v : outline) {
      const Vec3d c = origin + distal * v.x + radial * v.y;
      bx.add(c, kPalmRounding + halfWrist + kPalmCentre);
    }
    return bx;
  }
};

// One finger (or the thumb, metacarpal included): three segments, dorsal knuckle bumps and palmar
// pads, blended together.
struct FingerShape {
  std::array<Cone, 3> bones;
  std::vector<Blob> bumps, pads;
  double blend = kBlendFinger;
  Box box;
  double value(const Vec3d& p) const {
    double v = bones[0].value(p);
    v = smin(v, bones[1].value(p), kBlendJoint);
    v = smin(v, bones[2].value(p), kBlendJoint);
    for (const Blob& b : bumps) v = smin(v, b.value(p), kBlendBump);
    for (const Blob& b : pads) v = smin(v, b.value(p), kBlendPad);
    return v;
  }
};

// The rest skeleton of the right arm, in the actor's rest space, in doubles.
struct ArmPoints {
  Vec3d shoulder, elbow, wrist;
  double shoulderRadius = 0, elbowRadius = 0, palmHalf = 0;
  Vec3d distal, radial, palmar;  // the hand's axes (from the positions, not the overridable frames)
  struct Digit {
    std::array<Vec3d, 4> joint;   // KNUCKLES1, 2, 3, TIP
    std::array<double, 3> radius;
    Vec3d pad;                    // the side flexion curls toward, for the whole finger
    Vec3d lateral;                // pad x segment direction... a unit vector across the finger
  };
  std::array<Digit, 5> digits;

  Vec3d hand(double d, double r, double p) const { return wrist + distal * d + radial * r + palmar * p; }
  double handD(const Vec3d& q) const { return (q - wrist) ^ distal; }
  double handR(const Vec3d& q) const { return (q - wrist) ^ radial; }
};

ArmPoints armPoints(const skeleton::Skeleton& skeleton) {
  auto joint = [&](JointKind kind, Finger finger = Finger::Index) -> const skeleton::SkeletonJoint& {
    const int index = skeleton.jointOf(JointRef{Side::Right, kind, finger});
    if (index < 0) throw std::invalid_argument("buildDefaultHand: the skeleton lacks " + script::jointName(JointRef{Side::Right, kind, finger}));
    return skeleton.joints[static_cast<std::size_t>(index)];
  };
  ArmPoints arm;
  arm.shoulder = toDouble(joint(JointKind::Shoulder).restPosition);
  arm.elbow = toDouble(joint(JointKind::Elbow).restPosition);
  arm.wrist = toDouble(joint(JointKind::Wrist).restPosition);
  arm.shoulderRadius = joint(JointKind::Shoulder).radius;
  arm.elbowRadius = joint(JointKind::Elbow).radius;
  arm.palmHalf = joint(JointKind::Wrist).radius;
  for (int f = 0; f < 5; ++f) {
    const auto finger = static_cast<Finger>(f);
    ArmPoints::Digit& digit = arm.digits[static_cast<std::size_t>(f)];
    for (int k = 0; k < 3; ++k) {
      const auto& j = joint(static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k), finger);
      digit.joint[static_cast<std::size_t>(k)] = toDouble(j.restPosition);
      digit.radius[static_cast<std::size_t>(k)] = j.radius;
    }
    const int tip = skeleton.tipOf(Side::Right, finger);
    if (tip < 0) throw std::invalid_argument("buildDefaultHand: the skeleton lacks RIGHT." + std::string(kFingerLabels[static_cast<std::size_t>(f)]) + ".TIP");
    digit.joint[3] = toDouble(skeleton.joints[static_cast<std::size_t>(tip)].restPosition);
  }
  const ArmPoints::Digit& middle = arm.digits[static_cast<std::size_t>(Finger::Middle)];
  const ArmPoints::Digit& index = arm.digits[static_cast<std::size_t>(Finger::Index)];
  const ArmPoints::Digit& pinky = arm.digits[static_cast<std::size_t>(Finger::Pinky)];
  arm.distal = (middle.joint[0] - arm.wrist).normalized();
  Vec3d radial = index.joint[0] - pinky.joint[0];
  radial -= arm.distal * (radial ^ arm.distal);
  arm.radial = radial.normalized();
  arm.palmar = (arm.radial % arm.distal).normalized();  // the wrist frame's z = x cross y
  for (int f = 0; f < 5; ++f) {
    ArmPoints::Digit& digit = arm.digits[static_cast<std::size_t>(f)];
    const Vec3d along = (digit.joint[3] - digit.joint[0]).normalized();
    // The thumb's pad faces the index: ulnar and palmar (as in the skeleton's table).
    Vec3d pad = f == 0 ? (arm.radial * -1.0 + arm.palmar * 0.5) : arm.palmar;
    pad -= along * (pad ^ along);
    digit.pad = pad.normalized();
    digit.lateral = (digit.pad % along).normalized();
  }
  return arm;
}

// ---- The skin's field -----------------------------------------------------------------------------
class HandField {
 public:
  explicit HandField(const ArmPoints& arm) {
    const Vec3d& P = arm.palmar;
    upperArm_ = {arm.shoulder, arm.elbow, arm.shoulderRadius * 0.92, arm.elbowRadius * 1.02, 0.95, 0.95, arm.radial};
    // The forearm: round at the elbow, a flat oval at the wrist (5.6 x 3.8 cm).
    forearm_ = {arm.elbow, arm.wrist, arm.elbowRadius, 0.028, 0.92, 0.68, P};
    forearmBelly_ = {arm.elbow - (arm.elbow - arm.wrist) * 0.22 + P * 0.002, arm.radial, (arm.wrist - arm.elbow).normalized(), P,
                     0.039, 0.085, 0.034};
    armBox_.add(upperArm_.box());
    armBox_.add(forearm_.box());

    // Palm slab outline from the MCPs.
    const auto& digits = arm.digits;
    auto dr = [&](const Vec3d& q) { return std::pair<double, double>(arm.handD(q), arm.handR(q)); };
    const auto [dI, rI] = dr(digits[1].joint[0]);
    const auto [dM, rM] = dr(digits[2].joint[0]);
    const auto [dR, rR] = dr(digits[3].joint[0]);
    const auto [dP, rP] = dr(digits[4].joint[0]);
    auto v2 = [](double d, double r) { return Vec2f(static_cast<float>(d), static_cast<float>(r)); };
    palm_.origin = arm.wrist;
    palm_.distal = arm.distal;
    palm_.radial = arm.radial;
    palm_.palmar = P;
    palm_.outline = {v2(0.006, rP * 0.60),          v2(dP - 0.026, rP - 0.001), v2(dP - 0.003, rP + 0.004),
                     v2(dR - 0.002, rR),            v2(dM - 0.002, rM),         v2(dI - 0.003, rI - 0.003),
                     v2(dI - 0.030, rI - 0.002),    v2(0.006, rI * 0.78)};
    palm_.halfWrist = arm.palmHalf * 1.03;
    palm_.halfKnuckles = arm.palmHalf * 0.87;
    palm_.knucklesD = dM;
    palmBox_.add(palm_.box());
    for (int f = 1; f < 5; ++f) {
      const ArmPoints::Digit& d = digits[static_cast<std::size_t>(f)];
      const Vec3d base = arm.hand(0.028, arm.handR(d.joint[0]) * 0.55, 0.0);
      metacarpals_[static_cast<std::size_t>(f - 1)] = {base, d.joint[0], d.radius[0] * 0.8, d.radius[0] * 0.92, 0.9, 0.9, P};
      palmBox_.add(metacarpals_[static_cast<std::size_t>(f - 1)].box());
    }
    const ArmPoints::Digit& thumb = digits[0];
    thenar_ = {arm.hand(0.018, 0.008, 0.006), thumb.joint[0] + (thumb.joint[1] - thumb.joint[0]) * 0.72 + thumb.pad * 0.004,
               0.0155, 0.0115, 0.85, 0.85, P};
    hypothenar_ = {arm.hand(0.020, rP * 0.55, 0.006), arm.hand(dP - 0.014, rP - 0.002, 0.005), 0.0105, 0.0095, 0.9, 0.9, P};
    palmBox_.add(thenar_.box());
    palmBox_.add(hypothenar_.box());

    for (int f = 0; f < 5; ++f) {
      const ArmPoints::Digit& d = digits[static_cast<std::size_t>(f)];
      FingerShape& shape = fingers_[static_cast<std::size_t>(f)];
      shape.blend = f == 0 ? kBlendThumb : kBlendFinger;
      const Vec3d along = (d.joint[3] - d.joint[2]).normalized();
      const double tipRadius = d.radius[2] * kTipRadiusScale;
      const std::array<Vec3d, 4> j = {d.joint[0], d.joint[1], d.joint[2], d.joint[3] - along * tipRadius};
      const std::array<double, 4> r = {d.radius[0], d.radius[1], d.radius[2], tipRadius};
      const double flatten = f == 0 ? 0.9 : kFingerFlatten;
      for (std::size_t s = 0; s < 3; ++s) shape.bones[s] = {j[s], j[s + 1], r[s], r[s + 1], flatten, flatten, d.pad};
      for (std::size_t s = f == 0 ? 1 : 0; s < 3; ++s) {
        const Vec3d y = (d.joint[s + 1] - d.joint[s]).normalized();
        const double rs = r[s];
        const double lengthScale = s == 0 ? 1.0 : 0.85;
        // Dorsal knuckle bump at joint s (MCP / PIP / DIP; the thumb: MCP, IP).
        shape.bumps.push_back({d.joint[s] - d.pad * (0.38 * rs) - y * (s == 0 ? 0.15 * rs : 0.0), d.lateral, y, d.pad,
                               0.72 * rs * lengthScale, 0.75 * rs * lengthScale, 0.62 * rs * lengthScale});
        // Palmar pad in the middle of segment s (the distal one near the tip, fuller).
        const double length = (j[s + 1] - j[s]).length();
        const bool distalPad = s == 2;
        const double centre = distalPad ? 0.52 : 0.5;
        shape.pads.push_back({j[s] + y * (centre * length) + d.pad * ((distalPad ? 0.26 : 0.18) * rs), d.lateral, y, d.pad,
                              (distalPad ? 0.74 : 0.72) * rs, (distalPad ? 0.55 : 0.40) * length, (distalPad ? 0.72 : 0.74) * rs});
      }
      if (f == 0) {
        // The thumb metacarpal's pad: part of the thenar.
        const Vec3d y = (d.joint[1] - d.joint[0]).normalized();
        shape.pads.push_back({d.joint[0] + y * (0.55 * (d.joint[1] - d.joint[0]).length()) + d.pad * (0.3 * r[0]), d.lateral, y, d.pad,
                              0.9 * r[0], 0.45 * (d.joint[1] - d.joint[0]).length(), 0.8 * r[0]});
      }
      for (const Cone& c : shape.bones) shape.box.add(c.box());
    }
  }

  double operator()(const Vec3d& p) const {
    double arm = smin(upperArm_.value(p), forearm_.value(p), kBlendElbow);
    arm = smin(arm, forearmBelly_.value(p), kBlendElbow);
    double core = arm;
    if (lowerBound(palmBox_, p) - arm < kBlendWrist) {
      double palm = palm_.value(p);
      for (const Cone& m : metacarpals_) palm = smin(palm, m.value(p), kBlendMetacarpal);
      palm = smin(palm, thenar_.value(p), kBlendEminence);
      palm = smin(palm, hypothenar_.value(p), kBlendEminence);
      core = smin(arm, palm, kBlendWrist);
    }
    // Fingers blend into the palm but not into each other: the union of (palm smin finger).
    double result = core;
    for (const FingerShape& finger : fingers_) {
      if (lowerBound(finger.box, p) - core >= finger.blend) continue;
      result = std::min(result, smin(core, finger.value(p), finger.blend));
    }
    return result;
  }

  // The bones of the fingers `first` .. PINKY (script::Finger: MIDDLE 2, RING 3, PINKY 4).
  Box fingersBox(int first) const {
    Box b;
    for (int f = first; f < 5; ++f) b.add(fingers_[static_cast<std::size_t>(f)].box);
    return b;
  }

  Box bounds() const {
    Box b = armBox_;
    b.add(palmBox_);
    for (const FingerShape& f : fingers_) b.add(f.box);
    return b;
  }

 private:
  Cone upperArm_{}, forearm_{};
  Blob forearmBelly_{};
  Box armBox_, palmBox_;
  PalmSlab palm_;
  std::array<Cone, 4> metacarpals_{};
  Cone thenar_{}, hypothenar_{};
  std::array<FingerShape, 5> fingers_{};
};

// Grid coordinates from lo to hi with spacing `step`, anchored at multiples of the step.
std::vector<double> uniformAxis(double lo, double hi, double step) {
  std::vector<double> axis;
  const double first = std::floor(lo / step) * step;
  for (long i = 0;; ++i) {
    const double c = first + static_cast<double>(i) * step;
    axis.push_back(c);
    if (c >= hi) break;
  }
  return axis;
}

// Along the arm's axis (Y): spacing `fine` in the zones where the shape changes along the axis
// (the hand up to 3 cm above the wrist: scale 1; the elbow's blend and the shoulder's cap: a
// little coarser), growing linearly to `coarse` over `ramp` between them (the straight cones).
struct AxisZone {
  double lo, hi, scale;
};
std::vector<double> gradedAxis(double lo, double hi, double fine, double coarse, const std::vector<AxisZone>& zones, double ramp) {
  auto stepAt = [&](double c) {
    double step = coarse;
    for (const AxisZone& z : zones) {
      const double outside = std::max({z.lo - c, 0.0, c - z.hi});
      step = std::min(step, fine * z.scale + (coarse - fine * z.scale) * clamp01(outside / ramp));
    }
    return std::max(step, fine);
  };
  std::vector<double> axis;
  double c = std::floor(lo / fine) * fine;
  axis.push_back(c);
  while (c < hi) {
    c += stepAt(c);
    axis.push_back(c);
  }
  return axis;
}

// Across the arm (X or Z): spacing `cell`, but at most kFingerGapCell over [fingersLo, fingersHi]
// (growing back to `cell` over one cell outside it), where two fingers lie closer than a coarse
// cell: without a grid point in such a gap the polygoniser joins the two fingers with a strip of
// triangles that a bent finger stretches (docs/hand_model.md, "Level of detail"). Cells up to 3 mm
// keep the uniform axis (with a relative 1e-6 for DETAIL 3's 0.003f, a little over 0.003 in double).
constexpr double kFingerGapCell = 0.003;
std::vector<double> acrossFingersAxis(double lo, double hi, double cell, double fingersLo, double fingersHi) {
  if (cell <= kFingerGapCell * (1 + 1e-6)) return uniformAxis(lo, hi, cell);
  return gradedAxis(lo, hi, kFingerGapCell, cell, {{fingersLo, fingersHi, 1.0}}, cell);
}

// ---- Nails ------------------------------------------------------------------------------------------
constexpr int kNailU = 9, kNailV = 11;

// The first crossing from outside to inside along from -> to, or `to` when there is none.
Vec3d surfaceAlong(const HandField& field, const Vec3d& from, const Vec3d& to) {
  constexpr int kSteps = 64;
  Vec3d prev = from;
  double fprev = field(from);
  for (int s = 1; s <= kSteps; ++s) {
    const Vec3d cur = from + (to - from) * (static_cast<double>(s) / kSteps);
    const double fcur = field(cur);
    if (fprev > 0 && fcur <= 0) {
      Vec3d a = prev, b = cur;
      for (int i = 0; i < 40; ++i) {
        const Vec3d m = (a + b) * 0.5;
        if (field(m) > 0) a = m;
        else b = m;
      }
      return a;
    }
    prev = cur;
    fprev = fcur;
  }
  return to;
}

Vec3d fieldNormal(const HandField& field, const Vec3d& p) {
  const double h = 1e-4;
  const Vec3d g(field(p + Vec3d(h, 0, 0)) - field(p - Vec3d(h, 0, 0)), field(p + Vec3d(0, h, 0)) - field(p - Vec3d(0, h, 0)),
                field(p + Vec3d(0, 0, h)) - field(p - Vec3d(0, 0, h)));
  return g.normalized();
}

// One nail on the dorsal side of the distal phalanx: a curved slab, top and bottom sheets joined by
// a rim strip, appended to `mesh`.
void addNail(mesh::TriangleMesh& mesh, const HandField& field, const ArmPoints::Digit& digit) {
  const Vec3d base = digit.joint[2], tip = digit.joint[3];
  const Vec3d along = (tip - base).normalized();
  const double length = (tip - base).length(), r = digit.radius[2];
  const Vec3d dorsal = digit.pad * -1.0;
  const double start = 0.30 * length, end = 0.94 * length, halfWidth = 0.62 * r;
  const auto first = static_cast<std::uint32_t>(mesh.positions.size());
  std::vector<Vec3d> top, bottom, topNormal;
  for (int j = 0; j < kNailV; ++j) {
    const double v = static_cast<double>(j) / (kNailV - 1);
    const double profile = std::pow(std::max(1.0 - std::pow(std::abs(2.0 * v - 1.0), 4.0), 0.0), 0.25);
    const double width = halfWidth * std::max(profile, 0.45);
    for (int i = 0; i < kNailU; ++i) {
      const double u = -1.0 + 2.0 * static_cast<double>(i) / (kNailU - 1);
      const Vec3d axisPoint = base + along * (start + (end - start) * v) + digit.lateral * (u * width);
      const Vec3d s = surfaceAlong(field, axisPoint + dorsal * (3.0 * r), axisPoint);
      const Vec3d n = fieldNormal(field, s);
      const double edge = std::max(1.0 - u * u, 0.0) * std::max(profile, 0.0);
      top.push_back(s + n * (kNailLift + kNailThickness * (0.4 + 0.6 * edge)));
      bottom.push_back(s + n * kNailLift);
      topNormal.push_back(n);
    }
  }
  auto topIndex = [&](int i, int j) { return first + static_cast<std::uint32_t>(j * kNailU + i); };
  auto bottomIndex = [&](int i, int j) { return first + static_cast<std::uint32_t>(kNailU * kNailV + j * kNailU + i); };
  for (std::size_t k = 0; k < top.size(); ++k) {
    mesh.positions.push_back(toFloat(top[k]));
    mesh.normals.push_back(toFloat(topNormal[k]));
  }
  for (std::size_t k = 0; k < bottom.size(); ++k) {
    mesh.positions.push_back(toFloat(bottom[k]));
    mesh.normals.push_back(toFloat(topNormal[k] * -1.0));
  }
  std::vector<std::uint32_t> tris;
  for (int j = 0; j + 1 < kNailV; ++j)
    for (int i = 0; i + 1 < kNailU; ++i) {
      const std::uint32_t a = topIndex(i, j), b = topIndex(i + 1, j), c = topIndex(i + 1, j + 1), d = topIndex(i, j + 1);
      tris.insert(tris.end(), {a, b, c, a, c, d});
      const std::uint32_t ea = bottomIndex(i, j), eb = bottomIndex(i + 1, j), ec = bottomIndex(i + 1, j + 1), ed = bottomIndex(i, j + 1);
      tris.insert(tris.end(), {ea, ec, eb, ea, ed, ec});
    }
  // The rim: the grid boundary counter-clockwise in (u, v), as the top sheet's boundary runs.
  std::vector<std::pair<int, int>> ring;
  for (int i = 0; i + 1 < kNailU; ++i) ring.emplace_back(i, 0);
  for (int j = 0; j + 1 < kNailV; ++j) ring.emplace_back(kNailU - 1, j);
  for (int i = kNailU - 1; i > 0; --i) ring.emplace_back(i, kNailV - 1);
  for (int j = kNailV - 1; j > 0; --j) ring.emplace_back(0, j);
  for (std::size_t k = 0; k < ring.size(); ++k) {
    const auto [i0, j0] = ring[k];
    const auto [i1, j1] = ring[(k + 1) % ring.size()];
    const std::uint32_t t0 = topIndex(i0, j0), t1 = topIndex(i1, j1), b0 = bottomIndex(i0, j0), b1 = bottomIndex(i1, j1);
    tris.insert(tris.end(), {t1, t0, b0, t1, b0, b1});
  }
  // Outward: the signed volume must be positive.
  double volume = 0;
  for (std::size_t t = 0; t < tris.size(); t += 3) {
    const Vec3d a = toDouble(mesh.positions[tris[t]]), b = toDouble(mesh.positions[tris[t + 1]]), c = toDouble(mesh.positions[tris[t + 2]]);
    volume += (a ^ (b % c)) / 6.0;
  }
  if (volume < 0)
    for (std::size_t t = 0; t < tris.size(); t += 3) std::swap(tris[t + 1], tris[t + 2]);
  mesh.indices.insert(mesh.indices.end(), tris.begin(), tris.end());
}

// The skin's remeshing: edges of 0.65 x cellSize where the skin bends most (fingertips, the
// webs, knuckles), up to 2.5 x on the flat palm and the arm's cones, for a chord error of 2 % of a
// cell.
mesh::RemeshOptions skinRemeshOptions(double cellSize) {
  mesh::RemeshOptions options;
  // No coarser than 6 mm where the skin bends most: coarse DETAILs keep a vertex at each landmark's
  // place (a fingertip, its sides) instead of one facet over the whole tip.
  options.edgeLength = std::min(kRemeshFinest * cellSize, kRemeshFinestCap);
  options.maxEdgeLength = kRemeshCoarsest * cellSize;
  options.chordError = kRemeshChordError * cellSize;
  options.gradientStep = 0.02 * cellSize;
  return options;
}

void mirror(mesh::TriangleMesh& mesh) {
  for (Vec3f& p : mesh.positions) p.x = -p.x;
  for (Vec3f& n : mesh.normals) n.x = -n.x;
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) std::swap(mesh.indices[t + 1], mesh.indices[t + 2]);
}

}  // namespace

mesh::ScalarField defaultHandField(const skeleton::Skeleton& skeleton, script::Side side) {
  auto field = std::make_shared<const HandField>(armPoints(skeleton));
  const double mirror = side == Side::Left ? -1.0 : 1.0;
  return [field, mirror](const Vec3d& p) { return (*field)(Vec3d(p.x * mirror, p.y, p.z)); };
}

long findLandmark(const HandModel& model, std::string_view name) { return findLandmark(std::span<const Landmark>(model.landmarks), name); }

HandModel buildDefaultHand(const skeleton::Skeleton& skeleton, script::Side side, const HandModelOptions& options) {
  // A relative slack of 1e-6 for the script's DETAIL mm * 0.001f (20 * 0.001f > 0.02f in float).
  if (!(std::isfinite(options.cellSize) && options.cellSize >= 0.0005f * (1 - 1e-6f) && options.cellSize <= 0.02f * (1 + 1e-6f)))
    throw std::invalid_argument("buildDefaultHand: cellSize must be within 0.0005 .. 0.02 m");
  if (!(std::isfinite(options.armCellScale) && options.armCellScale >= 1.0f && options.armCellScale <= 16.0f))
    throw std::invalid_argument("buildDefaultHand: armCellScale must be within 1 .. 16");
  const ArmPoints arm = armPoints(skeleton);
  const HandField field(arm);

  // The grid: cellSize across; along Y (the hanging arm) see gradedAxis.
  const double h = options.cellSize;
  const Box bounds = field.bounds();
  const double pad = 3.0 * h + 0.004;
  mesh::IsoGrid grid;
  // Over the narrowest gaps between fingers (middle-ring 2.2 mm at mid proximal phalanx, ring-pinky
  // 2 mm beside the pinky's PIP): 3 mm cells side to side (Z) over the middle, ring and pinky, and
  // palm to back (X) over the ring and pinky: of the spans measured on the closed fist, the one that
  // leaves no joint region with more self-intersecting pairs under JLD than under LBS (docs/jld.md).
  const Box sideBySide = field.fingersBox(2), ringAndPinky = field.fingersBox(3);
  grid.x = acrossFingersAxis(bounds.lo.x - pad, bounds.hi.x + pad, h, ringAndPinky.lo.x, ringAndPinky.hi.x);
  grid.z = acrossFingersAxis(bounds.lo.z - pad, bounds.hi.z + pad, h, sideBySide.lo.z, sideBySide.hi.z);
  const double coarse = h * static_cast<double>(options.armCellScale);
  const std::vector<AxisZone> zones = {{-1e9, arm.wrist.y + 0.03, 1.0},
                                       {arm.elbow.y - 0.03, arm.elbow.y + 0.03, 2.5},
                                       {arm.shoulder.y - 0.01, 1e9, 2.5}};
  grid.y = gradedAxis(bounds.lo.y - pad, bounds.hi.y + pad + coarse, h, coarse, zones, 0.05);
  const double points = static_cast<double>(grid.x.size()) * static_cast<double>(grid.y.size()) * static_cast<double>(grid.z.size());
  if (points > 6e7) throw std::invalid_argument("buildDefaultHand: cellSize too small (the grid would exceed 60 million points)");

  mesh::IsoOptions iso;
  iso.lipschitz = 1.5;
  iso.normalStep = 0.2 * h;
  HandModel model;
  const mesh::ScalarField skinField = [&field](const Vec3d& p) { return field(p); };
  // Marching tetrahedra give the topology and a first surface; their slivers are remeshed away
  // into isotropic triangles on the field's zero set (docs/hand_model.md, "Method").
  model.skin = mesh::remeshIsotropic(mesh::polygonizeTetrahedra(grid, skinField, iso), skinField, skinRemeshOptions(h));
  model.skin.material.baseColor = Color3f(0.80f, 0.58f, 0.47f);
  model.skin.material.metallic = 0.0f;
  model.skin.material.roughness = 0.55f;

  for (const ArmPoints::Digit& digit : arm.digits) addNail(model.nails, field, digit);
  model.nails.material.baseColor = Color3f(0.90f, 0.66f, 0.64f);
  model.nails.material.metallic = 0.0f;
  model.nails.material.roughness = 0.25f;

  // On the RIGHT mesh, around the skeleton's RIGHT joints it was built on: the mirror keeps them.
  model.landmarks = placeLandmarks(model.skin, skeleton, Side::Right);

  const char* sideName = side == Side::Left ? "left" : "right";
  model.skin.name = std::string(sideName) + "_hand_skin";
  model.nails.name = std::string(sideName) + "_hand_nails";
  if (side == Side::Left) {
    mirror(model.skin);
    mirror(model.nails);
  }
  return model;
}

}  // namespace hf::hand
