#include "hand/hand_rig.h"

#include <cmath>
#include <string>

namespace hf::hand {

namespace {

Vec3f origin(const Mat44f& m) { return Vec3f(m[3][0], m[3][1], m[3][2]); }

// Our skeleton's name for a standard joint on `side` (a metacarpal weighs on the wrist, a tip on
// its KNUCKLES3: they move with those).
std::string skeletonName(const StandardJoint& joint, script::Side side) {
  script::JointRef ref{side, script::JointKind::Wrist, joint.finger};
  switch (joint.role) {
    case RigRole::Wrist:
    case RigRole::Metacarpal: ref.kind = script::JointKind::Wrist; break;
    case RigRole::Knuckle1: ref.kind = script::JointKind::Knuckle1; break;
    case RigRole::Knuckle2: ref.kind = script::JointKind::Knuckle2; break;
    case RigRole::Knuckle3:
    case RigRole::Tip: ref.kind = script::JointKind::Knuckle3; break;
  }
  return script::jointName(ref);
}

}  // namespace

// Long: one pass over the file's joints in the order the rig needs them (standard names, RIG MAP,
// the hand frame, tips, curl side, the move onto the default wrist, the influences), each step commented.
RiggedHand rigSkinnedHand(const SkinnedHand& hand, script::Side side, const skeleton::Skeleton& defaultSkeleton,
                          const std::vector<RigMapping>& mappings) {
  const std::string sideName(script::kSideNames[static_cast<int>(side)]);
  // Find the joints: the wrist, and per finger KNUCKLES1..3 and the tip.
  int wrist = -1;
  int knuckle[5][4];
  for (auto& f : knuckle)
    for (int& k : f) k = -1;
  for (std::size_t j = 0; j < hand.joints.size(); ++j) {
    const std::optional<StandardJoint> standard = standardJointName(hand.joints[j].name);
    if (!standard || (standard->side && *standard->side != side)) continue;
    const int f = static_cast<int>(standard->finger);
    switch (standard->role) {
      case RigRole::Wrist: wrist = static_cast<int>(j); break;
      case RigRole::Knuckle1: knuckle[f][0] = static_cast<int>(j); break;
      case RigRole::Knuckle2: knuckle[f][1] = static_cast<int>(j); break;
      case RigRole::Knuckle3: knuckle[f][2] = static_cast<int>(j); break;
      case RigRole::Tip: knuckle[f][3] = static_cast<int>(j); break;
      case RigRole::Metacarpal: break;
    }
  }
  auto listJoints = [&] {
    std::string list;
    for (std::size_t j = 0; j < hand.joints.size() && j < 40; ++j) list.append(j ? ", " : "").append("'" + hand.joints[j].name + "'");
    if (hand.joints.size() > 40) list.append(", ...");
    return list;
  };
  // RIG MAP: our joints by node name, over the standard names.
  std::vector<std::string> skeletonOverride(hand.joints.size());
  std::vector<int> fingerOverride(hand.joints.size(), -2);  // -2: no RIG MAP for that joint
  for (const RigMapping& mapping : mappings) {
    if (mapping.joint.side != side) continue;
    int found = -1;
    for (std::size_t j = 0; j < hand.joints.size(); ++j)
      if (hand.joints[j].name == mapping.node) found = static_cast<int>(j);
    if (found < 0)
      throw mesh::AssetError("has no skin joint named '" + mapping.node + "' (RIG MAP " + script::jointName(mapping.joint) + "); its joints: " + listJoints());
    const int f = static_cast<int>(mapping.joint.finger);
    switch (mapping.joint.kind) {
      case script::JointKind::Wrist: wrist = found; break;
      case script::JointKind::Knuckle1: knuckle[f][0] = found; break;
      case script::JointKind::Knuckle2: knuckle[f][1] = found; break;
      case script::JointKind::Knuckle3: knuckle[f][2] = found; break;
      default: throw mesh::AssetError("cannot take RIG MAP " + script::jointName(mapping.joint) + ": only the wrist and the finger joints belong to a hand file");
    }
    skeletonOverride[static_cast<std::size_t>(found)] = script::jointName(mapping.joint);
    fingerOverride[static_cast<std::size_t>(found)] = mapping.joint.kind == script::JointKind::Wrist ? -1 : f;
  }
  auto missing = [&](const std::string& ours, const std::string& names) {
    throw mesh::AssetError("has no joint for " + ours + " (a node named " + names + "); its skin has " + std::to_string(hand.joints.size()) +
                     " joints: " + listJoints());
  };
  if (wrist < 0) missing(sideName + ".WRIST", "'wrist' or 'mixamorig:" + std::string(side == script::Side::Right ? "Right" : "Left") + "Hand'");
  static constexpr const char* kWebXr[5] = {"thumb", "index-finger", "middle-finger", "ring-finger", "pinky-finger"};
  static constexpr const char* kWebXrParts[2][4] = {{"metacarpal", "phalanx-proximal", "phalanx-distal", "tip"},
                                                    {"phalanx-proximal", "phalanx-intermediate", "phalanx-distal", "tip"}};
  static constexpr const char* kPart[4] = {"KNUCKLES1", "KNUCKLES2", "KNUCKLES3", "TIP"};
  for (int f = 0; f < 5; ++f)
    for (int k = 0; k < 3; ++k)
      if (knuckle[f][k] < 0)
        missing(sideName + "." + std::string(script::kFingerNames[static_cast<std::size_t>(f)]) + "." + kPart[k],
                "'" + std::string(kWebXr[f]) + "-" + kWebXrParts[f == 0 ? 0 : 1][k] + "' or its Mixamo name");

  // The file's hand frame.
  auto jointAt = [&](int joint) { return origin(hand.joints[static_cast<std::size_t>(joint)].bindWorld); };
  // Tips: the file's, or one last-bone length past KNUCKLES3.
  Vec3f tip[5];
  RiggedHand out;
  for (int f = 0; f < 5; ++f) {
    if (knuckle[f][3] >= 0) {
      tip[f] = jointAt(knuckle[f][3]);
      continue;
    }
    tip[f] = jointAt(knuckle[f][2]) + (jointAt(knuckle[f][2]) - jointAt(knuckle[f][1]));
    out.messages.push_back("no tip joint for the " + std::string(script::kFingerNames[static_cast<std::size_t>(f)]) +
                           ": its tip is taken one last-bone length past its KNUCKLES3");
  }
  auto at = [&](int joint) { return jointAt(joint); };
  auto tipAt = [&](int f) { return tip[f]; };
  const Vec3f w = at(wrist);
  const Vec3f middle = at(knuckle[2][0]), index = at(knuckle[1][0]), pinky = at(knuckle[4][0]);
  const Vec3f distal = (middle - w).normalized();
  Vec3f radial = index - pinky;
  radial = (radial - distal * (radial ^ distal)).normalized();
  const Vec3f rightPalmar = radial % distal;  // a right hand's palm normal (the left's is opposite)
  // Which side the fingers and the thumb curl to: the palm's.
  float curl = (tipAt(0) - w) ^ rightPalmar;
  for (int f = 1; f < 5; ++f) curl += (tipAt(f) - at(knuckle[f][0])) ^ rightPalmar;
  const bool fileIsRight = curl > 0;
  if (fileIsRight != (side == script::Side::Right))
    throw mesh::AssetError("is a " + std::string(fileIsRight ? "right" : "left") + " hand (the handedness of its palm frame) but is declared " +
                     sideName + ": use HAND " + std::string(fileIsRight ? "RIGHT" : "LEFT") + " or mirror the file");
  const Vec3f palmar = fileIsRight ? rightPalmar : -rightPalmar;

  // Onto the default hand's frame at the default wrist.
  const int ourWrist = defaultSkeleton.jointOf({side, script::JointKind::Wrist, script::Finger::Index});
  if (ourWrist < 0) throw mesh::AssetError("cannot be placed: the skeleton has no " + sideName + " wrist");
  const Vec3f target = defaultSkeleton.joints[static_cast<std::size_t>(ourWrist)].restPosition;
  const float mirror = side == script::Side::Right ? 1.0f : -1.0f;
  const Vec3f toDistal(0, -1, 0), toRadial(0, 0, 1), toPalmar(mirror, 0, 0);
  Mat44f rotation;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rotation[i][j] = distal[i] * toDistal[j] + radial[i] * toRadial[j] + palmar[i] * toPalmar[j];
  Mat44f toOrigin, toWrist;
  toOrigin.setTranslation(-w);
  toWrist.setTranslation(target);
  out.fileToActor = toOrigin * rotation * toWrist;
  out.wristJoint = wrist;
  for (int f = 0; f < 5; ++f)
    for (int k = 0; k < 3; ++k) out.knuckleJoints[f][k] = knuckle[f][k];
  auto place = [&](int joint) { return transformPoint(out.fileToActor, at(joint)); };

  skeleton::HandLayout& layout = out.layout;
  layout.wrist = place(wrist);
  for (int f = 0; f < 5; ++f) {
    for (int k = 0; k < 3; ++k) layout.knuckles[f][k] = place(knuckle[f][k]);
    layout.tips[f] = transformPoint(out.fileToActor, tipAt(f));
  }
  layout.palmar = toPalmar;
  layout.radial = toRadial;

  out.mesh = hand.mesh;
  for (Vec3f& p : out.mesh.positions) p = transformPoint(out.fileToActor, p);
  for (Vec3f& n : out.mesh.normals) n = transformDirection(out.fileToActor, n).normalized();
  // The file's influences, and which of our joints each skin joint stands for.
  out.skeletonJointOf.assign(hand.joints.size(), script::jointName({side, script::JointKind::Wrist, script::Finger::Index}));
  out.fingerOf.assign(hand.joints.size(), -1);
  for (std::size_t j = 0; j < hand.joints.size(); ++j) {
    const std::optional<StandardJoint> standard = standardJointName(hand.joints[j].name);
    if (!skeletonOverride[j].empty()) out.skeletonJointOf[j] = skeletonOverride[j];
    else if (standard) out.skeletonJointOf[j] = skeletonName(*standard, side);
    if (fingerOverride[j] != -2) out.fingerOf[j] = fingerOverride[j];
    else if (standard && standard->role != RigRole::Wrist) out.fingerOf[j] = static_cast<int>(standard->finger);
  }
  out.vertexJoints = hand.vertexJoints;
  out.vertexWeights = hand.vertexWeights;
  out.unweightedVertices = hand.unweightedVertices;
  out.messages.insert(out.messages.begin(), hand.messages.begin(), hand.messages.end());
  return out;
}

}  // namespace hf::hand
