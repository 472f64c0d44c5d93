// Tests of the plan stage's last act (issue 21; paper, 2): the replay of a plan before it is written and the
// unplanning of the steps it rejects, on hand-made plans whose answers are derived by hand.
#include "core/io.h"
#include "core/plan_check.h"
#include "pipeline/plan_replay.h"
#include "tests/contacts_fixtures.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>

using namespace asmplan;
using namespace asmplan::test;

namespace {
TreeNode leaf(const std::string& p) {
  TreeNode n;
  n.parts = {p};
  return n;
}
TreeNode join(TreeNode base, TreeNode moving, int step) {
  TreeNode n;
  n.parts = tree_parts(base);
  for (const auto& p : tree_parts(moving)) n.parts.push_back(p);
  n.step = step;
  n.children = {std::move(base), std::move(moving)};
  return n;
}
Step step(int index, std::vector<std::string> moving, std::vector<std::string> base, Vec3 d) {
  Step s;
  s.index = index;
  s.moving = std::move(moving);
  s.base = std::move(base);
  s.insert_direction = d;
  return s;
}
// A stack: plate (base), block on it, lid on the block, a pin into the lid: steps 1, 2, 3 insert along -Z.
struct Stack {
  Assembly a;
  std::vector<Mesh> meshes;
  Plan plan;
  explicit Stack(Vec3 lid_direction) {
    meshes = {box({-10, -10, -2}, {10, 10, 0}), box({-5, -5, 0}, {5, 5, 4}), box({-5, -5, 4}, {5, 5, 6}),
              cylinder(1, 24, 6, 9)};
    a = assembly_of(meshes, 0.05);
    std::vector<std::string> n;
    for (const auto& p : a.parts) n.push_back(p.name);
    plan.steps = {step(1, {n[1]}, {n[0]}, -Vec3::UnitZ()), step(2, {n[2]}, {n[0], n[1]}, lid_direction),
                  step(3, {n[3]}, {n[0], n[1], n[2]}, -Vec3::UnitZ())};
    plan.tree = join(join(join(leaf(n[0]), leaf(n[1]), 1), leaf(n[2]), 2), leaf(n[3]), 3);
  }
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const auto& p : a.parts) n.push_back(p.name);
    return n;
  }
};
}  // namespace

// A plan whose every step is free replays clean; a step whose lid comes in sideways through the block it
// rests on... is free too (it slides on the block's top): the same lid from below, through the block, is not.
TEST(PlanReplay, RejectsOnlyTheStepThatCollides) {
  Stack ok(-Vec3::UnitZ());
  EXPECT_TRUE(replay_plan(ok.plan, ok.names(), ok.meshes, 0.05, {}).colliding.empty());
  Stack slide(Vec3::UnitX());
  EXPECT_TRUE(replay_plan(slide.plan, slide.names(), slide.meshes, 0.05, {}).colliding.empty());
  Stack up(Vec3::UnitZ());   // the lid inserted upwards: it comes from below, through the plate and the block
  ndbg::VerifyReport r = replay_plan(up.plan, up.names(), up.meshes, 0.05, {});
  ASSERT_EQ(r.colliding.size(), 1u);
  EXPECT_EQ(r.colliding.begin()->first, 2);
  // On several threads (the plan stage's replay): the same report, violation for violation.
  for (int threads : {2, 3}) {
    ndbg::VerifyReport p = replay_plan(up.plan, up.names(), up.meshes, 0.05, {}, threads);
    EXPECT_EQ(p.violations, r.violations) << threads;
    EXPECT_EQ(p.colliding, r.colliding) << threads;
    EXPECT_EQ(p.pair_sweeps, r.pair_sweeps) << threads;
  }
}

// Unplanning step 2 of the stack: its node becomes the locked leaf {plate, block, lid}, steps 1 and 2 go,
// step 3 becomes step 1, the plan is partial and still passes the readers' checks.
TEST(PlanReplay, UnplanTurnsTheNodeIntoALockedLeaf) {
  Stack s(Vec3::UnitZ());
  s.plan.status = "complete";
  EXPECT_EQ(unplan_steps(s.plan, {{2, "step 2: lid hits block"}}), 2);
  EXPECT_EQ(s.plan.status, "partial");
  ASSERT_EQ(s.plan.steps.size(), 1u);
  EXPECT_EQ(s.plan.steps[0].index, 1);
  EXPECT_EQ(s.plan.steps[0].moving, std::vector<std::string>{s.a.parts[3].name});
  EXPECT_EQ(s.plan.tree.step, 1);
  ASSERT_EQ(s.plan.tree.children.size(), 2u);
  EXPECT_TRUE(s.plan.tree.children[0].children.empty());
  EXPECT_EQ(s.plan.tree.children[0].parts.size(), 3u);
  ASSERT_EQ(s.plan.locked.size(), 1u);
  EXPECT_EQ(s.plan.locked[0].parts.size(), 3u);
  EXPECT_NE(s.plan.locked[0].reason.find("lid hits block"), std::string::npos);
  EXPECT_NO_THROW(validate_plan(s.a, s.plan, "plan.json"));
  // Nothing to unplan: nothing changes.
  Stack t(-Vec3::UnitZ());
  EXPECT_EQ(unplan_steps(t.plan, {}), 0);
  EXPECT_EQ(t.plan.steps.size(), 3u);
}

// A fastener threaded into what it fastens is an insertion, not a collision: insertion_pairs names the pair
// when contacts.json records their interference and plan.fasteners says the one fastens the other.
TEST(PlanReplay, FastenerInsertionsAreNotCollisions) {
  Plan p;
  FastenerUse f;
  f.name = "screw";
  f.fastens = {"plate"};
  p.fasteners = {f};
  ContactSet c;
  Interference x;
  x.a = 0;
  x.b = 3;
  x.a_name = "plate";
  x.b_name = "screw";
  c.interferences = {x};
  auto pairs = insertion_pairs(p, c);
  EXPECT_EQ(pairs.size(), 1u);
  EXPECT_TRUE(pairs.count({0, 3}));
  c.interferences[0].a_name = "other";
  EXPECT_TRUE(insertion_pairs(p, c).empty());
}

// ================================================================== the property test (issue 21, item 4)
// Many generated products (random stacks of tessellated boxes, boxes in boxes, open, unsewn, inverted and T-junction
// meshes), each imported, its contacts found and planned by the stage executables; for each: the plan file
// reads back and passes the readers' checks, `asmplan-plan --verify` (the replay) and asmplan-replay-check
// (bench/replay_check.cpp, which shares no code with either) accept every step, and a complete plan places
// every part.
namespace {
namespace fs = std::filesystem;

// The box [lo, hi] with each face split into n x n quads; `sewn` false repeats the shared vertices per face
// (faces not sewn), `inward` flips every triangle; `open_bottom` leaves out the -Z face (a surface);
// `tjunctions` splits every other face into n + 1 x n + 1 quads: watertight, but the faces meet at
// T-junctions (edges of one face end on the middle of the next face's edges), so no edge-manifold mesh.
Mesh grid_box(Vec3 lo, Vec3 hi, int n, bool sewn = true, bool inward = false, bool open_bottom = false,
              bool tjunctions = false) {
  Mesh m;
  std::map<std::array<long long, 3>, std::uint32_t> at;
  auto vertex = [&](const Vec3& p) {
    std::array<long long, 3> k{std::llround(p.x() * 1e6), std::llround(p.y() * 1e6), std::llround(p.z() * 1e6)};
    if (sewn) {
      auto it = at.find(k);
      if (it != at.end()) return it->second;
    }
    m.vertices.push_back(p);
    std::uint32_t id = static_cast<std::uint32_t>(m.vertices.size() - 1);
    if (sewn) at[k] = id;
    return id;
  };
  Vec3 s = hi - lo;
  // Each face: origin corner and two edges whose cross product points out.
  struct Face { Vec3 o, u, v; };
  std::vector<Face> faces = {
      {{lo.x(), lo.y(), hi.z()}, {s.x(), 0, 0}, {0, s.y(), 0}}, {{lo.x(), lo.y(), lo.z()}, {0, s.y(), 0}, {s.x(), 0, 0}},
      {{lo.x(), lo.y(), lo.z()}, {s.x(), 0, 0}, {0, 0, s.z()}}, {{lo.x(), hi.y(), lo.z()}, {0, 0, s.z()}, {s.x(), 0, 0}},
      {{lo.x(), lo.y(), lo.z()}, {0, 0, s.z()}, {0, s.y(), 0}}, {{hi.x(), lo.y(), lo.z()}, {0, s.y(), 0}, {0, 0, s.z()}}};
  const int n0 = n;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (open_bottom && f == 1) continue;
    n = n0 + (tjunctions && f % 2 == 1 ? 1 : 0);
    std::vector<std::uint32_t> id;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) id.push_back(vertex(faces[f].o + (double(i) / n) * faces[f].u + (double(j) / n) * faces[f].v));
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        std::uint32_t q0 = id[j * (n + 1) + i], q1 = id[j * (n + 1) + i + 1], q2 = id[(j + 1) * (n + 1) + i + 1],
                      q3 = id[(j + 1) * (n + 1) + i];
        if (inward) {
          m.triangles.push_back({q0, q2, q1});
          m.triangles.push_back({q0, q3, q2});
        } else {
          m.triangles.push_back({q0, q1, q2});
          m.triangles.push_back({q0, q2, q3});
        }
      }
  }
  return m;
}

void write_stl(const fs::path& file, const Mesh& m) {
  std::ofstream f(file);
  f.imbue(std::locale::classic());
  f.precision(10);
  f << "solid p\n";
  for (const auto& t : m.triangles) {
    Vec3 n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    if (n.norm() > 0) n.normalize();
    f << "facet normal " << n.x() << " " << n.y() << " " << n.z() << "\n outer loop\n";
    for (int c = 0; c < 3; ++c) f << "  vertex " << m.vertices[t[c]].x() << " " << m.vertices[t[c]].y() << " " << m.vertices[t[c]].z() << "\n";
    f << " endloop\nendfacet\n";
  }
  f << "endsolid p\n";
}

struct Generated {
  std::string label;
  std::vector<std::pair<std::string, Mesh>> parts;
};

// A stack of 3 to 6 boxes along +Z, each resting on the one below, random sizes, offsets and tessellations;
// one in four parts unsewn, one in eight inverted; with `tjunctions`, every part's faces meet at T-junctions.
Generated random_stack(std::mt19937& rng, int k, bool tjunctions = false) {
  std::uniform_real_distribution<double> size(4, 20), shift(-2, 2), height(1, 6);
  std::uniform_int_distribution<int> count(3, 6), facets(1, 3), one_in(0, 7);
  Generated g{(tjunctions ? "tjunction-stack-" : "stack-") + std::to_string(k), {}};
  int n = count(rng);
  double z = 0, cx = 0, cy = 0;
  for (int i = 0; i < n; ++i) {
    double sx = size(rng), sy = size(rng), h = height(rng);
    cx += i ? shift(rng) : 0;
    cy += i ? shift(rng) : 0;
    int r = one_in(rng);
    g.parts.push_back({"block_" + std::to_string(i + 1),
                       grid_box({cx - sx / 2, cy - sy / 2, z}, {cx + sx / 2, cy + sy / 2, z + h}, facets(rng), r > 1, r == 0,
                                false, tjunctions)});
    z += h;
  }
  return g;
}

// Boxes in boxes: a tray (a floor and four walls, five parts), a smaller tray inside it, a cube in that one,
// a lid on the outer tray; tessellations vary.
Generated boxes_in_boxes(std::mt19937& rng, int k) {
  std::uniform_int_distribution<int> facets(1, 3);
  Generated g{"nested-" + std::to_string(k), {}};
  auto tray = [&](const std::string& name, double half, double z0, double h) {
    double t = 1;
    g.parts.push_back({name + "_floor", grid_box({-half, -half, z0}, {half, half, z0 + t}, facets(rng))});
    g.parts.push_back({name + "_wall_x0", grid_box({-half, -half, z0 + t}, {-half + t, half, z0 + h}, facets(rng))});
    g.parts.push_back({name + "_wall_x1", grid_box({half - t, -half, z0 + t}, {half, half, z0 + h}, facets(rng))});
    g.parts.push_back({name + "_wall_y0", grid_box({-half + t, -half, z0 + t}, {half - t, -half + t, z0 + h}, facets(rng))});
    g.parts.push_back({name + "_wall_y1", grid_box({-half + t, half - t, z0 + t}, {half - t, half, z0 + h}, facets(rng))});
  };
  tray("outer", 20, 0, 15);
  tray("inner", 12, 1, 10);
  g.parts.push_back({"cube", grid_box({-3, -3, 2}, {3, 3, 8}, facets(rng))});
  g.parts.push_back({"lid", grid_box({-20, -20, 15}, {20, 20, 17}, facets(rng))});
  return g;
}

// A surface cover (five faces, no thickness) over a peg on a base.
Generated surface_cover(int n, bool inward) {
  Generated g{"cover-" + std::to_string(n) + (inward ? "-in" : ""), {}};
  g.parts.push_back({"base", grid_box({-30, -30, -5}, {30, 30, 0}, n)});
  g.parts.push_back({"peg", grid_box({-2, -2, 0}, {2, 2, 15}, n)});
  g.parts.push_back({"cover", grid_box({-10, -10, 0}, {10, 10, 20}, n, true, inward, true)});
  return g;
}

int run(const std::string& cmd) {
  int st = std::system((cmd + " > /dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
}  // namespace

TEST(PlanReplay, PropertyEveryPlanReplaysClean) {
  const fs::path bin(ASMPLAN_BIN);
  for (const char* exe : {"asmplan-import", "asmplan-contacts", "asmplan-plan", "asmplan-replay-check"})
    if (!fs::exists(bin / exe)) GTEST_SKIP() << exe << " not built in " << bin;
  std::mt19937 rng(20261225);
  std::vector<Generated> products;
  for (int k = 0; k < 8; ++k) products.push_back(random_stack(rng, k));
  for (int k = 0; k < 2; ++k) products.push_back(boxes_in_boxes(rng, k));
  for (int k = 0; k < 2; ++k) products.push_back(random_stack(rng, k, true));
  for (int n : {1, 3})
    for (bool in : {false, true}) products.push_back(surface_cover(n, in));
  fs::path root = fs::temp_directory_path() / ("asmplan-property-" + std::to_string(::getpid()));
  int complete = 0, steps = 0, rejected = 0;
  for (const auto& g : products) {
    fs::path dir = root / g.label, out = root / (g.label + "-out");
    fs::create_directories(dir);
    std::ostringstream manifest;
    manifest << "{\"name\": \"" << g.label << "\", \"units\": \"mm\", \"up\": \"+Z\", \"parts\": [";
    for (std::size_t i = 0; i < g.parts.size(); ++i) {
      write_stl(dir / (g.parts[i].first + ".stl"), g.parts[i].second);
      manifest << (i ? ", " : "") << "{\"name\": \"" << g.parts[i].first << "\", \"file\": \"" << g.parts[i].first << ".stl\"}";
    }
    manifest << "]}";
    std::ofstream(dir / "product.json") << manifest.str();
    std::string q = " -q";
    ASSERT_EQ(run("'" + (bin / "asmplan-import").string() + "' '" + dir.string() + "' -o '" + out.string() + "'" + q), 0) << g.label;
    ASSERT_EQ(run("'" + (bin / "asmplan-contacts").string() + "' '" + out.string() + "'" + q), 0) << g.label;
    int rc = run("'" + (bin / "asmplan-plan").string() + "' '" + out.string() + "'" + q);
    ASSERT_TRUE(rc == 0 || rc == 3) << g.label << ": asmplan-plan exit " << rc;
    Assembly a = assembly_from_json(read_json_file((out / "assembly.json").string()), "assembly.json");
    Plan plan;
    ASSERT_NO_THROW(plan = plan_from_json(read_json_file((out / "plan.json").string()), "plan.json")) << g.label;
    EXPECT_NO_THROW(validate_plan(a, plan, "plan.json")) << g.label;
    EXPECT_EQ(run("'" + (bin / "asmplan-plan").string() + "' '" + out.string() + "' --verify -q"), 0) << g.label;
    // The independent checker too (bench/replay_check.cpp), surface covers included: it draws open rims back
    // into their surface by its offset, so a rim resting on a face lifts off it.
    int checked = run("'" + (bin / "asmplan-replay-check").string() + "' '" + out.string() + "' --allow-recorded -q");
    EXPECT_EQ(checked, 0) << g.label;
    rejected += checked != 0;
    steps += static_cast<int>(plan.steps.size());
    if (plan.status == "complete") {
      ++complete;
      std::set<std::string> placed;
      for (const auto& s : plan.steps) {
        placed.insert(s.moving.begin(), s.moving.end());
        placed.insert(s.base.begin(), s.base.end());
      }
      if (!plan.steps.empty()) {
        EXPECT_EQ(placed.size(), a.parts.size()) << g.label;
      }
    }
    // The surface cover (issue 21): two steps, the peg first, then the cover from above.
    if (g.label.rfind("cover-", 0) == 0) {
      EXPECT_EQ(plan.status, "complete") << g.label;
      ASSERT_EQ(plan.steps.size(), 2u) << g.label;
      EXPECT_EQ(plan.steps[0].moving, std::vector<std::string>{"peg"}) << g.label;
      EXPECT_EQ(plan.steps[1].moving, std::vector<std::string>{"cover"}) << g.label;
      EXPECT_LT(plan.steps[1].insert_direction.z(), -0.99) << g.label;
    }
  }
  std::printf("property: %zu products planned, %d complete, %d steps replayed by --verify and asmplan-replay-check, "
              "%d plan(s) the checker rejected\n", products.size(), complete, steps, rejected);
  // Stacks and nested trays come apart by hand: most plans are complete, and steps were replayed.
  EXPECT_GE(complete, 10);
  EXPECT_GE(steps, 30);
  std::error_code ec;
  fs::remove_all(root, ec);
}
