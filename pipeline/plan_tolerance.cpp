// Planning for toleranced parts (paper, 7; issue 26): the strong NDBG (contacts at tol + t_ij, grown sweeps,
// gaps alongside the motion) is searched first; if it gives no complete plan the nominal one is planned and
// its fragile steps marked, and the weak NDBG (contacts only where parts touch in every instance, shrunk
// sweeps) decides whether any instance can be assembled. t_ij = t_i + t_j, the pair's combined tolerance.
#include "pipeline/plan_tolerance.h"

#include "contacts/tolerance.h"
#include "core/format.h"
#include "ndbg/robust.h"

#include <algorithm>
#include <chrono>
#include <map>

namespace asmplan {

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool translations_only(const Plan& p) {
  return std::all_of(p.steps.begin(), p.steps.end(), [](const Step& s) { return s.motion == "translation"; });
}

// The pairs that overlap deeper than tol in every instance: recorded insertions (not the fasteners', which
// blocking_problem took out of `c`: a thread or a pressed fastener is made to overlap) whose parts, both
// shrunk by their tolerances, still interfere.
std::vector<std::pair<int, int>> always_overlapping(const ContactSet& c, ToleranceGeometry& geo) {
  std::vector<std::pair<int, int>> out;
  for (const auto& x : c.interferences)
    if (x.inserted >= 0 && geo.overlap_in_every_instance(x.a, x.b)) out.push_back({x.a, x.b});
  return out;
}

}  // namespace

TolerancePlanner::TolerancePlanner(const Assembly& a, const std::vector<Mesh>& meshes, double tol)
    : a_(a), t_(part_tolerances(a)), tol_(tol), active_(any_tolerance(t_)) {
  if (!active_) return;
  double t0 = now_s();
  geo_ = std::make_unique<ToleranceGeometry>(meshes, t_, tol);
  summary_.max_tolerance = *std::max_element(t_.begin(), t_.end());
  seconds_ += now_s() - t0;
}

TolerancePlanner::~TolerancePlanner() = default;

Plan TolerancePlanner::plan(const ndbg::Problem& nominal, const ContactSet& c, const ndbg::Hooks& hooks,
                            const ndbg::ExtendedCheck& nominal_in, const ndbg::PlanSettings& settings,
                            const std::function<void(const std::string&)>& say) {
  double t0 = now_s();
  ndbg::PlanSettings s = settings;
  s.objective.tolerance = true;   // the objective's `fragile` term counts (and is printed)
  ndbg::ExtendedCheck nominal_check = nominal_in;
  nominal_check.fragile = [this](const ndbg::PartSet& m, const ndbg::PartSet& st, const Vec3& d) { return fragile(m, st, d); };
  geo_->set_relations(c);
  std::vector<std::pair<int, int>> locked = always_overlapping(c, *geo_);
  // The strong NDBG: the nominal contacts and those within tol + t_ij, every always-overlapping pair locked.
  ContactSet strong_c = c;
  std::vector<ContactPair> near = geo_->strong_contacts(nominal.names, a_.settings.angle_tolerance_deg);
  strong_c.pairs.insert(strong_c.pairs.end(), near.begin(), near.end());
  ndbg::Problem strong = ndbg::make_problem(a_, strong_c);
  strong.extra_directions = nominal.extra_directions;
  for (auto [i, j] : locked) ndbg::lock_pair(strong, i, j);
  ndbg::ExtendedCheck strong_x =
      ndbg::with_hits(nominal_in, [this](int i, const Vec3& d) { return geo_->strong_hits(i, d); }, false);
  ndbg::use_weak_rule(strong, strong_x, nominal_check.confirm);
  seconds_ += now_s() - t0;
  t0 = now_s();
  Plan plan = ndbg::plan_assembly(strong, hooks, strong_x, s);
  summary_.strong = plan.status;
  say("tolerance: strong plan " + plan.status + " (" + std::to_string(plan.steps.size()) + " steps, " +
      std::to_string(near.size()) + " pairs with patches within tol + t_ij, " +
      std::to_string(locked.size()) + " pairs overlapping in every instance)");
  seconds_ += now_s() - t0;
  if (plan.status == "complete") {
    summary_.chosen = "strong";
    return plan;
  }
  Plan nominal_plan = ndbg::plan_assembly(nominal, hooks, nominal_check, s);   // what the stage plans without tolerance
  summary_.nominal = nominal_plan.status;
  say("tolerance: nominal plan " + nominal_plan.status + " (" + std::to_string(nominal_plan.steps.size()) + " steps)");
  summary_.chosen = "nominal";
  if (nominal_plan.status != "complete" || !translations_only(nominal_plan)) return nominal_plan;
  // The weak NDBG: a contact blocks only where the parts touch in every instance (every nominal contact is a
  // relation that each instance keeps; gaps never block), sweeps of the parts shrunk by their tolerances, the
  // always-overlapping pairs locked.
  t0 = now_s();
  ndbg::Problem weak = nominal;
  ndbg::keep_touching(weak, [this](int i, int j) { return geo_->combined(i, j) <= tol_ || geo_->touching(i, j); });
  for (auto [i, j] : locked) ndbg::lock_pair(weak, i, j);
  ndbg::ExtendedCheck weak_x =
      ndbg::with_hits(nominal_in, [this](int i, const Vec3& d) { return geo_->weak_hits(i, d); }, true);
  Plan weak_plan = ndbg::plan_assembly(weak, hooks, weak_x, s);
  summary_.weak = weak_plan.status;
  say("tolerance: weak plan " + weak_plan.status);
  seconds_ += now_s() - t0;
  if (weak_plan.status != "infeasible") return nominal_plan;
  summary_.chosen = "weak";
  std::string overlap;
  for (auto [i, j] : locked)
    overlap += nominal.names[i] + " and " + nominal.names[j] + " overlap in every instance (shrunk by their tolerances " +
               fmt("%g", t_[i]) + " and " + fmt("%g", t_[j]) + " mm they still interfere deeper than " + fmt("%g", tol_) + " mm); ";
  for (auto& l : weak_plan.locked) l.reason = "no instance within tolerance can be assembled: " + overlap + l.reason;
  return weak_plan;
}

bool TolerancePlanner::fragile(const std::vector<int>& moving, const std::vector<int>& staying, const Vec3& d) {
  double gap = 0;
  for (int i : moving)
    for (int j : staying)
      if (geo_->strong_blocked(i, j, d, gap)) return true;
  return false;
}

void TolerancePlanner::annotate(Plan& plan, const std::set<std::pair<int, int>>& skip) {
  double t0 = now_s();
  std::map<std::string, int> id;
  for (const auto& p : a_.parts) id[p.name] = p.id;
  summary_.robust_steps = summary_.fragile_steps = 0;
  for (auto& st : plan.steps) {
    st.robust = true;
    st.clearance = -1;
    st.fragile.clear();
    Vec3 d = -st.insert_direction;   // the removal
    for (const auto& mn : st.moving)
      for (const auto& sn : st.base) {
        int i = id.at(mn), j = id.at(sn);
        if (skip.count({std::min(i, j), std::max(i, j)})) continue;
        double tij = geo_->combined(i, j);
        if (st.motion != "translation") {
          if (tij > 0) st.fragile.push_back({mn, sn, 0, tij, "not a translation: tolerance not checked"});
          continue;
        }
        double gap = 0;
        int why = geo_->strong_blocked(i, j, d, gap);
        double c = geo_->clearance(i, j, d);
        if (c >= 0 && (st.clearance < 0 || c < st.clearance)) st.clearance = c;
        if (why) st.fragile.push_back({mn, sn, gap, tij, why == 1 ? "gap along the motion" : "obstacle ahead"});
      }
    st.robust = st.fragile.empty();
    ++(*st.robust ? summary_.robust_steps : summary_.fragile_steps);
  }
  seconds_ += now_s() - t0;
  summary_.seconds = seconds_;
  plan.tolerance = summary_;
}

}  // namespace asmplan
