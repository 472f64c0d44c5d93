// Sealed cavities (see cavity.h; paper, 5): the closed shells of a part, and the proof that a part is shut
// in another's closed shell (an interior point of it from overlap.h's probe).
#include "geom/cavity.h"
#include "geom/inside.h"
#include "geom/overlap.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <numeric>

namespace asmplan {

namespace {

std::uint32_t find(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Vertex ids welded by exact position (an STL's facets repeat their corners).
std::vector<std::uint32_t> welded(const Mesh& m) {
  std::map<std::array<double, 3>, std::uint32_t> id;
  std::vector<std::uint32_t> w(m.vertices.size());
  for (std::size_t k = 0; k < m.vertices.size(); ++k) {
    const Vec3& v = m.vertices[k];
    w[k] = id.emplace(std::array<double, 3>{v.x(), v.y(), v.z()}, static_cast<std::uint32_t>(id.size())).first->second;
  }
  return w;
}

}  // namespace

Shells closed_shells(const Mesh& m) {
  Shells sh;
  sh.mesh = &m;
  sh.tree = build_tri_tree(m);
  const std::size_t nt = m.triangles.size();
  if (nt == 0) return sh;
  std::vector<std::uint32_t> w = welded(m), parent(nt);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> edges;   // (edge key, triangle)
  edges.reserve(3 * nt);
  std::vector<char> open(nt, 0);
  for (std::uint32_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = w[m.triangles[t][k]], b = w[m.triangles[t][(k + 1) % 3]];
      if (a == b) open[t] = 1;   // a degenerate edge: not a clean shell
      edges.push_back({(std::uint64_t(std::min(a, b)) << 32) | std::max(a, b), t});
    }
  std::sort(edges.begin(), edges.end());
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    if (j - i == 2) parent[find(parent, edges[i].second)] = find(parent, edges[i + 1].second);
    else
      for (std::size_t k = i; k < j; ++k) open[edges[k].second] = 1;   // a border or a non-manifold edge
    i = j;
  }
  std::map<std::uint32_t, std::vector<std::uint32_t>> comp;   // root -> triangles, in triangle order
  std::vector<char> root_open(nt, 0);
  for (std::uint32_t t = 0; t < nt; ++t) {
    std::uint32_t r = find(parent, t);
    comp[r].push_back(t);
    if (open[t]) root_open[r] = 1;
  }
  sh.all_closed = true;
  for (const auto& [r, tris] : comp) {
    if (root_open[r]) {
      sh.all_closed = false;
      continue;
    }
    Mesh c;
    c.vertices = m.vertices;
    for (std::uint32_t t : tris) c.triangles.push_back(m.triangles[t]);
    sh.boxes.push_back(bounds(c));
    sh.closed.push_back(std::move(c));
  }
  for (const Mesh& c : sh.closed) sh.trees.push_back(build_tri_tree(c));
  return sh;
}

bool sealed_in(const Shells& inner, const Shells& outer, double tol) {
  if (!inner.mesh || !outer.mesh || !inner.all_closed || inner.mesh->triangles.empty() || outer.closed.empty())
    return false;
  Aabb bi = bounds(*inner.mesh), bo = bounds(*outer.mesh);
  for (int k = 0; k < 3; ++k)
    if (bi.min[k] < bo.min[k] - tol || bi.max[k] > bo.max[k] + tol) return false;
  // An interior point more than 2 tol from inner's surface (overlap.h's probe: the volume centroid, else
  // below the largest triangles).
  SolidProbe probe = solid_probe(*inner.mesh, inner.tree, tol, 1);
  if (probe.points.empty()) return false;
  const Vec3& p = probe.points.front();
  for (std::size_t s = 0; s < outer.closed.size(); ++s) {
    const Aabb& b = outer.boxes[s];
    if ((p.array() < b.min.array()).any() || (p.array() > b.max.array()).any()) continue;
    if (distance_to_mesh(outer.closed[s], outer.trees[s], p) > tol && point_inside(outer.closed[s], outer.trees[s], p))
      return true;
  }
  return false;
}

}  // namespace asmplan
