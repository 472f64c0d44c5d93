// The strong and weak NDBGs of toleranced parts (paper, 7; issue 26, docs/tolerances.md) as edits of the
// nominal Problem: the same DBGs with arcs added (strong) or removed (weak), and pairs locked both ways where
// the parts overlap in every instance. The geometry that decides which arcs comes from contacts/tolerance.h.
#pragma once
#include "ndbg/ndbg.h"

#include <functional>

namespace asmplan::ndbg {

// Binds parts a and b both ways in every DBG: hard constraints along +-X, +-Y, +-Z (every direction d has
// |n . d| >= 1/sqrt(3) for one of them), so that no partition separates them.
void lock_pair(Problem& p, int a, int b);

// The weak NDBG's blocking constraints: those of the pairs that `touch_always` says touch in every instance are
// kept, the others removed; their normals stay candidate directions (extra_directions), so the weak search
// tries every direction the nominal one would.
void keep_touching(Problem& p, const std::function<bool(int a, int b)>& touch_always);

// Extended check of the strong (or weak) NDBG over the nominal one: hits(i, d) are those of `nominal` joined
// with (strong: union) or replaced by (weak) `extra`; detail and sweeps are the nominal ones. Motions are not
// wired: a toleranced plan is a plan of translations (docs/tolerances.md).
ExtendedCheck with_hits(const ExtendedCheck& nominal, std::function<std::vector<int>(int, const Vec3&)> extra,
                        bool replace);

}  // namespace asmplan::ndbg
