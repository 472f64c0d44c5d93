// Tests of the constraints stage (paper, section 8): fastener detection by name and by shape, the tool
// library and tool matching, the tool-access predicate F(S), bindings for required subassemblies and tool
// uses, precedence cycles, allowed directions, and manifest errors. Synthetic scenes built in code, with
// answers derived by hand; end-to-end runs on the samples at the end of the file.
#include "constraints/access.h"
#include "constraints/constraints.h"
#include "constraints/fastener_shape.h"
#include "constraints/stability.h"
#include "contacts/contacts.h"
#include "tools/tool_library.h"
#include "core/error.h"
#include "core/io.h"

#include <gtest/gtest.h>
#include <thread>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <set>
#include <sys/wait.h>
#include <unistd.h>

using namespace asmplan;
using namespace asmplan::constraints;
namespace fs = std::filesystem;

namespace {

// ------------------------------------------------------------------ in-code meshes (outward, CCW)

void add_box(Mesh& m, Vec3 lo, Vec3 hi) {
  auto b = static_cast<std::uint32_t>(m.vertices.size());
  for (int k = 0; k < 8; ++k) m.vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  const std::uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                  {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (auto& t : f) m.triangles.push_back({b + t[0], b + t[1], b + t[2]});
}
Mesh box(Vec3 lo, Vec3 hi) { Mesh m; add_box(m, lo, hi); return m; }

// Closed prism about the z axis: n-gon of circumradius r from z0 to z1 (n = 6: a hexagon).
void add_prism(Mesh& m, double r, double z0, double z1, int n, Vec3 c = Vec3::Zero()) {
  auto b = static_cast<std::uint32_t>(m.vertices.size());
  for (int k = 0; k < n; ++k) {
    double a = 2 * M_PI * k / n;
    m.vertices.push_back(c + Vec3(r * std::cos(a), r * std::sin(a), z0));
    m.vertices.push_back(c + Vec3(r * std::cos(a), r * std::sin(a), z1));
  }
  m.vertices.push_back(c + Vec3(0, 0, z0));
  m.vertices.push_back(c + Vec3(0, 0, z1));
  std::uint32_t c0 = b + 2 * n, c1 = c0 + 1;
  for (int k = 0; k < n; ++k) {
    std::uint32_t i0 = b + 2 * k, i1 = i0 + 1, j0 = b + 2 * ((k + 1) % n), j1 = j0 + 1;
    m.triangles.push_back({i0, j0, j1});
    m.triangles.push_back({i0, j1, i1});
    m.triangles.push_back({c0, j0, i0});
    m.triangles.push_back({c1, i1, j1});
  }
}

// Closed ring about z: outer n_out-gon of radius ro, inner n_in-gon (the hole) of radius ri, z0 to z1.
void add_ring(Mesh& m, double ri, double ro, double z0, double z1, int n_out, int n_in = 0) {
  if (n_in <= 0) n_in = n_out;
  auto b = static_cast<std::uint32_t>(m.vertices.size());
  auto at = [](double r, int k, int n, double z) { double a = 2 * M_PI * k / n; return Vec3(r * std::cos(a), r * std::sin(a), z); };
  for (int k = 0; k < n_out; ++k) { m.vertices.push_back(at(ro, k, n_out, z0)); m.vertices.push_back(at(ro, k, n_out, z1)); }
  const std::uint32_t ib = b + 2 * n_out;
  for (int k = 0; k < n_in; ++k) { m.vertices.push_back(at(ri, k, n_in, z0)); m.vertices.push_back(at(ri, k, n_in, z1)); }
  auto O = [&](int k, int top) { return b + 2 * (k % n_out) + top; };
  auto I = [&](int k, int top) { return ib + 2 * (k % n_in) + top; };
  for (int k = 0; k < n_out; ++k) {   // outer wall, facing out
    m.triangles.push_back({O(k, 0), O(k + 1, 0), O(k + 1, 1)});
    m.triangles.push_back({O(k, 0), O(k + 1, 1), O(k, 1)});
  }
  for (int k = 0; k < n_in; ++k) {    // hole wall, facing the axis
    m.triangles.push_back({I(k, 0), I(k + 1, 1), I(k + 1, 0)});
    m.triangles.push_back({I(k, 0), I(k, 1), I(k + 1, 1)});
  }
  // Top (+z) and bottom (-z) annuli: zip the two polygons by angle.
  int i = 0, j = 0;
  while (i < n_out || j < n_in) {
    double ao = 2 * M_PI * (i + 1) / n_out, ai = 2 * M_PI * (j + 1) / n_in;
    if (j >= n_in || (i < n_out && ao <= ai)) {
      m.triangles.push_back({O(i, 1), O(i + 1, 1), I(j, 1)});
      m.triangles.push_back({O(i, 0), I(j, 0), O(i + 1, 0)});
      ++i;
    } else {
      m.triangles.push_back({O(i, 1), I(j + 1, 1), I(j, 1)});
      m.triangles.push_back({O(i, 0), I(j, 0), I(j + 1, 0)});
      ++j;
    }
  }
}

// A screw along +z: shank radius 2 (M4) from z0 to z0 + shank, head of radius 3.5 and height 4 on top;
// head_sides 24: round (socket head), 6: hexagonal.
Mesh screw(double z0, double shank, int head_sides = 24, Vec3 c = Vec3::Zero()) {
  Mesh m;
  add_prism(m, 2.0, z0, z0 + shank, 24, c);
  add_prism(m, 3.5, z0 + shank, z0 + shank + 4, head_sides, c);
  return m;
}

// A plate with a square hole of half-width h about the z axis: four boxes.
Mesh plate_with_hole(double half, double h, double z0, double z1) {
  Mesh m;
  add_box(m, {-half, -half, z0}, {-h, half, z1});
  add_box(m, {h, -half, z0}, {half, half, z1});
  add_box(m, {-h, -half, z0}, {h, -h, z1});
  add_box(m, {-h, h, z0}, {h, half, z1});
  return m;
}

Patch face_patch(Vec3 n, std::vector<Vec3> pts, double area) {
  Patch p;
  p.normal = n;
  p.points = std::move(pts);
  p.area = area;
  return p;
}

// The screw scene: base z in [0, 10], cover z in [10, 15] (both 40 x 40 with a hole for the M4 shank),
// a socket-head screw from z = 3 to 19 (head on the cover's top, z in [15, 19]), plus extra parts.
struct Scene {
  Assembly a;
  std::vector<Mesh> meshes;
  ContactSet contacts;
  int add(const std::string& name, Mesh m) {
    Part p;
    p.id = static_cast<int>(a.parts.size());
    p.name = name;
    p.box = bounds(m);
    p.volume = signed_volume(m);
    p.triangles = m.triangles.size();
    p.vertices = m.vertices.size();
    a.parts.push_back(p);
    meshes.push_back(std::move(m));
    return p.id;
  }
  void touch(int i, int j, Vec3 n = Vec3::UnitZ(), std::vector<Vec3> pts = {{0, 0, 0}}, double area = 1) {
    ContactPair c;
    c.a = std::min(i, j);
    c.b = std::max(i, j);
    c.a_name = a.parts[c.a].name;
    c.b_name = a.parts[c.b].name;
    c.patches.push_back(face_patch(n, std::move(pts), area));
    contacts.pairs.push_back(c);
    std::sort(contacts.pairs.begin(), contacts.pairs.end(), [](const ContactPair& x, const ContactPair& y) {
      return std::make_pair(x.a, x.b) < std::make_pair(y.a, y.b);
    });
  }
};

Scene screw_scene(const std::string& screw_name) {
  Scene s;
  s.a.name = "screwed";
  s.a.tolerance = 0.01;
  int base = s.add("base", plate_with_hole(20, 2, 0, 10));
  int cover = s.add("cover", plate_with_hole(20, 2, 10, 15));
  int sc = s.add(screw_name, screw(3, 12));
  s.touch(base, cover, Vec3::UnitZ(), {{-20, -20, 10}, {20, -20, 10}, {20, 20, 10}, {-20, 20, 10}}, 1600);
  s.touch(sc, cover);
  s.touch(sc, base);
  return s;
}

ndbg::PartSet all_parts(const Scene& s) {
  ndbg::PartSet S;
  for (const auto& p : s.a.parts) S.push_back(p.id);
  return S;
}

bool has(const std::string& text, const std::string& word) { return text.find(word) != std::string::npos; }

}  // namespace

// ----------------------------------------------------------------------------- names

TEST(ConstraintsNames, FastenerWordsAreWholeTokens) {
  struct Case { const char* name; const char* word; } cases[] = {
      {"Screw_M4x10", "screw"}, {"hexNut2", "nut"}, {"BOLT", "bolt"}, {"washers", "washer"},
      {"dowel-pin", "dowel"}, {"SHCS_M3x8", "shcs"}, {"Circlip", "circlip"}, {"studs", "stud"},
      {"rivet 3", "rivet"}, {"spring clip", "clip"}, {"locating_pin", "pin"},
      {"spindle", ""}, {"pinion", ""}, {"donut", ""}, {"base", ""}, {"cover plate", ""}, {"Boltzmann", ""},
  };
  for (const auto& c : cases) EXPECT_EQ(fastener_word(c.name), c.word) << c.name;
}

TEST(ConstraintsNames, TokensSplitAtCaseDigitsAndPunctuation) {
  EXPECT_EQ(name_tokens("HexNut_M4x10"), (std::vector<std::string>{"hex", "nut", "m", "4", "x", "10"}));
  EXPECT_EQ(name_tokens("SHCSBolt"), (std::vector<std::string>{"shcs", "bolt"}));
  EXPECT_EQ(head_hint("nut-3"), "hex");
  EXPECT_EQ(head_hint("torx screw"), "torx");
  EXPECT_EQ(head_hint("socket head cap screw"), "hex_socket");
  EXPECT_EQ(head_hint("screw"), "");
}

// ----------------------------------------------------------------------------- shape

TEST(ConstraintsShape, PrincipalAxesOfABox) {
  // Box 2 x 4 x 6: moments per unit density V/12 (b^2 + c^2): V = 48 -> 4*(16+36)=208, (4+36)*4=160, (4+16)*4=80.
  PrincipalAxes p = principal_axes(box({0, 0, 0}, {2, 4, 6}));
  EXPECT_NEAR(p.volume, 48, 1e-9);
  EXPECT_NEAR((p.centroid - Vec3(1, 2, 3)).norm(), 0, 1e-9);
  EXPECT_NEAR(p.moments[0], 80, 1e-6);
  EXPECT_NEAR(p.moments[1], 160, 1e-6);
  EXPECT_NEAR(p.moments[2], 208, 1e-6);
  EXPECT_NEAR(std::abs(p.axes.col(0).z()), 1, 1e-9);   // smallest moment about the long (z) axis
}

TEST(ConstraintsShape, Table) {
  struct Case {
    const char* label;
    Mesh mesh;
    bool axisymmetric, ring, has_head;
    Vec3 axis;        // expected (with a head: towards it)
    double size;      // nominal size
    const char* head;
  };
  Mesh nut; add_ring(nut, 2, 4, 0, 3.2, 6, 24);
  Mesh washer; add_ring(washer, 2.2, 4.5, 0, 0.8, 24);
  Mesh pin; add_prism(pin, 1.5, 0, 20, 24);
  Mesh upside = screw(0, 12);
  for (auto& v : upside.vertices) v = Vec3(v.x(), -v.y(), -v.z());   // head at -z
  std::vector<Case> cases;
  cases.push_back({"socket-head screw", screw(0, 12), true, false, true, Vec3::UnitZ(), 4, "hex_socket"});
  cases.push_back({"hex-head screw", screw(0, 12, 6), true, false, true, Vec3::UnitZ(), 4, "hex"});
  cases.push_back({"upside-down screw", upside, true, false, true, -Vec3::UnitZ(), 4, "hex_socket"});
  cases.push_back({"hex nut", nut, true, true, false, Vec3::UnitZ(), 4, "hex"});
  cases.push_back({"washer", washer, true, true, false, Vec3::UnitZ(), 4.4, "washer"});
  cases.push_back({"dowel pin", pin, true, false, false, Vec3::UnitZ(), 3, "pin"});
  cases.push_back({"plate", box({0, 0, 0}, {40, 30, 5}), false, false, false, Vec3::Zero(), 0, ""});
  cases.push_back({"square bar (isotropic inertia, not round)", box({0, 0, 0}, {10, 10, 40}), false, false, false, Vec3::Zero(), 0, ""});
  cases.push_back({"cube", box({0, 0, 0}, {10, 10, 10}), false, false, false, Vec3::Zero(), 0, ""});
  for (const auto& c : cases) {
    FastenerShape s = analyse_fastener_shape(c.mesh);
    ASSERT_TRUE(s.valid) << c.label;
    EXPECT_EQ(s.axisymmetric, c.axisymmetric) << c.label;
    if (!c.axisymmetric) continue;
    EXPECT_EQ(s.ring, c.ring) << c.label;
    EXPECT_EQ(s.has_head, c.has_head) << c.label;
    if (c.has_head) EXPECT_GT(s.axis.dot(c.axis), 0.999) << c.label;
    else EXPECT_GT(std::abs(s.axis.dot(c.axis)), 0.999) << c.label;
    EXPECT_NEAR(s.size, c.size, 0.05) << c.label;
    EXPECT_EQ(s.head, c.head) << c.label;
  }
}

// ----------------------------------------------------------------------------- tool library

TEST(ConstraintsTools, BuiltinLibraryHasEveryFamilyAndOver100Tools) {
  const ToolLibrary& lib = builtin_tool_library();
  EXPECT_GE(lib.tools.size(), 100u);
  std::set<std::string> families(lib.families.begin(), lib.families.end());
  for (const char* f : {"slotted", "phillips", "torx", "hex_key", "socket_wrench", "open_end_wrench", "nut_driver",
                        "pliers", "rivet_gun", "spot_weld_gun", "human_hand", "two_finger_gripper"})
    EXPECT_TRUE(families.count(f)) << f;
  std::set<std::string> names;
  for (const auto& t : lib.tools) {
    EXPECT_TRUE(names.insert(t.name).second) << t.name;
    EXPECT_FALSE(t.geometry.empty()) << t.name;
    EXPECT_FALSE(t.box.empty()) << t.name;
    EXPECT_GE(t.box.max.z(), 0) << t.name << ": the tool body lies at z >= 0";
  }
  const Tool* key = lib.find("hex-key-3");
  ASSERT_NE(key, nullptr);
  EXPECT_EQ(key->engage.mode, "recess");
  EXPECT_DOUBLE_EQ(key->engage.swing_deg, 60);
  ASSERT_EQ(key->geometry.size(), 2u);
  EXPECT_DOUBLE_EQ(key->geometry[1].to.x(), 63);     // long arm: "long" of the size row
  EXPECT_DOUBLE_EQ(key->geometry[0].from.z(), -2.4); // "-0.8*s" with s = 3
}

TEST(ConstraintsTools, Matching) {
  const ToolLibrary& lib = builtin_tool_library();
  struct Case { const char* head; double size; const char* first; } cases[] = {
      {"hex_socket", 4, "hex-key-3"}, {"hex_socket", 8, "hex-key-6"}, {"hex", 8, "socket-13"},
      {"hex", 10, "socket-16"}, {"phillips", 4, "phillips-PH2"}, {"torx", 5, "torx-T25"},
      {"slotted", 3, "slotted-4x0.8"}, {"rivet", 4, "rivet-gun-4"}, {"pin", 3, "pliers-needle-150"},
      {"washer", 8, "hand-small"}, {"washer", 30, "hand-medium"}, {"hex_socket", 3.9, "hex-key-3"}, {"spot_weld", 0, "spot-weld-gun-6-150"},
  };
  for (const auto& c : cases) {
    auto m = match_tools(lib, c.head, c.size);
    ASSERT_FALSE(m.empty()) << c.head << " " << c.size;
    EXPECT_EQ(m.front()->name, c.first) << c.head << " " << c.size;
  }
  EXPECT_TRUE(match_tools(lib, "hex_socket", 100).empty());
  EXPECT_EQ(match_tools(lib, "hex", 8).size(), 3u);   // socket, open-end, nut driver
}

TEST(ConstraintsTools, LoaderErrorsNameTheDefect) {
  auto doc = [](const std::string& family_body) {
    return std::string(R"({"format": "asmplan-tool-library", "version": 1, "families": [)") + family_body + "]}";
  };
  const std::string ok_fam =
      R"({"family": "k", "drives": ["hex_socket"], "engage": {"mode": "recess"}, "sizes": [{"label": "1", "s": 1}],
          "geometry": [{"shape": "cylinder", "radius": "s/2", "from": [0,0,0], "to": [0,0,"3*s"]}]})";
  EXPECT_EQ(parse_tool_library(doc(ok_fam), "t.json").tools.at(0).geometry.at(0).to.z(), 3);
  struct Case { std::string text, expect; } cases[] = {
      {"{", "not valid JSON"},
      {R"({"format": "x", "version": 1, "families": []})", "$.format"},
      {doc(R"({"family": "k", "drives": ["hex_socket"], "engage": {"mode": "recess"}, "sizes": [{"label": "1", "s": 1}],
               "geometry": [{"shape": "sphere", "radius": 1}]})"), "unknown shape"},
      {doc(R"({"family": "k", "drives": ["hex_socket"], "engage": {"mode": "recess"}, "sizes": [{"label": "1", "s": 1}],
               "geometry": [{"shape": "cylinder", "radius": "q/2", "from": [0,0,0], "to": [0,0,1]}]})"), "unknown parameter \"q\""},
      {doc(R"({"family": "k", "drives": ["hex_socket"], "engage": {"mode": "recess"}, "sizes": [{"label": "1", "s": 1}],
               "geometry": [{"shape": "cylinder", "radius": "s*(2", "from": [0,0,0], "to": [0,0,1]}]})"), "expected ')'"},
      {doc(R"({"family": "k", "drives": ["nail"], "engage": {"mode": "recess"}, "sizes": [{"label": "1"}],
               "geometry": [{"shape": "box", "min": [0,0,0], "max": [1,1,1]}]})"), "unknown head type \"nail\""},
      {doc(ok_fam + "," + ok_fam), "duplicate family"},
      {doc(R"({"family": "k", "drives": ["hex"], "engage": {"mode": "jaw", "approach": ["y"]}, "sizes": [{"label": "1"}],
               "geometry": [{"shape": "box", "min": [0,0,0], "max": [1,1,1]}]})"), "unknown approach \"y\""},
      {doc(R"({"family": "k", "drives": ["hex"], "engage": {"mode": "recess"}, "sizes": [{"label": "1"}, {"label": "1"}],
               "geometry": [{"shape": "box", "min": [0,0,0], "max": [1,1,1]}]})"), "duplicate tool name \"k-1\""},
  };
  for (const auto& c : cases) {
    try {
      parse_tool_library(c.text, "t.json");
      ADD_FAILURE() << "no error for " << c.text;
    } catch (const InputError& e) {
      EXPECT_TRUE(has(e.what(), c.expect)) << e.what();
      EXPECT_TRUE(has(e.what(), "t.json")) << e.what();
    }
  }
  EXPECT_DOUBLE_EQ(eval_expression("-(2+3)*4/5 - -1", {}, "w"), -3);
}

// ----------------------------------------------------------------------------- F(S)

TEST(ConstraintsAccess, ToolReachesAnOpenHeadButNotACoveredOne) {
  // Hex key 3 on the head top (0, 0, 19): short arm z in [16.6, 39], long arm at z 39 along x to 63.
  Scene s = screw_scene("screw");
  int lid = s.add("lid", box({-10, -10, 19.5}, {10, 10, 24}));      // 0.5 mm above the head
  int wall = s.add("wall", box({30, -5, 0}, {40, 5, 60}));          // where the long arm points at angle 0
  GeometryCache cache(s.meshes);
  const Tool& key = *builtin_tool_library().find("hex-key-3");
  ToolPose pose;
  pose.origin = {0, 0, 19};
  pose.z = Vec3::UnitZ();
  pose.x = Vec3::UnitX();
  struct Case { const char* label; double angle; std::vector<int> candidates, expect; } cases[] = {
      {"open head", 0, {0, 1}, {}},
      {"box over the head", 0, {0, 1, lid}, {lid}},
      {"box over the head, turned", 90, {0, 1, lid}, {lid}},
      {"wall in the arm's way", 0, {0, 1, wall}, {wall}},
      {"arm turned away from the wall", 90, {0, 1, wall}, {}},
      {"arm turned 15 degrees: clear", 15, {0, 1, wall}, {}},
  };
  for (const auto& c : cases)
    EXPECT_EQ(tool_blockers(cache, key, pose.turned(c.angle), 0.01, c.candidates), c.expect) << c.label;
  EXPECT_FALSE(tool_is_axisymmetric(key));
  EXPECT_TRUE(tool_is_axisymmetric(*builtin_tool_library().find("phillips-PH2")));
}

TEST(ConstraintsAccess, ProbesAndSwingSetsAreTheBlockerSetsOfEveryAngle) {
  // Hex key 3 on the head top (0, 0, 19), its long arm at z 39 along x to 63: two posts (radius 3, z 30-45)
  // 45 mm out at 0 and 90 degrees, faceted coarsely or finely (12 or 97 sides, swapped between the
  // variants), one of them also nudged 0.3 mm towards the axis. The arm meets the post at 0 degrees at
  // angle 0 only and the one at 90 degrees at angle 90 only (at 15 degrees off it passes 45 sin 15 = 11.6
  // mm aside); the swing sets, fresh single-angle sets and a probe asked in reverse order all agree.
  struct Variant { const char* label; int sides0, sides90; double nudge; } variants[] = {
      {"coarse at 0, fine at 90", 12, 97, 0}, {"fine at 0, coarse at 90", 97, 12, 0}, {"nudged 0.3 mm", 40, 40, 0.3}};
  for (const auto& v : variants) {
    Scene s = screw_scene("screw");
    Mesh p0, p90;
    add_prism(p0, 3, 30, 45, v.sides0, {45 - v.nudge, 0, 0});
    add_prism(p90, 3, 30, 45, v.sides90, {0, 45, 0});
    int a0 = s.add("post-0", p0), a90 = s.add("post-90", p90);
    int far = s.add("far", box({300, -5, 0}, {310, 5, 10}));
    const std::vector<int> cand = {0, 1, a0, a90, far};
    const Tool& key = *builtin_tool_library().find("hex-key-3");
    ToolPose pose;
    pose.origin = {0, 0, 19};
    GeometryCache turning(s.meshes);
    auto sets = tool_blockers_turning(turning, key, pose, 0.01, cand, 24, 15);
    ASSERT_EQ(sets.size(), 24u);
    for (int a = 0; a < 24; ++a) {
      std::vector<int> expect = a == 0 ? std::vector<int>{a0} : a == 6 ? std::vector<int>{a90} : std::vector<int>{};
      EXPECT_EQ(sets[a], expect) << v.label << ", angle " << 15 * a;
      GeometryCache fresh(s.meshes);
      EXPECT_EQ(tool_blockers(fresh, key, pose.turned(15 * a), 0.01, cand), sets[a]) << v.label << ", angle " << 15 * a;
    }
    GeometryCache lazy(s.meshes);
    ToolProbe probe(lazy, key, swing_poses(pose, 24, 15), 0.01, cand);
    for (int a = 23; a >= 0; --a)
      for (std::size_t c = cand.size(); c-- > 0;) {
        bool in = std::find(sets[a].begin(), sets[a].end(), cand[c]) != sets[a].end();
        EXPECT_EQ(probe.hits(a, c), in) << v.label << ", angle " << 15 * a << ", part " << cand[c];
        EXPECT_EQ(probe.known(a, c), in ? 1 : 0);
      }
    EXPECT_EQ(probe.tests(), 24L * static_cast<long>(cand.size())) << "every answer tested once";
    for (int a = 0; a < 24; ++a) EXPECT_EQ(probe.blockers(a), sets[a]);
    EXPECT_EQ(probe.tests(), 24L * static_cast<long>(cand.size())) << "answers are memoised";
  }
  // The bounds of a long approach envelope at a swing angle are the box of its placed primitives, not of
  // their bounding spheres: 500 mm long along z, the key's envelope stays within its arm's reach in x, y.
  const Tool& key = *builtin_tool_library().find("hex-key-3");
  ToolPose pose;
  pose.origin = {0, 0, 19};
  for (double angle : {0.0, 45.0, 105.0}) {
    Aabb b = tool_bounds(approach_envelope(key, Vec3::UnitZ(), 500), pose.turned(angle), 0.01);
    EXPECT_LT(std::max({-b.min.x(), b.max.x(), -b.min.y(), b.max.y()}), 70) << angle;
    EXPECT_GT(b.max.z(), 500) << angle;
  }
}

TEST(ConstraintsAccess, TheToolMustGetToItsPose) {
  // A shelf at z 150-155 with a hole of radius 6 over the screw: the screw passes it, the hex key at its
  // pose (arm at z 39) does not touch it, but the key cannot come down to the head past it; the hex-bit
  // driver's handle (z 152-228 at its pose) meets it.
  Scene s = screw_scene("screw-1");
  Mesh shelf;
  add_box(shelf, {-100, -100, 150}, {-6, 100, 155});
  add_box(shelf, {6, -100, 150}, {100, 100, 155});
  add_box(shelf, {-6, -100, 150}, {6, -6, 155});
  add_box(shelf, {-6, 6, 150}, {6, 100, 155});
  int sh = s.add("shelf", shelf);
  GeometryCache cache(s.meshes);
  const Tool& key = *builtin_tool_library().find("hex-key-3");
  ToolPose pose;
  pose.origin = {0, 0, 19};
  for (double angle : {0.0, 45.0, 90.0}) {
    EXPECT_EQ(tool_blockers(cache, key, pose.turned(angle), 0.01, {0, 1, sh}), std::vector<int>{}) << angle;
    EXPECT_EQ(tool_blockers(cache, approach_envelope(key, Vec3::UnitZ(), 500), pose.turned(angle), 0.01, {0, 1, sh}),
              std::vector<int>{sh}) << angle;
  }
  ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
  auto p = h.place_fastener(0, {0, 1, 2, sh});
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(has(p.why_not, "hex-key-3") && has(p.why_not, "shelf")) << p.why_not;
  EXPECT_TRUE(h.place_fastener(0, {0, 1, 2}).ok);
}

TEST(ConstraintsAccess, FastenerPathIgnoresSlidingAndSeesObstacles) {
  // The screw leaves along +z only: its shank slides in the holes, its head rests on the cover.
  Scene s = screw_scene("screw-1");
  int lid = s.add("lid", box({-10, -10, 30}, {10, 10, 34}));       // far above the head, in the path
  int side = s.add("side", box({5, -5, 15}, {9, 5, 25}));          // beside the head, off the path
  int speck = s.add("speck", box({-0.5, -0.5, 40}, {0.5, 0.5, 41}));   // inside the swept volume
  ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
  ASSERT_EQ(h.fasteners.size(), 1u);
  EXPECT_TRUE(h.place_fastener(0, {0, 1, 2, side}).ok);
  auto p = h.place_fastener(0, {0, 1, 2, lid});
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(has(p.why_not, "path of screw-1") && has(p.why_not, "lid")) << p.why_not;
  p = h.place_fastener(0, {0, 1, 2, speck});
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(has(p.why_not, "speck")) << p.why_not;
}

// ----------------------------------------------------------------------------- hooks

TEST(ConstraintsHooks, ScrewDetectedByNameAndByShape) {
  struct Case { const char* name; const char* found_by; } cases[] = {{"screw-1", "name"}, {"part7", "shape"}};
  for (const auto& c : cases) {
    Scene s = screw_scene(c.name);
    ConstraintsInfo info;
    ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &info);
    ASSERT_EQ(info.fasteners.size(), 1u) << c.name;
    EXPECT_EQ(info.fasteners[0].name, c.name);
    EXPECT_EQ(info.fasteners[0].found_by, c.found_by);
    EXPECT_EQ(info.fasteners[0].fastens, (std::vector<std::string>{"base", "cover"}));
    EXPECT_EQ(info.fasteners[0].tool, "hex-key-3") << info.fasteners[0].why;
    ASSERT_EQ(h.fasteners.size(), 1u);
    EXPECT_EQ(h.fasteners[0].part, 2);
    EXPECT_EQ(h.fasteners[0].fastens, (ndbg::PartSet{0, 1}));
    ndbg::FastenerPlacement p = h.place_fastener(0, all_parts(s));
    ASSERT_TRUE(p.ok) << p.why_not;
    EXPECT_GT(p.insert_direction.dot(-Vec3::UnitZ()), 0.999);
    EXPECT_EQ(p.tools, std::vector<std::string>{"hex-key-3"});
  }
}

TEST(ConstraintsHooks, ManifestOverridesDetection) {
  Scene s = screw_scene("screw-1");
  s.a.parts[2].kind = "part";
  s.a.parts[2].kind_declared = true;
  ConstraintsInfo info;
  make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &info);
  EXPECT_TRUE(info.fasteners.empty());
  Scene d = screw_scene("thing");
  FastenerDecl f;
  f.part = "thing";
  f.tool = "hex-driver-3";
  d.a.fasteners.push_back(f);
  make_hooks(d.a, d.meshes, d.contacts, builtin_tool_library(), &info);
  ASSERT_EQ(info.fasteners.size(), 1u);
  EXPECT_EQ(info.fasteners[0].found_by, "manifest");
  EXPECT_EQ(info.fasteners[0].tool, "hex-driver-3");
}

// A declared size far from the measured shank (an inch product read as millimetres: 25.4 times) is a
// warning about units, either way round; a size that matches (M4 on the scene's 4 mm shank) is none.
TEST(ConstraintsHooks, DeclaredSizeFarFromTheShankWarnsAboutUnits) {
  for (double declared : {4.0, 4.0 / 25.4, 4.0 * 25.4}) {
    SCOPED_TRACE(declared);
    Scene d = screw_scene("screw-1");
    FastenerDecl f;
    f.part = "screw-1";
    f.size = declared;
    d.a.fasteners.push_back(f);
    ConstraintsInfo info;
    make_hooks(d.a, d.meshes, d.contacts, builtin_tool_library(), &info);
    bool warned = false;
    for (const auto& w : info.warnings) warned = warned || (has(w, "screw-1") && has(w, "are the units right"));
    EXPECT_EQ(warned, declared != 4.0);
  }
}

TEST(ConstraintsHooks, PlacementFailsWhenTheHeadIsCoveredOrTheToolIsBoxedIn) {
  Scene s = screw_scene("screw-1");
  int lid = s.add("lid", box({-10, -10, 19}, {10, 10, 24}));                 // resting on the head
  s.touch(2, lid);
  // A chimney round the head: path clear (inner half-width 6 > head radius 3.5), but the key's long arm
  // at z 39 hits its walls (z up to 45) at every angle; the hex-bit driver's handle (radius 14 from z 119)
  // clears it. A tall chimney (to z 200) stops the driver too.
  auto chimney_mesh = [](double top) {
    Mesh ch;
    add_box(ch, {-12, -12, 16}, {-6, 12, top});
    add_box(ch, {6, -12, 16}, {12, 12, top});
    add_box(ch, {-6, -12, 16}, {6, -6, top});
    add_box(ch, {-6, 6, 16}, {6, 12, top});
    return ch;
  };
  int chimney = s.add("chimney", chimney_mesh(45));
  int tall = s.add("tall-chimney", chimney_mesh(200));
  ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
  ASSERT_EQ(h.fasteners.size(), 1u);
  auto p = h.place_fastener(0, {0, 1, 2, lid});
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(has(p.why_not, "screw-1") && has(p.why_not, "lid")) << p.why_not;
  p = h.place_fastener(0, {0, 1, 2, chimney});
  ASSERT_TRUE(p.ok) << p.why_not;
  EXPECT_EQ(p.tools, std::vector<std::string>{"hex-driver-3"});
  p = h.place_fastener(0, {0, 1, 2, tall});
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(has(p.why_not, "screw-1") && has(p.why_not, "hex-key-3") && has(p.why_not, "tall-chimney")) << p.why_not;
  p = h.place_fastener(0, {0, 1, 2});
  EXPECT_TRUE(p.ok) << p.why_not;
}

// Shapes analysed ahead (precompute_shapes, as the plan stage does on its mesh thread) give the same
// fasteners, fastened parts and placements as make_hooks analysing them itself; a cache for another product
// is refused.
TEST(ConstraintsHooks, PrecomputedShapesGiveTheSameHooks) {
  for (const char* name : {"screw-1", "part-7"}) {   // detected by name, and by shape alone
    Scene s = screw_scene(name);
    ConstraintsInfo own, ahead;
    ndbg::Hooks h1 = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &own);
    ShapeCache shapes = precompute_shapes(s.a, s.meshes);
    ConstraintOptions opt;
    opt.shapes = &shapes;
    ndbg::Hooks h2 = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &ahead, opt);
    ASSERT_EQ(h1.fasteners.size(), 1u) << name;
    ASSERT_EQ(h2.fasteners.size(), h1.fasteners.size()) << name;
    EXPECT_EQ(h2.fasteners[0].part, h1.fasteners[0].part);
    EXPECT_EQ(h2.fasteners[0].fastens, h1.fasteners[0].fastens);
    ASSERT_EQ(ahead.fasteners.size(), own.fasteners.size());
    EXPECT_EQ(ahead.fasteners[0].why, own.fasteners[0].why);
    auto p1 = h1.place_fastener(0, all_parts(s)), p2 = h2.place_fastener(0, all_parts(s));
    EXPECT_EQ(p2.ok, p1.ok);
    EXPECT_EQ(p2.tools, p1.tools);
    EXPECT_TRUE(shapes.analysed[2]);    // the screw
    EXPECT_FALSE(shapes.analysed[0]);   // the base: as large as the product
  }
  Scene s = screw_scene("screw-1");
  Scene other = screw_scene("screw-1");
  other.add("extra", box({30, 30, 0}, {31, 31, 1}));
  ShapeCache wrong = precompute_shapes(other.a, other.meshes);
  ConstraintOptions opt;
  opt.shapes = &wrong;
  EXPECT_THROW(make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), nullptr, opt), std::logic_error);
}

// Hooks::warm computes the fasteners' first placements on another thread while this one asks (the plan
// stage's second core): the same placements and reasons as hooks never warmed.
TEST(ConstraintsHooks, WarmingOnAnotherThreadGivesTheSameAnswers) {
  Scene s = screw_scene("screw-1");
  int lid = s.add("lid", box({-10, -10, 19}, {10, 10, 24}));
  s.touch(2, lid);
  for (const ndbg::PartSet& S : {all_parts(s), ndbg::PartSet{0, 1, 2}}) {
    ndbg::Hooks cold = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
    ndbg::Hooks warm = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
    ASSERT_TRUE(static_cast<bool>(warm.warm));
    std::atomic<bool> stop{false};
    std::thread ahead([&] { warm.warm(stop); });
    auto w = warm.place_fastener(0, S);
    ahead.join();
    auto c = cold.place_fastener(0, S);
    EXPECT_EQ(w.ok, c.ok);
    EXPECT_EQ(w.tools, c.tools);
    EXPECT_EQ(w.why_not, c.why_not);
    EXPECT_EQ(warm.place_fastener(0, S).why_not, c.why_not);   // memoised
  }
}

TEST(ConstraintsHooks, RequiredSubassemblyBindings) {
  Scene s;
  s.a.tolerance = 0.01;
  int A = s.add("A", box({0, 0, 0}, {10, 10, 10}));
  int B = s.add("B", box({0, 0, 10}, {10, 10, 20}));
  int C = s.add("C", box({0, 0, 20}, {10, 10, 30}));
  s.touch(A, B);
  s.touch(B, C);
  s.a.subassemblies.push_back({"AB", {"B", "A"}});
  ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
  ASSERT_TRUE(h.bindings);
  auto b = h.bindings({A, B, C});
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].parts, (ndbg::PartSet{A, B}));
  EXPECT_TRUE(has(b[0].reason, "AB"));
  EXPECT_TRUE(h.bindings({A, B}).empty());   // S_R itself may be split
  EXPECT_TRUE(h.bindings({B, C}).empty());
  ASSERT_EQ(h.required.size(), 1u);
  EXPECT_EQ(h.required[0].name, "AB");
  // A required subassembly that is not connected is bad input.
  s.a.subassemblies = {{"AC", {"A", "C"}}};
  try {
    make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_TRUE(has(e.what(), "AC") && has(e.what(), "not connected")) << e.what();
  }
}

TEST(ConstraintsHooks, DeclaredToolUseBindsItsTargetsWhenObstructed) {
  Scene s;
  s.a.tolerance = 0.01;
  s.add("base", box({-20, -20, 0}, {20, 20, 10}));
  s.add("cover", box({-20, -20, 10}, {20, 20, 15}));
  s.add("bracket", box({-20, 25, 0}, {20, 30, 10}));
  s.touch(0, 1, Vec3::UnitZ(), {{-20, -20, 10}, {20, -20, 10}, {20, 20, 10}, {-20, 20, 10}}, 1600);
  s.a.tools.push_back({"spot-weld-gun-6-150", {"base", "cover"}});
  // The gun's upper electrode rises from the patch centroid (0, 0, 10) along +z: a box above blocks it.
  int roof = s.add("roof", box({-30, -30, 30}, {30, 30, 35}));
  ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
  ASSERT_EQ(h.tool_uses.size(), 1u);
  EXPECT_EQ(h.tool_uses[0].tool, "spot-weld-gun-6-150");
  EXPECT_EQ(h.tool_uses[0].targets, (ndbg::PartSet{0, 1}));
  auto b = h.bindings({0, 1, 2, roof});
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].parts, (ndbg::PartSet{0, 1}));
  EXPECT_TRUE(has(b[0].reason, "spot-weld-gun-6-150") && has(b[0].reason, "roof")) << b[0].reason;
  EXPECT_TRUE(h.bindings({0, 1, 2}).empty());
}

TEST(ConstraintsRules, PrecedenceCycles) {
  struct Case { const char* label; std::vector<std::pair<int, int>> prec; std::vector<int> cycle; } cases[] = {
      {"none", {}, {}},
      {"chain", {{0, 1}, {1, 2}}, {}},
      {"two", {{0, 1}, {1, 0}}, {0, 1, 0}},
      {"three", {{0, 1}, {1, 2}, {2, 0}}, {0, 1, 2, 0}},
      {"diamond", {{0, 1}, {0, 2}, {1, 3}, {2, 3}}, {}},
  };
  for (const auto& c : cases) EXPECT_EQ(precedence_cycle(4, c.prec), c.cycle) << c.label;
  Scene s = screw_scene("screw-1");
  s.a.rules.precedence = {{"base", "cover"}, {"cover", "screw-1"}, {"screw-1", "base"}};
  try {
    make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_TRUE(has(e.what(), "base before cover before screw-1 before base")) << e.what();
  }
}

TEST(ConstraintsRules, AllowedDirections) {
  std::vector<Vec3> up = {Vec3::UnitZ() * 2};
  double r = M_PI / 180;
  struct Case { Vec3 d; bool ok; } cases[] = {
      {Vec3::UnitZ(), true}, {Vec3(std::sin(3 * r), 0, std::cos(3 * r)), true},
      {Vec3(std::sin(10 * r), 0, std::cos(10 * r)), false}, {-Vec3::UnitZ(), false}, {Vec3::UnitX(), false},
  };
  for (const auto& c : cases) EXPECT_EQ(direction_allowed(c.d, up, 5), c.ok) << c.d.transpose();
  EXPECT_TRUE(direction_allowed(Vec3::UnitX(), {}, 5));
  // Through the hooks: only from above (insertion -z); the screw goes in along -z, so it is fine, but
  // "only from the side" makes it unplaceable, naming the rule.
  Scene s = screw_scene("screw-1");
  s.a.rules.allowed_directions = {-Vec3::UnitZ()};
  ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
  ASSERT_TRUE(h.allowed_insertion);
  EXPECT_TRUE(h.allowed_insertion(-Vec3::UnitZ()));
  EXPECT_FALSE(h.allowed_insertion(Vec3::UnitX()));
  EXPECT_TRUE(h.place_fastener(0, all_parts(s)).ok);
  s.a.rules.allowed_directions = {Vec3::UnitX()};
  h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
  auto p = h.place_fastener(0, all_parts(s));
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(has(p.why_not, "not allowed by rules.allowed_directions")) << p.why_not;
}

TEST(ConstraintsRules, BadManifestInputNamesTheRule) {
  struct Case { const char* label; std::function<void(Assembly&)> edit; const char* expect; } cases[] = {
      {"unknown tool", [](Assembly& a) { a.tools.push_back({"hex-key-99", {"base"}}); }, "unknown tool \"hex-key-99\""},
      {"unknown target", [](Assembly& a) { a.tools.push_back({"hex-key-3", {"nowhere"}}); }, "unknown part \"nowhere\""},
      {"unknown base", [](Assembly& a) { a.rules.base_part = "ground"; }, "rules.base_part"},
      {"unknown precedence part", [](Assembly& a) { a.rules.precedence = {{"base", "lid"}}; }, "unknown part \"lid\""},
      {"unknown fastener", [](Assembly& a) { a.fasteners.push_back({"bolt-9", {}, "", "", 0}); }, "unknown part \"bolt-9\""},
      {"unknown fastener tool", [](Assembly& a) { a.fasteners.push_back({"screw-1", {}, "wrench", "", 0}); }, "unknown tool \"wrench\""},
      {"unknown fastened part", [](Assembly& a) { a.fasteners.push_back({"screw-1", {"plate"}, "", "", 0}); }, "unknown part \"plate\""},
      {"unknown head", [](Assembly& a) { a.fasteners.push_back({"screw-1", {}, "", "octagon", 0}); }, "unknown head type"},
      {"fastens nothing", [](Assembly& a) { a.fasteners.push_back({"loose", {}, "", "", 0}); }, "fastens nothing"},
      {"zero direction", [](Assembly& a) { a.rules.allowed_directions = {Vec3::Zero()}; }, "allowed_directions[0]"},
  };
  for (const auto& c : cases) {
    Scene s = screw_scene("screw-1");
    s.add("loose", box({100, 100, 100}, {101, 101, 101}));
    c.edit(s.a);
    try {
      make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library());
      ADD_FAILURE() << c.label << ": no error";
    } catch (const InputError& e) {
      EXPECT_TRUE(has(e.what(), c.expect)) << c.label << ": " << e.what();
    }
  }
}

TEST(ConstraintsHooks, BoltAndNutBetweenPlates) {
  // Hex bolt M4 from z = 0 (nut side) up through plate A [10, 15] and plate B [5, 10]... built bottom-up:
  // nut z in [-3.2, 0] under plate B [0, 5], plate A [5, 10], bolt shank z in [-5, 10], hex head [10, 14].
  Scene s;
  s.a.tolerance = 0.01;
  int B = s.add("bottom", plate_with_hole(40, 2, 0, 5));
  int A = s.add("top", plate_with_hole(40, 2, 5, 10));
  Mesh bolt;
  add_prism(bolt, 2, -5, 10, 24);
  add_prism(bolt, 4, 10, 14, 6);
  int b = s.add("part-b", bolt);
  Mesh nut;
  add_ring(nut, 2, 4, -3.2, 0, 6, 24);
  int nu = s.add("part-n", nut);
  s.touch(A, B);
  s.touch(b, A);
  s.touch(b, B);
  s.touch(nu, B);
  s.touch(nu, b);
  ConstraintsInfo info;
  ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &info);
  ASSERT_EQ(info.fasteners.size(), 2u);
  EXPECT_EQ(info.fasteners[0].name, "part-b");
  EXPECT_EQ(info.fasteners[0].found_by, "shape");
  EXPECT_EQ(info.fasteners[0].tool, "socket-7") << info.fasteners[0].why;
  EXPECT_EQ(info.fasteners[1].name, "part-n");
  EXPECT_EQ(info.fasteners[1].found_by, "shape");
  EXPECT_EQ(info.fasteners[1].fastens, (std::vector<std::string>{"bottom", "top"}));
  EXPECT_EQ(info.fasteners[1].tool, "socket-7");
  // The nut goes on after the bolt, holding the bolt's head; the bolt's placement ignores the nut.
  EXPECT_TRUE(h.place_fastener(0, {A, B, b, nu}).ok);
  EXPECT_FALSE(h.place_fastener(1, {A, B}).ok);
  auto p = h.place_fastener(1, {A, B, b, nu});
  ASSERT_TRUE(p.ok) << p.why_not;
  EXPECT_GT(p.insert_direction.dot(Vec3::UnitZ()), 0.999);   // the nut goes on from below, upwards
  EXPECT_EQ(p.tools, (std::vector<std::string>{"socket-7"}));
  p = h.place_fastener(0, {A, B, b});
  ASSERT_TRUE(p.ok) << p.why_not;
  EXPECT_GT(p.insert_direction.dot(-Vec3::UnitZ()), 0.999);
}

// ------------------------------------------------------------------ insertion, generic tools, captive nuts

namespace {

void interfere(Scene& s, int i, int j, double depth) {
  Interference x;
  x.a = std::min(i, j);
  x.b = std::max(i, j);
  x.a_name = s.a.parts[x.a].name;
  x.b_name = s.a.parts[x.b].name;
  x.depth = depth;
  s.contacts.interferences.push_back(x);
  std::sort(s.contacts.interferences.begin(), s.contacts.interferences.end(),
            [](const Interference& p, const Interference& q) { return std::make_pair(p.a, p.b) < std::make_pair(q.a, q.b); });
}

// A board (z 0-18), a slat on it (z 18-24) and a wood screw without a name word, modelled at full size
// with no pilot hole: shank radius 1.75 (`facets` sides) from z 15.5, round head radius 3.5, z 24-27.
Scene wood_screw_scene(int facets) {
  Scene s;
  s.a.tolerance = 0.01;
  int board = s.add("board", box({-60, -40, 0}, {60, 40, 18}));
  int slat = s.add("slat", box({-25, -35, 18}, {25, 35, 24}));
  Mesh sc;
  add_prism(sc, 1.75, 15.5, 24, facets);
  add_prism(sc, 3.5, 24, 27, facets);
  int screw = s.add("s1", sc);
  s.touch(board, slat, Vec3::UnitZ(), {{-25, -35, 18}, {25, -35, 18}, {25, 35, 18}, {-25, 35, 18}}, 3500);
  s.touch(slat, screw, Vec3::UnitZ(), {{3.5, 0, 24}, {0, 3.5, 24}, {-3.5, 0, 24}}, 28);
  interfere(s, screw, board, 2.5);
  interfere(s, screw, slat, 1.75);
  return s;
}

}  // namespace

TEST(ConstraintsHooks, WoodScrewInterferenceIsInsertionWithAGenericScrewdriver) {
  for (int facets : {12, 20, 44}) {
    SCOPED_TRACE("shank and head of " + std::to_string(facets) + " facets");
    Scene s = wood_screw_scene(facets);
    ConstraintsInfo info;
    ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &info);
    ASSERT_EQ(info.fasteners.size(), 1u);
    const FastenerUse& f = info.fasteners[0];
    EXPECT_EQ(f.found_by, "shape") << f.why;   // removable along its axis once its insertion is ignored
    EXPECT_EQ(f.fastens, (std::vector<std::string>{"board", "slat"}));
    // M3.5: no hex key or bit fits within 12 %, so a generic screwdriver envelope checks its access.
    EXPECT_EQ(f.tool, "generic-screwdriver-M3.5 (head not recognised)") << f.why;
    EXPECT_TRUE(has(f.why, "inserted into board") && has(f.why, "inserted into slat")) << f.why;
    ASSERT_EQ(info.insertions.size(), 2u);   // both interferences are insertions, not joints
    auto p = h.place_fastener(0, {0, 1, 2});
    ASSERT_TRUE(p.ok) << p.why_not;
    EXPECT_GT(p.insert_direction.dot(-Vec3::UnitZ()), 0.999);
    EXPECT_EQ(p.tools, std::vector<std::string>{"generic-screwdriver-M3.5"});
    // A tall chimney round the head (a square hole 7.6 wide, z 28-200) lets the screw out but not the
    // screwdriver's handle: access is still checked.
    Scene t = wood_screw_scene(facets);
    int lid = t.add("lid", plate_with_hole(20, 3.8, 28, 200));
    ndbg::Hooks h2 = make_hooks(t.a, t.meshes, t.contacts, builtin_tool_library());
    ASSERT_EQ(h2.fasteners.size(), 1u);
    p = h2.place_fastener(0, {0, 1, 2, lid});
    EXPECT_FALSE(p.ok);
    EXPECT_TRUE(has(p.why_not, "generic-screwdriver-M3.5") && has(p.why_not, "lid")) << p.why_not;
  }
}

TEST(ConstraintsHooks, AFastenerInterferingWithWhatItDoesNotFastenStaysJoinedAsAPart) {
  Scene s = wood_screw_scene(20);
  s.a.fasteners.push_back({"s1", {"board"}, "", "", 0});   // declared to fasten the board only
  ConstraintsInfo info;
  ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &info);
  EXPECT_TRUE(h.fasteners.empty());
  EXPECT_TRUE(info.insertions.empty());   // the interference with the slat joins them (policy join)
  bool warned = false;
  for (const auto& w : info.warnings) warned = warned || (has(w, "s1") && has(w, "slat") && has(w, "ordinary part"));
  EXPECT_TRUE(warned);
}

TEST(ConstraintsHooks, ADowelSealedInsideBothPartsIsNotAnInsertion) {
  // A dowel (n-gon, radius 2, z 5-15) modelled into two solid blocks (z 0-10 and 10-20): each block covers
  // one of its ends, so neither way along its axis leaves what it is pressed into. It is no insertion: it
  // stays joined to the blocks (an ordinary part). Lowered to z 12-22 it pokes out of the top block and
  // is pressed in from above: an insertion.
  for (int facets : {16, 40}) {
    for (double z0 : {5.0, 12.0}) {
      SCOPED_TRACE(std::to_string(facets) + " facets, dowel from z " + std::to_string(z0));
      Scene s;
      s.a.tolerance = 0.01;
      int lower = s.add("lower", box({-20, -20, 0}, {20, 20, 10}));
      int upper = s.add("upper", box({-20, -20, 10}, {20, 20, 20}));
      Mesh pin;
      add_prism(pin, 2, z0, z0 + 10, facets);
      int d = s.add("dowel_1", pin);
      s.touch(lower, upper, Vec3::UnitZ(), {{-20, -20, 10}, {20, -20, 10}, {20, 20, 10}, {-20, 20, 10}}, 1600);
      if (z0 < 10) interfere(s, d, lower, 2);
      interfere(s, d, upper, 2);
      ConstraintsInfo info;
      ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &info);
      bool sealed = z0 < 10;
      EXPECT_EQ(h.fasteners.size(), sealed ? 0u : 1u);
      EXPECT_EQ(info.insertions.size(), sealed ? 0u : 1u);
      if (!sealed) {   // the way in from above is clear of both blocks (the pliers' jaws are not: 2 mm to grip)
        auto p = h.place_fastener(0, {lower, upper, d});
        EXPECT_FALSE(has(p.why_not, "path of dowel_1 along (0, 0, -1)")) << p.why_not;
        EXPECT_TRUE(has(p.why_not, "path of dowel_1 along (0, 0, 1) is blocked by lower, upper")) << p.why_not;
      }
    }
  }
}

TEST(ConstraintsHooks, CaptiveNutInASlotIsPlannedAsAnOrdinaryPart) {
  // A nut (hex ring, hole of n facets) in a slot between the floor z 0-15 and the roof z 20-30 of one
  // block: along its axis it meets the block both ways, so it slides in sideways as an ordinary part.
  // Without the roof it drops in from above and stays a fastener.
  for (int hole : {24, 40}) {
    for (bool roof : {true, false}) {
      SCOPED_TRACE(std::to_string(hole) + "-facet hole, " + (roof ? "slot" : "open seat"));
      Scene s;
      s.a.tolerance = 0.01;
      Mesh block;
      add_box(block, {-20, -20, 0}, {20, 20, 15});
      if (roof) add_box(block, {-20, -20, 20}, {20, 20, 30});
      int b = s.add("block", block);
      Mesh nut;
      add_ring(nut, 3, 10 / std::sqrt(3.0), 15, 20, 6, hole);
      int nu = s.add("nut_1", nut);
      s.touch(nu, b);
      ConstraintsInfo info;
      ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &info);
      EXPECT_EQ(h.fasteners.size(), roof ? 0u : 1u);
      bool warned = false;
      for (const auto& w : info.warnings) warned = warned || (has(w, "nut_1") && has(w, "ordinary part") && has(w, "block"));
      EXPECT_EQ(warned, roof);
    }
  }
}

// ----------------------------------------------------------------------------- samples

namespace {

std::string bin(const std::string& exe) { return std::string(ASMPLAN_BIN) + "/" + exe; }

// Runs `cmd`; its stderr goes to `err` (a file) when given.
int run(const std::string& cmd, const std::string& err = "") {
  int rc = std::system((cmd + " > /dev/null 2>" + (err.empty() ? std::string("&1") : err)).c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// Removes this process's temporary work directories at the end of the run.
struct RemoveWorkDirs : ::testing::Environment {
  void TearDown() override {
    std::string suffix = "-" + std::to_string(::getpid());
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(fs::temp_directory_path(), ec)) {
      std::string n = e.path().filename().string();
      if (n.rfind("asmplan-test-constraints-", 0) == 0 && n.size() > suffix.size() &&
          n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
        fs::remove_all(e.path(), ec);
    }
  }
};
[[maybe_unused]] ::testing::Environment* const remove_work_dirs = ::testing::AddGlobalTestEnvironment(new RemoveWorkDirs);

// A fresh work directory with the sample imported and its contacts computed.
std::string work_dir(const std::string& sample) {
  fs::path dir = fs::temp_directory_path() / ("asmplan-test-constraints-" + sample + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string product = std::string(ASMPLAN_SAMPLES) + "/" + sample;
  EXPECT_EQ(run(bin("asmplan-import") + " -q " + product + " -o " + dir.string()), 0) << sample;
  EXPECT_EQ(run(bin("asmplan-contacts") + " -q " + dir.string()), 0) << sample;
  return dir.string();
}

struct Work {
  Assembly a;
  std::vector<Mesh> meshes;
  ContactSet contacts;
  std::string dir;
};

Work load(const std::string& sample) {
  Work w;
  w.dir = work_dir(sample);
  w.a = assembly_from_json(read_json_file(w.dir + "/assembly.json"), "assembly.json");
  w.meshes = read_mesh_store(w.dir + "/meshes.bin", w.a);
  w.contacts = contacts_from_json(read_json_file(w.dir + "/contacts.json"), "contacts.json", w.a);
  return w;
}

ndbg::PartSet ids(const Assembly& a, const std::vector<std::string>& names) {
  ndbg::PartSet s;
  for (const auto& n : names) s.push_back(a.find(n));
  std::sort(s.begin(), s.end());
  return s;
}

bool have_stage_binaries() {
  return fs::exists(bin("asmplan-import")) && fs::exists(bin("asmplan-contacts"));
}

int fastener_index(const ndbg::Hooks& h, int part) {
  for (std::size_t k = 0; k < h.fasteners.size(); ++k)
    if (h.fasteners[k].part == part) return static_cast<int>(k);
  return -1;
}

}  // namespace

TEST(ConstraintsSamples, BoltedScrewsTakeTheHexKeyFromAbove) {
  if (!have_stage_binaries()) GTEST_SKIP() << "asmplan-import / asmplan-contacts not built in " << ASMPLAN_BIN;
  Work w = load("bolted");
  ConstraintsInfo info;
  ndbg::Hooks h = make_hooks(w.a, w.meshes, w.contacts, builtin_tool_library(), &info);
  ASSERT_EQ(info.fasteners.size(), 4u);
  ndbg::PartSet all = ids(w.a, {"base", "cover", "screw_1", "screw_2", "screw_3", "screw_4"});
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(info.fasteners[k].found_by, "manifest");
    EXPECT_EQ(info.fasteners[k].tool, "hex-key-3");
    EXPECT_EQ(info.fasteners[k].fastens, (std::vector<std::string>{"base", "cover"}));
    auto p = h.place_fastener(k, all);
    ASSERT_TRUE(p.ok) << p.why_not;
    EXPECT_GT(p.insert_direction.dot(-Vec3::UnitZ()), 0.999);
    EXPECT_EQ(p.tools, std::vector<std::string>{"hex-key-3"});
  }
  EXPECT_EQ(h.base_part, w.a.find("base"));
}

TEST(ConstraintsSamples, BoltedCoveredLidBlocksTheSocketOnScrew1) {
  if (!have_stage_binaries()) GTEST_SKIP() << "asmplan-import / asmplan-contacts not built in " << ASMPLAN_BIN;
  Work w = load("bolted-covered");
  ndbg::Hooks h = make_hooks(w.a, w.meshes, w.contacts, builtin_tool_library());
  ndbg::PartSet all = ids(w.a, {"base", "cover", "lid", "screw_1", "screw_2", "screw_3", "screw_4"});
  ndbg::PartSet no_lid = ids(w.a, {"base", "cover", "screw_1", "screw_2", "screw_3", "screw_4"});
  int s1 = fastener_index(h, w.a.find("screw_1")), s2 = fastener_index(h, w.a.find("screw_2"));
  ASSERT_GE(s1, 0);
  ASSERT_GE(s2, 0);
  auto p = h.place_fastener(s1, all);
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(has(p.why_not, "screw_1") && has(p.why_not, "socket-7") && has(p.why_not, "lid")) << p.why_not;
  p = h.place_fastener(s1, no_lid);
  EXPECT_TRUE(p.ok) << p.why_not;
  EXPECT_EQ(p.tools, std::vector<std::string>{"socket-7"});
  EXPECT_TRUE(h.place_fastener(s2, all).ok);
}

TEST(ConstraintsSamples, BoltedBlockedScrew1NeverTakesTheSocket) {
  if (!have_stage_binaries()) GTEST_SKIP() << "asmplan-import / asmplan-contacts not built in " << ASMPLAN_BIN;
  Work w = load("bolted-blocked");
  ndbg::Hooks h = make_hooks(w.a, w.meshes, w.contacts, builtin_tool_library());
  int s1 = fastener_index(h, w.a.find("screw_1"));
  ASSERT_GE(s1, 0);
  // The smallest S that holds screw_1's fastened parts: still the cover's counterbore is in the way.
  auto p = h.place_fastener(s1, ids(w.a, {"base", "cover", "screw_1"}));
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(has(p.why_not, "screw_1") && has(p.why_not, "socket-7") && has(p.why_not, "cover")) << p.why_not;
  EXPECT_TRUE(h.place_fastener(fastener_index(h, w.a.find("screw_2")), ids(w.a, {"base", "cover", "screw_2"})).ok);
}

TEST(ConstraintsSamples, BracketBoltsAndNutsDetectedByNameAndByShape) {
  if (!have_stage_binaries()) GTEST_SKIP() << "asmplan-import / asmplan-contacts not built in " << ASMPLAN_BIN;
  Work w = load("bracket");
  for (bool by_name : {true, false}) {
    ConstraintOptions opt;
    opt.detect_by_name = by_name;
    ConstraintsInfo info;
    ndbg::Hooks h = make_hooks(w.a, w.meshes, w.contacts, builtin_tool_library(), &info, opt);
    ASSERT_EQ(info.fasteners.size(), 4u) << (by_name ? "by name" : "by shape");
    std::map<std::string, FastenerUse> by;
    for (const auto& f : info.fasteners) by[f.name] = f;
    for (const char* n : {"bolt_1", "bolt_2", "nut_1", "nut_2"}) {
      ASSERT_TRUE(by.count(n)) << n;
      EXPECT_EQ(by[n].found_by, by_name ? "name" : "shape") << n << ": " << by[n].why;
      EXPECT_EQ(by[n].fastens, (std::vector<std::string>{"plate", "bracket"})) << n;
      EXPECT_EQ(by[n].tool, "socket-13") << n << ": " << by[n].why;
    }
    ndbg::PartSet all = ids(w.a, {"plate", "bracket", "bolt_1", "nut_1", "bolt_2", "nut_2"});
    int b1 = fastener_index(h, w.a.find("bolt_1")), n1 = fastener_index(h, w.a.find("nut_1"));
    EXPECT_EQ(h.fasteners[n1].after, ndbg::PartSet{w.a.find("bolt_1")});
    EXPECT_TRUE(h.fasteners[b1].after.empty());
    // The nut goes on after its bolt: the bolt's placement ignores it, the nut needs the bolt.
    EXPECT_TRUE(h.place_fastener(b1, all).ok);
    auto q = h.place_fastener(n1, ids(w.a, {"plate", "bracket", "bolt_2", "nut_2"}));
    EXPECT_FALSE(q.ok);
    EXPECT_TRUE(has(q.why_not, "goes in after bolt_1")) << q.why_not;
    auto p = h.place_fastener(n1, all);
    ASSERT_TRUE(p.ok) << p.why_not;
    EXPECT_GT(p.insert_direction.dot(Vec3::UnitZ()), 0.999);   // the nut goes on upwards, from below
    EXPECT_EQ(p.tools, std::vector<std::string>{"socket-13"});  // and the bolt head is held with the same size
    p = h.place_fastener(b1, ids(w.a, {"plate", "bracket", "bolt_1", "bolt_2", "nut_2"}));
    ASSERT_TRUE(p.ok) << p.why_not;
    EXPECT_GT(p.insert_direction.dot(-Vec3::UnitZ()), 0.999);
  }
}

TEST(ConstraintsSamples, NutSeatsNutsGoInBeforeTheirBoltsWithoutATool) {
  if (!have_stage_binaries()) GTEST_SKIP() << "asmplan-import / asmplan-contacts not built in " << ASMPLAN_BIN;
  Work w = load("nut-seats");
  ConstraintsInfo info;
  ndbg::Hooks h = make_hooks(w.a, w.meshes, w.contacts, builtin_tool_library(), &info);
  int b1 = fastener_index(h, w.a.find("bolt_1")), n1 = fastener_index(h, w.a.find("nut_1"));
  ASSERT_GE(b1, 0);
  ASSERT_GE(n1, 0);
  // No wrench reaches a nut in its seat: the nut goes in first (the `after` order reversed) and the bolt
  // is driven into it.
  EXPECT_EQ(h.fasteners[b1].after, ndbg::PartSet{w.a.find("nut_1")});
  EXPECT_TRUE(h.fasteners[n1].after.empty());
  EXPECT_TRUE(h.fasteners[n1].early);
  EXPECT_FALSE(h.fasteners[b1].early);
  auto p = h.place_fastener(n1, ids(w.a, {"bracket", "plate", "bolt_1"}));
  ASSERT_TRUE(p.ok) << p.why_not;
  EXPECT_GT(p.insert_direction.dot(Vec3::UnitZ()), 0.999);   // up into the seat, from below
  EXPECT_TRUE(p.tools.empty());
  p = h.place_fastener(b1, ids(w.a, {"bracket", "plate"}));
  EXPECT_FALSE(p.ok);
  EXPECT_TRUE(has(p.why_not, "goes in after nut_1")) << p.why_not;
  p = h.place_fastener(b1, ids(w.a, {"bracket", "plate", "nut_1"}));
  ASSERT_TRUE(p.ok) << p.why_not;
  EXPECT_EQ(p.tools, std::vector<std::string>{"socket-10"});
  // With the base under the bracket the seat is closed; early, into the bracket alone, it is open.
  EXPECT_FALSE(h.place_fastener(n1, ids(w.a, {"base", "bracket", "plate"})).ok);
  EXPECT_TRUE(h.place_fastener_early(n1, ids(w.a, {"bracket"})).ok);
  EXPECT_FALSE(h.place_fastener_early(b1, ids(w.a, {"bracket"})).ok);   // a driven bolt never goes in early
  bool warned = false;
  for (const auto& s : info.warnings) warned = warned || has(s, "nut_1 goes in before its bolt bolt_1");
  EXPECT_TRUE(warned);
}

// ----------------------------------------------------------------------------- end to end (asmplan-plan)

namespace {

bool have_plan_binary() { return have_stage_binaries() && fs::exists(bin("asmplan-plan")); }

struct Planned {
  int rc = -1;
  Plan plan;
  ContactSet contacts;
  Assembly a;
  std::string dir;
  std::string err;   // asmplan-plan's stderr
};

// plan.json's flat tree lists parts at the leaves only: give every inner node the parts of its leaves.
void fill_parts(TreeNode& n) {
  if (n.children.empty()) return;
  n.parts.clear();
  for (auto& c : n.children) {
    fill_parts(c);
    n.parts.insert(n.parts.end(), c.parts.begin(), c.parts.end());
  }
  std::sort(n.parts.begin(), n.parts.end());
}

// Imports, computes contacts and plans `product` (a directory) in a fresh work directory.
Planned plan_product(const std::string& product, const std::string& label) {
  Planned p;
  fs::path dir = fs::temp_directory_path() / ("asmplan-test-constraints-plan-" + label + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  p.dir = dir.string();
  EXPECT_EQ(run(bin("asmplan-import") + " -q " + product + " -o " + p.dir), 0) << label;
  EXPECT_EQ(run(bin("asmplan-contacts") + " -q " + p.dir), 0) << label;
  p.rc = run(bin("asmplan-plan") + " -q " + p.dir, p.dir + ".stderr");
  p.err = read_file(p.dir + ".stderr");
  p.a = assembly_from_json(read_json_file(p.dir + "/assembly.json"), "assembly.json");
  p.contacts = contacts_from_json(read_json_file(p.dir + "/contacts.json"), "contacts.json", p.a);
  if (fs::exists(p.dir + "/plan.json")) p.plan = plan_from_json(read_json_file(p.dir + "/plan.json"), "plan.json");
  fill_parts(p.plan.tree);
  return p;
}
Planned plan_sample(const std::string& sample) { return plan_product(std::string(ASMPLAN_SAMPLES) + "/" + sample, sample); }

// A copy of a sample with its manifest edited by `edit`.
std::string edited_sample(const std::string& sample, const std::string& label, const std::function<void(json&)>& edit) {
  fs::path dir = fs::temp_directory_path() / ("asmplan-test-constraints-src-" + label + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::copy(std::string(ASMPLAN_SAMPLES) + "/" + sample, dir, fs::copy_options::recursive);
  json m = read_json_file((dir / "product.json").string());
  edit(m);
  std::ofstream((dir / "product.json").string()) << m.dump(2);
  return dir.string();
}

int step_of(const Plan& p, const std::string& fastener) {
  for (const auto& s : p.steps)
    if (s.fastener == fastener) return s.index;
  return -1;
}
int step_moving(const Plan& p, const std::string& part) {
  for (const auto& s : p.steps)
    if (std::find(s.moving.begin(), s.moving.end(), part) != s.moving.end() ||
        (s.moving.size() > 1 && std::find(s.base.begin(), s.base.end(), part) != s.base.end()))
      return s.index;
  return -1;
}

void for_each_node(const TreeNode& n, const std::function<void(const TreeNode&)>& f) {
  f(n);
  for (const auto& c : n.children) for_each_node(c, f);
}

}  // namespace

TEST(ConstraintsEndToEnd, BoltedScrewsComeRightAfterTheCoverEachWithItsHexKey) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  Planned p = plan_sample("bolted");
  ASSERT_EQ(p.rc, 0);
  ASSERT_EQ(p.plan.status, "complete");
  int cover = step_moving(p.plan, "cover");
  ASSERT_GT(cover, 0);
  std::set<std::string> screws;
  for (int k = 1; k <= 4; ++k) {
    const Step& s = p.plan.steps.at(cover - 1 + k);
    EXPECT_EQ(s.moving.size(), 1u);
    EXPECT_FALSE(s.fastener.empty()) << "step " << s.index << " should place a screw";
    EXPECT_EQ(s.moving.at(0), s.fastener);
    screws.insert(s.fastener);
    EXPECT_EQ(s.tools, std::vector<std::string>{"hex-key-3"}) << s.fastener;
    EXPECT_GT(s.insert_direction.dot(-Vec3::UnitZ()), 0.999) << s.fastener;
  }
  EXPECT_EQ(screws, (std::set<std::string>{"screw_1", "screw_2", "screw_3", "screw_4"}));
  ASSERT_EQ(p.plan.fasteners.size(), 4u);
  for (const auto& f : p.plan.fasteners) {
    EXPECT_EQ(f.found_by, "manifest");
    EXPECT_EQ(f.tool, "hex-key-3");
  }
}

TEST(ConstraintsEndToEnd, BoltedCoveredDrivesScrew1BeforeTheLid) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  Planned p = plan_sample("bolted-covered");
  ASSERT_EQ(p.rc, 0);
  ASSERT_EQ(p.plan.status, "complete");
  int s1 = step_of(p.plan, "screw_1"), lid = step_moving(p.plan, "lid");
  ASSERT_GT(s1, 0);
  ASSERT_GT(lid, 0);
  EXPECT_LT(s1, lid) << "the socket must reach screw_1 before the lid is put on";
  EXPECT_EQ(p.plan.steps.at(s1 - 1).tools, std::vector<std::string>{"socket-7"});
}

TEST(ConstraintsEndToEnd, BoltedBlockedIsInfeasibleNamingScrewToolAndCover) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  Planned p = plan_sample("bolted-blocked");
  EXPECT_EQ(p.rc, kExitInfeasible);
  ASSERT_EQ(p.plan.status, "infeasible");
  bool named = false;
  for (const auto& l : p.plan.locked)
    named = named || (has(l.reason, "screw_1") && has(l.reason, "socket-7") && has(l.reason, "obstructed by cover"));
  EXPECT_TRUE(named) << "no locked reason names screw_1, socket-7 and the cover";
}

TEST(ConstraintsEndToEnd, BracketBoltThenNutWithTheWrenchOnTheBoltHead) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  Planned p = plan_sample("bracket");
  ASSERT_EQ(p.rc, 0);
  ASSERT_EQ(p.plan.status, "complete");
  ASSERT_EQ(p.plan.fasteners.size(), 4u);
  for (const auto& f : p.plan.fasteners) EXPECT_EQ(f.found_by, "name") << f.name;
  for (const char* k : {"1", "2"}) {
    int bolt = step_of(p.plan, std::string("bolt_") + k), nut = step_of(p.plan, std::string("nut_") + k);
    ASSERT_GT(bolt, 0);
    ASSERT_GT(nut, bolt) << "nut_" << k << " goes on after its bolt";
    EXPECT_GT(p.plan.steps.at(bolt - 1).insert_direction.dot(-Vec3::UnitZ()), 0.999);
    EXPECT_GT(p.plan.steps.at(nut - 1).insert_direction.dot(Vec3::UnitZ()), 0.999);
    EXPECT_EQ(p.plan.steps.at(nut - 1).tools, std::vector<std::string>{"socket-13"});
  }
}

TEST(ConstraintsEndToEnd, NoPlanHasADisconnectedSubassembly) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  for (const char* sample : {"bolted", "bolted-covered", "bracket", "stack", "peg", "interlock"}) {
    if (!fs::exists(std::string(ASMPLAN_SAMPLES) + "/" + sample)) continue;
    Planned p = plan_sample(sample);
    ASSERT_EQ(p.plan.status, "complete") << sample;
    int nodes = 0;
    for_each_node(p.plan.tree, [&](const TreeNode& n) {
      std::vector<int> parts;
      for (const auto& name : tree_parts(n)) parts.push_back(p.a.find(name));
      ++nodes;
      EXPECT_EQ(contact_components(p.contacts, parts).size(), 1u) << sample << ": a tree node is not connected";
    });
    EXPECT_GE(nodes, static_cast<int>(2 * p.a.parts.size() - 1)) << sample;
    if (std::string(sample) == "stack" || std::string(sample) == "peg" || std::string(sample) == "interlock") {
      EXPECT_TRUE(p.plan.fasteners.empty()) << sample << ": no part of it is a fastener";
    }
  }
}

TEST(ConstraintsEndToEnd, RequiredSubassemblyIsATreeNode) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  std::string src = edited_sample("stack", "required", [](json& m) {
    m["subassemblies"] = json::array({{{"name", "middle"}, {"parts", {"block_2", "block_3"}}}});
  });
  Planned p = plan_product(src, "required");
  ASSERT_EQ(p.rc, 0);
  ASSERT_EQ(p.plan.status, "complete");
  bool found = false;
  for_each_node(p.plan.tree, [&](const TreeNode& n) {
    std::vector<std::string> np = tree_parts(n);
    std::set<std::string> s(np.begin(), np.end());
    if (s == std::set<std::string>{"block_2", "block_3"}) found = n.label == "middle";
  });
  EXPECT_TRUE(found) << "no tree node {block_2, block_3} labelled middle";
}

TEST(ConstraintsEndToEnd, BadRulesExitWith2NamingTheRule) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  struct Case { const char* label; const char* sample; std::function<void(json&)> edit; const char* message; } cases[] = {
      {"cycle", "stack", [](json& m) {
         m["rules"]["precedence"] = json::array({{{"before", "block_1"}, {"after", "block_2"}},
                                                 {{"before", "block_2"}, {"after", "block_1"}}});
       }, "contradictory precedence, a cycle: block_1 before block_2 before block_1"},
      {"disconnected", "stack", [](json& m) {
         m["subassemblies"] = json::array({{{"name", "ends"}, {"parts", {"block_1", "block_4"}}}});
       }, "subassemblies[0] \"ends\": the required subassembly is not connected"},
      // An unknown tool in product.json is refused by asmplan-import now (tests/test_importers.cpp); the plan
      // stage's own check of assembly.json is tested in tests/test_pipeline.cpp (PlanStage.UnknownTool...).
  };
  for (const auto& c : cases) {
    std::string src = edited_sample(c.sample, c.label, c.edit);
    Planned p = plan_product(src, c.label);
    EXPECT_EQ(p.rc, kExitInput) << c.label;
    EXPECT_FALSE(fs::exists(p.dir + "/plan.json")) << c.label << ": no plan on bad input";
    EXPECT_TRUE(has(p.err, c.message)) << c.label << ": " << p.err;
  }
}

TEST(ConstraintsEndToEnd, UndeclaredScrewsAreDetectedAndMatchedToTheSameTools) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  // The bolted samples without any fastener or tool declaration: the screws are found by name, their
  // heads (round: hex_socket; hexagonal: hex) and M4 size estimated from the meshes.
  struct Case { const char* sample; const char* tool; } cases[] = {{"bolted", "hex-key-3"}, {"bolted-covered", "socket-7"}};
  for (const auto& c : cases) {
    std::string src = edited_sample(c.sample, std::string("undeclared-") + c.sample, [](json& m) {
      m.erase("fasteners");
      m.erase("tools");
    });
    Planned p = plan_product(src, std::string("undeclared-") + c.sample);
    ASSERT_EQ(p.rc, 0) << c.sample << ": " << p.err;
    ASSERT_EQ(p.plan.fasteners.size(), 4u) << c.sample;
    for (const auto& f : p.plan.fasteners) {
      EXPECT_EQ(f.found_by, "name") << f.name;
      EXPECT_EQ(f.tool, c.tool) << f.name << ": " << f.why;
      EXPECT_EQ(f.fastens, (std::vector<std::string>{"base", "cover"})) << f.name;
    }
    for (const auto& s : p.plan.steps) {
      if (!s.fastener.empty()) {
        EXPECT_EQ(s.tools, std::vector<std::string>{c.tool}) << s.fastener;
      }
    }
    if (std::string(c.sample) == "bolted-covered") {
      EXPECT_LT(step_of(p.plan, "screw_1"), step_moving(p.plan, "lid"));
    }
  }
}

TEST(ConstraintsEndToEnd, FastenerSamplesPlanCompleteAndReplayClean) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  // samples/README.md derives each answer: the steps, and what goes in along which direction.
  struct Case {
    const char* sample;
    std::size_t steps;
    std::vector<std::pair<std::string, Vec3>> inserted;   // part (its own step) and insertion direction
  } cases[] = {
      {"captive-nuts", 5, {{"nut_1", -Vec3::UnitY()}, {"nut_2", Vec3::UnitY()}, {"bolt_1", -Vec3::UnitZ()}, {"bolt_2", -Vec3::UnitZ()}}},
      {"nut-seats", 6, {{"nut_1", Vec3::UnitZ()}, {"nut_2", Vec3::UnitZ()}, {"bolt_1", -Vec3::UnitZ()}, {"bolt_2", -Vec3::UnitZ()}}},
      {"slide-in-bracket", 6, {{"nut_1", Vec3::UnitZ()}, {"nut_2", Vec3::UnitZ()}, {"bolt_1", -Vec3::UnitZ()}, {"bolt_2", -Vec3::UnitZ()}}},
      {"wood-screws", 6, {{"s1", -Vec3::UnitZ()}, {"s2", -Vec3::UnitZ()}, {"s3", -Vec3::UnitZ()}, {"s4", -Vec3::UnitZ()}}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.sample);
    Planned p = plan_sample(c.sample);
    ASSERT_EQ(p.rc, 0) << p.err;
    ASSERT_EQ(p.plan.status, "complete");
    EXPECT_EQ(p.plan.steps.size(), c.steps);
    for (const auto& [part, dir] : c.inserted) {
      const Step* st = nullptr;
      for (const auto& s : p.plan.steps)
        if (s.moving == std::vector<std::string>{part}) st = &s;
      ASSERT_NE(st, nullptr) << part;
      EXPECT_GT(st->insert_direction.dot(dir), 0.999) << part;
    }
    for (const std::string nut : {"nut_1", "nut_2"}) {   // a nut precedes its bolt
      std::string bolt = "bolt_" + nut.substr(4);
      if (step_moving(p.plan, nut) > 0) {
        EXPECT_LT(step_moving(p.plan, nut), step_of(p.plan, bolt)) << nut;
      }
    }
    EXPECT_EQ(run(bin("asmplan-plan") + " -q --verify " + p.dir), 0) << "asmplan-plan --verify " << p.dir;
    if (std::string(c.sample) == "slide-in-bracket") {
      // Bracket and plate together are locked in the base: the nuts go in early, into the bracket alone,
      // and the bracket slides in with them along -X; a warning says so for each nut.
      int early = 0;
      for (const auto& w : p.plan.warnings) early += has(w, "goes in early") && has(w, "into {bracket");
      EXPECT_EQ(early, 2);
      bool slid = false;
      for (const auto& s : p.plan.steps)
        slid = slid || (std::find(s.moving.begin(), s.moving.end(), "bracket") != s.moving.end() &&
                        s.insert_direction.dot(-Vec3::UnitX()) > 0.999 && s.moving.size() == 3);
      EXPECT_TRUE(slid);
    }
  }
}

// ------------------------------------------------------------------ stability (issue 14, paper 8.3)

namespace {

// A scene whose contacts come from the contacts stage (find_contacts) at tolerance `tol`.
struct StabScene {
  Assembly a;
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
  // The parts that must be held for all of the scene to stay put with `base` fixed.
  std::vector<std::string> hold(int base, double tol = 0.01, const std::vector<ndbg::FastenerSpec>& f = {},
                                ndbg::PartSet S = {}) {
    a.tolerance = tol;
    ContactSettings cs;
    cs.tolerance = tol;
    ContactSet c = find_contacts(a, meshes, cs);
    StabilitySettings st;
    StabilityModel m = make_stability_model(a, meshes, c, f, {}, st);
    if (S.empty())
      for (const auto& p : a.parts) S.push_back(p.id);
    std::vector<std::string> out;
    for (int k : find_hold(m, S, base).hold) out.push_back(a.parts[k].name);
    return out;
  }
};

using Names = std::vector<std::string>;

// A prism of `n` facets along X from x0 to x1, circumradius r, axis at (y, z) = (0, cz); phase 0 puts a
// vertex straight down, pi / n a facet.
Mesh lying_cylinder(double r, int n, double x0, double x1, double cz, double phase) {
  Mesh m;
  for (int k = 0; k < n; ++k) {
    double t = -M_PI / 2 + phase + 2 * M_PI * k / n;
    m.vertices.emplace_back(x0, r * std::cos(t), cz + r * std::sin(t));
    m.vertices.emplace_back(x1, r * std::cos(t), cz + r * std::sin(t));
  }
  m.vertices.emplace_back(x0, 0, cz);
  m.vertices.emplace_back(x1, 0, cz);
  auto c0 = static_cast<std::uint32_t>(2 * n), c1 = c0 + 1;
  for (int k = 0; k < n; ++k) {
    std::uint32_t i0 = 2 * k, i1 = i0 + 1, j0 = 2 * ((k + 1) % n), j1 = j0 + 1;
    m.triangles.push_back({i0, j1, i1});
    m.triangles.push_back({i0, j0, j1});
    m.triangles.push_back({c0, j0, i0});
    m.triangles.push_back({c1, i1, j1});
  }
  return m;
}

Mesh uv_sphere(double r, Vec3 c, int rings, int sides) {
  Mesh m;
  auto at = [&](int i, int j) {
    double th = M_PI * i / rings, ph = 2 * M_PI * j / sides;
    return Vec3(c + Vec3(r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), -r * std::cos(th)));
  };
  auto v = [&](int i, int j) {
    m.vertices.push_back(at(i, j));
    return static_cast<std::uint32_t>(m.vertices.size() - 1);
  };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < sides; ++j) {
      if (i > 0) m.triangles.push_back({v(i, j), v(i, j + 1), v(i + 1, j)});
      if (i + 1 < rings) m.triangles.push_back({v(i, j + 1), v(i + 1, j + 1), v(i + 1, j)});
    }
  return m;
}

}  // namespace

// A headed pin (shank radius 3.2, z 0-15; head radius 5.5, z 15-18) in the bore of a round block (z 0-15),
// its head standing 3 mm proud, or flush in a counterbore (z 15-18). A gripping tool closes on what stands
// proud: the jaws of pliers-circlip-140 (40 mm long, opening 20) grip the head above the block, where they
// used to reach 20 mm below its top into the block; pliers-needle-150 open only 8 mm, less than the 11 mm
// head; a flush head cannot be gripped at all. Exact (same facets) and tessellated (44-gon bore, 87-gon
// shank, 60-gon head; a 90-gon counterbore) meshes, contacts from the contacts stage.
TEST(ConstraintsHooks, GripToolsCloseOnWhatStandsProudAndMustOpenWideEnough) {
  struct Facets { int bore, shank, head, counterbore; } variants[] = {{24, 24, 24, 24}, {44, 87, 60, 90}};
  for (const auto& v : variants)
    for (bool flush : {false, true})
      for (const char* tool : {"pliers-circlip-140", "pliers-needle-150"}) {
        StabScene s;
        s.a.name = "pinned";
        Mesh block;
        add_ring(block, 3.2, 15, 0, 15, 64, v.bore);
        if (flush) add_ring(block, 5.5, 15, 15, 18, 64, v.counterbore);
        s.add("block", block);
        Mesh pin;
        add_prism(pin, 3.2, 0, 15, v.shank);
        add_prism(pin, 5.5, 15, 18, v.head);
        s.add("pin", pin);
        FastenerDecl f;
        f.part = "pin";
        f.tool = tool;
        s.a.fasteners.push_back(f);
        s.a.tolerance = 0.05;
        ContactSettings cs;
        cs.tolerance = 0.05;
        ContactSet c = find_contacts(s.a, s.meshes, cs);
        ndbg::Hooks h = make_hooks(s.a, s.meshes, c, builtin_tool_library());
        ASSERT_EQ(h.fasteners.size(), 1u);
        auto p = h.place_fastener(0, {0, 1});
        std::string what = std::string(tool) + (flush ? ", flush" : ", proud") + ", facets " + std::to_string(v.shank);
        if (!flush && std::string(tool) == "pliers-circlip-140") {
          ASSERT_TRUE(p.ok) << what << ": " << p.why_not;
          EXPECT_EQ(p.tools, std::vector<std::string>{tool}) << what;
          EXPECT_NEAR(p.insert_direction.z(), -1, 1e-9) << what;
        } else if (!flush) {
          EXPECT_FALSE(p.ok) << what;
          EXPECT_TRUE(has(p.why_not, "do not open wide enough for pin")) << what << ": " << p.why_not;
        } else {
          EXPECT_FALSE(p.ok) << what;
          EXPECT_TRUE(has(p.why_not, "obstructed by block")) << what << ": " << p.why_not;
        }
      }
}

TEST(ConstraintsStability, MassPropertiesByTheDivergenceTheorem) {
  MassProperties b = mass_properties(box({1, 2, 3}, {3, 6, 9}));
  EXPECT_NEAR(b.volume, 2 * 4 * 6, 1e-9);
  EXPECT_NEAR((b.com - Vec3(2, 4, 6)).norm(), 0, 1e-12);
  Mesh hex;
  add_prism(hex, 2, 1, 4, 6, Vec3(5, -1, 0));   // hexagon of circumradius 2: area 3 sqrt(3) / 2 r^2
  MassProperties h = mass_properties(hex);
  EXPECT_NEAR(h.volume, 1.5 * std::sqrt(3.0) * 4 * 3, 1e-9);
  EXPECT_NEAR((h.com - Vec3(5, -1, 2.5)).norm(), 0, 1e-12);
  Mesh two = box({0, 0, 0}, {1, 1, 1});          // two unit cubes: the centre of mass halfway
  add_box(two, {3, 0, 0}, {4, 1, 1});
  EXPECT_NEAR((mass_properties(two).com - Vec3(2, 0.5, 0.5)).norm(), 0, 1e-12);
}

TEST(ConstraintsStability, BridgeStandsOnTwoPostsAndTipsOnOne) {
  StabScene s;
  int slab = s.add("slab", box({-120, -30, -12}, {120, 30, 0}));
  s.add("post_left", box({-90, -20, 0}, {-70, 20, 50}));
  int right = s.add("post_right", box({70, -20, 0}, {90, 20, 50}));
  int beam = s.add("beam", box({-100, -20, 50}, {100, 20, 62}));
  EXPECT_EQ(s.hold(slab), Names{});
  // Without the left post the beam's centre of mass (x = 0) is 70 mm beyond its one support (x 70..90).
  EXPECT_EQ(s.hold(slab, 0.01, {}, {slab, right, beam}), Names{"beam"});
}

TEST(ConstraintsStability, LongBlockOnASmallPedestalNeedsHolding) {
  StabScene s;
  int slab = s.add("slab", box({-150, -40, -10}, {150, 40, 0}));
  int ped = s.add("pedestal", box({-5, -5, 0}, {5, 5, 20}));
  s.add("long_block", box({-20, -10, 20}, {180, 10, 30}));   // centre of mass at x = 80
  EXPECT_EQ(s.hold(slab), Names{"long_block"});
  EXPECT_EQ(s.hold(slab, 0.01, {}, {slab, ped}), Names{});
  // Centred on the pedestal (10 mm tall block over a 10 x 10 top: tilt margin atan(5/5) = 45 deg): stable.
  StabScene c;
  int slab2 = c.add("slab", box({-150, -40, -10}, {150, 40, 0}));
  c.add("pedestal", box({-5, -5, 0}, {5, 5, 20}));
  c.add("block", box({-30, -10, 20}, {30, 10, 30}));
  EXPECT_EQ(c.hold(slab2), Names{});
}

TEST(ConstraintsStability, StaircaseOfBoxesStandsWhileTheUpperCentreOfMassIsSupported) {
  // Boxes 60 x 40 x 20, each shifted +dx over the one below. dx = 15: the top two boxes' centre of mass
  // (x = 52.5) lies 7.5 mm inside the first box's edge (x = 60), 20 mm above it: atan(7.5 / 20) = 20.6 deg
  // > the 8 deg margin: stable. dx = 25: it lies at x = 67.5, beyond the edge (x = 60): one box must be
  // held, and one is enough: box_2 (box_3's centre of mass x = 80 is 5 mm inside box_2's top, 10 mm above
  // it: 26.6 deg) or box_3 (box_2 alone, x = 55, is 5 mm inside box_1's edge, 10 mm above it: 26.6 deg).
  for (double dx : {15.0, 25.0}) {
    StabScene s;
    for (int k = 0; k < 3; ++k)
      s.add("box_" + std::to_string(k + 1), box({dx * k, -20, 20.0 * k}, {60 + dx * k, 20, 20.0 * (k + 1)}));
    Names h = s.hold(0);
    if (dx < 20) EXPECT_EQ(h, Names{}) << "dx " << dx;
    else EXPECT_TRUE(h == Names{"box_2"} || h == Names{"box_3"}) << "dx " << dx << ": " << h.size() << " held";
  }
}

TEST(ConstraintsStability, NutUnderAPlateFallsUntilItsBoltEngages) {
  StabScene s;
  int plate = s.add("plate", plate_with_hole(20, 2.2, 0, 6));
  Mesh nut;
  add_ring(nut, 2, 4, -3.2, 0, 6, 24);
  int nu = s.add("nut", nut);
  Mesh bolt;
  add_prism(bolt, 2, -3.2, 6, 24);
  add_prism(bolt, 4, 6, 10, 6);
  int bo = s.add("bolt", bolt);
  std::vector<ndbg::FastenerSpec> f(2);
  f[0].part = bo;
  f[0].fastens = {plate};
  f[1].part = nu;
  f[1].fastens = {plate};
  f[1].after = {bo};
  EXPECT_EQ(s.hold(plate, 0.01, f, {plate, nu}), Names{"nut"});   // pressed up against the plate: falls
  EXPECT_EQ(s.hold(plate, 0.01, f, {plate, bo}), Names{});       // the head rests on the plate
  EXPECT_EQ(s.hold(plate, 0.01, f), Names{});                    // bolt and nut engaged: one body
  EXPECT_EQ(s.hold(plate, 0.01, {}, {plate, nu, bo}), Names{"nut"});   // no fasteners: the nut hangs free
}

TEST(ConstraintsStability, BallOnAFlatFaceRolls) {
  for (int rings : {12, 24, 48}) {
    StabScene s;
    int plate = s.add("plate", box({-60, -60, -10}, {60, 60, 0}));
    s.add("ball", uv_sphere(20, {0, 0, 20}, rings, 2 * rings));
    EXPECT_EQ(s.hold(plate), Names{"ball"}) << rings << " rings";
  }
}

TEST(ConstraintsStability, CylinderLyingOnAPlateRollsWhateverItsFacets) {
  // A roller of radius 100 and length 100 lying along X, sunk d = 0.2 mm into the plate (contact tolerance
  // 0.3, so not an interference): its contact patch is the strip where it is within the tolerance of the
  // plate, half-width w = sqrt(2 r (d + tol)) = 10 mm (a little more for a polygon: its flats), under its
  // centre of mass r - d = 99.8 mm above: it survives a tilt of atan(10 / 99.8) = 5.7 deg (6.4 deg for 64
  // facets, a facet down) < the 8 deg margin, so it rolls: held, whatever the facets and their phase.
  // The same box lying the same way stands (45 deg).
  for (int n : {64, 90, 128})
    for (double phase : {0.0, M_PI / n}) {
      StabScene s;
      int plate = s.add("plate", box({-80, -120, -10}, {80, 120, 0}));
      double low = phase > 0 ? 100 * std::cos(M_PI / n) : 100.0;   // centre height over its lowest point
      s.add("cylinder", lying_cylinder(100, n, -50, 50, low - 0.2, phase));
      EXPECT_EQ(s.hold(plate, 0.3), Names{"cylinder"}) << n << " facets, phase " << phase;
    }
  StabScene b;
  int plate = b.add("plate", box({-80, -120, -10}, {80, 120, 0}));
  b.add("bar", box({-50, -100, -0.2}, {50, 100, 199.8}));
  EXPECT_EQ(b.hold(plate, 0.3), Names{});
}

TEST(ConstraintsStability, TheContactToleranceWidensASmallCylindersSupport) {
  // The limit of reading support from contact patches: a cylinder of radius 10 sunk 0.3 mm with a contact
  // tolerance of 0.5 gets a strip of half-width sqrt(2 x 10 x 0.8) = 4 mm under a centre of mass 9.7 mm
  // up: atan(4 / 9.7) = 22 deg > 8 deg, so it is reported stable (docs/stability.md, "Limits").
  for (int n : {24, 48, 96}) {
    StabScene s;
    int plate = s.add("plate", box({-80, -40, -10}, {80, 40, 0}));
    s.add("cylinder", lying_cylinder(10, n, -50, 50, 10 - 0.3, 0));
    EXPECT_EQ(s.hold(plate, 0.5), Names{}) << n << " facets";
  }
}

TEST(ConstraintsStability, HoldsAreMemoisedByPartSet) {
  StabScene s;
  int slab = s.add("slab", box({-150, -40, -10}, {150, 40, 0}));
  s.add("pedestal", box({-5, -5, 0}, {5, 5, 20}));
  s.add("long_block", box({-20, -10, 20}, {180, 10, 30}));
  s.a.tolerance = 0.01;
  ContactSettings cs;
  cs.tolerance = 0.01;
  StabilityModel m = make_stability_model(s.a, s.meshes, find_contacts(s.a, s.meshes, cs), {}, {}, {});
  EXPECT_EQ(stability_base(m, {0, 1, 2}), slab);
  EXPECT_EQ(stability_base(m, {1, 2}), 2);   // the largest part when the base part is missing
  StabilityCheck check(&m);
  EXPECT_EQ(check({0, 1, 2}, slab), std::vector<int>{2});
  EXPECT_EQ(check({0, 1, 2}, slab), std::vector<int>{2});
  EXPECT_EQ(check.calls(), 2);
  EXPECT_EQ(check.computed(), 1);
}

// End to end: the stability samples (samples/README.md derives each answer) planned by asmplan-plan. The
// expected hold is a function of the subassembly S after the step (its base and moving sides), so the
// answers hold whatever order the search picks.
TEST(ConstraintsSamples, StabilityOfEveryStepAsDerivedInTheReadme) {
  if (!have_stage_binaries() || !fs::exists(bin("asmplan-plan")))
    GTEST_SKIP() << "asmplan-import / asmplan-contacts / asmplan-plan not built in " << ASMPLAN_BIN;
  using Rule = std::function<Names(const std::set<std::string>& S)>;
  auto none = [](const std::set<std::string>&) { return Names{}; };
  auto if_in = [](const std::string& part) {   // that part, once it is in S
    return [part](const std::set<std::string>& S) { return S.count(part) ? Names{part} : Names{}; };
  };
  // nut-seats: a nut pressed up into its seat falls until its bolt is in (then they are one body).
  auto nuts = [](const std::set<std::string>& S) {
    Names h;
    for (const char* k : {"1", "2"})
      if (S.count(std::string("nut_") + k) && !S.count(std::string("bolt_") + k)) h.push_back(std::string("nut_") + k);
    return h;
  };
  const std::map<std::string, Rule> expect = {
      {"bridge", none}, {"staircase", none}, {"pedestal", if_in("long_block")}, {"ball", if_in("ball")}, {"nut-seats", nuts}};
  for (const auto& [sample, rule] : expect) {
    std::string dir = work_dir(sample);
    ASSERT_EQ(run(bin("asmplan-plan") + " -q " + dir), 0) << sample;
    json plan = read_json_file(dir + "/plan.json");
    ASSERT_FALSE(plan["steps"].empty()) << sample;
    int held = 0;
    for (const auto& st : plan["steps"]) {
      std::set<std::string> S;
      for (const char* side : {"base", "moving"})
        for (const auto& n : st[side]) S.insert(n.get<std::string>());
      Names want = rule(S);
      held += !want.empty();
      EXPECT_EQ(st["hold"].get<Names>(), want) << sample << " step " << st["index"];
      EXPECT_EQ(st["stable"].get<bool>(), want.empty()) << sample << " step " << st["index"];
    }
    EXPECT_EQ(held > 0, sample == "pedestal" || sample == "ball" || sample == "nut-seats") << sample;
  }
}

// ------------------------------------------------------------------ stability, session 3 (issue 14)

namespace {

// A shaft standing in a bearing ring on a base plate, a spacer on the shaft's collar, optionally a hub on
// the spacer joined to the shaft (as an impeller nut joins them): the pump's rear half. `n` facets for
// the shaft and the hub, `n_in` for the bores (crossing tessellations when they differ); `sink` mm of
// each seat's overlap (a part sunk into what carries it), `tol` the contact tolerance. Part ids: 0 base
// plate, 1 bearing, 2 shaft, 3 spacer, 4 hub. With `bearing` false the bearing lies under the plate and
// the shaft hangs with its journal in the plate's bore, its collar 10 mm above the plate: nothing carries it.
struct ShaftStack {
  Assembly a;
  std::vector<Mesh> meshes;
  std::vector<int> unit;
  StabilityModel model;
  ShaftStack(int n, int n_in, double sink, double tol, bool hub, bool bearing = true) {
    auto add = [&](const std::string& name, Mesh m) {
      Part p;
      p.id = static_cast<int>(a.parts.size());
      p.name = name;
      p.box = bounds(m);
      p.volume = signed_volume(m);
      a.parts.push_back(p);
      meshes.push_back(std::move(m));
    };
    Mesh plate;
    add_ring(plate, 10, 40, -10, 0, n, n_in);   // a bore r 10 for the journal
    add("plate", plate);
    Mesh ring;
    if (bearing) add_ring(ring, 10, 20, 0, 20, n, n_in);   // on the plate, the journal in its bore
    else add_ring(ring, 10, 20, -30, -10, n, n_in);          // under the plate: carries nothing
    add("bearing", ring);
    Mesh shaft;   // journal r 10 (z 1..20), collar r 14 (z 20..24) on the bearing, r 12 up to z 100
    double z = bearing ? 20 - sink : 10;       // the collar's underside
    add_prism(shaft, 10, z - 19, z, n);
    add_prism(shaft, 14, z, z + 4, n);
    add_prism(shaft, 12, z + 4, z + 80, n);
    add("shaft", shaft);
    Mesh spacer;   // on the collar, around the shaft
    add_ring(spacer, 12, 16, z + 4 - sink, z + 14, n, n_in);
    add("spacer", spacer);
    if (hub) {
      Mesh h;
      add_ring(h, 12, 30, z + 14 - sink, z + 24, n, n_in);
      add("hub", h);
    }
    unit.resize(a.parts.size());
    std::iota(unit.begin(), unit.end(), 0);
    if (hub) unit[4] = 2;   // hub and shaft: one rigid body
    a.tolerance = tol;
    ContactSettings cs;
    cs.tolerance = tol;
    ContactSet c = find_contacts(a, meshes, cs);
    model = make_stability_model(a, meshes, c, {}, unit, StabilitySettings{});
  }
  HoldResult hold(ndbg::PartSet S = {}) const {
    if (S.empty())
      for (const auto& p : a.parts) S.push_back(p.id);
    return find_hold(model, S, 0);
  }
};

struct Mesher {
  const char* label;
  int n, n_in;
  double sink, tol;
};
const Mesher kMeshers[] = {{"exact squares", 4, 4, 0.0, 0.01},
                           {"24 facets in 24", 24, 24, 0.0, 0.01},
                           {"64 facets in 44, sunk 0.2", 64, 44, 0.2, 0.3},
                           {"90 facets in 64, sunk 0.1", 90, 64, 0.1, 0.3}};

}  // namespace

// The certificate passes each body's load to what it rests on, whatever their heights: the spacer (its
// centre of mass at z 29) rests on the collar of the taller shaft (z 51), the shaft on the bearing, the
// bearing on the plate. Stable, proven without an LP, exact and tessellated.
TEST(ConstraintsStability3, ASpacerOnATallShaftsCollarIsCertifiedWithoutAnLP) {
  for (const auto& ms : kMeshers) {
    SCOPED_TRACE(ms.label);
    ShaftStack s(ms.n, ms.n_in, ms.sink, ms.tol, false);
    HoldResult r = s.hold();
    EXPECT_TRUE(r.hold.empty()) << r.hold.size() << " held";
    EXPECT_EQ(r.lps, 0);
  }
}

// A cycle: the hub (joined to the shaft) rests on the spacer and the spacer on the shaft's collar. The
// lighter spacer goes first in the certificate and passes its weight to the shaft: stable, no LP.
TEST(ConstraintsStability3, ASpacerClampedBetweenCollarAndHubIsCertifiedWithoutAnLP) {
  for (const auto& ms : kMeshers) {
    SCOPED_TRACE(ms.label);
    ShaftStack s(ms.n, ms.n_in, ms.sink, ms.tol, true);
    HoldResult r = s.hold();
    EXPECT_TRUE(r.hold.empty()) << r.hold.size() << " held";
    EXPECT_EQ(r.lps, 0);
  }
}

// Without the bearing the shaft hangs in the plate's bore: its body (shaft and hub) and the spacer rest
// on each other and on nothing else, so each passes the forced-hold test (it stands if the other were
// fixed) and together they fall. Found without an LP; holding the heavier body (the shaft's: named by
// its larger part) is enough, and proven smallest (one of two free bodies).
TEST(ConstraintsStability3, TwoBodiesRestingOnlyOnEachOtherFallWithoutAnLP) {
  for (const auto& ms : kMeshers) {
    SCOPED_TRACE(ms.label);
    ShaftStack s(ms.n, ms.n_in, ms.sink, ms.tol, true, false);
    HoldResult r = s.hold({0, 2, 3, 4});
    int heavier = s.a.parts[2].volume > s.a.parts[4].volume ? 2 : 4;
    EXPECT_EQ(r.hold, std::vector<int>{heavier});
    EXPECT_TRUE(r.minimum);
    EXPECT_EQ(r.lps, 0);
  }
}

// The post-pass asks about each step's subassembly resting on its base side's base part (the declared
// base part, else the largest part of the base side that is no fastener), as the AND/OR search does
// (ndbg/andor.cpp hold_base), even when the moving side holds a larger part.
TEST(ConstraintsStability3, EachStepRestsOnItsBaseSidesBasePart) {
  StabilityModel m;
  m.volume = {10, 50, 20, 5};
  m.is_fastener = {0, 0, 0, 1};
  m.base_part = -1;
  Plan plan;
  auto step = [&](Names base, Names moving) {
    Step s;
    s.base = std::move(base);
    s.moving = std::move(moving);
    plan.steps.push_back(s);
  };
  step({"a"}, {"b"});          // b (50) is larger, but the step stands on a
  step({"a", "b"}, {"c"});     // b
  step({"d"}, {"a", "b", "c"});   // a fastener alone on the base side: it
  Names names = {"a", "b", "c", "d"};
  std::vector<std::pair<ndbg::PartSet, int>> asked;
  annotate_stability(plan, names, m, [&](const ndbg::PartSet& S, int base) {
    asked.push_back({S, base});
    return base == 1 ? std::vector<int>{2} : std::vector<int>{};
  });
  ASSERT_EQ(asked.size(), 3u);
  EXPECT_EQ(asked[0], std::make_pair(ndbg::PartSet{0, 1}, 0));
  EXPECT_EQ(asked[1], std::make_pair(ndbg::PartSet{0, 1, 2}, 1));
  EXPECT_EQ(asked[2], std::make_pair(ndbg::PartSet{0, 1, 2, 3}, 3));
  EXPECT_TRUE(plan.steps[0].stable);
  EXPECT_EQ(plan.steps[1].hold, Names{"c"});
  EXPECT_FALSE(plan.steps[1].stable);
  m.base_part = 2;   // the declared base part wins when the base side has it
  plan.steps.resize(1);
  plan.steps[0].base = {"c", "b"};
  asked.clear();
  annotate_stability(plan, names, m, [&](const ndbg::PartSet& S, int base) {
    asked.push_back({S, base});
    return std::vector<int>{};
  });
  EXPECT_EQ(asked.at(0).second, 2);
}

namespace {

// A convex profile in the (x, z) plane, counter-clockwise seen from -y, extruded along y from y0 to y1.
Mesh extruded_y(const std::vector<std::pair<double, double>>& xz, double y0, double y1) {
  Mesh m;
  auto n = static_cast<std::uint32_t>(xz.size());
  for (auto [x, z] : xz) {
    m.vertices.emplace_back(x, y0, z);
    m.vertices.emplace_back(x, y1, z);
  }
  for (std::uint32_t k = 0; k < n; ++k) {
    std::uint32_t i0 = 2 * k, i1 = i0 + 1, j0 = 2 * ((k + 1) % n), j1 = j0 + 1;
    m.triangles.push_back({i0, j1, j0});
    m.triangles.push_back({i0, i1, j1});
  }
  for (std::uint32_t k = 1; k + 1 < n; ++k) {
    m.triangles.push_back({0, 2 * k, 2 * (k + 1)});           // the y0 cap faces -y
    m.triangles.push_back({1, 2 * (k + 1) + 1, 2 * k + 1});   // the y1 cap faces +y
  }
  return m;
}

void write_ascii_stl(const std::string& path, const Mesh& m) {
  std::ofstream o(path);
  o << "solid part\n";
  for (const auto& t : m.triangles) {
    o << " facet normal 0 0 0\n  outer loop\n";
    for (auto i : t) o << "   vertex " << m.vertices[i].x() << " " << m.vertices[i].y() << " " << m.vertices[i].z() << "\n";
    o << "  endloop\n endfacet\n";
  }
  o << "endsolid part\n";
}

// A slab (the base), two walls 20 x 80 x 40 on it and between them, in a 4 mm slot, a fin 4 x 80 x 60:
// alone or against one wall the fin tips under an 8 deg tilt away from it (atan(2 / 30) = 3.8 deg); in
// the slot both walls stop it. `sink`: the walls and the fin sunk that far into the slab and the fin that
// much wider than the slot (overlaps, within the contact tolerance); `chamfer`: the top edges of walls
// and fin chamfered (more facets, slanted contacts at the rims). Writes the product, returns its dir.
std::string fin_slot(const std::string& label, double sink, double chamfer) {
  fs::path dir = fs::temp_directory_path() / ("asmplan-test-constraints-fin-" + label + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  double c = chamfer, w = 2 + sink / 2;
  auto cut = [&](std::vector<std::pair<double, double>> xz) {   // no chamfer: no repeated corners
    if (c == 0) xz.erase(std::unique(xz.begin(), xz.end()), xz.end());
    if (c == 0 && xz.size() > 1 && xz.front() == xz.back()) xz.pop_back();
    return xz;
  };
  std::vector<std::pair<std::string, Mesh>> parts = {
      {"slab", box({-60, -60, -10}, {60, 60, 0})},
      {"wall_a", extruded_y(cut({{-22, -sink}, {-2, -sink}, {-2, 40 - c}, {-2 - c, 40}, {-22 + c, 40}, {-22, 40 - c}}), -40, 40)},
      {"wall_b", extruded_y(cut({{2, -sink}, {22, -sink}, {22, 40 - c}, {22 - c, 40}, {2 + c, 40}, {2, 40 - c}}), -40, 40)},
      {"fin", extruded_y(cut({{-w, -sink}, {w, -sink}, {w, 60 - c}, {w - c, 60}, {-w + c, 60}, {-w, 60 - c}}), -40, 40)}};
  json m = {{"name", "fin-slot"}, {"units", "mm"}, {"up", "+Z"}, {"parts", json::array()},
            {"settings", {{"contact_tolerance", 0.3}}}};
  for (auto& [name, mesh] : parts) {
    write_ascii_stl((dir / (name + ".stl")).string(), mesh);
    m["parts"].push_back({{"name", name}, {"file", name + ".stl"}});
  }
  std::ofstream(dir / "product.json") << m.dump(2) << "\n";
  return dir.string();
}

}  // namespace

// With the AND/OR search off, the greedy plan prefers stable steps among otherwise equal candidates: both
// walls before the fin. Without the holds term the same greedy plan puts the fin in first (held), which
// shows the tie-break is what orders it. Exact boxes, overlaps of 0.2 mm, chamfered rims.
TEST(ConstraintsEndToEnd3, GreedyPlanPutsTheFinInAfterBothWalls) {
  if (!have_stage_binaries() || !fs::exists(bin("asmplan-plan")))
    GTEST_SKIP() << "asmplan-import / asmplan-contacts / asmplan-plan not built in " << ASMPLAN_BIN;
  struct Variant {
    const char* label;
    double sink, chamfer;
  };
  for (const Variant& v : {Variant{"exact", 0, 0}, Variant{"overlaps", 0.2, 0}, Variant{"chamfers", 0.1, 1.0}}) {
    SCOPED_TRACE(v.label);
    std::string product = fin_slot(v.label, v.sink, v.chamfer), dir = product + "-out";
    fs::remove_all(dir);
    ASSERT_EQ(run(bin("asmplan-import") + " -q " + product + " -o " + dir), 0);
    ASSERT_EQ(run(bin("asmplan-contacts") + " -q " + dir), 0);
    auto plan = [&](const std::string& args) {
      EXPECT_EQ(run(bin("asmplan-plan") + " -q --search-budget 0 " + args + " " + dir), 0) << args;
      return plan_from_json(read_json_file(dir + "/plan.json"), "plan.json");
    };
    Plan with = plan("");
    ASSERT_EQ(with.steps.size(), 3u);
    EXPECT_EQ(with.steps.back().moving, Names{"fin"});
    for (const auto& st : with.steps) EXPECT_TRUE(st.stable) << st.moving.at(0) << " held: " << st.hold.size();
    Plan without = plan("--objective holds=0");
    int held = 0;
    for (const auto& st : without.steps) held += !st.stable;
    EXPECT_GT(held, 0);
  }
}

// The certificate of a chain follows the plan's steps: a slab, then three bricks 40 x 20 x 20 in a row,
// then a second row offset by half a brick. Each step until the last is certified by updating the last
// certificate, as find_hold certifies it from scratch; the last brick's centre of mass lies over the
// edge of the one under it (x = 120: a knife edge) and the update refuses it, as find_hold holds it.
// Taking the bricks away again in reverse order follows too. Exact boxes, and bricks with 1 mm chamfers
// on their long edges sunk 0.1 mm into what carries them.
TEST(ConstraintsStability3, AChainOfStepsUpdatesTheLastCertificateAsFindHoldDecides) {
  for (double c : {0.0, 1.0}) {
    SCOPED_TRACE(c > 0 ? "chamfered, sunk 0.1" : "exact");
    double sink = c > 0 ? 0.1 : 0;
    StabScene s;
    s.add("slab", box({-20, -20, -10}, {160, 20, 0}));
    auto brick = [&](const std::string& name, double x0, double z0) {
      z0 -= sink;
      std::vector<std::pair<double, double>> xz = {{x0 + c, z0}, {x0 + 40 - c, z0}, {x0 + 40, z0 + c}, {x0 + 40, z0 + 20 - c},
                                                   {x0 + 40 - c, z0 + 20}, {x0 + c, z0 + 20}, {x0, z0 + 20 - c}, {x0, z0 + c}};
      if (c == 0) xz = {{x0, z0}, {x0 + 40, z0}, {x0 + 40, z0 + 20}, {x0, z0 + 20}};
      s.add(name, extruded_y(xz, -10, 10));
    };
    brick("r1a", 0, 0);
    brick("r1b", 40, 0);
    brick("r1c", 80, 0);
    brick("r2a", 20, 20);
    brick("r2b", 60, 20);
    brick("r2c", 100, 20);   // centre of mass x = 120, over the edge of r1c (x 80..120)
    s.a.tolerance = c > 0 ? 0.3 : 0.01;
    ContactSettings cs;
    cs.tolerance = s.a.tolerance;
    StabilityModel m = make_stability_model(s.a, s.meshes, find_contacts(s.a, s.meshes, cs), {}, {}, {});
    StabilityChain ch;
    ASSERT_TRUE(chain_build(m, {0, 1}, 0, ch));
    ndbg::PartSet S = {0, 1};
    for (int k = 2; k <= 6; ++k) {
      ndbg::PartSet next = S;
      next.push_back(k);
      bool stable = find_hold(m, next, 0).hold.empty();
      EXPECT_EQ(stable, k < 6) << "brick " << k;
      EXPECT_EQ(chain_extend(m, next, 0, ch), stable) << "brick " << k;
      if (!stable) break;
      EXPECT_EQ(ch.S, next);
      S = next;
    }
    for (int k = 5; k >= 2; --k) {   // and apart again, top first
      ndbg::PartSet prev(S.begin(), S.end() - 1);
      EXPECT_TRUE(chain_extend(m, prev, 0, ch)) << "without brick " << k;
      S = prev;
    }
    EXPECT_FALSE(find_hold(m, {0, 1, 4}, 0).hold.empty());   // r2a alone on r1a: x = 40, over its edge
    EXPECT_FALSE(chain_extend(m, {0, 1, 4}, 0, ch));
    EXPECT_FALSE(chain_extend(m, {0, 2, 3}, 0, ch));   // two parts apart from the chain: no update
  }
}

// ------------------------------------------------------- geometry outranks names, driven last (issue 22)

// A square or rectangular nut (a flat plate with a hole, not axisymmetric) is a ring about its thinnest
// axis with head type "square", sized across its flats; a plain block of the same size is not a ring.
// Exact (boxes around a square hole) and tessellated (a square outline round a hole of 24 and 40 facets,
// stretched to 20 x 15).
TEST(ConstraintsShape22, SquareNutsAreFlatRingsSizedAcrossFlats) {
  auto stretched = [](Mesh m) {
    for (auto& v : m.vertices) v = Vec3(v.x(), 0.75 * v.y(), v.z());
    return m;
  };
  auto square_ring = [](int n_in) {
    Mesh m;
    add_ring(m, 3.2, 10 * std::sqrt(2.0), 0, 3, 4, n_in);
    for (auto& v : m.vertices) v = Vec3((v.x() + v.y()) / std::sqrt(2.0), (v.y() - v.x()) / std::sqrt(2.0), v.z());   // flats on the axes
    return m;
  };
  // size: twice the hole's nearest vertex from the axis (the square hole's corners 3 x 2.25; the round
  // hole of radius 3.2 stretched to 2.4 across y)
  struct Case { const char* label; Mesh mesh; bool ring; double across, size; };
  std::vector<Case> cases;
  cases.push_back({"exact 20 x 15 x 3, square hole", stretched(plate_with_hole(10, 3, 0, 3)), true, 15, 7.5});
  cases.push_back({"20 x 15 x 3, hole of 24 facets", stretched(square_ring(24)), true, 15, 4.8});
  cases.push_back({"20 x 20 x 3, hole of 40 facets", square_ring(40), true, 20, 6.4});
  cases.push_back({"plain block 20 x 15 x 3", box({-10, -7.5, 0}, {10, 7.5, 3}), false, 15, 0});
  cases.push_back({"plate 40 x 40 x 5 with a hole of 4 (a ring, not a nut)", plate_with_hole(20, 2, 0, 5), true, 40, 5.657});
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    FastenerShape s = analyse_fastener_shape(c.mesh);
    ASSERT_TRUE(s.valid);
    EXPECT_FALSE(s.axisymmetric && c.across == 15);
    EXPECT_EQ(s.ring, c.ring);
    EXPECT_FALSE(s.slender);
    if (!c.ring) { EXPECT_EQ(s.head, ""); continue; }
    EXPECT_GT(std::abs(s.axis.z()), 0.999);
    EXPECT_NEAR(s.across_flats, c.across, 0.05);
    EXPECT_EQ(s.head, c.across <= 20 ? "square" : "");
    EXPECT_NEAR(s.size, c.size, 0.05);
  }
}

namespace {

// The steps of a plan as (moving parts by index into the manifest, tools), for comparing two copies of
// one product whose parts are named differently.
std::vector<std::pair<std::vector<int>, std::vector<std::string>>> steps_by_index(const Planned& p) {
  std::vector<std::pair<std::vector<int>, std::vector<std::string>>> out;
  for (const auto& s : p.plan.steps) {
    std::vector<int> moving;
    for (const auto& m : s.moving) moving.push_back(p.a.find(m));
    out.push_back({moving, s.tools});
  }
  return out;
}

}  // namespace

// The bracket with six square nuts (samples/square-nuts, README) named like a STEP AP214 export and
// unnamed like an AP203 one: both complete in the same 15 single-part steps, each nut after its bolt with
// a flats wrench of 15 mm (its flats) while its bolt's head is held by a socket, never a socket on the nut.
TEST(ConstraintsEndToEnd22, NamedAndUnnamedSquareNutsPlanTheSame) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  Planned named = plan_sample("square-nuts"), unnamed = plan_sample("square-nuts-unnamed");
  for (const Planned* p : {&named, &unnamed}) {
    ASSERT_EQ(p->rc, 0) << p->err;
    EXPECT_EQ(p->plan.status, "complete");
    ASSERT_EQ(p->plan.steps.size(), 15u);
    for (const auto& s : p->plan.steps) EXPECT_EQ(s.moving.size(), 1u);
  }
  EXPECT_EQ(steps_by_index(named), steps_by_index(unnamed));
  for (int k = 1; k <= 6; ++k) {
    std::string nut = "nut_" + std::to_string(k), bolt = "bolt_" + std::to_string(k);
    EXPECT_LT(step_of(named.plan, bolt), step_of(named.plan, nut)) << nut;
    for (const auto& s : named.plan.steps)
      if (s.fastener == nut) EXPECT_EQ(s.tools, (std::vector<std::string>{"flats-wrench-15", "socket-10"})) << nut;
  }
  EXPECT_EQ(run(bin("asmplan-plan") + " -q --verify " + named.dir), 0);
  // A part named "nut" that is a plain block (the rod renamed) is an ordinary part, with a warning.
  std::string src = edited_sample("square-nuts-unnamed", "nut-block", [](json& m) {
    for (auto& p : m["parts"])
      if (p["name"] == "solid_4") p["name"] = "nut_bar";
  });
  Planned block = plan_product(src, "nut-block");
  ASSERT_EQ(block.rc, 0) << block.err;
  EXPECT_EQ(steps_by_index(block), steps_by_index(unnamed));
  int warned = 0;
  for (const auto& w : block.plan.warnings) warned += has(w, "nut_bar") && has(w, "no hole through it");
  EXPECT_EQ(warned, 1);
  for (const auto& f : block.plan.fasteners) EXPECT_NE(f.name, "nut_bar");
}

// Two plates clamped by four bolts with a washer under each head (samples/bolted-washers, README), named
// and unnamed: each washer fastens what its bolt fastens and goes in right before it, along the same axis,
// once both plates are in (never early onto the cover plate, carried along with it); both copies plan the
// same. Tessellated: shanks of 20 facets in washer holes and clearance holes of 28.
TEST(ConstraintsEndToEnd22, AWasherGoesInWithItsBolt) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  Planned named = plan_sample("bolted-washers"), unnamed = plan_sample("bolted-washers-unnamed");
  for (const Planned* p : {&named, &unnamed}) {
    ASSERT_EQ(p->rc, 0) << p->err;
    EXPECT_EQ(p->plan.status, "complete");
    ASSERT_EQ(p->plan.steps.size(), 13u);
    for (const auto& s : p->plan.steps) EXPECT_EQ(s.moving.size(), 1u);
    for (const auto& w : p->plan.warnings) EXPECT_FALSE(has(w, "goes in early")) << w;
  }
  EXPECT_EQ(steps_by_index(named), steps_by_index(unnamed));
  const int cover = step_moving(named.plan, "cover_plate");
  ASSERT_GT(cover, 0);
  for (int k = 1; k <= 4; ++k) {
    std::string washer = "washer_" + std::to_string(k), bolt = "bolt_" + std::to_string(k);
    const int w = step_of(named.plan, washer), b = step_of(named.plan, bolt);
    ASSERT_GT(w, cover) << washer;
    EXPECT_EQ(b, w + 1) << washer;
    EXPECT_GT(named.plan.steps[w - 1].insert_direction.dot(named.plan.steps[b - 1].insert_direction), 0.999);
    for (const auto& f : named.plan.fasteners)
      if (f.name == washer) EXPECT_EQ(f.fastens, (std::vector<std::string>{"base_plate", "cover_plate"}));
  }
  EXPECT_EQ(run(bin("asmplan-plan") + " -q --verify " + named.dir), 0);
}

// A cover on a base with four screws of unrecognised heads and no name hint (samples/cover-screws: plain
// cylinder heads in counterbores; cover-screws-headless: plain rods threaded into the base): the cover
// goes on first, then every screw is driven with a tool named on its step; none goes in early.
TEST(ConstraintsEndToEnd22, UnrecognisedScrewsAreDrivenAfterTheCover) {
  if (!have_plan_binary()) GTEST_SKIP() << "asmplan-plan not built in " << ASMPLAN_BIN;
  for (const char* sample : {"cover-screws", "cover-screws-headless"}) {
    SCOPED_TRACE(sample);
    Planned p = plan_sample(sample);
    ASSERT_EQ(p.rc, 0) << p.err;
    EXPECT_EQ(p.plan.status, "complete");
    ASSERT_EQ(p.plan.steps.size(), 5u);
    const int cover = step_moving(p.plan, "cover");
    ASSERT_GT(cover, 0);
    for (int k = 1; k <= 4; ++k) {
      std::string s = "body_" + std::to_string(k);
      EXPECT_GT(step_of(p.plan, s), cover) << s;
      for (const auto& st : p.plan.steps)
        if (st.fastener == s) {
          EXPECT_EQ(st.moving, std::vector<std::string>{s});
          EXPECT_EQ(st.tools.size(), 1u) << s;
          EXPECT_GT(st.insert_direction.dot(-Vec3::UnitZ()), 0.999) << s;
        }
    }
    for (const auto& w : p.plan.warnings) EXPECT_FALSE(has(w, "goes in early")) << w;
    EXPECT_EQ(run(bin("asmplan-plan") + " -q --verify " + p.dir), 0);
  }
}

// A screw whose own cover rises round its head as a chimney to z 200 (one part: what it fastens): no
// matched tool reaches the head in any order, so rather than lock the product the screw is driven by hand,
// with a warning; its path must still be clear. Without the chimney the key reaches it as before; a
// declared tool is never waived. Exact boxes, and a chimney of 32-facet rings.
TEST(ConstraintsHooks22, ADrivenScrewNoToolReachesIsDrivenByHand) {
  for (bool round : {false, true}) {
    SCOPED_TRACE(round ? "ring chimney" : "box chimney");
    Scene s = screw_scene("screw-1");
    Mesh& cover = s.meshes[1];
    if (round) add_ring(cover, 6, 12, 15, 200, 32);
    else {
      add_box(cover, {-12, -12, 15}, {-6, 12, 200});
      add_box(cover, {6, -12, 15}, {12, 12, 200});
      add_box(cover, {-6, -12, 15}, {6, -6, 200});
      add_box(cover, {-6, 6, 15}, {6, 12, 200});
    }
    s.a.parts[1].box = bounds(cover);
    ConstraintsInfo info;
    ndbg::Hooks h = make_hooks(s.a, s.meshes, s.contacts, builtin_tool_library(), &info);
    ASSERT_EQ(h.fasteners.size(), 1u);
    EXPECT_FALSE(h.fasteners[0].early);
    auto p = h.place_fastener(0, {0, 1, 2});
    ASSERT_TRUE(p.ok) << p.why_not;
    EXPECT_TRUE(p.tools.empty());
    int warned = 0;
    for (const auto& w : info.warnings) warned += has(w, "screw-1") && has(w, "driven by hand") && has(w, "cover");
    EXPECT_EQ(warned, 1);
    ASSERT_EQ(info.fasteners.size(), 1u);
    EXPECT_EQ(info.fasteners[0].tool, "");
    Assembly declared = s.a;   // the manifest names the key: its access stays a constraint
    FastenerDecl d;
    d.part = "screw-1";
    d.tool = "hex-key-3";
    declared.fasteners.push_back(d);
    ndbg::Hooks hd = make_hooks(declared, s.meshes, s.contacts, builtin_tool_library(), &info);
    EXPECT_FALSE(hd.place_fastener(0, {0, 1, 2}).ok);
    for (const auto& w : info.warnings) EXPECT_FALSE(has(w, "driven by hand")) << w;
  }
  Scene open = screw_scene("screw-1");
  ConstraintsInfo info;
  ndbg::Hooks h = make_hooks(open.a, open.meshes, open.contacts, builtin_tool_library(), &info);
  auto p = h.place_fastener(0, {0, 1, 2});
  ASSERT_TRUE(p.ok) << p.why_not;
  EXPECT_EQ(p.tools, std::vector<std::string>{"hex-key-3"});
}
