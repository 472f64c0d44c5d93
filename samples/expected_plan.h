// The hand-derived answer of a generated product as a plan.json (docs/plan-json.md) that
// `asmplan verify` can replay: every part inserted alone, in the given order, into all the parts before
// it, along `insert` (unit). bench/run-curved replays it against the imported meshes, which checks the
// derivation with no planner code: the expected plan must replay with no violation.
#pragma once
#include <nlohmann/json.hpp>

#include <array>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace expected_plan {

inline void write(const std::string& path, const std::vector<std::string>& order, std::array<double, 3> insert) {
  nlohmann::json steps = nlohmann::json::array();
  std::vector<std::string> base = {order.at(0)};
  for (std::size_t k = 1; k < order.size(); ++k) {
    steps.push_back({{"index", k}, {"moving", {order[k]}}, {"base", base}, {"insert_direction", insert},
                     {"motion", "translation"}, {"tools", nlohmann::json::array()}});
    base.push_back(order[k]);
  }
  nlohmann::json p = {{"format", "asmplan-plan"}, {"version", 1}, {"status", "complete"}, {"strategy", "linear"},
                      {"steps", steps}, {"locked", nlohmann::json::array()}, {"warnings", nlohmann::json::array()}};
  std::ofstream f(path);
  f << p.dump() << "\n";
  if (!f) throw std::runtime_error("cannot write " + path);
}

}  // namespace expected_plan
