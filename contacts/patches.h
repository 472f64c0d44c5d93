// The pieces of the contacts stage's per-pair analysis shared by its files (paper, 4.3): facing pieces,
// touching features, normal clusters, a patch's planar hull, edge and point patches, chord errors.
#pragma once
#include "geom/hull.h"
#include "geom/tri_geom.h"
#include "core/contact_set.h"
#include "core/mesh.h"

#include <cstdint>
#include <numeric>
#include <vector>

namespace asmplan::contacts::detail {

using geom::detail::Poly;
using geom::detail::Tri;

// Distance from p to the edges of triangle t (p in t's plane), for the "strictly inside the face" test.
bool strictly_inside(const Tri& t, const Vec3& p, double margin);

// The touching part of triangle s on the face of t: inside t's prism along t's normal (shrunk by
// `shrink`), within tol of t's plane, and there the points nearest to the plane (the touching edge or
// vertex itself, not the whole sliver of s within tol).
Poly near_part(const Tri& s, const Tri& t, double tol, double shrink);

struct Piece {          // a facing surface piece of a face patch
  Vec3 n;               // from b into a
  Poly poly;            // on a's triangle
  double area;
  std::uint32_t s, t;
  bool cross;
  Vec3 ps, pt;
  double hs, ht;
  bool bs, bt;
};
struct Feature {        // a non-facing (or degenerate facing) touching triangle pair
  std::uint32_t s, t;
  bool cross;
  Vec3 ps, pt;          // closest points (equal for a crossing)
  double hs, ht;        // crossings: depth of s below t's plane and of t below s's plane
  bool bs, bt;          // crossings: the deepest point of s (of t) is on its boundary: an edge pokes
};
struct Touch {          // a feature of one part on the face of the other
  Vec3 n;               // the touched face's normal, oriented from b into a
  Poly points;
};

struct Cluster {
  Vec3 sum = Vec3::Zero();
  std::vector<std::size_t> members;
  Vec3 mean() const { return sum.normalized(); }
};

// Greedy clustering by direction in input order: each item joins the first cluster whose mean normal
// is within the angle tolerance. Deterministic for a deterministic input order.
template <class GetN, class GetW>
std::vector<Cluster> cluster_normals(std::size_t count, double cos_tol, GetN normal, GetW weight) {
  std::vector<Cluster> out;
  for (std::size_t k = 0; k < count; ++k) {
    Vec3 n = normal(k);
    bool placed = false;
    for (auto& c : out)
      if (c.mean().dot(n) >= cos_tol) {
        c.sum += weight(k) * n;
        c.members.push_back(k);
        placed = true;
        break;
      }
    if (!placed) {
      out.emplace_back();
      out.back().sum = weight(k) * n;
      out.back().members.push_back(k);
    }
  }
  return out;
}

struct PlanarHull {      // a patch's region in its plane, for coverage tests
  Vec3 n, o, u, v;
  std::vector<Point2> hull;
  Point2 lo{0, 0}, hi{0, 0};   // the hull's 2D bounding box
};

// The hull of `pts` in the plane through their centroid orthogonal to unit n.
PlanarHull planar_hull(const Vec3& n, const std::vector<Vec3>& pts);

// Within 2 tol of a patch's region (off its plane and in it): a convex set, so a box is covered when
// its corners are.
bool covered(const PlanarHull& h, const Vec3& p, double tol);

// The point of h's plane at 2D coordinates q.
Vec3 lift(const PlanarHull& h, const Point2& q);

// An edge or point patch from contact points with normal n: "point" when the points lie within 2 tol
// of each other (one point, their centre), else "edge" with the hull vertices (the two extreme points
// when the hull is thinner than 2 tol).
Patch feature_patch(const Vec3& n, const std::vector<Vec3>& pts, double tol);

// Round-off below 1e-12 snapped to zero (so that an axis normal reads [0, 0, -1], not [1e-16, ...]),
// then the stable order.
void finish(std::vector<Patch>& patches);

struct UnionFind {
  std::vector<std::size_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t find(std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(std::size_t x, std::size_t y) {
    x = find(x);
    y = find(y);
    if (x != y) parent[std::max(x, y)] = std::min(x, y);
  }
};


// Chord error of each triangle of a tessellated smooth surface: across an edge shared with a neighbour
// at dihedral angle phi (0 < phi <= 30 degrees: a facet boundary of a curved surface, not a crease), the
// facet of width h (the triangle's height over that edge) deviates from the arc it approximates by its
// sagitta (h / 2) tan(phi / 4). A 9.5 mm hole of 44 facets: 0.024 mm. Zero for flat faces and creases, and
// where the arc would be wider than the part (radius h / (2 sin(phi / 2)) over half the part's box diagonal:
// two flat faces at a shallow edge, a moulded body's draft, not a curve's facets).
std::vector<double> chord_errors(const Mesh& m);

}  // namespace asmplan::contacts::detail
