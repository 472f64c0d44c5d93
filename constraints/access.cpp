// FCL predicates for fastener paths and tool access (paper, 8.2, 8.4). FCL 0.7 facts (DESIGN.md): mesh
// collide reports touching as collision and continuous collision is unreliable, so the translation to
// infinity is tested as the swept boundary of the eroded mesh (a triangle soup) against each part's BVH.
#include "constraints/access.h"

#include <fcl/fcl.h>
#include <algorithm>
#include <cmath>
#include <map>

namespace asmplan::constraints {

using Bvh = fcl::BVHModel<fcl::OBBRSSd>;

struct GeometryCacheImpl {
  const std::vector<Mesh>& meshes;
  std::vector<Aabb> boxes;
  std::vector<std::shared_ptr<Bvh>> models;
  explicit GeometryCacheImpl(const std::vector<Mesh>& m) : meshes(m), boxes(m.size()), models(m.size()) {
    for (std::size_t k = 0; k < m.size(); ++k) boxes[k] = bounds(m[k]);
  }
  std::shared_ptr<Bvh> model(int k) {
    if (!models[k]) models[k] = build(meshes[k].vertices, meshes[k].triangles);
    return models[k];
  }
  static std::shared_ptr<Bvh> build(const std::vector<Vec3>& v, const std::vector<std::array<std::uint32_t, 3>>& t) {
    auto bvh = std::make_shared<Bvh>();
    std::vector<fcl::Vector3d> pts(v.begin(), v.end());
    std::vector<fcl::Triangle> tris;
    tris.reserve(t.size());
    for (const auto& tri : t) tris.emplace_back(tri[0], tri[1], tri[2]);
    bvh->beginModel(static_cast<int>(tris.size()), static_cast<int>(pts.size()));
    bvh->addSubModel(pts, tris);
    bvh->endModel();
    return bvh;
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

// Möller-Trumbore: the ray p + s d, s in [0, smax], crosses triangle (a, b, c).
bool ray_hits(const Vec3& p, const Vec3& d, double smax, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 e1 = b - a, e2 = c - a, h = d.cross(e2);
  double det = e1.dot(h);
  if (std::abs(det) < 1e-14 * e1.norm() * e2.norm()) return false;
  Vec3 s = p - a;
  double u = s.dot(h) / det;
  if (u < 0 || u > 1) return false;
  Vec3 q = s.cross(e1);
  double v = d.dot(q) / det;
  if (v < 0 || u + v > 1) return false;
  double t = e2.dot(q) / det;
  return t >= 0 && t <= smax;
}

}  // namespace

std::vector<int> sweep_blockers(GeometryCache& cache, int moving, const Vec3& dir_in, double erode,
                                const std::vector<int>& candidates) {
  auto& g = cache.impl();
  const Mesh& m = g.meshes[moving];
  Vec3 d = dir_in.normalized();
  // Erode along the area-weighted vertex normals.
  std::vector<Vec3> normals(m.vertices.size(), Vec3::Zero());
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    Vec3 n = face_normal(m, t) * face_area(m, t);
    for (int k = 0; k < 3; ++k) normals[m.triangles[t][k]] += n;
  }
  std::vector<Vec3> e(m.vertices.size());
  for (std::size_t i = 0; i < e.size(); ++i) {
    double len = normals[i].norm();
    e[i] = m.vertices[i] - (len > 0 ? erode / len : 0.0) * normals[i];
  }
  Aabb prod = cache.product_box();
  double L = prod.diagonal() + g.boxes[moving].diagonal() + 1.0;
  // The swept boundary: both caps and every edge swept along d.
  std::vector<Vec3> sv(e);
  for (const auto& p : e) sv.push_back(p + L * d);
  const std::uint32_t n = static_cast<std::uint32_t>(e.size());
  std::vector<std::array<std::uint32_t, 3>> st;
  std::map<std::pair<std::uint32_t, std::uint32_t>, bool> edges;
  for (const auto& t : m.triangles) {
    st.push_back(t);
    st.push_back({t[0] + n, t[1] + n, t[2] + n});
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = t[k], b = t[(k + 1) % 3];
      if (!edges.emplace(std::minmax(a, b), true).second) continue;
      st.push_back({a, b, b + n});
      st.push_back({a, b + n, a + n});
    }
  }
  auto soup = GeometryCacheImpl::build(sv, st);
  Aabb swept;
  for (const auto& p : sv) swept.extend(p);
  std::vector<int> out;
  fcl::Transform3d id = fcl::Transform3d::Identity();
  for (int j : candidates) {
    if (j == moving || !g.boxes[j].overlaps(swept)) continue;
    bool hit = collides(soup.get(), id, g.model(j).get(), id);
    if (!hit && !g.meshes[j].vertices.empty()) {
      // A candidate entirely inside the swept volume: the ray from one of its vertices along -d meets
      // the eroded mesh within the sweep length.
      const Vec3& p = g.meshes[j].vertices[0];
      for (const auto& t : m.triangles)
        if (ray_hits(p, -d, L, e[t[0]], e[t[1]], e[t[2]])) { hit = true; break; }
    }
    if (hit) out.push_back(j);
  }
  return out;
}

ToolPose ToolPose::turned(double deg) const {
  ToolPose p = *this;
  p.x = Eigen::AngleAxisd(deg * M_PI / 180, z.normalized()) * x;
  return p;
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
    if (p.shape == "box") {
      Vec3 ext = p.max - p.min + Vec3::Constant(2 * grow);
      shape = std::make_shared<fcl::Boxd>(ext.x(), ext.y(), ext.z());
      local.translation() = 0.5 * (p.min + p.max);
    } else {
      Vec3 axis = p.to - p.from;
      double len = axis.norm();
      Mat3 r = len > 0 ? Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis / len).toRotationMatrix()
                       : Mat3::Identity();
      local.linear() = r;
      local.translation() = 0.5 * (p.from + p.to);
      if (p.shape == "cylinder") shape = std::make_shared<fcl::Cylinderd>(p.radius + grow, len + 2 * grow);
      else shape = std::make_shared<fcl::Capsuled>(p.radius + grow, len);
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
    for (int j : candidates) {
      if (blocked[j] || !g.boxes[j].overlaps(box)) continue;
      if (collides(shape.get(), world, g.model(j).get(), id)) blocked[j] = 1;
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
