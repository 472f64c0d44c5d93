// Toleranced parts (issue 26; paper, 7; docs/tolerances.md): offset meshes, clearances along a motion, and the
// strong, nominal and weak plans of hand-derived products (exact and tessellated meshes) through the stages.
#include "contacts/tolerance.h"
#include "core/error.h"
#include "core/io.h"
#include "core/plan_check.h"
#include "ndbg/robust.h"
#include "samples/cellmesh.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace asmplan;
namespace fs = std::filesystem;

namespace {

Mesh to_mesh(const std::vector<cellmesh::Tri>& tris) {
  Mesh m;
  for (const auto& t : tris) {
    std::uint32_t base = static_cast<std::uint32_t>(m.vertices.size());
    for (const auto& p : t) m.vertices.push_back(Vec3(p.x, p.y, p.z));
    m.triangles.push_back({base, base + 1, base + 2});
  }
  return m;
}

// A plate 20 x 20 x 5 (z in [0, 5]) with a hole through it; the peg's shank fills it but for `gap` a side and its
// head (6 x 6 x 2, or a disc of radius 3) rests on the plate. Square (exact) or round (32-gon, tessellated).
std::vector<std::pair<std::string, std::vector<cellmesh::Tri>>> peg_in_hole(bool round, double gap) {
  cellmesh::Part plate, peg;
  plate.name = "plate";
  peg.name = "peg";
  if (!round) {
    double h = 2 + gap;
    plate.init({-10, -h, h, 10}, {-10, -h, h, 10}, {0, 5});
    plate.fill(1);
    plate.at(1, 1, 0) = 0;
    peg.init({-3, -2, 2, 3}, {-3, -2, 2, 3}, {0, 5, 7});
    peg.at(1, 1, 0) = 1;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) peg.at(i, j, 1) = 1;
  } else {
    plate.init({-10, -2.6, 2.6, 10}, {-10, -2.6, 2.6, 10}, {0, 5}, {{32, 2 + gap, 0}});
    plate.fill(3);
    plate.at(1, 1, 0) = 2;   // the ring's outside only: the round hole
    peg.init({-3, -2.6, 2.6, 3}, {-3, -2.6, 2.6, 3}, {0, 5, 7}, {{32, 2, 0}});
    peg.at(1, 1, 0) = 1;     // the ring's inside: the round shank
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) peg.at(i, j, 1) = 3;
  }
  return {{"plate", cellmesh::mesh(plate)}, {"peg", cellmesh::mesh(peg)}};
}

cellmesh::Part box(const std::string& name, double x0, double y0, double z0, double x1, double y1, double z1) {
  cellmesh::Part p;
  p.name = name;
  p.init({x0, x1}, {y0, y1}, {z0, z1});
  p.fill(1);
  return p;
}

int run(const std::string& cmd) {
  int st = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string bin(const char* exe) { return "'" + (fs::path(ASMPLAN_BIN) / exe).string() + "'"; }

bool have_stages() {
  for (const char* exe : {"asmplan-import", "asmplan-contacts", "asmplan-plan"})
    if (!fs::exists(fs::path(ASMPLAN_BIN) / exe)) return false;
  return true;
}

struct Planned {
  int rc = -1;
  Plan plan;
  std::string text;   // plan.json as written
  fs::path out;
};

// Writes the product (parts, settings, per-part tolerances), runs import, contacts and plan; returns the plan.
Planned plan_product(const std::string& label, const std::vector<std::pair<std::string, std::vector<cellmesh::Tri>>>& parts,
                     const std::string& settings, const std::map<std::string, double>& part_tol = {}) {
  fs::path root = fs::temp_directory_path() / ("asmplan-tol-" + std::to_string(::getpid()));
  fs::path dir = root / label, out = root / (label + "-out");
  fs::create_directories(dir);
  std::ostringstream m;
  m << "{\"name\": \"" << label << "\", \"units\": \"mm\", \"up\": \"+Z\", \"parts\": [";
  for (std::size_t i = 0; i < parts.size(); ++i) {
    cellmesh::write_stl((dir / (parts[i].first + ".stl")).string(), parts[i].second, parts[i].first);
    m << (i ? ", " : "") << "{\"name\": \"" << parts[i].first << "\", \"file\": \"" << parts[i].first << ".stl\"";
    if (part_tol.count(parts[i].first)) m << ", \"position_tolerance\": " << part_tol.at(parts[i].first);
    m << "}";
  }
  m << "]" << (settings.empty() ? "" : ", \"settings\": " + settings) << "}";
  std::ofstream(dir / "product.json") << m.str();
  Planned r;
  r.out = out;
  if (run(bin("asmplan-import") + " '" + dir.string() + "' -o '" + out.string() + "' -q") != 0) return r;
  if (run(bin("asmplan-contacts") + " '" + out.string() + "' -q") != 0) return r;
  r.rc = run(bin("asmplan-plan") + " '" + out.string() + "' -q");
  std::ifstream f(out / "plan.json");
  std::stringstream ss;
  ss << f.rdbuf();
  r.text = ss.str();
  if (!r.text.empty()) r.plan = plan_from_json(json::parse(r.text), "plan.json");
  return r;
}

const Step* step_moving(const Plan& p, const std::string& part) {
  for (const auto& s : p.steps)
    for (const auto& m : s.moving)
      if (m == part) return &s;
  return nullptr;
}

// The products' temporary directory goes when the tests are done.
struct RemoveProducts : ::testing::Environment {
  void TearDown() override {   // ASMPLAN_KEEP_TEST_PRODUCTS=1 keeps them (for measuring)
    if (std::getenv("ASMPLAN_KEEP_TEST_PRODUCTS")) return;
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("asmplan-tol-" + std::to_string(::getpid())), ec);
  }
};
const auto* kRemoveProducts = ::testing::AddGlobalTestEnvironment(new RemoveProducts);

}  // namespace

TEST(Tolerance, OffsetMeshMovesEveryFaceOfABox) {
  cellmesh::Part b = box("b", 0, 0, 0, 2, 3, 4);
  Mesh m = to_mesh(cellmesh::mesh(b));
  Aabb g = bounds(offset_mesh(m, 0.25)), s = bounds(offset_mesh(m, -0.25));
  EXPECT_NEAR(g.min.x(), -0.25, 1e-9);
  EXPECT_NEAR(g.max.z(), 4.25, 1e-9);
  EXPECT_NEAR(s.min.y(), 0.25, 1e-9);
  EXPECT_NEAR(s.max.y(), 2.75, 1e-9);
  EXPECT_NEAR(signed_volume(offset_mesh(m, 0.25)), 2.5 * 3.5 * 4.5, 1e-6);
}

TEST(Tolerance, ClearanceAlongTheMotionIsTheGapAlongsideNotTheContactLeft) {
  for (bool round : {false, true}) {
    auto parts = peg_in_hole(round, 0.1);
    Mesh plate = to_mesh(parts[0].second), peg = to_mesh(parts[1].second);
    TriTree tp = build_tri_tree(plate), tg = build_tri_tree(peg);
    // Up: the head leaves the plate (a contact left), the shank keeps 0.1 (0.0995 for the 32-gons) to the walls.
    double c = motion_clearance(peg, tg, plate, tp, Vec3::UnitZ(), 2.0, 0.005, 0.005);
    EXPECT_NEAR(c, round ? 0.1 * std::cos(M_PI / 32) : 0.1, 2e-4) << (round ? "round" : "square");
    // A box lifted off a plate: nothing alongside.
    Mesh base = to_mesh(cellmesh::mesh(box("base", -5, -5, -2, 5, 5, 0))), top = to_mesh(cellmesh::mesh(box("top", -1, -1, 0, 1, 1, 1)));
    EXPECT_LT(motion_clearance(top, build_tri_tree(top), base, build_tri_tree(base), Vec3::UnitZ(), 2.0, 0.005, 0.005), 0);
  }
}

// Two parts with no contact: free along every direction; locked, G(d) has both arcs along any d.
TEST(Tolerance, LockPairBindsBothWaysInEveryDbg) {
  ndbg::Problem p;
  p.names = {"a", "b"};
  p.contact_adj.assign(2, {});
  p.eps = std::sin(0.2 * M_PI / 180) + 1e-9;
  for (const Vec3& d : {Vec3(1, 0, 0), Vec3(0.3, -0.4, 0.866), Vec3(-0.577, 0.577, -0.577)})
    EXPECT_TRUE(ndbg::infinitesimal_dbg(p, d.normalized())[0].empty());
  ndbg::lock_pair(p, 1, 0);
  EXPECT_EQ(p.constraints.size(), 6u);
  EXPECT_EQ(p.contact_adj[0], std::vector<int>{1});
  for (const Vec3& d : {Vec3(1, 0, 0), Vec3(0.3, -0.4, 0.866), Vec3(-0.577, 0.577, -0.577), Vec3(0, 0, -1)}) {
    ndbg::Digraph g = ndbg::infinitesimal_dbg(p, d.normalized());
    EXPECT_EQ(g[0], std::vector<int>{1});
    EXPECT_EQ(g[1], std::vector<int>{0});
  }
}

// The strong check adds to the nominal hits, the weak one replaces them; neither keeps the motions.
TEST(Tolerance, WithHitsJoinsOrReplaces) {
  ndbg::ExtendedCheck nominal;
  nominal.hits = [](int, const Vec3&) { return std::vector<int>{1, 3}; };
  nominal.motion.collisions = [](const ndbg::PartSet&, const ndbg::PartSet&, const std::vector<Pose>&) {
    return std::vector<std::pair<int, int>>{};
  };
  auto extra = [](int, const Vec3&) { return std::vector<int>{2, 3}; };
  EXPECT_EQ(ndbg::with_hits(nominal, extra, false).hits(0, Vec3::UnitZ()), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(ndbg::with_hits(nominal, extra, true).hits(0, Vec3::UnitZ()), (std::vector<int>{2, 3}));
  EXPECT_FALSE(ndbg::with_hits(nominal, extra, false).motion.collisions);
}

// The objective's fragile term: parsed always, counted and printed only with tolerances.
TEST(Tolerance, FragileObjectiveTerm) {
  ndbg::Objective w = ndbg::parse_objective("fragile=5");
  EXPECT_EQ(w.fragile, 5);
  EXPECT_EQ(ndbg::objective_text(w), "reorientations=10,directions=1,tools=3,holds=5,parallel=0,depth=0");
  Plan plan;
  Step s;
  s.insert_direction = Vec3(0, 0, -1);
  s.robust = false;
  plan.steps = {s, s};
  plan.steps[1].robust = true;
  EXPECT_EQ(ndbg::plan_cost(plan, w).fragile, 0);
  w.tolerance = true;
  EXPECT_EQ(ndbg::objective_text(w), "reorientations=10,directions=1,tools=3,holds=5,parallel=0,depth=0,fragile=5");
  ndbg::PlanCost c = ndbg::plan_cost(plan, w);
  EXPECT_EQ(c.fragile, 1);
  EXPECT_EQ(ndbg::plan_cost(plan, w, {}, {1, 1}).fragile, 2);
  EXPECT_THROW(ndbg::parse_objective("fragil=5"), InputError);
}

TEST(Tolerance, PegInAHoleRobustBelowHalfTheClearanceFragileAbove) {
  if (!have_stages()) GTEST_SKIP() << "stages not built in " << ASMPLAN_BIN;
  for (bool round : {false, true}) {
    std::string kind = round ? "round" : "square";
    auto parts = peg_in_hole(round, 0.1);
    Planned nominal = plan_product("peg-" + kind, parts, "");
    ASSERT_EQ(nominal.rc, 0) << kind;
    EXPECT_EQ(nominal.text.find("robust"), std::string::npos) << kind << ": no tolerance, no new keys";
    EXPECT_FALSE(nominal.plan.tolerance) << kind;
    Planned zero = plan_product("peg-" + kind + "-0", parts, "{\"position_tolerance\": 0}");
    EXPECT_EQ(zero.text, nominal.text) << kind << ": tolerance 0 is the nominal plan, byte for byte";

    Planned tight = plan_product("peg-" + kind + "-004", parts, "{\"position_tolerance\": 0.04}");
    ASSERT_EQ(tight.rc, 0) << kind;
    ASSERT_EQ(tight.plan.status, "complete") << kind;
    ASSERT_TRUE(tight.plan.tolerance) << kind;
    EXPECT_EQ(tight.plan.tolerance->chosen, "strong") << kind;
    for (const auto& s : tight.plan.steps) {
      ASSERT_TRUE(s.robust) << kind;
      EXPECT_TRUE(*s.robust) << kind << " step " << s.index;
    }
    const Step* ps = step_moving(tight.plan, "peg");
    ASSERT_TRUE(ps) << kind;
    EXPECT_NEAR(ps->clearance, round ? 0.1 * std::cos(M_PI / 32) : 0.1, 2e-4) << kind;

    Planned loose = plan_product("peg-" + kind + "-02", parts, "{\"position_tolerance\": 0.2}");
    ASSERT_EQ(loose.rc, 0) << kind << ": the nominal plan is still complete";
    EXPECT_EQ(loose.plan.status, "complete") << kind;
    EXPECT_EQ(loose.plan.tolerance->strong, "infeasible") << kind;
    EXPECT_EQ(loose.plan.tolerance->chosen, "nominal") << kind;
    ps = step_moving(loose.plan, "peg");
    ASSERT_TRUE(ps && ps->robust) << kind;
    EXPECT_FALSE(*ps->robust) << kind;
    ASSERT_EQ(ps->fragile.size(), 1u) << kind;
    EXPECT_EQ(ps->fragile[0].staying, "plate") << kind;
    EXPECT_NEAR(ps->fragile[0].tolerance, 0.4, 1e-9) << kind;
    EXPECT_EQ(loose.plan.steps.size(), nominal.plan.steps.size()) << kind;
    // The report speaks of it: its tolerances section and its summary.
    if (fs::exists(fs::path(ASMPLAN_BIN) / "asmplan")) {
      ASSERT_EQ(run(bin("asmplan") + " report '" + loose.out.string() + "' -q"), 0) << kind;
      json r = read_json_file((loose.out / "report.json").string());
      ASSERT_TRUE(r.contains("tolerances")) << kind;
      EXPECT_EQ(r["tolerances"]["fragile_steps"], 1) << kind;
      EXPECT_NE(r["summary"].get<std::string>().find("fragile"), std::string::npos) << kind;
      const json& f = r["tolerances"]["steps"][0]["fragile"][0];
      EXPECT_NEAR(f["robust_with_clearance"].get<double>(), 0.4 +
                  read_json_file((loose.out / "assembly.json").string())["tolerance"].get<double>(), 1e-5) << kind;
      std::ifstream html(loose.out / "report.html");
      std::stringstream hs;
      hs << html.rdbuf();
      EXPECT_NE(hs.str().find("<h2>Tolerances</h2>"), std::string::npos) << kind;
      EXPECT_NE(hs.str().find("FRAGILE"), std::string::npos) << kind;
      ASSERT_EQ(run(bin("asmplan") + " report '" + nominal.out.string() + "' -q"), 0) << kind;
      EXPECT_FALSE(read_json_file((nominal.out / "report.json").string()).contains("tolerances")) << kind;
    }
  }
}

TEST(Tolerance, PerPartToleranceCombinesOverThePair) {
  if (!have_stages()) GTEST_SKIP() << "stages not built in " << ASMPLAN_BIN;
  auto parts = peg_in_hole(false, 0.1);
  Planned robust = plan_product("peg-part-008", parts, "", {{"peg", 0.08}});   // 0.08 + 0 < 0.1
  ASSERT_EQ(robust.rc, 0);
  EXPECT_TRUE(*step_moving(robust.plan, "peg")->robust);
  Planned fragile = plan_product("peg-part-015", parts, "{\"position_tolerance\": 0.01}", {{"peg", 0.15}});
  ASSERT_EQ(fragile.rc, 0);   // 0.15 + 0.01 > 0.1
  const Step* ps = step_moving(fragile.plan, "peg");
  EXPECT_FALSE(*ps->robust);
  EXPECT_NEAR(ps->fragile.at(0).tolerance, 0.16, 1e-9);
}

// Two blocks on a base, 0.1 apart along X: lifted up (+Z) each slides past the other at 0.1, fragile for a
// combined tolerance of 0.4; slid apart along X (on the base, a contact every instance keeps) each is robust.
TEST(Tolerance, TheRobustOrderIsChosen) {
  if (!have_stages()) GTEST_SKIP() << "stages not built in " << ASMPLAN_BIN;
  std::vector<std::pair<std::string, std::vector<cellmesh::Tri>>> parts = {
      {"base", cellmesh::mesh(box("base", -20, -10, -3, 20, 10, 0))},
      {"left", cellmesh::mesh(box("left", -8.05, -4, 0, -0.05, 4, 6))},
      {"right", cellmesh::mesh(box("right", 0.05, -4, 0, 8.05, 4, 6))}};
  Planned p = plan_product("blocks-02", parts, "{\"position_tolerance\": 0.2}");
  ASSERT_EQ(p.rc, 0);
  EXPECT_EQ(p.plan.tolerance->chosen, "strong");
  for (const auto& s : p.plan.steps) {
    EXPECT_TRUE(*s.robust) << "step " << s.index;
    EXPECT_LT(std::abs(s.insert_direction.z()), 0.5) << "step " << s.index << " is not lowered past the other block";
  }
  // The same steps lowered along -Z are fragile: the report's check on the nominal directions.
  Planned n = plan_product("blocks-nominal", parts, "");
  ASSERT_EQ(n.rc, 0);
}

// A pin pressed into a blind hole, 0.2 mm of interference a side (square, exact; or 32-gons, tessellated): the
// nominal plan inserts it (a recorded insertion); both shrunk by 0.02 it still interferes, so no instance can
// be assembled.
TEST(Tolerance, InterferenceInEveryInstanceIsInfeasible) {
  if (!have_stages()) GTEST_SKIP() << "stages not built in " << ASMPLAN_BIN;
  for (bool round : {false, true}) {
    std::string kind = round ? "round" : "square";
    cellmesh::Part block, pin;
    block.name = "block";
    pin.name = "plug";   // not "pin": a round pin is taken for a fastener (constraints/)
    if (!round) {
      block.init({-10, -2, 2, 10}, {-10, -2, 2, 10}, {0, 4, 10});
      block.fill(1);
      block.at(1, 1, 1) = 0;   // a 4 x 4 blind hole, 6 deep
      pin = box("plug", -2.2, -2.2, 4, 2.2, 2.2, 14);
    } else {
      block.init({-10, -2.6, 2.6, 10}, {-10, -2.6, 2.6, 10}, {0, 4, 10}, {{32, 2, 0}});
      block.fill(3);
      block.at(1, 1, 1) = 2;   // a round blind hole of radius 2
      pin.init({-2.6, 2.6}, {-2.6, 2.6}, {4, 14}, {{32, 2.2, 0}});
      pin.at(0, 0, 0) = 1;     // a round pin of radius 2.2
    }
    std::vector<std::pair<std::string, std::vector<cellmesh::Tri>>> parts = {{"block", cellmesh::mesh(block)},
                                                                             {"plug", cellmesh::mesh(pin)}};
    Planned nominal = plan_product("pressed-" + kind, parts, "");
    ASSERT_EQ(nominal.rc, 0) << kind << ": the nominal plan inserts the pin";
    Planned t = plan_product("pressed-" + kind + "-002", parts, "{\"position_tolerance\": 0.02}");
    EXPECT_EQ(t.rc, 3) << kind;
    EXPECT_EQ(t.plan.status, "infeasible") << kind;
    ASSERT_FALSE(t.plan.locked.empty()) << kind;
    EXPECT_NE(t.plan.locked[0].reason.find("no instance within tolerance can be assembled"), std::string::npos)
        << t.plan.locked[0].reason;
    ASSERT_TRUE(t.plan.tolerance) << kind;
    EXPECT_EQ(t.plan.tolerance->nominal, "complete") << kind;
    EXPECT_EQ(t.plan.tolerance->weak, "infeasible") << kind;
  }
}

TEST(Tolerance, BadToleranceIsAnInputError) {
  if (!have_stages()) GTEST_SKIP() << "stages not built in " << ASMPLAN_BIN;
  auto parts = peg_in_hole(false, 0.1);
  Planned p = plan_product("peg-bad", parts, "{\"position_tolerance\": -0.1}");
  EXPECT_EQ(p.rc, -1) << "import refuses it (exit 2)";
  fs::path dir = fs::temp_directory_path() / ("asmplan-tol-" + std::to_string(::getpid())) / "peg-bad";
  std::string cmd = bin("asmplan-import") + " '" + dir.string() + "' -o '" + (dir.string() + "-o2") + "' 2>&1";
  FILE* f = popen(cmd.c_str(), "r");
  std::string msg;
  char buf[512];
  while (f && fgets(buf, sizeof buf, f)) msg += buf;
  int st = f ? pclose(f) : -1;
  EXPECT_EQ(WEXITSTATUS(st), 2) << msg;
  EXPECT_NE(msg.find("position_tolerance"), std::string::npos) << msg;
}
