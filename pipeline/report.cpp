// The DFA report (see report.h): report.json for scripts and report.html for people, built from the work
// files of OUT and the metrics of pipeline/metrics.h. Both are written atomically, JSON first.
#include "pipeline/report.h"
#include "core/error.h"
#include "core/assembly_io.h"
#include "core/contacts_io.h"
#include "core/files.h"
#include "core/format.h"
#include "core/mesh_store.h"
#include "core/plan_io.h"
#include "pipeline/dfa.h"
#include "pipeline/metrics.h"
#include "pipeline/process.h"
#include "pipeline/report_suggestions.h"
#include "pipeline/report_tolerance.h"
#include "pipeline/viewer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <set>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;

namespace asmplan {

namespace {

// A DFA index over a plan that does not place every part is an estimate: those parts are charted as placed.
std::string dfa_estimate_note(const json& dfa) {
  int n = dfa.value("unplaced", 0);
  if (n <= 0) return "";
  return "; an estimate: " + std::to_string(n) + (n == 1 ? " part" : " parts") +
         " the plan does not place, charted as placed";
}


std::string step_image(int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "steps/step-%03d.png", index);
  return buf;
}

// Short numbers for the eye: `digits` decimals, no negative zero.
double round_to(double x, int digits) {
  double f = std::pow(10.0, digits);
  double r = std::round(x * f) / f;
  return r == 0 ? 0.0 : r;
}
json vec_json(const Vec3& v) { return json::array({round_to(v.x(), 9), round_to(v.y(), 9), round_to(v.z(), 9)}); }
json dir_json(const Vec3& d) { return {{"vector", vec_json(d)}, {"label", direction_label(d)}}; }

// A rotation or path step (issue 12): its poses, the length of its translation (mm) and its total turn
// (degrees), summed over the legs.
json path_summary(const std::vector<Pose>& path) {
  double len = 0, turn = 0;
  for (std::size_t k = 1; k < path.size(); ++k) {
    len += (path[k].translation - path[k - 1].translation).norm();
    turn += 2 * std::acos(std::min(1.0, std::fabs(path[k].rotation.dot(path[k - 1].rotation))));
  }
  return {{"poses", path.size()}, {"length_mm", round_to(len, 3)}, {"turn_deg", round_to(turn * 180 / M_PI, 3)}};
}

// " · rotation (30° turn, 44.8 mm)" after the direction of a step that is not one translation.
std::string motion_html(const json& st) {
  if (!st.contains("motion") || st["motion"] == "translation") return "";
  std::string m = " &middot; " + html_escape(st["motion"].get<std::string>());
  if (st.contains("path"))
    m += " (" + fmt("%.0f", st["path"]["turn_deg"].get<double>()) + "&deg; turn, " +
         fmt("%.1f", st["path"]["length_mm"].get<double>()) + " mm)";
  return m;
}

json warning(const std::string& source, const std::string& part, const std::string& message) {
  json w = {{"source", source}, {"message", message}};
  if (!part.empty()) w["part"] = part;
  return w;
}

// The DFA index (pipeline/dfa.h) from the work files; without meshes.bin the symmetry is assumed (warned).
json dfa_section(const fs::path& out, const Assembly& a, const ContactSet& c, const Plan& p, json& warnings,
                 int verbosity) {
  std::vector<Mesh> meshes;
  try {
    meshes = read_mesh_store((out / kMeshStoreFile).string(), a);
  } catch (const InputError& e) {
    warnings.push_back(warning("report", "", std::string("DFA without meshes (alpha = beta = 360 assumed): ") + e.what()));
  }
  // Question 2 asks the plan stage about merged copies of the product, in a scratch temporary of this process
  // (".tmp.PID": never mistaken for an output, swept by the next run if this one is killed), within counted
  // budgets (deterministic: pipeline/dfa_replan.cpp); the seconds are wall-clock safety caps. Ctrl-C stops them.
  DfaOptions o;
  o.stop = [] { return interrupt_signal() != 0; };
  o.separate_budget = 300;
  const fs::path scratch = out / (".dfa-merge.tmp." + std::to_string(::getpid()));
  if (p.status != "complete") o.moves_budget = 0;   // the efficiency is withheld (issue 29): no questions asked
  else if (!meshes.empty()) o.replan = plan_stage_replan(scratch.string(), 120, o.stop);
  o.colors = dfa_colors(read_json_file((out / kAssemblyFile).string()));   // question 3's hint (parts[].color)
  DfaResult r = compute_dfa(a, c, p, meshes, builtin_dfa_table(), o);
  std::error_code ec;
  fs::remove_all(scratch, ec);
  if (verbosity >= 1)   // what the minimum-part questions cost (not in report.json: it stays deterministic)
    std::cerr << "asmplan report: DFA questions: " << fmt("%.1f", r.moves_seconds) << " s of motion checks, "
              << fmt("%.1f", r.separate_seconds) << " s of merges (" << r.reorders << " proven by the plan reordered, "
              << r.replans << " planner runs on merged copies)\n";
  return dfa_to_json(r);
}

// steps[].visible_fraction (issue 24): the share of the step's moving parts its picture shows, from the
// render's OUT/steps/visibility.json (render/ghosts.cpp); null without it.
json visible_fraction(const fs::path& out, int step) {
  std::string f = (out / "steps" / "visibility.json").string();
  std::error_code ec;
  json vis = fs::is_regular_file(f, ec) ? read_json_file(f) : json::object();
  for (const auto& v : vis.value("steps", json::array()))
    if (v.value("step", 0) == step) return v["visible_fraction"];
  return nullptr;
}

// report.json "steps": plan.json's step records (core/plan_io.h) as the report shows them: the direction
// rounded and labelled, the tools step_tools() lists, the fastener always, the path's summary instead of
// its poses, and the step's image (a warning when it is missing). Refuses steps naming unknown parts.
json report_steps(const fs::path& out, const Assembly& a, const Plan& p, const std::string& af, const std::string& pf,
                  json& warnings) {
  std::set<std::string> names;
  for (const auto& part : a.parts) names.insert(part.name);
  const std::set<std::string> guessed = guessed_fasteners(p);
  std::error_code ec;
  json steps = json::array();
  for (const auto& st : p.steps) {
    for (const auto* side : {&st.moving, &st.base})
      for (const auto& n : *side)
        if (!names.count(n))
          throw InputError(pf + ": step " + std::to_string(st.index) + " names part \"" + n + "\", which is not in " + af);
    std::string img = step_image(st.index);
    json js = step_to_json(st);
    js["insert_direction"] = vec_json(st.insert_direction);
    js["direction"] = direction_label(st.insert_direction);
    js["tools"] = step_tools(st, p);
    js["fastener"] = st.fastener;
    js["guess"] = !st.fastener.empty() && guessed.count(st.fastener) > 0;   // found by shape or name: so is its tool
    if (!st.path.empty()) js["path"] = path_summary(st.path);   // issue 12
    js["visible_fraction"] = visible_fraction(out, st.index);
    if (fs::is_regular_file(out / img, ec)) js["image"] = img;
    else {
      js["image"] = nullptr;
      warnings.push_back(warning("render", "", "step " + std::to_string(st.index) + " has no image " + img));
    }
    steps.push_back(js);
  }
  return steps;
}

json metrics_json(const DfaMetrics& m) {
  json dirs = json::array();
  for (const auto& d : m.directions) dirs.push_back(dir_json(d));
  return {{"parts", m.parts}, {"fasteners", m.fasteners}, {"fastener_ratio", round_to(m.fastener_ratio, 6)},
          {"operations", m.operations}, {"distinct_directions", m.distinct_directions}, {"directions", dirs},
          {"main_direction", m.main_direction >= 0 ? dir_json(m.directions[m.main_direction]) : json(nullptr)},
          {"reorientations", m.reorientations}, {"top_down_steps", m.top_down_steps},
          {"top_down_share", round_to(m.top_down_share, 6)}, {"tools", m.tools}, {"tool_changes", m.tool_changes},
          {"nonlinear_steps", m.nonlinear_steps}, {"motion_steps", m.motion_steps},
          {"rotation_steps", m.rotation_steps}, {"path_steps", m.path_steps}, {"tree_depth", m.tree_depth},
          {"stack_assembly", m.stack_assembly}, {"locked_groups", m.locked_groups},
          {"unsplit_groups", m.unsplit_groups}, {"joined_units", m.joined_units},
          {"interferences", m.interferences}, {"held_steps", m.held_steps}, {"held_parts", m.held_parts}};
}

// report.json "parts": a part detected or declared as a fastener is of kind "fastener".
json parts_json(const Assembly& a, const Plan& p) {
  json parts = json::array();
  std::set<std::string> fset;
  for (const auto& f : a.fasteners) fset.insert(f.part);
  for (const auto& f : p.fasteners) fset.insert(f.name);
  const std::set<std::string> guessed = guessed_fasteners(p);
  for (const auto& part : a.parts)
    parts.push_back({{"name", part.name}, {"source", part.source},
                     {"kind", fset.count(part.name) ? std::string("fastener") : part.kind},
                     {"guess", guessed.count(part.name) > 0 && part.kind != "fastener"},
                     {"triangles", part.triangles}, {"volume", tidy(part.volume)}});
  return parts;
}

json images_json(const fs::path& out, json& warnings) {
  std::error_code ec;
  json images = json::object();
  for (const char* n : {"exploded", "assembled"}) {
    std::string f = std::string(n) + ".png";
    if (fs::is_regular_file(out / f, ec)) images[n] = f;
    else {
      images[n] = nullptr;
      warnings.push_back(warning("render", "", "no " + f));
    }
  }
  return images;
}

// The first sentence of the summary: the product, its operations and directions, the plan's status.
std::string plan_summary(const Assembly& a, const Plan& p, const DfaMetrics& m) {
  auto count = [](int n, const char* one, const char* many) { return std::to_string(n) + " " + (n == 1 ? one : many); };
  std::string summary = a.name + ": " + count(m.parts, "part", "parts") + " (" + count(m.fasteners, "fastener", "fasteners") +
                        "), " + count(m.operations, "operation", "operations") + " from " +
                        count(m.distinct_directions, "direction", "directions");
  if (p.status == "infeasible") {
    const std::size_t groups = distinct_locked(p).size();
    summary += "; the plan is INFEASIBLE: " + std::to_string(groups) + (groups == 1 ? " group" : " groups") +
               " of parts cannot be taken apart";
  } else if (p.status == "partial") {
    const std::size_t unsplit = unsplit_parts(p).size();   // parts left in groups it did not take apart
    summary += "; the plan is PARTIAL: it places " + std::to_string(a.parts.size() - std::min(unsplit, a.parts.size())) +
               " of " + std::to_string(a.parts.size()) + " parts" +
               (unsplit ? " (" + std::to_string(unsplit) + " not taken apart)" : std::string()) + ", " +
               (stopped_by_time_limit(p) ? std::string("stopped at the time limit: raise --time-limit")
                : first_budget_limit(p) ? "the search stopped at its budget of " + first_budget_limit(p)->search +
                                              ": raise it or --time-limit (docs/search.md)"
                : p.limits.empty() ? std::string("the search stopped")
                                   : p.limits.front().search + ": " + p.limits.front().detail) +
               (p.limits.size() > 1 ? " (" + std::to_string(p.limits.size()) + " limits, listed)" : "");
  } else {
    summary += "; the plan is complete";
    if (m.stack_assembly) summary += " (a stack assembly)";
  }
  return summary;
}

json product_json(const Assembly& a) {
  std::size_t tris = 0;
  for (const auto& part : a.parts) tris += part.triangles;
  return {{"name", a.name}, {"units", a.units}, {"up", vec_json(a.up)}, {"tolerance", tidy(a.tolerance)},
          {"parts", a.parts.size()}, {"triangles", tris}, {"box", box_to_json(a.box())}};
}

// report.json "plan": the plan's status and counts, and its search statistics as plan.json writes them
// (core/plan_io.h), the costs rounded.
json plan_overview(const Plan& p) {
  json search = search_to_json(p.search);   // issue 13
  search["cost"] = tidy(p.search.cost);
  search["first_cost"] = tidy(p.search.first_cost);
  return {{"status", p.status}, {"strategy", p.strategy}, {"steps", p.steps.size()}, {"limits", p.limits.size()},
          {"directions_evaluated", p.directions_evaluated}, {"sweeps", p.sweeps}, {"search", search}};
}

// The plan's locked groups, limits and fasteners, as plan.json writes them (core/plan_io.h; a fastener's
// "why" always, empty or not), and the interferences as contacts.json does (core/contacts_io.h).
void plan_records(const Plan& p, const ContactSet& c, json& r) {
  // Each group once (metrics.h), by what it is: proven locked, left unsplit by a limit, joined by the policy.
  r["locked"] = r["unsplit"] = r["joined"] = json::array();
  for (const auto& l : distinct_locked(p))
    r[cut_by_limit(p, l) ? "unsplit" : joined_unit(l) ? "joined" : "locked"].push_back(locked_to_json(l));
  r["limits"] = array_of(p.limits, limit_to_json);
  r["interferences"] = array_of(c.interferences, interference_to_json);
  r["fasteners"] = array_of(p.fasteners, [](const FastenerUse& f) {
    json jf = fastener_use_to_json(f);
    jf["why"] = f.why;
    return jf;
  });
}

}  // namespace

std::string plan_summary_text(const Assembly& a, const Plan& p, const DfaMetrics& m) { return plan_summary(a, p, m); }

json build_report(const ReportSettings& s) {
  fs::path out(s.out_dir);
  std::string af = (out / kAssemblyFile).string(), cf = (out / kContactsFile).string(), pf = (out / kPlanFile).string();
  Assembly a = assembly_from_json(read_json_file(af), af);
  ContactSet c = contacts_from_json(read_json_file(cf), cf, a);
  Plan p = plan_from_json(read_json_file(pf), pf);

  json warnings = json::array();
  for (const auto& part : a.parts)
    for (const auto& w : part.warnings) warnings.push_back(warning("import", part.name, w));
  for (const auto& w : p.warnings) warnings.push_back(warning("plan", "", w));
  json steps = report_steps(out, a, p, af, pf, warnings);
  DfaMetrics m = compute_metrics(a, c, p);
  json images = images_json(out, warnings);
  std::string summary = plan_summary(a, p, m);
  // settings.interference "warn": the planner went through the interferences as if they were not there.
  const std::size_t ignored = c.interference_policy == "warn" ? c.interferences.size() : 0;
  if (ignored)
    summary += "; it IGNORES " + std::to_string(ignored) + (ignored == 1 ? " interference" : " interferences") +
               " (settings.interference \"warn\"), so it may not be buildable: asmplan verify replays it";
  json dfa = dfa_section(out, a, c, p, warnings, s.verbosity);
  json suggestions = suggestions_json(s, a, c, p, m, dfa, warnings);
  if (p.status != "complete") {   // issue 29: no efficiency for parts a stopped or infeasible plan never placed
    dfa["withheld"] = p.status == "partial"
                          ? "the plan was stopped before it placed every part: no efficiency or DFA suggestions"
                          : "the plan is infeasible (not every part can be placed): no efficiency or DFA suggestions";
    summary += "; no DFA efficiency (the plan is " + p.status + ").";
  } else {
    summary += "; DFA efficiency " + fmt("%.1f", 100 * dfa["efficiency"].get<double>()) + "% (N_min " +
               std::to_string(dfa["n_min"].get<int>()) + ", " + fmt("%.1f", dfa["total_time"].get<double>()) + " s" +
               dfa_estimate_note(dfa) + ").";
  }

  json r = {{"format", "asmplan-report"},
            {"version", 1},
            {"status", p.status},
            {"summary", summary},
            {"product", product_json(a)},
            {"plan", plan_overview(p)},
            {"parts", parts_json(a, p)},
            {"steps", steps},
            {"tree", tree_to_json(p.tree)},
            {"metrics", metrics_json(m)},
            {"suggestions", suggestions},
            {"dfa", dfa}};
  plan_records(p, c, r);
  add_tolerance_section(a, p, r);   // issue 26: only for a plan made with tolerances
  r["ignored_interferences"] = ignored;
  r["warnings"] = warnings;
  r["images"] = images;
  r["viewer"] = viewer_json(s.out_dir);
  return r;
}

std::string html_escape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      case '\'': o += "&#39;"; break;
      default: o += c;
    }
  }
  return o;
}

namespace {

std::string names_html(const json& list) {
  std::string s;
  for (const auto& n : list) s += (s.empty() ? "" : ", ") + html_escape(n.get<std::string>());
  return s.empty() ? "&mdash;" : s;
}

// A step whose subassembly needs holding (docs/stability.md): the parts to hold, marked.
std::string hold_note(const json& st) {
  if (!st.contains("stable") || st["stable"].get<bool>()) return "";
  return "<br><span class=hold>needs holding: " + names_html(st["hold"]) + "</span>";
}

// Names for the page, at most `max` of them: a base of 400 parts is not worth 400 names per row.
std::string names_html_short(const json& list, std::size_t max = 6) {
  if (list.size() <= max) return names_html(list);
  json first = json::array();
  for (std::size_t k = 0; k < max; ++k) first.push_back(list[k]);
  return names_html(first) + " <span class=muted>and " + std::to_string(list.size() - max) + " more</span>";
}

// The tree as the page shows it, in assembly order: a node's base items at the same level, then its step
// adding the moving side; a moving subassembly is a nested list. A linear plan reads as a flat sequence.
// An explicit stack of things to do (a linear plan's tree is as deep as its part count).
void tree_items(std::ostringstream& h, const json& nodes, int root) {
  enum Do { kVisit, kStep, kClose };
  std::vector<std::pair<Do, int>> todo = {{kVisit, root}};
  auto label_of = [&](const json& n) {
    return n.contains("label") ? " <b>" + html_escape(n["label"].get<std::string>()) + "</b>" : std::string();
  };
  while (!todo.empty()) {
    auto [what, id] = todo.back();
    todo.pop_back();
    if (what == kClose) {
      h << "</ul></li>";
      continue;
    }
    const json& n = nodes[static_cast<std::size_t>(id)];
    if (what == kVisit) {
      if (!n.contains("children")) {
        h << "<li>" << names_html_short(n["parts"], 12) << label_of(n) << "</li>";
      } else {   // the base side's items, then this step
        todo.push_back({kStep, id});
        todo.push_back({kVisit, n["children"][0].get<int>()});
      }
      continue;
    }
    int moving = n["children"][1].get<int>();
    const json& mv = nodes[static_cast<std::size_t>(moving)];
    h << "<li><span class=op>step " << n["step"] << "</span> + ";
    if (!mv.contains("children")) {
      h << names_html_short(mv["parts"], 12) << label_of(n) << "</li>";
    } else {
      h << "subassembly of " << mv["size"] << " parts" << label_of(n) << "<ul>";
      todo.push_back({kClose, moving});
      todo.push_back({kVisit, moving});
    }
  }
}

const char* kStyle = R"(body{font:15px/1.45 system-ui,sans-serif;margin:2em auto;max-width:1100px;padding:0 1em;color:#222}
h1{margin-bottom:.2em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.8em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.3em .6em;text-align:left;vertical-align:top}
th{background:#f3f3f3}.status{display:inline-block;padding:.2em .7em;border-radius:4px;font-weight:bold;color:#fff}
.complete{background:#2a7a2a}.partial{background:#8a6d00}.infeasible{background:#b36b00}.failed{background:#b00020}
.muted{color:#777}.hold{color:#a40;font-weight:bold}.op{font-family:monospace}table.steps{width:100%}tr.stepimg td{padding:.2em .6em .8em}
img.step{display:block;max-width:100%;height:auto;border:1px solid #ddd}
pre,p.summary{white-space:pre-wrap;overflow-wrap:anywhere}pre{background:#f6f6f6;padding:.6em}
img.big{max-width:100%;border:1px solid #ddd}ul.tree,ul.tree ul{list-style:none;padding-left:1.2em;border-left:1px dotted #aaa}
li.sug{margin:.4em 0}code{background:#f6f6f6;padding:0 .2em})";

// The DFA section of the page: E, N_min and the times (none for a stopped plan); the per-part worksheet.
void dfa_html(std::ostringstream& h, const json& d) {
  auto yn = [](const json& q) {
    std::string s = q["answer"].get<bool>() ? "yes" : "no";
    if (q["assumed"].get<bool>()) s += "<sup title='assumed'>*</sup>";
    return "<span title='" + html_escape(q["why"].get<std::string>()) + "'>" + s + "</span>";
  };
  h << "<h2>Design for assembly (Boothroyd-Dewhurst)</h2>";
  if (d.contains("withheld")) h << "<p><b>No design efficiency</b>: " << html_escape(d["withheld"].get<std::string>()) << ".</p>";
  else h << "<p><b>Design efficiency E = " << fmt("%.1f", 100 * d["efficiency"].get<double>())
    << "%</b>" << html_escape(dfa_estimate_note(d)) << " = " << fmt("%g", d["ideal_time"].get<double>()) << " s &times; N<sub>min</sub> " << d["n_min"] << " / "
    << fmt("%.2f", d["total_time"].get<double>()) << " s (handling " << fmt("%.2f", d["handling_time"].get<double>())
    << " s, insertion " << fmt("%.2f", d["insertion_time"].get<double>()) << " s, reorientations "
    << fmt("%.2f", d["operation_time"].get<double>()) << " s). "
    << (d.value("combinable", 0) > 0 ? "Redesign target: E = " + fmt("%.1f", 100 * d.value("efficiency_if_merged", 0.0)) +
                                           "% with the " + std::to_string(d.value("combinable", 0)) + " parts proven combinable merged away"
                                     : std::string("No part was proven combinable: no redesign target"))
    << " (" << d.value("replans", 0) << " planner runs on merged copies).</p>"
    << "<table><tr><th>part</th><th>step</th><th>&alpha;</th><th>&beta;</th><th>size / thickness (mm)</th><th>moves?</th>"
       "<th>other material?</th><th>must be separate?</th><th>N<sub>min</sub></th><th>handling</th><th>insertion</th>"
       "<th>time (s)</th></tr>";
  for (const auto& p : d["parts"]) {
    const json& q = p;   // the three questions are keys of the part
    h << "<tr><td>" << html_escape(p["name"].get<std::string>()) << (p["fastener"].get<bool>() ? " <span class=muted>(fastener)</span>" : "")
      << "</td><td>" << (p["step"].get<int>() ? std::to_string(p["step"].get<int>()) + " " + html_escape(p["direction"].get<std::string>()) : "base")
      << "</td><td>" << p["alpha"] << "</td><td>" << p["beta"] << "</td><td>" << fmt("%.3g", p["size"].get<double>()) << " / "
      << fmt("%.3g", p["thickness"].get<double>()) << "</td><td>" << yn(q["moves"]) << "</td><td>" << yn(q["material"])
      << "</td><td>" << yn(q["separate"]) << "</td><td>" << (p["essential"].get<bool>() ? "1" : "0") << "</td><td title='"
      << html_escape(p["handling"]["why"].get<std::string>()) << "'><code>" << html_escape(p["handling"]["code"].get<std::string>())
      << "</code> " << fmt("%.2f", p["handling"]["time"].get<double>()) << "</td><td title='"
      << html_escape(p["insertion"]["why"].get<std::string>()) << "'><code>" << html_escape(p["insertion"]["code"].get<std::string>())
      << "</code> " << fmt("%.2f", p["insertion"]["time"].get<double>()) << "<br><span class=muted>"
      << html_escape(p["insertion"]["why"].get<std::string>()) << "</span></td><td>" << fmt("%.2f", p["time"].get<double>()) << "</td></tr>";
  }
  for (const auto& o : d["operations"])
    h << "<tr><td colspan=9 class=muted>" << html_escape(o["kind"].get<std::string>()) << " before step " << o["step"] << ": "
      << html_escape(o["why"].get<std::string>()) << "</td><td></td><td><code>" << html_escape(o["code"].get<std::string>())
      << "</code> " << fmt("%.2f", o["time"].get<double>()) << "</td><td>" << fmt("%.2f", o["time"].get<double>()) << "</td></tr>";
  h << "</table><p class=muted>* assumed: the data does not say (hover an answer or a code for its reason). Table: "
    << html_escape(d["table"].get<std::string>()) << "</p>";
  h << "<p class=muted>The DFA suggestions, by time saved, are in the Suggestions list above.</p>";
  h << "<details><summary>What the DFA index assumes</summary><ul>";
  for (const auto& a : d["assumptions"]) h << "<li>" << html_escape(a.get<std::string>()) << "</li>";
  h << "</ul></details>\n";
}

// The page's head, title and status line.
void head_html(std::ostringstream& h, const json& r, const std::string& name, const std::string& status) {
  h << "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8><title>asmplan report: " << html_escape(name)
    << "</title><style>" << kStyle << "</style></head><body>\n";
  h << "<h1>" << html_escape(name) << "</h1>\n<p class=summary><span class='status " << html_escape(status) << "'>"
    << html_escape(status) << (r.value("ignored_interferences", 0) ? " (interferences ignored)" : "") << "</span> "
    << html_escape(r.value("summary", "")) << "</p>\n";
}

// The page of a failed run: the stage, its exit status and its last messages.
void failed_html(std::ostringstream& h, const json& r) {
  h << "<h2>Run failed</h2><p>Stage <b>" << html_escape(r.value("failed_stage", "")) << "</b> exited with status "
    << r.value("exit", 0) << ". This directory holds no valid report for the product.</p><pre>";
  for (const auto& l : r.value("stage_messages", json::array())) h << html_escape(l.get<std::string>()) << "\n";
  h << "</pre></body></html>\n";
}

void summary_html(std::ostringstream& h, const json& r) {
  const json& pr = r["product"];
  h << "<h2>Summary</h2><table>"
    << "<tr><th>parts</th><td>" << pr["parts"] << "</td></tr>"
    << "<tr><th>triangles</th><td>" << pr["triangles"] << "</td></tr>"
    << "<tr><th>units</th><td>" << html_escape(pr["units"].get<std::string>()) << " (model in mm)</td></tr>"
    << "<tr><th>contact tolerance</th><td>" << fmt("%.4g", pr["tolerance"].get<double>()) << " mm</td></tr>"
    << "<tr><th>plan</th><td>" << html_escape(r["plan"]["status"].get<std::string>()) << ", "
    << html_escape(r["plan"]["strategy"].get<std::string>()) << " strategy, " << r["plan"]["steps"] << " steps</td></tr>";
  if (json se = r["plan"].value("search", json::object()); se.value("searched", false))
    h << "<tr><th>sequence search</th><td>cost " << fmt("%g", se["cost"].get<double>()) << " (first plan found: "
      << fmt("%g", se["first_cost"].get<double>()) << "), " << se["subassemblies"] << " subassemblies and " << se["splits"]
      << " splits explored; " << html_escape(se["objective"].get<std::string>()) << "</td></tr>";
  h << "</table>\n";
}

void limits_html(std::ostringstream& h, const json& r) {
  if (!r.contains("limits") || r["limits"].empty()) return;
  h << "<h2>Search limits</h2><p>The planner stopped these searches at their budget or time limit; the plan "
       "is what it had found by then.</p><table><tr><th>search</th><th>how far it got</th></tr>";
  for (const auto& l : r["limits"])
    h << "<tr><td>" << html_escape(l["search"].get<std::string>()) << "</td><td>" << html_escape(l["detail"].get<std::string>())
      << "</td></tr>";
  h << "</table>\n";
}

void locked_html(std::ostringstream& h, const json& r) {
  const std::pair<const char*, const char*> sections[] = {
      {"locked", "Locked groups"},
      {"unsplit", "Groups not taken apart (the search stopped at a limit: not proven locked)"},
      {"joined", "Joined units (settings.interference \"join\": each planned as one rigid part)"}};
  for (const auto& [key, title] : sections) {
    if (!r.contains(key) || r[key].empty()) continue;
    h << "<h2>" << html_escape(title) << "</h2><table><tr><th>parts</th><th>why</th></tr>";
    for (const auto& l : r[key])
      h << "<tr><td>" << names_html(l["parts"]) << "</td><td>" << html_escape(l["reason"].get<std::string>()) << "</td></tr>";
    h << "</table>\n";
  }
}

void metrics_html(std::ostringstream& h, const json& r) {
  const json& m = r["metrics"];
  h << "<h2>Metrics</h2><table>";
  auto row = [&](const char* label, const std::string& value) { h << "<tr><th>" << label << "</th><td>" << value << "</td></tr>"; };
  row("parts", m["parts"].dump());
  row("fasteners", m["fasteners"].dump() + " (ratio " + fmt("%.2f", m["fastener_ratio"].get<double>()) + ")");
  row("operations", m["operations"].dump());
  std::string dl;
  for (const auto& d : m["directions"]) dl += (dl.empty() ? "" : ", ") + html_escape(d["label"].get<std::string>());
  row("distinct insertion directions", m["distinct_directions"].dump() + (dl.empty() ? "" : ": " + dl));
  row("main direction", m["main_direction"].is_null() ? "&mdash;" : html_escape(m["main_direction"]["label"].get<std::string>()));
  row("reorientations", m["reorientations"].dump());
  row("top-down insertions", m["top_down_steps"].dump() + " (" + fmt("%.0f%%", 100 * m["top_down_share"].get<double>()) + ")");
  row("tools", m["tools"].empty() ? "none" : names_html(m["tools"]));
  row("tool changes", m["tool_changes"].dump());
  row("non-linear steps (subassemblies)", m["nonlinear_steps"].dump());
  if (m.contains("motion_steps"))
    row("steps beyond one translation", m["motion_steps"].dump() + " (rotations " + m["rotation_steps"].dump() +
                                            ", paths " + m["path_steps"].dump() + ")");
  row("tree depth", m["tree_depth"].dump());
  row("stack assembly", m["stack_assembly"].get<bool>() ? "yes" : "no");
  row("locked groups", m["locked_groups"].dump());
  if (m.value("unsplit_groups", 0)) row("groups not taken apart (a limit)", m["unsplit_groups"].dump());
  if (m.value("joined_units", 0)) row("joined units", m["joined_units"].dump());
  row("interferences", m["interferences"].dump());
  if (m.contains("held_steps"))
    row("steps needing holding", m["held_steps"].dump() + (m["held_parts"].empty() ? "" : ": " + names_html(m["held_parts"])));
  h << "</table>\n";
}

// Each step's image on its own row spanning the table, as wide as the page allows (its caption is baked
// in), and a link to the full-size PNG.
void steps_html(std::ostringstream& h, const json& r) {
  h << "<h2>Steps</h2><p class=muted>Click an image for the full-size picture.</p><table class=steps><tr><th>step</th>"
       "<th>parts added</th><th>onto</th><th>direction</th><th>tools</th><th>fastener</th></tr>";
  for (const auto& st : r["steps"]) {
    h << "<tr><td>" << st["index"] << "</td><td>" << names_html_short(st["moving"], 12) << "</td><td>"
      << names_html_short(st["base"]) << "</td><td>" << html_escape(st["direction"].get<std::string>())
      << motion_html(st) << "</td><td>"
      << names_html(st["tools"]) << "</td><td>"   // a guess is marked once, at the fastener (its tool with it)
      << (st["fastener"].get<std::string>().empty() ? "&mdash;" : html_escape(st["fastener"].get<std::string>()))
      << (st.value("guess", false) ? " <i>(a guess: found by shape)</i>" : "")
      << hold_note(st) << "</td></tr>\n<tr class=stepimg><td colspan=6>";
    if (st["image"].is_string())
      h << "<a href='" << html_escape(st["image"].get<std::string>()) << "' title='step " << st["index"]
        << ", full size'><img class=step loading=lazy src='" << html_escape(st["image"].get<std::string>())
        << "' alt='step " << st["index"] << "'></a>";
    else h << "<span class=muted>no image</span>";
    h << "</td></tr>\n";
  }
  h << "</table>\n";
}

void tree_html(std::ostringstream& h, const json& r) {
  h << "<h2>Assembly tree</h2><p class=muted>In assembly order; a nested list is a subassembly built on its "
       "own and then added as one.</p><ul class=tree>";
  if (!r["tree"]["nodes"].empty()) tree_items(h, r["tree"]["nodes"], r["tree"]["root"].get<int>());
  h << "</ul>\n";
}

// The exploded and the assembled view.
void views_html(std::ostringstream& h, const json& r) {
  h << "<h2>Exploded view</h2>";
  for (const char* n : {"exploded", "assembled"}) {
    if (r["images"][n].is_string())
      h << "<p><a href='" << html_escape(r["images"][n].get<std::string>()) << "'><img class=big src='"
        << html_escape(r["images"][n].get<std::string>()) << "' alt='" << n << " view'></a></p>";
    else h << "<p class=muted>no " << n << " image</p>";
  }
}

void warnings_html(std::ostringstream& h, const json& r) {
  h << "<h2>Warnings</h2>";
  if (r["warnings"].empty()) h << "<p class=muted>None.</p>";
  else {
    h << "<ul>";
    for (const auto& w : r["warnings"])
      h << "<li><code>" << html_escape(w["source"].get<std::string>()) << "</code> "
        << (w.contains("part") ? "<b>" + html_escape(w["part"].get<std::string>()) + "</b>: " : "")
        << html_escape(w["message"].get<std::string>()) << "</li>";
    h << "</ul>\n";
  }
}

void interferences_html(std::ostringstream& h, const json& r) {
  if (r["interferences"].empty()) return;
  h << "<h2>Interferences</h2><table><tr><th>parts</th><th>depth (mm)</th><th>near</th></tr>";
  for (const auto& i : r["interferences"])
    h << "<tr><td>" << html_escape(i["a"].get<std::string>()) << ", " << html_escape(i["b"].get<std::string>())
      << "</td><td>" << fmt("%.4g", i["depth"].get<double>()) << "</td><td>(" << fmt("%.4g", i["at"][0].get<double>())
      << ", " << fmt("%.4g", i["at"][1].get<double>()) << ", " << fmt("%.4g", i["at"][2].get<double>()) << ")</td></tr>";
  h << "</table>\n";
}

void parts_html(std::ostringstream& h, const json& r) {
  h << "<h2>Parts</h2><table><tr><th>name</th><th>kind</th><th>source</th><th>triangles</th></tr>";
  for (const auto& p : r["parts"])
    h << "<tr><td>" << html_escape(p["name"].get<std::string>()) << "</td><td>" << html_escape(p["kind"].get<std::string>())
      << (p.value("guess", false) ? " <i>(a guess)</i>" : "")
      << "</td><td>" << html_escape(p["source"].get<std::string>()) << "</td><td>" << p["triangles"] << "</td></tr>";
  h << "</table>\n<p class=muted>Written by asmplan. Data: <a href='report.json'>report.json</a>, "
       "<a href='timings.json'>timings.json</a>.</p>\n</body></html>\n";
}

}  // namespace

std::string report_html(const json& r) {
  std::ostringstream h;
  const std::string status = r.value("status", "failed");
  const std::string name = r.contains("product") ? r["product"].value("name", "") : "";
  head_html(h, r, name, status);
  if (status == "failed") {
    failed_html(h, r);
    return h.str();
  }
  summary_html(h, r);
  limits_html(h, r);
  locked_html(h, r);
  tolerance_html(h, r);   // issue 26 (pipeline/report_tolerance.cpp)
  metrics_html(h, r);
  suggestions_html(h, r);
  if (r.contains("dfa")) dfa_html(h, r["dfa"]);
  h << viewer_html(r);   // the 3D view (pipeline/viewer.cpp)
  steps_html(h, r);
  tree_html(h, r);
  views_html(h, r);
  interferences_html(h, r);
  warnings_html(h, r);
  parts_html(h, r);
  return h.str();
}

std::string write_report(const ReportSettings& s) {
  json r = build_report(s);
  std::string html = report_html(r);
  fs::path out(s.out_dir);
  write_viewer_files(s.out_dir, r["viewer"]);
  write_json_file((out / kReportJson).string(), r);
  write_file_atomic((out / kReportHtml).string(), html);
  return r["status"].get<std::string>();
}

namespace {

// "stage S failed with exit status N: why" -> "why": the summary says the stage and status already.
std::string without_stage_head(const std::string& message, const std::string& stage, int code) {
  const std::string head = "stage " + stage + " failed with exit status " + std::to_string(code);
  if (message.rfind(head, 0) != 0) return message;
  std::string rest = message.substr(head.size());
  if (rest.rfind(": ", 0) == 0) rest = rest.substr(2);
  return rest.empty() ? "no message" : rest;
}

}  // namespace

void write_failure_report(const std::string& out_dir, const std::string& product, const std::string& stage,
                          int exit_code, const std::string& message, const std::vector<std::string>& stage_lines) {
  json r = {{"format", "asmplan-report"},
            {"version", 1},
            {"status", "failed"},
            {"failed_stage", stage},
            {"exit", exit_code},
            {"summary", product + ": the run FAILED at stage " + stage + " (exit status " + std::to_string(exit_code) +
                            "): " + without_stage_head(message, stage, exit_code)},
            {"product", {{"name", product}}},
            {"stage_messages", stage_lines}};
  fs::path out(out_dir);
  write_json_file((out / kReportJson).string(), r);
  write_file_atomic((out / kReportHtml).string(), report_html(r));
}

}  // namespace asmplan
