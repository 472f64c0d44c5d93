// The Boothroyd-Dewhurst DFA index (see dfa.h; Product Design for Manufacture and Assembly, ch. 3): the
// minimum-part questions from the manifest's annotations, the contacts and the plan; handling codes from
// alpha + beta, size and thickness (pipeline/symmetry.h); insertion codes from how the plan inserts each part.
#include "pipeline/dfa.h"
#include "core/error.h"
#include "pipeline/dfa_questions.h"
#include "core/io.h"
#include "pipeline/dfa_table_data.h"   // generated: kBuiltinDfaTable (pipeline/dfa-table.json)
#include "pipeline/metrics.h"
#include "pipeline/symmetry.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <set>

namespace asmplan {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + v[k];
  return s;
}

std::string deg(double x) { return fmt("%.0f", x); }
std::string secs(double x) { return fmt("%.2f", x) + " s"; }

double lookup(const std::map<std::string, double>& m, const std::string& code, const char* what) {
  auto it = m.find(code);
  if (it == m.end()) throw std::logic_error(std::string("DFA table has no ") + what + " code " + code);
  return it->second;
}

// Where each part enters the plan: the step that inserts it (moving side) or the step whose base side first
// holds it (a base: placed, not inserted). Parts the plan never places have no entry.
struct Entry {
  int step = 0;             // 1-based
  bool base = false;
  int order = 0;            // position in assembly order (bases of a step before its moving parts)
};

std::map<std::string, Entry> entries(const Assembly& a, const Plan& p) {
  std::map<std::string, Entry> e;
  int order = 0;
  for (const auto& s : p.steps) {
    for (const auto& n : s.base)
      if (!e.count(n)) e[n] = {s.index, true, order++};
    for (const auto& n : s.moving)
      if (!e.count(n)) e[n] = {s.index, false, order++};
  }
  if (p.steps.empty() && a.parts.size() == 1) e[a.parts[0].name] = {0, true, 0};
  return e;
}

struct FastenerInfo {
  bool is = false;
  std::string head;         // the tool library's drive names (manifest `head`), "" when unknown
  std::string from;         // where the head came from: "manifest", "name", "tool"
};

// A head type from a word of the name (pin, dowel, rivet, clip, circlip, washer) or the tool's family.
std::string guess_head(const std::string& name, const std::string& tool, std::string& from) {
  std::string n;
  for (char ch : name) n += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  for (const char* w : {"dowel", "rivet", "circlip", "clip", "washer", "pin"})
    if (n.find(w) != std::string::npos) {
      from = "name";
      return std::string(w) == "circlip" ? "clip" : w;
    }
  for (const auto& [prefix, head] : std::vector<std::pair<std::string, std::string>>{
           {"pliers-circlip", "clip"}, {"rivet", "rivet"}, {"press", "pin"}, {"hammer", "pin"}, {"mallet", "pin"}})
    if (tool.rfind(prefix, 0) == 0) {
      from = "tool";
      return head;
    }
  return "";
}

std::map<std::string, FastenerInfo> fastener_info(const Assembly& a, const Plan& p) {
  std::map<std::string, FastenerInfo> f;
  for (const auto& part : a.parts)
    if (part.kind == "fastener") f[part.name].is = true;
  for (const auto& u : p.fasteners) {
    FastenerInfo& i = f[u.name];
    i.is = true;
    i.head = guess_head(u.name, u.tool, i.from);
  }
  for (const auto& d : a.fasteners)
    if (!d.head.empty()) f[d.part] = {true, d.head, "manifest"};
    else f[d.part].is = true;
  return f;
}

// The contacts indexed by part: for (i, j) the directions in which i may leave j, one per face patch (contact
// normals point from b into a: a may leave b along n); the neighbours of each part (contacts, interferences).
struct ContactIndex {
  std::map<std::pair<std::string, std::string>, std::vector<Vec3>> leave;
  std::map<std::string, std::set<std::string>> nb;
  explicit ContactIndex(const ContactSet& c) {
    for (const auto& pr : c.pairs) {
      nb[pr.a_name].insert(pr.b_name), nb[pr.b_name].insert(pr.a_name);
      auto& ab = leave[{pr.a_name, pr.b_name}];
      auto& ba = leave[{pr.b_name, pr.a_name}];
      for (const auto& q : pr.patches)
        if (q.type == "face") ab.push_back(q.normal), ba.push_back(-q.normal);
    }
    for (const auto& i : c.interferences) nb[i.a_name].insert(i.b_name), nb[i.b_name].insert(i.a_name);
  }
};

const std::vector<Vec3>& leave_normals(const ContactIndex& c, const std::string& i, const std::string& j) {
  static const std::vector<Vec3> none;
  auto it = c.leave.find({i, j});
  return it == c.leave.end() ? none : it->second;
}

// Self-locating across the insertion direction d: every lateral direction u (24 around d) is blocked by a face
// contact with the parts already assembled (some leave-normal n with n . u < -sin 5 deg).
bool located(const ContactIndex& c, const std::string& part, const std::vector<std::string>& before, const Vec3& d) {
  std::vector<Vec3> ns;
  auto nb = c.nb.find(part);
  if (nb != c.nb.end())
    for (const auto& b : nb->second)
      if (std::find(before.begin(), before.end(), b) != before.end()) {
        const auto& v = leave_normals(c, part, b);
        ns.insert(ns.end(), v.begin(), v.end());
      }
  Vec3 x = d.unitOrthogonal(), y = d.cross(x).normalized();
  for (int k = 0; k < 24; ++k) {
    Vec3 u = std::cos(2 * kPi * k / 24) * x + std::sin(2 * kPi * k / 24) * y;
    bool blocked = false;
    for (const auto& n : ns) blocked = blocked || n.dot(u) < -std::sin(5 * kPi / 180);
    if (!blocked) return false;
  }
  return true;
}

// Obstructed access: some part already assembled has surface in the hand's (or tool's) approach corridor: the
// tube around the part's axis along -d, from just beyond the part's far end out to max(25 mm, 2 R), between
// radius R - 2 % R and R + max(5 mm, R / 2) (R: the part's radius about that axis). Inside R only a part it
// threads onto can be (the plan's sweep keeps the rest out), and that is no obstruction. Returns the first
// such part, or "".
std::string obstruction(const SymmetryModel& part, const Vec3& d, const std::vector<const SymmetryModel*>& before,
                        const std::vector<std::string>& names, double tol) {
  Vec3 up = -d.normalized();
  const Vec3& c = part.mass.centroid;
  double top = -std::numeric_limits<double>::infinity(), r = 0;
  for (const auto& v : part.mesh.vertices) {
    double t = (v - c).dot(up);
    top = std::max(top, t);
    r = std::max(r, (v - c - t * up).norm());
  }
  double lo = top + std::max(2 * tol, 0.02 * part.radius), hi = top + std::max(25.0, 2 * r);
  double rad = r + std::max(5.0, 0.5 * r), inner = r - std::max(2 * tol, 0.02 * r);
  Aabb corridor;
  for (double t : {lo, hi})
    for (int k = 0; k < 3; ++k) {
      Vec3 e = Vec3::Zero();
      e[k] = rad;
      corridor.extend(c + t * up + e);
      corridor.extend(c + t * up - e);
    }
  for (std::size_t k = 0; k < before.size(); ++k) {
    if (!before[k] || !before[k]->box.overlaps(corridor)) continue;
    for (const auto& s : before[k]->samples) {
      double t = (s - c).dot(up);
      double q = (s - c - t * up).norm();
      if (t > lo && t < hi && q < rad && q > inner) return names[k];
    }
  }
  return "";
}

int handling_row(double ab) { return ab < 360 ? 0 : ab < 540 ? 1 : ab < 720 ? 2 : 3; }
int handling_col(double size, double thick) {
  if (thick > 2) return size > 15 ? 0 : size >= 6 ? 1 : 2;
  return size > 6 ? 3 : 4;
}

}  // namespace

DfaTable dfa_table_from_json(const json& j, const std::string& file) {
  DfaTable t;
  try {
    if (j.at("format") != "asmplan-dfa-table") throw InputError(file + ": $.format: expected \"asmplan-dfa-table\"");
    t.ideal_time = j.at("ideal_time_s").get<double>();
    for (const auto& [k, v] : j.at("handling").at("times").items()) t.handling[k] = v.get<double>();
    for (const auto& [k, v] : j.at("insertion").at("codes").items()) {
      t.insertion[k] = v.at("time").get<double>();
      t.insertion_meaning[k] = v.at("meaning").get<std::string>();
    }
    for (const auto& l : j.at("about")) t.source += (t.source.empty() ? "" : " ") + l.get<std::string>();
  } catch (const json::exception& e) {
    throw InputError(file + ": " + e.what());
  }
  return t;
}

const DfaTable& builtin_dfa_table() {
  static const DfaTable t = dfa_table_from_json(json::parse(kBuiltinDfaTable), "pipeline/dfa-table.json (built in)");
  return t;
}

namespace {

// The neighbour o of part `x` with in(o) that blocks x along direction `d` by a face contact, or "".
template <class In>
std::string blocked_by(const ContactIndex& c, const std::string& x, const Vec3& d, In&& in) {
  auto nb = c.nb.find(x);
  if (nb == c.nb.end()) return "";
  for (const auto& o : nb->second)
    if (in(o))
      for (const auto& n : leave_normals(c, x, o))
        if (n.dot(d) < -std::sin(5 * kPi / 180)) return o;
  return "";
}

bool touching(const ContactIndex& c, const std::string& x, const std::string& y) {
  auto it = c.nb.find(x);
  return it != c.nb.end() && it->second.count(y);
}

// Why part P cannot be one piece with its earlier neighbour m, or "" when it can. One piece either enters at
// m's place in the order (P then must not block a part inserted in between, and must come along m's insertion
// direction) or at P's (no part in between may touch m, and m must come along P's direction).
std::string merge_blocker(const ContactIndex& c, const Plan& p, const std::map<std::string, Entry>& ent,
                          const std::string& P, const std::string& m, const std::vector<std::string>& before) {
  const Entry &em = ent.at(m), &ep = ent.at(P);
  // `before` is the assembly order up to P: the parts in between are a slice of it.
  std::vector<std::string> between(before.begin() + std::min<std::size_t>(em.order + 1, before.size()), before.end());
  auto order_of = [&](const std::string& n) {
    auto e = ent.find(n);
    return e == ent.end() ? 1 << 30 : e->second.order;
  };
  std::string early;   // why P cannot come early, with m
  for (const auto& q : between) {
    const Entry& eq = ent.at(q);
    if (!eq.base && !blocked_by(c, q, -p.steps[eq.step - 1].insert_direction, [&](const std::string& o) { return o == P; }).empty()) {
      early = "one piece with " + m + " would block the insertion of " + q;
      break;
    }
  }
  if (early.empty() && !em.base) {
    std::string b = blocked_by(c, P, -p.steps[em.step - 1].insert_direction,
                               [&](const std::string& o) { return order_of(o) < em.order; });
    if (!b.empty()) early = "it cannot come in with " + m + " (" + b + " is in the way)";
  }
  if (early.empty()) return "";
  std::string late;   // why m cannot come late, with P
  for (const auto& q : between)
    if (touching(c, q, m)) late = q + " rests on " + m;
  if (late.empty() && ep.step > 0) {
    std::string b = blocked_by(c, m, -p.steps[ep.step - 1].insert_direction,
                               [&](const std::string& o) { return o != P && order_of(o) < ep.order; });
    if (!b.empty()) late = m + " cannot come in with it (" + b + " is in the way)";
  }
  return late.empty() ? "" : early + ", and " + late;
}

// The three questions for part `name` entering after the parts `before` (in assembly order).
void answer_questions(DfaPart& dp, const Part& part, bool fastener, const std::vector<const Part*>& before_parts,
                      const std::map<std::string, std::string>& colors, const ContactIndex& c,
                      const std::vector<std::string>& before, const std::map<std::string, Entry>& ent,
                      const Plan& p) {
  // 1. Relative motion.
  if (part.moves) dp.moves = {*part.moves, false, std::string("manifest: moves ") + (*part.moves ? "true" : "false")};
  else if (before.empty()) dp.moves = {false, false, "no part is assembled before it"};
  else if (fastener) dp.moves = {false, false, "a fastener holds still what it fastens"};
  else dp.moves = {false, true, "no kinematics in the data: assumed fixed to the parts before it (manifest key `moves`)"};
  dp.material = material_answer(part, before_parts, colors);   // pipeline/dfa_material.cpp
  // 3. Separate for the assembly or disassembly of others: merged with any neighbour already assembled, would it
  // block a part inserted between that neighbour and itself (a face contact against that part's insertion)?
  if (part.service && *part.service) {
    dp.separate = {true, false, "manifest: service true (must come apart for service)"};
    return;
  }
  if (before.empty()) {
    dp.separate = {false, false, "no part is assembled before it" + std::string(part.service ? " (manifest: service false)" : "")};
    return;
  }
  if (!ent.count(part.name)) {
    dp.separate = {false, true, "the plan does not place it: assumed no"};
    return;
  }
  std::vector<std::string> mates;
  auto nbi = c.nb.find(part.name);
  if (nbi != c.nb.end())
    for (const auto& b : before)
      if (nbi->second.count(b)) mates.push_back(b);
  std::string svc = part.service ? " (manifest: service false)" : "";
  if (mates.empty()) {
    dp.separate = {false, true, "touches no part assembled before it: nothing to combine it with was found" + svc};
    return;
  }
  std::string blocked_why;
  for (const auto& m : mates) {
    std::string why = merge_blocker(c, p, ent, part.name, m, before);
    if (why.empty()) {
      dp.separate = {false, true, "could be one piece with " + m + svc + " (from the contacts; the planner was not asked)"};
      dp.combine_with = m;
      return;
    }
    blocked_why += (blocked_why.empty() ? "" : "; ") + why;
  }
  dp.separate = {true, true, blocked_why + " (from the contacts; the planner was not asked)"};
}

// Handling code and time from alpha + beta, size and thickness (rows 0-3, columns 0-4 of the chart).
void handling(DfaPart& dp, const DfaTable& t, bool have_mesh) {
  double ab = dp.alpha + dp.beta;
  int row = handling_row(ab), col = handling_col(dp.size, dp.thickness);
  dp.handling_code = std::to_string(row) + std::to_string(col);
  dp.handling_time = lookup(t.handling, dp.handling_code, "handling");
  dp.handling_if_symmetric = lookup(t.handling, "0" + std::to_string(col), "handling");
  dp.handling_why = have_mesh ? "alpha " + deg(dp.alpha) + " + beta " + deg(dp.beta) + " = " + deg(ab) + ", size " +
                                    fmt("%.3g", dp.size) + " mm, thickness " + fmt("%.3g", dp.thickness) + " mm"
                              : "no mesh: alpha = beta = 360 and size 15+ mm assumed";
}

}  // namespace

namespace {

struct Context {
  const Assembly& a;
  const ContactIndex c;
  const Plan& p;
  const DfaTable& t;
  std::map<std::string, Entry> ent;
  std::map<std::string, FastenerInfo> fi;
  std::vector<std::optional<SymmetryModel>> sym;
  std::map<std::string, const Part*> by_name;
  std::vector<std::string> in_order;   // placed parts in assembly order
  std::vector<const Part*> in_order_parts;
  const std::map<std::string, std::string>* colors = nullptr;
  const SymmetryModel* model(const std::string& n) const {
    auto k = by_name.find(n);
    if (k == by_name.end()) return nullptr;
    const auto& m = sym[static_cast<std::size_t>(k->second - a.parts.data())];
    return m ? &*m : nullptr;
  }
  bool later(const std::string& x, const std::string& than) const {
    auto ex = ent.find(x), et = ent.find(than);
    return ex != ent.end() && et != ent.end() && ex->second.order > et->second.order;
  }
};

// Insertion code of a part that step `st` inserts: row 0/3 (not secured / secured immediately), +1 when
// access is obstructed; the column from self-location, holding down and the kind of fastener.
void insertion(DfaPart& dp, const Step& st, const Context& x) {
  std::vector<std::string> pre(st.base.begin(), st.base.end());
  std::vector<const SymmetryModel*> models;
  for (const auto& b : pre) models.push_back(x.model(b));
  const SymmetryModel* self = x.model(dp.name);
  std::string obst = self ? obstruction(*self, st.insert_direction, models, pre, x.a.tolerance) : "";
  bool loc = located(x.c, dp.name, pre, st.insert_direction.normalized());
  bool motion = st.motion != "translation";
  bool held = false, fastened_later = false;
  for (const auto& s2 : x.p.steps)
    if (s2.index >= st.index && std::count(s2.hold.begin(), s2.hold.end(), dp.name)) held = true;
  for (const auto& u : x.p.fasteners)
    if (std::count(u.fastens.begin(), u.fastens.end(), dp.name) && x.later(u.name, dp.name)) fastened_later = true;
  for (const auto& d : x.a.fasteners)
    if (std::count(d.fastens.begin(), d.fastens.end(), dp.name) && x.later(d.part, dp.name)) fastened_later = true;
  std::string head = dp.fastener ? x.fi.at(dp.name).head : "";
  std::string from = dp.fastener && !x.fi.at(dp.name).from.empty() && x.fi.at(dp.name).from != "manifest"
                         ? " (from its " + x.fi.at(dp.name).from + ")" : "";
  bool secures = dp.fastener && head != "washer" && head != "plain" && head != "none" && head != "grip";
  int row = secures ? 3 : 0, col = 0, easy = 0;
  std::vector<std::string> why;
  if (secures) {
    if (head == "rivet" || head == "spot_weld") {
      col = easy = 5;
      why.push_back((head == "rivet" ? "riveted" : "spot weld, charted as riveting") + from);
    } else if (head == "clip" || head == "pin" || head == "dowel") {
      col = loc ? 0 : 1;
      why.push_back(head + from + ": pressed or snapped in");
    } else {
      col = loc ? 8 : 9, easy = 8;
      why.push_back(head.empty() ? "screwed (head unknown: assumed a screw)" : "screwed (" + head + from + ")");
    }
    if (!loc && easy != 5) dp.insertion_causes.push_back("not_self_locating");
  } else {
    if (!loc || motion) col += 2, dp.insertion_causes.push_back(motion ? "motion" : "not_self_locating");
    if (held || (!loc && fastened_later)) col += 6, dp.insertion_causes.push_back("held_down");
    if (held) why.push_back("the plan holds it (Step::hold)");
    else if (!loc && fastened_later) why.push_back("not located and fastened later: held down until secured");
  }
  if (!obst.empty()) {
    row += 1;
    dp.insertion_causes.push_back("obstructed");
    why.push_back("access obstructed by " + obst);
  }
  if (motion) why.push_back("inserted by a " + st.motion + " motion");
  else why.push_back(loc ? "self-locating across " + direction_label(st.insert_direction)
                         : "not located across " + direction_label(st.insert_direction) + " by its face contacts");
  dp.insertion_code = std::to_string(row) + std::to_string(col);
  dp.insertion_why = join(why);
  dp.insertion_if_easy = lookup(x.t.insertion, std::string(secures ? "3" : "0") + std::to_string(easy), "insertion");
}

// `unplaced_before`: the parts the plan does not place that come before this one in the worksheet.
DfaPart classify(const Part& part, bool first, const std::vector<std::string>& unplaced_before, const Context& x) {
  DfaPart dp;
  dp.name = part.name;
  dp.fastener = x.fi.count(part.name) && x.fi.at(part.name).is;
  auto e = x.ent.find(part.name);
  bool placed = e != x.ent.end();
  std::vector<std::string> before;
  std::vector<const Part*> before_parts;
  std::size_t n_before = placed ? static_cast<std::size_t>(e->second.order) : x.in_order.size();
  before.assign(x.in_order.begin(), x.in_order.begin() + n_before);   // unplaced: after every placed part
  before_parts.assign(x.in_order_parts.begin(), x.in_order_parts.begin() + n_before);
  if (!placed)
    for (const auto& u : unplaced_before) before.push_back(u), before_parts.push_back(x.by_name.at(u));
  dp.base = !placed || e->second.base;
  dp.step = placed && !e->second.base ? e->second.step : 0;
  const Step* st = dp.step ? &x.p.steps[dp.step - 1] : nullptr;
  dp.direction = st ? st->insert_direction : Vec3::Zero();
  const SymmetryModel* self = x.model(part.name);
  if (self) {
    DfaSymmetry s = dfa_symmetry(*self, st ? st->insert_direction : Vec3(-x.a.up));
    dp.alpha = s.alpha, dp.beta = s.beta, dp.size = s.size, dp.thickness = s.thickness;
  } else {
    dp.size = dp.thickness = 100;
  }
  handling(dp, x.t, self != nullptr);
  answer_questions(dp, part, dp.fastener, before_parts, *x.colors, x.c, before, x.ent, x.p);
  if (st) insertion(dp, *st, x);
  else {
    dp.insertion_code = "00";
    dp.insertion_why = placed ? "base: placed (in a fixture), nothing to insert it into"
                              : "the plan does not place it: charted as placed, 00 assumed";
  }
  dp.insertion_time = lookup(x.t.insertion, dp.insertion_code, "insertion");
  if (!st) dp.insertion_if_easy = dp.insertion_time;
  if (x.t.insertion_meaning.count(dp.insertion_code))
    dp.insertion_why += " [" + x.t.insertion_meaning.at(dp.insertion_code) + "]";
  return dp;
}

std::string answer_text(const char* q, const DfaAnswer& d) {
  return std::string(q) + ": " + (d.yes ? "yes" : "no") + (d.assumed ? " (assumed)" : "");
}

// Suggestions ranked by the time they save: eliminate non-essential parts (grouped when their codes agree),
// remove reorientations, symmetry for handling, easier insertion.
std::vector<DfaSuggestion> suggestions(const DfaResult& r) {
  std::vector<DfaSuggestion> out;
  std::map<std::tuple<bool, std::string, std::string, std::string, std::string>, std::size_t> groups;
  for (const auto& d : r.parts) {
    if (d.essential || d.separate.yes || d.separate.assumed) continue;   // only parts proven combinable
    std::string answers = answer_text("moves", d.moves) + answer_text("material", d.material) + answer_text("sep", d.separate);
    auto key = std::make_tuple(d.fastener, d.handling_code, d.insertion_code, answers, d.combine_with);
    if (!groups.count(key)) {
      groups[key] = out.size();
      DfaSuggestion g;
      g.kind = "eliminate_part";
      out.push_back(g);
    }
    DfaSuggestion& g = out[groups[key]];
    g.parts.push_back(d.name);
    g.saves += d.handling_time + d.insertion_time;
    if (g.parts.size() == 1)   // the group's parts share codes and answers
      g.message = std::string(" all three minimum-part questions (") + answer_text("moves", d.moves) + ", " +
                  answer_text("other material", d.material) + ", " + answer_text("must be separate", d.separate) +
                  "): " + (d.fastener ? "integrate the fastening into " + d.combine_with + " (snap fit, a built-in feature)"
                                      : "combine it with " + d.combine_with + " (merged, the planner still assembles the product)");
  }
  for (auto& g : out)
    g.message = join(g.parts) + (g.parts.size() == 1 ? " fails" : " fail") + g.message + "; saves " + secs(g.saves) + ".";
  for (const auto& op : r.operations)
    if (op.kind == "reorientation")
      out.push_back({"reorientation", {}, op.step, op.time,
                   "Remove the reorientation before step " + std::to_string(op.step) + " (" + op.why +
                       "): insert from one direction; saves " + secs(op.time) + "."});
  for (const auto& d : r.parts) {
    if (!d.essential) continue;
    if (d.handling_time - d.handling_if_symmetric > 1e-9)
      out.push_back({"symmetry", {d.name}, d.step, d.handling_time - d.handling_if_symmetric,
                     d.name + " has alpha " + deg(d.alpha) + " and beta " + deg(d.beta) +
                         ": make it symmetric (or plainly asymmetric) so that it needs no orienting; saves " +
                         secs(d.handling_time - d.handling_if_symmetric) + " of handling."});
    if (d.insertion_time - d.insertion_if_easy > 1e-9)
      out.push_back({"insertion", {d.name}, d.step, d.insertion_time - d.insertion_if_easy,
                     d.name + " is " + join(d.insertion_causes) + " (" + d.insertion_why +
                         "): locating features, clear access or securing it on insertion save " +
                         secs(d.insertion_time - d.insertion_if_easy) + "."});
  }
  std::stable_sort(out.begin(), out.end(), [](const DfaSuggestion& x, const DfaSuggestion& y) {
    if (std::abs(x.saves - y.saves) > 1e-9) return x.saves > y.saves;
    return x.step < y.step;
  });
  return out;
}

// N_min (the first part, and every part but a fastener with a yes), the times, E, the redesign target (every
// part proven combinable merged away), the suggestions and the assumptions.
void totals(DfaResult& r, const DfaTable& t, const Plan& p, const DfaOptions& o) {
  double merged_away = 0;
  for (std::size_t k = 0; k < r.parts.size(); ++k) {
    DfaPart& d = r.parts[k];
    d.essential = k == 0 || (!d.fastener && (d.moves.yes || d.material.yes || d.separate.yes));
    r.n_min += d.essential;
    r.handling_time += d.handling_time;
    r.insertion_time += d.insertion_time;
    if (!d.essential && !d.separate.yes && !d.separate.assumed) ++r.combinable, merged_away += d.handling_time + d.insertion_time;
  }
  for (const auto& op : r.operations) r.operation_time += op.time;
  r.total_time = r.handling_time + r.insertion_time + r.operation_time;
  // Capped at 1: the table's quickest part (1.13 s + 1.5 s) beats the 3 s ideal, so a product whose parts
  // all count (a ball sealed in its box) would read above 100 %.
  r.efficiency = r.total_time > 0 ? std::min(1.0, t.ideal_time * r.n_min / r.total_time) : 0;
  double rest = r.total_time - merged_away;
  r.efficiency_if_merged = rest > 0 ? std::min(1.0, t.ideal_time * r.n_min / rest) : 0;
  r.suggestions = suggestions(r);
  r.assumptions = {
      "handling difficulties (nesting, tangling, sticky, slippery, fragile) and parts needing tools, two hands or "
      "lifting aids are not in the data: every part is charted as easy to grasp with one hand (handling rows 0-3, "
      "columns 0-4)",
      "resistance to insertion (fits) is not in the data: insertion columns with resistance are never used",
      "self-location: every direction across the insertion is blocked by a face contact with the parts already "
      "assembled; obstructed access: a part already assembled reaches into the approach corridor of the part",
      "relative motion (manifest `moves`, else the geometry): yes for a bounded free translation or rotation in the "
      "assembled product longer than the clearance (the largest of " + fmt("%g", o.clearance_mm) + " mm, " +
          fmt("%g", o.clearance_tols) + " contact tolerances and " + fmt("%g", 100 * o.clearance_fraction) +
          " % of the part's size); function is not in the data, so a part that merely can move reads as moving",
      "another material: from assembly.json's `material` (the manifest's, or the STEP file's where the importer "
      "gives one); without it, a different colour (assembly.json `color`) is a hint, marked hint and assumed; "
      "without either, assumed the same (marked assumed)",
      std::string("must be separate: ") +
          (o.replan ? "the part merged with a neighbour: the product's own plan reordered so that they enter as one "
                      "piece (checked by the planner's sweeps, not for tool access or stability), else the product "
                      "planned again; a plan proves it combinable, no plan with every neighbour tried proves it "
                      "separate; fasteners are never essential"
                    : "from the contacts and the plan only (the planner was not asked: marked assumed)"),
      "a reorientation (98) is counted whenever consecutive steps insert along different directions; a subassembly "
      "added as one is charted by its insertion only (00-08, without obstruction), not its handling"};
  if (p.status != "complete")
    r.assumptions.push_back("the plan is " + p.status + ": parts it does not place are charted as placed (00)");
  int assumed = 0;
  for (const auto& d : r.parts) assumed += d.moves.assumed + d.material.assumed + d.separate.assumed;
  if (assumed) r.assumptions.push_back(std::to_string(assumed) + " answers to the minimum-part questions are assumed "
                                       "(marked in the worksheet): N_min counts them as answered");
}

}  // namespace

DfaResult compute_dfa(const Assembly& a, const ContactSet& c, const Plan& p, const std::vector<Mesh>& meshes,
                      const DfaTable& t, const DfaOptions& o) {
  Context x{a, ContactIndex(c), p, t, entries(a, p), fastener_info(a, p), {}, {}, {}, {}};
  x.colors = &o.colors;
  x.sym.resize(a.parts.size());
  for (const auto& part : a.parts) x.by_name[part.name] = &part;
  x.in_order.resize(x.ent.size());
  for (const auto& [n, e] : x.ent) x.in_order[e.order] = n;
  for (const auto& n : x.in_order) x.in_order_parts.push_back(x.by_name.count(n) ? x.by_name.at(n) : nullptr);
  SymmetrySettings ss;
  ss.abs_tol = a.tolerance;
  for (std::size_t k = 0; k < a.parts.size() && k < meshes.size(); ++k)
    if (!meshes[k].triangles.empty()) x.sym[k] = symmetry_model(meshes[k], ss);

  std::vector<int> order;   // assembly order; parts the plan never places last, in part order
  for (std::size_t k = 0; k < a.parts.size(); ++k) order.push_back(static_cast<int>(k));
  auto pos = [&](int k) {
    auto e = x.ent.find(a.parts[k].name);
    return e == x.ent.end() ? 1 << 30 : e->second.order;
  };
  std::stable_sort(order.begin(), order.end(), [&](int u, int v) { return pos(u) < pos(v); });
  DfaResult r;
  std::vector<std::string> unplaced;
  for (int k : order) {
    r.parts.push_back(classify(a.parts[k], r.parts.empty(), unplaced, x));
    if (!x.ent.count(a.parts[k].name)) unplaced.push_back(a.parts[k].name);
  }
  r.unplaced = static_cast<int>(unplaced.size());
  for (const auto& st : p.steps)   // a subassembly added as one: its insertion (its parts were charted already)
    if (st.moving.size() > 1) {
      DfaOperation op;
      op.kind = "subassembly";
      op.step = st.index;
      bool loc = false;
      for (const auto& m : st.moving) loc = loc || located(x.c, m, st.base, st.insert_direction.normalized());
      bool held = false;
      for (const auto& s2 : p.steps)
        for (const auto& m : st.moving)
          if (s2.index >= st.index && std::count(s2.hold.begin(), s2.hold.end(), m)) held = true;
      op.code = std::string("0") + (held ? (loc ? "6" : "8") : (loc ? "0" : "2"));
      op.time = lookup(t.insertion, op.code, "insertion");
      op.why = "step " + std::to_string(st.index) + " adds a subassembly of " + std::to_string(st.moving.size()) +
               " parts along " + direction_label(st.insert_direction) + (loc ? ", self-locating" : ", not located") +
               (held ? ", held down" : "") + " (its handling is not charted)";
      r.operations.push_back(op);
    }
  for (std::size_t i = 1; i < p.steps.size(); ++i)
    if (!same_direction(p.steps[i].insert_direction, p.steps[i - 1].insert_direction)) {
      DfaOperation op;
      op.step = p.steps[i].index;
      op.code = "98";
      op.time = lookup(t.insertion, op.code, "insertion");
      op.why = "the product turns from " + direction_label(p.steps[i - 1].insert_direction) + " to " +
               direction_label(p.steps[i].insert_direction);
      r.operations.push_back(op);
    }
  std::stable_sort(r.operations.begin(), r.operations.end(), [](const auto& u, const auto& v) { return u.step < v.step; });
  moves_by_geometry(r, a, c, meshes, o);     // question 1 (pipeline/dfa_moves.cpp)
  separate_by_planner(r, a, c, meshes, p, o);   // question 2 (pipeline/dfa_separate.cpp)
  totals(r, t, p, o);
  return r;
}

}  // namespace asmplan
