// Triangle-triangle closest points (Ericson, Real-Time Collision Detection, 5.1.5 and 5.1.9), crossing
// tests and Sutherland-Hodgman clipping against planes, for the contact patches of section 4.3.
#include "geom/tri_geom.h"

#include <algorithm>
#include <cmath>

namespace asmplan::geom::detail {

Tri make_tri(const Vec3& a, const Vec3& b, const Vec3& c) {
  Tri t;
  t.p[0] = a;
  t.p[1] = b;
  t.p[2] = c;
  Vec3 n = (b - a).cross(c - a);
  double len = n.norm();
  // Degenerate when the area is negligible against the longest edge squared.
  double e2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  if (len > 1e-12 * e2 && len > 0) {
    t.n = n / len;
    t.area = 0.5 * len;
  } else {
    t.n = Vec3::Zero();
    t.area = 0;
  }
  return t;
}

Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 ab = b - a, ac = c - a, ap = p - a;
  double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  Vec3 bp = p - b;
  double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  Vec3 cp = p - c;
  double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

namespace {

double closest_segments(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2, Vec3& c1, Vec3& c2) {
  Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s, t;
  const double eps = 1e-300;
  if (a <= eps && e <= eps) {
    s = t = 0;
  } else if (a <= eps) {
    s = 0;
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    double c = d1.dot(r);
    if (e <= eps) {
      t = 0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-14 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  c1 = p1 + d1 * s;
  c2 = p2 + d2 * t;
  return (c1 - c2).squaredNorm();
}

// Segment pq against triangle t (boundary included). Returns true and the point when they cross.
bool segment_hits_triangle(const Vec3& p, const Vec3& q, const Tri& t, Vec3& at) {
  if (t.area == 0) return false;
  double dp = t.n.dot(p - t.p[0]), dq = t.n.dot(q - t.p[0]);
  if ((dp > 0 && dq > 0) || (dp < 0 && dq < 0)) return false;
  if (dp == dq) return false;  // in the plane: coplanar, not a crossing
  double u = dp / (dp - dq);
  Vec3 x = p + u * (q - p);
  // Inside test with edge functions (boundary included, relative slack for round-off).
  const double slack = -1e-12 * t.area;
  for (int k = 0; k < 3; ++k) {
    const Vec3& a = t.p[k];
    const Vec3& b = t.p[(k + 1) % 3];
    if ((b - a).cross(x - a).dot(t.n) < slack) return false;
  }
  at = x;
  return true;
}

}  // namespace

double tri_tri_distance(const Tri& s, const Tri& t, Vec3& ps, Vec3& pt) {
  double best = std::numeric_limits<double>::infinity();
  Vec3 c1, c2;
  for (int k = 0; k < 3; ++k) {
    c1 = closest_on_triangle(s.p[k], t.p[0], t.p[1], t.p[2]);
    double d = (c1 - s.p[k]).squaredNorm();
    if (d < best) { best = d; ps = s.p[k]; pt = c1; }
    c2 = closest_on_triangle(t.p[k], s.p[0], s.p[1], s.p[2]);
    d = (c2 - t.p[k]).squaredNorm();
    if (d < best) { best = d; ps = c2; pt = t.p[k]; }
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double d = closest_segments(s.p[i], s.p[(i + 1) % 3], t.p[j], t.p[(j + 1) % 3], c1, c2);
      if (d < best) { best = d; ps = c1; pt = c2; }
    }
  return std::sqrt(best);
}

bool tri_tri_crossing(const Tri& s, const Tri& t, Vec3& at) {
  Vec3 sum = Vec3::Zero(), x;
  int hits = 0;
  for (int k = 0; k < 3; ++k) {
    if (segment_hits_triangle(s.p[k], s.p[(k + 1) % 3], t, x)) { sum += x; ++hits; }
    if (segment_hits_triangle(t.p[k], t.p[(k + 1) % 3], s, x)) { sum += x; ++hits; }
  }
  if (hits == 0) return false;
  at = sum / hits;
  return true;
}

void clip(Poly& poly, const Vec3& m, double c) {
  if (poly.empty()) return;
  static thread_local Poly out;   // swapped with `poly`: buffers circulate, no allocation per clip
  out.clear();
  std::size_t n = poly.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3& a = poly[k];
    const Vec3& b = poly[(k + 1) % n];
    double da = m.dot(a) - c, db = m.dot(b) - c;
    if (da <= 0) out.push_back(a);
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) out.push_back(a + (da / (da - db)) * (b - a));
  }
  poly.swap(out);
}

void clip_to_prism(Poly& poly, const Tri& t, const Vec3& d, double shrink) {
  for (int k = 0; k < 3 && !poly.empty(); ++k) {
    const Vec3& a = t.p[k];
    const Vec3& b = t.p[(k + 1) % 3];
    const Vec3& o = t.p[(k + 2) % 3];
    Vec3 m = (b - a).cross(d);
    double len = m.norm();
    if (len == 0) { poly.clear(); return; }
    m /= len;
    if (m.dot(o - a) > 0) m = -m;   // outward side of the edge
    clip(poly, m, m.dot(a) - shrink);
  }
}

double projected_area(const Poly& poly, const Vec3& d) {
  Vec3 sum = Vec3::Zero();
  for (std::size_t k = 0; k < poly.size(); ++k) sum += poly[k].cross(poly[(k + 1) % poly.size()]);
  return 0.5 * std::fabs(sum.dot(d));
}

double depth_below(const Tri& s, const Tri& t, Vec3& deepest, double shrink) {
  Poly poly(s.p, s.p + 3);
  clip_to_prism(poly, t, t.n, shrink);
  double best = 0;
  double c = t.n.dot(t.p[0]);
  for (const auto& x : poly) {
    double h = c - t.n.dot(x);
    if (h > best) { best = h; deepest = x; }
  }
  return best;
}

bool on_boundary(const Tri& t, const Vec3& p, double eps) {
  for (int k = 0; k < 3; ++k) {
    Vec3 c1, c2;
    if (closest_segments(t.p[k], t.p[(k + 1) % 3], p, p, c1, c2) <= eps * eps) return true;
  }
  return false;
}

}  // namespace asmplan::geom::detail
