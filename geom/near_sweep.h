// The weak rule's geometric confirmation (docs/blocking-rule.md; paper, 4.3 and 6.2): does part A, starting
// to translate along d, really run into part B? A short exact sweep: A moved along d by `reach` (a few
// tolerances) penetrates B deeper than `tol`, measured along d over a region wider than `tol` (the
// criterion of the extended sweep, geom/sweep.h, restricted to a short travel).
//
// Criterion. For a triangle s of A facing forward (n_s . d > 0, an exit face) and a triangle t of B facing
// back (n_t . d < 0, an entry face) whose projections along d overlap in the polygon P, the travel g(x)
// from a point x of s to t's plane along d is linear over P. A moved by `reach` is deeper than tol into B
// where g < reach - tol; points with g < -tol were already deeper than tol at rest (an interference, not
// a contact) and do not count. The pair confirms the block when {x in P : -tol <= g(x) <= reach - tol}
// is wider than tol. That ignores faces parallel to d (sliding), tessellation slivers, and the edge and
// point contacts of chamfers and fillets that A moves away from.
#pragma once
#include "geom/tri_tree.h"
#include "core/claims.h"
#include "core/contact_set.h"
#include "core/geometry.h"
#include "core/mesh.h"

#include <array>
#include <atomic>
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

// The confirmation over a product's parts, cached per (pair, direction): blocked(i, j, d) is the same
// question as blocked(j, i, -d) and is answered once. With `contacts`, the sweep of a pair is local to its
// edge and point contacts (the weak ones, docs/blocking-rule.md): only the triangles within reach + tol of
// those contacts' points take part, extracted once per pair; a pair without such contacts, or no
// `contacts`, uses the whole meshes. Not thread-safe, but for warm() on one other thread.
class NearSweep {
 public:
  // Keeps references to `meshes` (and `contacts`): they must outlive it. reach <= 0: kNearReachTol * tol.
  NearSweep(const std::vector<Mesh>& meshes, double tol, const ContactSet* contacts = nullptr, double reach = 0);
  ~NearSweep();
  // Sets up on the calling thread, ahead of their first question from another thread, the pairs with weak
  // contacts (their triangles near those contacts and close pairs), those higher along `up` first (the
  // order a product assembled from below asks them in), until done or `stop`. Answers are the same with or
  // without it; blocked() sets up a pair itself when no thread has started on it.
  void warm(const Vec3& up, const std::atomic<bool>& stop);
  // Is part i, starting to move along d, blocked by part j?
  bool blocked(int i, int j, const Vec3& d);
  long pair_tests() const { return pair_tests_; }   // uncached pair tests performed
  double seconds() const { return seconds_; }        // thread CPU time spent in them (and their set-up)
  double reach() const { return reach_; }

 private:
  struct Local;              // the triangle pairs of a pair (i < j) near its weak contacts (near_sweep.cpp)
  const Local& local(int i, int j);
  const std::vector<Mesh>& meshes_;
  double tol_, reach_;
  std::map<std::pair<int, int>, std::vector<Aabb>> regions_;   // per pair (i < j): boxes around weak contacts
  std::map<std::pair<int, int>, std::unique_ptr<Local>> locals_;   // pairs without weak contacts
  // Pairs with weak contacts (the keys of regions_, in order): set up once by whichever thread claims the
  // slot first (0 none, 1 being set up, 2 ready).
  std::vector<std::pair<int, int>> weak_pairs_;
  std::vector<std::unique_ptr<Local>> weak_locals_;
  ClaimSlots weak_ready_;
  std::unique_ptr<Local> make_local(int i, int j) const;
  std::map<std::tuple<int, int, long long, long long, long long>, bool> cache_;
  long pair_tests_ = 0;
  double seconds_ = 0;
};

}  // namespace asmplan
