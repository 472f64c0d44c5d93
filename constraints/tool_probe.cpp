// Tool access F(S) (paper, 8.2): a tool option's probes at its swing angles and on its ways in, the clear
// and obstructed tests over a subassembly S, and the bounds of what the tool may reach.
#include "constraints/internal.h"

#include <algorithm>
#include <cmath>

namespace asmplan::constraints::detail {
namespace {

// Per swing angle, whether a gripping tool (engage.mode "grip") opens wide enough for its target: its jaws,
// which close on the target, do not overlap it at the pose. Other tools may touch their target (a bit in a
// recess): every angle passes.
std::vector<char> grip_fits(const ToolOption& o, bool round) {
  const int angles = round ? 1 : kAngles;
  std::vector<char> opens(angles, 1);
  if (o.tool->engage.mode != "grip" || o.owner < 0) return opens;
  ToolProbe self(*o.cache, *o.tool, round ? std::vector<ToolPose>{o.pose} : swing_poses(o.pose, kAngles, kAngleStep),
                 o.margin, {o.owner});
  for (int a = 0; a < angles; ++a) opens[a] = !self.hits(a, 0);
  return opens;
}

// The option's probes (once). Candidates are the parts within reach of any angle and way, nearest to the
// pose first (an obstruction is most often next to the target). With a swing of one angle and a way in,
// the tool's own test is implied: a way's envelope contains the tool at its pose (approach_envelope
// extends each primitive), so a clear way is a clear pose, and the least obstructed way names every
// obstruction of the pose too.
ToolProbes& prepare(const ToolOption& o) {
  if (o.probes) return *o.probes;
  o.probes = std::make_shared<ToolProbes>();
  ToolProbes& P = *o.probes;
  const Tool& tool = *o.tool;
  GeometryCache& cache = *o.cache;
  const double reach = cache.product_box().diagonal() + tool.box.diagonal() + 1;
  std::vector<Tool> ways;
  for (const auto& u : tool.engage.approach) ways.push_back(approach_envelope(tool, u, reach));
  Aabb reach_box;
  for (int a = 0; a < kAngles; ++a) {
    reach_box.extend(tool_bounds(tool, o.pose.turned(a * kAngleStep), o.margin));
    for (const auto& w : ways) reach_box.extend(tool_bounds(w, o.pose.turned(a * kAngleStep), o.margin));
  }
  // The fastener the option drives is among the targets of every query (try_direction, hold_heads), which
  // ignore what the tool does to targets: it is no candidate.
  std::vector<std::pair<double, int>> near;
  for (std::size_t k = 0; k < cache.meshes().size(); ++k) {
    const Aabb& b = cache.box(static_cast<int>(k));
    if (static_cast<int>(k) == o.owner || !b.overlaps(reach_box)) continue;
    Vec3 gap = (b.min - o.pose.origin).cwiseMax(o.pose.origin - b.max).cwiseMax(Vec3::Zero());
    near.push_back({gap.norm(), static_cast<int>(k)});
  }
  std::sort(near.begin(), near.end());
  std::vector<int> candidates;
  for (const auto& [d, k] : near) candidates.push_back(k);
  const bool round = tool_is_axisymmetric(tool);
  P.angles = round ? 1 : kAngles;
  P.window = round || tool.engage.swing_deg <= 0
                 ? 1
                 : std::min(kAngles, static_cast<int>(std::ceil(tool.engage.swing_deg / kAngleStep - 1e-9)) + 1);
  for (std::size_t w = 0; w < ways.size(); ++w) {
    const bool round_way = round && tool.engage.approach[w].isApprox(Vec3::UnitZ());
    P.ways.emplace_back(cache, ways[w], swing_poses(o.pose, round_way ? 1 : kAngles, kAngleStep), o.margin, candidates);
  }
  P.by_ways = P.window == 1 && !P.ways.empty();
  P.opens = grip_fits(o, round);
  if (!P.by_ways)
    P.swing = std::make_unique<ToolProbe>(cache, tool, round ? std::vector<ToolPose>{o.pose} : swing_poses(o.pose, kAngles, kAngleStep),
                                          o.margin, candidates);
  return P;
}

// No part of S outside the targets collides with the probe at pose a: the known hits first, then the
// untested parts in the probe's order, up to the first hit.
bool probe_clear(ToolProbe& p, int a, const std::vector<char>& in_s, const std::vector<char>& in_t) {
  const auto& cand = p.candidates();
  auto outside = [&](std::size_t c) { return in_s[cand[c]] && !in_t[cand[c]]; };
  for (std::size_t c = 0; c < cand.size(); ++c)
    if (p.known(a, c) == 1 && outside(c)) return false;
  for (std::size_t c = 0; c < cand.size(); ++c)
    if (p.known(a, c) < 0 && outside(c) && p.hits(a, c)) return false;
  return true;
}

// The parts of S outside the targets that the probe at pose a collides with (every part tested).
std::vector<int> probe_blockers(ToolProbe& p, int a, const std::vector<char>& in_s, const std::vector<char>& in_t) {
  std::vector<int> out;
  for (int j : p.blockers(a))
    if (in_s[j] && !in_t[j]) out.push_back(j);
  return out;
}

// The parts of the least obstructed swing (its angles and its least obstructed way in), the first on ties.
std::vector<int> least_obstructed(ToolProbes& P, const std::vector<char>& in_s, const std::vector<char>& in_t, int owner) {
  const int n = P.angles, w = std::min(P.window, n);
  std::vector<int> best;
  bool have = false;
  for (int a0 = 0; a0 < n; ++a0) {
    std::vector<int> s;
    for (int k = 0; k < w; ++k)
      if (!P.opens[(a0 + k) % n]) s.push_back(owner);   // the target itself (grip_fits)
    if (P.swing)
      for (int k = 0; k < w; ++k)
        for (int j : probe_blockers(*P.swing, (a0 + k) % n, in_s, in_t)) s.push_back(j);
    std::vector<int> least;   // the least obstructed way in at a0 (none when one is clear)
    bool have_way = false;
    for (auto& way : P.ways) {
      std::vector<int> sw = probe_blockers(way, a0 % way.poses(), in_s, in_t);
      if (sw.empty()) { least.clear(); break; }
      if (!have_way || sw.size() < least.size()) { least = sw; have_way = true; }
    }
    s.insert(s.end(), least.begin(), least.end());
    s = sorted_unique(s);
    if (!have || s.size() < best.size()) { best = s; have = true; }
  }
  return best;
}

}  // namespace

// F(S): some start angle from which the whole swing collides with no part of S outside the targets, and
// the tool gets to the pose at that angle along one of its ways in. On failure `obstructing` gets the
// parts of the least obstructed swing.
bool feasible(const ToolOption& o, const std::vector<char>& in_s, const std::vector<char>& in_t,
              std::vector<int>* obstructing) {
  ToolProbes& P = prepare(o);
  const int n = P.angles, w = std::min(P.window, n);
  for (int a0 = 0; a0 < n; ++a0) {
    bool ok = true;
    for (int k = 0; k < w && ok; ++k) ok = P.opens[(a0 + k) % n];
    if (P.swing)
      for (int k = 0; k < w && ok; ++k) ok = probe_clear(*P.swing, (a0 + k) % n, in_s, in_t);
    if (!ok) continue;
    bool way_in = P.ways.empty();
    for (std::size_t k = 0; k < P.ways.size() && !way_in; ++k)
      way_in = probe_clear(P.ways[k], a0 % P.ways[k].poses(), in_s, in_t);
    if (way_in) return true;
  }
  if (obstructing) *obstructing = least_obstructed(P, in_s, in_t, o.owner);
  return false;
}

ToolOption make_option(GeometryCache& cache, const Tool& tool, const ToolPose& pose, double margin, int owner) {
  ToolOption o;
  o.owner = owner;
  o.tool = &tool;
  o.pose = pose;
  o.margin = margin;
  o.cache = &cache;
  return o;
}

// Bounds of everything a tool option may collide with, at any swing angle and on any way in (a superset of
// prepare()'s candidates, without placing the tool): the tool turning about its axis stays in the cylinder
// round that axis through its box's farthest corner; a way in along z lengthens it beyond the product, any
// other way sweeps that far round the axis.
Aabb reach_bounds(const ToolOption& o) {
  const Tool& t = *o.tool;
  const double grow = o.margin + t.engage.clearance;
  const double far = o.cache->product_box().diagonal() + t.box.diagonal() + 1;
  double r = 0;
  for (int c = 0; c < 4; ++c)
    r = std::max(r, std::hypot(c & 1 ? t.box.max.x() : t.box.min.x(), c & 2 ? t.box.max.y() : t.box.min.y()));
  double z0 = t.box.min.z(), z1 = t.box.max.z();
  for (const auto& u : t.engage.approach) {
    if (u.isApprox(Vec3::UnitZ())) z1 = std::max(z1, t.box.max.z() + far);
    else { r = std::max(r, far); z0 = std::min(z0, t.box.min.z() - far); z1 = std::max(z1, t.box.max.z() + far); }
  }
  r += grow;
  const Vec3 a = o.pose.origin + (z0 - grow) * o.pose.z, b = o.pose.origin + (z1 + grow) * o.pose.z;
  Vec3 e;
  for (int i = 0; i < 3; ++i) e[i] = r * std::sqrt(std::max(0.0, 1 - o.pose.z[i] * o.pose.z[i]));
  Aabb box;
  box.extend(a - e);
  box.extend(a + e);
  box.extend(b - e);
  box.extend(b + e);
  return box;
}

}  // namespace asmplan::constraints::detail
