// The slider-lid products of the DFA questions (issue 25): a base with a channel closed by end stops, a slider
// in it, a lid screwed on top; sizes, the channel's axis, the slider's shape, the screws' count, heads and fit
// are parameters, so that the sample (samples/slider-lid) and the variants of tests/test_dfa.cpp share one maker.
#pragma once
#include "samples/sample_product.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace samples {

struct SliderLidSpec {
  std::string name = "slider-lid";
  double length = 80, width = 40, height = 15;    // the base, z from 0
  double floor = 5, hole_bottom = 3;              // the channel's floor, the blind holes' bottom (z)
  double channel = 30, channel_width = 12;        // the channel along X, centred; its end walls are the stops
  double slider = 25;                             // the slider's length (a box), against the -X stop
  bool puck = false;                              // a round slider (48-gon, touching both walls) instead
  double lid = 5;                                 // the lid's thickness
  int screws = 2;                                 // 2 (on y = 0) or 4 (at y = +-screw_y)
  double screw_x = 32, screw_y = 0;
  bool flush = false;                             // heads sunk in counterbores, flush with the lid (else round heads)
  double overlap = 0;                             // the shanks' radius beyond the holes' (modelled interference)
  bool along_y = false;                           // the whole product turned 90 degrees about Z
  bool annotated = true;                          // the manifest declares the screws and the base
};

namespace detail {

inline std::vector<double> cuts(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end(), [](double a, double b) { return std::abs(a - b) < 1e-9; }), v.end());
  return v;
}

// The screw axes of `s`.
inline std::vector<std::pair<double, double>> screw_axes(const SliderLidSpec& s) {
  std::vector<std::pair<double, double>> v;
  for (double x : {-s.screw_x, s.screw_x})
    for (double y : s.screws == 4 ? std::vector<double>{-s.screw_y, s.screw_y} : std::vector<double>{0}) v.push_back({x, y});
  return v;
}

// A plate over the grid of the screw cells (10 x 10 around each axis): `hole(k)` gives the layer k's mask in
// a screw cell, `solid(x, y, z)` whether a cell centre elsewhere is material.
template <class Hole, class Solid>
cellmesh::Part plate(const SliderLidSpec& s, const std::string& name, const std::vector<double>& zs,
                     const std::vector<cellmesh::Polygon>& rings, Hole hole, Solid solid) {
  std::vector<double> xs = {-s.length / 2, s.length / 2, -s.channel / 2, s.channel / 2},
                      ys = {-s.width / 2, s.width / 2, -s.channel_width / 2, s.channel_width / 2};
  for (auto [x, y] : screw_axes(s)) xs.push_back(x - 5), xs.push_back(x + 5), ys.push_back(y - 5), ys.push_back(y + 5);
  cellmesh::Part p;
  p.name = name;
  p.init(cuts(xs), cuts(ys), zs, rings);
  for (int i = 0; i < p.nx(); ++i)
    for (int j = 0; j < p.ny(); ++j)
      for (int k = 0; k < p.nz(); ++k) {
        double cx = (p.xs[i] + p.xs[i + 1]) / 2, cy = (p.ys[j] + p.ys[j + 1]) / 2, cz = (p.zs[k] + p.zs[k + 1]) / 2;
        bool screw_cell = false;
        for (auto [x, y] : screw_axes(s)) screw_cell = screw_cell || (std::abs(cx - x) < 1e-9 && std::abs(cy - y) < 1e-9);
        p.at(i, j, k) = screw_cell ? hole(k) : solid(cx, cy, cz) ? p.full() : 0;
      }
  return p;
}

// (x, y) -> (-y, x): a quarter turn about Z.
inline std::vector<cellmesh::Tri> turned(std::vector<cellmesh::Tri> t, bool turn) {
  if (turn)
    for (auto& tri : t)
      for (auto& v : tri) v = {-v.y, v.x, v.z};
  return t;
}

}  // namespace detail

// Expected (issue 25): N_min 3 when the slider has room to slide (base first; slider moves; lid must be
// separate: one piece with the base it would seal the slider in); the screws are fasteners.
inline MeshProduct slider_lid(const SliderLidSpec& s) {
  using cellmesh::Polygon;
  const Polygon hole{24, 3, 0}, shank{24, 3 + s.overlap, 0}, clear{28, 3.3, 0}, cbore{28, 4.8, 0}, head{28, 4.5, 0};
  const double top = s.height + s.lid, sunk = s.flush ? 3 : 0;
  std::vector<cellmesh::Part> parts;
  parts.push_back(detail::plate(s, "base", {0, s.hole_bottom, s.floor, s.height}, {hole},
                                [&](int k) { return k >= 1 ? 2u : 3u; },
                                [&](double x, double y, double z) {
                                  return !(z > s.floor && std::abs(x) < s.channel / 2 && std::abs(y) < s.channel_width / 2);
                                }));
  double x0 = -s.channel / 2, r = s.channel_width / 2 / std::cos(M_PI / 48);
  parts.push_back(s.puck ? stepped("slider", x0 + s.channel_width / 2, 0, s.floor, {{s.height, Polygon{48, r, M_PI / 48}}}, r * 1.01)
                         : box("slider", x0, x0 + s.slider, -s.channel_width / 2, s.channel_width / 2, s.floor, s.height));
  std::vector<double> lz = s.flush ? std::vector<double>{s.height, top - sunk, top} : std::vector<double>{s.height, top};
  parts.push_back(detail::plate(s, "lid", lz, s.flush ? std::vector<Polygon>{clear, cbore} : std::vector<Polygon>{clear},
                                [&](int k) { return s.flush ? (k == 0 ? 6u : 4u) : 2u; },
                                [](double, double, double) { return true; }));
  int n = 0;
  for (auto [x, y] : detail::screw_axes(s))
    parts.push_back(stepped("screw_" + std::to_string(++n), x, y, s.hole_bottom,
                            {{top - sunk, shank}, {top - sunk + 4 - (s.flush ? 1 : 0), head}}, 5));
  MeshProduct p{s.name, {}};
  for (const auto& part : parts) p.parts.push_back({part.name, detail::turned(cellmesh::mesh(part), s.along_y)});
  if (!s.annotated) return p;
  p.extra["rules"] = {{"base_part", "base"}};
  p.extra["fasteners"] = nlohmann::json::array();
  for (int k = 1; k <= n; ++k)
    p.extra["fasteners"].push_back({{"part", "screw_" + std::to_string(k)}, {"fastens", {"lid", "base"}}, {"head", "hex_socket"}, {"size", 6}});
  return p;
}

// The variants the DFA questions are checked on (tests/test_dfa.cpp), each with the N_min it must give:
// other sizes, the channel along Y, flush heads, no annotations (the screws found by name), a round slider,
// four screws modelled 0.1 mm into their holes, a slider with 0.3 mm of play (it does not move, so slider and
// lid can each be one piece with their neighbour: N_min 1).
struct SliderLidVariant {
  SliderLidSpec spec;
  int n_min;
  bool slider_moves;
};

inline std::vector<SliderLidVariant> slider_lid_variants() {
  std::vector<SliderLidVariant> v;
  SliderLidSpec y;
  y.name = "slider-lid-y-flush";
  y.length = 100, y.width = 50, y.height = 18, y.floor = 6, y.hole_bottom = 4;
  y.channel = 44, y.channel_width = 16, y.slider = 30, y.lid = 6, y.screw_x = 42;
  y.flush = true, y.along_y = true, y.annotated = false;
  v.push_back({y, 3, true});
  SliderLidSpec four;
  four.name = "slider-lid-puck-4-screws";
  four.length = 90, four.width = 60, four.channel = 40, four.channel_width = 14;
  four.puck = true, four.screws = 4, four.screw_x = 36, four.screw_y = 20, four.overlap = 0.1;
  v.push_back({four, 3, true});
  SliderLidSpec tight;
  tight.name = "slider-lid-tight";
  tight.slider = tight.channel - 0.3;
  v.push_back({tight, 1, false});
  return v;
}

}  // namespace samples
