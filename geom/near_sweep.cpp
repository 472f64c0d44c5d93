// The weak rule's confirmation (near_sweep.h, docs/blocking-rule.md; paper, 4.3): a short exact sweep of
// one part against another along d, on the triangle pairs within the travel of each other, clipping each
// exit-face/entry-face overlap to where the travel to contact lies in [-tol, reach - tol].
#include "geom/near_sweep.h"

#include "geom/tri_geom.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <stdexcept>
#include <thread>
#include <time.h>

namespace asmplan {

using namespace geom::detail;

namespace {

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

// The triangles of a mesh as Tri (normals and areas computed once).
std::vector<Tri> tris_of(const Mesh& m) {
  std::vector<Tri> out;
  out.reserve(m.triangles.size());
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) out.push_back(tri_of(m, t));
  return out;
}

// The triangle pairs (index into a, index into b) within the travel of each other (inflated boxes
// overlap), without degenerate triangles.
std::vector<std::pair<std::uint32_t, std::uint32_t>> close_pairs(const Mesh& a, const TriTree& ta, const Mesh& b,
                                                                 const TriTree& tb, const std::vector<Tri>& sa,
                                                                 const std::vector<Tri>& sb, double margin) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  for_each_close_triangle_pair(a, ta, b, tb, margin, [&](std::uint32_t si, std::uint32_t ti) {
    if (sa[si].area > 0 && sb[ti].area > 0) out.emplace_back(si, ti);
  });
  return out;
}

// Does any pair block, with a moving along unit d?
bool pairs_block(const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs, const std::vector<Tri>& sa,
                 const std::vector<Tri>& sb, const Vec3& d, double tol, double reach) {
  for (const auto& [i, j] : pairs)
    if (pair_blocks(sa[i], sb[j], d, tol, reach)) return true;
  return false;
}

void check_args(double tol, double reach, const Vec3& dir) {
  if (!(tol > 0) || !std::isfinite(tol) || !(reach > tol) || !std::isfinite(reach))
    throw std::invalid_argument("near_blocked: need tol > 0 and reach > tol");
  if (!(dir.norm() > 1e-12)) throw std::invalid_argument("near_blocked: direction has no length");
}

}  // namespace

bool near_blocked(const Mesh& a, const TriTree& ta, const Mesh& b, const TriTree& tb, const Vec3& dir, double tol,
                  double reach) {
  check_args(tol, reach, dir);
  std::vector<Tri> sa = tris_of(a), sb = tris_of(b);
  return pairs_block(close_pairs(a, ta, b, tb, sa, sb, reach + tol), sa, sb, dir.normalized(), tol, reach);
}

// Per pair of parts: its triangles near the weak contacts and their close pairs, found once; each
// direction only filters and clips them.
struct NearSweep::Local {
  std::vector<Tri> a, b;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
};

NearSweep::NearSweep(const std::vector<Mesh>& meshes, double tol, const ContactSet* contacts, double reach)
    : meshes_(meshes), tol_(tol), reach_(reach > 0 ? reach : kNearReachTol * tol) {
  if (!(tol > 0) || !std::isfinite(tol)) throw std::invalid_argument("NearSweep: tolerance must be positive");
  check_args(tol_, reach_, Vec3::UnitZ());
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
  for (const auto& r : regions_) weak_pairs_.push_back(r.first);
  weak_locals_.resize(weak_pairs_.size());
  weak_ready_ = ClaimSlots(weak_pairs_.size());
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

NearSweep::~NearSweep() = default;

std::unique_ptr<NearSweep::Local> NearSweep::make_local(int i, int j) const {
  auto out = std::make_unique<Local>();
  auto r = regions_.find({i, j});
  Mesh a = r != regions_.end() ? near_part(meshes_[i], r->second) : meshes_[i];
  Mesh b = r != regions_.end() ? near_part(meshes_[j], r->second) : meshes_[j];
  if (!a.triangles.empty() && !b.triangles.empty()) {
    out->a = tris_of(a);
    out->b = tris_of(b);
    out->pairs = close_pairs(a, build_tri_tree(a), b, build_tri_tree(b), out->a, out->b, reach_ + tol_);
  }
  return out;
}

void NearSweep::warm(const Vec3& up, const std::atomic<bool>& stop) {
  std::vector<double> top(meshes_.size(), -std::numeric_limits<double>::infinity());   // per part, along up
  for (const auto& [i, j] : weak_pairs_)
    for (int p : {i, j})
      if (top[p] == -std::numeric_limits<double>::infinity())
        for (const auto& v : meshes_[p].vertices) top[p] = std::max(top[p], v.dot(up));
  std::vector<std::pair<double, std::size_t>> order;   // highest pair first (the top of its parts)
  for (std::size_t k = 0; k < weak_pairs_.size(); ++k)
    order.push_back({-std::max(top[weak_pairs_[k].first], top[weak_pairs_[k].second]), k});
  std::sort(order.begin(), order.end());
  for (const auto& [h, k] : order) {
    if (stop) return;
    weak_ready_.claim_and_run(k, [&, k = k] { weak_locals_[k] = make_local(weak_pairs_[k].first, weak_pairs_[k].second); });
  }
}

const NearSweep::Local& NearSweep::local(int i, int j) {
  auto w = std::lower_bound(weak_pairs_.begin(), weak_pairs_.end(), std::make_pair(i, j));
  if (w != weak_pairs_.end() && *w == std::make_pair(i, j)) {
    std::size_t slot = static_cast<std::size_t>(w - weak_pairs_.begin());
    weak_ready_.ensure(slot, [&] { weak_locals_[slot] = make_local(i, j); });
    return *weak_locals_[slot];
  }
  auto& slot = locals_[{i, j}];
  if (!slot) slot = make_local(i, j);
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
  bool b = pairs_block(L.pairs, L.a, L.b, d, tol_, reach_);
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
  seconds_ += (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
  cache_.emplace(key, b);
  return b;
}

}  // namespace asmplan
