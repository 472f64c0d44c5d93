// Fastener shape analysis (paper, 8.4): the inertia tensor by the divergence theorem over the tetrahedra
// (origin, triangle), its principal axes, and the radial profile of the vertices about the symmetry axis.
#include "constraints/fastener_shape.h"

#include "core/io.h"
#include "geom/mesh_props.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>

namespace asmplan::constraints {
namespace {

double rel_diff(double a, double b) {
  double m = std::max(std::abs(a), std::abs(b));
  return m > 0 ? std::abs(a - b) / m : 0;
}

// Does the infinite line {p + s d} cross triangle (a, b, c)? (Möller-Trumbore without the ray bound.)
bool line_hits_triangle(const Vec3& p, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 e1 = b - a, e2 = c - a, h = d.cross(e2);
  double det = e1.dot(h);
  if (std::abs(det) < 1e-14 * e1.norm() * e2.norm()) return false;
  Vec3 s = p - a;
  double u = s.dot(h) / det;
  if (u < 0 || u > 1) return false;
  Vec3 q = s.cross(e1);
  double v = d.dot(q) / det;
  return v >= 0 && u + v <= 1;
}

// Largest / smallest width of the vertices across `axis`, over 24 directions (1: a circle); the smallest
// width into `min_width` when given.
double outline_roundness(const Mesh& m, const Vec3& axis, double* min_width = nullptr) {
  Vec3 u = axis.unitOrthogonal(), w = axis.cross(u);
  double wmin = std::numeric_limits<double>::infinity(), wmax = 0;
  for (int k = 0; k < 24; ++k) {
    double a = M_PI * k / 24;
    Vec3 e = std::cos(a) * u + std::sin(a) * w;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& v : m.vertices) {
      double x = v.dot(e);
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    wmin = std::min(wmin, hi - lo);
    wmax = std::max(wmax, hi - lo);
  }
  if (min_width) *min_width = wmin;
  return wmin > 0 ? wmax / wmin : std::numeric_limits<double>::infinity();
}

// A principal axis, unit: eigenvectors of a nearly isotropic tensor carry round-off, so components below
// 1e-6 are snapped to zero; a deterministic sign before a head decides it: the largest component positive.
Vec3 snapped_axis(Vec3 a) {
  a.normalize();
  for (int k = 0; k < 3; ++k)
    if (std::abs(a[k]) < 1e-6) a[k] = 0;
  a.normalize();
  Eigen::Index k;
  a.cwiseAbs().maxCoeff(&k);
  return a[k] < 0 ? Vec3(-a) : a;
}

// Not axisymmetric, flat, with a hole along its thinnest axis (a square or rectangular nut, a plate
// washer): a ring about that axis, gripped on its flats. Sets f.axis (snapped_axis) and returns true when the line through the centroid along that axis crosses no triangle.
bool flat_ring_axis(const Mesh& m, FastenerShape& f) {
  const Vec3 thin = f.inertia.axes.col(2).normalized();
  for (const auto& t : m.triangles)
    if (line_hits_triangle(f.center, thin, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]])) return false;
  f.axis = snapped_axis(thin);
  return true;
}

}  // namespace

PrincipalAxes principal_axes(const Mesh& m) {
  PrincipalAxes out;
  if (m.vertices.empty()) return out;
  const Vec3 ref = vertex_mean(m);
  VolumeIntegrals vi = volume_integrals(m, ref, TetraScaling::by_determinant);
  double vol = vi.volume;
  Vec3 first = vi.first;
  Mat3 second = vi.second;
  Mat3 cov;
  if (std::abs(vol) > 1e-12 * std::pow(bounds(m).diagonal(), 3)) {
    if (vol < 0) { vol = -vol; first = -first; second = -second; }   // inward-oriented mesh
    Vec3 c = first / vol;
    out.volume = vol;
    out.centroid = ref + c;
    cov = second - vol * c * c.transpose();
  } else {   // open or flat mesh: the vertex cloud
    cov = Mat3::Zero();
    for (const auto& v : m.vertices) cov += (v - ref) * (v - ref).transpose();
    out.centroid = ref;
  }
  PrincipalMoments p = principal_moments(cov);
  out.moments = p.moments;
  out.axes = p.axes;
  return out;
}

FastenerShape analyse_fastener_shape(const Mesh& m) {
  FastenerShape f;
  if (m.vertices.size() < 4 || m.triangles.empty() || !(bounds(m).diagonal() > 0)) return f;
  f.inertia = principal_axes(m);
  const Vec3& I = f.inertia.moments;
  f.center = f.inertia.centroid;
  // Rod-like: the two large moments agree, the axis is the small one; disc-like: the two small agree.
  bool rod = rel_diff(I[1], I[2]) <= 0.10 && I[0] < 0.9 * I[1];
  bool disc = rel_diff(I[0], I[1]) <= 0.10 && I[2] > 1.1 * I[1];
  f.axisymmetric = rod || disc;
  f.axis = snapped_axis(disc && !rod ? f.inertia.axes.col(2) : f.inertia.axes.col(0));
  f.valid = true;
  // Inertia alone calls a square bar axisymmetric: also require a round outline, the vertices' width
  // across the axis in 24 directions varying by at most 20 % (a hexagon: 15.5 %, a square: 41 %).
  if (f.axisymmetric) {
    f.roundness = outline_roundness(m, f.axis);
    if (f.roundness > 1.2) f.axisymmetric = false;
  }

  const bool flat_ring = !f.axisymmetric && flat_ring_axis(m, f);
  f.roundness = outline_roundness(m, f.axis, &f.across_flats);

  auto profile = [&](const Vec3& axis, double& tmin, double& tmax) {
    tmin = std::numeric_limits<double>::infinity();
    tmax = -tmin;
    for (const auto& v : m.vertices) {
      double t = (v - f.center).dot(axis);
      tmin = std::min(tmin, t);
      tmax = std::max(tmax, t);
    }
  };
  profile(f.axis, f.t_min, f.t_max);
  double L = f.length();
  double r_top = 0, r_bot = 0, r_min = std::numeric_limits<double>::infinity();
  for (const auto& v : m.vertices) {
    Vec3 d = v - f.center;
    double t = d.dot(f.axis);
    double r = (d - t * f.axis).norm();
    f.max_radius = std::max(f.max_radius, r);
    r_min = std::min(r_min, r);
    if (t >= f.t_max - 0.25 * L) r_top = std::max(r_top, r);
    if (t <= f.t_min + 0.25 * L) r_bot = std::max(r_bot, r);
  }
  // Ring: the axis line crosses no triangle.
  bool crosses = false;
  for (const auto& t : m.triangles)
    if (line_hits_triangle(f.center, f.axis, m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]])) {
      crosses = true;
      break;
    }
  f.ring = !crosses && r_min > 0.05 * f.max_radius;
  // Thinner than wide (not a tube) and a nut's proportions, at most 4 hole diameters across its flats
  // (ISO square nuts: 1.5 to 1.8 hole diameters; a plate with one hole is wider).
  if (flat_ring && f.ring && L < f.across_flats && f.across_flats <= 8 * r_min) f.head = "square";
  if (f.axisymmetric && !f.ring && (r_top > 1.15 * r_bot || r_bot > 1.15 * r_top)) {
    f.has_head = true;
    if (r_bot > r_top) {   // head at the -axis end: flip so that the axis points to the head
      f.axis = -f.axis;
      std::swap(f.t_min, f.t_max);
      f.t_min = -f.t_min;
      f.t_max = -f.t_max;
      std::swap(r_top, r_bot);
    }
    f.shank_radius = r_bot;
  } else {
    f.shank_radius = f.max_radius;
  }
  if (f.ring) f.inner_radius = r_min;
  f.size = f.ring ? 2 * f.inner_radius : 2 * f.shank_radius;
  f.slender = L >= 2.5 * 2 * f.shank_radius && f.head != "square";

  // Head type from the outline: side faces of the head (or of the ring) whose normals are perpendicular
  // to the axis; six normal directions make a hexagon.
  if (f.axisymmetric) {
    Vec3 u = f.axis.unitOrthogonal(), w = f.axis.cross(u);
    std::map<int, double> azimuth_area;   // 5-degree bins of the normal's azimuth, by area
    double total = 0;
    double t_head = f.has_head ? f.t_max - 0.25 * L : f.t_min;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      Vec3 n = face_normal(m, t);
      if (std::abs(n.dot(f.axis)) > 0.3) continue;
      Vec3 c = (m.vertices[m.triangles[t][0]] + m.vertices[m.triangles[t][1]] + m.vertices[m.triangles[t][2]]) / 3;
      Vec3 d = c - f.center;
      double tc = d.dot(f.axis);
      double rc = (d - tc * f.axis).norm();
      if (tc < t_head || rc < 0.9 * (f.has_head ? r_top : f.max_radius) * std::cos(M_PI / 6) - 1e-9) continue;
      if (n.dot(d - tc * f.axis) <= 0) continue;   // inner (hole) faces
      double a = face_area(m, t);
      double phi = std::atan2(n.dot(w), n.dot(u)) * 180 / M_PI;
      int bin = static_cast<int>(std::floor((phi + 180) / 5)) % 72;
      azimuth_area[bin] += a;
      total += a;
    }
    int directions = 0;
    for (auto& [bin, a] : azimuth_area)
      if (a > 0.03 * total) ++directions;
    bool hexagonal = directions >= 6 && directions <= 7 && total > 0;
    if (f.ring) f.head = hexagonal ? "hex" : (L <= 0.5 * f.max_radius ? "washer" : "hex");
    else if (f.has_head) f.head = hexagonal ? "hex" : "hex_socket";
    else f.head = "pin";
  }
  return f;
}

std::string FastenerShape::describe() const {
  if (!valid) return "degenerate mesh";
  std::string s;
  s += axisymmetric ? "axisymmetric" : "not axisymmetric";
  s += " (principal moments " + fmt("%.3g", inertia.moments[0]) + ", " + fmt("%.3g", inertia.moments[1]) + ", " +
       fmt("%.3g", inertia.moments[2]) + " mm^5)";
  if (slender) s += ", slender";
  s += ", length " + fmt("%.3g", length()) + " mm";
  if (ring) s += ", ring with a " + fmt("%.3g", 2 * inner_radius) + " mm hole";
  else s += ", shank diameter " + fmt("%.3g", 2 * shank_radius) + " mm";
  if (has_head) s += ", head " + fmt("%.3g", 2 * max_radius) + " mm wide";
  if (head == "square") s += ", " + fmt("%.3g", across_flats) + " mm across flats";
  if (!head.empty()) s += ", looks like head type " + head;
  return s;
}

}  // namespace asmplan::constraints
