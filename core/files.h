// Whole files of the work directory: atomic writes (a temporary file, then a rename; docs/reliability.md)
// and reads of a whole file, with an optional size limit. Plumbing, no paper section.
#pragma once
#include <nlohmann/json.hpp>
#include <cstddef>
#include <string>

namespace asmplan {

// Writes `data` to `path` through `path.tmp.<pid>.<n>` and a rename: readers never see a half-written file,
// and a process killed at any point leaves at most a `.tmp.` file. Creates missing parent directories.
// Throws InputError naming the path on failure (a full disk or file-size limit: the old file stays).
void write_file_atomic(const std::string& path, const std::string& data);
std::string read_file(const std::string& path);          // throws InputError naming the path
// Refuses (InputError naming the path and both sizes) a file larger than `max_bytes`, before reading it.
std::string read_file(const std::string& path, std::size_t max_bytes);
// A JSON document through write_file_atomic: 2-space indent, trailing newline.
void write_json_file(const std::string& path, const nlohmann::json& j);

}  // namespace asmplan
