// The pipeline driver behind `asmplan run` (see run.h): validates the directories, runs each stage as a
// child process or skips it when its cache key and outputs are unchanged, and records timings.
#include "pipeline/run.h"
#include "core/error.h"
#include "core/io.h"
#include "core/progress.h"
#include "pipeline/cache.h"
#include "pipeline/process.h"
#include "pipeline/report.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iterator>
#include <cstdlib>
#include <iostream>
#include <locale>
#include <regex>
#include <csignal>
#include <set>
#include <sstream>
#include <thread>

namespace fs = std::filesystem;

namespace asmplan {

namespace {

double round6(double x) { return std::round(x * 1e6) / 1e6; }

std::string fmt_mb(long kb) { return fmt("%.1f MB", kb / 1024.0); }

// Files a product directory may consist of without a manifest: the formats the importer reads (assimp
// 5.2 and OpenCASCADE's STEP). Only used to tell "not a product" early; the importer has the last word.
const std::set<std::string>& part_extensions() {
  static const std::set<std::string> e = {
      "stl", "obj", "ply", "off", "gltf", "glb", "3mf", "dae", "fbx", "3ds", "x3d", "x3db", "wrl", "amf",
      "ase", "lwo", "lws", "ms3d", "x", "ac", "ifc", "step", "stp", "iges", "igs", "brep", "blend", "dxf",
      "md2", "md3", "md5mesh", "nff", "raw", "smd", "ter", "xgl", "zgl", "cob", "csm", "b3d", "q3d", "q3s",
      "irr", "irrmesh", "ogex", "3d", "hmp", "mdl", "ndo", "pk3", "mesh.xml", "sib", "m3d"};
  return e;
}

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

struct Stage {
  std::string name;
  std::string exe;                         // sibling executable; empty: in-process (report)
  std::vector<std::string> inputs;         // work files the stage reads (relative to OUT)
  std::vector<std::string> outputs;        // fixed outputs (relative to OUT)
  std::set<int> ok_codes{kExitOk};
};

std::vector<Stage> stages() {
  return {
      {"import", "asmplan-import", {}, {kAssemblyFile, kMeshStoreFile}, {kExitOk}},
      {"contacts", "asmplan-contacts", {kAssemblyFile, kMeshStoreFile}, {kContactsFile}, {kExitOk}},
      {"plan", "asmplan-plan", {kAssemblyFile, kMeshStoreFile, kContactsFile}, {kPlanFile}, {kExitOk, kExitInfeasible}},
      {"render", "asmplan-render", {kAssemblyFile, kMeshStoreFile, kPlanFile}, {"exploded.png", "assembled.png"}, {kExitOk}},
      // The report exits as `asmplan report` does: 3 for a partial or infeasible plan (timings.json says so).
      {"report", "", {kAssemblyFile, kContactsFile, kPlanFile}, {kReportJson, kReportHtml}, {kExitOk, kExitInfeasible}},
  };
}

// Everything the render stage wrote: the fixed images, steps.glb (the 3D view's; not with --no-glb) and
// every file in steps/.
std::vector<std::string> render_outputs(const std::string& out) {
  std::vector<std::string> v = {"exploded.png", "assembled.png"};
  std::error_code ec;
  if (fs::is_regular_file(fs::path(out) / "steps.glb", ec)) v.push_back("steps.glb");
  fs::path steps = fs::path(out) / "steps";
  std::vector<std::string> files;
  if (fs::is_directory(steps, ec))
    for (const auto& e : fs::directory_iterator(steps, ec))
      if (e.is_regular_file(ec)) files.push_back("steps/" + e.path().filename().string());
  std::sort(files.begin(), files.end());
  v.insert(v.end(), files.begin(), files.end());
  return v;
}

bool is_inside(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin(), o = outer.begin();
  for (; o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;   // trailing slash
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

// plan.json's status ("complete" | "partial" | "infeasible"); when it cannot be read, what the plan
// stage's exit status says (3: infeasible).
std::string read_plan_status(const std::string& out, int plan_exit) {
  std::string fallback = plan_exit == kExitInfeasible ? "infeasible" : "complete";
  try {
    json j = read_json_file((fs::path(out) / kPlanFile).string());
    std::string st = j.value("status", "");
    if (st == "complete" || st == "partial" || st == "infeasible") return st;
  } catch (const std::exception&) {
  }
  return fallback;
}

json timings_json(const RunResult& r, const std::string& product) {
  json st = json::array();
  for (const auto& t : r.timings)
    st.push_back({{"stage", t.stage},
                  {"ran", t.ran},
                  {"exit", t.exit_code},
                  {"wall_s", round6(t.wall_s)},
                  {"user_s", round6(t.user_s)},
                  {"sys_s", round6(t.sys_s)},
                  {"max_rss_kb", t.max_rss_kb}});
  json j = {{"format", "asmplan-timings"}, {"version", 1}, {"product", product}, {"status", r.status},
            {"exit", r.exit_code}, {"wall_s", round6(r.wall_s)}, {"stages", st}};
  if (!r.failed_stage.empty()) j["failed_stage"] = r.failed_stage;
  return j;
}

// Temporaries of a run that was killed (SIGKILL, power loss): write_file_atomic's "NAME.tmp.PID.N" whose
// process is gone, and the import's "NAME.import-tmp". Called with the lock held, so no run of ours is
// writing them; they never look complete (their names are not outputs), this only tidies up.
void sweep_leftovers(const std::string& out) {
  static const std::regex tmp(R"(.*\.tmp\.([0-9]{1,9})(\.[0-9]+)?$)"), staging(R"(\.(?:render|dfa-merge)\.tmp\.([0-9]{1,9}))");
  // Gone, a zombie nobody reaped yet (a killed run's stage, reparented to an init that does not reap),
  // exiting (its command line already released), or a reused pid that is no asmplan process.
  auto dead = [](const std::string& pid) {
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) != 0) return errno == ESRCH;
    std::ifstream st("/proc/" + pid + "/stat");
    std::string line;
    std::getline(st, line);
    std::size_t paren = line.rfind(')');
    if (paren != std::string::npos && line.compare(paren, 4, ") Z ") == 0) return true;
    std::ifstream cl("/proc/" + pid + "/cmdline", std::ios::binary);
    std::string cmd((std::istreambuf_iterator<char>(cl)), std::istreambuf_iterator<char>());
    return cmd.find("asmplan") == std::string::npos;
  };

  std::error_code ec;
  for (const fs::path& d : {fs::path(out), fs::path(out) / "steps"}) {
    if (!fs::is_directory(d, ec)) continue;
    std::vector<fs::path> gone;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      std::string n = e.path().filename().string();
      std::smatch m;
      if (e.is_directory(ec)) {   // the render's staging folder, the DFA's scratch copies (their stages remove them too)
        if (std::regex_match(n, m, staging) && dead(m[1].str())) gone.push_back(e.path());
        continue;
      }
      bool tmp_of_dead = std::regex_match(n, m, tmp) && dead(m[1].str());
      bool import_tmp = n.size() > 11 && n.compare(n.size() - 11, 11, ".import-tmp") == 0;
      if (tmp_of_dead || import_tmp) gone.push_back(e.path());
    }
    for (const auto& g : gone) fs::remove_all(g, ec);
  }
}

}  // namespace

const std::vector<std::string>& stage_names() {
  static const std::vector<std::string> n = {"import", "contacts", "plan", "render", "report"};
  return n;
}

int stage_index(const std::string& name) {
  const auto& n = stage_names();
  auto it = std::find(n.begin(), n.end(), name);
  return it == n.end() ? -1 : static_cast<int>(it - n.begin());
}

void check_time_limit(const std::string& v) {
  if (v.empty()) return;
  std::istringstream in(v);
  in.imbue(std::locale::classic());
  double x = 0;
  if (!(in >> x) || !(in >> std::ws).eof() || !std::isfinite(x) || !(x >= 0))
    throw InputError("--time-limit " + v + ": expected a number of seconds, 0 or more (0: none)");
}

bool progress_bar_wanted() {
  const char* mode = std::getenv("ASMPLAN_PROGRESS");
  if (mode) return std::strcmp(mode, "bar") == 0;
  return ::isatty(2) == 1;
}

std::string default_out_dir(const std::string& product_dir) {
  fs::path p = fs::weakly_canonical(fs::absolute(product_dir));
  if (p.filename().empty()) p = p.parent_path();
  fs::path here = fs::path("out") / p.filename();
  // Run from inside the product (`cd prod && asmplan run .`): ./out would become part of it, so the
  // output goes next to the product instead, <parent>/out/<name>, written relative to here.
  if (!is_inside(fs::weakly_canonical(fs::absolute(here)), p) || p == p.parent_path()) return here.string();
  std::error_code ec;
  fs::path beside = p.parent_path() / "out" / p.filename();
  fs::path rel = fs::relative(beside, fs::current_path(ec), ec);
  return (ec || rel.empty() ? beside : rel).string();
}

void check_run_dirs(const std::string& product_dir, const std::string& out_dir) {
  std::error_code ec;
  if (!fs::exists(product_dir, ec)) throw InputError(product_dir + ": no such product directory");
  if (!fs::is_directory(product_dir, ec))
    throw InputError(product_dir + ": not a directory (a product is a directory of part files, optionally with product.json)");
  bool manifest = fs::is_regular_file(fs::path(product_dir) / "product.json", ec);
  if (!manifest) {
    bool part = false;
    for (const auto& e : fs::directory_iterator(product_dir, ec)) {
      if (!e.is_regular_file(ec)) continue;
      std::string ext = lower(e.path().extension().string());
      if (!ext.empty() && part_extensions().count(ext.substr(1))) { part = true; break; }
    }
    if (!part)
      throw InputError(product_dir + ": not a product directory: no product.json and no part file (STEP, STL, OBJ, "
                       "PLY, glTF, 3MF, ...) in it");
  }
  fs::path prod = fs::weakly_canonical(fs::absolute(product_dir));
  fs::path out = fs::weakly_canonical(fs::absolute(out_dir));
  if (is_inside(out, prod))
    throw InputError(out_dir + ": the output directory is inside the product directory " + product_dir +
                     " (its files would become parts of the product): choose one outside it, e.g. asmplan run " +
                     product_dir + " -o " + default_out_dir(product_dir));
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) throw InputError(out_dir + ": exists and is not a directory");
}

// Takes the lock of OUT (flock on OUT/.asmplan-lock, released by the kernel when the run ends or is
// killed) and returns its descriptor. While another run holds it, waits up to `wait_s` seconds (0: not
// at all), saying so every 2 s through `say`, then refuses with InputError (exit 2).
namespace {

int lock_out_dir(const std::string& out, double wait_s, const std::function<void(const std::string&)>& say) {
  std::string lock_path = (fs::path(out) / ".asmplan-lock").string();
  int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0 && (errno == EACCES || errno == EROFS || errno == EPERM))
    throw InputError(out + ": the output directory is not writable (" + std::strerror(errno) + "): choose another with -o");
  if (fd < 0) throw InputError(lock_path + ": cannot create the lock file: " + std::strerror(errno));
  const auto t0 = std::chrono::steady_clock::now();
  double next_line = 0;
  for (;;) {
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return fd;
    if (errno != EWOULDBLOCK && errno != EINTR) {
      int e = errno;
      ::close(fd);
      throw InputError(lock_path + ": cannot lock: " + std::strerror(e));
    }
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (waited >= wait_s) {
      ::close(fd);
      throw InputError(out + ": another asmplan run is using this output directory" +
                       (wait_s > 0 ? " (waited " + std::to_string(static_cast<long>(std::lround(waited))) + " s; --wait)"
                                   : std::string(" (asmplan run --wait SECONDS waits for it)")));
    }
    if (waited >= next_line) {
      say("asmplan: " + out + ": another asmplan run is using this output directory; waiting (" +
          std::to_string(static_cast<long>(waited)) + " of " + std::to_string(static_cast<long>(std::ceil(wait_s))) + " s)\n");
      next_line += 2;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

// One run of the pipeline: its settings, its result so far, its messages and progress.
struct Run {
  const RunSettings& s;
  RunResult& r;
  const std::string out, product_name, bin;
  const std::chrono::steady_clock::time_point t_start;
  // Progress: a ticker line (or bar) whenever stderr has been quiet for 1.5 s, e.g. between stages; the
  // stages' own output passes through it. On a terminal the stages draw bars too (ASMPLAN_PROGRESS=bar:
  // their stderr is our pipe, not the terminal).
  Progress progress;
  const bool bars;

  Run(const RunSettings& settings, RunResult& result, std::string product, std::string bin_dir,
      std::chrono::steady_clock::time_point start)
      : s(settings), r(result), out(result.out_dir), product_name(std::move(product)), bin(std::move(bin_dir)),
        t_start(start), progress("", settings.verbosity >= 1), bars(progress_bar_wanted()) {}

  void emit(const std::string& text) {
    if (s.verbosity >= 1) progress.echo(text);
    else std::cerr << text << std::flush;
  }
  void say(int level, const std::string& line) {
    if (s.verbosity >= level) emit("asmplan: " + line + "\n");
  }
  // The run's end: its exit code and status, its wall time, OUT/timings.json.
  void finish(int code, const std::string& status) {
    r.exit_code = code;
    r.status = status;
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    try {
      write_json_file((fs::path(out) / "timings.json").string(), timings_json(r, product_name));
    } catch (const std::exception& e) {
      say(0, std::string("cannot write timings.json: ") + e.what());
    }
  }
  // A failed stage: the message (only its first words when the stage's own message is already on
  // stderr, `shown`: an error is printed once), a report marked failed, then finish.
  void fail(const std::string& stage, int code, const std::string& message, const std::vector<std::string>& lines,
            const std::string& shown = "") {
    r.failed_stage = stage;
    r.message = message;
    emit("asmplan: " + (shown.empty() ? message : shown + " (its message is above)") + "\n");
    try {
      write_failure_report(out, product_name, stage, code, message, lines);
      say(1, "report: " + (fs::path(out) / kReportHtml).string() + " (FAILED at stage " + stage + ")");
    } catch (const std::exception& e) {
      emit(std::string("asmplan: cannot write the failure report: ") + e.what() + "\n");
    }
    finish(code, "failed");
  }
  // Interrupted (SIGINT, SIGTERM, SIGHUP) during or before `stage`: its temporaries and its outputs go
  // (a rerun redoes it; nothing left looks current), timings.json says "interrupted", exit 128 + signal.
  void interrupted(const std::string& stage, const std::vector<std::string>& outputs) {
    const int sig = interrupt_signal();
    sweep_leftovers(out);
    std::error_code ec;
    for (const auto& o : outputs) fs::remove(fs::path(out) / o, ec);
    r.failed_stage = stage;
    const char* abbrev = sigabbrev_np(sig);
    r.message = "interrupted (" + (abbrev ? "SIG" + std::string(abbrev) : "signal " + std::to_string(sig)) + ") at stage " + stage +
                ": rerun the same command to resume (the stages before it are kept)";
    emit("asmplan: " + r.message + "\n");
    finish(128 + sig, "interrupted");
  }
};

// The first stage --force or --from reruns (the number of stages: none).
int first_forced_stage(const RunSettings& s) {
  int forced_from = static_cast<int>(stage_names().size());
  if (s.force) forced_from = 0;
  if (!s.from.empty()) {
    int k = stage_index(s.from);
    if (k < 0) throw InputError("--from " + s.from + ": not a stage (import, contacts, plan, render, report)");
    forced_from = std::min(forced_from, k);
  }
  return forced_from;
}

// The stage's extra arguments: the plan options of `asmplan run`, then -X STAGE:ARG.
std::vector<std::string> stage_extra_args(const RunSettings& s, const Stage& st) {
  std::vector<std::string> extra;
  if (st.name == "plan" && !s.strategy.empty()) extra.push_back("--strategy=" + s.strategy);
  if (st.name == "plan" && !s.time_limit.empty()) extra.push_back("--time-limit=" + s.time_limit);
  if (st.name == "plan" && !s.objective.empty()) extra.push_back("--objective=" + s.objective);
  if (st.name == "plan" && !s.search_budget.empty()) extra.push_back("--search-budget=" + s.search_budget);
  if (auto it = s.stage_args.find(st.name); it != s.stage_args.end()) extra.insert(extra.end(), it->second.begin(), it->second.end());
  return extra;
}

// The cache key: the stage's executable, its extra arguments, and the content of every input.
std::string stage_key(const Run& run, const Stage& st, const std::string& exe_path, const std::vector<std::string>& extra) {
  const std::string& out = run.out;
  KeyBuilder kb;
  kb.add("stage", st.name).add_file("exe", exe_path);
  for (const auto& a : extra) kb.add("arg", a);
  if (st.name == "import") kb.add_tree("product", run.s.product_dir);
  for (const auto& in : st.inputs) kb.add_file(in, (fs::path(out) / in).string());
  if (st.name == "report") {
    kb.add_file("asmplan-plan", (fs::path(run.bin) / "asmplan-plan").string());   // --blocking
    for (const auto& o : render_outputs(out)) kb.add_file(o, (fs::path(out) / o).string());
  }
  return kb.key();
}

// How a stage that ran ended: its exit code, its last stderr lines, and on failure its meaningful words
// (error_summary).
struct StageRun {
  int code = 0;
  bool signalled = false;   // the child was killed by a signal
  std::vector<std::string> lines;
  std::string what;
};

// The report stage, in process; its CPU time and the driver's peak memory into t.
StageRun run_report_stage(Run& run, const std::string& tag, StageTiming& t) {
  StageRun sr;
  run.say(2, tag + ": writing " + (fs::path(run.out) / kReportHtml).string());
  rusage before{};
  ::getrusage(RUSAGE_SELF, &before);
  try {
    ReportSettings rs{run.out, run.bin, run.s.verbosity};
    if (auto it = run.s.stage_args.find("report"); it != run.s.stage_args.end())
      for (const auto& a : it->second)   // -X report:--blocking-timeout=SECONDS (checked by the command line)
        if (a.rfind("--blocking-timeout=", 0) == 0) rs.blocking_timeout_s = std::stod(a.substr(19));
    sr.code = write_report(rs) == "complete" ? kExitOk : kExitInfeasible;
  } catch (const InputError& e) {
    sr.code = kExitInput;
    sr.lines = {e.what()};
    run.emit(std::string("asmplan-report: ") + e.what() + "\n");
  } catch (const std::exception& e) {
    sr.code = kExitInternal;
    sr.lines = {e.what()};
    run.emit(std::string("asmplan-report: internal error: ") + e.what() + "\n");
  }
  rusage after{};
  ::getrusage(RUSAGE_SELF, &after);
  t.user_s = (after.ru_utime.tv_sec - before.ru_utime.tv_sec) + 1e-6 * (after.ru_utime.tv_usec - before.ru_utime.tv_usec);
  t.sys_s = (after.ru_stime.tv_sec - before.ru_stime.tv_sec) + 1e-6 * (after.ru_stime.tv_usec - before.ru_stime.tv_usec);
  t.max_rss_kb = after.ru_maxrss;   // the driver's own peak (it includes nothing of the children)
  return sr;
}

// A stage executable as a child process, its stderr passed through; its CPU time and peak memory into t.
StageRun run_stage_child(Run& run, const Stage& st, const std::string& exe_path, const std::vector<std::string>& extra,
                         const std::string& tag, StageTiming& t) {
  const RunSettings& s = run.s;
  StageRun sr;
  std::vector<std::string> argv = {exe_path};
  if (st.name == "import") argv.insert(argv.end(), {s.product_dir, "-o", run.out});
  else argv.push_back(run.out);
  if (s.verbosity == 0) argv.push_back("-q");
  if (s.verbosity >= 2) argv.push_back("-v");
  argv.insert(argv.end(), extra.begin(), extra.end());
  run.say(2, tag + ": " + shell_quote(argv));
  ChildOptions co;
  co.tee_stderr = true;
  if (s.verbosity >= 1) co.on_stderr = [&run](const std::string& text) { run.progress.echo(text); };
  if (run.bars) co.env.push_back("ASMPLAN_PROGRESS=bar");
  ChildResult cr = run_child(argv, co);
  sr.code = cr.exit_code;
  sr.lines = error_lines(cr.last_err_lines, cr.first_error_line);
  sr.what = error_summary(cr.last_err_lines, cr.first_error_line);
  t.user_s = cr.user_s;
  t.sys_s = cr.sys_s;
  t.max_rss_kb = cr.max_rss_kb;
  if (cr.signal) {
    sr.signalled = true;
    std::string killed = "killed by signal " + std::to_string(cr.signal) + " (" + strsignal(cr.signal) + ")";
    sr.lines.push_back(killed);
    sr.what = killed + (sr.what.empty() ? "" : "; before that: " + sr.what);
  }
  return sr;
}

// What the stage loop carries from stage to stage.
struct StageLoop {
  Cache cache;
  int forced_from = 0;
  bool report_invalidated = false;
  int plan_exit = 0;
  std::string plan_status = "complete";
};

// A stage that ran and exited with an accepted code: its outputs hashed into the cache, and checked.
bool record_stage(Run& run, StageLoop& loop, const Stage& st, const std::string& key, int code,
                  const std::vector<std::string>& lines) {
  const std::string& out = run.out;
  std::error_code ec;
  CacheEntry ce;
  ce.key = key;
  ce.exit_code = code;
  ce.outputs = hash_outputs(out, st.name == "render" ? render_outputs(out) : st.outputs);
  for (const auto& p : st.outputs)
    if (ce.outputs.count(p) ? ce.outputs[p] == "missing" : !fs::is_regular_file(fs::path(out) / p, ec)) {
      run.fail(st.name, kExitInternal, "stage " + st.name + " exited " + std::to_string(code) + " but did not write " + p, lines);
      return false;
    }
  loop.cache.stages[st.name] = ce;
  write_cache(out, loop.cache);
  return true;
}

// Stage i: skipped when its cache key and outputs are unchanged, else run and recorded. False when it
// failed (run.fail has finished the run).
bool run_stage(Run& run, StageLoop& loop, const std::vector<Stage>& all, int i) {
  const std::string& out = run.out;
  const int total = static_cast<int>(all.size());
  std::error_code ec;
  const Stage& st = all[i];
  if (interrupt_signal()) {   // between two stages: nothing of this one was written
    run.interrupted(st.name, {});
    return false;
  }
  std::string tag = "[" + std::to_string(i + 1) + "/" + std::to_string(total) + "] " + st.name;
  StageTiming t;
  t.stage = st.name;
  auto t0 = std::chrono::steady_clock::now();
  std::string exe_path = st.exe.empty() ? self_exe() : (fs::path(run.bin) / st.exe).string();
  if (!st.exe.empty() && !fs::is_regular_file(exe_path, ec)) {
    run.fail(st.name, kExitInternal,
             "stage " + st.name + ": the executable " + exe_path + " is missing (build it: cmake --build BUILD --target " +
                 st.exe + ")",
             {});
    return false;
  }
  run.progress.set("[" + std::to_string(i + 1) + "/" + std::to_string(total) + "] " + st.name);
  std::vector<std::string> extra = stage_extra_args(run.s, st);
  std::string key;
  try {
    key = stage_key(run, st, exe_path, extra);
  } catch (const InputError& e) {
    run.fail(st.name, kExitInput, "stage " + st.name + ": cannot read its inputs: " + e.what(), {});
    return false;
  }
  auto cached = loop.cache.stages.find(st.name);
  const CacheEntry* entry = cached == loop.cache.stages.end() ? nullptr : &cached->second;
  if (i < loop.forced_from && cache_hit(entry, key, out)) {
    t.ran = false;
    t.exit_code = entry->exit_code;
    t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (st.name == "plan") {
      loop.plan_exit = entry->exit_code;
      loop.plan_status = read_plan_status(out, loop.plan_exit);
    }
    run.say(1, tag + ": unchanged, skipped" + (entry->exit_code ? " (exit " + std::to_string(entry->exit_code) + ")" : ""));
    run.r.timings.push_back(t);
    return true;
  }

  // This stage runs: a report from an earlier run no longer describes what is in OUT.
  if (!loop.report_invalidated) {
    fs::remove(fs::path(out) / kReportHtml, ec);
    fs::remove(fs::path(out) / kReportJson, ec);
    fs::remove_all(fs::path(out) / "viewer", ec);   // the report's 3D view (steps-glb.js): as stale as the page
    loop.cache.stages.erase("report");
    loop.report_invalidated = true;
  }
  loop.cache.stages.erase(st.name);
  write_cache(out, loop.cache);

  StageRun sr = st.exe.empty() ? run_report_stage(run, tag, t) : run_stage_child(run, st, exe_path, extra, tag, t);
  const int code = sr.code;
  t.ran = true;
  t.exit_code = code;
  t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.r.timings.push_back(t);
  if (interrupt_signal()) {
    run.interrupted(st.name, st.name == "render" ? render_outputs(out) : st.outputs);
    return false;
  }
  if (!st.ok_codes.count(code)) {
    if (sr.what.empty()) sr.what = error_summary(sr.lines);
    std::string head = "stage " + st.name + " failed with exit status " + std::to_string(code);
    // The stage's stderr passed through: its message is on the screen already (not a signal's).
    bool shown = !sr.lines.empty() && !sr.signalled;
    if (sr.signalled) {   // killed (kill -KILL, the OOM killer): its temporaries and outputs go, as on Ctrl-C
      sweep_leftovers(out);
      for (const auto& o : st.name == "render" ? render_outputs(out) : st.outputs) fs::remove(fs::path(out) / o, ec);
    }
    run.fail(st.name, code == 0 ? kExitInternal : code, head + (sr.what.empty() ? "" : ": " + sr.what), sr.lines,
             shown ? head : "");
    return false;
  }
  if (st.name == "plan") {
    loop.plan_exit = code;
    loop.plan_status = read_plan_status(out, code);
  }
  if (!record_stage(run, loop, st, key, code, sr.lines)) return false;
  std::string extra_note = st.name == "plan" && loop.plan_status != "complete" ? ", " + loop.plan_status : "";
  run.say(1, tag + ": done in " + fmt("%.2f s", t.wall_s) + ", peak " + fmt_mb(t.max_rss_kb) + extra_note);
  return true;
}

}  // namespace

RunResult run_pipeline(const RunSettings& s) {
  auto t_start = std::chrono::steady_clock::now();
  RunResult r;
  r.out_dir = s.out_dir.empty() ? default_out_dir(s.product_dir) : s.out_dir;
  const std::string out = r.out_dir;
  fs::path product_path = fs::weakly_canonical(fs::absolute(s.product_dir));
  if (product_path.filename().empty()) product_path = product_path.parent_path();
  std::string product_name = product_path.filename().string();
  std::string bin = s.bin_dir.empty() ? self_dir() : s.bin_dir;
  Run run(s, r, product_name, bin, t_start);

  StageLoop loop;
  loop.forced_from = first_forced_stage(s);
  if (!s.strategy.empty() && s.strategy != "linear" && s.strategy != "balanced")
    throw InputError("--strategy " + s.strategy + ": expected linear or balanced");
  check_time_limit(s.time_limit);
  check_run_dirs(s.product_dir, out);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError(out + ": cannot create the output directory: " + ec.message());

  // One run per work directory at a time: a second one would race on the same files.
  int lock_fd = lock_out_dir(out, s.wait_s, [&](const std::string& line) { if (s.verbosity >= 1) run.emit(line); });
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); }   // closing releases the lock
  } unlock{lock_fd};

  sweep_leftovers(out);
  InterruptGuard interrupts;   // Ctrl-C: the running stage ends, then interrupted() tidies up
  loop.cache = read_cache(out);
  auto all = stages();
  for (int i = 0; i < static_cast<int>(all.size()); ++i)
    if (!run_stage(run, loop, all, i)) return r;
  // The plan's own status decides: complete 0; partial or infeasible 3 (the plan is not complete).
  const std::string status = loop.plan_status;
  run.finish(status == "complete" ? kExitOk : kExitInfeasible, status);
  std::string caveat;   // settings.interference "warn": a complete plan that went through interferences
  try {
    json rep = read_json_file((fs::path(out) / kReportJson).string());
    if (int n = rep.value("ignored_interferences", 0))
      caveat = ", IGNORING " + std::to_string(n) + (n == 1 ? " interference" : " interferences") + " (settings.interference warn; asmplan verify " + out + ")";
  } catch (const std::exception&) {
  }
  run.say(1, "report: " + (fs::path(out) / kReportHtml).string() + " (" + status + caveat + ", " + fmt("%.2f s", r.wall_s) + ")");
  return r;
}

}  // namespace asmplan
