// Directional blocking graphs on the units of a node (paper, 3, 4.3 and 6.2): the geometric DBG G(d) from
// the blocking constraints (G(-d) read as the reverse), with the rule arcs, closedness of a moving set, and
// the extended (one-step, to infinity) check of an operation through the cached pairwise sweeps.
#include "ndbg/planner_internal.h"

#include <algorithm>

namespace asmplan::ndbg::detail {

// The parts that part i hits along d (ExtendedCheck::hits), swept once per part and direction and reused by
// the search, the fasteners and the explanations. No sweep starts after the deadline, and one that ran
// into it is not kept: then the answer is empty, and callers check timed_out_ before trusting a "free".
const std::vector<int>& Planner::hits(int i, const Vec3& d) {
  static const std::vector<int> none;
  auto key = std::make_pair(key_of(d), i);
  auto it = hits_.find(key);
  if (it != hits_.end()) return it->second;
  if (expired()) return none;
  std::vector<int> r;
  if (X_.hits) r = X_.hits(i, d);
  if (expired()) return none;
  return hits_.emplace(key, std::move(r)).first->second;
}

// Geometric DBG on the units of L along d (G(-d) is read as the reverse of G(d)).
const Digraph& Planner::geo(Local& L, const Vec3& d) {
  Key k = key_of(d);
  auto it = L.geo.find(k);
  if (it != L.geo.end()) return it->second;
  if (L.evaluated.insert(k).second) ++plan_.directions_evaluated;
  int m = static_cast<int>(L.units.size());
  Key nk = key_of(-d);
  auto rev = L.geo.find(nk);
  Digraph g(m);
  if (rev != L.geo.end()) {
    for (int u = 0; u < m; ++u)
      for (int v : rev->second[u]) g[v].push_back(u);
  } else {
    // Hard constraints first; a weak one is confirmed (a short sweep) only when its arc between the two
    // units is not there already.
    std::vector<int> weak;
    for (int c : L.cs) {
      const auto& con = P_.constraints[c];
      if (con.weak && X_.confirm) {
        weak.push_back(c);
        continue;
      }
      int arc = constraint_arc(P_, con, d, X_.confirm);
      int ua = L.unit_of[con.a], ub = L.unit_of[con.b];
      if (arc > 0) g[ua].push_back(ub);
      else if (arc < 0) g[ub].push_back(ua);
    }
    for (auto& v : g) std::sort(v.begin(), v.end());
    for (int c : weak) {
      const auto& con = P_.constraints[c];
      double sd = con.n.dot(d);
      if (std::fabs(sd) <= P_.eps) continue;
      int from = L.unit_of[sd < 0 ? con.a : con.b], to = L.unit_of[sd < 0 ? con.b : con.a];
      auto& adj = g[from];
      auto at = std::lower_bound(adj.begin(), adj.end(), to);
      if (at != adj.end() && *at == to) continue;   // already blocked by a hard (or confirmed) constraint
      if (constraint_arc(P_, con, d, X_.confirm) != 0) adj.insert(at, to);
    }
  }
  std::size_t size = g.size() * sizeof(std::vector<int>);   // bytes held, with the allocator's overhead
  for (auto& v : g) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    v.shrink_to_fit();   // many constraints give few arcs between units
    if (v.capacity()) size += v.capacity() * sizeof(int) + 16;
  }
  // Bounded memory (a node of 500 units along 20000 directions would hold gigabytes): past the budget
  // the cache starts over; a DBG is rebuilt when needed again. Callers copy or use the result at once.
  const std::size_t kGeoBudget = std::size_t(48) << 20;   // bytes
  if (L.geo_size + size > kGeoBudget) {
    L.geo.clear();
    L.geo_size = 0;
  }
  L.geo_size += size;
  return L.geo.emplace(k, std::move(g)).first->second;
}

// G(d) with the rule arcs (precedence, base part).
Digraph Planner::full(Local& L, const Vec3& d) {
  Digraph g = geo(L, d);
  for (std::size_t u = 0; u < g.size(); ++u) g[u].insert(g[u].end(), L.rule[u].begin(), L.rule[u].end());
  return g;
}

// No arc of g leaves M.
bool Planner::closed(const Digraph& g, const std::vector<int>& M) const {
  std::vector<char> in(g.size(), 0);
  for (int u : M) in[u] = 1;
  for (int u : M)
    for (int v : g[u])
      if (!in[v]) return false;
  return true;
}

// Extended check of the operation (d, M) within L: every part moving (with the fasteners that travel with
// it) against every part that stays. Returns the blocking pairs (empty: feasible).
std::vector<std::pair<int, int>> Planner::extended(Local& L, const Vec3& d, const std::vector<int>& M, bool all) {
  std::vector<char> moving(n_, 0), staying(n_, 0);
  for (int u : M)
    for (int k : L.units[u]) moving[k] = 1;
  for (int k : L.P)
    if (!moving[k]) staying[k] = 1;
  for (int f : L.F) {
    int side = side_of(L, f, moving);
    if (side == 1) moving[f] = 1;
    else if (side == 0) staying[f] = 1;
  }
  std::vector<std::pair<int, int>> bad;
  for (int i : L.S) {
    if (!moving[i]) continue;
    for (int j : hits(i, d))
      if (staying[j]) {
        bad.push_back({i, j});
        if (!all) return bad;
      }
  }
  return bad;
}

// The extended closure of M along d: M plus every unit that a moving part hits, plus G(d) arcs.
std::vector<int> Planner::extended_closure(Local& L, const Vec3& d, const std::vector<int>& M) {
  Digraph g = full(L, d);
  std::vector<char> in(L.units.size(), 0);
  std::vector<int> todo;
  for (int u : M) {
    in[u] = 1;
    todo.push_back(u);
  }
  while (!todo.empty()) {
    int u = todo.back();
    todo.pop_back();
    auto push = [&](int v) {
      if (v >= 0 && !in[v]) {
        in[v] = 1;
        todo.push_back(v);
      }
    };
    for (int v : g[u]) push(v);
    for (int k : L.units[u])
      for (int j : hits(k, d)) push(L.unit_of[j]);
  }
  std::vector<int> out;
  for (int u = 0; u < static_cast<int>(L.units.size()); ++u)
    if (in[u]) out.push_back(u);
  return out;
}

}  // namespace asmplan::ndbg::detail
