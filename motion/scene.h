// The internals of the path queries shared by motion/'s files (see motion.h; paper, 5 and 6): the scene's
// per-part offset models, the pairs of one query, the sweep of a leg, the preferred shapes and RRT-Connect.
#pragma once
#include "motion/motion.h"
#include "core/pose.h"
#include "geom/cavity.h"
#include "geom/tri_tree.h"

#include <chrono>
#include <map>
#include <utility>
#include <vector>

namespace asmplan {

// Per part, built on first use: the offset model, its box, its bounding sphere (centre, radius).
struct MotionSceneData {
  const std::vector<Mesh>& meshes;
  double offset;
  mutable std::vector<Mesh> off;           // offset meshes
  mutable std::vector<TriTree> tree;
  mutable std::vector<char> built;
  mutable std::vector<Aabb> box;
  mutable std::vector<Vec3> centre;
  mutable std::vector<double> radius;
  mutable long checks = 0;
  mutable std::map<int, Shells> shells;                   // closed shells (cavity.h), on first need
  mutable std::map<std::pair<int, int>, bool> sealed;     // (a, b): a is proved sealed in b

  MotionSceneData(const std::vector<Mesh>& m, double o)
      : meshes(m), offset(o), off(m.size()), tree(m.size()), built(m.size(), 0), box(m.size()), centre(m.size()),
        radius(m.size(), 0) {}

  // False when the part has no triangles (it can collide with nothing); builds its offset model on first use.
  bool get(int p) const;
  // Whether part a is proved sealed in a closed shell of part b (cavity.h); only parts whose boxes nest
  // are looked at, so that most pairs cost a box test.
  bool sealed_in_part(int a, int b) const;
};

namespace motion::detail {

using Clock = std::chrono::steady_clock;

inline double point_box_distance(const Vec3& p, const Aabb& b) {
  Vec3 d = (b.min - p).cwiseMax(p - b.max).cwiseMax(Vec3::Zero());
  return d.norm();
}

// Do the surfaces of a (placed at `pose`) and b cross? (scene.cpp)
bool placed_surfaces_cross(const Mesh& a, const TriTree& ta, const Pose& pose, const Mesh& b, const TriTree& tb);

// The pairs of one query: moving parts (offset meshes, spheres) against staying parts (offset meshes,
// boxes).
struct Pairs {
  const MotionSceneData& d;
  std::vector<int> mv, st;                 // parts with triangles
  double reach = 0;                        // max |x| over the moving parts' offset vertices (bound)
  Aabb stay_box, move_box;

  Pairs(const MotionSceneData& data, const std::vector<int>& moving, const std::vector<int>& staying) : d(data) {
    for (int p : moving)
      if (d.get(p)) {
        mv.push_back(p);
        reach = std::max(reach, d.centre[p].norm() + d.radius[p]);
        move_box.extend(d.box[p]);
      }
    for (int p : staying)
      if (d.get(p)) {
        st.push_back(p);
        stay_box.extend(d.box[p]);
      }
  }
  std::size_t size() const { return mv.size() * st.size(); }
  // Gap between moving part a (at pose) and staying part b: > 0 proven apart by at least that much (their
  // bounding sphere and box), 0 when their offset surfaces cross, `free` when they do not. (FCL 0.7's
  // collide and distance were measured at 2-5 ms per query between these parts in sliding contact, every
  // triangle pair tested, on the long slivers of meshers' fans; the box trees take microseconds.)
  double gap(std::size_t a, std::size_t b, const Pose& pose, double free) const {
    Vec3 c = pose.rotation * d.centre[mv[a]] + pose.translation;
    double g = point_box_distance(c, d.box[st[b]]) - d.radius[mv[a]];
    if (g > 0) return g;
    ++d.checks;
    return placed_surfaces_cross(d.off[mv[a]], d.tree[mv[a]], pose, d.off[st[b]], d.tree[st[b]]) ? 0.0 : free;
  }
  bool pose_free(const Pose& pose) const {
    for (std::size_t a = 0; a < mv.size(); ++a)
      for (std::size_t b = 0; b < st.size(); ++b)
        if (gap(a, b, pose, 1) <= 0) return false;
    return true;
  }
};

// Sweeps the leg p0 -> p1 (legs.cpp): the fraction of the leg at the first collision (1 + when free);
// `hits` marks every colliding pair (all = true: keeps sweeping the other pairs).
double sweep_leg(const Pairs& P, const Pose& p0, const Pose& p1, double h, bool all, std::vector<char>* hits);
// Is the whole path (legs between consecutive poses) free? (legs.cpp)
bool path_free(const Pairs& P, const std::vector<Pose>& path, double h);

// How far along unit u the moving set at `at` travels until its bounding sphere clears the staying box,
// plus a margin (2 % of its radius and 2 tol; core/pose.h).
inline double escape(const Pairs& P, const Pose& at, const Vec3& u, double tol) {
  return asmplan::escape(P.move_box, at, P.stay_box, u, 0.02, 2 * tol, 0.0);
}
// The six axis directions, +z first.
std::vector<Vec3> axes6();

// The preferred shapes (shapes.cpp): the shape's name ("" when none is free before the deadline) and its
// removal path.
std::string preferred_shape(const Pairs& P, double tol, Clock::time_point deadline, std::vector<Pose>& out);
// A removal path reduced to a preferred shape where one of its waypoints allows it (shapes.cpp).
std::string reduce(const Pairs& P, double tol, Clock::time_point deadline, std::vector<Pose>& path);
// Whether some moving part is proved unable to leave the staying parts by any motion (seal.cpp): a ball deep
// in it is shut in a bounded region of the space the staying surfaces leave it. `sealed` gets the moving
// part, `sealers` every staying part that blocks the region's border, the most cells first.
bool sealed_among(const Pairs& P, double tol, int& sealed, std::vector<int>& sealers);
// RRT-Connect in SE(3) from the identity out of the staying box (rrt.cpp).
bool rrt_connect(const Pairs& P, double tol, Clock::time_point deadline, std::vector<Pose>& out, long& states);

}  // namespace motion::detail
}  // namespace asmplan
