#!/usr/bin/env python3
"""Generates morphpack's small test data (python3 standard library only, deterministic).

  testdata/face/base.obj          a mirror-symmetric ellipsoid "head": 770 vertices, 736 quads and
                                  64 triangles, with texture coordinates (f v/vt)
  testdata/face/<expr>.obj        expression targets of the same topology: smile_L, smile_R,
                                  jawOpen, blink_L, blink_R, browUp. Each is a smooth, localized
                                  deformation; a few vertices elsewhere carry noise below 1e-5
                                  (so thresholding matters) and every other vertex is unchanged.
  testdata/face/README.md         what the files hold, and per target the number of vertices whose
                                  float32 position differs from the base (computed here from the
                                  written text, independently of the C++ OBJ reader)
  testdata/flag/base.obj          a flat flag: a 16 x 10 grid of quads, pinned at x = 0
  testdata/flag/frame_<n>.obj     frames 1..8 of a wave travelling along it (period 10 frames), the
                                  shape of vertex-animation rigs (three.js's Horse, Flamingo)
  testdata/flag/README.md         what the files hold
  testdata/obj/*.obj              small hand-written OBJ files for the golden tests: syntax traps
                                  (CRLF, tabs, continuation lines, negative indices, n-gons,
                                  normals) and bad inputs (wrong topology or vertex count, NaN,
                                  bad numbers, indices out of range)

Usage: scripts/make-testdata.py [--check]
  --check  write nothing; exit 1 when a committed file differs from what this script makes.
"""

import math
import os
import struct
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# The head: an ellipsoid with semi-axes A (x, left-right), B (y, up), C (z, front), in cm.
A, B, C = 8.0, 11.0, 9.5
RINGS = 24      # latitude rings between the poles
SEGMENTS = 32   # vertices per ring (even, so that the head is mirror-symmetric in x)


def f32(x):
    """x rounded to the nearest float32 (as a Python float)."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def fmt(x):
    s = "%.6f" % x
    return "0.000000" if s == "-0.000000" else s


class Lcg:
    """A small deterministic generator (Numerical Recipes constants), independent of Python's."""

    def __init__(self, seed):
        self.state = seed & 0xFFFFFFFF

    def next(self):
        self.state = (1664525 * self.state + 1013904223) & 0xFFFFFFFF
        return self.state

    def below(self, n):
        return (self.next() >> 8) % n


def name_seed(name):
    h = 2166136261
    for ch in name.encode():
        h = ((h ^ ch) * 16777619) & 0xFFFFFFFF
    return h


# ---------------------------------------------------------------------------------------------
# Base mesh

def head_vertices():
    """Vertex 0 is the top pole, then RINGS rings of SEGMENTS vertices, then the bottom pole.
    Segment j and segment SEGMENTS - j are exact mirror images (x negated)."""
    verts = [(0.0, B, 0.0)]
    for r in range(1, RINGS + 1):
        theta = math.pi * r / (RINGS + 1)
        st, ct = math.sin(theta), math.cos(theta)
        ring = [None] * SEGMENTS
        for j in range(SEGMENTS // 2 + 1):
            phi = 2.0 * math.pi * j / SEGMENTS
            x = 0.0 if j in (0, SEGMENTS // 2) else A * st * math.sin(phi)
            z = C * st * math.cos(phi)
            y = B * ct
            # A nose: a bump on the front, a function of x*x so the mirror stays exact.
            z += 1.2 * bump(x * x + (y + 0.5) ** 2, 2.2) * (1.0 if z > 0 else 0.0)
            ring[j] = (x, y, z)
            if 0 < j < SEGMENTS // 2:
                ring[SEGMENTS - j] = (-x, y, z)
        verts.extend(ring)
    verts.append((0.0, -B, 0.0))
    return verts


def ring_index(r, j):
    return 1 + (r - 1) * SEGMENTS + (j % SEGMENTS)


def head_faces():
    """(position indices, texcoord indices) per face, 0-based; outward winding."""
    faces = []
    bottom = 1 + RINGS * SEGMENTS
    cols = SEGMENTS + 1
    vt_ring = lambda r, j: (r - 1) * cols + j           # rings: RINGS * (SEGMENTS + 1) vt
    vt_top = RINGS * cols                                # then SEGMENTS top-pole vt
    vt_bottom = vt_top + SEGMENTS                        # then SEGMENTS bottom-pole vt
    for j in range(SEGMENTS):
        faces.append(([0, ring_index(1, j + 1), ring_index(1, j)],
                      [vt_top + j, vt_ring(1, j + 1), vt_ring(1, j)]))
    for r in range(1, RINGS):
        for j in range(SEGMENTS):
            faces.append(([ring_index(r, j), ring_index(r, j + 1), ring_index(r + 1, j + 1),
                           ring_index(r + 1, j)],
                          [vt_ring(r, j), vt_ring(r, j + 1), vt_ring(r + 1, j + 1),
                           vt_ring(r + 1, j)]))
    for j in range(SEGMENTS):
        faces.append(([bottom, ring_index(RINGS, j), ring_index(RINGS, j + 1)],
                      [vt_bottom + j, vt_ring(RINGS, j), vt_ring(RINGS, j + 1)]))
    return faces


def head_texcoords():
    uv = []
    for r in range(1, RINGS + 1):
        for j in range(SEGMENTS + 1):
            uv.append((j / SEGMENTS, 1.0 - r / (RINGS + 1)))
    for j in range(SEGMENTS):
        uv.append(((j + 0.5) / SEGMENTS, 1.0))
    for j in range(SEGMENTS):
        uv.append(((j + 0.5) / SEGMENTS, 0.0))
    return uv


# ---------------------------------------------------------------------------------------------
# Expressions: smooth displacements with compact support

def bump(d2, radius):
    """(1 - d^2/r^2)^2 inside the radius, exactly 0 outside; d2 is the squared distance."""
    t = d2 / (radius * radius)
    return (1.0 - t) ** 2 if t < 1.0 else 0.0


def smoothstep(e0, e1, x):
    t = min(1.0, max(0.0, (x - e0) / (e1 - e0)))
    return t * t * (3.0 - 2.0 * t)


def front(p):
    return p[2] > 2.0


def local(center, radius, delta, side=1.0):
    cx, cy = center

    def f(p):
        if not front(p):
            return (0.0, 0.0, 0.0)
        w = bump((p[0] - side * cx) ** 2 + (p[1] - cy) ** 2, radius)
        return (side * delta[0] * w, delta[1] * w, delta[2] * w)
    return f


def jaw_open(p):
    # The lower face turns about a hinge (the x axis through y = 0.5, z = -3) by up to 14 degrees.
    w = smoothstep(-2.5, -5.0, p[1]) * smoothstep(-1.0, 3.0, p[2])
    if w == 0.0:
        return (0.0, 0.0, 0.0)
    a = math.radians(14.0) * w
    y, z = p[1] - 0.5, p[2] + 3.0
    ny = y * math.cos(a) + z * math.sin(a)
    nz = -y * math.sin(a) + z * math.cos(a)
    return (0.0, ny - y, nz - z)


def brow_up(p):
    l = local((3.0, 3.8), 3.2, (0.05, 0.45, 0.02), 1.0)(p)
    r = local((3.0, 3.8), 3.2, (0.05, 0.45, 0.02), -1.0)(p)
    return tuple(a + b for a, b in zip(l, r))


EXPRESSIONS = [
    ("smile_L", local((2.6, -4.4), 3.6, (0.35, 0.55, -0.2), 1.0)),
    ("smile_R", local((2.6, -4.4), 3.6, (0.35, 0.55, -0.2), -1.0)),
    ("jawOpen", jaw_open),
    ("blink_L", local((3.0, 1.6), 2.4, (0.0, -0.4, 0.06), 1.0)),
    ("blink_R", local((3.0, 1.6), 2.4, (0.0, -0.4, 0.06), -1.0)),
    ("browUp", brow_up),
]

NOISE_FRACTION = 20  # about one vertex in NOISE_FRACTION outside the deformation gets noise


def obj_text(header, verts, uv, faces):
    lines = ["# " + h for h in header]
    lines.append("mtllib face.mtl")
    lines.append("o head")
    lines += ["v %s %s %s" % tuple(fmt(c) for c in v) for v in verts]
    lines += ["vt %s %s" % (fmt(u), fmt(v)) for u, v in uv]
    lines.append("g head")
    lines.append("usemtl skin")
    lines.append("s 1")
    for pos, tex in faces:
        lines.append("f " + " ".join("%d/%d" % (p + 1, t + 1) for p, t in zip(pos, tex)))
    return "\n".join(lines) + "\n"


def fnv1a64_u32(values, h=0xCBF29CE484222325):
    """FNV-1a 64 over little-endian u32 values (docs/format.md, base fingerprint)."""
    for v in values:
        for byte in struct.pack("<I", v):
            h = ((h ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def fingerprint(verts32, faces):
    bits = [struct.unpack("<I", struct.pack("<f", c))[0] for v in verts32 for c in v]
    topo = [len(faces)]
    for pos, _ in faces:
        topo.append(len(pos))
        topo.extend(pos)
    return fnv1a64_u32(bits), fnv1a64_u32(topo)


def written(verts):
    """The float32 positions a correct OBJ reader gets from the written text."""
    return [tuple(f32(float(fmt(c))) for c in v) for v in verts]


def make_face(files):
    verts = head_vertices()
    faces = head_faces()
    uv = head_texcoords()
    header = ["morphpack test data: a face-like ellipsoid head (scripts/make-testdata.py)"]
    files["testdata/face/base.obj"] = obj_text(header + ["base"], verts, uv, faces)
    base32 = written(verts)
    position_hash, topology_hash = fingerprint(base32, faces)
    rows = []
    for name, fn in EXPRESSIONS:
        rng = Lcg(name_seed(name))
        out = []
        noisy = 0
        for p in verts:
            d = fn(p)
            q = [p[k] + d[k] for k in range(3)]
            moved = any(fmt(q[k]) != fmt(p[k]) for k in range(3))
            if not moved and rng.below(NOISE_FRACTION) == 0:
                # Noise of 1..9 units in the 6th decimal (< 1e-5) on one coordinate.
                k = rng.below(3)
                q[k] = float(fmt(p[k])) + (1 + rng.below(9)) * (1 if rng.below(2) else -1) * 1e-6
                noisy += 1
            out.append(tuple(q))
        files["testdata/face/%s.obj" % name] = obj_text(header + ["target " + name], out, uv, faces)
        t32 = written(out)
        changed = 0
        big = 0
        longest = 0.0
        for a, b in zip(base32, t32):
            d = [f32(b[k] - a[k]) for k in range(3)]
            if any(c != 0.0 for c in d):
                changed += 1
                n = math.sqrt(sum(c * c for c in d))
                longest = max(longest, n)
                if n > 1e-4:
                    big += 1
        rows.append((name, changed, big, noisy, longest))
    readme = [
        "# testdata/face",
        "",
        "Generated by `scripts/make-testdata.py` (do not edit by hand; rerun the script and review",
        "the diff). A mirror-symmetric ellipsoid \"head\" in cm: %d vertices, %d faces (%d quads, %d"
        % (len(verts), len(faces), sum(len(f[0]) == 4 for f in faces),
           sum(len(f[0]) == 3 for f in faces)),
        "triangles), %d texture coordinates (`f v/vt`), no normals. Every target has the base's"
        % len(uv),
        "faces; each is a smooth, localized deformation, plus noise below 1e-5 on a few vertices",
        "outside it.",
        "",
        "Base fingerprint (FNV-1a 64, as docs/format.md specifies): position-hash=0x%016x"
        % position_hash,
        "topology-hash=0x%016x." % topology_hash,
        "",
        "Per target, computed by the script from the written text (float32, `target - base`):",
        "",
        "| target | vertices with any change | of them longer than 1e-4 | noise-only | longest delta |",
        "|---|---|---|---|---|",
    ]
    for name, changed, big, noisy, longest in rows:
        readme.append("| %s | %d | %d | %d | %.6g |" % (name, changed, big, noisy, longest))
    files["testdata/face/README.md"] = "\n".join(readme) + "\n"


# ---------------------------------------------------------------------------------------------
# A waving flag: frames of a travelling wave (a vertex-animation rig)

FLAG_COLUMNS, FLAG_ROWS = 16, 10   # vertices along x (from the pole) and y
FLAG_SIZE = (30.0, 18.0)           # cm
FLAG_FRAMES = 8
FLAG_PERIOD = 10.0                 # frames a wave takes to pass a point


def flag_text(name, verts):
    lines = ["# morphpack test data: a waving flag (scripts/make-testdata.py)", "# " + name, "o flag"]
    lines += ["v %s %s %s" % tuple(fmt(c) for c in v) for v in verts]
    for j in range(FLAG_ROWS - 1):
        for i in range(FLAG_COLUMNS - 1):
            a = j * FLAG_COLUMNS + i + 1
            lines.append("f %d %d %d %d" % (a, a + 1, a + 1 + FLAG_COLUMNS, a + FLAG_COLUMNS))
    return "\n".join(lines) + "\n"


def flag_vertex(i, j, frame):
    """Vertex (i, j) at `frame` (0: the flat base): a wave along x whose amplitude grows from
    the pole, with a smaller ripple along y and the cloth drawn in towards the pole."""
    u = i / (FLAG_COLUMNS - 1)
    v = j / (FLAG_ROWS - 1)
    x, y = u * FLAG_SIZE[0], v * FLAG_SIZE[1]
    if frame == 0:
        return (x, y, 0.0)
    phase = 2 * math.pi * (1.5 * u - frame / FLAG_PERIOD)
    amp = 2.5 * u * (1 + 0.25 * math.sin(math.pi * v))
    z = amp * math.sin(phase)
    return (x - 0.8 * u * u * (1 - math.cos(phase)), y - 0.3 * u * math.sin(phase + 1.1 * v), z)


def make_flag(files):
    def frame(f):
        return [flag_vertex(i, j, f) for j in range(FLAG_ROWS) for i in range(FLAG_COLUMNS)]

    files["testdata/flag/base.obj"] = flag_text("base", frame(0))
    for f in range(1, FLAG_FRAMES + 1):
        files["testdata/flag/frame_%d.obj" % f] = flag_text("frame %d" % f, frame(f))
    files["testdata/flag/README.md"] = "\n".join([
        "# testdata/flag",
        "",
        "Generated by `scripts/make-testdata.py` (do not edit by hand; rerun the script and review",
        "the diff). A flat flag in cm, %d x %d vertices (%d quads), pinned along x = 0, and %d"
        % (FLAG_COLUMNS, FLAG_ROWS, (FLAG_COLUMNS - 1) * (FLAG_ROWS - 1), FLAG_FRAMES),
        "frames of a wave travelling along it (one wave passes a point in %g frames): every vertex"
        % FLAG_PERIOD,
        "but the pole's moves in every frame, along a closed orbit, as in the vertex-animation",
        "rigs of three.js (Horse, Flamingo). Its packed golden is format 8.0: each frame predicts",
        "from the two before it (docs/format-packed.md, \"Format 8.0: two references\").",
    ]) + "\n"


# ---------------------------------------------------------------------------------------------
# Hand-written OBJ traps (exact bytes)

CUBE_V = ["0 0 0", "1 0 0", "1 1 0", "0 1 0", "0 0 1", "1 0 1", "1 1 1", "0 1 1"]
CUBE_F = ["1 4 3 2", "5 6 7 8", "1 2 6 5", "2 3 7 6", "3 4 8 7", "4 1 5 8"]


def lines(*ls):
    return "\n".join(ls) + "\n"


def make_obj_traps(files):
    t = {}
    t["cube.obj"] = lines("# a unit cube: 8 vertices, 6 quads", *["v " + v for v in CUBE_V],
                          *["f " + f for f in CUBE_F])
    # The same cube with vertex 3 (index 2) moved by +0.5 in y, written with every syntax trap:
    # CRLF, tabs, comments after statements, blank lines, a continued line, `v x y z w`, vertex
    # colours, and statements the reader ignores.
    t["cube_crlf.obj"] = "\r\n".join([
        "# cube.obj with vertex 3 moved +0.5 in y; CRLF, tabs, continuation, w and colours",
        "mtllib cube.mtl",
        "o cube",
        "",
        "v 0 0 0",
        "v\t1 0 0 1.0",
        "v 1.0 1.5e0 0.000 # moved",
        "v 0 1 0 0.25 0.5 0.75",
        "\t v 0 0 1   ",
        "v 1 \\",
        "  0 1",
        "v 1 1 1",
        "v +0 1.0 1",
        "",
        "g side",
        "usemtl grey",
        "s off",
        "f 1 4 3 2",
        "f 5 6 7 8\t# top",
        "f 1 2 \\",
        "6 5",
        "f 2 3 7 6",
        "l 1 2",
        "p 3",
        "f 3 4 8 7",
        "f 4 1 5 8",
    ]) + "\r\n"
    # The cube with faces written with negative (relative) indices, interleaved with the vertices.
    t["cube_negative.obj"] = lines(
        "# relative indices: -1 is the last vertex read before the face",
        "v 0 0 0", "v 1 0 0", "v 1 1 0", "v 0 1 0",
        "f -4 -1 -2 -3",
        "v 0 0 1", "v 1 0 1", "v 1 1 1", "v 0 1 1",
        "f -4 -3 -2 -1",
        "f -8 -7 -3 -4",
        "f -7 -6 -2 -3",
        "f -6 -5 -1 -2",
        "f -5 -8 -4 -1")
    # N-gons: a pentagon, a hexagon and a triangle sharing vertices.
    ngon_v = ["0 0 0", "2 0 0", "3 1.5 0", "1 3 0", "-1 1.5 0", "4 3 0", "5 4 0", "4 5 0",
              "2 5 0", "1 4 0"]
    ngon_f = ["1 2 3 4 5", "3 6 7 8 9 4", "4 9 10"]
    t["ngon.obj"] = lines("# n-gons: 5, 6 and 3 vertices", *["v " + v for v in ngon_v],
                          *["f " + f for f in ngon_f])
    moved = list(ngon_v)
    moved[6] = "5 4 0.25"
    moved[9] = "1 4.125 0"
    t["ngon_moved.obj"] = lines("# ngon.obj with vertices 7 and 10 moved", *["v " + v for v in moved],
                                *["f " + f for f in ngon_f])
    t["ngon_quad.obj"] = lines("# ngon.obj with the pentagon written as a quad (vertex 5 left out)",
                               *["v " + v for v in ngon_v],
                               "f 1 2 3 4", "f 3 6 7 8 9 4", "f 4 9 10")
    # Normals. Base: 6 face normals (flat cube); the first corner that uses a vertex decides its
    # normal: vertices 1-4 get -z (face 1), 5-8 get +z (face 2).
    fn = ["0 0 -1", "0 0 1", "0 -1 0", "1 0 0", "0 1 0", "-1 0 0"]
    t["normals_base.obj"] = lines(
        "# flat cube: 6 vn, f v/vt/vn",
        *["v " + v for v in CUBE_V],
        "vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1",
        *["vn " + n for n in fn],
        "f 1/1/1 4/4/1 3/3/1 2/2/1",
        "f 5/1/2 6/2/2 7/3/2 8/4/2",
        "f 1/1/3 2/2/3 6/3/3 5/4/3",
        "f 2/1/4 3/2/4 7/3/4 6/4/4",
        "f 3/1/5 4/2/5 8/3/5 7/4/5",
        "f 4/1/6 1/2/6 5/3/6 8/4/6")
    # Target: 2 vn only (different count and order); vertex 7 moved. Vertices 1-4 now get
    # (0 0 -1) = vn 2, vertices 5-8 get vn 1 = (0.6 0 0.8): normal deltas on vertices 5-8 only.
    cube_t = list(CUBE_V)
    cube_t[6] = "1 1 1.25"
    t["normals_target.obj"] = lines(
        "# normals_base.obj with vertex 7 moved and tilted top normals: 2 vn, corner forms mixed",
        *["v " + v for v in cube_t],
        "vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1",
        "vn 0.6 0 0.8", "vn 0 0 -1",
        "f 1//2 4//2 3//2 2//2",
        "f 5/1/1 6/2/1 7/3/1 8/4/1",
        "f 1/1 2/2 6/3 5/4",
        "f 2 3 7 6",
        "f 3/1/-2 4/2/-2 8/3/-2 7/4/-2",
        "f 4 1 5 8")
    t["normals_none.obj"] = lines("# normals_base.obj without normals", *["v " + v for v in CUBE_V],
                                  "vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1",
                                  "f 1/1 4/4 3/3 2/2", "f 5/1 6/2 7/3 8/4", "f 1/1 2/2 6/3 5/4",
                                  "f 2/1 3/2 7/3 6/4", "f 3/1 4/2 8/3 7/4", "f 4/1 1/2 5/3 8/4")
    # Bad inputs (line numbers matter: the golden tests check them).
    wrong = list(CUBE_F)
    wrong[3] = "2 3 7 5"
    t["wrong_topology.obj"] = lines("# cube.obj whose face 4 (index 3) uses vertex 5 instead of 6",
                                    *["v " + v for v in CUBE_V], *["f " + f for f in wrong])
    t["wrong_count.obj"] = lines("# cube.obj with a 9th vertex", *["v " + v for v in CUBE_V], "v 2 2 2",
                                 *["f " + f for f in CUBE_F])
    t["few_faces.obj"] = lines("# cube.obj without its last face", *["v " + v for v in CUBE_V],
                               *["f " + f for f in CUBE_F[:5]])
    nan_v = list(CUBE_V)
    nan_v[4] = "0 nan 1"
    t["nan.obj"] = lines("# a NaN coordinate (vertex 5, line 6)", *["v " + v for v in nan_v],
                         *["f " + f for f in CUBE_F])
    bad_v = list(CUBE_V)
    bad_v[1] = "1 abc 0"
    t["bad_number.obj"] = lines("# a bad number ('abc' on line 3)", *["v " + v for v in bad_v],
                                *["f " + f for f in CUBE_F])
    oor_f = list(CUBE_F)
    oor_f[2] = "1 2 40 5"
    t["out_of_range.obj"] = lines("# a face index out of range (40 on line 12)", *["v " + v for v in CUBE_V],
                                  *["f " + f for f in oor_f])
    t["zero_index.obj"] = lines("# face index 0 (line 10)", *["v " + v for v in CUBE_V],
                                "f 0 1 2", *["f " + f for f in CUBE_F])
    t["short_face.obj"] = lines("# a face of 2 vertices (line 10)", *["v " + v for v in CUBE_V],
                                "f 1 2", *["f " + f for f in CUBE_F])
    t["no_vertices.obj"] = lines("# nothing but comments and groups", "o empty", "g nothing")
    for name, text in t.items():
        files["testdata/obj/" + name] = text
    readme = [
        "# testdata/obj",
        "",
        "Small hand-written OBJ files for the golden tests (tests/lit/morph-diff/), written by",
        "`scripts/make-testdata.py` byte for byte (do not edit by hand). Each file's first line says",
        "what it holds.",
        "",
        "| file | what it is |",
        "|---|---|",
    ]
    for name in sorted(t):
        first = t[name].split("\n", 1)[0].rstrip("\r")
        readme.append("| %s | %s |" % (name, first[2:] if first.startswith("# ") else first))
    files["testdata/obj/README.md"] = "\n".join(readme) + "\n"


def main():
    check = "--check" in sys.argv[1:]
    files = {}
    make_face(files)
    make_flag(files)
    make_obj_traps(files)
    stale = []
    for rel in sorted(files):
        path = os.path.join(ROOT, rel)
        data = files[rel].encode()
        old = None
        if os.path.exists(path):
            with open(path, "rb") as f:
                old = f.read()
        if old == data:
            continue
        stale.append(rel)
        if not check:
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "wb") as f:
                f.write(data)
    for rel in stale:
        print(("differs: " if check else "wrote: ") + rel)
    if check and stale:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
