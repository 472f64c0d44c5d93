// Ray parity in closed meshes and the closedness check (see inside.h; paper, 4.3 and 5): one Moller-Trumbore
// crossing test, over the triangles of a box tree's leaves that the ray meets or over all of a mesh's.
#include "geom/inside.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numeric>

namespace asmplan {

namespace {

// Whether the ray p + s d (s > 0) crosses triangle (a, b, c); a ray in the triangle's plane does not.
bool ray_crosses(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& p, const Vec3& d) {
  Vec3 e1 = b - a, e2 = c - a;
  Vec3 h = d.cross(e2);
  double det = e1.dot(h);
  if (det == 0) return false;
  double f = 1 / det;
  Vec3 s = p - a;
  double u = f * s.dot(h);
  if (u < 0 || u > 1) return false;
  Vec3 q = s.cross(e1);
  double v = f * d.dot(q);
  if (v < 0 || u + v > 1) return false;
  return f * e2.dot(q) > 0;
}

bool ray_box(const Vec3& o, const Vec3& inv, const Aabb& b) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    double a = (b.min[k] - o[k]) * inv[k], c = (b.max[k] - o[k]) * inv[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

bool point_inside(const Mesh& m, const TriTree& tree, const Vec3& p) {
  if (tree.nodes.empty()) return false;
  // A direction unlikely to run along an edge or a face of CAD geometry.
  const Vec3 d = Vec3(0.5773502691896258, 0.5773502691896257 * 1.0000371, 0.5773502691896256 * 0.99997713).normalized();
  const Vec3 inv(1 / d.x(), 1 / d.y(), 1 / d.z());
  int crossings = 0;
  std::vector<std::uint32_t> stack{0};
  while (!stack.empty()) {
    const auto& nd = tree.nodes[stack.back()];
    stack.pop_back();
    if (!ray_box(p, inv, nd.box)) continue;
    if (nd.count == 0) {
      stack.push_back(nd.first);
      stack.push_back(nd.first + 1);
      continue;
    }
    for (std::uint32_t x = nd.first; x < nd.first + nd.count; ++x) {
      const auto& tr = m.triangles[tree.order[x]];
      if (ray_crosses(m.vertices[tr[0]], m.vertices[tr[1]], m.vertices[tr[2]], p, d)) ++crossings;
    }
  }
  return crossings % 2 == 1;
}

bool point_inside(const Mesh& m, const Vec3& p, const Vec3& dir) {
  int crossings = 0;
  for (const auto& t : m.triangles)
    if (ray_crosses(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], p, dir)) ++crossings;
  return crossings % 2 == 1;
}

namespace {

// The edges of m's triangles over vertex ids `id`, as (a << 32 | b), sorted: undirected (lower id first) or
// directed (as the triangle runs). Empty when a triangle has two equal ids (degenerate).
std::vector<std::uint64_t> edge_keys(const Mesh& m, const std::vector<std::uint32_t>& id, bool directed) {
  std::vector<std::uint64_t> edges;
  edges.reserve(3 * m.triangles.size());
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      std::uint64_t a = id[t[k]], b = id[t[(k + 1) % 3]];
      if (a == b) return {};
      edges.push_back(directed ? (a << 32) | b : (std::min(a, b) << 32) | std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  return edges;
}

// Every undirected edge in exactly two triangles.
bool two_per_edge(const Mesh& m, const std::vector<std::uint32_t>& id) {
  std::vector<std::uint64_t> edges = edge_keys(m, id, false);
  if (edges.empty()) return false;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i != 2) return false;
    i = j;
  }
  return true;
}

// Every directed edge a->b once, and its reverse b->a once: the triangles agree on their orientation.
bool consistently_oriented(const Mesh& m, const std::vector<std::uint32_t>& id) {
  std::vector<std::uint64_t> edges = edge_keys(m, id, true);
  if (edges.empty() || std::adjacent_find(edges.begin(), edges.end()) != edges.end()) return false;
  for (std::uint64_t e : edges)
    if (!std::binary_search(edges.begin(), edges.end(), (e << 32) | (e >> 32))) return false;
  return true;
}

// Holds for m by vertex index (the importer welds), else by exact position.
bool by_index_or_position(const Mesh& m, bool (*test)(const Mesh&, const std::vector<std::uint32_t>&)) {
  std::vector<std::uint32_t> id(m.vertices.size());
  std::iota(id.begin(), id.end(), 0u);
  if (test(m, id)) return true;
  std::map<std::array<double, 3>, std::uint32_t> pos;
  for (std::size_t k = 0; k < m.vertices.size(); ++k) {
    const Vec3& v = m.vertices[k];
    id[k] = pos.emplace(std::array<double, 3>{v.x(), v.y(), v.z()}, static_cast<std::uint32_t>(pos.size())).first->second;
  }
  return test(m, id);
}

}  // namespace

bool closed_mesh(const Mesh& m) { return !m.triangles.empty() && by_index_or_position(m, two_per_edge); }

bool closed_and_outward(const Mesh& m) {
  return !m.triangles.empty() && signed_volume(m) > 0 && by_index_or_position(m, consistently_oriented);
}

}  // namespace asmplan
