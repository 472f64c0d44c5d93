// Fastener detection (paper, 8.4): candidates declared, by name and by shape, their records, their order,
// what they fasten, and the ones planned as ordinary parts after all; the shapes computed ahead.
#include "constraints/internal.h"

#include <functional>
#include <set>

namespace asmplan::constraints::detail {
namespace {

// A declared size (M4: 4 mm) far from the measured one (the shank's, or a ring's hole) most often means
// wrong units (an inch product read as millimetres is 25.4 times too large): a warning that says so.
void size_check(Builder& B, int p, double declared, const FastenerShape& sh) {
  double measured = !sh.valid ? 0 : sh.ring ? 2 * sh.inner_radius : 2 * sh.shank_radius;
  if (!(measured > 0)) return;
  double ratio = measured / declared;
  if (ratio <= 3 && ratio >= 1.0 / 3) return;
  B.warnings.push_back("fastener \"" + B.a.parts[p].name + "\": declared size " + fmt("%.4g", snap(declared)) + " but it measures " +
                       fmt("%.4g", snap(measured)) + " mm across (" + fmt("%.4g", snap(ratio)) + " times): are the units right (" +
                       "assembly units \"" + B.a.units + "\"; product.json `units`, or the STEP file's own)?");
}

// Coaxial: both axisymmetric or rings (a square nut has an axis too), axes parallel and close.
bool coaxial(const FastenerShape& f, const FastenerShape& g, double tol) {
  if (!f.valid || !g.valid || !(f.axisymmetric || f.ring) || !(g.axisymmetric || g.ring) ||
      std::abs(f.axis.dot(g.axis)) < 0.996)
    return false;
  Vec3 d = f.center - g.center;
  return (d - d.dot(g.axis) * g.axis).norm() <= 0.25 * std::max({g.shank_radius, f.shank_radius, f.inner_radius}) + tol;
}

// Position of p along h's axis, 0 at mid-length.
double along(const FastenerShape& h, const Vec3& p) { return (p - h.center).dot(h.axis) - 0.5 * (h.t_min + h.t_max); }

// Geometry outranks names: a part named like a ring fastener (nut, washer) with no hole through it, or like
// a rod fastener (screw, bolt, pin, ...) that is neither axisymmetric nor slender nor a ring, is a part
// after all; the reason, or "".
std::string name_contradicted(const std::string& word, const FastenerShape& s) {
  if (!s.valid) return "";
  const bool ring_word = word == "nut" || word == "locknut" || word == "hexnut" || word == "wingnut" || word == "washer";
  const bool rod_word = word == "screw" || word == "setscrew" || word == "capscrew" || word == "woodscrew" || word == "bolt" ||
                        word == "pin" || word == "dowel" || word == "stud" || word == "rivet" || word == "shcs" ||
                        word == "bhcs" || word == "fhcs";
  if (ring_word && !s.ring) return "is named like a " + word + " but has no hole through it (" + s.describe() + ")";
  if (rod_word && !s.axisymmetric && !s.slender && !s.ring)
    return "is named like a " + word + " but is neither round nor slender (" + s.describe() + ")";
  return "";
}

}  // namespace

// Detection by shape considers only parts small beside the product: the box diagonal and the volume within
// ConstraintOptions' small_fraction and small_volume of the product's (find_fasteners, precompute_shapes).
bool small_enough(const ConstraintOptions& opt, const Aabb& box, const Aabb& product, double volume, double total) {
  return box.diagonal() <= opt.small_fraction * product.diagonal() && volume <= opt.small_volume * total;
}

// Fastener candidates: declared in the manifest, by name, by shape (small, axisymmetric or slender,
// touching >= 2 parts); shape candidates become fasteners when removable along their own axis once the
// fasteners found so far are out (a bolt held by a nut is found after the nut), ignoring the parts they
// interfere with (a screw modelled into the wood it cuts): a fixpoint.
void find_fasteners(Builder& B) {
  const Assembly& a = B.a;
  for (std::size_t k = 0; k < a.fasteners.size(); ++k) {
    const auto& f = a.fasteners[k];
    std::string rule = "fasteners[" + std::to_string(k) + "] (" + f.part + ")";
    int id = B.part_id(f.part, rule);
    if (a.parts[id].kind_declared && a.parts[id].kind == "part")
      throw InputError(where_rules() + rule + ": part \"" + f.part + "\" is declared of kind \"part\", not a fastener");
    if (B.decl.count(id)) throw InputError(where_rules() + rule + ": fastener \"" + f.part + "\" is declared twice");
    B.decl[id] = &f;
    B.kind[id] = 1;
  }
  const Aabb product = B.ctx->cache->product_box();
  double total_volume = 0;
  for (int p = 0; p < B.n; ++p) total_volume += B.volume_of(p);
  for (int p = 0; p < B.n; ++p) {
    const Part& part = a.parts[p];
    if (B.kind[p] || (part.kind_declared && part.kind == "part")) continue;
    const std::string word = B.opt.detect_by_name ? fastener_word(part.name) : "";
    std::string contradicted = word.empty() ? "" : name_contradicted(word, B.shape_of(p));
    if (!contradicted.empty())
      B.warnings.push_back("part \"" + part.name + "\" " + contradicted + ": planned as an ordinary part");
    if (part.kind == "fastener") B.kind[p] = 1;
    else if (!word.empty() && contradicted.empty()) B.kind[p] = 2;
    else if (B.opt.detect_by_shape && contradicted.empty() && B.touches[p].size() >= 2 &&
             small_enough(B.opt, B.ctx->cache->box(p), product, B.volume_of(p), total_volume)) {
      const FastenerShape& s = B.shape_of(p);
      if (s.valid && (s.axisymmetric || s.slender || s.head == "square")) B.kind[p] = 3;
    }
  }
  // A flat ring that is not round (a square nut) is a fastener candidate only on the axis of a round one
  // it touches (its bolt): a plate with one hole is not a nut by its shape alone.
  for (int p = 0; p < B.n; ++p) {
    if (B.kind[p] != 3 || B.shape_of(p).axisymmetric || B.shape_of(p).slender) continue;
    bool on_bolt = false;
    for (int q : B.touches[p])
      on_bolt = on_bolt || (B.kind[q] != 0 && B.shape_of(q).axisymmetric && coaxial(B.shape_of(p), B.shape_of(q), B.tol));
    if (!on_bolt) B.kind[p] = 0;
  }
  for (int p = 0; p < B.n; ++p) B.is_fastener[p] = B.kind[p] == 1 || B.kind[p] == 2;
  sweep_paths(B);
  for (bool changed = true; changed;) {
    changed = false;
    for (int p = 0; p < B.n; ++p) {
      if (B.kind[p] != 3 || B.is_fastener[p]) continue;
      for (const auto& [d, swept] : B.directions(p)) {
        if (std::abs(d.dot(B.shape_of(p).axis)) < 0.999) continue;   // along its own axis only
        bool free = true;
        for (int j : B.blockers(p, d, swept, B.interferes[p])) free = free && B.is_fastener[j];
        if (free) { B.is_fastener[p] = 1; changed = true; break; }
      }
    }
  }
}

// One FastenerInfo per fastener (not yet demoted): what made it one, its head type and size.
void fastener_infos(Builder& B) {
  const Assembly& a = B.a;
  const Aabb product = B.ctx->cache->product_box();
  B.ctx->fasteners.clear();
  B.ctx->fastener_of.assign(B.n, -1);
  for (int p = 0; p < B.n; ++p) {
    if (!B.is_fastener[p]) continue;
    FastenerInfo f;
    f.part = p;
    f.declared = B.kind[p] == 1;
    f.shape = B.shape_of(p);
    f.touches = B.touches[p];
    if (B.kind[p] == 1) { f.found_by = "manifest"; f.why = "declared in the manifest"; }
    else if (B.kind[p] == 2) { f.found_by = "name"; f.why = "the name \"" + a.parts[p].name + "\" has the word \"" + fastener_word(a.parts[p].name) + "\""; }
    else {
      f.found_by = "shape";
      f.why = "small (" + fmt("%.4g", snap(B.ctx->cache->box(p).diagonal())) + " mm across, product " + fmt("%.4g", snap(product.diagonal())) + " mm), " +
              f.shape.describe() + ", touches " + std::to_string(f.touches.size()) + " parts, removable along its axis";
    }
    if (B.kind[p] != 3) f.why += "; shape: " + f.shape.describe();
    const FastenerDecl* d = B.declared(p);
    f.head = d && !d->head.empty() ? (d->head == "none" ? "plain" : d->head) : "";
    if (!f.head.empty()) {
      const auto& heads = known_head_types();
      if (std::find(heads.begin(), heads.end(), f.head) == heads.end())
        throw InputError(where_rules() + "fasteners (" + a.parts[p].name + "): unknown head type \"" + d->head + "\"");
    }
    // Geometry outranks names: a nut's word says "hex", its flat-sided outline says "square"; only a
    // name that says what the geometry cannot show (torx, phillips, socket, ...) is taken over the shape.
    const std::string hint = head_hint(a.parts[p].name);
    const bool word_only = hint == "hex" && head_hint("hex " + fastener_word(a.parts[p].name)) == "hex" &&
                           head_hint(fastener_word(a.parts[p].name)) == "hex";   // "nut": a word, not a shape
    if (f.head.empty()) f.head = f.shape.head == "square" || (word_only && !f.shape.head.empty()) ? f.shape.head : hint;
    if (f.head.empty()) f.head = f.shape.head;
    f.size = d && d->size > 0 ? d->size : f.shape.size;
    if (d && d->size > 0) size_check(B, p, d->size, f.shape);
    B.ctx->fastener_of[p] = static_cast<int>(B.ctx->fasteners.size());
    B.ctx->fasteners.push_back(std::move(f));
  }
}

// A washer: a thin ring (shorter along its axis than half its outer radius: FastenerShape::head "washer"),
// or a ring named so.
namespace {
bool washer(const Builder& B, const FastenerInfo& f) {
  return f.shape.valid && f.shape.ring && (f.shape.head == "washer" || fastener_word(B.a.parts[f.part].name) == "washer");
}
}  // namespace

// Order between touching fasteners (FastenerInfo::depends, ::nuts). Coaxial ones are threaded on each
// other, which the geometry does not show: a ring (nut, washer) on the tip side of a headed fastener goes
// in after it, on the head side before it; of two rings on one bolt, the one farther from the joint goes
// in after the nearer one. Otherwise f goes in after g when f can leave with g present and g cannot leave
// while f is there.
void fastener_order(Builder& B) {
  auto& fasteners = B.ctx->fasteners;
  auto leaves_without_hitting = [&](int p, int q) {
    for (const auto& [d, swept] : B.directions(p))
      if (!contains(B.blockers(p, d, swept, B.interferes[p]), q)) return true;
    return false;
  };
  for (auto& f : fasteners) {
    const FastenerShape& fs_ = f.shape;
    for (int g : f.touches) {
      if (!B.is_fastener[g]) continue;
      FastenerInfo& gf = *B.info_of(g);
      const FastenerShape& gs = gf.shape;
      bool after;
      if (coaxial(fs_, gs, B.tol) && fs_.ring && gs.has_head) {
        after = along(gs, fs_.center) < 0;          // tip side
        if (after) gf.nuts.push_back(f.part);
      } else if (coaxial(fs_, gs, B.tol) && gs.ring && fs_.has_head) {
        after = along(fs_, gs.center) > 0;          // g on f's head side: f after g
        if (after && washer(B, gf)) gf.under = f.part;
      } else if (coaxial(fs_, gs, B.tol) && fs_.ring && gs.ring) {
        const FastenerShape* h = nullptr;           // the headed fastener through both
        for (const auto& o : fasteners)
          if (o.shape.has_head && coaxial(fs_, o.shape, B.tol) && coaxial(gs, o.shape, B.tol)) { h = &o.shape; break; }
        if (!h) continue;
        double tf = along(*h, fs_.center), tg = along(*h, gs.center);
        after = tf < 0 ? tf < tg : tf > tg;         // farther from the joint
        if (after && washer(B, gf) && !washer(B, f)) gf.under = f.part;   // a washer under a nut
      } else {
        after = leaves_without_hitting(f.part, g) && !leaves_without_hitting(g, f.part);
      }
      if (after) f.depends.push_back(g);
    }
  }
}

// Fastened parts: declared, else the non-fastener parts it touches and what the fasteners it goes in after
// fasten; a bolt also clamps what its nuts touch (its shank may pass a clearance hole without touching).
void fastened_parts(Builder& B) {
  auto& fasteners = B.ctx->fasteners;
  std::vector<int> state(fasteners.size(), 0);
  std::function<void(int)> resolve = [&](int k) {
    if (state[k]) return;
    state[k] = 1;   // a dependency cycle stops here
    FastenerInfo& f = fasteners[k];
    const FastenerDecl* d = B.declared(f.part);
    std::vector<int> fs;
    if (d && !d->fastens.empty()) {
      std::string rule = "fasteners (" + B.a.parts[f.part].name + ").fastens";
      for (const auto& name : d->fastens) {
        int id = B.part_id(name, rule);
        if (id == f.part) throw InputError(where_rules() + rule + ": a fastener cannot fasten itself");
        fs.push_back(id);
      }
    } else {
      for (int t : f.touches)
        if (!B.is_fastener[t]) fs.push_back(t);
      for (int g : f.depends) {
        resolve(B.ctx->fastener_of[g]);
        const auto& gf = fasteners[B.ctx->fastener_of[g]].fastens;
        fs.insert(fs.end(), gf.begin(), gf.end());
      }
    }
    f.fastens = sorted_unique(fs);
    state[k] = 2;
  };
  for (std::size_t k = 0; k < fasteners.size(); ++k) resolve(static_cast<int>(k));
  for (auto& f : fasteners) {
    const FastenerDecl* d = B.declared(f.part);
    if (d && !d->fastens.empty()) continue;
    std::vector<int> fs = f.fastens;
    for (int nut : f.nuts)
      for (int t : B.touches[nut])
        if (!B.is_fastener[t]) fs.push_back(t);
    f.fastens = sorted_unique(fs);
  }
  // A washer goes in with the fastener it lies under (issue 22, item 2): it fastens what that one fastens,
  // so it is placed once they are all in (not early into the part it rests on), right before it.
  for (auto& f : fasteners) {
    if (f.under < 0 || B.ctx->fastener_of[f.under] < 0 || (B.declared(f.part) && !B.declared(f.part)->fastens.empty()))
      continue;
    const auto& hf = fasteners[B.ctx->fastener_of[f.under]].fastens;
    std::vector<int> fs = f.fastens;
    fs.insert(fs.end(), hf.begin(), hf.end());
    f.fastens = sorted_unique(fs);
    f.why += "; a washer under " + B.ctx->names[f.under] + ": goes in with it";
  }
}

void set_targets(FastenerInfo& f) {
  std::vector<int> t = f.depends;
  t.push_back(f.part);
  f.targets = sorted_unique(t);
}

// A fastener that fastens nothing: an error when declared, else a part after all. Then the order and
// the tool targets among the fasteners that are left.
void drop_fastening_nothing(Builder& B) {
  auto& ctx = *B.ctx;
  std::vector<FastenerInfo> kept;
  for (auto& f : ctx.fasteners) {
    if (!f.fastens.empty()) { kept.push_back(std::move(f)); continue; }
    if (f.declared)
      throw InputError(where_rules() + "fasteners (" + B.a.parts[f.part].name + "): the fastener fastens nothing: it touches no other part and declares no \"fastens\"");
    B.warnings.push_back("part \"" + B.a.parts[f.part].name + "\" looks like a fastener (" + f.found_by +
                         ") but touches no part other than fasteners: planned as a part");
    B.is_fastener[f.part] = 0;
    B.kind[f.part] = 0;
  }
  ctx.fasteners = std::move(kept);
  ctx.fastener_of.assign(B.n, -1);
  for (std::size_t k = 0; k < ctx.fasteners.size(); ++k) ctx.fastener_of[ctx.fasteners[k].part] = static_cast<int>(k);
  for (auto& f : ctx.fasteners) {
    std::vector<int> dep, nuts;
    for (int g : f.depends)
      if (B.is_fastener[g]) dep.push_back(g);
    for (int g : f.nuts)
      if (B.is_fastener[g]) nuts.push_back(g);
    f.depends = sorted_unique(dep);
    f.nuts = sorted_unique(nuts);
    set_targets(f);
  }
}

// Interference of fasteners is insertion (threading, pressing) when a fastener interferes only with parts
// it fastens or with its threaded bolt or nut: FastenerInfo::inserted. A fastener that interferes with
// anything else stays joined to it (the interference policy) and is planned as an ordinary part; so is a
// headless one (nut, washer, pin) whose path along both ends of its axis is blocked by its own fastened
// parts (a captive nut in a slot, which slides in sideways). A headed one that its fastened parts block
// keeps its placement rule: that is a real lock, reported with the blocking parts. Returns whether a fastener was demoted (the caller starts over).
bool insertions_and_demotions(Builder& B) {
  auto& ctx = *B.ctx;
  const auto& names = ctx.names;
  bool any = false;
  auto demote = [&](const FastenerInfo& f, const std::string& why) {
    B.is_fastener[f.part] = 0;
    B.demoted[f.part] = why;
    B.warnings.push_back("fastener \"" + names[f.part] + "\" (" + f.found_by + ") " + why + ": planned as an ordinary part");
    any = true;
  };
  for (auto& f : ctx.fasteners) {
    std::vector<int> partners = f.fastens;
    partners.insert(partners.end(), f.depends.begin(), f.depends.end());
    partners.insert(partners.end(), f.nuts.begin(), f.nuts.end());
    for (const auto& g : ctx.fasteners)
      if (contains(g.depends, f.part) || contains(g.nuts, f.part)) partners.push_back(g.part);
    partners = sorted_unique(partners);
    std::vector<int> other;
    for (int j : B.interferes[f.part])
      if (!contains(partners, j)) other.push_back(j);
    if (!other.empty()) {
      demote(f, "interferes with " + join_names(other, names) + ", which it does not fasten (so they stay joined)");
      continue;
    }
    f.inserted = B.interferes[f.part];
    std::vector<int> least;
    bool clear = false, have = false;
    for (const auto& [d, swept] : B.directions(f.part)) {
      std::vector<int> own;
      for (int j : B.blockers(f.part, d, swept, f.inserted))
        if (contains(f.fastens, j)) own.push_back(j);
      if (own.empty()) { clear = true; break; }
      if (!have || own.size() < least.size()) { least = own; have = true; }
    }
    if (!clear && have && !f.shape.has_head)
      demote(f, "cannot go in along its axis: every way in is blocked by what it fastens (" + join_names(least, names) + ")");
  }
  return any;
}

// Driven fasteners (FastenerInfo::driven): a headed one that is not pressed (pin, dowel, rivet), one named
// like a screw or bolt, and a headless rod found by shape that is threaded into (interferes with) one of
// its parts through another it only touches: a screw whose head or drive is not modelled. Its head is then
// unknown (a generic screwdriver, no wider than the rod). Nuts, washers and pins are not driven.
void driven_fasteners(Builder& B) {
  auto& ctx = *B.ctx;
  for (auto& f : ctx.fasteners) {
    const std::string word = fastener_word(ctx.names[f.part]);
    const bool screw_word = word == "screw" || word == "setscrew" || word == "capscrew" || word == "woodscrew" ||
                            word == "bolt" || word == "shcs" || word == "bhcs" || word == "fhcs";
    std::vector<int> through;
    for (int j : f.fastens)
      if (!contains(f.inserted, j) && contains(f.touches, j)) through.push_back(j);
    const bool threaded_rod = f.found_by == "shape" && !f.shape.has_head && !f.shape.ring && !f.inserted.empty() &&
                              !through.empty() && !B.declared(f.part);
    f.driven = !pressed_head(f.head) && (f.shape.has_head || screw_word) && !f.shape.ring;
    if (threaded_rod) {
      f.driven = true;
      f.head = "";
      f.why += "; headless, threaded into " + join_names(f.inserted, ctx.names) + " through " + join_names(through, ctx.names) +
               ": a screw whose drive is not modelled, driven after all it fastens";
    }
  }
}

}  // namespace asmplan::constraints::detail

namespace asmplan::constraints {

using detail::small_enough;

ShapeCache precompute_shapes(const Assembly& a, const std::vector<Mesh>& meshes, const ConstraintOptions& opt) {
  const std::size_t n = std::min(a.parts.size(), meshes.size());
  ShapeCache c;
  c.volume.assign(meshes.size(), 0);
  c.shapes.resize(meshes.size());
  c.analysed.assign(meshes.size(), 0);
  Aabb product;
  std::vector<Aabb> boxes(n);
  double total = 0;
  for (std::size_t p = 0; p < n; ++p) {
    boxes[p] = bounds(meshes[p]);
    product.extend(boxes[p]);
    c.volume[p] = std::abs(signed_volume(meshes[p]));
    total += c.volume[p];
  }
  std::set<std::string> declared;
  for (const auto& f : a.fasteners) declared.insert(f.part);
  for (std::size_t p = 0; p < n; ++p) {
    const Part& part = a.parts[p];
    bool ask = declared.count(part.name) || part.kind == "fastener" ||
               (!(part.kind_declared && part.kind == "part") &&
                ((opt.detect_by_name && !fastener_word(part.name).empty()) ||
                 (opt.detect_by_shape && small_enough(opt, boxes[p], product, c.volume[p], total))));
    if (!ask) continue;
    c.shapes[p] = analyse_fastener_shape(meshes[p]);
    c.analysed[p] = 1;
  }
  return c;
}

}  // namespace asmplan::constraints
