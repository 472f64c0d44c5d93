// Rotational symmetry of a part from its closed mesh, as the DFA handling charts use it (Boothroyd-Dewhurst,
// "Product Design for Manufacture and Assembly", ch. 3): alpha about an axis perpendicular to the insertion
// axis, beta about the insertion axis; plus the charts' size and thickness. Plain mesh geometry, no stage data.
#pragma once
#include "core/mesh.h"
#include "geom/mesh_props.h"

#include <string>
#include <vector>

namespace asmplan {

// MassProperties and mass_properties: geom/mesh_props.h.

// A mesh prepared for rotation tests: area-weighted surface samples plus (a subsample of) its vertices, a
// grid of its triangles, and the tolerance `tol` within which a rotated sample must lie on the surface.
// Built once per part; the tests are then cheap (a rotation fails at its first sample off the surface).
struct SymmetryModel {
  Mesh mesh;
  MassProperties mass;
  Aabb box;                   // bounds of the mesh
  double radius = 0;          // largest distance of a vertex from the centroid
  double tol = 0;             // mm
  std::vector<Vec3> samples;
  // Uniform grid of triangles (CSR): cell (i,j,k) holds cell_tris[cell_start[c] .. cell_start[c+1]).
  Vec3 grid_min = Vec3::Zero();
  double cell = 1;
  int dims[3] = {1, 1, 1};
  std::vector<std::uint32_t> cell_start, cell_tris;
  std::vector<Vec3> axes;     // candidate symmetry axes: principal axes, plus face-normal axes (see .cpp)
};

struct SymmetrySettings {
  double rel_tol = 0.02;      // tolerance as a fraction of the part's radius (survives tessellation: a
                              // 16-gon's sagitta is 1.9 % of its radius)
  double abs_tol = 0;         // at least this (mm), e.g. the product's contact tolerance
  int samples = 3000;         // area-weighted surface samples
  int max_vertices = 2000;    // vertices added to the samples (they catch cut corners)
};

SymmetryModel symmetry_model(const Mesh& m, const SymmetrySettings& s = {});

// True when rotating the part by `deg` degrees about the axis through its centroid along `axis` maps every
// sample onto the surface within tol.
bool repeats_after(const SymmetryModel& sm, const Vec3& axis, double deg);

// The chart angle about `axis`: 0 when the part is a body of revolution about it (rotations of 17, 41 and
// 137 degrees all repeat it), else the smallest of 60, 72, 90, 120, 180 that repeats it, else 360.
double symmetry_angle(const SymmetryModel& sm, const Vec3& axis);

struct DfaSymmetry {
  double alpha = 360;         // degrees, about an axis perpendicular to insertion (the best such axis)
  double beta = 360;          // degrees, about the insertion axis
  Vec3 insertion_axis = Vec3::UnitZ();  // the part's axis used for beta (a candidate axis near the direction)
  Vec3 alpha_axis = Vec3::UnitX();
  double size = 0;            // mm: longest side of the smallest enclosing box (over the candidate frames)
  double thickness = 0;       // mm: its shortest side; for a body of revolution (or a polygon of 5 sides or
                              // more) longer than its diameter, the radius of the enclosing cylinder
  bool cylindrical = false;   // thickness is a radius
};

// alpha, beta, size and thickness of the part for insertion along `insertion` (any sign; unit or not).
DfaSymmetry dfa_symmetry(const SymmetryModel& sm, const Vec3& insertion);

}  // namespace asmplan
