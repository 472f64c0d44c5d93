// STEP colours and materials (issue 23): the colour (sRGB hex) and the material name of each leaf solid,
// from OpenCASCADE's XCAF document (XCAFDoc_ColorTool, XCAFDoc_MaterialTool, XCAFDoc_VisMaterialTool).
// Not in the paper: data for the DFA question "another material?" (pipeline/dfa.cpp). OCCT types only.
#pragma once
#include <Standard_Handle.hxx>
#include <TDF_Label.hxx>
#include <TopoDS_Shape.hxx>

#include <string>
#include <vector>

class TDocStd_Document;

namespace asmplan {

struct StepStyle {
  std::string material;   // the STEP file's material name (MATERIAL_DESIGNATION), "" when none
  std::string color;      // "#rrggbb" in sRGB, "" when none
  std::string color_from; // where the colour was found: "solid", "product", "instance" or "faces"
};

// The styles of one document; `doc` must outlive it. Empty (every answer "") when the file has neither
// colours nor materials, so that files without them pay nothing.
class StepStyles {
 public:
  explicit StepStyles(const Handle(TDocStd_Document)& doc);
  // The style of `solid` (unplaced, as in the definition's shape) of the definition `def`, placed by
  // the instances `chain` (outermost first). The most specific wins: the solid's own sub-shape label,
  // then the definition, then the instances from the innermost out; a colour found on none of them is
  // the one most of the solid's faces carry (color_from "faces").
  StepStyle of(const TDF_Label& def, const TopoDS_Shape& solid, const std::vector<TDF_Label>& chain) const;

 private:
  std::string color_of(const TDF_Label& l) const;
  std::string material_of(const TDF_Label& l) const;
  Handle(TDocStd_Document) doc_;
  bool colors_ = false, materials_ = false;
};

}  // namespace asmplan
