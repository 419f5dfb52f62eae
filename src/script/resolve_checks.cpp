// The whole-script checks, run once every command is read: keys sorted, object names resolved,
// the frame within its budget, OBJECTS intervals apart, key times increasing, suspicious keys.
#include "script/resolver.h"

#include "script/frame_budget.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>

namespace hf::script {

// Whole-script checks, once every command is read.
void Resolver::finish() {
  normaliseKeys();
  program_.keyTimings.reserve(keyTimings_.size());
  for (const auto& [key, timing] : keyTimings_) program_.keyTimings.push_back(timing);
  checkFrame();
  resolveObjectReferences();
  checkAttachmentOverlaps();
  checkKeyTimes();
  warnAboutKeys();
}

// Every track's keys sorted by key number, one per key.
void Resolver::normaliseKeys() {
  for (std::size_t t = 0; t < program_.tracks.size(); ++t) mergeKeys(static_cast<int>(t));
}

void Resolver::resolveObjectReferences() {
  std::vector<std::string_view> names;
  for (const ObjectDecl& object : program_.objects) names.push_back(object.name);
  std::vector<std::string_view> materialNames = names;  // MATERIAL may also mean SKIN or NAILS
  materialNames.insert(materialNames.end(), std::begin(kMaterialTargets), std::end(kMaterialTargets));
  for (const ObjectRef& ref : pendingObjectRefs_) {
    if (objectIndex_.count(toUpper(ref.name))) continue;
    std::string hint = didYouMean(ref.name, ref.material ? materialNames : names);
    diagnostics_.error(ref.loc, ref.length, "unknown object '" + ref.name + "'" + hint +
                                                (names.empty() && hint.empty() ? " (the script declares no OBJECT)" : ""));
    noteExpansion(ref.expansion.get(), diagnostics_);
  }
  for (AttachmentDecl& a : program_.attachments) a.objectIndex = objectIndexOf(a.object);
  for (ContactSolve& c : program_.contacts) c.objectIndex = objectIndexOf(c.object);
  for (ReachSolve& r : program_.reaches)
    if (!r.point) r.objectIndex = objectIndexOf(r.object);
  for (GraspSolve& g : program_.grasps) g.objectIndex = objectIndexOf(g.object);
  for (MaterialDecl& m : program_.materials)
    if (m.target == MaterialTarget::Object) m.objectIndex = objectIndexOf(m.object);
  if (!program_.cameraSettings.focusObject.empty()) program_.cameraSettings.focusObjectIndex = objectIndexOf(program_.cameraSettings.focusObject);
}

// The index into Program::objects of that name (case-insensitive), or -1.
int Resolver::objectIndexOf(const std::string& name) const {
  auto found = objectIndex_.find(toUpper(name));
  return found == objectIndex_.end() ? -1 : found->second;
}

// The KEY command of a key number (keyTimings is sorted by then), or nullptr.
const KeyTiming* Resolver::findTiming(int key) const {
  auto it = std::lower_bound(program_.keyTimings.begin(), program_.keyTimings.end(), key,
                             [](const KeyTiming& t, int k) { return t.key < k; });
  return it != program_.keyTimings.end() && it->key == key ? &*it : nullptr;
}

// The frame the script asks for against ResourceLimits::samplesPerFrame and frameMemory, as
// `render` writes it by default: every AOV in the EXR, and the file formats of its OUTPUT (both
// EXR and PNG without an .exr or .png extension). The command line's overrides are checked again
// by `render` itself. Located at SAMPLES (for samples) or RESOLUTION, whichever the script has.
void Resolver::checkFrame() {
  FrameShape shape{program_.width, program_.height, program_.samples, kAllAovChannels, true, true};
  if (program_.output) {
    std::string extension = std::filesystem::path(program_.output->pattern).extension().string();
    for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (extension == ".exr") shape.png = false;
    if (extension == ".png") shape.exr = false;
  }
  if (!shape.exr) shape.aovChannels = 0;  // PNG carries colour only: render draws no AOVs for it
  const std::optional<FrameBudgetError> error = checkFrameBudget(shape, limits_);
  if (!error) return;
  const bool atSamples = error->samples && samplesAt_;
  const std::optional<Placed>& blamed = atSamples ? samplesAt_ : resolutionAt_;
  if (!blamed) {  // the default size and samples, over a lowered limit
    diagnostics_.error({scriptFile_, 0, 0}, 1, "the default frame: " + error->message);
    return;
  }
  diagnostics_.error(blamed->loc, blamed->length, std::string(atSamples ? "SAMPLES: " : "RESOLUTION: ") + error->message);
  noteExpansion(blamed->expansion.get(), diagnostics_);
}

// An object is held by one joint at a time: its OBJECTS intervals must not overlap.
void Resolver::checkAttachmentOverlaps() {
  std::vector<const AttachmentDecl*> sorted;
  for (const AttachmentDecl& a : program_.attachments)
    if (a.objectIndex >= 0) sorted.push_back(&a);
  std::stable_sort(sorted.begin(), sorted.end(), [](const AttachmentDecl* a, const AttachmentDecl* b) {
    return a->objectIndex != b->objectIndex ? a->objectIndex < b->objectIndex : a->start < b->start;
  });
  for (std::size_t i = 1; i < sorted.size(); ++i) {
    const AttachmentDecl& previous = *sorted[i - 1];
    const AttachmentDecl& next = *sorted[i];
    if (previous.objectIndex != next.objectIndex || next.start >= previous.stop) continue;
    const AttachmentDecl& later = previous.loc.line > next.loc.line || previous.loc.file != next.loc.file ? previous : next;
    const AttachmentDecl& earlier = &later == &previous ? next : previous;
    diagnostics_.error(later.loc, 7, "OBJECTS: " + later.object + " is held by " + jointName(earlier.joint) + " from " +
                                         ArgReader::formatNumber(earlier.start) + " to " + ArgReader::formatNumber(earlier.stop) +
                                         " s (line " + std::to_string(earlier.loc.line) + "); this interval, " +
                                         ArgReader::formatNumber(later.start) + " to " + ArgReader::formatNumber(later.stop) + " s, overlaps it");
  }
}

void Resolver::warnAboutKeys() {
  // A joint angle beyond what the joint can do.
  for (const JointSettings& joint : program_.joints) {
    for (int d = 0; d < kDofCount; ++d) {
      if (joint.tracks[d] < 0) continue;
      for (const ScalarKey& k : program_.tracks[joint.tracks[d]].keys) {
        if (std::fabs(k.value) <= joint.limits[d]) continue;
        diagnostics_.warning(k.loc, 1, program_.tracks[joint.tracks[d]].name + " is " + ArgReader::formatNumber(k.value) + " degrees at key " +
                                           std::to_string(k.key) + ", beyond the joint's limit of " + ArgReader::formatNumber(joint.limits[d]));
      }
    }
  }
  // A parameter given one key only: it never moves, which is rarely what a keyed command meant.
  // (Not on the hand joints of a side an ANIMATION clip drives: the clip's samples move them too.)
  std::vector<char> clipDriven(program_.tracks.size(), 0);
  for (const ClipDecl& clip : program_.clips)
    for (const JointSettings& joint : program_.joints)
      if (joint.joint.side == clip.side && joint.joint.kind != JointKind::Shoulder && joint.joint.kind != JointKind::Elbow)
        for (int d = 0; d < kDofCount; ++d)
          if (joint.tracks[d] >= 0) clipDriven[static_cast<std::size_t>(joint.tracks[d])] = 1;
  for (std::size_t t = 0; t < program_.tracks.size(); ++t) {
    const Track& track = program_.tracks[t];
    if (track.keys.size() != 1 || clipDriven[t]) continue;
    const ScalarKey& k = track.keys.front();
    diagnostics_.warning(k.loc, 1, track.name + " has a single key (key " + std::to_string(k.key) + "): it stays at " +
                                       ArgReader::formatNumber(k.value) + " for the whole shot");
  }
  // With KEY commands in use, a key without one is probably forgotten.
  if (program_.keyTimings.empty()) return;
  std::map<int, FileLoc> used;
  for (const Track& track : program_.tracks)
    for (const ScalarKey& k : track.keys) used.emplace(k.key, k.loc);
  for (const ContactSolve& c : program_.contacts) used.emplace(c.key, c.loc);
  for (const ClipDecl& clip : program_.clips) used.emplace(clip.startKey, clip.loc);
  for (const auto& [key, loc] : used) {
    if (!findTiming(key)) diagnostics_.warning(loc, 1, "key " + std::to_string(key) + " has no KEY command: it is at " + std::to_string(key) + " s by default");
  }
}

// Key times must increase with key numbers for every key in use.
void Resolver::checkKeyTimes() {
  std::map<int, FileLoc> used;
  for (const Track& track : program_.tracks)
    for (const ScalarKey& k : track.keys) used.emplace(k.key, k.loc);
  for (const KeyTiming& timing : program_.keyTimings) used.emplace(timing.key, timing.loc);
  for (const ClipDecl& clip : program_.clips) used.emplace(clip.startKey, clip.loc);
  auto timeOf = [&](int key) {
    const KeyTiming* timing = findTiming(key);
    return timing ? std::pair<double, bool>{timing->time, true} : std::pair<double, bool>{static_cast<double>(key), false};
  };
  const std::pair<const int, FileLoc>* previous = nullptr;
  for (const auto& entry : used) {
    if (previous) {
      auto [t0, explicit0] = timeOf(previous->first);
      auto [t1, explicit1] = timeOf(entry.first);
      if (!(t1 > t0)) {
        auto describe = [](int key, double t, bool isExplicit) {
          return "key " + std::to_string(key) + " (" + ArgReader::formatNumber(t) + " s" + (isExplicit ? "" : " by default") + ")";
        };
        const FileLoc& loc = explicit1 ? entry.second : previous->second;
        diagnostics_.error(loc, 3, "keyframe times must increase with key numbers: " + describe(entry.first, t1, explicit1) +
                                       " is not after " + describe(previous->first, t0, explicit0));
      }
    }
    previous = &entry;
  }
}

}  // namespace hf::script
