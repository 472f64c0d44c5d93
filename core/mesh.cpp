// Elementary measures of a triangle mesh in U (see mesh.h).
#include "core/mesh.h"

namespace asmplan {

Aabb bounds(const Mesh& m) {
  Aabb b;
  for (const auto& v : m.vertices) b.extend(v);
  return b;
}

double signed_volume(const Mesh& m) {
  double v = 0;
  for (const auto& t : m.triangles)
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]]));
  return v / 6.0;
}

Vec3 face_normal(const Mesh& m, std::size_t t) {
  const auto& f = m.triangles[t];
  Vec3 n = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]);
  double len = n.norm();
  return len > 0 ? Vec3(n / len) : Vec3::Zero();
}

double face_area(const Mesh& m, std::size_t t) {
  const auto& f = m.triangles[t];
  return 0.5 * (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).norm();
}

double surface_area(const Mesh& m) {
  double a = 0;
  for (std::size_t t = 0; t < m.triangles.size(); ++t) a += face_area(m, t);
  return a;
}

}  // namespace asmplan
