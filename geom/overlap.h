// Overlap of solids by containment (paper, 4.3: an interference deeper than the tolerance that no surface
// crossing shows). Two solids occupying the same space (an exact duplicate, or the same cylinder faceted
// twice) have coincident surfaces that never cross by more than tol: a point well inside one closed solid
// that lies inside the other's material (odd ray parity against its whole mesh) proves the overlap.
#pragma once
#include "geom/tri_tree.h"
#include "core/contact_set.h"
#include "core/mesh.h"

#include <memory>
#include <string>
#include <vector>

namespace asmplan {

// What the containment test keeps of one part (computed once per part).
struct SolidProbe {
  bool closed = false;        // every edge of the mesh belongs to exactly two triangles (vertices welded by position)
  std::vector<Vec3> points;   // interior points more than 2 tol from the surface (empty when not closed)
  double volume = 0;          // mm^3 (divergence theorem)
};

// The probe of a part: its volume centroid and points below its largest triangles, each kept when it is
// inside the closed mesh and more than 2 tol from its surface. At most `max_points` points.
SolidProbe solid_probe(const Mesh& m, const TriTree& t, double tol, std::size_t max_points = 5);

// A point of `pa` (a probe of part a) more than tol inside the material of part b (closed, `pb`), found in
// probe order: `at` gets it, `depth` its distance to b's surface (a lower bound on the penetration). A part
// in a sealed void of b lies inside b's outer shell but not in its material: even parity, no overlap.
bool probe_in_material(const SolidProbe& pa, const SolidProbe& pb, const Mesh& mb, const TriTree& tb, double tol,
                       Vec3* at = nullptr, double* depth = nullptr);

// Parts that coincide: bounding boxes equal within 2 tol on every side and volumes within 2 % (a
// duplicate, or the same solid faceted twice): the warning "B coincides with A: a duplicate?".
bool coincident_solids(const Aabb& a, const Aabb& b, double volume_a, double volume_b, double tol);

// "B coincides with A: a duplicate?" for a coincident interference: the copy is the part whose name
// extends the other's ("block_2 (copy)", "screw_1_copy"), else b.
std::string coincident_warning(const Interference& x);

// The containment test of two parts in place, for a replay that checks pairs one by one (asmplan verify):
// trees and probes are built when a part is first asked about. Not thread-safe.
class OverlapCache {
 public:
  OverlapCache(const std::vector<Mesh>& meshes, double tol);
  ~OverlapCache();
  // Parts i and j overlap in place deeper than tol, by containment (probe_in_material either way); `at`
  // gets a point of the overlap. Pairs whose boxes overlap by no more than 2 tol are not tested.
  bool overlap(int i, int j, Vec3& at);

 private:
  struct Part;
  const Part& part(int k);
  const std::vector<Mesh>& meshes_;
  double tol_;
  std::vector<Aabb> boxes_;
  std::vector<std::unique_ptr<Part>> parts_;
};

}  // namespace asmplan
