// The mesh store meshes.bin (docs/assembly-json.md): every part's triangle mesh in the product frame U
// (paper, 3), one binary file written by the import stage and read by the later ones.
#pragma once
#include "core/assembly.h"
#include "core/mesh.h"
#include <string>
#include <vector>

namespace asmplan {

inline const char* kMeshStoreFile = "meshes.bin";

// One record per part, in part-id order. Little-endian binary:
//   "ASMPLANM" u32 version=1 u32 part_count, then per part: u32 vertex_count u32 triangle_count
//   f64[3*vertex_count] u32[3*triangle_count].
void write_mesh_store(const std::string& path, const std::vector<Mesh>& meshes);
std::vector<Mesh> read_mesh_store(const std::string& path);
std::vector<Mesh> parse_mesh_store(const std::string& bytes, const std::string& path);   // the same, from memory
// Reads the store and checks that it matches `a` (part count, vertex and triangle counts).
std::vector<Mesh> read_mesh_store(const std::string& path, const Assembly& a);

}  // namespace asmplan
