#!/usr/bin/env python3
"""Writes the small glTF/GLB test files in testdata/gltf/ (python3 standard library; the
KHR_draco_mesh_compression files also need g++ and Debian's libdraco-dev, for the helper
scripts/draco-gltf-helper.cpp that compresses with Draco's encoder API).

Each file exercises one reading feature or one error of morphpack's glTF reader; the lit tests in
tests/lit/gltf/ state what is expected of each. Run from anywhere:
    python3 scripts/make-gltf-testdata.py [OUTDIR]
and review `git diff testdata/gltf`.
"""
import base64
import json
import math
import os
import struct
import subprocess
import sys
import tempfile

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "testdata", "gltf")

FLOAT, BYTE, UBYTE, SHORT, USHORT, UINT = 5126, 5120, 5121, 5122, 5123, 5125
FMT = {FLOAT: "f", BYTE: "b", UBYTE: "B", SHORT: "h", USHORT: "H", UINT: "I"}
SIZE = {FLOAT: 4, BYTE: 1, UBYTE: 1, SHORT: 2, USHORT: 2, UINT: 4}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


class Builder:
    """Collects buffer views and accessors over one binary buffer."""

    def __init__(self):
        self.bin = bytearray()
        self.views = []
        self.accessors = []
        self.values = {}  # accessor index -> its values, for the POSITION bounds glTF requires

    def align(self, n=4):
        while len(self.bin) % n:
            self.bin.append(0)

    def view(self, data, stride=None, target=None):
        self.align()
        v = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if stride:
            v["byteStride"] = stride
        if target:
            v["target"] = target
        self.bin += data
        self.views.append(v)
        return len(self.views) - 1

    @staticmethod
    def pack(values, ctype, type_, stride=None):
        n = NCOMP[type_]
        elem = SIZE[ctype] * n
        stride = stride or elem
        out = bytearray()
        for i in range(0, len(values), n):
            e = struct.pack("<%d%s" % (n, FMT[ctype]), *values[i:i + n])
            out += e + bytes(stride - elem)
        return bytes(out)

    def accessor(self, values, ctype=FLOAT, type_="VEC3", normalized=False, stride=None,
                 target=None, minmax=False):
        """One accessor in its own buffer view (padded to `stride` bytes per element)."""
        view = self.view(self.pack(values, ctype, type_, stride), stride, target)
        n = NCOMP[type_]
        a = {"bufferView": view, "componentType": ctype, "count": len(values) // n, "type": type_}
        if normalized:
            a["normalized"] = True
        if minmax:
            a["min"] = [min(values[k::n]) for k in range(n)]
            a["max"] = [max(values[k::n]) for k in range(n)]
        self.accessors.append(a)
        self.values[len(self.accessors) - 1] = values
        return len(self.accessors) - 1

    def raw_accessor(self, a):
        self.accessors.append(a)
        return len(self.accessors) - 1

    def position_bounds(self, meshes):
        """glTF requires min and max on every POSITION accessor, the targets' too: adds them
        where the accessor came from accessor() without them."""
        for mesh in meshes:
            for p in mesh["primitives"]:
                for attributes in [p["attributes"]] + p.get("targets", []):
                    i = attributes.get("POSITION")
                    a = self.accessors[i] if i is not None and i < len(self.accessors) else None
                    if a is None or "min" in a or i not in self.values or a["type"] != "VEC3":
                        continue
                    values = self.values[i]
                    a["min"] = [min(values[k::3]) for k in range(3)]
                    a["max"] = [max(values[k::3]) for k in range(3)]

    def gltf(self, meshes, extra=None, uri="data"):
        self.position_bounds(meshes)
        doc = {"asset": {"version": "2.0", "generator": "morphpack make-gltf-testdata.py"},
               "scene": 0, "scenes": [{"nodes": list(range(len(meshes)))}],
               "nodes": [{"mesh": i} for i in range(len(meshes))], "meshes": meshes,
               "accessors": self.accessors, "bufferViews": self.views}
        self.align()
        buf = {"byteLength": len(self.bin)}
        if uri == "data":
            buf["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bytes(self.bin)).decode()
        elif uri is not None:
            buf["uri"] = uri
        doc["buffers"] = [buf]
        if extra:
            doc.update(extra)
        return doc


def write_json(name, doc):
    with open(os.path.join(OUT, name), "w", newline="\n") as f:
        json.dump(doc, f, indent=1, sort_keys=True)
        f.write("\n")


def write_glb(name, doc, binary):
    js = json.dumps(doc, sort_keys=True, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    binary = bytes(binary) + bytes(-len(binary) % 4)
    chunks = struct.pack("<II", len(js), 0x4E4F534A) + js
    if binary:
        chunks += struct.pack("<II", len(binary), 0x004E4942) + binary
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks)


# A unit quad in the xy plane: 4 vertices, 2 triangles.
QUAD = [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]
QUAD_IDX = [0, 1, 2, 0, 2, 3]
# The same quad 2 units along x (a second part of a mesh), and that quad with vertex 1 raised.
SECOND_QUAD = [c + (2 if i % 3 == 0 else 0) for i, c in enumerate(QUAD)]
SECOND_QUAD_MOVED = SECOND_QUAD[:3] + [3, 0, 0.5] + SECOND_QUAD[6:]


def prim(attributes, indices=None, targets=None, mode=None):
    p = {"attributes": attributes}
    if indices is not None:
        p["indices"] = indices
    if targets:
        p["targets"] = targets
    if mode is not None:
        p["mode"] = mode
    return p


def quad_builder(index_type=USHORT):
    b = Builder()
    pos = b.accessor(QUAD, minmax=True, target=34962)
    idx = b.accessor(QUAD_IDX, index_type, "SCALAR", target=34963)
    return b, pos, idx


def make_quantized():
    """KHR_mesh_quantization: integer base attributes and integer target deltas."""
    b = Builder()
    # Base: u16 positions (non-normalized), i8 normalized normals, u16 normalized texcoords.
    pos = b.accessor([0, 0, 0, 100, 0, 0, 100, 100, 0, 0, 100, 0], USHORT, "VEC3", stride=8, minmax=True)
    nrm = b.accessor([0, 0, 127] * 4, BYTE, "VEC3", normalized=True, stride=4)
    uv = b.accessor([0, 0, 65535, 0, 65535, 65535, 0, 65535], USHORT, "VEC2", normalized=True)
    idx = b.accessor(QUAD_IDX, UBYTE, "SCALAR")
    # Target 0: i8 normalized (-128 clamps to -1; 1 is 1/127).
    t0 = b.accessor([-128, 127, 1, -127, 0, 0, 0, 0, 0, 64, -64, 0], BYTE, "VEC3", normalized=True, stride=4)
    # Target 1: i16 normalized (-32768 clamps to -1; 1 is 1/32767).
    t1 = b.accessor([0, 0, 0, -32768, 32767, 1, 0, 0, 0, 0, 0, 0], SHORT, "VEC3", normalized=True, stride=8)
    # Target 2: i8 as plain integers, with i8 normalized normal deltas.
    t2 = b.accessor([0, 0, 0, 0, 0, 0, -5, 7, 127, 0, 0, 0], BYTE, "VEC3", stride=4)
    t2n = b.accessor([0, 0, 0, 0, 0, 0, 127, -127, 0, 0, 0, 0], BYTE, "VEC3", normalized=True, stride=4)
    # Target 3: i16 as plain integers, u16 normalized... no: i16 normalized texcoord deltas.
    t3 = b.accessor([-300, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 32767], SHORT, "VEC3", stride=8)
    t3uv = b.accessor([0, 0, 16384, -16384, 0, 0, 0, 0], SHORT, "VEC2", normalized=True)
    mesh = {"name": "quantized",
            "primitives": [prim({"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}, idx,
                                [{"POSITION": t0}, {"POSITION": t1}, {"POSITION": t2, "NORMAL": t2n},
                                 {"POSITION": t3, "TEXCOORD_0": t3uv}])],
            "extras": {"targetNames": ["i8n", "i16n", "i8", "i16"]}}
    ext = ["KHR_mesh_quantization"]
    write_json("quantized.gltf", b.gltf([mesh], {"extensionsUsed": ext, "extensionsRequired": ext}))


def make_sparse():
    """Sparse target accessors: without a bufferView (implicit zeros) and over one."""
    b, pos, idx = quad_builder()
    # Target 0: no bufferView, 2 sparse values with u8 indices.
    i0 = b.view(bytes([1, 3]))
    v0 = b.view(Builder.pack([0.25, 0, 0, 0, -0.5, 0], FLOAT, "VEC3"))
    t0 = b.raw_accessor({"componentType": FLOAT, "count": 4, "type": "VEC3", "min": [0, -0.5, 0], "max": [0.25, 0, 0],
                         "sparse": {"count": 2, "indices": {"bufferView": i0, "componentType": UBYTE},
                                    "values": {"bufferView": v0}}})
    # Target 1: a bufferView giving every vertex (0.5, 0, 0); sparse (u16 indices) sets vertex 0
    # back to zero (so it is not stored) and vertex 2 to (0, 2, 0).
    dense = b.view(Builder.pack([0.5, 0, 0] * 4, FLOAT, "VEC3"))
    i1 = b.view(Builder.pack([0, 2], USHORT, "SCALAR"))
    v1 = b.view(Builder.pack([0, 0, 0, 0, 2, 0], FLOAT, "VEC3"))
    t1 = b.raw_accessor({"bufferView": dense, "componentType": FLOAT, "count": 4, "type": "VEC3",
                         "min": [0, 0, 0], "max": [0.5, 2, 0],
                         "sparse": {"count": 2, "indices": {"bufferView": i1, "componentType": USHORT},
                                    "values": {"bufferView": v1}}})
    # Target 2: u32 sparse indices with a byteOffset into their view.
    i2 = b.view(Builder.pack([99, 2], UINT, "SCALAR"))
    v2 = b.view(Builder.pack([0, 0, 1], FLOAT, "VEC3"))
    t2 = b.raw_accessor({"componentType": FLOAT, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 1],
                         "sparse": {"count": 1, "indices": {"bufferView": i2, "byteOffset": 4, "componentType": UINT},
                                    "values": {"bufferView": v2}}})
    mesh = {"name": "sparse", "primitives": [prim({"POSITION": pos}, idx, [{"POSITION": t0}, {"POSITION": t1}, {"POSITION": t2}])],
            "extras": {"targetNames": ["no-view", "over-view", "u32-indices"]}}
    write_json("sparse.gltf", b.gltf([mesh]))


def make_interleaved():
    """POSITION and NORMAL interleaved in one view (byteStride 24), base and target alike."""
    b = Builder()
    normals = [0, 0, 1] * 4
    inter = []
    for v in range(4):
        inter += QUAD[3 * v:3 * v + 3] + normals[3 * v:3 * v + 3]
    view = b.view(Builder.pack(inter, FLOAT, "VEC3"), stride=24, target=34962)
    pos = b.raw_accessor({"bufferView": view, "byteOffset": 0, "componentType": FLOAT, "count": 4, "type": "VEC3",
                          "min": [0, 0, 0], "max": [1, 1, 0]})
    nrm = b.raw_accessor({"bufferView": view, "byteOffset": 12, "componentType": FLOAT, "count": 4, "type": "VEC3"})
    tinter = [0, 0, 0, 0, 0, 0,  0, 0, 0.125, 0, 0, 0,  0, 0, 0, 0.5, 0, -0.5,  0, 0, 0.75, 0.25, 0, 0]
    tview = b.view(Builder.pack(tinter, FLOAT, "VEC3"), stride=24, target=34962)
    tpos = b.raw_accessor({"bufferView": tview, "byteOffset": 0, "componentType": FLOAT, "count": 4, "type": "VEC3",
                           "min": [0, 0, 0], "max": [0, 0, 0.75]})
    tnrm = b.raw_accessor({"bufferView": tview, "byteOffset": 12, "componentType": FLOAT, "count": 4, "type": "VEC3"})
    idx = b.accessor(QUAD_IDX, UINT, "SCALAR", target=34963)
    mesh = {"name": "interleaved", "primitives": [prim({"POSITION": pos, "NORMAL": nrm}, idx, [{"POSITION": tpos, "NORMAL": tnrm}])],
            "extras": {"targetNames": ["bulge"]}}
    write_json("interleaved.gltf", b.gltf([mesh]))


def make_custom():
    """COLOR_0, TEXCOORD_1, TANGENT and a custom _PRESSURE in base and targets; repeated names.
    The base has TEXCOORD_0 too (glTF numbers a primitive's texture coordinate sets from 0), which
    no target moves."""
    b, pos, idx = quad_builder()
    col = b.accessor([1, 1, 1, 1] * 4, FLOAT, "VEC4")
    uv0 = b.accessor([0, 1, 1, 1, 1, 0, 0, 0], FLOAT, "VEC2")
    uv1 = b.accessor([0, 0, 1, 0, 1, 1, 0, 1], FLOAT, "VEC2")
    tan = b.accessor([1, 0, 0, 1] * 4, FLOAT, "VEC4")
    prs = b.accessor([0.5, 0.5, 0.5, 0.5], FLOAT, "SCALAR")
    joints = b.accessor([0, 0, 0, 0] * 4, UBYTE, "VEC4")
    weights = b.accessor([1, 0, 0, 0] * 4, FLOAT, "VEC4")
    targets = []
    for k in range(3):
        s = k + 1
        targets.append({"POSITION": b.accessor([0, 0, 0.125 * s] + [0] * 9),
                        "COLOR_0": b.accessor([0] * 4 + [-0.5, 0, 0, 0] + [0] * 8, FLOAT, "VEC4"),
                        "TEXCOORD_1": b.accessor([0] * 6 + [0.25 * s, 0], FLOAT, "VEC2"),
                        "TANGENT": b.accessor([0] * 9 + [0, 0.5, 0]),
                        "_PRESSURE": b.accessor([0, 0, 0.125 * s, 0], FLOAT, "SCALAR")})
    mesh = {"name": "custom",
            "primitives": [prim({"POSITION": pos, "COLOR_0": col, "TEXCOORD_0": uv0, "TEXCOORD_1": uv1, "TANGENT": tan,
                                 "_PRESSURE": prs, "JOINTS_0": joints, "WEIGHTS_0": weights}, idx, targets)],
            "extras": {"targetNames": ["smile", "smile", "blink"]}}
    write_json("custom.gltf", b.gltf([mesh]))


def make_quoted_attribute():
    """A custom attribute whose name holds a quote and a backslash (valid JSON, escaped), in the
    base and in one target: writers must escape it again."""
    b, pos, idx = quad_builder()
    name = '_PRE"S\\S'
    prs = b.accessor([0.5, 0.5, 0.5, 0.5], FLOAT, "SCALAR")
    targets = [{"POSITION": b.accessor([0, 0, 0.25] + [0] * 9),
                name: b.accessor([0, 0, 0.125, 0], FLOAT, "SCALAR")}]
    mesh = {"name": "quoted", "primitives": [prim({"POSITION": pos, name: prs}, idx, targets)],
            "extras": {"targetNames": ["lift"]}}
    write_json("quoted-attribute.gltf", b.gltf([mesh]))


def make_multi():
    """GLB: mesh 0 'Body' with a morphed and an unmorphed primitive, mesh 1 unnamed and morphed."""
    b, pos, idx = quad_builder()
    t_body = b.accessor([0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0])
    tri = b.accessor([0, 0, 0, 2, 0, 0, 0, 2, 0], minmax=True)
    t_tri_a = b.accessor([0, 0, 0, 0.5, 0, 0, 0, 0, 0])
    t_tri_b = b.accessor([0, 0, 0, 0, 0, 0, 0, -0.5, 0])
    meshes = [{"name": "Body", "primitives": [prim({"POSITION": pos}, idx, [{"POSITION": t_body}]),
                                              prim({"POSITION": pos}, idx)],
               "extras": {"targetNames": ["lift"]}},
              {"primitives": [prim({"POSITION": tri}, None, [{"POSITION": t_tri_a}, {"POSITION": t_tri_b}])]}]
    doc = b.gltf(meshes, uri=None)
    write_glb("multi.glb", doc, b.bin)


def make_nodes():
    """A named mesh with default weights placed by a hierarchy of nodes (TRS, a matrix, a scale),
    instanced a second time elsewhere, and a skinned instance of another mesh: what the glTF
    writers keep."""
    b, pos, idx = quad_builder()
    t = b.accessor([0, 0, 0, 0, 0, 0, 0, 0, 0.5, 0, 0, 0])
    pos2 = b.accessor([2 * c for c in QUAD], minmax=True)
    t2 = b.accessor([0, 0, 0.25] + [0] * 9)
    joints = b.accessor([0, 0, 0, 0] * 4, UBYTE, "VEC4")
    weights = b.accessor([1, 0, 0, 0] * 4, FLOAT, "VEC4")
    ibm = b.accessor([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1], FLOAT, "MAT4")
    meshes = [{"name": "Face", "primitives": [prim({"POSITION": pos}, idx, [{"POSITION": t}])],
               "weights": [0.25], "extras": {"targetNames": ["puff"]}},
              {"name": "Skinned", "primitives": [prim({"POSITION": pos2, "JOINTS_0": joints, "WEIGHTS_0": weights}, idx,
                                                      [{"POSITION": t2}])],
               "extras": {"targetNames": ["dent"]}}]
    doc = b.gltf(meshes)
    doc["nodes"] = [{"name": "Rig", "translation": [0, 1, 0], "rotation": [0, 0, 0.70710678, 0.70710678], "children": [1]},
                    {"name": "Head", "matrix": [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0.5, 1], "children": [2]},
                    {"scale": [0.5, 0.5, 0.5], "mesh": 0},
                    {"name": "Copy", "translation": [5, 0, 0], "mesh": 0},
                    {"name": "Joint"},
                    {"name": "Body", "translation": [0, 0, 3], "mesh": 1, "skin": 0}]
    doc["skins"] = [{"joints": [4], "inverseBindMatrices": ibm}]
    doc["scenes"] = [{"nodes": [0, 3, 4, 5]}]
    write_json("nodes.gltf", doc)


def make_plain_pair():
    """A base and a target shape as two glTF files without morph targets (one file per shape)."""
    for name, moved in (("plain-base.gltf", QUAD), ("plain-smile.gltf", QUAD[:6] + [1, 1.25, 0] + QUAD[9:])):
        b = Builder()
        pos = b.accessor(moved, minmax=True)
        nrm = b.accessor([0, 0, 1] * 4)
        idx = b.accessor(QUAD_IDX, USHORT, "SCALAR")
        write_json(name, b.gltf([{"name": "face", "primitives": [prim({"POSITION": pos, "NORMAL": nrm}, idx)]}]))


def two_quads(first, other):
    """A Builder holding two quads' positions (accessors 0 and 2) and their shared indices (1)."""
    b = Builder()
    pos = b.accessor(first, minmax=True)
    idx = b.accessor(QUAD_IDX, USHORT, "SCALAR")
    pos2 = b.accessor(other, minmax=True)
    return b, pos, idx, pos2


def make_two_part_pair():
    """A base of one mesh with two primitives (a face quad and a second quad beside it, as a
    head and its eyes) and a shape exported whole from the same scene, one file per shape, that
    moves a vertex of each primitive: morph-diff diffs the first and warns about the second."""
    moved_first = QUAD[:6] + [1, 1.25, 0] + QUAD[9:]
    for name, first, other in (("two-part-base.gltf", QUAD, SECOND_QUAD),
                               ("two-part-smile.gltf", moved_first, SECOND_QUAD_MOVED)):
        b, pos, idx, pos2 = two_quads(first, other)
        write_json(name, b.gltf([{"name": "head", "primitives": [prim({"POSITION": pos}, idx),
                                                                 prim({"POSITION": pos2}, idx)]}]))


def make_primitive_choice():
    """Files whose default primitive is not the one a shape's base records: a base whose morph
    targets are on mesh 1 with a shape exported without targets (each file's own default choice
    would be another mesh), and a base whose primitive 0 is lines (the default choice cannot be
    read) with a shape that moves its triangle primitive 1."""
    for name, other, targets in (("mesh1-targets-base.gltf", SECOND_QUAD, True),
                                 ("mesh1-targets-shape.gltf", SECOND_QUAD_MOVED, False)):
        b, pos, idx, pos2 = two_quads(QUAD, other)
        t = [{"POSITION": b.accessor([0, 0, 0, 0, 0, 0.25] + [0] * 6)}] if targets else None
        write_json(name, b.gltf([{"name": "face", "primitives": [prim({"POSITION": pos}, idx)]},
                                 {"name": "eyes", "primitives": [prim({"POSITION": pos2}, idx, t)]}]))
    for name, tri in (("lines-first-base.gltf", SECOND_QUAD), ("lines-first-shape.gltf", SECOND_QUAD_MOVED)):
        b = Builder()
        line = b.accessor(QUAD, minmax=True)
        pos = b.accessor(tri, minmax=True)
        idx = b.accessor(QUAD_IDX, USHORT, "SCALAR")
        write_json(name, b.gltf([{"name": "rig", "primitives": [prim({"POSITION": line}, None, None, 1),
                                                                prim({"POSITION": pos}, idx)]}]))


def make_external():
    """An external .bin beside the .gltf (allowed) and the same buffer named in forbidden ways."""
    b, pos, idx = quad_builder()
    t = b.accessor([0, 0, 0, 0, 0, 0, 0, 0, 0.5, 0, 0, 0])
    mesh = [{"name": "external", "primitives": [prim({"POSITION": pos}, idx, [{"POSITION": t}])]}]
    b.align()
    with open(os.path.join(OUT, "external.bin"), "wb") as f:
        f.write(b.bin)
    write_json("external.gltf", b.gltf(mesh, uri="external.bin"))
    write_json("bad-missing-buffer.gltf", b.gltf(mesh, uri="missing.bin"))
    write_json("bad-parent-buffer.gltf", b.gltf(mesh, uri="../gltf/external.bin"))
    write_json("bad-absolute-buffer.gltf", b.gltf(mesh, uri="/etc/passwd"))
    write_json("bad-url-buffer.gltf", b.gltf(mesh, uri="https://example.com/external.bin"))


def simple(targets_values=None, mode=None, extra=None, name="simple", position=None):
    b, pos, idx = quad_builder()
    if position is not None:
        b.accessors[pos] = dict(b.accessors[pos], bufferView=b.view(Builder.pack(position, FLOAT, "VEC3")))
        b.accessors[pos].pop("min"), b.accessors[pos].pop("max")
    targets = [{"POSITION": b.accessor(v)} for v in (targets_values or [])]
    mesh = {"name": name, "primitives": [prim({"POSITION": pos}, idx, targets, mode)]}
    return b, b.gltf([mesh], extra)


def make_errors_and_extensions():
    nan, inf = float("nan"), float("inf")
    _, doc = simple([[0] * 12], extra={"extensionsUsed": ["EXT_morphpack_imaginary"],
                                       "extensionsRequired": ["EXT_morphpack_imaginary"]})
    write_json("bad-required-extension.gltf", doc)
    _, doc = simple([[0] * 12], mode=0)
    write_json("bad-points.gltf", doc)
    _, doc = simple([[0] * 12], mode=5)
    write_json("bad-strip.gltf", doc)
    _, doc = simple([[0, 0, 0, nan, 0, 0] + [0] * 6])
    write_json("bad-nan-target.gltf", doc)
    _, doc = simple([[0] * 12], position=[0, 0, 0, 1, 0, 0, 1, inf, 0, 0, 1, 0])
    write_json("bad-inf-position.gltf", doc)
    _, doc = simple([])
    write_json("no-targets.gltf", doc)
    _, doc = simple([[0] * 9])
    write_json("bad-target-count.gltf", doc)
    b, doc = simple([[0] * 12])
    doc["bufferViews"][1] = dict(doc["bufferViews"][1], byteLength=4)  # indices view too short
    write_json("bad-short-view.gltf", doc)
    b, pos, idx = quad_builder()
    bad_idx = b.accessor([0, 1, 9], USHORT, "SCALAR")
    write_json("bad-index.gltf", b.gltf([{"primitives": [prim({"POSITION": pos}, bad_idx, [{"POSITION": b.accessor([0] * 12)}])]}]))
    _, doc = simple([[0] * 12])
    doc["asset"]["version"] = "1.0"
    write_json("bad-version.gltf", doc)
    _, doc = simple([[0] * 12])
    text = json.dumps(doc)
    with open(os.path.join(OUT, "bad-json.gltf"), "w") as f:
        f.write(text[: len(text) // 2] + "\n")
    # A GLB cut in the middle of its BIN chunk.
    b, doc = simple([[0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0]])
    del doc["buffers"][0]["uri"]
    write_glb("good-small.glb", doc, b.bin)
    with open(os.path.join(OUT, "good-small.glb"), "rb") as f:
        whole = f.read()
    with open(os.path.join(OUT, "bad-truncated.glb"), "wb") as f:
        f.write(whole[:-16])
    # Geometry-irrelevant required extensions must not fail the load: a KTX2 texture (bogus bytes,
    # never decoded) under KHR_texture_basisu, KHR_texture_transform and a KHR_materials_* one.
    _, doc = simple([[0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0]])
    exts = ["KHR_texture_basisu", "KHR_texture_transform", "KHR_materials_emissive_strength"]
    doc.update({"extensionsUsed": exts, "extensionsRequired": exts,
                "images": [{"uri": "data:image/ktx2;base64," + base64.b64encode(b"\xabKTX 20\xbb not really").decode()}],
                "textures": [{"extensions": {"KHR_texture_basisu": {"source": 0}}}],
                "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"scale": [2, 2]}}}},
                               "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 2}}}]})
    doc["meshes"][0]["primitives"][0]["material"] = 0
    write_json("textures-ignored.gltf", doc)
    # Meshopt: a fallback buffer read by a view that is not compressed; a corrupt compressed view;
    # a compressed view in a codec version meshoptimizer 0.18 cannot decode.
    for name, payload, compressed in (("bad-meshopt-plain-view.glb", b"", False),
                                      ("bad-meshopt-corrupt.glb", b"\xa0" + b"\xff" * 11, True),
                                      ("bad-meshopt-version.glb", b"\xa1" + b"\x00" * 63, True),
                                      ("bad-meshopt-color.glb", b"\xa0" + b"\x00" * 63, True)):
        ext = "KHR_meshopt_compression" if "color" in name else "EXT_meshopt_compression"
        b, pos, idx = quad_builder()
        comp = b.view(payload or b"\0\0\0\0")
        target = b.raw_accessor({"bufferView": len(b.views), "componentType": FLOAT, "count": 4, "type": "VEC3"})
        view = {"buffer": 1, "byteOffset": 0, "byteLength": 48, "byteStride": 12}
        if compressed:
            view["extensions"] = {ext: {"buffer": 0, "byteOffset": b.views[comp]["byteOffset"],
                                        "byteLength": len(payload), "byteStride": 12,
                                        "count": 4, "mode": "ATTRIBUTES"}}
            if "color" in name:  # KHR_meshopt_compression's COLOR filter (meshoptimizer 0.25+)
                view["extensions"][ext]["filter"] = "COLOR"
        b.views.append(view)
        doc = b.gltf([{"primitives": [prim({"POSITION": pos}, idx, [{"POSITION": target}])]}], uri=None,
                     extra={"extensionsUsed": [ext], "extensionsRequired": [ext]})
        doc["buffers"].append({"byteLength": 48, "extensions": {ext: {"fallback": True}}})
        write_glb(name, doc, b.bin)


def draco_helper(method, points, faces, attributes):
    """Compresses a mesh with scripts/draco-gltf-helper.cpp and returns what it decoded again.

    attributes: (name, kind, components, quantization bits, Draco unique id, values) tuples."""
    src = os.path.join(os.path.dirname(os.path.abspath(__file__)), "draco-gltf-helper.cpp")
    with tempfile.TemporaryDirectory() as tmp:
        exe = os.path.join(tmp, "draco-gltf-helper")
        subprocess.run([os.environ.get("CXX", "g++"), "-std=c++17", "-O1", src, "-o", exe, "-ldraco"], check=True)
        lines = ["method %s points %d faces %d attributes %d" % (method, points, len(faces) // 3, len(attributes))]
        for name, kind, comps, bits, uid, values in attributes:
            lines.append("%s %s %d %d %d %s" % (name, kind, comps, bits, uid, " ".join(repr(float(v)) for v in values)))
        lines.append(" ".join(str(i) for i in faces))
        out = subprocess.run([exe], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def make_draco():
    """KHR_draco_mesh_compression: a 4x4-vertex grid compressed with Draco's edgebreaker (which
    reorders vertices) and quantization, with two uncompressed morph targets and an uncompressed
    custom attribute written in the decoded vertex order; the same primitive uncompressed (from the
    decoded data, as the extension asks of generators); and two broken variants."""
    n = 4
    pos, nrm, uv, prs = [], [], [], []
    for j in range(n):
        for i in range(n):
            pos += [0.5 * i, 0.5 * j, 0.125 if i in (1, 2) and j in (1, 2) else 0.0]
            nrm += [0.0, 0.0, 1.0]
            uv += [0.25 * i, 0.25 * j]
            prs.append(0.125 * (i + j))
    faces = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            faces += [a, a + 1, a + n + 1, a, a + n + 1, a + n]
    raise_pos = [0.0] * 48
    raise_nrm = [0.0] * 48
    for v, dz in ((5, 0.5), (6, 0.25), (10, -0.125)):
        raise_pos[3 * v + 2] = dz
        raise_nrm[3 * v] = 0.0625
    slide = [0.0] * 48
    for j in range(n):
        slide[3 * (j * n + 3)] = 0.75
    # Unique ids chosen out of order, so that reading them by position would fail; ORIGINAL_ID is
    # in the Draco data only (not listed by the extension) and tells the decoded order.
    dec = draco_helper("edgebreaker", n * n, faces,
                       [("POSITION", "position", 3, 14, 4, pos), ("NORMAL", "normal", 3, 10, 2, nrm),
                        ("TEXCOORD_0", "texcoord", 2, 12, 7, uv), ("ORIGINAL_ID", "generic", 1, 0, 9, range(n * n))])
    count = dec["points"]
    perm = [int(v) for v in dec["attributes"]["ORIGINAL_ID"]]  # decoded vertex -> source vertex

    def reorder(values, comps):
        return [values[perm[p] * comps + c] for p in range(count) for c in range(comps)]

    names = {"targetNames": ["raise", "slide"]}
    dpos, dnrm, duv = (dec["attributes"][k] for k in ("POSITION", "NORMAL", "TEXCOORD_0"))

    def compressed(position_count=count, payload=bytes(dec["draco"])):
        b = Builder()
        view = b.view(payload)
        minmax = {"min": [min(dpos[k::3]) for k in range(3)], "max": [max(dpos[k::3]) for k in range(3)]}
        attrs = {"POSITION": b.raw_accessor(dict({"componentType": FLOAT, "count": position_count, "type": "VEC3"}, **minmax)),
                 "NORMAL": b.raw_accessor({"componentType": FLOAT, "count": count, "type": "VEC3"}),
                 "TEXCOORD_0": b.raw_accessor({"componentType": FLOAT, "count": count, "type": "VEC2"}),
                 "_PRESSURE": b.accessor(reorder(prs, 1), FLOAT, "SCALAR")}
        idx = b.raw_accessor({"componentType": USHORT, "count": len(dec["faces"]), "type": "SCALAR"})
        targets = [{"POSITION": b.accessor(reorder(raise_pos, 3)), "NORMAL": b.accessor(reorder(raise_nrm, 3))},
                   {"POSITION": b.accessor(reorder(slide, 3))}]
        p = prim(attrs, idx, targets)
        p["extensions"] = {"KHR_draco_mesh_compression": {"bufferView": view,
                                                          "attributes": {"POSITION": 4, "NORMAL": 2, "TEXCOORD_0": 7}}}
        ext = ["KHR_draco_mesh_compression"]
        return b, b.gltf([{"name": "draco", "primitives": [p], "extras": names}], uri=None,
                         extra={"extensionsUsed": ext, "extensionsRequired": ext})

    b, doc = compressed()
    write_glb("draco.glb", doc, b.bin)
    b, doc = compressed(position_count=count - 1)
    write_glb("bad-draco-count.glb", doc, b.bin)
    b, doc = compressed(payload=bytes(dec["draco"])[: len(dec["draco"]) // 2])
    write_glb("bad-draco-corrupt.glb", doc, b.bin)

    b = Builder()
    attrs = {"POSITION": b.accessor(dpos, minmax=True), "NORMAL": b.accessor(dnrm),
             "TEXCOORD_0": b.accessor(duv, FLOAT, "VEC2"), "_PRESSURE": b.accessor(reorder(prs, 1), FLOAT, "SCALAR")}
    idx = b.accessor(dec["faces"], USHORT, "SCALAR")
    targets = [{"POSITION": b.accessor(reorder(raise_pos, 3)), "NORMAL": b.accessor(reorder(raise_nrm, 3))},
               {"POSITION": b.accessor(reorder(slide, 3))}]
    doc = b.gltf([{"name": "draco", "primitives": [prim(attrs, idx, targets)], "extras": names}], uri=None)
    write_glb("draco-uncompressed.glb", doc, b.bin)


def main():
    os.makedirs(OUT, exist_ok=True)
    make_quantized()
    make_sparse()
    make_interleaved()
    make_custom()
    make_quoted_attribute()
    make_multi()
    make_nodes()
    make_plain_pair()
    make_two_part_pair()
    make_primitive_choice()
    make_external()
    make_errors_and_extensions()
    make_draco()


if __name__ == "__main__":
    main()
