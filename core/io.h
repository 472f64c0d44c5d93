// Reading and writing the work files between stages: JSON documents (assembly.json, contacts.json,
// plan.json), the binary mesh store (meshes.bin), and atomic writes (temporary file, then rename).
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/mesh.h"
#include "core/plan.h"
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace asmplan {

using json = nlohmann::json;

// Writes `data` to `path` through `path.tmp.<pid>.<n>` and a rename: readers never see a half-written file,
// and a process killed at any point leaves at most a `.tmp.` file. Creates missing parent directories.
// Throws InputError naming the path on failure (a full disk or file-size limit: the old file stays).
void write_file_atomic(const std::string& path, const std::string& data);
std::string read_file(const std::string& path);          // throws InputError naming the path
// Refuses (InputError naming the path and both sizes) a file larger than `max_bytes`, before reading it.
std::string read_file(const std::string& path, std::size_t max_bytes);

// Limits of the JSON readers (docs/reliability.md): a work file larger than kMaxJsonFileBytes, or any
// JSON document nested deeper than kMaxJsonDepth, is refused (InputError, exit 2) before it is parsed.
inline constexpr std::size_t kMaxJsonFileBytes = std::size_t(1) << 30;   // 1 GiB
inline constexpr std::size_t kMaxJsonDepth = 512;
// Documents at least this large are parsed in two halves on two threads (the same value; io.cpp).
inline constexpr std::size_t kParallelJsonBytes = std::size_t(4) << 20;
// The deepest nesting of [ and { in `text` (outside strings); a linear scan, no recursion.
std::size_t json_nesting_depth(const std::string& text);
// Parses `text` (read from `path`, named in messages): InputError on bad JSON or too deep nesting.
json parse_json_text(const std::string& text, const std::string& path);
json read_json_file(const std::string& path);            // throws InputError with file and parse position
json read_json_file(const std::string& path, std::size_t max_bytes);
void write_json_file(const std::string& path, const json& j);  // atomic, 2-space indent, trailing newline

json to_json(const Assembly& a);
Assembly assembly_from_json(const json& j, const std::string& file);   // validates, names the key path
json to_json(const ContactSet& c);
ContactSet contacts_from_json(const json& j, const std::string& file, const Assembly& a);
json to_json(const Plan& p);
Plan plan_from_json(const json& j, const std::string& file);
// The assembly tree flat, as in plan.json and report.json: {"root": 0, "nodes": [...]} in preorder, a leaf
// {"id", "parts"}, an inner node {"id", "step", "size", "children": [base id, moving id]}, optional
// "label"; an empty tree is {"root": null, "nodes": []}. Neither function recurses.
json tree_to_json(const TreeNode& root);
TreeNode tree_from_json(const json& j, const std::string& file, const std::string& where);
json to_json(const Vec3& v);
Vec3 vec3_from_json(const json& j, const std::string& where);

// Mesh store: one record per part, in part-id order. Little-endian binary:
//   "ASMPLANM" u32 version=1 u32 part_count, then per part: u32 vertex_count u32 triangle_count
//   f64[3*vertex_count] u32[3*triangle_count].
void write_mesh_store(const std::string& path, const std::vector<Mesh>& meshes);
std::vector<Mesh> read_mesh_store(const std::string& path);
std::vector<Mesh> parse_mesh_store(const std::string& bytes, const std::string& path);   // the same, from memory
// Reads the store and checks that it matches `a` (part count, vertex and triangle counts).
std::vector<Mesh> read_mesh_store(const std::string& path, const Assembly& a);

// Work directory file names.
inline const char* kAssemblyFile = "assembly.json";
inline const char* kMeshStoreFile = "meshes.bin";
inline const char* kContactsFile = "contacts.json";
inline const char* kPlanFile = "plan.json";

// Numbers in JSON: full precision for round trips, but short for the eye: rounds to 1e-9 relative.
double tidy(double x);
// One number through a printf format ("%.3g"), for messages and reports; the C locale is never changed.
std::string fmt(const char* printf_format, double x);

}  // namespace asmplan
