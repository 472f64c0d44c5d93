// Part-name labels for the exploded view: each part's name next to where it shows (a visible pixel of
// the part near its projected exploded centre, found in the shot's ID buffer), joined by a thin leader
// line, placed greedily, largest parts first, so that no two labels overlap. See docs/render.md.
#pragma once
#include "render/image.h"
#include "render/renderer.h"
#include "render/scene.h"
#include "render/text.h"

#include <string>
#include <vector>

namespace asmplan::render {

// At most this many labels per picture: the parts covering the most pixels (keeps hundreds of parts fast
// and the picture readable).
inline constexpr int kMaxPartLabels = 40;

// Label font size for a picture of the given height (a little smaller than the caption's).
int label_pixel_size(int height);

struct PartLabel {
  int part = 0;          // Assembly part id
  std::string text;      // the part's name, shortened with an ellipsis if very long
  int ax = 0, ay = 0;    // anchor: a pixel of the part, where the leader starts
  Rect box;              // the label's box (text and padding), inside the viewport
};

struct LabelLayout {
  std::vector<PartLabel> labels;   // in placement order (most pixels first)
  int parts = 0;                   // parts in the shot
  int considered = 0;              // parts tried: the visible ones, at most the cap
  bool capped = false;             // more parts are visible than the cap allows
  int baseline_offset = 0;         // from a box's top to the text's baseline
  int unlabelled() const { return parts - static_cast<int>(labels.size()); }
};

// Lays the labels of `shot`'s parts out in `vp` from its ID buffer `ids` (render_slots of the same shot,
// size and viewport). Deterministic: orders by pixel count, then part id; candidate positions in a fixed
// order. A part that shows no pixel, or whose label fits nowhere, is left unlabelled.
LabelLayout layout_part_labels(const Geometry& g, const Shot& shot, const SlotImage& ids, const Rect& vp,
                               const Font& font, int max_labels = kMaxPartLabels);

// What the caption adds: "" when every part is labelled, else e.g. " · labels on the 40 largest parts,
// +460 unlabelled" or " · +2 unlabelled".
std::string label_caption_note(const LabelLayout& layout, int max_labels = kMaxPartLabels);

// Draws the leaders (anchor dot and line), then the boxes (light fill, thin border) and the names.
void draw_part_labels(Image& img, const LabelLayout& layout, const Font& font);

}  // namespace asmplan::render
