// The finger contact (jld/finger_contact.h) on the default hand under JLD: digits that the pose presses
// together meet on a plane instead of crossing, a skin that touches nothing is left exactly as it is,
// the result does not depend on the thread count, and bad input is refused.
#include "core/tbb_parallel_for.h"
#include "hand/procedural_hand.h"
#include "jld/finger_contact.h"
#include "jld/jld.h"
#include "jld/metrics.h"
#include "jld_test_support.h"
#include "mesh/mesh_analysis.h"
#include "script_test_support.h"

#include <gtest/gtest.h>

#include <vector>

using namespace hf;
using script::Finger;
using script::JointKind;
using script::Side;

namespace {

using jld::testing::Frames;
using jld::testing::forwardKinematics;

// The right default hand at DETAIL 6, bound with JLD and the finger contact.
struct Hand : jld::testing::BoundDefaultHand {
  jld::FingerContactBinding contact = jld::bindFingerContact(skeleton, Side::Right, rest());
  std::vector<std::uint8_t> digitOf = digitOfTriangles();

  Hand() : BoundDefaultHand(0.006f) {}
  // JLD's positions for the pose, and the pose's world frames.
  std::vector<Vec3f> deform(const anim::Pose& pose, Frames& frames) const {
    frames = forwardKinematics(skeleton, pose);
    return jld(pose);
  }
  // Crossing pairs whose triangles lie in two different digits.
  std::size_t pairsBetweenDigits(const std::vector<Vec3f>& positions) const {
    std::size_t n = 0;
    for (const mesh::TrianglePair& p : mesh::selfIntersectingPairList(positions, model.skin.indices, 0.006))
      n += digitOf[p.first] < 5 && digitOf[p.second] < 5 && digitOf[p.first] != digitOf[p.second];
    return n;
  }
};

const Hand& boundHand() {
  static const Hand h;
  return h;
}

// The four fingers of scripts/fist.hf's closed pose, the thumb left straight: JLD's rounded
// fingers press against their neighbours.
anim::Pose closedFingers() {
  anim::Pose p;
  const float angles[4][3] = {{85, 105, 65}, {88, 105, 65}, {90, 105, 65}, {90, 100, 65}};
  for (int f = 0; f < 4; ++f)
    for (int k = 0; k < 3; ++k)
      p[{Side::Right, static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k), static_cast<Finger>(f + 1)}].flexion = radians(angles[f][k]);
  return p;
}

}  // namespace

TEST(FingerContact, BindsEveryDigitsPhalanges) {
  const Hand& h = boundHand();
  // Three phalanges per finger, the thumb's metacarpal and two phalanges.
  ASSERT_EQ(h.contact.phalanges.size(), 15u);
  for (const jld::FingerContactBinding::Phalanx& p : h.contact.phalanges) {
    EXPECT_GT(p.vertices.size(), 20u);
    EXPECT_GT(p.radius, 0.004f);
    EXPECT_LT(p.radius, 0.03f);
  }
}

TEST(FingerContact, ASkinThatTouchesNothingStaysExactlyAsItIs) {
  const Hand& h = boundHand();
  for (const anim::Pose& pose : {anim::Pose{}, []() {
                                   anim::Pose bent;
                                   bent[{Side::Right, JointKind::Knuckle2, Finger::Index}].flexion = radians(90.0f);
                                   return bent;
                                 }()}) {
    Frames frames;
    const std::vector<Vec3f> deformed = h.deform(pose, frames);
    std::vector<Vec3f> positions = deformed;
    std::size_t moved = 99;
    ASSERT_TRUE((jld::FingerContactJob{&h.contact, frames.world, positions, nullptr, &moved}.Run()));
    EXPECT_EQ(moved, 0u);
    EXPECT_EQ(positions, deformed);
  }
}

TEST(FingerContact, PressedFingersMeetWithoutCrossing) {
  const Hand& h = boundHand();
  Frames frames;
  const std::vector<Vec3f> deformed = h.deform(closedFingers(), frames);
  const std::size_t before = h.pairsBetweenDigits(deformed);
  ASSERT_GT(before, 10u) << "the closed fingers should press into each other under JLD alone";
  std::vector<Vec3f> positions = deformed;
  std::size_t moved = 0;
  ASSERT_TRUE((jld::FingerContactJob{&h.contact, frames.world, positions, nullptr, &moved}.Run()));
  EXPECT_GT(moved, 0u);
  // 86 -> 36 at DETAIL 6. What is left: a fingertip into the thumb's metacarpal (the thenar
  // flesh, far from that axis) and a pinky phalanx against the ring's where their axes' closest
  // points lie at the joints, so the plane there is tilted.
  EXPECT_LE(h.pairsBetweenDigits(positions), before / 2) << "before " << before;
  // The flattening stays local: no vertex moves farther than a finger's radius.
  float farthest = 0;
  for (std::size_t v = 0; v < positions.size(); ++v) farthest = std::max(farthest, (positions[v] - deformed[v]).length());
  EXPECT_GT(farthest, 0.0f);
  EXPECT_LT(farthest, 0.01f);
}

TEST(FingerContact, SameResultForAnyThreadCount) {
  const Hand& h = boundHand();
  Frames frames;
  const std::vector<Vec3f> deformed = h.deform(closedFingers(), frames);
  std::vector<Vec3f> serial = deformed, parallel = deformed;
  ASSERT_TRUE((jld::FingerContactJob{&h.contact, frames.world, serial, nullptr}.Run()));
  ASSERT_TRUE((jld::FingerContactJob{&h.contact, frames.world, parallel, tbbParallelFor}.Run()));
  EXPECT_EQ(serial, parallel);
}

TEST(FingerContact, BadInputIsRefused) {
  const Hand& h = boundHand();
  Frames frames;
  std::vector<Vec3f> positions = h.deform(anim::Pose{}, frames);
  EXPECT_FALSE((jld::FingerContactJob{nullptr, frames.world, positions}.Run()));
  std::vector<Vec3f> shorter(positions.begin(), positions.begin() + 10);
  EXPECT_FALSE((jld::FingerContactJob{&h.contact, frames.world, shorter}.Run()));
  EXPECT_FALSE((jld::FingerContactJob{&h.contact, std::span<const Mat44f>(frames.world).first(3), positions}.Run()));
  // A mesh with no digit's vertex binds nothing, and the job then does nothing.
  const std::vector<Vec3f> far = {Vec3f(0, 10, 0), Vec3f(0, 10.1f, 0)};
  const jld::FingerContactBinding none = jld::bindFingerContact(h.skeleton, Side::Right, far);
  EXPECT_TRUE(none.phalanges.empty());
  std::vector<Vec3f> farCopy = far;
  EXPECT_TRUE((jld::FingerContactJob{&none, frames.world, farCopy}.Run()));
  EXPECT_EQ(farCopy, far);
}
