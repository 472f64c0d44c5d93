// The report's one suggestions list (issue 29): the plan's findings (pipeline/metrics.h) and the DFA's
// (pipeline/dfa.h), each item once, guesses marked as guesses. Used by pipeline/report.cpp only.
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/plan.h"
#include "pipeline/metrics.h"
#include "pipeline/report.h"

#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

namespace asmplan {

// report.json "suggestions": the plan's suggestions (the extended blocking relation along the main
// removal direction names odd-direction blockers when asmplan-plan can give it; else a warning), then the
// DFA's by time saved ("source": "dfa", "saves"), unless the plan was stopped by a limit ("partial").
nlohmann::json suggestions_json(const ReportSettings& s, const Assembly& a, const ContactSet& c, const Plan& p,
                                const DfaMetrics& m, const nlohmann::json& dfa, nlohmann::json& warnings);

// The Suggestions section of report.html: the list above, guesses marked.
void suggestions_html(std::ostringstream& h, const nlohmann::json& r);

// Fasteners the planner found by shape (plan.json "fasteners[].found_by"), neither declared nor named as
// one: the report marks them, and the tools chosen for them, as guesses.
std::set<std::string> guessed_fasteners(const Plan& p);

}  // namespace asmplan
