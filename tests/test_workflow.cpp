// Tests of `asmplan workflow` and `asmplan summary` (pipeline/workflow.h): keys and size figures of
// products, the summary rows of work directories, and end to end with Debian's snakemake on two samples
// (one complete, one infeasible, one of them under an odd name): the same plans as `asmplan run`, nothing
// to do the second time, a touched part file reruns only its product, and the Slurm profile in --dry-run
// and through a fake sbatch that runs each job script here. Skipped, saying so, without snakemake.
#include "core/error.h"
#include "core/io.h"
#include "pipeline/batch.h"
#include "pipeline/workflow.h"

#include "tests/shell.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

using namespace asmplan;
namespace fs = std::filesystem;

namespace {

const fs::path kBin = ASMPLAN_BIN;

fs::path temp_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("asmplan_test_workflow_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void write(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

using asmplan::test::quote;
using asmplan::test::Sh;
using asmplan::test::sh;

bool have_snakemake() { return sh("snakemake --version").code == 0; }

// A binary STL of n triangles (all degenerate at the origin: only the count matters here).
std::string binary_stl(std::uint32_t n) {
  std::string s(80, ' ');
  s.append(reinterpret_cast<const char*>(&n), 4);
  s.append(50 * n, '\0');
  return s;
}

}  // namespace

TEST(Workflow, KeysAreSafeAndUnique) {
  EXPECT_EQ(workflow_keys({"bolted", "stack one's {x}", "stack one's {x}", "a/b", "a_b", "", "naïve"}),
            (std::vector<std::string>{"bolted", "stack_one_s__x_", "stack_one_s__x_-2", "a_b", "a_b-2", "product",
                                      "na__ve"}));
}

TEST(Workflow, MeasuresPartsAndTriangles) {
  fs::path d = temp_dir("measure");
  write(d / "a.stl", binary_stl(12));                                  // binary: the header's count
  write(d / "b.stl", "solid b\n facet normal 0 0 1\n outer loop\n endloop\n endfacet\n"
                     " facet normal 0 0 1\n endfacet\nendsolid b\n");   // ASCII: 2 facets
  write(d / "c.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf 1 2 3\n");   // a quad (2) and a triangle
  write(d / "notes.txt", "not a part");
  write(d / ".hidden.stl", binary_stl(1000));
  WorkflowProduct p = measure_product(d.string());
  EXPECT_EQ(p.parts, 3);
  EXPECT_EQ(p.triangles, 12 + 2 + 3);
  EXPECT_FALSE(p.triangles_estimated);
  write(d / "d.ply", std::string(500, 'x'));                           // other formats: size / 50
  p = measure_product(d.string());
  EXPECT_EQ(p.parts, 4);
  EXPECT_EQ(p.triangles, 12 + 2 + 3 + 10);
  EXPECT_TRUE(p.triangles_estimated);
  // A manifest's parts count, and its files only (a file used twice counts once).
  write(d / "product.json", R"({"parts": [{"name": "x", "file": "a.stl"}, {"name": "y", "file": "a.stl"},
                                          {"name": "z", "file": "c.obj"}]})");
  p = measure_product(d.string());
  EXPECT_EQ(p.parts, 3);
  EXPECT_EQ(p.triangles, 12 + 3);
}

TEST(Workflow, SummaryRowsOfWorkDirectories) {
  fs::path d = temp_dir("rows");
  // Infeasible: report.json says so (exit 3), time from the wall-time lines of the stages' logs.
  write(d / "inf" / "report.json", R"({"status": "infeasible", "metrics": {"parts": 4, "operations": 2}})");
  write(d / "inf" / "logs" / "plan.log", "asmplan-plan: infeasible\nasmplan-workflow: wall 100.25 101.75\n");
  write(d / "inf" / "logs" / "render.log", "asmplan-workflow: wall 200,5 200,75\n");   // a locale's comma
  BatchRow r = workflow_row("inf", "/src/inf", (d / "inf").string());
  EXPECT_EQ(r.status, "infeasible");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.parts, 4);
  EXPECT_EQ(r.steps, 2);
  EXPECT_DOUBLE_EQ(r.wall_s, 1.75);
  // Failed at contacts: its log ends with the wrapper's line; the message is the stage's error line.
  write(d / "bad" / "assembly.json", "{}");
  write(d / "bad" / "meshes.bin", "");
  write(d / "bad" / "logs" / "contacts.log", "asmplan-contacts: progress 1/2\nasmplan-contacts: error: part x: no mesh\n"
                                               "asmplan-workflow: exit 2\n");
  r = workflow_row("bad", "/src/bad", (d / "bad").string());
  EXPECT_EQ(r.status, "failed");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.failed_stage, "contacts");
  EXPECT_NE(r.message.find("error: part x: no mesh"), std::string::npos) << r.message;
  // Killed (no wrapper line) during the plan: the first missing output names it, status 70.
  write(d / "killed" / "assembly.json", "{}");
  write(d / "killed" / "meshes.bin", "");
  write(d / "killed" / "contacts.json", "{}");
  r = workflow_row("killed", "/src/killed", (d / "killed").string());
  EXPECT_EQ(r.status, "failed");
  EXPECT_EQ(r.exit_code, kExitInternal);
  EXPECT_EQ(r.failed_stage, "plan");
  // The shared summary: the first failure's status, one CSV line per row.
  EXPECT_EQ(write_summary(d.string(), {workflow_row("inf", "/src/inf", (d / "inf").string()),
                                       workflow_row("bad", "/src/bad", (d / "bad").string())}, 2, 1.75), 2);
  std::string csv = read_file((d / "summary.csv").string());
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
  EXPECT_EQ(read_json_file((d / "summary.json").string())["jobs"], 2);
}

// The Slurm profile's bundles (docs/workflow.md, "Bundles"): estimate 2 + 0.1 * parts + 150 * Mtriangles s;
// p1, p2 and p4 (1 part, 100 triangles) 2.115 s each, p3 (200,000 triangles) 32.1 s.
TEST(Workflow, BundlesFollowTheEstimate) {
  fs::path tmp = temp_dir("bundles");
  std::vector<std::string> dirs;
  for (const char* n : {"p1", "p2", "p3", "p4"}) {
    write(tmp / n / "part.stl", binary_stl(std::string(n) == "p3" ? 200000 : 100));
    dirs.push_back((tmp / n).string());
  }
  EXPECT_NEAR(estimated_seconds(measure_product(dirs[0])), 2.115, 1e-9);
  EXPECT_NEAR(estimated_seconds(measure_product(dirs[2])), 32.1, 1e-9);
  auto bundles = [&](double seconds) {
    WorkflowSettings s;
    s.product_dirs = dirs;
    s.out_dir = (tmp / "wf").string();
    s.bundle_seconds = seconds;
    write_workflow(s);
    std::string text = read_file((tmp / "wf" / "config.yaml").string());
    return text.substr(text.find("bundles:\n"));
  };
  // 20 s: p1 and p2 (4.23 s; p3 would pass 20), p3 alone (32.1 s, more than 20), then p4.
  EXPECT_EQ(bundles(20), "bundles:\n  b001: [\"p1\", \"p2\"]\n  b002: [\"p3\"]\n  b003: [\"p4\"]\n");
  EXPECT_EQ(bundles(120), "bundles:\n  b001: [\"p1\", \"p2\", \"p3\", \"p4\"]\n");   // 38.4 s in all
  EXPECT_EQ(bundles(0), "bundles:\n  b001: [\"p1\"]\n  b002: [\"p2\"]\n  b003: [\"p3\"]\n  b004: [\"p4\"]\n");
  std::string slurm = read_file((tmp / "wf" / "profiles" / "slurm" / "config.yaml").string());
  std::string stages = read_file((tmp / "wf" / "profiles" / "slurm-stages" / "config.yaml").string());
  EXPECT_NE(slurm.find("\nconfig: \"mode=bundles\"\n"), std::string::npos) << slurm;
  EXPECT_NE(stages.find("\nconfig: \"mode=stages\"\n"), std::string::npos) << stages;
  EXPECT_NE(stages.find("cluster-status: \"profiles/slurm/status\""), std::string::npos) << stages;
}

// asmplan bundle's runs (a fake asmplan in place of the real one): a product's own failure is a result with
// its run.done; a run killed by a signal has none, and the bundle asks to be run again (75).
TEST(Workflow, ABundleRecordsResultsAndRetriesKilledRuns) {
  fs::path tmp = temp_dir("bundle-run");
  fs::path fake = tmp / "fake-asmplan";   // called as: run DIR -o WORK --wait ...
  write(fake, "#!/bin/sh\ncase \"$2\" in *killed*) kill -KILL $$;; *broken*) echo \"error: broken\" >&2; exit 2;; esac\n"
              "exit 0\n");
  fs::permissions(fake, fs::perms::owner_all);
  BatchSettings s;
  s.asmplan_exe = fake.string();
  s.done_files = true;
  s.jobs = 2;
  s.verbosity = 0;
  for (const char* n : {"good", "broken", "killed"}) {
    s.product_dirs.push_back((tmp / "src" / n).string());
    s.work_dirs.push_back((tmp / "work" / n).string());
    s.names.push_back(n);
  }
  write(tmp / "work" / "killed" / "run.done", "{\"exit\": 0}");   // from an earlier run: says nothing now
  EXPECT_EQ(run_bundle(s), kExitRetry);
  EXPECT_EQ(read_json_file((tmp / "work" / "good" / "run.done").string())["exit"], 0);
  json broken = read_json_file((tmp / "work" / "broken" / "run.done").string());
  EXPECT_EQ(broken["exit"], 2);
  EXPECT_EQ(broken["status"], "failed");
  EXPECT_EQ(read_file((tmp / "work" / "broken" / "run.log").string()), "error: broken\n");
  EXPECT_FALSE(fs::exists(tmp / "work" / "killed" / "run.done"));
  // Without the killed product every run ended by itself: the job succeeded.
  s.product_dirs.pop_back();
  s.work_dirs.pop_back();
  s.names.pop_back();
  EXPECT_EQ(run_bundle(s), kExitOk);
}

TEST(Workflow, BadInputIsRefusedNamingIt) {
  fs::path d = temp_dir("bad_input");
  fs::create_directories(d / "empty");
  WorkflowSettings s;
  s.product_dirs = {(d / "empty").string()};
  s.out_dir = (d / "wf").string();
  try {
    write_workflow(s);
    ADD_FAILURE() << "an empty directory was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a product directory"), std::string::npos) << e.what();
  }
  write(d / "p" / "a.stl", binary_stl(1));
  s.product_dirs = {(d / "p").string()};
  s.out_dir = (d / "p" / "wf").string();
  EXPECT_THROW(write_workflow(s), InputError);   // OUT inside the product
}

// ----------------------------------------------------------------------- end to end, with snakemake

namespace {

using Times = std::map<std::string, fs::file_time_type>;

// Modification times of the work files of one product (and the summary).
Times times(const fs::path& wf, const std::string& key) {
  Times t;
  for (const char* f : {"assembly.json", "contacts.json", "plan.json", "exploded.png", "report.json"})
    t[f] = fs::last_write_time(wf / "work" / key / f);
  return t;
}

struct E2E {
  fs::path tmp, wf;
  std::vector<fs::path> products;
  std::vector<std::string> keys;
};

// Two samples, one under a name with a space, a quote, a dollar and braces; the workflow written for both
// into a directory whose name has a space.
E2E setup(const std::string& name) {
  E2E e;
  e.tmp = temp_dir(name);
  e.products = {e.tmp / "products" / "stack one's $x {y}", e.tmp / "products" / "bolted-blocked"};
  fs::create_directories(e.tmp / "products");
  fs::copy(fs::path(ASMPLAN_SAMPLES) / "stack", e.products[0], fs::copy_options::recursive);
  fs::copy(fs::path(ASMPLAN_SAMPLES) / "bolted-blocked", e.products[1], fs::copy_options::recursive);
  e.wf = e.tmp / "wf dir";
  e.keys = {"stack_one_s__x__y_", "bolted-blocked"};
  return e;
}

}  // namespace

TEST(WorkflowEndToEnd, SnakemakeRunsTheStagesAndRerunsOnlyWhatChanged) {
  if (!have_snakemake()) GTEST_SKIP() << "snakemake is not installed (apt-get install snakemake): skipped";
  for (const char* e : {"asmplan", "asmplan-import", "asmplan-contacts", "asmplan-plan", "asmplan-render"})
    ASSERT_TRUE(fs::is_regular_file(kBin / e)) << e << " is not built in " << kBin;
  E2E e = setup("e2e");
  std::string asmplan = quote(kBin / "asmplan");
  Sh w = sh(asmplan + " workflow " + quote(e.products[0]) + " " + quote(e.products[1]) + " -o " + quote(e.wf));
  ASSERT_EQ(w.code, 0) << w.out;
  std::string snake = "cd " + quote(e.wf) + " && snakemake --cores 2";
  Sh r = sh(snake);
  ASSERT_EQ(r.code, 0) << r.out;
  // The same plans as `asmplan run` (status and steps), and the summary of both.
  for (std::size_t k = 0; k < 2; ++k) {
    SCOPED_TRACE(e.products[k].filename().string());
    fs::path run_out = e.tmp / "run" / e.keys[k];
    Sh run = sh(asmplan + " run " + quote(e.products[k]) + " -o " + quote(run_out) + " -q");
    EXPECT_EQ(run.code, k == 0 ? 0 : 3) << run.out;
    json a = read_json_file((run_out / "plan.json").string());
    json b = read_json_file((e.wf / "work" / e.keys[k] / "plan.json").string());
    EXPECT_EQ(a["status"], b["status"]);
    EXPECT_EQ(a["steps"], b["steps"]);
    EXPECT_GT(b["steps"].size(), 0u);
    EXPECT_EQ(read_json_file((e.wf / "work" / e.keys[k] / "report.json").string())["status"], a["status"]);
  }
  json summary = read_json_file((e.wf / "summary.json").string());
  ASSERT_EQ(summary["products"].size(), 2u);
  EXPECT_EQ(summary["products"][0]["product"], "stack one's $x {y}");
  EXPECT_EQ(summary["products"][0]["status"], "complete");
  EXPECT_EQ(summary["products"][1]["status"], "infeasible");
  EXPECT_GT(summary["products"][0]["time_s"].get<double>(), 0);

  // Nothing changed: nothing to do.
  Times t0 = times(e.wf, e.keys[0]), t1 = times(e.wf, e.keys[1]);
  auto summary_time = fs::last_write_time(e.wf / "summary.csv");
  Sh again = sh(snake);
  EXPECT_EQ(again.code, 0) << again.out;
  EXPECT_NE(again.out.find("Nothing to be done"), std::string::npos) << again.out;

  // A part file touched, its content unchanged: Snakemake compares the checksums of inputs under 100 kB
  // with those it recorded, so nothing reruns.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  fs::last_write_time(e.products[0] / "block_2.stl", fs::file_time_type::clock::now());
  Sh dry = sh(snake + " -n");
  EXPECT_EQ(dry.code, 0) << dry.out;
  EXPECT_NE(dry.out.find("Nothing to be done"), std::string::npos) << dry.out;
  // One part file of the first product changed (block_4's top face from z 60 to z 61, binary STL): its
  // five stages and the summary rerun, nothing else.
  fs::path part = e.products[0] / "block_4.stl";
  std::string stl = read_file(part.string());
  std::uint32_t n = 0;
  std::memcpy(&n, stl.data() + 80, 4);
  ASSERT_EQ(stl.size(), 84u + 50u * n);
  for (std::uint32_t t = 0; t < n; ++t)
    for (int v = 0; v < 3; ++v) {
      float z;
      std::size_t at = 84 + 50 * t + 12 + 12 * v + 8;
      std::memcpy(&z, stl.data() + at, 4);
      if (z == 60.0f) { z = 61.0f; std::memcpy(stl.data() + at, &z, 4); }
    }
  write(part, stl);
  Sh touched = sh(snake);
  EXPECT_EQ(touched.code, 0) << touched.out;
  Times u0 = times(e.wf, e.keys[0]), u1 = times(e.wf, e.keys[1]);
  for (const auto& [f, t] : t0) EXPECT_GT(u0[f], t) << f << " of the touched product was not rewritten";
  EXPECT_EQ(u1, t1) << "the other product's work files were rewritten";
  EXPECT_GT(fs::last_write_time(e.wf / "summary.csv"), summary_time);
  for (const char* stage : {"import", "contacts", "plan", "render", "report", "summary"})
    EXPECT_NE(touched.out.find("rule " + std::string(stage) + ":"), std::string::npos) << stage << "\n" << touched.out;
  EXPECT_EQ(read_json_file((e.wf / "work" / e.keys[0] / "plan.json").string())["status"], "complete");
  // The 3D viewer's files are declared outputs of their stages (so Snakemake removes them with a failed
  // job's other outputs, and --forcerun/--delete-all-output know them): steps.glb of render, viewer/ of report.
  Sh listed = sh("cd " + quote(e.wf) + " && snakemake --summary");
  EXPECT_EQ(listed.code, 0) << listed.out;
  for (const auto& [file, rule] : {std::pair<std::string, std::string>{"steps.glb", "render"}, {"viewer", "report"}}) {
    std::string row = "work/" + e.keys[0] + "/" + file + "\t";
    std::size_t at = listed.out.find(row);
    ASSERT_NE(at, std::string::npos) << row << "\n" << listed.out;
    std::string line = listed.out.substr(at, listed.out.find('\n', at) - at);
    EXPECT_NE(line.find("\t" + rule + "\t"), std::string::npos) << line;
  }
}

TEST(WorkflowEndToEnd, SlurmProfileDryRunAndFakeSbatch) {
  if (!have_snakemake()) GTEST_SKIP() << "snakemake is not installed (apt-get install snakemake): skipped";
  for (const char* e : {"asmplan", "asmplan-import", "asmplan-contacts", "asmplan-plan", "asmplan-render"})
    ASSERT_TRUE(fs::is_regular_file(kBin / e)) << e << " is not built in " << kBin;
  E2E e = setup("slurm");
  std::string asmplan = quote(kBin / "asmplan");
  ASSERT_EQ(sh(asmplan + " workflow " + quote(e.products[0]) + " " + quote(e.products[1]) + " -o " + quote(e.wf)).code, 0);
  ASSERT_TRUE(fs::is_regular_file(e.wf / "profiles" / "slurm" / "config.yaml"));
  // The dry run through the profile: every job with its sbatch resources.
  Sh dry = sh("cd " + quote(e.wf) + " && snakemake --profile profiles/slurm-stages --dry-run");
  EXPECT_EQ(dry.code, 0) << dry.out;
  EXPECT_NE(dry.out.find("mem_mb="), std::string::npos) << dry.out;
  EXPECT_NE(dry.out.find("runtime="), std::string::npos) << dry.out;
  // A fake sbatch first on PATH: it records its arguments and runs the job script in the background, as
  // Slurm would on a node, then records the job's end; a fake scontrol tells the profile's status command
  // (profiles/slurm/status) the job's state from that record. tests/test_workflow_slurm.cpp runs a real one.
  fs::path fake = e.tmp / "fakebin" / "sbatch", calls = e.tmp / "sbatch-calls.txt", ends = e.tmp / "ends";
  fs::create_directories(ends);
  write(fake, "#!/bin/sh\necho \"$*\" >> " + quote(calls) + "\nfor last; do :; done\nid=$$\n(sh \"$last\" > /dev/null 2>&1;"
              " echo $? > " + quote(ends) + "/$id) &\necho $id\n");
  fs::path scontrol = e.tmp / "fakebin" / "scontrol";   // scontrol show job -o ID
  write(scontrol, "#!/bin/sh\nf=" + quote(ends) + "/$4\nif [ ! -f \"$f\" ]; then echo JobId=$4 JobState=RUNNING;"
                  " elif [ \"$(cat \"$f\")\" = 0 ]; then echo JobId=$4 JobState=COMPLETED; else echo JobId=$4 JobState=FAILED; fi\n");
  fs::permissions(fake, fs::perms::owner_all);
  fs::permissions(scontrol, fs::perms::owner_all);
  auto run = [&](const std::string& profile) {
    Sh r = sh("cd " + quote(e.wf) + " && PATH=" + quote(fake.parent_path()) + ":\"$PATH\" snakemake --profile profiles/" +
              profile);
    EXPECT_EQ(r.code, 0) << r.out;
    json summary = read_json_file((e.wf / "summary.json").string());
    EXPECT_EQ(summary["products"].size(), 2u);
    EXPECT_EQ(summary["products"][0]["status"], "complete");
    EXPECT_EQ(summary["products"][1]["status"], "infeasible");
    std::string log = read_file(calls.string());
    fs::remove(calls);
    return log;
  };
  std::string log = run("slurm-stages");
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 10) << log;   // 5 stages x 2 products; the summary is local
  EXPECT_NE(log.find("--job-name=asmplan-plan"), std::string::npos) << log;
  EXPECT_NE(log.find("--mem="), std::string::npos) << log;
  EXPECT_NE(log.find("--time="), std::string::npos) << log;
  // The bundles' profile on the same work directories: one job for both products (their stages rerun once,
  // asmplan run has no cache entry for what the stage rules wrote), --cpus-per-task=2.
  log = run("slurm");
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
  EXPECT_NE(log.find("--job-name=asmplan-bundle_b001"), std::string::npos) << log;
  EXPECT_NE(log.find("--cpus-per-task=2"), std::string::npos) << log;
}

TEST(WorkflowEndToEnd, AFailedProductIsInTheSummary) {
  if (!have_snakemake()) GTEST_SKIP() << "snakemake is not installed (apt-get install snakemake): skipped";
  for (const char* e : {"asmplan", "asmplan-import", "asmplan-contacts", "asmplan-plan", "asmplan-render"})
    ASSERT_TRUE(fs::is_regular_file(kBin / e)) << e << " is not built in " << kBin;
  fs::path tmp = temp_dir("failed"), wf = tmp / "wf";
  write(tmp / "broken" / "part.stl", "this is not an STL file\n");
  Sh w = sh(quote(kBin / "asmplan") + " workflow " + quote(fs::path(ASMPLAN_SAMPLES) / "peg") + " " +
            quote(tmp / "broken") + " -o " + quote(wf));
  ASSERT_EQ(w.code, 0) << w.out;
  Sh r = sh("cd " + quote(wf) + " && snakemake --cores 2 --keep-going");
  EXPECT_NE(r.code, 0) << r.out;   // a job failed
  // The onerror handler wrote the summary: peg complete, broken failed at import with the importer's status.
  json j = read_json_file((wf / "summary.json").string());
  ASSERT_EQ(j["products"].size(), 2u);
  EXPECT_EQ(j["products"][0]["status"], "complete");
  EXPECT_EQ(j["products"][1]["status"], "failed");
  EXPECT_EQ(j["products"][1]["failed_stage"], "import");
  EXPECT_EQ(j["products"][1]["exit"], 2);
  EXPECT_NE(j["products"][1]["message"].get<std::string>().find("part.stl"), std::string::npos) << j.dump();
}
