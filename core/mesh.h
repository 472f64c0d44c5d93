// Triangle mesh of one part, already placed in the product frame U (paper, 3), millimetres.
// Layout: `vertices[k]` is a point; `triangles[t]` holds three indices into `vertices`, counter-clockwise
// seen from outside (outward normal by the right-hand rule).
#pragma once
#include "core/geometry.h"
#include <cstdint>
#include <vector>

namespace asmplan {

struct Mesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

Aabb bounds(const Mesh& m);
// Signed volume by the divergence theorem; positive for a closed, outward-oriented mesh.
double signed_volume(const Mesh& m);
// Unit normal of triangle t (zero vector for a degenerate triangle) and its area.
Vec3 face_normal(const Mesh& m, std::size_t t);
double face_area(const Mesh& m, std::size_t t);
double surface_area(const Mesh& m);

}  // namespace asmplan
