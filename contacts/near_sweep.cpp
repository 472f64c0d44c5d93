// The weak rule's confirmation (near_sweep.h, docs/blocking-rule.md; paper, 4.3): a short exact sweep of
// one part against another along d, on the triangle pairs within the travel of each other, clipping each
// exit-face/entry-face overlap to where the travel to contact lies in [-tol, reach - tol].
#include "contacts/near_sweep.h"

#include "contacts/tri_geom.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <stdexcept>
#include <time.h>

namespace asmplan {

using namespace contacts_detail;

namespace {

Tri tri_of(const Mesh& m, std::uint32_t t) {
  const auto& f = m.triangles[t];
  return make_tri(m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]);
}

// Minimum width of the convex polygon `q` projected onto the plane orthogonal to unit d (attained with
// one side flush with an edge of the projection).
double projected_width(const Poly& q, const Vec3& d) {
  if (q.size() < 3) return 0;
  Vec3 t = std::fabs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Vec3 e1 = d.cross(t).normalized(), e2 = d.cross(e1);
  std::vector<std::array<double, 2>> p;
  for (const auto& v : q) p.push_back({v.dot(e1), v.dot(e2)});
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto& a = p[k];
    const auto& b = p[(k + 1) % p.size()];
    double ex = b[0] - a[0], ey = b[1] - a[1], len = std::hypot(ex, ey);
    if (len < 1e-12) continue;
    double h = 0;
    for (const auto& m : p) h = std::max(h, std::fabs(ex * (m[1] - a[1]) - ey * (m[0] - a[0])) / len);
    best = std::min(best, h);
  }
  return std::isfinite(best) ? best : 0.0;
}

// One exit face s of the mover against one entry face t of the obstacle (see near_sweep.h).
bool pair_blocks(const Tri& s, const Tri& t, const Vec3& d, double tol, double reach) {
  double ks = s.n.dot(d), kt = t.n.dot(d);
  if (!(ks > 1e-9) || !(kt < -1e-9)) return false;
  Poly q(s.p, s.p + 3);
  clip_to_prism(q, t, d, 0.0);   // the part of s that projects along d into t
  if (q.size() < 3) return false;
  // g(x) = (c_t - n_t . x) / kt, the travel from x to t's plane; kt < 0, so
  // g >= -tol  <=>  n_t . x >= c_t + tol kt,   g <= G  <=>  n_t . x <= c_t - G kt.
  double ct = t.n.dot(t.p[0]);
  clip(q, -t.n, -(ct + tol * kt));
  clip(q, t.n, ct - (reach - tol) * kt);
  return q.size() >= 3 && projected_width(q, d) > tol;
}

}  // namespace

bool near_blocked(const Mesh& a, const TriTree& ta, const Mesh& b, const TriTree& tb, const Vec3& dir, double tol,
                  double reach) {
  if (!(tol > 0) || !std::isfinite(tol) || !(reach > tol) || !std::isfinite(reach))
    throw std::invalid_argument("near_blocked: need tol > 0 and reach > tol");
  double len = dir.norm();
  if (!(len > 1e-12)) throw std::invalid_argument("near_blocked: direction has no length");
  Vec3 d = dir / len;
  bool blocked = false;
  // Triangle pairs whose inflated boxes overlap: every pair that can meet within the travel.
  for_each_close_triangle_pair(a, ta, b, tb, reach + tol, [&](std::uint32_t si, std::uint32_t ti) {
    if (blocked) return;
    Tri s = tri_of(a, si), t = tri_of(b, ti);
    if (s.area == 0 || t.area == 0) return;
    blocked = pair_blocks(s, t, d, tol, reach);
  });
  return blocked;
}

NearSweep::NearSweep(const std::vector<Mesh>& meshes, double tol, const ContactSet* contacts, double reach)
    : meshes_(meshes), tol_(tol), reach_(reach > 0 ? reach : kNearReachTol * tol) {
  if (!(tol > 0) || !std::isfinite(tol)) throw std::invalid_argument("NearSweep: tolerance must be positive");
  if (!contacts) return;
  for (const auto& pr : contacts->pairs)
    for (const auto& patch : pr.patches) {
      if (patch.type != "edge" && patch.type != "point") continue;
      if (patch.points.empty() || pr.a < 0 || pr.b < 0 || pr.a == pr.b) continue;
      Aabb box;
      for (const auto& q : patch.points) box.extend(q);
      box.min.array() -= reach_ + tol_;
      box.max.array() += reach_ + tol_;
      regions_[{std::min(pr.a, pr.b), std::max(pr.a, pr.b)}].push_back(box);
    }
}

namespace {
// The triangles of m whose bounding boxes meet one of `boxes`, as a mesh of their own.
Mesh near_part(const Mesh& m, const std::vector<Aabb>& boxes) {
  Mesh out;
  std::vector<std::uint32_t> index(m.vertices.size(), UINT32_MAX);
  for (const auto& t : m.triangles) {
    Aabb tb;
    for (auto v : t) tb.extend(m.vertices[v]);
    bool in = false;
    for (const auto& b : boxes)
      if (b.overlaps(tb)) { in = true; break; }
    if (!in) continue;
    std::array<std::uint32_t, 3> f;
    for (int k = 0; k < 3; ++k) {
      if (index[t[k]] == UINT32_MAX) {
        index[t[k]] = static_cast<std::uint32_t>(out.vertices.size());
        out.vertices.push_back(m.vertices[t[k]]);
      }
      f[k] = index[t[k]];
    }
    out.triangles.push_back(f);
  }
  return out;
}
}  // namespace

const NearSweep::Local& NearSweep::local(int i, int j) {
  auto& slot = locals_[{i, j}];
  if (!slot) {
    slot = std::make_unique<Local>();
    auto r = regions_.find({i, j});
    if (r != regions_.end()) {
      slot->a = near_part(meshes_[i], r->second);
      slot->b = near_part(meshes_[j], r->second);
    } else {
      slot->a = meshes_[i];
      slot->b = meshes_[j];
    }
    slot->ta = build_tri_tree(slot->a);
    slot->tb = build_tri_tree(slot->b);
  }
  return *slot;
}

bool NearSweep::blocked(int i, int j, const Vec3& dir) {
  Vec3 d = dir.normalized();
  if (i > j) {   // the same relative motion: j moving along -d against i
    std::swap(i, j);
    d = -d;
  }
  auto key = std::make_tuple(i, j, std::llround(d.x() * 1e9), std::llround(d.y() * 1e9), std::llround(d.z() * 1e9));
  auto it = cache_.find(key);
  if (it != cache_.end()) return it->second;
  ++pair_tests_;
  timespec t0, t1;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
  const Local& L = local(i, j);
  bool b = !L.a.triangles.empty() && !L.b.triangles.empty() && near_blocked(L.a, L.ta, L.b, L.tb, d, tol_, reach_);
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
  seconds_ += (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  cache_.emplace(key, b);
  return b;
}

}  // namespace asmplan
