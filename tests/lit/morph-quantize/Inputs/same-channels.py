#!/usr/bin/env python3
"""Usage: same-channels.py AUTO.txt A.txt B.txt  -- from `morph-dump --values` texts: every
channel of AUTO (its header line and entry lines, byte for byte) equals the same channel of A or
of B. Prints "ok: N channels, each equal to one of the lattices", or the first channel that
equals neither, and exits 1."""
import sys


def channels(path):
    out, key, body = {}, None, []
    target = None
    for line in open(path, encoding="utf-8"):
        if line.startswith("target "):
            target = line.split(":")[0]
        elif line.startswith("  channel "):
            if key:
                out[key] = body
            key, body = (target, line.split(":")[0]), [line]
        elif line.startswith("    ") and key:
            body.append(line)
        elif key and not line.startswith("    "):
            out[key], key, body = body, None, []
    if key:
        out[key] = body
    return out


auto, a, b = (channels(p) for p in sys.argv[1:4])
for key, body in auto.items():
    if body != a.get(key) and body != b.get(key):
        print("FAIL: %s %s equals neither input" % key)
        sys.exit(1)
print("ok: %d channels, each equal to one of the lattices" % len(auto))
