// Tests of core/: mesh measures, JSON round trips of the work files, the mesh store, atomic writes and the
// progress ticker.
#include "core/error.h"
#include "core/claims.h"
#include "core/assembly_io.h"
#include "core/contacts_io.h"
#include "core/files.h"
#include "core/format.h"
#include "core/json_read.h"
#include "core/mesh_store.h"
#include "core/plan_io.h"
#include "core/progress.h"

#include <gtest/gtest.h>
#include <stdexcept>
#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <thread>
#include <unistd.h>

using namespace asmplan;
namespace fs = std::filesystem;

namespace {
Mesh unit_cube(Vec3 lo = Vec3::Zero(), double s = 1) {
  Mesh m;
  for (int k = 0; k < 8; ++k) m.vertices.push_back(lo + s * Vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}
fs::path temp_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("asmplan_test_core_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}
}  // namespace

TEST(Mesh, CubeMeasures) {
  Mesh m = unit_cube(Vec3(1, 2, 3), 2);
  EXPECT_NEAR(signed_volume(m), 8.0, 1e-12);
  EXPECT_NEAR(surface_area(m), 24.0, 1e-12);
  Aabb b = bounds(m);
  EXPECT_EQ(b.min, Vec3(1, 2, 3));
  EXPECT_EQ(b.max, Vec3(3, 4, 5));
  EXPECT_NEAR(face_normal(m, 0).z(), -1.0, 1e-12);
}

TEST(MeshStore, RoundTripAndMismatch) {
  fs::path d = temp_dir("store");
  std::vector<Mesh> ms = {unit_cube(), unit_cube(Vec3(0, 0, 1))};
  write_mesh_store((d / "meshes.bin").string(), ms);
  auto back = read_mesh_store((d / "meshes.bin").string());
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].vertices[7], ms[1].vertices[7]);
  EXPECT_EQ(back[0].triangles, ms[0].triangles);
  Assembly a;
  a.parts.resize(1);
  EXPECT_THROW(read_mesh_store((d / "meshes.bin").string(), a), InputError);
  // Truncation is detected, not read past.
  std::string s = read_file((d / "meshes.bin").string());
  write_file_atomic((d / "cut.bin").string(), s.substr(0, s.size() - 5));
  EXPECT_THROW(read_mesh_store((d / "cut.bin").string()), InputError);
  EXPECT_THROW(read_mesh_store((d / "missing.bin").string()), InputError);
}

TEST(Json, AssemblyRoundTrip) {
  Assembly a;
  a.name = "demo";
  a.tolerance = 0.01;
  Part p;
  p.name = "block";
  p.triangles = 12;
  p.vertices = 8;
  p.box = bounds(unit_cube());
  a.parts.push_back(p);
  a.rules.precedence.push_back({"x", "y"});
  a.fasteners.push_back({"screw", {"a", "b"}, "hex_key_3", "hex_socket", 3});
  Assembly b = assembly_from_json(to_json(a), "assembly.json");
  EXPECT_EQ(b.name, "demo");
  EXPECT_EQ(b.parts[0].box.max, Vec3(1, 1, 1));
  EXPECT_EQ(b.rules.precedence[0].second, "y");
  EXPECT_EQ(b.fasteners[0].tool, "hex_key_3");
  json bad = to_json(a);
  bad["tolerance"] = -1;
  try {
    assembly_from_json(bad, "assembly.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("$.tolerance"), std::string::npos);
  }
}

TEST(Json, PlanRoundTrip) {
  Plan p;
  p.status = "partial";
  Step s;
  s.index = 1;
  s.moving = {"a"};
  s.base = {"b"};
  s.insert_direction = Vec3(0, 0, -1);
  p.steps.push_back(s);
  p.tree.parts = {"a", "b"};
  p.tree.step = 1;
  p.tree.label = "pair";
  p.tree.children = {TreeNode{{"b"}, 0, {}, ""}, TreeNode{{"a"}, 0, {}, ""}};
  p.locked.push_back({{"c", "d"}, "held"});
  p.limits.push_back({"candidate directions", "stopped at 4000 of 9120 directions"});
  json j = to_json(p);
  EXPECT_EQ(j["version"], 2);
  // Flat: the root (step 1, two parts) then its base leaf and its moving leaf, in preorder.
  EXPECT_EQ(j["tree"]["root"], 0);
  ASSERT_EQ(j["tree"]["nodes"].size(), 3u);
  EXPECT_EQ(j["tree"]["nodes"][0]["children"], json::array({1, 2}));
  EXPECT_EQ(j["tree"]["nodes"][0]["size"], 2);
  EXPECT_FALSE(j["tree"]["nodes"][0].contains("parts"));
  EXPECT_EQ(j["tree"]["nodes"][2]["parts"], json::array({"a"}));
  Plan q = plan_from_json(j, "plan.json");
  EXPECT_EQ(q.status, "partial");
  EXPECT_EQ(q.steps[0].insert_direction, Vec3(0, 0, -1));
  EXPECT_EQ(q.tree.children[1].parts[0], "a");
  EXPECT_TRUE(q.tree.parts.empty());   // an inner node's parts are its leaves'
  EXPECT_EQ(tree_parts(q.tree), (std::vector<std::string>{"b", "a"}));   // base side's parts, then the moving side's
  EXPECT_EQ(q.tree.step, 1);
  EXPECT_EQ(q.tree.label, "pair");
  EXPECT_EQ(q.locked[0].reason, "held");
  ASSERT_EQ(q.limits.size(), 1u);
  EXPECT_EQ(q.limits[0].search, "candidate directions");
  EXPECT_EQ(q.limits[0].detail, "stopped at 4000 of 9120 directions");
  // An empty tree (an infeasible plan that split nothing) round-trips as no nodes.
  p.tree = TreeNode{};
  j = to_json(p);
  EXPECT_TRUE(j["tree"]["root"].is_null());
  EXPECT_TRUE(j["tree"]["nodes"].empty());
  EXPECT_TRUE(plan_from_json(j, "plan.json").tree.parts.empty());
}

TEST(Json, PlanTreeIsCheckedWithTheNodeNamed) {
  Plan p;
  p.steps.push_back(Step{1, {"a"}, {"b"}, Vec3(0, 0, -1), "translation", {}, "", {}, true, {}});
  p.tree = TreeNode{{"b", "a"}, 1, {TreeNode{{"b"}, 0, {}, ""}, TreeNode{{"a"}, 0, {}, ""}}, ""};
  struct Case {
    const char* label;
    std::function<void(json&)> edit;
    const char* says;
  };
  std::vector<Case> cases = {
      {"child id out of range", [](json& t) { t["nodes"][0]["children"][1] = 3; }, "$.tree.nodes[0].children"},
      {"child before its parent", [](json& t) { t["nodes"][0]["children"][0] = 0; }, "$.tree.nodes[0].children"},
      {"two parents", [](json& t) { t["nodes"][0]["children"][1] = 1; }, "two parents"},
      {"id not the position", [](json& t) { t["nodes"][2]["id"] = 7; }, "$.tree.nodes[2].id"},
      {"one child", [](json& t) { t["nodes"][0]["children"] = json::array({1}); }, "two node ids"},
      {"size disagrees", [](json& t) { t["nodes"][0]["size"] = 5; }, "$.tree.nodes[0].size"},
      {"leaf without parts", [](json& t) { t["nodes"][1].erase("parts"); }, "$.tree.nodes[1]: missing key \"parts\""},
      {"nested (version 1)", [](json& t) { t = {{"parts", {"a", "b"}}, {"step", 1}}; }, "version 1"},
  };
  for (const auto& c : cases) {
    json j = to_json(p);
    c.edit(j["tree"]);
    try {
      plan_from_json(j, "plan.json");
      ADD_FAILURE() << c.label << ": accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << c.label << ": " << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("plan.json: ", 0), 0u) << c.label << ": " << e.what();
    }
  }
}

TEST(Json, LinearPlanOf5000PartsIsShallow) {
  // A linear plan of 5000 parts: step k adds part k onto the chain of parts 0..k-1, so the nested tree
  // is 4999 levels deep. (Each step's base names only the previous part, and inner nodes list no parts:
  // the steps are not what is tested, and 12.5 million names would make the test slow.)
  const int n = 5000;
  Plan p;
  TreeNode chain{{"part0"}, 0, {}, ""};
  for (int k = 1; k < n; ++k) {
    std::string name = "part" + std::to_string(k);
    p.steps.push_back(Step{k, {name}, {"part" + std::to_string(k - 1)}, Vec3(0, 0, -1), "translation", {}, "", {}, true, {}});
    TreeNode up;
    up.step = k;
    up.children.reserve(2);
    up.children.push_back(std::move(chain));
    up.children.push_back(TreeNode{{name}, 0, {}, ""});
    chain = std::move(up);
  }
  p.tree = std::move(chain);
  fs::path d = temp_dir("deep");
  std::string file = (d / "plan.json").string();
  write_json_file(file, to_json(p));
  std::string text = read_file(file);
  EXPECT_LE(json_nesting_depth(text), 5u) << "plan.json nests no deeper than a few levels";
  Plan q = plan_from_json(read_json_file(file), file);
  ASSERT_EQ(q.steps.size(), static_cast<std::size_t>(n - 1));
  // Walk the chain back without recursion: n - 1 inner nodes, each adding its step's part.
  int inner = 0, leaves = 0, deepest = 0;
  visit_preorder(q.tree, [&](const TreeNode& t, int depth) {
    deepest = std::max(deepest, depth);
    if (t.children.empty()) ++leaves;
    else ++inner;
  });
  EXPECT_EQ(inner, n - 1);
  EXPECT_EQ(leaves, n);
  EXPECT_EQ(deepest, n - 1);
  const TreeNode* t = &q.tree;
  for (int k = n - 1; k >= 1; --k) {
    ASSERT_EQ(t->step, k);
    ASSERT_TRUE(t->parts.empty());
    ASSERT_EQ(t->children[1].parts, std::vector<std::string>{"part" + std::to_string(k)});
    t = &t->children[0];
  }
  EXPECT_EQ(t->parts, std::vector<std::string>{"part0"});
  EXPECT_EQ(tree_parts(q.tree).size(), static_cast<std::size_t>(n));
  // And written again, it is the same text; the root says how many parts it holds.
  EXPECT_EQ(to_json(q).dump(2) + "\n", text);
  EXPECT_EQ(to_json(q)["tree"]["nodes"][0]["size"], n);
}

TEST(Plan, VisitOrders) {
  // ((a b) c): preorder root, (a b), a, b, c; postorder a, b, (a b), c, root.
  TreeNode ab{{"a", "b"}, 1, {TreeNode{{"a"}, 0, {}, ""}, TreeNode{{"b"}, 0, {}, ""}}, ""};
  TreeNode root{{"a", "b", "c"}, 2, {ab, TreeNode{{"c"}, 0, {}, ""}}, ""};
  std::string pre, post;
  visit_preorder(root, [&](const TreeNode& t, int depth) { pre += std::to_string(t.parts.size()) + ":" + std::to_string(depth) + " "; });
  visit_postorder(root, [&](const TreeNode& t) { post += t.parts.size() == 1 ? t.parts[0] : std::to_string(t.parts.size()); post += " "; });
  EXPECT_EQ(pre, "3:0 2:1 1:2 1:2 1:1 ");
  EXPECT_EQ(post, "a b 2 c 3 ");
}

TEST(Io, AtomicWriteLeavesNoTemporary) {
  fs::path d = temp_dir("atomic");
  write_file_atomic((d / "sub" / "x.json").string(), "{}");
  int n = 0;
  for (auto& e : fs::directory_iterator(d / "sub")) { (void)e; ++n; }
  EXPECT_EQ(n, 1);
  EXPECT_THROW(read_json_file((d / "nope.json").string()), InputError);
  std::ofstream((d / "bad.json").string()) << "{ not json";
  EXPECT_THROW(read_json_file((d / "bad.json").string()), InputError);
}

TEST(Io, Tidy) {
  EXPECT_EQ(tidy(0.1 + 0.2), 0.3);
  EXPECT_EQ(tidy(0.0), 0.0);
  EXPECT_NEAR(tidy(123456.789), 123456.789, 1e-9);
}

namespace {
// Points fd 2 at a pipe and records what arrives, with the time of each newline since construction.
class StderrCapture {
 public:
  using Clock = std::chrono::steady_clock;
  StderrCapture() : t0_(Clock::now()) {
    if (::pipe(fds_) != 0) throw std::runtime_error("pipe");
    saved_ = ::dup(2);
    ::dup2(fds_[1], 2);
    reader_ = std::thread([this] {
      char buf[4096];
      ssize_t n;
      while ((n = ::read(fds_[0], buf, sizeof buf)) > 0) {
        double t = std::chrono::duration<double>(Clock::now() - t0_).count();
        for (ssize_t k = 0; k < n; ++k)
          if (buf[k] == '\n') line_times.push_back(t);
        text.append(buf, static_cast<std::size_t>(n));
      }
    });
  }
  // Restores stderr and waits for the last bytes; returns the seconds since construction.
  double stop() {
    double t = std::chrono::duration<double>(Clock::now() - t0_).count();
    ::dup2(saved_, 2);
    ::close(saved_);
    ::close(fds_[1]);
    reader_.join();
    ::close(fds_[0]);
    return t;
  }
  std::string text;
  std::vector<double> line_times;

 private:
  Clock::time_point t0_;
  int fds_[2] = {-1, -1}, saved_ = -1;
  std::thread reader_;
};
void sleep_s(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }
}  // namespace

TEST(Progress, LinesAtMostTwoSecondsApartOnAPipe) {
  ::unsetenv("ASMPLAN_PROGRESS");
  StderrCapture cap;
  {
    Progress p("test", true);
    p.set("building", 3, 10);   // once: the ticker must repeat it while the worker is busy
    sleep_s(4.6);
  }
  double end = cap.stop();
  ASSERT_GE(cap.line_times.size(), 2u) << cap.text;
  EXPECT_EQ(cap.text.rfind("asmplan-test: building 3/10 (", 0), 0u) << cap.text;
  EXPECT_EQ(cap.text.find('\r'), std::string::npos) << "no bar on a pipe";
  double prev = 0, longest = 0;
  for (double t : cap.line_times) longest = std::max(longest, t - prev), prev = t;
  longest = std::max(longest, end - prev);
  EXPECT_LE(longest, 2.0) << cap.text;
  EXPECT_GE(cap.line_times.front(), 0.9) << "quiet during the first second";
}

TEST(Progress, SilentForShortJobsAndWhenDisabled) {
  ::unsetenv("ASMPLAN_PROGRESS");
  StderrCapture cap;
  {
    Progress p("test", true);
    p.set("short", 1, 2);
    sleep_s(0.3);
  }
  {
    Progress p("test", false);
    p.set("quiet", 1, 2);
    p.line("not shown");
    sleep_s(1.7);
  }
  cap.stop();
  EXPECT_EQ(cap.text, "");
}

TEST(Progress, PermanentLinesAndBar) {
  ::setenv("ASMPLAN_PROGRESS", "bar", 1);
  StderrCapture cap;
  {
    Progress p("test", true);
    p.line("read 4 parts");         // printed at once, even in a short job
    p.set("sweeping", 5, 10);
    sleep_s(1.5);
    p.line("halfway");
  }
  cap.stop();
  ::unsetenv("ASMPLAN_PROGRESS");
  EXPECT_EQ(cap.text.rfind("asmplan-test: read 4 parts\n", 0), 0u) << cap.text;
  EXPECT_NE(cap.text.find("sweeping [############............] 5/10 ("), std::string::npos) << cap.text;
  // The permanent line replaces the bar (cleared first), then the bar is redrawn; the end clears it.
  EXPECT_NE(cap.text.find("\r\033[Kasmplan-test: halfway\n\r\033[Kasmplan-test: sweeping"), std::string::npos)
      << cap.text;
  EXPECT_EQ(cap.text.substr(cap.text.size() - 4), "\r\033[K");
}

TEST(Progress, EchoedOutputKeepsTheTickerQuiet) {
  // The driver passes its children's lines through echo(): while they come, its own ticker says nothing;
  // once they stop, it speaks within kEchoQuiet.
  ::unsetenv("ASMPLAN_PROGRESS");
  StderrCapture cap;
  {
    Progress p("", true);
    p.set("[3/5] plan");
    for (int k = 0; k < 6; ++k) {
      p.echo("asmplan-plan: child line " + std::to_string(k) + "\n");
      sleep_s(0.4);
    }
    sleep_s(1.9);
  }
  cap.stop();
  std::size_t own = cap.text.find("asmplan: [3/5] plan (");
  ASSERT_NE(own, std::string::npos) << cap.text;
  EXPECT_GT(own, cap.text.find("child line 5")) << "no ticker line while the child talks: " << cap.text;
}

// The message of the InputError that `expr` throws (empty when it throws none).
template <class F>
std::string input_error(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
#define EXPECT_THROW_MSG(expr, text) EXPECT_NE(input_error([&] { (void)(expr); }).find(text), std::string::npos)

// Issue 12 and 14 fields: a step's poses (unit quaternions, the last the identity) and its stability
// survive the round trip; a path that does not end at the assembled placement, or a quaternion that is not
// unit, is refused with the step named.
TEST(Json, PlanStepPathsAndStability) {
  Plan p;
  Step s{1, {"bar"}, {"box"}, Vec3(0, 0, -1), "rotation", {}, "", {}, false, {"bar"}};
  Pose up;
  up.translation = Vec3(0, 0, 30);
  up.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  s.path = {up, Pose{}};
  p.steps.push_back(s);
  p.tree = TreeNode{{"box", "bar"}, 1, {TreeNode{{"box"}, 0, {}, ""}, TreeNode{{"bar"}, 0, {}, ""}}, ""};
  json j = to_json(p);
  Plan q = plan_from_json(j, "plan.json");
  ASSERT_EQ(q.steps.size(), 1u);
  EXPECT_EQ(q.steps[0].motion, "rotation");
  ASSERT_EQ(q.steps[0].path.size(), 2u);
  EXPECT_NEAR(q.steps[0].path[0].translation.z(), 30.0, 1e-12);
  EXPECT_NEAR(q.steps[0].path[0].rotation.angularDistance(up.rotation), 0.0, 1e-9);
  EXPECT_FALSE(q.steps[0].stable);
  EXPECT_EQ(q.steps[0].hold, std::vector<std::string>{"bar"});

  json last = j;
  last["steps"][0]["path"][1]["translation"] = {0, 0, 1};
  EXPECT_THROW_MSG(plan_from_json(last, "plan.json"), "$.steps[0].path");
  json norm = j;
  norm["steps"][0]["path"][0]["rotation"] = {1, 1, 0, 0};
  EXPECT_THROW_MSG(plan_from_json(norm, "plan.json"), "$.steps[0].path[0].rotation");
  json none = j;
  none["steps"][0].erase("path");
  EXPECT_THROW_MSG(plan_from_json(none, "plan.json"), "needs its poses");
}

// ---------------------------------------------------------------- hostile work files (issue 16)

TEST(MeshStore, EmptyPartsAndImpossibleCountsFromTheFuzzer) {
  // fuzz/regressions/meshstore/empty-part-memcpy-null: a part with no vertices and no triangles made
  // the reader memcpy 0 bytes into a null pointer (undefined behaviour; UBSan reported it).
  std::vector<Mesh> two = {Mesh{}, unit_cube()};
  fs::path d = temp_dir("store_fuzz");
  write_mesh_store((d / "m.bin").string(), two);
  std::string bytes = read_file((d / "m.bin").string());
  auto back = parse_mesh_store(bytes, "m.bin");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(back[0].vertices.empty() && back[0].triangles.empty());
  EXPECT_EQ(back[1].triangles, two[1].triangles);
  // A part count the bytes cannot hold (8 bytes per part at least) is refused before allocating.
  std::string huge = bytes;
  const std::uint32_t count = 0xFFFFFFFFu;
  std::memcpy(&huge[12], &count, 4);
  try {
    parse_mesh_store(huge, "m.bin");
    FAIL() << "accepted 4294967295 parts in " << huge.size() << " bytes";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("m.bin: mesh store is truncated: it says 4294967295 parts"), std::string::npos) << e.what();
  }
  // Every prefix of a good store is refused with a message naming the file, never read past its end.
  for (std::size_t n = 0; n < bytes.size(); ++n) EXPECT_THROW(parse_mesh_store(bytes.substr(0, n), "m.bin"), InputError) << n;
}

// Large documents are parsed in two halves on two threads (json_read.cpp): the same value as one json::parse,
// with brackets, commas, quotes and keys inside strings, other arrays and objects beside the largest one;
// a defect anywhere gives the message of the parse in one piece; a repeated key keeps the last value.
TEST(Json, LargeDocumentsParseInHalvesToTheSameValue) {
  std::string big = "{\"small\": [1, [2, 3], {\"k\": \"a,]\"}], \"obj\": {\"x\": [4, 5], \"y\": \"}\"},\n \"pairs\": [";
  int n = 0;
  while (big.size() < kParallelJsonBytes + 1000) {
    big += (n ? ",\n" : "") + std::string("{\"a\": \"p") + std::to_string(n) + "\\\", [,]\", \"v\": [" + std::to_string(n * 0.5) +
           ", -1.25e-3, [true, null]]}";
    ++n;
  }
  big += "], \"version\": 1}";
  json expect = json::parse(big);
  json got = parse_json_text(big, "big.json");
  EXPECT_EQ(got, expect);
  ASSERT_EQ(got["pairs"].size(), static_cast<std::size_t>(n));
  EXPECT_EQ(got["pairs"][n - 1]["a"], "p" + std::to_string(n - 1) + "\", [,]");
  // A defect in either half, or after the array: the one-piece parser's message.
  for (std::size_t at : {big.size() / 4, 3 * big.size() / 4, big.size() - 3}) {
    std::string bad = big;
    bad.insert(at, "#");
    std::string one;
    try {
      json ignored = json::parse(bad);
      (void)ignored;
    } catch (const json::exception& e) {
      one = e.what();
    }
    ASSERT_FALSE(one.empty());
    try {
      parse_json_text(bad, "bad.json");
      FAIL() << "accepted a defect at byte " << at;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), "bad.json: not valid JSON: " + one);
    }
  }
  std::string twice = big;
  twice.insert(twice.size() - 1, ", \"pairs\": [7]");
  EXPECT_EQ(parse_json_text(twice, "twice.json"), json::parse(twice));
}

// ClaimSlots: each slot's work runs once, on whichever of two threads claims it first; the other waits
// or skips; work that throws gives its slot back, so the next ensure() computes it.
TEST(Claims, EachSlotIsComputedOnceAndAFailureGivesItBack) {
  const std::size_t n = 2000;
  ClaimSlots slots(n);
  std::vector<int> runs(n, 0);
  std::thread ahead([&] {
    for (std::size_t k = n; k-- > 0;) slots.claim_and_run(k, [&] { ++runs[k]; });
  });
  for (std::size_t k = 0; k < n; ++k) slots.ensure(k, [&] { ++runs[k]; });
  ahead.join();
  for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(runs[k], 1) << k;
  EXPECT_FALSE(slots.claim_and_run(0, [] {}));   // ready: nothing to claim
  ClaimSlots once(1);
  EXPECT_THROW(once.claim_and_run(0, [] { throw std::runtime_error("no"); }), std::runtime_error);
  int ran = 0;
  once.ensure(0, [&] { ++ran; });
  EXPECT_EQ(ran, 1);
}

TEST(Json, NestingAndSizeLimitsAreCheckedBeforeParsing) {
  EXPECT_EQ(json_nesting_depth(R"({"a": [1, {"b": "[[[[\"]]"}]})"), 3u);   // brackets in strings do not count
  const std::string deep = std::string(20000, '[') + std::string(20000, ']');
  EXPECT_EQ(json_nesting_depth(deep), 20000u);
  try {
    parse_json_text(deep, "deep.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("deep.json: not valid JSON for asmplan: nested 20000 levels deep, more than the limit of 512"),
              std::string::npos) << e.what();
  }
  const std::string ok = std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']');
  EXPECT_NO_THROW(parse_json_text(ok, "ok.json"));
  // Size: a sparse file says it is large without taking the disk; refused from its size alone.
  fs::path d = temp_dir("json_size");
  fs::path big = d / "big.json";
  { std::ofstream(big) << "{"; }
  fs::resize_file(big, std::uintmax_t(kMaxJsonFileBytes) + 1);
  try {
    read_json_file(big.string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(big.string() + ": the file is 1073741825 bytes, more than the limit"), std::string::npos)
        << e.what();
  }
  fs::remove(big);
}

TEST(Json, ReadersTurnStrayJsonTypesIntoInputErrors) {
  // Values of the wrong type the key checks do not look at are still bad input (exit 2), not a crash.
  json a = json::parse(R"({"name": "x", "units": "mm", "up": [0, 0, 1], "tolerance": 0.1,
                           "parts": [{"id": 0, "name": "a", "triangles": 1, "vertices": 3, "source": 7}]})");
  try {
    assembly_from_json(a, "assembly.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("assembly.json: ", 0), 0u) << e.what();
  }
  // An object where an array is read by position: a message with the key path.
  try {
    plan_from_json(json::parse(R"({"status": "complete", "steps": {"0": {}}})"), "plan.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "plan.json: $.steps: expected an array, got object");
  }
}

TEST(Json, OptionalKeysOfTheWrongTypeNameTheirKey) {
  // Found by the plan and contacts fuzzers (fuzz/regressions/plan, fuzz/regressions/contacts): an optional
  // key read with json::value threw a nlohmann type_error that only the safety net caught.
  auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("not refused");
  };
  const std::string plan = R"({"status": "complete", "steps": [], "search": )";
  EXPECT_EQ(message([&] { plan_from_json(json::parse(plan + R"({"objective": 4}})"), "plan.json"); }),
            "plan.json: $.search.objective: expected a string, got 4");
  EXPECT_EQ(message([&] { plan_from_json(json::parse(plan + R"({"terms": {"depth": 1e300}}})"), "plan.json"); }),
            "plan.json: $.search.terms.depth: expected a whole number from -1000000000000000 to 1000000000000000, got 1e+300");
  EXPECT_EQ(message([&] { plan_from_json(json::parse(R"({"status": "complete", "steps": [], "stats": 3})"), "plan.json"); }),
            "plan.json: $.stats: expected an object, got number");
  Assembly a;
  a.parts.resize(2);
  a.parts[0].name = "a", a.parts[1].name = "b";
  json c = json::parse(R"({"tolerance": 0.05, "pairs": [{"a": "a", "b": "b", "patches": [
                           {"area": "face", "normal": [0, 0, 1], "points": [[0, 0, 0]]}]}]})");
  EXPECT_EQ(message([&] { contacts_from_json(c, "contacts.json", a); }),
            "contacts.json: $.pairs[0].patches[0].area: expected a number, got \"face\"");
  c["pairs"][0]["patches"][0]["area"] = 2.5;
  EXPECT_EQ(message([&] { EXPECT_EQ(contacts_from_json(c, "contacts.json", a).pairs[0].patches[0].area, 2.5); }),
            "not refused");
}

TEST(Json, CountsAndIndicesMustBeWholeNumbersInRange) {
  // A count read as a double and cast to an integer type is undefined behaviour when it is huge or
  // fractional (the assembly fuzzer's "triangles": 4.8e94): the readers refuse it with the key path.
  auto refused = [](const char* part, const char* expect) {
    json a = json::parse(std::string(R"({"name": "x", "units": "mm", "up": [0, 0, 1], "tolerance": 0.1, "parts": [)") +
                         part + "]}");
    try {
      assembly_from_json(a, "assembly.json");
      ADD_FAILURE() << part;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  refused(R"({"id": 0, "name": "a", "triangles": 4.8e94, "vertices": 3})", "$.parts[0].triangles: expected a whole number");
  refused(R"({"id": 0, "name": "a", "triangles": 1, "vertices": 2.5})", "$.parts[0].vertices: expected a whole number");
  refused(R"({"id": -3e20, "name": "a", "triangles": 1, "vertices": 3})", "$.parts[0].id: expected a whole number");
  json ok = json::parse(R"({"name": "x", "units": "mm", "up": [0, 0, 1], "tolerance": 0.1,
                            "parts": [{"id": 0, "name": "a", "triangles": 1e6, "vertices": 3}]})");
  EXPECT_EQ(assembly_from_json(ok, "assembly.json").parts[0].triangles, 1000000u);
}

TEST(Io, FailedWritesLeaveTheOldFileAndNoTemporary) {
  fs::path d = temp_dir("atomic_fail");
  write_file_atomic((d / "x.json").string(), "old");
  // A directory in the way of the rename: the write fails, the message names the file.
  fs::create_directories(d / "y.json" / "inside");
  EXPECT_THROW(write_file_atomic((d / "y.json").string(), "new"), InputError);
  int n = 0;
  for (auto& e : fs::directory_iterator(d)) n += e.path().filename().string().find(".tmp.") != std::string::npos;
  EXPECT_EQ(n, 0);
  EXPECT_EQ(read_file((d / "x.json").string()), "old");
}

TEST(Io, TidyKeepsTheEndsOfTheDoubleRangeFinite) {
  // fuzz/regressions/assembly/tidy-overflow-box-null.json: a box corner near DBL_MAX rounded to
  // infinity and was written back as null, so assembly.json did not read back.
  for (double x : {1.7976931348623157e308, -1.79e308}) EXPECT_NEAR(tidy(x), x, std::fabs(x) * 1e-8) << x;
  for (double x : {4.9e-324, -2.2e-310}) EXPECT_TRUE(std::isfinite(tidy(x)) && std::fabs(tidy(x)) < 1e-300) << x;
  Assembly a;
  a.name = "x";
  a.units = "mm";
  a.tolerance = 0.1;
  Part p;
  p.name = "a";
  p.box.min = Vec3(-1.7976931348623157e308, 4.9e-324, 0);
  p.box.max = Vec3(1.79e308, 1, 1);
  a.parts.push_back(p);
  Assembly back = assembly_from_json(json::parse(to_json(a).dump()), "assembly.json");
  EXPECT_NEAR(back.parts[0].box.max.x(), 1.79e308, 1e300);
  // fuzz/regressions/assembly/tidy-overflow-box-null.json: a part without "box" has an empty box
  // (infinite corners), which was written back as nulls; now it is left out.
  a.parts[0].box = Aabb{};
  json j = to_json(a);
  EXPECT_FALSE(j["parts"][0].contains("box"));
  EXPECT_NO_THROW(assembly_from_json(json::parse(j.dump()), "assembly.json"));
}
