#!/usr/bin/env python3
"""Writes the small PLY test files in testdata/ply-drc/ (python3 standard library only).

quad-base.ply (ASCII) and quad-smile.ply (binary little-endian) are the same two-triangle quad
with 8-bit colours; in the second one vertex 2 moved by (0, 0.25, 0) and its red went 255 -> 0.
bad-nan.ply has a NaN coordinate; bad-header.ply is not a PLY file.
"""
import os
import struct
import sys

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "testdata", "ply-drc")

VERTS = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0)]
COLORS = [(255, 0, 0), (0, 255, 0), (255, 255, 255), (0, 0, 51)]
FACES = [(0, 1, 2), (0, 2, 3)]


def header(fmt, n):
    return ("ply\nformat %s 1.0\ncomment morphpack make-ply-testdata.py\nelement vertex %d\n"
            "property float x\nproperty float y\nproperty float z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\n"
            "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % (fmt, n, len(FACES)))


def ascii_ply(verts, colors):
    s = header("ascii", len(verts))
    for v, c in zip(verts, colors):
        s += "%s %s %s %d %d %d\n" % (v + c)
    for f in FACES:
        s += "3 %d %d %d\n" % f
    return s.encode()


def binary_ply(verts, colors):
    b = header("binary_little_endian", len(verts)).encode()
    for v, c in zip(verts, colors):
        b += struct.pack("<fffBBB", *(v + c))
    for f in FACES:
        b += struct.pack("<Biii", 3, *f)
    return b


def main():
    os.makedirs(OUT, exist_ok=True)
    smile = list(VERTS)
    smile[2] = (1.0, 1.25, 0.0)
    smile_colors = list(COLORS)
    smile_colors[2] = (0, 255, 255)
    files = {
        "quad-base.ply": ascii_ply(VERTS, COLORS),
        "quad-smile.ply": binary_ply(smile, smile_colors),
        "bad-nan.ply": ascii_ply([VERTS[0], (1.0, float("nan"), 0.0)] + VERTS[2:], COLORS),
        "bad-header.ply": b"ply\nformat ascii 1.0\nelement vertex lots\nend_header\n",
    }
    for name, data in files.items():
        with open(os.path.join(OUT, name), "wb") as f:
            f.write(data)
    with open(os.path.join(OUT, "bad-garbage.drc"), "wb") as f:
        f.write(b"DRACO\x02\x02\x01\x00\x00" + b"\xff" * 40)


if __name__ == "__main__":
    main()
