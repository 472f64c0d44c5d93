// Candidate translation directions on S^2 (paper, 3 and 6.2): the arrangement of the great circles
// {d : d . n = 0} of the clustered contact normals n. Moving from a cell onto one of its vertices only turns
// strict signs into zeros, so the vertices +-(n_i x n_j) carry every maximally free DBG; degenerate cases
// (a lone great circle, no contacts) add points of the circle or the principal axes. Cell interiors around a
// vertex are the fallback when the extended check rejects the vertex itself. When weak constraints are
// confirmed by geometry (Problem::weak_confirmed), only hard normals span the arrangement: the edge and
// point contacts of tessellated chamfers would flood it (docs/blocking-rule.md).
#include "ndbg/ndbg.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <set>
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

// Directions in the order first added, without repeats (equal after rounding the unit vector to 1e-6).
struct DirectionSet {
  std::vector<Vec3> dirs;
  std::unordered_set<std::array<long long, 3>, KeyHash> keys;
  void add(Vec3 d) {
    double len = d.norm();
    if (!(len > 1e-12)) return;
    d /= len;
    for (int k = 0; k < 3; ++k)
      if (std::fabs(d[k]) < 1e-12) d[k] = 0;
    std::array<long long, 3> key = {std::llround(d.x() * 1e6), std::llround(d.y() * 1e6), std::llround(d.z() * 1e6)};
    if (keys.insert(key).second) dirs.push_back(d);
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

}  // namespace

std::vector<Vec3> candidate_directions(const Problem& p, const std::vector<int>& cs) {
  DirectionSet out;
  // Principal axes first: the preferred directions of the choice rules.
  for (const auto& a : p.axes) {
    out.add(a);
    out.add(-a);
  }
  for (const auto& e : p.extra_directions) out.add(e);
  std::vector<int> cl = clusters_of(p, cs);
  // Arrangement vertices. A flood of clusters (a finely tessellated curved contact) would give K^2 vertices:
  // above the cap, only pairs of clusters that constrain a common part are crossed.
  const std::size_t kAllPairs = 160;
  std::vector<std::pair<int, int>> pairs;
  if (cl.size() <= kAllPairs) {
    for (std::size_t i = 0; i < cl.size(); ++i)
      for (std::size_t j = i + 1; j < cl.size(); ++j) pairs.push_back({cl[i], cl[j]});
  } else {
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
  }
  out.keys.reserve(2 * pairs.size() + 2 * cl.size() + 32);
  std::size_t vertices = 0;
  for (auto [i, j] : pairs) {
    Vec3 x = p.normals[i].cross(p.normals[j]);
    if (x.norm() < 1e-6) continue;   // parallel normals: the same great circle
    out.add(x);
    out.add(-x);
    ++vertices;
  }
  // The normals themselves (pulling straight away from a contact).
  for (int k : cl) {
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
