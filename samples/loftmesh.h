// Closed meshes of lofted solids for the curved benchmark products: a solid is a stack of closed loops
// (polygons in horizontal planes, counter-clockwise seen from +Z, star-shaped about one vertical axis)
// for its outer surface and, optionally, another for its bore. Consecutive loops of a stack have the
// same vertex count and are joined by quads; the bottom and top caps join the outer and inner loop of
// that level by a zipper by angle (the counts may differ: a 44-gon bore in a 48-point square), or fan
// to the axis when there is no bore. Surfaces of revolution (pins, tubes, casings, fillets, chamfers)
// are loops of regular polygons along a profile (r, z); tiles are square loops with a polygonal bore.
// Every mesh is closed and outward oriented; the importer welds the shared vertices by position.
#pragma once
#include "samples/cellmesh.h"

#include <cmath>
#include <stdexcept>
#include <vector>

namespace loftmesh {

using cellmesh::P3;
using cellmesh::Tri;
using Loop = std::vector<P3>;

struct RZ { double r, z; };  // a profile point: radius about the axis, height (mm)

// Regular n-gon of circumradius r about (cx, cy) at height z, vertex 0 at angle `phase`.
inline Loop circle(double cx, double cy, int n, double r, double phase, double z) {
  Loop l;
  for (int k = 0; k < n; ++k) {
    double a = phase + 2 * M_PI * k / n;
    l.push_back({cx + r * std::cos(a), cy + r * std::sin(a), z});
  }
  return l;
}

// Square of half-width h about (cx, cy) at height z, m points per side, counter-clockwise from the
// corner (cx + h, cy - h).
inline Loop square(double cx, double cy, double h, int m, double z) {
  Loop l;
  const double c[4][2] = {{h, -h}, {h, h}, {-h, h}, {-h, -h}};
  for (int s = 0; s < 4; ++s)
    for (int k = 0; k < m; ++k) {
      double t = double(k) / m;
      const double* a = c[s];
      const double* b = c[(s + 1) % 4];
      l.push_back({cx + a[0] + t * (b[0] - a[0]), cy + a[1] + t * (b[1] - a[1]), z});
    }
  return l;
}

// Loops of a regular n-gon along a profile, bottom to top.
inline std::vector<Loop> revolve(double cx, double cy, int n, double phase, const std::vector<RZ>& prof) {
  std::vector<Loop> ls;
  for (const RZ& p : prof) ls.push_back(circle(cx, cy, n, p.r, phase, p.z));
  return ls;
}

// Profile helpers: `count` extra points from a to b (b included), straight.
inline void line_to(std::vector<RZ>& prof, RZ b, int count) {
  RZ a = prof.back();
  for (int k = 1; k <= count; ++k) {
    double t = double(k) / count;
    prof.push_back({a.r + t * (b.r - a.r), a.z + t * (b.z - a.z)});
  }
}
// A quarter-circle arc about centre c from angle a0 to a1 (radians, in the (r, z) plane), `count` points.
inline void arc_to(std::vector<RZ>& prof, RZ c, double rad, double a0, double a1, int count) {
  for (int k = 1; k <= count; ++k) {
    double a = a0 + (a1 - a0) * k / count;
    prof.push_back({c.r + rad * std::cos(a), c.z + rad * std::sin(a)});
  }
}

// Triangles joining loop `in` (inside) and loop `ou` (outside), both at the same height and star-shaped
// about (cx, cy), counter-clockwise seen from +Z (the cap faces up; flip it for a bottom cap).
inline std::vector<Tri> zipper(const Loop& in, const Loop& ou, double cx, double cy) {
  auto ang = [&](const P3& q) { return std::atan2(q.y - cy, q.x - cx); };
  const std::size_t n = in.size();
  std::vector<double> ai(n + 1);
  ai[0] = ang(in[0]);
  for (std::size_t k = 1; k <= n; ++k) {
    double step = std::fmod(ang(in[k % n]) - ang(in[k - 1]) + 4 * M_PI, 2 * M_PI);
    ai[k] = ai[k - 1] + step;
  }
  return cellmesh::zip(in, ou, ai, cx, cy, "loftmesh: cap triangulation folds over (bore too close to the outline?)");
}

// The closed solid between the outer loops and the inner loops (empty: no bore), both bottom to top
// with equal first and last heights. Loops of one stack share their vertex count.
inline std::vector<Tri> solid(const std::vector<Loop>& outer, const std::vector<Loop>& inner, double cx, double cy) {
  std::vector<Tri> out;
  auto walls = [&](const std::vector<Loop>& ls, bool outward) {
    for (std::size_t k = 0; k + 1 < ls.size(); ++k) {
      const Loop& lo = ls[k];
      const Loop& hi = ls[k + 1];
      if (lo.size() != hi.size()) throw std::runtime_error("loftmesh: loops of one stack differ in size");
      for (std::size_t q = 0; q < lo.size(); ++q) {
        std::size_t q1 = (q + 1) % lo.size();
        if (outward) cellmesh::quad(out, lo[q], lo[q1], hi[q1], hi[q]);
        else cellmesh::quad(out, lo[q1], lo[q], hi[q], hi[q1]);
      }
    }
  };
  walls(outer, true);
  walls(inner, false);
  auto cap = [&](const Loop& ou, const Loop* in, bool up) {
    std::vector<Tri> c;
    if (in) {
      c = zipper(*in, ou, cx, cy);
    } else {
      P3 centre{cx, cy, ou[0].z};
      for (std::size_t k = 0; k < ou.size(); ++k) c.push_back({centre, ou[k], ou[(k + 1) % ou.size()]});
    }
    for (auto& t : c) {
      if (!up) std::swap(t[1], t[2]);
      out.push_back(t);
    }
  };
  cap(outer.front(), inner.empty() ? nullptr : &inner.front(), false);
  cap(outer.back(), inner.empty() ? nullptr : &inner.back(), true);
  return out;
}

// Rigid placement of a triangle list: rotation by `angle` about the vertical axis through (ax, ay),
// then a translation.
inline void place(std::vector<Tri>& tris, double ax, double ay, double angle, double tx, double ty, double tz) {
  double c = std::cos(angle), s = std::sin(angle);
  for (auto& t : tris)
    for (auto& p : t) {
      double x = p.x - ax, y = p.y - ay;
      p = {ax + c * x - s * y + tx, ay + s * x + c * y + ty, p.z + tz};
    }
}

// Signed volume of a closed triangle list (positive: outward oriented).
inline double volume(const std::vector<Tri>& tris) {
  double v = 0;
  for (const auto& t : tris)
    v += t[0].x * (t[1].y * t[2].z - t[1].z * t[2].y) - t[0].y * (t[1].x * t[2].z - t[1].z * t[2].x) +
         t[0].z * (t[1].x * t[2].y - t[1].y * t[2].x);
  return v / 6;
}

// Turns a closed shell outward (flips every triangle when its signed volume is negative).
inline void orient(std::vector<Tri>& tris) {
  if (volume(tris) < 0)
    for (auto& t : tris) std::swap(t[1], t[2]);
}

// A closed prism over a strip: the plan-view outline left[0..K], right[K..0] (two polylines of equal
// length, the strip between them), from z0 to z1 in `layers` bands. Outward oriented.
inline std::vector<Tri> strip_prism(const std::vector<P3>& left, const std::vector<P3>& right, double z0, double z1,
                                    int layers) {
  std::vector<Tri> out;
  const std::size_t K = left.size();
  auto at = [](P3 p, double z) { return P3{p.x, p.y, z}; };
  for (std::size_t k = 0; k + 1 < K; ++k) {  // caps: quads across the strip
    cellmesh::quad(out, at(left[k], z1), at(left[k + 1], z1), at(right[k + 1], z1), at(right[k], z1));
    cellmesh::quad(out, at(left[k + 1], z0), at(left[k], z0), at(right[k], z0), at(right[k + 1], z0));
  }
  Loop ring;  // the outline: along left, back along right
  for (std::size_t k = 0; k < K; ++k) ring.push_back(left[k]);
  for (std::size_t k = K; k-- > 0;) ring.push_back(right[k]);
  for (int l = 0; l < layers; ++l) {
    double za = z0 + (z1 - z0) * l / layers, zb = z0 + (z1 - z0) * (l + 1) / layers;
    for (std::size_t q = 0; q < ring.size(); ++q) {
      std::size_t q1 = (q + 1) % ring.size();
      cellmesh::quad(out, at(ring[q], za), at(ring[q1], za), at(ring[q1], zb), at(ring[q], zb));
    }
  }
  orient(out);
  return out;
}

}  // namespace loftmesh
