// All feasible one-step partitions of a small product by the arrangement-vertex method (paper, 6.2): the
// reference point for tests that compare it with dense sampling of S^2. Exponential in the units (<= 16).
#include "ndbg/ndbg.h"
#include "core/error.h"

#include <map>
#include <set>

namespace asmplan::ndbg {

std::vector<Partition> single_step_partitions(const Problem& p, const ExtendedCheck& check) {
  int n = p.size();
  std::map<int, int> uidx;
  std::vector<int> unit_of(n);
  std::vector<std::vector<int>> units;
  for (int k = 0; k < n; ++k) {
    auto it = uidx.find(p.unit[k]);
    if (it == uidx.end()) {
      it = uidx.emplace(p.unit[k], static_cast<int>(units.size())).first;
      units.emplace_back();
    }
    units[it->second].push_back(k);
    unit_of[k] = it->second;
  }
  int m = static_cast<int>(units.size());
  if (m > 16) throw std::invalid_argument("single_step_partitions: more than 16 units");
  std::vector<int> cs;
  for (std::size_t c = 0; c < p.constraints.size(); ++c)
    if (unit_of[p.constraints[c].a] != unit_of[p.constraints[c].b]) cs.push_back(static_cast<int>(c));
  std::vector<Vec3> dirs = candidate_directions(p, cs);
  std::set<unsigned> found;
  std::vector<Partition> out;
  std::set<std::array<long long, 3>> celled;
  unsigned full = (1u << m) - 1;
  const std::size_t n0 = dirs.size();   // cells only around the original candidates
  for (std::size_t q = 0; q < dirs.size(); ++q) {
    Vec3 d = dirs[q];
    Digraph g = infinitesimal_dbg(p, d, check.confirm);
    std::vector<unsigned> out_mask(m, 0);
    for (int a = 0; a < n; ++a)
      for (int b : g[a])
        if (unit_of[a] != unit_of[b]) out_mask[unit_of[a]] |= 1u << unit_of[b];
    std::map<int, std::vector<int>> hits;
    auto hit_mask = [&](int u) {
      unsigned mask = 0;
      for (int k : units[u]) {
        auto it = hits.find(k);
        if (it == hits.end()) it = hits.emplace(k, check.hits ? check.hits(k, d) : std::vector<int>{}).first;
        for (int j : it->second) mask |= 1u << unit_of[j];
      }
      return mask;
    };
    bool rejected = false;
    for (unsigned M = 1; M < full; ++M) {
      bool closed = true;
      for (int u = 0; u < m && closed; ++u)
        if ((M >> u & 1) && (out_mask[u] & ~M)) closed = false;
      if (!closed) continue;
      unsigned key = (M & 1) ? (full & ~M) : M;
      if (found.count(key)) continue;
      bool ok = true;
      for (int u = 0; u < m && ok; ++u)
        if ((M >> u & 1) && (hit_mask(u) & ~M & ~(1u << u))) ok = false;
      if (!ok) {
        rejected = true;
        continue;
      }
      found.insert(key);
      Partition part;
      part.d = (M & 1) ? Vec3(-d) : d;
      for (int u = 0; u < m; ++u)
        if (key >> u & 1) part.moving.insert(part.moving.end(), units[u].begin(), units[u].end());
      std::sort(part.moving.begin(), part.moving.end());
      out.push_back(part);
    }
    if (rejected && q < n0) {
      std::array<long long, 3> k = {std::llround(d.x() * 1e7), std::llround(d.y() * 1e7), std::llround(d.z() * 1e7)};
      if (celled.insert(k).second)
        for (const Vec3& e : cell_directions(p, cs, d)) dirs.push_back(e);
    }
  }
  return out;
}

}  // namespace asmplan::ndbg
