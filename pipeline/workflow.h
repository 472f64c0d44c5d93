// `asmplan workflow`: writes a Snakemake workflow for a catalogue of products (OUT/Snakefile, OUT/config.yaml,
// OUT/profiles/slurm/config.yaml) whose rules are the stages of `asmplan run` and the catalogue summary, so
// that Snakemake's own dependency tracking, resumption and --cores (or Slurm) do the scheduling.
#pragma once
#include "pipeline/batch.h"

#include <map>
#include <string>
#include <vector>

namespace asmplan {

struct WorkflowSettings {
  std::vector<std::string> product_dirs;
  std::string out_dir;
  std::map<std::string, std::vector<std::string>> stage_args;   // per stage, as -X STAGE:ARG gives them
  std::string bin_dir;                 // the stage executables and asmplan; empty: next to this executable
  double bundle_seconds = 120;         // estimated work per job of the Slurm profile (0: a product per job)
  int verbosity = 1;
};

// One product of the workflow: its name (batch_names: the directory's name, -2, -3... on clashes), its key
// (the name with every character outside [A-Za-z0-9._+-] replaced by '_', made unique the same way: the
// work directory OUT/work/<key> and the Snakemake wildcard), and cheap size figures for the resources.
struct WorkflowProduct {
  std::string name, key, dir;          // dir: absolute
  int parts = 0;                       // part files, or the manifest's parts
  long triangles = 0;                  // exact for STL and OBJ, else estimated from the file size
  bool triangles_estimated = false;
};

// Safe unique keys for names (see WorkflowProduct::key).
std::vector<std::string> workflow_keys(const std::vector<std::string>& names);

// A rough estimate of `asmplan run`'s seconds on a product from its size (the figures of docs/workflow.md:
// 1-3 s for KiCad's models, 20-60 s at 0.1-0.4 M triangles): what the Slurm profile's bundles are made of.
double estimated_seconds(const WorkflowProduct& p);

// The Slurm profile's jobs (mode bundles; config.yaml's bundles): the products' keys in catalogue order, each
// bundle closed before its estimated work would pass `seconds`; a product estimated at `seconds` or more is
// a bundle alone (0: every product alone).
std::vector<std::vector<std::string>> workflow_bundles(const std::vector<WorkflowProduct>& products, double seconds);

// Parts and triangles of a product directory, from the files alone (no import).
WorkflowProduct measure_product(const std::string& dir);

// Writes the workflow; bad input (a missing product, OUT inside a product) throws InputError. Returns the
// products as written to config.yaml.
std::vector<WorkflowProduct> write_workflow(const WorkflowSettings& s);

// `asmplan summary`'s row for a work directory the workflow wrote (no exit status of its own): complete (0),
// partial or infeasible (3) from report.json; without a report, failed at the first stage whose log
// (logs/STAGE.log) ends in "asmplan-workflow: exit N" (status N and the log's message), else at the first
// stage whose outputs are missing (status 70: it did not finish, e.g. killed). time_s: timings.json's wall
// time when there is one (asmplan run), else the sum of the wall times the stages' logs end with.
BatchRow workflow_row(const std::string& product, const std::string& dir, const std::string& work_dir);

// The Snakefile's text (fixed: everything product-specific is in config.yaml).
const std::string& snakefile_text();

}  // namespace asmplan
