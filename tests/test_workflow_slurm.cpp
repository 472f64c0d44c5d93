// Tests of the workflow's Slurm profiles (pipeline/workflow.h, docs/workflow.md "On Slurm") on a real one-node
// Slurm 22.05 cluster that scripts/slurm-local starts here (issue 27): products through
// `snakemake --profile profiles/slurm` (a Slurm job per bundle of products, a damaged product among them) and
// `profiles/slurm-stages` (a Slurm job per stage), sacct's jobs, the summary equal to `asmplan batch`'s,
// nothing to do the second time; and a node failure (slurmd, the job steps and their processes killed while a
// bundle runs) after which a rerun completes with nothing lost (the finished products' stages are not rerun)
// and no work file half-written. CTest label `slurm`; skipped, saying so, when the packages cannot be
// installed (not root, no apt). The cluster is stopped whatever happens: by the test's destructor, and by
// CTest's slurm.stop (tests/CMakeLists.txt) after a crash or a timeout.
#include "core/io.h"

#include "tests/shell.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <csignal>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

using namespace asmplan;
namespace fs = std::filesystem;

namespace {

const fs::path kBin = ASMPLAN_BIN;
const fs::path kSlurmLocal = fs::path(ASMPLAN_SOURCE_DIR) / "scripts" / "slurm-local";
const std::string kState = ASMPLAN_SLURM_STATE;   // also slurm.stop's, tests/CMakeLists.txt
const std::vector<std::string> kSamples = {"stack", "peg", "bolted-blocked"};   // complete, complete, infeasible
const std::vector<std::string> kFaultSamples = {"stack", "peg", "bolted-blocked", "bolted", "bracket", "hinge-latch"};
const std::vector<std::string> kStages = {"import", "contacts", "plan", "render", "report"};

using asmplan::test::quote;
using asmplan::test::Sh;
using asmplan::test::sh;

fs::path temp_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("asmplan_test_slurm_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// The cluster of one test, under its own state directory, port and SLURM_CONF (a cluster the user runs
// with the defaults is not touched); a fresh state, so that the job completion log holds this test's jobs.
struct Cluster {
  int code = -1;
  std::string out;
  Cluster() {
    ::setenv("SLURM_LOCAL_DIR", kState.c_str(), 1);
    ::setenv("SLURM_LOCAL_PORT", "6837", 1);
    ::setenv("SLURM_LOCAL_ETC", "0", 1);
    ::setenv("SLURM_CONF", (kState + "/slurm.conf").c_str(), 1);
    sh(quote(kSlurmLocal) + " stop");
    fs::remove_all(kState);
    Sh s = sh(quote(kSlurmLocal) + " start");
    code = s.code;
    out = s.out;
  }
  ~Cluster() { sh(quote(kSlurmLocal) + " stop"); }
};

// The jobs Slurm recorded (JobID, JobName, State), from the job completion log.
std::vector<std::vector<std::string>> slurm_jobs() {
  Sh s = sh("sacct --completion -n -P -o JobID,JobName,State");
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(s.out);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::istringstream fields(line);
    for (std::string x; std::getline(fields, x, '|');) f.push_back(x);
    if (f.size() == 3) rows.push_back(f);
  }
  return rows;
}

// summary.csv without the columns that differ by design (time_s, work_dir): product -> the other fields.
std::map<std::string, std::string> summary_rows(const fs::path& csv) {
  std::istringstream in(read_file(csv.string()));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  std::istringstream h(line);
  for (std::string x; std::getline(h, x, ',');) head.push_back(x);
  std::map<std::string, std::string> rows;
  while (std::getline(in, line)) {
    std::istringstream f(line);
    std::string kept, x, product;
    for (std::size_t k = 0; std::getline(f, x, ','); ++k) {
      if (k == 0) product = x;
      if (k < head.size() && head[k] != "time_s" && head[k] != "work_dir") kept += head[k] + "=" + x + ";";
    }
    rows[product] = kept;
  }
  return rows;
}

struct Catalogue {
  fs::path tmp, batch, wf;
  std::vector<std::string> names;   // the products (directory names): the samples, then "broken" if asked
  std::string dirs;
};

// A product whose only part is a STEP file cut short: its import exits 2 (a result in the summary).
fs::path broken_product(const fs::path& tmp) {
  fs::path d = tmp / "broken";
  fs::create_directories(d);
  std::ofstream(d / "part.step") << "ISO-10303-21;\nHEADER;\nFILE_DESCRIPTION(('cut'),'2;1');\n";
  return d;
}

// `asmplan batch -j2` of the samples (and a broken product) and the workflow written for them.
Catalogue prepare(const std::string& name, const std::vector<std::string>& samples, bool broken,
                  const std::string& workflow_args = "") {
  Catalogue c;
  c.tmp = temp_dir(name);
  c.batch = c.tmp / "batch";
  c.wf = c.tmp / "wf";
  c.names = samples;
  for (const auto& s : samples) c.dirs += " " + quote(fs::path(ASMPLAN_SAMPLES) / s);
  if (broken) {
    c.dirs += " " + quote(broken_product(c.tmp));
    c.names.push_back("broken");
  }
  Sh b = sh(quote(kBin / "asmplan") + " batch" + c.dirs + " -o " + quote(c.batch) + " -j2 -q");
  EXPECT_EQ(b.code, broken ? 2 : 3) << b.out;   // the broken product's exit, else the infeasible one's
  Sh w = sh(quote(kBin / "asmplan") + " workflow" + c.dirs + " -o " + quote(c.wf) + " " + workflow_args);
  EXPECT_EQ(w.code, 0) << w.out;
  return c;
}

// The workflow's results are batch's: the summary (but the times and work directories) and every plan.
void expect_same_as_batch(const Catalogue& c) {
  EXPECT_EQ(summary_rows(c.wf / "summary.csv"), summary_rows(c.batch / "summary.csv"));
  for (const auto& s : c.names) {
    if (s == "broken") continue;
    SCOPED_TRACE(s);
    json a = read_json_file((c.batch / s / "plan.json").string());
    json b = read_json_file((c.wf / "work" / s / "plan.json").string());
    EXPECT_EQ(a["status"], b["status"]);
    EXPECT_EQ(a["steps"], b["steps"]);
  }
}

std::string snakemake(const Catalogue& c, const std::string& profile = "slurm") {
  return "cd " + quote(c.wf) + " && snakemake --profile profiles/" + profile;
}

// The bundles of the workflow's config.yaml (the lines "  bNNN: [...]").
std::vector<std::string> bundle_names(const fs::path& wf) {
  std::vector<std::string> names;
  std::istringstream in(read_file((wf / "config.yaml").string()));
  for (std::string l; std::getline(in, l);)
    if (l.rfind("  b", 0) == 0 && l.find(": [") != std::string::npos) names.push_back(l.substr(2, l.find(':') - 2));
  return names;
}

bool prerequisites() {
  for (const char* e : {"asmplan", "asmplan-import", "asmplan-contacts", "asmplan-plan", "asmplan-render"})
    if (!fs::is_regular_file(kBin / e)) {
      ADD_FAILURE() << e << " is not built in " << kBin;
      return false;
    }
  return true;
}

}  // namespace

#define START_CLUSTER(cluster)                                                                      \
  if (sh("snakemake --version").code != 0) {                                                       \
    GTEST_SKIP() << "snakemake is not installed (scripts/install-deps)";                          \
  }                                                                                                \
  if (!prerequisites()) return;                                                                    \
  Cluster cluster;                                                                                 \
  if (cluster.code == 4) {                                                                         \
    GTEST_SKIP() << "no Slurm cluster here: " << cluster.out;                                     \
  }                                                                                                \
  ASSERT_EQ(cluster.code, 0) << cluster.out

TEST(WorkflowSlurm, EachBundleIsASlurmJobAndTheSummaryIsBatchs) {
  START_CLUSTER(cluster);
  // 2 + 0.1 * parts + ... seconds each: stack and peg, then bolted-blocked and the broken product.
  Catalogue c = prepare("bundles", kSamples, true, "--bundle-seconds 5");
  auto bundles = bundle_names(c.wf);
  ASSERT_EQ(bundles.size(), 2u) << read_file((c.wf / "config.yaml").string());
  Sh run = sh(snakemake(c));
  ASSERT_EQ(run.code, 0) << run.out;   // the broken product is a result (failed, exit 2), as in batch
  expect_same_as_batch(c);
  for (const auto& n : c.names) {
    json done = read_json_file((c.wf / "work" / n / "run.done").string());
    EXPECT_EQ(done["exit"], n == "broken" ? 2 : n == "bolted-blocked" ? 3 : 0) << n;
  }
  // Slurm ran each bundle as one job, completed; the summary ran here.
  auto jobs = slurm_jobs();
  std::map<std::string, int> per_name;
  for (const auto& j : jobs) {
    EXPECT_EQ(j[2], "COMPLETED") << j[0] << " " << j[1];
    ++per_name[j[1]];
  }
  for (const auto& b : bundles) EXPECT_EQ(per_name["asmplan-bundle_" + b], 1) << b;
  EXPECT_EQ(jobs.size(), bundles.size());
  // With accounting (slurmdbd, slurm-local's default), plain sacct lists the same jobs and, in them, each
  // product's run as a job step named after it, with its exit status (3: infeasible; 2: the broken
  // product; Slurm calls a step with a nonzero exit FAILED). It may lag the job's end by about a second.
  if (read_file(kState + "/slurm.conf").find("accounting_storage/slurmdbd") != std::string::npos) {
    std::string listed;
    for (int i = 0; i < 20; ++i) {
      listed = sh("sacct -n -P -o JobName,State,ExitCode").out;
      if (listed.find("broken|") != std::string::npos && listed.find("stack|") != std::string::npos) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    for (const auto& b : bundles)
      EXPECT_NE(listed.find("asmplan-bundle_" + b + "|COMPLETED|0:0"), std::string::npos) << listed;
    for (const char* step : {"stack|COMPLETED|0:0", "peg|COMPLETED|0:0", "bolted-blocked|FAILED|3:0", "broken|FAILED|2:0"})
      EXPECT_NE(listed.find(std::string("\n") + step), std::string::npos) << step << "\n" << listed;
    // The step's stderr went to the product's run.log (slurmstepd wrote it), srun's own lines did not.
    std::string log = read_file((c.wf / "work" / "broken" / "run.log").string());
    EXPECT_NE(log.find("part.step"), std::string::npos) << log;
    EXPECT_EQ(log.find("srun:"), std::string::npos) << log;
  } else {
    std::cerr << "note: slurm-local runs without accounting here (see its start message): plain sacct not checked\n"
              << cluster.out << "\n";
  }
  // The second run has nothing to do and submits nothing.
  Sh again = sh(snakemake(c));
  EXPECT_EQ(again.code, 0) << again.out;
  EXPECT_NE(again.out.find("Nothing to be done"), std::string::npos) << again.out;
  EXPECT_EQ(slurm_jobs().size(), bundles.size());
}

TEST(WorkflowSlurm, EveryStageIsASlurmJobWithTheStagesProfile) {
  START_CLUSTER(cluster);
  Catalogue c = prepare("stages", kSamples, false);
  Sh run = sh(snakemake(c, "slurm-stages"));
  ASSERT_EQ(run.code, 0) << run.out;
  expect_same_as_batch(c);
  // Slurm ran every stage of every product, each one job, each completed; the summary ran here.
  auto jobs = slurm_jobs();
  std::map<std::string, int> per_stage;
  for (const auto& j : jobs) {
    EXPECT_EQ(j[2], "COMPLETED") << j[0] << " " << j[1];
    ++per_stage[j[1]];
  }
  for (const auto& st : kStages) EXPECT_EQ(per_stage["asmplan-" + st], 3) << st;
  EXPECT_EQ(jobs.size(), 15u);
  Sh again = sh(snakemake(c, "slurm-stages"));
  EXPECT_EQ(again.code, 0) << again.out;
  EXPECT_NE(again.out.find("Nothing to be done"), std::string::npos) << again.out;
  EXPECT_EQ(slurm_jobs().size(), 15u);
}

namespace {

// Every work file whole: the JSON files parse, the images are PNGs, meshes.bin is not empty, no temporary
// file is left and Snakemake knows of no incomplete output.
void expect_whole(const Catalogue& c) {
  for (const auto& s : c.names) {
    fs::path w = c.wf / "work" / s;
    SCOPED_TRACE(w.string());
    for (const char* f : {"assembly.json", "contacts.json", "plan.json", "report.json", "timings.json", "run.done"})
      EXPECT_NO_THROW(read_json_file((w / f).string())) << f;
    for (const char* f : {"exploded.png", "assembled.png"})
      EXPECT_EQ(read_file((w / f).string()).substr(1, 3), "PNG") << f;
    EXPECT_GT(fs::file_size(w / "meshes.bin"), 0u);
    for (const auto& e : fs::recursive_directory_iterator(w))
      EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
  std::error_code ec;
  fs::path incomplete = c.wf / ".snakemake" / "incomplete";
  if (fs::is_directory(incomplete, ec)) {
    EXPECT_TRUE(fs::is_empty(incomplete)) << "incomplete outputs left";
  }
}

// The products whose `asmplan run` has ended in the bundle (work/<name>/run.done written).
std::vector<std::string> done_products(const Catalogue& c) {
  std::vector<std::string> done;
  std::error_code ec;
  for (const auto& n : c.names)
    if (fs::exists(c.wf / "work" / n / "run.done", ec)) done.push_back(n);
  return done;
}

}  // namespace

// A snakemake in the background (its pid and, when it ends, its exit status in files); ended with SIGTERM
// (Snakemake then cancels its Slurm jobs) when the test stops before it does.
struct Background {
  fs::path pid, rc;
  ~Background() {
    std::error_code ec;
    if (fs::exists(rc, ec) || !fs::exists(pid, ec)) return;
    pid_t p = std::atoi(read_file(pid.string()).c_str());
    if (p <= 1) return;
    ::kill(p, SIGTERM);
    for (int i = 0; i < 60 && !fs::exists(rc, ec); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (!fs::exists(rc, ec)) ::kill(p, SIGKILL);
  }
};

TEST(WorkflowSlurm, ANodeFailureLosesNothing) {
  START_CLUSTER(cluster);
  Catalogue c = prepare("fault", kFaultSamples, false, "--bundle-seconds 1000");   // one bundle of six
  ASSERT_EQ(bundle_names(c.wf).size(), 1u);
  // Snakemake in the background; while the bundle runs, with some of its products finished and some not,
  // the node fails: slurmd, the job steps and their processes are killed; then slurmd starts again.
  Background bg{c.tmp / "first.pid", c.tmp / "first.rc"};
  // (The whole subshell's output to /dev/null: popen waits for every holder of its pipe.)
  ASSERT_EQ(sh("(cd " + quote(c.wf) + " && { snakemake --profile profiles/slurm > " + quote(c.tmp / "first.log") +
               " 2>&1 & echo $! > " + quote(bg.pid) + "; wait $!; echo $? > " + quote(bg.rc) + "; }) > /dev/null 2>&1 &")
                .code, 0);
  std::vector<std::string> finished;
  std::string crash;
  for (int i = 0; i < 6000 && crash.empty() && !fs::exists(bg.rc); ++i) {
    finished = done_products(c);
    if (!finished.empty() && finished.size() < c.names.size()) {
      Sh k = sh(quote(kSlurmLocal) + " crash");
      ASSERT_EQ(k.code, 0) << k.out;
      crash = k.out;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_FALSE(crash.empty()) << "the bundle ended before the crash:\n" << read_file((c.tmp / "first.log").string());
  EXPECT_EQ(crash.find("job steps: none"), std::string::npos) << crash;   // it killed the running bundle
  // The node stays down until slurmctld notices (SlurmdTimeout, slurm-local's 20 s: then the job is
  // NODE_FAIL and requeued); a slurmd back at once leaves the lost job RUNNING for minutes instead.
  for (int i = 0; i < 300 && sh("sinfo -h -o %T").out.find("down") == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  Sh s = sh(quote(kSlurmLocal) + " start");
  ASSERT_EQ(s.code, 0) << s.out;
  const fs::path rc = bg.rc;
  for (int i = 0; i < 1800 && !fs::exists(rc); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ASSERT_TRUE(fs::exists(rc)) << "the first snakemake did not end";
  // Whatever the first run made of it (Slurm requeues the job, or Snakemake resubmits it), a rerun
  // completes the catalogue, and a third has nothing to do.
  Sh rerun = sh(snakemake(c));
  ASSERT_EQ(rerun.code, 0) << rerun.out << "\nfirst run:\n" << read_file((c.tmp / "first.log").string());
  Sh again = sh(snakemake(c));
  EXPECT_NE(again.out.find("Nothing to be done"), std::string::npos) << again.out;
  expect_same_as_batch(c);
  expect_whole(c);
  // Nothing lost: the products finished before the crash were not planned again (asmplan run's stage
  // cache: every stage of their last run is "ran": false).
  for (const auto& n : finished) {
    json t = read_json_file((c.wf / "work" / n / "timings.json").string());
    for (const auto& st : t["stages"]) EXPECT_FALSE(st.value("ran", true)) << n << " " << st.value("stage", "");
  }
  // Slurm ran the bundle to its end (again: requeued by Slurm or resubmitted by Snakemake).
  int completed = 0;
  for (const auto& j : slurm_jobs()) completed += j[1] == "asmplan-bundle_b001" && j[2] == "COMPLETED";
  EXPECT_GE(completed, 1) << crash;
}
