// Batches of independent `asmplan run`s and their summary (see batch.h).
#include "pipeline/batch.h"
#include "core/error.h"
#include "core/io.h"
#include "core/progress.h"
#include "pipeline/process.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

extern char** environ;

namespace asmplan {

std::vector<std::string> batch_names(const std::vector<std::string>& dirs) {
  std::vector<std::string> names;
  std::set<std::string> used;
  for (const auto& d : dirs) {
    fs::path p = fs::weakly_canonical(fs::absolute(d));
    if (p.filename().empty()) p = p.parent_path();   // "dir/"
    std::string base = p.filename().string();
    if (base.empty()) base = "product";
    std::string n = base;
    for (int k = 2; used.count(n); ++k) n = base + "-" + std::to_string(k);
    used.insert(n);
    names.push_back(n);
  }
  return names;
}

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

std::string num(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

json row_json(const BatchRow& r) {
  auto opt = [](int v) { return v < 0 ? json(nullptr) : json(v); };
  json m = {{"parts", opt(r.parts)}, {"steps", opt(r.steps)}, {"fasteners", opt(r.fasteners)},
            {"distinct_directions", opt(r.distinct_directions)}, {"reorientations", opt(r.reorientations)},
            {"top_down_share", r.top_down_share < 0 ? json(nullptr) : json(std::round(r.top_down_share * 1e6) / 1e6)},
            {"tool_changes", opt(r.tool_changes)}, {"nonlinear_steps", opt(r.nonlinear_steps)},
            {"tree_depth", opt(r.tree_depth)},
            {"stack_assembly", r.stack_assembly < 0 ? json(nullptr) : json(r.stack_assembly == 1)},
            {"locked_groups", opt(r.locked_groups)}, {"interferences", opt(r.interferences)},
            {"dfa_efficiency", r.dfa_efficiency < 0 ? json(nullptr) : json(std::round(r.dfa_efficiency * 1e6) / 1e6)},
            {"dfa_n_min", opt(r.dfa_n_min)}};
  json j = {{"product", r.product}, {"dir", r.dir}, {"work_dir", r.work_dir}, {"status", r.status},
            {"exit", r.exit_code}, {"time_s", std::round(r.wall_s * 1e3) / 1e3}, {"parts", opt(r.parts)}, {"steps", opt(r.steps)},
            {"metrics", m}};
  if (!r.failed_stage.empty()) j["failed_stage"] = r.failed_stage;
  if (!r.message.empty()) j["message"] = r.message;
  return j;
}

// Why a run failed, from its log (run.log: its stderr): the last line with "error", else its last line
// that is no progress line ("asmplan: [k/5] ..."); empty when none.
std::string last_error_line(const fs::path& log) {
  std::ifstream in(log);
  std::string line, error, last;
  while (std::getline(in, line)) {
    if (line.empty() || line.rfind("asmplan: [", 0) == 0) continue;
    last = line;
    std::string lower = line;
    for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower.find("error") != std::string::npos) error = line;
  }
  return error.empty() ? last : error;
}

}  // namespace

void fill_batch_row(BatchRow& r) {
  std::error_code ec;
  fs::path w(r.work_dir);
  std::string report_status;
  if (fs::is_regular_file(w / "report.json", ec)) {
    try {
      json j = read_json_file((w / "report.json").string());
      report_status = j.value("status", "");
      if (j.value("status", "") != "failed" && j.contains("metrics")) {
        const json& m = j["metrics"];
        r.parts = m.value("parts", -1);
        r.steps = m.value("operations", -1);
        r.fasteners = m.value("fasteners", -1);
        r.distinct_directions = m.value("distinct_directions", -1);
        r.reorientations = m.value("reorientations", -1);
        r.tool_changes = m.value("tool_changes", -1);
        r.nonlinear_steps = m.value("nonlinear_steps", -1);
        r.tree_depth = m.value("tree_depth", -1);
        r.locked_groups = m.value("locked_groups", -1);
        r.interferences = m.value("interferences", -1);
        r.top_down_share = m.value("top_down_share", -1.0);
        r.stack_assembly = m.value("stack_assembly", false) ? 1 : 0;
        if (j.contains("dfa") && !j["dfa"].contains("withheld")) {   // no efficiency for a stopped plan
          r.dfa_efficiency = j["dfa"].value("efficiency", -1.0);
          r.dfa_n_min = j["dfa"].value("n_min", -1);
        }
      } else if (j.value("status", "") == "failed") {
        r.failed_stage = j.value("failed_stage", "");
        r.message = j.value("summary", "");
      }
    } catch (const std::exception& e) {
      r.message = e.what();
    }
  }
  if (r.exit_code == kExitOk) r.status = "complete";
  else if (r.exit_code == kExitInfeasible) r.status = report_status == "partial" ? "partial" : "infeasible";
  else {
    r.status = "failed";
    if (r.message.empty()) r.message = last_error_line(w / "run.log");
    if (r.message.empty()) r.message = "asmplan run exited " + std::to_string(r.exit_code);
  }
}

int write_summary(const std::string& out_dir, const std::vector<BatchRow>& rows, int jobs, double wall) {
  std::ostringstream csv;
  csv << "product,status,exit_code,time_s,parts,steps,fasteners,distinct_directions,reorientations,top_down_share,"
         "tool_changes,nonlinear_steps,tree_depth,stack_assembly,locked_groups,interferences,dfa_efficiency,dfa_n_min,"
         "failed_stage,work_dir\n";
  auto opt = [](int v) { return v < 0 ? std::string() : std::to_string(v); };
  json jrows = json::array();
  int worst = 0;
  bool infeasible = false;
  for (const auto& r : rows) {
    csv << csv_field(r.product) << "," << r.status << "," << r.exit_code << "," << num(r.wall_s) << "," << opt(r.parts)
        << "," << opt(r.steps) << "," << opt(r.fasteners) << "," << opt(r.distinct_directions) << ","
        << opt(r.reorientations) << "," << (r.top_down_share < 0 ? std::string() : num(r.top_down_share)) << ","
        << opt(r.tool_changes) << "," << opt(r.nonlinear_steps) << "," << opt(r.tree_depth) << ","
        << (r.stack_assembly < 0 ? std::string() : r.stack_assembly ? "true" : "false") << "," << opt(r.locked_groups)
        << "," << opt(r.interferences) << "," << (r.dfa_efficiency < 0 ? std::string() : num(r.dfa_efficiency)) << ","
        << opt(r.dfa_n_min) << "," << csv_field(r.failed_stage) << "," << csv_field(r.work_dir) << "\n";
    jrows.push_back(row_json(r));
    if (r.status == "failed" && worst == 0) worst = r.exit_code ? r.exit_code : kExitInternal;
    if (r.status == "infeasible" || r.status == "partial") infeasible = true;
  }
  write_file_atomic((fs::path(out_dir) / "summary.csv").string(), csv.str());
  write_json_file((fs::path(out_dir) / "summary.json").string(),
                  {{"format", "asmplan-batch-summary"}, {"version", 1}, {"jobs", jobs}, {"wall_s", std::round(wall * 1e3) / 1e3},
                   {"products", jrows}});
  if (worst) return worst;
  return infeasible ? kExitInfeasible : kExitOk;
}

namespace {

// The rows of a batch or a bundle: names, directories and work directories.
std::vector<BatchRow> batch_rows(const BatchSettings& s) {
  if (s.product_dirs.empty()) throw InputError("no product directories given");
  if (s.jobs < 1) throw InputError("-j " + std::to_string(s.jobs) + ": must be at least 1 (runs at a time)");
  if (!s.work_dirs.empty() && s.work_dirs.size() != s.product_dirs.size())
    throw InputError("a work directory for each product is needed: " + std::to_string(s.work_dirs.size()) + " for " +
                     std::to_string(s.product_dirs.size()) + " products");
  auto names = s.names.empty() ? batch_names(s.product_dirs) : s.names;
  std::vector<BatchRow> rows(s.product_dirs.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    rows[k].product = names[k];
    rows[k].dir = s.product_dirs[k];
    rows[k].work_dir = s.work_dirs.empty() ? (fs::path(s.out_dir) / names[k]).string() : s.work_dirs[k];
  }
  return rows;
}

// Forks `asmplan run DIR -o WORK ...` with its stderr in WORK/run.log; returns the child's pid.
pid_t start_run(const BatchSettings& s, const std::string& exe, const BatchRow& r, std::vector<char*>& envp) {
  std::error_code ec;
  fs::create_directories(r.work_dir, ec);
  std::vector<std::string> argv = {exe, "run", r.dir, "-o", r.work_dir};
  if (s.force) argv.push_back("--force");
  if (s.verbosity == 0) argv.push_back("-q");
  if (s.verbosity >= 2) argv.push_back("-v");
  if (s.done_files) argv.push_back("--wait");   // a run of a killed job may still hold the lock: let it end
  argv.insert(argv.end(), s.run_args.begin(), s.run_args.end());
  std::string log = (fs::path(r.work_dir) / "run.log").string();
  if (!s.srun.empty()) {   // a job step named after the product; slurmstepd writes its stderr to run.log
    std::string pattern;   // sbatch/srun file names are patterns: "%" is "%%"
    for (char c : log) pattern += c == '%' ? std::string("%%") : std::string(1, c);
    argv.insert(argv.begin(), {s.srun, "--overlap", "--nodes=1", "--ntasks=1", "--quiet", "--job-name=" + r.product,
                               "--error=" + pattern});
  }
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  std::cout.flush();
  pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    FILE* f = s.srun.empty() ? std::fopen(log.c_str(), "w") : nullptr;   // srun's own messages: the bundle's log
    if (f) { ::dup2(::fileno(f), 2); }
    ::execve(args[0], args.data(), envp.data());
    ::_exit(127);
  }
  return pid;
}

// Whether a bundle's run ended by itself (its exit status is the product's result): not 126 or 127 (asmplan
// could not be run), not 128 + N (killed by signal N), and through srun not 1 (srun's own failure: asmplan
// run never exits 1).
bool ended_by_itself(const BatchSettings& s, int code) {
  return code < 126 && !(code == 1 && !s.srun.empty());
}

// A finished run: its row (status, metrics), WORK/run.done for a bundle when it ended by itself, a line.
void finish_run(const BatchSettings& s, BatchRow& r, int status, std::size_t done, std::size_t total, Progress& progress) {
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  fill_batch_row(r);
  if (s.done_files && ended_by_itself(s, r.exit_code))
    write_json_file((fs::path(r.work_dir) / "run.done").string(),
                    {{"format", "asmplan-run-done"}, {"version", 1}, {"exit", r.exit_code}, {"status", r.status}});
  if (s.verbosity >= 1) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f s", r.wall_s);
    progress.echo("asmplan: " + std::string(s.done_files ? "bundle" : "batch") + ": [" + std::to_string(done) + "/" +
                  std::to_string(total) + "] " + r.product + ": " + r.status + " (exit " + std::to_string(r.exit_code) +
                  ", " + buf + ")" + (r.status == "failed" ? ": " + r.message : std::string()) + "\n");
  }
}

// Runs every row's `asmplan run`, at most s.jobs at a time; the runs' own progress goes to their run.log
// as plain lines (ASMPLAN_PROGRESS=lines: a log is no terminal); which are running, at least every 2 s.
void run_all(const BatchSettings& s, std::vector<BatchRow>& rows) {
  std::string exe = s.asmplan_exe.empty() ? self_exe() : s.asmplan_exe;
  std::map<pid_t, std::size_t> running;
  std::map<pid_t, std::chrono::steady_clock::time_point> started;
  std::size_t next = 0, done = 0;
  Progress progress("", s.verbosity >= 1);   // "asmplan: batch: ...", as every line of the batch
  auto running_names = [&]() {
    std::string names;
    for (const auto& [pid, k] : running) names += (names.empty() ? "" : ", ") + rows[k].product;
    return names;
  };
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, "ASMPLAN_PROGRESS=", 17) != 0) env_strings.push_back(*e);
  env_strings.push_back("ASMPLAN_PROGRESS=lines");
  std::vector<char*> envp;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  const std::string what = s.done_files ? "bundle" : "batch";
  while (done < rows.size()) {
    while (running.size() < static_cast<std::size_t>(s.jobs) && next < rows.size()) {
      pid_t pid = start_run(s, exe, rows[next], envp);
      running[pid] = next++;
      started[pid] = std::chrono::steady_clock::now();
    }
    progress.set(what + ": running " + running_names() + "; products done", static_cast<long>(done),
                 static_cast<long>(rows.size()));
    int status = 0;
    pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("waitpid failed");
    }
    auto it = running.find(pid);
    if (it == running.end()) continue;
    BatchRow& r = rows[it->second];
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started[pid]).count();
    running.erase(it);
    finish_run(s, r, status, ++done, rows.size(), progress);
  }
}

}  // namespace

int run_batch(const BatchSettings& s, std::vector<BatchRow>* rows_out) {
  std::vector<BatchRow> rows = batch_rows(s);
  std::error_code ec;
  fs::create_directories(s.out_dir, ec);
  if (ec) throw InputError(s.out_dir + ": cannot create the output directory: " + ec.message());
  auto t0 = std::chrono::steady_clock::now();
  run_all(s, rows);
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int code = write_summary(s.out_dir, rows, s.jobs, wall);
  if (s.verbosity >= 1)
    std::cerr << "asmplan: batch: summary: " << (fs::path(s.out_dir) / "summary.csv").string() << " and summary.json\n";
  if (rows_out) *rows_out = rows;
  return code;
}

int run_bundle(const BatchSettings& s) {
  std::vector<BatchRow> rows = batch_rows(s);
  for (const auto& r : rows) {   // a run.done left from before says nothing about this run
    std::error_code ec;
    fs::remove(fs::path(r.work_dir) / "run.done", ec);
  }
  run_all(s, rows);
  std::string killed;
  for (const auto& r : rows)
    if (!ended_by_itself(s, r.exit_code)) killed += (killed.empty() ? "" : ", ") + r.product + " (exit " + std::to_string(r.exit_code) + ")";
  if (killed.empty()) return kExitOk;
  std::cerr << "asmplan bundle: killed by a signal (or not run: 1 through srun, 126, 127): " << killed
            << "; exit 75 so that the job runs again (asmplan run keeps the finished stages)\n";
  return kExitRetry;
}

}  // namespace asmplan
