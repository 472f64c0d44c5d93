// assembly.json (docs/assembly-json.md): the Assembly of the import stage, written and read back with every
// value validated; the product in the frame U with its manifest's annotations (paper, 8).
#pragma once
#include "core/assembly.h"
#include "core/json_read.h"
#include <string>

namespace asmplan {

inline const char* kAssemblyFile = "assembly.json";

json to_json(const Assembly& a);
Assembly assembly_from_json(const json& j, const std::string& file);   // validates, names the key path
// A box as assembly.json and report.json write it: {"min": [x, y, z], "max": [x, y, z]}.
json box_to_json(const Aabb& b);

}  // namespace asmplan
