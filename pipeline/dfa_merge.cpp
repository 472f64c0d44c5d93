// Question 2 of the DFA index (issue 25): a part merged with a neighbour, so that the planner can be asked
// whether the product is still assembled (paper, 2: assembly by disassembly of the merged product). The merge
// renames the part everywhere the work files name it and keeps every other part, contact and annotation.
#include "pipeline/dfa_questions.h"

#include <algorithm>
#include <map>
#include <set>

namespace asmplan {

namespace {

std::vector<std::string> renamed(const std::vector<std::string>& v, const std::string& from, const std::string& to) {
  std::vector<std::string> out;
  for (const auto& s : v) {
    const std::string& n = s == from ? to : s;
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  }
  return out;
}

void rename_annotations(Annotations& an, const std::string& from, const std::string& to) {
  std::vector<FastenerDecl> fs;
  for (auto f : an.fasteners) {
    if (f.part == from) continue;   // a fastener merged into a part is a feature of it
    f.fastens = renamed(f.fastens, from, to);
    fs.push_back(f);
  }
  an.fasteners = fs;
  for (auto& t : an.tools) t.targets = renamed(t.targets, from, to);
  for (auto& s : an.subassemblies) s.parts = renamed(s.parts, from, to);
  if (an.rules.base_part == from) an.rules.base_part = to;
  std::vector<std::pair<std::string, std::string>> pre;
  for (auto [x, y] : an.rules.precedence) {
    x = x == from ? to : x, y = y == from ? to : y;
    if (x != y) pre.push_back({x, y});
  }
  an.rules.precedence = pre;
}

// The contact pairs with part ids remapped by `id` (-1: merged into `into`), renamed, (a, b) ordered with the
// normals turned when swapped, pairs that coincide after the merge combined, the pair inside the merge dropped.
std::vector<ContactPair> merged_pairs(const ContactSet& c, const std::vector<int>& id, const Assembly& m) {
  std::map<std::pair<int, int>, ContactPair> out;
  for (const auto& pr : c.pairs) {
    int a = id[pr.a], b = id[pr.b];
    if (a == b) continue;
    bool swap = a > b;
    ContactPair& q = out[{std::min(a, b), std::max(a, b)}];
    q.a = std::min(a, b), q.b = std::max(a, b);
    q.a_name = m.parts[q.a].name, q.b_name = m.parts[q.b].name;
    for (auto p : pr.patches) {
      if (swap) p.normal = -p.normal;
      q.patches.push_back(p);
    }
  }
  std::vector<ContactPair> v;
  for (auto& [k, q] : out) v.push_back(q);
  return v;
}

std::vector<Interference> merged_interferences(const ContactSet& c, const std::vector<int>& id, const Assembly& m) {
  std::map<std::pair<int, int>, Interference> out;
  for (auto i : c.interferences) {
    int a = id[i.a], b = id[i.b];
    if (a == b) continue;
    i.a = std::min(a, b), i.b = std::max(a, b);
    i.a_name = m.parts[i.a].name, i.b_name = m.parts[i.b].name;
    auto [it, fresh] = out.insert({{i.a, i.b}, i});
    if (!fresh) it->second.depth = std::max(it->second.depth, i.depth);
  }
  std::vector<Interference> v;
  for (auto& [k, i] : out) v.push_back(i);
  return v;
}

}  // namespace

MergedProduct merge_parts(const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes,
                          const std::string& part, const std::string& into) {
  int from = a.find(part), to = a.find(into);
  if (from < 0 || to < 0 || from == to) throw std::logic_error("merge_parts: " + part + " into " + into);
  MergedProduct m;
  m.a = a;
  m.a.parts.clear();
  std::vector<int> id(a.parts.size(), -1);
  for (const auto& p : a.parts) {
    if (p.id == from) continue;
    id[p.id] = static_cast<int>(m.a.parts.size());
    Part q = p;
    q.id = id[p.id];
    m.a.parts.push_back(q);
    m.meshes.push_back(p.id < static_cast<int>(meshes.size()) ? meshes[p.id] : Mesh{});
  }
  id[from] = id[to];
  Part& t = m.a.parts[id[to]];
  Mesh& mt = m.meshes[id[to]];
  const Mesh& mf = meshes.at(from);
  auto base = static_cast<std::uint32_t>(mt.vertices.size());
  mt.vertices.insert(mt.vertices.end(), mf.vertices.begin(), mf.vertices.end());
  for (const auto& tri : mf.triangles) mt.triangles.push_back({tri[0] + base, tri[1] + base, tri[2] + base});
  t.triangles = mt.triangles.size(), t.vertices = mt.vertices.size();
  t.box.extend(a.parts[from].box);
  t.volume += a.parts[from].volume;
  rename_annotations(m.a, part, into);
  m.c = c;
  m.c.pairs = merged_pairs(c, id, m.a);
  m.c.interferences = merged_interferences(c, id, m.a);
  return m;
}

}  // namespace asmplan
