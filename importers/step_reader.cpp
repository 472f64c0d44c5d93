// STEP reader through OpenCASCADE XCAF: walks the assembly tree of the document (free shapes,
// components, referred shapes) composing instance locations, and tessellates every leaf solid with
// BRepMesh_IncrementalMesh, one task per distinct solid definition on a few threads (the instances of a
// definition, and definitions of identical B-rep, share its triangulation). OCCT converts lengths to
// millimetres (xstep.cascade.unit = MM). Before the transfer the file's references are checked
// (step_check.h): a damaged file is an error. Colours and materials: step_styles.h. With step_styles.cpp
// the only translation units that include OpenCASCADE headers.
#include "importers/readers.h"
#include "importers/phase_clock.h"
#include "importers/step_check.h"
#include "importers/step_styles.h"
#include "core/error.h"

#include <BRepBndLib.hxx>
#include <BRepTools.hxx>
#include <BRep_Builder.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Check.hxx>
#include <Interface_CheckIterator.hxx>
#include <Interface_InterfaceModel.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Poly_Triangulation.hxx>
#include <STEPCAFControl_Reader.hxx>
#include <STEPControl_Reader.hxx>
#include <Standard_Failure.hxx>
#include <TColStd_SequenceOfAsciiString.hxx>
#include <TDF_Label.hxx>
#include <TDF_LabelSequence.hxx>
#include <TDF_Tool.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopExp_Explorer.hxx>
#include <TopLoc_Location.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>
#include <Transfer_TransientProcess.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <XSControl_TransferReader.hxx>
#include <XSControl_WorkSession.hxx>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <future>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace asmplan {
namespace {

std::string label_name(const TDF_Label& l) {
  Handle(TDataStd_Name) n;
  if (!l.FindAttribute(TDataStd_Name::GetID(), n)) return "";
  TCollection_AsciiString s(n->Get());
  return s.ToCString();
}

// OpenCASCADE names an unnamed component after its referred label's entry, "=>[0:1:1:3]" (some
// writers store bare entries, "0:1:1:3"). Such a name means "no name".
bool internal_name(const std::string& n) {
  std::size_t k = 0;
  if (n.compare(0, 2, "=>") == 0) k = 2;
  bool bracket = k < n.size() && n[k] == '[';
  if (bracket) ++k;
  std::size_t digits = 0, colons = 0;
  for (; k < n.size() && (std::isdigit(static_cast<unsigned char>(n[k])) || n[k] == ':'); ++k)
    ++(n[k] == ':' ? colons : digits);
  if (bracket) {
    if (k >= n.size() || n[k] != ']') return false;
    ++k;
  }
  return k == n.size() && digits > 0 && colons > 0;
}

std::string trimmed(const std::string& n) {
  std::size_t b = n.find_first_not_of(" \t"), e = n.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : n.substr(b, e - b + 1);
}

// A user-visible name of the label, or "" for none (no name, blank, or an internal label entry).
std::string own_name(const TDF_Label& l) {
  std::string n = trimmed(label_name(l));
  return internal_name(n) ? std::string() : n;
}

std::string unit_name(std::string u) {
  std::transform(u.begin(), u.end(), u.begin(), [](unsigned char c) { return std::tolower(c); });
  if (u == "mm" || u == "millimetre" || u == "millimeter") return "mm";
  if (u == "cm" || u == "centimetre" || u == "centimeter") return "cm";
  if (u == "m" || u == "metre" || u == "meter") return "m";
  if (u == "in" || u == "inch") return "in";
  if (u == "ft" || u == "foot") return "ft";
  if (u == "um" || u == "micrometre" || u == "micrometer") return "um";
  return u;
}

struct Leaf {
  std::string name, path;
  std::string product;        // when the instance has no name of its own: the product it is named after
  TopoDS_Shape shape;         // located in the product frame
  int def = -1;               // its solid definition (index into TreeWalker::defs)
  StepStyle style;            // its colour and material in the file (step_styles.h)
};

// Something of the file that gave no body: a product or instance whose shape is missing or empty.
struct Lost {
  std::string what, why;
  bool written_empty = false;   // its shape transferred as an empty compound: nothing in the file but placements
};

struct TreeWalker {
  // From the file's text (step_check.h): the names and ids of its PRODUCTs; the ids of its unnamed
  // instances (NAUOs with an empty name, which OCCT names after their id) and the instance names.
  std::set<std::string> products, unnamed_ids, instance_names;
  std::vector<Leaf> leaves;
  std::vector<Lost> lost;
  std::map<std::string, int> def_of;  // shape label entry -> index into defs
  std::vector<int> defs;              // the first leaf of each definition, in file order
  std::vector<TopoDS_Shape> def_shapes;  // each definition's shape as the file defines it (unplaced)
  std::vector<int> twin_of;           // per definition: an earlier one of identical B-rep (find_twins), or -1
  std::set<std::string> names_seen;   // every shape label name met (the products reached)
  const StepStyles* styles = nullptr; // colours and materials; none when null
  std::vector<TDF_Label> chain;       // the instances (component labels) from the root to the walk's label

  static std::string entry(const TDF_Label& l) {
    TCollection_AsciiString e;
    TDF_Tool::Entry(l, e);
    return e.ToCString();
  }

  // `label` is a shape definition; `loc` places it; `name` is the instance name seen by the user, ""
  // when the instance has none (then the label's own product name is taken).
  void walk(const TDF_Label& label, const TopLoc_Location& loc, std::string name, std::string from_product,
            const std::string& path) {
    std::string product = own_name(label);
    if (!product.empty()) names_seen.insert(product);
    if (!products.empty() && !products.count(product)) product.clear();   // a representation item's name ("SOLID")
    if (name.empty() && !product.empty()) {
      name = product;
      from_product = product;
    }
    if (XCAFDoc_ShapeTool::IsAssembly(label)) {
      int items = 0;
      TDF_LabelSequence comps;
      XCAFDoc_ShapeTool::GetComponents(label, comps, false);
      if (comps.Length() == 0) lost.push_back({"assembly \"" + name + "\"", "it has no components"});
      for (Standard_Integer k = 1; k <= comps.Length(); ++k) {
        const TDF_Label& c = comps.Value(k);
        std::string cn = own_name(c);
        if (unnamed_ids.count(cn) && !instance_names.count(cn)) cn.clear();   // OCCT's NAUO id, not a name
        TDF_Label ref;
        if (!XCAFDoc_ShapeTool::GetReferredShape(c, ref)) {
          lost.push_back({"component " + std::to_string(k) + (cn.empty() ? "" : " \"" + cn + "\"") + " of \"" + name + "\"",
                          "it refers to no shape"});
          continue;
        }
        std::string cfrom;
        if (cn.empty()) {
          std::string rn = own_name(ref);
          if (!rn.empty() && (products.empty() || products.count(rn))) {   // the product it refers to
            cn = rn;
            cfrom = rn;
          } else if (!name.empty()) {
            // Not a product: one of several solids of this product's shape, which OCCT made a
            // component (AP203 files): "<product>_<n>" in file order.
            cn = name + "_" + std::to_string(++items);
            cfrom = from_product;
          }
        }
        std::string seg = cn.empty() ? "?" : cn;
        chain.push_back(c);
        walk(ref, loc * XCAFDoc_ShapeTool::GetLocation(c), cn, cfrom, path.empty() ? seg : path + "/" + seg);
        chain.pop_back();
      }
      return;
    }
    std::string who = name.empty() ? "an unnamed product" : "\"" + name + "\"";
    TopoDS_Shape s = XCAFDoc_ShapeTool::GetShape(label);
    if (s.IsNull()) {
      lost.push_back({who, "its shape is missing (not transferred)"});
      return;
    }
    const TopoDS_Shape unplaced = s;
    s = s.Moved(loc);   // the definition itself is kept unplaced in def_shapes
    std::vector<TopoDS_Shape> solids, unplaced_solids;
    for (TopExp_Explorer e(s, TopAbs_SOLID); e.More(); e.Next()) solids.push_back(e.Current());
    for (TopExp_Explorer e(unplaced, TopAbs_SOLID); e.More(); e.Next()) unplaced_solids.push_back(e.Current());
    if (solids.empty()) {
      // A shell or face set without a solid: keep it as one body so the mesh checks can report it.
      bool has_face = TopExp_Explorer(s, TopAbs_FACE).More();
      if (has_face) solids.push_back(s), unplaced_solids.push_back(unplaced);
    }
    if (solids.empty()) {
      lost.push_back({who, "its shape is empty (no solid, no face)", !TopExp_Explorer(s, TopAbs_VERTEX).More()});
      return;
    }
    auto it = def_of.emplace(entry(label), static_cast<int>(defs.size())).first;
    if (it->second == static_cast<int>(defs.size())) {
      defs.push_back(static_cast<int>(leaves.size()));
      def_shapes.push_back(XCAFDoc_ShapeTool::GetShape(label));
    }
    for (std::size_t k = 0; k < solids.size(); ++k) {
      Leaf l;
      bool many = solids.size() > 1;
      l.name = !many || name.empty() ? name : name + "_" + std::to_string(k + 1);
      l.product = from_product;
      l.path = many ? path + "#" + std::to_string(k + 1) : path;
      l.shape = solids[k];
      l.def = it->second;
      if (styles) l.style = styles->of(label, unplaced_solids[k], chain);
      leaves.push_back(std::move(l));
    }
  }
};

Mesh mesh_of(const TopoDS_Shape& shape) {
  Mesh m;
  for (TopExp_Explorer e(shape, TopAbs_FACE); e.More(); e.Next()) {
    const TopoDS_Face& f = TopoDS::Face(e.Current());
    TopLoc_Location floc;
    const Handle(Poly_Triangulation)& tri = BRep_Tool::Triangulation(f, floc);
    if (tri.IsNull()) continue;
    gp_Trsf xf = floc.Transformation();
    std::uint32_t base = static_cast<std::uint32_t>(m.vertices.size());
    for (Standard_Integer i = 1; i <= tri->NbNodes(); ++i) {
      gp_Pnt p = tri->Node(i).Transformed(xf);
      m.vertices.emplace_back(p.X(), p.Y(), p.Z());
    }
    bool reversed = f.Orientation() == TopAbs_REVERSED;
    for (Standard_Integer t = 1; t <= tri->NbTriangles(); ++t) {
      Standard_Integer a, b, c;
      tri->Triangle(t).Get(a, b, c);
      if (reversed) std::swap(b, c);
      m.triangles.push_back({base + std::uint32_t(a - 1), base + std::uint32_t(b - 1), base + std::uint32_t(c - 1)});
    }
  }
  return m;
}

// The part name the import stage makes of a body name (its sanitize) and the key it compares names by
// (its name_key): used to predict the de-duplication suffix that the body's warning announces.
std::string part_name_of(std::string n) {
  for (auto& ch : n)
    if (ch == '#' || ch == '/' || ch == '\\' || static_cast<unsigned char>(ch) < 32) ch = '_';
  return trimmed(n);
}
std::string key_of(const std::string& n) {
  std::string k = trimmed(n);
  for (auto& ch : k) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return k;
}

// Warnings on the bodies whose names clash with an earlier body's: the second "a" becomes "a_2",
// skipping names taken (the import stage's de-duplication, which applies it). A name taken from the
// product says so.
void name_warnings(std::vector<Body>& bodies, const std::vector<Leaf>& leaves) {
  std::vector<std::string> names;
  for (const auto& b : bodies) names.push_back(part_name_of(b.name));
  std::set<std::string> taken;
  std::map<std::string, int> count, seen;
  for (const auto& n : names) {
    taken.insert(key_of(n));
    ++count[key_of(n)];
  }
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    if (names[i].empty()) continue;
    const std::string k = key_of(names[i]);
    const int c = count[k], nth = ++seen[k];
    if (c < 2 || nth == 1) continue;
    std::string n;
    int q = nth;
    do n = names[i] + "_" + std::to_string(q++); while (taken.count(key_of(n)));
    taken.insert(key_of(n));
    const std::string& from = leaves[i].product;
    bodies[i].warnings.push_back("name \"" + names[i] + "\"" +
                                 (from.empty() ? std::string() : " (its product's: the STEP instance has no name of its own)") +
                                 " is shared by " + std::to_string(c) +
                                 " bodies of the file: this one, number " + std::to_string(nth) +
                                 " in file order, becomes \"" + n + "\" (name the part in product.json to choose)");
  }
}

// "a, b, c" of at most `most` items, then "and N more".
std::string list_of(const std::vector<std::string>& v, std::size_t most = 20) {
  std::string s;
  for (std::size_t k = 0; k < v.size() && k < most; ++k) s += (k ? "; " : "") + v[k];
  if (v.size() > most) s += "; and " + std::to_string(v.size() - most) + " more";
  return s;
}

// Entities whose transfer OCCT marked as failed: "#812 (StepShape_ClosedShell): <its first fail>".
std::vector<std::string> transfer_fails(STEPCAFControl_Reader& reader) {
  std::vector<std::string> out;
  Handle(XSControl_WorkSession) ws = reader.ChangeReader().WS();
  if (ws.IsNull() || ws->TransferReader().IsNull()) return out;
  Handle(Interface_InterfaceModel) model = ws->Model();
  Handle(Transfer_TransientProcess) tp = ws->TransferReader()->TransientProcess();
  if (tp.IsNull()) return out;
  Interface_CheckIterator checks = tp->CheckList(false);
  for (checks.Start(); checks.More(); checks.Next()) {
    const Handle(Interface_Check)& c = checks.Value();
    if (!c->HasFailed()) continue;
    std::string what = "#" + std::to_string(checks.Number());
    if (!model.IsNull() && checks.Number() > 0 && checks.Number() <= model->NbEntities()) {
      Handle(TCollection_HAsciiString) label = model->StringLabel(model->Value(checks.Number()));
      if (!label.IsNull()) what = label->ToCString();
      what += " (" + std::string(model->TypeName(model->Value(checks.Number()), false)) + ")";
    }
    if (c->NbFails() > 0) what += ": " + std::string(c->CFail(1, false));
    out.push_back(what);
  }
  return out;
}

// The warning of a damaged file read as far as it goes: instances and products without a body, products the
// tree never reached (a cut file loses the products whose instances are gone), entities that failed.
std::string lost_parts_warning(const TreeWalker& w, const StepScan& scan, const std::string& first_bad,
                               const std::vector<std::string>& failed) {
  std::vector<std::string> lost;
  for (const auto& l : w.lost) lost.push_back(l.what + " (" + l.why + ")");
  for (const auto& p : scan.damaged_products)
    lost.push_back("product \"" + p + "\" (its shape refers to undefined instances: what is left of it is kept)");
  for (const auto& o : scan.orphans) lost.push_back("the part of shape " + describe(o) + ": not imported");
  for (const auto& p : scan.products) {
    std::string n = trimmed(p.name.empty() ? p.id : p.name);
    if (!n.empty() && !w.names_seen.count(n) && !w.names_seen.count(trimmed(p.id)))
      lost.push_back("product \"" + n + "\" (#" + std::to_string(p.entity) + ", not reached from the assembly tree)");
  }
  return "damaged STEP file read as far as it goes (settings.damaged_step \"warn\"): " +
         (first_bad.empty() ? std::string()
                            : std::to_string(scan.dangling_count) + " references to undefined instances, the first: " + first_bad + "; ") +
         (lost.empty() ? std::string("no part is known to be lost") : "parts lost or damaged: " + list_of(lost)) +
         "; products defined only in the missing part of a file leave no trace and cannot be named" +
         (failed.empty() ? std::string() : "; entities that failed to transfer: " + list_of(failed, 5)) +
         "; the parts kept may be incomplete (see their mesh warnings)";
}

// Definitions of identical B-rep: a file (FreeCAD, KiCad) often writes each copy of a part as its own
// shape rather than as one shape instanced twice. Two definitions whose BRep text (geometry, topology,
// inner locations; not their placement) is the same mesh to the same triangles, so a twin takes its
// original's triangulation instead of being meshed again (share_twin_meshes). Candidates are grouped by
// their counts of sub-shapes first, so that only those alike are written out and compared. Returns the
// number of twins.
std::size_t find_twins(TreeWalker& w) {
  w.twin_of.assign(w.defs.size(), -1);
  std::map<std::array<std::size_t, 4>, std::vector<int>> alike;
  for (std::size_t d = 0; d < w.defs.size(); ++d) {
    std::array<std::size_t, 4> n{0, 0, 0, 0};
    const TopAbs_ShapeEnum kinds[4] = {TopAbs_SOLID, TopAbs_FACE, TopAbs_EDGE, TopAbs_VERTEX};
    for (int k = 0; k < 4; ++k)
      for (TopExp_Explorer e(w.def_shapes[d], kinds[k]); e.More(); e.Next()) ++n[k];
    alike[n].push_back(static_cast<int>(d));
  }
  std::size_t twins = 0;
  for (const auto& [counts, group] : alike) {
    if (group.size() < 2) continue;
    std::vector<std::pair<std::string, int>> seen;   // BRep text -> its first definition
    for (int d : group) {
      std::ostringstream os;
      BRepTools::Write(w.def_shapes[d].Located(TopLoc_Location()), os, false, false, TopTools_FormatVersion_VERSION_1);
      std::string text = os.str();
      auto it = std::find_if(seen.begin(), seen.end(), [&](const auto& p) { return p.first == text; });
      if (it == seen.end()) seen.emplace_back(std::move(text), d);
      else w.twin_of[d] = it->second, ++twins;
    }
  }
  return twins;
}

// The triangulations of each twin's original, face by face (the same order: the same topology), shared
// with the twin. Triangulations live in a face's own frame, so the twin's placement needs nothing.
void share_twin_meshes(const TreeWalker& w) {
  BRep_Builder builder;
  for (std::size_t d = 0; d < w.defs.size(); ++d) {
    if (w.twin_of[d] < 0) continue;
    TopExp_Explorer from(w.def_shapes[w.twin_of[d]], TopAbs_FACE), to(w.def_shapes[d], TopAbs_FACE);
    for (; from.More() && to.More(); from.Next(), to.Next()) {
      TopLoc_Location floc;
      const Handle(Poly_Triangulation)& tri = BRep_Tool::Triangulation(TopoDS::Face(from.Current()), floc);
      if (!tri.IsNull()) builder.UpdateFace(TopoDS::Face(to.Current()), tri);
    }
  }
}

// Meshing: one task per distinct solid definition (not a twin), meshing its first instance as located in
// the file (the triangulation a sequential pass would make); the other instances share it. Largest
// first. Returns the number of definitions meshed; `threads` gets the threads used.
std::size_t mesh_definitions(const TreeWalker& w, double chord_tol, double angle, const StepReadOptions& opt,
                             const std::string& display, int& threads) {
  std::vector<int> order;
  for (std::size_t d = 0; d < w.defs.size(); ++d)
    if (w.twin_of[d] < 0) order.push_back(w.defs[d]);
  std::vector<std::size_t> faces(w.leaves.size(), 0);
  for (int d : order)
    for (std::size_t q = d; q < w.leaves.size() && w.leaves[q].def == w.leaves[d].def; ++q)
      for (TopExp_Explorer e(w.leaves[q].shape, TopAbs_FACE); e.More(); e.Next()) ++faces[d];
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return faces[a] > faces[b]; });
  threads = opt.threads > 0 ? opt.threads
                          : static_cast<int>(std::min(8u, std::max(1u, std::thread::hardware_concurrency())));
  threads = std::max(1, std::min<int>(threads, static_cast<int>(order.size())));
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex err_mu;
  std::string err;
  // The solids being meshed now, named in the progress line ("meshing "p6", "p13" 2/26").
  std::vector<std::string> busy;
  auto in_flight = [&](const std::string& who, bool start) {
    std::lock_guard<std::mutex> lk(err_mu);
    if (start) busy.push_back(who);
    else busy.erase(std::find(busy.begin(), busy.end(), who));
    if (!opt.progress || busy.empty()) return;
    std::string names;
    for (const auto& b : busy) names += (names.empty() ? "" : ", ") + b;
    opt.progress("meshing " + names, static_cast<long>(done.load()), static_cast<long>(order.size()));
  };
  auto worker = [&]() {
    for (;;) {
      std::size_t k = next++;
      if (k >= order.size()) return;
      {
        std::lock_guard<std::mutex> lk(err_mu);
        if (!err.empty()) return;
      }
      const int first = order[k];
      const Leaf& l = w.leaves[first];
      const std::string who = l.name.empty() ? "solid " + std::to_string(first + 1) : "\"" + l.name + "\"";
      in_flight(who, true);
      try {
        for (std::size_t q = first; q < w.leaves.size() && w.leaves[q].def == l.def; ++q)
          BRepMesh_IncrementalMesh mesher(w.leaves[q].shape, chord_tol, false, angle, false);
      } catch (const Standard_Failure& e) {
        std::lock_guard<std::mutex> lk(err_mu);
        if (err.empty()) err = display + ": OpenCASCADE failed meshing " + who + ": " + e.GetMessageString();
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lk(err_mu);
        if (err.empty()) err = display + ": meshing " + who + " failed: " + e.what();
      }
      ++done;
      in_flight(who, false);
    }
  };
  {
    std::vector<std::thread> pool;
    for (int q = 1; q < threads; ++q) pool.emplace_back(worker);
    worker();
    for (auto& th : pool) th.join();
  }
  if (!err.empty()) throw InputError(err);
  return order.size();
}

// The bodies of the leaves, their triangles copied out of OCCT. A face BRepMesh left without a
// triangulation failed (a retry with the same settings fails again): the body says so, and its mesh
// checks count the hole it leaves. Returns the number of such faces.
std::size_t bodies_of(const TreeWalker& w, const std::string& chord_text, FileBodies& fb) {
  std::size_t bare_total = 0;
  for (const auto& l : w.leaves) {
    std::size_t faces = 0, bare = 0;
    for (TopExp_Explorer e(l.shape, TopAbs_FACE); e.More(); e.Next(), ++faces) {
      TopLoc_Location floc;
      bare += BRep_Tool::Triangulation(TopoDS::Face(e.Current()), floc).IsNull();
    }
    Body b;
    b.name = l.name;
    b.selector = l.path;
    b.mesh = mesh_of(l.shape);
    b.material = l.style.material;
    b.color = l.style.color;
    b.color_from = l.style.color_from;
    if (bare > 0)
      b.warnings.push_back("OpenCASCADE could not mesh " + std::to_string(bare) + " of its " + std::to_string(faces) +
                           " faces at chord " + chord_text + " mm (invalid or degenerate B-rep faces): the mesh has holes there");
    bare_total += bare;
    fb.bodies.push_back(std::move(b));
  }
  return bare_total;
}

// A product whose shape holds nothing at all, in a file with no dangling reference, no orphaned shape and no
// entity that failed to transfer, is empty as written (a KiCad model's placeholder product): the file is not
// damaged; the product is left out of w.lost with a warning naming it.
void leave_out_written_empty(TreeWalker& w, const std::string& display, std::vector<std::string>& warnings) {
  auto empty = std::stable_partition(w.lost.begin(), w.lost.end(), [](const Lost& l) { return !l.written_empty; });
  for (auto e = empty; e != w.lost.end(); ++e)
    warnings.push_back(display + ": product " + e->what + " has no geometry in the file (its shape "
                       "representation holds no shape, only placements): not imported");
  w.lost.erase(empty, w.lost.end());
}

}  // namespace

FileBodies read_step_file(const std::string& path, const std::string& display, double chord_tol, double angle_deg) {
  StepReadOptions o;
  o.chord_tol = chord_tol;
  o.angle_deg = angle_deg;
  return read_step_file(path, display, o);
}

FileBodies read_step_file(const std::string& path, const std::string& display, const StepReadOptions& opt) {
  FileBodies fb;
  fb.units = "mm";
  double chord_tol = opt.chord_tol;
  const std::string damaged = display + ": damaged STEP file: ";
  const std::string allow = " (cut short or edited? \"settings\": {\"damaged_step\": \"warn\"} in product.json imports "
                            "what is left, with a warning naming the parts lost)";
  try {
    // OCCT prints its own progress and warnings on stdout; keep the stage's output clean.
    Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_Printer));
    Interface_Static::SetCVal("xstep.cascade.unit", "MM");
    Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
    Handle(TDocStd_Document) doc;
    app->NewDocument("MDTV-XCAF", doc);
    STEPCAFControl_Reader reader;
    reader.SetNameMode(true);
    reader.SetColorMode(opt.styles);   // colours and materials: StepStyles
    reader.SetMatMode(opt.styles);
    reader.SetLayerMode(false);
    // 1. References: every #N an instance uses must be defined (OCCT nulls the others silently). The
    // scan (plain C++, no OCCT) runs on a second thread while OCCT parses the file.
    PhaseClock clock;   // process CPU: the meshing threads count
    double scan_wall = 0, scan_cpu = 0;
    std::future<StepScan> scanning = std::async(std::launch::async, [&] {
      PhaseClock c(PhaseClock::kThread);
      StepScan r = scan_step_file(path, display);
      scan_wall = c.wall(), scan_cpu = c.cpu();
      return r;
    });
    const bool parsed = reader.ReadFile(path.c_str()) == IFSelect_RetDone;
    StepScan scan = scanning.get();
    fb.timings.push_back("parse " + clock.text() + ", the reference check beside it " + PhaseClock::text(scan_wall, scan_cpu) +
                         " (" + std::to_string(scan.instances) + " instances)");
    std::string first_bad;
    if (scan.dangling_count > 0) {
      first_bad = describe(scan.dangling[0]);
      std::string more = scan.dangling_count > 1
                             ? " (and " + std::to_string(scan.dangling_count - 1) + " more references to undefined instances)"
                             : "";
      if (!opt.keep_damaged) throw InputError(damaged + "instance " + first_bad + more + allow);
      if (!parsed)
        throw InputError(damaged + "instance " + first_bad + more + "; OpenCASCADE cannot parse what is left (a cut inside "
                         "an instance?), so settings.damaged_step \"warn\" cannot read it either");
    }
    // Geometry no product uses: a file cut between a part's shape and its product (no dangling reference).
    if (!scan.orphans.empty() && first_bad.empty() && !opt.keep_damaged)
      throw InputError(damaged + "shape " + describe(scan.orphans[0]) +
                       (scan.orphans.size() > 1 ? " (and " + std::to_string(scan.orphans.size() - 1) + " more)" : "") + allow);
    if (!parsed) throw InputError(display + ": not a readable STEP file (OpenCASCADE could not parse it)");
    TColStd_SequenceOfAsciiString lengths, angles, solid_angles;
    reader.ChangeReader().FileUnits(lengths, angles, solid_angles);
    if (lengths.Length() > 0) fb.file_units = unit_name(lengths.Value(1).ToCString());
    clock.restart();
    if (!reader.Transfer(doc)) throw InputError(display + ": STEP transfer failed (no shapes could be translated)");
    fb.timings.push_back("transfer " + clock.text());
    // 2. Entities that failed to transfer; the tree and what gave no body.
    const std::vector<std::string> failed = transfer_fails(reader);
    clock.restart();
    TreeWalker w;
    for (const auto& p : scan.products) {
      w.products.insert(trimmed(p.name));
      w.products.insert(trimmed(p.id));
    }
    for (const auto& o : scan.occurrences) {
      if (trimmed(o.name).empty()) w.unnamed_ids.insert(trimmed(o.id));
      else w.instance_names.insert(trimmed(o.name));
    }
    const StepStyles styles(doc);
    if (opt.styles) w.styles = &styles;
    Handle(XCAFDoc_ShapeTool) tool = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    TDF_LabelSequence roots;
    tool->GetFreeShapes(roots);
    for (Standard_Integer k = 1; k <= roots.Length(); ++k)
      w.walk(roots.Value(k), TopLoc_Location(), "", "", own_name(roots.Value(k)));
    fb.timings.push_back("assembly tree " + clock.text() + " (" + std::to_string(w.leaves.size()) + " solids of " +
                         std::to_string(w.defs.size()) + " definitions)");
    if (first_bad.empty() && failed.empty() && scan.orphans.empty()) leave_out_written_empty(w, display, fb.warnings);
    if (!opt.keep_damaged && !w.lost.empty())
      throw InputError(damaged + w.lost[0].what + ": " + w.lost[0].why +
                       (failed.empty() ? std::string() : " (first entity that failed to transfer: " + failed[0] + ")") + allow);
    if (opt.keep_damaged && (!first_bad.empty() || !w.lost.empty() || !scan.orphans.empty()))
      fb.warnings.push_back(lost_parts_warning(w, scan, first_bad, failed));
    if (w.leaves.empty()) return fb;
    if (chord_tol <= 0) {
      Bnd_Box box;
      for (const auto& l : w.leaves) BRepBndLib::Add(l.shape, box);
      double diag = box.IsVoid() ? 1.0 : std::sqrt(box.SquareExtent());
      chord_tol = 1.25e-4 * diag;
    }
    // 3. Meshing (mesh_definitions) of the distinct definitions (find_twins).
    clock.restart();
    const double angle = opt.angle_deg * M_PI / 180.0;
    int threads = 0;
    const std::size_t twins = find_twins(w);
    fb.timings.push_back("identical definitions " + clock.text() + " (" + std::to_string(twins) + " of " +
                         std::to_string(w.defs.size()) + " are copies of another: meshed once)");
    clock.restart();
    const std::size_t definitions = mesh_definitions(w, chord_tol, angle, opt, display, threads);
    share_twin_meshes(w);
    char chord_text[32];
    std::snprintf(chord_text, sizeof chord_text, "%.4g", chord_tol);
    fb.timings.push_back("mesh " + clock.text() + " (" + std::to_string(definitions) + " distinct definitions on " +
                         std::to_string(threads) + " threads, chord " + chord_text + " mm)");
    // 4. Triangles out (bodies_of).
    clock.restart();
    const std::size_t bare_total = bodies_of(w, chord_text, fb);
    name_warnings(fb.bodies, w.leaves);
    fb.timings.push_back("copy triangles " + clock.text() +
                         (bare_total ? " (" + std::to_string(bare_total) + " faces without a triangulation)" : ""));
    app->Close(doc);
  } catch (const Standard_Failure& e) {
    throw InputError(display + ": OpenCASCADE failed reading the STEP file: " + e.GetMessageString());
  }
  return fb;
}

}  // namespace asmplan
