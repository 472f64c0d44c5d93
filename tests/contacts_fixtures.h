// Scenes shared by the tests of the geometry kernel, the path queries and the contacts stage (paper, 4.3
// and 5): boxes, tessellated cylinders and tubes, the assembly of meshes, the contacts stage on them.
#pragma once
#include "contacts/contacts.h"
#include "core/assembly.h"
#include "core/mesh.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace asmplan::test {

// Axis-aligned box [lo, hi], 12 outward triangles.
inline Mesh box(Vec3 lo, Vec3 hi) {
  Mesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

inline Mesh transformed(Mesh m, const Rigid& tf) {
  for (auto& v : m.vertices) v = tf * v;
  return m;
}

// Closed prism over a regular n-gon of circumradius r (vertices at angles phase + 2 pi k / n), z in [z0, z1].
inline Mesh cylinder(double r, int n, double z0, double z1, double phase = 0) {
  Mesh m;
  for (int k = 0; k < n; ++k) {
    double a = phase + 2 * M_PI * k / n;
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z0);
    m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z1);
  }
  std::uint32_t c0 = 2 * n, c1 = 2 * n + 1;
  m.vertices.emplace_back(0, 0, z0);
  m.vertices.emplace_back(0, 0, z1);
  for (int k = 0; k < n; ++k) {
    std::uint32_t a0 = 2 * k, a1 = 2 * k + 1, b0 = 2 * ((k + 1) % n), b1 = b0 + 1;
    m.triangles.push_back({a0, b0, b1});
    m.triangles.push_back({a0, b1, a1});
    m.triangles.push_back({c0, b0, a0});
    m.triangles.push_back({c1, a1, b1});
  }
  return m;
}

// Closed tube: inner n-gon of circumradius ri, outer of ro, z in [z0, z1].
inline Mesh tube(double ri, double ro, int n, double z0, double z1, double phase = 0) {
  Mesh m;
  for (int k = 0; k < n; ++k) {
    double a = phase + 2 * M_PI * k / n, c = std::cos(a), s = std::sin(a);
    m.vertices.emplace_back(ri * c, ri * s, z0);  // 4k
    m.vertices.emplace_back(ri * c, ri * s, z1);  // 4k+1
    m.vertices.emplace_back(ro * c, ro * s, z0);  // 4k+2
    m.vertices.emplace_back(ro * c, ro * s, z1);  // 4k+3
  }
  for (int k = 0; k < n; ++k) {
    std::uint32_t i0 = 4 * k, i1 = i0 + 1, o0 = i0 + 2, o1 = i0 + 3;
    std::uint32_t j0 = 4 * ((k + 1) % n), j1 = j0 + 1, p0 = j0 + 2, p1 = j0 + 3;
    m.triangles.push_back({o0, p0, p1});  // outer wall, normal outward
    m.triangles.push_back({o0, p1, o1});
    m.triangles.push_back({i0, i1, j1});  // inner wall, normal towards the axis
    m.triangles.push_back({i0, j1, j0});
    m.triangles.push_back({i0, j0, p0});  // bottom, normal -z
    m.triangles.push_back({i0, p0, o0});
    m.triangles.push_back({i1, o1, p1});  // top, normal +z
    m.triangles.push_back({i1, p1, j1});
  }
  return m;
}

inline Assembly assembly_of(const std::vector<Mesh>& meshes, double tol) {
  Assembly a;
  a.name = "test";
  a.tolerance = tol;
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    Part p;
    p.id = static_cast<int>(k);
    p.name = "p" + std::to_string(k);
    p.triangles = meshes[k].triangles.size();
    p.vertices = meshes[k].vertices.size();
    p.box = bounds(meshes[k]);
    p.volume = signed_volume(meshes[k]);
    a.parts.push_back(p);
  }
  return a;
}

inline ContactSet run(const std::vector<Mesh>& meshes, double tol, int threads = 2) {
  ContactSettings s;
  s.tolerance = tol;
  s.threads = threads;
  return find_contacts(assembly_of(meshes, tol), meshes, s);
}

inline const ContactPair* find_pair(const ContactSet& c, int a, int b) {
  for (const auto& p : c.pairs)
    if (p.a == a && p.b == b) return &p;
  return nullptr;
}

inline bool has_point(const Patch& p, const Vec3& q, double eps = 1e-9) {
  for (const auto& v : p.points)
    if ((v - q).norm() < eps) return true;
  return false;
}

constexpr double kTol = 1e-3;

// A hollow box [0, 50]^3 around the void [10, 40]^3, as six wall slabs (parts 0..5).
inline std::vector<Mesh> closed_box() {
  return {box({0, 0, 0}, {50, 50, 10}),  box({0, 0, 40}, {50, 50, 50}), box({0, 0, 10}, {10, 50, 40}),
          box({40, 0, 10}, {50, 50, 40}), box({10, 0, 10}, {40, 10, 40}), box({10, 40, 10}, {40, 50, 40})};
}

// One part of two shells: `outer` and `inner` turned inside out (a void), vertices of both.
inline Mesh with_void(const Mesh& outer, const Mesh& inner) {
  Mesh m = outer;
  auto base = static_cast<std::uint32_t>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), inner.vertices.begin(), inner.vertices.end());
  for (auto t : inner.triangles) m.triangles.push_back({t[0] + base, t[2] + base, t[1] + base});
  return m;
}

}  // namespace asmplan::test
