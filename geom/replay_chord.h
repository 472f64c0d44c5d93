// The replay's chord-error allowance (issue 21; paper, 4.3: contacts within the tolerance): a facet of a
// tessellated curved surface lies off the surface it approximates by its sagitta, on one known side.
//
// The same chord error as the contacts stage (docs/blocking-rule.md, section 2): across an edge shared with a
// neighbour at dihedral angle phi (0 < phi <= 30 degrees: a facet boundary of a curved surface, not a crease),
// a facet of width h (its height over that edge) deviates from its arc by the sagitta (h / 2) tan(phi / 4).
// The side, read from the geometry and not from which way the faces point: the neighbours bend towards the
// centre of curvature; the arc bulges the other way. So material on the centre side of a facet that pokes
// through the facet's plane by less than its chord error need not reach the true surface (a pin line to line
// in a faceted hole); material on the other side gets no allowance (a convex facet is inside its surface).
#pragma once
#include "core/mesh.h"

#include <cstdint>
#include <vector>

namespace asmplan {

// Also at a crease (phi > 30 degrees) between a flat facet and a curved one: the true boundary of the flat face
// is where the curved facet's true surface meets it; when that surface lies towards the flat facet's inside
// (the flat rim of a faceted hole), the flat facet reaches past its true boundary by up to the curved facet's
// chord error (times the cosine between the shift and the flat facet's plane: less at a slanted crease).
struct FacetAllowance {
  float error = 0;              // the facet's chord error (mm); 0 for flat faces, creases, saddles, open edges
  signed char side = 0;         // +1: the centre of curvature is along (p1 - p0) x (p2 - p0); -1 against; 0 none
  float rim[3] = {0, 0, 0};     // edge k (p_k to p_k+1): the true boundary may lie this far inside (mm)
};

struct ChordErrors {
  std::vector<FacetAllowance> facet;   // per triangle
  bool any = false;                    // some facet has an allowance
};

// Edges are shared by position (vertices welded at 1e-7 of the part's size), so faces tessellated apart
// still meet; a triangle whose curved edges bend to different sides (a saddle) or with no curved edge gets
// no chord error. The width h of an edge's sagitta is the narrower of its two triangles' (a wide flat face
// beside a small fillet, or two faces meeting at a shallow draft, are no tessellation of one arc), and every
// allowance is at most `cap` (mm): the replay passes 3 tol, so that a tessellation far coarser than the
// tolerance (or a shallow crease taken for one) lends nothing beyond it.
ChordErrors chord_errors_with_sides(const Mesh& m, double cap = 1e300);

// Vertex ids welded by position: equal rounded positions (1e-7 of the part's size) share an id, numbered
// 0, 1, ... in the order of the rounded positions.
std::vector<std::uint32_t> welded_ids(const Mesh& m);

}  // namespace asmplan
