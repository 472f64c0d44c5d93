// Tests of pipeline/: the DFA metrics and suggestions on hand-written work files (numbers derived by hand
// in the comments), the stage cache, the report, the driver against fake stage executables (cache skips,
// reruns, failures, infeasible runs, bad directories), and end to end on every sample with the real stages.
#include "core/error.h"
#include "core/io.h"
#include "pipeline/batch.h"
#include "pipeline/cache.h"
#include "pipeline/metrics.h"
#include "pipeline/open_sweeps.h"
#include "pipeline/process.h"
#include "pipeline/report.h"
#include "pipeline/report_suggestions.h"
#include "pipeline/run.h"
#include "pipeline/viewer.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <csignal>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <chrono>
#include <thread>
#include <iterator>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <regex>
#include <set>
#include <functional>
#include <map>

using namespace asmplan;
namespace fs = std::filesystem;

namespace {

const fs::path kData = fs::path(ASMPLAN_TEST_DATA) / "pipeline";

fs::path temp_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("asmplan_test_pipeline_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void write(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

struct Fixture {
  Assembly a;
  ContactSet c;
  Plan p;
};

Fixture load(const std::string& name) {
  Fixture f;
  fs::path d = kData / name;
  f.a = assembly_from_json(read_json_file((d / "assembly.json").string()), "assembly.json");
  f.c = contacts_from_json(read_json_file((d / "contacts.json").string()), "contacts.json", f.a);
  f.p = plan_from_json(read_json_file((d / "plan.json").string()), "plan.json");
  return f;
}

std::vector<std::string> kinds(const std::vector<Suggestion>& s) {
  std::vector<std::string> k;
  for (const auto& g : s) k.push_back(g.kind);
  return k;
}

}  // namespace

// ------------------------------------------------------------------------------------------ metrics

struct MetricsCase {
  const char* fixture;
  int parts, fasteners, operations, distinct, reorientations, top_down_steps;
  double top_down_share;
  int tool_changes, nonlinear, depth;
  bool stack;
  int locked, interferences;
  std::vector<std::string> tools;
  const char* main_label;
};

// bracket (up +Z): steps -Z, +X, -Z, (0,0.01,-1) within 5 deg of -Z, -Z.
//   directions {-Z, +X} = 2; reorientations at 1->2 and 2->3 = 2; top-down 4 of 5 = 0.8;
//   tools hex_key_4 then phillips_2: 1 change; linear tree of 6 parts: depth 5; fasteners 2 of 6.
// balanced (up +Z): all three steps within 5 deg of -Z: 1 direction, 0 reorientations, top-down 3/3, a stack;
//   step 3 moves {p3, p4}: 1 non-linear step; the tree is two pairs joined: depth 2.
// locked (up +Y): one step along -Y = top-down; infeasible, so no stack; 1 locked group, 1 interference; depth 1.
// gtest prints a parameter with this (else as a byte dump in ctest's and gtest's lines).
void PrintTo(const MetricsCase& c, std::ostream* os) { *os << c.fixture; }

class Metrics : public ::testing::TestWithParam<MetricsCase> {};

TEST_P(Metrics, ByHand) {
  const MetricsCase& e = GetParam();
  Fixture f = load(e.fixture);
  DfaMetrics m = compute_metrics(f.a, f.c, f.p);
  EXPECT_EQ(m.parts, e.parts);
  EXPECT_EQ(m.fasteners, e.fasteners);
  EXPECT_NEAR(m.fastener_ratio, static_cast<double>(e.fasteners) / e.parts, 1e-12);
  EXPECT_EQ(m.operations, e.operations);
  EXPECT_EQ(m.distinct_directions, e.distinct);
  EXPECT_EQ(m.reorientations, e.reorientations);
  EXPECT_EQ(m.top_down_steps, e.top_down_steps);
  EXPECT_NEAR(m.top_down_share, e.top_down_share, 1e-12);
  EXPECT_EQ(m.tool_changes, e.tool_changes);
  EXPECT_EQ(m.tools, e.tools);
  EXPECT_EQ(m.nonlinear_steps, e.nonlinear);
  EXPECT_EQ(m.tree_depth, e.depth);
  EXPECT_EQ(m.stack_assembly, e.stack);
  EXPECT_EQ(m.locked_groups, e.locked);
  EXPECT_EQ(m.interferences, e.interferences);
  ASSERT_GE(m.main_direction, 0);
  EXPECT_EQ(direction_label(m.directions[m.main_direction]), e.main_label);
}

INSTANTIATE_TEST_SUITE_P(
    HandWritten, Metrics,
    ::testing::Values(MetricsCase{"bracket", 6, 2, 5, 2, 2, 4, 0.8, 1, 0, 5, false, 0, 0, {"hex_key_4", "phillips_2"}, "-Z"},
                      MetricsCase{"balanced", 4, 0, 3, 1, 0, 3, 1.0, 0, 1, 2, true, 0, 0, {}, "-Z"},
                      MetricsCase{"locked", 4, 0, 1, 1, 0, 1, 1.0, 0, 0, 1, false, 1, 1, {}, "-Y"}),
    [](const auto& info) { return std::string(info.param.fixture); });

TEST(Metrics, EmptyPlanAndLabels) {
  Assembly a;
  a.parts.resize(1);
  Plan p;
  DfaMetrics m = compute_metrics(a, ContactSet{}, p);
  EXPECT_EQ(m.operations, 0);
  EXPECT_EQ(m.top_down_share, 0.0);
  EXPECT_EQ(m.main_direction, -1);
  EXPECT_FALSE(m.stack_assembly);   // nothing was assembled
  EXPECT_EQ(tree_depth(TreeNode{}), 0);
  EXPECT_EQ(direction_label(Vec3(0, 0, -1)), "-Z");
  EXPECT_EQ(direction_label(Vec3(0.03, 1, 0)), "+Y");        // 1.7 deg off +Y
  EXPECT_EQ(direction_label(Vec3(1, 0, 1)), "(0.707, 0, 0.707)");
  EXPECT_TRUE(same_direction(Vec3(0, 0, 1), Vec3(0, std::tan(4.9 * M_PI / 180), 1)));
  EXPECT_FALSE(same_direction(Vec3(0, 0, 1), Vec3(0, std::tan(5.1 * M_PI / 180), 1)));
}

// Steps beyond one translation (issue 12): a rotation and a two-leg path among three steps are counted.
TEST(Metrics, MotionStepsAreCounted) {
  Assembly a;
  a.parts.resize(4);
  Plan p;
  p.steps.resize(3);
  const char* kinds[3] = {"translation", "rotation", "path"};
  for (int k = 0; k < 3; ++k) {
    p.steps[k].index = k + 1;
    p.steps[k].insert_direction = Vec3(0, 0, -1);
    p.steps[k].motion = kinds[k];
  }
  DfaMetrics m = compute_metrics(a, ContactSet{}, p);
  EXPECT_EQ(m.motion_steps, 2);
  EXPECT_EQ(m.rotation_steps, 1);
  EXPECT_EQ(m.path_steps, 1);
}

TEST(Suggestions, Bracket) {
  Fixture f = load("bracket");
  DfaMetrics m = compute_metrics(f.a, f.c, f.p);
  // Without the extended relation: the contacts. The pin's contacts with the base have normals +-Y, +-Z and
  // +X (the direction base may leave pin); moving the pin along +Z (removal for -Z insertion) meets the
  // normal (0,0,-1) of (base, pin) reversed, so the base blocks it.
  auto s = compute_suggestions(f.a, f.c, f.p, m, std::nullopt);
  EXPECT_EQ(kinds(s), (std::vector<std::string>{"odd_direction", "tool_change_fastener"}));
  EXPECT_EQ(s[0].step, 2);
  EXPECT_EQ(s[0].parts, std::vector<std::string>{"pin"});
  EXPECT_EQ(s[0].blockers, std::vector<std::string>{"base"});
  EXPECT_EQ(s[0].blockers_source, "infinitesimal");
  EXPECT_EQ(s[1].step, 4);
  EXPECT_EQ(s[1].parts, std::vector<std::string>{"screw_b"});
  EXPECT_NE(s[1].message.find("hex_key_4"), std::string::npos);
  // With an extended relation: only links from the moving part into the step's base count.
  BlockingLinks ext = {{"pin", "plate"}, {"pin", "base"}, {"pin", "label"}, {"screw_a", "plate"}};
  s = compute_suggestions(f.a, f.c, f.p, m, ext);
  EXPECT_EQ(s[0].blockers, (std::vector<std::string>{"base", "plate"}));   // label is not there yet at step 2
  EXPECT_EQ(s[0].blockers_source, "extended");
}

TEST(Suggestions, LockedGroupAndInterference) {
  Fixture f = load("locked");
  DfaMetrics m = compute_metrics(f.a, f.c, f.p);
  auto s = compute_suggestions(f.a, f.c, f.p, m, std::nullopt);
  EXPECT_EQ(kinds(s), (std::vector<std::string>{"locked_group", "interference"}));
  // Inside {ball, box, lid}: box-lid (2 patches), box-ball (1), the lid-ball interference; not lid-handle.
  EXPECT_EQ(s[0].contacts.size(), 4u);
  EXPECT_NE(s[0].message.find("box blocks ball"), std::string::npos);
  EXPECT_NE(s[0].message.find("settings.interference"), std::string::npos);
  EXPECT_EQ(s[1].parts, (std::vector<std::string>{"lid", "ball"}));
}

TEST(Suggestions, InfinitesimalBlocking) {
  ContactSet c;
  ContactPair p;
  p.a_name = "top";
  p.b_name = "bottom";
  p.patches.push_back({Vec3(0, 0, 1), {}, 1, "face"});   // top may leave bottom along +Z
  c.pairs.push_back(p);
  EXPECT_EQ(infinitesimal_blocking(c, Vec3(0, 0, -1)), (BlockingLinks{{"top", "bottom"}}));
  EXPECT_EQ(infinitesimal_blocking(c, Vec3(0, 0, 1)), (BlockingLinks{{"bottom", "top"}}));
  EXPECT_TRUE(infinitesimal_blocking(c, Vec3(1, 0, 0)).empty());   // sliding is allowed
}

// -------------------------------------------------------------------------------------------- cache

TEST(Cache, KeysFollowContentNamesAndOrder) {
  fs::path d = temp_dir("keys");
  write(d / "a.stl", "solid a");
  write(d / "sub/b.obj", "v 0 0 0");
  write(d / ".hidden", "ignored");
  std::string k1 = KeyBuilder().add_tree("product", d.string()).key();
  EXPECT_EQ(k1, KeyBuilder().add_tree("product", d.string()).key());   // deterministic
  write(d / ".hidden", "changed");
  EXPECT_EQ(k1, KeyBuilder().add_tree("product", d.string()).key());   // hidden files do not count
  write(d / "sub/b.obj", "v 0 0 1");
  std::string k2 = KeyBuilder().add_tree("product", d.string()).key();
  EXPECT_NE(k1, k2);                                                   // content counts
  fs::rename(d / "a.stl", d / "c.stl");
  EXPECT_NE(k2, KeyBuilder().add_tree("product", d.string()).key());   // names count
  EXPECT_NE(KeyBuilder().add("x", "ab").add("y", "c").key(), KeyBuilder().add("x", "a").add("y", "bc").key());
  EXPECT_NE(KeyBuilder().add("arg", "-q").add("arg", "-v").key(), KeyBuilder().add("arg", "-v").add("arg", "-q").key());
  EXPECT_NE(KeyBuilder().add_file("f", (d / "missing").string()).key(), KeyBuilder().add("f", "").key());
  EXPECT_EQ(hash_file((d / "c.stl").string()), hash_string("solid a"));
  EXPECT_EQ(hash_string("").size(), 32u);
  EXPECT_THROW(hash_file((d / "nope").string()), InputError);
}

TEST(Cache, RoundTripHitsAndMisses) {
  fs::path d = temp_dir("cache");
  write(d / "plan.json", "{}");
  Cache c;
  c.stages["plan"] = {"k1", 3, hash_outputs(d.string(), {"plan.json"})};
  write_cache(d.string(), c);
  Cache r = read_cache(d.string());
  ASSERT_EQ(r.stages.count("plan"), 1u);
  EXPECT_EQ(r.stages["plan"].exit_code, 3);
  EXPECT_TRUE(cache_hit(&r.stages["plan"], "k1", d.string()));
  EXPECT_FALSE(cache_hit(&r.stages["plan"], "k2", d.string()));       // inputs changed
  EXPECT_FALSE(cache_hit(nullptr, "k1", d.string()));
  write(d / "plan.json", "{\"edited\": true}");
  EXPECT_FALSE(cache_hit(&r.stages["plan"], "k1", d.string()));       // output edited
  fs::remove(d / "plan.json");
  EXPECT_FALSE(cache_hit(&r.stages["plan"], "k1", d.string()));       // output gone
  write(d / kCacheFile, "{not json");
  EXPECT_TRUE(read_cache(d.string()).stages.empty());                  // a damaged cache costs a rerun only
}

// ------------------------------------------------------------------------------------------- report

namespace {
fs::path work_dir_from(const std::string& fixture, const std::string& name, bool images = true) {
  fs::path d = temp_dir(name);
  for (const char* f : {"assembly.json", "contacts.json", "plan.json"}) fs::copy_file(kData / fixture / f, d / f);
  if (images) {
    Plan p = plan_from_json(read_json_file((d / "plan.json").string()), "plan.json");
    for (const auto& s : p.steps) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "steps/step-%03d.png", s.index);
      write(d / buf, "png");
    }
    write(d / "exploded.png", "png");
    write(d / "assembled.png", "png");
  }
  return d;
}
const std::vector<std::string> kMetricKeys = {
    "parts", "fasteners", "fastener_ratio", "operations", "distinct_directions", "directions", "main_direction",
    "reorientations", "top_down_steps", "top_down_share", "tools", "tool_changes", "nonlinear_steps", "tree_depth",
    "stack_assembly", "locked_groups", "interferences"};
}  // namespace

TEST(Report, JsonAndEscapedHtml) {
  fs::path d = work_dir_from("bracket", "report");
  ReportSettings s{d.string(), (d / "no-bin").string(), 0};
  EXPECT_EQ(write_report(s), "complete");
  json r = read_json_file((d / "report.json").string());
  EXPECT_EQ(r["format"], "asmplan-report");
  EXPECT_EQ(r["status"], "complete");
  for (const auto& k : kMetricKeys) EXPECT_TRUE(r["metrics"].contains(k)) << k;
  EXPECT_EQ(r["metrics"]["reorientations"], 2);
  ASSERT_EQ(r["steps"].size(), 5u);
  EXPECT_EQ(r["steps"][1]["direction"], "+X");
  EXPECT_EQ(r["steps"][1]["image"], "steps/step-002.png");
  EXPECT_EQ(r["images"]["exploded"], "exploded.png");
  // The tree, flat in preorder: 5 inner nodes and 6 leaves; the root is step 5 with [base, moving].
  const json& nodes = r["tree"]["nodes"];
  ASSERT_EQ(nodes.size(), 11u);
  EXPECT_EQ(r["tree"]["root"], 0);
  EXPECT_EQ(nodes[0]["step"], 5);
  EXPECT_EQ(nodes[0]["size"], 6);
  EXPECT_EQ(nodes[nodes[0]["children"][1].get<int>()]["parts"], json{"label"});
  EXPECT_EQ(nodes[nodes[0]["children"][0].get<int>()]["step"], 4);
  EXPECT_EQ(r["suggestions"][0]["blockers_source"], "infinitesimal");
  bool said = false;   // no asmplan-plan in the bin dir: the report says it fell back to the contacts
  for (const auto& w : r["warnings"]) said |= w["message"].get<std::string>().find("unavailable") != std::string::npos;
  EXPECT_TRUE(said);
  std::string html = read_file((d / "report.html").string());
  EXPECT_NE(html.find("bracket &lt;test&gt; &amp; co"), std::string::npos);
  EXPECT_EQ(html.find("bracket <test>"), std::string::npos);
  EXPECT_NE(html.find("src='steps/step-005.png'"), std::string::npos);
  // Each step image is a link to the full-size PNG, on its own row spanning the table (readable captions).
  EXPECT_NE(html.find("<tr class=stepimg><td colspan=6><a href='steps/step-002.png'"), std::string::npos);
  EXPECT_EQ(html.find("max-width:420px"), std::string::npos);
  EXPECT_NE(html.find("step 2</span> + pin"), std::string::npos);   // the tree reads as the sequence
  EXPECT_NE(html.find("exploded.png"), std::string::npos);
  EXPECT_EQ(html_escape("<a href='x'>&\"</a>"), "&lt;a href=&#39;x&#39;&gt;&amp;&quot;&lt;/a&gt;");
}

TEST(Report, MissingImagesAreWarningsAndUnknownPartsAreBadInput) {
  fs::path d = work_dir_from("locked", "report_locked", false);
  ReportSettings s{d.string(), (d / "no-bin").string(), 0};
  EXPECT_EQ(write_report(s), "infeasible");
  json r = read_json_file((d / "report.json").string());
  EXPECT_TRUE(r["steps"][0]["image"].is_null());
  EXPECT_GE(r["warnings"].size(), 3u);   // plan warning, step image, exploded, assembled
  EXPECT_EQ(r["locked"][0]["parts"], (json{"ball", "box", "lid"}));
  std::string plan = read_file((d / "plan.json").string());
  write(d / "plan.json", std::regex_replace(plan, std::regex("\"handle\""), "\"ghost\""));
  try {
    build_report(s);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("ghost"), std::string::npos) << e.what();
  }
}

// ------------------------------------------------------------------- driver, with fake stage programs

namespace {

// Fake stage executables that copy a fixture's work files, so that the driver's logic is tested alone.
// import: meshes.bin is the concatenation of the product's *.stl files (a changed part changes it);
// contacts fails with status 2 when a part file contains FAIL_CONTACTS; plan exits 3 for an infeasible or
// partial fixture and answers --blocking; render writes one file per step.
fs::path fake_bin(const std::string& fixture, const std::string& name) {
  fs::path bin = temp_dir(name + "_bin");
  std::string fx = (kData / fixture).string();
  auto script = [&](const char* exe, const std::string& body) {
    write(bin / exe, "#!/bin/bash\nset -e\n" + body);
    fs::permissions(bin / exe, fs::perms::owner_all);
  };
  script("asmplan-import",
         "out=\"$3\"; mkdir -p \"$out\"; cp '" + fx + "/assembly.json' \"$out/\"\n"
         "cat \"$1\"/*.stl > \"$out/meshes.bin\"\necho 'asmplan-import: 6 parts' >&2\n");
  script("asmplan-contacts",
         "if grep -q FAIL_CONTACTS \"$1/meshes.bin\"; then echo \"asmplan-contacts: part pin: broken mesh\" >&2; exit 2; fi\n"
         "cp '" + fx + "/contacts.json' \"$1/\"\n");
  script("asmplan-plan",
         "if [[ \"$*\" == *--blocking=* ]]; then echo '{\"nodes\": [], \"links\": [{\"source\": \"pin\", \"target\": \"plate\"}]}'; exit 0; fi\n"
         "echo \"$*\" >> \"$1/plan.args\"\ncp '" + fx + "/plan.json' \"$1/\"\n"
         "if grep -q '\"status\": \"\\(infeasible\\|partial\\)\"' \"$1/plan.json\"; then exit 3; fi\n");
  script("asmplan-render",
         "rm -rf \"$1/steps\"; mkdir -p \"$1/steps\"; n=$(grep -o '\"index\"' \"$1/plan.json\" | wc -l)\n"
         "for i in $(seq 1 $n); do printf 'png%d' $i > \"$1/steps/step-$(printf %03d $i).png\"; done\n"
         "echo e > \"$1/exploded.png\"; echo a > \"$1/assembled.png\"\n");
  return bin;
}

fs::path fake_product(const std::string& name) {
  fs::path p = temp_dir(name + "_product");
  write(p / "base.stl", "solid base\nendsolid base\n");
  write(p / "pin.stl", "solid pin\nendsolid pin\n");
  return p;
}

std::vector<bool> ran(const fs::path& out) {
  json t = read_json_file((out / "timings.json").string());
  std::vector<bool> v;
  for (const auto& s : t["stages"]) v.push_back(s["ran"].get<bool>());
  return v;
}

const std::vector<bool> kAll = {true, true, true, true, true};
const std::vector<bool> kNone = {false, false, false, false, false};

}  // namespace

TEST(Driver, CachesRerunsAndForces) {
  fs::path bin = fake_bin("bracket", "drv"), prod = fake_product("drv"), out = temp_dir("drv_out") / "w";
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;
  RunResult r = run_pipeline(s);
  ASSERT_EQ(r.exit_code, 0) << r.message;
  EXPECT_EQ(r.status, "complete");
  EXPECT_EQ(ran(out), kAll);
  json rep = read_json_file((out / "report.json").string());
  EXPECT_EQ(rep["suggestions"][0]["blockers_source"], "extended");   // from the fake --blocking
  EXPECT_EQ(rep["suggestions"][0]["blockers"], json{"plate"});
  json t = read_json_file((out / "timings.json").string());
  EXPECT_GT(t["stages"][0]["max_rss_kb"].get<long>(), 0);              // the child's peak memory (wait4)

  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), kNone);                                          // nothing changed: all skipped

  write(prod / "pin.stl", "solid pin\n  facet\nendsolid pin\n");      // a part file changed
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), kAll);                                           // meshes.bin changed: all downstream

  write(prod / "notes.txt", "x");                                      // a product file the fake ignores
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  // import reran with the same outputs, so contacts, plan and render are skipped; the report is always
  // rewritten once anything ran (it is removed first, so that a run killed halfway leaves none).
  EXPECT_EQ(ran(out), (std::vector<bool>{true, false, false, false, true}));

  s.from = "plan";
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), (std::vector<bool>{false, false, true, true, true}));
  s.from.clear();
  s.force = true;
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), kAll);
  s.force = false;

  write(out / "plan.json", "{\"status\": \"complete\", \"steps\": []}");   // an output edited by hand
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), (std::vector<bool>{false, false, true, false, true}));   // plan reran, restored it

  s.stage_args["plan"] = {"--strategy=balanced"};                      // arguments are part of the key
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), (std::vector<bool>{false, false, true, false, true}));
}

TEST(Driver, FailingStageLeavesAFailureReport) {
  fs::path bin = fake_bin("bracket", "fail"), prod = fake_product("fail"), out = temp_dir("fail_out");
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;
  ASSERT_EQ(run_pipeline(s).exit_code, 0);
  ASSERT_EQ(read_json_file((out / "report.json").string())["status"], "complete");
  write(prod / "pin.stl", "solid pin FAIL_CONTACTS\n");
  RunResult r = run_pipeline(s);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.failed_stage, "contacts");
  EXPECT_NE(r.message.find("stage contacts failed with exit status 2"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("part pin: broken mesh"), std::string::npos) << r.message;   // the stage's own words
  json rep = read_json_file((out / "report.json").string());
  EXPECT_EQ(rep["status"], "failed");                                  // not the complete one from before
  EXPECT_EQ(rep["failed_stage"], "contacts");
  EXPECT_EQ(rep["exit"], 2);
  EXPECT_NE(read_file((out / "report.html").string()).find("FAILED"), std::string::npos);
  EXPECT_NE(rep["summary"].get<std::string>().find("part pin: broken mesh"), std::string::npos) << rep["summary"];
  // The stage and its status once (issue 29 item 17): not "...(exit status 2): stage contacts failed with...".
  EXPECT_EQ(rep["summary"].get<std::string>().find("failed with exit status"), std::string::npos) << rep["summary"];
  EXPECT_NE(rep["summary"].get<std::string>().find("FAILED at stage contacts (exit status 2): "), std::string::npos) << rep["summary"];
  EXPECT_EQ(read_json_file((out / "timings.json").string())["status"], "failed");
  // Repaired: import reruns, contacts and the rest run again (the failed stage was not cached).
  write(prod / "pin.stl", "solid pin\nendsolid pin\n");
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(read_json_file((out / "report.json").string())["status"], "complete");
}

TEST(Driver, StageErrorKeepsTheMeaningfulLine) {
  // A stage that says what is wrong, then CLI11's hint: the summary keeps the error, not the hint.
  fs::path bin = fake_bin("bracket", "errline"), prod = fake_product("errline"), out = temp_dir("errline_out");
  std::string long_path(300, 'x');   // one unbroken word, wider than the page
  write(bin / "asmplan-contacts",
        "#!/bin/bash\necho 'asmplan-contacts: reading meshes' >&2\n"
        "echo 'asmplan-contacts: error: /data/" + long_path + "/pin.stl: part pin: 3 open edges' >&2\n"
        "echo 'Run with --help for more information.' >&2\nexit 2\n");
  fs::permissions(bin / "asmplan-contacts", fs::perms::owner_all);
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;
  RunResult r = run_pipeline(s);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.message.find("exit status 2: asmplan-contacts: error: /data/"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("part pin: 3 open edges"), std::string::npos) << r.message;
  EXPECT_EQ(r.message.find("Run with --help"), std::string::npos) << r.message;
  json rep = read_json_file((out / "report.json").string());
  EXPECT_NE(rep["summary"].get<std::string>().find("part pin: 3 open edges"), std::string::npos) << rep["summary"];
  ASSERT_EQ(rep["stage_messages"].size(), 3u);                         // every line the stage wrote
  EXPECT_EQ(rep["stage_messages"][0], "asmplan-contacts: reading meshes");
  std::string html = read_file((out / "report.html").string());
  EXPECT_NE(html.find("part pin: 3 open edges"), std::string::npos);
  EXPECT_NE(html.find("overflow-wrap:anywhere"), std::string::npos);   // the long line wraps
  EXPECT_NE(html.find("white-space:pre-wrap"), std::string::npos);
}

TEST(Driver, StrategyIsForwardedToPlanAndKeyed) {
  fs::path bin = fake_bin("bracket", "strat"), prod = fake_product("strat"), out = temp_dir("strat_out");
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;
  s.strategy = "balanced";
  ASSERT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_NE(read_file((out / "plan.args").string()).find("--strategy=balanced"), std::string::npos);
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), kNone);                                          // same strategy: cached
  s.strategy = "linear";
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), (std::vector<bool>{false, false, true, false, true}));   // another strategy: plan reruns
  std::string args = read_file((out / "plan.args").string());
  EXPECT_NE(args.find("--strategy=linear"), std::string::npos) << args;
  s.strategy = "bogus";
  EXPECT_THROW(run_pipeline(s), InputError);
}

TEST(Driver, TimeLimitIsForwardedToPlanAndKeyed) {
  fs::path bin = fake_bin("bracket", "tlim"), prod = fake_product("tlim"), out = temp_dir("tlim_out");
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;
  s.time_limit = "30";
  ASSERT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_NE(read_file((out / "plan.args").string()).find("--time-limit=30"), std::string::npos);
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), kNone);                                          // same limit: cached
  s.time_limit = "2.5";
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
  EXPECT_EQ(ran(out), (std::vector<bool>{false, false, true, false, true}));   // another limit: plan reruns
  EXPECT_NE(read_file((out / "plan.args").string()).find("--time-limit=2.5"), std::string::npos);
  for (const char* bad : {"-3", "abc", "1e999", "5s"}) {   // 0 is no limit (issue 29)
    s.time_limit = bad;
    EXPECT_THROW(run_pipeline(s), InputError) << bad;
  }
}

TEST(Driver, PartialPlanIsAResultWithExit3) {
  // The plan stage's time limit ran out: the plan is partial, rendered and reported with its limits.
  fs::path bin = fake_bin("partial", "part"), prod = fake_product("part"), out = temp_dir("part_out");
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;
  RunResult r = run_pipeline(s);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.status, "partial");
  EXPECT_EQ(read_json_file((out / "timings.json").string())["status"], "partial");
  json rep = read_json_file((out / "report.json").string());
  EXPECT_EQ(rep["status"], "partial");
  EXPECT_EQ(rep["plan"]["limits"], 1);
  ASSERT_EQ(rep["limits"].size(), 1u);
  EXPECT_EQ(rep["limits"][0]["search"], "time limit");
  // 2 steps place screw_b and the label onto the unsplit group of 4 parts (issue 29 item 6: not "6 of 6").
  EXPECT_NE(rep["summary"].get<std::string>().find(
                "the plan is PARTIAL: it places 2 of 6 parts (4 not taken apart), stopped at the time limit: raise --time-limit"),
            std::string::npos) << rep["summary"];
  // The report stage exits as `asmplan report` does: 3 for a partial plan (issue 29 item 20).
  json tj = read_json_file((out / "timings.json").string());
  ASSERT_EQ(tj["stages"].back()["stage"], "report");
  EXPECT_EQ(tj["stages"].back()["exit"], 3);
  std::string html = read_file((out / "report.html").string());
  EXPECT_NE(html.find("<h2>Search limits</h2>"), std::string::npos);
  EXPECT_NE(html.find("30 s ran out while splitting {base, pin, plate, screw_a}"), std::string::npos);
  EXPECT_NE(html.find("class='status partial'"), std::string::npos);
  EXPECT_NE(html.find("<li>base, pin, plate, screw_a</li>"), std::string::npos);   // the unsplit leaf
  EXPECT_TRUE(fs::exists(out / "steps/step-002.png"));
  EXPECT_EQ(run_pipeline(s).exit_code, 3);                             // cached: still partial
  EXPECT_EQ(run_pipeline(s).status, "partial");
}

TEST(Report, DeepLinearTreeIsFlatAndReadsAsASequence) {
  // 3000 parts added one by one: the tree is 2999 levels deep; report.json stays shallow and the page
  // lists the steps in order (no recursion on the way).
  const int n = 3000;
  fs::path d = temp_dir("report_deep");
  Assembly a;
  a.name = "tower";
  a.tolerance = 0.01;
  Plan p;
  TreeNode chain{{"b0"}, 0, {}, ""};
  ContactSet c;
  c.tolerance = 0.01;
  for (int k = 0; k < n; ++k) {
    Part part;
    part.id = k;
    part.name = "b" + std::to_string(k);
    part.triangles = 12;
    part.vertices = 8;
    part.box = {Vec3(0, 0, k), Vec3(1, 1, k + 1)};
    a.parts.push_back(part);
    if (k == 0) continue;
    p.steps.push_back(Step{k, {part.name}, {"b" + std::to_string(k - 1)}, Vec3(0, 0, -1), "translation", {}, "", {}, true, {}});
    TreeNode up;
    up.step = k;
    up.children.reserve(2);
    up.children.push_back(std::move(chain));
    up.children.push_back(TreeNode{{part.name}, 0, {}, ""});
    chain = std::move(up);
  }
  p.tree = std::move(chain);
  write_json_file((d / "assembly.json").string(), to_json(a));
  write_json_file((d / "contacts.json").string(), to_json(c));
  write_json_file((d / "plan.json").string(), to_json(p));
  ReportSettings s{d.string(), (d / "no-bin").string(), 0};
  EXPECT_EQ(write_report(s), "complete");
  json r = read_json_file((d / "report.json").string());
  EXPECT_EQ(r["tree"]["nodes"].size(), static_cast<std::size_t>(2 * n - 1));
  EXPECT_EQ(r["metrics"]["tree_depth"], n - 1);
  std::string text = read_file((d / "report.json").string());
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t k = 0; k < text.size(); ++k) {
    char ch = text[k];
    if (in_string) {
      if (ch == '\\') ++k;
      else if (ch == '"') in_string = false;
    } else if (ch == '"') in_string = true;
    else if (ch == '[' || ch == '{') deepest = std::max(deepest, ++depth);
    else if (ch == ']' || ch == '}') --depth;
  }
  EXPECT_LE(deepest, 5);
  std::string html = read_file((d / "report.html").string());
  std::size_t at1 = html.find("step 1</span> + b1<"), at2999 = html.find("step 2999</span> + b2999<");
  ASSERT_NE(at1, std::string::npos);
  ASSERT_NE(at2999, std::string::npos);
  EXPECT_LT(at1, at2999);
  EXPECT_LT(html.find("<ul class=tree><li>b0</li>"), at1);
}

TEST(Process, ErrorSummary) {
  // The first line with "error" wins, wherever it is; else the last (up to 3) lines without CLI11's hint.
  EXPECT_EQ(error_summary({"asmplan-plan: 4 parts", "asmplan-plan: error: plan.json: bad step", "Run with --help for more information."}),
            "asmplan-plan: error: plan.json: bad step");
  EXPECT_EQ(error_summary({"The following arguments were not expected: bogus --strategy",
                           "Run with --help for more information."}),
            "The following arguments were not expected: bogus --strategy");
  EXPECT_EQ(error_summary({"a", "b", "", "c", "d"}), "b | c | d");
  EXPECT_EQ(error_summary({"x"}, "scrolled out: Error 5"), "scrolled out: Error 5");
  EXPECT_EQ(error_summary({}), "");
  EXPECT_EQ(error_lines({"p", "q"}, "e: error"), (std::vector<std::string>{"e: error", "...", "p", "q"}));
  EXPECT_EQ(error_lines({"e: error", "q"}, "e: error"), (std::vector<std::string>{"e: error", "q"}));
  // run_child remembers the first error line even after it scrolled out of the kept last lines.
  ChildOptions co;
  co.tee_stderr = true;
  co.silence_stderr = true;
  co.keep_lines = 2;
  ChildResult r = run_child({"/bin/sh", "-c", "echo 'x: error: first' >&2; echo a >&2; echo b >&2; echo c >&2; exit 2"}, co);
  EXPECT_EQ(r.last_err_lines, (std::vector<std::string>{"b", "c"}));
  EXPECT_EQ(r.first_error_line, "x: error: first");
}

TEST(Driver, InfeasibleIsAResultWithExit3) {
  fs::path bin = fake_bin("locked", "inf"), prod = fake_product("inf"), out = temp_dir("inf_out");
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;
  RunResult r = run_pipeline(s);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.status, "infeasible");
  json rep = read_json_file((out / "report.json").string());
  EXPECT_EQ(rep["status"], "infeasible");
  EXPECT_EQ(rep["locked"].size(), 1u);
  EXPECT_TRUE(fs::exists(out / "steps/step-001.png"));                 // the partial plan is rendered
  // No efficiency for a product that cannot be assembled (issue 25 defect 5), as for a partial plan.
  EXPECT_TRUE(rep["dfa"].contains("withheld")) << rep["dfa"].dump();
  const std::string summary = rep["summary"].get<std::string>();
  EXPECT_EQ(summary.find("% (N_min"), std::string::npos) << summary;
  EXPECT_NE(summary.find("no DFA efficiency (the plan is infeasible)"), std::string::npos) << summary;
  EXPECT_EQ(read_file((out / "report.html").string()).find("Redesign target"), std::string::npos);
  EXPECT_EQ(run_pipeline(s).exit_code, 3);                             // cached: still infeasible
  EXPECT_EQ(ran(out), kNone);
}

TEST(Driver, BadDirectories) {
  fs::path bin = fake_bin("bracket", "bad"), prod = fake_product("bad"), empty = temp_dir("bad_empty");
  write(empty / "readme.txt", "no parts here");
  RunSettings s;
  s.bin_dir = bin.string();
  s.verbosity = 0;
  auto message = [&](const std::string& dir, const std::string& out) -> std::string {
    s.product_dir = dir;
    s.out_dir = out;
    try {
      run_pipeline(s);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message(empty.string(), (empty.parent_path() / "bad_o1").string()).find("not a product directory"), std::string::npos);
  EXPECT_NE(message((empty / "nope").string(), "o").find("no such product directory"), std::string::npos);
  EXPECT_NE(message((prod / "base.stl").string(), "o").find("not a directory"), std::string::npos);
  EXPECT_NE(message(prod.string(), (prod / "out").string()).find("inside the product directory"), std::string::npos);
  EXPECT_NE(message(prod.string(), prod.string()).find("inside the product directory"), std::string::npos);
  EXPECT_FALSE(fs::exists(prod / "out"));
  s.from = "bogus";
  EXPECT_NE(message(prod.string(), (empty.parent_path() / "bad_o2").string()).find("not a stage"), std::string::npos);
  s.from.clear();
  {   // a second run on the same work directory while one holds it
    fs::path busy = empty.parent_path() / "bad_busy";
    fs::create_directories(busy);
    int fd = ::open((busy / ".asmplan-lock").c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_EQ(::flock(fd, LOCK_EX), 0);
    EXPECT_NE(message(prod.string(), busy.string()).find("another asmplan run"), std::string::npos);
    ::close(fd);
  }
  fs::remove(bin / "asmplan-render");                                  // a stage that is not built
  RunResult r = run_pipeline([&] { RunSettings t = s; t.product_dir = prod.string(); t.out_dir = (empty.parent_path() / "bad_o3").string(); return t; }());
  EXPECT_EQ(r.exit_code, kExitInternal);
  EXPECT_EQ(r.failed_stage, "render");
  EXPECT_NE(r.message.find("asmplan-render"), std::string::npos);
}

TEST(Process, ExitStatusRusageAndCapture) {
  ChildOptions co;
  co.capture_stdout = true;
  co.tee_stderr = true;
  co.silence_stderr = true;
  ChildResult r = run_child({"/bin/sh", "-c", "echo out; echo err1 >&2; echo err2 >&2; exit 7"}, co);
  EXPECT_EQ(r.exit_code, 7);
  EXPECT_EQ(r.out, "out\n");
  EXPECT_EQ(r.last_err_lines, (std::vector<std::string>{"err1", "err2"}));
  EXPECT_GT(r.max_rss_kb, 0);
  r = run_child({"/bin/sh", "-c", "kill -9 $$"}, co);
  EXPECT_EQ(r.signal, 9);
  EXPECT_EQ(r.exit_code, 137);
  co.timeout_s = 0.2;                                                  // a child that hangs is killed
  r = run_child({"/bin/sh", "-c", "echo started >&2; exec sleep 30"}, co);
  EXPECT_TRUE(r.timed_out);
  EXPECT_EQ(r.signal, 9);
  EXPECT_LT(r.wall_s, 5.0);
  co.timeout_s = 0;
  r = run_child({"/nonexistent/asmplan-x"}, co);
  EXPECT_FALSE(r.launched);
  EXPECT_EQ(r.exit_code, 127);
  EXPECT_EQ(shell_quote({"a b", "c", "it's"}), "'a b' c 'it'\\''s'");
}

TEST(Batch, NamesAreUnique) {
  EXPECT_EQ(batch_names({"x/bolted", "y/bolted", "stack/", "y/bolted"}),
            (std::vector<std::string>{"bolted", "bolted-2", "stack", "bolted-3"}));
}

TEST(Batch, SummaryAcrossProducts) {
  // The batch runs the real `asmplan` driver, with the fake stages (--bin) so that statuses are known.
  fs::path asmplan = fs::path(ASMPLAN_BIN) / "asmplan";
  ASSERT_TRUE(fs::is_regular_file(asmplan)) << asmplan << " is not built";
  fs::path good_bin = fake_bin("bracket", "batch_good");
  fs::path tmp = temp_dir("batch");
  fs::path a = fake_product("batch_a"), b = fake_product("batch_b"), empty = tmp / "empty";
  fs::create_directories(empty);
  BatchSettings s;
  s.product_dirs = {a.string(), b.string(), empty.string()};
  s.out_dir = (tmp / "out").string();
  s.jobs = 2;
  s.verbosity = 0;
  s.run_args = {"--bin", good_bin.string()};
  s.asmplan_exe = asmplan.string();
  std::vector<BatchRow> rows;
  EXPECT_EQ(run_batch(s, &rows), 2);   // the first failure's status: the empty directory is bad input
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].status, "complete");
  EXPECT_EQ(rows[0].parts, 6);
  EXPECT_EQ(rows[0].steps, 5);
  EXPECT_EQ(rows[0].reorientations, 2);
  EXPECT_EQ(rows[1].status, "complete");
  EXPECT_EQ(rows[2].status, "failed");
  EXPECT_EQ(rows[2].exit_code, 2);
  EXPECT_NE(read_file((tmp / "out" / rows[2].product / "run.log").string()).find("not a product directory"), std::string::npos);
  std::string csv = read_file((tmp / "out" / "summary.csv").string());
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);   // header and one line per product
  EXPECT_EQ(csv.rfind("product,status,exit_code,time_s,parts,steps", 0), 0u);
  json j = read_json_file((tmp / "out" / "summary.json").string());
  ASSERT_EQ(j["products"].size(), 3u);
  EXPECT_EQ(j["products"][0]["metrics"]["tree_depth"], 5);
  EXPECT_EQ(j["products"][2]["status"], "failed");
  EXPECT_TRUE(j["products"][2]["parts"].is_null());
}

// -------------------------------------------------------------------- end to end, the real stages

namespace {

const fs::path kBin = ASMPLAN_BIN;

struct RunOut {
  int code;
  std::string err;
};

RunOut sh(const std::string& cmd, const fs::path& err_file) {
  int st = std::system((cmd + " 2> '" + err_file.string() + "'").c_str());
  RunOut r{WIFEXITED(st) ? WEXITSTATUS(st) : -1, ""};
  std::error_code ec;
  if (fs::exists(err_file, ec)) r.err = read_file(err_file.string());
  return r;
}

// Every executable `asmplan run` needs; the test fails loudly (not skips) when one is missing.
std::string missing_executables() {
  std::string m;
  for (const char* e : {"asmplan", "asmplan-import", "asmplan-contacts", "asmplan-plan", "asmplan-render"})
    if (!fs::is_regular_file(kBin / e)) m += std::string(m.empty() ? "" : ", ") + e;
  return m;
}

std::vector<fs::path> samples() {
  std::vector<fs::path> v;
  std::error_code ec;
  if (fs::is_directory(ASMPLAN_SAMPLES, ec))
    for (const auto& e : fs::directory_iterator(ASMPLAN_SAMPLES))
      if (e.is_directory() && (fs::exists(e.path() / "product.json")))
        v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

// Expected `asmplan run` exit status per sample; a sample not listed must give 0 or 3 and say which.
int expected_status(const std::string& name) {
  // From samples/README.md: bolted-blocked is locked by tool access; enclosed is one rigid unit (its content
  // lies in the box's closed void: joined, issue 22).
  static const std::map<std::string, int> e = {{"stack", 0},          {"peg", 0},          {"interlock", 0},
                                               {"bolted", 0},         {"bolted-covered", 0}, {"bracket", 0},
                                               {"enclosed", 0},       {"bolted-blocked", 3}};
  auto it = e.find(name);
  return it == e.end() ? -1 : it->second;
}

}  // namespace

TEST(EndToEnd, EverySample) {
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing
                               << " -- the end-to-end test cannot run until every stage has landed";
  auto all = samples();
  ASSERT_FALSE(all.empty()) << "no samples with product.json under " << ASMPLAN_SAMPLES;
  fs::path tmp = temp_dir("e2e");
  for (const auto& sample : all) {
    SCOPED_TRACE(sample.filename().string());
    fs::path out = tmp / sample.filename();
    RunOut r = sh("'" + (kBin / "asmplan").string() + "' run '" + sample.string() + "' -o '" + out.string() + "'",
                  tmp / "err.txt");
    int want = expected_status(sample.filename().string());
    if (want >= 0) EXPECT_EQ(r.code, want) << r.err;
    else EXPECT_TRUE(r.code == 0 || r.code == 3) << r.err;
    if (r.code != 0 && r.code != 3) continue;
    // The last line names the report.
    EXPECT_NE(r.err.rfind("asmplan: report: " + (out / "report.html").string()), std::string::npos) << r.err;
    json rep = read_json_file((out / "report.json").string());
    // Exit 3: infeasible, or partial.
    if (r.code == 0) EXPECT_EQ(rep["status"], "complete");
    else EXPECT_TRUE(rep["status"] == "infeasible" || rep["status"] == "partial") << rep["status"];
    for (const auto& k : kMetricKeys) EXPECT_TRUE(rep["metrics"].contains(k)) << k;
    Plan plan = plan_from_json(read_json_file((out / "plan.json").string()), "plan.json");
    std::size_t pngs = 0;
    for (const auto& e : fs::directory_iterator(out / "steps"))
      pngs += e.path().extension() == ".png";
    EXPECT_EQ(pngs, plan.steps.size());
    for (const auto& st : rep["steps"]) EXPECT_TRUE(st["image"].is_string()) << st.dump();
    EXPECT_TRUE(fs::exists(out / "exploded.png"));
    EXPECT_TRUE(fs::exists(out / "report.html"));
    // Second run: every stage skipped.
    RunOut again = sh("'" + (kBin / "asmplan").string() + "' run '" + sample.string() + "' -o '" + out.string() + "'",
                      tmp / "err.txt");
    EXPECT_EQ(again.code, r.code);
    EXPECT_EQ(ran(out), kNone) << again.err;
  }
}

TEST(EndToEnd, ChangedPartFileRerunsFromImport) {
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path src = fs::path(ASMPLAN_SAMPLES) / "stack";
  ASSERT_TRUE(fs::exists(src / "product.json")) << "samples/stack is missing";
  fs::path tmp = temp_dir("e2e_change"), prod = tmp / "stack", out = tmp / "out";
  fs::copy(src, prod, fs::copy_options::recursive);
  std::string run = "'" + (kBin / "asmplan").string() + "' run '" + prod.string() + "' -o '" + out.string() + "'";
  ASSERT_EQ(sh(run, tmp / "err.txt").code, 0);
  // Change one part file: raise block_4's top face from z 60 to z 61 (binary STL: 80-byte header, u32
  // count, then per triangle 12 floats and a u16). Its contact with block_3 stays; the geometry changed.
  fs::path part = prod / "block_4.stl";
  std::string stl = read_file(part.string());
  ASSERT_GE(stl.size(), 84u);
  std::uint32_t n = 0;
  std::memcpy(&n, stl.data() + 80, 4);
  ASSERT_EQ(stl.size(), 84u + 50u * n);
  int moved = 0;
  for (std::uint32_t t = 0; t < n; ++t)
    for (int v = 0; v < 3; ++v) {
      float z;
      std::size_t at = 84 + 50 * t + 12 + 12 * v + 8;
      std::memcpy(&z, stl.data() + at, 4);
      if (z == 60.0f) { z = 61.0f; std::memcpy(stl.data() + at, &z, 4); ++moved; }
    }
  ASSERT_GT(moved, 0);
  write(part, stl);
  RunOut r = sh(run, tmp / "err.txt");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ran(out), kAll) << "every stage reruns after block_4.stl changed: " << r.err;
  json a = read_json_file((out / "assembly.json").string());
  for (const auto& p : a["parts"])
    if (p["name"] == "block_4") {
      EXPECT_DOUBLE_EQ(p["box"]["max"][2].get<double>(), 61.0);
    }
  RunOut again = sh(run, tmp / "err.txt");
  EXPECT_EQ(ran(out), kNone) << again.err;
}

TEST(EndToEnd, BrokenProductFailsNamingTheStage) {
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path tmp = temp_dir("e2e_broken"), prod = tmp / "broken", out = tmp / "out";
  write(prod / "part.stl", "this is not an STL file\n");
  std::string run = "'" + (kBin / "asmplan").string() + "' run '" + prod.string() + "' -o '" + out.string() + "'";
  RunOut r = sh(run, tmp / "err.txt");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("stage import failed with exit status 2"), std::string::npos) << r.err;
  EXPECT_EQ(read_json_file((out / "report.json").string())["status"], "failed");
  fs::create_directories(tmp / "empty");
  r = sh("'" + (kBin / "asmplan").string() + "' run '" + (tmp / "empty").string() + "' -o '" + (tmp / "o2").string() + "'",
         tmp / "err.txt");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not a product directory"), std::string::npos) << r.err;
  r = sh("'" + (kBin / "asmplan").string() + "' run '" + prod.string() + "' -o '" + (prod / "o").string() + "'",
         tmp / "err.txt");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("inside the product directory"), std::string::npos) << r.err;
}

TEST(Driver, CommandLineErrorsExit64WithOneMessage) {
  fs::path asmplan = kBin / "asmplan";
  ASSERT_TRUE(fs::is_regular_file(asmplan)) << asmplan << " is not built";
  fs::path tmp = temp_dir("cli"), prod = fake_product("cli");
  std::string a = "'" + asmplan.string() + "' ";
  std::string p = "'" + prod.string() + "' -o '" + (tmp / "out").string() + "' ";
  RunOut r = sh(a + "batch " + p + "-j 0", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitUsage) << r.err;
  EXPECT_EQ(r.err, "asmplan batch: -j 0: must be at least 1 (runs at a time)\n");
  r = sh(a + "run " + p + "--strategy bogus", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitUsage) << r.err;
  EXPECT_EQ(r.err.rfind("asmplan run: --strategy bogus: expected linear", 0), 0u) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "out"));                               // checked before any stage ran
  r = sh(a + "run " + p + "--strategy balanced -X plan:--strategy=linear", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitUsage) << r.err;
  EXPECT_NE(r.err.find("both set the plan strategy"), std::string::npos) << r.err;
  r = sh(a + "run " + p + "--tolerance 0.1", tmp / "err.txt");        // a stage option given to the driver
  EXPECT_EQ(r.code, kExitUsage) << r.err;
  EXPECT_NE(r.err.find("unknown arguments \"--tolerance 0.1\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("-X STAGE:ARG"), std::string::npos) << r.err;
  r = sh(a + "run " + p + "-X bogus", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitUsage) << r.err;
  EXPECT_NE(r.err.find("expected STAGE:ARG"), std::string::npos) << r.err;
  r = sh(a + "run " + p + "--time-limit -1", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitUsage) << r.err;
  EXPECT_EQ(r.err, "asmplan run: --time-limit -1: expected a number of seconds, 0 or more (0: none)\n");
  r = sh(a + "batch " + p + "--time-limit 10 -X plan:--time-limit=5", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitUsage) << r.err;
  EXPECT_NE(r.err.find("both set the plan stage's time limit"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "out"));
  // verify has its own help (it reads plan.json; the plan stage's help says it writes it).
  int st = std::system((a + "verify --help > '" + (tmp / "help.txt").string() + "' 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(st), 0);
  std::string help = read_file((tmp / "help.txt").string());
  EXPECT_NE(help.find("asmplan verify"), std::string::npos) << help;
  EXPECT_NE(help.find("Reads OUT/plan.json"), std::string::npos) << help;
  EXPECT_NE(help.find("0 clean, 1 violations, 2 bad input"), std::string::npos) << help;
  EXPECT_EQ(help.find("writes OUT/plan.json"), std::string::npos) << help;
  r = sh(a + "verify '" + (tmp / "nowhere").string() + "'", tmp / "err.txt");   // forwarded: the plan stage's bad input
  EXPECT_EQ(r.code, kExitInput) << r.err;
  // What a new user tried: a bad --search-budget and --force with --from are refused before any stage
  // runs; a report of a missing directory is bad input (2, as verify); summary's --product takes three values.
  for (const char* bad : {"--search-budget -1", "--search-budget abc", "--force --from plan"}) {
    r = sh(a + "run " + p + bad, tmp / "err.txt");
    EXPECT_EQ(r.code, kExitUsage) << bad << ": " << r.err;
    EXPECT_FALSE(fs::exists(tmp / "out")) << bad;
  }
  EXPECT_EQ(r.err.find("\n"), r.err.size() - 1) << "one line: " << r.err;
  r = sh(a + "report '" + (tmp / "nowhere").string() + "'", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitInput) << r.err;
  r = sh(a + "summary -o '" + (tmp / "sum").string() + "' --product pen", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitUsage) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "sum" / "summary.csv"));
  // An empty work directory is a failed product with exit 2 (nothing ran), not an internal error (70).
  fs::create_directories(tmp / "empty");
  r = sh(a + "summary -q -o '" + (tmp / "sum").string() + "' --product none '" + prod.string() + "' '" +
             (tmp / "empty").string() + "'", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitInput) << r.err;
  EXPECT_NE(read_file((tmp / "sum" / "summary.csv").string()).find("none,failed,2,"), std::string::npos);
}

// Real products nobody on the team modelled (tests/data/*/expect.json, from helper F's independent oracle
// and replay, bench/replay_check.cpp): import, contacts and plan must give the expected status; a locked
// product names its blocking pairs; the battery holder's 0.02 mm speck is dropped at import (issue 29), and
// where it is kept it is not swept through the floor.
TEST(EndToEnd, RealProductsAsExpected) {
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path tmp = temp_dir("real");
  int seen = 0;
  for (const auto& e : fs::directory_iterator(ASMPLAN_TEST_DATA)) {
    if (!fs::exists(e.path() / "expect.json")) continue;
    ++seen;
    std::string name = e.path().filename().string();
    SCOPED_TRACE(name);
    json want = read_json_file((e.path() / "expect.json").string());
    fs::path out = tmp / name;
    std::string q = "' -q";
    RunOut r = sh("'" + (kBin / "asmplan-import").string() + "' '" + e.path().string() + "' -o '" + out.string() +
                      q + " && '" + (kBin / "asmplan-contacts").string() + "' '" + out.string() + q + " && '" +
                      (kBin / "asmplan-plan").string() + "' '" + out.string() + q,
                  tmp / "err.txt");
    ASSERT_TRUE(r.code == 0 || r.code == 3) << r.err;
    Plan plan = plan_from_json(read_json_file((out / "plan.json").string()), "plan.json");
    std::set<std::string> placed;
    for (const auto& st : plan.steps) {
      placed.insert(st.moving.begin(), st.moving.end());
      placed.insert(st.base.begin(), st.base.end());
    }
    std::string status = want.value("status", "");
    std::vector<std::string> specks = want.value("specks", std::vector<std::string>{});   // dropped at import
    const std::string assembly = read_file((out / "assembly.json").string());
    for (const auto& sp : specks) EXPECT_EQ(assembly.find("\"" + sp + "\""), std::string::npos) << sp;
    if (status == "complete") {
      EXPECT_EQ(plan.status, "complete");
      EXPECT_EQ(placed.size(), want.value("parts", 0u) - specks.size());
    } else {
      EXPECT_TRUE(plan.status == "complete" || !plan.locked.empty()) << "a plan that is not complete names its locked groups";
    }
    if (status == "infeasible" || status.rfind("partial", 0) == 0) EXPECT_NE(plan.status, "complete");
    for (const auto& pair : want.value("locked_pairs", json::array())) {
      bool named = false;
      for (const auto& l : plan.locked) {
        std::set<std::string> g(l.parts.begin(), l.parts.end());
        named = named || (g.count(pair[0].get<std::string>()) && g.count(pair[1].get<std::string>()));
      }
      EXPECT_TRUE(named) << pair.dump();
    }
    for (const auto& st : plan.steps)   // the speck goes in from below, not down through the holder
      if (st.moving == std::vector<std::string>{"Keystone_1042_1x18650_5"}) EXPECT_GT(st.insert_direction.z(), 0.5);
  }
  EXPECT_GE(seen, 5) << "real products with expect.json under " << ASMPLAN_TEST_DATA;
}

// The motion samples of issue 12 (samples/README.md, "Motions beyond one translation"): translations alone
// leave each infeasible, and the locked group's reason names the part that only a rotation or a two-leg
// path frees (`asmplan-plan --no-motions`: this stays true when the planner learns rotations and paths).
TEST(EndToEnd, MotionSamplesNeedMoreThanTranslations) {
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path tmp = temp_dir("motion");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"l-channel", "slider"}, {"slotted-lid", "bar"}, {"hinge-latch", "latch"}, {"hinge-latch-cad", "latch"}};
  for (const auto& [name, part] : cases) {
    SCOPED_TRACE(name);
    fs::path src = fs::path(ASMPLAN_SAMPLES) / name, out = tmp / name;
    ASSERT_TRUE(fs::exists(src / "product.json")) << "samples/" << name << " is missing";
    std::string q = "' -q";
    RunOut r = sh("'" + (kBin / "asmplan-import").string() + "' '" + src.string() + "' -o '" + out.string() + q +
                      " && '" + (kBin / "asmplan-contacts").string() + "' '" + out.string() + q + " && '" +
                      (kBin / "asmplan-plan").string() + "' '" + out.string() + q + " --no-motions",
                  tmp / "err.txt");
    EXPECT_EQ(r.code, 3) << r.err;
    Plan plan = plan_from_json(read_json_file((out / "plan.json").string()), "plan.json");
    EXPECT_EQ(plan.status, "infeasible");
    EXPECT_TRUE(plan.steps.empty());
    ASSERT_EQ(plan.locked.size(), 1u);
    const auto& g = plan.locked[0].parts;
    EXPECT_NE(std::find(g.begin(), g.end(), part), g.end());
    EXPECT_NE(plan.locked[0].reason.find(part + " can start to move along"), std::string::npos) << plan.locked[0].reason;
  }
}

// -------------------------------------------------------------------- faults (issue 16)
// A run killed at any point, two runs on one OUT, a full disk: no file that looks complete but is not,
// and the next run completes with exactly the clean run's outputs.

namespace {

// The files of OUT and their content hashes, leaving out what differs from run to run by design
// (timings.json) and the lock file.
std::map<std::string, std::string> outputs_of(const fs::path& out) {
  std::map<std::string, std::string> m;
  std::error_code ec;
  if (!fs::is_directory(out, ec)) return m;
  for (auto it = fs::recursive_directory_iterator(out, ec); it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    std::string rel = fs::relative(it->path(), out).generic_string();
    if (rel == "timings.json" || rel == ".asmplan-lock") continue;
    m[rel] = hash_file(it->path().string());
  }
  return m;
}

bool is_temporary(const std::string& rel) {
  return rel.find(".tmp.") != std::string::npos || rel.find(".import-tmp") != std::string::npos ||
         rel.rfind(".render.tmp.", 0) == 0;
}

// `asmplan run SAMPLE -o OUT ARGS...` as a child process (stderr to err_file, stdout to /dev/null),
// optionally with a file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored: writes past it fail with EFBIG) and
// with progress as plain lines (ASMPLAN_PROGRESS=lines).
pid_t start_run(const fs::path& sample, const fs::path& out, const fs::path& err_file,
                const std::vector<std::string>& args = {"-q"}, rlim_t fsize = RLIM_INFINITY, bool progress_lines = false) {
  std::string exe = (kBin / "asmplan").string();
  std::vector<std::string> all = {exe, "run", sample.string(), "-o", out.string()};
  all.insert(all.end(), args.begin(), args.end());
  pid_t pid = ::fork();
  if (pid == 0) {
    int fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) ::dup2(fd, 2);
    int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) ::dup2(null, 1);
    if (fsize != RLIM_INFINITY) {
      rlimit r{fsize, fsize};
      ::setrlimit(RLIMIT_FSIZE, &r);
      ::signal(SIGXFSZ, SIG_IGN);
    }
    if (progress_lines) ::setenv("ASMPLAN_PROGRESS", "lines", 1);
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

// Processes whose command line mentions `out` (the stages of a run into it), from /proc.
int processes_using(const fs::path& out) {
  int n = 0;
  std::error_code ec;
  // increment(ec), not ++: an entry of a process that exits while we read /proc must not throw.
  for (fs::directory_iterator it("/proc", ec), end; !ec && it != end; it.increment(ec)) {
    const fs::directory_entry& e = *it;
    std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos || std::stol(pid) == ::getpid()) continue;
    // libstdc++'s filebuf throws from underflow when read() fails (ESRCH: the process exited meanwhile).
    std::string cmd, stat;
    try {
      std::ifstream in(e.path() / "cmdline", std::ios::binary);
      cmd.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      std::ifstream st(e.path() / "stat");
      stat.assign(std::istreambuf_iterator<char>(st), std::istreambuf_iterator<char>());
    } catch (const std::exception&) {
      continue;
    }
    bool zombie = stat.find(") Z ") != std::string::npos;
    if (!zombie && cmd.find(out.string()) != std::string::npos) ++n;
  }
  return n;
}

int wait_status(pid_t pid) {
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

// After a failed or killed run: every file with an output's name is the clean run's, byte for byte
// (a report only together with everything it reports on), and nothing else but temporaries is there.
void expect_nothing_half_written(const fs::path& out, const std::map<std::string, std::string>& clean,
                                 const std::string& when, bool failure_report_allowed = false) {
  auto now = outputs_of(out);
  for (const auto& [rel, h] : now) {
    if (is_temporary(rel) || rel == ".asmplan-cache.json") continue;
    if (failure_report_allowed && (rel == kReportJson || rel == kReportHtml)) {
      EXPECT_EQ(read_json_file((out / kReportJson).string()).value("status", ""), "failed") << when;
      continue;
    }
    auto it = clean.find(rel);
    ASSERT_NE(it, clean.end()) << when << ": unexpected file " << rel;
    EXPECT_EQ(h, it->second) << when << ": " << rel << " differs from the clean run's (half-written?)";
  }
  if (now.count(kReportJson) && !failure_report_allowed) {
    for (const auto& [rel, h] : clean) {
      EXPECT_TRUE(rel == ".asmplan-cache.json" || now.count(rel)) << when << ": a report without " << rel;
    }
  }
}

void expect_clean_rerun(const fs::path& sample, const fs::path& out, const std::map<std::string, std::string>& clean,
                        const std::string& when) {
  pid_t pid = start_run(sample, out, out.string() + ".err");
  int code = wait_status(pid);
  EXPECT_EQ(code, 0) << when << ": " << read_file(out.string() + ".err");
  auto again = outputs_of(out);
  again.erase(".asmplan-cache.json");
  auto want = clean;
  want.erase(".asmplan-cache.json");
  EXPECT_EQ(again, want) << when << ": the rerun's outputs differ from a clean run's";
}

}  // namespace

TEST(Faults, KilledRunLeavesNothingThatLooksCompleteAndTheNextRunCompletes) {
  ASSERT_TRUE(missing_executables().empty()) << missing_executables();
  fs::path tmp = temp_dir("kill");
  const fs::path sample = fs::path(ASMPLAN_SAMPLES) / "stack";
  auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(wait_status(start_run(sample, tmp / "clean", tmp / "clean.err")), 0) << read_file((tmp / "clean.err").string());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto clean = outputs_of(tmp / "clean");
  ASSERT_TRUE(clean.count("plan.json") && clean.count("report.html") && clean.count("exploded.png"));
  // Kill points spread over the whole run (its own duration here), from a fresh OUT each time, and once
  // more a sequence of kills into the same OUT (later runs start from what the killed ones left).
  const std::vector<double> fractions = {0.03, 0.12, 0.25, 0.45, 0.65, 0.85, 0.97};
  for (bool same_out : {false, true}) {
    fs::path out = tmp / (same_out ? "same" : "fresh");
    for (std::size_t k = 0; k < fractions.size(); ++k) {
      std::string when = std::string(same_out ? "same OUT" : "fresh OUT") + ", killed at " +
                         std::to_string(fractions[k] * wall) + " s";
      SCOPED_TRACE(when);
      if (!same_out) fs::remove_all(out);
      pid_t pid = start_run(sample, out, tmp / "killed.err");
      std::this_thread::sleep_for(std::chrono::duration<double>(fractions[k] * wall));
      ::kill(pid, SIGKILL);   // the driver only: its stage dies with it (PR_SET_PDEATHSIG)
      wait_status(pid);
      // Its stage is killed with it (PR_SET_PDEATHSIG); wait until it is gone (a busy machine may take a
      // moment to tear a renderer down), and fail if it lives on as an orphan.
      int alive = 0;
      for (int w = 0; w < 200 && (alive = processes_using(out)) > 0; ++w) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      EXPECT_EQ(alive, 0) << "a stage outlived its killed driver";
      expect_nothing_half_written(out, clean, when);
      if (!same_out) expect_clean_rerun(sample, out, clean, when);
    }
    if (same_out) expect_clean_rerun(sample, out, clean, "after every kill");
    // The rerun swept the killed runs' temporaries.
    for (const auto& [rel, h] : outputs_of(out)) EXPECT_FALSE(is_temporary(rel)) << rel;
  }
}

// The report stage's DFA questions (issue 25) answer within counted budgets: the report again from the same work
// files is the same, byte for byte; Ctrl-C during the planner runs on merged copies ends the run within about a
// second, leaving neither the scratch copies nor a report.
TEST(Faults, ReportIsTheSameOnEveryRunAndStopsAtOnceOnSigint) {
  ASSERT_TRUE(missing_executables().empty()) << missing_executables();
  fs::path tmp = temp_dir("dfa_det"), out = tmp / "out";
  const fs::path sample = fs::path(ASMPLAN_SAMPLES) / "slider-lid";
  const std::string run = "'" + (kBin / "asmplan").string() + "' run '" + sample.string() + "' -o '" + out.string() + "' -q";
  RunOut r = sh(run, tmp / "err1.txt");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string first = read_file((out / "report.json").string());
  r = sh(run + " --from report", tmp / "err2.txt");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(read_file((out / "report.json").string()), first);
  EXPECT_GT(read_json_file((out / "report.json").string())["dfa"].value("replans", 0), 0);   // the planner was asked
  // SIGINT while a merged copy is planned (its scratch directory is there).
  pid_t pid = start_run(sample, out, tmp / "sig.err", {"-q", "--from", "report"});
  auto scratch = [&] {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out, ec))
      if (e.path().filename().string().rfind(".dfa-merge.tmp.", 0) == 0) return true;
    return false;
  };
  bool seen = false;
  for (int w = 0; w < 6000 && !(seen = scratch()); ++w) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(seen) << "no planner run on a merged copy was seen";
  auto t0 = std::chrono::steady_clock::now();
  ::kill(pid, SIGINT);
  EXPECT_EQ(wait_status(pid), 128 + SIGINT);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 3.0);
  EXPECT_FALSE(scratch());
  EXPECT_FALSE(fs::exists(out / "report.json"));
}

TEST(Faults, SecondRunOnTheSameOutRefusesWhileTheLockIsHeld) {
  ASSERT_TRUE(missing_executables().empty()) << missing_executables();
  fs::path tmp = temp_dir("lock");
  const fs::path sample = fs::path(ASMPLAN_SAMPLES) / "stack";
  fs::path out = tmp / "out";
  fs::create_directories(out);
  // Another run holds the lock (as a running `asmplan run` does, with flock on OUT/.asmplan-lock).
  int fd = ::open((out / ".asmplan-lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  auto t0 = std::chrono::steady_clock::now();
  int code = wait_status(start_run(sample, out, tmp / "second.err"));
  double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string err = read_file((tmp / "second.err").string());
  EXPECT_EQ(code, 2) << err;
  EXPECT_NE(err.find(out.string() + ": another asmplan run is using this output directory"), std::string::npos) << err;
  EXPECT_LT(waited, 5.0) << "refuses at once, does not wait";
  auto left = outputs_of(out);
  EXPECT_TRUE(left.empty()) << "the refused run wrote " << left.begin()->first;
  // A real concurrent pair: the first runs, the second (started while it runs) refuses, the first completes.
  ::close(fd);
  pid_t first = start_run(sample, out, tmp / "first.err");
  int second = -1;
  for (int k = 0; k < 100 && second != 2; ++k) {   // until the first run has taken the lock
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    second = wait_status(start_run(sample, out, tmp / "second.err"));
    if (second == 0) break;   // the first had not started yet and this one ran: no pair to test
  }
  EXPECT_EQ(second, 2) << read_file((tmp / "second.err").string());
  EXPECT_EQ(wait_status(first), 0) << read_file((tmp / "first.err").string());
  EXPECT_TRUE(fs::exists(out / kReportHtml));
}

namespace {

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(Faults, SecondRunWithWaitWaitsForTheLockThenRunsOrRefuses) {
  ASSERT_TRUE(missing_executables().empty()) << missing_executables();
  fs::path tmp = temp_dir("lockwait");
  const fs::path sample = fs::path(ASMPLAN_SAMPLES) / "stack";
  fs::path out = tmp / "out";
  fs::create_directories(out);
  const std::string busy = out.string() + ": another asmplan run is using this output directory";
  // O_CLOEXEC: a run started by this test must not inherit (and so hold) this lock itself.
  int fd = ::open((out / ".asmplan-lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  // Held for longer than --wait 3: a line every 2 s while waiting (at 0 and 2 s), then the refusal.
  auto t0 = std::chrono::steady_clock::now();
  int code = wait_status(start_run(sample, out, tmp / "wait.err", {"--wait", "3"}, RLIM_INFINITY, true));
  double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string err = read_file((tmp / "wait.err").string());
  EXPECT_EQ(code, 2) << err;
  EXPECT_GE(waited, 3.0);
  EXPECT_LT(waited, 10.0);
  EXPECT_EQ(count_of(err, busy + "; waiting ("), 2u) << err;
  EXPECT_NE(err.find(busy + " (waited 3 s; --wait)"), std::string::npos) << err;
  EXPECT_TRUE(outputs_of(out).empty()) << "the refused run wrote " << outputs_of(out).begin()->first;
  // Released after 2.5 s: a run waiting up to 60 s (bare --wait would wait 600) takes the lock and completes.
  t0 = std::chrono::steady_clock::now();
  pid_t second = start_run(sample, out, tmp / "wait2.err", {"--wait", "60"}, RLIM_INFINITY, true);
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  ::close(fd);
  code = wait_status(second);
  waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  err = read_file((tmp / "wait2.err").string());
  EXPECT_EQ(code, 0) << err;
  EXPECT_GE(count_of(err, busy + "; waiting ("), 1u) << err;
  EXPECT_GE(waited, 2.5);
  EXPECT_TRUE(fs::exists(out / kReportHtml));
  // A bare --wait before PRODUCT_DIR takes the default, not the directory, as its value.
  fs::path out2 = tmp / "out2";
  std::string exe = (kBin / "asmplan").string();
  int rc = std::system((exe + " run --wait " + sample.string() + " -o " + out2.string() + " -q 2>" + (tmp / "bare.err").string()).c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 0) << read_file((tmp / "bare.err").string());
  // Documented in --help.
  rc = std::system((exe + " run --help >" + (tmp / "help.txt").string()).c_str());
  EXPECT_EQ(rc, 0);
  EXPECT_NE(read_file((tmp / "help.txt").string()).find("--wait"), std::string::npos);
}

namespace {

// A small tmpfs at `dir` (root with CAP_SYS_ADMIN only); false when it cannot be mounted.
bool mount_small_tmpfs(const fs::path& dir, std::size_t bytes) {
  fs::create_directories(dir);
  std::string opts = "size=" + std::to_string(bytes);
  return ::mount("tmpfs", dir.c_str(), "tmpfs", 0, opts.c_str()) == 0;
}

}  // namespace

TEST(Faults, FullDiskGivesAClearErrorAndNoCorruptOutput) {
  ASSERT_TRUE(missing_executables().empty()) << missing_executables();
  fs::path tmp = temp_dir("disk");
  const fs::path sample = fs::path(ASMPLAN_SAMPLES) / "stack";
  ASSERT_EQ(wait_status(start_run(sample, tmp / "clean", tmp / "clean.err")), 0);
  const auto clean = outputs_of(tmp / "clean");
  // The work files are a few KB, the pictures about 50 KB each: with 96 KB the run gets past import,
  // contacts and plan and runs out of room while rendering.
  const std::size_t room = 96 * 1024;
  int tried = 0;
  // 1. A real full file system: a 96 KB tmpfs (needs root); 2. the fallback everywhere: RLIMIT_FSIZE,
  // the largest file a process may write (EFBIG past it, as ENOSPC on a full disk).
  for (int variant = 0; variant < 2; ++variant) {
    fs::path out = tmp / (variant == 0 ? "tmpfs" : "fsize");
    if (variant == 0 && !mount_small_tmpfs(out, room)) {
      std::printf("[ SKIPPED  ] the tmpfs variant: cannot mount a tmpfs here (%s); the RLIMIT_FSIZE one runs\n",
                  std::strerror(errno));
      continue;
    }
    ++tried;
    SCOPED_TRACE(variant == 0 ? "tmpfs of 96 KB" : "RLIMIT_FSIZE 40 KB");
    int code = wait_status(start_run(sample, out, tmp / "full.err", {"-q"}, variant == 0 ? RLIM_INFINITY : 40 * 1024));
    std::string err = read_file((tmp / "full.err").string());
    EXPECT_EQ(code, 2) << err;
    EXPECT_NE(err.find("cannot write"), std::string::npos) << err;
    EXPECT_TRUE(err.find("No space left on device") != std::string::npos || err.find("File too large") != std::string::npos)
        << err;
    EXPECT_NE(err.find("nothing was replaced"), std::string::npos) << err;
    expect_nothing_half_written(out, clean, "full", /*failure_report_allowed=*/true);
    if (variant == 0) {
      ::umount2(out.c_str(), MNT_DETACH);
    } else {
      expect_clean_rerun(sample, out, clean, "after the limit is lifted");
    }
  }
  if (tried == 0) GTEST_SKIP() << "neither a tmpfs nor RLIMIT_FSIZE could be used";
}

// ------------------------------------------------------------------------------------------- 3D view

TEST(Viewer, Base64IsRfc4648) {   // the test vectors of RFC 4648, section 10
  EXPECT_EQ(base64(""), "");
  EXPECT_EQ(base64("f"), "Zg==");
  EXPECT_EQ(base64("fo"), "Zm8=");
  EXPECT_EQ(base64("foo"), "Zm9v");
  EXPECT_EQ(base64("foob"), "Zm9vYg==");
  EXPECT_EQ(base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64(std::string("\xff\xfe\x00", 3)), "//4A");
}

namespace {
// A fake three.js directory with the three files the viewer copies.
fs::path fake_three(const std::string& name) {
  fs::path t = temp_dir(name);
  write(t / "three.min.js", "var THREE={};");
  write(t / "examples/js/loaders/GLTFLoader.js", "THREE.GLTFLoader=function(){};");
  write(t / "examples/js/controls/OrbitControls.js", "THREE.OrbitControls=function(){};");
  write(t / "LICENSE", "MIT");
  return t;
}
struct ThreeDir {   // sets $ASMPLAN_THREE_DIR for one test
  explicit ThreeDir(const std::string& d) { ::setenv("ASMPLAN_THREE_DIR", d.c_str(), 1); }
  ~ThreeDir() { ::unsetenv("ASMPLAN_THREE_DIR"); }
};
}  // namespace

TEST(Viewer, CopiesThreeAndEmbedsTheGlbNextToTheReport) {
  fs::path d = work_dir_from("bracket", "viewer");
  write(d / "steps.glb", std::string("glTF\x02\0\0\0", 8));
  ThreeDir env(fake_three("viewer_three").string());
  ReportSettings s{d.string(), (d / "no-bin").string(), 0};
  write_report(s);
  json r = read_json_file((d / "report.json").string());
  EXPECT_EQ(r["viewer"]["available"], true);
  EXPECT_EQ(r["viewer"]["glb"], "steps.glb");
  EXPECT_EQ(r["viewer"]["glb_bytes"], 8);
  for (const auto& f : r["viewer"]["files"]) EXPECT_TRUE(fs::exists(d / f.get<std::string>())) << f;
  EXPECT_EQ(read_file((d / "viewer/three.min.js").string()), "var THREE={};");
  EXPECT_EQ(read_file((d / "viewer/three-LICENSE.txt").string()), "MIT");
  EXPECT_NE(read_file((d / "viewer/steps-glb.js").string()).find("window.asmplanStepsGlb=\"" + base64(read_file((d / "steps.glb").string())) + "\";"),
            std::string::npos);
  std::string html = read_file((d / "report.html").string());
  EXPECT_NE(html.find("<canvas id=viewer-canvas>"), std::string::npos);
  EXPECT_NE(html.find("id=viewer-step min=0 max=5 "), std::string::npos);   // 5 steps, 0 the exploded view
  EXPECT_NE(html.find("<noscript>"), std::string::npos);
  EXPECT_NE(html.find("<div id=viewer class=viewer style='display:none'>"), std::string::npos) << "hidden without JS";
  EXPECT_NE(html.find("<script defer src='viewer/asmplan-viewer.js'>"), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos) << "no network";
  EXPECT_NE(html.find("src='steps/step-005.png'"), std::string::npos) << "the pictures stay";
}

TEST(Viewer, WithoutThreeOrGlbThePageSaysWhyAndKeepsThePictures) {
  fs::path d = work_dir_from("bracket", "viewer_missing");
  ReportSettings s{d.string(), (d / "no-bin").string(), 0};
  {
    ThreeDir env(fake_three("viewer_three_2").string());
    write_report(s);   // no steps.glb
    json r = read_json_file((d / "report.json").string());
    EXPECT_EQ(r["viewer"]["available"], false);
    EXPECT_NE(r["viewer"]["note"].get<std::string>().find("no steps.glb"), std::string::npos);
  }
  write(d / "steps.glb", "glTF");
  write(d / "viewer/old.js", "stale");
  ThreeDir env((d / "no-such-three").string());
  write_report(s);
  json r = read_json_file((d / "report.json").string());
  EXPECT_EQ(r["viewer"]["available"], false);
  EXPECT_NE(r["viewer"]["note"].get<std::string>().find("three.js not found"), std::string::npos);
  EXPECT_NE(r["viewer"]["note"].get<std::string>().find("libjs-three"), std::string::npos);
  EXPECT_FALSE(fs::exists(d / "viewer")) << "no stale viewer next to a report that does not use it";
  std::string html = read_file((d / "report.html").string());
  EXPECT_NE(html.find("No 3D view: three.js not found"), std::string::npos);
  EXPECT_EQ(html.find("<canvas"), std::string::npos);
  EXPECT_NE(html.find("src='steps/step-005.png'"), std::string::npos);
}

// -------------------------------------------------------------------- duplicates and joined pairs

namespace {
void tree_leaves(const TreeNode& n, std::vector<std::vector<std::string>>& out) {
  if (n.children.empty()) {
    if (!n.parts.empty()) out.push_back(n.parts);
    return;
  }
  for (const auto& c : n.children) tree_leaves(c, out);
}
// A copy of samples/NAME in `dir`, with `edit` applied to its product.json (null: the manifest removed).
fs::path sample_copy(const std::string& name, const fs::path& dir, const std::function<void(json&)>& edit) {
  fs::path src = fs::path(ASMPLAN_SAMPLES) / name;
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(src))
    if (e.is_regular_file()) fs::copy_file(e.path(), dir / e.path().filename(), fs::copy_options::overwrite_existing);
  json m = read_json_file((dir / "product.json").string());
  edit(m);
  if (m.is_null()) fs::remove(dir / "product.json");
  else write_json_file((dir / "product.json").string(), m);
  return dir;
}
}  // namespace

// A duplicate part (a second file with the same solid; two manifest parts on one file; a duplicated screw)
// and a cover sunk 0.3 mm into its base interfere; the default policy joins them: the plan is complete, its
// locked groups are disjoint, every part is in exactly one leaf of the tree (the pair in one), `asmplan
// verify` replays it clean, the contacts stage says which part coincides with which, and no "not
// connected" warning is given for a joined pair. Under the "warn" policy the search separates the pair and
// the plan stage's replay rejects that step (partial, the overlap named); under "error" the contacts stage
// stops (exit 2).
TEST(EndToEnd, DuplicatesAndSunkPartsAreJoinedAndVerified) {
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path tmp = temp_dir("duplicates");
  struct Case {
    std::string label, a, b;   // the interfering pair
    bool coincident;
    fs::path product;
  };
  std::vector<Case> cases;
  {
    fs::path d = sample_copy("stack", tmp / "stack-dup", [](json& m) { m = nullptr; });
    fs::copy_file(d / "block_2.stl", d / "block_2 (copy).stl");
    cases.push_back({"file copy", "block_2 (copy)", "block_2", true, d});
  }
  cases.push_back({"two parts on one file", "block_2", "block_2_twin", true,
                   sample_copy("stack", tmp / "stack-twin", [](json& m) {
                     m["parts"].push_back({{"name", "block_2_twin"}, {"file", "block_2.stl"}});
                   })});
  {
    fs::path d = sample_copy("bolted", tmp / "bolted-dup", [](json& m) {
      m["parts"].push_back({{"name", "screw_1_copy"}, {"file", "screw_1_copy.stl"}});
    });
    fs::copy_file(d / "screw_1.stl", d / "screw_1_copy.stl");
    cases.push_back({"duplicated screw", "screw_1", "screw_1_copy", true, d});
  }
  cases.push_back({"cover sunk 0.3 mm", "base", "cover", false, sample_copy("bolted", tmp / "bolted-sunk", [](json& m) {
                     for (auto& p : m["parts"])
                       if (p["name"] == "cover")
                         p["transform"] = {{"rotation", {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}, {"translation", {0, 0, -0.3}}};
                   })});
  auto stage = [&](const std::string& exe, const fs::path& out, const std::string& args) {
    return sh("'" + (kBin / exe).string() + "' '" + out.string() + "' " + args, tmp / "err.txt");
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    fs::path out = tmp / ("out-" + c.product.filename().string());
    RunOut imp = sh("'" + (kBin / "asmplan-import").string() + "' '" + c.product.string() + "' -o '" + out.string() + "' -q",
                    tmp / "err.txt");
    ASSERT_EQ(imp.code, 0) << imp.err;
    RunOut con = stage("asmplan-contacts", out, "");
    ASSERT_EQ(con.code, 0) << con.err;
    ContactSet cs = contacts_from_json(read_json_file((out / "contacts.json").string()), "contacts.json",
                                       assembly_from_json(read_json_file((out / "assembly.json").string()), "assembly.json"));
    ASSERT_EQ(cs.interferences.size(), 1u) << con.err;
    const Interference& x = cs.interferences[0];
    EXPECT_EQ(std::set<std::string>({x.a_name, x.b_name}), std::set<std::string>({c.a, c.b}));
    EXPECT_EQ(x.coincident, c.coincident);
    std::string copy = c.a.size() > c.b.size() ? c.a : c.b, original = copy == c.a ? c.b : c.a;
    EXPECT_EQ(con.err.find(copy + " coincides with " + original + ": a duplicate?") != std::string::npos, c.coincident)
        << con.err;
    RunOut plan = stage("asmplan-plan", out, "");
    EXPECT_EQ(plan.code, 0) << plan.err;
    EXPECT_EQ(plan.err.find("not connected"), std::string::npos) << plan.err;
    Plan p = plan_from_json(read_json_file((out / "plan.json").string()), "plan.json");
    EXPECT_EQ(p.status, "complete");
    for (const auto& w : p.warnings) EXPECT_EQ(w.find("not connected"), std::string::npos) << w;
    EXPECT_EQ(std::count(p.warnings.begin(), p.warnings.end(), copy + " coincides with " + original + ": a duplicate?"),
              c.coincident ? 1 : 0);
    std::map<std::string, int> in_locked, in_leaf;
    for (const auto& g : p.locked)
      for (const auto& n : g.parts) ++in_locked[n];
    for (const auto& [n, k] : in_locked) EXPECT_EQ(k, 1) << n << " is in " << k << " locked groups";
    std::vector<std::vector<std::string>> lv;
    tree_leaves(p.tree, lv);
    bool together = false;
    for (const auto& l : lv) {
      for (const auto& n : l) ++in_leaf[n];
      together |= std::count(l.begin(), l.end(), c.a) && std::count(l.begin(), l.end(), c.b);
    }
    // A duplicate is joined; a cover sunk into its base is an insertion (issue 22: contacts.json records it,
    // the plan lowers the cover into the base as a step), so it is not one leaf with it.
    EXPECT_EQ(together, c.coincident) << c.a << " and " << c.b;
    Assembly a = assembly_from_json(read_json_file((out / "assembly.json").string()), "assembly.json");
    for (const auto& part : a.parts) EXPECT_EQ(in_leaf[part.name], 1) << part.name << " in the tree";
    RunOut ver = stage("asmplan-plan", out, "--verify");
    EXPECT_EQ(ver.code, 0) << ver.err;
    if (c.label != "file copy") continue;
    // The other policies on the same work directory.
    RunOut err = stage("asmplan-contacts", out, "-q --interference error");
    EXPECT_EQ(err.code, 2) << err.err;
    EXPECT_FALSE(fs::exists(out / "contacts.json"));
    // Under "warn" the search separates the pair, and the plan stage's replay (issue 21) rejects that step
    // before it is written: the plan is partial, the overlap named in `locked`, and what is written is clean.
    ASSERT_EQ(stage("asmplan-contacts", out, "-q --interference warn").code, 0);
    ASSERT_EQ(stage("asmplan-plan", out, "-q").code, static_cast<int>(kExitInfeasible));
    Plan w = plan_from_json(read_json_file((out / "plan.json").string()), "plan.json");
    EXPECT_EQ(w.status, "partial");
    bool named = false;
    for (const auto& l : w.locked)
      named |= l.reason.find("block_2 (copy) overlaps block_2 where they stand") != std::string::npos ||
               l.reason.find("block_2 overlaps block_2 (copy) where they stand") != std::string::npos;
    EXPECT_TRUE(named);
    EXPECT_EQ(stage("asmplan-plan", out, "--verify").code, 0);
  }
}

TEST(Usage, EveryExecutableNamesItselfPlainlyInItsUsageLine) {
  // Run by full path, as a user in another directory would: the usage line shows the program's name
  // (CLI11's app name), not argv[0]'s "/long/path/build/bin/asmplan-plan".
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path d = temp_dir("usage");
  struct Case {
    std::string exe, args, usage;
  };
  const std::vector<Case> cases = {
      {"asmplan-import", "--help", "Usage: asmplan-import [OPTIONS] PRODUCT_DIR"},
      {"asmplan-contacts", "--help", "Usage: asmplan-contacts [OPTIONS] OUT"},
      {"asmplan-plan", "--help", "Usage: asmplan-plan [OPTIONS] OUT"},
      {"asmplan-render", "--help", "Usage: asmplan-render [OPTIONS] OUT"},
      {"asmplan", "run --help", "Usage: asmplan run [OPTIONS] PRODUCT_DIR"},
      {"asmplan", "verify --help", "Usage: asmplan verify [OPTIONS] OUT"},
      {"asmplan", "--help", "Usage:\n  asmplan run PRODUCT_DIR"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.exe + " " + c.args);
    const fs::path out = d / "stdout";
    RunOut r = sh("'" + (kBin / c.exe).string() + "' " + c.args + " > '" + out.string() + "'", d / "stderr");
    EXPECT_EQ(r.code, 0) << r.err;
    const std::string text = read_file(out.string());
    EXPECT_NE(text.find(c.usage), std::string::npos) << text;
    EXPECT_EQ(text.find(kBin.string()), std::string::npos) << "the full path is printed:\n" << text;
  }
}

TEST(PlanStage, UnknownToolInAnAssemblyJsonWrittenByOtherMeansExitsTwo) {
  // asmplan-import refuses an unknown tool in product.json (tests/test_importers.cpp); the plan stage
  // still refuses one in an assembly.json that did not come from it: samples/bolted imported, its
  // first fastener's tool then changed in assembly.json.
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path d = temp_dir("unknown_tool");
  const std::string out = (d / "out").string();
  auto exe = [&](const char* e) { return "'" + (kBin / e).string() + "' "; };
  ASSERT_EQ(sh(exe("asmplan-import") + "-q '" + std::string(ASMPLAN_SAMPLES) + "/bolted' -o '" + out + "'", d / "err").code, 0);
  json a = read_json_file(out + "/assembly.json");
  ASSERT_EQ(a["fasteners"][0]["tool"], "hex-key-3");
  a["fasteners"][0]["tool"] = "hex-key-42";
  write(out + "/assembly.json", a.dump(1));
  ASSERT_EQ(sh(exe("asmplan-contacts") + "-q '" + out + "'", d / "err").code, 0);
  RunOut r = sh(exe("asmplan-plan") + "-q '" + out + "'", d / "err");
  EXPECT_EQ(r.code, kExitInput) << r.err;
  EXPECT_NE(r.err.find("assembly.json: manifest rule fasteners (screw_1).tool: unknown tool \"hex-key-42\""),
            std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out + "/plan.json"));
}

// ------------------------------------------------------------ issue 29: what a new user met

TEST(Suggestions, ATimeLimitIsNoDesignProblem) {
  // A plan the time limit stopped at once: one unsplit group of every part, listed twice by the planner.
  Fixture f = load("bracket");
  Plan p;
  p.status = "partial";
  std::vector<std::string> all;
  for (const auto& part : f.a.parts) all.push_back(part.name);
  p.locked = {{all, "time limit of 1e-09 s reached before this subassembly was split"},
              {all, "time limit of 1e-09 s reached before this subassembly was split"}};
  p.limits = {{"time limit", "time limit of 1e-09 s reached before this subassembly was split {...}"}};
  DfaMetrics m = compute_metrics(f.a, f.c, p);
  auto s = compute_suggestions(f.a, f.c, p, m, std::nullopt);
  ASSERT_EQ(kinds(s), std::vector<std::string>{"search_limit"});   // once, and no redesign advice
  EXPECT_NE(s[0].message.find("Stopped at the time limit"), std::string::npos) << s[0].message;
  EXPECT_NE(s[0].message.find("raise --time-limit"), std::string::npos) << s[0].message;
  EXPECT_EQ(s[0].message.find("changing the geometry"), std::string::npos) << s[0].message;

  // An infeasible plan: the group the search proved locked keeps its advice, the one a budget cut does not.
  p.status = "infeasible";
  p.locked = {{{"base", "pin"}, "no direction frees either"},
              {{"plate", "label"}, "the search stopped at its budget of candidate directions (64) without a split"}};
  s = compute_suggestions(f.a, f.c, p, m, std::nullopt);
  std::vector<std::string> k = kinds(s);
  EXPECT_EQ(std::count(k.begin(), k.end(), "locked_group"), 1);
  EXPECT_EQ(std::count(k.begin(), k.end(), "search_limit"), 1);
  for (const auto& g : s)
    if (g.kind == "search_limit") EXPECT_NE(g.message.find("search budget"), std::string::npos) << g.message;
}

TEST(Suggestions, AFastenerFromTheFarSideIsNotToldToComeFromTheMainDirection) {
  // Three parts down -Z, then a nut up +Z under them: the nut comes from below by nature.
  Assembly a;
  for (const char* n : {"base", "plate", "bolt", "nut"}) {
    Part part;
    part.name = n;
    a.parts.push_back(part);
  }
  a.fasteners.push_back({"nut", {"base", "plate"}, "", "hex", 4});
  Plan p;
  const char* moving[3] = {"plate", "bolt", "nut"};
  const Vec3 dirs[3] = {Vec3(0, 0, -1), Vec3(0, 0, -1), Vec3(0, 0, 1)};
  for (int k = 0; k < 3; ++k) {
    Step st;
    st.index = k + 1;
    st.moving = {moving[k]};
    st.base = {"base"};
    st.insert_direction = dirs[k];
    p.steps.push_back(st);
  }
  ContactSet c;
  ContactPair pr;
  pr.a_name = "nut";
  pr.b_name = "base";
  pr.patches.push_back({Vec3(0, 0, -1), {}, 1, "face"});   // the nut may leave the base downwards only
  c.pairs.push_back(pr);
  DfaMetrics m = compute_metrics(a, c, p);
  auto s = compute_suggestions(a, c, p, m, std::nullopt);
  ASSERT_EQ(kinds(s), std::vector<std::string>{"odd_direction"});
  EXPECT_NE(s[0].message.find("far side"), std::string::npos) << s[0].message;
  EXPECT_EQ(s[0].message.find("would let it come from -Z"), std::string::npos) << s[0].message;
  EXPECT_EQ(s[0].blockers, std::vector<std::string>{"base"});   // the blockers are still named
  // The same step for a part that is no fastener keeps the reshape advice.
  a.fasteners.clear();
  s = compute_suggestions(a, c, p, compute_metrics(a, c, p), std::nullopt);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_NE(s[0].message.find("would let it come from -Z"), std::string::npos) << s[0].message;
}

TEST(Report, APartialPlanHasNoEfficiencyAndNoRedesignAdvice) {
  fs::path d = work_dir_from("partial", "report_partial");
  ReportSettings s{d.string(), (d / "no-bin").string(), 0};
  EXPECT_EQ(write_report(s), "partial");
  json r = read_json_file((d / "report.json").string());
  const std::string summary = r["summary"].get<std::string>();
  EXPECT_NE(summary.find("stopped at the time limit: raise --time-limit"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("% (N_min"), std::string::npos) << summary;   // no efficiency figure
  EXPECT_NE(summary.find("no DFA efficiency"), std::string::npos) << summary;
  EXPECT_TRUE(r["dfa"].contains("withheld"));
  ASSERT_FALSE(r["suggestions"].empty());
  for (const auto& g : r["suggestions"]) {
    EXPECT_TRUE(g["kind"] == "search_limit" || g["kind"] == "interference") << g.dump();
    EXPECT_NE(g["source"], "dfa") << g.dump();
  }
  std::string html = read_file((d / "report.html").string());
  EXPECT_EQ(html.find("Design efficiency E ="), std::string::npos);
  EXPECT_NE(html.find("No design efficiency"), std::string::npos);
  EXPECT_EQ(html.find("nothing in the data calls for a design change"), std::string::npos);
}

TEST(Report, OneSuggestionsListWithGuessesMarked) {
  // The bracket's plan with its fastener screw_b found by shape: the step and the part say "a guess".
  fs::path d = work_dir_from("bracket", "report_one_list");
  json plan = read_json_file((d / "plan.json").string());
  std::string guessed;
  for (auto& f : plan["fasteners"])
    if (guessed.empty()) f["found_by"] = "shape", guessed = f["name"].get<std::string>();
  ASSERT_FALSE(guessed.empty());
  write(d / "plan.json", plan.dump(1));
  ReportSettings s{d.string(), (d / "no-bin").string(), 0};
  write_report(s);
  json r = read_json_file((d / "report.json").string());
  std::set<std::string> seen;
  bool dfa = false;
  for (const auto& g : r["suggestions"]) {
    EXPECT_TRUE(seen.insert(g["kind"].get<std::string>() + g["message"].get<std::string>()).second) << g.dump();
    dfa |= g["source"] == "dfa";
  }
  EXPECT_EQ(dfa, !r["dfa"]["suggestions"].empty());   // the DFA's items are in the one list
  bool step_guess = false;
  for (const auto& st : r["steps"]) step_guess |= st["fastener"] == guessed && st["guess"].get<bool>();
  EXPECT_TRUE(step_guess);
  std::string html = read_file((d / "report.html").string());
  EXPECT_NE(html.find("(a guess: found by shape)"), std::string::npos);
  // Issue 29 item 17: the step's row marks the guess once (at the fastener), not at its tool too.
  EXPECT_NE(html.find("<td>" + guessed + " <i>(a guess: found by shape)</i>"), std::string::npos);
  EXPECT_EQ(html.find("<i>(a guess)</i></td><td>" + guessed), std::string::npos);
  EXPECT_EQ(html.find("<h3>DFA suggestions"), std::string::npos);   // one list, not two
  EXPECT_EQ(html.find("nothing in the data calls for a design change"), std::string::npos);
}

TEST(Report, APlanThatIgnoresInterferencesSaysSo) {
  fs::path d = work_dir_from("locked", "report_warn");
  json c = read_json_file((d / "contacts.json").string());
  ASSERT_FALSE(c["interferences"].empty());
  c["interference_policy"] = "warn";
  write(d / "contacts.json", c.dump(1));
  ReportSettings s{d.string(), (d / "no-bin").string(), 0};
  write_report(s);
  json r = read_json_file((d / "report.json").string());
  EXPECT_EQ(r["ignored_interferences"], c["interferences"].size());
  EXPECT_NE(r["summary"].get<std::string>().find("IGNORES"), std::string::npos) << r["summary"];
  EXPECT_NE(read_file((d / "report.html").string()).find("(interferences ignored)"), std::string::npos);
  int interference_items = 0;
  for (const auto& g : r["suggestions"]) interference_items += g["kind"] == "interference";
  EXPECT_EQ(interference_items, static_cast<int>(c["interferences"].size()));   // each once
}

TEST(Driver, InterruptedStageIsCleanedAndSaysSo) {
  fs::path bin = fake_bin("bracket", "intr"), prod = fake_product("intr"), out = temp_dir("intr_out");
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;
  ASSERT_EQ(run_pipeline(s).exit_code, 0);
  ASSERT_TRUE(fs::exists(out / "steps/step-001.png"));
  // The render stage is interrupted (Ctrl-C reaches the driver) after it began its staging folder.
  write(bin / "asmplan-render", "#!/bin/bash\nmkdir -p \"$1/.render.tmp.$$\"\nkill -INT $PPID\nexec sleep 5\n");
  fs::permissions(bin / "asmplan-render", fs::perms::owner_all);
  s.from = "render";
  testing::internal::CaptureStderr();
  auto t0 = std::chrono::steady_clock::now();
  RunResult r = run_pipeline(s);
  std::string err = testing::internal::GetCapturedStderr();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 4.0);   // not the sleep
  EXPECT_EQ(r.exit_code, 128 + SIGINT);
  EXPECT_EQ(r.failed_stage, "render");
  EXPECT_NE(err.find("interrupted (SIGINT) at stage render: rerun the same command to resume"), std::string::npos) << err;
  json t = read_json_file((out / "timings.json").string());
  EXPECT_EQ(t["status"], "interrupted");
  EXPECT_EQ(t["exit"], 130);
  EXPECT_FALSE(fs::exists(out / "steps/step-001.png"));   // no old picture that looks current
  EXPECT_FALSE(fs::exists(out / "exploded.png"));
  EXPECT_FALSE(fs::exists(out / "report.html"));
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".render.tmp."), std::string::npos) << e.path();
  // The signal's handlers are the process's own again, and a rerun resumes at render.
  struct sigaction now {};
  sigaction(SIGINT, nullptr, &now);
  EXPECT_EQ(now.sa_handler, SIG_DFL);
  fs::path good = fake_bin("bracket", "intr2");
  s.bin_dir = good.string();
  s.from.clear();
  EXPECT_EQ(run_pipeline(s).exit_code, 0);
}

TEST(Driver, AStageErrorIsPrintedOnce) {
  fs::path bin = fake_bin("bracket", "once"), prod = fake_product("once"), out = temp_dir("once_out");
  write(prod / "pin.stl", "solid pin FAIL_CONTACTS\n");
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;   // -q: errors still print, once
  testing::internal::CaptureStderr();
  RunResult r = run_pipeline(s);
  std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(r.exit_code, 2);
  std::size_t first = err.find("part pin: broken mesh");
  ASSERT_NE(first, std::string::npos) << err;
  EXPECT_EQ(err.find("part pin: broken mesh", first + 1), std::string::npos) << err;
  EXPECT_NE(err.find("stage contacts failed with exit status 2 (its message is above)"), std::string::npos) << err;
  EXPECT_NE(r.message.find("part pin: broken mesh"), std::string::npos) << r.message;   // summary.json keeps it
}

TEST(Driver, RunFromInsideTheProductWritesBesideIt) {
  fs::path prod = fake_product("inside");
  fs::path before = fs::current_path();
  fs::current_path(prod);
  std::string d = default_out_dir(".");
  EXPECT_NO_THROW(check_run_dirs(".", d));
  fs::current_path(before);
  EXPECT_EQ(d, (fs::path("..") / "out" / prod.filename()).string());
  EXPECT_EQ(default_out_dir(prod.string()), (fs::path("out") / prod.filename()).string());   // from elsewhere
  try {
    check_run_dirs(prod.string(), (prod / "out").string());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {   // an explicit -o inside: the command that works
    EXPECT_NE(std::string(e.what()).find("-o "), std::string::npos) << e.what();
  }
}

TEST(Driver, TimeLimitZeroMeansNone) {
  EXPECT_NO_THROW(check_time_limit("0"));
  EXPECT_NO_THROW(check_time_limit("2.5"));
  EXPECT_THROW(check_time_limit("-1"), InputError);
  EXPECT_THROW(check_time_limit("soon"), InputError);
}

TEST(Batch, SummaryHasTheDfaEfficiency) {
  fs::path d = work_dir_from("bracket", "summary_dfa");
  ReportSettings rs{d.string(), (d / "no-bin").string(), 0};
  write_report(rs);
  BatchRow row;
  row.product = "bracket";
  row.work_dir = d.string();
  fill_batch_row(row);
  json r = read_json_file((d / "report.json").string());
  EXPECT_DOUBLE_EQ(row.dfa_efficiency, r["dfa"]["efficiency"].get<double>());
  fs::path o = temp_dir("summary_dfa_out");
  write_summary(o.string(), {row}, 1, 1.0);
  std::string csv = read_file((o / "summary.csv").string());
  EXPECT_NE(csv.find(",dfa_efficiency,dfa_n_min,"), std::string::npos) << csv;
  EXPECT_NE(read_json_file((o / "summary.json").string()).dump().find("dfa_efficiency"), std::string::npos);
}

TEST(Suggestions, ALockedGroupIsListedOnce) {
  // The planner lists a 5-part group, then the 2-part unit it joined inside it, then the group again;
  // the reasons repeat an interference.
  Plan p;
  p.status = "infeasible";
  const std::string jam = "ball and lid interfere by 0.5 mm";
  p.locked = {{{"a", "b", "ball", "box", "lid"}, "no direction frees any part; " + jam + "; " + jam},
              {{"ball", "lid"}, "joined (interference policy \"join\"), planned as one rigid unit: " + jam},
              {{"lid", "ball", "box", "b", "a"}, "no direction frees any part"}};
  std::vector<Locked> d = distinct_locked(p);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].parts.size(), 5u);
  std::vector<std::string> clauses;   // each clause once
  for (std::size_t at = 0, end; at < d[0].reason.size(); at = end + 2) {
    end = std::min(d[0].reason.find("; ", at), d[0].reason.size());
    clauses.push_back(d[0].reason.substr(at, end - at));
  }
  EXPECT_EQ(std::set<std::string>(clauses.begin(), clauses.end()).size(), clauses.size()) << d[0].reason;
  EXPECT_EQ(std::count(clauses.begin(), clauses.end(), jam), 1) << d[0].reason;
  EXPECT_NE(d[0].reason.find("joined"), std::string::npos) << d[0].reason;
  Assembly a;
  DfaMetrics m = compute_metrics(a, ContactSet{}, p);
  EXPECT_EQ(m.locked_groups, 1);
  auto s = compute_suggestions(a, ContactSet{}, p, m, std::nullopt);
  EXPECT_EQ(kinds(s), std::vector<std::string>{"locked_group"});
  // Two groups apart stay two.
  p.locked.push_back({{"x", "y"}, "no direction frees either"});
  EXPECT_EQ(distinct_locked(p).size(), 2u);
}

TEST(Driver, NewUserCommandLines) {
  // Issue 29: each refused at once (64, before import: no OUT), with the program's name; or accepted.
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path tmp = temp_dir("newuser_cli");
  const std::string a = "'" + (kBin / "asmplan").string() + "' ";
  const std::string p = "'" + std::string(ASMPLAN_SAMPLES) + "/bolted' -o '" + (tmp / "out").string() + "' ";
  struct Case {
    const char* args;
    std::string starts;   // the one line's beginning
  };
  const std::vector<Case> refused = {
      {"--objective foo=1", "asmplan run: --objective: unknown term \"foo\""},
      {"--from bogus", "asmplan run: --from: bogus not in"},
      {"-X plan:", "asmplan run: -X plan:: the argument after \"plan:\" is empty"},
      {"-X report:--bogus", "asmplan run: -X report:--bogus: the report stage takes only --blocking-timeout=SECONDS"},
      {"-X report:--blocking-timeout=0", "asmplan run: -X report:--blocking-timeout=0: expected --blocking-timeout=SECONDS"},
  };
  for (const auto& c : refused) {
    SCOPED_TRACE(c.args);
    RunOut r = sh(a + "run " + p + c.args, tmp / "err.txt");
    EXPECT_EQ(r.code, kExitUsage) << r.err;
    EXPECT_EQ(r.err.rfind(c.starts, 0), 0u) << r.err;
    EXPECT_FALSE(fs::exists(tmp / "out"));
  }
  // Accepted: the run goes on to the product directory (here one that does not exist: 2, not 64).
  const std::string nowhere = "'" + (tmp / "nowhere").string() + "' -o '" + (tmp / "out2").string() + "' ";
  for (const char* ok : {"--time-limit 0", "-X report:--blocking-timeout=5", "--objective tools=1"}) {
    RunOut r = sh(a + "run " + nowhere + ok, tmp / "err.txt");
    EXPECT_EQ(r.code, kExitInput) << ok << ": " << r.err;
    EXPECT_NE(r.err.find("no such product directory"), std::string::npos) << r.err;
  }
  // A stage's own CLI11 error names the stage, once; the driver adds one line.
  RunOut r = sh(a + "run " + p + "-q -X plan:--bogus", tmp / "err.txt");
  EXPECT_EQ(r.code, kExitUsage) << r.err;
  EXPECT_NE(r.err.find("asmplan-plan: The following argument was not expected: --bogus"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("--bogus", r.err.find("--bogus") + 1), std::string::npos) << "printed twice: " << r.err;
  EXPECT_NE(r.err.find("asmplan: stage plan failed with exit status 64 (its message is above)"), std::string::npos) << r.err;
}

// ------------------------------------------------------------ issue 29: the new user's further defects

TEST(Metrics, ATimeCutGroupIsUnsplitNotLocked) {
  // Item 7: a group the time limit left unsplit counts as unsplit; a joined unit is neither.
  Fixture f = load("bracket");
  Plan p;
  p.status = "partial";
  std::vector<std::string> all;
  for (const auto& part : f.a.parts) all.push_back(part.name);
  p.locked = {{all, "time limit of 1e-09 s reached before this subassembly was split"}};
  p.limits = {{"time limit", "time limit of 1e-09 s reached before this subassembly was split {...}"}};
  DfaMetrics m = compute_metrics(f.a, f.c, p);
  EXPECT_EQ(m.locked_groups, 0);
  EXPECT_EQ(m.unsplit_groups, 1);
  EXPECT_EQ(unsplit_parts(p).size(), all.size());
  // A complete plan with a joined unit: no locked group, one joined unit, nothing unsplit.
  p.status = "complete";
  p.limits.clear();
  p.locked = {{{"base", "pin"}, "joined (interference policy \"join\"), planned as one rigid unit: base and pin interfere"}};
  m = compute_metrics(f.a, f.c, p);
  EXPECT_EQ(m.locked_groups, 0);
  EXPECT_EQ(m.joined_units, 1);
  EXPECT_TRUE(unsplit_parts(p).empty());
  // A group the replay rejected is a finding (locked), and its parts are not placed.
  p.status = "partial";
  p.locked = {{{"core", "block"}, "the replay of the plan (docs/blocking-rule.md) rejected the step that joins these parts"}};
  m = compute_metrics(f.a, f.c, p);
  EXPECT_EQ(m.locked_groups, 1);
  EXPECT_EQ(unsplit_parts(p), (std::vector<std::string>{"block", "core"}));
}

TEST(Report, ATimeCutGroupIsNoLockedGroup) {
  // Item 7 on the page: the group is listed as not taken apart, not under "Locked groups".
  fs::path d = work_dir_from("partial", "report_timecut");
  json plan = read_json_file((d / "plan.json").string());
  plan["locked"] = json::array({{{"parts", {"base", "pin", "plate", "screw_a"}},
                                 {"reason", "time limit of 30 s reached while searching a split of this subassembly"}}});
  write(d / "plan.json", plan.dump(1));
  ReportSettings s{d.string(), (d / "no-bin").string(), 0};
  EXPECT_EQ(write_report(s), "partial");
  json r = read_json_file((d / "report.json").string());
  EXPECT_EQ(r["metrics"]["locked_groups"], 0);
  EXPECT_EQ(r["metrics"]["unsplit_groups"], 1);
  EXPECT_TRUE(r["locked"].empty());
  ASSERT_EQ(r["unsplit"].size(), 1u);
  EXPECT_NE(r["summary"].get<std::string>().find("it places 2 of 6 parts (4 not taken apart)"), std::string::npos) << r["summary"];
  std::string html = read_file((d / "report.html").string());
  EXPECT_EQ(html.find("<h2>Locked groups</h2>"), std::string::npos);
  EXPECT_NE(html.find("<h2>Groups not taken apart (the search stopped at a limit: not proven locked)</h2>"), std::string::npos);
}

TEST(Suggestions, AnInsertionIsNotCalledJoined) {
  // Item 8: a pin the contacts explain as inserted into its block along +Z is said to be inserted.
  Assembly a;
  ContactSet c;
  c.interference_policy = "join";
  Interference i;
  i.a = 0, i.b = 1, i.a_name = "block", i.b_name = "pin", i.depth = 8, i.at = Vec3(1, 2, 3);
  i.inserted = 1;
  i.direction = Vec3(0, 0, 1);
  c.interferences.push_back(i);
  Plan p;
  auto s = compute_suggestions(a, c, p, compute_metrics(a, c, p), std::nullopt);
  ASSERT_EQ(kinds(s), std::vector<std::string>{"interference"});
  EXPECT_NE(s[0].message.find("pin is inserted into block by 8 mm near (1, 2, 3) (along +Z)"), std::string::npos) << s[0].message;
  EXPECT_EQ(s[0].message.find("joined"), std::string::npos) << s[0].message;
  EXPECT_EQ(s[0].message.find("one rigid unit"), std::string::npos) << s[0].message;
  // No insertion explains it: the policy's words.
  c.interferences[0].inserted = -1;
  s = compute_suggestions(a, c, p, compute_metrics(a, c, p), std::nullopt);
  EXPECT_NE(s[0].message.find("settings.interference is join: the two are planned as one rigid unit"), std::string::npos)
      << s[0].message;
}

TEST(Suggestions, ToolChangesCountToolsNotInHand) {
  // Item 9: socket-10 for three nuts, then three steps that need the wrench and the socket, then the socket
  // alone, then both again: two changes (the wrench picked up twice), each step named once.
  Assembly a;
  Plan p;
  const std::vector<std::vector<std::string>> tools = {{"socket-10"}, {"socket-10"}, {"socket-10"},
                                                       {"flats-wrench-15", "socket-10"}, {"flats-wrench-15", "socket-10"},
                                                       {"flats-wrench-15", "socket-10"}, {}, {"socket-10"},
                                                       {"flats-wrench-15", "socket-10"}};
  for (std::size_t k = 0; k < tools.size(); ++k) {
    Step st;
    st.index = static_cast<int>(k) + 1;
    st.moving = {"f" + std::to_string(k + 1)};
    st.base = {"base"};
    st.insert_direction = Vec3(0, 0, -1);
    st.tools = tools[k];
    if (!tools[k].empty()) st.fastener = st.moving[0];
    p.steps.push_back(st);
  }
  ContactSet c;
  DfaMetrics m = compute_metrics(a, c, p);
  EXPECT_EQ(m.tool_changes, 2);
  EXPECT_EQ(m.tools, (std::vector<std::string>{"socket-10", "flats-wrench-15"}));
  auto s = compute_suggestions(a, c, p, m, std::nullopt);
  ASSERT_EQ(kinds(s), (std::vector<std::string>{"tool_change_fastener", "tool_change_fastener"}));
  EXPECT_EQ(s[0].step, 4);
  EXPECT_EQ(s[1].step, 9);
  EXPECT_EQ(s[0].message, "Fastener f4 (step 4) needs flats-wrench-15 while the step before used socket-10: one head "
                          "type and size for these fasteners would save the tool change.");
  EXPECT_EQ(new_tools({}, {"socket-10"}), std::vector<std::string>{});   // the first tool is no change
}

TEST(Suggestions, AJoinedPairIsOneItem) {
  // Item 11: block and core joined by an interference on a complete plan: the interference item only,
  // no locked group, and the DFA's "combine core with block" (they are one unit already) left out.
  Assembly a;
  for (const char* n : {"block", "core", "cap"}) {
    Part part;
    part.name = n;
    a.parts.push_back(part);
  }
  ContactSet c;
  Interference i;
  i.a = 0, i.b = 1, i.a_name = "block", i.b_name = "core", i.depth = 10;
  c.interferences.push_back(i);
  Plan p;
  p.locked = {{{"block", "core"}, "joined (interference policy \"join\"), planned as one rigid unit: block and core interfere by 10 mm"}};
  Step st;
  st.index = 1;
  st.moving = {"cap"};
  st.base = {"block", "core"};
  st.insert_direction = Vec3(0, 0, -1);
  p.steps = {st};
  DfaMetrics m = compute_metrics(a, c, p);
  EXPECT_EQ(m.locked_groups, 0);
  EXPECT_EQ(kinds(compute_suggestions(a, c, p, m, std::nullopt)), std::vector<std::string>{"interference"});
  json dfa = {{"parts", {{{"name", "core"}, {"combine_with", "block"}}, {{"name", "cap"}, {"combine_with", "block"}}}},
              {"suggestions", {{{"kind", "eliminate_part"}, {"parts", {"core"}}, {"message", "core: combine it with block"}, {"saves", 2.9}},
                               {{"kind", "eliminate_part"}, {"parts", {"cap"}}, {"message", "cap: combine it with block"}, {"saves", 3.6}}}}};
  ReportSettings rs{temp_dir("joined_one").string(), "", 0};
  json warnings = json::array();
  json sj = suggestions_json(rs, a, c, p, m, dfa, warnings);
  std::vector<std::string> msgs;
  for (const auto& g : sj) msgs.push_back(g["kind"].get<std::string>() + ": " + g["message"].get<std::string>().substr(0, 5));
  EXPECT_EQ(msgs, (std::vector<std::string>{"interference: block", "eliminate_part: cap: "}));
}

TEST(Suggestions, AReasonSaysEachObstructionOnce) {
  // Item 12: bolted-blocked's two entries name the same obstruction; the merged reason says it once.
  Plan p;
  p.status = "infeasible";
  const std::string why = "socket-7 cannot reach screw_1 from (0, 0, 1): obstructed by cover";
  p.locked = {{{"base", "cover", "screw_1"}, "bound together by constraints and cannot be split: fastener screw_1 cannot be "
                                             "placed into {base, cover, screw_2}: " + why + "; so its fastened parts stay together"},
              {{"base", "cover", "screw_1"}, "fastener screw_1 cannot be placed into {base, cover}: " + why}};
  std::vector<Locked> d = distinct_locked(p);
  ASSERT_EQ(d.size(), 1u);
  std::size_t first = d[0].reason.find(why);
  ASSERT_NE(first, std::string::npos) << d[0].reason;
  EXPECT_EQ(d[0].reason.find(why, first + 1), std::string::npos) << d[0].reason;
  EXPECT_NE(d[0].reason.find("bound together by constraints"), std::string::npos) << d[0].reason;
  EXPECT_NE(d[0].reason.find("so its fastened parts stay together"), std::string::npos) << d[0].reason;
}

TEST(Driver, CommandLineMessagesAreClear) {
  // Item 13: refused at once with a short message naming the option and the value.
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path tmp = temp_dir("cli_clear");
  const std::string a = "'" + (kBin / "asmplan").string() + "' ";
  const std::string p = "'" + std::string(ASMPLAN_SAMPLES) + "/bolted' -o '" + (tmp / "out").string() + "' ";
  struct Case {
    std::string cmd, has;
  };
  const std::vector<Case> cases = {
      {a + "verify '" + tmp.string() + "' --tolerance -1", "asmplan verify: --tolerance: -1: expected a number of 0 or more"},
      {a + "run " + p + "--wait abc", "asmplan run: --wait abc: expected a number of seconds, 0 or more"},
      {a + "run " + p + "--wait -5", "asmplan run: --wait -5: expected a number of seconds, 0 or more"},
      {a + "run " + p + "-q -v", " excludes --"},   // CLI11: "--verbose excludes --quiet"
      {"'" + (kBin / "asmplan-plan").string() + "' '" + tmp.string() + "' --time-limit abc",
       "asmplan-plan: --time-limit: abc: expected a number of 0 or more"},
      {"'" + (kBin / "asmplan-import").string() + "' '" + std::string(ASMPLAN_SAMPLES) + "/bolted' -o '" +
           (tmp / "out").string() + "' --tolerance abc",
       "asmplan-import: --tolerance: abc: expected a number above 0"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.cmd);
    RunOut r = sh(c.cmd, tmp / "err.txt");
    EXPECT_EQ(r.code, kExitUsage) << r.err;
    EXPECT_NE(r.err.find(c.has), std::string::npos) << r.err;
    EXPECT_LT(r.err.size(), 400u) << r.err;   // no 309-digit bound
    EXPECT_FALSE(fs::exists(tmp / "out"));
  }
  RunOut h = sh(a + "run --help > '" + (tmp / "help.txt").string() + "'", tmp / "err.txt");
  EXPECT_EQ(h.code, 0);
  std::string help = read_file((tmp / "help.txt").string());
  EXPECT_NE(help.find("0: none"), std::string::npos) << help;
  EXPECT_NE(help.find("plan:--tolerance=0.05"), std::string::npos) << help;
}

TEST(Batch, AFailedProductSaysWhy) {
  // Item 16: the row's message is the run's own error line, not only "asmplan run exited 2".
  std::string missing = missing_executables();
  ASSERT_TRUE(missing.empty()) << "stage executables not built in " << kBin << ": " << missing;
  fs::path o = temp_dir("batch_why");
  BatchSettings s;
  s.product_dirs = {(o / "nonexist").string()};
  s.out_dir = (o / "b").string();
  s.asmplan_exe = (kBin / "asmplan").string();
  s.verbosity = 1;
  std::vector<BatchRow> rows;
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_batch(s, &rows), kExitInput);
  std::string err = testing::internal::GetCapturedStderr();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NE(rows[0].message.find("no such product directory"), std::string::npos) << rows[0].message;
  EXPECT_NE(err.find("no such product directory"), std::string::npos) << err;
  EXPECT_EQ(err.find("asmplan batch:"), std::string::npos) << err;   // one prefix: "asmplan: batch: ..."
  EXPECT_NE(err.find("asmplan: batch: [1/1] nonexist: failed (exit 2"), std::string::npos) << err;
}

TEST(Driver, AKilledStageLeavesNothingThatLooksCurrent) {
  // Items 14 and 15: the render stage killed by SIGKILL: exit 128 + 9, its staging folder and outputs
  // gone at once, and the old viewer/ of the report gone with report.html.
  fs::path bin = fake_bin("bracket", "killed"), prod = fake_product("killed"), out = temp_dir("killed_out");
  RunSettings s;
  s.product_dir = prod.string();
  s.out_dir = out.string();
  s.bin_dir = bin.string();
  s.verbosity = 0;
  ASSERT_EQ(run_pipeline(s).exit_code, 0);
  fs::create_directories(out / "viewer");
  write(out / "viewer/steps-glb.js", "old");
  write(bin / "asmplan-render", "#!/bin/bash\nmkdir -p \"$1/.render.tmp.$$\"\nkill -KILL $$\n");
  fs::permissions(bin / "asmplan-render", fs::perms::owner_all);
  s.from = "render";
  testing::internal::CaptureStderr();
  RunResult r = run_pipeline(s);
  std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(r.exit_code, 128 + SIGKILL) << err;
  EXPECT_EQ(r.failed_stage, "render");
  EXPECT_NE(err.find("killed by signal 9"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out / "steps/step-001.png"));
  EXPECT_FALSE(fs::exists(out / "exploded.png"));
  EXPECT_FALSE(fs::exists(out / "viewer"));
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".render.tmp."), std::string::npos) << e.path();
  EXPECT_EQ(read_json_file((out / "report.json").string())["status"], "failed");
}

TEST(Report, OneOfEachIsSingular) {
  // Issue 29 item 17: "1 part (1 fastener), 1 operation from 1 direction", not "1 parts".
  Assembly a;
  a.name = "one";
  Part part;
  part.name = "screw";
  part.kind = "fastener";
  a.parts.push_back(part);
  Plan p;
  Step st;
  st.index = 1;
  st.moving = {"screw"};
  st.insert_direction = Vec3(0, 0, -1);
  p.steps = {st};
  DfaMetrics m = compute_metrics(a, ContactSet{}, p);
  EXPECT_EQ(plan_summary_text(a, p, m).rfind("one: 1 part (1 fastener), 1 operation from 1 direction; the plan is complete", 0), 0u)
      << plan_summary_text(a, p, m);
}
// ================================================================== open parts' sweeps (issue 22)
namespace {

Mesh closed_box(const Vec3& lo, const Vec3& hi) {
  Mesh m;
  for (int k = 0; k < 8; ++k) m.vertices.push_back({k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z()});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// The walls of a tube of n facets, radius r, z 0 to h, without end caps: an open shell (a CAD export that
// lost its faces across the axis).
Mesh open_tube(int n, double r, double h) {
  Mesh m;
  for (int k = 0; k < n; ++k) {
    double a = 2 * M_PI * k / n;
    m.vertices.push_back({r * std::cos(a), r * std::sin(a), 0});
    m.vertices.push_back({r * std::cos(a), r * std::sin(a), h});
  }
  for (int k = 0; k < n; ++k) {
    std::uint32_t a = 2 * k, b = 2 * ((k + 1) % n);
    m.triangles.push_back({a, b, b + 1});
    m.triangles.push_back({a, b + 1, a + 1});
  }
  return m;
}

}  // namespace

// A tube's walls slide along their own axis into a box above them: the projection sweep sees walls parallel
// to the motion as no area and lets the tube pass; the open parts' sweep (the replay's) finds the box, along
// +Z only (not -Z, not sideways away from it), and a closed product is left as it was. Exact square tube and
// a tube of 24 facets.
TEST(PipelineOpenSweeps22, AShellsWallsBlockAlongTheirAxis) {
  for (int n : {4, 24}) {
    SCOPED_TRACE(n);
    std::vector<Mesh> meshes = {open_tube(n, 3, 10), closed_box({-5, -5, 12}, {5, 5, 14})};
    const double tol = 0.01;
    SweepIndex index(meshes, tol);
    EXPECT_TRUE(index.hits(0, Vec3::UnitZ()).empty());   // what the projection alone says
    OpenSweeps open(meshes, tol, {});
    ASSERT_TRUE(open.any());
    EXPECT_EQ(open.more_hits(0, Vec3::UnitZ(), {}), std::vector<int>{1});
    EXPECT_TRUE(open.more_hits(0, -Vec3::UnitZ(), {}).empty());
    EXPECT_TRUE(open.more_hits(0, Vec3::UnitX(), {}).empty());
    EXPECT_TRUE(open.more_hits(1, -Vec3::UnitZ(), {0}).empty());   // already found: not asked again
    ndbg::ExtendedCheck check;
    use_open_sweeps(check, index, open);
    EXPECT_EQ(check.hits(0, Vec3::UnitZ()), std::vector<int>{1});
    EXPECT_EQ(check.hits(1, -Vec3::UnitZ()), std::vector<int>{0});   // the box lowered onto the walls
    double dist = -1;
    Vec3 at;
    EXPECT_TRUE(check.detail(0, 1, Vec3::UnitZ(), dist, at));
    OpenSweeps skipped(meshes, tol, {{0, 1}});   // a recorded fit: never tested, as in the replay
    EXPECT_TRUE(skipped.more_hits(0, Vec3::UnitZ(), {}).empty());
  }
  std::vector<Mesh> solids = {closed_box({0, 0, 0}, {1, 1, 1}), closed_box({0, 0, 2}, {1, 1, 3})};
  EXPECT_FALSE(OpenSweeps(solids, 0.01, {}).any());
}

