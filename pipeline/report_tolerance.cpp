// The report's tolerances section (issue 26; paper, 7): see report_tolerance.h. For each fragile pair: its
// clearance c along the motion at nominal, its combined tolerance t_ij, and what would make it robust: a
// clearance above t_ij + tol, or tolerances summing below c - tol (tol: the contact tolerance).
#include "pipeline/report_tolerance.h"
#include "core/format.h"
#include "pipeline/report.h"

#include <algorithm>
#include <cmath>

namespace asmplan {

using nlohmann::json;

namespace {

std::string mm(double x) { return fmt("%.4g", x) + " mm"; }
double um(double x) { return std::round(x * 1e6) / 1e6; }   // to the micrometre

std::string model_text(const Assembly& a, const ToleranceSummary& t) {
  std::string own;
  for (const auto& part : a.parts)
    if (part.position_tolerance) own += (own.empty() ? "" : ", ") + part.name + " " + mm(*part.position_tolerance);
  return "positional tolerance zones: each part's placement may be translated by up to " +
         mm(a.settings.position_tolerance) + (own.empty() ? "" : " (" + own + ")") + ", largest " + mm(t.max_tolerance) +
         "; orientations and sizes at nominal; contacts are kept in every instance, gaps vary by the pair's combined "
         "tolerance (docs/tolerances.md)";
}

json fragile_json(const Step::FragilePair& f, double tol) {
  json j = {{"moving", f.moving}, {"staying", f.staying}, {"clearance", tidy(f.clearance)},
            {"tolerance", f.tolerance}, {"why", f.why}};
  if (f.why == "gap along the motion") {
    j["robust_with_clearance"] = um(f.tolerance + tol);                  // mm, at least
    j["robust_with_tolerance"] = um(std::max(0.0, f.clearance - tol));   // mm, combined, below
  }
  return j;
}

}  // namespace

void add_tolerance_section(const Assembly& a, const Plan& p, json& r) {
  if (!p.tolerance) return;
  const ToleranceSummary& t = *p.tolerance;
  json steps = json::array();
  for (const auto& st : p.steps) {
    if (!st.robust) continue;
    json fr = json::array();
    for (const auto& f : st.fragile) fr.push_back(fragile_json(f, a.tolerance));
    steps.push_back({{"index", st.index}, {"moving", st.moving}, {"robust", *st.robust},
                     {"clearance", st.clearance >= 0 ? json(tidy(st.clearance)) : json(nullptr)}, {"fragile", fr}});
  }
  std::string said = t.chosen == "strong" ? "every step holds for every instance within tolerance (the strong plan)"
                     : t.chosen == "weak" ? "no instance within tolerance can be assembled (the weak NDBG has no partition)"
                                          : std::to_string(t.fragile_steps) + " of " + std::to_string(p.steps.size()) +
                                                " steps are fragile: they hold at nominal but not for every instance within tolerance";
  r["tolerances"] = {{"model", model_text(a, t)},  {"max_tolerance", t.max_tolerance}, {"chosen", t.chosen},
                     {"strong", t.strong},          {"nominal", t.nominal},                   {"weak", t.weak},
                     {"robust_steps", t.robust_steps}, {"fragile_steps", t.fragile_steps},  {"contact_tolerance", tidy(a.tolerance)},
                     {"verdict", said},             {"steps", steps}};
  if (r.contains("summary") && r["summary"].is_string())
    r["summary"] = r["summary"].get<std::string>() + " Tolerances: " + said + ".";
}

void tolerance_html(std::ostringstream& h, const json& r) {
  if (!r.contains("tolerances")) return;
  const json& t = r["tolerances"];
  h << "<h2>Tolerances</h2><p>" << html_escape(t["model"].get<std::string>()) << ".</p><p><b>"
    << html_escape(t["verdict"].get<std::string>()) << "</b> (strong plan " << html_escape(t.value("strong", "")) << ", nominal "
    << html_escape(t.value("nominal", "").empty() ? "not needed" : t.value("nominal", "")) << ", weak "
    << html_escape(t.value("weak", "").empty() ? "not needed" : t.value("weak", "")) << ").</p>";
  h << "<table><tr><th>step</th><th>moving</th><th>robust</th><th>clearance</th><th>fragile at</th></tr>";
  for (const auto& s : t["steps"]) {
    std::string moving, at;
    for (const auto& m : s["moving"]) moving += (moving.empty() ? "" : ", ") + m.get<std::string>();
    for (const auto& f : s["fragile"]) {
      at += (at.empty() ? "" : "; ") + f["staying"].get<std::string>() + ": " + f["why"].get<std::string>();
      if (f.contains("robust_with_clearance"))
        at += " " + mm(f["clearance"].get<double>()) + " < " + mm(f["tolerance"].get<double>()) +
              " combined tolerance; robust with a clearance of at least " + mm(f["robust_with_clearance"].get<double>()) +
              " or tolerances summing below " + mm(f["robust_with_tolerance"].get<double>());
    }
    h << "<tr><td>" << s["index"].get<int>() << "</td><td>" << html_escape(moving) << "</td><td>"
      << (s["robust"].get<bool>() ? "robust" : "<b>FRAGILE</b>") << "</td><td>"
      << (s["clearance"].is_null() ? std::string("-") : mm(s["clearance"].get<double>())) << "</td><td>" << html_escape(at)
      << "</td></tr>";
  }
  h << "</table>\n";
}

}  // namespace asmplan
