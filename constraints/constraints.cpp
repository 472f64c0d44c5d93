// Constraints folded into the DBGs (paper, section 8): required subassemblies and tool access become
// bindings (bidirectional arcs), fasteners are partitioned out and placed right after their fastened parts
// meet (8.4), user rules restrict directions and order. Geometry is evaluated once per fastener and tool
// pose as blocker sets over all parts, so every query for a subassembly S is set arithmetic (8.2).
#include "constraints/constraints.h"

#include "constraints/access.h"
#include "constraints/fastener_shape.h"
#include "contacts/sweep.h"
#include "core/error.h"
#include "core/io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <set>

namespace asmplan::constraints {
namespace {

constexpr int kAngles = 24;          // tool orientations about its axis: every 15 degrees
constexpr double kAngleStep = 360.0 / kAngles;

std::string where_rules() { return std::string(kAssemblyFile) + ": manifest rule "; }

std::string fmt(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", std::abs(x) < 5e-10 ? 0.0 : x);
  return buf;
}
std::string fmt(const Vec3& v) { return "(" + fmt(v.x()) + ", " + fmt(v.y()) + ", " + fmt(v.z()) + ")"; }

std::string join_names(const std::vector<int>& ids, const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t k = 0; k < ids.size(); ++k) s += (k ? ", " : "") + names[ids[k]];
  return s;
}

std::vector<int> sorted_unique(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

bool contains(const std::vector<int>& sorted, int x) { return std::binary_search(sorted.begin(), sorted.end(), x); }

// A tool at one pose on its target, with the parts it collides with at each swing angle.
struct ToolOption {
  const Tool* tool = nullptr;
  ToolPose pose;
  std::vector<std::vector<int>> blockers;   // per angle (one entry for an axisymmetric tool)
  // per way in (Engagement::approach), per angle: the parts the tool passes on its way to the pose
  std::vector<std::vector<std::vector<int>>> approach;
  int window = 1;                           // consecutive angles the swing needs
};

// F(S): some start angle from which the whole swing collides with no part of S outside the targets.
// On failure `obstructing` gets the parts of the least obstructed swing.
bool feasible(const ToolOption& o, const std::vector<char>& in_s, const std::vector<char>& in_t,
              std::vector<int>* obstructing) {
  const int n = static_cast<int>(o.blockers.size());
  auto bad = [&](int a) {
    for (int j : o.blockers[a % n])
      if (in_s[j] && !in_t[j]) return true;
    return false;
  };
  const int w = std::min(o.window, n);
  std::vector<char> angle_bad(n);
  for (int a = 0; a < n; ++a) angle_bad[a] = bad(a);
  // The tool gets to its pose at the swing's start angle along one of its ways in.
  auto way_in = [&](int a, std::vector<int>* obstructing) {
    if (o.approach.empty()) return true;
    std::vector<int> least;
    bool have = false;
    for (const auto& per_angle : o.approach) {
      std::vector<int> s;
      for (int j : per_angle[a % per_angle.size()])
        if (in_s[j] && !in_t[j]) s.push_back(j);
      if (s.empty()) return true;
      if (!have || s.size() < least.size()) { least = s; have = true; }
    }
    if (obstructing) *obstructing = least;
    return false;
  };
  for (int a0 = 0; a0 < n; ++a0) {
    bool ok = true;
    for (int k = 0; k < w && ok; ++k) ok = !angle_bad[(a0 + k) % n];
    if (ok && way_in(a0, nullptr)) return true;
  }
  if (obstructing) {
    std::vector<int> best;
    bool have = false;
    for (int a0 = 0; a0 < n; ++a0) {
      std::vector<int> s;
      for (int k = 0; k < w; ++k)
        for (int j : o.blockers[(a0 + k) % n])
          if (in_s[j] && !in_t[j]) s.push_back(j);
      std::vector<int> in_way;
      way_in(a0, &in_way);
      s.insert(s.end(), in_way.begin(), in_way.end());
      s = sorted_unique(s);
      if (!have || s.size() < best.size()) { best = s; have = true; }
    }
    *obstructing = best;
  }
  return false;
}

struct DirOption {
  Vec3 removal = Vec3::Zero();     // unit; insertion is -removal
  std::vector<int> path;           // parts the fastener's translation along `removal` collides with
  std::vector<ToolOption> tools;   // candidate tools at this end, preference order
};

struct FastenerInfo {
  int part = -1;
  bool declared = false;
  std::string found_by, why, head;
  double size = 0;
  FastenerShape shape;
  std::vector<int> touches;        // parts in contact
  std::vector<int> fastens;        // non-fastener parts, sorted
  std::vector<int> depends;        // touching fasteners that go in before it (a nut's bolt), sorted
  std::vector<int> nuts;           // rings threaded on its tip side (they go in after it)
  std::vector<int> targets;        // the part and what it depends on (a nut's bolt, a washer under the
                                   // head): the only parts its tool may touch
  std::vector<const Tool*> tools;  // declared (one) or matched
  std::vector<DirOption> dirs;
};

struct DeclaredUse {
  const Tool* tool = nullptr;
  std::vector<int> targets;        // sorted
  ToolOption option;
};

struct Context {
  std::vector<std::string> names;
  std::vector<FastenerInfo> fasteners;
  std::vector<int> fastener_of;    // part id -> index into fasteners, or -1
  std::vector<DeclaredUse> uses;
  std::vector<ndbg::RequiredGroup> required;
  std::vector<Vec3> allowed;
  double allowed_angle_deg = 5;
};

std::vector<char> membership(std::size_t n, const std::vector<int>& s) {
  std::vector<char> m(n, 0);
  for (int x : s)
    if (x >= 0 && static_cast<std::size_t>(x) < n) m[x] = 1;
  return m;
}

ToolOption make_option(GeometryCache& cache, const Tool& tool, const ToolPose& pose, double margin,
                       const std::vector<int>& candidates) {
  ToolOption o;
  o.tool = &tool;
  o.pose = pose;
  const double reach = cache.product_box().diagonal() + tool.box.diagonal() + 1;
  std::vector<Tool> ways;
  for (const auto& u : tool.engage.approach) ways.push_back(approach_envelope(tool, u, reach));
  o.approach.resize(ways.size());
  const bool round = tool_is_axisymmetric(tool);
  for (std::size_t w = 0; w < ways.size(); ++w) {
    const bool round_way = round && tool.engage.approach[w].isApprox(Vec3::UnitZ());
    for (int a = 0; a < (round_way ? 1 : kAngles); ++a)
      o.approach[w].push_back(tool_blockers(cache, ways[w], pose.turned(a * kAngleStep), margin, candidates));
  }
  if (round) {
    o.blockers.push_back(tool_blockers(cache, tool, pose, margin, candidates));
    o.window = 1;
    return o;
  }
  for (int a = 0; a < kAngles; ++a)
    o.blockers.push_back(tool_blockers(cache, tool, pose.turned(a * kAngleStep), margin, candidates));
  o.window = tool.engage.swing_deg <= 0 ? 1 : std::min(kAngles, static_cast<int>(std::ceil(tool.engage.swing_deg / kAngleStep - 1e-9)) + 1);
  return o;
}

// Tool pose at the end of the fastener along `r`: on its axis, at its extreme vertex along r.
ToolPose pose_at_end(const Mesh& m, const FastenerShape& s, const Vec3& r) {
  double t = -std::numeric_limits<double>::infinity();
  for (const auto& v : m.vertices) t = std::max(t, (v - s.center).dot(r));
  ToolPose p;
  p.origin = s.center + t * r;
  p.z = r;
  p.x = r.unitOrthogonal();
  return p;
}

const std::vector<std::string>& fastener_words() {
  static const std::vector<std::string> w = {"screw", "setscrew", "capscrew", "woodscrew", "bolt", "nut",
                                             "locknut", "hexnut", "wingnut", "washer", "rivet", "pin",
                                             "dowel", "stud", "clip", "circlip", "fastener", "shcs", "bhcs",
                                             "fhcs"};
  return w;
}

}  // namespace

// ------------------------------------------------------------------------------------------ names

std::vector<std::string> name_tokens(const std::string& name) {
  std::vector<std::string> out;
  std::string cur;
  auto flush = [&] { if (!cur.empty()) out.push_back(cur); cur.clear(); };
  for (std::size_t i = 0; i < name.size(); ++i) {
    unsigned char c = static_cast<unsigned char>(name[i]);
    if (!std::isalnum(c)) { flush(); continue; }
    if (!cur.empty()) {
      unsigned char p = static_cast<unsigned char>(name[i - 1]);
      bool boundary = (std::isdigit(c) != 0) != (std::isdigit(p) != 0) ||
                      (std::isupper(c) && std::islower(p)) ||
                      (std::isupper(c) && std::isupper(p) && i + 1 < name.size() &&
                       std::islower(static_cast<unsigned char>(name[i + 1])));
      if (boundary) flush();
    }
    cur += static_cast<char>(std::tolower(c));
  }
  flush();
  return out;
}

std::string fastener_word(const std::string& name) {
  const auto& words = fastener_words();
  for (const auto& t : name_tokens(name)) {
    for (const auto& w : words) {
      if (t == w) return w;
      if (t.size() == w.size() + 1 && t.back() == 's' && t.compare(0, w.size(), w) == 0) return w;
      if (w == "nut" && t == "nuts") return w;
    }
  }
  return "";
}

std::string head_hint(const std::string& name) {
  std::set<std::string> t;
  for (auto& x : name_tokens(name)) t.insert(x);
  auto has = [&](const char* w) { return t.count(w) > 0; };
  if (has("torx")) return "torx";
  if (has("phillips")) return "phillips";
  if (has("pozidriv") || has("pz")) return "pozidriv";
  if (has("slotted")) return "slotted";
  if (has("socket") || has("allen") || has("shcs") || has("bhcs") || has("fhcs")) return "hex_socket";
  std::string w = fastener_word(name);
  if (w == "nut" || w == "locknut" || w == "hexnut" || w == "wingnut") return "hex";
  if (w == "washer") return "washer";
  if (w == "rivet") return "rivet";
  if (w == "pin") return "pin";
  if (w == "dowel") return "dowel";
  if (w == "clip" || w == "circlip") return "clip";
  if (w == "stud") return "plain";
  if (has("hex") && (w == "bolt" || w == "screw")) return "hex";
  return "";
}

// ------------------------------------------------------------------------------------- rules

std::vector<std::vector<int>> contact_components(const ContactSet& contacts, const std::vector<int>& parts) {
  std::vector<int> ps = sorted_unique(parts);
  std::map<int, int> index;
  for (std::size_t k = 0; k < ps.size(); ++k) index[ps[k]] = static_cast<int>(k);
  std::vector<int> parent(ps.size());
  for (std::size_t k = 0; k < ps.size(); ++k) parent[k] = static_cast<int>(k);
  std::function<int(int)> root = [&](int x) { return parent[x] == x ? x : parent[x] = root(parent[x]); };
  for (const auto& p : contacts.pairs) {
    auto ia = index.find(p.a), ib = index.find(p.b);
    if (ia == index.end() || ib == index.end()) continue;
    int ra = root(ia->second), rb = root(ib->second);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  }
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

// ------------------------------------------------------------------------------------ make_hooks

ndbg::Hooks make_hooks(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSet& contacts,
                       const ToolLibrary& library, ConstraintsInfo* info, const ConstraintOptions& opt) {
  const int n = static_cast<int>(a.parts.size());
  if (static_cast<int>(meshes.size()) != n)
    throw InputError(std::string(kMeshStoreFile) + ": holds " + std::to_string(meshes.size()) + " meshes for " +
                     std::to_string(n) + " parts of " + kAssemblyFile);
  auto ctx = std::make_shared<Context>();
  for (const auto& p : a.parts) ctx->names.push_back(p.name);
  ctx->allowed_angle_deg = opt.allowed_angle_deg;
  std::vector<std::string> warnings;
  const double tol = a.tolerance > 0 ? a.tolerance : std::max(1e-6, 1e-4 * a.box().diagonal());

  auto part_id = [&](const std::string& name, const std::string& rule) {
    int id = a.find(name);
    if (id < 0) throw InputError(where_rules() + rule + ": unknown part \"" + name + "\"");
    return id;
  };
  auto tool_named = [&](const std::string& name, const std::string& rule) {
    const Tool* t = library.find(name);
    if (!t) {
      std::string families;
      for (std::size_t k = 0; k < library.families.size(); ++k) families += (k ? ", " : "") + library.families[k];
      throw InputError(where_rules() + rule + ": unknown tool \"" + name + "\" (the " + library.source + " has " +
                       std::to_string(library.tools.size()) + " tools in the families " + families +
                       ", named like hex-key-3, socket-10, phillips-PH2: see docs/tool-library.md)");
    }
    return t;
  };

  // Contact graph: partners of every part.
  std::vector<std::vector<int>> touches(n);
  for (const auto& p : contacts.pairs) {
    if (p.a < 0 || p.b < 0 || p.a >= n || p.b >= n || p.a == p.b) continue;
    touches[p.a].push_back(p.b);
    touches[p.b].push_back(p.a);
  }
  for (auto& t : touches) t = sorted_unique(t);

  // ---- user rules
  ndbg::Hooks hooks;
  hooks.connected = true;
  hooks.linear_only = a.rules.linear_only;
  if (!a.rules.base_part.empty()) hooks.base_part = part_id(a.rules.base_part, "rules.base_part");
  for (std::size_t k = 0; k < a.rules.allowed_directions.size(); ++k) {
    const Vec3& d = a.rules.allowed_directions[k];
    if (!(d.norm() > 1e-12) || !d.allFinite())
      throw InputError(where_rules() + "rules.allowed_directions[" + std::to_string(k) + "]: a direction must be a non-zero vector, got " + fmt(d));
    ctx->allowed.push_back(d.normalized());
  }
  for (std::size_t k = 0; k < a.rules.precedence.size(); ++k) {
    const auto& [x, y] = a.rules.precedence[k];
    std::string rule = "rules.precedence[" + std::to_string(k) + "] (" + x + " before " + y + ")";
    int ix = part_id(x, rule), iy = part_id(y, rule);
    if (ix == iy) throw InputError(where_rules() + rule + ": a part cannot come before itself");
    hooks.precedence.emplace_back(ix, iy);
  }
  if (auto cycle = precedence_cycle(n, hooks.precedence); !cycle.empty()) {
    std::string s;
    for (std::size_t k = 0; k < cycle.size(); ++k) s += (k ? " before " : "") + ctx->names[cycle[k]];
    throw InputError(where_rules() + "rules.precedence: contradictory precedence, a cycle: " + s);
  }
  for (std::size_t k = 0; k < a.subassemblies.size(); ++k) {
    const auto& r = a.subassemblies[k];
    std::string rule = "subassemblies[" + std::to_string(k) + "] \"" + r.name + "\"";
    if (r.parts.empty()) throw InputError(where_rules() + rule + ": a required subassembly needs parts");
    ndbg::RequiredGroup g;
    g.name = r.name;
    for (const auto& p : r.parts) g.parts.push_back(part_id(p, rule));
    g.parts = sorted_unique(g.parts);
    auto comps = contact_components(contacts, g.parts);
    if (comps.size() > 1) {
      std::string pieces;
      for (std::size_t c = 0; c < comps.size(); ++c) pieces += (c ? "} and {" : "{") + join_names(comps[c], ctx->names);
      throw InputError(where_rules() + rule + ": the required subassembly is not connected in the contact graph: " +
                       pieces + "} touch nowhere");
    }
    ctx->required.push_back(g);
  }
  {
    std::vector<int> all(n);
    for (int k = 0; k < n; ++k) all[k] = k;
    auto comps = contact_components(contacts, all);
    if (comps.size() > 1)
      warnings.push_back("the product is not connected in the contact graph: " + std::to_string(comps.size()) +
                         " pieces (the first holds " + std::to_string(comps[0].size()) + " parts: " +
                         join_names(std::vector<int>(comps[0].begin(), comps[0].begin() + std::min<std::size_t>(comps[0].size(), 5)), ctx->names) +
                         (comps[0].size() > 5 ? ", ..." : "") + ")");
  }

  // ---- fasteners: declared, by name, by shape
  GeometryCache cache(meshes);
  std::vector<int> others_all(n);
  for (int k = 0; k < n; ++k) others_all[k] = k;
  std::vector<int> kind(n, 0);   // 0 none, 1 manifest, 2 name, 3 shape candidate
  std::map<int, const FastenerDecl*> decl;
  for (std::size_t k = 0; k < a.fasteners.size(); ++k) {
    const auto& f = a.fasteners[k];
    std::string rule = "fasteners[" + std::to_string(k) + "] (" + f.part + ")";
    int id = part_id(f.part, rule);
    if (a.parts[id].kind_declared && a.parts[id].kind == "part")
      throw InputError(where_rules() + rule + ": part \"" + f.part + "\" is declared of kind \"part\", not a fastener");
    if (decl.count(id)) throw InputError(where_rules() + rule + ": fastener \"" + f.part + "\" is declared twice");
    decl[id] = &f;
    kind[id] = 1;
  }
  for (int p = 0; p < n; ++p) {
    if (kind[p]) continue;
    const Part& part = a.parts[p];
    if (part.kind == "fastener") { kind[p] = 1; continue; }
    if (part.kind_declared && part.kind == "part") continue;
    if (opt.detect_by_name && !fastener_word(part.name).empty()) kind[p] = 2;
  }
  std::vector<FastenerShape> shapes(n);
  std::vector<char> shaped(n, 0);
  auto shape_of = [&](int p) -> const FastenerShape& {
    if (!shaped[p]) { shapes[p] = analyse_fastener_shape(meshes[p]); shaped[p] = 1; }
    return shapes[p];
  };
  const Aabb product = cache.product_box();
  double total_volume = 0;
  for (const auto& m : meshes) total_volume += std::abs(signed_volume(m));
  if (opt.detect_by_shape)
    for (int p = 0; p < n; ++p) {
      if (kind[p] || (a.parts[p].kind_declared && a.parts[p].kind == "part")) continue;
      if (touches[p].size() < 2) continue;
      if (cache.box(p).diagonal() > opt.small_fraction * product.diagonal()) continue;
      if (std::abs(signed_volume(meshes[p])) > opt.small_volume * total_volume) continue;
      const FastenerShape& s = shape_of(p);
      if (!s.valid || !(s.axisymmetric || s.slender)) continue;
      kind[p] = 3;
    }
  // Removal directions of a fastener and the parts its translation to infinity along each hits: the
  // plan stage's exact extended check (contacts/sweep.h), so fastener paths and partitions agree.
  SweepIndex sweeps(meshes, tol);
  std::map<int, std::vector<std::pair<Vec3, std::vector<int>>>> paths;
  auto directions = [&](int p) -> const std::vector<std::pair<Vec3, std::vector<int>>>& {
    auto it = paths.find(p);
    if (it != paths.end()) return it->second;
    const FastenerShape& s = shape_of(p);
    std::vector<Vec3> dirs;
    if (s.valid && s.has_head) dirs.push_back(s.axis);
    else if (s.valid && s.axisymmetric) {
      Vec3 d = s.axis.dot(a.up) >= 0 ? s.axis : Vec3(-s.axis);
      dirs.push_back(d);
      dirs.push_back(-d);
    } else {
      if (s.valid) {   // its own (longest) axis first, then up and down, then the other principal axes
        dirs.push_back(s.axis.dot(a.up) >= 0 ? s.axis : Vec3(-s.axis));
        dirs.push_back(-dirs.back());
      }
      for (Vec3 d : {Vec3(a.up.normalized()), Vec3(-a.up.normalized())}) {
        bool dup = false;
        for (const auto& x : dirs) dup = dup || x.dot(d) > 0.999;
        if (!dup) dirs.push_back(d);
      }
      if (s.valid)
        for (int k = 0; k < 3; ++k) {
          Vec3 e = s.inertia.axes.col(k);
          for (Vec3 d : {e, Vec3(-e)}) {
            bool dup = false;
            for (const auto& x : dirs) dup = dup || x.dot(d) > 0.999;
            if (!dup) dirs.push_back(d);
          }
        }
    }
    std::vector<std::pair<Vec3, std::vector<int>>> out;
    for (const auto& d : dirs) out.emplace_back(d, sweeps.hits(p, d));
    return paths[p] = out;
  };
  // Shape candidates become fasteners when removable along their own axis once the fasteners found so far
  // are out (a bolt held by a nut is found after the nut): a fixpoint over the candidates.
  std::vector<char> is_fastener(n, 0);
  for (int p = 0; p < n; ++p) is_fastener[p] = kind[p] == 1 || kind[p] == 2;
  for (bool changed = true; changed;) {
    changed = false;
    for (int p = 0; p < n; ++p) {
      if (kind[p] != 3 || is_fastener[p]) continue;
      for (const auto& [d, blockers] : directions(p)) {
        if (std::abs(d.dot(shape_of(p).axis)) < 0.999) continue;   // along its own axis only
        bool free = true;
        for (int j : blockers) free = free && is_fastener[j];
        if (free) { is_fastener[p] = 1; changed = true; break; }
      }
    }
  }

  ctx->fastener_of.assign(n, -1);
  for (int p = 0; p < n; ++p) {
    if (!is_fastener[p]) continue;
    FastenerInfo f;
    f.part = p;
    f.declared = kind[p] == 1;
    f.shape = shape_of(p);
    f.touches = touches[p];
    std::string word = fastener_word(a.parts[p].name);
    if (kind[p] == 1) { f.found_by = "manifest"; f.why = "declared in the manifest"; }
    else if (kind[p] == 2) { f.found_by = "name"; f.why = "the name \"" + a.parts[p].name + "\" has the word \"" + word + "\""; }
    else {
      f.found_by = "shape";
      f.why = "small (" + fmt(cache.box(p).diagonal()) + " mm across, product " + fmt(product.diagonal()) + " mm), " +
              f.shape.describe() + ", touches " + std::to_string(f.touches.size()) + " parts, removable along its axis";
    }
    if (kind[p] != 3) f.why += "; shape: " + f.shape.describe();
    const FastenerDecl* d = decl.count(p) ? decl[p] : nullptr;
    f.head = d && !d->head.empty() ? (d->head == "none" ? "plain" : d->head) : "";
    if (!f.head.empty()) {
      const auto& heads = known_head_types();
      if (std::find(heads.begin(), heads.end(), f.head) == heads.end())
        throw InputError(where_rules() + "fasteners (" + a.parts[p].name + "): unknown head type \"" + d->head + "\"");
    }
    if (f.head.empty()) f.head = head_hint(a.parts[p].name);
    if (f.head.empty()) f.head = f.shape.head;
    f.size = d && d->size > 0 ? d->size : f.shape.size;
    ctx->fastener_of[p] = static_cast<int>(ctx->fasteners.size());
    ctx->fasteners.push_back(std::move(f));
  }
  // Order between touching fasteners. Coaxial ones are threaded on each other, which the geometry does
  // not show: a ring (nut, washer) on the tip side of a headed fastener goes in after it, on the head side
  // before it; of two rings on one bolt, the one farther from the joint goes in after the nearer one.
  // Otherwise f goes in after g when f can leave with g present and g cannot leave while f is there.
  auto leaves_without_hitting = [&](int p, int q) {
    for (const auto& [d, blockers] : directions(p))
      if (!std::binary_search(blockers.begin(), blockers.end(), q)) return true;
    return false;
  };
  auto coaxial = [&](const FastenerShape& f, const FastenerShape& g) {
    if (!f.valid || !g.valid || !f.axisymmetric || !g.axisymmetric || std::abs(f.axis.dot(g.axis)) < 0.996) return false;
    Vec3 d = f.center - g.center;
    return (d - d.dot(g.axis) * g.axis).norm() <= 0.25 * std::max({g.shank_radius, f.shank_radius, f.inner_radius}) + tol;
  };
  auto along = [](const FastenerShape& h, const Vec3& p) {   // position along h's axis, 0 mid-length
    return (p - h.center).dot(h.axis) - 0.5 * (h.t_min + h.t_max);
  };
  for (auto& f : ctx->fasteners) {
    const FastenerShape& fs_ = f.shape;
    for (int g : f.touches) {
      if (!is_fastener[g]) continue;
      const FastenerShape& gs = ctx->fasteners[ctx->fastener_of[g]].shape;
      bool after;
      if (coaxial(fs_, gs) && fs_.ring && gs.has_head) {
        after = along(gs, fs_.center) < 0;          // tip side
        if (after) ctx->fasteners[ctx->fastener_of[g]].nuts.push_back(f.part);
      } else if (coaxial(fs_, gs) && gs.ring && fs_.has_head) {
        after = along(fs_, gs.center) > 0;          // g on f's head side: f after g
      } else if (coaxial(fs_, gs) && fs_.ring && gs.ring) {
        const FastenerShape* h = nullptr;           // the headed fastener through both
        for (const auto& o : ctx->fasteners)
          if (o.shape.has_head && coaxial(fs_, o.shape) && coaxial(gs, o.shape)) { h = &o.shape; break; }
        if (!h) continue;
        double tf = along(*h, fs_.center), tg = along(*h, gs.center);
        after = tf < 0 ? tf < tg : tf > tg;         // farther from the joint
      } else {
        after = leaves_without_hitting(f.part, g) && !leaves_without_hitting(g, f.part);
      }
      if (after) f.depends.push_back(g);
    }
  }
  // Fastened parts: declared, else the non-fastener parts it touches and what the fasteners it depends on fasten.
  std::vector<int> state(ctx->fasteners.size(), 0);
  std::function<void(int)> resolve = [&](int k) {
    if (state[k]) return;
    state[k] = 1;   // a dependency cycle stops here
    FastenerInfo& f = ctx->fasteners[k];
    const FastenerDecl* d = decl.count(f.part) ? decl[f.part] : nullptr;
    std::vector<int> fs;
    if (d && !d->fastens.empty()) {
      std::string rule = "fasteners (" + a.parts[f.part].name + ").fastens";
      for (const auto& name : d->fastens) {
        int id = part_id(name, rule);
        if (id == f.part) throw InputError(where_rules() + rule + ": a fastener cannot fasten itself");
        fs.push_back(id);
      }
    } else {
      for (int t : f.touches)
        if (!is_fastener[t]) fs.push_back(t);
      for (int g : f.depends) {
        resolve(ctx->fastener_of[g]);
        const auto& gf = ctx->fasteners[ctx->fastener_of[g]].fastens;
        fs.insert(fs.end(), gf.begin(), gf.end());
      }
    }
    f.fastens = sorted_unique(fs);
    state[k] = 2;
  };
  for (std::size_t k = 0; k < ctx->fasteners.size(); ++k) resolve(static_cast<int>(k));
  // A bolt clamps what its nuts touch too (its shank may pass a clearance hole without touching).
  for (auto& f : ctx->fasteners) {
    const FastenerDecl* d = decl.count(f.part) ? decl[f.part] : nullptr;
    if (d && !d->fastens.empty()) continue;
    std::vector<int> fs = f.fastens;
    for (int nut : f.nuts)
      for (int t : touches[nut])
        if (!is_fastener[t]) fs.push_back(t);
    f.fastens = sorted_unique(fs);
  }
  // A fastener that fastens nothing: an error when declared, else a part after all.
  {
    std::vector<FastenerInfo> kept;
    for (auto& f : ctx->fasteners) {
      if (!f.fastens.empty()) { kept.push_back(std::move(f)); continue; }
      if (f.declared)
        throw InputError(where_rules() + "fasteners (" + a.parts[f.part].name + "): the fastener fastens nothing: it touches no other part and declares no \"fastens\"");
      warnings.push_back("part \"" + a.parts[f.part].name + "\" looks like a fastener (" + f.found_by +
                         ") but touches no part other than fasteners: planned as a part");
      is_fastener[f.part] = 0;
    }
    ctx->fasteners = std::move(kept);
    ctx->fastener_of.assign(n, -1);
    for (std::size_t k = 0; k < ctx->fasteners.size(); ++k) ctx->fastener_of[ctx->fasteners[k].part] = static_cast<int>(k);
    for (auto& f : ctx->fasteners) {
      std::vector<int> dep;
      for (int g : f.depends)
        if (is_fastener[g]) dep.push_back(g);
      f.depends = sorted_unique(dep);
      std::vector<int> t = f.depends;
      t.push_back(f.part);
      f.targets = sorted_unique(t);
    }
  }
  // Tool uses of the manifest: on a fastener they name its tool, otherwise they are post-tools on parts.
  std::map<int, const Tool*> tool_for_fastener;
  for (std::size_t k = 0; k < a.tools.size(); ++k) {
    const auto& u = a.tools[k];
    std::string rule = "tools[" + std::to_string(k) + "] (" + u.tool + ")";
    const Tool* t = tool_named(u.tool, rule);
    if (u.targets.empty()) throw InputError(where_rules() + rule + ": a tool use needs targets");
    std::vector<int> targets;
    for (const auto& name : u.targets) targets.push_back(part_id(name, rule + ".targets"));
    targets = sorted_unique(targets);
    bool on_fastener = false;
    for (int p : targets)
      if (ctx->fastener_of[p] >= 0) { tool_for_fastener.emplace(p, t); on_fastener = true; }
    if (on_fastener) continue;
    DeclaredUse use;
    use.tool = t;
    use.targets = targets;
    // Pose: on the largest contact patch between two targets, approaching along its normal from the up
    // side; a single target: on top of it along `up`.
    ToolPose pose;
    const Patch* best = nullptr;
    for (const auto& pr : contacts.pairs)
      if (contains(targets, pr.a) && contains(targets, pr.b))
        for (const auto& patch : pr.patches)
          if (!patch.points.empty() && (!best || patch.area > best->area)) best = &patch;
    if (best) {
      Vec3 c = Vec3::Zero();
      for (const auto& q : best->points) c += q;
      pose.origin = c / static_cast<double>(best->points.size());
      pose.z = best->normal.dot(a.up) >= 0 ? best->normal : Vec3(-best->normal);
    } else {
      Aabb b;
      for (int p : targets) b.extend(cache.box(p));
      Vec3 up = a.up.normalized();
      pose.z = up;
      pose.origin = b.center() + up * (0.5 * std::abs(b.size().dot(up)));
    }
    pose.x = pose.z.unitOrthogonal();
    use.option = make_option(cache, *t, pose, tol, others_all);
    ctx->uses.push_back(std::move(use));
    hooks.tool_uses.push_back({t->name, targets});
  }
  // Tools of the fasteners and their blocker sets at each end that the fastener may leave by.
  for (auto& f : ctx->fasteners) {
    const Part& part = a.parts[f.part];
    const FastenerDecl* d = decl.count(f.part) ? decl[f.part] : nullptr;
    if (d && !d->tool.empty()) f.tools.push_back(tool_named(d->tool, "fasteners (" + part.name + ").tool"));
    else if (tool_for_fastener.count(f.part)) f.tools.push_back(tool_for_fastener[f.part]);
    else {
      auto m = match_tools(library, f.head, f.size);
      if (static_cast<int>(m.size()) > opt.max_tools_per_fastener) m.resize(opt.max_tools_per_fastener);
      f.tools = m;
      if (m.empty())
        warnings.push_back("fastener \"" + part.name + "\": no tool of the library drives head type \"" + f.head +
                           "\" of size " + fmt(f.size) + " mm: it is placed without a tool check");
    }
    for (const auto& [dir, blockers] : directions(f.part)) {
      DirOption o;
      o.removal = dir;
      o.path = blockers;
      ToolPose pose = pose_at_end(meshes[f.part], f.shape, dir);
      for (const Tool* t : f.tools) o.tools.push_back(make_option(cache, *t, pose, tol, others_all));
      f.dirs.push_back(std::move(o));
    }
    if (!f.tools.empty() && f.found_by != "manifest") {
      f.why += "; head " + f.head + ", size " + fmt(f.size) + " mm -> tools";
      for (const Tool* t : f.tools) f.why += " " + t->name;
    }
  }

  for (auto& f : ctx->fasteners) {
    if (!f.depends.empty()) f.why += "; goes in after " + join_names(f.depends, ctx->names);
    for (int g : f.depends) {
      const FastenerInfo& gf = ctx->fasteners[ctx->fastener_of[g]];
      if (f.shape.ring && !f.shape.has_head && gf.shape.has_head && !gf.tools.empty())
        f.why += ", holding the head of " + ctx->names[g] + " with " + gf.tools.front()->name;
    }
  }

  // ---- outputs
  if (info) {
    info->fasteners.clear();
    for (const auto& f : ctx->fasteners) {
      FastenerUse u;
      u.name = ctx->names[f.part];
      for (int p : f.fastens) u.fastens.push_back(ctx->names[p]);
      u.found_by = f.found_by;
      u.tool = f.tools.empty() ? "" : f.tools.front()->name;
      u.why = f.why;
      info->fasteners.push_back(u);
    }
    info->warnings = warnings;
  }
  for (const auto& f : ctx->fasteners) hooks.fasteners.push_back({f.part, f.fastens, f.depends});
  hooks.required = ctx->required;

  if (!ctx->allowed.empty())
    hooks.allowed_insertion = [ctx](const Vec3& d) { return direction_allowed(d, ctx->allowed, ctx->allowed_angle_deg); };

  if (!ctx->required.empty() || !ctx->uses.empty())
    hooks.bindings = [ctx](const ndbg::PartSet& S) {
      std::vector<ndbg::Binding> out;
      const std::size_t n = ctx->names.size();
      std::vector<int> s = sorted_unique(S);
      auto subset = [&](const std::vector<int>& t) { return std::includes(s.begin(), s.end(), t.begin(), t.end()); };
      for (const auto& r : ctx->required)
        if (s.size() > r.parts.size() && subset(r.parts))
          out.push_back({r.parts, "required subassembly \"" + r.name + "\" (" + join_names(r.parts, ctx->names) + ")"});
      if (!ctx->uses.empty()) {
        std::vector<char> in_s = membership(n, s);
        for (const auto& u : ctx->uses) {
          if (!subset(u.targets)) continue;
          std::vector<int> obstructing;
          if (feasible(u.option, in_s, membership(n, u.targets), &obstructing)) continue;
          out.push_back({u.targets, "tool " + u.tool->name + " on " + join_names(u.targets, ctx->names) +
                                        " is obstructed by " + join_names(obstructing, ctx->names)});
        }
      }
      return out;
    };

  hooks.place_fastener = [ctx](int k, const ndbg::PartSet& S) {
    ndbg::FastenerPlacement res;
    if (k < 0 || k >= static_cast<int>(ctx->fasteners.size())) {
      res.why_not = "no fastener #" + std::to_string(k);
      return res;
    }
    const FastenerInfo& f = ctx->fasteners[k];
    const std::size_t n = ctx->names.size();
    const std::string& name = ctx->names[f.part];
    std::vector<char> in_s = membership(n, S);
    std::vector<char> in_t = membership(n, f.targets);
    std::vector<std::string> reasons;
    // Fasteners that go in after this one (its nut) are not there yet, whatever S says; the ones it goes
    // in after (its bolt) must be.
    for (const auto& g : ctx->fasteners)
      if (in_s[g.part] && std::binary_search(g.depends.begin(), g.depends.end(), f.part)) in_s[g.part] = 0;
    for (int g : f.depends)
      if (!in_s[g]) {
        res.why_not = name + " goes in after " + ctx->names[g] + ", which is not in place";
        return res;
      }
    for (const auto& d : f.dirs) {
      Vec3 insert = -d.removal;
      if (!direction_allowed(insert, ctx->allowed, ctx->allowed_angle_deg)) {
        reasons.push_back("inserting " + name + " along " + fmt(insert) + " is not allowed by rules.allowed_directions");
        continue;
      }
      std::vector<int> path;
      for (int j : d.path)
        if (j != f.part && in_s[j]) path.push_back(j);
      if (!path.empty()) {
        reasons.push_back("the path of " + name + " along " + fmt(insert) + " is blocked by " + join_names(path, ctx->names));
        continue;
      }
      std::vector<std::string> tools;
      if (!d.tools.empty()) {
        const ToolOption* chosen = nullptr;
        std::vector<int> obstructing;
        for (const auto& o : d.tools) {
          std::vector<int> ob;
          if (feasible(o, in_s, in_t, &ob)) { chosen = &o; break; }
          if (&o == &d.tools.front()) obstructing = ob;
        }
        if (!chosen) {
          std::string names;
          for (std::size_t t = 0; t < d.tools.size(); ++t) names += (t ? ", " : "") + d.tools[t].tool->name;
          reasons.push_back((d.tools.size() > 1 ? "no tool of " + names + " can" : names + " cannot") + " reach " + name +
                            " from " + fmt(d.removal) + ": obstructed by " + join_names(obstructing, ctx->names));
          continue;
        }
        tools.push_back(chosen->tool->name);
      }
      // A nut holds its bolt: the bolt's tool must reach the bolt's head too.
      bool held_ok = true;
      for (int g : f.depends) {
        int gi = ctx->fastener_of[g];
        if (gi < 0) continue;
        const FastenerInfo& gf = ctx->fasteners[gi];
        if (!gf.shape.has_head || f.shape.has_head || gf.dirs.empty() || gf.dirs.front().tools.empty()) continue;
        std::vector<int> t = gf.targets;
        t.push_back(f.part);
        std::vector<char> in_tg = membership(n, t);
        const ToolOption* chosen = nullptr;
        std::vector<int> obstructing;
        for (const auto& o : gf.dirs.front().tools) {
          std::vector<int> ob;
          if (feasible(o, in_s, in_tg, &ob)) { chosen = &o; break; }
          if (&o == &gf.dirs.front().tools.front()) obstructing = ob;
        }
        if (!chosen) {
          reasons.push_back("the head of " + ctx->names[g] + " cannot be held with " + gf.dirs.front().tools.front().tool->name +
                            " while " + name + " is driven" +
                            ": obstructed by " + join_names(obstructing, ctx->names));
          held_ok = false;
          break;
        }
        if (std::find(tools.begin(), tools.end(), chosen->tool->name) == tools.end()) tools.push_back(chosen->tool->name);
      }
      if (!held_ok) continue;
      res.ok = true;
      res.insert_direction = insert;
      res.tools = tools;
      return res;
    }
    for (std::size_t r = 0; r < reasons.size(); ++r) res.why_not += (r ? "; " : "") + reasons[r];
    if (reasons.empty()) res.why_not = "no direction to insert " + name + " along";
    return res;
  };

  hooks.base_part = hooks.base_part;
  return hooks;
}

ndbg::Hooks make_hooks(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSet& contacts,
                       const ToolLibrary& tools, std::vector<FastenerUse>* fasteners_out) {
  ConstraintsInfo info;
  ndbg::Hooks h = make_hooks(a, meshes, contacts, tools, &info);
  if (fasteners_out) *fasteners_out = info.fasteners;
  return h;
}

}  // namespace asmplan::constraints
