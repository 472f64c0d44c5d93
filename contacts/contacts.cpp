// Contact patches and interferences between parts (paper, 4.3). For a near pair (a, b) every pair of
// triangles (s of a, t of b) within tol is classified: facing (normals antiparallel within the angle
// tolerance) pieces become planar face patches, clustered by normal; other touching features become edge
// or point contacts with the normal of the touched face; crossings measure the penetration depth.
#include "contacts/contacts.h"
#include "core/parallel.h"

#include "contacts/hull.h"
#include "contacts/overlap.h"
#include "contacts/tri_geom.h"
#include "core/io.h"
#include "core/error.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision_object.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace asmplan {

using namespace contacts_detail;

namespace {

Tri tri_of(const Mesh& m, std::uint32_t t) {
  const auto& f = m.triangles[t];
  return make_tri(m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]]);
}

Aabb tri_box(const Mesh& m, std::uint32_t t) {
  Aabb b;
  for (auto i : m.triangles[t]) b.extend(m.vertices[i]);
  return b;
}

// An orthonormal frame (u, v) of the plane orthogonal to unit n.
void plane_frame(const Vec3& n, Vec3& u, Vec3& v) {
  Vec3 h = std::fabs(n.x()) < 0.6 ? Vec3::UnitX() : (std::fabs(n.y()) < 0.6 ? Vec3::UnitY() : Vec3::UnitZ());
  u = n.cross(h).normalized();
  v = n.cross(u);
}

// Distance from p to the edges of triangle t (p in t's plane), for the "strictly inside the face" test.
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

// The touching part of triangle s on the face of t: inside t's prism along t's normal (shrunk by
// `shrink`), within tol of t's plane, and there the points nearest to the plane (the touching edge or
// vertex itself, not the whole sliver of s within tol).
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

// Within 2 tol of a patch's region (off its plane and in it): a convex set, so a box is covered when
// its corners are.
bool covered(const PlanarHull& h, const Vec3& p, double tol) {
  Vec3 d = p - h.o;
  if (std::fabs(h.n.dot(d)) > 2 * tol) return false;
  Point2 q{h.u.dot(d), h.v.dot(d)};
  if (q[0] < h.lo[0] - 2 * tol || q[0] > h.hi[0] + 2 * tol || q[1] < h.lo[1] - 2 * tol || q[1] > h.hi[1] + 2 * tol)
    return false;
  return hull_distance(h.hull, q) <= 2 * tol;
}

Vec3 lift(const PlanarHull& h, const Point2& q) { return h.o + q[0] * h.u + q[1] * h.v; }

// An edge or point patch from contact points with normal n: "point" when the points lie within 2 tol
// of each other (one point, their centre), else "edge" with the hull vertices (the two extreme points
// when the hull is thinner than 2 tol).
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

// Round-off below 1e-12 snapped to zero (so that an axis normal reads [0, 0, -1], not [1e-16, ...]),
// then the stable order.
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

}  // namespace

// Chord error of each triangle of a tessellated smooth surface: across an edge shared with a neighbour
// at dihedral angle phi (0 < phi <= 30 degrees: a facet boundary of a curved surface, not a crease), the
// facet of width h (the triangle's height over that edge) deviates from the arc it approximates by its
// sagitta (h / 2) tan(phi / 4). A 9.5 mm hole of 44 facets: 0.024 mm. Zero for flat faces and creases.
std::vector<double> chord_errors(const Mesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> edges;
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t u = m.triangles[t][k], v = m.triangles[t][(k + 1) % 3];
      edges[{std::min(u, v), std::max(u, v)}].push_back(t);
    }
  std::vector<double> out(m.triangles.size(), 0.0);
  const double max_phi = 30.0 * M_PI / 180.0;
  for (const auto& [e, ts] : edges) {
    if (ts.size() != 2) continue;
    Vec3 n0 = face_normal(m, ts[0]), n1 = face_normal(m, ts[1]);
    double phi = std::acos(std::clamp(n0.dot(n1), -1.0, 1.0));
    if (!(phi > 1e-9) || phi > max_phi) continue;
    double len = (m.vertices[e.second] - m.vertices[e.first]).norm();
    if (!(len > 0)) continue;
    for (auto t : ts) {
      double h = 2 * face_area(m, t) / len;
      out[t] = std::max(out[t], 0.5 * h * std::tan(0.25 * phi));
    }
  }
  return out;
}

constexpr double kEdgeWidth = 0.05;

PairAnalysis analyze_pair(const Mesh& ma, const TriTree& ta, const Mesh& mb, const TriTree& tb, double tol,
                          double angle_tolerance_deg) {
  if (!(tol > 0) || !std::isfinite(tol)) throw std::invalid_argument("analyze_pair: tolerance must be positive");
  const double cos_tol = std::cos(angle_tolerance_deg * M_PI / 180.0);
  const double shrink = 1e-3 * tol;
  const double area_eps = 1e-6 * tol * tol;
  PairAnalysis out;
  std::vector<Piece> pieces;
  std::vector<Feature> features;
  struct Pending {
    std::uint32_t s, t;
    bool has_point;   // a touching point is known (facing triangles whose projections meet at a boundary)
    Vec3 point;
  };
  std::vector<Pending> pending;   // non-facing and degenerate facing candidates
  bool evidence = false;   // a real crossing or overlapping coplanar faces: the solids may overlap
  // Penetrations deeper than tol, by triangle pair (-1: a sample), for the chord-error allowance below.
  struct Deep {
    double depth;
    std::int64_t s, t;
  };
  std::vector<Deep> deep;
  double largest_coplanar = 0;

  for_each_close_triangle_pair(ma, ta, mb, tb, tol, [&](std::uint32_t si, std::uint32_t ti) {
    ++out.triangle_pairs;
    Tri s = tri_of(ma, si), t = tri_of(mb, ti);
    if (s.area == 0 || t.area == 0) return;
    // Separating planes: all of t more than tol to one side of s's plane (or the reverse) means no
    // triangle point within tol and no crossing.
    {
      double cs = s.n.dot(s.p[0]), ct = t.n.dot(t.p[0]);
      double t0 = s.n.dot(t.p[0]) - cs, t1 = s.n.dot(t.p[1]) - cs, t2 = s.n.dot(t.p[2]) - cs;
      if ((t0 > tol && t1 > tol && t2 > tol) || (t0 < -tol && t1 < -tol && t2 < -tol)) return;
      double s0 = t.n.dot(s.p[0]) - ct, s1 = t.n.dot(s.p[1]) - ct, s2 = t.n.dot(s.p[2]) - ct;
      if ((s0 > tol && s1 > tol && s2 > tol) || (s0 < -tol && s1 < -tol && s2 < -tol)) return;
    }
    double c = s.n.dot(t.n);
    if (c >= cos_tol) {
      // Facing the same way: surfaces side by side, no contact; but overlapping coplanar faces mean the
      // solids overlap there, and the sampled depth below decides.
      // Their area is summed (coincident surfaces of the same orientation: a duplicate, see
      // PairAnalysis::coplanar_area).
      Poly q(s.p, s.p + 3);
      clip_to_prism(q, t, s.n, shrink);
      double area = q.size() >= 3 ? projected_area(q, s.n) : 0.0;
      if (area > area_eps) {
        evidence = true;
        out.coplanar_area += area;
        if (area > largest_coplanar) {
          largest_coplanar = area;
          Vec3 c = Vec3::Zero();
          for (const auto& v : q) c += v;
          out.coplanar_at = c / static_cast<double>(q.size());
        }
      }
      return;
    }
    if (c <= -cos_tol) {
      // Facing: the piece is the overlap of the projections along the bisecting normal n where the gap
      // g(x) = (n_t . x - c_t) / (n_t . n) from b's plane to a's point is within [-tol, tol]. Where g
      // is below zero, a's surface lies behind b's: the facing surfaces overlap by -g.
      Vec3 n = (t.n - s.n).normalized();
      Poly q(s.p, s.p + 3);
      clip_to_prism(q, t, n, 0.0);
      if (q.empty()) return;   // disjoint projections: nothing faces, and the faces are not near
      double k = t.n.dot(n), ct = t.n.dot(t.p[0]);
      for (const auto& v : q) {
        double g = (t.n.dot(v) - ct) / k;
        if (-g > tol) deep.push_back({-g, si, ti});
        if (-g > out.depth) {
          out.depth = -g;
          out.at = v - 0.5 * g * n;
        }
        if (-g > 0.5 * tol) evidence = true;
      }
      clip(q, t.n, ct + tol * k);
      clip(q, -t.n, -(ct - tol * k));
      double area = q.size() >= 3 ? projected_area(q, n) : 0.0;
      if (area > area_eps) {
        out.near = true;
        pieces.push_back({n, std::move(q), area, si, ti, false, Vec3::Zero(), Vec3::Zero(), 0.0, 0.0, false, false});
        return;
      }
      if (!q.empty()) {
        // Projections meeting along an edge or at a vertex (neighbouring cells of two facing meshes):
        // the touching points are known, so coverage by a face patch is tested on them alone.
        Vec3 mid = Vec3::Zero();
        for (const auto& v : q) mid += v;
        pending.push_back({si, ti, true, mid / static_cast<double>(q.size())});
        return;
      }
    }
    pending.push_back({si, ti, false, Vec3::Zero()});
  });

  // Face patches: pieces clustered by normal; a cluster whose region is no wider than kEdgeWidth tol is
  // an edge contact seen face-on (two boxes meeting along an edge), and its pieces go back to the
  // features. (Not tol itself: a fine tessellation's facets can be narrower than tol.)
  std::vector<PlanarHull> face_regions;
  auto clusters = cluster_normals(
      pieces.size(), cos_tol, [&](std::size_t k) { return pieces[k].n; }, [&](std::size_t k) { return pieces[k].area; });
  // Split each normal cluster into planes: pieces whose offsets along the normal differ by more than
  // 2 tol are separate patches (two faces of a stepped part with the same normal).
  std::vector<Cluster> planar;
  for (const auto& cl : clusters) {
    Vec3 n0 = cl.mean();
    std::vector<std::pair<double, std::size_t>> by_offset;
    for (auto k : cl.members) {
      Vec3 c = Vec3::Zero();
      for (const auto& v : pieces[k].poly) c += v;
      by_offset.emplace_back(n0.dot(c / static_cast<double>(pieces[k].poly.size())), k);
    }
    std::sort(by_offset.begin(), by_offset.end());
    for (std::size_t i = 0; i < by_offset.size(); ++i) {
      if (i == 0 || by_offset[i].first - by_offset[i - 1].first > 2 * tol) planar.emplace_back();
      std::size_t k = by_offset[i].second;
      planar.back().sum += pieces[k].area * pieces[k].n;
      planar.back().members.push_back(k);
    }
  }
  for (auto& cl : planar) std::sort(cl.members.begin(), cl.members.end());
  for (const auto& cl : planar) {
    Vec3 n = cl.mean();
    std::vector<Vec3> pts;
    double area = 0;
    for (auto k : cl.members) {
      pts.insert(pts.end(), pieces[k].poly.begin(), pieces[k].poly.end());
      area += pieces[k].area;
    }
    PlanarHull h = planar_hull(n, pts);
    if (hull_width(h.hull) <= kEdgeWidth * tol) {
      for (auto k : cl.members) {
        const Piece& p = pieces[k];
        Tri s = tri_of(ma, p.s), t = tri_of(mb, p.t);
        Vec3 ps, pt;
        tri_tri_distance(s, t, ps, pt);
        features.push_back({p.s, p.t, false, ps, pt, 0.0, 0.0, false, false});
      }
      continue;
    }
    Patch patch;
    patch.normal = n;
    patch.area = area;
    patch.type = "face";
    for (const auto& q : h.hull) patch.points.push_back(lift(h, q));
    out.patches.push_back(std::move(patch));
    face_regions.push_back(std::move(h));
  }
  // Non-facing triangle pairs: skipped where a face patch covers them (edges of the patch itself),
  // else crossing, distance and depth.
  auto examine = [&](std::uint32_t si, std::uint32_t ti) {
    Tri s = tri_of(ma, si), t = tri_of(mb, ti);
    Vec3 ps, pt, x;
    bool cross = tri_tri_crossing(s, t, x);
    double hs = 0, ht = 0;
    bool bs = false, bt = false;
    if (cross) {
      ps = pt = x;
      Vec3 ds = x, dt = x;
      hs = depth_below(s, t, ds, shrink);
      ht = depth_below(t, s, dt, shrink);
      // The triangle that pokes less is the feature; its depth is the local penetration. Triangles that
      // meet only along their boundaries (depth 0 both ways) touch: they are not a crossing.
      double local = std::min(hs, ht);
      if (local > tol) deep.push_back({local, si, ti});
      if (local > out.depth) {
        out.depth = local;
        out.at = hs <= ht ? Vec3(ds + 0.5 * hs * t.n) : Vec3(dt + 0.5 * ht * s.n);
      }
      if (std::max(hs, ht) <= shrink) {
        cross = false;
      } else {
        bs = hs > 0 && on_boundary(s, ds, shrink);
        bt = ht > 0 && on_boundary(t, dt, shrink);
        if (local > 0.5 * tol) evidence = true;
      }
    } else if (tri_tri_distance(s, t, ps, pt) > tol) {
      return;
    }
    out.near = true;
    features.push_back({si, ti, cross, ps, pt, hs, ht, bs, bt});
  };
  for (const auto& pd : pending) {
    const std::uint32_t si = pd.s, ti = pd.t;
    if (!face_regions.empty()) {
      bool all_in = false;
      if (pd.has_point) {
        for (const auto& r : face_regions)
          if (covered(r, pd.point, tol)) { all_in = true; break; }
      } else {
        Aabb bs = tri_box(ma, si), bt = tri_box(mb, ti);
        Aabb box;
        box.min = (bs.min.array() - tol).max(bt.min.array() - tol);
        box.max = (bs.max.array() + tol).min(bt.max.array() + tol);
        for (const auto& r : face_regions) {
          bool in = true;
          for (int k = 0; k < 8 && in; ++k)
            in = covered(r, Vec3(k & 1 ? box.max.x() : box.min.x(), k & 2 ? box.max.y() : box.min.y(),
                                 k & 4 ? box.max.z() : box.min.z()), tol);
          if (in) { all_in = true; break; }
        }
      }
      if (all_in) continue;
    }
    examine(si, ti);
  }
  if (evidence) {
    // The parts may overlap (coplanar faces overlapping, or a crossing or facing penetration deeper
    // than tol / 2): sample the vertices and triangle centroids of each part in the common bounding box;
    // a sample inside the other closed mesh is as deep as its distance to the other's surface. This
    // catches overlaps that no crossing shows (stacked boxes of one footprint sunk into each other).
    Aabb box_a = bounds(ma), box_b = bounds(mb), box;
    box.min = box_a.min.cwiseMax(box_b.min).array() - tol;
    box.max = box_a.max.cwiseMin(box_b.max).array() + tol;
    auto sample = [&](const Mesh& m, const Mesh& other, const TriTree& other_tree) {
      auto test = [&](const Vec3& p) {
        if (!box.overlaps(Aabb{p, p})) return;
        double d = distance_to_mesh(other, other_tree, p);
        if (d > out.depth && point_inside(other, other_tree, p)) {
          deep.push_back({d, -1, -1});
          out.depth = d;
          out.at = p;
        }
      };
      for (const auto& v : m.vertices) test(v);
      for (const auto& f : m.triangles) test((m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) / 3.0);
    };
    sample(ma, mb, tb);
    sample(mb, ma, ta);
  }
  out.interferes = out.depth > tol;
  if (out.interferes) {
    // Line-to-line fits of tessellated curved surfaces cross by the facets' chord error (a pin of 87
    // facets in a hole of 44): each penetration is reduced by the chord errors of its two triangles or,
    // if larger, by the largest over the pair's facing triangles (a facet crossing the flat rim of a
    // faceted hole pokes in by the hole's chord error); only what remains deeper than tol interferes
    // (docs/blocking-rule.md, "Line-to-line fits").
    std::vector<double> ca = chord_errors(ma), cb = chord_errors(mb);
    double facing = 0;
    for (const auto& p : pieces) facing = std::max(facing, ca[p.s] + cb[p.t]);
    double excess = 0;
    for (const auto& x : deep)
      excess = std::max(excess, x.depth - (x.s < 0 ? facing : std::max(facing, ca[x.s] + cb[x.t])));
    out.interferes = excess > tol;
  }
  if (out.interferes) {
    // Deep overlap: crossing triangles are not contacts. Keep the face patches (gap within tol) only.
    finish(out.patches);
    return out;
  }

  // Features: a vertex or edge of one part on the face of the other gives the touched face's normal;
  // anything else (edge against edge, corner against corner) is an edge-edge contact.
  auto is_covered = [&](const Vec3& p, const std::vector<PlanarHull>& regions) {
    for (const auto& r : regions)
      if (covered(r, p, tol)) return true;
    return false;
  };
  std::vector<Touch> touches;
  std::vector<std::size_t> edge_edge;
  for (std::size_t k = 0; k < features.size(); ++k) {
    const Feature& f = features[k];
    Vec3 mid = 0.5 * (f.ps + f.pt);
    if (is_covered(mid, face_regions)) continue;
    Tri s = tri_of(ma, f.s), t = tri_of(mb, f.t);
    bool on_t = false, on_s = false;
    if (f.cross) {
      // An edge (boundary) of one triangle poking into the other's face: that face is touched. Ties
      // (edges crossing edges, tilted facets crossing facets): the shallower triangle is the feature.
      if (f.bt && !f.bs) on_s = true;
      else if (f.bs && !f.bt) on_t = true;
      else (f.hs <= f.ht ? on_t : on_s) = true;
    } else {
      on_t = strictly_inside(t, f.pt, shrink) && !strictly_inside(s, f.ps, shrink);
      on_s = strictly_inside(s, f.ps, shrink) && !strictly_inside(t, f.pt, shrink);
      if (!on_t && !on_s && strictly_inside(t, f.pt, shrink)) on_t = on_s = true;
    }
    bool any = false;
    if (on_t) {
      Poly q = near_part(s, t, tol, shrink);
      if (q.empty()) q = {f.ps};
      touches.push_back({t.n, std::move(q)});
      any = true;
    }
    if (on_s) {
      Poly q = near_part(t, s, tol, shrink);
      if (q.empty()) q = {f.pt};
      touches.push_back({-s.n, std::move(q)});
      any = true;
    }
    if (!any) edge_edge.push_back(k);
  }
  std::vector<PlanarHull> touch_regions;
  auto tclusters = cluster_normals(
      touches.size(), cos_tol, [&](std::size_t k) { return touches[k].n; }, [](std::size_t) { return 1.0; });
  for (const auto& cl : tclusters) {
    Vec3 n = cl.mean();
    std::vector<Vec3> pts;
    for (auto k : cl.members) pts.insert(pts.end(), touches[k].points.begin(), touches[k].points.end());
    out.patches.push_back(feature_patch(n, pts, tol));
    touch_regions.push_back(planar_hull(n, pts));
  }

  // Edge-edge contacts: connected through shared triangles; the normal bisects the two sides' normals.
  std::vector<std::size_t> kept;
  for (auto k : edge_edge) {
    Vec3 mid = 0.5 * (features[k].ps + features[k].pt);
    if (!is_covered(mid, touch_regions)) kept.push_back(k);
  }
  UnionFind uf(kept.size());
  {
    std::map<std::uint32_t, std::size_t> by_s, by_t;
    for (std::size_t i = 0; i < kept.size(); ++i) {
      auto [its, new_s] = by_s.emplace(features[kept[i]].s, i);
      if (!new_s) uf.join(i, its->second);
      auto [itt, new_t] = by_t.emplace(features[kept[i]].t, i);
      if (!new_t) uf.join(i, itt->second);
    }
  }
  std::map<std::size_t, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < kept.size(); ++i) groups[uf.find(i)].push_back(kept[i]);
  for (const auto& [root, members] : groups) {
    std::vector<Vec3> na, nb, pts;
    auto add_unique = [&](std::vector<Vec3>& list, const Vec3& n) {
      for (const auto& m : list)
        if (m.dot(n) >= cos_tol) return;
      list.push_back(n);
    };
    for (auto k : members) {
      add_unique(na, tri_of(ma, features[k].s).n);
      add_unique(nb, tri_of(mb, features[k].t).n);
      pts.push_back(0.5 * (features[k].ps + features[k].pt));
    }
    // One flat side (a vertex or edge of one part on the shared edge of two coplanar triangles of the
    // other): that side's face is touched. Otherwise the normal bisects the two sides' mean normals.
    Vec3 sum = Vec3::Zero();
    if (na.size() == 1 && nb.size() > 1) {
      sum = -na[0];
    } else if (nb.size() == 1 && na.size() > 1) {
      sum = nb[0];
    } else {
      for (const auto& n : nb) sum += n / static_cast<double>(nb.size());
      for (const auto& n : na) sum -= n / static_cast<double>(na.size());
    }
    if (sum.norm() < 0.3) {
      // The sides' normals do not agree (a long chain of contacts round a curved surface): no single
      // edge. Each triangle pair's own bisector, clustered, gives the contacts instead.
      std::vector<Vec3> own;
      std::vector<std::size_t> idx;
      for (auto k : members) {
        Vec3 d = tri_of(mb, features[k].t).n - tri_of(ma, features[k].s).n;
        if (d.norm() < 1e-9) continue;
        own.push_back(d.normalized());
        idx.push_back(k);
      }
      auto cl = cluster_normals(own.size(), cos_tol, [&](std::size_t i) { return own[i]; }, [](std::size_t) { return 1.0; });
      for (const auto& c : cl) {
        std::vector<Vec3> cpts;
        for (auto i : c.members) cpts.push_back(0.5 * (features[idx[i]].ps + features[idx[i]].pt));
        out.patches.push_back(feature_patch(c.mean(), cpts, tol));
      }
      continue;
    }
    out.patches.push_back(feature_patch(sum.normalized(), pts, tol));
  }
  finish(out.patches);
  return out;
}

// ---------------------------------------------------------------- broadphase

namespace {
struct BroadData {
  double tol, pin;
  std::vector<std::pair<int, int>> pairs;
};
bool near_callback(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data, double& dist) {
  auto* d = static_cast<BroadData*>(data);
  if (o1->getAABB().distance(o2->getAABB()) <= d->tol) {
    int i = static_cast<int>(reinterpret_cast<std::intptr_t>(o1->getUserData()));
    int j = static_cast<int>(reinterpret_cast<std::intptr_t>(o2->getUserData()));
    d->pairs.emplace_back(std::min(i, j), std::max(i, j));
  }
  dist = d->pin;   // never let the running minimum prune pairs that are within tol
  return false;
}
}  // namespace

std::vector<std::pair<int, int>> broadphase_near_pairs(const std::vector<Aabb>& boxes, double tol) {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objs;
  std::vector<fcl::CollisionObjectd*> ptrs;
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    if (boxes[k].empty()) continue;
    Vec3 size = boxes[k].size();
    auto box = std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    tf.translation() = boxes[k].center();
    objs.push_back(std::make_unique<fcl::CollisionObjectd>(box, tf));
    objs.back()->setUserData(reinterpret_cast<void*>(static_cast<std::intptr_t>(k)));
    objs.back()->computeAABB();
    ptrs.push_back(objs.back().get());
  }
  BroadData data{tol, tol * (1 + 1e-9) + 1e-300, {}};
  if (ptrs.size() >= 2) {
    fcl::DynamicAABBTreeCollisionManagerd manager;
    manager.registerObjects(ptrs);
    manager.setup();
    manager.distance(&data, near_callback);
  }
  std::sort(data.pairs.begin(), data.pairs.end());
  data.pairs.erase(std::unique(data.pairs.begin(), data.pairs.end()), data.pairs.end());
  return data.pairs;
}

// ---------------------------------------------------------------- the stage on meshes

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Containment: one part entirely inside another has no triangles near the other's, but overlaps.
bool box_inside(const Aabb& inner, const Aabb& outer) {
  return (inner.min.array() >= outer.min.array()).all() && (inner.max.array() <= outer.max.array()).all();
}
double box_overlap_depth(const Aabb& x, const Aabb& y) {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) best = std::min(best, std::min(x.max[k], y.max[k]) - std::max(x.min[k], y.min[k]));
  return std::max(best, 0.0);
}
}  // namespace

ContactSet find_contacts(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSettings& s,
                         ContactStats* stats_out) {
  if (!(s.tolerance > 0) || !std::isfinite(s.tolerance))
    throw InputError("contact tolerance must be a positive number, got " + std::to_string(s.tolerance));
  if (!(s.angle_tolerance_deg > 0 && s.angle_tolerance_deg < 90))
    throw InputError("angle tolerance must be in (0, 90) degrees, got " + std::to_string(s.angle_tolerance_deg));
  if (meshes.size() != a.parts.size())
    throw InputError("contacts: " + std::to_string(meshes.size()) + " meshes for " + std::to_string(a.parts.size()) +
                     " parts");
  ContactStats stats;
  const double tol = s.tolerance;
  auto t0 = Clock::now();
  std::vector<Aabb> boxes(meshes.size());
  for (std::size_t k = 0; k < meshes.size(); ++k) boxes[k] = bounds(meshes[k]);
  auto candidates = broadphase_near_pairs(boxes, tol);
  stats.candidate_pairs = candidates.size();
  stats.seconds_broadphase = since(t0);

  t0 = Clock::now();
  std::vector<char> used(meshes.size(), 0);
  for (auto [i, j] : candidates) used[i] = used[j] = 1;
  std::vector<std::size_t> to_build;
  for (std::size_t k = 0; k < meshes.size(); ++k)
    if (used[k]) to_build.push_back(k);
  std::vector<TriTree> trees(meshes.size());
  parallel_for(to_build.size(), s.threads, [&](std::size_t k) { trees[to_build[k]] = build_tri_tree(meshes[to_build[k]]); });

  // Containment probes (overlap.h) of the parts in pairs whose boxes overlap by more than 2 tol: solids
  // that coincide (a duplicate) have surfaces that never cross, only containment sees their overlap.
  std::vector<char> probed(meshes.size(), 0);
  for (auto [i, j] : candidates)
    if (box_overlap_depth(boxes[i], boxes[j]) > 2 * tol) probed[i] = probed[j] = 1;
  std::vector<std::size_t> to_probe;
  for (std::size_t k = 0; k < meshes.size(); ++k)
    if (probed[k]) to_probe.push_back(k);
  std::vector<SolidProbe> probes(meshes.size());
  parallel_for(to_probe.size(), s.threads, [&](std::size_t k) {
    probes[to_probe[k]] = solid_probe(meshes[to_probe[k]], trees[to_probe[k]], tol);
  });
  stats.seconds_trees = since(t0);

  t0 = Clock::now();
  std::vector<PairAnalysis> results(candidates.size());
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  auto last_report = Clock::now();
  auto drop_crossings = [](PairAnalysis& r) {
    r.patches.erase(std::remove_if(r.patches.begin(), r.patches.end(), [](const Patch& p) { return p.type != "face"; }),
                    r.patches.end());
  };
  // Overlap by containment: a probe point of one part more than tol inside the other's material. The
  // crossing contacts of such a pair are not contacts (as for any interference): face patches are kept.
  auto containment = [&](int i, int j, PairAnalysis& r) {
    Vec3 at;
    double depth = 0;
    if (!probe_in_material(probes[i], probes[j], meshes[j], trees[j], tol, &at, &depth) &&
        !probe_in_material(probes[j], probes[i], meshes[i], trees[i], tol, &at, &depth))
      return;
    r.interferes = true;
    r.depth = std::max(r.depth, depth);
    r.at = at;
    drop_crossings(r);
  };
  // Coincident surfaces of the same orientation over most of the smaller part's surface: the parts are one
  // solid twice, even one too thin for an interior probe (a shim and its copy).
  auto coplanar = [&](int i, int j, PairAnalysis& r) {
    if (!(r.coplanar_area > 0.5 * std::min(surface_area(meshes[i]), surface_area(meshes[j])))) return;
    r.interferes = true;
    r.depth = std::max(r.depth, box_overlap_depth(boxes[i], boxes[j]));
    r.at = r.coplanar_at;
    drop_crossings(r);
  };
  parallel_for(candidates.size(), s.threads, [&](std::size_t k) {
    auto [i, j] = candidates[k];
    results[k] = analyze_pair(meshes[i], trees[i], meshes[j], trees[j], tol, s.angle_tolerance_deg);
    if (!results[k].near && !results[k].interferes) {
      // No triangles within tol: one part may still lie wholly inside the other.
      int inner = -1, outer = -1;
      if (box_inside(boxes[i], boxes[j])) inner = i, outer = j;
      else if (box_inside(boxes[j], boxes[i])) inner = j, outer = i;
      if (inner >= 0 && !meshes[inner].vertices.empty() &&
          point_inside(meshes[outer], trees[outer], meshes[inner].vertices.front())) {
        results[k].interferes = true;
        results[k].depth = box_overlap_depth(boxes[i], boxes[j]);
        results[k].at = meshes[inner].vertices.front();
      }
    }
    if (!results[k].interferes && probed[i] && probed[j]) containment(i, j, results[k]);
    if (!results[k].interferes) coplanar(i, j, results[k]);
    std::size_t n = ++done;
    if (s.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (since(last_report) >= 1.0 || n == candidates.size()) {
        last_report = Clock::now();
        s.progress("pairs " + std::to_string(n) + "/" + std::to_string(candidates.size()));
      }
    }
  });
  stats.seconds_pairs = since(t0);

  ContactSet cs;
  cs.tolerance = tol;
  cs.interference_policy = s.interference;
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    auto [i, j] = candidates[k];
    PairAnalysis& r = results[k];
    stats.triangle_pairs += r.triangle_pairs;
    if (r.near || r.interferes) ++stats.near_pairs;
    if (!r.patches.empty()) {
      ContactPair p;
      p.a = i;
      p.b = j;
      p.a_name = a.parts[i].name;
      p.b_name = a.parts[j].name;
      p.patches = std::move(r.patches);
      cs.pairs.push_back(std::move(p));
    }
    if (r.interferes) {
      Interference x;
      x.a = i;
      x.b = j;
      x.a_name = a.parts[i].name;
      x.b_name = a.parts[j].name;
      x.depth = r.depth;
      x.at = r.at;
      x.coincident = coincident_solids(boxes[i], boxes[j], probed[i] ? probes[i].volume : signed_volume(meshes[i]),
                                       probed[j] ? probes[j].volume : signed_volume(meshes[j]), tol);
      cs.interferences.push_back(x);
    }
  }
  if (stats_out) *stats_out = stats;
  return cs;
}

}  // namespace asmplan
