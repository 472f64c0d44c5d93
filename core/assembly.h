// The assembly model written by the import stage (assembly.json) and read by every later stage:
// parts in the product frame U, units, up axis, tolerances, and the manifest's annotations (paper, 8).
#pragma once
#include "core/geometry.h"
#include <optional>
#include <string>
#include <vector>

namespace asmplan {

struct Part {
  int id = 0;                  // index in Assembly::parts and in the mesh store
  std::string name;            // unique within the product
  std::string source;          // file relative to the product directory, plus "#selector" if any
  std::string kind = "part";   // "part" or "fastener" (declared in the manifest)
  bool kind_declared = false;  // the manifest gave `kind`: "part" then forbids fastener detection (8.4)
  std::size_t triangles = 0;
  std::size_t vertices = 0;
  Aabb box;                    // in U, millimetres
  double volume = 0;           // mm^3
  double density = 1;          // resolved density (manifest parts[].density, else the material's, else 1);
                               // relative units: only ratios matter for stability (issue 14)
  std::vector<std::string> warnings;
  // DFA annotations of the manifest (issue 13, docs/product-manifest.md); unset / empty when not given.
  std::optional<bool> moves;   // moves relative to the parts assembled before it (a mechanism)
  std::string material;        // e.g. "steel"; parts of one material compare equal
  std::optional<bool> service; // must come apart for service or the disassembly of others
  // Positional tolerance zone (issue 26, docs/tolerances.md): the placement may be translated by any vector of at
  // most this length (mm). Unset: Settings::position_tolerance. See position_tolerance() below.
  std::optional<double> position_tolerance;
};

// A fastener declared in the manifest (paper, 8.4); detection of undeclared ones is the constraints stage's.
struct FastenerDecl {
  std::string part;                  // the fastener's part name
  std::vector<std::string> fastens;  // empty: the parts it touches
  std::string tool;                  // empty: matched from head type and size
  std::string head;                  // e.g. "hex_socket", "phillips", "hex"; empty: unknown
  double size = 0;                   // nominal size (mm), 0: unknown
};

struct ToolDecl {                    // a tool use named in the manifest: which tool drives which targets
  std::string tool;
  std::vector<std::string> targets;
};

struct RequiredSubassembly {
  std::string name;
  std::vector<std::string> parts;
};

struct Rules {
  std::string base_part;                       // empty: none
  std::vector<Vec3> allowed_directions;        // insertion directions allowed; empty: any
  std::vector<std::pair<std::string, std::string>> precedence;  // (A, B): A is assembled before B
  bool linear_only = false;                    // every step moves exactly one part
};

struct Settings {
  std::optional<double> contact_tolerance;     // mm; default: derived from the product's size
  double tessellation_tolerance = 0.0;         // STEP chord tolerance, mm; 0: derived
  double angle_tolerance_deg = 5.0;            // facing-normals tolerance for contact patches
  std::string interference = "join";           // "join" | "warn" | "error"
  double position_tolerance = 0;               // mm, every part's default zone (issue 26); 0: nominal geometry
};

// The manifest's annotations for the later stages, as product.json gives them (importers/manifest.h) and
// as the import stage copies them into the Assembly.
struct Annotations {
  std::vector<FastenerDecl> fasteners;
  std::vector<ToolDecl> tools;
  std::vector<RequiredSubassembly> subassemblies;
  Rules rules;
  Settings settings;
};

struct Assembly : Annotations {   // fasteners, tools, subassemblies, rules, settings
  std::string name;
  std::string units = "mm";                    // units of the source; the model itself is in mm
  Vec3 up = Vec3::UnitZ();
  double friction = 0.3;                       // Coulomb coefficient of every contact (manifest `friction`)
  double tolerance = 0;                        // contact tolerance in mm (resolved by the importer)
  std::vector<Part> parts;

  Aabb box() const;
  // The resolved positional tolerance of part k (mm): its own, else settings.position_tolerance.
  double position_tolerance(int k) const {
    const auto& t = parts[static_cast<std::size_t>(k)].position_tolerance;
    return t ? *t : settings.position_tolerance;
  }
  // Index of the part called `name`, or -1.
  int find(const std::string& name) const;
};

}  // namespace asmplan
