// Fasteners in the sequence (paper, 8.4): partitioning works on S \ F; a fastener whose fastened parts
// cannot yet take it binds them into one unit, and each fastener gets its own step right after its
// fastened parts meet (those it must follow first), along the direction and with the tools of its placement.
#include "ndbg/planner_internal.h"

#include <algorithm>
#include <cstdio>

namespace asmplan::ndbg::detail {

// Binds the fastened parts of every fastener of L that they would split and that cannot be placed into S.
void Planner::bind_unplaceable_fasteners(Local& L, UnitSets& U) {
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
    if (!pl.ok) bind(L, U, in, "fastener " + P_.names[f] + " cannot be placed into {" + join_names(names(rest)) +
                                   "}: " + pl.why_not + "; so its fastened parts stay together");
  }
}

// Whether fastener k can go into `into`: the hook, or any direction along which it alone is free.
FastenerPlacement Planner::place(int k, const PartSet& into) {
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
    if (hit) continue;
    out.ok = true;
    out.insert_direction = -d;
    return out;
  }
  out.why_not = "no direction along which " + P_.names[f] + " leaves freely";
  return out;
}

// S without the fastener f and the fasteners that go in after it (FastenerSpec::after, transitively).
PartSet Planner::without_later(const PartSet& S, int f) const {
  std::set<int> later = {f};
  for (bool grew = true; grew;) {
    grew = false;
    for (int g : S) {
      if (fast_[g] < 0 || later.count(g)) continue;
      for (int a : H_.fasteners[fast_[g]].after)
        if (later.count(a)) {
          later.insert(g);
          grew = true;
          break;
        }
    }
  }
  PartSet out;
  for (int k : S)
    if (!later.count(k)) out.push_back(k);
  return out;
}

// Places the fasteners `fs` into `node` one by one (each right after its fastened parts meet), those
// listed in another's `after` first, otherwise by part id.
TreeNode Planner::add_fasteners(TreeNode node, PartSet current, std::vector<int> todo) {
  std::vector<int> fs;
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
    fs.push_back(todo[pick]);
    todo.erase(todo.begin() + static_cast<long>(pick));
  }
  for (int f : fs) {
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
      up.step = st.index;
      if (S_.verbose >= 2)
        std::fprintf(stderr, "asmplan-plan: step %d: fastener %s along %s\n", st.index, P_.names[f].c_str(),
                     direction_name(st.insert_direction).c_str());
    } else {
      infeasible_ = true;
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
  return -1;
}

}  // namespace asmplan::ndbg::detail
