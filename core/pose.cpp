// Pose helpers (see pose.h; paper, 5 and 6): shifts, turns, the distance out of a box, path lengths.
#include "core/pose.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace asmplan {

Pose shifted(Pose p, const Vec3& t) {
  p.translation += t;
  return p;
}

// By atan2, exact near 0: acos(|a.b|) reads a rounding of 1e-16 in a.b as a turn of 1.5e-8 rad.
double turn_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  Eigen::Quaterniond d = a.conjugate() * b;
  return 2 * std::atan2(d.vec().norm(), std::fabs(d.w()));
}

double escape(const Aabb& moving, const Pose& at, const Aabb& staying, const Vec3& u, double radius_share,
              double margin, double unknown) {
  if (moving.empty() || staying.empty()) return unknown;
  Vec3 c = at.rotation * moving.center() + at.translation;
  double rho = 0.5 * moving.diagonal();
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (std::fabs(u[i]) < 1e-9) continue;
    double di = u[i] > 0 ? (staying.max[i] + rho - c[i]) / u[i] : (staying.min[i] - rho - c[i]) / u[i];
    best = std::min(best, di);
  }
  return std::max(0.0, best) + radius_share * rho + margin;
}

double path_length(const std::vector<Pose>& path) {
  double len = 0;
  for (std::size_t k = 1; k < path.size(); ++k) len += (path[k].translation - path[k - 1].translation).norm();
  return len;
}

double path_turn(const std::vector<Pose>& path) {
  double t = 0;
  for (std::size_t k = 1; k < path.size(); ++k) t += turn_between(path[k - 1].rotation, path[k].rotation);
  return t;
}

}  // namespace asmplan
