// asmplan-import: a product directory becomes OUT/assembly.json and OUT/meshes.bin (see import.h).
#include "importers/import.h"
#include "importers/phase_clock.h"
#include "tools/tool_library.h"
#include "core/progress.h"
#include "core/error.h"
#include "core/stage_main.h"

#include <CLI/CLI.hpp>
#include <chrono>
#include <clocale>
#include <cstdio>
#include <exception>
#include <locale>

namespace {

// The constraints stage's built-in tool library, which product.json's tool names must name: checked
// by the importer before any part file is read (importers/manifest.h, ToolNames).
asmplan::ToolNames builtin_tool_names() {
  const asmplan::constraints::ToolLibrary& lib = asmplan::constraints::builtin_tool_library();
  asmplan::ToolNames t;
  t.known = [&lib](const std::string& name) { return lib.find(name) != nullptr; };
  for (const auto& tool : lib.tools) {
    t.names.push_back(tool.name);
    t.family.push_back(tool.family);
  }
  t.source = lib.source;
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  std::setlocale(LC_ALL, "C");
  std::locale::global(std::locale::classic());
  asmplan::ImportOptions opt;
  std::string out;
  bool quiet = false, verbose = false, glb = false;
  double tol = 0, chord = 0;
  CLI::App app{
      "asmplan-import: read a product directory and write the checked assembly model.\n\n"
      "Reads PRODUCT_DIR: an optional product.json manifest (docs/product-manifest.md, checked against\n"
      "docs/product.schema.json) and the part files it names, or, without a manifest, every STEP (.step,\n"
      ".stp) and mesh file (STL, OBJ, PLY, OFF, glTF/GLB, 3MF, COLLADA, ... through assimp) in the\n"
      "directory: one part per file, or one per body of a multi-body file. Vertices are welded, degenerate\n"
      "triangles dropped, every part checked (closed, manifold, outward oriented) and placed in the\n"
      "product frame in millimetres.\n\n"
      "Writes OUT/assembly.json (docs/assembly-json.md) and OUT/meshes.bin (the mesh store of core/io.h),\n"
      "atomically: a failed import leaves an earlier OUT untouched.\n\n"
      "Exit status: 0 ok, 2 bad input (the message names the file, part and field), 64 usage, 70 internal.\n\n"
      "Example:\n  asmplan-import samples/bolted -o out/bolted",
      "asmplan-import"};  // the app name: the usage line shows it, not argv[0] (a full path)
  app.add_option("PRODUCT_DIR", opt.product_dir, "product directory")->required();
  app.add_option("-o,--out", out, "output work directory (created if missing)")->required();
  app.add_option("--tolerance", tol, "contact tolerance in mm (default: settings.contact_tolerance, else 5e-4 of the bounding-box diagonal)")
      ->check(CLI::PositiveNumber);
  app.add_option("--tessellation", chord, "STEP chord tolerance in mm (default: settings, else 1.25e-4 of the diagonal)")
      ->check(CLI::PositiveNumber);
  std::size_t max_tris = 0;
  app.add_option("--max-triangles", max_tris,
                 "most triangles one part file may hold (default: settings.max_triangles, else 20000000)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--glb", glb, "also write OUT/assembly.glb (the assembled product for any glTF viewer: millimetre\n"
               "vertices under a root node scaled 0.001, so viewers show metres)");
  app.add_flag("-q,--quiet", quiet, "print only errors");
  app.add_flag("-v,--verbose", verbose, "print every file and part");
  if (std::optional<int> done = asmplan::parse_command_line(app, argc, argv)) return *done;   // --help: 0
  if (tol > 0) opt.contact_tolerance = tol;
  if (chord > 0) opt.tessellation_tolerance = chord;
  if (max_tris > 0) opt.max_triangles = max_tris;
  opt.verbosity = quiet ? 0 : verbose ? 2 : 1;
  return asmplan::stage_main("asmplan-import", [&] {
    opt.tools = builtin_tool_names();
    asmplan::ImportResult r;
    {
      // One ticker for reading and writing, so that no fresh quiet second falls between them.
      asmplan::Progress progress("import", opt.verbosity >= 1);
      opt.progress = &progress;
      asmplan::PhaseClock all;   // process CPU: every thread of the stage
      r = asmplan::import_product(opt);
      const double read_wall = all.wall(), read_cpu = all.cpu();
      progress.set("writing " + out + "/meshes.bin and assembly.json");
      asmplan::PhaseClock writing;
      asmplan::write_import(out, r, glb);
      if (opt.verbosity >= 2)   // per-phase times (the STEP reader's phases are printed above)
        progress.line("time: reading, cleaning and checking " + asmplan::PhaseClock::text(read_wall, read_cpu) +
                      ", writing " + writing.text() + ", in all " + all.text());
    }
    if (opt.verbosity > 0) {
      for (const auto& line : r.summary) std::fprintf(stderr, "asmplan-import: %s\n", line.c_str());
      std::fprintf(stderr, "asmplan-import: wrote %s/assembly.json and %s/meshes.bin%s\n", out.c_str(), out.c_str(),
                   glb ? (" and " + out + "/assembly.glb").c_str() : "");
    }
    return asmplan::kExitOk;
  });
}
