// The cost of an assembly plan (issue 13, docs/search.md): reorientations between consecutive steps,
// distinct insertion directions, tool changes, steps that need holding, non-linear steps and tree depth,
// weighted by an Objective (`--objective`). The AND/OR search (andor.cpp) minimises the same sum.
#include "ndbg/planner_internal.h"
#include "core/error.h"
#include "core/io.h"

#include <clocale>
#include <cstdlib>
#include <sstream>

namespace asmplan::ndbg {

namespace {

struct Term {
  const char* name;
  double Objective::*weight;
};
const Term kTerms[] = {{"reorientations", &Objective::reorientations}, {"directions", &Objective::directions},
                       {"tools", &Objective::tools},                   {"holds", &Objective::holds},
                       {"parallel", &Objective::parallel},             {"depth", &Objective::depth},
                       {"fragile", &Objective::fragile}};

std::string term_names() {
  std::string s;
  for (const auto& t : kTerms) s += std::string(s.empty() ? "" : ", ") + t.name;
  return s;
}

// A number in the C locale, the whole text: "10", "-1", "0.5".
bool parse_number(const std::string& v, double& out) {
  std::istringstream in(v);
  in.imbue(std::locale::classic());
  in >> out;
  return !v.empty() && !in.fail() && (in >> std::ws).eof() && std::isfinite(out);
}

}  // namespace

Objective parse_objective(const std::string& text) {
  Objective w;
  if (text.empty()) return w;
  std::set<std::string> seen;
  std::size_t from = 0;
  while (from <= text.size()) {
    std::size_t comma = text.find(',', from);
    std::string item = text.substr(from, comma == std::string::npos ? std::string::npos : comma - from);
    from = comma == std::string::npos ? text.size() + 1 : comma + 1;
    std::size_t eq = item.find('=');
    std::string name = item.substr(0, eq), value = eq == std::string::npos ? "" : item.substr(eq + 1);
    const Term* term = nullptr;
    for (const auto& t : kTerms)
      if (name == t.name) term = &t;
    if (!term)
      throw InputError("--objective: unknown term \"" + name + "\" in \"" + text + "\" (terms: " + term_names() +
                       "; e.g. reorientations=10,tools=3)");
    if (eq == std::string::npos)
      throw InputError("--objective: term \"" + name + "\" has no weight (expected " + name + "=NUMBER)");
    double x = 0;
    if (!parse_number(value, x))
      throw InputError("--objective: the weight of \"" + name + "\" is not a number: \"" + value + "\"");
    if (!seen.insert(name).second) throw InputError("--objective: term \"" + name + "\" is given twice");
    w.*(term->weight) = x;
  }
  return w;
}

std::string objective_text(const Objective& w) {
  std::string s;
  for (const auto& t : kTerms)
    if (w.tolerance || t.weight != &Objective::fragile)   // issue 26: the fragile term only with tolerances
      s += std::string(s.empty() ? "" : ",") + t.name + "=" + fmt("%g", w.*(t.weight));
  return s;
}

// Steps in assembly order. A step without a direction (a fastener placed with none) neither turns the work
// nor counts as a direction; a step's tool is its list of tools (usually one), and a step without tools
// keeps the tool in hand. Depth: the most steps on a path from a leaf of the tree to its root.
PlanCost plan_cost(const Plan& plan, const Objective& w, const std::vector<char>& held, const std::vector<char>& fragile) {
  PlanCost c;
  std::vector<detail::Key> dirs;
  const Vec3* last = nullptr;
  std::string tool;
  for (std::size_t k = 0; k < plan.steps.size(); ++k) {
    const Step& st = plan.steps[k];
    if (st.insert_direction.norm() > 0.5) {
      if (last && last->dot(st.insert_direction) < 1 - 1e-6) ++c.reorientations;
      last = &st.insert_direction;
      detail::Key key = detail::key_of(st.insert_direction);
      if (std::find(dirs.begin(), dirs.end(), key) == dirs.end()) dirs.push_back(key);
    }
    if (!st.tools.empty()) {
      std::string t = detail::join_names(st.tools, 1000);
      if (!tool.empty() && t != tool) ++c.tools;
      tool = t;
    }
    bool h = k < held.size() ? held[k] != 0 : (!st.stable || !st.hold.empty());
    if (h) ++c.holds;
    if (w.tolerance && (k < fragile.size() ? fragile[k] != 0 : (st.robust && !*st.robust))) ++c.fragile;
  }
  c.directions = static_cast<long>(dirs.size());
  visit_preorder(plan.tree, [&](const TreeNode& t, int depth) {
    if (t.children.empty()) c.depth = std::max<long>(c.depth, depth);
    else if (t.children.size() == 2 && !t.children[1].children.empty()) ++c.parallel;
  });
  c.total = w.reorientations * c.reorientations + w.directions * c.directions + w.tools * c.tools +
            w.holds * c.holds + w.parallel * c.parallel + w.depth * c.depth + w.fragile * c.fragile;
  return c;
}

}  // namespace asmplan::ndbg
