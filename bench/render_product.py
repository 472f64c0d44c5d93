#!/usr/bin/env python3
"""Writes a synthetic work directory for the render benchmark: a tower of PARTS tessellated discs
(about TRIANGLES triangles in all) stacked along +Z, with a linear plan that lowers each disc onto the
ones below it (insertion along -Z), so every step picture draws the whole tower.

Usage: render_product.py OUT [--triangles 1000000] [--parts 40]
Writes OUT/assembly.json, OUT/meshes.bin (asmplan mesh store, see core/io.h) and OUT/plan.json."""
import argparse, json, math, os, struct
from array import array

ap = argparse.ArgumentParser()
ap.add_argument("out")
ap.add_argument("--triangles", type=int, default=1_000_000)
ap.add_argument("--parts", type=int, default=40)
a = ap.parse_args()
os.makedirs(a.out, exist_ok=True)

per_part = a.triangles // a.parts
# A closed cylinder with S segments and R rings has 2*S*R side triangles and 2*(S-2) cap triangles.
S = 512
R = max(1, math.ceil((per_part - 2 * (S - 2)) / (2 * S)))

def disc(z0, h, radius, wobble):
    verts = array("d")
    tris = array("I")
    for r in range(R + 1):
        z = z0 + h * r / R
        for s in range(S):
            t = 2 * math.pi * s / S
            rad = radius * (1 + wobble * math.cos(12 * t))  # a gear-like rim
            verts.extend((rad * math.cos(t), rad * math.sin(t), z))
    for r in range(R):
        for s in range(S):
            a0 = r * S + s; a1 = r * S + (s + 1) % S
            b0 = a0 + S; b1 = a1 + S
            tris.extend((a0, a1, b1, a0, b1, b0))
    top = R * S
    for s in range(1, S - 1):  # fans: bottom faces -Z, top faces +Z
        tris.extend((0, s + 1, s))
        tris.extend((top, top + s, top + s + 1))
    return verts, tris

parts, meshes = [], []
z = 0.0
for k in range(a.parts):
    h = 4.0 + (k % 3)
    radius = 40.0 - 0.5 * k
    v, t = disc(z, h, radius, 0.03 if k % 2 else 0.0)
    xs, ys, zs = v[0::3], v[1::3], v[2::3]
    parts.append({"id": k, "name": "disc%02d" % k, "source": "generated", "kind": "part",
                  "triangles": len(t) // 3, "vertices": len(v) // 3,
                  "box": {"min": [min(xs), min(ys), min(zs)], "max": [max(xs), max(ys), max(zs)]},
                  "volume": 0, "warnings": []})
    meshes.append((v, t))
    z += h

with open(os.path.join(a.out, "meshes.bin"), "wb") as f:
    f.write(b"ASMPLANM" + struct.pack("<II", 1, len(meshes)))
    for v, t in meshes:
        f.write(struct.pack("<II", len(v) // 3, len(t) // 3))
        v.tofile(f)
        t.tofile(f)

box = {"min": [-41.2, -41.2, 0.0], "max": [41.2, 41.2, z]}
assembly = {"format": "asmplan-assembly", "version": 1, "name": "render-bench-tower", "units": "mm",
            "up": [0, 0, 1], "tolerance": 0.01, "box": box, "parts": parts}
with open(os.path.join(a.out, "assembly.json"), "w") as f:
    json.dump(assembly, f)

names = [p["name"] for p in parts]
steps = []
for k in range(1, len(names)):
    steps.append({"index": k, "moving": [names[k]], "base": names[:k], "insert_direction": [0, 0, -1],
                  "motion": "translation", "tools": []})
# The flat tree of plan.json version 2 (docs/plan-json.md), in preorder: the chain of steps n-1 .. 1 down
# the base side (ids 0 .. n-2), the first part's leaf (id n-1), then the moving leaves of steps 1 .. n-1.
n = len(names)
nodes = []
for d in range(n - 1):   # node d is step n-1-d
    k = n - 1 - d
    nodes.append({"id": d, "step": k, "size": k + 1, "children": [d + 1, 2 * n - 2 - d]})
nodes.append({"id": n - 1, "parts": [names[0]]})
for k in range(1, n):
    nodes.append({"id": n - 1 + k, "parts": [names[k]]})
tree = {"root": 0, "nodes": nodes} if n > 1 else {"root": 0, "nodes": [{"id": 0, "parts": [names[0]]}]}
plan = {"format": "asmplan-plan", "version": 2, "status": "complete", "strategy": "linear",
        "steps": steps, "tree": tree, "locked": [], "fasteners": [], "warnings": [], "limits": []}
with open(os.path.join(a.out, "plan.json"), "w") as f:
    json.dump(plan, f)
print("render_product: %d parts, %d triangles -> %s" % (len(parts), sum(p["triangles"] for p in parts), a.out))
