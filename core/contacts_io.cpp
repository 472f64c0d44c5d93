// contacts.json (see contacts_io.h): the ContactSet as JSON and back; the reader checks every value, names
// the file and key path of a bad one, and refuses part names that assembly.json does not have.
#include "core/contacts_io.h"
#include "core/format.h"

#include <algorithm>
#include <utility>

namespace asmplan {

using namespace core::detail;

json interference_to_json(const Interference& i) {
  return {{"a", i.a_name}, {"b", i.b_name}, {"depth", tidy(i.depth)}, {"at", to_json(i.at)}};
}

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
    inter.push_back(interference_to_json(i));
    if (i.coincident) inter.back()["coincident"] = true;
    if (i.is_sealed()) inter.back()["sealed"] = i.sealed == i.a ? i.a_name : i.b_name;
    if (i.inserted >= 0) {
      inter.back()["inserted"] = i.inserted == i.a ? i.a_name : i.b_name;
      inter.back()["direction"] = to_json(i.direction);
    }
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

namespace {

// An interference's insertion (written since the insertions of issue 22; older files have none): the inserted
// part, one of the pair, and its insertion direction, a vector of positive length (normalised here).
void insertion_from_json(const json& ji, const std::string& file, const std::string& w, Interference& i) {
  std::string name = need_string(ji, "inserted", file, w);
  if (name != i.a_name && name != i.b_name)
    bad(file, w + ".inserted", "\"" + name + "\" is neither part of the pair (\"" + i.a_name + "\", \"" + i.b_name + "\")");
  i.inserted = name == i.a_name ? i.a : i.b;
  Vec3 d = vec3_from_json(need(ji, "direction", file, w), file + ": " + w + ".direction");
  if (!(d.norm() > 1e-9) || !d.allFinite()) bad(file, w + ".direction", "must be a direction of positive length");
  i.direction = d.normalized();
}

ContactSet contacts_from_json_(const json& j, const std::string& file, const Assembly& a) {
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
      if (ji.contains("sealed")) {
        std::string s = need_string(ji, "sealed", file, w);
        if (s != i.a_name && s != i.b_name) throw InputError(file + ": " + w + ".sealed: \"" + s + "\" is neither a nor b");
        i.sealed = s == i.a_name ? i.a : i.b;
      }
      if (ji.contains("inserted")) insertion_from_json(ji, file, w, i);
      c.interferences.push_back(i);
    }
  return c;
}

}  // namespace

ContactSet contacts_from_json(const json& j, const std::string& file, const Assembly& a) {
  return guard_json(file, [&] { return contacts_from_json_(j, file, a); });
}

}  // namespace asmplan
