// Numbers for files and messages (see format.h): the rounding of the JSON work files' numbers and a printf
// of one number that never touches the C locale.
#include "core/format.h"

#include <cmath>
#include <cstdio>

namespace asmplan {

double tidy(double x) {
  if (!std::isfinite(x) || x == 0) return x;
  double mag = std::pow(10.0, std::floor(std::log10(std::fabs(x))) - 9);
  double r = std::round(x / mag) * mag;
  // Near the ends of the double range the rounding overflows (1.7e308) or divides by a zero magnitude
  // (subnormals): keep x, which is finite (found by fuzz_assembly: a box corner written back as null).
  if (!(mag > 0) || !std::isfinite(r)) return x;
  return std::fabs(r) < 1e-300 ? 0.0 : r;
}

std::string fmt(const char* printf_format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, printf_format, x);
  return buf;
}

}  // namespace asmplan
