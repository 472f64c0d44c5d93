// A sample product of cellmesh parts and its writer: SAMPLES_DIR/<name>/product.json plus one binary STL
// per part (shared by asmplan-make-samples and asmplan-make-fastener-samples).
#pragma once
#include "samples/cellmesh.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace samples {

struct Product {
  std::string name;
  std::vector<cellmesh::Part> parts;
  nlohmann::json extra = nlohmann::json::object();  // annotations merged into product.json
};

// Replaces the product's STL files and writes its manifest (units mm, up +Z, one entry per part).
inline void write_product(const std::filesystem::path& root, const Product& p) {
  namespace fs = std::filesystem;
  using json = nlohmann::json;
  fs::path dir = root / p.name;
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".stl") fs::remove(e.path());
  json parts = json::array();
  for (const auto& part : p.parts) {
    auto tris = cellmesh::mesh(part);
    cellmesh::write_stl((dir / (part.name + ".stl")).string(), tris, part.name);
    parts.push_back({{"name", part.name}, {"file", part.name + ".stl"}});
    std::printf("  %-14s %6zu triangles\n", part.name.c_str(), tris.size());
  }
  json m = {{"name", p.name}, {"units", "mm"}, {"up", "+Z"}, {"parts", parts}};
  for (auto it = p.extra.begin(); it != p.extra.end(); ++it) m[it.key()] = it.value();
  std::ofstream(dir / "product.json") << m.dump(2) << "\n";
  std::printf("%s: %zu parts\n", p.name.c_str(), p.parts.size());
}

}  // namespace samples
