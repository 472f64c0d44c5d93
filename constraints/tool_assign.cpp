// The fasteners' tools (paper, 8.2): the manifest's tool uses, a tool declared, matched by head and size,
// else generic, and its pose at each end a fastener may leave by.
#include "constraints/internal.h"

#include <limits>

namespace asmplan::constraints::detail {
namespace {

// Tool pose at the end of the fastener along `r`: on its axis, at its extreme vertex along r. A square
// nut's wrench lies along its longest side (the principal axis of least inertia), so that at angle 0 its
// jaws straddle the narrow flats.
ToolPose pose_at_end(const Mesh& m, const FastenerShape& s, const Vec3& r) {
  double t = -std::numeric_limits<double>::infinity();
  for (const auto& v : m.vertices) t = std::max(t, (v - s.center).dot(r));
  ToolPose p;
  p.origin = s.center + t * r;
  p.z = r;
  p.x = r.unitOrthogonal();
  if (s.head == "square") {
    Vec3 lx = s.inertia.axes.col(0) - s.inertia.axes.col(0).dot(r) * r;
    if (lx.norm() > 0.5) p.x = lx.normalized();
  }
  return p;
}

// The generic tool of a fastener whose head no tool of the library drives: the envelope of its family
// (a screwdriver for headed screws, a socket wrench for bolts and nuts, a hand for headless ones) in the
// size nearest to the fastener's, named e.g. "generic-screwdriver-M4"; a bit reaches 0.3 x the size into
// the head.
const Tool* generic_tool(Builder& B, const FastenerInfo& f) {
  std::string word = fastener_word(B.ctx->names[f.part]);
  std::string family = "phillips", label = "screwdriver";
  if (word == "bolt" || word == "nut" || word == "locknut" || word == "hexnut" || word == "wingnut" ||
      (word.empty() && f.shape.ring)) { family = "socket_wrench"; label = "socket"; }
  else if (!f.driven && !f.shape.has_head && !f.shape.ring && word != "screw" && word != "woodscrew") { family = "human_hand"; label = "hand"; }
  const Tool* best = nullptr;
  double best_err = 0;
  for (const auto& t : B.library.tools) {
    if (t.family != family) continue;
    double err = std::numeric_limits<double>::infinity();
    for (double x : t.fits) err = std::min(err, std::abs(x - f.size));
    if (t.fits_max >= t.fits_min) err = f.size < t.fits_min ? t.fits_min - f.size : f.size > t.fits_max ? f.size - t.fits_max : 0;
    if (!best || err < best_err) { best = &t; best_err = err; }
  }
  if (!best) return nullptr;
  Tool g = *best;
  // Its bit engages at most 0.3 x the size deep: the recess of an unknown head may be shallow.
  if (g.engage.mode == "recess") {
    const double floor_z = -std::min(g.engage.depth, 0.3 * f.size);
    g.engage.depth = -floor_z;
    for (auto& pr : g.geometry) {
      pr.from.z() = std::max(pr.from.z(), floor_z);
      pr.to.z() = std::max(pr.to.z(), floor_z);
      pr.min.z() = std::max(pr.min.z(), floor_z);
    }
    g.box.min.z() = std::max(g.box.min.z(), floor_z);
  }
  // Never wider than the head (or the headless screw) it drives: a bit that fits the head fits the
  // counterbore made for it, or the hole of a flush headless screw.
  if (g.engage.mode == "recess" && f.shape.max_radius > 0) {
    const double cap = 0.9 * f.shape.max_radius;
    for (auto& pr : g.geometry)
      if (pr.shape == "cylinder" && std::min(pr.from.z(), pr.to.z()) < 0) pr.radius = std::min(pr.radius, cap);   // the bit
  }
  g.name = "generic-" + label + "-M" + fmt("%.4g", snap(f.size));
  g.title = "generic " + label + " for size " + fmt("%.4g", snap(f.size)) + " mm (head not recognised; envelope of " + best->name + ")";
  B.ctx->generic.push_back(std::move(g));
  return &B.ctx->generic.back();
}

// How far the end of part p at `pose` (its engagement point, pose.z pointing away from it) stands proud of
// what it touches: the engagement point's height above the highest point of p's contact patches with other
// parts (a pin's head above the flange it sits on); infinity when p touches nothing. Contacts with other
// fasteners do not seat it (a nut's hole on its bolt's shank runs the nut's whole height).
double standing_proud(const Builder& B, int p, const ToolPose& pose) {
  double seat = -std::numeric_limits<double>::infinity();
  for (const auto& pr : B.contacts.pairs)
    if ((pr.a == p || pr.b == p) && !B.is_fastener[pr.a == p ? pr.b : pr.a])
      for (const auto& patch : pr.patches)
        for (const auto& q : patch.points) seat = std::max(seat, (q - pose.origin).dot(pose.z));
  return -seat;
}

// A gripping tool (pliers, hand, gripper: engage.mode "grip") or a wrench's jaws ("jaw") close on what
// stands proud of the seat: they reach down no further than that (a wrench on a 3 mm nut engages 3 mm), so
// the tool is raised along its axis until its lowest point is clear of the seat (by the contact tolerance
// its primitives are grown by, and as much again). A target standing less than a millimetre proud cannot
// be gripped: the pose stays, and the jaws collide with the seat.
ToolPose grip_pose(const Tool& t, ToolPose pose, double proud, double tol) {
  const double reach = -t.box.min.z();   // how far the tool reaches below its engagement point
  const double depth = proud - 2 * tol;  // how far it may reach
  if ((t.engage.mode == "grip" || t.engage.mode == "jaw") && depth >= 1.0 && depth < reach)
    pose.origin += (reach - depth) * pose.z;
  return pose;
}

}  // namespace

// Tool uses of the manifest: on a fastener they name its tool, otherwise they are post-tools on parts,
// placed on the largest contact patch between the targets (approaching along its normal from the up
// side), or on top of a single target along `up`.
void declared_tool_uses(Builder& B, ndbg::Hooks& hooks) {
  for (std::size_t k = 0; k < B.a.tools.size(); ++k) {
    const auto& u = B.a.tools[k];
    std::string rule = "tools[" + std::to_string(k) + "] (" + u.tool + ")";
    const Tool* t = B.tool_named(u.tool, rule);
    if (u.targets.empty()) throw InputError(where_rules() + rule + ": a tool use needs targets");
    std::vector<int> targets;
    for (const auto& name : u.targets) targets.push_back(B.part_id(name, rule + ".targets"));
    targets = sorted_unique(targets);
    bool on_fastener = false;
    for (int p : targets)
      if (B.ctx->fastener_of[p] >= 0) { B.tool_for_fastener.emplace(p, t); on_fastener = true; }
    if (on_fastener) continue;
    DeclaredUse use;
    use.tool = t;
    use.targets = targets;
    ToolPose pose;
    const Patch* best = nullptr;
    for (const auto& pr : B.contacts.pairs)
      if (contains(targets, pr.a) && contains(targets, pr.b))
        for (const auto& patch : pr.patches)
          if (!patch.points.empty() && (!best || patch.area > best->area)) best = &patch;
    if (best) {
      Vec3 c = Vec3::Zero();
      for (const auto& q : best->points) c += q;
      pose.origin = c / static_cast<double>(best->points.size());
      pose.z = best->normal.dot(B.a.up) >= 0 ? best->normal : Vec3(-best->normal);
    } else {
      Aabb b;
      for (int p : targets) b.extend(B.ctx->cache->box(p));
      Vec3 up = B.a.up.normalized();
      pose.z = up;
      pose.origin = b.center() + up * (0.5 * std::abs(b.size().dot(up)));
    }
    pose.x = pose.z.unitOrthogonal();
    use.option = make_option(*B.ctx->cache, *t, pose, B.tol);
    B.ctx->uses.push_back(std::move(use));
    hooks.tool_uses.push_back({t->name, targets});
  }
}

// Tools of the fasteners (declared, named by a tool use, matched, else generic) and, at each end the
// fastener may leave by, its path (less what it is inserted into, along its axis) and tool poses.
void fastener_tools(Builder& B) {
  for (auto& f : B.ctx->fasteners) {
    const Part& part = B.a.parts[f.part];
    const FastenerDecl* d = B.declared(f.part);
    if (d && !d->tool.empty()) f.tools.push_back(B.tool_named(d->tool, "fasteners (" + part.name + ").tool"));
    else if (B.tool_for_fastener.count(f.part)) f.tools.push_back(B.tool_for_fastener[f.part]);
    else {
      // A square nut's wrench is sized across its flats, not by its thread.
      auto m = match_tools(B.library, f.head, f.head == "square" && f.shape.across_flats > 0 ? f.shape.across_flats : f.size);
      if (static_cast<int>(m.size()) > B.opt.max_tools_per_fastener) m.resize(B.opt.max_tools_per_fastener);
      f.tools = m;
      std::string head = f.head.empty() ? "an unrecognised head" : "head type \"" + f.head + "\"";
      if (m.empty()) {
        if (const Tool* g = generic_tool(B, f)) {
          f.tools.push_back(g);
          f.generic_tool = true;
          B.warnings.push_back("fastener \"" + part.name + "\": no tool of the library drives " + head + " of size " +
                               fmt("%.4g", snap(f.size)) + " mm: its access is checked with " + g->name + " (head not recognised)");
        } else {
          B.warnings.push_back("fastener \"" + part.name + "\": no tool of the library drives " + head + " of size " +
                               fmt("%.4g", snap(f.size)) + " mm: it is placed without a tool check");
        }
      }
    }
    for (const auto& [dir, swept] : B.directions(f.part)) {
      DirOption o;
      o.removal = dir;
      o.path = B.blockers(f.part, dir, swept, f.inserted);
      ToolPose pose = pose_at_end(B.meshes[f.part], f.shape, dir);
      const double proud = standing_proud(B, f.part, pose);
      for (const Tool* t : f.tools) o.tools.push_back(make_option(*B.ctx->cache, *t, grip_pose(*t, pose, proud, B.tol), B.tol, f.part));
      f.dirs.push_back(std::move(o));
    }
    if (!f.tools.empty() && f.found_by != "manifest") {
      f.why += "; head " + (f.head.empty() ? std::string("not recognised") : f.head) + ", size " + fmt("%.4g", snap(f.size)) + " mm -> tools";
      for (const Tool* t : f.tools) f.why += " " + t->name;
    }
  }
}

}  // namespace asmplan::constraints::detail
