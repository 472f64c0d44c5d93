// The preferred shapes of a removal path (see motion.h; paper, 5 and 6): one straight translation, a turn
// about an axis through a pivot then a translation, two translation legs; and the reduction of a planner's
// path to one of them.
#include "motion/scene.h"

#include <algorithm>
#include <cmath>

namespace asmplan {
namespace motion::detail {

namespace {

// Directions to try legs along: the product's axes, then the normals of the staying faces next to the
// moving parts (within tol of their box) and the cross products of two of them (the edges of a channel:
// a slider's floor and wall give its direction), both signs, distinct within about a degree, at most 26.
std::vector<Vec3> leg_directions(const Pairs& P, double tol) {
  std::vector<Vec3> out;
  auto add = [&](const Vec3& d) {
    if (!(d.norm() > 1e-9) || out.size() >= 26) return;
    Vec3 e = d.normalized();
    for (const Vec3& x : out)
      if (x.dot(e) > 0.9998) return;
    out.push_back(e);
  };
  for (const Vec3& a : {Vec3::UnitZ(), Vec3::UnitX(), Vec3::UnitY()}) add(a), add(-a);
  std::vector<Vec3> normals;
  for (int part : P.st) {
    const Mesh& m = P.d.meshes[part];
    for (std::size_t t = 0; t < m.triangles.size() && normals.size() < 12; ++t) {
      Aabb fb;
      for (auto v : m.triangles[t]) fb.extend(m.vertices[v]);
      if (!fb.overlaps(P.move_box, 2 * tol)) continue;
      Vec3 n = face_normal(m, t);
      bool seen = !(n.norm() > 0.5);
      for (const Vec3& x : normals) seen = seen || std::fabs(x.dot(n)) > 0.9998;
      if (!seen) normals.push_back(n);
    }
  }
  for (const Vec3& n : normals) add(n), add(-n);
  for (std::size_t i = 0; i < normals.size(); ++i)
    for (std::size_t j = i + 1; j < normals.size(); ++j) {
      Vec3 c = normals[i].cross(normals[j]);
      if (c.norm() > 0.1) add(c), add(-c);
    }
  return out;
}

// A turn about the line (a, c) by `angle`, as poses after the identity close enough together that a
// straight line and a slerp between two of them keep the pivot within tol/4 of the line (the chord of its
// arc), at most 15 degrees apart, and a multiple of 12 in number.
std::vector<Pose> turn_poses(const Vec3& a, const Vec3& c, double angle, double tol) {
  std::vector<Pose> out;
  double r = (c - c.dot(a) * a).norm();
  double step = M_PI / 12;
  if (r > tol) step = std::min(step, 2 * std::acos(std::max(0.0, 1 - tol / (4 * r))));
  int n = std::min(720, std::max(1, static_cast<int>(std::ceil(std::fabs(angle) / step - 1e-9))));
  n = (n + 11) / 12 * 12;   // a multiple of 12: every twelfth of the turn is a pose
  for (int k = 1; k <= n; ++k) {
    Pose p;
    p.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(angle * k / n, a));
    p.translation = c - p.rotation * c;
    out.push_back(p);
  }
  return out;
}

// Points of candidate turning axes along the unit axis a: the moving parts' centre, then the centres of
// the features of staying parts that pass through the moving parts (a hinge pin through a latch): faces
// of staying parts parallel to a, inside the moving box's footprint across a and overlapping its range
// along a (both shrunk by tol), clustered by proximity (a tenth of the moving box's diagonal).
std::vector<Vec3> pivots(const Pairs& P, const Vec3& a, double tol) {
  std::vector<Vec3> out = {P.move_box.center()};
  const Aabb& mb = P.move_box;
  double radius = 0.1 * mb.diagonal();
  std::vector<std::pair<Vec3, int>> clusters;   // sum of face centres, count
  for (int part : P.st) {
    const Mesh& m = P.d.meshes[part];
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      if (std::fabs(face_normal(m, t).dot(a)) > 0.1) continue;
      Aabb fb;
      for (auto v : m.triangles[t]) fb.extend(m.vertices[v]);
      bool inside = true;
      for (int i = 0; i < 3 && inside; ++i) {
        if (std::fabs(a[i]) > 0.5)   // along a: the ranges overlap
          inside = fb.max[i] > mb.min[i] + tol && fb.min[i] < mb.max[i] - tol;
        else   // across a: within the footprint
          inside = fb.min[i] > mb.min[i] + tol && fb.max[i] < mb.max[i] - tol;
      }
      if (!inside) continue;
      Vec3 c = fb.center();
      auto it = std::find_if(clusters.begin(), clusters.end(),
                             [&](const auto& k) { return (k.first / k.second - c).norm() < radius; });
      if (it == clusters.end()) clusters.push_back({c, 1});
      else it->first += c, ++it->second;
    }
  }
  std::stable_sort(clusters.begin(), clusters.end(), [](const auto& x, const auto& y) { return x.second > y.second; });
  for (std::size_t k = 0; k < clusters.size() && k < 4; ++k) out.push_back(clusters[k].first / clusters[k].second);
  return out;
}

}  // namespace

std::vector<Vec3> axes6() {
  return {Vec3::UnitZ(), -Vec3::UnitZ(), Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY()};
}

// The preferred shapes, in removal order (identity first): a straight translation along an axis, a turn
// about an axis through a pivot (the moving parts' centre, a feature through them) then a translation, two
// translation legs along axes.
// Returns the shape's name ("" when none is free before the deadline) and its removal path.
std::string preferred_shape(const Pairs& P, double tol, Clock::time_point deadline, std::vector<Pose>& out) {
  const double h = 0.5 * tol;
  auto late = [&] { return Clock::now() > deadline; };
  const std::vector<Vec3> dirs = leg_directions(P, tol);
  for (const Vec3& u : dirs) {
    if (late()) return "";
    std::vector<Pose> p = {Pose{}, shifted(Pose{}, escape(P, Pose{}, u, tol) * u)};
    if (path_free(P, p, h)) return out = p, "translation";
  }
  // Turns about each axis and pivot, walked in 15-degree steps up to 180 while free; at each step a
  // straight leg out is tried (the smallest turn that lets the parts out wins).
  for (const Vec3& a : axes6()) {
    for (const Vec3& c : pivots(P, a, tol)) {
      std::vector<Pose> turn = turn_poses(a, c, M_PI, tol);   // 12 equal parts of 15 degrees or finer
      const std::size_t per = turn.size() / 12;
      Pose prev;
      for (std::size_t i = 0; i < turn.size(); prev = turn[i], ++i) {
        if (late()) return "";
        if (sweep_leg(P, prev, turn[i], h, false, nullptr) <= 1) break;
        if ((i + 1) % per != 0) continue;
        for (const Vec3& u : dirs) {
          std::vector<Pose> leg = {turn[i], shifted(turn[i], escape(P, turn[i], u, tol) * u)};
          if (!path_free(P, leg, h)) continue;
          out = {Pose{}};
          out.insert(out.end(), turn.begin(), turn.begin() + i + 1);
          out.push_back(leg.back());
          return "rotation";
        }
      }
    }
  }
  for (const Vec3& d1 : dirs) {
    if (late()) return "";
    Pose far = shifted(Pose{}, escape(P, Pose{}, d1, tol) * d1);
    double f = sweep_leg(P, Pose{}, far, h, false, nullptr);
    double hit = std::min(f, 1.0) * (far.translation.norm()) - h;
    for (double s : {1.0, 0.75, 0.5, 0.25}) {
      if (!(s * hit > h)) continue;
      Pose mid = shifted(Pose{}, s * hit * d1);
      for (const Vec3& u : dirs) {
        if (late()) return "";
        if (std::fabs(u.dot(d1)) > 0.5) continue;
        std::vector<Pose> p = {Pose{}, mid, shifted(mid, escape(P, mid, u, tol) * u)};
        if (path_free(P, p, h)) return out = p, "two legs";
      }
    }
  }
  return "";
}

// Reduces a removal path to a preferred shape where one of its waypoints allows it: the turn to a
// waypoint's pose in one leg then straight out (along an axis or the path's own exit), else a first leg
// to a waypoint's translation then straight out. Keeps the path when neither is free.
std::string reduce(const Pairs& P, double tol, Clock::time_point deadline, std::vector<Pose>& path) {
  const double h = 0.5 * tol;
  for (int unrotated = 0; unrotated < 2; ++unrotated)
    for (std::size_t k = 1; k < path.size(); ++k) {
      Pose mid = path[k];
      if (unrotated) mid.rotation = Eigen::Quaterniond::Identity();
      std::vector<Vec3> exits = axes6();
      if (k + 1 < path.size() && (path[k + 1].translation - path[k].translation).norm() > 1e-9)
        exits.insert(exits.begin(), (path[k + 1].translation - path[k].translation).normalized());
      for (const Vec3& u : exits) {
        if (Clock::now() > deadline) return "path";
        std::vector<Pose> p = {Pose{}, mid, shifted(mid, escape(P, mid, u, tol) * u)};
        if (path_free(P, p, h)) {
          path = p;
          return unrotated ? "two legs" : "rotation";
        }
      }
    }
  // No preferred shape: unturn the waypoints that need not be turned (the planner's samples are turned
  // at random), each kept only if its two legs stay free.
  for (std::size_t k = 1; k + 1 < path.size() && Clock::now() <= deadline; ++k) {
    Pose was = path[k];
    path[k].rotation = Eigen::Quaterniond::Identity();
    if (!path_free(P, {path[k - 1], path[k], path[k + 1]}, h)) path[k] = was;
  }
  return "path";
}

}  // namespace motion::detail
}  // namespace asmplan
