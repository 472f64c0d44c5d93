// The analysis of one pair of parts (paper, 4.3), in phases: the pass over close triangle pairs (facing
// pieces, same-way coplanar overlap, other candidates), face patches, touching features, the sampled overlap
// and the chord-error allowance of an interference, edge and point patches.
#include "contacts/contacts.h"
#include "contacts/patches.h"

#include "geom/inside.h"
#include "geom/tri_geom.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace asmplan {

using namespace geom::detail;
using namespace contacts::detail;

namespace {

constexpr double kEdgeWidth = 0.05;

// The pair and its thresholds.
struct PairCtx {
  const Mesh& ma;
  const TriTree& ta;
  const Mesh& mb;
  const TriTree& tb;
  double tol, cos_tol, shrink, area_eps;
  // Closed meshes (geom/inside.h closed_mesh) have an inside; an open one is a surface (issue 21): nothing is
  // inside it, which side of its faces is behind means nothing, only crossing it interferes.
  bool a_closed, b_closed;
};

// What the pass over close triangle pairs collects.
struct PairScan {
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
};

// Facing the same way: surfaces side by side, no contact; but overlapping coplanar faces mean the
// solids overlap there, and the sampled depth below decides.
// Their area is summed (coincident surfaces of the same orientation: a duplicate, see
// PairAnalysis::coplanar_area).
void same_way(const PairCtx& c, const Tri& s, const Tri& t, PairScan& w, PairAnalysis& out) {
  Poly q(s.p, s.p + 3);
  clip_to_prism(q, t, s.n, c.shrink);
  double area = q.size() >= 3 ? projected_area(q, s.n) : 0.0;
  if (area > c.area_eps) {
    w.evidence = true;
    out.coplanar_area += area;
    if (area > w.largest_coplanar) {
      w.largest_coplanar = area;
      Vec3 m = Vec3::Zero();
      for (const auto& v : q) m += v;
      out.coplanar_at = m / static_cast<double>(q.size());
    }
  }
}

// Facing: the piece is the overlap of the projections along the bisecting normal n where the gap
// g(x) = (n_t . x - c_t) / (n_t . n) from b's plane to a's point is within [-tol, tol]. Where g
// is below zero, a's surface lies behind b's: the facing surfaces overlap by -g. False when the pair
// is left to the other candidates.
bool facing(const PairCtx& c, std::uint32_t si, std::uint32_t ti, const Tri& s, const Tri& t, PairScan& w,
            PairAnalysis& out) {
  const double tol = c.tol;
  Vec3 n = (t.n - s.n).normalized();
  Poly q(s.p, s.p + 3);
  clip_to_prism(q, t, n, 0.0);
  if (q.empty()) return true;   // disjoint projections: nothing faces, and the faces are not near
  double k = t.n.dot(n), ct = t.n.dot(t.p[0]);
  for (const auto& v : q) {
    if (!c.a_closed || !c.b_closed) break;   // behind a surface is not inside anything
    double g = (t.n.dot(v) - ct) / k;
    if (-g > tol) w.deep.push_back({-g, si, ti});
    if (-g > out.depth) {
      out.depth = -g;
      out.at = v - 0.5 * g * n;
    }
    if (-g > 0.5 * tol) w.evidence = true;
  }
  clip(q, t.n, ct + tol * k);
  clip(q, -t.n, -(ct - tol * k));
  double area = q.size() >= 3 ? projected_area(q, n) : 0.0;
  if (area > c.area_eps) {
    out.near = true;
    w.pieces.push_back({n, std::move(q), area, si, ti, false, Vec3::Zero(), Vec3::Zero(), 0.0, 0.0, false, false});
    return true;
  }
  if (!q.empty()) {
    // Projections meeting along an edge or at a vertex (neighbouring cells of two facing meshes):
    // the touching points are known, so coverage by a face patch is tested on them alone.
    Vec3 mid = Vec3::Zero();
    for (const auto& v : q) mid += v;
    w.pending.push_back({si, ti, true, mid / static_cast<double>(q.size())});
    return true;
  }
  return false;
}

// One close triangle pair of the descent: facing pieces, same-way overlap, or a candidate for later.
void scan_pair(const PairCtx& c, std::uint32_t si, std::uint32_t ti, PairScan& w, PairAnalysis& out) {
  const double tol = c.tol;
  ++out.triangle_pairs;
  Tri s = tri_of(c.ma, si), t = tri_of(c.mb, ti);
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
  double cn = s.n.dot(t.n);
  if (cn >= c.cos_tol) return same_way(c, s, t, w, out);
  if (cn <= -c.cos_tol && facing(c, si, ti, s, t, w, out)) return;
  w.pending.push_back({si, ti, false, Vec3::Zero()});
}

// Split each normal cluster into planes: pieces whose offsets along the normal differ by more than
// 2 tol are separate patches (two faces of a stepped part with the same normal).
std::vector<Cluster> planes_of(const std::vector<Cluster>& clusters, const std::vector<Piece>& pieces, double tol) {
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
  return planar;
}

// Face patches: pieces clustered by normal; a cluster whose region is no wider than kEdgeWidth tol is
// an edge contact seen face-on (two boxes meeting along an edge), and its pieces go back to the
// features. (Not tol itself: a fine tessellation's facets can be narrower than tol.) Returns the
// patches' regions.
std::vector<PlanarHull> face_patches(const PairCtx& c, PairScan& w, PairAnalysis& out) {
  const auto& pieces = w.pieces;
  std::vector<PlanarHull> face_regions;
  auto clusters = cluster_normals(
      pieces.size(), c.cos_tol, [&](std::size_t k) { return pieces[k].n; }, [&](std::size_t k) { return pieces[k].area; });
  for (const auto& cl : planes_of(clusters, pieces, c.tol)) {
    Vec3 n = cl.mean();
    std::vector<Vec3> pts;
    double area = 0;
    for (auto k : cl.members) {
      pts.insert(pts.end(), pieces[k].poly.begin(), pieces[k].poly.end());
      area += pieces[k].area;
    }
    PlanarHull h = planar_hull(n, pts);
    if (hull_width(h.hull) <= kEdgeWidth * c.tol) {
      for (auto k : cl.members) {
        const Piece& p = pieces[k];
        Tri s = tri_of(c.ma, p.s), t = tri_of(c.mb, p.t);
        Vec3 ps, pt;
        tri_tri_distance(s, t, ps, pt);
        w.features.push_back({p.s, p.t, false, ps, pt, 0.0, 0.0, false, false});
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
  return face_regions;
}

// How far triangle s pokes through t: below t's plane when t's mesh is closed (its normal points out), to
// either side of it when t is a surface (open mesh: no side is inside).
double poke_depth(const Tri& s, const Tri& t, bool t_closed, Vec3& deepest, double shrink) {
  double below = depth_below(s, t, deepest, shrink);
  if (t_closed) return below;
  Tri flipped = t;
  flipped.n = -t.n;
  Vec3 other = deepest;
  double above = depth_below(s, flipped, other, shrink);
  if (above > below) deepest = other;
  return std::max(below, above);
}

// A non-facing triangle pair: crossing, distance and depth; a feature when within tol.
void examine(const PairCtx& c, std::uint32_t si, std::uint32_t ti, PairScan& w, PairAnalysis& out) {
  const double tol = c.tol, shrink = c.shrink;
  Tri s = tri_of(c.ma, si), t = tri_of(c.mb, ti);
  Vec3 ps, pt, x;
  bool cross = tri_tri_crossing(s, t, x);
  double hs = 0, ht = 0;
  bool bs = false, bt = false;
  if (cross) {
    ps = pt = x;
    Vec3 ds = x, dt = x;
    hs = poke_depth(s, t, c.b_closed, ds, shrink);
    ht = poke_depth(t, s, c.a_closed, dt, shrink);
    // The triangle that pokes less is the feature; its depth is the local penetration. Triangles that
    // meet only along their boundaries (depth 0 both ways) touch: they are not a crossing.
    double local = std::min(hs, ht);
    if (local > tol) w.deep.push_back({local, si, ti});
    if (local > out.depth) {
      out.depth = local;
      out.at = hs <= ht ? Vec3(ds + 0.5 * hs * t.n) : Vec3(dt + 0.5 * ht * s.n);
    }
    if (std::max(hs, ht) <= shrink) {
      cross = false;
    } else {
      bs = hs > 0 && on_boundary(s, ds, shrink);
      bt = ht > 0 && on_boundary(t, dt, shrink);
      if (local > 0.5 * tol) w.evidence = true;
    }
  } else if (tri_tri_distance(s, t, ps, pt) > tol) {
    return;
  }
  out.near = true;
  w.features.push_back({si, ti, cross, ps, pt, hs, ht, bs, bt});
}

// Whether a face patch covers a pending candidate (an edge of the patch itself): its touching point, or
// else the corners of the common box of its two triangles (inflated by tol).
bool pending_covered(const PairCtx& c, const PairScan::Pending& pd, const std::vector<PlanarHull>& face_regions) {
  const double tol = c.tol;
  if (pd.has_point) {
    for (const auto& r : face_regions)
      if (covered(r, pd.point, tol)) return true;
    return false;
  }
  Aabb bs = tri_box(c.ma, pd.s), bt = tri_box(c.mb, pd.t);
  Aabb box;
  box.min = (bs.min.array() - tol).max(bt.min.array() - tol);
  box.max = (bs.max.array() + tol).min(bt.max.array() + tol);
  for (const auto& r : face_regions) {
    bool in = true;
    for (int k = 0; k < 8 && in; ++k)
      in = covered(r, Vec3(k & 1 ? box.max.x() : box.min.x(), k & 2 ? box.max.y() : box.min.y(),
                           k & 4 ? box.max.z() : box.min.z()), tol);
    if (in) return true;
  }
  return false;
}

// The parts may overlap (coplanar faces overlapping, or a crossing or facing penetration deeper than
// tol / 2): sample the vertices and triangle centroids of each part in the common bounding box; a sample
// inside the other closed mesh is as deep as its distance to the other's surface. This catches overlaps
// that no crossing shows (stacked boxes of one footprint sunk into each other).
void sample_overlap(const PairCtx& c, PairScan& w, PairAnalysis& out) {
  const double tol = c.tol;
  Aabb box_a = bounds(c.ma), box_b = bounds(c.mb), box;
  box.min = box_a.min.cwiseMax(box_b.min).array() - tol;
  box.max = box_a.max.cwiseMin(box_b.max).array() + tol;
  auto sample = [&](const Mesh& m, const Mesh& other, const TriTree& other_tree, bool other_closed) {
    if (!other_closed) return;   // nothing is inside a surface
    auto test = [&](const Vec3& p) {
      if (!box.overlaps(Aabb{p, p})) return;
      double d = distance_to_mesh(other, other_tree, p);
      if (d > out.depth && point_inside(other, other_tree, p)) {
        w.deep.push_back({d, -1, -1});
        out.depth = d;
        out.at = p;
      }
    };
    for (const auto& v : m.vertices) test(v);
    for (const auto& f : m.triangles) test((m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) / 3.0);
  };
  sample(c.ma, c.mb, c.tb, c.b_closed);
  sample(c.mb, c.ma, c.ta, c.a_closed);
}

// Line-to-line fits of tessellated curved surfaces cross by the facets' chord error (a pin of 87
// facets in a hole of 44): each penetration is reduced by the chord errors of its two triangles or,
// if larger, by the largest over the pair's facing triangles (a facet crossing the flat rim of a
// faceted hole pokes in by the hole's chord error); only what remains deeper than tol interferes
// (docs/blocking-rule.md, "Line-to-line fits").
bool deeper_than_chords(const PairCtx& c, const PairScan& w) {
  std::vector<double> ca = chord_errors(c.ma), cb = chord_errors(c.mb);
  double facing = 0;
  for (const auto& p : w.pieces) facing = std::max(facing, ca[p.s] + cb[p.t]);
  double excess = 0;
  for (const auto& x : w.deep)
    excess = std::max(excess, x.depth - (x.s < 0 ? facing : std::max(facing, ca[x.s] + cb[x.t])));
  return excess > c.tol;
}

bool is_covered(const Vec3& p, const std::vector<PlanarHull>& regions, double tol) {
  for (const auto& r : regions)
    if (covered(r, p, tol)) return true;
  return false;
}

// Features: a vertex or edge of one part on the face of the other gives the touched face's normal
// (clustered into edge and point patches, whose regions are returned); anything else (edge against edge,
// corner against corner) goes to `edge_edge`.
std::vector<PlanarHull> touch_patches(const PairCtx& c, const PairScan& w, const std::vector<PlanarHull>& face_regions,
                                      std::vector<std::size_t>& edge_edge, PairAnalysis& out) {
  const double tol = c.tol, shrink = c.shrink;
  std::vector<Touch> touches;
  for (std::size_t k = 0; k < w.features.size(); ++k) {
    const Feature& f = w.features[k];
    Vec3 mid = 0.5 * (f.ps + f.pt);
    if (is_covered(mid, face_regions, tol)) continue;
    Tri s = tri_of(c.ma, f.s), t = tri_of(c.mb, f.t);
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
    if (on_t) {
      Poly q = near_part(s, t, tol, shrink);
      if (q.empty()) q = {f.ps};
      touches.push_back({t.n, std::move(q)});
    }
    if (on_s) {
      Poly q = near_part(t, s, tol, shrink);
      if (q.empty()) q = {f.pt};
      touches.push_back({-s.n, std::move(q)});
    }
    if (!on_t && !on_s) edge_edge.push_back(k);
  }
  std::vector<PlanarHull> touch_regions;
  auto tclusters = cluster_normals(
      touches.size(), c.cos_tol, [&](std::size_t k) { return touches[k].n; }, [](std::size_t) { return 1.0; });
  for (const auto& cl : tclusters) {
    Vec3 n = cl.mean();
    std::vector<Vec3> pts;
    for (auto k : cl.members) pts.insert(pts.end(), touches[k].points.begin(), touches[k].points.end());
    out.patches.push_back(feature_patch(n, pts, tol));
    touch_regions.push_back(planar_hull(n, pts));
  }
  return touch_regions;
}

// The patches of one group of edge-edge contacts (connected through shared triangles).
void edge_group_patches(const PairCtx& c, const std::vector<Feature>& features, const std::vector<std::size_t>& members,
                        PairAnalysis& out) {
  std::vector<Vec3> na, nb, pts;
  auto add_unique = [&](std::vector<Vec3>& list, const Vec3& n) {
    for (const auto& m : list)
      if (m.dot(n) >= c.cos_tol) return;
    list.push_back(n);
  };
  for (auto k : members) {
    add_unique(na, tri_of(c.ma, features[k].s).n);
    add_unique(nb, tri_of(c.mb, features[k].t).n);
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
  if (!(sum.norm() < 0.3)) return out.patches.push_back(feature_patch(sum.normalized(), pts, c.tol));
  // The sides' normals do not agree (a long chain of contacts round a curved surface): no single
  // edge. Each triangle pair's own bisector, clustered, gives the contacts instead.
  std::vector<Vec3> own;
  std::vector<std::size_t> idx;
  for (auto k : members) {
    Vec3 d = tri_of(c.mb, features[k].t).n - tri_of(c.ma, features[k].s).n;
    if (d.norm() < 1e-9) continue;
    own.push_back(d.normalized());
    idx.push_back(k);
  }
  auto cl = cluster_normals(own.size(), c.cos_tol, [&](std::size_t i) { return own[i]; }, [](std::size_t) { return 1.0; });
  for (const auto& g : cl) {
    std::vector<Vec3> cpts;
    for (auto i : g.members) cpts.push_back(0.5 * (features[idx[i]].ps + features[idx[i]].pt));
    out.patches.push_back(feature_patch(g.mean(), cpts, c.tol));
  }
}

// Edge-edge contacts: connected through shared triangles; the normal bisects the two sides' normals.
void edge_patches(const PairCtx& c, const PairScan& w, const std::vector<std::size_t>& edge_edge,
                  const std::vector<PlanarHull>& touch_regions, PairAnalysis& out) {
  const auto& features = w.features;
  std::vector<std::size_t> kept;
  for (auto k : edge_edge) {
    Vec3 mid = 0.5 * (features[k].ps + features[k].pt);
    if (!is_covered(mid, touch_regions, c.tol)) kept.push_back(k);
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
  for (const auto& [root, members] : groups) edge_group_patches(c, features, members, out);
}

}  // namespace

PairAnalysis analyze_pair(const Mesh& ma, const TriTree& ta, const Mesh& mb, const TriTree& tb, double tol,
                          double angle_tolerance_deg, int closed_a, int closed_b) {
  if (!(tol > 0) || !std::isfinite(tol)) throw std::invalid_argument("analyze_pair: tolerance must be positive");
  const PairCtx c{ma, ta, mb, tb, tol, std::cos(angle_tolerance_deg * M_PI / 180.0), 1e-3 * tol, 1e-6 * tol * tol,
                  closed_a < 0 ? closed_mesh(ma) : closed_a > 0, closed_b < 0 ? closed_mesh(mb) : closed_b > 0};
  PairAnalysis out;
  PairScan w;
  for_each_close_triangle_pair(ma, ta, mb, tb, tol, [&](std::uint32_t si, std::uint32_t ti) { scan_pair(c, si, ti, w, out); });
  std::vector<PlanarHull> face_regions = face_patches(c, w, out);
  // Non-facing triangle pairs: skipped where a face patch covers them (edges of the patch itself),
  // else crossing, distance and depth.
  for (const auto& pd : w.pending)
    if (face_regions.empty() || !pending_covered(c, pd, face_regions)) examine(c, pd.s, pd.t, w, out);
  if (w.evidence) sample_overlap(c, w, out);
  out.interferes = out.depth > tol;
  if (out.interferes) out.interferes = deeper_than_chords(c, w);
  if (out.interferes) {
    // Deep overlap: crossing triangles are not contacts. Keep the face patches (gap within tol) only.
    finish(out.patches);
    return out;
  }
  std::vector<std::size_t> edge_edge;
  std::vector<PlanarHull> touch_regions = touch_patches(c, w, face_regions, edge_edge, out);
  edge_patches(c, w, edge_edge, touch_regions, out);
  finish(out.patches);
  return out;
}

}  // namespace asmplan
