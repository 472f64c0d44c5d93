// The constraints stage (paper, section 8): validates the manifest's rules and turns fasteners, tool
// access, required subassemblies, the base part, allowed directions, precedence and linearity into the
// ndbg::Hooks that the partition search honours (every constraint edits DBGs: no generate-and-test).
// docs/constraints.md describes every rule, the detection of fasteners and the tool predicates.
#pragma once
#include "constraints/fastener_shape.h"
#include "tools/tool_library.h"
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/mesh.h"
#include "core/plan.h"
#include "ndbg/hooks.h"
#include <string>
#include <vector>

namespace asmplan {
class SweepIndex;
}

namespace asmplan::constraints {

// The parts' shape analyses (fastener_shape.h) and volumes, computed from the meshes alone: before the
// contacts are read, on another thread (precompute_shapes), for make_hooks to use instead of its own.
struct ShapeCache {
  std::vector<double> volume;             // |signed volume| per part
  std::vector<FastenerShape> shapes;      // per part: valid only where analysed
  std::vector<char> analysed;             // per part
};

struct ConstraintOptions {
  bool detect_by_name = true;     // parts named screw, bolt, nut, ... are fasteners (8.4)
  bool detect_by_shape = true;    // small, axisymmetric or slender parts touching >= 2 parts, removable
                                  // along their own axis, are fasteners (8.4)
  double small_fraction = 0.35;   // shape detection: bounding-box diagonal <= this x the product's
  double small_volume = 0.10;     // ... and volume <= this x the product's total volume
  double allowed_angle_deg = 5;   // an insertion direction within this angle of a listed one is allowed
  int max_tools_per_fastener = 3; // matched tools tried per fastener (one per family, preference order)
  // The plan stage's extended sweeps (geom/sweep.h), used for the fasteners' paths when its tolerance
  // is the product's (product_tolerance): the planner then reuses those sweeps and projections. Null: an
  // index of its own. Must outlive the hooks' construction only.
  SweepIndex* sweeps = nullptr;
  // Shapes and volumes computed ahead (precompute_shapes, with these options); null: computed here.
  const ShapeCache* shapes = nullptr;
};

// Every part's volume, and the shape analysis of every part that fastener detection may ask about (a
// declared or named fastener, or one small enough for detection by shape: ConstraintOptions'
// small_fraction and small_volume); make_hooks analyses any other part it needs itself.
ShapeCache precompute_shapes(const Assembly& a, const std::vector<Mesh>& meshes, const ConstraintOptions& options = {});

// What make_hooks found besides the hooks: the plan's `fasteners` and warnings for plan.json.
struct ConstraintsInfo {
  std::vector<FastenerUse> fasteners;     // in part-id order (fasteners planned as ordinary parts are not)
  std::vector<std::string> warnings;      // e.g. "the product is not connected", a generic tool, a nut that
                                          // goes in before its bolt, a fastener planned as an ordinary part
  // Interferences of the contact set that are insertions, not locking: a fastener interfering only with
  // parts it fastens (or its threaded bolt or nut) is threaded or pressed in along its axis. The plan stage
  // removes them from ContactSet::interferences before ndbg::make_problem, so they are not joined.
  std::vector<Interference> insertions;   // sorted by (a, b)
};

// Validates the rules of `a` (names resolved against the parts and `tools`) and builds the hooks:
//  - bindings(S): every required subassembly S_R with S_R strictly inside S (reason "required subassembly
//    NAME"); every declared tool use (Assembly::tools) on non-fastener targets T with T inside S whose
//    tool cannot be applied in S (reason names the tool, the targets and the obstructing parts);
//  - allowed_insertion(d): d within allowed_angle_deg of a direction of Rules::allowed_directions;
//  - fasteners: declared (Assembly::fasteners or Part::kind "fastener"), else detected by name or by
//    shape unless the part's kind is declared "part"; fastened parts: declared, else the non-fastener parts
//    it touches (a nut also fastens what its bolt fastens);
//  - place_fastener(k, S): the fastener goes in along its own axis from its head side (headless: either
//    end), its path to infinity is clear of S, the insertion direction is allowed, and its tool (declared,
//    else matched by head type and size) can be applied on it in S: F(S), over the tool's swing; a nut's
//    step also holds its bolt's head with the bolt's tool. why_not names the fastener, the tool and the
//    obstructing parts;
//  - base_part, precedence, linear_only, connected = true, tool_uses, required.
// Throws InputError (exit 2) naming the rule for: an unknown part or tool name, an unknown head type, a
// fastener that fastens nothing, contradictory precedence (names the cycle), a required subassembly that
// is not connected in the contact graph, a zero allowed direction. The hooks check tool access lazily, on
// the caller's meshes: `meshes` must outlive the hooks (`contacts` may go away after the call).
ndbg::Hooks make_hooks(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSet& contacts,
                       const ToolLibrary& tools, ConstraintsInfo* info, const ConstraintOptions& options = {});
// The same, reporting only the fasteners.
ndbg::Hooks make_hooks(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSet& contacts,
                       const ToolLibrary& tools, std::vector<FastenerUse>* fasteners_out = nullptr);

// Lower-case tokens of a part name, split at non-alphanumerics, letter/digit and lower/upper boundaries:
// "HexNut_M4x10" -> {"hex", "nut", "m", "4", "x", "10"}.
std::vector<std::string> name_tokens(const std::string& name);
// The fastener word of a part name ("screw", "bolt", "nut", "washer", "rivet", "pin", "dowel", "stud",
// "clip", ... as a whole token, case-insensitive, plural 's' allowed), or "".
std::string fastener_word(const std::string& name);
// The head type a part name implies ("nut" -> "hex", "torx" -> "torx", "socket" -> "hex_socket", ...), or "".
std::string head_hint(const std::string& name);

// Connected components of `parts` in the contact graph G_C (8.1): patches and interferences (parts that
// overlap, joined or not, are connected). Each sorted, ordered by smallest id.
std::vector<std::vector<int>> contact_components(const ContactSet& contacts, const std::vector<int>& parts);

// Whether unit insertion direction `d` is within `angle_deg` of one of `allowed` (empty: all allowed).
bool direction_allowed(const Vec3& d, const std::vector<Vec3>& allowed, double angle_deg);

// Checks precedence pairs (a before b) for a cycle; returns it as part ids a, b, ..., a, or empty.
std::vector<int> precedence_cycle(int part_count, const std::vector<std::pair<int, int>>& precedence);

}  // namespace asmplan::constraints
