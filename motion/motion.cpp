// Collisions of rigid-motion paths and path search in SE(3) (issue 12; paper, 5 and 6). Notation: a pose
// (R, t) maps x to R x + t; along a leg from pose 0 to pose 1, t is interpolated linearly and R by slerp,
// so no point x moves farther than |t1 - t0| + theta |x| (theta the leg's turn), which bounds the sampling
// step. Offsets, the criterion of contact and the shapes tried are documented in motion.h.
// This file: the scene's life and the path query's order of attempts (scene.cpp, legs.cpp, shapes.cpp, rrt.cpp).
#include "motion/motion.h"
#include "motion/scene.h"

#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>

namespace asmplan {

using namespace motion::detail;

MotionScene::MotionScene(const std::vector<Mesh>& meshes, double tol)
    : tol_(tol), d_(std::make_unique<MotionSceneData>(meshes, 0.5 * tol)) {
  static std::once_flag once;
  std::call_once(once, [] {
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(12);   // determinism: every RNG of OMPL is seeded from this sequence
  });
}

MotionScene::~MotionScene() = default;

long MotionScene::pair_checks() const { return d_->checks; }

PathResult MotionScene::find_path(const std::vector<int>& moving, const std::vector<int>& staying,
                                  double budget_s) const {
  auto t0 = Clock::now();
  PathResult r;
  auto done = [&](PathResult& res) -> PathResult& {
    res.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return res;
  };
  Pairs P(*d_, moving, staying);
  const double h = 0.5 * tol_;
  if (P.mv.empty()) return r.why = "no path: the moving parts have no triangles", done(r);
  for (std::size_t k = 0; k < P.size(); ++k)
    if (P.gap(k / P.st.size(), k % P.st.size(), Pose{}, 1) <= 0)
      return r.why = "no path: part " + std::to_string(P.mv[k / P.st.size()]) + " penetrates part " +
                     std::to_string(P.st[k % P.st.size()]) + " deeper than the tolerance where assembled",
             done(r);
  for (int a : P.mv)
    for (int b : P.st)
      for (auto [x, y] : {std::make_pair(a, b), std::make_pair(b, a)})
        if (d_->sealed_in_part(x, y)) {
          r.sealed = x, r.sealer = y;
          r.why = "no path: part " + std::to_string(x) + " is sealed in a closed shell of part " + std::to_string(y);
          return done(r);
        }
  if (sealed_among(P, tol_, r.sealed, r.sealers)) {
    r.sealer = r.sealers.front();
    r.why = "no path: part " + std::to_string(r.sealed) + " is sealed in the space left by the staying parts (most by part " +
            std::to_string(r.sealer) + ")";
    return done(r);
  }
  if (!(budget_s > 0)) return r.why = "budget of 0 s: the proofs only, no search", done(r);
  auto at = [&](double f) {
    return t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(f * std::max(0.0, budget_s)));
  };
  auto deadline = at(0.85);   // the rest of the budget shortens what RRT-Connect found
  std::vector<Pose> removal;
  r.shape = P.st.empty() ? "translation" : preferred_shape(P, tol_, deadline, removal);
  if (P.st.empty()) removal = {Pose{}, shifted(Pose{}, Vec3::UnitZ())};
  if (r.shape.empty()) {
    if (!rrt_connect(P, tol_, deadline, removal, r.states)) {
      char b[160];
      std::snprintf(b, sizeof b, "budget of %g s spent (RRT-Connect in SE(3), %ld states, %ld pair checks)", budget_s,
                    r.states, d_->checks);
      return r.why = b, done(r);
    }
    r.shape = reduce(P, tol_, at(1.0), removal);
    if (!path_free(P, removal, h)) return r.why = "no path: the shortened path collides (internal)", done(r);
  }
  r.path.assign(removal.rbegin(), removal.rend());   // insertion order, the identity last
  r.path.back() = Pose{};
  if (!path_collisions(moving, staying, r.path).empty()) {   // the exact check the planner makes
    r.path.clear();
    return r.why = "no path: the " + r.shape + " found collides when replayed (internal)", done(r);
  }
  r.found = true;
  return done(r);
}

std::string motion_shape(const std::vector<Pose>& path) {
  if (path.size() < 2) return "translation";
  bool rotated = false;
  for (const Pose& p : path) rotated = rotated || turn_between(p.rotation, Eigen::Quaterniond::Identity()) > 1e-9;
  if (!rotated) {
    Vec3 d = (path.back().translation - path.front().translation);
    for (const Pose& p : path) {
      Vec3 e = p.translation - path.front().translation;
      if ((e - e.dot(d.normalized()) * d.normalized()).norm() > 1e-9 * (1 + d.norm())) return "path";
    }
    return "translation";
  }
  // Insertion order: straight legs (rotation unchanged) first, then the turn (translation on the turn's
  // own arcs only): one turn means the rotation changes over consecutive legs only at the end.
  std::size_t k = 1;
  while (k < path.size() && turn_between(path[k - 1].rotation, path[k].rotation) < 1e-9) ++k;
  for (; k < path.size(); ++k)
    if (turn_between(path[k - 1].rotation, path[k].rotation) < 1e-9) return "path";
  return "rotation";
}

}  // namespace asmplan
