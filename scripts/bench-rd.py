#!/usr/bin/env python3
"""Rate-distortion benchmark of morphpack's packed position targets against its baselines and
the shipped peers (issue #4; docs/rate-distortion.md explains every column).

    scripts/setup-bench-peers.sh                 # once: gltfpack + glTF-Transform from npm
    scripts/bench-rd.py --build BUILD [--peers DIR] [--markdown FILE] [--only NAME,...]

BUILD is a build directory configured with -DMORPHPACK_BUILD_BENCH=ON (tools in BUILD/bin,
BUILD/bench/rd_bench). For every float input of ../shared/corpus and every bound B in
{1e-4, 1e-3, 1e-2} x the base's bounding-box diagonal it runs

    morph-diff (OBJ diff or glTF extraction) -> morph-threshold (drops the non-position channels)
    -> morph-quantize --max-error B --relative -> morph-pack --base -> morph-stats --reference --json

(and the same with --rounding rate, which passes --base to morph-quantize too, so that the rate
choice aims at the prediction graph; with --lattice auto as well; and that last one packed with
morph-pack --graph faces, format 5.0, whose GRPH section holds only the mirror maps and whose
readers derive the neighbours from the base mesh, when this morph-pack has --graph; every
column lets morph-pack store the channels of a few entries as format 9.0 plain payloads, without
tables or rANS states, as it does by default),

and reports the packed position payload bytes with the measured max / RMS error, next to dense
and sparse float32 (morph-stats' baselines), the same quantized integers through meshopt's vertex
codec in-process (rd_bench meshopt), and the peers: for every input, each primitive is written
as a GLB by morph-gltf and run through `gltfpack -cc -vp N` and `gltf-transform quantize
--quantize-position N` + `gltf-transform meshopt --quantize-position N` for a range of N; their
target bytes (the compressed bufferView bytes of the morph target accessors) and their max
error after decoding with morphpack's glTF reader (rd_bench peer-error: vertices matched by
position, since both peers reorder and gltfpack deduplicates) are measured, and the smallest
configuration whose max error is no lower than ours is shown. facecap (already quantized) gets
a lossless re-pack row instead.

A second table compares at the peers' own errors: for every peer configuration whose measured max
error lies between ours at 1e-4 and 1.5 x ours at 1e-2 of the diagonal, our smallest
configuration (--rounding rate --base --lattice auto, and --graph faces where it is smaller) is
run with that error as its bound (--max-error E in model units) and its bytes set against the
peer's. Prints both markdown tables (and writes them to --markdown)."""
import argparse
import json
import math
import os
import platform
import re
import struct
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BOUNDS = ["1e-4", "1e-3", "1e-2"]
GLTF_INPUTS = [
    ("AnimatedMorphCube", "khronos-morph-samples/AnimatedMorphCube/glTF/AnimatedMorphCube.gltf"),
    ("AnimatedMorphSphere", "khronos-morph-samples/AnimatedMorphSphere/glTF/AnimatedMorphSphere.gltf"),
    ("MorphPrimitivesTest", "khronos-morph-samples/MorphPrimitivesTest/glTF/MorphPrimitivesTest.gltf"),
    ("MorphStressTest", "khronos-morph-samples/MorphStressTest/glTF/MorphStressTest.gltf"),
    ("SimpleMorph", "khronos-morph-samples/SimpleMorph/glTF/SimpleMorph.gltf"),
    ("SparseCube", "tinygltf-sparse-morph/singleBlendshapeCube_sparse.glb"),
    ("Flamingo", "threejs-flamingo/Flamingo.glb"),
    ("Horse", "threejs-horse/Horse.gltf"),
    ("RobotExpressive", "threejs-robotexpressive/RobotExpressive.glb"),
]
GLTFPACK_BITS = list(range(6, 17))
GLTFPACK_NORMAL_BITS = list(range(4, 17))
NORMAL_BOUNDS = ["1e-3", "1e-2", "1e-1"]  # absolute: normal deltas are in units of a unit normal
TRANSFORM_BITS = [8, 10, 12, 14, 16]  # glTF-Transform refuses fewer than 8 bits


class Bench:
    def __init__(self, args):
        self.bin = os.path.join(args.build, "bin")
        self.rd = os.path.join(args.build, "bench", "rd_bench")
        self.work = args.work
        self.corpus = args.corpus
        peers = args.peers or os.path.expanduser("~/.cache/morphpack-bench-peers")
        self.gltfpack = os.path.join(peers, "node_modules", ".bin", "gltfpack")
        self.transform = os.path.join(peers, "node_modules", ".bin", "gltf-transform")
        self.have_peers = os.path.exists(self.gltfpack) and os.path.exists(self.transform)
        self.pack_base = None
        self.quantize_base = None
        self.helps = {}
        self.notes = []

    def run(self, args, check=True):
        if not os.path.isabs(args[0]) and os.path.exists(os.path.join(self.bin, args[0])):
            args = [os.path.join(self.bin, args[0])] + args[1:]
        p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if check and p.returncode != 0:
            raise RuntimeError("%s exited %d: %s" % (" ".join(args), p.returncode, p.stderr.strip()[-2000:]))
        return p

    def json(self, args):
        return json.loads(self.run(args).stdout)

    def has_flag(self, tool, flag):
        """Whether `tool --help` lists `flag` (as a whole flag: --graph is not --graph-bits)."""
        if tool not in self.helps:
            self.helps[tool] = self.run([tool, "--help"]).stdout
        return re.search(re.escape(flag) + r"(?![\w-])", self.helps[tool]) is not None

    # ---- inputs -----------------------------------------------------------------------------
    def reference(self, name, spec):
        """The work folder, the float reference (positions only), the base mesh file and the
        bases: [(index, mesh, primitive, vertices)]."""
        d = os.path.join(self.work, name)
        os.makedirs(d, exist_ok=True)
        full = os.path.join(d, "diff.mtf")
        if spec == "ict":
            src = os.path.join(self.work, "ict")
            folder = os.path.join(src, "FaceXModel")
            if not os.path.isdir(folder):
                os.makedirs(src, exist_ok=True)
                self.run(["tar", "xJf", os.path.join(self.corpus, "ict-facekit",
                                                     "FaceXModel_neutral_expressions.tar.xz"), "-C", src])
            names = sorted(n for n in os.listdir(folder) if n.endswith(".obj") and n != "generic_neutral_mesh.obj")
            base = os.path.join(folder, "generic_neutral_mesh.obj")
            rsp = os.path.join(d, "args.rsp")
            with open(rsp, "w") as f:
                f.write("\n".join([base] + [os.path.join(folder, n) for n in names]) + "\n")
            self.run(["morph-diff", "@" + rsp, "-o", full])
            mesh_path = base
        else:
            mesh_path = os.path.join(self.corpus, spec)
            self.run(["morph-diff", mesh_path, "-o", full])
        ref = os.path.join(d, "ref.mtf")
        # Positions only: every non-position delta is shorter than 1e30, so the channels empty.
        self.run(["morph-threshold", full, "--normal", "1e30", "--tangent", "1e30", "--other", "1e30", "-o", ref])
        bases = []
        for line in self.run(["morph-dump", ref]).stdout.splitlines():
            if line.startswith("base "):
                fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
                bases.append((int(line.split()[1]), int(fields["mesh"]), int(fields["primitive"]),
                              int(fields["vertices"])))
        return d, ref, mesh_path, bases

    # ---- ours -------------------------------------------------------------------------------
    def base_args(self, mesh_path, bases):
        """morph-pack's --base for packed encoding v2 (mesh-neighbour and mirror prediction),
        when this morph-pack has it (a glTF --base gives every primitive that is a base)."""
        if self.pack_base is None:
            self.pack_base = "--base" in self.run(["morph-pack", "--help"]).stdout
        return ["--base", mesh_path] if self.pack_base else []

    def graph_args(self, base):
        """morph-pack's --graph faces (format 5.0: decoders derive the graph's neighbours from
        the base mesh's faces, the file stores the mirror maps only), or None when this
        morph-pack has no --graph or there is no --base."""
        return ["--graph", "faces"] if base and self.has_flag("morph-pack", "--graph") else None

    def reader_meshes(self, d, ref, mesh_path, bases):
        """The mesh files that give a reader of a 5.0 file with derived graphs every base: the
        base mesh itself, or for a glTF with several bases one GLB per base written by
        morph-gltf (a reader's --base-mesh takes one mesh of a glTF file, morph-pack's --base
        every primitive)."""
        if len(bases) <= 1 or not mesh_path.endswith((".gltf", ".glb")):
            return [mesh_path]
        files = []
        for (index, mesh, prim, vertices) in bases:
            glb = os.path.join(d, "base-%d.glb" % index)
            self.run(["morph-gltf", mesh_path, ref, "--base", str(index), "-o", glb, "--quiet",
                      "--mesh", str(mesh), "--primitive", str(prim)])
            files.append(glb)
        return files

    def mesh_args(self, tool, meshes):
        """What `tool` needs to read a 5.0 file with derived graphs: `meshes` as --base-mesh
        (morph-stats without --base-mesh: its --base)."""
        if not meshes:
            return []
        if self.has_flag(tool, "--base-mesh"):
            return [a for m in meshes for a in ("--base-mesh", m)]
        if tool == "morph-stats":
            return ["--base", meshes[0]]
        return []

    def pack(self, q, packed, base, extra=(), meshes=()):
        """morph-pack; returns the bytes its prediction graph and shared tables (GRPH and TABS
        sections) take. `extra`:
        more morph-pack arguments (--graph faces); `meshes`: what morph-dump needs to read the
        file (reader_meshes)."""
        self.run(["morph-pack", q, "-o", packed] + base + list(extra))
        graph = 0
        dump = ["morph-dump", packed] + self.mesh_args("morph-dump", list(meshes))
        for line in self.run(dump).stdout.splitlines():
            # The prediction graph, and the shared frequency tables of format 7.0 (TABS): both
            # are needed to decode the targets.
            if line.startswith("section ") and ("'GRPH'" in line or "'TABS'" in line):
                graph += int(line.rsplit("size=", 1)[1].split()[0])
        return graph

    def ours(self, d, ref, bound, rounding="nearest", base=(), lattice="cubic", derived=False):
        """bound: a fraction of the diagonal, or "E abs" for E model units. `base`: morph-pack's
        --base arguments; the bytes then include the prediction graph. `lattice`: morph-quantize's
        --lattice (bcc: the integers of an entry share one parity, packed as format 4.0).
        `derived`: the mesh files of reader_meshes, to also pack the same integers with morph-pack
        --graph faces; row["derived"] is that row (its bytes include its GRPH section, the mirror
        maps), or None when this morph-pack has no --graph."""
        value = bound.split()[0]
        relative = [] if bound.endswith(" abs") else ["--relative"]
        tag = bound.replace(" ", "") + "-" + rounding + ("-v2" if base else "") + ("-" + lattice if lattice != "cubic" else "")
        q = os.path.join(d, "q-%s.mtf" % tag)
        packed = os.path.join(d, "packed-%s.mtp" % tag)
        # --rounding rate with --base aims the rate choice at the prediction graph (when this
        # morph-quantize has it).
        if self.quantize_base is None:
            self.quantize_base = "--base" in self.run(["morph-quantize", "--help"]).stdout
        aim = list(base) if rounding == "rate" and self.quantize_base else []
        extra = ["--lattice", lattice] if lattice != "cubic" else []
        self.run(["morph-quantize", ref, "--max-error", value, "--rounding", rounding] + relative + aim + extra + ["-o", q])
        row = self.measure(q, packed, ref, list(base))
        row["meshopt"] = self.json([self.rd, "meshopt", q])
        row["derived"] = None
        graph = self.graph_args(base) if derived else None
        if graph:
            # The rate choice told how the graph will be stored (morph-quantize --graph faces,
            # when it has the flag), so that its choice between the graph aim and the
            # previous-entry aim counts the mirror maps only.
            qf = q
            if aim and self.has_flag("morph-quantize", "--graph"):
                qf = q[:-4] + "-faces.mtf"
                self.run(["morph-quantize", ref, "--max-error", value, "--rounding", rounding] + relative + aim +
                         extra + graph + ["-o", qf])
            row["derived"] = self.measure(qf, packed[:-4] + "-faces.mtp", ref, list(base), graph, derived)
        return row

    def measure(self, q, packed, ref, base, extra=(), meshes=()):
        """Packs q and measures it against ref: the position totals, their bytes with the GRPH
        section included (graph: its bytes) and the whole file's bytes (file). `extra`, `meshes`:
        as for pack."""
        graph = self.pack(q, packed, base, extra, meshes)
        read = self.mesh_args("morph-stats", list(meshes))
        report = self.json(["morph-stats", packed, "--reference", ref, "--samples", "0", "--json"] + read)
        row = channel_totals(report, "position")
        row["bytes"] += graph
        row["graph"] = graph
        row["file"] = report["sizes"]["total"]
        return row

    def normal_reference(self, d):
        """Positions and normals of the full diff (tangents and the rest dropped), or None when
        the input has no normal targets."""
        full = os.path.join(d, "diff.mtf")
        if not any(l.strip().startswith("channel normal:") for l in self.run(["morph-dump", full]).stdout.splitlines()):
            return None
        refn = os.path.join(d, "refn.mtf")
        self.run(["morph-threshold", full, "--tangent", "1e30", "--other", "1e30", "-o", refn])
        return refn

    def ours_normals(self, d, refn, bound, mesh_path, bases):
        """Normal targets quantized within `bound` (positions at 1e-4 x diagonal; only the normal
        payloads are counted)."""
        q = os.path.join(d, "qn-%s.mtf" % bound)
        packed = os.path.join(d, "packedn-%s.mtp" % bound)
        self.run(["morph-quantize", refn, "--max-error", "1e-4", "--relative", "--normal-max-error", bound, "-o", q])
        self.pack(q, packed, self.base_args(mesh_path, bases))
        # Angles need the base's normals; morph-stats takes one base mesh (the first primitive
        # with targets), so multi-primitive inputs get no angle. (The graph and the shared
        # tables of format 7.0 serve the positions too and are not counted here.)
        base = ["--base", mesh_path] if len(bases) == 1 else []
        report = self.json(["morph-stats", packed, "--reference", refn, "--samples", "0", "--json"] + base)
        return channel_totals(report, "normal")

    # ---- peers ------------------------------------------------------------------------------
    @staticmethod
    def read_glb(path):
        b = open(path, "rb").read()
        n = struct.unpack("<I", b[12:16])[0]
        j = json.loads(b[20:20 + n])
        off = 20 + n
        binary = b""
        if off + 8 <= len(b):
            ln = struct.unpack("<I", b[off:off + 4])[0]
            binary = b[off + 8:off + 8 + ln]
        return j, binary

    @staticmethod
    def world_matrix(j, mesh=0):
        def local(node):
            if "matrix" in node:
                m = node["matrix"]  # column-major 4x4
                return [[m[c * 4 + r] for c in range(4)] for r in range(4)]
            t = node.get("translation", [0, 0, 0])
            x, y, z, w = node.get("rotation", [0, 0, 0, 1])
            s = node.get("scale", [1, 1, 1])
            rot = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                   [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                   [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
            return [[rot[r][c] * s[c] for c in range(3)] + [t[r]] for r in range(3)] + [[0, 0, 0, 1]]

        def mul(a, b):
            return [[sum(a[r][k] * b[k][c] for k in range(4)) for c in range(4)] for r in range(4)]

        nodes = j.get("nodes", [])
        parent = {}
        for i, n in enumerate(nodes):
            for c in n.get("children", []):
                parent[c] = i
        idx = next(i for i, n in enumerate(nodes) if n.get("mesh") == mesh)
        m = local(nodes[idx])
        while idx in parent:
            idx = parent[idx]
            m = mul(local(nodes[idx]), m)
        return m

    def target_bytes(self, path, semantics=None):
        """Compressed bytes of the bufferViews of morph target accessors (only those of the
        given attribute names, when set). A view shared with other accessors (gltfpack puts the
        base POSITION and the target POSITIONs in one) is split by re-encoding its other
        elements alone (rd_bench meshopt-part) and counting the rest of the view."""
        j, binary = self.read_glb(path)
        target_acc = set()
        for mesh in j.get("meshes", []):
            for prim in mesh["primitives"]:
                for t in prim.get("targets", []):
                    target_acc.update(a for k, a in t.items() if semantics is None or k in semantics)
        views = {}
        for i, a in enumerate(j["accessors"]):
            if "bufferView" in a:
                views.setdefault(a["bufferView"], []).append(i)
        total = 0
        for v, accs in views.items():
            if not any(a in target_acc for a in accs):
                continue
            view = j["bufferViews"][v]
            ext = view.get("extensions", {})
            mc = ext.get("EXT_meshopt_compression") or ext.get("KHR_meshopt_compression")
            length = mc["byteLength"] if mc else view["byteLength"]
            if all(a in target_acc for a in accs):
                total += length
                continue
            if not mc or mc.get("mode") != "ATTRIBUTES" or j["buffers"][mc["buffer"]].get("uri"):
                raise RuntimeError("%s: view %d mixes target and other accessors" % (path, v))
            stride = mc["byteStride"]
            ranges = []
            for a in accs:
                if a in target_acc:
                    continue
                first = j["accessors"][a].get("byteOffset", 0) // stride
                ranges.append("%d:%d" % (first, first + j["accessors"][a]["count"]))
            binfile = path + ".bin"
            with open(binfile, "wb") as f:
                f.write(binary)
            part = self.json([self.rd, "meshopt-part", binfile, str(mc.get("byteOffset", 0)), str(length),
                              str(mc["count"]), str(stride), ",".join(ranges)])
            total += max(0, length - part["part"])
        return total

    def peer_configs(self, d, ref, mesh_path, bases, semantic="position"):
        """Every peer configuration on this input: (peer, bits, target bytes, max, rms). With
        semantic "normal" the peers' normal bits vary (positions at their defaults) and the
        target bytes and errors are those of the NORMAL targets."""
        inputs = []
        tag = "" if semantic == "position" else "n"
        for (index, mesh, prim, vertices) in bases:
            glb = os.path.join(d, "in%s-%d.glb" % (tag, index))
            args = ["morph-gltf", mesh_path, ref, "--base", str(index), "-o", glb, "--quiet"]
            if mesh_path.endswith((".gltf", ".glb")):
                args += ["--mesh", str(mesh), "--primitive", str(prim)]
            self.run(args)
            inputs.append((glb, vertices))
        results = []
        normal = semantic == "normal"
        gp_flag, gt_flag = ("-vn", "--quantize-normal") if normal else ("-vp", "--quantize-position")
        gp_bits = GLTFPACK_NORMAL_BITS if normal else GLTFPACK_BITS
        for peer, bits_list in (("gltfpack", gp_bits), ("glTF-Transform", TRANSFORM_BITS)):
            for bits in bits_list:
                total, worst, sq, n, note = 0, 0.0, 0.0, 0, ""
                try:
                    for glb, vertices in inputs:
                        out = glb[:-4] + ".%s-%d.glb" % (peer, bits)
                        if peer == "gltfpack":
                            self.run([self.gltfpack, "-i", glb, "-o", out, "-cc", gp_flag, str(bits)])
                        else:
                            mid = glb[:-4] + ".q%d.glb" % bits
                            self.run([self.transform, "quantize", glb, mid, gt_flag, str(bits)])
                            self.run([self.transform, "meshopt", mid, out, gt_flag, str(bits)])
                        total += self.target_bytes(out, {"NORMAL"} if normal else None)
                        # The peer's world matrix carries its dequantization on top of the
                        # input's own node transforms (morph-gltf writes the nodes that place
                        # the mesh), so the peer's mesh space is mapped back to the input's.
                        j_in, _ = self.read_glb(glb)
                        j, _ = self.read_glb(out)
                        m = matmul(affine_inverse(self.world_matrix(j_in)), self.world_matrix(j))
                        e = self.json([self.rd, "peer-error", glb, out] + ["%.17g" % m[r][c] for r in range(3) for c in range(4)] +
                                      (["normal"] if normal else []))
                        worst = max(worst, e["max"])
                        sq += e["rms"] ** 2 * e["targets"] * e["vertices"]
                        n += e["targets"] * e["vertices"]
                        if e["ambiguous"]:
                            note = "%d ambiguous vertex matches" % e["ambiguous"]
                except RuntimeError as err:
                    self.notes.append("%s: %s -vp/-quantize-position %d failed: %s" % (d, peer, bits, err))
                    continue
                results.append({"peer": peer, "bits": bits, "bytes": total, "max": worst,
                                "rms": math.sqrt(sq / n) if n else 0.0, "note": note})
        return results


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", required=True, help="build directory with -DMORPHPACK_BUILD_BENCH=ON")
    ap.add_argument("--peers", help="directory of scripts/setup-bench-peers.sh (default ~/.cache/morphpack-bench-peers)")
    ap.add_argument("--corpus", default=os.path.join(os.path.dirname(ROOT), "shared", "corpus"))
    ap.add_argument("--work", default="/tmp/morphpack-bench-rd")
    ap.add_argument("--markdown", help="also write the table (and notes) to this file")
    ap.add_argument("--only", help="comma-separated input names (ICT-FaceKit, facecap, Flamingo, ...)")
    ap.add_argument("--no-peers", action="store_true", help="leave the peer columns empty")
    ap.add_argument("--reuse-peers", action="store_true",
                    help="take the peer results of an earlier run from WORK/<input>/peers.json (they do not "
                         "depend on morphpack's codec; the inputs must be the same)")
    args = ap.parse_args()
    bench = Bench(args)
    if not os.path.isdir(args.corpus):
        sys.exit("bench-rd: corpus %s not found" % args.corpus)
    if not os.path.exists(bench.rd):
        sys.exit("bench-rd: %s not found (configure with -DMORPHPACK_BUILD_BENCH=ON)" % bench.rd)
    if not bench.have_peers and not args.no_peers:
        sys.exit("bench-rd: peers not installed; run scripts/setup-bench-peers.sh or pass --no-peers")
    os.makedirs(args.work, exist_ok=True)
    only = set(args.only.split(",")) if args.only else None
    inputs = [("ICT-FaceKit", "ict")] + GLTF_INPUTS
    started = time.time()
    lines = []
    header = ("| input | bound | ours B | ours max / RMS | ours, --rounding rate --base: B (max) "
              "| ours, --rounding rate --base --lattice auto: B (max) "
              "| the same with --graph faces: B (max, graph) | ours without --base: B (graph in ours B) "
              "| dense f32 B | sparse f32 B | meshopt(q) B "
              "| gltfpack -cc, max ≥ ours: B (bits, max) | gltfpack -cc, max ≤ ours | glTF-Transform, max ≥ ours "
              "| glTF-Transform, max ≤ ours | peer≥ / ours | peer≤ / ours | peer≥ / our smallest | peer≤ / our smallest |")
    lines.append(header)
    lines.append("|" + "---|" * 19)
    matched_lines = [
        "| input | peer | bits | peer B | peer max | ours at that max: B (max) | peer / ours |",
        "|" + "---|" * 7]
    normal_lines = [
        "| input | normal bound | ours B | ours max / RMS | ours max angle (°) | dense f32 B | sparse f32 B "
        "| gltfpack -cc, RMS ≥ ours: B (-vn bits, max, RMS) | gltfpack -cc, RMS ≤ ours | glTF-Transform, RMS ≥ ours "
        "| glTF-Transform, RMS ≤ ours | peer≥ / ours | peer≤ / ours |",
        "|" + "---|" * 13]
    for name, spec in inputs:
        if only and name not in only:
            continue
        d, ref, mesh_path, bases = bench.reference(name, spec)
        peers = cached_peers(args, os.path.join(d, "peers.json"),
                             lambda: bench.peer_configs(d, ref, mesh_path, bases))
        # ICT-FaceKit also at the absolute goal bound, 1e-3 model units.
        base = bench.base_args(mesh_path, bases)
        meshes = bench.reader_meshes(d, ref, mesh_path, bases) if bench.graph_args(base) else None
        span = {}  # our measured max at 1e-4 and 1e-2 (the matched table's range)
        for bound in BOUNDS + (["1e-3 abs"] if spec == "ict" else []):
            o = bench.ours(d, ref, bound, base=base)
            rate = bench.ours(d, ref, bound, "rate", base=base)
            bcc = bench.ours(d, ref, bound, "rate", base=base, lattice="auto", derived=meshes)
            faces = bcc["derived"]
            v1 = bench.ours(d, ref, bound) if base else o
            mo = min(o["meshopt"]["sparse"], o["meshopt"]["dense"])
            cells, ratios = compare(peers, o, args.no_peers)
            # The smallest of our configurations (three, four with --graph faces), compared at
            # its own measured error.
            smallest = min([o, rate, bcc] + ([faces] if faces else []), key=lambda r: r["bytes"])
            span[bound] = smallest["max"]
            _, best_ratios = compare(peers, smallest, args.no_peers)
            lines.append("| %s | %s | %d | %.3g / %.3g | %d (%.3g) | %d (%.3g) | %s | %s | %d | %d | %d | %s | %s | %s | %s | %s | %s | %s | %s |" % (
                name, bound, o["bytes"], o["max"], o["rms"], rate["bytes"], rate["max"], bcc["bytes"], bcc["max"],
                "%d (%.3g, graph %d)" % (faces["bytes"], faces["max"], faces["graph"]) if faces else "no --graph",
                "%d (graph %d)" % (v1["bytes"], o["graph"]) if base else "same",
                o["dense"], o["sparse"], mo,
                cells[0], cells[1], cells[2], cells[3], ratios[0], ratios[1], best_ratios[0], best_ratios[1]))
            print(lines[-1], flush=True)
        for p in sorted(peers, key=lambda p: (p["peer"], p["bits"])):
            if not (span.get("1e-4", 0) <= p["max"] <= 1.5 * span.get("1e-2", 0)) or p["max"] <= 0:
                continue
            # Our bound is the peer's measured max error, in model units; our measured max is
            # then no higher than the peer's.
            r = bench.ours(d, ref, "%.9g abs" % p["max"], "rate", base=base, lattice="auto", derived=meshes)
            best = min([r] + ([r["derived"]] if r["derived"] else []), key=lambda x: x["bytes"])
            matched_lines.append("| %s | %s | %d | %d | %.3g%s | %d (%.3g) | %.2f× |" % (
                name, p["peer"], p["bits"], p["bytes"], p["max"], "*" if p["note"] else "", best["bytes"], best["max"],
                p["bytes"] / best["bytes"] if best["bytes"] else float("nan")))
            print(matched_lines[-1], flush=True)
        refn = bench.normal_reference(d) if spec != "ict" else None
        if refn:
            npeers = cached_peers(args, os.path.join(d, "peers-normal.json"),
                                  lambda: bench.peer_configs(d, refn, mesh_path, bases, "normal"))
            for bound in NORMAL_BOUNDS:
                o = bench.ours_normals(d, refn, bound, mesh_path, bases)
                if o["sparse"] == 0:  # normal targets present but all zero (AnimatedMorphSphere)
                    bench.notes.append("%s: its normal targets are all zero; no normal rows" % name)
                    break
                cells, ratios = compare(npeers, o, args.no_peers, "rms")
                normal_lines.append("| %s | %s | %d | %.3g / %.3g | %s | %d | %d | %s | %s | %s | %s | %s | %s |" % (
                    name, bound, o["bytes"], o["max"], o["rms"], "%.3g" % o["angle"] if o["angle"] is not None else "—",
                    o["dense"], o["sparse"],
                    cells[0], cells[1], cells[2], cells[3], ratios[0], ratios[1]))
                print(normal_lines[-1], flush=True)
    if len(matched_lines) > 2:
        lines += [""] + matched_lines
    if len(normal_lines) > 2:
        lines += [""] + normal_lines
    if not only or "facecap" in only:
        lines += [""] + facecap_rows(bench, args)
    out = ["Machine: %s, %d cores; %s; load %s; %.0f s." % (
        platform.processor() or platform.machine(), os.cpu_count(), time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        open("/proc/loadavg").read().split()[0], time.time() - started), ""] + lines
    if bench.notes:
        out += ["", "Notes:"] + ["- " + n for n in bench.notes]
    text = "\n".join(out) + "\n"
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(text)


def cached_peers(args, cache, measure):
    """The peer configurations: none with --no-peers, the cached ones with --reuse-peers (when
    the cache exists), else measure() — written to the cache for the next --reuse-peers."""
    if args.no_peers:
        return []
    if args.reuse_peers and os.path.exists(cache):
        return json.load(open(cache))
    peers = measure()
    with open(cache, "w") as f:
        json.dump(peers, f, indent=1)
    return peers


def channel_totals(report, channel):
    """Sums of one channel over the targets of a morph-stats --json report: payload bytes, the
    dense and sparse float32 baselines, max error, RMS pooled over every vertex, and the largest
    normal angle (None where morph-stats measured none)."""
    row = {"bytes": 0, "max": 0.0, "sq": 0.0, "n": 0, "dense": 0, "sparse": 0, "angle": None}
    for target in report["targets"]:
        for c in target["channels"]:
            if c["channel"] != channel:
                continue
            row["bytes"] += c["payload_bytes"]
            row["dense"] += c["dense_float32_bytes"]
            row["sparse"] += c["sparse_float32_bytes"]
            e = c["errors"]
            row["max"] = max(row["max"], e["max"])
            if e.get("max_angle") is not None:
                row["angle"] = max(row["angle"] or 0.0, e["max_angle"])
            v = c["dense_float32_bytes"] // 12
            row["sq"] += e["rms"] ** 2 * v
            row["n"] += v
    row["rms"] = math.sqrt(row["sq"] / row["n"]) if row["n"] else 0.0
    return row


def compare(peers, o, no_peers, key="max"):
    """The four peer cells and the two ratios of one row of ours (o: bytes, max, rms); the peer
    configurations are ranked by `key` ("max", or "rms" for normals, see normal_note)."""
    cells = []
    best = {"above": None, "below": None}
    for peer in ("gltfpack", "glTF-Transform"):
        mine = [p for p in peers if p["peer"] == peer]
        # above: the most accurate configuration that is not more accurate than ours (the
        # peer at our error or just worse); below: the smallest one at least as accurate.
        above = min((p for p in mine if p[key] >= o[key]), key=lambda p: (p[key], p["bytes"]), default=None)
        below = min((p for p in mine if p[key] <= o[key]), key=lambda p: (p["bytes"], p[key]), default=None)
        for kind, p in (("above", above), ("below", below)):
            # "*": some vertices matched ambiguously (coincident after quantization,
            # different deltas), so that max error is uncertain.
            extra = "" if key == "max" else ", RMS %.3g" % p["rms"] if p else ""
            cells.append("%d (%d, %.3g%s%s)" % (p["bytes"], p["bits"], p["max"], extra, "*" if p["note"] else "") if p else
                         ("not run" if no_peers else "none"))
            if p and (best[kind] is None or p["bytes"] < best[kind]["bytes"]):
                best[kind] = p
    ratios = ["%.2f×" % (best[k]["bytes"] / o["bytes"]) if best[k] and o["bytes"] else "—" for k in ("above", "below")]
    return cells, ratios


def facecap_rows(bench, args):
    """facecap is quantized already: a lossless re-pack of its targets against the target bytes
    of the file as shipped (gltfpack 0.16) and of gltfpack -cc run on it again."""
    d = os.path.join(args.work, "facecap")
    os.makedirs(d, exist_ok=True)
    src = os.path.join(args.corpus, "threejs-facecap", "facecap.glb")
    full = os.path.join(d, "diff.mtf")
    bench.run(["morph-diff", src, "-o", full])
    ref = os.path.join(d, "ref.mtf")
    bench.run(["morph-threshold", full, "--normal", "1e30", "--tangent", "1e30", "--other", "1e30", "-o", ref])
    packed = os.path.join(d, "lossless.mtp")
    bench.run(["morph-pack", ref, "-o", packed])
    report = bench.json(["morph-stats", packed, "--reference", ref, "--samples", "0", "--json"])
    ours = sum(c["payload_bytes"] for t in report["targets"] for c in t["channels"] if c["channel"] == "position")
    worst = max(c["errors"]["max"] for t in report["targets"] for c in t["channels"] if c["channel"] == "position")
    rows = ["| facecap (52 targets, position) | bytes | max error |", "|---|---|---|",
            "| morphpack lossless re-pack (float channels, morph-pack) | %d | %.3g |" % (ours, worst)]
    shipped = bench.target_bytes(src, {"POSITION"})
    rows.append("| facecap.glb as shipped (gltfpack 0.16), POSITION target views | %d | 0 (it is the reference) |" % shipped)
    if not args.no_peers:
        out = os.path.join(d, "facecap.gltfpack-cc.glb")
        bench.run([bench.gltfpack, "-i", src, "-o", out, "-cc"])
        # Its error in facecap's grid units: peer mesh space -> world -> facecap mesh space.
        j_in, _ = bench.read_glb(src)
        j_out, _ = bench.read_glb(out)
        mesh_in = next(i for i, m in enumerate(j_in["meshes"]) if m["primitives"][0].get("targets"))
        mesh_out = next(i for i, m in enumerate(j_out["meshes"]) if m["primitives"][0].get("targets"))
        m = matmul(affine_inverse(bench.world_matrix(j_in, mesh_in)), bench.world_matrix(j_out, mesh_out))
        e = bench.json([bench.rd, "peer-error", src, out] + ["%.17g" % m[r][c] for r in range(3) for c in range(4)])
        rows.append("| gltfpack 1.3 -cc on facecap.glb, POSITION target views | %d | %.3g |" %
                    (bench.target_bytes(out, {"POSITION"}), e["max"]))
    # Lossless on the file's own grid: facecap's target positions are integers (KHR_mesh_quantization).
    q = os.path.join(d, "step1.mtf")
    p = os.path.join(d, "step1.mtp")
    bench.run(["morph-quantize", ref, "--step", "1", "-o", q])
    for base in ([], bench.base_args(src, [0])):
        graph = bench.pack(q, p, base)
        r = bench.json(["morph-stats", p, "--reference", ref, "--samples", "0", "--json"])
        rows.append("| morphpack morph-quantize --step 1 (its own grid; lossless) + morph-pack%s | %d | %.3g |" % (
            " --base (graph included)" if base else "",
            graph + sum(c["payload_bytes"] for t in r["targets"] for c in t["channels"] if c["channel"] == "position"),
            max(c["errors"]["max"] for t in r["targets"] for c in t["channels"] if c["channel"] == "position")))
    # Not lossless: the loosest bound that rounds to the same grid, for comparison (model units
    # of facecap are its integer grid).
    for bound in ("0.5",):
        q = os.path.join(d, "q-%s.mtf" % bound)
        p = os.path.join(d, "q-%s.mtp" % bound)
        bench.run(["morph-quantize", ref, "--max-error", bound, "-o", q])
        bench.run(["morph-pack", q, "-o", p])
        r = bench.json(["morph-stats", p, "--reference", ref, "--samples", "0", "--json"])
        rows.append("| morphpack morph-quantize --max-error %s (grid units) + morph-pack | %d | %.3g |" % (
            bound, sum(c["payload_bytes"] for t in r["targets"] for c in t["channels"] if c["channel"] == "position"),
            max(c["errors"]["max"] for t in r["targets"] for c in t["channels"] if c["channel"] == "position")))
    return rows


def matmul(a, b):
    return [[sum(a[r][k] * b[k][c] for k in range(4)) for c in range(4)] for r in range(4)]


def affine_inverse(m):
    a = [row[:3] for row in m[:3]]
    det = (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
    inv = [[(a[(c + 1) % 3][(r + 1) % 3] * a[(c + 2) % 3][(r + 2) % 3] -
             a[(c + 1) % 3][(r + 2) % 3] * a[(c + 2) % 3][(r + 1) % 3]) / det for c in range(3)] for r in range(3)]
    t = [-sum(inv[r][k] * m[k][3] for k in range(3)) for r in range(3)]
    return [inv[r] + [t[r]] for r in range(3)] + [[0, 0, 0, 1]]


if __name__ == "__main__":
    main()
