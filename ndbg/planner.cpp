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
  ordinary_.assign(n_, 0);
  for (std::size_t k = 0; k < h.fasteners.size(); ++k)
    if (h.fasteners[k].part >= 0 && h.fasteners[k].part < n_) fast_[h.fasteners[k].part] = static_cast<int>(k);
  early_.assign(n_, 0);
}

Plan Planner::run() {
  PartSet all(n_);
  for (int k = 0; k < n_; ++k) all[k] = k;
  plan_.strategy = S_.strategy;
  if (n_ == 0) {
    plan_.status = "complete";
    return plan_;
  }
  next_report_ = Clock::now();
  plan_.tree = solve(all);
  check_status();
  search_andor();   // the first plan is the incumbent of the AND/OR search (andor.cpp)
  for (const auto& s : limit_order_) {
    const auto& [times, detail] = limits_[s];
    plan_.limits.push_back({s, detail + (times > 1 ? " (and " + std::to_string(times - 1) + " more times)" : "")});
  }
  if (X_.sweeps) plan_.sweeps = X_.sweeps();
  return plan_;
}

// The status model: "infeasible" when some subassembly was proven locked, else "partial" when a budget or
// the time limit left one unsplit, else "complete", and "complete" only when every part is in a step.
void Planner::check_status() {
  plan_.status = infeasible_ ? "infeasible" : stopped_ ? "partial" : "complete";
  if (plan_.status != "complete" || n_ <= 1) return;
  std::set<std::string> covered;
  for (const auto& st : plan_.steps) {
    covered.insert(st.moving.begin(), st.moving.end());
    covered.insert(st.base.begin(), st.base.end());
  }
  std::vector<std::string> missing;
  for (const auto& name : P_.names)
    if (!covered.count(name)) missing.push_back(name);
  if (missing.empty()) return;
  // One joined unit holding every part (interferences that no insertion explains, policy "join"): the
  // product is one part, complete without a step (issue 22); plan.json's `locked` says why it is joined.
  if (plan_.steps.empty() && std::all_of(P_.unit.begin(), P_.unit.end(), [&](int u) { return u == P_.unit.front(); })) {
    plan_.warnings.push_back("the product is one rigid unit (its parts are joined by interferences that no insertion "
                             "explains, see `locked`): one part, nothing to assemble");
    return;
  }
  plan_.status = "infeasible";
  plan_.locked.push_back({missing, join_names(missing) + (missing.size() == 1 ? " is" : " are") +
                                       " in no assembly step (the product is one rigid unit: nothing is "
                                       "assembled), so the plan cannot be complete"});
}

bool Planner::expired() {
  if (timed_out_) return true;
  if (S_.stop && S_.stop()) return timed_out_ = true;
  if (S_.deadline == Clock::time_point::max() && search_deadline_ == Clock::time_point::max()) return false;
  auto now = Clock::now();   // search_deadline_: the AND/OR search's budget (andor.cpp), which resets the flag
  if (now < S_.deadline && now < search_deadline_) return false;
  timed_out_ = true;
  return true;
}

std::string Planner::time_limit_text() const { return "time limit of " + fmt("%g", S_.time_limit) + " s"; }

// Limits are gathered per search: the first detail, and how many more nodes reached the same budget.
void Planner::note_limit(const std::string& search, const std::string& detail) {
  auto it = limits_.find(search);
  if (it == limits_.end()) {
    limits_.emplace(search, std::make_pair(1, detail));
    limit_order_.push_back(search);
  } else {
    ++it->second.first;
  }
}

void Planner::report(const Search* s) {
  if (!S_.progress) return;
  auto now = Clock::now();
  if (now < next_report_) return;
  next_report_ = now + std::chrono::milliseconds(250);
  std::string what = "planning: node of " + std::to_string(node_size_) + " parts";
  if (s) what += ", " + std::to_string(s->evaluated) + " directions, " + std::to_string(s->checks) + " extended checks";
  S_.progress(what + "; parts placed", placed_, n_);
}

// The deadline has passed before S was split: S is a leaf listed in `locked`, and the plan is partial.
Decision Planner::timeout_leaf(const PartSet& S, const std::string& doing) {
  stopped_ = true;
  std::string why = time_limit_text() + " reached " + doing;
  note_limit("time limit", why + " {" + join_names(names(S)) + "}");
  plan_.locked.push_back({names(S), why});
  placed_ += static_cast<long>(S.size());
  TreeNode leaf;
  leaf.parts = names(S);
  return leaf_decision(std::move(leaf));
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
  remember(S, dec);
  if (!dec.split) return std::move(dec.leaf);
  const PartSet &B = dec.B, &M = dec.M, &here = dec.here;
  Candidate best;
  best.d = dec.d;
  TreeNode nb, nm;   // the side whose steps come first (the linearisation chosen by andor.cpp)
  if (dec.moving_first) nm = solve(M);
  nb = solve(B);
  if (!dec.moving_first) nm = solve(M);
  Step st;
  st.index = static_cast<int>(plan_.steps.size()) + 1;
  st.moving = names(M);
  st.base = names(B);
  st.insert_direction = tidy_direction(-best.d);
  st.motion = dec.motion;
  st.path = dec.path;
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
  placed_ += static_cast<long>(L.P.size());
  return leaf_decision(add_fasteners(leaf, L.P, L.F));
}

Decision Planner::decide(const PartSet& S) {
  node_size_ = static_cast<int>(S.size());
  report(nullptr);
  if (const Decision* r = replayed(S)) return *r;   // the plan chosen by the AND/OR search (andor.cpp)
  if (S.size() > 1 && expired()) return timeout_leaf(S, "before this subassembly was split");
  // When binding the fastened parts of fasteners that could go in early leaves S unsplittable, those
  // fasteners go in early instead ("right after their parts meet" is a preference) and S is tried again.
  // As a last resort the fasteners of S are planned as ordinary parts (issue 10: a fastener never makes
  // a feasible product infeasible); only then may S be reported locked.
  for (int pass = 0;; ++pass) {
    Local L = build(S, pass > 0);
    bool early_retry = pass == 0 && !L.early_bound.empty();
    bool retry = early_retry || headless_fasteners(L);
    bool bound_leaf = L.units.size() <= 1 && L.P.size() > 1 && !L.bind_reasons.empty();
    if (bound_leaf && retry) {
      if (!early_retry) plan_fasteners_as_parts(L);
      continue;   // the next pass has fewer fasteners (or uses early placement): the loop ends
    }
    if (L.units.size() > 1 && expired())
      return timeout_leaf(S, "while its constraints were evaluated, before it was split");
    Decision dec;
    if (decide_node(L, retry && L.units.size() > 1, dec)) return dec;
    if (!early_retry) plan_fasteners_as_parts(L);
  }
}

// The last resort for the fasteners of a node that cannot be split with them as fastener steps: from here
// down they are ordinary parts, partitioned with their contacts like any other; a warning says why.
// Only headless fasteners (nuts, washers, pins: FastenerSpec::early) qualify: a driven screw or bolt whose
// tool cannot reach it is a real lock (it cannot be tightened), and is reported as such.
bool Planner::headless_fasteners(const Local& L) const {
  for (int f : L.F)
    if (H_.fasteners[fast_[f]].early) return true;
  return false;
}

void Planner::plan_fasteners_as_parts(const Local& L) {
  std::vector<std::string> fs;
  for (int f : L.F) {
    if (!H_.fasteners[fast_[f]].early) continue;
    ordinary_[f] = 1;
    fs.push_back(P_.names[f]);
  }
  std::string w = "fastener" + std::string(fs.size() > 1 ? "s " : " ") + join_names(fs) +
                  " planned as ordinary parts: {" + join_names(names(L.S), 8) +
                  "} cannot be taken apart with them placed as fastener steps" +
                  (L.bind_reasons.empty() ? std::string() : " (" + L.bind_reasons.front() + ")");
  plan_.warnings.push_back(w);
  if (S_.verbose >= 1) std::fprintf(stderr, "asmplan-plan: warning: %s\n", w.c_str());
}

// The search of one node; false (nothing recorded) when it fails and `retry` asks for another pass.
bool Planner::decide_node(Local& L, bool retry, Decision& dec) {
  int m = static_cast<int>(L.units.size());
  if (m <= 1) {
    dec = unsplit_leaf(L);
    return true;
  }
  if (L.ncomp > 1 && H_.connected && !H_.disconnected_said && !warned_disconnected_ && L.S.size() == static_cast<std::size_t>(n_)) {
    warned_disconnected_ = true;
    std::string w = "the product is not connected in its contact graph (" + std::to_string(L.ncomp) +
                    " pieces); its pieces are planned separately and then brought together";
    plan_.warnings.push_back(w);
    if (S_.verbose >= 1) std::fprintf(stderr, "asmplan-plan: warning: %s\n", w.c_str());
  }
  Search s;
  start_search(L, s);
  if (retry) {   // a tentative pass (another follows if it fails): an eighth of the budgets
    s.direction_budget = std::max(64, s.direction_budget / 8);
    s.confirm_budget = std::max(64L, S_.max_confirms / 8);
  }
  Candidate best;
  bool found = best_first(s, best);
  if (found) prefer_stable(s, best);   // andor.cpp
  if (!found && retry && !timed_out_) return false;   // tried again with the early fasteners
  if (!found && !timed_out_ && X_.motion.collisions) found = motion_search(s, best);   // issue 12
  std::string at = " at a node of " + std::to_string(L.S.size()) + " parts {" + join_names(names(L.S), 6) + "}";
  if (s.directions_cut)
    note_limit("candidate directions", "built the DBGs of " + std::to_string(s.evaluated) + " of " +
                                           std::to_string(s.dirs.size() + s.cell_dirs.size()) + " candidate directions" + at);
  if (s.confirms_cut)
    note_limit("weak-constraint confirmations", "made " + std::to_string(confirms_ - s.confirms0) +
                                                    " short sweeps after " + std::to_string(s.evaluated) + " DBGs" + at);
  if (s.checks_cut) note_limit("extended checks", "made " + std::to_string(s.checks) + " extended checks" + at);
  if (s.subassemblies_cut)
    note_limit("subassembly splits", "queued " + std::to_string(s.subassemblies) + " candidate subassemblies" + at);
  dec = found ? accept(L, best) : locked_leaf(s);
  return true;
}

// A node's best-first search, ready to run (decide_node; andor.cpp enumerates with the same candidates and
// budgets).
void Planner::start_search(Local& L, Search& s) {
  s.confirm_budget = S_.max_confirms;
  s.L = &L;
  s.m = static_cast<int>(L.units.size());
  // Directions come in two tiers: first the few with a preferred score term (the principal axes, the up
  // axis, the directions already used, the extra ones), and the whole arrangement of the node's
  // constraints (candidate_directions, O(clusters^2)) only when those run out (more_directions).
  for (const Vec3& d : preferred_directions())
    if (allowed(d) && s.seen_dirs.insert(key_of(d)).second) s.dirs.push_back(d);
  s.multi = S_.strategy == "balanced";
  // Directions are evaluated lazily, best first: a candidate is taken from the queue only when no
  // direction still unevaluated could give a better one (the score's direction terms are known upfront).
  std::stable_sort(s.dirs.begin(), s.dirs.end(),
                   [&](const Vec3& a, const Vec3& b) { return dir_terms(s, a) < dir_terms(s, b); });
  s.cells_left = S_.max_cell_vertices;
  long per_dbg = std::max<long>(1, static_cast<long>(L.cs.size()));
  s.confirms0 = confirms_;
  s.direction_budget = static_cast<int>(std::min<long>(S_.max_directions, std::max<long>(64, S_.max_dbg_work / per_dbg)));
}

std::string Planner::search_state(const Search& s) const {
  return std::to_string(s.evaluated) + " of " + std::to_string(s.dirs.size() + s.cell_dirs.size()) + " candidate directions evaluated, " +
         std::to_string(s.checks) + " extended checks, " + std::to_string(s.subassemblies) + " candidate subassemblies";
}

// ---------------------------------------------------------------- the candidate search of one node
std::vector<long> Planner::dir_terms(const Search& s, const Vec3& d) const {
  std::vector<long> t = score(*s.L, d, {}, 0);
  return S_.strategy == "balanced" ? std::vector<long>{0, t[1], t[2], t[3], t[4], 0}
                                   : std::vector<long>{0, 0, t[2], t[3], t[4], t[5], 1};
}

// Candidates are queued raw (cheap) and pass the connectivity rule when they come up.
// Subassembly candidates (several units) count against max_subassemblies.
void Planner::push(Search& s, const Vec3& d, const std::vector<int>& M) {
  if (M.empty() || static_cast<int>(M.size()) >= s.m || !linear_ok(*s.L, M)) return;
  if (M.size() > 1 && s.subassemblies >= S_.max_subassemblies) {
    s.subassemblies_cut = true;
    return;
  }
  if (!s.tried.insert({key_of(d), M}).second) return;
  if (M.size() > 1) ++s.subassemblies;
  s.queue.push({score(*s.L, d, M, s.seq++), d, M, false});
}

// The candidate operations along d: sink components (single units, or any with `multi`), closures of
// the other components with `multi`, and with `balanced` the closed prefix nearest to half of S.
void Planner::add_direction(Search& s, const Vec3& d, bool multi) {
  Local& L = *s.L;
  int m = s.m;
  if (!multi && S_.strategy != "balanced") {   // single units only: no need for the whole of G(d)
    add_single_units(s, d);
    return;
  }
  if (hard_connected(L, d)) return;   // G(d) is one strong component: no candidate, no weak sweep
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

// The single-unit candidates along d: the units that are sinks of G(d) with the rule arcs. A sink unit of
// G(d) is a sink of its hard part, and a hard sink is one of G(d) unless a confirmed weak arc leaves it:
// only those weak contacts are swept (most directions of a node never need the rest). In unit order,
// which is deterministic; the DBG counts as evaluated.
void Planner::add_single_units(Search& s, const Vec3& d) {
  Local& L = *s.L;
  if (L.evaluated.insert(key_of(d)).second) ++plan_.directions_evaluated;
  const Digraph& h = hard(L, d);
  for (int u = 0; u < s.m; ++u) {
    if (!h[u].empty() || !L.rule[u].empty()) continue;
    if (weak_arc_leaves(L, d, {u})) continue;
    push(s, d, {u});
  }
}

// Directions remain to be evaluated, within the node's budget.
// The first tier of a node's directions: those whose direction terms in the score can be 0.
std::vector<Vec3> Planner::preferred_directions() const {
  std::vector<Vec3> out;
  for (const Vec3& a : P_.axes) {
    out.push_back(a.normalized());
    out.push_back(-a.normalized());
  }
  out.push_back(P_.up.normalized());
  out.push_back(-P_.up.normalized());
  for (const Vec3& u : used_) out.push_back(u);
  if (last_.norm() > 0.5) out.push_back(last_);
  for (const Vec3& e : P_.extra_directions)
    if (e.norm() > 1e-12) out.push_back(e.normalized());
  return out;
}

bool Planner::more_directions(Search& s) {
  if (s.next_dir >= s.dirs.size() && !s.expanded) {   // the second tier: the node's whole arrangement
    s.expanded = true;
    std::size_t from = s.dirs.size();
    for (const Vec3& d : candidate_directions(P_, s.L->cs))
      if (allowed(d) && s.seen_dirs.insert(key_of(d)).second) s.dirs.push_back(d);
    std::stable_sort(s.dirs.begin() + static_cast<long>(from), s.dirs.end(),
                     [&](const Vec3& a, const Vec3& b) { return dir_terms(s, a) < dir_terms(s, b); });
  }
  if (s.next_dir >= s.dirs.size()) return false;
  if (s.evaluated >= s.direction_budget) {
    s.directions_cut = true;
    return false;
  }
  if (confirms_ - s.confirms0 >= s.confirm_budget) {
    s.confirms_cut = true;
    return false;
  }
  return true;
}

// The best-first loop: takes candidates in score order, evaluating directions lazily, until one passes the
// connectivity rule and the extended check (true, `best`) or nothing is left (false).
bool Planner::best_first(Search& s, Candidate& best) {
  Local& L = *s.L;
  auto can_evaluate = [&] {   // as more_directions, without recording a cut: the search may not need more
    return s.next_dir < s.dirs.size() && s.evaluated < s.direction_budget && confirms_ - s.confirms0 < s.confirm_budget;
  };
  auto beats_rest = [&](const Candidate& c) {
    if (!can_evaluate()) return true;
    std::vector<long> prefix(c.score.begin(), c.score.end() - 1);
    return prefix <= dir_terms(s, s.dirs[s.next_dir]);
  };
  auto open_multi = [&] {   // the directions evaluated so far again, now with their subassemblies
    s.multi = true;
    for (std::size_t k = 0; k < s.next_dir; ++k) {
      if (confirms_ - s.confirms0 >= s.confirm_budget) {   // whole DBGs confirm every weak contact
        s.confirms_cut = true;
        s.next_dir = k;
        break;
      }
      if (expired()) return;
      add_direction(s, s.dirs[k], true);
    }
  };
  while (true) {
    if (expired()) return false;
    report(&s);
    while ((s.queue.empty() || !beats_rest(s.queue.top())) && more_directions(s)) {
      ++s.evaluated;
      add_direction(s, s.dirs[s.next_dir++], s.multi);
      if (expired()) return false;
      report(&s);
    }
    if (s.queue.empty()) {
      if (!s.multi && !H_.linear_only) {   // linear: fall back to subassemblies
        open_multi();
        if (!s.queue.empty() || more_directions(s)) continue;
      }
      return false;
    }
    if (s.checks >= S_.max_checks) {
      s.checks_cut = true;
      return false;
    }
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
      if (timed_out_) return false;   // the sweeps stopped at the deadline: "free" is not proven
      best = c;
      return true;
    }
    if (X_.motion.collisions) s.rejected.push_back(c);   // motion candidates start from these (issue 12)
    // Rejected: the extended closure along d, and directions inside the cells around d.
    auto M2 = extended_closure(L, c.d, c.moving);
    if (static_cast<int>(M2.size()) < s.m) push(s, c.d, M2);
    if (s.cells_left > 0 && !is_axis(c.d) && s.celled.insert(key_of(c.d)).second) {
      --s.cells_left;
      for (const Vec3& e : cell_directions(P_, L.cs, c.d)) {
        if (!allowed(e)) continue;
        if (s.evaluated >= s.direction_budget || confirms_ - s.confirms0 >= s.confirm_budget) {
          (s.evaluated >= s.direction_budget ? s.directions_cut : s.confirms_cut) = true;
          break;
        }
        ++s.evaluated;
        s.cell_dirs.push_back(e);
        add_direction(s, e, s.multi);
      }
    }
  }
}

// No operation splits the node: it becomes a leaf listed in `locked` with the reason. Proven locked when
// the search ran to its end; when a budget or the deadline stopped it, the plan is partial instead.
Decision Planner::locked_leaf(Search& s) {
  Local& L = *s.L;
  bool timed = timed_out_;
  bool cut = !s.proven && (timed || s.directions_cut || s.checks_cut || s.subassemblies_cut || s.confirms_cut || s.motions_cut);
  (cut ? stopped_ : infeasible_) = true;
  std::vector<Vec3> all_dirs = s.dirs;
  all_dirs.insert(all_dirs.end(), s.cell_dirs.begin(), s.cell_dirs.end());
  std::string why;
  if (timed && cut) {
    why = time_limit_text() + " reached while searching a split of this subassembly (" + search_state(s) + ")";
    note_limit("time limit", why + " {" + join_names(names(L.S), 6) + "}");
  } else if (cut) {
    std::vector<std::string> which;
    if (s.directions_cut) which.push_back("candidate directions (" + std::to_string(s.direction_budget) + ")");
    if (s.checks_cut) which.push_back("extended checks (" + std::to_string(S_.max_checks) + ")");
    if (s.subassemblies_cut) which.push_back("subassembly splits (" + std::to_string(S_.max_subassemblies) + ")");
    if (s.confirms_cut) which.push_back("weak-constraint confirmations (" + std::to_string(s.confirm_budget) + ")");
    if (s.motions_cut) which.push_back("motion checks and path queries (docs/motions.md)");
    why = "the search stopped at its budget of " + join_names(which) + " without a split (" + search_state(s) + ")";
  }
  std::string expl = lock_reason(L, all_dirs);
  if (!expl.empty()) why += (why.empty() ? "" : "; ") + expl;
  if (!s.motion_proof.empty()) why += (why.empty() ? "" : "; ") + s.motion_proof;
  plan_.locked.push_back({names(L.S), why});
  placed_ += static_cast<long>(L.S.size());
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
  dec.motion = best.motion;
  dec.path = best.path;
  return dec;
}

}  // namespace detail

Plan plan_assembly(const Problem& p, const Hooks& hooks, const ExtendedCheck& check, const PlanSettings& s) {
  detail::Planner planner(p, hooks, check, s);
  return planner.run();
}

}  // namespace asmplan::ndbg
