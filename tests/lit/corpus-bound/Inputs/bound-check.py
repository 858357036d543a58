#!/usr/bin/env python3
"""Usage: bound-check.py OUTDIR LABEL REFERENCE.mtf [BOUND...]

For each relative error bound (default 1e-4 1e-3 1e-2, fractions of each base's bounding-box
diagonal), each rounding mode of morph-quantize (nearest, rate) and each lattice (cubic, bcc:
the body-centred cubic lattice, packed as format 4.0), runs the packing pipeline on the float
target file REFERENCE (the output of morph-diff):

    morph-quantize REFERENCE --max-error B --relative --rounding R --lattice L -o q.mtf
    morph-pack q.mtf -o packed.mtp
    morph-stats packed.mtp --reference REFERENCE --max-error B --relative --check-bounds --json

and gates on morph-stats' exit status (6 = a measured error exceeds B x diagonal or a recorded
bound). The JSON report is read back as an independent second check: every target's position
error must be measured (not null) and at most B x the diagonal of its base. Prints one line per
bound and mode, `PASS LABEL rounding=R lattice=L bound=B targets=N worst=<max error / allowed error>`; on a failure it prints
the tool's messages and exits with the tool's exit code (or 6 for the second check)."""
import json
import os
import subprocess
import sys


def run(args):
    p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.stdout.write(p.stdout[-4000:])
        sys.stdout.write(p.stderr[-4000:])
        print("FAIL %s: %s exited %d" % (label, " ".join(args), p.returncode))
        sys.exit(p.returncode)
    return p.stdout


outdir, label, reference = sys.argv[1:4]
bounds = sys.argv[4:] or ["1e-4", "1e-3", "1e-2"]
os.makedirs(outdir, exist_ok=True)
# Base diagonals from the dump text of the reference: a "base N ..." line, then a line with
# "diagonal=D" (printed to 9 significant digits, hence the 1e-6 slack of the second check).
dump = run(["morph-dump", reference])
diagonals = {}
base = None
for line in dump.splitlines():
    if line.startswith("base "):
        base = int(line.split()[1])
    if base is not None and "diagonal=" in line:
        diagonals[base] = float(line.split("diagonal=")[1].split()[0])
        base = None
if not diagonals:
    print("FAIL %s: no base diagonal in the morph-dump text of %s" % (label, reference))
    sys.exit(3)
for rounding, lattice, bound in [(r, l, b) for r in ("nearest", "rate") for l in ("cubic", "bcc") for b in bounds]:
    q = os.path.join(outdir, "q-%s-%s-%s.mtf" % (rounding, lattice, bound))
    packed = os.path.join(outdir, "packed-%s-%s-%s.mtp" % (rounding, lattice, bound))
    run(["morph-quantize", reference, "--max-error", bound, "--relative", "--rounding", rounding,
         "--lattice", lattice, "-o", q])
    run(["morph-pack", q, "-o", packed])
    report = json.loads(run(["morph-stats", packed, "--reference", reference, "--max-error", bound,
                             "--relative", "--check-bounds", "--samples", "0", "--json"]))
    worst = 0.0
    count = 0
    for target in report["targets"]:
        for channel in target["channels"]:
            if channel["channel"] != "position":
                continue
            if channel["errors"] is None:
                print("FAIL %s rounding=%s lattice=%s bound=%s: target '%s' position error not measured" %
                      (label, rounding, lattice, bound, target["name"]))
                sys.exit(6)
            allowed = float(bound) * diagonals[target["base"]]
            if channel["errors"]["max"] > allowed * (1 + 1e-6):
                print("FAIL %s rounding=%s lattice=%s bound=%s: target '%s' max error %.9g > %.9g" %
                      (label, rounding, lattice, bound, target["name"], channel["errors"]["max"], allowed))
                sys.exit(6)
            if allowed > 0:
                worst = max(worst, channel["errors"]["max"] / allowed)
            count += 1
    print("PASS %s rounding=%s lattice=%s bound=%s targets=%d worst=%.3f" % (label, rounding, lattice, bound, count, worst))
