// Why a subassembly is locked (paper, 6.2): for each unit, whether some candidate direction frees it from
// its contacts, what its extended motion along that direction hits (and where), or which rule holds it.
#include "ndbg/planner_internal.h"
#include "core/io.h"

namespace asmplan::ndbg::detail {

// The reason of `locked` for the node L, from the directions its search tried.
std::string Planner::lock_reason(Local& L, const std::vector<Vec3>& dirs) {
  std::vector<std::string> parts;
  for (const auto& r : L.bind_reasons) parts.push_back("bound: " + r);
  int m = static_cast<int>(L.units.size());
  const Vec3 axes[6] = {Vec3::UnitX(), -Vec3::UnitX(), Vec3::UnitY(), -Vec3::UnitY(), Vec3::UnitZ(), -Vec3::UnitZ()};
  const std::size_t kMaxUnits = 16;
  for (int u = 0; u < m && static_cast<std::size_t>(u) < kMaxUnits; ++u) {
    std::string who = join_names(names(L.units[u]), 4);
    // Directions along which u alone is free of its contacts.
    const Vec3* free_dir = nullptr;
    std::vector<std::pair<int, int>> blocked_ext;
    Vec3 chosen;
    for (const Vec3& d : dirs) {
      if (!geo(L, d)[u].empty()) continue;
      auto bad = extended(L, d, {u}, false);
      if (!free_dir) {
        chosen = d;
        free_dir = &chosen;
        blocked_ext = bad;
      }
      if (bad.empty()) {
        chosen = d;
        free_dir = &chosen;
        blocked_ext.clear();
        break;
      }
    }
    if (!free_dir) {
      std::string s = who + " is held by its contacts (no direction frees it):";
      for (const Vec3& d : axes) {
        std::vector<std::string> by;
        for (int v : geo(L, d)[u]) by.push_back(join_names(names(L.units[v]), 3));
        s += " along " + direction_name(d) + " by " + (by.empty() ? std::string("nothing") : join_names(by, 6)) + ";";
      }
      s.pop_back();
      parts.push_back(s);
    } else if (!blocked_ext.empty()) {
      auto [i, j] = blocked_ext.front();
      std::string s = who + " can start to move along " + direction_name(*free_dir) + " but hits " + P_.names[j];
      double dist = 0;
      Vec3 at;
      if (X_.detail && X_.detail(i, j, *free_dir, dist, at))
        s += " after " + fmt("%.4g", dist) + " mm at " + point_name(at);
      parts.push_back(s);
    } else {
      std::string s = who + " could leave along " + direction_name(*free_dir) + " alone, but ";
      if (u == L.base_unit) s += "it is the base part";
      else if (!L.rule[u].empty()) {
        std::vector<std::string> after;
        for (int v : L.rule[u]) after.push_back(join_names(names(L.units[v]), 3));
        s += "the precedence rules require it to be assembled before " + join_names(after, 6);
      } else if (H_.linear_only || H_.connected) {
        s += "the rest would not stay connected" + std::string(H_.allowed_insertion ? " or the direction is not allowed" : "");
      } else {
        s += "no rule allows it";
      }
      parts.push_back(s);
    }
  }
  if (static_cast<std::size_t>(m) > kMaxUnits) parts.push_back("... (" + std::to_string(m) + " units in all)");
  std::string out;
  for (const auto& s : parts) out += (out.empty() ? "" : "; ") + s;
  return out;
}

}  // namespace asmplan::ndbg::detail
