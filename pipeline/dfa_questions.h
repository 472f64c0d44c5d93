// Boothroyd's first two minimum-part questions from the geometry (issue 25; paper, 4.3 and 6.2 for the
// infinitesimal motions, 3 for the extended ones): bounded free motions of a part in the assembled product,
// and whether a part merged with a neighbour still lets the planner assemble the product. Used by dfa.cpp.
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/mesh.h"
#include "core/plan.h"
#include "pipeline/dfa.h"

#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace asmplan {

class SweepIndex;
class Replayer;

// The extended checks over the assembled product, built on first use and shared by every part's question 1.
class DfaGeometry {
 public:
  DfaGeometry(const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes);
  ~DfaGeometry();
  SweepIndex& sweeps();
  Replayer& replay();
  const Assembly& a;
  const ContactSet& c;
  const std::vector<Mesh>& meshes;

 private:
  std::unique_ptr<SweepIndex> sweeps_;
  std::unique_ptr<Replayer> replay_;
};

// Question 1 for the part with id `id`, from its contacts (twist LPs, ndbg/twist.h) and the extended
// motions (translations: geom/sweep.h; rotations: geom/replay.h). Yes with `motion` set when a bounded free
// motion longer than the clearance is found; no when every motion is blocked within it; assumed otherwise
// (the part leaves freely along some direction, or the deadline passed).
DfaAnswer moves_from_geometry(DfaGeometry& g, int id, const DfaOptions& o,
                              std::chrono::steady_clock::time_point deadline, DfaMotion& motion);

// Question 1 from the geometry for every part of `r` but the first, the fasteners and those the manifest
// answers (within o.moves_budget); sets r.moves_seconds.
void moves_by_geometry(DfaResult& r, const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes,
                       const DfaOptions& o);

// The clearance a motion of part `id` must exceed (DfaOptions).
double dfa_clearance(const Assembly& a, const std::vector<Mesh>& meshes, int id, const DfaOptions& o);

// The product with part `part` merged into `into` (one part named `into`: meshes concatenated; contacts,
// interferences, fasteners, tools, subassemblies and rules renamed; the pair between them dropped).
struct MergedProduct {
  Assembly a;
  ContactSet c;
  std::vector<Mesh> meshes;
};
MergedProduct merge_parts(const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes,
                          const std::string& part, const std::string& into);

// Question 2 without a planner run: the product's plan `p` (complete) reordered so that part P and its
// neighbour m enter as one piece (P with m at m's first step, or m with P at P's step), every changed step
// checked with the sweep `sw` over the product's own `meshes` (and, where a step drives a fastener with a tool,
// the part carried in early kept out of the tool's way by a box test). Returns the proof (a sentence) when every step
// passes, else "" with `why_not` saying which step fails (then only the planner can tell).
std::string reordered_plan_proof(const Plan& p, const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes,
                                 SweepIndex& sw, const std::string& P, const std::string& m, std::string& why_not);

// Question 2 by the planner for the parts of `r` (in assembly order, questions 1 and 3 answered) that are not
// the first, do not move and are not of another material: each merged with its neighbours in turn (already
// assembled first, then by contact area; never a fastener or a moving part) and the product planned again
// with o.replan. A complete plan proves it combinable (DfaPart::combine_with); no plan with every neighbour
// proves it separate (DfaPart::locked: what the merge locks). Sets r.separate_seconds and r.replans.
void separate_by_planner(DfaResult& r, const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes,
                         const Plan& p, const DfaOptions& o);

}  // namespace asmplan
