// The contacts stage on meshes in memory (paper, 4.3): near pairs by boxes, the parts' triangle trees and
// containment probes, the per-pair analysis (pair.cpp) on worker threads, then the ContactSet in pair order.
// Overlaps no surface shows are found here too: a part wholly inside another, a duplicate by containment
// or by coincident surfaces.
#include "contacts/contacts.h"
#include "core/parallel.h"

#include "geom/broadphase.h"
#include "geom/inside.h"
#include "geom/overlap.h"
#include "core/error.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <string>

namespace asmplan {

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Containment: one part entirely inside another has no triangles near the other's, but overlaps.
bool box_inside(const Aabb& inner, const Aabb& outer) {
  return (inner.min.array() >= outer.min.array()).all() && (inner.max.array() <= outer.max.array()).all();
}
double box_overlap_depth(const Aabb& x, const Aabb& y) {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) best = std::min(best, std::min(x.max[k], y.max[k]) - std::max(x.min[k], y.min[k]));
  return std::max(best, 0.0);
}

void check_settings(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSettings& s) {
  if (!(s.tolerance > 0) || !std::isfinite(s.tolerance))
    throw InputError("contact tolerance must be a positive number, got " + std::to_string(s.tolerance));
  if (!(s.angle_tolerance_deg > 0 && s.angle_tolerance_deg < 90))
    throw InputError("angle tolerance must be in (0, 90) degrees, got " + std::to_string(s.angle_tolerance_deg));
  if (meshes.size() != a.parts.size())
    throw InputError("contacts: " + std::to_string(meshes.size()) + " meshes for " + std::to_string(a.parts.size()) +
                     " parts");
}

// The parts of the candidate pairs, their triangle trees and (for pairs whose boxes overlap deeply) their
// containment probes.
struct PartData {
  const std::vector<Mesh>& meshes;
  double tol;
  std::vector<Aabb> boxes;
  std::vector<std::pair<int, int>> candidates;
  std::vector<TriTree> trees;
  std::vector<char> closed;   // closed_mesh (geom/inside.h): only a closed part has an inside
  std::vector<char> probed;
  std::vector<SolidProbe> probes;
};

// The parts flagged in `used`, as indices.
std::vector<std::size_t> flagged(const std::vector<char>& used) {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < used.size(); ++k)
    if (used[k]) out.push_back(k);
  return out;
}

void build_trees_and_probes(PartData& P, int threads) {
  const auto& meshes = P.meshes;
  std::vector<char> used(meshes.size(), 0);
  for (auto [i, j] : P.candidates) used[i] = used[j] = 1;
  std::vector<std::size_t> to_build = flagged(used);
  P.trees.resize(meshes.size());
  P.closed.assign(meshes.size(), 0);
  parallel_for(to_build.size(), threads, [&](std::size_t k) {
    P.trees[to_build[k]] = build_tri_tree(meshes[to_build[k]]);
    P.closed[to_build[k]] = closed_mesh(meshes[to_build[k]]);
  });

  // Containment probes (overlap.h) of the parts in pairs whose boxes overlap by more than 2 tol: solids
  // that coincide (a duplicate) have surfaces that never cross, only containment sees their overlap.
  P.probed.assign(meshes.size(), 0);
  for (auto [i, j] : P.candidates)
    if (box_overlap_depth(P.boxes[i], P.boxes[j]) > 2 * P.tol) P.probed[i] = P.probed[j] = 1;
  std::vector<std::size_t> to_probe = flagged(P.probed);
  P.probes.resize(meshes.size());
  parallel_for(to_probe.size(), threads, [&](std::size_t k) {
    P.probes[to_probe[k]] = solid_probe(meshes[to_probe[k]], P.trees[to_probe[k]], P.tol);
  });
}

void drop_crossings(PairAnalysis& r) {
  r.patches.erase(std::remove_if(r.patches.begin(), r.patches.end(), [](const Patch& p) { return p.type != "face"; }),
                  r.patches.end());
}

// The outermost shell of a closed mesh: the connected piece (vertices welded by position) of the largest
// enclosed volume.
Mesh outer_shell(const Mesh& m) {
  std::map<std::array<double, 3>, std::uint32_t> pos;
  std::vector<std::uint32_t> id(m.vertices.size());
  for (std::size_t k = 0; k < m.vertices.size(); ++k)
    id[k] = pos.emplace(std::array<double, 3>{m.vertices[k].x(), m.vertices[k].y(), m.vertices[k].z()},
                        static_cast<std::uint32_t>(pos.size())).first->second;
  std::vector<std::uint32_t> up(pos.size());
  for (std::uint32_t k = 0; k < up.size(); ++k) up[k] = k;
  auto root = [&](std::uint32_t x) {
    while (up[x] != x) x = up[x] = up[up[x]];
    return x;
  };
  for (const auto& t : m.triangles)
    for (int k = 1; k < 3; ++k) up[root(id[t[k]])] = root(id[t[0]]);
  std::map<std::uint32_t, Mesh> pieces;
  for (const auto& t : m.triangles) pieces[root(id[t[0]])].triangles.push_back(t);
  const Mesh* best = nullptr;
  double most = 0;
  for (auto& [r, piece] : pieces) {
    piece.vertices = m.vertices;
    double v = std::fabs(signed_volume(piece));
    if (!best || v > most) best = &piece, most = v;
  }
  return best ? *best : Mesh{};
}

// No triangles within tol: one part may still lie wholly inside the other, if that one is closed (nothing is
// inside a surface: a peg under a cover of five faces is not in it).
void whole_inside(const PartData& P, int i, int j, PairAnalysis& r) {
  const auto& meshes = P.meshes;
  int inner = -1, outer = -1;
  if (box_inside(P.boxes[i], P.boxes[j])) inner = i, outer = j;
  else if (box_inside(P.boxes[j], P.boxes[i])) inner = j, outer = i;
  if (inner >= 0 && P.closed[outer] && !meshes[inner].vertices.empty() &&
      point_inside(meshes[outer], P.trees[outer], meshes[inner].vertices.front())) {
    r.interferes = true;
    r.depth = box_overlap_depth(P.boxes[i], P.boxes[j]);
    r.at = meshes[inner].vertices.front();
  }
}

// A point of closed mesh m just inside it: its largest triangle's centroid moved by tol / 2 to the side
// that is inside; false when neither side is.
bool point_just_inside(const Mesh& m, const TriTree& t, double tol, Vec3& out) {
  std::size_t best = 0;
  double most = -1;
  for (std::size_t k = 0; k < m.triangles.size(); ++k) {
    const auto& f = m.triangles[k];
    double a = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).norm();
    if (a > most) most = a, best = k;
  }
  if (!(most > 0)) return false;
  const auto& f = m.triangles[best];
  Vec3 n = (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).normalized();
  Vec3 c = (m.vertices[f[0]] + m.vertices[f[1]] + m.vertices[f[2]]) / 3.0;
  for (double s : {-0.5, 0.5})
    if (point_inside(m, t, c + s * tol * n)) return out = c + s * tol * n, true;
  return false;
}

// Not overlapping: one closed part may lie in a closed void of another (inside its outer shell, not in its
// material): moulded in (the void is its shape), or sealed in a case. Nothing takes it out (r.sealed).
void in_void(const PartData& P, int i, int j, PairAnalysis& r) {
  const auto& meshes = P.meshes;
  int inner = -1, outer = -1;
  if (box_inside(P.boxes[i], P.boxes[j])) inner = i, outer = j;
  else if (box_inside(P.boxes[j], P.boxes[i])) inner = j, outer = i;
  Vec3 p;
  if (inner < 0 || !P.closed[outer] || !P.closed[inner] || !point_just_inside(meshes[inner], P.trees[inner], P.tol, p) ||
      point_inside(meshes[outer], P.trees[outer], p))
    return;
  Mesh shell = outer_shell(meshes[outer]);
  if (shell.triangles.size() == meshes[outer].triangles.size() || !point_inside(shell, build_tri_tree(shell), p)) return;
  r.interferes = true;
  r.depth = 0;
  r.at = p;
  r.sealed = inner == i ? 0 : 1;
}

// Overlap by containment: a probe point of one part more than tol inside the other's material. The
// crossing contacts of such a pair are not contacts (as for any interference): face patches are kept.
void containment(const PartData& P, int i, int j, PairAnalysis& r) {
  Vec3 at;
  double depth = 0;
  if (!probe_in_material(P.probes[i], P.probes[j], P.meshes[j], P.trees[j], P.tol, &at, &depth) &&
      !probe_in_material(P.probes[j], P.probes[i], P.meshes[i], P.trees[i], P.tol, &at, &depth))
    return;
  r.interferes = true;
  r.depth = std::max(r.depth, depth);
  r.at = at;
  drop_crossings(r);
}

// Coincident surfaces of the same orientation over most of the smaller part's surface: the parts are one
// solid twice, even one too thin for an interior probe (a shim and its copy).
void coplanar(const PartData& P, int i, int j, PairAnalysis& r) {
  if (!(r.coplanar_area > 0.5 * std::min(surface_area(P.meshes[i]), surface_area(P.meshes[j])))) return;
  r.interferes = true;
  r.depth = std::max(r.depth, box_overlap_depth(P.boxes[i], P.boxes[j]));
  r.at = r.coplanar_at;
  drop_crossings(r);
}

// One candidate pair: its analysis, then the overlaps that no surface shows.
PairAnalysis settle_pair(const PartData& P, int i, int j, double angle_tolerance_deg) {
  PairAnalysis r = analyze_pair(P.meshes[i], P.trees[i], P.meshes[j], P.trees[j], P.tol, angle_tolerance_deg,
                                P.closed[i], P.closed[j]);
  if (!r.near && !r.interferes) whole_inside(P, i, j, r);
  if (!r.interferes && P.probed[i] && P.probed[j]) containment(P, i, j, r);
  if (!r.interferes) coplanar(P, i, j, r);
  if (!r.interferes) in_void(P, i, j, r);
  return r;
}

// Every candidate pair on s.threads threads, with progress lines.
std::vector<PairAnalysis> analyze_candidates(const PartData& P, const ContactSettings& s) {
  const auto& candidates = P.candidates;
  std::vector<PairAnalysis> results(candidates.size());
  std::atomic<std::size_t> done{0};
  std::mutex progress_mutex;
  auto last_report = Clock::now();
  parallel_for(candidates.size(), s.threads, [&](std::size_t k) {
    auto [i, j] = candidates[k];
    results[k] = settle_pair(P, i, j, s.angle_tolerance_deg);
    std::size_t n = ++done;
    if (s.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (since(last_report) >= 1.0 || n == candidates.size()) {
        last_report = Clock::now();
        s.progress("pairs " + std::to_string(n) + "/" + std::to_string(candidates.size()));
      }
    }
  });
  return results;
}

// The ContactSet of the analysed pairs, in candidate order.
ContactSet contact_set(const Assembly& a, const PartData& P, const ContactSettings& s,
                       std::vector<PairAnalysis>& results, ContactStats& stats) {
  const double tol = P.tol;
  ContactSet cs;
  cs.tolerance = tol;
  cs.interference_policy = s.interference;
  for (std::size_t k = 0; k < P.candidates.size(); ++k) {
    auto [i, j] = P.candidates[k];
    PairAnalysis& r = results[k];
    stats.triangle_pairs += r.triangle_pairs;
    if (r.near || r.interferes) ++stats.near_pairs;
    if (!r.patches.empty()) {
      ContactPair p;
      p.a = i;
      p.b = j;
      p.a_name = a.parts[i].name;
      p.b_name = a.parts[j].name;
      p.patches = std::move(r.patches);
      cs.pairs.push_back(std::move(p));
    }
    if (r.interferes) {
      Interference x;
      x.a = i;
      x.b = j;
      x.a_name = a.parts[i].name;
      x.b_name = a.parts[j].name;
      x.depth = r.depth;
      x.at = r.at;
      if (r.sealed >= 0) x.sealed = r.sealed == 0 ? i : j;
      x.coincident = coincident_solids(P.boxes[i], P.boxes[j],
                                       P.probed[i] ? P.probes[i].volume : signed_volume(P.meshes[i]),
                                       P.probed[j] ? P.probes[j].volume : signed_volume(P.meshes[j]), tol);
      cs.interferences.push_back(x);
    }
  }
  return cs;
}

}  // namespace

ContactSet find_contacts(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSettings& s,
                         ContactStats* stats_out) {
  check_settings(a, meshes, s);
  ContactStats stats;
  PartData P{meshes, s.tolerance, std::vector<Aabb>(meshes.size()), {}, {}, {}, {}, {}};
  auto t0 = Clock::now();
  for (std::size_t k = 0; k < meshes.size(); ++k) P.boxes[k] = bounds(meshes[k]);
  P.candidates = broadphase_near_pairs(P.boxes, P.tol);
  stats.candidate_pairs = P.candidates.size();
  stats.seconds_broadphase = since(t0);

  t0 = Clock::now();
  build_trees_and_probes(P, s.threads);
  stats.seconds_trees = since(t0);

  t0 = Clock::now();
  std::vector<PairAnalysis> results = analyze_candidates(P, s);
  stats.seconds_pairs = since(t0);

  ContactSet cs = contact_set(a, P, s, results, stats);
  find_insertions(meshes, P.boxes, P.tol, s.threads, cs);
  if (stats_out) *stats_out = stats;
  return cs;
}

}  // namespace asmplan
