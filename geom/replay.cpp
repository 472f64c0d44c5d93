// Replay of a plan's motions by sampled rigid poses (see replay.h; issue 21): FCL collide of offset copies,
// FCL distance to skip free stretches, a point-in-mesh test where one part's box encloses the other's.
#include "geom/replay.h"
#include "geom/mesh_props.h"

#include "geom/fcl_models.h"
#include "geom/inside.h"
#include "geom/replay_chord.h"
#include "geom/tri_tree.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <array>
#include <map>
#include <mutex>
#include <tuple>

namespace asmplan {

namespace {

using Model = fcl::BVHModel<fcl::OBBRSSd>;

// Offset directions at each vertex: the angle-weighted normal summed over the vertices welded by position
// (1e-7 of the part's size), lengthened by 1 / cos of its angle to the flattest face around it (a mitre: the
// faces of an edge or corner move by the full offset too; at most 2 times it).
std::vector<Vec3> offset_directions(const Mesh& m) {
  // Equal rounded positions weld (geom/replay_chord.h).
  std::vector<std::uint32_t> weld = welded_ids(m);
  std::size_t n_welded = 0;
  for (std::uint32_t w : weld) n_welded = std::max<std::size_t>(n_welded, w + 1u);
  std::vector<Vec3> sum(n_welded, Vec3::Zero());
  for (const auto& t : m.triangles) {
    Vec3 p[3] = {m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]};
    Vec3 n = (p[1] - p[0]).cross(p[2] - p[0]);
    if (!(n.norm() > 0)) continue;
    n.normalize();
    for (int c = 0; c < 3; ++c) {
      Vec3 a = p[(c + 1) % 3] - p[c], b = p[(c + 2) % 3] - p[c];
      if (!(a.norm() > 0) || !(b.norm() > 0)) continue;
      sum[static_cast<std::size_t>(weld[t[c]])] += std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * n;
    }
  }
  for (auto& n : sum)
    n = n.norm() > 1e-12 ? Vec3(n.normalized()) : Vec3::Zero();
  std::vector<double> lowest(n_welded, 1.0);   // least cosine between the vertex's direction and its faces
  for (const auto& t : m.triangles) {
    Vec3 n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    if (!(n.norm() > 0)) continue;
    n.normalize();
    for (int c = 0; c < 3; ++c) {
      std::size_t w = static_cast<std::size_t>(weld[t[c]]);
      lowest[w] = std::min(lowest[w], sum[w].dot(n));
    }
  }
  std::vector<Vec3> out(m.vertices.size(), Vec3::Zero());
  for (std::size_t i = 0; i < out.size(); ++i) {
    std::size_t w = static_cast<std::size_t>(weld[i]);
    out[i] = sum[w] / std::max(lowest[w], 0.5);
  }
  return out;
}

Pose interpolate(const Pose& a, const Pose& b, double u) {
  Pose p;
  p.translation = (1 - u) * a.translation + u * b.translation;
  p.rotation = a.rotation.slerp(u, b.rotation).normalized();
  return p;
}

fcl::Transform3d to_fcl(const Pose& p) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  t.linear() = p.rotation.toRotationMatrix();
  t.translation() = p.translation;
  return t;
}

Aabb posed_box(const Aabb& b, const Pose& p) {
  Aabb out;
  if (b.empty()) return out;
  for (int k = 0; k < 8; ++k) {
    Vec3 c((k & 1) ? b.max.x() : b.min.x(), (k & 2) ? b.max.y() : b.min.y(), (k & 4) ? b.max.z() : b.min.z());
    out.extend(Vec3(p.rotation * c + p.translation));
  }
  return out;
}

double box_gap(const Aabb& a, const Aabb& b) {
  Vec3 g = (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(Vec3::Zero());
  return g.norm();
}

bool encloses(const Aabb& outer, const Aabb& inner) {
  return (outer.min.array() <= inner.min.array()).all() && (outer.max.array() >= inner.max.array()).all();
}


// Does the prism swept by triangle a along the segment [0, v] meet triangle b? Separating axes of two convex
// polytopes: the faces of both, the edge-edge cross products, and in-plane edge normals (for a flat prism);
// touching counts as meeting, with a margin of eps. The chord-error allowance (replay_chord.h), one-sided:
// fa's error with its side says a's true surface may lie up to that far beyond a, away from its centre of
// curvature, so b on a's centre side poking through a's plane by less does not meet it; fa's rim k says a's
// true boundary may lie that far inside its edge k, so b beyond that edge poking in by less does not meet it.
// The same for b with fb. Null: no allowance.
bool prism_meets(const Vec3 a[3], const Vec3& v, const Vec3 b[3], double eps, const FacetAllowance* fa = nullptr,
                 const FacetAllowance* fb = nullptr) {
  Vec3 ea[4] = {a[1] - a[0], a[2] - a[1], a[0] - a[2], v};
  Vec3 eb[3] = {b[1] - b[0], b[2] - b[1], b[0] - b[2]};
  Vec3 na = ea[0].cross(a[2] - a[0]), nb = eb[0].cross(b[2] - b[0]);
  // Projections of the prism and of b on the unit axis u: [lo_a, hi_a], [lo_b, hi_b].
  auto project = [&](const Vec3& u, double& lo_a, double& hi_a, double& lo_b, double& hi_b) {
    lo_a = lo_b = 1e300;
    hi_a = hi_b = -1e300;
    for (int k = 0; k < 3; ++k) {
      double x = u.dot(a[k]), y = x + u.dot(v);
      lo_a = std::min({lo_a, x, y});
      hi_a = std::max({hi_a, x, y});
      double z = u.dot(b[k]);
      lo_b = std::min(lo_b, z);
      hi_b = std::max(hi_b, z);
    }
  };
  auto separates = [&](const Vec3& axis) {
    double len2 = axis.squaredNorm();
    if (!(len2 > 1e-30)) return false;
    double lo_a, hi_a, lo_b, hi_b;
    project(axis / std::sqrt(len2), lo_a, hi_a, lo_b, hi_b);
    return hi_a < lo_b - eps || hi_b < lo_a - eps;
  };
  // The allowance of a (a_first) or of b: the other lies beyond it along `towards` (its centre side) but c.
  auto beyond = [&](const Vec3& towards, double c, bool a_first) {
    double len2 = towards.squaredNorm();
    if (!(len2 > 1e-30)) return false;
    double lo_a, hi_a, lo_b, hi_b;
    project(towards / std::sqrt(len2), lo_a, hi_a, lo_b, hi_b);
    return a_first ? hi_a - c < lo_b - eps : hi_b - c < lo_a - eps;
  };
  if (separates(na) || separates(nb)) return false;
  if (fa) {
    if (fa->error > 0 && fa->side != 0 && beyond(double(fa->side) * na, fa->error, true)) return false;
    for (int k = 0; k < 3; ++k)
      if (fa->rim[k] > 0 && beyond(ea[k].cross(na), fa->rim[k], true)) return false;
  }
  if (fb) {
    if (fb->error > 0 && fb->side != 0 && beyond(double(fb->side) * nb, fb->error, false)) return false;
    for (int k = 0; k < 3; ++k)
      if (fb->rim[k] > 0 && beyond(eb[k].cross(nb), fb->rim[k], false)) return false;
  }
  for (int i = 0; i < 3; ++i)
    if (separates(ea[i].cross(v))) return false;
  for (const Vec3& e : ea) {
    if (separates(e.cross(na))) return false;
    for (const Vec3& f : eb)
      if (separates(e.cross(f))) return false;
  }
  for (const Vec3& f : eb)
    if (separates(f.cross(nb))) return false;
  return true;
}

// Boxes of one part's triangles in a flat tree (median splits, leaves of at most 8), for box queries.
struct BoxTree {
  struct Node {
    Aabb box;
    int left = -1, right = -1;          // children; -1 for a leaf
    std::uint32_t first = 0, count = 0; // leaf: range of `order`
  };
  std::vector<Node> nodes;
  std::vector<std::uint32_t> order;
  std::vector<Aabb> tri_box;
  std::vector<Vec3> centre;

  explicit BoxTree(const std::vector<Vec3>& vtx, const Mesh& m) {
    tri_box.resize(m.triangles.size());
    centre.resize(m.triangles.size());
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      for (int c = 0; c < 3; ++c) tri_box[t].extend(vtx[m.triangles[t][c]]);
      centre[t] = tri_box[t].center();
    }
    order.resize(m.triangles.size());
    for (std::uint32_t t = 0; t < order.size(); ++t) order[t] = t;
    if (!order.empty()) build(0, static_cast<std::uint32_t>(order.size()));
  }
  int build(std::uint32_t first, std::uint32_t count) {
    int id = static_cast<int>(nodes.size());
    nodes.emplace_back();
    Aabb box;
    for (std::uint32_t k = first; k < first + count; ++k) box.extend(tri_box[order[k]]);
    nodes[static_cast<std::size_t>(id)].box = box;
    if (count <= 8) {
      nodes[static_cast<std::size_t>(id)].first = first;
      nodes[static_cast<std::size_t>(id)].count = count;
      return id;
    }
    int axis = 0;
    box.size().maxCoeff(&axis);
    auto mid = order.begin() + first + count / 2;
    std::nth_element(order.begin() + first, mid, order.begin() + first + count, [&](std::uint32_t x, std::uint32_t y) {
      return centre[x][axis] < centre[y][axis];
    });
    int l = build(first, count / 2), r = build(first + count / 2, count - count / 2);
    nodes[static_cast<std::size_t>(id)].left = l;
    nodes[static_cast<std::size_t>(id)].right = r;
    return id;
  }
  // Calls f(t) for each triangle whose box meets `q`; stops when f returns true (and returns true).
  template <class F>
  bool any(const Aabb& q, F&& f) const {
    if (nodes.empty()) return false;
    int stack[128], top = 0;   // median splits: depth about log2(triangles / 8)
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes[static_cast<std::size_t>(stack[--top])];
      if (!n.box.overlaps(q)) continue;
      if (n.left < 0) {
        for (std::uint32_t k = n.first; k < n.first + n.count; ++k)
          if (tri_box[order[k]].overlaps(q) && f(order[k])) return true;
        continue;
      }
      if (top + 2 > 128) {   // never with median splits; a linear scan below this node keeps it exact
        for (std::uint32_t k = 0; k < order.size(); ++k)
          if (tri_box[order[k]].overlaps(q) && f(order[k])) return true;
        return false;
      }
      stack[top++] = n.left;
      stack[top++] = n.right;
    }
    return false;
  }
};

}  // namespace

// Per part, built on first use; thread-safe (std::call_once), so that steps replay on several threads.
struct ReplayData {
  struct Part {
    std::once_flag built_once, models_once, tree_once, chords_once;
    bool solid = false;                           // has triangles
    std::shared_ptr<Model> plain, inner, outer;   // FCL models of the mesh and its copies (paths only)
    Aabb box;
    bool closed = false;                          // the mesh bounds a volume (tree_once)
    Vec3 inside = Vec3::Zero();                   // a point inside it, off its surface (build_part)
    double radius = 0;                            // largest |x| of a vertex (mm), for rotations
    std::unique_ptr<TriTree> tree;                // for the point-in-mesh test, when closed (tree_once)
    std::vector<Vec3> in, out;                    // the offset copies' vertices
    std::unique_ptr<BoxTree> boxes;               // of the plain triangles, for the swept tests
    ChordErrors chords;                           // the chord-error allowance of the swept tests (chords_once)
  };
  explicit ReplayData(std::size_t n) : parts(n) {}
  std::vector<Part> parts;
};

Replayer::Replayer(const std::vector<Mesh>& meshes, double tolerance)
    : meshes_(meshes), delta_(tolerance), d_(std::make_unique<ReplayData>(meshes.size())) {
  for (std::size_t p = 0; p < meshes.size(); ++p) {   // boxes up front: a part far from every motion is never built
    d_->parts[p].box = bounds(meshes[p]);
    d_->parts[p].solid = !meshes[p].triangles.empty();
  }
}
Replayer::~Replayer() = default;

void Replayer::allow(int a, int b) { allowed_.insert({std::min(a, b), std::max(a, b)}); }

namespace {

struct PoseTest {
  bool hit = false;
  int moving = -1, staying = -1;
  std::string why;
  double gap = 1e300;   // a lower bound on the distance between the moving and the staying parts (mm)
};

}  // namespace

// Builds part p's models on first use.
// The chord-error allowance is at most this many tolerances (replay_chord.h).
constexpr double kChordCap = 3.0;

static void build_part(ReplayData::Part& r, const Mesh& m, double delta) {
  for (const auto& v : m.vertices) r.radius = std::max(r.radius, v.norm());
  if (!r.solid) return;
  std::vector<Vec3> n = offset_directions(m), in = m.vertices, out = m.vertices;
  for (std::size_t i = 0; i < in.size(); ++i) {
    in[i] -= delta * n[i];
    out[i] += delta * n[i];
  }
  // The point of the enclosure test: the first vertex moved in by half the offset (against the offset
  // direction, which points out of an outward mesh and into an inward one). A vertex itself lies on the
  // surface, where it may touch the other part: a bar resting on the floor of a frame's cavity has its
  // vertices on the frame's surface, and the parity of a ray from there is a coin toss (issue 24).
  double sign = volume_integrals(m).volume < 0 ? -1 : 1;
  r.inside = m.vertices.front() - 0.5 * sign * (out.front() - m.vertices.front());
  r.in = std::move(in);
  r.out = std::move(out);
  r.boxes = std::make_unique<BoxTree>(m.vertices, m);
}

static ReplayData::Part& prepared(ReplayData& d, const std::vector<Mesh>& meshes, int p, double delta) {
  ReplayData::Part& r = d.parts[static_cast<std::size_t>(p)];
  std::call_once(r.built_once, [&] { build_part(r, meshes[static_cast<std::size_t>(p)], delta); });
  return r;
}

// The chord errors of part p, built when a swept test first finds its triangles crossing another part's.
static const ChordErrors& chords_of(ReplayData::Part& r, const Mesh& m, double delta) {
  std::call_once(r.chords_once, [&] { r.chords = chord_errors_with_sides(m, kChordCap * delta); });
  return r.chords;
}

// The FCL models of part p, for the sampled poses of rotations and paths.
static void with_models(ReplayData::Part& r, const Mesh& m) {
  std::call_once(r.models_once, [&] {
    if (!r.solid) return;
    r.plain = build_fcl_model(m);
    r.inner = build_fcl_model(r.in, m.triangles);
    r.outer = build_fcl_model(r.out, m.triangles);
  });
}

// Whether part r bounds a volume, and its tree for the point-in-mesh test if it does.
static bool closed_with_tree(ReplayData::Part& r, const Mesh& m) {
  std::call_once(r.tree_once, [&] {
    r.closed = closed_mesh(m);
    if (r.closed) r.tree = std::make_unique<TriTree>(build_tri_tree(m));
  });
  return r.closed;
}

namespace {

// The rule of replay.h at one sampled pose: every moving part against every staying one; also a lower bound
// on their distance, so that free stretches can be skipped.
struct PoseTester {
  const std::vector<Mesh>& meshes;
  ReplayData& d;
  const std::set<std::pair<int, int>>& allowed;
  const std::vector<int>& mv;
  const std::vector<int>& st;
  double h;
  std::atomic<long>& collides;
  int skip_distance = 0, skip_next = 1;   // exact distances are skipped while they keep coming out small
  fcl::CollisionRequestd creq;
  fcl::DistanceRequestd dreq;

  bool collide(const std::shared_ptr<Model>& model, const fcl::Transform3d& tf, const fcl::CollisionObjectd& so) {
    fcl::CollisionObjectd mo(model, tf);
    mo.computeAABB();
    fcl::CollisionResultd r;
    ++collides;
    return fcl::collide(&mo, &so, creq, r) > 0;
  }
  // One closed part holding the other whole (no surface crosses): a point of one inside the other.
  bool enclosed(int m, int s, const Aabb& bm, const Pose& pose) {
    ReplayData::Part& pm = d.parts[static_cast<std::size_t>(m)];
    ReplayData::Part& ps = d.parts[static_cast<std::size_t>(s)];
    if (!encloses(bm, ps.box) && !encloses(ps.box, bm)) return false;
    const Mesh& ms = meshes[static_cast<std::size_t>(s)];
    const Mesh& mm = meshes[static_cast<std::size_t>(m)];
    if (encloses(bm, ps.box) && !ms.vertices.empty() && closed_with_tree(pm, mm)) {
      if (point_inside(mm, *pm.tree, Vec3(pose.rotation.conjugate() * (ps.inside - pose.translation)))) return true;
    }
    if (encloses(ps.box, bm) && !mm.vertices.empty() && closed_with_tree(ps, ms)) {
      return point_inside(ms, *ps.tree, Vec3(pose.rotation * pm.inside + pose.translation));
    }
    return false;
  }
  // The moving parts at `pose` (and `back`: delta earlier along the motion) against the staying parts.
  PoseTest operator()(const Pose& pose, const Pose& back) {
    PoseTest t;
    fcl::Transform3d at = to_fcl(pose), at_back = to_fcl(back);
    bool want_distance = skip_distance == 0;
    for (int m : mv) {
      ReplayData::Part& pm = d.parts[static_cast<std::size_t>(m)];
      Aabb bm = posed_box(pm.box, pose);
      for (int s : st) {
        if (allowed.count({std::min(m, s), std::max(m, s)})) continue;
        ReplayData::Part& ps = d.parts[static_cast<std::size_t>(s)];
        double g = box_gap(bm, ps.box);
        if (g > h) { t.gap = std::min(t.gap, g); continue; }
        fcl::CollisionObjectd so(ps.plain);
        so.computeAABB();
        if (collide(pm.inner, at, so)) {
          t.gap = 0;
          if (collide(pm.outer, at, so) && collide(pm.plain, at_back, so)) {
            t.hit = true; t.moving = m; t.staying = s; t.why = "surfaces cross";
            return t;
          }
          continue;
        }
        if (enclosed(m, s, bm, pose)) {
          t.hit = true; t.moving = m; t.staying = s; t.why = "encloses";
          return t;
        }
        if (!want_distance) { t.gap = 0; continue; }
        fcl::CollisionObjectd mo(pm.inner, at);
        mo.computeAABB();
        fcl::DistanceResultd dr;
        fcl::distance(&mo, &so, dreq, dr);
        t.gap = std::min(t.gap, std::max(0.0, dr.min_distance));
      }
    }
    if (!want_distance) --skip_distance;
    else if (t.gap < 4 * h) { skip_distance = skip_next; skip_next = std::min(2 * skip_next, 64); }
    else skip_next = 1;
    return t;
  }
};

}  // namespace

ReplayHit Replayer::run(const std::vector<int>& moving, const std::vector<int>& staying, const std::vector<Pose>& path) {
  ReplayHit result;
  std::vector<int> mv, st;
  double radius = 0;
  for (int p : moving) {
    ReplayData::Part& r = prepared(*d_, meshes_, p, delta_);
    with_models(r, meshes_[static_cast<std::size_t>(p)]);
    if (!r.plain) continue;
    mv.push_back(p);
    radius = std::max(radius, r.radius);
  }
  for (int p : staying) {
    ReplayData::Part& r = prepared(*d_, meshes_, p, delta_);
    with_models(r, meshes_[static_cast<std::size_t>(p)]);
    if (r.plain) st.push_back(p);
  }
  if (mv.empty() || st.empty() || path.empty()) return result;
  // No point moves more than h between two tested poses: delta, and at most half of each moving part's
  // largest extent; a part swallowed whole between two poses is caught by PoseTester::enclosed.
  double h = delta_;
  for (int p : mv) {
    Vec3 size = d_->parts[static_cast<std::size_t>(p)].box.size();
    if (size.maxCoeff() > 0) h = std::min(h, 0.5 * size.maxCoeff());
  }
  h = std::max(h, 1e-9);
  PoseTester test{meshes_, *d_, allowed_, mv, st, h, collides_};
  // Remaining travel (mm of the path's translation, plus the turn times the radius) from pose k on.
  std::vector<double> speed(path.size(), 0.0), ahead(path.size() + 1, 0.0);
  for (std::size_t k = 0; k + 1 < path.size(); ++k)
    speed[k] = (path[k + 1].translation - path[k].translation).norm() +
               path[k].rotation.angularDistance(path[k + 1].rotation) * radius;
  for (std::size_t k = path.size() - 1; k-- > 0;) ahead[k] = ahead[k + 1] + speed[k];
  for (std::size_t k = 0; k < path.size(); ++k) {
    if (k + 1 == path.size()) {   // the last pose (a one-pose path, or the end of the last segment)
      ++poses_;
      Pose back = k > 0 && speed[k - 1] > 0
                      ? interpolate(path[k - 1], path[k], std::max(0.0, 1 - delta_ / speed[k - 1]))
                      : path[k];
      PoseTest t = test(path[k], back);
      if (t.hit) { result.hit = true; result.moving = t.moving; result.staying = t.staying; result.why = t.why; }
      break;
    }
    if (!(speed[k] > 0)) continue;
    if (path[k].rotation.angularDistance(path[k + 1].rotation) < 1e-12) {   // a straight leg: swept exactly
      ReplayHit h = straight_leg(moving, staying, path[k].rotation, path[k].translation, path[k + 1].translation);
      if (h.hit) {
        h.travel = ahead[k + 1];
        return h;
      }
      continue;
    }
    for (double u = 0; u < 1;) {
      Pose pose = interpolate(path[k], path[k + 1], u);
      Pose back = interpolate(path[k], path[k + 1], std::max(0.0, u - delta_ / speed[k]));
      ++poses_;
      PoseTest t = test(pose, back);
      if (t.hit) {
        result.hit = true; result.moving = t.moving; result.staying = t.staying; result.why = t.why;
        result.travel = ahead[k + 1] + (1 - u) * speed[k];
        return result;
      }
      u += std::max(h, 0.95 * t.gap) / speed[k];
    }
  }
  return result;
}

ReplayHit Replayer::path(const std::vector<int>& moving, const std::vector<int>& staying, const std::vector<Pose>& path) {
  return run(moving, staying, path);
}

// Does the copy `vtx` of mesh mm, translated from `from` to `to`, meet the staying mesh ms anywhere on the way?
// Exact: each moving triangle's prism against the staying triangles whose boxes meet the prism's box; a pair
// that meets is tested again with the chord-error allowance of both triangles (replay_chord.h), whose errors
// `chords()` gives (moving, staying) on first need.
template <class Chords>
static bool swept_meets(const Mesh& mm, const std::vector<Vec3>& vtx, const Vec3& from, const Vec3& to, const Mesh& ms,
                        const BoxTree& tree, double eps, Chords&& chords, Vec3& at) {
  const ChordErrors *cm = nullptr, *cs = nullptr;
  Vec3 v = to - from;
  // The staying triangles within the box swept by the whole copy, and their box: most pairs end here.
  Aabb whole;
  for (const Vec3& p : vtx) whole.extend(p);
  if (whole.empty()) return false;
  Aabb swept = whole;
  swept.extend(Vec3(whole.min + from));
  swept.extend(Vec3(whole.max + from));
  swept.extend(Vec3(whole.min + to));
  swept.extend(Vec3(whole.max + to));
  swept.min.array() -= eps;
  swept.max.array() += eps;
  Aabb near;
  tree.any(swept, [&](std::uint32_t tb) {
    near.extend(tree.tri_box[tb]);
    return false;
  });
  if (near.empty()) return false;
  near.min.array() -= eps;
  near.max.array() += eps;
  for (std::size_t ta = 0; ta < mm.triangles.size(); ++ta) {
    const auto& t = mm.triangles[ta];
    Vec3 a[3] = {vtx[t[0]] + from, vtx[t[1]] + from, vtx[t[2]] + from};
    Aabb q;
    for (const Vec3& p : a) {
      q.extend(p);
      q.extend(Vec3(p + v));
    }
    q.min.array() -= eps;
    q.max.array() += eps;
    if (!q.overlaps(near)) continue;
    bool met = tree.any(q, [&](std::uint32_t tb) {
      const auto& u = ms.triangles[tb];
      Vec3 b[3] = {ms.vertices[u[0]], ms.vertices[u[1]], ms.vertices[u[2]]};
      if (!prism_meets(a, v, b, eps)) return false;
      if (!cm) std::tie(cm, cs) = chords();
      if ((cm->any || cs->any) &&
          !prism_meets(a, v, b, eps, cm->any ? &cm->facet[ta] : nullptr, cs->any ? &cs->facet[tb] : nullptr))
        return false;
      at = (b[0] + b[1] + b[2]) / 3;
      return true;
    });
    if (met) return true;
  }
  return false;
}

// The moving parts turned by `rotation`, carried from `from` to `to` (a straight leg), swept exactly against the
// staying ones: a pair collides when the copy offset by -delta, the copy offset by +delta and the part itself
// stopped delta short of `to` all meet the staying part (replay.h).
ReplayHit Replayer::straight_leg(const std::vector<int>& moving, const std::vector<int>& staying,
                                 const Eigen::Quaterniond& rotation, const Vec3& from, const Vec3& to) {
  ReplayHit result;
  Vec3 leg = to - from;
  Vec3 short_of = leg.norm() > delta_ ? Vec3(to - delta_ * leg.normalized()) : from;
  Eigen::Matrix3d R = rotation.toRotationMatrix();
  bool turns = !R.isIdentity(0);
  auto turned = [&](const std::vector<Vec3>& v) {
    std::vector<Vec3> out(v.size());
    for (std::size_t k = 0; k < v.size(); ++k) out[k] = R * v[k];
    return out;
  };
  for (int m : moving) {
    if (!d_->parts[static_cast<std::size_t>(m)].solid) continue;
    ReplayData::Part& pm = prepared(*d_, meshes_, m, delta_);
    const Mesh& mm = meshes_[static_cast<std::size_t>(m)];
    Pose at_from, at_to;
    at_from.rotation = at_to.rotation = rotation;
    at_from.translation = from;
    at_to.translation = to;
    Aabb swept = posed_box(pm.box, at_from);
    swept.extend(posed_box(pm.box, at_to));
    std::vector<Vec3> in_turned, out_turned, plain_turned;   // turned on first need (a path's turned leg)
    const std::vector<Vec3>*in = &pm.in, *out = &pm.out, *plain = &mm.vertices;
    for (int s : staying) {
      if (allowed_.count({std::min(m, s), std::max(m, s)})) continue;
      const ReplayData::Part& box_of_s = d_->parts[static_cast<std::size_t>(s)];
      if (!box_of_s.solid || !swept.overlaps(box_of_s.box, 2 * delta_)) continue;
      ReplayData::Part& ps = prepared(*d_, meshes_, s, delta_);
      const Mesh& ms = meshes_[static_cast<std::size_t>(s)];
      double eps = 1e-9 * std::max(1.0, std::max(pm.box.diagonal(), ps.box.diagonal()));
      if (turns && in_turned.empty()) {
        in_turned = turned(pm.in);
        out_turned = turned(pm.out);
        plain_turned = turned(mm.vertices);
        in = &in_turned;
        out = &out_turned;
        plain = &plain_turned;
      }
      ++poses_;
      Vec3 at = Vec3::Zero(), at2 = Vec3::Zero();
      collides_ += 1;
      auto chords = [&] { return std::make_pair(&chords_of(pm, mm, delta_), &chords_of(ps, ms, delta_)); };
      if (!swept_meets(mm, *in, from, to, ms, *ps.boxes, eps, chords, at)) continue;
      collides_ += 2;
      if (!swept_meets(mm, *out, from, to, ms, *ps.boxes, eps, chords, at2)) continue;
      if (!swept_meets(mm, *plain, from, short_of, ms, *ps.boxes, eps, chords, at2)) continue;
      result.hit = true;
      result.moving = m;
      result.staying = s;
      result.why = "surfaces cross";
      result.at = at;
      return result;
    }
  }
  return result;
}

// From beyond the staying parts' extent along -d (every moving point behind every staying one) to the
// assembled placement.
ReplayHit Replayer::translation(const std::vector<int>& moving, const std::vector<int>& staying, const Vec3& dir) {
  Vec3 d = dir.normalized();
  double lead = -1e300, tail = 1e300;   // over the parts' boxes: a longer travel than needed, never shorter
  auto extent = [&](int p, bool hi) {
    const Aabb& b = d_->parts[static_cast<std::size_t>(p)].box;
    double x = 0;
    for (int k = 0; k < 3; ++k) x += (d[k] >= 0) == hi ? d[k] * b.max[k] : d[k] * b.min[k];
    return x;
  };
  for (int p : moving)
    if (d_->parts[static_cast<std::size_t>(p)].solid) lead = std::max(lead, extent(p, true));
  for (int p : staying)
    if (d_->parts[static_cast<std::size_t>(p)].solid) tail = std::min(tail, extent(p, false));
  if (lead < -1e299 || tail > 1e299) return {};
  double travel = std::max(0.0, lead - tail) + 4 * delta_ + 1e-6;
  ReplayHit h = straight_leg(moving, staying, Eigen::Quaterniond::Identity(), -travel * d, Vec3::Zero());
  if (h.hit) h.travel = std::max(0.0, d.dot(h.at) - lead);
  return h;
}

ReplayHit Replayer::removal(int i, int j, const Vec3& d) { return translation({i}, {j}, -d); }

}  // namespace asmplan
