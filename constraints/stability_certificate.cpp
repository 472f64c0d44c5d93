// The fast certificate of stability (paper, 8.3): the cascade of parallel forces, every free body resting
// on fixed or lower bodies inside the friction cones under four tilted gravities; unsupported bodies.
#include "constraints/stability_internal.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>

namespace asmplan::constraints::detail {
namespace {

// The free bodies in an order where every body comes before the free bodies it rests on (a touch from
// them whose normal is within 60 degrees of up): a spacer on a shaft's shoulder before the taller shaft,
// whatever their heights. Among the bodies ready, the highest centre of mass first; a cycle (parts that
// rest on each other: hooks) is broken at its highest remaining body. `by_height`: free bodies, highest
// centre of mass first.
std::vector<int> resting_order(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed,
                               const std::vector<int>& by_height) {
  int nb = static_cast<int>(B.list.size()), n = static_cast<int>(by_height.size());
  std::vector<int> pos(nb, -1), seen(nb, -1);
  for (int i = 0; i < n; ++i) pos[by_height[i]] = i;
  std::vector<int> on, first(n + 1, 0), indeg(n, 0);   // on[first[i] .. first[i+1]): what body i rests on
  on.reserve(B.floor_store.size());
  for (int i = 0; i < n; ++i) {
    int b = by_height[i];
    for (const auto& tc : B.list[b].floors)
      if (!fixed[tc.body] && seen[tc.body] != i && tc.n().dot(m.up) >= kGripCos) {
        seen[tc.body] = i;
        on.push_back(pos[tc.body]);
        ++indeg[pos[tc.body]];
      }
    first[i + 1] = static_cast<int>(on.size());
  }
  if (on.empty()) return by_height;
  std::priority_queue<int, std::vector<int>, std::greater<int>> ready;   // by height position: highest first
  for (int i = 0; i < n; ++i)
    if (indeg[i] == 0) ready.push(i);
  std::vector<char> done(n, 0);
  std::vector<int> out;
  while (static_cast<int>(out.size()) < n) {
    int i;
    if (!ready.empty()) {
      i = ready.top();
      ready.pop();
      if (done[i]) continue;
    } else {   // a cycle (a spacer clamped between a shaft's shoulder and a hub): the remaining body with
      i = -1;  // the fewest bodies resting on it, the lightest on ties, goes first and passes its load on
      for (int q = 0; q < n; ++q)
        if (!done[q] && (i < 0 || indeg[q] < indeg[i] ||
                         (indeg[q] == indeg[i] && B.list[by_height[q]].mass < B.list[by_height[i]].mass)))
          i = q;
    }
    done[i] = 1;
    out.push_back(by_height[i]);
    for (int e = first[i]; e < first[i + 1]; ++e)
      if (--indeg[on[e]] == 0 && !done[on[e]]) ready.push(on[e]);
  }
  return out;
}

}  // namespace

// The four tilted gravity directions (unit, pointing down-ish).
std::array<Vec3, 4> tilted_downs(const StabilityModel& m) {
  Vec3 up = m.up;
  Vec3 e1 = up.unitOrthogonal(), e2 = up.cross(e1);
  double t = m.settings.tilt_deg * M_PI / 180;
  return {-std::cos(t) * up + std::sin(t) * e1, -std::cos(t) * up - std::sin(t) * e1,
          -std::cos(t) * up + std::sin(t) * e2, -std::cos(t) * up - std::sin(t) * e2};
}

// Convex weights of `target` over `pts` (2D), using at most three of them: false when outside their hull.
bool convex_weights(const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector2d& target,
                    std::vector<std::pair<int, double>>& out) {
  int n = static_cast<int>(pts.size());
  if (n == 0) return false;
  std::vector<int> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    return pts[a].x() < pts[b].x() || (pts[a].x() == pts[b].x() && pts[a].y() < pts[b].y());
  });
  auto cross = [&](int o, int a, int b) {
    return (pts[a] - pts[o]).x() * (pts[b] - pts[o]).y() - (pts[a] - pts[o]).y() * (pts[b] - pts[o]).x();
  };
  std::vector<int> h(2 * n);   // Andrew's monotone chain, counter-clockwise
  int k = 0;
  for (int i = 0; i < n; ++i) { while (k >= 2 && cross(h[k - 2], h[k - 1], idx[i]) <= 0) --k; h[k++] = idx[i]; }
  for (int i = n - 2, t = k + 1; i >= 0; --i) { while (k >= t && cross(h[k - 2], h[k - 1], idx[i]) <= 0) --k; h[k++] = idx[i]; }
  h.resize(std::max(1, k - 1));
  double scale = 1e-9 * (1 + (pts[idx.back()] - pts[idx.front()]).norm());
  if (h.size() < 3) {   // a point or a segment: a knife edge
    const Eigen::Vector2d& a = pts[h[0]];
    const Eigen::Vector2d& b = pts[h.back()];
    Eigen::Vector2d ab = b - a;
    double l2 = ab.squaredNorm();
    double s = l2 > 0 ? std::clamp((target - a).dot(ab) / l2, 0.0, 1.0) : 0;
    if ((a + s * ab - target).norm() > scale) return false;
    out = {{h[0], 1 - s}, {h.back(), s}};
    return true;
  }
  for (std::size_t i = 1; i + 1 < h.size(); ++i) {   // fan from h[0]
    Eigen::Vector2d a = pts[h[0]], b = pts[h[i]], c = pts[h[i + 1]];
    double d = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (!(std::fabs(d) > 0)) continue;
    double wb = ((target - a).x() * (c - a).y() - (target - a).y() * (c - a).x()) / d;
    double wc = ((b - a).x() * (target - a).y() - (b - a).y() * (target - a).x()) / d;
    double wa = 1 - wb - wc;
    double tol = 1e-9;
    if (wa >= -tol && wb >= -tol && wc >= -tol) {
      out = {{h[0], std::max(0.0, wa)}, {h[i], std::max(0.0, wb)}, {h[i + 1], std::max(0.0, wc)}};
      return true;
    }
  }
  return false;
}

Ranking rank_bodies(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed, const std::vector<int>& only) {
  int nb = static_cast<int>(B.list.size());
  Ranking R;
  if (only.empty()) {
    for (int b = 0; b < nb; ++b)
      if (!fixed[b]) R.order.push_back(b);
  } else {
    R.order = only;
  }
  std::stable_sort(R.order.begin(), R.order.end(), [&](int x, int y) { return B.list[x].com.dot(m.up) > B.list[y].com.dot(m.up); });
  if (only.empty()) R.order = resting_order(m, B, fixed, R.order);
  R.rank.assign(nb, nb);   // fixed and (with `only`) every other body: support anything
  for (std::size_t r = 0; r < R.order.size(); ++r) R.rank[R.order[r]] = static_cast<int>(r);
  R.allowed_at.assign(nb, 0);
  R.allowed_store.reserve(B.floor_store.size());
  for (int b : R.order) {
    R.allowed_at[b] = R.allowed_store.size();
    for (const auto& tc : B.list[b].floors) R.allowed_store.push_back(R.rank[tc.body] > R.rank[b]);
  }
  return R;
}


// The fast certificate for one gravity direction: every free body, from the highest to the lowest,
// rests on fixed bodies or lower ones with forces parallel to gravity, inside the friction cones.
bool parallel_cascade(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed, const Vec3& down,
                      const Ranking& R, bool pass_down, std::vector<CascadeEntry>* cache) {
  int nb = static_cast<int>(B.list.size());
  Vec3 w = -down, ax = w.unitOrthogonal(), ay = w.cross(ax);
  double mu = m.settings.friction * std::cos(M_PI / m.settings.pyramid_facets);
  double cos_cone = 1 / std::sqrt(1 + mu * mu);
  const std::vector<int>& order = R.order;
  std::vector<double> W(nb, 0);
  std::vector<Vec3> P(nb, Vec3::Zero());
  for (int b : order) { W[b] = B.list[b].mass; P[b] = B.list[b].mass * B.list[b].com; }
  std::vector<Eigen::Vector2d> pts;
  std::vector<int> which;
  std::vector<std::pair<int, double>> fresh;   // (touch index, share of the load)
  if (cache && cache->size() < m.mass.size()) cache->resize(m.mass.size());
  for (int b : order) {
    const Body& body = B.list[b];
    const char* allowed = R.allowed(b);
    std::size_t nt = body.floors.size();
    // The same body with the same supports and the same load as in an earlier call: the same answer.
    CascadeEntry* e = cache ? &(*cache)[static_cast<std::size_t>(body.rep)] : nullptr;
    const std::vector<std::pair<int, double>>* wts = &fresh;
    if (e && e->load == W[b] && e->at == P[b] && e->parts.size() == body.parts.size() && std::equal(body.parts.begin(), body.parts.end(), e->parts.begin()) && e->allowed.size() == nt &&
        std::equal(allowed, allowed + nt, e->allowed.begin())) {
      wts = &e->weights;
    } else {
      auto& out = fresh;
      pts.clear();
      which.clear();
      for (std::size_t t = 0; t < body.floors.size(); ++t) {
        const auto& tc = body.floors[t];
        if (!allowed[t] || tc.n().dot(w) < cos_cone) continue;
        pts.emplace_back(tc.at().dot(ax), tc.at().dot(ay));
        which.push_back(static_cast<int>(t));
      }
      Vec3 c = P[b] / W[b];
      if (!convex_weights(pts, Eigen::Vector2d(c.dot(ax), c.dot(ay)), out)) return false;
      for (auto& [i, beta] : out) i = which[i];
      if (e) {   // in place: no allocation once the entry has grown
        e->parts.assign(body.parts.begin(), body.parts.end());
        e->allowed.assign(allowed, allowed + nt);
        e->load = W[b];
        e->at = P[b];
        e->weights.assign(out.begin(), out.end());
      }
    }
    if (!pass_down) continue;
    for (auto [t, beta] : *wts) {
      const auto& tc = body.floors[t];
      if (fixed[tc.body]) continue;
      W[tc.body] += W[b] * beta;
      P[tc.body] += W[b] * beta * tc.at();
    }
  }
  return true;
}

// The fast certificate (parallel forces) for every tilted gravity direction.
bool certified(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed, StabilityMemo* memo) {
  auto downs = tilted_downs(m);
  Ranking R = rank_bodies(m, B, fixed, {});
  for (int t = 0; t < 4; ++t)
    if (!parallel_cascade(m, B, fixed, downs[t], R, true, memo ? &memo->cascade[t] : nullptr)) return false;
  return true;
}

// The free bodies that nothing fixed can push up, even through other bodies: no chain of contacts whose
// normals point upwards (n . up > 1e-9) leads to them from a fixed body. Together they are pushed only
// sideways or down (side contacts do not grip, and a ceiling's friction cone points down while the
// friction is below tan 30 deg), so they fall whatever the forces: S does not stay put. Empty: unknown.
std::vector<int> unsupported(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed) {
  if (!(m.settings.friction < 0.577)) return {};
  int nb = static_cast<int>(B.list.size());
  std::vector<int> first(nb + 1, 0), lifted;   // lifted[first[o] ..]: the free bodies o pushes up
  std::vector<std::pair<int, int>> arcs;
  for (int b = 0; b < nb; ++b)
    if (!fixed[b])
      for (const auto& tc : B.list[b].touches)
        if (tc.n().dot(m.up) > 1e-9) arcs.push_back({tc.body, b});
  std::sort(arcs.begin(), arcs.end());
  arcs.erase(std::unique(arcs.begin(), arcs.end()), arcs.end());
  for (auto [o, b] : arcs) { ++first[o + 1]; lifted.push_back(b); }
  for (int b = 0; b < nb; ++b) first[b + 1] += first[b];
  std::vector<char> up(fixed.begin(), fixed.end());
  std::vector<int> todo;
  for (int b = 0; b < nb; ++b)
    if (fixed[b]) todo.push_back(b);
  while (!todo.empty()) {
    int o = todo.back();
    todo.pop_back();
    for (int e = first[o]; e < first[o + 1]; ++e)
      if (!up[lifted[e]]) { up[lifted[e]] = 1; todo.push_back(lifted[e]); }
  }
  std::vector<int> out;
  for (int b = 0; b < nb; ++b)
    if (!up[b]) out.push_back(b);
  return out;
}

}  // namespace asmplan::constraints::detail
