// Candidate translation directions on S^2 (paper, 3 and 6.2): the arrangement of the great circles
// {d : d . n = 0} of the clustered contact normals n. Moving from a cell onto one of its vertices only turns
// strict signs into zeros, so the vertices +-(n_i x n_j) carry every maximally free DBG; degenerate cases
// (a lone great circle, no contacts) add points of the circle or the principal axes. Cell interiors around a
// vertex are the fallback when the extended check rejects the vertex itself. When weak constraints are
// confirmed by geometry (Problem::weak_confirmed), only hard normals span the arrangement: the edge and
// point contacts of tessellated chamfers would flood it (docs/blocking-rule.md). Only vertices on the
// boundary of the free region of a pair of parts are kept (Regions below): a coaxial stack's hundreds of
// radial normals collapse to its axis (docs/search.md, "Candidate directions").
#include "ndbg/ndbg.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>

namespace asmplan::ndbg {

namespace {

struct KeyHash {
  std::size_t operator()(const std::array<long long, 3>& k) const {
    std::uint64_t h = 1469598103934665603ull;
    for (long long x : k) h = (h ^ static_cast<std::uint64_t>(x)) * 1099511628211ull;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

using Key = std::array<long long, 3>;

// Directions in the order first added, without repeats (equal after rounding the unit vector to 1e-6) and,
// when `normals` is set, without the directions dominated by one already there: u dominates v when every
// normal m is sliding at u (|m . u| <= eps) or blocks the same way at both; then G(u) has a subset of the
// arcs of G(v) (every operation along v is one along u). Only u within the chord `reach` of v are compared,
// so only the normals with eps < |m . u| <= eps + reach can tell them apart ("sensitive"). This collapses
// the near-copies of one axis that noisy crossings of its many great circles give.
struct DirectionSet {
  std::vector<Vec3> dirs;
  std::unordered_set<Key, KeyHash> keys;
  const std::vector<Vec3>* normals = nullptr;   // the node's cluster normals (every constraint's)
  double eps = 0, reach = 0;
  std::unordered_map<Key, std::vector<int>, KeyHash> grid;   // cells of side `reach` -> dirs
  std::vector<std::vector<int>> sensitive;
  std::vector<char> have_sensitive;

  Key cell(const Vec3& d) const {
    return {static_cast<long long>(std::floor(d.x() / reach)), static_cast<long long>(std::floor(d.y() / reach)),
            static_cast<long long>(std::floor(d.z() / reach))};
  }
  bool dominates(int u, const Vec3& v) {
    const Vec3& du = dirs[u];
    if (!have_sensitive[u]) {
      have_sensitive[u] = 1;
      for (std::size_t k = 0; k < normals->size(); ++k) {
        double s = std::fabs((*normals)[k].dot(du));
        if (s > eps && s <= eps + reach) sensitive[u].push_back(static_cast<int>(k));
      }
    }
    for (int k : sensitive[u]) {
      double su = (*normals)[k].dot(du), sv = (*normals)[k].dot(v);
      if (su > eps ? !(sv > eps) : !(sv < -eps)) return false;
    }
    return true;
  }
  bool dominated(const Vec3& v) {
    Key c = cell(v);
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == grid.end()) continue;
          for (int u : it->second)
            if ((dirs[u] - v).norm() <= reach && dominates(u, v)) return true;
        }
    return false;
  }
  void add(Vec3 d, bool prune = true) {
    double len = d.norm();
    if (!(len > 1e-12)) return;
    d /= len;
    for (int k = 0; k < 3; ++k)
      if (std::fabs(d[k]) < 1e-12) d[k] = 0;
    Key key = {std::llround(d.x() * 1e6), std::llround(d.y() * 1e6), std::llround(d.z() * 1e6)};
    if (keys.count(key) || (prune && normals && dominated(d))) return;
    keys.insert(key);
    if (normals) {
      grid[cell(d)].push_back(static_cast<int>(dirs.size()));
      sensitive.emplace_back();
      have_sensitive.push_back(0);
    }
    dirs.push_back(d);
  }
};

// The clusters of the constraints `cs` that span the arrangement: all of them, or only those of hard
// constraints when weak ones are confirmed by geometry.
bool spans(const Problem& p, int c) { return !p.weak_confirmed || !p.constraints[c].weak; }

std::vector<int> clusters_of(const Problem& p, const std::vector<int>& cs) {
  std::vector<int> cl;
  for (int c : cs)
    if (spans(p, c)) cl.push_back(p.constraints[c].cluster);
  std::sort(cl.begin(), cl.end());
  cl.erase(std::unique(cl.begin(), cl.end()), cl.end());
  return cl;
}

// The free regions of the node's pairs of parts: F_P = {d : m . d >= -tol for every normal m of P}, the
// directions along which the lower part of the pair P leaves the higher one (the spanning normals of its
// constraints, oriented from the higher part into the lower). A vertex v on the great circle of cluster k
// bounds something only when v or -v lies in F_P for a pair P of k: otherwise P blocks both ways around v
// and the circle of k is no boundary there, so the DBG at v is that of the points of the other circle next
// to it, which reach a kept vertex (or, when none is left on that circle, the one representative kept).
struct Regions {
  std::vector<std::vector<Vec3>> normals;     // per pair of parts
  std::vector<std::vector<int>> of_cluster;   // pairs whose normals hold the cluster
  double tol = 0;
  Regions(const Problem& p, const std::vector<int>& cs) : of_cluster(p.normals.size()), tol(2 * p.eps + 1e-9) {
    std::map<std::pair<int, int>, int> index;
    for (int c : cs) {
      if (!spans(p, c)) continue;
      const Constraint& con = p.constraints[c];
      auto key = std::minmax(con.a, con.b);
      auto [it, fresh] = index.emplace(key, static_cast<int>(normals.size()));
      if (fresh) normals.emplace_back();
      normals[it->second].push_back(con.a == key.first ? con.n : Vec3(-con.n));
      auto& cl = of_cluster[con.cluster];
      if (cl.empty() || cl.back() != it->second) cl.push_back(it->second);
    }
  }
  bool inside(int r, const Vec3& v) const {
    for (const Vec3& m : normals[r])
      if (m.dot(v) < -tol) return false;
    return true;
  }
  // v (unit) bounds a free region of some pair holding cluster k: v or -v lies in it.
  bool bounds(int k, const Vec3& v) const {
    for (int r : of_cluster[k])
      if (inside(r, v) || inside(r, -v)) return true;
    return false;
  }
};

// The pairs of clusters whose great circles are crossed. A flood of clusters (a finely tessellated curved
// contact) would give K^2 vertices: above kAllPairs clusters, only pairs of clusters that constrain a
// common part.
std::vector<std::pair<int, int>> crossed_pairs(const Problem& p, const std::vector<int>& cs, const std::vector<int>& cl) {
  const std::size_t kAllPairs = 160;
  std::vector<std::pair<int, int>> pairs;
  if (cl.size() <= kAllPairs) {
    for (std::size_t i = 0; i < cl.size(); ++i)
      for (std::size_t j = i + 1; j < cl.size(); ++j) pairs.push_back({cl[i], cl[j]});
    return pairs;
  }
  std::vector<std::vector<int>> by_part(p.size());
  for (int c : cs) {
    if (!spans(p, c)) continue;
    by_part[p.constraints[c].a].push_back(p.constraints[c].cluster);
    by_part[p.constraints[c].b].push_back(p.constraints[c].cluster);
  }
  std::set<std::pair<int, int>> ps;
  for (auto& v : by_part) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    for (std::size_t i = 0; i < v.size(); ++i)
      for (std::size_t j = i + 1; j < v.size(); ++j) ps.insert({v[i], v[j]});
  }
  pairs.assign(ps.begin(), ps.end());
  return pairs;
}

}  // namespace

std::vector<Vec3> candidate_directions(const Problem& p, const std::vector<int>& cs) {
  DirectionSet out;
  std::vector<Vec3> node_normals;   // every cluster of the node's constraints: they decide G(d)
  {
    std::vector<int> all;
    for (int c : cs) all.push_back(p.constraints[c].cluster);
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
    for (int k : all) node_normals.push_back(p.normals[k]);
  }
  out.normals = &node_normals;
  out.eps = p.eps;
  out.reach = std::max(5 * p.eps, 1e-3);
  // Principal axes first: the preferred directions of the choice rules (never pruned).
  for (const auto& a : p.axes) {
    out.add(a, false);
    out.add(-a, false);
  }
  for (const auto& e : p.extra_directions) out.add(e, false);
  std::vector<int> cl = clusters_of(p, cs);
  Regions reg(p, cs);
  std::vector<std::pair<int, int>> pairs = crossed_pairs(p, cs, cl);
  out.keys.reserve(2 * cl.size() + 64);
  // Arrangement vertices on the boundaries of free regions; per circle whose every vertex is dropped only
  // for its partner's sake, one representative (the DBG is the same all along such a circle).
  std::size_t vertices = 0;
  std::vector<char> kept(p.normals.size(), 0);
  std::vector<Vec3> spare(p.normals.size(), Vec3::Zero());
  for (auto [i, j] : pairs) {
    Vec3 x = p.normals[i].cross(p.normals[j]);
    double len = x.norm();
    if (len < 1e-6) continue;   // parallel normals: the same great circle
    x /= len;
    ++vertices;
    bool bi = reg.bounds(i, x), bj = reg.bounds(j, x);
    if (bi && bj) {
      out.add(x);
      out.add(-x);
      kept[i] = kept[j] = 1;
    } else {
      if (bi && spare[i].isZero()) spare[i] = x;
      if (bj && spare[j].isZero()) spare[j] = x;
    }
  }
  for (int k : cl)
    if (!kept[k] && !spare[k].isZero()) {
      out.add(spare[k]);
      out.add(-spare[k]);
    }
  // The normals themselves (pulling straight away from a contact), where that frees the pair.
  for (int k : cl)
    if (reg.bounds(k, p.normals[k])) {
      out.add(p.normals[k]);
      out.add(-p.normals[k]);
    }
  // A lone great circle: no vertex, but its points are the maximally free directions.
  if (vertices == 0 && !cl.empty()) {
    const Vec3& n = p.normals[cl[0]];
    Vec3 t = std::fabs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    Vec3 e1 = n.cross(t).normalized(), e2 = n.cross(e1);
    for (const Vec3& e : {e1, e2, Vec3((e1 + e2).normalized()), Vec3((e1 - e2).normalized())}) {
      out.add(e);
      out.add(-e);
    }
  }
  return out.dirs;
}

std::vector<Vec3> cell_directions(const Problem& p, const std::vector<int>& cs, const Vec3& v) {
  std::vector<int> cl = clusters_of(p, cs);
  Vec3 t0 = std::fabs(v.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Vec3 e1 = v.cross(t0).normalized(), e2 = v.cross(e1);
  // Tangent rays at v of the great circles through v, as angles in the (e1, e2) tangent plane.
  std::vector<double> angles;
  std::vector<int> others;
  for (int k : cl) {
    const Vec3& n = p.normals[k];
    if (std::fabs(n.dot(v)) <= p.eps) {
      Vec3 t = n.cross(v);
      if (t.norm() < 1e-9) continue;
      double a = std::atan2(t.dot(e2), t.dot(e1));
      angles.push_back(a);
      angles.push_back(a > 0 ? a - M_PI : a + M_PI);
    } else {
      others.push_back(k);
    }
  }
  std::vector<double> bis;
  if (angles.empty()) {
    for (int k = 0; k < 8; ++k) bis.push_back(k * M_PI / 4);
  } else {
    std::sort(angles.begin(), angles.end());
    for (std::size_t k = 0; k < angles.size(); ++k) {
      double a = angles[k], b = k + 1 < angles.size() ? angles[k + 1] : angles[0] + 2 * M_PI;
      if (b - a > 1e-6) bis.push_back(0.5 * (a + b));
    }
  }
  std::vector<Vec3> out;
  for (double a : bis) {
    Vec3 b = std::cos(a) * e1 + std::sin(a) * e2;
    // Walk along the geodesic v cos(s) + b sin(s) to the next great circle: m.v cos s + m.b sin s = 0.
    double smax = M_PI / 2;
    for (int k : others) {
      const Vec3& m = p.normals[k];
      double phi = std::atan2(m.dot(b), m.dot(v));
      for (double s : {phi + M_PI / 2, phi - M_PI / 2, phi + 1.5 * M_PI, phi - 1.5 * M_PI})
        if (s > 1e-9 && s < smax) smax = s;
    }
    double s = 0.5 * smax;
    out.push_back((std::cos(s) * v + std::sin(s) * b).normalized());
  }
  return out;
}

}  // namespace asmplan::ndbg
