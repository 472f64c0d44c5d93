// What the sample generators share: a product of cellmesh parts (or of ready meshes) and its writer,
// SAMPLES_DIR/<name>/product.json plus one binary STL per part; boxes and stepped round parts; main().
#pragma once
#include "samples/cellmesh.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

namespace samples {

struct Product {
  std::string name;
  std::vector<cellmesh::Part> parts;
  nlohmann::json extra = nlohmann::json::object();  // annotations merged into product.json
};

// A part given as its triangles (meshers other than cellmesh's), and a product of such parts.
struct MeshPart {
  std::string name;
  std::vector<cellmesh::Tri> tris;
};
struct MeshProduct {
  std::string name;
  std::vector<MeshPart> parts;
  nlohmann::json extra = nlohmann::json::object();
};

namespace detail {

// The product's directory, created, without the STL files of an earlier run.
inline std::filesystem::path clear_product_dir(const std::filesystem::path& root, const std::string& name) {
  namespace fs = std::filesystem;
  fs::path dir = root / name;
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".stl") fs::remove(e.path());
  return dir;
}

// One part's STL file and its manifest entry.
inline void write_part(const std::filesystem::path& dir, nlohmann::json& parts, const std::string& name,
                       const std::vector<cellmesh::Tri>& tris) {
  cellmesh::write_stl((dir / (name + ".stl")).string(), tris, name);
  parts.push_back({{"name", name}, {"file", name + ".stl"}});
  std::printf("  %-14s %6zu triangles\n", name.c_str(), tris.size());
}

// The manifest (units mm, up +Z, one entry per part, then the annotations).
inline void write_manifest(const std::filesystem::path& dir, const std::string& name, const nlohmann::json& parts,
                           const nlohmann::json& extra) {
  nlohmann::json m = {{"name", name}, {"units", "mm"}, {"up", "+Z"}, {"parts", parts}};
  for (auto it = extra.begin(); it != extra.end(); ++it) m[it.key()] = it.value();
  std::ofstream(dir / "product.json") << m.dump(2) << "\n";
  std::printf("%s: %zu parts\n", name.c_str(), parts.size());
}

}  // namespace detail

// Replaces the product's STL files and writes its manifest.
inline void write_product(const std::filesystem::path& root, const Product& p) {
  std::filesystem::path dir = detail::clear_product_dir(root, p.name);
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& part : p.parts) detail::write_part(dir, parts, part.name, cellmesh::mesh(part));
  detail::write_manifest(dir, p.name, parts, p.extra);
}

inline void write_product(const std::filesystem::path& root, const MeshProduct& p) {
  std::filesystem::path dir = detail::clear_product_dir(root, p.name);
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& part : p.parts) detail::write_part(dir, parts, part.name, part.tris);
  detail::write_manifest(dir, p.name, parts, p.extra);
}

// A solid box [x0,x1] x [y0,y1] x [z0,z1].
inline cellmesh::Part box(const std::string& name, double x0, double x1, double y0, double y1, double z0, double z1) {
  cellmesh::Part p;
  p.name = name;
  p.init({x0, x1}, {y0, y1}, {z0, z1});
  p.fill(p.full());
  return p;
}

// A stepped round (polygonal) part on the axis (cx, cy), one cell of half-width `half_cell` around it:
// `steps` are (z_top, polygon) from the bottom z0 up, in any order of sizes (a polygon used twice is one
// ring).
inline cellmesh::Part stepped(const std::string& name, double cx, double cy, double z0,
                              const std::vector<std::pair<double, cellmesh::Polygon>>& steps, double half_cell) {
  using cellmesh::Polygon;
  // Rings sorted by radius; each step is solid in the regions inside its polygon.
  std::vector<Polygon> rings;
  for (const auto& s : steps) {
    bool have = false;
    for (const auto& r : rings) have = have || (r.n == s.second.n && r.r == s.second.r && r.phase == s.second.phase);
    if (!have) rings.push_back(s.second);
  }
  std::sort(rings.begin(), rings.end(), [](const Polygon& a, const Polygon& b) { return a.r < b.r; });
  std::vector<double> zs = {z0};
  for (const auto& s : steps) zs.push_back(s.first);
  cellmesh::Part p;
  p.name = name;
  p.init({cx - half_cell, cx + half_cell}, {cy - half_cell, cy + half_cell}, zs, rings);
  for (std::size_t k = 0; k < steps.size(); ++k) {
    std::size_t b = 0;
    while (!(rings[b].n == steps[k].second.n && rings[b].r == steps[k].second.r)) ++b;
    p.at(0, 0, int(k)) = (1u << (b + 1)) - 1;  // regions 0..b
  }
  return p;
}

// The main() of a sample generator: one argument, SAMPLES_DIR, where every product of `make()` is written.
// With none, or --help/-h, the usage ("Writes " `what` "SAMPLES_DIR/<name>/product.json ...") goes to
// stderr (exit 64, or 0 for a help request); an exception is reported as "TOOL: what" (exit 70).
template <class Make>
int sample_main(int argc, char** argv, const char* tool, const char* what, Make make) {
  if (argc != 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::fprintf(stderr, "usage: %s SAMPLES_DIR\nWrites %sSAMPLES_DIR/<name>/product.json plus one binary STL per part.\n",
                 tool, what);
    return argc == 2 ? 0 : 64;
  }
  try {
    std::filesystem::path root(argv[1]);
    for (const auto& p : make()) write_product(root, p);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
    return 70;
  }
  return 0;
}

}  // namespace samples
