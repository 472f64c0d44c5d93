// What each picture shows, as plain data with no OpenGL: the camera (an orthographic three-quarter view
// from the up side), the parts with their displacements, the insertion arrows and tool glyphs. Step
// pictures follow the plan's linear order of operations, the exploded view its assembly tree (paper,
// section 2: each inner node is the union of a base and a moving subassembly built by one step).
#pragma once
#include "core/plan_check.h"
#include "core/assembly.h"
#include "core/mesh.h"
#include "core/plan.h"

#include <map>
#include <string>
#include <utility>
#include <vector>

namespace asmplan::render {

// Orthographic camera. Screen coordinates of a world point p: x = (p - center)·right, y = (p - center)·up,
// depth = (p - center)·eye (larger is nearer the viewer). right = up × eye, so (right, up, eye) is a
// right-handed orthonormal frame.
struct Camera {
  Vec3 eye = Vec3::UnitZ();     // unit, from the scene towards the viewer
  Vec3 up = Vec3::UnitY();      // unit, screen up
  Vec3 right = Vec3::UnitX();   // unit, screen right
  Vec3 center = Vec3::Zero();   // world point at the centre of the viewport, mm
  double half_height = 1;       // half the visible height, mm (the width follows from the aspect)
  double half_depth = 1;        // every point drawn lies within this distance of center along eye, mm
};

// The viewing direction at azimuth/elevation (degrees) about the product's up axis: azimuth 0 looks from
// the "front" (the side facing −(up × R), R the world axis most perpendicular to up), positive azimuth
// turns towards R; positive elevation looks down from the up side. Screen up is the projection of up.
Camera view_direction(const Vec3& world_up, double azimuth_deg, double elevation_deg);
// The default camera direction: a three-quarter view from the up side (azimuth 40°, elevation 30°).
Camera default_view(const Vec3& world_up);
// Candidates for --best-view: the default first, then the other quadrants and the views from below.
std::vector<Camera> candidate_views(const Vec3& world_up);

enum class Role : std::uint8_t {
  Built,     // part of the subassembly built so far (neutral shading)
  Fastener,  // a fastener already in place (a darker neutral)
  Moving,    // the moving subassembly of the step (highlight colour)
  Arrow,     // insertion arrow
  Tool,      // tool glyph
  Clamp,     // a clamp holding a part that must be held (issue 14): a plain bar
  Ghost,     // the moving subassembly at an intermediate pose of its path (issue 12)
  Path,      // a piece of a path's polyline or of a turn's arc arrow (a plain bar in the arrow colour)
};

struct Item {
  int part = 0;                  // index into Assembly::parts and the mesh store
  Vec3 offset = Vec3::Zero();    // displacement from the assembled placement, mm
  Role role = Role::Built;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();   // about the origin, before `offset`
};

// An arrow (shaft from `from` to the head whose tip is `to`), a clamp bar (from `from` to `to`) or a tool glyph (a shaft from `to` back to
// `from` that ends in a thicker handle at `from`), drawn over the parts so that it is never hidden.
struct Glyph {
  Role role = Role::Arrow;       // Arrow, Tool or Clamp
  Vec3 from = Vec3::Zero();
  Vec3 to = Vec3::Zero();
  double radius = 1;             // shaft radius, mm
};

// One picture. Slots identify what a pixel shows in the ID buffer: 0 is the background, 1 + i is
// items[i], 1 + items.size() + g is glyphs[g].
struct Shot {
  std::string name;                    // "step-001", "exploded", "assembled"
  std::vector<Item> items;
  std::vector<Glyph> glyphs;
  std::vector<std::string> caption;    // lines, top to bottom (UTF-8)
  Camera camera;
  int step = 0;                        // 1-based plan step, 0 for the product views
  Vec3 insert_direction = Vec3::Zero();
};

// The product's meshes with per-direction extents cached (min and max of v·dir over each part's vertices).
class Geometry {
 public:
  Geometry(const Assembly& a, const std::vector<Mesh>& meshes);
  const Assembly& assembly() const { return *a_; }
  const std::vector<Mesh>& meshes() const { return *meshes_; }
  const Aabb& box() const { return box_; }            // of the whole product, assembled
  const Aabb& part_box(int part) const { return part_boxes_[static_cast<std::size_t>(part)]; }  // from the mesh
  double diagonal() const { return diag_; }           // > 0 even for an empty or flat product
  std::pair<double, double> extent(int part, const Vec3& dir) const;

 private:
  const Assembly* a_;
  const std::vector<Mesh>* meshes_;
  Aabb box_;
  std::vector<Aabb> part_boxes_;
  double diag_ = 1;
  mutable std::map<std::array<double, 3>, std::vector<std::pair<double, double>>> cache_;
};

// The clamps of a step whose subassembly needs holding (Step::hold, docs/stability.md): a C of three bars
// around each held part's box (at its offset in `shot`), across the up axis, and a caption line naming them.
void add_clamp_glyphs(const Geometry& g, const Step& s, Shot& shot);


// The items of `fixed` that lie across the path of `moving` along d: their boxes' extents across d overlap.
std::vector<Item> in_path(const Geometry& g, const std::vector<Item>& moving, const std::vector<Item>& fixed,
                          const Vec3& d);
// The distance k by which `moving` (at its offsets) must travel back along −d so that it is clearly
// separated from the items of `fixed` in its path: past their far side along d plus a gap scaled to the
// product and the moving size, and, when the view allows it, until the silhouettes' boxes are apart on
// the screen.
double separation(const Geometry& g, const std::vector<Item>& moving, const std::vector<Item>& fixed, const Vec3& d,
                  const Camera& view);

// A step whose motion is a rotation or a path (Step::path, issue 12): `mov` (the moving items, at their
// assembled placement on entry) is moved to the path's first pose, ghosts of it are added at up to
// `ghosts` poses along the path (its inner poses if few enough, else evenly by the travel of its centre,
// turns counted at its radius), and an
// arrow per leg that translates (the polyline of the moving box's centre, in insertion order), and an arc
// arrow per turning leg (a point off the turn's axis carried along the leg's slerp). Returns the glyphs;
// `out` gets the ghost items.
std::vector<Glyph> path_poses(const Geometry& g, const Step& s, std::vector<Item>& mov, std::vector<Item>& out,
                              int ghosts = 3);

// The step pictures, in plan order, with one camera direction `view` (not yet framed).
std::vector<Shot> step_shots(const Geometry& g, const Plan& plan, const Camera& view);
// The hierarchical exploded view from plan.tree (a linear chain of the steps when the plan has no tree).
Shot exploded_shot(const Geometry& g, const Plan& plan, const Camera& view);
Shot assembled_shot(const Geometry& g, const Camera& view);

// Screen-space bounds of a shot's content in `view`'s direction: {xmin, xmax, ymin, ymax, dmin, dmax}
// relative to the world origin.
std::array<double, 6> screen_bounds(const Geometry& g, const Shot& s, const Camera& view);
// Frames `cam` (its direction kept) so that everything in `bounds` fits a viewport of the given aspect
// (width / height) with a margin.
void frame(Camera& cam, const std::array<double, 6>& bounds, double aspect);
// Union of two screen bounds.
std::array<double, 6> merge_bounds(const std::array<double, 6>& a, const std::array<double, 6>& b);

// "-Z (down)", "+X", "(0.71, 0, -0.71)": a direction for a caption (C locale).
std::string direction_text(const Vec3& d, const Vec3& up);

}  // namespace asmplan::render
