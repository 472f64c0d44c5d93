// The sweep of a leg between two poses (see motion.h; paper, 5 and 6): a translation is swept exactly
// (geom/sweep.h), a turn sampled so that no point moves more than tol/2 between two checks of a pair.
#include "motion/scene.h"
#include "geom/sweep.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace asmplan {
namespace motion::detail {

namespace {

Pose lerp(const Pose& a, const Pose& b, double s) {
  Pose p;
  p.translation = (1 - s) * a.translation + s * b.translation;
  p.rotation = a.rotation.slerp(s, b.rotation).normalized();
  return p;
}

// A leg that only translates, p0 -> p1: the exact translational sweep (geom/sweep.h, no sampling; its
// criterion of "deeper than tol" and of sliding) of every moving part placed at p0 against every staying
// part, a hit counting when the first touch comes more than tol/2 before the leg's end. Far cheaper than sampling a part that slides
// along its whole length in contact (a peg in its hole: ~1 ms per FCL query, no pruning).
double sweep_translation_leg(const Pairs& P, const Pose& p0, const Pose& p1, double tol, bool all,
                             std::vector<char>* hits) {
  Vec3 d = p1.translation - p0.translation;
  const double L = d.norm();
  const Vec3 u = d / L;
  double first = 2.0;
  for (std::size_t a = 0; a < P.mv.size(); ++a) {
    Mesh m = P.d.meshes[P.mv[a]];
    for (auto& v : m.vertices) v = p0.rotation * v + p0.translation;
    Aabb ma = bounds(m);
    for (std::size_t b = 0; b < P.st.size(); ++b) {
      const Mesh& o = P.d.meshes[P.st[b]];
      if (!swept_boxes_overlap(ma, P.d.box[P.st[b]], u, 2 * tol)) continue;
      ++P.d.checks;
      SweepHit h = sweep_translation(m, o, u, tol, true);
      // h.distance is where A first touches B (the least gap over the faces' overlap), so a first touch in
      // the leg's last tol/2 ends in contact (at most tol/2 deep), not in a collision: an insertion leg that
      // lands on a face, its distance rounded a hair short of L when the product is not axis-aligned.
      if (!h.hit || !(h.distance < L - 0.5 * tol)) continue;
      first = std::min(first, h.distance / L);
      if (hits) (*hits)[a * P.st.size() + b] = 1;
      if (!all) return first;
    }
  }
  return first;
}

}  // namespace

// Sweeps the leg p0 -> p1 (scene.h): every pair is checked at the leg's start and then again whenever its points
// may have moved by h = tol/2, or by its proven gap when its bounding sphere is clear of the other's box. Returns the
// fraction of the leg at the first collision (1 + when free) and, if `hits`, marks every colliding pair
// (all = true: keeps sweeping the other pairs).
double sweep_leg(const Pairs& P, const Pose& p0, const Pose& p1, double h, bool all, std::vector<char>* hits) {
  if (turn_between(p0.rotation, p1.rotation) < 1e-12 && (p1.translation - p0.translation).norm() > 1e-12)
    return sweep_translation_leg(P, p0, p1, 2 * h, all, hits);
  const double L = (p1.translation - p0.translation).norm() + turn_between(p0.rotation, p1.rotation) * P.reach;
  const std::size_t nb = P.st.size(), n = P.size();
  std::vector<double> next(n, 0.0);
  std::vector<char> done(n, 0);
  double first = 2.0, delta = 0;
  while (true) {
    Pose pose = L > 0 ? lerp(p0, p1, delta / L) : p0;
    double upcoming = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < n; ++k) {
      if (done[k]) continue;
      if (next[k] <= delta + 1e-12) {
        double g = P.gap(k / nb, k % nb, pose, h);
        if (g <= 0) {
          done[k] = 1;
          if (hits) (*hits)[k] = 1;
          first = std::min(first, L > 0 ? delta / L : 0.0);
          if (!all) return first;
          continue;
        }
        next[k] = delta + std::max(g, h);
      }
      upcoming = std::min(upcoming, next[k]);
    }
    if (!(upcoming <= L) || delta >= L) break;
    delta = upcoming;
  }
  return first;
}

// Is the whole path (legs between consecutive poses) free?
// Removal paths (identity first) are checked leg by leg in insertion order, from the outer pose in: the
// translational sweep is not symmetric (it lets a part slide out of an overlap within tol, not into one),
// and the answer is an insertion path, checked so by path_collisions.
bool path_free(const Pairs& P, const std::vector<Pose>& path, double h) {
  if (path.size() == 1) return sweep_leg(P, path[0], path[0], h, false, nullptr) > 1;
  for (std::size_t k = path.size() - 1; k >= 1; --k)
    if (sweep_leg(P, path[k], path[k - 1], h, false, nullptr) <= 1) return false;
  return true;
}

}  // namespace motion::detail

using namespace motion::detail;

std::vector<std::pair<int, int>> MotionScene::path_collisions(const std::vector<int>& moving,
                                                              const std::vector<int>& staying,
                                                              const std::vector<Pose>& path) const {
  Pairs P(*d_, moving, staying);
  std::vector<char> hits(P.size(), 0);
  const double h = 0.5 * tol_;
  if (path.size() == 1) sweep_leg(P, path[0], path[0], h, true, &hits);
  for (std::size_t k = 1; k < path.size(); ++k) sweep_leg(P, path[k - 1], path[k], h, true, &hits);
  std::vector<std::pair<int, int>> out;
  for (std::size_t k = 0; k < hits.size(); ++k)
    if (hits[k]) out.push_back({P.mv[k / P.st.size()], P.st[k % P.st.size()]});
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace asmplan
