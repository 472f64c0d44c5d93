// asmplan-make-dfa-samples: writes the DFA sample of samples/ (issue 25: the minimum-part questions from the
// geometry): slider-lid, a slider in a closed channel under a screwed lid (samples/slider_lid.h). With
// --variants, the variants of tests/test_dfa.cpp instead. Rerun after edits:
//   build/bin/asmplan-make-dfa-samples samples
//   build/bin/asmplan-make-dfa-samples --variants /tmp/dfa-variants
#include "samples/slider_lid.h"

#include <string>
#include <vector>

int main(int argc, char** argv) {
  bool variants = argc == 3 && std::string(argv[1]) == "--variants";
  auto make = [variants] {
    std::vector<samples::MeshProduct> out;
    if (!variants) out.push_back(samples::slider_lid({}));
    else
      for (const auto& v : samples::slider_lid_variants()) out.push_back(samples::slider_lid(v.spec));
    return out;
  };
  if (variants) ++argv, --argc;   // the directory is the one argument left
  return samples::sample_main(argc, argv, "asmplan-make-dfa-samples",
                              variants ? "the DFA sample's variants as " : "the DFA sample (slider-lid) as ", make);
}
