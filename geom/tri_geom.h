// Exact-arithmetic-free triangle geometry for the contact analysis (paper, 4.3): closest points and
// distance between triangles, transversal intersection, and clipping a triangle to the region within a
// tolerance of another triangle's face (the "facing surface pieces" whose union is a contact patch).
#pragma once
#include "core/geometry.h"
#include "core/mesh.h"

#include <cstdint>
#include <vector>

namespace asmplan::geom::detail {

struct Tri {
  Vec3 p[3];
  Vec3 n;        // unit outward normal (right-hand rule), zero when degenerate
  double area;   // 0 when degenerate
};
Tri make_tri(const Vec3& a, const Vec3& b, const Vec3& c);
// Triangle t of mesh m, and its bounding box.
inline Tri tri_of(const Mesh& m, std::uint32_t t) {
  const auto& f = m.triangles[t];
  return make_tri(m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]);
}
inline Aabb tri_box(const Mesh& m, std::uint32_t t) {
  Aabb b;
  for (auto i : m.triangles[t]) b.extend(m.vertices[i]);
  return b;
}

// The point of triangle (a, b, c) closest to p (Voronoi regions of the vertices, edges and face).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

// Closest points between two triangles; returns the distance. Exact for non-intersecting triangles; for
// intersecting ones the result may be positive: call `tri_tri_crossing` first.
double tri_tri_distance(const Tri& s, const Tri& t, Vec3& ps, Vec3& pt);

// True when an edge of one triangle crosses the other (transversal intersection, boundary included);
// `at` is the mean of the crossing points. Coplanar overlaps are not crossings (their distance is 0).
bool tri_tri_crossing(const Tri& s, const Tri& t, Vec3& at);

// A convex polygon in 3D.
using Poly = std::vector<Vec3>;
// Keeps the part of `poly` with m . x <= c.
void clip(Poly& poly, const Vec3& m, double c);
// Clips `poly` to the prism over triangle `t` along direction `d` (not parallel to t), shrunk inward by
// `shrink` (>= 0). What remains projects along d into t.
void clip_to_prism(Poly& poly, const Tri& t, const Vec3& d, double shrink);
// Area of `poly` projected on the plane orthogonal to unit `d`.
double projected_area(const Poly& poly, const Vec3& d);

// Greatest depth of `s` below the plane of `t` (on the side opposite to t's normal), over the part of s
// inside the prism over t along t's normal, shrunk by `shrink` (so that triangles meeting only along
// the prism's boundary, like perpendicular faces at a shared edge, give 0). `deepest` gets the point.
double depth_below(const Tri& s, const Tri& t, Vec3& deepest, double shrink);
// True when p (a point of triangle t) lies within `eps` of t's boundary.
bool on_boundary(const Tri& t, const Vec3& p, double eps);

}  // namespace asmplan::geom::detail
