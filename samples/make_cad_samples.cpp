// asmplan-make-cad-samples: writes the samples tessellated like real CAD exports (samples/README.md,
// "Tessellated like CAD"): chamfered and filleted edges, curved mates tessellated with different facet
// counts on the two parts (so they interpenetrate by the chord error), as product.json + binary STL.
// Two meshers: stacks of horizontal rings (solids of layered convex sections, with pockets and holes)
// and extrusions of simple polygons. The generated files are checked in; rerun after edits:
//   build/bin/asmplan-make-cad-samples samples
#include "samples/cellmesh.h"
#include "samples/sample_product.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

using cellmesh::P3;
using cellmesh::Tri;

namespace {

constexpr double kPi = 3.14159265358979323846;
using V2 = std::array<double, 2>;
using Ring = std::vector<V2>;   // convex, counter-clockwise seen from +Z, star-shaped about the origin

// ------------------------------------------------------------------ rings
// A rectangle of half-sizes (hx, hy) centred on the origin whose corners are quarter circles of radius
// r > 0 tessellated into m segments (m = 1: a 45-degree chamfer of the vertical edge).
Ring rounded_rect(double hx, double hy, double r, int m) {
  Ring out;
  const double cx[4] = {hx - r, hx - r, -(hx - r), -(hx - r)}, cy[4] = {-(hy - r), hy - r, hy - r, -(hy - r)};
  for (int c = 0; c < 4; ++c)
    for (int t = 0; t <= m; ++t) {
      double a = (-0.5 + c * 0.5 + 0.5 * t / m) * kPi;
      out.push_back({cx[c] + r * std::cos(a), cy[c] + r * std::sin(a)});
    }
  return out;
}

// A regular n-gon inscribed in the circle of radius r (vertices on the circle, the first at angle phase).
Ring circle(double r, int n, double phase = 0) {
  Ring out;
  for (int k = 0; k < n; ++k) out.push_back({r * std::cos(phase + 2 * kPi * k / n), r * std::sin(phase + 2 * kPi * k / n)});
  return out;
}

// ------------------------------------------------------------------ stack mesher
// A solid of horizontal sections: level k has height z, an outer ring and optionally an inner ring (a
// hole or pocket). Consecutive levels at different heights are joined by bands (same vertex counts);
// at the same height the rings may change (a shoulder, a pocket floor): the difference is a flat face.
struct Level {
  double z;
  Ring outer, inner;   // inner empty: no hole at this level
};

void add(std::vector<Tri>& out, const V2& a, double za, const V2& b, double zb, const V2& c, double zc, bool up) {
  P3 A{a[0], a[1], za}, B{b[0], b[1], zb}, C{c[0], c[1], zc};
  out.push_back(up ? Tri{A, B, C} : Tri{A, C, B});
}

double angle_of(const V2& p) {
  double a = std::atan2(p[1], p[0]);
  return a < 0 ? a + 2 * kPi : a;
}

// The flat region between convex rings P (outside) and Q (inside, possibly empty: the whole of P) at
// height z, facing up or down. Rings of different vertex counts are stitched by angle.
void flat(std::vector<Tri>& out, const Ring& P, const Ring& Q, double z, bool up) {
  if (Q.empty()) {
    for (std::size_t k = 1; k + 1 < P.size(); ++k) add(out, P[0], z, P[k], z, P[k + 1], z, up);
    return;
  }
  auto start = [](const Ring& R) {
    std::size_t s = 0;
    for (std::size_t k = 1; k < R.size(); ++k)
      if (angle_of(R[k]) < angle_of(R[s])) s = k;
    return s;
  };
  std::size_t p0 = start(P), q0 = start(Q), n = P.size(), m = Q.size(), i = 0, j = 0;
  auto ang = [&](const Ring& R, std::size_t s, std::size_t k) {   // unwrapped angle of the k-th from s
    double a = angle_of(R[(s + k) % R.size()]), a0 = angle_of(R[s]);
    if (k > 0 && a <= a0) a += 2 * kPi;
    return k == R.size() ? a0 + 2 * kPi : a;
  };
  while (i < n || j < m) {
    const V2& pi = P[(p0 + i) % n];
    const V2& qj = Q[(q0 + j) % m];
    // By angle, unless that diagonal would cut through the inner ring (a vertex q of the convex ring Q is
    // seen from an outside point p iff p is outside one of the two edges at q).
    auto visible = [&](const V2& p, std::size_t qk) {
      const V2& q = Q[qk % m];
      const V2& a = Q[(qk + m - 1) % m];
      const V2& b = Q[(qk + 1) % m];
      auto outside = [&](const V2& u, const V2& v) { return (v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0]) <= 0; };
      return outside(a, q) || outside(q, b);
    };
    bool step_p = j == m || (i < n && ang(P, p0, i + 1) <= ang(Q, q0, j + 1));
    if (i < n && j < m) {
      if (step_p && !visible(P[(p0 + i + 1) % n], q0 + j)) step_p = false;
      else if (!step_p && !visible(pi, q0 + j + 1)) step_p = true;
    }
    if (step_p) {
      add(out, pi, z, P[(p0 + i + 1) % n], z, qj, z, up);
      ++i;
    } else {
      add(out, pi, z, Q[(q0 + j + 1) % m], z, qj, z, up);
      ++j;
    }
  }
}

// The band between ring R at z0 and ring S (same vertex count) at z1 > z0, facing out (or in, for holes).
void band(std::vector<Tri>& out, const Ring& R, double z0, const Ring& S, double z1, bool outward) {
  if (R.size() != S.size()) throw std::runtime_error("band: rings of different vertex counts");
  for (std::size_t k = 0; k < R.size(); ++k) {
    std::size_t l = (k + 1) % R.size();
    add(out, R[k], z0, R[l], z0, S[l], z1, outward);
    add(out, R[k], z0, S[l], z1, S[k], z1, outward);
  }
}

double ring_area(const Ring& R) {
  double a = 0;
  for (std::size_t k = 0; k < R.size(); ++k) {
    const V2& p = R[k];
    const V2& q = R[(k + 1) % R.size()];
    a += p[0] * q[1] - q[0] * p[1];
  }
  return 0.5 * a;
}

std::vector<Tri> stack_mesh(const std::vector<Level>& L, double ox = 0, double oy = 0) {
  std::vector<Tri> out;
  flat(out, L.front().outer, L.front().inner, L.front().z, false);
  for (std::size_t k = 0; k + 1 < L.size(); ++k) {
    const Level& a = L[k];
    const Level& b = L[k + 1];
    if (a.z == b.z) {   // flat faces where the section changes
      if (a.outer != b.outer) {
        bool shrink = ring_area(b.outer) < ring_area(a.outer);
        flat(out, shrink ? a.outer : b.outer, shrink ? b.outer : a.outer, a.z, shrink);
      }
      if (a.inner != b.inner) {
        if (a.inner.empty()) flat(out, b.inner, {}, a.z, true);         // a pocket's floor
        else if (b.inner.empty()) flat(out, a.inner, {}, a.z, false);   // a pocket's ceiling
        else {
          bool widen = ring_area(b.inner) > ring_area(a.inner);
          flat(out, widen ? b.inner : a.inner, widen ? a.inner : b.inner, a.z, widen);
        }
      }
      continue;
    }
    band(out, a.outer, a.z, b.outer, b.z, true);
    if (!a.inner.empty()) band(out, a.inner, a.z, b.inner, b.z, false);
  }
  flat(out, L.back().outer, L.back().inner, L.back().z, true);
  for (auto& t : out)
    for (auto& p : t) {
      p.x += ox;
      p.y += oy;
    }
  return out;
}

// ------------------------------------------------------------------ extrusion mesher
// The simple polygon `poly` (counter-clockwise in its (u, v) plane) extruded along axis w from w0 to w1,
// where (u, v, w) is a cyclic permutation of (x, y, z) given by `axis` (0: w = x, u = y, v = z; 1: w = y,
// u = z, v = x; 2: w = z, u = x, v = y). Caps by ear clipping.
std::vector<Tri> extrude(const std::vector<V2>& poly, int axis, double w0, double w1) {
  auto P = [&](const V2& q, double w) {
    double c[3];
    c[axis] = w;
    c[(axis + 1) % 3] = q[0];
    c[(axis + 2) % 3] = q[1];
    return P3{c[0], c[1], c[2]};
  };
  std::vector<Tri> out;
  std::size_t n = poly.size();
  for (std::size_t k = 0; k < n; ++k) {   // sides: (u, v) counter-clockwise, w the third axis: outward
    const V2& a = poly[k];
    const V2& b = poly[(k + 1) % n];
    out.push_back({P(a, w0), P(b, w0), P(b, w1)});
    out.push_back({P(a, w0), P(b, w1), P(a, w1)});
  }
  std::vector<std::size_t> idx(n);
  for (std::size_t k = 0; k < n; ++k) idx[k] = k;
  auto cross = [](const V2& o, const V2& a, const V2& b) { return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]); };
  while (idx.size() > 3) {
    bool cut = false;
    for (std::size_t k = 0; k < idx.size() && !cut; ++k) {
      const V2& a = poly[idx[(k + idx.size() - 1) % idx.size()]];
      const V2& b = poly[idx[k]];
      const V2& c = poly[idx[(k + 1) % idx.size()]];
      if (cross(a, b, c) <= 1e-12) continue;   // reflex or flat
      bool empty = true;
      for (std::size_t o : idx) {
        const V2& p = poly[o];
        if (&p == &a || &p == &b || &p == &c) continue;
        if (cross(a, b, p) >= 0 && cross(b, c, p) >= 0 && cross(c, a, p) >= 0) { empty = false; break; }
      }
      if (!empty) continue;
      out.push_back({P(a, w1), P(b, w1), P(c, w1)});   // top cap faces +w
      out.push_back({P(a, w0), P(c, w0), P(b, w0)});
      idx.erase(idx.begin() + static_cast<long>(k));
      cut = true;
    }
    if (!cut) throw std::runtime_error("extrude: ear clipping failed");
  }
  const V2 &a = poly[idx[0]], &b = poly[idx[1]], &c = poly[idx[2]];
  out.push_back({P(a, w1), P(b, w1), P(c, w1)});
  out.push_back({P(a, w0), P(c, w0), P(b, w0)});
  return out;
}

// A corner of a profile polygon rounded by an arc of radius r from angle a0 to a1 (radians, m segments)
// about (cx, cy), appended counter-clockwise.
void arc(std::vector<V2>& poly, double cx, double cy, double r, double a0, double a1, int m) {
  for (int t = 0; t <= m; ++t) {
    double a = a0 + (a1 - a0) * t / m;
    poly.push_back({cx + r * std::cos(a), cy + r * std::sin(a)});
  }
}

// ------------------------------------------------------------------ products
using Part = samples::MeshPart;
using Product = samples::MeshProduct;
using samples::write_product;

// Rings of a rounded rectangle (half-sizes hx, hy, corner radius rc, m segments) along a fillet of radius
// r between its walls and a flat end at height z_end (a pocket's floor, or a tenon's tip): from the end
// (offset inward by r) to the wall (offset 0), in `k` segments; `up` = the fillet rises from the end.
std::vector<Level> fillet_levels(double hx, double hy, double rc, int m, double r, double z_end, int k, bool pocket) {
  std::vector<Level> out;
  for (int t = 0; t <= k; ++t) {
    double a = 0.5 * kPi * t / k;               // 0 at the end, pi/2 at the wall
    double delta = r - r * std::sin(a), z = z_end + r - r * std::cos(a);
    Ring R = rounded_rect(hx - delta, hy - delta, rc - delta, m);
    out.push_back(pocket ? Level{z, {}, R} : Level{z, R, {}});
  }
  return out;
}

// A 60 x 40 x 30 block with a blind 20 x 10 mortise 20 deep (z 10-30): its vertical corners rounded r 2.5
// (6 segments), its floor filleted r 1.5 (6 segments), its entry chamfered 1 mm; the block's vertical
// edges rounded r 3 (4 segments), its top edges chamfered 1 mm. A 60 x 40 x 10 board (z 30-40) on it,
// whose tenon fills the mortise line to line down to its floor: the same nominal shape with other facets
// (corners 9 segments, tip fillet r 1.5 of 8 segments), so corners and fillets interpenetrate by their
// chord error (under 0.013 mm); the board's edges chamfered 1 mm, rounded r 3 (5 segments).
Product tenon() {
  Ring O = rounded_rect(30, 20, 3, 4), O1 = rounded_rect(29, 19, 2, 4);
  Ring M = rounded_rect(10, 5, 2.5, 6), M1 = rounded_rect(11, 6, 3.5, 6);
  std::vector<Level> block = {{0, O, {}}, {10, O, {}}};
  for (auto& l : fillet_levels(10, 5, 2.5, 6, 1.5, 10, 6, true)) block.push_back({l.z, O, l.inner});
  block.push_back({29, O, M});
  block.push_back({30, O1, M1});
  Ring T = rounded_rect(10, 5, 2.5, 9);
  Ring B = rounded_rect(30, 20, 3, 5), B1 = rounded_rect(29, 19, 2, 5);
  std::vector<Level> board = fillet_levels(10, 5, 2.5, 9, 1.5, 10, 8, false);
  for (const Level& l : std::vector<Level>{{30, T, {}}, {30, B1, {}}, {31, B, {}}, {39, B, {}}, {40, B1, {}}})
    board.push_back(l);
  return {"tenon", {{"block", stack_mesh(block)}, {"board", stack_mesh(board)}}};
}

// A 40 x 40 x 25 block with a through hole of radius 9.5 tessellated into 44 facets, and a pin of the same
// radius (line to line) tessellated into 87 facets, z 0-25, with a head of radius 14 (60 facets), z 25-30,
// resting on the block. The 87-gon pokes into the 44-gon's material by up to its sagitta,
// 9.5 (1 - cos(pi / 44)) = 0.024 mm, along the whole shank.
Product pin() {
  Ring S = rounded_rect(20, 20, 2, 4);
  std::vector<Level> block = {{0, S, circle(9.5, 44)}, {25, S, circle(9.5, 44)}};
  Ring P = circle(9.5, 87, 0.01), H = circle(14, 60);
  std::vector<Level> pin = {{0, P, {}}, {25, P, {}}, {25, H, {}}, {30, H, {}}};
  return {"pin", {{"block", stack_mesh(block)}, {"pin", stack_mesh(pin)}}};
}

// A cross-lap joint of two 100 x 20 x 20 beams (z 0-20): `beam_a` along X with a 20-wide notch from the
// top (x -10..10, z 10-20), `beam_b` along Y with a notch from the bottom (y -10..10, z 0-10); the notches'
// lips are chamfered 1 mm, the beams' top end edges rounded r 3 (a 5- and a 7-segment arc).
Product lap() {
  std::vector<V2> a = {{-50, 0}, {50, 0}};   // beam_a's profile in (x, z), extruded along y
  arc(a, 47, 17, 3, 0, kPi / 2, 5);
  a.insert(a.end(), {{11, 20}, {10, 19}, {10, 10}, {-10, 10}, {-10, 19}, {-11, 20}});
  arc(a, -47, 17, 3, kPi / 2, kPi, 5);
  // extrude() with axis 1 maps (u, v) = (z, x); build the profile in (x, z) and swap.
  std::vector<V2> a_zx;
  for (const auto& q : a) a_zx.push_back({q[1], q[0]});
  std::reverse(a_zx.begin(), a_zx.end());   // swapping the axes flips the orientation
  std::vector<V2> b = {{-50, 0}, {-11, 0}, {-10, 1}, {-10, 10}, {10, 10}, {10, 1}, {11, 0}, {50, 0}};   // (y, z)
  arc(b, 47, 17, 3, 0, kPi / 2, 7);
  arc(b, -47, 17, 3, kPi / 2, kPi, 7);
  return {"lap", {{"beam_a", extrude(a_zx, 1, -10, 10)}, {"beam_b", extrude(b, 0, -10, 10)}}};
}

}  // namespace

int main(int argc, char** argv) {
  const char* what = "the samples tessellated like CAD exports (tenon, pin, lap) as\n";
  return samples::sample_main(argc, argv, "asmplan-make-cad-samples", what, [] { return std::vector<Product>{tenon(), pin(), lap()}; });
}
