// asmplan-make-samples: writes the sample products of samples/ (product.json + binary STL per part),
// built with the exact ring-voxel mesher of cellmesh.h so that contacts are clean and the right answers
// can be derived by hand (samples/README.md). The generated files are checked in; rerun after edits:
//   build/bin/asmplan-make-samples samples
#include "samples/cellmesh.h"
#include "samples/sample_product.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <vector>

using cellmesh::Part;
using cellmesh::Polygon;
using json = nlohmann::json;

namespace {

using samples::box;
using samples::Product;
using samples::stepped;
using samples::write_product;

// A voxel part on a uniform grid of pitch h starting at (ox, oy, oz): `solid(i, j, k)` says which cells.
Part voxels(const std::string& name, int nx, int ny, int nz, double h, double ox, double oy, double oz,
            const std::function<bool(int, int, int)>& solid) {
  std::vector<double> xs, ys, zs;
  for (int i = 0; i <= nx; ++i) xs.push_back(ox + h * i);
  for (int j = 0; j <= ny; ++j) ys.push_back(oy + h * j);
  for (int k = 0; k <= nz; ++k) zs.push_back(oz + h * k);
  Part p;
  p.name = name;
  p.init(xs, ys, zs);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) p.at(i, j, k) = solid(i, j, k) ? 1u : 0u;
  return p;
}

const double kPi = 3.14159265358979323846;
Polygon round16(double r) { return {16, r, 0}; }
Polygon hex(double circumradius) { return {6, circumradius, kPi / 6}; }

// ---------------------------------------------------------------- the products

Product stack() {
  Product p{"stack", {}};
  p.parts.push_back(box("block_1", -40, 40, -30, 30, 0, 20));
  p.parts.push_back(box("block_2", -35, 35, -25, 25, 20, 35));
  p.parts.push_back(box("block_3", -30, 30, -20, 20, 35, 50));
  p.parts.push_back(box("block_4", -20, 20, -15, 15, 50, 60));
  return p;
}

Product peg() {
  Product p{"peg", {}};
  Polygon g{24, 5, 0};
  Part block;
  block.name = "block";
  block.init({-20, 20}, {-20, 20}, {0, 10, 30}, {g});
  block.at(0, 0, 0) = 3;  // solid
  block.at(0, 0, 1) = 2;  // the blind hole: only the region outside the polygon is solid
  p.parts.push_back(block);
  Part pg;
  pg.name = "peg";
  pg.init({-20, 20}, {-20, 20}, {10, 50}, {g});
  pg.at(0, 0, 0) = 1;
  p.parts.push_back(pg);
  return p;
}

// Figure 1a of the paper in 3D: the frame is a cup; the two inner parts fill its cavity and hook into
// each other (each lies on top of the other in one column), so neither leaves alone, but together they
// slide out upwards; apart, inner_b leaves inner_c along -Y.
Product interlock() {
  Product p{"interlock", {}};
  const double h = 10;
  // Cavity cells: x 0..2, y 0..1, z 0..2 in the inner grid; the frame grid is one cell larger around.
  p.parts.push_back(voxels("frame", 5, 4, 4, h, -10, -10, -10, [](int i, int j, int k) {
    bool cavity = i >= 1 && i <= 3 && j >= 1 && j <= 2 && k >= 1;
    return !cavity;
  }));
  auto inner_b = [](int x, int y, int z) {
    if (x == 0) return z >= 1;
    if (x == 2) return z == 0;
    return y == 0;
  };
  p.parts.push_back(voxels("inner_b", 3, 2, 3, h, 0, 0, 0, inner_b));
  p.parts.push_back(voxels("inner_c", 3, 2, 3, h, 0, 0, 0, [&](int x, int y, int z) { return !inner_b(x, y, z); }));
  return p;
}

// A content block sealed inside a closed box: one part with an internal void.
Product enclosed() {
  Product p{"enclosed", {}};
  p.parts.push_back(voxels("box", 5, 5, 5, 10, 0, 0, 0, [](int i, int j, int k) {
    return !(i >= 1 && i <= 3 && j >= 1 && j <= 3 && k >= 1 && k <= 3);
  }));
  p.parts.push_back(box("content", 10, 30, 10, 30, 10, 30));
  return p;
}

// Base 80 x 60 x 20 with four blind M4 holes at (+-30, +-20), a 6 mm cover with clearance holes, and
// four screws (shaft r 2, head r 3.5, 4 high) resting on the cover.
const double kHoleX[4] = {-30, 30, -30, 30}, kHoleY[4] = {-20, -20, 20, 20};

Part bolted_base() {
  Part b;
  b.name = "base";
  b.init({-40, -20, 20, 40}, {-30, -10, 10, 30}, {0, 8, 20}, {round16(2)});
  b.fill(3);
  for (int i : {0, 2})
    for (int j : {0, 2}) b.at(i, j, 1) = 2;
  return b;
}

Part plate_with_holes(const std::string& name, double z0, double z1, const std::vector<Polygon>& rings,
                      std::uint32_t hole_mask, std::vector<std::pair<int, int>> holes = {{0, 0}, {2, 0}, {0, 2}, {2, 2}}) {
  Part c;
  c.name = name;
  c.init({-40, -20, 20, 40}, {-30, -10, 10, 30}, {z0, z1}, rings);
  c.fill(c.full());
  for (auto [i, j] : holes) c.at(i, j, 0) = hole_mask;
  return c;
}

json fastener_json(const std::string& head, const std::string& tool, int n = 4) {
  json fs = json::array(), targets = json::array();
  for (int k = 1; k <= n; ++k) {
    std::string s = "screw_" + std::to_string(k);
    fs.push_back({{"part", s}, {"fastens", {"cover", "base"}}, {"tool", tool}, {"head", head}, {"size", 4}});
    targets.push_back(s);
  }
  return {{"fasteners", fs}, {"tools", json::array({{{"tool", tool}, {"targets", targets}}})},
          {"rules", {{"base_part", "base"}}}};
}

// The base, the 6 mm cover with clearance holes (r 2.5) and four screws: shaft r 2 from z 10 to 26, the
// polygon `head` on the cover up to z `head_top`.
Product base_cover_screws(const std::string& name, double head_top, const Polygon& head) {
  Product p{name, {}};
  p.parts.push_back(bolted_base());
  p.parts.push_back(plate_with_holes("cover", 20, 26, {round16(2.5)}, 2));
  for (int k = 0; k < 4; ++k)
    p.parts.push_back(stepped("screw_" + std::to_string(k + 1), kHoleX[k], kHoleY[k], 10,
                              {{26, round16(2)}, {head_top, head}}, 5));
  return p;
}

Product bolted() {
  Product p = base_cover_screws("bolted", 30, round16(3.5));
  p.extra = fastener_json("hex_socket", "hex-key-3");
  return p;
}

// Hex-head screws (across corners 8.08 mm: circumradius 4.04) driven by a socket wrench; a lid 4 mm
// thick lies on the cover around screw_1 with a hole of inradius 4.44 mm (0.4 mm around the head's
// corners): the screw passes through the lid, a socket around the head does not.
const double kHexR = 7 / std::sqrt(3.0);  // M4: 7 mm across flats
const double kPocketR = (kHexR + 0.4) / std::cos(kPi / 16);
const double kHexH = 5;  // taller than ISO 4017 (2.8), so a socket of depth 0.6 s = 4.2 stays off the cover

Product bolted_covered() {
  Product p = base_cover_screws("bolted-covered", 26 + kHexH, hex(kHexR));
  Part lid;
  lid.name = "lid";
  lid.init({-40, -20}, {-30, -10}, {26, 26 + kHexH}, {round16(kPocketR)});
  lid.at(0, 0, 0) = 2;
  p.parts.push_back(lid);
  p.extra = fastener_json("hex", "socket-7");
  return p;
}

// As bolted-covered, but the cover is 10 mm thick and screw_1 sits in a counterbore of the cover
// (inradius 4.44 mm, 4 mm deep): no order lets a socket reach its head.
Product bolted_blocked() {
  Product p{"bolted-blocked", {}};
  p.parts.push_back(bolted_base());
  Part c;
  c.name = "cover";
  c.init({-40, -20, 20, 40}, {-30, -10, 10, 30}, {20, 30 - kHexH, 30}, {round16(2.5), round16(kPocketR)});
  // Regions: 0 inside r 2.5 (the clearance hole), 1 between r 2.5 and the counterbore, 2 outside.
  // Hole cells are 6 (regions 1, 2); the counterbore layer of screw_1 is 4 (region 2 only).
  c.fill(7);
  for (int i : {0, 2})
    for (int j : {0, 2}) {
      c.at(i, j, 0) = 6;
      c.at(i, j, 1) = (i == 0 && j == 0) ? 4 : 6;
    }
  p.parts.push_back(c);
  for (int k = 0; k < 4; ++k) {
    double top = k == 0 ? 30 - kHexH : 30;  // screw_1's head sits in the counterbore
    p.parts.push_back(stepped("screw_" + std::to_string(k + 1), kHoleX[k], kHoleY[k], 10,
                              {{top, round16(2)}, {top + kHexH, hex(kHexR)}}, 5));
  }
  p.extra = fastener_json("hex", "socket-7");
  return p;
}

// An L bracket bolted to a plate by two M8 hex bolts with nuts under the plate; no manifest
// annotations: the fasteners are to be detected by name (bolt_N, nut_N).
Product bracket() {
  Product p{"bracket", {}};
  Polygon clear = round16(4.5), shaft = round16(4), head = hex(13 / std::sqrt(3.0));  // M8: 13 across flats
  Part plate;
  plate.name = "plate";
  plate.init({-50, -25, -5, 5, 25, 50}, {-30, -13, 7, 30}, {0, 8}, {clear});
  plate.fill(3);
  plate.at(1, 1, 0) = 2;
  plate.at(3, 1, 0) = 2;
  p.parts.push_back(plate);
  Part br;
  br.name = "bracket";
  br.init({-30, -25, -5, 5, 25, 30}, {-15, -13, 7, 9, 15}, {8, 14, 54}, {clear});
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j) {
      br.at(i, j, 0) = 3;
      br.at(i, j, 1) = j == 3 ? 3 : 0;
    }
  br.at(1, 1, 0) = 2;
  br.at(3, 1, 0) = 2;
  p.parts.push_back(br);
  const double bx[2] = {-15, 15};
  for (int k = 0; k < 2; ++k) {
    std::string n = std::to_string(k + 1);
    p.parts.push_back(stepped("bolt_" + n, bx[k], -3, -7, {{14, shaft}, {20, head}}, 10));
    Part nut;
    nut.name = "nut_" + n;
    nut.init({bx[k] - 10, bx[k] + 10}, {-13, 7}, {-6, 0}, {shaft, head});
    nut.at(0, 0, 0) = 2;
    p.parts.push_back(nut);
  }
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  return samples::sample_main(argc, argv, "asmplan-make-samples",
                              "the sample products (stack, peg, interlock, enclosed, bolted, bolted-covered,\n"
                              "bolted-blocked, bracket) as ", [] {
    return std::vector<Product>{stack(),  peg(),           interlock(),      enclosed(),
                                bolted(), bolted_covered(), bolted_blocked(), bracket()};
  });
}
