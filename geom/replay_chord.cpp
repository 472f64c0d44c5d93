// Chord errors of curved facets and the side their surface lies on (see replay_chord.h; issue 21).
#include "geom/replay_chord.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <tuple>

namespace asmplan {

// Vertex ids welded by position: equal rounded positions (1e-7 of the part's size) share an id.
std::vector<std::uint32_t> welded_ids(const Mesh& m) {
  Aabb box = bounds(m);
  double q = std::max(box.diagonal() * 1e-7, 1e-12);
  using Key = std::array<long long, 3>;
  std::vector<std::pair<Key, std::uint32_t>> keys(m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Vec3& v = m.vertices[i];
    keys[i] = {Key{std::llround(v.x() / q), std::llround(v.y() / q), std::llround(v.z() / q)}, static_cast<std::uint32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<std::uint32_t> id(m.vertices.size());
  std::uint32_t next = 0;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    if (i > 0 && keys[i].first != keys[i - 1].first) ++next;
    id[keys[i].second] = next;
  }
  return id;
}

namespace {


struct Edge {
  std::uint32_t lo, hi, tri;
  int k;   // the edge is the triangle's p_k to p_k+1
  bool operator<(const Edge& o) const { return std::tie(lo, hi, tri, k) < std::tie(o.lo, o.hi, o.tri, o.k); }
};

// The triangles' edges by welded ends, sorted so that the triangles of one edge are adjacent.
std::vector<Edge> sorted_edges(const Mesh& m, const std::vector<std::uint32_t>& id) {
  std::vector<Edge> edges;
  edges.reserve(3 * m.triangles.size());
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t u = id[m.triangles[t][k]], v = id[m.triangles[t][(k + 1) % 3]];
      if (u != v) edges.push_back({std::min(u, v), std::max(u, v), t, k});
    }
  std::sort(edges.begin(), edges.end());
  return edges;
}

// Calls f(e0, e1) for every edge shared by exactly two triangles.
template <class F>
void each_shared_edge(const std::vector<Edge>& edges, F&& f) {
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    if (j - i == 2 && edges[i].tri != edges[i + 1].tri) f(edges[i], edges[i + 1]);
    i = j;
  }
}

Vec3 corner(const Mesh& m, std::uint32_t t, int k) { return m.vertices[m.triangles[t][static_cast<std::size_t>(k % 3)]]; }

}  // namespace

ChordErrors chord_errors_with_sides(const Mesh& m, double cap) {
  ChordErrors out;
  out.facet.assign(m.triangles.size(), FacetAllowance{});
  std::vector<std::uint32_t> id = welded_ids(m);
  std::vector<Edge> edges = sorted_edges(m, id);
  std::vector<signed char> state(m.triangles.size(), 0);   // 0 none yet, +-1 a side, 2 sides disagree
  const double max_phi = 30.0 * M_PI / 180.0;
  auto phi_of = [&](const Edge& e0, const Edge& e1) {
    return std::acos(std::clamp(face_normal(m, e0.tri).dot(face_normal(m, e1.tri)), -1.0, 1.0));
  };
  // The far corner of e1's triangle bends e0's triangle towards the side it lies on.
  auto bend = [&](const Edge& e0, const Edge& e1) {
    double s = face_normal(m, e0.tri).dot(corner(m, e1.tri, e1.k + 2) - corner(m, e0.tri, e0.k));
    if (!(std::fabs(s) > 0)) return;
    signed char x = s > 0 ? 1 : -1;
    state[e0.tri] = state[e0.tri] == 0 || state[e0.tri] == x ? x : 2;
  };
  // Coplanar triangles (a facet's diagonal) come out at phi ~ 1e-8 from rounding: no bend to read there.
  each_shared_edge(edges, [&](const Edge& e0, const Edge& e1) {
    double phi = phi_of(e0, e1);
    double len = (corner(m, e0.tri, e0.k + 1) - corner(m, e0.tri, e0.k)).norm();
    if (!(phi > 1e-6) || phi > max_phi || !(len > 0)) return;
    // The narrower facet's width: a wide flat face beside a small fillet (or a shallow draft) is no chord of it.
    double h = 2 * std::min(face_area(m, e0.tri), face_area(m, e1.tri)) / len;
    for (std::uint32_t t : {e0.tri, e1.tri})
      out.facet[t].error = std::max(out.facet[t].error, static_cast<float>(0.5 * h * std::tan(0.25 * phi)));
    bend(e0, e1);
    bend(e1, e0);
  });
  for (std::size_t t = 0; t < state.size(); ++t) {
    if (state[t] == 1 || state[t] == -1) out.facet[t].side = state[t];
    else out.facet[t].error = 0;   // a saddle, or no curved edge: no allowance
  }
  // Creases: a flat facet (e0's) beside a curved one (e1's) whose true surface lies towards its inside.
  auto rim = [&](const Edge& e0, const Edge& e1) {
    const FacetAllowance& c = out.facet[e1.tri];
    if (out.facet[e0.tri].error > 0 || !(c.error > 0) || c.side == 0) return;
    Vec3 n0 = face_normal(m, e0.tri), p = corner(m, e0.tri, e0.k), q = corner(m, e0.tri, e0.k + 1);
    Vec3 w = (q - p).cross(n0);   // in e0's plane, out of its triangle across the edge
    if (!(w.norm() > 0)) return;
    Vec3 shift = -double(c.side) * face_normal(m, e1.tri);   // where e1's true surface lies
    double into = -shift.dot(w.normalized());
    if (into > 0) out.facet[e0.tri].rim[e0.k] = std::max(out.facet[e0.tri].rim[e0.k], static_cast<float>(c.error * into));
  };
  each_shared_edge(edges, [&](const Edge& e0, const Edge& e1) {
    if (phi_of(e0, e1) <= max_phi) return;
    rim(e0, e1);
    rim(e1, e0);
  });
  out.any = false;
  for (auto& f : out.facet) {
    f.error = std::min(f.error, static_cast<float>(cap));
    for (float& r : f.rim) r = std::min(r, static_cast<float>(cap));
    out.any = out.any || f.error > 0 || f.rim[0] > 0 || f.rim[1] > 0 || f.rim[2] > 0;
  }
  return out;
}

}  // namespace asmplan
