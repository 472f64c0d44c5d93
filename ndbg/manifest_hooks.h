// The constraint hooks (hooks.h) that the manifest alone gives (paper, 8.4): base part, precedence, allowed
// insertion directions, linear sequences, required subassemblies and declared fasteners. The constraints
// stage adds tool access and fastener detection on top; this is what asmplan-plan uses without it.
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/plan.h"
#include "ndbg/hooks.h"
#include <vector>

namespace asmplan::ndbg {

// Throws InputError naming the rule for an unknown part name, a fastener that fastens nothing, or a
// precedence cycle. `fasteners_out` (optional) receives the declared fasteners for plan.json.
Hooks hooks_from_manifest(const Assembly& a, const ContactSet& c, std::vector<FastenerUse>* fasteners_out);

}  // namespace asmplan::ndbg
