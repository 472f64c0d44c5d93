// Tests of pipeline/symmetry and pipeline/dfa: rotational symmetry of exact and tessellated shapes (cube,
// cylinder, hex prism, screw with a head, box with one chamfered corner) and the DFA index of a product
// classified by hand (a base, a cover of the same material, two screws).
#include "contacts/contacts.h"
#include "core/io.h"
#include "importers/import.h"
#include "pipeline/dfa.h"
#include "pipeline/dfa_questions.h"
#include "pipeline/symmetry.h"
#include "samples/slider_lid.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

using namespace asmplan;

namespace samples {
// gtest prints a variant by its name (test names and failure messages).
void PrintTo(const SliderLidVariant& v, std::ostream* os) { *os << v.spec.name; }
}  // namespace samples

namespace {

constexpr double kPi = 3.14159265358979323846;

// A convex polytope from its faces (vertex lists, any winding): fan triangles turned outward.
Mesh convex(const std::vector<Vec3>& v, const std::vector<std::vector<int>>& faces) {
  Mesh m;
  m.vertices = v;
  Vec3 c = Vec3::Zero();
  for (const auto& p : v) c += p;
  c /= static_cast<double>(v.size());
  for (const auto& f : faces)
    for (std::size_t k = 1; k + 1 < f.size(); ++k) {
      std::array<std::uint32_t, 3> t = {std::uint32_t(f[0]), std::uint32_t(f[k]), std::uint32_t(f[k + 1])};
      Vec3 n = (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]);
      if (n.dot(v[t[0]] - c) < 0) std::swap(t[1], t[2]);
      m.triangles.push_back(t);
    }
  return m;
}

Mesh box(Vec3 lo, Vec3 hi) {
  std::vector<Vec3> v;
  for (int k = 0; k < 8; ++k) v.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  return convex(v, {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}});
}

// The cube [0, l]^3 with the corner (l, l, l) cut by the plane x + y + z = 3l - c.
Mesh chamfered_cube(double l, double c) {
  std::vector<Vec3> v = {{0, 0, 0}, {l, 0, 0}, {0, l, 0}, {l, l, 0}, {0, 0, l}, {l, 0, l}, {0, l, l},
                         {l - c, l, l}, {l, l - c, l}, {l, l, l - c}};
  return convex(v, {{0, 1, 3, 2}, {0, 1, 5, 4}, {0, 2, 6, 4}, {1, 3, 9, 8, 5}, {2, 3, 9, 7, 6}, {4, 5, 8, 7, 6}, {7, 8, 9}});
}

// A solid of revolution about +Z: the profile (r, z) runs from the axis at the bottom to the axis at the
// top; `n` segments around (n = 6: a hexagonal prism).
Mesh revolve(const std::vector<std::pair<double, double>>& profile, int n) {
  Mesh m;
  std::vector<std::vector<std::uint32_t>> ring;
  for (const auto& [r, z] : profile) {
    std::vector<std::uint32_t> ids;
    if (r == 0) {
      ids.assign(n, static_cast<std::uint32_t>(m.vertices.size()));
      m.vertices.emplace_back(0, 0, z);
    } else
      for (int k = 0; k < n; ++k) {
        ids.push_back(static_cast<std::uint32_t>(m.vertices.size()));
        m.vertices.emplace_back(r * std::cos(2 * kPi * k / n), r * std::sin(2 * kPi * k / n), z);
      }
    ring.push_back(ids);
  }
  for (std::size_t i = 0; i + 1 < ring.size(); ++i)
    for (int k = 0; k < n; ++k) {
      auto a = ring[i][k], b = ring[i][(k + 1) % n], c = ring[i + 1][(k + 1) % n], d = ring[i + 1][k];
      if (a != b) m.triangles.push_back({a, b, c});
      if (c != d) m.triangles.push_back({a, c, d});
    }
  if (signed_volume(m) < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

Mesh cylinder(double r, double h, int n) { return revolve({{0, 0}, {r, 0}, {r, h}, {0, h}}, n); }
Mesh screw(int n) { return revolve({{0, 0}, {2, 0}, {2, 16}, {4, 16}, {4, 19}, {0, 19}}, n); }

// Each triangle split into four (a finer tessellation of the same shape).
Mesh subdivide(const Mesh& m) {
  Mesh o;
  o.vertices = m.vertices;
  for (const auto& t : m.triangles) {
    std::uint32_t base = static_cast<std::uint32_t>(o.vertices.size());
    for (int k = 0; k < 3; ++k) o.vertices.push_back(0.5 * (m.vertices[t[k]] + m.vertices[t[(k + 1) % 3]]));
    o.triangles.push_back({t[0], base, base + 2});
    o.triangles.push_back({base, t[1], base + 1});
    o.triangles.push_back({base + 2, base + 1, t[2]});
    o.triangles.push_back({base, base + 1, base + 2});
  }
  return o;
}

Rigid some_pose() {
  Rigid r = Rigid::Identity();
  r.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  r.translation() = Vec3(40, -25, 13);
  return r;
}

Mesh placed(Mesh m, const Rigid& r) {
  for (auto& v : m.vertices) v = r * v;
  return m;
}

struct SymCase {
  std::string label;
  Mesh mesh;
  Vec3 insertion;
  double alpha, beta;
};

std::vector<SymCase> sym_cases() {
  Mesh cube = box(Vec3(0, 0, 0), Vec3(10, 10, 10));
  Mesh cham = chamfered_cube(10, 2);
  std::vector<SymCase> c = {
      {"cube_exact", cube, Vec3(0, 0, -1), 90, 90},
      {"cube_subdivided", subdivide(subdivide(cube)), Vec3(0, 0, -1), 90, 90},
      {"cube_sideways", cube, Vec3(1, 0, 0), 90, 90},
      {"cylinder_24", cylinder(5, 20, 24), Vec3(0, 0, -1), 180, 0},
      {"cylinder_64", cylinder(5, 20, 64), Vec3(0, 0, 1), 180, 0},
      {"cylinder_sideways_48", cylinder(5, 20, 48), Vec3(1, 0, 0), 0, 180},
      {"hex_prism", cylinder(5, 20, 6), Vec3(0, 0, -1), 180, 60},
      {"hex_prism_subdivided", subdivide(cylinder(5, 20, 6)), Vec3(0, 0, -1), 180, 60},
      {"screw_32", screw(32), Vec3(0, 0, -1), 360, 0},
      {"screw_72", screw(72), Vec3(0, 0, -1), 360, 0},
      {"chamfered_box", cham, Vec3(0, 0, -1), 360, 360},
      {"chamfered_box_subdivided", subdivide(cham), Vec3(0, 0, -1), 360, 360},
      {"plate", box(Vec3(0, 0, 0), Vec3(40, 20, 3)), Vec3(0, 0, -1), 180, 180},
  };
  Rigid r = some_pose();   // the same shapes placed anywhere in the product frame
  for (const char* label : {"cube_exact", "hex_prism", "screw_32", "chamfered_box", "cylinder_24"})
    for (const auto& k : std::vector<SymCase>(c))
      if (k.label == label) c.push_back({k.label + "_placed", placed(k.mesh, r), r.linear() * k.insertion, k.alpha, k.beta});
  return c;
}

class Symmetry : public ::testing::TestWithParam<SymCase> {};

TEST_P(Symmetry, AlphaBetaAsCharted) {
  const SymCase& c = GetParam();
  SymmetryModel sm = symmetry_model(c.mesh);
  DfaSymmetry s = dfa_symmetry(sm, c.insertion);
  EXPECT_EQ(s.alpha, c.alpha) << c.label;
  EXPECT_EQ(s.beta, c.beta) << c.label;
}

INSTANTIATE_TEST_SUITE_P(Shapes, Symmetry, ::testing::ValuesIn(sym_cases()),
                         [](const auto& info) { return info.param.label; });

TEST(Symmetry, MassPropertiesOfABox) {
  MassProperties mp = mass_properties(box(Vec3(0, 0, 0), Vec3(4, 2, 1)));
  EXPECT_NEAR(mp.volume, 8, 1e-12);
  EXPECT_TRUE(mp.centroid.isApprox(Vec3(2, 1, 0.5), 1e-12));
  // Box a x b x c: I_x = m (b^2 + c^2) / 12 with m = 8.
  EXPECT_NEAR(mp.moments[0], 8 * (4 + 1) / 12.0, 1e-9);
  EXPECT_NEAR(mp.moments[1], 8 * (16 + 1) / 12.0, 1e-9);
  EXPECT_NEAR(mp.moments[2], 8 * (16 + 4) / 12.0, 1e-9);
}

TEST(Symmetry, SizeAndThickness) {
  // A plate 40 x 20 x 3: size 40, thickness 3. A rod of diameter 10, length 20: thickness is its radius.
  DfaSymmetry plate = dfa_symmetry(symmetry_model(box(Vec3(0, 0, 0), Vec3(40, 20, 3))), Vec3(0, 0, -1));
  EXPECT_NEAR(plate.size, 40, 1e-9);
  EXPECT_NEAR(plate.thickness, 3, 1e-9);
  EXPECT_FALSE(plate.cylindrical);
  DfaSymmetry rod = dfa_symmetry(symmetry_model(cylinder(5, 20, 64)), Vec3(0, 0, -1));
  EXPECT_NEAR(rod.size, 20, 1e-9);
  EXPECT_NEAR(rod.thickness, 5, 1e-9);
  EXPECT_TRUE(rod.cylindrical);
  // A disc (diameter 10 > length 2) keeps the box's shortest side.
  DfaSymmetry disc = dfa_symmetry(symmetry_model(cylinder(5, 2, 64)), Vec3(0, 0, -1));
  EXPECT_NEAR(disc.thickness, 2, 1e-9);
  EXPECT_FALSE(disc.cylindrical);
}

}  // namespace

namespace {

// ---------------------------------------------------------------- the DFA index on hand-made products

Patch face(const Vec3& n) {
  Patch q;
  q.normal = n.normalized();
  q.points = {Vec3::Zero()};
  q.area = 1;
  return q;
}

// Adds a contact pair: `normals` point from b into a (a may leave b along them). Keeps pairs sorted by (a, b).
void touch(ContactSet& c, const Assembly& a, const std::string& x, const std::string& y, std::vector<Vec3> normals) {
  ContactPair pr;
  pr.a = a.find(x), pr.b = a.find(y);
  pr.a_name = x, pr.b_name = y;
  if (pr.a > pr.b) {
    std::swap(pr.a, pr.b), std::swap(pr.a_name, pr.b_name);
    for (auto& n : normals) n = -n;
  }
  for (const auto& n : normals) pr.patches.push_back(face(n));
  c.pairs.push_back(pr);
  std::sort(c.pairs.begin(), c.pairs.end(), [](const auto& u, const auto& v) { return std::make_pair(u.a, u.b) < std::make_pair(v.a, v.b); });
}

// Radial normals pointing outward from an axis along z: a part around a shaft may leave it along them.
std::vector<Vec3> radial(int n = 8) {
  std::vector<Vec3> v;
  for (int k = 0; k < n; ++k) v.emplace_back(std::cos(2 * kPi * k / n), std::sin(2 * kPi * k / n), 0);
  return v;
}
std::vector<Vec3> negated(std::vector<Vec3> v) {
  for (auto& n : v) n = -n;
  return v;
}

Step step(int index, std::vector<std::string> moving, std::vector<std::string> base, Vec3 d, std::string fastener = "") {
  Step s;
  s.index = index, s.moving = std::move(moving), s.base = std::move(base), s.insert_direction = d, s.fastener = fastener;
  return s;
}

Mesh moved(Mesh m, const Vec3& t) {
  for (auto& v : m.vertices) v += t;
  return m;
}

// A base 60 x 40 x 10, a cover 60 x 40 x 5 on it, two screws (shaft 4 x 16, head 8 x 3) through the cover
// into the base, all from above (-Z), all steel.
struct ScrewedCover {
  Assembly a;
  ContactSet c;
  Plan p;
  std::vector<Mesh> meshes;
};

ScrewedCover screwed_cover(const std::string& cover_material = "steel") {
  ScrewedCover s;
  for (const char* n : {"base", "cover", "screw_1", "screw_2"}) {
    Part part;
    part.id = static_cast<int>(s.a.parts.size());
    part.name = n;
    part.material = "steel";
    if (std::string(n).rfind("screw", 0) == 0) part.kind = "fastener";
    s.a.parts.push_back(part);
  }
  s.a.parts[1].material = cover_material;
  s.a.tolerance = 0.05;
  for (const char* n : {"screw_1", "screw_2"}) s.a.fasteners.push_back({n, {"cover", "base"}, "hex-key-3", "hex_socket", 4});
  s.meshes = {box(Vec3(0, 0, 0), Vec3(60, 40, 10)), box(Vec3(0, 0, 10), Vec3(60, 40, 15)),
              moved(screw(32), Vec3(15, 20, -1)), moved(screw(32), Vec3(45, 20, -1))};
  touch(s.c, s.a, "cover", "base", {Vec3(0, 0, 1)});          // the cover rests on the base
  for (const char* n : {"screw_1", "screw_2"}) {
    std::vector<Vec3> in_cover = negated(radial());            // the shaft may leave its hole toward the axis
    in_cover.push_back(Vec3(0, 0, 1));                         // the head rests on the cover
    touch(s.c, s.a, n, "cover", in_cover);
    touch(s.c, s.a, n, "base", negated(radial()));
  }
  Vec3 down(0, 0, -1);
  s.p.steps = {step(1, {"cover"}, {"base"}, down), step(2, {"screw_1"}, {"base", "cover"}, down, "screw_1"),
               step(3, {"screw_2"}, {"base", "cover", "screw_1"}, down, "screw_2")};
  return s;
}

const DfaPart& row(const DfaResult& r, const std::string& name) {
  for (const auto& p : r.parts)
    if (p.name == name) return p;
  throw std::runtime_error("no DFA row " + name);
}

// A planner that assembles whatever it is given (question 2 then proves every merge combinable).
DfaOptions planner_says_complete() {
  DfaOptions o;
  o.replan = [](const Assembly&, const ContactSet&, const std::vector<Mesh>&) { return Plan{}; };
  return o;
}

TEST(Dfa, ScrewedCoverByHand) {
  ScrewedCover s = screwed_cover();
  DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes, builtin_dfa_table(), planner_says_complete());
  const DfaTable& t = builtin_dfa_table();
  // Base: the first part, essential. alpha 180 + beta 180 = 360: row 1; size 60, thickness 10: column 0.
  const DfaPart& base = row(r, "base");
  EXPECT_TRUE(base.essential);
  EXPECT_EQ(base.alpha, 180);
  EXPECT_EQ(base.beta, 180);
  EXPECT_EQ(base.handling_code, "10");
  EXPECT_EQ(base.insertion_code, "00");
  // Cover: same material, held by the screws it overlaps, combinable with the base (the planner says so): fails
  // all three. Not located across -Z (only the base face under it) and fastened later: held down, 08.
  const DfaPart& cover = row(r, "cover");
  EXPECT_FALSE(cover.essential);
  EXPECT_FALSE(cover.moves.yes);
  EXPECT_FALSE(cover.moves.assumed) << cover.moves.why;
  EXPECT_EQ(cover.combine_with, "base");
  EXPECT_FALSE(cover.material.yes);
  EXPECT_FALSE(cover.material.assumed);
  EXPECT_FALSE(cover.separate.yes);
  EXPECT_EQ(cover.handling_code, "10");
  EXPECT_EQ(cover.insertion_code, "08");
  // Screws: fasteners (no motion), steel, could be one piece with the cover: fail all three. alpha 360 + beta 0:
  // row 1; length 19 > 15, thickness = radius 4 > 2: column 0. Screwed, located by the holes: 38.
  for (const char* n : {"screw_1", "screw_2"}) {
    const DfaPart& sc = row(r, n);
    EXPECT_FALSE(sc.essential) << n;
    EXPECT_FALSE(sc.moves.assumed) << n;
    EXPECT_FALSE(sc.separate.yes) << n << ": " << sc.separate.why;
    EXPECT_EQ(sc.alpha, 360) << n;
    EXPECT_EQ(sc.beta, 0) << n;
    EXPECT_EQ(sc.handling_code, "10") << n;
    EXPECT_EQ(sc.insertion_code, "38") << n;
  }
  EXPECT_EQ(r.n_min, 1);
  EXPECT_TRUE(r.operations.empty());
  double total = 4 * t.handling.at("10") + t.insertion.at("00") + t.insertion.at("08") + 2 * t.insertion.at("38");
  EXPECT_NEAR(total, 4 * 1.5 + 1.5 + 6.5 + 2 * 6.0, 1e-12);   // 26 s with the table's times
  EXPECT_NEAR(r.total_time, total, 1e-9);
  EXPECT_NEAR(r.efficiency, 3.0 * 1 / total, 1e-9);
  // Suggestions: the two screws (grouped, 2 x 7.5 s), then the cover (8 s), then the base's symmetry.
  ASSERT_GE(r.suggestions.size(), 3u);
  EXPECT_EQ(r.suggestions[0].kind, "eliminate_part");
  EXPECT_EQ(r.suggestions[0].parts, (std::vector<std::string>{"screw_1", "screw_2"}));
  EXPECT_NEAR(r.suggestions[0].saves, 2 * (1.5 + 6.0), 1e-9);
  EXPECT_EQ(r.suggestions[1].parts, (std::vector<std::string>{"cover"}));
  EXPECT_NEAR(r.suggestions[1].saves, 1.5 + 6.5, 1e-9);
  EXPECT_EQ(r.suggestions[2].kind, "symmetry");
  EXPECT_NEAR(r.suggestions[2].saves, t.handling.at("10") - t.handling.at("00"), 1e-9);
  json j = dfa_to_json(r);
  EXPECT_EQ(j["n_min"], 1);
  EXPECT_EQ(j["parts"].size(), 4u);
  EXPECT_EQ(j["parts"][1]["moves"]["assumed"], false);
  EXPECT_EQ(j["parts"][1]["combine_with"], "base");
  EXPECT_EQ(j["combinable"], 3);   // the cover and the screws: E with them merged away is 3 s / (1.5 + 1.5) s
  EXPECT_NEAR(r.efficiency_if_merged, 1.0, 1e-9);
  EXPECT_EQ(j["unplaced"], 0);
  // A plan that stops before the screws (partial): they are charted as placed, and the index says it is an
  // estimate by counting them.
  ScrewedCover q = screwed_cover();
  q.p.status = "partial";
  q.p.steps.resize(1);
  DfaResult e = compute_dfa(q.a, q.c, q.p, q.meshes);
  EXPECT_EQ(e.unplaced, 2);
  EXPECT_EQ(row(e, "screw_1").insertion_code, "00");
  EXPECT_EQ(dfa_to_json(e)["unplaced"], 2);
}

TEST(Dfa, AnnotationsAnswerTheQuestions) {
  // A plastic cover passes (another material); a cover that moves passes; unknown materials are assumed.
  ScrewedCover s = screwed_cover("abs");
  DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes);
  EXPECT_TRUE(row(r, "cover").material.yes);
  EXPECT_TRUE(row(r, "cover").essential);
  EXPECT_EQ(r.n_min, 2);
  s = screwed_cover();
  s.a.parts[1].moves = true;
  EXPECT_TRUE(row(compute_dfa(s.a, s.c, s.p, s.meshes), "cover").essential);
  s = screwed_cover();
  s.a.parts[1].service = true;
  EXPECT_TRUE(row(compute_dfa(s.a, s.c, s.p, s.meshes), "cover").separate.yes);
  s = screwed_cover();
  for (auto& p : s.a.parts) p.material.clear();
  DfaResult u = compute_dfa(s.a, s.c, s.p, s.meshes);
  EXPECT_TRUE(row(u, "cover").material.assumed);
  EXPECT_FALSE(row(u, "cover").material.yes);
  EXPECT_EQ(u.n_min, 1);
}

TEST(Dfa, PartThatMustStaySeparate) {
  // A pin pressed down (-Z) into a base, then a collar slid on along +X into a groove of the base and of the
  // pin: one piece with the base it would block the pin; one piece with the pin it cannot come down (the
  // groove holds it), and the pin cannot come in sideways with it (its hole holds it).
  Assembly a;
  for (const char* n : {"base", "pin", "collar"}) {
    Part part;
    part.id = static_cast<int>(a.parts.size());
    part.name = n;
    part.material = "steel";
    a.parts.push_back(part);
  }
  a.tolerance = 0.05;
  ContactSet c;
  touch(c, a, "pin", "base", negated(radial()));
  touch(c, a, "collar", "base", {Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(-1, 0, 0)});
  touch(c, a, "collar", "pin", {Vec3(0, 0, 1), Vec3(0, 0, -1)});
  Plan p;
  p.steps = {step(1, {"pin"}, {"base"}, Vec3(0, 0, -1)), step(2, {"collar"}, {"base", "pin"}, Vec3(1, 0, 0))};
  std::vector<Mesh> meshes = {box(Vec3(0, 0, 0), Vec3(40, 40, 10)), moved(cylinder(3, 20, 24), Vec3(20, 20, 0)),
                              box(Vec3(10, 14, 12), Vec3(26, 26, 15))};
  DfaResult r = compute_dfa(a, c, p, meshes);
  EXPECT_FALSE(row(r, "pin").separate.yes) << row(r, "pin").separate.why;
  EXPECT_TRUE(row(r, "collar").separate.yes) << row(r, "collar").separate.why;
  EXPECT_EQ(r.n_min, 2);
  // The collar turns the product from -Z to +X: one reorientation (98).
  ASSERT_EQ(r.operations.size(), 1u);
  EXPECT_EQ(r.operations[0].code, "98");
  EXPECT_EQ(r.operations[0].step, 2);
}

TEST(Dfa, TableIsCompleteAndCited) {
  const DfaTable& t = builtin_dfa_table();
  EXPECT_EQ(t.handling.size(), 40u);     // rows 0-3 x columns 0-9
  for (const char* code : {"00", "02", "06", "08", "10", "12", "16", "18", "30", "31", "35", "38", "39", "40", "41",
                           "45", "48", "49", "98"})
    EXPECT_TRUE(t.insertion.count(code)) << code;
  EXPECT_NE(t.source.find("Boothroyd"), std::string::npos);
  EXPECT_DOUBLE_EQ(t.ideal_time, 3.0);
}

TEST(Symmetry, ChamferBelowTheToleranceReadsSymmetric) {
  // A corner chamfer of 0.2 on a cube of 10: the cut moves the corner by 0.2 / sqrt 3 = 0.115 mm, under the
  // tolerance 2 % of the radius (0.173 mm): charted as the cube (a DFA chart ignores features this small).
  DfaSymmetry s = dfa_symmetry(symmetry_model(chamfered_cube(10, 0.2)), Vec3(0, 0, -1));
  EXPECT_EQ(s.alpha, 90);
  EXPECT_EQ(s.beta, 90);
}

}  // namespace

namespace {

// A base, a wall standing on it (placed first), then a peg (located by its hole) and a block beside the wall.
struct Corner {
  Assembly a;
  ContactSet c;
  Plan p;
  std::vector<Mesh> meshes;
};

Corner corner() {
  Corner s;
  for (const char* n : {"base", "wall", "peg", "block"}) {
    Part part;
    part.id = static_cast<int>(s.a.parts.size());
    part.name = n;
    s.a.parts.push_back(part);
  }
  s.a.tolerance = 0.05;
  s.meshes = {box(Vec3(0, 0, 0), Vec3(100, 40, 10)), box(Vec3(0, 0, 10), Vec3(5, 40, 40)),
              moved(cylinder(3, 20, 32), Vec3(80, 20, 0)), box(Vec3(8, 10, 10), Vec3(20, 30, 15))};
  touch(s.c, s.a, "wall", "base", {Vec3(0, 0, 1)});
  touch(s.c, s.a, "peg", "base", negated(radial()));
  touch(s.c, s.a, "block", "base", {Vec3(0, 0, 1)});
  Vec3 down(0, 0, -1);
  s.p.steps = {step(1, {"wall"}, {"base"}, down), step(2, {"peg"}, {"base", "wall"}, down),
               step(3, {"block"}, {"base", "wall", "peg"}, down)};
  return s;
}

TEST(Dfa, InsertionCodesFromTheGeometryAndThePlan) {
  Corner s = corner();
  DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes);
  // The peg: located by its hole, nothing in its way: 00. The block: rests on the base without locating
  // features (02), and the wall rises 25 mm above it within reach of the hand: obstructed, 12.
  EXPECT_EQ(row(r, "peg").insertion_code, "00") << row(r, "peg").insertion_why;
  EXPECT_EQ(row(r, "block").insertion_code, "12") << row(r, "block").insertion_why;
  EXPECT_NE(row(r, "block").insertion_why.find("obstructed by wall"), std::string::npos);
  // The plan's stability check holds the peg after its step: holding down required, 06.
  s.p.steps[2].hold = {"peg"};
  r = compute_dfa(s.a, s.c, s.p, s.meshes);
  EXPECT_EQ(row(r, "peg").insertion_code, "06") << row(r, "peg").insertion_why;
  // A rotation into place makes the peg not easy to align: 02.
  s = corner();
  s.p.steps[1].motion = "rotation";
  r = compute_dfa(s.a, s.c, s.p, s.meshes);
  EXPECT_EQ(row(r, "peg").insertion_code, "02") << row(r, "peg").insertion_why;
  // The block fails all three questions (one piece with the base would do): its elimination is suggested.
  bool found = false;
  r = compute_dfa(s.a, s.c, s.p, s.meshes, builtin_dfa_table(), planner_says_complete());
  for (const auto& g : r.suggestions)
    found = found || (g.kind == "eliminate_part" && std::count(g.parts.begin(), g.parts.end(), "block"));
  EXPECT_TRUE(found) << row(r, "block").moves.why << " / " << row(r, "block").separate.why;
}

}  // namespace

namespace {

// ---------------------------------------------------------------- the minimum-part questions from the geometry

Mesh joined(const std::vector<Mesh>& ms) {
  Mesh o;
  for (const auto& m : ms) {
    auto base = static_cast<std::uint32_t>(o.vertices.size());
    o.vertices.insert(o.vertices.end(), m.vertices.begin(), m.vertices.end());
    for (const auto& t : m.triangles) o.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  return o;
}

Assembly named(const std::vector<std::string>& names, double tol) {
  Assembly a;
  for (const auto& n : names) {
    Part part;
    part.id = static_cast<int>(a.parts.size());
    part.name = n;
    a.parts.push_back(part);
  }
  a.tolerance = tol;
  return a;
}

struct Product {
  Assembly a;
  std::vector<Mesh> meshes;
  ContactSet c;
  Plan p;
};

Product with_contacts(Assembly a, std::vector<Mesh> meshes) {
  ContactSettings cs;
  cs.tolerance = a.tolerance;
  for (std::size_t k = 0; k < a.parts.size(); ++k) {
    a.parts[k].box = bounds(meshes[k]);
    a.parts[k].triangles = meshes[k].triangles.size(), a.parts[k].vertices = meshes[k].vertices.size();
  }
  Product s{a, meshes, find_contacts(a, meshes, cs), {}};
  return s;
}

// A base 80 x 40 with a channel x 25-55, y 14-26, z 5-15 closed by end stops (floor, walls and stops: boxes
// joined into one mesh, not a closed one), a slider x 25-(55 - gap) in it, a lid z 15-20 on top. `grow` moves
// the slider's faces outward (an overlap with the walls and lid) and `fine` subdivides every mesh twice.
Product slider(double gap, double grow, bool fine) {
  Assembly a = named({"base", "slider", "lid"}, 0.05);
  Mesh base = joined({box({0, 0, 0}, {80, 40, 5}), box({0, 0, 5}, {80, 14, 15}), box({0, 26, 5}, {80, 40, 15}),
                      box({0, 14, 5}, {25, 26, 15}), box({55, 14, 5}, {80, 26, 15})});
  std::vector<Mesh> m = {base, box({25, 14 - grow, 5 - grow}, {55 - gap, 26 + grow, 15 + grow}), box({0, 0, 15}, {80, 40, 20})};
  if (fine)
    for (auto& x : m) x = subdivide(subdivide(x));
  Product s = with_contacts(a, m);
  Vec3 down(0, 0, -1);
  s.p.steps = {step(1, {"slider"}, {"base"}, down), step(2, {"lid"}, {"base", "slider"}, down)};
  return s;
}

struct SlideCase {
  std::string label;
  double gap, grow;
  bool fine;
};

class SliderMoves : public ::testing::TestWithParam<SlideCase> {};

TEST_P(SliderMoves, BoundedTranslationWithItsRange) {
  const SlideCase& k = GetParam();
  Product s = slider(k.gap, k.grow, k.fine);
  DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes);
  const DfaPart& sl = row(r, "slider");
  EXPECT_TRUE(sl.moves.yes) << sl.moves.why;
  EXPECT_FALSE(sl.moves.assumed) << sl.moves.why;
  EXPECT_EQ(sl.motion.kind, "translation");
  EXPECT_NEAR(sl.motion.axis.x(), 1, 1e-6) << sl.moves.why;   // against the -X stop: it slides along +X only
  EXPECT_NEAR(sl.motion.range, k.gap, 0.2) << sl.moves.why;
  EXPECT_EQ(sl.motion.stopped_by, "base");
  EXPECT_NE(sl.moves.why.find("slides"), std::string::npos);
  EXPECT_TRUE(sl.essential);
  // Nothing holds the lid down: it leaves along +Z, so its "no" is assumed.
  EXPECT_FALSE(row(r, "lid").moves.yes);
  EXPECT_TRUE(row(r, "lid").moves.assumed) << row(r, "lid").moves.why;
}

INSTANTIATE_TEST_SUITE_P(Meshes, SliderMoves,
                         ::testing::Values(SlideCase{"exact", 5, 0, false}, SlideCase{"subdivided", 5, 0, true},
                                           SlideCase{"overlapping_0_03", 5, 0.03, false}, SlideCase{"long_travel", 20, 0, false}),
                         [](const auto& i) { return i.param.label; });

TEST(Dfa, SliderThatFillsItsChannelDoesNotMove) {
  // Gap 0.04 (under the tolerance) or a clearance of 0.5 (under the 1 mm clearance): stopped, not assumed.
  for (double gap : {0.04, 0.5}) {
    Product s = slider(gap, 0, false);
    DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes);
    const DfaPart& sl = row(r, "slider");
    EXPECT_FALSE(sl.moves.yes) << gap << ": " << sl.moves.why;
    EXPECT_FALSE(sl.moves.assumed) << gap << ": " << sl.moves.why;
  }
}

// A bearing ring (z 0-10, bore radius 3) and a shaft through it with a collar either side (z -5-0 and 10-15,
// radius 6): no translation, but a turn about Z. `n_shaft`, `n_bore`: facets around.
Product shaft(int n_shaft, int n_bore) {
  Assembly a = named({"bearing", "shaft"}, 0.05);
  Mesh ring = revolve({{3, 0}, {8, 0}, {8, 10}, {3, 10}, {3, 0}}, n_bore);
  Mesh sh = revolve({{0, -5}, {6, -5}, {6, 0}, {3, 0}, {3, 10}, {6, 10}, {6, 15}, {0, 15}}, n_shaft);
  Product s = with_contacts(a, {ring, sh});
  s.p.steps = {step(1, {"shaft"}, {"bearing"}, Vec3(0, 0, -1))};
  return s;
}

TEST(Dfa, ShaftTurnsInItsBearing) {
  for (auto [ns, nb] : std::vector<std::pair<int, int>>{{24, 24}, {48, 48}}) {
    Product s = shaft(ns, nb);
    DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes);
    const DfaPart& sh = row(r, "shaft");
    EXPECT_TRUE(sh.moves.yes) << ns << "/" << nb << ": " << sh.moves.why;
    EXPECT_FALSE(sh.moves.assumed);
    EXPECT_EQ(sh.motion.kind, "rotation") << sh.moves.why;
    EXPECT_NEAR(std::abs(sh.motion.axis.z()), 1, 1e-3) << sh.moves.why;
    EXPECT_GE(sh.motion.range, 90) << sh.moves.why;
  }
}

TEST(Dfa, MergeRenamesThePartEverywhere) {
  ScrewedCover s = screwed_cover();
  MergedProduct m = merge_parts(s.a, s.c, s.meshes, "cover", "base");
  ASSERT_EQ(m.a.parts.size(), 3u);
  EXPECT_EQ(m.a.find("cover"), -1);
  // The base 60 x 40 x 10 and the cover 60 x 40 x 5 on it: one closed solid, their union.
  EXPECT_NEAR(signed_volume(m.meshes[0]), 60 * 40 * 15, 1e-6);
  EXPECT_NEAR(bounds(m.meshes[0]).max.z(), 15, 1e-12);
  EXPECT_EQ(m.a.parts[0].triangles, m.meshes[0].triangles.size());
  // A mesh that is not a closed solid is kept side by side.
  Mesh open = s.meshes[1];
  open.triangles.pop_back();
  std::vector<Mesh> ms = {s.meshes[0], open, s.meshes[2], s.meshes[3]};
  EXPECT_EQ(merge_parts(s.a, s.c, ms, "cover", "base").meshes[0].triangles.size(),
            s.meshes[0].triangles.size() + open.triangles.size());
  EXPECT_EQ(m.a.fasteners[0].fastens, std::vector<std::string>{"base"});
  for (const auto& pr : m.c.pairs) {
    EXPECT_LT(pr.a, pr.b);
    EXPECT_EQ(pr.a_name, m.a.parts[pr.a].name);
    EXPECT_NE(pr.a_name, pr.b_name);
  }
  // screw_1 touched the cover (9 patches) and the base (8): one pair with the base, 17 patches, normals kept.
  const ContactPair& p = m.c.pairs[0];
  EXPECT_EQ(p.b_name, "screw_1");
  EXPECT_EQ(p.patches.size(), 17u);
}

// A product directory end to end: import, contacts, the plan stage, and the DFA with the planner asked.
DfaResult dfa_of_directory(const std::filesystem::path& dir, Plan* plan = nullptr) {
  namespace fs = std::filesystem;
  fs::path work = fs::temp_directory_path() / ("asmplan-dfa-" + std::to_string(::getpid()));
  ImportOptions io;
  io.product_dir = dir.string();
  io.verbosity = 0;
  ImportResult ir = import_product(io);
  Product s = with_contacts(ir.assembly, ir.meshes);
  s.p = plan_stage_replan((work / "plan").string(), 60)(s.a, s.c, s.meshes);
  if (plan) *plan = s.p;
  DfaOptions o;
  o.replan = plan_stage_replan((work / "merge").string(), 30);
  DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes, builtin_dfa_table(), o);
  fs::remove_all(work);
  return r;
}

// The slider-lid sample: N_min 3 (base; slider: moves; lid: must be separate), neither answer assumed.
TEST(Dfa, SliderLidSampleNeedsThreeParts) {
  Plan p;
  DfaResult r = dfa_of_directory(std::filesystem::path(ASMPLAN_SAMPLES) / "slider-lid", &p);
  ASSERT_EQ(p.status, "complete");
  const DfaPart &sl = row(r, "slider"), &lid = row(r, "lid");
  EXPECT_TRUE(sl.moves.yes) << sl.moves.why;
  EXPECT_FALSE(sl.moves.assumed);
  EXPECT_NEAR(sl.motion.range, 5, 0.2) << sl.moves.why;
  EXPECT_FALSE(lid.moves.yes) << lid.moves.why;
  EXPECT_FALSE(lid.moves.assumed) << lid.moves.why;   // held by the screws' heads and shanks
  EXPECT_TRUE(lid.separate.yes) << lid.separate.why;
  EXPECT_FALSE(lid.separate.assumed) << lid.separate.why;
  EXPECT_NE(std::find(lid.locked.begin(), lid.locked.end(), "slider"), lid.locked.end()) << lid.separate.why;
  EXPECT_TRUE(lid.combine_with.empty()) << lid.combine_with;   // separate: nothing to be one piece with
  for (const char* n : {"screw_1", "screw_2"}) {
    EXPECT_FALSE(row(r, n).essential) << n;
    EXPECT_EQ(row(r, n).combine_with, "lid") << row(r, n).separate.why;   // the part its head holds down
  }
  // The screws are congruent in congruent contacts: asked once (defect 10), the other takes that answer.
  EXPECT_EQ(row(r, "screw_2").separate.why.rfind("as for screw_1 (a congruent part in congruent contacts): ", 0), 0u)
      << row(r, "screw_2").separate.why;
  EXPECT_EQ(r.n_min, 3);
  EXPECT_EQ(r.replans, 1);     // the lid only: the screws are proven by the plan reordered
  EXPECT_EQ(r.reorders, 1);
  EXPECT_GE(r.efficiency_if_merged, r.efficiency);
}

// The answers do not depend on the machine's load (issue 25 defect 1): two runs give the same document; an
// interrupt (DfaOptions::stop) ends the planner runs on merged copies at once.
TEST(Dfa, SameAnswersOnEveryRunAndStopEndsTheReplans) {
  namespace fs = std::filesystem;
  fs::path work = fs::temp_directory_path() / ("asmplan-dfa-det-" + std::to_string(::getpid()));
  ImportOptions io;
  io.product_dir = (fs::path(ASMPLAN_SAMPLES) / "slider-lid").string();
  io.verbosity = 0;
  ImportResult ir = import_product(io);
  Product s = with_contacts(ir.assembly, ir.meshes);
  s.p = plan_stage_replan((work / "plan").string(), 60)(s.a, s.c, s.meshes);
  ASSERT_EQ(s.p.status, "complete");
  DfaOptions o;
  o.replan = plan_stage_replan((work / "merge").string(), 30);
  const std::string first = dfa_to_json(compute_dfa(s.a, s.c, s.p, s.meshes, builtin_dfa_table(), o)).dump();
  EXPECT_EQ(dfa_to_json(compute_dfa(s.a, s.c, s.p, s.meshes, builtin_dfa_table(), o)).dump(), first);
  int asked = 0;
  o.stop = [&asked] { return ++asked > 0; };
  o.replan = plan_stage_replan((work / "merge").string(), 30, o.stop);
  auto t0 = std::chrono::steady_clock::now();
  DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes, builtin_dfa_table(), o);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_EQ(r.replans, 0);
  EXPECT_GT(asked, 0);
  Plan none = plan_stage_replan((work / "merge").string(), 30, o.stop)(s.a, s.c, s.meshes);
  EXPECT_EQ(none.status, "partial");
  EXPECT_FALSE(fs::exists(work / "merge"));
  fs::remove_all(work);
}

// The variants of samples/slider_lid.h (other sizes, the channel along Y, flush heads, no annotations, a round
// slider, four screws modelled into their holes, a slider with 0.3 mm of play): the same answers, from the
// geometry, where the slider has room; a slider without room moves not, and then nothing must be separate.
class SliderLidVariants : public ::testing::TestWithParam<samples::SliderLidVariant> {};

TEST_P(SliderLidVariants, AnswersFromTheGeometry) {
  namespace fs = std::filesystem;
  const samples::SliderLidVariant& v = GetParam();
  fs::path root = fs::temp_directory_path() / ("asmplan-dfa-variant-" + std::to_string(::getpid()));
  samples::write_product(root, samples::slider_lid(v.spec));
  Plan p;
  DfaResult r = dfa_of_directory(root / v.spec.name, &p);
  fs::remove_all(root);
  ASSERT_EQ(p.status, "complete");
  const DfaPart &sl = row(r, "slider"), &lid = row(r, "lid");
  EXPECT_EQ(sl.moves.yes, v.slider_moves) << sl.moves.why;
  EXPECT_FALSE(sl.moves.assumed) << sl.moves.why;
  if (v.slider_moves) {
    EXPECT_EQ(sl.motion.kind, "translation") << sl.moves.why;
    EXPECT_NEAR(sl.motion.range, v.spec.puck ? v.spec.channel - v.spec.channel_width : v.spec.channel - v.spec.slider, 0.2)
        << sl.moves.why;
    EXPECT_NEAR(std::abs(v.spec.along_y ? sl.motion.axis.y() : sl.motion.axis.x()), 1, 1e-6) << sl.moves.why;
    EXPECT_TRUE(lid.separate.yes) << lid.separate.why;
    EXPECT_FALSE(lid.separate.assumed) << lid.separate.why;
    EXPECT_NE(std::find(lid.locked.begin(), lid.locked.end(), "slider"), lid.locked.end()) << lid.separate.why;
  } else {
    EXPECT_FALSE(sl.separate.yes) << sl.separate.why;
    EXPECT_FALSE(sl.separate.assumed) << sl.separate.why;
  }
  EXPECT_FALSE(lid.moves.yes) << lid.moves.why;
  for (const auto& d : r.parts)
    if (d.name.rfind("screw", 0) == 0) {
      EXPECT_TRUE(d.fastener) << d.name;
      EXPECT_FALSE(d.essential) << d.name;
    }
  EXPECT_EQ(r.n_min, v.n_min);
}

INSTANTIATE_TEST_SUITE_P(Specs, SliderLidVariants, ::testing::ValuesIn(samples::slider_lid_variants()),
                         [](const auto& i) {
                           std::string n;
                           for (char c : i.param.spec.name) n += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           return n;
                         });

// A planner that finds no plan for anything, counting its runs: only the plan reordered can prove a merge.
DfaOptions planner_says_infeasible(int& runs) {
  DfaOptions o;
  o.replan = [&runs](const Assembly&, const ContactSet&, const std::vector<Mesh>&) {
    ++runs;
    Plan q;
    q.status = "infeasible";
    q.locked.push_back({{"everything"}, "the test's planner"});
    return q;
  };
  return o;
}

TEST(Dfa, ReorderedPlanProvesCombinableWithoutThePlanner) {
  // The cover and the screws: each comes in with the part it merges into (the cover with the base, a screw
  // with the cover its head holds down), and every step of the plan still passes the sweeps.
  ScrewedCover s = screwed_cover();
  int runs = 0;
  DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes, builtin_dfa_table(), planner_says_infeasible(runs));
  EXPECT_EQ(runs, 0);
  EXPECT_EQ(r.reorders, 2);   // the cover and screw_1; screw_2, congruent in congruent contacts, takes its answer
  EXPECT_EQ(row(r, "cover").combine_with, "base") << row(r, "cover").separate.why;
  for (const char* n : {"screw_1", "screw_2"}) {
    EXPECT_FALSE(row(r, n).separate.yes) << n;
    EXPECT_FALSE(row(r, n).separate.assumed) << n;
    EXPECT_EQ(row(r, n).combine_with, "cover") << row(r, n).separate.why;
    EXPECT_NE(row(r, n).separate.why.find("comes in with cover"), std::string::npos) << row(r, n).separate.why;
  }
  // A cap over screw_1's head (box 12 x 12 x 3 around it, on the cover, placed last): one piece with the cover
  // it would come in before the screw, in the way of the tool that drives it; only the planner can tell.
  ScrewedCover k = screwed_cover();
  Part cap;
  cap.id = static_cast<int>(k.a.parts.size());
  cap.name = "cap";
  cap.material = "steel";
  k.a.parts.push_back(cap);
  k.meshes.push_back(box(Vec3(9, 14, 15), Vec3(21, 26, 18)));
  touch(k.c, k.a, "cap", "cover", {Vec3(0, 0, 1)});
  k.p.steps.push_back(step(4, {"cap"}, {"base", "cover", "screw_1", "screw_2"}, Vec3(0, 0, -1)));
  runs = 0;
  DfaResult kr = compute_dfa(k.a, k.c, k.p, k.meshes, builtin_dfa_table(), planner_says_infeasible(runs));
  EXPECT_EQ(runs, 1);
  EXPECT_NE(row(kr, "cap").separate.why.find("in the way of the tool that drives screw_1 at step 2"), std::string::npos)
      << row(kr, "cap").separate.why;
  EXPECT_EQ(row(kr, "screw_2").combine_with, "cover") << row(kr, "screw_2").separate.why;   // the cap is not its way
  // The lid over the slider: in place early it blocks the slider, and the base cannot come late (the slider
  // rests on it), so the planner is asked, and its "no plan" proves the lid separate.
  Product q = slider(5, 0, false);
  runs = 0;
  DfaResult l = compute_dfa(q.a, q.c, q.p, q.meshes, builtin_dfa_table(), planner_says_infeasible(runs));
  const DfaPart& lid = row(l, "lid");
  EXPECT_EQ(runs, 1);
  EXPECT_TRUE(lid.separate.yes) << lid.separate.why;
  EXPECT_FALSE(lid.separate.assumed) << lid.separate.why;
  EXPECT_NE(lid.separate.why.find("blocks slider at step 1"), std::string::npos) << lid.separate.why;
  EXPECT_EQ(l.n_min, 3);
}

TEST(Dfa, ColourIsAHintForTheMaterial) {
  ScrewedCover s = screwed_cover();
  for (auto& p : s.a.parts) p.material.clear();
  DfaOptions o = planner_says_complete();
  json j = {{"parts", {{{"name", "base"}, {"color", "#808080"}}, {{"name", "cover"}, {"color", {1.0, 0, 0}}},
                       {{"name", "screw_1"}, {"colour", {128, 128, 128}}}, {{"name", "screw_2"}, {"color", 7}}}}};
  o.colors = dfa_colors(j);
  EXPECT_EQ(o.colors.at("base"), "#808080");
  EXPECT_EQ(o.colors.at("cover"), "#ff0000");
  EXPECT_EQ(o.colors.at("screw_1"), "#808080");
  EXPECT_FALSE(o.colors.count("screw_2"));   // not a colour: left out
  EXPECT_TRUE(dfa_colors(json::array()).empty());
  DfaResult r = compute_dfa(s.a, s.c, s.p, s.meshes, builtin_dfa_table(), o);
  const DfaPart& cover = row(r, "cover");
  EXPECT_TRUE(cover.material.yes) << cover.material.why;
  EXPECT_TRUE(cover.material.hint);
  EXPECT_TRUE(cover.material.assumed);
  EXPECT_NE(cover.material.why.find("colour #ff0000 differs from #808080"), std::string::npos) << cover.material.why;
  EXPECT_TRUE(cover.essential);
  EXPECT_EQ(dfa_to_json(r)["parts"][1]["material"]["hint"], true);
  EXPECT_FALSE(row(r, "screw_1").material.yes);   // the colour of the base
  EXPECT_TRUE(row(r, "screw_1").material.hint);
  EXPECT_FALSE(row(r, "screw_2").material.hint);  // no colour: assumed, no hint
  EXPECT_TRUE(row(r, "screw_2").material.assumed);
  // A material, where there is one, answers, whatever the colours say.
  s.a.parts[0].material = s.a.parts[1].material = "steel";
  DfaResult m = compute_dfa(s.a, s.c, s.p, s.meshes, builtin_dfa_table(), o);
  EXPECT_FALSE(row(m, "cover").material.yes);
  EXPECT_FALSE(row(m, "cover").material.hint);
  EXPECT_FALSE(row(m, "cover").material.assumed);
}

}  // namespace
