// The planner that question 2 of the DFA index asks (issue 25): the plan stage (pipeline/plan_stage.h; paper,
// 5-8) run on a merged product written to a scratch work directory, quietly, within counted budgets only.
#include "core/assembly_io.h"
#include "core/contacts_io.h"
#include "core/files.h"
#include "core/mesh_store.h"
#include "core/plan_io.h"
#include "pipeline/dfa.h"
#include "pipeline/plan_stage.h"

#include <filesystem>

namespace asmplan {

DfaReplan plan_stage_replan(const std::string& scratch_dir, double seconds, std::function<bool()> stop) {
  return [scratch_dir, seconds, stop](const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes) {
    namespace fs = std::filesystem;
    fs::path dir(scratch_dir);
    if (stop && stop()) {
      Plan none;
      none.status = "partial";
      none.limits.push_back({"interrupted", "interrupted before the merged copy was planned"});
      return none;
    }
    fs::create_directories(dir);
    write_json_file((dir / kAssemblyFile).string(), to_json(a));
    write_mesh_store((dir / kMeshStoreFile).string(), meshes);
    write_json_file((dir / kContactsFile).string(), to_json(c));
    std::error_code ec;
    // Translations first (quick, and a complete plan of them is a plan); rotations and paths only when they
    // do not assemble it, so that "no plan" is the full planner's answer.
    Plan p;
    for (bool translations_only : {true, false}) {
      PlanStageOptions o;
      o.work_dir = dir.string();
      o.quiet = true;
      // Determinism (the same answer on any machine load): only the planner's counted budgets bind (checks,
      // motion checks, path queries); no CPU budget for the motion checks, and path queries give their proofs
      // of "no path" only (RRT-Connect is budgeted in seconds). `seconds` is a wall-clock safety cap, which,
      // when reached, shows as the plan's "time limit" limit (the DFA says so: assumed, budget).
      o.time_limit = seconds;
      o.motion_budget_s = 1e9;
      o.path_budget_s = 0;
      o.stop = stop;
      o.search_budget = 0;   // the first plan answers the question: no AND/OR search for a better one
      o.no_motions = translations_only;
      fs::remove(dir / kPlanFile, ec);
      run_plan_stage(o);
      p = Plan{};
      if (fs::exists(dir / kPlanFile)) p = plan_from_json(read_json_file((dir / kPlanFile).string()), (dir / kPlanFile).string());
      else p.status = "partial";
      if (p.status == "complete" || (stop && stop())) break;
    }
    fs::remove_all(dir, ec);
    return p;
  };
}

}  // namespace asmplan
