// What makes a plan whole (paper, 2: the assembly tree and its sequence): the checks that the plan stage
// applies before it writes plan.json and that render and report apply when they read it (issue 21).
#pragma once
#include "core/assembly.h"
#include "core/plan.h"

#include <string>
#include <vector>

namespace asmplan {

// Checks that `plan` names only parts of `a`, that each step is well formed (indices 1..n in order,
// moving and base non-empty and disjoint, a finite non-zero direction), that the tree's leaves hold each
// part at most once and its inner nodes name existing steps that move exactly their moving child, and
// that a complete plan assembles every part (a complete plan that leaves one out contradicts itself).
// A partial or infeasible plan need not cover the product: what it has is drawn. Throws InputError
// naming the plan file, the step or tree node ($.tree.nodes[k], preorder as in plan.json) and the part.
void validate_plan(const Assembly& a, const Plan& plan, const std::string& plan_file);
void validate_tree(const Assembly& a, const Plan& plan, const std::string& plan_file);

// The tree in preorder (the order of plan.json's nodes), for walks without recursion: node k's subtree
// is nodes [k, end); children are the indices of its children (base, moving).
struct FlatNode {
  const TreeNode* node = nullptr;
  std::vector<int> children;
  int end = 0;
};
struct FlatTree {
  std::vector<FlatNode> nodes;   // empty for an empty tree
};
FlatTree flatten_tree(const TreeNode& root);

}  // namespace asmplan
