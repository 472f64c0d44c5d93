// The rigid bodies of a subassembly S (paper, 8.3): parts joined by interference or by engaged fasteners,
// their masses, floors and touches in flat stores; the table they may stand on; the local memo's key.
#include "constraints/stability_internal.h"

#include <algorithm>
#include <limits>

namespace asmplan::constraints::detail {

Bodies make_bodies(const StabilityModel& m, const PartSet& S, int base) {
  int n = static_cast<int>(m.mass.size());
  std::vector<int> parent(n, -1);
  for (int k : S) parent[k] = k;
  auto root = [&](int k) { while (parent[k] != k) k = parent[k] = parent[parent[k]]; return k; };
  auto unite = [&](int x, int y) { x = root(x), y = root(y); if (x != y) parent[std::max(x, y)] = std::min(x, y); };
  for (int k : S)
    if (parent[m.unit[k]] >= 0) unite(k, m.unit[k]);
  for (const auto& f : m.fasteners) {
    if (parent[f.part] < 0) continue;
    bool engaged = true;
    for (int q : f.fastens) engaged = engaged && q >= 0 && q < n && parent[q] >= 0;
    for (int q : f.partners) engaged = engaged && q >= 0 && q < n && parent[q] >= 0;
    if (engaged && !f.fastens.empty())
      for (int q : f.fastens) unite(f.part, q);
  }
  Bodies B;
  std::vector<int> body_of(n, -1), index(n, -1);
  double total = m.total_mass;   // the product's: a body's mass is the same in every S (memo keys)
  for (int k : S) B.total += m.mass[k] / total;
  std::vector<std::size_t> at;   // per body: its next slot in part_store
  for (int k : S) {
    int r = root(k);
    if (index[r] < 0) { index[r] = static_cast<int>(B.list.size()); B.list.emplace_back(); at.push_back(0); }
    Body& b = B.list[index[r]];
    ++at[index[r]];
    body_of[k] = index[r];
    b.mass += m.mass[k] / total;
    b.com += m.mass[k] / total * m.com[k];
    if (b.rep < 0 || m.volume[k] > m.volume[b.rep]) b.rep = k;
  }
  B.part_store.resize(S.size());
  for (std::size_t bi = 0, sum = 0; bi < B.list.size(); ++bi) {
    B.list[bi].parts = {B.part_store.data() + sum, at[bi]};
    std::swap(at[bi], sum);
    sum += at[bi];
  }
  for (int k : S) B.part_store[at[body_of[k]]++] = k;
  std::size_t most = 0;   // an upper bound: the store never moves while it fills
  for (int k : S) most += m.floors[k].size();
  B.floor_store.reserve(most);
  std::vector<std::size_t> f0(B.list.size() + 1, 0);
  for (std::size_t bi = 0; bi < B.list.size(); ++bi) {
    B.list[bi].com /= B.list[bi].mass;
    f0[bi] = B.floor_store.size();
    for (int k : B.list[bi].parts)
      for (int i : m.floors[k]) {
        const ContactPoint& c = m.contacts[k][static_cast<std::size_t>(i)];
        int o = body_of[c.other];
        if (o >= 0 && o != static_cast<int>(bi)) B.floor_store.push_back({o, &c});
      }
  }
  f0[B.list.size()] = B.floor_store.size();
  for (std::size_t bi = 0; bi < B.list.size(); ++bi)
    B.list[bi].floors = {B.floor_store.data() + f0[bi], f0[bi + 1] - f0[bi]};
  B.base = base >= 0 && base < n ? body_of[base] : -1;
  B.body_of = std::move(body_of);
  return B;
}

// Every touch of every body, and the parts each touches (what the LP and the forced-hold tests read).
void complete_bodies(const StabilityModel& m, Bodies& B) {
  if (!B.touch_store.empty()) return;
  std::size_t most = 0;   // an upper bound of the touches: the stores never move while they fill
  for (const auto& b : B.list)
    for (int k : b.parts) most += m.contacts[k].size();
  B.touch_store.reserve(most);
  B.touched_store.reserve(most);
  std::vector<std::size_t> t0(B.list.size() + 1, 0), p0(B.list.size() + 1, 0);
  for (std::size_t bi = 0; bi < B.list.size(); ++bi) {
    const Body& b = B.list[bi];
    t0[bi] = B.touch_store.size();
    p0[bi] = B.touched_store.size();
    for (int k : b.parts)
      for (const auto& c : m.contacts[k]) {
        int o = B.body_of[c.other];
        if (o < 0 || o == static_cast<int>(bi)) continue;
        B.touch_store.push_back({o, &c});
        if (B.touched_store.size() == p0[bi] || B.touched_store.back() != c.other) B.touched_store.push_back(c.other);
      }
    auto from = B.touched_store.begin() + static_cast<long>(p0[bi]);
    if (b.parts.size() > 1) std::sort(from, B.touched_store.end());   // one part: sorted already
    B.touched_store.erase(std::unique(from, B.touched_store.end()), B.touched_store.end());
  }
  t0[B.list.size()] = B.touch_store.size();
  p0[B.list.size()] = B.touched_store.size();
  for (std::size_t bi = 0; bi < B.list.size(); ++bi) {   // the stores are complete: point into them
    B.list[bi].touches = {B.touch_store.data() + t0[bi], t0[bi + 1] - t0[bi]};
    B.list[bi].touched_parts = {B.touched_store.data() + p0[bi], p0[bi + 1] - p0[bi]};
  }
}

std::vector<int> held_parts(const Bodies& B, const std::vector<char>& held) {
  std::vector<int> out;
  for (std::size_t b = 0; b < B.list.size(); ++b)
    if (held[b]) out.push_back(B.list[b].rep);
  std::sort(out.begin(), out.end());
  return out;
}

// The table: bodies standing level with the base rest on it (fixed, never held).
std::vector<char> on_table(const StabilityModel& m, const Bodies& B) {
  int nb = static_cast<int>(B.list.size());
  std::vector<char> table(nb, 0);
  double base_low = std::numeric_limits<double>::infinity();
  for (int p : B.list[B.base].parts) base_low = std::min(base_low, m.low[p]);
  for (int b = 0; b < nb; ++b)
    for (int p : B.list[b].parts)
      if (std::abs(m.low[p] - base_low) <= m.table_tol) table[b] = 1;
  return table;
}

// The local test's memo key: a 64-bit hash (FNV-1a, then a final mix) of the body's parts and the parts
// it touches in S.
std::uint64_t local_key(const Body& b) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](long long v) { h = (h ^ static_cast<std::uint64_t>(v)) * 1099511628211ull; };
  for (int k : b.parts) mix(k);
  mix(-1);
  for (int k : b.touched_parts) mix(k);
  h ^= h >> 31;
  return h * 0x9e3779b97f4a7c15ull;
}

}  // namespace asmplan::constraints::detail
