// Planning for toleranced parts (paper, 7; issue 26, docs/tolerances.md): the strong plan first (every step
// feasible for every instance within tolerance), else the nominal plan with its fragile steps marked, and the
// weak NDBG to prove that no instance can be assembled. Called by the plan stage when some part has a
// positional tolerance; without one the stage plans exactly as before and nothing here runs.
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/mesh.h"
#include "core/plan.h"
#include "ndbg/ndbg.h"

#include <functional>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace asmplan {

class ToleranceGeometry;

struct TolerancePlanner {
  TolerancePlanner(const Assembly& a, const std::vector<Mesh>& meshes, double tol);
  ~TolerancePlanner();
  bool active() const { return active_; }   // some part has a positional tolerance

  // The plan: strong, else nominal (with `nominal_check`, motions and all) and the weak test. `c` is the
  // contact set the nominal problem was made from (fasteners' insertions taken out).
  Plan plan(const ndbg::Problem& nominal, const ContactSet& c, const ndbg::Hooks& hooks,
            const ndbg::ExtendedCheck& nominal_check, const ndbg::PlanSettings& s,
            const std::function<void(const std::string&)>& say);
  // Marks every step of `plan` (robust, clearance, fragile pairs) and fills plan.tolerance; `skip`: the
  // pairs never tested (recorded insertions, fasteners in what they fasten).
  void annotate(Plan& plan, const std::set<std::pair<int, int>>& skip);
  // Is the operation (moving leaves along unit d, staying stays) fragile? For the objective's `fragile` term.
  bool fragile(const std::vector<int>& moving, const std::vector<int>& staying, const Vec3& d);

 private:
  const Assembly& a_;
  std::vector<double> t_;
  double tol_;
  bool active_ = false;
  std::unique_ptr<ToleranceGeometry> geo_;
  ToleranceSummary summary_;
  double seconds_ = 0;
};

}  // namespace asmplan
