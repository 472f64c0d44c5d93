// What the files of make_hooks share (paper, section 8): the tool options and their probes, the fasteners'
// records, the hooks' Context and the Builder that make_hooks runs its stages over; one file per stage.
#pragma once
#include "constraints/access.h"
#include "constraints/constraints.h"
#include "geom/sweep.h"
#include "core/claims.h"
#include "core/error.h"
#include "core/io.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

namespace asmplan::constraints::detail {

using asmplan::fmt;

constexpr int kAngles = 24;          // tool orientations about its axis: every 15 degrees
constexpr double kAngleStep = 360.0 / kAngles;

inline std::string where_rules() { return std::string(kAssemblyFile) + ": manifest rule "; }

// Numbers in messages: %.4g, with round-off about zero shown as 0.
inline double snap(double x) { return std::abs(x) < 5e-10 ? 0.0 : x; }
inline std::string fmt(const Vec3& v) {
  return "(" + fmt("%.4g", snap(v.x())) + ", " + fmt("%.4g", snap(v.y())) + ", " + fmt("%.4g", snap(v.z())) + ")";
}

inline std::string join_names(const std::vector<int>& ids, const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t k = 0; k < ids.size(); ++k) s += (k ? ", " : "") + names[ids[k]];
  return s;
}
inline std::vector<int> sorted_unique(std::vector<int> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}
inline bool contains(const std::vector<int>& sorted, int x) { return std::binary_search(sorted.begin(), sorted.end(), x); }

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
  int under = -1;                  // a washer: the fastener (screw, bolt or nut) whose head or face it lies
                                   // under, coaxial; it fastens what that one fastens, so it goes in with it
  bool before_bolt = false;        // a nut or washer that goes in before its bolt (no tool: held by its
                                   // seat, the bolt is driven into it)
  bool generic_tool = false;       // its head was not recognised: tools are generic envelopes
  bool driven = false;             // a screw or bolt (driven_fasteners): it goes in only after all it
                                   // fastens, never early into one of its parts
  bool by_hand = false;            // driven, but no matched tool reaches it even among only the parts of
                                   // its joint (hand_driven): placed without a tool check, with a warning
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
inline std::vector<char> membership(std::size_t n, const std::vector<int>& s) {
  std::vector<char> m(n, 0);
  for (int x : s)
    if (x >= 0 && static_cast<std::size_t>(x) < n) m[x] = 1;
  return m;
}

using Paths = std::vector<std::pair<Vec3, std::vector<int>>>;

inline double product_tolerance(const Assembly& a) { return a.tolerance > 0 ? a.tolerance : std::max(1e-6, 1e-4 * a.box().diagonal()); }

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
  bool disconnected_said = false;              // warnings says the product is in pieces (rules.cpp)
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

// Pins, dowels and rivets are pressed (or set), not driven: no tool has to turn them, head or not.
inline bool pressed_head(const std::string& head) { return head == "pin" || head == "dowel" || head == "rivet"; }

// tool_probe.cpp
ToolOption make_option(GeometryCache& cache, const Tool& tool, const ToolPose& pose, double margin, int owner = -1);
bool feasible(const ToolOption& o, const std::vector<char>& in_s, const std::vector<char>& in_t,
              std::vector<int>* obstructing);
Aabb reach_bounds(const ToolOption& o);
// rules.cpp
void contact_graph(Builder& B);
void user_rules(Builder& B, ndbg::Hooks& hooks);
void required_subassemblies(Builder& B);
// fastener_paths.cpp
void sweep_paths(Builder& B);
// fastener_detect.cpp
bool small_enough(const ConstraintOptions& opt, const Aabb& box, const Aabb& product, double volume, double total);
void find_fasteners(Builder& B);
void fastener_infos(Builder& B);
void fastener_order(Builder& B);
void fastened_parts(Builder& B);
void set_targets(FastenerInfo& f);
void drop_fastening_nothing(Builder& B);
bool insertions_and_demotions(Builder& B);
void driven_fasteners(Builder& B);
// tool_assign.cpp
void declared_tool_uses(Builder& B, ndbg::Hooks& hooks);
void fastener_tools(Builder& B);
// fastener_place.cpp
ndbg::FastenerPlacement place_fastener(const Context& ctx, int k, const ndbg::PartSet& S);
ndbg::FastenerPlacement place_fastener_early(const Context& ctx, int k, const ndbg::PartSet& S);
void nuts_before_bolts(Builder& B);
void hand_driven(Builder& B);
// fastener_warm.cpp
void take_from_worker(const Context& ctx, int k);
void warm_placements(const Context& ctx, const std::atomic<bool>& stop);

}  // namespace asmplan::constraints::detail
