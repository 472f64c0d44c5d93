// The extended translational check (see sweep.h): A swept along d to infinity against B, exactly, by
// projecting both meshes onto the plane orthogonal to d and comparing depths over overlapping triangle
// pairs (paper, 3; DESIGN.md "Infinitesimal is necessary, not sufficient"). A uniform grid over the
// obstacle's projected triangles prunes triangle pairs; bounding boxes prune part pairs.
#include "geom/sweep.h"
#include "core/parallel.h"
#include "geom/inside.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <thread>

namespace asmplan {

namespace {

struct V2 {
  double u, v;
};
inline double cross2(const V2& a, const V2& b, const V2& p) {   // (b - a) x (p - a)
  return (b.u - a.u) * (p.v - a.v) - (b.v - a.v) * (p.u - a.u);
}

struct Tri2 {
  V2 p[3];              // counter-clockwise in the (e1, e2) plane
  double w[3];          // depth along d
  double a, b, c;       // w(u, v) = a u + b v + c over the triangle's plane
  bool front;           // outward normal along +d (an exit face of the solid), by the mesh's orientation
  double umin, umax, vmin, vmax, wmin, wmax;
};

// Orthonormal basis (e1, e2) of the plane orthogonal to unit d.
void basis(const Vec3& d, Vec3& e1, Vec3& e2) {
  Vec3 t = std::fabs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  e1 = d.cross(t).normalized();
  e2 = d.cross(e1);
}

// Up to 3 + 3 + 1 clips of a triangle: at most 10 vertices; keep room.
struct Poly {
  V2 p[16];
  int n = 0;
};

// Keeps the part of `in` where g(p) = nu * u + nv * v + c >= 0.
void clip(const Poly& in, double nu, double nv, double c, Poly& out) {
  out.n = 0;
  if (in.n == 0) return;
  for (int k = 0; k < in.n; ++k) {
    const V2& s = in.p[k];
    const V2& e = in.p[(k + 1) % in.n];
    double gs = nu * s.u + nv * s.v + c, ge = nu * e.u + nv * e.v + c;
    if (gs >= 0) {
      if (out.n < 16) out.p[out.n++] = s;
    }
    if ((gs >= 0) != (ge >= 0)) {
      double t = gs / (gs - ge);
      if (out.n < 16) out.p[out.n++] = {s.u + t * (e.u - s.u), s.v + t * (e.v - s.v)};
    }
  }
}

// Minimum width of a convex polygon (attained with one side flush with an edge).
double width(const Poly& q) {
  if (q.n < 3) return 0;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < q.n; ++k) {
    const V2& a = q.p[k];
    const V2& b = q.p[(k + 1) % q.n];
    double len = std::sqrt((b.u - a.u) * (b.u - a.u) + (b.v - a.v) * (b.v - a.v));
    if (len < 1e-12) continue;
    double h = 0;
    for (int m = 0; m < q.n; ++m) h = std::max(h, std::fabs(cross2(a, b, q.p[m])) / len);
    best = std::min(best, h);
  }
  return std::isfinite(best) ? best : 0.0;
}

}  // namespace

struct SweepIndex::Projected {
  Vec3 d, e1, e2;
  // The mesh is closed and outward (geom/inside.h): only then do its faces' sides mean entry and exit. On any
  // other mesh every face of a mover counts as a front face and every face of an obstacle as an entry face.
  bool oriented = true;
  std::vector<Tri2> tris;   // only triangles whose projection is wider than wtol
  // The width below which an overlap is a sliver: tol, or a twentieth of the mesh's own projected extent
  // when that is smaller, so a part thinner than tol (a speck, a foil) is never swept through a wall.
  double wtol = 0;
  double umin = 0, umax = 0, vmin = 0, vmax = 0, wmin = 0, wmax = 0;
  // Uniform grid (CSR) over the projected triangles.
  double cell = 1;
  int nx = 0, ny = 0;
  std::vector<std::uint32_t> start, items;
};

namespace {

std::shared_ptr<SweepIndex::Projected> project(const Mesh& m, const Vec3& d, double tol, bool oriented) {
  auto P = std::make_shared<SweepIndex::Projected>();
  P->d = d;
  P->oriented = oriented;
  basis(d, P->e1, P->e2);
  P->umin = P->vmin = P->wmin = std::numeric_limits<double>::infinity();
  P->umax = P->vmax = P->wmax = -std::numeric_limits<double>::infinity();
  std::vector<V2> uv(m.vertices.size());
  std::vector<double> w(m.vertices.size());
  for (std::size_t k = 0; k < m.vertices.size(); ++k) {
    uv[k] = {m.vertices[k].dot(P->e1), m.vertices[k].dot(P->e2)};
    w[k] = m.vertices[k].dot(d);
  }
  double lo_u = std::numeric_limits<double>::infinity(), hi_u = -lo_u, lo_v = lo_u, hi_v = -lo_u;
  for (const V2& p : uv) {
    lo_u = std::min(lo_u, p.u);
    hi_u = std::max(hi_u, p.u);
    lo_v = std::min(lo_v, p.v);
    hi_v = std::max(hi_v, p.v);
  }
  P->wtol = uv.empty() ? tol : std::min(tol, 0.05 * std::min(hi_u - lo_u, hi_v - lo_v));
  P->tris.reserve(m.triangles.size());
  for (const auto& t : m.triangles) {
    Tri2 T;
    for (int k = 0; k < 3; ++k) {
      T.p[k] = uv[t[k]];
      T.w[k] = w[t[k]];
    }
    double area2 = cross2(T.p[0], T.p[1], T.p[2]);
    T.front = area2 > 0;   // (e1, e2, d) is right-handed: counter-clockwise seen from +d means n . d > 0
    if (area2 < 0) {
      std::swap(T.p[1], T.p[2]);
      std::swap(T.w[1], T.w[2]);
      area2 = -area2;
    }
    double longest2 = 0;   // the longest edge, squared (one square root per triangle, not three hypot)
    for (int k = 0; k < 3; ++k) {
      double du = T.p[(k + 1) % 3].u - T.p[k].u, dv = T.p[(k + 1) % 3].v - T.p[k].v;
      longest2 = std::max(longest2, du * du + dv * dv);
    }
    const double longest = std::sqrt(longest2);
    // A pair's overlap is no wider than either triangle: skip projections no wider than tol (faces
    // parallel to d and slivers), they can never count.
    if (longest <= 0 || area2 / longest <= P->wtol) continue;
    // Plane of w over (u, v).
    double du1 = T.p[1].u - T.p[0].u, dv1 = T.p[1].v - T.p[0].v, dw1 = T.w[1] - T.w[0];
    double du2 = T.p[2].u - T.p[0].u, dv2 = T.p[2].v - T.p[0].v, dw2 = T.w[2] - T.w[0];
    T.a = (dw1 * dv2 - dw2 * dv1) / area2;
    T.b = (du1 * dw2 - du2 * dw1) / area2;
    T.c = T.w[0] - T.a * T.p[0].u - T.b * T.p[0].v;
    T.umin = std::min({T.p[0].u, T.p[1].u, T.p[2].u});
    T.umax = std::max({T.p[0].u, T.p[1].u, T.p[2].u});
    T.vmin = std::min({T.p[0].v, T.p[1].v, T.p[2].v});
    T.vmax = std::max({T.p[0].v, T.p[1].v, T.p[2].v});
    T.wmin = std::min({T.w[0], T.w[1], T.w[2]});
    T.wmax = std::max({T.w[0], T.w[1], T.w[2]});
    P->umin = std::min(P->umin, T.umin);
    P->umax = std::max(P->umax, T.umax);
    P->vmin = std::min(P->vmin, T.vmin);
    P->vmax = std::max(P->vmax, T.vmax);
    P->wmin = std::min(P->wmin, T.wmin);
    P->wmax = std::max(P->wmax, T.wmax);
    P->tris.push_back(T);
  }
  P->tris.shrink_to_fit();   // only the triangles wider than tol stay: the cache counts what is held
  if (P->tris.empty()) return P;
  double su = P->umax - P->umin, sv = P->vmax - P->vmin;
  double n = static_cast<double>(P->tris.size());
  P->cell = std::max({std::sqrt(std::max(su * sv, 1e-12) / n) * 1.5, su / 256, sv / 256, 1e-9});
  P->nx = std::max(1, static_cast<int>(std::ceil(su / P->cell)));
  P->ny = std::max(1, static_cast<int>(std::ceil(sv / P->cell)));
  auto range = [&](double lo, double hi, double o, int nmax, int& a, int& b) {
    a = std::clamp(static_cast<int>(std::floor((lo - o) / P->cell)), 0, nmax - 1);
    b = std::clamp(static_cast<int>(std::floor((hi - o) / P->cell)), 0, nmax - 1);
  };
  P->start.assign(static_cast<std::size_t>(P->nx) * P->ny + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::uint32_t> fill;
    if (pass == 1) {
      for (std::size_t k = 1; k < P->start.size(); ++k) P->start[k] += P->start[k - 1];
      P->items.assign(P->start.back(), 0);
      fill.assign(P->start.begin(), P->start.end() - 1);
    }
    for (std::size_t t = 0; t < P->tris.size(); ++t) {
      const Tri2& T = P->tris[t];
      int i0, i1, j0, j1;
      range(T.umin, T.umax, P->umin, P->nx, i0, i1);
      range(T.vmin, T.vmax, P->vmin, P->ny, j0, j1);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          std::size_t c = static_cast<std::size_t>(j) * P->nx + i;
          if (pass == 0) ++P->start[c + 1];
          else P->items[fill[c]++] = static_cast<std::uint32_t>(t);
        }
    }
  }
  return P;
}

// The core test on two projections along the same direction. Returns the hit; counts triangle tests.
SweepHit sweep_projected(const SweepIndex::Projected& A, const SweepIndex::Projected& B, double tol,
                         bool detail, long& tests) {
  SweepHit out;
  if (A.tris.empty() || B.tris.empty()) return out;
  const double wt = std::min(A.wtol, B.wtol);   // sliver width: tol, less for a part thinner than tol
  if (A.umax < B.umin + wt || B.umax < A.umin + wt || A.vmax < B.vmin + wt || B.vmax < A.vmin + wt)
    return out;
  if (B.wmax < A.wmin - tol) return out;
  std::vector<std::uint32_t> stamp(B.tris.size(), 0);
  std::uint32_t cur = 0;
  // Pruning margin on depth: a hit (and a first contact) needs B's entry face at most tol behind A's exit.
  const double ahead = -tol;
  double best = std::numeric_limits<double>::infinity();
  Vec3 best_at = Vec3::Zero();
  for (const Tri2& TA : A.tris) {
    if (TA.wmin + ahead > B.wmax) continue;
    if (TA.umax < B.umin || TA.umin > B.umax || TA.vmax < B.vmin || TA.vmin > B.vmax) continue;
    ++cur;
    int i0 = std::clamp(static_cast<int>(std::floor((TA.umin - B.umin) / B.cell)), 0, B.nx - 1);
    int i1 = std::clamp(static_cast<int>(std::floor((TA.umax - B.umin) / B.cell)), 0, B.nx - 1);
    int j0 = std::clamp(static_cast<int>(std::floor((TA.vmin - B.vmin) / B.cell)), 0, B.ny - 1);
    int j1 = std::clamp(static_cast<int>(std::floor((TA.vmax - B.vmin) / B.cell)), 0, B.ny - 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        std::size_t c = static_cast<std::size_t>(j) * B.nx + i;
        for (std::uint32_t q = B.start[c]; q < B.start[c + 1]; ++q) {
          std::uint32_t tb = B.items[q];
          if (stamp[tb] == cur) continue;
          stamp[tb] = cur;
          const Tri2& TB = B.tris[tb];
          if (TB.wmax < TA.wmin + ahead) continue;   // B entirely behind this triangle of A
          if (TA.umax < TB.umin + wt || TB.umax < TA.umin + wt || TA.vmax < TB.vmin + wt ||
              TB.vmax < TA.vmin + wt)
            continue;
          ++tests;
          // Overlap polygon P = TA ∩ TB.
          Poly p0, p1;
          p0.n = 3;
          for (int k = 0; k < 3; ++k) p0.p[k] = TA.p[k];
          Poly* in = &p0;
          Poly* o = &p1;
          for (int k = 0; k < 3 && in->n >= 3; ++k) {
            const V2& a = TB.p[k];
            const V2& b = TB.p[(k + 1) % 3];
            // left of a->b: (b - a) x (p - a) >= 0
            double nu = -(b.v - a.v), nv = (b.u - a.u);
            clip(*in, nu, nv, -(nu * a.u + nv * a.v), *o);
            std::swap(in, o);
          }
          if (in->n < 3 || width(*in) <= wt) continue;
          // g = wB - wA over the overlap: linear.
          double fu = TB.a - TA.a, fv = TB.b - TA.b, fc = TB.c - TA.c;
          double gmin = std::numeric_limits<double>::infinity(), gmax = -gmin;
          V2 where{0, 0};
          for (int k = 0; k < in->n; ++k) {
            double g = fu * in->p[k].u + fv * in->p[k].v + fc;
            if (g < gmin) {
              gmin = g;
              where = in->p[k];
            }
            gmax = std::max(gmax, g);
          }
          // First contact: A's exit faces meeting B's entry faces (closed, outward-oriented meshes).
          const bool a_front = TA.front || !A.oriented, b_exit = TB.front && B.oriented;
          if (detail && a_front && !b_exit && gmax >= -tol) {
            double gap = std::max(0.0, gmin);
            if (gap < best) {
              best = gap;
              double wb = TB.a * where.u + TB.b * where.v + TB.c;
              best_at = where.u * B.e1 + where.v * B.e2 + wb * B.d;
            }
          }
          // A hit: an exit face of A runs into an entry face of B ahead of it or within tol behind it
          // (touching, or crossed by up to tol), or lies inside B with an exit face of B more than tol
          // ahead (A's front is in B's material and goes deeper). An entry face of A never counts, so
          // surfaces that already overlap at rest and that the motion takes apart (a faceted pin line to
          // line in a faceted hole, crossing it by the chord error) do not block it.
          // On a mesh that is not closed and outward, sides mean nothing: every face of A is a front face and
          // every face of B an entry face (a surface blocks what crosses it and contains nothing).
          if (!a_front) continue;
          const double lo = b_exit ? tol : -tol;
          if (gmax <= lo) continue;
          Poly deep;
          clip(*in, fu, fv, fc - lo, deep);
          if (deep.n < 3 || width(deep) <= wt) continue;
          if (!out.hit) {
            out.hit = true;
            double wb = TB.a * where.u + TB.b * where.v + TB.c;
            out.distance = std::max(0.0, gmin);
            out.at = where.u * B.e1 + where.v * B.e2 + wb * B.d;
          }
          if (!detail) return out;
        }
      }
  }
  if (out.hit && detail && std::isfinite(best)) {
    out.distance = best;
    out.at = best_at;
  }
  return out;
}

std::array<long long, 3> key_of(const Vec3& d) {
  return {std::llround(d.x() * 1e9), std::llround(d.y() * 1e9), std::llround(d.z() * 1e9)};
}

}  // namespace

SweepHit sweep_translation(const Mesh& mover, const Mesh& obstacle, const Vec3& d, double tol, bool detail) {
  Vec3 u = d.normalized();
  if (!swept_boxes_overlap(bounds(mover), bounds(obstacle), u, tol)) return {};
  auto A = project(mover, u, tol, closed_and_outward(mover));
  auto B = project(obstacle, u, tol, closed_and_outward(obstacle));
  long tests = 0;
  return sweep_projected(*A, *B, tol, detail, tests);
}

SweepIndex::SweepIndex(const std::vector<Mesh>& meshes, double tol, std::size_t cache_bytes)
    : meshes_(meshes), tol_(tol), cache_budget_(cache_bytes) {
  boxes_.reserve(meshes.size());
  for (const auto& m : meshes) boxes_.push_back(bounds(m));
  oriented_.assign(meshes.size(), 0);
  int threads = static_cast<int>(std::min(2u, std::max(1u, std::thread::hardware_concurrency())));
  parallel_for(static_cast<int>(meshes.size()), threads,
               [&](int k) { oriented_[static_cast<std::size_t>(k)] = closed_and_outward(meshes[static_cast<std::size_t>(k)]); });
}

namespace {
std::size_t bytes_of(const SweepIndex::Projected& p) {
  return sizeof(p) + p.tris.capacity() * sizeof(Tri2) + (p.start.capacity() + p.items.capacity()) * sizeof(std::uint32_t);
}
}  // namespace

std::shared_ptr<const SweepIndex::Projected> SweepIndex::projected(int i, const Vec3& d) {
  CacheKey key{key_of(d), i};
  auto it = cache_.find(key);
  if (it != cache_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.pos);   // most recently used
    return it->second.p;
  }
  auto p = project(meshes_[i], d, tol_, oriented_[static_cast<std::size_t>(i)]);
  ++projections_;
  std::size_t b = bytes_of(*p);
  // Bounded memory: the least recently used projections go first (holders keep theirs alive).
  while (!lru_.empty() && cached_bytes_ + b > cache_budget_) {
    auto old = cache_.find(lru_.back());
    cached_bytes_ -= old->second.bytes;
    cache_.erase(old);
    lru_.pop_back();
  }
  if (b <= cache_budget_) {
    lru_.push_front(key);
    cache_.emplace(key, CacheEntry{p, b, lru_.begin()});
    cached_bytes_ += b;
  }
  return p;
}

bool swept_boxes_overlap(const Aabb& A, const Aabb& B, const Vec3& d, double tol) {
  if (A.empty() || B.empty()) return false;
  Vec3 e1, e2;
  basis(d, e1, e2);
  auto extent = [](const Aabb& b, const Vec3& axis, double& lo, double& hi) {
    Vec3 c = b.center(), h = 0.5 * b.size();
    double r = std::fabs(axis.x()) * h.x() + std::fabs(axis.y()) * h.y() + std::fabs(axis.z()) * h.z();
    lo = c.dot(axis) - r;
    hi = c.dot(axis) + r;
  };
  double alo, ahi, blo, bhi;
  for (const Vec3* ax : {&e1, &e2}) {
    extent(A, *ax, alo, ahi);
    extent(B, *ax, blo, bhi);
    if (ahi < blo + tol || bhi < alo + tol) return false;
  }
  extent(A, d, alo, ahi);
  extent(B, d, blo, bhi);
  return bhi >= alo + tol;
}

bool SweepIndex::may_hit(int i, int j, const Vec3& d) const { return swept_boxes_overlap(boxes_[i], boxes_[j], d, tol_); }

std::vector<int> SweepIndex::hits(int i, const Vec3& dir) {
  Vec3 d = dir.normalized();
  std::vector<int> out;
  std::shared_ptr<const Projected> A;
  for (int j = 0; j < size(); ++j) {
    if (j == i || !may_hit(i, j, d)) continue;
    if (deadline_ != std::chrono::steady_clock::time_point::max() && std::chrono::steady_clock::now() >= deadline_) {
      timed_out_ = true;   // the caller must not take the incomplete answer for "free"
      return out;
    }
    ++pair_sweeps_;
    if (!A) A = projected(i, d);   // held for the whole scan, whatever the cache evicts
    auto B = projected(j, d);
    if (sweep_projected(*A, *B, tol_, false, triangle_tests_).hit) out.push_back(j);
  }
  return out;
}

SweepHit SweepIndex::hit(int i, int j, const Vec3& dir) {
  Vec3 d = dir.normalized();
  if (i == j || !may_hit(i, j, d)) return {};
  ++pair_sweeps_;
  auto A = projected(i, d);
  auto B = projected(j, d);
  return sweep_projected(*A, *B, tol_, true, triangle_tests_);
}


std::vector<std::vector<int>> SweepIndex::hits_many(const std::vector<std::pair<int, Vec3>>& queries, int threads) {
  const int q = static_cast<int>(queries.size());
  std::vector<Vec3> dirs(q);
  std::vector<std::vector<int>> cand(q);
  // The projections every query needs, each once: held here whatever the cache evicts meanwhile.
  std::map<CacheKey, std::shared_ptr<const Projected>> need;
  for (int k = 0; k < q; ++k) {
    const int i = queries[k].first;
    dirs[k] = queries[k].second.normalized();
    for (int j = 0; j < size(); ++j)
      if (j != i && may_hit(i, j, dirs[k])) cand[k].push_back(j);
    if (cand[k].empty()) continue;
    need.emplace(CacheKey{key_of(dirs[k]), i}, nullptr);
    for (int j : cand[k]) need.emplace(CacheKey{key_of(dirs[k]), j}, nullptr);
  }
  std::vector<std::pair<CacheKey, Vec3>> todo;
  for (auto& [key, p] : need) {
    auto it = cache_.find(key);
    if (it != cache_.end()) p = it->second.p;
  }
  for (int k = 0; k < q; ++k) {   // the direction of each missing projection, in key order
    auto add = [&](int part) {
      auto it = need.find(CacheKey{key_of(dirs[k]), part});
      if (!it->second) todo.push_back({it->first, dirs[k]});
    };
    if (cand[k].empty()) continue;
    add(queries[k].first);
    for (int j : cand[k]) add(j);
  }
  std::sort(todo.begin(), todo.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  todo.erase(std::unique(todo.begin(), todo.end(), [](const auto& a, const auto& b) { return a.first == b.first; }), todo.end());
  std::vector<std::shared_ptr<Projected>> made(todo.size());
  parallel_for(static_cast<int>(todo.size()), threads,
               [&](int t) {
                 int part = todo[t].first.second;
                 made[t] = project(meshes_[part], todo[t].second, tol_, oriented_[static_cast<std::size_t>(part)]);
               });
  for (std::size_t t = 0; t < todo.size(); ++t) {
    need[todo[t].first] = made[t];
    ++projections_;
    std::size_t b = bytes_of(*made[t]);
    while (!lru_.empty() && cached_bytes_ + b > cache_budget_) {   // as projected()
      auto old = cache_.find(lru_.back());
      cached_bytes_ -= old->second.bytes;
      cache_.erase(old);
      lru_.pop_back();
    }
    if (b <= cache_budget_ && !cache_.count(todo[t].first)) {
      lru_.push_front(todo[t].first);
      cache_.emplace(todo[t].first, CacheEntry{made[t], b, lru_.begin()});
      cached_bytes_ += b;
    }
  }
  std::vector<std::vector<int>> out(q);
  std::vector<long> tests(q, 0);
  parallel_for(q, threads, [&](int k) {
    if (cand[k].empty()) return;
    const Projected& A = *need.at(CacheKey{key_of(dirs[k]), queries[k].first});
    for (int j : cand[k])
      if (sweep_projected(A, *need.at(CacheKey{key_of(dirs[k]), j}), tol_, false, tests[k]).hit) out[k].push_back(j);
  });
  for (int k = 0; k < q; ++k) {
    pair_sweeps_ += static_cast<long>(cand[k].size());
    triangle_tests_ += tests[k];
  }
  return out;
}

std::vector<std::pair<int, int>> SweepIndex::extended_dbg(const Vec3& dir) {
  // Same pairs and the same exact test as hits(i, d) for every i, but each part is projected once (not
  // through the bounded cache, which thrashes on large products) and parts are swept on 2 threads; the
  // arcs are gathered per mover, so the output order does not depend on the schedule.
  Vec3 d = dir.normalized();
  const int n = size();
  // Candidate pairs: swept boxes overlap. Per part, its box extents on (e1, e2, d), as in
  // swept_boxes_overlap, so the pruning is the same test.
  Vec3 e1, e2;
  basis(d, e1, e2);
  struct Ext {
    double lo[3], hi[3];
    bool empty;
  };
  std::vector<Ext> ext(n);
  for (int k = 0; k < n; ++k) {
    const Aabb& b = boxes_[k];
    ext[k].empty = b.empty();
    if (ext[k].empty) continue;
    Vec3 c = b.center(), h = 0.5 * b.size();
    const Vec3* axes[3] = {&e1, &e2, &d};
    for (int q = 0; q < 3; ++q) {
      const Vec3& ax = *axes[q];
      double r = std::fabs(ax.x()) * h.x() + std::fabs(ax.y()) * h.y() + std::fabs(ax.z()) * h.z();
      ext[k].lo[q] = c.dot(ax) - r;
      ext[k].hi[q] = c.dot(ax) + r;
    }
  }
  // Sort by the low end on e1: once ahi < blo + tol, no later part overlaps i on e1.
  std::vector<int> order;
  for (int k = 0; k < n; ++k)
    if (!ext[k].empty) order.push_back(k);
  std::sort(order.begin(), order.end(), [&](int x, int y) {
    return ext[x].lo[0] < ext[y].lo[0] || (ext[x].lo[0] == ext[y].lo[0] && x < y);
  });
  std::vector<std::vector<int>> cand(n);
  std::vector<char> needed(n, 0);
  for (int i = 0; i < n; ++i) {
    if (ext[i].empty) continue;
    const Ext& A = ext[i];
    for (int j : order) {
      const Ext& B = ext[j];
      if (A.hi[0] < B.lo[0] + tol_) break;   // and so for every later j (lo ascending)
      if (j == i) continue;
      if (A.hi[0] < B.lo[0] + tol_ || B.hi[0] < A.lo[0] + tol_) continue;
      if (A.hi[1] < B.lo[1] + tol_ || B.hi[1] < A.lo[1] + tol_) continue;
      if (!(B.hi[2] >= A.lo[2] + tol_)) continue;
      cand[i].push_back(j);
    }
    std::sort(cand[i].begin(), cand[i].end());
    if (!cand[i].empty()) needed[i] = 1;
    for (int j : cand[i]) needed[j] = 1;
  }
  int threads = static_cast<int>(std::min(2u, std::max(1u, std::thread::hardware_concurrency())));
  std::vector<std::shared_ptr<Projected>> proj(n);
  parallel_for(n, threads, [&](int k) {
    if (needed[k]) proj[k] = project(meshes_[k], d, tol_, oriented_[static_cast<std::size_t>(k)]);
  });
  std::vector<std::vector<int>> out(n);
  std::vector<long> tests(n, 0);
  parallel_for(n, threads, [&](int i) {
    for (int j : cand[i])
      if (sweep_projected(*proj[i], *proj[j], tol_, false, tests[i]).hit) out[i].push_back(j);
  });
  std::vector<std::pair<int, int>> arcs;
  for (int i = 0; i < n; ++i) {
    pair_sweeps_ += static_cast<long>(cand[i].size());
    triangle_tests_ += tests[i];
    for (int j : out[i]) arcs.emplace_back(i, j);
  }
  return arcs;
}

}  // namespace asmplan
