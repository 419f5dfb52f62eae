// Tests of the procedural default hand (hand/procedural_hand.h): topology (closed, manifold,
// oriented, no degenerate or intersecting triangles), the mirror symmetry of LEFT and RIGHT,
// stable counts and landmark numbers, plausible dimensions, separate fingers, the nails and LOD.
#include "mesh/isosurface_tetra.h"
#include "mesh/mesh_analysis.h"
#include "hand/procedural_hand.h"
#include "landmark_checks.h"
#include "script/program.h"
#include "skeleton/skeleton.h"

#include <embree3/rtcore.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace hf::hand {
namespace {

using script::Finger;
using script::JointKind;
using script::JointRef;
using script::Side;

Vec3d toDouble(const Vec3f& v) { return Vec3d(v.x, v.y, v.z); }

const skeleton::Skeleton& defaultSkeleton() {
  static const skeleton::Skeleton skeleton = skeleton::buildDefaultSkeleton(script::Program{});
  return skeleton;
}

const HandModel& hand(Side side) {
  static const HandModel right = buildDefaultHand(defaultSkeleton(), Side::Right);
  static const HandModel left = buildDefaultHand(defaultSkeleton(), Side::Left);
  return side == Side::Right ? right : left;
}

// Other levels of detail than the default 3 mm (HandModelOptions::cellSize), each built once:
// coarser (6 mm) and finer (1.5 mm, the former default, for close-ups; the slowest build here).
HandModel buildRightHandAt(float cellSize) {
  HandModelOptions options;
  options.cellSize = cellSize;
  return buildDefaultHand(defaultSkeleton(), Side::Right, options);
}
const HandModel& coarseHand() {
  static const HandModel coarse = buildRightHandAt(0.006f);
  return coarse;
}
const HandModel& fineHand() {
  static const HandModel fine = buildRightHandAt(0.0015f);
  return fine;
}

Vec3f jointPosition(Side side, JointKind kind, Finger finger = Finger::Index) {
  const int index = defaultSkeleton().jointOf(JointRef{side, kind, finger});
  EXPECT_GE(index, 0);
  return defaultSkeleton().joints[static_cast<std::size_t>(index)].restPosition;
}
Vec3f tipPosition(Side side, Finger finger) {
  return defaultSkeleton().joints[static_cast<std::size_t>(defaultSkeleton().tipOf(side, finger))].restPosition;
}

// ---- Topology ----------------------------------------------------------------------------------------

// Every directed edge once, and its reverse once: each undirected edge is shared by exactly two
// consistently oriented triangles. Also: no repeated indices, no (near) zero-area triangle.
void expectClosedManifold(const mesh::TriangleMesh& mesh) {
  ASSERT_GT(mesh.triangleCount(), 0u);
  ASSERT_EQ(mesh.indices.size() % 3, 0u);
  std::vector<std::uint64_t> directed;
  directed.reserve(mesh.indices.size());
  std::size_t degenerate = 0, repeated = 0;
  for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
    const std::array<std::uint32_t, 3> v = {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
    for (std::uint32_t i : v) ASSERT_LT(i, mesh.positions.size());
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) ++repeated;
    const Vec3d a = toDouble(mesh.positions[v[0]]);
    const double area = 0.5 * ((toDouble(mesh.positions[v[1]]) - a) % (toDouble(mesh.positions[v[2]]) - a)).length();
    if (!(area > 1e-12)) ++degenerate;
    for (int e = 0; e < 3; ++e)
      directed.push_back(std::uint64_t(v[static_cast<std::size_t>(e)]) << 32 | v[static_cast<std::size_t>((e + 1) % 3)]);
  }
  EXPECT_EQ(repeated, 0u);
  EXPECT_EQ(degenerate, 0u);
  std::sort(directed.begin(), directed.end());
  EXPECT_EQ(std::adjacent_find(directed.begin(), directed.end()), directed.end()) << "a directed edge appears twice";
  std::size_t unmatched = 0;
  for (std::uint64_t e : directed) {
    const std::uint64_t reverse = (e << 32) | (e >> 32);
    if (!std::binary_search(directed.begin(), directed.end(), reverse)) ++unmatched;
  }
  EXPECT_EQ(unmatched, 0u) << "boundary or inconsistently oriented edges";
  // Every vertex is used.
  std::vector<char> used(mesh.positions.size(), 0);
  for (std::uint32_t i : mesh.indices) used[i] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0);
}

// Pairs of triangles sharing no vertex that intersect (mesh/mesh_analysis.h).
std::size_t selfIntersections(const mesh::TriangleMesh& mesh, double cell) {
  return mesh::selfIntersectingPairs(mesh.positions, mesh.indices, cell);
}

// ---- Embree: rays against the skin ------------------------------------------------------------------

class SkinScene {
 public:
  explicit SkinScene(const mesh::TriangleMesh& mesh) {
    device_ = rtcNewDevice("threads=1");
    scene_ = rtcNewScene(device_);
    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                 3 * sizeof(float), mesh.positions.size()));
    auto* indices = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                        3 * sizeof(std::uint32_t), mesh.triangleCount()));
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) std::memcpy(vertices + 3 * i, &mesh.positions[i], 3 * sizeof(float));
    std::memcpy(indices, mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t));
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene_);
  }
  ~SkinScene() {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }
  SkinScene(const SkinScene&) = delete;
  SkinScene& operator=(const SkinScene&) = delete;

  // The distance to the first hit from `origin` along unit `direction` beyond `tnear`, or infinity.
  float hit(const Vec3f& origin, const Vec3f& direction, float tnear = 0, float tfar = 10) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh{};
    rh.ray.org_x = origin.x;
    rh.ray.org_y = origin.y;
    rh.ray.org_z = origin.z;
    rh.ray.dir_x = direction.x;
    rh.ray.dir_y = direction.y;
    rh.ray.dir_z = direction.z;
    rh.ray.tnear = tnear;
    rh.ray.tfar = tfar;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &context, &rh);
    return rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? std::numeric_limits<float>::infinity() : rh.ray.tfar;
  }
  // Crossings along the ray: odd means `origin` is inside.
  int crossings(const Vec3f& origin, const Vec3f& direction) const {
    int count = 0;
    float t = 0;
    for (;;) {
      const float next = hit(origin, direction, t);
      if (!std::isfinite(next) || count > 1000) return count;
      ++count;
      t = next + 1e-6f;
    }
  }

 private:
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
};

// ---- Tests ------------------------------------------------------------------------------------------------

constexpr std::array<Side, 2> kSides = {Side::Right, Side::Left};

TEST(HandMesh, SkinIsClosedManifoldAndOutward) {
  for (Side side : kSides) {
    SCOPED_TRACE(side == Side::Right ? "RIGHT" : "LEFT");
    const mesh::TriangleMesh& skin = hand(side).skin;
    expectClosedManifold(skin);
    EXPECT_GT(mesh::signedVolume(skin), 0.0);
    // The arm and hand hold about 3.5 litres (upper arm + forearm + hand).
    EXPECT_GT(mesh::signedVolume(skin), 0.0025);
    EXPECT_LT(mesh::signedVolume(skin), 0.0045);
  }
}

TEST(HandMesh, NormalsAreUnitAndPointAwayFromTheBones) {
  for (Side side : kSides) {
    SCOPED_TRACE(side == Side::Right ? "RIGHT" : "LEFT");
    const mesh::TriangleMesh& skin = hand(side).skin;
    ASSERT_EQ(skin.normals.size(), skin.positions.size());
    // The bones of this side: each joint to its parent (the root excluded).
    std::vector<std::pair<Vec3d, Vec3d>> bones;
    const std::string prefix = side == Side::Right ? "RIGHT." : "LEFT.";
    for (const skeleton::SkeletonJoint& j : defaultSkeleton().joints) {
      if (j.parent <= 0 || j.name.rfind(prefix, 0) != 0) continue;
      bones.emplace_back(toDouble(defaultSkeleton().joints[static_cast<std::size_t>(j.parent)].restPosition), toDouble(j.restPosition));
    }
    ASSERT_EQ(bones.size(), 22u);
    std::size_t outward = 0;
    for (std::size_t v = 0; v < skin.positions.size(); ++v) {
      ASSERT_NEAR(skin.normals[v].length(), 1.0f, 1e-5f);
      const Vec3d p = toDouble(skin.positions[v]);
      Vec3d nearest(0, 0, 0);
      double best = 1e30;
      for (const auto& [a, b] : bones) {
        const double t = std::clamp(((p - a) ^ (b - a)) / ((b - a) ^ (b - a)), 0.0, 1.0);
        const Vec3d q = a + (b - a) * t;
        if ((p - q).length2() < best) {
          best = (p - q).length2();
          nearest = q;
        }
      }
      if ((toDouble(skin.normals[v]) ^ (p - nearest)) > 0) ++outward;
    }
    EXPECT_GT(static_cast<double>(outward), 0.99 * static_cast<double>(skin.positions.size()));
  }
}

TEST(HandMesh, NoSelfIntersections) {
  EXPECT_EQ(selfIntersections(hand(Side::Right).skin, 0.006), 0u);
  EXPECT_EQ(selfIntersections(hand(Side::Left).skin, 0.006), 0u);
}

TEST(HandMesh, StableCountsAndLandmarks) {
  const HandModel& right = hand(Side::Right);
  EXPECT_EQ(right.skin.positions.size(), 15936u);
  EXPECT_EQ(right.skin.triangleCount(), 31868u);
  EXPECT_EQ(right.nails.positions.size(), 990u);
  EXPECT_EQ(right.nails.triangleCount(), 1960u);
  const std::vector<std::pair<std::string, std::uint32_t>> expected = {
    {"THUMB_TIP", 14999},
    {"THUMB_PAD1", 8537},
    {"THUMB_PAD2", 11757},
    {"THUMB_PAD3", 13164},
    {"THUMB_KNUCKLE1", 11837},
    {"THUMB_KNUCKLE2", 13233},
    {"THUMB_KNUCKLE3", 13539},
    {"THUMB_RADIAL", 15007},
    {"THUMB_ULNAR", 13441},
    {"INDEX_TIP", 9605},
    {"INDEX_PAD1", 9265},
    {"INDEX_PAD2", 9229},
    {"INDEX_PAD3", 10092},
    {"INDEX_KNUCKLE1", 15273},
    {"INDEX_KNUCKLE2", 9245},
    {"INDEX_KNUCKLE3", 14618},
    {"INDEX_RADIAL", 14810},
    {"INDEX_ULNAR", 9182},
    {"MIDDLE_TIP", 6435},
    {"MIDDLE_PAD1", 6532},
    {"MIDDLE_PAD2", 6475},
    {"MIDDLE_PAD3", 6761},
    {"MIDDLE_KNUCKLE1", 6556},
    {"MIDDLE_KNUCKLE2", 6496},
    {"MIDDLE_KNUCKLE3", 14316},
    {"MIDDLE_RADIAL", 7057},
    {"MIDDLE_ULNAR", 5721},
    {"RING_TIP", 3582},
    {"RING_PAD1", 4080},
    {"RING_PAD2", 4049},
    {"RING_PAD3", 3597},
    {"RING_KNUCKLE1", 4461},
    {"RING_KNUCKLE2", 4060},
    {"RING_KNUCKLE3", 3603},
    {"RING_RADIAL", 4355},
    {"RING_ULNAR", 2459},
    {"PINKY_TIP", 145},
    {"PINKY_PAD1", 13773},
    {"PINKY_PAD2", 507},
    {"PINKY_PAD3", 490},
    {"PINKY_KNUCKLE1", 1499},
    {"PINKY_KNUCKLE2", 909},
    {"PINKY_KNUCKLE3", 499},
    {"PINKY_RADIAL", 13746},
    {"PINKY_ULNAR", 16},
    {"PALM_CENTER", 5894},
    {"BACK_CENTER", 6241},
    {"WRIST_TOP", 15532},
    {"WRIST_BOTTOM", 6867},
  };
  ASSERT_EQ(right.landmarks.size(), 49u);
  const std::vector<std::string> names = landmarkNames();
  ASSERT_EQ(names.size(), right.landmarks.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(right.landmarks[i].name, names[i]);
    EXPECT_LT(right.landmarks[i].vertex, right.skin.positions.size());
  }
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(right.landmarks[i].name, expected[i].first);
    EXPECT_EQ(right.landmarks[i].vertex, expected[i].second) << expected[i].first;
  }
  EXPECT_EQ(findLandmark(right, "INDEX_TIP"), static_cast<long>(right.landmarks[9].vertex));
  EXPECT_EQ(findLandmark(right, "NOSE"), -1);
}

TEST(HandMesh, LeftIsTheMirrorImageOfRight) {
  const HandModel& right = hand(Side::Right);
  const HandModel& left = hand(Side::Left);
  ASSERT_EQ(left.skin.positions.size(), right.skin.positions.size());
  ASSERT_EQ(left.skin.indices.size(), right.skin.indices.size());
  for (std::size_t v = 0; v < right.skin.positions.size(); ++v) {
    const Vec3f& r = right.skin.positions[v];
    ASSERT_EQ(left.skin.positions[v], Vec3f(-r.x, r.y, r.z)) << v;
    const Vec3f& n = right.skin.normals[v];
    ASSERT_EQ(left.skin.normals[v], Vec3f(-n.x, n.y, n.z)) << v;
  }
  for (std::size_t t = 0; t < right.skin.indices.size(); t += 3) {
    ASSERT_EQ(left.skin.indices[t], right.skin.indices[t]);
    ASSERT_EQ(left.skin.indices[t + 1], right.skin.indices[t + 2]);
    ASSERT_EQ(left.skin.indices[t + 2], right.skin.indices[t + 1]);
  }
  ASSERT_EQ(left.landmarks.size(), right.landmarks.size());
  for (std::size_t i = 0; i < right.landmarks.size(); ++i) {
    EXPECT_EQ(left.landmarks[i].name, right.landmarks[i].name);
    EXPECT_EQ(left.landmarks[i].vertex, right.landmarks[i].vertex);
  }
  ASSERT_EQ(left.nails.positions.size(), right.nails.positions.size());
  for (std::size_t v = 0; v < right.nails.positions.size(); ++v)
    EXPECT_EQ(left.nails.positions[v], Vec3f(-right.nails.positions[v].x, right.nails.positions[v].y, right.nails.positions[v].z));
  // The mirrored left hand lies around the skeleton's LEFT joints.
  EXPECT_GT(left.skin.positions[static_cast<std::size_t>(findLandmark(left, "PALM_CENTER"))].x, 0.1f);
}

TEST(HandMesh, BuildIsDeterministic) {
  const HandModel again = buildDefaultHand(defaultSkeleton(), Side::Right);
  const HandModel& first = hand(Side::Right);
  EXPECT_TRUE(again.skin.positions == first.skin.positions);
  EXPECT_TRUE(again.skin.normals == first.skin.normals);
  EXPECT_TRUE(again.skin.indices == first.skin.indices);
  EXPECT_TRUE(again.nails.positions == first.nails.positions);
  EXPECT_TRUE(again.nails.indices == first.nails.indices);
}

TEST(HandMesh, MaterialsAndNames) {
  const HandModel& right = hand(Side::Right);
  EXPECT_EQ(right.skin.material.baseColor, Color3f(0.80f, 0.58f, 0.47f));
  EXPECT_FLOAT_EQ(right.skin.material.roughness, 0.55f);
  EXPECT_LT(right.nails.material.roughness, right.skin.material.roughness);
  EXPECT_GT(right.nails.material.baseColor.x, right.nails.material.baseColor.z);  // pinkish
  EXPECT_EQ(right.skin.name, "right_hand_skin");
  EXPECT_EQ(hand(Side::Left).nails.name, "left_hand_nails");
}

TEST(HandMesh, PlausibleDimensions) {
  const mesh::TriangleMesh& skin = hand(Side::Right).skin;
  const Vec3f wrist = jointPosition(Side::Right, JointKind::Wrist);
  // Hand length: the wrist joint to the middle fingertip (the lowest point of the hanging hand).
  float lowest = 1e9f;
  for (const Vec3f& p : skin.positions) lowest = std::min(lowest, p.y);
  const float length = wrist.y - lowest;
  EXPECT_GT(length, 0.17f);
  EXPECT_LT(length, 0.21f);
  // Hand breadth across the metacarpal heads (the thumb, toward +Z and palmar, excluded: the
  // slice is taken at most 1.4 cm palmar of the wrist's plane).
  const float mcpY = jointPosition(Side::Right, JointKind::Knuckle1, Finger::Ring).y;
  float zmin = 1e9f, zmax = -1e9f;
  for (const Vec3f& p : skin.positions) {
    if (std::abs(p.y - mcpY) > 0.004f || p.x - wrist.x > 0.014f) continue;
    zmin = std::min(zmin, p.z);
    zmax = std::max(zmax, p.z);
  }
  EXPECT_GT(zmax - zmin, 0.07f);
  EXPECT_LT(zmax - zmin, 0.09f);

  // Finger thickness (dorsal to palmar, along X for the right hand) at mid proximal phalanx.
  SkinScene scene(skin);
  for (Finger finger : {Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky}) {
    const Vec3f mid = (jointPosition(Side::Right, JointKind::Knuckle1, finger) + jointPosition(Side::Right, JointKind::Knuckle2, finger)) * 0.5f;
    const float front = scene.hit(mid + Vec3f(-0.1f, 0, 0), Vec3f(1, 0, 0));
    const float back = scene.hit(mid + Vec3f(0.1f, 0, 0), Vec3f(-1, 0, 0));
    ASSERT_TRUE(std::isfinite(front) && std::isfinite(back));
    const float thickness = 0.2f - front - back;
    EXPECT_GT(thickness, 0.014f) << int(finger);
    EXPECT_LT(thickness, 0.022f) << int(finger);
  }
}

// Rays from dorsal (-X) to palmar through the gaps between neighbouring fingers, `along` (0: MCP,
// 1: PIP) the proximal phalanges, miss the skin; through the fingers they hit. And the point between
// the thumb's proximal phalanx and the index is outside.
void expectSeparateFingers(const mesh::TriangleMesh& skin, float along) {
  SkinScene scene(skin);
  auto at = [&](Finger finger) {
    return jointPosition(Side::Right, JointKind::Knuckle1, finger) * (1 - along) + jointPosition(Side::Right, JointKind::Knuckle2, finger) * along;
  };
  for (int f = 1; f < 4; ++f) {
    const auto a = static_cast<Finger>(f), b = static_cast<Finger>(f + 1);
    const Vec3f gap = (at(a) + at(b)) * 0.5f;
    EXPECT_FALSE(std::isfinite(scene.hit(gap + Vec3f(-0.1f, 0, 0), Vec3f(1, 0, 0)))) << "fingers " << f << " and " << f + 1;
    EXPECT_TRUE(std::isfinite(scene.hit(at(a) + Vec3f(-0.1f, 0, 0), Vec3f(1, 0, 0))));
  }
  const Vec3f thumb = (jointPosition(Side::Right, JointKind::Knuckle2, Finger::Thumb) + jointPosition(Side::Right, JointKind::Knuckle3, Finger::Thumb)) * 0.5f;
  const Vec3f index = jointPosition(Side::Right, JointKind::Knuckle2, Finger::Index);
  const Vec3f between = (thumb + index) * 0.5f;
  EXPECT_EQ(scene.crossings(between + Vec3f(-0.1f, 0, 0), Vec3f(1, 0, 0)) % 2, 0);
  EXPECT_EQ(scene.crossings(between, Vec3f(0, -1, 0)) % 2, 0) << "the point between thumb and index is outside";
}

TEST(HandMesh, FingersAreNotFused) {
  // The true middle-ring gap is narrow (2.2 mm at mid proximal phalanx, 2.7 mm at 60 %): at the
  // default 3 mm cells the polygonised web between them reaches 54 % of the proximal phalanx (35 %
  // at 1.5 mm), so the default is checked at 60 % and the 1.5 mm close-up level at mid phalanx.
  expectSeparateFingers(hand(Side::Right).skin, 0.6f);
  expectSeparateFingers(fineHand().skin, 0.5f);
}

TEST(HandMesh, NailsSitOnTheDorsalFingertips) {
  for (Side side : kSides) {
    SCOPED_TRACE(side == Side::Right ? "RIGHT" : "LEFT");
    const HandModel& model = hand(side);
    expectClosedManifold(model.nails);
    EXPECT_GT(mesh::signedVolume(model.nails), 0.0);
    SkinScene scene(model.skin);
    const std::size_t perNail = model.nails.positions.size() / 5;
    ASSERT_EQ(perNail * 5, model.nails.positions.size());
    const Vec3f palmar(side == Side::Right ? 1.0f : -1.0f, 0, 0);
    for (int f = 0; f < 5; ++f) {
      const auto finger = static_cast<Finger>(f);
      const Vec3f dip = jointPosition(side, JointKind::Knuckle3, finger), tip = tipPosition(side, finger);
      Vec3f centre(0, 0, 0);
      std::size_t outside = 0;
      for (std::size_t v = perNail * std::size_t(f); v < perNail * std::size_t(f + 1); ++v) {
        const Vec3f& p = model.nails.positions[v];
        centre += p / static_cast<float>(perNail);
        // Outside the skin: an even number of crossings along two directions.
        if (scene.crossings(p, Vec3f(0.267f, 0.535f, 0.802f)) % 2 == 0 && scene.crossings(p, Vec3f(-0.6f, 0.0f, 0.8f)) % 2 == 0) ++outside;
      }
      EXPECT_EQ(outside, perNail) << "nail " << f;
      // Near the tip, on the dorsal side of the distal phalanx axis.
      const Vec3f axis = (tip - dip).normalized();
      const float along = (centre - dip) ^ axis;
      EXPECT_GT(along, 0.4f * (tip - dip).length()) << f;
      EXPECT_LT(along, (tip - dip).length()) << f;
      const Vec3f offset = centre - (dip + axis * along);
      EXPECT_LT(offset.length(), 0.012f) << f;
      if (finger != Finger::Thumb) {
        EXPECT_LT(offset ^ palmar, -0.004f) << f;  // dorsal
      }
    }
  }
}

TEST(HandMesh, LandmarksAreWhereTheirNamesSay) {
  const HandModel& model = hand(Side::Right);
  auto position = [&](const char* name) {
    const long v = findLandmark(model, name);
    EXPECT_GE(v, 0) << name;
    return model.skin.positions[static_cast<std::size_t>(std::max(v, 0L))];
  };
  const Vec3f wrist = jointPosition(Side::Right, JointKind::Wrist);
  // Palmar is +X for the right hand.
  EXPECT_GT(position("PALM_CENTER").x - wrist.x, 0.01f);
  EXPECT_LT(position("BACK_CENTER").x - wrist.x, -0.005f);
  EXPECT_LT(position("WRIST_TOP").x - wrist.x, -0.012f);
  EXPECT_GT(position("WRIST_BOTTOM").x - wrist.x, 0.012f);
  for (Finger finger : {Finger::Index, Finger::Middle, Finger::Ring, Finger::Pinky}) {
    const std::string name(script::kFingerNames[static_cast<std::size_t>(finger)]);
    const Vec3f tip = tipPosition(Side::Right, finger), dip = jointPosition(Side::Right, JointKind::Knuckle3, finger);
    const Vec3f pad = position((name + "_PAD3").c_str());
    EXPECT_GT(pad.x, dip.x + 0.004f) << name;  // palmar
    EXPECT_LT((pad - tip).length(), 0.016f) << name;
    // The end of the finger: within a cell (3 mm) of the TIP joint, which is on the skin.
    EXPECT_LT((position((name + "_TIP").c_str()) - tip).length(), 0.003f) << name;
    // The sides of the fingertip: radial is +Z for the right hand.
    EXPECT_GT(position((name + "_RADIAL").c_str()).z, tip.z + 0.004f) << name;
    EXPECT_LT(position((name + "_ULNAR").c_str()).z, tip.z - 0.004f) << name;
    for (int k = 1; k <= 3; ++k) {
      const Vec3f joint = jointPosition(Side::Right, static_cast<JointKind>(static_cast<int>(JointKind::Knuckle1) + k - 1), finger);
      const Vec3f knuckle = position((name + "_KNUCKLE" + std::to_string(k)).c_str());
      EXPECT_LT(knuckle.x, joint.x - 0.006f) << name << k;  // dorsal
      EXPECT_LT((knuckle - joint).length(), 0.02f) << name << k;
    }
  }
}

TEST(HandMesh, CoarserCellsGiveFewerTrianglesAndStillAClosedManifold) {
  const mesh::TriangleMesh& coarse = coarseHand().skin;  // 6 mm
  // Fewer, though not 4x fewer: the remesher's targets are capped on the arm (docs/hand_model.md).
  EXPECT_LT(coarse.triangleCount() * 2, hand(Side::Right).skin.triangleCount());
  EXPECT_EQ(coarse.triangleCount(), 13462u);
  expectClosedManifold(coarse);
  EXPECT_GT(mesh::signedVolume(coarse), 0.0025);
  EXPECT_EQ(selfIntersections(coarse, 0.012), 0u);
  EXPECT_EQ(coarseHand().landmarks.size(), 49u);
}

TEST(HandMesh, FinerCellsForCloseUpsAreStillAClosedManifoldWithoutIntersections) {
  const HandModel& fine = fineHand();  // 1.5 mm, the former default
  EXPECT_GT(fine.skin.triangleCount(), 2 * hand(Side::Right).skin.triangleCount());
  EXPECT_EQ(fine.skin.positions.size(), 32750u);
  EXPECT_EQ(fine.skin.triangleCount(), 65496u);
  expectClosedManifold(fine.skin);
  // The same arm and hand: the volume within 1 % of the default's.
  EXPECT_NEAR(mesh::signedVolume(fine.skin), mesh::signedVolume(hand(Side::Right).skin), 0.01 * mesh::signedVolume(hand(Side::Right).skin));
  EXPECT_EQ(selfIntersections(fine.skin, 0.003), 0u);
  // The nails do not depend on the cell size; the landmarks are renumbered but all there.
  EXPECT_TRUE(fine.nails.positions == hand(Side::Right).nails.positions);
  ASSERT_EQ(fine.landmarks.size(), 49u);
  for (const Landmark& landmark : fine.landmarks) EXPECT_LT(landmark.vertex, fine.skin.positions.size()) << landmark.name;
  EXPECT_EQ(findLandmark(fine, "INDEX_TIP"), 22390);
  EXPECT_EQ(findLandmark(fine, "PALM_CENTER"), 13703);
}

// The model's default level of detail is the script's (`HAND side DEFAULT` without DETAIL builds
// with cellSize = detailMillimetres * 0.001f), so the numbers pinned above are the scripts' numbers.
TEST(HandMesh, DefaultCellSizeIsTheScriptsDefaultDetail) {
  EXPECT_EQ(HandModelOptions{}.cellSize, script::HandDecl{}.detailMillimetres * 0.001f);
  EXPECT_EQ(HandModelOptions{}.cellSize, 0.003f);
}

TEST(HandMesh, RejectsBadOptions) {
  HandModelOptions options;
  options.cellSize = 0.0f;
  EXPECT_THROW(buildDefaultHand(defaultSkeleton(), Side::Right, options), std::invalid_argument);
  options.cellSize = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(buildDefaultHand(defaultSkeleton(), Side::Right, options), std::invalid_argument);
  options = {};
  options.armCellScale = 0.5f;
  EXPECT_THROW(buildDefaultHand(defaultSkeleton(), Side::Right, options), std::invalid_argument);
  EXPECT_THROW(buildDefaultHand(skeleton::Skeleton{}, Side::Right), std::invalid_argument);
}

// The polygoniser on its own: a sphere is closed and its vertices lie on it.
TEST(Isosurface, SphereIsClosedAndOnTheSurface) {
  mesh::IsoGrid grid;
  for (int i = -12; i <= 12; ++i) {
    grid.x.push_back(0.01 * i);
    grid.y.push_back(0.01 * i + 0.003 * (i > 0 ? i : 0));  // rectilinear: graded spacing
    grid.z.push_back(0.01 * i);
  }
  const mesh::TriangleMesh mesh = mesh::polygonizeTetrahedra(grid, [](const Vec3d& p) { return p.length() - 0.085; });
  expectClosedManifold(mesh);
  EXPECT_NEAR(mesh::signedVolume(mesh), 4.0 / 3.0 * kPi * std::pow(0.085, 3), 2e-5);
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    EXPECT_NEAR(mesh.positions[v].length(), 0.085f, 3e-4f);  // within the 2 % edge margin
    EXPECT_GT(mesh.normals[v] ^ mesh.positions[v].normalized(), 0.999f);
  }
  EXPECT_EQ(selfIntersections(mesh, 0.02), 0u);
  EXPECT_THROW(mesh::polygonizeTetrahedra(mesh::IsoGrid{}, [](const Vec3d&) { return 1.0; }), std::invalid_argument);
}


// Landmarks placed by the hand's geometry (hand/landmarks.h) exist and lie on their sides at every
// level of detail, from the default 3 mm to the coarsest 20 mm, on both sides; the left hand's are
// the right's numbers, and placeLandmarks finds the same on the mirrored mesh around the LEFT joints.
TEST(HandMesh, LandmarksAreOnTheirSidesAtEveryDetailAndLeftMirrorsRight) {
  for (const float mm : {3.0f, 6.0f, 12.0f, 20.0f}) {
    HandModelOptions options;
    options.cellSize = mm * 0.001f;  // as the script's DETAIL mm (20 * 0.001f is a little over 0.02f)
    const HandModel right = mm == 3.0f ? hand(Side::Right) : buildDefaultHand(defaultSkeleton(), Side::Right, options);
    const HandModel left = mm == 3.0f ? hand(Side::Left) : buildDefaultHand(defaultSkeleton(), Side::Left, options);
    const std::string label = "DETAIL " + std::to_string(mm);
    // Phalanges without skin of their own: none but at 20 mm, where the last phalanges are lost.
    const int missing = landmark_checks::expectLandmarksOnTheirSides(right.landmarks, right.skin, defaultSkeleton(), Side::Right, options.cellSize, label + " RIGHT");
    EXPECT_EQ(landmark_checks::expectLandmarksOnTheirSides(left.landmarks, left.skin, defaultSkeleton(), Side::Left, options.cellSize, label + " LEFT"), missing);
    if (mm < 20.0f) {
      EXPECT_EQ(missing, 0) << label;
    }
    const std::vector<Landmark> placedLeft = placeLandmarks(left.skin, defaultSkeleton(), Side::Left);
    ASSERT_EQ(placedLeft.size(), right.landmarks.size());
    for (std::size_t i = 0; i < right.landmarks.size(); ++i) {
      EXPECT_EQ(left.landmarks[i].vertex, right.landmarks[i].vertex) << label << " " << right.landmarks[i].name;
      EXPECT_EQ(placedLeft[i].vertex, right.landmarks[i].vertex) << label << " " << right.landmarks[i].name;
    }
    // Distinct vertices where the mesh is fine enough to tell them apart (at 12 and 20 mm a
    // phalanx is one or two cells long, and PAD3 and TIP may share a vertex).
    if (mm <= 6.0f) {
      for (std::size_t i = 0; i < right.landmarks.size(); ++i)
        for (std::size_t j = i + 1; j < right.landmarks.size(); ++j)
          EXPECT_NE(right.landmarks[i].vertex, right.landmarks[j].vertex) << label << " " << right.landmarks[i].name << " " << right.landmarks[j].name;
    }
  }
}

TEST(HandMesh, LandmarksNeedTheSidesJointsAndASkin) {
  EXPECT_TRUE(placeLandmarks(mesh::TriangleMesh{}, defaultSkeleton(), Side::Right).empty());
  // The root and the LEFT arm (they come first): no RIGHT joints.
  skeleton::Skeleton leftOnly = defaultSkeleton();
  leftOnly.joints.resize(1 + 3 + 5 * 4);
  ASSERT_EQ(leftOnly.joints.back().name, "LEFT.PINKY.TIP");
  try {
    placeLandmarks(hand(Side::Right).skin, leftOnly, Side::Right);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the skeleton lacks RIGHT.WRIST"), std::string::npos) << e.what();
  }
  // The other side's joints are not needed.
  const std::vector<Landmark> left = placeLandmarks(hand(Side::Left).skin, leftOnly, Side::Left);
  ASSERT_EQ(left.size(), 49u);
  EXPECT_EQ(left[9].vertex, hand(Side::Left).landmarks[9].vertex);
}

TEST(HandMesh, TheCoarsestDetailOfTheScriptsIsAccepted) {
  HandModelOptions options;
  options.cellSize = 20.0f * 0.001f;  // HAND RIGHT DEFAULT DETAIL 20, as app/shot.cpp computes it
  EXPECT_NO_THROW(buildDefaultHand(defaultSkeleton(), Side::Right, options));
  HandModelOptions tooCoarse;
  tooCoarse.cellSize = 0.0201f;
  EXPECT_THROW(buildDefaultHand(defaultSkeleton(), Side::Right, tooCoarse), std::invalid_argument);
}

}  // namespace
}  // namespace hf::hand
