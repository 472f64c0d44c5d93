// One-off generator of the STEP naming fixtures in tests/data/importers/step-names/ (checked in): one
// product, a bracket of PLATE, BOLT (twice), NUT (twice) and PINS (one product of two solids), written by
// OpenCASCADE's STEPCAFControl_Writer twice: "bracket_ap214.step" with every instance named in lower case
// ("plate", "bolt", ...), and "bracket_ap203.step" in the AP203 schema with no instance names (the
// instances' NEXT_ASSEMBLY_USAGE_OCCURRENCE names are empty, as AP203 exporters write them). The
// importer must give both the same part names up to case. Build and run from the repository top:
//   g++ -O1 -std=c++17 -I/usr/include/opencascade tests/data/importers/make_step_fixtures.cpp \
//     -lTKXDESTEP -lTKSTEP -lTKXCAF -lTKLCAF -lTKCAF -lTKPrim -lTKBRep -lTKTopAlgo -lTKernel -lTKMath \
//     -lTKG3d -lTKGeomBase -lTKXSBase -lTKCDF -lTKV3d -lTKService -o /tmp/make_step_fixtures
//   /tmp/make_step_fixtures tests/data/importers/step-names
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRep_Builder.hxx>
#include <Interface_Static.hxx>
#include <STEPCAFControl_Writer.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopoDS_Compound.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <gp_Ax2.hxx>
#include <gp_Trsf.hxx>

#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

static TopLoc_Location at(double x, double y, double z) {
  gp_Trsf t;
  t.SetTranslation(gp_Vec(x, y, z));
  return TopLoc_Location(t);
}

static bool write(const std::string& path, bool named, const char* schema) {
  Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
  Handle(TDocStd_Document) doc;
  app->NewDocument("MDTV-XCAF", doc);
  Handle(XCAFDoc_ShapeTool) st = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
  TDF_Label root = st->NewShape();
  TDataStd_Name::Set(root, "BRACKET");
  auto product = [&](const TopoDS_Shape& s, const char* name) {
    TDF_Label l = st->AddShape(s, false);
    TDataStd_Name::Set(l, name);
    return l;
  };
  TDF_Label plate = product(BRepPrimAPI_MakeBox(gp_Pnt(0, 0, 0), 60, 30, 5).Shape(), "PLATE");
  TDF_Label bolt = product(BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, -10), gp_Dir(0, 0, 1)), 3, 25).Shape(), "BOLT");
  TDF_Label nut = product(BRepPrimAPI_MakeBox(gp_Pnt(-5, -5, 0), 10, 10, 4).Shape(), "NUT");
  TopoDS_Compound pins;
  BRep_Builder b;
  b.MakeCompound(pins);
  b.Add(pins, BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(30, 5, 5), gp_Dir(0, 0, 1)), 1, 8).Shape());
  b.Add(pins, BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(30, 25, 5), gp_Dir(0, 0, 1)), 1, 8).Shape());
  TDF_Label pin2 = product(pins, "PINS");
  struct Use { TDF_Label l; TopLoc_Location loc; const char* name; };
  const Use uses[] = {{plate, TopLoc_Location(), "plate"},  {bolt, at(10, 15, 0), "bolt"}, {bolt, at(50, 15, 0), "bolt"},
                      {nut, at(10, 15, 5), "nut"},          {nut, at(50, 15, 5), "nut"},   {pin2, TopLoc_Location(), "pins"}};
  for (const auto& u : uses) {
    TDF_Label c = st->AddComponent(root, u.l, u.loc);
    if (named) TDataStd_Name::Set(c, u.name);
    else c.ForgetAttribute(TDataStd_Name::GetID());
  }
  st->UpdateAssemblies();
  Interface_Static::SetCVal("write.step.schema", schema);
  STEPCAFControl_Writer w;
  w.SetNameMode(true);
  if (!w.Transfer(doc, STEPControl_AsIs) || w.Write(path.c_str()) != IFSelect_RetDone) return false;
  if (!named) {
    // Whatever the writer put in the NAUOs' name fields for unnamed components ("=>[0:1:1:3]" or an
    // empty string), make them empty, as AP203 exporters write them: ('id','','',#a,#b,$).
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string s = std::regex_replace(ss.str(), std::regex("NEXT_ASSEMBLY_USAGE_OCCURRENCE\\('([^']*)','[^']*'"),
                                       "NEXT_ASSEMBLY_USAGE_OCCURRENCE('$1',''");
    std::ofstream(path) << s;
  }
  std::printf("wrote %s\n", path.c_str());
  return true;
}

int main(int argc, char** argv) {
  if (argc != 2) return 64;
  std::string dir = argv[1];
  bool ok = write(dir + "/bracket_ap214.step", true, "AP214IS") && write(dir + "/bracket_ap203.step", false, "AP203");
  return ok ? 0 : 1;
}
