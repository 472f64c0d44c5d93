// Data preparation for real products (tests/data/occt-*): reads a BREP, IGES or STEP file
// with OpenCASCADE, lists its solids (volume, bounding box) and, with an output path, writes an AP214 STEP
// assembly with one named component per solid, in place (no moves); IGES faces are sewn into solids.
//   asmplan-occ2step IN [OUT.step] [--prefix NAME]      (SEWTOL=mm sets the sewing tolerance)
#include <BRepBndLib.hxx>
#include <BRepGProp.hxx>
#include <BRepTools.hxx>
#include <BRep_Builder.hxx>
#include <Bnd_Box.hxx>
#include <GProp_GProps.hxx>
#include <IGESControl_Reader.hxx>
#include <STEPCAFControl_Writer.hxx>
#include <STEPControl_Reader.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <BRepBuilderAPI_Sewing.hxx>
#include <BRepBuilderAPI_MakeSolid.hxx>
#include <ShapeFix_Solid.hxx>
#include <TopoDS_Compound.hxx>
#include <cstdio>
#include <cstdlib>
#include <string>
int main(int argc, char** argv) {
  if (argc < 2) return 2;
  std::string in = argv[1], out = argc > 2 ? argv[2] : "", prefix = "solid";
  for (int i = 3; i + 1 < argc; ++i) if (std::string(argv[i]) == "--prefix") prefix = argv[i + 1];
  TopoDS_Shape shape;
  std::string ext = in.substr(in.rfind('.') + 1);
  if (ext == "brep") { BRep_Builder b; if (!BRepTools::Read(shape, in.c_str(), b)) return 3; }
  else if (ext == "iges" || ext == "igs") { IGESControl_Reader r; r.ReadFile(in.c_str()); r.TransferRoots(); shape = r.OneShape(); }
  else { STEPControl_Reader r; r.ReadFile(in.c_str()); r.TransferRoots(); shape = r.OneShape(); }
  bool has_solid = TopExp_Explorer(shape, TopAbs_SOLID).More();
  if (!has_solid) {   // faces only (IGES surfaces): sew them, one solid per closed shell
    double stol = getenv("SEWTOL") ? atof(getenv("SEWTOL")) : 1e-4; BRepBuilderAPI_Sewing sew(stol);
    sew.Add(shape); sew.Perform();
    TopoDS_Compound c; BRep_Builder b; b.MakeCompound(c);
    int closed = 0, open = 0;
    for (TopExp_Explorer e(sew.SewedShape(), TopAbs_SHELL); e.More(); e.Next()) {
      TopoDS_Shell sh = TopoDS::Shell(e.Current());
      if (!sh.Closed()) { ++open; continue; }
      ++closed;
      ShapeFix_Solid fix; TopoDS_Solid so = fix.SolidFromShell(sh);
      b.Add(c, so);
    }
    std::printf("sewed: %d closed shells -> solids, %d open shells dropped\n", closed, open);
    shape = c;
  }
  int n = 0;
  Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
  Handle(TDocStd_Document) doc;
  app->NewDocument("MDTV-XCAF", doc);
  Handle(XCAFDoc_ShapeTool) st = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
  TDF_Label asmL = st->NewShape();
  TDataStd_Name::Set(asmL, prefix.c_str());
  for (TopExp_Explorer e(shape, TopAbs_SOLID); e.More(); e.Next()) {
    ++n;
    GProp_GProps g; BRepGProp::VolumeProperties(e.Current(), g);
    Bnd_Box bb; BRepBndLib::Add(e.Current(), bb);
    double x0, y0, z0, x1, y1, z1; bb.Get(x0, y0, z0, x1, y1, z1);
    std::printf("%3d vol %12.3f  box [%.2f %.2f %.2f]..[%.2f %.2f %.2f]\n", n, g.Mass(), x0, y0, z0, x1, y1, z1);
    char name[64]; std::snprintf(name, sizeof name, "%s_%02d", prefix.c_str(), n);
    TDF_Label partL = st->AddShape(e.Current(), false);
    TDataStd_Name::Set(partL, name);
    TDF_Label comp = st->AddComponent(asmL, partL, TopLoc_Location());
    TDataStd_Name::Set(comp, name);
  }
  int shells = 0; for (TopExp_Explorer e(shape, TopAbs_SHELL, TopAbs_SOLID); e.More(); e.Next()) ++shells;
  std::printf("%d solids, %d free shells\n", n, shells);
  if (!out.empty()) {
    st->UpdateAssemblies();
    STEPCAFControl_Writer w; w.SetNameMode(true);
    if (!w.Transfer(doc, STEPControl_AsIs) || w.Write(out.c_str()) != IFSelect_RetDone) return 4;
    std::printf("wrote %s\n", out.c_str());
  }
  return 0;
}
