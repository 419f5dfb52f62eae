// Shared by hand_mesh_test (the default hand) and hand_rig_test (a glTF hand): every landmark of
// hand/landmarks.h is there and on its side of the hand, checked against the skeleton's joints
// and frames alone (not the rays placeLandmarks aims).
#pragma once

#include "hand/landmarks.h"
#include "mesh/mesh.h"
#include "skeleton/skeleton.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

namespace hf::hand::landmark_checks {

// Where a landmark's vertex p lies in the frame of joint J (rest space): `along` the fraction of
// the segment J -> C its projection is at, `side` its offset from the segment's axis along the
// frame's z (positive: palmar; the thumb: its pad side), `across` the rest of that offset, `fromJoint`
// its distance to J.
// `radial` is the offset along the frame's x toward the radial side (x on the right hand, -x on the
// left, whose x points ulnar), `fromChild` the distance to C.
struct LandmarkPlace {
  double along, side, across, fromJoint, radial, fromChild;
};

inline LandmarkPlace placeIn(const Vec3f& p, const skeleton::SkeletonJoint& joint, const Vec3f& child, script::Side hand = script::Side::Right) {
  const Vec3d a(joint.restPosition.x, joint.restPosition.y, joint.restPosition.z), b(child.x, child.y, child.z), q(p.x, p.y, p.z);
  const Vec3d z = Vec3d(joint.restFrame[2][0], joint.restFrame[2][1], joint.restFrame[2][2]).normalized();
  const Vec3d x = Vec3d(joint.restFrame[0][0], joint.restFrame[0][1], joint.restFrame[0][2]).normalized() * (hand == script::Side::Right ? 1.0 : -1.0);
  const Vec3d ab = b - a;
  const double along = ((q - a) ^ ab) / (ab ^ ab);
  const Vec3d offset = q - (a + ab * along);
  const double side = offset ^ z;
  return {along, side, (offset - z * side).length(), (q - a).length(), offset ^ x, (q - b).length()};
}

// The skeleton joints of `side`'s segments (a joint and its child) and, per vertex of `skin`, the
// nearest of them (the coverings' proximal assignment), as indices into the first.
struct Assignment {
  std::vector<std::pair<int, int>> segments;
  std::vector<int> segmentOf;
  int segment(int proximal, int distal) const {
    for (std::size_t s = 0; s < segments.size(); ++s)
      if (segments[s] == std::pair<int, int>(proximal, distal)) return static_cast<int>(s);
    return -1;
  }
  bool hasVertices(int s) const { return std::find(segmentOf.begin(), segmentOf.end(), s) != segmentOf.end(); }
};

inline Assignment assign(const mesh::TriangleMesh& skin, const skeleton::Skeleton& skeleton, script::Side side) {
  Assignment out;
  const std::string prefix = std::string(script::kSideNames[static_cast<int>(side)]) + ".";
  for (std::size_t j = 1; j < skeleton.size(); ++j)
    if (skeleton.joints[j].parent > 0 && skeleton.joints[j].name.rfind(prefix, 0) == 0) out.segments.push_back({skeleton.joints[j].parent, static_cast<int>(j)});
  for (const Vec3f& p : skin.positions) {
    int best = -1;
    float nearest = 1e30f;
    for (std::size_t s = 0; s < out.segments.size(); ++s) {
      const Vec3f a = skeleton.joints[static_cast<std::size_t>(out.segments[s].first)].restPosition;
      const Vec3f b = skeleton.joints[static_cast<std::size_t>(out.segments[s].second)].restPosition;
      const float t = std::clamp(((p - a) ^ (b - a)) / ((b - a) ^ (b - a)), 0.0f, 1.0f);
      const float d = (p - (a + (b - a) * t)).length();
      if (d < nearest) {
        nearest = d;
        best = static_cast<int>(s);
      }
    }
    out.segmentOf.push_back(best);
  }
  return out;
}

// Every landmarkNames() entry present once, in order, on a vertex of `skin`, and on its side, up
// to one cell of the mesh (`cell`, metres: the default hand's cellSize, a glTF hand's typical
// edge), with L the segment's length and r its radius:
//   <F>_PADk: within the segment leaving KNUCKLESk (-cell/L <= along <= 1 + cell/L), palmar
//     (side > 0) and within 45 degrees of the palmar direction (side > across - cell);
//   <F>_TIP: on the last phalanx, distal of PAD3 (up to a cell), past 75 % of it (less cell/L) and at most r past
//     its end, within r + cell of its axis and of the TIP joint;
//   <F>_RADIAL / _ULNAR: in the last phalanx's distal half, on its radial / ulnar side, within 45
//     degrees (up to a cell) of that direction;
//   <F>_KNUCKLEk: dorsal of KNUCKLESk (side < 0, -side > across - cell) and, when the mesh has
//     vertices of both segments that meet there, within 2.5 segment radii plus one cell of it;
//   PALM_CENTER / BACK_CENTER: palmar / dorsal of the wrist's segment (toward the middle MCP),
//     along it; WRIST_BOTTOM / WRIST_TOP: palmar / dorsal, within 4 cm plus a cell of the wrist.
// A phalanx the mesh has no vertex of (at DETAIL 20 the last phalanges are lost) cannot have its
// landmarks on it: they must be on the same finger, the pad palmar. Returns how many such phalanges.
inline int expectLandmarksOnTheirSides(const std::vector<Landmark>& landmarks, const mesh::TriangleMesh& skin, const skeleton::Skeleton& skeleton,
                                       script::Side side, double cell, const std::string& label) {
  const std::vector<std::string> names = landmarkNames();
  EXPECT_EQ(landmarks.size(), names.size()) << label;
  if (landmarks.size() != names.size()) return -1;
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(landmarks[i].name, names[i]) << label;
    EXPECT_LT(landmarks[i].vertex, skin.positions.size()) << label << " " << names[i];
    if (landmarks[i].name != names[i] || landmarks[i].vertex >= skin.positions.size()) return -1;
  }
  const Assignment assignment = assign(skin, skeleton, side);
  auto vertexOf = [&](const std::string& name) { return static_cast<std::size_t>(findLandmark(landmarks, name)); };
  auto at = [&](const std::string& name) { return skin.positions[vertexOf(name)]; };
  auto jointAt = [&](int index) -> const skeleton::SkeletonJoint& { return skeleton.joints[static_cast<std::size_t>(index)]; };
  const int wristIndex = skeleton.jointOf({side, script::JointKind::Wrist, script::Finger::Index});
  int missing = 0;
  for (int f = 0; f < 5; ++f) {
    const auto finger = static_cast<script::Finger>(f);
    const std::string fingerName(script::kFingerNames[static_cast<std::size_t>(f)]);
    int chain[4];
    for (int k = 0; k < 3; ++k)
      chain[k] = skeleton.jointOf({side, static_cast<script::JointKind>(static_cast<int>(script::JointKind::Knuckle1) + k), finger});
    chain[3] = skeleton.tipOf(side, finger);
    for (int j : chain) EXPECT_GE(j, 0) << label;
    if (std::min({chain[0], chain[1], chain[2], chain[3], wristIndex}) < 0) return -1;
    const int fingerSegments[4] = {assignment.segment(wristIndex, chain[0]), assignment.segment(chain[0], chain[1]),
                                   assignment.segment(chain[1], chain[2]), assignment.segment(chain[2], chain[3])};
    for (int k = 0; k < 3; ++k) {
      const skeleton::SkeletonJoint& joint = jointAt(chain[k]);
      const Vec3f child = jointAt(chain[k + 1]).restPosition;
      const double slack = cell / (child - joint.restPosition).length();
      const std::string pad = fingerName + "_PAD" + std::to_string(k + 1), knuckle = fingerName + "_KNUCKLE" + std::to_string(k + 1);
      // On the last phalanx: the fingertip's end and sides too.
      std::vector<std::string> onPhalanx = {pad};
      if (k == 2)
        for (const char* suffix : {"_TIP", "_RADIAL", "_ULNAR"}) onPhalanx.push_back(fingerName + suffix);
      const LandmarkPlace p = placeIn(at(pad), joint, child, side);
      if (!assignment.hasVertices(fingerSegments[k + 1])) {
        ++missing;
        for (const std::string& name : onPhalanx) {
          EXPECT_NE(std::find(std::begin(fingerSegments), std::end(fingerSegments), assignment.segmentOf[vertexOf(name)]), std::end(fingerSegments))
              << label << " " << name << " is not on its finger";
        }
        EXPECT_GT(p.side, 0.0) << label << " " << pad;
      } else {
        for (const std::string& name : onPhalanx) {
          const LandmarkPlace q = placeIn(at(name), joint, child, side);
          const bool isPad = name == pad, isTip = name.ends_with("_TIP"), isRadial = name.ends_with("_RADIAL");
          EXPECT_GE(q.along, (isPad ? 0.0 : isTip ? 0.75 : 0.5) - slack) << label << " " << name;
          EXPECT_LE(q.along, 1.0 + slack + (isTip ? joint.radius / (child - joint.restPosition).length() : 0.0)) << label << " " << name;
          if (isPad) {
            EXPECT_GT(q.side, 0.0) << label << " " << name;
            EXPECT_GT(q.side, q.across - cell) << label << " " << name;
          } else if (isTip) {  // the end, near the axis and the TIP joint
            EXPECT_GT(q.along, p.along - slack) << label << " " << name << " is distal of " << pad;
            EXPECT_LT(std::hypot(q.side, q.across), joint.radius + cell) << label << " " << name;
            EXPECT_LT(q.fromChild, joint.radius + cell) << label << " " << name;
          } else {  // a side: within 45 degrees of the radial (ulnar) direction
            EXPECT_GT(isRadial ? q.radial : -q.radial, 0.0) << label << " " << name;
            EXPECT_GT(std::abs(q.radial), std::abs(q.side) - cell) << label << " " << name;
          }
        }
      }
      const LandmarkPlace q = placeIn(at(knuckle), joint, child, side);
      EXPECT_LT(q.side, 0.0) << label << " " << knuckle;
      EXPECT_GT(-q.side, q.across - cell) << label << " " << knuckle;
      // Near its joint when the mesh has skin on both sides of it.
      if (assignment.hasVertices(fingerSegments[k]) && assignment.hasVertices(fingerSegments[k + 1])) {
        EXPECT_LT(q.fromJoint, 2.5 * joint.radius + cell) << label << " " << knuckle;
      }
    }
  }
  const int middleMcp = skeleton.jointOf({side, script::JointKind::Knuckle1, script::Finger::Middle});
  EXPECT_GE(middleMcp, 0) << label;
  if (middleMcp < 0) return -1;
  const skeleton::SkeletonJoint& wrist = jointAt(wristIndex);
  const Vec3f mcp = jointAt(middleMcp).restPosition;
  const LandmarkPlace palm = placeIn(at("PALM_CENTER"), wrist, mcp), back = placeIn(at("BACK_CENTER"), wrist, mcp);
  EXPECT_GT(palm.side, palm.across) << label;
  EXPECT_GT(-back.side, back.across) << label;
  for (const LandmarkPlace& p : {palm, back}) {
    EXPECT_GT(p.along, 0.2) << label;
    EXPECT_LT(p.along, 0.9) << label;
  }
  const LandmarkPlace bottom = placeIn(at("WRIST_BOTTOM"), wrist, mcp), top = placeIn(at("WRIST_TOP"), wrist, mcp);
  EXPECT_GT(bottom.side, bottom.across) << label;
  EXPECT_GT(-top.side, top.across) << label;
  EXPECT_LT(bottom.fromJoint, 0.04 + cell) << label;
  EXPECT_LT(top.fromJoint, 0.04 + cell) << label;
  return missing;
}

}  // namespace hf::hand::landmark_checks
