// `asmplan batch`: many products, one independent `asmplan run` each (work directory OUT/<name>), at most
// N at a time, then a summary table across them: OUT/summary.csv and OUT/summary.json.
#pragma once
#include <string>
#include <vector>

namespace asmplan {

struct BatchSettings {
  std::vector<std::string> product_dirs;
  std::string out_dir;
  int jobs = 1;
  int verbosity = 1;
  bool force = false;
  std::vector<std::string> run_args;   // extra arguments for every `asmplan run` (e.g. -X plan:--strategy=balanced)
  std::string asmplan_exe;             // empty: this executable
  // A bundle (`asmplan bundle`, the workflow's Slurm jobs): each product's work directory given (else
  // OUT/<name>), no summary (out_dir empty), and WORK/run.done written when its run ended by itself.
  std::vector<std::string> work_dirs;
  bool done_files = false;
  std::vector<std::string> names;      // the products' names (empty: batch_names of the directories)
  std::string srun;                    // a bundle inside a Slurm job: srun, to run each product as a job step
};

struct BatchRow {
  std::string product, dir, work_dir, status;   // status: complete | partial | infeasible | failed
  int exit_code = 0;
  double wall_s = 0;
  std::string failed_stage, message;
  int parts = -1, steps = -1, fasteners = -1, distinct_directions = -1, reorientations = -1, tool_changes = -1,
      nonlinear_steps = -1, tree_depth = -1, locked_groups = -1, interferences = -1;
  double top_down_share = -1;
  int stack_assembly = -1;
  double dfa_efficiency = -1;   // report.json dfa.efficiency; -1: none (failed, or a plan a limit stopped)
  int dfa_n_min = -1;
};

// Unique work-directory names for the products: the directory's name, with "-2", "-3"... on clashes.
std::vector<std::string> batch_names(const std::vector<std::string>& dirs);

// The summary code `asmplan batch` and `asmplan summary` (the workflow's summary rule) share:
// Sets a row's status (complete | partial | infeasible | failed) from its exit_code and its metrics (or
// failed stage and message) from <work_dir>/report.json.
void fill_batch_row(BatchRow& r);
// Writes OUT/summary.csv and OUT/summary.json for the rows, in order; returns 0 when every row is complete, 3
// when some are partial or infeasible and none failed, else the exit status of the first failed row.
int write_summary(const std::string& out_dir, const std::vector<BatchRow>& rows, int jobs, double wall_s);

// Runs the batch; returns 0 when every product planned complete, 3 when some were partial or infeasible
// and none failed, else the exit status of the first product (in argument order) that failed.
int run_batch(const BatchSettings& s, std::vector<BatchRow>* rows = nullptr);

// Runs a bundle (s.work_dirs, s.done_files; no summary): every product's `asmplan run`, at most s.jobs at a
// time. A run that ended by itself, whatever its status (the product's result, as batch records it), gets
// WORK/run.done ({"exit": N}); a run killed by a signal (128 + N) or that could not start (126, 127) gets
// none. Returns kExitOk when every run ended by itself, else kExitRetry (the job is to run again: asmplan
// run's stage cache keeps the finished stages).
int run_bundle(const BatchSettings& s);

}  // namespace asmplan
