// The report's tolerances section (issue 26; paper, 7; docs/tolerances.md): the tolerance model, which plan was
// written (strong, nominal, weak), the robust and fragile steps and the clearance that would make each fragile
// step robust. Present only when plan.json has a "tolerance" record. Used by pipeline/report.cpp only.
#pragma once
#include "core/assembly.h"
#include "core/plan.h"

#include <nlohmann/json.hpp>
#include <sstream>

namespace asmplan {

// Adds report.json "tolerances" (and a sentence to "summary") when the plan was made with tolerances.
void add_tolerance_section(const Assembly& a, const Plan& p, nlohmann::json& r);

// The Tolerances section of report.html (nothing without report.json "tolerances").
void tolerance_html(std::ostringstream& h, const nlohmann::json& r);

}  // namespace asmplan
