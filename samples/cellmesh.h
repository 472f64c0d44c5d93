// Exact closed meshes for the sample products: a "ring-voxel" mesher. A part is a tensor grid of cells
// (grid lines xs, ys, zs in mm); every cell is split by concentric regular polygons centred on the cell
// (`rings`, inner to outer) into regions: region 0 inside rings[0], region k between rings[k-1] and
// rings[k], the last region between the outermost ring and the cell rectangle. A cell stores which
// regions are solid (bit k = region k). Only faces between solid and empty regions are emitted, with
// outward orientation, and every face of a region is triangulated the same way wherever it appears, so
// the mesh is closed and has no T-junctions (no non-manifold configurations are allowed: cells of one
// part that touch only along an edge are rejected). Boxes, blind and through holes, pegs, stepped screws
// and nuts are all such parts; two parts built with the same polygon at the same centre touch exactly.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace cellmesh {

struct P3 { double x, y, z; };
using Tri = std::array<P3, 3>;

struct Polygon {
  int n = 16;          // sides
  double r = 1;        // circumradius, mm
  double phase = 0;    // angle of vertex 0, radians
};

struct Part {
  std::string name;
  std::vector<double> xs, ys, zs;   // grid lines, increasing
  std::vector<Polygon> rings;       // concentric polygons of every cell, inner to outer
  std::vector<std::uint32_t> cells; // (nx*ny*nz) region bit masks, index (k*ny + j)*nx + i

  int nx() const { return int(xs.size()) - 1; }
  int ny() const { return int(ys.size()) - 1; }
  int nz() const { return int(zs.size()) - 1; }
  int regions() const { return int(rings.size()) + 1; }
  std::uint32_t full() const { return (1u << regions()) - 1; }
  std::uint32_t& at(int i, int j, int k) { return cells[(std::size_t(k) * ny() + j) * nx() + i]; }
  std::uint32_t get(int i, int j, int k) const {
    if (i < 0 || j < 0 || k < 0 || i >= nx() || j >= ny() || k >= nz()) return 0;
    return cells[(std::size_t(k) * ny() + j) * nx() + i];
  }
  void init(std::vector<double> x, std::vector<double> y, std::vector<double> z, std::vector<Polygon> r = {}) {
    xs = std::move(x); ys = std::move(y); zs = std::move(z); rings = std::move(r);
    cells.assign(std::size_t(nx()) * ny() * nz(), 0);
  }
  void fill(std::uint32_t mask) { for (auto& c : cells) c = mask; }
};

inline double area2(const P3& a, const P3& b, const P3& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// The vertices of ring `b` of cell (i, j) at height z, counter-clockwise; b == rings.size(): the cell
// rectangle (4 corners).
inline std::vector<P3> ring(const Part& p, int i, int j, std::size_t b, double z) {
  std::vector<P3> v;
  if (b == p.rings.size()) {
    v = {{p.xs[i], p.ys[j], z}, {p.xs[i + 1], p.ys[j], z}, {p.xs[i + 1], p.ys[j + 1], z}, {p.xs[i], p.ys[j + 1], z}};
    return v;
  }
  double cx = 0.5 * (p.xs[i] + p.xs[i + 1]), cy = 0.5 * (p.ys[j] + p.ys[j + 1]);
  const Polygon& g = p.rings[b];
  for (int k = 0; k < g.n; ++k) {
    double a = g.phase + 2 * M_PI * k / g.n;
    v.push_back({cx + g.r * std::cos(a), cy + g.r * std::sin(a), z});
  }
  return v;
}

// Triangles joining the ring `in` (inside) and the ring `ou` (outside), both at one height and star-shaped
// about (cx, cy), counter-clockwise seen from +Z; `ai` are in's angles about (cx, cy), increasing from
// in[0]'s (n + 1 of them, the last one turn on). The outer ring starts at its vertex nearest in angle to
// in[0]. A triangle that folds over (area not positive) throws `fold_message` (shared with loftmesh.h).
inline std::vector<Tri> zip(const std::vector<P3>& in, const std::vector<P3>& ou, const std::vector<double>& ai,
                            double cx, double cy, const char* fold_message) {
  std::vector<Tri> out;
  auto ang = [&](const P3& q) { return std::atan2(q.y - cy, q.x - cx); };
  auto sdiff = [](double d) { while (d > M_PI) d -= 2 * M_PI; while (d <= -M_PI) d += 2 * M_PI; return d; };
  const std::size_t n = in.size(), m = ou.size();
  const double a0 = ang(in[0]);
  std::size_t j0 = 0;
  double best = 1e9;
  for (std::size_t q = 0; q < m; ++q) {
    double d = std::fabs(sdiff(ang(ou[q]) - a0));
    if (d < best - 1e-12) { best = d; j0 = q; }
  }
  std::vector<double> bj(m + 1);
  bj[0] = a0 + sdiff(ang(ou[j0]) - a0);
  for (std::size_t k = 1; k <= m; ++k) bj[k] = bj[k - 1] + std::fmod(ang(ou[(j0 + k) % m]) - ang(ou[(j0 + k - 1) % m]) + 4 * M_PI, 2 * M_PI);
  // The next inner vertex joins the current outer vertex while it is nearer to it in angle than to the
  // next outer vertex; a folded choice falls back to the other triangle.
  std::size_t a = 0, b = 0;
  while (a < n || b < m) {
    const P3& pa = in[a % n];
    const P3& pb = ou[(j0 + b) % m];
    bool adv_in = b == m || (a < n && ai[a + 1] <= 0.5 * (bj[b] + bj[b + 1]));
    if (a < n && b < m) {
      bool in_ok = area2(pa, pb, in[(a + 1) % n]) > 0, out_ok = area2(pa, pb, ou[(j0 + b + 1) % m]) > 0;
      if (adv_in && !in_ok && out_ok) adv_in = false;
      else if (!adv_in && !out_ok && in_ok) adv_in = true;
    }
    if (adv_in) { out.push_back({pa, pb, in[(a + 1) % n]}); ++a; }
    else { out.push_back({pa, pb, ou[(j0 + b + 1) % m]}); ++b; }
  }
  for (const auto& t : out)
    if (!(area2(t[0], t[1], t[2]) > 1e-12)) throw std::runtime_error(fold_message);
  return out;
}

// Triangulation of region `reg` of cell (i, j) at height z, counter-clockwise seen from +Z.
inline std::vector<Tri> region_face(const Part& p, int i, int j, int reg, double z) {
  std::vector<Tri> out;
  if (reg == 0) {
    std::vector<P3> v = ring(p, i, j, 0, z);
    for (std::size_t k = 1; k + 1 < v.size(); ++k) out.push_back({v[0], v[k], v[k + 1]});
    return out;
  }
  // Zipper between the inner ring and the outer ring by angle about the cell centre: the inner ring's
  // angles unwrapped to increasing from in[0]'s.
  std::vector<P3> in = ring(p, i, j, reg - 1, z), ou = ring(p, i, j, reg, z);
  double cx = 0.5 * (p.xs[i] + p.xs[i + 1]), cy = 0.5 * (p.ys[j] + p.ys[j + 1]);
  auto ang = [&](const P3& q) { return std::atan2(q.y - cy, q.x - cx); };
  double a0 = ang(in[0]);
  auto unwrap = [&](double a) { while (a < a0) a += 2 * M_PI; while (a >= a0 + 2 * M_PI) a -= 2 * M_PI; return a; };
  std::size_t n = in.size();
  std::vector<double> ai(n + 1);
  for (std::size_t k = 0; k <= n; ++k) ai[k] = k == n ? a0 + 2 * M_PI : unwrap(ang(in[k]));
  return zip(in, ou, ai, cx, cy, "cellmesh: ring triangulation folds over (polygon too large for its cell?)");
}

inline void quad(std::vector<Tri>& out, P3 a, P3 b, P3 c, P3 d) {  // a b c d counter-clockwise seen from outside
  out.push_back({a, b, c});
  out.push_back({a, c, d});
}

inline std::vector<Tri> mesh(const Part& p) {
  std::vector<Tri> out;
  const int R = p.regions();
  const std::uint32_t outer = 1u << (R - 1);
  // Edge-only contacts between cells of one part make non-manifold edges: reject them.
  for (int k = 0; k < p.nz(); ++k)
    for (int j = 0; j < p.ny(); ++j)
      for (int i = 0; i < p.nx(); ++i) {
        auto o = [&](int a, int b, int c) { return (p.get(a, b, c) & outer) != 0; };
        bool s = o(i, j, k);
        if ((s && o(i + 1, j + 1, k) && !o(i + 1, j, k) && !o(i, j + 1, k)) ||
            (!s && !o(i + 1, j + 1, k) && o(i + 1, j, k) && o(i, j + 1, k)) ||
            (s && o(i + 1, j, k + 1) && !o(i + 1, j, k) && !o(i, j, k + 1)) ||
            (!s && !o(i + 1, j, k + 1) && o(i + 1, j, k) && o(i, j, k + 1)) ||
            (s && o(i, j + 1, k + 1) && !o(i, j + 1, k) && !o(i, j, k + 1)) ||
            (!s && !o(i, j + 1, k + 1) && o(i, j + 1, k) && o(i, j, k + 1)))
          throw std::runtime_error("cellmesh: part " + p.name + " has cells touching only along an edge");
      }
  for (int j = 0; j < p.ny(); ++j)
    for (int i = 0; i < p.nx(); ++i)
      for (int k = 0; k <= p.nz(); ++k) {
        // Horizontal faces at zs[k], between layer k-1 (below) and layer k (above).
        std::uint32_t below = p.get(i, j, k - 1), above = p.get(i, j, k);
        auto uniform = [&](std::uint32_t m) { return m == 0 || m == p.full(); };
        if (below != above && uniform(below) && uniform(above)) {
          // No ring vertex is used at this level: the whole rectangle is one face (2 triangles).
          auto v = ring(p, i, j, p.rings.size(), p.zs[k]);
          std::vector<cellmesh::Tri> f = {{v[0], v[1], v[2]}, {v[0], v[2], v[3]}};
          for (auto& t : f) {
            if (above) std::swap(t[1], t[2]);
            out.push_back(t);
          }
        } else
        for (int r = 0; r < R; ++r) {
          bool b = below >> r & 1, a = above >> r & 1;
          if (a == b) continue;
          auto f = region_face(p, i, j, r, p.zs[k]);
          for (auto& t : f) {
            if (a) std::swap(t[1], t[2]);  // solid above: the face looks down
            out.push_back(t);
          }
        }
        if (k == p.nz()) continue;
        std::uint32_t c = p.get(i, j, k);
        double z0 = p.zs[k], z1 = p.zs[k + 1];
        // Walls on the rings between regions of different solidity.
        for (std::size_t b = 0; b < p.rings.size(); ++b) {
          bool in = c >> b & 1, ou = c >> (b + 1) & 1;
          if (in == ou) continue;
          auto lo = ring(p, i, j, b, z0), hi = ring(p, i, j, b, z1);
          std::size_t n = lo.size();
          for (std::size_t q = 0; q < n; ++q) {
            std::size_t q1 = (q + 1) % n;
            if (in) quad(out, lo[q], lo[q1], hi[q1], hi[q]);  // solid inside: faces outward
            else quad(out, lo[q1], lo[q], hi[q], hi[q1]);
          }
        }
        // Cell sides, where the outer region differs from the neighbour's.
        bool s = c & outer;
        double x0 = p.xs[i], x1 = p.xs[i + 1], y0 = p.ys[j], y1 = p.ys[j + 1];
        if (s && !(p.get(i + 1, j, k) & outer)) quad(out, {x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1});
        if (s && !(p.get(i - 1, j, k) & outer)) quad(out, {x0, y1, z0}, {x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1});
        if (s && !(p.get(i, j + 1, k) & outer)) quad(out, {x1, y1, z0}, {x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1});
        if (s && !(p.get(i, j - 1, k) & outer)) quad(out, {x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1});
      }
  return out;
}

// Binary STL (float32, little-endian hosts), with the part name in the header.
inline void write_stl(const std::string& path, const std::vector<Tri>& tris, const std::string& name) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write " + path);
  char header[80] = {0};
  std::snprintf(header, sizeof header, "asmplan sample part %s", name.c_str());
  std::fwrite(header, 1, 80, f);
  std::uint32_t n = static_cast<std::uint32_t>(tris.size());
  std::fwrite(&n, 4, 1, f);
  for (const auto& t : tris) {
    double ux = t[1].x - t[0].x, uy = t[1].y - t[0].y, uz = t[1].z - t[0].z;
    double vx = t[2].x - t[0].x, vy = t[2].y - t[0].y, vz = t[2].z - t[0].z;
    double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    double len = std::sqrt(nx * nx + ny * ny + nz * nz);
    float rec[12] = {float(nx / len), float(ny / len), float(nz / len)};
    for (int v = 0; v < 3; ++v) {
      rec[3 + 3 * v] = float(t[v].x);
      rec[4 + 3 * v] = float(t[v].y);
      rec[5 + 3 * v] = float(t[v].z);
    }
    std::fwrite(rec, 4, 12, f);
    std::uint16_t attr = 0;
    std::fwrite(&attr, 2, 1, f);
  }
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path);
}

}  // namespace cellmesh
