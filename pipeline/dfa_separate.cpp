// Question 2 of the DFA index by the planner (issue 25; paper, 2 and 5-8): must the part be separate for the
// assembly or disassembly of the others? Merged with a neighbour, is the product still assembled? A complete
// plan proves it combinable; an infeasible one, with the group the planner finds locked, proves it separate.
#include "pipeline/dfa_questions.h"
#include "core/format.h"
#include "geom/mesh_props.h"
#include "geom/sweep.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>

namespace asmplan {

namespace {

using Clock = std::chrono::steady_clock;

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? sep : "") + v[k];
  return s;
}

// The neighbours part `name` could be one piece with: parts it touches or overlaps that are neither fasteners
// nor moving (a merge would give them its fixity), those assembled before it first, then by contact area; for
// a fastener the one assembled last first (the part its head holds down: a built-in feature of that part).
std::vector<std::string> merge_partners(const DfaResult& r, const ContactSet& c, std::size_t row) {
  const std::string& name = r.parts[row].name;
  std::map<std::string, double> area;
  for (const auto& pr : c.pairs)
    if (pr.a_name == name || pr.b_name == name)
      for (const auto& q : pr.patches) area[pr.a_name == name ? pr.b_name : pr.a_name] += q.area;
  for (const auto& i : c.interferences)
    if (i.a_name == name || i.b_name == name) area[i.a_name == name ? i.b_name : i.a_name] += 0;
  std::vector<std::pair<std::tuple<bool, double, std::size_t>, std::string>> keyed;
  for (std::size_t k = 0; k < r.parts.size(); ++k) {
    const DfaPart& d = r.parts[k];
    if (k == row || !area.count(d.name) || d.fastener || d.moves.yes) continue;
    double key = r.parts[row].fastener && k < row ? -static_cast<double>(k) : -area[d.name];
    keyed.push_back({{k > row, key, k}, d.name});
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<std::string> out;
  for (const auto& [key, n] : keyed) out.push_back(n);
  return out;
}

std::string locked_text(const Plan& q) {
  std::vector<std::string> l;
  for (const auto& g : q.locked) l.push_back(join(g.parts) + (g.reason.empty() ? "" : " (" + g.reason + ")"));
  return l.empty() ? "no group named" : join(l, "; ");
}

// One merge: the answer it proves ("combinable", "separate") or "" when it proves nothing; `why` says.
std::string try_merge(DfaPart& dp, const std::string& m, const Assembly& a, const ContactSet& c,
                      const std::vector<Mesh>& meshes, const DfaOptions& o, std::string& why) {
  Plan q;
  try {
    MergedProduct mp = merge_parts(a, c, meshes, dp.name, m);
    q = o.replan(mp.a, mp.c, mp.meshes);
  } catch (const std::exception& e) {
    why = "merged with " + m + ", the planner could not run (" + e.what() + ")";
    return "";
  }
  if (q.status == "complete") {
    why = "merged into " + m + ", the planner still assembles the product (" + std::to_string(q.steps.size()) +
          " steps): it could be one piece with " + m;
    return "combinable";
  }
  if (q.status == "infeasible") {
    why = "merged into " + m + ", the planner finds no plan: " + locked_text(q);
    for (const auto& g : q.locked)
      for (const auto& n : g.parts)
        if (std::find(dp.locked.begin(), dp.locked.end(), n) == dp.locked.end()) dp.locked.push_back(n);
    return "separate";
  }
  bool cap = std::any_of(q.limits.begin(), q.limits.end(), [](const SearchLimit& l) { return l.search == "time limit"; });
  std::vector<std::string> lim;
  for (const auto& l : q.limits) lim.push_back(l.search);
  why = "merged into " + m + ", the planner stopped at " +
        (cap ? std::string("its wall-clock safety cap (assumed: budget)") : "its counted budgets (" + join(lim) + ")") +
        ", the plan " + q.status;
  return "";
}

}  // namespace

namespace {

// The rows to ask about (others first, fasteners last); the rows that count already are marked not asked.
std::vector<std::size_t> rows_to_ask(DfaResult& r, const Assembly& a) {
  std::vector<std::size_t> rows;
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t k = 1; k < r.parts.size(); ++k) {
      const DfaPart& d = r.parts[k];
      int id = a.find(d.name);
      bool service = id >= 0 && a.parts[id].service && *a.parts[id].service;
      if (pass == 0 && (d.moves.yes || d.material.yes) && !service)
        r.parts[k].separate = {false, true, std::string("not asked: it counts already (") +
                                                (d.moves.yes ? "it moves" : "another material") + ")"};
      else if (d.fastener == (pass == 1) && !d.moves.yes && !d.material.yes && !service) rows.push_back(k);
    }
  return rows;
}

// The planner runs for one row the reordered plan did not prove; when they prove nothing, the contact rule's
// answer (DfaPart::separate on entry, assumed) stands, said so.
void replan_row(DfaResult& r, std::size_t k, const std::vector<std::string>& partners, const std::string& not_reordered,
                const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes, const DfaOptions& o,
                Clock::time_point deadline) {
  DfaPart& dp = r.parts[k];
  const DfaAnswer contact = dp.separate;
  std::vector<std::string> proofs;
  std::string found;
  std::size_t tried = 0;
  for (const auto& m : partners) {
    if (static_cast<int>(tried) >= o.max_neighbours || r.replans >= o.max_replans || Clock::now() > deadline ||
        (o.stop && o.stop()))
      break;
    std::string why, ans = try_merge(dp, m, a, c, meshes, o, why);
    ++tried, ++r.replans;
    proofs.push_back((proofs.empty() ? not_reordered : "") + why);
    if (ans == "combinable") {
      dp.separate = {false, false, why}, dp.combine_with = m, dp.locked.clear();
      return;
    }
    if (ans.empty()) found = "unproven";
  }
  bool all = tried == partners.size() && found.empty();
  std::string rest = tried < partners.size() ? "; not tried: " + join({partners.begin() + tried, partners.end()}) : "";
  std::string fallback = "so the contact rule answers (" + std::string(contact.yes ? "yes" : "no") + ", assumed): " + contact.why;
  std::string spent = r.replans >= o.max_replans ? "the merges ran out of their budget (" + std::to_string(o.max_replans) +
                                                       " planner runs per product), "
                                                 : "the merges ran out of their wall-clock safety cap (assumed: budget), ";
  if (tried == 0) dp.separate = {contact.yes, true, not_reordered + spent + fallback};
  else if (found.empty()) dp.separate = {true, !all, join(proofs, "; ") + rest};
  else dp.separate = {contact.yes, true, join(proofs, "; ") + rest + ": nothing proven, " + fallback};
  if (dp.separate.yes) dp.combine_with.clear();   // separate: no part to be one piece with (null in report.json)
}

// The class of a row for question 2 (defect 10 of issue 25): congruent parts (triangles, vertices, volume and
// principal moments, rounded) in congruent situations (the same insertion direction, the same neighbours with
// the same number and area of contact patches). A class is asked once; its other rows take that answer.
std::string congruence_key(const DfaPart& d, const ContactSet& c, const Mesh& mesh) {
  MassProperties mp = mass_properties(mesh);
  char b[256];
  std::snprintf(b, sizeof b, "%zu/%zu/%.4g/%.4g/%.4g/%.4g|%.3f,%.3f,%.3f|%d", mesh.triangles.size(), mesh.vertices.size(),
                std::abs(mp.volume), mp.moments.x(), mp.moments.y(), mp.moments.z(), d.direction.x(), d.direction.y(),
                d.direction.z(), d.fastener ? 1 : 0);
  std::vector<std::string> around;
  for (const auto& pr : c.pairs)
    if (pr.a_name == d.name || pr.b_name == d.name) {
      double area = 0;
      for (const auto& q : pr.patches) area += q.area;
      char e[64];
      std::snprintf(e, sizeof e, ":%zu:%.3g", pr.patches.size(), area);
      around.push_back((pr.a_name == d.name ? pr.b_name : pr.a_name) + e);
    }
  for (const auto& i : c.interferences)
    if (i.a_name == d.name || i.b_name == d.name) around.push_back((i.a_name == d.name ? i.b_name : i.a_name) + ":overlap");
  std::sort(around.begin(), around.end());
  return std::string(b) + "|" + join(around, ";");
}

// The answer of row `from` given to row `to` (a congruent part in a congruent situation), said so.
void copy_answer(DfaResult& r, std::size_t from, std::size_t to) {
  const DfaPart& f = r.parts[from];
  DfaPart& t = r.parts[to];
  t.separate = f.separate;
  t.separate.why = "as for " + f.name + " (a congruent part in congruent contacts): " + f.separate.why;
  t.combine_with = f.combine_with, t.locked = f.locked;
}

}  // namespace

void separate_by_planner(DfaResult& r, const Assembly& a, const ContactSet& c, const std::vector<Mesh>& meshes,
                         const Plan& p, const DfaOptions& o) {
  if (!o.replan) return;
  auto t0 = Clock::now();
  auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.separate_budget));
  std::vector<std::size_t> rows = rows_to_ask(r, a);
  if (p.status != "complete") {   // the contact rule's answers stay, assumed
    for (std::size_t k : rows) {
      r.parts[k].separate.assumed = true;
      r.parts[k].separate.why += "; the plan is " + p.status + ", so no merge was planned";
    }
    return;
  }
  // First the cheap proof for every row (the plan reordered, no planner run), then the planner for the rest.
  SweepIndex sw(meshes, a.tolerance > 0 ? a.tolerance : 1e-3);
  sw.set_deadline(deadline);
  std::vector<std::pair<std::size_t, std::string>> open;   // rows left, with why the reordered plan failed
  std::map<std::size_t, std::vector<std::string>> partners;
  std::map<std::string, std::size_t> asked;               // congruence class -> the row that answers it
  std::vector<std::pair<std::size_t, std::size_t>> same;   // (row, the row whose answer it takes)
  for (std::size_t k : rows) {
    if (o.stop && o.stop()) return;   // interrupted: the caller discards the answers
    DfaPart& dp = r.parts[k];
    int id = a.find(dp.name);
    if (id >= 0 && static_cast<std::size_t>(id) < meshes.size()) {
      auto [it, fresh] = asked.emplace(congruence_key(dp, c, meshes[id]), k);
      if (!fresh) {
        same.push_back({k, it->second});
        continue;
      }
    }
    partners[k] = merge_partners(r, c, k);
    std::string not_reordered, proof;
    for (const auto& m : partners[k]) {
      std::string why_not;
      proof = sw.timed_out() ? "" : reordered_plan_proof(p, a, c, meshes, sw, dp.name, m, why_not);
      if (!proof.empty() && !sw.timed_out()) {
        dp.separate = {false, false, proof}, dp.combine_with = m, dp.locked.clear();
        ++r.reorders;
        break;
      }
      proof.clear();
      if (not_reordered.empty() && !why_not.empty()) not_reordered = "the plan reordered with " + m + " fails (" + why_not + "); ";
    }
    if (!proof.empty()) continue;
    if (partners[k].empty())
      dp.separate = {false, true, "touches only fasteners and moving parts: no neighbour to merge it with; assumed no"};
    else open.push_back({k, not_reordered});
  }
  for (const auto& [k, not_reordered] : open) replan_row(r, k, partners[k], not_reordered, a, c, meshes, o, deadline);
  for (const auto& [k, from] : same) copy_answer(r, from, k);
  r.separate_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace asmplan
