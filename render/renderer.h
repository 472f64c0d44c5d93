// The GPU side of the render stage: the product's meshes in vertex buffers, a geometry pass that writes
// per pixel the slot (what is drawn, see Shot) and the face normal, and a composite pass that shades
// flat, draws outlines on silhouettes, part boundaries and sharp edges, and antialiases by rendering at
// twice the size and averaging 2x2 samples. Parts drawn in place are kept as a layer between pictures
// with the same camera, so a step picture rasterises only what is new.
#pragma once
#include "render/image.h"
#include "render/scene.h"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace asmplan::render {

// A rectangle of an image in pixels, x to the right and y down from the top-left corner.
struct Rect {
  int x = 0, y = 0, w = 0, h = 0;
};

// The ID buffer of a shot: per pixel (rows from the top) the slot drawn there (0 background, 1 + i for
// items[i], 1 + items.size() + g for glyphs[g]). With geometry: the window depth (0 near .. 1 far,
// 1 on the background) and the unit face normal in view coordinates (x right, y up, z to the viewer).
struct SlotImage {
  int width = 0, height = 0;
  std::vector<std::uint32_t> slot;
  std::vector<float> depth;
  std::vector<std::array<float, 3>> normal;
  std::uint32_t at(int x, int y) const { return slot[std::size_t(y) * width + x]; }
};

// Colours of the roles (linear 0..1 RGB before shading) and of the outlines.
struct Palette {
  std::array<float, 3> built{0.80f, 0.80f, 0.82f};
  std::array<float, 3> fastener{0.60f, 0.61f, 0.66f};
  std::array<float, 3> moving{0.18f, 0.50f, 0.96f};
  std::array<float, 3> arrow{0.92f, 0.20f, 0.10f};
  std::array<float, 3> tool{0.96f, 0.68f, 0.10f};
  std::array<float, 3> clamp{0.15f, 0.62f, 0.28f};
  std::array<float, 3> outline{0.10f, 0.10f, 0.12f};
  std::array<float, 3> background{1.0f, 1.0f, 1.0f};
};

class Renderer {
 public:
  // Creates the OSMesa context and uploads the meshes of `g` (kept by reference: it must outlive this).
  // Throws InputError if no OSMesa context can be created.
  explicit Renderer(const Geometry& g, Palette palette = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // The shot drawn into `viewport` of a width x height white image (no caption). With `slots`, also the
  // ID buffer of the same pass (one of each pixel's 2x2 samples; slots only, no depth or normals).
  Image render(const Shot& shot, int width, int height, const Rect& viewport, SlotImage* slots = nullptr);
  // The ID buffer of the same view, at the same size (one sample per pixel).
  SlotImage render_slots(const Shot& shot, int width, int height, const Rect& viewport, bool with_geometry = false);

  std::string gl_version() const;
  const Palette& palette() const { return palette_; }
  // Back faces of closed, outward-oriented parts are culled (default on); the picture does not change.
  void set_back_face_culling(bool on);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Palette palette_;
};

}  // namespace asmplan::render
