// The scene of the path queries (see motion.h; paper, 5 and 6): each part offset inward by tol/2 with its
// box tree and bounding sphere, built on first use; whether the offset surfaces of two placed parts cross.
#include "motion/scene.h"
#include "geom/tri_geom.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace asmplan {

namespace {

// Vertices welded by position, then moved by -offset along the normalised sum of angle-weighted face
// normals at each welded vertex (bench/replay_check.cpp's offset, kept independent of it).
Mesh offset_inward(const Mesh& m, double offset) {
  Mesh r = m;
  if (offset <= 0 || m.vertices.empty()) return r;
  double q = std::max(bounds(m).diagonal() * 1e-7, 1e-12);
  std::map<std::tuple<long long, long long, long long>, int> key_of;
  std::vector<int> weld(m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    const Vec3& v = m.vertices[i];
    auto k = std::make_tuple(std::llround(v.x() / q), std::llround(v.y() / q), std::llround(v.z() / q));
    weld[i] = key_of.emplace(k, int(key_of.size())).first->second;
  }
  std::vector<Vec3> normal(key_of.size(), Vec3::Zero());
  for (const auto& t : m.triangles) {
    Vec3 p[3] = {m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]};
    Vec3 n = (p[1] - p[0]).cross(p[2] - p[0]);
    if (n.norm() == 0) continue;
    n.normalize();
    for (int c = 0; c < 3; ++c) {
      Vec3 a = p[(c + 1) % 3] - p[c], b = p[(c + 2) % 3] - p[c];
      if (a.norm() == 0 || b.norm() == 0) continue;
      normal[weld[t[c]]] += std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * n;
    }
  }
  for (std::size_t i = 0; i < r.vertices.size(); ++i) {
    Vec3 n = normal[weld[i]];
    if (n.norm() > 1e-12) r.vertices[i] -= offset * n.normalized();
  }
  return r;
}

}  // namespace

bool MotionSceneData::get(int p) const {
  if (p < 0 || p >= static_cast<int>(meshes.size())) return false;
  if (!built[p]) {
    built[p] = 1;
    const Mesh& m = meshes[p];
    // An offset deeper than half a part's thickness turns it inside out: clamp it to a quarter of the
    // part's smallest box extent.
    double o = m.triangles.empty() ? 0 : std::min(offset, 0.25 * bounds(m).size().minCoeff());
    off[p] = offset_inward(m, o);
    tree[p] = build_tri_tree(off[p]);
    box[p] = bounds(off[p]);
    centre[p] = box[p].empty() ? Vec3::Zero() : box[p].center();
    for (const auto& v : off[p].vertices) radius[p] = std::max(radius[p], (v - centre[p]).norm());
  }
  return !meshes[p].triangles.empty();
}

bool MotionSceneData::sealed_in_part(int a, int b) const {
  auto key = std::make_pair(a, b);
  auto it = sealed.find(key);
  if (it != sealed.end()) return it->second;
  Aabb ba = bounds(meshes[a]), bb = bounds(meshes[b]);
  bool nested = !ba.empty() && !bb.empty() && (ba.min.array() >= bb.min.array() - offset * 2).all() &&
                (ba.max.array() <= bb.max.array() + offset * 2).all();
  bool r = false;
  if (nested) {
    auto shells_of = [&](int p) -> const Shells& {
      auto f = shells.find(p);
      return f != shells.end() ? f->second : shells.emplace(p, closed_shells(meshes[p])).first->second;
    };
    const Shells& sa = shells_of(a);
    r = sealed_in(sa, shells_of(b), 2 * offset);
  }
  return sealed[key] = r;
}

namespace motion::detail {

// Do the surfaces of a (placed at `pose`) and b cross (an edge of a triangle of one through a triangle of
// the other)? Without moving a's mesh: a's box tree (built once, in U) is
// descended with each node's box carried to the pose (the box of its turned corners: centre R c + t,
// half-extents |R| h), and a's triangles are moved only at the leaves that meet b's.
bool placed_surfaces_cross(const Mesh& a, const TriTree& ta, const Pose& pose, const Mesh& b, const TriTree& tb) {
  using namespace geom::detail;
  const Eigen::Matrix3d R = pose.rotation.toRotationMatrix(), Ra = R.cwiseAbs();
  auto moved = [&](const Aabb& x) {
    Vec3 c = R * x.center() + pose.translation, h = Ra * (0.5 * (x.max - x.min));
    Aabb y;
    y.min = c - h;
    y.max = c + h;
    return y;
  };
  auto at = [&](std::uint32_t v) -> Vec3 { return R * a.vertices[v] + pose.translation; };
  return descend_tree_pairs(ta, tb, 0.0, moved, [&](const TriTree::Node& na, const TriTree::Node& nb) {
    for (std::uint32_t x = na.first; x < na.first + na.count; ++x) {
      const auto& s = a.triangles[ta.order[x]];
      Tri ts = make_tri(at(s[0]), at(s[1]), at(s[2]));
      Aabb bs;
      for (const Vec3& q : ts.p) bs.extend(q);
      if (!bs.overlaps(nb.box)) continue;
      for (std::uint32_t y = nb.first; y < nb.first + nb.count; ++y) {
        Tri tt = tri_of(b, tb.order[y]);
        Aabb bt;
        for (const Vec3& q : tt.p) bt.extend(q);
        Vec3 hit;
        if (bs.overlaps(bt) && tri_tri_crossing(ts, tt, hit)) return true;
      }
    }
    return false;
  });
}

}  // namespace motion::detail
}  // namespace asmplan
