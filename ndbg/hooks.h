// Constraints folded into the directional blocking graphs of a subassembly S (paper, 8): each one adds
// arcs to the DBGs of S or removes candidate directions, so the partition search never generates and tests.
// The constraints stage fills a Hooks; ndbg/ honours it. Part sets are sorted vectors of part ids.
#pragma once
#include "core/geometry.h"
#include "core/part_set.h"
#include <atomic>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace asmplan::ndbg {

using PartSet = asmplan::PartSet;   // core/part_set.h

// Bind `parts` with arcs both ways in every DBG of S, so no partition of S splits them (8.2, 8.4).
struct Binding {
  PartSet parts;
  std::string reason;   // goes into plan.json `locked` when the binding leaves S unsplittable
};

// A fastener (8.4): added as soon as its fastened parts are first brought together (a preference: see
// Hooks::place_fastener_early for the fallback).
struct FastenerSpec {
  int part = -1;        // the fastener's part id
  PartSet fastens;      // the fastened parts
  PartSet after;        // fasteners that go in before this one (a nut's bolt, a washer under a head):
                        // place them first; empty: no order among fasteners
  bool early = false;   // may go in before all its fastened parts meet, when that order cannot be met
                        // (a nut, washer or pin: Hooks::place_fastener_early); a driven screw may not
  int with = -1;        // a washer: the fastener (part id) it lies under, placed right after it
};

// The answer of Hooks::place_fastener: can the fastener be placed into S, which holds its fastened parts?
struct FastenerPlacement {
  bool ok = false;
  Vec3 insert_direction = Vec3::Zero();   // when ok: unit insertion direction of the fastener
  std::vector<std::string> tools;         // when ok: the tools the step uses
  std::string why_not;                    // when not ok: what obstructs (tool or path), naming parts
};

// A declared post-tool use (8.2): the operation that first joins all of `targets` uses `tool` (Step::tools).
// Its access is already folded into Hooks::bindings; this is for recording the tool on the step.
struct ToolUse {
  std::string tool;
  PartSet targets;
};

// A required subassembly (8.4), for labelling its node of the assembly tree (TreeNode::label); bindings()
// already keeps it whole while S strictly contains it.
struct RequiredGroup {
  std::string name;
  PartSet parts;
};

struct Hooks {
  // Bindings for S: tool access of declared tool uses whose target set T ⊆ S and F(S) is false (8.2);
  // required subassemblies S_R ⊊ S (8.4). Empty function: none.
  std::function<std::vector<Binding>(const PartSet& S)> bindings;
  // Insertion directions the user's rules allow (removal is the opposite). Empty function: all.
  std::function<bool(const Vec3& insert_direction)> allowed_insertion;
  // Fasteners; partitioning works on S \ F, binding the fastened parts of each fastener that
  // place_fastener says cannot be placed into S (8.4).
  std::vector<FastenerSpec> fasteners;
  // Index k into `fasteners`. Empty function: every fastener can be placed along any free direction.
  std::function<FastenerPlacement(int k, const PartSet& S)> place_fastener;
  // The fallback when "right after its fastened parts meet" cannot be met (8.4 makes it a preference):
  // can fastener k go in early, into S holding only some of its fastened parts and not the fasteners it
  // goes in after (a nut in its seat before the bolt, a dowel into one part)? Path and direction only:
  // such a fastener is held by its seat, no tool drives it. Empty function, or not ok: it cannot.
  std::function<FastenerPlacement(int k, const PartSet& S)> place_fastener_early;
  // Computes ahead, on the calling thread while another one plans, what place_fastener will first be asked
  // (each fastener into the whole product), until done or `stop`; the answers do not change. Empty: nothing.
  std::function<void(const std::atomic<bool>& stop)> warm;
  int base_part = -1;                             // stays in the base side of every operation
  std::vector<std::pair<int, int>> precedence;    // (a, b): a is assembled before b
  bool linear_only = false;                       // every operation moves one part (or one joined unit)
  bool connected = true;                          // every subassembly connected in G_C (8.1)
  bool disconnected_said = false;                 // the caller already warned that the product is in pieces
  std::vector<ToolUse> tool_uses;                 // declared tool uses (non-fastener targets); empty: none
  std::vector<RequiredGroup> required;           // required subassemblies; empty: none
};

}  // namespace asmplan::ndbg
