// The plan stage as a library call (paper, 5-8): the NDBG planner of ndbg/ wired to the geometry of
// contacts/ and the hooks of constraints/; asmplan-plan (pipeline/plan_main.cpp) is its command line.
#pragma once
#include <functional>
#include <string>

namespace asmplan {

struct PlanStageOptions {
  std::string work_dir;
  std::string blocking;          // "X,Y,Z": print the extended DBG along it
  bool infinitesimal = false;    // with --blocking: the infinitesimal DBG instead
  bool verify = false;
  std::string strategy = "linear";
  double tolerance = 0;          // 0: from contacts.json / assembly.json
  bool quiet = false;
  int verbose = 0;
  double time_limit = 600;       // seconds for the whole stage; 0: none
  bool no_motions = false;       // translations only: no rotations or paths (issue 12)
  std::string objective;         // --objective: cost weights (docs/search.md); empty: the defaults
  double search_budget = 3;      // --search-budget: seconds of AND/OR search after the first plan; 0: none
  int search_operations = 4;     // --search-operations: feasible operations enumerated per subassembly
  // The motion search's time budgets (ndbg::PlanSettings motion_budget_s, path_budget_s); < 0: the planner's
  // defaults. The DFA's replans (pipeline/dfa_replan.cpp) set them so that only counted budgets bind (issue 25).
  double motion_budget_s = -1;
  double path_budget_s = -1;
  std::function<bool()> stop;    // polled by the planner: true ends the search as at the time limit (SIGINT)
};

// Reads OUT/assembly.json, OUT/meshes.bin and OUT/contacts.json and, by default, plans by disassembly
// with the extended translational sweep (contacts/sweep.h) as the geometric check and writes
// OUT/plan.json; with `verify` replays OUT/plan.json instead (violations on stdout), with `blocking`
// prints a DBG as {nodes, links} on stdout. Progress on stderr unless quiet. Returns the exit code:
// 0 complete (or clean, or printed), 1 violations, 3 infeasible or partial; throws InputError on bad input.
int run_plan_stage(const PlanStageOptions& o);

}  // namespace asmplan
