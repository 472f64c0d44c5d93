// report.json's `dfa` section (docs/report-json.md) from the DFA index of pipeline/dfa.h: the worksheet, the
// totals, the redesign target, what the minimum-part questions cost, the suggestions and the assumptions.
#include "pipeline/dfa.h"
#include "core/format.h"
#include "core/io.h"
#include "pipeline/metrics.h"

#include <cmath>

namespace asmplan {

namespace {

json motion_json(const DfaMotion& m) {
  if (m.kind.empty()) return nullptr;
  auto r3 = [](double v) { return std::round(v * 1000) / 1000 + 0.0; };
  json j = {{"kind", m.kind}, {"axis", direction_label(m.axis)}, {"range", r3(m.range)},
            {"unit", m.kind == "translation" ? "mm" : "deg"}};
  if (m.kind == "translation") {
    j["back"] = r3(m.back);
    j["stopped_by"] = m.stopped_by;
    if (m.back > 0) j["stopped_back"] = m.stopped_back;
  } else {
    j["point"] = fmt("%.3f", m.point.x()) + " " + fmt("%.3f", m.point.y()) + " " + fmt("%.3f", m.point.z());   // a string: five levels deep
    j["full_turn"] = m.range >= 360;
  }
  return j;
}

}  // namespace

json dfa_to_json(const DfaResult& d, const DfaTable& t) {
  auto q = [](const DfaAnswer& a) {
    json j = {{"answer", a.yes}, {"assumed", a.assumed}, {"why", a.why}};
    if (a.hint) j["hint"] = true;
    return j;
  };
  auto r3 = [](double v) { return std::round(v * 1000) / 1000 + 0.0; };
  json parts = json::array();
  for (const auto& p : d.parts) {
    json j = {{"name", p.name},
              {"fastener", p.fastener},
              {"base", p.base},
              {"step", p.step},
              {"direction", p.step ? json(direction_label(p.direction)) : json(nullptr)},
              {"alpha", static_cast<int>(p.alpha)},   // always whole degrees: 0, 60, 72, 90, 120, 180, 360
              {"beta", static_cast<int>(p.beta)},
              {"size", r3(p.size)},
              {"thickness", r3(p.thickness)},
              {"moves", q(p.moves)},
              {"material", q(p.material)},
              {"separate", q(p.separate)},
              {"motion", motion_json(p.motion)},
              {"combine_with", p.combine_with.empty() ? json(nullptr) : json(p.combine_with)},
              {"locked", p.locked},
              {"essential", p.essential},
              {"handling", {{"code", p.handling_code}, {"time", p.handling_time}, {"why", p.handling_why}}},
              {"insertion", {{"code", p.insertion_code}, {"time", p.insertion_time}, {"why", p.insertion_why}}},
              {"time", r3(p.handling_time + p.insertion_time)}};
    parts.push_back(j);
  }
  json ops = json::array();
  for (const auto& o : d.operations)
    ops.push_back({{"kind", o.kind}, {"step", o.step}, {"code", o.code}, {"time", o.time}, {"why", o.why}});
  json sug = json::array();
  for (const auto& s : d.suggestions) {
    json j = {{"kind", s.kind}, {"parts", s.parts}, {"saves", r3(s.saves)}, {"message", s.message}};
    if (s.step) j["step"] = s.step;
    sug.push_back(j);
  }
  return {{"method", "Boothroyd-Dewhurst manual assembly"},
          {"table", t.source},
          {"ideal_time", t.ideal_time},
          {"parts", parts},
          {"operations", ops},
          {"n_min", d.n_min},
          {"handling_time", r3(d.handling_time)},
          {"insertion_time", r3(d.insertion_time)},
          {"operation_time", r3(d.operation_time)},
          {"total_time", r3(d.total_time)},
          {"efficiency", std::round(d.efficiency * 1e6) / 1e6 + 0.0},
          {"combinable", d.combinable},
          {"efficiency_if_merged", std::round(d.efficiency_if_merged * 1e6) / 1e6 + 0.0},
          {"replans", d.replans},
          {"reordered_proofs", d.reorders},   // the seconds the questions took stay out: the report is deterministic
          {"unplaced", d.unplaced},
          {"suggestions", sug},
          {"assumptions", d.assumptions}};
}

}  // namespace asmplan
