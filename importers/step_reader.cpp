// STEP reader through OpenCASCADE XCAF: walks the assembly tree of the document (free shapes,
// components, referred shapes) composing instance locations, and tessellates every leaf solid with
// BRepMesh_IncrementalMesh. OCCT converts lengths to millimetres (xstep.cascade.unit = MM).
// This is the only translation unit that includes OpenCASCADE headers.
#include "importers/readers.h"
#include "core/error.h"

#include <BRepBndLib.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <IFSelect_ReturnStatus.hxx>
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
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopExp_Explorer.hxx>
#include <TopLoc_Location.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>

namespace asmplan {
namespace {

std::string label_name(const TDF_Label& l) {
  Handle(TDataStd_Name) n;
  if (!l.FindAttribute(TDataStd_Name::GetID(), n)) return "";
  TCollection_AsciiString s(n->Get());
  return s.ToCString();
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
  TopoDS_Shape shape;  // located in the product frame
};

struct TreeWalker {
  Handle(XCAFDoc_ShapeTool) tool;
  std::vector<Leaf> leaves;

  // `label` is a shape definition; `loc` places it; `name` is the instance name seen by the user.
  void walk(const TDF_Label& label, const TopLoc_Location& loc, const std::string& name, const std::string& path) {
    if (XCAFDoc_ShapeTool::IsAssembly(label)) {
      TDF_LabelSequence comps;
      XCAFDoc_ShapeTool::GetComponents(label, comps, false);
      for (Standard_Integer k = 1; k <= comps.Length(); ++k) {
        const TDF_Label& c = comps.Value(k);
        TDF_Label ref;
        if (!XCAFDoc_ShapeTool::GetReferredShape(c, ref)) continue;
        std::string cn = label_name(c);
        if (cn.empty()) cn = label_name(ref);
        walk(ref, loc * XCAFDoc_ShapeTool::GetLocation(c), cn, path.empty() ? cn : path + "/" + cn);
      }
      return;
    }
    TopoDS_Shape s = XCAFDoc_ShapeTool::GetShape(label);
    if (s.IsNull()) return;
    s = s.Moved(loc);
    std::vector<TopoDS_Shape> solids;
    for (TopExp_Explorer e(s, TopAbs_SOLID); e.More(); e.Next()) solids.push_back(e.Current());
    if (solids.empty()) {
      // A shell or face set without a solid: keep it as one body so the mesh checks can report it.
      bool has_face = TopExp_Explorer(s, TopAbs_FACE).More();
      if (has_face) solids.push_back(s);
    }
    for (std::size_t k = 0; k < solids.size(); ++k) {
      Leaf l;
      l.name = solids.size() == 1 ? name : name + "_" + std::to_string(k + 1);
      l.path = solids.size() == 1 ? path : path + "#" + std::to_string(k + 1);
      l.shape = solids[k];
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

}  // namespace

FileBodies read_step_file(const std::string& path, const std::string& display, double chord_tol,
                          double angle_deg) {
  FileBodies fb;
  fb.units = "mm";
  try {
    // OCCT prints its own progress and warnings on stdout; keep the stage's output clean.
    Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_Printer));
    Interface_Static::SetCVal("xstep.cascade.unit", "MM");
    Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
    Handle(TDocStd_Document) doc;
    app->NewDocument("MDTV-XCAF", doc);
    STEPCAFControl_Reader reader;
    reader.SetNameMode(true);
    reader.SetColorMode(false);
    reader.SetLayerMode(false);
    if (reader.ReadFile(path.c_str()) != IFSelect_RetDone)
      throw InputError(display + ": not a readable STEP file (OpenCASCADE could not parse it)");
    TColStd_SequenceOfAsciiString lengths, angles, solid_angles;
    reader.ChangeReader().FileUnits(lengths, angles, solid_angles);
    if (lengths.Length() > 0) fb.file_units = unit_name(lengths.Value(1).ToCString());
    if (!reader.Transfer(doc)) throw InputError(display + ": STEP transfer failed (no shapes could be translated)");
    TreeWalker w;
    w.tool = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    TDF_LabelSequence roots;
    w.tool->GetFreeShapes(roots);
    for (Standard_Integer k = 1; k <= roots.Length(); ++k) {
      std::string n = label_name(roots.Value(k));
      w.walk(roots.Value(k), TopLoc_Location(), n, n);
    }
    if (chord_tol <= 0) {
      Bnd_Box box;
      for (const auto& l : w.leaves) BRepBndLib::Add(l.shape, box);
      double diag = box.IsVoid() ? 1.0 : std::sqrt(box.SquareExtent());
      chord_tol = 1.25e-4 * diag;
    }
    double angle = angle_deg * M_PI / 180.0;
    for (auto& l : w.leaves) {
      BRepMesh_IncrementalMesh mesher(l.shape, chord_tol, false, angle, false);
      Body b;
      b.name = l.name;
      b.selector = l.path;
      b.mesh = mesh_of(l.shape);
      fb.bodies.push_back(std::move(b));
    }
    app->Close(doc);
  } catch (const Standard_Failure& e) {
    throw InputError(display + ": OpenCASCADE failed reading the STEP file: " + e.GetMessageString());
  }
  return fb;
}

}  // namespace asmplan
