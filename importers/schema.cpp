// JSON Schema subset validator (see schema.h): walks the document and the schema together and reports
// the first violation with its key path, in the terms a user can act on.
#include "importers/schema.h"
#include "core/error.h"

#include <cmath>
#include <regex>
#include <set>

namespace asmplan {
namespace {

using json = nlohmann::json;

std::string type_of(const json& v) {
  switch (v.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: return "integer";
    case json::value_t::number_float: return "number";
    case json::value_t::string: return "string";
    case json::value_t::array: return "array";
    case json::value_t::object: return "object";
    default: return "unknown";
  }
}

bool has_type(const json& v, const std::string& t) {
  std::string a = type_of(v);
  if (t == a) return true;
  if (t == "number") return a == "integer" || (a == "number");
  if (t == "integer" && a == "number") {
    double x = v.get<double>();
    return std::isfinite(x) && x == std::floor(x);
  }
  return false;
}

std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

std::string an(const std::string& t) {
  return (t == "array" || t == "object" || t == "integer") ? "an " + t : "a " + t;
}

const std::set<std::string>& known_keywords() {
  static const std::set<std::string> k = {"$schema", "$id", "title", "description", "type", "properties", "required",
                                          "additionalProperties", "items", "enum", "minimum", "maximum",
                                          "exclusiveMinimum", "exclusiveMaximum", "minItems", "maxItems",
                                          "minLength", "pattern", "default"};
  return k;
}

[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& what) {
  throw InputError(file + ": " + where + ": " + what);
}

std::string child_path(const std::string& where, const std::string& key) {
  static const std::regex ident("^[A-Za-z_$][A-Za-z0-9_]*$");
  if (std::regex_match(key, ident)) return where + "." + key;
  return where + "[" + json(key).dump() + "]";
}

}  // namespace

void validate_json_schema(const json& s, const json& v, const std::string& file, const std::string& where) {
  if (s.is_boolean()) {
    if (!s.get<bool>()) fail(file, where, "not allowed here");
    return;
  }
  if (!s.is_object()) throw std::logic_error("schema node at " + where + " is not an object");
  for (auto it = s.begin(); it != s.end(); ++it)
    if (!known_keywords().count(it.key()))
      throw std::logic_error("schema keyword \"" + it.key() + "\" is outside the supported subset");

  if (s.contains("type")) {
    const json& t = s["type"];
    std::vector<std::string> types;
    if (t.is_string()) types.push_back(t.get<std::string>());
    else for (const auto& x : t) types.push_back(x.get<std::string>());
    bool ok = false;
    for (const auto& x : types) ok = ok || has_type(v, x);
    if (!ok) {
      std::string want;
      for (std::size_t k = 0; k < types.size(); ++k) want += (k ? " or " : "") + an(types[k]);
      fail(file, where, "expected " + want + ", got " + an(type_of(v)) + " " + shown(v));
    }
  }
  if (s.contains("enum")) {
    bool ok = false;
    for (const auto& e : s["enum"]) ok = ok || e == v;
    if (!ok) {
      std::string list;
      for (const auto& e : s["enum"]) list += (list.empty() ? "" : ", ") + e.dump();
      fail(file, where, "expected one of " + list + ", got " + shown(v));
    }
  }
  if (v.is_number()) {
    double x = v.get<double>();
    if (!std::isfinite(x)) fail(file, where, "expected a finite number");
    if (s.contains("minimum") && x < s["minimum"].get<double>())
      fail(file, where, "expected a number >= " + s["minimum"].dump() + ", got " + shown(v));
    if (s.contains("maximum") && x > s["maximum"].get<double>())
      fail(file, where, "expected a number <= " + s["maximum"].dump() + ", got " + shown(v));
    if (s.contains("exclusiveMinimum") && !(x > s["exclusiveMinimum"].get<double>()))
      fail(file, where, "expected a number > " + s["exclusiveMinimum"].dump() + ", got " + shown(v));
    if (s.contains("exclusiveMaximum") && !(x < s["exclusiveMaximum"].get<double>()))
      fail(file, where, "expected a number < " + s["exclusiveMaximum"].dump() + ", got " + shown(v));
  }
  if (v.is_string()) {
    const std::string& str = v.get_ref<const std::string&>();
    if (s.contains("minLength") && str.size() < s["minLength"].get<std::size_t>())
      fail(file, where, str.empty() ? "expected a non-empty string" : "string is too short");
    if (s.contains("pattern")) {
      std::regex re(s["pattern"].get<std::string>(), std::regex::ECMAScript);
      if (!std::regex_search(str, re))
        fail(file, where, "string " + shown(v) + " does not match the pattern " + s["pattern"].get<std::string>());
    }
  }
  if (v.is_array()) {
    if (s.contains("minItems") && v.size() < s["minItems"].get<std::size_t>())
      fail(file, where, "expected at least " + s["minItems"].dump() + " items, got " + std::to_string(v.size()));
    if (s.contains("maxItems") && v.size() > s["maxItems"].get<std::size_t>())
      fail(file, where, "expected at most " + s["maxItems"].dump() + " items, got " + std::to_string(v.size()));
    if (s.contains("items"))
      for (std::size_t k = 0; k < v.size(); ++k)
        validate_json_schema(s["items"], v[k], file, where + "[" + std::to_string(k) + "]");
  }
  if (v.is_object()) {
    if (s.contains("required"))
      for (const auto& r : s["required"])
        if (!v.contains(r.get<std::string>()))
          fail(file, where, "missing required key \"" + r.get<std::string>() + "\"");
    const json* props = s.contains("properties") ? &s["properties"] : nullptr;
    for (auto it = v.begin(); it != v.end(); ++it) {
      std::string p = child_path(where, it.key());
      if (props && props->contains(it.key())) {
        validate_json_schema((*props)[it.key()], it.value(), file, p);
      } else if (s.contains("additionalProperties")) {
        const json& ap = s["additionalProperties"];
        if (ap.is_boolean() && !ap.get<bool>()) {
          std::string known;
          if (props)
            for (auto q = props->begin(); q != props->end(); ++q)
              if (q.key() != "$schema") known += (known.empty() ? "" : ", ") + q.key();
          fail(file, p, "unknown key" + (known.empty() ? std::string() : " (expected one of: " + known + ")"));
        }
        validate_json_schema(ap, it.value(), file, p);
      }
    }
  }
}

}  // namespace asmplan
