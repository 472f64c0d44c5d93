// Numbers for files and messages: tidy() for the numbers of the JSON work files (short for the eye), fmt()
// for one number through a printf format. Plumbing, no paper section.
#pragma once
#include <string>

namespace asmplan {

// Numbers in JSON: full precision for round trips, but short for the eye: rounds to 1e-9 relative.
double tidy(double x);
// One number through a printf format ("%.3g"), for messages and reports; the C locale is never changed.
std::string fmt(const char* printf_format, double x);

}  // namespace asmplan
