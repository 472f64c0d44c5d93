// asmplan-import-bench: import throughput against assimp's bare ReadFile (no post-processing) of the
// same files, in the same run. Used by bench/import-run. Prints one JSON object on stdout.
#include "importers/import.h"
#include "importers/readers.h"
#include "core/error.h"

#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  std::string dir, out;
  int repeat = 4, threads = 0;
  CLI::App app{"asmplan-import-bench: time asmplan's import of PRODUCT_DIR against assimp's bare ReadFile of the\n"
               "same files (best of --repeat runs each, alternating). Prints JSON with seconds and the ratio\n"
               "assimp_seconds / import_seconds (1 = as fast as bare reading)."};
  app.add_option("PRODUCT_DIR", dir, "product directory (e.g. from asmplan-generate-product)")->required();
  app.add_option("-o,--out", out, "also time writing the work files here");
  app.add_option("--repeat", repeat, "runs of each")->check(CLI::Range(1, 20));
  app.add_option("--threads", threads, "import worker threads (0: default, up to 4)")->check(CLI::Range(0, 64));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 64;
  }
  try {
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && asmplan::is_supported_extension(asmplan::extension_of(e.path().string())) &&
          !asmplan::is_step_extension(asmplan::extension_of(e.path().string())))
        files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    using clock = std::chrono::steady_clock;
    auto cpu = [] {
      timespec t;
      clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
      return t.tv_sec + 1e-9 * t.tv_nsec;
    };
    double best_assimp = 1e300, best_import = 1e300, best_write = 1e300, cpu_assimp = 1e300, cpu_import = 1e300;
    std::size_t tris_assimp = 0, tris_import = 0;
    for (int r = 0; r < repeat; ++r) {
      auto t0 = clock::now();
      double c0 = cpu();
      std::size_t tris = 0;
      // Both ways of calling assimp are timed, and the faster one is the baseline: one importer reused
      // for every file, or a fresh importer per file.
      auto read_one = [&](Assimp::Importer& imp, const std::string& f) {
        const aiScene* s = imp.ReadFile(f, 0);
        if (!s) throw asmplan::InputError(f + ": assimp: " + imp.GetErrorString());
        for (unsigned m = 0; m < s->mNumMeshes; ++m) tris += s->mMeshes[m]->mNumFaces;
      };
      if (r % 2 == 0) {
        Assimp::Importer imp;
        for (const auto& f : files) read_one(imp, f);
      } else {
        for (const auto& f : files) {
          Assimp::Importer imp;
          read_one(imp, f);
        }
      }
      double last_assimp_wall = std::chrono::duration<double>(clock::now() - t0).count(), last_assimp_cpu = cpu() - c0;
      best_assimp = std::min(best_assimp, last_assimp_wall);
      cpu_assimp = std::min(cpu_assimp, last_assimp_cpu);
      tris_assimp = tris;
      t0 = clock::now();
      c0 = cpu();
      asmplan::ImportOptions o;
      o.product_dir = dir;
      o.verbosity = 0;
      o.threads = threads;
      asmplan::ImportResult res = asmplan::import_product(o);
      double wall_import = std::chrono::duration<double>(clock::now() - t0).count(), cpu_imp = cpu() - c0;
      best_import = std::min(best_import, wall_import);
      cpu_import = std::min(cpu_import, cpu_imp);
      std::fprintf(stderr, "asmplan-import-bench: run %d: assimp (%s importer) %.3f s wall %.3f s cpu, import %.3f s wall %.3f s cpu\n",
                   r + 1, r % 2 == 0 ? "one" : "fresh", last_assimp_wall, last_assimp_cpu, wall_import, cpu_imp);
      tris_import = 0;
      for (const auto& p : res.assembly.parts) tris_import += p.triangles;
      if (!out.empty()) {
        t0 = clock::now();
        asmplan::write_import(out, res);
        best_write = std::min(best_write, std::chrono::duration<double>(clock::now() - t0).count());
      }
    }
    std::printf("{\"files\": %zu, \"triangles_assimp\": %zu, \"triangles_import\": %zu, \"assimp_readfile_s\": %.3f, "
                "\"import_s\": %.3f, \"ratio\": %.3f, \"import_mtri_per_s\": %.3f, \"threads\": %d, "
                "\"assimp_cpu_s\": %.3f, \"import_cpu_s\": %.3f, \"ratio_cpu\": %.3f",
                files.size(), tris_assimp, tris_import, best_assimp, best_import, best_assimp / best_import,
                tris_import / best_import / 1e6, threads, cpu_assimp, cpu_import, cpu_assimp / cpu_import);
    if (!out.empty())
      std::printf(", \"write_s\": %.3f, \"ratio_with_write\": %.3f", best_write, best_assimp / (best_import + best_write));
    std::printf("}\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asmplan-import-bench: %s\n", e.what());
    return 2;
  }
  return 0;
}
