// Reading and writing the work files between stages: an umbrella over core's I/O headers, so that a file
// may include this one for all of them (prefer the specific header in new code). Plumbing, no paper section.
#pragma once
#include "core/assembly_io.h"    // assembly.json; box_to_json
#include "core/contacts_io.h"    // contacts.json
#include "core/files.h"          // write_file_atomic, read_file, write_json_file
#include "core/format.h"         // tidy, fmt
#include "core/json_read.h"      // json, the JSON limits, parse_json_text, read_json_file, Vec3 in JSON
#include "core/mesh_store.h"     // meshes.bin
#include "core/plan_io.h"        // plan.json; tree_to_json and the plan's records
