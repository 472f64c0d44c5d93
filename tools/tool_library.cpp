// Loading the tool library (paper, section 8.2): families x size rows are expanded into concrete tools by
// evaluating each family's geometry expressions over the row's parameters; matching fasteners to tools.
#include "tools/tool_library.h"

#include "tools/tool_library_data.h"   // generated: kBuiltinToolLibrary (tool-library.json)
#include "core/error.h"
#include "core/io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>

namespace asmplan::constraints {
namespace {

using Params = std::vector<std::pair<std::string, double>>;

[[noreturn]] void bad(const std::string& source, const std::string& where, const std::string& what) {
  throw InputError(source + ": " + where + ": " + what);
}

// Recursive-descent evaluator: expr := term (('+'|'-') term)*; term := unary (('*'|'/') unary)*;
// unary := '-' unary | primary; primary := number | name | '(' expr ')'.
struct ExprParser {
  const std::string& s;
  const Params& params;
  const std::string& where;
  std::size_t i = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(where + ": expression \"" + s + "\": " + what + " at character " + std::to_string(i + 1));
  }
  void skip() { while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i; }
  double expr() {
    double v = term();
    for (skip(); i < s.size() && (s[i] == '+' || s[i] == '-'); skip()) {
      char op = s[i++];
      double r = term();
      v = op == '+' ? v + r : v - r;
    }
    return v;
  }
  double term() {
    double v = unary();
    for (skip(); i < s.size() && (s[i] == '*' || s[i] == '/'); skip()) {
      char op = s[i++];
      double r = unary();
      if (op == '/' && r == 0) fail("division by zero");
      v = op == '*' ? v * r : v / r;
    }
    return v;
  }
  double unary() {
    skip();
    if (i < s.size() && s[i] == '-') { ++i; return -unary(); }
    if (i < s.size() && s[i] == '+') { ++i; return unary(); }
    return primary();
  }
  double primary() {
    skip();
    if (i >= s.size()) fail("unexpected end");
    if (s[i] == '(') {
      ++i;
      double v = expr();
      skip();
      if (i >= s.size() || s[i] != ')') fail("expected ')'");
      ++i;
      return v;
    }
    if (std::isdigit(static_cast<unsigned char>(s[i])) || s[i] == '.') {
      std::size_t j = i;
      while (j < s.size() && (std::isdigit(static_cast<unsigned char>(s[j])) || s[j] == '.')) ++j;
      if (j < s.size() && (s[j] == 'e' || s[j] == 'E')) {
        ++j;
        if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
        while (j < s.size() && std::isdigit(static_cast<unsigned char>(s[j]))) ++j;
      }
      std::string num = s.substr(i, j - i);
      std::size_t used = 0;
      double v = 0;
      try { v = std::stod(num, &used); } catch (const std::exception&) { fail("bad number \"" + num + "\""); }
      if (used != num.size()) fail("bad number \"" + num + "\"");
      i = j;
      return v;
    }
    if (std::isalpha(static_cast<unsigned char>(s[i])) || s[i] == '_') {
      std::size_t j = i;
      while (j < s.size() && (std::isalnum(static_cast<unsigned char>(s[j])) || s[j] == '_')) ++j;
      std::string name = s.substr(i, j - i);
      for (const auto& [k, v] : params)
        if (k == name) { i = j; return v; }
      fail("unknown parameter \"" + name + "\"");
    }
    fail(std::string("unexpected '") + s[i] + "'");
  }
};

double number(const json& j, const Params& params, const std::string& source, const std::string& where) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) return eval_expression(j.get<std::string>(), params, source + ": " + where);
  bad(source, where, "expected a number or an expression string, got " + j.dump());
}

Vec3 point(const json& j, const Params& params, const std::string& source, const std::string& where) {
  if (!j.is_array() || j.size() != 3) bad(source, where, "expected [x, y, z], got " + j.dump());
  Vec3 v;
  for (int k = 0; k < 3; ++k) v[k] = number(j[k], params, source, where + "[" + std::to_string(k) + "]");
  return v;
}

const json& need(const json& j, const char* key, const std::string& source, const std::string& where) {
  if (!j.is_object()) bad(source, where, "expected an object");
  auto it = j.find(key);
  if (it == j.end()) bad(source, where, std::string("missing \"") + key + "\"");
  return *it;
}

std::vector<std::string> strings(const json& j, const std::string& source, const std::string& where) {
  if (!j.is_array()) bad(source, where, "expected an array of strings");
  std::vector<std::string> out;
  for (const auto& e : j) {
    if (!e.is_string()) bad(source, where, "expected strings, got " + e.dump());
    out.push_back(e.get<std::string>());
  }
  return out;
}

void extend_box(Aabb& b, const ToolPrimitive& p) {
  if (p.shape == "box") { b.extend(p.min); b.extend(p.max); return; }
  Vec3 r = Vec3::Constant(p.radius);
  b.extend(p.from - r); b.extend(p.from + r); b.extend(p.to - r); b.extend(p.to + r);
}

}  // namespace

double eval_expression(const std::string& expr, const Params& params, const std::string& where) {
  ExprParser p{expr, params, where};
  double v = p.expr();
  p.skip();
  if (p.i != expr.size()) p.fail("trailing characters");
  if (!std::isfinite(v)) p.fail("value is not finite");
  return v;
}

const std::vector<std::string>& known_head_types() {
  static const std::vector<std::string> heads = {"hex_socket", "hex", "phillips", "pozidriv", "torx", "slotted",
                                                 "rivet", "spot_weld", "clip", "pin", "dowel", "washer",
                                                 "plain", "grip", "square"};
  return heads;
}

const Tool* ToolLibrary::find(const std::string& name) const {
  for (const auto& t : tools)
    if (t.name == name) return &t;
  return nullptr;
}

ToolLibrary parse_tool_library(const std::string& text, const std::string& source) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(source + ": not valid JSON: " + e.what());
  }
  if (!doc.is_object() || doc.value("format", "") != "asmplan-tool-library")
    bad(source, "$.format", "expected \"asmplan-tool-library\"");
  if (doc.value("version", 0) != 1) bad(source, "$.version", "expected 1, got " + doc.value("version", json()).dump());
  const json& fams = need(doc, "families", source, "$");
  if (!fams.is_array() || fams.empty()) bad(source, "$.families", "expected a non-empty array");
  ToolLibrary lib;
  lib.source = source;
  std::set<std::string> names, family_names;
  const auto& heads = known_head_types();
  for (std::size_t f = 0; f < fams.size(); ++f) {
    const std::string fw = "$.families[" + std::to_string(f) + "]";
    const json& jf = fams[f];
    const json& jfam = need(jf, "family", source, fw);
    if (!jfam.is_string() || jfam.get<std::string>().empty()) bad(source, fw + ".family", "expected a name");
    const std::string family = jfam.get<std::string>();
    if (!family_names.insert(family).second) bad(source, fw + ".family", "duplicate family \"" + family + "\"");
    lib.families.push_back(family);
    const std::string prefix = jf.value("prefix", family + "-");
    std::vector<std::string> drives = strings(need(jf, "drives", source, fw), source, fw + ".drives");
    for (const auto& h : drives)
      if (std::find(heads.begin(), heads.end(), h) == heads.end())
        bad(source, fw + ".drives", "unknown head type \"" + h + "\"");
    const json& jengage = need(jf, "engage", source, fw);
    const json& sizes = need(jf, "sizes", source, fw);
    const json& geometry = need(jf, "geometry", source, fw);
    if (!sizes.is_array() || sizes.empty()) bad(source, fw + ".sizes", "expected a non-empty array");
    if (!geometry.is_array() || geometry.empty()) bad(source, fw + ".geometry", "expected a non-empty array");
    for (std::size_t r = 0; r < sizes.size(); ++r) {
      const std::string rw = fw + ".sizes[" + std::to_string(r) + "]";
      const json& row = sizes[r];
      if (!row.is_object()) bad(source, rw, "expected an object");
      Params params;
      Tool t;
      for (auto it = row.begin(); it != row.end(); ++it) {
        if (it.key() == "label" || it.key() == "fits" || it.key() == "fits_range") continue;
        if (!it.value().is_number()) bad(source, rw + "." + it.key(), "expected a number, got " + it.value().dump());
        params.emplace_back(it.key(), it.value().get<double>());
      }
      const json& label = need(row, "label", source, rw);
      if (!label.is_string()) bad(source, rw + ".label", "expected a string");
      t.name = prefix + label.get<std::string>();
      if (!names.insert(t.name).second) bad(source, rw + ".label", "duplicate tool name \"" + t.name + "\"");
      t.family = family;
      t.title = jf.value("title", family);
      t.drives = drives;
      if (row.contains("fits")) {
        if (!row["fits"].is_array()) bad(source, rw + ".fits", "expected an array of sizes");
        for (const auto& v : row["fits"]) {
          if (!v.is_number() || !(v.get<double>() > 0)) bad(source, rw + ".fits", "expected positive sizes, got " + v.dump());
          t.fits.push_back(v.get<double>());
        }
      }
      if (row.contains("fits_range")) {
        const json& fr = row["fits_range"];
        if (!fr.is_array() || fr.size() != 2 || !fr[0].is_number() || !fr[1].is_number() ||
            fr[1].get<double>() < fr[0].get<double>())
          bad(source, rw + ".fits_range", "expected [min, max], got " + fr.dump());
        t.fits_min = fr[0].get<double>();
        t.fits_max = fr[1].get<double>();
      }
      t.engage.mode = need(jengage, "mode", source, fw + ".engage").get<std::string>();
      static const std::set<std::string> modes = {"recess", "envelop", "jaw", "grip", "press", "clamp"};
      if (!modes.count(t.engage.mode)) bad(source, fw + ".engage.mode", "unknown mode \"" + t.engage.mode + "\"");
      t.engage.depth = number(jengage.value("depth", json(0)), params, source, rw + " engage.depth");
      t.engage.clearance = number(jengage.value("clearance", json(0)), params, source, rw + " engage.clearance");
      t.engage.swing_deg = number(jengage.value("swing_deg", json(0)), params, source, rw + " engage.swing_deg");
      if (jengage.contains("approach")) {
        t.engage.approach.clear();
        for (const auto& u : strings(jengage["approach"], source, fw + ".engage.approach")) {
          if (u == "z") t.engage.approach.push_back(Vec3::UnitZ());
          else if (u == "x") t.engage.approach.push_back(Vec3::UnitX());
          else bad(source, fw + ".engage.approach", "unknown approach \"" + u + "\" (\"z\" or \"x\")");
        }
        if (t.engage.approach.empty()) bad(source, fw + ".engage.approach", "needs at least one way in");
      }
      if (t.engage.clearance < 0 || t.engage.swing_deg < 0 || t.engage.swing_deg > 360)
        bad(source, fw + ".engage", "clearance must be >= 0 and swing_deg in [0, 360]");
      for (std::size_t g = 0; g < geometry.size(); ++g) {
        const std::string gw = fw + ".geometry[" + std::to_string(g) + "] (size " + label.get<std::string>() + ")";
        const json& jg = geometry[g];
        ToolPrimitive p;
        const json& shape = need(jg, "shape", source, gw);
        p.shape = shape.is_string() ? shape.get<std::string>() : "";
        if (p.shape == "cylinder" || p.shape == "capsule") {
          p.radius = number(need(jg, "radius", source, gw), params, source, gw + ".radius");
          p.from = point(need(jg, "from", source, gw), params, source, gw + ".from");
          p.to = point(need(jg, "to", source, gw), params, source, gw + ".to");
          if (!(p.radius > 0)) bad(source, gw + ".radius", "must be positive, got " + std::to_string(p.radius));
          if (p.shape == "cylinder" && !((p.to - p.from).norm() > 0))
            bad(source, gw, "a cylinder needs distinct from and to");
        } else if (p.shape == "box") {
          p.min = point(need(jg, "min", source, gw), params, source, gw + ".min");
          p.max = point(need(jg, "max", source, gw), params, source, gw + ".max");
          if (!((p.max - p.min).array() > 0).all()) bad(source, gw, "box max must exceed min on every axis");
        } else {
          bad(source, gw + ".shape", "unknown shape " + shape.dump() + " (cylinder, capsule or box)");
        }
        extend_box(t.box, p);
        t.geometry.push_back(p);
      }
      lib.tools.push_back(std::move(t));
    }
  }
  return lib;
}

ToolLibrary load_tool_library(const std::string& path) { return parse_tool_library(read_file(path), path); }

const ToolLibrary& builtin_tool_library() {
  static const ToolLibrary lib = parse_tool_library(kBuiltinToolLibrary, "built-in tool library (constraints/tool-library.json)");
  return lib;
}

std::vector<const Tool*> match_tools(const ToolLibrary& lib, const std::string& head, double size) {
  std::vector<const Tool*> out;
  for (const auto& family : lib.families) {
    const Tool* best = nullptr;
    double best_err = 0.12 + 1e-9;   // relative size error allowed for an exact fit; first best wins
    const Tool* ranged = nullptr;
    for (const auto& t : lib.tools) {
      if (t.family != family || std::find(t.drives.begin(), t.drives.end(), head) == t.drives.end()) continue;
      if (size > 0)
        for (double f : t.fits) {
          double err = std::abs(f - size) / size;
          if (err < best_err) { best_err = err; best = &t; }
        }
      if (!ranged && t.fits_max >= t.fits_min && (size <= 0 ? true : (size >= t.fits_min && size <= t.fits_max)))
        ranged = &t;
    }
    if (best) out.push_back(best);
    else if (ranged) out.push_back(ranged);
  }
  return out;
}

}  // namespace asmplan::constraints
