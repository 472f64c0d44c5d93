// Replays plan.json (see verify.h): rebuilds the subassemblies step by step from the tree's leaves, checks
// that every step joins two existing subassemblies, then sweeps each step's moving set along its removal
// direction against its base, pair by pair (paper, 2; the extended check of DESIGN.md); rotation and path
// steps (issue 12) are replayed along their densified paths with the injected collision check.
#include "ndbg/verify.h"
#include "ndbg/ndbg.h"
#include "core/io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

namespace asmplan::ndbg {

namespace {
void leaves(const TreeNode& n, std::vector<std::vector<std::string>>& out) {
  if (n.children.empty()) {
    if (!n.parts.empty()) out.push_back(n.parts);
    return;
  }
  for (const auto& c : n.children) leaves(c, out);
}
}  // namespace

// Pieces of each segment: a turning one, its largest point displacement (translation + turn x radius) over
// tolerance / 2; a straight one (no turn), one piece.
std::vector<double> pieces_of(const std::vector<Pose>& path, double radius, double tolerance) {
  std::vector<double> out;
  double step = 0.5 * tolerance;
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    double turn = path[k].rotation.angularDistance(path[k + 1].rotation);
    if (turn < 1e-12) {   // a straight leg: passed whole, swept exactly like a translation step
      out.push_back(1.0);
      continue;
    }
    double move = (path[k + 1].translation - path[k].translation).norm() + turn * radius;
    out.push_back(step > 0 ? std::clamp(std::ceil(move / step), 1.0, 1e12) : 1.0);
  }
  return out;
}

std::vector<Pose> densified(const std::vector<Pose>& path, double radius, double tolerance, std::size_t max_poses) {
  if (path.size() < 2) return path;
  std::vector<double> pieces = pieces_of(path, radius, tolerance);
  double total = 0;
  for (double n : pieces) total += n;
  double cap = std::max<double>(static_cast<double>(max_poses), static_cast<double>(path.size()));
  double scale = total + 1 > cap ? (cap - 1) / total : 1.0;
  std::vector<Pose> out = {path.front()};
  for (std::size_t k = 0; k + 1 < path.size(); ++k) {
    int n = std::max(1, static_cast<int>(std::floor(pieces[k] * scale)));
    for (int j = 1; j < n; ++j) {
      double s = static_cast<double>(j) / n;
      Pose p;
      p.translation = (1 - s) * path[k].translation + s * path[k + 1].translation;
      p.rotation = path[k].rotation.slerp(s, path[k + 1].rotation).normalized();
      out.push_back(p);
    }
    out.push_back(path[k + 1]);
  }
  return out;
}

namespace {
// Moving and staying parts of a step that overlap where they stand (MotionReplay::overlap): no motion of
// the step separates them. True when some pair does (each is reported).
template <class Bad>
bool overlapping(const std::string& where, const std::vector<std::string>& moving, const std::vector<std::string>& base,
                 const std::map<std::string, int>& id, const MotionReplay& motion, Bad& bad) {
  if (!motion.overlap) return false;
  bool any = false;
  for (const auto& a : moving)
    for (const auto& b : base) {
      Vec3 at = Vec3::Zero();
      if (!id.count(a) || !id.count(b) || !motion.overlap(id.at(a), id.at(b), at)) continue;
      char buf[128];
      std::snprintf(buf, sizeof buf, " at (%.4g, %.4g, %.4g)", at.x(), at.y(), at.z());
      bad(where + ": " + a + " overlaps " + b + " where they stand (solids that coincide or interpenetrate deeper "
                  "than the tolerance" + buf + "): no motion separates them");
      any = true;
    }
  return any;
}

// A rotation or path step, in disassembly order: its moving set leaves along the path reversed, checked
// against its base with MotionReplay::collisions on the densified path.
template <class Bad>
void replay_path(const Step& st, const std::map<std::string, int>& id, const MotionReplay& motion, VerifyReport& r,
                 Bad& bad) {
  std::string where = "step " + std::to_string(st.index);
  if (!motion.collisions) {
    bad(where + ": motion \"" + st.motion + "\" cannot be replayed (no path collision check)");
    return;
  }
  if (st.path.size() < 2) {
    bad(where + ": motion \"" + st.motion + "\" has " + std::to_string(st.path.size()) + " poses (at least 2)");
    return;
  }
  std::vector<int> moving, staying;
  double radius = 0;
  for (const auto& a : st.moving) {
    auto it = id.find(a);
    if (it == id.end()) continue;
    moving.push_back(it->second);
    if (it->second < static_cast<int>(motion.boxes.size()) && !motion.boxes[it->second].empty()) {
      const Aabb& b = motion.boxes[it->second];
      for (int c = 0; c < 8; ++c)
        radius = std::max(radius, Vec3(c & 1 ? b.max.x() : b.min.x(), c & 2 ? b.max.y() : b.min.y(),
                                       c & 4 ? b.max.z() : b.min.z()).norm());
    }
  }
  for (const auto& b : st.base)
    if (id.count(b)) staying.push_back(id.at(b));
  std::sort(moving.begin(), moving.end());
  std::sort(staying.begin(), staying.end());
  std::vector<Pose> dense = densified(st.path, radius, motion.tolerance);
  double needed = 1;
  for (double n : pieces_of(st.path, radius, motion.tolerance)) needed += n;
  if (static_cast<double>(dense.size()) < needed)
    r.notes.push_back(where + ": replayed at " + std::to_string(dense.size()) + " poses, coarser than tolerance / 2 (" +
                      fmt("%.0f", needed) + " needed)");
  r.path_poses += static_cast<long>(dense.size());
  ++r.steps_checked;
  auto name_of = [&](int k) {
    for (const auto& [name, i] : id)
      if (i == k) return name;
    return std::string("?");
  };
  for (auto [i, j] : motion.collisions(moving, staying, dense)) {
    std::string a = name_of(i), b = name_of(j);
    bad(where + ": " + a + ", moved along its " + st.motion + " path (" + std::to_string(st.path.size()) +
        " poses), hits " + b);
  }
}
}  // namespace

VerifyReport verify_plan(const Plan& plan, const std::vector<std::string>& part_names, const PairSweep& sweep,
                         const MotionReplay& motion) {
  VerifyReport r;
  std::map<std::string, int> id;
  for (std::size_t k = 0; k < part_names.size(); ++k) id[part_names[k]] = static_cast<int>(k);
  int replaying = 0;   // the step whose motion is being replayed, if any
  auto bad = [&](const std::string& s) {
    r.violations.push_back(s);
    if (replaying > 0) r.colliding.emplace(replaying, s);
  };

  // Subassemblies before the first step: the tree's leaves (joined units), else single parts.
  std::vector<std::vector<std::string>> lv;
  leaves(plan.tree, lv);
  std::map<std::string, int> group_of;   // part -> current subassembly id
  std::map<int, std::set<std::string>> groups;
  int next = 0;
  for (const auto& l : lv) {
    for (const auto& p : l) {
      if (!id.count(p)) bad("tree: unknown part \"" + p + "\"");
      else if (group_of.count(p)) bad("tree: part \"" + p + "\" is in two leaves");
      else {
        group_of[p] = next;
        groups[next].insert(p);
      }
    }
    ++next;
  }
  for (const auto& p : part_names)
    if (!group_of.count(p)) {
      group_of[p] = next;
      groups[next++].insert(p);
    }

  // Assembly order: each step must join two whole subassemblies.
  for (const auto& st : plan.steps) {
    std::string where = "step " + std::to_string(st.index);
    bool ok = !st.moving.empty() && !st.base.empty();
    if (!ok) bad(where + ": empty moving or base set");
    std::set<int> gm, gb;
    for (const auto& p : st.moving) {
      if (!id.count(p)) { bad(where + ": unknown part \"" + p + "\""); ok = false; continue; }
      gm.insert(group_of[p]);
    }
    for (const auto& p : st.base) {
      if (!id.count(p)) { bad(where + ": unknown part \"" + p + "\""); ok = false; continue; }
      gb.insert(group_of[p]);
    }
    if (!ok) continue;
    auto whole = [&](const std::set<int>& g, const std::vector<std::string>& list) {
      return g.size() == 1 && groups[*g.begin()].size() == list.size();
    };
    if (!whole(gm, st.moving)) { bad(where + ": the moving set is not one subassembly built by earlier steps"); continue; }
    if (!whole(gb, st.base)) { bad(where + ": the base set is not one subassembly built by earlier steps"); continue; }
    if (*gm.begin() == *gb.begin()) { bad(where + ": moving and base overlap"); continue; }
    int keep = *gb.begin(), drop = *gm.begin();
    for (const auto& p : groups[drop]) {
      groups[keep].insert(p);
      group_of[p] = keep;
    }
    groups.erase(drop);
  }
  if (plan.status == "complete" && groups.size() != 1)
    bad("the plan says complete but its steps leave " + std::to_string(groups.size()) + " separate subassemblies");

  // Disassembly order: sweep each step's moving set along its removal direction against its base.
  for (auto it = plan.steps.rbegin(); it != plan.steps.rend(); ++it) {
    const Step& st = *it;
    std::string where = "step " + std::to_string(st.index);
    replaying = st.index;
    double len = st.insert_direction.norm();
    if (!(len > 1e-9) || !std::isfinite(len)) { bad(where + ": insert_direction is not a direction"); continue; }
    if (overlapping(where, st.moving, st.base, id, motion, bad)) {
      ++r.steps_checked;
      continue;
    }
    if (st.motion != "translation") {
      replay_path(st, id, motion, r, bad);
      continue;
    }
    Vec3 removal = -st.insert_direction / len;
    ++r.steps_checked;
    for (const auto& a : st.moving) {
      if (!id.count(a)) continue;
      for (const auto& b : st.base) {
        if (!id.count(b)) continue;
        double dist = 0;
        Vec3 at = Vec3::Zero();
        ++r.pair_sweeps;
        if (sweep(id[a], id[b], removal, dist, at)) {
          char buf[160];
          std::snprintf(buf, sizeof buf, " after %.4g mm at (%.4g, %.4g, %.4g)", dist, at.x(), at.y(), at.z());
          bad(where + ": " + a + ", removed along " + direction_name(removal) + " (inserted along " +
              direction_name(st.insert_direction / len) + "), hits " + b + buf);
        }
      }
    }
  }
  return r;
}

}  // namespace asmplan::ndbg
