// The arm's inverse kinematics: REACH side landmark key target [APPROACH dx dy dz] [STANDOFF mm]
// [HOLD key2] (docs/language.md; the solver: docs/grasping.md, "REACH").
#include "script/resolver.h"

#include <charconv>

namespace hf::script {

namespace {
// Whether a word reads as a number, as ArgReader::number takes it (a whole unquoted word).
bool readsAsNumber(const Token& token) {
  double ignored = 0;
  const char* begin = token.text.data();
  const char* end = begin + token.text.size();
  if (begin != end && *begin == '+') ++begin;
  auto [ptr, ec] = std::from_chars(begin, end, ignored);
  return !token.quoted && begin != end && ptr == end && ec != std::errc::invalid_argument;
}
}  // namespace

bool Resolver::readReachTarget(ArgReader& args, ReachSolve& solve) {
  const Token* first = args.peek();
  if (!first) {
    args.fail(args.command().endLoc, 1, "REACH: missing the target (a point x y z, or an object name)");
    return false;
  }
  solve.targetLoc = first->loc;
  solve.targetLength = first->length;
  if (readsAsNumber(*first)) {
    std::optional<Vec3f> p = args.vec3("target");
    if (!p) return false;
    solve.point = *p;
    return true;
  }
  const Token* object = args.word("target object");
  solve.object = object->text;
  if (!args.atEnd() && !args.peek()->quoted && args.peekUpper() == "FACET") {
    args.word("FACET");
    const Token* facetToken = args.peek();
    std::optional<int> facet = args.integer("target facet", 0, 100'000'000);
    if (!facet) return false;
    solve.facet = *facet;
    solve.facetLoc = facetToken->loc;
  }
  pendingObjectRefs_.push_back({object->loc, object->length, object->text, args.command().expansion});
  return true;
}

void Resolver::reach(ArgReader& args) {
  ReachSolve solve;
  solve.loc = args.command().name.loc;
  std::optional<Side> side = readSide(args);
  const Token* landmark = side ? args.word("landmark name (handfactory landmarks lists them)") : nullptr;
  if (!landmark) return;
  if (readsAsNumber(*landmark)) {
    args.fail(landmark->loc, landmark->length, "REACH: the hand's point must be a landmark name (PALM_CENTER, INDEX_PAD3 ...), got '" + landmark->text + "'");
    return;
  }
  solve.side = *side;
  solve.landmark = landmark->text;
  solve.landmarkLoc = landmark->loc;
  std::optional<int> key = args.integer("keyframe", 0, kMaxKey);
  if (!key) return;
  solve.key = *key;
  if (!readReachTarget(args, solve)) return;
  const Token* standoffToken = nullptr;
  while (args.ok() && !args.atEnd()) {
    static constexpr std::string_view kOptions[] = {"APPROACH", "STANDOFF", "HOLD", "FACET"};
    const Token* optionToken = args.peek();
    std::optional<std::string> option = args.choice("REACH option", kOptions);
    if (!option) return;
    if (*option == "FACET") {
      args.fail(optionToken->loc, optionToken->length,
                solve.point ? "REACH: FACET is for an object target, not a point" : "REACH: FACET comes right after the target object");
      return;
    }
    if (*option == "APPROACH") {
      const Token* first = args.peek();
      std::optional<Vec3f> d = args.vec3("approach direction");
      if (!d) return;
      if (!(d->length() > 1e-9f)) {
        args.fail(first->loc, first->length, "REACH: the APPROACH direction must not be zero");
        return;
      }
      solve.approach = d->normalized();
    } else if (*option == "STANDOFF") {
      standoffToken = args.peek();
      if (auto mm = args.number("standoff (millimetres)", 0, kMaxReachStandoff * 1000)) solve.standoff = *mm / 1000;
    } else {
      const Token* holdToken = args.peek();
      if (auto k = args.integer("keyframe to hold to", 0, kMaxKey)) {
        if (*k <= solve.key) {
          args.fail(holdToken->loc, holdToken->length, "REACH: HOLD " + holdToken->text + " must be a keyframe after " + std::to_string(solve.key));
          return;
        }
        solve.holdUntil = *k;
      }
    }
  }
  if (!args.ok()) return;
  if (solve.point && standoffToken && !solve.approach) {
    args.fail(standoffToken->loc, standoffToken->length, "REACH: a STANDOFF from a point needs an APPROACH (the direction to hold back along)");
    return;
  }
  if (!solve.point && !standoffToken) solve.standoff = kDefaultReachStandoff;
  // Seven keys at the keyframe, seven more at HOLD's: counted like any joint command's.
  if (!admitKeys(args, kReachAngles.size() * (solve.holdUntil ? 2 : 1))) return;
  const std::size_t index = program_.reaches.size();
  for (std::size_t a = 0; a < kReachAngles.size(); ++a) {
    const JointRef joint{solve.side, kReachAngles[a].joint, Finger::Index};
    const int track = program_.joints[jointIndex(joint)].tracks[static_cast<int>(kReachAngles[a].dof)];
    // A later REACH at the same key takes over: its keys are written after this one's.
    for (int k : {solve.key, solve.holdUntil.value_or(-1)})
      if (k >= 0) reachClaims_.push_back({track, k, index, static_cast<int>(a)});
  }
  program_.reaches.push_back(std::move(solve));
}

void Resolver::noteReachOverrides(int trackIndex, const KeyLoop& keys) {
  // The claims are few (14 per REACH): a loop of 100,000 keys costs one pass over them.
  std::erase_if(reachClaims_, [&](const ReachClaim& claim) {
    if (claim.track != trackIndex || claim.key < keys.first || claim.key > keys.last || (claim.key - keys.first) % keys.step != 0) return false;
    program_.reaches[claim.reach].kept.push_back({claim.angle, claim.key});
    return true;
  });
}

}  // namespace hf::script
