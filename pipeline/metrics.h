// Design-for-assembly (DFA) metrics of a plan and the suggestions derived from them, in the spirit of
// Boothroyd-Dewhurst and of Archimedes' reports; the paper (section 1) names DFA feedback as assembly
// planning's most valuable application. Pure functions of assembly.json, contacts.json and plan.json.
#pragma once
#include "core/assembly.h"
#include "core/contact_set.h"
#include "core/plan.h"

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace asmplan {

// Two directions count as the same when they are within this angle (degrees): plan directions come from
// arrangement vertices and may sit a hair off the axes.
constexpr double kSameDirectionDeg = 5.0;

struct DfaMetrics {
  int parts = 0;
  int fasteners = 0;                 // declared (assembly.json) or detected (plan.json) fasteners
  double fastener_ratio = 0;         // fasteners / parts
  int operations = 0;                // plan steps
  int distinct_directions = 0;       // clusters of insertion directions (kSameDirectionDeg)
  std::vector<Vec3> directions;      // one representative per cluster, in order of first use
  int reorientations = 0;            // consecutive steps whose directions differ
  double top_down_share = 0;         // share of steps inserted along -up (0 when there are no steps)
  int top_down_steps = 0;
  std::vector<std::string> tools;    // distinct tools, in order of first use
  int tool_changes = 0;              // changes of the tool in hand along the sequence
  int nonlinear_steps = 0;           // steps whose moving side has more than one part
  int motion_steps = 0;              // steps that are not one translation (issue 12): rotation_steps + path_steps
  int rotation_steps = 0;            // motion "rotation": a turn, then a straight leg
  int path_steps = 0;                // motion "path": two legs or a general path
  int tree_depth = 0;                // longest root-to-leaf path of the assembly tree, in operations
  bool stack_assembly = false;       // complete plan with every step along one direction
  int locked_groups = 0;              // groups proven locked (not a limit's cut, not a joined unit)
  int unsplit_groups = 0;            // groups a budget or the time limit left unsplit (cut_by_limit)
  int joined_units = 0;              // units the interference policy "join" made of several parts
  int interferences = 0;
  int held_steps = 0;                // steps whose subassembly needs holding (Step::stable false, issue 14)
  std::vector<std::string> held_parts;   // distinct parts in the steps' `hold`, in order of first use
  int main_direction = -1;           // index into `directions` of the most used one; -1 without steps
};

// A finding an engineer can act on. `kind` is one of "odd_direction", "tool_change_fastener",
// "locked_group", "search_limit" (a group a limit left unsplit), "interference".
struct Suggestion {
  std::string kind;
  std::vector<std::string> parts;    // the parts it is about
  int step = 0;                      // plan step concerned, 0 if none
  std::string message;               // one sentence, plain text
  std::vector<std::string> blockers; // odd_direction: what blocks it along the main direction
  std::string blockers_source;       // "extended" (asmplan-plan --blocking) | "infinitesimal" (contacts)
  std::vector<std::string> contacts; // locked_group: "A-B: face n=(x,y,z)" for each contact inside the group
};

// plan.json's locked groups, each listed once: a group equal to or inside another (a unit the interference
// policy joined, inside the group it locks) is listed under it, its reason added; each reason's clauses
// ("; "-separated) once.
std::vector<Locked> distinct_locked(const Plan& p);
// A locked group that a budget or the time limit left unsplit (not proven locked): its reason says the
// search stopped (a group the replay rejected, docs/blocking-rule.md, is a finding, not a limit).
bool cut_by_limit(const Plan& p, const Locked& l);
// A unit the interference policy "join" made (ndbg/planner.cpp unsplit_leaf): planned as one rigid part.
bool joined_unit(const Locked& l);
// The parts the plan did not take apart: those of each unsplit group of several parts (locked, cut by a
// limit, rejected by the replay), not those of joined units; sorted.
std::vector<std::string> unsplit_parts(const Plan& p);
// The plan's search hit the stage's time limit (plan.json "limits" holds "time limit").
bool stopped_by_time_limit(const Plan& p);
// The first of plan.json's limits that is a budget or the time limit (not "replay"); null: none.
const SearchLimit* first_budget_limit(const Plan& p);
// The "search_limit" suggestion of a group cut_by_limit(): raise --time-limit (or the budget), no redesign.
Suggestion limit_suggestion(const Locked& l);

// Blocking relation along one direction, as `asmplan-plan OUT --blocking` prints it: (A, B) means that
// translating A alone along the direction hits B.
using BlockingLinks = std::vector<std::pair<std::string, std::string>>;

// The tools of `need` not in `in_hand` (a tool change each), each once; none when nothing is in hand yet.
std::vector<std::string> new_tools(const std::vector<std::string>& in_hand, const std::vector<std::string>& need);
// The tools a step uses: its own `tools`, else the tool plan.json records for the fastener it places.
std::vector<std::string> step_tools(const Step& s, const Plan& p);

bool same_direction(const Vec3& a, const Vec3& b, double deg = kSameDirectionDeg);
int tree_depth(const TreeNode& n);
// "-Z", "+X" for directions within kSameDirectionDeg of an axis, else "(0.707, 0, -0.707)".
std::string direction_label(const Vec3& d);

DfaMetrics compute_metrics(const Assembly& a, const ContactSet& c, const Plan& p);

// The infinitesimal blocking relation along `d` from the contacts: (A, B) when a contact normal n of the
// pair has n . d < -eps (B blocks A from moving along d; paper, 4.3).
BlockingLinks infinitesimal_blocking(const ContactSet& c, const Vec3& d);

// Suggestions. `main_blocking` is the blocking relation along the removal direction of the main insertion
// direction (-directions[main_direction]); when absent, the infinitesimal relation is used and said so.
// Part elimination is the DFA's minimum-part test (pipeline/dfa.h), which the report merges into the one
// suggestions list. A plan stopped by a limit ("partial") gets only search_limit and interference items.
std::vector<Suggestion> compute_suggestions(const Assembly& a, const ContactSet& c, const Plan& p,
                                            const DfaMetrics& m, const std::optional<BlockingLinks>& main_blocking);

}  // namespace asmplan
