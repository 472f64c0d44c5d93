// Replays plan.json (see verify.h): rebuilds the subassemblies step by step from the tree's leaves, checks
// that every step joins two existing subassemblies, then sweeps each step's moving set along its removal
// direction against its base, pair by pair (paper, 2; the extended check of DESIGN.md).
#include "ndbg/verify.h"
#include "ndbg/ndbg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

namespace asmplan::ndbg {

namespace {
void leaves(const TreeNode& n, std::vector<std::vector<std::string>>& out) {
  if (n.children.empty()) {
    if (!n.parts.empty()) out.push_back(n.parts);
    return;
  }
  for (const auto& c : n.children) leaves(c, out);
}
}  // namespace

VerifyReport verify_plan(const Plan& plan, const std::vector<std::string>& part_names, const PairSweep& sweep) {
  VerifyReport r;
  std::map<std::string, int> id;
  for (std::size_t k = 0; k < part_names.size(); ++k) id[part_names[k]] = static_cast<int>(k);
  auto bad = [&](const std::string& s) { r.violations.push_back(s); };

  // Subassemblies before the first step: the tree's leaves (joined units), else single parts.
  std::vector<std::vector<std::string>> lv;
  leaves(plan.tree, lv);
  std::map<std::string, int> group_of;   // part -> current subassembly id
  std::map<int, std::set<std::string>> groups;
  int next = 0;
  for (const auto& l : lv) {
    for (const auto& p : l) {
      if (!id.count(p)) bad("tree: unknown part \"" + p + "\"");
      else if (group_of.count(p)) bad("tree: part \"" + p + "\" is in two leaves");
      else {
        group_of[p] = next;
        groups[next].insert(p);
      }
    }
    ++next;
  }
  for (const auto& p : part_names)
    if (!group_of.count(p)) {
      group_of[p] = next;
      groups[next++].insert(p);
    }

  // Assembly order: each step must join two whole subassemblies.
  for (const auto& st : plan.steps) {
    std::string where = "step " + std::to_string(st.index);
    bool ok = !st.moving.empty() && !st.base.empty();
    if (!ok) bad(where + ": empty moving or base set");
    std::set<int> gm, gb;
    for (const auto& p : st.moving) {
      if (!id.count(p)) { bad(where + ": unknown part \"" + p + "\""); ok = false; continue; }
      gm.insert(group_of[p]);
    }
    for (const auto& p : st.base) {
      if (!id.count(p)) { bad(where + ": unknown part \"" + p + "\""); ok = false; continue; }
      gb.insert(group_of[p]);
    }
    if (!ok) continue;
    auto whole = [&](const std::set<int>& g, const std::vector<std::string>& list) {
      return g.size() == 1 && groups[*g.begin()].size() == list.size();
    };
    if (!whole(gm, st.moving)) { bad(where + ": the moving set is not one subassembly built by earlier steps"); continue; }
    if (!whole(gb, st.base)) { bad(where + ": the base set is not one subassembly built by earlier steps"); continue; }
    if (*gm.begin() == *gb.begin()) { bad(where + ": moving and base overlap"); continue; }
    int keep = *gb.begin(), drop = *gm.begin();
    for (const auto& p : groups[drop]) {
      groups[keep].insert(p);
      group_of[p] = keep;
    }
    groups.erase(drop);
  }
  if (plan.status == "complete" && groups.size() != 1)
    bad("the plan says complete but its steps leave " + std::to_string(groups.size()) + " separate subassemblies");

  // Disassembly order: sweep each step's moving set along its removal direction against its base.
  for (auto it = plan.steps.rbegin(); it != plan.steps.rend(); ++it) {
    const Step& st = *it;
    std::string where = "step " + std::to_string(st.index);
    double len = st.insert_direction.norm();
    if (!(len > 1e-9) || !std::isfinite(len)) { bad(where + ": insert_direction is not a direction"); continue; }
    if (st.motion != "translation") { bad(where + ": motion \"" + st.motion + "\" cannot be replayed"); continue; }
    Vec3 removal = -st.insert_direction / len;
    ++r.steps_checked;
    for (const auto& a : st.moving) {
      if (!id.count(a)) continue;
      for (const auto& b : st.base) {
        if (!id.count(b)) continue;
        double dist = 0;
        Vec3 at = Vec3::Zero();
        ++r.pair_sweeps;
        if (sweep(id[a], id[b], removal, dist, at)) {
          char buf[160];
          std::snprintf(buf, sizeof buf, " after %.4g mm at (%.4g, %.4g, %.4g)", dist, at.x(), at.y(), at.z());
          bad(where + ": " + a + ", removed along " + direction_name(removal) + " (inserted along " +
              direction_name(st.insert_direction / len) + "), hits " + b + buf);
        }
      }
    }
  }
  return r;
}

}  // namespace asmplan::ndbg
