// The non-directional blocking graph for infinitesimal translations (paper, 3, 4.3 and 6.2): blocking
// constraints from contact patches, candidate directions on S^2 (arrangement vertices of the great circles
// {d . n = 0}), directional blocking graphs G(d), strong components, and the partition search that turns
// them into an assembly plan. Pure combinatorics and geometry of directions: the extended (one-step,
// to infinity) motion check comes in as a function object, so the search is testable without meshes.
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/geometry.h"
#include "core/plan.h"
#include "ndbg/hooks.h"
#include <chrono>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace asmplan::ndbg {

// One blocking constraint: part b blocks part a along every d with n . d < -eps (arc a -> b in G(d)),
// and a blocks b along every d with n . d > eps (arc b -> a). `n` is a clustered contact normal (unit),
// pointing from b into a, as in core/contact_set.h.
// A weak constraint (from an edge or point contact, docs/blocking-rule.md) gives its arc only where the
// geometry confirms it (ExtendedCheck::confirm); a hard one (a face patch) always does.
struct Constraint {
  int a = 0, b = 0;
  Vec3 n = Vec3::UnitZ();
  int cluster = -1;       // index into Problem::normals
  bool weak = false;      // from an edge or point contact: blocks only where confirmed
  // The contact points of the constraint (the vertices of its patches, paper 4.3: a plane-plane contact
  // is the point-plane contacts at the vertices of the overlap's convex hull), deduplicated and at most
  // kMaxConstraintPoints (the farthest ones first). Used by the infinitesimal rigid-motion test (twist.h).
  std::vector<Vec3> points;
};
constexpr std::size_t kMaxConstraintPoints = 16;

// Everything the search needs, derived once from the assembly and its contacts.
struct Problem {
  std::vector<std::string> names;                // part names by id
  std::vector<Constraint> constraints;           // deduplicated per pair and cluster
  std::vector<Vec3> normals;                     // cluster representatives (unit); n and -n are distinct
  double eps = 0;                                // sliding slack: |n . d| <= eps is sliding, not blocking
  std::vector<std::vector<int>> contact_adj;     // contact graph G_C (sorted adjacency), incl. interferences
  std::vector<double> volume;                    // per part, mm^3: the largest part of S stays in the base side
  std::vector<Aabb> boxes;                       // per part, in U (mm): escape distances of motions (issue 12)
  std::vector<int> unit;                         // joined unit of each part (smallest part id of the unit)
  std::vector<std::string> unit_reason;          // per part: why it is joined ("" when alone)
  Vec3 up = Vec3::UnitZ();
  std::vector<Vec3> axes;                        // principal axes of the product (unit, both signs added later)
  std::vector<Vec3> extra_directions;            // more removal directions to try (e.g. the allowed ones)
  // Set when weak constraints are confirmed by geometry (ExtendedCheck::confirm wired, see
  // use_weak_rule): the arrangement of candidate directions is then built from hard normals only.
  bool weak_confirmed = false;
  int size() const { return static_cast<int>(names.size()); }
};

struct ProblemSettings {
  double cluster_angle_deg = 0.2;   // normals closer than this are one cluster
};

// Builds the problem: constraints from the patches, clustered normals, units joined by interferences
// with policy "join" (union-find), the contact graph. Throws InputError when the contacts name unknown parts.
Problem make_problem(const Assembly& a, const ContactSet& c, const ProblemSettings& s = {});

// A directed graph on 0..n-1 (adjacency lists, sorted, no duplicates).
using Digraph = std::vector<std::vector<int>>;

// Whether part a, starting to move along unit d, is really blocked by part b: the weak rule's geometric
// confirmation (docs/blocking-rule.md). Symmetric: confirm(a, b, d) == confirm(b, a, -d). Empty: every
// weak constraint counts as hard.
using ConfirmBlock = std::function<bool(int a, int b, const Vec3& d)>;

// Does constraint c put an arc into G(d)? +1: a -> b (b blocks a), -1: b -> a, 0: none. A weak constraint
// gives its arc only when `confirm` (if not empty) confirms it.
int constraint_arc(const Problem& p, const Constraint& c, const Vec3& d, const ConfirmBlock& confirm);

// The infinitesimal DBG G(d) over all parts: arc a -> b when b blocks a along d (unit d). Arcs between
// parts of one unit are kept (callers contract units). Weak constraints count only where `confirm` says so.
Digraph infinitesimal_dbg(const Problem& p, const Vec3& d, const ConfirmBlock& confirm = {});

// Strong components by Tarjan's algorithm: comp[v] in 0..k-1, numbered in reverse topological order of the
// condensation (a component's successors have smaller numbers; component 0 is a sink).
std::vector<int> strong_components(const Digraph& g, int* count = nullptr);

// Vertices reachable from `from` (including it), sorted.
std::vector<int> closure(const Digraph& g, const std::vector<int>& from);

// Candidate removal directions for the constraints `cs` (indices into p.constraints): the arrangement
// vertices +-(n_i x n_j) of their clustered normals, the normals themselves, a point on a lone great circle,
// the principal axes and p.extra_directions; deduplicated, unit, in a deterministic order.
std::vector<Vec3> candidate_directions(const Problem& p, const std::vector<int>& cs);

// Representative directions inside the cells of the arrangement around the vertex v (the midpoints of the
// cells' sectors, halfway to the next great circle): tried when the extended check rejects v.
std::vector<Vec3> cell_directions(const Problem& p, const std::vector<int>& cs, const Vec3& v);

// Motions beyond one translation (issue 12, paper 5 and 6; docs/search.md, extension points 1 and 2),
// injected like the translation sweep so that ndbg/ stays free of FCL and OMPL. `moving` and `staying` are
// global part ids; poses are those of core/plan.h (relative to the assembled placement, insertion order,
// the last one the identity). Empty functions: the planner uses translations only.
struct MotionCheck {
  // The exact check of a given motion: the pairs (moving part, staying part) that collide deeper than the
  // tolerance anywhere along `path` (straight lines and slerps between the poses). Empty result: free.
  std::function<std::vector<std::pair<int, int>>(const PartSet& moving, const PartSet& staying,
                                                 const std::vector<Pose>& path)>
      collisions;
  // A collision-free path of `moving` from outside the product's bounding box to its assembled placement,
  // searched within `budget_s` seconds: true and the (shortened) poses when found; false and why not
  // ("budget of 2 s spent", "no path").
  std::function<bool(const PartSet& moving, const PartSet& staying, double budget_s, std::vector<Pose>& path,
                     std::string& why)>
      find_path;
  // Optional geometry for the rotation candidates (issue 24, motion/angles.cpp): the moving parts' centroid
  // and principal axes of inertia (columns; false: unknown), and the turns about the unit axis (radians in
  // (0, pi], right-handed, ascending) that make a moving face parallel to a staying face near it.
  std::function<bool(const PartSet& moving, Vec3& centroid, Mat3& axes)> principal;
  std::function<std::vector<double>(const PartSet& moving, const PartSet& staying, const Vec3& axis)> turn_angles;
};

// Stability under gravity (issue 14, paper 8.3), injected: the parts of the subassembly S (global part
// ids) that must be held or fixtured for S to stay put in the assembly orientation with `base` (a part of
// S) fixed; empty when S is stable. Called for accepted operations only, never inside the candidate loop.
using HoldCheck = std::function<std::vector<int>(const PartSet& S, int base)>;

// The extended check, injected: the parts that part i hits when translated alone along the unit direction
// d to infinity (deeper than the tolerance). "i hits j along d" is the same as "j hits i along -d".
struct ExtendedCheck {
  std::function<std::vector<int>(int i, const Vec3& d)> hits;
  // Optional detail for reasons: how far i travels along d before hitting j, and where. Empty: none.
  std::function<bool(int i, int j, const Vec3& d, double& distance, Vec3& at)> detail;
  std::function<long()> sweeps;    // optional: sweeps performed so far
  // The weak rule (docs/blocking-rule.md): is the weak arc a -> b of G(d) real? Empty: weak = hard.
  ConfirmBlock confirm;
  MotionCheck motion;   // rotations and paths (issue 12); empty: translations only
  HoldCheck hold;       // stability (issue 14); empty: every step is reported stable
  // Toleranced parts (issue 26): is the operation (moving leaves along unit removal direction d, staying stays)
  // fragile, i.e. not feasible for every instance within tolerance? Empty: no step is fragile.
  std::function<bool(const PartSet& moving, const PartSet& staying, const Vec3& d)> fragile;
};

// Wires the weak rule: check.confirm = confirm, and p.weak_confirmed (hard-only arrangement) when it is set.
void use_weak_rule(Problem& p, ExtendedCheck& check, ConfirmBlock confirm);

// The cost of a plan (issue 13, docs/search.md): a weighted sum of counts over its steps in assembly order.
// A negative weight rewards its term.
struct Objective {
  double reorientations = 10;   // consecutive steps whose insertion directions differ (the work is turned)
  double directions = 1;        // distinct insertion directions
  double tools = 3;             // tool changes: a step needing a tool other than the one used last
  double holds = 5;             // steps after which the subassembly must be held (ExtendedCheck::hold)
  double parallel = 0;          // non-linear steps: the moving side was itself assembled by earlier steps
  double depth = 0;             // depth of the assembly tree, in steps
  // Steps that hold at nominal but not for every instance within tolerance (issue 26, docs/tolerances.md;
  // ExtendedCheck::fragile). Counted, and printed by objective_text, only when `tolerance` is set (the plan
  // stage sets it when some part has a positional tolerance): without tolerance the objective is as before.
  double fragile = 20;
  bool tolerance = false;
};

// Parses "reorientations=10,tools=3,...": the named terms replace the defaults, the others keep them.
// Throws InputError naming the bad term ("--objective: unknown term \"reorient\" (terms: ...)").
Objective parse_objective(const std::string& text);
// "reorientations=10,directions=1,tools=3,holds=5,parallel=0,depth=0" (every term, %g).
std::string objective_text(const Objective& w);

// The terms of a plan's cost and their weighted sum. `held` (per step, may be empty) marks the steps that
// need holding; where it is empty a step needs holding when it is not `stable` or has `hold` parts.
struct PlanCost {
  long reorientations = 0, directions = 0, tools = 0, holds = 0, parallel = 0, depth = 0;
  long fragile = 0;   // issue 26: steps marked fragile (`fragile`, else Step::robust false); 0 without w.tolerance
  double total = 0;
};
PlanCost plan_cost(const Plan& plan, const Objective& w, const std::vector<char>& held = {},
                   const std::vector<char>& fragile = {});

// How the search runs and what it may spend. Every search is budgeted per node of the assembly tree (one
// subassembly being split), so the cost grows with the number of nodes (about 2 x parts) times a constant
// number of DBGs (each linear in the constraints) and extended checks (each linear in the parts): about
// quadratic in the part count. A search that stops at its budget says so in Plan::limits; a node left
// unsplit by a budget or the time limit makes the plan "partial", not "infeasible" (docs/plan-json.md).
struct PlanSettings {
  std::string strategy = "linear";   // "linear": one unit at a time when possible; "balanced": even halves
  int verbose = 1;                   // 0 quiet, 1 progress, 2 detail (stderr)
  int max_cell_vertices = 64;        // vertices whose surrounding cells are tried after a rejection, per node
  int max_directions = 20000;        // candidate directions whose DBG is built, per node, and at most
  long max_dbg_work = 50000000;      // constraint tests (directions x constraints of the node) per node
  long max_confirms = 20000;          // new confirmations of weak constraints (short sweeps) per node
  int max_checks = 400;              // extended checks of candidate operations, per node
  long max_subassemblies = 20000;    // candidate operations moving several units, queued per node
  int max_explained_units = 16;      // units described in the reason of a locked subassembly
  int max_explain_checks = 64;       // extended checks an explanation may sweep anew (cached ones are free)
  // The time limit: no search starts and no sweep is made after `deadline`; the plan is then "partial"
  // (or "infeasible" when some subassembly was proven locked). `time_limit` is its length in seconds, for
  // the messages (0: no limit, with deadline = max()).
  double time_limit = 0;
  std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
  // Polled with the deadline: true ends the search as the deadline does (an interrupt, SIGINT); empty: never.
  std::function<bool()> stop;
  // Motions beyond one translation (issue 12, docs/motions.md), tried only at a node that no translation
  // splits and only when ExtendedCheck::motion is wired: exact checks of rotation and two-leg candidates
  // (MotionCheck::collisions) per node, path queries (MotionCheck::find_path) per node and the budget of
  // one query in seconds; all of it also stops at `deadline`.
  int max_motion_checks = 600;
  double motion_budget_s = 4.0;      // CPU seconds of those exact checks per node (long parts turn slowly)
  int max_path_queries = 4;
  double path_budget_s = 2.0;
  double twist_slack_deg = 6.0;      // sliding slack of the twist test (tessellated curved contacts)
  // Optional progress: the current state (what, parts placed, parts in all). Called on the planning thread
  // at most a few times per second; must be cheap (core/progress.h's Progress::set is).
  std::function<void(const std::string& what, long done, long total)> progress;
  // The AND/OR search (issue 13, docs/search.md): after the greedy descent (the first plan found, the
  // incumbent), up to `max_operations` feasible operations per subassembly are enumerated and the plan of
  // least `objective` cost is chosen; the search stops after `search_budget` seconds (0: the first plan
  // only), `max_search_nodes` subassemblies or the time limit, and the incumbent stands where it stopped.
  int max_operations = 4;
  double search_budget = 3;
  long max_search_nodes = 2000;
  Objective objective;
  // The greedy descent prefers stable steps among otherwise equal candidates (issue 14, andor.cpp
  // prefer_stable; needs objective.holds and ExtendedCheck::hold). False: plain score order.
  bool prefer_stable = true;
};

// Assembly by disassembly: recursive partitioning of the product into a binary assembly tree and the linear
// order of its operations (assembly order), honouring every field of `hooks`. Never throws for an
// infeasible product: the plan's status says "infeasible" and `locked` says why. Status "complete" means
// every part is in a step (or the product has one part); "partial": a budget or the time limit left some
// subassembly unsplit (`locked` and `limits` say which and why); "infeasible": some subassembly was proven
// locked (or a fastener could not be placed).
Plan plan_assembly(const Problem& p, const Hooks& hooks, const ExtendedCheck& check, const PlanSettings& s);

// Canonical text of a direction for messages: "+Z", "-X" or "(0.707, 0, 0.707)".
std::string direction_name(const Vec3& d);

}  // namespace asmplan::ndbg

namespace asmplan::ndbg {

// A one-step partition of the whole product (paper, 6.2): `moving` leaves along `d`, the rest stays.
struct Partition {
  Vec3 d;
  PartSet moving;
};

// Every feasible one-step partition of the product (up to the complement), by the arrangement-vertex method:
// candidate directions, G(d), every set of units closed under its arcs, the extended check, and the cells
// around rejected vertices. Exponential in the number of units: for small products and tests (units <= 16).
// Each partition is returned once, with the first direction found; `moving` is the side not holding part 0.
std::vector<Partition> single_step_partitions(const Problem& p, const ExtendedCheck& check);

}  // namespace asmplan::ndbg
