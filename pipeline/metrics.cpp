// DFA metrics and suggestions from the work files (see metrics.h). Directions are compared by angle
// (kSameDirectionDeg); the sequence order is the plan's assembly order (paper, 2).
#include "pipeline/metrics.h"
#include "core/io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace asmplan {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? sep : "") + v[k];
  return s;
}

std::set<std::string> fastener_names(const Assembly& a, const Plan& p) {
  std::set<std::string> f;
  for (const auto& part : a.parts)
    if (part.kind == "fastener") f.insert(part.name);
  for (const auto& d : a.fasteners) f.insert(d.part);
  for (const auto& u : p.fasteners) f.insert(u.name);
  return f;
}

// Index of the direction cluster of d in reps (adding a new one when none is close).
int cluster_of(std::vector<Vec3>& reps, const Vec3& d) {
  for (std::size_t k = 0; k < reps.size(); ++k)
    if (same_direction(reps[k], d)) return static_cast<int>(k);
  reps.push_back(d.normalized());
  return static_cast<int>(reps.size()) - 1;
}

}  // namespace

namespace {

// "a; b; a" -> "a; b": the clauses of a reason, each once, in order. A clause "X: why" whose `why` a longer
// clause already says ("fastener f cannot be placed into {a, b}: t cannot reach f ..." beside "bound together
// ...: fastener f cannot be placed into {a, b, c}: t cannot reach f ...") is left out too.
std::string unique_clauses(const std::string& reason) {
  std::vector<std::string> seen;
  for (std::size_t at = 0; at <= reason.size();) {
    std::size_t end = reason.find("; ", at);
    if (end == std::string::npos) end = reason.size();
    std::string c = reason.substr(at, end - at);
    if (!c.empty() && std::find(seen.begin(), seen.end(), c) == seen.end()) seen.push_back(c);
    at = end + 2;
  }
  std::string out;
  for (const auto& c : seen) {
    std::size_t colon = c.find(": ");
    const std::string why = colon == std::string::npos ? std::string() : c.substr(colon + 2);
    bool said = why.size() >= 16 && std::any_of(seen.begin(), seen.end(), [&](const std::string& d) {
                  return d.size() > c.size() && d.find(why) != std::string::npos;
                });
    if (!said) out += (out.empty() ? "" : "; ") + c;
  }
  return out;
}

}  // namespace

std::vector<Locked> distinct_locked(const Plan& p) {
  std::vector<std::set<std::string>> sets;
  for (const auto& l : p.locked) sets.emplace_back(l.parts.begin(), l.parts.end());
  std::vector<Locked> out;
  std::vector<int> into(p.locked.size(), -1);   // the group each one is listed under
  for (std::size_t i = 0; i < p.locked.size(); ++i) {
    for (std::size_t j = 0; j < p.locked.size() && into[i] < 0; ++j) {
      bool inside = std::includes(sets[j].begin(), sets[j].end(), sets[i].begin(), sets[i].end());
      if (j != i && inside && (sets[j].size() > sets[i].size() || j < i)) into[i] = static_cast<int>(j);
    }
  }
  std::map<std::size_t, std::size_t> at;   // locked index -> out index
  for (std::size_t i = 0; i < p.locked.size(); ++i)
    if (into[i] < 0) at[i] = out.size(), out.push_back({p.locked[i].parts, p.locked[i].reason});
  for (std::size_t i = 0; i < p.locked.size(); ++i) {
    if (into[i] < 0) continue;
    std::size_t top = static_cast<std::size_t>(into[i]);
    while (into[top] >= 0) top = static_cast<std::size_t>(into[top]);
    out[at[top]].reason += "; " + p.locked[i].reason;
  }
  for (auto& l : out) l.reason = unique_clauses(l.reason);
  return out;
}

bool cut_by_limit(const Plan&, const Locked& l) {
  // The planner's words (ndbg/planner.cpp timeout_leaf, locked_leaf; fastener_steps.cpp): a group is left
  // unsplit "time limit of S s reached ..." or "the search stopped at its budget of ..."; a fastener
  // "cannot be placed ...: time limit of S s reached before its path was checked".
  return l.reason.rfind("time limit of ", 0) == 0 || l.reason.rfind("the search stopped at its budget", 0) == 0 ||
         l.reason.find(": time limit of ") != std::string::npos;
}

bool stopped_by_time_limit(const Plan& p) {
  for (const auto& l : p.limits)
    if (l.search == "time limit") return true;
  return false;
}

bool joined_unit(const Locked& l) { return l.reason.rfind("joined (interference policy", 0) == 0; }

std::vector<std::string> unsplit_parts(const Plan& p) {
  std::set<std::string> out;
  auto add = [&](const std::vector<std::string>& v) { out.insert(v.begin(), v.end()); };
  std::vector<std::set<std::string>> joined;
  for (const auto& l : p.locked)
    if (joined_unit(l)) joined.emplace_back(l.parts.begin(), l.parts.end());
    else if (l.parts.size() > 1) add(l.parts);
  // A leaf of several parts that no joined unit explains (a plan.json whose `locked` omits it).
  visit_preorder(p.tree, [&](const TreeNode& t, int) {
    if (!t.children.empty() || t.parts.size() < 2) return;
    std::set<std::string> leaf(t.parts.begin(), t.parts.end());
    if (std::find(joined.begin(), joined.end(), leaf) == joined.end()) add(t.parts);
  });
  return {out.begin(), out.end()};
}

const SearchLimit* first_budget_limit(const Plan& p) {
  for (const auto& l : p.limits)
    if (l.search != "replay") return &l;
  return nullptr;
}

Suggestion limit_suggestion(const Locked& l) {
  Suggestion g;
  g.kind = "search_limit";
  g.parts = l.parts;
  bool timed = l.reason.find("time limit") != std::string::npos;
  std::string what = l.parts.empty() ? std::string("every part was placed")
                                     : join(l.parts) + (l.parts.size() == 1 ? " was" : " were") + " taken apart";
  g.message = "Stopped at the " + std::string(timed ? "time limit" : "search budget") + " before " + what + " (" +
              l.reason + "): " +
              (timed ? "raise --time-limit (asmplan run --time-limit SECONDS; 0: none) and rerun"
                     : "raise --time-limit or the budget named (docs/search.md) and rerun") +
              ". This says nothing about the design.";
  return g;
}

std::vector<std::string> new_tools(const std::vector<std::string>& in_hand, const std::vector<std::string>& need) {
  std::vector<std::string> out;
  if (in_hand.empty()) return out;   // the first tool is picked up, not changed to
  for (const auto& t : need)
    if (std::find(in_hand.begin(), in_hand.end(), t) == in_hand.end() && std::find(out.begin(), out.end(), t) == out.end())
      out.push_back(t);
  return out;
}

std::vector<std::string> step_tools(const Step& s, const Plan& p) {
  if (!s.tools.empty() || s.fastener.empty()) return s.tools;
  for (const auto& u : p.fasteners)
    if (u.name == s.fastener && !u.tool.empty()) return {u.tool};
  return {};
}

bool same_direction(const Vec3& a, const Vec3& b, double deg) {
  double na = a.norm(), nb = b.norm();
  if (na == 0 || nb == 0) return na == nb;
  return a.dot(b) / (na * nb) >= std::cos(deg * kPi / 180.0);
}

int tree_depth(const TreeNode& root) {
  int deepest = 0;   // a leaf at depth d lies under d operations; no recursion (a linear tree is n deep)
  visit_preorder(root, [&](const TreeNode&, int depth) { deepest = std::max(deepest, depth); });
  return deepest;
}

std::string direction_label(const Vec3& d) {
  static const char* names[3] = {"X", "Y", "Z"};
  for (int k = 0; k < 3; ++k)
    for (int s : {1, -1}) {
      Vec3 axis = Vec3::Zero();
      axis[k] = s;
      if (same_direction(d, axis)) return std::string(s > 0 ? "+" : "-") + names[k];
    }
  Vec3 u = d.norm() > 0 ? Vec3(d.normalized()) : d;
  return "(" + fmt("%.3g", u.x() + 0.0) + ", " + fmt("%.3g", u.y() + 0.0) + ", " + fmt("%.3g", u.z() + 0.0) + ")";
}

// Steps needing holding and the parts held (docs/stability.md).
void count_holds(const Plan& p, DfaMetrics& m) {
  for (const auto& s : p.steps) {
    m.held_steps += !s.stable;
    for (const auto& h : s.hold)
      if (std::find(m.held_parts.begin(), m.held_parts.end(), h) == m.held_parts.end()) m.held_parts.push_back(h);
  }
}

DfaMetrics compute_metrics(const Assembly& a, const ContactSet& c, const Plan& p) {
  DfaMetrics m;
  m.parts = static_cast<int>(a.parts.size());
  m.fasteners = static_cast<int>(fastener_names(a, p).size());
  m.fastener_ratio = m.parts ? static_cast<double>(m.fasteners) / m.parts : 0.0;
  m.operations = static_cast<int>(p.steps.size());
  std::vector<int> uses;
  Vec3 down = -a.up.normalized();
  for (std::size_t i = 0; i < p.steps.size(); ++i) {
    const Step& s = p.steps[i];
    int k = cluster_of(m.directions, s.insert_direction);
    if (k >= static_cast<int>(uses.size())) uses.push_back(0);
    ++uses[k];
    if (i > 0 && !same_direction(s.insert_direction, p.steps[i - 1].insert_direction)) ++m.reorientations;
    if (same_direction(s.insert_direction, down)) ++m.top_down_steps;
    if (s.moving.size() > 1) ++m.nonlinear_steps;
    if (s.motion != "translation") ++(s.motion == "rotation" ? m.rotation_steps : m.path_steps), ++m.motion_steps;
  }
  count_holds(p, m);
  m.distinct_directions = static_cast<int>(m.directions.size());
  m.top_down_share = m.operations ? static_cast<double>(m.top_down_steps) / m.operations : 0.0;
  for (std::size_t k = 0; k < uses.size(); ++k) {
    if (m.main_direction < 0 || uses[k] > uses[m.main_direction] ||
        (uses[k] == uses[m.main_direction] && m.directions[k].dot(down) > m.directions[m.main_direction].dot(down) + 1e-12))
      m.main_direction = static_cast<int>(k);
  }
  std::vector<std::string> in_hand;
  for (const auto& s : p.steps) {
    std::vector<std::string> need = step_tools(s, p);
    for (const auto& t : need)
      if (std::find(m.tools.begin(), m.tools.end(), t) == m.tools.end()) m.tools.push_back(t);
    m.tool_changes += static_cast<int>(new_tools(in_hand, need).size());
    if (!need.empty()) in_hand = need;
  }
  m.tree_depth = tree_depth(p.tree);
  m.stack_assembly = p.status == "complete" && m.operations > 0 && m.distinct_directions == 1;
  for (const auto& l : distinct_locked(p))
    ++(cut_by_limit(p, l) ? m.unsplit_groups : joined_unit(l) ? m.joined_units : m.locked_groups);
  m.interferences = static_cast<int>(c.interferences.size());
  return m;
}

BlockingLinks infinitesimal_blocking(const ContactSet& c, const Vec3& d) {
  constexpr double eps = 1e-9;
  std::set<std::pair<std::string, std::string>> links;
  for (const auto& pair : c.pairs)
    for (const auto& q : pair.patches) {
      double x = q.normal.dot(d);     // n points from b into a: a may leave b along n
      if (x < -eps) links.insert({pair.a_name, pair.b_name});
      if (x > eps) links.insert({pair.b_name, pair.a_name});
    }
  return BlockingLinks(links.begin(), links.end());
}

namespace {

// 1. Parts inserted from an odd direction, and what blocks them along the main one. A fastener that comes
// from the far side (a nut under its bolt) does so by nature: the advice is a threaded hole, not a reshape.
void odd_direction_suggestions(const ContactSet& c, const Plan& p, const DfaMetrics& m, const std::set<std::string>& fasteners,
                               const std::optional<BlockingLinks>& main_blocking, std::vector<Suggestion>& out) {
  if (m.main_direction < 0 || m.distinct_directions <= 1) return;
  Vec3 main = m.directions[m.main_direction];
  std::string main_label = direction_label(main);
  BlockingLinks links = main_blocking ? *main_blocking : infinitesimal_blocking(c, -main);
  std::string source = main_blocking ? "extended" : "infinitesimal";
  for (const auto& s : p.steps) {
    if (same_direction(s.insert_direction, main)) continue;
    Suggestion g;
    g.kind = "odd_direction";
    g.parts = s.moving;
    g.step = s.index;
    g.blockers_source = source;
    std::set<std::string> moving(s.moving.begin(), s.moving.end()), base(s.base.begin(), s.base.end()), blk;
    for (const auto& [x, y] : links)
      if (moving.count(x) && base.count(y)) blk.insert(y);
    g.blockers.assign(blk.begin(), blk.end());
    g.message = "Step " + std::to_string(s.index) + " inserts " + join(s.moving) + " along " +
                direction_label(s.insert_direction) + ", not the main direction " + main_label + "; ";
    bool fastener = s.moving.size() == 1 && fasteners.count(s.moving[0]);
    if (fastener && same_direction(s.insert_direction, -main))
      g.message += "it fastens from the far side (a nut or clip under what it holds), so it comes from " +
                   direction_label(s.insert_direction) + " by nature: a threaded hole or a captive nut would save "
                   "the reorientation.";
    else if (!blk.empty())
      g.message += "along " + main_label + " it would hit " + join(g.blockers) + " (" + source +
                   " check): reshaping or reordering these would let it come from " + main_label + ".";
    else
      g.message += "nothing already built blocks it along " + main_label + " (" + source +
                   " check), so the order or a rule chose this direction: check precedence, tool access and "
                   "the base part.";
    out.push_back(std::move(g));
  }
}

// 2. Fasteners that force a tool change: a step that needs a tool the step before (that used tools) did not
// hold; a step whose tools are all in hand is no change, and each step is named once.
void tool_change_suggestions(const Plan& p, std::vector<Suggestion>& out) {
  std::vector<std::string> in_hand;
  for (const auto& s : p.steps) {
    std::vector<std::string> need = step_tools(s, p), fresh = new_tools(in_hand, need);
    if (!fresh.empty() && !s.fastener.empty()) {
      Suggestion g;
      g.kind = "tool_change_fastener";
      g.parts = {s.fastener};
      g.step = s.index;
      g.message = "Fastener " + s.fastener + " (step " + std::to_string(s.index) + ") needs " + join(fresh) +
                  " while the step before used " + join(in_hand) +
                  ": one head type and size for these fasteners would save the tool change.";
      out.push_back(std::move(g));
    }
    if (!need.empty()) in_hand = need;
  }
}

// 3. The contacts that lock each group, each listed once; a group a limit left unsplit is no design problem.
void locked_suggestions(const ContactSet& c, const Plan& p, std::vector<Suggestion>& out) {
  for (const auto& l : distinct_locked(p)) {
    if (cut_by_limit(p, l)) {
      out.push_back(limit_suggestion(l));
      continue;
    }
    if (joined_unit(l)) continue;   // the policy's choice, not a lock: its interference item says so
    Suggestion g;
    g.kind = "locked_group";
    g.parts = l.parts;
    std::set<std::string> in(l.parts.begin(), l.parts.end());
    int interferences = 0;
    for (const auto& pr : c.pairs) {
      if (!in.count(pr.a_name) || !in.count(pr.b_name)) continue;
      for (const auto& q : pr.patches)
        g.contacts.push_back(pr.a_name + "-" + pr.b_name + ": " + q.type + " contact, normal " + direction_label(q.normal));
    }
    for (const auto& i : c.interferences)
      if (in.count(i.a_name) && in.count(i.b_name)) {
        g.contacts.push_back(i.a_name + "-" + i.b_name + ": interference, depth " + fmt("%.4g", i.depth) + " mm");
        ++interferences;
      }
    g.message = "Parts " + join(l.parts) + " cannot be taken apart" + (l.reason.empty() ? "" : ": " + l.reason) +
                ". The group has " + std::to_string(g.contacts.size()) +
                (g.contacts.size() == 1 ? " contact" : " contacts") + " inside it (listed); changing the geometry that blocks (a split part, an opening, "
                "a chamfer, another insertion path) unlocks it.";
    if (interferences)
      g.message += " " + std::to_string(interferences) + (interferences == 1 ? " of them is an interference" : " of them are interferences") +
                   " (below): settings.interference in product.json (join, warn, error; docs/product-manifest.md) "
                   "decides how the planner treats them.";
    out.push_back(std::move(g));
  }
}

// 4. Interferences, each pair once.
void interference_suggestions(const ContactSet& c, std::vector<Suggestion>& out) {
  std::set<std::pair<std::string, std::string>> seen;
  for (const auto& i : c.interferences) {
    if (!seen.insert(std::minmax(i.a_name, i.b_name)).second) continue;
    Suggestion g;
    g.kind = "interference";
    g.parts = {i.a_name, i.b_name};
    const std::string near = " near (" + fmt("%.6g", i.at.x()) + ", " + fmt("%.6g", i.at.y()) + ", " + fmt("%.6g", i.at.z()) + ")";
    if (i.inserted >= 0) {   // an insertion (docs/contacts-json.md): planned as such, not joined
      const bool a_in = i.inserted == i.a;
      const std::string& in = a_in ? i.a_name : i.b_name;
      const std::string& host = a_in ? i.b_name : i.a_name;
      g.message = in + " is inserted into " + host + " by " + fmt("%.4g", i.depth) + " mm" + near + " (along " +
                  direction_label(i.direction) + "): the plan inserts it as a press fit (docs/contacts-json.md, "
                  "Insertions); if the two should not overlap, fix the model.";
    } else {
      std::string policy = c.interference_policy == "join" ? "join: the two are planned as one rigid unit"
                           : c.interference_policy == "warn" ? "warn: the plan ignores them, so it may not be buildable (asmplan verify replays it)"
                                                             : c.interference_policy;
      g.message = i.a_name + " and " + i.b_name + " interpenetrate by " + fmt("%.4g", i.depth) + " mm" + near +
                  ": fix the model or its placement; settings.interference is " + policy + ".";
    }
    out.push_back(std::move(g));
  }
}

}  // namespace

std::vector<Suggestion> compute_suggestions(const Assembly& a, const ContactSet& c, const Plan& p,
                                            const DfaMetrics& m, const std::optional<BlockingLinks>& main_blocking) {
  std::vector<Suggestion> out;
  std::set<std::string> fasteners = fastener_names(a, p);
  // A plan a limit stopped says nothing about the design: only what stopped it, and the model's own faults.
  if (p.status != "partial") {
    odd_direction_suggestions(c, p, m, fasteners, main_blocking, out);
    tool_change_suggestions(p, out);
  }
  locked_suggestions(c, p, out);
  // A partial plan whose unsplit groups are not listed in `locked`: what stopped it, from its limits.
  bool said = std::any_of(out.begin(), out.end(), [](const Suggestion& g) { return g.kind == "search_limit"; });
  if (const SearchLimit* l = first_budget_limit(p); p.status == "partial" && !said && l)
    out.push_back(limit_suggestion({{}, l->search + ": " + l->detail}));
  interference_suggestions(c, out);
  return out;
}

}  // namespace asmplan
