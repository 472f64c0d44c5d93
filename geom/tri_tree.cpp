// Triangle AABB tree (see tri_tree.h): a flat array of nodes, children adjacent, built top-down by
// median splits; dual-tree descent for close triangle pairs; nearest triangle to a point.
#include "geom/tri_tree.h"
#include "geom/tri_geom.h"

#include <algorithm>
#include <cmath>

namespace asmplan {

using geom::detail::tri_box;

TriTree build_tri_tree(const Mesh& m) {
  TriTree tree;
  const std::size_t n = m.triangles.size();
  if (n == 0) return tree;
  std::vector<Aabb> boxes(n);
  std::vector<Vec3> centres(n);
  for (std::uint32_t t = 0; t < n; ++t) {
    boxes[t] = tri_box(m, t);
    centres[t] = boxes[t].center();
  }
  tree.order.resize(n);
  for (std::uint32_t t = 0; t < n; ++t) tree.order[t] = t;
  tree.nodes.reserve(2 * (n / 2 + 1));
  tree.nodes.emplace_back();
  struct Job { std::uint32_t node, begin, end; };
  std::vector<Job> stack{{0, 0, static_cast<std::uint32_t>(n)}};
  while (!stack.empty()) {
    Job j = stack.back();
    stack.pop_back();
    Aabb box, cbox;
    for (std::uint32_t k = j.begin; k < j.end; ++k) {
      box.extend(boxes[tree.order[k]]);
      cbox.extend(centres[tree.order[k]]);
    }
    tree.nodes[j.node].box = box;
    if (j.end - j.begin <= 4) {
      tree.nodes[j.node].first = j.begin;
      tree.nodes[j.node].count = j.end - j.begin;
      continue;
    }
    Vec3 ext = cbox.size();
    int axis = 0;
    if (ext[1] > ext[axis]) axis = 1;
    if (ext[2] > ext[axis]) axis = 2;
    std::uint32_t mid = j.begin + (j.end - j.begin) / 2;
    std::nth_element(tree.order.begin() + j.begin, tree.order.begin() + mid, tree.order.begin() + j.end,
                     [&](std::uint32_t x, std::uint32_t y) {
                       if (centres[x][axis] != centres[y][axis]) return centres[x][axis] < centres[y][axis];
                       return x < y;
                     });
    std::uint32_t left = static_cast<std::uint32_t>(tree.nodes.size());
    tree.nodes.emplace_back();
    tree.nodes.emplace_back();
    tree.nodes[j.node].first = left;
    tree.nodes[j.node].count = 0;
    stack.push_back({left + 1, mid, j.end});
    stack.push_back({left, j.begin, mid});
  }
  return tree;
}

void for_each_close_triangle_pair(const Mesh& ma, const TriTree& ta, const Mesh& mb, const TriTree& tb,
                                  double margin, const std::function<void(std::uint32_t, std::uint32_t)>& f) {
  auto same = [](const Aabb& x) -> const Aabb& { return x; };
  descend_tree_pairs(ta, tb, margin, same, [&](const TriTree::Node& na, const TriTree::Node& nb) {
    for (std::uint32_t x = na.first; x < na.first + na.count; ++x) {
      std::uint32_t s = ta.order[x];
      Aabb bs = tri_box(ma, s);
      if (!bs.overlaps(nb.box, margin)) continue;
      for (std::uint32_t y = nb.first; y < nb.first + nb.count; ++y) {
        std::uint32_t t = tb.order[y];
        if (bs.overlaps(tri_box(mb, t), margin)) f(s, t);
      }
    }
    return false;
  });
}

namespace {
double box_distance2(const Aabb& b, const Vec3& p) {
  Vec3 d = (b.min - p).cwiseMax(p - b.max).cwiseMax(Vec3::Zero());
  return d.squaredNorm();
}
}  // namespace

double distance_to_mesh(const Mesh& m, const TriTree& tree, const Vec3& p, Vec3* closest) {
  double best = std::numeric_limits<double>::infinity();
  if (tree.nodes.empty()) return best;
  std::vector<std::uint32_t> stack{0};
  while (!stack.empty()) {
    const auto& nd = tree.nodes[stack.back()];
    stack.pop_back();
    if (box_distance2(nd.box, p) >= best) continue;
    if (nd.count == 0) {
      // Nearer child last, so it is searched first.
      double dl = box_distance2(tree.nodes[nd.first].box, p), dr = box_distance2(tree.nodes[nd.first + 1].box, p);
      if (dl < dr) {
        stack.push_back(nd.first + 1);
        stack.push_back(nd.first);
      } else {
        stack.push_back(nd.first);
        stack.push_back(nd.first + 1);
      }
      continue;
    }
    for (std::uint32_t x = nd.first; x < nd.first + nd.count; ++x) {
      const auto& tr = m.triangles[tree.order[x]];
      Vec3 q = geom::detail::closest_on_triangle(p, m.vertices[tr[0]], m.vertices[tr[1]], m.vertices[tr[2]]);
      double d = (q - p).squaredNorm();
      if (d < best) {
        best = d;
        if (closest) *closest = q;
      }
    }
  }
  return std::sqrt(best);
}

}  // namespace asmplan
