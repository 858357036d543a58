#!/usr/bin/env python3
"""Makes a plain target file whose quantized entries all lie on the body-centred cubic lattice.

Reads a plain target file (format 1.0, docs/format.md) and writes it again with every
sparse-quantized channel of 2 or more components moved to the nearest-by-rule point whose
integers all have one parity per entry (all even or all odd: the body-centred cubic lattice of
twice the channel's step, at the same step). The input of the format 4.0 golden
(testdata/golden/face.quantize.v4.mtp, scripts/regen-packed-goldens.sh) and of
tests/lit/morph-pack/parity.test: morph-pack codes such channels with the parity bit.

The rule, per entry of C integers q_0..q_(C-1) with o of them odd:
  - o = 0 or o = C: unchanged;
  - otherwise the entry takes the parity of the majority (odd when o > C - o, even when
    o < C - o, that of q_0 on a tie), and each integer of the other parity moves by one
    towards zero (0 moves to +1).
Each changed integer moves its delta by one step, so the channel's error_bound grows by
step * sqrt(m), m the most integers changed in one of its entries (rounded up): the bound
stays sound. Indices, entry counts, layout and sizes are unchanged; the checksums are redone.

Usage: make-parity-input.py INPUT.mtf -o OUTPUT.mtf   (exit 2: I/O error, 3: not a plain 1.0 file)
"""
import argparse
import math
import struct
import sys
import zlib

HEADER = 32
ENTRY = 24


def fail(path, reason, code=3):
    """Exits with the tools' codes: 2 for I/O, 3 for input it cannot read."""
    print("make-parity-input: error: '%s': %s" % (path, reason), file=sys.stderr)
    sys.exit(code)


def on_lattice(q):
    """The entry q moved by the rule above, and how many integers changed."""
    odd = sum(v & 1 for v in q)
    if odd == 0 or odd == len(q):
        return q, 0
    even = len(q) - odd
    parity = 1 if odd > even else 0 if odd < even else q[0] & 1
    out = []
    for v in q:
        if v & 1 != parity:
            v = v - 1 if v > 0 else v + 1
        out.append(v)
    return out, sum(a != b for a, b in zip(q, out))


def transform(data, path):
    b = bytearray(data)
    if len(b) < HEADER or b[:4] != b"MRPH":
        fail(path, "not a morphpack target file")
    major, _minor, flags, count = struct.unpack_from("<HHII", b, 4)
    if major != 1 or flags != 0:
        fail(path, "not a plain format 1.0 file (morph-unpack it first)")
    sections = [struct.unpack_from("<IIQQ", b, HEADER + ENTRY * i) for i in range(count)]
    tgts_off = sections[1][2]
    pos = tgts_off

    def u32():
        nonlocal pos
        v = struct.unpack_from("<I", b, pos)[0]
        pos += 4
        return v

    def skip_string():
        nonlocal pos
        length = u32()
        pos += length

    for _t in range(u32()):
        skip_string()  # name
        u32()  # base
        for _c in range(u32()):
            _semantic, storage, components, _pad = struct.unpack_from("<BBBB", b, pos)
            pos += 4
            u32()  # set
            skip_string()  # name
            entries = u32()
            step = struct.unpack_from("<f", b, pos)[0]
            bound_at = pos + 4
            pos += 12
            section = u32()
            if storage != 2 or components < 2:
                continue
            values_at = sections[section][2] + 4 * entries
            fmt = "<%di" % (entries * components)
            q = list(struct.unpack_from(fmt, b, values_at))
            most = 0
            for e in range(entries):
                moved, changed = on_lattice(q[e * components:(e + 1) * components])
                q[e * components:(e + 1) * components] = moved
                most = max(most, changed)
            struct.pack_into(fmt, b, values_at, *q)
            if most:
                bound = struct.unpack_from("<d", b, bound_at)[0]
                struct.pack_into("<d", b, bound_at, math.nextafter(bound + step * math.sqrt(most), math.inf))
    for i, (kind, _crc, off, size) in enumerate(sections):
        struct.pack_into("<IIQQ", b, HEADER + ENTRY * i, kind, zlib.crc32(b[off:off + size]), off, size)
    table = zlib.crc32(b[HEADER:HEADER + ENTRY * count], zlib.crc32(b[:24]))
    struct.pack_into("<I", b, 24, table)
    return bytes(b)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("input")
    parser.add_argument("-o", "--output", required=True)
    args = parser.parse_args()
    try:
        with open(args.input, "rb") as f:
            data = f.read()
    except OSError as e:
        fail(args.input, e.strerror.lower(), 2)
    try:
        out = transform(data, args.input)
    except (struct.error, IndexError):
        fail(args.input, "truncated or malformed target file")
    with open(args.output, "wb") as f:
        f.write(out)


if __name__ == "__main__":
    main()
