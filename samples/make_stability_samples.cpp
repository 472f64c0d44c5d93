// asmplan-make-stability-samples: writes the stability samples of samples/ (product.json + binary STL per
// part) whose answers samples/README.md derives by hand (issue 14, paper 8.3): a bridge (two posts on a
// slab, a beam across them), a long block on a small pedestal, a staircase of boxes and a ball on a plate.
// Boxes from cellmesh.h; the ball is a UV sphere whose lower pole touches the plate at one point.
//   build/bin/asmplan-make-stability-samples samples
#include "samples/cellmesh.h"
#include "samples/sample_product.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using cellmesh::Part;
using cellmesh::P3;
using cellmesh::Tri;

namespace {

const double kPi = 3.14159265358979323846;

using samples::box;
using samples::Product;
using samples::write_product;

// Slab 240 x 60 x 12 (z -12..0), posts 20 x 40 x 50 at x -90..-70 and 70..90, beam 200 x 40 x 12
// (z 50..62) across them. The slab is the largest part (172800 mm^3 > beam 96000 > post 40000): the base.
Product bridge() {
  Product p;
  p.name = "bridge";
  p.parts.push_back(box("slab", -120, 120, -30, 30, -12, 0));
  p.parts.push_back(box("post_left", -90, -70, -20, 20, 0, 50));
  p.parts.push_back(box("post_right", 70, 90, -20, 20, 0, 50));
  p.parts.push_back(box("beam", -100, 100, -20, 20, 50, 62));
  return p;
}

// Slab 300 x 80 x 10 (z -10..0), a pedestal 10 x 10 x 20 at the slab's centre, a block 200 x 20 x 10
// (z 20..30) from x -20 to 180 on it: the block's centre of mass (x = 80) is 75 mm beyond the pedestal.
Product pedestal() {
  Product p;
  p.name = "pedestal";
  p.parts.push_back(box("slab", -150, 150, -40, 40, -10, 0));
  p.parts.push_back(box("pedestal", -5, 5, -5, 5, 0, 20));
  p.parts.push_back(box("long_block", -20, 180, -10, 10, 20, 30));
  return p;
}

// Three boxes 60 x 40 x 20 stacked as a staircase, each 15 mm further along +X than the one under it.
Product staircase() {
  Product p;
  p.name = "staircase";
  for (int k = 0; k < 3; ++k)
    p.parts.push_back(box("box_" + std::to_string(k + 1), 15.0 * k, 60 + 15.0 * k, -20, 20, 20.0 * k, 20.0 * (k + 1)));
  return p;
}

// A UV sphere of radius r centred at (0, 0, r): `rings` latitude bands, `sides` longitudes, the poles on
// the Z axis (the lower one at the origin), counter-clockwise seen from outside.
std::vector<Tri> sphere(double r, int rings, int sides) {
  auto at = [&](int i, int j) {
    double th = kPi * i / rings, ph = 2 * kPi * j / sides;
    return P3{r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r - r * std::cos(th)};
  };
  std::vector<Tri> out;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < sides; ++j) {
      P3 a = at(i, j), b = at(i, j + 1), c = at(i + 1, j), d = at(i + 1, j + 1);
      if (i > 0) out.push_back({a, b, c});          // (a, b, c) has normal phi x z: outward
      if (i + 1 < rings) out.push_back({b, d, c});
    }
  return out;
}

// A plate 120 x 120 x 10 (z -10..0) and a ball of radius 20 resting on it, touching at its lower pole.
void ball(const std::filesystem::path& root) {
  Product p;
  p.name = "ball";
  p.parts.push_back(box("plate", -60, 60, -60, 60, -10, 0));
  write_product(root, p);   // the plate; then the ball's STL and its manifest entry
  std::filesystem::path dir = root / p.name;
  auto tris = sphere(20, 24, 48);
  cellmesh::write_stl((dir / "ball.stl").string(), tris, "ball");
  std::printf("  %-14s %6zu triangles\n", "ball", tris.size());
  nlohmann::json m = {{"name", p.name}, {"units", "mm"}, {"up", "+Z"},
                      {"parts", {{{"name", "plate"}, {"file", "plate.stl"}}, {{"name", "ball"}, {"file", "ball.stl"}}}}};
  std::ofstream(dir / "product.json") << m.dump(2) << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  // As samples::sample_main: --help/-h is a help request (exit 0), not a directory to write into.
  if (argc != 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::fprintf(stderr, "usage: asmplan-make-stability-samples SAMPLES_DIR\nWrites the stability samples (bridge, "
                         "pedestal, staircase, ball) as SAMPLES_DIR/<name>/product.json plus one binary STL per part.\n");
    return argc == 2 ? 0 : 64;
  }
  try {
    std::filesystem::path root = argv[1];
    write_product(root, bridge());
    write_product(root, pedestal());
    write_product(root, staircase());
    ball(root);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asmplan-make-stability-samples: %s\n", e.what());
    return 70;
  }
  return 0;
}
