// asmplan-generate-pump: a 22-part pump-like product in the way real CAD comes (issue 11's real-data case):
// curved casing halves, an impeller with curved blades on a shaft in two bearings, a bolted cover, coarse
// and fine tessellations mixed on the two sides of every round fit (line to line: each pair of polygons
// inscribed in one circle, interpenetrating by up to the coarser bore's sagitta), chamfers and fillets,
// and parts made of overlapping closed shells (a casing and its bolt lugs, a bolt's shank and hex head,
// the impeller's hub and its blades), as exported by many CAD systems. Shaft axis Z, millimetres.
//
// Parts, bottom to top (r: radius about the axis, z: height; n-gons named by their facet counts):
//   casing_rear    the base: bowl of revolution (outer 64-gon, inner 120-gon) z 0..50, bearing seat r 20
//                  (z 4..20, shoulder r 14..20 at z 4), volute cavity, a curved seat (a quarter ellipse
//                  from (r 80, z 40) to (r 100, z 50), widening upwards) for casing_front, flange r 106
//                  (z 44..50), six lugs at r 116 with blind 14-gon holes r 4 (z 42..50)
//   bearing_rear   ring r 10..20 (outer 44-gon, inner 90-gon), z 4..20, chamfered, on the shoulder
//   shaft          64-gon: journal r 10 (z 1..20), collar r 14 (z 20..24) on bearing_rear, r 12 up to
//                  z 130, r 10 up to z 160, chamfered ends
//   spacer         r 12..16, z 24..34 on the collar
//   impeller       disc r 70 (z 34..38), hub r 20 (z 34..52, under-hub fillet r 4), bore 61-gon r 12,
//                  six backward-curved blades (z 37.5..60, r 19..66, 3 thick) as overlapping shells
//   impeller_washer r 12..18, z 52..54;  impeller_nut hex (circumradius 17, chamfered), bore r 12, z 54..62
//   casing_front   cover half of revolution (outer 97-gon, inner 56-gon) z 40..110: its outside follows
//                  casing_rear's curved seat line to line (z 40..50), flange r 106 (z 50..56) on casing_rear's
//                  flange, dome over the impeller (roof underside z 84), hub r 40 with the bearing bore
//                  (z 95..110: a spherical zone, see bearing_front), six lugs with clearance holes r 4.6 (z 50..56), four bosses with blind
//                  holes r 3 (z 100..110) at (+-34, +-34)
//   bearing_front  self-aligning ring (outer 80-gon, inner 132-gon), z 95..110, bore r 12, outside a
//                  spherical zone of radius 22 about (0, 0, 108) from r 17.75 at z 95 to its equator, then
//                  r 22 to z 110; it sits in casing_front's matching seat (widening upwards) on the shoulder
//   cover          disc r 16..36 (z 110..118) with four ears (clearance holes r 3.6) over the bosses
//   seal           ring r 12..16 (z 110..118) in the cover's hole, on bearing_front
//   coupling       bore r 10 (36-gon), z 130..160 on the shaft's step, flange r 30
//   bolt_1..6      casing bolts at r 116 (angles 30 + 60 k degrees): shank 20-gon r 4 (z 42..56.5) in the
//                  rear lug's tapped hole, hex head circumradius 7.5 (z 56..62) on the front lug
//   cover_bolt_1..4 shank 12-gon r 3 (z 100..118.5) in a boss's tapped hole, hex head 5.5 (z 118..122)
// Every clearance is at least 0.5 mm, every line-to-line fit interpenetrates by at most 0.1 mm (the 14-gon
// tapped holes), below the default contact tolerance (5e-4 of the diagonal, 0.18 mm).
//
// Right answer (derivable): it comes apart completely along +Z in 21 single-part steps, the base
// casing_rear remaining: coupling; the cover bolts; the cover and the seal; bearing_front; the casing
// bolts; casing_front; impeller_nut; impeller_washer; impeller; spacer; shaft; bearing_rear (each part is
// free along +Z once those above it are out; a part's contacts are all faces it rests on, facing +Z, and
// fits sliding along Z). Assembly is the reverse, every part inserted along -Z. No pair interferes.
#include "samples/generated_product.h"
#include "samples/loftmesh.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>

using loftmesh::RZ;
using loftmesh::Tri;
using Tris = std::vector<Tri>;

namespace {

const double kDeg = M_PI / 180;
// bearing_front's outer race is a spherical zone (self-aligning): radius 22 about (0, 0, 108), from z 95
// (r 17.75) up to its equator, then cylindrical to z 110; casing_front's bore follows it.
const double kSphR = 22, kSphZ = 108, kSphA0 = std::asin((95 - kSphZ) / kSphR);

// Profile builder with an axial density: straight runs are split every 1/density mm (at least once).
struct Prof {
  double density;
  std::vector<RZ> p;
  Prof(double d, RZ start) : density(d), p{start} {}
  Prof& to(double r, double z) {
    double len = std::hypot(r - p.back().r, z - p.back().z);
    loftmesh::line_to(p, {r, z}, std::max(1, static_cast<int>(std::lround(len * density))));
    return *this;
  }
  Prof& jump(double r, double z) { p.push_back({r, z}); return *this; }  // one band (a chamfer, a step)
  // A quarter ellipse from the last point (r0, z0): r = r0 + ar (1 - cos t), z = z0 + az sin t, t 0..90 deg.
  Prof& ell(double ar, double az, int count) {
    RZ a = p.back();
    for (int k = 1; k <= count; ++k) {
      double t = 0.5 * M_PI * k / count;
      p.push_back({a.r + ar * (1 - std::cos(t)), a.z + az * std::sin(t)});
    }
    return *this;
  }
  Prof& arc(double cr, double cz, double rad, double a0_deg, double a1_deg, int count) {
    loftmesh::arc_to(p, {cr, cz}, rad, a0_deg * kDeg, a1_deg * kDeg, count);
    return *this;
  }
};

Tris lathe(int n, double ph, const Prof& outer, int n_in = 0, double ph_in = 0, const Prof* inner = nullptr) {
  return loftmesh::solid(loftmesh::revolve(0, 0, n, ph, outer.p),
                         inner ? loftmesh::revolve(0, 0, n_in, ph_in, inner->p) : std::vector<loftmesh::Loop>{}, 0, 0);
}

// A square block of half-width h about (cx, cy), heights zs, with a hole (n-gon, radius r) through the
// layers from `hole_from` up (0: through).
Tris holed_block(double cx, double cy, double h, std::vector<double> zs, int n, double r, int hole_from) {
  cellmesh::Part p;
  p.name = "block";
  p.init({cx - h, cx + h}, {cy - h, cy + h}, std::move(zs), {cellmesh::Polygon{n, r, 0}});
  for (int k = 0; k < p.nz(); ++k) p.at(0, 0, k) = k >= hole_from ? 2u : 3u;
  return cellmesh::mesh(p);
}

void add(Tris& to, Tris more) { to.insert(to.end(), more.begin(), more.end()); }

Tris rotated(Tris t, double angle) {
  loftmesh::place(t, 0, 0, angle, 0, 0, 0);
  return t;
}

Tris moved(Tris t, double x, double y) {
  loftmesh::place(t, 0, 0, 0, x, y, 0);
  return t;
}

// A backward-curved blade: centreline from r 19 to r 66 sweeping back 46 degrees, 3 mm thick.
Tris blade(double phi0, double density) {
  const int K = 16;
  std::vector<cellmesh::P3> left, right;
  for (int k = 0; k <= K; ++k) {
    double s = double(k) / K, r = 19 + 47 * s, phi = phi0 - 0.8 * s * s;
    double x = r * std::cos(phi), y = r * std::sin(phi);
    // Plan-view normal of the centreline from the derivative (dr/ds, dphi/ds).
    double dr = 47, dphi = -1.6 * s;
    double tx = dr * std::cos(phi) - r * dphi * std::sin(phi), ty = dr * std::sin(phi) + r * dphi * std::cos(phi);
    double len = std::hypot(tx, ty), nx = -ty / len, ny = tx / len;
    left.push_back({x + 1.5 * nx, y + 1.5 * ny, 0});
    right.push_back({x - 1.5 * nx, y - 1.5 * ny, 0});
  }
  return loftmesh::strip_prism(left, right, 37.5, 60, std::max(1, static_cast<int>(std::lround(22.5 * density / 4))));
}

struct Named { std::string name; Tris tris; };

std::vector<Named> pump(double d) {
  std::vector<Named> parts;
  const double lug_angles[6] = {30, 90, 150, 210, 270, 330};
  const double boss[4][2] = {{34, 34}, {-34, 34}, {-34, -34}, {34, -34}};
  {  // casing_rear
    Prof o(d, {28, 0});
    o.to(28, 4).to(50, 4).arc(50, 40, 36, -90, 0, 14).to(92, 40).to(92, 44).to(106, 44).to(106, 50);
    Prof i(d, {14, 0});
    i.to(14, 4).to(20, 4).to(20, 20).to(60, 20).arc(60, 40, 20, -90, 0, 12).ell(20, 10, 12);  // the curved seat
    Tris t = lathe(64, 0, o, 120, 0.01, &i);
    for (double a : lug_angles) add(t, rotated(holed_block(116, 0, 12, {40, 42, 50}, 14, 4, 1), a * kDeg));
    parts.push_back({"casing_rear", t});
  }
  {  // bearing_rear
    Prof o(d, {19.5, 4}), i(d, {10.5, 4});
    o.jump(20, 4.5).to(20, 19.5).jump(19.5, 20);
    i.jump(10, 4.5).to(10, 19.5).jump(10.5, 20);
    parts.push_back({"bearing_rear", lathe(44, 0.06, o, 118, 0.07, &i)});
  }
  {  // shaft
    Prof o(d, {9.5, 1});
    o.jump(10, 1.5).to(10, 20).to(14, 20).to(14, 24).to(12, 24).to(12, 130).to(10, 130).to(10, 159.5).jump(9.5, 160);
    parts.push_back({"shaft", lathe(100, 0.08, o)});
  }
  {  // spacer
    Prof o(d, {15.6, 24}), i(d, {12, 24});
    o.jump(16, 24.4).to(16, 33.6).jump(15.6, 34);
    i.to(12, 34);
    parts.push_back({"spacer", lathe(40, 0.09, o, 44, 0.1, &i)});
  }
  {  // impeller: disc and hub, then six blades as overlapping shells
    Prof o(d, {69, 34});
    o.jump(70, 35).to(70, 37).jump(69, 38).to(24, 38).arc(24, 42, 4, -90, -180, 6).to(20, 52);
    Prof i(d, {12, 34});
    i.to(12, 52);
    Tris t = lathe(128, 0.11, o, 61, 0.12, &i);
    for (int k = 0; k < 6; ++k) add(t, blade(k * 60 * kDeg + 0.2, d));
    parts.push_back({"impeller", t});
  }
  {  // impeller_washer, impeller_nut
    Prof o(d, {18, 52}), i(d, {12, 52});
    o.to(18, 54);
    i.to(12, 54);
    parts.push_back({"impeller_washer", lathe(32, 0.15, o, 40, 0.16, &i)});
    Prof on(d, {17, 54}), in(d, {12, 54});
    on.to(17, 61).jump(16, 62);
    in.to(12, 62);
    parts.push_back({"impeller_nut", lathe(6, 0.3, on, 48, 0.17, &in)});
  }
  {  // casing_front
    Prof o(d, {80, 40});
    o.ell(20, 10, 12).to(106, 50).to(106, 56).to(88, 56).arc(50, 56, 38, 0, 90, 16).to(40, 94).to(40, 110);
    Prof i(d, {74, 40});
    i.to(78, 56).arc(50, 56, 28, 0, 90, 14).to(15, 84).to(15, 95).to(kSphR * std::cos(kSphA0), 95);
    i.arc(0, kSphZ, kSphR, kSphA0 / kDeg, 0, 8).to(kSphR, 110);  // the spherical bearing seat
    Tris t = lathe(97, 0.02, o, 56, 0.03, &i);
    for (double a : lug_angles) add(t, rotated(holed_block(116, 0, 12, {50, 56}, 16, 4.6, 0), a * kDeg));
    for (const auto& b : boss) add(t, holed_block(b[0], b[1], 12, {98, 100, 110}, 16, 3, 1));
    parts.push_back({"casing_front", t});
  }
  {  // bearing_front
    Prof o(d, {kSphR * std::cos(kSphA0), 95}), i(d, {12.5, 95});
    o.arc(0, kSphZ, kSphR, kSphA0 / kDeg, 0, 8).to(kSphR, 109.5).jump(kSphR - 0.5, 110);
    i.jump(12, 95.5).to(12, 109.5).jump(12.5, 110);
    parts.push_back({"bearing_front", lathe(80, 0.13, o, 132, 0.14 + M_PI / 132, &i)});
  }
  {  // cover: a disc with four ears
    Prof o(d, {35.5, 110}), i(d, {16, 110});
    o.jump(36, 110.5).to(36, 117.5).jump(35.5, 118);
    i.to(16, 118);
    Tris t = lathe(36, 0.05, o, 64, 0.04, &i);
    for (const auto& b : boss) add(t, holed_block(b[0], b[1], 10, {110, 118}, 16, 3.6, 0));
    parts.push_back({"cover", t});
  }
  {  // seal
    Prof o(d, {16, 110}), i(d, {12, 110});
    o.to(16, 118);
    i.to(12, 118);
    parts.push_back({"seal", lathe(40, 0.18, o, 96, 0.19, &i)});
  }
  {  // coupling
    Prof o(d, {21.5, 130}), i(d, {10, 130});
    o.jump(22, 130.5).to(22, 150).to(30, 150).to(30, 159).jump(29, 160);
    i.to(10, 160);
    parts.push_back({"coupling", lathe(48, 0.2, o, 36, 0.21, &i)});
  }
  for (int k = 0; k < 6; ++k) {  // casing bolts: shank and head as two shells
    Prof s(d, {3.5, 42});
    s.jump(4, 42.5).to(4, 56.5);
    Prof h(d, {7.5, 56});
    h.to(7.5, 61.3).jump(6.8, 62);
    Tris t = moved(lathe(20, 0, s), 116, 0);
    add(t, moved(lathe(6, 0, h), 116, 0));
    parts.push_back({"bolt_" + std::to_string(k + 1), rotated(t, lug_angles[k] * kDeg)});
  }
  for (int k = 0; k < 4; ++k) {  // cover bolts
    Prof s(d, {2.6, 100});
    s.jump(3, 100.4).to(3, 118.5);
    Prof h(d, {5.5, 118});
    h.to(5.5, 121.5).jump(5, 122);
    Tris t = moved(lathe(12, 0, s), boss[k][0], boss[k][1]);
    add(t, moved(lathe(6, M_PI / 6, h), boss[k][0], boss[k][1]));
    parts.push_back({"cover_bolt_" + std::to_string(k + 1), t});
  }
  return parts;
}

long count(const std::vector<Named>& ps) {
  long n = 0;
  for (const auto& p : ps) n += long(p.tris.size());
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  long triangles = 275000;
  std::string expected;
  CLI::App app{
      "asmplan-generate-pump: write a 22-part pump-like product (curved casing halves, an impeller with\n"
      "curved blades, a shaft in two bearings, a bolted cover; coarse and fine tessellations mixed, line-to-\n"
      "line fits, chamfers, fillets, overlapping shells). Right answer (header of generate_pump.cpp,\n"
      "samples/README.md): it comes apart in 21 single-part steps along +Z, casing_rear remaining.\n\n"
      "Example:\n  asmplan-generate-pump /tmp/pump"};
  auto options = [&](CLI::App& a) {
    a.add_option("--triangles", triangles, "approximate total number of triangles (axial subdivision)")
        ->check(CLI::Range(20000L, 100000000L));
  };
  return generated::generator_main(argc, argv, app, "asmplan-generate-pump", out, expected,
                                   "also write the hand-derived plan (plan.json format) to this file", options, [&] {
    // The count is about linear in the axial density: solve from two trial densities.
    long t1 = count(pump(0.5)), t2 = count(pump(1.0));
    double d = std::max(0.05, 0.5 + 0.5 * double(triangles - t1) / std::max(1L, t2 - t1));
    std::vector<Named> parts = pump(d);
    generated::ProductDir dir(out);
    for (const auto& p : parts) dir.add(p.name, p.tris);
    dir.finish("pump-like product", expected);   // the generation order is an assembly order, every part along -Z
    std::fprintf(stderr, "asmplan-generate-pump: %zu parts, %ld triangles (axial density %.3f per mm) in %s\n",
                 parts.size(), dir.triangles, d, out.c_str());
    return 0;
  });
}
