// Part-name labels of the exploded view (labels.h): anchors from the ID buffer, a greedy placement of
// the label boxes around their anchors (no overlaps, inside the viewport, over background if possible),
// then drawing with the caption font. Integer pixel arithmetic and fixed orders: the same input gives
// the same pixels.
#include "render/labels.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace asmplan::render {

int label_pixel_size(int height) { return std::max(10, static_cast<int>(std::lround(height / 48.0))); }

namespace {

struct Seg {
  double x0, y0, x1, y1;
};

bool overlap(const Rect& a, const Rect& b, int pad) {
  return a.x < b.x + b.w + pad && b.x < a.x + a.w + pad && a.y < b.y + b.h + pad && b.y < a.y + a.h + pad;
}

// Whether the segment crosses the rectangle (Liang-Barsky clipping against [x, x+w] x [y, y+h]).
bool crosses(const Seg& s, const Rect& r) {
  double t0 = 0, t1 = 1, dx = s.x1 - s.x0, dy = s.y1 - s.y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {s.x0 - r.x, r.x + r.w - s.x0, s.y0 - r.y, r.y + r.h - s.y0};
  for (int k = 0; k < 4; ++k) {
    if (p[k] == 0) {
      if (q[k] < 0) return false;
      continue;
    }
    double t = q[k] / p[k];
    if (p[k] < 0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 > t1) return false;
  }
  return true;
}

double cross(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }
// Proper crossing of two segments (touching end points do not count).
bool crosses(const Seg& a, const Seg& b) {
  double d1 = cross(a.x1 - a.x0, a.y1 - a.y0, b.x0 - a.x0, b.y0 - a.y0);
  double d2 = cross(a.x1 - a.x0, a.y1 - a.y0, b.x1 - a.x0, b.y1 - a.y0);
  double d3 = cross(b.x1 - b.x0, b.y1 - b.y0, a.x0 - b.x0, a.y0 - b.y0);
  double d4 = cross(b.x1 - b.x0, b.y1 - b.y0, a.x1 - b.x0, a.y1 - b.y0);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

// The leader: from the anchor to the nearest point of the box.
Seg leader(int ax, int ay, const Rect& b) {
  double x = std::clamp<double>(ax, b.x, b.x + b.w - 1), y = std::clamp<double>(ay, b.y, b.y + b.h - 1);
  return {ax + 0.5, ay + 0.5, x + 0.5, y + 0.5};
}

// Per visible part: pixel count, pixel bounds; from the ID buffer inside the viewport.
struct Seen {
  long count = 0;
  int x0 = std::numeric_limits<int>::max(), y0 = std::numeric_limits<int>::max(), x1 = -1, y1 = -1;
};

// The visible pixel of item `slot` nearest (sx, sy) that no placed label covers, within its pixel bounds;
// ties: the first in row order. False if every pixel of the item is under a label.
bool anchor_of(const SlotImage& ids, const std::vector<char>& covered, std::uint32_t slot, const Seen& s, double sx,
               double sy, int& ax, int& ay) {
  double best = std::numeric_limits<double>::infinity();
  for (int y = s.y0; y <= s.y1; ++y)
    for (int x = s.x0; x <= s.x1; ++x) {
      if (ids.at(x, y) != slot || covered[std::size_t(y) * ids.width + x]) continue;
      double d = (x + 0.5 - sx) * (x + 0.5 - sx) + (y + 0.5 - sy) * (y + 0.5 - sy);
      if (d < best) {
        best = d;
        ax = x;
        ay = y;
      }
    }
  return best < std::numeric_limits<double>::infinity();
}

// Summed-area table of the foreground (any slot but the background) for the cost of covering parts.
struct Coverage {
  int w = 0, h = 0;
  std::vector<long> sum;   // (w + 1) x (h + 1)
  explicit Coverage(const SlotImage& ids) : w(ids.width), h(ids.height), sum(std::size_t(w + 1) * (h + 1), 0) {
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        sum[std::size_t(y + 1) * (w + 1) + x + 1] = (ids.at(x, y) != 0) + sum[std::size_t(y) * (w + 1) + x + 1] +
                                                      sum[std::size_t(y + 1) * (w + 1) + x] - sum[std::size_t(y) * (w + 1) + x];
  }
  long in(const Rect& r) const {
    auto at = [&](int x, int y) { return sum[std::size_t(y) * (w + 1) + x]; };
    return at(r.x + r.w, r.y + r.h) - at(r.x, r.y + r.h) - at(r.x + r.w, r.y) + at(r.x, r.y);
  }
};

// Candidate boxes of size w x h around the anchor: right, left, the four diagonals, above, below, at
// three distances, then centred on the anchor. Fixed order.
std::vector<std::pair<Rect, int>> candidates(int ax, int ay, int w, int h, int gap) {
  std::vector<std::pair<Rect, int>> out;
  for (int step : {1, 2, 4, 8}) {
    int r = gap * step, d = static_cast<int>(std::lround(0.7071 * r));
    const Rect around[8] = {{ax + r, ay - h / 2, w, h},     {ax - r - w, ay - h / 2, w, h}, {ax + d, ay - d - h, w, h},
                            {ax - d - w, ay - d - h, w, h}, {ax + d, ay + d, w, h},         {ax - d - w, ay + d, w, h},
                            {ax - w / 2, ay - r - h, w, h}, {ax - w / 2, ay + r, w, h}};
    for (const Rect& b : around) out.push_back({b, r});
  }
  out.push_back({{ax - w / 2, ay - h / 2, w, h}, 0});
  return out;
}

}  // namespace

LabelLayout layout_part_labels(const Geometry& g, const Shot& shot, const SlotImage& ids, const Rect& vp,
                               const Font& font, int max_labels) {
  LabelLayout out;
  out.parts = static_cast<int>(shot.items.size());
  const int x_end = std::min(ids.width, vp.x + vp.w), y_end = std::min(ids.height, vp.y + vp.h);
  std::vector<Seen> seen(shot.items.size());
  for (int y = std::max(0, vp.y); y < y_end; ++y)
    for (int x = std::max(0, vp.x); x < x_end; ++x) {
      std::uint32_t s = ids.at(x, y);
      if (s == 0 || s > shot.items.size()) continue;
      Seen& e = seen[s - 1];
      ++e.count;
      e.x0 = std::min(e.x0, x);
      e.x1 = std::max(e.x1, x);
      e.y0 = std::min(e.y0, y);
      e.y1 = std::max(e.y1, y);
    }
  std::vector<int> order;
  for (std::size_t i = 0; i < seen.size(); ++i)
    if (seen[i].count > 0 && shot.items[i].role != Role::Ghost) order.push_back(static_cast<int>(i));
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    if (seen[a].count != seen[b].count) return seen[a].count > seen[b].count;
    return shot.items[a].part < shot.items[b].part;
  });
  out.capped = static_cast<int>(order.size()) > max_labels;
  if (out.capped) order.resize(static_cast<std::size_t>(std::max(0, max_labels)));
  out.considered = static_cast<int>(order.size());

  const Coverage cover(ids);
  const Camera& c = shot.camera;
  const double hw = c.half_height * vp.w / std::max(1, vp.h);
  const int px = font.pixel_size(), pad = std::max(2, px / 4), gap = px;
  out.baseline_offset = pad + font.ascender();
  const int h = font.line_height() + 2 * pad;
  std::vector<Seg> leaders;
  std::vector<char> covered(std::size_t(ids.width) * ids.height, 0);   // under a placed box
  for (int i : order) {
    const Item& it = shot.items[static_cast<std::size_t>(i)];
    const Part& part = g.assembly().parts[static_cast<std::size_t>(it.part)];
    Vec3 p = it.rotation * g.part_box(it.part).center() + it.offset;
    double sx = vp.x + ((p - c.center).dot(c.right) / hw + 1) * 0.5 * vp.w;
    double sy = vp.y + (1 - (p - c.center).dot(c.up) / c.half_height) * 0.5 * vp.h;
    PartLabel l;
    l.part = it.part;
    if (!anchor_of(ids, covered, static_cast<std::uint32_t>(i + 1), seen[static_cast<std::size_t>(i)], sx, sy, l.ax, l.ay))
      continue;   // hidden under the labels of larger parts
    l.text = font.fit(part.name.empty() ? "part " + std::to_string(part.id) : part.name, std::max(4 * px, vp.w / 3));
    const int w = font.text_width(l.text) + 2 * pad;
    long best = std::numeric_limits<long>::max();
    for (const auto& [b, r] : candidates(l.ax, l.ay, w, h, gap)) {
      if (b.x < std::max(0, vp.x) || b.y < std::max(0, vp.y) || b.x + b.w > x_end || b.y + b.h > y_end) continue;
      Seg s = leader(l.ax, l.ay, b);
      bool free = true;
      for (std::size_t k = 0; k < out.labels.size() && free; ++k) {
        const PartLabel& o = out.labels[k];
        free = !overlap(b, o.box, 2) && !crosses(s, o.box) && !crosses(leaders[k], b) &&
               !overlap(b, Rect{o.ax - 2, o.ay - 2, 5, 5}, 0);
      }
      if (!free) continue;
      long cost = cover.in(b) + long(r) * h / 2;
      for (const Seg& o : leaders) cost += crosses(s, o) ? long(w) * h : 0;
      if (cost < best) {
        best = cost;
        l.box = b;
      }
    }
    if (best == std::numeric_limits<long>::max()) continue;
    for (int y = l.box.y; y < l.box.y + l.box.h; ++y)
      std::fill_n(covered.begin() + std::ptrdiff_t(y) * ids.width + l.box.x, l.box.w, char(1));
    leaders.push_back(leader(l.ax, l.ay, l.box));
    out.labels.push_back(std::move(l));
  }
  return out;
}

std::string label_caption_note(const LabelLayout& layout, int max_labels) {
  std::string note;
  if (layout.capped) note = " \xC2\xB7 labels on the " + std::to_string(max_labels) + " largest parts";
  if (layout.unlabelled() > 0) note += (note.empty() ? " \xC2\xB7 +" : ", +") + std::to_string(layout.unlabelled()) + " unlabelled";
  return note;
}

namespace {

void blend(Image& img, int x, int y, std::array<std::uint8_t, 3> rgb, unsigned a) {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  std::uint8_t* p = img.at(x, y);
  for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>((p[k] * (255 - a) + rgb[k] * a + 127) / 255);
}

// A 1-pixel line (Bresenham), clipped to the image.
void line(Image& img, int x0, int y0, int x1, int y1, std::array<std::uint8_t, 3> rgb) {
  int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0), sx = x0 < x1 ? 1 : -1, sy = y0 < y1 ? 1 : -1, err = dx + dy;
  for (;;) {
    blend(img, x0, y0, rgb, 255);
    if (x0 == x1 && y0 == y1) break;
    int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

}  // namespace

void draw_part_labels(Image& img, const LabelLayout& layout, const Font& font) {
  const std::array<std::uint8_t, 3> ink{40, 40, 48}, border{150, 150, 158}, fill{255, 255, 255};
  for (const PartLabel& l : layout.labels) {
    Seg s = leader(l.ax, l.ay, l.box);
    line(img, l.ax, l.ay, static_cast<int>(s.x1), static_cast<int>(s.y1), ink);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) blend(img, l.ax + dx, l.ay + dy, ink, 255);
  }
  for (const PartLabel& l : layout.labels) {
    const Rect& b = l.box;
    for (int y = b.y; y < b.y + b.h; ++y)
      for (int x = b.x; x < b.x + b.w; ++x) {
        bool edge = y == b.y || y == b.y + b.h - 1 || x == b.x || x == b.x + b.w - 1;
        blend(img, x, y, edge ? border : fill, edge ? 255 : 220);
      }
    font.draw(img, b.x + (b.h - font.line_height()) / 2, b.y + layout.baseline_offset, l.text, ink);
  }
}

}  // namespace asmplan::render
