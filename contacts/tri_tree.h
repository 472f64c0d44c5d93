// Bounding-volume hierarchy of axis-aligned boxes over one part's triangles, for the per-pair contact
// analysis (paper, 4.3): enumerates the triangle pairs of two parts that lie within a margin of each
// other (dual-tree descent), and answers point-in-closed-mesh by ray parity.
#pragma once
#include "core/mesh.h"

#include <cstdint>
#include <functional>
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

// Calls f(s, t) for every triangle s of `ma` and t of `mb` whose bounding boxes, each inflated by
// `margin`, overlap. Deterministic order.
void for_each_close_triangle_pair(const Mesh& ma, const TriTree& ta, const Mesh& mb, const TriTree& tb,
                                  double margin, const std::function<void(std::uint32_t, std::uint32_t)>& f);

// True when point p is inside the closed mesh m (odd number of crossings of a ray in a fixed, generic
// direction). Meaningful for closed meshes only.
bool point_inside(const Mesh& m, const TriTree& t, const Vec3& p);

// Distance from p to the surface of m (its nearest triangle); `closest` gets the nearest point.
double distance_to_mesh(const Mesh& m, const TriTree& t, const Vec3& p, Vec3* closest = nullptr);

}  // namespace asmplan
