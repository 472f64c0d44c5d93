// The design-for-assembly index of Boothroyd and Dewhurst from the work files: per part the three
// minimum-part questions, the handling and insertion codes and times (table: pipeline/dfa-table.json), and the
// product's N_min, total time, efficiency E = 3 s * N_min / total and suggestions ranked by time saved.
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/mesh.h"
#include "core/plan.h"

#include <nlohmann/json.hpp>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace asmplan {

// The table of codes and times (pipeline/dfa-table.json, embedded at build time).
struct DfaTable {
  double ideal_time = 3.0;                       // s
  std::map<std::string, double> handling;        // code -> s
  std::map<std::string, double> insertion;       // code -> s
  std::map<std::string, std::string> insertion_meaning;
  std::string source;                            // the table's "about", one line
};
const DfaTable& builtin_dfa_table();
DfaTable dfa_table_from_json(const nlohmann::json& j, const std::string& file);   // throws InputError

// One of the three questions for one part: the answer, whether it is assumed (nothing in the data says),
// and why (what answered it).
struct DfaAnswer {
  bool yes = false;
  bool assumed = true;
  std::string why;
  bool hint = false;                 // answered from a hint (question 3: the colours), so also assumed
};

// A bounded free motion the part keeps in the assembled product (question 1): a translation along `axis`
// (range mm forward, back mm the other way) or a rotation about the line (axis, point) (range degrees, at
// least: the largest angle tested that is free). Empty kind: none found.
struct DfaMotion {
  std::string kind;                  // "" | "translation" | "rotation"
  Vec3 axis = Vec3::Zero();
  Vec3 point = Vec3::Zero();
  double range = 0, back = 0;        // mm (translation) or degrees (rotation; back unused)
  std::string stopped_by, stopped_back;   // the part that stops it ("" : a full turn)
};

struct DfaPart {
  std::string name;
  bool fastener = false;
  bool base = false;                 // placed first (nothing to insert it into)
  int step = 0;                      // plan step that inserts it; 0 for a base
  Vec3 direction = Vec3::Zero();     // insertion direction (the step's); zero for a base
  double alpha = 360, beta = 360, size = 0, thickness = 0;
  DfaAnswer moves, material, separate;
  DfaMotion motion;                  // when moves is answered yes from the geometry
  std::string combine_with;          // separate answered "no" by the planner: the neighbour it merged into
  std::vector<std::string> locked;   // separate answered "yes" by the planner: the parts the merge locks
  bool essential = false;            // counts in N_min: the base, or a "yes" to one question
  std::string handling_code, insertion_code;
  double handling_time = 0, insertion_time = 0;
  std::string handling_why, insertion_why;
  // Times the part would take with the causes removed (for the suggestions).
  double handling_if_symmetric = 0, insertion_if_easy = 0;
  std::vector<std::string> insertion_causes;   // "obstructed", "held_down", "not_self_locating", "motion"
};

// A separate operation of the worksheet (Boothroyd's row 9): a reorientation of the product between steps.
struct DfaOperation {
  std::string kind = "reorientation";
  int step = 0;                      // the step it comes before
  std::string code;
  double time = 0;
  std::string why;
};

struct DfaSuggestion {
  std::string kind;                  // "eliminate_part" | "reorientation" | "symmetry" | "insertion"
  std::vector<std::string> parts;
  int step = 0;
  double saves = 0;                  // s
  std::string message;
};

struct DfaResult {
  std::vector<DfaPart> parts;        // in assembly order: bases, then by step
  std::vector<DfaOperation> operations;
  int n_min = 0;
  double handling_time = 0, insertion_time = 0, operation_time = 0, total_time = 0;
  double efficiency = 0;             // ideal_time * n_min / total_time (0 without parts)
  int unplaced = 0;                  // parts the plan does not place (partial, infeasible): E is an estimate
  std::vector<DfaSuggestion> suggestions;   // by time saved, largest first
  std::vector<std::string> assumptions;     // product-wide: what the data cannot tell
  // The redesign target: E with every part proven combinable (separate "no" from the planner) merged away.
  int combinable = 0;
  double efficiency_if_merged = 0;
  // What the questions cost: seconds of the motion checks and of question 2, how many planner runs.
  double moves_seconds = 0, separate_seconds = 0;
  int replans = 0;
  int reorders = 0;                  // parts proven combinable by the product's own plan reordered (no run)
};

// Plans a product (a merged copy of the one charted) and returns the plan: how question 2 asks the planner.
// pipeline/dfa_replan.cpp gives one that runs the plan stage in a scratch directory.
using DfaReplan = std::function<Plan(const Assembly&, const ContactSet&, const std::vector<Mesh>&)>;

// The plan stage run quietly on the merged product in `scratch_dir` (created, removed after each run) within
// the planner's counted budgets only (deterministic), `seconds` per run being a wall-clock safety cap:
// translations only first, then with rotations and paths when that gives no plan (pipeline/dfa_replan.cpp).
// `stop` (e.g. an interrupt) ends a run at once, its plan partial.
DfaReplan plan_stage_replan(const std::string& scratch_dir, double seconds, std::function<bool()> stop = {});

struct DfaOptions {
  DfaReplan replan;                  // empty: question 2 from the contacts and the plan alone (marked assumed)
  // A motion counts (question 1) when it goes further than the clearance: the largest of clearance_mm,
  // clearance_tols contact tolerances and clearance_fraction of the part's largest box extent.
  double clearance_mm = 1.0, clearance_tols = 10, clearance_fraction = 0.02;
  int max_directions = 32;           // translations swept per part
  int max_neighbours = 2;            // merges tried per part
  double moves_budget = 60;          // s for question 1 over the product, a wall-clock safety cap (then: assumed)
  // Question 2's budget over the product, counted (deterministic): planner runs on merged copies; then the
  // rows left are assumed. separate_budget: wall-clock safety cap, s (then: assumed, said so).
  int max_replans = 8;
  double separate_budget = 300;
  std::function<bool()> stop;        // an interrupt: true ends the questions at once (the caller discards them)
  std::map<std::string, std::string> colors;   // part name -> colour (dfa_colors): question 3's hint
};

// Question 3 for `part` after the parts `before` (pipeline/dfa_material.cpp): from Part::material (assembly.json
// `material`), else the colours (yes/no marked hint and assumed), else assumed the same.
DfaAnswer material_answer(const Part& part, const std::vector<const Part*>& before,
                          const std::map<std::string, std::string>& colors);
// The parts' colours from assembly.json (parts[].color or .colour: "#rrggbb", a name, or [r, g, b] in 0-1 or
// 0-255), as "#rrggbb" (strings kept as written); parts without one, and anything unreadable, are left out.
std::map<std::string, std::string> dfa_colors(const nlohmann::json& assembly);
std::string dfa_color(const nlohmann::json& c);

// `meshes` in part-id order (meshes.bin). Deterministic.
DfaResult compute_dfa(const Assembly& a, const ContactSet& c, const Plan& p, const std::vector<Mesh>& meshes,
                      const DfaTable& table = builtin_dfa_table(), const DfaOptions& options = {});

nlohmann::json dfa_to_json(const DfaResult& d, const DfaTable& table = builtin_dfa_table());

}  // namespace asmplan
