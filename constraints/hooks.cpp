// make_hooks (paper, section 8): the stages in order over one Builder, what they found for the plan, and
// the hooks that fold the constraints into the DBGs (bindings, fasteners' placements, warm-up).
#include "constraints/internal.h"

#include <stdexcept>

namespace asmplan::constraints::detail {
namespace {

// FastenerUse::why gets the order and the insertions; ConstraintsInfo the fasteners, the insertion
// interferences and the warnings; the hooks the fasteners and required subassemblies.
void record(Builder& B, ndbg::Hooks& hooks, ConstraintsInfo* info) {
  auto& ctx = *B.ctx;
  std::vector<Interference> insertions;
  for (auto& f : ctx.fasteners) {
    if (!f.depends.empty()) f.why += "; goes in after " + join_names(f.depends, ctx.names);
    for (int g : f.depends) {
      const FastenerInfo& gf = ctx.fasteners[ctx.fastener_of[g]];
      if (f.shape.ring && !f.shape.has_head && gf.shape.has_head && !gf.tools.empty())
        f.why += ", holding the head of " + ctx.names[g] + " with " + gf.tools.front()->name;
    }
    for (int j : f.inserted)
      for (const auto& x : B.contacts.interferences)
        if ((x.a == f.part && x.b == j) || (x.b == f.part && x.a == j)) {
          f.why += "; inserted into " + ctx.names[j] + " (interference " + fmt("%.4g", snap(x.depth)) +
                   " mm: threading or pressing along its axis, not joined)";
          if (f.part < j || ctx.fastener_of[j] < 0) insertions.push_back(x);
          break;
        }
  }
  std::sort(insertions.begin(), insertions.end(), [](const Interference& x, const Interference& y) {
    return std::tie(x.a, x.b) < std::tie(y.a, y.b);
  });
  insertions.erase(std::unique(insertions.begin(), insertions.end(), [](const Interference& x, const Interference& y) {
    return x.a == y.a && x.b == y.b;
  }), insertions.end());
  if (info) {
    info->fasteners.clear();
    for (const auto& f : ctx.fasteners) {
      FastenerUse u;
      u.name = ctx.names[f.part];
      for (int p : f.fastens) u.fastens.push_back(ctx.names[p]);
      u.found_by = f.found_by;
      u.tool = f.tools.empty() || f.before_bolt || f.by_hand ? "" : f.tools.front()->name + (f.generic_tool ? " (head not recognised)" : "");
      u.why = f.why;
      info->fasteners.push_back(u);
    }
    info->warnings = B.warnings;
    info->insertions = insertions;
  }
  // `early` (and the planner's last resort, ordinary part): nuts, washers and pins, which need no driving
  // tool; a driven screw or bolt (driven_fasteners) goes in after all it fastens or not at all.
  for (const auto& f : ctx.fasteners) hooks.fasteners.push_back({f.part, f.fastens, f.depends, !f.driven, f.under});
  hooks.required = ctx.required;
}

// Hooks::bindings: required subassemblies strictly inside S, declared tool uses obstructed in S.
std::vector<ndbg::Binding> bindings(const Context& ctx, const ndbg::PartSet& S) {
  std::vector<ndbg::Binding> out;
  std::vector<int> s = sorted_unique(S);
  auto subset = [&](const std::vector<int>& t) { return std::includes(s.begin(), s.end(), t.begin(), t.end()); };
  for (const auto& r : ctx.required)
    if (s.size() > r.parts.size() && subset(r.parts))
      out.push_back({r.parts, "required subassembly \"" + r.name + "\" (" + join_names(r.parts, ctx.names) + ")"});
  if (ctx.uses.empty()) return out;
  std::vector<char> in_s = membership(ctx.names.size(), s);
  for (const auto& u : ctx.uses) {
    if (!subset(u.targets)) continue;
    std::vector<int> obstructing;
    if (feasible(u.option, in_s, membership(ctx.names.size(), u.targets), &obstructing)) continue;
    out.push_back({u.targets, "tool " + u.tool->name + " on " + join_names(u.targets, ctx.names) +
                                  " is obstructed by " + join_names(obstructing, ctx.names)});
  }
  return out;
}

// The hooks' functions, on the finished Context; then the fasteners' memo and warm-up.
void install_hooks(const std::shared_ptr<Context>& built, ndbg::Hooks& hooks) {
  std::shared_ptr<const Context> ctx = built;
  if (!ctx->allowed.empty())
    hooks.allowed_insertion = [ctx](const Vec3& d) { return direction_allowed(d, ctx->allowed, ctx->allowed_angle_deg); };
  if (!ctx->required.empty() || !ctx->uses.empty())
    hooks.bindings = [ctx](const ndbg::PartSet& S) { return bindings(*ctx, S); };
  hooks.place_fastener = [ctx](int k, const ndbg::PartSet& S) { return place_fastener(*ctx, k, S); };
  hooks.place_fastener_early = [ctx](int k, const ndbg::PartSet& S) { return place_fastener_early(*ctx, k, S); };
  built->final = true;
  if (!ctx->fasteners.empty()) {
    built->warm = ClaimSlots(ctx->fasteners.size());
    hooks.warm = [ctx](const std::atomic<bool>& stop) { warm_placements(*ctx, stop); };
  }
}

}  // namespace

}  // namespace asmplan::constraints::detail

namespace asmplan::constraints {

using namespace detail;

// make_hooks runs in stages over one Builder: the user rules; the fastener candidates (declared, by name,
// by shape); their order, fastened parts and insertion interferences; the fasteners planned as ordinary
// parts after all; the tools; the order of nuts that must precede their bolts; the hooks themselves.
// Geometry is evaluated once per fastener path and once per (tool pose, angle, part), on first need, so a
// query for a subassembly S is set arithmetic over memoised answers (8.2).
ndbg::Hooks make_hooks(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSet& contacts,
                       const ToolLibrary& library, ConstraintsInfo* info, const ConstraintOptions& opt) {
  if (meshes.size() != a.parts.size())
    throw InputError(std::string(kMeshStoreFile) + ": holds " + std::to_string(meshes.size()) + " meshes for " +
                     std::to_string(a.parts.size()) + " parts of " + kAssemblyFile);
  if (opt.shapes && (opt.shapes->analysed.size() != meshes.size() || opt.shapes->volume.size() != meshes.size()))
    throw std::logic_error("make_hooks: ConstraintOptions::shapes is for another product");
  Builder B(a, meshes, contacts, library, opt);
  ndbg::Hooks hooks;
  contact_graph(B);
  user_rules(B, hooks);
  required_subassemblies(B);
  hooks.disconnected_said = B.disconnected_said;   // one "not connected" warning, the one with the gap
  find_fasteners(B);
  for (int round = 0; round <= B.n; ++round) {   // each round demotes a fastener or ends
    fastener_infos(B);
    fastener_order(B);
    fastened_parts(B);
    drop_fastening_nothing(B);
    if (!insertions_and_demotions(B)) break;
  }
  driven_fasteners(B);
  declared_tool_uses(B, hooks);
  fastener_tools(B);
  nuts_before_bolts(B);
  hand_driven(B);
  record(B, hooks, info);
  install_hooks(B.ctx, hooks);
  return hooks;
}

ndbg::Hooks make_hooks(const Assembly& a, const std::vector<Mesh>& meshes, const ContactSet& contacts,
                       const ToolLibrary& tools, std::vector<FastenerUse>* fasteners_out) {
  ConstraintsInfo info;
  ndbg::Hooks h = make_hooks(a, meshes, contacts, tools, &info);
  if (fasteners_out) *fasteners_out = info.fasteners;
  return h;
}

}  // namespace asmplan::constraints
