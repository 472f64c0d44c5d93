// Modelled overlap is insertion (paper, 4.3 and 5; issue 22): an interference between A (the smaller part) and
// B is A inserted into B along d when A leaves B along -d with nothing but the overlap in its way.
// "Nothing but the overlap" is the extended sweep's own criterion (geom/sweep.h): material of A that already
// overlaps B and that the motion takes out of B never counts, anything of B ahead of A's front does. So a pin
// pressed into a bore, a peg sunk into a chassis or a pin moulded into a housing leaves along its way in, and a
// ball overlapping the wall of the housing it is sealed in leaves along no direction (it stays joined). That
// criterion needs both meshes closed and outward; a host that is watertight but not so (non-manifold edges, a
// panel of a real kit) is swept without the triangles that A already meets at rest, whose material is the
// overlap: every line into B through one of them leaves B through another face, which still blocks. A surface
// (a mesh with boundary edges) explains no overlap: whatever crosses it stays an interference; only an
// inserted part whose holes are away from the host (a pin whose tip chamfer the tessellation lost) counts as
// the solid it is where it meets the host.
#include "contacts/contacts.h"
#include "core/parallel.h"
#include "geom/inside.h"
#include "geom/mesh_props.h"
#include "geom/sweep.h"
#include "geom/tri_geom.h"
#include "geom/tri_tree.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

namespace asmplan {

namespace {

// Removal directions to try for part m: its principal axes (the long axis of a pin first), both ways, then the
// coordinate axes, without near-repeats; a principal axis within a degree of a coordinate axis is that axis.
// A mesh with holes (`solid` false) has no reliable principal axes: the coordinate axes come first.
std::vector<Vec3> removal_candidates(const Mesh& m, bool solid) {
  std::vector<Vec3> out;
  auto add = [&](const Vec3& v) {
    if (!(v.norm() > 1e-9)) return;
    Vec3 u = v.normalized();
    for (int k = 0; k < 3; ++k)
      if (std::fabs(u[k]) > std::cos(M_PI / 180)) u = Vec3::Unit(k) * (u[k] > 0 ? 1 : -1);
    for (const auto& w : out)
      if (w.dot(u) > 1 - 1e-6) return;
    out.push_back(u);
  };
  MassProperties mp = mass_properties(m);
  auto axes = [&] {
    for (int k = 0; k < 3; ++k) {
      add(Vec3::Unit(k));
      add(-Vec3::Unit(k));
    }
  };
  if (!solid) axes();
  add(mp.axes.col(0));
  add(-mp.axes.col(0));
  axes();
  for (int k = 1; k < 3; ++k) {
    add(mp.axes.col(k));
    add(-mp.axes.col(k));
  }
  return out;
}

// Triangle s of a and t of b cross or lie within tol (tri_tri_distance alone may be positive for crossing ones).
bool within(const Mesh& a, std::uint32_t s, const Mesh& b, std::uint32_t t, double tol) {
  Vec3 ps, pt, x;
  const auto ts = geom::detail::tri_of(a, s), tt = geom::detail::tri_of(b, t);
  return geom::detail::tri_tri_crossing(ts, tt, x) || geom::detail::tri_tri_distance(ts, tt, ps, pt) <= tol;
}

// The boundary edges of m (an edge in one triangle only, vertices welded by exact position), as vertex pairs.
std::vector<std::pair<std::uint32_t, std::uint32_t>> boundary_edges(const Mesh& m) {
  std::map<std::array<double, 3>, std::uint64_t> pos;
  std::vector<std::uint64_t> id(m.vertices.size());
  std::vector<std::pair<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>>> edges;   // (key, vertices)
  for (std::size_t k = 0; k < m.vertices.size(); ++k)
    id[k] = pos.emplace(std::array<double, 3>{m.vertices[k].x(), m.vertices[k].y(), m.vertices[k].z()}, pos.size()).first->second;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t u = t[k], v = t[(k + 1) % 3];
      edges.push_back({(std::min(id[u], id[v]) << 32) | std::max(id[u], id[v]), {u, v}});
    }
  std::sort(edges.begin(), edges.end());
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    if (j - i < 2) out.push_back(edges[i].second);
    i = j;
  }
  return out;
}

// Every edge in two triangles or more: a solid, perhaps non-manifold; a mesh with a boundary edge is a surface.
bool watertight(const Mesh& m) { return !m.triangles.empty() && boundary_edges(m).empty(); }

// A solid with a hole away from the host (a face its tessellation lost, a pin's tip chamfer): every boundary
// edge farther than tol from b (its ends and middle more than tol and half its length away) and, when b is
// closed, outside b. Its overlap with b is then a solid's.
bool open_away_from(const Mesh& a, const Mesh& b, double tol) {
  TriTree tb = build_tri_tree(b);
  const bool closed = closed_mesh(b);
  for (const auto& [u, v] : boundary_edges(a)) {
    const Vec3 &p = a.vertices[u], &q = a.vertices[v];
    const double clear = tol + 0.5 * (q - p).norm();
    for (const Vec3& x : {p, Vec3(0.5 * (p + q)), q})
      if (distance_to_mesh(b, tb, x) <= clear || (closed && point_inside(b, tb, x))) return false;
  }
  return true;
}

// The host b without the triangles within tol of a's (the surface that a's overlap already crosses).
Mesh host_beyond_overlap(const Mesh& a, const Mesh& b, double tol) {
  TriTree ta = build_tri_tree(a), tb = build_tri_tree(b);
  std::vector<char> met(b.triangles.size(), 0);
  for_each_close_triangle_pair(a, ta, b, tb, tol, [&](std::uint32_t s, std::uint32_t t) {
    if (!met[t] && within(a, s, b, t, tol)) met[t] = 1;
  });
  Mesh out;
  out.vertices = b.vertices;
  for (std::size_t t = 0; t < b.triangles.size(); ++t)
    if (!met[t]) out.triangles.push_back(b.triangles[t]);
  return out;
}

// The other parts (neither a nor b) that part a, leaving alone along u, runs into.
int blockers(const std::vector<Mesh>& meshes, const std::vector<Aabb>& boxes, int a, int b, const Vec3& u,
             double tol) {
  int n = 0;
  for (std::size_t j = 0; j < meshes.size(); ++j) {
    int k = static_cast<int>(j);
    if (k == a || k == b || !swept_boxes_overlap(boxes[a], boxes[j], u, tol)) continue;
    n += sweep_translation(meshes[a], meshes[j], u, tol).hit;
  }
  return n;
}

// The insertion that explains one interference, if any: the smaller part's removal direction that the other
// part does not block; among several, the one that the fewest other parts block (then the candidates' order).
void explain(const std::vector<Mesh>& meshes, const std::vector<Aabb>& boxes, double tol, Interference& x) {
  if (x.coincident || x.is_sealed()) return;   // one solid twice, or sealed in a void: no motion explains it
  double va = std::fabs(signed_volume(meshes[x.a])), vb = std::fabs(signed_volume(meshes[x.b]));
  int a = vb < va ? x.b : x.a, b = a == x.a ? x.b : x.a;
  const bool oriented = closed_and_outward(meshes[a]) && closed_and_outward(meshes[b]);
  // A surface explains nothing: the host must be a solid, and the inserted part one at least where it meets it.
  if (!oriented && (!watertight(meshes[b]) || (!watertight(meshes[a]) && !open_away_from(meshes[a], meshes[b], tol))))
    return;
  Mesh beyond;
  if (!oriented) beyond = host_beyond_overlap(meshes[a], meshes[b], tol);
  const Mesh& host = oriented ? meshes[b] : beyond;
  std::vector<Vec3> free;
  for (const Vec3& u : removal_candidates(meshes[a], oriented || watertight(meshes[a])))
    if (!sweep_translation(meshes[a], host, u, tol).hit) free.push_back(u);
  if (free.empty()) return;
  std::size_t best = 0;
  if (free.size() > 1) {
    int least = -1;
    for (std::size_t k = 0; k < free.size() && least != 0; ++k) {
      int n = blockers(meshes, boxes, a, b, free[k], tol);
      if (least < 0 || n < least) least = n, best = k;
    }
  }
  x.inserted = a;
  x.direction = -free[best];
}

}  // namespace

void find_insertions(const std::vector<Mesh>& meshes, const std::vector<Aabb>& boxes, double tol, int threads,
                     ContactSet& cs) {
  parallel_for(cs.interferences.size(), threads, [&](std::size_t k) { explain(meshes, boxes, tol, cs.interferences[k]); });
}

}  // namespace asmplan
