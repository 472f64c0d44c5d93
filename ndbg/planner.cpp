// Assembly by disassembly over the NDBG (paper, 2, 6.2 and 8): a subassembly S is split into a base and a
// moving set M that is closed under the arcs of G(d) for a candidate direction d and that passes the
// extended (one-step, to infinity) check along d; both halves are split again, giving a binary assembly tree
// whose post-order is the linear sequence of operations. Constraints (hooks.h) only add arcs or remove
// directions, so the search never backtracks. The choice rules are documented in docs/plan-json.md.
#include "ndbg/ndbg.h"
#include "core/io.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <queue>
#include <set>
#include <sstream>
#include <tuple>

namespace asmplan::ndbg {

namespace {

using Key = std::array<long long, 3>;
Key key_of(const Vec3& d) {
  return {std::llround(d.x() * 1e7), std::llround(d.y() * 1e7), std::llround(d.z() * 1e7)};
}

// Snaps a unit direction to a principal axis when it is within 1e-6 of it (tessellation noise), and
// turns negative zeros into zeros.
Vec3 tidy_direction(Vec3 d) {
  for (int k = 0; k < 3; ++k) {
    Vec3 a = Vec3::Unit(k);
    if ((d - a).norm() < 1e-6) return a;
    if ((d + a).norm() < 1e-6) return -a + Vec3::Zero();
  }
  return d + Vec3::Zero();
}

std::string join_names(const std::vector<std::string>& names, std::size_t cap = 12) {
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

// A candidate operation at one node: units `moving` leave along `d`.
struct Candidate {
  std::vector<long> score;
  Vec3 d;
  std::vector<int> moving;   // local unit indices, sorted
  bool derived = false;      // already passed the connectivity rule (derive)
  bool operator<(const Candidate& o) const { return score > o.score; }   // min-heap by score
};

// Per-node view of a subassembly S: its non-fastener parts P grouped into local units (joined parts and
// hook bindings), the constraints between units, the rule arcs and the contact graph on units.
struct Local {
  PartSet S, P, F;
  std::vector<int> unit_of;                 // global part id -> local unit, -1 when not in P
  std::vector<std::vector<int>> units;      // local unit -> global part ids
  std::vector<std::string> bind_reasons;
  std::vector<int> cs;                      // constraints between different local units
  Digraph rule;                             // precedence and base-part arcs (direction independent)
  std::vector<std::vector<int>> conn;       // contact graph on units (with fasteners' virtual edges)
  int base_unit = -1;
  int heaviest = -1;                        // the part of P with the largest volume
  std::vector<int> comp;                    // connected component of each unit
  int ncomp = 0;
  std::map<Key, Digraph> geo;               // geometric unit DBG per direction
};

class Planner {
 public:
  Planner(const Problem& p, const Hooks& h, const ExtendedCheck& x, const PlanSettings& s)
      : P_(p), H_(h), X_(x), S_(s), n_(p.size()) {
    fast_.assign(n_, -1);
    for (std::size_t k = 0; k < h.fasteners.size(); ++k)
      if (h.fasteners[k].part >= 0 && h.fasteners[k].part < n_) fast_[h.fasteners[k].part] = static_cast<int>(k);
  }

  Plan run() {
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

 private:
  const Problem& P_;
  const Hooks& H_;
  const ExtendedCheck& X_;
  const PlanSettings& S_;
  int n_;
  std::vector<int> fast_;
  Plan plan_;
  bool infeasible_ = false;
  std::map<Key, std::vector<std::pair<bool, std::vector<int>>>> hits_;
  std::vector<Vec3> used_;
  Vec3 last_ = Vec3::Zero();
  bool warned_disconnected_ = false;

  std::vector<std::string> names(const PartSet& s) const {
    std::vector<std::string> out;
    for (int k : s) out.push_back(P_.names[k]);
    return out;
  }

  const std::vector<int>& hits(int i, const Vec3& d) {
    auto& v = hits_[key_of(d)];
    if (v.empty()) v.resize(n_);
    if (!v[i].first) {
      v[i].first = true;
      if (X_.hits) v[i].second = X_.hits(i, d);
    }
    return v[i].second;
  }

  double vol(int k) const { return k < static_cast<int>(P_.volume.size()) ? P_.volume[k] : 0.0; }

  bool allowed(const Vec3& removal) const { return !H_.allowed_insertion || H_.allowed_insertion(-removal); }

  // ---------------------------------------------------------------- the node's local view
  Local build(const PartSet& S) {
    Local L;
    L.S = S;
    for (int k : S) (fast_[k] >= 0 ? L.F : L.P).push_back(k);
    L.unit_of.assign(n_, -1);
    // Union-find over P: joined units, then hook bindings, then fasteners that cannot be placed into S.
    std::map<int, int> parent;
    for (int k : L.P) parent[k] = k;
    std::function<int(int)> root = [&](int x) { return parent[x] == x ? x : parent[x] = root(parent[x]); };
    auto unite = [&](int a, int b) {
      int ra = root(a), rb = root(b);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    };
    for (int k : L.P)
      if (parent.count(P_.unit[k])) unite(k, P_.unit[k]);
    auto bind = [&](const PartSet& parts, const std::string& why) {
      std::vector<int> in;
      for (int k : parts)
        if (parent.count(k)) in.push_back(k);
      bool split = false;
      for (std::size_t k = 1; k < in.size(); ++k)
        if (root(in[k]) != root(in[0])) split = true;
      if (!split) return;
      for (std::size_t k = 1; k < in.size(); ++k) unite(in[0], in[k]);
      L.bind_reasons.push_back(why);
    };
    if (H_.bindings && L.P.size() > 1)
      for (const auto& b : H_.bindings(S)) bind(b.parts, b.reason);
    for (int f : L.F) {
      const auto& spec = H_.fasteners[fast_[f]];
      std::vector<int> in;
      for (int k : spec.fastens)
        if (parent.count(k)) in.push_back(k);
      bool split = false;
      for (std::size_t k = 1; k < in.size(); ++k)
        if (root(in[k]) != root(in[0])) split = true;
      if (!split) continue;
      PartSet rest = without_later(S, f);
      FastenerPlacement pl = place(fast_[f], rest);
      if (!pl.ok) bind(in, "fastener " + P_.names[f] + " cannot be placed into {" + join_names(names(rest)) +
                               "}: " + pl.why_not + "; so its fastened parts stay together");
    }
    std::map<int, int> unit_index;
    for (int k : L.P) {
      int r = root(k);
      auto it = unit_index.find(r);
      if (it == unit_index.end()) {
        it = unit_index.emplace(r, static_cast<int>(L.units.size())).first;
        L.units.emplace_back();
      }
      L.units[it->second].push_back(k);
      L.unit_of[k] = it->second;
    }
    int m = static_cast<int>(L.units.size());
    for (int k : L.P)
      if (L.heaviest < 0 || vol(k) > vol(L.heaviest)) L.heaviest = k;
    for (std::size_t c = 0; c < P_.constraints.size(); ++c) {
      const auto& con = P_.constraints[c];
      int ua = L.unit_of[con.a], ub = L.unit_of[con.b];
      if (ua >= 0 && ub >= 0 && ua != ub) L.cs.push_back(static_cast<int>(c));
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
    for (auto& v : L.conn) {
      std::sort(v.begin(), v.end());
      v.erase(std::unique(v.begin(), v.end()), v.end());
    }
    for (auto& v : L.rule) {
      std::sort(v.begin(), v.end());
      v.erase(std::unique(v.begin(), v.end()), v.end());
    }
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
    return L;
  }

  // Geometric DBG on the units of L along d (G(-d) is read as the reverse of G(d)).
  const Digraph& geo(Local& L, const Vec3& d) {
    Key k = key_of(d);
    auto it = L.geo.find(k);
    if (it != L.geo.end()) return it->second;
    ++plan_.directions_evaluated;
    int m = static_cast<int>(L.units.size());
    Key nk = key_of(-d);
    auto rev = L.geo.find(nk);
    Digraph g(m);
    if (rev != L.geo.end()) {
      for (int u = 0; u < m; ++u)
        for (int v : rev->second[u]) g[v].push_back(u);
    } else {
      for (int c : L.cs) {
        const auto& con = P_.constraints[c];
        int arc = constraint_arc(P_, con, d, X_.confirm);   // weak arcs only where confirmed
        int ua = L.unit_of[con.a], ub = L.unit_of[con.b];
        if (arc > 0) g[ua].push_back(ub);
        else if (arc < 0) g[ub].push_back(ua);
      }
    }
    for (auto& v : g) {
      std::sort(v.begin(), v.end());
      v.erase(std::unique(v.begin(), v.end()), v.end());
    }
    return L.geo.emplace(k, std::move(g)).first->second;
  }

  Digraph full(Local& L, const Vec3& d) {
    Digraph g = geo(L, d);
    for (std::size_t u = 0; u < g.size(); ++u) g[u].insert(g[u].end(), L.rule[u].begin(), L.rule[u].end());
    return g;
  }

  bool closed(const Digraph& g, const std::vector<int>& M) const {
    std::vector<char> in(g.size(), 0);
    for (int u : M) in[u] = 1;
    for (int u : M)
      for (int v : g[u])
        if (!in[v]) return false;
    return true;
  }

  // Connected components (in the unit contact graph) of the unit set `set`.
  std::vector<std::vector<int>> components(const Local& L, const std::vector<int>& set) const {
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

  std::vector<int> complement(const Local& L, const std::vector<int>& M) const {
    std::vector<char> in(L.units.size(), 0);
    for (int u : M) in[u] = 1;
    std::vector<int> out;
    for (int u = 0; u < static_cast<int>(L.units.size()); ++u)
      if (!in[u]) out.push_back(u);
    return out;
  }

  std::size_t part_count(const Local& L, const std::vector<int>& M) const {
    std::size_t c = 0;
    for (int u : M) c += L.units[u].size();
    return c;
  }

  bool is_axis(const Vec3& d) const {
    for (const auto& a : P_.axes)
      if (std::fabs(std::fabs(a.dot(d)) - 1) < 1e-9) return true;
    return false;
  }

  std::vector<long> score(const Local& L, const Vec3& d, const std::vector<int>& M, long seq) const {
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

  // Turns a closed set M along d into candidates that honour the connectivity rule (paper, 8.1).
  std::vector<std::pair<Vec3, std::vector<int>>> derive(Local& L, const Vec3& d, const std::vector<int>& M) {
    std::vector<std::pair<Vec3, std::vector<int>>> out;
    int m = static_cast<int>(L.units.size());
    if (M.empty() || static_cast<int>(M.size()) >= m) return out;
    if (!H_.connected) {
      out.push_back({d, M});
      return out;
    }
    if (L.ncomp > 1) {   // S itself is disconnected: never split one of its connected pieces
      std::vector<int> cnt(L.ncomp, 0), tot(L.ncomp, 0);
      for (int u = 0; u < m; ++u) ++tot[L.comp[u]];
      for (int u : M) ++cnt[L.comp[u]];
      for (int c = 0; c < L.ncomp; ++c)
        if (cnt[c] != 0 && cnt[c] != tot[c]) return out;
      out.push_back({d, M});
      return out;
    }
    for (const auto& Mc : components(L, M)) {
      auto rest = complement(L, Mc);
      auto rc = components(L, rest);
      if (rc.size() == 1) {
        if (closed(full(L, d), Mc)) out.push_back({d, Mc});
        continue;
      }
      // The base side falls apart: move one of its pieces C along -d instead (A \ C stays connected).
      if (!allowed(-d)) continue;
      Digraph gn = full(L, -d);
      for (const auto& C : rc) {
        if (components(L, complement(L, C)).size() != 1) continue;
        if (closed(gn, C)) out.push_back({Vec3(-d), C});
      }
    }
    return out;
  }

  // Extended check of the operation (d, M) within L: every part moving (with the fasteners that travel with
  // it) against every part that stays. Returns the blocking pairs (empty: feasible).
  std::vector<std::pair<int, int>> extended(Local& L, const Vec3& d, const std::vector<int>& M, bool all = false) {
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

  // 1: all fastened parts of fastener f move, 0: all stay, -1: split (placed after this operation).
  int side_of(const Local& L, int f, const std::vector<char>& moving) const {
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

  // The extended closure of M along d: M plus every unit that a moving part hits, plus G(d) arcs.
  std::vector<int> extended_closure(Local& L, const Vec3& d, const std::vector<int>& M) {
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

  bool linear_ok(const Local& L, const std::vector<int>& M) const {
    if (!H_.linear_only) return true;
    if (M.size() != 1) return false;
    const auto& parts = L.units[M[0]];
    for (int k : parts)
      if (P_.unit[k] != P_.unit[parts[0]]) return false;
    return true;
  }

  // ---------------------------------------------------------------- fasteners
  FastenerPlacement place(int k, const PartSet& into) {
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
  PartSet without_later(const PartSet& S, int f) const {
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
  TreeNode add_fasteners(TreeNode node, PartSet current, std::vector<int> todo) {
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

  // ---------------------------------------------------------------- the recursion
  TreeNode solve(const PartSet& S) {
    TreeNode node = solve_node(S);
    for (const auto& r : H_.required) {
      PartSet rp = r.parts;
      std::sort(rp.begin(), rp.end());
      if (rp == S) node.label = r.name;
    }
    return node;
  }

  // The split of S chosen by decide(): base side B, moving side M (leaving along d), and the fasteners
  // placed right after the operation; `leaf` instead when S is not split.
  struct Decision {
    bool split = false;
    TreeNode leaf;
    PartSet B, M, here;
    Vec3 d = Vec3::Zero();
  };

  Decision leaf_decision(TreeNode leaf) {
    Decision dec;
    dec.leaf = std::move(leaf);
    return dec;
  }

  Decision decide(const PartSet& S) {
    Local L = build(S);
    int m = static_cast<int>(L.units.size());
    if (m <= 1) {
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
    if (L.ncomp > 1 && H_.connected && !warned_disconnected_ && L.S.size() == static_cast<std::size_t>(n_)) {
      warned_disconnected_ = true;
      std::string w = "the product is not connected in its contact graph (" + std::to_string(L.ncomp) +
                      " pieces); its pieces are planned separately and then brought together";
      plan_.warnings.push_back(w);
      if (S_.verbose >= 1) std::fprintf(stderr, "asmplan-plan: warning: %s\n", w.c_str());
    }

    std::vector<Vec3> dirs;
    for (const Vec3& d : candidate_directions(P_, L.cs))
      if (allowed(d)) dirs.push_back(d);

    std::priority_queue<Candidate> queue;
    std::set<std::pair<Key, std::vector<int>>> tried;
    long seq = 0;
    // Candidates are queued raw (cheap) and pass the connectivity rule when they come up.
    auto push = [&](const Vec3& d, const std::vector<int>& M) {
      if (M.empty() || static_cast<int>(M.size()) >= m || !linear_ok(L, M)) return;
      if (!tried.insert({key_of(d), M}).second) return;
      queue.push({score(L, d, M, seq++), d, M, false});
    };
    auto add_direction = [&](const Vec3& d, bool multi) {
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
        if (sink && (members[c].size() == 1 || multi)) push(d, members[c]);
        else if (multi) push(d, closure(g, members[c]));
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
          push(d, prefix);
        }
      }
    };
    bool multi = S_.strategy == "balanced";
    // Directions are evaluated lazily, best first: a candidate is taken from the queue only when no
    // direction still unevaluated could give a better one (the score's direction terms are known upfront).
    auto dir_terms = [&](const Vec3& d) {
      std::vector<long> t = score(L, d, {}, 0);
      return S_.strategy == "balanced" ? std::vector<long>{0, t[1], t[2], t[3], t[4], 0}
                                       : std::vector<long>{0, 0, t[2], t[3], t[4], t[5], 1};
    };
    std::stable_sort(dirs.begin(), dirs.end(), [&](const Vec3& a, const Vec3& b) { return dir_terms(a) < dir_terms(b); });
    std::size_t next_dir = 0;
    auto beats_rest = [&](const Candidate& c) {
      if (next_dir >= dirs.size()) return true;
      std::vector<long> prefix(c.score.begin(), c.score.end() - 1);
      return prefix <= dir_terms(dirs[next_dir]);
    };

    int cells_left = S_.max_cell_vertices;
    std::set<Key> celled;
    std::vector<Vec3> cell_dirs;
    const int kMaxChecks = 400;
    int checks = 0;
    bool found = false;
    Candidate best;
    while (true) {
      while (next_dir < dirs.size() && (queue.empty() || !beats_rest(queue.top()))) add_direction(dirs[next_dir++], multi);
      if (queue.empty()) {
        if (!multi && !H_.linear_only) {   // linear: fall back to subassemblies
          multi = true;
          for (std::size_t k = 0; k < next_dir; ++k) add_direction(dirs[k], true);
          if (!queue.empty() || next_dir < dirs.size()) continue;
        }
        break;
      }
      if (checks >= kMaxChecks) break;
      Candidate c = queue.top();
      queue.pop();
      // linear: before settling for moving the largest part or a subassembly, let the subassemblies compete.
      if (!multi && !H_.linear_only && (c.score[0] == 1 || c.moving.size() > 1)) {
        multi = true;
        for (std::size_t k = 0; k < next_dir; ++k) add_direction(dirs[k], true);
        queue.push(c);
        continue;
      }
      if (!c.derived) {
        auto dv = derive(L, c.d, c.moving);
        if (dv.size() == 1 && key_of(dv[0].first) == key_of(c.d) && dv[0].second == c.moving) {
          c.derived = true;
        } else {
          for (auto& [dd, MM] : dv) {
            if (!linear_ok(L, MM)) continue;
            if (!(key_of(dd) == key_of(c.d) && MM == c.moving) && !tried.insert({key_of(dd), MM}).second) continue;
            queue.push({score(L, dd, MM, seq++), dd, MM, true});
          }
          continue;
        }
      }
      ++checks;
      if (extended(L, c.d, c.moving).empty()) {
        found = true;
        best = c;
        break;
      }
      // Rejected: the extended closure along d, and directions inside the cells around d.
      auto M2 = extended_closure(L, c.d, c.moving);
      if (static_cast<int>(M2.size()) < m) push(c.d, M2);
      if (cells_left > 0 && !is_axis(c.d) && celled.insert(key_of(c.d)).second) {
        --cells_left;
        for (const Vec3& e : cell_directions(P_, L.cs, c.d))
          if (allowed(e)) {
            cell_dirs.push_back(e);
            add_direction(e, multi);
          }
      }
    }

    if (!found) {
      infeasible_ = true;
      std::vector<Vec3> all_dirs = dirs;
      all_dirs.insert(all_dirs.end(), cell_dirs.begin(), cell_dirs.end());
      std::string why = lock_reason(L, all_dirs);
      if (checks >= kMaxChecks)
        why += "; (the search stopped after " + std::to_string(kMaxChecks) + " extended checks of this subassembly)";
      plan_.locked.push_back({names(L.S), why});
      if (S_.verbose >= 1)
        std::fprintf(stderr, "asmplan-plan: cannot split {%s}\n", join_names(names(L.S)).c_str());
      TreeNode leaf;
      leaf.parts = names(L.S);
      return leaf_decision(std::move(leaf));
    }

    // Accept (best.d, best.moving): the moving side leaves along d; in assembly order it arrives along -d.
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

  TreeNode solve_node(const PartSet& S) {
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

  // ---------------------------------------------------------------- why a subassembly is locked
  std::string lock_reason(Local& L, const std::vector<Vec3>& dirs) {
    std::vector<std::string> parts;
    for (const auto& r : L.bind_reasons) parts.push_back("bound: " + r);
    int m = static_cast<int>(L.units.size());
    const Vec3 axes[6] = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
    const std::size_t kMaxUnits = 16;
    for (int u = 0; u < m && static_cast<std::size_t>(u) < kMaxUnits; ++u) {
      std::string who = join_names(names(L.units[u]), 4);
      // Directions along which u alone is free of its contacts.
      const Vec3* free_dir = nullptr;
      std::vector<std::pair<int, int>> blocked_ext;
      Vec3 chosen;
      for (const Vec3& d : dirs) {
        if (!geo(L, d)[u].empty()) continue;
        auto bad = extended(L, d, {u}, false);
        if (!free_dir) {
          chosen = d;
          free_dir = &chosen;
          blocked_ext = bad;
        }
        if (bad.empty()) {
          chosen = d;
          free_dir = &chosen;
          blocked_ext.clear();
          break;
        }
      }
      if (!free_dir) {
        std::string s = who + " is held by its contacts (no direction frees it):";
        for (const Vec3& d : axes) {
          std::vector<std::string> by;
          for (int v : geo(L, d)[u]) by.push_back(join_names(names(L.units[v]), 3));
          s += " along " + direction_name(d) + " by " + (by.empty() ? std::string("nothing") : join_names(by, 6)) + ";";
        }
        s.pop_back();
        parts.push_back(s);
      } else if (!blocked_ext.empty()) {
        auto [i, j] = blocked_ext.front();
        std::string s = who + " can start to move along " + direction_name(*free_dir) + " but hits " + P_.names[j];
        double dist = 0;
        Vec3 at;
        if (X_.detail && X_.detail(i, j, *free_dir, dist, at))
          s += " after " + fmt("%.4g", dist) + " mm at " + point_name(at);
        parts.push_back(s);
      } else {
        std::string s = who + " could leave along " + direction_name(*free_dir) + " alone, but ";
        if (u == L.base_unit) s += "it is the base part";
        else if (!L.rule[u].empty()) {
          std::vector<std::string> after;
          for (int v : L.rule[u]) after.push_back(join_names(names(L.units[v]), 3));
          s += "the precedence rules require it to be assembled before " + join_names(after, 6);
        } else if (H_.linear_only || H_.connected) {
          s += "the rest would not stay connected" + std::string(H_.allowed_insertion ? " or the direction is not allowed" : "");
        } else {
          s += "no rule allows it";
        }
        parts.push_back(s);
      }
    }
    if (static_cast<std::size_t>(m) > kMaxUnits) parts.push_back("... (" + std::to_string(m) + " units in all)");
    std::string out;
    for (const auto& s : parts) out += (out.empty() ? "" : "; ") + s;
    return out;
  }
};

}  // namespace

Plan plan_assembly(const Problem& p, const Hooks& hooks, const ExtendedCheck& check, const PlanSettings& s) {
  Planner planner(p, hooks, check, s);
  return planner.run();
}

}  // namespace asmplan::ndbg
