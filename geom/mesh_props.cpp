// Mass properties of closed meshes (paper, 8.3 and 8.4): one sum over the tetrahedra (ref, triangle) for
// the stability model, the fasteners' shape analysis and the DFA symmetry; principal axes by Eigen.
#include "geom/mesh_props.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace asmplan {

VolumeIntegrals volume_integrals(const Mesh& m, const Vec3& ref, TetraScaling scaling) {
  VolumeIntegrals out;
  for (const auto& t : m.triangles) {
    Vec3 a = m.vertices[t[0]] - ref, b = m.vertices[t[1]] - ref, c = m.vertices[t[2]] - ref;
    double det = a.dot(b.cross(c));
    Vec3 s = a + b + c;
    if (scaling == TetraScaling::by_volume) {
      double v = det / 6.0;   // the tetrahedron (ref, a, b, c)
      out.volume += v;
      out.first += v * s / 4.0;
      out.second += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    } else {
      out.volume += det / 6;
      out.first += det / 24 * s;
      out.second += det / 120 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    }
  }
  return out;
}

Vec3 vertex_mean(const Mesh& m) {
  Vec3 c = Vec3::Zero();
  for (const auto& v : m.vertices) c += v;
  if (!m.vertices.empty()) c /= static_cast<double>(m.vertices.size());
  return c;
}

PrincipalMoments principal_moments(const Mat3& cov) {
  PrincipalMoments p;
  p.inertia = cov.trace() * Mat3::Identity() - cov;
  Eigen::SelfAdjointEigenSolver<Mat3> es(p.inertia);
  p.moments = es.eigenvalues();
  p.axes = es.eigenvectors();
  return p;
}

MassProperties mass_properties(const Mesh& m) {
  MassProperties mp;
  VolumeIntegrals vi = volume_integrals(m);
  mp.volume = vi.volume;
  if (std::abs(mp.volume) < 1e-300) return mp;
  mp.centroid = vi.first / mp.volume;
  Mat3 cov = vi.second;
  cov -= mp.volume * mp.centroid * mp.centroid.transpose();
  PrincipalMoments p = principal_moments(cov);
  mp.inertia = p.inertia;
  mp.moments = p.moments;
  mp.axes = p.axes;
  return mp;
}

}  // namespace asmplan
