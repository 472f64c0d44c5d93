// The checks of a plan against its assembly (see plan_check.h): names, steps, the tree and its steps.
#include "core/plan_check.h"
#include "core/error.h"

#include <algorithm>
#include <set>

namespace asmplan {

void validate_plan(const Assembly& a, const Plan& plan, const std::string& file) {
  auto fail = [&](const std::string& where, const std::string& what) { throw InputError(file + ": " + where + ": " + what); };
  auto check_names = [&](const std::vector<std::string>& names, const std::string& where) {
    std::set<std::string> seen;
    for (const auto& n : names) {
      if (a.find(n) < 0) fail(where, "unknown part \"" + n + "\" (not in assembly.json)");
      if (!seen.insert(n).second) fail(where, "part \"" + n + "\" is listed twice");
    }
  };
  std::set<std::string> covered;
  for (std::size_t k = 0; k < plan.steps.size(); ++k) {
    const Step& s = plan.steps[k];
    std::string w = "step " + std::to_string(k + 1);
    if (s.index != static_cast<int>(k + 1)) fail(w, "has index " + std::to_string(s.index) + ", expected " + std::to_string(k + 1));
    if (s.moving.empty()) fail(w, "moves no part");
    if (s.base.empty()) fail(w, "has an empty base");
    check_names(s.moving, w + " moving");
    check_names(s.base, w + " base");
    for (const auto& m : s.moving)
      if (std::find(s.base.begin(), s.base.end(), m) != s.base.end()) fail(w, "part \"" + m + "\" is both moving and base");
    if (!s.insert_direction.allFinite() || s.insert_direction.norm() < 1e-9)
      fail(w, "insert_direction must be a non-zero vector");
    if (!s.fastener.empty()) {
      if (a.find(s.fastener) < 0) fail(w, "unknown fastener part \"" + s.fastener + "\" (not in assembly.json)");
    }
    covered.insert(s.moving.begin(), s.moving.end());
    covered.insert(s.base.begin(), s.base.end());
  }
  validate_tree(a, plan, file);
  // A complete plan assembles every part: in a step, or (a product that is one piece, e.g. one joined
  // unit) in the tree of a plan without steps. A partial or infeasible plan is drawn as far as it goes.
  if (plan.status == "complete" && a.parts.size() > 1) {
    if (plan.steps.empty())
      for (const auto& p : tree_parts(plan.tree)) covered.insert(p);
    std::vector<std::string> missing;
    for (const auto& p : a.parts)
      if (!covered.count(p.name)) missing.push_back(p.name);
    if (!missing.empty()) {
      std::string list;
      for (std::size_t k = 0; k < missing.size() && k < 5; ++k) list += (k ? ", \"" : "\"") + missing[k] + "\"";
      if (missing.size() > 5) list += " and " + std::to_string(missing.size() - 5) + " more";
      throw InputError(file + ": contradicts itself: its status is \"complete\" but " +
                       (missing.size() == 1 ? "part " : std::to_string(missing.size()) + " parts, ") + list +
                       (missing.size() == 1 ? ", is" : ", are") + " in no step (a complete plan assembles every part of " +
                       "assembly.json); rerun asmplan-plan, and report it if it happens again");
    }
  }
}

FlatTree flatten_tree(const TreeNode& root) {
  FlatTree t;
  if (tree_empty(root)) return t;
  struct Todo {
    const TreeNode* n;
    int parent, slot;
  };
  std::vector<Todo> stack = {{&root, -1, 0}};
  while (!stack.empty()) {
    Todo td = stack.back();
    stack.pop_back();
    int id = static_cast<int>(t.nodes.size());
    t.nodes.push_back({td.n, {}, 0});
    t.nodes.back().children.assign(td.n->children.size(), -1);
    if (td.parent >= 0) t.nodes[static_cast<std::size_t>(td.parent)].children[static_cast<std::size_t>(td.slot)] = id;
    for (int k = static_cast<int>(td.n->children.size()) - 1; k >= 0; --k)
      stack.push_back({&td.n->children[static_cast<std::size_t>(k)], id, k});
  }
  for (std::size_t k = t.nodes.size(); k-- > 0;) {   // children come later in preorder
    auto& fn = t.nodes[k];
    fn.end = static_cast<int>(k) + 1;
    for (int c : fn.children) fn.end = std::max(fn.end, t.nodes[static_cast<std::size_t>(c)].end);
  }
  return t;
}

void validate_tree(const Assembly& a, const Plan& plan, const std::string& file) {
  FlatTree t = flatten_tree(plan.tree);
  auto fail = [&](std::size_t k, const std::string& what) {
    throw InputError(file + ": $.tree.nodes[" + std::to_string(k) + "]: " + what);
  };
  // Each part in at most one leaf; leaf_of[part] = the leaf's preorder index.
  std::vector<int> leaf_of(a.parts.size(), -1);
  std::vector<std::size_t> parts_in(t.nodes.size(), 0);   // leaf parts under each node
  for (std::size_t k = 0; k < t.nodes.size(); ++k) {
    const TreeNode& n = *t.nodes[k].node;
    if (!n.children.empty()) continue;
    for (const auto& p : n.parts) {
      int id = a.find(p);
      if (id < 0) fail(k, "unknown part \"" + p + "\" (not in assembly.json)");
      if (leaf_of[static_cast<std::size_t>(id)] >= 0) fail(k, "part \"" + p + "\" is in two leaves of the tree");
      leaf_of[static_cast<std::size_t>(id)] = static_cast<int>(k);
    }
    parts_in[k] = n.parts.size();
  }
  for (std::size_t k = t.nodes.size(); k-- > 0;)
    for (int c : t.nodes[k].children) parts_in[k] += parts_in[static_cast<std::size_t>(c)];
  // Each inner node joins {base, moving} by a step that moves exactly the moving child's parts.
  for (std::size_t k = 0; k < t.nodes.size(); ++k) {
    const TreeNode& n = *t.nodes[k].node;
    if (n.children.empty()) continue;
    if (n.children.size() != 2) fail(k, "an inner node needs two children {base, moving}");
    if (n.step < 1 || n.step > static_cast<int>(plan.steps.size()))
      fail(k, "names step " + std::to_string(n.step) + " but the plan has " + std::to_string(plan.steps.size()));
    const Step& s = plan.steps[static_cast<std::size_t>(n.step - 1)];
    const FlatNode& mv = t.nodes[static_cast<std::size_t>(t.nodes[k].children[1])];
    int from = t.nodes[k].children[1];
    bool same = parts_in[static_cast<std::size_t>(from)] == s.moving.size();
    for (const auto& p : s.moving) {
      int leaf = leaf_of[static_cast<std::size_t>(a.find(p))];
      if (leaf < from || leaf >= mv.end) same = false;
    }
    if (!same) fail(k, "its moving child does not hold the parts that step " + std::to_string(n.step) + " moves");
  }
}

}  // namespace asmplan
