// Shape of a candidate fastener (paper, 8.4): principal axes from the mesh's inertia tensor, whether it is
// axisymmetric or slender, which end is the head (the wider end), the shank or hole diameter (its nominal
// size) and an estimate of the head type. Pure geometry on one Mesh; no FCL.
#pragma once
#include "core/mesh.h"
#include <string>

namespace asmplan::constraints {

// Mass properties of a closed mesh of uniform density (open meshes: of its vertex cloud).
struct PrincipalAxes {
  double volume = 0;             // mm^3
  Vec3 centroid = Vec3::Zero();
  Vec3 moments = Vec3::Zero();   // principal moments of inertia per unit density, ascending, mm^5
  Mat3 axes = Mat3::Identity();  // column k is the unit axis of moments[k]
};
PrincipalAxes principal_axes(const Mesh& m);

struct FastenerShape {
  bool valid = false;            // the mesh has at least 4 vertices and a non-degenerate extent
  bool axisymmetric = false;     // two principal moments agree within 10 %, the third differs, and the
                                 // outline across the axis is round (roundness <= 1.2)
  bool slender = false;          // length >= 2.5 x the shank diameter along the symmetry (or longest) axis
  bool ring = false;             // the axis passes through a hole (nut, washer); a flat part that is not
                                 // axisymmetric (a square nut) is a ring about its thinnest axis
  bool has_head = false;         // one end is more than 15 % wider than the other
  Vec3 axis = Vec3::UnitZ();     // unit; with a head it points from the tip to the head
  Vec3 center = Vec3::Zero();    // the centroid, on the axis
  double t_min = 0, t_max = 0;   // extent of the vertices along `axis` from `center`
  double max_radius = 0;         // largest distance of a vertex from the axis
  double shank_radius = 0;       // radius of the narrower end (headed) or max_radius
  double inner_radius = 0;       // ring: radius of the hole
  double size = 0;               // nominal size, mm: shank diameter; ring: hole diameter
  double across_flats = 0;       // smallest width of the outline across the axis (a nut's wrench size)
  std::string head;              // estimated head type (see known_head_types): "hex" for a hexagonal
                                 // outline, "hex_socket" for a round head, "washer" for a thin round
                                 // ring, "pin" for a headless rod, "square" for a flat-sided ring that is
                                 // not axisymmetric (a square nut: a wrench on its flats); "" otherwise
  double roundness = 0;          // largest / smallest width across the axis (1: a circle)
  PrincipalAxes inertia;

  double length() const { return t_max - t_min; }
  // One line for FastenerUse::why, e.g. "axisymmetric, slender (length 14, shank 4 mm), head at one end".
  std::string describe() const;
};
FastenerShape analyse_fastener_shape(const Mesh& m);

}  // namespace asmplan::constraints
