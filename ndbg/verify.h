// Replaying a plan (paper, 2: assembly by disassembly): from the assembled product, each step in reverse
// order removes its moving set along the removal direction (-insert_direction) from its base; every
// collision deeper than the tolerance, and every step that does not match the plan's subassemblies, is a
// violation. Independent of the planner's choice of steps: it sees only plan.json and a pairwise sweep
// (and, for rotation and path steps, a collision check of given paths).
#pragma once
#include "core/geometry.h"
#include "core/plan.h"
#include <functional>
#include <map>
#include <utility>
#include <string>
#include <vector>

namespace asmplan::ndbg {

// Pairwise sweep: does part i, translated alone along the unit direction d to infinity, hit part j? When it
// does, `distance` (mm travelled first) and `at` (a point of j) describe where.
using PairSweep = std::function<bool(int i, int j, const Vec3& d, double& distance, Vec3& at)>;

struct VerifyReport {
  int steps_checked = 0;
  long pair_sweeps = 0;
  std::vector<std::string> violations;   // one line each, naming the step, the parts and where
  long path_poses = 0;                   // poses of the densified rotation and path steps replayed
  std::vector<std::string> notes;        // replays coarser than the tolerance (kMaxReplayPoses)
  // The steps whose motion collides (their moving parts hit their base, or overlap it where they stand),
  // by step index (1-based), each with its first violation: the plan stage unplans them (issue 21).
  std::map<int, std::string> colliding;
};

// The replay of "rotation" and "path" steps (issue 12): `collisions` is MotionCheck::collisions (ndbg.h),
// called once per step with the step's path densified: a turning leg is cut so that no point of a moving
// part moves more than tolerance / 2 between two consecutive poses (the moving parts' boxes bound how far a
// point is from the origin of U), so a collision one tolerance thick is caught even by a checker that tests
// only the poses of a turn; a straight leg (no turn) is passed whole, for the checker to sweep exactly as
// the translation steps are swept. At most kMaxReplayPoses poses per step (a longer path is replayed
// coarser, and the report says so).
struct MotionReplay {
  std::function<std::vector<std::pair<int, int>>(const std::vector<int>& moving, const std::vector<int>& staying,
                                                 const std::vector<Pose>& path)>
      collisions;
  std::vector<Aabb> boxes;   // per part id, in U (mm)
  double tolerance = 0;      // mm
  // Optional: parts i and j overlap where they stand, deeper than the tolerance (solids that coincide: a
  // duplicate, whose surfaces no sweep sees cross); `at` a point of the overlap. Asked for every moving
  // and staying pair of every step: such a pair can never be separated, the step is a violation.
  std::function<bool(int i, int j, Vec3& at)> overlap;
};
constexpr std::size_t kMaxReplayPoses = 200000;

// The path of a step densified as MotionReplay says: poses in the same order, the same first and last ones.
// `radius`: the largest distance of a moving point from the origin of U.
std::vector<Pose> densified(const std::vector<Pose>& path, double radius, double tolerance,
                            std::size_t max_poses = kMaxReplayPoses);

VerifyReport verify_plan(const Plan& plan, const std::vector<std::string>& part_names, const PairSweep& sweep,
                         const MotionReplay& motion = {});

}  // namespace asmplan::ndbg
