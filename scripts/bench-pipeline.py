#!/usr/bin/env python3
"""Times whole tool runs of the pipeline and prints one table (wall time and peak RSS per stage).

Usage: scripts/bench-pipeline.py [--build DIR] [--work DIR] [--sizes 10000x100,50000x300,...]
                                 [--no-ict] [--repeat N] [--threads N] [--delete-rigs]
                                 [--no-stages] [--no-build] [--pictures]

Rows: ICT-FaceKit (57 expressions from ../shared/corpus, unpacked into the work dir) and the
synthetic rigs made by bench/make_synthetic_rig (built with -DMORPHPACK_BUILD_BENCH=ON).
Each stage is one process (--threads N, when given, goes to every stage whose --help lists it); wall time is the best of --repeat runs, RSS and CPU time (user + sys)
are that run's. On a loaded machine wall time mostly measures the wait for a core; CPU time
does not.
"entries" is the number of stored position deltas after morph-threshold (from morph-dump), the
quantity peak memory and time should grow with. The machine (nproc, CPU model, memory) and its
load (uptime, before and after) are printed above the table, since the numbers mean little
without them. --delete-rigs removes each synthetic rig's OBJ files once it has been measured.
Next to the staged total, each row has the fused morph-build (the same flags, one process, no
intermediate files): wall, CPU and peak RSS, and whether its output is byte-identical to the
staged pipeline's ("same"; morph-pack gets --base BASE, as morph-build packs with the base's
prediction graph). --no-stages runs morph-build alone, --no-build the stages alone.
--pictures also times morph-stats --heatmap (every target's picture of the packed file on the
base) with --threads 1 and with every core, side by side, in a second table, and checks that
both give the same pictures.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tarfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(cmd):
    """Runs cmd under GNU time, returns (wall seconds, peak RSS in MiB, CPU seconds)."""
    out = subprocess.run(["/usr/bin/time", "-f", "@@ %e %M %U %S"] + cmd, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    if out.returncode != 0:
        sys.exit("bench-pipeline: %s failed:\n%s" % (" ".join(cmd[:3]), out.stderr))
    line = [l for l in out.stderr.splitlines() if l.startswith("@@ ")][-1].split()
    return float(line[1]), int(line[2]) / 1024.0, float(line[3]) + float(line[4])


def best(cmd, repeat):
    runs = [run(cmd) for _ in range(repeat)]
    return min(runs, key=lambda r: r[0])


def machine():
    """One line: cores, CPU model, memory."""
    model = "?"
    try:
        for l in open("/proc/cpuinfo"):
            if l.startswith("model name"):
                model = l.split(":", 1)[1].strip()
                break
        mem = [l for l in open("/proc/meminfo") if l.startswith("MemTotal")][0].split()[1]
        mem = "%.1f GiB" % (int(mem) / 1024.0 / 1024.0)
    except OSError:
        mem = "?"
    return "nproc %d, %s, %s RAM" % (os.cpu_count() or 0, model, mem)


def load():
    return subprocess.run(["uptime"], stdout=subprocess.PIPE, text=True).stdout.strip()


def entries(bin_dir, path):
    """Total stored entries of a target file (morph-dump's total line)."""
    out = subprocess.run([os.path.join(bin_dir, "morph-dump"), path], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True).stdout
    m = re.search(r"^total:.* entries=(\d+)", out, re.M)
    return int(m.group(1)) if m else -1


def has_flag(tool, flag):
    """Whether the tool takes `flag` (its --help says so)."""
    out = subprocess.run([tool, "--help"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    return flag in out.stdout


def has_threads(tool):
    return has_flag(tool, "--threads")


def same_tree(a, b):
    """True when folders a and b hold the same file names with the same bytes."""
    names = sorted(os.listdir(a))
    if names != sorted(os.listdir(b)):
        return False
    for n in names:
        with open(os.path.join(a, n), "rb") as x, open(os.path.join(b, n), "rb") as y:
            if x.read() != y.read():
                return False
    return True


def pictures(bin_dir, packed, base, work, tag, repeat):
    """morph-stats --heatmap on the packed file with --threads 1, then with every core, side by
    side: (wall, MiB, CPU) of each and whether the pictures are the same bytes."""
    stats = os.path.join(bin_dir, "morph-stats")
    out = {}
    for key, extra in (("pictures1", ["--threads", "1"]), ("pictures", [])):
        folder = os.path.join(work, tag + "." + key)
        shutil.rmtree(folder, ignore_errors=True)
        out[key] = best([stats, packed, "--base", base, "--heatmap", folder, "-o", folder + ".txt"] + extra, repeat)
        print("  %s morph-stats --heatmap %s: %.3f s wall, %.3f CPU s, %.0f MiB" % (
            tag, " ".join(extra) or "(all cores)", out[key][0], out[key][2], out[key][1]), file=sys.stderr, flush=True)
    a, b = (os.path.join(work, tag + "." + k) for k in ("pictures1", "pictures"))
    out["pictures_same"] = "same" if same_tree(a, b) else "DIFFERENT"
    for f in (a, b):
        shutil.rmtree(f)
        os.remove(f + ".txt")
    return out


def pipeline(bin_dir, base, targets, work, tag, repeat, threads=None, stages_on=True, build_on=True,
             pictures_on=False):
    os.makedirs(work, exist_ok=True)
    rsp = os.path.join(work, tag + ".rsp")
    with open(rsp, "w") as f:
        f.write("\n".join(targets) + "\n")
    d, t, q, p, fused = (os.path.join(work, tag + s)
                         for s in (".diff.mtf", ".thr.mtf", ".q.mtf", ".mtp", ".build.mtp"))
    b = lambda tool: os.path.join(bin_dir, tool)
    stages = [
        ("diff", [b("morph-diff"), base, "@" + rsp, "-o", d]),
        ("threshold", [b("morph-threshold"), d, "--position", "1e-4", "-o", t]),
        ("quantize", [b("morph-quantize"), t, "--max-error", "1e-3", "-o", q]),
        ("pack", [b("morph-pack"), q, "-o", p]),
    ]
    # morph-build packs with the base's prediction graph (format 2.0), as morph-pack --base does.
    if has_flag(b("morph-pack"), "--base"):
        stages[-1][1].extend(["--base", base])
    # The same flags in one process.
    build = [b("morph-build"), base, "@" + rsp, "--position", "1e-4", "--max-error", "1e-3", "-o", fused]
    if threads is not None:  # to every stage that takes it
        stages = [(n, c + ["--threads", str(threads)] if has_threads(c[0]) else c) for n, c in stages]
        build += ["--threads", str(threads)]
    row = {}
    if stages_on:
        for name, cmd in stages:
            row[name] = best(cmd, repeat)
            print("  %s %s: %.3f s wall, %.3f CPU s, %.0f MiB" % (tag, name, row[name][0], row[name][2],
                                                                  row[name][1]), file=sys.stderr, flush=True)
        row["entries"] = entries(bin_dir, t)
        for f in (d, t, q):
            os.remove(f)
    if build_on:
        row["build"] = best(build, repeat)
        print("  %s morph-build: %.3f s wall, %.3f CPU s, %.0f MiB" % (
            tag, row["build"][0], row["build"][2], row["build"][1]), file=sys.stderr, flush=True)
    out = p if stages_on else fused
    obj_bytes = sum(os.path.getsize(x) for x in targets) + os.path.getsize(base)
    row["obj_mb"] = obj_bytes / 1e6
    row["packed_kb"] = os.path.getsize(out) / 1e3
    if stages_on and build_on:
        with open(p, "rb") as a, open(fused, "rb") as c:
            row["same"] = "same" if a.read() == c.read() else "DIFFERENT"
    if pictures_on:
        row.update(pictures(bin_dir, out, base, work, tag, repeat))
    for f in (p, fused):
        if os.path.exists(f):
            os.remove(f)
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default=os.path.join(ROOT, "build-bench"))
    ap.add_argument("--work", default="/tmp/morphpack-bench")
    ap.add_argument("--sizes", default="10000x100,50000x300,100000x300,100000x1000")
    ap.add_argument("--no-ict", action="store_true")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--threads", type=int, default=None,
                    help="--threads for every stage that takes it (default: each tool's own)")
    ap.add_argument("--delete-rigs", action="store_true")
    ap.add_argument("--no-stages", action="store_true", help="run morph-build alone")
    ap.add_argument("--no-build", action="store_true", help="run the stage tools alone")
    ap.add_argument("--pictures", action="store_true",
                    help="also time morph-stats --heatmap on the packed file, --threads 1 against all cores")
    a = ap.parse_args()
    on = dict(stages_on=not a.no_stages, build_on=not a.no_build, pictures_on=a.pictures)
    print("machine: " + machine())
    print("load before: " + load())
    bin_dir = os.path.join(a.build, "bin")
    rows = []
    if not a.no_ict:
        corpus = os.path.join(ROOT, "..", "shared", "corpus", "ict-facekit")
        tar = os.path.join(corpus, "FaceXModel_neutral_expressions.tar.xz")
        if not os.path.exists(tar):
            print("bench-pipeline: SKIPPING ICT-FaceKit: %s is absent" % tar, file=sys.stderr)
        else:
            ict = os.path.join(a.work, "ict")
            if not os.path.isdir(os.path.join(ict, "FaceXModel")):
                os.makedirs(ict, exist_ok=True)
                with tarfile.open(tar) as tf:
                    tf.extractall(ict)
            fx = os.path.join(ict, "FaceXModel")
            base = os.path.join(fx, "generic_neutral_mesh.obj")
            targets = sorted(os.path.join(fx, f) for f in os.listdir(fx)
                             if f.endswith(".obj") and f != "generic_neutral_mesh.obj")
            rows.append(("ICT-FaceKit 26719 x %d" % len(targets),
                         pipeline(bin_dir, base, targets, a.work, "ict", a.repeat, a.threads, **on)))
    gen = os.path.join(a.build, "bench", "make_synthetic_rig")
    for size in filter(None, a.sizes.split(",")):
        v, t = (int(x) for x in size.split("x"))
        rig = os.path.join(a.work, "rig-%dx%d" % (v, t))
        if not os.path.exists(os.path.join(rig, "done")):
            os.makedirs(rig, exist_ok=True)
            subprocess.run([gen, str(v), str(t), rig], check=True)
            open(os.path.join(rig, "done"), "w").close()
        targets = sorted(os.path.join(rig, f) for f in os.listdir(rig)
                         if f.startswith("shape") and f.endswith(".obj"))
        rows.append(("synthetic %d x %d" % (v, t),
                     pipeline(bin_dir, os.path.join(rig, "base.obj"), targets, a.work, "rig-%s" % size,
                              a.repeat, a.threads, **on)))
        if a.delete_rigs:
            shutil.rmtree(rig)
    print("load after: " + load())
    stages = ("diff", "threshold", "quantize", "pack")
    head = ("| input | OBJ MB | entries | " + " | ".join("%s s / MiB" % s for s in stages) +
            " | total s | total CPU s | peak MiB | diff MB/s | diff MB/CPU-s | packed KB |"
            " morph-build s | morph-build CPU s | morph-build MiB | output |")
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    dash = lambda n: " | ".join(["-"] * n)
    for name, r in rows:
        if "diff" in r:
            total = sum(r[s][0] for s in stages)
            cpu = sum(r[s][2] for s in stages)
            peak = max(r[s][1] for s in stages)
            cells = " | ".join("%.3f / %.0f" % r[s][:2] for s in stages)
            staged = "%d | %s | %.3f | %.3f | %.0f | %.0f | %.0f" % (
                r["entries"], cells, total, cpu, peak, r["obj_mb"] / r["diff"][0],
                r["obj_mb"] / max(r["diff"][2], 1e-3))
        else:
            staged = dash(11)
        if "build" in r:
            fused = "%.3f | %.3f | %.0f | %s" % (r["build"][0], r["build"][2], r["build"][1],
                                                 r.get("same", "-"))
        else:
            fused = dash(4)
        print("| %s | %.1f | %s | %.1f | %s |" % (name, r["obj_mb"], staged, r["packed_kb"], fused))
    if any("pictures" in r for _, r in rows):
        print()
        print("| input | pictures, --threads 1: s / CPU s / MiB | all cores: s / CPU s / MiB | speed-up | pictures |")
        print("|---|---|---|---|---|")
        for name, r in rows:
            if "pictures" in r:
                one, all_ = r["pictures1"], r["pictures"]
                print("| %s | %.3f / %.3f / %.0f | %.3f / %.3f / %.0f | %.2fx | %s |" % (
                    name, one[0], one[2], one[1], all_[0], all_[2], all_[1], one[0] / max(all_[0], 1e-3),
                    r["pictures_same"]))
    print()
    print("CPU seconds per stage (user + sys):")
    for name, r in rows:
        if "diff" in r:
            print("  %s: %s" % (name, ", ".join("%s %.3f" % (s, r[s][2]) for s in stages)))


if __name__ == "__main__":
    main()
