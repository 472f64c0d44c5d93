// Internal declarations of the sequence search (planner.cpp, local_view.cpp, local_dbg.cpp,
// fastener_steps.cpp, explain.cpp): the per-node local view of a subassembly, candidate operations and the
// Planner state shared by the recursion (paper, 2, 6.2 and 8). Internal to ndbg/: include nowhere else.
#pragma once
#include "ndbg/ndbg.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cmath>
#include <map>
#include <queue>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace asmplan::ndbg::detail {

// Directions as map keys: rounded to 1e-7.
using Key = std::array<long long, 3>;
inline Key key_of(const Vec3& d) {
  return {std::llround(d.x() * 1e7), std::llround(d.y() * 1e7), std::llround(d.z() * 1e7)};
}

// Snaps a unit direction to a principal axis when it is within 1e-6 of it (tessellation noise), and
// turns negative zeros into zeros.
Vec3 tidy_direction(Vec3 d);
// "a, b, c, ... (N in all)" after `cap` names.
std::string join_names(const std::vector<std::string>& names, std::size_t cap = 12);
// "(x, y, z)" with 4 significant digits.
std::string point_name(const Vec3& p);

// A candidate operation at one node: units `moving` leave along `d`.
struct Candidate {
  std::vector<long> score;
  Vec3 d;
  std::vector<int> moving;   // local unit indices, sorted
  bool derived = false;      // already passed the connectivity rule (derive)
  // Motions beyond one translation (issue 12, motions.cpp): "translation" | "rotation" | "path", and for
  // the latter two the poses in insertion order (core/plan.h); `d` is then the removal direction of the
  // translating leg that insert_direction names (docs/motions.md).
  std::string motion = "translation";
  std::vector<Pose> path;
  Candidate() = default;
  Candidate(std::vector<long> sc, const Vec3& dir, std::vector<int> m, bool der)
      : score(std::move(sc)), d(dir), moving(std::move(m)), derived(der) {}
  bool operator<(const Candidate& o) const { return score > o.score; }   // min-heap by score
};

// Per-node view of a subassembly S: its non-fastener parts P grouped into local units (joined parts and
// hook bindings), the constraints between units, the rule arcs and the contact graph on units.
struct Local {
  PartSet S, P, F;
  std::vector<int> unit_of;                 // global part id -> local unit, -1 when not in P
  std::vector<std::vector<int>> units;      // local unit -> global part ids
  std::vector<std::string> bind_reasons;
  std::vector<int> early_bound;             // fasteners whose parts were bound though they could go in early
  std::vector<int> cs;                      // constraints between different local units
  Digraph rule;                             // precedence and base-part arcs (direction independent)
  std::vector<std::vector<int>> conn;       // contact graph on units (with fasteners' virtual edges)
  int base_unit = -1;
  int heaviest = -1;                        // the part of P with the largest volume
  std::vector<int> comp;                    // connected component of each unit
  int ncomp = 0;
  std::map<Key, Digraph> geo;               // geometric unit DBG per direction (a bounded cache)
  std::size_t geo_size = 0;                 // bytes held in `geo`
  std::map<Key, Digraph> hard;              // the same from hard constraints only (no weak arc, no sweep)
  std::size_t hard_size = 0;                // bytes held in `hard`
  std::vector<int> weak_cs;                 // the weak constraints among cs
  std::vector<std::vector<int>> weak_of_unit;   // per unit, its weak constraints (ascending), on first use
  std::set<Key> evaluated;                  // every direction whose DBG was built at this node
};

// Union-find over the parts P of a node while its units are built (the root of a set is its smallest id).
struct UnitSets {
  std::vector<int> parent;   // per part id: its parent, -1 when not in P
  explicit UnitSets(int n) : parent(n, -1) {}
  void add(int k) { parent[k] = k; }
  bool has(int k) const { return k >= 0 && k < static_cast<int>(parent.size()) && parent[k] >= 0; }
  int root(int x) {
    int r = x;
    while (parent[r] != r) r = parent[r];
    while (parent[x] != r) {   // path compression
      int next = parent[x];
      parent[x] = r;
      x = next;
    }
    return r;
  }
  void unite(int a, int b) {
    int ra = root(a), rb = root(b);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  }
};

// The split of S chosen by decide(): base side B, moving side M (leaving along d), and the fasteners
// placed right after the operation; `leaf` instead when S is not split.
struct Decision {
  bool split = false;
  TreeNode leaf;
  PartSet B, M, here;            // `here` in the order add_fasteners is to try them
  Vec3 d = Vec3::Zero();
  std::string motion = "translation";   // and `path` for "rotation" and "path" (Candidate)
  std::vector<Pose> path;
  bool moving_first = false;     // the moving side's steps come before the base side's (andor.cpp)
};

// ---- the AND/OR graph of subassemblies (andor.cpp, docs/search.md)
// One step as the objective sees it: its insertion direction and tool (interned ids, -1: none), whether the
// subassembly after it must be held.
struct StepFacts {
  int dir = -1, tool = -1;
  bool held = false;
  bool fragile = false;   // issue 26: the step is not feasible for every instance within tolerance
};

// A block of consecutive steps (one subtree's, in one order), as much as concatenating it needs: the
// additive cost terms, the first and last direction and tool, the directions used (a bit each, ids past
// 63 share the last bit), the tree depth. `op`, `b`, `m`, `order` point back to what built it.
struct Seq {
  double add = 0;
  int first_dir = -1, last_dir = -1, first_tool = -1, last_tool = -1;
  std::uint64_t dirs = 0;
  int depth = 0;
  long steps = 0;
  int op = -1, b = -1, m = -1, order = 0;   // order: bit 0 moving side first, the rest the fastener order
};

// An OR branch of a subassembly: one feasible operation (an AND arc to its two sides), the orders in which
// its fasteners may be placed (as add_fasteners will place them) and the facts of the steps it makes.
struct AndOrOp {
  Decision dec;
  StepFacts join;
  std::vector<std::vector<int>> orders;
  std::vector<std::vector<StepFacts>> facts;   // per order, one per fastener
};

// A node of the AND/OR graph: a subassembly, memoised by part set. `seqs`: its best blocks, one per
// (first, last direction and tool), at most a few, cheapest first; empty when no plan of it is known.
struct AndOrNode {
  int state = 0;                          // 0 new, 1 summarised
  bool leaf = false;                      // one unit: its steps (fasteners of the unit) are `leaf_steps`
  std::vector<StepFacts> leaf_steps;
  std::vector<AndOrOp> ops;
  std::vector<Seq> seqs;
};

// The best-first search of one node: the candidate queue, the directions in order of their score terms
// and what the search has spent.
struct Search {
  Local* L = nullptr;
  int m = 0;                                      // units of the node
  std::vector<Vec3> dirs;                         // candidate directions, best score terms first
  std::size_t next_dir = 0;                       // dirs[0..next_dir) are evaluated
  bool expanded = false;                          // the arrangement's directions are in dirs too
  std::set<Key> seen_dirs;                        // keys of dirs
  std::priority_queue<Candidate> queue;
  std::set<std::pair<Key, std::vector<int>>> tried;
  long seq = 0;
  bool multi = false;                             // subassemblies compete too
  int cells_left = 0;
  std::set<Key> celled;
  std::vector<Vec3> cell_dirs;
  int checks = 0;                                 // extended checks of candidates
  int evaluated = 0;                              // directions whose DBG this node built
  int direction_budget = 0;                       // max_directions, or less for a node of many constraints
  long subassemblies = 0;                         // candidates moving several units, queued
  bool directions_cut = false;                    // max_directions reached
  bool subassemblies_cut = false;                 // max_subassemblies reached
  long confirms0 = 0;                             // Planner::confirms_ when the search began
  long confirm_budget = 0;                        // max_confirms, or less for a tentative pass
  bool confirms_cut = false;                      // max_confirms reached
  bool checks_cut = false;                        // max_checks reached
  std::vector<Candidate> rejected;                // candidates that failed the extended check, in order
  bool motions_cut = false;                       // the motion search (motions.cpp) stopped at a budget
  std::string motion_proof;                       // why no motion exists, when a path query proved it (cavity)
  bool proven = false;                            // the node's only split is proven impossible (motions.cpp)
};

class Planner {
 public:
  Planner(const Problem& p, const Hooks& h, const ExtendedCheck& x, const PlanSettings& s);
  Plan run();

  // ---- shared state
  const Problem& P_;
  const Hooks& H_;
  const ExtendedCheck& X_;
  const PlanSettings& S_;
  int n_;
  std::vector<int> fast_;                   // part id -> index into H_.fasteners, -1 when not a fastener
  Plan plan_;
  bool infeasible_ = false;
  std::map<std::pair<Key, int>, std::vector<int>> hits_;   // extended hits per (direction, part)
  std::map<std::tuple<int, int, Key>, bool> confirmed_;     // weak-constraint confirmations, (a < b, d)
  long confirms_ = 0;                                       // confirmations asked of the geometry
  bool confirm(int a, int b, const Vec3& d);                // X_.confirm, once per pair and direction
  std::vector<Vec3> used_;
  Vec3 last_ = Vec3::Zero();
  bool warned_disconnected_ = false;
  std::vector<char> ordinary_;              // per part: a fastener planned as an ordinary part (last resort)
  bool is_fastener(int k) const { return fast_[k] >= 0 && !ordinary_[k]; }
  bool headless_fasteners(const Local& L) const;
  std::vector<Vec3> preferred_directions() const;
  void plan_fasteners_as_parts(const Local& L);
  std::vector<char> early_;                 // per part: a fastener that goes in early (place_fastener_early)
  std::map<int, std::string> early_why_;    // why it could not go in right after its fastened parts meet

  // ---- budgets, the time limit and progress (planner.cpp)
  using Clock = std::chrono::steady_clock;
  bool timed_out_ = false;                  // the deadline has passed: no more searches or sweeps
  bool stopped_ = false;                    // a budget or the deadline left some subassembly unsplit
  long placed_ = 0;                         // parts in finished leaves (for progress)
  int node_size_ = 0;                       // parts of the node being searched (for progress)
  Clock::time_point next_report_{};
  std::map<std::string, std::pair<int, std::string>> limits_;   // search -> (times reached, first detail)
  std::vector<std::string> limit_order_;
  bool expired();                           // the deadline has passed (checks the clock)
  void report(const Search* s);             // progress, at most 4 times a second
  void note_limit(const std::string& search, const std::string& detail);
  std::string time_limit_text() const;      // "time limit of 600 s"
  Decision timeout_leaf(const PartSet& S, const std::string& doing);
  void check_status();                      // the status invariants, at the end of run()

  std::vector<std::string> names(const PartSet& s) const;
  double vol(int k) const { return k < static_cast<int>(P_.volume.size()) ? P_.volume[k] : 0.0; }
  bool allowed(const Vec3& removal) const { return !H_.allowed_insertion || H_.allowed_insertion(-removal); }
  bool is_axis(const Vec3& d) const;

  // ---- the recursion and the search (planner.cpp)
  TreeNode solve(const PartSet& S);
  TreeNode solve_node(const PartSet& S);
  Decision decide(const PartSet& S);
  bool decide_node(Local& L, bool retry, Decision& dec);
  Decision leaf_decision(TreeNode leaf);
  Decision unsplit_leaf(const Local& L);
  std::vector<long> score(const Local& L, const Vec3& d, const std::vector<int>& M, long seq) const;
  std::vector<long> dir_terms(const Search& s, const Vec3& d) const;
  void push(Search& s, const Vec3& d, const std::vector<int>& M);
  void add_direction(Search& s, const Vec3& d, bool multi);
  void add_single_units(Search& s, const Vec3& d);
  bool best_first(Search& s, Candidate& best);
  bool more_directions(Search& s);
  std::string search_state(const Search& s) const;
  Decision locked_leaf(Search& s);
  Decision accept(const Local& L, const Candidate& best);

  // ---- motions beyond one translation (motions.cpp, issue 12): for a node that no translation splits,
  // rotation-then-translation, two-leg and general path candidates, in that order of preference.
  bool motion_search(Search& s, Candidate& best);

  // ---- the node's local view (local_view.cpp)
  Local build(const PartSet& S, bool early = false);
  std::vector<std::vector<int>> part_cs_;   // per part a: the constraints (a, b) (constraints_within)
  std::vector<int> constraints_within(const Local& L);
  void bind(Local& L, UnitSets& U, const PartSet& parts, const std::string& why);
  std::vector<std::vector<int>> components(const Local& L, const std::vector<int>& set) const;
  std::vector<int> complement(const Local& L, const std::vector<int>& M) const;
  std::size_t part_count(const Local& L, const std::vector<int>& M) const;
  std::vector<std::pair<Vec3, std::vector<int>>> derive(Local& L, const Vec3& d, const std::vector<int>& M);
  bool linear_ok(const Local& L, const std::vector<int>& M) const;

  // ---- blocking graphs and extended checks on the local view (local_dbg.cpp)
  const std::vector<int>& hits(int i, const Vec3& d);
  const Digraph& geo(Local& L, const Vec3& d);
  const Digraph& hard(Local& L, const Vec3& d);
  bool weak_arc_leaves(Local& L, const Vec3& d, const std::vector<int>& M);
  bool closed_along(Local& L, const Vec3& d, const std::vector<int>& M);
  Digraph full(Local& L, const Vec3& d);
  bool hard_connected(Local& L, const Vec3& d);
  bool closed(const Digraph& g, const std::vector<int>& M) const;
  std::vector<std::pair<int, int>> extended(Local& L, const Vec3& d, const std::vector<int>& M, bool all = false);
  std::vector<int> extended_closure(Local& L, const Vec3& d, const std::vector<int>& M);

  // ---- fasteners (fastener_steps.cpp)
  void bind_unplaceable_fasteners(Local& L, UnitSets& U, bool early);
  FastenerPlacement place(int k, const PartSet& into);
  PartSet without_later(const PartSet& S, int f) const;
  mutable std::vector<std::vector<int>> followers_;   // per part: the fasteners listing it in `after`
  int side_of(const Local& L, int f, const std::vector<char>& moving) const;
  int early_side(const Local& L, int f, const std::vector<char>& moving) const;
  TreeNode add_fasteners(TreeNode node, PartSet current, std::vector<int> todo);

  // ---- the AND/OR search (andor.cpp): the greedy plan's decisions, the graph, the chosen decisions
  std::map<PartSet, Decision> first_;              // decisions of the first plan (leaves: split false)
  std::map<PartSet, AndOrNode> graph_;
  const std::map<PartSet, Decision>* replay_ = nullptr;   // set while the chosen plan is rebuilt
  Clock::time_point search_deadline_ = Clock::time_point::max();
  bool search_out_ = false;                        // the search's budget ran out
  std::map<Key, int> dir_ids_;
  std::map<std::string, int> tool_ids_;
  void remember(const PartSet& S, const Decision& dec);
  const Decision* replayed(const PartSet& S) const;
  void start_search(Local& L, Search& s);
  void search_andor();
  void stop_search();
  bool explore(const PartSet& S);
  void expand(const PartSet& S, AndOrNode& node);
  void add_swapped_ops(AndOrNode& node);
  bool make_op(const Decision& dec, AndOrOp& op);
  void summarise(AndOrNode& node);
  void choose(const PartSet& S, int entry, std::map<PartSet, Decision>& out) const;
  int hold_base(const PartSet& base) const;   // andor.cpp
  void prefer_stable(Search& s, Candidate& best);   // andor.cpp
  StepFacts facts(const Vec3& insert, const std::vector<std::string>& tools, const PartSet& after, const PartSet& base);
  std::vector<int> placement_order(std::vector<int> todo) const;
  std::vector<char> held_steps(const Plan& plan);
  std::vector<char> fragile_steps(const Plan& plan);   // issue 26
  std::vector<std::string> join_tools(const PartSet& B, const PartSet& M) const;

  // ---- why a subassembly is locked (explain.cpp)
  std::string lock_reason(Local& L, const std::vector<Vec3>& dirs);
  std::string explain_unit(Local& L, int u, const std::vector<int>& cs, const std::vector<Vec3>& dirs, int& new_checks,
                           bool& cut);
  bool hits_cached(int i, const Vec3& d) const { return hits_.count({key_of(d), i}) != 0; }
};

}  // namespace asmplan::ndbg::detail
