// The replay of a plan's motions (issue 21; paper, 2: assembly by disassembly): each step's moving parts are
// carried along their motion through sampled rigid poses and tested against the parts that stay with FCL's
// exact triangle test; it shares no shortcut with the search's sweeps (no projections, no entry or exit faces).
//
// Translations are swept exactly (each moving triangle's prism against the staying triangles); rotations and
// paths are tested at sampled poses.
// Rule. A moving part collides with a staying part when its surface cannot be freed by moving its faces by the
// contact tolerance delta: both of its copies offset by -delta and +delta (along the angle-weighted vertex
// normals, mitred so that every face moves by delta) meet the staying part, and so does the part itself stopped
// delta short of its placement (delta back along the motion). Which side is outside never matters, so open, inverted or non-manifold meshes replay as well as closed
// ones; a closed moving part may also swallow a smaller staying part (and the reverse), which a surface test does
// not see: that case is tested by a point-in-mesh test wherever one box encloses the other.
// Between two poses no point of a moving part moves more than delta; FCL's distance lets free stretches be skipped.
#pragma once
#include "core/mesh.h"
#include "core/plan.h"

#include <atomic>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace asmplan {

struct ReplayHit {
  bool hit = false;
  int moving = -1, staying = -1;    // part ids of the first colliding pair
  double travel = 0;                // mm of travel still ahead of the assembled placement (about, for translations)
  Vec3 at = Vec3::Zero();           // a point of the staying part where it is met (translations)
  std::string why;                  // "surfaces cross" | "encloses"
};

struct ReplayData;   // per-part FCL models of the offset copies, built on first use (replay.cpp)

class Replayer {
 public:
  // Keeps a reference to `meshes`: they must outlive the replayer. tolerance > 0 (mm).
  Replayer(const std::vector<Mesh>& meshes, double tolerance);
  ~Replayer();
  Replayer(const Replayer&) = delete;
  Replayer& operator=(const Replayer&) = delete;

  // Pairs (either order) that are never tested: recorded insertions and joints (contacts.json). Call before
  // the queries; the queries below may then run on several threads at once (parts are built thread-safely).
  void allow(int a, int b);

  // `moving` inserted along the unit direction d from beyond the staying parts' extent to its placement.
  ReplayHit translation(const std::vector<int>& moving, const std::vector<int>& staying, const Vec3& d);
  // `moving` carried through `path` (poses in insertion order; straight lines and slerps between them).
  ReplayHit path(const std::vector<int>& moving, const std::vector<int>& staying, const std::vector<Pose>& path);
  // Part i alone, translated along unit d to infinity (a removal): does it hit j? (verify's pair sweeps)
  ReplayHit removal(int i, int j, const Vec3& d);

  long poses() const { return poses_; }       // poses tested so far
  long collides() const { return collides_; } // FCL collide calls so far
  double delta() const { return delta_; }

 private:
  ReplayHit straight_leg(const std::vector<int>& moving, const std::vector<int>& staying,
                         const Eigen::Quaterniond& rotation, const Vec3& from, const Vec3& to);
  ReplayHit run(const std::vector<int>& moving, const std::vector<int>& staying, const std::vector<Pose>& path);
  const std::vector<Mesh>& meshes_;
  double delta_;
  std::set<std::pair<int, int>> allowed_;
  std::unique_ptr<ReplayData> d_;
  std::atomic<long> poses_{0}, collides_{0};
};

}  // namespace asmplan
