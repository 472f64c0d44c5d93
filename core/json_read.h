// JSON of the work files: reading with the size and depth limits (docs/reliability.md), large documents
// parsed in two halves at once, points both ways, and the validators every reader of core shares.
#pragma once
#include "core/error.h"
#include "core/geometry.h"
#include <nlohmann/json.hpp>
#include <cstddef>
#include <string>
#include <vector>

namespace asmplan {

using json = nlohmann::json;

// Limits of the JSON readers (docs/reliability.md): a work file larger than kMaxJsonFileBytes, or any
// JSON document nested deeper than kMaxJsonDepth, is refused (InputError, exit 2) before it is parsed.
inline constexpr std::size_t kMaxJsonFileBytes = std::size_t(1) << 30;   // 1 GiB
inline constexpr std::size_t kMaxJsonDepth = 512;
// Documents at least this large are parsed in two halves on two threads (the same value; json_read.cpp).
inline constexpr std::size_t kParallelJsonBytes = std::size_t(4) << 20;
// The deepest nesting of [ and { in `text` (outside strings); a linear scan, no recursion.
std::size_t json_nesting_depth(const std::string& text);
// Parses `text` (read from `path`, named in messages): InputError on bad JSON or too deep nesting.
json parse_json_text(const std::string& text, const std::string& path);
json read_json_file(const std::string& path);            // throws InputError with file and parse position
json read_json_file(const std::string& path, std::size_t max_bytes);

json to_json(const Vec3& v);                              // [x, y, z], each number tidy() (core/format.h)
// A JSON array of one record per item: record(item) for each, in order (the writers of the work files).
template <class T, class F>
json array_of(const std::vector<T>& items, F&& record) {
  json out = json::array();
  for (const auto& x : items) out.push_back(record(x));
  return out;
}
Vec3 vec3_from_json(const json& j, const std::string& where);

namespace core::detail {

// The validators of core's readers (assembly_io, contacts_io, plan_io). Each names the file and the key
// path ("$.parts[3].name") of a bad value in an InputError; `where` is the path of `j`.
[[noreturn]] void bad(const std::string& file, const std::string& where, const std::string& what);
const json& need(const json& j, const char* key, const std::string& file, const std::string& where);
std::string need_string(const json& j, const char* key, const std::string& file, const std::string& where);
double need_number(const json& j, const char* key, const std::string& file, const std::string& where);
// A whole number in [lo, hi] (counts and indices: a cast of a huge or fractional double to an integer type is
// undefined behaviour, found by the assembly fuzzer as "triangles": 4.8e94).
long long need_whole(const json& j, const char* key, const std::string& file, const std::string& where, double lo,
                     double hi);
// Optional keys: `def` when `key` is absent, else its value, which must be of def's type (json::value
// throws a nlohmann type_error on another type: found by the plan and contacts fuzzers, "objective": 4
// and "area": "face").
const json* opt_key(const json& j, const char* key, const std::string& file, const std::string& where);
std::string opt_string(const json& j, const char* key, const std::string& def, const std::string& file,
                       const std::string& where);
bool opt_bool(const json& j, const char* key, bool def, const std::string& file, const std::string& where);
double opt_number(const json& j, const char* key, double def, const std::string& file, const std::string& where);
long long opt_whole(const json& j, const char* key, long long def, const std::string& file, const std::string& where);
// `v` itself, when it is an array (the readers index arrays by position; an object or a string would
// throw a nlohmann type_error, found as such by the fuzzers).
const json& need_array(const json& v, const std::string& file, const std::string& where);
std::vector<std::string> string_list(const json& j, const std::string& file, const std::string& where);

// The readers' safety net: they check every value they use; a nlohmann exception that still escapes (a
// type the checks missed) is bad input all the same: exit 2 naming the file, never an internal error.
template <class F>
auto guard_json(const std::string& file, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const json::exception& e) {
    throw InputError(file + ": unexpected value: " + e.what());
  }
}

}  // namespace core::detail
}  // namespace asmplan
