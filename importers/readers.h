// File readers of the import stage: CGAL for PLY, assimp for the other mesh formats (STL, OBJ, OFF,
// glTF/GLB, 3MF, COLLADA, ...) and OpenCASCADE's XCAF reader for STEP B-reps. Each returns the bodies of one file with
// their placement in the file applied (node transforms, assembly instance locations).
#pragma once
#include "core/mesh.h"
#include <functional>
#include <string>
#include <vector>

namespace asmplan {

// One body of a file: a mesh-bearing node (assimp) or a leaf solid instance (STEP).
struct Body {
  std::string name;      // from the file: node / instance name; may be empty or clash with others
  std::string selector;  // what the manifest's "node" matches: the body name, or its path "a/b/c"
  Mesh mesh;             // vertices placed by the file's transforms, in the file's units (see FileBodies)
  std::vector<std::string> warnings;  // about this body's name (STEP: de-duplicated, taken from its product)
  std::string material;  // STEP: the file's material name for the solid (MATERIAL_DESIGNATION), "" when none
  std::string color;     // STEP: its colour, "#rrggbb" sRGB, "" when none
  std::string color_from;  // STEP: "solid", "product", "instance" or "faces" (importers/step_styles.h)
};

struct FileBodies {
  std::vector<Body> bodies;
  std::string units;     // units the vertices are in: "mm" for STEP (converted by OCCT), else ""
  std::string file_units;  // units declared by the file itself ("" when the format has none)
  std::vector<std::string> warnings;  // about the file as a whole (STEP: damaged data kept, parts lost)
  std::vector<std::string> timings;   // "parse 1.2 s", ... per phase of the reader (printed with -v)
};

// Lower-case extension without the dot: "stl".
std::string extension_of(const std::string& path);
bool is_step_extension(const std::string& ext);
// A format this importer reads (STEP, or any extension assimp supports).
bool is_supported_extension(const std::string& ext);

// Reads a mesh file through assimp (triangulated; points and lines dropped). `display` is the path
// printed in messages (relative to the product directory). Throws InputError naming the file.
// A file whose meshes hold more than `max_triangles` faces in all (0: no limit) is refused before they
// are copied.
FileBodies read_mesh_file(const std::string& path, const std::string& display, std::size_t max_triangles = 0);

// Reads a PLY file through CGAL's PLY reader (polygons triangulated; points and lines dropped): one
// unnamed body. Same contract as read_mesh_file, which calls it for ".ply"; run precheck_part_file first
// (CGAL's reader trusts the header's counts and types).
FileBodies read_ply_file(const std::string& path, const std::string& display, std::size_t max_triangles = 0);

// Reads a STEP file through OpenCASCADE XCAF: one body per leaf solid instance, named after the
// instance (or its product), tessellated by BRepMesh_IncrementalMesh with chord tolerance `chord_tol`
// (mm; 0: 1.25e-4 of the file's bounding-box diagonal) and angular tolerance `angle_deg`. Millimetres.
FileBodies read_step_file(const std::string& path, const std::string& display, double chord_tol,
                          double angle_deg);

// The options of the STEP reader in full (importers/step_reader.cpp).
struct StepReadOptions {
  double chord_tol = 0;       // mm; 0: 1.25e-4 of the file's bounding-box diagonal
  double angle_deg = 20;      // angular deflection of BRepMesh
  // A damaged file (references to instances it does not define, products or shapes that come out
  // empty) is an InputError naming the file and the first bad entity; with keep_damaged
  // (settings.damaged_step = "warn") it is read as far as it goes and FileBodies::warnings names what
  // was lost.
  bool keep_damaged = false;
  int threads = 0;            // meshing threads (one solid definition per task); 0: the cores, at most 8
  bool styles = true;         // read colours and materials (Body::material, Body::color)
  // Called from the meshing threads with "meshing <solid>", done and total solids (thread-safe callee).
  std::function<void(const std::string&, long, long)> progress;
};
// Bodies are named after their instance; an instance without a name of its own (or with one of
// OpenCASCADE's label entries "=>[0:1:1:3]") takes its product's name; the solids of a multi-solid
// product take "<name>_<n>" in file order; clashing names are kept apart by "_2", "_3" in file order
// with a warning on the body (docs/product-manifest.md, "Names of STEP parts").
FileBodies read_step_file(const std::string& path, const std::string& display, const StepReadOptions& opt);

}  // namespace asmplan
