// The plan stage (paper, 5-8): reads the work files, plans by disassembly over the NDBG with the extended
// translational sweep (contacts/sweep.h) as the geometric check, writes OUT/plan.json; also prints
// extended or infinitesimal DBGs, and verifies a plan. The phases: reading, verify, blocking, planning.
#include "pipeline/plan_stage.h"
#include "pipeline/metrics.h"

#include "motion/motion.h"
#include "geom/near_sweep.h"
#include "geom/overlap.h"
#include "geom/sweep.h"
#include "core/error.h"
#include "core/plan_check.h"
#include "pipeline/plan_replay.h"
#include "pipeline/open_sweeps.h"
#include "pipeline/plan_tolerance.h"
#include "core/io.h"
#include "constraints/constraints.h"
#include "constraints/stability.h"
#include "ndbg/ndbg.h"
#include "core/progress.h"
#include "ndbg/verify.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <atomic>
#include <future>
#include <thread>
#include <map>
#include <set>
#include <iostream>
#include <sstream>
#include <sys/resource.h>
#include <ctime>

namespace asmplan {

namespace {

Vec3 parse_direction(const std::string& s) {
  std::stringstream ss(s);
  ss.imbue(std::locale::classic());
  Vec3 d;
  char c1 = 0, c2 = 0;
  if (!(ss >> d.x() >> c1 >> d.y() >> c2 >> d.z()) || c1 != ',' || c2 != ',' || !(ss >> std::ws).eof())
    throw InputError("--blocking: expected a direction X,Y,Z (e.g. 1,0,0), got \"" + s + "\"");
  if (!(d.norm() > 1e-12) || !std::isfinite(d.norm()))
    throw InputError("--blocking: the direction \"" + s + "\" has no length");
  return d.normalized();
}

double resolve_tol(const PlanStageOptions& o, const Assembly& a, const ContactSet* c) {
  double tol = o.tolerance > 0 ? o.tolerance : (c && c->tolerance > 0 ? c->tolerance : a.tolerance);
  if (!(tol > 0) || !std::isfinite(tol))
    throw InputError(o.work_dir + "/" + kAssemblyFile + ": no positive contact tolerance (tolerance = " +
                     std::to_string(tol) + "); pass --tolerance");
  return tol;
}

// JSON with objects and arrays of objects indented, arrays of scalars on one line: a deep assembly tree
// (a linear plan of n parts is n levels deep) stays O(n^2) characters instead of O(n^3).
void pretty(const json& j, int depth, std::string& out) {
  auto pad = [&](int d) { out += '\n'; out.append(static_cast<std::size_t>(2 * std::min(d, 40)), ' '); };
  if (j.is_object()) {
    if (j.empty()) { out += "{}"; return; }
    out += '{';
    bool first = true;
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!first) out += ',';
      first = false;
      pad(depth + 1);
      out += json(it.key()).dump() + ": ";
      pretty(it.value(), depth + 1, out);
    }
    pad(depth);
    out += '}';
  } else if (j.is_array()) {
    bool scalars = true;
    for (const auto& e : j)
      if (e.is_structured()) scalars = false;
    if (scalars) { out += j.dump(); return; }
    out += '[';
    for (std::size_t k = 0; k < j.size(); ++k) {
      if (k) out += ',';
      pad(depth + 1);
      pretty(j[k], depth + 1, out);
    }
    pad(depth);
    out += ']';
  } else {
    out += j.dump();
  }
}

double cpu_seconds() {
  struct rusage r;
  getrusage(RUSAGE_SELF, &r);
  return r.ru_utime.tv_sec + r.ru_stime.tv_sec + 1e-6 * (r.ru_utime.tv_usec + r.ru_stime.tv_usec);
}

double thread_cpu_seconds() {   // this thread's CPU time, as StabilityCheck counts its calls
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// One line on stability (issue 14): steps needing holds, tests computed, LPs solved, and the CPU time of
// all of it (the model, every test of the search and of the post-pass) against the stage's so far.
std::string stability_summary(const Plan& plan, const constraints::StabilityCheck& st, double model_s, double search_s,
                              double post_s) {
  long held = 0;
  for (const auto& step : plan.steps) held += !step.stable;
  double all = model_s + search_s + post_s, stage = cpu_seconds();
  return "stability: " + std::to_string(held) + " of " + std::to_string(plan.steps.size()) + " steps need holding; " +
         std::to_string(st.computed()) + " subassemblies tested in " + std::to_string(st.calls()) + " queries, " +
         std::to_string(st.lps()) + " LPs, " + std::to_string(st.chained()) + " by updating the last certificate (" + std::to_string(st.builds()) + " built), " + fmt("%.3f", all) + " s CPU (model " + fmt("%.3f", model_s) + ", search " +
         fmt("%.3f", search_s) + ", post-pass " + fmt("%.3f", post_s) + ") of " + fmt("%.3f", stage) +
         " s CPU so far in the stage (" + fmt("%.1f", stage > 0 ? 100 * all / stage : 0.0) + " %)";
}

// One thread of work ahead, stopped (its function reads `stop`) and joined by finish() or the destructor.
struct Background {
  std::atomic<bool> stop{false};
  std::thread thread;
  template <class F>
  void run(F f) { thread = std::thread(std::move(f)); }
  void finish() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
  ~Background() { finish(); }
};

std::string path_in(const PlanStageOptions& o, const char* f) { return (std::filesystem::path(o.work_dir) / f).string(); }

// The stage's clock and voice: its start and deadline (--time-limit), the progress ticker, the lines.
struct StageClock {
  std::chrono::steady_clock::time_point t0, deadline;
  Progress progress;
  bool quiet;
  explicit StageClock(const PlanStageOptions& o)
      : t0(std::chrono::steady_clock::now()),
        deadline(o.time_limit > 0 ? t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                              std::chrono::duration<double>(o.time_limit))
                                  : std::chrono::steady_clock::time_point::max()),
        progress("plan", !o.quiet),
        quiet(o.quiet) {
    progress.set("reading the work files");
  }
  void say(const std::string& s) {
    if (!quiet) progress.line(s);
  }
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
  std::string since() const {   // wall time and peak memory so far
    struct rusage r;
    getrusage(RUSAGE_SELF, &r);
    char b[96];
    std::snprintf(b, sizeof b, "%.3f s, peak %.1f MB", seconds(), r.ru_maxrss / 1024.0);
    return std::string(b);
  }
};

// The work files. The mesh store (the largest file) is read on a second thread while contacts.json is
// parsed; errors are reported in the sequential order: the mesh store's before contacts.json's.
// Planning also analyses the parts' shapes there (fastener detection needs only the meshes).
struct WorkFiles {
  const PlanStageOptions& o;
  Assembly a;
  constraints::ShapeCache shapes;
  std::future<std::vector<Mesh>> meshes_later;
  std::vector<Mesh> meshes;
  std::vector<std::string> names;

  WorkFiles(const PlanStageOptions& options, bool planning)
      : o(options), a(assembly_from_json(read_json_file(path_in(o, kAssemblyFile)), path_in(o, kAssemblyFile))) {
    meshes_later = std::async(std::launch::async, [this, planning] {
      std::vector<Mesh> m = read_mesh_store(path_in(o, kMeshStoreFile), a);
      if (planning && m.size() == a.parts.size()) shapes = constraints::precompute_shapes(a, m);
      return m;
    });
    for (const auto& p : a.parts) names.push_back(p.name);
  }
  WorkFiles(const WorkFiles&) = delete;
  WorkFiles& operator=(const WorkFiles&) = delete;

  // contacts.json (when `optional`, only if it exists: *have says), then the meshes.
  ContactSet contacts_then_meshes(bool optional, bool* have) {
    ContactSet c;
    std::exception_ptr error;
    try {
      bool exists = !optional || std::filesystem::exists(path_in(o, kContactsFile));
      if (have) *have = exists;
      if (exists) c = contacts_from_json(read_json_file(path_in(o, kContactsFile)), path_in(o, kContactsFile), a);
    } catch (...) {
      error = std::current_exception();
    }
    meshes = meshes_later.get();
    if (error) std::rethrow_exception(error);
    return c;
  }
  // Runs f; if it throws, waits for the mesh store first (its error comes first, as read in sequence).
  template <class F>
  auto before_meshes(const F& f) {
    try {
      return f();
    } catch (...) {
      std::exception_ptr error = std::current_exception();
      if (meshes_later.valid()) meshes = meshes_later.get();
      std::rethrow_exception(error);
    }
  }
};

// --verify: replays plan.json from the assembled product with the replay that every written plan passed.
int verify_plan_file(const PlanStageOptions& o, WorkFiles& files) {
  const std::vector<Mesh>& meshes = files.meshes;
  Plan plan = files.before_meshes([&] { return plan_from_json(read_json_file(path_in(o, kPlanFile)), path_in(o, kPlanFile)); });
  bool have_c = false;
  ContactSet c = files.contacts_then_meshes(true, &have_c);
  double tol = resolve_tol(o, files.a, have_c ? &c : nullptr);
  // The replay of geom/replay.h: no planner state, no sweep shortcut of the search (docs/blocking-rule.md).
  ndbg::VerifyReport r = replay_plan(plan, files.names, meshes, tol, insertion_pairs(plan, c), replay_threads());
  for (const auto& v : r.violations) std::printf("violation: %s\n", v.c_str());
  std::printf("verify: %d steps replayed, %ld pair sweeps, %zu violations\n", r.steps_checked, r.pair_sweeps,
              r.violations.size());
  return r.violations.empty() ? kExitOk : kExitViolations;
}

// --blocking X,Y,Z: the extended DBG along it (or, --infinitesimal, the infinitesimal one) on stdout.
int print_blocking_graph(const PlanStageOptions& o, WorkFiles& files) {
  const Assembly& a = files.a;
  Vec3 d = files.before_meshes([&] { return parse_direction(o.blocking); });
  std::vector<std::pair<int, int>> arcs;
  if (o.infinitesimal) {
    ContactSet c = files.contacts_then_meshes(false, nullptr);
    ndbg::Problem p = ndbg::make_problem(a, c);
    // Weak (edge and point) constraints count only where the short sweep confirms them.
    NearSweep near(files.meshes, resolve_tol(o, a, &c), &c);
    ndbg::Digraph g = ndbg::infinitesimal_dbg(p, d, [&](int i, int j, const Vec3& e) { return near.blocked(i, j, e); });
    for (int i = 0; i < p.size(); ++i)
      for (int j : g[i]) arcs.push_back({i, j});
  } else {
    bool have_c = false;
    ContactSet c = files.contacts_then_meshes(true, &have_c);
    SweepIndex index(files.meshes, resolve_tol(o, a, have_c ? &c : nullptr));
    arcs = index.extended_dbg(d);
  }
  json nodes = json::array(), links = json::array();
  for (const auto& n : files.names) nodes.push_back({{"name", n}});
  for (auto [i, j] : arcs) links.push_back({{"source", files.names[i]}, {"target", files.names[j]}});
  std::cout << json{{"nodes", nodes}, {"links", links}}.dump() << "\n";
  return kExitOk;
}

// The constraints stage (paper, 8): rules, fasteners, tool access, connectivity, as hooks of the search.
ndbg::Hooks constraint_hooks(WorkFiles& files, const ContactSet& c, SweepIndex& index, constraints::ConstraintsInfo& info) {
  constraints::ConstraintOptions copt;
  copt.sweeps = &index;
  copt.shapes = &files.shapes;
  return constraints::make_hooks(files.a, files.meshes, c, constraints::builtin_tool_library(), &info, copt);
}

// Insertions that no fastener claims (contacts.json, issue 22): the host goes in before the part inserted into
// it when that part has one host (a pin in a housing, a peg in a chassis); a part inserted into several hosts
// (a dowel between two plates) is ordered by its blocking constraints alone (ndbg::make_problem).
void insertion_order(const ContactSet& c, ndbg::Hooks& hooks) {
  std::map<int, std::vector<int>> hosts;
  for (const auto& x : c.interferences)
    if (x.inserted >= 0) hosts[x.inserted].push_back(x.host());
  for (const auto& [part, into] : hosts) {
    if (into.size() != 1) continue;
    std::pair<int, int> rule(into.front(), part), reverse(part, into.front());
    if (std::find(hooks.precedence.begin(), hooks.precedence.end(), reverse) == hooks.precedence.end())
      hooks.precedence.push_back(rule);
  }
}

// The blocking constraints of the contacts (paper, 5) once the fasteners' insertions are taken out: a
// fastener's interference with what it fastens is its insertion (threading, pressing), not a joint. The other
// insertions become constraints and an order (insertion_order); an overlap that no insertion explains is
// joined under the policy "join", with one warning naming the pair and the depth.
ndbg::Problem blocking_problem(const Assembly& a, ContactSet& c, constraints::ConstraintsInfo& info, ndbg::Hooks& hooks) {
  auto inserted = [&](const Interference& x) {
    for (const auto& y : info.insertions)
      if (y.a == x.a && y.b == x.b) return true;
    return false;
  };
  c.interferences.erase(std::remove_if(c.interferences.begin(), c.interferences.end(), inserted), c.interferences.end());
  for (const auto& x : c.interferences) {
    if (x.coincident) info.warnings.push_back(coincident_warning(x));   // a duplicate (geom/overlap.h): say so
    else if (x.is_sealed())
      info.warnings.push_back((x.sealed == x.a ? x.a_name : x.b_name) + " lies in a closed void of " + (x.sealed == x.a ? x.b_name : x.a_name) +
                              " (moulded or sealed in): no motion takes it out; joined, planned as one rigid unit");
    else if (x.inserted < 0 && c.interference_policy == "join")
      info.warnings.push_back(x.a_name + " and " + x.b_name + " overlap by " + fmt("%.3g", x.depth) +
                              " mm and no straight insertion explains it: joined, planned as one rigid unit");
  }
  insertion_order(c, hooks);
  return ndbg::make_problem(a, c);
}

std::string problem_summary(const Assembly& a, const ndbg::Problem& problem, double tol) {
  std::size_t weak = 0;
  for (const auto& k : problem.constraints) weak += k.weak;
  return std::to_string(a.parts.size()) + " parts, " + std::to_string(problem.constraints.size()) +
         " blocking constraints (" + std::to_string(weak) + " weak: edge and point contacts) in " +
         std::to_string(problem.normals.size()) + " normal clusters, tol " +
         std::to_string(tol) + " mm";
}

// The geometric check of the search: the extended sweeps of `index` (paper, 6).
ndbg::ExtendedCheck extended_check(SweepIndex& index) {
  ndbg::ExtendedCheck check;
  check.hits = [&index](int i, const Vec3& d) { return index.hits(i, d); };
  check.detail = [&index](int i, int j, const Vec3& d, double& dist, Vec3& at) {
    SweepHit h = index.hit(i, j, d);
    dist = h.distance;
    at = h.at;
    return h.hit;
  };
  check.sweeps = [&index] { return index.pair_sweeps(); };
  return check;
}

// The proof of a path query that no motion exists, in part names (docs/plan-json.md: a proof): sealed in a
// closed shell of one part (geom/cavity.h), or shut in by one part's shells or by several parts together
// (motion/seal.cpp: every staying part that bounds the region is named).
std::string sealed_reason(const Assembly& a, const PathResult& r) {
  const std::string& x = a.parts[r.sealed].name;
  if (r.sealers.empty())
    return "no path: " + x + " is sealed in a closed shell of " + a.parts[r.sealer].name +
           " (a point deep inside it lies inside that shell: every motion apart goes through " + a.parts[r.sealer].name + ")";
  if (r.sealers.size() == 1)
    return "no path: " + x + " is sealed in " + a.parts[r.sealer].name + " (its surfaces shut " + x +
           " in: no motion takes it out)";
  std::vector<std::string> names;
  for (int k : r.sealers) names.push_back(a.parts[k].name);
  std::string list = names.front();
  for (std::size_t i = 1; i < names.size(); ++i) list += (i + 1 == names.size() ? " and " : ", ") + names[i];
  return "no path: " + x + " is sealed in by the union of " + list + " (together they shut " + x +
         " in: no motion takes it out)";
}

// Rotations and paths (issue 12): the motion scene is built on the first query only, so products that
// translations solve pay nothing for it.
void use_motions(ndbg::ExtendedCheck& check, std::unique_ptr<MotionScene>& scene, const std::vector<Mesh>& meshes,
                 double tol, const Assembly& a) {
  auto motion_scene = [&scene, &meshes, tol]() -> MotionScene& {
    if (!scene) scene = std::make_unique<MotionScene>(meshes, tol);
    return *scene;
  };
  check.motion.collisions = [motion_scene](const ndbg::PartSet& mv, const ndbg::PartSet& st, const std::vector<Pose>& path) {
    return motion_scene().path_collisions(mv, st, path);
  };
  check.motion.find_path = [motion_scene, &a](const ndbg::PartSet& mv, const ndbg::PartSet& st, double budget,
                                              std::vector<Pose>& path, std::string& why) {
    PathResult r = motion_scene().find_path(mv, st, budget);
    path = r.path;
    why = r.found ? r.shape : r.why;
    if (r.sealed >= 0) why = sealed_reason(a, r);
    return r.found;
  };
  check.motion.principal = [motion_scene](const ndbg::PartSet& mv, Vec3& centroid, Mat3& axes) {
    return motion_scene().principal(mv, centroid, axes);
  };
  check.motion.turn_angles = [motion_scene](const ndbg::PartSet& mv, const ndbg::PartSet& st, const Vec3& axis) {
    return motion_scene().turn_angles(mv, st, axis);
  };
}

ndbg::PlanSettings plan_settings(const PlanStageOptions& o, StageClock& clock, const ndbg::Objective& objective) {
  ndbg::PlanSettings s;
  s.strategy = o.strategy;
  s.verbose = o.quiet ? 0 : 1 + o.verbose;
  s.time_limit = o.time_limit;
  s.deadline = clock.deadline;
  s.objective = objective;
  s.search_budget = o.search_budget;
  s.max_operations = o.search_operations;
  if (o.motion_budget_s >= 0) s.motion_budget_s = o.motion_budget_s;
  if (o.path_budget_s >= 0) s.path_budget_s = o.path_budget_s;
  s.stop = o.stop;
  s.progress = [&clock](const std::string& what, long done, long total) { clock.progress.set(what, done, total); };
  return s;
}

// The closing lines: counts, time and memory, the file, the search, the limits, the locked groups.
void say_plan_result(const PlanStageOptions& o, StageClock& clock, const Plan& plan) {
  double secs = clock.seconds();
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  std::size_t locked = 0, unsplit = 0, joined = 0;   // a limit's cut is no lock, nor a joined unit
  for (const auto& l : distinct_locked(plan)) ++(cut_by_limit(plan, l) ? unsplit : joined_unit(l) ? joined : locked);
  std::string groups = std::to_string(locked) + " locked";
  if (unsplit) groups += ", " + std::to_string(unsplit) + " not taken apart (a limit)";
  if (joined) groups += ", " + std::to_string(joined) + " joined";
  char buf[320];
  std::snprintf(buf, sizeof buf, "%s: %zu steps, %s, %ld directions evaluated, %ld sweeps, %.3f s, peak %.1f MB",
                plan.status.c_str(), plan.steps.size(), groups.c_str(), plan.directions_evaluated, plan.sweeps,
                secs, ru.ru_maxrss / 1024.0);
  clock.say(buf);
  clock.say("wrote " + path_in(o, kPlanFile));
  if (plan.search.searched)
    clock.say("search: " + std::to_string(plan.search.subassemblies) + " subassemblies, " + std::to_string(plan.search.splits) +
              " splits, cost " + fmt("%g", plan.search.cost) + " (first plan " + fmt("%g", plan.search.first_cost) + ", " +
              plan.search.objective + ")");
  for (const auto& l : plan.limits) clock.say("limit: " + l.search + ": " + l.detail);
  if (plan.status != "complete")
    for (const auto& l : plan.locked) clock.say((cut_by_limit(plan, l) ? "not taken apart: " : "locked: ") + l.reason);
}

// Plans (paper, 5-7) under the constraints' hooks (8) and the stability model (issue 14), writes plan.json.
// The last act before plan.json (issue 21): the replay of every step (geom/replay.h); a step it rejects is
// unplanned (its parts locked, the collision named). Then the plan must pass the checks that render and
// report apply when they read it (core/plan_check.h): a failure there is a bug of this stage (exit 70).
void replay_before_writing(StageClock& clock, const WorkFiles& files, const ContactSet& c, double tol, Plan& plan) {
  clock.progress.set("replaying the plan (" + std::to_string(plan.steps.size()) + " steps)");
  double t0 = clock.seconds(), cpu0 = static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
  int threads = replay_threads();
  ndbg::VerifyReport r = replay_plan(plan, files.names, files.meshes, tol, insertion_pairs(plan, c), threads);
  clock.say("replay: " + std::to_string(r.steps_checked) + " steps, " + std::to_string(r.pair_sweeps) + " pair sweeps, " +
            std::to_string(r.path_poses) + " path poses, " + std::to_string(r.colliding.size()) + " rejected, " +
            fmt("%.2f", clock.seconds() - t0) + " s on " + std::to_string(threads) + " thread(s), " +
            fmt("%.2f", static_cast<double>(std::clock()) / CLOCKS_PER_SEC - cpu0) + " s CPU");
  for (const auto& [step, why] : r.colliding) clock.say("replay: rejected " + why);
  int removed = unplan_steps(plan, r.colliding);
  if (removed) clock.say("replay: " + std::to_string(removed) + " step(s) unplanned; the plan is " + plan.status);
  try {
    validate_plan(files.a, plan, "the plan about to be written");
  } catch (const InputError& e) {
    throw std::logic_error(std::string("asmplan-plan made a plan that its readers would reject (a bug; please report "
                                       "it with the work directory): ") + e.what());
  }
}

int plan_and_write(const PlanStageOptions& o, StageClock& clock, const ndbg::Objective& objective, WorkFiles& files) {
  const Assembly& a = files.a;
  const std::vector<Mesh>& meshes = files.meshes;
  ContactSet c = files.contacts_then_meshes(false, nullptr);
  double tol = resolve_tol(o, a, &c);
  if (o.verbose) clock.say("read the work files (" + clock.since() + ")");
  clock.progress.set("building the constraint hooks (fasteners, tools, rules)");
  constraints::ConstraintsInfo info;
  SweepIndex index(meshes, tol);   // the extended sweeps, shared with the fasteners' paths (make_hooks)
  ndbg::Hooks hooks = constraint_hooks(files, c, index, info);
  index.set_deadline(clock.deadline);   // after the hooks: their paths are never cut short
  ContactSet recorded;   // the interferences as read: the replay skips every insertion among them, fasteners' too
  recorded.interferences = c.interferences;
  ndbg::Problem problem = blocking_problem(a, c, info, hooks);
  for (const auto& w : info.warnings) clock.say("warning: " + w);
  if (o.verbose) clock.say("constraint hooks ready (" + clock.since() + ")");
  clock.say(problem_summary(a, problem, tol));

  ndbg::ExtendedCheck check = extended_check(index);
  Plan fitted;   // the fasteners' pairs and the recorded insertions: fits that the replay skips, as here
  fitted.fasteners = info.fasteners;
  OpenSweeps open(meshes, tol, insertion_pairs(fitted, recorded));
  for (const auto& x : recorded.interferences)
    if (x.inserted >= 0) open.fit(x.inserted, x.host(), x.direction);
  use_open_sweeps(check, index, open);   // shells: the replay's sweep too (open_sweeps.h)
  NearSweep near(meshes, tol, &c);   // the weak rule (docs/blocking-rule.md), local to the weak contacts
  ndbg::use_weak_rule(problem, check, [&](int i, int j, const Vec3& d) { return near.blocked(i, j, d); });
  // The second core computes ahead what the search asks first: the fasteners' placements, then the weak
  // contacts' short sweeps (the same answers; stopped and joined when planning is over, or on an error).
  Background ahead;
  ahead.run([&hooks, &near, up = a.up, &stop = ahead.stop] {
    try {   // work ahead only: what fails here the planning thread computes again, and reports
      if (hooks.warm) hooks.warm(stop);
      if (!stop) near.warm(up, stop);
    } catch (...) {
    }
  });
  // Stability under gravity (issue 14, docs/stability.md): memoised by part set, for accepted operations.
  constraints::StabilitySettings stab_settings;
  stab_settings.friction = a.friction;
  double stab_cpu0 = thread_cpu_seconds();
  constraints::StabilityModel stab_model =
      constraints::make_stability_model(a, meshes, c, hooks.fasteners, problem.unit, stab_settings);
  double stab_model_s = thread_cpu_seconds() - stab_cpu0;
  constraints::StabilityCheck stability(&stab_model);
  check.hold = [&](const ndbg::PartSet& S, int base) { return stability(S, base); };
  std::unique_ptr<MotionScene> scene;
  if (!o.no_motions) use_motions(check, scene, meshes, tol, a);
  ndbg::PlanSettings s = plan_settings(o, clock, objective);
  clock.progress.set("planning");
  TolerancePlanner tolerances(a, meshes, tol);   // issue 26 (docs/tolerances.md): inactive without a tolerance
  Plan plan = tolerances.active()
                  ? tolerances.plan(problem, c, hooks, check, s, [&](const std::string& l) { clock.say(l); })
                  : ndbg::plan_assembly(problem, hooks, check, s);
  if (o.verbose && open.any()) clock.say("open parts: " + std::to_string(open.pair_tests()) + " replay sweeps");
  if (o.verbose) clock.say("weak rule: " + std::to_string(near.pair_tests()) + " short sweeps, " + fmt("%.3f", near.seconds()) +
                           " s CPU (" + clock.since() + ")");
  ahead.finish();

  clock.progress.set("stability of the steps");
  double stab_search_s = stability.seconds(), stab_post0 = thread_cpu_seconds();
  constraints::annotate_stability(plan, files.names, stab_model, check.hold);
  clock.say(stability_summary(plan, stability, stab_model_s, stab_search_s, thread_cpu_seconds() - stab_post0));
  plan.fasteners = info.fasteners;
  plan.warnings.insert(plan.warnings.begin(), info.warnings.begin(), info.warnings.end());
  replay_before_writing(clock, files, recorded, tol, plan);
  if (tolerances.active()) tolerances.annotate(plan, insertion_pairs(plan, recorded));   // issue 26
  clock.progress.set("writing plan.json");
  if (o.verbose) clock.say("planned (" + clock.since() + ")");
  std::string text;
  pretty(to_json(plan), 0, text);
  write_file_atomic(path_in(o, kPlanFile), text + "\n");
  say_plan_result(o, clock, plan);
  return plan.status == "complete" ? kExitOk : kExitInfeasible;   // "partial" too: 3
}

}  // namespace

int run_plan_stage(const PlanStageOptions& o) {
  StageClock clock(o);
  ndbg::Objective objective = ndbg::parse_objective(o.objective);   // bad terms: exit 2 before any reading
  WorkFiles files(o, !o.verify && o.blocking.empty());
  if (o.verify) return verify_plan_file(o, files);
  if (!o.blocking.empty()) return print_blocking_graph(o, files);
  return plan_and_write(o, clock, objective, files);
}

}  // namespace asmplan
