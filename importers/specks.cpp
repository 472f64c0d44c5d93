// Specks (issue 29): bodies of multi-body files too small for the planner to tell from a point, dropped
// at import with a warning (see specks.h). Not in the paper: a data-cleaning rule for real CAD exports.
#include "importers/specks.h"
#include "core/format.h"

#include <algorithm>
#include <set>

namespace asmplan {

namespace {

// Part names the manifest lists or its annotations refer to (such a part is never dropped as a speck).
std::set<std::string> annotated_names(const Manifest& man) {
  std::set<std::string> n = {man.rules.base_part};
  for (const auto& f : man.fasteners) n.insert(f.part), n.insert(f.fastens.begin(), f.fastens.end());
  for (const auto& t : man.tools) n.insert(t.targets.begin(), t.targets.end());
  for (const auto& r : man.subassemblies) n.insert(r.parts.begin(), r.parts.end());
  for (const auto& [x, y] : man.rules.precedence) n.insert(x), n.insert(y);
  for (const auto& p : man.parts) n.insert(p.name);   // a part the manifest lists by name
  return n;
}

}  // namespace

void drop_specks(const Manifest& man, double tol, Assembly& a, std::vector<Mesh>& part_meshes) {
  if (man.specks == "keep" || a.parts.size() < 2) return;
  const std::set<std::string> named = annotated_names(man);
  std::vector<std::pair<std::string, std::string>> dropped;   // (file, warning text)
  std::vector<Part> kept;
  std::vector<Mesh> meshes;
  for (std::size_t k = 0; k < a.parts.size(); ++k) {
    const Part& p = a.parts[k];
    Vec3 e = p.box.size();
    std::size_t hash = p.source.rfind('#');
    if (hash != std::string::npos && e.maxCoeff() < kSpeckTolerances * tol && !named.count(p.name) &&
        a.parts.size() - dropped.size() > 1) {
      dropped.push_back({p.source.substr(0, hash),
                         "dropped the speck \"" + p.name + "\" (" + p.source + ", " + fmt("%.3g", e.x()) + " x " +
                             fmt("%.3g", e.y()) + " x " + fmt("%.3g", e.z()) + " mm, under twice the contact tolerance " +
                             fmt("%.3g", tol) + " mm along every axis: modelling debris); \"settings\": {\"specks\": "
                             "\"keep\"} in product.json keeps it"});
      continue;
    }
    kept.push_back(p);
    kept.back().id = static_cast<int>(kept.size()) - 1;
    meshes.push_back(std::move(part_meshes[k]));
  }
  for (const auto& [file, w] : dropped) {
    const std::string prefix = file + "#";
    auto same_file = std::find_if(kept.begin(), kept.end(), [&](const Part& q) { return q.source.rfind(prefix, 0) == 0; });
    (same_file == kept.end() ? kept.front() : *same_file).warnings.push_back(w);
  }
  a.parts = std::move(kept);
  part_meshes = std::move(meshes);
}

}  // namespace asmplan
