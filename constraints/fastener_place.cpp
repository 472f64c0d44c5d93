// Placing a fastener into S (paper, 8.4; docs/constraints.md, "Placement"): its direction, path, tool and
// bolt head, memoised by the parts near it; the nuts that go in before their bolts.
#include "constraints/internal.h"

namespace asmplan::constraints::detail {
namespace {

// "obstructed by A, B", and first, when `self` (the tool's own target) is among them, that the tool's jaws
// do not open wide enough for it (grip_fits).
std::string obstruction_text(std::vector<int> parts, int self, const std::vector<std::string>& names) {
  auto at = std::find(parts.begin(), parts.end(), self);
  std::string narrow = at == parts.end() ? "" : "its jaws do not open wide enough for " + names[self];
  if (at != parts.end()) parts.erase(at);
  if (parts.empty()) return narrow.empty() ? "obstructed" : narrow;
  return (narrow.empty() ? "" : narrow + ", and ") + "obstructed by " + join_names(parts, names);
}

// The first of `tools` that can be applied (targets in_t may be touched); else nullptr and the parts
// obstructing the first one.
const ToolOption* first_feasible(const std::vector<ToolOption>& tools, const std::vector<char>& in_s,
                                 const std::vector<char>& in_t, std::vector<int>* obstructing) {
  for (const auto& o : tools) {   // only the first one's obstruction is reported
    if (feasible(o, in_s, in_t, &o == &tools.front() ? obstructing : nullptr)) return &o;
  }
  return nullptr;
}

// A nut holds its bolt: the bolt's tool must reach the bolt's head while the nut is driven. Adds the tools
// used to `tools`; false with a reason when a head cannot be held.
bool hold_heads(const Context& ctx, const FastenerInfo& f, const std::vector<char>& in_s,
                std::vector<std::string>& tools, std::vector<std::string>& reasons, bool explain) {
  const std::size_t n = ctx.names.size();
  for (int g : f.depends) {
    int gi = ctx.fastener_of[g];
    if (gi < 0) continue;
    const FastenerInfo& gf = ctx.fasteners[gi];
    if (!gf.shape.has_head || f.shape.has_head || gf.by_hand || gf.dirs.empty() || gf.dirs.front().tools.empty()) continue;
    std::vector<int> t = gf.targets;
    t.push_back(f.part);
    std::vector<int> obstructing;
    const ToolOption* chosen = first_feasible(gf.dirs.front().tools, in_s, membership(n, t), explain ? &obstructing : nullptr);
    if (!chosen) {
      reasons.push_back("the head of " + ctx.names[g] + " cannot be held with " + gf.dirs.front().tools.front().tool->name +
                        " while " + ctx.names[f.part] + " is driven: " + obstruction_text(obstructing, g, ctx.names));
      return false;
    }
    if (std::find(tools.begin(), tools.end(), chosen->tool->name) == tools.end()) tools.push_back(chosen->tool->name);
  }
  return true;
}

// Whether f can go in along -d.removal into S (membership in_s, its later fasteners already removed):
// the direction is allowed, the path is clear, its tool reaches it (not for a nut that precedes its bolt:
// it is held by its seat), its bolt's head can be held; `path_only`: the direction and the path only.
// Fills `res` when it can, else adds a reason.
bool try_direction(const Context& ctx, const FastenerInfo& f, const DirOption& d, const std::vector<char>& in_s,
                   std::vector<std::string>& reasons, ndbg::FastenerPlacement& res, bool path_only, bool explain) {
  const std::string& name = ctx.names[f.part];
  Vec3 insert = -d.removal;
  if (!direction_allowed(insert, ctx.allowed, ctx.allowed_angle_deg)) {
    reasons.push_back("inserting " + name + " along " + fmt(insert) + " is not allowed by rules.allowed_directions");
    return false;
  }
  std::vector<int> path;
  for (int j : d.path)
    if (j != f.part && in_s[j]) path.push_back(j);
  if (!path.empty()) {
    reasons.push_back("the path of " + name + " along " + fmt(insert) + " is blocked by " + join_names(path, ctx.names));
    return false;
  }
  std::vector<std::string> tools;
  if (!d.tools.empty() && !f.before_bolt && !f.by_hand && !path_only) {
    std::vector<int> obstructing;
    const ToolOption* chosen =
        first_feasible(d.tools, in_s, membership(ctx.names.size(), f.targets), explain ? &obstructing : nullptr);
    if (!chosen) {
      std::string names;
      for (std::size_t t = 0; t < d.tools.size(); ++t) names += (t ? ", " : "") + d.tools[t].tool->name;
      reasons.push_back((d.tools.size() > 1 ? "no tool of " + names + " can" : names + " cannot") + " reach " + name +
                        " from " + fmt(d.removal) + ": " + obstruction_text(obstructing, f.part, ctx.names));
      return false;
    }
    tools.push_back(chosen->tool->name);
  }
  if (!path_only && !hold_heads(ctx, f, in_s, tools, reasons, explain)) return false;
  res.ok = true;
  res.insert_direction = insert;
  res.tools = tools;
  return true;
}

// The first of the fastener's insertion directions that try_direction accepts, or why none is. The parts
// obstructing a tool are named only when no direction is accepted (a second pass, on memoised probes):
// naming them tests every part near the tool, which a placement that succeeds never needs.
ndbg::FastenerPlacement first_direction(const Context& ctx, const FastenerInfo& f, const std::vector<char>& in_s,
                                        bool path_only) {
  ndbg::FastenerPlacement res;
  std::vector<std::string> reasons;
  for (const auto& d : f.dirs)
    if (try_direction(ctx, f, d, in_s, reasons, res, path_only, false)) return res;
  reasons.clear();
  for (const auto& d : f.dirs)
    if (try_direction(ctx, f, d, in_s, reasons, res, path_only, true)) return res;   // not reached
  for (std::size_t r = 0; r < reasons.size(); ++r) res.why_not += (r ? "; " : "") + reasons[r];
  if (reasons.empty()) res.why_not = "no direction to insert " + ctx.names[f.part] + " along";
  return res;
}

// The parts whose presence in S can change place_fastener(k, S): those on its paths, those its tools (at
// every end, angle and way in) and its bolts' tools may collide with (ToolProbes' candidates), the
// fasteners it goes in after, and those that go in after it. Every other part is too far to matter.
const std::vector<int>& placement_parts(const Context& ctx, int k) {
  if (ctx.placement_parts_made.empty()) {
    ctx.placement_parts_made.assign(ctx.fasteners.size(), 0);
    ctx.placement_parts.assign(ctx.fasteners.size(), {});
  }
  std::vector<int>& out = ctx.placement_parts[k];
  if (ctx.placement_parts_made[k]) return out;
  const FastenerInfo& f = ctx.fasteners[k];
  auto add_tools = [&](const std::vector<ToolOption>& tools) {
    for (const auto& o : tools) {
      Aabb reach = reach_bounds(o);
      for (std::size_t q = 0; q < ctx.names.size(); ++q)
        if (static_cast<int>(q) != o.owner && ctx.cache->box(static_cast<int>(q)).overlaps(reach)) out.push_back(static_cast<int>(q));
    }
  };
  for (const auto& d : f.dirs) {
    out.insert(out.end(), d.path.begin(), d.path.end());
    add_tools(d.tools);
  }
  for (int g : f.depends) {
    out.push_back(g);
    int gi = ctx.fastener_of[g];
    if (gi >= 0 && !ctx.fasteners[gi].dirs.empty()) add_tools(ctx.fasteners[gi].dirs.front().tools);
  }
  for (const auto& g : ctx.fasteners)
    if (contains(g.depends, f.part)) out.push_back(g.part);
  out = sorted_unique(out);
  ctx.placement_parts_made[k] = 1;
  return out;
}

// Fastener k, or nullptr with res.why_not saying there is none.
const FastenerInfo* fastener_k(const Context& ctx, int k, ndbg::FastenerPlacement& res) {
  if (k < 0 || k >= static_cast<int>(ctx.fasteners.size())) {
    res.why_not = "no fastener #" + std::to_string(k);
    return nullptr;
  }
  return &ctx.fasteners[k];
}

// place_fastener's answer, computed.
ndbg::FastenerPlacement place_fastener_now(const Context& ctx, int k, const ndbg::PartSet& S) {
  ndbg::FastenerPlacement res;
  const FastenerInfo* fk = fastener_k(ctx, k, res);
  if (!fk) return res;
  const FastenerInfo& f = *fk;
  std::vector<char> in_s = membership(ctx.names.size(), S);
  // Fasteners that go in after this one (its nut) are not there yet, whatever S says; the ones it goes
  // in after (its bolt) must be.
  for (const auto& g : ctx.fasteners)
    if (in_s[g.part] && contains(g.depends, f.part)) in_s[g.part] = 0;
  for (int g : f.depends)
    if (!in_s[g]) {
      res.why_not = ctx.names[f.part] + " goes in after " + ctx.names[g] + ", which is not in place";
      return res;
    }
  return first_direction(ctx, f, in_s, false);
}

}  // namespace

// Hooks::place_fastener (docs/constraints.md, "Placement"), memoised by the parts of S near the fastener.
ndbg::FastenerPlacement place_fastener(const Context& ctx, int k, const ndbg::PartSet& S) {
  if (!ctx.final || k < 0 || k >= static_cast<int>(ctx.fasteners.size())) return place_fastener_now(ctx, k, S);
  std::vector<int> key;
  for (int p : placement_parts(ctx, k))
    if (std::binary_search(S.begin(), S.end(), p)) key.push_back(p);
  auto memo = ctx.placements.find({k, key});
  if (memo != ctx.placements.end()) return memo->second;
  take_from_worker(ctx, k);
  for (int g : ctx.fasteners[k].depends)   // hold_heads tests its bolts' tools
    if (ctx.fastener_of[g] >= 0) take_from_worker(ctx, ctx.fastener_of[g]);
  ndbg::FastenerPlacement r = place_fastener_now(ctx, k, S);
  ctx.placements.emplace(std::make_pair(k, std::move(key)), r);
  return r;
}

// Hooks::place_fastener_early: a fastener that is not driven (nut, washer, pin, dowel) into S before the
// rest of what it fastens and before the fasteners it goes in after: the direction is allowed and the path
// is clear; no tool (it is held by its seat; its bolt is driven into it later).
ndbg::FastenerPlacement place_fastener_early(const Context& ctx, int k, const ndbg::PartSet& S) {
  ndbg::FastenerPlacement res;
  const FastenerInfo* fk = fastener_k(ctx, k, res);
  if (!fk) return res;
  const FastenerInfo& f = *fk;
  if (f.driven) {
    res.why_not = ctx.names[f.part] + " is driven (a screw or bolt): it goes in after all it fastens";
    return res;
  }
  std::vector<char> in_s = membership(ctx.names.size(), S);
  for (const auto& g : ctx.fasteners)
    if (contains(g.depends, f.part) || contains(f.depends, g.part)) in_s[g.part] = 0;
  return first_direction(ctx, f, in_s, true);
}

// The `after` order is a preference: a nut or washer that cannot go in after its bolt even among only the
// parts of that joint (its seat covers it, its wrench cannot reach it), but can go in before it with the
// bolt then driven into it, goes in before its bolt (a warning says why).
void nuts_before_bolts(Builder& B) {
  auto& ctx = *B.ctx;
  for (std::size_t k = 0; k < ctx.fasteners.size(); ++k) {
    FastenerInfo& f = ctx.fasteners[k];
    if (!f.shape.ring || f.shape.has_head) continue;
    for (int g : std::vector<int>(f.depends)) {
      FastenerInfo& gf = *B.info_of(g);
      if (!gf.shape.has_head) continue;
      std::vector<int> joint = f.fastens;
      joint.insert(joint.end(), gf.fastens.begin(), gf.fastens.end());
      joint.insert(joint.end(), gf.depends.begin(), gf.depends.end());
      joint.push_back(f.part);
      joint.push_back(g);
      joint = sorted_unique(joint);
      ndbg::FastenerPlacement after = place_fastener(ctx, static_cast<int>(k), joint);
      if (after.ok) continue;
      f.depends.erase(std::find(f.depends.begin(), f.depends.end(), g));
      gf.depends = sorted_unique([&] { auto v = gf.depends; v.push_back(f.part); return v; }());
      f.before_bolt = true;
      const std::vector<int> bolt_fastens = gf.fastens;   // the bolt then clamps what its nut holds too
      gf.fastens = sorted_unique([&] { auto v = gf.fastens; v.insert(v.end(), f.fastens.begin(), f.fastens.end()); return v; }());
      set_targets(f);
      set_targets(gf);
      ndbg::FastenerPlacement before = place_fastener(ctx, static_cast<int>(k), joint);
      ndbg::FastenerPlacement bolt = place_fastener(ctx, ctx.fastener_of[g], joint);
      if (before.ok && bolt.ok) {
        std::string w = ctx.names[f.part] + " goes in before its bolt " + ctx.names[g] + " (held by its seat, no tool of its own; the bolt is driven into it): after the bolt, " + after.why_not;
        B.warnings.push_back("fastener \"" + ctx.names[f.part] + "\": " + w);
        f.why += "; " + w;
        continue;
      }
      f.depends = sorted_unique([&] { auto v = f.depends; v.push_back(g); return v; }());
      gf.depends.erase(std::find(gf.depends.begin(), gf.depends.end(), f.part));
      gf.fastens = bolt_fastens;
      f.before_bolt = false;
      set_targets(f);
      set_targets(gf);
    }
  }
}

// A driven fastener whose matched (not declared) tools reach it at no end even when only the parts of its
// joint are there (what it fastens, what it goes in after, itself) cannot be reached in any order: rather
// than lock the product, it is driven by hand (FastenerInfo::by_hand), with a warning naming the tools
// and what obstructs them. Its path must still be clear in the joint; a declared tool is never waived.
void hand_driven(Builder& B) {
  auto& ctx = *B.ctx;
  for (std::size_t k = 0; k < ctx.fasteners.size(); ++k) {
    FastenerInfo& f = ctx.fasteners[k];
    const FastenerDecl* d = B.declared(f.part);
    if (!f.driven || f.tools.empty() || (d && !d->tool.empty()) || B.tool_for_fastener.count(f.part)) continue;
    std::vector<int> joint = f.fastens;
    joint.insert(joint.end(), f.depends.begin(), f.depends.end());
    joint.push_back(f.part);
    joint = sorted_unique(joint);
    const ndbg::FastenerPlacement with_tool = place_fastener(ctx, static_cast<int>(k), joint);
    if (with_tool.ok) continue;
    std::vector<char> in_s = membership(ctx.names.size(), joint);
    for (const auto& g : ctx.fasteners)
      if (contains(g.depends, f.part)) in_s[g.part] = 0;
    if (!first_direction(ctx, f, in_s, true).ok) continue;   // its path is blocked: a real lock
    f.by_hand = true;
    std::string w = "no tool of the library reaches " + ctx.names[f.part] + " even with only " + join_names(joint, ctx.names) +
                    " in place (" + with_tool.why_not + "): driven by hand";
    B.warnings.push_back("fastener \"" + ctx.names[f.part] + "\": " + w);
    f.why += "; " + w;
  }
}

}  // namespace asmplan::constraints::detail
