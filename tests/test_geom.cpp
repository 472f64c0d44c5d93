// Tests of the geometry kernel (paper, 4.3 and 5): the weak rule's short sweep (near_blocked, NearSweep),
// the extended translational sweep on thin parts and line-to-line fits, and the closed shells of cavities.
#include "geom/cavity.h"
#include "geom/inside.h"
#include "geom/near_sweep.h"
#include "geom/replay.h"
#include "geom/replay_chord.h"
#include "geom/sweep.h"
#include "geom/tri_tree.h"
#include "tests/contacts_fixtures.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace asmplan;
using namespace asmplan::test;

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

// The extended sweep's criterion (geom/sweep.h): a line-to-line pin (87 facets in a 44-facet hole,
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


// ================================================================== open surfaces and the replay (issue 21)
namespace {
// A cover modelled as a surface: the five faces of the box [-10, 10]^2 x [0, 20] without its bottom, single
// sided, normals out (or in, `inverted`), each face split into `n` x `n` quads (a tessellated sheet).
Mesh open_cover(int n, bool inverted) {
  Mesh m;
  auto face = [&](Vec3 o, Vec3 u, Vec3 v) {   // the quad o + [0,1] u + [0,1] v, normal u x v
    std::uint32_t base = static_cast<std::uint32_t>(m.vertices.size());
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.vertices.push_back(o + (double(i) / n) * u + (double(j) / n) * v);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        std::uint32_t a = base + j * (n + 1) + i, b = a + 1, c = a + (n + 1), d = c + 1;
        if (inverted) {
          m.triangles.push_back({a, c, b});
          m.triangles.push_back({b, c, d});
        } else {
          m.triangles.push_back({a, b, d});
          m.triangles.push_back({a, d, c});
        }
      }
  };
  face({-10, -10, 20}, {20, 0, 0}, {0, 20, 0});    // top, +Z
  face({-10, -10, 0}, {0, 20, 0}, {0, 0, 20});     // -X wall
  face({10, -10, 0}, {0, 0, 20}, {0, 20, 0});      // +X wall
  face({-10, -10, 0}, {0, 0, 20}, {20, 0, 0});     // -Y wall
  face({-10, 10, 0}, {20, 0, 0}, {0, 0, 20});      // +Y wall
  return m;
}
Mesh inverted(Mesh m) {
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}
}  // namespace

// Which meshes may a rule rely on the sides of: closed and outward only (exact and tessellated).
TEST(Inside, ClosedAndOutwardOnlyForSolids) {
  EXPECT_TRUE(closed_and_outward(box({0, 0, 0}, {1, 2, 3})));
  EXPECT_TRUE(closed_and_outward(cylinder(9.5, 87, 0, 25)));
  EXPECT_TRUE(closed_and_outward(tube(9.5, 20, 44, 0, 25)));
  EXPECT_FALSE(closed_and_outward(inverted(box({0, 0, 0}, {1, 2, 3}))));
  EXPECT_FALSE(closed_and_outward(open_cover(1, false)));
  EXPECT_FALSE(closed_and_outward(open_cover(4, true)));
  Mesh one_face_missing = box({0, 0, 0}, {1, 1, 1});
  one_face_missing.triangles.resize(10);
  EXPECT_FALSE(closed_and_outward(one_face_missing));
}

// The search's sweep on a surface (geom/sweep.h): a cover over a peg, moved sideways, hits the peg with its
// far wall, whose face points away from the motion: on a surface every face blocks. From above it is free.
TEST(Sweep, ASurfaceBlocksFromEitherSide) {
  const double tol = 0.05;
  for (int n : {1, 3})
    for (bool inv : {false, true}) {
      Mesh base = box({-30, -30, -5}, {30, 30, 0}), peg = box({-2, -2, 0}, {2, 2, 15});
      std::vector<Mesh> m{base, peg, open_cover(n, inv)};
      SweepIndex index(m, tol);
      auto along = [&](const Vec3& d) { return index.hits(2, d); };
      EXPECT_EQ(along(Vec3::UnitZ()), std::vector<int>{}) << n << inv;
      for (const Vec3& d : {Vec3(Vec3::UnitX()), Vec3(-Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(0.6, 0.8, 0)}) {
        auto h = along(d);
        EXPECT_TRUE(std::find(h.begin(), h.end(), 1) != h.end()) << n << inv << " " << d.transpose();
      }
      EXPECT_TRUE(sweep_translation(m[2], peg, Vec3::UnitX(), tol).hit) << n << inv;
      EXPECT_FALSE(sweep_translation(m[2], peg, Vec3::UnitZ(), tol).hit) << n << inv;
    }
}

// The replay (geom/replay.h), exact and tessellated: a line-to-line pin (87 facets in a 44-facet hole)
// goes in along its axis and not radially; a box resting on a plate slides along it and cannot go down
// through it; a surface cover (either orientation) goes over a peg from above, not sideways; a block that
// passes over a small cube swallows it (its surfaces cross the cube's on the way).
TEST(Replay, TranslationsExactAndTessellated) {
  for (double tol : {0.05, 0.03}) {
    std::vector<Mesh> pin{tube(9.5, 20, 44, 0, 25), cylinder(9.5, 87, 0, 25, 0.01)};
    Replayer r(pin, tol);
    EXPECT_FALSE(r.translation({1}, {0}, -Vec3::UnitZ()).hit) << tol;
    EXPECT_FALSE(r.translation({1}, {0}, Vec3::UnitZ()).hit) << tol;
    EXPECT_TRUE(r.translation({1}, {0}, Vec3::UnitX()).hit) << tol;
    EXPECT_TRUE(r.removal(1, 0, Vec3(0.05, 0, 1).normalized()).hit) << tol;

    std::vector<Mesh> plate{box({-10, -10, -2}, {10, 10, 0}), box({-1, -1, 0}, {1, 1, 2})};
    Replayer p(plate, tol);
    EXPECT_FALSE(p.translation({1}, {0}, Vec3::UnitX()).hit) << tol;    // slides in along the plate
    EXPECT_FALSE(p.translation({1}, {0}, -Vec3::UnitZ()).hit) << tol;   // lowered onto it
    EXPECT_TRUE(p.translation({1}, {0}, Vec3::UnitZ()).hit) << tol;     // up through it

    for (int n : {1, 4})
      for (bool inv : {false, true}) {
        std::vector<Mesh> m{box({-30, -30, -5}, {30, 30, 0}), box({-2, -2, 0}, {2, 2, 15}), open_cover(n, inv)};
        Replayer c(m, tol);
        EXPECT_FALSE(c.translation({2}, {0, 1}, -Vec3::UnitZ()).hit) << tol << n << inv;
        ReplayHit h = c.translation({2}, {1}, Vec3::UnitX());
        EXPECT_TRUE(h.hit) << tol << n << inv;
        EXPECT_EQ(h.staying, 1);
        EXPECT_TRUE(c.translation({1}, {2}, Vec3::UnitX()).hit) << tol << n << inv;   // the peg through the cover
      }

    std::vector<Mesh> swallow{box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}), box({-20, -5, -5}, {-10, 5, 5})};
    Replayer s(swallow, tol);
    EXPECT_TRUE(s.translation({1}, {0}, -Vec3::UnitX()).hit) << tol;
  }
}

// The chord errors of the replay (replay_chord.h): a 44-facet hole of radius 9.5 has sagitta
// 9.5 (1 - cos(pi / 44)) = 0.0242 mm per wall facet and its centre side towards the axis, whichever way the
// faces point; an 87-facet pin 0.0062 mm, also towards its axis; flat faces none.
TEST(Replay, ChordErrorsAndTheirSide) {
  for (bool inv : {false, true}) {
    Mesh hole = tube(9.5, 20, 44, 0, 25), pin = cylinder(9.5, 87, 0, 25), flat = box({0, 0, 0}, {1, 2, 3});
    if (inv) { hole = inverted(hole); pin = inverted(pin); }
    for (const auto& [m, r, sag] : {std::make_tuple(&hole, 9.5, 9.5 * (1 - std::cos(M_PI / 44))),
                                    std::make_tuple(&pin, 9.5, 9.5 * (1 - std::cos(M_PI / 87)))}) {
      ChordErrors c = chord_errors_with_sides(*m);
      int walls = 0, rims = 0;
      for (std::size_t t = 0; t < m->triangles.size(); ++t) {
        Vec3 n = face_normal(*m, t), mid = (m->vertices[m->triangles[t][0]] + m->vertices[m->triangles[t][1]] +
                                            m->vertices[m->triangles[t][2]]) / 3;
        Vec3 radial(mid.x(), mid.y(), 0);
        if (std::fabs(n.z()) > 0.5 || radial.norm() > r + 1) {   // end faces and the tube's outer wall
          if (std::fabs(n.z()) > 0.5) {
            EXPECT_EQ(c.facet[t].error, 0) << inv << " " << t;
            // The hole's flat rims reach past the true circle by its chord error; the pin's end faces do not.
            float rim = std::max({c.facet[t].rim[0], c.facet[t].rim[1], c.facet[t].rim[2]});
            if (rim > 0.5 * sag && rim < sag + 1e-6) ++rims;
            if (m == &pin) EXPECT_EQ(rim, 0) << inv << " " << t;
          }
          continue;
        }
        ++walls;
        EXPECT_NEAR(c.facet[t].error, sag, 1e-4) << inv << " " << t;
        EXPECT_LT(double(c.facet[t].side) * n.dot(radial), 0) << inv << " " << t;   // the centre side: the axis
      }
      EXPECT_GT(walls, 80) << inv;
      EXPECT_EQ(rims, m == &hole ? 2 * 44 : 0) << inv;   // the hole's end triangles on its inner circle
    }
    ChordErrors f = chord_errors_with_sides(flat);
    EXPECT_FALSE(f.any);
  }
}

// The chord-error allowance in the replay's swept tests (docs/blocking-rule.md, section 3), with tolerances
// below the hole's sagitta (0.0242 mm): a line-to-line pin in a faceted hole (different facet counts) goes in
// along its axis, not radially or slanted; a pin 0.02 mm too large hits along its axis (a real overlap); an
// exact square peg line to line in a square hole goes in, 0.02 mm too wide it hits (flat faces have no
// allowance); a 44-facet cylinder lying on a plate and sunk 0.02 mm into it hits when it slides along its axis
// (material on a facet's convex side gets no allowance).
TEST(Replay, ChordAllowanceOnlyForCurvedFits) {
  for (double tol : {0.01, 0.008}) {
    for (auto [holes, pins] : {std::make_pair(44, 87), std::make_pair(44, 60), std::make_pair(100, 37)}) {
      SCOPED_TRACE(std::to_string(holes) + " in " + std::to_string(pins) + " at " + std::to_string(tol));
      std::vector<Mesh> fit{tube(9.5, 20, holes, 0, 25), cylinder(9.5, pins, 0, 25, 0.01)};
      Replayer r(fit, tol);
      EXPECT_FALSE(r.translation({1}, {0}, -Vec3::UnitZ()).hit);
      EXPECT_FALSE(r.translation({1}, {0}, Vec3::UnitZ()).hit);
      EXPECT_FALSE(r.translation({0}, {1}, Vec3::UnitZ()).hit);   // the hole over the pin
      EXPECT_TRUE(r.translation({1}, {0}, Vec3::UnitX()).hit);
      EXPECT_TRUE(r.removal(1, 0, Vec3(0.05, 0, 1).normalized()).hit);
      std::vector<Mesh> tight{tube(9.5, 20, holes, 0, 25), cylinder(9.52, pins, 0, 25, 0.01)};
      Replayer t(tight, tol);
      EXPECT_TRUE(t.translation({1}, {0}, -Vec3::UnitZ()).hit);
      EXPECT_TRUE(t.translation({0}, {1}, Vec3::UnitZ()).hit);
    }
    for (double wide : {0.0, 0.02}) {
      std::vector<Mesh> sq{box({-5, -20, 0}, {5, -5, 25}), box({-5, 5, 0}, {5, 20, 25}),
                           box({-20, -20, 0}, {-5, 20, 25}), box({5, -20, 0}, {20, 20, 25}),
                           box({-5 - wide, -5, 0}, {5, 5, 30})};
      Replayer q(sq, tol);
      EXPECT_EQ(q.translation({4}, {0, 1, 2, 3}, -Vec3::UnitZ()).hit, wide > 0) << tol << " " << wide;
    }
    Rigid lie = Rigid::Identity();   // the axis along Y, a vertex lowest at z = -0.02
    lie.translate(Vec3(0, 0, 9.5 - 0.02));
    lie.rotate(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));
    std::vector<Mesh> sunk{box({-20, -40, -5}, {20, 40, 0}), transformed(cylinder(9.5, 44, -10, 10, -M_PI / 2), lie)};
    ASSERT_NEAR(bounds(sunk[1]).min.z(), -0.02, 1e-9);
    Replayer k(sunk, tol);
    EXPECT_TRUE(k.translation({1}, {0}, Vec3::UnitY()).hit) << tol;
  }
}

// A body of the cross-section `yz` (a polygon in the y-z plane, counter-clockwise, fanned from its first
// vertex) extruded along X over [x0, x1].
Mesh extruded_yz(const std::vector<std::pair<double, double>>& yz, double x0, double x1) {
  Mesh m;
  std::uint32_t n = static_cast<std::uint32_t>(yz.size());
  for (const auto& [y, z] : yz) {
    m.vertices.emplace_back(x0, y, z);
    m.vertices.emplace_back(x1, y, z);
  }
  for (std::uint32_t k = 0; k < n; ++k) {
    std::uint32_t a = 2 * k, b = 2 * ((k + 1) % n);
    m.triangles.push_back({a, b, b + 1});
    m.triangles.push_back({a, b + 1, a + 1});
  }
  for (std::uint32_t k = 1; k + 1 < n; ++k) {
    m.triangles.push_back({0, 2 * (k + 1), 2 * k});
    m.triangles.push_back({1, 2 * k + 1, 2 * (k + 1) + 1});
  }
  return m;
}

// What the allowance must not hide (a KiCad package, ST_SDIP-25L: pins inserted 0.64 mm into a body whose flat
// faces meet shallow drafts): a block with a flat face y = 0 (z 0..3) meeting a draft that leans out over it at
// 15.6 degrees (a concave crease, which the 30-degree rule takes for a faceted curve); a pin pushed 0.1 mm into
// the flat face hits, at either tolerance. And the cap: at tol 0.005 the 44-facet hole's sagitta (0.024 mm) is
// more than 3 tol, so the line-to-line pin is refused (the tessellation is too coarse for the tolerance).
TEST(Replay, ChordAllowanceHidesNoRealOverlap) {
  for (double tol : {0.01, 0.03}) {
    Mesh body = extruded_yz({{20, 0}, {20, 8}, {-1.4, 8}, {0, 3}, {0, 0}}, -5, 5);
    std::vector<Mesh> m{body, box({-0.5, -6, 1}, {0.5, 0.1, 2})};
    Replayer r(m, tol);
    EXPECT_TRUE(r.translation({1}, {0}, Vec3::UnitY()).hit) << tol;
    std::vector<Mesh> ok{body, box({-0.5, -6, 1}, {0.5, 0, 2})};   // touching the face: free
    Replayer f(ok, tol);
    EXPECT_FALSE(f.translation({1}, {0}, Vec3::UnitY()).hit) << tol;
  }
  std::vector<Mesh> fit{tube(9.5, 20, 44, 0, 25), cylinder(9.5, 87, 0, 25, 0.01)};
  Replayer coarse(fit, 0.005);
  EXPECT_TRUE(coarse.translation({1}, {0}, -Vec3::UnitZ()).hit);
}

// Rotations and paths at sampled poses: a bar turning a quarter about its axis in a box with room to turn
// is free; the same turn with a wall in its way hits it. A straight leg of a path is swept exactly.
TEST(Replay, PathsTurnAndLegs) {
  const double tol = 0.05;
  Mesh bar = box({-4, -0.5, -0.5}, {4, 0.5, 0.5});
  Mesh far_wall = box({-20, -20, 6}, {20, 20, 8});
  Mesh close_wall = box({2, 1, -3}, {3, 2, 3});   // in the sweep of the bar's +X end turning about +Z
  auto turn = [](double a) {
    Pose p;
    p.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(a, Vec3::UnitZ()));
    return p;
  };
  std::vector<Pose> path = {turn(M_PI / 2), turn(M_PI / 4), Pose{}};
  std::vector<Mesh> free_scene{bar, far_wall}, blocked_scene{bar, close_wall};
  Replayer f(free_scene, tol), b(blocked_scene, tol);
  EXPECT_FALSE(f.path({0}, {1}, path).hit);
  EXPECT_TRUE(b.path({0}, {1}, path).hit);
  Pose above, aside;
  above.translation = Vec3(0, 0, 10);
  aside.translation = Vec3(0, 10, 0);
  EXPECT_TRUE(f.path({0}, {1}, {above, Pose{}}).hit);    // from above: down through the plate
  EXPECT_FALSE(f.path({0}, {1}, {aside, Pose{}}).hit);   // in from the side, under the plate
}
