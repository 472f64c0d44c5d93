// Question 3 of the DFA index (issue 25; Boothroyd-Dewhurst, ch. 3): is the part of another material than the
// parts assembled before it? From assembly.json's `material` (the manifest's, or the STEP file's where the
// importer gives one), else from the parts' colours (a hint, marked as such), else assumed.
#include "pipeline/dfa.h"
#include "core/format.h"
#include "core/io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

namespace asmplan {

namespace {

std::string join(const std::set<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// One answer from a property of the part and of the parts before it (`what`: "material", "colour").
DfaAnswer compare(const std::string& mine, const std::vector<std::string>& before, const std::string& what) {
  std::set<std::string> known;
  bool unknown = false;
  for (const auto& b : before) {
    if (b.empty()) unknown = true;
    else known.insert(b);
  }
  if (known.empty()) return {false, true, what + " " + mine + ", the parts before it unknown: assumed the same"};
  bool differs = !known.count(mine);
  return {differs, unknown, what + " " + mine + (differs ? " differs from " + join(known) : " is also the " + what + " of a part before it") +
                                (unknown ? " (some parts before it have no " + what + ": assumed alike)" : "")};
}

}  // namespace

DfaAnswer material_answer(const Part& part, const std::vector<const Part*>& before,
                          const std::map<std::string, std::string>& colors) {
  if (before.empty()) return {false, false, "no part is assembled before it"};
  if (!part.material.empty()) {
    std::vector<std::string> m;
    for (const Part* b : before) m.push_back(b ? b->material : "");
    return compare(part.material, m, "material");
  }
  auto mine = colors.find(part.name);
  if (mine != colors.end()) {
    std::vector<std::string> c;
    for (const Part* b : before) {
      auto it = b ? colors.find(b->name) : colors.end();
      c.push_back(it == colors.end() ? "" : it->second);
    }
    DfaAnswer a = compare(mine->second, c, "colour");
    a.assumed = true, a.hint = true;
    a.why = "material unknown; a hint from the colours (assumed: a colour is not a material): " + a.why;
    return a;
  }
  return {false, true, "material unknown: assumed the same as the parts before it (assembly.json `material`, from the "
                       "manifest or the STEP file)"};
}

// A colour as "#rrggbb": a string is kept as written (lower case), an array of three numbers is read as 0-1
// when none is above 1, else 0-255; anything else is no colour ("").
std::string dfa_color(const json& c) {
  if (c.is_string()) {
    std::string s = c.get<std::string>();
    for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    return s;
  }
  if (!c.is_array() || c.size() < 3) return "";
  double v[3], top = 0;
  for (int k = 0; k < 3; ++k) {
    if (!c[k].is_number()) return "";
    v[k] = c[k].get<double>(), top = std::max(top, v[k]);
  }
  std::string s = "#";
  const char* hex = "0123456789abcdef";
  for (double x : v) {
    auto b = static_cast<int>(std::lround(std::clamp(top <= 1 ? 255 * x : x, 0.0, 255.0)));
    s += hex[b / 16], s += hex[b % 16];
  }
  return s;
}

std::map<std::string, std::string> dfa_colors(const json& assembly) {
  std::map<std::string, std::string> out;
  if (!assembly.is_object() || !assembly.contains("parts") || !assembly["parts"].is_array()) return out;
  for (const auto& p : assembly["parts"]) {
    if (!p.is_object() || !p.contains("name") || !p["name"].is_string()) continue;
    for (const char* k : {"color", "colour"})
      if (p.contains(k)) {
        std::string c = dfa_color(p[k]);
        if (!c.empty()) out[p["name"].get<std::string>()] = c;
        break;
      }
  }
  return out;
}

}  // namespace asmplan
