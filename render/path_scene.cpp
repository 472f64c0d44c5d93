// The picture of a step that turns or follows a path (issue 12; paper, 5 and 6: extended motions): the
// moving parts at the path's first pose, ghosts of them at a few poses along it, and an arrow along the
// last straight leg. Poses are Step::path's (x -> R x + t, insertion order, the last the identity; between
// two poses a straight line and a slerp), so the ghosts sit where the motion really passes.
#include "render/scene.h"

#include <algorithm>
#include <cmath>

namespace asmplan::render {

namespace {

// The angle of the turn from a to b; by atan2, exact near 0 (acos(|a.b|) reads rounding of 1e-16 in a.b as a
// turn of 1.5e-8 rad, which made a straight leg look like a turn).
double turn(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  Eigen::Quaterniond d = a.conjugate() * b;
  return 2 * std::atan2(d.vec().norm(), std::fabs(d.w()));
}

Item at_pose(Item it, const Pose& p, Role role) {
  it.rotation = p.rotation;
  it.offset = p.translation;
  it.role = role;
  return it;
}

// Whether legs k and k + 1 turn about one line (their relative rotations share the axis within a degree,
// the same sense, and the point c + off stays on one circle): consecutive pieces of one turn.
bool same_turn(const std::vector<Pose>& path, std::size_t k) {
  if (k + 1 >= path.size()) return false;
  if (turn(path[k - 1].rotation, path[k].rotation) < 1e-9 || turn(path[k].rotation, path[k + 1].rotation) < 1e-9)
    return false;
  Eigen::AngleAxisd a(path[k].rotation * path[k - 1].rotation.inverse()), b(path[k + 1].rotation * path[k].rotation.inverse());
  return a.axis().dot(b.axis()) > std::cos(M_PI / 180);
}

// The glyphs of a path (insertion order): an arrow along each leg that translates (the moving box's centre
// from pose k-1 to pose k, a tenth cut at each end), and for each turn (consecutive legs turning about one
// axis: a turn is recorded as many short legs) one arc arrow: a point at 0.6 rho off the turn's axis,
// carried along the legs' slerps in pieces of at most 8 degrees (at least 12 in all), the last with the head.
std::vector<Glyph> leg_glyphs(const Geometry& g, const std::vector<Pose>& path, const Vec3& c, double rho) {
  std::vector<Glyph> out;
  const double r = 0.012 * g.diagonal();
  auto lerp = [&](std::size_t k, double f) {
    Pose p;
    p.translation = (1 - f) * path[k - 1].translation + f * path[k].translation;
    p.rotation = path[k - 1].rotation.slerp(f, path[k].rotation).normalized();
    return p;
  };
  for (std::size_t k = 1; k < path.size(); ++k) {
    Vec3 a = path[k - 1].rotation * c + path[k - 1].translation, b = path[k].rotation * c + path[k].translation;
    if (turn(path[k - 1].rotation, path[k].rotation) < 1e-9) {
      if ((b - a).norm() > 1e-9) out.push_back({Role::Arrow, a + 0.1 * (b - a), b - 0.1 * (b - a), r});
      continue;
    }
    std::size_t last = k;   // the turn runs over legs k..last
    double angle = turn(path[k - 1].rotation, path[k].rotation);
    while (same_turn(path, last)) angle += turn(path[last].rotation, path[last + 1].rotation), ++last;
    // The turn's axis in U at its start: q = R_k R_{k-1}^-1; a point off it, in the moving box's frame.
    Eigen::AngleAxisd aa(path[k].rotation * path[k - 1].rotation.inverse());
    Vec3 e = aa.axis().unitOrthogonal();
    Vec3 off = path[k - 1].rotation.inverse() * (0.6 * rho * e);   // body frame offset from the centre
    const int n = std::max(12, static_cast<int>(std::ceil(angle / (M_PI / 22.5))));
    std::vector<Vec3> pts;
    for (std::size_t leg = k; leg <= last; ++leg) {
      double share = turn(path[leg - 1].rotation, path[leg].rotation) / angle;
      int pieces = std::max(1, static_cast<int>(std::lround(share * n)));
      for (int q = leg == k ? 0 : 1; q <= pieces; ++q) {
        Pose p = lerp(leg, static_cast<double>(q) / pieces);
        pts.push_back(p.rotation * (c + off) + p.translation);
      }
    }
    for (std::size_t q = 1; q < pts.size(); ++q)
      out.push_back({q + 1 == pts.size() ? Role::Arrow : Role::Path, pts[q - 1], pts[q], q + 1 == pts.size() ? 0.8 * r : 0.6 * r});
    k = last;
  }
  return out;
}

}  // namespace

std::vector<Glyph> path_poses(const Geometry& g, const Step& s, std::vector<Item>& mov, std::vector<Item>& out,
                              int ghosts) {
  const std::vector<Pose>& path = s.path;
  Aabb box;
  for (const auto& it : mov) box.extend(g.part_box(it.part));
  const Vec3 c = box.empty() ? g.box().center() : box.center();
  const double rho = 0.5 * box.diagonal();
  auto centre = [&](const Pose& p) -> Vec3 { return p.rotation * c + p.translation; };
  // Travel of each leg: its centre's chord plus the turn at the moving box's radius.
  std::vector<double> travel(path.size(), 0.0);
  for (std::size_t k = 1; k < path.size(); ++k)
    travel[k] = travel[k - 1] + (centre(path[k]) - centre(path[k - 1])).norm() +
                rho * turn(path[k - 1].rotation, path[k].rotation);
  const double total = travel.empty() ? 0 : travel.back();
  // The ghosts: the path's inner poses when there are few enough (where the motion changes), plus the
  // middle of each turning leg while ghosts are left (a swing shows); otherwise evenly spaced by travel.
  std::vector<double> stops;
  if (path.size() >= 3 && static_cast<int>(path.size()) - 2 <= ghosts) {
    for (std::size_t k = 1; k + 1 < path.size(); ++k) stops.push_back(travel[k]);
    for (std::size_t k = 1; k < path.size() && static_cast<int>(stops.size()) < ghosts; ++k)
      if (turn(path[k - 1].rotation, path[k].rotation) > 1e-6) stops.push_back(0.5 * (travel[k - 1] + travel[k]));
    std::sort(stops.begin(), stops.end());
  } else {
    for (int q = 1; q <= ghosts; ++q) stops.push_back(total * q / (ghosts + 1));
  }
  for (int q = 1; q <= static_cast<int>(stops.size()) && total > 0 && path.size() >= 2; ++q) {
    double at = stops[static_cast<std::size_t>(q - 1)];
    std::size_t k = 1;
    while (k + 1 < path.size() && travel[k] < at) ++k;
    double len = travel[k] - travel[k - 1];
    double f = len > 0 ? (at - travel[k - 1]) / len : 1.0;
    Pose p;
    p.translation = (1 - f) * path[k - 1].translation + f * path[k].translation;
    p.rotation = path[k - 1].rotation.slerp(f, path[k].rotation).normalized();
    // Ghosts at rest share the placement's faces: each is lifted by a hair (2e-3 of the product's
    // diagonal per ghost) so that the later one is drawn over the earlier, without depth fighting.
    p.translation += q * 2e-3 * g.diagonal() * g.assembly().up.normalized();
    for (const auto& it : mov) out.push_back(at_pose(it, p, Role::Ghost));
  }
  if (!path.empty())
    for (auto& it : mov) it = at_pose(it, path.front(), Role::Moving);
  return leg_glyphs(g, path, c, rho);
}

}  // namespace asmplan::render
