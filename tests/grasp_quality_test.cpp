// The force-closure quality (grasp/grasp_quality.h): the epsilon metric on grasps whose answer is
// known, each force-closure epsilon checked against an independent computation (every hyperplane
// through six of the wrenches with all the others on one side: the hull's facets found without a
// hull program), and the cases that cannot be force closure.
#include "grasp/grasp_quality.h"
#include "mesh/primitives.h"

#include <gtest/gtest.h>

#include <Imath/ImathMatrix.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace hf::grasp {
namespace {

using Wrench = std::array<double, 6>;
constexpr double kPi = 3.14159265358979323846;
constexpr double kRadius = 0.04;  // a 4 cm ball about the origin

// The distance from the origin to the boundary of the wrenches' hull when the origin is inside,
// without building a hull: every 6 of the wrenches that span a hyperplane n . w = 1 (not through the
// origin) whose other wrenches all lie on the origin's side of it (n . w <= 1) carry a facet of the
// hull, and epsilon is the least 1 / |n| of those. Exact, and slow: C(wrenches, 6) solves.
double bruteForceEpsilon(const std::vector<Wrench>& wrenches) {
  const int count = static_cast<int>(wrenches.size());
  double best = std::numeric_limits<double>::infinity();
  int pick[6] = {0, 1, 2, 3, 4, 5};
  while (true) {
    // Solve A n = 1 with A's rows the six picked wrenches (Gaussian elimination, partial pivoting).
    double a[6][7];
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 6; ++c) a[r][c] = wrenches[static_cast<std::size_t>(pick[r])][static_cast<std::size_t>(c)];
      a[r][6] = 1.0;
    }
    bool singular = false;
    for (int c = 0; c < 6 && !singular; ++c) {
      int pivot = c;
      for (int r = c + 1; r < 6; ++r)
        if (std::abs(a[r][c]) > std::abs(a[pivot][c])) pivot = r;
      if (std::abs(a[pivot][c]) < 1e-12) {
        singular = true;
        break;
      }
      std::swap(a[c], a[pivot]);
      for (int r = 0; r < 6; ++r) {
        if (r == c) continue;
        const double f = a[r][c] / a[c][c];
        for (int k = c; k < 7; ++k) a[r][k] -= f * a[c][k];
      }
    }
    if (!singular) {
      Wrench n;
      for (int r = 0; r < 6; ++r) n[static_cast<std::size_t>(r)] = a[r][6] / a[r][r];
      bool supporting = true;
      for (const Wrench& w : wrenches) {
        double dot = 0;
        for (int k = 0; k < 6; ++k) dot += n[static_cast<std::size_t>(k)] * w[static_cast<std::size_t>(k)];
        if (dot > 1.0 + 1e-9) {
          supporting = false;
          break;
        }
      }
      if (supporting) {
        double length = 0;
        for (double c : n) length += c * c;
        best = std::min(best, 1.0 / std::sqrt(length));
      }
    }
    // The next 6-subset in lexicographic order.
    int i = 5;
    while (i >= 0 && pick[i] == count - 6 + i) --i;
    if (i < 0) break;
    ++pick[i];
    for (int j = i + 1; j < 6; ++j) pick[j] = pick[j - 1] + 1;
  }
  return best;
}

GraspContact onBall(double polar, double azimuth) {
  const Vec3d n(std::sin(polar) * std::cos(azimuth), std::cos(polar), std::sin(polar) * std::sin(azimuth));
  return {n * kRadius, n};
}

const WrenchReference kBall{Vec3d(0.0), kRadius};

std::vector<GraspContact> equator(int count) {
  std::vector<GraspContact> contacts;
  for (int i = 0; i < count; ++i) contacts.push_back(onBall(kPi / 2, 2 * kPi * i / count));
  return contacts;
}

std::vector<GraspContact> tetrahedron() {
  const double a = 1.0 / std::sqrt(3.0);
  std::vector<GraspContact> contacts;
  for (const Vec3d& v : {Vec3d(a, a, a), Vec3d(a, -a, -a), Vec3d(-a, a, -a), Vec3d(-a, -a, a)}) contacts.push_back({v * kRadius, v});
  return contacts;
}

TEST(GraspQuality, ThreeContactsRoundTheEquatorAreForceClosure) {
  const std::vector<GraspContact> contacts = equator(3);
  const GraspQuality q = graspQuality(contacts, kBall);
  EXPECT_TRUE(q.forceClosure) << q.reason;
  EXPECT_EQ(q.wrenches, 3 * kDefaultConeEdges);
  EXPECT_GT(q.facets, 0);
  EXPECT_TRUE(q.reason.empty());
  const double expected = bruteForceEpsilon(edgeWrenches(contacts, kBall));
  EXPECT_GT(expected, 0);
  EXPECT_NEAR(q.epsilon, expected, 1e-9) << "brute force " << expected;
}

TEST(GraspQuality, TetrahedralContactsAreForceClosureWithTheIndependentEpsilon) {
  const std::vector<GraspContact> contacts = tetrahedron();
  const GraspQuality q = graspQuality(contacts, kBall);
  ASSERT_TRUE(q.forceClosure) << q.reason;
  const double expected = bruteForceEpsilon(edgeWrenches(contacts, kBall));
  EXPECT_NEAR(q.epsilon, expected, 1e-9) << "brute force " << expected;
  // Four contacts round the ball hold it better than three in a plane.
  EXPECT_GT(q.epsilon, graspQuality(equator(3), kBall).epsilon);
}

TEST(GraspQuality, MoreFrictionGivesALargerEpsilon) {
  const double low = graspQuality(tetrahedron(), kBall, {.friction = 0.3}).epsilon;
  const double mid = graspQuality(tetrahedron(), kBall, {.friction = 0.5}).epsilon;
  const double high = graspQuality(tetrahedron(), kBall, {.friction = 1.0}).epsilon;
  EXPECT_LT(low, mid);
  EXPECT_LT(mid, high);
}

TEST(GraspQuality, TwoAntipodalPointContactsAreNotForceClosure) {
  // Nothing resists a torque about the line through the two contacts: every wrench has zero torque
  // about it, so the wrenches lie in a 5-D flat.
  const std::vector<GraspContact> contacts = {onBall(kPi / 2, 0), onBall(kPi / 2, kPi)};
  const GraspQuality q = graspQuality(contacts, kBall);
  EXPECT_FALSE(q.forceClosure);
  EXPECT_EQ(q.epsilon, 0);
  EXPECT_EQ(q.wrenches, 16);
  EXPECT_NE(q.reason.find("flat"), std::string::npos) << q.reason;
}

TEST(GraspQuality, ContactsAllOnOneSideAreNotForceClosure) {
  // Four contacts within 30 degrees of the top: every push has a downward component that the
  // friction cones (26.6 degrees wide at 0.5) cannot turn, so no contact force can lift the ball.
  std::vector<GraspContact> contacts;
  for (int i = 0; i < 4; ++i) contacts.push_back(onBall(kPi / 6, kPi / 2 * i));
  const GraspQuality q = graspQuality(contacts, kBall);
  EXPECT_FALSE(q.forceClosure);
  EXPECT_LT(q.epsilon, 0);
  EXPECT_NE(q.reason.find("outside"), std::string::npos) << q.reason;
}

TEST(GraspQuality, FrictionlessContactsAreNeverForceClosureWithFewerThanSeven) {
  const GraspQualityOptions frictionless{.friction = 0.0};
  for (int count = 1; count <= 6; ++count) {
    std::vector<GraspContact> contacts = equator(count);
    const GraspQuality q = graspQuality(contacts, kBall, frictionless);
    EXPECT_FALSE(q.forceClosure) << count;
    EXPECT_EQ(q.wrenches, count) << "one wrench per frictionless contact";
    EXPECT_FALSE(q.reason.empty());
  }
  // And on a ball never at all: every normal passes through the centre, so no torque.
  std::vector<GraspContact> many;
  for (int i = 0; i < 12; ++i) many.push_back(onBall(0.3 + 0.2 * i, 0.9 * i));
  const GraspQuality q = graspQuality(many, kBall, frictionless);
  EXPECT_FALSE(q.forceClosure);
  EXPECT_NE(q.reason.find("flat"), std::string::npos) << q.reason;
}

TEST(GraspQuality, ASingleContactOrNoneSaysSo) {
  EXPECT_EQ(graspQuality({}, kBall).reason, "no contact");
  const std::vector<GraspContact> one = {onBall(1, 1)};
  const GraspQuality q = graspQuality(one, kBall);
  EXPECT_FALSE(q.forceClosure);
  EXPECT_EQ(q.reason, "a single contact");
}

TEST(GraspQuality, TheSameUnderARotationAndATranslationOfTheWholeGrasp) {
  // 32 cone edges: the cones' linearisation turns with the world's axes (GraspIt's tangent rule),
  // not with the grasp; with 32 edges that changes the cones by at most 1 - cos(pi / 32) = 0.5 %.
  const GraspQualityOptions fine{.friction = 0.5, .coneEdges = 32};
  const std::vector<GraspContact> contacts = tetrahedron();
  const GraspQuality base = graspQuality(contacts, kBall, fine);
  ASSERT_TRUE(base.forceClosure) << base.reason;
  Imath::M44d rotation;
  rotation.setEulerAngles(Vec3d(0.7, -1.1, 0.4));
  const Vec3d shift(0.3, 1.2, -0.5);
  std::vector<GraspContact> moved;
  for (const GraspContact& c : contacts) {
    Vec3d p, n;
    rotation.multVecMatrix(c.point, p);
    rotation.multDirMatrix(c.normal, n);
    moved.push_back({p + shift, n.normalized()});
  }
  const GraspQuality turned = graspQuality(moved, {shift, kRadius}, fine);
  ASSERT_TRUE(turned.forceClosure) << turned.reason;
  EXPECT_NEAR(turned.epsilon, base.epsilon, 0.01 * base.epsilon);
  // A translation alone changes nothing (the tangents depend only on the normals).
  std::vector<GraspContact> shifted;
  for (const GraspContact& c : contacts) shifted.push_back({c.point + shift, c.normal});
  EXPECT_NEAR(graspQuality(shifted, {shift, kRadius}, fine).epsilon, base.epsilon, 1e-9);
}

TEST(GraspQuality, RefusesBadInput) {
  std::vector<GraspContact> contacts = tetrahedron();
  contacts[2].normal = Vec3d(std::nan(""), 0, 1);
  GraspQuality q = graspQuality(contacts, kBall);
  EXPECT_FALSE(q.forceClosure);
  EXPECT_EQ(q.epsilon, 0);
  EXPECT_NE(q.reason.find("contact 2: its normal is not finite"), std::string::npos) << q.reason;
  contacts = tetrahedron();
  contacts[1].normal = Vec3d(0.0);
  q = graspQuality(contacts, kBall);
  EXPECT_NE(q.reason.find("contact 1: its normal is not of unit length"), std::string::npos) << q.reason;
  contacts = tetrahedron();
  contacts[0].point.x = std::numeric_limits<double>::infinity();
  EXPECT_NE(graspQuality(contacts, kBall).reason.find("contact 0: its point is not finite"), std::string::npos);
  EXPECT_NE(graspQuality(tetrahedron(), kBall, {.friction = -0.1}).reason.find("friction"), std::string::npos);
  EXPECT_NE(graspQuality(tetrahedron(), kBall, {.friction = 0.5, .coneEdges = 2}).reason.find("edges"), std::string::npos);
  EXPECT_NE(graspQuality(tetrahedron(), {Vec3d(0.0), 0.0}).reason.find("length scale"), std::string::npos);
  EXPECT_FALSE(graspQuality(tetrahedron(), {Vec3d(0.0), 0.0}).forceClosure);
}

TEST(GraspQuality, QhullPrintsNothingOnDegenerateInput) {
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  const std::vector<GraspContact> contacts = {onBall(kPi / 2, 0), onBall(kPi / 2, kPi)};
  EXPECT_FALSE(graspQuality(contacts, kBall).forceClosure);
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

TEST(GraspQuality, ObjectReferenceIsTheCentreOfMassAndTheLargestRadius) {
  mesh::TriangleMesh box = mesh::makeBox(Vec3f(0.02f, 0.04f, 0.06f));
  for (Vec3f& p : box.positions) p += Vec3f(1.0f, 2.0f, 3.0f);
  const WrenchReference reference = objectReference(box.positions, box.indices);
  EXPECT_NEAR(reference.centre.x, 1.0, 1e-6);
  EXPECT_NEAR(reference.centre.y, 2.0, 1e-6);
  EXPECT_NEAR(reference.centre.z, 3.0, 1e-6);
  EXPECT_NEAR(reference.lengthScale, 0.5 * std::sqrt(0.02 * 0.02 + 0.04 * 0.04 + 0.06 * 0.06), 1e-6);
  // A ball's reference: its centre and its radius (the vertices lie on it).
  const mesh::TriangleMesh ball = mesh::makeSphere(0.03f, 32);
  const WrenchReference ballReference = objectReference(ball.positions, ball.indices);
  EXPECT_NEAR(ballReference.centre.length(), 0.0, 1e-6);
  EXPECT_NEAR(ballReference.lengthScale, 0.03, 1e-6);
  EXPECT_EQ(objectReference({}, {}).lengthScale, 1.0);
}

}  // namespace
}  // namespace hf::grasp
