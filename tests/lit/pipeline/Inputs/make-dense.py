#!/usr/bin/env python3
"""Usage: make-dense.py OUT.mtf X0 Y0 Z0 [X1 Y1 Z1 ...]

Writes, with nothing but the Python standard library and docs/format.md, a plain target file
with one base of N vertices (N = number of xyz triples; bounding box [0,0,0]..[1,1,1], zero
hashes) and one target 'dense' whose position channel is stored dense-float with the given
deltas. No morphpack tool writes dense channels, so this is how tests get one; it also checks
the reader against an independent writer."""
import struct
import sys
import zlib

values = [float(v) for v in sys.argv[2:]]
if not values or len(values) % 3:
    sys.exit("make-dense: give xyz triples")
n = len(values) // 3


def string(s):
    b = s.encode()
    return struct.pack("<I", len(b)) + b


base = struct.pack("<I", 1) + string("") + struct.pack("<III", 0, 0, n) + struct.pack("<QQ", 0, 0)
base += struct.pack("<6f", 0, 0, 0, 1, 1, 1)
# semantic position (0), storage dense-float (0), 3 components, pad, set 0, no name,
# entries = n, step 0, bound 0, payload in section 2.
tgts = struct.pack("<I", 1) + string("dense") + struct.pack("<II", 0, 1)
tgts += struct.pack("<BBBBI", 0, 0, 3, 0, 0) + string("") + struct.pack("<IfdI", n, 0.0, 0.0, 2)
chan = struct.pack("<%df" % len(values), *values)
sections = [(b"BASE", base), (b"TGTS", tgts), (b"CHAN", chan)]

offset = (32 + 24 * len(sections) + 7) & ~7
layout = []
for _, data in sections:
    layout.append(offset)
    offset = (offset + len(data) + 7) & ~7
size = layout[-1] + len(sections[-1][1])
header = b"MRPH" + struct.pack("<HHII", 1, 0, 0, len(sections)) + struct.pack("<Q", size)
table = b"".join(struct.pack("<4sIQQ", t, zlib.crc32(d), o, len(d))
                 for (t, d), o in zip(sections, layout))
crc = zlib.crc32(table, zlib.crc32(header))
out = bytearray(header + struct.pack("<II", crc, 0) + table)
for (_, data), o in zip(sections, layout):
    out += b"\0" * (o - len(out)) + data
open(sys.argv[1], "wb").write(out)
