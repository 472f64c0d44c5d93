// Errors and exit codes shared by all executables. Bad input is an InputError naming the file, part and
// value; an infeasible plan is a result, never an exception.
#pragma once
#include <stdexcept>
#include <string>

namespace asmplan {

// Documented exit codes (docs/exit-codes.md).
enum ExitCode : int {
  kExitOk = 0,          // success
  kExitViolations = 1,  // verify found violations
  kExitInput = 2,       // bad input or configuration: a message names the file, part and value
  kExitInfeasible = 3,  // the plan is infeasible (plan.json is still written, with `locked`)
  kExitUsage = 64,      // bad command line
  kExitInternal = 70,   // a bug: please report with the input
  kExitRetry = 75,      // asmplan bundle: a run was killed by a signal; run the job again (EX_TEMPFAIL)
};

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace asmplan
