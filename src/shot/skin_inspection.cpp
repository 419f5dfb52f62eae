#include "shot/skin_inspection.h"

#include "shot/shot.h"

#include <cmath>

namespace hf::shot {

namespace {

// Twice the mean edge length of the rest mesh: a few edges per grid cell for the intersection count
// (only its speed depends on it).
double intersectionCell(std::span<const Vec3f> positions, std::span<const std::uint32_t> indices) {
  double sum = 0;
  for (std::size_t t = 0; t + 2 < indices.size(); t += 3)
    for (int c = 0; c < 3; ++c) sum += (positions[indices[t + c]] - positions[indices[t + (c + 1) % 3]]).length();
  const double mean = indices.empty() ? 0.0 : sum / static_cast<double>(indices.size());
  return mean > 0 && std::isfinite(mean) ? 2 * mean : 0.003;
}

// A region's share of the skin's crossing pairs, split into folds and contacts (RegionMeasure). An
// empty mask is the whole skin, whose folds and contacts are told by the parts.
void countPairs(std::span<const mesh::TrianglePair> pairs, std::span<const std::uint8_t> mask, std::span<const std::uint8_t> parts,
                RegionMeasure& m) {
  for (const mesh::TrianglePair& pair : pairs) {
    const std::uint8_t partA = parts[pair.first], partB = parts[pair.second];
    if (mask.empty()) {
      ++m.intersectingPairs;
      if (partA == partB) {
        ++m.foldPairs;
      } else {
        ++m.contactPairs;
        ++m.contactsWith[partA];
        ++m.contactsWith[partB];
      }
      continue;
    }
    const bool inA = mask[pair.first] != 0, inB = mask[pair.second] != 0;
    if (!inA && !inB) continue;
    ++m.intersectingPairs;
    if (inA && inB) {
      ++m.foldPairs;
    } else {
      ++m.contactPairs;
      ++m.contactsWith[inA ? partB : partA];
    }
  }
}

Vec3f translation(const Mat44f& frame) { return Vec3f(frame[3][0], frame[3][1], frame[3][2]); }

}  // namespace

SkinInspection::SkinInspection(const Shot& shot) {
  for (const Shot::HandView& hand : shot.hands()) {
    const mesh::TriangleMesh& rest = hand.model->skin;
    HandSetup setup;
    setup.side = hand.side;
    setup.regions = jld::skinRegions(shot.skeleton(), hand.side, rest.positions, rest.indices);
    for (const jld::SkinRegion& region : setup.regions) {
      const Vec3f apex = shot.skeleton().joints[static_cast<std::size_t>(region.joint)].restPosition;
      setup.restVolumes.push_back(jld::regionVolume(rest.positions, rest.indices, region.triangles, apex));
      setup.regionVertices.push_back(mesh::verticesOfTriangles(rest.positions.size(), rest.indices, region.triangles));
    }
    setup.restVolumes.push_back(mesh::signedVolume(rest.positions, rest.indices));
    // The fingers' regions come in THUMB .. PINKY order; a triangle in none is the palm and arm's.
    setup.triangleParts.assign(rest.indices.size() / 3, std::uint8_t(kSkinPartLabels.size() - 1));
    std::uint8_t finger = 0;
    for (const jld::SkinRegion& region : setup.regions) {
      if (!region.wholeFinger) continue;
      for (std::size_t t = 0; t < region.triangles.size(); ++t)
        if (region.triangles[t]) setup.triangleParts[t] = finger;
      ++finger;
    }
    // Welded at seams like the shot's own recomputed normals (Shot::bindSurface).
    setup.adjacency = mesh::buildVertexTriangles(rest.positions, rest.indices, rest.normals);
    setup.cellSize = intersectionCell(rest.positions, rest.indices);
    hands_.push_back(std::move(setup));
  }
}

HandMeasure SkinInspection::measureHand(const Shot& shot, const HandSetup& setup, std::span<const Vec3f> positions,
                                        std::span<const Vec3f> normals, bool atRest) const {
  const Shot::HandView* view = nullptr;
  const std::vector<Shot::HandView> views = shot.hands();
  for (const Shot::HandView& h : views)
    if (h.side == setup.side) view = &h;
  const std::span<const std::uint32_t> indices = view->model->skin.indices;
  HandMeasure hand;
  hand.side = setup.side;
  hand.posed = view->posed && !atRest;
  hand.vertices = positions.size();
  hand.triangles = indices.size() / 3;
  const std::vector<float> minAngles = mesh::minimumAngles(positions, indices);
  // A hand without normals (none in its file) shades with its facets: nothing leans.
  const std::vector<float> deviation = normals.size() == positions.size()
                                           ? mesh::shadingNormalDeviation(positions, indices, setup.adjacency, normals)
                                           : std::vector<float>(positions.size(), 0.0f);
  // Every crossing pair once for the whole skin; each region takes its share of the list.
  const std::vector<mesh::TrianglePair> pairs = mesh::selfIntersectingPairList(positions, indices, setup.cellSize);
  for (std::size_t r = 0; r <= setup.regions.size(); ++r) {
    const bool whole = r == setup.regions.size();
    RegionMeasure m;
    const std::span<const std::uint8_t> mask = whole ? std::span<const std::uint8_t>() : std::span<const std::uint8_t>(setup.regions[r].triangles);
    if (whole) {
      m.name = std::string(script::kSideNames[static_cast<int>(setup.side)]);
      m.label = "whole skin";
      m.wholeSkin = true;
      m.volume = mesh::signedVolume(positions, indices);
    } else {
      const jld::SkinRegion& region = setup.regions[r];
      m.name = region.name;
      m.label = region.label;
      m.wholeFinger = region.wholeFinger;
      const std::size_t joint = static_cast<std::size_t>(region.joint);
      const Vec3f apex = atRest ? shot.skeleton().joints[joint].restPosition : translation(shot.worldFrames()[joint]);
      m.volume = jld::regionVolume(positions, indices, mask, apex);
    }
    m.restVolume = setup.restVolumes[r];
    m.volumeChange = m.restVolume != 0 ? m.volume / m.restVolume - 1.0 : 0.0;
    m.quality = mesh::triangleQuality(minAngles, mask, kSliverDegrees);
    m.triangles = m.quality.triangles;
    countPairs(pairs, mask, setup.triangleParts, m);
    if (whole) m.normalDeviation = mesh::summarizeAngles(deviation);
    else m.normalDeviation = mesh::summarizeAngles(mesh::maskedValues(deviation, setup.regionVertices[r]));
    hand.regions.push_back(std::move(m));
  }
  return hand;
}

std::vector<HandMeasure> SkinInspection::measure(const Shot& shot) const {
  std::vector<HandMeasure> out;
  const std::vector<Shot::HandView> views = shot.hands();
  for (std::size_t h = 0; h < hands_.size() && h < views.size(); ++h) out.push_back(measureHand(shot, hands_[h], views[h].positions, views[h].normals, false));
  return out;
}

std::vector<HandMeasure> SkinInspection::measureRest(const Shot& shot) const {
  std::vector<HandMeasure> out;
  const std::vector<Shot::HandView> views = shot.hands();
  for (std::size_t h = 0; h < hands_.size() && h < views.size(); ++h)
    out.push_back(measureHand(shot, hands_[h], views[h].model->skin.positions, views[h].model->skin.normals, true));
  return out;
}

}  // namespace hf::shot
