// The actor and its joints: the paper's joint commands SHOULDER, ELBOW, WRIST, FINGER1, FINGER23,
// and HAND, ACTOR, JOINT, DEFORM, CONTACT_SKIN, RIG (docs/language.md).
#include "script/resolver.h"

#include <algorithm>
#include <array>

namespace hf::script {

// ---- The paper's joint commands: <side> <dof> <key1> <key2> <step> <value> ----

// Sets `value` (degrees) at each key of the loop on the joint's `dof` track.
void Resolver::setJointKeys(ArgReader& args, const JointRef& joint, Dof dof) {
  std::optional<KeyLoop> keys = readKeyLoop(args);
  if (!keys) return;
  std::optional<double> value = args.number("angle (degrees)", -360, 360);
  args.expectEnd();
  if (!args.ok() || !admitKeys(args, keys->count())) return;
  const JointSettings& settings = program_.joints[jointIndex(joint)];
  writeKeys(settings.tracks[static_cast<int>(dof)], *keys, *value, args.command().name.loc);
  noteReachOverrides(settings.tracks[static_cast<int>(dof)], *keys);
  noteClipOverrides(settings.tracks[static_cast<int>(dof)], *keys);
}

void Resolver::armCommand(ArgReader& args, JointKind kind, std::span<const std::string_view> dofs) {
  std::optional<Side> s = readSide(args);
  if (!s) return;
  std::optional<std::string> dof = args.choice("angle", dofs);
  if (!dof) return;
  int d = static_cast<int>(std::find(kDofNames.begin(), kDofNames.end(), *dof) - kDofNames.begin());
  setJointKeys(args, {*s, kind, Finger::Index}, static_cast<Dof>(d));
}

void Resolver::shoulder(ArgReader& args) {
  static constexpr std::string_view kDofs[] = {"FLEXION", "PIVOT", "TWISTING", "ABDUCTION"};
  armCommand(args, JointKind::Shoulder, kDofs);
}
void Resolver::elbow(ArgReader& args) {
  static constexpr std::string_view kDofs[] = {"FLEXION", "TWISTING"};
  armCommand(args, JointKind::Elbow, kDofs);
}
void Resolver::wrist(ArgReader& args) {
  static constexpr std::string_view kDofs[] = {"FLEXION", "PIVOT", "ABDUCTION"};
  armCommand(args, JointKind::Wrist, kDofs);
}

// FINGER1 side finger FLEXION|PIVOT|ABDUCTION keys: the first joint of a finger (the thumb's
// CMC joint). ABDUCTION is ours (finger spreading), the other two the paper's.
void Resolver::finger1(ArgReader& args) {
  std::optional<Side> s = readSide(args);
  std::optional<Finger> f = s ? readFinger(args) : std::nullopt;
  if (!f) return;
  static constexpr std::string_view kDofs[] = {"FLEXION", "PIVOT", "ABDUCTION"};
  std::optional<std::string> dof = args.choice("angle", kDofs);
  if (!dof) return;
  const auto d = std::find(kDofNames.begin(), kDofNames.end(), *dof) - kDofNames.begin();
  setJointKeys(args, {*s, JointKind::Knuckle1, *f}, static_cast<Dof>(d));
}

// FINGER23 side finger KNUCKLES2|KNUCKLES3 keys: flexion of the second or third joint.
void Resolver::finger23(ArgReader& args) {
  std::optional<Side> s = readSide(args);
  std::optional<Finger> f = s ? readFinger(args) : std::nullopt;
  std::optional<JointKind> k = f ? readKnuckle(args, false) : std::nullopt;
  if (!k) return;
  setJointKeys(args, {*s, *k, *f}, Dof::Flexion);
}

// ---- Scene commands of the actor ----

// HAND LEFT|RIGHT DEFAULT [DETAIL mm] | HAND LEFT|RIGHT file.glb [ANIMATION name|index [START key]]
void Resolver::hand(ArgReader& args) {
  std::optional<Side> s = readSide(args);
  const Token* source = s ? args.word("DEFAULT or a .glb/.gltf file") : nullptr;
  HandDecl decl;
  const bool procedural = source && !source->quoted && toUpper(source->text) == "DEFAULT";
  std::optional<ClipDecl> clip;
  if (source && !procedural && args.ok() && !args.atEnd() && !args.peek()->quoted && args.peekUpper() == "ANIMATION") {
    const Token* word = args.word("ANIMATION");
    clip.emplace();
    clip->side = *s;
    clip->fromHand = true;
    clip->loc = word->loc;
    clip->fileLoc = source->loc;
    clip->fileLength = source->length;
    if (!readClipSelection(args, *clip, true)) return;
  }
  if (procedural && args.ok() && !args.atEnd() && !args.peek()->quoted && args.peekUpper() == "ANIMATION") {
    const Token* word = args.peek();
    args.fail(word->loc, word->length, "HAND: ANIMATION needs a glTF hand (HAND side file.glb ANIMATION ...); for the default hand use ANIMATION side FILE clip.glb");
    return;
  }
  if (source && !procedural && args.ok() && !args.atEnd()) {
    const Token* extra = args.peek();
    if (!extra->quoted && toUpper(extra->text) == "DETAIL") {
      args.fail(extra->loc, extra->length, "HAND: DETAIL is only for HAND " + toUpper(args.command().args[0].text) + " DEFAULT (a glTF hand has its own mesh)");
      return;
    }
  }
  if (procedural && args.ok() && !args.atEnd()) {
    static constexpr std::string_view kDetail[] = {"DETAIL"};
    if (args.choice("DETAIL", kDetail)) {
      if (auto mm = args.number("detail (the default hand's cell size, mm)", 0.5, 20)) decl.detailMillimetres = static_cast<float>(*mm);
    }
  }
  args.expectEnd();
  if (!args.ok()) return;
  decl.loc = args.command().name.loc;
  if (!procedural) {
    decl.procedural = false;
    std::filesystem::path file(source->text);
    decl.file = file.is_absolute() ? file : scriptDir_ / file;
    std::string extension = toUpper(file.extension().string());
    std::error_code ec;
    if (extension != ".GLB" && extension != ".GLTF") {
      static constexpr std::string_view kDefault[] = {"DEFAULT"};
      args.fail(source->loc, source->length, "HAND: expected DEFAULT or a .glb/.gltf file, got '" + source->text + "'" + didYouMean(source->text, kDefault));
      return;
    }
    if (!std::filesystem::is_regular_file(decl.file, ec)) {
      args.fail(source->loc, source->length, "HAND: cannot find file '" + decl.file.string() + "'");
      return;
    }
  }
  auto& slot = program_.hands[static_cast<int>(*s)];
  if (slot) {
    const Token& sideToken = args.command().args[0];
    args.fail(sideToken.loc, sideToken.length, "HAND: the " + toUpper(sideToken.text) + " hand is already declared (line " + std::to_string(slot->loc.line) + ")");
    return;
  }
  slot = decl;
  if (clip) {
    clip->file = decl.file;
    program_.clips.push_back(std::move(*clip));
  }
}

// ACTOR POSITION x y z | ACTOR ORIENTATION yaw pitch roll
void Resolver::actor(ArgReader& args) {
  static constexpr std::string_view kWhat[] = {"POSITION", "ORIENTATION"};
  std::optional<std::string> what = args.choice("POSITION or ORIENTATION", kWhat);
  if (!what) return;
  std::optional<Vec3f> v = *what == "POSITION" ? args.vec3("position") : args.vec3("orientation (yaw pitch roll)");
  args.expectEnd();
  if (!args.ok()) return;
  (*what == "POSITION" ? program_.actorPosition : program_.actorOrientation) = *v;
}

// JOINT side [finger] joint AXIS x y z | MAXANGLE deg | INFLATION a | ROUNDING p | MUSCLE m | MUSCLEPEAK c
void Resolver::joint(ArgReader& args) {
  std::optional<Side> s = readSide(args);
  if (!s) return;
  static constexpr std::array<std::string_view, 8> kJoints = {"SHOULDER", "ELBOW", "WRIST", "THUMB", "INDEX", "MIDDLE", "RING", "PINKY"};
  std::optional<int> which = args.pick("joint (SHOULDER, ELBOW, WRIST or a finger)", kJoints);
  if (!which) return;
  JointRef ref{*s, JointKind::Wrist, Finger::Index};
  if (*which < 3) {
    ref.kind = static_cast<JointKind>(*which);
  } else {
    ref.finger = static_cast<Finger>(*which - 3);
    std::optional<JointKind> k = readKnuckle(args, true);
    if (!k) return;
    ref.kind = *k;
  }
  JointSettings& settings = program_.joints[jointIndex(ref)];
  if (args.atEnd()) {
    args.fail(args.command().endLoc, 1, "JOINT: missing a setting (AXIS, MAXANGLE, INFLATION, ROUNDING, MUSCLE or MUSCLEPEAK)");
    return;
  }
  while (args.ok() && !args.atEnd()) {
    static constexpr std::string_view kSettings[] = {"AXIS", "MAXANGLE", "INFLATION", "ROUNDING", "MUSCLE", "MUSCLEPEAK"};
    const Token* settingToken = args.peek();
    std::optional<std::string> setting = args.choice("joint setting", kSettings);
    if (!setting) return;
    if (*setting == "AXIS") {
      std::optional<Vec3f> axis = args.vec3("axis");
      if (!axis) return;
      if (axis->length() < 1e-9f) {
        args.fail(settingToken->loc, settingToken->length, "JOINT: AXIS must not be zero");
        return;
      }
      settings.axis = axis->normalized();
    } else if (*setting == "MAXANGLE") {
      if (auto v = args.number("maximum flexion (degrees)", 1, 180)) settings.limits[static_cast<int>(Dof::Flexion)] = *v;
    } else if (*setting == "INFLATION") {
      if (auto v = args.number("inflation", 0, 2)) settings.inflation = *v;
    } else if (*setting == "ROUNDING") {
      if (auto v = args.number("rounding proximity", 0.01, 0.5)) settings.rounding = *v;
    } else if (*setting == "MUSCLE") {
      if (auto v = args.number("muscle inflation", 0, 2)) settings.muscle = *v;
    } else if (auto v = args.number("muscle peak", 0.01, 0.99)) {
      settings.musclePeak = *v;
    }
  }
}

// DEFORM JLD|LBS|DQS|RIGID
void Resolver::deform(ArgReader& args) {
  std::optional<std::string> mode = args.choice("deformation", kDeformModeNames);
  args.expectEnd();
  if (!args.ok()) return;
  const auto* found = std::find(std::begin(kDeformModeNames), std::end(kDeformModeNames), *mode);
  program_.deform = static_cast<DeformMode>(found - std::begin(kDeformModeNames));
}

// CONTACT_SKIN ON|OFF (the last one written wins)
void Resolver::contactSkin(ArgReader& args) {
  static constexpr std::array<std::string_view, 2> kStates = {"ON", "OFF"};
  std::optional<int> state = args.pick("ON or OFF", kStates);
  args.expectEnd();
  if (!args.ok() || !state) return;
  program_.contactSkin = *state == 0;
}

// RIG MAP RIGHT.INDEX.KNUCKLES2 "node name"
void Resolver::rig(ArgReader& args) {
  static constexpr std::string_view kMap[] = {"MAP"};
  if (!args.choice("MAP", kMap)) return;
  const Token* jointToken = args.word("joint name (e.g. RIGHT.INDEX.KNUCKLES2)");
  const Token* node = jointToken ? args.word("node name in the glTF file") : nullptr;
  args.expectEnd();
  if (!args.ok()) return;
  std::optional<JointRef> ref = jointFromName(jointToken->text);
  if (!ref) {
    static const std::vector<std::string> names = [] {
      std::vector<std::string> out;
      for (int i = 0; i < kJointCount; ++i) out.push_back(jointName(jointAt(i)));
      return out;
    }();
    static const std::vector<std::string_view> views(names.begin(), names.end());
    args.fail(jointToken->loc, jointToken->length, "RIG MAP: unknown joint '" + jointToken->text + "'" + didYouMean(jointToken->text, views));
    return;
  }
  program_.rigMappings.push_back({*ref, node->text, args.command().name.loc});
}

}  // namespace hf::script
