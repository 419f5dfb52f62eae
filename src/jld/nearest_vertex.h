// The nearest of a fixed list of skin vertices to a point, as the contacts ask it many times per
// frame (jld/finger_contact.h: a phalanx's skin vertex nearest to each vertex of another digit that
// passes into it). The answer is exactly the plain scan's: the vertex of smallest squared distance
// `(positions[u] - p).length2()`, the first in the list among equals, the first of all when none is
// under the largest float (or a position or the point is not finite).
//
// How: at bind time the list is ordered into a balanced tree of boxes by median splits of the rest
// positions (a phalanx's skin keeps its shape under JLD: its leaves stay small patches); per frame the
// boxes are refitted to the posed positions, and a query descends the nearer child first and skips
// every box farther than the best found so far. The boxes' distances are lower bounds of their
// vertices' to the bit (float rounding is monotonic, and the same sum in the same order), so no
// vertex that could win, or tie, is skipped.
#pragma once

#include "core/math.h"

#include <cstdint>
#include <span>
#include <vector>

namespace hf::jld {

// Bind-time data: the tree's layout over a list of vertices.
struct NearestVertexTree {
  struct Node {
    std::uint32_t begin = 0, end = 0;  // its range in `order`
    std::uint32_t left = 0;            // first child's node index (the second follows it); 0 for a leaf
  };
  std::vector<std::uint32_t> order;  // indices into the list, leaf by leaf
  std::vector<Node> nodes;           // nodes[0] the root (absent for an empty list); children after parents
};

// The tree over `vertices` (indices into `restPositions`), leaves of at most kNearestVertexLeaf.
NearestVertexTree buildNearestVertexTree(std::span<const std::uint32_t> vertices, std::span<const Vec3f> restPositions);

inline constexpr std::uint32_t kNearestVertexLeaf = 16;
inline constexpr std::size_t kNearestVertexBoxesFrom = 256;

// Whether `tree` can serve a list of `listSize` vertices: its order a list of indices under the
// size, every inner node split into two children after it that share its range, depth under 60.
// The jobs check it before a search (the binding is plain data).
bool treeFits(const NearestVertexTree& tree, std::size_t listSize);

// Per-frame data: the tree's boxes refitted to posed positions, and the queries. Reusable (refit
// only grows its arrays).
class NearestVertexSearch {
 public:
  // Reads `positions[vertices[k]]` (vertices: the list the tree was built on; positions: all of the
  // skin) and keeps both spans, which must outlive its queries. A list under
  // kNearestVertexBoxesFrom vertices is searched by the plain scan instead (its boxes cost more to
  // refit, from memory gone cold since the last frame, than they save).
  void refit(const NearestVertexTree& tree, std::span<const std::uint32_t> vertices, std::span<const Vec3f> positions);
  // The index in the list of the vertex nearest to p (0 for an empty list).
  std::uint32_t nearest(const Vec3f& p) const;
  // Calls visit(k) for every list index k of a vertex in a box that `mayHold(lo, hi)` accepts, the
  // boxes from the root down (a box refused: none of its vertices), in the tree's order, not the
  // list's. Every vertex when a position is not finite or the list is short (there are no boxes).
  template <class MayHold, class Visit>
  void forEachIn(MayHold mayHold, Visit visit) const;

 private:
  std::uint32_t scan(const Vec3f& p) const;  // the plain loop: a short list, or a position not finite

  const NearestVertexTree* tree_ = nullptr;
  bool finite_ = true;
  bool plain_ = false;  // a short list: the plain scan, no boxes
  std::span<const std::uint32_t> vertices_;
  std::span<const Vec3f> positions_;
  std::vector<float> x_, y_, z_;  // posed positions in tree order
  std::vector<Vec3f> lo_, hi_;    // per node
};

template <class MayHold, class Visit>
void NearestVertexSearch::forEachIn(MayHold mayHold, Visit visit) const {
  if (!tree_ || tree_->nodes.empty()) return;
  if (plain_) {
    for (std::uint32_t k = 0; k < vertices_.size(); ++k) visit(k);
    return;
  }
  if (!finite_) {
    for (std::uint32_t k : tree_->order) visit(k);
    return;
  }
  std::uint32_t stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const std::uint32_t n = stack[--top];
    if (!mayHold(lo_[n], hi_[n])) continue;
    const NearestVertexTree::Node& node = tree_->nodes[n];
    if (node.left == 0) {
      for (std::uint32_t i = node.begin; i < node.end; ++i) visit(tree_->order[i]);
      continue;
    }
    stack[top++] = node.left + 1;
    stack[top++] = node.left;
  }
}

}  // namespace hf::jld
