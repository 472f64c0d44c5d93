// The fasteners' first placements warmed on another thread (Hooks::warm, paper 8.2): the probes a first
// placement fills, in fastener order, each fastener's slot claimed or taken over by the planner.
#include "constraints/internal.h"

namespace asmplan::constraints::detail {
namespace {

// What the first placement of fastener k into the whole product computes, done ahead: along its
// directions in order, the tools of the first one whose path is clear, up to the first that fits (the
// probes and box trees memoise every answer). The answer itself is not kept: only the probes are warm.
void warm_fastener(const Context& ctx, int k, const std::atomic<bool>& stop) {
  const FastenerInfo& f = ctx.fasteners[k];
  const std::vector<char> in_s(ctx.names.size(), 1), in_t = membership(ctx.names.size(), f.targets);
  for (const auto& d : f.dirs) {
    bool clear = true;
    for (int j : d.path) clear = clear && (j == f.part);
    if (!clear) continue;
    for (const auto& o : d.tools) {
      if (stop) return;
      if (feasible(o, in_s, in_t, nullptr)) return;
    }
    return;
  }
}

}  // namespace

// Fastener k's tool options become the calling thread's: taken before the worker starts on them, or waited
// for while it is on them.
void take_from_worker(const Context& ctx, int k) {
  if (static_cast<std::size_t>(k) < ctx.warm.size()) ctx.warm.ensure(k, [] {});
}

// Hooks::warm: every fastener's first placement (warm_fastener), in fastener order, on the calling thread;
// the planning thread takes over a fastener it needs first.
void warm_placements(const Context& ctx, const std::atomic<bool>& stop) {
  for (std::size_t k = 0; k < ctx.fasteners.size() && !stop; ++k)
    ctx.warm.claim_and_run(k, [&] { warm_fastener(ctx, static_cast<int>(k), stop); });
}

}  // namespace asmplan::constraints::detail
