// JSON of the work files (see json_read.h): the limits checked before parsing, the parse of a large
// document in two halves on two threads, and the validators that name the file and key path of a bad value.
#include "core/json_read.h"
#include "core/files.h"
#include "core/format.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <thread>

namespace asmplan {

std::size_t json_nesting_depth(const std::string& text) {
  std::size_t depth = 0, deepest = 0;
  bool in_string = false;
  for (std::size_t k = 0; k < text.size(); ++k) {
    char c = text[k];
    if (in_string) {
      if (c == '\\') ++k;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

namespace {

// The largest array member of a top-level object, as byte offsets: `key` is its name, [open, close] its
// brackets and `cuts` the offsets of the commas between its elements. False when the text is not such an
// object or a key repeats (then the text is parsed in one piece).
struct BigArray {
  std::string key;
  std::size_t open = 0, close = 0;
  std::vector<std::size_t> cuts;
};
bool find_big_array(const std::string& text, BigArray& out) {
  std::size_t k = text.find_first_not_of(" \t\r\n");
  if (k == std::string::npos || text[k] != '{') return false;
  std::set<std::string> keys;
  std::size_t depth = 0, key_start = 0, best = 0;
  std::string last_key;
  BigArray cur;
  bool in_string = false, expect_key = true, in_array = false;   // in_array: inside a member's array
  for (; k < text.size(); ++k) {
    char c = text[k];
    if (in_string) {
      if (c == '\\') ++k;
      else if (c == '"') {
        in_string = false;
        if (depth == 1 && expect_key) {
          last_key = text.substr(key_start, k - key_start);
          if (!keys.insert(last_key).second) return false;   // a repeated key: keep nlohmann's semantics
          expect_key = false;
        }
      }
    } else if (c == '"') {
      in_string = true;
      key_start = k + 1;
    } else if (c == '[' || c == '{') {
      if (depth == 1 && c == '[') {
        cur = BigArray{last_key, k, 0, {}};
        in_array = true;
      }
      ++depth;
    } else if (c == ']' || c == '}') {
      if (depth == 0) return false;
      --depth;
      if (depth == 1 && c == ']') {
        in_array = false;
        if (k - cur.open > best) {
          best = k - cur.open;
          cur.close = k;
          out = cur;
        }
      }
      if (depth == 0) return best > 0;
    } else if (c == ',') {
      if (depth == 1) expect_key = true;
      else if (depth == 2 && in_array) cur.cuts.push_back(k);
    }
  }
  return false;
}

// Parses a large document in pieces on two threads: the elements of its largest top-level array in two
// halves, each as an array of its own, and the rest with that array empty; then splices them. The same
// value as json::parse(text) (the same parser on the same characters); any error: false, and the caller
// parses the text in one piece for the exact message.
bool parse_in_halves(const std::string& text, json& out) {
  BigArray big;
  if (!find_big_array(text, big) || big.cuts.size() < 2) return false;
  std::size_t mid = big.cuts[big.cuts.size() / 2];
  std::string first = text.substr(big.open, mid - big.open) + "]";
  std::string second = "[" + text.substr(mid + 1, big.close - mid);
  std::string rest = text.substr(0, big.open) + "[]" + text.substr(big.close + 1);
  json a, b;
  bool ok_a = true;
  std::thread other([&] {
    try {
      a = json::parse(first);
    } catch (const json::exception&) {
      ok_a = false;
    }
  });
  bool ok = true;
  try {
    b = json::parse(second);
    out = json::parse(rest);
  } catch (const json::exception&) {
    ok = false;
  }
  other.join();
  if (!ok || !ok_a || !out.is_object() || !out.contains(big.key) || !a.is_array() || !b.is_array()) return false;
  json& arr = out[big.key];
  if (!arr.is_array() || !arr.empty()) return false;
  arr = std::move(a);
  for (auto& e : b) arr.push_back(std::move(e));
  return true;
}

}  // namespace

json parse_json_text(const std::string& text, const std::string& path) {
  // Deep nesting: nlohmann's parser is iterative, but dump(), comparisons and copies recurse once per
  // level; refuse before parsing rather than risk the stack.
  std::size_t depth = json_nesting_depth(text);
  if (depth > kMaxJsonDepth)
    throw InputError(path + ": not valid JSON for asmplan: nested " + std::to_string(depth) +
                     " levels deep, more than the limit of " + std::to_string(kMaxJsonDepth));
  // Work files of large products (contacts.json of 500 parts: 18 MB) are parsed in two halves at once.
  json j;
  if (text.size() >= kParallelJsonBytes && parse_in_halves(text, j)) return j;
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
}

json read_json_file(const std::string& path, std::size_t max_bytes) {
  return parse_json_text(read_file(path, max_bytes), path);
}

json read_json_file(const std::string& path) { return read_json_file(path, kMaxJsonFileBytes); }

json to_json(const Vec3& v) { return json::array({tidy(v.x()), tidy(v.y()), tidy(v.z())}); }

Vec3 vec3_from_json(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InputError(where + ": expected [x, y, z], got " + j.dump());
  Vec3 v(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  if (!v.allFinite()) throw InputError(where + ": coordinates must be finite");
  return v;
}

namespace core::detail {

[[noreturn]] void bad(const std::string& file, const std::string& where, const std::string& what) {
  throw InputError(file + ": " + where + ": " + what);
}

const json& need(const json& j, const char* key, const std::string& file, const std::string& where) {
  if (!j.is_object()) bad(file, where, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) bad(file, where, std::string("missing key \"") + key + "\"");
  return *it;
}

std::string need_string(const json& j, const char* key, const std::string& file, const std::string& where) {
  const json& v = need(j, key, file, where);
  if (!v.is_string()) bad(file, where + "." + key, "expected a string, got " + v.dump());
  return v.get<std::string>();
}

double need_number(const json& j, const char* key, const std::string& file, const std::string& where) {
  const json& v = need(j, key, file, where);
  if (!v.is_number()) bad(file, where + "." + key, "expected a number, got " + v.dump());
  double x = v.get<double>();
  if (!std::isfinite(x)) bad(file, where + "." + key, "not a finite number");
  return x;
}

long long need_whole(const json& j, const char* key, const std::string& file, const std::string& where, double lo,
                     double hi) {
  double x = need_number(j, key, file, where);
  if (x != std::floor(x) || x < lo || x > hi)
    bad(file, where + "." + key, "expected a whole number from " + std::to_string(static_cast<long long>(lo)) + " to " +
                                     std::to_string(static_cast<long long>(hi)) + ", got " +
                                     j.at(key).dump());
  return static_cast<long long>(x);
}

const json* opt_key(const json& j, const char* key, const std::string& file, const std::string& where) {
  if (!j.is_object()) bad(file, where, "expected an object, got " + std::string(j.type_name()));
  auto it = j.find(key);
  return it == j.end() ? nullptr : &*it;
}

std::string opt_string(const json& j, const char* key, const std::string& def, const std::string& file,
                       const std::string& where) {
  const json* v = opt_key(j, key, file, where);
  if (v && !v->is_string()) bad(file, where + "." + key, "expected a string, got " + v->dump());
  return v ? v->get<std::string>() : def;
}

bool opt_bool(const json& j, const char* key, bool def, const std::string& file, const std::string& where) {
  const json* v = opt_key(j, key, file, where);
  if (v && !v->is_boolean()) bad(file, where + "." + key, "expected true or false, got " + v->dump());
  return v ? v->get<bool>() : def;
}

double opt_number(const json& j, const char* key, double def, const std::string& file, const std::string& where) {
  return opt_key(j, key, file, where) ? need_number(j, key, file, where) : def;
}

long long opt_whole(const json& j, const char* key, long long def, const std::string& file, const std::string& where) {
  return opt_key(j, key, file, where) ? need_whole(j, key, file, where, -1e15, 1e15) : def;
}

const json& need_array(const json& v, const std::string& file, const std::string& where) {
  if (!v.is_array()) bad(file, where, "expected an array, got " + std::string(v.type_name()));
  return v;
}

std::vector<std::string> string_list(const json& j, const std::string& file, const std::string& where) {
  if (!j.is_array()) bad(file, where, "expected an array of strings");
  std::vector<std::string> out;
  for (std::size_t k = 0; k < j.size(); ++k) {
    if (!j[k].is_string()) bad(file, where + "[" + std::to_string(k) + "]", "expected a string");
    out.push_back(j[k].get<std::string>());
  }
  return out;
}

}  // namespace core::detail
}  // namespace asmplan
