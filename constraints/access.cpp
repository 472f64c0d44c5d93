// FCL predicates for tool access (paper, 8.2): the tool's primitives, grown by the tolerance, against the
// parts' BVH models. FCL 0.7 reports touching as collision (DESIGN.md), so growing the primitives by the
// tolerance makes "collide" mean "closer than the tolerance".
#include "constraints/access.h"

#include "contacts/fcl_models.h"

#include <fcl/fcl.h>
#include <algorithm>
#include <cmath>
#include <map>

namespace asmplan::constraints {

// The tool checks' own BVH of a part: oriented boxes, not the contacts stage's OBBRSS. A tool primitive
// against a mesh needs no distance (the RSS half), and an OBB tree holds about half the memory (the
// 500-part, 2M-triangle curved product built 1.2 GB of OBBRSS models here). Not AABB: FCL 0.7 copies an
// AABB model on every shape-mesh collide (only OBB, RSS, kIOS and OBBRSS have the in-place traversal).
using ToolModel = fcl::BVHModel<fcl::OBBd>;

std::shared_ptr<ToolModel> build_tool_model(const Mesh& m) {
  if (m.triangles.empty() || m.vertices.empty()) return nullptr;
  std::vector<fcl::Vector3d> v(m.vertices.begin(), m.vertices.end());
  std::vector<fcl::Triangle> t;
  t.reserve(m.triangles.size());
  for (const auto& tri : m.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
  auto model = std::make_shared<ToolModel>();
  model->beginModel(static_cast<int>(t.size()), static_cast<int>(v.size()));
  model->addSubModel(v, t);
  model->endModel();
  model->computeLocalAABB();
  return model;
}

struct GeometryCacheImpl {
  const std::vector<Mesh>& meshes;
  std::vector<Aabb> boxes;
  std::vector<std::shared_ptr<ToolModel>> models;
  std::vector<char> built;
  explicit GeometryCacheImpl(const std::vector<Mesh>& m)
      : meshes(m), boxes(m.size()), models(m.size()), built(m.size(), 0) {
    for (std::size_t k = 0; k < m.size(); ++k) boxes[k] = bounds(m[k]);
  }
  // The part's BVH, built on first use, or null for a part without triangles.
  const ToolModel* model(int k) {
    if (!built[k]) {
      models[k] = build_tool_model(meshes[k]);
      built[k] = 1;
    }
    return models[k].get();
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

bool collides(const fcl::CollisionGeometryd* g1, const fcl::Transform3d& t1, const fcl::CollisionGeometryd* g2,
              const fcl::Transform3d& t2) {
  fcl::CollisionRequestd req(1, false);
  fcl::CollisionResultd res;
  fcl::collide(g1, t1, g2, t2, req, res);
  return res.isCollision();
}

// Separating-axis test of an oriented box (centre c, axes the columns of R, half extents h) against an
// axis-aligned box: false when some axis separates them (15 candidate axes).
bool obb_overlaps_aabb(const Vec3& c, const Mat3& R, const Vec3& h, const Aabb& box) {
  const Vec3 bc = box.center(), bh = 0.5 * box.size();
  const Vec3 d = bc - c;
  auto separated = [&](const Vec3& axis) {
    double len = axis.norm();
    if (len < 1e-12) return false;
    Vec3 u = axis / len;
    double ra = h.x() * std::abs(R.col(0).dot(u)) + h.y() * std::abs(R.col(1).dot(u)) + h.z() * std::abs(R.col(2).dot(u));
    double rb = bh.x() * std::abs(u.x()) + bh.y() * std::abs(u.y()) + bh.z() * std::abs(u.z());
    return std::abs(d.dot(u)) > ra + rb;
  };
  for (int k = 0; k < 3; ++k)
    if (separated(R.col(k)) || separated(Vec3::Unit(k))) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (separated(R.col(i).cross(Vec3::Unit(j)))) return false;
  return true;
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

std::vector<int> tool_blockers(GeometryCache& cache, const Tool& tool, const ToolPose& pose, double margin,
                               const std::vector<int>& candidates) {
  auto& g = cache.impl();
  Vec3 z = pose.z.normalized();
  Vec3 x = (pose.x - pose.x.dot(z) * z).normalized();
  Vec3 y = z.cross(x);
  Mat3 R;
  R.col(0) = x; R.col(1) = y; R.col(2) = z;
  const double grow = margin + tool.engage.clearance;
  std::vector<char> blocked(g.meshes.size(), 0);
  for (const auto& p : tool.geometry) {
    std::shared_ptr<fcl::CollisionGeometryd> shape;
    fcl::Transform3d local = fcl::Transform3d::Identity();
    Vec3 half;   // half extents of the grown primitive's oriented box in its local frame
    if (p.shape == "box") {
      Vec3 ext = p.max - p.min + Vec3::Constant(2 * grow);
      shape = std::make_shared<fcl::Boxd>(ext.x(), ext.y(), ext.z());
      local.translation() = 0.5 * (p.min + p.max);
      half = 0.5 * ext;
    } else {
      Vec3 axis = p.to - p.from;
      double len = axis.norm();
      Mat3 r = len > 0 ? Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis / len).toRotationMatrix()
                       : Mat3::Identity();
      local.linear() = r;
      local.translation() = 0.5 * (p.from + p.to);
      if (p.shape == "cylinder") shape = std::make_shared<fcl::Cylinderd>(p.radius + grow, len + 2 * grow);
      else shape = std::make_shared<fcl::Capsuled>(p.radius + grow, len);
      half = Vec3(p.radius + grow, p.radius + grow, 0.5 * len + (p.shape == "cylinder" ? grow : p.radius + grow));
    }
    fcl::Transform3d world = fcl::Transform3d::Identity();
    world.linear() = R;
    world.translation() = pose.origin;
    world = world * local;
    fcl::CollisionObjectd obj(shape, world);
    obj.computeAABB();
    const auto& ab = obj.getAABB();
    Aabb box;
    box.extend(Vec3(ab.min_));
    box.extend(Vec3(ab.max_));
    fcl::Transform3d id = fcl::Transform3d::Identity();
    const Vec3 obb_c = world.translation();
    const Mat3 obb_r = world.linear();
    for (int j : candidates) {
      if (blocked[j] || !g.boxes[j].overlaps(box) || !obb_overlaps_aabb(obb_c, obb_r, half, g.boxes[j])) continue;
      const ToolModel* model = g.model(j);
      if (model && collides(shape.get(), world, model, id)) blocked[j] = 1;
    }
  }
  std::vector<int> out;
  for (int j : candidates)
    if (blocked[j]) out.push_back(j);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace asmplan::constraints
