// The nearest facet of a solid to many points: a bounding-volume hierarchy over its triangles, for
// `check --contacts`' listing of every fingertip's and every bone's nearest facet of each object
// (grasp::nearestFacet tries every triangle, which is too slow for thousands of vertices per frame).
#pragma once

#include "grasp/intersection.h"

#include <Imath/ImathBox.h>

#include <cstdint>
#include <vector>

namespace hf::grasp {

class FacetTree {
 public:
  // Over the solid's triangles (facet numbers as nearestFacet's). Keeps a reference: the solid must
  // outlive the tree and not change.
  explicit FacetTree(const Solid& solid);

  // The facet nearest to p no farther than maxDistance, with the same answer as
  // nearestFacet(solid, p) whenever that facet is within maxDistance (the same distance function;
  // of facets at the same distance, the lowest number). -1 when no facet is within maxDistance
  // (then *distance is left alone).
  long nearest(const Vec3f& p, float maxDistance, float* distance = nullptr) const;

 private:
  struct Node {
    Imath::Box3f bounds;      // of its facets' corners
    bool leaf = false;
    std::uint32_t a = 0, b = 0;  // a leaf: its facets are order_[a, a + b); else its children
  };
  // Builds the node of facets order_[begin, end) and its subtree; its index.
  std::uint32_t build(std::uint32_t begin, std::uint32_t end, const std::vector<Vec3f>& centroids);

  const Solid& solid_;
  std::vector<std::uint32_t> order_;  // facet numbers, grouped by leaf
  std::vector<Node> nodes_;           // nodes_[0] the root (when there are facets)
};

}  // namespace hf::grasp
