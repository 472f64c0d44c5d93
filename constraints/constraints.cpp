// Constraints folded into the DBGs (paper, section 8): required subassemblies and tool access become
// bindings (bidirectional arcs), fasteners are partitioned out and placed right after their fastened parts
// meet (8.4), user rules restrict directions and order. Geometry is evaluated once per fastener path and
// once per (tool pose, angle, part), on first need, so a query for a subassembly S is set arithmetic over
// memoised answers (8.2).
#include "constraints/constraints.h"

#include "constraints/access.h"
#include "constraints/fastener_shape.h"
#include "geom/inside.h"
#include "geom/sweep.h"
#include "core/claims.h"
#include "core/error.h"
#include "core/io.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <thread>
#include <tuple>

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

// A tool at a pose on its target. The collision checks run on first use and only as far as a query needs
// them (ToolProbe, memoised per angle and part): a fastener lists every tool that could drive it at each of
// its ends, and the plan asks for the first one that works at the first end that works, in a subassembly
// S of which an obstruction is found by testing the parts nearest the tool first. Only a failed query that
// must name its obstruction (the first tool's) tests every part. The hooks are called from the planner's
// thread only, so the lazy fill needs no lock.
struct ToolProbes {
  std::unique_ptr<ToolProbe> swing;   // the tool at its swing angles (null when by_ways)
  std::vector<ToolProbe> ways;        // per way in (Engagement::approach): its approach envelope at them
  int angles = 1;                     // swing angles (one for an axisymmetric tool)
  int window = 1;                     // consecutive angles the swing needs
  bool by_ways = false;               // window 1 and a way in: see prepare()
  std::vector<char> opens;            // per angle: a gripping tool's jaws clear its own target (grip_fits)
};

struct ToolOption {
  const Tool* tool = nullptr;
  ToolPose pose;
  double margin = 0;
  GeometryCache* cache = nullptr;           // the Context's
  int owner = -1;                           // the fastener it drives, a target of every query (not tested)
  mutable std::shared_ptr<ToolProbes> probes;   // made on first use (prepare)
};

// Per swing angle, whether a gripping tool (engage.mode "grip") opens wide enough for its target: its jaws,
// which close on the target, do not overlap it at the pose. Other tools may touch their target (a bit in a
// recess): every angle passes.
std::vector<char> grip_fits(const ToolOption& o, bool round) {
  const int angles = round ? 1 : kAngles;
  std::vector<char> opens(angles, 1);
  if (o.tool->engage.mode != "grip" || o.owner < 0) return opens;
  ToolProbe self(*o.cache, *o.tool, round ? std::vector<ToolPose>{o.pose} : swing_poses(o.pose, kAngles, kAngleStep),
                 o.margin, {o.owner});
  for (int a = 0; a < angles; ++a) opens[a] = !self.hits(a, 0);
  return opens;
}

// The option's probes (once). Candidates are the parts within reach of any angle and way, nearest to the
// pose first (an obstruction is most often next to the target). With a swing of one angle and a way in,
// the tool's own test is implied: a way's envelope contains the tool at its pose (approach_envelope
// extends each primitive), so a clear way is a clear pose, and the least obstructed way names every
// obstruction of the pose too.
ToolProbes& prepare(const ToolOption& o) {
  if (o.probes) return *o.probes;
  o.probes = std::make_shared<ToolProbes>();
  ToolProbes& P = *o.probes;
  const Tool& tool = *o.tool;
  GeometryCache& cache = *o.cache;
  const double reach = cache.product_box().diagonal() + tool.box.diagonal() + 1;
  std::vector<Tool> ways;
  for (const auto& u : tool.engage.approach) ways.push_back(approach_envelope(tool, u, reach));
  Aabb reach_box;
  for (int a = 0; a < kAngles; ++a) {
    reach_box.extend(tool_bounds(tool, o.pose.turned(a * kAngleStep), o.margin));
    for (const auto& w : ways) reach_box.extend(tool_bounds(w, o.pose.turned(a * kAngleStep), o.margin));
  }
  // The fastener the option drives is among the targets of every query (try_direction, hold_heads), which
  // ignore what the tool does to targets: it is no candidate.
  std::vector<std::pair<double, int>> near;
  for (std::size_t k = 0; k < cache.meshes().size(); ++k) {
    const Aabb& b = cache.box(static_cast<int>(k));
    if (static_cast<int>(k) == o.owner || !b.overlaps(reach_box)) continue;
    Vec3 gap = (b.min - o.pose.origin).cwiseMax(o.pose.origin - b.max).cwiseMax(Vec3::Zero());
    near.push_back({gap.norm(), static_cast<int>(k)});
  }
  std::sort(near.begin(), near.end());
  std::vector<int> candidates;
  for (const auto& [d, k] : near) candidates.push_back(k);
  const bool round = tool_is_axisymmetric(tool);
  P.angles = round ? 1 : kAngles;
  P.window = round || tool.engage.swing_deg <= 0
                 ? 1
                 : std::min(kAngles, static_cast<int>(std::ceil(tool.engage.swing_deg / kAngleStep - 1e-9)) + 1);
  for (std::size_t w = 0; w < ways.size(); ++w) {
    const bool round_way = round && tool.engage.approach[w].isApprox(Vec3::UnitZ());
    P.ways.emplace_back(cache, ways[w], swing_poses(o.pose, round_way ? 1 : kAngles, kAngleStep), o.margin, candidates);
  }
  P.by_ways = P.window == 1 && !P.ways.empty();
  P.opens = grip_fits(o, round);
  if (!P.by_ways)
    P.swing = std::make_unique<ToolProbe>(cache, tool, round ? std::vector<ToolPose>{o.pose} : swing_poses(o.pose, kAngles, kAngleStep),
                                          o.margin, candidates);
  return P;
}

// No part of S outside the targets collides with the probe at pose a: the known hits first, then the
// untested parts in the probe's order, up to the first hit.
bool probe_clear(ToolProbe& p, int a, const std::vector<char>& in_s, const std::vector<char>& in_t) {
  const auto& cand = p.candidates();
  auto outside = [&](std::size_t c) { return in_s[cand[c]] && !in_t[cand[c]]; };
  for (std::size_t c = 0; c < cand.size(); ++c)
    if (p.known(a, c) == 1 && outside(c)) return false;
  for (std::size_t c = 0; c < cand.size(); ++c)
    if (p.known(a, c) < 0 && outside(c) && p.hits(a, c)) return false;
  return true;
}

// The parts of S outside the targets that the probe at pose a collides with (every part tested).
std::vector<int> probe_blockers(ToolProbe& p, int a, const std::vector<char>& in_s, const std::vector<char>& in_t) {
  std::vector<int> out;
  for (int j : p.blockers(a))
    if (in_s[j] && !in_t[j]) out.push_back(j);
  return out;
}

// The parts of the least obstructed swing (its angles and its least obstructed way in), the first on ties.
std::vector<int> least_obstructed(ToolProbes& P, const std::vector<char>& in_s, const std::vector<char>& in_t, int owner) {
  const int n = P.angles, w = std::min(P.window, n);
  std::vector<int> best;
  bool have = false;
  for (int a0 = 0; a0 < n; ++a0) {
    std::vector<int> s;
    for (int k = 0; k < w; ++k)
      if (!P.opens[(a0 + k) % n]) s.push_back(owner);   // the target itself (grip_fits)
    if (P.swing)
      for (int k = 0; k < w; ++k)
        for (int j : probe_blockers(*P.swing, (a0 + k) % n, in_s, in_t)) s.push_back(j);
    std::vector<int> least;   // the least obstructed way in at a0 (none when one is clear)
    bool have_way = false;
    for (auto& way : P.ways) {
      std::vector<int> sw = probe_blockers(way, a0 % way.poses(), in_s, in_t);
      if (sw.empty()) { least.clear(); break; }
      if (!have_way || sw.size() < least.size()) { least = sw; have_way = true; }
    }
    s.insert(s.end(), least.begin(), least.end());
    s = sorted_unique(s);
    if (!have || s.size() < best.size()) { best = s; have = true; }
  }
  return best;
}

// F(S): some start angle from which the whole swing collides with no part of S outside the targets, and
// the tool gets to the pose at that angle along one of its ways in. On failure `obstructing` gets the
// parts of the least obstructed swing.
bool feasible(const ToolOption& o, const std::vector<char>& in_s, const std::vector<char>& in_t,
              std::vector<int>* obstructing) {
  ToolProbes& P = prepare(o);
  const int n = P.angles, w = std::min(P.window, n);
  for (int a0 = 0; a0 < n; ++a0) {
    bool ok = true;
    for (int k = 0; k < w && ok; ++k) ok = P.opens[(a0 + k) % n];
    if (P.swing)
      for (int k = 0; k < w && ok; ++k) ok = probe_clear(*P.swing, (a0 + k) % n, in_s, in_t);
    if (!ok) continue;
    bool way_in = P.ways.empty();
    for (std::size_t k = 0; k < P.ways.size() && !way_in; ++k)
      way_in = probe_clear(P.ways[k], a0 % P.ways[k].poses(), in_s, in_t);
    if (way_in) return true;
  }
  if (obstructing) *obstructing = least_obstructed(P, in_s, in_t, o.owner);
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
  std::vector<int> inserted;       // parts it interferes with, all of which it fastens (or its threaded
                                   // bolt or nut): it is inserted into them, threading or pressing
  bool before_bolt = false;        // a nut or washer that goes in before its bolt (no tool: held by its
                                   // seat, the bolt is driven into it)
  bool generic_tool = false;       // its head was not recognised: tools are generic envelopes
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
  std::deque<Tool> generic;        // generic tool envelopes for fasteners of unknown head (stable addresses)
  std::unique_ptr<GeometryCache> cache;   // the parts' box trees for the tool checks (on the caller's meshes)
  // Hooks::place_fastener's answers, memoised per fastener by the parts of S that can change them
  // (placement_parts): a descent that takes S apart part by part asks again only when one of those went.
  bool final = false;   // make_hooks is done with the fasteners (nuts_before_bolts edits them): memoise
  mutable std::vector<std::vector<int>> placement_parts;   // per fastener, sorted; made on first use
  mutable std::vector<char> placement_parts_made;
  mutable std::map<std::pair<int, std::vector<int>>, ndbg::FastenerPlacement> placements;
  // The fasteners' first placements, warmed on another thread (Hooks::warm): a fastener's slot is claimed
  // by the warming thread, or taken by the planning thread before it needs the fastener's tool options, so
  // that one thread at a time touches them.
  mutable ClaimSlots warm;
};

std::vector<char> membership(std::size_t n, const std::vector<int>& s) {
  std::vector<char> m(n, 0);
  for (int x : s)
    if (x >= 0 && static_cast<std::size_t>(x) < n) m[x] = 1;
  return m;
}

ToolOption make_option(GeometryCache& cache, const Tool& tool, const ToolPose& pose, double margin, int owner = -1) {
  ToolOption o;
  o.owner = owner;
  o.tool = &tool;
  o.pose = pose;
  o.margin = margin;
  o.cache = &cache;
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

// ------------------------------------------------------------------------------------ make_hooks
//
// make_hooks runs in stages over one Builder: the user rules; the fastener candidates (declared, by name,
// by shape); their order, fastened parts and insertion interferences; the fasteners planned as ordinary
// parts after all; the tools; the order of nuts that must precede their bolts; the hooks themselves.

namespace {

using Paths = std::vector<std::pair<Vec3, std::vector<int>>>;

double product_tolerance(const Assembly& a) { return a.tolerance > 0 ? a.tolerance : std::max(1e-6, 1e-4 * a.box().diagonal()); }

struct Builder {
  const Assembly& a;
  const std::vector<Mesh>& meshes;
  const ContactSet& contacts;
  const ToolLibrary& library;
  const ConstraintOptions& opt;
  const int n;
  const double tol;
  std::shared_ptr<Context> ctx = std::make_shared<Context>();
  std::vector<std::string> warnings;
  std::vector<std::vector<int>> touches;       // contact graph: patches and interferences
  std::vector<std::vector<int>> interferes;    // interference partners, sorted
  std::unique_ptr<SweepIndex> own_sweeps;      // when opt.sweeps is null or has another tolerance
  SweepIndex& sweeps;
  std::vector<int> others_all;                 // every part id
  std::vector<int> kind;                       // 0 none, 1 manifest, 2 name, 3 shape candidate
  std::map<int, const FastenerDecl*> decl;
  std::vector<char> is_fastener;
  std::vector<std::string> demoted;            // per part: why a fastener is planned as an ordinary part
  std::map<int, const Tool*> tool_for_fastener;
  std::vector<FastenerShape> shapes;
  std::vector<char> shaped;
  std::map<int, Paths> paths;

  Builder(const Assembly& a_, const std::vector<Mesh>& m, const ContactSet& c, const ToolLibrary& l,
          const ConstraintOptions& o)
      : a(a_), meshes(m), contacts(c), library(l), opt(o), n(static_cast<int>(a_.parts.size())),
        tol(product_tolerance(a_)),
        own_sweeps(o.sweeps && o.sweeps->tolerance() == tol && o.sweeps->size() == n ? nullptr
                                                                                       : std::make_unique<SweepIndex>(m, tol)),
        sweeps(own_sweeps ? *own_sweeps : *o.sweeps) {
    ctx->cache = std::make_unique<GeometryCache>(m);
    for (const auto& p : a.parts) ctx->names.push_back(p.name);
    ctx->allowed_angle_deg = opt.allowed_angle_deg;
    others_all.resize(n);
    for (int k = 0; k < n; ++k) others_all[k] = k;
    kind.assign(n, 0);
    is_fastener.assign(n, 0);
    demoted.assign(n, "");
    shapes.resize(n);
    shaped.assign(n, 0);
  }

  int part_id(const std::string& name, const std::string& rule) const {
    int id = a.find(name);
    if (id < 0) throw InputError(where_rules() + rule + ": unknown part \"" + name + "\"");
    return id;
  }
  const Tool* tool_named(const std::string& name, const std::string& rule) const {
    const Tool* t = library.find(name);
    if (t) return t;
    std::string families;
    for (std::size_t k = 0; k < library.families.size(); ++k) families += (k ? ", " : "") + library.families[k];
    throw InputError(where_rules() + rule + ": unknown tool \"" + name + "\" (the " + library.source + " has " +
                     std::to_string(library.tools.size()) + " tools in the families " + families +
                     ", named like hex-key-3, socket-10, phillips-PH2: see docs/tool-library.md)");
  }
  const FastenerDecl* declared(int p) const {
    auto it = decl.find(p);
    return it == decl.end() ? nullptr : it->second;
  }
  const FastenerShape& shape_of(int p) {
    if (opt.shapes && opt.shapes->analysed[p]) return opt.shapes->shapes[p];
    if (!shaped[p]) { shapes[p] = analyse_fastener_shape(meshes[p]); shaped[p] = 1; }
    return shapes[p];
  }
  double volume_of(int p) const { return opt.shapes ? opt.shapes->volume[p] : std::abs(signed_volume(meshes[p])); }
  FastenerInfo* info_of(int p) { return ctx->fastener_of[p] >= 0 ? &ctx->fasteners[ctx->fastener_of[p]] : nullptr; }
  bool interfere(int p, int q) const { return contains(interferes[p], q); }
  const Paths& directions(int p);
  std::vector<Vec3> path_directions(int p);
  bool exit_clear(int p, const Vec3& d, int j);
  std::vector<int> blockers(int p, const Vec3& d, const std::vector<int>& swept, const std::vector<int>& inserted);
  std::map<std::tuple<int, int, long long, long long, long long>, bool> exits;
};

// The parts that block p leaving along d: those its sweep hits, less the parts it is inserted into whose
// material leaves its exit end open, plus those that cover its exit end (the sweep lets a part embedded in
// another leave it: only faces that approach each other count).
std::vector<int> Builder::blockers(int p, const Vec3& d, const std::vector<int>& swept, const std::vector<int>& inserted) {
  std::vector<int> out;
  for (int j : swept)
    if (!contains(inserted, j) || !exit_clear(p, d, j)) out.push_back(j);
  for (int j : inserted)
    if (!exit_clear(p, d, j)) out.push_back(j);
  return sorted_unique(out);
}

// Whether part p, threaded or pressed into j (they interfere), can leave j along its axis direction d:
// j covers nothing of p's exit end. Probe points just beyond p's end along d (on the axis; for a ring, four
// in its wall) must lie outside j: a wood screw's head end is open, a dowel in blind holes of both parts is
// covered both ways.
bool Builder::exit_clear(int p, const Vec3& d, int j) {
  auto key = std::make_tuple(p, j, std::llround(d.x() * 1e6), std::llround(d.y() * 1e6), std::llround(d.z() * 1e6));
  if (auto it = exits.find(key); it != exits.end()) return it->second;
  const FastenerShape& s = shape_of(p);
  bool clear = false;
  if (s.valid && std::abs(d.dot(s.axis)) > 0.999) {
    double t = -std::numeric_limits<double>::infinity();
    for (const auto& v : meshes[p].vertices) t = std::max(t, (v - s.center).dot(d));
    Vec3 end = s.center + (t + 2 * tol) * d;
    std::vector<Vec3> probes;
    if (s.ring && s.inner_radius > 0) {
      double rm = 0.5 * (s.inner_radius + s.max_radius);
      Vec3 u = d.unitOrthogonal(), v = d.cross(u);
      for (const Vec3& e : {u, v, Vec3(-u), Vec3(-v)}) probes.push_back(end + rm * e);
    } else {
      probes.push_back(end);
    }
    clear = true;
    // Rays from the probes along d, slightly tilted off the mesh's axes so that they miss edges and vertices.
    const Vec3 ray = (d + Vec3(1.3e-4, 2.9e-4, 0.7e-4)).normalized();
    for (const auto& q : probes) clear = clear && !point_inside(meshes[j], q, ray);
  }
  return exits[key] = clear;
}

// Removal directions of a fastener and the parts its translation to infinity along each hits: the plan
// stage's exact extended check (contacts/sweep.h), so fastener paths and partitions agree.
const Paths& Builder::directions(int p) {
  auto it = paths.find(p);
  if (it != paths.end()) return it->second;
  Paths out;
  for (const auto& d : path_directions(p)) out.emplace_back(d, sweeps.hits(p, d));
  return paths[p] = out;
}

// The directions a fastener (candidate) may leave along, in preference order: a headed one along its axis
// towards the head; an axisymmetric one both ways, up first; any other its own axis, up, down, then its
// other principal axes.
std::vector<Vec3> Builder::path_directions(int p) {
  const FastenerShape& s = shape_of(p);
  std::vector<Vec3> dirs;
  auto add = [&](const Vec3& d) {
    for (const auto& x : dirs)
      if (x.dot(d) > 0.999) return;
    dirs.push_back(d);
  };
  if (s.valid && s.has_head) add(s.axis);
  else if (s.valid && s.axisymmetric) {
    Vec3 d = s.axis.dot(a.up) >= 0 ? s.axis : Vec3(-s.axis);
    add(d);
    add(-d);
  } else {
    if (s.valid) {   // its own (longest) axis first, then up and down, then the other principal axes
      add(s.axis.dot(a.up) >= 0 ? s.axis : Vec3(-s.axis));
      add(-dirs.back());
    }
    add(a.up.normalized());
    add(-a.up.normalized());
    if (s.valid)
      for (int k = 0; k < 3; ++k) {
        add(s.inertia.axes.col(k));
        add(-s.inertia.axes.col(k));
      }
  }
  return dirs;
}

// The paths of every fastener and fastener candidate (Builder::directions), swept ahead on two threads.
void sweep_paths(Builder& B) {
  std::vector<int> parts;
  std::vector<std::pair<int, Vec3>> queries;
  for (int p = 0; p < B.n; ++p) {
    if (!(B.is_fastener[p] || B.kind[p] == 3) || B.paths.count(p)) continue;
    parts.push_back(p);
    for (const auto& d : B.path_directions(p)) queries.push_back({p, d});
  }
  auto hits = B.sweeps.hits_many(queries, 2);
  std::size_t q = 0;
  for (int p : parts) {
    Paths& out = B.paths[p];
    while (q < queries.size() && queries[q].first == p) {
      out.emplace_back(queries[q].second, std::move(hits[q]));
      ++q;
    }
  }
}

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
                         join_names(first, names) + (comps[0].size() > 5 ? ", ..." : "") + ")");
  }
}

// Detection by shape considers only parts small beside the product: the box diagonal and the volume within
// ConstraintOptions' small_fraction and small_volume of the product's (find_fasteners, precompute_shapes).
bool small_enough(const ConstraintOptions& opt, const Aabb& box, const Aabb& product, double volume, double total) {
  return box.diagonal() <= opt.small_fraction * product.diagonal() && volume <= opt.small_volume * total;
}

// Fastener candidates: declared in the manifest, by name, by shape (small, axisymmetric or slender,
// touching >= 2 parts); shape candidates become fasteners when removable along their own axis once the
// fasteners found so far are out (a bolt held by a nut is found after the nut), ignoring the parts they
// interfere with (a screw modelled into the wood it cuts): a fixpoint.
void find_fasteners(Builder& B) {
  const Assembly& a = B.a;
  for (std::size_t k = 0; k < a.fasteners.size(); ++k) {
    const auto& f = a.fasteners[k];
    std::string rule = "fasteners[" + std::to_string(k) + "] (" + f.part + ")";
    int id = B.part_id(f.part, rule);
    if (a.parts[id].kind_declared && a.parts[id].kind == "part")
      throw InputError(where_rules() + rule + ": part \"" + f.part + "\" is declared of kind \"part\", not a fastener");
    if (B.decl.count(id)) throw InputError(where_rules() + rule + ": fastener \"" + f.part + "\" is declared twice");
    B.decl[id] = &f;
    B.kind[id] = 1;
  }
  const Aabb product = B.ctx->cache->product_box();
  double total_volume = 0;
  for (int p = 0; p < B.n; ++p) total_volume += B.volume_of(p);
  for (int p = 0; p < B.n; ++p) {
    const Part& part = a.parts[p];
    if (B.kind[p] || (part.kind_declared && part.kind == "part")) continue;
    if (part.kind == "fastener") B.kind[p] = 1;
    else if (B.opt.detect_by_name && !fastener_word(part.name).empty()) B.kind[p] = 2;
    else if (B.opt.detect_by_shape && B.touches[p].size() >= 2 &&
             small_enough(B.opt, B.ctx->cache->box(p), product, B.volume_of(p), total_volume)) {
      const FastenerShape& s = B.shape_of(p);
      if (s.valid && (s.axisymmetric || s.slender)) B.kind[p] = 3;
    }
  }
  for (int p = 0; p < B.n; ++p) B.is_fastener[p] = B.kind[p] == 1 || B.kind[p] == 2;
  sweep_paths(B);
  for (bool changed = true; changed;) {
    changed = false;
    for (int p = 0; p < B.n; ++p) {
      if (B.kind[p] != 3 || B.is_fastener[p]) continue;
      for (const auto& [d, swept] : B.directions(p)) {
        if (std::abs(d.dot(B.shape_of(p).axis)) < 0.999) continue;   // along its own axis only
        bool free = true;
        for (int j : B.blockers(p, d, swept, B.interferes[p])) free = free && B.is_fastener[j];
        if (free) { B.is_fastener[p] = 1; changed = true; break; }
      }
    }
  }
}

// A declared size (M4: 4 mm) far from the measured one (the shank's, or a ring's hole) most often means
// wrong units (an inch product read as millimetres is 25.4 times too large): a warning that says so.
void size_check(Builder& B, int p, double declared, const FastenerShape& sh) {
  double measured = !sh.valid ? 0 : sh.ring ? 2 * sh.inner_radius : 2 * sh.shank_radius;
  if (!(measured > 0)) return;
  double ratio = measured / declared;
  if (ratio <= 3 && ratio >= 1.0 / 3) return;
  B.warnings.push_back("fastener \"" + B.a.parts[p].name + "\": declared size " + fmt(declared) + " but it measures " +
                       fmt(measured) + " mm across (" + fmt(ratio) + " times): are the units right (" +
                       "assembly units \"" + B.a.units + "\"; product.json `units`, or the STEP file's own)?");
}

// One FastenerInfo per fastener (not yet demoted): what made it one, its head type and size.
void fastener_infos(Builder& B) {
  const Assembly& a = B.a;
  const Aabb product = B.ctx->cache->product_box();
  B.ctx->fasteners.clear();
  B.ctx->fastener_of.assign(B.n, -1);
  for (int p = 0; p < B.n; ++p) {
    if (!B.is_fastener[p]) continue;
    FastenerInfo f;
    f.part = p;
    f.declared = B.kind[p] == 1;
    f.shape = B.shape_of(p);
    f.touches = B.touches[p];
    if (B.kind[p] == 1) { f.found_by = "manifest"; f.why = "declared in the manifest"; }
    else if (B.kind[p] == 2) { f.found_by = "name"; f.why = "the name \"" + a.parts[p].name + "\" has the word \"" + fastener_word(a.parts[p].name) + "\""; }
    else {
      f.found_by = "shape";
      f.why = "small (" + fmt(B.ctx->cache->box(p).diagonal()) + " mm across, product " + fmt(product.diagonal()) + " mm), " +
              f.shape.describe() + ", touches " + std::to_string(f.touches.size()) + " parts, removable along its axis";
    }
    if (B.kind[p] != 3) f.why += "; shape: " + f.shape.describe();
    const FastenerDecl* d = B.declared(p);
    f.head = d && !d->head.empty() ? (d->head == "none" ? "plain" : d->head) : "";
    if (!f.head.empty()) {
      const auto& heads = known_head_types();
      if (std::find(heads.begin(), heads.end(), f.head) == heads.end())
        throw InputError(where_rules() + "fasteners (" + a.parts[p].name + "): unknown head type \"" + d->head + "\"");
    }
    if (f.head.empty()) f.head = head_hint(a.parts[p].name);
    if (f.head.empty()) f.head = f.shape.head;
    f.size = d && d->size > 0 ? d->size : f.shape.size;
    if (d && d->size > 0) size_check(B, p, d->size, f.shape);
    B.ctx->fastener_of[p] = static_cast<int>(B.ctx->fasteners.size());
    B.ctx->fasteners.push_back(std::move(f));
  }
}

bool coaxial(const FastenerShape& f, const FastenerShape& g, double tol) {
  if (!f.valid || !g.valid || !f.axisymmetric || !g.axisymmetric || std::abs(f.axis.dot(g.axis)) < 0.996) return false;
  Vec3 d = f.center - g.center;
  return (d - d.dot(g.axis) * g.axis).norm() <= 0.25 * std::max({g.shank_radius, f.shank_radius, f.inner_radius}) + tol;
}

// Position of p along h's axis, 0 at mid-length.
double along(const FastenerShape& h, const Vec3& p) { return (p - h.center).dot(h.axis) - 0.5 * (h.t_min + h.t_max); }

// Order between touching fasteners (FastenerInfo::depends, ::nuts). Coaxial ones are threaded on each
// other, which the geometry does not show: a ring (nut, washer) on the tip side of a headed fastener goes
// in after it, on the head side before it; of two rings on one bolt, the one farther from the joint goes
// in after the nearer one. Otherwise f goes in after g when f can leave with g present and g cannot leave
// while f is there.
void fastener_order(Builder& B) {
  auto& fasteners = B.ctx->fasteners;
  auto leaves_without_hitting = [&](int p, int q) {
    for (const auto& [d, swept] : B.directions(p))
      if (!contains(B.blockers(p, d, swept, B.interferes[p]), q)) return true;
    return false;
  };
  for (auto& f : fasteners) {
    const FastenerShape& fs_ = f.shape;
    for (int g : f.touches) {
      if (!B.is_fastener[g]) continue;
      FastenerInfo& gf = *B.info_of(g);
      const FastenerShape& gs = gf.shape;
      bool after;
      if (coaxial(fs_, gs, B.tol) && fs_.ring && gs.has_head) {
        after = along(gs, fs_.center) < 0;          // tip side
        if (after) gf.nuts.push_back(f.part);
      } else if (coaxial(fs_, gs, B.tol) && gs.ring && fs_.has_head) {
        after = along(fs_, gs.center) > 0;          // g on f's head side: f after g
      } else if (coaxial(fs_, gs, B.tol) && fs_.ring && gs.ring) {
        const FastenerShape* h = nullptr;           // the headed fastener through both
        for (const auto& o : fasteners)
          if (o.shape.has_head && coaxial(fs_, o.shape, B.tol) && coaxial(gs, o.shape, B.tol)) { h = &o.shape; break; }
        if (!h) continue;
        double tf = along(*h, fs_.center), tg = along(*h, gs.center);
        after = tf < 0 ? tf < tg : tf > tg;         // farther from the joint
      } else {
        after = leaves_without_hitting(f.part, g) && !leaves_without_hitting(g, f.part);
      }
      if (after) f.depends.push_back(g);
    }
  }
}

// Fastened parts: declared, else the non-fastener parts it touches and what the fasteners it goes in after
// fasten; a bolt also clamps what its nuts touch (its shank may pass a clearance hole without touching).
void fastened_parts(Builder& B) {
  auto& fasteners = B.ctx->fasteners;
  std::vector<int> state(fasteners.size(), 0);
  std::function<void(int)> resolve = [&](int k) {
    if (state[k]) return;
    state[k] = 1;   // a dependency cycle stops here
    FastenerInfo& f = fasteners[k];
    const FastenerDecl* d = B.declared(f.part);
    std::vector<int> fs;
    if (d && !d->fastens.empty()) {
      std::string rule = "fasteners (" + B.a.parts[f.part].name + ").fastens";
      for (const auto& name : d->fastens) {
        int id = B.part_id(name, rule);
        if (id == f.part) throw InputError(where_rules() + rule + ": a fastener cannot fasten itself");
        fs.push_back(id);
      }
    } else {
      for (int t : f.touches)
        if (!B.is_fastener[t]) fs.push_back(t);
      for (int g : f.depends) {
        resolve(B.ctx->fastener_of[g]);
        const auto& gf = fasteners[B.ctx->fastener_of[g]].fastens;
        fs.insert(fs.end(), gf.begin(), gf.end());
      }
    }
    f.fastens = sorted_unique(fs);
    state[k] = 2;
  };
  for (std::size_t k = 0; k < fasteners.size(); ++k) resolve(static_cast<int>(k));
  for (auto& f : fasteners) {
    const FastenerDecl* d = B.declared(f.part);
    if (d && !d->fastens.empty()) continue;
    std::vector<int> fs = f.fastens;
    for (int nut : f.nuts)
      for (int t : B.touches[nut])
        if (!B.is_fastener[t]) fs.push_back(t);
    f.fastens = sorted_unique(fs);
  }
}

// A fastener that fastens nothing: an error when declared, else a part after all. Then the order and
// the tool targets among the fasteners that are left.
void drop_fastening_nothing(Builder& B) {
  auto& ctx = *B.ctx;
  std::vector<FastenerInfo> kept;
  for (auto& f : ctx.fasteners) {
    if (!f.fastens.empty()) { kept.push_back(std::move(f)); continue; }
    if (f.declared)
      throw InputError(where_rules() + "fasteners (" + B.a.parts[f.part].name + "): the fastener fastens nothing: it touches no other part and declares no \"fastens\"");
    B.warnings.push_back("part \"" + B.a.parts[f.part].name + "\" looks like a fastener (" + f.found_by +
                         ") but touches no part other than fasteners: planned as a part");
    B.is_fastener[f.part] = 0;
    B.kind[f.part] = 0;
  }
  ctx.fasteners = std::move(kept);
  ctx.fastener_of.assign(B.n, -1);
  for (std::size_t k = 0; k < ctx.fasteners.size(); ++k) ctx.fastener_of[ctx.fasteners[k].part] = static_cast<int>(k);
  for (auto& f : ctx.fasteners) {
    std::vector<int> dep, nuts;
    for (int g : f.depends)
      if (B.is_fastener[g]) dep.push_back(g);
    for (int g : f.nuts)
      if (B.is_fastener[g]) nuts.push_back(g);
    f.depends = sorted_unique(dep);
    f.nuts = sorted_unique(nuts);
    std::vector<int> t = f.depends;
    t.push_back(f.part);
    f.targets = sorted_unique(t);
  }
}

// Interference of fasteners is insertion (threading, pressing) when a fastener interferes only with parts
// it fastens or with its threaded bolt or nut: FastenerInfo::inserted. A fastener that interferes with
// anything else stays joined to it (the interference policy) and is planned as an ordinary part; so is a
// headless one (nut, washer, pin) whose path along both ends of its axis is blocked by its own fastened
// parts (a captive nut in a slot, which slides in sideways). A headed one that its fastened parts block
// keeps its placement rule: that is a real lock, reported with the blocking parts. Returns whether a fastener was demoted (the caller starts over).
bool insertions_and_demotions(Builder& B) {
  auto& ctx = *B.ctx;
  const auto& names = ctx.names;
  bool any = false;
  auto demote = [&](const FastenerInfo& f, const std::string& why) {
    B.is_fastener[f.part] = 0;
    B.demoted[f.part] = why;
    B.warnings.push_back("fastener \"" + names[f.part] + "\" (" + f.found_by + ") " + why + ": planned as an ordinary part");
    any = true;
  };
  for (auto& f : ctx.fasteners) {
    std::vector<int> partners = f.fastens;
    partners.insert(partners.end(), f.depends.begin(), f.depends.end());
    partners.insert(partners.end(), f.nuts.begin(), f.nuts.end());
    for (const auto& g : ctx.fasteners)
      if (contains(g.depends, f.part) || contains(g.nuts, f.part)) partners.push_back(g.part);
    partners = sorted_unique(partners);
    std::vector<int> other;
    for (int j : B.interferes[f.part])
      if (!contains(partners, j)) other.push_back(j);
    if (!other.empty()) {
      demote(f, "interferes with " + join_names(other, names) + ", which it does not fasten (so they stay joined)");
      continue;
    }
    f.inserted = B.interferes[f.part];
    std::vector<int> least;
    bool clear = false, have = false;
    for (const auto& [d, swept] : B.directions(f.part)) {
      std::vector<int> own;
      for (int j : B.blockers(f.part, d, swept, f.inserted))
        if (contains(f.fastens, j)) own.push_back(j);
      if (own.empty()) { clear = true; break; }
      if (!have || own.size() < least.size()) { least = own; have = true; }
    }
    if (!clear && have && !f.shape.has_head)
      demote(f, "cannot go in along its axis: every way in is blocked by what it fastens (" + join_names(least, names) + ")");
  }
  return any;
}

// Tool uses of the manifest: on a fastener they name its tool, otherwise they are post-tools on parts,
// placed on the largest contact patch between the targets (approaching along its normal from the up
// side), or on top of a single target along `up`.
void declared_tool_uses(Builder& B, ndbg::Hooks& hooks) {
  for (std::size_t k = 0; k < B.a.tools.size(); ++k) {
    const auto& u = B.a.tools[k];
    std::string rule = "tools[" + std::to_string(k) + "] (" + u.tool + ")";
    const Tool* t = B.tool_named(u.tool, rule);
    if (u.targets.empty()) throw InputError(where_rules() + rule + ": a tool use needs targets");
    std::vector<int> targets;
    for (const auto& name : u.targets) targets.push_back(B.part_id(name, rule + ".targets"));
    targets = sorted_unique(targets);
    bool on_fastener = false;
    for (int p : targets)
      if (B.ctx->fastener_of[p] >= 0) { B.tool_for_fastener.emplace(p, t); on_fastener = true; }
    if (on_fastener) continue;
    DeclaredUse use;
    use.tool = t;
    use.targets = targets;
    ToolPose pose;
    const Patch* best = nullptr;
    for (const auto& pr : B.contacts.pairs)
      if (contains(targets, pr.a) && contains(targets, pr.b))
        for (const auto& patch : pr.patches)
          if (!patch.points.empty() && (!best || patch.area > best->area)) best = &patch;
    if (best) {
      Vec3 c = Vec3::Zero();
      for (const auto& q : best->points) c += q;
      pose.origin = c / static_cast<double>(best->points.size());
      pose.z = best->normal.dot(B.a.up) >= 0 ? best->normal : Vec3(-best->normal);
    } else {
      Aabb b;
      for (int p : targets) b.extend(B.ctx->cache->box(p));
      Vec3 up = B.a.up.normalized();
      pose.z = up;
      pose.origin = b.center() + up * (0.5 * std::abs(b.size().dot(up)));
    }
    pose.x = pose.z.unitOrthogonal();
    use.option = make_option(*B.ctx->cache, *t, pose, B.tol);
    B.ctx->uses.push_back(std::move(use));
    hooks.tool_uses.push_back({t->name, targets});
  }
}

// The generic tool of a fastener whose head no tool of the library drives: the envelope of its family
// (a screwdriver for headed screws, a socket wrench for bolts and nuts, a hand for headless ones) in the
// size nearest to the fastener's, named e.g. "generic-screwdriver-M4"; a bit reaches 0.3 x the size into
// the head.
const Tool* generic_tool(Builder& B, const FastenerInfo& f) {
  std::string word = fastener_word(B.ctx->names[f.part]);
  std::string family = "phillips", label = "screwdriver";
  if (word == "bolt" || word == "nut" || word == "locknut" || word == "hexnut" || word == "wingnut" ||
      (word.empty() && f.shape.ring)) { family = "socket_wrench"; label = "socket"; }
  else if (!f.shape.has_head && !f.shape.ring && word != "screw" && word != "woodscrew") { family = "human_hand"; label = "hand"; }
  const Tool* best = nullptr;
  double best_err = 0;
  for (const auto& t : B.library.tools) {
    if (t.family != family) continue;
    double err = std::numeric_limits<double>::infinity();
    for (double x : t.fits) err = std::min(err, std::abs(x - f.size));
    if (t.fits_max >= t.fits_min) err = f.size < t.fits_min ? t.fits_min - f.size : f.size > t.fits_max ? f.size - t.fits_max : 0;
    if (!best || err < best_err) { best = &t; best_err = err; }
  }
  if (!best) return nullptr;
  Tool g = *best;
  // Its bit engages at most 0.3 x the size deep: the recess of an unknown head may be shallow.
  if (g.engage.mode == "recess") {
    const double floor_z = -std::min(g.engage.depth, 0.3 * f.size);
    g.engage.depth = -floor_z;
    for (auto& pr : g.geometry) {
      pr.from.z() = std::max(pr.from.z(), floor_z);
      pr.to.z() = std::max(pr.to.z(), floor_z);
      pr.min.z() = std::max(pr.min.z(), floor_z);
    }
    g.box.min.z() = std::max(g.box.min.z(), floor_z);
  }
  g.name = "generic-" + label + "-M" + fmt(f.size);
  g.title = "generic " + label + " for size " + fmt(f.size) + " mm (head not recognised; envelope of " + best->name + ")";
  B.ctx->generic.push_back(std::move(g));
  return &B.ctx->generic.back();
}

// How far the end of part p at `pose` (its engagement point, pose.z pointing away from it) stands proud of
// what it touches: the engagement point's height above the highest point of p's contact patches with other
// parts (a pin's head above the flange it sits on); infinity when p touches nothing.
double standing_proud(const Builder& B, int p, const ToolPose& pose) {
  double seat = -std::numeric_limits<double>::infinity();
  for (const auto& pr : B.contacts.pairs)
    if (pr.a == p || pr.b == p)
      for (const auto& patch : pr.patches)
        for (const auto& q : patch.points) seat = std::max(seat, (q - pose.origin).dot(pose.z));
  return -seat;
}

// A gripping tool (pliers, hand, gripper: engage.mode "grip") closes on what stands proud of the seat: its
// jaws reach down no further than that, so it is raised along its axis until its lowest point is clear of
// the seat (by the contact tolerance its primitives are grown by, and as much again). A target standing
// less than a millimetre proud cannot be gripped: the pose stays, and the jaws collide with the seat.
ToolPose grip_pose(const Tool& t, ToolPose pose, double proud, double tol) {
  const double reach = -t.box.min.z();   // how far the tool reaches below its engagement point
  const double depth = proud - 2 * tol;  // how far it may reach
  if (t.engage.mode == "grip" && depth >= 1.0 && depth < reach) pose.origin += (reach - depth) * pose.z;
  return pose;
}

// Tools of the fasteners (declared, named by a tool use, matched, else generic) and, at each end the
// fastener may leave by, its path (less what it is inserted into, along its axis) and tool poses.
void fastener_tools(Builder& B) {
  for (auto& f : B.ctx->fasteners) {
    const Part& part = B.a.parts[f.part];
    const FastenerDecl* d = B.declared(f.part);
    if (d && !d->tool.empty()) f.tools.push_back(B.tool_named(d->tool, "fasteners (" + part.name + ").tool"));
    else if (B.tool_for_fastener.count(f.part)) f.tools.push_back(B.tool_for_fastener[f.part]);
    else {
      auto m = match_tools(B.library, f.head, f.size);
      if (static_cast<int>(m.size()) > B.opt.max_tools_per_fastener) m.resize(B.opt.max_tools_per_fastener);
      f.tools = m;
      std::string head = f.head.empty() ? "an unrecognised head" : "head type \"" + f.head + "\"";
      if (m.empty()) {
        if (const Tool* g = generic_tool(B, f)) {
          f.tools.push_back(g);
          f.generic_tool = true;
          B.warnings.push_back("fastener \"" + part.name + "\": no tool of the library drives " + head + " of size " +
                               fmt(f.size) + " mm: its access is checked with " + g->name + " (head not recognised)");
        } else {
          B.warnings.push_back("fastener \"" + part.name + "\": no tool of the library drives " + head + " of size " +
                               fmt(f.size) + " mm: it is placed without a tool check");
        }
      }
    }
    for (const auto& [dir, swept] : B.directions(f.part)) {
      DirOption o;
      o.removal = dir;
      o.path = B.blockers(f.part, dir, swept, f.inserted);
      ToolPose pose = pose_at_end(B.meshes[f.part], f.shape, dir);
      const double proud = standing_proud(B, f.part, pose);
      for (const Tool* t : f.tools) o.tools.push_back(make_option(*B.ctx->cache, *t, grip_pose(*t, pose, proud, B.tol), B.tol, f.part));
      f.dirs.push_back(std::move(o));
    }
    if (!f.tools.empty() && f.found_by != "manifest") {
      f.why += "; head " + (f.head.empty() ? std::string("not recognised") : f.head) + ", size " + fmt(f.size) + " mm -> tools";
      for (const Tool* t : f.tools) f.why += " " + t->name;
    }
  }
}

// "obstructed by A, B", and first, when `self` (the tool's own target) is among them, that the tool's jaws
// do not open wide enough for it (grip_fits).
std::string obstruction_text(std::vector<int> parts, int self, const std::vector<std::string>& names) {
  auto at = std::find(parts.begin(), parts.end(), self);
  std::string narrow = at == parts.end() ? "" : "its jaws do not open wide enough for " + names[self];
  if (at != parts.end()) parts.erase(at);
  if (parts.empty()) return narrow.empty() ? "obstructed" : narrow;
  return (narrow.empty() ? "" : narrow + ", and ") + "obstructed by " + join_names(parts, names);
}

// The first of `tools` that can be applied (targets in_t may be touched); else nullptr and the parts
// obstructing the first one.
const ToolOption* first_feasible(const std::vector<ToolOption>& tools, const std::vector<char>& in_s,
                                 const std::vector<char>& in_t, std::vector<int>* obstructing) {
  for (const auto& o : tools) {   // only the first one's obstruction is reported
    if (feasible(o, in_s, in_t, &o == &tools.front() ? obstructing : nullptr)) return &o;
  }
  return nullptr;
}

// A nut holds its bolt: the bolt's tool must reach the bolt's head while the nut is driven. Adds the tools
// used to `tools`; false with a reason when a head cannot be held.
bool hold_heads(const Context& ctx, const FastenerInfo& f, const std::vector<char>& in_s,
                std::vector<std::string>& tools, std::vector<std::string>& reasons, bool explain) {
  const std::size_t n = ctx.names.size();
  for (int g : f.depends) {
    int gi = ctx.fastener_of[g];
    if (gi < 0) continue;
    const FastenerInfo& gf = ctx.fasteners[gi];
    if (!gf.shape.has_head || f.shape.has_head || gf.dirs.empty() || gf.dirs.front().tools.empty()) continue;
    std::vector<int> t = gf.targets;
    t.push_back(f.part);
    std::vector<int> obstructing;
    const ToolOption* chosen = first_feasible(gf.dirs.front().tools, in_s, membership(n, t), explain ? &obstructing : nullptr);
    if (!chosen) {
      reasons.push_back("the head of " + ctx.names[g] + " cannot be held with " + gf.dirs.front().tools.front().tool->name +
                        " while " + ctx.names[f.part] + " is driven: " + obstruction_text(obstructing, g, ctx.names));
      return false;
    }
    if (std::find(tools.begin(), tools.end(), chosen->tool->name) == tools.end()) tools.push_back(chosen->tool->name);
  }
  return true;
}

// Whether f can go in along -d.removal into S (membership in_s, its later fasteners already removed):
// the direction is allowed, the path is clear, its tool reaches it (not for a nut that precedes its bolt:
// it is held by its seat), its bolt's head can be held; `path_only`: the direction and the path only.
// Fills `res` when it can, else adds a reason.
bool try_direction(const Context& ctx, const FastenerInfo& f, const DirOption& d, const std::vector<char>& in_s,
                   std::vector<std::string>& reasons, ndbg::FastenerPlacement& res, bool path_only, bool explain) {
  const std::string& name = ctx.names[f.part];
  Vec3 insert = -d.removal;
  if (!direction_allowed(insert, ctx.allowed, ctx.allowed_angle_deg)) {
    reasons.push_back("inserting " + name + " along " + fmt(insert) + " is not allowed by rules.allowed_directions");
    return false;
  }
  std::vector<int> path;
  for (int j : d.path)
    if (j != f.part && in_s[j]) path.push_back(j);
  if (!path.empty()) {
    reasons.push_back("the path of " + name + " along " + fmt(insert) + " is blocked by " + join_names(path, ctx.names));
    return false;
  }
  std::vector<std::string> tools;
  if (!d.tools.empty() && !f.before_bolt && !path_only) {
    std::vector<int> obstructing;
    const ToolOption* chosen =
        first_feasible(d.tools, in_s, membership(ctx.names.size(), f.targets), explain ? &obstructing : nullptr);
    if (!chosen) {
      std::string names;
      for (std::size_t t = 0; t < d.tools.size(); ++t) names += (t ? ", " : "") + d.tools[t].tool->name;
      reasons.push_back((d.tools.size() > 1 ? "no tool of " + names + " can" : names + " cannot") + " reach " + name +
                        " from " + fmt(d.removal) + ": " + obstruction_text(obstructing, f.part, ctx.names));
      return false;
    }
    tools.push_back(chosen->tool->name);
  }
  if (!path_only && !hold_heads(ctx, f, in_s, tools, reasons, explain)) return false;
  res.ok = true;
  res.insert_direction = insert;
  res.tools = tools;
  return true;
}

// The first of the fastener's insertion directions that try_direction accepts, or why none is. The parts
// obstructing a tool are named only when no direction is accepted (a second pass, on memoised probes):
// naming them tests every part near the tool, which a placement that succeeds never needs.
ndbg::FastenerPlacement first_direction(const Context& ctx, const FastenerInfo& f, const std::vector<char>& in_s,
                                        bool path_only) {
  ndbg::FastenerPlacement res;
  std::vector<std::string> reasons;
  for (const auto& d : f.dirs)
    if (try_direction(ctx, f, d, in_s, reasons, res, path_only, false)) return res;
  reasons.clear();
  for (const auto& d : f.dirs)
    if (try_direction(ctx, f, d, in_s, reasons, res, path_only, true)) return res;   // not reached
  for (std::size_t r = 0; r < reasons.size(); ++r) res.why_not += (r ? "; " : "") + reasons[r];
  if (reasons.empty()) res.why_not = "no direction to insert " + ctx.names[f.part] + " along";
  return res;
}

// Bounds of everything a tool option may collide with, at any swing angle and on any way in (a superset of
// prepare()'s candidates, without placing the tool): the tool turning about its axis stays in the cylinder
// round that axis through its box's farthest corner; a way in along z lengthens it beyond the product, any
// other way sweeps that far round the axis.
Aabb reach_bounds(const ToolOption& o) {
  const Tool& t = *o.tool;
  const double grow = o.margin + t.engage.clearance;
  const double far = o.cache->product_box().diagonal() + t.box.diagonal() + 1;
  double r = 0;
  for (int c = 0; c < 4; ++c)
    r = std::max(r, std::hypot(c & 1 ? t.box.max.x() : t.box.min.x(), c & 2 ? t.box.max.y() : t.box.min.y()));
  double z0 = t.box.min.z(), z1 = t.box.max.z();
  for (const auto& u : t.engage.approach) {
    if (u.isApprox(Vec3::UnitZ())) z1 = std::max(z1, t.box.max.z() + far);
    else { r = std::max(r, far); z0 = std::min(z0, t.box.min.z() - far); z1 = std::max(z1, t.box.max.z() + far); }
  }
  r += grow;
  const Vec3 a = o.pose.origin + (z0 - grow) * o.pose.z, b = o.pose.origin + (z1 + grow) * o.pose.z;
  Vec3 e;
  for (int i = 0; i < 3; ++i) e[i] = r * std::sqrt(std::max(0.0, 1 - o.pose.z[i] * o.pose.z[i]));
  Aabb box;
  box.extend(a - e);
  box.extend(a + e);
  box.extend(b - e);
  box.extend(b + e);
  return box;
}

// The parts whose presence in S can change place_fastener(k, S): those on its paths, those its tools (at
// every end, angle and way in) and its bolts' tools may collide with (ToolProbes' candidates), the
// fasteners it goes in after, and those that go in after it. Every other part is too far to matter.
const std::vector<int>& placement_parts(const Context& ctx, int k) {
  if (ctx.placement_parts_made.empty()) {
    ctx.placement_parts_made.assign(ctx.fasteners.size(), 0);
    ctx.placement_parts.assign(ctx.fasteners.size(), {});
  }
  std::vector<int>& out = ctx.placement_parts[k];
  if (ctx.placement_parts_made[k]) return out;
  const FastenerInfo& f = ctx.fasteners[k];
  auto add_tools = [&](const std::vector<ToolOption>& tools) {
    for (const auto& o : tools) {
      Aabb reach = reach_bounds(o);
      for (std::size_t q = 0; q < ctx.names.size(); ++q)
        if (static_cast<int>(q) != o.owner && ctx.cache->box(static_cast<int>(q)).overlaps(reach)) out.push_back(static_cast<int>(q));
    }
  };
  for (const auto& d : f.dirs) {
    out.insert(out.end(), d.path.begin(), d.path.end());
    add_tools(d.tools);
  }
  for (int g : f.depends) {
    out.push_back(g);
    int gi = ctx.fastener_of[g];
    if (gi >= 0 && !ctx.fasteners[gi].dirs.empty()) add_tools(ctx.fasteners[gi].dirs.front().tools);
  }
  for (const auto& g : ctx.fasteners)
    if (contains(g.depends, f.part)) out.push_back(g.part);
  out = sorted_unique(out);
  ctx.placement_parts_made[k] = 1;
  return out;
}

ndbg::FastenerPlacement place_fastener_now(const Context& ctx, int k, const ndbg::PartSet& S);

// Fastener k's tool options become the calling thread's: taken before the worker starts on them, or waited
// for while it is on them.
void take_from_worker(const Context& ctx, int k) {
  if (static_cast<std::size_t>(k) < ctx.warm.size()) ctx.warm.ensure(k, [] {});
}

// What the first placement of fastener k into the whole product computes, done ahead: along its
// directions in order, the tools of the first one whose path is clear, up to the first that fits (the
// probes and box trees memoise every answer). The answer itself is not kept: only the probes are warm.
void warm_fastener(const Context& ctx, int k, const std::atomic<bool>& stop) {
  const FastenerInfo& f = ctx.fasteners[k];
  const std::vector<char> in_s(ctx.names.size(), 1), in_t = membership(ctx.names.size(), f.targets);
  for (const auto& d : f.dirs) {
    bool clear = true;
    for (int j : d.path) clear = clear && (j == f.part);
    if (!clear) continue;
    for (const auto& o : d.tools) {
      if (stop) return;
      if (feasible(o, in_s, in_t, nullptr)) return;
    }
    return;
  }
}

// Hooks::warm: every fastener's first placement (warm_fastener), in fastener order, on the calling thread;
// the planning thread takes over a fastener it needs first.
void warm_placements(const Context& ctx, const std::atomic<bool>& stop) {
  for (std::size_t k = 0; k < ctx.fasteners.size() && !stop; ++k)
    ctx.warm.claim_and_run(k, [&] { warm_fastener(ctx, static_cast<int>(k), stop); });
}

// Hooks::place_fastener (docs/constraints.md, "Placement"), memoised by the parts of S near the fastener.
ndbg::FastenerPlacement place_fastener(const Context& ctx, int k, const ndbg::PartSet& S) {
  if (!ctx.final || k < 0 || k >= static_cast<int>(ctx.fasteners.size())) return place_fastener_now(ctx, k, S);
  std::vector<int> key;
  for (int p : placement_parts(ctx, k))
    if (std::binary_search(S.begin(), S.end(), p)) key.push_back(p);
  auto memo = ctx.placements.find({k, key});
  if (memo != ctx.placements.end()) return memo->second;
  take_from_worker(ctx, k);
  for (int g : ctx.fasteners[k].depends)   // hold_heads tests its bolts' tools
    if (ctx.fastener_of[g] >= 0) take_from_worker(ctx, ctx.fastener_of[g]);
  ndbg::FastenerPlacement r = place_fastener_now(ctx, k, S);
  ctx.placements.emplace(std::make_pair(k, std::move(key)), r);
  return r;
}

// place_fastener's answer, computed.
ndbg::FastenerPlacement place_fastener_now(const Context& ctx, int k, const ndbg::PartSet& S) {
  ndbg::FastenerPlacement res;
  if (k < 0 || k >= static_cast<int>(ctx.fasteners.size())) {
    res.why_not = "no fastener #" + std::to_string(k);
    return res;
  }
  const FastenerInfo& f = ctx.fasteners[k];
  const std::string& name = ctx.names[f.part];
  std::vector<char> in_s = membership(ctx.names.size(), S);
  // Fasteners that go in after this one (its nut) are not there yet, whatever S says; the ones it goes
  // in after (its bolt) must be.
  for (const auto& g : ctx.fasteners)
    if (in_s[g.part] && contains(g.depends, f.part)) in_s[g.part] = 0;
  for (int g : f.depends)
    if (!in_s[g]) {
      res.why_not = name + " goes in after " + ctx.names[g] + ", which is not in place";
      return res;
    }
  return first_direction(ctx, f, in_s, false);
}

// Pins, dowels and rivets are pressed (or set), not driven: no tool has to turn them, head or not.
bool pressed_head(const std::string& head) { return head == "pin" || head == "dowel" || head == "rivet"; }

// Hooks::place_fastener_early: a headless or pressed fastener (nut, washer, pin, dowel) into S before the
// rest of what it fastens and before the fasteners it goes in after: the direction is allowed and the path
// is clear; no tool (it is held by its seat; its bolt is driven into it later).
ndbg::FastenerPlacement place_fastener_early(const Context& ctx, int k, const ndbg::PartSet& S) {
  ndbg::FastenerPlacement res;
  if (k < 0 || k >= static_cast<int>(ctx.fasteners.size())) {
    res.why_not = "no fastener #" + std::to_string(k);
    return res;
  }
  const FastenerInfo& f = ctx.fasteners[k];
  const std::string& name = ctx.names[f.part];
  if (f.shape.has_head && !pressed_head(f.head)) {
    res.why_not = name + " has a head: it is driven, so it goes in after all it fastens";
    return res;
  }
  std::vector<char> in_s = membership(ctx.names.size(), S);
  for (const auto& g : ctx.fasteners)
    if (contains(g.depends, f.part) || contains(f.depends, g.part)) in_s[g.part] = 0;
  return first_direction(ctx, f, in_s, true);
}

void set_targets(FastenerInfo& f) {
  std::vector<int> t = f.depends;
  t.push_back(f.part);
  f.targets = sorted_unique(t);
}

// The `after` order is a preference: a nut or washer that cannot go in after its bolt even among only the
// parts of that joint (its seat covers it, its wrench cannot reach it), but can go in before it with the
// bolt then driven into it, goes in before its bolt (a warning says why).
void nuts_before_bolts(Builder& B) {
  auto& ctx = *B.ctx;
  for (std::size_t k = 0; k < ctx.fasteners.size(); ++k) {
    FastenerInfo& f = ctx.fasteners[k];
    if (!f.shape.ring || f.shape.has_head) continue;
    for (int g : std::vector<int>(f.depends)) {
      FastenerInfo& gf = *B.info_of(g);
      if (!gf.shape.has_head) continue;
      std::vector<int> joint = f.fastens;
      joint.insert(joint.end(), gf.fastens.begin(), gf.fastens.end());
      joint.insert(joint.end(), gf.depends.begin(), gf.depends.end());
      joint.push_back(f.part);
      joint.push_back(g);
      joint = sorted_unique(joint);
      ndbg::FastenerPlacement after = place_fastener(ctx, static_cast<int>(k), joint);
      if (after.ok) continue;
      f.depends.erase(std::find(f.depends.begin(), f.depends.end(), g));
      gf.depends = sorted_unique([&] { auto v = gf.depends; v.push_back(f.part); return v; }());
      f.before_bolt = true;
      set_targets(f);
      set_targets(gf);
      ndbg::FastenerPlacement before = place_fastener(ctx, static_cast<int>(k), joint);
      ndbg::FastenerPlacement bolt = place_fastener(ctx, ctx.fastener_of[g], joint);
      if (before.ok && bolt.ok) {
        std::string w = ctx.names[f.part] + " goes in before its bolt " + ctx.names[g] + " (held by its seat, no tool of its own; the bolt is driven into it): after the bolt, " + after.why_not;
        B.warnings.push_back("fastener \"" + ctx.names[f.part] + "\": " + w);
        f.why += "; " + w;
        continue;
      }
      f.depends = sorted_unique([&] { auto v = f.depends; v.push_back(g); return v; }());
      gf.depends.erase(std::find(gf.depends.begin(), gf.depends.end(), f.part));
      f.before_bolt = false;
      set_targets(f);
      set_targets(gf);
    }
  }
}

// FastenerUse::why gets the order and the insertions; ConstraintsInfo the fasteners, the insertion
// interferences and the warnings; the hooks the fasteners and required subassemblies.
void record(Builder& B, ndbg::Hooks& hooks, ConstraintsInfo* info) {
  auto& ctx = *B.ctx;
  std::vector<Interference> insertions;
  for (auto& f : ctx.fasteners) {
    if (!f.depends.empty()) f.why += "; goes in after " + join_names(f.depends, ctx.names);
    for (int g : f.depends) {
      const FastenerInfo& gf = ctx.fasteners[ctx.fastener_of[g]];
      if (f.shape.ring && !f.shape.has_head && gf.shape.has_head && !gf.tools.empty())
        f.why += ", holding the head of " + ctx.names[g] + " with " + gf.tools.front()->name;
    }
    for (int j : f.inserted)
      for (const auto& x : B.contacts.interferences)
        if ((x.a == f.part && x.b == j) || (x.b == f.part && x.a == j)) {
          f.why += "; inserted into " + ctx.names[j] + " (interference " + fmt(x.depth) +
                   " mm: threading or pressing along its axis, not joined)";
          if (f.part < j || ctx.fastener_of[j] < 0) insertions.push_back(x);
          break;
        }
  }
  std::sort(insertions.begin(), insertions.end(), [](const Interference& x, const Interference& y) {
    return std::tie(x.a, x.b) < std::tie(y.a, y.b);
  });
  insertions.erase(std::unique(insertions.begin(), insertions.end(), [](const Interference& x, const Interference& y) {
    return x.a == y.a && x.b == y.b;
  }), insertions.end());
  if (info) {
    info->fasteners.clear();
    for (const auto& f : ctx.fasteners) {
      FastenerUse u;
      u.name = ctx.names[f.part];
      for (int p : f.fastens) u.fastens.push_back(ctx.names[p]);
      u.found_by = f.found_by;
      u.tool = f.tools.empty() || f.before_bolt ? "" : f.tools.front()->name + (f.generic_tool ? " (head not recognised)" : "");
      u.why = f.why;
      info->fasteners.push_back(u);
    }
    info->warnings = B.warnings;
    info->insertions = insertions;
  }
  // `early` (and the planner's last resort, ordinary part): headless fasteners and pressed ones (pins,
  // dowels, rivets), which need no driving tool; a driven screw or bolt whose tool cannot reach stays a lock.
  for (const auto& f : ctx.fasteners)
    hooks.fasteners.push_back({f.part, f.fastens, f.depends, !f.shape.has_head || pressed_head(f.head)});
  hooks.required = ctx.required;
}

// Hooks::bindings: required subassemblies strictly inside S, declared tool uses obstructed in S.
std::vector<ndbg::Binding> bindings(const Context& ctx, const ndbg::PartSet& S) {
  std::vector<ndbg::Binding> out;
  std::vector<int> s = sorted_unique(S);
  auto subset = [&](const std::vector<int>& t) { return std::includes(s.begin(), s.end(), t.begin(), t.end()); };
  for (const auto& r : ctx.required)
    if (s.size() > r.parts.size() && subset(r.parts))
      out.push_back({r.parts, "required subassembly \"" + r.name + "\" (" + join_names(r.parts, ctx.names) + ")"});
  if (ctx.uses.empty()) return out;
  std::vector<char> in_s = membership(ctx.names.size(), s);
  for (const auto& u : ctx.uses) {
    if (!subset(u.targets)) continue;
    std::vector<int> obstructing;
    if (feasible(u.option, in_s, membership(ctx.names.size(), u.targets), &obstructing)) continue;
    out.push_back({u.targets, "tool " + u.tool->name + " on " + join_names(u.targets, ctx.names) +
                                  " is obstructed by " + join_names(obstructing, ctx.names)});
  }
  return out;
}

}  // namespace

ShapeCache precompute_shapes(const Assembly& a, const std::vector<Mesh>& meshes, const ConstraintOptions& opt) {
  const std::size_t n = std::min(a.parts.size(), meshes.size());
  ShapeCache c;
  c.volume.assign(meshes.size(), 0);
  c.shapes.resize(meshes.size());
  c.analysed.assign(meshes.size(), 0);
  Aabb product;
  std::vector<Aabb> boxes(n);
  double total = 0;
  for (std::size_t p = 0; p < n; ++p) {
    boxes[p] = bounds(meshes[p]);
    product.extend(boxes[p]);
    c.volume[p] = std::abs(signed_volume(meshes[p]));
    total += c.volume[p];
  }
  std::set<std::string> declared;
  for (const auto& f : a.fasteners) declared.insert(f.part);
  for (std::size_t p = 0; p < n; ++p) {
    const Part& part = a.parts[p];
    bool ask = declared.count(part.name) || part.kind == "fastener" ||
               (!(part.kind_declared && part.kind == "part") &&
                ((opt.detect_by_name && !fastener_word(part.name).empty()) ||
                 (opt.detect_by_shape && small_enough(opt, boxes[p], product, c.volume[p], total))));
    if (!ask) continue;
    c.shapes[p] = analyse_fastener_shape(meshes[p]);
    c.analysed[p] = 1;
  }
  return c;
}

ndbg::Hooks make_hooks(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSet& contacts,
                       const ToolLibrary& library, ConstraintsInfo* info, const ConstraintOptions& opt) {
  if (meshes.size() != a.parts.size())
    throw InputError(std::string(kMeshStoreFile) + ": holds " + std::to_string(meshes.size()) + " meshes for " +
                     std::to_string(a.parts.size()) + " parts of " + kAssemblyFile);
  if (opt.shapes && (opt.shapes->analysed.size() != meshes.size() || opt.shapes->volume.size() != meshes.size()))
    throw std::logic_error("make_hooks: ConstraintOptions::shapes is for another product");
  Builder B(a, meshes, contacts, library, opt);
  ndbg::Hooks hooks;
  contact_graph(B);
  user_rules(B, hooks);
  required_subassemblies(B);
  find_fasteners(B);
  for (int round = 0; round <= B.n; ++round) {   // each round demotes a fastener or ends
    fastener_infos(B);
    fastener_order(B);
    fastened_parts(B);
    drop_fastening_nothing(B);
    if (!insertions_and_demotions(B)) break;
  }
  declared_tool_uses(B, hooks);
  fastener_tools(B);
  nuts_before_bolts(B);
  record(B, hooks, info);
  std::shared_ptr<const Context> ctx = B.ctx;
  if (!ctx->allowed.empty())
    hooks.allowed_insertion = [ctx](const Vec3& d) { return direction_allowed(d, ctx->allowed, ctx->allowed_angle_deg); };
  if (!ctx->required.empty() || !ctx->uses.empty())
    hooks.bindings = [ctx](const ndbg::PartSet& S) { return bindings(*ctx, S); };
  hooks.place_fastener = [ctx](int k, const ndbg::PartSet& S) { return place_fastener(*ctx, k, S); };
  hooks.place_fastener_early = [ctx](int k, const ndbg::PartSet& S) { return place_fastener_early(*ctx, k, S); };
  B.ctx->final = true;
  if (!ctx->fasteners.empty()) {
    B.ctx->warm = ClaimSlots(ctx->fasteners.size());
    hooks.warm = [ctx](const std::atomic<bool>& stop) { warm_placements(*ctx, stop); };
  }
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
