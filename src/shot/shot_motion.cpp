// The shot stage's imported animation: each ANIMATION clip loaded, matched to its side's rig,
// converted to joint angles (hand/motion_import.h) and written into the shot's own Program as
// timed keys.
//
// Precedence (docs/interop.md, "Importing animation"): clips are applied in script order. A clip
// covers the span from its START keyframe's time to that plus its duration. On the tracks it
// drives, within that span, it replaces the keys of commands written before it (and the samples
// of earlier clips); a joint command written after it wins on the span of its own keys
// (keyTime(key1) to keyTime(key2)): the clip's samples there are dropped and the spline joins the
// command's keys to the clip's samples on either side. Keys solved by REACH, AUTO_* and GRASP are
// written after the clips and hold at their keyframes (the timeline keeps a key over a sample at
// the same time).
#include "shot/shot.h"

#include "hand/skinned_gltf.h"
#include "script/diagnostics.h"

#include <algorithm>

namespace hf::shot {

namespace {

// The animation a clip names, or an error at its name or index (nullopt).
std::optional<int> selectAnimation(const script::ClipDecl& decl, const hand::ClipFile& clip, script::Diagnostics& diagnostics) {
  const std::string command = decl.fromHand ? "HAND " : "ANIMATION ";
  const std::string what = command + std::string(script::kSideNames[static_cast<int>(decl.side)]);
  if (clip.animations.empty()) {
    diagnostics.error(decl.fileLoc, decl.fileLength, what + ": " + clip.file.string() + " has no animations");
    return std::nullopt;
  }
  if (decl.name) {
    for (std::size_t a = 0; a < clip.animations.size(); ++a)
      if (clip.animations[a].name == *decl.name) return static_cast<int>(a);
    std::vector<std::string_view> names;
    for (const hand::ClipAnimation& animation : clip.animations) names.push_back(animation.name);
    diagnostics.error(decl.clipLoc, decl.clipLength,
                      what + ": " + clip.file.string() + " has no animation named '" + *decl.name + "'" + script::didYouMean(*decl.name, names) +
                          "; its animations: " + clip.animationList());
    return std::nullopt;
  }
  const int index = decl.index.value_or(0);
  if (static_cast<std::size_t>(index) >= clip.animations.size()) {
    diagnostics.error(decl.clipLoc, decl.clipLength,
                      what + ": animation " + std::to_string(index) + " is out of range: " + clip.file.string() + " has " +
                          std::to_string(clip.animations.size()) + " (0 to " + std::to_string(clip.animations.size() - 1) + "): " + clip.animationList());
    return std::nullopt;
  }
  return index;
}

// The clip's channels name joints of the other side only (Mixamo names say their side): an error.
bool checkSide(const script::ClipDecl& decl, const hand::ClipFile& clip, int animation, script::Diagnostics& diagnostics) {
  std::string other;
  bool own = false;
  for (const hand::RotationChannel& channel : clip.animations[static_cast<std::size_t>(animation)].rotations) {
    const std::optional<hand::StandardJoint> joint = hand::standardJointName(clip.nodes[static_cast<std::size_t>(channel.node)].name);
    if (!joint || !joint->side) continue;
    if (*joint->side == decl.side) own = true;
    else if (other.empty()) other = clip.nodes[static_cast<std::size_t>(channel.node)].name;
  }
  if (own || other.empty()) return true;
  const std::string_view side = script::kSideNames[static_cast<int>(decl.side)];
  const std::string_view otherSide = script::kSideNames[decl.side == script::Side::Left ? 1 : 0];
  diagnostics.error(decl.loc, 9,
                    std::string(decl.fromHand ? "HAND " : "ANIMATION ") + std::string(side) + ": the clip moves " + std::string(otherSide) +
                        " joints ('" + other + "'): it is the other hand's clip; use ANIMATION " +
                        std::string(otherSide));
  return false;
}

bool inLoop(const script::ClipDecl::LaterKeys& loop, int key) {
  return key >= loop.first && key <= loop.last && (key - loop.first) % loop.step == 0;
}

}  // namespace

// Long: per clip the steps in order (load, select, side, rig, convert, apply with the precedence
// rule), each with its own located error.
void Shot::importClips(const skeleton::Skeleton& defaultSkeleton, const std::optional<hand::RiggedHand> (&rigged)[2],
                       const std::optional<hand::SkinnedHand> (&skins)[2], const mesh::AssetPolicy& assetPolicy,
                       script::Diagnostics& diagnostics) {
  if (program_.clips.empty()) return;
  std::uint64_t timedKeys = 0;
  for (std::size_t c = 0; c < program_.clips.size(); ++c) {
    const script::ClipDecl& decl = program_.clips[c];
    const int side = static_cast<int>(decl.side);
    const std::string what = std::string(decl.fromHand ? "HAND " : "ANIMATION ") + std::string(script::kSideNames[static_cast<std::size_t>(side)]);
    try {
      const hand::ClipFile clip = hand::loadClipFile(decl.file, assetPolicy);
      const std::optional<int> animation = selectAnimation(decl, clip, diagnostics);
      if (!animation || !checkSide(decl, clip, *animation, diagnostics)) continue;
      // The rig: the side's glTF hand, or else the clip file's own skin.
      const std::optional<script::HandDecl>& handDecl = program_.hands[side];
      std::optional<hand::SkinnedHand> ownSkin;
      std::optional<hand::RiggedHand> ownRig;
      const hand::SkinnedHand* skin = nullptr;
      const hand::RiggedHand* rig = nullptr;
      if (handDecl && !handDecl->procedural) {
        if (!rigged[side] || !skins[side]) continue;  // the hand's own error is reported
        skin = &*skins[side];  // loaded once, by rigGltfHands
        rig = &*rigged[side];
      } else if (clip.hasSkin) {
        ownSkin = hand::loadSkinnedGltf(decl.file, assetPolicy);
        ownRig = hand::rigSkinnedHand(*ownSkin, decl.side, defaultSkeleton);
        skin = &*ownSkin;
        rig = &*ownRig;
      } else {
        diagnostics.error(decl.loc, 9,
                          what + ": " + decl.file.string() + " has no skin to match its joints with: declare HAND " +
                              std::string(script::kSideNames[static_cast<std::size_t>(side)]) + " file.glb (the rig the clip was made for), or give a clip file with its skinned hand");
        continue;
      }
      const hand::ImportedClip imported = hand::convertClip(clip, *animation, {skin, rig, &skeleton_}, decl.side, program_.fps, program_.joints);
      for (const hand::ClipCurve& curve : imported.curves) timedKeys += curve.degrees.size();
      if (timedKeys > program_.limits.keys) {
        diagnostics.error(decl.loc, 9, what + ": the clips' samples make " + std::to_string(timedKeys) + " keys, more than the keys limit (" +
                                           std::to_string(program_.limits.keys) + ")");
        return;
      }
      const double start = timeline_->keyTime(decl.startKey);
      const double stop = start + imported.times.back();
      constexpr double kSlack = 1e-9;
      for (const hand::ClipCurve& curve : imported.curves) {
        const int trackIndex = program_.joint(curve.joint).tracks[static_cast<int>(curve.dof)];
        if (trackIndex < 0) continue;
        script::Track& track = program_.tracks[static_cast<std::size_t>(trackIndex)];
        // The spans of the later commands' keys on this track.
        std::vector<std::pair<double, double>> later;
        for (const script::ClipDecl::LaterKeys& loop : decl.later)
          if (loop.track == trackIndex) later.emplace_back(timeline_->keyTime(loop.first), timeline_->keyTime(loop.last - (loop.last - loop.first) % loop.step));
        auto byLater = [&](double t) {
          return std::any_of(later.begin(), later.end(), [&](const auto& span) { return t >= span.first - kSlack && t <= span.second + kSlack; });
        };
        auto inSpan = [&](double t) { return t >= start - kSlack && t <= stop + kSlack; };
        // Earlier commands' keys and earlier clips' samples within the span give way.
        std::erase_if(track.keys, [&](const script::ScalarKey& key) {
          if (!inSpan(timeline_->keyTime(key.key))) return false;
          return std::none_of(decl.later.begin(), decl.later.end(), [&](const auto& loop) { return loop.track == trackIndex && inLoop(loop, key.key); });
        });
        std::erase_if(track.timedKeys, [&](const script::TimedKey& key) { return inSpan(key.time); });
        for (std::size_t i = 0; i < imported.times.size(); ++i) {
          const double t = start + imported.times[i];
          if (!byLater(t)) track.timedKeys.push_back({t, curve.degrees[i], decl.loc});
        }
        std::stable_sort(track.timedKeys.begin(), track.timedKeys.end(), [](const script::TimedKey& a, const script::TimedKey& b) { return a.time < b.time; });
      }
      ClipReport& report = clipReports_.emplace_back();
      report.clip = c;
      report.animationIndex = *animation;
      report.animation = clip.animations[static_cast<std::size_t>(*animation)].name;
      report.frames = static_cast<int>(imported.times.size());
      report.start = start;
      report.stop = stop;
      report.joints = imported.joints;
      for (const hand::ClipJointReport& joint : imported.joints)
        if (joint.beyondLimit > 0)
          diagnostics.warning(decl.loc, 9,
                              what + ": " + script::jointName(joint.joint) + " passes its limits in " + std::to_string(joint.beyondLimit) + " of " +
                                  std::to_string(report.frames) + " frames (kept as captured, not clamped)");
    } catch (const std::exception& e) {
      // AssetError messages start with the file's path.
      diagnostics.error(decl.loc, 9, what + ": " + e.what());
    }
  }
  timeline_.emplace(program_);
}

}  // namespace hf::shot
