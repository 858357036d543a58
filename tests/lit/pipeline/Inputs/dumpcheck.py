#!/usr/bin/env python3
"""Independent checks of morph-threshold and morph-quantize output, from `morph-dump --values`
text only (so that the C++ code is not checked against itself).

  dumpcheck.py threshold IN.txt OUT.txt EPS
      Every entry of OUT is an entry of IN with the same values; every IN entry no longer than
      EPS is gone and every longer one is kept; OUT's bound covers IN's bound plus the longest
      dropped delta. Prints one line per channel: kept, dropped and the longest dropped delta.

  dumpcheck.py error REF.txt OUT.txt MAX
      For every target and channel of OUT, the largest Euclidean distance over all vertices
      between its reconstructed deltas and REF's is <= MAX and <= OUT's recorded bound.
      Prints one line per channel and a summary; exits 1 on the first violation.

  dumpcheck.py parity OUT.txt
      For every sparse-quantized channel of OUT: how many entries have integers of one parity
      (all even or all odd, the coupled lattice of morph-quantize --lattice bcc) and how many
      do not. Prints one line per channel.

Exit status: 0 all checks hold, 1 a check failed, 2 bad input text.
"""
import math
import re
import struct
import sys

TARGET = re.compile(r"^target (\d+) '((?:[^'\\]|\\.)*)': base=(\d+) channels=(\d+)$")
CHANNEL = re.compile(r"^  channel (\S+): storage=(\S+) components=(\d+) entries=(\d+) "
                     r"bytes=\d+(?: step=(\S+))? error-bound=(\S+)$")
ENTRY = re.compile(r"^    (\d+):((?: \S+)+)$")


def f32(text):
    """The float32 a dump number stands for: the dump prints the shortest decimal that reads
    back as the same float32, which is not always the same double."""
    return struct.unpack("<f", struct.pack("<f", float(text)))[0]


def parse(path):
    """Returns {(target name, channel label): channel dict} in file order."""
    channels = {}
    target = channel = None
    for line in open(path, encoding="utf-8"):
        line = line.rstrip("\n")
        m = TARGET.match(line)
        if m:
            target = m.group(2)
            channel = None
            continue
        m = CHANNEL.match(line)
        if m:
            if target is None:
                sys.exit("dumpcheck: %s: channel outside a target" % path)
            channel = {"storage": m.group(2), "components": int(m.group(3)),
                       "entries": int(m.group(4)), "bound": float(m.group(6)), "values": {}, "ints": []}
            channels[(target, m.group(1))] = channel
            continue
        m = ENTRY.match(line)
        if m:
            if channel is None:
                sys.exit("dumpcheck: %s: entry outside a channel" % path)
            fields = m.group(2).split()
            if "=" in fields:
                fields = fields[fields.index("=") + 1:]
            if "=" in m.group(2).split():
                ints = m.group(2).split()
                channel["ints"].append([int(f) for f in ints[:ints.index("=")]])
            values = [f32(f) for f in fields]
            if len(values) != channel["components"]:
                sys.exit("dumpcheck: %s: bad entry line '%s'" % (path, line))
            channel["values"][int(m.group(1))] = values
    for key, c in channels.items():
        if len(c["values"]) != c["entries"]:
            sys.exit("dumpcheck: %s: %s has %d entry lines, entries=%d (use --values)"
                     % (path, key, len(c["values"]), c["entries"]))
    return channels


def length(v):
    return math.sqrt(sum(x * x for x in v))


def label(key):
    return "target '%s' %s" % key


def check_threshold(inp, out, eps):
    failed = False
    if list(inp) != list(out):
        print("FAIL: the targets and channels differ")
        return 1
    for key, a in inp.items():
        b = out[key]
        dropped = [length(v) for vert, v in a["values"].items() if vert not in b["values"]]
        for vert, v in b["values"].items():
            if a["values"].get(vert) != v:
                print("FAIL: %s vertex %d is not an unchanged input entry" % (label(key), vert))
                failed = True
            elif length(v) <= eps:
                print("FAIL: %s vertex %d (length %.9g) was kept" % (label(key), vert, length(v)))
                failed = True
        longest = max(dropped, default=0.0)
        if longest > eps:
            print("FAIL: %s dropped a delta of length %.9g" % (label(key), longest))
            failed = True
        # The dump prints bounds with 9 significant digits; allow for that rounding only.
        if b["bound"] < (a["bound"] + longest) * (1 - 1e-8):
            print("FAIL: %s bound %.9g < %.9g + %.9g" % (label(key), b["bound"], a["bound"], longest))
            failed = True
        print("%s: kept %d of %d, dropped %d, longest dropped <= eps: %s"
              % (label(key), len(b["values"]), len(a["values"]), len(dropped),
                 "yes" if longest <= eps else "no"))
    return 1 if failed else 0


def check_error(ref, out, limit):
    failed = False
    worst_all = 0.0
    for key, b in out.items():
        if key not in ref:
            print("FAIL: %s is not in the reference" % label(key))
            failed = True
            continue
        a = ref[key]
        worst = 0.0
        zero = [0.0] * b["components"]
        for vert in set(a["values"]) | set(b["values"]):
            va = a["values"].get(vert, zero)
            vb = b["values"].get(vert, zero)
            worst = max(worst, length([x - y for x, y in zip(va, vb)]))
        worst_all = max(worst_all, worst)
        ok = worst <= limit and worst <= b["bound"] * (1 + 1e-8)
        if not ok:
            print("FAIL: %s max error %.9g, limit %.9g, recorded bound %.9g"
                  % (label(key), worst, limit, b["bound"]))
            failed = True
        else:
            print("%s: max error <= %g and <= its bound" % (label(key), limit))
    print("%s: %d channels checked" % ("FAIL" if failed else "ok", len(out)))
    return 1 if failed else 0


def check_parity(out):
    for key, c in out.items():
        if c["storage"] != "sparse-quantized":
            continue
        one = sum(1 for q in c["ints"] if len(set(x & 1 for x in q)) == 1)
        print("%s: %d components, one parity %d, mixed %d" % (label(key), c["components"], one, len(c["ints"]) - one))
    return 0


def main(argv):
    if len(argv) == 3 and argv[1] == "parity":
        return check_parity(parse(argv[2]))
    if len(argv) != 5 or argv[1] not in ("threshold", "error"):
        sys.stderr.write(__doc__)
        return 2
    a, b, x = parse(argv[2]), parse(argv[3]), float(argv[4])
    return check_threshold(a, b, x) if argv[1] == "threshold" else check_error(a, b, x)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
