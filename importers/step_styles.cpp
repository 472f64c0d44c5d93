// STEP colours and materials of the leaf solids (see step_styles.h), read from the XCAF document that
// STEPCAFControl_Reader filled with ColorMode and MatMode on. Not in the paper: DFA input (issue 23).
#include "importers/step_styles.h"

#include <Quantity_Color.hxx>
#include <TCollection_HAsciiString.hxx>
#include <TDF_LabelSequence.hxx>
#include <TDataStd_TreeNode.hxx>
#include <TDocStd_Document.hxx>
#include <TopExp_Explorer.hxx>
#include <XCAFDoc.hxx>
#include <XCAFDoc_ColorTool.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_MaterialTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <XCAFDoc_VisMaterial.hxx>
#include <XCAFDoc_VisMaterialTool.hxx>

#include <map>

namespace asmplan {

namespace {

std::string trimmed(const std::string& s) {
  std::size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::string hex_of(const Quantity_Color& c) {
  std::string h = Quantity_Color::ColorToHex(c, true).ToCString();   // sRGB, "#RRGGBB"
  for (auto& ch : h) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return h;
}

}  // namespace

StepStyles::StepStyles(const Handle(TDocStd_Document)& doc) : doc_(doc) {
  TDF_LabelSequence seq;
  XCAFDoc_DocumentTool::ColorTool(doc->Main())->GetColors(seq);
  colors_ = seq.Length() > 0;
  seq.Clear();
  XCAFDoc_DocumentTool::VisMaterialTool(doc->Main())->GetMaterials(seq);
  colors_ = colors_ || seq.Length() > 0;
  seq.Clear();
  XCAFDoc_DocumentTool::MaterialTool(doc->Main())->GetMaterialLabels(seq);
  materials_ = seq.Length() > 0;
}

// The surface colour of a label (else its generic colour, else its visual material's base colour).
std::string StepStyles::color_of(const TDF_Label& l) const {
  if (!colors_ || l.IsNull()) return "";
  Handle(XCAFDoc_ColorTool) tool = XCAFDoc_DocumentTool::ColorTool(doc_->Main());
  Quantity_Color c;
  if (tool->GetColor(l, XCAFDoc_ColorSurf, c) || tool->GetColor(l, XCAFDoc_ColorGen, c)) return hex_of(c);
  Handle(XCAFDoc_VisMaterial) vm = XCAFDoc_DocumentTool::VisMaterialTool(doc_->Main())->GetShapeMaterial(l);
  if (!vm.IsNull() && !vm->IsEmpty()) return hex_of(vm->BaseColor().GetRGB());
  return "";
}

// The name of the material (XCAFDoc_Material) a label refers to, "" when none.
std::string StepStyles::material_of(const TDF_Label& l) const {
  if (!materials_ || l.IsNull()) return "";
  Handle(TDataStd_TreeNode) node;
  if (!l.FindAttribute(XCAFDoc::MaterialRefGUID(), node) || !node->HasFather()) return "";
  Handle(TCollection_HAsciiString) name, description, dens_name, dens_type;
  Standard_Real density = 0;
  if (!XCAFDoc_DocumentTool::MaterialTool(doc_->Main())
           ->GetMaterial(node->Father()->Label(), name, description, density, dens_name, dens_type))
    return "";
  return name.IsNull() ? "" : trimmed(name->ToCString());
}

StepStyle StepStyles::of(const TDF_Label& def, const TopoDS_Shape& solid, const std::vector<TDF_Label>& chain) const {
  StepStyle st;
  if (!colors_ && !materials_) return st;
  Handle(XCAFDoc_ShapeTool) shapes = XCAFDoc_DocumentTool::ShapeTool(doc_->Main());
  TDF_Label sub;
  if (!shapes->FindSubShape(def, solid, sub)) sub = TDF_Label();
  std::vector<std::pair<TDF_Label, const char*>> order = {{sub, "solid"}, {def, "product"}};
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) order.push_back({*it, "instance"});
  for (const auto& [l, from] : order) {
    if (st.material.empty()) st.material = material_of(l);
    if (st.color.empty() && !(st.color = color_of(l)).empty()) st.color_from = from;
  }
  if (st.color.empty() && colors_) {   // the colour most of its faces carry
    std::map<std::string, int> count;
    for (TopExp_Explorer e(solid, TopAbs_FACE); e.More(); e.Next()) {
      TDF_Label fl;
      if (!shapes->FindSubShape(def, e.Current(), fl)) continue;
      std::string c = color_of(fl);
      if (!c.empty()) ++count[c];
    }
    int best = 0;
    for (const auto& [c, n] : count)
      if (n > best) best = n, st.color = c, st.color_from = "faces";
  }
  return st;
}

}  // namespace asmplan
