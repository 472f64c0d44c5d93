// The tool library (paper, section 8.2): parametric families of assembly post-tools (screwdrivers, hex keys,
// wrenches, pliers, rivet and spot-weld guns, hands, grippers) x standard sizes, each concrete tool with its
// geometry as FCL primitives in a tool frame and the way it engages its target. docs/tool-library.md.
#pragma once
#include "core/geometry.h"
#include <string>
#include <vector>

namespace asmplan::constraints {

// One primitive of a tool's geometry, in the tool frame (see ToolLibrary), millimetres.
struct ToolPrimitive {
  std::string shape;             // "cylinder" | "capsule" | "box"
  double radius = 0;             // cylinder, capsule
  Vec3 from = Vec3::Zero();      // cylinder, capsule: the axis end points (capsule: centres of the caps)
  Vec3 to = Vec3::Zero();
  Vec3 min = Vec3::Zero();       // box: corners, axis-aligned in the tool frame
  Vec3 max = Vec3::Zero();
};

// How a tool engages its target.
struct Engagement {
  std::string mode;              // "recess" (bit in the head), "envelop" (socket over the head), "jaw"
                                 // (open-end wrench), "grip" (pliers, hand, gripper), "press" (rivet gun),
                                 // "clamp" (spot-weld gun: both sides of the joint)
  Vec3 axis = Vec3::UnitZ();     // approach axis in the tool frame (always +z: the frame is built so)
  double depth = 0;              // how far the tool reaches below z = 0 into or around the target, mm
  double clearance = 0;          // extra free space the tool needs around its geometry, mm
  double swing_deg = 0;          // the turn the tool must be free over (wrench, hex key); 0: one pose
  std::vector<Vec3> approach = {Vec3::UnitZ()};  // ways in, in the tool frame: the tool arrives at its pose
                                 // by translating along -u from infinity for one of these u ("z": along
                                 // its axis; "x": sideways, from the lever side, like an open-end wrench)
};

// A concrete tool: one size of one family.
struct Tool {
  std::string name;              // e.g. "hex-key-3", unique in the library
  std::string family;            // e.g. "hex_key"
  std::string title;             // human-readable family description
  std::vector<std::string> drives;   // head types it drives: "hex_socket", "hex", "phillips", ...
  std::vector<double> fits;      // nominal fastener sizes (thread or shank diameter, mm) it fits exactly
  double fits_min = 0, fits_max = -1;  // or a range of sizes it fits (max < min: no range)
  Engagement engage;
  std::vector<ToolPrimitive> geometry;
  Aabb box;                      // bounds of the geometry in the tool frame
};

// Tool frame: origin at the engagement point (the centre of the target's exposed end face, on its axis);
// +z points away from the target along the approach axis; +x is the lever direction at swing angle 0.
struct ToolLibrary {
  std::string source;            // file name or "built-in"
  std::vector<std::string> families;   // in file order: the matching preference
  std::vector<Tool> tools;       // in file order (family by family, size rows in order)

  // The tool called `name`, or nullptr.
  const Tool* find(const std::string& name) const;
};

// The head types the library and the manifest understand (FastenerDecl::head).
const std::vector<std::string>& known_head_types();

// Parses a library document (format "asmplan-tool-library", version 1); `source` names it in errors.
// Throws InputError naming the source, the JSON path and the value on any defect: unknown shape, bad
// expression, unknown parameter, duplicate tool name, a family without sizes or geometry.
ToolLibrary parse_tool_library(const std::string& text, const std::string& source);
ToolLibrary load_tool_library(const std::string& path);
// The library shipped in the repository (tools/tool-library.json), embedded at build time.
const ToolLibrary& builtin_tool_library();

// Evaluates an arithmetic expression (+ - * /, parentheses, unary minus, numbers, parameter names) over
// `params`. Throws InputError naming `where` and the expression on a syntax error or an unknown name.
double eval_expression(const std::string& expr, const std::vector<std::pair<std::string, double>>& params,
                       const std::string& where);

// Tools that drive `head` and fit a fastener of nominal size `size` (mm), best first: one per family in
// family order, each the size row whose `fits` is nearest to `size` (within 12 %), or else one whose
// range holds it. size <= 0 (unknown) matches nothing but ranged tools (hands, grippers, pliers).
std::vector<const Tool*> match_tools(const ToolLibrary& lib, const std::string& head, double size);

}  // namespace asmplan::constraints
