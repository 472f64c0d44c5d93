// Fasteners in the sequence (paper, 8.4): partitioning works on S \ F; a fastener whose fastened parts
// cannot yet take it binds them into one unit, and each fastener gets its own step right after its
// fastened parts meet (those it must follow first), along the direction and with the tools of its placement.
// That order is a preference: when the binding leaves S unsplittable, a fastener that can go in early
// (a nut into its seat before its bolt) does so, into the side of the operation that can take it.
#include "ndbg/planner_internal.h"

#include <algorithm>
#include <cstdio>

namespace asmplan::ndbg::detail {

// Binds the fastened parts of every fastener of L that they would split and that cannot be placed into S.
// A fastener that could go in early (Hooks::place_fastener_early: into one side, before the rest of its
// fastened parts) is listed in L.early_bound; with `early` it is not bound but goes in early from now on.
void Planner::bind_unplaceable_fasteners(Local& L, UnitSets& U, bool early) {
  for (int f : L.F) {
    const auto& spec = H_.fasteners[fast_[f]];
    std::vector<int> in;
    for (int k : spec.fastens)
      if (U.has(k)) in.push_back(k);
    bool split = false;
    for (std::size_t k = 1; k < in.size(); ++k)
      if (U.root(in[k]) != U.root(in[0])) split = true;
    if (!split) continue;
    PartSet rest = without_later(L.S, f);
    FastenerPlacement pl = place(fast_[f], rest);
    if (pl.ok) continue;
    bool can_early = spec.early && !early_[f] && H_.place_fastener_early;
    if (can_early && early) {
      early_[f] = 1;
      early_why_[f] = "it cannot go in right after its fastened parts meet in {" + join_names(names(rest)) + "} (" +
                      pl.why_not + ")";
      continue;
    }
    if (can_early) L.early_bound.push_back(f);
    bind(L, U, in, "fastener " + P_.names[f] + " cannot be placed into {" + join_names(names(rest)) + "}: " +
                       pl.why_not + "; so its fastened parts stay together");
  }
}

// Whether fastener k can go into `into`: the hook, or any direction along which it alone is free.
FastenerPlacement Planner::place(int k, const PartSet& into) {
  if (early_[H_.fasteners[k].part] && H_.place_fastener_early) return H_.place_fastener_early(k, into);
  if (H_.place_fastener) return H_.place_fastener(k, into);
  // Default: any direction along which the fastener alone is free, infinitesimally and extended.
  int f = H_.fasteners[k].part;
  std::vector<char> in(n_, 0);
  for (int q : into) in[q] = 1;
  std::vector<int> cs;
  for (std::size_t c = 0; c < P_.constraints.size(); ++c) {
    const auto& con = P_.constraints[c];
    if ((con.a == f && in[con.b]) || (con.b == f && in[con.a])) cs.push_back(static_cast<int>(c));
  }
  FastenerPlacement out;
  for (const Vec3& d : candidate_directions(P_, cs)) {
    if (!allowed(d)) continue;
    bool free = true;
    for (int c : cs) {
      const auto& con = P_.constraints[c];
      double s = con.n.dot(d);
      if ((con.a == f && s < -P_.eps) || (con.b == f && s > P_.eps)) free = false;
    }
    if (!free) continue;
    bool hit = false;
    for (int j : hits(f, d))
      if (in[j]) hit = true;
    if (timed_out_) break;   // no sweep after the deadline: nothing is proven free
    if (hit) continue;
    out.ok = true;
    out.insert_direction = -d;
    return out;
  }
  out.why_not = timed_out_ ? time_limit_text() + " reached before its path was checked"
                           : "no direction along which " + P_.names[f] + " leaves freely";
  return out;
}

// S without the fastener f and the fasteners that go in after it (FastenerSpec::after, transitively).
PartSet Planner::without_later(const PartSet& S, int f) const {
  // Walks the `after` arcs backwards from f (followers_: per part, the fasteners listing it in `after`),
  // through the fasteners of S: the same set as scanning S until nothing grows, without scanning it.
  if (followers_.empty()) {
    followers_.assign(n_, {});
    for (const auto& spec : H_.fasteners)
      for (int a : spec.after)
        if (a >= 0 && a < n_ && spec.part >= 0 && spec.part < n_) followers_[a].push_back(spec.part);
  }
  std::vector<int> later = {f}, todo = {f};
  while (!todo.empty()) {
    int a = todo.back();
    todo.pop_back();
    for (int g : followers_[a])
      if (is_fastener(g) && std::binary_search(S.begin(), S.end(), g) &&
          std::find(later.begin(), later.end(), g) == later.end()) {
        later.push_back(g);
        todo.push_back(g);
      }
  }
  PartSet out;
  out.reserve(S.size());
  for (int k : S)
    if (std::find(later.begin(), later.end(), k) == later.end()) out.push_back(k);
  return out;
}

// Places the fasteners `fs` into `node` one by one (each right after its fastened parts meet), those
// listed in another's `after` first, otherwise by part id.
TreeNode Planner::add_fasteners(TreeNode node, PartSet current, std::vector<int> todo) {
  for (int f : placement_order(std::move(todo))) {
    FastenerPlacement pl = place(fast_[f], current);
    TreeNode leaf;
    leaf.parts = {P_.names[f]};
    TreeNode up;
    PartSet next = current;
    next.insert(std::upper_bound(next.begin(), next.end(), f), f);
    up.parts = names(next);
    if (pl.ok) {
      Step st;
      st.index = static_cast<int>(plan_.steps.size()) + 1;
      st.moving = {P_.names[f]};
      st.base = names(current);
      st.insert_direction = pl.insert_direction.norm() > 0 ? tidy_direction(pl.insert_direction.normalized()) : Vec3::Zero();
      st.tools = pl.tools;
      st.fastener = P_.names[f];
      plan_.steps.push_back(st);
      if (early_[f]) {
        std::string w = "fastener " + P_.names[f] + " goes in early, at step " + std::to_string(st.index) + " into {" +
                        join_names(st.base) + "}, before the rest of what it fastens: " + early_why_[f];
        plan_.warnings.push_back(w);
        if (S_.verbose >= 1) std::fprintf(stderr, "asmplan-plan: warning: %s\n", w.c_str());
      }
      up.step = st.index;
      if (S_.verbose >= 2)
        std::fprintf(stderr, "asmplan-plan: step %d: fastener %s along %s\n", st.index, P_.names[f].c_str(),
                     direction_name(st.insert_direction).c_str());
    } else {
      (timed_out_ ? stopped_ : infeasible_) = true;   // the deadline proves nothing
      PartSet grp = {f};
      for (int q : H_.fasteners[fast_[f]].fastens) grp.push_back(q);
      std::sort(grp.begin(), grp.end());
      grp.erase(std::unique(grp.begin(), grp.end()), grp.end());
      plan_.locked.push_back({names(grp), "fastener " + P_.names[f] + " cannot be placed into {" +
                                               join_names(names(current)) + "}: " + pl.why_not});
    }
    // A fastener that could not be placed joins no node of the tree (every inner node is a step) and is
    // in no later base; `locked` names it.
    if (!pl.ok) continue;
    // Not `= {a, b}`: an initializer list holds const copies, which would deep-copy the whole subtree.
    up.children.reserve(2);
    up.children.push_back(std::move(node));
    up.children.push_back(std::move(leaf));
    node = std::move(up);
    current = std::move(next);
  }
  return node;
}

// 1: all fastened parts of fastener f move, 0: all stay, -1: split (placed after this operation).
int Planner::side_of(const Local& L, int f, const std::vector<char>& moving) const {
  const auto& fs = H_.fasteners[fast_[f]].fastens;
  int mv = 0, st = 0;
  for (int k : fs) {
    if (L.unit_of[k] < 0) continue;
    (moving[k] ? mv : st)++;
  }
  if (mv == 0 && st == 0) return 0;   // fastens nothing here: stays with the base
  if (st == 0) return 1;
  if (mv == 0) return 0;
  return early_[f] ? early_side(L, f, moving) : -1;
}

// A fastener that goes in early and whose fastened parts the operation splits travels with the side it
// can go into (the base side first): 0 base, 1 moving, -1 neither (it is placed after the operation).
int Planner::early_side(const Local& L, int f, const std::vector<char>& moving) const {
  for (int side : {0, 1}) {
    PartSet X;
    for (int k : L.P)
      if ((moving[k] != 0) == (side == 1)) X.push_back(k);
    X.insert(std::upper_bound(X.begin(), X.end(), f), f);
    if (H_.place_fastener_early(fast_[f], X).ok) return side;
  }
  return -1;
}

}  // namespace asmplan::ndbg::detail
