// Tests of render/: step pictures of small hand-made products (a stack of three blocks with a two-step
// plan, a peg pushed sideways into a block), checked against the ID buffer of the same view: one image
// per step at the requested size, none blank, the highlight colour exactly where the moving part is, the
// arrow and tool glyph drawn where they project, the exploded stack separated along the up axis; plan
// validation, stale images, determinism and the executable's exit codes.
#include "core/error.h"
#include "core/io.h"
#include "render/glb.h"
#include "render/render.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>

using namespace asmplan;
using namespace asmplan::render;
namespace fs = std::filesystem;

namespace {

// A box [lo, hi] with outward counter-clockwise triangles.
Mesh box(Vec3 lo, Vec3 hi) {
  Mesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.push_back(Vec3(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z()));
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

struct Product {
  Assembly a;
  std::vector<Mesh> meshes;
  Plan plan;
};

void add_part(Product& p, const std::string& name, const Mesh& m, const std::string& kind = "part") {
  Part part;
  part.id = static_cast<int>(p.a.parts.size());
  part.name = name;
  part.kind = kind;
  part.triangles = m.triangles.size();
  part.vertices = m.vertices.size();
  part.box = bounds(m);
  part.volume = signed_volume(m);
  p.a.parts.push_back(part);
  p.meshes.push_back(m);
}

Step step(int index, std::vector<std::string> moving, std::vector<std::string> base, Vec3 d,
          std::vector<std::string> tools = {}, std::string fastener = "") {
  Step s;
  s.index = index;
  s.moving = std::move(moving);
  s.base = std::move(base);
  s.insert_direction = d;
  s.tools = std::move(tools);
  s.fastener = std::move(fastener);
  return s;
}

// Three blocks stacked along +Z; block2 then block3 are lowered onto the stack (insertion along -Z).
Product stack() {
  Product p;
  p.a.name = "stack";
  p.a.tolerance = 0.01;
  add_part(p, "block1", box({0, 0, 0}, {40, 30, 10}));
  add_part(p, "block2", box({5, 5, 10}, {35, 25, 20}));
  add_part(p, "block3", box({0, 0, 20}, {40, 30, 30}));
  p.plan.steps = {step(1, {"block2"}, {"block1"}, {0, 0, -1}),
                  step(2, {"block3"}, {"block1", "block2"}, {0, 0, -1}, {"hex key 4"})};
  TreeNode b1{{"block1"}, 0, {}, ""}, b2{{"block2"}, 0, {}, ""}, b3{{"block3"}, 0, {}, ""};
  TreeNode n12{{"block1", "block2"}, 1, {b1, b2}, ""};
  p.plan.tree = TreeNode{{"block1", "block2", "block3"}, 2, {n12, b3}, ""};
  return p;
}

// A peg pushed along +X against the -X face of a block.
Product side_peg() {
  Product p;
  p.a.name = "side-peg";
  p.a.tolerance = 0.01;
  add_part(p, "block", box({0, 0, 0}, {30, 30, 30}));
  add_part(p, "peg", box({-12, 10, 10}, {0, 20, 20}));
  p.plan.steps = {step(1, {"peg"}, {"block"}, {1, 0, 0})};
  p.plan.tree = TreeNode{{"block", "peg"}, 1, {TreeNode{{"block"}, 0, {}, ""}, TreeNode{{"peg"}, 0, {}, ""}}, ""};
  return p;
}

// Work folders are per process (test binaries of several build trees may run at once) and removed at
// the end of the run.
std::vector<fs::path>& created() {
  static std::vector<fs::path> dirs;
  return dirs;
}
struct RemoveWorkFolders : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    for (const auto& d : created()) fs::remove_all(d, ec);
  }
};
[[maybe_unused]] ::testing::Environment* const remove_work_folders = ::testing::AddGlobalTestEnvironment(new RemoveWorkFolders);

fs::path work_dir(const std::string& name, const Product& p) {
  fs::path d = fs::temp_directory_path() / ("asmplan_test_render_" + name + "." + std::to_string(::getpid()));
  created().push_back(d);
  fs::remove_all(d);
  fs::create_directories(d);
  write_json_file((d / kAssemblyFile).string(), to_json(p.a));
  write_mesh_store((d / kMeshStoreFile).string(), p.meshes);
  write_json_file((d / kPlanFile).string(), to_json(p.plan));
  return d;
}

RenderSettings small(const fs::path& d) {
  RenderSettings s;
  s.work_dir = d.string();
  s.width = 320;
  s.height = 240;
  s.verbosity = 0;
  return s;
}

bool white(const std::uint8_t* p) { return p[0] >= 250 && p[1] >= 250 && p[2] >= 250; }
bool highlight(const std::uint8_t* p) { return p[2] > p[0] + 50 && p[2] > p[1] + 20; }
bool neutral(const std::uint8_t* p) { return std::abs(p[2] - p[0]) < 25 && std::abs(p[1] - p[0]) < 25; }
bool arrow_red(const std::uint8_t* p) { return p[0] > p[1] + 70 && p[0] > p[2] + 70; }
bool amber(const std::uint8_t* p) { return p[0] > p[2] + 90 && p[1] > p[2] + 50; }

// Pixels whose slot and every neighbour within 2 pixels show `want` on one face (same normal, when the
// ID buffer has normals): away from outlines, part boundaries and sharp edges.
bool interior(const SlotImage& ids, int x, int y, const std::function<bool(std::uint32_t)>& want) {
  const std::size_t c = std::size_t(y) * ids.width + x;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx) {
      int u = x + dx, v = y + dy;
      if (u < 0 || v < 0 || u >= ids.width || v >= ids.height || !want(ids.at(u, v))) return false;
      if (!ids.normal.empty()) {
        const auto &a = ids.normal[c], &b = ids.normal[std::size_t(v) * ids.width + u];
        if (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] < 0.99f) return false;
      }
    }
  return true;
}

// Screen pixel of a world point in `shot`'s camera within the viewport `vp` of the picture.
std::pair<double, double> project(const Shot& shot, const Rect& vp, const Vec3& p) {
  const Camera& c = shot.camera;
  double hw = c.half_height * vp.w / vp.h;
  double x = (p - c.center).dot(c.right), y = (p - c.center).dot(c.up);
  return {vp.x + (x / hw + 1) * 0.5 * vp.w, vp.y + (1 - y / c.half_height) * 0.5 * vp.h};
}

// For every step picture written in `d`: the highlight colour covers the faces the ID buffer shows for
// the moving part, the built parts are neutral, and the highlight appears nowhere else.
void expect_highlight_matches_id_buffer(const Product& p, const fs::path& d, int min_moving_px, int W = 320, int H = 240) {
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, W, H, true);
  Renderer renderer(g);
  ASSERT_EQ(pics.steps.size(), p.plan.steps.size());
  for (std::size_t k = 0; k < pics.steps.size(); ++k) {
    SCOPED_TRACE("step " + std::to_string(k + 1));
    const Shot& shot = pics.steps[k];
    Image img = read_png((d / "steps" / (shot.name + ".png")).string());
    SlotImage ids = renderer.render_slots(shot, W, H, viewport_for(W, H, pics.step_caption_lines), true);
    EXPECT_EQ(img.width, W);
    auto is_moving = [&](std::uint32_t s) { return s >= 1 && s <= shot.items.size() && shot.items[s - 1].role == Role::Moving; };
    auto is_rest = [&](std::uint32_t s) { return s >= 1 && s <= shot.items.size() && shot.items[s - 1].role != Role::Moving; };
    int moving = 0, moving_hl = 0, built = 0, built_neutral = 0, hl_total = 0, hl_on_moving = 0;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        if (highlight(img.at(x, y))) {
          ++hl_total;
          hl_on_moving += is_moving(ids.at(x, y));
        }
        if (interior(ids, x, y, is_moving)) {
          ++moving;
          moving_hl += highlight(img.at(x, y));
        } else if (interior(ids, x, y, is_rest)) {
          ++built;
          built_neutral += neutral(img.at(x, y));
        }
      }
    EXPECT_GE(moving, min_moving_px);
    EXPECT_GT(built, 300);
    EXPECT_GE(moving_hl, 0.98 * moving) << "the highlight colour must cover the moving part";
    EXPECT_GE(built_neutral, 0.98 * built) << "the built subassembly is neutral";
    EXPECT_GE(hl_on_moving, 0.95 * hl_total) << "no highlight colour outside the moving part";
  }
}

Product load(const fs::path& d) {
  Product p;
  p.a = assembly_from_json(read_json_file((d / kAssemblyFile).string()), "assembly.json");
  p.meshes = read_mesh_store((d / kMeshStoreFile).string(), p.a);
  p.plan = plan_from_json(read_json_file((d / kPlanFile).string()), "plan.json");
  return p;
}

fs::path copy_fixture(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("asmplan_test_render_fixture_" + name + "." + std::to_string(::getpid()));
  created().push_back(d);
  fs::remove_all(d);
  fs::create_directories(d);
  for (const char* f : {kAssemblyFile, kMeshStoreFile, kPlanFile})
    fs::copy_file(fs::path(ASMPLAN_TEST_DATA) / "render" / name / f, d / f);
  return d;
}

}  // namespace

TEST(Render, OneImagePerStepWithTheRequestedSizeNoneBlank) {
  Product p = stack();
  fs::path d = work_dir("steps", p);
  RenderReport r = render_work_dir(small(d));
  EXPECT_EQ(r.step_images, 2);
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(d / "steps")) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"step-001.png", "step-002.png", "visibility.json"}));
  for (const char* f : {"steps/step-001.png", "steps/step-002.png", "exploded.png", "assembled.png"}) {
    SCOPED_TRACE(f);
    Image img = read_png((d / f).string());
    EXPECT_EQ(img.width, 320);
    EXPECT_EQ(img.height, 240);
    int dark = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) dark += !white(img.at(x, y));
    EXPECT_GT(dark, 320 * 240 / 20) << "the picture is (nearly) blank";
  }
  EXPECT_FALSE(fs::exists(d / ("steps.tmp")));
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".render.tmp"), std::string::npos) << "staging folder left behind";
}

TEST(Render, HighlightCoversTheMovingPartOfTheIdBuffer) {
  Product p = stack();
  fs::path d = work_dir("highlight", p);
  render_work_dir(small(d));
  expect_highlight_matches_id_buffer(p, d, 300);
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, true);
  for (std::size_t k = 0; k < pics.steps.size(); ++k) {
    // Displaced back along the insertion path (up): the moving block is above the built stack.
    const Item& m = pics.steps[k].items.back();
    ASSERT_EQ(m.role, Role::Moving);
    EXPECT_GT(g.part_box(m.part).min.z() + m.offset.z(), 10.0 * static_cast<double>(k + 1));
    EXPECT_NEAR(m.offset.x(), 0, 1e-9);
    EXPECT_NEAR(m.offset.y(), 0, 1e-9);
  }
  // One camera for every step.
  EXPECT_EQ(pics.steps[0].camera.center, pics.steps[1].camera.center);
  EXPECT_EQ(pics.steps[0].camera.half_height, pics.steps[1].camera.half_height);
}

TEST(Render, TreePlanMovesABuiltSubassembly) {
  // Step 1 builds {block2, block3} on its own; step 2 lowers it onto block1. The step 2 picture must not
  // keep block2 in place from step 1's layer: it is compared with a full ID-buffer render.
  Product p = stack();
  p.plan.steps = {step(1, {"block3"}, {"block2"}, {0, 0, -1}), step(2, {"block2", "block3"}, {"block1"}, {0, 0, -1})};
  TreeNode b1{{"block1"}, 0, {}, ""}, b2{{"block2"}, 0, {}, ""}, b3{{"block3"}, 0, {}, ""};
  TreeNode n23{{"block2", "block3"}, 1, {b2, b3}, ""};
  p.plan.tree = TreeNode{{"block1", "block2", "block3"}, 2, {b1, n23}, ""};
  fs::path d = work_dir("tree", p);
  render_work_dir(small(d));
  expect_highlight_matches_id_buffer(p, d, 300);
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, true);
  ASSERT_EQ(pics.steps[0].items.size(), 2u);  // step 1: block1 is not assembled yet
  ASSERT_EQ(pics.steps[1].items.size(), 3u);
  EXPECT_EQ(pics.steps[1].items[1].role, Role::Moving);
  EXPECT_EQ(pics.steps[1].items[1].offset, pics.steps[1].items[2].offset);  // they move together
}

TEST(Render, ImportedBoltedSample) {
  // Real importer output: base, cover, four socket screws placed with the hex key.
  fs::path d = copy_fixture("bolted");
  Product p = load(d);
  RenderSettings big = small(d);  // a screw is small: 640x480 shows its faces over several pixels
  big.width = 640;
  big.height = 480;
  RenderReport r = render_work_dir(big);
  EXPECT_EQ(r.step_images, 5);
  expect_highlight_matches_id_buffer(p, d, 40, 640, 480);
  render_work_dir(small(d));
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, true);
  for (std::size_t k = 1; k < pics.steps.size(); ++k) {
    SCOPED_TRACE("step " + std::to_string(k + 1));
    const Shot& shot = pics.steps[k];
    std::string all;
    for (const auto& l : shot.caption) all += l + "\n";
    EXPECT_NE(all.find("fastener screw_" + std::to_string(k)), std::string::npos) << all;
    EXPECT_NE(all.find("tool hex-key-3"), std::string::npos) << all;
    ASSERT_EQ(shot.glyphs.size(), 2u);
    Image img = read_png((d / "steps" / (shot.name + ".png")).string());
    int tool = 0, arrow = 0;
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x) {
        tool += amber(img.at(x, y));
        arrow += arrow_red(img.at(x, y));
      }
    EXPECT_GT(tool, 10);
    EXPECT_GT(arrow, 10);
    // The screw waits above the cover (z 26), on its own axis.
    const Item& m = shot.items.back();
    EXPECT_GT(g.part_box(m.part).min.z() + m.offset.z(), 26.0);
  }
  // Exploded: every screw above the cover, the cover above the base.
  Rect vp = viewport_for(320, 240, 1);
  Renderer renderer(g);
  SlotImage ids = renderer.render_slots(pics.exploded, 320, 240, vp);
  std::map<std::string, std::pair<int, int>> rows;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x)
      if (std::uint32_t s = ids.at(x, y); s >= 1 && s <= pics.exploded.items.size()) {
        const std::string& n = p.a.parts[pics.exploded.items[s - 1].part].name;
        auto it = rows.emplace(n, std::make_pair(y, y)).first;
        it->second.first = std::min(it->second.first, y);
        it->second.second = std::max(it->second.second, y);
      }
  ASSERT_EQ(rows.size(), 6u);
  for (int k = 1; k <= 4; ++k) EXPECT_LT(rows["screw_" + std::to_string(k)].second, rows["cover"].first);
  EXPECT_LT(rows["cover"].second, rows["base"].first);
}

TEST(Render, ArrowAndToolGlyphAreDrawnWhereTheyProject) {
  Product p = stack();
  fs::path d = work_dir("arrow", p);
  render_work_dir(small(d));
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, true);
  const Shot& shot = pics.steps[1];  // has a tool
  ASSERT_EQ(shot.glyphs.size(), 2u);
  Rect vp = viewport_for(320, 240, pics.step_caption_lines);
  Image img = read_png((d / "steps/step-002.png").string());
  // The region the arrow projects to, from its end points and head radius.
  for (std::size_t k = 0; k < 2; ++k) {
    const Glyph& gl = shot.glyphs[k];
    SCOPED_TRACE(k == 0 ? "arrow" : "tool");
    auto a = project(shot, vp, gl.from), b = project(shot, vp, gl.to);
    double rpx = 3 * gl.radius / shot.camera.half_height * 0.5 * vp.h + 2;
    int inside = 0, outside = 0;
    for (int y = 0; y < 240; ++y)
      for (int x = 0; x < 320; ++x) {
        bool colour = k == 0 ? arrow_red(img.at(x, y)) : amber(img.at(x, y));
        if (!colour) continue;
        bool in = x >= std::min(a.first, b.first) - rpx && x <= std::max(a.first, b.first) + rpx &&
                  y >= std::min(a.second, b.second) - rpx && y <= std::max(a.second, b.second) + rpx;
        (in ? inside : outside) += 1;
      }
    EXPECT_GT(inside, 15) << "glyph colour missing where the glyph projects";
    EXPECT_EQ(outside, 0);
  }
  // The arrow points along the insertion direction (down the screen here) and sits between the parts.
  EXPECT_GT((shot.glyphs[0].to - shot.glyphs[0].from).normalized().dot(Vec3(0, 0, -1)), 0.99);
  EXPECT_GT(shot.glyphs[0].to.z(), 20.0);
  // The ID buffer sees the arrow in front of everything.
  Renderer renderer(g);
  SlotImage ids = renderer.render_slots(shot, 320, 240, vp);
  std::uint32_t arrow_slot = static_cast<std::uint32_t>(1 + shot.items.size());
  int n = 0;
  for (auto s : ids.slot) n += s == arrow_slot;
  EXPECT_GT(n, 15);
}

TEST(Render, ExplodedStackIsSeparatedAlongUp) {
  Product p = stack();
  fs::path d = work_dir("exploded", p);
  render_work_dir(small(d));
  Image img = read_png((d / "exploded.png").string());
  Rect vp = viewport_for(320, 240, 1);
  // Rows of the 3D viewport holding anything but white, as runs: three blocks, white rows between.
  std::vector<std::pair<int, int>> runs;
  for (int y = vp.y; y < vp.y + vp.h; ++y) {
    bool any = false;
    for (int x = 0; x < img.width && !any; ++x) any = !white(img.at(x, y));
    if (any) {
      if (!runs.empty() && runs.back().second == y - 1)
        runs.back().second = y;
      else
        runs.push_back({y, y});
    }
  }
  ASSERT_EQ(runs.size(), 3u) << "expected three separate blocks";
  for (std::size_t k = 1; k < runs.size(); ++k) EXPECT_GE(runs[k].first - runs[k - 1].second - 1, 3) << "gap " << k;
  // Top to bottom: block3, block2, block1 (the ID buffer says which is which).
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, true);
  Renderer renderer(g);
  SlotImage ids = renderer.render_slots(pics.exploded, 320, 240, vp);
  for (std::size_t k = 0; k < 3; ++k) {
    int y = (runs[k].first + runs[k].second) / 2, part = -1;
    for (int x = 0; x < 320 && part < 0; ++x)
      if (ids.at(x, y)) part = pics.exploded.items[ids.at(x, y) - 1].part;
    EXPECT_EQ(part, static_cast<int>(2 - k));
  }
}

TEST(Render, BackFaceCullingDoesNotChangeThePicture) {
  // Closed, outward parts are drawn with back faces culled; the ID buffer (slots and depth) must be the
  // one of drawing every face, which a wrong winding convention would break (we would see far faces).
  for (bool real : {false, true}) {
    SCOPED_TRACE(real ? "bolted" : "stack");
    Product p = real ? load(fs::path(ASMPLAN_TEST_DATA) / "render" / "bolted") : stack();
    Geometry g(p.a, p.meshes);
    Pictures pics = plan_pictures(g, p.plan, 320, 240, true);
    Renderer r(g);
    Rect vp = viewport_for(320, 240, 1);
    for (const Shot* s : {&pics.assembled, &pics.exploded}) {
      r.set_back_face_culling(true);
      SlotImage a = r.render_slots(*s, 320, 240, vp, true);
      r.set_back_face_culling(false);
      SlotImage b = r.render_slots(*s, 320, 240, vp, true);
      EXPECT_EQ(a.slot, b.slot);
      int far = 0;
      for (std::size_t i = 0; i < a.depth.size(); ++i) far += a.depth[i] > b.depth[i] + 1e-6f;
      EXPECT_LE(far, 4) << "only single silhouette pixels may differ (where rasterisation gives a grazing back face)";
      r.set_back_face_culling(true);
      EXPECT_EQ(encode_png(r.render(*s, 320, 240, vp)), [&] {
        r.set_back_face_culling(false);
        return encode_png(r.render(*s, 320, 240, vp));
      }());
    }
  }
}

TEST(Render, SameInputSameBytes) {
  Product p = stack();
  fs::path d = work_dir("determinism", p);
  render_work_dir(small(d));
  std::string a = read_file((d / "steps/step-002.png").string()), e = read_file((d / "exploded.png").string());
  render_work_dir(small(d));
  EXPECT_EQ(a, read_file((d / "steps/step-002.png").string()));
  EXPECT_EQ(e, read_file((d / "exploded.png").string()));
  EXPECT_EQ(a.find("tIME"), std::string::npos);
}

TEST(Render, CaptionBandHoldsTextAndNoCaptionsUsesTheWholePicture) {
  EXPECT_FALSE(find_caption_font().empty());
  Product p = stack();
  fs::path d = work_dir("captions", p);
  render_work_dir(small(d));
  Image img = read_png((d / "steps/step-002.png").string());
  int band = caption_band_height(240, 3);
  ASSERT_GT(band, 20);
  int ink = 0;
  for (int y = 240 - band + 2; y < 240; ++y)
    for (int x = 0; x < 320; ++x) ink += img.at(x, y)[0] < 128;
  EXPECT_GT(ink, 100) << "caption text";
  RenderSettings s = small(d);
  s.captions = false;
  render_work_dir(s);
  Image bare = read_png((d / "steps/step-002.png").string());
  EXPECT_EQ(viewport_for(320, 240, 0).h, 240);
  // Without a band the product is framed on the whole picture: it reaches lower than the band's top.
  int lowest = -1;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x)
      if (!white(bare.at(x, y))) lowest = y;
  EXPECT_GT(lowest, 240 - band) << "without captions the 3D view uses the whole height";
}

TEST(Render, CaptionFontFallsBackToFontconfigAndFailsClearly) {
  // Without the Debian path: fontconfig's sans-serif, a file FreeType loads.
  std::string f = find_caption_font("/nonexistent/DejaVuSans.ttf");
  EXPECT_TRUE(fs::is_regular_file(f)) << f;
  Font font(f, 14);
  EXPECT_GT(font.text_width("Step 1"), 20);
  EXPECT_EQ(font.fit("a rather long caption line", 60).substr(font.fit("a rather long caption line", 60).size() - 3),
            "\xE2\x80\xA6");
  // No font at all (an empty fontconfig configuration): a clear error that points at --no-captions.
  fs::path conf = fs::temp_directory_path() / ("asmplan_test_render_empty_fonts." + std::to_string(::getpid()) + ".conf");
  created().push_back(conf);
  std::ofstream(conf) << "<?xml version=\"1.0\"?>\n<!DOCTYPE fontconfig SYSTEM \"fonts.dtd\">\n<fontconfig></fontconfig>\n";
  const char* old = std::getenv("FONTCONFIG_FILE");
  std::string saved = old ? old : "";
  ::setenv("FONTCONFIG_FILE", conf.c_str(), 1);
  try {
    find_caption_font("/nonexistent/DejaVuSans.ttf");
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--no-captions"), std::string::npos) << e.what();
  }
  if (old)
    ::setenv("FONTCONFIG_FILE", saved.c_str(), 1);
  else
    ::unsetenv("FONTCONFIG_FILE");
}

TEST(Render, CaptionNamesStepPartsDirectionAndTool) {
  Product p = stack();
  Geometry g(p.a, p.meshes);
  auto shots = step_shots(g, p.plan, default_view(p.a.up));
  ASSERT_EQ(shots.size(), 2u);
  std::string all;
  for (const auto& l : shots[1].caption) all += l + "\n";
  EXPECT_NE(all.find("Step 2 of 2"), std::string::npos) << all;
  EXPECT_NE(all.find("block3"), std::string::npos) << all;
  EXPECT_NE(all.find("block1, block2"), std::string::npos) << all;
  EXPECT_NE(all.find("-Z (down)"), std::string::npos) << all;
  EXPECT_NE(all.find("hex key 4"), std::string::npos) << all;
  // The direction comes before the base parts, so a long list never pushes it off the image (a user's pump).
  EXPECT_LT(shots[1].caption[1].find("direction -Z"), shots[1].caption[1].find("onto block1"));
  EXPECT_EQ(direction_text({0, 0, 1}, {0, 0, 1}), "+Z (up)");
  EXPECT_EQ(direction_text({1, 0, 1}, {0, 0, 1}), "(0.71, 0, 0.71)");
}

TEST(Render, BestViewLooksAtTheMatingFaces) {
  // The peg enters the block's -X face: the default view (from +X, -Y, +Z) cannot see that face.
  Product p = side_peg();
  Geometry g(p.a, p.meshes);
  Renderer renderer(g);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, true, &renderer);
  ASSERT_EQ(pics.steps.size(), 1u);
  EXPECT_LT(pics.steps[0].camera.eye.x(), 0) << "the chosen view must look at the -X side";
  EXPECT_GT(default_view(p.a.up).eye.x(), 0);
  fs::path d = work_dir("bestview", p);
  RenderSettings s = small(d);
  s.best_view = true;
  render_work_dir(s);
  EXPECT_TRUE(fs::exists(d / "steps/step-001.png"));
}

TEST(Render, InfeasiblePartialPlanIsRendered) {
  // An infeasible plan keeps the steps it found (here only step 1, no tree): those are drawn, and the
  // exploded view folds a tree from them, leaving the unplanned block3 in place.
  Product p = stack();
  p.plan.status = "infeasible";
  p.plan.steps.pop_back();
  p.plan.tree = TreeNode{};
  p.plan.locked = {Locked{{"block3"}, "test"}};
  fs::path d = work_dir("infeasible", p);
  RenderReport r = render_work_dir(small(d));
  EXPECT_EQ(r.step_images, 1);
  EXPECT_TRUE(fs::exists(d / "exploded.png"));
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, true);
  ASSERT_EQ(pics.exploded.items.size(), 3u);
  EXPECT_NE(pics.exploded.caption[0].find("(plan infeasible)"), std::string::npos) << pics.exploded.caption[0];
  EXPECT_EQ(pics.exploded.items[2].offset, Vec3::Zero());      // block3: not in the plan, in place
  EXPECT_GT(pics.exploded.items[1].offset.z(), 0.0);           // block2: lifted off block1
}

TEST(Render, NewStepsReplaceTheOldFolderAsAWhole) {
  Product p = stack();
  fs::path d = work_dir("stale", p);
  fs::create_directories(d / "steps");
  std::ofstream(d / "steps/step-009.png") << "stale";
  // A staging folder of a render that died (no such process) is cleaned up too.
  fs::create_directories(d / ".render.tmp.999999999/steps");
  render_work_dir(small(d));
  EXPECT_FALSE(fs::exists(d / "steps/step-009.png"));
  EXPECT_FALSE(fs::exists(d / ".render.tmp.999999999"));
  EXPECT_TRUE(fs::exists(d / "steps/step-002.png"));
}

TEST(Render, BadPlanIsAnInputErrorNamingThePartAndOldImagesGo) {
  Product p = stack();
  fs::path d = work_dir("badplan", p);
  render_work_dir(small(d));
  ASSERT_TRUE(fs::exists(d / "steps/step-001.png"));
  Plan bad = p.plan;
  bad.steps[1].moving = {"block9"};
  write_json_file((d / kPlanFile).string(), to_json(bad));
  try {
    render_work_dir(small(d));
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("block9"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("plan.json"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "steps")) << "images of the earlier plan must not look current";
  EXPECT_FALSE(fs::exists(d / "exploded.png"));
}

TEST(Render, PlanValidationTable) {
  Product base = stack();
  struct Case {
    const char* label;
    std::function<void(Plan&)> edit;
    const char* says;
  };
  std::vector<Case> cases = {
      {"unknown moving part", [](Plan& p) { p.steps[0].moving = {"nope"}; }, "nope"},
      {"unknown base part", [](Plan& p) { p.steps[1].base = {"block1", "ghost"}; }, "ghost"},
      {"unknown fastener", [](Plan& p) { p.steps[1].fastener = "bolt7"; }, "bolt7"},
      {"unknown tree part", [](Plan& p) { p.tree.children[1].parts = {"phantom"}; }, "phantom"},
      {"index out of order", [](Plan& p) { p.steps[1].index = 5; }, "index 5"},
      {"moving and base", [](Plan& p) { p.steps[0].base = {"block1", "block2"}; }, "both moving and base"},
      {"zero direction", [](Plan& p) { p.steps[0].insert_direction = Vec3::Zero(); }, "non-zero"},
      {"part never assembled", [](Plan& p) { p.steps.pop_back(); p.tree = TreeNode{}; }, "block3"},
      {"tree names a missing step", [](Plan& p) { p.tree.step = 7; }, "step 7"},
      {"tree disagrees with the steps", [](Plan& p) { std::swap(p.tree.children[0], p.tree.children[1]); }, "moving child"},
      {"part in two leaves", [](Plan& p) { p.tree.children[1].parts = {"block1"}; }, "two leaves"},
      {"complete plan leaves a part out", [](Plan& p) { p.steps.pop_back(); p.tree = TreeNode{}; },
       "contradicts itself: its status is \"complete\" but part \"block3\", is in no step"},
  };
  EXPECT_NO_THROW(validate_plan(base.a, base.plan, "plan.json"));
  for (const auto& c : cases) {
    SCOPED_TRACE(c.label);
    Plan plan = base.plan;
    c.edit(plan);
    try {
      validate_plan(base.a, plan, "plan.json");
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    }
  }
  // A partial or infeasible plan may leave parts out.
  for (const char* status : {"infeasible", "partial"}) {
    Plan partial = base.plan;
    partial.status = status;
    partial.steps.pop_back();
    partial.tree = TreeNode{};
    EXPECT_NO_THROW(validate_plan(base.a, partial, "plan.json")) << status;
  }
  // A product that is one piece (one joined unit) is complete without a step.
  Plan one = base.plan;
  one.steps.clear();
  one.tree = TreeNode{{"block1", "block2", "block3"}, 0, {}, ""};
  EXPECT_NO_THROW(validate_plan(base.a, one, "plan.json"));
}

TEST(Render, DeepLinearTreeIsWalkedWithoutRecursion) {
  // 3000 blocks stacked along +Z, each lowered onto the one below: the tree is 2999 levels deep. The
  // exploded view lifts every block past the exploded stack under it, so the lifts grow with the height.
  const int n = 3000;
  Product p;
  p.a.name = "tower";
  p.a.tolerance = 0.01;
  TreeNode chain{{"b0"}, 0, {}, ""};
  for (int k = 0; k < n; ++k) {
    std::string name = "b" + std::to_string(k);
    add_part(p, name, box({0, 0, 10.0 * k}, {40, 30, 10.0 * k + 10}));
    if (k == 0) continue;
    p.plan.steps.push_back(step(k, {name}, {"b" + std::to_string(k - 1)}, {0, 0, -1}));
    TreeNode up;
    up.step = k;
    up.children.reserve(2);
    up.children.push_back(std::move(chain));
    up.children.push_back(TreeNode{{name}, 0, {}, ""});
    chain = std::move(up);
  }
  p.plan.tree = std::move(chain);
  EXPECT_NO_THROW(validate_plan(p.a, p.plan, "plan.json"));
  Geometry g(p.a, p.meshes);
  Shot s = exploded_shot(g, p.plan, default_view(p.a.up));
  ASSERT_EQ(s.items.size(), static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) ASSERT_EQ(s.items[static_cast<std::size_t>(k)].part, k);
  EXPECT_EQ(s.items[0].offset, Vec3::Zero());
  for (int k = 1; k < n; ++k)
    ASSERT_GT(s.items[static_cast<std::size_t>(k)].offset.z(), s.items[static_cast<std::size_t>(k - 1)].offset.z()) << k;
}

TEST(Render, ExecutableExitCodes) {
  std::string exe = std::string(ASMPLAN_BIN) + "/asmplan-render";
  if (!fs::exists(exe)) GTEST_SKIP() << exe << " is not built";
  Product p = stack();
  fs::path d = work_dir("exe", p);
  auto run = [&](const std::string& args) {
    int rc = std::system((exe + " " + args + " 2>/dev/null").c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  EXPECT_EQ(run(d.string() + " --size 160x120 -q"), 0);
  EXPECT_TRUE(fs::exists(d / "steps/step-002.png"));
  EXPECT_EQ(run(d.string() + " --size 12"), 64);
  EXPECT_EQ(run((d / "missing").string() + " -q"), 2);
  // No usable OSMesa driver (Mesa crashes on an unknown GALLIUM_DRIVER; the probe turns that into exit 2).
  int rc = std::system(("GALLIUM_DRIVER=no-such-driver " + exe + " " + d.string() + " -q 2>/dev/null").c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 2);
  EXPECT_FALSE(fs::exists(d / "steps")) << "no images of an earlier run left to look current";
  Plan bad = p.plan;
  bad.steps[0].base = {"block0"};
  write_json_file((d / kPlanFile).string(), to_json(bad));
  EXPECT_EQ(run(d.string() + " -q"), 2);
  // A complete plan with a part in no step contradicts itself: bad input (2), the part named.
  Plan gap = p.plan;
  gap.steps.pop_back();
  gap.tree = TreeNode{};
  write_json_file((d / kPlanFile).string(), to_json(gap));
  fs::path err = d / "stderr.txt";
  int rc2 = std::system((exe + " " + d.string() + " -q 2>" + err.string()).c_str());
  EXPECT_EQ(WIFEXITED(rc2) ? WEXITSTATUS(rc2) : -1, 2);
  EXPECT_NE(read_file(err.string()).find("\"block3\", is in no step"), std::string::npos) << read_file(err.string());
  // The same plan marked partial is drawn as far as it goes.
  gap.status = "partial";
  write_json_file((d / kPlanFile).string(), to_json(gap));
  EXPECT_EQ(run(d.string() + " --size 160x120 -q"), 0);
  EXPECT_TRUE(fs::exists(d / "steps/step-001.png"));
  EXPECT_FALSE(fs::exists(d / "steps/step-002.png"));
}

TEST(Render, UnwritableOutputDirectoryIsAnInputError) {
  Product p = stack();
  fs::path d = work_dir("readonly", p);
  // Root ignores permission bits: make the folder immutable instead (ext4 and friends).
  bool root = ::geteuid() == 0;
  bool locked = root ? std::system(("chattr +i " + d.string() + " 2>/dev/null").c_str()) == 0 : ::chmod(d.c_str(), 0555) == 0;
  if (!locked) GTEST_SKIP() << "cannot make a folder unwritable here";
  try {
    render_work_dir(small(d));
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot write"), std::string::npos) << e.what();
  }
  if (root)
    EXPECT_EQ(std::system(("chattr -i " + d.string()).c_str()), 0);
  else
    ::chmod(d.c_str(), 0755);
  EXPECT_FALSE(fs::exists(d / "steps"));
}

// A step that turns (issue 12): a bar lowered along -Z while turned 90 degrees about Z, then turned back in
// place. The picture shows the bar at the path's first pose (turned, 40 mm up), ghosts at the inner poses
// (turned at rest, and halfway back) and in the middle of the first turning leg (67.5 degrees), an arrow
// down the straight leg; the ghosts have their own slots
// and a paler highlight, and the ID buffer sees them.
TEST(Render, RotationStepShowsGhostsAlongThePath) {
  Product p;
  p.a.name = "turn";
  p.a.tolerance = 0.01;
  add_part(p, "plate", box({-40, -40, -5}, {40, 40, 0}));
  add_part(p, "bar", box({-5, -30, 0}, {5, 30, 10}));
  Step s = step(1, {"bar"}, {"plate"}, {0, 0, -1});
  s.motion = "rotation";
  auto rz = [](double deg) { return Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, Vec3::UnitZ())); };
  s.path = {Pose{Vec3(0, 0, 40), rz(90)}, Pose{Vec3::Zero(), rz(90)}, Pose{Vec3::Zero(), rz(45)}, Pose{}};
  p.plan.steps = {s};
  p.plan.tree = TreeNode{{"plate", "bar"}, 1, {TreeNode{{"plate"}, 0, {}, ""}, TreeNode{{"bar"}, 0, {}, ""}}, ""};
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, true);
  ASSERT_EQ(pics.steps.size(), 1u);
  const Shot& shot = pics.steps[0];
  ASSERT_EQ(shot.items.size(), 5u);   // plate, three ghosts, the bar
  for (int k : {1, 2, 3}) EXPECT_EQ(shot.items[k].role, Role::Ghost);
  const Item& bar = shot.items[4];
  ASSERT_EQ(bar.role, Role::Moving);
  EXPECT_NEAR(bar.offset.z(), 40, 1e-9);
  EXPECT_NEAR(std::fabs(bar.rotation.dot(rz(90))), 1, 1e-12);
  EXPECT_NEAR(std::fabs(shot.items[1].rotation.dot(rz(90))), 1, 1e-12);
  EXPECT_NEAR(std::fabs(shot.items[2].rotation.dot(rz(67.5))), 1, 1e-12);
  EXPECT_NEAR(std::fabs(shot.items[3].rotation.dot(rz(45))), 1, 1e-12);
  EXPECT_LT(shot.items[1].offset.z(), 1);   // at rest (lifted by a hair against depth fighting)
  // The lift's arrow first, then the turn's arc arrow: 11 pieces and a head per turning leg (issue 24).
  ASSERT_EQ((shot.glyphs.size() - 1) % 12, 0u);
  for (std::size_t k = 1; k < shot.glyphs.size(); ++k)
    EXPECT_EQ(shot.glyphs[k].role, k % 12 == 0 ? Role::Arrow : Role::Path) << k;
  ASSERT_EQ(shot.glyphs[0].role, Role::Arrow);
  Vec3 dir = (shot.glyphs[0].to - shot.glyphs[0].from).normalized();
  EXPECT_GT(dir.dot(Vec3(0, 0, -1)), 0.999);
  EXPECT_GT(shot.glyphs[0].from.z(), shot.glyphs[0].to.z() + 20);
  Rect vp = viewport_for(320, 240, pics.step_caption_lines);
  Renderer renderer(g);
  SlotImage ids = renderer.render_slots(shot, 320, 240, vp);
  int seen[6] = {0, 0, 0, 0, 0, 0};
  for (auto v : ids.slot)
    if (v >= 1 && v <= 5) ++seen[v];
  for (int k : {2, 3, 4, 5}) EXPECT_GT(seen[k], 20) << k;   // each ghost shows around the later ones
  Image img = renderer.render(shot, 320, 240, vp);
  int pale = 0;
  for (int y = 0; y < 240; ++y)
    for (int x = 0; x < 320; ++x) {
      const std::uint8_t* c = img.at(x, y);
      pale += c[2] > 200 && c[0] > 100 && c[2] > c[0] + 30;   // the paler highlight
    }
  EXPECT_GT(pale, 50);
}

// ---------------------------------------------------------------- the viewer's GLB (render/glb.h)

namespace {

// A GLB taken apart: its JSON and its binary chunk.
struct Glb {
  nlohmann::json doc;
  std::string bin;
};

Glb parse_glb(const std::string& bytes) {
  auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  Glb g;
  EXPECT_GE(bytes.size(), 20u);
  EXPECT_EQ(u32(0), 0x46546C67u);  // "glTF"
  EXPECT_EQ(u32(4), 2u);
  EXPECT_EQ(u32(8), bytes.size());
  std::uint32_t jl = u32(12);
  EXPECT_EQ(u32(16), 0x4E4F534Au);  // "JSON"
  EXPECT_EQ(jl % 4, 0u);
  g.doc = nlohmann::json::parse(bytes.substr(20, jl));
  if (20 + jl < bytes.size()) {
    EXPECT_EQ(u32(20 + jl + 4), 0x004E4942u);  // "BIN"
    g.bin = bytes.substr(20 + jl + 8, u32(20 + jl));
  }
  return g;
}

// The part's mesh as the file holds it: dequantised vertices (back in mm) and triangles.
Mesh decode_part(const Glb& g, int part) {
  const auto& d = g.doc;
  int mesh_node = d["nodes"][1 + part]["children"][0].get<int>();
  const auto& mn = d["nodes"][mesh_node];
  const auto& prim = d["meshes"][mn["mesh"].get<int>()]["primitives"][0];
  const auto& pa = d["accessors"][prim["attributes"]["POSITION"].get<int>()];
  const auto& pv = d["bufferViews"][pa["bufferView"].get<int>()];
  EXPECT_EQ(pa["componentType"], 5122);  // SHORT, KHR_mesh_quantization
  EXPECT_EQ(pv["byteStride"], 8);
  double s = mn["scale"][0].get<double>();
  Vec3 t(mn["translation"][0].get<double>(), mn["translation"][1].get<double>(), mn["translation"][2].get<double>());
  Mesh m;
  for (std::size_t k = 0; k < pa["count"].get<std::size_t>(); ++k) {
    std::int16_t q[3];
    std::memcpy(q, g.bin.data() + pv["byteOffset"].get<std::size_t>() + 8 * k, 6);
    m.vertices.push_back(1000.0 * (t + s * Vec3(q[0], q[1], q[2])));
  }
  const auto& ia = d["accessors"][prim["indices"].get<int>()];
  const auto& iv = d["bufferViews"][ia["bufferView"].get<int>()];
  bool wide = ia["componentType"] == 5125;
  std::vector<std::uint32_t> idx;
  for (std::size_t k = 0; k < ia["count"].get<std::size_t>(); ++k) {
    std::size_t at = iv["byteOffset"].get<std::size_t>() + (wide ? 4 : 2) * k;
    std::uint32_t v = 0;
    std::memcpy(&v, g.bin.data() + at, wide ? 4 : 2);
    idx.push_back(v);
  }
  for (std::size_t k = 0; k + 2 < idx.size(); k += 3) m.triangles.push_back({idx[k], idx[k + 1], idx[k + 2]});
  return m;
}

// Each triangle as its three corners' indices into `ref` (nearest vertex within `tol`), sorted; fails
// when a corner has no such vertex.
std::multiset<std::array<std::size_t, 3>> triangles_in(const Mesh& m, const Mesh& ref, double tol) {
  // ref's vertices in a grid of cells `tol` wide: a vertex within tol of p is in p's cell or a neighbour.
  std::map<std::array<long, 3>, std::vector<std::size_t>> grid;
  auto cell = [&](const Vec3& p) {
    return std::array<long, 3>{long(std::floor(p.x() / tol)), long(std::floor(p.y() / tol)), long(std::floor(p.z() / tol))};
  };
  for (std::size_t v = 0; v < ref.vertices.size(); ++v) grid[cell(ref.vertices[v])].push_back(v);
  std::multiset<std::array<std::size_t, 3>> out;
  for (const auto& tri : m.triangles) {
    std::array<std::size_t, 3> c{};
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = m.vertices[tri[k]];
      auto home = cell(p);
      std::size_t best = ref.vertices.size();
      double bd = tol;
      for (long dx = -1; dx <= 1; ++dx)
        for (long dy = -1; dy <= 1; ++dy)
          for (long dz = -1; dz <= 1; ++dz) {
            auto it = grid.find({home[0] + dx, home[1] + dy, home[2] + dz});
            if (it == grid.end()) continue;
            for (std::size_t v : it->second)
              if ((ref.vertices[v] - p).norm() <= bd) bd = (ref.vertices[v] - p).norm(), best = v;
          }
      EXPECT_LT(best, ref.vertices.size()) << "a decoded vertex is farther than " << tol << " mm from every vertex";
      c[k] = best;
    }
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());  // keeps the orientation
    out.insert(c);
  }
  return out;
}

// A wavy sheet of nx x ny vertices over w x w mm: more than 65535 vertices needs 32-bit indices.
Mesh sheet(int nx, int ny, double w) {
  Mesh m;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      m.vertices.push_back(Vec3(w * i / (nx - 1), w * j / (ny - 1), 2 * std::sin(0.05 * i) * std::cos(0.07 * j)));
  auto at = [&](int i, int j) { return static_cast<std::uint32_t>(j * nx + i); };
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
      m.triangles.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return m;
}

nlohmann::json viewer_info(const Glb& g) { return g.doc["scenes"][0]["extras"]["asmplan"]; }

}  // namespace

TEST(Glb, MeshesDecodeToThePartsWithinTheQuantisationStep) {
  for (bool big : {false, true}) {   // boxes (16-bit indices); and a 75k-vertex sheet (32-bit)
    SCOPED_TRACE(big ? "sheet" : "stack");
    Product p = stack();
    if (big) add_part(p, "sheet", sheet(300, 250, 400));
    Geometry g(p.a, p.meshes);
    Pictures pics = plan_pictures(g, p.plan, 320, 240, false);
    GlbStats st;
    Glb f = parse_glb(viewer_glb(g, p.plan, pics, Palette{}, &st));
    EXPECT_EQ(f.doc["extensionsRequired"], nlohmann::json::array({"KHR_mesh_quantization"}));
    EXPECT_EQ(f.doc["asset"]["extras"]["units"], "m");
    EXPECT_EQ(f.doc["asset"]["extras"]["metres_per_source_unit"], 0.001);
    ASSERT_EQ(f.doc["meshes"].size(), p.meshes.size());
    std::size_t tris = 0;
    for (std::size_t i = 0; i < p.meshes.size(); ++i) {
      Mesh m = decode_part(f, static_cast<int>(i));
      // Step: half the part's largest extent / 32767; rounding moves a vertex by at most half a step per axis.
      double step = 0.5 * (bounds(p.meshes[i]).max - bounds(p.meshes[i]).min).maxCoeff() / 32767;
      auto got = triangles_in(m, p.meshes[i], 0.87 * step + 1e-9);
      std::multiset<std::array<std::size_t, 3>> want;
      for (const auto& t : p.meshes[i].triangles) {
        std::array<std::size_t, 3> c = {t[0], t[1], t[2]};
        std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
        want.insert(c);
      }
      EXPECT_EQ(got, want) << p.a.parts[i].name;
      tris += m.triangles.size();
      if (big && i == 3) {
        EXPECT_EQ(f.doc["accessors"][f.doc["meshes"][3]["primitives"][0]["indices"].get<int>()]["componentType"], 5125);
      }
      if (i == 0) {
        EXPECT_EQ(f.doc["accessors"][f.doc["meshes"][0]["primitives"][0]["indices"].get<int>()]["componentType"], 5123);
      }
    }
    EXPECT_EQ(st.triangles, tris);
    EXPECT_EQ(st.bytes, viewer_glb(g, p.plan, pics, Palette{}).size());
  }
}

TEST(Glb, StepsMoveTheirPartsFromThePicturesOffsetsToTheirPlace) {
  Product p = stack();
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, false);
  std::string bytes = viewer_glb(g, p.plan, pics, Palette{});
  EXPECT_EQ(bytes, viewer_glb(g, p.plan, pics, Palette{})) << "deterministic";
  Glb f = parse_glb(bytes);
  nlohmann::json info = viewer_info(f);
  ASSERT_EQ(info["steps"].size(), 2u);
  for (int k = 0; k < 2; ++k) {
    SCOPED_TRACE("step " + std::to_string(k + 1));
    const auto& s = info["steps"][k];
    int part = p.a.find(p.plan.steps[k].moving[0]);
    EXPECT_EQ(s["moving"], nlohmann::json::array({part}));
    Vec3 offset = Vec3::Zero();
    for (const auto& it : pics.steps[k].items)
      if (it.part == part) offset = it.offset;
    ASSERT_GT(offset.norm(), 1.0) << "the picture moves the part back along its path";
    const auto& keys = s["keys"];
    ASSERT_EQ(keys.size(), 2u);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(keys[0][c].get<double>(), 1e-3 * offset[c], 1e-12);
      EXPECT_EQ(keys[1][c].get<double>(), 0.0);
    }
    // The glTF animation says the same: input [0, 1], translation output from the offset to zero.
    const auto& an = f.doc["animations"][s["animation"].get<int>()];
    EXPECT_EQ(an["channels"][0]["target"]["node"], 1 + part);
    EXPECT_EQ(an["channels"][0]["target"]["path"], "translation");
    const auto& out = f.doc["accessors"][an["samplers"][0]["output"].get<int>()];
    float v[6];
    std::memcpy(v, f.bin.data() + f.doc["bufferViews"][out["bufferView"].get<int>()]["byteOffset"].get<std::size_t>(), sizeof v);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(v[c], 1e-3 * offset[c], 1e-6);
      EXPECT_EQ(v[3 + c], 0.0f);
    }
    EXPECT_FALSE(s["arrow"].is_null());
  }
  // The product's up (+Z here) is glTF's +Y.
  const auto& r = f.doc["nodes"][0]["rotation"];
  Eigen::Quaterniond q(r[3].get<double>(), r[0].get<double>(), r[1].get<double>(), r[2].get<double>());
  EXPECT_LT((q * Vec3::UnitZ() - Vec3::UnitY()).norm(), 1e-12);
  // The exploded view moves block3 (the tree's moving side at the root) and block2 back.
  EXPECT_EQ(info["exploded"].size(), pics.exploded.items.size() - 1);   // block1 stays
}

TEST(Glb, PathStepsStartAtTheirFirstPoseAndRotate) {
  Product p = stack();
  Step& s = p.plan.steps[1];
  s.motion = "path";
  Pose first, mid;
  first.translation = Vec3(0, 0, 60);
  first.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * 3.14159265358979, Vec3::UnitZ()));
  mid.translation = Vec3(0, 0, 15);
  s.path = {first, mid, Pose{}};
  Geometry g(p.a, p.meshes);
  Pictures pics = plan_pictures(g, p.plan, 320, 240, false);
  Glb f = parse_glb(viewer_glb(g, p.plan, pics, Palette{}));
  nlohmann::json info = viewer_info(f);
  const auto& keys = info["steps"][1]["keys"];
  ASSERT_EQ(keys.size(), 3u);
  EXPECT_NEAR(keys[0][2].get<double>(), 0.060, 1e-12);
  EXPECT_NEAR(keys[1][2].get<double>(), 0.015, 1e-12);
  EXPECT_NEAR(keys[0][5].get<double>(), std::sin(0.25 * 3.14159265358979), 1e-12);  // qz of 90° about Z
  const auto& an = f.doc["animations"][info["steps"][1]["animation"].get<int>()];
  std::set<std::string> paths;
  for (const auto& c : an["channels"]) paths.insert(c["target"]["path"].get<std::string>());
  EXPECT_EQ(paths, (std::set<std::string>{"translation", "rotation"}));
}

TEST(Glb, RenderStageWritesStepsGlbUnlessToldNot) {
  Product p = stack();
  fs::path d = work_dir("glb", p);
  RenderReport r = render_work_dir(small(d));
  EXPECT_TRUE(fs::exists(d / kViewerGlb));
  EXPECT_NE(std::find(r.files.begin(), r.files.end(), kViewerGlb), r.files.end());
  RenderSettings s = small(d);
  s.glb = false;
  render_work_dir(s);
  EXPECT_FALSE(fs::exists(d / kViewerGlb)) << "--no-glb removes an earlier steps.glb (it would not match the plan)";
}

// ---- part labels on the exploded view (render/labels.h)

namespace {

// The bolted fixture's exploded view rendered with and without labels at 640x480.
struct LabelledBolted {
  fs::path d;
  Product p;
  Image with, without;
  std::string with_png, without_png;
};
LabelledBolted labelled_bolted() {
  LabelledBolted b;
  b.d = copy_fixture("bolted");
  b.p = load(b.d);
  RenderSettings s = small(b.d);
  s.width = 640;
  s.height = 480;
  s.glb = false;
  render_work_dir(s);
  b.without_png = read_file((b.d / "exploded.png").string());
  s.labels = true;
  render_work_dir(s);
  b.with_png = read_file((b.d / "exploded.png").string());
  b.with = decode_png(b.with_png, "labelled");
  b.without = decode_png(b.without_png, "unlabelled");
  return b;
}

bool differs(const Image& a, const Image& b, int x, int y) {
  const std::uint8_t *p = a.at(x, y), *q = b.at(x, y);
  return p[0] != q[0] || p[1] != q[1] || p[2] != q[2];
}

}  // namespace

TEST(RenderLabels, EachPartIsNamedNearItsProjectedExplodedCentre) {
  LabelledBolted b = labelled_bolted();
  const int W = 640, H = 480;
  Geometry g(b.p.a, b.p.meshes);
  Pictures pics = plan_pictures(g, b.p.plan, W, H, true);
  Rect vp = viewport_for(W, H, static_cast<int>(pics.exploded.caption.size()));
  const int r = label_pixel_size(H);   // "near": within one label height of the projected centre
  for (const Item& it : pics.exploded.items) {
    SCOPED_TRACE(b.p.a.parts[it.part].name);
    auto [cx, cy] = project(pics.exploded, vp, g.part_box(it.part).center() + it.offset);
    int changed = 0;
    for (int y = std::max(0, int(cy) - r); y <= std::min(H - 1, int(cy) + r); ++y)
      for (int x = std::max(0, int(cx) - r); x <= std::min(W - 1, int(cx) + r); ++x) changed += differs(b.with, b.without, x, y);
    EXPECT_GT(changed, 0) << "no label mark near (" << cx << ", " << cy << ")";
  }
  // The layout the stage used: every part named once, boxes apart and inside the viewport, and the
  // picture changed only in the boxes and along the leaders.
  Renderer renderer(g);
  Font font(find_caption_font(), label_pixel_size(H)), caption(find_caption_font(), caption_pixel_size(H));
  LabelLayout l;
  EXPECT_EQ(encode_png(labelled_picture(renderer, g, pics.exploded, W, H, 1, &caption, font, &l)), b.with_png);
  ASSERT_EQ(l.labels.size(), b.p.a.parts.size());
  EXPECT_EQ(l.unlabelled(), 0);
  EXPECT_EQ(label_caption_note(l), "");
  std::set<std::string> names;
  for (const auto& x : l.labels) names.insert(x.text);
  for (const auto& part : b.p.a.parts) EXPECT_TRUE(names.count(part.name)) << part.name;
  std::vector<char> allowed(std::size_t(W) * H, 0);
  for (std::size_t i = 0; i < l.labels.size(); ++i) {
    const Rect& a = l.labels[i].box;
    EXPECT_GE(a.x, vp.x);
    EXPECT_GE(a.y, vp.y);
    EXPECT_LE(a.x + a.w, vp.x + vp.w);
    EXPECT_LE(a.y + a.h, vp.y + vp.h);
    for (std::size_t j = 0; j < i; ++j) {
      const Rect& c = l.labels[j].box;
      EXPECT_FALSE(a.x < c.x + c.w && c.x < a.x + a.w && a.y < c.y + c.h && c.y < a.y + a.h)
          << l.labels[i].text << " overlaps " << l.labels[j].text;
    }
    int ink = 0;   // the name is drawn: dark pixels inside the box
    for (int y = a.y; y < a.y + a.h; ++y)
      for (int x = a.x; x < a.x + a.w; ++x) ink += b.with.at(x, y)[0] < 120;
    EXPECT_GT(ink, 10) << l.labels[i].text;
    // The box and the leader's bounding box (anchor to box, the anchor dot) may change.
    int x0 = std::min(a.x, l.labels[i].ax - 1), x1 = std::max(a.x + a.w - 1, l.labels[i].ax + 1);
    int y0 = std::min(a.y, l.labels[i].ay - 1), y1 = std::max(a.y + a.h - 1, l.labels[i].ay + 1);
    for (int y = std::max(0, y0); y <= std::min(H - 1, y1); ++y)
      for (int x = std::max(0, x0); x <= std::min(W - 1, x1); ++x) allowed[std::size_t(y) * W + x] = 1;
  }
  int stray = 0, in_caption = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (differs(b.with, b.without, x, y) && !allowed[std::size_t(y) * W + x]) (y >= vp.y + vp.h ? in_caption : stray)++;
  EXPECT_EQ(stray, 0) << "pixels changed away from the labels";
  EXPECT_EQ(in_caption, 0) << "every part is labelled: the caption stays as it was";
}

TEST(RenderLabels, TwoRunsGiveTheSameBytes) {
  LabelledBolted a = labelled_bolted();
  RenderSettings s = small(a.d);
  s.width = 640;
  s.height = 480;
  s.glb = false;
  s.labels = true;
  render_work_dir(s);
  EXPECT_EQ(read_file((a.d / "exploded.png").string()), a.with_png);
  EXPECT_NE(a.with_png, a.without_png);
}

TEST(RenderLabels, NoLabelsGivesTheOldPicture) {
  LabelledBolted b = labelled_bolted();
  const int W = 640, H = 480;
  Geometry g(b.p.a, b.p.meshes);
  Pictures pics = plan_pictures(g, b.p.plan, W, H, true);
  Renderer renderer(g);
  Font caption(find_caption_font(), caption_pixel_size(H));
  // picture() is the unlabelled path the stage always had.
  EXPECT_EQ(b.without_png, encode_png(picture(renderer, pics.exploded, W, H, 1, &caption)));
  std::string exe = std::string(ASMPLAN_BIN) + "/asmplan-render";
  if (!fs::exists(exe)) GTEST_SKIP() << exe << " is not built";
  auto run = [&](const std::string& args) {
    int rc = std::system((exe + " " + b.d.string() + " --size 640x480 --no-glb -q " + args).c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  ASSERT_EQ(run("--no-labels"), 0);
  EXPECT_EQ(read_file((b.d / "exploded.png").string()), b.without_png);
  ASSERT_EQ(run(""), 0);   // on by default
  EXPECT_EQ(read_file((b.d / "exploded.png").string()), b.with_png);
}

TEST(RenderLabels, ManyPartsAreCappedToTheLargestAndTheCaptionSaysSo) {
  // 60 cubes in a row of growing size: the 40 largest on screen are the candidates.
  Product p;
  p.a.name = "row";
  p.a.tolerance = 0.01;
  double x = 0;
  for (int k = 0; k < 60; ++k) {
    double s = 2 + 0.25 * k;
    add_part(p, "cube_" + std::to_string(k), box({x, 0, 0}, {x + s, s, s}));
    x += s + 3;
  }
  const int W = 1280, H = 480;
  Geometry g(p.a, p.meshes);
  Shot shot = assembled_shot(g, default_view(p.a.up));
  Rect vp = viewport_for(W, H, 1);
  frame(shot.camera, screen_bounds(g, shot, shot.camera), double(vp.w) / vp.h);
  Renderer renderer(g);
  SlotImage ids = renderer.render_slots(shot, W, H, vp);
  Font font(find_caption_font(), label_pixel_size(H));
  LabelLayout l = layout_part_labels(g, shot, ids, vp, font);
  EXPECT_TRUE(l.capped);
  EXPECT_EQ(l.considered, kMaxPartLabels);
  ASSERT_GT(l.labels.size(), 0u);
  EXPECT_LE(l.labels.size(), std::size_t(kMaxPartLabels));
  std::map<int, long> px;
  for (int y = 0; y < H; ++y)
    for (int x2 = 0; x2 < W; ++x2)
      if (ids.at(x2, y)) ++px[shot.items[ids.at(x2, y) - 1].part];
  std::vector<long> counts;
  for (auto& [part, n] : px) counts.push_back(n);
  std::sort(counts.rbegin(), counts.rend());
  for (const auto& lab : l.labels) EXPECT_GE(px[lab.part], counts[kMaxPartLabels - 1]) << lab.text << " is not among the 40 largest";
  std::string note = label_caption_note(l);
  EXPECT_NE(note.find("labels on the 40 largest parts"), std::string::npos) << note;
  EXPECT_NE(note.find("+" + std::to_string(60 - l.labels.size()) + " unlabelled"), std::string::npos) << note;
  // Placement is deterministic.
  LabelLayout again = layout_part_labels(g, shot, ids, vp, font);
  ASSERT_EQ(again.labels.size(), l.labels.size());
  for (std::size_t i = 0; i < l.labels.size(); ++i) {
    EXPECT_EQ(again.labels[i].part, l.labels[i].part);
    EXPECT_EQ(again.labels[i].box.x, l.labels[i].box.x);
    EXPECT_EQ(again.labels[i].box.y, l.labels[i].box.y);
  }
}

// Issue 24: a moving part inside a larger built part (a slider in a closed tunnel, the path's first pose
// still inside): drawn solid, the shell hides all of it; the shell is then a ghost, most of the slider is
// seen, and its pixels take the moving colour's hue. A step whose moving part is in the open gets no ghost.
TEST(Render, HiddenMovingPartIsSeenThroughGhosts) {
  Product p;
  p.a.name = "tunnel";
  p.a.tolerance = 0.01;
  add_part(p, "shell", box({0, 0, 0}, {60, 40, 30}));
  add_part(p, "slider", box({20, 15, 10}, {40, 25, 20}));
  Step s = step(1, {"slider"}, {"shell"}, {-1, 0, 0});
  s.motion = "path";
  Pose inside;
  inside.translation = Vec3(5, 0, 0);
  s.path = {inside, Pose{}};
  p.plan.status = "complete";
  p.plan.steps = {s};
  Geometry g(p.a, p.meshes);
  Renderer r(g);
  const int w = 320, h = 240;
  Pictures pics = plan_pictures(g, p.plan, w, h, false);
  ASSERT_EQ(pics.steps.size(), 1u);
  Visibility v;
  Image img = ghosted_picture(r, pics.steps[0], w, h, viewport_for(w, h, 0), &v);
  EXPECT_GT(v.silhouette, 200);
  EXPECT_LT(v.before, 0.05);
  EXPECT_GE(v.after, kSeenTarget);
  ASSERT_EQ(v.ghosted.size(), 1u);
  EXPECT_EQ(pics.steps[0].items[static_cast<std::size_t>(v.ghosted[0])].part, 0);
  long blue = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::uint8_t* q = img.at(x, y);
      if (q[2] > q[0] + 40 && q[2] > q[1] + 15) ++blue;
    }
  EXPECT_GT(blue, v.silhouette / 2);
  // The stack's blocks come down from above in the open: nothing hides them, no ghost.
  Product st = stack();
  Geometry gs(st.a, st.meshes);
  Renderer rs(gs);
  for (const Shot& shot : plan_pictures(gs, st.plan, w, h, false).steps) {
    Visibility vs;
    ghosted_picture(rs, shot, w, h, viewport_for(w, h, 0), &vs);
    EXPECT_TRUE(vs.ghosted.empty()) << shot.name;
    EXPECT_GT(vs.before, 0.9) << shot.name;
  }
}

// A path's picture: one arrow per translating leg (here two legs), and an arc arrow (pieces, then a head)
// for a turn.
TEST(Render, PathLegsAndTurnsGetTheirOwnArrows) {
  Product p;
  p.a.name = "legs";
  p.a.tolerance = 0.01;
  add_part(p, "frame", box({0, 0, 0}, {60, 40, 10}));
  add_part(p, "slider", box({0, 0, 10}, {10, 10, 20}));
  Geometry g(p.a, p.meshes);
  auto count = [&](const std::vector<Pose>& path, Role role) {
    Step s = step(1, {"slider"}, {"frame"}, {-1, 0, 0});
    s.motion = "path";
    s.path = path;
    p.plan.steps = {s};
    int n = 0;
    std::vector<Shot> shots = step_shots(g, p.plan, default_view(Vec3::UnitZ()));
    for (const Glyph& gl : shots[0].glyphs) n += gl.role == role;
    return n;
  };
  Pose corner, out, turned;
  corner.translation = Vec3(30, 0, 0);
  out.translation = Vec3(30, 50, 0);
  EXPECT_EQ(count({out, corner, Pose{}}, Role::Arrow), 2);
  EXPECT_EQ(count({out, corner, Pose{}}, Role::Path), 0);
  turned.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  Pose up = turned;
  up.translation = Vec3(0, 0, 40);
  EXPECT_EQ(count({up, turned, Pose{}}, Role::Arrow), 2);   // the lift, and the head of the arc
  EXPECT_EQ(count({up, turned, Pose{}}, Role::Path), 11);
}

// A turn recorded as many short legs about one axis (the planner's turns: a pose every few degrees) is one
// arc arrow with one head, not one per leg; two turns about different axes are two arcs.
TEST(Render, ATurnOfManyLegsIsOneArc) {
  Product p;
  p.a.name = "arc";
  p.a.tolerance = 0.01;
  add_part(p, "frame", box({0, 0, 0}, {60, 40, 10}));
  add_part(p, "bar", box({10, 10, 10}, {40, 20, 20}));
  Geometry g(p.a, p.meshes);
  const Vec3 c(25, 15, 15);
  auto about = [&](const Vec3& axis, double deg) {
    Pose q;
    q.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(deg * M_PI / 180, axis));
    q.translation = c - q.rotation * c;
    return q;
  };
  auto glyphs = [&](const std::vector<Pose>& path) {
    Step s = step(1, {"bar"}, {"frame"}, {0, 0, -1});
    s.motion = "rotation";
    s.path = path;
    p.plan.steps = {s};
    std::map<Role, int> n;
    std::vector<Shot> shots = step_shots(g, p.plan, default_view(Vec3::UnitZ()));
    for (const Glyph& gl : shots[0].glyphs) ++n[gl.role];
    return n;
  };
  std::vector<Pose> path;   // insertion order: out along -Z from the turned pose, then 90 degrees back in 18 legs
  Pose out = about(Vec3::UnitZ(), 90);
  out.translation += Vec3(0, 0, 40);
  path.push_back(out);
  for (int k = 18; k >= 0; --k) path.push_back(about(Vec3::UnitZ(), 5 * k));
  std::map<Role, int> one = glyphs(path);
  EXPECT_EQ(one[Role::Arrow], 2);   // the lift and the arc's head
  EXPECT_GE(one[Role::Path], 11);
  // A turn about Z, then one about X (insertion order), each in short legs: two arcs.
  auto both = [&](double z, double x) {
    Pose q;
    q.rotation = Eigen::AngleAxisd(z * M_PI / 180, Vec3::UnitZ()) * Eigen::AngleAxisd(x * M_PI / 180, Vec3::UnitX());
    q.translation = c - q.rotation * c;
    return q;
  };
  Pose up = both(90, 30);
  up.translation += Vec3(0, 0, 40);
  std::vector<Pose> two = {up};
  for (int k = 6; k >= 0; --k) two.push_back(both(15 * k, 30));
  for (int k = 5; k >= 0; --k) two.push_back(both(0, 5 * k));
  EXPECT_EQ(glyphs(two)[Role::Arrow], 3);
}

// A bar turning inside a closed box (the slot-bar's cavity): the step starts above the box, so the moving
// part itself is in the open, but its ghosts along the turn are all inside; the box is ghosted so that at
// least half of them is seen.
TEST(Render, ATurnInsideAClosedFrameGhostsTheFrame) {
  Product p;
  p.a.name = "cavity";
  p.a.tolerance = 0.01;
  add_part(p, "box", box({-40, -40, 0}, {40, 40, 40}));
  add_part(p, "bar", box({-5, -30, 10}, {5, 30, 20}));
  Geometry g(p.a, p.meshes);
  Step s = step(1, {"bar"}, {"box"}, {0, 0, -1});
  s.motion = "rotation";
  Pose turned, out;
  turned.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  out = turned;
  out.translation = Vec3(0, 0, 60);
  s.path = {out, turned, Pose{}};
  p.plan.status = "complete";
  p.plan.steps = {s};
  Renderer r(g);
  const int w = 320, h = 240;
  Pictures pics = plan_pictures(g, p.plan, w, h, false);
  Visibility v;
  ghosted_picture(r, pics.steps[0], w, h, viewport_for(w, h, 0), &v);
  EXPECT_GT(v.before, 0.9);   // the bar where the step starts: above the box, in the open
  ASSERT_EQ(v.ghosted.size(), 1u);
  EXPECT_EQ(pics.steps[0].items[static_cast<std::size_t>(v.ghosted[0])].part, 0);
}

// Issue 29: a moving side that does not touch the built parts (two pieces of a product not connected in its
// contact graph, brought together): the arrow runs along the insertion direction and ends where the moving
// parts go, not at the far part in their path; a moving part that lands on the part in its path keeps the
// arrow up to that part's face.
TEST(Render, FloatingStepArrowEndsAtItsOwnPlacement) {
  Product p;
  p.a.name = "pieces";
  p.a.tolerance = 0.01;
  add_part(p, "rings", box({0, 0, 0}, {10, 10, 10}));
  add_part(p, "holder", box({30, 0, 0}, {50, 10, 10}));
  Geometry g(p.a, p.meshes);
  auto arrow = [&]() {
    std::vector<Shot> shots = step_shots(g, p.plan, default_view(Vec3::UnitZ()));
    for (const Glyph& gl : shots[0].glyphs)
      if (gl.role == Role::Arrow) return gl;
    return Glyph{};
  };
  p.plan.steps = {step(1, {"holder"}, {"rings"}, {-1, 0, 0})};   // in from +X, towards the rings
  Glyph a = arrow();
  EXPECT_GT(a.from.x(), a.to.x());                  // along -X
  EXPECT_GT(a.to.x(), 30 - 1e-9) << a.to.x();       // ends at the holder's face x = 30, short of the rings
  // Landing on a part in its path: the arrow reaches that part's face.
  Product q;
  q.a.name = "landing";
  q.a.tolerance = 0.01;
  add_part(q, "rings", box({0, 0, 0}, {10, 10, 10}));
  add_part(q, "holder", box({10, 0, 0}, {30, 10, 10}));
  Geometry gq(q.a, q.meshes);
  q.plan.steps = {step(1, {"holder"}, {"rings"}, {-1, 0, 0})};
  Glyph b{};
  std::vector<Shot> landing = step_shots(gq, q.plan, default_view(Vec3::UnitZ()));
  for (const Glyph& gl : landing[0].glyphs)
    if (gl.role == Role::Arrow) b = gl;
  EXPECT_GT(b.from.x(), b.to.x());
  EXPECT_LT(b.to.x(), 10 + 0.2 * (b.from.x() - b.to.x()));   // close to the rings' face x = 10
}
