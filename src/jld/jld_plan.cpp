// The binding's layout for the per-frame job (jld.h, JldPlan): the influences as structure of
// arrays in batches of one segment, side and basis sample, and what each batch's loop can skip.
#include "jld/jld.h"
#include "jld/jld_formulas.h"

#include <algorithm>
#include <cstdint>

namespace hf::jld {

void planBinding(JldBinding& binding) {
  JldPlan& plan = binding.plan;
  plan = {};
  const std::size_t n = binding.vertexCount();
  for (std::size_t v = 0; v < n; ++v) {
    const std::uint32_t count = binding.offsets[v + 1] - binding.offsets[v];
    if (count == 0) plan.unboundVertices.push_back(static_cast<std::uint32_t>(v));
    // Only pairs of segments that move relative to each other change the palm's thickness.
    bool varies = false;
    for (std::uint32_t l = binding.offsets[v] + 1; l < binding.offsets[v + 1]; ++l)
      for (std::uint32_t k = 0; k < l - binding.offsets[v]; ++k) varies = varies || binding.influences[l].pairLength[k] >= 0;
    if (!varies) continue;
    plan.multiVertices.push_back(static_cast<std::uint32_t>(v));
    // Its pairs, as thicknessOf (jld.cpp) visits them: all but the rigid ones (a negative length).
    if (plan.pairBegin.empty()) plan.pairBegin.push_back(0);
    const Influence* first = binding.influences.data() + binding.offsets[v];
    const std::uint32_t kept = std::min<std::uint32_t>(count, kMaxInfluences);
    for (std::uint32_t l = 1; l < kept; ++l)
      for (std::uint32_t k = 0; k < l; ++k) {
        if (first[l].pairLength[k] < 0) continue;
        plan.pairSegmentK.push_back(first[k].segment);
        plan.pairSegmentL.push_back(first[l].segment);
        plan.pairRatioK.push_back(first[k].ratio);
        plan.pairRatioL.push_back(first[l].ratio);
        plan.pairWeightK.push_back(first[k].weight);
        plan.pairWeightL.push_back(first[l].weight);
        plan.pairLength.push_back(first[l].pairLength[k]);
      }
    plan.pairBegin.push_back(static_cast<std::uint32_t>(plan.pairLength.size()));
  }
  // The thumb web: the vertices with influences both on segments turning with the thumb and on
  // others but the thumb's carpal span (jld.cpp, thumbWebVertex).
  const std::vector<Segment>& segments = binding.segments.segments;
  for (const Segment& segment : segments)
    if (segment.webPartner >= 0) plan.webJoint = segment.proximal;
  const int carpal = plan.webJoint >= 0 ? binding.segments.arriving[static_cast<std::size_t>(plan.webJoint)] : -1;
  for (std::size_t v = 0; plan.webJoint >= 0 && v < n; ++v) {
    float thumb = 0, other = 0;
    for (std::uint32_t k = binding.offsets[v]; k < binding.offsets[v + 1]; ++k) {
      const Influence& x = binding.influences[k];
      if (x.segment != carpal) (segments[x.segment].turnsWithThumb ? thumb : other) += x.weight;
    }
    if (!(thumb > 0) || !(other > 0)) continue;
    plan.webVertices.push_back(static_cast<std::uint32_t>(v));
  }
  // The slots sorted by batch key; within a batch in vertex order (the vertices' reads of their
  // slots then go nearly in sequence).
  std::vector<std::uint32_t> vertexOf(binding.influences.size());
  for (std::size_t v = 0; v < n; ++v)
    for (std::uint32_t k = binding.offsets[v]; k < binding.offsets[v + 1]; ++k) vertexOf[k] = static_cast<std::uint32_t>(v);
  auto key = [&](std::uint32_t i) {
    const Influence& x = binding.influences[i];
    return (static_cast<std::uint64_t>(x.segment) << 48) | (static_cast<std::uint64_t>(x.palmSide) << 40) |
           (static_cast<std::uint64_t>(x.sample) << 32) | vertexOf[i];
  };
  std::vector<std::uint32_t> order(binding.influences.size());
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key(a) < key(b); });
  plan.slotOf.assign(binding.influences.size(), 0);
  for (std::uint32_t i : order) {
    const Influence& x = binding.influences[i];
    const auto slot = static_cast<std::uint32_t>(plan.vertex.size());
    if (plan.batches.empty() || plan.batches.back().segment != x.segment || plan.batches.back().palmSide != x.palmSide ||
        plan.batches.back().sample != x.sample)
      plan.batches.push_back({slot, slot, x.segment, x.sample, x.palmSide, 0});
    JldPlan::Batch& batch = plan.batches.back();
    batch.end = slot + 1;
    if (x.backWeightP != formulas::kNoRoundBack) batch.features |= JldPlan::kRoundBackP;
    if (x.backWeightD != formulas::kNoRoundBack) batch.features |= JldPlan::kRoundBackD;
    if (x.bell > formulas::kFoldMinBell) batch.features |= JldPlan::kFoldBells;  // else the cap of bell 0
    plan.slotOf[i] = slot;
    plan.vertex.push_back(vertexOf[i]);
    plan.fraction.push_back(x.fraction);
    plan.weight.push_back(x.weight);
    plan.cx.push_back(x.coords.x);
    plan.cy.push_back(x.coords.y);
    plan.cz.push_back(x.coords.z);
    plan.roundY.push_back(x.roundY);
    plan.roundZ.push_back(x.roundZ);
    plan.muscle.push_back(x.muscle);
    plan.bell.push_back(x.bell);
    plan.distal.push_back(x.distalEnd ? 1.0f : 0.0f);
    plan.contactP.push_back(x.contactP);
    plan.contactD.push_back(x.contactD);
    plan.thickness.push_back(x.thickness);
    plan.backP.push_back(x.backWeightP);
    plan.backD.push_back(x.backWeightD);
  }
  for (std::vector<float>* a : {&plan.fraction, &plan.weight, &plan.cx, &plan.cy, &plan.cz, &plan.roundY, &plan.roundZ, &plan.muscle,
                                &plan.bell, &plan.distal, &plan.contactP, &plan.contactD, &plan.thickness, &plan.backP, &plan.backD})
    a->resize(a->size() + JldPlan::kPadding, 0.0f);
}

}  // namespace hf::jld
