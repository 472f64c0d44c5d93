// Mass properties of closed meshes (paper, 8.3 and 8.4; the DFA charts): the volume integrals over the
// signed tetrahedra (ref, triangle) by the divergence theorem, principal axes, and the vertex mean.
#pragma once
#include "core/mesh.h"

namespace asmplan {

// How each tetrahedron's share is scaled, from its determinant det = a . (b x c) (a, b, c relative to ref):
// by_volume multiplies by v = det / 6 first (v s / 4, v / 20 M), by_determinant divides det directly
// (det / 24 s, det / 120 M). The same integrals rounded differently: each caller keeps the rounding its
// numbers were made with.
enum class TetraScaling { by_volume, by_determinant };

// The integrals of 1, x and x x^T over the solid bounded by a closed, outward-oriented mesh, x relative
// to `ref`: the sums over its triangles' tetrahedra (ref, a, b, c) in triangle order. Signed (an inward-
// oriented mesh gives a negative volume); no threshold: each caller decides what a degenerate mesh means.
struct VolumeIntegrals {
  double volume = 0;            // mm^3
  Vec3 first = Vec3::Zero();    // integral of x - ref
  Mat3 second = Mat3::Zero();   // integral of (x - ref)(x - ref)^T
};
VolumeIntegrals volume_integrals(const Mesh& m, const Vec3& ref = Vec3::Zero(),
                                 TetraScaling scaling = TetraScaling::by_volume);

// The mean of the mesh's vertices (zero when it has none).
Vec3 vertex_mean(const Mesh& m);

// The inertia tensor trace(C) I - C of a second-moment (covariance) matrix C about the centroid, and its
// principal moments (ascending) with the matching unit axes as columns.
struct PrincipalMoments {
  Mat3 inertia = Mat3::Zero();
  Vec3 moments = Vec3::Zero();
  Mat3 axes = Mat3::Identity();
};
PrincipalMoments principal_moments(const Mat3& cov);

// Mass properties of a closed, outward-oriented mesh (divergence theorem over tetrahedra from the origin).
// `moments` ascending; `axes` holds the matching unit principal axes as columns. A mesh of no volume
// (|volume| < 1e-300) keeps its signed volume and the defaults.
struct MassProperties {
  double volume = 0;          // mm^3
  Vec3 centroid = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();// about the centroid, unit density
  Vec3 moments = Vec3::Zero();
  Mat3 axes = Mat3::Identity();
};
MassProperties mass_properties(const Mesh& m);

}  // namespace asmplan
