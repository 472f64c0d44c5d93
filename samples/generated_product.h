// What the benchmark generators (generate_product, generate_curved, generate_pump) share: the product
// directory they write part by part, with its expected plan (samples/expected_plan.h), and main()'s command line.
#pragma once
#include "samples/cellmesh.h"
#include "samples/expected_plan.h"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace generated {

// OUTDIR (created): one binary STL per part as the generator adds them, then product.json.
struct ProductDir {
  std::filesystem::path dir;
  nlohmann::json parts = nlohmann::json::array();
  long triangles = 0;

  explicit ProductDir(const std::string& out) : dir(out) { std::filesystem::create_directories(dir); }

  void add(const std::string& name, const std::vector<cellmesh::Tri>& tris) {
    cellmesh::write_stl((dir / (name + ".stl")).string(), tris, name);
    parts.push_back({{"name", name}, {"file", name + ".stl"}});
    triangles += static_cast<long>(tris.size());
  }

  // product.json (units mm, the parts in the order added); given a path `expected`, the hand-derived plan
  // there: the order added is an assembly order, every part inserted along -Z.
  void finish(const std::string& name, const std::string& expected) const {
    nlohmann::json m = {{"name", name}, {"units", "mm"}, {"parts", parts}};
    std::ofstream(dir / "product.json") << m.dump(1) << "\n";
    if (expected.empty()) return;
    std::vector<std::string> order;
    for (const auto& jp : parts) order.push_back(jp["name"]);
    expected_plan::write(expected, order, {0, 0, -1});
  }
};

// --parts N (at least min_parts) and --triangles T, the sizes of generate_product and generate_curved.
inline void add_size_options(CLI::App& app, int& parts, int min_parts, long& triangles) {
  app.add_option("--parts", parts, "number of parts (at least " + std::to_string(min_parts) + ")")
      ->check(CLI::Range(min_parts, 1000000));
  app.add_option("--triangles", triangles, "approximate total number of triangles")->check(CLI::Range(1000L, 1000000000L));
}

// A generator's main(): the positional OUTDIR, the generator's own options (`options(app)`), then
// --expected FILE (help text `expected_help`); parse errors exit 64 (a help request 0); `run()` gives the
// exit code, an exception is reported as "TOOL: what" (exit 70).
template <class Options, class Run>
int generator_main(int argc, char** argv, CLI::App& app, const char* tool, std::string& out, std::string& expected,
                   const char* expected_help, Options options, Run run) {
  app.add_option("OUTDIR", out, "output product directory")->required();
  options(app);
  app.add_option("--expected", expected, expected_help);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 64;
  }
  try {
    return run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
    return 70;
  }
}

}  // namespace generated
