// Specks (issue 29): a body of a multi-body file smaller than twice the contact tolerance along every axis
// is modelling debris (a KiCad model's 0.01-0.02 mm cube); the import drops it and says so (settings.specks).
#pragma once
#include "core/assembly.h"
#include "core/mesh.h"
#include "importers/manifest.h"

#include <vector>

namespace asmplan {

// KiCad's debris is an absolute 0.01-0.02 mm cube: 0.4 to 1.04 contact tolerances in the 60 Battery and
// Relay models checked, whose smallest real body is 57 tolerances; twice the tolerance separates them.
constexpr double kSpeckTolerances = 2.0;

// Drops from `a` (and from `part_meshes`, parallel to a.parts) every part whose source is a body of a
// multi-body file ("FILE#BODY") and whose box is under kSpeckTolerances * `tol` along every axis: the planner cannot
// tell it from a point. A warning on the first remaining part of its file names it, its size and the
// tolerance. Kept: everything when man.specks is "keep"; a part the manifest lists or its annotations
// name; the last part. Part ids are renumbered.
void drop_specks(const Manifest& man, double tol, Assembly& a, std::vector<Mesh>& part_meshes);

}  // namespace asmplan
