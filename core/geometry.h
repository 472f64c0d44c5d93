// Geometry vocabulary shared by every stage: points and directions in the product frame U (paper, 3),
// lengths in millimetres, axis-aligned boxes, rigid transforms.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <limits>

namespace asmplan {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Rigid = Eigen::Isometry3d;

// Axis-aligned bounding box; empty when min > max on any axis.
struct Aabb {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());

  bool empty() const { return (min.array() > max.array()).any(); }
  void extend(const Vec3& p) { min = min.cwiseMin(p); max = max.cwiseMax(p); }
  void extend(const Aabb& b) { if (!b.empty()) { extend(b.min); extend(b.max); } }
  Vec3 center() const { return 0.5 * (min + max); }
  Vec3 size() const { return empty() ? Vec3::Zero() : Vec3(max - min); }
  double diagonal() const { return size().norm(); }
  bool overlaps(const Aabb& b, double margin = 0.0) const {
    return ((min.array() - margin) <= b.max.array()).all() && ((b.min.array() - margin) <= max.array()).all();
  }
};

}  // namespace asmplan
