// Question 2 of the DFA index (issue 25): a part merged with a neighbour, so that the planner can be asked
// whether the product is still assembled (paper, 2: assembly by disassembly of the merged product). The merge
// renames the part everywhere the work files name it and keeps every other part, contact and annotation; two
// closed solids become their union (CGAL corefinement), so that a cavity the merge closes is one closed shell
// the planner's sealed-cavity proof (geom/cavity.h) sees.
#include "pipeline/dfa_questions.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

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

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

// `m` as a CGAL surface mesh, when it is a closed, non-self-intersecting solid (else false).
bool solid_of(const Mesh& m, SurfaceMesh& s) {
  std::vector<SurfaceMesh::Vertex_index> v;
  for (const auto& p : m.vertices) v.push_back(s.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
  for (const auto& t : m.triangles)
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || s.add_face(v[t[0]], v[t[1]], v[t[2]]) == SurfaceMesh::null_face())
      return false;
  return CGAL::is_closed(s) && !PMP::does_self_intersect(s) && PMP::does_bound_a_volume(s);
}

// The union of two closed solids, or the two meshes side by side when either is not one (open CAD shells,
// self-intersecting tessellations) or the corefinement fails.
Mesh union_or_both(const Mesh& a, const Mesh& b) {
  Mesh both = a;
  auto base = static_cast<std::uint32_t>(both.vertices.size());
  both.vertices.insert(both.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const auto& t : b.triangles) both.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  if (a.triangles.size() + b.triangles.size() > 400000) return both;
  SurfaceMesh sa, sb, out;
  try {
    if (!solid_of(a, sa) || !solid_of(b, sb) || !PMP::corefine_and_compute_union(sa, sb, out)) return both;
  } catch (const std::exception&) {
    return both;
  }
  Mesh u;
  std::map<SurfaceMesh::Vertex_index, std::uint32_t> id;
  for (auto vi : out.vertices()) {
    const auto& p = out.point(vi);
    id[vi] = static_cast<std::uint32_t>(u.vertices.size());
    u.vertices.emplace_back(CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z()));
  }
  for (auto f : out.faces()) {
    std::vector<std::uint32_t> c;
    for (auto vi : CGAL::vertices_around_face(out.halfedge(f), out)) c.push_back(id[vi]);
    for (std::size_t k = 1; k + 1 < c.size(); ++k) u.triangles.push_back({c[0], c[k], c[k + 1]});
  }
  return u;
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
  mt = union_or_both(mt, meshes.at(from));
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
