// Toleranced parts (paper, 7; issue 26): offset meshes, clearances along a motion, and the strong and weak
// checks of contacts/tolerance.h. t_i: part i's positional tolerance; t_ij = t_i + t_j; tol: contact tolerance.
#include "contacts/tolerance.h"
#include "geom/broadphase.h"
#include "geom/tri_geom.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace asmplan {

using geom::detail::Tri;
using geom::detail::tri_of;

Mesh offset_mesh(const Mesh& m, double delta) {
  // Weld by position (1e-7 mm), then angle-weighted normals per welded vertex.
  std::map<std::array<long long, 3>, int> ids;
  std::vector<int> weld(m.vertices.size());
  for (std::size_t k = 0; k < m.vertices.size(); ++k) {
    std::array<long long, 3> key;
    for (int c = 0; c < 3; ++c) key[c] = std::llround(m.vertices[k][c] * 1e7);
    weld[k] = ids.emplace(key, static_cast<int>(ids.size())).first->second;
  }
  std::vector<Vec3> n(ids.size(), Vec3::Zero());
  std::vector<std::vector<Vec3>> faces(ids.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    Vec3 fn = face_normal(m, t);
    if (fn.norm() < 0.5) continue;
    const auto& f = m.triangles[t];
    for (int c = 0; c < 3; ++c) {
      Vec3 e1 = m.vertices[f[(c + 1) % 3]] - m.vertices[f[c]], e2 = m.vertices[f[(c + 2) % 3]] - m.vertices[f[c]];
      double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
      n[weld[f[c]]] += angle * fn;
      faces[weld[f[c]]].push_back(fn);
    }
  }
  std::vector<Vec3> move(ids.size(), Vec3::Zero());
  for (std::size_t v = 0; v < n.size(); ++v) {
    if (n[v].norm() < 1e-12) continue;
    Vec3 u = n[v].normalized();
    double least = 1;
    for (const auto& fn : faces[v]) least = std::min(least, fn.dot(u));
    move[v] = delta / std::max(least, 1.0 / 3.0) * u;   // mitred: each incident face moves by about delta
  }
  Mesh out = m;
  for (std::size_t k = 0; k < out.vertices.size(); ++k) out.vertices[k] += move[weld[k]];
  return out;
}

std::vector<double> part_tolerances(const Assembly& a) {
  std::vector<double> t;
  for (std::size_t k = 0; k < a.parts.size(); ++k) t.push_back(std::max(0.0, a.position_tolerance(static_cast<int>(k))));
  return t;
}

bool any_tolerance(const std::vector<double>& t) {
  return std::any_of(t.begin(), t.end(), [](double x) { return x > 0; });
}

namespace {

// The least distance between mesh a carried by `offset` and mesh b, when below `cap` (else cap): 0 when
// triangles cross.
double shifted_distance(const Mesh& a, const TriTree& ta, const Vec3& offset, const Mesh& b, const TriTree& tb, double cap) {
  double best = cap;
  auto box_a = [&](const Aabb& box) {
    Aabb r;
    r.min = box.min + offset;
    r.max = box.max + offset;
    return r;
  };
  descend_tree_pairs(ta, tb, cap, box_a, [&](const TriTree::Node& na, const TriTree::Node& nb) {
    for (std::uint32_t x = na.first; x < na.first + na.count; ++x) {
      Tri s = tri_of(a, ta.order[x]);
      for (auto& p : s.p) p += offset;
      for (std::uint32_t y = nb.first; y < nb.first + nb.count; ++y) {
        Tri t = tri_of(b, tb.order[y]);
        Vec3 at, ps, pt;
        if (geom::detail::tri_tri_crossing(s, t, at)) {
          best = 0;
          return true;
        }
        best = std::min(best, geom::detail::tri_tri_distance(s, t, ps, pt));
      }
    }
    return false;
  });
  return best;
}

double extent_along(const Aabb& b, const Vec3& d) {
  Vec3 s = b.size();
  return std::abs(d.x()) * s.x() + std::abs(d.y()) * s.y() + std::abs(d.z()) * s.z();
}

std::tuple<int, int, long long, long long, long long> key_of(int i, int j, const Vec3& d) {
  return {i, j, std::llround(d.x() * 1e9), std::llround(d.y() * 1e9), std::llround(d.z() * 1e9)};
}

}  // namespace

double motion_clearance(const Mesh& mi, const TriTree& ti, const Mesh& mj, const TriTree& tj, const Vec3& d,
                        double reach, double s1, double touch) {
  double extent = extent_along(bounds(mi), d), best = -1;
  for (double s = std::max(s1, 1e-9);; s *= 2) {
    double travel = std::min(s, extent);
    double dist = shifted_distance(mi, ti, travel * d, mj, tj, std::min(reach, travel / 2));
    if (dist > touch && dist < std::min(reach, travel / 2) && (best < 0 || dist < best)) best = dist;
    if (travel >= extent) break;
  }
  return best;
}

ToleranceGeometry::ToleranceGeometry(const std::vector<Mesh>& meshes, const std::vector<double>& t, double tol)
    : meshes_(meshes), t_(t), tol_(tol), trees_(meshes.size()) {
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    grown_.push_back(t[k] > 0 ? offset_mesh(meshes[k], t[k]) : meshes[k]);
    shrunk_.push_back(t[k] > 0 ? offset_mesh(meshes[k], -t[k]) : meshes[k]);
    boxes_.push_back(bounds(meshes[k]));
  }
  grown_index_ = std::make_unique<SweepIndex>(grown_, tol);
  shrunk_index_ = std::make_unique<SweepIndex>(shrunk_, tol);
}

ToleranceGeometry::~ToleranceGeometry() = default;

const TriTree& ToleranceGeometry::tree(int i) {
  if (!trees_[i]) trees_[i] = std::make_unique<TriTree>(build_tri_tree(meshes_[i]));
  return *trees_[i];
}

double ToleranceGeometry::clearance(int i, int j, const Vec3& d) {
  auto key = key_of(i, j, d);
  auto it = gaps_.find(key);
  if (it != gaps_.end()) return it->second;
  double tmax = *std::max_element(t_.begin(), t_.end());
  double reach = 4 * tmax + 1;
  double gap = -1;
  Aabb bi = boxes_[i];   // inflated by the reach: swept_boxes_overlap's margin is an overlap it requires
  bi.min -= Vec3::Constant(reach);
  bi.max += Vec3::Constant(reach);
  if (swept_boxes_overlap(bi, boxes_[j], d, 0)) gap = motion_clearance(meshes_[i], tree(i), meshes_[j], tree(j), d, reach, tol_, tol_);
  gaps_[key] = gap;
  return gap;
}

int ToleranceGeometry::strong_blocked(int i, int j, const Vec3& d, double& gap) {
  gap = clearance(i, j, d);
  if (combined(i, j) > 0 && gap >= 0 && gap + tol_ < combined(i, j)) return 1;
  if (!related(i, j) && grown_index_->hit(i, j, d).hit) {
    gap = 0;
    return 2;
  }
  return 0;
}

std::vector<int> ToleranceGeometry::strong_hits(int i, const Vec3& d) {
  std::vector<int> out;
  for (int j : grown_index_->hits(i, d))
    if (!related(i, j)) out.push_back(j);
  for (int j = 0; j < static_cast<int>(meshes_.size()); ++j) {
    if (j == i || !(combined(i, j) > 0) || std::binary_search(out.begin(), out.end(), j)) continue;
    double gap = clearance(i, j, d);
    if (gap >= 0 && gap + tol_ < combined(i, j)) out.insert(std::lower_bound(out.begin(), out.end(), j), j);
  }
  return out;
}

void ToleranceGeometry::set_relations(const ContactSet& c) {
  relations_.clear();
  for (const auto& p : c.pairs) relations_.insert({std::min(p.a, p.b), std::max(p.a, p.b)});
  for (const auto& x : c.interferences) relations_.insert({std::min(x.a, x.b), std::max(x.a, x.b)});
}

std::vector<int> ToleranceGeometry::weak_hits(int i, const Vec3& d) { return shrunk_index_->hits(i, d); }

bool ToleranceGeometry::overlap_in_every_instance(int i, int j) {
  TriTree a = build_tri_tree(shrunk_[i]), b = build_tri_tree(shrunk_[j]);
  int lo = std::min(i, j), hi = std::max(i, j);
  const TriTree& tl = lo == i ? a : b;
  const TriTree& th = lo == i ? b : a;
  return analyze_pair(shrunk_[lo], tl, shrunk_[hi], th, tol_).interferes;
}

std::vector<ContactPair> ToleranceGeometry::strong_contacts(const std::vector<std::string>& names, double angle_deg) {
  double tmax = *std::max_element(t_.begin(), t_.end());
  std::vector<ContactPair> out;
  for (auto [a, b] : broadphase_near_pairs(boxes_, tol_ + 2 * tmax)) {
    int lo = std::min(a, b), hi = std::max(a, b);
    if (!(combined(lo, hi) > 0)) continue;
    PairAnalysis r = analyze_pair(meshes_[lo], tree(lo), meshes_[hi], tree(hi), tol_ + combined(lo, hi), angle_deg);
    if (r.patches.empty()) continue;
    out.push_back({lo, hi, names[lo], names[hi], r.patches});
  }
  std::sort(out.begin(), out.end(), [](const ContactPair& x, const ContactPair& y) { return std::tie(x.a, x.b) < std::tie(y.a, y.b); });
  return out;
}

}  // namespace asmplan
