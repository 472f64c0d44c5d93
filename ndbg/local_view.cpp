// The per-node local view of a subassembly S (paper, 6.2 and 8): its non-fastener parts grouped into units
// (joined parts, hook bindings, fasteners that cannot be placed yet), the constraints between units, the
// rule arcs (precedence, base part), the contact graph on units, and the connectivity rule (8.1) on it.
#include "ndbg/planner_internal.h"

#include <algorithm>

namespace asmplan::ndbg::detail {

// Binds `parts` (those in P) into one unit, recording why, when they are not one unit already.
void Planner::bind(Local& L, UnitSets& U, const PartSet& parts, const std::string& why) {
  std::vector<int> in;
  for (int k : parts)
    if (U.has(k)) in.push_back(k);
  bool split = false;
  for (std::size_t k = 1; k < in.size(); ++k)
    if (U.root(in[k]) != U.root(in[0])) split = true;
  if (!split) return;
  for (std::size_t k = 1; k < in.size(); ++k) U.unite(in[0], in[k]);
  L.bind_reasons.push_back(why);
}

namespace {

void sort_unique(std::vector<std::vector<int>>& adj) {
  for (auto& v : adj) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
}

// Connected components of the unit contact graph: L.comp, L.ncomp.
void label_components(Local& L) {
  int m = static_cast<int>(L.units.size());
  L.comp.assign(m, -1);
  for (int u = 0; u < m; ++u) {
    if (L.comp[u] >= 0) continue;
    std::vector<int> todo = {u};
    L.comp[u] = L.ncomp;
    while (!todo.empty()) {
      int v = todo.back();
      todo.pop_back();
      for (int w : L.conn[v])
        if (L.comp[w] < 0) {
          L.comp[w] = L.ncomp;
          todo.push_back(w);
        }
    }
    ++L.ncomp;
  }
}

}  // namespace

// The constraints whose parts a and b are both in L.P (unit_of set), ascending: through the per-part lists
// (made on first use), so that a small node does not scan every constraint of the product.
std::vector<int> Planner::constraints_within(const Local& L) {
  if (part_cs_.empty()) {
    part_cs_.assign(n_, {});
    for (std::size_t c = 0; c < P_.constraints.size(); ++c) part_cs_[P_.constraints[c].a].push_back(static_cast<int>(c));
  }
  std::vector<int> out;
  for (int k : L.P)
    for (int c : part_cs_[k])
      if (L.unit_of[P_.constraints[c].b] >= 0) out.push_back(c);
  const std::size_t all = P_.constraints.size();
  if (out.size() * 16 < all) {
    std::sort(out.begin(), out.end());
    return out;
  }
  std::vector<char> in(all, 0);   // most constraints: a scan in order instead of a sort
  for (int c : out) in[c] = 1;
  out.clear();
  for (std::size_t c = 0; c < all; ++c)
    if (in[c]) out.push_back(static_cast<int>(c));
  return out;
}

Local Planner::build(const PartSet& S, bool early) {
  Local L;
  L.S = S;
  for (int k : S) (is_fastener(k) ? L.F : L.P).push_back(k);
  L.unit_of.assign(n_, -1);
  // Union-find over P: joined units, then hook bindings, then fasteners that cannot be placed into S.
  UnitSets U(n_);
  for (int k : L.P) U.add(k);
  for (int k : L.P)
    if (U.has(P_.unit[k])) U.unite(k, P_.unit[k]);
  if (H_.bindings && L.P.size() > 1)
    for (const auto& b : H_.bindings(S)) bind(L, U, b.parts, b.reason);
  bind_unplaceable_fasteners(L, U, early);
  std::vector<int> unit_index(n_, -1);   // root part -> local unit, numbered in order of first member
  for (int k : L.P) {
    int r = U.root(k);
    if (unit_index[r] < 0) {
      unit_index[r] = static_cast<int>(L.units.size());
      L.units.emplace_back();
    }
    L.units[unit_index[r]].push_back(k);
    L.unit_of[k] = unit_index[r];
  }
  int m = static_cast<int>(L.units.size());
  for (int k : L.P)
    if (L.heaviest < 0 || vol(k) > vol(L.heaviest)) L.heaviest = k;
  for (int c : constraints_within(L)) {
    const auto& con = P_.constraints[c];
    int ua = L.unit_of[con.a], ub = L.unit_of[con.b];
    if (ua >= 0 && ub >= 0 && ua != ub) {
      L.cs.push_back(c);
      if (con.weak && X_.confirm) L.weak_cs.push_back(c);
    }
  }
  L.rule.assign(m, {});
  for (auto [a, b] : H_.precedence) {
    if (a < 0 || b < 0 || a >= n_ || b >= n_) continue;
    int ua = L.unit_of[a], ub = L.unit_of[b];
    if (ua >= 0 && ub >= 0 && ua != ub) L.rule[ua].push_back(ub);   // a moves only together with b
  }
  if (H_.base_part >= 0 && H_.base_part < n_ && L.unit_of[H_.base_part] >= 0) {
    L.base_unit = L.unit_of[H_.base_part];
    for (int u = 0; u < m; ++u)
      if (u != L.base_unit) L.rule[L.base_unit].push_back(u);
  }
  L.conn.assign(m, {});
  auto link = [&](int a, int b) {
    int ua = L.unit_of[a], ub = L.unit_of[b];
    if (ua >= 0 && ub >= 0 && ua != ub) {
      L.conn[ua].push_back(ub);
      L.conn[ub].push_back(ua);
    }
  };
  for (int a : L.P)
    for (int b : P_.contact_adj[a]) link(a, b);
  for (int f : L.F) {    // a fastener holds its fastened parts together
    const auto& fs = H_.fasteners[fast_[f]].fastens;
    for (std::size_t k = 1; k < fs.size(); ++k) link(fs[0], fs[k]);
  }
  sort_unique(L.conn);
  sort_unique(L.rule);
  label_components(L);
  return L;
}

// Connected components (in the unit contact graph) of the unit set `set`.
std::vector<std::vector<int>> Planner::components(const Local& L, const std::vector<int>& set) const {
  std::vector<char> in(L.units.size(), 0), seen(L.units.size(), 0);
  for (int u : set) in[u] = 1;
  std::vector<std::vector<int>> out;
  for (int u : set) {
    if (seen[u]) continue;
    std::vector<int> c, todo = {u};
    seen[u] = 1;
    while (!todo.empty()) {
      int v = todo.back();
      todo.pop_back();
      c.push_back(v);
      for (int w : L.conn[v])
        if (in[w] && !seen[w]) {
          seen[w] = 1;
          todo.push_back(w);
        }
    }
    std::sort(c.begin(), c.end());
    out.push_back(c);
  }
  return out;
}

std::vector<int> Planner::complement(const Local& L, const std::vector<int>& M) const {
  std::vector<char> in(L.units.size(), 0);
  for (int u : M) in[u] = 1;
  std::vector<int> out;
  for (int u = 0; u < static_cast<int>(L.units.size()); ++u)
    if (!in[u]) out.push_back(u);
  return out;
}

std::size_t Planner::part_count(const Local& L, const std::vector<int>& M) const {
  std::size_t c = 0;
  for (int u : M) c += L.units[u].size();
  return c;
}

// Turns a closed set M along d into candidates that honour the connectivity rule (paper, 8.1). In a node that
// is itself disconnected (pieces that touch nowhere: planned separately, then brought together) the rule
// holds per piece: a set of whole pieces moves as it is, and a part of one piece moves when the rest of that
// piece stays connected, so each piece is taken apart as if it were alone.
std::vector<std::pair<Vec3, std::vector<int>>> Planner::derive(Local& L, const Vec3& d, const std::vector<int>& M) {
  std::vector<std::pair<Vec3, std::vector<int>>> out;
  int m = static_cast<int>(L.units.size());
  if (M.empty() || static_cast<int>(M.size()) >= m) return out;
  if (!H_.connected) {
    out.push_back({d, M});
    return out;
  }
  std::vector<int> cnt(L.ncomp, 0), tot(L.ncomp, 0);
  for (int u = 0; u < m; ++u) ++tot[L.comp[u]];
  for (int u : M) ++cnt[L.comp[u]];
  bool whole = L.ncomp > 1;
  for (int c = 0; c < L.ncomp; ++c)
    if (cnt[c] != 0 && cnt[c] != tot[c]) whole = false;
  if (whole) {
    out.push_back({d, M});
    return out;
  }
  auto piece_without = [&](const std::vector<int>& X) {   // X's piece (X is connected) without X
    std::vector<char> in(m, 0);
    for (int u : X) in[u] = 1;
    std::vector<int> rest;
    for (int u = 0; u < m; ++u)
      if (L.comp[u] == L.comp[X[0]] && !in[u]) rest.push_back(u);
    return rest;
  };
  for (const auto& Mc : components(L, M)) {
    auto rest = piece_without(Mc);
    if (rest.empty()) continue;   // a whole piece beside parts of others: only with the sets of whole pieces
    auto rc = components(L, rest);
    if (rc.size() == 1) {
      if (closed_along(L, d, Mc)) out.push_back({d, Mc});
      continue;
    }
    // The base side falls apart: move one of its pieces C along -d instead (the piece without C stays
    // connected).
    if (!allowed(-d)) continue;
    for (const auto& C : rc) {
      if (components(L, piece_without(C)).size() != 1) continue;
      if (closed_along(L, -d, C)) out.push_back({Vec3(-d), C});
    }
  }
  return out;
}

bool Planner::linear_ok(const Local& L, const std::vector<int>& M) const {
  if (!H_.linear_only) return true;
  if (M.size() != 1) return false;
  const auto& parts = L.units[M[0]];
  for (int k : parts)
    if (P_.unit[k] != P_.unit[parts[0]]) return false;
  return true;
}

}  // namespace asmplan::ndbg::detail
