// asmplan-generate-curved: a large curved product for benchmarks (issue 11), in the way real CAD comes:
// N parts in units of a tile, a tube and a pin standing on one base plate, whose round fits are line to
// line with different facet counts on the two sides, and whose edges are chamfered and filleted.
//
// Geometry (mm, +Z up, every part in its assembled placement; a unit per grid cell of pitch 24):
// - `base`: a plate under the whole grid, z -6..0.
// - `tile_K`: a 24 x 24 x 12 block (z 0..12) side by side with its neighbours (their side faces touch),
//   its top and bottom outer edges chamfered 0.8, with a through bore of radius 6.5 tessellated as an
//   n1-gon, countersunk 0.8 at the top.
// - `tube_K`: a sleeve whose shank (radius 6.5, an m1-gon) fills the tile's bore line to line from z 0
//   (on the base; its lower outer edge chamfered 0.6) to z 12, with a flange of radius 9.5 (z 12..15, top
//   edge filleted r 1) resting on the tile; its bore of radius 3.2 (an n2-gon, countersunk 1.2 at the top).
// - `pin_K`: a shank of radius 3.2 (an m2-gon) filling the tube's bore line to line from z 0 (on the base;
//   tip chamfered 0.4) to z 15, an under-head fillet r 0.5 (0.64 mm clear of the tube's countersink), a
//   head of radius 5.5 (z 15..18, top edge filleted r 1.2) resting on the flange.
// The facet pairs (n1, m1) and (n2, m2) cycle through (44, 87), (87, 44), (48, 64), (36, 72), (60, 41)
// and (44, 87), (32, 57), (40, 40) half a facet apart, (24, 90), (57, 32) with a per-unit phase: both
// polygons are inscribed in the same circle, so they interpenetrate by up to the bore's sagitta
// r (1 - cos(pi / n)) along the whole fit (at most 3.2 (1 - cos(pi / 24)) = 0.028 mm here, below the
// default tolerance of 5e-4 of the diagonal: 0.07 mm for 50 parts, 0.22 mm for 500).
// The last unit is cut short to reach N parts.
//
// Right answer (derivable): the product comes apart completely along the axes: every pin leaves along
// +Z (its only contacts are the bore, sliding along Z, the flange under its head and the base under it),
// then every tube along +Z, then every tile along +Z; the base remains. In assembly: base, tiles, tubes,
// pins, each inserted along -Z. No pair interferes; no part is locked. A planner may also move a unit
// (or several) as one subassembly, always along +Z, or slide a tile of the border off sideways once its
// tube is out; every such plan replays without collision.
#include "samples/generated_product.h"
#include "samples/loftmesh.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

using loftmesh::Loop;
using loftmesh::RZ;
using loftmesh::Tri;

namespace {

constexpr double kPitch = 24, kTileH = 12, kR1 = 6.5, kRf = 9.5, kFlangeH = 3, kR2 = 3.2, kRh = 5.5, kHeadH = 3;

struct Facets { int n1, m1, n2, m2; double ph1, ph2; };

Facets facets(int unit) {
  static const int a[5][2] = {{44, 87}, {87, 44}, {48, 64}, {36, 72}, {60, 41}};
  static const int b[5][2] = {{44, 87}, {32, 57}, {40, 40}, {24, 90}, {57, 32}};
  const int* p = a[unit % 5];
  const int* q = b[(unit / 5) % 5];
  Facets f{p[0], p[1], q[0], q[1], 0.37 * unit, 0.23 * unit};
  return f;
}

// Evenly spaced heights a..b, `layers` bands.
std::vector<double> heights(double a, double b, int layers) {
  std::vector<double> v;
  for (int k = 0; k <= layers; ++k) v.push_back(a + (b - a) * k / layers);
  return v;
}

std::vector<Tri> tile(double cx, double cy, const Facets& f, int layers) {
  const double h = kPitch / 2, c = 0.8, cb = 0.8;
  const int m = (f.n1 + 3) / 4 + 2;  // points per side of the square outline
  std::vector<Loop> outer = {loftmesh::square(cx, cy, h - c, m, 0)};
  for (double z : heights(c, kTileH - c, layers)) outer.push_back(loftmesh::square(cx, cy, h, m, z));
  outer.push_back(loftmesh::square(cx, cy, h - c, m, kTileH));
  std::vector<RZ> bore = {{kR1, 0}};
  loftmesh::line_to(bore, {kR1, kTileH - cb}, layers);
  loftmesh::line_to(bore, {kR1 + cb, kTileH}, 1);
  return loftmesh::solid(outer, loftmesh::revolve(cx, cy, f.n1, f.ph1, bore), cx, cy);
}

std::vector<Tri> tube(double cx, double cy, const Facets& f, int layers, int arc) {
  const double c = 0.6, fr = 1.0, cs = 1.2, top = kTileH + kFlangeH;
  std::vector<RZ> out = {{kR1 - c, 0}};
  loftmesh::line_to(out, {kR1, c}, 1);
  loftmesh::line_to(out, {kR1, kTileH}, layers);
  out.push_back({kRf, kTileH});
  loftmesh::line_to(out, {kRf, top - fr}, 1);
  loftmesh::arc_to(out, {kRf - fr, top - fr}, fr, 0, M_PI / 2, arc);
  std::vector<RZ> bore = {{kR2, 0}};
  loftmesh::line_to(bore, {kR2, top - cs}, layers);
  loftmesh::line_to(bore, {kR2 + cs, top}, 1);
  return loftmesh::solid(loftmesh::revolve(cx, cy, f.m1, f.ph1 + M_PI / f.m1, out),
                         loftmesh::revolve(cx, cy, f.n2, f.ph2, bore), cx, cy);
}

std::vector<Tri> pin(double cx, double cy, const Facets& f, int layers, int arc) {
  const double ct = 0.4, fu = 0.5, fh = 1.2, zt = kTileH + kFlangeH, top = zt + kHeadH;
  std::vector<RZ> p = {{kR2 - ct, 0}};
  loftmesh::line_to(p, {kR2, ct}, 1);
  loftmesh::line_to(p, {kR2, zt - fu}, layers);
  loftmesh::arc_to(p, {kR2 + fu, zt - fu}, fu, M_PI, M_PI / 2, arc);  // concave under-head fillet
  p.push_back({kRh, zt});
  loftmesh::line_to(p, {kRh, top - fh}, 1);
  loftmesh::arc_to(p, {kRh - fh, top - fh}, fh, 0, M_PI / 2, arc);
  // (40, 40): the pin's 40-gon half a facet from the bore's, so that vertices meet mid-edges.
  double ph = f.n2 == f.m2 ? f.ph2 + M_PI / f.m2 : f.ph2 + 0.5 * M_PI / f.m2;
  return loftmesh::solid(loftmesh::revolve(cx, cy, f.m2, ph, p), {}, cx, cy);
}

std::vector<Tri> base(int g) {
  cellmesh::Part p;
  p.name = "base";
  std::vector<double> xs;
  for (int i = 0; i <= g; ++i) xs.push_back(i * kPitch);
  p.init(xs, xs, {-6, 0});
  p.fill(1);
  return cellmesh::mesh(p);
}

struct Unit { int index, parts; double cx, cy; };

long count_all(const std::vector<Unit>& units, int layers, int arc) {
  long n = 0;
  for (const Unit& u : units) {
    Facets f = facets(u.index);
    n += long(tile(u.cx, u.cy, f, layers).size());
    if (u.parts > 1) n += long(tube(u.cx, u.cy, f, layers, arc).size());
    if (u.parts > 2) n += long(pin(u.cx, u.cy, f, layers, arc).size());
  }
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  int parts = 500;
  long triangles = 2000000;
  std::string expected;
  CLI::App app{
      "asmplan-generate-curved: write a large curved product for benchmarks.\n\n"
      "OUTDIR/product.json plus one binary STL per part: units of a tile, a tube and a pin on a base\n"
      "plate, round fits line to line with different facet counts (a pin's 87-gon in a 44-gon bore),\n"
      "chamfered and filleted edges, the axial subdivision chosen to reach the triangle budget. The\n"
      "right answer (samples/README.md): it comes apart completely along +Z, pins, tubes, then tiles.\n\n"
      "Example:\n  asmplan-generate-curved /tmp/curved --parts 500 --triangles 2000000"};
  auto options = [&](CLI::App& a) { generated::add_size_options(a, parts, 2, triangles); };
  return generated::generator_main(argc, argv, app, "asmplan-generate-curved", out, expected,
                                   "also write the hand-derived plan (plan.json format) to this file", options, [&] {
    const int rest = parts - 1, nunits = (rest + 2) / 3;
    const int g = static_cast<int>(std::ceil(std::sqrt(double(nunits))));
    std::vector<Unit> units;
    for (int u = 0; u < nunits; ++u)
      units.push_back({u, std::min(3, rest - 3 * u), (u % g + 0.5) * kPitch, (u / g + 0.5) * kPitch});
    // Triangles grow linearly with the axial layers: solve for the budget from two trial counts.
    const int arc = 6;
    long t1 = count_all(units, 1, arc), t2 = count_all(units, 2, arc);
    long fixed = 12L * g * g + 4L * g;  // the base plate, about
    int layers = std::max(1, static_cast<int>(std::lround(double(triangles - fixed - t1) / std::max(1L, t2 - t1))) + 1);
    generated::ProductDir dir(out);
    auto emit = [&](const std::string& name, const std::vector<Tri>& tris) { dir.add(name, tris); };
    emit("base", base(g));
    char name[32];
    for (const Unit& u : units) {
      Facets f = facets(u.index);
      std::snprintf(name, sizeof name, "tile_%04d", u.index + 1);
      emit(name, tile(u.cx, u.cy, f, layers));
      if (u.parts > 1) {
        std::snprintf(name, sizeof name, "tube_%04d", u.index + 1);
        emit(name, tube(u.cx, u.cy, f, layers, arc));
      }
      if (u.parts > 2) {
        std::snprintf(name, sizeof name, "pin_%04d", u.index + 1);
        emit(name, pin(u.cx, u.cy, f, layers, arc));
      }
    }
    // The generation order is an assembly order: base, then unit by unit.
    dir.finish("curved units " + std::to_string(dir.parts.size()) + " parts", expected);
    std::fprintf(stderr, "asmplan-generate-curved: %zu parts (%d units, %d axial layers), %ld triangles in %s\n",
                 dir.parts.size(), nunits, layers, dir.triangles, out.c_str());
    return 0;
  });
}
