// Sealed cavities (paper, 5: what no extended motion separates). Part A is sealed in part B when an
// interior point of A lies inside a closed connected shell of B: any rigid motion taking A to infinity
// would carry that point across the shell, that is through B. This proves "no path" where a path
// planner can only spend its budget (a cube in the closed void of a box; a ball in a sealed housing).
#pragma once
#include "core/mesh.h"
#include "geom/tri_tree.h"

#include <vector>

namespace asmplan {

// The closed connected shells of one part's mesh: components (triangles joined across shared edges,
// vertices welded by exact position) in which every edge belongs to exactly two triangles.
struct Shells {
  const Mesh* mesh = nullptr;
  TriTree tree;                    // over the whole mesh
  bool all_closed = false;         // every triangle is in a closed shell (the part is a closed solid)
  std::vector<Mesh> closed;        // each closed shell, with the mesh's vertices and its own triangles
  std::vector<TriTree> trees;
  std::vector<Aabb> boxes;
};
// `m` is referenced, not copied: it must outlive the result (hence no temporaries).
Shells closed_shells(const Mesh& m);
Shells closed_shells(Mesh&&) = delete;

// True when `inner` (a closed solid) is proved sealed in a closed shell of `outer`, parts in place in U,
// `tol` the contact tolerance (mm): an interior point of `inner` more than 2 tol from its surface lies
// more than tol inside a closed shell of `outer`. False means "not proved", never "free".
bool sealed_in(const Shells& inner, const Shells& outer, double tol);

}  // namespace asmplan
