// asmplan-make-motion-samples: writes the samples of issue 12 (motions beyond one translation; paper,
// sections 5 and 6) whose answers samples/README.md derives by hand: a slider in an L-shaped channel under
// a lid (it leaves by two translation legs), a bar under a slotted lid (a quarter turn about the vertical,
// then up through the slot) and a latch on a hinge pin under a keeper (it swings out, then lifts off the
// pin), exact, plus the latch tessellated like CAD (a 20-facet pin in a 36-facet hole, out of phase); and
// the products of issue 24, each housing one part: a bar in a frame under a slot (aligned, and the same
// product turned 30 degrees about a skew axis), a slider in an L-shaped tunnel, a cube shut in a box of
// six slabs (six closed shells, one part). No single translation removes the moving part of any of them.
// Meshes from cellmesh.h.
//   build/bin/asmplan-make-motion-samples samples
#include "samples/cellmesh.h"
#include "samples/sample_product.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

using cellmesh::Part;
using cellmesh::Polygon;
using json = nlohmann::json;

namespace {

using samples::MeshPart;
using samples::MeshProduct;
using samples::Product;

Part box(const std::string& name, std::vector<double> xs, std::vector<double> ys, std::vector<double> zs) {
  Part p;
  p.name = name;
  p.init(std::move(xs), std::move(ys), std::move(zs));
  p.fill(1);
  return p;
}

// The lid and the part under it form the required subassembly "housing" (paper, 8.4): the lid is put on
// (screwed, say) before the moving part goes in, so the lid never frees it.
json housing(const std::string& under, const std::string& lid) {
  return {{"subassemblies", {{{"name", "housing"}, {"parts", {under, lid}}}}}};
}

// ---------------------------------------------------------------- l-channel

// Base 80 x 60 x 20 (x -40..40, y -20..40, z 0..20) with a channel z 10..20: leg A along X (x -30..30,
// |y| <= 5) and leg B along Y (x 10..30, y 5..40, open at the face y = 40). Lid 80 x 60 x 6 on top
// (z 20..26). Slider 20 x 10 x 10 (x -30..-10, |y| <= 5, z 10..20) at the closed end of leg A: it fills
// the channel's section exactly (it slides along X in contact with the floor, both walls and the lid).
Product l_channel() {
  Product p{"l-channel", {}, housing("base", "lid")};
  Part base;
  base.name = "base";
  base.init({-40, -30, 10, 30, 40}, {-20, -5, 5, 40}, {0, 10, 20});
  base.fill(1);
  base.at(1, 1, 1) = 0;   // leg A
  base.at(2, 1, 1) = 0;   // the corner
  base.at(2, 2, 1) = 0;   // leg B, out to the face y = 40
  p.parts.push_back(base);
  p.parts.push_back(box("lid", {-40, 40}, {-20, 40}, {20, 26}));
  p.parts.push_back(box("slider", {-30, -10}, {-5, 5}, {10, 20}));
  return p;
}

// ---------------------------------------------------------------- slotted-lid

// Box 90 x 90 x 30 (|x|, |y| <= 45, z 0..30) with a cavity 70 x 70 x 20 (z 10..30, open at the top). Lid
// 90 x 90 x 6 (z 30..36) with a slot 62 x 12 along X (|x| <= 31, |y| <= 6). Bar 10 x 60 x 20 along Y
// (|x| <= 5, |y| <= 30, z 10..30) between the cavity floor and the lid, centred under the slot.
Product slotted_lid() {
  Product p{"slotted-lid", {}, housing("box", "lid")};
  Part b;
  b.name = "box";
  b.init({-45, -35, 35, 45}, {-45, -35, 35, 45}, {0, 10, 30});
  b.fill(1);
  b.at(1, 1, 1) = 0;   // the cavity
  p.parts.push_back(b);
  Part lid;
  lid.name = "lid";
  lid.init({-45, -31, 31, 45}, {-45, -6, 6, 45}, {30, 36});
  lid.fill(1);
  lid.at(1, 1, 0) = 0;   // the slot
  p.parts.push_back(lid);
  p.parts.push_back(box("bar", {-5, 5}, {-30, 30}, {10, 30}));
  return p;
}

// ---------------------------------------------------------------- hinge-latch

// Base 85 x 40 x 10 (x -15..70, |y| <= 20, z 0..10) with a hinge pin on the Z axis (polygon `pin`,
// z 10..22) and a keeper: a post x 62..70, |y| <= 12, z 10..22 carrying an overhang x 50..70, |y| <= 12,
// z 16..22. Latch 68 x 16 x 6 (x -8..60, |y| <= 8, z 10..16) on the base with a hole (polygon `hole`)
// around the pin; its free end (x 50..60) lies under the overhang, touching it, 2 mm short of the post. The pin's vertices are clear of the hole's faces, so the latch turns about the pin.
Product hinge_latch(const std::string& name, Polygon pin, Polygon hole) {
  Product p{name, {}};
  Part base;
  base.name = "base";
  base.init({-15, -6, 6, 50, 62, 70}, {-20, -12, -6, 6, 12, 20}, {0, 10, 16, 22}, {pin});
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) {
      bool keeper_y = j >= 1 && j <= 3;
      base.at(i, j, 0) = 3;                                            // the plate
      if (i == 1 && j == 2) base.at(i, j, 1) = base.at(i, j, 2) = 1;   // the pin
      if (i == 4 && keeper_y) base.at(i, j, 1) = 3;                    // the post
      if (i >= 3 && keeper_y) base.at(i, j, 2) = 3;                    // the overhang
    }
  p.parts.push_back(base);
  Part latch;
  latch.name = "latch";
  latch.init({-8, -6, 6, 60}, {-8, -6, 6, 8}, {10, 16}, {hole});
  latch.fill(3);
  latch.at(1, 1, 0) = 2;   // the hole
  p.parts.push_back(latch);
  return p;
}

// ---------------------------------------------------------------- issue 24

MeshProduct meshed(const Product& p) {
  MeshProduct m{p.name, {}, p.extra};
  for (const auto& part : p.parts) m.parts.push_back({part.name, cellmesh::mesh(part)});
  return m;
}

// The product moved rigidly: turned by `deg` about the unit `axis` through `point` (Rodrigues).
MeshProduct turned(MeshProduct m, const std::string& name, cellmesh::P3 axis, double deg, cellmesh::P3 point) {
  double n = std::sqrt(axis.x * axis.x + axis.y * axis.y + axis.z * axis.z);
  double k[3] = {axis.x / n, axis.y / n, axis.z / n}, c = std::cos(deg * M_PI / 180), s = std::sin(deg * M_PI / 180);
  auto move = [&](cellmesh::P3& q) {
    double v[3] = {q.x - point.x, q.y - point.y, q.z - point.z}, kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
    double x[3] = {k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0]};
    double r[3];
    for (int i = 0; i < 3; ++i) r[i] = v[i] * c + x[i] * s + k[i] * kv * (1 - c);
    q = {r[0] + point.x, r[1] + point.y, r[2] + point.z};
  };
  for (auto& part : m.parts)
    for (auto& t : part.tris)
      for (auto& q : t) move(q);
  m.name = name;
  return m;
}

// Frame 100 x 100 x 36 (|x|, |y| <= 50, z 0..36), one part: a cavity 80 x 80 x 20 (z 10..30) closed by a
// top plate (z 30..36) with a slot 62 x 12 along X centred at (4, -3) (x -27..35, y -9..3). Bar 10 x 60 x
// 19.95 along Y centred under the slot (x -1..9, y -33..27, z 10..29.95): it rests on the floor 0.05 mm
// under the plate, off the frame's centre. Out: a quarter turn about the vertical through (4, -3) (the
// corners sweep radius 30.4, inside the cavity), then up through the slot.
Product slot_bar() {
  Product p{"slot-bar", {}};
  Part f;
  f.name = "frame";
  f.init({-50, -40, -27, -1, 9, 35, 40, 50}, {-50, -40, -33, -9, 3, 27, 40, 50}, {0, 10, 29.95, 30, 36});
  f.fill(1);
  for (int i = 1; i <= 5; ++i)
    for (int j = 1; j <= 5; ++j) f.at(i, j, 1) = f.at(i, j, 2) = 0;   // the cavity
  for (int i = 2; i <= 4; ++i) f.at(i, 3, 3) = 0;                      // the slot
  p.parts.push_back(f);
  p.parts.push_back(box("bar", {-1, 9}, {-33, 27}, {10, 29.95}));
  return p;
}

// Frame 80 x 60 x 30 (x -40..40, y -20..40, z 0..30), one part, with an L-shaped tunnel z 10..20: leg A
// along X (x -30..30, |y| <= 5), leg B along Y (x 10..30, y 5..40, open at the face y = 40). Slider 20 x 10
// x 10 (x -30..-10, |y| <= 5, z 10..20) at the closed end of leg A, filling the tunnel's section. Out: +X
// by 40 mm, then +Y past the face y = 40.
Product l_slider() {
  Product p{"l-slider", {}};
  Part f;
  f.name = "frame";
  f.init({-40, -30, -10, 10, 30, 40}, {-20, -5, 5, 40}, {0, 10, 20, 30});
  f.fill(1);
  for (int i = 1; i <= 3; ++i) f.at(i, 1, 1) = 0;   // leg A (the slider's cell included)
  f.at(3, 2, 1) = 0;                                // leg B
  p.parts.push_back(f);
  p.parts.push_back(box("slider", {-30, -10}, {-5, 5}, {10, 20}));
  return p;
}

// Box: six slabs 5 mm thick (outer 60 mm cube), each its own closed shell, touching face to face, as one
// part; cube 20 mm on the floor of the void (x, y 10..30, z 5..25). No motion frees it.
MeshProduct shut_box() {
  auto slab = [](double x0, double x1, double y0, double y1, double z0, double z1) {
    return cellmesh::mesh(box("slab", {x0, x1}, {y0, y1}, {z0, z1}));
  };
  std::vector<std::vector<cellmesh::Tri>> slabs = {
      slab(0, 60, 0, 60, 0, 5),  slab(0, 60, 0, 60, 55, 60), slab(0, 5, 0, 60, 5, 55),
      slab(55, 60, 0, 60, 5, 55), slab(5, 55, 0, 5, 5, 55),  slab(5, 55, 55, 60, 5, 55)};
  MeshPart b{"box", {}};
  for (const auto& s : slabs) b.tris.insert(b.tris.end(), s.begin(), s.end());
  return {"shut-box", {b, {"cube", cellmesh::mesh(box("cube", {10, 30}, {10, 30}, {5, 25}))}}};
}

}  // namespace

int main(int argc, char** argv) {
  const char* what =
      "the motion samples (l-channel, slotted-lid, hinge-latch, hinge-latch-cad, slot-bar, slot-bar-turned,\n"
      "l-slider, shut-box) as\n";
  return samples::sample_main(argc, argv, "asmplan-make-motion-samples", what, [] {
    const double kPi = 3.14159265358979323846;
    // Exact: one 24-gon pin of circumradius 4 in a 24-gon hole of 4.3 (inradius 4.263), in phase.
    // CAD-like: a 20-facet pin in a 36-facet hole, half a facet out of phase.
    std::vector<MeshProduct> out;
    for (const Product& p : {l_channel(), slotted_lid(), hinge_latch("hinge-latch", {24, 4, 0}, {24, 4.3, 0}),
                             hinge_latch("hinge-latch-cad", {20, 4, 0}, {36, 4.3, kPi / 36}), slot_bar(), l_slider()})
      out.push_back(meshed(p));
    // The slot and bar turned 30 degrees about a skew axis through a point off the origin.
    out.push_back(turned(meshed(slot_bar()), "slot-bar-turned", {1, 2, 2}, 30, {7, -4, 11}));
    out.push_back(shut_box());
    return out;
  });
}
