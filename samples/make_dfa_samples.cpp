// asmplan-make-dfa-samples: writes the DFA sample of samples/ (issue 25: the minimum-part questions from the
// geometry): slider-lid, a slider in a closed channel under a screwed lid. Rerun after edits:
//   build/bin/asmplan-make-dfa-samples samples
#include "samples/cellmesh.h"
#include "samples/sample_product.h"

#include <string>
#include <vector>

using cellmesh::Part;
using cellmesh::Polygon;
using samples::Product;

namespace {

// Base 80 x 40 x 15 (z 0-15) with a channel 30 x 12 x 10 (x -15..15, y -6..6, z 5-15) closed at both ends (the
// end stops) and two blind M6 holes (24-gon, radius 3, z 3-15) at x = -32 and 32; slider 25 x 12 x 10 in the
// channel against its -X end (5 mm to go along +X); lid 80 x 40 x 5 (z 15-20) with clearance holes (28-gon,
// radius 3.3); two screws: a shank of the holes' 24-gon from z 3 to the lid's top, a round head (28-gon,
// radius 4.5) z 20-24 on the lid. Expected N_min 3: base (first), slider (moves), lid (must be separate: one
// piece with the base it would seal the slider in); the screws are fasteners.
Product slider_lid() {
  const Polygon hole{24, 3, 0}, clear{28, 3.3, 0}, head{28, 4.5, 0};
  const std::vector<double> xs = {-40, -37, -27, -15, 15, 27, 37, 40}, ys = {-20, -6, -5, 5, 6, 20};
  Product p{"slider-lid", {}};
  Part base;
  base.name = "base";
  base.init(xs, ys, {0, 3, 5, 15}, {hole});
  base.fill(base.full());
  for (int j = 1; j <= 3; ++j) base.at(3, j, 2) = 0;   // the channel
  for (int i : {1, 5})
    for (int k : {1, 2}) base.at(i, 2, k) = 2;        // the holes: solid only outside the polygon
  p.parts.push_back(base);
  p.parts.push_back(samples::box("slider", -15, 10, -6, 6, 5, 15));
  Part lid;
  lid.name = "lid";
  lid.init(xs, ys, {15, 20}, {clear});
  lid.fill(lid.full());
  for (int i : {1, 5}) lid.at(i, 2, 0) = 2;
  p.parts.push_back(lid);
  for (int s = 0; s < 2; ++s)
    p.parts.push_back(samples::stepped("screw_" + std::to_string(s + 1), s == 0 ? -32 : 32, 0, 3,
                                       {{20, hole}, {24, head}}, 5));
  p.extra["rules"] = {{"base_part", "base"}};
  p.extra["fasteners"] = nlohmann::json::array();
  for (const char* n : {"screw_1", "screw_2"})
    p.extra["fasteners"].push_back({{"part", n}, {"fastens", {"lid", "base"}}, {"head", "hex_socket"}, {"size", 6}});
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  auto make = [] { return std::vector<Product>{slider_lid()}; };
  return samples::sample_main(argc, argv, "asmplan-make-dfa-samples", "the DFA sample (slider-lid) as ", make);
}
