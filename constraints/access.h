// The tool-access predicate of the constraints stage (paper, 8.2), on FCL: the parts that a tool placed on
// its target collides with. Answers per pose and part are memoised (ToolProbe), so a query for a
// subassembly S is set arithmetic over them (the amortisation of section 8.2). Fastener paths use the plan stage's exact sweep
// (geom/sweep.h). FCL stays inside access.cpp.
#pragma once
#include "tools/tool_library.h"
#include "core/mesh.h"
#include <memory>
#include <vector>

namespace asmplan::constraints {

struct GeometryCacheImpl;

// One box tree per part over its triangles (geom/tri_tree.h), built on first use by whichever thread
// asks first (constraints.cpp warms the tool checks on a second thread); the meshes must outlive the cache.
class GeometryCache {
 public:
  explicit GeometryCache(const std::vector<Mesh>& meshes);
  ~GeometryCache();
  GeometryCache(const GeometryCache&) = delete;
  GeometryCache& operator=(const GeometryCache&) = delete;
  const std::vector<Mesh>& meshes() const;
  const Aabb& box(int part) const;
  Aabb product_box() const;
  GeometryCacheImpl& impl() { return *impl_; }

 private:
  std::unique_ptr<GeometryCacheImpl> impl_;
};

// A tool placed in the product frame: its frame's origin, its +z axis (away from the target) and the
// +x (lever) direction at swing angle 0.
struct ToolPose {
  Vec3 origin = Vec3::Zero();
  Vec3 z = Vec3::UnitZ();
  Vec3 x = Vec3::UnitX();
  // The pose turned by `deg` degrees about z.
  ToolPose turned(double deg) const;
};

// The parts among `candidates` that `tool` at `pose` collides with: any primitive, grown by
// `margin` + the tool's clearance, overlapping a part's mesh (FCL collide on the grown primitive, i.e.
// distance < margin: touching counts as a collision).
std::vector<int> tool_blockers(GeometryCache& cache, const Tool& tool, const ToolPose& pose, double margin,
                               const std::vector<int>& candidates);

// The poses of a tool turning about its axis: pose.turned(a * step_deg) for a = 0 .. angles - 1.
std::vector<ToolPose> swing_poses(const ToolPose& pose, int angles, double step_deg);

struct ToolProbeImpl;

// A tool at a list of poses (its swing angles), asked part by part whether it collides with a part at a
// pose (tool_blockers' test), every answer memoised: a query for a subassembly S tests only the parts it
// needs, in the order it needs them, and none twice. The candidates are the only parts it is asked about.
class ToolProbe {
 public:
  ToolProbe(GeometryCache& cache, const Tool& tool, const std::vector<ToolPose>& poses, double margin,
            std::vector<int> candidates);
  ~ToolProbe();
  ToolProbe(ToolProbe&&) noexcept;
  ToolProbe& operator=(ToolProbe&&) noexcept;
  int poses() const;
  const std::vector<int>& candidates() const;
  // Does the tool at pose a collide with candidates()[c]?
  bool hits(int a, std::size_t c);
  // hits(a, c) if already known: 1 or 0; -1 when not tested yet.
  int known(int a, std::size_t c) const;
  // The candidates the tool at pose a collides with, sorted: tool_blockers' answer.
  std::vector<int> blockers(int a);
  long tests() const;   // (pose, part) pairs tested so far

 private:
  std::unique_ptr<ToolProbeImpl> impl_;
};

// tool_blockers at the swing angles 0, step_deg, ..., (angles - 1) step_deg about the pose's z axis, one
// set per angle: the same sets, computed part by part so that the triangle a primitive touched at one angle
// is tried first at the next.
std::vector<std::vector<int>> tool_blockers_turning(GeometryCache& cache, const Tool& tool, const ToolPose& pose,
                                                    double margin, const std::vector<int>& candidates, int angles,
                                                    double step_deg);

// The axis-aligned bounds of `tool` at `pose`, its primitives grown by `margin` + its clearance: no part
// outside them can be among its blockers.
Aabb tool_bounds(const Tool& tool, const ToolPose& pose, double margin);

// The space `tool` sweeps on its way in along -u (u in the tool frame, unit) from `length` mm away: each
// primitive extended along u (a cylinder or capsule on an axis parallel to u exactly, anything else as its
// box in the tool frame extended along u: conservative at the corners). A tool on its own.
Tool approach_envelope(const Tool& tool, const Vec3& u, double length);

// True if the tool's geometry is a solid of revolution about its z axis (cylinders and capsules on the
// axis): one swing angle then stands for all.
bool tool_is_axisymmetric(const Tool& tool);

}  // namespace asmplan::constraints
