// Tests of the plan stage: strong components, the infinitesimal DBG and its candidate directions, the exact
// translational sweep (geom/sweep.h), the partition search with hand-made blocking relations and hooks,
// the replay (--verify), a dense-sampling reference on S^2, and the samples and the STEP pen end to end
// through the executables (asmplan-import, asmplan-contacts, asmplan-plan).
#include "geom/sweep.h"
#include "core/error.h"
#include "core/io.h"
#include "core/pose.h"
#include "ndbg/ndbg.h"
#include "ndbg/verify.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <thread>

using namespace asmplan;
using namespace asmplan::ndbg;
namespace fs = std::filesystem;

namespace {

// ------------------------------------------------------------------ meshes
Mesh box_mesh(const Vec3& lo, const Vec3& hi) {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back({i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z()});
  m.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

void append(Mesh& m, const Mesh& o, bool flip = false) {
  auto base = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), o.vertices.begin(), o.vertices.end());
  for (auto t : o.triangles) {
    if (flip) std::swap(t[1], t[2]);
    m.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
}

// Regular N-gon prism (vertex at angle `phase`), axis Z, from z0 to z1.
Mesh prism(double r, int N, double z0, double z1, double phase = 0, Vec3 c = Vec3::Zero()) {
  Mesh m;
  for (int k = 0; k < N; ++k) {
    double a = phase + 2 * M_PI * k / N;
    m.vertices.push_back(c + Vec3(r * std::cos(a), r * std::sin(a), z0));
  }
  for (int k = 0; k < N; ++k) {
    double a = phase + 2 * M_PI * k / N;
    m.vertices.push_back(c + Vec3(r * std::cos(a), r * std::sin(a), z1));
  }
  auto u = [](int k) { return static_cast<std::uint32_t>(k); };
  for (int k = 1; k + 1 < N; ++k) {
    m.triangles.push_back({0, u(k + 1), u(k)});           // bottom, -Z
    m.triangles.push_back({u(N), u(N + k), u(N + k + 1)});  // top, +Z
  }
  for (int k = 0; k < N; ++k) {
    int k1 = (k + 1) % N;
    m.triangles.push_back({u(k), u(k1), u(N + k1)});
    m.triangles.push_back({u(k), u(N + k1), u(N + k)});
  }
  return m;
}

// A block [lo, hi] with a through hole: a regular N-gon of circumradius r on the Z axis (closed mesh).
Mesh holed_block(const Vec3& lo, const Vec3& hi, double r, int N) {
  Mesh m;
  // Outer side walls of the block.
  Mesh b = box_mesh(lo, hi);
  for (std::size_t t = 4; t < 12; ++t) {   // the four side faces (skip -Z and +Z)
    auto base = static_cast<std::uint32_t>(m.vertices.size());
    for (int k = 0; k < 3; ++k) m.vertices.push_back(b.vertices[b.triangles[t][k]]);
    m.triangles.push_back({base, base + 1, base + 2});
  }
  // Hole wall, facing the axis.
  Mesh hole = prism(r, N, lo.z(), hi.z());
  for (std::size_t t = 2 * (N - 2); t < hole.triangles.size(); ++t) {
    auto base = static_cast<std::uint32_t>(m.vertices.size());
    auto tri = hole.triangles[t];
    for (int k = 0; k < 3; ++k) m.vertices.push_back(hole.vertices[tri[k]]);
    m.triangles.push_back({base, base + 2, base + 1});
  }
  // Top and bottom faces around the hole: an annulus out to a concentric polygon of circumradius 0.9 of the
  // block's half width (the corners beyond it are left open: the sweep does not need a closed mesh).
  double R = 0.9 * 0.5 * std::min(hi.x() - lo.x(), hi.y() - lo.y());
  for (double z : {lo.z(), hi.z()}) {
    bool top = z == hi.z();
    for (int k = 0; k < N; ++k) {
      double a0 = 2 * M_PI * k / N, a1 = 2 * M_PI * (k + 1) / N;
      Vec3 p0(r * std::cos(a0), r * std::sin(a0), z), p1(r * std::cos(a1), r * std::sin(a1), z);
      Vec3 q0(R * std::cos(a0), R * std::sin(a0), z), q1(R * std::cos(a1), R * std::sin(a1), z);
      for (auto tri : {std::array<Vec3, 3>{p0, q0, q1}, std::array<Vec3, 3>{p0, q1, p1}}) {
        if (!top) std::swap(tri[1], tri[2]);
        auto base = static_cast<std::uint32_t>(m.vertices.size());
        for (const auto& v : tri) m.vertices.push_back(v);
        m.triangles.push_back({base, base + 1, base + 2});
      }
    }
  }
  return m;
}

// ------------------------------------------------------------------ hand-made products
struct Product {
  Assembly a;
  ContactSet c;
  std::vector<Mesh> meshes;
  int add(const std::string& name, Mesh m) {
    Part p;
    p.id = static_cast<int>(a.parts.size());
    p.name = name;
    p.box = bounds(m);
    p.volume = signed_volume(m);
    a.parts.push_back(p);
    meshes.push_back(std::move(m));
    return p.id;
  }
  // A face contact: normal n from b into a.
  void touch(int a_, int b_, Vec3 n) {
    if (a_ > b_) {
      std::swap(a_, b_);
      n = -n;
    }
    for (auto& pr : c.pairs)
      if (pr.a == a_ && pr.b == b_) {
        pr.patches.push_back({n.normalized(), {}, 1.0, "face"});
        return;
      }
    ContactPair pr;
    pr.a = a_;
    pr.b = b_;
    pr.a_name = a.parts[a_].name;
    pr.b_name = a.parts[b_].name;
    pr.patches.push_back({n.normalized(), {}, 1.0, "face"});
    c.pairs.push_back(pr);
    std::sort(c.pairs.begin(), c.pairs.end(), [](auto& x, auto& y) { return std::tie(x.a, x.b) < std::tie(y.a, y.b); });
  }
};

// A stack of three boxes on the Z axis.
Product stack3() {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  int b1 = p.add("bottom", box_mesh({0, 0, 0}, {10, 10, 2}));
  int b2 = p.add("middle", box_mesh({1, 1, 2}, {9, 9, 4}));
  int b3 = p.add("top", box_mesh({2, 2, 4}, {8, 8, 6}));
  p.touch(b2, b1, Vec3::UnitZ());
  p.touch(b3, b2, Vec3::UnitZ());
  return p;
}

struct Geometry {
  std::unique_ptr<SweepIndex> index;
  ExtendedCheck check;
};
Geometry geometry(const Product& p) {
  Geometry g;
  g.index = std::make_unique<SweepIndex>(p.meshes, p.c.tolerance);
  SweepIndex* ix = g.index.get();
  g.check.hits = [ix](int i, const Vec3& d) { return ix->hits(i, d); };
  g.check.detail = [ix](int i, int j, const Vec3& d, double& dist, Vec3& at) {
    SweepHit h = ix->hit(i, j, d);
    dist = h.distance;
    at = h.at;
    return h.hit;
  };
  g.check.sweeps = [ix] { return ix->pair_sweeps(); };
  return g;
}

PlanSettings quiet(const std::string& strategy = "linear") {
  PlanSettings s;
  s.verbose = 0;
  s.strategy = strategy;
  return s;
}

bool parallel(const Vec3& a, const Vec3& b) { return a.normalized().dot(b.normalized()) > 1 - 1e-9; }

int step_of(const Plan& plan, const std::string& part) {
  for (const auto& s : plan.steps)
    if (std::find(s.moving.begin(), s.moving.end(), part) != s.moving.end()) return s.index;
  return 0;
}

// ------------------------------------------------------------------ a hand-made relation (no geometry)
// `free` lists, per direction key, nothing: the extended check is given as explicit "i hits j" sets that do
// not depend on the direction.
ExtendedCheck relation(std::map<int, std::vector<int>> hits) {
  ExtendedCheck x;
  x.hits = [hits](int i, const Vec3&) {
    auto it = hits.find(i);
    return it == hits.end() ? std::vector<int>{} : it->second;
  };
  return x;
}

}  // namespace

// ================================================================== graphs
TEST(NdbgStrongComponents, Table) {
  struct Case {
    const char* label;
    Digraph g;
    std::vector<std::vector<int>> expect;   // groups of equal components
  };
  std::vector<Case> cases = {
      {"chain", {{1}, {2}, {}}, {{0}, {1}, {2}}},
      {"cycle", {{1}, {2}, {0}}, {{0, 1, 2}}},
      {"two cycles", {{1}, {0, 2}, {3}, {2}}, {{0, 1}, {2, 3}}},
      {"isolated", {{}, {}, {}}, {{0}, {1}, {2}}},
      {"self loop", {{0}, {0}}, {{0}, {1}}},
  };
  for (const auto& c : cases) {
    int k = 0;
    auto comp = strong_components(c.g, &k);
    EXPECT_EQ(k, static_cast<int>(c.expect.size())) << c.label;
    for (const auto& grp : c.expect)
      for (int v : grp) EXPECT_EQ(comp[v], comp[grp[0]]) << c.label;
    for (std::size_t a = 0; a < c.expect.size(); ++a)
      for (std::size_t b = a + 1; b < c.expect.size(); ++b) EXPECT_NE(comp[c.expect[a][0]], comp[c.expect[b][0]]) << c.label;
    // Reverse topological numbering: an arc never goes to a larger component number.
    for (std::size_t v = 0; v < c.g.size(); ++v)
      for (int w : c.g[v]) EXPECT_LE(comp[w], comp[v]) << c.label;
  }
  EXPECT_EQ(closure({{1}, {2}, {}, {0}}, {3}), (std::vector<int>{0, 1, 2, 3}));
}

TEST(NdbgInfinitesimalDbg, ArcsFromOneContact) {
  Product p = stack3();
  Problem pr = make_problem(p.a, p.c);
  ASSERT_EQ(pr.constraints.size(), 2u);
  struct Case {
    Vec3 d;
    std::vector<std::pair<int, int>> arcs;
  };
  std::vector<Case> cases = {
      {Vec3::UnitZ(), {{0, 1}, {1, 2}}},     // moving up, the part below hits the one above
      {-Vec3::UnitZ(), {{1, 0}, {2, 1}}},
      {Vec3::UnitX(), {}},                   // sliding
      {Vec3(1, 0, 1).normalized(), {{0, 1}, {1, 2}}},
  };
  for (const auto& c : cases) {
    Digraph g = infinitesimal_dbg(pr, c.d);
    std::vector<std::pair<int, int>> arcs;
    for (int a = 0; a < 3; ++a)
      for (int b : g[a]) arcs.push_back({a, b});
    EXPECT_EQ(arcs, c.arcs) << direction_name(c.d);
  }
}

// The weak rule (docs/blocking-rule.md): an edge contact gives its arc only where `confirm` says so (all
// of them when it is empty); a face patch of the same pair and cluster makes it hard; with the rule wired,
// weak normals stay out of the arrangement of candidate directions.
TEST(NdbgWeakRule, WeakArcsOnlyWhereConfirmed) {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  int lo = p.add("post", box_mesh({0, 0, 0}, {1, 1, 1}));
  int hi = p.add("beam", box_mesh({-1, -1, 1}, {2, 2, 2}));
  p.touch(hi, lo, Vec3::UnitZ());                       // the beam rests on the post: face, hard
  ContactPair& pr = p.c.pairs[0];
  Vec3 chamfer = Vec3(-0.968, 0, -0.252).normalized();  // an edge contact of a tessellated chamfer
  pr.patches.push_back({pr.a == hi ? chamfer : Vec3(-chamfer), {}, 0.0, "edge"});
  Problem pr0 = make_problem(p.a, p.c);
  ASSERT_EQ(pr0.constraints.size(), 2u);
  EXPECT_FALSE(pr0.constraints[0].weak);
  EXPECT_TRUE(pr0.constraints[1].weak);
  auto arcs = [&](const Problem& q, const Vec3& d, const ConfirmBlock& confirm) {
    std::vector<std::pair<int, int>> out;
    Digraph g = infinitesimal_dbg(q, d, confirm);
    for (int a = 0; a < q.size(); ++a)
      for (int b : g[a]) out.push_back({a, b});
    return out;
  };
  using Arcs = std::vector<std::pair<int, int>>;
  ConfirmBlock never = [](int, int, const Vec3&) { return false; };
  ConfirmBlock always = [](int, int, const Vec3&) { return true; };
  // Along +Z the face gives post -> beam (the post cannot rise into the beam); the chamfer's edge
  // contact would give beam -> post.
  EXPECT_EQ(arcs(pr0, Vec3::UnitZ(), {}), (Arcs{{lo, hi}, {hi, lo}})) << "weak = hard when not wired";
  EXPECT_EQ(arcs(pr0, Vec3::UnitZ(), never), (Arcs{{lo, hi}})) << "unconfirmed weak arc dropped";
  EXPECT_EQ(arcs(pr0, Vec3::UnitZ(), always), (Arcs{{lo, hi}, {hi, lo}}));
  EXPECT_EQ(arcs(pr0, -Vec3::UnitZ(), never), (Arcs{{hi, lo}})) << "the hard face still blocks";
  // confirm is asked about the part that would move: (beam, post, +Z) for the arc beam -> post.
  std::vector<std::tuple<int, int, Vec3>> asked;
  ConfirmBlock log = [&](int a, int b, const Vec3& d) { asked.emplace_back(a, b, d); return false; };
  arcs(pr0, Vec3::UnitZ(), log);
  ASSERT_EQ(asked.size(), 1u);
  EXPECT_EQ(std::get<0>(asked[0]), hi);
  EXPECT_EQ(std::get<1>(asked[0]), lo);
  // A face patch in the edge's cluster makes the constraint hard.
  Product q = p;
  q.c.pairs[0].patches.push_back({q.c.pairs[0].patches[1].normal, {}, 1.0, "face"});
  Problem pr1 = make_problem(q.a, q.c);
  ASSERT_EQ(pr1.constraints.size(), 2u);
  EXPECT_FALSE(pr1.constraints[1].weak);
  EXPECT_EQ(arcs(pr1, Vec3::UnitZ(), never), (Arcs{{lo, hi}, {hi, lo}}));
  // The arrangement: the weak normal spans it only while weak counts as hard. Its great circle and the
  // face's cross at +-Y: four cells around +Y with both circles, two with the face's alone. The chamfer's
  // normal itself is no candidate either way: pulling along it runs into the face (c . z < 0).
  auto has = [&](const std::vector<Vec3>& dirs, const Vec3& v) {
    for (const auto& d : dirs)
      if ((d - v).norm() < 1e-6) return true;
    return false;
  };
  std::vector<int> all = {0, 1};
  EXPECT_EQ(cell_directions(pr0, all, Vec3::UnitY()).size(), 4u);
  EXPECT_FALSE(has(candidate_directions(pr0, all), chamfer));
  ExtendedCheck check;
  use_weak_rule(pr0, check, never);
  EXPECT_TRUE(pr0.weak_confirmed);
  EXPECT_EQ(cell_directions(pr0, all, Vec3::UnitY()).size(), 2u);
  EXPECT_FALSE(has(candidate_directions(pr0, all), chamfer));
  EXPECT_TRUE(has(candidate_directions(pr0, all), Vec3::UnitZ()));
  // single_step_partitions honours check.confirm: the beam lifts off along +Z.
  bool up = false;
  for (const auto& part : single_step_partitions(pr0, check))
    if (part.moving == std::vector<int>{hi} && (part.d - Vec3::UnitZ()).norm() < 1e-9) up = true;
  EXPECT_TRUE(up);
  ExtendedCheck hard;
  bool up_hard = false;
  for (const auto& part : single_step_partitions(pr1, hard))
    if (part.moving == std::vector<int>{hi} && (part.d - Vec3::UnitZ()).norm() < 1e-9) up_hard = true;
  EXPECT_FALSE(up_hard);
}

TEST(NdbgCandidateDirections, VerticesLoneCircleAndNoContacts) {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("a", box_mesh({0, 0, 0}, {1, 1, 1}));
  p.add("b", box_mesh({1, 0, 0}, {2, 1, 1}));
  p.add("c", box_mesh({0, 0, 1}, {1, 1, 2}));
  // Normal clusters: tessellation-like noise around +Z clusters into one.
  p.touch(2, 0, Vec3::UnitZ());
  p.touch(2, 0, Vec3(1e-4, 0, 1).normalized());
  p.touch(0, 1, -Vec3::UnitX());
  Problem pr = make_problem(p.a, p.c);
  EXPECT_EQ(pr.normals.size(), 2u);
  std::vector<int> all(pr.constraints.size());
  for (std::size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
  auto dirs = candidate_directions(pr, all);
  auto has = [&](const Vec3& d) {
    for (const auto& e : dirs)
      if (parallel(e, d)) return true;
    return false;
  };
  EXPECT_TRUE(has(Vec3::UnitY()));     // Z x X
  EXPECT_TRUE(has(-Vec3::UnitY()));
  EXPECT_TRUE(has(Vec3::UnitZ()));
  // A lone great circle: only +Z normals.
  std::vector<int> only_z;
  for (std::size_t k = 0; k < pr.constraints.size(); ++k)
    if (std::fabs(pr.constraints[k].n.z()) > 0.9) only_z.push_back(static_cast<int>(k));
  auto lone = candidate_directions(pr, only_z);
  int on_circle = 0;
  for (const auto& d : lone)
    if (std::fabs(d.z()) < 1e-9) ++on_circle;
  EXPECT_GE(on_circle, 4);
  // No contacts: the principal axes, both signs.
  auto none = candidate_directions(pr, {});
  EXPECT_EQ(none.size(), 6u);
  // Cells around the vertex +Y (circles of Z and X through it): four sectors, none on a circle.
  auto cells = cell_directions(pr, all, Vec3::UnitY());
  EXPECT_EQ(cells.size(), 4u);
  for (const auto& e : cells) {
    EXPECT_GT(std::fabs(e.z()), 0.1);
    EXPECT_GT(std::fabs(e.x()), 0.1);
  }
}

// ================================================================== the sweep
TEST(NdbgSweep, BoxesTouchingSlidingAndAhead) {
  double tol = 0.01;
  Mesh lower = box_mesh({0, 0, 0}, {10, 10, 1});
  Mesh upper = box_mesh({2, 2, 1}, {8, 8, 3});
  Mesh side = box_mesh({10, 0, 0}, {12, 10, 1});
  Mesh far_plate = box_mesh({-50, -50, 20}, {50, 50, 20.05});   // thin, far ahead: no tunnelling
  struct Case {
    const char* label;
    const Mesh* a;
    const Mesh* b;
    Vec3 d;
    bool hit;
  };
  std::vector<Case> cases = {
      {"resting part down into its support", &upper, &lower, -Vec3::UnitZ(), true},
      {"resting part up", &upper, &lower, Vec3::UnitZ(), false},
      {"sliding sideways on the face", &upper, &lower, Vec3::UnitX(), false},
      {"support up into the resting part", &lower, &upper, Vec3::UnitZ(), true},
      {"side neighbour: away", &side, &lower, Vec3::UnitX(), false},
      {"side neighbour: into", &side, &lower, -Vec3::UnitX(), true},
      {"side neighbour: sliding along the shared face", &side, &lower, Vec3::UnitY(), false},
      {"thin plate far ahead", &upper, &far_plate, Vec3::UnitZ(), true},
      {"thin plate far ahead, slanted", &upper, &far_plate, Vec3(1, 1, 1).normalized(), true},
      {"thin plate behind", &upper, &far_plate, -Vec3::UnitZ(), false},
  };
  for (const auto& c : cases) EXPECT_EQ(sweep_translation(*c.a, *c.b, c.d, tol).hit, c.hit) << c.label;
  SweepHit h = sweep_translation(upper, far_plate, Vec3::UnitZ(), tol, true);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.distance, 17.0, 1e-6);   // from z 3 to z 20
  EXPECT_NEAR(h.at.z(), 20.0, 1e-6);
}

TEST(NdbgSweep, FacetedPegInFacetedHole) {
  // A 24-gon peg in a 32-gon hole of the same circumradius: the peg pokes out of the hole polygon by at most
  // the sagitta 5 (1 - cos(pi/32)) = 0.024 < tol: tessellation slivers, not a collision.
  double tol = 0.05;
  Mesh block = holed_block({-10, -10, 0}, {10, 10, 10}, 5, 32);
  Mesh peg = prism(5, 24, 0, 20, 0.1);
  EXPECT_FALSE(sweep_translation(peg, block, Vec3::UnitZ(), tol).hit);
  EXPECT_FALSE(sweep_translation(peg, block, -Vec3::UnitZ(), tol).hit);
  EXPECT_TRUE(sweep_translation(peg, block, Vec3::UnitX(), tol).hit);
  EXPECT_TRUE(sweep_translation(peg, block, Vec3(0.05, 0, 1).normalized(), tol).hit);   // a slant catches the rim
  // With a tolerance below the sagitta the slivers are still not a collision along the axis (issue 10: a
  // line-to-line fit comes apart whatever tol; the motion takes the overlapping surfaces apart), while
  // radial motion and the slant still hit.
  EXPECT_FALSE(sweep_translation(peg, block, Vec3::UnitZ(), 0.005).hit);
  // Along -Z at a tolerance below the sagitta the search's sweep is not asserted: this block is a triangle
  // soup, and the replay refuses a fit crossing by more than the tolerance anyway (docs/blocking-rule.md).
  EXPECT_TRUE(sweep_translation(peg, block, Vec3::UnitX(), 0.005).hit);
  EXPECT_TRUE(sweep_translation(peg, block, Vec3(0.05, 0, 1).normalized(), 0.005).hit);
  std::vector<Mesh> both = {block, peg};
  SweepIndex ix(both, tol);
  EXPECT_EQ(ix.hits(1, Vec3::UnitZ()), std::vector<int>{});
  EXPECT_EQ(ix.hits(1, Vec3::UnitY()), std::vector<int>{0});
  EXPECT_EQ(ix.hits(0, -Vec3::UnitY()), std::vector<int>{1});   // i hits j along d == j hits i along -d
}

// hits_many: the same answers as hits() one by one, query for query, on two threads, with a cache too
// small to hold every projection (evictions while the batch holds its own), exact and faceted parts.
TEST(NdbgSweep, HitsManyAnswersAsHitsDoes) {
  double tol = 0.05;
  std::vector<Mesh> parts = {holed_block({-10, -10, 0}, {10, 10, 10}, 5, 32), prism(5, 24, 0, 20, 0.1),
                             prism(3, 8, 10.5, 14, 0), holed_block({-10, -10, 20.5}, {10, 10, 25}, 4, 40),
                             prism(2, 6, -5, 30, 0.2)};
  std::vector<std::pair<int, Vec3>> queries;
  const Vec3 dirs[] = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ(), Vec3(1, 1, 2)};
  for (int i = 0; i < static_cast<int>(parts.size()); ++i)
    for (const Vec3& d : dirs) queries.push_back({i, d});
  SweepIndex one(parts, tol), many(parts, tol, 4096);
  auto batch = many.hits_many(queries, 2);
  ASSERT_EQ(batch.size(), queries.size());
  int hit = 0;
  for (std::size_t q = 0; q < queries.size(); ++q) {
    EXPECT_EQ(batch[q], one.hits(queries[q].first, queries[q].second)) << "query " << q;
    hit += !batch[q].empty();
  }
  EXPECT_GT(hit, 5);   // the scene has hits and frees
  EXPECT_EQ(many.pair_sweeps(), one.pair_sweeps());
  EXPECT_EQ(many.hits(1, Vec3::UnitY()), std::vector<int>{0});   // the index answers on afterwards
}

// ================================================================== the partition search
TEST(NdbgPlan, StackTopDown) {
  Product p = stack3();
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  for (const char* strategy : {"linear", "balanced"}) {
    Plan plan = plan_assembly(pr, Hooks{}, g.check, quiet(strategy));
    ASSERT_EQ(plan.status, "complete") << strategy;
    ASSERT_EQ(plan.steps.size(), 2u) << strategy;
    for (const auto& s : plan.steps) EXPECT_TRUE(parallel(s.insert_direction, -Vec3::UnitZ())) << strategy;
    if (std::string(strategy) == "linear") {
      EXPECT_EQ(plan.steps[0].moving, std::vector<std::string>{"middle"});
      EXPECT_EQ(plan.steps[0].base, std::vector<std::string>{"bottom"});
      EXPECT_EQ(plan.steps[1].moving, std::vector<std::string>{"top"});
    }
    EXPECT_EQ(plan.tree.parts.size(), 3u);
    EXPECT_GT(plan.directions_evaluated, 0);
    EXPECT_GT(plan.sweeps, 0);
  }
}

TEST(NdbgPlan, InterlockNeedsATwoPartStep) {
  // base 0; a (1) and b (2) rest on it side by side and hook into each other: neither leaves alone.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("base", box_mesh({0, 0, 0}, {4, 2, 1}));
  p.add("a", box_mesh({0, 0, 1}, {2, 2, 2}));
  p.add("b", box_mesh({2, 0, 1}, {4, 2, 2}));
  p.touch(1, 0, Vec3::UnitZ());
  p.touch(2, 0, Vec3::UnitZ());
  p.touch(2, 1, Vec3::UnitX());
  Problem pr = make_problem(p.a, p.c);
  // a and b hook into each other: a hits b unless it moves along -X (away from b), and conversely; walls
  // of the base stop a along -X and b along +X.
  ExtendedCheck x;
  x.hits = [](int i, const Vec3& d) {
    if (i == 1) return d.dot(-Vec3::UnitX()) < 0.999 ? std::vector<int>{2} : std::vector<int>{0};
    if (i == 2) return d.dot(Vec3::UnitX()) < 0.999 ? std::vector<int>{1} : std::vector<int>{0};
    if (i == 0) {
      if (d.dot(Vec3::UnitX()) > 0.999) return std::vector<int>{1};
      if (d.dot(-Vec3::UnitX()) > 0.999) return std::vector<int>{2};
    }
    return std::vector<int>{};
  };
  Plan plan = plan_assembly(pr, Hooks{}, x, quiet());
  ASSERT_EQ(plan.status, "complete");
  ASSERT_EQ(plan.steps.size(), 2u);
  EXPECT_EQ(plan.steps[1].moving, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(plan.steps[1].base, std::vector<std::string>{"base"});
  // linear_only alone still allows moving the base away from the pair (the same partition); with the base
  // part fixed it is infeasible, and the locked reason says that a and b hit each other.
  Hooks h;
  h.linear_only = true;
  Plan moved = plan_assembly(pr, h, x, quiet());
  ASSERT_EQ(moved.status, "complete");
  EXPECT_EQ(moved.steps[1].moving, std::vector<std::string>{"base"});
  h.base_part = 0;
  Plan lin = plan_assembly(pr, h, x, quiet());
  EXPECT_EQ(lin.status, "infeasible");
  ASSERT_FALSE(lin.locked.empty());
  EXPECT_NE(lin.locked[0].reason.find("hits"), std::string::npos) << lin.locked[0].reason;
}

TEST(NdbgPlan, EnclosedIsInfeasibleWithTheGroupNamed) {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  Mesh box = box_mesh({0, 0, 0}, {50, 50, 50});
  append(box, box_mesh({10, 10, 10}, {40, 40, 40}), true);
  p.add("box", box);
  p.add("content", box_mesh({10, 10, 10}, {30, 30, 30}));
  p.touch(1, 0, Vec3::UnitZ());
  p.touch(1, 0, Vec3::UnitX());
  p.touch(1, 0, Vec3::UnitY());
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Plan plan = plan_assembly(pr, Hooks{}, g.check, quiet());
  EXPECT_EQ(plan.status, "infeasible");
  ASSERT_EQ(plan.locked.size(), 1u);
  EXPECT_EQ(plan.locked[0].parts, (std::vector<std::string>{"box", "content"}));
  const std::string& r = plan.locked[0].reason;
  EXPECT_NE(r.find("content can start to move along"), std::string::npos) << r;
  EXPECT_NE(r.find("hits box after"), std::string::npos) << r;
  EXPECT_NE(r.find("box can start to move"), std::string::npos) << r;
}

TEST(NdbgPlan, HeldByContactsIsToldApart) {
  // a wedged in a slot on every side: no direction frees it infinitesimally.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("frame", box_mesh({0, 0, 0}, {1, 1, 1}));
  p.add("a", box_mesh({2, 0, 0}, {3, 1, 1}));
  for (const Vec3& n : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3::UnitZ()), Vec3(-Vec3::UnitX()),
                        Vec3(-Vec3::UnitY()), Vec3(-Vec3::UnitZ())})
    p.touch(1, 0, n);
  Problem pr = make_problem(p.a, p.c);
  Plan plan = plan_assembly(pr, Hooks{}, relation({}), quiet());
  EXPECT_EQ(plan.status, "infeasible");
  ASSERT_EQ(plan.locked.size(), 1u);
  EXPECT_NE(plan.locked[0].reason.find("a is held by its contacts"), std::string::npos) << plan.locked[0].reason;
  EXPECT_NE(plan.locked[0].reason.find("along +X by frame"), std::string::npos) << plan.locked[0].reason;
}

TEST(NdbgPlan, JoinedUnitsAreOneRigidUnit) {
  Product p = stack3();
  Interference in;
  in.a = 1;
  in.b = 2;
  in.a_name = "middle";
  in.b_name = "top";
  in.depth = 0.5;
  p.c.interferences.push_back(in);
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  EXPECT_EQ(pr.unit[2], 1);
  Plan plan = plan_assembly(pr, Hooks{}, g.check, quiet());
  ASSERT_EQ(plan.status, "complete");
  ASSERT_EQ(plan.steps.size(), 1u);
  EXPECT_EQ(plan.steps[0].moving, (std::vector<std::string>{"middle", "top"}));
  ASSERT_EQ(plan.locked.size(), 1u);
  EXPECT_NE(plan.locked[0].reason.find("joined"), std::string::npos);
  EXPECT_NE(plan.locked[0].reason.find("middle and top interfere"), std::string::npos);
}

// ------------------------------------------------------------------ every field of Hooks
// Three blocks side by side on a plate; each block rests on the plate (normal +Z), neighbours touch along X.
Product row() {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("plate", box_mesh({0, 0, 0}, {30, 10, 1}));
  p.add("p1", box_mesh({0, 0, 1}, {10, 10, 2}));
  p.add("p2", box_mesh({10, 0, 1}, {20, 10, 2}));
  p.add("p3", box_mesh({20, 0, 1}, {30, 10, 2}));
  for (int k = 1; k <= 3; ++k) p.touch(k, 0, Vec3::UnitZ());
  p.touch(2, 1, Vec3::UnitX());
  p.touch(3, 2, Vec3::UnitX());
  return p;
}

TEST(NdbgHooks, BasePartStaysInTheBase) {
  Product p = row();
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  for (int base : {0, 1, 2, 3}) {
    Hooks h;
    h.base_part = base;
    Plan plan = plan_assembly(pr, h, g.check, quiet());
    ASSERT_EQ(plan.status, "complete") << base;
    for (const auto& s : plan.steps) {
      EXPECT_EQ(std::count(s.moving.begin(), s.moving.end(), p.a.parts[base].name), 0) << base;
    }
    // The first step's base is the base part itself.
    EXPECT_EQ(plan.steps.front().base, std::vector<std::string>{p.a.parts[base].name}) << base;
  }
}

TEST(NdbgHooks, PrecedenceOrdersTheSteps) {
  Product p = row();
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  for (auto [a, b] : std::vector<std::pair<int, int>>{{3, 1}, {1, 3}, {2, 1}}) {
    Hooks h;
    h.precedence = {{a, b}};
    Plan plan = plan_assembly(pr, h, g.check, quiet());
    ASSERT_EQ(plan.status, "complete");
    int sa = step_of(plan, p.a.parts[a].name), sb = step_of(plan, p.a.parts[b].name);
    EXPECT_LT(sa, sb) << a << " before " << b;
  }
  // A precedence that no geometry allows: the plate (which everything rests on) after p1.
  Hooks h;
  h.precedence = {{1, 0}};
  h.base_part = 0;
  Plan plan = plan_assembly(pr, h, g.check, quiet());
  EXPECT_EQ(plan.status, "infeasible");
}

TEST(NdbgHooks, AllowedDirectionsOnly) {
  Product p = row();
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Hooks h;
  h.allowed_insertion = [](const Vec3& d) { return d.normalized().dot(Vec3(0, 1, 0)) > 0.999; };   // along +Y only
  Plan plan = plan_assembly(pr, h, g.check, quiet());
  ASSERT_EQ(plan.status, "complete");
  for (const auto& s : plan.steps) EXPECT_TRUE(parallel(s.insert_direction, Vec3::UnitY()));
  // From below only, with the plate as the base: the blocks cannot come up through it.
  h.allowed_insertion = [](const Vec3& d) { return d.normalized().dot(Vec3(0, 0, 1)) > 0.999; };
  h.base_part = 0;
  EXPECT_EQ(plan_assembly(pr, h, g.check, quiet()).status, "infeasible");
  // Without the base part the plate itself can come up from below, and the blocks slide in along +Z.
  h.base_part = -1;
  Plan up = plan_assembly(pr, h, g.check, quiet());
  EXPECT_EQ(up.status, "complete");
  for (const auto& s : up.steps) EXPECT_TRUE(parallel(s.insert_direction, Vec3::UnitZ()));
}

TEST(NdbgHooks, BindingsKeepPartsTogether) {
  Product p = row();
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Hooks h;
  h.bindings = [](const PartSet& S) {
    std::vector<Binding> out;
    PartSet r = {2, 3};
    if (S.size() > 2 && std::includes(S.begin(), S.end(), r.begin(), r.end())) out.push_back({r, "required pair"});
    return out;
  };
  h.required = {{"pair", {2, 3}}};
  Plan plan = plan_assembly(pr, h, g.check, quiet());
  ASSERT_EQ(plan.status, "complete");
  bool together = false;
  for (const auto& s : plan.steps)
    if (s.moving == std::vector<std::string>{"p2", "p3"} || s.base == std::vector<std::string>{"p2", "p3"}) together = true;
  EXPECT_TRUE(together);
  // The required subassembly is a labelled node of the tree.
  std::function<bool(const TreeNode&)> labelled = [&](const TreeNode& n) {
    if (n.label == "pair" && n.parts == std::vector<std::string>{"p2", "p3"}) return true;
    for (const auto& c : n.children)
      if (labelled(c)) return true;
    return false;
  };
  EXPECT_TRUE(labelled(plan.tree));
  // A binding that can never be split further makes the product infeasible with its reason.
  Hooks hb;
  hb.bindings = [](const PartSet& S) { return std::vector<Binding>{{S, "everything bound"}}; };
  Plan bound = plan_assembly(pr, hb, g.check, quiet());
  EXPECT_EQ(bound.status, "infeasible");
  ASSERT_FALSE(bound.locked.empty());
  EXPECT_NE(bound.locked[0].reason.find("everything bound"), std::string::npos);
}

TEST(NdbgHooks, LinearOnlyAndToolUses) {
  Product p = row();
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Hooks h;
  h.linear_only = true;
  h.tool_uses = {{"gripper", {1, 2}}};
  Plan plan = plan_assembly(pr, h, g.check, quiet("balanced"));
  ASSERT_EQ(plan.status, "complete");
  for (const auto& s : plan.steps) EXPECT_EQ(s.moving.size(), 1u);
  int uses = 0;
  for (const auto& s : plan.steps)
    if (std::find(s.tools.begin(), s.tools.end(), "gripper") != s.tools.end()) {
      ++uses;
      std::set<std::string> joined(s.moving.begin(), s.moving.end());
      joined.insert(s.base.begin(), s.base.end());
      EXPECT_TRUE(joined.count("p1") && joined.count("p2"));
    }
  EXPECT_EQ(uses, 1);
}

TEST(NdbgHooks, FastenersComeRightAfterTheirPartsMeet) {
  // plate, cover on it, screw through both, and a block on the side.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("plate", box_mesh({0, 0, 0}, {20, 10, 2}));
  p.add("cover", box_mesh({0, 0, 2}, {10, 10, 4}));
  p.add("screw", box_mesh({4, 4, 4}, {6, 6, 6}));   // stands on the cover (a stand-in for a screw)
  p.add("side", box_mesh({10, 0, 2}, {20, 10, 4}));
  p.touch(1, 0, Vec3::UnitZ());
  p.touch(2, 1, Vec3::UnitZ());
  p.touch(3, 0, Vec3::UnitZ());
  p.touch(3, 1, Vec3::UnitX());
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Hooks h;
  h.fasteners = {{2, {0, 1}, {}}};
  int calls = 0;
  h.place_fastener = [&](int k, const PartSet& S) {
    ++calls;
    EXPECT_EQ(k, 0);
    FastenerPlacement pl;
    pl.ok = std::find(S.begin(), S.end(), 3) == S.end();   // the tool cannot reach once "side" is in
    pl.insert_direction = -Vec3::UnitZ();
    pl.tools = {"hex-key-3"};
    if (!pl.ok) pl.why_not = "side obstructs the hex key";
    return pl;
  };
  Plan plan = plan_assembly(pr, h, g.check, quiet());
  ASSERT_EQ(plan.status, "complete");
  EXPECT_GT(calls, 0);
  int meet = 0, fast = 0, side = step_of(plan, "side");
  for (const auto& s : plan.steps) {
    std::set<std::string> all(s.moving.begin(), s.moving.end());
    all.insert(s.base.begin(), s.base.end());
    if (!meet && all.count("plate") && all.count("cover")) meet = s.index;
    if (s.fastener == "screw") {
      fast = s.index;
      EXPECT_EQ(s.moving, std::vector<std::string>{"screw"});
      EXPECT_EQ(s.tools, std::vector<std::string>{"hex-key-3"});
      EXPECT_TRUE(parallel(s.insert_direction, -Vec3::UnitZ()));
    }
  }
  ASSERT_GT(meet, 0);
  EXPECT_EQ(fast, meet + 1);
  EXPECT_LT(fast, side);   // tool access forced the screw in before the side block
  // A fastener that can never be placed: infeasible, named.
  h.place_fastener = [](int, const PartSet&) {
    FastenerPlacement pl;
    pl.why_not = "no tool reaches it";
    return pl;
  };
  Plan bad = plan_assembly(pr, h, g.check, quiet());
  EXPECT_EQ(bad.status, "infeasible");
  bool named = false;
  for (const auto& l : bad.locked)
    if (l.reason.find("screw") != std::string::npos && l.reason.find("no tool reaches it") != std::string::npos) named = true;
  EXPECT_TRUE(named);
  // Without a placement hook: the fastener goes in along a free direction (down onto the cover).
  h.place_fastener = nullptr;
  Plan dflt = plan_assembly(pr, h, g.check, quiet());
  ASSERT_EQ(dflt.status, "complete");
  for (const auto& s : dflt.steps) {
    if (s.fastener == "screw") {
      EXPECT_TRUE(parallel(s.insert_direction, -Vec3::UnitZ()));
    }
  }
}

TEST(NdbgHooks, ConnectedSubassemblies) {
  // Two stacks that do not touch: the product is disconnected (reported); every subassembly connected.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("a1", box_mesh({0, 0, 0}, {1, 1, 1}));
  p.add("a2", box_mesh({0, 0, 1}, {1, 1, 2}));
  p.add("b1", box_mesh({5, 0, 0}, {6, 1, 1}));
  p.add("b2", box_mesh({5, 0, 1}, {6, 1, 2}));
  p.touch(1, 0, Vec3::UnitZ());
  p.touch(3, 2, Vec3::UnitZ());
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Plan plan = plan_assembly(pr, Hooks{}, g.check, quiet());
  ASSERT_EQ(plan.status, "complete");
  EXPECT_FALSE(plan.warnings.empty());
  auto touching = [&](const std::vector<std::string>& s) {   // connected through contacts
    std::set<std::string> in(s.begin(), s.end());
    if (in.size() <= 1) return true;
    return (in.count("a1") || in.count("a2")) != (in.count("b1") || in.count("b2")) || in.size() == 4;
  };
  for (const auto& s : plan.steps) {
    EXPECT_TRUE(touching(s.moving));
    EXPECT_TRUE(touching(s.base));
  }
}

// ================================================================== verify
TEST(NdbgVerify, CleanPlanAndViolations) {
  Product p = stack3();
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Plan plan = plan_assembly(pr, Hooks{}, g.check, quiet());
  std::vector<std::string> names = {"bottom", "middle", "top"};
  PairSweep sweep = [&](int i, int j, const Vec3& d, double& dist, Vec3& at) {
    SweepHit h = sweep_translation(p.meshes[i], p.meshes[j], d, 0.01, true);
    dist = h.distance;
    at = h.at;
    return h.hit;
  };
  VerifyReport ok = verify_plan(plan, names, sweep);
  EXPECT_TRUE(ok.violations.empty()) << ok.violations.front();
  EXPECT_EQ(ok.steps_checked, 2);
  // Tampered: the top block inserted from below.
  Plan bad = plan;
  bad.steps[1].insert_direction = Vec3::UnitZ();
  VerifyReport r = verify_plan(bad, names, sweep);
  ASSERT_EQ(r.violations.size(), 2u);   // every violation: it hits the middle block and the bottom one
  EXPECT_NE(r.violations[0].find("step 2: top, removed along -Z"), std::string::npos) << r.violations[0];
  EXPECT_NE(r.violations[0].find("hits bottom after 2 mm"), std::string::npos) << r.violations[0];
  EXPECT_NE(r.violations[1].find("hits middle after 0 mm at"), std::string::npos) << r.violations[1];
  // Tampered: steps out of order (the middle joins a subassembly that does not exist yet).
  Plan order = plan;
  std::swap(order.steps[0], order.steps[1]);
  EXPECT_FALSE(verify_plan(order, names, sweep).violations.empty());
}

// ================================================================== dense sampling reference
namespace {
// Fibonacci points on S^2.
std::vector<Vec3> sphere(int n) {
  std::vector<Vec3> out;
  double g = M_PI * (3 - std::sqrt(5.0));
  for (int k = 0; k < n; ++k) {
    double z = 1 - 2 * (k + 0.5) / n, r = std::sqrt(1 - z * z);
    out.push_back({r * std::cos(g * k), r * std::sin(g * k), z});
  }
  return out;
}

// Feasible one-step partitions found by sampling directions (infinitesimal DBG + extended check), each as
// the moving side without part 0. Partitions free only on a set of measure zero cannot be sampled.
std::set<PartSet> sampled_partitions(const Problem& pr, const ExtendedCheck& x, int samples) {
  int n = pr.size();
  unsigned full = (1u << n) - 1;
  std::set<unsigned> found;
  for (const Vec3& d : sphere(samples)) {
    Digraph g = infinitesimal_dbg(pr, d);
    std::vector<unsigned> out(n, 0);
    for (int a = 0; a < n; ++a)
      for (int b : g[a]) out[a] |= 1u << b;
    std::map<int, unsigned> hit;
    for (unsigned M = 1; M < full; ++M) {
      unsigned key = (M & 1) ? (full & ~M) : M;
      if (found.count(key)) continue;
      bool closed = true;
      for (int u = 0; u < n && closed; ++u)
        if ((M >> u & 1) && (out[u] & ~M)) closed = false;
      if (!closed) continue;
      bool ok = true;
      for (int u = 0; u < n && ok; ++u) {
        if (!(M >> u & 1)) continue;
        if (!hit.count(u)) {
          unsigned m = 0;
          for (int j : x.hits(u, d)) m |= 1u << j;
          hit[u] = m;
        }
        if (hit[u] & ~M) ok = false;
      }
      if (ok) found.insert(key);
    }
  }
  std::set<PartSet> out;
  for (unsigned key : found) {
    PartSet s;
    for (int u = 0; u < n; ++u)
      if (key >> u & 1) s.push_back(u);
    out.insert(s);
  }
  return out;
}

// Whether the partition (d, M) stays feasible on a ring of directions at the sampling spacing around d: if
// not, its free region is too thin for the samples to hit (measure zero up to the tolerances: a tight fit).
bool robust(const Problem& pr, const ExtendedCheck& x, const Partition& part, double spacing) {
  std::set<int> M(part.moving.begin(), part.moving.end());
  Vec3 t = std::fabs(part.d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Vec3 e1 = part.d.cross(t).normalized(), e2 = part.d.cross(e1);
  for (double r : {spacing, 2 * spacing})
    for (int k = 0; k < 32; ++k) {
      double a = 2 * M_PI * k / 32;
      Vec3 e = (std::cos(r) * part.d + std::sin(r) * (std::cos(a) * e1 + std::sin(a) * e2)).normalized();
      Digraph g = infinitesimal_dbg(pr, e);
      bool ok = true;
      for (int i : part.moving) {
        for (int j : g[i])
          if (!M.count(j)) ok = false;
        for (int j : x.hits(i, e))
          if (!M.count(j)) ok = false;
      }
      if (ok) return true;
    }
  return false;
}

void compare_with_sampling(const Problem& pr, const ExtendedCheck& x, int samples, const std::string& label) {
  auto vertex = single_step_partitions(pr, x);
  auto sampled = sampled_partitions(pr, x, samples);
  std::set<PartSet> by_vertex;
  for (const auto& part : vertex) by_vertex.insert(part.moving);
  // Everything sampling finds, the vertex method finds.
  for (const auto& s : sampled) EXPECT_TRUE(by_vertex.count(s)) << label << ": sampled partition missed";
  // What only the vertex method finds is free on a set of measure zero (sliding along tight fits).
  for (const auto& part : vertex)
    if (!sampled.count(part.moving)) {
      EXPECT_FALSE(robust(pr, x, part, std::sqrt(4 * M_PI / samples))) << label << ": partition not sampled";
    }
}
}  // namespace

TEST(NdbgReference, DenseSamplingAgreesOnHandMadeCases) {
  {
    Product p = stack3();
    Geometry g = geometry(p);
    compare_with_sampling(make_problem(p.a, p.c), g.check, 20000, "stack3");
  }
  {
    Product p = row();
    Geometry g = geometry(p);
    compare_with_sampling(make_problem(p.a, p.c), g.check, 20000, "row");
  }
  {
    // Pure relations with slanted normals: the M-regions are spherical polygons cut by oblique circles.
    Product p;
    p.a.tolerance = p.c.tolerance = 0.01;
    for (const char* n : {"a", "b", "c", "d"}) p.add(n, box_mesh({0, 0, 0}, {1, 1, 1}));
    p.touch(1, 0, Vec3(0, 0.3, 1));
    p.touch(1, 0, Vec3(0.5, -0.2, 1));
    p.touch(2, 1, Vec3(1, 0.1, 0.2));
    p.touch(3, 0, Vec3(-0.3, 1, 0.4));
    p.touch(3, 2, Vec3(0.2, 0.2, -1));
    Problem pr = make_problem(p.a, p.c);
    compare_with_sampling(pr, relation({}), 100000, "slanted relations");
  }
}

TEST(NdbgPlan, SlantedEscapeIsFoundInTheCells) {
  // `part` rests on the plate inside a ring of low walls, under a roof: straight up hits the roof, sideways
  // hits the walls, only a slant (up and sideways) gets out. Its contacts give a lone great circle (normal
  // +Z): the points of the circle are rejected, the cells around them hold the way out.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("plate", box_mesh({-10, -10, 0}, {12, 12, 1}));
  p.add("part", box_mesh({0, 0, 1}, {2, 2, 2}));
  p.add("roof", box_mesh({-0.5, -0.5, 5}, {2.5, 2.5, 6}));
  p.add("wall_px", box_mesh({3.5, -3, 1}, {4.5, 5, 2.5}));
  p.add("wall_nx", box_mesh({-2.5, -3, 1}, {-1.5, 5, 2.5}));
  p.add("wall_py", box_mesh({-1.5, 3.5, 1}, {3.5, 4.5, 2.5}));
  p.add("wall_ny", box_mesh({-1.5, -2.5, 1}, {3.5, -1.5, 2.5}));
  for (int k : {1, 3, 4, 5, 6}) p.touch(k, 0, Vec3::UnitZ());
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  bool slanted = false;
  for (const auto& part : single_step_partitions(pr, g.check))
    if (part.moving == PartSet{1}) {
      slanted = part.d.z() > 0.1 && std::hypot(part.d.x(), part.d.y()) > 0.1;
      EXPECT_TRUE(slanted) << direction_name(part.d);
    }
  EXPECT_TRUE(slanted);
  // The planner finds it too, when the rules keep the roof and walls in place until the part is in.
  Hooks h;
  h.base_part = 0;
  h.connected = false;
  h.linear_only = true;   // one part at a time: else {part, roof} may travel down together, also valid
  h.precedence = {{2, 1}, {3, 1}, {4, 1}, {5, 1}, {6, 1}};
  Plan plan = plan_assembly(pr, h, g.check, quiet());
  ASSERT_EQ(plan.status, "complete");
  for (const auto& s : plan.steps)
    if (s.moving == std::vector<std::string>{"part"}) {
      EXPECT_GT(std::hypot(s.insert_direction.x(), s.insert_direction.y()), 0.1) << direction_name(s.insert_direction);
    }
  compare_with_sampling(pr, g.check, 20000, "slanted escape");
}

// ================================================================== samples and the pen, end to end
namespace {
std::string bin(const std::string& exe) { return std::string(ASMPLAN_BIN) + "/" + exe; }

int sh(const std::string& cmd) {
  int r = std::system((cmd + " 2>/dev/null").c_str());
  return WIFEXITED(r) ? WEXITSTATUS(r) : -1;
}

// Imports and finds contacts for a product directory into a fresh temporary work directory.
std::string prepare(const std::string& product, const std::string& name) {
  std::string out = (fs::temp_directory_path() / ("asmplan-test-ndbg-" + name)).string();
  fs::remove_all(out);
  EXPECT_EQ(sh(bin("asmplan-import") + " " + product + " -o " + out + " -q"), 0) << product;
  EXPECT_EQ(sh(bin("asmplan-contacts") + " " + out + " -q"), 0) << product;
  return out;
}

bool have_tools() {
  return fs::exists(bin("asmplan-import")) && fs::exists(bin("asmplan-contacts")) && fs::exists(bin("asmplan-plan"));
}

struct Links {
  std::set<std::string> names;
  std::set<std::pair<std::string, std::string>> links;
};
Links read_links(const json& j) {
  Links l;
  for (const auto& n : j.at("nodes")) l.names.insert(n.at("name").get<std::string>());
  for (const auto& k : j.at("links")) l.links.insert({k.at("source").get<std::string>(), k.at("target").get<std::string>()});
  return l;
}
Links blocking(const std::string& work, const std::string& dir) {
  std::string file = work + "/blocking.json";
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + work + " -q --blocking " + dir + " > " + file), 0);
  return read_links(read_json_file(file));
}

// The extended check of a work directory, for the sampling reference.
struct WorkGeometry {
  Assembly a;
  ContactSet c;
  std::vector<Mesh> meshes;
  std::unique_ptr<SweepIndex> index;
  ExtendedCheck check;
};
std::unique_ptr<WorkGeometry> load(const std::string& work) {
  auto w = std::make_unique<WorkGeometry>();
  w->a = assembly_from_json(read_json_file(work + "/assembly.json"), "assembly.json");
  w->meshes = read_mesh_store(work + "/meshes.bin", w->a);
  w->c = contacts_from_json(read_json_file(work + "/contacts.json"), "contacts.json", w->a);
  w->index = std::make_unique<SweepIndex>(w->meshes, w->c.tolerance > 0 ? w->c.tolerance : w->a.tolerance);
  SweepIndex* ix = w->index.get();
  w->check.hits = [ix](int i, const Vec3& d) { return ix->hits(i, d); };
  return w;
}
}  // namespace

TEST(NdbgSamples, PlansOfTheSmallSamples) {
  if (!have_tools()) GTEST_SKIP() << "asmplan-import, asmplan-contacts or asmplan-plan not built";
  struct Case {
    const char* sample;
    int exit;
  };
  for (const Case& c : std::vector<Case>{{"stack", 0}, {"peg", 0}, {"interlock", 0}, {"enclosed", 3}, {"bolted", 0},
                                         {"bolted-covered", 0}, {"bolted-blocked", 3}, {"bracket", 0}}) {
    std::string w = prepare(std::string(ASMPLAN_SAMPLES) + "/" + c.sample, c.sample);
    EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q"), c.exit) << c.sample;
    Plan plan = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
    std::string s = c.sample;
    if (s == "stack") {
      ASSERT_EQ(plan.steps.size(), 3u);
      // A tampered plan (the top block inserted from below) fails --verify with exit 1.
      std::string tampered = w + "-tampered";
      fs::remove_all(tampered);
      fs::copy(w, tampered);
      json j = read_json_file(tampered + "/plan.json");
      j["steps"][2]["insert_direction"] = json::array({0, 0, 1});
      write_json_file(tampered + "/plan.json", j);
      EXPECT_EQ(sh(bin("asmplan-plan") + " " + tampered + " -q --verify > /dev/null"), 1);
      for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(plan.steps[k].moving, std::vector<std::string>{"block_" + std::to_string(k + 2)});
        EXPECT_TRUE(parallel(plan.steps[k].insert_direction, -Vec3::UnitZ()));
      }
    } else if (s == "peg") {
      ASSERT_EQ(plan.steps.size(), 1u);
      Vec3 removal = -plan.steps[0].insert_direction;
      if (plan.steps[0].moving == std::vector<std::string>{"block"}) removal = -removal;
      EXPECT_TRUE(parallel(removal, Vec3::UnitZ()));
      // The tight peg leaves only along its axis: its extended DBG links it to the block elsewhere.
      for (const char* d : {"1,0,0", "0,1,0", "0,0,-1", "0.1,0,1", "1,1,1"}) {
        Links l = blocking(w, d);
        EXPECT_TRUE(l.links.count({"peg", "block"})) << d;
      }
      EXPECT_FALSE(blocking(w, "0,0,1").links.count({"peg", "block"}));
      // The infinitesimal DBG from the contacts: along +X the walls block the peg both ways; along +Z
      // the block blocks nothing (the peg slides out), along -Z the floor does.
      auto inf = [&](const std::string& d) {
        std::string file = w + "/inf.json";
        EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --infinitesimal --blocking " + d + " > " + file), 0);
        return read_links(read_json_file(file)).links;
      };
      EXPECT_EQ(inf("1,0,0"), (std::set<std::pair<std::string, std::string>>{{"block", "peg"}, {"peg", "block"}}));
      EXPECT_EQ(inf("0,0,1"), (std::set<std::pair<std::string, std::string>>{{"block", "peg"}}));
      EXPECT_EQ(inf("0,0,-1"), (std::set<std::pair<std::string, std::string>>{{"peg", "block"}}));
      // Bad input: exit 2, nothing printed to stdout.
      EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --blocking 0,0,0 > /dev/null"), 2);
      EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --blocking up > /dev/null"), 2);
      EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + "/missing -q > /dev/null"), 2);
    } else if (s == "interlock") {
      ASSERT_EQ(plan.steps.size(), 2u);
      EXPECT_EQ(plan.steps[1].moving, (std::vector<std::string>{"inner_b", "inner_c"}));
      EXPECT_TRUE(parallel(plan.steps[1].insert_direction, -Vec3::UnitZ()));
      EXPECT_TRUE(std::fabs(plan.steps[0].insert_direction.y()) > 0.999);
    } else if (s == "bolted" || s == "bolted-covered" || s == "bracket") {
      // Each fastener's own step comes right after the step where its fastened parts first meet (or after
      // the fastener steps that directly follow it).
      for (const auto& st : plan.steps) {
        if (st.fastener.empty()) continue;
        EXPECT_EQ(st.moving, std::vector<std::string>{st.fastener});
        EXPECT_FALSE(st.tools.empty()) << st.fastener;
        const FastenerUse* use = nullptr;
        for (const auto& f : plan.fasteners)
          if (f.name == st.fastener) use = &f;
        ASSERT_NE(use, nullptr) << st.fastener;
        int meet = 0;
        for (const auto& t : plan.steps) {
          std::set<std::string> all(t.moving.begin(), t.moving.end());
          all.insert(t.base.begin(), t.base.end());
          bool has = true;
          for (const auto& q : use->fastens) has = has && all.count(q);
          if (has) {
            meet = t.index;
            break;
          }
        }
        ASSERT_GT(meet, 0) << st.fastener;
        EXPECT_LT(meet, st.index) << st.fastener;
        for (int k = meet + 1; k < st.index; ++k) EXPECT_FALSE(plan.steps[k - 1].fastener.empty()) << st.fastener;
      }
      if (s == "bolted-covered") {
        EXPECT_LT(step_of(plan, "screw_1"), step_of(plan, "lid"));
      }
    } else if (s == "enclosed") {
      // Translations prove it locked, and so does the path query: content is sealed in the closed void of
      // box (geom/cavity.h), so no budget is spent and the plan is infeasible, saying why.
      EXPECT_EQ(plan.status, "infeasible");
      EXPECT_TRUE(plan.limits.empty());
      ASSERT_FALSE(plan.locked.empty());
      EXPECT_EQ(plan.locked[0].parts, (std::vector<std::string>{"box", "content"}));
      EXPECT_NE(plan.locked[0].reason.find("content is sealed in a closed shell of box"), std::string::npos)
          << plan.locked[0].reason;
    }
    if (plan.status == "complete") {
      EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --verify > /dev/null"), 0) << c.sample;
    }
    // The arrangement-vertex method and dense sampling agree on the feasible one-step partitions.
    auto g = load(w);
    compare_with_sampling(make_problem(g->a, g->c), g->check, 4000, c.sample);
  }
}

TEST(NdbgSamples, PenExtendedDbgsEqualTheGroundTruth) {
  if (!have_tools()) GTEST_SKIP() << "asmplan-import, asmplan-contacts or asmplan-plan not built";
  std::string pen = std::string(ASMPLAN_TEST_DATA) + "/aplan-pen";
  std::string w = prepare(pen, "pen");
  for (const char* axis : {"X", "Y", "Z"}) {
    Links truth = read_links(read_json_file(pen + "/blocking/plus_" + axis + ".json"));
    std::string d = std::string(axis) == "X" ? "1,0,0" : std::string(axis) == "Y" ? "0,1,0" : "0,0,1";
    std::string nd = std::string(axis) == "X" ? "-1,0,0" : std::string(axis) == "Y" ? "0,-1,0" : "0,0,-1";
    Links plus = blocking(w, d), minus = blocking(w, nd);
    EXPECT_EQ(plus.names, truth.names) << axis;
    EXPECT_EQ(plus.links, truth.links) << "+" << axis;
    std::set<std::pair<std::string, std::string>> reversed;
    for (const auto& [a, b] : truth.links) reversed.insert({b, a});
    EXPECT_EQ(minus.links, reversed) << "-" << axis;
  }
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q"), 0);
  Plan plan = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
  EXPECT_EQ(plan.status, "complete");
  EXPECT_EQ(plan.steps.size(), 5u);
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --verify > /dev/null"), 0);
}

// extended_dbg (projections built once, pairs on 2 threads) gives exactly the arcs of the per-part
// hits(i, d) (bounded cache, one pair at a time), in the same order, along axes and slanted directions.
TEST(NdbgSweep, ExtendedDbgEqualsPerPartHits) {
  if (!have_tools()) GTEST_SKIP() << "asmplan-import, asmplan-contacts or asmplan-plan not built";
  std::vector<std::string> works = {prepare(std::string(ASMPLAN_TEST_DATA) + "/aplan-pen", "pen-dbg")};
  std::string gen = bin("asmplan-generate-product");
  if (fs::exists(gen)) {
    std::string product = (fs::temp_directory_path() / "asmplan-test-ndbg-gen-product").string();
    fs::remove_all(product);
    EXPECT_EQ(sh(gen + " " + product + " --parts 24 --triangles 20000"), 0);
    works.push_back(prepare(product, "gen-dbg"));
  }
  const std::vector<Vec3> dirs = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(),
                                  -Vec3::UnitZ(), Vec3(1, 1, 0), Vec3(0.3, -0.5, 0.8), Vec3(-1, 2, -3)};
  for (const auto& w : works) {
    auto g = load(w);
    SweepIndex fresh(g->meshes, g->index->tolerance());
    long arcs_seen = 0;
    for (const Vec3& d : dirs) {
      std::vector<std::pair<int, int>> expect;
      for (int i = 0; i < g->index->size(); ++i)
        for (int j : g->index->hits(i, d)) expect.emplace_back(i, j);
      long before = fresh.pair_sweeps();
      EXPECT_EQ(fresh.extended_dbg(d), expect) << w << " along " << d.transpose();
      EXPECT_GE(fresh.pair_sweeps() - before, static_cast<long>(expect.size()));
      arcs_seen += static_cast<long>(expect.size());
    }
    EXPECT_GT(arcs_seen, 0) << w;
  }
}

// The shared beam frame (tests/data/asap-beam, MIT): edge contacts of its chamfered, finely tessellated
// tenons must not hold beam_0 and beam_1 down. Four single-part steps along the axes, beam_0 and beam_1
// lifting off along +Z first (the last two assembly steps, inserted along -Z); the replay is clean; the
// infinitesimal DBG along +Z has no arc beam_0 -> beam_2.
TEST(NdbgWeakRule, SharedBeamPlansAlongAxes) {
  if (!have_tools()) GTEST_SKIP() << "asmplan-import, asmplan-contacts or asmplan-plan not built";
  std::string w = prepare(std::string(ASMPLAN_TEST_DATA) + "/asap-beam", "asap-beam");
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q"), 0);
  Plan plan = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
  EXPECT_EQ(plan.status, "complete");
  ASSERT_EQ(plan.steps.size(), 4u);
  for (const auto& st : plan.steps) {
    EXPECT_EQ(st.moving.size(), 1u);
    Vec3 d = st.insert_direction;
    EXPECT_NEAR(std::max({std::fabs(d.x()), std::fabs(d.y()), std::fabs(d.z())}), 1.0, 1e-9) << st.moving[0];
  }
  std::set<std::string> last = {plan.steps[2].moving[0], plan.steps[3].moving[0]};
  EXPECT_EQ(last, (std::set<std::string>{"beam_0", "beam_1"}));
  EXPECT_TRUE(parallel(plan.steps[2].insert_direction, -Vec3::UnitZ()));
  EXPECT_TRUE(parallel(plan.steps[3].insert_direction, -Vec3::UnitZ()));
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --verify > /dev/null"), 0);
  std::string file = w + "/inf.json";
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --infinitesimal --blocking 0,0,1 > " + file), 0);
  auto links = read_links(read_json_file(file)).links;
  EXPECT_FALSE(links.count({"beam_0", "beam_2"}));
  EXPECT_FALSE(links.count({"beam_1", "beam_3"}));
  EXPECT_TRUE(links.count({"beam_2", "beam_0"}));   // the post cannot rise into the beam resting on it
}

// The samples tessellated like CAD (samples/README.md): each plans complete with its hand-derived answer
// and replays clean.
TEST(NdbgWeakRule, CadSamplesPlanTheirAnswers) {
  if (!have_tools()) GTEST_SKIP() << "asmplan-import, asmplan-contacts or asmplan-plan not built";
  struct Case {
    const char* sample;
    const char* moving;   // the one part that moves in the one step
    Vec3 insert;
  };
  for (const Case& c : {Case{"tenon", "board", -Vec3::UnitZ()}, Case{"pin", "pin", -Vec3::UnitZ()},
                        Case{"lap", "beam_a", Vec3::UnitZ()}}) {
    std::string w = prepare(std::string(ASMPLAN_SAMPLES) + "/" + c.sample, c.sample);
    EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q"), 0) << c.sample;
    Plan plan = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
    EXPECT_EQ(plan.status, "complete") << c.sample;
    ASSERT_EQ(plan.steps.size(), 1u) << c.sample;
    EXPECT_EQ(plan.steps[0].moving, std::vector<std::string>{c.moving}) << c.sample;
    EXPECT_TRUE(parallel(plan.steps[0].insert_direction, c.insert)) << c.sample;
    EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --verify > /dev/null"), 0) << c.sample;
    ContactSet cs = contacts_from_json(read_json_file(w + "/contacts.json"), "contacts.json",
                                       assembly_from_json(read_json_file(w + "/assembly.json"), "assembly.json"));
    EXPECT_TRUE(cs.interferences.empty()) << c.sample;
  }
  // The pin with a tolerance below the hole's sagitta (0.024 mm): still contact, the search frees it along its
  // axis, and the replay before writing accepts it with the chord-error allowance (issue 21; docs/blocking-rule.md
  // section 3): the facets cross by the hole's chord error only. Complete, one step along -Z.
  std::string w = (fs::temp_directory_path() / "asmplan-test-ndbg-pin-tol").string();
  fs::remove_all(w);
  ASSERT_EQ(sh(bin("asmplan-import") + " " + std::string(ASMPLAN_SAMPLES) + "/pin -o " + w + " -q --tolerance 0.01"), 0);
  ASSERT_EQ(sh(bin("asmplan-contacts") + " " + w + " -q"), 0);
  Assembly a = assembly_from_json(read_json_file(w + "/assembly.json"), "assembly.json");
  EXPECT_TRUE(contacts_from_json(read_json_file(w + "/contacts.json"), "contacts.json", a).interferences.empty());
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q"), 0);
  Plan plan = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
  EXPECT_EQ(plan.status, "complete");
  ASSERT_EQ(plan.steps.size(), 1u);
  EXPECT_EQ(plan.steps[0].moving, std::vector<std::string>{"pin"});
  EXPECT_TRUE(parallel(plan.steps[0].insert_direction, -Vec3::UnitZ()));
  EXPECT_TRUE(plan.locked.empty());
  // The independent checker (bench/replay_check.cpp) sees the same: its movers offset by tol / 2 = 0.005 mm
  // still cross the hole's chords (a collision), and with its own chord allowance (--chord) the step is clean.
  if (fs::exists(bin("asmplan-replay-check"))) {
    EXPECT_EQ(sh(bin("asmplan-replay-check") + " " + w + " -q > /dev/null"), 1);
    EXPECT_EQ(sh(bin("asmplan-replay-check") + " " + w + " -q --chord > /dev/null"), 0);
  }
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --verify > /dev/null"), 0);
}

// ---- issue 24: a product turned by any angle about any axis plans as the aligned one does
namespace {
using Tri = std::array<Vec3, 3>;
std::vector<Tri> read_stl(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  char header[80];
  std::uint32_t n = 0;
  in.read(header, 80);
  in.read(reinterpret_cast<char*>(&n), 4);
  std::vector<Tri> out(n);
  for (auto& t : out) {
    float f[12];
    std::uint16_t attr;
    in.read(reinterpret_cast<char*>(f), sizeof f);
    in.read(reinterpret_cast<char*>(&attr), 2);
    for (int v = 0; v < 3; ++v) t[v] = Vec3(f[3 + 3 * v], f[4 + 3 * v], f[5 + 3 * v]);
  }
  EXPECT_TRUE(in.good()) << file;
  return out;
}
void write_stl(const std::string& file, const std::vector<Tri>& tris) {
  std::ofstream out(file, std::ios::binary);
  char header[80] = {};
  out.write(header, 80);
  std::uint32_t n = static_cast<std::uint32_t>(tris.size());
  out.write(reinterpret_cast<const char*>(&n), 4);
  for (const Tri& t : tris) {
    Vec3 nn = (t[1] - t[0]).cross(t[2] - t[0]).normalized();
    float f[12] = {float(nn.x()), float(nn.y()), float(nn.z())};
    for (int v = 0; v < 3; ++v)
      for (int i = 0; i < 3; ++i) f[3 + 3 * v + i] = static_cast<float>(t[v][i]);
    std::uint16_t attr = 0;
    out.write(reinterpret_cast<const char*>(f), sizeof f);
    out.write(reinterpret_cast<const char*>(&attr), 2);
  }
}
// A copy of sample `sample` as product `name`, each part file (or only the part file `only`) moved by
// x -> R (x - p) + p, R the turn by `deg` about `axis`.
std::string turned_copy(const std::string& sample, const std::string& name, double deg, const Vec3& axis, const Vec3& p,
                        const std::string& only = "") {
  std::string dir = (fs::temp_directory_path() / ("asmplan-test-ndbg-product-" + name)).string();
  fs::remove_all(dir);
  fs::copy(std::string(ASMPLAN_SAMPLES) + "/" + sample, dir);
  Eigen::AngleAxisd R(deg * M_PI / 180, axis.normalized());
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".stl" || (!only.empty() && e.path().filename() != only)) continue;
    std::vector<Tri> tris = read_stl(e.path().string());
    for (Tri& t : tris)
      for (Vec3& v : t) v = R * (v - p) + p;
    write_stl(e.path().string(), tris);
  }
  return dir;
}
}  // namespace

// The slot and bar (a quarter turn about the floor's normal, then out through the slot) and the L-shaped
// tunnel (two legs: +X 40 mm, then +Y) turned rigidly by 30, 17, 73 and 41 degrees about skew axes through
// points off the origin plan as the aligned products do, turned: one step of the same motion, its insertion
// direction and its turn turned alike, and `--verify` replays it clean. The bar alone skewed by 17 degrees
// in its cavity (no angle of the 15-degree ladder lines it up with the slot) leaves by the turn that does,
// 73 or 107 degrees: the angles come from the faces, not from a grid.
TEST(NdbgMotions, TurnedSamplesPlanAsTheAlignedOnes) {
  if (!have_tools()) GTEST_SKIP() << "asmplan-import, asmplan-contacts or asmplan-plan not built";
  struct Case {
    const char* sample;
    double deg;
    Vec3 axis, point;
    const char* motion;
    Vec3 insert;    // the aligned product's insertion direction
    double turn;    // the aligned product's turn (degrees)
  };
  const Vec3 Z = Vec3::UnitZ(), X = Vec3::UnitX();
  for (const Case& c : {Case{"slot-bar", 0, Z, Vec3::Zero(), "rotation", -Z, 90},
                        Case{"slot-bar", 30, {1, 2, 2}, {7, -4, 11}, "rotation", -Z, 90},
                        Case{"slot-bar", 17, {3, -1, 2}, {5, 2, -4}, "rotation", -Z, 90},
                        Case{"slot-bar", 73, {0.2, 1, 0.5}, {-3, 8, 1}, "rotation", -Z, 90},
                        Case{"l-slider", 0, Z, Vec3::Zero(), "path", -X, 0},
                        Case{"l-slider", 17, {3, -1, 2}, {5, 2, -4}, "path", -X, 0},
                        Case{"l-slider", 73, {0.2, 1, 0.5}, {-3, 8, 1}, "path", -X, 0},
                        Case{"l-slider", 41, {-1, 1, 3}, {2, 0, 9}, "path", -X, 0}}) {
    std::string name = std::string(c.sample) + "-" + std::to_string(static_cast<int>(c.deg));
    Eigen::AngleAxisd R(c.deg * M_PI / 180, c.axis.normalized());
    std::string w = prepare(turned_copy(c.sample, name, c.deg, c.axis, c.point), name);
    EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q"), 0) << name;
    Plan plan = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
    EXPECT_EQ(plan.status, "complete") << name;
    ASSERT_EQ(plan.steps.size(), 1u) << name;
    const Step& s = plan.steps[0];
    EXPECT_EQ(s.motion, c.motion) << name;
    EXPECT_GT(s.insert_direction.dot(R * c.insert), 1 - 1e-3) << name << ": " << direction_name(s.insert_direction);
    EXPECT_NEAR(path_turn(s.path) * 180 / M_PI, c.turn, 0.5) << name;
    EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --verify > /dev/null"), 0) << name;
  }
  // The bar skewed in its cavity: turned about the vertical through its centre (4, -3) by 17 degrees.
  std::string w = prepare(turned_copy("slot-bar", "slot-bar-skewed", 17, Z, {4, -3, 20}, "bar.stl"), "slot-bar-skewed");
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q"), 0);
  Plan plan = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
  ASSERT_EQ(plan.steps.size(), 1u);
  const Step& s = plan.steps[0];
  EXPECT_EQ(s.motion, "rotation");
  ASSERT_FALSE(s.path.empty());
  double turn = path_turn(s.path) * 180 / M_PI;
  EXPECT_TRUE(std::fabs(turn - 73) < 0.5 || std::fabs(turn - 107) < 0.5) << turn;
  Vec3 along = s.path.front().rotation * (Eigen::AngleAxisd(17 * M_PI / 180, Z) * Vec3::UnitY());
  EXPECT_GT(std::fabs(along.x()), std::cos(M_PI / 180)) << "the bar's length lies along the slot (X) when it leaves";
  EXPECT_TRUE(parallel(s.insert_direction, -Z)) << direction_name(s.insert_direction);
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --verify > /dev/null"), 0);
}

// ================================================================== budgets, time limit, status (issue 11)
namespace {

// Every part of the product is in some step (the invariant of "complete"), or in `locked`.
std::set<std::string> in_steps(const Plan& plan) {
  std::set<std::string> s;
  for (const auto& st : plan.steps) {
    s.insert(st.moving.begin(), st.moving.end());
    s.insert(st.base.begin(), st.base.end());
  }
  return s;
}

void expect_status_invariants(const Plan& plan, const Problem& pr, const std::string& label) {
  std::set<std::string> covered = in_steps(plan);
  for (const auto& l : plan.locked) covered.insert(l.parts.begin(), l.parts.end());
  if (plan.status == "complete" && pr.size() > 1) {
    for (const auto& n : pr.names) EXPECT_TRUE(in_steps(plan).count(n)) << label << ": " << n << " is in no step";
  }
  if (plan.status != "complete") {
    EXPECT_FALSE(plan.locked.empty()) << label;
    for (const auto& n : pr.names) EXPECT_TRUE(covered.count(n)) << label << ": " << n << " is nowhere";
  }
  if (plan.status == "partial") {
    EXPECT_FALSE(plan.limits.empty()) << label;
  }
}

bool has_limit(const Plan& plan, const std::string& search) {
  for (const auto& l : plan.limits)
    if (l.search == search) return true;
  return false;
}

// Two parts whose every motion is blocked further out: 1 rests on 0 (normal +Z), but each hits the other
// along every direction. An exhaustive search proves it locked.
Product resting_pair(Problem& pr) {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("bottom", box_mesh({0, 0, 0}, {2, 2, 1}));
  p.add("top", box_mesh({0, 0, 1}, {2, 2, 2}));
  p.touch(1, 0, Vec3::UnitZ());
  pr = make_problem(p.a, p.c);
  return p;
}

}  // namespace

TEST(NdbgBudget, DirectionBudgetMakesThePlanPartialAndSaysSo) {
  // a wedged in a slot on every side: the candidates are the 6 axes (the normals and their crossings), all
  // blocked. Exhaustively: infeasible; with a budget of 2 directions: partial, and `limits` says 2 of 6.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("frame", box_mesh({0, 0, 0}, {1, 1, 1}));
  p.add("a", box_mesh({2, 0, 0}, {3, 1, 1}));
  for (const Vec3& n : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3::UnitZ()), Vec3(-Vec3::UnitX()),
                        Vec3(-Vec3::UnitY()), Vec3(-Vec3::UnitZ())})
    p.touch(1, 0, n);
  Problem pr = make_problem(p.a, p.c);
  Plan full = plan_assembly(pr, Hooks{}, relation({}), quiet());
  EXPECT_EQ(full.status, "infeasible");
  EXPECT_TRUE(full.limits.empty());
  expect_status_invariants(full, pr, "exhaustive");
  PlanSettings s = quiet();
  s.max_directions = 2;
  Plan cut = plan_assembly(pr, Hooks{}, relation({}), s);
  EXPECT_EQ(cut.status, "partial");
  ASSERT_TRUE(has_limit(cut, "candidate directions"));
  EXPECT_NE(cut.limits[0].detail.find("built the DBGs of 2 of 6 candidate directions"), std::string::npos)
      << cut.limits[0].detail;
  ASSERT_EQ(cut.locked.size(), 1u);
  EXPECT_NE(cut.locked[0].reason.find("stopped at its budget of candidate directions (2)"), std::string::npos)
      << cut.locked[0].reason;
  expect_status_invariants(cut, pr, "2 directions");
}

TEST(NdbgBudget, ExtendedCheckBudget) {
  Problem pr;
  Product p = resting_pair(pr);
  ExtendedCheck x = relation({{0, {1}}, {1, {0}}});
  // Every candidate fails: the search runs through every direction and the cells around them (some 1000
  // checks) before it proves the pair locked; with the default of 400 checks it stops at its budget.
  PlanSettings unlimited = quiet();
  unlimited.max_checks = 1 << 20;
  Plan full = plan_assembly(pr, Hooks{}, x, unlimited);
  EXPECT_EQ(full.status, "infeasible");
  EXPECT_FALSE(has_limit(full, "extended checks"));
  EXPECT_EQ(plan_assembly(pr, Hooks{}, x, quiet()).status, "partial");
  PlanSettings s = quiet();
  s.max_checks = 1;
  Plan cut = plan_assembly(pr, Hooks{}, x, s);
  EXPECT_EQ(cut.status, "partial");
  ASSERT_TRUE(has_limit(cut, "extended checks"));
  EXPECT_NE(cut.limits[0].detail.find("made 1 extended checks at a node of 2 parts {bottom, top}"), std::string::npos)
      << cut.limits[0].detail;
  expect_status_invariants(cut, pr, "1 check");
}

TEST(NdbgBudget, SubassemblyBudget) {
  // The interlock of NdbgPlan.InterlockNeedsATwoPartStep with the base fixed: only {a, b} together can go.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("base", box_mesh({0, 0, 0}, {4, 2, 1}));
  p.add("a", box_mesh({0, 0, 1}, {2, 2, 2}));
  p.add("b", box_mesh({2, 0, 1}, {4, 2, 2}));
  p.touch(1, 0, Vec3::UnitZ());
  p.touch(2, 0, Vec3::UnitZ());
  p.touch(2, 1, Vec3::UnitX());
  Problem pr = make_problem(p.a, p.c);
  ExtendedCheck x;
  x.hits = [](int i, const Vec3& d) {
    if (i == 1) return d.dot(-Vec3::UnitX()) < 0.999 ? std::vector<int>{2} : std::vector<int>{0};
    if (i == 2) return d.dot(Vec3::UnitX()) < 0.999 ? std::vector<int>{1} : std::vector<int>{0};
    return std::vector<int>{};
  };
  Hooks h;
  h.base_part = 0;
  Plan full = plan_assembly(pr, h, x, quiet());
  ASSERT_EQ(full.status, "complete");
  EXPECT_EQ(full.steps.back().moving, (std::vector<std::string>{"a", "b"}));
  PlanSettings s = quiet();
  s.max_subassemblies = 0;
  Plan cut = plan_assembly(pr, h, x, s);
  EXPECT_EQ(cut.status, "partial");
  EXPECT_TRUE(has_limit(cut, "subassembly splits"));
  EXPECT_TRUE(cut.steps.empty());
  expect_status_invariants(cut, pr, "no subassemblies");
}

// The search sweeps each (part, direction) once, explanations included; with no budget for new checks the
// explanation sweeps nothing of its own and says that it was cut short.
TEST(NdbgBudget, ExplanationsReuseTheSweeps) {
  Problem pr;
  Product p = resting_pair(pr);
  for (int budget : {64, 0}) {
    auto calls = std::make_shared<std::map<std::pair<int, std::array<long long, 3>>, int>>();
    ExtendedCheck x;
    x.hits = [calls](int i, const Vec3& d) {
      ++(*calls)[{i, {std::llround(d.x() * 1e6), std::llround(d.y() * 1e6), std::llround(d.z() * 1e6)}}];
      return std::vector<int>{1 - i};
    };
    PlanSettings s = quiet();
    s.max_checks = 1 << 20;
    s.max_explain_checks = budget;
    Plan plan = plan_assembly(pr, Hooks{}, x, s);
    EXPECT_EQ(plan.status, "infeasible") << budget;
    ASSERT_EQ(plan.locked.size(), 1u);
    for (const auto& [key, n] : *calls) EXPECT_EQ(n, 1) << "part " << key.first << " swept twice along one direction";
    EXPECT_NE(plan.locked[0].reason.find("top can start to move along +Z but hits bottom"), std::string::npos)
        << plan.locked[0].reason;
  }
}

TEST(NdbgTimeLimit, SlowChecksStopAtTheDeadline) {
  // A row of 24 blocks on a plate; a slow extended check (50 ms a call). Without a limit the plan is
  // complete after N >= 24 calls (more than 1.2 s); with a limit of 0.2 s it stops after about 4 calls:
  // partial, every part in a step or in `locked`, and the reason names the time limit.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  const int n = 24;
  p.add("plate", box_mesh({0, 0, 0}, {10.0 * n, 10, 1}));
  for (int k = 1; k <= n; ++k) {
    p.add("p" + std::to_string(k), box_mesh({10.0 * (k - 1), 0, 1}, {10.0 * k, 10, 2}));
    p.touch(k, 0, Vec3::UnitZ());
    if (k > 1) p.touch(k, k - 1, Vec3::UnitX());
  }
  Problem pr = make_problem(p.a, p.c);
  auto calls = std::make_shared<long>(0);
  auto delay = std::make_shared<int>(0);
  ExtendedCheck x;
  x.hits = [calls, delay](int, const Vec3&) {
    ++*calls;
    if (*delay) std::this_thread::sleep_for(std::chrono::milliseconds(*delay));
    return std::vector<int>{};
  };
  Plan full = plan_assembly(pr, Hooks{}, x, quiet());
  ASSERT_EQ(full.status, "complete");
  long needed = *calls;
  ASSERT_GE(needed, 24);   // so that the slow run would take more than 1.2 s without the limit
  *calls = 0;
  *delay = 50;
  PlanSettings s = quiet();
  s.time_limit = 0.2;
  auto t0 = std::chrono::steady_clock::now();
  s.deadline = t0 + std::chrono::milliseconds(200);
  long reports = 0, last_done = -1;
  s.progress = [&](const std::string& what, long done, long total) {
    ++reports;
    EXPECT_EQ(what.rfind("planning: node of ", 0), 0u) << what;
    EXPECT_LE(done, total);
    last_done = done;
  };
  Plan cut = plan_assembly(pr, Hooks{}, x, s);
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(secs, 0.7);   // the deadline, one check in flight and slack for a busy machine; unlimited: > 1.2 s
  EXPECT_LT(*calls, needed);
  EXPECT_EQ(cut.status, "partial");
  ASSERT_TRUE(has_limit(cut, "time limit"));
  ASSERT_FALSE(cut.locked.empty());
  EXPECT_NE(cut.locked.back().reason.find("time limit of 0.2 s reached"), std::string::npos) << cut.locked.back().reason;
  expect_status_invariants(cut, pr, "time limit");
  EXPECT_GE(reports, 1);
  EXPECT_GE(last_done, 0);
}

TEST(NdbgTimeLimit, SweepIndexStopsBetweenPairs) {
  Product p = stack3();
  SweepIndex ix(p.meshes, p.c.tolerance);
  EXPECT_EQ(ix.hits(0, Vec3::UnitZ()), (std::vector<int>{1, 2}));
  EXPECT_FALSE(ix.timed_out());
  ix.set_deadline(std::chrono::steady_clock::now() - std::chrono::seconds(1));
  EXPECT_TRUE(ix.hits(0, Vec3::UnitZ()).empty());
  EXPECT_TRUE(ix.timed_out());
}

// Projections are made once per (part, direction) and reused while they fit the cache's budget.
TEST(NdbgSweep, ProjectionsAreCachedPerPartAndDirection) {
  Product p = stack3();
  const std::vector<Vec3> dirs = {Vec3::UnitZ(), -Vec3::UnitZ(), Vec3(0.3, 0.1, 1).normalized()};
  auto pass = [&](SweepIndex& ix) {
    std::vector<std::vector<int>> out;
    for (const Vec3& d : dirs)
      for (int i = 0; i < 3; ++i) out.push_back(ix.hits(i, d));
    return out;
  };
  SweepIndex big(p.meshes, p.c.tolerance), none(p.meshes, p.c.tolerance, 0);
  auto first = pass(big);
  long made = big.projections();
  EXPECT_LE(made, 9);   // at most 3 parts x 3 directions
  EXPECT_GT(big.cached_bytes(), 0u);
  EXPECT_EQ(pass(big), first);
  EXPECT_EQ(big.projections(), made);   // all reused
  EXPECT_EQ(pass(none), first);         // no cache: same answers, projected anew
  EXPECT_GT(none.projections(), made);
  EXPECT_EQ(none.cached_bytes(), 0u);
}

// A part that touches nothing is a piece of its own, brought in along a direction that is free to
// infinity; a part that touches nothing but cannot get out (in a closed cavity) makes the product
// infeasible, and the reason names it.
TEST(NdbgStatus, PartThatTouchesNothing) {
  Product p = stack3();
  p.add("lone", box_mesh({30, 0, 0}, {34, 4, 4}));
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Plan plan = plan_assembly(pr, Hooks{}, g.check, quiet());
  ASSERT_EQ(plan.status, "complete");
  expect_status_invariants(plan, pr, "lone");
  EXPECT_TRUE(in_steps(plan).count("lone"));
  ASSERT_EQ(plan.steps.size(), 3u);
  for (const auto& st : plan.steps) {   // the step that brings `lone` in is free to infinity (exact sweep)
    bool lone_moves = std::find(st.moving.begin(), st.moving.end(), "lone") != st.moving.end();
    bool lone_stays = std::find(st.base.begin(), st.base.end(), "lone") != st.base.end();
    if (!lone_moves && !lone_stays) continue;
    for (const auto& mv : st.moving)
      for (const auto& b : st.base)
        EXPECT_TRUE(g.index->hit(p.a.find(mv), p.a.find(b), -st.insert_direction).hit == false) << mv << " hits " << b;
  }
  // In a closed cavity, clear of every wall.
  Product q;
  q.a.tolerance = q.c.tolerance = 0.01;
  Mesh box = box_mesh({0, 0, 0}, {50, 50, 50});
  append(box, box_mesh({10, 10, 10}, {40, 40, 40}), true);
  q.add("box", box);
  q.add("floater", box_mesh({20, 20, 20}, {30, 30, 30}));
  Geometry gq = geometry(q);
  Problem pq = make_problem(q.a, q.c);
  Plan locked = plan_assembly(pq, Hooks{}, gq.check, quiet());
  EXPECT_EQ(locked.status, "infeasible");
  ASSERT_EQ(locked.locked.size(), 1u);
  EXPECT_NE(locked.locked[0].reason.find("floater can start to move along"), std::string::npos) << locked.locked[0].reason;
  EXPECT_NE(locked.locked[0].reason.find("hits box"), std::string::npos) << locked.locked[0].reason;
  expect_status_invariants(locked, pq, "floater");
}

// "complete" only when every part is in a step, or when the product is one piece: two parts joined into one
// rigid unit and nothing else are one part (issue 22): complete with 0 steps, the unit in `locked`, a note.
TEST(NdbgStatus, CompleteOnlyWhenEveryPartIsInAStep) {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("a", box_mesh({0, 0, 0}, {2, 2, 2}));
  p.add("b", box_mesh({1, 1, 1}, {3, 3, 3}));
  Interference in;
  in.a = 0;
  in.b = 1;
  in.a_name = "a";
  in.b_name = "b";
  in.depth = 1;
  p.c.interferences.push_back(in);
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Plan plan = plan_assembly(pr, Hooks{}, g.check, quiet());
  EXPECT_TRUE(plan.steps.empty());
  EXPECT_EQ(plan.status, "complete");
  ASSERT_EQ(plan.locked.size(), 1u);
  EXPECT_NE(plan.locked.back().reason.find("joined"), std::string::npos) << plan.locked.back().reason;
  ASSERT_FALSE(plan.warnings.empty());
  EXPECT_NE(plan.warnings.back().find("one rigid unit"), std::string::npos) << plan.warnings.back();
  // One part alone: complete with no step.
  Product one;
  one.a.tolerance = one.c.tolerance = 0.01;
  one.add("solo", box_mesh({0, 0, 0}, {1, 1, 1}));
  Geometry g1 = geometry(one);
  Problem p1 = make_problem(one.a, one.c);
  Plan solo = plan_assembly(p1, Hooks{}, g1.check, quiet());
  EXPECT_EQ(solo.status, "complete");
  EXPECT_TRUE(solo.steps.empty());
}

// Weak (edge) constraints are confirmed once per pair and direction, and the confirmations of a node are
// budgeted: past max_confirms the search stops there, and `limits` says so.
TEST(NdbgBudget, WeakConfirmationsAreAskedOnceAndBudgeted) {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  int lo = p.add("post", box_mesh({0, 0, 0}, {1, 1, 1}));
  int hi = p.add("beam", box_mesh({-1, -1, 1}, {2, 2, 2}));
  p.touch(hi, lo, Vec3::UnitZ());
  ContactPair& cp = p.c.pairs[0];
  for (const Vec3& e : {Vec3(-0.968, 0, -0.252), Vec3(0.968, 0, -0.252), Vec3(0, 0.968, -0.252), Vec3(0, -0.968, -0.252)}) {
    Vec3 n = e.normalized();
    cp.patches.push_back({cp.a == hi ? n : Vec3(-n), {}, 0.0, "edge"});
  }
  Problem pr = make_problem(p.a, p.c);
  auto asked = std::make_shared<std::map<std::tuple<int, int, long long, long long, long long>, int>>();
  ExtendedCheck x = relation({{0, {1}}, {1, {0}}});   // every operation fails further out: locked
  x.confirm = [asked](int a, int b, const Vec3& d) {
    Vec3 e = a < b ? d : Vec3(-d);
    ++(*asked)[{std::min(a, b), std::max(a, b), std::llround(e.x() * 1e6), std::llround(e.y() * 1e6), std::llround(e.z() * 1e6)}];
    return true;
  };
  PlanSettings s = quiet();
  s.max_checks = 1 << 20;
  s.max_confirms = 1 << 20;
  Plan full = plan_assembly(pr, Hooks{}, x, s);
  EXPECT_EQ(full.status, "infeasible");
  EXPECT_FALSE(has_limit(full, "weak-constraint confirmations"));
  ASSERT_GT(asked->size(), 2u);
  for (const auto& [key, n] : *asked) EXPECT_EQ(n, 1) << "a pair and direction confirmed twice";
  asked->clear();
  s.max_confirms = 2;
  Plan cut = plan_assembly(pr, Hooks{}, x, s);
  EXPECT_EQ(cut.status, "partial");
  EXPECT_TRUE(has_limit(cut, "weak-constraint confirmations"));
  EXPECT_LE(asked->size(), 2u + 4u);   // the budget, plus at most the weak constraints of one DBG
  expect_status_invariants(cut, pr, "2 confirmations");
}

// Three parts nested like boxes in boxes (face contacts on all six sides between inner and middle, middle
// and outer): every G(d) is one strong component from the face contacts alone, so the search must not sweep
// the weak (edge) contacts between inner and outer, whatever their normals, and still prove the node locked.
// A variant where the outer box is open at the top (+Z) frees the middle pair there: then the weak contact
// along +Z is asked about.
TEST(NdbgBudget, NoWeakSweepsWhereTheFaceContactsLockTheNode) {
  for (bool open_top : {false, true}) {
    Product p;
    p.a.tolerance = p.c.tolerance = 0.01;
    int in = p.add("inner", box_mesh({2, 2, 2}, {3, 3, 3}));
    int mid = p.add("middle", box_mesh({1, 1, 1}, {4, 4, 4}));
    int out = p.add("outer", box_mesh({0, 0, 0}, {5, 5, 5}));
    for (int k = 0; k < 3; ++k)
      for (double sgn : {1.0, -1.0}) {
        Vec3 n = sgn * Vec3::Unit(k);   // from the outer part into the inner one: the inner leaves along -n
        p.touch(in, mid, -n);
        if (!(open_top && k == 2 && sgn > 0)) p.touch(mid, out, -n);   // open: no face above the middle part
      }
    p.touch(in, out, Vec3::UnitZ());   // a pair for the edge patches below
    auto cp = std::find_if(p.c.pairs.begin(), p.c.pairs.end(), [&](const ContactPair& q) { return q.a == in && q.b == out; });
    ASSERT_NE(cp, p.c.pairs.end());
    cp->patches.clear();
    for (const Vec3& e : {Vec3(0.6, 0, 0.8), Vec3(-0.6, 0, 0.8), Vec3(0, 0.6, -0.8)}) cp->patches.push_back({e, {}, 0.0, "edge"});
    Problem pr = make_problem(p.a, p.c);
    long weak = 0;
    for (const auto& k : pr.constraints) weak += k.weak;
    ASSERT_GT(weak, 0) << open_top;
    auto asked = std::make_shared<long>(0);
    ExtendedCheck x = relation({{0, {1, 2}}, {1, {0, 2}}, {2, {0, 1}}});   // every operation fails further out
    x.confirm = [asked](int, int, const Vec3&) {
      ++*asked;
      return true;
    };
    PlanSettings s = quiet();
    s.max_checks = 1 << 20;
    s.max_confirms = 1 << 20;
    Plan plan = plan_assembly(pr, Hooks{}, x, s);
    EXPECT_EQ(plan.status, "infeasible") << open_top;
    expect_status_invariants(plan, pr, open_top ? "open top" : "closed");
    if (open_top) {
      EXPECT_GT(*asked, 0) << "the middle part is free along +Z: G(+Z) has a sink, its weak arcs matter";
      continue;
    }
    // Closed: the search needs no confirmation at all, so a budget of one still proves the node locked (the
    // explanation of the lock may still ask).
    s.max_confirms = 1;
    Plan tight = plan_assembly(pr, Hooks{}, x, s);
    EXPECT_EQ(tight.status, "infeasible");
    EXPECT_FALSE(has_limit(tight, "weak-constraint confirmations"));
    expect_status_invariants(tight, pr, "closed, one confirmation");
  }
}

// ================================================================== the AND/OR search and its cost (issue 13)
namespace {

Step step_along(const Vec3& insert, std::vector<std::string> tools = {}) {
  Step s;
  s.insert_direction = insert;
  s.tools = std::move(tools);
  return s;
}

TreeNode leaf_of(const std::string& part) {
  TreeNode t;
  t.parts = {part};
  return t;
}

TreeNode joined(TreeNode base, TreeNode moving, int step) {
  TreeNode t;
  t.step = step;
  t.children.push_back(std::move(base));
  t.children.push_back(std::move(moving));
  return t;
}

// base_plate and a cover on it (+Z), two bolts and two nuts (fasteners of both plates, each nut after its
// bolt; ids: bolt_1 2, nut_1 3, bolt_2 4, nut_2 5). The bolts go in along -Z with a socket, the nuts
// along +Z with a wrench; nothing blocks anything to infinity (a hand-made relation).
struct BoltsAndNuts {
  Product p;
  Problem pr;
  Hooks h;
};
BoltsAndNuts bolts_and_nuts() {
  BoltsAndNuts b;
  b.p.a.tolerance = b.p.c.tolerance = 0.01;
  b.p.add("base_plate", box_mesh({0, 0, 0}, {40, 20, 4}));
  b.p.add("cover", box_mesh({0, 0, 4}, {30, 20, 6}));
  for (int k = 1; k <= 2; ++k) {
    b.p.add("bolt_" + std::to_string(k), box_mesh({100.0 * k, 0, 0}, {100.0 * k + 1, 1, 1}));
    b.p.add("nut_" + std::to_string(k), box_mesh({100.0 * k, 50, 0}, {100.0 * k + 1, 51, 1}));
  }
  b.p.touch(1, 0, Vec3::UnitZ());
  b.pr = make_problem(b.p.a, b.p.c);
  b.h.fasteners = {{2, {0, 1}, {}}, {3, {0, 1}, {2}}, {4, {0, 1}, {}}, {5, {0, 1}, {4}}};
  b.h.fasteners[1].early = b.h.fasteners[3].early = true;
  b.h.place_fastener = [](int k, const PartSet&) {
    FastenerPlacement pl;
    pl.ok = true;
    bool nut = k % 2 == 1;
    pl.insert_direction = nut ? Vec3(Vec3::UnitZ()) : Vec3(-Vec3::UnitZ());
    pl.tools = {nut ? "wrench-10" : "socket-10"};
    return pl;
  };
  return b;
}

std::vector<std::string> movers(const Plan& plan) {
  std::vector<std::string> out;
  for (const auto& s : plan.steps) {
    std::string m;
    for (const auto& q : s.moving) m += (m.empty() ? "" : "+") + q;
    out.push_back(m);
  }
  return out;
}

}  // namespace

TEST(NdbgSearch, ObjectiveParsesAndNamesBadTerms) {
  Objective w = parse_objective("reorientations=2,parallel=-1,depth=0.5");
  EXPECT_EQ(w.reorientations, 2);
  EXPECT_EQ(w.parallel, -1);
  EXPECT_EQ(w.depth, 0.5);
  EXPECT_EQ(w.tools, Objective{}.tools);   // not named: the default
  EXPECT_EQ(objective_text(parse_objective("")), "reorientations=10,directions=1,tools=3,holds=5,parallel=0,depth=0");
  struct Bad {
    const char* text;
    const char* names;
  };
  for (const Bad& b : std::vector<Bad>{{"reorient=1", "unknown term \"reorient\""},
                                       {"tools=x", "weight of \"tools\" is not a number: \"x\""},
                                       {"holds", "term \"holds\" has no weight"},
                                       {"depth=1,depth=2", "\"depth\" is given twice"},
                                       {"tools=3,", "unknown term \"\""}}) {
    try {
      parse_objective(b.text);
      ADD_FAILURE() << b.text << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(b.names), std::string::npos) << b.text << ": " << e.what();
    }
  }
}

TEST(NdbgSearch, CostOfAHandMadePlan) {
  // Steps (assembly order): b onto a along -Z (socket), c along -Z, d along +Z (socket), the subassembly
  // {e, f} (built by step 4, along +X with a wrench) along -Z: reorientations -Z -Z +Z +X -Z = 3, directions
  // {-Z, +Z, +X} = 3, tool changes socket -> wrench = 1 (steps without tools keep the socket in hand),
  // one parallel step (5: its moving side was assembled), depth 4 (a, b: under steps 1, 2, 3, 5).
  Plan plan;
  plan.steps = {step_along(-Vec3::UnitZ(), {"socket"}), step_along(-Vec3::UnitZ()), step_along(Vec3::UnitZ(), {"socket"}),
                step_along(Vec3::UnitX(), {"wrench"}), step_along(-Vec3::UnitZ())};
  TreeNode t = joined(joined(joined(joined(leaf_of("a"), leaf_of("b"), 1), leaf_of("c"), 2), leaf_of("d"), 3),
                      joined(leaf_of("e"), leaf_of("f"), 4), 5);
  plan.tree = t;
  Objective w = parse_objective("reorientations=10,directions=1,tools=3,holds=5,parallel=-1,depth=2");
  PlanCost c = plan_cost(plan, w);
  EXPECT_EQ(c.reorientations, 3);
  EXPECT_EQ(c.directions, 3);
  EXPECT_EQ(c.tools, 1);
  EXPECT_EQ(c.holds, 0);
  EXPECT_EQ(c.parallel, 1);
  EXPECT_EQ(c.depth, 4);
  EXPECT_DOUBLE_EQ(c.total, 30 + 3 + 3 + 0 - 1 + 8);
  // Holding: from Step::stable and Step::hold, or from `held` when given.
  plan.steps[2].stable = false;
  plan.steps[3].hold = {"e"};
  EXPECT_EQ(plan_cost(plan, w).holds, 2);
  EXPECT_EQ(plan_cost(plan, w, {1, 0, 0, 0, 0}).holds, 1);
}

TEST(NdbgSearch, BoltsFromAboveThenNutsFromBelow) {
  BoltsAndNuts b = bolts_and_nuts();
  // The first plan (greedy descent, no search): cover, then each bolt followed by its nut.
  PlanSettings first = quiet();
  first.search_budget = 0;
  Plan greedy = plan_assembly(b.pr, b.h, relation({}), first);
  ASSERT_EQ(greedy.status, "complete");
  EXPECT_EQ(movers(greedy), (std::vector<std::string>{"cover", "bolt_1", "nut_1", "bolt_2", "nut_2"}));
  EXPECT_FALSE(greedy.search.searched);
  // Hand-derived: -Z -Z +Z -Z +Z: 3 reorientations, 2 directions, socket wrench socket wrench: 3 tool changes;
  // 10 * 3 + 2 + 3 * 3 = 41.
  EXPECT_DOUBLE_EQ(greedy.search.first_cost, 41);
  EXPECT_DOUBLE_EQ(greedy.search.cost, 41);
  // The search: both bolts, then both nuts: 1 reorientation, 2 directions, 1 tool change: 10 + 2 + 3 = 15.
  Plan plan = plan_assembly(b.pr, b.h, relation({}), quiet());
  ASSERT_EQ(plan.status, "complete");
  EXPECT_EQ(movers(plan), (std::vector<std::string>{"cover", "bolt_1", "bolt_2", "nut_1", "nut_2"}));
  EXPECT_TRUE(plan.search.searched);
  EXPECT_FALSE(plan.search.budget_out);
  EXPECT_DOUBLE_EQ(plan.search.first_cost, 41);
  EXPECT_DOUBLE_EQ(plan.search.cost, 15);
  EXPECT_EQ(plan.search.first_terms.at("reorientations"), 3);
  EXPECT_EQ(plan.search.terms.at("reorientations"), 1);
  EXPECT_EQ(plan.search.terms.at("tools"), 1);
  EXPECT_GE(plan.search.subassemblies, 1);
  EXPECT_GE(plan.search.splits, 1);
  EXPECT_DOUBLE_EQ(plan_cost(plan, Objective{}).total, 15);
  for (std::size_t k = 0; k < plan.steps.size(); ++k) EXPECT_EQ(plan.steps[k].index, static_cast<int>(k) + 1);
  // The tree still holds every part once, and each nut's step comes after its bolt's.
  EXPECT_EQ(tree_parts(plan.tree).size(), 6u);
  EXPECT_LT(step_of(plan, "bolt_2"), step_of(plan, "nut_2"));
  // An objective that ignores reorientations and tools: nothing is cheaper, the first plan stands.
  PlanSettings flat = quiet();
  flat.objective = parse_objective("reorientations=0,tools=0");
  Plan same = plan_assembly(b.pr, b.h, relation({}), flat);
  EXPECT_EQ(movers(same), movers(greedy));
  EXPECT_DOUBLE_EQ(same.search.cost, 2);
  EXPECT_DOUBLE_EQ(same.search.first_cost, 2);
}

TEST(NdbgSearch, StepsThatNeedHoldingAreAvoided) {
  // Two blocks side by side on a plate, each free along +Z: either goes first. A synthetic stability check
  // says whichever block the first plan puts in first needs holding when alone on the plate; the search
  // puts the other one first. Hand-derived: first plan 1 direction + 1 hold = 6; chosen 1.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("plate", box_mesh({0, 0, 0}, {30, 10, 1}));
  p.add("left", box_mesh({0, 0, 1}, {10, 10, 2}));
  p.add("right", box_mesh({20, 0, 1}, {30, 10, 2}));
  p.touch(1, 0, Vec3::UnitZ());
  p.touch(2, 0, Vec3::UnitZ());
  Problem pr = make_problem(p.a, p.c);
  PlanSettings first = quiet();
  first.search_budget = 0;
  Plan greedy = plan_assembly(pr, Hooks{}, relation({}), first);
  ASSERT_EQ(greedy.steps.size(), 2u);
  int wobbly = greedy.steps[0].moving == std::vector<std::string>{"left"} ? 1 : 2;
  int calls = 0;
  ExtendedCheck x = relation({});
  x.hold = [&](const PartSet& S, int base) {
    ++calls;
    EXPECT_EQ(base, 0);   // the largest part of the step's base side
    return S == PartSet{0, wobbly} ? std::vector<int>{wobbly} : std::vector<int>{};
  };
  // The greedy descent alone already prefers the stable order (issue 14, prefer_stable): the other block
  // first, cost 1. Without that tie-break the first plan holds a block and the search avoids it.
  Plan tie = plan_assembly(pr, Hooks{}, x, first);
  EXPECT_EQ(tie.steps.at(0).moving, std::vector<std::string>{p.a.parts[3 - wobbly].name});
  PlanSettings plain = quiet();
  plain.prefer_stable = false;
  Plan plan = plan_assembly(pr, Hooks{}, x, plain);
  ASSERT_EQ(plan.status, "complete");
  EXPECT_GT(calls, 0);
  EXPECT_EQ(plan.steps[0].moving, std::vector<std::string>{p.a.parts[3 - wobbly].name});
  EXPECT_DOUBLE_EQ(plan.search.first_cost, 6);
  EXPECT_DOUBLE_EQ(plan.search.cost, 1);
  EXPECT_EQ(plan.search.first_terms.at("holds"), 1);
  EXPECT_EQ(plan.search.terms.at("holds"), 0);
  EXPECT_GT(plan.search.subassemblies, 0);
  // Without the check the first plan costs 1 (one direction), the lower bound: optimal, nothing searched.
  Plan optimal = plan_assembly(pr, Hooks{}, relation({}), quiet());
  EXPECT_TRUE(optimal.search.searched);
  EXPECT_EQ(optimal.search.subassemblies, 0);
  EXPECT_DOUBLE_EQ(optimal.search.cost, 1);
}

// The other side of a split may be the one held (a user's pump: the casing group moved up into the front
// casing). `cover` (the largest part) sits on `rear` over `core`; `rear` alone cannot drop out (a synthetic
// hook catches `core`), sideways everything hits everything. The first plan keeps the largest part fixed:
// core -Z onto rear, then {rear, core} +Z into cover: 1 reorientation + 2 directions = 12. Holding
// {rear, core} (larger, in all, than cover) and laying cover -Z onto them: 1 direction = 1. Never the
// other way round for a side smaller than the one it would lift (a block onto its nut).
TEST(NdbgSearch, TheOtherSideOfASplitMayBeHeld) {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  int rear = p.add("rear", box_mesh({0, 0, 0}, {30, 30, 10}));          // 9000 mm3
  int core = p.add("core", box_mesh({10, 10, 10}, {20, 20, 15}));       // 500
  int cover = p.add("cover", box_mesh({0, 0, 10}, {30, 30, 20.5}));     // 9450: the largest part
  p.touch(core, rear, Vec3::UnitZ());
  p.touch(core, cover, -Vec3::UnitZ());
  p.touch(cover, rear, Vec3::UnitZ());
  Problem pr = make_problem(p.a, p.c);
  ExtendedCheck x;
  x.hits = [&](int i, const Vec3& d) {
    std::vector<int> out;
    if (std::fabs(d.z()) < 0.5) {
      for (int k = 0; k < 3; ++k)
        if (k != i) out.push_back(k);
    } else if (i == rear && d.z() < 0) {
      out.push_back(core);
    }
    return out;
  };
  PlanSettings first = quiet();
  first.search_budget = 0;
  Plan greedy = plan_assembly(pr, Hooks{}, x, first);
  ASSERT_EQ(greedy.status, "complete");
  ASSERT_EQ(greedy.steps.size(), 2u);
  EXPECT_EQ(greedy.steps[1].moving, (std::vector<std::string>{"rear", "core"}));
  EXPECT_TRUE(parallel(greedy.steps[1].insert_direction, Vec3::UnitZ()));
  Plan plan = plan_assembly(pr, Hooks{}, x, quiet());
  ASSERT_EQ(plan.status, "complete");
  ASSERT_EQ(plan.steps.size(), 2u);
  EXPECT_DOUBLE_EQ(plan.search.first_cost, 12);
  EXPECT_DOUBLE_EQ(plan.search.cost, 1);
  EXPECT_EQ(plan.steps[1].moving, std::vector<std::string>{"cover"});
  EXPECT_EQ(plan.steps[1].base, (std::vector<std::string>{"rear", "core"}));
  for (const Step& st : plan.steps) EXPECT_TRUE(parallel(st.insert_direction, -Vec3::UnitZ())) << st.insert_direction.transpose();
  expect_status_invariants(plan, pr, "swapped");
  // With rear much smaller than cover, {rear, core} would be the smaller side: no swap, the first plan stays.
  Product q = p;
  q.a.parts[rear].volume = 1000;
  Problem qr = make_problem(q.a, q.c);
  Plan kept = plan_assembly(qr, Hooks{}, x, quiet());
  ASSERT_EQ(kept.status, "complete");
  EXPECT_EQ(kept.steps[1].moving, (std::vector<std::string>{"rear", "core"}));
}

TEST(NdbgSearch, BudgetKeepsTheIncumbentAndSaysSo) {
  BoltsAndNuts b = bolts_and_nuts();
  PlanSettings s = quiet();
  s.max_search_nodes = 0;   // nothing enumerated: only the first plan's operations
  Plan plan = plan_assembly(b.pr, b.h, relation({}), s);
  ASSERT_EQ(plan.status, "complete");
  EXPECT_TRUE(plan.search.budget_out);
  EXPECT_TRUE(has_limit(plan, "AND/OR search"));
  EXPECT_EQ(plan.search.subassemblies, 0);
  // The fastener order of the first plan's operations is still the search's to choose.
  EXPECT_DOUBLE_EQ(plan.search.cost, 15);
  // A time budget spent at once: the same, and the limit says so.
  PlanSettings soon = quiet();
  soon.search_budget = 1e-9;
  Plan cut = plan_assembly(b.pr, b.h, relation({}), soon);
  ASSERT_EQ(cut.status, "complete");
  EXPECT_TRUE(cut.search.budget_out);
  EXPECT_TRUE(has_limit(cut, "AND/OR search"));
  EXPECT_DOUBLE_EQ(cut.search.cost, 15);
}

TEST(NdbgSamples, BoltsAndNutsTurnTheWorkOnce) {
  // samples/bolts-and-nuts (README): four bolts from above, four nuts from below, listed bolt_1, nut_1, ...
  // The first plan places each nut right after its bolt: cover, then -Z +Z seven times over: 7
  // reorientations, cost 10 * 7 + 2 directions = 72. The search: cover, the four bolts, the four nuts: 1
  // reorientation, cost 12 (one socket for all: no tool change).
  if (!have_tools()) GTEST_SKIP() << "asmplan-import, asmplan-contacts or asmplan-plan not built";
  std::string w = prepare(std::string(ASMPLAN_SAMPLES) + "/bolts-and-nuts", "bolts-and-nuts");
  ASSERT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --search-budget 0"), 0);
  Plan first = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
  EXPECT_EQ(plan_cost(first, Objective{}).reorientations, 7);
  EXPECT_FALSE(first.search.searched);
  ASSERT_EQ(sh(bin("asmplan-plan") + " " + w + " -q"), 0);
  Plan plan = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
  ASSERT_EQ(plan.steps.size(), 9u);
  EXPECT_EQ(plan_cost(plan, Objective{}).reorientations, 1);
  EXPECT_TRUE(plan.search.searched);
  EXPECT_DOUBLE_EQ(plan.search.first_cost, 72);
  EXPECT_DOUBLE_EQ(plan.search.cost, 12);
  EXPECT_EQ(plan.search.terms.at("reorientations"), 1);
  EXPECT_EQ(plan.steps[0].moving, std::vector<std::string>{"cover_plate"});
  for (int k = 1; k <= 4; ++k) {
    EXPECT_EQ(plan.steps[k].fastener, "bolt_" + std::to_string(k));
    EXPECT_TRUE(parallel(plan.steps[k].insert_direction, -Vec3::UnitZ()));
    EXPECT_EQ(plan.steps[k + 4].fastener, "nut_" + std::to_string(k));
    EXPECT_TRUE(parallel(plan.steps[k + 4].insert_direction, Vec3::UnitZ()));
  }
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --verify > /dev/null"), 0);
  // The weights: reorientations free, so nothing beats the first plan; a bad term is exit 2.
  ASSERT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --objective reorientations=0"), 0);
  Plan flat = plan_from_json(read_json_file(w + "/plan.json"), "plan.json");
  EXPECT_EQ(plan_cost(flat, Objective{}).reorientations, 7);
  EXPECT_DOUBLE_EQ(flat.search.cost, 2);
  EXPECT_EQ(sh(bin("asmplan-plan") + " " + w + " -q --objective reorient=1"), 2);
}

TEST(NdbgSearch, SubassemblyStepsFirstSaveAReorientation) {
  // base; `a` in a pocket of it (free upwards only); a required subassembly {c, d} in another pocket: d sits
  // in a slot of c open towards +X
  // (it leaves c along +X only), and a goes in before c (precedence). The first plan is the base side's
  // steps first: a (-Z), d into c (-X), {c, d} onto the base (-Z): 2 reorientations, 2 directions, cost 22.
  // Building the subassembly first: d (-X), a (-Z), {c, d} (-Z): 1 reorientation, cost 12; one parallel
  // step (the subassembly's) either way.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("base", box_mesh({0, 0, 0}, {40, 20, 4}));
  p.add("a", box_mesh({0, 0, 4}, {5, 5, 6}));
  p.add("c", box_mesh({20, 0, 4}, {30, 10, 10}));
  p.add("d", box_mesh({22, 2, 6}, {26, 6, 8}));
  for (int k : {1, 2})   // a and c stand in pockets of the base: they leave it along +Z only
    for (const Vec3& n : {Vec3(Vec3::UnitZ()), Vec3(Vec3::UnitX()), Vec3(-Vec3::UnitX()), Vec3(Vec3::UnitY()),
                          Vec3(-Vec3::UnitY())})
      p.touch(k, 0, n);
  for (const Vec3& n : {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(-Vec3::UnitY()), Vec3(Vec3::UnitZ()),
                        Vec3(-Vec3::UnitZ())})
    p.touch(3, 2, n);
  Problem pr = make_problem(p.a, p.c);
  Hooks h;
  h.base_part = 0;
  h.precedence = {{1, 2}};
  h.required = {{"cd", {2, 3}}};
  h.bindings = [](const PartSet& S) {
    std::vector<Binding> out;
    bool has = std::binary_search(S.begin(), S.end(), 2) && std::binary_search(S.begin(), S.end(), 3);
    if (has && S.size() > 2) out.push_back({{2, 3}, "required subassembly cd"});
    return out;
  };
  PlanSettings first = quiet();
  first.search_budget = 0;
  Plan greedy = plan_assembly(pr, h, relation({}), first);
  ASSERT_EQ(greedy.status, "complete");
  EXPECT_EQ(movers(greedy), (std::vector<std::string>{"a", "d", "c+d"}));
  EXPECT_DOUBLE_EQ(greedy.search.first_cost, 22);
  Plan plan = plan_assembly(pr, h, relation({}), quiet());
  ASSERT_EQ(plan.status, "complete");
  EXPECT_EQ(movers(plan), (std::vector<std::string>{"d", "a", "c+d"}));
  EXPECT_DOUBLE_EQ(plan.search.cost, 12);
  EXPECT_EQ(plan.search.terms.at("parallel"), 1);
  EXPECT_EQ(plan.tree.label.empty() ? plan.tree.children[1].label : plan.tree.label, "cd");
  // Rewarding parallel steps does not change the choice (the first plan has the same one).
  PlanSettings par = quiet();
  par.objective = parse_objective("parallel=-1");
  EXPECT_DOUBLE_EQ(plan_assembly(pr, h, relation({}), par).search.cost, 11);
}

// ================================================================== infinitesimal rigid motions (issue 12)
#include "ndbg/twist.h"

namespace {

// The contacts of a round peg (radius r, axis Z, z in [0, h]) in a hole: `around` points on each end circle,
// each with the inward radial normal (the wall lets the peg move towards the axis, never away from it).
std::vector<TwistContact> round_peg(double r, double h, int around, Vec3 c = Vec3::Zero(), bool outward = false) {
  std::vector<TwistContact> cs;
  for (int k = 0; k < around; ++k) {
    double a = 2 * M_PI * k / around;
    Vec3 radial(std::cos(a), std::sin(a), 0);
    for (double z : {0.0, h}) cs.push_back({c + r * radial + Vec3(0, 0, z), outward ? radial : Vec3(-radial)});
  }
  return cs;
}

// The same surface as N facets (a regular N-gon prism of circumradius r): each facet a patch with its four
// corners and the facet's normal.
std::vector<TwistContact> faceted_peg(double r, double h, int N, Vec3 c = Vec3::Zero(), bool outward = false) {
  std::vector<TwistContact> cs;
  for (int k = 0; k < N; ++k) {
    double a0 = 2 * M_PI * k / N, a1 = 2 * M_PI * (k + 1) / N, am = 0.5 * (a0 + a1);
    Vec3 n(std::cos(am), std::sin(am), 0);
    for (double a : {a0, a1})
      for (double z : {0.0, h}) cs.push_back({c + Vec3(r * std::cos(a), r * std::sin(a), z), outward ? n : Vec3(-n)});
  }
  return cs;
}

// The four corners of the rectangle [x0, x1] x [y0, y1] at height z, with normal n.
void face_z(std::vector<TwistContact>& cs, double x0, double x1, double y0, double y1, double z, Vec3 n) {
  for (double x : {x0, x1})
    for (double y : {y0, y1}) cs.push_back({Vec3(x, y, z), n});
}

Twist translation(const Vec3& v) { return Twist{v, Vec3::Zero()}; }

bool same_line(const Screw& s, const Vec3& axis, const Vec3& point) {
  if (std::fabs(std::fabs(s.axis.dot(axis.normalized())) - 1) > 1e-6) return false;
  Vec3 d = s.point - point;
  return (d - d.dot(s.axis) * s.axis).norm() < 1e-6;
}

}  // namespace

TEST(NdbgTwist, PegInAHoleTranslatesAndTurnsAboutItsAxisOnly) {
  TwistProblem tp = twist_problem(round_peg(5, 20, 12), 0);
  // Hand-derived: velocities along Z or tangential to the circles slide on every contact; anything else
  // moves some point of the circles outwards.
  EXPECT_TRUE(twist_admits(tp, translation(Vec3::UnitZ())));
  EXPECT_TRUE(twist_admits(tp, translation(-Vec3::UnitZ())));
  EXPECT_TRUE(twist_admits(tp, rotation_twist(Vec3::UnitZ(), Vec3::Zero())));
  EXPECT_TRUE(twist_admits(tp, rotation_twist(-Vec3::UnitZ(), Vec3::Zero())));
  EXPECT_TRUE(twist_admits(tp, rotation_twist(Vec3::UnitZ(), Vec3::Zero(), 2.0)));   // a screw along the axis
  EXPECT_FALSE(twist_admits(tp, translation(Vec3::UnitX())));
  EXPECT_FALSE(twist_admits(tp, translation(Vec3(1, 0, 1))));
  EXPECT_FALSE(twist_admits(tp, rotation_twist(Vec3::UnitX(), Vec3(0, 0, 10))));   // tilting about its middle
  EXPECT_FALSE(twist_admits(tp, rotation_twist(Vec3::UnitZ(), Vec3(1, 0, 0))));    // a parallel axis 1 mm off
  TwistResult t = find_twist(tp, TwistKind::translation);
  ASSERT_TRUE(t.free);
  EXPECT_EQ(t.screw.kind, "translation");
  EXPECT_NEAR(std::fabs(t.screw.axis.z()), 1.0, 1e-9);
  EXPECT_NEAR(t.margin, 0.0, 1e-9);   // sliding, not separating
  TwistResult r = find_twist(tp, TwistKind::rotation);
  ASSERT_TRUE(r.free);
  EXPECT_EQ(r.screw.kind, "rotation");
  EXPECT_TRUE(same_line(r.screw, Vec3::UnitZ(), Vec3::Zero())) << r.screw.axis.transpose() << " @ " << r.screw.point.transpose();
  EXPECT_EQ(find_twist(tp).screw.kind, "translation");   // any: a translation first
  // A blind hole: the floor (normal +Z) leaves the peg only upwards, the turn still slides on it.
  auto cs = round_peg(5, 20, 12);
  face_z(cs, -3, 3, -3, 3, 0, Vec3::UnitZ());
  TwistProblem blind = twist_problem(cs, 0);
  EXPECT_TRUE(twist_admits(blind, translation(Vec3::UnitZ())));
  EXPECT_FALSE(twist_admits(blind, translation(-Vec3::UnitZ())));
  EXPECT_TRUE(twist_admits(blind, rotation_twist(Vec3::UnitZ(), Vec3::Zero())));
  TwistResult up = find_twist(blind, TwistKind::translation);
  ASSERT_TRUE(up.free);
  EXPECT_NEAR(up.screw.axis.z(), 1.0, 1e-9);
}

TEST(NdbgTwist, BlockInACornerTipsOverItsFarEdge) {
  // Block [0, 10] x [0, 6] x [0, 4] on a floor (normal +Z) against a wall at x = 0 (normal +X).
  std::vector<TwistContact> cs;
  face_z(cs, 0, 10, 0, 6, 0, Vec3::UnitZ());
  for (double y : {0.0, 6.0})
    for (double z : {0.0, 4.0}) cs.push_back({Vec3(0, y, z), Vec3::UnitX()});
  TwistProblem tp = twist_problem(cs, 0);
  EXPECT_TRUE(twist_admits(tp, translation(Vec3(1, 0, 1))));
  EXPECT_TRUE(twist_admits(tp, translation(Vec3::UnitY())));
  EXPECT_FALSE(twist_admits(tp, translation(-Vec3::UnitX())));
  // About the far bottom edge (the line x = 10, z = 0 along +Y): floor points rise at (10 - x) w >= 0, wall
  // points move away from the wall at z w >= 0. The other way round, and about the inner edge, it is blocked.
  EXPECT_TRUE(twist_admits(tp, rotation_twist(Vec3::UnitY(), Vec3(10, 0, 0))));
  EXPECT_FALSE(twist_admits(tp, rotation_twist(-Vec3::UnitY(), Vec3(10, 0, 0))));
  EXPECT_FALSE(twist_admits(tp, rotation_twist(Vec3::UnitY(), Vec3::Zero())));
  EXPECT_FALSE(twist_admits(tp, rotation_twist(-Vec3::UnitY(), Vec3::Zero())));
  // Swinging on the floor about a vertical axis beyond the wall's end (y = 7): the wall points leave it.
  EXPECT_TRUE(twist_admits(tp, rotation_twist(Vec3::UnitZ(), Vec3(0, 7, 0))));
  EXPECT_FALSE(twist_admits(tp, rotation_twist(-Vec3::UnitZ(), Vec3(0, 7, 0))));
  TwistResult t = find_twist(tp, TwistKind::translation);
  ASSERT_TRUE(t.free);
  EXPECT_GT(t.margin, 0.1);   // (1, *, 1) separates from both
  EXPECT_GT(t.screw.axis.x(), 0);
  EXPECT_GT(t.screw.axis.z(), 0);
  TwistResult r = find_twist(tp, TwistKind::rotation);
  ASSERT_TRUE(r.free);
  EXPECT_TRUE(twist_admits(tp, r.twist));
}

TEST(NdbgTwist, HingeTurnsOnly) {
  // A latch with a hole of radius 2 on a pin at (3, 4), held between two flanges (z = 0 and z = 2).
  Vec3 pin(3, 4, 0);
  auto cs = round_peg(2, 2, 16, pin, true);   // the pin lets the latch move away from it
  for (double a : {0.0, 0.5 * M_PI, M_PI, 1.5 * M_PI}) {
    Vec3 q = pin + 5 * Vec3(std::cos(a), std::sin(a), 0);
    cs.push_back({q, Vec3::UnitZ()});
    cs.push_back({q + Vec3(0, 0, 2), -Vec3::UnitZ()});
  }
  TwistProblem tp = twist_problem(cs, 0);
  EXPECT_FALSE(find_twist(tp, TwistKind::translation).free);
  TwistResult r = find_twist(tp, TwistKind::rotation);
  ASSERT_TRUE(r.free);
  EXPECT_EQ(r.screw.kind, "rotation");
  EXPECT_TRUE(same_line(r.screw, Vec3::UnitZ(), pin)) << r.screw.axis.transpose() << " @ " << r.screw.point.transpose();
  EXPECT_FALSE(twist_admits(tp, rotation_twist(Vec3::UnitZ(), pin + Vec3(0.5, 0, 0))));
  EXPECT_EQ(find_twist(tp).screw.kind, "rotation");
}

TEST(NdbgTwist, LockedBothWaysHasNoTwist) {
  // A block [0, 2]^3 in a closed box: each face's corners with the inward normal of the box wall.
  std::vector<TwistContact> cs;
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {0.0, 2.0})
      for (double s : {0.0, 2.0})
        for (double t : {0.0, 2.0}) {
          Vec3 p;
          p[axis] = side;
          p[(axis + 1) % 3] = s;
          p[(axis + 2) % 3] = t;
          cs.push_back({p, (side == 0 ? 1.0 : -1.0) * Vec3::Unit(axis)});
        }
  TwistProblem tp = twist_problem(cs, 0);
  TwistResult r = find_twist(tp);
  EXPECT_FALSE(r.free);
  EXPECT_EQ(r.programs, 12);   // six translation facets, six rotation facets
  // Even with the sliding slack of tessellated contacts (every escape pushes some corner straight in).
  EXPECT_FALSE(find_twist(twist_problem(cs, 6)).free);
}

TEST(NdbgTwist, TessellatedPegAndHingeTurnWithTheSlidingSlack) {
  // A peg as 48 facets in a hole of the same 48 facets: a corner of a facet moves at r sin(pi / 48) into the
  // next one when the peg turns, so the exact test says locked against rotation; the slack of 6 degrees
  // (> 180 / 48) admits the turn, and still no sideways translation.
  for (int N : {48, 64}) {
    auto cs = faceted_peg(5, 20, N);
    EXPECT_FALSE(find_twist(twist_problem(cs, 0), TwistKind::rotation).free) << N;
    TwistProblem tp = twist_problem(cs, 6);
    EXPECT_TRUE(twist_admits(tp, rotation_twist(Vec3::UnitZ(), Vec3::Zero()))) << N;
    EXPECT_FALSE(twist_admits(tp, translation(Vec3::UnitX()))) << N;
    TwistResult t = find_twist(tp, TwistKind::translation);
    ASSERT_TRUE(t.free) << N;
    EXPECT_NEAR(std::fabs(t.screw.axis.z()), 1.0, 1e-6) << N;
  }
  // The hinge through make_problem: contact patches with points (Constraint::points), a faceted pin.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  int base = p.add("base", box_mesh({-10, -10, -2}, {10, 10, 0}));
  int latch = p.add("latch", box_mesh({-6, -6, 0}, {6, 6, 2}));
  int top = p.add("top", box_mesh({-10, -10, 2}, {10, 10, 4}));
  auto patch = [&](int a, int b, const std::vector<TwistContact>& cs) {   // a is the latch; n from b into a
    ContactPair pr;
    pr.a = std::min(a, b);
    pr.b = std::max(a, b);
    pr.a_name = p.a.parts[pr.a].name;
    pr.b_name = p.a.parts[pr.b].name;
    for (std::size_t k = 0; k < cs.size(); k += 4) {
      Patch q;
      q.normal = a < b ? cs[k].n : Vec3(-cs[k].n);
      for (std::size_t j = k; j < k + 4 && j < cs.size(); ++j) q.points.push_back(cs[j].p);
      pr.patches.push_back(q);
    }
    p.c.pairs.push_back(pr);
  };
  auto pin = faceted_peg(2, 2, 48, Vec3::Zero(), true);
  std::vector<TwistContact> floor, roof;
  face_z(floor, -6, 6, -6, 6, 0, Vec3::UnitZ());
  face_z(roof, -6, 6, -6, 6, 2, -Vec3::UnitZ());
  pin.insert(pin.end(), floor.begin(), floor.end());
  patch(latch, base, pin);
  patch(latch, top, roof);
  std::sort(p.c.pairs.begin(), p.c.pairs.end(), [](auto& x, auto& y) { return std::tie(x.a, x.b) < std::tie(y.a, y.b); });
  Problem pr = make_problem(p.a, p.c);
  for (const auto& c : pr.constraints) EXPECT_LE(c.points.size(), kMaxConstraintPoints);
  std::vector<char> mv(3, 0), st(3, 1);
  mv[latch] = 1;
  st[latch] = 0;
  TwistProblem tp = twist_problem(pr, mv, st, 6);
  EXPECT_EQ(tp.contacts.size(), 48u * 4 + 8);
  EXPECT_FALSE(find_twist(tp, TwistKind::translation).free);
  TwistResult r = find_twist(tp, TwistKind::rotation);
  ASSERT_TRUE(r.free);
  EXPECT_NEAR(std::fabs(r.screw.axis.z()), 1.0, 1e-6);
  EXPECT_LT(r.screw.point.head<2>().norm(), 0.2) << r.screw.point.transpose();
}

TEST(NdbgTwist, ConstraintPointsAreDeduplicatedAndBounded) {
  // A floor tessellated as a 10 x 10 grid of square patches (one normal cluster): 121 distinct corners, kept
  // to the 16 farthest apart, the four corners of the floor among them.
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("floor", box_mesh({0, 0, -1}, {10, 10, 0}));
  p.add("block", box_mesh({0, 0, 0}, {10, 10, 1}));
  ContactPair pr;
  pr.a = 0;
  pr.b = 1;
  pr.a_name = "floor";
  pr.b_name = "block";
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      pr.patches.push_back({-Vec3::UnitZ(), {Vec3(i, j, 0), Vec3(i + 1, j, 0), Vec3(i + 1, j + 1, 0), Vec3(i, j + 1, 0)}, 1.0, "face"});
  p.c.pairs.push_back(pr);
  Problem prob = make_problem(p.a, p.c);
  ASSERT_EQ(prob.constraints.size(), 1u);
  const auto& pts = prob.constraints[0].points;
  EXPECT_EQ(pts.size(), kMaxConstraintPoints);
  for (const Vec3& c : {Vec3(0, 0, 0), Vec3(10, 0, 0), Vec3(0, 10, 0), Vec3(10, 10, 0)})
    EXPECT_TRUE(std::any_of(pts.begin(), pts.end(), [&](const Vec3& q) { return (q - c).norm() < 1e-9; })) << c.transpose();
  std::set<std::tuple<double, double, double>> distinct;
  for (const Vec3& q : pts) distinct.insert({q.x(), q.y(), q.z()});
  EXPECT_EQ(distinct.size(), pts.size());
}

// ================================================================== the planner's motions (issue 12)
namespace {

bool no_turn(const Pose& p) { return std::fabs(std::fabs(p.rotation.w()) - 1) < 1e-12; }
bool about_z(const Pose& p) { return (p.rotation * Vec3::UnitZ() - Vec3::UnitZ()).norm() < 1e-9; }
bool quarter_z(const Pose& p) { return about_z(p) && std::fabs((p.rotation * Vec3::UnitX()).x()) < 1e-9; }

// Part b rests on part a's top face z = 0 (normal +Z into b): the corners of b's footprint as the patch.
void rest_on(Product& p, int b, int a, double x0, double x1, double y0, double y1, double z = 0,
             Vec3 n = Vec3::UnitZ()) {
  int lo = std::min(a, b), hi = std::max(a, b);
  Patch q;
  q.normal = lo == b ? n : Vec3(-n);
  q.points = {Vec3(x0, y0, z), Vec3(x1, y0, z), Vec3(x1, y1, z), Vec3(x0, y1, z)};
  for (auto& pr : p.c.pairs)
    if (pr.a == lo && pr.b == hi) {
      pr.patches.push_back(q);
      return;
    }
  ContactPair pr;
  pr.a = lo;
  pr.b = hi;
  pr.a_name = p.a.parts[lo].name;
  pr.b_name = p.a.parts[hi].name;
  pr.patches.push_back(q);
  p.c.pairs.push_back(pr);
}

// A synthetic geometry: `free_segment(A, B)` says whether the moving set may go from pose A to pose B (the
// poses in insertion order); translations always hit (the relation), so only motions can split the product.
ExtendedCheck segment_world(int moving, int base, std::function<bool(const Pose&, const Pose&)> free_segment) {
  ExtendedCheck x = relation({{moving, {base}}, {base, {moving}}});
  x.motion.collisions = [=](const PartSet& m, const PartSet& s, const std::vector<Pose>& path) {
    std::vector<std::pair<int, int>> bad;
    for (std::size_t k = 0; k + 1 < path.size(); ++k)
      if (!free_segment(path[k], path[k + 1])) return std::vector<std::pair<int, int>>{{m.front(), s.front()}};
    return bad;
  };
  return x;
}

const Step* step_moving(const Plan& plan, const std::string& part) {
  for (const auto& s : plan.steps)
    if (std::find(s.moving.begin(), s.moving.end(), part) != s.moving.end()) return &s;
  return nullptr;
}

// A bar 16 x 4 x 2 on a slab under a lid with a slot across it: it lifts out only after a quarter turn
// about the vertical through its centre (turning in place is free; lifting is free only turned).
Product bar_on_slab() {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("slab", box_mesh({-20, -20, -5}, {20, 20, 0}));
  p.add("bar", box_mesh({-8, -2, 0}, {8, 2, 2}));
  rest_on(p, 1, 0, -8, 8, -2, 2);
  return p;
}
bool bar_segment(const Pose& A, const Pose& B) {
  bool in_place = about_z(A) && about_z(B) && A.translation.norm() < 1e-9 && B.translation.norm() < 1e-9;
  bool lift = quarter_z(A) && quarter_z(B) && A.translation.head<2>().norm() < 1e-9 &&
              B.translation.head<2>().norm() < 1e-9 && A.translation.z() >= -1e-9 && B.translation.z() >= -1e-9;
  return in_place || lift;
}

// A slider 4 x 2 x 1 in an L channel under a lid: along +X up to 10 mm (the corner), then out along +Y.
Product slider_in_channel() {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("channel", box_mesh({-10, -10, -2}, {20, 30, 3}));
  p.add("slider", box_mesh({-2, -1, 0}, {2, 1, 1}));
  rest_on(p, 1, 0, -2, 2, -1, 1, 0, Vec3::UnitZ());     // floor
  rest_on(p, 1, 0, -2, 2, -1, 1, 1, -Vec3::UnitZ());    // lid
  Patch wall;   // the channel's side walls y = -1 (normal +Y) and y = 1 (normal -Y)
  for (double y : {-1.0, 1.0}) {
    wall.normal = y * Vec3::UnitY();   // pair (channel, slider): from the slider into the channel
    wall.points = {Vec3(-2, y, 0), Vec3(2, y, 0), Vec3(2, y, 1), Vec3(-2, y, 1)};
    p.c.pairs[0].patches.push_back(wall);
  }
  return p;
}
bool slider_segment(const Pose& A, const Pose& B) {
  if (!no_turn(A) || !no_turn(B)) return false;
  const Vec3 &a = A.translation, &b = B.translation;
  bool leg1 = a.tail<2>().norm() < 1e-9 && b.tail<2>().norm() < 1e-9 && std::min(a.x(), b.x()) >= -0.5 &&
              std::max(a.x(), b.x()) <= 10 + 1e-9;
  bool leg2 = std::fabs(a.x() - b.x()) < 1e-9 && std::fabs(a.x() - 10) <= 0.5 && std::fabs(a.z()) < 1e-9 &&
              std::fabs(b.z()) < 1e-9 && a.y() >= -1e-9 && b.y() >= -1e-9;
  return leg1 || leg2;
}

}  // namespace

TEST(NdbgMotions, BarLeavesByAQuarterTurnThenUp) {
  Product p = bar_on_slab();
  Problem pr = make_problem(p.a, p.c);
  // Translations only: infeasible (each part hits the other along every direction).
  // Translations only: never complete (each part hits the other along every direction; the search proves
  // it or stops at its budget of extended checks).
  EXPECT_NE(plan_assembly(pr, Hooks{}, relation({{1, {0}}, {0, {1}}}), quiet()).status, "complete");
  Plan none = plan_assembly(pr, Hooks{}, segment_world(1, 0, bar_segment), quiet());
  ASSERT_EQ(none.status, "complete") << (none.locked.empty() ? "" : none.locked[0].reason);
  const Step* st = step_moving(none, "bar");
  ASSERT_NE(st, nullptr);
  EXPECT_EQ(st->motion, "rotation");
  // [out, the quarter turn, ..., the identity]: the turn is recorded through its checked poses (at most 5
  // degrees apart), each about the vertical through the bar's centre, the angles falling to 0.
  ASSERT_GE(st->path.size(), 3u);
  EXPECT_TRUE(quarter_z(st->path.front()));
  EXPECT_GT(st->path.front().translation.z(), 2.0);   // out above the slab
  EXPECT_NEAR(std::fabs(Eigen::AngleAxisd(st->path[1].rotation).angle()), M_PI / 2, 1e-9);
  for (std::size_t k = 2; k < st->path.size(); ++k) {
    const Pose& q = st->path[k];
    EXPECT_TRUE(about_z(q) && q.translation.norm() < 1e-9) << k;
    EXPECT_LE(turn_between(q.rotation, st->path[k - 1].rotation), M_PI / 36 + 1e-9) << k;
  }
  EXPECT_TRUE(parallel(st->insert_direction, -Vec3::UnitZ())) << st->insert_direction.transpose();
  EXPECT_TRUE(no_turn(st->path.back()) && st->path.back().translation.norm() < 1e-12);
  // The exact checks are budgeted: with 1 of them (the turn) the search stops short, and says so (partial).
  PlanSettings few = quiet();
  few.max_motion_checks = 1;
  Plan cut = plan_assembly(pr, Hooks{}, segment_world(1, 0, bar_segment), few);
  EXPECT_EQ(cut.status, "partial");
  EXPECT_TRUE(has_limit(cut, "motion checks"));
  expect_status_invariants(cut, pr, "motion checks cut");
}

TEST(NdbgMotions, SliderLeavesByTwoLegs) {
  Product p = slider_in_channel();
  Problem pr = make_problem(p.a, p.c);
  EXPECT_NE(plan_assembly(pr, Hooks{}, relation({{1, {0}}, {0, {1}}}), quiet()).status, "complete");
  ExtendedCheck x = segment_world(1, 0, slider_segment);
  x.detail = [](int, int, const Vec3& d, double& dist, Vec3& at) {   // where the first leg meets the channel
    dist = d.x() > 0.5 ? 10 : d.x() < -0.5 ? 0.5 : 0;
    at = Vec3::Zero();
    return true;
  };
  Plan plan = plan_assembly(pr, Hooks{}, x, quiet());
  ASSERT_EQ(plan.status, "complete") << (plan.locked.empty() ? "" : plan.locked[0].reason);
  const Step* st = step_moving(plan, "slider");
  ASSERT_NE(st, nullptr);
  EXPECT_EQ(st->motion, "path");
  ASSERT_EQ(st->path.size(), 3u);
  EXPECT_TRUE((st->path[1].translation - Vec3(10, 0, 0)).norm() < 1e-9) << st->path[1].translation.transpose();
  EXPECT_NEAR(st->path[0].translation.x(), 10, 1e-9);
  EXPECT_GT(st->path[0].translation.y(), 30 - 1 + 1);   // out of the channel's box (y up to 30)
  EXPECT_TRUE(parallel(st->insert_direction, -Vec3::UnitX())) << st->insert_direction.transpose();   // the last leg
}

TEST(NdbgMotions, KeyLeavesOnlyByAGeneralPath) {
  Product p = bar_on_slab();
  Problem pr = make_problem(p.a, p.c);
  Pose a, b, c;
  a.translation = {0, 0, 30};
  b.translation = {5, 0, 5};
  b.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Vec3::UnitX()));
  c.translation = {5, 0, 0};
  std::vector<Pose> known = {a, b, c, Pose{}};
  auto same = [](const std::vector<Pose>& x, const std::vector<Pose>& y) {
    if (x.size() != y.size()) return false;
    for (std::size_t k = 0; k < x.size(); ++k)
      if ((x[k].translation - y[k].translation).norm() > 1e-12 || x[k].rotation.angularDistance(y[k].rotation) > 1e-12)
        return false;
    return true;
  };
  ExtendedCheck x = relation({{1, {0}}, {0, {1}}});
  x.motion.collisions = [&](const PartSet& m, const PartSet& s, const std::vector<Pose>& path) {
    return same(path, known) ? std::vector<std::pair<int, int>>{} : std::vector<std::pair<int, int>>{{m[0], s[0]}};
  };
  std::vector<double> budgets;
  x.motion.find_path = [&](const PartSet& m, const PartSet&, double budget, std::vector<Pose>& path, std::string&) {
    budgets.push_back(budget);
    if (m != PartSet{1}) return false;
    path = known;
    return true;
  };
  Plan plan = plan_assembly(pr, Hooks{}, x, quiet());
  ASSERT_EQ(plan.status, "complete") << (plan.locked.empty() ? "" : plan.locked[0].reason);
  const Step* st = step_moving(plan, "bar");
  ASSERT_NE(st, nullptr);
  EXPECT_EQ(st->motion, "path");
  EXPECT_TRUE(same(st->path, known));
  EXPECT_TRUE(parallel(st->insert_direction, -Vec3::UnitX()));   // the last leg: (5, 0, 0) -> (0, 0, 0)
  ASSERT_FALSE(budgets.empty());
  for (double b : budgets) EXPECT_LE(b, 2.0);
  // The query spends its budget: the plan is partial and `limits` says so; "no path": not complete either,
  // and no limit of the path queries.
  for (std::string why : {"budget of 2 s spent", "no path"}) {
    ExtendedCheck y = x;
    y.motion.find_path = [why](const PartSet&, const PartSet&, double, std::vector<Pose>&, std::string& w) {
      w = why;
      return false;
    };
    Plan q = plan_assembly(pr, Hooks{}, y, quiet());
    EXPECT_EQ(q.status, why == "no path" ? q.status : "partial") << why;
    EXPECT_NE(q.status, "complete") << why;
    EXPECT_EQ(has_limit(q, "path queries"), why != "no path") << why;
    expect_status_invariants(q, pr, why);
  }
}

// rules.allowed_directions bind every motion (a user found a forbidden translation relabelled "path"): the
// step's insertion direction (a rotation's straight leg, a two-leg or general path's arrival) must be
// allowed; with the direction each motion needs allowed, the same plans come out.
TEST(NdbgMotions, AllowedDirectionsBindRotationsAndPaths) {
  auto only = [](Vec3 insert) {
    Hooks h;
    h.allowed_insertion = [insert](const Vec3& d) { return d.normalized().dot(insert.normalized()) > std::cos(5 * M_PI / 180); };
    return h;
  };
  Product bar = bar_on_slab(), slider = slider_in_channel();
  Problem pb = make_problem(bar.a, bar.c), ps = make_problem(slider.a, slider.c);
  ExtendedCheck turn = segment_world(1, 0, bar_segment), legs = segment_world(1, 0, slider_segment);
  legs.detail = [](int, int, const Vec3& d, double& dist, Vec3& at) {
    dist = d.x() > 0.5 ? 10 : d.x() < -0.5 ? 0.5 : 0;
    at = Vec3::Zero();
    return true;
  };
  struct Case { const char* label; const Problem& pr; const ExtendedCheck& x; Vec3 needs; const char* mover; };
  for (const Case& c : {Case{"quarter turn", pb, turn, -Vec3::UnitZ(), "bar"}, Case{"two legs", ps, legs, -Vec3::UnitX(), "slider"}}) {
    SCOPED_TRACE(c.label);
    Hooks ok = only(c.needs), other = only(Vec3(0, 1, 0));
    Plan yes = plan_assembly(c.pr, ok, c.x, quiet());
    ASSERT_EQ(yes.status, "complete") << (yes.locked.empty() ? "" : yes.locked[0].reason);
    const Step* st = step_moving(yes, c.mover);
    ASSERT_NE(st, nullptr);
    EXPECT_TRUE(parallel(st->insert_direction, c.needs)) << st->insert_direction.transpose();
    Plan no = plan_assembly(c.pr, other, c.x, quiet());
    EXPECT_NE(no.status, "complete");
    for (const Step& s : no.steps) EXPECT_TRUE(parallel(s.insert_direction, Vec3(0, 1, 0))) << s.insert_direction.transpose();
    expect_status_invariants(no, c.pr, c.label);
  }
  // A general path arriving along -X (its last leg (5, 0, 0) -> 0), offered whatever is asked: refused
  // when only -Z is allowed.
  Pose a, b;
  a.translation = {0, 0, 30};
  b.translation = {5, 0, 0};
  ExtendedCheck x = relation({{1, {0}}, {0, {1}}});
  auto known = [&](const std::vector<Pose>& p) {
    return p.size() == 3 && (p[0].translation - a.translation).norm() < 1e-12 &&
           (p[1].translation - b.translation).norm() < 1e-12 && p[2].translation.norm() < 1e-12;
  };
  x.motion.collisions = [&](const PartSet& m, const PartSet& st, const std::vector<Pose>& p) {
    return known(p) ? std::vector<std::pair<int, int>>{} : std::vector<std::pair<int, int>>{{m[0], st[0]}};
  };
  x.motion.find_path = [&](const PartSet&, const PartSet&, double, std::vector<Pose>& path, std::string&) {
    path = {a, b, Pose{}};
    return true;
  };
  Plan free = plan_assembly(pb, only(-Vec3::UnitX()), x, quiet());
  EXPECT_EQ(free.status, "complete");
  Plan refused = plan_assembly(pb, only(-Vec3::UnitZ()), x, quiet());
  EXPECT_NE(refused.status, "complete");
  EXPECT_TRUE(refused.steps.empty());
}

// Search::proven (issue 24; docs/plan-json.md "Which reasons prove and which only report"): the bar on its
// slab, whose every translation hits and every motion check collides, with the translation search cut
// short (1 extended check). A path query answering "no path: bar is sealed in slab" proves the two-unit
// node locked: infeasible, whatever the cut, its reason the proof. A query that spent its budget proves
// nothing: partial, the limit named. A "no path" that is no seal proof (here: a shortened path that
// collides) is not a proof either: with the cut, partial. A seal proof for one set of a three-unit node
// does not prove the node (other splits remain): partial.
TEST(NdbgMotions, OnlyASealProofOfTheOnlySplitProvesANodeLocked) {
  Product p = bar_on_slab();
  Problem pr = make_problem(p.a, p.c);
  auto world = [&](const std::string& answer) {
    ExtendedCheck x = segment_world(1, 0, [](const Pose&, const Pose&) { return false; });
    x.motion.find_path = [answer](const PartSet&, const PartSet&, double, std::vector<Pose>&, std::string& why) {
      why = answer;
      return false;
    };
    return x;
  };
  PlanSettings cut = quiet();
  cut.max_checks = 1;
  Plan sealed = plan_assembly(pr, Hooks{}, world("no path: bar is sealed in slab (its surfaces shut bar in)"), cut);
  EXPECT_EQ(sealed.status, "infeasible");
  ASSERT_EQ(sealed.locked.size(), 1u);
  EXPECT_NE(sealed.locked[0].reason.find("bar is sealed in slab"), std::string::npos) << sealed.locked[0].reason;
  EXPECT_EQ(sealed.locked[0].reason.find("the search stopped at its budget"), std::string::npos) << sealed.locked[0].reason;
  expect_status_invariants(sealed, pr, "sealed");
  Plan spent = plan_assembly(pr, Hooks{}, world("budget of 2 s spent (RRT-Connect in SE(3), 10 states)"), cut);
  EXPECT_EQ(spent.status, "partial");
  EXPECT_TRUE(has_limit(spent, "path queries"));
  ASSERT_EQ(spent.locked.size(), 1u);
  EXPECT_NE(spent.locked[0].reason.find("the search stopped at its budget"), std::string::npos) << spent.locked[0].reason;
  expect_status_invariants(spent, pr, "budget spent");
  Plan other = plan_assembly(pr, Hooks{}, world("no path: the shortened path collides (internal)"), cut);
  EXPECT_EQ(other.status, "partial");
  expect_status_invariants(other, pr, "no path, no proof");
  // Three parts in a row on the slab, each translation hitting the others: the set {bar} is proved sealed,
  // but the node has other splits, and the translation search was cut: partial.
  Product q = bar_on_slab();
  q.add("cap", box_mesh({-8, -2, 2}, {8, 2, 4}));
  rest_on(q, 2, 1, -8, 8, -2, 2, 2);
  Problem pq = make_problem(q.a, q.c);
  ExtendedCheck x3 = relation({{0, {1, 2}}, {1, {0, 2}}, {2, {0, 1}}});
  x3.motion.collisions = [](const PartSet& m, const PartSet& st, const std::vector<Pose>&) {
    return std::vector<std::pair<int, int>>{{m.front(), st.front()}};
  };
  x3.motion.find_path = [](const PartSet& m, const PartSet&, double, std::vector<Pose>&, std::string& why) {
    why = m == PartSet{1} ? "no path: bar is sealed in slab" : "budget of 2 s spent";
    return false;
  };
  Plan three = plan_assembly(pq, Hooks{}, x3, cut);
  EXPECT_EQ(three.status, "partial");
  expect_status_invariants(three, pq, "three units");
}

TEST(NdbgMotions, TranslationPlansAreUntouchedWhenMotionsAreWired) {
  // A product that translations solve: wiring motions (whose checks would refuse everything) changes nothing.
  Product p = stack3();
  Geometry g = geometry(p);
  Problem pr = make_problem(p.a, p.c);
  Plan plain = plan_assembly(pr, Hooks{}, g.check, quiet());
  Geometry g2 = geometry(p);   // its own sweep counters
  ExtendedCheck x = g2.check;
  int calls = 0;
  x.motion.collisions = [&](const PartSet& m, const PartSet& s, const std::vector<Pose>&) {
    ++calls;
    return std::vector<std::pair<int, int>>{{m[0], s[0]}};
  };
  Plan wired = plan_assembly(pr, Hooks{}, x, quiet());
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(to_json(wired).dump(), to_json(plain).dump());
  EXPECT_EQ(plain.status, "complete");
}

TEST(NdbgVerify, PathStepsAreReplayedAtTheToleranceResolution) {
  // A collision check that sweeps straight legs exactly but looks only at the poses of a turn, with a "wall"
  // one tolerance thick: verify's densified turn must land a pose inside it. Tolerance 0.01 mm; the moving
  // part's box reaches 100 mm from the origin.
  const double tol = 0.01;
  Plan plan;
  plan.status = "complete";
  Step st;
  st.index = 1;
  st.moving = {"key"};
  st.base = {"frame"};
  st.insert_direction = -Vec3::UnitZ();
  st.motion = "rotation";
  Pose up, turned;
  turned.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  up = turned;
  up.translation = {0, 0, 10};
  st.path = {up, turned, Pose{}};
  plan.steps = {st};
  plan.tree.children.resize(2);
  plan.tree.children[0].parts = {"frame"};
  plan.tree.children[1].parts = {"key"};
  plan.tree.step = 1;
  std::vector<std::string> names = {"frame", "key"};
  PairSweep sweep = [](int, int, const Vec3&, double&, Vec3&) { return false; };
  MotionReplay mr;
  mr.boxes = {Aabb{Vec3(-1, -1, -1), Vec3(1, 1, 1)}, Aabb{Vec3(99, -1, 0), Vec3(100, 0, 0)}};
  mr.tolerance = tol;
  auto wall = [&](std::function<bool(const Pose&)> inside) {
    mr.collisions = [inside](const std::vector<int>& m, const std::vector<int>& s, const std::vector<Pose>& path) {
      std::vector<Pose> probe = path;
      for (std::size_t k = 0; k + 1 < path.size(); ++k)   // a straight leg: swept (finely, here)
        if (path[k].rotation.angularDistance(path[k + 1].rotation) < 1e-12)
          for (int j = 1; j < 100000; ++j) {
            Pose q = path[k];
            q.translation += (path[k + 1].translation - path[k].translation) * (j / 100000.0);
            probe.push_back(q);
          }
      for (const auto& p : probe)
        if (inside(p)) return std::vector<std::pair<int, int>>{{m[0], s[0]}};
      return std::vector<std::pair<int, int>>{};
    };
    return verify_plan(plan, names, sweep, mr);
  };
  // No wall: clean, every rotation and path step replayed.
  VerifyReport clean = wall([](const Pose&) { return false; });
  EXPECT_TRUE(clean.violations.empty());
  EXPECT_EQ(clean.steps_checked, 1);
  // The lift is one straight leg; the turn: pi / 2 x 100 mm (the far corner's distance ~100.005) at tol / 2.
  EXPECT_GE(clean.path_poses, 2 + static_cast<long>(M_PI / 2 * 100 / (tol / 2)));
  EXPECT_LE(clean.path_poses, 3 + static_cast<long>(M_PI / 2 * 100.01 / (tol / 2)));
  EXPECT_TRUE(clean.notes.empty());
  // A wall across the lift, z in [4.321, 4.321 + tol]: caught.
  VerifyReport lift = wall([&](const Pose& p) { return p.translation.z() >= 4.321 && p.translation.z() <= 4.321 + tol; });
  ASSERT_EQ(lift.violations.size(), 1u);
  EXPECT_NE(lift.violations[0].find("step 1: key, moved along its rotation path (3 poses), hits frame"), std::string::npos)
      << lift.violations[0];
  // A wall across the turn: the far point (100 mm out) moves tol within [0.7, 0.7 + tol / 100] radians.
  VerifyReport turn = wall([&](const Pose& p) {
    double a = Eigen::AngleAxisd(p.rotation).angle();
    return p.translation.norm() < 1e-12 && a >= 0.7 && a <= 0.7 + tol / 100;
  });
  EXPECT_EQ(turn.violations.size(), 1u);
  // Without a path check the step cannot be replayed: a violation that says so.
  VerifyReport none = verify_plan(plan, names, sweep);
  ASSERT_EQ(none.violations.size(), 1u);
  EXPECT_NE(none.violations[0].find("cannot be replayed"), std::string::npos);
  // The planner's own plan of the bar (a quarter turn then up) replays clean in its synthetic world.
  Product p = bar_on_slab();
  Problem pr = make_problem(p.a, p.c);
  ExtendedCheck x = segment_world(1, 0, bar_segment);
  Plan bar = plan_assembly(pr, Hooks{}, x, quiet());
  MotionReplay br;
  br.collisions = x.motion.collisions;
  br.boxes = pr.boxes;
  br.tolerance = 0.01;
  VerifyReport vb = verify_plan(bar, {"slab", "bar"}, sweep, br);
  EXPECT_TRUE(vb.violations.empty()) << vb.violations.front();
  EXPECT_EQ(vb.steps_checked, 1);
}

// ================================================================== coaxial stacks (issue 22, item 4)
// Thirteen rings stacked on a hub along Z: ring k rests on ring k-1 (ring 1 on the hub's shoulder, normal +Z
// from the lower part into the upper), and each ring's bore fits the hub: one radial normal per facet,
// pointing from the hub into the ring. By hand: a ring's bore frees it only along +-Z (every direction with
// a component across Z runs into some facet), the shoulder and the ring below leave +Z; so the arrangement's
// only useful vertex is +Z (and -Z): the crossings of Z with the facets' circles are tangents ⟂ Z, blocked
// by the other facets, and the facets' normals themselves point into the hub's other side. The candidate
// directions are the six axes and, at most, one tangent pair (the representative of the shoulder's circle,
// whose every vertex is such a tangent): 8 at most, not the 2 x 13 x K tangents and normals of the raw
// arrangement. The plan: the rings come off the top one by one along +Z, i.e. go on in order along -Z.
// "exact": 360 facets per ring, normals exactly ⟂ Z; "tessellated": 24, 31, ... facets (a different count
// and phase per ring, as rotated copies of one part), axial noise of 2.5e-4 on the radial normals (the
// clutch's STEP tessellation) and weak edge contacts of a 45-degree chamfer at the bore.
namespace {
struct StackCase {
  const char* label;
  bool tessellated;
};

Product coaxial_stack(const StackCase& c, int rings) {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  int hub = p.add("hub", prism(5, 64, -10, 40));
  for (int k = 1; k <= rings; ++k) {
    int r = p.add("ring_" + std::to_string(k), prism(8, 48, 2.0 * (k - 1), 2.0 * k));
    p.touch(r, k == 1 ? hub : r - 1, Vec3::UnitZ());   // rests on the shoulder or the ring below
    int facets = c.tessellated ? 24 + 7 * (k - 1) : 360;
    double phase = c.tessellated ? 0.37 * k : 0;
    for (int f = 0; f < facets; ++f) {
      double a = phase + 2 * M_PI * (f + 0.5) / facets;
      double tilt = c.tessellated ? ((f * 7 + k) % 5 - 2) * 1.25e-4 : 0;   // within +-2.5e-4
      p.touch(r, hub, Vec3(std::cos(a), std::sin(a), tilt));
    }
    if (c.tessellated)
      for (int f = 0; f < 16; ++f) {   // chamfer at the bore's lower edge: edge contacts
        double a = phase + 2 * M_PI * f / 16;
        Vec3 n = Vec3(std::cos(a), std::sin(a), 1).normalized();
        for (auto& q : p.c.pairs)
          if (q.a == std::min(r, hub) && q.b == std::max(r, hub))
            q.patches.push_back({q.a == r ? n : Vec3(-n), {}, 0.0, "edge"});
      }
  }
  return p;
}
}  // namespace

TEST(NdbgCoaxialStack, CollapsesToTheAxisAndPlansAlongIt) {
  for (const StackCase& c : {StackCase{"exact", false}, StackCase{"tessellated", true}}) {
    SCOPED_TRACE(c.label);
    const int rings = 13;
    Product p = coaxial_stack(c, rings);
    Problem pr = make_problem(p.a, p.c);
    ASSERT_GT(pr.normals.size(), static_cast<std::size_t>(rings * 24)) << "the stack floods the clusters";
    std::vector<int> all(pr.constraints.size());
    for (std::size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
    auto dirs = candidate_directions(pr, all);
    EXPECT_LE(dirs.size(), 8u);
    int up = 0, down = 0, off_plane = 0;
    for (const auto& d : dirs) {
      if (parallel(d, Vec3::UnitZ())) ++up;
      if (parallel(d, -Vec3::UnitZ())) ++down;
      bool axis = std::fabs(std::fabs(d.x()) + std::fabs(d.y()) + std::fabs(d.z()) - 1) < 1e-9;
      if (!axis && std::fabs(d.z()) > 1e-3) ++off_plane;   // anything else is a tangent, ⟂ Z
    }
    EXPECT_EQ(up, 1);
    EXPECT_EQ(down, 1);
    EXPECT_EQ(off_plane, 0);
    // The plan: ring 1 first, ring 13 last, each along -Z; the search builds few DBGs.
    Plan plan = plan_assembly(pr, Hooks{}, relation({}), quiet());
    ASSERT_EQ(plan.status, "complete");
    ASSERT_EQ(plan.steps.size(), static_cast<std::size_t>(rings));
    for (int k = 0; k < rings; ++k) {
      EXPECT_EQ(plan.steps[k].moving, std::vector<std::string>{"ring_" + std::to_string(k + 1)});
      EXPECT_TRUE(parallel(plan.steps[k].insert_direction, -Vec3::UnitZ())) << "step " << k + 1;
    }
    EXPECT_LE(plan.directions_evaluated, 8L * (rings + 1));
  }
}

// ------------------------------------------------------------------ insertions (issue 22)
// A pin sunk 1 mm into a block from above, recorded in contacts.json as inserted along -Z: it is not
// joined; the block blocks it along every direction but its way out (+Z), and the plan puts it in as a
// step along -Z. The same overlap with no insertion recorded joins the two into one part: a complete plan
// of no steps, with the note.
TEST(NdbgInsertions, RecordedInsertionIsAStepNotAJoint) {
  Product p;
  p.a.tolerance = p.c.tolerance = 0.01;
  p.add("block", box_mesh({0, 0, 0}, {10, 10, 5}));
  p.add("pin", box_mesh({4, 4, 4}, {6, 6, 12}));
  Interference in;
  in.a = 0;
  in.b = 1;
  in.a_name = "block";
  in.b_name = "pin";
  in.depth = 1;
  in.at = Vec3(5, 5, 4.5);
  in.inserted = 1;
  in.direction = -Vec3::UnitZ();
  p.c.interferences.push_back(in);
  Problem pr = make_problem(p.a, p.c);
  EXPECT_EQ(pr.unit[1], 1);
  EXPECT_EQ(pr.constraints.size(), 5u);
  for (const Vec3& d : std::vector<Vec3>{Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitZ(), Vec3(1, 0, 1).normalized()})
    EXPECT_EQ(infinitesimal_dbg(pr, d)[1], (std::vector<int>{0})) << d.transpose();
  EXPECT_TRUE(infinitesimal_dbg(pr, Vec3::UnitZ())[1].empty());
  Geometry g = geometry(p);
  Hooks hooks;
  hooks.precedence = {{0, 1}};   // the plan stage's order: the host first
  Plan plan = plan_assembly(pr, hooks, g.check, quiet());
  ASSERT_EQ(plan.status, "complete");
  ASSERT_EQ(plan.steps.size(), 1u);
  EXPECT_EQ(plan.steps[0].moving, (std::vector<std::string>{"pin"}));
  EXPECT_TRUE(parallel(plan.steps[0].insert_direction, -Vec3::UnitZ())) << plan.steps[0].insert_direction.transpose();
  EXPECT_TRUE(plan.locked.empty());

  p.c.interferences[0].inserted = -1;
  Problem joined = make_problem(p.a, p.c);
  EXPECT_EQ(joined.unit[1], 0);
  Plan one = plan_assembly(joined, Hooks{}, g.check, quiet());
  EXPECT_EQ(one.status, "complete");
  EXPECT_TRUE(one.steps.empty());
  ASSERT_EQ(one.locked.size(), 1u);
  EXPECT_NE(one.locked[0].reason.find("block and pin interfere by 1 mm"), std::string::npos) << one.locked[0].reason;
  bool noted = false;
  for (const auto& w : one.warnings) noted |= w.find("one rigid unit") != std::string::npos;
  EXPECT_TRUE(noted);
}
