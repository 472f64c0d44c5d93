// Tests of the contacts stage (paper, 4.3): synthetic scenes whose contacts are derived by hand (boxes,
// tessellated cylinders and tubes, a wall of bricks), the FCL model helper against the near-pair pass,
// the stage's file contract and bad input, and the executable on a work directory.
#include "contacts/cavity.h"
#include "contacts/contacts.h"
#include "contacts/fcl_models.h"
#include "contacts/motion.h"
#include "contacts/near_sweep.h"
#include "contacts/overlap.h"
#include "contacts/sweep.h"
#include "contacts/tri_tree.h"
#include "core/error.h"
#include "core/io.h"

#include <fcl/narrowphase/distance.h>
#include <gtest/gtest.h>
#include <thread>
#include <atomic>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace asmplan;

namespace {

// Axis-aligned box [lo, hi], 12 outward triangles.
Mesh box(Vec3 lo, Vec3 hi) {
  Mesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

Mesh transformed(Mesh m, const Rigid& tf) {
  for (auto& v : m.vertices) v = tf * v;
  return m;
}

// Closed prism over a regular n-gon of circumradius r (vertices at angles phase + 2 pi k / n), z in [z0, z1].
Mesh cylinder(double r, int n, double z0, double z1, double phase = 0) {
  Mesh m;
  for (int k = 0; k < n; ++k) {
    double a = phase + 2 * M_PI * k / n;
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z0);
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z1);
  }
  std::uint32_t c0 = 2 * n, c1 = 2 * n + 1;
  m.vertices.emplace_back(0, 0, z0);
  m.vertices.emplace_back(0, 0, z1);
  for (int k = 0; k < n; ++k) {
    std::uint32_t a0 = 2 * k, a1 = 2 * k + 1, b0 = 2 * ((k + 1) % n), b1 = b0 + 1;
    m.triangles.push_back({a0, b0, b1});
    m.triangles.push_back({a0, b1, a1});
    m.triangles.push_back({c0, b0, a0});
    m.triangles.push_back({c1, a1, b1});
  }
  return m;
}

// Closed tube: inner n-gon of circumradius ri, outer of ro, z in [z0, z1].
Mesh tube(double ri, double ro, int n, double z0, double z1, double phase = 0) {
  Mesh m;
  for (int k = 0; k < n; ++k) {
    double a = phase + 2 * M_PI * k / n, c = std::cos(a), s = std::sin(a);
    m.vertices.emplace_back(ri * c, ri * s, z0);  // 4k
    m.vertices.emplace_back(ri * c, ri * s, z1);  // 4k+1
    m.vertices.emplace_back(ro * c, ro * s, z0);  // 4k+2
    m.vertices.emplace_back(ro * c, ro * s, z1);  // 4k+3
  }
  for (int k = 0; k < n; ++k) {
    std::uint32_t i0 = 4 * k, i1 = i0 + 1, o0 = i0 + 2, o1 = i0 + 3;
    std::uint32_t j0 = 4 * ((k + 1) % n), j1 = j0 + 1, p0 = j0 + 2, p1 = j0 + 3;
    m.triangles.push_back({o0, p0, p1});  // outer wall, normal outward
    m.triangles.push_back({o0, p1, o1});
    m.triangles.push_back({i0, i1, j1});  // inner wall, normal towards the axis
    m.triangles.push_back({i0, j1, j0});
    m.triangles.push_back({i0, j0, p0});  // bottom, normal -z
    m.triangles.push_back({i0, p0, o0});
    m.triangles.push_back({i1, o1, p1});  // top, normal +z
    m.triangles.push_back({i1, p1, j1});
  }
  return m;
}

Assembly assembly_of(const std::vector<Mesh>& meshes, double tol) {
  Assembly a;
  a.name = "test";
  a.tolerance = tol;
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    Part p;
    p.id = static_cast<int>(k);
    p.name = "p" + std::to_string(k);
    p.triangles = meshes[k].triangles.size();
    p.vertices = meshes[k].vertices.size();
    p.box = bounds(meshes[k]);
    p.volume = signed_volume(meshes[k]);
    a.parts.push_back(p);
  }
  return a;
}

ContactSet run(const std::vector<Mesh>& meshes, double tol, int threads = 2) {
  ContactSettings s;
  s.tolerance = tol;
  s.threads = threads;
  return find_contacts(assembly_of(meshes, tol), meshes, s);
}

const ContactPair* find_pair(const ContactSet& c, int a, int b) {
  for (const auto& p : c.pairs)
    if (p.a == a && p.b == b) return &p;
  return nullptr;
}

bool has_point(const Patch& p, const Vec3& q, double eps = 1e-9) {
  for (const auto& v : p.points)
    if ((v - q).norm() < eps) return true;
  return false;
}

constexpr double kTol = 1e-3;

}  // namespace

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
    WorkDir w;  // interference under the error policy
    w.write({box({0, 0, 0}, {2, 2, 1}), box({0.5, 0.5, 0.9}, {1.5, 1.5, 2})}, kTol);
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
  WorkDir w;
  w.write({box({0, 0, 0}, {2, 2, 1}), box({0.5, 0.5, 0.9}, {1.5, 1.5, 2})}, kTol);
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

// ================================================================== the weak rule's short sweep
// near_blocked confirms an edge or point contact along d only where moving along d really drives one part
// into the other (deeper than tol within the reach): exact boxes meeting along an edge, and tessellated
// cylinders lying on a plate (24, 44 and 87 facets; touching and sunk 0.5 tol), each against hand-derived
// answers; and the cache answers (i, j, d) and (j, i, -d) alike.
TEST(NearSweep, ConfirmsEdgeContactsOnlyWhereTheyBlock) {
  struct Case {
    std::string label;
    std::vector<Mesh> m;   // part 1 moves against part 0
    std::vector<std::pair<Vec3, bool>> dirs;
  };
  std::vector<Case> cases;
  // Part 1 = [0,1]^3 below-left of part 0 = [1,2]x[0,1]x[1,2]: they share only the edge x = 1, z = 1.
  cases.push_back({"boxes along an edge",
                   {box({1, 0, 1}, {2, 1, 2}), box({0, 0, 0}, {1, 1, 1})},
                   {{Vec3(1, 0, 1), true}, {Vec3(1, 0, 0.2), true}, {Vec3::UnitX(), false}, {Vec3::UnitZ(), false},
                    {Vec3(1, 0, -1), false}, {Vec3(-1, 0, 1), false}, {-Vec3::UnitZ(), false}, {Vec3::UnitY(), false}}});
  for (int n : {24, 44, 87})
    for (double sink : {0.0, 0.5}) {
      Rigid tf = Rigid::Identity();
      tf.translate(Vec3(0, 0, 3 - sink * kTol));
      tf.rotate(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()));
      // The cylinder's axis along X, a facet edge (or, for odd n, a vertex) lowest; the plate below.
      Mesh cyl = transformed(cylinder(3, n, -4, 4, M_PI), tf);
      cases.push_back({"cylinder of " + std::to_string(n) + " facets sunk " + std::to_string(sink) + " tol",
                       {box({-5, -5, -1}, {5, 5, 0}), cyl},
                       {{-Vec3::UnitZ(), true}, {Vec3(1, 0, -0.3), true}, {Vec3(0, 1, -1), true}, {Vec3::UnitZ(), false},
                        {Vec3::UnitX(), false}, {Vec3::UnitY(), false}, {Vec3(1, 1, 0.5), false}}});
    }
  for (const auto& c : cases) {
    TriTree t0 = build_tri_tree(c.m[0]), t1 = build_tri_tree(c.m[1]);
    NearSweep near(c.m, kTol);
    EXPECT_DOUBLE_EQ(near.reach(), kNearReachTol * kTol);
    for (const auto& [d, blocked] : c.dirs) {
      std::string what = c.label + " along (" + std::to_string(d.x()) + ", " + std::to_string(d.y()) + ", " +
                         std::to_string(d.z()) + ")";
      EXPECT_EQ(near_blocked(c.m[1], t1, c.m[0], t0, d, kTol, kNearReachTol * kTol), blocked) << what;
      EXPECT_EQ(near_blocked(c.m[0], t0, c.m[1], t1, -d, kTol, kNearReachTol * kTol), blocked) << what << " (reversed)";
      EXPECT_EQ(near.blocked(1, 0, d), blocked) << what;
      EXPECT_EQ(near.blocked(0, 1, -d), blocked) << what << " (cached)";
    }
  }
  // Local to the weak contacts found by the contacts stage: the same answers.
  for (const auto& c : cases) {
    ContactSet cs = run(c.m, kTol);
    bool weak = false;
    for (const auto& pr : cs.pairs)
      for (const auto& p : pr.patches) weak = weak || p.type != "face";
    // The boxes and the 24-gon touch along a line; the 44- and 87-gon facets next to the lowest vertex
    // lie within the angle tolerance of the plate (4.1 and 2.1 degrees), so they give narrow face patches.
    bool line = c.label.find("boxes") != std::string::npos || c.label.find(" 24 ") != std::string::npos;
    EXPECT_EQ(weak, line) << c.label;
    NearSweep near(c.m, kTol, &cs);
    for (const auto& [d, blocked] : c.dirs) EXPECT_EQ(near.blocked(1, 0, d), blocked) << c.label << " (local)";
    // Set up ahead on another thread (warm) while this one asks: the same answers.
    NearSweep ahead(c.m, kTol, &cs);
    std::atomic<bool> stop{false};
    std::thread worker([&] { ahead.warm(Vec3::UnitZ(), stop); });
    for (const auto& [d, blocked] : c.dirs) EXPECT_EQ(ahead.blocked(1, 0, d), blocked) << c.label << " (warmed)";
    worker.join();
    for (const auto& [d, blocked] : c.dirs) EXPECT_EQ(ahead.blocked(0, 1, -d), blocked) << c.label << " (warmed, cached)";
  }
  EXPECT_THROW(near_blocked(cases[0].m[0], build_tri_tree(cases[0].m[0]), cases[0].m[1], build_tri_tree(cases[0].m[1]),
                            Vec3::UnitX(), kTol, 0.5 * kTol),
               std::invalid_argument);
}

// Line to line on a tessellated pin: a pin of 87 facets in a hole of 44 (radius 9.5, overlapping by up to
// the hole's sagitta, 0.024 mm) is confirmed blocked radially and free along its axis, for tol above and
// below the sagitta.
TEST(NearSweep, LineToLinePinIsFreeAlongItsAxisOnly) {
  for (double tol : {0.05, 0.01}) {
    std::vector<Mesh> m{tube(9.5, 20, 44, 0, 25), cylinder(9.5, 87, 0, 25, 0.01)};
    NearSweep near(m, tol);
    EXPECT_FALSE(near.blocked(1, 0, Vec3::UnitZ())) << tol;
    EXPECT_FALSE(near.blocked(1, 0, -Vec3::UnitZ())) << tol;
    for (double a : {0.0, 0.3, 1.0, 2.0, 4.0}) EXPECT_TRUE(near.blocked(1, 0, Vec3(std::cos(a), std::sin(a), 0))) << tol << " " << a;
    EXPECT_TRUE(near.blocked(1, 0, Vec3(1, 0, 1))) << tol;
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

// A part thinner than the tolerance (a 0.02 mm speck some models carry, here a 24-gon pin of 0.01 mm
// radius, exact box and fan-tessellated cylinder alike) is never swept through a wall: the sliver width
// scales down to a twentieth of the mover's own projected extent. Along the wall it is free.
TEST(SweepThinParts, SpeckBelowAPlateHitsItGoingUp) {
  const double tol = 0.045;
  Mesh plate = box({-5, -5, 0.1}, {5, 5, 2});
  Mesh speck_box = box({-0.01, -0.01, -0.01}, {0.01, 0.01, 0.01});
  Mesh speck_pin = cylinder(0.01, 24, -0.01, 0.01);
  for (const Mesh* s : {&speck_box, &speck_pin}) {
    EXPECT_TRUE(sweep_translation(*s, plate, Vec3::UnitZ(), tol).hit);
    EXPECT_FALSE(sweep_translation(*s, plate, -Vec3::UnitZ(), tol).hit);
    EXPECT_FALSE(sweep_translation(*s, plate, Vec3::UnitX(), tol).hit);
  }
  // A normal part in the same place behaves as before.
  Mesh block = box({-1, -1, -1}, {1, 1, 0.1});
  EXPECT_TRUE(sweep_translation(block, plate, Vec3::UnitZ(), tol).hit);
  EXPECT_FALSE(sweep_translation(block, plate, Vec3::UnitX(), tol).hit);
}

// The extended sweep's criterion (contacts/sweep.h): a line-to-line pin (87 facets in a 44-facet hole,
// crossing it by 0.024 mm) leaves along its axis at tol 0.05 and 0.01 and hits radially; a dowel sealed
// inside a block (a 2 mm deep interference at each end) hits it both ways along its axis; a box resting on
// another hits it going down only.
TEST(Sweep, OnlyTheMoversFrontCollides) {
  for (double tol : {0.05, 0.01}) {
    Mesh hole = tube(9.5, 20, 44, 0, 25), pin = cylinder(9.5, 87, -1, 26, 0.01);
    EXPECT_FALSE(sweep_translation(pin, hole, Vec3::UnitZ(), tol).hit) << tol;
    EXPECT_FALSE(sweep_translation(pin, hole, -Vec3::UnitZ(), tol).hit) << tol;
    // Not tested: the block moving along the axis past a pin that sticks out of it at both ends, with tol
    // below the sagitta, hits (its front lies inside the pin's facets): the criterion is not symmetric
    // for overlaps deeper than tol (docs/blocking-rule.md, "What is still weak").
    EXPECT_TRUE(sweep_translation(pin, hole, Vec3::UnitX(), tol).hit) << tol;
    EXPECT_TRUE(sweep_translation(pin, hole, Vec3(0.05, 0, 1), tol).hit) << tol;
    Mesh block = box({-10, -10, 0}, {10, 10, 10}), dowel = cylinder(2, 16, 2, 8);
    EXPECT_TRUE(sweep_translation(dowel, block, Vec3::UnitZ(), tol).hit) << tol;
    EXPECT_TRUE(sweep_translation(dowel, block, -Vec3::UnitZ(), tol).hit) << tol;
    EXPECT_TRUE(sweep_translation(dowel, block, Vec3::UnitX(), tol).hit) << tol;
    Mesh top = box({-5, -5, 10}, {5, 5, 15});
    EXPECT_TRUE(sweep_translation(top, block, -Vec3::UnitZ(), tol).hit) << tol;
    EXPECT_FALSE(sweep_translation(top, block, Vec3::UnitZ(), tol).hit) << tol;
    EXPECT_FALSE(sweep_translation(top, block, Vec3::UnitX(), tol).hit) << tol;
  }
}

// ------------------------------------------------------------------ motions beyond translations (issue 12)

namespace {

Pose turn_z(double deg, Vec3 t = Vec3::Zero()) {
  Pose p;
  p.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, Vec3::UnitZ()));
  p.translation = t;
  return p;
}

bool is_identity(const Pose& p) { return p.translation.norm() < 1e-12 && std::fabs(p.rotation.w()) > 1 - 1e-12; }

// A hollow box [0, 50]^3 around the void [10, 40]^3, as six wall slabs (parts 0..5).
std::vector<Mesh> closed_box() {
  return {box({0, 0, 0}, {50, 50, 10}),  box({0, 0, 40}, {50, 50, 50}), box({0, 0, 10}, {10, 50, 40}),
          box({40, 0, 10}, {50, 50, 40}), box({10, 0, 10}, {40, 10, 40}), box({10, 40, 10}, {40, 50, 40})};
}

}  // namespace

// A block resting on a plate (exact) or a 24-gon puck on a 48-gon disc (tessellated) leaves by one straight
// translation: the shape "translation", two poses in insertion order, the last the identity, the first
// above the plate (the preferred order tries +Z first); the reversed path collides with nothing either.
TEST(Motion, FreeBlockLeavesStraight) {
  const double tol = 0.05;
  struct Case { const char* label; std::vector<Mesh> m; };
  std::vector<Case> cases = {{"exact", {box({-20, -20, -5}, {20, 20, 0}), box({-5, -5, 0}, {5, 5, 8})}},
                             {"tessellated", {cylinder(20, 48, -5, 0), cylinder(5, 24, 0, 8, 0.1)}}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    MotionScene scene(c.m, tol);
    PathResult r = scene.find_path({1}, {0}, 1.0);
    ASSERT_TRUE(r.found) << r.why;
    EXPECT_EQ(r.shape, "translation");
    ASSERT_EQ(r.path.size(), 2u);
    EXPECT_TRUE(is_identity(r.path.back()));
    EXPECT_GT(r.path.front().translation.z(), 0.5);   // up, until its bounding sphere clears the plate's box
    EXPECT_NEAR(r.path.front().translation.head<2>().norm(), 0, 1e-9);
    EXPECT_EQ(motion_shape(r.path), "translation");
    EXPECT_TRUE(scene.path_collisions({1}, {0}, r.path).empty());
    // Into the plate: the pair is named.
    EXPECT_EQ(scene.path_collisions({1}, {0}, {Pose{}, turn_z(0, {0, 0, -1})}), (std::vector<std::pair<int, int>>{{1, 0}}));
  }
}

// A peg in a blind hole (floor + tube): the only exit is along its axis. Exact: the hole's own 24-gon;
// tessellated: a 40-gon peg in a 56-gon hole out of phase (crossing by 0.008 mm < tol, line to line).
TEST(Motion, PegInBlindHoleFindsTheAxialExit) {
  const double tol = 0.05;
  struct Case { const char* label; Mesh peg, hole; };
  std::vector<Case> cases = {{"exact", cylinder(5, 24, 0, 30), tube(5, 15, 24, 0, 20)},
                             {"tessellated", cylinder(5, 40, 0, 30, 0.03), tube(5, 15, 56, 0, 20)}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    std::vector<Mesh> m = {box({-15, -15, -5}, {15, 15, 0}), c.hole, c.peg};
    MotionScene scene(m, tol);
    PathResult r = scene.find_path({2}, {0, 1}, 2.0);
    ASSERT_TRUE(r.found) << r.why;
    EXPECT_EQ(r.shape, "translation");
    ASSERT_EQ(r.path.size(), 2u);
    Vec3 out = r.path.front().translation;
    EXPECT_GT(out.z(), 20.0);
    EXPECT_LT(out.head<2>().norm(), 1e-9);
    // Sideways and slanted exits hit the hole.
    for (Vec3 d : {Vec3(1, 0, 0), Vec3(0, -1, 0), Vec3(0.2, 0, 1).normalized()}) {
      auto hits = scene.path_collisions({2}, {0, 1}, {Pose{}, turn_z(0, 40 * d)});
      EXPECT_EQ(hits, (std::vector<std::pair<int, int>>{{2, 1}})) << d.transpose();
    }
    // A turn about a horizontal axis hits it too.
    Pose tilt;
    tilt.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Vec3::UnitX()));
    EXPECT_FALSE(scene.path_collisions({2}, {0, 1}, {Pose{}, tilt}).empty());
  }
}

// A cube inside a closed hollow box: no path; the query spends its budget and says so. Exact cube and a
// 20-gon drum (tessellated).
TEST(Motion, PartInAClosedBoxHasNoPath) {
  const double tol = 0.05, budget = 0.5;
  for (int tess = 0; tess < 2; ++tess) {
    SCOPED_TRACE(tess ? "tessellated" : "exact");
    std::vector<Mesh> m = closed_box();
    m.push_back(tess ? transformed(cylinder(8, 20, 10, 26), Rigid(Eigen::Translation3d(25, 25, 0)))
                     : box({12, 12, 10}, {28, 28, 26}));
    MotionScene scene(m, tol);
    PathResult r = scene.find_path({6}, {0, 1, 2, 3, 4, 5}, budget);
    EXPECT_FALSE(r.found);
    EXPECT_NE(r.why.find("budget of 0.5 s spent"), std::string::npos) << r.why;
    EXPECT_GT(r.states, 0);
    EXPECT_LT(r.seconds, budget + 1.5);   // the budget bounds the query (generously: a shared machine)
  }
}

namespace {
// One part of two shells: `outer` and `inner` turned inside out (a void), vertices of both.
Mesh with_void(const Mesh& outer, const Mesh& inner) {
  Mesh m = outer;
  auto base = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), inner.vertices.begin(), inner.vertices.end());
  for (auto t : inner.triangles) m.triangles.push_back({t[0] + base, t[2] + base, t[1] + base});
  return m;
}
}  // namespace

// A part in the closed void of one other part is sealed in it: the path query proves "no path" at once
// (no budget spent) and names the pair, both ways round. Exact: a cube touching three walls of a cubic
// void; tessellated: a 28-gon drum in a 40-gon void of a 48-gon drum, line to line with its wall and sunk
// 0.2 mm into its floor.
TEST(Cavity, PartInTheClosedVoidOfAnotherIsSealed) {
  struct Case { const char* label; double tol; Mesh holder, content; };
  std::vector<Case> cases = {
      {"exact", 0.05, with_void(box({0, 0, 0}, {50, 50, 50}), box({10, 10, 10}, {40, 40, 40})),
       box({10, 10, 10}, {30, 30, 30})},
      {"tessellated", 0.3, with_void(cylinder(25, 48, 0, 50), cylinder(15, 40, 10, 40, 0.02)),
       cylinder(15, 28, 9.8, 25, 0.05)}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    Shells h = closed_shells(c.holder), in = closed_shells(c.content);
    EXPECT_EQ(h.closed.size(), 2u);
    EXPECT_TRUE(h.all_closed && in.all_closed);
    EXPECT_TRUE(sealed_in(in, h, c.tol));
    EXPECT_FALSE(sealed_in(h, in, c.tol));
    std::vector<Mesh> m = {c.holder, c.content};
    MotionScene scene(m, c.tol);
    for (int mover = 0; mover < 2; ++mover) {
      PathResult r = scene.find_path({mover}, {1 - mover}, 5.0);
      EXPECT_FALSE(r.found);
      EXPECT_EQ(r.sealed, 1);
      EXPECT_EQ(r.sealer, 0);
      EXPECT_EQ(r.why.rfind("no path: ", 0), 0u) << r.why;
      EXPECT_EQ(r.states, 0);
      EXPECT_LT(r.seconds, 2.0);
    }
  }
}

// What is not sealed: a pin flush in a through bore (line to line, both ends at the tube's faces: its
// vertices lie on the tube's surface, its inside is outside the tube's material), a block resting on a
// plate (sunk 0.2 mm), a part in a void whose holder has an open shell (not proved: no closed shell around
// it but the holder's outside, which it is not in), a cube sealed by six wall parts (no one part seals it).
TEST(Cavity, OpenBoresPlatesAndSeveralWallsAreNotSealed) {
  const double tol = 0.3;
  for (int n : {24, 56}) {
    SCOPED_TRACE(n);
    Mesh bore = tube(5, 15, n, 0, 20), pin = cylinder(5, n == 24 ? 24 : 40, 0, 20, 0.03);
    Shells t = closed_shells(bore);
    EXPECT_TRUE(t.all_closed);
    EXPECT_FALSE(sealed_in(closed_shells(pin), t, tol));
  }
  Mesh plate = box({-20, -20, -5}, {20, 20, 0}), block = box({-5, -5, -0.2}, {5, 5, 8});
  EXPECT_FALSE(sealed_in(closed_shells(block), closed_shells(plate), tol));
  Mesh open = with_void(box({0, 0, 0}, {50, 50, 50}), box({10, 10, 10}, {40, 40, 40}));
  open.triangles.pop_back();   // a hole in the void's shell: the outer shell alone is closed
  Shells o = closed_shells(open);
  EXPECT_FALSE(o.all_closed);
  ASSERT_EQ(o.closed.size(), 1u);
  Mesh inside = box({10, 10, 10}, {30, 30, 30}), cube = box({12, 12, 10}, {28, 28, 26});
  EXPECT_TRUE(sealed_in(closed_shells(inside), o, 0.05));   // still inside the outer shell
  for (const Mesh& w : closed_box()) EXPECT_FALSE(sealed_in(closed_shells(cube), closed_shells(w), 0.05));
}

// A needle turning 90 degrees about Z sweeps through a thin fin at 45.5 degrees: poses 1 degree apart
// (0.7 mm at the fin's radius) all miss it, the path check (no point moving more than tol/2 between
// samples) does not. Exact: a box needle and a box fin; tessellated: a 12-gon needle and a 16-gon pin.
TEST(Motion, RotationHitsWhatCoarseSamplesMiss) {
  const double tol = 0.05;
  const double fin_deg = 45.5;
  Rigid at_fin = Rigid(Eigen::AngleAxisd(fin_deg * M_PI / 180, Vec3::UnitZ()));
  for (int tess = 0; tess < 2; ++tess) {
    SCOPED_TRACE(tess ? "tessellated" : "exact");
    Mesh needle = tess ? transformed(cylinder(0.1, 12, 0, 50), Rigid(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY())))
                       : box({0, -0.1, -0.1}, {50, 0.1, 0.1});
    Mesh fin = tess ? transformed(cylinder(0.1, 16, -1, 1), at_fin * Eigen::Translation3d(42, 0, 0))
                    : transformed(box({40, -0.1, -1}, {45, 0.1, 1}), at_fin);
    std::vector<Mesh> m = {fin, needle};
    MotionScene scene(m, tol);
    for (int deg = 0; deg <= 90; ++deg)
      ASSERT_TRUE(scene.path_collisions({1}, {0}, {turn_z(deg)}).empty()) << deg;
    EXPECT_EQ(scene.path_collisions({1}, {0}, {turn_z(90), Pose{}}), (std::vector<std::pair<int, int>>{{1, 0}}));
    EXPECT_EQ(scene.path_collisions({1}, {0}, {Pose{}, turn_z(45), turn_z(46)}), (std::vector<std::pair<int, int>>{{1, 0}}));
    // Turning the other way, or lifted clear of the fin, is free.
    EXPECT_TRUE(scene.path_collisions({1}, {0}, {Pose{}, turn_z(-90)}).empty());
    EXPECT_TRUE(scene.path_collisions({1}, {0}, {turn_z(0, {0, 0, 2}), turn_z(90, {0, 0, 2})}).empty());
  }
}

// The preferred shapes: a slider in an L-shaped channel leaves by two legs (+X 40 mm, then +Y), a bar under a
// slotted lid by a quarter turn about Z then +Z; both exactly in contact with their channel.
TEST(Motion, PreferredShapesTwoLegsAndATurn) {
  const double tol = 0.05;
  {
    // Channel z 0..10 between a floor and a lid: leg A x -30..30, |y| <= 5; leg B x 10..30, y 5..40 (open).
    std::vector<Mesh> m = {box({-40, -20, -10}, {40, 40, 0}), box({-40, -20, 10}, {40, 40, 16}),
                           box({-40, -20, 0}, {-30, 40, 10}), box({-30, -20, 0}, {30, -5, 10}),
                           box({30, -20, 0}, {40, 40, 10}),   box({-30, 5, 0}, {10, 40, 10}),
                           box({-30, -5, 0}, {-10, 5, 10})};
    MotionScene scene(m, tol);
    PathResult r = scene.find_path({6}, {0, 1, 2, 3, 4, 5}, 2.0);
    ASSERT_TRUE(r.found) << r.why;
    EXPECT_EQ(r.shape, "two legs");
    ASSERT_EQ(r.path.size(), 3u);
    EXPECT_NEAR(r.path[1].translation.x(), 40, tol);
    EXPECT_GT(r.path[0].translation.y(), 45);
    EXPECT_EQ(motion_shape(r.path), "path");
    EXPECT_NEAR(path_length(r.path), r.path[1].translation.x() + r.path[0].translation.y(), 1e-9);
  }
  {
    // Cavity 70 x 70 x 20 under a lid with a slot 62 x 12 along X; bar 10 x 60 x 20 along Y.
    std::vector<Mesh> m = {box({-45, -45, -10}, {45, 45, 0}), box({-45, -45, 0}, {-35, 45, 20}),
                           box({35, -45, 0}, {45, 45, 20}),   box({-35, -45, 0}, {35, -35, 20}),
                           box({-35, 35, 0}, {35, 45, 20}),   box({-45, -45, 20}, {-31, 45, 26}),
                           box({31, -45, 20}, {45, 45, 26}),  box({-31, -45, 20}, {31, -6, 26}),
                           box({-31, 6, 20}, {31, 45, 26}),   box({-5, -30, 0}, {5, 30, 20})};
    MotionScene scene(m, tol);
    PathResult r = scene.find_path({9}, {0, 1, 2, 3, 4, 5, 6, 7, 8}, 2.0);
    ASSERT_TRUE(r.found) << r.why;
    EXPECT_EQ(r.shape, "rotation");
    EXPECT_EQ(motion_shape(r.path), "rotation");
    EXPECT_NEAR(path_turn(r.path), M_PI / 2, 1e-9);
    EXPECT_GT(r.path.front().translation.z(), 26);
    EXPECT_TRUE(is_identity(r.path.back()));
  }
}

// Legs along the channel's own directions: the L-shaped channel turned 30 degrees about Z (2 mm clear of
// the slider), whose legs no axis follows; the legs come from the faces next to the slider (floor x wall).
// And a Z-shaped corridor (three legs: no preferred shape) that RRT-Connect solves, shortened, every waypoint
// unturned where it can be; the answer checks clean.
TEST(Motion, ChannelLegsAndAGeneralPath) {
  const double tol = 0.05;
  {
    Rigid R(Eigen::AngleAxisd(M_PI / 6, Vec3::UnitZ()));
    std::vector<Mesh> m = {box({-40, -20, -10}, {40, 40, 0}), box({-40, -20, 10}, {40, 40, 16}),
                           box({-40, -20, 0}, {-30, 40, 10}), box({-30, -20, 0}, {30, -7, 10}),
                           box({30, -20, 0}, {40, 40, 10}),   box({-30, 7, 0}, {16, 40, 10}),
                           box({-28, -5, 0}, {-18, 5, 8})};
    for (auto& x : m) x = transformed(x, R);
    MotionScene scene(m, tol);
    PathResult r = scene.find_path({6}, {0, 1, 2, 3, 4, 5}, 2.0);
    ASSERT_TRUE(r.found) << r.why;
    EXPECT_EQ(r.shape, "two legs");
    ASSERT_EQ(r.path.size(), 3u);
    Vec3 leg1 = (r.path[1].translation - r.path[2].translation).normalized();   // removal: along the channel
    EXPECT_GT(leg1.dot(R * Vec3::UnitX()), 0.999);
    EXPECT_TRUE(scene.path_collisions({6}, {0, 1, 2, 3, 4, 5}, r.path).empty());
  }
  {
    std::vector<Mesh> m = {box({-40, -40, -10}, {40, 40, 0}), box({-40, -40, 10}, {40, 40, 16}),
                           box({-40, -40, 0}, {-30, 40, 10}), box({-30, -40, 0}, {40, -30, 10}),
                           box({10, -30, 0}, {40, 10, 10}),   box({-30, -10, 0}, {-10, 40, 10}),
                           box({-10, 30, 0}, {40, 40, 10}),   box({-28, -25, 0}, {-18, -15, 8})};
    MotionScene scene(m, tol);
    PathResult r = scene.find_path({7}, {0, 1, 2, 3, 4, 5, 6}, 5.0);
    ASSERT_TRUE(r.found) << r.why;
    EXPECT_EQ(r.shape, "path");
    EXPECT_GT(r.states, 0);
    EXPECT_GE(r.path.size(), 4u);   // three legs at least
    EXPECT_TRUE(is_identity(r.path.back()));
    EXPECT_TRUE(scene.path_collisions({7}, {0, 1, 2, 3, 4, 5, 6}, r.path).empty());
    // Out of the corridor: past x = 40, or its bounding sphere clear of the product's box.
    EXPECT_GT(r.path.front().translation.norm(), 40);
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
// box (inside the box's outer shell, even parity: not in its material), a block on a plate sunk within
// tol, and side by side boxes. Also an open mesh: no probe points, never a containment witness.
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
    EXPECT_TRUE(cs.interferences.empty()) << to_json(cs).dump(1).substr(0, 600);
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
