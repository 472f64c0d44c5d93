// Question 2 of the DFA index without a planner run (issue 25; paper, 2 and 3): the product's own plan,
// reordered so that a part and the neighbour it is merged with enter as one piece, checked step by step with
// the planner's extended translational sweep (geom/sweep.h) and, where a step drives a fastener, kept out of
// its tool's way (a box test). When every step passes, the merged product is
// assembled by that plan, so the part is proven combinable; otherwise the planner is asked (dfa_separate.cpp).
#include "pipeline/dfa_questions.h"
#include "core/format.h"
#include "geom/sweep.h"
#include "pipeline/metrics.h"

#include <algorithm>
#include <limits>
#include <set>

namespace asmplan {

namespace {

bool has(const std::vector<std::string>& v, const std::string& n) { return std::find(v.begin(), v.end(), n) != v.end(); }

// Where the two parts meet in the plan (0-based step positions): `j` the step that joins P's side to m's,
// `fp` and `fm` the first steps that name P and m; whether P is on the moving side there, and alone on its side
// (then no earlier step names it), and m alone on its.
struct Entries {
  int j = -1, fp = -1, fm = -1;
  bool p_moving = false, p_alone = false, m_alone = false;
};

Entries entries_of(const Plan& p, const std::string& P, const std::string& m, std::string& why) {
  Entries e;
  for (int s = 0; s < static_cast<int>(p.steps.size()) && e.j < 0; ++s) {
    const Step& st = p.steps[s];
    bool pm = has(st.moving, P), pb = has(st.base, P), mm = has(st.moving, m), mb = has(st.base, m);
    if (e.fp < 0 && (pm || pb)) e.fp = s;
    if (e.fm < 0 && (mm || mb)) e.fm = s;
    if ((pm && mb) || (pb && mm)) {
      e.j = s, e.p_moving = pm;
      e.p_alone = (pm ? st.moving : st.base).size() == 1;
      e.m_alone = (mm ? st.moving : st.base).size() == 1;
    }
  }
  if (e.j < 0) why = "the plan never joins " + P + " to " + m;
  return e;
}

// The part of `others` that part `mover` runs into along d (the planner's sweep), or "".
std::string first_hit(SweepIndex& sw, const Assembly& a, const std::string& mover, const std::vector<std::string>& others,
                      const Vec3& d) {
  int i = a.find(mover);
  for (int j : sw.hits(i, d))
    if (has(others, a.parts[j].name)) return a.parts[j].name;
  return "";
}

// The interval of box b's corners along `axis`.
std::pair<double, double> extent(const Aabb& b, const Vec3& axis) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int k = 0; k < 8; ++k) {
    Vec3 c((k & 1) ? b.max.x() : b.min.x(), (k & 2) ? b.max.y() : b.min.y(), (k & 4) ? b.max.z() : b.min.z());
    lo = std::min(lo, c.dot(axis)), hi = std::max(hi, c.dot(axis));
  }
  return {lo, hi};
}

// Where the head of a part driven along removal direction u begins: the lowest point along u of the
// vertices further from the part's axis (through its box centre, along u) than 3/4 of the furthest.
double head_start(const Mesh& m, const Vec3& u) {
  Vec3 c = bounds(m).center();
  double r = 0;
  for (const auto& v : m.vertices) r = std::max(r, ((v - c) - (v - c).dot(u) * u).norm());
  double lo = std::numeric_limits<double>::infinity();
  for (const auto& v : m.vertices)
    if (((v - c) - (v - c).dot(u) * u).norm() > 0.75 * r) lo = std::min(lo, v.dot(u));
  return lo;
}

// Whether X, in place early, keeps out of the way of the tool that step `st` drives its part with (the
// planner's tool checks are not rerun): X's box must end below the part's head along its removal direction
// (a plate the head rests on), or lie clear of the part's footprint widened by max(5 mm, half its width).
// "" when it does.
std::string tool_clear(SweepIndex& sw, const Assembly& a, const std::vector<Mesh>& meshes, const Step& st, int s,
                       const std::string& X) {
  if (st.tools.empty() && st.fastener.empty()) return "";
  Vec3 u = -st.insert_direction.normalized(), e1 = u.unitOrthogonal(), e2 = u.cross(e1);
  Aabb mb;
  double head = std::numeric_limits<double>::infinity();
  for (const auto& q : st.moving) {
    int i = a.find(q);
    mb.extend(sw.box(i));
    if (i >= 0 && i < static_cast<int>(meshes.size()) && !meshes[i].vertices.empty()) head = std::min(head, head_start(meshes[i], u));
  }
  const Aabb& xb = sw.box(a.find(X));
  if (extent(xb, u).second <= head + sw.tolerance()) return "";
  auto [a1, b1] = extent(mb, e1);
  auto [a2, b2] = extent(mb, e2);
  double margin = std::max(5.0, 0.5 * std::max(b1 - a1, b2 - a2));
  auto [x1, y1] = extent(xb, e1);
  auto [x2, y2] = extent(xb, e2);
  if (x1 > b1 + margin || y1 < a1 - margin || x2 > b2 + margin || y2 < a2 - margin) return "";
  return "in place early, " + X + " may stand in the way of the tool that drives " + st.moving.front() + " at step " +
         std::to_string(s + 1);
}

// X (alone on its side where the plan joins it to `carrier`) comes in with the carrier from the carrier's
// first step `from`: every step before `join` that moves the carrier's side must keep clear of X there, and
// the joining step is dropped.
std::string carried(const Plan& p, const Assembly& a, const std::vector<Mesh>& meshes, SweepIndex& sw,
                    const std::string& carrier, const std::string& X, int from, int join) {
  for (int s = from; s < join; ++s) {
    const Step& st = p.steps[s];
    bool moving = has(st.moving, carrier);
    if (!moving && !has(st.base, carrier)) continue;
    std::string label = "step " + std::to_string(s + 1);
    if (st.motion != "translation") return label + " is a " + st.motion;
    std::string tool = tool_clear(sw, a, meshes, st, s, X);
    if (!tool.empty()) return tool;
    if (moving) {
      std::string h = first_hit(sw, a, X, st.base, -st.insert_direction);
      if (!h.empty()) return "with " + carrier + " at " + label + ", " + X + " runs into " + h;
    } else {
      for (const auto& q : st.moving) {
        std::string h = first_hit(sw, a, q, {X}, -st.insert_direction);
        if (!h.empty()) return "in place early, " + X + " blocks " + q + " at " + label;
      }
    }
  }
  return "";
}

// m comes in with P at the step that joins them (P on the moving side, first named there): the parts
// inserted before it must not rest on m, and m must come along that step's direction clear of the rest.
std::string late(const Plan& p, const Assembly& a, const ContactSet& c, SweepIndex& sw, const std::string& P,
                 const std::string& m, const Entries& e) {
  const Step& st = p.steps[e.j];
  if (!e.p_moving || e.fp != e.j) return P + " is built into a subassembly first";
  if (st.motion != "translation") return "step " + std::to_string(e.j + 1) + " is a " + st.motion;
  std::set<std::string> touching;
  for (const auto& pr : c.pairs)
    if (pr.a_name == m || pr.b_name == m) touching.insert(pr.a_name == m ? pr.b_name : pr.a_name);
  for (const auto& i : c.interferences)
    if (i.a_name == m || i.b_name == m) touching.insert(i.a_name == m ? i.b_name : i.a_name);
  for (int s = e.fm; s < e.j; ++s)
    for (const auto& q : p.steps[s].moving)
      if (q != m && touching.count(q)) return q + " rests on " + m + " before " + P + " comes";
  std::vector<std::string> rest;
  for (const auto& n : st.base)
    if (n != m) rest.push_back(n);
  std::string h = first_hit(sw, a, m, rest, -st.insert_direction);
  return h.empty() ? "" : "late, with " + P + ", " + m + " runs into " + h;
}

std::string where(const Plan& p, const std::string& n, int s) {
  const Step& st = p.steps[s];
  return has(st.moving, n) ? "step " + std::to_string(s + 1) + " along " + direction_label(st.insert_direction)
                           : "placed at step " + std::to_string(s + 1);
}

}  // namespace

std::string reordered_plan_proof(const Plan& p, const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes,
                                 SweepIndex& sw, const std::string& P, const std::string& m, std::string& why_not) {
  Entries e = entries_of(p, P, m, why_not);
  if (e.j < 0) return "";
  std::string ok = "merged into " + m + ", the product's own plan still assembles it when ";
  std::string tail = ": every step passes the planner's sweep";
  std::vector<std::string> fails;
  if (e.p_alone) {   // P comes in with m, from m's first step
    std::string f = carried(p, a, meshes, sw, m, P, e.fm, e.j);
    if (f.empty()) return ok + P + " comes in with " + m + " (" + where(p, m, e.fm) + ") and step " + std::to_string(e.j + 1) + " is dropped" + tail;
    fails.push_back(f);
  }
  if (e.m_alone) {   // m comes in with P, from P's first step
    std::string f = carried(p, a, meshes, sw, P, m, e.fp, e.j);
    if (f.empty()) return ok + m + " comes in with " + P + " (" + where(p, P, e.fp) + ") and step " + std::to_string(e.j + 1) + " is dropped" + tail;
    fails.push_back(f);
  }
  std::string f = late(p, a, c, sw, P, m, e);
  if (f.empty())
    return ok + m + " comes in with " + P + " at step " + std::to_string(e.j + 1) + " along " +
           direction_label(p.steps[e.j].insert_direction) + tail;
  fails.push_back(f);
  for (const auto& x : fails) why_not += (why_not.empty() ? "" : "; ") + x;
  return "";
}

}  // namespace asmplan
