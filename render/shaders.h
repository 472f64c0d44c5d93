// The renderer's GLSL programs (render/shaders.cpp), internal to render/: the geometry pass (kGeomVS,
// kGeomFS) and the full-screen composite pass (kQuadVS, kCompositeFS) of render/renderer.cpp.
#pragma once

namespace asmplan::render::detail {

extern const char* const kGeomVS;       // orthographic projection of a posed part
extern const char* const kGeomFS;       // slot, octahedral face normal and depth per sample (RG32UI)
extern const char* const kQuadVS;       // one triangle covering the viewport
extern const char* const kCompositeFS;  // outlines and two-light shading, 2x2 samples per pixel

}  // namespace asmplan::render::detail
