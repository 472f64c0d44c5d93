// Proof that no motion separates a moving set from the parts that stay (paper, 5: what no extended motion
// separates; issue 24): a ball B(p, R) inside a moving part must travel to infinity, so p may never come
// within R - 2 tol of a staying surface; when p's connected region of such places is bounded, no path exists.
#include "motion/scene.h"
#include "geom/inside.h"

#include <algorithm>
#include <cmath>
#include <deque>

namespace asmplan::motion::detail {

namespace {

// The deepest of a few points inside the moving part's offset mesh: (point, distance to its surface);
// radius 0 when none is inside (an open mesh, or a part of no volume).
std::pair<Vec3, double> deep_point(const MotionSceneData& d, int part) {
  const Mesh& m = d.off[part];
  std::pair<Vec3, double> best{Vec3::Zero(), 0.0};
  if (!closed_mesh(d.meshes[part]) || d.box[part].empty()) return best;
  const Aabb& b = d.box[part];
  for (int i = 1; i <= 5; ++i)
    for (int j = 1; j <= 5; ++j)
      for (int k = 1; k <= 5; ++k) {
        Vec3 f(i / 6.0, j / 6.0, k / 6.0);
        Vec3 q = b.min + f.cwiseProduct(b.max - b.min);
        if (!point_inside(m, d.tree[part], q)) continue;
        double r = distance_to_mesh(m, d.tree[part], q);
        if (r > best.second) best = {q, r};
      }
  return best;
}

}  // namespace

// p (a point of a moving part, its ball of radius R inside the part's offset mesh) can sit at x only if no
// staying offset surface comes within R - 2 tol of x (else a staying surface point lies 2 tol deep in the
// moving part: a penetration deeper than tol). Cells of a grid of side h over the staying parts' box are
// "blocked" when some staying surface is within R - 2 tol - h sqrt(3)/2 of the cell's centre (then every
// point of the closed cell is such a place); a flood from p's cell through unblocked face neighbours that
// never reaches the grid's border proves p's region bounded. Touching or overlapping slabs, and gaps
// narrower than about R - 2 tol, all close up; the grid is at most kMaxCells cells.
bool sealed_among(const Pairs& P, double tol, int& sealed, std::vector<int>& sealers) {
  const MotionSceneData& d = P.d;
  if (P.st.empty()) return false;
  for (int a : P.mv) {
    auto [p, R] = deep_point(d, a);
    double reach = R - 2 * tol;
    if (!(reach > 0)) continue;
    const double h = reach / std::sqrt(3.0), thr = reach - 0.5 * std::sqrt(3.0) * h;
    Aabb g = P.stay_box;
    if ((p.array() < g.min.array()).any() || (p.array() > g.max.array()).any()) continue;
    g.min -= Vec3::Constant(2 * h);
    g.max += Vec3::Constant(2 * h);
    Eigen::Vector3i n = ((g.max - g.min) / h).array().ceil().cast<int>().cwiseMax(3);
    const long kMaxCells = 1L << 21;
    if (static_cast<long>(n.x()) * n.y() * n.z() > kMaxCells) continue;
    auto index = [&](const Eigen::Vector3i& c) { return (static_cast<long>(c.z()) * n.y() + c.y()) * n.x() + c.x(); };
    std::vector<signed char> state(static_cast<std::size_t>(n.x()) * n.y() * n.z(), -1);   // -1 unknown, 0 free, 1 blocked
    std::vector<Vec3> border;   // centres of the blocked cells met by the flood
    auto blocked = [&](const Eigen::Vector3i& c) {
      signed char& s = state[index(c)];
      if (s < 0) {
        Vec3 x = g.min + (c.cast<double>() + Vec3::Constant(0.5)) * h;
        s = 0;
        for (int b : P.st)
          if (point_box_distance(x, d.box[b]) <= thr && distance_to_mesh(d.off[b], d.tree[b], x) <= thr) {
            s = 1;
            break;
          }
        if (s == 1) border.push_back(x);
      }
      return s == 1;
    };
    Eigen::Vector3i start = ((p - g.min) / h).array().floor().cast<int>().cwiseMin(n.array() - 1).cwiseMax(0);
    if (blocked(start)) continue;   // a staying surface already lies deep in the part: prove nothing
    std::vector<char> seen(state.size(), 0);
    std::deque<Eigen::Vector3i> queue = {start};
    seen[index(start)] = 1;
    bool escaped = false;
    while (!queue.empty() && !escaped) {
      Eigen::Vector3i c = queue.front();
      queue.pop_front();
      for (int axis = 0; axis < 3 && !escaped; ++axis)
        for (int step : {-1, 1}) {
          Eigen::Vector3i e = c;
          e[axis] += step;
          if (e[axis] < 0 || e[axis] >= n[axis]) {
            escaped = true;   // the border lies outside every staying part: p's region reaches infinity
            break;
          }
          if (seen[index(e)] || blocked(e)) continue;
          seen[index(e)] = 1;
          queue.push_back(e);
        }
    }
    if (escaped) continue;
    // Every staying part that blocks some cell of the border (not only the first one tested) bounds the
    // region: the union of those parts seals it; the most cells first.
    std::vector<std::pair<long, int>> count;
    for (int b : P.st) {
      long k = 0;
      for (const Vec3& x : border)
        k += point_box_distance(x, d.box[b]) <= thr && distance_to_mesh(d.off[b], d.tree[b], x) <= thr;
      if (k > 0) count.push_back({-k, b});
    }
    std::sort(count.begin(), count.end());
    sealed = a;
    sealers.clear();
    for (const auto& [k, b] : count) sealers.push_back(b);
    return !sealers.empty();
  }
  return false;
}

}  // namespace asmplan::motion::detail
