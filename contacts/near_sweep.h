// The weak rule's geometric confirmation (docs/blocking-rule.md; paper, 4.3 and 6.2): does part A, starting
// to translate along d, really run into part B? A short exact sweep: A moved along d by `reach` (a few
// tolerances) penetrates B deeper than `tol`, measured along d over a region wider than `tol` (the
// criterion of the extended sweep, contacts/sweep.h, restricted to a short travel).
//
// Criterion. For a triangle s of A facing forward (n_s . d > 0, an exit face) and a triangle t of B facing
// back (n_t . d < 0, an entry face) whose projections along d overlap in the polygon P, the travel g(x)
// from a point x of s to t's plane along d is linear over P. A moved by `reach` is deeper than tol into B
// where g < reach - tol; points with g < -tol were already deeper than tol at rest (an interference, not
// a contact) and do not count. The pair confirms the block when {x in P : -tol <= g(x) <= reach - tol}
// is wider than tol. That ignores faces parallel to d (sliding), tessellation slivers, and the edge and
// point contacts of chamfers and fillets that A moves away from.
#pragma once
#include "contacts/tri_tree.h"
#include "core/geometry.h"
#include "core/mesh.h"

#include <array>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

namespace asmplan {

// Default travel of the short sweep, in tolerances.
constexpr double kNearReachTol = 8.0;

// One pair, no caching: does A (mesh a, tree ta), moved along d by `reach`, penetrate B deeper than tol
// (see above)? `d` need not be unit; tol > 0, reach > tol. Throws std::invalid_argument otherwise.
bool near_blocked(const Mesh& a, const TriTree& ta, const Mesh& b, const TriTree& tb, const Vec3& d, double tol,
                  double reach);

// The confirmation over a product's parts, cached per (pair, direction): near_blocked(i, j, d) is the
// same question as near_blocked(j, i, -d) and is answered once. Triangle trees are built when a part is
// first asked about. Not thread-safe.
class NearSweep {
 public:
  // Keeps a reference to `meshes`: they must outlive it. reach <= 0: kNearReachTol * tol.
  NearSweep(const std::vector<Mesh>& meshes, double tol, double reach = 0);
  // Is part i, starting to move along d, blocked by part j?
  bool blocked(int i, int j, const Vec3& d);
  long pair_tests() const { return pair_tests_; }   // uncached pair tests performed
  double reach() const { return reach_; }

 private:
  const TriTree& tree(int i);
  const std::vector<Mesh>& meshes_;
  double tol_, reach_;
  std::vector<std::unique_ptr<TriTree>> trees_;
  std::map<std::tuple<int, int, long long, long long, long long>, bool> cache_;
  long pair_tests_ = 0;
};

}  // namespace asmplan
