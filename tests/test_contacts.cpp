// Tests of the contacts stage (paper, 4.3): synthetic scenes whose contacts are derived by hand (boxes,
// tessellated cylinders and tubes, a wall of bricks), the FCL model helper against the near-pair pass,
// the stage's file contract and bad input, and the executable on a work directory.
#include "contacts/contacts.h"
#include "tests/contacts_fixtures.h"
#include "geom/fcl_models.h"
#include "geom/inside.h"
#include "geom/overlap.h"
#include "core/error.h"
#include "core/io.h"

#include <fcl/narrowphase/distance.h>
#include <gtest/gtest.h>
#include <thread>
#include <atomic>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace asmplan;

using namespace asmplan::test;

// Two stacked 2x2x1 boxes, the upper one at several gaps within tol (touching, a gap, a shallow overlap):
// one pair, one face patch, normal -Z (part 0 is the lower box and leaves the upper one downwards),
// area exactly 4, the four corners.
TEST(Contacts, StackedBoxesGiveOneFacePatch) {
  for (double gap : {0.0, 0.5 * kTol, -0.5 * kTol, 0.99 * kTol}) {
    SCOPED_TRACE("gap " + std::to_string(gap));
    std::vector<Mesh> m{box({0, 0, 0}, {2, 2, 1}), box({0, 0, 1 + gap}, {2, 2, 2 + gap})};
    ContactSet c = run(m, kTol);
    ASSERT_EQ(c.pairs.size(), 1u);
    EXPECT_TRUE(c.interferences.empty());
    const auto& p = c.pairs[0];
    EXPECT_EQ(p.a_name, "p0");
    EXPECT_EQ(p.b_name, "p1");
    ASSERT_EQ(p.patches.size(), 1u);
    const Patch& q = p.patches[0];
    EXPECT_EQ(q.type, "face");
    EXPECT_NEAR((q.normal - Vec3(0, 0, -1)).norm(), 0, 1e-12);
    EXPECT_NEAR(q.area, 4.0, 1e-9);
    ASSERT_EQ(q.points.size(), 4u);
    for (Vec3 corner : {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(2, 2, 0), Vec3(0, 2, 0)}) {
      bool found = false;
      for (const auto& v : q.points) found |= (v.head<2>() - corner.head<2>()).norm() < 1e-9;
      EXPECT_TRUE(found) << corner.transpose();
      for (const auto& v : q.points) EXPECT_NEAR(v.z(), 1 + gap / 2, kTol);
    }
  }
}

// A 2x2.5 box resting off-centre on a 4x4 one: the overlap is the rectangle [3,4]x[0,1.5] (area 1.5).
// A square of side 2 turned by 45 degrees about its centre (4,4) (a corner of the lower box): the overlap
// is the triangle (4,4), (4-sqrt2,4), (4,4-sqrt2), area 1.
TEST(Contacts, OffCentreBoxGivesTheOverlapPolygon) {
  {
    std::vector<Mesh> m{box({0, 0, 0}, {4, 4, 1}), box({3, -1, 1}, {5, 1.5, 2})};
    ContactSet c = run(m, kTol);
    ASSERT_EQ(c.pairs.size(), 1u);
    ASSERT_EQ(c.pairs[0].patches.size(), 1u);
    const Patch& q = c.pairs[0].patches[0];
    EXPECT_NEAR(q.area, 1.5, 1e-9);
    EXPECT_NEAR(q.normal.z(), -1, 1e-12);
    ASSERT_EQ(q.points.size(), 4u);
    for (Vec3 v : {Vec3(3, 0, 1), Vec3(4, 0, 1), Vec3(4, 1.5, 1), Vec3(3, 1.5, 1)}) EXPECT_TRUE(has_point(q, v)) << v.transpose();
  }
  {
    Rigid tf = Rigid::Identity();
    tf.translate(Vec3(4, 4, 0));
    tf.rotate(Eigen::AngleAxisd(M_PI / 4, Vec3::UnitZ()));
    std::vector<Mesh> m{box({0, 0, 0}, {4, 4, 1}), transformed(box({-1, -1, 1}, {1, 1, 2}), tf)};
    ContactSet c = run(m, kTol);
    ASSERT_EQ(c.pairs.size(), 1u);
    ASSERT_EQ(c.pairs[0].patches.size(), 1u);
    const Patch& q = c.pairs[0].patches[0];
    EXPECT_NEAR(q.area, 1.0, 1e-9);
    ASSERT_EQ(q.points.size(), 3u);
    double r2 = std::sqrt(2.0);
    for (Vec3 v : {Vec3(4, 4, 1), Vec3(4 - r2, 4, 1), Vec3(4, 4 - r2, 1)}) EXPECT_TRUE(has_point(q, v, 1e-9)) << v.transpose();
  }
}

// A 32-sided peg (circumradius 5) through a 32-sided tube of the same inner circumradius. Aligned, the
// facets coincide: face patches. Turned by half a facet, each peg edge pokes r(1 - cos(pi/32)) = 0.024 mm
// into a tube facet, within tol = 0.05: edge contacts. Either way: every normal is radial and points to
// the axis (part 0, the peg, leaves the tube's wall inwards), the normals go all round, no interference.
TEST(Contacts, TessellatedPegInHoleGivesRadialNormals) {
  const double tol = 0.05;
  for (double phase : {0.0, M_PI / 32}) {
    SCOPED_TRACE("tube phase " + std::to_string(phase));
    std::vector<Mesh> m{cylinder(5, 32, -2, 12), tube(5, 10, 32, 0, 10, phase)};
    ContactSet c = run(m, tol);
    EXPECT_TRUE(c.interferences.empty());
    ASSERT_EQ(c.pairs.size(), 1u);
    const auto& patches = c.pairs[0].patches;
    EXPECT_GE(patches.size(), 16u);
    Vec3 sum = Vec3::Zero();
    for (const auto& q : patches) {
      EXPECT_LT(std::fabs(q.normal.z()), 1e-9);
      Vec3 centre = Vec3::Zero();
      for (const auto& v : q.points) centre += v;
      centre /= static_cast<double>(q.points.size());
      Vec3 radial(centre.x(), centre.y(), 0);
      EXPECT_LT(q.normal.dot(radial.normalized()), -std::cos(6 * M_PI / 180)) << q.type;
      sum += q.normal;
      if (phase == 0) {
        EXPECT_EQ(q.type, "face");
      }
    }
    EXPECT_LT(sum.norm(), 0.5);  // normals all round the axis
  }
  // Different tessellations, as two CAD parts would have: a 32-gon peg in a 48-gon hole of the same
  // circumradius; the peg's edges poke at most 5 (1 - cos(pi/48)) = 0.0054 mm into the hole's facets.
  std::vector<Mesh> m{cylinder(5, 32, -2, 12), tube(5, 10, 48, 0, 10)};
  ContactSet c = run(m, tol);
  EXPECT_TRUE(c.interferences.empty());
  ASSERT_EQ(c.pairs.size(), 1u);
  EXPECT_GE(c.pairs[0].patches.size(), 16u);
  for (const auto& q : c.pairs[0].patches) {
    EXPECT_LT(std::fabs(q.normal.z()), 1e-9);
    Vec3 centre = Vec3::Zero();
    for (const auto& v : q.points) centre += v;
    centre /= static_cast<double>(q.points.size());
    EXPECT_LT(q.normal.dot(Vec3(centre.x(), centre.y(), 0).normalized()), -std::cos(6 * M_PI / 180)) << q.type;
  }
  // Facets narrower than tol (a 64-gon of circumradius 2 has facets 0.196 mm wide; tol 0.28 mm, the
  // importer's default for a 570 mm product): still one face patch per facet, all radial.
  {
    std::vector<Mesh> fine{cylinder(2, 64, 10, 30), tube(2, 5, 64, 0, 20)};
    ContactSet cf = run(fine, 0.28);
    EXPECT_TRUE(cf.interferences.empty());
    ASSERT_EQ(cf.pairs.size(), 1u);
    EXPECT_EQ(cf.pairs[0].patches.size(), 64u) << to_json(cf).dump(1);
    for (const auto& q : cf.pairs[0].patches) {
      EXPECT_EQ(q.type, "face");
      EXPECT_LT(std::fabs(q.normal.z()), 1e-9);
    }
  }
  // The same pair 10 tol too tight (the peg's circumradius 0.5 mm larger): an interference of ~0.5 mm.
  m[0] = cylinder(5.5, 32, -2, 12);
  c = run(m, tol);
  ASSERT_EQ(c.interferences.size(), 1u);
  EXPECT_GT(c.interferences[0].depth, 0.4);
  EXPECT_LT(c.interferences[0].depth, 0.6);
}

// Boxes overlapping by 10 tol, B smaller than A's top and centred, and B with the same footprint: one
// interference each, depth about 10 tol, at a point in the overlap slab; no contact pair (only crossing
// triangles, no facing surfaces within tol).
TEST(Contacts, OverlapDeeperThanTolIsAnInterference) {
  const double d = 10 * kTol;
  struct Case { const char* label; Mesh upper; };
  std::vector<Case> cases{{"centred", box({0.5, 0.5, 1 - d}, {1.5, 1.5, 2 - d})},
                          {"same footprint", box({0, 0, 1 - d}, {2, 2, 2 - d})}};
  for (auto& k : cases) {
    SCOPED_TRACE(k.label);
    std::vector<Mesh> m{box({0, 0, 0}, {2, 2, 1}), k.upper};
    ContactSet c = run(m, kTol);
    ASSERT_EQ(c.interferences.size(), 1u);
    const auto& x = c.interferences[0];
    EXPECT_EQ(x.a_name, "p0");
    EXPECT_EQ(x.b_name, "p1");
    EXPECT_NEAR(x.depth, d, 0.1 * d);
    EXPECT_GE(x.at.z(), 1 - d - 1e-9);
    EXPECT_LE(x.at.z(), 1 + 1e-9);
    EXPECT_GE(x.at.x(), -1e-9);
    EXPECT_LE(x.at.x(), 2 + 1e-9);
    for (const auto& p : c.pairs)
      for (const auto& q : p.patches) EXPECT_EQ(q.type, "face");
  }
  // A box wholly inside another: no triangles near, still an interference.
  std::vector<Mesh> m{box({0, 0, 0}, {4, 4, 4}), box({1, 1, 1}, {2, 2, 2})};
  ContactSet c = run(m, kTol);
  ASSERT_EQ(c.interferences.size(), 1u);
  EXPECT_NEAR(c.interferences[0].depth, 1.0, 1e-12);
  EXPECT_TRUE(c.pairs.empty());
}

// Boxes 2 tol apart, face to face, edge to edge and corner to corner: nothing.
TEST(Contacts, BoxesTwoTolApartDoNotTouch) {
  const double g = 2 * kTol;
  for (Vec3 off : {Vec3(0, 0, 1 + g), Vec3(1 + g, 0, 0), Vec3(1 + g, 1 + g, 0), Vec3(1 + g, 1 + g, 1 + g)}) {
    std::vector<Mesh> m{box({0, 0, 0}, {1, 1, 1}), box(off, off + Vec3(1, 1, 1))};
    ContactSet c = run(m, kTol);
    EXPECT_TRUE(c.pairs.empty()) << off.transpose();
    EXPECT_TRUE(c.interferences.empty());
  }
}

// A 2x2 wall of 2x1x1 bricks in the XZ plane: brick k = (column i, row j) at x in [2i, 2i+2],
// z in [j, j+1]. Face-sharing pairs: (0,1) side by side (normal -X, area 1), (2,3) likewise, (0,2)
// stacked (normal -Z, area 2), (1,3) likewise. The diagonal pairs (0,3) and (1,2) touch along an edge
// only: no face patch, one edge contact (the segment x = 2, z = 1, y in [0, 1]) whose normal bisects
// the two bricks' faces there.
TEST(Contacts, WallOfBricksGivesFacePatchesOnlyBetweenFaceSharingBricks) {
  std::vector<Mesh> m;
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) m.push_back(box({2.0 * i, 0, 1.0 * j}, {2.0 * i + 2, 1, 1.0 * j + 1}));
  ContactSet c = run(m, kTol);
  EXPECT_TRUE(c.interferences.empty());
  struct Expect { int a, b; Vec3 n; double area; };
  for (const Expect& e : {Expect{0, 1, {-1, 0, 0}, 1.0}, Expect{2, 3, {-1, 0, 0}, 1.0}, Expect{0, 2, {0, 0, -1}, 2.0},
                          Expect{1, 3, {0, 0, -1}, 2.0}}) {
    SCOPED_TRACE(std::to_string(e.a) + "-" + std::to_string(e.b));
    const ContactPair* p = find_pair(c, e.a, e.b);
    ASSERT_NE(p, nullptr);
    ASSERT_EQ(p->patches.size(), 1u);
    EXPECT_EQ(p->patches[0].type, "face");
    EXPECT_NEAR((p->patches[0].normal - e.n).norm(), 0, 1e-12);
    EXPECT_NEAR(p->patches[0].area, e.area, 1e-9);
  }
  struct Diag { int a, b; Vec3 n; };
  // Brick 0 leaves brick 3 towards (-1, 0, -1); brick 1 leaves brick 2 towards (+1, 0, -1).
  for (const Diag& d : {Diag{0, 3, Vec3(-1, 0, -1).normalized()}, Diag{1, 2, Vec3(1, 0, -1).normalized()}}) {
    SCOPED_TRACE(std::to_string(d.a) + "-" + std::to_string(d.b));
    const ContactPair* p = find_pair(c, d.a, d.b);
    ASSERT_NE(p, nullptr);   // a real contact (along the edge y in [0, 1]), but not a face patch
    ASSERT_EQ(p->patches.size(), 1u) << to_json(c).dump(1);
    const Patch& q = p->patches[0];
    EXPECT_EQ(q.type, "edge");
    EXPECT_NEAR((q.normal - d.n).norm(), 0, 1e-9);
    ASSERT_EQ(q.points.size(), 2u);
    EXPECT_NEAR(std::fabs(q.points[0].y() - q.points[1].y()), 1.0, 2 * kTol);
  }
}

// A 24-sided cylinder lying on a plate (axis along X, one edge down touching z = 0): an edge contact
// with the plate's normal (the cylinder, part 1, is b: part 0, the plate, leaves it downwards).
TEST(Contacts, CylinderOnPlateGivesAnEdgeContact) {
  Rigid tf = Rigid::Identity();
  tf.translate(Vec3(0, 0, 3));
  tf.rotate(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()));
  // Vertex angle phase pi puts an edge at local x = -3, which the rotation takes to z = 0.
  Mesh cyl = transformed(cylinder(3, 24, -4, 4, M_PI), tf);
  std::vector<Mesh> m{box({-5, -5, -1}, {5, 5, 0}), cyl};
  ContactSet c = run(m, kTol);
  EXPECT_TRUE(c.interferences.empty());
  ASSERT_EQ(c.pairs.size(), 1u);
  ASSERT_EQ(c.pairs[0].patches.size(), 1u) << to_json(c).dump(1);
  const Patch& q = c.pairs[0].patches[0];
  EXPECT_EQ(q.type, "edge");
  EXPECT_NEAR((q.normal - Vec3(0, 0, -1)).norm(), 0, 1e-9);
  ASSERT_EQ(q.points.size(), 2u);
  EXPECT_NEAR(std::fabs(q.points[0].x() - q.points[1].x()), 8, 1e-6);
  EXPECT_NEAR(q.points[0].y(), 0, 0.1 * kTol);  // within the touching band (0.01 tol high)
}

// The same cylinder sunk 0.5 tol into the plate (a shallow crossing, within tol): still one edge
// contact with the plate's normal, and no interference.
TEST(Contacts, CylinderSunkWithinTolStaysAnEdgeContact) {
  Rigid tf = Rigid::Identity();
  tf.translate(Vec3(0, 0, 3 - 0.5 * kTol));
  tf.rotate(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()));
  std::vector<Mesh> m{box({-5, -5, -1}, {5, 5, 0}), transformed(cylinder(3, 24, -4, 4, M_PI), tf)};
  ContactSet c = run(m, kTol);
  EXPECT_TRUE(c.interferences.empty());
  ASSERT_EQ(c.pairs.size(), 1u);
  ASSERT_EQ(c.pairs[0].patches.size(), 1u) << to_json(c).dump(1);
  EXPECT_EQ(c.pairs[0].patches[0].type, "edge");
  EXPECT_NEAR((c.pairs[0].patches[0].normal - Vec3(0, 0, -1)).norm(), 0, 1e-9);
}

// A tetrahedron standing on its apex on a plate: a point contact with the plate's normal.
TEST(Contacts, VertexOnFaceGivesAPointContact) {
  Mesh tet;
  tet.vertices = {{0, 0, 0}, {1, -1, 2}, {-1, -1, 2}, {0, 1.5, 2}};
  for (auto& v : tet.vertices) v += Vec3(0.7, -0.4, 0);  // apex inside one triangle of the plate's top
  tet.triangles = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  ASSERT_GT(signed_volume(tet), 0);
  std::vector<Mesh> m{box({-3, -3, -1}, {3, 3, 0}), tet};
  ContactSet c = run(m, kTol);
  ASSERT_EQ(c.pairs.size(), 1u);
  ASSERT_EQ(c.pairs[0].patches.size(), 1u);
  const Patch& q = c.pairs[0].patches[0];
  EXPECT_EQ(q.type, "point");
  EXPECT_NEAR((q.normal - Vec3(0, 0, -1)).norm(), 0, 1e-9);
  ASSERT_EQ(q.points.size(), 1u);
  EXPECT_NEAR((q.points[0] - Vec3(0.7, -0.4, 0)).norm(), 0, 0.1 * kTol);
}

// The near pairs agree with FCL's mesh distance on OBBRSS models (fcl_models.h): a pair is near exactly
// when fcl::distance <= tol. Scenes: a 3x3x2 stack of unit boxes with gaps of 0, 0.5 tol and 1.5 tol.
TEST(Contacts, NearPairsAgreeWithFclDistance) {
  std::vector<Mesh> m;
  const double gaps[3] = {0, 0.5 * kTol, 1.5 * kTol};
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) {
        Vec3 lo(i * 1.0 + gaps[i] * i, j * 1.0 + gaps[j] * j, k * 1.0);
        m.push_back(box(lo, lo + Vec3(1, 1, 1)));
      }
  auto models = build_fcl_models(m, 2);
  auto objs = make_fcl_objects(models);
  ContactSet c = run(m, kTol);
  std::set<std::pair<int, int>> found;
  for (const auto& p : c.pairs) found.insert({p.a, p.b});
  int checked = 0;
  for (std::size_t i = 0; i < m.size(); ++i)
    for (std::size_t j = i + 1; j < m.size(); ++j) {
      fcl::DistanceRequestd req;
      fcl::DistanceResultd res;
      fcl::distance(objs[i].get(), objs[j].get(), req, res);
      bool fcl_near = res.min_distance <= kTol;
      EXPECT_EQ(fcl_near, found.count({int(i), int(j)}) > 0) << i << "-" << j << " fcl " << res.min_distance;
      checked += fcl_near;
    }
  EXPECT_GT(checked, 20);
}

// Same input, same bytes, whatever the thread count.
TEST(Contacts, OutputIsDeterministic) {
  std::vector<Mesh> m{cylinder(5, 32, -2, 12), tube(5, 10, 32, 0, 10, M_PI / 32), box({-12, -12, -3}, {12, 12, -2})};
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 3; ++i) m.push_back(box({20.0 + 2 * i, 0, 1.0 * j}, {22.0 + 2 * i, 1, 1.0 * j + 1}));
  std::string one = to_json(run(m, 0.05, 1)).dump();
  std::string two = to_json(run(m, 0.05, 2)).dump();
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, to_json(run(m, 0.05, 2)).dump());
}

// ---------------------------------------------------------------- the stage on a work directory

namespace {
struct WorkDir {
  fs::path path;
  WorkDir() {
    char tmpl[] = "/tmp/asmplan-contacts-test-XXXXXX";
    path = ::mkdtemp(tmpl);
  }
  ~WorkDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  void write(const std::vector<Mesh>& meshes, double tol) {
    write_json_file((path / kAssemblyFile).string(), to_json(assembly_of(meshes, tol)));
    write_mesh_store((path / kMeshStoreFile).string(), meshes);
  }
  std::string contacts() const { return (path / kContactsFile).string(); }
};

int run_exe(const std::string& args) {
  std::string cmd = std::string(ASMPLAN_BIN) + "/asmplan-contacts " + args + " 2>/dev/null";
  int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
}  // namespace

TEST(ContactsStage, WritesContactsJsonThatReadsBack) {
  WorkDir w;
  std::vector<Mesh> m{box({0, 0, 0}, {2, 2, 1}), box({0, 0, 1}, {2, 2, 2}), box({5, 5, 5}, {6, 6, 6})};
  w.write(m, kTol);
  ContactStageOptions o;
  o.work_dir = w.path.string();
  o.verbosity = 0;
  ContactStageResult r = run_contacts_stage(o);
  ASSERT_TRUE(fs::exists(w.contacts()));
  json j = read_json_file(w.contacts());
  EXPECT_EQ(j["tolerance"], kTol);
  EXPECT_EQ(j["connections"], json::parse(R"([["p0","p1"]])"));
  Assembly a = assembly_from_json(read_json_file((w.path / kAssemblyFile).string()), "assembly.json");
  ContactSet back = contacts_from_json(j, w.contacts(), a);
  ASSERT_EQ(back.pairs.size(), 1u);
  EXPECT_NEAR(back.pairs[0].patches[0].area, 4.0, 1e-9);
  // The tolerance option overrides assembly.json: at 1e-6 the boxes still touch, a 2e-6 gap does not.
  o.tolerance = 1e-6;
  EXPECT_EQ(run_contacts_stage(o).contacts.pairs.size(), 1u);
}

TEST(ContactsStage, BadInputThrowsAndWritesNothing) {
  std::vector<Mesh> m{box({0, 0, 0}, {2, 2, 1}), box({0, 0, 1}, {2, 2, 2})};
  {
    WorkDir w;  // no assembly.json
    ContactStageOptions o;
    o.work_dir = w.path.string();
    o.verbosity = 0;
    EXPECT_THROW(run_contacts_stage(o), InputError);
    EXPECT_FALSE(fs::exists(w.contacts()));
  }
  {
    WorkDir w;  // mesh store of another product
    w.write(m, kTol);
    write_mesh_store((w.path / kMeshStoreFile).string(), {m[0]});
    ContactStageOptions o;
    o.work_dir = w.path.string();
    o.verbosity = 0;
    EXPECT_THROW(run_contacts_stage(o), InputError);
    EXPECT_FALSE(fs::exists(w.contacts()));
  }
  for (double bad : {0.0, -1.0, std::nan("")}) {
    WorkDir w;
    w.write(m, kTol);
    ContactStageOptions o;
    o.work_dir = w.path.string();
    o.verbosity = 0;
    o.tolerance = bad;
    EXPECT_THROW(run_contacts_stage(o), InputError) << bad;
    EXPECT_FALSE(fs::exists(w.contacts()));
  }
  {
    WorkDir w;  // interference under the error policy: a box buried in a block, which no insertion explains
    w.write({box({0, 0, 0}, {4, 4, 4}), box({1, 1, 1}, {2, 2, 2})}, kTol);
    ContactStageOptions o;
    o.work_dir = w.path.string();
    o.verbosity = 0;
    o.interference = "error";
    EXPECT_THROW(run_contacts_stage(o), InputError);
    EXPECT_FALSE(fs::exists(w.contacts()));
    o.interference = "warn";
    EXPECT_EQ(run_contacts_stage(o).contacts.interferences.size(), 1u);
    EXPECT_EQ(read_json_file(w.contacts())["interference_policy"], "warn");
  }
}

TEST(ContactsStage, ExecutableExitCodes) {
  ASSERT_TRUE(fs::exists(std::string(ASMPLAN_BIN) + "/asmplan-contacts")) << "build asmplan-contacts first";
  WorkDir w;   // a box buried in a block: an interference that no insertion explains
  w.write({box({0, 0, 0}, {4, 4, 4}), box({1, 1, 1}, {2, 2, 2})}, kTol);
  std::string dir = w.path.string();
  EXPECT_EQ(run_exe(dir + " -q"), 0);
  EXPECT_TRUE(fs::exists(w.contacts()));
  std::string first = read_file(w.contacts());
  EXPECT_EQ(run_exe(dir + " -q"), 0);
  EXPECT_EQ(read_file(w.contacts()), first);  // same input, same bytes
  EXPECT_EQ(run_exe(dir + " -q --interference error"), 2);
  EXPECT_FALSE(fs::exists(w.contacts()));
  EXPECT_EQ(run_exe(dir + " -q --tolerance -1"), 2);
  EXPECT_EQ(run_exe(dir + " -q --tolerance nan"), 2);
  EXPECT_EQ(run_exe(dir + " -q --tolerance abc"), 2);
  EXPECT_EQ(run_exe(dir + " -q --tolerance 0"), 2);
  EXPECT_EQ(run_exe(dir + " -q --interference maybe"), 64);
  EXPECT_EQ(run_exe("/nonexistent/work -q"), 2);
  EXPECT_EQ(run_exe(""), 64);
}

// The shared pen (tests/data/aplan-pen, a real STEP assembly: cap, head, cartridge, ink, body, button
// on the X axis), through both executables. Checked by hand against the geometry:
// - FCL's mesh distance between the 15 pairs: exactly five are 0 (head-cartridge, head-body,
//   cartridge-ink, body-button, body-cap); the other ten are at least 0.98 mm apart (head-cap 0.986,
//   head-ink 2.5, cartridge-body 2.99, cartridge-cap 5.99, body-ink 5.99, the button 71 mm and more
//   from all but the body), far above the importer's tolerance (5e-4 of the 233.6 mm diagonal =
//   0.117 mm). So the connection graph is those five pairs; the cap touches only the body (it slides
//   over the body's front, clear of the head), and the cartridge is held by the head, not the body.
// - Mating surfaces are tessellated cylinders: every patch normal is either axial or radial. Radial
//   normals point to the axis when part a is the inner one: the head's spigot in the cartridge's bore
//   and in the body's bore, the body in the cap; away from it when a is outer: the cartridge around
//   the ink, the body's rear bore around the button's spigot.
// - Shoulders: the cartridge's front end (x = 21.68) and the body's front end (x = 16.68) bear on the
//   head, the body's rear end (x = 186.68) on the button: one axial face patch each, normal -X (part a
//   leaves towards the pen's tip). The cap and the ink have no axial contact.
TEST(ContactsStage, PenFromStepThroughBothExecutables) {
  const std::string bin = ASMPLAN_BIN;
  ASSERT_TRUE(fs::exists(bin + "/asmplan-import")) << "build asmplan-import first";
  ASSERT_TRUE(fs::exists(bin + "/asmplan-contacts")) << "build asmplan-contacts first";
  WorkDir w;
  std::string dir = w.path.string();
  ASSERT_EQ(std::system((bin + "/asmplan-import " + std::string(ASMPLAN_TEST_DATA) + "/aplan-pen -o " + dir + " -q").c_str()), 0);
  ASSERT_EQ(run_exe(dir + " -q"), 0);
  json j = read_json_file(w.contacts());
  EXPECT_EQ(j["connections"], json::parse(R"([["body_001","button_001"],["body_001","cap_001"],["cartridge_001","ink_001"],)"
                                          R"(["head_001","body_001"],["head_001","cartridge_001"]])"));
  EXPECT_TRUE(j["interferences"].empty());
  struct Expect { const char* a; const char* b; int radial_sign; bool axial; double axial_x; };
  const Expect expect[] = {{"head_001", "cartridge_001", -1, true, 21.68}, {"head_001", "body_001", -1, true, 16.68},
                           {"cartridge_001", "ink_001", +1, false, 0}, {"body_001", "button_001", +1, true, 186.68},
                           {"body_001", "cap_001", -1, false, 0}};
  ASSERT_EQ(j["pairs"].size(), 5u);
  for (const auto& e : expect) {
    SCOPED_TRACE(std::string(e.a) + "-" + e.b);
    const json* pair = nullptr;
    for (const auto& p : j["pairs"])
      if (p["a"] == e.a && p["b"] == e.b) pair = &p;
    ASSERT_NE(pair, nullptr);
    int axial = 0, radial = 0;
    for (const auto& q : (*pair)["patches"]) {
      Vec3 n = vec3_from_json(q["normal"], "normal");
      Vec3 c = Vec3::Zero();
      for (const auto& v : q["points"]) c += vec3_from_json(v, "point");
      c /= static_cast<double>(q["points"].size());
      if (std::fabs(n.x()) > 0.999) {
        ++axial;
        EXPECT_NEAR(n.x(), -1, 1e-6);
        EXPECT_NEAR(c.x(), e.axial_x, 0.2);
        EXPECT_EQ(q["type"], "face");
        EXPECT_GT(q["area"].get<double>(), 100.0);
      } else {
        ++radial;
        EXPECT_LT(std::fabs(n.x()), 1e-6);
        Vec3 r(0, c.y(), c.z());
        EXPECT_GT(e.radial_sign * n.dot(r.normalized()), 0.99);
      }
    }
    EXPECT_EQ(axial, e.axial ? 1 : 0);
    EXPECT_GE(radial, 40);
  }
}

// Line to line: a pin of 87 facets in a hole of 44 (radius 9.5) crosses the hole's facets by up to their
// sagitta, 9.5 (1 - cos(pi / 44)) = 0.024 mm. That is contact for tol above it (0.05) and, through the
// chord-error allowance, below it (0.01); a pin 0.3 mm too large still interferes at both.
TEST(Contacts, LineToLinePinIsContactNotInterference) {
  for (double tol : {0.05, 0.01}) {
    ContactSet fit = run({tube(9.5, 20, 44, 0, 25), cylinder(9.5, 87, -1, 26, 0.01)}, tol);
    EXPECT_TRUE(fit.interferences.empty()) << tol << "\n" << to_json(fit).dump(1).substr(0, 400);
    ASSERT_EQ(fit.pairs.size(), 1u) << tol;
    EXPECT_FALSE(fit.pairs[0].patches.empty()) << tol;
    ContactSet press = run({tube(9.5, 20, 44, 0, 25), cylinder(9.8, 87, -1, 26, 0.01)}, tol);
    ASSERT_EQ(press.interferences.size(), 1u) << tol;
    EXPECT_GT(press.interferences[0].depth, 0.2) << tol;
  }
}

// ---------------------------------------------------------------- duplicates: solids that coincide

// Two solids occupying the same space (a CAD export's duplicate) interfere: their surfaces never cross
// deeper than tol, only containment (an interior point of one, more than 2 tol inside it, is more than tol
// inside the other's material) sees the overlap. Exact: a box and its copy; tessellated: a 48-gon cylinder
// and its copy, and a 48-gon copy of a 40-gon cylinder (same solid, other facets: the surfaces cross by
// the 40-gon's sagitta, 0.031 mm, under tol), both orders. A copy shifted by 0.3 mm is seen by the
// crossings already, and does not coincide (its box differs by more than 2 tol).
TEST(Duplicates, CoincidentSolidsInterfereAndAreFlagged) {
  const double tol = 0.05;
  struct Case { const char* label; Mesh a, b; bool coincident; };
  std::vector<Case> cases = {
      {"exact box", box({0, 0, 0}, {20, 10, 5}), box({0, 0, 0}, {20, 10, 5}), true},
      {"48-gon copy", cylinder(10, 48, 0, 20), cylinder(10, 48, 0, 20), true},
      {"48-gon copy of a 40-gon", cylinder(10, 40, 0, 20), cylinder(10, 48, 0, 20), true},
      {"40-gon copy of a 48-gon", cylinder(10, 48, 0, 20), cylinder(10, 40, 0, 20), true},
      {"box shifted 0.3", box({0, 0, 0}, {20, 10, 5}), box({0.3, 0, 0}, {20.3, 10, 5}), false},
      {"cylinder shifted 0.3", cylinder(10, 48, 0, 20), cylinder(10, 48, 0.3, 20.3), false}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    ContactSet cs = run({c.a, c.b}, tol);
    ASSERT_EQ(cs.interferences.size(), 1u) << to_json(cs).dump(1).substr(0, 600);
    const Interference& x = cs.interferences[0];
    EXPECT_EQ(x.a, 0);
    EXPECT_EQ(x.b, 1);
    EXPECT_GT(x.depth, tol);
    EXPECT_EQ(x.coincident, c.coincident);
    // The containment witness lies inside both solids (a crossing's point may lie on a surface).
    for (const Mesh* m : {&c.a, &c.b}) {
      if (!c.coincident) break;
      TriTree t = build_tri_tree(*m);
      EXPECT_TRUE(point_inside(*m, t, x.at));
    }
    // The crossing edges of an interfering pair are no contacts: face patches only.
    for (const auto& p : cs.pairs)
      for (const auto& q : p.patches) EXPECT_EQ(q.type, "face");
    // contacts.json keeps the flag.
    json j = to_json(cs);
    EXPECT_EQ(j["interferences"][0].value("coincident", false), c.coincident);
    EXPECT_EQ(contacts_from_json(j, "contacts.json", assembly_of({c.a, c.b}, tol)).interferences[0].coincident,
              c.coincident);
  }
}

// What containment must not call an interference: a pin line to line in a through bore (48-gon pin in a
// 40-gon bore: the pin's inside is in the bore's void, not its material), a cube in the sealed void of a
// box (inside the box's outer shell, even parity: not in its material; recorded as `sealed`, depth 0, no
// overlap: issue 22), a block on a plate sunk within tol, and side by side boxes. Also an open mesh: no probe
// points, never a containment witness.
TEST(Duplicates, ContainmentIsNotCalledOnFitsVoidsAndContacts) {
  const double tol = 0.05;
  struct Case { const char* label; Mesh a, b; };
  std::vector<Case> cases = {
      {"pin in bore", tube(5, 15, 40, 0, 20), cylinder(5, 48, 0, 20, 0.03)},
      {"cube in a void", with_void(box({0, 0, 0}, {50, 50, 50}), box({10, 10, 10}, {40, 40, 40})),
       box({10, 10, 10}, {30, 30, 30})},
      {"block on plate", box({-20, -20, -5}, {20, 20, 0}), box({-5, -5, -0.03}, {5, 5, 8})},
      {"side by side", box({0, 0, 0}, {10, 10, 10}), box({10, 0, 0}, {20, 10, 10})}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    ContactSet cs = run({c.a, c.b}, tol);
    if (std::string(c.label) == "cube in a void") {
      ASSERT_EQ(cs.interferences.size(), 1u);
      EXPECT_EQ(cs.interferences[0].sealed, 1);
      EXPECT_EQ(cs.interferences[0].depth, 0);
    } else {
      EXPECT_TRUE(cs.interferences.empty()) << to_json(cs).dump(1).substr(0, 600);
    }
    EXPECT_EQ(cs.pairs.size(), 1u);
    TriTree ta = build_tri_tree(c.a), tb = build_tri_tree(c.b);
    SolidProbe pa = solid_probe(c.a, ta, tol), pb = solid_probe(c.b, tb, tol);
    EXPECT_TRUE(pa.closed && pb.closed);
    EXPECT_FALSE(pa.points.empty());
    EXPECT_FALSE(pb.points.empty());
    EXPECT_FALSE(probe_in_material(pa, pb, c.b, tb, tol));
    EXPECT_FALSE(probe_in_material(pb, pa, c.a, ta, tol));
  }
  Mesh open = box({0, 0, 0}, {10, 10, 10});
  open.triangles.pop_back();
  TriTree to = build_tri_tree(open);
  SolidProbe po = solid_probe(open, to, tol);
  EXPECT_FALSE(po.closed);
  EXPECT_TRUE(po.points.empty());
  Mesh whole = box({0, 0, 0}, {10, 10, 10});
  TriTree tw = build_tri_tree(whole);
  EXPECT_FALSE(probe_in_material(solid_probe(whole, tw, tol), po, open, to, tol));
}

// The interference of a duplicate behaves as any other: the "error" policy stops the stage and writes
// nothing, "warn" writes it with the flag, the default joins; OverlapCache (the replay's test) agrees.
TEST(Duplicates, PoliciesAndTheReplayCacheSeeTheDuplicate) {
  const double tol = 0.05;
  std::vector<Mesh> m{box({0, 0, 0}, {20, 10, 5}), box({0, 0, 5}, {20, 10, 10}), box({0, 0, 5}, {20, 10, 10})};
  WorkDir w;
  w.write(m, tol);
  ContactStageOptions o;
  o.work_dir = w.path.string();
  o.verbosity = 0;
  o.interference = "error";
  EXPECT_THROW(run_contacts_stage(o), InputError);
  EXPECT_FALSE(fs::exists(w.contacts()));
  o.interference = "warn";
  ContactSet cs = run_contacts_stage(o).contacts;
  ASSERT_EQ(cs.interferences.size(), 1u);
  EXPECT_EQ(cs.interferences[0].a, 1);
  EXPECT_EQ(cs.interferences[0].b, 2);
  EXPECT_TRUE(read_json_file(w.contacts())["interferences"][0]["coincident"].get<bool>());
  OverlapCache cache(m, tol);
  Vec3 at;
  EXPECT_TRUE(cache.overlap(1, 2, at));
  EXPECT_TRUE(cache.overlap(2, 1, at));
  EXPECT_FALSE(cache.overlap(0, 1, at));
  EXPECT_FALSE(cache.overlap(0, 2, at));
  EXPECT_FALSE(cache.overlap(1, 1, at));
}

// A duplicate too thin for an interior probe (a 0.08 mm shim, tol 0.05: no point is 2 tol inside it) is
// seen by its coincident surfaces: all of its faces coincide with its copy's, facing the same way. A shim
// lying on another (opposite faces touching) and two shims side by side (coplanar, not overlapping) are
// contacts.
TEST(Duplicates, ThinDuplicateIsSeenByItsCoincidentSurfaces) {
  const double tol = 0.05;
  Mesh shim = box({0, 0, 0}, {30, 20, 0.08});
  ContactSet dup = run({shim, shim}, tol);
  ASSERT_EQ(dup.interferences.size(), 1u);
  EXPECT_TRUE(dup.interferences[0].coincident);
  TriTree t = build_tri_tree(shim);
  EXPECT_TRUE(solid_probe(shim, t, tol).points.empty());
  ContactSet on = run({shim, box({0, 0, 0.08}, {30, 20, 0.16})}, tol);
  EXPECT_TRUE(on.interferences.empty());
  ContactSet beside = run({shim, box({30, 0, 0}, {60, 20, 0.08})}, tol);
  EXPECT_TRUE(beside.interferences.empty());
  EXPECT_EQ(beside.pairs.size(), 1u);
}


// Modelled overlap is insertion (issue 22, docs/contacts-json.md "Insertions"): a pin sunk 1 mm into a block
// from above, exact (a square pin) and tessellated (8, 24 and 64 facets), upright and tilted by 30 degrees:
// the interference records the pin inserted along its axis, downwards into the block.
TEST(Insertions, PinSunkIntoABlockIsInsertedAlongItsAxis) {
  const double tol = 0.01;
  for (double tilt : {0.0, 30.0}) {
    for (int facets : {0, 8, 24, 64}) {
      SCOPED_TRACE("tilt " + std::to_string(tilt) + ", facets " + std::to_string(facets));
      Mesh pin = facets ? cylinder(1.0, facets, 4, 12) : box({-1, -1, 4}, {1, 1, 12});
      Rigid tf = Rigid::Identity();
      tf.linear() = Eigen::AngleAxisd(tilt * M_PI / 180, Vec3::UnitX()).toRotationMatrix();
      Vec3 axis = tf.linear() * Vec3::UnitZ();
      std::vector<Mesh> m{transformed(box({-8, -8, -20}, {8, 8, 5}), tf), transformed(pin, tf)};
      ContactSet c = run(m, tol);
      ASSERT_EQ(c.interferences.size(), 1u);
      const Interference& x = c.interferences[0];
      EXPECT_NEAR(x.depth, 1.0, 0.1);
      EXPECT_EQ(x.inserted, 1);   // the smaller part
      EXPECT_EQ(x.host(), 0);
      EXPECT_NEAR(x.direction.dot(-axis), 1.0, 1e-6) << x.direction.transpose();
    }
  }
}

// A pin pressed into a bore (radial interference 0.1 mm, through both ends): it goes in along the bore's
// axis, either way; exact square pin in a square hole, and tessellated pins of 24 and 48 facets in bores of 32.
TEST(Insertions, PinPressedIntoABoreIsInsertedAlongTheBore) {
  const double tol = 0.01;
  for (int facets : {0, 24, 48}) {
    SCOPED_TRACE("facets " + std::to_string(facets));
    // facets 0: a square pin (half side 1) in a square hole (half side 0.9), flat faces only.
    std::vector<Mesh> m = facets ? std::vector<Mesh>{tube(0.9, 5, 32, 0, 5), cylinder(1.0, facets, -2, 7)}
                                 : std::vector<Mesh>{tube(0.9 * M_SQRT2, 5, 4, 0, 5, M_PI / 4),
                                                     cylinder(M_SQRT2, 4, -2, 7, M_PI / 4)};
    ContactSet c = run(m, tol);
    ASSERT_EQ(c.interferences.size(), 1u);
    const Interference& x = c.interferences[0];
    EXPECT_EQ(x.inserted, 1);
    EXPECT_NEAR(std::fabs(x.direction.z()), 1.0, 1e-6) << x.direction.transpose();   // along the bore, either way
  }
}

// Overlaps that no straight insertion explains: a box buried in a block, a box in the closed void of a
// hollow block overlapping its floor by 1 mm (it cannot leave the void), two coincident solids. None
// records an insertion (they are joined, warned about or refused as the policy says).
TEST(Insertions, BuriedTrappedAndCoincidentOverlapsAreNotInsertions) {
  const double tol = 0.01;
  Mesh hollow = with_void(box({0, 0, 0}, {20, 20, 20}), box({5, 5, 5}, {15, 15, 15}));
  std::vector<std::vector<Mesh>> cases{{box({0, 0, 0}, {10, 10, 10}), box({2, 2, 2}, {4, 4, 4})},
                                       {hollow, box({8, 8, 4}, {12, 12, 8})},
                                       {box({0, 0, 0}, {3, 3, 3}), box({0, 0, 0}, {3, 3, 3})}};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    SCOPED_TRACE("case " + std::to_string(k));
    ContactSet c = run(cases[k], tol);
    ASSERT_EQ(c.interferences.size(), 1u);
    EXPECT_EQ(c.interferences[0].inserted, -1);
  }
}

namespace {
// A box [lo, hi] as six faces, each with its own four vertices (not welded: a shell whose faces are not
// sewn), leaving out the faces in `skip` (0..5: -X, +X, -Y, +Y, -Z, +Z).
Mesh unsewn_box(Vec3 lo, Vec3 hi, std::vector<int> skip = {}) {
  Mesh whole = box(lo, hi), m;
  for (std::size_t t = 0; t < whole.triangles.size(); ++t) {
    Vec3 p[3];
    for (int k = 0; k < 3; ++k) p[k] = whole.vertices[whole.triangles[t][k]];
    Vec3 n = (p[1] - p[0]).cross(p[2] - p[0]).normalized();
    int face = 0;
    for (int k = 0; k < 3; ++k)
      if (std::fabs(n[k]) > 0.5) face = 2 * k + (n[k] > 0);
    if (std::find(skip.begin(), skip.end(), face) != skip.end()) continue;
    auto base = static_cast<std::uint32_t>(m.vertices.size());
    for (int k = 0; k < 3; ++k) m.vertices.push_back(p[k]);
    m.triangles.push_back({base, base + 1, base + 2});
  }
  return m;
}
}  // namespace

// Surfaces contain nothing (issue 21): a peg standing on a base under a cover of five faces (open at the
// bottom), and a small box inside a block whose top face is missing, do not interfere; the same block
// with its faces unsewn (duplicate vertices, exact positions) is closed, so the box inside it does. A peg
// poking 2 mm through the cover's top crosses its triangles: an interference, and no insertion (a surface
// explains no overlap).
TEST(Surfaces, OpenShellsContainNothing) {
  const double tol = 0.01;
  Mesh base = box({-20, -20, -5}, {20, 20, 0}), peg = box({-2, -2, 0}, {2, 2, 8});
  Mesh cover = unsewn_box({-10, -10, 0}, {10, 10, 12}, {4});   // no bottom face
  ASSERT_FALSE(closed_mesh(cover));
  ContactSet c = run({base, peg, cover}, tol);
  for (const auto& x : c.interferences) ADD_FAILURE() << x.a_name << " and " << x.b_name << " interfere by " << x.depth;
  EXPECT_NE(find_pair(c, 0, 1), nullptr);   // the peg stands on the base
  EXPECT_NE(find_pair(c, 0, 2), nullptr);   // so does the cover's rim (edge contacts)

  Mesh small = box({4, 4, 4}, {6, 6, 6});
  EXPECT_TRUE(run({unsewn_box({0, 0, 0}, {10, 10, 10}, {5}), small}, tol).interferences.empty());
  Mesh sewn = unsewn_box({0, 0, 0}, {10, 10, 10});
  ASSERT_TRUE(closed_mesh(sewn));
  ContactSet inside = run({sewn, small}, tol);
  ASSERT_EQ(inside.interferences.size(), 1u);
  EXPECT_EQ(inside.interferences[0].inserted, -1);

  Mesh tall = box({-2, -2, 0}, {2, 2, 14});   // through the cover's top (z = 12) by 2 mm
  ContactSet through = run({base, tall, cover}, tol);
  ASSERT_EQ(through.interferences.size(), 1u);
  EXPECT_EQ(through.interferences[0].b, 2);
  EXPECT_GT(through.interferences[0].depth, tol);
  EXPECT_EQ(through.interferences[0].inserted, -1);
}

// contacts.json keeps an insertion (the inserted part's name and the direction), reads older files without
// one, and names the key of a bad one.
TEST(Insertions, ContactsJsonRoundTripAndOldFiles) {
  std::vector<Mesh> m{box({-8, -8, -20}, {8, 8, 5}), box({-1, -1, 4}, {1, 1, 12})};
  ContactSet c = run(m, 0.01);
  ASSERT_EQ(c.interferences.size(), 1u);
  Assembly a = assembly_of(m, 0.01);
  json j = to_json(c);
  EXPECT_EQ(j["interferences"][0]["inserted"], "p1");
  ContactSet back = contacts_from_json(j, "contacts.json", a);
  ASSERT_EQ(back.interferences.size(), 1u);
  EXPECT_EQ(back.interferences[0].inserted, 1);
  EXPECT_NEAR((back.interferences[0].direction - Vec3(0, 0, -1)).norm(), 0, 1e-9);
  json old = j;
  old["interferences"][0].erase("inserted");
  old["interferences"][0].erase("direction");
  EXPECT_EQ(contacts_from_json(old, "contacts.json", a).interferences[0].inserted, -1);
  json bad = j;
  bad["interferences"][0]["inserted"] = "p7";
  try {
    contacts_from_json(bad, "contacts.json", a);
    ADD_FAILURE() << "an unknown inserted part was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("$.interferences[0].inserted"), std::string::npos) << e.what();
  }
  bad = j;
  bad["interferences"][0]["direction"] = json::array({0, 0, 0});
  EXPECT_THROW(contacts_from_json(bad, "contacts.json", a), InputError);
}

// A part in a closed void of another, not overlapping it (issue 22: KiCad's solids with voids hold an LED die
// or a relay's works): recorded as `sealed` (depth 0, the inner part named), touching the void's walls or
// floating 1 mm from them; a box beside a hollow block, or inside a block with no void, is not sealed.
// Exact boxes and a tessellated cylinder of 24 facets in the void.
TEST(Insertions, APartInAClosedVoidIsSealed22) {
  const double tol = 0.01;
  Mesh hollow = with_void(box({0, 0, 0}, {20, 20, 20}), box({5, 5, 5}, {15, 15, 15}));
  for (const Mesh& inner : {box({5, 5, 5}, {15, 15, 15}), box({6, 6, 6}, {14, 14, 14}), cylinder(3, 24, 6, 14)}) {
    Mesh in = inner;
    if (in.vertices.front().x() < 4) for (auto& v : in.vertices) v += Vec3(10, 10, 0);   // the cylinder: into the void
    ContactSet c = run({hollow, in}, tol);
    ASSERT_EQ(c.interferences.size(), 1u);
    const Interference& x = c.interferences[0];
    EXPECT_EQ(x.sealed, 1);
    EXPECT_EQ(x.outer(), 0);
    EXPECT_EQ(x.depth, 0);
    EXPECT_EQ(x.inserted, -1);
    ContactSet back = contacts_from_json(to_json(c), "contacts.json", assembly_of({hollow, in}, tol));
    ASSERT_EQ(back.interferences.size(), 1u);
    EXPECT_EQ(back.interferences[0].sealed, 1);
  }
  EXPECT_TRUE(run({hollow, box({25, 0, 0}, {30, 5, 5})}, tol).interferences.empty());
}

// Line-to-line allowance (chord errors) only for facets of arcs that fit the part: a pin 0.66 mm into the
// front face of a moulded body, a 40 mm flat triangle that meets a narrow chamfer (22 degrees) over its short
// 4.4 mm edge, is an interference (before issue 22 that triangle counted as a facet of 40 mm with 1.9 mm of
// chord error, and the pin touched).
TEST(Insertions, AShallowChamferIsNoCurveForTheChordAllowance22) {
  const double tol = 0.02;
  const std::vector<Vec3> ring = {{0, 0, 0}, {40, 0, 0}, {40.5, 0.2, 0}, {40.5, 10, 0}, {0, 10, 0}};   // CCW from +Z
  Mesh body;
  for (double z : {0.0, 4.4})
    for (const auto& p : ring) body.vertices.push_back(p + Vec3(0, 0, z));
  const std::uint32_t n = 5;
  for (std::uint32_t k = 0; k < n; ++k) {   // sides, outward
    std::uint32_t b0 = k, b1 = (k + 1) % n, t0 = k + n, t1 = (k + 1) % n + n;
    body.triangles.push_back({b0, b1, t1});
    body.triangles.push_back({b0, t1, t0});
  }
  for (std::uint32_t k = 1; k + 1 < n; ++k) {   // caps
    body.triangles.push_back({0, k + 1, k});
    body.triangles.push_back({n, n + k, n + k + 1});
  }
  Mesh pin = box({38, -2, 1}, {39.4, 0.66, 2});
  ContactSet c = run({body, pin}, tol);
  ASSERT_EQ(c.interferences.size(), 1u);
  EXPECT_NEAR(c.interferences[0].depth, 0.66, 0.05);
}

// A pin whose tessellation lost a face far from the block it is sunk into (its tip, 5 mm below): a solid
// where it meets the block, so inserted along the axis, exact and with 24 facets; a shell that is open
// where it overlaps the block is not.
TEST(Insertions, APinWithAHoleAwayFromItsHostIsInserted22) {
  const double tol = 0.01;
  for (int facets : {0, 24}) {
    SCOPED_TRACE(facets);
    Mesh pin = facets ? cylinder(0.35, facets, -5, 1.1) : box({-0.35, -0.35, -5}, {0.35, 0.35, 1.1});
    std::vector<std::array<std::uint32_t, 3>> kept;   // drop the bottom cap (its triangles at z -5)
    for (const auto& t : pin.triangles)
      if (!(pin.vertices[t[0]].z() < -4.9 && pin.vertices[t[1]].z() < -4.9 && pin.vertices[t[2]].z() < -4.9)) kept.push_back(t);
    ASSERT_LT(kept.size(), pin.triangles.size());
    pin.triangles = kept;
    ContactSet c = run({box({-10, -10, 0.1}, {10, 10, 20}), pin}, tol);
    ASSERT_EQ(c.interferences.size(), 1u);
    EXPECT_EQ(c.interferences[0].inserted, 1);
    EXPECT_NEAR(c.interferences[0].direction.z(), 1.0, 1e-9) << c.interferences[0].direction.transpose();
    // Open at the top instead (inside the block): nothing explains the overlap.
    Mesh top = facets ? cylinder(0.35, facets, -5, 1.1) : box({-0.35, -0.35, -5}, {0.35, 0.35, 1.1});
    kept.clear();
    for (const auto& t : top.triangles)
      if (!(top.vertices[t[0]].z() > 1 && top.vertices[t[1]].z() > 1 && top.vertices[t[2]].z() > 1)) kept.push_back(t);
    top.triangles = kept;
    ContactSet d = run({box({-10, -10, 0.1}, {10, 10, 20}), top}, tol);
    ASSERT_EQ(d.interferences.size(), 1u);
    EXPECT_EQ(d.interferences[0].inserted, -1);
  }
}
