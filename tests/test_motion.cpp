// Tests of the path queries beyond one translation (issue 12; paper, 5 and 6): free blocks, pegs in blind
// holes, closed boxes, sealed cavities, turns that coarse samples miss, the preferred shapes and RRT-Connect.
#include "geom/cavity.h"
#include "motion/motion.h"
#include "tests/contacts_fixtures.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>

using namespace asmplan;
using namespace asmplan::test;

namespace {

Pose turn_z(double deg, Vec3 t = Vec3::Zero()) {
  Pose p;
  p.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, Vec3::UnitZ()));
  p.translation = t;
  return p;
}

bool is_identity(const Pose& p) { return p.translation.norm() < 1e-12 && std::fabs(p.rotation.w()) > 1 - 1e-12; }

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

// A cube inside a box of six wall parts: no path, proved at once (issue 24: the space the walls leave a
// ball deep in the cube is bounded; seal.cpp), no budget spent. Exact cube and a 20-gon drum (tessellated).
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
    EXPECT_NE(r.why.find("is sealed in the space left by the staying parts"), std::string::npos) << r.why;
    EXPECT_EQ(r.sealed, 6);
    EXPECT_GE(r.sealer, 0);
    EXPECT_LE(r.sealer, 5);
    // Every wall bounds the region: all six are named (the reason: "sealed in by the union of ..."), the
    // sealer first.
    std::vector<int> walls = r.sealers;
    ASSERT_FALSE(walls.empty());
    EXPECT_EQ(walls.front(), r.sealer);
    std::sort(walls.begin(), walls.end());
    EXPECT_EQ(walls, (std::vector<int>{0, 1, 2, 3, 4, 5}));
    EXPECT_EQ(r.states, 0);
    EXPECT_LT(r.seconds, 0.5 * budget);
    // Without one wall (part 5) the flood leaves through the opening: nothing is proved.
    PathResult open = scene.find_path({6}, {0, 1, 2, 3, 4}, budget);
    EXPECT_LT(open.sealed, 0) << open.why;
  }
}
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


namespace {

// The six slabs of closed_box() as one part of six closed shells, each slab grown by `grow` mm on every
// side (0.3: neighbours overlap by 0.6 mm), turned 30 degrees about a skew axis with the content.
std::vector<Mesh> six_shell_box(double grow, const Mesh& content, double shift_lid) {
  Rigid tf(Eigen::AngleAxisd(M_PI / 6, Vec3(1, 2, 2).normalized()));
  Mesh one;
  std::vector<Mesh> slabs = closed_box();
  for (std::size_t k = 0; k < slabs.size(); ++k) {
    Aabb b = bounds(slabs[k]);
    Vec3 lift = k == 1 ? Vec3(0, 0, shift_lid) : Vec3::Zero();
    Mesh s = transformed(box(b.min - Vec3::Constant(grow) + lift, b.max + Vec3::Constant(grow) + lift), tf);
    auto base = static_cast<std::uint32_t>(one.vertices.size());
    one.vertices.insert(one.vertices.end(), s.vertices.begin(), s.vertices.end());
    for (auto t : s.triangles) one.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  return {one, transformed(content, tf)};
}

}  // namespace

// Issue 24: a part shut in one part made of six closed shells (slabs touching, or overlapping by 0.6 mm),
// the product turned 30 degrees, exact cube and 20-gon drum: proved sealed at once. With the lid lifted
// 12 mm (a gap wider than the ball's reach R - 2 tol, at most 8 mm here) the flood leaves through the gap
// and nothing is proved.
TEST(Motion, PartInABoxOfSixShellsIsSealed) {
  const double tol = 0.05;
  for (double grow : {0.0, 0.3})
    for (int tess = 0; tess < 2; ++tess) {
      SCOPED_TRACE((tess ? "tessellated, grow " : "exact, grow ") + std::to_string(grow));
      Mesh content = tess ? transformed(cylinder(8, 20, 10, 26), Rigid(Eigen::Translation3d(25, 25, 0)))
                          : box({12, 12, 10}, {28, 28, 26});
      content = transformed(content, Rigid(Eigen::Translation3d(0, 0, grow)));   // on the grown floor
      std::vector<Mesh> m = six_shell_box(grow, content, 0);
      MotionScene scene(m, tol);
      PathResult r = scene.find_path({1}, {0}, 0.0);
      EXPECT_EQ(r.sealed, 1) << r.why;
      EXPECT_EQ(r.sealer, 0);
      EXPECT_EQ(r.sealers, std::vector<int>{0});   // one part of six shells: "sealed in box"
      EXPECT_NE(r.why.find("sealed"), std::string::npos);
      std::vector<Mesh> open = six_shell_box(grow, content, 12);
      MotionScene open_scene(open, tol);
      PathResult o = open_scene.find_path({1}, {0}, 0.0);
      EXPECT_LT(o.sealed, 0) << o.why;
      EXPECT_NE(o.why.find("proofs only"), std::string::npos) << o.why;
    }
}

// Issue 24: the geometry behind the planner's rotation candidates. A bar 10 x 60 x 20 (long along Y) turned
// by 17 degrees about Z under a lid of two blocks with a slot along X between them (faces along the axes):
// the turns about +Z that make the bar's side faces parallel to the slot's walls are 73 and 163 degrees
// (and none other in (0, 180]); about X only the bar's top and bottom line up, with the walls, at multiples
// of 90 degrees. Its centroid is its centre, its principal axes its edges (the long one first: the least
// moment).
TEST(Motion, TurnAnglesLineFacesUpAndPrincipalAxesAreTheEdges) {
  const double deg = M_PI / 180;
  Rigid skew(Eigen::Translation3d(4, -3, 15) * Eigen::AngleAxisd(17 * deg, Vec3::UnitZ()));
  std::vector<Mesh> m = {box({-50, 3, 25}, {50, 50, 31}), box({-50, -50, 25}, {50, -9, 31}),
                         transformed(box({-5, -30, -10}, {5, 30, 10}), skew)};
  MotionScene scene(m, 0.05);
  std::vector<double> a = scene.turn_angles({2}, {0, 1}, Vec3::UnitZ());
  ASSERT_EQ(a.size(), 2u);
  EXPECT_NEAR(a[0], 73 * deg, 1e-6);
  EXPECT_NEAR(a[1], 163 * deg, 1e-6);
  std::vector<double> x = scene.turn_angles({2}, {0, 1}, Vec3::UnitX());
  EXPECT_FALSE(x.empty());
  for (double t : x) EXPECT_NEAR(std::remainder(t, M_PI / 2), 0, 1e-6) << t / deg;
  Vec3 c;
  Mat3 axes;
  ASSERT_TRUE(scene.principal({2}, c, axes));
  EXPECT_LT((c - Vec3(4, -3, 15)).norm(), 1e-9);
  EXPECT_GT(std::fabs(axes.col(0).dot(skew.linear() * Vec3::UnitY())), 1 - 1e-9);   // the long axis
  EXPECT_GT(std::fabs(axes.col(2).dot(skew.linear() * Vec3::UnitX())), 1 - 1e-9);   // the thin one
}
