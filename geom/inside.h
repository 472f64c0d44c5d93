// Point in a closed mesh by ray parity, and the closedness check it presumes (paper, 4.3 and 5: overlap by
// containment, sealed cavities, the fasteners' exit ends): the one ray-triangle crossing test of asmplan.
#pragma once
#include "core/mesh.h"
#include "geom/tri_tree.h"

namespace asmplan {

// True when point p is inside the closed mesh m (odd number of crossings of a ray in a fixed, generic
// direction), the triangles found through m's tree t. Meaningful for closed meshes only.
bool point_inside(const Mesh& m, const TriTree& t, const Vec3& p);

// The same parity along the unit direction `dir` (chosen by the caller to miss edges and vertices), every
// triangle of m tested: for a few points of a mesh that has no tree.
bool point_inside(const Mesh& m, const Vec3& p, const Vec3& dir);

// Every edge of m in exactly two triangles, by vertex index (the importer welds), else by exact position.
bool closed_mesh(const Mesh& m);

// Closed, every edge's two triangles agreeing on their orientation, and a positive volume: the mesh bounds a
// solid and its normals point out of it. Only on such meshes may a test rely on which side of a face is
// outside (entry and exit faces, inward offsets, containment); on any other (open, non-manifold, inverted) it
// falls back to one that does not (docs/blocking-rule.md).
bool closed_and_outward(const Mesh& m);

}  // namespace asmplan
