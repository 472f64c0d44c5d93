// Mesh normalisation of one imported part: vertex welding with a length tolerance, removal of
// degenerate triangles, and the checks that make contacts reliable (closed, manifold, consistently and
// outwardly oriented). The problems found become warnings with counts (Part::warnings).
#pragma once
#include "core/mesh.h"
#include <string>
#include <vector>

namespace asmplan {

// Counts found while normalising one mesh; every count is of triangles or edges after welding.
struct MeshReport {
  std::size_t input_triangles = 0;
  std::size_t degenerate_dropped = 0;   // zero-area (after welding) or repeated-vertex triangles
  std::size_t duplicate_dropped = 0;    // a triangle on the same three vertices as an earlier one
  std::size_t boundary_edges = 0;       // edges with one triangle: the mesh is not closed
  std::size_t nonmanifold_edges = 0;    // edges with more than two triangles
  std::size_t misoriented_edges = 0;    // edges whose two triangles traverse it in the same direction
  bool flipped = false;                 // negative volume: the whole mesh was turned outward
  Aabb box;                             // of the result
  double volume = 0;                    // signed volume of the result (after any flip)
};

// Welds vertices closer than `weld_tol` (mm; a grid hash, so the merge is transitive and deterministic
// in input order), drops degenerate and duplicate triangles (area below weld_tol^2 / 2 or a repeated
// index), measures closedness, manifoldness and orientation, and flips a closed mesh with negative
// volume. Returns what was done; `m` is rewritten in place.
MeshReport normalise_mesh(Mesh& m, double weld_tol);

// Human-readable warnings for Part::warnings, e.g. "not closed: 12 boundary edges".
std::vector<std::string> warnings_of(const MeshReport& r);

}  // namespace asmplan
