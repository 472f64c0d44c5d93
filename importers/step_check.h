// Integrity scan of a STEP Part 21 file's text, independent of OpenCASCADE: which entity instances
// (#N = ...) the DATA sections define, which references (#M inside an instance) point nowhere, and
// the PRODUCT entities' names. OCCT's reader silently nulls an unresolved reference, so a file cut and
// re-terminated would import with parts missing; this scan names the first bad entity instead.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace asmplan {

struct StepDangling {
  long entity = 0;       // the instance holding the reference: #entity
  std::string type;      // its entity type ("CLOSED_SHELL"; "complex" for a (A()B()) instance)
  long line = 0;         // 1-based line of the file where the instance starts
  long missing = 0;      // the reference #missing, defined nowhere in the file
  std::string product;   // the product whose shape holds the instance ("" when none is found); when the
                         // links to it are cut away too: the last PRODUCT before it in the file
};

struct StepProduct {
  long entity = 0;
  std::string id, name;  // PRODUCT('id', 'name', ...)
  long line = 0;
};

struct StepOccurrence {
  long entity = 0;
  std::string id, name;  // NEXT_ASSEMBLY_USAGE_OCCURRENCE('id', 'name', ...): an instance in an assembly
};

// A shape representation no instance refers to: geometry no product uses. Exporters do not write
// them; a file cut after a part's geometry and before its SHAPE_DEFINITION_REPRESENTATION and PRODUCT
// leaves one (the pen's STEP cut at 85% of its lines: no dangling reference, a part gone).
struct StepOrphan {
  long entity = 0;
  std::string type;      // "ADVANCED_BREP_SHAPE_REPRESENTATION", ...
  long line = 0;
};

struct StepScan {
  std::size_t instances = 0;              // #N = ... instances in DATA sections
  std::size_t dangling_count = 0;         // references to undefined instances, in all
  std::vector<StepDangling> dangling;     // the first few of them, in file order
  std::vector<StepProduct> products;      // PRODUCT instances, in file order
  std::vector<StepOccurrence> occurrences;  // NEXT_ASSEMBLY_USAGE_OCCURRENCE instances, in file order
  std::vector<StepOrphan> orphans;        // shape representations nothing refers to, in file order
  // With dangling references: the names of the products whose shapes hold one (the shape's
  // representation up to its SHAPE_DEFINITION_REPRESENTATION, PRODUCT_DEFINITION_SHAPE,
  // PRODUCT_DEFINITION, its formation and PRODUCT), in file order of the products.
  std::vector<std::string> damaged_products;
};

// Scans `path` (read whole). Throws InputError naming `display` when the file cannot be read.
StepScan scan_step_file(const std::string& path, const std::string& display);

// "#812 (CLOSED_SHELL, line 604, in the shape of product "pin") refers to #1133, which the file does
// not define".
std::string describe(const StepDangling& d);
// "#920 (ADVANCED_BREP_SHAPE_REPRESENTATION, line 1071) is geometry that no product uses"
std::string describe(const StepOrphan& o);

}  // namespace asmplan
