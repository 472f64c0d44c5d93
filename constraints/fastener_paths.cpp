// The fasteners' paths (paper, 8.4): the directions a fastener may leave along, the parts its sweep
// hits, and whether the parts it is inserted into leave its exit end open.
#include "constraints/internal.h"
#include "geom/inside.h"

#include <limits>

namespace asmplan::constraints::detail {
// The parts that block p leaving along d: those its sweep hits, less the parts it is inserted into whose
// material leaves its exit end open, plus those that cover its exit end (the sweep lets a part embedded in
// another leave it: only faces that approach each other count).
std::vector<int> Builder::blockers(int p, const Vec3& d, const std::vector<int>& swept, const std::vector<int>& inserted) {
  std::vector<int> out;
  for (int j : swept)
    if (!contains(inserted, j) || !exit_clear(p, d, j)) out.push_back(j);
  for (int j : inserted)
    if (!exit_clear(p, d, j)) out.push_back(j);
  return sorted_unique(out);
}

// Whether part p, threaded or pressed into j (they interfere), can leave j along its axis direction d:
// j covers nothing of p's exit end. Probe points just beyond p's end along d (on the axis; for a ring, four
// in its wall) must lie outside j: a wood screw's head end is open, a dowel in blind holes of both parts is
// covered both ways.
bool Builder::exit_clear(int p, const Vec3& d, int j) {
  auto key = std::make_tuple(p, j, std::llround(d.x() * 1e6), std::llround(d.y() * 1e6), std::llround(d.z() * 1e6));
  if (auto it = exits.find(key); it != exits.end()) return it->second;
  const FastenerShape& s = shape_of(p);
  bool clear = false;
  if (s.valid && std::abs(d.dot(s.axis)) > 0.999) {
    double t = -std::numeric_limits<double>::infinity();
    for (const auto& v : meshes[p].vertices) t = std::max(t, (v - s.center).dot(d));
    Vec3 end = s.center + (t + 2 * tol) * d;
    std::vector<Vec3> probes;
    if (s.ring && s.inner_radius > 0) {
      double rm = 0.5 * (s.inner_radius + s.max_radius);
      Vec3 u = d.unitOrthogonal(), v = d.cross(u);
      for (const Vec3& e : {u, v, Vec3(-u), Vec3(-v)}) probes.push_back(end + rm * e);
    } else {
      probes.push_back(end);
    }
    clear = true;
    // Rays from the probes along d, slightly tilted off the mesh's axes so that they miss edges and vertices.
    const Vec3 ray = (d + Vec3(1.3e-4, 2.9e-4, 0.7e-4)).normalized();
    for (const auto& q : probes) clear = clear && !point_inside(meshes[j], q, ray);
  }
  return exits[key] = clear;
}

// Removal directions of a fastener and the parts its translation to infinity along each hits: the plan
// stage's exact extended check (geom/sweep.h), so fastener paths and partitions agree.
const Paths& Builder::directions(int p) {
  auto it = paths.find(p);
  if (it != paths.end()) return it->second;
  Paths out;
  for (const auto& d : path_directions(p)) out.emplace_back(d, sweeps.hits(p, d));
  return paths[p] = out;
}

// The directions a fastener (candidate) may leave along, in preference order: a headed one along its axis
// towards the head; an axisymmetric one both ways, up first; any other its own axis, up, down, then its
// other principal axes.
std::vector<Vec3> Builder::path_directions(int p) {
  const FastenerShape& s = shape_of(p);
  std::vector<Vec3> dirs;
  auto add = [&](const Vec3& d) {
    for (const auto& x : dirs)
      if (x.dot(d) > 0.999) return;
    dirs.push_back(d);
  };
  if (s.valid && s.has_head) add(s.axis);
  else if (s.valid && s.axisymmetric) {
    Vec3 d = s.axis.dot(a.up) >= 0 ? s.axis : Vec3(-s.axis);
    add(d);
    add(-d);
  } else {
    if (s.valid) {   // its own (longest) axis first, then up and down, then the other principal axes
      add(s.axis.dot(a.up) >= 0 ? s.axis : Vec3(-s.axis));
      add(-dirs.back());
    }
    add(a.up.normalized());
    add(-a.up.normalized());
    if (s.valid)
      for (int k = 0; k < 3; ++k) {
        add(s.inertia.axes.col(k));
        add(-s.inertia.axes.col(k));
      }
  }
  return dirs;
}

// The paths of every fastener and fastener candidate (Builder::directions), swept ahead on two threads.
void sweep_paths(Builder& B) {
  std::vector<int> parts;
  std::vector<std::pair<int, Vec3>> queries;
  for (int p = 0; p < B.n; ++p) {
    if (!(B.is_fastener[p] || B.kind[p] == 3) || B.paths.count(p)) continue;
    parts.push_back(p);
    for (const auto& d : B.path_directions(p)) queries.push_back({p, d});
  }
  auto hits = B.sweeps.hits_many(queries, 2);
  std::size_t q = 0;
  for (int p : parts) {
    Paths& out = B.paths[p];
    while (q < queries.size() && queries[q].first == p) {
      out.emplace_back(queries[q].second, std::move(hits[q]));
      ++q;
    }
  }
}

}  // namespace asmplan::constraints::detail
