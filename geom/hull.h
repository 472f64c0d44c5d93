// 2D convex hulls (CGAL) of contact points in a patch plane (paper, 4.3: only the hull vertices of a
// contact polygon constrain the motion, since n . (v + w x p) >= 0 is linear in p).
#pragma once
#include <array>
#include <vector>

namespace asmplan {

using Point2 = std::array<double, 2>;

// Vertices of the convex hull of `pts`, counter-clockwise, starting at the lexicographically smallest
// point; collinear points on the boundary are dropped. 0, 1 or 2 points for degenerate inputs.
std::vector<Point2> convex_hull_2d(const std::vector<Point2>& pts);

// Minimum width of a convex polygon (counter-clockwise, from convex_hull_2d); 0 for fewer than 3 points.
double hull_width(const std::vector<Point2>& hull);
// Area of a convex polygon (counter-clockwise).
double hull_area(const std::vector<Point2>& hull);
// Distance from q to a convex polygon (0 inside); for 1 or 2 points, to the point or segment.
double hull_distance(const std::vector<Point2>& hull, const Point2& q);

}  // namespace asmplan
