// The render stage: from a work directory's assembly.json, meshes.bin and plan.json to one PNG per plan
// step (steps/step-NNN.png), the hierarchical exploded view (exploded.png) and the assembled product
// (assembled.png). See docs/render.md.
#pragma once
#include "render/image.h"
#include "render/labels.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/text.h"

#include <string>
#include <vector>

namespace asmplan::render {

struct RenderSettings {
  std::string work_dir;          // OUT: read assembly.json, meshes.bin, plan.json; write the images
  int width = 1280;              // pixels
  int height = 960;
  bool captions = true;          // false: no caption band, no font needed
  bool best_view = false;        // per step, the candidate view that shows the moving part best
  bool glb = true;               // also OUT/steps.glb, the 3D viewer's geometry and steps (render/glb.h)
  // Part names on exploded.png (render/labels.h; needs a font). asmplan-render turns this on unless
  // --no-labels; off here so that library callers (the tests) keep the unlabelled picture by default.
  bool labels = false;
  int verbosity = 1;             // 0 quiet, 1 progress, 2 verbose (per-image times)
};

// How much of a step's moving parts the picture shows (issue 24), from ID buffers: of the pixels the moving
// parts cover when drawn alone (`silhouette`), those where the full picture shows them or a glyph (`seen`).
// `before`: that share with every part drawn solid; the parts in front that hide most are then drawn as
// ghosts (`ghosted`, item indices of the shot) until kSeenTarget of it is seen; `after`: the share then.
// Then the parts hiding the moving parts' ghosts along a path too, until kPathSeenTarget of theirs is seen.
struct Visibility {
  long silhouette = 0, seen = 0;
  double before = 1, after = 1;
  std::vector<int> ghosted;
};
constexpr double kSeenTarget = 0.9;
constexpr double kPathSeenTarget = 0.5;   // of the moving parts' ghosts along a path (a turn, the legs)
constexpr int kGhostAlpha = 80;   // a ghost pixel: 80/255 of the part, the rest what lies behind it

struct RenderReport {
  int step_images = 0;
  std::vector<std::string> files;        // written, relative to the work directory
  double seconds_total = 0;
  double seconds_first_image = 0;        // includes shader compilation and the first frame's set-up
  double seconds_per_image_after_first = 0;      // wall clock
  double cpu_seconds_per_image_after_first = 0;  // CPU time of all threads (the machine may be shared)
  std::string gl_version;
  std::string font;                      // the caption font file, empty without captions
  std::vector<Visibility> visibility;    // per step picture, in plan order (also OUT/steps/visibility.json)
};

// Renders the work directory. Throws InputError for bad input (plan.json naming unknown parts or not
// matching assembly.json, an unwritable directory, no OSMesa context, no font while captions are on).
// The new steps/ is written into a staging folder and swapped in whole; on failure the images of an
// earlier run are removed, so no stale image looks current.
RenderReport render_work_dir(const RenderSettings& settings);

// ---- building blocks, exposed for tests and benchmarks

// Caption font size and band height for a picture of the given height; the band holds `lines` lines.
int caption_pixel_size(int height);
int caption_band_height(int height, int lines);
// The 3D viewport of a width x height picture whose caption band holds `caption_lines` (0: none).
Rect viewport_for(int width, int height, int caption_lines);

// All pictures of a plan, framed for width x height: the step shots share one camera (or each has its
// best view when `best_view` is given a renderer), the product views are framed on their own.
struct Pictures {
  std::vector<Shot> steps;
  Shot exploded;
  Shot assembled;
  int step_caption_lines = 0;            // the band of every step picture (0 without captions)
};
Pictures plan_pictures(const Geometry& g, const Plan& plan, int width, int height, bool captions,
                       Renderer* best_view = nullptr);

// Chooses among candidate_views() the camera from which the moving part and its mating faces (the moving
// side's faces looking along d, the built faces looking back at it inside the moving part's final box)
// cover the most pixels of an ID buffer; frames it. Returns the index of the chosen candidate.
int choose_best_view(Renderer& r, const Geometry& g, Shot& shot, double aspect);

// The exploded picture with part labels: lays them out on the shot's ID buffer, adds the caption note
// (labels.h) to the first caption line, draws the picture and then the labels with `label_font`.
Image labelled_picture(Renderer& r, const Geometry& g, const Shot& shot, int width, int height, int caption_lines,
                       const Font* caption_font, const Font& label_font, LabelLayout* layout = nullptr);

// Visibility of the shot's moving parts given the ID buffer `full` of the shot drawn in `vp`; chooses the
// ghosts (ghosts.cpp).
Visibility measure_visibility(Renderer& r, const Shot& shot, const SlotImage& full, int width, int height,
                              const Rect& vp);
// The shot drawn in `vp` with the parts that hide its moving parts as ghosts: their pixels blended with
// the picture drawn without them (kGhostAlpha), their outlines kept; `out` gets the visibility.
Image ghosted_picture(Renderer& r, const Shot& shot, int width, int height, const Rect& vp, Visibility* out);

// The final picture: the shot in its viewport and its caption (when `font` is given) in the band below.
// A step picture given `visibility` draws the parts hiding its moving parts as ghosts and records it.
Image picture(Renderer& r, const Shot& shot, int width, int height, int caption_lines, const Font* font,
              Visibility* visibility = nullptr);

}  // namespace asmplan::render
