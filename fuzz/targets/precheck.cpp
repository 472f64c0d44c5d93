// Fuzz target: the pre-read checks of part files (importers/precheck.cpp) alone, on the input as a file
// of every format they check, with a triangle limit of 16, so that the scans of text formats (ASCII STL,
// OBJ, COLLADA: only for files large enough to hold more triangles than the limit) run on small inputs.
// No reader behind them: many executions per second.
#include "fuzz/fuzz_common.h"
#include "importers/precheck.h"

#include <filesystem>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path dir = fuzz::scratch_dir("asmplan-fuzz-precheck-");
  const std::filesystem::path file = dir / "part";
  fuzz::write_input(file, data, size);
  for (const char* ext : {"stl", "obj", "off", "ply", "gltf", "glb", "dae", "step"})
    fuzz::run_reader(file.string(), [&] { asmplan::precheck_part_file(file.string(), file.string(), ext, 16); });
  return 0;
}
