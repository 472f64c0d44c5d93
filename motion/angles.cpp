// Geometry for the planner's rotation candidates (issue 24; paper, 5: the extended motions a rotation then a
// translation make): the moving parts' centroid and principal axes, and the turns that align their faces.
// This file: MotionScene::principal and MotionScene::turn_angles (motion.h).
#include "motion/motion.h"
#include "motion/scene.h"
#include "geom/mesh_props.h"

#include <algorithm>
#include <cmath>

namespace asmplan {

namespace {

// Unit face normals of `m` summed by area within about a degree, the largest `cap` areas first; only the
// faces whose box meets `near` (when it is not empty).
std::vector<std::pair<Vec3, double>> normal_areas(const Mesh& m, const Aabb& near, std::size_t cap) {
  std::vector<std::pair<Vec3, double>> out;
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    Vec3 cr = (m.vertices[tri[1]] - m.vertices[tri[0]]).cross(m.vertices[tri[2]] - m.vertices[tri[0]]);
    double area = 0.5 * cr.norm();
    if (!(area > 0)) continue;
    if (!near.empty()) {
      Aabb fb;
      for (auto v : tri) fb.extend(m.vertices[v]);
      if (!fb.overlaps(near, 0.0)) continue;
    }
    Vec3 n = cr.normalized();
    auto it = std::find_if(out.begin(), out.end(), [&](const auto& x) { return x.first.dot(n) > 0.9998; });
    if (it == out.end()) out.push_back({n, area});
    else it->second += area;
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
  if (out.size() > cap) out.resize(cap);
  return out;
}

}  // namespace

bool MotionScene::principal(const std::vector<int>& moving, Vec3& centroid, Mat3& axes) const {
  double vol = 0;
  Vec3 first = Vec3::Zero();
  Mat3 second = Mat3::Zero();
  for (int p : moving) {
    if (p < 0 || p >= static_cast<int>(d_->meshes.size())) continue;
    VolumeIntegrals vi = volume_integrals(d_->meshes[p]);
    if (!(vi.volume > 0)) continue;   // open or inward meshes: no solid to weigh
    vol += vi.volume;
    first += vi.first;
    second += vi.second;
  }
  if (!(vol > 0)) return false;
  centroid = first / vol;
  Mat3 cov = second - vol * centroid * centroid.transpose();   // about the centroid
  axes = principal_moments(cov).axes;
  return true;
}

// For every pair (moving normal m, staying normal s) whose components along the axis agree (within 0.02),
// both with a component across it: the turn taking m's part across the axis onto s's, or onto -s's. The
// pairs of largest area products first (at most 24 angles, a quarter degree apart), then ascending.
std::vector<double> MotionScene::turn_angles(const std::vector<int>& moving, const std::vector<int>& staying,
                                             const Vec3& axis) const {
  motion::detail::Pairs P(*d_, moving, staying);
  if (P.mv.empty() || P.st.empty() || !(axis.norm() > 1e-9)) return {};
  const Vec3 a = axis.normalized();
  Aabb near = P.move_box;
  double grow = std::max(2 * tol_, 0.05 * near.diagonal());
  near.min -= Vec3::Constant(grow);
  near.max += Vec3::Constant(grow);
  std::vector<std::pair<Vec3, double>> mv, st;
  for (int p : P.mv)
    for (const auto& x : normal_areas(d_->meshes[p], Aabb{}, 16)) mv.push_back(x);
  for (int p : P.st)
    for (const auto& x : normal_areas(d_->meshes[p], near, 16)) st.push_back(x);
  std::vector<std::pair<double, double>> found;   // (area product, angle)
  for (const auto& [m, am] : mv)
    for (const auto& [s0, as] : st)
      for (double sign : {1.0, -1.0}) {
        Vec3 s = sign * s0;
        Vec3 mp = m - m.dot(a) * a, sp = s - s.dot(a) * a;
        if (std::fabs(m.dot(a) - s.dot(a)) > 0.02 || mp.norm() < 0.1 || sp.norm() < 0.1) continue;
        double t = std::atan2(a.dot(mp.cross(sp)), mp.dot(sp));
        if (t < 0) t += 2 * M_PI;
        if (t > M_PI + 1e-9 || t < M_PI / 360) continue;   // the other sense turns about -axis
        found.push_back({am * as, std::min(t, M_PI)});
      }
  std::stable_sort(found.begin(), found.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  std::vector<double> out;
  for (const auto& [w, t] : found) {
    if (out.size() >= 24) break;
    bool seen = false;
    for (double u : out) seen = seen || std::fabs(u - t) < M_PI / 720;
    if (!seen) out.push_back(t);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace asmplan
