// The import stage: a product directory (mesh or STEP files, optionally a product.json manifest)
// becomes the checked assembly model (assembly.json) and the mesh store in the product frame U, in mm.
#pragma once
#include "core/assembly.h"
#include "core/mesh.h"
#include "importers/manifest.h"   // ToolNames
#include <optional>
#include <string>
#include <vector>

namespace asmplan {

class Progress;   // core/progress.h

struct ImportOptions {
  std::string product_dir;
  std::optional<double> contact_tolerance;       // mm; overrides the manifest and the derived default
  std::optional<double> tessellation_tolerance;  // mm; STEP chord tolerance, overrides the manifest
  int verbosity = 1;                              // 0 quiet, 1 summary, 2 verbose
  std::optional<std::size_t> max_triangles;      // per part file; overrides settings.max_triangles (kDefaultMaxTriangles)
  int threads = 0;                                // worker threads reading mesh files; 0: up to 4 (cores)
  Progress* progress = nullptr;                   // the stage's ticker (core/progress.h); null: import_product makes one
  ToolNames tools;                                // checks product.json's tool names before any file is read
};

struct ImportResult {
  Assembly assembly;
  std::vector<Mesh> meshes;             // meshes[i] belongs to assembly.parts[i], in U, mm
  std::vector<std::string> summary;     // what was understood, one line each (printed on stderr)
};

// Limits (docs/reliability.md): product.json larger than this is refused before it is parsed.
inline constexpr std::size_t kMaxManifestBytes = std::size_t(64) << 20;   // 64 MiB
// Triangles one part file (and one part) may hold, unless settings.max_triangles or --max-triangles
// says otherwise: 20 million triangles take about 1 GB in the importer. A binary STL or PLY that
// declares more is refused from its header, before it is read; other formats after assimp parsed them.
inline constexpr std::size_t kDefaultMaxTriangles = 20'000'000;

// Default contact tolerance: this fraction of the product's bounding-box diagonal (docs/assembly-json.md).
inline constexpr double kContactToleranceFraction = 5e-4;
// Vertex welding tolerance of a part: this fraction of the larger of the part's bounding-box diagonal and
// its largest absolute coordinate (a float coordinate's precision is relative to its magnitude).
inline constexpr double kWeldToleranceFraction = 1e-6;

// Reads, checks and normalises the product. Throws InputError (exit 2) naming file, part and field.
ImportResult import_product(const ImportOptions& opt);

// Writes OUT/meshes.bin and OUT/assembly.json through temporaries renamed at the end (assembly.json
// last), so a failed import leaves an earlier good OUT intact.
// With `glb`, also OUT/assembly.glb (one named node per part, glTF metres), renamed before assembly.json.
void write_import(const std::string& out_dir, const ImportResult& r, bool glb = false);

// Writes the assembled product as binary glTF (assimp's glb2 exporter) to `path`.
void write_glb(const std::string& path, const Assembly& a, const std::vector<Mesh>& meshes);

// Unit name to millimetres ("mm" 1, "cm" 10, "m" 1000, "in" 25.4, "ft" 304.8); 0 when unknown.
double unit_scale(const std::string& units);

}  // namespace asmplan
