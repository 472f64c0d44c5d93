// asmplan-make-motion-samples: writes the samples of issue 12 (motions beyond one translation; paper,
// sections 5 and 6) whose answers samples/README.md derives by hand: a slider in an L-shaped channel under
// a lid (it leaves by two translation legs), a bar under a slotted lid (a quarter turn about the vertical,
// then up through the slot) and a latch on a hinge pin under a keeper (it swings out, then lifts off the
// pin), exact, plus the latch tessellated like CAD (a 20-facet pin in a 36-facet hole, out of phase).
// No single translation removes the moving part of any of them. Meshes from cellmesh.h.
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

using samples::Product;
using samples::write_product;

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

}  // namespace

int main(int argc, char** argv) {
  const char* what = "the motion samples (l-channel, slotted-lid, hinge-latch, hinge-latch-cad) as\n";
  return samples::sample_main(argc, argv, "asmplan-make-motion-samples", what, [] {
    const double kPi = 3.14159265358979323846;
    // Exact: one 24-gon pin of circumradius 4 in a 24-gon hole of 4.3 (inradius 4.263), in phase.
    // CAD-like: a 20-facet pin in a 36-facet hole, half a facet out of phase.
    return std::vector<Product>{l_channel(), slotted_lid(), hinge_latch("hinge-latch", {24, 4, 0}, {24, 4.3, 0}),
                                hinge_latch("hinge-latch-cad", {20, 4, 0}, {36, 4.3, kPi / 36})};
  });
}
