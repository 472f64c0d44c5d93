// JSON and binary I/O of the work files (see io.h). Every reader validates what it reads and names the
// file and key path of a bad value: the files may have been edited by hand or come from another version.
#include "core/io.h"
#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>
#include <thread>
#include <filesystem>
#include <fstream>
#include <map>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <fcntl.h>
#include <limits>
#include <unistd.h>

namespace fs = std::filesystem;

namespace asmplan {

namespace {

// write(2) all of `data` to `fd`; false (errno set) on any failure, e.g. ENOSPC or EFBIG.
bool write_all(int fd, const char* data, std::size_t n) {
  while (n > 0) {
    ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& data) {
  fs::path p(path);
  std::error_code ec;
  if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
  // A name no other writer uses (pid and a per-process counter: threads may write at once), ending in
  // ".tmp.<pid>.<n>" so that `asmplan run` can sweep the leftovers of a killed run.
  static std::atomic<unsigned> counter{0};
  std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError("cannot write " + path + ": " + std::strerror(errno));
  // SIGXFSZ (a file-size limit) must become an error here, not kill the process.
  static const bool ignore_xfsz = [] { ::signal(SIGXFSZ, SIG_IGN); return true; }();
  (void)ignore_xfsz;
  bool ok = write_all(fd, data.data(), data.size());
  int err = errno;
  if (::close(fd) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (!ok) {
    fs::remove(tmp, ec);
    throw InputError("cannot write " + path + ": " + std::strerror(err) +
                     (err == ENOSPC || err == EFBIG || err == EDQUOT ? " (the disk or quota is full; nothing was replaced)" : ""));
  }
  fs::rename(tmp, p, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw InputError("cannot rename " + tmp + " to " + path + ": " + ec.message());
  }
}

std::string read_file(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file");
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory, expected a file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(path + ": cannot read: " + std::strerror(errno));
  // One pre-sized read: the mesh store is tens of MB, and a stringstream copies it twice.
  std::streamoff size = in.tellg();
  if (size < 0) throw InputError(path + ": cannot read: " + std::strerror(errno));
  if (static_cast<std::uint64_t>(size) > max_bytes)
    throw InputError(path + ": the file is " + std::to_string(size) + " bytes, more than the limit of " +
                     std::to_string(max_bytes) + " bytes for this file (docs/reliability.md)");
  std::string data(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  in.read(data.data(), size);
  if (in.gcount() != size) throw InputError(path + ": cannot read: short read");
  return data;
}

std::string read_file(const std::string& path) { return read_file(path, std::numeric_limits<std::size_t>::max()); }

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

void write_json_file(const std::string& path, const json& j) { write_file_atomic(path, j.dump(2) + "\n"); }

double tidy(double x) {
  if (!std::isfinite(x) || x == 0) return x;
  double mag = std::pow(10.0, std::floor(std::log10(std::fabs(x))) - 9);
  double r = std::round(x / mag) * mag;
  // Near the ends of the double range the rounding overflows (1.7e308) or divides by a zero magnitude
  // (subnormals): keep x, which is finite (found by fuzz_assembly: a box corner written back as null).
  if (!(mag > 0) || !std::isfinite(r)) return x;
  return std::fabs(r) < 1e-300 ? 0.0 : r;
}

std::string fmt(const char* printf_format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, printf_format, x);
  return buf;
}

json to_json(const Vec3& v) { return json::array({tidy(v.x()), tidy(v.y()), tidy(v.z())}); }

namespace {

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

// A whole number in [lo, hi] (counts and indices: a cast of a huge or fractional double to an integer type is
// undefined behaviour, found by the assembly fuzzer as "triangles": 4.8e94).
long long need_whole(const json& j, const char* key, const std::string& file, const std::string& where, double lo,
                     double hi) {
  double x = need_number(j, key, file, where);
  if (x != std::floor(x) || x < lo || x > hi)
    bad(file, where + "." + key, "expected a whole number from " + std::to_string(static_cast<long long>(lo)) + " to " +
                                     std::to_string(static_cast<long long>(hi)) + ", got " +
                                     j.at(key).dump());
  return static_cast<long long>(x);
}

// Optional keys: `def` when `key` is absent, else its value, which must be of def's type (json::value
// throws a nlohmann type_error on another type: found by the plan and contacts fuzzers, "objective": 4
// and "area": "face").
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

// `v` itself, when it is an array (the readers index arrays by position; an object or a string would
// throw a nlohmann type_error, found as such by the fuzzers).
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

json box_json(const Aabb& b) { return {{"min", to_json(b.min)}, {"max", to_json(b.max)}}; }

}  // namespace

Vec3 vec3_from_json(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InputError(where + ": expected [x, y, z], got " + j.dump());
  Vec3 v(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  if (!v.allFinite()) throw InputError(where + ": coordinates must be finite");
  return v;
}

// ---------------------------------------------------------------- assembly.json

json to_json(const Assembly& a) {
  json parts = json::array();
  for (const auto& p : a.parts) {
    parts.push_back({{"id", p.id},
                     {"name", p.name},
                     {"source", p.source},
                     {"kind", p.kind},
                     {"triangles", p.triangles},
                     {"vertices", p.vertices},
                     {"box", box_json(p.box)},
                     {"volume", tidy(p.volume)},
                     {"warnings", p.warnings}});
    if (p.kind_declared) parts.back()["kind_declared"] = true;
    // An empty box (infinite corners: a part read without one) is left out, never written as nulls
    // (found by fuzz_assembly: such a file did not read back).
    if (p.box.empty()) parts.back().erase("box");
    if (p.moves) parts.back()["moves"] = *p.moves;
    if (!p.material.empty()) parts.back()["material"] = p.material;
    if (p.service) parts.back()["service"] = *p.service;
    if (p.density != 1) parts.back()["density"] = p.density;
  }
  json fasteners = json::array();
  for (const auto& f : a.fasteners) {
    json jf = {{"part", f.part}, {"fastens", f.fastens}};
    if (!f.tool.empty()) jf["tool"] = f.tool;
    if (!f.head.empty()) jf["head"] = f.head;
    if (f.size > 0) jf["size"] = f.size;
    fasteners.push_back(jf);
  }
  json tools = json::array();
  for (const auto& t : a.tools) tools.push_back({{"tool", t.tool}, {"targets", t.targets}});
  json subs = json::array();
  for (const auto& s : a.subassemblies) subs.push_back({{"name", s.name}, {"parts", s.parts}});
  json rules = {{"linear_only", a.rules.linear_only}};
  if (!a.rules.base_part.empty()) rules["base_part"] = a.rules.base_part;
  json dirs = json::array();
  for (const auto& d : a.rules.allowed_directions) dirs.push_back(to_json(d));
  rules["allowed_directions"] = dirs;
  json prec = json::array();
  for (const auto& [x, y] : a.rules.precedence) prec.push_back({{"before", x}, {"after", y}});
  rules["precedence"] = prec;
  json settings = {{"tessellation_tolerance", a.settings.tessellation_tolerance},
                   {"angle_tolerance_deg", a.settings.angle_tolerance_deg},
                   {"interference", a.settings.interference}};
  if (a.settings.contact_tolerance) settings["contact_tolerance"] = *a.settings.contact_tolerance;
  json out = {{"format", "asmplan-assembly"},
          {"version", 1},
          {"name", a.name},
          {"units", a.units},
          {"up", to_json(a.up)},
          {"tolerance", tidy(a.tolerance)},
          {"box", box_json(a.box())},
          {"parts", parts},
          {"fasteners", fasteners},
          {"tools", tools},
          {"subassemblies", subs},
          {"rules", rules},
          {"settings", settings}};
  if (a.friction != 0.3) out["friction"] = a.friction;   // written when not the default (issue 14)
  if (a.box().empty()) out["box"] = json::object();
  return out;
}

static Assembly assembly_from_json_(const json& j, const std::string& file) {
  Assembly a;
  a.name = need_string(j, "name", file, "$");
  a.units = need_string(j, "units", file, "$");
  a.up = vec3_from_json(need(j, "up", file, "$"), file + ": $.up");
  a.tolerance = need_number(j, "tolerance", file, "$");
  a.friction = opt_number(j, "friction", 0.3, file, "$");
  if (!(a.friction >= 0)) bad(file, "$.friction", "must be non-negative, got " + std::to_string(a.friction));
  if (!(a.tolerance > 0)) bad(file, "$.tolerance", "must be positive, got " + std::to_string(a.tolerance));
  const json& parts = need(j, "parts", file, "$");
  if (!parts.is_array()) bad(file, "$.parts", "expected an array");
  for (std::size_t k = 0; k < parts.size(); ++k) {
    std::string w = "$.parts[" + std::to_string(k) + "]";
    const json& jp = parts[k];
    Part p;
    p.id = static_cast<int>(need_whole(jp, "id", file, w, 0, 1e9));
    if (p.id != static_cast<int>(k)) bad(file, w + ".id", "expected " + std::to_string(k));
    p.name = need_string(jp, "name", file, w);
    p.source = opt_string(jp, "source", "", file, w);
    p.kind = opt_string(jp, "kind", "part", file, w);
    p.kind_declared = opt_bool(jp, "kind_declared", false, file, w);
    if (jp.contains("moves")) p.moves = opt_bool(jp, "moves", false, file, w);
    p.material = opt_string(jp, "material", "", file, w);
    if (jp.contains("service")) p.service = opt_bool(jp, "service", false, file, w);
    p.triangles = static_cast<std::size_t>(need_whole(jp, "triangles", file, w, 0, 1e15));
    p.vertices = static_cast<std::size_t>(need_whole(jp, "vertices", file, w, 0, 1e15));
    if (jp.contains("box")) {
      p.box.min = vec3_from_json(need(jp["box"], "min", file, w + ".box"), file + ": " + w + ".box.min");
      p.box.max = vec3_from_json(need(jp["box"], "max", file, w + ".box"), file + ": " + w + ".box.max");
    }
    p.volume = opt_number(jp, "volume", 0.0, file, w);
    p.density = opt_number(jp, "density", 1.0, file, w);
    if (!(p.density > 0)) bad(file, w + ".density", "must be positive, got " + std::to_string(p.density));
    if (jp.contains("warnings")) p.warnings = string_list(jp["warnings"], file, w + ".warnings");
    a.parts.push_back(std::move(p));
  }
  if (j.contains("fasteners")) {
    const json& fs_ = need_array(j["fasteners"], file, "$.fasteners");
    for (std::size_t k = 0; k < fs_.size(); ++k) {
      std::string w = "$.fasteners[" + std::to_string(k) + "]";
      FastenerDecl f;
      f.part = need_string(fs_[k], "part", file, w);
      if (fs_[k].contains("fastens")) f.fastens = string_list(fs_[k]["fastens"], file, w + ".fastens");
      f.tool = opt_string(fs_[k], "tool", "", file, w);
      f.head = opt_string(fs_[k], "head", "", file, w);
      f.size = opt_number(fs_[k], "size", 0.0, file, w);
      a.fasteners.push_back(f);
    }
  }
  if (j.contains("tools"))
    for (std::size_t k = 0; k < need_array(j["tools"], file, "$.tools").size(); ++k) {
      std::string w = "$.tools[" + std::to_string(k) + "]";
      a.tools.push_back({need_string(j["tools"][k], "tool", file, w),
                         string_list(need(j["tools"][k], "targets", file, w), file, w + ".targets")});
    }
  if (j.contains("subassemblies"))
    for (std::size_t k = 0; k < need_array(j["subassemblies"], file, "$.subassemblies").size(); ++k) {
      std::string w = "$.subassemblies[" + std::to_string(k) + "]";
      a.subassemblies.push_back({need_string(j["subassemblies"][k], "name", file, w),
                                 string_list(need(j["subassemblies"][k], "parts", file, w), file, w + ".parts")});
    }
  if (j.contains("rules")) {
    const json& r = j["rules"];
    a.rules.base_part = opt_string(r, "base_part", "", file, "$.rules");
    a.rules.linear_only = opt_bool(r, "linear_only", false, file, "$.rules");
    if (r.contains("allowed_directions"))
      for (std::size_t k = 0; k < need_array(r["allowed_directions"], file, "$.rules.allowed_directions").size(); ++k)
        a.rules.allowed_directions.push_back(
            vec3_from_json(r["allowed_directions"][k], file + ": $.rules.allowed_directions[" + std::to_string(k) + "]"));
    if (r.contains("precedence"))
      for (std::size_t k = 0; k < need_array(r["precedence"], file, "$.rules.precedence").size(); ++k) {
        std::string w = "$.rules.precedence[" + std::to_string(k) + "]";
        a.rules.precedence.emplace_back(need_string(r["precedence"][k], "before", file, w),
                                        need_string(r["precedence"][k], "after", file, w));
      }
  }
  if (j.contains("settings")) {
    const json& s = j["settings"];
    if (s.contains("contact_tolerance")) a.settings.contact_tolerance = need_number(s, "contact_tolerance", file, "$.settings");
    a.settings.tessellation_tolerance = opt_number(s, "tessellation_tolerance", 0.0, file, "$.settings");
    a.settings.angle_tolerance_deg = opt_number(s, "angle_tolerance_deg", 5.0, file, "$.settings");
    a.settings.interference = opt_string(s, "interference", "join", file, "$.settings");
  }
  return a;
}

// ---------------------------------------------------------------- contacts.json

json to_json(const ContactSet& c) {
  json pairs = json::array();
  for (const auto& p : c.pairs) {
    json patches = json::array();
    for (const auto& q : p.patches) {
      json pts = json::array();
      for (const auto& v : q.points) pts.push_back(to_json(v));
      patches.push_back({{"normal", to_json(q.normal)}, {"points", pts}, {"area", tidy(q.area)}, {"type", q.type}});
    }
    pairs.push_back({{"a", p.a_name}, {"b", p.b_name}, {"patches", patches}});
  }
  json inter = json::array();
  for (const auto& i : c.interferences) {
    inter.push_back({{"a", i.a_name}, {"b", i.b_name}, {"depth", tidy(i.depth)}, {"at", to_json(i.at)}});
    if (i.coincident) inter.back()["coincident"] = true;
  }
  json graph = json::array();
  for (const auto& p : c.pairs) graph.push_back({p.a_name, p.b_name});
  for (const auto& i : c.interferences) graph.push_back({i.a_name, i.b_name});
  std::sort(graph.begin(), graph.end());
  graph.erase(std::unique(graph.begin(), graph.end()), graph.end());
  return {{"format", "asmplan-contacts"},
          {"version", 1},
          {"tolerance", tidy(c.tolerance)},
          {"interference_policy", c.interference_policy},
          {"pairs", pairs},
          {"interferences", inter},
          {"connections", graph}};
}

static ContactSet contacts_from_json_(const json& j, const std::string& file, const Assembly& a) {
  ContactSet c;
  c.tolerance = need_number(j, "tolerance", file, "$");
  if (!(c.tolerance > 0)) bad(file, "$.tolerance", "must be positive");
  c.interference_policy = opt_string(j, "interference_policy", "join", file, "$");
  auto part_id = [&](const std::string& name, const std::string& where) {
    int id = a.find(name);
    if (id < 0) bad(file, where, "unknown part \"" + name + "\" (not in assembly.json)");
    return id;
  };
  const json& pairs = need_array(need(j, "pairs", file, "$"), file, "$.pairs");
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    std::string w = "$.pairs[" + std::to_string(k) + "]";
    ContactPair p;
    p.a_name = need_string(pairs[k], "a", file, w);
    p.b_name = need_string(pairs[k], "b", file, w);
    p.a = part_id(p.a_name, w + ".a");
    p.b = part_id(p.b_name, w + ".b");
    const json& patches = need_array(need(pairs[k], "patches", file, w), file, w + ".patches");
    for (std::size_t m = 0; m < patches.size(); ++m) {
      std::string wm = w + ".patches[" + std::to_string(m) + "]";
      Patch q;
      q.normal = vec3_from_json(need(patches[m], "normal", file, wm), file + ": " + wm + ".normal");
      for (std::size_t n = 0; n < need_array(need(patches[m], "points", file, wm), file, wm + ".points").size(); ++n)
        q.points.push_back(vec3_from_json(patches[m]["points"][n], file + ": " + wm + ".points"));
      q.area = opt_number(patches[m], "area", 0.0, file, wm);
      q.type = opt_string(patches[m], "type", "face", file, wm);
      p.patches.push_back(std::move(q));
    }
    c.pairs.push_back(std::move(p));
  }
  if (j.contains("interferences"))
    for (std::size_t k = 0; k < need_array(j["interferences"], file, "$.interferences").size(); ++k) {
      std::string w = "$.interferences[" + std::to_string(k) + "]";
      const json& ji = j["interferences"][k];
      Interference i;
      i.a_name = need_string(ji, "a", file, w);
      i.b_name = need_string(ji, "b", file, w);
      i.a = part_id(i.a_name, w + ".a");
      i.b = part_id(i.b_name, w + ".b");
      i.depth = need_number(ji, "depth", file, w);
      i.at = vec3_from_json(need(ji, "at", file, w), file + ": " + w + ".at");
      i.coincident = ji.contains("coincident") && ji["coincident"].is_boolean() && ji["coincident"].get<bool>();
      c.interferences.push_back(i);
    }
  return c;
}

// ---------------------------------------------------------------- plan.json

namespace {

// A step's poses (docs/plan-json.md): [{"translation": [x, y, z], "rotation": [w, x, y, z]}, ...], unit
// quaternions, the last pose the identity (the assembled placement).
std::vector<Pose> poses_from_json(const json& j, const std::string& file, const std::string& where) {
  if (!j.is_array()) bad(file, where, "expected an array of poses");
  std::vector<Pose> out;
  for (std::size_t k = 0; k < j.size(); ++k) {
    std::string w = where + "[" + std::to_string(k) + "]";
    Pose q;
    q.translation = vec3_from_json(need(j[k], "translation", file, w), file + ": " + w + ".translation");
    const json& r = need(j[k], "rotation", file, w);
    if (!r.is_array() || r.size() != 4 || !r[0].is_number() || !r[1].is_number() || !r[2].is_number() ||
        !r[3].is_number())
      bad(file, w + ".rotation", "expected [w, x, y, z], got " + r.dump());
    q.rotation = Eigen::Quaterniond(r[0].get<double>(), r[1].get<double>(), r[2].get<double>(), r[3].get<double>());
    double norm = q.rotation.norm();
    if (!std::isfinite(norm) || std::abs(norm - 1.0) > 1e-6)
      bad(file, w + ".rotation", "not a unit quaternion (norm " + std::to_string(norm) + ")");
    q.rotation.normalize();
    out.push_back(q);
  }
  if (!out.empty() && (out.back().translation.norm() > 1e-9 || out.back().rotation.angularDistance(Eigen::Quaterniond::Identity()) > 1e-9))
    bad(file, where, "the last pose must be the identity (the assembled placement)");
  return out;
}

}  // namespace

json tree_to_json(const TreeNode& root) {
  json nodes = json::array();
  if (root.parts.empty() && root.children.empty()) return {{"root", nullptr}, {"nodes", nodes}};
  // Preorder with an explicit stack: (node, parent id, slot in the parent's children).
  struct Todo {
    const TreeNode* n;
    int parent, slot;
  };
  std::map<const TreeNode*, std::size_t> size;   // parts under each inner node, from its leaves
  visit_postorder(root, [&](const TreeNode& n) {
    if (n.children.empty()) return;
    std::size_t k = 0;
    for (const auto& c : n.children) k += c.children.empty() ? c.parts.size() : size[&c];
    size[&n] = k;
  });
  std::vector<Todo> stack = {{&root, -1, 0}};
  while (!stack.empty()) {
    Todo t = stack.back();
    stack.pop_back();
    const TreeNode& n = *t.n;
    int id = static_cast<int>(nodes.size());
    json j = {{"id", id}};
    if (n.children.empty()) {
      j["parts"] = n.parts;
    } else {
      j["step"] = n.step;
      j["size"] = size[&n];
      j["children"] = json::array();
      for (std::size_t k = 0; k < n.children.size(); ++k) j["children"].push_back(-1);
    }
    if (!n.label.empty()) j["label"] = n.label;
    nodes.push_back(std::move(j));
    if (t.parent >= 0) nodes[static_cast<std::size_t>(t.parent)]["children"][static_cast<std::size_t>(t.slot)] = id;
    for (int k = static_cast<int>(n.children.size()) - 1; k >= 0; --k) stack.push_back({&n.children[static_cast<std::size_t>(k)], id, k});
  }
  return {{"root", 0}, {"nodes", nodes}};
}

TreeNode tree_from_json(const json& j, const std::string& file, const std::string& where) {
  if (!j.is_object()) bad(file, where, "expected an object {\"root\", \"nodes\"}");
  if (j.contains("parts") && !j.contains("nodes"))
    bad(file, where, "a nested tree (plan.json version 1); this asmplan reads the flat tree of version 2: rerun asmplan-plan");
  const json& nodes = need(j, "nodes", file, where);
  if (!nodes.is_array()) bad(file, where + ".nodes", "expected an array");
  if (nodes.empty()) return TreeNode{};
  const json& root = need(j, "root", file, where);
  if (!root.is_number_integer() || root.get<long>() != 0)
    bad(file, where + ".root", "expected 0 (the first node), got " + root.dump());
  const std::size_t n = nodes.size();
  // Children have larger ids than their parent and every node but the root has exactly one parent: then
  // the nodes form one tree (following parents strictly decreases the id and ends at the root).
  std::vector<char> has_parent(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    std::string w = where + ".nodes[" + std::to_string(k) + "]";
    const json& jn = nodes[k];
    const json& id = need(jn, "id", file, w);
    if (!id.is_number_integer() || id.get<long>() != static_cast<long>(k))
      bad(file, w + ".id", "expected " + std::to_string(k) + " (ids are the positions in the array), got " + id.dump());
    if (!jn.contains("children")) {
      string_list(need(jn, "parts", file, w), file, w + ".parts");
      continue;
    }
    if (jn.contains("parts")) bad(file, w, "an inner node lists no parts (its parts are its leaves')");
    const json& ch = jn["children"];
    if (!ch.is_array() || ch.size() != 2) bad(file, w + ".children", "expected two node ids [base, moving], got " + ch.dump());
    for (const auto& c : ch) {
      if (!c.is_number_integer() || c.get<long>() <= static_cast<long>(k) || c.get<long>() >= static_cast<long>(n))
        bad(file, w + ".children", "expected ids of later nodes (" + std::to_string(k + 1) + ".." + std::to_string(n - 1) +
                                       "), got " + c.dump());
      if (has_parent[c.get<std::size_t>()]++) bad(file, w + ".children", "node " + c.dump() + " has two parents");
    }
    const json& step = need(jn, "step", file, w);
    if (!step.is_number_integer() || step.get<long>() < 1) bad(file, w + ".step", "expected a step index >= 1, got " + step.dump());
  }
  for (std::size_t k = 1; k < n; ++k)
    if (!has_parent[k]) bad(file, where + ".nodes[" + std::to_string(k) + "]", "is no node's child (not in the tree)");
  // Build from the last node to the first: children are done before their parent; moving a TreeNode
  // into its parent is O(1), so the depth of the tree costs nothing. Inner nodes get no `parts` (plan.h).
  std::vector<TreeNode> built(n);
  std::vector<std::size_t> size(n, 0);
  for (std::size_t k = n; k-- > 0;) {
    const json& jn = nodes[k];
    TreeNode& t = built[k];
    t.label = opt_string(jn, "label", "", file, where + ".nodes[" + std::to_string(k) + "]");
    if (!jn.contains("children")) {
      t.parts = jn["parts"].get<std::vector<std::string>>();
      size[k] = t.parts.size();
      continue;
    }
    t.step = jn["step"].get<int>();
    t.children.reserve(2);
    for (const auto& c : jn["children"]) {
      size[k] += size[c.get<std::size_t>()];
      t.children.push_back(std::move(built[c.get<std::size_t>()]));
    }
    if (jn.contains("size") && (!jn["size"].is_number_integer() || jn["size"].get<std::size_t>() != size[k]))
      bad(file, where + ".nodes[" + std::to_string(k) + "].size",
          "says " + jn["size"].dump() + " but its leaves hold " + std::to_string(size[k]) + " parts");
  }
  return std::move(built[0]);
}

json to_json(const Plan& p) {
  json steps = json::array();
  for (const auto& s : p.steps) {
    json js = {{"index", s.index},
               {"moving", s.moving},
               {"base", s.base},
               {"insert_direction", to_json(s.insert_direction)},
               {"motion", s.motion},
               {"tools", s.tools}};
    if (!s.fastener.empty()) js["fastener"] = s.fastener;
    if (!s.path.empty()) {
      json poses = json::array();
      for (const auto& q : s.path)
        poses.push_back({{"translation", to_json(q.translation)},
                         {"rotation", {q.rotation.w(), q.rotation.x(), q.rotation.y(), q.rotation.z()}}});
      js["path"] = poses;
    }
    js["stable"] = s.stable;
    js["hold"] = s.hold;
    steps.push_back(js);
  }
  json locked = json::array();
  for (const auto& l : p.locked) locked.push_back({{"parts", l.parts}, {"reason", l.reason}});
  json limits = json::array();
  for (const auto& l : p.limits) limits.push_back({{"search", l.search}, {"detail", l.detail}});
  json fasteners = json::array();
  for (const auto& f : p.fasteners) {
    json jf = {{"name", f.name}, {"fastens", f.fastens}, {"found_by", f.found_by}, {"tool", f.tool}};
    if (!f.why.empty()) jf["why"] = f.why;
    fasteners.push_back(jf);
  }
  const SearchStats& ss = p.search;
  json search = {{"searched", ss.searched},     {"objective", ss.objective}, {"subassemblies", ss.subassemblies},
                 {"splits", ss.splits},         {"cost", ss.cost},           {"first_cost", ss.first_cost},
                 {"terms", ss.terms},           {"first_terms", ss.first_terms},
                 {"budget_out", ss.budget_out}};   // no seconds: plan.json is the same on every run (-v prints them)
  return {{"format", "asmplan-plan"},
          {"version", 2},
          {"status", p.status},
          {"strategy", p.strategy},
          {"steps", steps},
          {"tree", tree_to_json(p.tree)},
          {"locked", locked},
          {"fasteners", fasteners},
          {"warnings", p.warnings},
          {"limits", limits},
          {"search", search},
          {"stats", {{"directions_evaluated", p.directions_evaluated}, {"sweeps", p.sweeps}}}};
}

static Plan plan_from_json_(const json& j, const std::string& file) {
  Plan p;
  p.status = need_string(j, "status", file, "$");
  if (p.status != "complete" && p.status != "partial" && p.status != "infeasible")
    bad(file, "$.status", "expected \"complete\", \"partial\" or \"infeasible\", got \"" + p.status + "\"");
  p.strategy = opt_string(j, "strategy", "linear", file, "$");
  const json& steps = need_array(need(j, "steps", file, "$"), file, "$.steps");
  for (std::size_t k = 0; k < steps.size(); ++k) {
    std::string w = "$.steps[" + std::to_string(k) + "]";
    Step s;
    s.index = static_cast<int>(need_whole(steps[k], "index", file, w, 0, 1e9));
    s.moving = string_list(need(steps[k], "moving", file, w), file, w + ".moving");
    s.base = string_list(need(steps[k], "base", file, w), file, w + ".base");
    s.insert_direction = vec3_from_json(need(steps[k], "insert_direction", file, w), file + ": " + w + ".insert_direction");
    s.motion = opt_string(steps[k], "motion", "translation", file, w);
    if (steps[k].contains("tools")) s.tools = string_list(steps[k]["tools"], file, w + ".tools");
    s.fastener = opt_string(steps[k], "fastener", "", file, w);
    if (s.motion != "translation" && s.motion != "rotation" && s.motion != "path")
      bad(file, w + ".motion", "expected \"translation\", \"rotation\" or \"path\", got \"" + s.motion + "\"");
    if (steps[k].contains("path")) s.path = poses_from_json(steps[k]["path"], file, w + ".path");
    if (s.motion != "translation" && s.path.empty()) bad(file, w + ".path", "a \"" + s.motion + "\" step needs its poses");
    s.stable = opt_bool(steps[k], "stable", true, file, w);
    if (steps[k].contains("hold")) s.hold = string_list(steps[k]["hold"], file, w + ".hold");
    p.steps.push_back(std::move(s));
  }
  if (j.contains("tree")) p.tree = tree_from_json(j["tree"], file, "$.tree");
  if (j.contains("locked"))
    for (const auto& l : need_array(j["locked"], file, "$.locked")) p.locked.push_back({string_list(need(l, "parts", file, "$.locked"), file, "$.locked"), opt_string(l, "reason", "", file, "$.locked")});
  if (j.contains("fasteners"))
    for (const auto& f : need_array(j["fasteners"], file, "$.fasteners"))
      p.fasteners.push_back({opt_string(f, "name", "", file, "$.fasteners"),
                             string_list(opt_key(f, "fastens", file, "$.fasteners") ? f["fastens"] : json::array(), file, "$.fasteners"),
                             opt_string(f, "found_by", "", file, "$.fasteners"), opt_string(f, "tool", "", file, "$.fasteners"),
                             opt_string(f, "why", "", file, "$.fasteners")});
  if (j.contains("warnings")) p.warnings = string_list(j["warnings"], file, "$.warnings");
  if (j.contains("limits")) {
    const json& lim = j["limits"];
    if (!lim.is_array()) bad(file, "$.limits", "expected an array");
    for (std::size_t k = 0; k < lim.size(); ++k) {
      std::string w = "$.limits[" + std::to_string(k) + "]";
      p.limits.push_back({need_string(lim[k], "search", file, w), need_string(lim[k], "detail", file, w)});
    }
  }
  if (j.contains("search")) {   // the AND/OR search's statistics (optional; older plans have none)
    const json& s = j["search"];
    if (!s.is_object()) bad(file, "$.search", "expected an object");
    SearchStats& ss = p.search;
    ss.searched = opt_bool(s, "searched", false, file, "$.search");
    ss.objective = opt_string(s, "objective", "", file, "$.search");
    ss.subassemblies = static_cast<long>(opt_whole(s, "subassemblies", 0, file, "$.search"));
    ss.splits = static_cast<long>(opt_whole(s, "splits", 0, file, "$.search"));
    ss.cost = opt_number(s, "cost", 0.0, file, "$.search");
    ss.first_cost = opt_number(s, "first_cost", 0.0, file, "$.search");
    for (const char* key : {"terms", "first_terms"}) {
      if (!s.contains(key)) continue;
      if (!s[key].is_object()) bad(file, std::string("$.search.") + key, "expected an object of numbers");
      for (auto it = s[key].begin(); it != s[key].end(); ++it) {
        (std::string(key) == "terms" ? ss.terms : ss.first_terms)[it.key()] =
            static_cast<long>(need_whole(s[key], it.key().c_str(), file, std::string("$.search.") + key, -1e15, 1e15));
      }
    }
    ss.budget_out = opt_bool(s, "budget_out", false, file, "$.search");
    ss.seconds = opt_number(s, "seconds", 0.0, file, "$.search");
  }
  if (j.contains("stats")) {
    p.directions_evaluated = static_cast<long>(opt_whole(j["stats"], "directions_evaluated", 0, file, "$.stats"));
    p.sweeps = static_cast<long>(opt_whole(j["stats"], "sweeps", 0, file, "$.stats"));
  }
  return p;
}

// ---------------------------------------------------------------- the readers' safety net

// The readers above check every value they use; a nlohmann exception that still escapes (a type the
// checks missed) is bad input all the same: exit 2 naming the file, never an internal error.
template <class F>
auto guard_json(const std::string& file, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const json::exception& e) {
    throw InputError(file + ": unexpected value: " + e.what());
  }
}

Assembly assembly_from_json(const json& j, const std::string& file) {
  return guard_json(file, [&] { return assembly_from_json_(j, file); });
}

ContactSet contacts_from_json(const json& j, const std::string& file, const Assembly& a) {
  return guard_json(file, [&] { return contacts_from_json_(j, file, a); });
}

Plan plan_from_json(const json& j, const std::string& file) {
  return guard_json(file, [&] { return plan_from_json_(j, file); });
}

// ---------------------------------------------------------------- meshes.bin

namespace {
constexpr char kMagic[8] = {'A', 'S', 'M', 'P', 'L', 'A', 'N', 'M'};
template <class T>
void put(std::string& s, const T& v) { s.append(reinterpret_cast<const char*>(&v), sizeof v); }
}  // namespace

void write_mesh_store(const std::string& path, const std::vector<Mesh>& meshes) {
  std::size_t bytes = 16;
  for (const auto& m : meshes) bytes += 8 + 24 * m.vertices.size() + 12 * m.triangles.size();
  std::string s;
  s.reserve(bytes);
  s.append(kMagic, 8);
  put<std::uint32_t>(s, 1);
  put<std::uint32_t>(s, static_cast<std::uint32_t>(meshes.size()));
  for (const auto& m : meshes) {
    put<std::uint32_t>(s, static_cast<std::uint32_t>(m.vertices.size()));
    put<std::uint32_t>(s, static_cast<std::uint32_t>(m.triangles.size()));
    s.append(reinterpret_cast<const char*>(m.vertices.data()), 24 * m.vertices.size());
    s.append(reinterpret_cast<const char*>(m.triangles.data()), 12 * m.triangles.size());
  }
  write_file_atomic(path, s);
}

std::vector<Mesh> read_mesh_store(const std::string& path) { return parse_mesh_store(read_file(path), path); }

std::vector<Mesh> parse_mesh_store(const std::string& s, const std::string& path) {
  std::size_t pos = 0;
  auto take = [&](void* dst, std::size_t n) {
    if (pos + n > s.size()) throw InputError(path + ": mesh store is truncated at byte " + std::to_string(pos));
    if (n == 0) return;   // an empty part: dst may be null, which memcpy must not get (found by fuzz_meshstore)
    std::memcpy(dst, s.data() + pos, n);
    pos += n;
  };
  char magic[8];
  take(magic, 8);
  if (std::memcmp(magic, kMagic, 8) != 0) throw InputError(path + ": not an asmplan mesh store (bad magic)");
  std::uint32_t version = 0, count = 0;
  take(&version, 4);
  take(&count, 4);
  if (version != 1) throw InputError(path + ": mesh store version " + std::to_string(version) + " is not supported");
  // Every part takes at least 8 bytes (its two counts): a count the file cannot hold is refused before
  // anything is allocated for it.
  if (8ull * count > s.size() - pos)
    throw InputError(path + ": mesh store is truncated: it says " + std::to_string(count) + " parts but holds " +
                     std::to_string(s.size()) + " bytes");
  std::vector<Mesh> meshes(count);
  for (std::uint32_t k = 0; k < count; ++k) {
    std::uint32_t nv = 0, nt = 0;
    take(&nv, 4);
    take(&nt, 4);
    if (pos + 24ull * nv + 12ull * nt > s.size())
      throw InputError(path + ": mesh store is truncated in part " + std::to_string(k));
    meshes[k].vertices.resize(nv);
    meshes[k].triangles.resize(nt);
    take(meshes[k].vertices.data(), 24ull * nv);
    take(meshes[k].triangles.data(), 12ull * nt);
    for (const auto& t : meshes[k].triangles)
      for (auto i : t)
        if (i >= nv) throw InputError(path + ": part " + std::to_string(k) + ": triangle index out of range");
    for (const auto& v : meshes[k].vertices)
      if (!v.allFinite()) throw InputError(path + ": part " + std::to_string(k) + ": non-finite vertex");
  }
  if (pos != s.size()) throw InputError(path + ": trailing bytes after the last mesh");
  return meshes;
}

std::vector<Mesh> read_mesh_store(const std::string& path, const Assembly& a) {
  auto meshes = read_mesh_store(path);
  if (meshes.size() != a.parts.size())
    throw InputError(path + ": holds " + std::to_string(meshes.size()) + " meshes but assembly.json has " +
                     std::to_string(a.parts.size()) + " parts");
  for (std::size_t k = 0; k < meshes.size(); ++k)
    if (meshes[k].vertices.size() != a.parts[k].vertices || meshes[k].triangles.size() != a.parts[k].triangles)
      throw InputError(path + ": part \"" + a.parts[k].name + "\" has " + std::to_string(meshes[k].triangles.size()) +
                       " triangles in the store but " + std::to_string(a.parts[k].triangles) + " in assembly.json");
  return meshes;
}

}  // namespace asmplan
