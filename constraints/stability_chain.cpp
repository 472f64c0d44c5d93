// The stability chain (paper, 8.3): the certificate of a subassembly of single parts kept and updated
// when one part comes or goes, as a plan's steps and the greedy search ask in order.
#include "constraints/stability_internal.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>

namespace asmplan::constraints::detail {
namespace {

// The part-by-part condition of a chain: no joined unit, no fastener.
bool single_part(const StabilityModel& m, int k) { return m.unit[k] == k && !m.is_fastener[k]; }

// The support test of one free part k of a chain under gravity `down`: its floors on parts in the chain
// that may carry it (fixed, or later in the cascade), inside the friction cone, must surround the line of
// action of `load` applied at at / load. The shares go to `out`.
bool chain_support(const StabilityModel& m, const StabilityChain& ch, int k, const Vec3& down, double load, const Vec3& at,
                   std::vector<StabilityChain::Share>& out) {
  Vec3 w = -down, ax = w.unitOrthogonal(), ay = w.cross(ax);
  double mu = m.settings.friction * std::cos(M_PI / m.settings.pyramid_facets);
  double cos_cone = 1 / std::sqrt(1 + mu * mu);
  std::vector<Eigen::Vector2d> pts;
  std::vector<const ContactPoint*> cps;
  for (int i : m.floors[k]) {
    const ContactPoint& c = m.contacts[k][static_cast<std::size_t>(i)];
    int o = c.other;
    if (!ch.in[o] || (!ch.fixed[o] && ch.rank[o] <= ch.rank[k]) || c.n.dot(w) < cos_cone) continue;
    pts.emplace_back(c.at.dot(ax), c.at.dot(ay));
    cps.push_back(&c);
  }
  Vec3 c = at / load;
  std::vector<std::pair<int, double>> wts;
  if (!convex_weights(pts, Eigen::Vector2d(c.dot(ax), c.dot(ay)), wts)) return false;
  out.clear();
  for (auto [i, beta] : wts) out.push_back({cps[static_cast<std::size_t>(i)], beta});
  return true;
}

// One part's new load and shares in a chain update.
struct ChainUpdate {
  int k;
  double load;
  Vec3 at;
  std::vector<StabilityChain::Share> shares;
};
struct ChainScratch {   // per part: the load change not yet passed on; clean between calls
  std::vector<double> dW;
  std::vector<Vec3> dP;
  std::vector<char> queued;
  explicit ChainScratch(std::size_t n) : dW(n, 0), dP(n, Vec3::Zero()), queued(n, 0) {}
};

// The update of a chain's certificate for tilt t when p is added (first in the cascade) or taken away:
// the load changes passed down in cascade order, every part whose load changes tested again. False when
// one fails the support test; `out` gets the new loads and shares (nothing is written to `ch`).
bool chain_tilt(const StabilityModel& m, const StabilityChain& ch, int p, bool adds, int t, const Vec3& down,
                ChainScratch& sc, std::vector<ChainUpdate>& out) {
  std::priority_queue<std::pair<int, int>, std::vector<std::pair<int, int>>, std::greater<>> todo;   // (rank, part)
  auto pass = [&](const std::vector<StabilityChain::Share>& sh, double load, double sign) {
    for (const auto& s : sh) {
      int r = s.c->other;
      if (ch.fixed[r]) continue;
      sc.dW[r] += sign * load * s.beta;
      sc.dP[r] += sign * load * s.beta * s.c->at;
      if (!sc.queued[r]) { sc.queued[r] = 1; todo.push({ch.rank[r], r}); }
    }
  };
  bool ok = true;
  if (adds) {
    double wp = m.mass[p] / m.total_mass;
    ChainUpdate up{p, wp, wp * m.com[p], {}};
    ok = chain_support(m, ch, p, down, up.load, up.at, up.shares);
    if (ok) pass(up.shares, up.load, 1);
    out.push_back(std::move(up));
  } else {
    pass(ch.shares[t][p], ch.load[t][p], -1);
  }
  while (!todo.empty()) {
    int q = todo.top().second;
    todo.pop();
    sc.queued[q] = 0;
    ChainUpdate u{q, ch.load[t][q] + sc.dW[q], ch.at[t][q] + sc.dP[q], {}};
    sc.dW[q] = 0;
    sc.dP[q] = Vec3::Zero();
    if (ok) ok = chain_support(m, ch, q, down, u.load, u.at, u.shares);
    if (!ok) continue;   // drain the queue: the scratch arrays must end clean
    pass(ch.shares[t][q], ch.load[t][q], -1);
    pass(u.shares, u.load, 1);
    out.push_back(std::move(u));
  }
  return ok;
}

}  // namespace

}  // namespace asmplan::constraints::detail

namespace asmplan::constraints {

using namespace detail;

bool chain_build(const StabilityModel& m, const PartSet& S, int base, StabilityChain& ch) {
  ch.valid = false;
  for (int k : S)
    if (!single_part(m, k)) return false;
  if (base < 0 || !std::binary_search(S.begin(), S.end(), base)) return false;
  Bodies B = make_bodies(m, S, base);
  int nb = static_cast<int>(B.list.size()), n = static_cast<int>(m.mass.size());
  std::vector<char> fixed = on_table(m, B);
  fixed[B.base] = 1;
  Ranking R = rank_bodies(m, B, fixed, {});
  auto downs = tilted_downs(m);
  std::array<std::vector<CascadeEntry>, 4> cache;
  for (int t = 0; t < 4; ++t)
    if (!parallel_cascade(m, B, fixed, downs[t], R, true, &cache[t])) return false;
  ch.S = S;
  ch.base = base;
  ch.in.assign(n, 0);
  ch.fixed.assign(n, 0);
  ch.rank.assign(n, 0);
  ch.min_rank = 0;
  for (int t = 0; t < 4; ++t) {
    ch.load[t].assign(n, 0);
    ch.at[t].assign(n, Vec3::Zero());
    ch.shares[t].assign(n, {});
  }
  for (int b = 0; b < nb; ++b) {
    int k = B.list[b].parts[0];
    ch.in[k] = 1;
    ch.fixed[k] = fixed[b];
    if (fixed[b]) continue;
    ch.rank[k] = R.rank[b];
    for (int t = 0; t < 4; ++t) {
      const CascadeEntry& e = cache[t][static_cast<std::size_t>(k)];
      ch.load[t][k] = e.load;
      ch.at[t][k] = e.at;
      for (auto [i, beta] : e.weights) ch.shares[t][k].push_back({B.list[b].floors[static_cast<std::size_t>(i)].c, beta});
    }
  }
  ch.valid = true;
  return true;
}

bool chain_extend(const StabilityModel& m, const PartSet& S, int base, StabilityChain& ch) {
  if (!ch.valid || base != ch.base || (S.size() != ch.S.size() + 1 && S.size() + 1 != ch.S.size())) return false;
  bool adds = S.size() > ch.S.size();
  const PartSet &big = adds ? S : ch.S, &small = adds ? ch.S : S;
  int p = -1;   // the one part of `big` that `small` lacks
  for (std::size_t i = 0, j = 0; i < big.size(); ++i) {
    if (j < small.size() && big[i] == small[j]) { ++j; continue; }
    if (p >= 0) return false;
    p = big[i];
  }
  if (p < 0 || p == base || !single_part(m, p)) return false;
  auto downs = tilted_downs(m);
  if (!adds)   // p leaves: it must carry nothing (no share of another part goes to it)
    for (int k : ch.S)
      for (int t = 0; t < 4; ++t)
        for (const auto& sh : ch.shares[t][k])
          if (sh.c->other == p) return false;
  bool table = std::abs(m.low[p] - m.low[base]) <= m.table_tol;
  if (table) {   // on the table: fixed; it carries what it may, and carried nothing if it leaves
    ch.S = S;
    ch.in[p] = ch.fixed[p] = adds ? 1 : 0;
    return true;
  }
  // An added p goes first in the cascade: it may rest on every part of the chain, and none rests on it.
  if (adds) ch.rank[p] = ch.min_rank - 1;
  ch.in[p] = adds ? 1 : 0;
  std::array<std::vector<ChainUpdate>, 4> updates;
  ChainScratch scratch(m.mass.size());
  bool ok = true;
  for (int t = 0; t < 4 && ok; ++t) ok = chain_tilt(m, ch, p, adds, t, downs[t], scratch, updates[t]);
  if (!ok) {
    ch.in[p] = adds ? 0 : 1;
    return false;
  }
  for (int t = 0; t < 4; ++t) {
    for (auto& u : updates[t]) {
      ch.load[t][u.k] = u.load;
      ch.at[t][u.k] = u.at;
      ch.shares[t][u.k] = std::move(u.shares);
    }
    if (!adds) ch.shares[t][p].clear();
  }
  if (adds) --ch.min_rank;
  ch.S = S;
  return true;
}

}  // namespace asmplan::constraints
