// The product manifest (product.json, docs/product-manifest.md): parts and their files, units, up
// axis, and the annotations of the later stages (fasteners, tools, subassemblies, rules, settings).
#pragma once
#include "core/assembly.h"
#include <nlohmann/json.hpp>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace asmplan {

struct ManifestPart {
  std::string name;
  std::string file;                 // relative to the product directory
  std::string node;                 // optional body / node selector inside a multi-body file
  std::string kind;                 // "part", "fastener", or "" (not declared)
  std::optional<Rigid> transform;   // optional rigid placement, applied after the file's own, in `units`
  std::optional<bool> moves;        // DFA annotations (copied to Part): see docs/product-manifest.md
  std::string material;
  std::optional<bool> service;
  double density = 0;               // parts[].density; 0: its material's in Manifest::densities, else "default", else 1
  std::optional<double> position_tolerance;   // parts[].position_tolerance, mm (issue 26)
  std::string where;                // key path, e.g. "$.parts[3]", for messages
};

// product.json as read. Its Annotations (fasteners, tools, subassemblies, rules, settings) are copied into
// the Assembly; their names are checked against the parts after import.
struct Manifest : Annotations {
  bool present = false;
  std::string name;
  std::string units;                // "" when not given
  Vec3 up = Vec3::UnitZ();
  std::map<std::string, double> densities;   // `density`: material name (or "default") -> density
  double friction = 0.3;                      // `friction`: Coulomb coefficient of every contact
  bool has_parts = false;
  std::vector<ManifestPart> parts;
  std::optional<std::size_t> max_triangles;   // settings.max_triangles: per part file (import.h)
  std::string damaged_step = "error";          // settings.damaged_step: "error" | "warn" (importers/readers.h)
  std::string specks = "drop";                 // settings.specks: "drop" | "keep" (bodies below the tolerance, import.cpp)
};

// The tool library that product.json's fasteners[].tool and tools[].tool must name. The library belongs
// to the constraints stage (constraints/tool_library.h), which this library does not link (it would bring
// FCL and GLPK into the importer): asmplan-import wires it in, as asmplan-plan wires the contacts stage
// into ndbg/. Empty `known`: tool names are not checked here (the plan stage still refuses them).
struct ToolNames {
  std::function<bool(const std::string&)> known;   // the library's lookup: find(name) != nullptr
  std::vector<std::string> names;                   // every tool in library order (to suggest some)
  std::vector<std::string> family;                  // family[i]: the family of names[i]
  std::string source;                               // e.g. "built-in tool library (constraints/tool-library.json)"
};

// Refuses a fastener or tool use of `m` naming a tool that `tools` does not know: InputError
// "FILE: $.fasteners[K].tool: unknown tool "NAME" (...the library, the known tools most like it...)".
// Does nothing when tools.known is empty.
void check_tool_names(const Manifest& m, const ToolNames& tools, const std::string& file);

// The JSON Schema of the manifest (docs/product.schema.json, embedded at build time).
const nlohmann::json& manifest_schema();

// Validates `j` against the schema, then reads it. Throws InputError "FILE: KEY.PATH: message".
Manifest parse_manifest(const nlohmann::json& j, const std::string& file);

// The density of manifest part `mp`: its own, else its material's (when `density` lists it), else
// densities["default"], else 1.
double part_density(const Manifest& m, const ManifestPart& mp, const std::string& file);

}  // namespace asmplan
