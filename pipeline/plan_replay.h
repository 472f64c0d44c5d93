// The plan stage's last act (issue 21; paper, 2: assembly by disassembly): every step of a plan is replayed
// by geom/replay.h, which shares no shortcut with the search, and a step it rejects is never written as planned.
#pragma once
#include "core/contact_set.h"
#include "core/mesh.h"
#include "core/plan.h"
#include "geom/replay.h"
#include "ndbg/verify.h"

#include <set>
#include <string>
#include <utility>
#include <vector>

namespace asmplan {

// The part pairs a replay does not test: a fastener threaded or pressed into what it interferes with (the
// parts it fastens and the other fasteners: docs/constraints.md, "Insertion"), as plan.fasteners and
// contacts.json's interferences record them. Pairs (lower id, higher id).
std::set<std::pair<int, int>> insertion_pairs(const Plan& plan, const ContactSet& c);

// verify_plan (ndbg/verify.h) with the replay's tests: a translation step's pairs swept exactly, a rotation or
// path step's moving set carried through its poses, solids that overlap where they stand (geom/overlap.h).
// The sweeps and paths run on `threads` threads; the report is the same whatever their number.
ndbg::VerifyReport replay_plan(const Plan& plan, const std::vector<std::string>& names, const std::vector<Mesh>& meshes,
                               double tolerance, const std::set<std::pair<int, int>>& skip, int threads = 1);

// The replay's threads: the machine's cores, at most 8; the environment variable ASMPLAN_REPLAY_THREADS=N (1..64)
// sets it (for benchmarks).
int replay_threads();

// Each step in `colliding` (step index -> why) is unplanned: the tree node it builds becomes one leaf holding
// all its parts, listed in `locked` with the collision named, and every step below that node goes too (the
// steps are renumbered, the tree's step numbers with them). A complete plan becomes partial. Returns the
// number of steps removed.
int unplan_steps(Plan& plan, const std::map<int, std::string>& colliding);

}  // namespace asmplan
