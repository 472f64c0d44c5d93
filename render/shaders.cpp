// The renderer's GLSL 3.3 programs (render/renderer.cpp; docs/render.md): the geometry pass writing
// {slot | octahedral normal, depth} per sample, and the composite pass drawing outlines and flat shading.
#include "render/shaders.h"

namespace asmplan::render::detail {

const char* const kGeomVS = R"(#version 330 core
layout(location = 0) in vec3 aPos;
uniform vec3 uOffset;
uniform vec3 uRotX;   // columns of the part's rotation (a pose along a path: x -> R x + offset)
uniform vec3 uRotY;
uniform vec3 uRotZ;
uniform vec3 uCenter;
uniform vec3 uRight;
uniform vec3 uUp;
uniform vec3 uEye;
uniform vec3 uScale;
out vec3 vView;
void main() {
  vec3 p = aPos.x * uRotX + aPos.y * uRotY + aPos.z * uRotZ + uOffset - uCenter;
  vView = vec3(dot(p, uRight), dot(p, uUp), dot(p, uEye));
  gl_Position = vec4(vView.x * uScale.x, vView.y * uScale.y, -vView.z * uScale.z, 1.0);
}
)";

const char* const kGeomFS = R"(#version 330 core
in vec3 vView;
uniform int uSlot;
layout(location = 0) out uvec2 oGeom;
void main() {
  vec3 n = cross(dFdx(vView), dFdy(vView));
  float len = length(n);
  n = len > 0.0 ? n / len : vec3(0.0, 0.0, 1.0);
  if (n.z < 0.0) n = -n;
  vec2 e = n.xy / (abs(n.x) + abs(n.y) + n.z);
  uvec2 q = uvec2(clamp(e * 127.5 + 127.5, 0.0, 255.0) + 0.5);
  oGeom = uvec2(uint(uSlot) | (q.x << 16) | (q.y << 24), floatBitsToUint(gl_FragCoord.z));
}
)";

const char* const kQuadVS = R"(#version 330 core
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";

const char* const kCompositeFS = R"(#version 330 core
uniform usampler2D uGeom;
uniform sampler2D uColors;
uniform float uCreaseCos;
uniform float uDepthTol;
uniform vec3 uOutline;
uniform vec3 uLight1;
uniform vec3 uLight2;
uniform uint uFirstGlyph;
out vec4 oColor;
struct Tap {
  uint s;
  vec3 n;
  float d;
};
ivec2 gMax;
ivec2 gBase;
Tap tap(int dx, int dy) {
  uvec2 g = texelFetch(uGeom, clamp(gBase + ivec2(dx, dy), ivec2(0), gMax), 0).xy;
  Tap t;
  t.s = g.x & 65535u;
  vec2 e = vec2(float((g.x >> 16) & 255u), float(g.x >> 24)) / 127.5 - 1.0;
  t.n = normalize(vec3(e, max(0.0, 1.0 - abs(e.x) - abs(e.y)) + 1e-6));
  t.d = uintBitsToFloat(g.y);
  return t;
}
// One sample c with its 4-neighbours l, r (along x) and b, u (along y).
vec3 shade(Tap c, Tap l, Tap r, Tap b, Tap u) {
  bool edge = l.s != c.s || r.s != c.s || b.s != c.s || u.s != c.s;
  if (!edge && c.s != 0u) {
    float m = min(min(dot(c.n, l.n), dot(c.n, r.n)), min(dot(c.n, b.n), dot(c.n, u.n)));
    edge = m < uCreaseCos || abs(l.d + r.d - 2.0 * c.d) > uDepthTol || abs(b.d + u.d - 2.0 * c.d) > uDepthTol;
  }
  vec3 base = texelFetch(uColors, ivec2(int(c.s & 255u), int(c.s >> 8)), 0).rgb;
  if (edge) return c.s >= uFirstGlyph ? base * 0.45 : uOutline;  // glyphs keep their hue when thin
  if (c.s == 0u) return base;
  return min(base * (0.36 + 0.52 * max(dot(c.n, uLight1), 0.0) + 0.22 * max(dot(c.n, uLight2), 0.0)), vec3(1.0));
}
void main() {
  gMax = textureSize(uGeom, 0) - 1;
  gBase = 2 * ivec2(gl_FragCoord.xy);
  // The 2x2 samples behind this pixel and their 8 outer neighbours.
  Tap s00 = tap(0, 0), s10 = tap(1, 0), s01 = tap(0, 1), s11 = tap(1, 1);
  Tap l0 = tap(-1, 0), l1 = tap(-1, 1), r0 = tap(2, 0), r1 = tap(2, 1);
  Tap b0 = tap(0, -1), b1 = tap(1, -1), u0 = tap(0, 2), u1 = tap(1, 2);
  vec3 acc = shade(s00, l0, s10, b0, s01) + shade(s10, s00, r0, b1, s11) + shade(s01, l1, s11, s00, u0) +
             shade(s11, s01, r1, s10, u1);
  oColor = vec4(acc * 0.25, 1.0);
}
)";

}  // namespace asmplan::render::detail
