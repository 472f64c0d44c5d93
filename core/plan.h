// An assembly plan (paper, 2 and 6.2): the binary assembly tree from recursive partitioning and its linear
// order of operations, in assembly order. Written by the plan stage (plan.json).
#pragma once
#include "core/geometry.h"
#include <string>
#include <vector>

namespace asmplan {

struct Step {
  int index = 0;                       // 1-based, assembly order
  std::vector<std::string> moving;     // travels along insert_direction to mate with base
  std::vector<std::string> base;
  Vec3 insert_direction = Vec3::Zero();// unit; removal is -insert_direction
  std::string motion = "translation";
  std::vector<std::string> tools;
  std::string fastener;                // non-empty when this step places one fastener
};

// A node of the assembly tree: a leaf holds one part (or a joined group); an inner node is the union of
// its two children, built by the step `step` (index into Plan::steps, 1-based; 0 for a leaf).
struct TreeNode {
  std::vector<std::string> parts;
  int step = 0;
  std::vector<TreeNode> children;      // empty (leaf) or two: {base, moving}
  std::string label;                   // e.g. a required subassembly's name
};

struct Locked {
  std::vector<std::string> parts;
  std::string reason;
};

// A search that stopped at its budget or at the time limit (plan.json "limits"): which one, how far it got.
struct SearchLimit {
  std::string search;                  // e.g. "candidate directions", "extended checks", "time limit"
  std::string detail;                  // how far it got, naming the subassembly
};

struct FastenerUse {
  std::string name;
  std::vector<std::string> fastens;
  std::string found_by;                // "manifest" | "name" | "shape"
  std::string tool;
  std::string why;                     // for detected fasteners: what made them one
};

struct Plan {
  std::string status = "complete";     // "complete" | "partial" | "infeasible"
  std::string strategy = "linear";
  std::vector<Step> steps;
  TreeNode tree;
  std::vector<Locked> locked;
  std::vector<FastenerUse> fasteners;
  std::vector<std::string> warnings;
  std::vector<SearchLimit> limits;     // searches cut short by a budget or the time limit
  // Counters for benchmarks and the report.
  long directions_evaluated = 0;
  long sweeps = 0;
};

}  // namespace asmplan
