#include "grasp/hand_poser.h"

#include "skeleton/forward_kinematics.h"

#include <stdexcept>

namespace hf::grasp {

void HandPoser::update() {
  skeleton::LocalToWorldJob fk{&skeleton_, &pose_, actor_, frames_, vertical_};
  if (!fk.Run()) throw std::logic_error("solveGrasps: forward kinematics refused its inputs");
  jld::JldPoseJob job{&skeleton_, hand_.binding, &pose_, frames_, vertical_, &jldPose_};
  if (!job.Run()) throw std::logic_error("solveGrasps: the JLD pose job refused its inputs");
  bool ok = jld::JldDeformJob{hand_.binding, &jldPose_, hand_.rest, positions_, scratch_}.Run();
  if (ok && skin_.fingerContact && !skin_.fingerContact->phalanges.empty()) ok = jld::FingerContactJob{skin_.fingerContact, frames_, positions_}.Run();
  if (ok && skin_.palmContact && !skin_.palmContact->phalanges.empty()) ok = jld::PalmContactJob{skin_.palmContact, frames_, positions_}.Run();
  if (ok && skin_.volumeRestore && !skin_.volumeRestore->fingers.empty())
    ok = jld::VolumeRestoreJob{skin_.volumeRestore, &jldPose_, positions_, volumeScratch_}.Run();
  if (!ok) throw std::logic_error("solveGrasps: the skin's deformation refused its inputs");
}

// The digits' skin: per digit and phalanx the vertices whose own (first) influence is its segment.
std::array<Digit, kDigits> digitsOf(const skeleton::Skeleton& skeleton, const HandSurface& hand, std::span<const std::uint32_t> indices, script::Side side,
                                    const script::Program& program) {
  std::array<Digit, kDigits> digits;
  const jld::JldBinding& binding = *hand.binding;
  std::vector<int> phalanxOfSegment(binding.segments.segments.size(), -1);
  for (int f = 0; f < kDigits; ++f) {
    Digit& digit = digits[static_cast<std::size_t>(f)];
    digit.finger = static_cast<script::Finger>(f);
    digit.ratio = digit.finger == script::Finger::Thumb ? kThumbRatios : kFingerRatios;
    for (int k = 0; k < 3; ++k) {
      const script::JointRef joint = knuckle(side, digit.finger, k);
      digit.limit[static_cast<std::size_t>(k)] = program.joint(joint).limits[static_cast<int>(script::Dof::Flexion)];
      const int j = skeleton.jointOf(joint);
      const int segment = j >= 0 ? binding.segments.leaving[static_cast<std::size_t>(j)] : -1;
      if (segment >= 0) phalanxOfSegment[static_cast<std::size_t>(segment)] = f * 3 + k;
    }
  }
  // Per vertex: its phalanx (digit * 3 + k, or -1) and its position in that phalanx's list.
  std::vector<int> phalanxOf(binding.vertexCount(), -1);
  std::vector<std::uint32_t> slot(binding.vertexCount(), 0);
  for (std::uint32_t v = 0; v < binding.vertexCount(); ++v) {
    if (binding.offsets[v] == binding.offsets[v + 1]) continue;
    const int p = phalanxOfSegment[binding.influences[binding.offsets[v]].segment];
    if (p < 0) continue;
    std::vector<std::uint32_t>& list = digits[static_cast<std::size_t>(p / 3)].phalanx[static_cast<std::size_t>(p % 3)];
    phalanxOf[v] = p;
    slot[v] = static_cast<std::uint32_t>(list.size());
    list.push_back(v);
  }
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
    const std::uint32_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
    if (a >= phalanxOf.size() || b >= phalanxOf.size() || c >= phalanxOf.size()) continue;
    const int p = phalanxOf[a];
    if (p < 0 || phalanxOf[b] != p || phalanxOf[c] != p) continue;
    digits[static_cast<std::size_t>(p / 3)].triangles[static_cast<std::size_t>(p % 3)].push_back({slot[a], slot[b], slot[c]});
  }
  // Per phalanx, the triangles touching it, over their own vertex list (local[v]: v's position in
  // it, or -1; reset after each phalanx).
  std::vector<std::int64_t> local(binding.vertexCount(), -1);
  for (int p = 0; p < kDigits * 3; ++p) {
    Digit& digit = digits[static_cast<std::size_t>(p / 3)];
    std::vector<std::uint32_t>& surface = digit.surface[static_cast<std::size_t>(p % 3)];
    std::vector<std::uint32_t>& surfaceIndices = digit.surfaceIndices[static_cast<std::size_t>(p % 3)];
    for (std::size_t t = 0; t + 2 < indices.size(); t += 3) {
      const std::uint32_t corners[3] = {indices[t], indices[t + 1], indices[t + 2]};
      if (corners[0] >= phalanxOf.size() || corners[1] >= phalanxOf.size() || corners[2] >= phalanxOf.size()) continue;
      if (phalanxOf[corners[0]] != p && phalanxOf[corners[1]] != p && phalanxOf[corners[2]] != p) continue;
      for (std::uint32_t v : corners) {
        if (local[v] < 0) local[v] = static_cast<std::int64_t>(surface.size()), surface.push_back(v);
        surfaceIndices.push_back(static_cast<std::uint32_t>(local[v]));
      }
    }
    for (std::uint32_t v : surface) local[v] = -1;
  }
  return digits;
}

}  // namespace hf::grasp
