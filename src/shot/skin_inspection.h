// The skin of a shot's hands measured as prepareFrame posed it, per joint region and whole: what
// `handfactory check --mesh` prints and what the tests and benchmarks of skin quality read.
// Self-intersecting triangle pairs, volume against rest, triangle shape and how far the shading
// normals lean from the surface; definitions in src/mesh/mesh_quality.h and src/jld/metrics.h.
#pragma once

#include "jld/metrics.h"
#include "mesh/mesh_analysis.h"
#include "mesh/mesh_quality.h"
#include "script/joints.h"

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace hf::shot {

class Shot;

// One region of one hand's skin, measured.
struct RegionMeasure {
  std::string name;          // "RIGHT.INDEX.KNUCKLES2", "RIGHT.INDEX" (a finger), "RIGHT" (the whole skin)
  std::string label;         // "index PIP", "index finger", "whole skin"
  bool wholeFinger = false;  // a whole finger (jld::fingerTriangles)
  bool wholeSkin = false;    // every triangle of the skin
  std::size_t triangles = 0;
  // Self-intersecting triangle pairs (mesh::selfIntersectingPairs, Embree rtcCollide's count) with at
  // least one triangle in the region; for the whole skin, every pair. Split in two:
  //   - foldPairs: both triangles in the region: the region's skin crossing itself (a fold of the
  //     joint's crease). For the whole skin: both in the same part (one finger, or the palm and arm).
  //   - contactPairs: the other triangle outside the region: the region passing into another part of
  //     the skin that the pose brings against it (a fingertip into the palm, the thumb over the
  //     index, two neighbouring fingers pressed together). For the whole skin: between two parts.
  // intersectingPairs == foldPairs + contactPairs.
  std::size_t intersectingPairs = 0;
  std::size_t foldPairs = 0;
  std::size_t contactPairs = 0;
  // contactPairs by the part the other triangle lies in, in kSkinPartLabels order (for the whole skin,
  // each contact pair counts for both of its parts). Parts with no contact included (zeros).
  std::array<std::size_t, 6> contactsWith{};
  // Volumes in cubic metres. A region's is jld::regionVolume: the cones from its joint's centre
  // (rest: its rest position; posed: where the frame put it) over the region's triangles; a
  // finger's apex is its KNUCKLES1. The whole skin's is mesh::signedVolume of the closed skin.
  double restVolume = 0, volume = 0;
  double volumeChange = 0;   // volume / restVolume - 1 (0.05: 5 % larger); 0 when restVolume is 0
  mesh::TriangleQuality quality;  // minimum angles of the region's triangles; slivers under 20 degrees
  // Per vertex of the region's triangles, the angle (degrees) between its shading normal and its
  // geometric (area-weighted face) normal: mesh::shadingNormalDeviation.
  mesh::AngleSummary normalDeviation;
};

// The parts of a skin that contacts are told by: the five fingers (jld::fingerTriangles) and the rest
// (the palm, the wrist and the arm), in RegionMeasure::contactsWith's order.
inline constexpr std::array<std::string_view, 6> kSkinPartLabels = {"thumb finger", "index finger", "middle finger",
                                                                    "ring finger",  "pinky finger", "palm and arm"};

// One hand's skin, measured.
struct HandMeasure {
  script::Side side = script::Side::Right;
  bool posed = true;                  // false: the skin is not in the scene (its error was reported) and sits at rest
  std::size_t vertices = 0, triangles = 0;
  std::vector<RegionMeasure> regions;  // jld::skinRegions' order, then the whole skin last
};

// Set up once per shot (the regions, the rest volumes and the adjacency are the rest mesh's), then
// measure() after each prepareFrame. Holds no pointer into the shot.
class SkinInspection {
 public:
  explicit SkinInspection(const Shot& shot);

  // Every hand of the shot as it is posed now: its deformed positions and shading normals.
  std::vector<HandMeasure> measure(const Shot& shot) const;
  // Every hand's rest mesh with its own normals (for the default hand, the exact normals of the
  // surface it was polygonised from): the shape of the mesh before any deformation.
  std::vector<HandMeasure> measureRest(const Shot& shot) const;

  // The triangle shape threshold (degrees): a triangle whose smallest angle is below it is a sliver.
  static constexpr double kSliverDegrees = 20.0;

 private:
  struct HandSetup {
    script::Side side;
    std::vector<jld::SkinRegion> regions;
    std::vector<double> restVolumes;  // per region, then the whole skin
    mesh::VertexTriangles adjacency;
    std::vector<std::vector<std::uint8_t>> regionVertices;  // per region, mesh::verticesOfTriangles
    std::vector<std::uint8_t> triangleParts;  // per triangle, its index in kSkinPartLabels
    double cellSize = 0.003;          // the intersection grid's cell: twice the mean rest edge
  };
  HandMeasure measureHand(const Shot& shot, const HandSetup& setup, std::span<const Vec3f> positions, std::span<const Vec3f> normals,
                          bool atRest) const;
  std::vector<HandSetup> hands_;  // in Shot::hands() order
};

}  // namespace hf::shot
