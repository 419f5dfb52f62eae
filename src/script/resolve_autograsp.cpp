// The autograsp: GRASP side object key [HOLD key2] [TYPE POWER|PRECISION|PINCH] [DIGITS finger...]
// [BY finger KNUCKLES1|KNUCKLES2|KNUCKLES3 | BY WRIST] (docs/language.md; the solver:
// docs/grasping.md, "GRASP").
#include "script/resolver.h"

namespace hf::script {

namespace {
// The digits each TYPE closes when DIGITS is not given (thumb to pinky).
std::array<bool, 5> typeDigits(GraspType type) {
  if (type == GraspType::Pinch) return {true, true, false, false, false};
  return {true, true, true, true, true};
}
}  // namespace

void Resolver::grasp(ArgReader& args) {
  GraspSolve solve;
  solve.loc = args.command().name.loc;
  std::optional<Side> side = readSide(args);
  const Token* object = side ? args.word("object name") : nullptr;
  if (!object) return;
  solve.side = *side;
  solve.object = object->text;
  solve.objectLoc = object->loc;
  std::optional<int> key = args.integer("keyframe", 0, kMaxKey);
  if (!key) return;
  solve.key = *key;
  bool typeGiven = false, holdGiven = false, byGiven = false;
  while (args.ok() && !args.atEnd()) {
    static constexpr std::string_view kOptions[] = {"HOLD", "TYPE", "DIGITS", "BY"};
    const Token* optionToken = args.peek();
    std::optional<std::string> option = args.choice("GRASP option", kOptions);
    if (!option) return;
    bool& given = *option == "HOLD" ? holdGiven : *option == "TYPE" ? typeGiven : *option == "BY" ? byGiven : solve.digitsGiven;
    if (given) {
      args.fail(optionToken->loc, optionToken->length, "GRASP: " + *option + " is given twice");
      return;
    }
    given = true;
    if (*option == "HOLD") {
      const Token* holdToken = args.peek();
      std::optional<int> k = args.integer("keyframe to hold to", 0, kMaxKey);
      if (!k) return;
      if (*k <= solve.key) {
        args.fail(holdToken->loc, holdToken->length, "GRASP: HOLD " + holdToken->text + " must be a keyframe after " + std::to_string(solve.key));
        return;
      }
      solve.holdUntil = *k;
    } else if (*option == "TYPE") {
      static constexpr std::array<std::string_view, 3> kTypes = {kGraspTypeNames[0], kGraspTypeNames[1], kGraspTypeNames[2]};
      std::optional<int> type = args.pick("grasp type", kTypes);
      if (!type) return;
      solve.type = static_cast<GraspType>(*type);
    } else if (*option == "DIGITS") {
      solve.digits = {false, false, false, false, false};
      int count = 0;
      // Finger names up to the next option word or the end.
      while (!args.atEnd() && args.peekUpper() != "HOLD" && args.peekUpper() != "TYPE" && args.peekUpper() != "BY" && args.peekUpper() != "DIGITS") {
        const Token* fingerToken = args.peek();
        std::optional<Finger> finger = readFinger(args);
        if (!finger) return;
        if (solve.digits[static_cast<int>(*finger)]) {
          args.fail(fingerToken->loc, fingerToken->length, "GRASP: DIGITS names " + fingerToken->text + " twice");
          return;
        }
        solve.digits[static_cast<int>(*finger)] = true;
        ++count;
      }
      if (count == 0) {
        const FileLoc at = args.atEnd() ? args.command().endLoc : args.peek()->loc;
        args.fail(at, 1, "GRASP: DIGITS needs at least one finger (THUMB INDEX MIDDLE RING PINKY)");
        return;
      }
    } else {
      solve.carrierLoc = args.peek() ? args.peek()->loc : args.command().endLoc;
      if (!args.atEnd() && args.peekUpper() == "WRIST") {
        args.word("WRIST");
        solve.carrier = JointRef{solve.side, JointKind::Wrist, Finger::Index};
      } else {
        std::optional<Finger> finger = readFinger(args);
        std::optional<JointKind> knuckle = finger ? readKnuckle(args, true) : std::nullopt;
        if (!knuckle) return;
        solve.carrier = JointRef{solve.side, *knuckle, *finger};
      }
    }
  }
  if (!args.ok()) return;
  if (!solve.digitsGiven) solve.digits = typeDigits(solve.type);
  // The digits' three flexions and abduction, the thumb's pivot and (POWER's approach to contact)
  // the arm's seven angles at the keyframe, again at HOLD's: counted like any joint command's keys.
  if (!admitKeys(args, (5 * 4 + 1 + kReachAngles.size()) * (solve.holdUntil ? 2 : 1))) return;
  pendingObjectRefs_.push_back({object->loc, object->length, object->text, args.command().expansion});
  program_.grasps.push_back(std::move(solve));
}

}  // namespace hf::script
