// The import fuzz targets: the input bytes become the one part file of a product directory, imported by
// import_product as asmplan-import does (no threads, quiet). The directory is per process, under
// /dev/shm when it exists (no disk writes per execution).
#pragma once
#include "core/progress.h"
#include "fuzz/fuzz_common.h"
#include "importers/import.h"

#include <filesystem>
#include <string>

namespace fuzz {

inline int import_one(const std::uint8_t* data, std::size_t size, const char* ext) {
  static const std::filesystem::path dir = scratch_dir("asmplan-fuzz-");
  std::filesystem::path file = dir / (std::string("part.") + ext);
  write_input(file, data, size);
  asmplan::Progress quiet("import", false);
  asmplan::ImportOptions opt;
  opt.product_dir = dir.string();
  opt.verbosity = 0;
  opt.threads = 1;
  opt.progress = &quiet;
  run_reader(file.string(), [&] { asmplan::import_product(opt); });
  return 0;
}

}  // namespace fuzz
