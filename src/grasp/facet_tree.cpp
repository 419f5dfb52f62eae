#include "grasp/facet_tree.h"

#include "grasp/contact.h"

#include <algorithm>

namespace hf::grasp {

namespace {

constexpr std::uint32_t kLeafSize = 4;

// The squared distance from p to the box (0 inside it).
float squaredDistance(const Imath::Box3f& box, const Vec3f& p) {
  float sum = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const float below = box.min[axis] - p[axis], above = p[axis] - box.max[axis];
    const float d = std::max({below, above, 0.0f});
    sum += d * d;
  }
  return sum;
}

}  // namespace

FacetTree::FacetTree(const Solid& solid) : solid_(solid) {
  const auto facets = static_cast<std::uint32_t>(solid.indices.size() / 3);
  if (facets == 0) return;
  std::vector<Vec3f> centroids(facets);
  order_.resize(facets);
  for (std::uint32_t t = 0; t < facets; ++t) {
    order_[t] = t;
    centroids[t] = (solid.positions[solid.indices[3 * t]] + solid.positions[solid.indices[3 * t + 1]] + solid.positions[solid.indices[3 * t + 2]]) / 3.0f;
  }
  nodes_.reserve(2 * facets / kLeafSize + 2);
  build(0, facets, centroids);
}

// A leaf, or split at the median centroid along the widest axis of the centroids (ties by facet
// number, so the tree is the same on every run).
std::uint32_t FacetTree::build(std::uint32_t begin, std::uint32_t end, const std::vector<Vec3f>& centroids) {
  const auto index = static_cast<std::uint32_t>(nodes_.size());
  nodes_.emplace_back();
  Imath::Box3f bounds, spread;
  for (std::uint32_t i = begin; i < end; ++i) {
    const std::uint32_t t = order_[i];
    for (int k = 0; k < 3; ++k) bounds.extendBy(solid_.positions[solid_.indices[3 * t + k]]);
    spread.extendBy(centroids[t]);
  }
  nodes_[index].bounds = bounds;
  if (end - begin <= kLeafSize) {
    nodes_[index].leaf = true;
    nodes_[index].a = begin;
    nodes_[index].b = end - begin;
    return index;
  }
  const Vec3f size = spread.size();
  const int axis = size.x >= size.y && size.x >= size.z ? 0 : (size.y >= size.z ? 1 : 2);
  const std::uint32_t middle = begin + (end - begin) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + middle, order_.begin() + end, [&](std::uint32_t a, std::uint32_t b) {
    return centroids[a][axis] < centroids[b][axis] || (centroids[a][axis] == centroids[b][axis] && a < b);
  });
  const std::uint32_t left = build(begin, middle, centroids);
  const std::uint32_t right = build(middle, end, centroids);
  nodes_[index].a = left;
  nodes_[index].b = right;
  return index;
}

long FacetTree::nearest(const Vec3f& p, float maxDistance, float* distance) const {
  if (nodes_.empty()) return -1;
  // Best first by box distance, pruning boxes farther than the best so far. Not those as far: a
  // facet at the same distance with a lower number may be in them (two faces of a box meeting at
  // the point's nearest edge), and a box's distance is rounded differently from a triangle's, hence
  // the slack (a hundredth of a percent).
  constexpr float kSlack = 1.0001f;
  float best = maxDistance;
  float bestSquared = maxDistance * maxDistance * kSlack;
  long found = -1;
  std::uint32_t stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (squaredDistance(node.bounds, p) > bestSquared) continue;
    if (node.leaf) {
      for (std::uint32_t i = node.a; i < node.a + node.b; ++i) {
        const std::uint32_t t = order_[i];
        const float d = pointTriangleDistance(p, solid_.positions[solid_.indices[3 * t]], solid_.positions[solid_.indices[3 * t + 1]],
                                              solid_.positions[solid_.indices[3 * t + 2]]);
        if (d < best || (d == best && (found < 0 || static_cast<long>(t) < found))) {
          best = d;
          bestSquared = d * d * kSlack;
          found = static_cast<long>(t);
        }
      }
      continue;
    }
    // The nearer child last, so that it is searched first.
    const float toA = squaredDistance(nodes_[node.a].bounds, p), toB = squaredDistance(nodes_[node.b].bounds, p);
    if (top + 2 > 64) continue;  // deeper than a median split of 2^32 facets goes: cannot happen
    if (toA <= toB) {
      stack[top++] = node.b;
      stack[top++] = node.a;
    } else {
      stack[top++] = node.a;
      stack[top++] = node.b;
    }
  }
  if (found >= 0 && distance) *distance = best;
  return found;
}

}  // namespace hf::grasp
