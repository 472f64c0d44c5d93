// The strong and weak NDBGs (paper, 7; issue 26): the nominal Problem and ExtendedCheck edited, arcs added or
// removed, pairs locked both ways. See robust.h; the geometry is contacts/tolerance.h's.
#include "ndbg/robust.h"

#include <algorithm>
#include <cmath>
#include <iterator>

namespace asmplan::ndbg {

void lock_pair(Problem& p, int a, int b) {
  if (a == b) return;
  int lo = std::min(a, b), hi = std::max(a, b);
  double cos_c = std::cos(p.eps);   // clusters are eps wide (make_problem: eps = sin(cluster angle))
  for (Vec3 n : {Vec3(Vec3::UnitX()), Vec3(-Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(-Vec3::UnitY()),
                 Vec3(Vec3::UnitZ()), Vec3(-Vec3::UnitZ())}) {
    int cl = -1;
    for (std::size_t k = 0; k < p.normals.size() && cl < 0; ++k)
      if (p.normals[k].dot(n) >= cos_c) cl = static_cast<int>(k);
    if (cl < 0) {
      p.normals.push_back(n);
      cl = static_cast<int>(p.normals.size()) - 1;
    }
    Constraint c;
    c.a = lo;
    c.b = hi;
    c.n = p.normals[cl];
    c.cluster = cl;
    p.constraints.push_back(c);
  }
  auto link = [&](int x, int y) {
    auto& adj = p.contact_adj[x];
    if (!std::binary_search(adj.begin(), adj.end(), y)) adj.insert(std::lower_bound(adj.begin(), adj.end(), y), y);
  };
  link(lo, hi);
  link(hi, lo);
}

void keep_touching(Problem& p, const std::function<bool(int, int)>& touch_always) {
  std::vector<Constraint> kept;
  std::vector<char> dropped(p.normals.size(), 0);
  for (const auto& c : p.constraints) {
    if (touch_always(c.a, c.b)) kept.push_back(c);
    else if (c.cluster >= 0 && c.cluster < static_cast<int>(dropped.size())) dropped[c.cluster] = 1;
  }
  for (std::size_t k = 0; k < dropped.size(); ++k)
    if (dropped[k]) {   // both signs: a removal direction and its reverse (the other side moving)
      p.extra_directions.push_back(p.normals[k]);
      p.extra_directions.push_back(-p.normals[k]);
    }
  p.constraints = std::move(kept);
}

ExtendedCheck with_hits(const ExtendedCheck& nominal, std::function<std::vector<int>(int, const Vec3&)> extra,
                        bool replace) {
  ExtendedCheck x = nominal;
  x.motion = MotionCheck{};
  auto base = nominal.hits;
  x.hits = [base, extra, replace](int i, const Vec3& d) {
    std::vector<int> more = extra(i, d);
    if (replace) return more;
    std::vector<int> out = base(i, d), all;
    std::set_union(out.begin(), out.end(), more.begin(), more.end(), std::back_inserter(all));
    return all;
  };
  return x;
}

}  // namespace asmplan::ndbg
