// Assembly by disassembly over the NDBG (paper, 2, 6.2 and 8): a subassembly S is split into a base and a
// moving set M that is closed under the arcs of G(d) for a candidate direction d and that passes the
// extended (one-step, to infinity) check along d; both halves are split again, giving a binary assembly tree
// whose post-order is the linear sequence of operations. Constraints (hooks.h) only add arcs or remove
// directions, so the search never backtracks. The choice rules are documented in docs/plan-json.md.
#include "ndbg/planner_internal.h"
#include "core/io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace asmplan::ndbg {
namespace detail {

Vec3 tidy_direction(Vec3 d) {
  for (int k = 0; k < 3; ++k) {
    Vec3 a = Vec3::Unit(k);
    if ((d - a).norm() < 1e-6) return a;
    if ((d + a).norm() < 1e-6) return -a + Vec3::Zero();
  }
  return d + Vec3::Zero();
}

std::string join_names(const std::vector<std::string>& names, std::size_t cap) {
  std::string s;
  for (std::size_t k = 0; k < names.size() && k < cap; ++k) s += (k ? ", " : "") + names[k];
  if (names.size() > cap) s += ", ... (" + std::to_string(names.size()) + " in all)";
  return s;
}

std::string point_name(const Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g)", p.x(), p.y(), p.z());
  return buf;
}

Planner::Planner(const Problem& p, const Hooks& h, const ExtendedCheck& x, const PlanSettings& s)
    : P_(p), H_(h), X_(x), S_(s), n_(p.size()) {
  fast_.assign(n_, -1);
  for (std::size_t k = 0; k < h.fasteners.size(); ++k)
    if (h.fasteners[k].part >= 0 && h.fasteners[k].part < n_) fast_[h.fasteners[k].part] = static_cast<int>(k);
}

Plan Planner::run() {
  PartSet all(n_);
  for (int k = 0; k < n_; ++k) all[k] = k;
  plan_.strategy = S_.strategy;
  if (n_ == 0) {
    plan_.status = "complete";
    return plan_;
  }
  plan_.tree = solve(all);
  if (!infeasible_) plan_.status = "complete";
  else plan_.status = "infeasible";
  if (X_.sweeps) plan_.sweeps = X_.sweeps();
  return plan_;
}

std::vector<std::string> Planner::names(const PartSet& s) const {
  std::vector<std::string> out;
  for (int k : s) out.push_back(P_.names[k]);
  return out;
}

bool Planner::is_axis(const Vec3& d) const {
  for (const auto& a : P_.axes)
    if (std::fabs(std::fabs(a.dot(d)) - 1) < 1e-9) return true;
  return false;
}

std::vector<long> Planner::score(const Local& L, const Vec3& d, const std::vector<int>& M, long seq) const {
  // The largest part of S (by volume; the first on ties) is the implicit base: it stays when it can.
  long heavy = 0;
  for (int u : M)
    for (int k : L.units[u])
      if (k == L.heaviest) heavy = 1;
  long up = d.dot(P_.up) > 1 - 1e-9 ? 0 : 1;
  long used = 1;
  for (const auto& u : used_)
    if (u.dot(d) > 1 - 1e-9) used = 0;
  long same = last_.dot(d) > 1 - 1e-9 ? 0 : 1;
  long axis = is_axis(d) ? 0 : 1;
  long size = static_cast<long>(part_count(L, M));
  long rest = static_cast<long>(L.P.size()) - size;
  if (S_.strategy == "balanced") return {heavy, up, used, same, axis, std::labs(size - rest), seq};
  long multi = M.size() > 1 ? 1 : 0;
  return {heavy, multi, up, used, same, axis, size, seq};
}

// ---------------------------------------------------------------- the recursion
TreeNode Planner::solve(const PartSet& S) {
  TreeNode node = solve_node(S);
  for (const auto& r : H_.required) {
    PartSet rp = r.parts;
    std::sort(rp.begin(), rp.end());
    if (rp == S) node.label = r.name;
  }
  return node;
}

TreeNode Planner::solve_node(const PartSet& S) {
  // The node's local view and candidate queue are gone before recursing (the depth reaches |S|).
  Decision dec = decide(S);
  if (!dec.split) return std::move(dec.leaf);
  const PartSet &B = dec.B, &M = dec.M, &here = dec.here;
  Candidate best;
  best.d = dec.d;
  TreeNode nb = solve(B);
  TreeNode nm = solve(M);
  Step st;
  st.index = static_cast<int>(plan_.steps.size()) + 1;
  st.moving = names(M);
  st.base = names(B);
  st.insert_direction = tidy_direction(-best.d);
  for (const auto& tu : H_.tool_uses) {   // a declared tool is used by the operation that first joins its targets
    auto in = [&](const PartSet& X) { return std::includes(X.begin(), X.end(), tu.targets.begin(), tu.targets.end()); };
    PartSet all = B;
    all.insert(all.end(), M.begin(), M.end());
    std::sort(all.begin(), all.end());
    if (!tu.targets.empty() && in(all) && !in(B) && !in(M)) st.tools.push_back(tu.tool);
  }
  plan_.steps.push_back(st);
  if (S_.verbose == 1 && st.index % 100 == 0) std::fprintf(stderr, "asmplan-plan: %d steps\n", st.index);
  if (S_.verbose >= 2)
    std::fprintf(stderr, "asmplan-plan: step %d: {%s} along %s\n", st.index, join_names(st.moving).c_str(),
                 direction_name(st.insert_direction).c_str());
  TreeNode node;
  PartSet cur;
  std::merge(B.begin(), B.end(), M.begin(), M.end(), std::back_inserter(cur));
  node.parts = names(cur);
  node.step = st.index;
  node.children.reserve(2);   // moved in, not through an initializer list (that deep-copies the subtrees)
  node.children.push_back(std::move(nb));
  node.children.push_back(std::move(nm));
  return add_fasteners(std::move(node), cur, here);
}

Decision Planner::leaf_decision(TreeNode leaf) {
  Decision dec;
  dec.leaf = std::move(leaf);
  return dec;
}

// A node of one unit: a leaf; a unit of several parts is listed in `locked` (joined, or bound by rules).
Decision Planner::unsplit_leaf(const Local& L) {
  TreeNode leaf;
  leaf.parts = names(L.P);
  if (L.P.size() > 1) {
    bool joined_only = L.bind_reasons.empty();
    std::string why;
    if (joined_only) {
      std::set<std::string> rs;
      for (int k : L.P)
        if (!P_.unit_reason[k].empty()) rs.insert(P_.unit_reason[k]);
      for (const auto& r : rs) why += (why.empty() ? "" : "; ") + r;
      plan_.locked.push_back({leaf.parts, "joined (interference policy \"join\"), planned as one rigid unit: " + why});
    } else {
      infeasible_ = true;
      for (const auto& r : L.bind_reasons) why += (why.empty() ? "" : "; ") + r;
      plan_.locked.push_back({leaf.parts, "bound together by constraints and cannot be split: " + why});
    }
  }
  return leaf_decision(add_fasteners(leaf, L.P, L.F));
}

Decision Planner::decide(const PartSet& S) {
  Local L = build(S);
  int m = static_cast<int>(L.units.size());
  if (m <= 1) return unsplit_leaf(L);
  if (L.ncomp > 1 && H_.connected && !warned_disconnected_ && L.S.size() == static_cast<std::size_t>(n_)) {
    warned_disconnected_ = true;
    std::string w = "the product is not connected in its contact graph (" + std::to_string(L.ncomp) +
                    " pieces); its pieces are planned separately and then brought together";
    plan_.warnings.push_back(w);
    if (S_.verbose >= 1) std::fprintf(stderr, "asmplan-plan: warning: %s\n", w.c_str());
  }
  Search s;
  s.L = &L;
  s.m = m;
  for (const Vec3& d : candidate_directions(P_, L.cs))
    if (allowed(d)) s.dirs.push_back(d);
  s.multi = S_.strategy == "balanced";
  // Directions are evaluated lazily, best first: a candidate is taken from the queue only when no
  // direction still unevaluated could give a better one (the score's direction terms are known upfront).
  std::stable_sort(s.dirs.begin(), s.dirs.end(),
                   [&](const Vec3& a, const Vec3& b) { return dir_terms(s, a) < dir_terms(s, b); });
  s.cells_left = S_.max_cell_vertices;
  Candidate best;
  if (!best_first(s, best)) return locked_leaf(s);
  return accept(L, best);
}

// ---------------------------------------------------------------- the candidate search of one node
std::vector<long> Planner::dir_terms(const Search& s, const Vec3& d) const {
  std::vector<long> t = score(*s.L, d, {}, 0);
  return S_.strategy == "balanced" ? std::vector<long>{0, t[1], t[2], t[3], t[4], 0}
                                   : std::vector<long>{0, 0, t[2], t[3], t[4], t[5], 1};
}

// Candidates are queued raw (cheap) and pass the connectivity rule when they come up.
void Planner::push(Search& s, const Vec3& d, const std::vector<int>& M) {
  if (M.empty() || static_cast<int>(M.size()) >= s.m || !linear_ok(*s.L, M)) return;
  if (!s.tried.insert({key_of(d), M}).second) return;
  s.queue.push({score(*s.L, d, M, s.seq++), d, M, false});
}

// The candidate operations along d: sink components (single units, or any with `multi`), closures of
// the other components with `multi`, and with `balanced` the closed prefix nearest to half of S.
void Planner::add_direction(Search& s, const Vec3& d, bool multi) {
  Local& L = *s.L;
  int m = s.m;
  Digraph g = full(L, d);
  int k = 0;
  auto comp = strong_components(g, &k);
  std::vector<std::vector<int>> members(k);
  for (int u = 0; u < m; ++u) members[comp[u]].push_back(u);
  for (int c = 0; c < k; ++c) {
    bool sink = true;
    for (int u : members[c])
      for (int v : g[u])
        if (comp[v] != c) sink = false;
    if (sink && (members[c].size() == 1 || multi)) push(s, d, members[c]);
    else if (multi) push(s, d, closure(g, members[c]));
  }
  // balanced: components are numbered in reverse topological order, so every prefix {0..j} is closed
  // under the arcs; the prefix nearest to half of S is a balanced candidate.
  if (S_.strategy == "balanced" && k > 1) {
    long total = static_cast<long>(L.P.size()), size = 0, best_gap = total + 1;
    int best_j = -1;
    for (int c = 0; c + 1 < k; ++c) {
      size += static_cast<long>(part_count(L, members[c]));
      if (std::labs(2 * size - total) < best_gap) {
        best_gap = std::labs(2 * size - total);
        best_j = c;
      }
    }
    if (best_j >= 0) {
      std::vector<int> prefix;
      for (int c = 0; c <= best_j; ++c) prefix.insert(prefix.end(), members[c].begin(), members[c].end());
      std::sort(prefix.begin(), prefix.end());
      push(s, d, prefix);
    }
  }
}

namespace {
const int kMaxChecks = 400;
}

// The best-first loop: takes candidates in score order, evaluating directions lazily, until one passes the
// connectivity rule and the extended check (true, `best`) or nothing is left (false).
bool Planner::best_first(Search& s, Candidate& best) {
  Local& L = *s.L;
  auto beats_rest = [&](const Candidate& c) {
    if (s.next_dir >= s.dirs.size()) return true;
    std::vector<long> prefix(c.score.begin(), c.score.end() - 1);
    return prefix <= dir_terms(s, s.dirs[s.next_dir]);
  };
  auto open_multi = [&] {
    s.multi = true;
    for (std::size_t k = 0; k < s.next_dir; ++k) add_direction(s, s.dirs[k], true);
  };
  while (true) {
    while (s.next_dir < s.dirs.size() && (s.queue.empty() || !beats_rest(s.queue.top())))
      add_direction(s, s.dirs[s.next_dir++], s.multi);
    if (s.queue.empty()) {
      if (!s.multi && !H_.linear_only) {   // linear: fall back to subassemblies
        open_multi();
        if (!s.queue.empty() || s.next_dir < s.dirs.size()) continue;
      }
      return false;
    }
    if (s.checks >= kMaxChecks) return false;
    Candidate c = s.queue.top();
    s.queue.pop();
    // linear: before settling for moving the largest part or a subassembly, let the subassemblies compete.
    if (!s.multi && !H_.linear_only && (c.score[0] == 1 || c.moving.size() > 1)) {
      open_multi();
      s.queue.push(c);
      continue;
    }
    if (!c.derived) {
      auto dv = derive(L, c.d, c.moving);
      if (dv.size() == 1 && key_of(dv[0].first) == key_of(c.d) && dv[0].second == c.moving) {
        c.derived = true;
      } else {
        for (auto& [dd, MM] : dv) {
          if (!linear_ok(L, MM)) continue;
          if (!(key_of(dd) == key_of(c.d) && MM == c.moving) && !s.tried.insert({key_of(dd), MM}).second) continue;
          s.queue.push({score(L, dd, MM, s.seq++), dd, MM, true});
        }
        continue;
      }
    }
    ++s.checks;
    if (extended(L, c.d, c.moving).empty()) {
      best = c;
      return true;
    }
    // Rejected: the extended closure along d, and directions inside the cells around d.
    auto M2 = extended_closure(L, c.d, c.moving);
    if (static_cast<int>(M2.size()) < s.m) push(s, c.d, M2);
    if (s.cells_left > 0 && !is_axis(c.d) && s.celled.insert(key_of(c.d)).second) {
      --s.cells_left;
      for (const Vec3& e : cell_directions(P_, L.cs, c.d))
        if (allowed(e)) {
          s.cell_dirs.push_back(e);
          add_direction(s, e, s.multi);
        }
    }
  }
}

// No operation splits the node: it becomes a leaf listed in `locked` with the reason.
Decision Planner::locked_leaf(Search& s) {
  Local& L = *s.L;
  infeasible_ = true;
  std::vector<Vec3> all_dirs = s.dirs;
  all_dirs.insert(all_dirs.end(), s.cell_dirs.begin(), s.cell_dirs.end());
  std::string why = lock_reason(L, all_dirs);
  if (s.checks >= kMaxChecks)
    why += "; (the search stopped after " + std::to_string(kMaxChecks) + " extended checks of this subassembly)";
  plan_.locked.push_back({names(L.S), why});
  if (S_.verbose >= 1) std::fprintf(stderr, "asmplan-plan: cannot split {%s}\n", join_names(names(L.S)).c_str());
  TreeNode leaf;
  leaf.parts = names(L.S);
  return leaf_decision(std::move(leaf));
}

// Accept (best.d, best.moving): the moving side leaves along d; in assembly order it arrives along -d.
Decision Planner::accept(const Local& L, const Candidate& best) {
  std::vector<char> moving(n_, 0);
  for (int u : best.moving)
    for (int k : L.units[u]) moving[k] = 1;
  PartSet B, M, here;
  for (int k : L.P) (moving[k] ? M : B).push_back(k);
  for (int f : L.F) {
    int side = side_of(L, f, moving);
    (side == 1 ? M : side == 0 ? B : here).push_back(f);
  }
  std::sort(B.begin(), B.end());
  std::sort(M.begin(), M.end());
  bool seen = false;
  for (const auto& u : used_)
    if (u.dot(best.d) > 1 - 1e-9) seen = true;
  if (!seen) used_.push_back(best.d);
  last_ = best.d;
  Decision dec;
  dec.split = true;
  dec.B = std::move(B);
  dec.M = std::move(M);
  dec.here = std::move(here);
  dec.d = best.d;
  return dec;
}

}  // namespace detail

Plan plan_assembly(const Problem& p, const Hooks& hooks, const ExtendedCheck& check, const PlanSettings& s) {
  detail::Planner planner(p, hooks, check, s);
  return planner.run();
}

}  // namespace asmplan::ndbg
