// Exact checks and searches of rigid motions beyond one translation (issue 12; paper, 5 and 6: extended
// motions, and the randomized path planner Archimedes used for parts no simple motion removes): a scene of
// per-part FCL models built once, the collisions of given paths, and a path search in SE(3) with OMPL.
//
// Poses are those of core/plan.h (x -> R x + t relative to the assembled placement); between two poses the
// motion is a straight line in t and a slerp (shortest arc) in R (docs/plan-json.md). Contact at rest is
// told from penetration as in bench/replay_check.cpp, symmetrically: every part is offset inward by tol/2
// (along angle-weighted vertex normals, so edges and corners move in too), and two offset parts collide
// (FCL distance 0: their surfaces cross) only where the real ones penetrate deeper than tol. Touching,
// sliding and the line-to-line crossing of tessellated fits (< tol) are free.
#pragma once
#include "core/geometry.h"
#include "core/mesh.h"
#include "core/plan.h"
#include "core/pose.h"

#include <chrono>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace asmplan {

struct MotionSceneData;   // FCL models and per-part bounds (scene.h)

// One path query's answer (MotionScene::find_path).
struct PathResult {
  bool found = false;
  std::vector<Pose> path;    // insertion order: the first pose outside the product, the last the identity
  std::string shape;         // "translation" | "rotation" (turn, then a straight leg) | "two legs" | "path"
  std::string why;           // when not found: "budget of 2 s spent (...)" or "no path: ..."
  double seconds = 0;
  long states = 0;           // states of the planner's trees (0 when a preferred shape was found first)
  // "no path" proved: part `sealed` is shut in a closed shell of `sealer` (cavity.h), or in the bounded
  // region the staying parts leave it, `sealer` the one that blocks most of its border (seal.cpp)
  int sealed = -1, sealer = -1;
  // The flood proof (seal.cpp): every staying part that bounds the region, most first (sealer the first);
  // empty for the closed-shell proof.
  std::vector<int> sealers;
};

class MotionScene {
 public:
  // The parts' meshes in U (part order) and the contact tolerance (mm, > 0). Models are built on first
  // use of a part and kept.
  // The meshes are referenced, not copied: they must outlive the scene.
  MotionScene(const std::vector<Mesh>& meshes, double tol);
  MotionScene(std::vector<Mesh>&&, double) = delete;
  ~MotionScene();
  MotionScene(const MotionScene&) = delete;
  MotionScene& operator=(const MotionScene&) = delete;

  // The pairs (moving part, staying part) that collide deeper than tol anywhere along `path` (any order of
  // poses; a single pose is checked alone), sorted. A leg that only translates is swept exactly
  // (geom/sweep.h, no sampling); a leg that turns is sampled so that no point of a moving part moves
  // more than tol/2 between two checks of a pair (FCL collide of the offset parts), and farther only
  // while the mover's bounding sphere is clear of the other's box: a wall thicker than tol is never jumped.
  std::vector<std::pair<int, int>> path_collisions(const std::vector<int>& moving, const std::vector<int>& staying,
                                                   const std::vector<Pose>& path) const;

  // A collision-free path of `moving` from its assembled placement out of the bounding box of `staying`
  // (then free to infinity), searched within `budget_s` seconds: first the preferred shapes (one straight
  // translation, a turn about an axis through the moving parts' centre then a translation, two translation
  // legs along the axes), then OMPL's RRT-Connect in SE(3) with a fixed seed, shortened by OMPL's
  // PathSimplifier and reduced to a preferred shape where one of its waypoints allows it. The proofs of "no
  // path" come first (penetration where assembled, sealed parts); a budget of 0 s or less asks for them
  // only (why: "budget of 0 s: the proofs only, no search" when none holds).
  PathResult find_path(const std::vector<int>& moving, const std::vector<int>& staying, double budget_s) const;

  // Geometry for the planner's rotation candidates (issue 24, angles.cpp). The moving parts' centroid and
  // principal axes of inertia (columns; unit density, closed outward meshes only): false when they hold no
  // volume. The turns about the unit `axis` (right-handed, radians in (0, pi]) that make a face of a moving
  // part parallel to a face of a staying part near the moving parts (their box grown by 5 % of its diagonal),
  // ascending: where a turned part lines up with a slot or a wall, so that a translation may free it.
  bool principal(const std::vector<int>& moving, Vec3& centroid, Mat3& axes) const;
  std::vector<double> turn_angles(const std::vector<int>& moving, const std::vector<int>& staying,
                                  const Vec3& axis) const;

  double tolerance() const { return tol_; }
  long pair_checks() const;    // FCL collide queries and pair sweeps so far

 private:
  double tol_;
  std::unique_ptr<MotionSceneData> d_;
};

// The insertion path's motion, read from its poses: "translation" (every pose unrotated and on one line),
// "rotation" (a turn, then straight legs), or "path".
std::string motion_shape(const std::vector<Pose>& path);

// path_length and path_turn of a path: core/pose.h.

}  // namespace asmplan
