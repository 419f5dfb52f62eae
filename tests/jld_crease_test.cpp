// The inner wrist crease under JLD (jld/jld_formulas.h: the wrist's in-between shares), on the
// default hand at DETAIL 3 with the wrist flexed 80 degrees (docs/scripts/closeup_wrist.hf): the
// skin's section across the crease runs from the forearm to the hand without folding back under
// the forearm (the ledge over a shadowed band of docs/jld.md's close-up before), the forearm and
// the hand share the skin on the wrist's plane evenly, the rest pose stays the identity exactly,
// and the crease has no more self-intersecting pairs than before (none) or than LBS.
#include "jld/jld.h"
#include "jld/lbs.h"
#include "jld/metrics.h"
#include "jld_test_support.h"
#include "mesh/mesh_analysis.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

using namespace hf;
using script::JointKind;
using script::Side;

namespace {

// A point of a section in the joint's plane of symmetry: u along the joint basis's x (the normal
// of the bisecting plane, positive on the hand's side), v along its y (positive on the back).
struct SectionPoint {
  float u, v;
};

// The polylines where the plane through `origin` with unit `normal` cuts the mesh, each point on
// an edge the plane crosses, in order along the surface; `frame` gives the points' (u, v).
std::vector<std::vector<SectionPoint>> section(const std::vector<Vec3f>& p, const std::vector<std::uint32_t>& indices,
                                               const Vec3f& origin, const Vec3f& normal, const jld::JldPose::Joint& frame) {
  auto key = [](std::uint32_t a, std::uint32_t b) { return a < b ? (std::uint64_t(a) << 32 | b) : (std::uint64_t(b) << 32 | a); };
  std::map<std::uint64_t, std::vector<std::uint64_t>> next;
  std::map<std::uint64_t, SectionPoint> point;
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    std::uint64_t keys[3];
    int n = 0;
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = indices[t + e], b = indices[t + (e + 1) % 3];
      const float da = (p[a] - origin) ^ normal, db = (p[b] - origin) ^ normal;
      if ((da < 0) == (db < 0)) continue;
      const Vec3f q = p[a] + (p[b] - p[a]) * (da / (da - db)) - frame.position;
      keys[n] = key(a, b);
      point[keys[n++]] = {q ^ frame.x, q ^ frame.y};
    }
    if (n != 2) continue;
    next[keys[0]].push_back(keys[1]);
    next[keys[1]].push_back(keys[0]);
  }
  std::vector<std::vector<SectionPoint>> lines;
  std::map<std::uint64_t, bool> used;
  for (const auto& [first, unused] : next) {
    if (used[first]) continue;
    std::uint64_t end = first, previous = first;  // to one end of an open line (or once round a closed one)
    for (std::size_t guard = 0; guard < next.size(); ++guard) {
      const auto& around = next[end];
      const auto go = std::find_if(around.begin(), around.end(), [&](std::uint64_t k) { return k != previous; });
      if (go == around.end() || *go == first) break;
      previous = std::exchange(end, *go);
    }
    std::vector<SectionPoint> line;
    for (std::uint64_t at = end, from = end;;) {
      used[at] = true;
      line.push_back(point[at]);
      const auto& around = next[at];
      const auto go = std::find_if(around.begin(), around.end(), [&](std::uint64_t k) { return k != from && !used[k]; });
      if (go == around.end()) break;
      from = std::exchange(at, *go);
    }
    lines.push_back(std::move(line));
  }
  return lines;
}

// How far the inner crease's section turns back on itself: walking each stretch of it on the palm
// side within `reach` of the joint's plane (|u| < reach, v < -reach / 2: the crease, not the back)
// from the forearm to the hand (u increasing overall), the longest run over which u decreases. A
// skin that folds back under the forearm, or tucks the hand's under it, turns back by millimetres.
float foldBack(const std::vector<std::vector<SectionPoint>>& lines, float reach) {
  float worst = 0;
  auto inner = [&](const SectionPoint& q) { return std::abs(q.u) < reach && q.v < -0.5f * reach && q.v > -2.0f * reach; };
  for (const std::vector<SectionPoint>& line : lines)
    for (std::size_t first = 0; first < line.size();) {
      std::size_t last = first;
      while (last < line.size() && inner(line[last])) ++last;
      if (last - first >= 3) {
        std::vector<SectionPoint> run(line.begin() + static_cast<std::ptrdiff_t>(first), line.begin() + static_cast<std::ptrdiff_t>(last));
        if (run.front().u > run.back().u) std::reverse(run.begin(), run.end());
        float back = 0;
        for (std::size_t i = 1; i < run.size(); ++i) {
          const float step = run[i].u - run[i - 1].u;
          back = step < 0 ? back - step : 0.0f;
          worst = std::max(worst, back);
        }
      }
      first = std::max(last, first + 1);
    }
  return worst;
}

struct WristAt80 {
  jld::testing::BoundDefaultHand hand{0.003f};
  anim::Pose pose;
  WristAt80() { pose[{Side::Right, JointKind::Wrist}].flexion = radians(80.0f); }
  int wrist() const { return hand.joint(JointKind::Wrist); }
};

const WristAt80& wristAt80() {
  static const WristAt80 w;
  return w;
}

TEST(JldCrease, InnerWristCreaseDoesNotFoldBackUnderTheForearm) {
  const WristAt80& w = wristAt80();
  const jld::JldPose posed = w.hand.poseOf(w.pose);
  const jld::JldPose::Joint& joint = posed.joints[static_cast<std::size_t>(w.wrist())];
  const std::vector<Vec3f> out = w.hand.jld(w.pose);
  // Sections across the crease, from 5 mm on the thumb's side of the joint's centre to 2 cm on the
  // little finger's (the crease's width seen in the close-up), where the forearm's skin folded back
  // under itself by 1.6 to 2.8 mm before the wrist's shares. (Farther on the thumb's side, -10 to
  // -20 mm, the hand's skin still tucks under the forearm's by 1.3 to 2.3 mm where the crease
  // contact presses it onto the plane: docs/jld.md.)
  float worst = 0;
  for (float across = -0.005f; across <= 0.0201f; across += 0.005f) {
    const float back = foldBack(section(out, w.hand.model.skin.indices, joint.position + joint.z * across, joint.z, joint), 0.025f);
    EXPECT_LT(back, 0.0005f) << "section " << across * 1000 << " mm from the centre";
    worst = std::max(worst, back);
  }
  // The sections are there (the measure is not vacuous): at rest the crease is flat and does not turn back.
  const jld::JldPose rest = w.hand.poseOf(anim::Pose{});
  const jld::JldPose::Joint& restJoint = rest.joints[static_cast<std::size_t>(w.wrist())];
  const auto restLines = section(w.hand.rest(), w.hand.model.skin.indices, restJoint.position, restJoint.z, restJoint);
  ASSERT_FALSE(restLines.empty());
  EXPECT_EQ(foldBack(restLines, 0.025f), 0.0f);
  std::printf("inner wrist crease at 80 degrees: folds back by at most %.2f mm\n", worst * 1000);
}

// On the wrist's plane the forearm and the hand share the palm side's skin about evenly (the
// five segments leaving the wrist count once against the forearm; before: a sixth to the forearm),
// and the forearm's weight falls from 1 gradually, not within one triangle.
TEST(JldCrease, ForearmAndHandShareTheWristPlaneEvenly) {
  const WristAt80& w = wristAt80();
  const jld::JldBinding& b = w.hand.binding;
  const int forearm = b.segments.arriving[static_cast<std::size_t>(w.wrist())];
  ASSERT_GE(forearm, 0);
  const jld::JldPose rest = w.hand.poseOf(anim::Pose{});
  const jld::JldPose::Joint& joint = rest.joints[static_cast<std::size_t>(w.wrist())];
  std::size_t onPlane = 0;
  for (std::size_t v = 0; v < w.hand.rest().size(); ++v) {
    const Vec3f d = w.hand.rest()[v] - joint.position;
    if (std::abs(d ^ joint.x) > 0.0015f || (d ^ joint.y) > -0.01f || std::abs(d ^ joint.z) > 0.01f) continue;  // the palm side, on the plane
    float weight = 0;
    for (std::uint32_t k = b.offsets[v]; k < b.offsets[v + 1]; ++k)
      if (b.influences[k].segment == forearm) weight += b.influences[k].weight;
    EXPECT_GT(weight, 0.3f) << v;
    EXPECT_LT(weight, 0.7f) << v;
    ++onPlane;
  }
  EXPECT_GT(onPlane, 3u);
  // Along the mesh's edges on the palm side near the wrist, the forearm's weight changes by at most
  // 0.08 per millimetre (0.058; before: 0.155, from 1 to 0.4 within 4 mm behind the plane).
  std::vector<float> forearmWeight(w.hand.rest().size(), 0.0f);
  for (std::size_t v = 0; v < forearmWeight.size(); ++v)
    for (std::uint32_t k = b.offsets[v]; k < b.offsets[v + 1]; ++k)
      if (b.influences[k].segment == forearm) forearmWeight[v] += b.influences[k].weight;
  const std::vector<std::uint32_t>& indices = w.hand.model.skin.indices;
  float steepest = 0;
  for (std::size_t t = 0; t < indices.size(); t += 3)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = indices[t + e], c = indices[t + (e + 1) % 3];
      const Vec3f da = w.hand.rest()[a] - joint.position;
      if ((da ^ joint.y) > -0.01f || da.length() > 0.04f) continue;
      const float length = (w.hand.rest()[c] - w.hand.rest()[a]).length();
      if (length > 0) steepest = std::max(steepest, std::abs(forearmWeight[c] - forearmWeight[a]) / (length * 1000));
    }
  EXPECT_LT(steepest, 0.08f);
}

// The rest pose is the identity, as before: every map is, so the new weights blend the rest
// position with itself (within the float sums' last bits, as every JLD test asks: 1e-6 m).
TEST(JldCrease, RestPoseStaysTheIdentity) {
  const WristAt80& w = wristAt80();
  const std::vector<Vec3f> out = w.hand.jld(anim::Pose{});
  float worst = 0;
  for (std::size_t v = 0; v < out.size(); ++v) worst = std::max(worst, (out[v] - w.hand.rest()[v]).length());
  EXPECT_LT(worst, 1e-6f);
}

// No more self-intersecting pairs at the wrist than before (none) and than LBS, at 80 degrees, and
// none at 40 (a small bend).
TEST(JldCrease, WristCreaseIntersectsNoMoreThanBeforeOrLbs) {
  const WristAt80& w = wristAt80();
  const std::vector<std::uint32_t>& indices = w.hand.model.skin.indices;
  const float reach = jld::kCreaseReachRadii * w.hand.skeleton.joints[static_cast<std::size_t>(w.wrist())].radius;
  const std::vector<std::uint8_t> crease = jld::creaseTriangles(w.hand.skeleton, Side::Right, w.wrist(), w.hand.rest(), indices, reach);
  const jld::LbsBinding lbs = jld::bindLbsByDistance(w.hand.skeleton, Side::Right, w.hand.rest());
  for (float angle : {40.0f, 80.0f}) {
    anim::Pose pose;
    pose[{Side::Right, JointKind::Wrist}].flexion = radians(angle);
    const std::vector<Vec3f> jldOut = w.hand.jld(pose);
    const jld::testing::Frames frames = jld::testing::forwardKinematics(w.hand.skeleton, pose);
    std::vector<Vec3f> lbsOut(w.hand.rest().size());
    std::vector<Mat44f> motions(w.hand.skeleton.size());
    ASSERT_TRUE((jld::LbsDeformJob{&w.hand.skeleton, &lbs, frames.world, w.hand.rest(), {}, lbsOut, {}, motions}.Run()));
    const std::size_t jldPairs = mesh::selfIntersectingPairs(jldOut, indices, 0.003, crease);
    const std::size_t lbsPairs = mesh::selfIntersectingPairs(lbsOut, indices, 0.003, crease);
    EXPECT_EQ(jldPairs, 0u) << angle;
    EXPECT_LE(jldPairs, lbsPairs) << angle;
  }
}

// The formulas' edge cases: no forearm share, no group, a NaN leave the shares as they are; the
// smoothed share is 0 and 1 at its ends and stays within them.
TEST(JldCrease, WristShareFormulasEdgeCases) {
  namespace f = jld::formulas;
  EXPECT_EQ(f::wristGroupScale(0.0f, 1.0f, 5.0f), 1.0f);
  EXPECT_EQ(f::wristGroupScale(1.0f, 0.0f, 0.0f), 1.0f);
  EXPECT_EQ(f::wristGroupScale(std::nanf(""), 1.0f, 5.0f), 1.0f);
  EXPECT_FLOAT_EQ(f::wristGroupScale(1.0f, 1.0f, 5.0f), 0.2f);  // five shares of 1 count as one
  EXPECT_FLOAT_EQ(f::wristGroupScale(0.5f, 1.0f, 5.0f), 0.6f);  // halfway, as the forearm takes half part
  EXPECT_EQ(f::smoothstep01(0.0f), 0.0f);
  EXPECT_EQ(f::smoothstep01(1.0f), 1.0f);
  EXPECT_EQ(f::smoothstep01(-2.0f), 0.0f);
  EXPECT_EQ(f::smoothstep01(3.0f), 1.0f);
  EXPECT_FLOAT_EQ(f::smoothstep01(0.5f), 0.5f);
}

}  // namespace
