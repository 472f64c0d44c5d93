// The extended check on surfaces (paper, 6 "extended DBG"; issue 22): the projection sweep (geom/sweep.h)
// ignores faces parallel to the motion, which a closed solid's caps make up for but an open shell has none of.
#pragma once
#include "core/contact_set.h"
#include "core/mesh.h"
#include "geom/sweep.h"
#include "ndbg/ndbg.h"

#include <memory>
#include <set>
#include <utility>
#include <vector>

namespace asmplan {

class Replayer;

// An open part (a mesh that is not closed and outward: a surface, a shell with holes) translated alone along
// d, or a part translated onto one, is also swept the way the plan's replay sweeps it (geom/replay.h: each
// moving triangle's prism, with the contact tolerance both ways), so a wall of a shell sliding along d into a
// part, which the projection does not see, blocks as it does in the replay. `skip` (either order): pairs whose
// overlap is a recorded fit, never tested (as in the replay).
class OpenSweeps {
 public:
  OpenSweeps(const std::vector<Mesh>& meshes, double tol, std::set<std::pair<int, int>> skip);
  ~OpenSweeps();
  OpenSweeps(const OpenSweeps&) = delete;
  OpenSweeps& operator=(const OpenSweeps&) = delete;
  bool any() const { return any_; }   // some part is open
  // Parts j not in `found` that i alone along unit d hits by the replay's sweep (pairs with an open part only).
  std::vector<int> more_hits(int i, const Vec3& d, const std::vector<int>& found);
  // One pair: the replay's hit (travel, where), for pairs with an open part; false otherwise.
  bool hit(int i, int j, const Vec3& d, double& distance, Vec3& at);
  long pair_tests() const { return tests_; }
  // A recorded insertion (contacts.json) of `inserted` into `host` along the unit `direction`: when either
  // is open, the projection cannot tell the overlap that the way out takes out of the host from the host
  // ahead (every face of a surface blocks), so along the way out (the inserted part along -direction, the
  // host along +direction) the pair is the fit that the contacts stage found free, as the replay skips it.
  void fit(int inserted, int host, const Vec3& direction);
  // `h` (the hits of i along d) without the pairs that are fits along d.
  void drop_fits(int i, const Vec3& d, std::vector<int>& h) const;

 private:
  bool tested(int i, int j) const;
  const std::vector<Mesh>& meshes_;
  double tol_;
  std::set<std::pair<int, int>> skip_;
  std::vector<char> open_;
  std::vector<Aabb> boxes_;
  std::vector<std::pair<std::pair<int, int>, Vec3>> fits_;   // ((moving, staying), the way out)
  bool any_ = false;
  long tests_ = 0;
  std::unique_ptr<Replayer> replay_;
};

// check.hits and check.detail of `check` (extended_check in plan_stage.cpp) with the open parts' sweeps.
void use_open_sweeps(ndbg::ExtendedCheck& check, SweepIndex& index, OpenSweeps& open);

}  // namespace asmplan
