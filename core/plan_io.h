// plan.json (docs/plan-json.md): the assembly plan (paper, 2 and 6.2) -- its steps in assembly order, the
// flat assembly tree, locked groups, fasteners, limits and search statistics -- written and read back.
#pragma once
#include "core/plan.h"
#include "core/json_read.h"
#include <string>

namespace asmplan {

// The assembly tree flat, as in plan.json and report.json: {"root": 0, "nodes": [...]} in preorder, a leaf
// {"id", "parts"}, an inner node {"id", "step", "size", "children": [base id, moving id]}, optional
// "label"; an empty tree is {"root": null, "nodes": []}. Neither function recurses.
json tree_to_json(const TreeNode& root);
TreeNode tree_from_json(const json& j, const std::string& file, const std::string& where);

inline const char* kPlanFile = "plan.json";
json to_json(const Plan& p);
Plan plan_from_json(const json& j, const std::string& file);   // validates, names the key path

// The records of plan.json, one each, for the report (pipeline/report.cpp) to write the same way.
// A step: {"index", "moving", "base", "insert_direction", "motion", "tools", "stable", "hold"}, with
// "fastener" when it places one and "path" (its poses) when it is not one translation.
json step_to_json(const Step& s);
json locked_to_json(const Locked& l);                // {"parts", "reason"}
json limit_to_json(const SearchLimit& l);            // {"search", "detail"}
json fastener_use_to_json(const FastenerUse& f);     // {"name", "fastens", "found_by", "tool"}, "why" when set
// {"searched", "objective", "subassemblies", "splits", "cost", "first_cost", "terms", "first_terms",
// "budget_out"}: no seconds, so that plan.json is the same on every run (-v prints them).
json search_to_json(const SearchStats& ss);

}  // namespace asmplan
