// Offscreen rendering of shots with OpenGL 3.3 core through OSMesa (see renderer.h). Geometry pass: the
// vertex shader projects orthographically, the fragment shader takes the face normal from the screen
// derivatives of the view position (exact per triangle: flat CAD facets without duplicated vertices) and
// writes {slot | octahedral normal, depth} to an RG32UI target. Composite pass at the output
// size: for each of the 2x2 samples behind a pixel, an outline where a 4-neighbour shows another slot
// (silhouettes, part boundaries), a normal more than ~40° apart (sharp edges) or a depth step (self-
// occlusion); otherwise flat two-light shading of the slot's colour; the four samples are averaged.
#include "render/renderer.h"
#include "core/error.h"
#include "render/gl.h"
#include "render/shaders.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>

namespace asmplan::render {

using namespace detail;   // the shaders (render/shaders.h)

namespace {

struct Target {  // a framebuffer with a colour texture and (geometry targets) a float depth texture
  GLuint fbo = 0, color = 0, depth = 0;
  int w = 0, h = 0;
};

struct PartRange {
  GLsizei count = 0;
  std::size_t first = 0;  // index offset
  GLint base_vertex = 0;
};

std::array<float, 3> to_f(const Vec3& v) { return {float(v.x()), float(v.y()), float(v.z())}; }

// Appends a closed cylinder (or cone when r1 == 0) from a (radius r0) to b (radius r1).
void add_frustum(std::vector<float>& verts, std::vector<std::uint32_t>& idx, const Vec3& a, const Vec3& b, double r0,
                 double r1, const Vec3& origin, int segments = 24) {
  Vec3 axis = b - a;
  double len = axis.norm();
  if (len <= 0) return;
  axis /= len;
  Vec3 t = std::fabs(axis.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Vec3 u = axis.cross(t).normalized(), w = axis.cross(u);
  auto base = static_cast<std::uint32_t>(verts.size() / 3);
  auto push = [&](const Vec3& p) {
    Vec3 q = p - origin;
    verts.insert(verts.end(), {float(q.x()), float(q.y()), float(q.z())});
  };
  push(a);
  push(b);
  for (int k = 0; k < segments; ++k) {
    double ang = 2 * 3.14159265358979323846 * k / segments;
    Vec3 dir = std::cos(ang) * u + std::sin(ang) * w;
    push(a + r0 * dir);
    push(b + r1 * dir);
  }
  for (int k = 0; k < segments; ++k) {
    std::uint32_t a0 = base + 2 + 2 * k, b0 = a0 + 1;
    std::uint32_t a1 = base + 2 + 2 * ((k + 1) % segments), b1 = a1 + 1;
    idx.insert(idx.end(), {a0, a1, b1, a0, b1, b0, base, a1, a0, base + 1, b0, b1});
  }
}

// True when every edge of m is used by exactly two triangles, once in each direction (closed and
// consistently oriented), and the signed volume is positive (outward). Edges are bucketed by their
// smaller vertex (a counting sort), so this is linear in the mesh size.
bool closed_outward(const Mesh& m) {
  const std::size_t nv = m.vertices.size();
  if (m.triangles.empty() || nv == 0) return false;
  std::vector<std::uint32_t> start(nv + 1, 0);
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++start[std::min(t[k], t[(k + 1) % 3]) + 1];
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  std::vector<std::uint64_t> e(3 * m.triangles.size());  // (larger vertex << 1) | (1 if a > b)
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      std::uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a == b) return false;
      std::uint32_t lo = std::min(a, b), hi = std::max(a, b);
      e[fill[lo]++] = (std::uint64_t(hi) << 1) | (a > b ? 1u : 0u);
    }
  for (std::size_t v = 0; v < nv; ++v) {
    std::uint64_t* lo = e.data() + start[v];
    std::uint64_t* hi = e.data() + start[v + 1];
    std::sort(lo, hi);
    for (std::uint64_t* i = lo; i < hi;) {
      std::uint64_t* j = i;
      int fwd = 0, bwd = 0;
      while (j < hi && (*j >> 1) == (*i >> 1)) {
        (*j & 1 ? bwd : fwd)++;
        ++j;
      }
      if (fwd != 1 || bwd != 1) return false;
      i = j;
    }
  }
  return signed_volume(m) > 0;
}

}  // namespace

struct Renderer::Impl {
  const Geometry* g = nullptr;
  gl::Context ctx;
  Vec3 origin = Vec3::Zero();
  GLuint geom_prog = 0, comp_prog = 0;
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLuint glyph_vao = 0, glyph_vbo = 0, glyph_ibo = 0;
  GLuint empty_vao = 0;
  GLuint colors = 0;
  std::vector<PartRange> parts;
  std::vector<char> closed;        // per part: closed, consistently and outward oriented (cull back faces)
  bool cull = true;
  bool culling_on = false;
  std::map<std::pair<int, int>, Target> geom_targets, out_targets;
  // Uniform locations.
  GLint u_rot[3] = {-1, -1, -1};
  GLint u_offset = -1, u_center = -1, u_right = -1, u_up = -1, u_eye = -1, u_scale = -1, u_slot = -1;

  const gl::Api& api() const { return ctx.api(); }

  // with_depth: an RG32UI geometry target {slot | normal << 16, depth bits} with a depth buffer;
  // otherwise an RGBA8 colour target.
  Target& target(std::map<std::pair<int, int>, Target>& cache, int w, int h, bool with_depth) {
    auto key = std::make_pair(w, h);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    const gl::Api& gl = api();
    // Keep at most two sizes per kind: the output size and the best-view probe size.
    if (cache.size() >= 2) {
      for (auto& [k, t] : cache) {
        gl.DeleteFramebuffers(1, &t.fbo);
        gl.DeleteTextures(1, &t.color);
        if (t.depth) gl.DeleteTextures(1, &t.depth);
      }
      cache.clear();
    }
    Target t;
    t.w = w;
    t.h = h;
    gl.GenFramebuffers(1, &t.fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, t.fbo);
    gl.GenTextures(1, &t.color);
    gl.BindTexture(GL_TEXTURE_2D, t.color);
    if (with_depth)
      gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RG32UI, w, h, 0, GL_RG_INTEGER, GL_UNSIGNED_INT, nullptr);
    else
      gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.color, 0);
    if (with_depth) {
      gl.GenTextures(1, &t.depth);
      gl.BindTexture(GL_TEXTURE_2D, t.depth);
      gl.TexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT32F, w, h, 0, GL_DEPTH_COMPONENT, GL_FLOAT, nullptr);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
      gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
      gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, t.depth, 0);
    }
    GLenum status = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("framebuffer of " + std::to_string(w) + "x" + std::to_string(h) + " is incomplete");
    ctx.check("creating a framebuffer");
    return cache.emplace(key, t).first->second;
  }

  void upload_meshes() {
    const gl::Api& gl = api();
    std::size_t nv = 0, ni = 0;
    for (const auto& m : g->meshes()) {
      nv += m.vertices.size();
      ni += 3 * m.triangles.size();
    }
    std::vector<float> verts;
    verts.reserve(3 * nv);
    std::vector<std::uint32_t> idx;
    idx.reserve(ni);
    for (const auto& m : g->meshes()) closed.push_back(closed_outward(m) ? 1 : 0);
    for (const auto& m : g->meshes()) {
      PartRange r;
      r.base_vertex = static_cast<GLint>(verts.size() / 3);
      r.first = idx.size();
      for (const auto& v : m.vertices) {
        Vec3 q = v - origin;
        verts.insert(verts.end(), {float(q.x()), float(q.y()), float(q.z())});
      }
      for (const auto& t : m.triangles) idx.insert(idx.end(), {t[0], t[1], t[2]});
      r.count = static_cast<GLsizei>(idx.size() - r.first);
      parts.push_back(r);
    }
    gl.GenVertexArrays(1, &vao);
    gl.BindVertexArray(vao);
    gl.GenBuffers(1, &vbo);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(float)), verts.data(), GL_STATIC_DRAW);
    gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
    gl.EnableVertexAttribArray(0);
    gl.GenBuffers(1, &ibo);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo);
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(std::uint32_t)), idx.data(),
                  GL_STATIC_DRAW);
    gl.GenVertexArrays(1, &glyph_vao);
    gl.BindVertexArray(glyph_vao);
    gl.GenBuffers(1, &glyph_vbo);
    gl.BindBuffer(GL_ARRAY_BUFFER, glyph_vbo);
    gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
    gl.EnableVertexAttribArray(0);
    gl.GenBuffers(1, &glyph_ibo);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, glyph_ibo);
    gl.BindVertexArray(0);
    gl.GenVertexArrays(1, &empty_vao);
    ctx.check("uploading the meshes");
  }

  void set_camera(const Camera& c, double aspect) {
    const gl::Api& gl = api();
    auto f = to_f(c.center - origin);
    gl.Uniform3f(u_center, f[0], f[1], f[2]);
    f = to_f(c.right);
    gl.Uniform3f(u_right, f[0], f[1], f[2]);
    f = to_f(c.up);
    gl.Uniform3f(u_up, f[0], f[1], f[2]);
    f = to_f(c.eye);
    gl.Uniform3f(u_eye, f[0], f[1], f[2]);
    double hw = c.half_height * aspect;
    gl.Uniform3f(u_scale, float(1.0 / hw), float(1.0 / c.half_height), float(1.0 / c.half_depth));
  }

  // The geometry pass into `t`; the 3D viewport is `vp` scaled by `scale`.
  // Slots in the geometry target: 1 + part id for parts (stable across pictures, so a layer of built
  // parts can be reused), then 1 + part count + g for glyph g.
  std::uint32_t glyph_slot(std::size_t g_index) const { return static_cast<std::uint32_t>(1 + parts.size() + g_index); }
  // Ghosts (a moving part at a pose along its path, issue 12) after the glyphs: one slot per ghost item, so
  // that outlines part them from each other and from the part itself (1 + parts + glyphs + item index).
  const Shot* shot_ = nullptr;
  std::uint32_t ghost_slot(const Shot& shot, std::size_t item) const {
    return static_cast<std::uint32_t>(1 + parts.size() + shot.glyphs.size() + item);
  }
  static bool has_ghosts(const Shot& shot) {
    for (const auto& it : shot.items)
      if (it.role == Role::Ghost) return true;
    return false;
  }

  // Geometry-target slots (1 + part id, then glyphs) to the shot's slots (1 + item index, then glyphs).
  std::vector<std::uint32_t> shot_slots(const Shot& shot) const {
    std::vector<std::uint32_t> remap(65536, 0);
    for (std::size_t i = 0; i < shot.items.size(); ++i)
      if (shot.items[i].role != Role::Ghost && !remap[1 + static_cast<std::size_t>(shot.items[i].part)])
        remap[1 + static_cast<std::size_t>(shot.items[i].part)] = static_cast<std::uint32_t>(1 + i);
    for (std::size_t k = 0; k < shot.glyphs.size(); ++k)
      remap[glyph_slot(k)] = static_cast<std::uint32_t>(1 + shot.items.size() + k);
    for (std::size_t i = 0; i < shot.items.size(); ++i)
      if (shot.items[i].role == Role::Ghost) remap[ghost_slot(shot, i)] = static_cast<std::uint32_t>(1 + i);
    return remap;
  }

  void check_slots(const Shot& shot) const {
    std::size_t slots = 1 + parts.size() + shot.glyphs.size() + (has_ghosts(shot) ? shot.items.size() : 0);
    if (slots > 65536)
      throw InputError("too much to draw in one picture: " + std::to_string(slots - 1) +
                       " parts and glyphs (at most 65535)");
  }

  // Binds `t` for the geometry pass (cleared if asked) with the 3D viewport `vp` scaled by `scale`.
  void begin(Target& t, const Camera& cam, int img_h, const Rect& vp, int scale, bool clear) {
    const gl::Api& gl = api();
    gl.BindFramebuffer(GL_FRAMEBUFFER, t.fbo);
    const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
    gl.DrawBuffers(1, bufs);
    gl.Disable(GL_SCISSOR_TEST);
    gl.DepthMask(GL_TRUE);
    if (clear) {
      gl.Viewport(0, 0, t.w, t.h);
      const GLuint background[4] = {0u, 0x3F800000u /* 1.0f: the far plane */, 0u, 0u};
      gl.ClearBufferuiv(GL_COLOR, 0, background);
      gl.ClearDepth(1.0);
      gl.Clear(GL_DEPTH_BUFFER_BIT);
    }
    gl.Viewport(vp.x * scale, (img_h - vp.y - vp.h) * scale, vp.w * scale, vp.h * scale);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LESS);
    gl.Disable(GL_CULL_FACE);
    gl.CullFace(GL_BACK);
    gl.FrontFace(GL_CCW);
    culling_on = false;
    gl.UseProgram(geom_prog);
    set_camera(cam, double(vp.w) / std::max(1, vp.h));
  }

  void set_culling(bool on) {
    if (on == culling_on) return;
    if (on)
      api().Enable(GL_CULL_FACE);
    else
      api().Disable(GL_CULL_FACE);
    culling_on = on;
  }

  void draw_item(const Item& it) {
    const gl::Api& gl = api();
    const PartRange& r = parts[static_cast<std::size_t>(it.part)];
    if (r.count <= 0) return;
    // The back faces of a closed, outward-oriented part are never visible in an orthographic view.
    set_culling(cull && closed[static_cast<std::size_t>(it.part)]);
    gl.BindVertexArray(vao);
    // Vertices are stored relative to `origin`: a part turned about the world origin (x -> R x + offset)
    // is R (v - origin) + (offset + R origin - origin) + origin.
    auto o = to_f(it.offset + it.rotation * origin - origin);
    gl.Uniform3f(u_offset, o[0], o[1], o[2]);
    set_rotation(it.rotation.toRotationMatrix());
    gl.Uniform1i(u_slot, it.role == Role::Ghost && shot_ ? static_cast<GLint>(ghost_slot(*shot_, &it - shot_->items.data()))
                                                         : it.part + 1);
    gl.DrawElementsBaseVertex(GL_TRIANGLES, r.count, GL_UNSIGNED_INT,
                              reinterpret_cast<const void*>(r.first * sizeof(std::uint32_t)), r.base_vertex);
  }

  void set_rotation(const Eigen::Matrix3d& R) {
    for (int c = 0; c < 3; ++c)
      api().Uniform3f(u_rot[c], static_cast<float>(R(0, c)), static_cast<float>(R(1, c)), static_cast<float>(R(2, c)));
  }

  // Glyphs go over the parts: clear the depth, then draw them with their own depth test.
  void draw_glyphs(const std::vector<Glyph>& glyphs) {
    if (glyphs.empty()) return;
    const gl::Api& gl = api();
    std::vector<float> verts;
    std::vector<std::uint32_t> idx;
    std::vector<std::pair<std::size_t, std::size_t>> ranges;
    for (const auto& gl_ : glyphs) {
      std::size_t first = idx.size();
      std::size_t v0 = verts.size() / 3;
      std::vector<std::uint32_t> local;
      std::vector<float> lv;
      Vec3 axis = gl_.to - gl_.from;
      double len = axis.norm();
      if (len > 0) {
        Vec3 d = axis / len;
        if (gl_.role == Role::Arrow) {
          double head = std::min(7.0 * gl_.radius, 0.45 * len);
          Vec3 neck = gl_.to - head * d;
          add_frustum(lv, local, gl_.from, neck, gl_.radius, gl_.radius, origin);
          add_frustum(lv, local, neck, gl_.to, 2.6 * gl_.radius, 0.0, origin);
        } else if (gl_.role == Role::Clamp || gl_.role == Role::Path) {
          add_frustum(lv, local, gl_.from, gl_.to, gl_.radius, gl_.radius, origin);
        } else {
          Vec3 grip = gl_.from + 0.4 * len * d;
          add_frustum(lv, local, gl_.from, grip, 2.4 * gl_.radius, 2.4 * gl_.radius, origin);
          add_frustum(lv, local, grip, gl_.to, gl_.radius, gl_.radius, origin);
        }
      }
      for (auto i : local) idx.push_back(static_cast<std::uint32_t>(i + v0));
      verts.insert(verts.end(), lv.begin(), lv.end());
      ranges.emplace_back(first, idx.size() - first);
    }
    gl.Clear(GL_DEPTH_BUFFER_BIT);
    set_culling(false);
    gl.BindVertexArray(glyph_vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, glyph_vbo);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(verts.size() * sizeof(float)), verts.data(), GL_STREAM_DRAW);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, glyph_ibo);
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(std::uint32_t)), idx.data(),
                  GL_STREAM_DRAW);
    gl.Uniform3f(u_offset, 0, 0, 0);
    set_rotation(Eigen::Matrix3d::Identity());
    for (std::size_t g = 0; g < ranges.size(); ++g) {
      gl.Uniform1i(u_slot, static_cast<GLint>(glyph_slot(g)));
      if (ranges[g].second)
        gl.DrawElementsBaseVertex(GL_TRIANGLES, static_cast<GLsizei>(ranges[g].second), GL_UNSIGNED_INT,
                                  reinterpret_cast<const void*>(ranges[g].first * sizeof(std::uint32_t)), 0);
    }
  }

  // Items in drawing order: nearest first (by their nearest point along the view), so that the early depth
  // test rejects most hidden fragments before shading; ties keep the item order (deterministic).
  std::vector<const Item*> front_to_back(const Shot& shot) const {
    std::vector<std::pair<double, const Item*>> keyed;
    keyed.reserve(shot.items.size());
    for (const auto& it : shot.items)
      keyed.emplace_back(-(g->extent(it.part, shot.camera.eye).second + it.offset.dot(shot.camera.eye)), &it);
    std::stable_sort(keyed.begin(), keyed.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<const Item*> out;
    for (const auto& k : keyed) out.push_back(k.second);
    return out;
  }

  // The whole geometry pass of `shot` into `t`, from a cleared target.
  void geometry_pass(const Shot& shot, Target& t, int img_h, const Rect& vp, int scale) {
    check_slots(shot);
    shot_ = &shot;
    begin(t, shot.camera, img_h, vp, scale, true);
    for (const Item* it : front_to_back(shot)) draw_item(*it);
    draw_glyphs(shot.glyphs);
    api().BindVertexArray(0);
    ctx.check("the geometry pass");
  }

  // The layer of parts drawn in place, kept between pictures with the same camera and size: step
  // pictures of a linear plan only ever add parts to it, so each part is rasterised about twice in all
  // instead of once per later step. Depth testing makes the result independent of the drawing order
  // (up to ties between coincident faces of different parts).
  struct Layer {
    Target t;
    bool valid = false;
    int img_w = 0, img_h = 0;
    Rect vp;
    Camera cam;
    std::vector<char> drawn;  // per part
  } layer;

  static bool same(const Camera& a, const Camera& b) {
    return a.eye == b.eye && a.up == b.up && a.right == b.right && a.center == b.center &&
           a.half_height == b.half_height && a.half_depth == b.half_depth;
  }

  // The geometry pass of `shot` into `work`, reusing (and extending) the layer of in-place parts.
  void layered_pass(const Shot& shot, Target& work, int img_w, int img_h, const Rect& vp) {
    check_slots(shot);
    shot_ = &shot;
    const gl::Api& gl = api();
    std::vector<char> in_place(parts.size(), 0);
    for (const auto& it : shot.items)
      if (it.role != Role::Moving && it.role != Role::Ghost && it.offset == Vec3::Zero()) in_place[static_cast<std::size_t>(it.part)] = 1;
    bool reuse = layer.valid && layer.img_w == img_w && layer.img_h == img_h && layer.vp.x == vp.x &&
                 layer.vp.y == vp.y && layer.vp.w == vp.w && layer.vp.h == vp.h && same(layer.cam, shot.camera);
    for (std::size_t p = 0; reuse && p < parts.size(); ++p)
      if (layer.drawn[p] && !in_place[p]) reuse = false;  // the layer shows a part this picture does not
    if (!layer.t.fbo || layer.t.w != work.w || layer.t.h != work.h) {
      if (layer.t.fbo) {
        gl.DeleteFramebuffers(1, &layer.t.fbo);
        gl.DeleteTextures(1, &layer.t.color);
        gl.DeleteTextures(1, &layer.t.depth);
      }
      std::map<std::pair<int, int>, Target> one;
      layer.t = target(one, work.w, work.h, true);
      reuse = false;
    }
    begin(layer.t, shot.camera, img_h, vp, 2, !reuse);
    if (!reuse) layer.drawn.assign(parts.size(), 0);
    const std::vector<const Item*> order = front_to_back(shot);
    for (const Item* it : order) {
      auto p = static_cast<std::size_t>(it->part);
      if (in_place[p] && !layer.drawn[p]) {
        draw_item(*it);
        layer.drawn[p] = 1;
      }
    }
    layer.valid = true;
    layer.img_w = img_w;
    layer.img_h = img_h;
    layer.vp = vp;
    layer.cam = shot.camera;
    // Copy the layer, then add what moves and the glyphs.
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, layer.t.fbo);
    gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, work.fbo);
    gl.BlitFramebuffer(0, 0, work.w, work.h, 0, 0, work.w, work.h, GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT,
                       GL_NEAREST);
    begin(work, shot.camera, img_h, vp, 2, false);
    for (const Item* it : order)
      if (!in_place[static_cast<std::size_t>(it->part)]) draw_item(*it);
    draw_glyphs(shot.glyphs);
    gl.BindVertexArray(0);
    ctx.check("the layered geometry pass");
  }
};

Renderer::Renderer(const Geometry& g, Palette palette) : impl_(std::make_unique<Impl>()), palette_(palette) {
  Impl& m = *impl_;
  m.g = &g;
  m.origin = g.box().empty() ? Vec3::Zero() : g.box().center();
  const gl::Api& gl = m.api();
  m.geom_prog = gl::build_program(gl, "geometry", kGeomVS, kGeomFS);
  m.comp_prog = gl::build_program(gl, "composite", kQuadVS, kCompositeFS);
  m.u_offset = gl.GetUniformLocation(m.geom_prog, "uOffset");
  m.u_rot[0] = gl.GetUniformLocation(m.geom_prog, "uRotX");
  m.u_rot[1] = gl.GetUniformLocation(m.geom_prog, "uRotY");
  m.u_rot[2] = gl.GetUniformLocation(m.geom_prog, "uRotZ");
  m.u_center = gl.GetUniformLocation(m.geom_prog, "uCenter");
  m.u_right = gl.GetUniformLocation(m.geom_prog, "uRight");
  m.u_up = gl.GetUniformLocation(m.geom_prog, "uUp");
  m.u_eye = gl.GetUniformLocation(m.geom_prog, "uEye");
  m.u_scale = gl.GetUniformLocation(m.geom_prog, "uScale");
  m.u_slot = gl.GetUniformLocation(m.geom_prog, "uSlot");
  m.upload_meshes();
  gl.GenTextures(1, &m.colors);
  gl.BindTexture(GL_TEXTURE_2D, m.colors);
  gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 256, 256, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  m.ctx.check("creating the renderer");
}

Renderer::~Renderer() = default;

std::string Renderer::gl_version() const { return impl_->ctx.version(); }

void Renderer::set_back_face_culling(bool on) {
  impl_->cull = on;
  impl_->layer.valid = false;
}

Image Renderer::render(const Shot& shot, int width, int height, const Rect& vp, SlotImage* ids_out) {
  Impl& m = *impl_;
  const gl::Api& gl = m.api();
  Target& geo = m.target(m.geom_targets, 2 * width, 2 * height, true);
  m.layered_pass(shot, geo, width, height, vp);
  if (ids_out) {   // the ID buffer of this very pass: the top-left sample of each pixel's 2x2
    std::vector<std::uint32_t> raw(std::size_t(2) * geo.w * geo.h);
    gl.BindFramebuffer(GL_FRAMEBUFFER, geo.fbo);
    gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 4);
    gl.ReadPixels(0, 0, geo.w, geo.h, GL_RG_INTEGER, GL_UNSIGNED_INT, raw.data());
    m.ctx.check("reading the ID buffer");
    const std::vector<std::uint32_t> remap = m.shot_slots(shot);
    *ids_out = SlotImage{};
    ids_out->width = width;
    ids_out->height = height;
    ids_out->slot.resize(std::size_t(width) * height);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        ids_out->slot[std::size_t(width) * y + x] = remap[raw[2 * (std::size_t(geo.w) * (geo.h - 1 - 2 * y) + 2 * x)] & 0xFFFFu];
  }
  // Slot colours.
  std::size_t slots = 1 + m.parts.size() + shot.glyphs.size() + (Impl::has_ghosts(shot) ? shot.items.size() : 0);
  std::size_t rows = (slots + 255) / 256;
  std::vector<std::uint8_t> colors(rows * 256 * 4, 255);
  auto put = [&](std::size_t s, const std::array<float, 3>& c) {
    for (int k = 0; k < 3; ++k) colors[4 * s + k] = static_cast<std::uint8_t>(std::lround(255.0f * c[k]));
  };
  put(0, palette_.background);
  for (const auto& it : shot.items) {
    Role r = it.role;
    if (r == Role::Ghost) continue;   // own slots, below
    put(1 + static_cast<std::size_t>(it.part),
        r == Role::Moving ? palette_.moving : r == Role::Fastener ? palette_.fastener : palette_.built);
  }
  for (std::size_t k = 0; k < shot.glyphs.size(); ++k)
    put(m.glyph_slot(k), shot.glyphs[k].role == Role::Tool    ? palette_.tool
                         : shot.glyphs[k].role == Role::Clamp ? palette_.clamp
                                                              : palette_.arrow);
  for (std::size_t i = 0; i < shot.items.size(); ++i)   // ghosts: the moving colour, paler
    if (shot.items[i].role == Role::Ghost) {
      std::array<float, 3> c = palette_.moving;
      for (float& x : c) x = 0.45f * x + 0.55f;
      put(m.ghost_slot(shot, i), c);
    }
  gl.BindTexture(GL_TEXTURE_2D, m.colors);
  gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  gl.TexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, 256, static_cast<GLsizei>(rows), GL_RGBA, GL_UNSIGNED_BYTE, colors.data());
  // Composite into the output target.
  Target& out = m.target(m.out_targets, width, height, false);
  gl.BindFramebuffer(GL_FRAMEBUFFER, out.fbo);
  const GLenum bufs[1] = {GL_COLOR_ATTACHMENT0};
  gl.DrawBuffers(1, bufs);
  gl.Viewport(0, 0, width, height);
  gl.Disable(GL_DEPTH_TEST);
  gl.UseProgram(m.comp_prog);
  gl.ActiveTexture(GL_TEXTURE0);
  gl.BindTexture(GL_TEXTURE_2D, geo.color);
  gl.ActiveTexture(GL_TEXTURE1);
  gl.BindTexture(GL_TEXTURE_2D, m.colors);
  gl.ActiveTexture(GL_TEXTURE0);
  GLuint p = m.comp_prog;
  gl.Uniform1i(gl.GetUniformLocation(p, "uGeom"), 0);
  gl.Uniform1i(gl.GetUniformLocation(p, "uColors"), 1);
  gl.Uniform1f(gl.GetUniformLocation(p, "uCreaseCos"), std::cos(40.0f * 3.14159265f / 180.0f));
  gl.Uniform1f(gl.GetUniformLocation(p, "uDepthTol"), 0.004f);
  gl.Uniform3f(gl.GetUniformLocation(p, "uOutline"), palette_.outline[0], palette_.outline[1], palette_.outline[2]);
  gl.Uniform1ui(gl.GetUniformLocation(p, "uFirstGlyph"), m.glyph_slot(0));
  Vec3 l1 = Vec3(-0.45, 0.65, 0.62).normalized(), l2 = Vec3(0.55, -0.15, 0.82).normalized();
  gl.Uniform3f(gl.GetUniformLocation(p, "uLight1"), float(l1.x()), float(l1.y()), float(l1.z()));
  gl.Uniform3f(gl.GetUniformLocation(p, "uLight2"), float(l2.x()), float(l2.y()), float(l2.z()));
  gl.BindVertexArray(m.empty_vao);
  gl.DrawArrays(GL_TRIANGLES, 0, 3);
  gl.BindVertexArray(0);
  // Read back (GL rows are bottom-up).
  std::vector<std::uint8_t> rgba(std::size_t(4) * width * height);
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
  gl.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  m.ctx.check("the composite pass");
  Image img(width, height);
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* src = &rgba[std::size_t(4) * width * (height - 1 - y)];
    std::uint8_t* dst = img.at(0, y);
    for (int x = 0; x < width; ++x) {
      dst[3 * x] = src[4 * x];
      dst[3 * x + 1] = src[4 * x + 1];
      dst[3 * x + 2] = src[4 * x + 2];
    }
  }
  return img;
}

SlotImage Renderer::render_slots(const Shot& shot, int width, int height, const Rect& vp, bool with_geometry) {
  Impl& m = *impl_;
  const gl::Api& gl = m.api();
  Target& geo = m.target(m.geom_targets, width, height, true);
  m.geometry_pass(shot, geo, height, vp, 1);
  std::vector<std::uint32_t> raw(std::size_t(2) * width * height);
  gl.BindFramebuffer(GL_FRAMEBUFFER, geo.fbo);
  gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
  gl.PixelStorei(GL_PACK_ALIGNMENT, 4);
  gl.ReadPixels(0, 0, width, height, GL_RG_INTEGER, GL_UNSIGNED_INT, raw.data());
  m.ctx.check("reading the ID buffer");
  const std::vector<std::uint32_t> remap = m.shot_slots(shot);
  SlotImage out;
  out.width = width;
  out.height = height;
  out.slot.resize(std::size_t(width) * height);
  if (with_geometry) {
    out.depth.resize(out.slot.size());
    out.normal.resize(out.slot.size());
  }
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      std::size_t src = std::size_t(width) * (height - 1 - y) + x, dst = std::size_t(width) * y + x;
      std::uint32_t a = raw[2 * src], b = raw[2 * src + 1];
      out.slot[dst] = remap[a & 0xFFFFu];
      if (with_geometry) {
        float depth;
        std::memcpy(&depth, &b, sizeof depth);
        out.depth[dst] = depth;
        float ex = ((a >> 16) & 255u) / 127.5f - 1, ey = (a >> 24) / 127.5f - 1;
        float ez = std::max(0.0f, 1 - std::fabs(ex) - std::fabs(ey));
        float n = std::sqrt(ex * ex + ey * ey + ez * ez);
        out.normal[dst] = n > 0 ? std::array<float, 3>{ex / n, ey / n, ez / n} : std::array<float, 3>{0, 0, 1};
      }
    }
  return out;
}

}  // namespace asmplan::render
