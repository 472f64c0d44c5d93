// The user rules (paper, 8.1 and 8.5): the contact graph and its components, allowed directions,
// precedence and its cycles, the base part and the required subassemblies.
#include "constraints/internal.h"
#include "geom/tri_tree.h"

#include <algorithm>
#include <functional>

namespace asmplan::constraints::detail {

// The contact graph (patches and interferences) and the interference partners of every part.
void contact_graph(Builder& B) {
  B.touches.assign(B.n, {});
  B.interferes.assign(B.n, {});
  auto ok = [&](int p, int q) { return p >= 0 && q >= 0 && p < B.n && q < B.n && p != q; };
  for (const auto& p : B.contacts.pairs) {
    if (!ok(p.a, p.b)) continue;
    B.touches[p.a].push_back(p.b);
    B.touches[p.b].push_back(p.a);
  }
  for (const auto& x : B.contacts.interferences) {
    if (!ok(x.a, x.b)) continue;
    B.touches[x.a].push_back(x.b);
    B.touches[x.b].push_back(x.a);
    B.interferes[x.a].push_back(x.b);
    B.interferes[x.b].push_back(x.a);
  }
  for (auto& t : B.touches) t = sorted_unique(t);
  for (auto& t : B.interferes) t = sorted_unique(t);
}

namespace {

// The gap between two parts: the least distance from a vertex of one to the surface of the other (an
// upper bound on the true gap, exact where a vertex faces a face).
double part_gap(const Mesh& a, const Mesh& b) {
  double best = std::numeric_limits<double>::infinity();
  for (int side = 0; side < 2; ++side) {
    const Mesh& from = side ? b : a;
    const Mesh& to = side ? a : b;
    TriTree t = build_tri_tree(to);
    for (const auto& v : from.vertices) best = std::min(best, distance_to_mesh(to, t, v));
  }
  return best;
}

// The closest pair of parts in different pieces of the contact graph and their gap (issue 29): among
// the 8 pairs whose boxes are closest, the least part_gap.
std::string closest_pieces(const Builder& B, const std::vector<std::vector<int>>& comps) {
  std::vector<int> piece(B.n, -1);
  for (std::size_t c = 0; c < comps.size(); ++c)
    for (int p : comps[c]) piece[p] = static_cast<int>(c);
  std::vector<std::tuple<double, int, int>> near;
  for (int i = 0; i < B.n; ++i)
    for (int j = i + 1; j < B.n; ++j) {
      if (piece[i] < 0 || piece[j] < 0 || piece[i] == piece[j]) continue;
      const Aabb &a = B.ctx->cache->box(i), &b = B.ctx->cache->box(j);
      Vec3 gap = (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(Vec3::Zero());
      near.emplace_back(gap.norm(), i, j);
    }
  if (near.empty()) return "";
  std::size_t keep = std::min<std::size_t>(8, near.size());
  std::partial_sort(near.begin(), near.begin() + static_cast<long>(keep), near.end());
  double best = std::numeric_limits<double>::infinity();
  int bi = -1, bj = -1;
  for (std::size_t k = 0; k < keep; ++k) {
    auto [box_gap, i, j] = near[k];
    if (box_gap >= best) break;
    double g = part_gap(B.meshes[i], B.meshes[j]);
    if (g < best) best = g, bi = i, bj = j;
  }
  if (bi < 0) return "";
  return "; the closest pieces are " + B.a.parts[bi].name + " and " + B.a.parts[bj].name + ", " + fmt("%.3g", best) +
         " mm apart (contact tolerance " + fmt("%.3g", B.tol) + " mm): if they touch in the real product, "
         "\"settings\": {\"contact_tolerance\": " + fmt("%.3g", best * 1.25) + "} in product.json closes the gap";
}

}  // namespace

// Base part, allowed directions, precedence (checked for cycles).
void user_rules(Builder& B, ndbg::Hooks& hooks) {
  const Assembly& a = B.a;
  hooks.connected = true;
  hooks.linear_only = a.rules.linear_only;
  if (!a.rules.base_part.empty()) hooks.base_part = B.part_id(a.rules.base_part, "rules.base_part");
  for (std::size_t k = 0; k < a.rules.allowed_directions.size(); ++k) {
    const Vec3& d = a.rules.allowed_directions[k];
    if (!(d.norm() > 1e-12) || !d.allFinite())
      throw InputError(where_rules() + "rules.allowed_directions[" + std::to_string(k) + "]: a direction must be a non-zero vector, got " + fmt(d));
    B.ctx->allowed.push_back(d.normalized());
  }
  for (std::size_t k = 0; k < a.rules.precedence.size(); ++k) {
    const auto& [x, y] = a.rules.precedence[k];
    std::string rule = "rules.precedence[" + std::to_string(k) + "] (" + x + " before " + y + ")";
    int ix = B.part_id(x, rule), iy = B.part_id(y, rule);
    if (ix == iy) throw InputError(where_rules() + rule + ": a part cannot come before itself");
    hooks.precedence.emplace_back(ix, iy);
  }
  if (auto cycle = precedence_cycle(B.n, hooks.precedence); !cycle.empty()) {
    std::string s;
    for (std::size_t k = 0; k < cycle.size(); ++k) s += (k ? " before " : "") + B.ctx->names[cycle[k]];
    throw InputError(where_rules() + "rules.precedence: contradictory precedence, a cycle: " + s);
  }
}

// Required subassemblies (each connected in the contact graph) and a warning when the product is not.
void required_subassemblies(Builder& B) {
  const auto& names = B.ctx->names;
  for (std::size_t k = 0; k < B.a.subassemblies.size(); ++k) {
    const auto& r = B.a.subassemblies[k];
    std::string rule = "subassemblies[" + std::to_string(k) + "] \"" + r.name + "\"";
    if (r.parts.empty()) throw InputError(where_rules() + rule + ": a required subassembly needs parts");
    ndbg::RequiredGroup g;
    g.name = r.name;
    for (const auto& p : r.parts) g.parts.push_back(B.part_id(p, rule));
    g.parts = sorted_unique(g.parts);
    auto comps = contact_components(B.contacts, g.parts);
    if (comps.size() > 1) {
      std::string pieces;
      for (std::size_t c = 0; c < comps.size(); ++c) pieces += (c ? "} and {" : "{") + join_names(comps[c], names);
      throw InputError(where_rules() + rule + ": the required subassembly is not connected in the contact graph: " +
                       pieces + "} touch nowhere");
    }
    B.ctx->required.push_back(g);
  }
  auto comps = contact_components(B.contacts, B.others_all);
  if (comps.size() > 1) {
    std::vector<int> first(comps[0].begin(), comps[0].begin() + std::min<std::size_t>(comps[0].size(), 5));
    B.warnings.push_back("the product is not connected in the contact graph: " + std::to_string(comps.size()) +
                         " pieces (the first holds " + std::to_string(comps[0].size()) + " parts: " +
                         join_names(first, names) + (comps[0].size() > 5 ? ", ..." : "") +
                         "), planned separately and then brought together" + closest_pieces(B, comps));
    B.disconnected_said = true;   // the planner's own warning (ndbg) would repeat it
  }
}

}  // namespace asmplan::constraints::detail

namespace asmplan::constraints {

using detail::sorted_unique;

std::vector<std::vector<int>> contact_components(const ContactSet& contacts, const std::vector<int>& parts) {
  std::vector<int> ps = sorted_unique(parts);
  std::map<int, int> index;
  for (std::size_t k = 0; k < ps.size(); ++k) index[ps[k]] = static_cast<int>(k);
  std::vector<int> parent(ps.size());
  for (std::size_t k = 0; k < ps.size(); ++k) parent[k] = static_cast<int>(k);
  std::function<int(int)> root = [&](int x) { return parent[x] == x ? x : parent[x] = root(parent[x]); };
  auto link = [&](int a, int b) {
    auto ia = index.find(a), ib = index.find(b);
    if (ia == index.end() || ib == index.end()) return;
    int ra = root(ia->second), rb = root(ib->second);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  };
  for (const auto& p : contacts.pairs) link(p.a, p.b);
  for (const auto& x : contacts.interferences) link(x.a, x.b);   // overlapping parts (joined or not) touch
  std::map<int, std::vector<int>> groups;
  for (std::size_t k = 0; k < ps.size(); ++k) groups[root(static_cast<int>(k))].push_back(ps[k]);
  std::vector<std::vector<int>> out;
  for (auto& [r, g] : groups) out.push_back(g);
  std::sort(out.begin(), out.end());
  return out;
}

bool direction_allowed(const Vec3& d, const std::vector<Vec3>& allowed, double angle_deg) {
  if (allowed.empty()) return true;
  double c = std::cos(angle_deg * M_PI / 180);
  Vec3 u = d.normalized();
  for (const auto& a : allowed)
    if (a.norm() > 0 && u.dot(a.normalized()) >= c - 1e-12) return true;
  return false;
}

std::vector<int> precedence_cycle(int n, const std::vector<std::pair<int, int>>& precedence) {
  std::vector<std::vector<int>> next(n);
  for (const auto& [a, b] : precedence)
    if (a >= 0 && b >= 0 && a < n && b < n) next[a].push_back(b);
  for (auto& v : next) v = sorted_unique(v);
  std::vector<int> state(n, 0), stack;   // 0 new, 1 on the stack, 2 done
  std::vector<int> cycle;
  std::function<bool(int)> dfs = [&](int u) {
    state[u] = 1;
    stack.push_back(u);
    for (int v : next[u]) {
      if (state[v] == 1) {
        auto it = std::find(stack.begin(), stack.end(), v);
        cycle.assign(it, stack.end());
        cycle.push_back(v);
        return true;
      }
      if (state[v] == 0 && dfs(v)) return true;
    }
    stack.pop_back();
    state[u] = 2;
    return false;
  };
  for (int u = 0; u < n; ++u)
    if (state[u] == 0 && dfs(u)) return cycle;
  return {};
}

}  // namespace asmplan::constraints
