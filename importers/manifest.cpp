// Reading product.json: the embedded schema (docs/product.schema.json) checks shapes and types first,
// then the semantic checks the schema cannot express (rigid transforms, unit direction vectors).
#include "importers/manifest.h"
#include "importers/schema.h"
#include "core/error.h"
#include "core/io.h"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace asmplan {

using json = nlohmann::json;

const json& manifest_schema() {
  static const json s = json::parse(
#include "importers/product_schema.inc"
  );
  return s;
}

namespace {

[[noreturn]] void bad(const std::string& file, const std::string& where, const std::string& what) {
  throw InputError(file + ": " + where + ": " + what);
}

std::vector<std::string> strings(const json& j) {
  std::vector<std::string> out;
  for (const auto& x : j) out.push_back(x.get<std::string>());
  return out;
}

Rigid read_transform(const json& t, const std::string& file, const std::string& where, const std::string& part) {
  const std::string who = "part \"" + part + "\": ";
  Mat3 R;
  Vec3 tr;
  if (t.is_array()) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R(r, c) = t[r][c].get<double>();
      tr[r] = t[r][3].get<double>();
    }
    const double expect[4] = {0, 0, 0, 1};
    for (int c = 0; c < 4; ++c)
      if (std::fabs(t[3][c].get<double>() - expect[c]) > 1e-9)
        bad(file, where + "[3]", who + "the last row of a rigid transform must be [0, 0, 0, 1], got " + t[3].dump());
  } else {
    if (!t.contains("rotation") && !t.contains("translation"))
      bad(file, where, who + "expected \"rotation\" and/or \"translation\"");
    R.setIdentity();
    tr.setZero();
    if (t.contains("rotation"))
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) R(r, c) = t["rotation"][r][c].get<double>();
    if (t.contains("translation"))
      for (int r = 0; r < 3; ++r) tr[r] = t["translation"][r].get<double>();
  }
  double orth = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  double det = R.determinant();
  if (orth > 1e-6 || std::fabs(det - 1) > 1e-6) {
    std::string why = std::fabs(det + 1) < 1e-6 ? "it is a reflection (determinant -1)"
                                                 : "R^T R differs from I by " + fmt("%.9g", orth) + ", determinant " + fmt("%.9g", det);
    bad(file, where, who + "transform is not rigid: " + why);
  }
  Rigid x = Rigid::Identity();
  x.linear() = R;
  x.translation() = tr;
  return x;
}

}  // namespace

Manifest parse_manifest(const json& j, const std::string& file) {
  validate_json_schema(manifest_schema(), j, file);
  Manifest m;
  m.present = true;
  m.name = j.value("name", "");
  m.units = j.value("units", "");
  if (j.contains("up")) {
    std::string u = j["up"].get<std::string>();
    int axis = u[1] - 'X';
    m.up = Vec3::Zero();
    m.up[axis] = u[0] == '-' ? -1 : 1;
  }
  if (j.contains("density"))
    for (auto it = j["density"].begin(); it != j["density"].end(); ++it) m.densities[it.key()] = it.value().get<double>();
  m.friction = j.value("friction", 0.3);
  if (j.contains("parts")) {
    m.has_parts = true;
    for (std::size_t k = 0; k < j["parts"].size(); ++k) {
      const json& p = j["parts"][k];
      ManifestPart mp;
      mp.where = "$.parts[" + std::to_string(k) + "]";
      mp.name = p["name"].get<std::string>();
      mp.file = p["file"].get<std::string>();
      mp.node = p.value("node", "");
      mp.kind = p.value("kind", "");
      if (p.contains("moves")) mp.moves = p["moves"].get<bool>();
      mp.material = p.value("material", "");
      if (p.contains("service")) mp.service = p["service"].get<bool>();
      mp.density = p.value("density", 0.0);
      if (p.contains("position_tolerance")) mp.position_tolerance = p["position_tolerance"].get<double>();
      if (p.contains("transform"))
        mp.transform = read_transform(p["transform"], file, mp.where + ".transform", mp.name);
      m.parts.push_back(std::move(mp));
    }
  }
  if (j.contains("fasteners"))
    for (const auto& f : j["fasteners"]) {
      FastenerDecl d;
      d.part = f["part"].get<std::string>();
      if (f.contains("fastens")) d.fastens = strings(f["fastens"]);
      d.tool = f.value("tool", "");
      d.head = f.value("head", "");
      d.size = f.value("size", 0.0);
      m.fasteners.push_back(d);
    }
  if (j.contains("tools"))
    for (const auto& t : j["tools"]) m.tools.push_back({t["tool"].get<std::string>(), strings(t["targets"])});
  if (j.contains("subassemblies"))
    for (const auto& s : j["subassemblies"]) m.subassemblies.push_back({s["name"].get<std::string>(), strings(s["parts"])});
  if (j.contains("rules")) {
    const json& r = j["rules"];
    m.rules.base_part = r.value("base_part", "");
    m.rules.linear_only = r.value("linear_only", false);
    if (r.contains("allowed_directions"))
      for (std::size_t k = 0; k < r["allowed_directions"].size(); ++k) {
        const json& d = r["allowed_directions"][k];
        Vec3 v(d[0].get<double>(), d[1].get<double>(), d[2].get<double>());
        if (!(v.norm() > 1e-12))
          bad(file, "$.rules.allowed_directions[" + std::to_string(k) + "]", "a direction must not be the zero vector");
        m.rules.allowed_directions.push_back(v.normalized());
      }
    if (r.contains("precedence"))
      for (const auto& p : r["precedence"])
        m.rules.precedence.emplace_back(p["before"].get<std::string>(), p["after"].get<std::string>());
  }
  if (j.contains("settings")) {
    const json& s = j["settings"];
    if (s.contains("contact_tolerance")) m.settings.contact_tolerance = s["contact_tolerance"].get<double>();
    m.settings.tessellation_tolerance = s.value("tessellation_tolerance", 0.0);
    m.settings.angle_tolerance_deg = s.value("angle_tolerance_deg", 5.0);
    m.settings.interference = s.value("interference", std::string("join"));
    m.settings.position_tolerance = s.value("position_tolerance", 0.0);   // issue 26 (the schema bounds it)
    if (s.contains("max_triangles")) m.max_triangles = static_cast<std::size_t>(s["max_triangles"].get<double>());
    m.damaged_step = s.value("damaged_step", std::string("error"));
    m.specks = s.value("specks", std::string("drop"));
  }
  return m;
}

namespace {

std::size_t common_prefix(const std::string& a, const std::string& b) {
  std::size_t k = 0;
  while (k < a.size() && k < b.size() &&
         std::tolower(static_cast<unsigned char>(a[k])) == std::tolower(static_cast<unsigned char>(b[k])))
    ++k;
  return k;
}

// What to say about an unknown tool `name`: the known tools most like it (the longest common prefix,
// letter case ignored, at least 3 characters), else the first tool of every family; and the library.
std::string known_tools_hint(const std::string& name, const ToolNames& tools) {
  std::vector<std::pair<std::size_t, std::size_t>> like;   // (common prefix, index): longest first, then library order
  for (std::size_t i = 0; i < tools.names.size(); ++i) {
    std::size_t p = common_prefix(name, tools.names[i]);
    if (p >= 3) like.emplace_back(p, i);
  }
  std::stable_sort(like.begin(), like.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
  std::string list;
  for (std::size_t k = 0; k < like.size() && k < 4; ++k) list += (k ? ", " : "") + tools.names[like[k].second];
  std::string families;
  auto family = [&](std::size_t i) { return i < tools.family.size() ? tools.family[i] : std::string(); };
  for (std::size_t i = 0; i < tools.names.size(); ++i)
    if (i == 0 || family(i) != family(i - 1)) {
      families += (families.empty() ? "" : ", ") + family(i);
      if (like.empty()) list += (list.empty() ? "" : ", ") + tools.names[i];
    }
  return (like.empty() ? "the first tool of each family: " : "known tools like it: ") + list + "; the " +
         tools.source + " has " + std::to_string(tools.names.size()) + " tools in the families " + families +
         ": see docs/tool-library.md";
}

}  // namespace

void check_tool_names(const Manifest& m, const ToolNames& tools, const std::string& file) {
  if (!tools.known) return;
  auto check = [&](const std::string& name, const std::string& where) {
    if (!name.empty() && !tools.known(name))
      bad(file, where, "unknown tool \"" + name + "\" (" + known_tools_hint(name, tools) + ")");
  };
  for (std::size_t k = 0; k < m.fasteners.size(); ++k) check(m.fasteners[k].tool, "$.fasteners[" + std::to_string(k) + "].tool");
  for (std::size_t k = 0; k < m.tools.size(); ++k) check(m.tools[k].tool, "$.tools[" + std::to_string(k) + "].tool");
}

double part_density(const Manifest& m, const ManifestPart& mp, const std::string& /*file*/) {
  if (mp.density > 0) return mp.density;
  auto it = mp.material.empty() ? m.densities.end() : m.densities.find(mp.material);
  if (it != m.densities.end()) return it->second;   // a material without a density (DFA only): the default
  auto d = m.densities.find("default");
  return d == m.densities.end() ? 1.0 : d->second;
}

}  // namespace asmplan
