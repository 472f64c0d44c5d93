// The AND/OR graph of subassemblies and its anytime search (paper, 2 and 6.2; Homem de Mello and Sanderson):
// a node is a subassembly S, memoised by part set and expanded lazily; its OR branches are up to K feasible
// operations (B, M, d) found by the greedy search's own candidates and checks; each is an AND arc to B and M.
// The greedy descent's plan is the incumbent; a bottom-up dynamic programme over the explored graph picks
// the tree and its linearisation (which side's steps first, the order of fasteners) of least objective cost.
#include "ndbg/planner_internal.h"
#include "core/io.h"

#include <algorithm>
#include <cstdio>

namespace asmplan::ndbg::detail {

namespace {

constexpr std::size_t kSeqsPerNode = 12;   // blocks kept per subassembly, cheapest first
constexpr std::size_t kMaxDirGroups = 4;   // fastener direction groups whose every order is tried

double total(const Seq& s, const Objective& w) {
  return s.add + w.directions * __builtin_popcountll(s.dirs) + w.depth * s.depth;
}

// Block a, then block b: a reorientation where a's last direction and b's first differ, a tool change where
// a's last tool and b's first differ (a block without a tool keeps the tool in hand).
Seq cat(const Seq& a, const Seq& b, const Objective& w) {
  Seq r = a;
  r.add += b.add;
  if (a.last_dir >= 0 && b.first_dir >= 0 && a.last_dir != b.first_dir) r.add += w.reorientations;
  if (a.last_tool >= 0 && b.first_tool >= 0 && a.last_tool != b.first_tool) r.add += w.tools;
  if (r.first_dir < 0) r.first_dir = b.first_dir;
  if (b.last_dir >= 0) r.last_dir = b.last_dir;
  if (r.first_tool < 0) r.first_tool = b.first_tool;
  if (b.last_tool >= 0) r.last_tool = b.last_tool;
  r.dirs |= b.dirs;
  r.steps += b.steps;
  r.depth = std::max(a.depth, b.depth);
  return r;
}

Seq one(const StepFacts& f, const Objective& w) {
  Seq s;
  s.add = (f.held ? w.holds : 0) + (f.fragile ? w.fragile : 0);
  s.first_dir = s.last_dir = f.dir;
  s.first_tool = s.last_tool = f.tool;
  if (f.dir >= 0) s.dirs = std::uint64_t{1} << std::min(f.dir, 63);
  s.steps = 1;
  return s;
}

// An admissible lower bound on the cost of any plan of n parts (n - 1 steps at most): a term whose weight is
// not negative counts at least its minimum (one direction, depth one), one with a negative weight at most
// its maximum (every step). A first plan that meets it is optimal: nothing is searched.
double lower_bound(const Objective& w, long n) {
  double most = static_cast<double>(std::max<long>(n - 1, 0));
  auto term = [&](double weight, double least) { return weight >= 0 ? weight * least : weight * most; };
  return term(w.reorientations, 0) + term(w.directions, 1) + term(w.tools, 0) + term(w.holds, 0) +
         term(w.parallel, 0) + term(w.depth, 1) + (w.tolerance ? term(w.fragile, 0) : 0);
}

std::map<std::string, long> terms_of(const PlanCost& c, const Objective& w) {
  std::map<std::string, long> t = {{"reorientations", c.reorientations}, {"directions", c.directions}, {"tools", c.tools},
                                   {"holds", c.holds},                   {"parallel", c.parallel},     {"depth", c.depth}};
  if (w.tolerance) t["fragile"] = c.fragile;   // issue 26
  return t;
}

}  // namespace

// The first plan's decisions, by part set: the greedy operation of every subassembly it split.
void Planner::remember(const PartSet& S, const Decision& dec) {
  if (replay_ || !(S_.search_budget > 0)) return;
  Decision d;   // a split whole (its motion too), a leaf by its flag only (its tree is rebuilt)
  if (dec.split) d = dec;
  first_.emplace(S, std::move(d));
}

const Decision* Planner::replayed(const PartSet& S) const {
  if (!replay_) return nullptr;
  auto it = replay_->find(S);
  return it == replay_->end() ? nullptr : &it->second;
}

// The tools of the operation joining B and M: those of the declared uses whose targets it first joins
// (the rule of solve_node).
std::vector<std::string> Planner::join_tools(const PartSet& B, const PartSet& M) const {
  std::vector<std::string> out;
  PartSet all;
  std::merge(B.begin(), B.end(), M.begin(), M.end(), std::back_inserter(all));
  for (const auto& tu : H_.tool_uses) {
    auto in = [&](const PartSet& X) { return std::includes(X.begin(), X.end(), tu.targets.begin(), tu.targets.end()); };
    if (!tu.targets.empty() && in(all) && !in(B) && !in(M)) out.push_back(tu.tool);
  }
  return out;
}

// The order in which add_fasteners places `todo`: the first one whose `after` fasteners are all placed.
std::vector<int> Planner::placement_order(std::vector<int> todo) const {
  std::vector<int> out;
  while (!todo.empty()) {
    std::size_t pick = 0;
    for (std::size_t k = 0; k < todo.size(); ++k) {
      bool ready = true;
      for (int a : H_.fasteners[fast_[todo[k]]].after)
        if (std::find(todo.begin(), todo.end(), a) != todo.end()) ready = false;
      if (ready) {
        pick = k;
        break;
      }
    }
    out.push_back(todo[pick]);
    todo.erase(todo.begin() + static_cast<long>(pick));
  }
  return out;
}

// The part a step's subassembly rests on: the declared base part when `base` (the step's base side) holds
// it, else its largest part that is no fastener (the first on ties; a fastener only when nothing else is
// left), as constraints::stability_base chooses it for the post-pass, so both ask the same questions.
int Planner::hold_base(const PartSet& base) const {
  if (std::binary_search(base.begin(), base.end(), H_.base_part)) return H_.base_part;
  int b = -1;
  for (int pass = 0; pass < 2 && b < 0; ++pass)
    for (int k : base)
      if ((pass == 1 || fast_[k] < 0) && (b < 0 || vol(k) > vol(b))) b = k;
  return b;
}

// A step's facts: interned direction and tools, and whether `after` (the subassembly the step makes) must
// be held with the base part of `base` fixed (the declared base part, else the largest part of `base`).
StepFacts Planner::facts(const Vec3& insert, const std::vector<std::string>& tools, const PartSet& after,
                         const PartSet& base) {
  StepFacts f;
  if (insert.norm() > 0.5) f.dir = dir_ids_.emplace(key_of(insert), static_cast<int>(dir_ids_.size())).first->second;
  if (!tools.empty()) f.tool = tool_ids_.emplace(join_names(tools, 1000), static_cast<int>(tool_ids_.size())).first->second;
  if (S_.objective.holds != 0 && X_.hold && !base.empty()) f.held = !X_.hold(after, hold_base(base)).empty();
  if (S_.objective.tolerance && S_.objective.fragile != 0 && X_.fragile && insert.norm() > 0.5) {   // issue 26
    PartSet moving;
    std::set_difference(after.begin(), after.end(), base.begin(), base.end(), std::back_inserter(moving));
    f.fragile = X_.fragile(moving, base, -insert);
  }
  return f;
}

// Which steps of a plan need holding (ExtendedCheck::hold on the subassembly each step makes); empty when
// the objective ignores holding or no check is wired (plan_cost then reads Step::stable and Step::hold).
std::vector<char> Planner::held_steps(const Plan& plan) {
  if (S_.objective.holds == 0 || !X_.hold) return {};
  std::map<std::string, int> id;
  for (int k = 0; k < n_; ++k) id[P_.names[k]] = k;
  std::vector<char> out;
  for (const auto& st : plan.steps) {
    PartSet base, after;
    for (const auto& s : st.base) base.push_back(id.at(s));
    after = base;
    for (const auto& s : st.moving) after.push_back(id.at(s));
    std::sort(base.begin(), base.end());
    std::sort(after.begin(), after.end());
    out.push_back(facts(Vec3::Zero(), {}, after, base).held);
  }
  return out;
}

// Which steps of a plan are fragile (ExtendedCheck::fragile on each step's moving and base sides, issue 26);
// empty when the objective has no tolerances or no check is wired.
std::vector<char> Planner::fragile_steps(const Plan& plan) {
  if (!S_.objective.tolerance || !X_.fragile) return {};
  std::map<std::string, int> id;
  for (int k = 0; k < n_; ++k) id[P_.names[k]] = k;
  std::vector<char> out;
  for (const auto& st : plan.steps) {
    PartSet base, moving;
    for (const auto& s : st.base) base.push_back(id.at(s));
    for (const auto& s : st.moving) moving.push_back(id.at(s));
    std::sort(base.begin(), base.end());
    std::sort(moving.begin(), moving.end());
    out.push_back(st.insert_direction.norm() > 0.5 && X_.fragile(moving, base, -st.insert_direction));
  }
  return out;
}

// An OR branch from a decision: the join step's facts, the fasteners placed in add_fasteners' order, and
// the other orders worth trying (the fasteners grouped by direction, in every order of the groups). False
// when a fastener cannot be placed.
bool Planner::make_op(const Decision& dec, AndOrOp& op) {
  op.dec = dec;
  PartSet cur;
  std::merge(dec.B.begin(), dec.B.end(), dec.M.begin(), dec.M.end(), std::back_inserter(cur));
  op.join = facts(tidy_direction(-dec.d), join_tools(dec.B, dec.M), cur, dec.B);
  std::vector<int> order = placement_order(dec.here);
  std::map<int, StepFacts> per;
  std::vector<int> groups;
  for (int f : order) {
    FastenerPlacement pl = place(fast_[f], cur);
    if (!pl.ok) return false;
    PartSet next = cur;
    next.insert(std::upper_bound(next.begin(), next.end(), f), f);
    Vec3 in = pl.insert_direction.norm() > 0 ? tidy_direction(pl.insert_direction.normalized()) : Vec3::Zero();
    per[f] = facts(in, pl.tools, next, cur);
    if (std::find(groups.begin(), groups.end(), per[f].dir) == groups.end()) groups.push_back(per[f].dir);
    cur = std::move(next);
  }
  op.orders = {order};
  if (groups.size() > 1 && groups.size() <= kMaxDirGroups) {
    std::vector<int> perm = groups;
    std::sort(perm.begin(), perm.end());
    do {
      auto rank = [&](int f) {
        return std::make_pair(std::find(perm.begin(), perm.end(), per[f].dir) - perm.begin(), per[f].tool);
      };
      std::vector<int> todo = dec.here;
      std::stable_sort(todo.begin(), todo.end(), [&](int a, int b) { return rank(a) < rank(b); });
      std::vector<int> o = placement_order(todo);
      if (std::find(op.orders.begin(), op.orders.end(), o) == op.orders.end()) op.orders.push_back(o);
    } while (std::next_permutation(perm.begin(), perm.end()));
  }
  for (const auto& o : op.orders) {
    op.facts.emplace_back();
    for (int f : o) op.facts.back().push_back(per[f]);
  }
  return true;
}

// Expands S: a leaf (one part, or one unit: its fasteners are its steps), or its OR branches: the first
// plan's operation, then up to max_operations distinct feasible ones, best score first, until the budget.
// As in the first plan, the largest part stays in the base side (operations moving it only when the first
// one does), so that the search does not turn a product round its nut.
void Planner::expand(const PartSet& S, AndOrNode& node) {
  auto g = first_.find(S);
  auto leaf = [&](const PartSet& F) {
    node.leaf = true;
    PartSet cur;
    for (int k : S)
      if (!std::binary_search(F.begin(), F.end(), k)) cur.push_back(k);
    for (int f : placement_order(F)) {
      FastenerPlacement pl = place(fast_[f], cur);
      PartSet next = cur;
      next.insert(std::upper_bound(next.begin(), next.end(), f), f);
      Vec3 in = pl.insert_direction.norm() > 0 ? tidy_direction(pl.insert_direction.normalized()) : Vec3::Zero();
      node.leaf_steps.push_back(facts(in, pl.tools, next, cur));
      cur = std::move(next);
    }
  };
  if (S.size() == 1 || (g != first_.end() && !g->second.split)) {
    PartSet F;
    for (int k : S)
      if (is_fastener(k)) F.push_back(k);
    if (S.size() > 1) leaf(F);
    else node.leaf = true;
    return;
  }
  AndOrOp op;
  if (g != first_.end() && make_op(g->second, op)) node.ops.push_back(std::move(op));
  if (search_out_ || plan_.search.subassemblies >= S_.max_search_nodes || expired()) {
    stop_search();
    return;
  }
  ++plan_.search.subassemblies;
  node_size_ = static_cast<int>(S.size());
  report(nullptr);
  Local L = build(S, false);
  if (L.units.size() <= 1) {
    if (g == first_.end() && L.bind_reasons.empty()) leaf(L.F);
    return;
  }
  Search s;
  start_search(L, s);
  auto moves_heaviest = [&](const Decision& d) { return std::binary_search(d.M.begin(), d.M.end(), L.heaviest); };
  auto used = used_;   // the score's history stays the first plan's
  Vec3 last = last_;
  while (static_cast<int>(node.ops.size()) < std::max(1, S_.max_operations)) {
    Candidate c;
    if (!best_first(s, c)) break;
    // The largest part stays in the base side when it can (when the first operation leaves it there);
    // candidates come in score order, whose first term is that rule: the ones after it move it too.
    if (c.score[0] == 1 && !node.ops.empty() && !moves_heaviest(node.ops.front().dec)) break;
    Decision dec = accept(L, c);
    bool dup = false;
    for (const auto& o : node.ops)
      if (o.dec.M == dec.M && key_of(o.dec.d) == key_of(dec.d)) dup = true;
    AndOrOp next;
    if (!dup && make_op(dec, next)) node.ops.push_back(std::move(next));
  }
  used_ = std::move(used);
  last_ = last;
  add_swapped_ops(node);
  plan_.search.splits += static_cast<long>(node.ops.size());
  if (timed_out_) stop_search();
}

// The same split with the other side held: an operation (M along d) also gives (B along -d onto M), the
// same relative motion, so the same feasibility, but a different join direction and resting side for the
// objective (a user's pump: the casing group moved up into the front casing, 2 reorientations, where the
// front casing laid down onto the group needed none). Only for translations, when the side then held is
// at least as large (volume) as the one then moving, so that a block never slides onto its nut, and when
// the base part and rules.linear_only allow it and -d is allowed.
void Planner::add_swapped_ops(AndOrNode& node) {
  if (H_.linear_only) return;
  std::size_t n = node.ops.size();
  for (std::size_t k = 0; k < n && static_cast<int>(node.ops.size()) < 2 * std::max(1, S_.max_operations); ++k) {
    const Decision& dec = node.ops[k].dec;
    if (dec.motion != "translation") continue;
    if (std::binary_search(dec.B.begin(), dec.B.end(), H_.base_part) || !allowed(-dec.d)) continue;
    double vb = 0, vm = 0;
    for (int p : dec.B) vb += vol(p);
    for (int p : dec.M) vm += vol(p);
    if (vm < vb) continue;   // swapped, the smaller side would be held and the larger moved
    Decision sw = dec;
    std::swap(sw.B, sw.M);
    sw.d = -dec.d;
    bool dup = false;
    for (const auto& o : node.ops)
      if (o.dec.M == sw.M && key_of(o.dec.d) == key_of(sw.d)) dup = true;
    AndOrOp op;
    if (!dup && make_op(sw, op)) node.ops.push_back(std::move(op));
  }
}

// The budget ran out: nothing more is expanded, and the clock is the stage's again, so that the first
// plan's operations met further down still place their fasteners (cached sweeps, the hooks).
void Planner::stop_search() {
  search_out_ = true;
  search_deadline_ = Clock::time_point::max();
  timed_out_ = false;
  expired();   // true again if the stage's own time limit has passed
}

// The node's best blocks: every branch whose sides have plans, both orders of the sides' steps, every
// fastener order; one block per (first, last direction and tool), the cheapest; ties keep the first found
// (the first plan's operation and order come first).
void Planner::summarise(AndOrNode& node) {
  const Objective& w = S_.objective;
  std::vector<Seq> out;
  auto keep = [&](const Seq& s) {
    for (auto& o : out)
      if (o.first_dir == s.first_dir && o.last_dir == s.last_dir && o.first_tool == s.first_tool &&
          o.last_tool == s.last_tool) {
        if (total(s, w) < total(o, w) - 1e-9) o = s;
        return;
      }
    out.push_back(s);
  };
  if (node.leaf) {
    Seq s;
    for (const auto& f : node.leaf_steps) s = cat(s, one(f, w), w);
    s.depth = static_cast<int>(node.leaf_steps.size());
    keep(s);
  }
  for (std::size_t o = 0; o < node.ops.size(); ++o) {
    const AndOrOp& op = node.ops[o];
    const auto& sb = graph_.at(op.dec.B).seqs;
    const auto& sm = graph_.at(op.dec.M).seqs;
    for (std::size_t ib = 0; ib < sb.size(); ++ib)
      for (std::size_t im = 0; im < sm.size(); ++im)
        for (int first = 0; first < 2; ++first) {
          const Seq &b = sb[ib], &m = sm[im];
          if (first && (b.steps == 0 || m.steps == 0)) continue;
          Seq body = first ? cat(m, b, w) : cat(b, m, w);
          Seq join = one(op.join, w);
          if (m.steps > 0) join.add += w.parallel;
          for (std::size_t fo = 0; fo < op.orders.size(); ++fo) {
            Seq s = cat(body, join, w);
            for (const auto& f : op.facts[fo]) s = cat(s, one(f, w), w);
            s.depth = std::max(b.depth, m.depth) + 1 + static_cast<int>(op.facts[fo].size());
            s.op = static_cast<int>(o);
            s.b = static_cast<int>(ib);
            s.m = static_cast<int>(im);
            s.order = first | static_cast<int>(fo << 1);
            keep(s);
          }
        }
  }
  std::stable_sort(out.begin(), out.end(), [&](const Seq& a, const Seq& b) { return total(a, w) < total(b, w) - 1e-9; });
  if (out.size() > kSeqsPerNode) out.resize(kSeqsPerNode);
  node.seqs = std::move(out);
  node.state = 1;
}

// Depth first: a node is summarised once all its branches' sides are (they are strictly smaller).
bool Planner::explore(const PartSet& S) {
  auto it = graph_.find(S);
  if (it != graph_.end() && it->second.state == 1) return !it->second.seqs.empty();
  AndOrNode& node = graph_[S];   // std::map: the reference survives the insertions below
  expand(S, node);
  for (const auto& op : node.ops)
    if (explore(op.dec.B)) explore(op.dec.M);
    else graph_[op.dec.M];   // an empty node: no plan (summarise finds no block)
  summarise(node);
  return !node.seqs.empty();
}

// The decisions of block `entry` of S, down the tree: operation, which side first, fastener order.
void Planner::choose(const PartSet& S, int entry, std::map<PartSet, Decision>& out) const {
  const AndOrNode& node = graph_.at(S);
  const Seq& q = node.seqs[static_cast<std::size_t>(entry)];
  if (q.op < 0) return;   // a leaf
  const AndOrOp& op = node.ops[static_cast<std::size_t>(q.op)];
  Decision d = op.dec;
  d.moving_first = (q.order & 1) != 0;
  d.here = op.orders[static_cast<std::size_t>(q.order >> 1)];
  choose(d.B, q.b, out);
  choose(d.M, q.m, out);
  out.emplace(S, std::move(d));
}

// After the first plan: explore the AND/OR graph within the budget, and rebuild the plan from the chosen
// decisions when the graph holds a cheaper one; the rebuilt plan replaces the first only when it is
// complete and its exact cost (plan_cost) is lower. Plan::search says what was explored and both costs.
void Planner::search_andor() {
  auto t0 = Clock::now();
  SearchStats st;   // plan_ is replaced below: the statistics go in at the end
  const Objective& w = S_.objective;
  st.objective = objective_text(w);
  PlanCost c0 = plan_cost(plan_, w, held_steps(plan_), fragile_steps(plan_));
  st.first_cost = st.cost = c0.total;
  st.first_terms = st.terms = terms_of(c0, w);
  bool worth = S_.search_budget > 0 && plan_.status == "complete" && plan_.steps.size() >= 2;
  if (!worth) {
    plan_.search = st;
    first_.clear();
    return;
  }
  st.searched = true;
  if (c0.total <= lower_bound(w, n_) + 1e-9) {   // the first plan is optimal
    plan_.search = st;
    first_.clear();
    return;
  }
  auto budget = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(S_.search_budget));
  search_deadline_ = S_.deadline - t0 > budget ? t0 + budget : S_.deadline;
  PartSet all(n_);
  for (int k = 0; k < n_; ++k) all[k] = k;
  explore(all);
  st.subassemblies = plan_.search.subassemblies;   // counted by expand
  st.splits = plan_.search.splits;
  bool out = search_out_;
  stop_search();
  search_out_ = out;
  bool late = timed_out_;   // the stage's time limit has passed: no rebuilding
  st.budget_out = search_out_ || late;
  auto secs = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  if (st.budget_out)
    note_limit("AND/OR search", "explored " + std::to_string(st.subassemblies) + " subassemblies and " +
                                    std::to_string(st.splits) + " splits in " + fmt("%.3g", secs()) + " s (budget " +
                                    fmt("%g", S_.search_budget) + " s, " + std::to_string(S_.max_search_nodes) +
                                    " subassemblies" + (late ? "; the " + time_limit_text() + " was reached" : "") +
                                    "); the rest keeps the first plan's operations");
  const auto& seqs = graph_.at(all).seqs;
  if (!late && !seqs.empty() && total(seqs[0], w) < c0.total - 1e-9) {
    std::map<PartSet, Decision> chosen;
    choose(all, 0, chosen);
    Plan first = std::move(plan_);
    plan_ = Plan();
    plan_.strategy = first.strategy;
    plan_.directions_evaluated = first.directions_evaluated;
    for (const auto& x : first.warnings)   // add_fasteners says these again, with the new step numbers
      if (!(x.rfind("fastener ", 0) == 0 && x.find(" goes in early, at step ") != std::string::npos))
        plan_.warnings.push_back(x);
    placed_ = 0;
    replay_ = &chosen;
    plan_.tree = solve(all);
    replay_ = nullptr;
    check_status();
    PlanCost c1 = plan_cost(plan_, w, held_steps(plan_), fragile_steps(plan_));
    if (plan_.status == "complete" && c1.total < c0.total - 1e-9) {
      st.cost = c1.total;
      st.terms = terms_of(c1, w);
    } else {
      first.directions_evaluated = plan_.directions_evaluated;
      plan_ = std::move(first);
      infeasible_ = stopped_ = false;
    }
  }
  st.seconds = secs();
  plan_.search = st;
  graph_.clear();
  first_.clear();
  if (S_.verbose >= 1)
    std::fprintf(stderr, "asmplan-plan: AND/OR search: %ld subassemblies, %ld splits, cost %g (first plan %g), %.3f s\n",
                 st.subassemblies, st.splits, st.cost, st.first_cost, st.seconds);
}

// Greedy plans prefer stable steps (issue 14): when the remainder that `best` leaves at its node (in
// assembly order, the subassembly of the step before) must be held, an otherwise equal candidate (the same
// score but for its sequence number) that passes the same checks and leaves a remainder that stays put is
// taken instead. Nothing changes when the remainder is stable, so plans that are stable stay as they were.
// The queue is not restored: the node's search ends with this decision.
void Planner::prefer_stable(Search& s, Candidate& best) {
  if (!S_.prefer_stable || S_.objective.holds == 0 || !X_.hold) return;
  Local& L = *s.L;
  auto stable = [&](const Candidate& c) {
    PartSet gone, rest;
    for (int u : c.moving) gone.insert(gone.end(), L.units[u].begin(), L.units[u].end());
    std::sort(gone.begin(), gone.end());
    for (int k : L.S) {   // the fasteners of a moving part leave before it
      bool out = std::binary_search(gone.begin(), gone.end(), k);
      if (!out && fast_[k] >= 0)
        for (int q : H_.fasteners[fast_[k]].fastens) out = out || std::binary_search(gone.begin(), gone.end(), q);
      if (!out) rest.push_back(k);
    }
    return rest.size() <= 1 || X_.hold(rest, hold_base(rest)).empty();
  };
  if (stable(best)) return;
  std::vector<long> prefix(best.score.begin(), best.score.end() - 1);
  while (!s.queue.empty() && !expired()) {
    Candidate c = s.queue.top();
    if (c.score.size() != best.score.size() || !std::equal(prefix.begin(), prefix.end(), c.score.begin())) return;
    s.queue.pop();
    if (!c.derived) {   // the connectivity rule, as best_first applies it: only a candidate it keeps whole
      auto dv = derive(L, c.d, c.moving);
      c.derived = dv.size() == 1 && key_of(dv[0].first) == key_of(c.d) && dv[0].second == c.moving;
    }
    if (!c.derived || !linear_ok(L, c.moving) || !stable(c)) continue;
    ++s.checks;
    if (extended(L, c.d, c.moving).empty() && !timed_out_) {
      best = c;
      return;
    }
  }
}

}  // namespace asmplan::ndbg::detail
