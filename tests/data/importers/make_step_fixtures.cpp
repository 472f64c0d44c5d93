// One-off generator of the STEP naming fixtures in tests/data/importers/step-names/ (checked in): one
// product, a bracket of PLATE, BOLT (twice), NUT (twice) and PINS (one product of two solids), written by
// OpenCASCADE's STEPCAFControl_Writer twice: "bracket_ap214.step" with every instance named in lower case
// ("plate", "bolt", ...), and "bracket_ap203.step" in the AP203 schema with no instance names (the
// instances' NEXT_ASSEMBLY_USAGE_OCCURRENCE names are empty, as AP203 exporters write them). The
// importer must give both the same part names up to case. A third, "bracket_styles.step" (AP214, named),
// carries colours and materials (issue 23): PLATE steel and red (#cc0000) on its product, BOLT brass and
// the colour #1a66b3 on its solid, NUT only a colour (#33cc33) on its product, PINS neither. A fourth,
// "twins.step", holds three products PIN_A, PIN_B, PIN_C, each its own shape (not one shape instanced):
// A and B the same cylinder of radius 10 and height 30 (made twice) at x = 0 and x = 50, C one of height
// 31 at x = 100:
// the importer meshes A and B once (identical definitions). Build and run from the repository top:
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
#include <XCAFDoc_ColorTool.hxx>
#include <XCAFDoc_MaterialTool.hxx>
#include <Quantity_Color.hxx>
#include <TCollection_HAsciiString.hxx>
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

static Quantity_Color srgb(const char* hex) {
  Quantity_Color c;
  Quantity_Color::ColorFromHex(hex, c);
  return c;
}

static bool write(const std::string& path, bool named, const char* schema, bool styles = false) {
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
  if (styles) {
    Handle(XCAFDoc_ColorTool) ct = XCAFDoc_DocumentTool::ColorTool(doc->Main());
    Handle(XCAFDoc_MaterialTool) mt = XCAFDoc_DocumentTool::MaterialTool(doc->Main());
    auto text = [](const char* s) { return new TCollection_HAsciiString(s); };
    ct->SetColor(plate, srgb("#cc0000"), XCAFDoc_ColorSurf);
    mt->SetMaterial(plate, text("steel"), text(""), 7.85, text("density"), text("POSITIVE_RATIO_MEASURE"));
    ct->SetColor(st->GetShape(bolt), srgb("#1a66b3"), XCAFDoc_ColorSurf);
    mt->SetMaterial(bolt, text("brass"), text(""), 8.5, text("density"), text("POSITIVE_RATIO_MEASURE"));
    ct->SetColor(nut, srgb("#33cc33"), XCAFDoc_ColorSurf);
  }
  st->UpdateAssemblies();
  Interface_Static::SetCVal("write.step.schema", schema);
  STEPCAFControl_Writer w;
  w.SetNameMode(true);
  w.SetColorMode(styles);
  w.SetMaterialMode(styles);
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

static bool write_twins(const std::string& path) {
  Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
  Handle(TDocStd_Document) doc;
  app->NewDocument("MDTV-XCAF", doc);
  Handle(XCAFDoc_ShapeTool) st = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
  TDF_Label root = st->NewShape();
  TDataStd_Name::Set(root, "TWINS");
  const struct { const char* name; double h, x; } pins[] = {{"PIN_A", 30, 0}, {"PIN_B", 30, 50}, {"PIN_C", 31, 100}};
  for (const auto& b : pins) {
    TDF_Label l = st->AddShape(BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 10, b.h).Shape(), false);
    TDataStd_Name::Set(l, b.name);
    TDF_Label c = st->AddComponent(root, l, at(b.x, 0, 0));
    c.ForgetAttribute(TDataStd_Name::GetID());
  }
  st->UpdateAssemblies();
  Interface_Static::SetCVal("write.step.schema", "AP214IS");
  STEPCAFControl_Writer w;
  w.SetNameMode(true);
  if (!w.Transfer(doc, STEPControl_AsIs) || w.Write(path.c_str()) != IFSelect_RetDone) return false;
  std::printf("wrote %s\n", path.c_str());
  return true;
}

int main(int argc, char** argv) {
  if (argc != 2) return 64;
  std::string dir = argv[1];
  bool ok = write(dir + "/bracket_ap214.step", true, "AP214IS") && write(dir + "/bracket_ap203.step", false, "AP203") &&
            write(dir + "/bracket_styles.step", true, "AP214IS", true) && write_twins(dir + "/twins.step");
  return ok ? 0 : 1;
}
