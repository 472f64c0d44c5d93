// Tests of core/: mesh measures, JSON round trips of the work files, the mesh store, atomic writes and the
// progress ticker.
#include "core/error.h"
#include "core/io.h"
#include "core/progress.h"

#include <gtest/gtest.h>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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
