// Tests of core/: mesh measures, JSON round trips of the work files, the mesh store and atomic writes.
#include "core/error.h"
#include "core/io.h"

#include <gtest/gtest.h>
#include <filesystem>
#include <fstream>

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
  p.status = "infeasible";
  Step s;
  s.index = 1;
  s.moving = {"a"};
  s.base = {"b"};
  s.insert_direction = Vec3(0, 0, -1);
  p.steps.push_back(s);
  p.tree.parts = {"a", "b"};
  p.tree.step = 1;
  p.tree.children = {TreeNode{{"b"}, 0, {}, ""}, TreeNode{{"a"}, 0, {}, ""}};
  p.locked.push_back({{"c", "d"}, "held"});
  Plan q = plan_from_json(to_json(p), "plan.json");
  EXPECT_EQ(q.status, "infeasible");
  EXPECT_EQ(q.steps[0].insert_direction, Vec3(0, 0, -1));
  EXPECT_EQ(q.tree.children[1].parts[0], "a");
  EXPECT_EQ(q.locked[0].reason, "held");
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
