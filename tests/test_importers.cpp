// Tests of the import stage: every reader on small files, the shipped samples (answers derived by hand
// in samples/README.md), the real pen from STEP and from STL, mesh normalisation and checks, the
// manifest schema, and every bad-input case of the issue through the executable (exit 2, one message,
// no half-written output).
#include "importers/import.h"
#include "importers/manifest.h"
#include "importers/mesh_clean.h"
#include "importers/precheck.h"
#include "importers/readers.h"
#include "importers/schema.h"
#include "core/error.h"
#include "core/io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <cstring>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace asmplan;

namespace {

const std::string kData = ASMPLAN_TEST_DATA;
const std::string kSamples = ASMPLAN_SAMPLES;
const std::string kBin = ASMPLAN_BIN;

ImportResult import_dir(const std::string& dir) {
  ImportOptions o;
  o.product_dir = dir;
  o.verbosity = 0;
  return import_product(o);
}

const Part& part(const Assembly& a, const std::string& name) {
  int i = a.find(name);
  if (i < 0) throw std::runtime_error("no part " + name);
  return a.parts[i];
}

// A fresh temporary directory per test.
struct TempDir {
  fs::path path;
  TempDir() {
    char tmpl[] = "/tmp/asmplan-test-import-XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() { std::error_code ec; fs::remove_all(path, ec); }
  std::string str() const { return path.string(); }
  void write(const std::string& rel, const std::string& text) const {
    fs::create_directories((path / rel).parent_path());
    std::ofstream(path / rel, std::ios::binary) << text;
  }
  void copy(const std::string& from, const std::string& rel) const {
    fs::create_directories((path / rel).parent_path());
    fs::copy_file(from, path / rel, fs::copy_options::overwrite_existing);
  }
};

std::string replace_all_text(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t pos = 0; (pos = s.find(from, pos)) != std::string::npos; pos += to.size()) s.replace(pos, from.size(), to);
  return s;
}

Mesh cube(double s = 10, Vec3 o = Vec3::Zero()) {
  Mesh m;
  for (int k = 0; k < 8; ++k) m.vertices.push_back(o + s * Vec3(k & 1 ? 1 : 0, k & 2 ? 1 : 0, k & 4 ? 1 : 0));
  // Outward, counter-clockwise seen from outside.
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// "Triangle soup" like STL: every triangle has its own three vertices.
Mesh soup(const Mesh& m, double jitter = 0) {
  Mesh s;
  int k = 0;
  for (auto t : m.triangles) {
    std::array<std::uint32_t, 3> u;
    for (int i = 0; i < 3; ++i) {
      u[i] = static_cast<std::uint32_t>(s.vertices.size());
      double e = jitter * ((k++ % 3) - 1);
      s.vertices.push_back(m.vertices[t[i]] + Vec3(e, -e, e));
    }
    s.triangles.push_back(u);
  }
  return s;
}

std::string stl_binary(const Mesh& m) {
  std::string s(80, '\0');
  auto put = [&](auto v) { s.append(reinterpret_cast<const char*>(&v), sizeof v); };
  put(static_cast<std::uint32_t>(m.triangles.size()));
  for (auto t : m.triangles) {
    for (int k = 0; k < 3; ++k) put(0.0f);
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) put(static_cast<float>(m.vertices[t[i]][k]));
    put(static_cast<std::uint16_t>(0));
  }
  return s;
}

struct RunResult {
  int status;
  std::string err;
};

RunResult run_import(const std::string& dir, const std::string& out) {
  std::string errfile = out + ".stderr";
  std::string cmd = kBin + "/asmplan-import '" + dir + "' -o '" + out + "' 2>'" + errfile + "' >/dev/null";
  int rc = std::system(cmd.c_str());
  RunResult r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ""};
  std::ifstream in(errfile);
  std::getline(in, r.err, '\0');
  fs::remove(errfile);
  return r;
}

}  // namespace

// ---------------------------------------------------------------- mesh normalisation

TEST(MeshClean, WeldsSoupWithinTolerance) {
  Mesh m = soup(cube(), 1e-7);
  MeshReport r = normalise_mesh(m, 1e-5);
  EXPECT_EQ(m.vertices.size(), 8u);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_EQ(r.boundary_edges, 0u);
  EXPECT_EQ(r.misoriented_edges, 0u);
  EXPECT_NEAR(signed_volume(m), 1000, 1e-3);
  EXPECT_TRUE(warnings_of(r).empty());
}

TEST(MeshClean, DoesNotWeldBeyondTolerance) {
  Mesh m = soup(cube(), 1e-3);  // vertices 1e-3 apart stay apart with a 1e-5 tolerance
  normalise_mesh(m, 1e-5);
  EXPECT_GT(m.vertices.size(), 8u);
}

struct CheckCase {
  const char* label;
  std::function<void(Mesh&)> damage;
  std::size_t boundary, nonmanifold, misoriented, degenerate;
  bool flipped;
  const char* warning;  // a substring of the warnings
};

TEST(MeshClean, ChecksTable) {
  const std::vector<CheckCase> cases = {
      {"open: one face missing", [](Mesh& m) { m.triangles.resize(10); }, 4, 0, 0, 0, false, "not closed: 4 boundary edges"},
      {"inward: all flipped", [](Mesh& m) { for (auto& t : m.triangles) std::swap(t[1], t[2]); }, 0, 0, 0, 0, true,
       "inward orientation"},
      {"one triangle flipped", [](Mesh& m) { std::swap(m.triangles[0][1], m.triangles[0][2]); }, 0, 0, 3, 0, false,
       "inconsistent orientation: 3 edges"},
      {"degenerate triangle added", [](Mesh& m) { m.triangles.push_back({0, 0, 1}); }, 0, 0, 0, 1, false,
       "degenerate triangles dropped: 1"},
      {"collinear triangle added",
       [](Mesh& m) {
         m.vertices.push_back(Vec3(5, 0, 0));
         m.triangles.push_back({0, 1, 8});
       },
       0, 0, 0, 1, false, "degenerate triangles dropped: 1"},
      {"fin: a triangle hanging on an edge",
       [](Mesh& m) {
         m.vertices.push_back(Vec3(5, -5, -5));
         m.triangles.push_back({0, 1, 8});
       },
       2, 1, 0, 0, false, "non-manifold: 1 edges"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    Mesh m = cube();
    c.damage(m);
    MeshReport r = normalise_mesh(m, 1e-5);
    EXPECT_EQ(r.boundary_edges, c.boundary);
    EXPECT_EQ(r.nonmanifold_edges, c.nonmanifold);
    EXPECT_EQ(r.misoriented_edges, c.misoriented);
    EXPECT_EQ(r.degenerate_dropped, c.degenerate);
    EXPECT_EQ(r.flipped, c.flipped);
    bool found = false;
    for (const auto& w : warnings_of(r)) found = found || w.find(c.warning) != std::string::npos;
    EXPECT_TRUE(found) << "expected a warning containing \"" << c.warning << "\"";
    if (c.flipped) {
      EXPECT_NEAR(signed_volume(m), 1000, 1e-9);
    }
  }
}

// ---------------------------------------------------------------- readers

TEST(Readers, EveryAssimpFormatGivesTwoPlacedCubes) {
  // Files with the two instanced nodes: left at the origin, right turned 90 degrees about Z and moved.
  const std::string dir = kData + "/importers/formats/";
  for (const char* f : {"cubes.obj", "cubes.dae", "cubes.gltf", "cubes.glb", "cubes.3mf"}) {
    SCOPED_TRACE(f);
    FileBodies fb = read_mesh_file(dir + f, f);
    ASSERT_EQ(fb.bodies.size(), 2u);
    Aabb all;
    std::map<std::string, Aabb> boxes;
    for (auto& b : fb.bodies) {
      Mesh m = b.mesh;
      normalise_mesh(m, 1e-6);
      EXPECT_EQ(m.vertices.size(), 8u);
      EXPECT_EQ(m.triangles.size(), 12u);
      EXPECT_NEAR(signed_volume(m), 1000, 1e-3);
      boxes[b.name] = bounds(m);
      all.extend(bounds(m));
    }
    // left: [0,10]^3; right: x in [10, 20], y in [0, 10] after the quarter turn and the shift.
    EXPECT_NEAR(all.min.x(), 0, 1e-4);
    EXPECT_NEAR(all.max.x(), 20, 1e-4);
    EXPECT_NEAR(all.max.y(), 10, 1e-4);
    EXPECT_NEAR(all.max.z(), 10, 1e-4);
  }
  // One mesh each (PLY and STL carry no nodes; the exporters merge or keep the first mesh).
  for (const char* f : {"cube.off", "cube_ascii.stl"}) {
    SCOPED_TRACE(f);
    FileBodies fb = read_mesh_file(dir + f, f);
    ASSERT_EQ(fb.bodies.size(), 1u);
    Mesh m = fb.bodies[0].mesh;
    normalise_mesh(m, 1e-6);
    EXPECT_EQ(m.triangles.size(), 12u);
    EXPECT_NEAR(signed_volume(m), 1000, 1e-3);
  }
}

TEST(Readers, MergedExportsAreOnePartAndTheSharedFaceIsNonManifold) {
  // assimp's PLY and binary-STL exporters bake both cubes into one mesh: they share the face x = 10,
  // whose four edges then carry four triangles each.
  for (const char* f : {"cubes.ply", "cubes_binary.stl"}) {
    SCOPED_TRACE(f);
    TempDir t;
    t.copy(kData + "/importers/formats/" + f, f);
    ImportResult r = import_dir(t.str());
    ASSERT_EQ(r.assembly.parts.size(), 1u);
    const Part& p = r.assembly.parts[0];
    EXPECT_NEAR(p.volume, 2000, 1e-3);
    EXPECT_NEAR(p.box.max.x(), 20, 1e-5);
    ASSERT_EQ(p.warnings.size(), 1u);
    EXPECT_EQ(p.warnings[0], "non-manifold: 4 edges shared by more than two triangles");
  }
}

TEST(Readers, MultiSolidAsciiStlGivesOneBodyPerSolid) {
  std::string one = read_file(kData + "/importers/formats/cube_ascii.stl");
  std::string two = replace_all_text(one, "solid cube", "solid lower");
  std::string up = one;
  up = replace_all_text(up, "solid cube", "solid upper");
  // Move the second solid up by 10: every "vertex x y z" line gets z + 10.
  std::string moved;
  std::istringstream in(up);
  for (std::string line; std::getline(in, line);) {
    std::istringstream ls(line);
    std::string w;
    double x, y, z;
    if ((ls >> w) && w == "vertex" && (ls >> x >> y >> z)) line = "      vertex " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z + 10);
    moved += line + "\n";
  }
  TempDir t;
  t.write("pair.stl", two + moved);
  ImportResult r = import_dir(t.str());
  ASSERT_EQ(r.assembly.parts.size(), 2u);
  EXPECT_EQ(r.assembly.parts[0].name, "lower");
  EXPECT_EQ(r.assembly.parts[1].name, "upper");
  EXPECT_NEAR(part(r.assembly, "upper").box.min.z(), 10, 1e-9);
  EXPECT_EQ(part(r.assembly, "upper").source, "pair.stl#upper");
}

TEST(Readers, GltfIsMetresUnlessTheManifestSaysOtherwise) {
  TempDir t;
  t.copy(kData + "/importers/formats/cubes.glb", "cubes.glb");
  ImportResult r = import_dir(t.str());
  ASSERT_EQ(r.assembly.parts.size(), 2u);
  EXPECT_EQ(r.assembly.units, "m");
  EXPECT_NEAR(part(r.assembly, "left").box.max.x(), 10000, 1e-6);
  t.write("product.json", R"({"units": "mm"})");
  r = import_dir(t.str());
  EXPECT_EQ(r.assembly.units, "mm");
  EXPECT_NEAR(part(r.assembly, "left").box.max.x(), 10, 1e-9);
}

TEST(Readers, ManifestNodeSelectorAndTransform) {
  TempDir t;
  t.copy(kData + "/importers/formats/cubes.dae", "cubes.dae");
  t.write("product.json", R"({"units": "cm", "parts": [
      {"name": "a", "file": "cubes.dae", "node": "right"},
      {"name": "b", "file": "cubes.dae", "node": "left", "transform": {"translation": [0, 0, 10]}},
      {"name": "c", "file": "cubes.dae", "node": "left",
       "transform": [[0, 0, 1, 0], [0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1]]}]})");
  ImportResult r = import_dir(t.str());
  const Assembly& a = r.assembly;
  ASSERT_EQ(a.parts.size(), 3u);
  EXPECT_EQ(a.units, "cm");
  // cm: everything times 10 in mm.
  EXPECT_NEAR(part(a, "a").box.min.x(), 100, 1e-4);
  EXPECT_NEAR(part(a, "a").box.max.x(), 200, 1e-4);
  EXPECT_NEAR(part(a, "b").box.min.z(), 100, 1e-4);
  EXPECT_NEAR(part(a, "b").box.max.z(), 200, 1e-4);
  // c: rotated -90 degrees about Y: x' = z, z' = -x.
  EXPECT_NEAR(part(a, "c").box.min.z(), -100, 1e-4);
  EXPECT_NEAR(part(a, "c").box.max.x(), 100, 1e-4);
  EXPECT_NEAR(part(a, "c").volume, 1e6, 1);
  EXPECT_EQ(part(a, "a").source, "cubes.dae#right");
}

TEST(Readers, DirectoryWithoutManifestNamesPartsAfterFilesAndBodies) {
  TempDir t;
  t.copy(kData + "/importers/formats/cube_ascii.stl", "z_cube.stl");
  t.copy(kData + "/importers/formats/cube.off", "a_cube.off");
  t.copy(kData + "/importers/formats/cubes.3mf", "pair.3mf");
  t.write("notes.txt", "not a mesh");
  ImportResult r = import_dir(t.str());
  std::vector<std::string> names;
  for (const auto& p : r.assembly.parts) names.push_back(p.name);
  // Files in name order; one part per single-body file, one per body of a multi-body file.
  ASSERT_EQ(names.size(), 4u);
  EXPECT_EQ(names[0], "a_cube");
  EXPECT_EQ(names[3], "z_cube");
  EXPECT_EQ(r.assembly.parts[3].source, "z_cube.stl");
  for (const auto& p : r.assembly.parts) EXPECT_TRUE(p.warnings.empty()) << p.name;
}

TEST(Readers, NameClashesGetStableSuffixes) {
  TempDir t;
  // Two files whose bodies are named "left" and "right": the second file's get _2.
  t.copy(kData + "/importers/formats/cubes.glb", "a.glb");
  t.copy(kData + "/importers/formats/cubes.glb", "b.glb");
  t.write("product.json", R"({"units": "mm"})");
  ImportResult r = import_dir(t.str());
  std::vector<std::string> names;
  for (const auto& p : r.assembly.parts) names.push_back(p.name);
  EXPECT_EQ(names, (std::vector<std::string>{"left", "right", "left_2", "right_2"}));
}

// ---------------------------------------------------------------- the pen

namespace {
void expect_pen(const Assembly& a, double box_tol) {
  const std::vector<std::string> names = {"cap_001", "head_001", "cartridge_001", "ink_001", "body_001", "button_001"};
  ASSERT_EQ(a.parts.size(), 6u);
  for (const auto& n : names) EXPECT_GE(a.find(n), 0) << n;
  const Part& body = part(a, "body_001");
  EXPECT_NEAR(body.box.min.x(), 16.68, 0.01);
  EXPECT_NEAR(body.box.max.x(), 186.68, 0.01);
  EXPECT_NEAR(body.box.max.y(), 15.0, box_tol + 1e-3);
  for (const auto& p : a.parts) {
    EXPECT_GT(p.volume, 0) << p.name;
    for (const auto& w : p.warnings) EXPECT_EQ(w.find("not closed"), std::string::npos) << p.name << ": " << w;
  }
}
}  // namespace

TEST(Pen, StepImportsSixNamedPartsInMillimetres) {
  ImportResult r = import_dir(kData + "/aplan-pen");
  expect_pen(r.assembly, 1e-3);
  EXPECT_EQ(r.assembly.units, "mm");
  // The cartridge is a tube of radii 6 and 9 over x 21.68..111.68: volume pi (81 - 36) 90, within
  // the tessellation's inscribed-polygon loss.
  double tube = M_PI * (81 - 36) * 90;
  EXPECT_NEAR(part(r.assembly, "cartridge_001").volume, tube, 0.01 * tube);
  // The default chord tolerance keeps the interpenetration of tessellated fits below the contact tolerance.
  EXPECT_GT(r.assembly.tolerance, 4 * 1.25e-4 * r.assembly.box().diagonal() * 0.99);
}

TEST(Pen, NamesAreExactlyThoseOfTheBlockingGroundTruth) {
  ImportResult r = import_dir(kData + "/aplan-pen");
  std::set<std::string> ours;
  for (const auto& p : r.assembly.parts) ours.insert(p.name);
  for (const char* f : {"plus_X.json", "plus_Y.json", "plus_Z.json"}) {
    SCOPED_TRACE(f);
    json g = read_json_file(kData + "/aplan-pen/blocking/" + f);
    std::set<std::string> theirs;
    for (const auto& n : g["nodes"]) theirs.insert(n["name"].get<std::string>());
    EXPECT_EQ(ours, theirs);
  }
}

TEST(Pen, ManifestSelectsStepInstancesByNameOrPathAndMixesFormats) {
  TempDir t;
  t.copy(kData + "/aplan-pen/asm_bourjault_ballpoint.stp", "pen.stp");
  t.copy(kData + "/importers/pen-stl/cap_001.stl", "cap.stl");
  t.write("product.json", R"({"name": "pen", "parts": [
      {"name": "tip", "file": "pen.stp", "node": "head_001"},
      {"name": "barrel", "file": "pen.stp", "node": "asm_bourjault_ballpoint/body_001"},
      {"name": "cap", "file": "cap.stl", "transform": {"translation": [0, 0, 100]}}]})");
  ImportResult r = import_dir(t.str());
  ASSERT_EQ(r.assembly.parts.size(), 3u);
  EXPECT_EQ(r.assembly.name, "pen");
  EXPECT_EQ(r.assembly.parts[0].source, "pen.stp#head_001");
  EXPECT_NEAR(part(r.assembly, "barrel").box.min.x(), 16.68, 0.01);
  EXPECT_NEAR(part(r.assembly, "cap").box.min.z(), 100 - 17.985, 0.01);
}

TEST(Pen, StlExportGivesTheSamePartsAndBoxes) {
  ImportResult step = import_dir(kData + "/aplan-pen");
  ImportResult stl = import_dir(kData + "/importers/pen-stl");
  expect_pen(stl.assembly, 1e-3);
  for (const auto& p : step.assembly.parts) {
    SCOPED_TRACE(p.name);
    const Part& q = part(stl.assembly, p.name);
    EXPECT_LT((p.box.min - q.box.min).norm(), 1e-4);
    EXPECT_LT((p.box.max - q.box.max).norm(), 1e-4);
    EXPECT_NEAR(p.volume, q.volume, 1e-4 * p.volume);
  }
}

namespace {
std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t pos = 0; (pos = s.find(from, pos)) != std::string::npos; pos += to.size()) s.replace(pos, from.size(), to);
  return s;
}
}  // namespace

TEST(Pen, StepInstanceNameClashGetsStableSuffix) {
  // The pen with head_001 renamed cap_001: the second cap_001 in tree order becomes cap_001_2.
  TempDir t;
  std::string step = read_file(kData + "/aplan-pen/asm_bourjault_ballpoint.stp");
  t.write("pen.stp", replace_all(step, "'head_001'", "'cap_001'"));
  ImportResult r = import_dir(t.str());
  ASSERT_EQ(r.assembly.parts.size(), 6u);
  EXPECT_EQ(r.assembly.parts[0].name, "cap_001");    // was head_001, first in the tree
  EXPECT_GE(r.assembly.find("cap_001_2"), 0);          // the real cap
  EXPECT_EQ(r.assembly.find("head_001"), -1);
  EXPECT_NEAR(part(r.assembly, "cap_001_2").box.min.x(), -33.315, 0.01);
}

TEST(Pen, StepUnitsAreConvertedToMillimetres) {
  // The same file declared in metres: every length is 1000 times larger in mm.
  TempDir t;
  std::string step = read_file(kData + "/aplan-pen/asm_bourjault_ballpoint.stp");
  t.write("pen.step", replace_all(step, "SI_UNIT(.MILLI.,.METRE.)", "SI_UNIT($,.METRE.)"));
  ImportResult r = import_dir(t.str());  // the derived chord tolerance is relative to the size: same mesh
  EXPECT_EQ(r.assembly.units, "m");
  EXPECT_EQ(part(r.assembly, "body_001").triangles, part(import_dir(kData + "/aplan-pen").assembly, "body_001").triangles);
  EXPECT_NEAR(part(r.assembly, "body_001").box.min.x(), 16684.55, 1);
  EXPECT_NEAR(part(r.assembly, "body_001").box.max.x(), 186684.55, 1);
}

TEST(Readers, ManifestKindDeclarations) {
  TempDir t;
  t.write("a.stl", stl_binary(cube()));
  t.write("b.stl", stl_binary(cube(10, Vec3(0, 0, 10))));
  t.write("product.json", R"({"parts": [{"name": "a", "file": "a.stl", "kind": "part"}, {"name": "b", "file": "b.stl"}],
                              "fasteners": [{"part": "b"}]})");
  ImportResult r = import_dir(t.str());
  EXPECT_EQ(part(r.assembly, "a").kind, "part");
  EXPECT_TRUE(part(r.assembly, "a").kind_declared);
  EXPECT_EQ(part(r.assembly, "b").kind, "fastener");
  EXPECT_TRUE(part(r.assembly, "b").kind_declared);
  t.write("product.json", R"({"parts": [{"name": "a", "file": "a.stl", "kind": "part"}], "fasteners": [{"part": "a"}]})");
  try {
    import_dir(t.str());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("$.fasteners[0].part: \"a\" is declared \"kind\": \"part\""), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- samples

TEST(Samples, EveryPartClosedAndOriented) {
  for (const char* s : {"stack", "peg", "interlock", "enclosed", "bolted", "bolted-covered", "bolted-blocked", "bracket"}) {
    SCOPED_TRACE(s);
    ImportResult r = import_dir(kSamples + "/" + s);
    EXPECT_GE(r.assembly.parts.size(), 2u);
    for (const auto& p : r.assembly.parts) {
      EXPECT_TRUE(p.warnings.empty()) << p.name << ": " << (p.warnings.empty() ? "" : p.warnings[0]);
      EXPECT_GT(p.volume, 0) << p.name;
    }
  }
}

TEST(Samples, HandDerivedVolumesAndAnnotations) {
  auto ngon = [](int n, double r) { return 0.5 * n * r * r * std::sin(2 * M_PI / n); };
  ImportResult stack = import_dir(kSamples + "/stack");
  EXPECT_NEAR(part(stack.assembly, "block_1").volume, 80 * 60 * 20, 1e-6);
  EXPECT_NEAR(part(stack.assembly, "block_4").volume, 40 * 30 * 10, 1e-6);
  ImportResult peg = import_dir(kSamples + "/peg");
  EXPECT_NEAR(part(peg.assembly, "block").volume, 40 * 40 * 30 - 20 * ngon(24, 5), 1e-3);
  EXPECT_NEAR(part(peg.assembly, "peg").volume, 40 * ngon(24, 5), 1e-3);
  ImportResult inter = import_dir(kSamples + "/interlock");
  EXPECT_NEAR(part(inter.assembly, "frame").volume, 50 * 40 * 40 - 30 * 20 * 30, 1e-6);
  EXPECT_NEAR(part(inter.assembly, "inner_b").volume + part(inter.assembly, "inner_c").volume, 30 * 20 * 30, 1e-6);
  ImportResult enc = import_dir(kSamples + "/enclosed");
  EXPECT_NEAR(part(enc.assembly, "box").volume, 50 * 50 * 50 - 30 * 30 * 30, 1e-6);  // the void counts negative
  ImportResult bolted = import_dir(kSamples + "/bolted");
  const Assembly& b = bolted.assembly;
  EXPECT_NEAR(part(b, "screw_1").volume, 16 * ngon(16, 2) + 4 * ngon(16, 3.5), 1e-3);
  ASSERT_EQ(b.fasteners.size(), 4u);
  EXPECT_EQ(b.fasteners[0].head, "hex_socket");
  EXPECT_EQ(b.fasteners[0].tool, "hex-key-3");
  EXPECT_EQ(b.fasteners[0].fastens, (std::vector<std::string>{"cover", "base"}));
  EXPECT_DOUBLE_EQ(b.fasteners[0].size, 4);
  EXPECT_EQ(part(b, "screw_3").kind, "fastener");
  EXPECT_EQ(part(b, "cover").kind, "part");
  EXPECT_EQ(b.rules.base_part, "base");
  ASSERT_EQ(b.tools.size(), 1u);
  EXPECT_EQ(b.tools[0].targets.size(), 4u);
  // The default tolerance: 5e-4 of the diagonal, far below the 0.5 mm clearance of the cover's holes.
  EXPECT_NEAR(b.tolerance, kContactToleranceFraction * b.box().diagonal(), 1e-12);
  EXPECT_LT(b.tolerance, 0.5 / 5);
}

TEST(Samples, TightFitsTouchExactly) {
  // The peg's polygon is the hole's: every peg vertex on its side walls is a vertex of the block's hole.
  ImportResult r = import_dir(kSamples + "/peg");
  const Mesh& block = r.meshes[r.assembly.find("block")];
  const Mesh& peg = r.meshes[r.assembly.find("peg")];
  int matched = 0, side = 0;
  for (const auto& v : peg.vertices) {
    if (v.z() > 30 + 1e-9) continue;  // above the block
    ++side;
    for (const auto& w : block.vertices) if ((v - w).norm() < 1e-5) { ++matched; break; }
  }
  EXPECT_EQ(side, 24);  // the bottom ring at z = 10 (the ring at z = 50 is above the block)
  EXPECT_EQ(matched, side);
}

// ---------------------------------------------------------------- the manifest schema

TEST(Schema, EmbeddedSchemaIsTheDocumentedOne) {
  json doc = read_json_file(std::string(ASMPLAN_SAMPLES) + "/../docs/product.schema.json");
  EXPECT_EQ(doc, manifest_schema());
}

TEST(Schema, ViolationsNameKeyPathAndExpectedType) {
  struct Case { const char* label; const char* manifest; const char* message; };
  const std::vector<Case> cases = {
      {"top level not an object", R"([1])", "$: expected an object, got an array"},
      {"name not a string", R"({"name": 3})", "$.name: expected a string, got an integer 3"},
      {"unknown key", R"({"nmae": "x"})", "$.nmae: unknown key"},
      {"units not in the list", R"({"units": "furlong"})", "$.units: expected one of \"mm\""},
      {"up not an axis", R"({"up": "up"})", "$.up: expected one of \"+X\""},
      {"parts not an array", R"({"parts": {}})", "$.parts: expected an array, got an object"},
      {"part without file", R"({"parts": [{"name": "a"}]})", "$.parts[0]: missing required key \"file\""},
      {"file not a string", R"({"parts": [{"name": "a", "file": 7}]})", "$.parts[0].file: expected a string"},
      {"transform 3 rows", R"({"parts": [{"name": "a", "file": "a.stl", "transform": [[1,0,0,0],[0,1,0,0],[0,0,1,0]]}]})",
       "$.parts[0].transform: expected at least 4 items, got 3"},
      {"transform entry not a number",
       R"({"parts": [{"name": "a", "file": "a.stl", "transform": {"translation": [0, "1", 0]}}]})",
       "$.parts[0].transform.translation[1]: expected a number, got a string"},
      {"fastener size negative", R"({"fasteners": [{"part": "s", "size": -4}]})", "$.fasteners[0].size: expected a number > 0"},
      {"fastener head unknown", R"({"fasteners": [{"part": "s", "head": "round"}]})", "$.fasteners[0].head: expected one of"},
      {"tool without targets", R"({"tools": [{"tool": "hex-key-3"}]})", "$.tools[0]: missing required key \"targets\""},
      {"precedence entry", R"({"rules": {"precedence": [{"before": "a", "after": 1}]}})",
       "$.rules.precedence[0].after: expected a string"},
      {"linear_only not a boolean", R"({"rules": {"linear_only": "yes"}})", "$.rules.linear_only: expected a boolean"},
      {"direction of 2", R"({"rules": {"allowed_directions": [[0, 1]]}})", "$.rules.allowed_directions[0]: expected at least 3"},
      {"interference mode", R"({"settings": {"interference": "ignore"}})", "$.settings.interference: expected one of"},
      {"tolerance zero", R"({"settings": {"contact_tolerance": 0}})", "$.settings.contact_tolerance: expected a number > 0"},
      {"part name with #", R"({"parts": [{"name": "a#b", "file": "a.stl"}]})", "$.parts[0].name: string \"a#b\" does not match"},
      {"empty part name", R"({"parts": [{"name": "", "file": "a.stl"}]})", "$.parts[0].name: expected a non-empty string"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    try {
      parse_manifest(json::parse(c.manifest), "product.json");
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      std::string m = e.what();
      EXPECT_NE(m.find(std::string("product.json: ") + c.message), std::string::npos) << m;
    }
  }
}

TEST(Schema, ValidManifestReadsEveryField) {
  Manifest m = parse_manifest(json::parse(R"({
    "name": "p", "units": "in", "up": "-Y",
    "parts": [{"name": "a", "file": "a.stl", "node": "n", "transform": {"rotation": [[0,-1,0],[1,0,0],[0,0,1]], "translation": [1,2,3]}}],
    "fasteners": [{"part": "a", "fastens": ["b"], "tool": "t", "head": "torx", "size": 3}],
    "tools": [{"tool": "t", "targets": ["a"]}],
    "subassemblies": [{"name": "s", "parts": ["a", "b"]}],
    "rules": {"base_part": "b", "allowed_directions": [[0, 0, 2]], "precedence": [{"before": "b", "after": "a"}], "linear_only": true},
    "settings": {"contact_tolerance": 0.01, "tessellation_tolerance": 0.002, "angle_tolerance_deg": 3, "interference": "error"}})"),
                              "product.json");
  EXPECT_EQ(m.units, "in");
  EXPECT_EQ(m.up, Vec3(0, -1, 0));
  ASSERT_EQ(m.parts.size(), 1u);
  ASSERT_TRUE(m.parts[0].transform.has_value());
  EXPECT_NEAR(((*m.parts[0].transform) * Vec3(1, 0, 0) - Vec3(1, 3, 3)).norm(), 0, 1e-12);
  EXPECT_EQ(m.fasteners[0].head, "torx");
  EXPECT_EQ(m.rules.allowed_directions[0], Vec3(0, 0, 1));
  EXPECT_TRUE(m.rules.linear_only);
  EXPECT_EQ(m.rules.precedence[0].first, "b");
  EXPECT_DOUBLE_EQ(*m.settings.contact_tolerance, 0.01);
  EXPECT_EQ(m.settings.interference, "error");
}

TEST(Schema, DfaAnnotationsOfParts) {
  // moves, material, service (issue 13): read into the manifest, through assembly.json, and type-checked.
  Manifest m = parse_manifest(json::parse(R"({"parts": [
    {"name": "a", "file": "a.stl", "moves": true, "material": "abs", "service": false},
    {"name": "b", "file": "b.stl"}]})"), "product.json");
  ASSERT_EQ(m.parts.size(), 2u);
  EXPECT_EQ(m.parts[0].moves, std::optional<bool>(true));
  EXPECT_EQ(m.parts[0].material, "abs");
  EXPECT_EQ(m.parts[0].service, std::optional<bool>(false));
  EXPECT_FALSE(m.parts[1].moves.has_value());
  EXPECT_TRUE(m.parts[1].material.empty());
  Assembly a;
  a.name = "p", a.tolerance = 0.1;
  Part pa;
  pa.name = "a", pa.moves = true, pa.material = "abs", pa.service = false;
  pa.box = {Vec3(0, 0, 0), Vec3(1, 1, 1)};
  a.parts.push_back(pa);
  Assembly back = assembly_from_json(to_json(a), "assembly.json");
  EXPECT_EQ(back.parts[0].moves, std::optional<bool>(true));
  EXPECT_EQ(back.parts[0].material, "abs");
  EXPECT_EQ(back.parts[0].service, std::optional<bool>(false));
  for (const char* bad : {R"({"parts": [{"name": "a", "file": "a.stl", "moves": "yes"}]})",
                          R"({"parts": [{"name": "a", "file": "a.stl", "material": ""}]})"}) {
    try {
      parse_manifest(json::parse(bad), "product.json");
      ADD_FAILURE() << "no error for " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("$.parts[0]."), std::string::npos) << e.what();
    }
  }
}

TEST(Schema, NonRigidTransformsAreRejected) {
  struct Case { const char* label; const char* transform; const char* message; };
  const std::vector<Case> cases = {
      {"scaled", R"([[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]])", "transform is not rigid"},
      {"sheared", R"({"rotation": [[1,0.1,0],[0,1,0],[0,0,1]]})", "transform is not rigid"},
      {"reflection", R"({"rotation": [[-1,0,0],[0,1,0],[0,0,1]]})", "reflection"},
      {"projective last row", R"([[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]])", "last row"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    std::string doc = std::string(R"({"parts": [{"name": "a", "file": "a.stl", "transform": )") + c.transform + "}]}";
    try {
      parse_manifest(json::parse(doc), "product.json");
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      std::string m = e.what();
      EXPECT_NE(m.find("$.parts[0].transform"), std::string::npos) << m;
      EXPECT_NE(m.find(c.message), std::string::npos) << m;
    }
  }
}

// ---------------------------------------------------------------- bad input through the executable

TEST(BadInput, EveryCaseExitsTwoWithOneMessageAndLeavesOutIntact) {
  const std::string stl = stl_binary(cube());
  std::string nan_stl = stl;
  {
    float nanf = std::nanf("");
    std::memcpy(&nan_stl[84 + 12], &nanf, 4);  // first vertex x of the first triangle
  }
  std::string inf_stl = stl;
  {
    float inff = INFINITY;
    std::memcpy(&inf_stl[84 + 12 + 4], &inff, 4);
  }
  struct Case {
    const char* label;
    std::function<void(const TempDir&)> setup;
    std::vector<std::string> message;  // substrings of the one error line
  };
  auto manifest = [](const std::string& parts) { return R"({"parts": )" + parts + "}"; };
  const std::vector<Case> cases = {
      {"missing file", [&](const TempDir& t) { t.write("product.json", manifest(R"([{"name": "a", "file": "gone.stl"}])")); },
       {"product.json", "$.parts[0].file: part \"a\": \"gone.stl\": no such file"}},
      {"unknown extension",
       [&](const TempDir& t) {
         t.write("a.xyz9", "junk");
         t.write("product.json", manifest(R"([{"name": "a", "file": "a.xyz9"}])"));
       },
       {"$.parts[0].file: part \"a\": \"a.xyz9\": unknown file extension"}},
      {"empty mesh file", [&](const TempDir& t) { t.write("a.stl", ""); }, {"a.stl: part \"a\": cannot read the mesh file"}},
      {"corrupt mesh file",
       [&](const TempDir& t) {
         t.write("a.obj", "v 1 2\nf 1 2 99\nthis is not obj\n");
         t.write("product.json", R"({"parts": [{"name": "lid", "file": "a.obj"}]})");
       },
       {"a.obj: part \"lid\" ($.parts[0].file): cannot read the mesh file"}},
      {"STL with zero triangles",
       [&](const TempDir& t) {
         std::string s(80, '\0');
         s.append(4, '\0');
         t.write("a.stl", s);
       },
       {"a.stl: part \"a\": cannot read the mesh file"}},
      {"corrupt STEP file", [&](const TempDir& t) { t.write("a.stp", "ISO-10303-21;\nHEADER;\ngarbage\n"); },
       {"a.stp: part \"a\": not a readable STEP file"}},
      {"truncated STEP file",
       [&](const TempDir& t) { t.write("a.step", read_file(kData + "/aplan-pen/asm_bourjault_ballpoint.stp").substr(0, 20000)); },
       {"a.step: part \"a\": not a readable STEP file"}},
      {"NaN coordinate", [&](const TempDir& t) { t.write("a.stl", nan_stl); }, {"a.stl", "part \"a\"", "NaN or infinite"}},
      {"infinite coordinate", [&](const TempDir& t) { t.write("a.stl", inf_stl); }, {"a.stl", "part \"a\"", "NaN or infinite"}},
      {"no parts", [&](const TempDir& t) { t.write("readme.txt", "nothing"); }, {"the product has no parts"}},
      {"duplicate part names",
       [&](const TempDir& t) {
         t.write("a.stl", stl);
         t.write("product.json", manifest(R"([{"name": "a", "file": "a.stl"}, {"name": "a", "file": "a.stl"}])"));
       },
       {"$.parts[1].name", "duplicate part name \"a\""}},
      {"absolute path",
       [&](const TempDir& t) { t.write("product.json", manifest(R"([{"name": "a", "file": "/etc/passwd"}])")); },
       {"$.parts[0].file: part \"a\": \"/etc/passwd\" is an absolute path"}},
      {"dot-dot path",
       [&](const TempDir& t) { t.write("product.json", manifest(R"([{"name": "a", "file": "../x/a.stl"}])")); },
       {"$.parts[0].file", "../x/a.stl", "\"..\""}},
      {"symbolic link out of the directory",
       [&](const TempDir& t) {
         t.write("../" + t.path.filename().string() + "-outside-part.stl", stl);
         fs::create_symlink(t.path.parent_path() / (t.path.filename().string() + "-outside-part.stl"), t.path / "a.stl");
         t.write("product.json", manifest(R"([{"name": "a", "file": "a.stl"}])"));
       },
       {"$.parts[0].file: part \"a\": \"a.stl\" resolves", "outside the product directory"}},
      {"schema violation", [&](const TempDir& t) { t.write("product.json", R"({"parts": [{"name": "a", "file": 3}]})"); },
       {"product.json", "$.parts[0].file", "expected a string"}},
      {"manifest not JSON", [&](const TempDir& t) { t.write("product.json", "{parts: ["); }, {"product.json", "not valid JSON"}},
      {"non-rigid transform",
       [&](const TempDir& t) {
         t.write("a.stl", stl);
         t.write("product.json", manifest(R"([{"name": "a", "file": "a.stl", "transform": {"rotation": [[1,0,0],[0,1,0],[0,0,3]]}}])"));
       },
       {"$.parts[0].transform: part \"a\": transform is not rigid"}},
      {"annotation names an unknown part",
       [&](const TempDir& t) {
         t.write("a.stl", stl);
         t.write("product.json", R"({"parts": [{"name": "a", "file": "a.stl"}], "fasteners": [{"part": "screw"}]})");
       },
       {"$.fasteners[0].part", "no part named \"screw\""}},
      {"node not in the file",
       [&](const TempDir& t) {
         t.write("a.stl", stl);
         t.write("product.json", manifest(R"([{"name": "a", "file": "a.stl", "node": "wheel"}])"));
       },
       {"$.parts[0].node: part \"a\": no body \"wheel\"", "one unnamed body"}},
      {"not a directory", [&](const TempDir& t) { t.write("product.json", "{}"); }, {"not a directory"}},
  };
  TempDir good_out;
  // A good earlier output that every failure must leave untouched.
  ASSERT_EQ(run_import(kSamples + "/stack", good_out.str() + "/out").status, 0);
  const std::string before = read_file(good_out.str() + "/out/assembly.json");
  const std::string before_meshes = read_file(good_out.str() + "/out/meshes.bin");
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    TempDir t;
    c.setup(t);
    std::string dir = std::string(c.label) == "not a directory" ? t.str() + "/product.json" : t.str();
    TempDir fresh;
    RunResult r = run_import(dir, fresh.str() + "/out");
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("asmplan-import: error: ", 0), 0u) << r.err;
    for (const auto& m : c.message) EXPECT_NE(r.err.find(m), std::string::npos) << "missing \"" << m << "\" in: " << r.err;
    if (std::getenv("ASMPLAN_TEST_SHOW_ERRORS")) std::fprintf(stderr, "%-36s %s", c.label, r.err.c_str());
    EXPECT_FALSE(fs::exists(fresh.path / "out" / "assembly.json"));
    EXPECT_FALSE(fs::exists(fresh.path / "out" / "meshes.bin"));
    // Failures early (manifest) and late (after every file was read) leave an earlier OUT intact.
    std::string label = c.label;
    if (label == "NaN coordinate" || label == "annotation names an unknown part" || label == "schema violation") {
      RunResult again = run_import(dir, good_out.str() + "/out");
      EXPECT_EQ(again.status, 2);
      EXPECT_EQ(read_file(good_out.str() + "/out/assembly.json"), before);
      EXPECT_EQ(read_file(good_out.str() + "/out/meshes.bin"), before_meshes);
      for (const auto& e : fs::directory_iterator(good_out.path / "out"))
        EXPECT_EQ(e.path().filename().string().find("tmp"), std::string::npos) << e.path();
    }
    std::error_code ec;
    fs::remove(t.path.parent_path() / (t.path.filename().string() + "-outside-part.stl"), ec);
  }
}

TEST(Output, GlbOfTheAssembledProductReadsBackAsTheSameParts) {
  TempDir t;
  int rc = std::system((kBin + "/asmplan-import '" + kSamples + "/bolted' -o '" + t.str() + "/out' --glb -q").c_str());
  ASSERT_EQ(WEXITSTATUS(rc), 0);
  FileBodies fb = read_mesh_file(t.str() + "/out/assembly.glb", "assembly.glb");
  ImportResult r = import_dir(kSamples + "/bolted");
  ASSERT_EQ(fb.bodies.size(), r.assembly.parts.size());
  for (std::size_t i = 0; i < fb.bodies.size(); ++i) {
    EXPECT_EQ(fb.bodies[i].name, r.assembly.parts[i].name);
    Aabb b = bounds(fb.bodies[i].mesh);
    EXPECT_LT((1000 * b.max - r.assembly.parts[i].box.max).norm(), 1e-3) << fb.bodies[i].name;
  }
}

TEST(Output, UsageErrorsExit64AndHelpExits0) {
  EXPECT_EQ(WEXITSTATUS(std::system((kBin + "/asmplan-import >/dev/null 2>&1").c_str())), 64);
  EXPECT_EQ(WEXITSTATUS(std::system((kBin + "/asmplan-import a -o b --frobnicate >/dev/null 2>&1").c_str())), 64);
  EXPECT_EQ(WEXITSTATUS(std::system((kBin + "/asmplan-import --help >/dev/null 2>&1").c_str())), 0);
}

TEST(Output, WritesAssemblyAndMeshStoreThatReadBack) {
  TempDir t;
  RunResult r = run_import(kSamples + "/bolted", t.str() + "/out");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("asmplan-import: product \"bolted\": 6 parts from 6 files"), std::string::npos) << r.err;
  Assembly a = assembly_from_json(read_json_file(t.str() + "/out/assembly.json"), "assembly.json");
  std::vector<Mesh> m = read_mesh_store(t.str() + "/out/meshes.bin", a);
  ASSERT_EQ(m.size(), 6u);
  EXPECT_EQ(a.parts[0].name, "base");
  EXPECT_EQ(a.fasteners.size(), 4u);
  EXPECT_GT(a.tolerance, 0);
  for (const auto& e : fs::directory_iterator(t.path / "out"))
    EXPECT_EQ(e.path().filename().string().find("tmp"), std::string::npos) << "temporary left behind: " << e.path();
}

// Issue 14: densities per material and per part, the friction coefficient, and their errors.
TEST(Schema, DensityAndFrictionForStability) {
  Manifest m = parse_manifest(json::parse(R"({
    "density": {"default": 2, "steel": 7.85}, "friction": 0.5,
    "parts": [{"name": "a", "file": "a.stl", "material": "steel"}, {"name": "b", "file": "b.stl", "density": 1.2},
              {"name": "c", "file": "c.stl"}, {"name": "d", "file": "d.stl", "material": "steel", "density": 3}]})"),
                              "product.json");
  EXPECT_DOUBLE_EQ(m.friction, 0.5);
  EXPECT_DOUBLE_EQ(part_density(m, m.parts[0], "product.json"), 7.85);   // its material's
  EXPECT_DOUBLE_EQ(part_density(m, m.parts[1], "product.json"), 1.2);    // its own
  EXPECT_DOUBLE_EQ(part_density(m, m.parts[2], "product.json"), 2);      // the default
  EXPECT_DOUBLE_EQ(part_density(m, m.parts[3], "product.json"), 3);      // its own beats its material's
  Manifest plain = parse_manifest(json::parse(R"({"parts": [{"name": "a", "file": "a.stl", "material": "oak"}]})"), "product.json");
  EXPECT_DOUBLE_EQ(plain.friction, 0.3);
  EXPECT_DOUBLE_EQ(part_density(plain, plain.parts[0], "product.json"), 1);   // a DFA-only material: default
  for (const char* bad : {R"({"friction": -1})", R"({"density": {"steel": 0}})", R"({"parts": [{"name": "a", "file": "a.stl", "density": -2}]})"})
    EXPECT_THROW(parse_manifest(json::parse(bad), "product.json"), InputError) << bad;
}

// ---------------------------------------------------------------- hostile inputs (issue 16)

namespace {

RunResult run_import_args(const std::string& dir, const std::string& out, const std::string& args) {
  std::string errfile = out + ".stderr";
  std::string cmd = kBin + "/asmplan-import '" + dir + "' -o '" + out + "' " + args + " 2>'" + errfile + "' >/dev/null";
  int rc = std::system(cmd.c_str());
  RunResult r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ""};
  std::ifstream in(errfile);
  std::getline(in, r.err, '\0');
  fs::remove(errfile);
  return r;
}

// A binary STL header (80 bytes and the triangle count) as a sparse file of the size the count needs
// (or `bytes`): it claims many triangles without taking the disk.
void sparse_stl(const fs::path& p, std::uint32_t count, std::uint64_t bytes) {
  {
    std::ofstream out(p, std::ios::binary);
    std::string h(80, '\0');
    out.write(h.data(), 80);
    out.write(reinterpret_cast<const char*>(&count), 4);
  }
  fs::resize_file(p, bytes);
}

}  // namespace

TEST(BadInput, HostileInputsExitTwoNamingTheFileAndWriteNothing) {
  const std::string stl = stl_binary(cube());
  auto manifest = [](const std::string& parts) { return R"({"parts": )" + parts + "}"; };
  struct Case {
    const char* label;
    std::function<void(const TempDir&)> setup;
    std::vector<std::string> message;   // substrings of the one error line
    std::string args;                   // extra asmplan-import arguments
  };
  const std::vector<Case> cases = {
      {"NaN coordinate in OBJ text",
       [&](const TempDir& t) { t.write("a.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"); },
       {"a.obj: part \"a\"", "NaN or infinite"}},
      {"infinite coordinate in binary PLY",
       [&](const TempDir& t) {
         std::string body;
         const float inf = HUGE_VALF, c[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, inf};
         body.append(reinterpret_cast<const char*>(c), sizeof c);
         const std::int32_t f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
         for (const auto& tri : f) body += '\3', body.append(reinterpret_cast<const char*>(tri), sizeof tri);
         t.write("a.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                          "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n" + body);
       },
       {"a.ply: part \"a\"", "NaN or infinite"}},
      {"coordinate too large for its float in PLY text (CGAL's reader refuses the value)",
       [&](const TempDir& t) {
         t.write("a.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
                          "0 0 0\n1 0 0\n0 1 0\n0 0 1e39\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
       },
       {"a.ply: part \"a\": cannot read the PLY file: a value does not fit its declared type"}},
      {"PLY faces without a vertex index list CGAL reads (uchar indices): one line, CGAL's own stays quiet",
       [&](const TempDir& t) {
         t.write("a.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar uchar vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
       },
       {"a.ply: part \"a\": cannot read the PLY file: a value does not fit its declared type, a face has no vertex_indices list"}},
      {"PLY face naming a vertex past the last (fuzz/regressions/import_ply)",
       [&](const TempDir& t) {
         t.write("a.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
                          "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 40\n");
       },
       {"a.ply: part \"a\": face 4 refers to vertex 41 but the mesh has 4 vertices"}},
      {"PLY header without end_header (fuzz/regressions/import_ply: assimp hangs on it)",
       [&](const TempDir& t) { t.write("a.ply", read_file(kSamples + "/../fuzz/regressions/import_ply/malformed-property-hang.ply")); },
       {"a.ply: part \"a\": not a readable PLY file: bad header line"}},
      {"PLY whose magic is \"Ply\" (fuzz/regressions/import_ply: assimp takes it and hangs)",
       [&](const TempDir& t) { t.write("a.ply", read_file(kSamples + "/../fuzz/regressions/import_ply/capital-magic-hang.ply")); },
       {"a.ply: part \"a\": not a readable PLY file: its first line is not \"ply\""}},
      {"PLY header whose end_header is inside a comment (fuzz/regressions/import_ply: assimp hangs on it)",
       [&](const TempDir& t) { t.write("a.ply", read_file(kSamples + "/../fuzz/regressions/import_ply/end-header-in-comment-hang.ply")); },
       {"a.ply: part \"a\": not a readable PLY file: bad header line \"format ascii 1.0\""}},
      {"PLY property line not of the PLY forms",
       [&](const TempDir& t) {
         t.write("a.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty 20 10 0\nend_header\n0 0 0\n");
       },
       {"a.ply: part \"a\": not a readable PLY file: bad header line \"property 20 10 0\""}},
      {"STL triangle count beyond the file",
       [&](const TempDir& t) { t.write("a.stl", stl.substr(0, 80) + std::string("\x10\x27\0\0", 4) + stl.substr(84)); },
       {"a.stl: part \"a\": binary STL header says 10000 triangles (500084 bytes) but the file has only 684 bytes"}},
      {"garbled STEP",
       [&](const TempDir& t) {
         std::string junk(4000, '\0');
         std::uint32_t x = 12345;
         for (auto& ch : junk) ch = static_cast<char>((x = x * 1664525u + 1013904223u) >> 24);
         t.write("a.step", junk);
       },
       {"a.step: part \"a\": not a readable STEP file"}},
      {"STEP cut in the middle of its data",
       [&](const TempDir& t) {
         std::string s = read_file(kData + "/kicad-relay-g6s/Relay_DPDT_Omron_G6S-2.step");
         t.write("a.step", s.substr(0, s.size() / 2));
       },
       {"a.step: part \"a\": not a readable STEP file: it does not end with \"END-ISO-10303-21;\""}},
      {"product.json nested 20000 deep",
       [&](const TempDir& t) {
         t.write("a.stl", stl);
         t.write("product.json", "{\"parts\": " + std::string(20000, '[') + std::string(20000, ']') + "}");
       },
       {"product.json: not valid JSON for asmplan: nested 20001 levels deep, more than the limit of 512"}},
      {"product.json of 1 GB",
       [&](const TempDir& t) {
         t.write("a.stl", stl);
         t.write("product.json", "{\"parts\": [");
         fs::resize_file(t.path / "product.json", std::uintmax_t(1) << 30);   // sparse: no disk taken
       },
       {"product.json: the file is 1073741824 bytes, more than the limit of 67108864 bytes"}},
      {"part file is a symbolic link (inside the directory)",
       [&](const TempDir& t) {
         t.write("real.stl", stl);
         fs::create_symlink("real.stl", t.path / "a.stl");
         t.write("product.json", manifest(R"([{"name": "a", "file": "a.stl"}])"));
       },
       {"$.parts[0].file: part \"a\": \"a.stl\" is a symbolic link"}},
      {"discovered part file is a symbolic link",
       [&](const TempDir& t) {
         t.write("../" + t.path.filename().string() + "-outside-part.stl", stl);
         fs::create_symlink(t.path.parent_path() / (t.path.filename().string() + "-outside-part.stl"), t.path / "a.stl");
       },
       {"a.stl: part file is a symbolic link"}},
      {"path through a linked folder leading outside",
       [&](const TempDir& t) {
         t.write("../asmplan-outside-dir/a.stl", stl);
         fs::create_directory_symlink(t.path.parent_path() / "asmplan-outside-dir", t.path / "sub");
         t.write("product.json", manifest(R"([{"name": "a", "file": "sub/a.stl"}])"));
       },
       {"$.parts[0].file: part \"a\": \"sub/a.stl\" resolves", "outside the product directory"}},
      {"STL of 50 million triangles",
       [&](const TempDir& t) { sparse_stl(t.path / "a.stl", 50'000'000, 84 + 50ull * 50'000'000); },
       {"a.stl: part \"a\": binary STL header says 50000000 triangles, more than the limit of 20000000 triangles per part file"}},
      {"PLY declaring 50 million faces",
       [&](const TempDir& t) {
         t.write("a.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                          "property float z\nelement face 50000000\nproperty list uchar int vertex_indices\nend_header\n");
       },
       {"a.ply: part \"a\": PLY header declares 50000000 face elements, more than the limit of 20000000"}},
      {"limit lowered in the manifest",
       [&](const TempDir& t) {
         t.write("a.stl", stl);
         t.write("product.json", R"({"parts": [{"name": "a", "file": "a.stl"}], "settings": {"max_triangles": 6}})");
       },
       {"a.stl: part \"a\"", "12 triangles, more than the limit of 6"}},
      {"limit lowered on the command line",
       [&](const TempDir& t) { t.write("a.stl", stl); },
       {"a.stl: part \"a\"", "12 triangles, more than the limit of 6"},
       "--max-triangles 6"},
      {"duplicate part names after normalisation",
       [&](const TempDir& t) {
         t.write("a.stl", stl);
         t.write("b.stl", stl_binary(cube(10, Vec3(20, 0, 0))));
         t.write("product.json", manifest(R"([{"name": "Bolt", "file": "a.stl"}, {"name": " bolt", "file": "b.stl"}])"));
       },
       {"product.json: $.parts[1].name: part name \" bolt\" is the same as \"Bolt\" after normalisation"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    TempDir t;
    c.setup(t);
    TempDir fresh;
    RunResult r = run_import_args(t.str(), fresh.str() + "/out", c.args);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("asmplan-import: error: " + t.str() + "/", 0), 0u) << "the message names the file: " << r.err;
    for (const auto& m : c.message) EXPECT_NE(r.err.find(m), std::string::npos) << "missing \"" << m << "\" in: " << r.err;
    if (std::getenv("ASMPLAN_TEST_SHOW_ERRORS")) std::fprintf(stderr, "%-52s %s", c.label, r.err.c_str());
    EXPECT_FALSE(fs::exists(fresh.path / "out" / "assembly.json"));
    EXPECT_FALSE(fs::exists(fresh.path / "out" / "meshes.bin"));
    std::error_code ec;
    fs::remove(t.path.parent_path() / (t.path.filename().string() + "-outside-part.stl"), ec);
    fs::remove_all(t.path.parent_path() / "asmplan-outside-dir", ec);
  }
}

TEST(Readers, DiscoveredNamesDifferingOnlyInCaseGetSuffixes) {
  TempDir t;
  t.write("Bolt.stl", stl_binary(cube()));
  t.write("bolt.stl", stl_binary(cube(10, Vec3(20, 0, 0))));
  ImportResult r = import_dir(t.str());
  ASSERT_EQ(r.assembly.parts.size(), 2u);
  EXPECT_EQ(r.assembly.parts[0].name, "Bolt");
  EXPECT_EQ(r.assembly.parts[1].name, "bolt_2");
}

TEST(Readers, LimitsAreReadFromTheManifestAndTheOptions) {
  TempDir t;
  t.write("a.stl", stl_binary(cube()));
  t.write("product.json", R"({"parts": [{"name": "a", "file": "a.stl"}], "settings": {"max_triangles": 12}})");
  EXPECT_EQ(import_dir(t.str()).assembly.parts[0].triangles, 12u);   // at the limit: fine
  ImportOptions o;
  o.product_dir = t.str();
  o.verbosity = 0;
  o.max_triangles = 11;   // the option overrides the manifest
  EXPECT_THROW(import_product(o), InputError);
}

namespace {

// The cube of cube() as a PLY file: ASCII, or binary (little or big endian), its faces as six quads
// (`quads`) or twelve triangles; float coordinates, "list uchar int vertex_indices".
std::string ply_cube(const std::string& format, bool quads) {
  const Mesh m = cube();
  std::vector<std::vector<int>> faces;
  if (quads)   // each pair of triangles of cube() as the quad around it, same orientation
    faces = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  else
    for (auto t : m.triangles) faces.push_back({int(t[0]), int(t[1]), int(t[2])});
  std::string s = "ply\nformat " + format + " 1.0\ncomment asmplan test\nelement vertex 8\nproperty float x\n"
                  "property float y\nproperty float z\nelement face " + std::to_string(faces.size()) +
                  "\nproperty list uchar int vertex_indices\nend_header\n";
  const bool big = format == "binary_big_endian";
  auto put = [&](const void* p, std::size_t n) {
    std::string b(static_cast<const char*>(p), n);
    if (big) std::reverse(b.begin(), b.end());
    s += b;
  };
  for (const Vec3& v : m.vertices)
    for (int k = 0; k < 3; ++k) {
      float c = static_cast<float>(v[k]);
      if (format == "ascii") s += std::to_string(c) + (k == 2 ? "\n" : " ");
      else put(&c, 4);
    }
  for (const auto& f : faces) {
    if (format == "ascii") {
      s += std::to_string(f.size());
      for (int i : f) s += " " + std::to_string(i);
      s += "\n";
      continue;
    }
    unsigned char n = static_cast<unsigned char>(f.size());
    s += static_cast<char>(n);
    for (int i : f) put(&i, 4);
  }
  return s;
}

}  // namespace

TEST(Readers, PlyAsciiAndBinaryThroughCgalGiveTheCube) {
  for (const char* format : {"ascii", "binary_little_endian", "binary_big_endian"})
    for (bool quads : {false, true}) {
      SCOPED_TRACE(std::string(format) + (quads ? " quads" : " triangles"));
      TempDir t;
      t.write("c.ply", ply_cube(format, quads));
      precheck_part_file(t.str() + "/c.ply", "c.ply", "ply", 100);
      FileBodies fb = read_mesh_file(t.str() + "/c.ply", "c.ply");
      ASSERT_EQ(fb.bodies.size(), 1u);
      Mesh m = fb.bodies[0].mesh;
      EXPECT_EQ(m.vertices.size(), 8u);
      normalise_mesh(m, 1e-6);
      EXPECT_EQ(m.triangles.size(), 12u);
      EXPECT_NEAR(signed_volume(m), 1000, 1e-9);
    }
}

TEST(Readers, PlyConcaveQuadIsSplitInsideItsOutline) {
  // The dart A(0,0) B(4,2) C(0,4) D(1,2), concave at D: area 6 by the shoelace formula. Split from A
  // the triangles would cover 8 + 2 (ACD folds back); split from the reflex corner D, 3 + 3.
  TempDir t;
  t.write("d.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
                   "element face 1\nproperty list uchar uint vertex_indices\nend_header\n0 0 0\n4 2 0\n0 4 0\n1 2 0\n4 0 1 2 3\n");
  FileBodies fb = read_mesh_file(t.str() + "/d.ply", "d.ply");
  ASSERT_EQ(fb.bodies.size(), 1u);
  const Mesh& m = fb.bodies[0].mesh;
  ASSERT_EQ(m.triangles.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(face_area(m, k), 3, 1e-12);
    EXPECT_NEAR(face_normal(m, k).z(), 1, 1e-12) << "same orientation as the quad";
  }
}

TEST(Precheck, PlyHeadersCgalCannotBeTrustedWithAreRefused) {
  // Refused by precheck_part_file, or ("reader:") by the reader itself.
  const std::string head = "ply\nformat binary_little_endian 1.0\n";
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  struct Case {
    std::string label, text, message;
  };
  const std::vector<Case> cases = {
      {"element without properties (CGAL loops over its count)",
       head + "element vertex 3\n" + xyz + "element junk 1000000000000000000\nend_header\n" + std::string(40, '\0'),
       "p.ply: not a readable PLY file: element \"junk\" has no properties"},
      {"32-bit list count (CGAL resizes to it before reading)",
       head + "element vertex 3\n" + xyz + "element face 1\nproperty list uint int vertex_indices\nend_header\n" + std::string(60, '\xff'),
       "list property \"vertex_indices\" of element \"face\" counts its entries with a uint"},
      {"integer coordinates (CGAL casts them to float unchecked)",
       head + "element vertex 3\nproperty int x\nproperty float y\nproperty float z\nend_header\n" + std::string(40, '\0'),
       "vertex coordinate \"x\" has type int; asmplan reads float or double coordinates"},
      {"halfedge with float source",
       head + "element halfedge 1\nproperty float source\nproperty uint target\nend_header\n" + std::string(8, '\0'),
       "halfedge property \"source\" has type float"},
      {"negative list count (CGAL resizes the list to it): refused by the reader",
       head + "element vertex 3\n" + xyz + "element face 1\nproperty list char int vertex_indices\nend_header\n" +
           std::string(36, '\0') + std::string("\xff\0\0\0\0", 5),
       "reader:a list (a face's vertex indices) has a negative count"},
      {"format not the second line", "ply\ncomment x\nformat ascii 1.0\nend_header\n", "its second line is not the format line"},
      {"a second format line", "ply\nformat ascii 1.0\nformat ascii 1.0\nend_header\n", "bad header line \"format ascii 1.0\""},
      {"ASCII PLY with more elements than bytes",
       "ply\nformat ascii 1.0\nelement vertex 1000\n" + xyz + "end_header\n0 0 0\n",
       "PLY header declares 1000 elements but the file has only"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    TempDir t;
    t.write("p.ply", c.text);
    try {
      precheck_part_file(t.str() + "/p.ply", "p.ply", "ply", 1000);
      if (c.message.rfind("reader:", 0) == 0) read_mesh_file(t.str() + "/p.ply", "p.ply");
      ADD_FAILURE() << "not refused";
    } catch (const InputError& e) {
      const std::string want = c.message.rfind("reader:", 0) == 0 ? c.message.substr(7) : c.message;
      EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
    }
  }
}

TEST(Precheck, TextFormatsOverTheTriangleLimitAreRefusedBeforeReading) {
  // Generated files with small limits: 30 ASCII STL facets, 10 OBJ quads (20 triangles), OFF and glTF
  // headers; the committed glTF, GLB and COLLADA files at their triangle count and one under.
  std::string stl = "solid vertex vertex vertex\n";   // a solid's name is not counted
  for (int k = 0; k < 30; ++k)
    stl += "facet normal 0 0 1\n outer loop\n  vertex " + std::to_string(k) + " 0 0\n  vertex " + std::to_string(k + 1) +
           " 0 0\n  vertex " + std::to_string(k) + " 1 0\n endloop\nendfacet\n";
  stl += "endsolid vertex vertex vertex\n";
  std::string obj;
  for (int k = 0; k < 22; ++k) obj += "v " + std::to_string(k) + " 0 0\n";
  for (int k = 0; k < 10; ++k)   // a comment's words are not corners
    obj += "f " + std::to_string(k + 1) + " " + std::to_string(k + 2) + " " + std::to_string(k + 12) + " " +
           std::to_string(k + 13) + " # quad " + std::to_string(k) + " of ten\n";
  struct Case {
    std::string file, text;
    std::size_t limit;
    std::string message;   // empty: passes at this limit
  };
  const std::vector<Case> cases = {
      {"a.stl", stl, 29, "a.stl: ASCII STL holds at least 30 triangles, more than the limit of 29 triangles per part file"},
      {"a.stl", stl, 30, ""},
      {"a.obj", obj, 19, "a.obj: OBJ file holds at least 20 triangles, more than the limit of 19"},
      {"a.obj", obj, 20, ""},
      {"a.obj", obj, 7, "a.obj: OBJ file holds at least 22 vertices, more than 3 times the limit of 7"},
      {"a.off", "OFF\n# a comment\n8 50000000 0\n0 0 0\n", 20'000'000,
       "a.off: OFF header declares 50000000 faces (at least as many triangles), more than the limit of 20000000"},
      {"a.off", "OFF 8 4000000 0\n0 0 0\n", 20'000'000, "declares 8 vertices and 4000000 faces but the file has only"},
      {"a.gltf", R"({"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"indices": 0, "attributes": {"POSITION": 1}}]}],
                     "accessors": [{"count": 150000000}, {"count": 3}]})", 20'000'000,
       "a.gltf: glTF accessors declare 50000000 triangles, more than the limit of 20000000"},
      // The committed two-cube files: one cube mesh of 12 triangles (instanced twice: 24 once read).
      {"a.gltf", read_file(kData + "/importers/formats/cubes.gltf"), 11, "a.gltf: glTF accessors declare 12 triangles"},
      {"a.gltf", read_file(kData + "/importers/formats/cubes.gltf"), 12, ""},
      {"a.glb", read_file(kData + "/importers/formats/cubes.glb"), 11, "a.glb: glTF accessors declare 12 triangles"},
      {"a.glb", read_file(kData + "/importers/formats/cubes.glb"), 12, ""},
      {"a.dae", read_file(kData + "/importers/formats/cubes.dae"), 11, "a.dae: COLLADA file declares at least 12 triangles"},
      {"a.dae", read_file(kData + "/importers/formats/cubes.dae"), 12, ""},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file + " at limit " + std::to_string(c.limit));
    TempDir t;
    t.write(c.file, c.text);
    std::string got;
    try {
      precheck_part_file(t.str() + "/" + c.file, c.file, extension_of(c.file), c.limit);
    } catch (const InputError& e) {
      got = e.what();
    }
    if (c.message.empty()) EXPECT_EQ(got, "");
    else EXPECT_NE(got.find(c.message), std::string::npos) << got;
  }
  // Through asmplan-import: exit 2, the file named, nothing written (the STL with --max-triangles 29).
  TempDir t, out;
  t.write("a.stl", stl);
  RunResult r = run_import_args(t.str(), out.str() + "/out", "--max-triangles 29");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(t.str() + "/a.stl: part \"a\": ASCII STL holds at least 30 triangles"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out.path / "out" / "assembly.json"));
}

// ---------------------------------------------------------------- OBJ objects and groups

namespace {

// The 8 vertices and 12 faces of cube(s, o) as OBJ lines; `first` is the OBJ index of its first vertex.
std::string obj_cube(int first, double s, Vec3 o) {
  Mesh m = cube(s, o);
  std::ostringstream out;
  out.imbue(std::locale::classic());
  for (const auto& v : m.vertices) out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (auto t : m.triangles) out << "f " << first + t[0] << " " << first + t[1] << " " << first + t[2] << "\n";
  return out.str();
}

}  // namespace

TEST(Readers, ObjPartsAreNamedAfterTheirObjectsElseTheirGroups) {
  // Cubes of 10 mm at x = 0, 20, 40 (8 vertices each). assimp 5.2 turns every `g` into an object of its
  // own, so "o lid / g lidgroup" used to give a part "lidgroup" (and "o left / g cube / o right / g cube"
  // the parts "cube" and "right").
  const std::string a = obj_cube(1, 10, Vec3(0, 0, 0)), b = obj_cube(9, 10, Vec3(20, 0, 0)),
                    c = obj_cube(17, 10, Vec3(40, 0, 0));
  struct Case {
    const char* label;
    std::string text;
    std::vector<std::string> names;   // parts in file order
    std::vector<std::size_t> triangles;
  };
  const std::vector<Case> cases = {
      {"two objects, each with its group", "o lid\ng lidgroup\n" + a + "o base\ng basegroup\n" + b,
       {"lid", "base"}, {12, 12}},
      {"the same group name in both objects", "o left\ng cube\n" + a + "o right\ng cube\n" + b,
       {"left", "right"}, {12, 12}},
      {"groups only", "g lid\n" + a + "g base\n" + b, {"lid", "base"}, {12, 12}},
      {"objects only", "o lid\n" + a + "o base\n" + b, {"lid", "base"}, {12, 12}},
      {"an object of two groups is one part", "o lid\ng top\n" + a + "g side\n" + b + "o base\ng top\n" + c,
       {"lid", "base"}, {24, 12}},
      {"a group before the first object", "g loose\n" + a + "o lid\ng top\n" + b, {"loose", "lid"}, {12, 12}},
      {"an object name with a space, CRLF line ends",
       replace_all_text("o my lid\ng g1\n" + a + "o the base\ng g2\n" + b, "\n", "\r\n"),
       {"my lid", "the base"}, {12, 12}},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.label);
    TempDir t;
    t.write("pair.obj", k.text);
    ImportResult r = import_dir(t.str());
    std::vector<std::string> names;
    std::vector<std::size_t> tris;
    for (const auto& p : r.assembly.parts) {
      names.push_back(p.name);
      tris.push_back(p.triangles);
      EXPECT_EQ(p.source, "pair.obj#" + p.name);
    }
    EXPECT_EQ(names, k.names);
    EXPECT_EQ(tris, k.triangles);
  }
  // The placement follows the name: "base" is the cube at x = 20 in the first case.
  TempDir t;
  t.write("pair.obj", cases[0].text);
  ImportResult r = import_dir(t.str());
  EXPECT_NEAR(part(r.assembly, "lid").box.min.x(), 0, 1e-9);
  EXPECT_NEAR(part(r.assembly, "base").box.min.x(), 20, 1e-9);
  EXPECT_NEAR(part(r.assembly, "base").volume, 1000, 1e-6);
  // A manifest selects the object by its `o` name.
  t.write("product.json", R"({"parts": [{"name": "b", "file": "pair.obj", "node": "base"}]})");
  r = import_dir(t.str());
  ASSERT_EQ(r.assembly.parts.size(), 1u);
  EXPECT_NEAR(r.assembly.parts[0].box.min.x(), 20, 1e-9);
  EXPECT_EQ(r.assembly.parts[0].source, "pair.obj#base");
  // The shipped fixture (exported with "o left / g cube", "o right / g cube").
  FileBodies fb = read_mesh_file(kData + "/importers/formats/cubes.obj", "cubes.obj");
  ASSERT_EQ(fb.bodies.size(), 2u);
  EXPECT_EQ(fb.bodies[0].name, "left");
  EXPECT_EQ(fb.bodies[1].name, "right");
}

TEST(Readers, ReplacedCharactersInDiscoveredNamesAreWarnedAbout) {
  // '#' in a file name, surrounding spaces, a control character, and '#' in an OBJ object's name: each
  // part is renamed and says so in assembly.json's part warnings and on stderr, naming the file, the
  // name as found and the part name. An unchanged name gets no such warning.
  TempDir t;
  t.write("m4#2.stl", stl_binary(cube()));
  t.write(" spaced .stl", stl_binary(cube(10, Vec3(20, 0, 0))));
  t.write("tab\tbed.stl", stl_binary(cube(10, Vec3(40, 0, 0))));
  t.write("plain.stl", stl_binary(cube(10, Vec3(60, 0, 0))));
  t.write("pair.obj", "o lid#1\n" + obj_cube(1, 10, Vec3(80, 0, 0)) + "o base\n" + obj_cube(9, 10, Vec3(100, 0, 0)));
  struct Expect {
    std::string part, file, raw;   // raw as printed
    bool body;
  };
  const std::vector<Expect> renamed = {{"m4_2", "m4#2.stl", "m4#2", false},
                                       {"spaced", " spaced .stl", " spaced ", false},
                                       {"tab_bed", "tab\tbed.stl", "tab\\x09bed", false},
                                       {"lid_1", "pair.obj", "lid#1", true}};
  const std::string out = t.str() + "/out";
  RunResult run = run_import(t.str(), out);
  ASSERT_EQ(run.status, 0) << run.err;
  Assembly a = assembly_from_json(read_json_file(out + "/assembly.json"), "assembly.json");
  ASSERT_EQ(a.parts.size(), 6u);
  for (const auto& e : renamed) {
    SCOPED_TRACE(e.part);
    int i = a.find(e.part);
    ASSERT_GE(i, 0);
    const std::string printed_file = e.file == "tab\tbed.stl" ? "tab\\x09bed.stl" : e.file;
    const std::string w = std::string("renamed: ") + (e.body ? "body" : "file name") + " \"" + e.raw + "\" of \"" +
                          printed_file + "\" became part name \"" + e.part + "\"";
    ASSERT_EQ(a.parts[i].warnings.size(), 1u);
    EXPECT_EQ(a.parts[i].warnings[0].rfind(w, 0), 0u) << a.parts[i].warnings[0];
    EXPECT_NE(run.err.find("warning: part \"" + e.part + "\""), std::string::npos) << run.err;
    EXPECT_NE(run.err.find(w), std::string::npos) << run.err;
  }
  EXPECT_TRUE(part(a, "plain").warnings.empty());
  EXPECT_TRUE(part(a, "base").warnings.empty());
  // The mesh checks still say every part is sound: a rename is not a mesh problem.
  EXPECT_NE(run.err.find("mesh checks: every part closed"), std::string::npos) << run.err;
}

// ---------------------------------------------------------------- tool names in product.json

TEST(Schema, UnknownToolNamesAreRefusedNamingThePathAndSimilarTools) {
  // A library of five tools in two families (what asmplan-import wires in from constraints/).
  ToolNames lib;
  lib.names = {"hex-key-2", "hex-key-3", "hex-key-4", "socket-8", "socket-10"};
  lib.family = {"hex_key", "hex_key", "hex_key", "socket_wrench", "socket_wrench"};
  lib.known = [&](const std::string& n) { return std::find(lib.names.begin(), lib.names.end(), n) != lib.names.end(); };
  lib.source = "test library";
  const std::string head = R"({"parts": [{"name": "s", "file": "s.stl"}, {"name": "b", "file": "b.stl"}], )";
  struct Case {
    const char* label;
    std::string annotations;
    std::string message;   // "" when accepted
  };
  const std::vector<Case> cases = {
      {"known tools", R"("fasteners": [{"part": "s", "tool": "hex-key-3"}], "tools": [{"tool": "socket-8", "targets": ["b"]}])", ""},
      {"no tool named", R"("fasteners": [{"part": "s", "head": "hex"}])", ""},
      {"a fastener's tool, one like it",
       R"("fasteners": [{"part": "s", "tool": "hex-key-3"}, {"part": "b", "tool": "hex-key-30"}])",
       "product.json: $.fasteners[1].tool: unknown tool \"hex-key-30\" (known tools like it: hex-key-3, hex-key-2, "
       "hex-key-4; the test library has 5 tools in the families hex_key, socket_wrench: see docs/tool-library.md)"},
      {"a tool use's tool, letter case",
       R"("tools": [{"tool": "socket-8", "targets": ["b"]}, {"tool": "Socket-10", "targets": ["s"]}])",
       "product.json: $.tools[1].tool: unknown tool \"Socket-10\" (known tools like it: socket-10, socket-8;"},
      {"nothing like it: one tool of each family", R"("tools": [{"tool": "wrench", "targets": ["b"]}])",
       "product.json: $.tools[0].tool: unknown tool \"wrench\" (the first tool of each family: hex-key-2, socket-8;"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    Manifest m = parse_manifest(json::parse(head + c.annotations + "}"), "product.json");
    check_tool_names(m, ToolNames{}, "product.json");   // no library wired in: nothing is checked
    try {
      check_tool_names(m, lib, "product.json");
      EXPECT_EQ(c.message, "") << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(c.message, "") << e.what();
      EXPECT_EQ(std::string(e.what()).rfind(c.message, 0), 0u) << e.what();
    }
  }
}

TEST(BadInput, UnknownToolExitsTwoAtImportNamingProductJson) {
  // Through asmplan-import, which wires in the built-in tool library: samples/bolted with its second
  // screw's tool misspelt. Refused before any part file is read; nothing is written.
  TempDir t;
  fs::copy(kSamples + "/bolted", t.path / "p");
  json m = read_json_file((t.path / "p" / "product.json").string());
  ASSERT_EQ(m["fasteners"][1]["tool"], "hex-key-3");
  m["fasteners"][1]["tool"] = "hex-key-30";
  t.write("p/product.json", m.dump(1));
  RunResult r = run_import(t.str() + "/p", t.str() + "/out");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("p/product.json: $.fasteners[1].tool: unknown tool \"hex-key-30\" (known tools like it: hex-key-3,"),
            std::string::npos) << r.err;
  EXPECT_NE(r.err.find("built-in tool library"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.path / "out" / "assembly.json"));
  // A tool use with a tool the library has is accepted.
  m["fasteners"][1]["tool"] = "hex-key-3";
  m["tools"] = json::array({json{{"tool", "socket-10"}, {"targets", json::array({"cover"})}}});
  t.write("p/product.json", m.dump(1));
  r = run_import(t.str() + "/p", t.str() + "/out");
  EXPECT_EQ(r.status, 0) << r.err;
}

// ---- Issue 23 (names of STEP parts) and issue 29 item 1 (damaged STEP files) ----

namespace {

std::vector<std::string> lower_names(const Assembly& a) {
  std::vector<std::string> v;
  for (const auto& p : a.parts) {
    std::string n = p.name;
    for (auto& c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    v.push_back(n);
  }
  return v;
}

// The pen's STEP file cut at half its lines, re-terminated (issue 29's damaged file).
std::string cut_pen() {
  std::string s = read_file(kData + "/aplan-pen/asm_bourjault_ballpoint.stp");
  std::size_t lines = std::count(s.begin(), s.end(), '\n'), pos = 0;
  for (std::size_t k = 0; k < lines / 2; ++k) pos = s.find('\n', pos) + 1;
  return s.substr(0, pos) + "ENDSEC;\nEND-ISO-10303-21;\n";
}

}  // namespace

TEST(StepNames, Ap203WithoutInstanceNamesAndAp214NamedGiveTheSameNames) {
  // tests/data/importers/step-names (make_step_fixtures.cpp, written by STEPCAFControl_Writer): one
  // bracket, once with every instance named in lower case (AP214), once with none (AP203: OCCT then
  // reads the NAUO ids "7", "8", ... and label entries "=>[0:1:1:6]").
  struct Case {
    const char* label;
    const char* file;
    std::vector<std::string> names;
  };
  const std::vector<Case> cases = {
      {"AP214, named", "bracket_ap214.step", {"plate", "bolt", "bolt_2", "nut", "nut_2", "pins_1", "pins_2"}},
      {"AP203, unnamed: products' names", "bracket_ap203.step", {"PLATE", "BOLT", "BOLT_2", "NUT", "NUT_2", "PINS_1", "PINS_2"}},
  };
  std::vector<std::vector<std::string>> lowered;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    TempDir t;
    t.copy(kData + "/importers/step-names/" + c.file, c.file);
    ImportResult r = import_dir(t.str());
    std::vector<std::string> got;
    for (const auto& p : r.assembly.parts) {
      got.push_back(p.name);
      EXPECT_EQ(p.name.find("=>"), std::string::npos) << p.name;
      EXPECT_EQ(p.source.find("=>"), std::string::npos) << p.source;
    }
    EXPECT_EQ(got, c.names);
    lowered.push_back(lower_names(r.assembly));
    // De-duplication says so: the second bolt's warning names the name it got.
    const Part& second = r.assembly.parts[2];
    ASSERT_FALSE(second.warnings.empty());
    EXPECT_NE(second.warnings.back().find("is shared by 2 bodies of the file: this one, number 2 in file order, becomes \"" +
                                          second.name + "\""), std::string::npos) << second.warnings.back();
    EXPECT_TRUE(r.assembly.parts[1].warnings.empty());
  }
  EXPECT_EQ(lowered[0], lowered[1]);
}

TEST(StepNames, InternalLabelEntriesNeverBecomeNames) {
  // The AP203 file with the products' names removed too: nothing is left to name the parts by but the
  // file, so they are named after it (never "=>[0:1:1:3]" nor a NAUO id).
  TempDir t;
  std::string s = read_file(kData + "/importers/step-names/bracket_ap203.step");
  for (const char* p : {"PLATE", "BOLT", "NUT", "PINS", "BRACKET"}) s = replace_all(s, "'" + std::string(p) + "'", "''");
  t.write("bracket.step", s);
  ImportResult r = import_dir(t.str());
  ASSERT_EQ(r.assembly.parts.size(), 7u);
  for (const auto& p : r.assembly.parts) {
    EXPECT_EQ(p.name.find("=>"), std::string::npos) << p.name;
    EXPECT_EQ(p.name.find("[0:"), std::string::npos) << p.name;
    EXPECT_FALSE(std::isdigit(static_cast<unsigned char>(p.name[0]))) << p.name;
    EXPECT_EQ(p.name.rfind("bracket_", 0), 0u) << p.name;   // not "SOLID", a representation item's name
  }
}

TEST(DamagedStep, CutPenExitsTwoNamingTheFileAndTheFirstBadEntity) {
  TempDir t;
  t.write("pen/pen.stp", cut_pen());
  RunResult r = run_import(t.str() + "/pen", t.str() + "/out");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("pen/pen.stp: part \"pen\": damaged STEP file: instance #512 (ADVANCED_BREP_SHAPE_REPRESENTATION, "
                       "line 601, in the shape of product \"cartridge_001\") refers to #695, which the file does not define"),
            std::string::npos) << r.err;
  EXPECT_NE(r.err.find("damaged_step"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t.path / "out" / "assembly.json"));
  EXPECT_FALSE(fs::exists(t.path / "out" / "meshes.bin"));
  // asmplan run stops at the import stage with its status.
  std::string cmd = kBin + "/asmplan run '" + t.str() + "/pen' -o '" + t.str() + "/run' -q >/dev/null 2>&1";
  int rc = std::system(cmd.c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 2);
  EXPECT_FALSE(fs::exists(t.path / "run" / "assembly.json"));
}

TEST(DamagedStep, WarnSettingKeepsWhatIsLeftAndNamesWhatIsLost) {
  TempDir t;
  t.write("pen.stp", cut_pen());
  t.write("product.json", R"({"settings": {"damaged_step": "warn"}})");
  ImportResult r = import_dir(t.str());
  ASSERT_FALSE(r.assembly.parts.empty());
  std::string all;
  for (const auto& p : r.assembly.parts)
    for (const auto& w : p.warnings) all += w + "\n";
  EXPECT_NE(all.find("damaged STEP file read as far as it goes (settings.damaged_step \"warn\"): 7 references to undefined "
                     "instances, the first: #512"), std::string::npos) << all;
  EXPECT_NE(all.find("product \"cartridge_001\""), std::string::npos) << all;
  // A bad value of the setting is refused by the schema.
  t.write("product.json", R"({"settings": {"damaged_step": "ignore"}})");
  EXPECT_THROW(import_dir(t.str()), InputError);
}

TEST(DamagedStep, IntactFilesPassTheCheck) {
  // The reference scan accepts every STEP file of the test data (no false alarm on good files).
  for (const char* f : {"/aplan-pen/asm_bourjault_ballpoint.stp", "/importers/step-names/bracket_ap203.step",
                        "/importers/step-names/bracket_ap214.step", "/kicad-relay-g6s/Relay_DPDT_Omron_G6S-2.step",
                        "/kicad-usb-c-16p/USB_C_Receptacle_GCT_USB4105-xx-A_16P_TopMnt_Horizontal.step", "/occt-motor/motor-c.step"}) {
    SCOPED_TRACE(f);
    TempDir t;
    t.copy(kData + f, fs::path(f).filename().string());
    EXPECT_NO_THROW(import_dir(t.str()));
  }
}

// ---------------------------------------------------------------- specks (issue 29)

namespace {

// A regular octahedron of radius r at o as OBJ lines (6 vertices, 8 faces): a speck tessellated otherwise.
std::string obj_octahedron(int first, double r, Vec3 o) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  const Vec3 v[6] = {{r, 0, 0}, {-r, 0, 0}, {0, r, 0}, {0, -r, 0}, {0, 0, r}, {0, 0, -r}};
  for (const auto& p : v) out << "v " << o.x() + p.x() << " " << o.y() + p.y() << " " << o.z() + p.z() << "\n";
  const int f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (const auto& t : f) out << "f " << first + t[0] << " " << first + t[1] << " " << first + t[2] << "\n";
  return out.str();
}

}  // namespace

TEST(Import, SpecksBelowTwiceTheContactToleranceAreDroppedWithAWarning) {
  // Two 10 mm cubes 20 mm apart (box 30 x 10 x 10, contact tolerance 5e-4 of its diagonal: 0.0166 mm) and
  // a third body: a speck, exact (a cube) or tessellated (an octahedron), below or above the tolerance.
  const std::string two = "o holder\n" + obj_cube(1, 10, Vec3(0, 0, 0)) + "o clip\n" + obj_cube(9, 10, Vec3(20, 0, 0));
  struct Case {
    const char* label;
    std::string body;
    bool dropped;
  };
  const std::vector<Case> cases = {
      {"a 0.002 mm cube", obj_cube(17, 0.002, Vec3(12, 5, 5)), true},
      {"a 0.012 mm octahedron (8 facets)", obj_octahedron(17, 0.006, Vec3(12, 5, 5)), true},
      {"a 0.015 mm cube touching the holder", obj_cube(17, 0.015, Vec3(10, 5, 5)), true},
      {"a 0.05 mm cube: three times the tolerance", obj_cube(17, 0.05, Vec3(12, 5, 5)), false},
      {"a 0.025 mm cube: 1.5 times the tolerance", obj_cube(17, 0.025, Vec3(12, 5, 5)), true},
      {"a 0.04 mm octahedron: 2.4 times the tolerance", obj_octahedron(17, 0.02, Vec3(12, 5, 5)), false},
      {"a flat 5 x 5 x 0.01 mm plate", "v 12 0 0\nv 17 0 0\nv 17 5 0\nv 12 5 0\nv 12 0 0.01\nv 17 0 0.01\nv 17 5 0.01\n"
                                       "v 12 5 0.01\nf 17 19 18\nf 17 20 19\nf 21 22 23\nf 21 23 24\nf 17 18 22\nf 17 22 21\n"
                                       "f 18 19 23\nf 18 23 22\nf 19 20 24\nf 19 24 23\nf 20 17 21\nf 20 21 24\n", false},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.label);
    TempDir t;
    t.write("holder.obj", two + "o speck\n" + k.body);
    ImportResult r = import_dir(t.str());
    EXPECT_NEAR(r.assembly.tolerance, 5e-4 * std::sqrt(30.0 * 30 + 100 + 100), 1e-3);
    ASSERT_EQ(r.assembly.parts.size(), k.dropped ? 2u : 3u);
    ASSERT_EQ(r.meshes.size(), r.assembly.parts.size());
    for (std::size_t i = 0; i < r.assembly.parts.size(); ++i) EXPECT_EQ(r.assembly.parts[i].id, static_cast<int>(i));
    std::string said;
    for (const auto& w : part(r.assembly, "holder").warnings) said += w;
    EXPECT_EQ(said.find("dropped the speck \"speck\" (holder.obj#speck"), k.dropped ? 0u : std::string::npos) << said;
    if (k.dropped) EXPECT_NE(said.find("\"specks\": \"keep\""), std::string::npos) << said;
    // settings.specks "keep" keeps every body.
    t.write("product.json", R"({"settings": {"specks": "keep"}})");
    EXPECT_EQ(import_dir(t.str()).assembly.parts.size(), 3u);
  }
  // A speck the manifest names (a fastener) is kept; so is a file's only body, however small.
  TempDir t;
  t.write("holder.obj", two + "o speck\n" + obj_cube(17, 0.002, Vec3(12, 5, 5)));
  t.write("product.json", R"({"fasteners": [{"part": "speck"}]})");
  EXPECT_EQ(import_dir(t.str()).assembly.parts.size(), 3u);
  TempDir one;
  one.write("a.obj", "o big\n" + obj_cube(1, 10, Vec3(0, 0, 0)));
  one.write("b.obj", "o tiny\n" + obj_cube(1, 0.002, Vec3(12, 5, 5)));
  EXPECT_EQ(import_dir(one.str()).assembly.parts.size(), 2u);
}

// ---------------------------------------------------------------- STEP colours, materials, twins (issue 23)

TEST(StepStyles, MaterialsAndColoursOfAFileWrittenByOpenCascade) {
  // tests/data/importers/step-names/bracket_styles.step (make_step_fixtures.cpp): PLATE steel and #cc0000 on
  // its product, BOLT brass and #1a66b3 on its solid, NUT only #33cc33, PINS neither.
  TempDir t;
  t.copy(kData + "/importers/step-names/bracket_styles.step", "bracket.step");
  ImportResult r = import_dir(t.str());
  struct Want {
    const char *name, *material, *color;
  };
  const Want want[] = {{"plate", "steel", "#cc0000"}, {"bolt", "brass", "#1a66b3"}, {"bolt_2", "brass", "#1a66b3"},
                       {"nut", "", "#33cc33"},        {"nut_2", "", "#33cc33"},      {"pins_1", "", ""}, {"pins_2", "", ""}};
  ASSERT_EQ(r.assembly.parts.size(), 7u);
  for (const auto& w : want) {
    SCOPED_TRACE(w.name);
    const Part& p = part(r.assembly, w.name);
    EXPECT_EQ(p.material, w.material);
    EXPECT_EQ(p.material_source, std::string(w.material).empty() ? "" : "step");
    EXPECT_EQ(p.color, w.color);
  }
  // assembly.json keeps them; a file without them reads back without them.
  Assembly back = assembly_from_json(to_json(r.assembly), "assembly.json");
  EXPECT_EQ(part(back, "plate").material_source, "step");
  EXPECT_EQ(part(back, "bolt").color, "#1a66b3");
  EXPECT_EQ(part(back, "pins_1").color, "");
  EXPECT_EQ(to_json(r.assembly)["parts"][r.assembly.find("pins_1")].count("color"), 0u);
  // A bad colour in a hand-edited assembly.json is an error naming the key.
  json j = to_json(r.assembly);
  j["parts"][0]["color"] = "red";
  try {
    assembly_from_json(j, "assembly.json");
    ADD_FAILURE() << "a colour \"red\" was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("$.parts[0].color"), std::string::npos) << e.what();
  }
  // The manifest's material wins over the file's; a part it leaves without one keeps the file's.
  t.write("product.json", R"({"parts": [{"name": "plate", "file": "bracket.step", "node": "plate", "material": "aluminium"},
                                        {"name": "bolt", "file": "bracket.step", "node": "bolt"},
                                        {"name": "nut", "file": "bracket.step", "node": "nut"}]})");
  ImportResult m = import_dir(t.str());
  EXPECT_EQ(part(m.assembly, "plate").material, "aluminium");
  EXPECT_EQ(part(m.assembly, "plate").material_source, "manifest");
  EXPECT_EQ(part(m.assembly, "plate").color, "#cc0000");
  EXPECT_EQ(part(m.assembly, "bolt").material, "brass");   // both bolt bodies: brass
  EXPECT_EQ(part(m.assembly, "bolt").material_source, "step");
  EXPECT_EQ(part(m.assembly, "nut").material, "");
}

TEST(StepStyles, KicadColoursAndItsDebrisDropped) {
  // tests/data/kicad-battery-2466: KiCad's BatteryHolder_Keystone_2466_1xAAA.step, a dark holder
  // (COLOUR_RGB 0.148, 0.145, 0.145: #262525) and four light contacts (#d2d1c7), plus a 0.01 x 0.02 x
  // 0.02 mm body (_2, debris) that the import drops with a warning naming it (issue 29 item 3).
  TempDir t;
  t.copy(kData + "/kicad-battery-2466/BatteryHolder_Keystone_2466_1xAAA.step", "holder.step");
  ImportResult r = import_dir(t.str());
  ASSERT_EQ(r.assembly.parts.size(), 5u);
  EXPECT_LT(r.assembly.find("Keystone_2466_1xAAA_2"), 0);
  EXPECT_EQ(part(r.assembly, "Keystone_2466_1xAAA_1").color, "#262525");
  for (const char* n : {"Keystone_2466_1xAAA_3", "Keystone_2466_1xAAA_4", "Keystone_2466_1xAAA_5", "Keystone_2466_1xAAA_6"})
    EXPECT_EQ(part(r.assembly, n).color, "#d2d1c7") << n;
  std::string said;
  for (const auto& w : part(r.assembly, "Keystone_2466_1xAAA_1").warnings) said += w + "\n";
  EXPECT_NE(said.find("dropped the speck \"Keystone_2466_1xAAA_2\" (holder.step#Keystone_2466_1xAAA#2, 0.01 x 0.02 x 0.02 mm"),
            std::string::npos) << said;
  EXPECT_NE(said.find("\"specks\": \"keep\""), std::string::npos) << said;
  t.write("product.json", R"({"settings": {"specks": "keep"}})");
  ImportResult kept = import_dir(t.str());
  EXPECT_EQ(kept.assembly.parts.size(), 6u);
  EXPECT_GE(kept.assembly.find("Keystone_2466_1xAAA_2"), 0);
}

TEST(DamagedStep, AProductEmptyAsWrittenIsLeftOutWithAWarning) {
  // tests/data/kicad-qfn-texas: one product's shape representation holds only a placement (no dangling
  // reference, no orphaned shape, nothing failed to transfer): not damage, so the other 14 solids import and
  // a warning names the empty product.
  TempDir t;
  t.copy(kData + "/kicad-qfn-texas/Texas_R-PUQFN-N12.step", "qfn.step");
  ImportResult r = import_dir(t.str());
  ASSERT_EQ(r.assembly.parts.size(), 14u);
  std::string said;
  for (const auto& p : r.assembly.parts)
    for (const auto& w : p.warnings) said += w + "\n";
  EXPECT_NE(said.find("product \"e0319b84-7d98-11ed-bcdd-db420251a6ca_part\" has no geometry in the file"), std::string::npos)
      << said;
}

TEST(StepTwins, IdenticalDefinitionsAreMeshedOnceAndPlacedEach) {
  // tests/data/importers/step-names/twins.step: PIN_A and PIN_B, the same cylinder written as two shapes,
  // at x = 0 and x = 50; PIN_C one 1 mm taller at x = 100. B takes A's triangles, moved by 50 mm; C is
  // meshed on its own. Against a reading with every definition meshed (the cylinders alone in a file).
  FileBodies fb = read_step_file(kData + "/importers/step-names/twins.step", "twins.step", 0.05, 20);
  ASSERT_EQ(fb.bodies.size(), 3u);
  std::string timings;
  for (const auto& s : fb.timings) timings += s + "\n";
  EXPECT_NE(timings.find("(1 of 3 are copies of another: meshed once)"), std::string::npos) << timings;
  EXPECT_NE(timings.find("2 distinct definitions"), std::string::npos) << timings;
  const Mesh &a = fb.bodies[0].mesh, &b = fb.bodies[1].mesh, &c = fb.bodies[2].mesh;
  EXPECT_EQ(fb.bodies[1].name, "PIN_B");
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles, b.triangles);
  double worst = 0;
  for (std::size_t k = 0; k < a.vertices.size(); ++k)
    worst = std::max(worst, (b.vertices[k] - a.vertices[k] - Vec3(50, 0, 0)).norm());
  EXPECT_LT(worst, 1e-9);
  Aabb bc = bounds(c);
  EXPECT_NEAR(bc.max.z() - bc.min.z(), 31, 1e-6);
  EXPECT_NEAR(bc.min.x(), 90, 0.05);   // a polygon of the circle, within the chord
  // Every body's mesh is closed (the shared triangulation is complete on the twin).
  for (auto& body : fb.bodies) {
    Mesh m = body.mesh;
    MeshReport rep = normalise_mesh(m, 1e-6);
    EXPECT_EQ(rep.boundary_edges, 0u) << body.name;
    EXPECT_GT(rep.volume, 0) << body.name;
  }
}

TEST(DamagedStep, PenCutAtThirtyFiftySeventyAndEightyFivePercentExitsTwo) {
  // The pen cut at 30, 50 and 70% of its lines leaves references to instances it no longer defines; cut
  // at 85% (line 1294) it leaves none, but the cap's geometry (#920) without the product using it.
  const std::string full = read_file(kData + "/aplan-pen/asm_bourjault_ballpoint.stp");
  const std::size_t lines = std::count(full.begin(), full.end(), '\n');
  struct Case {
    int percent;
    const char* first_bad;
  };
  const Case cases[] = {
      {30, "instance #311 (ADVANCED_BREP_SHAPE_REPRESENTATION, line 369, in the shape of product \"head_001\") refers to #494"},
      {50, "instance #512 (ADVANCED_BREP_SHAPE_REPRESENTATION, line 601, in the shape of product \"cartridge_001\") refers to #695"},
      {70, "instance #914 (CONTEXT_DEPENDENT_SHAPE_REPRESENTATION, line 1062, in the shape of product \"button_001\") refers to #917"},
      {85, "shape #920 (ADVANCED_BREP_SHAPE_REPRESENTATION, line 1071) is geometry that no product uses"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.percent);
    std::size_t pos = 0;
    for (std::size_t k = 0; k < lines * c.percent / 100; ++k) pos = full.find('\n', pos) + 1;
    pos = full.find(";\n", pos - 2) + 2;   // at the end of the instance the cut falls in (the file still parses)
    TempDir t;
    t.write("pen/pen.stp", full.substr(0, pos) + "ENDSEC;\nEND-ISO-10303-21;\n");
    RunResult r = run_import(t.str() + "/pen", t.str() + "/out");
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_NE(r.err.find("pen/pen.stp: part \"pen\": damaged STEP file: " + std::string(c.first_bad)), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(t.path / "out"));
    // With settings.damaged_step "warn", what is left is imported and the warning names what was lost.
    t.write("pen/product.json", R"({"settings": {"damaged_step": "warn"}})");
    ImportResult kept;
    try {
      kept = import_dir(t.str() + "/pen");
    } catch (const InputError& e) {
      ADD_FAILURE() << e.what();
      continue;
    }
    std::string said;
    for (const auto& p : kept.assembly.parts)
      for (const auto& w : p.warnings) said += w + "\n";
    EXPECT_NE(said.find("damaged STEP file read as far as it goes"), std::string::npos) << said;
    if (c.percent == 85) {
      EXPECT_NE(said.find("the part of shape #920"), std::string::npos) << said;
    }
  }
}
