// Overlap of solids by containment (see overlap.h; paper, 4.3): interior points of closed solids, tested
// by ray parity against the other part's whole mesh; used by the contacts stage for pairs whose boxes
// overlap and whose surfaces show no interference, and by the plan replay (asmplan verify).
#include "geom/overlap.h"
#include "geom/inside.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>

namespace asmplan {

SolidProbe solid_probe(const Mesh& m, const TriTree& tree, double tol, std::size_t max_points) {
  SolidProbe pr;
  double v6 = 0;
  Vec3 c = Vec3::Zero();
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &d = m.vertices[t[2]];
    double w = a.dot(b.cross(d));
    v6 += w;
    c += w * (a + b + d);
  }
  pr.volume = v6 / 6;
  pr.closed = closed_mesh(m);
  if (!pr.closed || tree.nodes.empty() || max_points == 0) return pr;
  const double depth = 2 * tol;
  auto keep = [&](const Vec3& p) {
    if (pr.points.size() >= max_points) return true;
    if (!point_inside(m, tree, p) || !(distance_to_mesh(m, tree, p) > depth)) return false;
    pr.points.push_back(p);
    return true;
  };
  if (v6 > 0) keep(c / (4 * v6));
  // Below the centroids of the largest triangles (an L-shaped or hollow part's centroid may be outside).
  std::vector<std::uint32_t> big(m.triangles.size());
  std::iota(big.begin(), big.end(), 0u);
  std::size_t n = std::min<std::size_t>(4 * max_points, big.size());
  std::partial_sort(big.begin(), big.begin() + n, big.end(), [&](std::uint32_t x, std::uint32_t y) {
    double ax = face_area(m, x), ay = face_area(m, y);
    return ax != ay ? ax > ay : x < y;
  });
  double reach = bounds(m).size().norm();
  for (std::size_t k = 0; k < n && pr.points.size() < max_points; ++k) {
    const auto& t = m.triangles[big[k]];
    Vec3 centre = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3, nrm = face_normal(m, big[k]);
    for (double s = 1.5 * depth; s < reach; s *= 2)
      if (keep(centre - s * nrm)) break;
  }
  return pr;
}

bool probe_in_material(const SolidProbe& pa, const SolidProbe& pb, const Mesh& mb, const TriTree& tb, double tol,
                       Vec3* at, double* depth) {
  if (!pa.closed || !pb.closed || tb.nodes.empty()) return false;
  const Aabb& box = tb.nodes.front().box;
  for (const Vec3& p : pa.points) {
    if ((p.array() < box.min.array()).any() || (p.array() > box.max.array()).any()) continue;
    if (!point_inside(mb, tb, p)) continue;
    double d = distance_to_mesh(mb, tb, p);
    if (!(d > tol)) continue;
    if (at) *at = p;
    if (depth) *depth = d;
    return true;
  }
  return false;
}

bool coincident_solids(const Aabb& a, const Aabb& b, double volume_a, double volume_b, double tol) {
  if (a.empty() || b.empty()) return false;
  if (((a.min - b.min).cwiseAbs().array() > 2 * tol).any() || ((a.max - b.max).cwiseAbs().array() > 2 * tol).any())
    return false;
  double big = std::max(std::fabs(volume_a), std::fabs(volume_b));
  return big > 0 && std::fabs(volume_a - volume_b) <= 0.02 * big;
}

std::string coincident_warning(const Interference& x) {
  bool a_copy = x.a_name.size() > x.b_name.size() && x.a_name.compare(0, x.b_name.size(), x.b_name) == 0;
  return (a_copy ? x.a_name : x.b_name) + " coincides with " + (a_copy ? x.b_name : x.a_name) + ": a duplicate?";
}

struct OverlapCache::Part {
  TriTree tree;
  SolidProbe probe;
};

OverlapCache::OverlapCache(const std::vector<Mesh>& meshes, double tol) : meshes_(meshes), tol_(tol) {
  for (const auto& m : meshes) boxes_.push_back(bounds(m));
  parts_.resize(meshes.size());
}
OverlapCache::~OverlapCache() = default;

const OverlapCache::Part& OverlapCache::part(int k) {
  if (!parts_[k]) {
    auto p = std::make_unique<Part>();
    p->tree = build_tri_tree(meshes_[k]);
    p->probe = solid_probe(meshes_[k], p->tree, tol_);
    parts_[k] = std::move(p);
  }
  return *parts_[k];
}

bool OverlapCache::overlap(int i, int j, Vec3& at) {
  const int n = static_cast<int>(meshes_.size());
  if (i < 0 || j < 0 || i >= n || j >= n || i == j) return false;
  for (int k = 0; k < 3; ++k)
    if (std::min(boxes_[i].max[k], boxes_[j].max[k]) - std::max(boxes_[i].min[k], boxes_[j].min[k]) <= 2 * tol_)
      return false;
  const Part &a = part(i), &b = part(j);
  return probe_in_material(a.probe, b.probe, meshes_[j], b.tree, tol_, &at) ||
         probe_in_material(b.probe, a.probe, meshes_[i], a.tree, tol_, &at);
}

}  // namespace asmplan
