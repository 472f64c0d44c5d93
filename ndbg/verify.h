// Replaying a plan (paper, 2: assembly by disassembly): from the assembled product, each step in reverse
// order removes its moving set along the removal direction (-insert_direction) from its base; every
// collision deeper than the tolerance, and every step that does not match the plan's subassemblies, is a
// violation. Independent of the planner's choice of steps: it sees only plan.json and a pairwise sweep.
#pragma once
#include "core/geometry.h"
#include "core/plan.h"
#include <functional>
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
};

VerifyReport verify_plan(const Plan& plan, const std::vector<std::string>& part_names, const PairSweep& sweep);

}  // namespace asmplan::ndbg
