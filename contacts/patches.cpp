// Contact patch building blocks (see patches.h; paper, 4.3): the touching part of a triangle on a face,
// planar hulls and their coverage, edge and point patches, the stable patch order, chord errors.
#include "contacts/patches.h"
#include "core/io.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace asmplan::contacts::detail {

using namespace geom::detail;

namespace {

// An orthonormal frame (u, v) of the plane orthogonal to unit n.
void plane_frame(const Vec3& n, Vec3& u, Vec3& v) {
  Vec3 h = std::fabs(n.x()) < 0.6 ? Vec3::UnitX() : (std::fabs(n.y()) < 0.6 ? Vec3::UnitY() : Vec3::UnitZ());
  u = n.cross(h).normalized();
  v = n.cross(u);
}

int type_rank(const std::string& t) { return t == "face" ? 0 : t == "edge" ? 1 : 2; }

bool patch_less(const Patch& x, const Patch& y) {
  if (type_rank(x.type) != type_rank(y.type)) return type_rank(x.type) < type_rank(y.type);
  for (int k = 0; k < 3; ++k) {
    double a = tidy(x.normal[k]), b = tidy(y.normal[k]);
    if (a != b) return a < b;
  }
  const Vec3 px = x.points.empty() ? Vec3::Zero() : x.points.front();
  const Vec3 py = y.points.empty() ? Vec3::Zero() : y.points.front();
  for (int k = 0; k < 3; ++k)
    if (tidy(px[k]) != tidy(py[k])) return tidy(px[k]) < tidy(py[k]);
  return x.area > y.area;
}

}  // namespace

bool strictly_inside(const Tri& t, const Vec3& p, double margin) {
  for (int k = 0; k < 3; ++k) {
    const Vec3& a = t.p[k];
    const Vec3& b = t.p[(k + 1) % 3];
    Vec3 e = b - a;
    double len = e.norm();
    if (len == 0) return false;
    if (e.cross(p - a).dot(t.n) / len <= margin) return false;
  }
  return true;
}

Poly near_part(const Tri& s, const Tri& t, double tol, double shrink) {
  Poly q(s.p, s.p + 3);
  clip_to_prism(q, t, t.n, shrink);
  double c = t.n.dot(t.p[0]);
  clip(q, t.n, c + tol);
  clip(q, -t.n, -(c - tol));
  if (q.empty()) return q;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& v : q) {
    lo = std::min(lo, t.n.dot(v) - c);
    hi = std::max(hi, t.n.dot(v) - c);
  }
  double nearest = (lo <= 0 && hi >= 0) ? 0.0 : std::min(std::fabs(lo), std::fabs(hi));
  double band = nearest + 0.01 * tol;
  clip(q, t.n, c + band);
  clip(q, -t.n, -(c - band));
  return q;
}

PlanarHull planar_hull(const Vec3& n, const std::vector<Vec3>& pts) {
  PlanarHull h;
  h.n = n;
  plane_frame(n, h.u, h.v);
  h.o = Vec3::Zero();
  for (const auto& p : pts) h.o += p;
  h.o /= static_cast<double>(pts.size());
  std::vector<Point2> p2;
  p2.reserve(pts.size());
  for (const auto& p : pts) p2.push_back({h.u.dot(p - h.o), h.v.dot(p - h.o)});
  h.hull = convex_hull_2d(p2);
  if (!h.hull.empty()) {
    h.lo = h.hi = h.hull.front();
    for (const auto& q : h.hull)
      for (int k = 0; k < 2; ++k) {
        h.lo[k] = std::min(h.lo[k], q[k]);
        h.hi[k] = std::max(h.hi[k], q[k]);
      }
  }
  return h;
}

bool covered(const PlanarHull& h, const Vec3& p, double tol) {
  Vec3 d = p - h.o;
  if (std::fabs(h.n.dot(d)) > 2 * tol) return false;
  Point2 q{h.u.dot(d), h.v.dot(d)};
  if (q[0] < h.lo[0] - 2 * tol || q[0] > h.hi[0] + 2 * tol || q[1] < h.lo[1] - 2 * tol || q[1] > h.hi[1] + 2 * tol)
    return false;
  return hull_distance(h.hull, q) <= 2 * tol;
}

Vec3 lift(const PlanarHull& h, const Point2& q) { return h.o + q[0] * h.u + q[1] * h.v; }

Patch feature_patch(const Vec3& n, const std::vector<Vec3>& pts, double tol) {
  PlanarHull h = planar_hull(n, pts);
  Patch p;
  p.normal = n;
  p.area = 0;
  double extent = 0;
  std::size_t ia = 0, ib = 0;
  for (std::size_t i = 0; i < h.hull.size(); ++i)
    for (std::size_t j = i + 1; j < h.hull.size(); ++j) {
      double d = std::hypot(h.hull[i][0] - h.hull[j][0], h.hull[i][1] - h.hull[j][1]);
      if (d > extent) { extent = d; ia = i; ib = j; }
    }
  if (extent <= 2 * tol) {
    p.type = "point";
    Point2 c{0, 0};
    for (const auto& q : h.hull) { c[0] += q[0]; c[1] += q[1]; }
    c[0] /= static_cast<double>(h.hull.size());
    c[1] /= static_cast<double>(h.hull.size());
    p.points.push_back(lift(h, c));
  } else if (hull_width(h.hull) <= 2 * tol) {
    p.type = "edge";
    p.points.push_back(lift(h, h.hull[std::min(ia, ib)]));
    p.points.push_back(lift(h, h.hull[std::max(ia, ib)]));
  } else {
    p.type = "edge";
    for (const auto& q : h.hull) p.points.push_back(lift(h, q));
  }
  return p;
}

void finish(std::vector<Patch>& patches) {
  for (auto& p : patches) {
    for (int k = 0; k < 3; ++k)
      if (std::fabs(p.normal[k]) < 1e-12) p.normal[k] = 0;
    p.normal.normalize();
    for (auto& v : p.points)
      for (int k = 0; k < 3; ++k)
        if (std::fabs(v[k]) < 1e-12) v[k] = 0;
  }
  std::sort(patches.begin(), patches.end(), patch_less);
}

std::vector<double> chord_errors(const Mesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> edges;
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t u = m.triangles[t][k], v = m.triangles[t][(k + 1) % 3];
      edges[{std::min(u, v), std::max(u, v)}].push_back(t);
    }
  std::vector<double> out(m.triangles.size(), 0.0);
  const double max_phi = 30.0 * M_PI / 180.0, diagonal = bounds(m).diagonal();
  for (const auto& [e, ts] : edges) {
    if (ts.size() != 2) continue;
    Vec3 n0 = face_normal(m, ts[0]), n1 = face_normal(m, ts[1]);
    double phi = std::acos(std::clamp(n0.dot(n1), -1.0, 1.0));
    if (!(phi > 1e-9) || phi > max_phi) continue;
    double len = (m.vertices[e.second] - m.vertices[e.first]).norm();
    if (!(len > 0)) continue;
    for (auto t : ts) {
      double h = 2 * face_area(m, t) / len;
      if (h > diagonal * std::sin(0.5 * phi)) continue;   // an arc of radius over diagonal / 2: no curve
      out[t] = std::max(out[t], 0.5 * h * std::tan(0.25 * phi));
    }
  }
  return out;
}

}  // namespace asmplan::contacts::detail
