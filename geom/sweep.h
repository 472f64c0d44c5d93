// The extended translational check (paper, 3 and "infinitesimal is necessary, not sufficient"): does part
// A, translated alone along the unit direction d to infinity, pass deeper than `tol` into part B? Computed
// exactly by projecting both meshes onto the plane orthogonal to d (no sampling, so no tunnelling).
//
// Criterion. Along a line parallel to d, A occupies intervals [a1, a2] and B intervals [b1, b2]; A moving
// forward runs into B on that line iff an exit point a2 of A has B's material ahead of it: an entry point
// b1 of B ahead of a2, or a2 inside B (an exit point b2 of B ahead of it). With the tolerance: for a pair
// of triangles, an exit face of A (outward normal along +d) and a face of B, whose projections overlap in
// the polygon P, the depth difference g = w_B - w_A is linear over P; the pair counts where, on a
// sub-polygon of P wider than tol, g >= -tol for an entry face of B (ahead, touching, or crossed by at
// most tol) or g > tol for an exit face of B (A's front inside B by more than tol). That ignores:
//   - sliding faces parallel to d (their projections have no width),
//   - tessellation slivers narrower than tol,
//   - material of A that already overlaps B at rest and that the motion takes out of B (entry faces of A
//     never count): a faceted pin line to line in a faceted hole crosses it by the hole's chord error
//     (0.024 mm for a 9.5 mm hole of 44 facets) and still leaves along its axis, whatever tol
//     (docs/blocking-rule.md); a dowel sealed inside a block hits it both ways.
// Entry and exit faces mean something only on a closed, outward mesh (geom/inside.h closed_and_outward); on any
// other mesh (open, non-manifold, inverted) every face of the mover is a front face and every face of the
// obstacle an entry face: a surface blocks whatever crosses it, from either side (docs/blocking-rule.md).
#pragma once
#include "core/geometry.h"
#include "core/mesh.h"
#include <chrono>
#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <utility>
#include <vector>

namespace asmplan {

struct SweepHit {
  bool hit = false;
  double distance = 0;           // when hit: travel (mm) before A is deeper than tol into B (lower bound)
  Vec3 at = Vec3::Zero();        // when hit: a point of B's surface that A runs into
};

// One pair, no caching. `d` need not be unit (it is normalised); tol > 0. When `detail` is false the
// scan stops at the first hit and `distance`/`at` describe that hit; when true, `distance` is the smallest
// over all hitting triangle pairs and `at` belongs to it.
SweepHit sweep_translation(const Mesh& mover, const Mesh& obstacle, const Vec3& d, double tol,
                           bool detail = false);

// Cheap necessary condition for a hit: A's box swept along unit d meets B's box (with the tol margins).
bool swept_boxes_overlap(const Aabb& a, const Aabb& b, const Vec3& d, double tol);

// The extended DBG along directions, over all parts of a product: bounding boxes prune pairs. Each part's
// projection along a direction is computed once and cached per (part, direction), least recently used
// first out when the cache passes `cache_bytes` (about 170 bytes per projected triangle: the default 256 MB
// holds some 1.5M triangles, e.g. every part of a 274k-triangle product along 5 directions). Not thread-safe.
class SweepIndex {
 public:
  static constexpr std::size_t kDefaultCacheBytes = std::size_t(256) << 20;
  // Keeps a reference to `meshes`: they must outlive the index.
  SweepIndex(const std::vector<Mesh>& meshes, double tol, std::size_t cache_bytes = kDefaultCacheBytes);

  // Parts j != i that part i hits when translated alone along d to infinity, ascending. Past the deadline
  // (set_deadline) the scan stops between pairs and the answer is incomplete: see timed_out().
  std::vector<int> hits(int i, const Vec3& d);
  // hits(i, d) for each query (i, d), the same answers, computed on up to `threads` threads: the missing
  // projections first, then the pairs; every projection it makes is cached as hits() would. No deadline.
  std::vector<std::vector<int>> hits_many(const std::vector<std::pair<int, Vec3>>& queries, int threads);
  // No pair is swept by hits() after `t` (default: no deadline).
  void set_deadline(std::chrono::steady_clock::time_point t) { deadline_ = t; }
  bool timed_out() const { return timed_out_; }
  // One pair, with detail (the distance and the point where i first runs into j).
  SweepHit hit(int i, int j, const Vec3& d);
  // The extended DBG along d: arcs (i, j) meaning "i alone along d hits j", sorted.
  std::vector<std::pair<int, int>> extended_dbg(const Vec3& d);

  long pair_sweeps() const { return pair_sweeps_; }      // exact triangle-level pair tests performed
  long triangle_tests() const { return triangle_tests_; }
  long projections() const { return projections_; }      // part projections computed (cache misses)
  std::size_t cached_bytes() const { return cached_bytes_; }
  double tolerance() const { return tol_; }
  const Aabb& box(int i) const { return boxes_[i]; }
  int size() const { return static_cast<int>(meshes_.size()); }

  struct Projected;   // a mesh projected onto the plane orthogonal to one direction (sweep.cpp)

 private:
  std::shared_ptr<const Projected> projected(int i, const Vec3& d);
  bool may_hit(int i, int j, const Vec3& d) const;      // swept bounding boxes overlap

  const std::vector<Mesh>& meshes_;
  double tol_;
  std::vector<Aabb> boxes_;
  std::vector<char> oriented_;   // per part: closed_and_outward (geom/inside.h), the sides of its faces mean something
  // Cache: (direction key, part) -> projection, with its place in the LRU list (front: most recent).
  using CacheKey = std::pair<std::array<long long, 3>, int>;
  struct CacheEntry {
    std::shared_ptr<Projected> p;
    std::size_t bytes = 0;
    std::list<CacheKey>::iterator pos;
  };
  std::map<CacheKey, CacheEntry> cache_;
  std::list<CacheKey> lru_;
  std::size_t cache_budget_;
  std::size_t cached_bytes_ = 0;
  std::chrono::steady_clock::time_point deadline_ = std::chrono::steady_clock::time_point::max();
  bool timed_out_ = false;
  long pair_sweeps_ = 0;
  long triangle_tests_ = 0;
  long projections_ = 0;
};

}  // namespace asmplan
