// asmplan-generate-product: a large synthetic product for benchmarks: a grid of finely tessellated
// blocks standing side by side on a base plate (face contacts between neighbours), every fourth block
// with a blind hole holding a tight polygonal peg. Exact meshes from cellmesh.h, one binary STL per part.
// `--layout wall`: instead a wall of N bricks (40 x 20 x 20 mm) stacked in a box of nx x ny x nz without
// a bond (512: 8 x 8 x 8), every face subdivided alike so that neighbours share grid lines: 1344 pairs
// share a face, 3724 more touch only along an edge or at a corner (DESIGN.md). Right answer: complete;
// the bricks come off one by one along +Z from the top layer down (and any brick whose +Z neighbour is
// gone is free along +Z), so every brick but one is removed along an axis.
#include "samples/cellmesh.h"
#include "samples/generated_product.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

using cellmesh::Part;
using cellmesh::Polygon;

namespace {

std::vector<double> lines(double a, double b, int n) {
  std::vector<double> v;
  for (int i = 0; i <= n; ++i) v.push_back(a + (b - a) * i / n);
  return v;
}

// A block [x0, x0+s]^2 x [0, s] subdivided into k cells per axis; with a hole, the central column is
// one wider cell holding a blind hole (polygon `hole`) over the upper half.
Part block(const std::string& name, double x0, double y0, double z0, double s, int k, const Polygon* hole) {
  Part p;
  p.name = name;
  std::vector<double> xs, ys, zs = lines(z0, z0 + s, 2 * ((k + 1) / 2));
  if (hole) {
    int side = std::max(1, k / 3);
    double c0 = 0.35 * s, c1 = 0.65 * s;
    auto axis = [&](double o) {
      std::vector<double> v = lines(o, o + c0, side);
      std::vector<double> w = lines(o + c1, o + s, side);
      v.insert(v.end(), w.begin(), w.end());
      return v;
    };
    xs = axis(x0);
    ys = axis(y0);
    p.init(xs, ys, zs, {*hole});
    p.fill(3);
    int ci = side, cj = side;
    for (int kk = p.nz() / 2; kk < p.nz(); ++kk) p.at(ci, cj, kk) = 2;
  } else {
    p.init(lines(x0, x0 + s, k), lines(y0, y0 + s, k), zs);
    p.fill(1);
  }
  return p;
}

// The wall: bricks of 40 x 20 x 20 in an nx x ny x nz box (nx ny nz >= n, the last layer cut short),
// faces subdivided into k cells per 20 mm; every brick is a plain box with exact, shared grid lines.
int write_wall(const std::string& out, int n, long triangles, const std::string& expected) {
  int nz = std::max(1, static_cast<int>(std::lround(std::cbrt(double(n)))));
  int ny = nz, nx = (n + ny * nz - 1) / (ny * nz);
  const double bx = 40, b = 20;
  // A brick has 4 (2 k k + k k + 2 k k) = 20 k^2 triangles.
  int k = std::max(1, static_cast<int>(std::lround(std::sqrt(double(triangles) / (20.0 * n)))));
  generated::ProductDir dir(out);
  int made = 0;
  for (int z = 0; z < nz && made < n; ++z)
    for (int y = 0; y < ny && made < n; ++y)
      for (int x = 0; x < nx && made < n; ++x, ++made) {
        Part p;
        char name[40];
        std::snprintf(name, sizeof name, "brick_%d_%d_%d", x + 1, y + 1, z + 1);
        p.name = name;
        p.init(lines(x * bx, (x + 1) * bx, 2 * k), lines(y * b, (y + 1) * b, k), lines(z * b, (z + 1) * b, k));
        p.fill(1);
        dir.add(p.name, cellmesh::mesh(p));
      }
  dir.finish("brick wall " + std::to_string(n) + " parts", expected);   // expected: bottom layer first, along -Z
  std::fprintf(stderr, "asmplan-generate-product: wall of %d bricks (%d x %d x %d), %ld triangles in %s\n", n, nx, ny, nz,
               dir.triangles, out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  int parts = 500;
  long triangles = 2000000;
  std::string layout = "grid";
  std::string expected;
  CLI::App app{
      "asmplan-generate-product: write a large synthetic product for benchmarks.\n\n"
      "OUTDIR/product.json plus one binary STL per part: a square grid of blocks (20 mm cubes, their faces\n"
      "subdivided to reach the triangle budget) side by side on a base plate, every fourth block holding a\n"
      "tight 64-gon peg in a blind hole. Contacts are exact (shared grid lines, identical polygons).\n"
      "--layout wall: a wall of N bricks 40 x 20 x 20 mm stacked without a bond (512: 8 x 8 x 8).\n\n"
      "Example:\n  asmplan-generate-product /tmp/big --parts 500 --triangles 2000000\n"
      "  asmplan-generate-product /tmp/wall --layout wall --parts 512 --triangles 2000000"};
  auto options = [&](CLI::App& a) {
    generated::add_size_options(a, parts, 3, triangles);
    a.add_option("--layout", layout, "grid (blocks and pegs on a plate, the default) or wall (stacked bricks)")
        ->check(CLI::IsMember({"grid", "wall"}));
  };
  return generated::generator_main(argc, argv, app, "asmplan-generate-product", out, expected,
                                   "wall: also write the hand-derived plan (plan.json format) to this file", options, [&] {
    if (layout == "wall") return write_wall(out, parts, triangles, expected);
    // parts = 1 plate + blocks + pegs, pegs = ceil(blocks / 4).
    int blocks = std::max(1, static_cast<int>(std::floor((parts - 1) * 4.0 / 5.0)));
    int pegs = parts - 1 - blocks;
    if (pegs > (blocks + 3) / 4) { blocks += pegs - (blocks + 3) / 4; pegs = parts - 1 - blocks; }
    const double s = 20;
    const Polygon hole{64, 0.1 * s, 0};
    const int peg_layers = 8;
    long peg_tris = pegs * (2L * 64 * peg_layers + 2 * 62);
    int g = static_cast<int>(std::ceil(std::sqrt(double(blocks))));
    // About 12 k^2 triangles per block and 4 (g k)^2 for the plate (top and bottom subdivided).
    double budget = std::max(1000.0, double(triangles - peg_tris));
    int k = std::max(1, static_cast<int>(std::lround(std::sqrt(budget / (12.0 * blocks + 4.0 * g * g)))));
    generated::ProductDir dir(out);
    auto emit = [&](const Part& p) { dir.add(p.name, cellmesh::mesh(p)); };
    // The base plate under the whole grid, subdivided like the blocks' bottoms so contacts are clean.
    {
      Part plate;
      plate.name = "plate";
      plate.init(lines(0, g * s, g * k), lines(0, g * s, g * k), {-5, 0});
      plate.fill(1);
      emit(plate);
    }
    int placed_pegs = 0;
    for (int b = 0; b < blocks; ++b) {
      int i = b % g, j = b / g;
      bool with_peg = (b % 4 == 0) && placed_pegs < pegs;
      char name[32];
      std::snprintf(name, sizeof name, "block_%04d", b + 1);
      emit(block(name, i * s, j * s, 0, s, k, with_peg ? &hole : nullptr));
      if (with_peg) {
        Part peg;
        std::snprintf(name, sizeof name, "peg_%04d", placed_pegs + 1);
        peg.name = name;
        double cx = i * s + 0.5 * s, cy = j * s + 0.5 * s;
        std::vector<double> zs = lines(s / 2, s * 1.5, peg_layers);
        peg.init({cx - 0.15 * s, cx + 0.15 * s}, {cy - 0.15 * s, cy + 0.15 * s}, zs, {hole});
        peg.fill(1);
        // The hole floor is at the middle layer line of the block: the peg stands on it.
        emit(peg);
        ++placed_pegs;
      }
    }
    dir.finish("synthetic grid " + std::to_string(dir.parts.size()) + " parts", "");   // no expected plan
    std::fprintf(stderr, "asmplan-generate-product: %zu parts (%d blocks, %d pegs, plate), %ld triangles in %s\n",
                 dir.parts.size(), blocks, placed_pegs, dir.triangles, out.c_str());
    return 0;
  });
}
