// The reference of bench/import-run's STEP row: OpenCASCADE alone reads a STEP file (STEPControl_Reader,
// TransferRoots) and meshes every solid with BRepMesh_IncrementalMesh on one thread, at the chord and
// angle asmplan-import uses, and prints one JSON line with the times of both phases and the triangles.
//   asmplan-occ-readmesh FILE.step --chord MM [--angle DEG]     (angle default 20: the importer's 4 x 5)
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRep_Tool.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Poly_Triangulation.hxx>
#include <STEPControl_Reader.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: asmplan-occ-readmesh FILE.step --chord MM [--angle DEG]\n");
    return 64;
  }
  std::string path = argv[1];
  double chord = 0.05, angle_deg = 20;
  for (int i = 2; i + 1 < argc; i += 2) {
    std::string a = argv[i];
    if (a == "--chord") chord = std::atof(argv[i + 1]);
    else if (a == "--angle") angle_deg = std::atof(argv[i + 1]);
    else { std::fprintf(stderr, "asmplan-occ-readmesh: unknown option %s\n", a.c_str()); return 64; }
  }
  using Clock = std::chrono::steady_clock;
  auto secs = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  Message::DefaultMessenger()->RemovePrinters(STANDARD_TYPE(Message_Printer));
  Interface_Static::SetCVal("xstep.cascade.unit", "MM");
  auto t0 = Clock::now();
  STEPControl_Reader reader;
  if (reader.ReadFile(path.c_str()) != IFSelect_RetDone) { std::fprintf(stderr, "%s: cannot read\n", path.c_str()); return 2; }
  auto t1 = Clock::now();
  reader.TransferRoots();
  TopoDS_Shape shape = reader.OneShape();
  auto t2 = Clock::now();
  std::vector<TopoDS_Shape> solids;
  for (TopExp_Explorer e(shape, TopAbs_SOLID); e.More(); e.Next()) solids.push_back(e.Current());
  for (const auto& s : solids) BRepMesh_IncrementalMesh(s, chord, false, angle_deg * M_PI / 180.0, false);
  auto t3 = Clock::now();
  std::size_t tris = 0;
  for (const auto& s : solids)
    for (TopExp_Explorer e(s, TopAbs_FACE); e.More(); e.Next()) {
      TopLoc_Location l;
      const Handle(Poly_Triangulation)& t = BRep_Tool::Triangulation(TopoDS::Face(e.Current()), l);
      if (!t.IsNull()) tris += t->NbTriangles();
    }
  std::printf("{\"file\": \"%s\", \"chord_mm\": %g, \"angle_deg\": %g, \"solids\": %zu, \"triangles\": %zu, "
              "\"parse_s\": %.3f, \"transfer_s\": %.3f, \"mesh_s\": %.3f, \"total_s\": %.3f}\n",
              path.c_str(), chord, angle_deg, solids.size(), tris, secs(t0, t1), secs(t1, t2), secs(t2, t3), secs(t0, t3));
  return 0;
}
