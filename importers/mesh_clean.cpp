// Mesh normalisation (see mesh_clean.h): tolerance welding on a hash grid, degenerate and duplicate
// triangle removal, and the edge-incidence checks (closed, manifold, consistently oriented) plus the
// outward-orientation test by signed volume that the contact stage relies on.
#include "importers/mesh_clean.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace asmplan {
namespace {

// Open-addressing hash from a packed grid cell to the head of a chain of representative vertices.
struct CellTable {
  std::vector<std::uint64_t> keys;
  std::vector<std::uint32_t> heads;
  std::uint64_t mask = 0;
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);

  void reset(std::size_t n) {  // keeps the allocation between calls (no page faults per part)
    std::size_t cap = 16;
    while (cap < 2 * n + 16) cap <<= 1;
    keys.assign(cap, kEmpty);
    heads.resize(cap);
    mask = cap - 1;
  }
  static std::uint64_t mix(std::uint64_t k) {
    k ^= k >> 33; k *= 0xff51afd7ed558ccdULL; k ^= k >> 33; k *= 0xc4ceb9fe1a85ec53ULL; k ^= k >> 33;
    return k;
  }
  // Slot of `k`: either holding k or empty.
  std::size_t slot(std::uint64_t k) const {
    std::size_t s = mix(k) & mask;
    while (keys[s] != kEmpty && keys[s] != k) s = (s + 1) & mask;
    return s;
  }
};

using Triangles = std::vector<std::array<std::uint32_t, 3>>;

// Scratch buffers, per thread and reused from part to part (no new allocation per part).
struct Scratch {
  std::vector<std::uint32_t> remap, next, used;   // next: chain of representatives in the same cell
  std::vector<Vec3> reps;
  CellTable table;
  std::vector<std::uint64_t> e;
  std::vector<std::uint32_t> start, slot;
};

// The first representative within sqrt(tol2) of p in the chain of the table's slot `at`, or UINT32_MAX.
std::uint32_t find_in_chain(const Scratch& s, std::size_t at, const Vec3& p, double tol2) {
  for (std::uint32_t q = s.table.heads[at]; q != UINT32_MAX; q = s.next[q])
    if ((s.reps[q] - p).squaredNorm() <= tol2) return q;
  return UINT32_MAX;
}

// 1. Weld: representatives are kept in input order (s.reps; s.remap maps each vertex to its own); a
// vertex joins the first representative within weld_tol found in its own grid cell or, when it lies
// within weld_tol of a cell face, the neighbours.
void weld_vertices(const Mesh& m, double weld_tol, Scratch& s) {
  const std::size_t nv = m.vertices.size();
  CellTable& table = s.table;
  s.remap.resize(nv);
  s.reps.clear();
  if (!(weld_tol > 0 && nv > 0)) {
    s.reps.assign(m.vertices.begin(), m.vertices.end());
    for (std::size_t v = 0; v < nv; ++v) s.remap[v] = static_cast<std::uint32_t>(v);
    return;
  }
  Aabb b = bounds(m);
  double cell = 64 * weld_tol;  // large cells: few vertices near a cell face need the neighbours
  double extent = b.size().maxCoeff();
  if (extent / cell > 1e6) cell = extent / 1e6;  // keep cell indices within 21 bits
  const double inv = 1.0 / cell;
  auto pack = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    return (std::uint64_t(i + 1) << 42) | (std::uint64_t(j + 1) << 21) | std::uint64_t(k + 1);
  };
  table.reset(2 * nv);  // load factor at most 1/4: short linear probes
  s.next.clear();
  const double tol2 = weld_tol * weld_tol;
  for (std::size_t v = 0; v < nv; ++v) {
    const Vec3& p = m.vertices[v];
    double u[3] = {(p.x() - b.min.x()) * inv, (p.y() - b.min.y()) * inv, (p.z() - b.min.z()) * inv};
    std::int64_t c[3] = {std::int64_t(u[0]), std::int64_t(u[1]), std::int64_t(u[2])};
    // Own cell first (one probe, remembered for the insertion).
    const std::uint64_t own = pack(c[0], c[1], c[2]);
    const std::size_t own_slot = table.slot(own);
    std::uint32_t found = UINT32_MAX;
    if (table.keys[own_slot] != CellTable::kEmpty) found = find_in_chain(s, own_slot, p, tol2);
    if (found == UINT32_MAX) {
      // Neighbour cells only across the faces the point is within weld_tol of.
      int lo[3], hi[3];
      bool near = false;
      const double ft = weld_tol * inv;
      for (int a = 0; a < 3; ++a) {
        double f = u[a] - double(c[a]);
        lo[a] = (f < ft && c[a] > 0) ? -1 : 0;
        hi[a] = (1 - f < ft) ? 1 : 0;
        near = near || lo[a] || hi[a];
      }
      if (near)
        for (int di = lo[0]; di <= hi[0] && found == UINT32_MAX; ++di)
          for (int dj = lo[1]; dj <= hi[1] && found == UINT32_MAX; ++dj)
            for (int dk = lo[2]; dk <= hi[2] && found == UINT32_MAX; ++dk) {
              if (!di && !dj && !dk) continue;
              std::size_t at = table.slot(pack(c[0] + di, c[1] + dj, c[2] + dk));
              if (table.keys[at] == CellTable::kEmpty) continue;
              found = find_in_chain(s, at, p, tol2);
            }
    }
    if (found == UINT32_MAX) {
      found = static_cast<std::uint32_t>(s.reps.size());
      s.reps.push_back(p);
      if (table.keys[own_slot] == CellTable::kEmpty) {
        table.keys[own_slot] = own;
        s.next.push_back(UINT32_MAX);
      } else {
        s.next.push_back(table.heads[own_slot]);
      }
      table.heads[own_slot] = found;
    }
    s.remap[v] = found;
  }
}

// 2. Triangles on welded vertices; drop repeated indices and near-zero altitude (collinear) ones.
// In place: the kept triangles are compacted to the front of m.triangles, the used vertices to the
// front of m.vertices (no new allocation per part).
void drop_degenerate(Triangles& tris, const Scratch& s, double weld_tol, MeshReport& r) {
  const std::vector<std::uint32_t>& remap = s.remap;
  const std::vector<Vec3>& reps = s.reps;
  std::size_t kept = 0;
  for (std::size_t ti = 0; ti < tris.size(); ++ti) {
    const auto t0 = tris[ti];
    std::array<std::uint32_t, 3> t = {remap[t0[0]], remap[t0[1]], remap[t0[2]]};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) { ++r.degenerate_dropped; continue; }
    const Vec3 &a = reps[t[0]], &bq = reps[t[1]], &c = reps[t[2]];
    // Smallest altitude = twice the area / longest edge; compared squared (no square roots).
    double area2sq = (bq - a).cross(c - a).squaredNorm();
    double longest2 = std::max({(bq - a).squaredNorm(), (c - bq).squaredNorm(), (a - c).squaredNorm()});
    if (!(area2sq > weld_tol * weld_tol * longest2) || area2sq == 0) { ++r.degenerate_dropped; continue; }
    tris[kept++] = t;
  }
  tris.resize(kept);
}

// 3. Compact the vertex array to the vertices still used (stable order).
void compact_vertices(Mesh& m, Scratch& s) {
  s.used.assign(s.reps.size(), UINT32_MAX);
  auto& verts = m.vertices;
  verts.clear();  // reps holds the positions; capacity is kept
  for (auto& t : m.triangles)
    for (auto& i : t) {
      if (s.used[i] == UINT32_MAX) { s.used[i] = static_cast<std::uint32_t>(verts.size()); verts.push_back(s.reps[i]); }
      i = s.used[i];
    }
}

// 4. Edge incidence: each edge is counted with its direction. Edges are bucketed by their smaller vertex
// (a counting sort), then matched within each bucket: linear in the number of triangles.
void count_edges(const Triangles& tris, std::size_t nvert, Scratch& s, MeshReport& r) {
  std::vector<std::uint32_t>& start = s.start;
  std::vector<std::uint32_t>& slot = s.slot;
  std::vector<std::uint64_t>& e = s.e;
  r.boundary_edges = r.nonmanifold_edges = r.misoriented_edges = 0;
  start.assign(nvert + 1, 0);
  for (const auto& t : tris)
    for (int k = 0; k < 3; ++k) ++start[std::min(t[k], t[(k + 1) % 3]) + 1];
  for (std::size_t v = 0; v < nvert; ++v) start[v + 1] += start[v];
  slot.assign(start.begin(), start.end() - 1);
  e.resize(3 * tris.size());
  for (const auto& t : tris)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = t[k], bq = t[(k + 1) % 3];
      // (other vertex << 1) | direction, in the bucket of the smaller vertex.
      e[slot[std::min(a, bq)]++] = a < bq ? (std::uint64_t(bq) << 1) : (std::uint64_t(a) << 1) | 1;
    }
  for (std::size_t v = 0; v < nvert; ++v) {
    std::uint64_t* lo = e.data() + start[v];
    std::uint64_t* hi = e.data() + start[v + 1];
    // Insertion sort (buckets hold a handful of edges), shifting rather than swapping: pairwise swaps
    // compile to overlapping 16-byte loads and stores that stall on store forwarding.
    for (std::uint64_t* x = lo + 1; x < hi; ++x) {
      const std::uint64_t key = *x;
      std::uint64_t* y = x;
      for (; y > lo && *(y - 1) > key; --y) *y = *(y - 1);
      *y = key;
    }
    for (std::uint64_t* i = lo; i < hi;) {
      std::uint64_t* j = i;
      int fwd = 0, bwd = 0;
      while (j < hi && (*j >> 1) == (*i >> 1)) { (*j & 1 ? bwd : fwd)++; ++j; }
      int n = fwd + bwd;
      if (n == 1) ++r.boundary_edges;
      else if (n > 2) ++r.nonmanifold_edges;
      else if (fwd != 1) ++r.misoriented_edges;
      i = j;
    }
  }
}

// Duplicate triangles (the same vertex set twice) make their edges non-manifold: the later of each
// pair is dropped.
void drop_duplicates(Triangles& tris, MeshReport& r) {
  std::vector<std::pair<std::array<std::uint32_t, 3>, std::uint32_t>> keyed(tris.size());
  for (std::size_t t = 0; t < tris.size(); ++t) {
    auto k = tris[t];
    std::sort(k.begin(), k.end());
    keyed[t] = {k, static_cast<std::uint32_t>(t)};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<char> drop(tris.size(), 0);
  for (std::size_t k = 1; k < keyed.size(); ++k)
    if (keyed[k].first == keyed[k - 1].first) drop[std::max(keyed[k].second, keyed[k - 1].second)] = 1;
  std::size_t w = 0;
  for (std::size_t t = 0; t < tris.size(); ++t) {
    if (drop[t]) { ++r.duplicate_dropped; continue; }
    tris[w++] = tris[t];
  }
  tris.resize(w);
}

}  // namespace

MeshReport normalise_mesh(Mesh& m, double weld_tol) {
  MeshReport r;
  r.input_triangles = m.triangles.size();
  static thread_local Scratch scratch;
  weld_vertices(m, weld_tol, scratch);
  drop_degenerate(m.triangles, scratch, weld_tol, r);
  compact_vertices(m, scratch);
  // 4. Edge incidence; duplicate triangles, when there are non-manifold edges, are dropped and the
  // edges recounted.
  count_edges(m.triangles, m.vertices.size(), scratch, r);
  if (r.nonmanifold_edges > 0) {
    drop_duplicates(m.triangles, r);
    if (r.duplicate_dropped) count_edges(m.triangles, m.vertices.size(), scratch, r);
  }

  // 6. Outward orientation: a negative signed volume means the faces point inward; flip them all.
  r.volume = signed_volume(m);
  if (r.volume < 0) {
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
    r.flipped = true;
    r.volume = -r.volume;
  }
  r.box = bounds(m);
  return r;
}

std::vector<std::string> warnings_of(const MeshReport& r) {
  std::vector<std::string> w;
  if (r.boundary_edges) w.push_back("not closed: " + std::to_string(r.boundary_edges) + " boundary edges");
  if (r.nonmanifold_edges)
    w.push_back("non-manifold: " + std::to_string(r.nonmanifold_edges) + " edges shared by more than two triangles");
  if (r.misoriented_edges)
    w.push_back("inconsistent orientation: " + std::to_string(r.misoriented_edges) + " edges traversed twice in the same direction");
  if (r.flipped) w.push_back("inward orientation (negative volume): all triangles flipped");
  if (r.degenerate_dropped) w.push_back("degenerate triangles dropped: " + std::to_string(r.degenerate_dropped));
  if (r.duplicate_dropped) w.push_back("duplicate triangles dropped: " + std::to_string(r.duplicate_dropped));
  return w;
}

}  // namespace asmplan
