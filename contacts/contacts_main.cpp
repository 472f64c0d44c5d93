// asmplan-contacts: the contacts stage (paper, 4.3) as a command. Thin: parse, validate, run, map errors.
#include "contacts/contacts.h"
#include "core/error.h"
#include "core/stage_main.h"

#include <CLI/CLI.hpp>

#include <clocale>
#include <cstdio>
#include <exception>
#include <locale>
#include <sstream>

int main(int argc, char** argv) {
  std::setlocale(LC_ALL, "C");
  using namespace asmplan;
  ContactStageOptions o;
  std::string tolerance;   // parsed here, not by CLI11: "not a number" is bad input (exit 2), not usage
  bool quiet = false, verbose = false;
  CLI::App app{
      "asmplan-contacts: find the contact patches and interferences between the parts of a product.\n"
      "\n"
      "Reads OUT/assembly.json and OUT/meshes.bin (written by asmplan-import) and writes OUT/contacts.json:\n"
      "for every pair of parts that touch (surfaces within the tolerance), the planar contact patches (unit\n"
      "normal from part b into part a, the convex-hull vertices of the overlap polygon, its area), edge and\n"
      "point contacts, every interference (penetration deeper than the tolerance) with a depth estimate, and\n"
      "the connection graph. See docs/contacts-json.md.\n"
      "\n"
      "Exit codes: 0 ok; 2 bad input (missing or mismatched files, bad tolerance) or an interference under\n"
      "--interference error (nothing is written then); 64 bad command line; 70 internal error.\n"
      "\n"
      "Example:\n"
      "  asmplan-import samples/peg -o work && asmplan-contacts work -v\n"
      "  asmplan-contacts work --tolerance 0.05 --interference error",
      "asmplan-contacts"};
  app.add_option("OUT", o.work_dir, "work directory holding assembly.json and meshes.bin")->required();
  app.add_option("--tolerance", tolerance, "contact tolerance in mm, > 0 (default: the tolerance resolved in assembly.json)");
  app.add_option("--interference", o.interference,
                 "what an interference does: join (plan the pair as one rigid unit, the default from\n"
                 "assembly.json settings), warn (report and plan them apart) or error (exit 2)")
      ->check(CLI::IsMember({"join", "warn", "error"}));
  app.add_option("--threads", o.threads, "worker threads (default 2; the output does not depend on it)")
      ->check(CLI::Range(1, 64));
  CLI::Option* quiet_flag = app.add_flag("-q,--quiet", quiet, "no progress or warnings on stderr");
  app.add_flag("-v,--verbose", verbose, "timings and counts on stderr")->excludes(quiet_flag);
  if (std::optional<int> done = parse_command_line(app, argc, argv)) return *done;   // --help: 0
  o.verbosity = quiet ? 0 : verbose ? 2 : 1;
  return stage_main("asmplan-contacts", [&] {
    if (!tolerance.empty()) {
      std::istringstream in(tolerance);
      in.imbue(std::locale::classic());
      double t = 0;
      if (!(in >> t) || !(in >> std::ws).eof())
        throw InputError("--tolerance: not a number: \"" + tolerance + "\"");
      o.tolerance = t;
    }
    ContactStageResult r = run_contacts_stage(o);
    if (o.verbosity >= 1)
      std::fprintf(stderr, "asmplan-contacts: %zu contact pairs, %zu interferences -> %s (%.2f s)\n",
                   r.contacts.pairs.size(), r.contacts.interferences.size(), r.path.c_str(), r.seconds);
    return kExitOk;
  });
}
