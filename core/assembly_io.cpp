// assembly.json (see assembly_io.h): the Assembly as JSON and back; the reader checks every value and names
// the file and key path of a bad one (the file may have been edited by hand or come from another version).
#include "core/assembly_io.h"
#include "core/format.h"

#include <cmath>
#include <utility>

namespace asmplan {

using namespace core::detail;

json box_to_json(const Aabb& b) { return {{"min", to_json(b.min)}, {"max", to_json(b.max)}}; }

json to_json(const Assembly& a) {
  json parts = json::array();
  for (const auto& p : a.parts) {
    parts.push_back({{"id", p.id},
                     {"name", p.name},
                     {"source", p.source},
                     {"kind", p.kind},
                     {"triangles", p.triangles},
                     {"vertices", p.vertices},
                     {"box", box_to_json(p.box)},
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
    if (p.position_tolerance) parts.back()["position_tolerance"] = *p.position_tolerance;   // issue 26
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
  if (a.settings.position_tolerance > 0) settings["position_tolerance"] = a.settings.position_tolerance;   // issue 26
  json out = {{"format", "asmplan-assembly"},
          {"version", 1},
          {"name", a.name},
          {"units", a.units},
          {"up", to_json(a.up)},
          {"tolerance", tidy(a.tolerance)},
          {"box", box_to_json(a.box())},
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

namespace {

// parts[k] of assembly.json, at key path `w`.
Part part_from_json(const json& jp, std::size_t k, const std::string& file, const std::string& w) {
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
  if (jp.contains("position_tolerance")) {   // issue 26, docs/tolerances.md
    p.position_tolerance = need_number(jp, "position_tolerance", file, w);
    if (!(*p.position_tolerance >= 0 && *p.position_tolerance <= 1000))
      bad(file, w + ".position_tolerance", "must be in [0, 1000] mm, got " + std::to_string(*p.position_tolerance));
  }
  if (jp.contains("warnings")) p.warnings = string_list(jp["warnings"], file, w + ".warnings");
  return p;
}

// The manifest's annotations: fasteners, tools and required subassemblies.
void annotations_from_json(const json& j, const std::string& file, Assembly& a) {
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
}

// The rules and settings of the manifest.
void rules_and_settings_from_json(const json& j, const std::string& file, Assembly& a) {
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
    a.settings.position_tolerance = opt_number(s, "position_tolerance", 0.0, file, "$.settings");
    if (!(a.settings.position_tolerance >= 0 && a.settings.position_tolerance <= 1000))
      bad(file, "$.settings.position_tolerance", "must be in [0, 1000] mm, got " + std::to_string(a.settings.position_tolerance));
  }
}

Assembly assembly_from_json_(const json& j, const std::string& file) {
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
  for (std::size_t k = 0; k < parts.size(); ++k)
    a.parts.push_back(part_from_json(parts[k], k, file, "$.parts[" + std::to_string(k) + "]"));
  annotations_from_json(j, file, a);
  rules_and_settings_from_json(j, file, a);
  return a;
}

}  // namespace

Assembly assembly_from_json(const json& j, const std::string& file) {
  return guard_json(file, [&] { return assembly_from_json_(j, file); });
}

}  // namespace asmplan
