// Convex hull of contact points in the patch plane with CGAL's 2D hull (Akl-Toussaint / Graham-Andrew),
// the one translation unit of this stage that includes CGAL; plus width, area and distance on the hull.
#include "geom/hull.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/convex_hull_2.h>

#include <algorithm>
#include <cmath>
#include <iterator>

namespace asmplan {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;

std::vector<Point2> convex_hull_2d(const std::vector<Point2>& pts) {
  std::vector<K::Point_2> in, out;
  in.reserve(pts.size());
  for (const auto& p : pts) in.emplace_back(p[0], p[1]);
  CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(out));
  std::vector<Point2> hull;
  hull.reserve(out.size());
  for (const auto& p : out) hull.push_back({p.x(), p.y()});
  if (hull.size() > 1) {
    auto first = std::min_element(hull.begin(), hull.end());
    std::rotate(hull.begin(), first, hull.end());
  }
  return hull;
}

double hull_width(const std::vector<Point2>& h) {
  if (h.size() < 3) return 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Point2& a = h[i];
    const Point2& b = h[(i + 1) % h.size()];
    double ex = b[0] - a[0], ey = b[1] - a[1], len = std::hypot(ex, ey);
    if (len == 0) continue;
    double far = 0;
    for (const auto& p : h) far = std::max(far, std::fabs(ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / len);
    best = std::min(best, far);
  }
  return std::isfinite(best) ? best : 0.0;
}

double hull_area(const std::vector<Point2>& h) {
  double s = 0;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Point2& a = h[i];
    const Point2& b = h[(i + 1) % h.size()];
    s += a[0] * b[1] - a[1] * b[0];
  }
  return 0.5 * std::fabs(s);
}

namespace {
double segment_distance2(const Point2& a, const Point2& b, const Point2& q) {
  double ex = b[0] - a[0], ey = b[1] - a[1], l2 = ex * ex + ey * ey;
  double u = l2 > 0 ? std::clamp(((q[0] - a[0]) * ex + (q[1] - a[1]) * ey) / l2, 0.0, 1.0) : 0.0;
  double dx = q[0] - a[0] - u * ex, dy = q[1] - a[1] - u * ey;
  return dx * dx + dy * dy;
}
}  // namespace

double hull_distance(const std::vector<Point2>& h, const Point2& q) {
  if (h.empty()) return std::numeric_limits<double>::infinity();
  if (h.size() == 1) return std::hypot(q[0] - h[0][0], q[1] - h[0][1]);
  if (h.size() >= 3) {
    bool inside = true;
    for (std::size_t i = 0; i < h.size() && inside; ++i) {
      const Point2& a = h[i];
      const Point2& b = h[(i + 1) % h.size()];
      if ((b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]) < 0) inside = false;
    }
    if (inside) return 0.0;
  }
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < h.size(); ++i) best = std::min(best, segment_distance2(h[i], h[(i + 1) % h.size()], q));
  return std::sqrt(best);
}

}  // namespace asmplan
