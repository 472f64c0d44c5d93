// asmplan-make-fastener-samples: writes the fastener samples of samples/ (product.json + binary STL per
// part) whose answers samples/README.md derives by hand: captive nuts that slide sideways into slots under
// a plate before their bolts, nuts pushed up into seats under a bracket before their bolts, and wood
// screws modelled at full size into boards without pilot holes, and plates clamped by bolts from above
// and nuts from below (the AND/OR search's sample), a cover screwed on a base by screws of unrecognised
// heads (headed, and headless rods threaded into the base), and a bracket of square nuts, named and not. Round features are tessellated as real
// CAD exports them: a bolt of 20 facets in a nut of 24 and a clearance hole of 28, so mating cylinders
// cross each other (line-to-line fits) instead of sharing one polygon. Meshes from cellmesh.h.
//   build/bin/asmplan-make-fastener-samples samples
#include "samples/cellmesh.h"
#include "samples/sample_product.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

using cellmesh::Part;
using cellmesh::Polygon;

namespace {

const double kPi = 3.14159265358979323846;

using samples::Product;
using samples::stepped;
using samples::write_product;

Polygon round(int facets, double r) { return {facets, r, 0}; }
Polygon hex(double circumradius) { return {6, circumradius, kPi / 6}; }   // a vertex at +Y, flats at +-X

// M6: shank of 20 facets, radius 3; nut hole of 24 facets, radius 3 (they cross by at most 0.026 mm);
// clearance holes of 28 facets, radius 3.3; hex head and nut 10 mm across flats.
const Polygon kShank = round(20, 3), kNutHole = round(24, 3), kClear = round(28, 3.3);
const Polygon kHex = hex(10 / std::sqrt(3.0));

// A hex nut (hole kNutHole) on the axis (cx, cy) from z0 to z1.
Part nut(const std::string& name, double cx, double cy, double z0, double z1) {
  Part p;
  p.name = name;
  p.init({cx - 7, cx + 7}, {cy - 7, cy + 7}, {z0, z1}, {kNutHole, kHex});
  p.at(0, 0, 0) = 2;   // between the hole and the hexagon
  return p;
}

// An M6 hex bolt on (cx, cy): shank from z_tip to z_head, head 5 mm above (taller than ISO 4017's 4 mm,
// so that a socket, 0.4 x 10 mm deep over the head, stays off the part under it).
Part bolt(const std::string& name, double cx, double cy, double z_tip, double z_head) {
  return stepped(name, cx, cy, z_tip, {{z_head, kShank}, {z_head + 5, kHex}}, 7);
}

// bolt_1, nut_1, bolt_2, nut_2 on the axes (ax[k], 0): shanks from z_tip with the head on z_head, nuts
// from nut_z0 to nut_z1.
void add_bolts_and_nuts(Product& p, const double (&ax)[2], double z_tip, double z_head, double nut_z0, double nut_z1) {
  for (int k = 0; k < 2; ++k) {
    std::string n = std::to_string(k + 1);
    p.parts.push_back(bolt("bolt_" + n, ax[k], 0, z_tip, z_head));
    p.parts.push_back(nut("nut_" + n, ax[k], 0, nut_z0, nut_z1));
  }
}

// The plate on the grid (xs, ys) from z0 to z1 with clearance holes in the cells (1, 1) and (3, 1), then
// the bolts (heads on the plate) and nuts of add_bolts_and_nuts.
void add_plate_bolts_nuts(Product& p, const std::vector<double>& xs, const std::vector<double>& ys, double z0, double z1,
                          const double (&ax)[2], double z_tip, double nut_z0, double nut_z1) {
  Part plate;
  plate.name = "plate";
  plate.init(xs, ys, {z0, z1}, {kClear});
  plate.fill(3);
  plate.at(1, 1, 0) = 2;
  plate.at(3, 1, 0) = 2;
  p.parts.push_back(plate);
  add_bolts_and_nuts(p, ax, z_tip, z1, nut_z0, nut_z1);
}

// ---------------------------------------------------------------- captive nuts

// Block 80 x 40 x 30 (z 0-30) with two M6 axes at x = -20 and x = 20 (y = 0): a blind clearance hole
// z 5-15, a slot z 15-20 one nut wide (x +-5 about the axis, the nut's flats) that runs from y = -6 to
// the face y = +20 (axis 1) or from y = +6 to the face y = -20 (axis 2), and a clearance hole z 20-30.
// A plate 80 x 40 x 6 on top (z 30-36) with clearance holes; nuts in the slots (z 15-20); bolts from the
// top (head z 36-41, tip z 8).
Product captive_nuts() {
  Product p{"captive-nuts", {}};
  const std::vector<double> xs = {-40, -25, -15, 15, 25, 40}, ys = {-20, -6, 6, 20};
  Part block;
  block.name = "block";
  block.init(xs, ys, {0, 5, 15, 20, 30}, {kClear});
  block.fill(3);
  for (int i : {1, 3}) {
    block.at(i, 1, 1) = 2;   // blind hole below the slot
    block.at(i, 1, 2) = 0;   // the slot at the axis
    block.at(i, i == 1 ? 2 : 0, 2) = 0;   // ... and out to the face
    block.at(i, 1, 3) = 2;   // hole above the slot
  }
  p.parts.push_back(block);
  add_plate_bolts_nuts(p, xs, ys, 30, 36, {-20, 20}, 8, 15, 20);
  return p;
}

// ---------------------------------------------------------------- nuts in seats from below

// Base 120 x 80 x 10 (z 0-10). Bracket 60 x 40 x 22 on it (z 10-32) with two hexagonal seats in its
// underside (z 10-16, 0.3 mm wider than the nut across flats) at x = -15 and 15, and clearance holes from
// the seats up (z 16-32). Plate 60 x 40 x 6 on the bracket (z 32-38) with clearance holes. Nuts in the
// seats (z 11-16: 1 mm above the base), bolts from the top (head z 38-43, tip z 11.2).
Product nut_seats() {
  Product p{"nut-seats", {}};
  p.parts.push_back(samples::box("base", -60, 60, -40, 40, 0, 10));
  const std::vector<double> xs = {-30, -22, -8, 8, 22, 30}, ys = {-20, -7, 7, 20};
  const Polygon seat = hex((10 + 0.3) / std::sqrt(3.0));
  Part bracket;
  bracket.name = "bracket";
  bracket.init(xs, ys, {10, 16, 32}, {kClear, seat});
  bracket.fill(7);
  for (int i : {1, 3}) {
    bracket.at(i, 1, 0) = 4;   // the seat: solid only outside the hexagon
    bracket.at(i, 1, 1) = 6;   // the clearance hole
  }
  p.parts.push_back(bracket);
  add_plate_bolts_nuts(p, xs, ys, 32, 38, {-15, 15}, 11.2, 11, 16);
  return p;
}

// ---------------------------------------------------------------- nuts that must go in early

// As nut-seats, but the bracket slides into the base along -X: the base (80 x 60) has a floor z 0-10,
// rails z 10-22 at |y| > 22, lips z 22-26 at |y| > 16 over the bracket's flange, and an end wall x -40..-36
// up to z 34. Bracket: flange x -36..40, |y| <= 22, z 10-22 with the nut seats (z 10-16) at x = +-15;
// body |y| <= 16, z 22-34. Plate z 34-40 over x -46..40, |y| <= 16, with a leg x -46..-40 down to z 4
// beside the base's end. Bracket and plate together are locked in the base (the lips hold them down,
// the wall stops -X, the leg stops +X), so the nuts cannot wait for both: they go into the bracket
// before it slides in.
Product slide_in_bracket() {
  Product p{"slide-in-bracket", {}};
  Part base;
  base.name = "base";
  base.init({-40, -36, 40}, {-30, -22, -16, 16, 22, 30}, {0, 10, 22, 26, 34});
  for (int j = 0; j < 5; ++j)
    for (int i = 0; i < 2; ++i) {
      base.at(i, j, 0) = 1;                                      // floor
      base.at(i, j, 1) = (i == 0 || j == 0 || j == 4) ? 1 : 0;   // end wall, rails
      base.at(i, j, 2) = (i == 0 || j != 2) ? 1 : 0;             // end wall, lips
      base.at(i, j, 3) = i == 0 ? 1 : 0;                         // end wall
    }
  p.parts.push_back(base);
  const Polygon seat = hex((10 + 0.3) / std::sqrt(3.0));
  Part bracket;
  bracket.name = "bracket";
  bracket.init({-36, -22, -8, 8, 22, 40}, {-22, -16, -7, 7, 16, 22}, {10, 16, 22, 34}, {kClear, seat});
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      bool axis = (i == 1 || i == 3) && j == 2;
      bracket.at(i, j, 0) = axis ? 4 : 7;   // the seat: solid only outside the hexagon
      bracket.at(i, j, 1) = axis ? 6 : 7;   // the clearance hole
      bracket.at(i, j, 2) = (j == 0 || j == 4) ? 0 : axis ? 6 : 7;
    }
  p.parts.push_back(bracket);
  Part plate;
  plate.name = "plate";
  plate.init({-46, -40, -36, -22, -8, 8, 22, 40}, {-16, -7, 7, 16}, {4, 10, 34, 40}, {kClear});
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 3; ++j) {
      plate.at(i, j, 0) = i == 0 ? 3 : 0;   // the leg
      plate.at(i, j, 1) = i == 0 ? 3 : 0;
      plate.at(i, j, 2) = ((i == 3 || i == 5) && j == 1) ? 2 : 3;
    }
  p.parts.push_back(plate);
  add_bolts_and_nuts(p, {-15, 15}, 11.2, 40, 11, 16);
  return p;
}

// ---------------------------------------------------------------- wood screws without pilot holes

// Board 120 x 80 x 18 (z 0-18); slats 50 x 70 x 6 on it (z 18-24) at x -55..-5 and 5..55. Four wood
// screws, named s1..s4 (no fastener word: found by shape), at x = +-30, y = +-20: shank 3.5 mm (20
// facets) from z 15.5 through the slat (no hole) into the board (no pilot hole: 2.5 mm deep), round head
// 7 mm (28 facets) z 24-27 on the slat. Every screw interferes with its slat and the board.
Product wood_screws() {
  Product p{"wood-screws", {}};
  p.parts.push_back([] {
    Part b;
    b.name = "board";
    b.init({-60, 60}, {-40, 40}, {0, 18});
    b.fill(1);
    return b;
  }());
  for (int s = 0; s < 2; ++s) {
    Part slat;
    slat.name = s == 0 ? "slat_a" : "slat_b";
    slat.init({s == 0 ? -55.0 : 5.0, s == 0 ? -5.0 : 55.0}, {-35, 35}, {18, 24});
    slat.fill(1);
    p.parts.push_back(slat);
  }
  const double sx[4] = {-30, -30, 30, 30}, sy[4] = {-20, 20, -20, 20};
  for (int k = 0; k < 4; ++k)
    p.parts.push_back(stepped("s" + std::to_string(k + 1), sx[k], sy[k], 15.5, {{24, round(20, 1.75)}, {27, round(28, 3.5)}}, 5));
  return p;
}

// ---------------------------------------------------------------- bolts from above, nuts from below

// Two plates clamped by four M6 bolts from above and four nuts from below (issue 13, the AND/OR search):
// `base_plate` 120 x 70 x 8 (z 0-8), `cover_plate` 100 x 60 x 8 on it (z 8-16), both with clearance holes
// at (+-35, +-20); bolts from the top (head z 16-21 on the cover, shank tip z -7), nuts under the base
// plate (z -6-0) on the shanks. Fasteners found by name (bolt_N, nut_N): each nut goes on after its bolt.
Product bolts_and_nuts() {
  Product p{"bolts-and-nuts", {}};
  Part base;
  base.name = "base_plate";
  base.init({-60, -42, -28, 28, 42, 60}, {-35, -27, -13, 13, 27, 35}, {0, 8}, {kClear});
  Part cover;
  cover.name = "cover_plate";
  cover.init({-50, -42, -28, 28, 42, 50}, {-30, -27, -13, 13, 27, 30}, {8, 16}, {kClear});
  for (Part* plate : {&base, &cover}) {
    plate->fill(3);
    for (int i : {1, 3})
      for (int j : {1, 3}) plate->at(i, j, 0) = 2;   // the clearance hole: solid only outside the polygon
  }
  p.parts.push_back(base);
  p.parts.push_back(cover);
  const double ax[4][2] = {{-35, -20}, {35, -20}, {-35, 20}, {35, 20}};
  for (int k = 0; k < 4; ++k) {   // listed bolt_1, nut_1, bolt_2, ...: the order the first plan places them in
    p.parts.push_back(bolt("bolt_" + std::to_string(k + 1), ax[k][0], ax[k][1], -7, 16));
    p.parts.push_back(nut("nut_" + std::to_string(k + 1), ax[k][0], ax[k][1], -6, 0));
  }
  return p;
}

// ---------------------------------------------------------------- bolts with washers under their heads

// bolts-and-nuts with a washer under each bolt head (issue 22, item 2): the same plates, clearance holes
// and nuts; an M6 flat washer (hole kClear, r 3.3; outside r 6 of 32 facets; 1.6 thick, ISO 7089) on the
// cover plate at each axis (z 16-17.6), the bolt's head on the washer (z 17.6-22.6, shank tip z -7).
// `named`: bolt_k, washer_k, nut_k; else solid_1 .. solid_14 in the same order (the names lost). Each
// washer goes in with its bolt: right before it, along the same axis.
Product bolted_washers(bool named) {
  Product p = bolts_and_nuts();
  p.name = named ? "bolted-washers" : "bolted-washers-unnamed";
  const double ax[4][2] = {{-35, -20}, {35, -20}, {-35, 20}, {35, 20}};
  std::vector<Part> parts(p.parts.begin(), p.parts.begin() + 2);
  for (int k = 0; k < 4; ++k) {
    const std::string n = std::to_string(k + 1);
    const double cx = ax[k][0], cy = ax[k][1];
    parts.push_back(bolt("bolt_" + n, cx, cy, -7, 17.6));
    Part w;
    w.name = "washer_" + n;
    w.init({cx - 7, cx + 7}, {cy - 7, cy + 7}, {16, 17.6}, {kClear, round(32, 6)});
    w.at(0, 0, 0) = 2;   // between the hole and the outside
    parts.push_back(w);
    parts.push_back(nut("nut_" + n, cx, cy, -6, 0));
  }
  p.parts = parts;
  if (!named)
    for (std::size_t q = 0; q < p.parts.size(); ++q) p.parts[q].name = "solid_" + std::to_string(q + 1);
  return p;
}

// ---------------------------------------------------------------- a cover screwed on a base

// Base 100 x 80 x 20 (z 0-20) with four blind holes (24 facets) z 8-20 at (+-35, +-25); cover 100 x 80 x 6
// on it (z 20-26). Four screws named body_1..body_4 (no fastener word) from z 10. Headed (cover-screws):
// holes r 2, a shank r 2 (20 facets) through a clearance hole (r 2.4) of the cover, a plain cylinder head
// r 3.5 (28 facets, no recess modelled), 3 mm high, flush in a counterbore (r 3.9) z 23-26. Headless
// (cover-screws-headless): plain rods r 2 up to z 26 in holes of the cover of their own size, modelled at
// full size into tap-drill holes of the base (r 1.6: 0.4 mm of thread in the base).
Product cover_screws(bool headless) {
  Product p{headless ? "cover-screws-headless" : "cover-screws", {}};
  const std::vector<double> xs = {-50, -42, -28, 28, 42, 50}, ys = {-40, -32, -18, 18, 32, 40};
  Part base;
  base.name = "base";
  base.init(xs, ys, {0, 8, 20}, {round(24, headless ? 1.6 : 2)});
  base.fill(3);
  Part cover;
  cover.name = "cover";
  cover.init(xs, ys, {20, 23, 26}, {headless ? round(24, 2) : round(28, 2.4), round(28, 3.9)});
  cover.fill(7);
  for (int i : {1, 3})
    for (int j : {1, 3}) {
      base.at(i, j, 1) = 2;
      cover.at(i, j, 0) = 6;
      cover.at(i, j, 1) = headless ? 6 : 4;
    }
  p.parts.push_back(base);
  p.parts.push_back(cover);
  const double sx[4] = {-35, 35, -35, 35}, sy[4] = {-25, -25, 25, 25};
  for (int k = 0; k < 4; ++k) {
    std::string name = "body_" + std::to_string(k + 1);
    if (headless) p.parts.push_back(stepped(name, sx[k], sy[k], 10, {{26, round(20, 2)}}, 5));
    else p.parts.push_back(stepped(name, sx[k], sy[k], 10, {{23, round(20, 2)}, {26, round(28, 3.5)}}, 5));
  }
  return p;
}

// ---------------------------------------------------------------- square nuts under a bracket

// A plate 120 x 70 x 6 (z 0-6); two L-brackets on it: a foot 30 x 70 x 6 (z 6-12, x -50..-20 and
// 20..50) and an upright 6 thick up to z 50 on the inner edge of the foot, with a notch 14 wide (y -7..7)
// from z 30 up; a square bar 52 x 14 x 10 (the rod, z 30-40) lies in both notches. Each foot is bolted to
// the plate by three M6 hex bolts at x = +-40, y = -25, 0, 25 (heads z 12-17, tips z -2.5), each held by
// a square nut under the plate: a 20 x 15 x 3 mm plate (z -3..0) with a hole of 24 facets, the 15 mm
// flats facing +-Y. `named`: the parts are named plate, bracket_1, ..., bolt_k, nut_k (a STEP AP214
// export); else solid_1 .. solid_16 in the same order (an AP203 export, whose names are lost).
Product square_nuts(bool named) {
  Product p{named ? "square-nuts" : "square-nuts-unnamed", {}};
  const std::vector<double> ys = {-35, -32, -18, -7, 7, 18, 32, 35};
  Part plate;
  plate.name = "plate";
  plate.init({-60, -47, -33, 33, 47, 60}, ys, {0, 6}, {kClear});
  plate.fill(3);
  for (int i : {1, 3})
    for (int j : {1, 3, 5}) plate.at(i, j, 0) = 2;
  p.parts.push_back(plate);
  for (int b = 0; b < 2; ++b) {
    Part br;
    br.name = "bracket_" + std::to_string(b + 1);
    if (b == 0) br.init({-50, -47, -33, -26, -20}, ys, {6, 12, 30, 50}, {kClear});
    else br.init({20, 26, 33, 47, 50}, ys, {6, 12, 30, 50}, {kClear});
    const int hole = b == 0 ? 1 : 2, up = b == 0 ? 3 : 0;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 7; ++j) {
        br.at(i, j, 0) = (i == hole && (j == 1 || j == 3 || j == 5)) ? 2 : 3;
        br.at(i, j, 1) = i == up ? 3 : 0;
        br.at(i, j, 2) = i == up && j != 3 ? 3 : 0;   // the notch
      }
    p.parts.push_back(br);
  }
  p.parts.push_back(samples::box("rod", -26, 26, -7, 7, 30, 40));
  int k = 0;
  for (double x : {-40.0, 40.0})
    for (double y : {-25.0, 0.0, 25.0}) {
      std::string n = std::to_string(++k);
      p.parts.push_back(bolt("bolt_" + n, x, y, -2.5, 12));
      Part nut;
      nut.name = "nut_" + n;
      nut.init({x - 10, x + 10}, {y - 7.5, y + 7.5}, {-3, 0}, {kNutHole});
      nut.at(0, 0, 0) = 2;
      p.parts.push_back(nut);
    }
  if (!named)
    for (std::size_t q = 0; q < p.parts.size(); ++q) p.parts[q].name = "solid_" + std::to_string(q + 1);
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  auto make = [] { return std::vector<Product>{captive_nuts(), nut_seats(), slide_in_bracket(), wood_screws(), bolts_and_nuts(), cover_screws(false),
                                     cover_screws(true), square_nuts(true), square_nuts(false), bolted_washers(true),
                                     bolted_washers(false)}; };
  return samples::sample_main(argc, argv, "asmplan-make-fastener-samples",
                              "the fastener samples (captive-nuts, nut-seats, slide-in-bracket, wood-screws,\n"
                              "bolts-and-nuts, cover-screws, cover-screws-headless, square-nuts, square-nuts-unnamed,\n"
                              "bolted-washers, bolted-washers-unnamed) as ", make);
}
