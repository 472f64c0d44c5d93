// The report's one suggestions list (see report_suggestions.h): the plan's findings, then the DFA's by
// time saved, each item once; fasteners found by shape and their tools marked as guesses (issue 29).
#include "pipeline/report_suggestions.h"
#include "core/format.h"
#include "core/json_read.h"
#include "pipeline/process.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>

namespace fs = std::filesystem;

namespace asmplan {

namespace {

// The extended blocking relation along d from `asmplan-plan OUT --blocking=X,Y,Z`.
std::optional<BlockingLinks> extended_blocking(const ReportSettings& s, const Vec3& d, std::string& why) {
  std::string exe = (fs::path(s.bin_dir.empty() ? self_dir() : s.bin_dir) / "asmplan-plan").string();
  std::error_code ec;
  if (!fs::is_regular_file(exe, ec)) {
    why = exe + " is missing";
    return std::nullopt;
  }
  char arg[128];
  std::snprintf(arg, sizeof arg, "--blocking=%.17g,%.17g,%.17g", d.x() + 0.0, d.y() + 0.0, d.z() + 0.0);
  ChildOptions co;
  co.capture_stdout = true;
  co.tee_stderr = true;
  co.silence_stderr = s.verbosity < 2;
  co.timeout_s = s.blocking_timeout_s;
  ChildResult r = run_child({exe, s.out_dir, arg, "-q"}, co);
  if (r.timed_out) {
    why = "asmplan-plan " + std::string(arg) + " took longer than " + fmt("%g", s.blocking_timeout_s) + " s";
    return std::nullopt;
  }
  if (r.exit_code != 0) {
    why = "asmplan-plan " + std::string(arg) + " exited " + std::to_string(r.exit_code) +
          (r.last_err_lines.empty() ? "" : ": " + error_summary(r.last_err_lines, r.first_error_line));
    return std::nullopt;
  }
  try {
    json j = json::parse(r.out);
    BlockingLinks links;
    for (const auto& l : j.at("links")) links.emplace_back(l.at("source").get<std::string>(), l.at("target").get<std::string>());
    return links;
  } catch (const std::exception& e) {
    why = "asmplan-plan " + std::string(arg) + " printed no blocking graph: " + e.what();
    return std::nullopt;
  }
}

// " [a guess: ...]" for a message that names a fastener found by shape.
std::string guess_note(const std::vector<std::string>& parts, const std::set<std::string>& guessed) {
  std::string names;
  int n = 0;
  for (const auto& name : parts)
    if (guessed.count(name)) names += (names.empty() ? "" : ", ") + name, ++n;
  if (names.empty()) return "";
  return " [a guess: " + names + (n == 1 ? " taken for a fastener by its shape, and its tool chosen for that shape; declare it"
                                         : " taken for fasteners by their shape, and their tools chosen for that shape; declare them") +
         " in product.json \"fasteners\" to be sure]";
}

// The part the DFA table would merge `parts` (one part) into ("combine_with"); empty if none.
std::string combine_target(const json& dfa, const std::vector<std::string>& parts) {
  if (parts.size() != 1) return "";
  for (const auto& row : dfa.value("parts", json::array()))
    if (row.value("name", "") == parts[0] && row.contains("combine_with") && row["combine_with"].is_string())
      return row["combine_with"].get<std::string>();
  return "";
}

// True when parts[0] and `with` are in one unit the interference policy "join" made (metrics.h joined_unit).
bool in_one_joined_unit(const Plan& p, const std::vector<std::string>& parts, const std::string& with) {
  if (parts.size() != 1 || with.empty()) return false;
  for (const auto& l : p.locked) {
    if (!joined_unit(l)) continue;
    auto has = [&](const std::string& n) { return std::find(l.parts.begin(), l.parts.end(), n) != l.parts.end(); };
    if (has(parts[0]) && has(with)) return true;
  }
  return false;
}

}  // namespace

std::set<std::string> guessed_fasteners(const Plan& p) {
  std::set<std::string> g;
  for (const auto& f : p.fasteners)
    if (f.found_by == "shape") g.insert(f.name);
  return g;
}

json suggestions_json(const ReportSettings& s, const Assembly& a, const ContactSet& c, const Plan& p,
                      const DfaMetrics& m, const json& dfa, json& warnings) {
  std::optional<BlockingLinks> blocking;
  if (p.status != "partial" && m.main_direction >= 0 && m.distinct_directions > 1) {
    std::string why;
    blocking = extended_blocking(s, -m.directions[m.main_direction], why);
    if (!blocking)
      warnings.push_back({{"source", "report"},
                          {"message", "extended blocking along the main removal direction unavailable (" + why +
                                          "); odd-direction blockers come from the contacts (infinitesimal)"}});
  }
  std::set<std::string> guessed = guessed_fasteners(p);
  json suggestions = json::array();
  for (const auto& g : compute_suggestions(a, c, p, m, blocking)) {
    json j = {{"kind", g.kind}, {"source", "plan"}, {"parts", g.parts}, {"message", g.message + guess_note(g.parts, guessed)}};
    if (g.step) j["step"] = g.step;
    if (g.kind == "odd_direction") {
      j["blockers"] = g.blockers;
      j["blockers_source"] = g.blockers_source;
    }
    if (g.kind == "locked_group") j["contacts"] = g.contacts;
    j["guess"] = !guess_note(g.parts, guessed).empty();
    suggestions.push_back(j);
  }
  if (p.status != "complete") return suggestions;   // the DFA of parts never placed (partial, infeasible) advises nothing
  for (const auto& d : dfa.value("suggestions", json::array())) {
    std::vector<std::string> parts = d.value("parts", std::vector<std::string>{});
    if (d.value("kind", "") == "eliminate_part" && in_one_joined_unit(p, parts, combine_target(dfa, parts)))
      continue;   // already one rigid unit: the interference item of the pair says so

    json j = {{"kind", d.value("kind", "")}, {"source", "dfa"}, {"parts", parts}, {"saves", d.value("saves", 0.0)},
              {"message", d.value("message", "") + guess_note(parts, guessed)}, {"guess", !guess_note(parts, guessed).empty()}};
    if (d.value("step", 0)) j["step"] = d["step"];
    suggestions.push_back(j);
  }
  return suggestions;
}

void suggestions_html(std::ostringstream& h, const json& r) {
  h << "<h2>Suggestions</h2>";
  if (r["suggestions"].empty()) {
    h << "<p class=muted>None: neither the plan nor the DFA index finds anything to change.</p>\n";
    return;
  }
  bool any_guess = false;
  for (const auto& g : r["suggestions"]) any_guess |= g.value("guess", false);
  h << "<p class=muted>The plan's findings, then the DFA's by time saved."
    << (any_guess ? " An item marked <i>[a guess: ...]</i> is about a fastener found by its shape (and its tool); "
                    "declare it in product.json to be sure."
                  : "")
    << "</p><ul>";
  for (const auto& g : r["suggestions"]) {
    h << "<li class=sug>";
    if (g.value("source", "") == "dfa") h << "<b>" << fmt("%.2f", g.value("saves", 0.0)) << " s</b> ";
    h << "<code>" << html_escape(g["kind"].get<std::string>()) << "</code> ";
    // A guess is marked once: the message ends with its "[a guess: ...]" note.
    h << html_escape(g["message"].get<std::string>());
    if (g.contains("contacts") && !g["contacts"].empty()) {
      h << "<ul>";
      for (const auto& ct : g["contacts"]) h << "<li>" << html_escape(ct.get<std::string>()) << "</li>";
      h << "</ul>";
    }
    h << "</li>";
  }
  h << "</ul>\n";
}

}  // namespace asmplan
