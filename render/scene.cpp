// Scene composition for the pictures (see scene.h): the three-quarter camera, the displacement of a
// moving subassembly back along its insertion path (k so that it clears the built subassembly), the
// step pictures in the plan's order and the hierarchical exploded view of the assembly tree (paper,
// section 2: a node's moving child is offset along its removal direction −d, its children carry the offset).
#include "render/scene.h"
#include "core/error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

namespace asmplan::render {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kInf = std::numeric_limits<double>::infinity();

Vec3 unit_or(const Vec3& v, const Vec3& fallback) {
  double n = v.norm();
  return n > 1e-12 ? Vec3(v / n) : fallback;
}
}  // namespace

// ---------------------------------------------------------------- camera

Camera view_direction(const Vec3& world_up, double azimuth_deg, double elevation_deg) {
  Vec3 u = unit_or(world_up, Vec3::UnitZ());
  // R: the world axis most perpendicular to up (X before Y before Z on ties), made exactly perpendicular.
  Vec3 axes[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  int best = 0;
  for (int k = 1; k < 3; ++k)
    if (std::fabs(axes[k].dot(u)) < std::fabs(axes[best].dot(u)) - 1e-9) best = k;
  Vec3 r = (axes[best] - axes[best].dot(u) * u).normalized();
  Vec3 front = r.cross(u);  // towards the viewer at azimuth 0
  double az = azimuth_deg * kPi / 180, el = elevation_deg * kPi / 180;
  Camera c;
  c.eye = (std::cos(el) * (std::cos(az) * front + std::sin(az) * r) + std::sin(el) * u).normalized();
  c.up = unit_or(u - u.dot(c.eye) * c.eye, front);
  c.right = c.up.cross(c.eye).normalized();
  return c;
}

Camera default_view(const Vec3& world_up) { return view_direction(world_up, 40, 30); }

std::vector<Camera> candidate_views(const Vec3& world_up) {
  std::vector<Camera> out;
  for (double el : {30.0, -30.0})
    for (double az : {40.0, 130.0, 220.0, 310.0}) out.push_back(view_direction(world_up, az, el));
  return out;
}

// ---------------------------------------------------------------- geometry cache

Geometry::Geometry(const Assembly& a, const std::vector<Mesh>& meshes) : a_(&a), meshes_(&meshes) {
  for (const auto& m : meshes) {
    part_boxes_.push_back(bounds(m));
    box_.extend(part_boxes_.back());
  }
  diag_ = box_.diagonal();
  if (!(diag_ > 0) || !std::isfinite(diag_)) diag_ = 1;
}

std::pair<double, double> Geometry::extent(int part, const Vec3& dir) const {
  std::array<double, 3> key = {dir.x(), dir.y(), dir.z()};
  auto it = cache_.find(key);
  if (it == cache_.end()) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    it = cache_.emplace(key, std::vector<std::pair<double, double>>(meshes_->size(), {nan, nan})).first;
  }
  auto& e = it->second[static_cast<std::size_t>(part)];
  if (std::isnan(e.first)) {  // computed once per part and direction, on demand
    double lo = kInf, hi = -kInf;
    for (const auto& v : (*meshes_)[static_cast<std::size_t>(part)].vertices) {
      double t = v.dot(dir);
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
    if (lo > hi) lo = hi = 0;  // a part without vertices occupies nothing; keep it harmless
    e = {lo, hi};
  }
  return e;
}

// ---------------------------------------------------------------- separation

namespace {
struct Box2 {
  double x0 = kInf, x1 = -kInf, y0 = kInf, y1 = -kInf;
};
Box2 screen_box(const Geometry& g, const std::vector<Item>& items, const Camera& v) {
  Box2 b;
  for (const auto& it : items) {
    auto ex = g.extent(it.part, v.right), ey = g.extent(it.part, v.up);
    double ox = it.offset.dot(v.right), oy = it.offset.dot(v.up);
    b.x0 = std::min(b.x0, ex.first + ox);
    b.x1 = std::max(b.x1, ex.second + ox);
    b.y0 = std::min(b.y0, ey.first + oy);
    b.y1 = std::max(b.y1, ey.second + oy);
  }
  return b;
}
Aabb items_box(const Geometry& g, const std::vector<Item>& items) {
  Aabb b;
  for (const auto& it : items) {
    const Aabb& pb = g.part_box(it.part);
    if (pb.empty()) continue;
    b.extend(Vec3(pb.min + it.offset));
    b.extend(Vec3(pb.max + it.offset));
  }
  return b;
}
double lead(const Geometry& g, const std::vector<Item>& items, const Vec3& d) {  // max of p·d
  double t = -kInf;
  for (const auto& it : items) t = std::max(t, g.extent(it.part, d).second + it.offset.dot(d));
  return t;
}
double trail(const Geometry& g, const std::vector<Item>& items, const Vec3& d) {  // min of p·d
  double t = kInf;
  for (const auto& it : items) t = std::min(t, g.extent(it.part, d).first + it.offset.dot(d));
  return t;
}
}  // namespace

std::vector<Item> in_path(const Geometry& g, const std::vector<Item>& moving, const std::vector<Item>& fixed,
                          const Vec3& dir) {
  if (moving.empty()) return {};
  Vec3 d = unit_or(dir, Vec3::UnitZ());
  // Two unit vectors across d, chosen deterministically.
  Vec3 t = std::fabs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Vec3 e1 = d.cross(t).normalized(), e2 = d.cross(e1).normalized();
  // Extents across d from the parts' boxes (corners): a cheap, conservative filter.
  auto span = [&](const std::vector<Item>& items, const Vec3& e) {
    double lo = kInf, hi = -kInf;
    for (const auto& it : items) {
      const Aabb& b = g.part_box(it.part);
      if (b.empty()) continue;
      Vec3 c = b.center() + it.offset, h = 0.5 * b.size();
      double r = std::fabs(h.x() * e.x()) + std::fabs(h.y() * e.y()) + std::fabs(h.z() * e.z());
      lo = std::min(lo, c.dot(e) - r);
      hi = std::max(hi, c.dot(e) + r);
    }
    return std::make_pair(lo, hi);
  };
  auto m1 = span(moving, e1), m2 = span(moving, e2);
  double margin = 0.01 * g.diagonal();
  std::vector<Item> out;
  for (const auto& it : fixed) {
    auto f1 = span({it}, e1), f2 = span({it}, e2);
    if (f1.first < m1.second + margin && m1.first < f1.second + margin && f2.first < m2.second + margin &&
        m2.first < f2.second + margin)
      out.push_back(it);
  }
  return out;
}

double separation(const Geometry& g, const std::vector<Item>& moving, const std::vector<Item>& fixed_all, const Vec3& dir,
                  const Camera& view) {
  if (moving.empty()) return 0;
  Vec3 d = unit_or(dir, Vec3::UnitZ());
  const double diag = g.diagonal();
  double moving_size = items_box(g, moving).diagonal();
  double gap = 0.10 * diag + 0.25 * moving_size;
  // Only what lies across the insertion path matters: parts off to the side are not in the way.
  std::vector<Item> fixed = in_path(g, moving, fixed_all, d);
  if (fixed.empty()) return gap;
  // Along d: the moving side's leading face must come back past the fixed side's trailing face.
  double k3 = std::max(0.0, lead(g, moving, d) - trail(g, fixed, d)) + gap;
  // On the screen: the moving silhouette's box travels along u = the projection of −d.
  double ux = -d.dot(view.right), uy = -d.dot(view.up);
  if (std::hypot(ux, uy) < 0.25) return k3;  // seen nearly along d: the screen cannot separate them
  Box2 m = screen_box(g, moving, view), f = screen_box(g, fixed, view);
  double margin = 0.06 * diag;
  double ks = kInf;
  auto axis = [&](double u, double m0, double m1, double f0, double f1) {
    if (std::fabs(u) < 0.1) return;
    double k = u > 0 ? (f1 - m0 + margin) / u : (f0 - m1 - margin) / u;
    ks = std::min(ks, std::max(0.0, k));
  };
  axis(ux, m.x0, m.x1, f.x0, f.x1);
  axis(uy, m.y0, m.y1, f.y0, f.y1);
  if (ks > k3 && ks <= k3 + 0.75 * diag) return ks;
  return k3;
}

// ---------------------------------------------------------------- shots

namespace {
Role rest_role(const Geometry& g, int part) {
  return g.assembly().parts[static_cast<std::size_t>(part)].kind == "fastener" ? Role::Fastener : Role::Built;
}

std::string name_list(const std::vector<std::string>& names, std::size_t max_names = 6) {
  std::string s;
  for (std::size_t k = 0; k < names.size() && k < max_names; ++k) s += (k ? ", " : "") + names[k];
  if (names.size() > max_names) s += ", \xE2\x80\xA6 (+" + std::to_string(names.size() - max_names) + " more)";
  return s;
}
}  // namespace

std::string direction_text(const Vec3& dir, const Vec3& up) {
  Vec3 d = unit_or(dir, Vec3::UnitZ());
  Vec3 u = unit_or(up, Vec3::UnitZ());
  std::string s;
  const char* names = "XYZ";
  for (int i = 0; i < 3 && s.empty(); ++i)
    for (int sign : {1, -1})
      if ((d - sign * Vec3::Unit(i)).norm() < 1e-6) s = std::string(sign > 0 ? "+" : "-") + names[i];
  if (s.empty()) {
    auto num = [](double x) {
      if (std::fabs(x) < 0.005) return std::string("0");
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.2f", x);
      return std::string(buf);
    };
    s = "(" + num(d.x()) + ", " + num(d.y()) + ", " + num(d.z()) + ")";
  }
  double du = d.dot(u);
  if (du > 0.999) s += " (up)";
  if (du < -0.999) s += " (down)";
  return s;
}

std::vector<Shot> step_shots(const Geometry& g, const Plan& plan, const Camera& view) {
  const Assembly& a = g.assembly();
  const double diag = g.diagonal();
  std::vector<Shot> shots;
  std::vector<char> assembled(a.parts.size(), 0);
  const int n = static_cast<int>(plan.steps.size());
  for (const Step& s : plan.steps) {
    Vec3 d = unit_or(s.insert_direction, Vec3::UnitZ());
    std::vector<char> moving(a.parts.size(), 0), base(a.parts.size(), 0);
    for (const auto& m : s.moving) moving[static_cast<std::size_t>(a.find(m))] = 1;
    for (const auto& b : s.base) base[static_cast<std::size_t>(a.find(b))] = 1;
    Shot shot;
    char name[32];
    std::snprintf(name, sizeof name, "step-%03d", s.index);
    shot.name = name;
    shot.step = s.index;
    shot.insert_direction = d;
    std::vector<Item> built, mov;
    for (std::size_t p = 0; p < a.parts.size(); ++p) {  // part-id order: deterministic
      int id = static_cast<int>(p);
      if (moving[p])
        mov.push_back({id, Vec3::Zero(), Role::Moving});
      else if (base[p] || assembled[p])
        built.push_back({id, Vec3::Zero(), rest_role(g, id)});
    }
    for (std::size_t p = 0; p < a.parts.size(); ++p)
      if (moving[p] || base[p]) assembled[p] = 1;
    double k = separation(g, mov, built, d, view);
    for (auto& it : mov) it.offset = -k * d;
    std::vector<Item> ghosts;   // rotations and paths (issue 12): render/path_scene.cpp
    if (!s.path.empty())
      for (const Glyph& gl : path_poses(g, s, mov, ghosts)) shot.glyphs.push_back(gl);
    // The arrow runs along d through the moving side's centre, in the gap it has to travel across: up to the
    // near face of the built parts in its path, or to its own placement when they lie beyond it (a moving
    // side that does not touch them, issue 29: the arrow ends where the parts go, not at a far part).
    Aabb mb = items_box(g, mov);
    Vec3 c = mb.empty() ? g.box().center() : mb.center();
    auto on_axis = [&](double t) -> Vec3 { return c + (t - c.dot(d)) * d; };
    double t_lead = lead(g, mov, d);  // displaced
    std::vector<Item> target = in_path(g, mov, built, d);
    double t_end = target.empty() ? t_lead + k : std::min(trail(g, target, d), t_lead + k);
    double len = std::max(t_end - t_lead, 1e-6 * diag);
    double r = 0.012 * diag;
    if (s.path.empty()) shot.glyphs.push_back({Role::Arrow, on_axis(t_lead + 0.12 * len), on_axis(t_end - 0.08 * len), r});
    if (!s.tools.empty()) {
      double t_back = trail(g, mov, d);
      shot.glyphs.push_back({Role::Tool, on_axis(t_back - 0.30 * diag), on_axis(t_back - 0.03 * diag), 0.7 * r});
    }
    shot.items = built;
    shot.items.insert(shot.items.end(), ghosts.begin(), ghosts.end());
    shot.items.insert(shot.items.end(), mov.begin(), mov.end());
    // Caption.
    std::string l1 = "Step " + std::to_string(s.index) + " of " + std::to_string(n) + ": add " + name_list(s.moving);
    // The direction first: a long list of base parts is what the caption's fit cuts off, never it.
    std::string l2 = "direction " + direction_text(d, a.up);
    if (s.motion != "translation") l2 += "  \xC2\xB7  motion " + s.motion;
    l2 += "  \xC2\xB7  onto " + name_list(s.base);
    shot.caption = {l1, l2};
    std::string l3;
    if (!s.fastener.empty()) l3 = "fastener " + s.fastener;
    if (!s.tools.empty()) l3 += std::string(l3.empty() ? "" : "  \xC2\xB7  ") + "tool " + name_list(s.tools, 3);
    if (!l3.empty()) shot.caption.push_back(l3);
    add_clamp_glyphs(g, s, shot);
    if (s.robust && !*s.robust) {   // issue 26 (docs/tolerances.md): the fragile marker, a caption line
      std::string at;
      for (const auto& f : s.fragile) at += (at.empty() ? "" : ", ") + f.staying;
      shot.caption.push_back("FRAGILE within tolerance" + (at.empty() ? std::string() : ": too tight at " + at));
    }
    shots.push_back(std::move(shot));
  }
  return shots;
}

namespace {
// A tree when plan.json has none: fold the steps, each joining the groups that hold its base and its
// moving parts.
TreeNode tree_from_steps(const Plan& plan) {
  std::vector<TreeNode> groups;
  auto take = [&](const std::vector<std::string>& names) {
    TreeNode out;
    std::vector<TreeNode> picked;
    std::set<std::string> want(names.begin(), names.end());
    for (auto it = groups.begin(); it != groups.end();) {
      bool hit = std::any_of(it->parts.begin(), it->parts.end(), [&](const std::string& p) { return want.count(p) > 0; });
      if (hit) {
        picked.push_back(std::move(*it));
        it = groups.erase(it);
      } else {
        ++it;
      }
    }
    std::set<std::string> have;
    for (const auto& gnode : picked) have.insert(gnode.parts.begin(), gnode.parts.end());
    for (const auto& nme : names)
      if (!have.count(nme)) picked.push_back(TreeNode{{nme}, 0, {}, ""});
    if (picked.size() == 1) return picked[0];
    for (const auto& gnode : picked) out.parts.insert(out.parts.end(), gnode.parts.begin(), gnode.parts.end());
    return out;  // several groups joined without a step: one leaf
  };
  for (const Step& s : plan.steps) {
    TreeNode mv = take(s.moving);
    TreeNode bs = take(s.base);
    TreeNode node;
    node.parts = bs.parts;
    node.parts.insert(node.parts.end(), mv.parts.begin(), mv.parts.end());
    node.step = s.index;
    node.children = {std::move(bs), std::move(mv)};
    groups.push_back(std::move(node));
  }
  if (groups.size() == 1) return groups[0];
  TreeNode root;
  for (const auto& gnode : groups) root.parts.insert(root.parts.end(), gnode.parts.begin(), gnode.parts.end());
  return root;
}

// The exploded view's items, children before parents (reverse preorder): a node's moving side is offset
// back along its step's insertion direction until it clears the base side; its own children carry the
// offset along. No recursion: the tree of a linear plan is as deep as the part count.
std::vector<Item> explode(const Geometry& g, const Plan& plan, const Camera& view, const TreeNode& root) {
  const Assembly& a = g.assembly();
  FlatTree t = flatten_tree(root);
  if (t.nodes.empty()) return {};
  std::vector<std::vector<Item>> items(t.nodes.size());
  for (std::size_t k = t.nodes.size(); k-- > 0;) {
    const TreeNode& node = *t.nodes[k].node;
    std::vector<Item>& out = items[k];
    if (node.children.size() != 2 || node.step < 1) {
      for (const auto& p : tree_parts(node)) {
        int id = a.find(p);
        out.push_back({id, Vec3::Zero(), rest_role(g, id)});
      }
      continue;
    }
    std::vector<Item> base = std::move(items[static_cast<std::size_t>(t.nodes[k].children[0])]);
    std::vector<Item> mov = std::move(items[static_cast<std::size_t>(t.nodes[k].children[1])]);
    Vec3 d = unit_or(plan.steps[static_cast<std::size_t>(node.step - 1)].insert_direction, Vec3::UnitZ());
    double dist = separation(g, mov, base, d, view);
    for (auto& it : mov) it.offset -= dist * d;
    out = std::move(base);
    out.insert(out.end(), mov.begin(), mov.end());
  }
  return std::move(items[0]);
}
}  // namespace

Shot exploded_shot(const Geometry& g, const Plan& plan, const Camera& view) {
  const Assembly& a = g.assembly();
  Shot shot;
  shot.name = "exploded";
  TreeNode folded;
  if (tree_empty(plan.tree)) folded = tree_from_steps(plan);
  std::vector<Item> items = explode(g, plan, view, tree_empty(plan.tree) ? folded : plan.tree);
  // Parts the tree leaves out (a partial, infeasible plan) stay in place; each part is drawn once.
  std::vector<char> seen(a.parts.size(), 0);
  for (const auto& it : items)
    if (!seen[static_cast<std::size_t>(it.part)]) {
      seen[static_cast<std::size_t>(it.part)] = 1;
      shot.items.push_back(it);
    }
  for (std::size_t p = 0; p < a.parts.size(); ++p)
    if (!seen[p]) shot.items.push_back({static_cast<int>(p), Vec3::Zero(), rest_role(g, static_cast<int>(p))});
  std::sort(shot.items.begin(), shot.items.end(), [](const Item& x, const Item& y) { return x.part < y.part; });
  std::string l1 = (a.name.empty() ? std::string("Product") : a.name) + ": exploded view, " +
                   std::to_string(a.parts.size()) + (a.parts.size() == 1 ? " part" : " parts");
  if (plan.status != "complete") l1 += " (plan " + plan.status + ")";
  shot.caption = {l1};
  return shot;
}

Shot assembled_shot(const Geometry& g, const Camera& view) {
  const Assembly& a = g.assembly();
  Shot shot;
  shot.name = "assembled";
  for (std::size_t p = 0; p < a.parts.size(); ++p)
    shot.items.push_back({static_cast<int>(p), Vec3::Zero(), rest_role(g, static_cast<int>(p))});
  shot.caption = {(a.name.empty() ? std::string("Product") : a.name) + ": assembled, " + std::to_string(a.parts.size()) +
                  (a.parts.size() == 1 ? " part" : " parts")};
  (void)view;
  return shot;
}

// ---------------------------------------------------------------- framing

std::array<double, 6> screen_bounds(const Geometry& g, const Shot& s, const Camera& v) {
  std::array<double, 6> b = {kInf, -kInf, kInf, -kInf, kInf, -kInf};
  const Vec3* axes[3] = {&v.right, &v.up, &v.eye};
  for (const auto& it : s.items)
    for (int k = 0; k < 3; ++k) {
      auto e = g.extent(it.part, *axes[k]);
      if (it.rotation.w() < 1 - 1e-12) {   // turned (a pose along a path): the box's sphere
        const Aabb& pb = g.part_box(it.part);
        double mid = (it.rotation * pb.center()).dot(*axes[k]), rad = 0.5 * pb.diagonal();
        e = {mid - rad, mid + rad};
      }
      double o = it.offset.dot(*axes[k]);
      b[2 * k] = std::min(b[2 * k], e.first + o);
      b[2 * k + 1] = std::max(b[2 * k + 1], e.second + o);
    }
  for (const auto& gl : s.glyphs)
    for (const Vec3& p : {gl.from, gl.to})
      for (int k = 0; k < 3; ++k) {
        double t = p.dot(*axes[k]), r = 3 * gl.radius;  // the arrow head and tool handle are wider
        b[2 * k] = std::min(b[2 * k], t - r);
        b[2 * k + 1] = std::max(b[2 * k + 1], t + r);
      }
  return b;
}

std::array<double, 6> merge_bounds(const std::array<double, 6>& a, const std::array<double, 6>& b) {
  return {std::min(a[0], b[0]), std::max(a[1], b[1]), std::min(a[2], b[2]),
          std::max(a[3], b[3]), std::min(a[4], b[4]), std::max(a[5], b[5])};
}

void frame(Camera& cam, const std::array<double, 6>& bounds, double aspect) {
  std::array<double, 6> b = bounds;
  if (!(b[0] <= b[1]) || !(b[2] <= b[3]) || !(b[4] <= b[5])) b = {-1, 1, -1, 1, -1, 1};  // nothing to show
  double w = b[1] - b[0], h = b[3] - b[2];
  double size = std::max({h, w / std::max(aspect, 1e-6), 1e-9 * (1 + std::fabs(b[0]) + std::fabs(b[2]))});
  cam.center = 0.5 * (b[0] + b[1]) * cam.right + 0.5 * (b[2] + b[3]) * cam.up + 0.5 * (b[4] + b[5]) * cam.eye;
  cam.half_height = 0.5 * size * 1.08;
  cam.half_depth = 0.5 * (b[5] - b[4]) * 1.05 + 1e-6 * size + 1e-9;
}

}  // namespace asmplan::render
