// asmplan: the driver. `asmplan run` runs the whole pipeline on a product directory (pipeline/run.h),
// `asmplan batch` many products (pipeline/batch.h), `asmplan report` the report stage; the other
// subcommands hand over to the stage executables next to this one. Thin: parse, validate, call, map errors.
#include "core/error.h"
#include "core/io.h"
#include "core/stage_main.h"
#include "ndbg/ndbg.h"
#include "pipeline/batch.h"
#include "pipeline/process.h"
#include "pipeline/report.h"
#include "pipeline/run.h"
#include "pipeline/workflow.h"

#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>

namespace fs = std::filesystem;
using namespace asmplan;

namespace {

const char* kTopHelp = R"(asmplan: batch assembly planning (motion-space method of Halperin, Latombe and Wilson).

Usage:
  asmplan run PRODUCT_DIR [-o OUT] [--strategy linear|balanced] [--time-limit S] [--force | --from STAGE] [-q | -v]
              [--objective W] [--search-budget S] [-X STAGE:ARG]...
  asmplan batch DIR... -o OUT [-j N] [--strategy S] [--time-limit S] [--force] [-q | -v] [-X STAGE:ARG]...
  asmplan workflow DIR... -o OUT [--strategy S] [--time-limit S] [-X STAGE:ARG]...   (a Snakemake workflow)
  asmplan summary -o OUT [--jobs N] --product NAME DIR WORK_DIR...   (summary.csv/json of work directories)
  asmplan bundle [-j N] [-X STAGE:ARG]... --run DIR WORK_DIR...   (a Slurm job of the workflow: several runs)
  asmplan import PRODUCT_DIR -o OUT [...]     (runs asmplan-import)
  asmplan contacts OUT [...]                  (runs asmplan-contacts)
  asmplan plan OUT [...]                      (runs asmplan-plan)
  asmplan render OUT [...]                    (runs asmplan-render)
  asmplan report OUT [-q | -v]                (writes OUT/report.html and OUT/report.json)
  asmplan verify OUT [--tolerance MM] [-q|-v]  (replays OUT/plan.json: runs asmplan-plan OUT --verify)
  asmplan timings OUT                         (prints OUT/timings.json as a Markdown table)

`asmplan run` reads a product directory (part files, optionally product.json) and writes into OUT
(default ./out/<product directory name>): assembly.json, meshes.bin, contacts.json, plan.json, steps/*.png,
exploded.png, assembled.png, report.html, report.json, timings.json. Stages whose inputs did not change
are skipped. Each subcommand has --help.

Exit status: 0 complete, 1 verify violations, 2 bad input, 3 plan not complete (partial or infeasible),
64 usage, 70 internal error, 75 (asmplan bundle) a run was killed: run the job again (docs/exit-codes.md).

Example:
  asmplan run samples/bolted -o out/bolted && xdg-open out/bolted/report.html
)";

// The subcommands' --help texts.
const char* const kRunHelp =
    "asmplan run: the whole pipeline import -> contacts -> plan -> render -> report on one product.\n\n"
    "Reads PRODUCT_DIR (part files, optionally product.json; never written) and writes into OUT:\n"
    "assembly.json, meshes.bin, contacts.json, plan.json, steps/step-NNN.png, exploded.png,\n"
    "assembled.png, report.html, report.json, timings.json (wall time and peak memory per stage)\n"
    "and .asmplan-cache.json. A stage is skipped when its inputs, its arguments and its executable\n"
    "are unchanged and its outputs are still there. Each stage is an ordinary executable next to\n"
    "asmplan and can be rerun alone. An infeasible product still gets its partial plan rendered and\n"
    "a report naming the locked groups; so does a plan the time limit or a search budget cut short\n"
    "(status partial, the report names the limits); the run then exits 3.\n\n"
    "Progress goes to stderr at least every 2 s during long work: plain lines, or one bar per stage\n"
    "on a terminal (ASMPLAN_PROGRESS=lines or =bar overrides); -q silences it.\n\n"
    "One run per OUT at a time (a lock on OUT/.asmplan-lock): a second run on the same OUT refuses at\n"
    "once (exit 2), or with --wait [SECONDS] waits for the first to finish.\n\n"
    "Options of a single stage go through -X STAGE:ARG (e.g. -X plan:--tolerance=0.05,\n"
    "-X render:--size=640x480; see asmplan-plan --help and the other stages' --help).\n\n"
    "Example:\n  asmplan run samples/bolted -o out/bolted\n  asmplan run samples/bolted -o out/bolted --strategy balanced\n"
    "  asmplan run out/pump-parts -o out/pump --time-limit 60\n";

const char* const kBatchHelp =
    "asmplan batch: plans many products, one independent `asmplan run` each.\n\n"
    "Each product DIR gets its work directory OUT/<name> (the directory's name, -2, -3... on clashes)\n"
    "and a log OUT/<name>/run.log; at most N runs at a time. Then writes OUT/summary.csv and\n"
    "OUT/summary.json: product, status, exit code, time, parts, steps and the DFA metrics.\n"
    "Any job scheduler can run the `asmplan run` commands instead.\n"
    "Exit status: 0 all complete, 3 some partial or infeasible and none failed, else the status of\n"
    "the first product that failed.\n\nExample:\n  asmplan batch samples/*/ -o out/batch -j 2 --time-limit 120\n";

const char* const kWorkflowHelp =
    "asmplan workflow: writes a Snakemake workflow that plans many products (docs/workflow.md).\n\n"
    "Writes OUT/Snakefile, OUT/config.yaml (the products, their directories, parts and triangles, the\n"
    "stage arguments and per-stage resources), OUT/profiles/slurm/config.yaml (Slurm through Snakemake's\n"
    "cluster submission) and OUT/sources/<key> (links to the product directories). Its rules are the\n"
    "stages of `asmplan run` for each product (work directory OUT/work/<key>) and the summary\n"
    "(OUT/summary.csv and summary.json, as asmplan batch writes them). Then, in OUT:\n"
    "  snakemake --cores 2                          (this machine: a job per stage)\n"
    "  snakemake --profile profiles/slurm           (a Slurm cluster: a job per bundle of products,\n"
    "                                               about --bundle-seconds of estimated work each)\n"
    "  snakemake --profile profiles/slurm-stages    (a Slurm cluster: a job per stage)\n\n"
    "Example:\n  asmplan workflow samples/*/ -o out/wf && cd out/wf && snakemake --cores 2\n";

const char* const kBundleHelp =
    "asmplan bundle: one job of the workflow's Slurm profile (docs/workflow.md, \"Bundles\"): the\n"
    "`asmplan run` of several products, at most N at a time, each into its own work directory.\n\n"
    "Each --run DIR WORK_DIR is `asmplan run DIR -o WORK_DIR --wait` with its stderr in WORK_DIR/run.log,\n"
    "then WORK_DIR/run.done ({\"exit\": N}) when that run ended by itself, whatever its status: a product\n"
    "that fails is a result, as in asmplan batch. No summary: asmplan summary reads the work directories.\n"
    "Inside a Slurm job (SLURM_JOB_ID) each run is a job step named after its WORK_DIR, which sacct lists\n"
    "(srun --overlap; ASMPLAN_BUNDLE_SRUN=0: plain child processes).\n"
    "Exit status: 0 every run ended by itself; 75 a run was killed by a signal (it gets no run.done): run\n"
    "the job again, asmplan run's stage cache keeps the finished stages; 2 or 64 bad arguments.\n\n"
    "Example:\n  asmplan bundle -j 2 --run samples/stack work/stack --run samples/peg work/peg\n";

const char* const kSummaryHelp =
    "asmplan summary: OUT/summary.csv and OUT/summary.json (as asmplan batch writes them) for work\n"
    "directories already planned (by the workflow's stages or asmplan run). A product without\n"
    "report.json is failed, at the stage whose log says so or whose outputs are missing.\n"
    "Exit status as asmplan batch: 0 all complete, 3 some partial or infeasible, else the first failure's.\n";

const char* const kReportHelp =
    "asmplan report: the DFA report of a work directory.\n\n"
    "Reads OUT/assembly.json, contacts.json, plan.json and the images of the render stage; writes\n"
    "OUT/report.json (schema: docs/report-json.md) and OUT/report.html (images linked relatively, the\n"
    "rest inline). Runs asmplan-plan OUT --blocking to find what blocks odd-direction parts.\n\n"
    "Example:\n  asmplan report out/bolted\n";

const char* const kTimingsHelp =
    "asmplan timings: OUT/timings.json as a Markdown table (stage, ran, exit, wall, user, sys, peak memory).";

const char* const kVerifyHelp =
    "asmplan verify: replays a plan and reports every collision (runs asmplan-plan OUT --verify).\n\n"
    "Reads OUT/plan.json, OUT/assembly.json and OUT/meshes.bin (and OUT/contacts.json for the contact\n"
    "tolerance, when it is there); writes nothing. Starting from the assembled product, it replays\n"
    "the steps in reverse order, removing each step's moving parts from its base along the removal\n"
    "direction to infinity, pair by pair, with no planner state: a collision deeper than the\n"
    "tolerance, or a step that does not match the plan's subassemblies, is a violation. Prints one\n"
    "line per violation and a summary line (steps replayed, pair sweeps, violations) on stdout.\n\n"
    "Exit status: 0 clean, 1 violations, 2 bad input (a missing or invalid work file), 64 usage.\n\n"
    "Example:\n  asmplan run samples/bolted -o out/bolted && asmplan verify out/bolted\n";

int internal(const std::exception& e) {
  std::cerr << "asmplan: internal error: " << e.what() << " (please report it with the input)" << std::endl;
  return kExitInternal;
}

// A bad command line found after CLI11 parsed it (exit 64, like CLI11's own errors).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Runs a subcommand's body with the documented exit codes: UsageError 64, InputError 2 (the message
// prefixed with `who`), anything else 70.
template <class Body>
int guarded(const std::string& who, Body&& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    std::cerr << who << ": " << e.what() << std::endl;
    return kExitUsage;
  } catch (const InputError& e) {
    std::cerr << who << ": " << e.what() << std::endl;
    return kExitInput;
  } catch (const std::exception& e) {
    return internal(e);
  }
}

// The report stage runs in the driver: the one option it takes through -X, --blocking-timeout=SECONDS.
void check_report_arg(const std::string& x, const std::string& arg) {
  const std::string key = "--blocking-timeout=";
  if (arg.rfind(key, 0) == 0) {
    std::size_t used = 0;
    double v = -1;
    try {
      v = std::stod(arg.substr(key.size()), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used > 0 && used == arg.size() - key.size() && std::isfinite(v) && v > 0) return;
    throw UsageError("-X " + x + ": expected --blocking-timeout=SECONDS, a positive number");
  }
  throw UsageError("-X " + x + ": the report stage takes only --blocking-timeout=SECONDS (asmplan report --help)");
}

// Adds -X STAGE:ARG parsing results into a stage-argument map; throws UsageError on a bad value.
std::map<std::string, std::vector<std::string>> stage_args(const std::vector<std::string>& xs) {
  std::map<std::string, std::vector<std::string>> m;
  for (const auto& x : xs) {
    auto colon = x.find(':');
    std::string st = x.substr(0, colon);
    if (colon == std::string::npos || stage_index(st) < 0)
      throw UsageError("-X " + x + ": expected STAGE:ARG with STAGE one of import, contacts, plan, render, report");
    std::string arg = x.substr(colon + 1);
    if (arg.empty())
      throw UsageError("-X " + x + ": the argument after \"" + st + ":\" is empty (e.g. -X " + st + ":--help lists the options of asmplan-" +
                       st + ")");
    if (st == "report") check_report_arg(x, arg);
    m[st].push_back(arg);
  }
  return m;
}

// --objective: parsed as the plan stage will (ndbg/ndbg.h), before any stage runs.
void check_objective_option(const std::string& weights) {
  if (weights.empty()) return;
  try {
    ndbg::parse_objective(weights);
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
}

// --strategy: linear or balanced (the plan stage's own choices), and not also given through -X plan:.
void check_strategy(const std::string& strategy, const std::vector<std::string>& xs) {
  if (strategy.empty()) return;
  if (strategy != "linear" && strategy != "balanced")
    throw UsageError("--strategy " + strategy + ": expected linear (one part at a time) or balanced (even subassemblies)");
  for (const auto& x : xs)
    if (x.rfind("plan:--strategy", 0) == 0)
      throw UsageError("--strategy " + strategy + " and -X " + x + " both set the plan strategy: give only --strategy");
}

// --time-limit: a number of seconds >= 0 (0: none), and not given twice (-X plan:--time-limit too).
void check_time_limit_option(const std::string& seconds, const std::vector<std::string>& xs) {
  if (seconds.empty()) return;
  try {
    check_time_limit(seconds);
  } catch (const InputError& e) {
    throw UsageError(e.what());
  }
  for (const auto& x : xs)
    if (x.rfind("plan:--time-limit", 0) == 0)
      throw UsageError("--time-limit " + seconds + " and -X " + x + " both set the plan stage's time limit: give only --time-limit");
}

// --search-budget: a number of seconds >= 0, checked before any stage runs (the plan stage would refuse it
// only after import and contacts).
void check_search_budget_option(const std::string& seconds) {
  if (seconds.empty()) return;
  std::size_t used = 0;
  double v = -1;
  try {
    v = std::stod(seconds, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != seconds.size() || !std::isfinite(v) || v < 0)
    throw UsageError("--search-budget " + seconds + ": expected a number of seconds >= 0 (0: no AND/OR search)");
}

// Arguments CLI11 did not recognise (the app allows extras so that this message, not CLI11's, is shown):
// stage options are not driver options, they go through -X STAGE:ARG.
void check_no_extras(const CLI::App& app, const std::string& cmd) {
  std::vector<std::string> extra = app.remaining();
  if (extra.empty()) return;
  std::string list;
  for (const auto& x : extra) list += (list.empty() ? "" : " ") + x;
  throw UsageError("unknown argument" + std::string(extra.size() > 1 ? "s" : "") + " \"" + list + "\". " + cmd +
                   " takes PRODUCT_DIR and the options in `" + cmd +
                   " --help`; an option of one stage goes through -X STAGE:ARG, e.g. -X plan:--tolerance=0.05 or "
                   "-X render:--size=640x480 (see asmplan-plan --help, asmplan-render --help)");
}

// `--wait [SECONDS]`: a bare --wait (followed by no number) means kDefaultWaitSeconds; rewritten to
// --wait=N before CLI11 parses, so that `--wait PRODUCT_DIR` does not take the directory as the number.
constexpr double kDefaultWaitSeconds = 600;
// A next word that is no number, no option and no existing path is taken for a bad value (into `bad`).
std::vector<std::string> wait_args(int argc, char** argv, std::string& bad) {
  std::vector<std::string> a(argv, argv + argc);
  for (std::size_t k = 1; k < a.size(); ++k) {
    if (a[k] != "--wait") continue;
    char* end = nullptr;
    bool number = k + 1 < a.size() && !a[k + 1].empty() && (std::strtod(a[k + 1].c_str(), &end), *end == '\0');
    std::error_code ec;
    if (!number && k + 1 < a.size() && !a[k + 1].empty() && a[k + 1][0] != '-' && !fs::exists(a[k + 1], ec)) {
      bad = a[k + 1];
      a.erase(a.begin() + static_cast<long>(k) + 1);
    }
    a[k] = "--wait=" + (number ? a[k + 1] : std::to_string(static_cast<long>(kDefaultWaitSeconds)));
    if (number) a.erase(a.begin() + static_cast<long>(k) + 1);
  }
  return a;
}

int cmd_run(int argc, char** argv) {
  CLI::App app{kRunHelp, "asmplan run"};
  RunSettings s;
  bool quiet = false, verbose = false;
  std::vector<std::string> xs;
  app.add_option("PRODUCT_DIR", s.product_dir, "product directory")->required();
  app.add_option("-o,--out", s.out_dir, "work and output directory (default: ./out/<product directory name>); not inside PRODUCT_DIR");
  app.add_option("--strategy", s.strategy,
                 "plan strategy: linear (one part at a time, the default) or balanced (even subassemblies); "
                 "passed to asmplan-plan, part of the plan stage's cache key");
  app.add_option("--time-limit", s.time_limit,
                 "seconds the plan stage may search (asmplan-plan --time-limit; default: the stage's 600; 0: none); when they\n"
                 "run out the plan is partial or infeasible, with the reason. Part of the plan stage's cache key");
  app.add_option("--objective", s.objective,
                 "plan cost weights, e.g. reorientations=10,tools=3,parallel=-1 (asmplan-plan --objective, "
                 "docs/search.md); part of the plan stage's cache key");
  app.add_option("--search-budget", s.search_budget,
                 "seconds of AND/OR search for a cheaper plan (asmplan-plan --search-budget; default 3, 0: none)");
  app.add_flag("--force", s.force, "rerun every stage");
  app.add_option("--from", s.from, "rerun this stage and every later one (not with --force)")
      ->check(CLI::IsMember({"import", "contacts", "plan", "render", "report"}));
  CLI::Option* quiet_flag = app.add_flag("-q,--quiet", quiet, "no progress, only errors (passed to the stages)");
  app.add_flag("-v,--verbose", verbose, "more detail, stage command lines (passed to the stages)")->excludes(quiet_flag);
  app.add_option("-X,--stage-arg", xs, "extra argument for one stage, STAGE:ARG (e.g. plan:--tolerance=0.05); "
                 "it is part of that stage's cache key")->allow_extra_args(false);
  app.add_option("--bin", s.bin_dir, "directory of the stage executables (default: next to asmplan)");
  app.add_option("--wait", s.wait_s,
                 "while another asmplan run uses OUT (its lock), wait up to SECONDS (bare --wait: 600) with a\n"
                 "line every 2 s, then refuse (exit 2); without --wait a second run refuses at once")
      ->type_name("[SECONDS]");
  app.allow_extras();
  std::string bad_wait;
  std::vector<std::string> args = wait_args(argc, argv, bad_wait);
  std::vector<char*> av;
  for (auto& a : args) av.push_back(a.data());
  if (std::optional<int> done = parse_command_line(app, static_cast<int>(av.size()), av.data())) return *done;
  s.verbosity = quiet ? 0 : verbose ? 2 : 1;
  int usage = guarded("asmplan run", [&] {
    check_no_extras(app, "asmplan run");
    if (!bad_wait.empty() || !(s.wait_s >= 0))
      throw UsageError("--wait " + (bad_wait.empty() ? fmt("%g", s.wait_s) : bad_wait) +
                       ": expected a number of seconds, 0 or more (a bare --wait: 600)");
    check_strategy(s.strategy, xs);
    check_time_limit_option(s.time_limit, xs);
    check_search_budget_option(s.search_budget);
    check_objective_option(s.objective);
    if (s.force && !s.from.empty())
      throw UsageError("--force and --from " + s.from + ": give one (--force reruns every stage, --from a stage and the later ones)");
    s.stage_args = stage_args(xs);
    return 0;
  });
  if (usage != 0) return usage;
  return guarded("asmplan", [&] { return run_pipeline(s).exit_code; });
}

// asmplan batch's and asmplan bundle's -j, --strategy, --time-limit and -X, checked, as every run's arguments.
void set_run_args(BatchSettings& s, const std::string& strategy, const std::string& time_limit,
                  const std::vector<std::string>& xs) {
  if (s.jobs < 1) throw UsageError("-j " + std::to_string(s.jobs) + ": must be at least 1 (runs at a time)");
  check_strategy(strategy, xs);
  check_time_limit_option(time_limit, xs);
  stage_args(xs);   // validates
  if (!strategy.empty()) s.run_args.insert(s.run_args.end(), {"--strategy", strategy});
  if (!time_limit.empty()) s.run_args.insert(s.run_args.end(), {"--time-limit", time_limit});
  for (const auto& x : xs) s.run_args.insert(s.run_args.end(), {"-X", x});
}

int cmd_batch(int argc, char** argv) {
  CLI::App app{kBatchHelp, "asmplan batch"};
  BatchSettings s;
  bool quiet = false, verbose = false;
  std::vector<std::string> xs;
  app.add_option("DIR", s.product_dirs, "product directories")->required();
  app.add_option("-o,--out", s.out_dir, "output directory")->required();
  std::string strategy;
  app.add_option("-j,--jobs", s.jobs, "runs at a time, at least 1 (default 1)");
  app.add_option("--strategy", strategy, "plan strategy of every run: linear (default) or balanced");
  std::string time_limit;
  app.add_option("--time-limit", time_limit, "seconds the plan stage of every run may search (asmplan run --time-limit; 0: none)");
  app.add_flag("--force", s.force, "rerun every stage of every product");
  CLI::Option* quiet_flag = app.add_flag("-q,--quiet", quiet, "no progress");
  app.add_flag("-v,--verbose", verbose, "more detail")->excludes(quiet_flag);
  app.add_option("-X,--stage-arg", xs, "extra argument for one stage of every run, STAGE:ARG")->allow_extra_args(false);
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;
  s.verbosity = quiet ? 0 : verbose ? 2 : 1;
  return guarded("asmplan batch", [&] {
    set_run_args(s, strategy, time_limit, xs);
    return run_batch(s);
  });
}

// Inside a Slurm job (SLURM_JOB_ID) each product of a bundle is a job step, which sacct lists by name with
// its state, time and memory: the srun on PATH; none outside a job, or with ASMPLAN_BUNDLE_SRUN=0.
std::string bundle_srun() {
  const char* job = std::getenv("SLURM_JOB_ID");
  const char* off = std::getenv("ASMPLAN_BUNDLE_SRUN");
  const char* path = std::getenv("PATH");
  if (!job || !*job || (off && std::string(off) == "0") || !path) return "";
  std::stringstream dirs(path);
  for (std::string d; std::getline(dirs, d, ':');)
    if (!d.empty() && ::access((fs::path(d) / "srun").c_str(), X_OK) == 0) return (fs::path(d) / "srun").string();
  return "";
}

int cmd_bundle(int argc, char** argv) {
  CLI::App app{kBundleHelp, "asmplan bundle"};
  BatchSettings s;
  s.done_files = true;
  bool quiet = false, verbose = false;
  std::vector<std::string> xs, pairs;
  std::string strategy, time_limit;
  app.add_option("--run", pairs, "a product: its DIR and its WORK_DIR (repeatable)")
      ->expected(2)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)->required();
  app.add_option("-j,--jobs", s.jobs, "runs at a time, at least 1 (default 1)");
  app.add_option("--strategy", strategy, "plan strategy of every run: linear (default) or balanced");
  app.add_option("--time-limit", time_limit, "seconds the plan stage of every run may search (asmplan run --time-limit)");
  CLI::Option* quiet_flag = app.add_flag("-q,--quiet", quiet, "no progress");
  app.add_flag("-v,--verbose", verbose, "more detail")->excludes(quiet_flag);
  app.add_option("-X,--stage-arg", xs, "extra argument for one stage of every run, STAGE:ARG")->allow_extra_args(false);
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;
  s.verbosity = quiet ? 0 : verbose ? 2 : 1;
  if (pairs.size() % 2 != 0) {
    std::cerr << "asmplan bundle: --run takes two values, DIR WORK_DIR; got " << pairs.size() << " value(s) in all" << std::endl;
    return kExitUsage;
  }
  return guarded("asmplan bundle", [&] {
    set_run_args(s, strategy, time_limit, xs);
    s.srun = bundle_srun();
    for (std::size_t k = 0; k + 1 < pairs.size(); k += 2) {
      s.product_dirs.push_back(pairs[k]);
      s.work_dirs.push_back(pairs[k + 1]);
      s.names.push_back(fs::path(pairs[k + 1]).filename().string());
    }
    return run_bundle(s);
  });
}

int cmd_workflow(int argc, char** argv) {
  CLI::App app{kWorkflowHelp, "asmplan workflow"};
  WorkflowSettings s;
  std::vector<std::string> xs;
  std::string strategy, time_limit;
  app.add_option("DIR", s.product_dirs, "product directories")->required();
  app.add_option("-o,--out", s.out_dir, "workflow directory")->required();
  app.add_option("--strategy", strategy, "plan strategy of every product: linear (default) or balanced");
  app.add_option("--time-limit", time_limit, "seconds the plan stage of every product may search");
  app.add_option("-X,--stage-arg", xs, "extra argument for one stage of every product, STAGE:ARG")->allow_extra_args(false);
  app.add_option("--bin", s.bin_dir, "directory of asmplan and the stage executables (default: next to asmplan)");
  app.add_option("--bundle-seconds", s.bundle_seconds,
                 "estimated seconds of work per job of the Slurm profile (default 120; 0: one product per job)")
      ->check(CLI::NonNegativeNumber);
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;
  return guarded("asmplan workflow", [&] {
    check_strategy(strategy, xs);
    check_time_limit_option(time_limit, xs);
    s.stage_args = stage_args(xs);
    auto& plan = s.stage_args["plan"];
    if (!time_limit.empty()) plan.insert(plan.begin(), "--time-limit=" + time_limit);
    if (!strategy.empty()) plan.insert(plan.begin(), "--strategy=" + strategy);
    auto products = write_workflow(s);
    std::size_t bundle_count = workflow_bundles(products, s.bundle_seconds).size();
    std::cerr << "asmplan workflow: " << products.size() << (products.size() == 1 ? " product: " : " products: ") << (fs::path(s.out_dir) / "Snakefile").string()
              << " (run: cd " << shell_quote({s.out_dir}) << " && snakemake --cores 2; on Slurm: snakemake --profile"
              << " profiles/slurm, " << bundle_count << (bundle_count == 1 ? " job)" : " jobs)") << std::endl;
    return 0;
  });
}

int cmd_summary(int argc, char** argv) {
  CLI::App app{kSummaryHelp, "asmplan summary"};
  std::string out;
  int jobs = 1;
  bool quiet = false;
  std::vector<std::string> triples;
  app.add_option("-o,--out", out, "where summary.csv and summary.json go")->required();
  app.add_option("--product", triples, "a product: its NAME, source DIR and WORK_DIR (repeatable)")
      ->expected(3)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)->required();
  app.add_option("--jobs", jobs, "jobs the run had, recorded in summary.json (default 1)");
  app.add_flag("-q,--quiet", quiet, "no message");
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;
  if (triples.size() % 3 != 0) {
    std::cerr << "asmplan summary: --product takes three values, NAME DIR WORK_DIR; got " << triples.size()
              << " value(s) in all" << std::endl;
    return kExitUsage;
  }
  return guarded("asmplan summary", [&] {
    std::vector<BatchRow> rows;
    double total = 0;
    for (std::size_t k = 0; k + 2 < triples.size(); k += 3) {
      rows.push_back(workflow_row(triples[k], triples[k + 1], triples[k + 2]));
      total += rows.back().wall_s;
    }
    int code = write_summary(out, rows, jobs, total);
    if (!quiet) std::cerr << "asmplan summary: " << (fs::path(out) / "summary.csv").string() << " and summary.json" << std::endl;
    return code;
  });
}

int cmd_report(int argc, char** argv) {
  CLI::App app{kReportHelp, "asmplan report"};
  ReportSettings s;
  bool quiet = false, verbose = false;
  app.add_option("OUT", s.out_dir, "work directory")->required();
  app.add_option("--blocking-timeout", s.blocking_timeout_s,
                 "seconds allowed for asmplan-plan --blocking (default 120); then the contacts are used")
      ->check(number_above_zero());
  CLI::Option* quiet_flag = app.add_flag("-q,--quiet", quiet, "no progress");
  app.add_flag("-v,--verbose", verbose, "more detail")->excludes(quiet_flag);
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;
  s.verbosity = quiet ? 0 : verbose ? 2 : 1;
  return guarded("asmplan report", [&] {
    std::string status = write_report(s);
    if (s.verbosity >= 1)
      std::cerr << "asmplan: report: " << (fs::path(s.out_dir) / kReportHtml).string() << " (" << status << ")" << std::endl;
    return status == "complete" ? kExitOk : kExitInfeasible;   // partial or infeasible: 3
  });
}

int cmd_timings(int argc, char** argv) {
  CLI::App app{kTimingsHelp, "asmplan timings"};
  std::string out;
  app.add_option("OUT", out, "work directory")->required();
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;
  try {
    json j = read_json_file((fs::path(out) / "timings.json").string());
    std::printf("| stage | ran | exit | wall (s) | user (s) | sys (s) | peak memory (MB) |\n|---|---|---|---:|---:|---:|---:|\n");
    for (const auto& t : j.at("stages"))
      std::printf("| %s | %s | %d | %.2f | %.2f | %.2f | %.1f |\n", t.at("stage").get<std::string>().c_str(),
                  t.at("ran").get<bool>() ? "yes" : "skipped", t.at("exit").get<int>(), t.at("wall_s").get<double>(),
                  t.at("user_s").get<double>(), t.at("sys_s").get<double>(), t.at("max_rss_kb").get<double>() / 1024.0);
    std::printf("| total | | %d | %.2f | | | |\n", j.at("exit").get<int>(), j.at("wall_s").get<double>());
    return 0;
  } catch (const InputError& e) {
    std::cerr << "asmplan timings: " << e.what() << std::endl;
    return kExitInput;
  } catch (const std::exception& e) {
    std::cerr << "asmplan timings: " << out << "/timings.json: " << e.what() << std::endl;
    return kExitInput;
  }
}

// Replaces this process with a stage executable, so its exit status is ours.
int exec_stage(const std::string& exe, std::vector<std::string> args);

int cmd_verify(int argc, char** argv) {
  CLI::App app{kVerifyHelp, "asmplan verify"};
  std::string out, tolerance;
  bool quiet = false, verbose = false;
  app.add_option("OUT", out, "work directory holding plan.json (from asmplan run or asmplan-plan)")->required();
  app.add_option("--tolerance", tolerance, "contact tolerance in mm (default: contacts.json, then assembly.json)")
      ->check(number_at_least_zero());
  CLI::Option* quiet_flag = app.add_flag("-q,--quiet", quiet, "no progress on stderr");
  app.add_flag("-v,--verbose", verbose, "more progress")->excludes(quiet_flag);
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;
  std::vector<std::string> args = {out, "--verify"};
  if (!tolerance.empty()) args.insert(args.end(), {"--tolerance", tolerance});
  if (quiet) args.push_back("-q");
  if (verbose) args.push_back("-v");
  return exec_stage("asmplan-plan", args);
}

int exec_stage(const std::string& exe, std::vector<std::string> args) {
  std::string path;
  try {
    path = (fs::path(self_dir()) / exe).string();
  } catch (const std::exception& e) {
    return internal(e);
  }
  args.insert(args.begin(), path);
  std::vector<char*> a;
  for (auto& x : args) a.push_back(x.data());
  a.push_back(nullptr);
  ::execv(path.c_str(), a.data());
  std::cerr << "asmplan: cannot run " << path << ": " << std::strerror(errno) << std::endl;
  return kExitInternal;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    std::cout << kTopHelp;
    return argc < 2 ? kExitUsage : 0;
  }
  std::string cmd = argv[1];
  if (cmd == "--version") {
    std::cout << "asmplan 0.1.0\n";
    return 0;
  }
  std::vector<std::string> rest(argv + 2, argv + argc);
  if (cmd == "run") return cmd_run(argc - 1, argv + 1);
  if (cmd == "batch") return cmd_batch(argc - 1, argv + 1);
  if (cmd == "workflow") return cmd_workflow(argc - 1, argv + 1);
  if (cmd == "summary") return cmd_summary(argc - 1, argv + 1);
  if (cmd == "bundle") return cmd_bundle(argc - 1, argv + 1);
  if (cmd == "report") return cmd_report(argc - 1, argv + 1);
  if (cmd == "timings") return cmd_timings(argc - 1, argv + 1);
  if (cmd == "import" || cmd == "contacts" || cmd == "plan" || cmd == "render") return exec_stage("asmplan-" + cmd, rest);
  if (cmd == "verify") return cmd_verify(argc - 1, argv + 1);
  std::cerr << "asmplan: unknown command \"" << cmd << "\"; see asmplan --help\n";
  return kExitUsage;
}
