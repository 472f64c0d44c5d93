// asmplan-plan: the plan stage as a command (pipeline/plan_stage.h). Thin: parse, run, map errors to exit
// codes (paper, 5-8; docs/cli.md).
#include "core/stage_main.h"
#include "pipeline/plan_stage.h"

#include <CLI/CLI.hpp>
#include <clocale>

using namespace asmplan;

int main(int argc, char** argv) {
  std::setlocale(LC_ALL, "C");
  PlanStageOptions o;
  CLI::App app{
      "asmplan-plan: plan the assembly sequence by disassembly over the non-directional blocking graph.\n"
      "Reads OUT/assembly.json, OUT/meshes.bin and OUT/contacts.json (from asmplan-import and\n"
      "asmplan-contacts), writes OUT/plan.json (docs/plan-json.md). Each operation is free for infinitesimal\n"
      "translations (the DBG of its direction) and checked as a real translation to infinity (exact sweep).\n"
      "Planning stops at --time-limit (default 600 s) and at the budgets of its searches; the plan is then\n"
      "`partial` (the steps found so far, the unsplit subassemblies in `locked`, the searches in `limits`).\n"
      "After the first plan (a greedy descent) an anytime AND/OR search looks for the plan of least cost\n"
      "(--objective; docs/search.md) for at most --search-budget seconds; the first plan stands otherwise.\n"
      "Exit codes: 0 complete, 3 infeasible or partial (plan.json still written, with `locked`), 2 bad input;\n"
      "with --verify: 0 clean, 1 violations.\n\n"
      "Examples:\n"
      "  asmplan-plan out/pen                       # write out/pen/plan.json\n"
      "  asmplan-plan out/pen --strategy balanced   # balanced subassemblies\n"
      "  asmplan-plan out/pen --objective reorientations=10,tools=3,parallel=-1\n"
      "  asmplan-plan out/pen --blocking 1,0,0      # extended DBG along +X as {nodes, links}\n"
      "  asmplan-plan out/pen --blocking 0,0,1 --infinitesimal\n"
      "  asmplan-plan out/pen --verify              # replay plan.json, report collisions",
      "asmplan-plan"};  // the app name: the usage line shows it, not argv[0] (a full path)
  app.add_option("OUT", o.work_dir, "work directory of the pipeline")->required();
  app.add_option("--blocking", o.blocking,
                 "print the extended DBG along X,Y,Z (a link A->B: translating A alone along it hits B) and exit");
  app.add_flag("--infinitesimal", o.infinitesimal, "with --blocking: print the infinitesimal DBG (from contacts)");
  app.add_flag("--verify", o.verify, "replay OUT/plan.json from the assembled product and report every collision");
  app.add_option("--strategy", o.strategy, "linear (one part at a time) or balanced (even subassemblies)")
      ->check(CLI::IsMember({"linear", "balanced"}));
  app.add_option("--tolerance", o.tolerance, "contact tolerance in mm (default: contacts.json, assembly.json)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--time-limit", o.time_limit,
                 "seconds for the whole stage (default 600; 0: none); when reached the plan is partial, exit 3")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--no-motions", o.no_motions,
               "translations only: no rotation or path is searched for a part that no translation frees");
  app.add_option("--objective", o.objective,
                 "cost weights TERM=W,... (terms: reorientations, directions, tools, holds, parallel, depth, fragile (with toleranced parts); "
                 "default reorientations=10,directions=1,tools=3,holds=5,parallel=0,depth=0)");
  app.add_option("--search-budget", o.search_budget,
                 "seconds of AND/OR search for a cheaper plan after the first one (default 3; 0: the first plan)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--search-operations", o.search_operations,
                 "feasible operations enumerated per subassembly by the search (default 4)")
      ->check(CLI::PositiveNumber);
  app.add_flag("-q,--quiet", o.quiet, "no progress on stderr");
  app.add_flag("-v,--verbose", o.verbose, "more progress (every step)");
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;
  return stage_main("asmplan-plan", [&] { return run_plan_stage(o); });
}
