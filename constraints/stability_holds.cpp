// The hold search of stability (paper, 8.3; docs/stability.md): the forced holds, one more held body, the
// greedy growth; the memoised StabilityCheck that the planner calls.
#include "constraints/stability_internal.h"

#include <algorithm>
#include <ctime>
#include <unordered_map>

namespace asmplan::constraints::detail {
namespace {

// S stays put with `fixed` held: the fast certificate for every gravity direction, else the LP.
bool stays(const StabilityModel& m, const Bodies& B, const std::vector<char>& fixed, std::vector<double>* slack, int& lps,
           StabilityMemo* memo = nullptr) {
  if (certified(m, B, fixed, memo)) return true;
  std::vector<int> falling = unsupported(m, B, fixed);
  if (!falling.empty()) {   // no LP: the holds to try first are the falling bodies, heaviest first
    if (slack) {
      slack->assign(B.list.size(), 0);
      for (int b : falling) (*slack)[b] = B.list[b].mass;
    }
    return false;
  }
  auto downs = tilted_downs(m);
  ++lps;
  return equilibrium_lp(m, B, fixed, downs, slack) <= kFeasible * B.total;
}

// Body b stays put when every other body is fixed (necessary for S to stay put without holding b).
bool locally_stable(const StabilityModel& m, const Bodies& B, int b, int& lps) {
  // No contact that pushes upwards at all (side pushes do not grip, a ceiling's cone points down): it falls.
  bool lifts = false;
  for (const auto& tc : B.list[b].touches) lifts = lifts || tc.n().dot(m.up) > 1e-9;
  if (!lifts) return false;
  auto downs = tilted_downs(m);
  bool fast = true;
  Ranking R = rank_bodies(m, B, {}, {b});
  for (const Vec3& d : downs) fast = fast && parallel_cascade(m, B, {}, d, R, false);
  if (fast) return true;
  std::vector<char> fixed(B.list.size(), 1);
  fixed[b] = 0;
  ++lps;
  return equilibrium_lp(m, B, fixed, downs, nullptr) <= kFeasible * B.total;
}

}  // namespace

}  // namespace asmplan::constraints::detail

namespace asmplan::constraints {

using namespace detail;

HoldResult find_hold(const StabilityModel& m, const PartSet& S, int base, StabilityMemo* memo) {
  HoldResult r;
  if (S.size() <= 1) return r;
  Bodies B = make_bodies(m, S, base < 0 ? stability_base(m, S) : base);
  int nb = static_cast<int>(B.list.size());
  if (nb <= 1 || B.base < 0) return r;
  std::vector<char> table = on_table(m, B);
  std::vector<char> held(nb, 0), fixed = table;
  fixed[B.base] = 1;
  // S certified as it stands: stable, no hold (no body can then fall with the others fixed either).
  if (certified(m, B, fixed, memo)) return r;
  complete_bodies(m, B);
  // Forced holds: a body that falls even with every other body fixed is in every hold set.
  for (int b = 0; b < nb; ++b) {
    if (b == B.base || table[b]) continue;
    std::uint64_t key = local_key(B.list[b]);
    auto it = memo ? memo->local.find(key) : std::unordered_map<std::uint64_t, bool>::iterator();
    bool ok = memo && it != memo->local.end() ? it->second : locally_stable(m, B, b, r.lps);
    if (memo && it == memo->local.end()) memo->local.emplace(key, ok);
    held[b] = !ok;
  }
  fixed = held;
  for (int b = 0; b < nb; ++b) fixed[b] = fixed[b] || table[b];
  fixed[B.base] = 1;
  std::vector<double> slack;
  if (stays(m, B, fixed, &slack, r.lps, memo)) { r.hold = held_parts(B, held); return r; }
  // One more held body: the free ones by decreasing slack (the LP's residual on their balance).
  std::vector<int> order;
  for (int b = 0; b < nb; ++b)
    if (!fixed[b]) order.push_back(b);
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return slack[x] > slack[y]; });
  r.minimum = static_cast<int>(order.size()) <= m.settings.max_single_holds;
  for (std::size_t i = 0; i < order.size() && static_cast<int>(i) < m.settings.max_single_holds; ++i) {
    std::vector<char> f2 = fixed;
    f2[order[i]] = 1;
    if (stays(m, B, f2, nullptr, r.lps)) {
      held[order[i]] = 1;
      r.hold = held_parts(B, held);
      return r;
    }
  }
  // Greedy growth: hold the body with the largest slack until S stays put (all held: it does).
  r.minimum = false;
  while (true) {
    int pick = -1;
    for (int b = 0; b < nb; ++b)
      if (!fixed[b] && (pick < 0 || slack[b] > slack[pick])) pick = b;
    if (pick < 0) break;
    held[pick] = fixed[pick] = 1;
    if (stays(m, B, fixed, &slack, r.lps)) break;
  }
  r.hold = held_parts(B, held);
  return r;
}

std::vector<int> StabilityCheck::operator()(const PartSet& S, int base) {
  ++calls_;
  auto cpu = [] {   // this thread's CPU time: the share of the stage stays measurable on a loaded machine
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
  };
  double t0 = cpu();   // the lookups count too
  std::uint64_t h = 1469598103934665603ull ^ static_cast<std::uint64_t>(base + 1);   // FNV-1a
  for (int p : S) h = (h ^ static_cast<std::uint64_t>(p)) * 1099511628211ull;
  auto& bucket = memo_[h];
  const Entry* hit = nullptr;
  for (const auto& e : bucket)
    if (e.base == base && e.S == S) hit = &e;
  if (!hit) {
    HoldResult r;
    // S is the last stable subassembly plus or minus one part (a plan's steps in order, or the greedy
    // search taking a product apart): update its certificate, built when the pattern first shows (so the
    // scattered queries of the AND/OR search cost no chain).
    bool grows = base == last_base_ && ((S.size() == last_stable_.size() + 1 &&
                  std::includes(S.begin(), S.end(), last_stable_.begin(), last_stable_.end())) ||
                 (S.size() + 1 == last_stable_.size() &&
                  std::includes(last_stable_.begin(), last_stable_.end(), S.begin(), S.end())));
    // A build costs a certificate: when builds stop paying (the AND/OR search jumping about), stop building.
    if (grows && !(chain_.valid && chain_.S == last_stable_) && (builds_ < 16 || chained_ >= builds_)) {
      ++builds_;
      chain_build(*m_, last_stable_, base, chain_);
    }
    if (grows && chain_extend(*m_, S, base, chain_)) {
      ++chained_;
    } else {
      r = find_hold(*m_, S, base, &memo_local_);
    }
    if (r.hold.empty()) {
      last_stable_ = S;
      last_base_ = base;
    }
    lps_ += r.lps;
    bucket.push_back({S, base, std::move(r.hold)});
    hit = &bucket.back();
    ++computed_;
  }
  seconds_ += cpu() - t0;
  return hit->hold;
}

}  // namespace asmplan::constraints
