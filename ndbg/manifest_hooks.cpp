// Hooks from the manifest's rules (paper, 8.4): required subassemblies bind their parts while S strictly
// contains them, allowed insertion directions filter candidates, precedence and the base part become arcs
// in the search, declared fasteners are added right after their fastened parts meet.
#include "ndbg/manifest_hooks.h"
#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace asmplan::ndbg {

Hooks hooks_from_manifest(const Assembly& a, const ContactSet& c, std::vector<FastenerUse>* fasteners_out) {
  Hooks h;
  auto id = [&](const std::string& name, const std::string& rule) {
    int k = a.find(name);
    if (k < 0) throw InputError("assembly.json: " + rule + ": unknown part \"" + name + "\"");
    return k;
  };
  if (!a.rules.base_part.empty()) h.base_part = id(a.rules.base_part, "rules.base_part");
  for (const auto& [x, y] : a.rules.precedence)
    h.precedence.push_back({id(x, "rules.precedence " + x + " before " + y), id(y, "rules.precedence " + x + " before " + y)});
  // A precedence cycle makes every plan impossible by contradiction: bad input, named.
  {
    int n = static_cast<int>(a.parts.size());
    std::vector<std::vector<int>> g(n);
    for (auto [x, y] : h.precedence) g[x].push_back(y);
    std::vector<int> state(n, 0), stack;
    for (int s = 0; s < n; ++s) {
      if (state[s]) continue;
      std::vector<std::pair<int, std::size_t>> call = {{s, 0}};
      state[s] = 1;
      stack = {s};
      while (!call.empty()) {
        auto& [v, k] = call.back();
        if (k < g[v].size()) {
          int w = g[v][k++];
          if (state[w] == 1) {
            std::string cyc;
            auto it = std::find(stack.begin(), stack.end(), w);
            for (; it != stack.end(); ++it) cyc += a.parts[*it].name + " before ";
            throw InputError("assembly.json: rules.precedence is contradictory: " + cyc + a.parts[w].name);
          }
          if (state[w] == 0) {
            state[w] = 1;
            stack.push_back(w);
            call.push_back({w, 0});
          }
        } else {
          state[v] = 2;
          stack.pop_back();
          call.pop_back();
        }
      }
    }
  }
  h.linear_only = a.rules.linear_only;
  if (!a.rules.allowed_directions.empty()) {
    std::vector<Vec3> dirs;
    for (const auto& d : a.rules.allowed_directions)
      if (d.norm() > 1e-12) dirs.push_back(d.normalized());
    h.allowed_insertion = [dirs](const Vec3& d) {
      for (const auto& e : dirs)
        if (e.dot(d.normalized()) > std::cos(1e-3)) return true;
      return false;
    };
  }
  std::vector<std::pair<std::string, PartSet>> required;
  for (const auto& r : a.subassemblies) {
    PartSet s;
    for (const auto& p : r.parts) s.push_back(id(p, "subassemblies." + r.name));
    std::sort(s.begin(), s.end());
    s.erase(std::unique(s.begin(), s.end()), s.end());
    required.push_back({r.name, s});
    h.required.push_back({r.name, s});
  }
  if (!required.empty())
    h.bindings = [required](const PartSet& S) {
      std::vector<Binding> out;
      for (const auto& [name, parts] : required)
        if (parts.size() < S.size() && std::includes(S.begin(), S.end(), parts.begin(), parts.end()))
          out.push_back({parts, "required subassembly \"" + name + "\" is assembled on its own first"});
      return out;
    };
  for (const auto& f : a.fasteners) {
    FastenerSpec spec;
    spec.part = id(f.part, "fasteners." + f.part);
    for (const auto& p : f.fastens) spec.fastens.push_back(id(p, "fasteners." + f.part + ".fastens"));
    if (spec.fastens.empty())   // the parts it touches
      for (const auto& pr : c.pairs) {
        if (pr.patches.empty()) continue;
        if (pr.a == spec.part) spec.fastens.push_back(pr.b);
        if (pr.b == spec.part) spec.fastens.push_back(pr.a);
      }
    std::sort(spec.fastens.begin(), spec.fastens.end());
    spec.fastens.erase(std::unique(spec.fastens.begin(), spec.fastens.end()), spec.fastens.end());
    if (spec.fastens.empty())
      throw InputError("assembly.json: fasteners." + f.part + ": fastens nothing (declares no parts and touches none)");
    h.fasteners.push_back(spec);
    if (fasteners_out) {
      FastenerUse u;
      u.name = f.part;
      for (int k : spec.fastens) u.fastens.push_back(a.parts[k].name);
      u.found_by = "manifest";
      u.tool = f.tool;
      fasteners_out->push_back(u);
    }
  }
  for (const auto& t : a.tools) {
    ToolUse u;
    u.tool = t.tool;
    for (const auto& p : t.targets) u.targets.push_back(id(p, "tools." + t.tool));
    std::sort(u.targets.begin(), u.targets.end());
    h.tool_uses.push_back(u);
  }
  return h;
}

}  // namespace asmplan::ndbg
