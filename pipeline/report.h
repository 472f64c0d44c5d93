// The DFA report: OUT/report.json (for scripts; schema in docs/report-json.md) and OUT/report.html (one
// page for people, same content; images linked relatively to steps/*.png, exploded.png, assembled.png,
// everything else inline, so the page works wherever OUT is copied).
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace asmplan {

struct ReportSettings {
  std::string out_dir;
  std::string bin_dir;       // where asmplan-plan is (for --blocking); empty: next to this executable
  int verbosity = 1;
  double blocking_timeout_s = 120;   // limit for `asmplan-plan --blocking`; then the contacts are used
};

// Reads the work files of OUT and builds the report document. Throws InputError on bad work files.
nlohmann::json build_report(const ReportSettings& s);
// The HTML page for a report document (names HTML-escaped).
std::string report_html(const nlohmann::json& report);
// Builds and writes both files atomically. Returns the report's status ("complete" | "partial" | "infeasible").
std::string write_report(const ReportSettings& s);

// A report for a run that failed: status "failed", the stage, its exit status and its last messages.
void write_failure_report(const std::string& out_dir, const std::string& product, const std::string& stage,
                          int exit_code, const std::string& message, const std::vector<std::string>& stage_lines);

std::string html_escape(const std::string& s);

struct Assembly;
struct Plan;
struct DfaMetrics;
// The summary's first sentence: the product, its parts, fasteners, operations and directions (each count
// with its singular or plural), the plan's status (a partial plan: how many parts it places, what stopped it).
std::string plan_summary_text(const Assembly& a, const Plan& p, const DfaMetrics& m);

inline const char* kReportJson = "report.json";
inline const char* kReportHtml = "report.html";

}  // namespace asmplan
