// Bounding-volume hierarchy of axis-aligned boxes over one part's triangles, for the per-pair contact
// analysis (paper, 4.3): enumerates the triangle pairs of two parts that lie within a margin of each
// other (dual-tree descent), and the distance from a point to the mesh (point-in-mesh: geom/inside.h).
#pragma once
#include "core/mesh.h"

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace asmplan {

struct TriTree {
  struct Node {
    Aabb box;
    std::uint32_t first = 0;   // leaf: first index into `order`; inner: index of the left child
    std::uint32_t count = 0;   // leaf: number of triangles (> 0); inner: 0, right child = left + 1
  };
  std::vector<Node> nodes;             // nodes[0] is the root; empty for a mesh without triangles
  std::vector<std::uint32_t> order;    // triangle indices, grouped by leaf
};

// Builds the tree over `m`'s triangles (leaves of at most 4 triangles, median splits on the longest axis).
TriTree build_tri_tree(const Mesh& m);

// The one dual-tree descent over the trees ta and tb: node pairs whose boxes overlap within `margin` are
// descended (the larger inner node, or the only inner one, is split; left children first), and
// leaf(na, nb) is called for every pair of overlapping leaves, in a deterministic order; it returns true
// to stop the descent. `box_a` maps a node box of ta to where it is compared (the identity, or the box of
// the node carried to a pose). Returns true when a leaf stopped it.
template <class BoxA, class Leaf>
bool descend_tree_pairs(const TriTree& ta, const TriTree& tb, double margin, BoxA box_a, Leaf leaf) {
  if (ta.nodes.empty() || tb.nodes.empty()) return false;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> stack{{0, 0}};
  while (!stack.empty()) {
    auto [i, j] = stack.back();
    stack.pop_back();
    const auto& na = ta.nodes[i];
    const auto& nb = tb.nodes[j];
    decltype(auto) ba = box_a(na.box);
    if (!ba.overlaps(nb.box, margin)) continue;
    if (na.count > 0 && nb.count > 0) {
      if (leaf(na, nb)) return true;
      continue;
    }
    // Descend the larger inner node (or the only inner one); right child pushed first: left first out.
    bool split_a = nb.count > 0 || (na.count == 0 && ba.diagonal() >= nb.box.diagonal());
    if (split_a) {
      stack.push_back({na.first + 1, j});
      stack.push_back({na.first, j});
    } else {
      stack.push_back({i, nb.first + 1});
      stack.push_back({i, nb.first});
    }
  }
  return false;
}

// Calls f(s, t) for every triangle s of `ma` and t of `mb` whose bounding boxes, each inflated by
// `margin`, overlap. Deterministic order.
void for_each_close_triangle_pair(const Mesh& ma, const TriTree& ta, const Mesh& mb, const TriTree& tb,
                                  double margin, const std::function<void(std::uint32_t, std::uint32_t)>& f);

// Distance from p to the surface of m (its nearest triangle); `closest` gets the nearest point.
double distance_to_mesh(const Mesh& m, const TriTree& t, const Vec3& p, Vec3* closest = nullptr);

}  // namespace asmplan
