#!/usr/bin/env python3
"""Writes the pen as binary STL files plus a product.json from an asmplan-import work directory.

Usage (from the repository top, after building):
  build/bin/asmplan-import tests/data/aplan-pen -o /tmp/pen-out
  python3 tests/data/importers/pen-stl/export_pen_stl.py /tmp/pen-out tests/data/importers/pen-stl
"""
import json, struct, sys

out_dir, dst = sys.argv[1], sys.argv[2]
a = json.load(open(out_dir + "/assembly.json"))
d = open(out_dir + "/meshes.bin", "rb").read()
assert d[:8] == b"ASMPLANM"
count = struct.unpack_from("<I", d, 12)[0]
pos = 16
parts = []
for k in range(count):
    nv, nt = struct.unpack_from("<II", d, pos); pos += 8
    V = struct.unpack_from("<%dd" % (3 * nv), d, pos); pos += 24 * nv
    T = struct.unpack_from("<%dI" % (3 * nt), d, pos); pos += 12 * nt
    name = a["parts"][k]["name"]
    with open("%s/%s.stl" % (dst, name), "wb") as f:
        f.write(("pen part %s exported from the STEP file by asmplan-import" % name).encode().ljust(80, b"\0"))
        f.write(struct.pack("<I", nt))
        for t in range(nt):
            p = [V[3 * T[3 * t + i]: 3 * T[3 * t + i] + 3] for i in range(3)]
            f.write(struct.pack("<3f", 0, 0, 0))
            for q in p:
                f.write(struct.pack("<3f", *q))
            f.write(b"\0\0")
    parts.append({"name": name, "file": name + ".stl"})
json.dump({"name": "ballpoint pen (STL export)", "units": "mm", "parts": parts},
          open(dst + "/product.json", "w"), indent=2)
