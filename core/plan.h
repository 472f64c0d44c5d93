// An assembly plan (paper, 2 and 6.2): the binary assembly tree from recursive partitioning and its linear
// order of operations, in assembly order. Written by the plan stage (plan.json).
#pragma once
#include "core/geometry.h"
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace asmplan {

// A pose of a step's moving parts relative to their assembled placement (issue 12, paper 5 and 6):
// x_assembled -> rotation * x + translation. The identity is the assembled placement.
struct Pose {
  Vec3 translation = Vec3::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();   // unit
};

struct Step {
  int index = 0;                       // 1-based, assembly order
  std::vector<std::string> moving;     // travels along insert_direction to mate with base
  std::vector<std::string> base;
  Vec3 insert_direction = Vec3::Zero();// unit; removal is -insert_direction. For "rotation" and "path":
                                       // the direction of the last leg (into the assembled placement)
  std::string motion = "translation";  // "translation" | "rotation" | "path"
  std::vector<std::string> tools;
  std::string fastener;                // non-empty when this step places one fastener
  // For "rotation" and "path": the poses of `moving` in insertion order, the last one the identity; between
  // two poses the motion is a straight line and a slerp (docs/plan-json.md). Empty for "translation".
  std::vector<Pose> path;
  // Stability under gravity (issue 14, paper 8.3): whether the subassembly after this step stays put
  // resting on its base in the assembly orientation, and the parts that must be held or fixtured if not.
  bool stable = true;
  std::vector<std::string> hold;
  // Toleranced parts (issue 26, docs/tolerances.md): set only when some part has a positional tolerance.
  // robust: the step holds for every instance within tolerance (the strong NDBG's checks); clearance: the
  // smallest gap (mm) that the moving parts keep to the staying ones along the motion at nominal, -1 when no
  // surface stays within reach; fragile: the pairs whose combined tolerance exceeds what the motion allows.
  std::optional<bool> robust;
  double clearance = -1;
  struct FragilePair {
    std::string moving, staying;
    double clearance = 0;      // mm: the gap along the motion (0: they touch or an obstacle lies ahead)
    double tolerance = 0;      // mm: t_moving + t_staying
    std::string why;           // "gap along the motion" | "obstacle ahead" | "not a translation"
  };
  std::vector<FragilePair> fragile;
};

// A node of the assembly tree: a leaf holds one part (or a joined group); an inner node is the union of
// its two children, built by the step `step` (index into Plan::steps, 1-based; 0 for a leaf).
// In memory the tree is nested (a linear plan of n parts is n levels deep); plan.json holds it flat (nodes
// with ids and child ids, docs/plan-json.md), and nothing walks it recursively: use visit_preorder(),
// visit_postorder() and tree_parts() below.
struct TreeNode {
  // A leaf: its part(s). An inner node: the planner lists the union of its leaves here, but plan_from_json
  // leaves it empty (in a linear plan of n parts that union would cost n^2/2 names): readers use
  // tree_parts(), which collects the leaves.
  std::vector<std::string> parts;
  int step = 0;
  std::vector<TreeNode> children;      // empty (leaf) or two: {base, moving}
  std::string label;                   // e.g. a required subassembly's name
};

struct Locked {
  std::vector<std::string> parts;
  std::string reason;
};

struct FastenerUse {
  std::string name;
  std::vector<std::string> fastens;
  std::string found_by;                // "manifest" | "name" | "shape"
  std::string tool;
  std::string why;                     // for detected fasteners: what made them one
};

// A search of the planner that stopped at its budget or at the time limit (filled by the plan stage):
// which search (e.g. "candidate directions", "lock explanation", "time limit") and how far it got.
struct SearchLimit {
  std::string search;
  std::string detail;
};

// The AND/OR search over the feasible operations (issue 13, docs/search.md): what it explored, and the cost
// (the objective) of the plan chosen and of the first plan found (the greedy descent, its incumbent).
struct SearchStats {
  bool searched = false;        // false: the first plan only (no budget, or the first plan is not complete)
  std::string objective;        // the weights, "reorientations=10,directions=1,..."
  long subassemblies = 0;       // subassemblies whose feasible operations were enumerated
  long splits = 0;              // feasible operations found in all (the OR branches)
  double cost = 0;              // of the plan chosen
  double first_cost = 0;        // of the first plan found
  std::map<std::string, long> terms, first_terms;   // the counts behind each cost ("reorientations": 1, ...)
  bool budget_out = false;      // the budget stopped it (also a `limits` entry)
  double seconds = 0;           // spent searching (after the first plan)
};

// The tolerance analysis of a plan (issue 26, docs/tolerances.md), plan.json "tolerance" when some part has a
// positional tolerance: the statuses of the strong, nominal and weak plans computed and which one was written.
struct ToleranceSummary {
  std::string model = "position";   // positional tolerance zones (translations of each part's placement)
  double max_tolerance = 0;         // mm, the largest part tolerance
  std::string strong, nominal, weak;  // "complete" | "partial" | "infeasible" | "" (not computed)
  std::string chosen;               // "strong" | "nominal" | "weak" (the weak one when no instance can be assembled)
  long robust_steps = 0, fragile_steps = 0;
  double seconds = 0;               // extra planning time spent on the tolerance analysis
};

struct Plan {
  // "complete": every part is in a step (or the product is one piece); "partial": the search stopped
  // at a limit (`limits` says which) before every part was placed; "infeasible": some group cannot be
  // taken apart (`locked` says which and why).
  std::string status = "complete";     // "complete" | "partial" | "infeasible"
  std::string strategy = "linear";
  std::vector<Step> steps;
  TreeNode tree;
  std::vector<Locked> locked;
  std::vector<FastenerUse> fasteners;
  std::vector<std::string> warnings;
  std::vector<SearchLimit> limits;     // budgets and time limits that were hit (plan.json "limits")
  // Counters for benchmarks and the report.
  long directions_evaluated = 0;
  long sweeps = 0;
  SearchStats search;                  // plan.json "search"
  std::optional<ToleranceSummary> tolerance;   // plan.json "tolerance" (issue 26); absent at nominal
};

// Visits every node once, parent before children, base child before moving child: f(node, depth), the root
// at depth 0. Iterative (an explicit stack), so a tree as deep as the part count is fine.
template <class F>
void visit_preorder(const TreeNode& root, F&& f) {
  std::vector<std::pair<const TreeNode*, int>> stack = {{&root, 0}};
  while (!stack.empty()) {
    auto [n, depth] = stack.back();
    stack.pop_back();
    f(*n, depth);
    for (auto c = n->children.rbegin(); c != n->children.rend(); ++c) stack.push_back({&*c, depth + 1});
  }
}

// Visits every node once, children (base, then moving) before their parent. Iterative.
template <class F>
void visit_postorder(const TreeNode& root, F&& f) {
  std::vector<std::pair<const TreeNode*, bool>> stack = {{&root, false}};
  while (!stack.empty()) {
    auto& [n, expanded] = stack.back();
    if (expanded || n->children.empty()) {
      const TreeNode* done = n;
      stack.pop_back();
      f(*done);
      continue;
    }
    expanded = true;
    const TreeNode* parent = n;   // `n` dangles once the stack grows
    for (auto c = parent->children.rbegin(); c != parent->children.rend(); ++c) stack.push_back({&*c, false});
  }
}

// The parts of a node: its leaves' parts, base side first, in preorder.
inline std::vector<std::string> tree_parts(const TreeNode& node) {
  std::vector<std::string> out;
  visit_preorder(node, [&](const TreeNode& t, int) {
    if (t.children.empty()) out.insert(out.end(), t.parts.begin(), t.parts.end());
  });
  return out;
}

// True for the empty tree (no parts, no children): a plan stage that split nothing.
inline bool tree_empty(const TreeNode& t) { return t.parts.empty() && t.children.empty(); }

}  // namespace asmplan
