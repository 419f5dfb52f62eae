// Grasping (paper section 9): OBJECTS, and the contact solves AUTO_WRIST, AUTO_F_1, AUTO_F_2_3
// (docs/grasping.md).
#include "script/resolver.h"

#include <algorithm>
#include <cctype>

namespace hf::script {

// OBJECTS object finger side KNUCKLES2|KNUCKLES3 start stop (the paper's argument order); our
// extension: KNUCKLES1 or WRIST (the finger word then only reads as the paper's syntax wants).
void Resolver::objects(ArgReader& args) {
  const Token* name = args.word("object name");
  std::optional<Finger> f = name ? readFinger(args) : std::nullopt;
  std::optional<Side> s = f ? readSide(args) : std::nullopt;
  static constexpr std::array<std::string_view, 4> kHolders = {"KNUCKLES2", "KNUCKLES3", "KNUCKLES1", "WRIST"};
  std::optional<int> holder = s ? args.pick("joint", kHolders) : std::nullopt;
  std::optional<JointKind> k;
  if (holder) k = *holder == 0 ? JointKind::Knuckle2 : *holder == 1 ? JointKind::Knuckle3 : *holder == 2 ? JointKind::Knuckle1 : JointKind::Wrist;
  std::optional<double> start = k ? args.number("start time (seconds)", 0, kMaxTime) : std::nullopt;
  const Token* stopToken = args.peek();
  std::optional<double> stop = start ? args.number("stop time (seconds)", 0, kMaxTime) : std::nullopt;
  args.expectEnd();
  if (!args.ok() || !start || !stop) return;
  if (!(*stop > *start)) {
    args.fail(stopToken->loc, stopToken->length, "OBJECTS: stop time " + stopToken->text + " is not after start time " + ArgReader::formatNumber(*start));
    return;
  }
  AttachmentDecl a;
  a.object = name->text;
  a.joint = {*s, *k, *k == JointKind::Wrist ? Finger::Index : *f};
  a.start = *start;
  a.stop = *stop;
  a.loc = args.command().name.loc;
  pendingObjectRefs_.push_back({name->loc, name->length, name->text, args.command().expansion});
  program_.attachments.push_back(a);
}

// AUTO_WRIST key side vertex object facet [DIST d] [EPS e]; AUTO_F_1 adds a finger after the
// side; AUTO_F_2_3 a finger and KNUCKLES2|KNUCKLES3.
void Resolver::contact(ArgReader& args, ContactJoint command) {
  ContactSolve solve;
  solve.command = command;
  solve.loc = args.command().name.loc;
  std::optional<int> key = args.integer("keyframe", 0, kMaxKey);
  std::optional<Side> s = key ? readSide(args) : std::nullopt;
  if (!s) return;
  solve.key = *key;
  solve.joint = {*s, JointKind::Wrist, Finger::Index};
  if (command != ContactJoint::Wrist) {
    std::optional<Finger> f = readFinger(args);
    if (!f) return;
    solve.joint.finger = *f;
    solve.joint.kind = JointKind::Knuckle1;
    if (command == ContactJoint::Finger23) {
      std::optional<JointKind> k = readKnuckle(args, false);
      if (!k) return;
      solve.joint.kind = *k;
    }
  }
  const Token* vertex = args.word("hand vertex (number or landmark name)");
  const Token* object = args.word("object name");
  const Token* facetToken = args.peek();
  std::optional<int> facet = object ? args.integer("object facet", 0, 100'000'000) : std::nullopt;
  if (!facet) return;
  solve.vertex = vertex->text;
  solve.vertexLoc = vertex->loc;
  bool numeric = !vertex->text.empty() && std::all_of(vertex->text.begin(), vertex->text.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
  if (numeric) {
    if (vertex->text.size() > 9) {
      args.fail(vertex->loc, vertex->length, args.keyword() + ": hand vertex " + vertex->text + " is out of range");
      return;
    }
    solve.vertexIndex = std::stoi(vertex->text);
  } else if (vertex->text.empty() || std::isdigit(static_cast<unsigned char>(vertex->text[0])) || vertex->text[0] == '-') {
    args.fail(vertex->loc, vertex->length, args.keyword() + ": hand vertex must be a vertex number (0 or more) or a landmark name, got '" + vertex->text + "'");
    return;
  }
  solve.object = object->text;
  solve.facet = *facet;
  solve.facetLoc = facetToken->loc;
  while (args.ok() && !args.atEnd()) {
    static constexpr std::string_view kOptions[] = {"DIST", "EPS", "HOLD"};
    std::optional<std::string> option = args.choice("solver option", kOptions);
    if (!option) return;
    if (*option == "DIST") {
      if (auto d = args.number("distance (metres)", -1, 1)) solve.distance = *d;
    } else if (*option == "HOLD") {
      const Token* holdToken = args.peek();
      if (auto k = args.integer("keyframe to hold to", 0, kMaxKey)) {
        if (*k <= solve.key) {
          args.fail(holdToken->loc, holdToken->length, args.keyword() + ": HOLD " + holdToken->text + " must be a keyframe after " + std::to_string(solve.key));
          return;
        }
        solve.holdUntil = *k;
      }
    } else if (auto e = args.number("tolerance (metres)", kMinContactEpsilon, kMaxContactEpsilon)) {
      solve.epsilon = *e;
    }
  }
  if (!args.ok()) return;
  pendingObjectRefs_.push_back({object->loc, object->length, object->text, args.command().expansion});
  program_.contacts.push_back(solve);
}
void Resolver::autoWrist(ArgReader& args) { contact(args, ContactJoint::Wrist); }
void Resolver::autoFinger1(ArgReader& args) { contact(args, ContactJoint::Finger1); }
void Resolver::autoFinger23(ArgReader& args) { contact(args, ContactJoint::Finger23); }

}  // namespace hf::script
