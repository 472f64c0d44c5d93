// The render stage driver (see render.h): reads and checks the work files, composes and frames the
// pictures, renders them with OSMesa, sets the captions with FreeType, and swaps the new steps/ folder in
// as a whole so that images of an earlier plan never look current.
#include "render/render.h"
#include "render/glb.h"
#include "core/progress.h"
#include "core/error.h"
#include "core/io.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <stdio.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace asmplan::render {

int caption_pixel_size(int height) { return std::max(10, static_cast<int>(std::lround(height / 40.0))); }

int caption_band_height(int height, int lines) {
  if (lines <= 0) return 0;
  int px = caption_pixel_size(height);
  return lines * static_cast<int>(std::lround(1.3 * px)) + px;
}

Rect viewport_for(int width, int height, int caption_lines) {
  Rect r;
  r.x = 0;
  r.y = 0;
  r.w = width;
  r.h = std::max(1, height - caption_band_height(height, caption_lines));
  return r;
}

int choose_best_view(Renderer& r, const Geometry& g, Shot& shot, double aspect) {
  std::vector<Camera> views = candidate_views(g.assembly().up);
  Shot probe = shot;
  probe.glyphs.clear();  // the overlay would hide the part it points at
  const int pw = 240, ph = std::max(8, static_cast<int>(std::lround(pw / std::max(aspect, 1e-3))));
  Rect vp{0, 0, pw, ph};
  Vec3 d = shot.insert_direction.norm() > 0 ? Vec3(shot.insert_direction.normalized()) : Vec3::UnitZ();
  // The moving part's final (assembled) box, grown a little: where the mating faces of the base are.
  Aabb target;
  for (const auto& it : shot.items)
    if (it.role == Role::Moving) target.extend(g.part_box(it.part));
  double grow = 0.05 * g.diagonal();
  target.min.array() -= grow;
  target.max.array() += grow;
  int best = 0;
  double best_score = -1;
  Camera best_cam;
  for (std::size_t v = 0; v < views.size(); ++v) {
    Camera cam = views[v];
    frame(cam, screen_bounds(g, shot, cam), aspect);
    probe.camera = cam;
    SlotImage ids = r.render_slots(probe, pw, ph, vp, true);
    double hw = cam.half_height * aspect;
    double score = 0;
    for (int y = 0; y < ph; ++y)
      for (int x = 0; x < pw; ++x) {
        std::size_t i = std::size_t(y) * pw + x;
        std::uint32_t s = ids.slot[i];
        if (s == 0 || s > shot.items.size()) continue;
        const Item& it = shot.items[s - 1];
        const auto& n = ids.normal[i];
        Vec3 nw = n[0] * cam.right + n[1] * cam.up + n[2] * cam.eye;
        if (it.role == Role::Moving) {
          score += 1;
          if (nw.dot(d) > 0.5) score += 2;  // a leading face: it mates first
        } else if (nw.dot(-d) > 0.5) {
          double vx = ((x + 0.5) / pw * 2 - 1) * hw, vy = (1 - (y + 0.5) / ph * 2) * cam.half_height;
          double vz = -(2.0 * ids.depth[i] - 1) * cam.half_depth;
          Vec3 p = cam.center + vx * cam.right + vy * cam.up + vz * cam.eye;
          if ((p.array() >= target.min.array()).all() && (p.array() <= target.max.array()).all()) score += 2;
        }
      }
    if (score > best_score) {
      best_score = score;
      best = static_cast<int>(v);
      best_cam = cam;
    }
  }
  shot.camera = best_cam;
  return best;
}

Pictures plan_pictures(const Geometry& g, const Plan& plan, int width, int height, bool captions, Renderer* best_view) {
  Pictures out;
  Camera view = default_view(g.assembly().up);
  out.steps = step_shots(g, plan, view);
  out.exploded = exploded_shot(g, plan, view);
  out.assembled = assembled_shot(g, view);
  if (captions)
    for (const auto& s : out.steps) out.step_caption_lines = std::max(out.step_caption_lines, static_cast<int>(s.caption.size()));
  Rect vp = viewport_for(width, height, out.step_caption_lines);
  double aspect = double(vp.w) / vp.h;
  if (best_view) {
    for (auto& s : out.steps) choose_best_view(*best_view, g, s, aspect);
  } else {
    // One camera for all steps, framed on everything any step shows.
    std::array<double, 6> b = {1, -1, 1, -1, 1, -1};
    bool first = true;
    for (const auto& s : out.steps) {
      auto sb = screen_bounds(g, s, view);
      b = first ? sb : merge_bounds(b, sb);
      first = false;
    }
    Camera cam = view;
    frame(cam, b, aspect);
    for (auto& s : out.steps) s.camera = cam;
  }
  for (Shot* s : {&out.exploded, &out.assembled}) {
    Rect v = viewport_for(width, height, captions ? static_cast<int>(s->caption.size()) : 0);
    s->camera = view;
    frame(s->camera, screen_bounds(g, *s, view), double(v.w) / v.h);
  }
  return out;
}

namespace {

// The caption band of a picture: a light rule, then the lines.
void draw_caption(Image& img, const Shot& shot, int width, int height, int lines, const Font* font) {
  if (!font || lines == 0) return;
  int band = caption_band_height(height, lines);
  int px = caption_pixel_size(height);
  int top = height - band;
  for (int x = 0; x < width; ++x) {  // a light rule above the caption
    std::uint8_t* p = img.at(x, top);
    p[0] = p[1] = p[2] = 205;
  }
  int line_h = static_cast<int>(std::lround(1.3 * px));
  int pad = px;
  int baseline = top + px / 2 + font->ascender();
  for (std::size_t k = 0; k < shot.caption.size() && static_cast<int>(k) < lines; ++k) {
    std::string text = font->fit(shot.caption[k], width - 2 * pad);
    font->draw(img, pad, baseline + static_cast<int>(k) * line_h, text, {k == 0 ? std::uint8_t(20) : std::uint8_t(55),
                                                                     k == 0 ? std::uint8_t(20) : std::uint8_t(55),
                                                                     k == 0 ? std::uint8_t(24) : std::uint8_t(60)});
  }
}

}  // namespace

Image picture(Renderer& r, const Shot& shot, int width, int height, int caption_lines, const Font* font,
              Visibility* visibility) {
  int lines = font ? caption_lines : 0;
  Rect vp = viewport_for(width, height, lines);
  Image img = visibility ? ghosted_picture(r, shot, width, height, vp, visibility) : r.render(shot, width, height, vp);
  draw_caption(img, shot, width, height, lines, font);
  return img;
}

Image labelled_picture(Renderer& r, const Geometry& g, const Shot& shot, int width, int height, int caption_lines,
                       const Font* caption_font, const Font& label_font, LabelLayout* layout) {
  int lines = caption_font ? caption_lines : 0;
  Rect vp = viewport_for(width, height, lines);
  SlotImage ids;   // from the picture's own geometry pass: no second drawing of the parts
  Image img = r.render(shot, width, height, vp, &ids);
  LabelLayout l = layout_part_labels(g, shot, ids, vp, label_font);
  Shot with_note = shot;
  if (!with_note.caption.empty()) with_note.caption[0] += label_caption_note(l);
  draw_caption(img, with_note, width, height, lines, caption_font);
  draw_part_labels(img, l, label_font);
  if (layout) *layout = std::move(l);
  return img;
}

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
// CPU seconds of the whole process (all threads: llvmpipe renders on LP_NUM_THREADS threads).
double cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// A line on stderr, through the stage's Progress (above its bar on a terminal).
void say(const RenderSettings& s, Progress& progress, int level, const std::string& msg) {
  if (s.verbosity >= level) progress.line(msg);
}

std::string seconds(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f s", x);
  return b;
}

// Renames `a` and `b` into each other atomically (Linux renameat2 RENAME_EXCHANGE); false if unsupported.
bool exchange(const fs::path& a, const fs::path& b) {
#ifdef RENAME_EXCHANGE
  return ::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0;
#else
  (void)a;
  (void)b;
  return false;
#endif
}

// Removes whatever a previous run left (best effort); true if something was there.
bool remove_outputs(const fs::path& work) {
  std::error_code ec;
  bool any = false;
  for (const char* name : {"steps", "exploded.png", "assembled.png", kViewerGlb}) {
    fs::path p = work / name;
    if (fs::exists(fs::symlink_status(p, ec))) {
      any = true;
      fs::remove_all(p, ec);
    }
  }
  return any;
}

struct Staging {
  fs::path dir;
  ~Staging() {
    std::error_code ec;
    if (!dir.empty()) fs::remove_all(dir, ec);
  }
};

// The viewer's GLB (render/glb.h) into the staging folder.
void write_steps_glb(const RenderSettings& st, Progress& progress, const Geometry& g, const Plan& plan,
                     const Pictures& pics, const Palette& palette, const fs::path& staging) {
  progress.set("writing the 3D viewer's steps.glb");
  auto t0 = Clock::now();
  GlbStats gs;
  write_file_atomic((staging / kViewerGlb).string(), viewer_glb(g, plan, pics, palette, &gs));
  say(st, progress, 2, std::string(kViewerGlb) + " " + std::to_string(gs.bytes) + " bytes, " + std::to_string(gs.triangles) +
                           " triangles, " + std::to_string(gs.vertices) + " vertices, " + std::to_string(gs.animations) +
                           " animations, " + seconds(since(t0)));
}

// The fonts of the pictures: the captions' (none with --no-captions) and the part labels' on exploded.png
// (none with --no-labels, or when no font is found with --no-captions).
struct Fonts {
  std::unique_ptr<Font> caption, labels;
};

Fonts load_fonts(const RenderSettings& st, Progress& progress, RenderReport& rep) {
  Fonts fonts;
  if (st.captions) {
    rep.font = find_caption_font();
    fonts.caption = std::make_unique<Font>(rep.font, caption_pixel_size(st.height));
    say(st, progress, 2, "caption font " + rep.font);
  }
  if (st.labels) {
    try {
      std::string f = st.captions ? rep.font : find_caption_font();
      fonts.labels = std::make_unique<Font>(f, label_pixel_size(st.height));
    } catch (const InputError& e) {   // --no-captions promises that no font is needed
      say(st, progress, 1, std::string("exploded.png without part labels: ") + e.what());
    }
  }
  return fonts;
}

// Staging folders left by a render that died (its process is gone) are removed; then this render's
// staging folder inside OUT (same file system: the renames are atomic), with its steps/.
void make_staging(const RenderSettings& st, const fs::path& work, Staging& staging) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(work, ec)) {
    std::string n = e.path().filename().string();
    const std::string prefix = ".render.tmp.";
    if (n.rfind(prefix, 0) != 0) continue;
    long pid = std::strtol(n.c_str() + prefix.size(), nullptr, 10);
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code ec2;
      fs::remove_all(e.path(), ec2);
    }
  }
  staging.dir = work / (".render.tmp." + std::to_string(::getpid()));
  fs::remove_all(staging.dir, ec);
  if (!fs::create_directories(staging.dir / "steps", ec))
    throw InputError(st.work_dir + ": cannot write here: " + (ec ? ec.message() : std::string("cannot create a folder")));
}
// OUT/steps/visibility.json: per step picture its visible fraction (after ghosts), the fraction before,
// and the parts drawn as ghosts (docs/render.md); the report copies `visible_fraction` into report.json.
void write_visibility(const Geometry& g, const Pictures& pics, const RenderReport& rep, const fs::path& file) {
  json steps = json::array();
  for (std::size_t k = 0; k < rep.visibility.size() && k < pics.steps.size(); ++k) {
    const Visibility& v = rep.visibility[k];
    json ghosts = json::array();
    for (int i : v.ghosted) ghosts.push_back(g.assembly().parts[static_cast<std::size_t>(pics.steps[k].items[i].part)].name);
    steps.push_back({{"step", pics.steps[k].step}, {"visible_fraction", v.after}, {"visible_without_ghosts", v.before},
                     {"silhouette_pixels", v.silhouette}, {"ghosts", ghosts}});
  }
  write_file_atomic(file.string(), json{{"steps", steps}}.dump(2) + "\n");
}


// Draws every picture into the staging folder: the steps, exploded.png, assembled.png; their times into rep.
void draw_images(const RenderSettings& st, Progress& progress, Renderer& renderer, const Geometry& g, const Pictures& pics,
                 const Fonts& fonts, const fs::path& staging, RenderReport& rep) {
  const long total_images = static_cast<long>(pics.steps.size()) + 2;
  int images = 0;
  double rest = 0;
  double rest_cpu = 0;
  auto emit = [&](const Shot& shot, int lines, const fs::path& rel, const Font* labels = nullptr) {
    progress.set("drawing images", images, total_images);
    auto t0 = Clock::now();
    double c0 = cpu_seconds();
    Visibility vis;
    bool step = shot.step > 0;
    Image img = labels ? labelled_picture(renderer, g, shot, st.width, st.height, lines, fonts.caption.get(), *labels)
                       : picture(renderer, shot, st.width, st.height, lines, fonts.caption.get(), step ? &vis : nullptr);
    if (step) rep.visibility.push_back(vis);
    write_file_atomic((staging / rel).string(), encode_png(img));
    double dt = since(t0), dc = cpu_seconds() - c0;
    if (images == 0) {
      rep.seconds_first_image = dt;
    } else {
      rest += dt;
      rest_cpu += dc;
    }
    ++images;
    say(st, progress, 2, rel.string() + " " + seconds(dt) + ", " + seconds(dc) + " CPU");
  };
  for (const auto& s : pics.steps) emit(s, pics.step_caption_lines, fs::path("steps") / (s.name + ".png"));
  emit(pics.exploded, st.captions ? static_cast<int>(pics.exploded.caption.size()) : 0, "exploded.png", fonts.labels.get());
  emit(pics.assembled, st.captions ? static_cast<int>(pics.assembled.caption.size()) : 0, "assembled.png");
  rep.step_images = static_cast<int>(pics.steps.size());
  write_visibility(g, pics, rep, staging / "steps" / "visibility.json");
  rep.seconds_per_image_after_first = images > 1 ? rest / (images - 1) : 0;
  rep.cpu_seconds_per_image_after_first = images > 1 ? rest_cpu / (images - 1) : 0;
}

// Swaps the new images in: steps/ as a whole, then the two product views (and steps.glb); lists them in rep.
void swap_images_in(const RenderSettings& st, const fs::path& work, const fs::path& staging, const Pictures& pics,
                    RenderReport& rep) {
  std::error_code ec;
  fs::path steps = work / "steps", new_steps = staging / "steps";
  if (fs::exists(fs::symlink_status(steps, ec))) {
    if (!exchange(new_steps, steps)) {
      fs::path old = staging / "steps.old";
      fs::rename(steps, old, ec);
      if (ec) throw InputError((work / "steps").string() + ": cannot replace: " + ec.message());
      fs::rename(new_steps, steps, ec);
    }
  } else {
    fs::rename(new_steps, steps, ec);
  }
  if (ec) throw InputError(steps.string() + ": cannot move the new images in: " + ec.message());
  if (!st.glb) fs::remove(work / kViewerGlb, ec);   // an earlier one would not match this plan
  for (const char* f : {"exploded.png", "assembled.png", kViewerGlb}) {
    if (std::string(f) == kViewerGlb && !st.glb) continue;
    fs::rename(staging / f, work / f, ec);
    if (ec) throw InputError((work / f).string() + ": cannot move the new image in: " + ec.message());
  }
  for (const auto& s : pics.steps) rep.files.push_back("steps/" + s.name + ".png");
  rep.files.push_back("exploded.png");
  rep.files.push_back("assembled.png");
  if (st.glb) rep.files.push_back(kViewerGlb);
}

}  // namespace

RenderReport render_work_dir(const RenderSettings& st) {
  auto t_start = Clock::now();
  Progress progress("render", st.verbosity >= 1);
  progress.set("reading the work files");
  RenderReport rep;
  if (st.width < 16 || st.height < 16 || st.width > 8192 || st.height > 8192)
    throw InputError("--size " + std::to_string(st.width) + "x" + std::to_string(st.height) +
                     ": width and height must be between 16 and 8192 pixels");
  fs::path work(st.work_dir);
  std::error_code ec;
  if (!fs::is_directory(work, ec)) throw InputError(st.work_dir + ": not a directory (expected a work directory OUT)");
  bool cleaned = false;
  try {
    const std::string afile = (work / kAssemblyFile).string(), mfile = (work / kMeshStoreFile).string(),
                      pfile = (work / kPlanFile).string();
    Assembly a = assembly_from_json(read_json_file(afile), afile);
    std::vector<Mesh> meshes = read_mesh_store(mfile, a);
    Plan plan = plan_from_json(read_json_file(pfile), pfile);
    validate_plan(a, plan, pfile);
    std::size_t tris = 0;
    for (const auto& m : meshes) tris += m.triangles.size();
    say(st, progress, 1, (a.name.empty() ? std::string("product") : a.name) + ": " + std::to_string(a.parts.size()) + " parts, " +
                   std::to_string(tris) + " triangles, " + std::to_string(plan.steps.size()) + " steps, " +
                   std::to_string(st.width) + "x" + std::to_string(st.height));
    Fonts fonts = load_fonts(st, progress, rep);
    Staging staging;
    make_staging(st, work, staging);

    Geometry g(a, meshes);
    Renderer renderer(g);
    rep.gl_version = renderer.gl_version();
    say(st, progress, 2, "OpenGL " + rep.gl_version);

    progress.set(st.best_view ? "composing the pictures (choosing the best view per step)" : "composing the pictures");
    Pictures pics = plan_pictures(g, plan, st.width, st.height, st.captions, st.best_view ? &renderer : nullptr);
    draw_images(st, progress, renderer, g, pics, fonts, staging.dir, rep);
    if (st.glb) write_steps_glb(st, progress, g, plan, pics, renderer.palette(), staging.dir);
    swap_images_in(st, work, staging.dir, pics, rep);
  } catch (...) {
    cleaned = remove_outputs(work);
    if (cleaned) say(st, progress, 1, "removed the images of an earlier run from " + st.work_dir + " (so that none looks current)");
    throw;
  }
  rep.seconds_total = since(t_start);
  say(st, progress, 1, "wrote " + std::to_string(rep.step_images) + " step images, exploded.png and assembled.png to " +
                 st.work_dir + " in " + seconds(rep.seconds_total) +
                 (rep.step_images + 2 > 1 ? " (" + seconds(rep.seconds_per_image_after_first) + " per image after the first)"
                                          : std::string()));
  return rep;
}

}  // namespace asmplan::render
