// Step pictures whose moving parts are hidden (issue 24): the share of the moving parts' silhouette that the
// picture shows, from ID buffers, and the parts in front of them drawn as ghosts (translucent, outlines
// kept) until most of it is seen. docs/render.md, "Hidden moving parts".
#include "render/render.h"

#include <algorithm>
#include <map>

namespace asmplan::render {

namespace {

bool is_moving(const Shot& s, std::uint32_t slot) {
  return slot >= 1 && slot <= s.items.size() &&
         (s.items[slot - 1].role == Role::Moving || s.items[slot - 1].role == Role::Ghost);
}

}  // namespace

Visibility measure_visibility(Renderer& r, const Shot& shot, const SlotImage& full, int width, int height,
                              const Rect& vp) {
  Visibility v;
  Shot alone = shot;   // the moving parts (and their ghosts along the path) alone: their whole silhouette
  alone.items.clear();
  alone.glyphs.clear();
  for (const auto& it : shot.items)
    if (it.role == Role::Moving || it.role == Role::Ghost) alone.items.push_back(it);
  if (alone.items.empty()) return v;
  SlotImage a = r.render_slots(alone, width, height, vp);
  // Per role (the moving parts where the step starts, their ghosts along the path): its pixels drawn alone,
  // those the full picture shows, and the items that hide the rest.
  std::map<int, long> hides[2];   // item of `shot` -> pixels of the role it covers
  long silhouette[2] = {0, 0}, seen[2] = {0, 0};
  for (std::size_t k = 0; k < a.slot.size() && k < full.slot.size(); ++k) {
    if (a.slot[k] == 0) continue;
    int g = alone.items[a.slot[k] - 1].role == Role::Moving ? 0 : 1;
    ++silhouette[g];
    std::uint32_t s = full.slot[k];
    if (is_moving(shot, s)) ++seen[g];
    else if (s >= 1 && s <= shot.items.size()) ++hides[g][static_cast<int>(s - 1)];
    else ++seen[g];   // a glyph (arrow, tool) over it: drawn over everything, not a part hiding it
  }
  v.silhouette = silhouette[0];
  v.seen = seen[0];
  v.before = v.silhouette > 0 ? static_cast<double>(v.seen) / static_cast<double>(v.silhouette) : 1.0;
  // Ghost the parts in front, those hiding most first, until 90 % of the moving parts' silhouette is seen,
  // then until half of the path's ghosts is (a turn inside a closed frame: the frame becomes a ghost).
  const double target[2] = {kSeenTarget, kPathSeenTarget};
  std::vector<char> chosen(shot.items.size(), 0);
  for (int g = 0; g < 2; ++g) {
    std::vector<std::pair<long, int>> order;
    for (auto [item, n] : hides[g]) order.push_back({-n, item});
    std::sort(order.begin(), order.end());
    long now = seen[g];
    for (auto [item, n] : hides[g])
      if (chosen[static_cast<std::size_t>(item)]) now += n;
    for (auto [neg, item] : order) {
      if (static_cast<double>(now) >= target[g] * static_cast<double>(silhouette[g])) break;
      if (chosen[static_cast<std::size_t>(item)]) continue;
      chosen[static_cast<std::size_t>(item)] = 1;
      v.ghosted.push_back(item);
      now -= neg;
    }
    if (g == 0) v.after = v.silhouette > 0 ? static_cast<double>(now) / static_cast<double>(v.silhouette) : 1.0;
  }
  return v;
}

Image ghosted_picture(Renderer& r, const Shot& shot, int width, int height, const Rect& vp, Visibility* out) {
  SlotImage full;
  Image img = r.render(shot, width, height, vp, &full);
  Visibility v = measure_visibility(r, shot, full, width, height, vp);
  if (!v.ghosted.empty()) {
    Shot clear = shot;   // the picture without the ghosted parts: what they hide
    std::vector<char> ghost(shot.items.size(), 0);
    for (int i : v.ghosted) ghost[static_cast<std::size_t>(i)] = 1;
    clear.items.clear();
    for (std::size_t i = 0; i < shot.items.size(); ++i)
      if (!ghost[i]) clear.items.push_back(shot.items[i]);
    Image behind = r.render(clear, width, height, vp);
    auto ghosted_at = [&](int x, int y) {
      if (x < 0 || y < 0 || x >= width || y >= height) return false;
      std::uint32_t s = full.at(x, y);
      return s >= 1 && s <= shot.items.size() && ghost[s - 1];
    };
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        if (!ghosted_at(x, y)) continue;
        std::uint32_t s = full.at(x, y);
        bool outline = false;   // the ghost's silhouette and its part boundaries keep their drawn outline
        for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}})
          if (x + dx >= 0 && y + dy >= 0 && x + dx < width && y + dy < height && full.at(x + dx, y + dy) != s)
            outline = true;
        if (outline) continue;
        std::uint8_t* p = img.at(x, y);
        const std::uint8_t* q = behind.at(x, y);
        for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>((kGhostAlpha * p[c] + (255 - kGhostAlpha) * q[c]) / 255);
      }
  }
  if (out) *out = v;
  return img;
}

}  // namespace asmplan::render
