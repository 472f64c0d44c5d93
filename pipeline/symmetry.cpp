// Rotational symmetry for the DFA charts (see symmetry.h): candidate axes are the principal axes of inertia
// and, where two principal moments coincide, the dominant face-normal axes; a rotation is accepted when every
// area-weighted sample and vertex of the rotated mesh lies within tol of the original surface.
#include "pipeline/symmetry.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace asmplan {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Squared distance from p to triangle (a, b, c) (Ericson, Real-Time Collision Detection, 5.1.5).
double dist2_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  Vec3 ab = b - a, ac = c - a, ap = p - a;
  double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  Vec3 bp = p - b;
  double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).squaredNorm();
  Vec3 cp = p - c;
  double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).squaredNorm();
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).squaredNorm();
  double den = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * den) + ac * (vc * den))).squaredNorm();
}

double u01(std::mt19937& rng) { return (rng() + 0.5) / 4294967296.0; }   // mt19937 is fully specified

int cell_index(const SymmetryModel& sm, double x, int axis) {
  int i = static_cast<int>(std::floor((x - sm.grid_min[axis]) / sm.cell));
  return std::clamp(i, 0, sm.dims[axis] - 1);
}

void build_grid(SymmetryModel& sm) {
  Aabb b = bounds(sm.mesh);
  sm.grid_min = b.min - Vec3::Constant(sm.tol);
  Vec3 ext = b.size() + Vec3::Constant(2 * sm.tol);
  sm.cell = std::max(4 * sm.tol, ext.maxCoeff() / 64.0);
  for (int k = 0; k < 3; ++k) sm.dims[k] = std::max(1, static_cast<int>(std::ceil(ext[k] / sm.cell)));
  std::size_t cells = static_cast<std::size_t>(sm.dims[0]) * sm.dims[1] * sm.dims[2];
  std::vector<std::uint32_t> count(cells + 1, 0);
  auto each_cell = [&](std::size_t t, auto&& f) {
    Aabb tb;
    for (auto v : sm.mesh.triangles[t]) tb.extend(sm.mesh.vertices[v]);
    int lo[3], hi[3];
    for (int k = 0; k < 3; ++k) lo[k] = cell_index(sm, tb.min[k], k), hi[k] = cell_index(sm, tb.max[k], k);
    for (int i = lo[0]; i <= hi[0]; ++i)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int k = lo[2]; k <= hi[2]; ++k) f((static_cast<std::size_t>(i) * sm.dims[1] + j) * sm.dims[2] + k);
  };
  for (std::size_t t = 0; t < sm.mesh.triangles.size(); ++t) each_cell(t, [&](std::size_t c) { ++count[c + 1]; });
  for (std::size_t c = 0; c < cells; ++c) count[c + 1] += count[c];
  sm.cell_start = count;
  sm.cell_tris.assign(count[cells], 0);
  std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
  for (std::size_t t = 0; t < sm.mesh.triangles.size(); ++t)
    each_cell(t, [&](std::size_t c) { sm.cell_tris[fill[c]++] = static_cast<std::uint32_t>(t); });
}

bool on_surface(const SymmetryModel& sm, const Vec3& q) {
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    double a = q[k] - sm.tol, b = q[k] + sm.tol;
    if (b < sm.grid_min[k] || a > sm.grid_min[k] + sm.dims[k] * sm.cell) return false;
    lo[k] = cell_index(sm, a, k), hi[k] = cell_index(sm, b, k);
  }
  double t2 = sm.tol * sm.tol;
  for (int i = lo[0]; i <= hi[0]; ++i)
    for (int j = lo[1]; j <= hi[1]; ++j)
      for (int k = lo[2]; k <= hi[2]; ++k) {
        std::size_t c = (static_cast<std::size_t>(i) * sm.dims[1] + j) * sm.dims[2] + k;
        for (std::uint32_t e = sm.cell_start[c]; e < sm.cell_start[c + 1]; ++e) {
          const auto& f = sm.mesh.triangles[sm.cell_tris[e]];
          if (dist2_triangle(q, sm.mesh.vertices[f[0]], sm.mesh.vertices[f[1]], sm.mesh.vertices[f[2]]) <= t2) return true;
        }
      }
  return false;
}

void add_axis(std::vector<Vec3>& axes, Vec3 a) {
  if (!(a.norm() > 1e-12)) return;
  a.normalize();
  for (const auto& b : axes)
    if (std::abs(a.dot(b)) > std::cos(3.0 * kPi / 180.0)) return;
  axes.push_back(a);
}

// Principal axes, and when two principal moments agree within 2 % (their axes are then arbitrary in the
// degenerate plane: a cube, a cylinder, a hex prism) the six heaviest face-normal axes by area.
void candidate_axes(SymmetryModel& sm) {
  for (int k = 0; k < 3; ++k) add_axis(sm.axes, sm.mass.axes.col(k));
  const Vec3& m = sm.mass.moments;
  if (!(m[1] - m[0] < 0.02 * m[2] || m[2] - m[1] < 0.02 * m[2])) return;
  std::vector<std::pair<double, Vec3>> clusters;   // (area, area-weighted sum of sign-aligned normals)
  const double same = std::cos(3.0 * kPi / 180.0);
  for (std::size_t t = 0; t < sm.mesh.triangles.size(); ++t) {
    Vec3 n = face_normal(sm.mesh, t);
    double w = face_area(sm.mesh, t);
    if (n.isZero()) continue;
    bool found = false;
    for (auto& [area, sum] : clusters) {
      double d = n.dot(sum.normalized());
      if (std::abs(d) > same) {
        area += w;
        sum += (d < 0 ? -w : w) * n;
        found = true;
        break;
      }
    }
    if (!found && clusters.size() < 256) clusters.push_back({w, w * n});
  }
  std::stable_sort(clusters.begin(), clusters.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  for (std::size_t k = 0; k < clusters.size() && sm.axes.size() < 9; ++k) add_axis(sm.axes, clusters[k].second);
}

}  // namespace

SymmetryModel symmetry_model(const Mesh& m, const SymmetrySettings& s) {
  SymmetryModel sm;
  sm.mesh = m;
  sm.mass = mass_properties(m);
  sm.box = bounds(m);
  if (!(sm.mass.volume > 0)) {   // open or inverted mesh: the vertex mean stands in for the centroid
    Vec3 c = Vec3::Zero();
    for (const auto& v : m.vertices) c += v;
    if (!m.vertices.empty()) sm.mass.centroid = c / static_cast<double>(m.vertices.size());
  }
  for (const auto& v : m.vertices) sm.radius = std::max(sm.radius, (v - sm.mass.centroid).norm());
  sm.tol = std::max(s.abs_tol, s.rel_tol * sm.radius);
  if (m.triangles.empty() || !(sm.tol > 0)) return sm;

  std::mt19937 rng(12345);
  std::vector<double> cum(m.triangles.size());
  double area = 0;
  for (std::size_t t = 0; t < m.triangles.size(); ++t) cum[t] = area += face_area(m, t);
  for (int k = 0; k < s.samples && area > 0; ++k) {
    std::size_t t = std::lower_bound(cum.begin(), cum.end(), u01(rng) * area) - cum.begin();
    t = std::min(t, cum.size() - 1);
    double r1 = std::sqrt(u01(rng)), r2 = u01(rng);
    const auto& f = m.triangles[t];
    sm.samples.push_back((1 - r1) * m.vertices[f[0]] + r1 * (1 - r2) * m.vertices[f[1]] + r1 * r2 * m.vertices[f[2]]);
  }
  std::size_t stride = std::max<std::size_t>(1, (m.vertices.size() + s.max_vertices - 1) / std::max(1, s.max_vertices));
  for (std::size_t v = 0; v < m.vertices.size(); v += stride) sm.samples.push_back(m.vertices[v]);
  for (std::size_t k = sm.samples.size(); k > 1; --k) std::swap(sm.samples[k - 1], sm.samples[rng() % k]);
  build_grid(sm);
  candidate_axes(sm);
  return sm;
}

bool repeats_after(const SymmetryModel& sm, const Vec3& axis, double deg) {
  if (sm.samples.empty() || !(axis.norm() > 0)) return false;
  Mat3 r = Eigen::AngleAxisd(deg * kPi / 180.0, axis.normalized()).toRotationMatrix();
  const Vec3& c = sm.mass.centroid;
  for (const auto& s : sm.samples)
    if (!on_surface(sm, c + r * (s - c))) return false;
  return true;
}

double symmetry_angle(const SymmetryModel& sm, const Vec3& axis) {
  if (repeats_after(sm, axis, 17) && repeats_after(sm, axis, 41) && repeats_after(sm, axis, 137)) return 0;
  for (double a : {60.0, 72.0, 90.0, 120.0, 180.0})
    if (repeats_after(sm, axis, a)) return a;
  return 360;
}

DfaSymmetry dfa_symmetry(const SymmetryModel& sm, const Vec3& insertion) {
  DfaSymmetry out;
  Vec3 d = insertion.norm() > 0 ? Vec3(insertion.normalized()) : Vec3::UnitZ();
  const double near = std::cos(10.0 * kPi / 180.0), perp = std::sin(10.0 * kPi / 180.0);
  Vec3 ax = d;
  double best_dot = -1;
  for (const auto& a : sm.axes)
    if (std::abs(a.dot(d)) > best_dot) best_dot = std::abs(a.dot(d)), ax = a;
  if (best_dot < near) ax = d;
  out.insertion_axis = ax.dot(d) < 0 ? Vec3(-ax) : ax;
  out.beta = symmetry_angle(sm, out.insertion_axis);

  std::vector<Vec3> across;
  for (const auto& a : sm.axes)
    if (std::abs(a.dot(out.insertion_axis)) <= perp) add_axis(across, a);
  for (int k = 0; k < 3; ++k)   // principal axes projected on the plane across the insertion axis
    add_axis(across, sm.mass.axes.col(k) - sm.mass.axes.col(k).dot(out.insertion_axis) * out.insertion_axis);
  out.alpha = 360;
  out.alpha_axis = across.empty() ? Vec3::UnitX() : across.front();
  for (const auto& a : across) {
    if (std::abs(a.dot(out.insertion_axis)) > perp) continue;
    double ang = symmetry_angle(sm, a);
    if (ang < out.alpha) out.alpha = ang, out.alpha_axis = a;
    if (out.alpha == 0) break;
  }

  // Size and thickness: the smallest box over the principal frame and the insertion frame.
  const Vec3& c = sm.mass.centroid;
  Vec3 y = out.alpha_axis - out.alpha_axis.dot(out.insertion_axis) * out.insertion_axis;
  if (!(y.norm() > 1e-9)) y = out.insertion_axis.unitOrthogonal();
  y.normalize();
  Mat3 frames[2] = {sm.mass.axes, Mat3()};
  frames[1] << out.insertion_axis, y, out.insertion_axis.cross(y);
  double best = std::numeric_limits<double>::infinity();
  for (const auto& f : frames) {
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const auto& v : sm.mesh.vertices) {
      Vec3 p = f.transpose() * (v - c);
      lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    }
    Vec3 e = sm.mesh.vertices.empty() ? Vec3::Zero() : Vec3(hi - lo);
    if (e.prod() < best) best = e.prod(), out.size = e.maxCoeff(), out.thickness = e.minCoeff();
  }
  // "Cylindrical, or a regular polygonal section of five or more sides, diameter less than length": radius.
  Vec3 axis = out.beta <= 72 ? out.insertion_axis : out.alpha <= 72 ? out.alpha_axis : Vec3::Zero();
  if (!axis.isZero()) {
    double r = 0, lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& v : sm.mesh.vertices) {
      double t = (v - c).dot(axis);
      lo = std::min(lo, t), hi = std::max(hi, t);
      r = std::max(r, (v - c - t * axis).norm());
    }
    if (2 * r < hi - lo) out.thickness = r, out.cylindrical = true;
  }
  return out;
}

}  // namespace asmplan
