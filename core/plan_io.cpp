// plan.json (see plan_io.h): the Plan as JSON and back, one function per record so that the report writes
// them the same way; the reader checks every value and names the file and key path of a bad one.
#include "core/plan_io.h"
#include "core/format.h"

#include <cmath>
#include <map>
#include <utility>

namespace asmplan {

using namespace core::detail;

json tree_to_json(const TreeNode& root) {
  json nodes = json::array();
  if (root.parts.empty() && root.children.empty()) return {{"root", nullptr}, {"nodes", nodes}};
  // Preorder with an explicit stack: (node, parent id, slot in the parent's children).
  struct Todo {
    const TreeNode* n;
    int parent, slot;
  };
  std::map<const TreeNode*, std::size_t> size;   // parts under each inner node, from its leaves
  visit_postorder(root, [&](const TreeNode& n) {
    if (n.children.empty()) return;
    std::size_t k = 0;
    for (const auto& c : n.children) k += c.children.empty() ? c.parts.size() : size[&c];
    size[&n] = k;
  });
  std::vector<Todo> stack = {{&root, -1, 0}};
  while (!stack.empty()) {
    Todo t = stack.back();
    stack.pop_back();
    const TreeNode& n = *t.n;
    int id = static_cast<int>(nodes.size());
    json j = {{"id", id}};
    if (n.children.empty()) {
      j["parts"] = n.parts;
    } else {
      j["step"] = n.step;
      j["size"] = size[&n];
      j["children"] = json::array();
      for (std::size_t k = 0; k < n.children.size(); ++k) j["children"].push_back(-1);
    }
    if (!n.label.empty()) j["label"] = n.label;
    nodes.push_back(std::move(j));
    if (t.parent >= 0) nodes[static_cast<std::size_t>(t.parent)]["children"][static_cast<std::size_t>(t.slot)] = id;
    for (int k = static_cast<int>(n.children.size()) - 1; k >= 0; --k) stack.push_back({&n.children[static_cast<std::size_t>(k)], id, k});
  }
  return {{"root", 0}, {"nodes", nodes}};
}

TreeNode tree_from_json(const json& j, const std::string& file, const std::string& where) {
  if (!j.is_object()) bad(file, where, "expected an object {\"root\", \"nodes\"}");
  if (j.contains("parts") && !j.contains("nodes"))
    bad(file, where, "a nested tree (plan.json version 1); this asmplan reads the flat tree of version 2: rerun asmplan-plan");
  const json& nodes = need(j, "nodes", file, where);
  if (!nodes.is_array()) bad(file, where + ".nodes", "expected an array");
  if (nodes.empty()) return TreeNode{};
  const json& root = need(j, "root", file, where);
  if (!root.is_number_integer() || root.get<long>() != 0)
    bad(file, where + ".root", "expected 0 (the first node), got " + root.dump());
  const std::size_t n = nodes.size();
  // Children have larger ids than their parent and every node but the root has exactly one parent: then
  // the nodes form one tree (following parents strictly decreases the id and ends at the root).
  std::vector<char> has_parent(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    std::string w = where + ".nodes[" + std::to_string(k) + "]";
    const json& jn = nodes[k];
    const json& id = need(jn, "id", file, w);
    if (!id.is_number_integer() || id.get<long>() != static_cast<long>(k))
      bad(file, w + ".id", "expected " + std::to_string(k) + " (ids are the positions in the array), got " + id.dump());
    if (!jn.contains("children")) {
      string_list(need(jn, "parts", file, w), file, w + ".parts");
      continue;
    }
    if (jn.contains("parts")) bad(file, w, "an inner node lists no parts (its parts are its leaves')");
    const json& ch = jn["children"];
    if (!ch.is_array() || ch.size() != 2) bad(file, w + ".children", "expected two node ids [base, moving], got " + ch.dump());
    for (const auto& c : ch) {
      if (!c.is_number_integer() || c.get<long>() <= static_cast<long>(k) || c.get<long>() >= static_cast<long>(n))
        bad(file, w + ".children", "expected ids of later nodes (" + std::to_string(k + 1) + ".." + std::to_string(n - 1) +
                                       "), got " + c.dump());
      if (has_parent[c.get<std::size_t>()]++) bad(file, w + ".children", "node " + c.dump() + " has two parents");
    }
    const json& step = need(jn, "step", file, w);
    if (!step.is_number_integer() || step.get<long>() < 1) bad(file, w + ".step", "expected a step index >= 1, got " + step.dump());
  }
  for (std::size_t k = 1; k < n; ++k)
    if (!has_parent[k]) bad(file, where + ".nodes[" + std::to_string(k) + "]", "is no node's child (not in the tree)");
  // Build from the last node to the first: children are done before their parent; moving a TreeNode
  // into its parent is O(1), so the depth of the tree costs nothing. Inner nodes get no `parts` (plan.h).
  std::vector<TreeNode> built(n);
  std::vector<std::size_t> size(n, 0);
  for (std::size_t k = n; k-- > 0;) {
    const json& jn = nodes[k];
    TreeNode& t = built[k];
    t.label = opt_string(jn, "label", "", file, where + ".nodes[" + std::to_string(k) + "]");
    if (!jn.contains("children")) {
      t.parts = jn["parts"].get<std::vector<std::string>>();
      size[k] = t.parts.size();
      continue;
    }
    t.step = jn["step"].get<int>();
    t.children.reserve(2);
    for (const auto& c : jn["children"]) {
      size[k] += size[c.get<std::size_t>()];
      t.children.push_back(std::move(built[c.get<std::size_t>()]));
    }
    if (jn.contains("size") && (!jn["size"].is_number_integer() || jn["size"].get<std::size_t>() != size[k]))
      bad(file, where + ".nodes[" + std::to_string(k) + "].size",
          "says " + jn["size"].dump() + " but its leaves hold " + std::to_string(size[k]) + " parts");
  }
  return std::move(built[0]);
}

json step_to_json(const Step& s) {
  json js = {{"index", s.index},
             {"moving", s.moving},
             {"base", s.base},
             {"insert_direction", to_json(s.insert_direction)},
             {"motion", s.motion},
             {"tools", s.tools}};
  if (!s.fastener.empty()) js["fastener"] = s.fastener;
  if (!s.path.empty()) {
    json poses = json::array();
    for (const auto& q : s.path)
      poses.push_back({{"translation", to_json(q.translation)},
                       {"rotation", {q.rotation.w(), q.rotation.x(), q.rotation.y(), q.rotation.z()}}});
    js["path"] = poses;
  }
  js["stable"] = s.stable;
  js["hold"] = s.hold;
  if (s.robust) {   // issue 26: only when some part has a positional tolerance
    js["robust"] = *s.robust;
    js["clearance"] = s.clearance >= 0 ? json(tidy(s.clearance)) : json(nullptr);
    json fr = json::array();
    for (const auto& f : s.fragile)
      fr.push_back({{"moving", f.moving}, {"staying", f.staying}, {"clearance", tidy(f.clearance)},
                    {"tolerance", f.tolerance}, {"why", f.why}});
    js["fragile"] = fr;
  }
  return js;
}

json locked_to_json(const Locked& l) { return {{"parts", l.parts}, {"reason", l.reason}}; }

json limit_to_json(const SearchLimit& l) { return {{"search", l.search}, {"detail", l.detail}}; }

json fastener_use_to_json(const FastenerUse& f) {
  json jf = {{"name", f.name}, {"fastens", f.fastens}, {"found_by", f.found_by}, {"tool", f.tool}};
  if (!f.why.empty()) jf["why"] = f.why;
  return jf;
}

json search_to_json(const SearchStats& ss) {
  return {{"searched", ss.searched},     {"objective", ss.objective}, {"subassemblies", ss.subassemblies},
          {"splits", ss.splits},         {"cost", ss.cost},           {"first_cost", ss.first_cost},
          {"terms", ss.terms},           {"first_terms", ss.first_terms},
          {"budget_out", ss.budget_out}};
}

json tolerance_to_json(const ToleranceSummary& t) {
  return {{"model", t.model},   {"max_tolerance", t.max_tolerance}, {"strong", t.strong}, {"nominal", t.nominal},
          {"weak", t.weak},     {"chosen", t.chosen}, {"robust_steps", t.robust_steps},
          {"fragile_steps", t.fragile_steps}};
}

static json plan_json_body(const Plan& p) {
  return {{"format", "asmplan-plan"},
          {"version", 2},
          {"status", p.status},
          {"strategy", p.strategy},
          {"steps", array_of(p.steps, step_to_json)},
          {"tree", tree_to_json(p.tree)},
          {"locked", array_of(p.locked, locked_to_json)},
          {"fasteners", array_of(p.fasteners, fastener_use_to_json)},
          {"warnings", p.warnings},
          {"limits", array_of(p.limits, limit_to_json)},
          {"search", search_to_json(p.search)},
          {"stats", {{"directions_evaluated", p.directions_evaluated}, {"sweeps", p.sweeps}}}};
}

json to_json(const Plan& p) {
  json j = plan_json_body(p);
  if (p.tolerance) j["tolerance"] = tolerance_to_json(*p.tolerance);
  return j;
}


namespace {

// A step's poses (docs/plan-json.md): [{"translation": [x, y, z], "rotation": [w, x, y, z]}, ...], unit
// quaternions, the last pose the identity (the assembled placement).
std::vector<Pose> poses_from_json(const json& j, const std::string& file, const std::string& where) {
  if (!j.is_array()) bad(file, where, "expected an array of poses");
  std::vector<Pose> out;
  for (std::size_t k = 0; k < j.size(); ++k) {
    std::string w = where + "[" + std::to_string(k) + "]";
    Pose q;
    q.translation = vec3_from_json(need(j[k], "translation", file, w), file + ": " + w + ".translation");
    const json& r = need(j[k], "rotation", file, w);
    if (!r.is_array() || r.size() != 4 || !r[0].is_number() || !r[1].is_number() || !r[2].is_number() ||
        !r[3].is_number())
      bad(file, w + ".rotation", "expected [w, x, y, z], got " + r.dump());
    q.rotation = Eigen::Quaterniond(r[0].get<double>(), r[1].get<double>(), r[2].get<double>(), r[3].get<double>());
    double norm = q.rotation.norm();
    if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-6)
      bad(file, w + ".rotation", "not a unit quaternion (norm " + std::to_string(norm) + ")");
    q.rotation.normalize();
    out.push_back(q);
  }
  if (!out.empty() && (out.back().translation.norm() > 1e-9 || out.back().rotation.angularDistance(Eigen::Quaterniond::Identity()) > 1e-9))
    bad(file, where, "the last pose must be the identity (the assembled placement)");
  return out;
}

// steps[k] of plan.json, at key path `w`.
Step step_from_json(const json& js, const std::string& file, const std::string& w) {
  Step s;
  s.index = static_cast<int>(need_whole(js, "index", file, w, 0, 1e9));
  s.moving = string_list(need(js, "moving", file, w), file, w + ".moving");
  s.base = string_list(need(js, "base", file, w), file, w + ".base");
  s.insert_direction = vec3_from_json(need(js, "insert_direction", file, w), file + ": " + w + ".insert_direction");
  s.motion = opt_string(js, "motion", "translation", file, w);
  if (js.contains("tools")) s.tools = string_list(js["tools"], file, w + ".tools");
  s.fastener = opt_string(js, "fastener", "", file, w);
  if (s.motion != "translation" && s.motion != "rotation" && s.motion != "path")
    bad(file, w + ".motion", "expected \"translation\", \"rotation\" or \"path\", got \"" + s.motion + "\"");
  if (js.contains("path")) s.path = poses_from_json(js["path"], file, w + ".path");
  if (s.motion != "translation" && s.path.empty()) bad(file, w + ".path", "a \"" + s.motion + "\" step needs its poses");
  s.stable = opt_bool(js, "stable", true, file, w);
  if (js.contains("hold")) s.hold = string_list(js["hold"], file, w + ".hold");
  if (js.contains("robust")) {   // issue 26
    s.robust = opt_bool(js, "robust", true, file, w);
    s.clearance = js.contains("clearance") && !js["clearance"].is_null() ? need_number(js, "clearance", file, w) : -1;
    if (js.contains("fragile"))
      for (const auto& f : need_array(js["fragile"], file, w + ".fragile"))
        s.fragile.push_back({need_string(f, "moving", file, w + ".fragile"), need_string(f, "staying", file, w + ".fragile"),
                             opt_number(f, "clearance", 0.0, file, w + ".fragile"),
                             opt_number(f, "tolerance", 0.0, file, w + ".fragile"), opt_string(f, "why", "", file, w + ".fragile")});
  }
  return s;
}

// The AND/OR search's statistics, "search" of plan.json (an object).
SearchStats search_from_json(const json& s, const std::string& file) {
  SearchStats ss;
  ss.searched = opt_bool(s, "searched", false, file, "$.search");
  ss.objective = opt_string(s, "objective", "", file, "$.search");
  ss.subassemblies = static_cast<long>(opt_whole(s, "subassemblies", 0, file, "$.search"));
  ss.splits = static_cast<long>(opt_whole(s, "splits", 0, file, "$.search"));
  ss.cost = opt_number(s, "cost", 0.0, file, "$.search");
  ss.first_cost = opt_number(s, "first_cost", 0.0, file, "$.search");
  for (const char* key : {"terms", "first_terms"}) {
    if (!s.contains(key)) continue;
    if (!s[key].is_object()) bad(file, std::string("$.search.") + key, "expected an object of numbers");
    for (auto it = s[key].begin(); it != s[key].end(); ++it) {
      (std::string(key) == "terms" ? ss.terms : ss.first_terms)[it.key()] =
          static_cast<long>(need_whole(s[key], it.key().c_str(), file, std::string("$.search.") + key, -1e15, 1e15));
    }
  }
  ss.budget_out = opt_bool(s, "budget_out", false, file, "$.search");
  ss.seconds = opt_number(s, "seconds", 0.0, file, "$.search");
  return ss;
}

Plan plan_from_json_(const json& j, const std::string& file) {
  Plan p;
  p.status = need_string(j, "status", file, "$");
  if (p.status != "complete" && p.status != "partial" && p.status != "infeasible")
    bad(file, "$.status", "expected \"complete\", \"partial\" or \"infeasible\", got \"" + p.status + "\"");
  p.strategy = opt_string(j, "strategy", "linear", file, "$");
  const json& steps = need_array(need(j, "steps", file, "$"), file, "$.steps");
  for (std::size_t k = 0; k < steps.size(); ++k)
    p.steps.push_back(step_from_json(steps[k], file, "$.steps[" + std::to_string(k) + "]"));
  if (j.contains("tree")) p.tree = tree_from_json(j["tree"], file, "$.tree");
  if (j.contains("locked"))
    for (const auto& l : need_array(j["locked"], file, "$.locked")) p.locked.push_back({string_list(need(l, "parts", file, "$.locked"), file, "$.locked"), opt_string(l, "reason", "", file, "$.locked")});
  if (j.contains("fasteners"))
    for (const auto& f : need_array(j["fasteners"], file, "$.fasteners"))
      p.fasteners.push_back({opt_string(f, "name", "", file, "$.fasteners"),
                             string_list(opt_key(f, "fastens", file, "$.fasteners") ? f["fastens"] : json::array(), file, "$.fasteners"),
                             opt_string(f, "found_by", "", file, "$.fasteners"), opt_string(f, "tool", "", file, "$.fasteners"),
                             opt_string(f, "why", "", file, "$.fasteners")});
  if (j.contains("warnings")) p.warnings = string_list(j["warnings"], file, "$.warnings");
  if (j.contains("limits")) {
    const json& lim = j["limits"];
    if (!lim.is_array()) bad(file, "$.limits", "expected an array");
    for (std::size_t k = 0; k < lim.size(); ++k) {
      std::string w = "$.limits[" + std::to_string(k) + "]";
      p.limits.push_back({need_string(lim[k], "search", file, w), need_string(lim[k], "detail", file, w)});
    }
  }
  if (j.contains("search")) {   // the AND/OR search's statistics (optional; older plans have none)
    const json& s = j["search"];
    if (!s.is_object()) bad(file, "$.search", "expected an object");
    p.search = search_from_json(s, file);
  }
  if (j.contains("tolerance")) {   // issue 26
    const json& t = j["tolerance"];
    const std::string w = "$.tolerance";
    ToleranceSummary ts;
    ts.model = opt_string(t, "model", "position", file, w);
    ts.max_tolerance = opt_number(t, "max_tolerance", 0.0, file, w);
    ts.strong = opt_string(t, "strong", "", file, w);
    ts.nominal = opt_string(t, "nominal", "", file, w);
    ts.weak = opt_string(t, "weak", "", file, w);
    ts.chosen = opt_string(t, "chosen", "", file, w);
    ts.robust_steps = static_cast<long>(opt_whole(t, "robust_steps", 0, file, w));
    ts.fragile_steps = static_cast<long>(opt_whole(t, "fragile_steps", 0, file, w));
    p.tolerance = ts;
  }
  if (j.contains("stats")) {
    p.directions_evaluated = static_cast<long>(opt_whole(j["stats"], "directions_evaluated", 0, file, "$.stats"));
    p.sweeps = static_cast<long>(opt_whole(j["stats"], "sweeps", 0, file, "$.stats"));
  }
  return p;
}

}  // namespace

Plan plan_from_json(const json& j, const std::string& file) {
  return guard_json(file, [&] { return plan_from_json_(j, file); });
}

}  // namespace asmplan
