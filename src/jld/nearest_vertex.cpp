#include "jld/nearest_vertex.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hf::jld {

namespace {

// Splits order[node.begin, node.end) at its median along the longest side of its rest box, and its
// halves the same way, until leaves of at most kNearestVertexLeaf.
void split(NearestVertexTree& tree, std::size_t node, std::span<const std::uint32_t> vertices, std::span<const Vec3f> rest) {
  const std::uint32_t begin = tree.nodes[node].begin, end = tree.nodes[node].end;
  if (end - begin <= kNearestVertexLeaf) return;
  Vec3f lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (std::uint32_t i = begin; i < end; ++i) {
    const Vec3f& p = rest[vertices[tree.order[i]]];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  const Vec3f size = hi - lo;
  const int axis = size.x >= size.y && size.x >= size.z ? 0 : (size.y >= size.z ? 1 : 2);
  const std::uint32_t mid = begin + (end - begin) / 2;
  // Ties broken by list index, so that the layout does not depend on the sort's implementation.
  std::nth_element(tree.order.begin() + begin, tree.order.begin() + mid, tree.order.begin() + end, [&](std::uint32_t a, std::uint32_t b) {
    const float pa = rest[vertices[a]][axis], pb = rest[vertices[b]][axis];
    return pa < pb || (pa == pb && a < b);
  });
  const std::size_t left = tree.nodes.size();
  tree.nodes[node].left = static_cast<std::uint32_t>(left);
  tree.nodes.push_back({begin, mid, 0});
  tree.nodes.push_back({mid, end, 0});
  split(tree, left, vertices, rest);
  split(tree, left + 1, vertices, rest);
}

bool finite(const Vec3f& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

// The squared distance from p to the box [lo, hi] (0 inside): never more than that of a point in
// the box, to the bit (each difference rounds toward the box's side, the sum as length2 sums).
float boxDistance2(const Vec3f& p, const Vec3f& lo, const Vec3f& hi) {
  const float dx = p.x < lo.x ? lo.x - p.x : (p.x > hi.x ? p.x - hi.x : 0.0f);
  const float dy = p.y < lo.y ? lo.y - p.y : (p.y > hi.y ? p.y - hi.y : 0.0f);
  const float dz = p.z < lo.z ? lo.z - p.z : (p.z > hi.z ? p.z - hi.z : 0.0f);
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace

NearestVertexTree buildNearestVertexTree(std::span<const std::uint32_t> vertices, std::span<const Vec3f> restPositions) {
  NearestVertexTree tree;
  tree.order.resize(vertices.size());
  for (std::size_t k = 0; k < vertices.size(); ++k) tree.order[k] = static_cast<std::uint32_t>(k);
  if (vertices.empty()) return tree;
  tree.nodes.push_back({0, static_cast<std::uint32_t>(vertices.size()), 0});
  split(tree, 0, vertices, restPositions);
  return tree;
}

bool treeFits(const NearestVertexTree& tree, std::size_t listSize) {
  if (tree.order.size() != listSize || (listSize > 0) != !tree.nodes.empty() || listSize > std::numeric_limits<std::uint32_t>::max()) return false;
  std::uint32_t outside = 0;  // a flag reduction, which vectorises
  const std::uint32_t size = static_cast<std::uint32_t>(listSize);
  for (std::uint32_t k : tree.order) outside |= static_cast<std::uint32_t>(k >= size);
  if (outside != 0 || tree.nodes.empty()) return outside == 0;
  if (tree.nodes[0].begin != 0 || tree.nodes[0].end != size) return false;
  std::vector<std::uint8_t> depth(tree.nodes.size(), 0);
  for (std::size_t k = 0; k < tree.nodes.size(); ++k) {
    const NearestVertexTree::Node& node = tree.nodes[k];
    if (node.begin > node.end) return false;
    if (node.left == 0) continue;
    if (node.left <= k || node.left + 1 >= tree.nodes.size() || depth[k] >= 59) return false;
    const NearestVertexTree::Node &a = tree.nodes[node.left], &b = tree.nodes[node.left + 1];
    if (a.begin != node.begin || a.end != b.begin || b.end != node.end) return false;
    // Every parent comes before its children: the deepest path to a node is known when it is reached.
    for (std::uint32_t c = node.left; c < node.left + 2; ++c) depth[c] = std::max(depth[c], static_cast<std::uint8_t>(depth[k] + 1));
  }
  return true;
}

void NearestVertexSearch::refit(const NearestVertexTree& tree, std::span<const std::uint32_t> vertices, std::span<const Vec3f> positions) {
  tree_ = &tree;
  const std::size_t n = tree.order.size();
  plain_ = n < kNearestVertexBoxesFrom;
  vertices_ = vertices;
  positions_ = positions;
  if (plain_) return;
  x_.resize(n);
  y_.resize(n);
  z_.resize(n);
  finite_ = true;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3f& p = positions[vertices[tree.order[i]]];
    x_[i] = p.x;
    y_[i] = p.y;
    z_[i] = p.z;
    finite_ = finite_ && finite(p);
  }
  lo_.resize(tree.nodes.size());
  hi_.resize(tree.nodes.size());
  if (!finite_) return;
  // Children come after their parents: from the last node back, every child is fitted before its parent.
  for (std::size_t k = tree.nodes.size(); k-- > 0;) {
    const NearestVertexTree::Node& node = tree.nodes[k];
    Vec3f lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
    if (node.left == 0) {
      for (std::uint32_t i = node.begin; i < node.end; ++i) {
        lo = Vec3f(std::min(lo.x, x_[i]), std::min(lo.y, y_[i]), std::min(lo.z, z_[i]));
        hi = Vec3f(std::max(hi.x, x_[i]), std::max(hi.y, y_[i]), std::max(hi.z, z_[i]));
      }
    } else {
      for (std::uint32_t c = node.left; c < node.left + 2; ++c) {
        lo = Vec3f(std::min(lo.x, lo_[c].x), std::min(lo.y, lo_[c].y), std::min(lo.z, lo_[c].z));
        hi = Vec3f(std::max(hi.x, hi_[c].x), std::max(hi.y, hi_[c].y), std::max(hi.z, hi_[c].z));
      }
    }
    lo_[k] = lo;
    hi_[k] = hi;
  }
}

std::uint32_t NearestVertexSearch::scan(const Vec3f& p) const {
  // The plain loop over the list in its order: the first strictly smaller wins.
  float best = std::numeric_limits<float>::max();
  std::uint32_t nearest = 0;
  for (std::uint32_t k = 0; k < vertices_.size(); ++k) {
    const float d2 = (positions_[vertices_[k]] - p).length2();
    if (d2 < best) {
      best = d2;
      nearest = k;
    }
  }
  return nearest;
}

std::uint32_t NearestVertexSearch::nearest(const Vec3f& p) const {
  if (!tree_ || tree_->nodes.empty()) return 0;
  if (plain_ || !finite_ || !finite(p)) return scan(p);
  // The smallest (squared distance, list index) under the largest float; list index 0 if none is.
  float best = std::numeric_limits<float>::max();
  std::uint32_t nearest = 0;
  const std::vector<NearestVertexTree::Node>& nodes = tree_->nodes;
  std::uint32_t stack[64];
  float stackDistance[64];
  int top = 0;
  stack[top] = 0;
  stackDistance[top++] = boxDistance2(p, lo_[0], hi_[0]);
  while (top > 0) {
    --top;
    const NearestVertexTree::Node& node = nodes[stack[top]];
    if (stackDistance[top] > best) continue;  // equal: a tie inside may have a smaller index
    if (node.left == 0) {
      for (std::uint32_t i = node.begin; i < node.end; ++i) {
        const float dx = x_[i] - p.x, dy = y_[i] - p.y, dz = z_[i] - p.z;
        const float d2 = dx * dx + dy * dy + dz * dz;  // as Vec3f::length2
        const std::uint32_t k = tree_->order[i];
        if (d2 < best || (d2 == best && k < nearest)) {
          best = d2;
          nearest = k;
        }
      }
      continue;
    }
    const std::uint32_t a = node.left, b = node.left + 1;
    const float da = boxDistance2(p, lo_[a], hi_[a]), db = boxDistance2(p, lo_[b], hi_[b]);
    // The nearer child on top, so it is searched first and tightens `best` for the other.
    const bool aFirst = da <= db;
    stack[top] = aFirst ? b : a;
    stackDistance[top++] = aFirst ? db : da;
    stack[top] = aFirst ? a : b;
    stackDistance[top++] = aFirst ? da : db;
  }
  return nearest;
}

}  // namespace hf::jld
