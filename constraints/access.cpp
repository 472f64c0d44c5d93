// FCL predicates for tool access (paper, 8.2): the tool's primitives, grown by the tolerance, against the
// parts' BVH models. FCL 0.7 reports touching as collision (DESIGN.md), so growing the primitives by the
// tolerance makes "collide" mean "closer than the tolerance".
#include "constraints/access.h"

#include "geom/tri_tree.h"
#include "core/claims.h"

#include <fcl/fcl.h>
#include <algorithm>
#include <cmath>
#include <atomic>
#include <map>
#include <thread>

namespace asmplan::constraints {

// The tool checks' own BVH of a part: our axis-aligned box tree over its triangles (geom/tri_tree.h),
// with FCL's narrow phase (libccd GJK, the same shape-triangle test FCL's own mesh traversal runs at its
// leaves) on the triangles near the tool. FCL's OBB trees cost more to build than the tool checks
// themselves: on the 500-part, 2M-triangle curved product the approach envelopes (as long as the product)
// reach most parts, and the constraint hooks took 7.4 s and 740 MB, most of it fitting OBBs (perf); with
// the box trees (and lazy options, constraints.cpp) 0.8 s and 133 MB. The answers are the same: the
// culling is conservative and the leaf test is FCL's.
//
// Trees are built on first use by any thread (the tool checks run on the planner's thread and on the
// worker that warms them, constraints.cpp), each once (core/claims.h): a thread waits only for a tree the
// other one is building at that moment.
struct GeometryCacheImpl {
  const std::vector<Mesh>& meshes;
  std::vector<Aabb> boxes;
  std::vector<TriTree> trees;
  ClaimSlots built;
  explicit GeometryCacheImpl(const std::vector<Mesh>& m) : meshes(m), boxes(m.size()), trees(m.size()), built(m.size()) {
    for (std::size_t k = 0; k < m.size(); ++k) boxes[k] = bounds(m[k]);
  }
  // The part's tree (empty for a part without triangles).
  const TriTree& tree(int k) {
    built.ensure(k, [&] { trees[k] = build_tri_tree(meshes[k]); });
    return trees[k];
  }
};

GeometryCache::GeometryCache(const std::vector<Mesh>& meshes) : impl_(std::make_unique<GeometryCacheImpl>(meshes)) {}
GeometryCache::~GeometryCache() = default;

const std::vector<Mesh>& GeometryCache::meshes() const { return impl_->meshes; }
const Aabb& GeometryCache::box(int part) const { return impl_->boxes[part]; }
Aabb GeometryCache::product_box() const {
  Aabb b;
  for (const auto& x : impl_->boxes) b.extend(x);
  return b;
}

namespace {

// The oriented box (centre c, axes the columns of R, half extents h) of a tool primitive placed in the
// product frame, with the separating-axis test against axis-aligned boxes (false when an axis separates).
// The box's separating-axis candidates against axis-aligned boxes are fixed (its 3 axes, the 3 world
// axes and their 9 cross products), and so are its centre's and its own radius's projections on them:
// computed once, so that testing a tree node costs 15 dot products.
struct PlacedBox {
  Vec3 c = Vec3::Zero();
  Mat3 R = Mat3::Identity();
  Vec3 h = Vec3::Zero();
  Aabb box;   // its axis-aligned bounds: the cheap test before the separating axes
  std::vector<Vec3> axes;        // unit
  std::vector<double> centre;    // c . axis
  std::vector<double> radius;    // the box's half width along axis
  PlacedBox() = default;
  PlacedBox(const Vec3& c_, const Mat3& R_, const Vec3& h_, const Aabb& box_) : c(c_), R(R_), h(h_), box(box_) {
    auto add = [&](const Vec3& a) {
      double len = a.norm();
      if (len < 1e-12) return;
      Vec3 u = a / len;
      axes.push_back(u);
      centre.push_back(c.dot(u));
      radius.push_back(h.x() * std::abs(R.col(0).dot(u)) + h.y() * std::abs(R.col(1).dot(u)) + h.z() * std::abs(R.col(2).dot(u)));
    };
    for (int k = 0; k < 3; ++k) add(R.col(k));
    for (int k = 0; k < 3; ++k) add(Vec3::Unit(k));
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) add(R.col(i).cross(Vec3::Unit(j)));
  }
  bool meets(const Aabb& b) const {
    if (!box.overlaps(b)) return false;
    const Vec3 bc = b.center(), bh = 0.5 * b.size();
    for (std::size_t k = 0; k < axes.size(); ++k) {
      const Vec3& u = axes[k];
      double rb = bh.x() * std::abs(u.x()) + bh.y() * std::abs(u.y()) + bh.z() * std::abs(u.z());
      if (std::abs(bc.dot(u) - centre[k]) > radius[k] + rb) return false;
    }
    return true;
  }
};

// The separating-axis test of the oriented box `ob` against triangle (p1, p2, p3), with a band `eps` (mm)
// either side: 1 when an axis separates them by more than eps (no contact), 2 when `box_shape` (the
// primitive is the box itself) and a vertex lies inside the box by more than eps (contact), 0 otherwise
// (FCL decides). Outside the band FCL's answer is the same (its libccd tolerance is 1e-6 mm); the test
// only spares the costly libccd call for triangles that are clearly apart or clearly inside.
int box_triangle_sat(const PlacedBox& ob, const Vec3& p1, const Vec3& p2, const Vec3& p3, bool box_shape, double eps) {
  const Vec3 a = p1 - ob.c, b = p2 - ob.c, c = p3 - ob.c;
  auto apart = [&](const Vec3& u) {
    const double len = u.norm();
    if (len < 1e-12) return false;
    const double pa = a.dot(u), pb = b.dot(u), pc = c.dot(u);
    const double r = ob.h.x() * std::abs(ob.R.col(0).dot(u)) + ob.h.y() * std::abs(ob.R.col(1).dot(u)) +
                     ob.h.z() * std::abs(ob.R.col(2).dot(u));
    return std::min({pa, pb, pc}) > r + eps * len || std::max({pa, pb, pc}) < -r - eps * len;
  };
  for (int k = 0; k < 3; ++k)
    if (apart(ob.R.col(k))) return 1;
  const Vec3 e0 = b - a, e1 = c - b, e2 = a - c;
  if (apart(e0.cross(e1))) return 1;
  for (int k = 0; k < 3; ++k)
    if (apart(ob.R.col(k).cross(e0)) || apart(ob.R.col(k).cross(e1)) || apart(ob.R.col(k).cross(e2))) return 1;
  if (box_shape)
    for (const Vec3* v : {&a, &b, &c}) {
      const Vec3 l = ob.R.transpose() * *v;
      if ((l.cwiseAbs().array() < ob.h.array() - eps).all()) return 2;
    }
  return 0;
}

// Band of the shortcut above, mm: a hundred times FCL's libccd tolerance.
constexpr double kSatBand = 1e-4;

// Does the primitive `shape` at `world` (inside the oriented box `ob`) touch triangle `t` of m? FCL's
// shape-triangle test (libccd), after the cheap tests: the triangle's box against `ob`, then the
// separating axes of `ob` (box_triangle_sat).
template <class Shape>
bool shape_hits_triangle(const fcl::detail::GJKSolver_libccd<double>& solver, const Shape& shape,
                         const fcl::Transform3d& world, const PlacedBox& ob, bool box_shape, const Mesh& m,
                         std::uint32_t t) {
  const auto& tri = m.triangles[t];
  const Vec3 &p1 = m.vertices[tri[0]], &p2 = m.vertices[tri[1]], &p3 = m.vertices[tri[2]];
  Aabb tb;
  tb.extend(p1); tb.extend(p2); tb.extend(p3);
  if (!ob.meets(tb)) return false;
  const int sat = box_triangle_sat(ob, p1, p2, p3, box_shape, kSatBand);
  if (sat == 1) return false;
  if (sat == 2) return true;
  return solver.shapeTriangleIntersect(shape, world, p1, p2, p3);
}

// Does the primitive `shape` at `world` (inside the oriented box `ob`) touch a triangle of mesh m? Tries
// `*warm` first (a triangle that touched it at the previous swing angle, or -1), then descends m's box
// tree where the node boxes meet `ob`, testing the triangles there (shape_hits_triangle); stops at the
// first hit and leaves it in *warm. The warm start changes which hit is found first, never whether.
template <class Shape>
bool shape_hits_mesh(const Shape& shape, const fcl::Transform3d& world, const PlacedBox& ob, bool box_shape,
                     const Mesh& m, const TriTree& t, long* warm) {
  if (t.nodes.empty()) return false;
  fcl::detail::GJKSolver_libccd<double> solver;
  if (*warm >= 0 && shape_hits_triangle(solver, shape, world, ob, box_shape, m, static_cast<std::uint32_t>(*warm)))
    return true;
  std::vector<std::uint32_t> stack = {0};
  while (!stack.empty()) {
    const TriTree::Node& node = t.nodes[stack.back()];
    stack.pop_back();
    if (!ob.meets(node.box)) continue;
    if (node.count == 0) {
      stack.push_back(node.first);
      stack.push_back(node.first + 1);
      continue;
    }
    for (std::uint32_t k = node.first; k < node.first + node.count; ++k)
      if (shape_hits_triangle(solver, shape, world, ob, box_shape, m, t.order[k])) {
        *warm = t.order[k];
        return true;
      }
  }
  return false;
}

}  // namespace

ToolPose ToolPose::turned(double deg) const {
  ToolPose p = *this;
  p.x = Eigen::AngleAxisd(deg * M_PI / 180, z.normalized()) * x;
  return p;
}

Tool approach_envelope(const Tool& tool, const Vec3& u_in, double length) {
  Tool t = tool;
  t.geometry.clear();
  t.box = Aabb();
  Vec3 u = u_in.normalized();
  for (const auto& p : tool.geometry) {
    ToolPrimitive q = p;
    Vec3 axis = p.to - p.from;
    if (p.shape != "box" && axis.norm() > 0 && std::abs(axis.normalized().dot(u)) > 1 - 1e-9) {
      if (axis.dot(u) > 0) q.to += length * u;
      else q.from += length * u;
    } else {
      Aabb b;
      if (p.shape == "box") { b.extend(p.min); b.extend(p.max); }
      else {
        Vec3 r = Vec3::Constant(p.radius);
        b.extend(p.from - r); b.extend(p.from + r); b.extend(p.to - r); b.extend(p.to + r);
      }
      q.shape = "box";
      q.min = b.min.cwiseMin(b.min + length * u);
      q.max = b.max.cwiseMax(b.max + length * u);
    }
    t.geometry.push_back(q);
    if (q.shape == "box") { t.box.extend(q.min); t.box.extend(q.max); }
    else {
      Vec3 r = Vec3::Constant(q.radius);
      t.box.extend(q.from - r); t.box.extend(q.from + r); t.box.extend(q.to - r); t.box.extend(q.to + r);
    }
  }
  return t;
}

bool tool_is_axisymmetric(const Tool& tool) {
  for (const auto& p : tool.geometry) {
    if (p.shape == "box") return false;
    if (std::hypot(p.from.x(), p.from.y()) > 1e-9 || std::hypot(p.to.x(), p.to.y()) > 1e-9) return false;
  }
  return true;
}

namespace {

// A tool primitive grown by margin + clearance and placed in the product frame.
struct PlacedPrimitive {
  std::shared_ptr<fcl::ShapeBased> shape;
  fcl::Transform3d world;
  PlacedBox ob;
  std::string kind;   // "box", "cylinder" or "capsule"
};

std::vector<PlacedPrimitive> place(const Tool& tool, const ToolPose& pose, double margin) {
  Vec3 z = pose.z.normalized();
  Vec3 x = (pose.x - pose.x.dot(z) * z).normalized();
  Vec3 y = z.cross(x);
  Mat3 R;
  R.col(0) = x; R.col(1) = y; R.col(2) = z;
  const double grow = margin + tool.engage.clearance;
  std::vector<PlacedPrimitive> out;
  for (const auto& p : tool.geometry) {
    PlacedPrimitive q;
    q.kind = p.shape;
    fcl::Transform3d local = fcl::Transform3d::Identity();
    Vec3 half;   // half extents of the grown primitive's oriented box in its local frame
    if (p.shape == "box") {
      Vec3 ext = p.max - p.min + Vec3::Constant(2 * grow);
      q.shape = std::make_shared<fcl::Boxd>(ext.x(), ext.y(), ext.z());
      local.translation() = 0.5 * (p.min + p.max);
      half = 0.5 * ext;
    } else {
      Vec3 axis = p.to - p.from;
      double len = axis.norm();
      Mat3 r = len > 0 ? Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis / len).toRotationMatrix()
                       : Mat3::Identity();
      local.linear() = r;
      local.translation() = 0.5 * (p.from + p.to);
      if (p.shape == "cylinder") q.shape = std::make_shared<fcl::Cylinderd>(p.radius + grow, len + 2 * grow);
      else q.shape = std::make_shared<fcl::Capsuled>(p.radius + grow, len);
      half = Vec3(p.radius + grow, p.radius + grow, 0.5 * len + (p.shape == "cylinder" ? grow : p.radius + grow));
    }
    fcl::Transform3d world = fcl::Transform3d::Identity();
    world.linear() = R;
    world.translation() = pose.origin;
    q.world = world * local;
    // The axis-aligned bounds of the oriented box, c +- |R| h. Not FCL's computeAABB: for a rotated object
    // that bounds the shape's bounding sphere, a cube as wide as the primitive is long, so that a long
    // approach envelope at any swing angle but 0 reached every part of the product.
    const Vec3 c = q.world.translation();
    const Vec3 reach = q.world.linear().cwiseAbs() * half;
    Aabb box;
    box.extend(c - reach);
    box.extend(c + reach);
    q.ob = PlacedBox{c, q.world.linear(), half, box};
    out.push_back(std::move(q));
  }
  return out;
}

bool hits_part(const PlacedPrimitive& q, const Mesh& m, const TriTree& t, long* warm) {
  if (q.kind == "box") return shape_hits_mesh(static_cast<const fcl::Boxd&>(*q.shape), q.world, q.ob, true, m, t, warm);
  if (q.kind == "cylinder")
    return shape_hits_mesh(static_cast<const fcl::Cylinderd&>(*q.shape), q.world, q.ob, false, m, t, warm);
  return shape_hits_mesh(static_cast<const fcl::Capsuled&>(*q.shape), q.world, q.ob, false, m, t, warm);
}

}  // namespace

Aabb tool_bounds(const Tool& tool, const ToolPose& pose, double margin) {
  Aabb b;
  for (const auto& q : place(tool, pose, margin)) b.extend(q.ob.box);
  return b;
}

// A probe's state: the primitives at each pose, the memo per (pose, candidate) (-1 not yet tested, 0 clear,
// 1 hit) and per (candidate, primitive) the triangle it touched last (shape_hits_mesh's warm start: on a
// tool turning about its axis the triangle touched at one angle is most often touched at the next).
struct ToolProbeImpl {
  GeometryCache* cache = nullptr;
  std::vector<std::vector<PlacedPrimitive>> placed;
  std::vector<int> candidates;
  std::vector<signed char> memo;   // [pose * candidates + c]
  std::vector<long> warm;          // [c * primitives + p]
  std::size_t primitives = 0;
  long tests = 0;
};

ToolProbe::ToolProbe(GeometryCache& cache, const Tool& tool, const std::vector<ToolPose>& poses, double margin,
                     std::vector<int> candidates)
    : impl_(std::make_unique<ToolProbeImpl>()) {
  auto& m = *impl_;
  m.cache = &cache;
  for (const auto& pose : poses) m.placed.push_back(place(tool, pose, margin));
  m.candidates = std::move(candidates);
  m.primitives = tool.geometry.size();
  m.memo.assign(poses.size() * m.candidates.size(), -1);
  m.warm.assign(m.candidates.size() * m.primitives, -1);
}
ToolProbe::~ToolProbe() = default;
ToolProbe::ToolProbe(ToolProbe&&) noexcept = default;
ToolProbe& ToolProbe::operator=(ToolProbe&&) noexcept = default;
int ToolProbe::poses() const { return static_cast<int>(impl_->placed.size()); }
const std::vector<int>& ToolProbe::candidates() const { return impl_->candidates; }
long ToolProbe::tests() const { return impl_->tests; }

int ToolProbe::known(int a, std::size_t c) const { return impl_->memo[static_cast<std::size_t>(a) * impl_->candidates.size() + c]; }

bool ToolProbe::hits(int a, std::size_t c) {
  auto& m = *impl_;
  signed char& r = m.memo[static_cast<std::size_t>(a) * m.candidates.size() + c];
  if (r >= 0) return r == 1;
  ++m.tests;
  auto& g = m.cache->impl();
  const int j = m.candidates[c];
  r = 0;
  for (std::size_t p = 0; p < m.placed[a].size(); ++p) {
    const PlacedPrimitive& q = m.placed[a][p];
    if (q.ob.meets(g.boxes[j]) && hits_part(q, g.meshes[j], g.tree(j), &m.warm[c * m.primitives + p])) {
      r = 1;
      break;
    }
  }
  return r == 1;
}

std::vector<int> ToolProbe::blockers(int a) {
  std::vector<int> out;
  for (std::size_t c = 0; c < impl_->candidates.size(); ++c)
    if (hits(a, c)) out.push_back(impl_->candidates[c]);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<int> tool_blockers(GeometryCache& cache, const Tool& tool, const ToolPose& pose, double margin,
                               const std::vector<int>& candidates) {
  return ToolProbe(cache, tool, {pose}, margin, candidates).blockers(0);
}

std::vector<ToolPose> swing_poses(const ToolPose& pose, int angles, double step_deg) {
  std::vector<ToolPose> poses;
  for (int a = 0; a < angles; ++a) poses.push_back(pose.turned(a * step_deg));
  return poses;
}

std::vector<std::vector<int>> tool_blockers_turning(GeometryCache& cache, const Tool& tool, const ToolPose& pose,
                                                    double margin, const std::vector<int>& candidates, int angles,
                                                    double step_deg) {
  ToolProbe probe(cache, tool, swing_poses(pose, angles, step_deg), margin, candidates);
  std::vector<std::vector<int>> out;
  for (int a = 0; a < angles; ++a) out.push_back(probe.blockers(a));
  return out;
}

}  // namespace asmplan::constraints
