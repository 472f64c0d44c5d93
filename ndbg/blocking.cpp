// Blocking constraints from contact patches (paper, 4.3) and the infinitesimal directional blocking graph
// G(d) (paper, 3 and 6.2): a patch with normal n (from b into a) gives the arc a -> b when n . d < -eps and
// b -> a when n . d > eps. Normals are clustered first, so a tessellated surface does not flood the
// arrangement of great circles with slivers. Edge and point contacts give weak constraints, whose arcs
// count only where the geometry confirms them (docs/blocking-rule.md). Also Tarjan's strong components
// and closures of G(d).
#include "ndbg/ndbg.h"
#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

namespace asmplan::ndbg {

namespace {
int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Adds a patch's points to a constraint's, skipping points within 1e-6 mm of one already there.
void add_points(std::vector<Vec3>& to, const std::vector<Vec3>& from) {
  for (const Vec3& q : from) {
    if (!q.allFinite()) continue;
    bool dup = false;
    for (const Vec3& r : to)
      if ((r - q).squaredNorm() < 1e-12) dup = true;
    if (!dup) to.push_back(q);
  }
}

// At most kMaxConstraintPoints points, by farthest-point selection from the first one (deterministic):
// the extreme points of a contact matter for the rigid-motion test, the inner ones hardly.
void bound_points(std::vector<Vec3>& pts) {
  if (pts.size() <= kMaxConstraintPoints) return;
  std::vector<Vec3> out = {pts[0]};
  std::vector<double> d(pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k) d[k] = (pts[k] - pts[0]).squaredNorm();
  while (out.size() < kMaxConstraintPoints) {
    std::size_t far = static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin());
    out.push_back(pts[far]);
    for (std::size_t k = 0; k < pts.size(); ++k) d[k] = std::min(d[k], (pts[k] - pts[far]).squaredNorm());
  }
  pts = std::move(out);
}

// An insertion (contacts.json; issue 22): the inserted part A goes into its host B along d and leaves it along
// -d only, as a peg in a blind hole: B blocks A along every direction but -d (the constraint of normal -d, the
// hole's bottom, and four of normals orthogonal to d, its sides). The contact points are the corners of the
// box where the two parts' boxes overlap, for the rigid-motion test.
template <class Add>
void insertion_constraints(const Interference& in, const std::vector<Aabb>& boxes, Add add) {
  int A = in.inserted, B = in.host();
  Vec3 out = -in.direction.normalized();
  Vec3 e1 = out.unitOrthogonal(), e2 = out.cross(e1);
  Aabb ov;
  ov.min = boxes[A].min.cwiseMax(boxes[B].min);
  ov.max = boxes[A].max.cwiseMin(boxes[B].max);
  std::vector<Vec3> corners;
  for (int k = 0; k < 8; ++k)
    corners.push_back(Vec3(k & 1 ? ov.max.x() : ov.min.x(), k & 2 ? ov.max.y() : ov.min.y(),
                           k & 4 ? ov.max.z() : ov.min.z()));
  // The constraint's pair is (lower id, higher id) with the normal from b into a: from B into A when A < B.
  auto block = [&](const Vec3& n_from_b_into_a) {
    if (A < B) add(A, B, n_from_b_into_a, false, corners);
    else add(B, A, -n_from_b_into_a, false, corners);
  };
  for (const Vec3& n : {out, e1, Vec3(-e1), e2, Vec3(-e2)}) block(n);
}
}  // namespace

Problem make_problem(const Assembly& a, const ContactSet& c, const ProblemSettings& s) {
  Problem p;
  int n = static_cast<int>(a.parts.size());
  for (int k = 0; k < n; ++k) {
    if (a.parts[k].id != k)
      throw InputError("assembly: part \"" + a.parts[k].name + "\" has id " + std::to_string(a.parts[k].id) +
                       ", expected " + std::to_string(k));
    p.names.push_back(a.parts[k].name);
    p.volume.push_back(a.parts[k].volume);
    p.boxes.push_back(a.parts[k].box);
  }
  auto check_id = [&](int id, const std::string& name) {
    if (id < 0 || id >= n)
      throw InputError("contacts: part \"" + name + "\" (id " + std::to_string(id) + ") is not in the assembly");
  };
  double cos_c = std::cos(s.cluster_angle_deg * M_PI / 180.0);
  p.eps = std::sin(s.cluster_angle_deg * M_PI / 180.0) + 1e-9;
  std::map<std::tuple<int, int, int>, std::size_t> seen;   // (a, b, cluster) -> index into constraints
  p.contact_adj.assign(n, {});
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  p.unit_reason.assign(n, "");
  auto cluster_of = [&](const Vec3& nn) {
    for (std::size_t k = 0; k < p.normals.size(); ++k)
      if (p.normals[k].dot(nn) >= cos_c) return static_cast<int>(k);
    p.normals.push_back(nn);
    return static_cast<int>(p.normals.size()) - 1;
  };
  // One constraint per pair and cluster: edge and point contacts are weak; a face patch of the same pair and
  // cluster makes it hard.
  auto add_constraint = [&](int ia, int ib, const Vec3& nn, bool weak, const std::vector<Vec3>& points) {
    int cl = cluster_of(nn);
    auto [it, fresh] = seen.emplace(std::make_tuple(ia, ib, cl), p.constraints.size());
    if (fresh) p.constraints.push_back({ia, ib, p.normals[cl], cl, weak, {}});
    else if (!weak) p.constraints[it->second].weak = false;
    add_points(p.constraints[it->second].points, points);
    if (p.constraints[it->second].points.size() > 8 * kMaxConstraintPoints) bound_points(p.constraints[it->second].points);
  };
  for (const auto& pair : c.pairs) {
    check_id(pair.a, pair.a_name);
    check_id(pair.b, pair.b_name);
    if (pair.a == pair.b) continue;
    if (!pair.patches.empty()) {
      p.contact_adj[pair.a].push_back(pair.b);
      p.contact_adj[pair.b].push_back(pair.a);
    }
    for (const auto& patch : pair.patches) {
      double len = patch.normal.norm();
      if (!(len > 1e-12) || !std::isfinite(len)) continue;
      add_constraint(pair.a, pair.b, patch.normal / len, patch.type == "edge" || patch.type == "point", patch.points);
    }
  }
  for (const auto& in : c.interferences) {
    check_id(in.a, in.a_name);
    check_id(in.b, in.b_name);
    if (in.a == in.b) continue;
    p.contact_adj[in.a].push_back(in.b);   // overlapping parts touch, joined or inserted
    p.contact_adj[in.b].push_back(in.a);
    if (in.inserted >= 0) {
      insertion_constraints(in, p.boxes, add_constraint);
      continue;
    }
    if (c.interference_policy != "join") continue;
    int ra = find_root(parent, in.a), rb = find_root(parent, in.b);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
    char buf[256];
    if (in.is_sealed())
      std::snprintf(buf, sizeof buf, "%s lies in a closed void of %s at (%.4g, %.4g, %.4g): moulded or sealed in",
                    (in.sealed == in.a ? in.a_name : in.b_name).c_str(), (in.sealed == in.a ? in.b_name : in.a_name).c_str(),
                    in.at.x(), in.at.y(), in.at.z());
    else
      std::snprintf(buf, sizeof buf, "%s and %s interfere by %.3g mm at (%.4g, %.4g, %.4g)", in.a_name.c_str(),
                    in.b_name.c_str(), in.depth, in.at.x(), in.at.y(), in.at.z());
    for (int id : {in.a, in.b}) {
      if (!p.unit_reason[id].empty()) p.unit_reason[id] += "; ";
      p.unit_reason[id] += buf;
    }
  }
  for (auto& con : p.constraints) bound_points(con.points);
  p.unit.resize(n);
  for (int k = 0; k < n; ++k) p.unit[k] = find_root(parent, k);
  for (auto& adj : p.contact_adj) {
    std::sort(adj.begin(), adj.end());
    adj.erase(std::unique(adj.begin(), adj.end()), adj.end());
  }
  p.up = a.up.norm() > 0 ? Vec3(a.up.normalized()) : Vec3::UnitZ();
  p.axes = {p.up, Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  for (const auto& d : a.rules.allowed_directions)
    if (d.norm() > 1e-12) p.extra_directions.push_back(-d.normalized());   // removal = -insertion
  return p;
}

int constraint_arc(const Problem& p, const Constraint& c, const Vec3& d, const ConfirmBlock& confirm) {
  double s = c.n.dot(d);
  if (s < -p.eps) return !c.weak || !confirm || confirm(c.a, c.b, d) ? 1 : 0;
  if (s > p.eps) return !c.weak || !confirm || confirm(c.b, c.a, d) ? -1 : 0;
  return 0;
}

void use_weak_rule(Problem& p, ExtendedCheck& check, ConfirmBlock confirm) {
  p.weak_confirmed = static_cast<bool>(confirm);
  check.confirm = std::move(confirm);
}

Digraph infinitesimal_dbg(const Problem& p, const Vec3& d, const ConfirmBlock& confirm) {
  Digraph g(p.size());
  for (const auto& c : p.constraints) {
    int arc = constraint_arc(p, c, d, confirm);
    if (arc > 0) g[c.a].push_back(c.b);
    else if (arc < 0) g[c.b].push_back(c.a);
  }
  for (auto& adj : g) {
    std::sort(adj.begin(), adj.end());
    adj.erase(std::unique(adj.begin(), adj.end()), adj.end());
  }
  return g;
}

std::vector<int> strong_components(const Digraph& g, int* count) {
  // Iterative Tarjan.
  int n = static_cast<int>(g.size());
  std::vector<int> index(n, -1), low(n, 0), comp(n, -1), stack;
  std::vector<char> on(n, 0);
  std::vector<std::pair<int, std::size_t>> call;
  int next = 0, ncomp = 0;
  for (int s = 0; s < n; ++s) {
    if (index[s] >= 0) continue;
    call.push_back({s, 0});
    index[s] = low[s] = next++;
    stack.push_back(s);
    on[s] = 1;
    while (!call.empty()) {
      auto& [v, k] = call.back();
      if (k < g[v].size()) {
        int w = g[v][k++];
        if (index[w] < 0) {
          index[w] = low[w] = next++;
          stack.push_back(w);
          on[w] = 1;
          call.push_back({w, 0});
        } else if (on[w]) {
          low[v] = std::min(low[v], index[w]);
        }
      } else {
        if (low[v] == index[v]) {
          while (true) {
            int w = stack.back();
            stack.pop_back();
            on[w] = 0;
            comp[w] = ncomp;
            if (w == v) break;
          }
          ++ncomp;
        }
        int done = v;
        call.pop_back();
        if (!call.empty()) low[call.back().first] = std::min(low[call.back().first], low[done]);
      }
    }
  }
  if (count) *count = ncomp;
  return comp;
}

std::vector<int> closure(const Digraph& g, const std::vector<int>& from) {
  std::vector<char> mark(g.size(), 0);
  std::vector<int> todo, out;
  for (int v : from)
    if (!mark[v]) {
      mark[v] = 1;
      todo.push_back(v);
    }
  while (!todo.empty()) {
    int v = todo.back();
    todo.pop_back();
    out.push_back(v);
    for (int w : g[v])
      if (!mark[w]) {
        mark[w] = 1;
        todo.push_back(w);
      }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string direction_name(const Vec3& d) {
  static const char* axis = "XYZ";
  for (int k = 0; k < 3; ++k) {
    if (std::fabs(std::fabs(d[k]) - 1.0) < 1e-9) return std::string(d[k] > 0 ? "+" : "-") + axis[k];
  }
  char buf[96];
  auto c = [](double x) { return std::fabs(x) < 5e-5 ? 0.0 : x; };
  std::snprintf(buf, sizeof buf, "(%.4g, %.4g, %.4g)", c(d.x()), c(d.y()), c(d.z()));
  return buf;
}

}  // namespace asmplan::ndbg
